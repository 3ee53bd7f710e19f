//! Animation and motion blur, end to end: a sphere moving during the shutter
//! smears over the distance it travels; a still scene is unchanged by an open
//! shutter; successive frames show objects where `time` and `frame` put them.

use std::path::Path;

use stochray::image_io::RgbImage;
use stochray::render::{render, RenderConfig};
use stochray::scene::animation::FrameTime;
use stochray::scene::build_frame;

const WIDTH: u32 = 128;
const HEIGHT: u32 = 32;
const HALF_FOV_DEGREES: f64 = 22.5;
const EYE_DISTANCE: f64 = 10.0;
const RADIUS: f64 = 0.5;

/// A self-lit white sphere of radius 0.5 on black, seen from (0, -10, 0)
/// looking at the origin, `transforms` after it; `settings` before.
fn scene_source(settings: &str, transforms: &str) -> String {
    format!(
        "screen {WIDTH} {HEIGHT}\nsamples 8\n{settings}\n\
         surface glow ambient 1 1 1 diffuse 0 0 0\n\
         sphere glow {RADIUS} 0 0 0 {transforms}\n"
    )
}

fn render_frame(source: &str, frame: Option<FrameTime>) -> RgbImage {
    let desc = stochray::lang::parse_str(source, "anim.ray", Path::new("")).unwrap();
    let frame = frame.unwrap_or(desc.animation.first());
    let (scene, _) = build_frame(&desc, frame).unwrap();
    render(&scene, &RenderConfig::default(), &|_| {})
        .unwrap()
        .image
}

/// The screen column (in pixels, from the left edge) where the ray in the
/// z = 0 plane through world x on the screen plane y = 0 passes. Pixel c is
/// centred on screen position c (Rayshade's), so it spans [c − ½, c + ½].
fn column_of_screen_x(x: f64) -> f64 {
    let half_width = EYE_DISTANCE * HALF_FOV_DEGREES.to_radians().tan();
    (x + half_width) / (2.0 * half_width) * WIDTH as f64 + 0.5
}

/// The two screen x where the tangents from the eye touch a sphere centred at
/// (c, 0, 0): |x − c| = (r / d) √(x² + d²), solved for the left and right sides.
fn silhouette_screen_x(c: f64) -> (f64, f64) {
    let k = RADIUS / EYE_DISTANCE;
    let d2 = EYE_DISTANCE * EYE_DISTANCE;
    // (x − c)² = k²(x² + d²)  ⇒  (1 − k²)x² − 2cx + c² − k²d² = 0.
    let (a, b, q) = (1.0 - k * k, -2.0 * c, c * c - k * k * d2);
    let root = (b * b - 4.0 * a * q).sqrt();
    ((-b - root) / (2.0 * a), (-b + root) / (2.0 * a))
}

/// The middle row's brightness, column by column (HEIGHT is even: the rows
/// either side of the centre, averaged).
fn middle_row(image: &RgbImage) -> Vec<f64> {
    (0..WIDTH)
        .map(|x| {
            let a = image.pixel(x, HEIGHT / 2 - 1).x as f64;
            let b = image.pixel(x, HEIGHT / 2).x as f64;
            0.5 * (a + b)
        })
        .collect()
}

fn lit_span(row: &[f64]) -> (usize, usize) {
    let first = row.iter().position(|&v| v > 0.0).expect("something lit");
    let last = row.iter().rposition(|&v| v > 0.0).expect("something lit");
    (first, last + 1)
}

