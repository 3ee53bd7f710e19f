//! Warps from the unit square to directions and disks, each with its density.
//!
//! Local directions use a frame whose z axis is the distribution's axis; all
//! densities are per unit solid angle (directions) or per unit area (disk).

use std::f32::consts::TAU;

use crate::math::{Vec2, Vec3};

/// An orthonormal frame; `n` is the local z axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub t: Vec3,
    pub b: Vec3,
    pub n: Vec3,
}

impl Frame {
    /// The right-handed frame with z = `n` (a unit vector), built by Duff et al.'s
    /// branch-free method ([`Vec3::orthonormal_basis`]).
    #[inline]
    pub fn from_axis(n: Vec3) -> Frame {
        let (t, b) = n.orthonormal_basis();
        Frame { t, b, n }
    }

    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.t * v.x + self.b * v.y + self.n * v.z
    }

    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.t), v.dot(self.b), v.dot(self.n))
    }
}

/// The unit vector at polar angle θ (given as cos θ and sin θ) and azimuth
/// φ = 2π·`phi_turns` about +z.
#[inline]
fn spherical_direction(cos_theta: f32, sin_theta: f32, phi_turns: f32) -> Vec3 {
    let (sin_phi, cos_phi) = sin_cos_turns(phi_turns);
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}

