//! Analytic checks of soft shadows: an unoccluded extended light acts
//! as the point light at its centre; a sphere light half-hidden by an opaque wall
//! is dimmed by exactly the visible fraction of the cone it subtends; the
//! penumbra narrows to a hard edge as the radius goes to zero.

mod common;

use common::*;
use stochray::math::Vec3;
use stochray::scene::description::*;

fn lit_floor_scene(kind: LightKind) -> SceneDescription {
    let mut desc = SceneDescription::default();
    let grey = diffuse_surface(&mut desc, 1.0);
    desc.objects.push(floor(grey));
    desc.lights.push(light(1.0, kind));
    desc.camera = top_view(Vec3::ZERO, 20.0, 60.0);
    desc.render.width = 32;
    desc.render.height = 32;
    desc.render.samples = 4;
    desc
}

#[test]
fn unoccluded_extended_light_equals_point_light_at_its_centre() {
    let centre = Vec3::new(1.0, -2.0, 6.0);
    let point = render_desc(&lit_floor_scene(LightKind::Point { position: centre }), 2);
    let extended = render_desc(
        &lit_floor_scene(LightKind::Extended {
            position: centre,
            radius: 2.5,
        }),
        2,
    );
    // Nothing can hide the light from the floor, so the light's sample point never
    // matters: the images are equal exactly, not merely within noise.
    assert_eq!(point.pixels, extended.pixels);
}

#[test]
fn floor_under_a_light_is_lit_by_cosine_without_falloff() {
    // One unjittered sample per pixel: each pixel is the shading of one known point.
    let centre = Vec3::new(0.0, 0.0, 5.0);
    let mut desc = lit_floor_scene(LightKind::Extended {
        position: centre,
        radius: 1.0,
    });
    desc.render.samples = 1;
    desc.render.jitter = false;
    desc.ambient = stochray::math::Color::ZERO;
    let image = render_desc(&desc, 1);
    let (w, h) = (desc.render.width, desc.render.height);
    // The screen is 2·20·tan(30°) wide at the floor; as in Rayshade, pixel i
    // is centred on screen position i and its one unjittered sample sits at its
    // corner, (i − ½)/w of the screen.
    let half = 20.0 * 30f32.to_radians().tan();
    for (px, py) in [(16u32, 16u32), (0, 0), (31, 5), (7, 29)] {
        let x = -half + 2.0 * half * (px as f32 - 0.5) / w as f32;
        let y = half - 2.0 * half * (py as f32 - 0.5) / h as f32;
        let to_light = centre - Vec3::new(x, y, 0.0);
        let expected = to_light.z / to_light.length();
        let got = image.pixels[(py * w + px) as usize].x;
        assert!(
            (got - expected).abs() < 1e-4,
            "pixel ({px},{py}): {got} vs {expected}"
        );
    }
}

/// Solid angle of the part of a cone (half-angle `alpha`) beyond a plane through
/// its apex, when the cone's axis makes angle `beta` (0 ≤ β ≤ α) with the plane
/// on the other side. β = 0 gives half the cap, β = α nothing.
fn cap_beyond_plane(alpha: f64, beta: f64) -> f64 {
    2.0 * (beta.sin() / alpha.sin()).clamp(-1.0, 1.0).acos()
        - 2.0 * alpha.cos() * (beta.tan() / alpha.tan()).clamp(-1.0, 1.0).acos()
}

/// The same solid angle by brute-force quadrature over the cap, as a check on the formula.
fn cap_beyond_plane_numerically(alpha: f64, beta: f64) -> f64 {
    use std::f64::consts::PI;
    // Plane x = 0; the axis a = (−sin β, 0, cos β) leans to the x < 0 side; the
    // frame e1 = (cos β, 0, sin β), e2 = y completes it. Measure the cap's part with x > 0.
    let (n_theta, n_phi) = (2000, 2000);
    let (d_theta, d_phi) = (alpha / n_theta as f64, 2.0 * PI / n_phi as f64);
    let mut area = 0.0;
    for i in 0..n_theta {
        let theta = (i as f64 + 0.5) * d_theta;
        let (st, ct) = theta.sin_cos();
        for j in 0..n_phi {
            let phi = (j as f64 + 0.5) * d_phi;
            let x = -ct * beta.sin() + st * phi.cos() * beta.cos();
            if x > 0.0 {
                area += st * d_theta * d_phi;
            }
        }
    }
    area
}