#[test]
fn moving_sphere_smears_over_the_distance_it_travels() {
    // From x = -2 to x = 2 while the shutter is open.
    let source = scene_source("shutter 1", "translate (linear(0, -2, 1, 2)) 0 0");
    let row = middle_row(&render_frame(&source, None));
    let (first, last) = lit_span(&row);
    let left = column_of_screen_x(silhouette_screen_x(-2.0).0);
    let right = column_of_screen_x(silhouette_screen_x(2.0).1);
    assert!(
        (first as f64 - left).abs() <= 2.0,
        "smear starts at column {first}, the sphere's start at {left:.1}"
    );
    assert!(
        (last as f64 - right).abs() <= 2.0,
        "smear ends at column {last}, the sphere's end at {right:.1}"
    );
    // The smear is faint: each column is covered only part of the time, at
    // most a sphere's width over the whole travel.
    let peak = row.iter().cloned().fold(0.0, f64::max);
    let (a, b) = silhouette_screen_x(0.0);
    let fraction = (b - a) / 4.0;
    assert!(
        peak < fraction * 1.3 && peak > fraction * 0.7,
        "peak {peak}"
    );
    // And it holds as much light as the sharp sphere: the row's integral is
    // the time average of the silhouette's width, in pixels.
    let average_width: f64 = (0..=100)
        .map(|i| {
            let c = -2.0 + 4.0 * i as f64 / 100.0;
            let (l, r) = silhouette_screen_x(c);
            column_of_screen_x(r) - column_of_screen_x(l)
        })
        .sum::<f64>()
        / 101.0;
    let total: f64 = row.iter().sum();
    assert!(
        (total - average_width).abs() < 0.05 * average_width,
        "row holds {total:.2} pixels of light, the sphere {average_width:.2}"
    );
}

#[test]
fn closed_shutter_freezes_the_motion_at_the_frame_start() {
    let source = scene_source("", "translate (linear(0, -2, 1, 2)) 0 0");
    let row = middle_row(&render_frame(&source, None));
    let (first, last) = lit_span(&row);
    let (l, r) = silhouette_screen_x(-2.0);
    assert!((first as f64 - column_of_screen_x(l)).abs() <= 1.0);
    assert!((last as f64 - column_of_screen_x(r)).abs() <= 1.0);
    // Sharp: the inside is fully lit.
    let centre = column_of_screen_x(-2.0) as usize;
    assert!((row[centre] - 1.0).abs() < 1e-6);
}

#[test]
fn still_scene_is_unchanged_by_an_open_shutter() {
    let still = render_frame(&scene_source("", "translate 1 0 0"), None);
    let open = render_frame(&scene_source("shutter 0.5", "translate 1 0 0"), None);
    // Nothing moves, so the time samples change nothing at all.
    assert_eq!(still.pixels, open.pixels);
    // A time-varying transform that is constant during the shutter too.
    let held = render_frame(
        &scene_source(
            "starttime 5 shutter 0.5",
            "translate (linear(0, 0, 1, 1)) 0 0",
        ),
        None,
    );
    assert_eq!(still.pixels, held.pixels);
}

#[test]
fn frames_show_the_objects_where_time_and_frame_put_them() {
    // Frame k starts at 0.5 + 0.75k; the sphere sits at x = time + frame.
    let source = scene_source(
        "frames 3 starttime 0.5 framelength 0.75",
        "translate (time + frame) 0 0 translate -2 0 0",
    );
    let desc = stochray::lang::parse_str(&source, "anim.ray", Path::new("")).unwrap();
    let frames: Vec<FrameTime> = desc.animation.frame_times().collect();
    assert_eq!(frames.len(), 3);
    for frame in frames {
        let row = middle_row(&render_frame(&source, Some(frame)));
        let (first, last) = lit_span(&row);
        let c = frame.open as f64 + frame.number as f64 - 2.0;
        let (l, r) = silhouette_screen_x(c);
        assert!(
            (first as f64 - column_of_screen_x(l)).abs() <= 1.0
                && (last as f64 - column_of_screen_x(r)).abs() <= 1.0,
            "frame {}: lit {first}..{last}, expected {:.1}..{:.1}",
            frame.number,
            column_of_screen_x(l),
            column_of_screen_x(r)
        );
    }
}

