//! Precision at every scale: a thin cylinder and a sphere, lit from near the
//! eye, rendered with scene and camera scaled together from 10⁻³ to 10⁶ (the eye
//! 100 scene units away at 2.5 degrees (10⁸ units at the largest scale), as programs that write Rayshade
//! files place it), and the same scene moved 10⁵ units from the origin (and
//! 10⁷ by one `translate`). Each
//! pixel away from a silhouette is checked against its analytic shade
//! `ambient + diffuse · max(0, n·l)`: a missed thin cylinder, speckle from
//! self-intersection (a lit pixel shadowed by its own surface) or a merged
//! silhouette all count as wrong pixels, and there must be none.

use std::path::Path;

use stochray::render::{render, RenderConfig};
use stochray::scene::build_frame;

const SIZE: u32 = 64;
const FOV_DEGREES: f64 = 2.5;
/// The eye's distance from the look point, in scene units.
const EYE_DISTANCE: f64 = 100.0;
const SPHERE: ([f64; 3], f64) = ([-0.9, 0.0, 0.0], 0.8);
/// A vertical cylinder: centre (x, y), radius, z from -3 to 3.
const CYLINDER: ([f64; 2], f64) = ([1.2, 0.0], 0.1);
const CYLINDER_HALF_HEIGHT: f64 = 1.5;
const AMBIENT: f64 = 0.2;
const DIFFUSE: f64 = 0.8;

/// Toward the light: from the eye's side, up and to the right, so that neither
/// object shadows the other where the eye sees it.
fn light_dir() -> [f64; 3] {
    normalize([0.3, -1.0, 0.4])
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = dot(v, v).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Where the shapes are placed: written at their coordinates, or written
/// about the origin in a list that one `translate` moves.
#[derive(Clone, Copy)]
enum Placement {
    Written,
    Translated,
}

fn scene_source(scale: f64, offset: f64, placement: Placement) -> String {
    let s = |v: f64| v * scale;
    let ([sx, sy, sz], sr) = SPHERE;
    let ([cx, cy], cr) = CYLINDER;
    let h = CYLINDER_HALF_HEIGHT;
    let l = light_dir();
    let written = match placement {
        Placement::Written => offset,
        Placement::Translated => 0.0,
    };
    format!(
        "screen {SIZE} {SIZE}\nsamples 4\n\
         eyep {ex} {ey} 0\nlookp {ex} 0 0\nup 0 0 1\nfov {FOV_DEGREES}\n\
         light 1 directional {} {} {}\n\
         surface white ambient {AMBIENT} {AMBIENT} {AMBIENT} diffuse {DIFFUSE} {DIFFUSE} {DIFFUSE}\n\
         name things list\n\
         sphere white {} {} {} {}\n\
         cylinder white {} {} {} {} {} {} {}\n\
         end\n\
         object things translate {} 0 0\n",
        l[0],
        l[1],
        l[2],
        s(sr),
        s(sx) + written,
        s(sy),
        s(sz),
        s(cr),
        s(cx) + written,
        s(cy),
        s(-h),
        s(cx) + written,
        s(cy),
        s(h),
        offset - written,
        ex = offset,
        ey = -s(EYE_DISTANCE),
    )
}

/// The analytic shade of pixel (x, y): the mean over a 16 × 16 grid of rays
/// across it (the renderer's box filter over one pixel), or `None` within a
/// pixel of a silhouette (where sample positions decide the mixture).
/// Computed in the unscaled scene: scaling changes nothing.
fn expected_shade(x: u32, y: u32) -> Option<f64> {
    let half_width = EYE_DISTANCE * (0.5 * FOV_DEGREES).to_radians().tan();
    let pixel = 2.0 * half_width / SIZE as f64;
    let centre = |x: f64, y: f64| {
        // The view is along +y: screen x is world x, screen rows go down world z.
        // The view axis passes through screen position (SIZE/2 + 1/2) (Rayshade's
        // pixel centring, see render::camera).
        let sx = (x - 0.5 * SIZE as f64 - 0.5) * pixel;
        let sz = (0.5 * SIZE as f64 + 0.5 - y) * pixel;
        (sx, sz)
    };
    let (sx, sz) = centre(x as f64 + 0.5, y as f64 + 0.5);
    let margin = pixel;
    let ([cx, _, cz], r) = SPHERE;
    let ([ccx, _], cr) = CYLINDER;
    let h = CYLINDER_HALF_HEIGHT;
    // Rays are nearly parallel (1.25 degrees at most, the shapes in the screen plane): the silhouettes
    // are the orthographic ones to far better than the margin.
    let from_sphere = ((sx - cx).powi(2) + (sz - cz).powi(2)).sqrt();
    let across = sx - ccx;
    if (from_sphere - r).abs() < margin
        || ((across.abs() - cr).abs() < margin && sz.abs() < h + margin)
        || ((sz.abs() - h).abs() < margin && across.abs() < cr + margin)
    {
        return None;
    }
    let l = light_dir();
    let shade_at = |sx: f64, sz: f64| {
        let from_sphere = ((sx - cx).powi(2) + (sz - cz).powi(2)).sqrt();
        if from_sphere < r {
            let n = [
                (sx - cx) / r,
                -(1.0 - (from_sphere / r).powi(2)).sqrt(),
                (sz - cz) / r,
            ];
            return AMBIENT + DIFFUSE * dot(n, l).max(0.0);
        }
        let across = sx - ccx;
        if across.abs() < cr && sz.abs() < h {
            let n = [across / cr, -(1.0 - (across / cr).powi(2)).sqrt(), 0.0];
            return AMBIENT + DIFFUSE * dot(n, l).max(0.0);
        }
        0.0
    };
    let grid = 16;
    let mut sum = 0.0;
    for i in 0..grid {
        for j in 0..grid {
            let (px, pz) = centre(
                x as f64 + (i as f64 + 0.5) / grid as f64,
                y as f64 + (j as f64 + 0.5) / grid as f64,
            );
            sum += shade_at(px, pz);
        }
    }
    Some(sum / (grid * grid) as f64)
}

/// Pixels whose shade is off by more than 0.04 from the analytic one, with
/// the first few for the message.
fn wrong_pixels(
    scale: f64,
    offset: f64,
    placement: Placement,
) -> (usize, Vec<(u32, u32, f64, f64)>) {
    let source = scene_source(scale, offset, placement);
    let desc = stochray::lang::parse_str(&source, "precision.ray", Path::new("")).unwrap();
    let (scene, _) = build_frame(&desc, desc.animation.first()).unwrap();
    let image = render(&scene, &RenderConfig::default(), &|_| {})
        .unwrap()
        .image;
    let mut wrong = Vec::new();
    let mut checked_on_objects = 0;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let Some(expected) = expected_shade(x, y) else {
                continue;
            };
            if expected > 0.0 {
                checked_on_objects += 1;
            }
            let got = image.pixel(x, y).y as f64;
            if (got - expected).abs() > 0.04 {
                wrong.push((x, y, got, expected));
            }
        }
    }
    // The thin cylinder is three pixels wide: its middle column is checked.
    assert!(checked_on_objects > 300, "{checked_on_objects} checked");
    (wrong.len(), wrong.into_iter().take(5).collect())
}