/// sin and cos of 2π·t, for the azimuths of every warp: about four times
/// cheaper than `f32::sin_cos`, accurate to a few 1e-8 for t in [0, 1].
///
/// The angle is reduced to x ∈ [−π/4, π/4] about the nearest multiple of π/2,
/// where the Taylor series to x¹¹ (sine) and x¹⁰ (cosine) leave a truncation
/// error below (π/4)¹¹/11! ≈ 2e-9 and (π/4)¹²/12! ≈ 1e-10; the result is then
/// rotated back by the quadrant.
#[inline]
pub fn sin_cos_turns(t: f32) -> (f32, f32) {
    // The nearest quadrant by truncation of t·4 + ½ (exact rounding for t ≥ −⅛;
    // below, any integer quadrant is still correct, only less accurate): a
    // conversion, where `f32::round` is a library call on baseline x86-64.
    let quadrant = (t * 4.0 + 0.5) as i32 as f32;
    let x = (t - quadrant * 0.25) * TAU;
    let x2 = x * x;
    let sin = x
        * (1.0
            + x2 * (-1.0 / 6.0
                + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0)))));
    let cos = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0 + x2 * (-1.0 / 3_628_800.0)))));
    match (quadrant as i32) & 3 {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// Exponents are clamped to [0, 1e30]: negative or NaN exponents mean "no lobe
/// shape" (0), and the cap keeps `e + 1` finite so `ln u / (e + 1)` never
/// becomes ∞/∞.
#[inline]
fn sanitize_exponent(exponent: f32) -> f32 {
    if exponent >= 0.0 {
        exponent.min(1e30)
    } else {
        0.0
    }
}

/// Phong lobe about +z: cos θ = u.x^(1/(e+1)), φ = 2π u.y (the seed report's
/// glossy perturbation; Phong 1975 / Lafortune & Willems 1994 sampling). Its
/// density is [`phong_lobe_pdf`]. Exponent 0 gives the uniform hemisphere
/// (density 1/(2π)), exponent 1 the cosine-weighted hemisphere, and large
/// exponents concentrate about the axis (1e6: within 0.17° for 99% of samples).
///
/// u.x enters as 1 − u.x, uniform on (0, 1] for the [0, 1) inputs of
/// [`crate::sampling::rng::unit_f32`]: the same distribution, but never ln 0, so
/// no input throws a sharp lobe's sample onto the horizon (with e = 1e6 every
/// sample is within 0.33° of the axis). cos θ is computed as exp(ln v / (e+1))
/// and 1 − cos θ with `exp_m1`, so sin θ keeps full relative precision for the
/// tiny angles of huge exponents.
#[inline]
pub fn sample_phong_lobe(u: Vec2, exponent: f32) -> Vec3 {
    // ≤ 0; −∞ only for u.x = 1, which unit inputs never reach.
    let log_cos = (1.0 - u.x).ln() / (sanitize_exponent(exponent) + 1.0);
    let cos_theta = log_cos.exp();
    let one_minus_cos = -log_cos.exp_m1();
    let sin_theta = (one_minus_cos * (1.0 + cos_theta)).max(0.0).sqrt();
    spherical_direction(cos_theta, sin_theta, u.y)
}

/// Density per solid angle of [`sample_phong_lobe`]: (e+1)/(2π) cos^e θ for
/// cos θ > 0, else 0 (the cdf of cos θ is cos^(e+1) θ, and φ is uniform).
#[inline]
pub fn phong_lobe_pdf(cos_theta: f32, exponent: f32) -> f32 {
    if cos_theta <= 0.0 {
        return 0.0;
    }
    let e = sanitize_exponent(exponent);
    (e + 1.0) * (1.0 / TAU) * cos_theta.min(1.0).powf(e)
}

/// Uniform by solid angle over the cone of directions within θmax of +z:
/// cos θ = 1 − u.x (1 − cos θmax), φ = 2π u.y (the solid angle of a cap is
/// 2π(1 − cos θmax), linear in cos θ). `cos_theta_max` is clamped to [−1, 1];
/// −1 gives the whole sphere.
#[inline]
pub fn sample_uniform_cone(u: Vec2, cos_theta_max: f32) -> Vec3 {
    let one_minus_cos_max = 1.0 - cos_theta_max.clamp(-1.0, 1.0);
    let one_minus_cos = u.x * one_minus_cos_max;
    let cos_theta = 1.0 - one_minus_cos;
    // sin²θ = (1 − cos θ)(1 + cos θ): accurate for the tiny cones of far lights.
    let sin_theta = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    spherical_direction(cos_theta, sin_theta, u.y)
}

/// Density per solid angle inside the cone, 1 / (2π (1 − cos θmax)); infinite
/// for a degenerate cone (cos θmax = 1), where the sample is the axis itself.
#[inline]
pub fn uniform_cone_pdf(cos_theta_max: f32) -> f32 {
    1.0 / (TAU * (1.0 - cos_theta_max.clamp(-1.0, 1.0)))
}

/// Shirley & Chiu's concentric map of the unit square onto the unit disk
/// (Shirley & Chiu 1997, "A low distortion map between disk and square", JGT
/// 2(3)), in the form that maps each of the four triangular quadrants of
/// [−1,1]² to a quarter of the disk. Area-preserving up to a constant, so
/// uniform input gives density 1/π; strata stay compact (lens sampling).
#[inline]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let (radius, phi_turns) = concentric_signed_polar(u);
    let (sin_phi, cos_phi) = sin_cos_turns(phi_turns);
    Vec2::new(radius * cos_phi, radius * sin_phi)
}

/// The concentric map as a signed radius in [−1, 1] and an azimuth in turns
/// (in [−⅛, ⅜]; a negative radius points the opposite way).
#[inline]
fn concentric_signed_polar(u: Vec2) -> (f32, f32) {
    let a = 2.0 * u.x - 1.0;
    let b = 2.0 * u.y - 1.0;
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    // φ = π/4 · (b/a), or π/2 − π/4 · (a/b), in turns of 2π.
    if a.abs() > b.abs() {
        (a, 0.125 * (b / a))
    } else {
        (b, 0.25 - 0.125 * (a / b))
    }
}

