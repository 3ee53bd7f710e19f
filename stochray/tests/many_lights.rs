//! Many-light sampling (`--light-samples K`): drawing K lights per hit by their
//! expected contribution must not change the converged image. 64 point lights
//! on an 8×8 grid above a floor, with and without an occluding ball.

mod common;

use common::*;
use stochray::light::{draw_lights, LightSamples};
use stochray::math::{Color, Vec3};
use stochray::render::{render, RenderConfig};
use stochray::scene::description::*;

const GRID: usize = 8;
const HEIGHT: f32 = 6.0;
const INTENSITY: f32 = 1.0 / 64.0;
const BALL_CENTRE: Vec3 = Vec3::new(0.5, 0.0, 2.0);
const BALL_RADIUS: f32 = 1.2;

fn light_positions() -> Vec<Vec3> {
    let mut v = Vec::new();
    for i in 0..GRID {
        for j in 0..GRID {
            v.push(Vec3::new(
                -7.0 + 2.0 * i as f32,
                -7.0 + 2.0 * j as f32,
                HEIGHT,
            ));
        }
    }
    v
}

fn grid_scene(with_ball: bool, size: u32, samples: u32) -> SceneDescription {
    let mut desc = SceneDescription::default();
    let grey = diffuse_surface(&mut desc, 1.0);
    desc.ambient = Color::ZERO;
    desc.objects.push(floor(grey));
    if with_ball {
        desc.objects.push(object(
            ShapeDesc::Sphere {
                center: BALL_CENTRE,
                radius: BALL_RADIUS,
            },
            grey,
        ));
    }
    for p in light_positions() {
        desc.lights
            .push(light(INTENSITY, LightKind::Point { position: p }));
    }
    desc.camera = top_view(Vec3::ZERO, 20.0, 30.0);
    desc.render.width = size;
    desc.render.height = size;
    desc.render.samples = samples;
    desc
}

fn render_with(desc: &SceneDescription, light_samples: LightSamples, seed: u32) -> Vec<Color> {
    let (scene, _) = stochray::scene::build(desc).expect("test scene builds");
    let config = RenderConfig {
        threads: 2,
        seed,
        light_samples,
        ..RenderConfig::default()
    };
    render(&scene, &config, &|_| {})
        .expect("renders")
        .image
        .pixels
}

#[test]
fn without_occluders_drawn_lights_give_the_exact_sum() {
    // The selection weight is the exact unshadowed contribution, so with
    // nothing in the way every draw returns Σ contributions: K = 1 and 2 agree
    // with all 64 lights to rounding, pixel by pixel (a wrong 1/(K·pmf) would not).
    let mut desc = grid_scene(false, 8, 1);
    desc.render.jitter = false;
    let all = render_with(&desc, LightSamples::Every, 0);
    for k in [1, 2] {
        let drawn = render_with(&desc, LightSamples::from_count(k), 0);
        for (a, d) in all.iter().zip(&drawn) {
            assert!((a.x - d.x).abs() < 1e-4 * a.x, "K={k}: {} vs {}", d.x, a.x);
        }
    }
    // And the centre of the floor against the analytic value Σ I·cos θ.
    // Pixel (4,4) is centred on the image centre, and its one unjittered sample
    // sits at its corner, half a pixel left and up of it (Rayshade's rules).
    let centre = Vec3::new(-0.5, 0.5, 0.0) * (2.0 * 20.0 * 15f32.to_radians().tan() / 8.0);
    let expected: f32 = light_positions()
        .iter()
        .map(|&l| INTENSITY * (l - centre).z / (l - centre).length())
        .sum();
    let got = all[4 * 8 + 4].x;
    assert!(
        (got - expected).abs() < 1e-3 * expected,
        "{got} vs {expected}"
    );
}

/// Mean over the image, and over `seeds` renders the standard error of that mean.
fn image_mean(desc: &SceneDescription, light_samples: LightSamples, seeds: u32) -> (f64, f64) {
    let means: Vec<f64> = (0..seeds)
        .map(|seed| {
            let px = render_with(desc, light_samples, seed);
            px.iter().map(|c| c.x as f64).sum::<f64>() / px.len() as f64
        })
        .collect();
    let m = means.iter().sum::<f64>() / seeds as f64;
    let var = means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (seeds - 1) as f64;
    (m, (var / seeds as f64).sqrt())
}