/// Asserts that the scene at each of `exponents`' scales, `offset` from the
/// origin, has no wrong pixel.
fn assert_no_wrong_pixels(
    exponents: std::ops::RangeInclusive<i32>,
    offset: f64,
    placement: Placement,
) {
    for exponent in exponents {
        let (count, first) = wrong_pixels(10f64.powi(exponent), offset, placement);
        assert_eq!(
            count, 0,
            "scale 1e{exponent} at {offset}: {count} wrong pixels, e.g. {first:?}"
        );
    }
}

#[test]
fn thin_shapes_have_no_wrong_pixels_from_1e_minus_3_to_1e6() {
    // At 1e6 the eye is 10⁸ away from shapes of radius 10⁵: rays passing the
    // cylinder once hit it (its quadratic was taken for a linear one).
    assert_no_wrong_pixels(-3..=6, 0.0, Placement::Written);
}

#[test]
fn thin_shapes_far_from_the_origin_have_no_wrong_pixels() {
    // 10⁵ units from the origin: f32 keeps 1/128 of a unit there, a pixel is
    // 0.14 units at scale 1, so scales from 1 up are meaningful.
    assert_no_wrong_pixels(0..=3, 1e5, Placement::Written);
}

#[test]
fn thin_shapes_translated_10_million_units_away_have_no_wrong_pixels() {
    // f32 keeps whole units at 10⁷: written there, these shapes could not
    // even be placed. Moved there by one translate (and the eye at whole
    // numbers), the scene is built about the look point and keeps its digits.
    assert_no_wrong_pixels(-2..=3, 1e7, Placement::Translated);
}