/// The concentric map in polar form: the unit square to (ρ², φ in turns) of
/// the point [`sample_concentric_disk`] gives, so uniform input gives uniform
/// output on [0, 1)² — the same distribution as the square itself — while a
/// stratum of the square stays a compact patch of the disk. Warps written in
/// polar coordinates (u.x → radius, u.y → azimuth) take this instead of the
/// raw square: their density is unchanged, but a jittered pattern's strata
/// become cells of aspect ≤ 2 about the lobe or cone axis instead of the rings
/// and thin wedges of the polar grid (an 8×8 grid's outer ring is 12 times as
/// long as it is wide), so an edge in the integrand (a shadow border, a
/// reflected silhouette) crosses fewer strata and the estimate varies less.
///
/// ρ² is kept below 1 (at most 1 − 2⁻²⁴) so warps that take ln(1 − u.x) stay
/// finite, as they do for the square's [0, 1) inputs.
#[inline]
pub fn concentric_polar(u: Vec2) -> Vec2 {
    let (radius, phi_turns) = concentric_signed_polar(u);
    // A negative radius is the opposite azimuth; wrap into [0, 1).
    let turns = if radius < 0.0 {
        phi_turns + 0.5
    } else {
        phi_turns
    };
    let turns = if turns < 0.0 { turns + 1.0 } else { turns };
    let turns = if turns >= 1.0 { turns - 1.0 } else { turns };
    Vec2::new((radius * radius).min(1.0 - f32::EPSILON * 0.5), turns)
}

/// The smallest cosine between a folded direction and `side_normal`. Folding
/// guarantees d·n ≥ 0 mathematically; rounding can leave d·n at 0 or a hair
/// below, so such directions are lifted to this angle from the plane (a change
/// confined to a band of solid angle ≈ 2π·1e-5 next to the plane).
pub const MIN_COS_TO_SURFACE: f32 = 1e-5;

/// A direction about unit `axis` distributed by the Phong lobe of `exponent`,
/// never on the wrong side of the surface: the result d satisfies
/// d·side_normal > 0 (`side_normal` is the unit normal on the side the ray must
/// leave to: the incident side for reflection, the far side for refraction).
///
/// A lobe sample that falls on the wrong side is folded back by mirroring it
/// across the surface plane, M(d) = d − 2 (d·n) n. Unlike a rejection loop this
/// costs one sample, keeps the stratification of `u`, and never fails. The fold
/// is an isometry of the sphere, so the density of the result is the lobe
/// density at d plus the lobe density at its mirror image, see
/// [`folded_lobe_pdf`]. The energy that would have gone below the surface goes
/// to the mirrored directions close to the plane, which is how a glossy or
/// frosted surface seen at grazing angles behaves: the highlight is squashed
/// against the surface instead of dimmed.
///
/// Robust to any `axis`: on or below the surface plane (folding makes sampling
/// about `axis` identical in distribution to sampling about its mirror image),
/// non-unit (normalized), or zero/non-finite (replaced by `side_normal`). Huge
/// exponents give the axis itself, folded if needed; exponent 0 gives the
/// uniform hemisphere about the axis before folding. Never returns NaN for a
/// finite unit `side_normal`.
#[inline]
pub fn sample_lobe_about(axis: Vec3, side_normal: Vec3, exponent: f32, u: Vec2) -> Vec3 {
    debug_assert!(
        (side_normal.length() - 1.0).abs() < 1e-3,
        "side_normal must be unit"
    );
    let axis = axis.try_normalize().unwrap_or(side_normal);
    // Compact strata about the lobe's axis (same distribution, less variance).
    let d = Frame::from_axis(axis).to_world(sample_phong_lobe(concentric_polar(u), exponent));
    let cos_to_surface = d.dot(side_normal);
    let d = if cos_to_surface < 0.0 {
        d - side_normal * (2.0 * cos_to_surface)
    } else {
        d
    };
    let cos_to_surface = d.dot(side_normal);
    if cos_to_surface >= MIN_COS_TO_SURFACE {
        return d;
    }
    // Lift a grazing direction off the plane. The tangential part of d has
    // length ≈ 1 here, so the result has cos ≈ MIN_COS_TO_SURFACE > 0.
    let lifted = d + side_normal * (MIN_COS_TO_SURFACE - cos_to_surface);
    lifted.try_normalize().unwrap_or(side_normal)
}

