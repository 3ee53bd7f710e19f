//! Atmospheric effects through the whole pipeline (description → build →
//! render): Rayshade's fog blends each ray's colour toward the fog colour by
//! `1 − 0.5^(d / thinness)`, and a ray that misses (length FAR_AWAY) takes the
//! fog colour exactly.

mod common;

use common::*;
use stochray::math::{Color, Vec3};
use stochray::scene::description::*;

fn floor_scene(effects: Vec<AtmosphereEffect>) -> SceneDescription {
    let mut desc = SceneDescription::default();
    let grey = diffuse_surface(&mut desc, 0.8);
    desc.objects.push(floor(grey));
    desc.lights
        .push(light(1.0, LightKind::Directional { direction: Vec3::Z }));
    // A narrow view: every camera ray is within 0.2% of 20 units long.
    desc.camera = top_view(Vec3::ZERO, 20.0, 6.0);
    desc.render.width = 8;
    desc.render.height = 8;
    desc.render.samples = 2;
    desc.atmosphere.effects = effects;
    desc
}

#[test]
fn fog_at_its_thinness_halves_the_distance_to_the_fog_colour() {
    let fog_colour = Color::new(1.0, 0.0, 0.5);
    let clear = render_desc(&floor_scene(Vec::new()), 2);
    let foggy = render_desc(
        &floor_scene(vec![AtmosphereEffect::Fog {
            color: fog_colour,
            thinness: Color::splat(20.0),
        }]),
        2,
    );
    // Longest ray: to the image corner, 20 / cos(√2 · 3°).
    let longest = 20.0 / (2f32.sqrt() * 3f32.to_radians()).cos();
    let (a_max, a_min) = (0.5, 0.5f32.powf(longest / 20.0));
    for (plain, fogged) in clear.pixels.iter().zip(&foggy.pixels) {
        assert!(plain.x > 0.1, "the floor is lit: {plain:?}");
        for (p, f, c) in [
            (plain.x, fogged.x, fog_colour.x),
            (plain.y, fogged.y, fog_colour.y),
            (plain.z, fogged.z, fog_colour.z),
        ] {
            let lo = (a_max * p + (1.0 - a_max) * c).min(a_min * p + (1.0 - a_min) * c);
            let hi = (a_max * p + (1.0 - a_max) * c).max(a_min * p + (1.0 - a_min) * c);
            assert!(f >= lo - 1e-4 && f <= hi + 1e-4, "{f} not in [{lo}, {hi}]");
        }
    }
}

#[test]
fn the_background_becomes_the_fog_colour() {
    let fog_colour = Color::new(0.25, 0.5, 0.75);
    let mut desc = floor_scene(vec![AtmosphereEffect::Fog {
        color: fog_colour,
        thinness: Color::splat(1000.0),
    }]);
    desc.render.background = Color::ONE;
    // Look up, away from the floor: every ray misses.
    desc.camera.eye = Vec3::new(0.0, 0.0, 1.0);
    desc.camera.look = Vec3::new(0.0, 0.0, 10.0);
    let image = render_desc(&desc, 2);
    for p in &image.pixels {
        assert!((*p - fog_colour).length() < 1e-5, "{p:?}");
    }
}
