//! `stochray render model.obj` (or `.ply`): a scene for a mesh file alone,
//! framed by a default camera and lit by a default light.
//!
//! Modelling tools and scanned models mostly put +y up, so the camera does:
//! it looks at the centre of the mesh's bounding box from the direction
//! [`VIEW_DIRECTION`] (in front, to the right and above: +z toward the
//! viewer, +x to the right, +y up), far enough that the box's bounding
//! sphere fits the narrower of the two fields of view. One directional
//! light shines from over the camera's left shoulder ([`LIGHT_DIRECTION`]),
//! and the mesh keeps its own materials (OBJ) or colour (PLY), else
//! Rayshade's default surface.

use std::path::Path;

use super::description::{LightDesc, LightKind, ObjectDesc, SceneDescription, ShapeDesc};
use crate::error::{Error, Result, SourceLocation};
use crate::geometry::mesh::{self, MeshFileError};
use crate::math::{Color, Vec3};

/// From the model's centre toward the eye (normalised when used).
pub const VIEW_DIRECTION: Vec3 = Vec3::new(1.0, 0.8, 2.0);
/// From the model toward the light.
pub const LIGHT_DIRECTION: Vec3 = Vec3::new(-1.0, 2.0, 2.0);
/// The horizontal field of view, in degrees.
pub const MODEL_FOV: f32 = 40.0;

/// Whether `path` names a mesh file that `render` takes in place of a scene.
pub fn is_mesh_file(path: &Path) -> bool {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .is_some_and(|e| e == "obj" || e == "ply")
}

/// The scene for the mesh file `path`: the file is read here for its
/// bounds, and what was read is kept for the builder, which then need not
/// read it again.
pub fn describe_mesh_file(path: &Path) -> Result<SceneDescription> {
    let shown = path.display().to_string();
    // The builder takes the parts and reports their warnings.
    let (parts, warnings) = mesh::load(path).map_err(|e| match e {
        MeshFileError::Unreadable(message) => Error::Input {
            path: shown.clone(),
            message,
        },
        MeshFileError::Malformed { place, message } => Error::Input {
            path: place,
            message,
        },
    })?;
    let bounds = parts
        .iter()
        .filter_map(|p| p.mesh.bounds())
        .reduce(|a, b| a.union(b))
        .filter(|b| b.min.is_finite() && b.max.is_finite())
        .ok_or_else(|| Error::Input {
            path: shown.clone(),
            message: "the mesh has no triangles".into(),
        })?;
    mesh::keep_for_next_load(path, (parts, warnings));
    let mut desc = SceneDescription::default();
    let center = bounds.min * 0.5 + bounds.max * 0.5;
    let radius = (bounds.diagonal().length() * 0.5).max(1e-6);
    let (width, height) = (desc.render.width as f32, desc.render.height as f32);
    let half_h = (MODEL_FOV.to_radians() * 0.5).tan();
    let half_narrow = half_h.min(half_h * height / width).atan();
    // 5% of margin around the bounding sphere.
    let distance = 1.05 * radius / half_narrow.sin();
    desc.camera.eye = center + VIEW_DIRECTION.normalize() * distance;
    desc.camera.look = center;
    desc.camera.up = Vec3::Y;
    desc.camera.hfov = MODEL_FOV;
    let location = SourceLocation::new(shown.as_str(), 1, 1);
    desc.lights.push(LightDesc {
        color: Color::ONE,
        kind: LightKind::Directional {
            direction: LIGHT_DIRECTION.normalize(),
        },
        casts_shadows: true,
        location: location.clone(),
    });
    desc.objects.push(ObjectDesc::new(
        ShapeDesc::Mesh {
            path: path.to_path_buf(),
        },
        None,
        location,
    ));
    Ok(desc)
}
