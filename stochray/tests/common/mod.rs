//! Scene-building helpers shared by the integration tests. Scenes are built
//! through the plain description API, so these tests do not depend on syntax.

#![allow(dead_code)]

use stochray::image_io::RgbImage;
use stochray::math::{Color, Vec3};
use stochray::render::{render, RenderConfig};
use stochray::scene::description::*;
use stochray::shading::Surface;
use stochray::SourceLocation;

pub fn here() -> SourceLocation {
    SourceLocation::new("test.ray", 1, 1)
}

pub fn diffuse_surface(desc: &mut SceneDescription, grey: f32) -> SurfaceId {
    desc.add_surface(NamedSurface {
        name: None,
        surface: Surface {
            diffuse: Color::splat(grey),
            ..Surface::default()
        },
        location: here(),
    })
}

pub fn object(shape: ShapeDesc, surface: SurfaceId) -> ObjectDesc {
    ObjectDesc::new(shape, Some(surface), here())
}

pub fn light(color: f32, kind: LightKind) -> LightDesc {
    LightDesc {
        color: Color::splat(color),
        kind,
        casts_shadows: true,
        location: here(),
    }
}

pub fn floor(surface: SurfaceId) -> ObjectDesc {
    object(
        ShapeDesc::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Z,
        },
        surface,
    )
}

/// A camera high above `target` looking straight down, with +x to the right
/// of the image and +y up: a nearly orthographic view of the floor.
pub fn top_view(target: Vec3, height: f32, hfov: f32) -> CameraDesc {
    CameraDesc {
        eye: target + Vec3::new(0.0, 0.0, height),
        look: target,
        up: Vec3::Y,
        hfov,
        ..CameraDesc::default()
    }
}

pub fn render_desc(desc: &SceneDescription, threads: usize) -> RgbImage {
    let (scene, _) = stochray::scene::build(desc).expect("test scene builds");
    let config = RenderConfig {
        threads,
        ..RenderConfig::default()
    };
    render(&scene, &config, &|_| {}).expect("render runs").image
}
