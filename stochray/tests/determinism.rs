//! The same scene and seed give the same bits whatever the thread count.

mod common;

use common::*;
use stochray::math::{Color, Vec3};
use stochray::scene::description::*;
use stochray::shading::Surface;

#[test]
fn one_and_two_threads_give_identical_images() {
    let mut desc = SceneDescription::default();
    let grey = diffuse_surface(&mut desc, 0.7);
    let chrome = desc.add_surface(NamedSurface {
        name: Some("chrome".into()),
        surface: Surface {
            specular: Color::splat(0.9),
            reflect: 0.9,
            specpow: 30.0,
            glossy: Some(None),
            ..Surface::default()
        },
        location: here(),
    });
    let glass = desc.add_surface(NamedSurface {
        name: Some("glass".into()),
        surface: Surface {
            specular: Color::splat(0.2),
            transp: 0.9,
            index: 1.5,
            frosted: Some(50.0),
            ..Surface::default()
        },
        location: here(),
    });
    desc.objects.push(floor(grey));
    desc.objects.push(object(
        ShapeDesc::Sphere {
            center: Vec3::new(-1.0, 0.0, 1.0),
            radius: 1.0,
        },
        chrome,
    ));
    desc.objects.push(object(
        ShapeDesc::Sphere {
            center: Vec3::new(1.2, 0.0, 1.0),
            radius: 1.0,
        },
        glass,
    ));
    desc.lights.push(light(
        0.8,
        LightKind::Extended {
            position: Vec3::new(3.0, -4.0, 8.0),
            radius: 1.5,
        },
    ));
    desc.camera = CameraDesc {
        eye: Vec3::new(0.0, -8.0, 3.0),
        look: Vec3::new(0.0, 0.0, 1.0),
        aperture: 0.1,
        ..CameraDesc::default()
    };
    desc.render.width = 40;
    desc.render.height = 30;
    desc.render.samples = 3;
    let one = render_desc(&desc, 1);
    let two = render_desc(&desc, 2);
    let bits = |img: &stochray::image_io::RgbImage| {
        img.pixels
            .iter()
            .flat_map(|c| [c.x.to_bits(), c.y.to_bits(), c.z.to_bits()])
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&one), bits(&two));
    // And the image is not trivially constant (the test would pass on a black image).
    let distinct: std::collections::HashSet<u32> =
        one.pixels.iter().map(|c| c.x.to_bits()).collect();
    assert!(distinct.len() > 100);
}