#[test]
fn drawing_lights_does_not_change_the_converged_image() {
    // A ball shadows part of the floor from part of the grid, so shadow rays
    // decide; the images' means over 8 seeds must agree within 4 standard errors
    // (measured, not assumed). The ball's shadow takes 12.5% of the floor's light
    // here (0.667 → 0.583, against a tolerance of about 0.003 at K = 1): an
    // estimator that ignored the shadow rays' results or weighted draws wrongly
    // would fail.
    let desc = grid_scene(true, 12, 4);
    let seeds = 8;
    let (all, se_all) = image_mean(&desc, LightSamples::Every, seeds);
    let unshadowed = image_mean(&grid_scene(false, 12, 4), LightSamples::Every, 1).0;
    for k in [1, 2] {
        let (drawn, se) = image_mean(&desc, LightSamples::from_count(k), seeds);
        let tolerance = 4.0 * (se * se + se_all * se_all).sqrt();
        eprintln!("K={k}: {drawn} ± {se}, all {all} ± {se_all}, unshadowed {unshadowed}");
        assert!(
            (drawn - all).abs() < tolerance,
            "K={k}: mean {drawn} vs {all} (tolerance {tolerance})"
        );
        assert!(
            tolerance < 0.1 * (unshadowed - all),
            "the test is sharp: {tolerance} vs shadow {}",
            unshadowed - all
        );
    }
}

/// Whether the segment from `p` to the light `l` passes through the ball.
fn blocked(p: Vec3, l: Vec3) -> bool {
    let d = l - p;
    let len = d.length();
    let dir = d * (1.0 / len);
    let oc = p - BALL_CENTRE;
    let b = oc.dot(dir);
    let c = oc.length_squared() - BALL_RADIUS * BALL_RADIUS;
    let disc = b * b - c;
    if disc < 0.0 {
        return false;
    }
    let t = -b - disc.sqrt();
    t > 0.0 && t < len
}

#[test]
fn selection_by_contribution_beats_uniform_selection() {
    // At equal shadow-ray count (K = 2 per hit), the per-hit estimator's variance
    // over the draw, summed over floor points across the ball's shadow, with
    // the renderer's own `draw_lights`: by contribution vs uniformly.
    let lights = light_positions();
    let (mut var_contribution, mut var_uniform) = (0.0f64, 0.0f64);
    for xi in 0..24 {
        for yi in 0..24 {
            let p = Vec3::new(-6.0 + 0.5 * xi as f32, -6.0 + 0.5 * yi as f32, 0.0);
            let unshadowed: Vec<f32> = lights
                .iter()
                .map(|&l| INTENSITY * (l - p).z / (l - p).length())
                .collect();
            let true_value: Vec<f32> = lights
                .iter()
                .zip(&unshadowed)
                .map(|(&l, &f)| if blocked(p, l) { 0.0 } else { f })
                .collect();
            let exact: f64 = true_value.iter().map(|&x| x as f64).sum();
            let trials = 256;
            for (weights_uniform, var) in [(false, &mut var_contribution), (true, &mut var_uniform)]
            {
                for t in 0..trials {
                    let u = (t as f32 + 0.5) / trials as f32;
                    let picks = draw_lights(
                        lights.len(),
                        2,
                        u,
                        |i| if weights_uniform { 1.0 } else { unshadowed[i] },
                        |_| true,
                    );
                    let estimate: f64 = picks
                        .as_slice()
                        .iter()
                        .map(|p| (true_value[p.light as usize] * p.weight) as f64)
                        .sum();
                    *var += (estimate - exact).powi(2) / trials as f64;
                }
            }
        }
    }
    let ratio = var_uniform / var_contribution;
    eprintln!("variance ratio uniform/contribution at K = 2: {ratio}");
    // Measured: 2.2 (the grid's cosines vary only about 2.5×, so the gain is
    // modest; it grows with the spread of the lights' contributions).
    assert!(ratio > 1.5, "variance ratio uniform/contribution = {ratio}");
}