/// The colour seen along `ray` in the first frame of `source` (self-lit
/// surfaces, no lights: no samples are drawn).
fn colour_along(source: &str, ray: &stochray::math::Ray) -> f32 {
    use stochray::sampling::{PatternCache, PixelSampler, SamplerKind};
    use stochray::shading::{Integrator, RayStats, SampleRef};
    let desc = stochray::lang::parse_str(source, "anim.ray", Path::new("")).unwrap();
    let (scene, _) = build_frame(&desc, desc.animation.first()).unwrap();
    let sampler = PixelSampler::new(SamplerKind::Stratified, 0, 0, 1, 1, false);
    let mut cache = PatternCache::default();
    let mut s = SampleRef {
        sampler: &sampler,
        cache: &mut cache,
        index: 0,
    };
    Integrator::new(&scene, true)
        .camera_ray(ray, 0.0, &mut s, &mut RayStats::default())
        .x
}

/// A unit sphere checkered in its list's space (unit cubes, white and
/// black), the list moved by `motion` while the shutter is open.
fn checkered_list(motion: &str) -> String {
    format!(
        "shutter 1\n\
         surface white ambient 1 1 1 diffuse 0 0 0\n\
         surface black ambient 0 0 0 diffuse 0 0 0\n\
         list\n  sphere white 1 0 0 0 texture checker black\nend {motion}\n"
    )
}

#[test]
fn textures_inside_a_moving_object_follow_it_through_the_shutter() {
    use stochray::math::{Ray, Vec3};
    // Object points of the unit sphere in cubes of either parity.
    let odd = Vec3::new(0.3, -(1.0f32 - 0.09 - 0.04).sqrt(), 0.2);
    let even = Vec3::new(-0.3, odd.y, 0.2);
    // (source, object to world at time t) for a slide and a quarter turn.
    let slide = checkered_list("translate (linear(0, 0, 1, 3.3)) 0 0");
    let turn = checkered_list("rotate 0 0 1 (linear(0, 0, 1, 90))");
    let place_slide = |p: Vec3, t: f32| p + Vec3::new(3.3 * t, 0.0, 0.0);
    let place_turn = |p: Vec3, t: f32| {
        let (s, c) = (90.0f32 * t).to_radians().sin_cos();
        Vec3::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z)
    };
    type Placement<'a> = &'a dyn Fn(Vec3, f32) -> Vec3;
    let cases: [(&str, Placement); 2] = [(&slide, &place_slide), (&turn, &place_turn)];
    for (source, place) in cases {
        for (point, expected) in [(odd, 0.0), (even, 1.0)] {
            for time in [0.0f32, 0.15, 0.3, 0.5, 0.7, 0.95] {
                // Straight at the object point from outside, along its normal.
                let target = place(point, time);
                let centre = place(Vec3::ZERO, time);
                let dir = centre - target;
                let ray = Ray {
                    time,
                    ..Ray::new(target - dir * 3.0, dir)
                };
                let seen = colour_along(source, &ray);
                assert!(
                    (seen - expected).abs() < 1e-6,
                    "{source}: at time {time} the object point {point:?} is {seen}, not {expected}"
                );
            }
        }
    }
}

#[test]
fn a_moving_objects_own_texture_stays_in_the_world_as_in_rayshade() {
    use stochray::math::{Ray, Vec3};
    // Rayshade evaluates an object's own textures where it is placed (the
    // world, here): the sphere slides under a checker fixed in the world.
    let source = "shutter 1\n\
         surface white ambient 1 1 1 diffuse 0 0 0\n\
         surface black ambient 0 0 0 diffuse 0 0 0\n\
         sphere white 1 0 0 0 translate (linear(0, 0, 1, 3.3)) 0 0 texture checker black\n";
    let seen: Vec<f32> = [0.0f32, 0.5]
        .iter()
        .map(|&time| {
            // World point (x, −0.93, 0.2) on the sphere, x = 0.3 + 3.3 t:
            // cubes (0, −1, 0) and (1, −1, 0), odd and even.
            let target = Vec3::new(0.3 + 3.3 * time, -0.93, 0.2);
            let ray = Ray {
                time,
                ..Ray::new(target - Vec3::Y * 5.0, Vec3::Y)
            };
            colour_along(source, &ray)
        })
        .collect();
    assert_eq!(seen, vec![0.0, 1.0]);
}