#[test]
fn cap_formula_matches_quadrature() {
    for (alpha, beta) in [(0.3f64, 0.0f64), (0.3, 0.1), (0.2, 0.15), (0.5, 0.45)] {
        let a = cap_beyond_plane(alpha, beta);
        let b = cap_beyond_plane_numerically(alpha, beta);
        assert!(
            (a - b).abs() < 1e-4 * (2.0 * std::f64::consts::PI * (1.0 - alpha.cos())),
            "α={alpha} β={beta}: {a} vs {b}"
        );
    }
}

#[test]
fn wall_hides_the_analytic_fraction_of_a_sphere_light() {
    // Floor z = 0, an opaque wall (a huge polygon) in the plane x = 0, and a sphere
    // light straddling the wall's plane. The point P just on the
    // -x side of the wall sees the light only through directions with x < 0.
    let delta = 1e-3f32;
    let p = Vec3::new(-delta, 0.0, 0.0);
    let centre = Vec3::new(0.8, 0.0, 10.0);
    let radius = 2.0f32;
    let mut desc = SceneDescription::default();
    let grey = diffuse_surface(&mut desc, 1.0);
    desc.ambient = stochray::math::Color::ZERO;
    desc.objects.push(floor(grey));
    desc.objects.push(object(
        ShapeDesc::Polygon {
            vertices: vec![
                Vec3::new(0.0, -1e3, -1.0),
                Vec3::new(0.0, 1e3, -1.0),
                Vec3::new(0.0, 1e3, 1e3),
                Vec3::new(0.0, -1e3, 1e3),
            ],
        },
        grey,
    ));
    desc.lights.push(light(
        1.0,
        LightKind::Extended {
            position: centre,
            radius,
        },
    ));
    // A 1×1 image with a tiny field of view: the pixel sees P and nothing else.
    desc.camera = top_view(p, 1.0, 0.001);
    desc.render.width = 1;
    desc.render.height = 1;
    desc.render.samples = 32; // 1024 light samples, stratified 32×32
    let got = render_desc(&desc, 1).pixels[0].x as f64;

    let to_light = centre - p;
    let dist = to_light.length() as f64;
    let alpha = (radius as f64 / dist).asin();
    let beta = ((centre.x - p.x) as f64 / dist).asin(); // axis elevation toward the wall side
    let cap = 2.0 * std::f64::consts::PI * (1.0 - alpha.cos());
    let visible = cap_beyond_plane(alpha, beta) / cap;
    let cos_theta = to_light.z as f64 / dist;
    let expected = cos_theta * visible;
    // Independent sampling would have σ = sqrt(f(1−f)/1024) ≈ 0.014 of the light;
    // 32×32 strata cut by one straight edge leave ~32 mixed strata, σ ≈ 0.5·√32/1024 ≈ 0.003.
    // 0.01 is three times that: a wrong pdf (e.g. area-uniform on the disc) fails it.
    assert!(
        (0.1..0.6).contains(&visible),
        "the test geometry cuts the light: {visible}"
    );
    assert!(
        (got - expected).abs() < 0.01 * cos_theta,
        "got {got}, expected {expected} (visible {visible})"
    );
}