/// Density per solid angle of [`sample_lobe_about`]: for d on the correct side
/// (d·n > 0),
///
/// p(d) = P(d·a) + P(M(d)·a),  M(d) = d − 2 (d·n) n,
///
/// with P the Phong lobe density [`phong_lobe_pdf`] about the (normalized)
/// axis a; 0 on the wrong side. When the whole lobe is above the surface the
/// second term is 0 and this is the plain lobe density. (The lift of
/// directions within [`MIN_COS_TO_SURFACE`] of the plane is ignored.)
#[inline]
pub fn folded_lobe_pdf(d: Vec3, axis: Vec3, side_normal: Vec3, exponent: f32) -> f32 {
    let cos_to_surface = d.dot(side_normal);
    if cos_to_surface <= 0.0 {
        return 0.0;
    }
    let axis = axis.try_normalize().unwrap_or(side_normal);
    let mirrored = d - side_normal * (2.0 * cos_to_surface);
    phong_lobe_pdf(d.dot(axis), exponent) + phong_lobe_pdf(mirrored.dot(axis), exponent)
}

#[cfg(test)]
mod tests {
    #[test]
    fn sin_cos_turns_matches_the_library_everywhere() {
        for i in 0..=100_000 {
            let t = i as f32 / 100_000.0;
            let (s, c) = super::sin_cos_turns(t);
            let (s64, c64) = (f64::from(t) * std::f64::consts::TAU).sin_cos();
            assert!(
                (f64::from(s) - s64).abs() < 3e-7 && (f64::from(c) - c64).abs() < 3e-7,
                "t {t}: {s} {c}"
            );
        }
        // Slightly negative turns (the concentric map's) work too.
        let (s, c) = super::sin_cos_turns(-0.1);
        assert!((s - (-0.1f32 * std::f32::consts::TAU).sin()).abs() < 3e-7);
        assert!((c - (-0.1f32 * std::f32::consts::TAU).cos()).abs() < 3e-7);
    }

    use super::*;
    use crate::sampling::chi2::{PlanarChi2, SphereChi2};
    use crate::sampling::rng::{hash3, unit_f32};
    use std::f32::consts::PI;

    /// Chi-square tests in this module, for the multiple-testing correction.
    const CHI2_TESTS_IN_SUITE: u32 = 16;

    /// A test binned about `frame.n`; `seed` makes the inputs of each test in
    /// the suite independent, as the Šidák correction assumes.
    fn sphere_test(frame: Frame, cos_theta_min: f32, seed: u32) -> SphereChi2 {
        SphereChi2 {
            frame,
            cos_theta_min,
            cos_theta_bins: 24,
            phi_bins: 48,
            samples: 1_000_000,
            seed,
            tests_in_suite: CHI2_TESTS_IN_SUITE,
            ..SphereChi2::default()
        }
    }

    fn random_u(i: u32, salt: u32) -> Vec2 {
        Vec2::new(unit_f32(hash3(i, salt, 1)), unit_f32(hash3(i, salt, 2)))
    }

