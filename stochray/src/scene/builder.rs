//! The one place a [`SceneDescription`] becomes a [`Scene`]: shapes are validated
//! and put in the BVH, surfaces and textures become materials (image files are
//! loaded here, once each), lights and camera are set up. Every error names the
//! place in the scene file that caused it.

use std::collections::HashMap;

use super::description::{LightKind, SceneDescription, SurfaceId};
use super::{Material, Scene};
use crate::accel::Accelerator;
use crate::error::{Error, Result, SourceLocation, Warning};
use crate::geometry::{GeometryError, Shape};
use crate::light::Light;
use crate::math::{Color, Vec3};
use crate::render::Camera;
use crate::scene::description::LightDesc;
use crate::shading::{rayshade_default_surface, Surface};
use crate::texture::TextureLoader;

/// Largest image side: 65536² pixels keep every pixel index in a `u32`.
pub const MAX_RESOLUTION: u32 = 65_536;
/// Largest N of `samples N`: N² = 16.7M samples per pixel still counts in a `u32`.
pub const MAX_SAMPLES_PER_AXIS: u32 = 4096;

/// Builds the render-ready scene. Warnings (dropped degenerate shapes, ...) are
/// returned beside it for the caller to print.
pub fn build(desc: &SceneDescription) -> Result<(Scene, Vec<Warning>)> {
    let mut warnings = Vec::new();
    let settings = desc.render.clone();
    let first_location = || {
        desc.objects
            .first()
            .map(|o| o.location.clone())
            .unwrap_or_else(|| SourceLocation::new("<scene>", 1, 1))
    };
    if settings.width == 0 || settings.height == 0 {
        return Err(Error::Usage(format!(
            "image size {}x{} must be at least 1x1",
            settings.width, settings.height
        )));
    }
    if settings.samples == 0 {
        return Err(Error::Usage("samples must be at least 1".into()));
    }
    if settings.width > MAX_RESOLUTION || settings.height > MAX_RESOLUTION {
        return Err(Error::Usage(format!(
            "image size {}x{} exceeds the limit of {MAX_RESOLUTION} pixels a side",
            settings.width, settings.height
        )));
    }
    if settings.samples > MAX_SAMPLES_PER_AXIS {
        return Err(Error::Usage(format!(
            "samples {} exceeds the limit of {MAX_SAMPLES_PER_AXIS} ({} samples per pixel)",
            settings.samples,
            MAX_SAMPLES_PER_AXIS * MAX_SAMPLES_PER_AXIS
        )));
    }
    let camera = Camera::new(&desc.camera, settings.width, settings.height)
        .map_err(|m| Error::scene(&first_location(), format!("invalid view: {m}")))?;

    let lights = build_lights(desc)?;

    let mut loader = TextureLoader::default();
    let surface_of = |id: SurfaceId| desc.surface(id).clone();
    let mut materials: Vec<Material> = Vec::new();
    // Objects without textures that share a surface share a material.
    let mut plain_material: HashMap<Option<SurfaceId>, u32> = HashMap::new();
    let mut shapes = Vec::with_capacity(desc.objects.len());
    let mut shape_material = Vec::with_capacity(desc.objects.len());

    for object in &desc.objects {
        let shape = match Shape::from_desc(&object.shape) {
            Ok(shape) => shape,
            Err(e @ GeometryError::Degenerate(_)) => {
                warnings.push(Warning {
                    location: object.location.clone(),
                    message: format!("{e}; object ignored"),
                });
                continue;
            }
            Err(e) => return Err(Error::scene(&object.location, e.to_string())),
        };
        let material = if object.textures.is_empty() {
            *plain_material.entry(object.surface).or_insert_with(|| {
                materials.push(Material {
                    surface: surface_for(desc, object.surface),
                    textures: Vec::new(),
                });
                materials.len() as u32 - 1
            })
        } else {
            let textures = object
                .textures
                .iter()
                .map(|t| loader.load(t, &surface_of))
                .collect::<Result<Vec<_>>>()?;
            materials.push(Material {
                surface: surface_for(desc, object.surface),
                textures,
            });
            materials.len() as u32 - 1
        };
        shapes.push(shape);
        shape_material.push(material);
    }
    if shapes.is_empty() {
        return Err(Error::scene(
            &first_location(),
            "the scene has no objects to render",
        ));
    }

    let shape_opaque: Vec<bool> = shape_material
        .iter()
        .map(|&m| materials[m as usize].is_opaque())
        .collect();
    let has_transparency = shape_opaque.iter().any(|&o| !o);
    let scene = Scene {
        camera,
        settings,
        ambient: desc.ambient,
        lights,
        geometry: Accelerator::new(shapes),
        materials,
        shape_material,
        shape_opaque,
        has_transparency,
    };
    Ok((scene, warnings))
}

fn surface_for(desc: &SceneDescription, id: Option<SurfaceId>) -> Surface {
    id.map(|id| desc.surface(id).clone())
        .unwrap_or_else(rayshade_default_surface)
}

fn build_lights(desc: &SceneDescription) -> Result<Vec<Light>> {
    if desc.lights.is_empty() {
        // Rayshade: with no light at all, one directional light toward (1, -1, 1).
        let default = LightDesc {
            color: Color::ONE,
            kind: LightKind::Directional {
                direction: Vec3::new(1.0, -1.0, 1.0),
            },
            casts_shadows: true,
            location: SourceLocation::new("<default light>", 1, 1),
        };
        return Ok(vec![
            Light::from_desc(&default).expect("the default light is valid")
        ]);
    }
    desc.lights
        .iter()
        .map(|l| Light::from_desc(l).map_err(|m| Error::scene(&l.location, m)))
        .collect()
}