/// Width in pixels of the ramp from 10% to 90% of full light across a shadow edge.
fn penumbra_width(radius: f32) -> f32 {
    let mut desc = SceneDescription::default();
    let grey = diffuse_surface(&mut desc, 1.0);
    desc.ambient = stochray::math::Color::ZERO;
    desc.objects.push(floor(grey));
    // An opaque half-plane occluder at height 2 covering x < 0.
    desc.objects.push(object(
        ShapeDesc::Polygon {
            vertices: vec![
                Vec3::new(-100.0, -100.0, 2.0),
                Vec3::new(0.0, -100.0, 2.0),
                Vec3::new(0.0, 100.0, 2.0),
                Vec3::new(-100.0, 100.0, 2.0),
            ],
        },
        grey,
    ));
    let kind = if radius > 0.0 {
        LightKind::Extended {
            position: Vec3::new(0.0, 0.0, 10.0),
            radius,
        }
    } else {
        LightKind::Point {
            position: Vec3::new(0.0, 0.0, 10.0),
        }
    };
    desc.lights.push(light(1.0, kind));
    desc.camera = top_view(Vec3::ZERO, 1.9, 90.0); // sees x in [-1.9, 1.9] below the occluder
    desc.render.width = 200;
    desc.render.height = 1;
    desc.render.samples = 8;
    let image = render_desc(&desc, 2);
    let full = image.pixels.iter().map(|c| c.x).fold(0.0f32, f32::max);
    let lit = |i: usize| image.pixels[i].x / full;
    let first_above = |level: f32| (0..200).find(|&i| lit(i) > level).unwrap_or(200) as f32;
    first_above(0.9) - first_above(0.1)
}

#[test]
fn penumbra_shrinks_to_a_hard_edge_as_the_radius_goes_to_zero() {
    let widths: Vec<f32> = [1.0f32, 0.5, 0.25, 0.0]
        .iter()
        .map(|&r| penumbra_width(r))
        .collect();
    // Similar triangles: light at height 10, occluder edge at 2, floor at 0 → the full
    // penumbra is 2R·2/8 = R/2 wide on the floor (26 pixels for R = 1). We check the
    // ordering, the proportionality to R, and the hard-edge limit.
    assert!(
        widths[0] > widths[1] && widths[1] > widths[2] && widths[2] > widths[3],
        "{widths:?}"
    );
    let ratio = widths[0] / widths[1];
    assert!((1.5..2.6).contains(&ratio), "width ∝ radius: {widths:?}");
    assert!(
        widths[3] <= 1.0,
        "a point light's shadow edge is within one pixel: {widths:?}"
    );
}

/// The floor point straight below a glass slab under a point light straight
/// above: lit through the slab (`transp × body`) by default, dark once
/// `shadowtransp` turns shadow transparency off.
fn floor_below_glass(shadowtransp: bool) -> f32 {
    let source = format!(
        "screen 9 9\nsamples 1 nojitter\neyep 0 0 20\nlookp 0 0 0\nup 0 1 0\nfov 5\n\
         {}\nlight 1 point 0 0 10\n\
         surface floor diffuse 0.8 0.8 0.8\n\
         surface glass diffuse 0 0 0 specular 0 0 0 transp 0.5 body 1 1 1 index 1\n\
         plane floor 0 0 0 0 0 1\nbox glass -50 -50 2 50 50 2.5\n",
        if shadowtransp { "shadowtransp" } else { "" }
    );
    let desc = stochray::lang::parse_str(&source, "glass.ray", std::path::Path::new(""))
        .expect("scene parses");
    render_desc(&desc, 1).pixel(4, 4).y
}

#[test]
fn shadowtransp_makes_transparent_objects_cast_opaque_shadows() {
    // Each of the slab's two faces passes transp × body = 0.5: the floor is
    // lit through both (0.25) and seen through both (0.25): 0.8 × 0.25 × 0.25.
    let through = floor_below_glass(false);
    assert!((through - 0.05).abs() < 1e-4, "{through}");
    // Off: the slab blocks the light; only the ambient term is left (0).
    let blocked = floor_below_glass(true);
    assert!(blocked < 1e-4, "{blocked}");
}