/// Lights where a cheap selection weight would most likely go wrong: a
/// shiny, nearly mirror-like floor (specpow 200, little diffuse), a
/// translucent ball lit from behind, spots with soft edges, an area light seen
/// nearly edge-on, an extended and a directional light — 14 lights, so they
/// are drawn.
fn hard_scene() -> SceneDescription {
    use stochray::shading::Surface;
    let mut desc = SceneDescription {
        ambient: Color::ZERO,
        ..SceneDescription::default()
    };
    let shiny = desc.add_surface(NamedSurface {
        name: None,
        surface: Surface {
            diffuse: Color::splat(0.05),
            specular: Color::splat(0.9),
            specpow: 200.0,
            ..Surface::default()
        },
        location: here(),
    });
    let translucent = desc.add_surface(NamedSurface {
        name: None,
        surface: Surface {
            diffuse: Color::new(0.3, 0.5, 0.2),
            specular: Color::splat(0.3),
            specpow: 20.0,
            translucency: 0.8,
            translu_color: Color::new(0.9, 0.4, 0.2),
            translu_exponent: 15.0,
            body: Color::splat(0.6),
            ..Surface::default()
        },
        location: here(),
    });
    desc.objects.push(floor(shiny));
    desc.objects.push(object(
        ShapeDesc::Sphere {
            center: Vec3::new(0.0, 0.0, 1.5),
            radius: 1.5,
        },
        translucent,
    ));
    let mut add = |i: f32, kind| desc.lights.push(light(i, kind));
    for k in 0..6 {
        let a = k as f32 * std::f32::consts::TAU / 6.0;
        add(
            0.15,
            LightKind::Point {
                position: Vec3::new(6.0 * a.cos(), 6.0 * a.sin(), 1.0 + k as f32),
            },
        );
    }
    for k in 0..3 {
        let a = 0.5 + k as f32 * 2.1;
        add(
            0.5,
            LightKind::Spot {
                position: Vec3::new(5.0 * a.cos(), 5.0 * a.sin(), 5.0),
                target: Vec3::new(a.sin(), -a.cos(), 0.0),
                exponent: 4.0,
                cone: Some((10.0, 25.0)),
            },
        );
    }
    // Nearly edge-on to the floor, low: its centre barely lights it.
    add(
        0.3,
        LightKind::Area {
            corner: Vec3::new(-4.0, 4.0, 0.05),
            u_edge: Vec3::new(3.0, 0.0, 0.0),
            u_samples: 4,
            v_edge: Vec3::new(0.0, 0.0, 0.3),
            v_samples: 2,
        },
    );
    add(
        0.2,
        LightKind::Extended {
            position: Vec3::new(0.0, -3.0, 6.0),
            radius: 0.8,
        },
    );
    add(
        0.1,
        LightKind::Directional {
            direction: Vec3::new(-1.0, 0.5, 0.3),
        },
    );
    // Below the floor's plane, behind the ball from the camera: reaches the
    // floor from behind (nothing) and the ball's far side (translucency).
    add(
        0.4,
        LightKind::Point {
            position: Vec3::new(0.0, 0.0, -0.5),
        },
    );
    add(
        0.2,
        LightKind::Point {
            position: Vec3::new(0.0, 4.0, 1.5),
        },
    );
    desc.camera = CameraDesc {
        eye: Vec3::new(0.0, -9.0, 4.0),
        look: Vec3::new(0.0, 0.0, 1.0),
        up: Vec3::Z,
        hfov: 50.0,
        ..CameraDesc::default()
    };
    desc.render.width = 32;
    desc.render.height = 24;
    desc.render.samples = 4;
    desc
}

#[test]
fn drawn_lights_stay_unbiased_where_the_weights_are_hardest() {
    // The mean over seeds of K = 1 (the most selection noise) must equal the
    // every-light render's within 4 standard errors, per channel: a light
    // left out where it contributes (pmf 0 where f > 0) or mis-weighted
    // would shift it.
    let desc = hard_scene();
    assert!(LightSamples::Automatic
        .draws_for(desc.lights.len())
        .is_some());
    let seeds = 24;
    let channel_means = |light_samples| -> Vec<[f64; 3]> {
        (0..seeds)
            .map(|seed| {
                let px = render_with(&desc, light_samples, seed);
                let n = px.len() as f64;
                [
                    px.iter().map(|c| c.x as f64).sum::<f64>() / n,
                    px.iter().map(|c| c.y as f64).sum::<f64>() / n,
                    px.iter().map(|c| c.z as f64).sum::<f64>() / n,
                ]
            })
            .collect()
    };
    let mean_and_se = |v: &[[f64; 3]], c: usize| {
        let m = v.iter().map(|x| x[c]).sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x[c] - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        (m, (var / v.len() as f64).sqrt())
    };
    let all = channel_means(LightSamples::Every);
    let drawn = channel_means(LightSamples::from_count(1));
    for c in 0..3 {
        let (a, se_a) = mean_and_se(&all, c);
        let (d, se_d) = mean_and_se(&drawn, c);
        let tolerance = 4.0 * (se_a * se_a + se_d * se_d).sqrt();
        eprintln!("channel {c}: drawn {d} ± {se_d}, all {a} ± {se_a}");
        assert!(
            (d - a).abs() < tolerance,
            "channel {c}: {d} vs {a} (tolerance {tolerance})"
        );
        // Sharp: the tolerance is a small part of the image's light.
        assert!(tolerance < 0.03 * a, "channel {c}: {tolerance} vs {a}");
    }
}