    #[test]
    fn frame_round_trips_and_maps_z_to_axis() {
        for axis in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::new(0.3, -0.4, 0.866).normalize(),
            Vec3::new(1.0, 1e-7, 0.0).normalize(),
        ] {
            let frame = Frame::from_axis(axis);
            assert!((frame.to_world(Vec3::Z) - axis).length() < 1e-6);
            let v = Vec3::new(0.2, -0.7, 0.5);
            assert!((frame.to_local(frame.to_world(v)) - v).length() < 1e-6);
            assert!((frame.to_world(v).length() - v.length()).abs() < 1e-6);
        }
    }

    #[test]
    fn phong_lobe_matches_its_pdf() {
        for (test, exponent) in [1.0f32, 10.0, 30.0, 200.0].into_iter().enumerate() {
            // Bin the cap that holds all but 0.1% of the lobe finely; cos^(e+1) is the cdf.
            let cos_min = 0.001f32.powf(1.0 / (exponent + 1.0));
            let report = sphere_test(Frame::from_axis(Vec3::Z), cos_min, 100 + test as u32).run(
                |u| sample_phong_lobe(u, exponent),
                |d| phong_lobe_pdf(d.z, exponent),
            );
            assert!(report.passed(), "exponent {exponent}: {report}");
        }
    }

    #[test]
    fn phong_lobe_of_exponent_zero_is_the_uniform_hemisphere() {
        let report = sphere_test(Frame::from_axis(Vec3::Z), -1.0, 200).run(
            |u| sample_phong_lobe(u, 0.0),
            |d| if d.z > 0.0 { 1.0 / TAU } else { 0.0 },
        );
        assert!(report.passed(), "{report}");
    }

    #[test]
    fn phong_pdf_integrates_to_one() {
        // ∫ P dω = 2π ∫₀¹ (e+1)/(2π) c^e dc = 1, by the midpoint rule in cos θ.
        for exponent in [0.0f32, 1.0, 10.0, 200.0] {
            let steps = 200_000;
            let integral: f64 = (0..steps)
                .map(|i| f64::from(phong_lobe_pdf((i as f32 + 0.5) / steps as f32, exponent)))
                .sum::<f64>()
                * std::f64::consts::TAU
                / f64::from(steps);
            assert!(
                (integral - 1.0).abs() < 1e-3,
                "exponent {exponent}: {integral}"
            );
        }
    }

    #[test]
    fn huge_exponents_give_the_axis_and_no_nan() {
        for i in 0..10_000 {
            let u = random_u(i, 3);
            let d = sample_phong_lobe(u, 1e6);
            assert!(d.is_finite() && (d.length() - 1.0).abs() < 1e-5);
            // cos θ ≥ (2⁻²⁴)^(1/(1e6+1)) = 1 − 1.66e-5 for every input.
            assert!(d.z > 1.0 - 1.7e-5, "{d:?}");
            let d = sample_phong_lobe(u, f32::INFINITY);
            assert!(d.is_finite() && d.z > 0.999_99);
            let d = sample_phong_lobe(u, f32::NAN);
            assert!(d.is_finite() && d.z >= 0.0);
        }
        // The corners of the unit square are fine too, and so is u.x = 1,
        // outside the [0, 1) contract (it gives the horizon, not NaN).
        for u in [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, ONE),
            Vec2::new(ONE, 0.5),
            Vec2::new(1.0, 1.0),
        ] {
            for e in [0.0, 1.0, 1e6] {
                let d = sample_phong_lobe(u, e);
                assert!(
                    d.is_finite() && (d.length() - 1.0).abs() < 1e-5 && d.z >= 0.0,
                    "{u:?} {e}: {d:?}"
                );
            }
        }
    }

    #[test]
    fn huge_exponent_keeps_small_angles_accurate() {
        // θ² ≈ 2 (1 − cos θ) ≈ −2 ln(1 − u)/(e+1) for small θ: check sin θ to 1%.
        let (u, e) = (0.75f32, 1e6f32);
        let d = sample_phong_lobe(Vec2::new(u, 0.0), e);
        let expected_theta = (-2.0 * (1.0 - u).ln() / (e + 1.0)).sqrt();
        let sin_theta = (d.x * d.x + d.y * d.y).sqrt();
        assert!(
            (sin_theta / expected_theta - 1.0).abs() < 0.01,
            "{sin_theta} vs {expected_theta}"
        );
    }

    #[test]
    fn uniform_cone_matches_its_pdf() {
        for (test, cos_max) in [0.99f32, 0.9, 0.5, 0.0, -0.6].into_iter().enumerate() {
            let report = sphere_test(Frame::from_axis(Vec3::Z), cos_max, 300 + test as u32).run(
                |u| sample_uniform_cone(u, cos_max),
                |d| {
                    if d.z >= cos_max {
                        uniform_cone_pdf(cos_max)
                    } else {
                        0.0
                    }
                },
            );
            assert!(report.passed(), "cos θmax {cos_max}: {report}");
        }
    }

    #[test]
    fn uniform_cone_stays_inside_and_handles_degenerate_cones() {
        for i in 0..10_000 {
            let u = random_u(i, 4);
            let d = sample_uniform_cone(u, 0.999);
            assert!(d.z >= 0.999 - 1e-6 && (d.length() - 1.0).abs() < 1e-5);
            let axis_only = sample_uniform_cone(u, 1.0);
            assert_eq!(axis_only, Vec3::Z);
            let sphere = sample_uniform_cone(u, -3.0);
            assert!(sphere.is_finite() && (sphere.length() - 1.0).abs() < 1e-5);
        }
        assert_eq!(uniform_cone_pdf(-1.0), 1.0 / (2.0 * TAU));
        assert!(uniform_cone_pdf(1.0).is_infinite());
    }

    #[test]
    fn concentric_polar_is_uniform_on_the_square() {
        let test = PlanarChi2 {
            min: Vec2::new(0.0, 0.0),
            max: Vec2::new(1.0, 1.0),
            x_bins: 40,
            y_bins: 40,
            samples: 1_000_000,
            seed: 78,
            tests_in_suite: CHI2_TESTS_IN_SUITE,
            ..PlanarChi2::default()
        };
        let report = test.run(concentric_polar, |_| 1.0);
        assert!(report.passed(), "{report}");
        for u in [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 0.7),
            Vec2::new(0.999_999, 0.0),
        ] {
            let p = concentric_polar(u);
            assert!(
                (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y),
                "{u:?} -> {p:?}"
            );
        }
    }

    /// The point of the polar disk (ρ², turns) stands for.
    fn disk_point(p: Vec2) -> Vec2 {
        let (sin_phi, cos_phi) = sin_cos_turns(p.y);
        Vec2::new(p.x.sqrt() * cos_phi, p.x.sqrt() * sin_phi)
    }

    #[test]
    fn concentric_strata_estimate_an_edge_with_less_error() {
        // The fraction of the unit disk on one side of a random line, by an 8×8
        // jittered pattern read as polar coordinates directly (the warps' old
        // input) and through `concentric_polar`. Measured: RMS 0.0224 against
        // 0.0182 (19% less); 4000 trials estimate each RMS to about 1.1%, so a
        // 10% margin is several standard errors from either outcome.
        let n = 8u32;
        let trials = 4000u32;
        let (mut polar, mut concentric) = (0.0f64, 0.0f64);
        for t in 0..trials {
            let angle = unit_f32(hash3(t, 91, 0)) * TAU;
            let offset = (unit_f32(hash3(t, 91, 1)) * 1.8 - 0.9) as f64;
            let exact = (offset.acos() - offset * (1.0 - offset * offset).sqrt()) / PI as f64;
            let (sin_a, cos_a) = angle.sin_cos();
            let side = |q: Vec2| f64::from(u8::from(f64::from(q.x * cos_a + q.y * sin_a) > offset));
            let (mut hits_polar, mut hits_concentric) = (0.0, 0.0);
            for k in 0..n * n {
                let j = random_u(t * 64 + k, 92);
                let u = Vec2::new(
                    ((k % n) as f32 + j.x) / n as f32,
                    ((k / n) as f32 + j.y) / n as f32,
                );
                hits_polar += side(disk_point(u));
                hits_concentric += side(disk_point(concentric_polar(u)));
            }
            let spp = f64::from(n * n);
            polar += (hits_polar / spp - exact).powi(2);
            concentric += (hits_concentric / spp - exact).powi(2);
        }
        let (polar, concentric) = (
            (polar / f64::from(trials)).sqrt(),
            (concentric / f64::from(trials)).sqrt(),
        );
        assert!(
            concentric < 0.9 * polar,
            "RMS polar {polar}, concentric {concentric}"
        );
    }

    #[test]
    fn concentric_disk_is_uniform_over_the_disk() {
        let test = PlanarChi2 {
            min: Vec2::new(-1.0, -1.0),
            max: Vec2::new(1.0, 1.0),
            x_bins: 40,
            y_bins: 40,
            samples: 1_000_000,
            seed: 77,
            tests_in_suite: CHI2_TESTS_IN_SUITE,
            ..PlanarChi2::default()
        };
        let report = test.run(sample_concentric_disk, |p| {
            if p.x * p.x + p.y * p.y < 1.0 {
                1.0 / PI
            } else {
                0.0
            }
        });
        assert!(report.passed(), "{report}");
    }

    #[test]
    fn concentric_disk_maps_edges_to_the_circle_and_centre_to_origin() {
        assert_eq!(
            sample_concentric_disk(Vec2::new(0.5, 0.5)),
            Vec2::new(0.0, 0.0)
        );
        for t in [0.0f32, 0.1, 0.37, 0.5, 0.9] {
            for u in [
                Vec2::new(t, 0.0),
                Vec2::new(0.0, t),
                Vec2::new(t, ONE),
                Vec2::new(ONE, t),
            ] {
                let p = sample_concentric_disk(u);
                let r = (p.x * p.x + p.y * p.y).sqrt();
                assert!((r - 1.0).abs() < 1e-5, "{u:?} → radius {r}");
            }
        }
    }
    const ONE: f32 = crate::sampling::rng::ONE_MINUS_EPSILON;

    #[test]
    fn lobe_cut_by_the_surface_matches_the_folded_pdf() {
        // Axes at grazing angles (80° and 88° from the normal, and a wide lobe
        // at 60°) so a large part of the lobe is folded; bin about the normal so the plane is a cell
        // boundary and the wrong side is the tail cell (expected 0).
        let normal = Vec3::new(0.2, -0.3, 0.9).normalize();
        let frame = Frame::from_axis(normal);
        let cases = [(80.0f32, 10.0f32), (88.0, 30.0), (60.0, 1.0)];
        for (test, (degrees, exponent)) in cases.into_iter().enumerate() {
            let theta = degrees.to_radians();
            let axis = frame.to_world(Vec3::new(theta.sin(), 0.0, theta.cos()));
            let report = sphere_test(frame, 0.0, 400 + test as u32).run(
                |u| sample_lobe_about(axis, normal, exponent, u),
                |d| folded_lobe_pdf(d, axis, normal, exponent),
            );
            assert!(
                report.passed(),
                "axis {degrees}°, exponent {exponent}: {report}"
            );
        }
    }

    #[test]
    fn lobe_about_an_axis_below_the_surface_matches_the_folded_pdf() {
        // A refracted direction that rounding put 20° on the wrong side.
        let normal = Vec3::Z;
        let theta = 110f32.to_radians();
        let axis = Vec3::new(theta.sin(), 0.0, theta.cos());
        let report = sphere_test(Frame::from_axis(normal), 0.0, 500).run(
            |u| sample_lobe_about(axis, normal, 5.0, u),
            |d| folded_lobe_pdf(d, axis, normal, 5.0),
        );
        assert!(report.passed(), "{report}");
    }

    #[test]
    fn folded_pdf_integrates_to_one_and_equals_the_lobe_when_uncut() {
        let normal = Vec3::Z;
        let steps = 400;
        for (axis, exponent) in [
            (Vec3::new(1.0, 0.0, 0.2).normalize(), 10.0f32),
            (Vec3::new(1.0, 0.0, 0.0), 3.0),
            (Vec3::new(0.0, 1.0, -0.5).normalize(), 2.0),
        ] {
            // Midpoint rule over the upper hemisphere in (cos θ, φ).
            let mut integral = 0.0f64;
            for i in 0..steps {
                for j in 0..steps {
                    let c = (i as f32 + 0.5) / steps as f32;
                    let phi_turns = (j as f32 + 0.5) / steps as f32;
                    let d = spherical_direction(c, (1.0 - c * c).sqrt(), phi_turns);
                    integral += f64::from(folded_lobe_pdf(d, axis, normal, exponent));
                }
            }
            integral *= std::f64::consts::TAU / f64::from(steps * steps);
            assert!(
                (integral - 1.0).abs() < 2e-3,
                "axis {axis:?}: ∫ = {integral}"
            );
        }
        let axis = Vec3::new(0.0, 0.1, 1.0).normalize();
        let d = Vec3::new(0.1, 0.0, 1.0).normalize();
        // Rounding of the re-normalized axis aside, the uncut lobe is unchanged.
        let folded = folded_lobe_pdf(d, axis, normal, 50.0);
        let plain = phong_lobe_pdf(d.dot(axis), 50.0);
        assert!((folded / plain - 1.0).abs() < 1e-4, "{folded} vs {plain}");
        assert_eq!(folded_lobe_pdf(-d, axis, normal, 50.0), 0.0);
    }

    #[test]
    fn lobe_about_is_never_on_the_wrong_side() {
        let normals = [
            Vec3::Z,
            Vec3::new(-0.48, 0.6, 0.64),
            Vec3::new(0.0, -1.0, 0.0),
        ];
        let mut count = 0u32;
        for (k, &normal) in normals.iter().enumerate() {
            let frame = Frame::from_axis(normal);
            // Axes from the normal itself down through the plane to straight below.
            for degrees in [0.0f32, 45.0, 80.0, 89.9, 90.0, 90.1, 100.0, 135.0, 180.0] {
                let theta = degrees.to_radians();
                let axis = frame.to_world(Vec3::new(theta.sin(), 0.0, theta.cos()));
                for exponent in [0.0f32, 1.0, 10.0, 200.0, 1e6] {
                    for i in 0..7_500 {
                        let u = random_u(i, k as u32 * 1000 + degrees as u32);
                        let d = sample_lobe_about(axis, normal, exponent, u);
                        assert!(d.is_finite(), "NaN for axis {degrees}°, e {exponent}");
                        assert!((d.length() - 1.0).abs() < 1e-4);
                        assert!(
                            d.dot(normal) > 0.0,
                            "axis {degrees}°, e {exponent}: d·n = {}",
                            d.dot(normal)
                        );
                        count += 1;
                    }
                }
            }
        }
        assert!(count >= 1_000_000);
        // Degenerate axes fall back to the normal's lobe.
        for axis in [
            Vec3::ZERO,
            Vec3::new(f32::NAN, 0.0, 0.0),
            Vec3::new(3.0, 0.0, 0.0),
        ] {
            for i in 0..1000 {
                let d = sample_lobe_about(axis, Vec3::Z, 4.0, random_u(i, 9));
                assert!(d.is_finite() && d.z > 0.0);
            }
        }
    }

    #[test]
    fn huge_exponent_about_an_axis_returns_the_axis_or_its_mirror() {
        let axis = Vec3::new(0.6, 0.0, -0.8); // below the plane z = 0
        for i in 0..1000 {
            let d = sample_lobe_about(axis, Vec3::Z, 1e6, random_u(i, 5));
            assert!((d - Vec3::new(0.6, 0.0, 0.8)).length() < 1e-2, "{d:?}");
        }
        let grazing = Vec3::X; // exactly in the plane
        for i in 0..1000 {
            let d = sample_lobe_about(grazing, Vec3::Z, 1e6, random_u(i, 6));
            assert!(d.z > 0.0 && d.x > 0.9999, "{d:?}");
        }
    }

    #[test]
    fn stratified_input_stays_stratified_through_the_fold() {
        // The fold is deterministic and one sample per input, so n² stratified
        // inputs give n² distinct outputs (no rejection, no collapse).
        use crate::sampling::pattern::{PixelSampler, SamplerKind};
        let s = PixelSampler::new(SamplerKind::Stratified, 0, 0, 0, 8, true);
        let axis = Vec3::new(1.0, 0.0, 0.1).normalize();
        let mut outputs: Vec<[u32; 3]> = (0..64)
            .map(|i| {
                let d = sample_lobe_about(axis, Vec3::Z, 10.0, s.sample_2d(i, 0));
                [d.x.to_bits(), d.y.to_bits(), d.z.to_bits()]
            })
            .collect();
        outputs.sort_unstable();
        outputs.dedup();
        assert_eq!(outputs.len(), 64);
    }
}
