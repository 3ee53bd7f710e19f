//! A scene built in Rust, without any `.ray` text: a red sphere on a grey
//! floor, lit from beside the eye, rendered through `stochray::job` and
//! written as a PNG.
//!
//! ```text
//! cargo run --release -p stochray --example scene_in_code -- sphere.png
//! ```
//!
//! The test `stochray/tests/scene_in_code.rs` renders [`scene`] too, and
//! checks it against the same scene written in Rayshade's language.

use std::path::Path;

use stochray::job::{JobHooks, LoadedScene, RenderOptions};
use stochray::math::{Color, Vec3};
use stochray::scene::description::{
    CameraDesc, LightKind, ObjectDesc, RenderSettings, SceneDescription, ShapeDesc, Surface,
};

/// The scene: every part of a description is plain data, so it is built
/// with struct literals and the few helpers of `SceneDescription` and
/// `ObjectDesc`; what is not said keeps Rayshade's default.
pub fn scene() -> SceneDescription {
    let mut desc = SceneDescription {
        camera: CameraDesc {
            eye: Vec3::new(0.0, -8.0, 2.0),
            look: Vec3::new(0.0, 0.0, 0.8),
            hfov: 40.0,
            ..CameraDesc::default()
        },
        render: RenderSettings {
            width: 96,
            height: 72,
            background: Color::new(0.1, 0.1, 0.2),
            ..RenderSettings::default()
        },
        ..SceneDescription::default()
    };
    let red = desc.add_named_surface(
        "red",
        Surface {
            ambient: Color::new(0.1, 0.02, 0.02),
            diffuse: Color::new(0.8, 0.1, 0.1),
            specular: Color::splat(0.4),
            specpow: 30.0,
            ..Surface::default()
        },
    );
    let floor = desc.add_named_surface(
        "floor",
        Surface {
            ambient: Color::splat(0.1),
            diffuse: Color::splat(0.7),
            ..Surface::default()
        },
    );
    desc.add_light(
        Color::ONE,
        LightKind::Point {
            position: Vec3::new(2.0, -8.0, 6.0),
        },
    );
    desc.add_object(
        ObjectDesc::of(ShapeDesc::Sphere {
            center: Vec3::new(0.0, 0.0, 1.0),
            radius: 1.0,
        })
        .with_surface(red),
    );
    desc.add_object(
        ObjectDesc::of(ShapeDesc::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Z,
        })
        .with_surface(floor),
    );
    desc
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scene_in_code.png".into());
    let loaded = LoadedScene::from_description(scene())?;
    let result = loaded.render(&RenderOptions::default(), &JobHooks::default())?;
    stochray::image_io::write_image(Path::new(&out), &result.image, 1.0)?;
    println!(
        "wrote {out}: {}x{}",
        result.image.width, result.image.height
    );
    Ok(())
}