/// A sky sphere of radius `radius` around a small scene, seen from inside
/// looking up, lit by a point light near its centre with a floor plane below
/// the light: every sky pixel faces the light (the light is 10 units off the
/// centre of a sphere 1e6 or more across, so n·l = 1 to within 1e-10), and
/// must be `ambient + diffuse` (0.2 + 0.8 = 1.0, within 0.02 for the 8-bit
/// steps and the tiny n·l drop). Before round 9 a shadow ray from the sky
/// at 1e9 ran past the light by its start offset (500 units there) and met
/// the floor 10 units behind the light: the whole sky was ambient only.
fn sky_pixels_lit(radius: f64) -> (usize, usize) {
    let source = format!(
        "screen 16 12\neyep 0 -10 2\nlookp 0 0 30\nfov 40\n\
         light 1 point 5 -5 10\n\
         surface floor diffuse 0.6 0.6 0.6\n\
         surface skyc ambient 0.2 0.2 0.2 diffuse 0.8 0.8 0.8\n\
         plane floor 0 0 -1 0 0 1\nsphere skyc {radius:e} 0 0 0\n"
    );
    let desc = stochray::lang::parse_str(&source, "sky.ray", Path::new("")).unwrap();
    let (scene, _) = build_frame(&desc, desc.animation.first()).unwrap();
    let image = render(&scene, &RenderConfig::default(), &|_| {})
        .unwrap()
        .image;
    let mut lit = 0;
    for y in 0..12 {
        for x in 0..16 {
            if (image.pixel(x, y).y - 1.0).abs() < 0.02 {
                lit += 1;
            }
        }
    }
    (lit, 16 * 12)
}

#[test]
fn a_sky_sphere_up_to_1e12_is_not_shadowed_by_itself_or_what_lies_behind_the_light() {
    for radius in [1e6, 1e9, 1e12] {
        let (lit, all) = sky_pixels_lit(radius);
        assert_eq!(
            lit, all,
            "sky of radius {radius:e}: {lit} of {all} pixels lit"
        );
    }
}

/// Rayshade's rays search only to its `FAR_AWAY`, 1e14: a sky sphere of
/// radius 1e15 is not drawn (measured on Rayshade 4.0.6: the background
/// there, every pixel as without the sphere), nor one of 2e19, whose radius
/// squared is past f32 (left out with a warning, not refused).
#[test]
fn hits_past_rayshades_far_away_are_misses() {
    for radius in [1e15, 2e19] {
        let (lit, _) = sky_pixels_lit(radius);
        assert_eq!(lit, 0, "sky of radius {radius:e}: {lit} pixels lit");
    }
}

/// Three overlapping balls (a space-filling molecule's atoms) lit from the
/// side so that each shadows its neighbour near where they meet, written in
/// units of `unit`, seen from straight above.
fn atoms_image(unit: f64) -> stochray::image_io::RgbImage {
    let s = |v: f64| v * unit;
    let source = format!(
        "screen 32 32\nsamples 2\neyep 0 0 {}\nlookp 0 0 0\nup 0 1 0\nfov 40\n\
         light 1 directional 1 0.3 0.6\n\
         surface white ambient 0.2 0.2 0.2 diffuse 0.8 0.8 0.8\n\
         sphere white {} {} 0 0\nsphere white {} {} {} {}\nsphere white {} {} {} {}\n",
        s(12.0),
        s(1.6),
        s(-1.2),
        s(1.6),
        s(1.2),
        s(0.3),
        s(0.2),
        s(1.2),
        s(0.2),
        s(1.8),
        s(-0.5),
    );
    let desc = stochray::lang::parse_str(&source, "atoms.ray", Path::new("")).unwrap();
    let (scene, _) = build_frame(&desc, desc.animation.first()).unwrap();
    render(&scene, &RenderConfig::default(), &|_| {})
        .unwrap()
        .image
}

/// A scene in small units is the scene in units of 1, scaled: every pixel
/// must shade alike at 10⁻² and 10⁻³ (Rayshade 4.0.6 draws such a molecule in
/// 10⁻⁴ as in 1: 59.9 dB between its two images). At 10⁻⁴ a few pixels may
/// lighten: Rayshade's shadow rays pass over what lies within 4·10⁻⁵ of their
/// start (a quarter of these atoms' radius), and stochray's do so too, so
/// near the contacts a neighbour's shadow can be passed over, as in
/// Rayshade's own image at that scale; at most 4 of the 1024 pixels (2
/// measured). Before, secondary rays started at least 10⁻⁴ off the surface,
/// more than half an atom's radius at 10⁻⁴, and the shadows near the atoms'
/// contacts were lost: 18 pixels. 0.05 is about 13 of 255 levels: far above
/// the few ulps by which the same rays round differently at another scale,
/// far below a lost shadow (0.8).
#[test]
fn a_molecule_in_small_units_shades_as_in_units_of_one() {
    let reference = atoms_image(1.0);
    for (unit, allowed) in [(1e-2, 0), (1e-3, 0), (1e-4, 4)] {
        let image = atoms_image(unit);
        let mut off = Vec::new();
        for y in 0..32 {
            for x in 0..32 {
                let (a, b) = (reference.pixel(x, y).y, image.pixel(x, y).y);
                if (a - b).abs() > 0.05 {
                    off.push((x, y, a, b));
                }
            }
        }
        assert!(
            off.len() <= allowed,
            "units of {unit:e}: {} pixels differ, e.g. {:?}",
            off.len(),
            &off[..off.len().min(4)]
        );
    }
}
