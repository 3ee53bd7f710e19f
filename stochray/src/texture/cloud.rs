//! Rayshade's `cloud SCALE H LAMBDA OCTAVES CTHRESH LTHRESH TRANSCALE`
//! (`cloud.c`): Gardner's textured ellipsoid, meant for a unit sphere at the
//! origin of its texture space. The fBm value I, brought to [0, 1], sets the
//! transparency transp = 1 − (I − CTHRESH − (LTHRESH − CTHRESH)(1 − limb)) /
//! TRANSCALE, so the cloud thins toward its limb; diffuse is scaled by
//! (1 − transp)(1 − SCALE + SCALE·I) and ambient by (1 − transp).
//!
//! `limb` is 1 where the line of sight passes through the sphere's centre, 0
//! where it grazes the sphere, negative outside (Rayshade's `cloud.c`): with
//! the ray starting at O, |O| = d, in the texture's space (where the cloud is
//! the unit sphere at the origin), cos φ the cosine between the ray and the
//! direction to the centre and cos φ_max = √(d² − 1)/d that of the
//! silhouette, limb = (cos φ − cos φ_max)/(1 − cos φ_max). A ray that starts
//! inside the sphere sees it fully transparent. Without a ray direction in
//! the context the centre's value 1 is used.
//!
//! Rayshade's normalisation divides by 1/(1 − β) with β = 1 + 2H, a negative
//! number: I = 1/2 − H·fBm. stochray keeps that, so that cloud parameters of
//! Rayshade scenes give the same clouds.

use super::noise::{fbm, fbm_omega};
use super::TextureContext;
use crate::math::{Color, Vec3};
use crate::shading::Surface;

#[derive(Clone, Debug)]
pub struct CloudTexture {
    scale: f32,
    omega: f32,
    lambda: f32,
    octaves: u32,
    cthresh: f32,
    range: f32,
    transcale: f32,
    max_value: f32,
}

impl CloudTexture {
    /// The caller checks that `transcale` ≠ 0.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scale: f32,
        h: f32,
        lambda: f32,
        octaves: u32,
        cthresh: f32,
        lthresh: f32,
        transcale: f32,
    ) -> CloudTexture {
        let beta = 1.0 + 2.0 * h;
        CloudTexture {
            scale,
            omega: fbm_omega(h, lambda),
            lambda,
            octaves,
            cthresh,
            range: lthresh - cthresh,
            transcale,
            max_value: 1.0 / (1.0 - beta),
        }
    }

    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface) {
        let limb = if ctx.ray_dir == Vec3::ZERO {
            1.0
        } else {
            match limb_factor(ctx.ray_origin, ctx.ray_dir) {
                Some(limb) => limb,
                None => {
                    // The ray starts inside the cloud sphere (Rayshade: clear).
                    surface.transp = 1.0;
                    surface.ambient = Color::ZERO;
                    surface.diffuse = Color::ZERO;
                    return;
                }
            }
        };
        self.apply_with_limb(ctx, limb, surface);
    }

    pub fn apply_with_limb(&self, ctx: &TextureContext, limb: f32, surface: &mut Surface) {
        let raw = fbm(ctx.texture_point(), self.omega, self.lambda, self.octaves);
        let intensity = ((self.max_value + raw) * 0.5 / self.max_value).clamp(0.0, 1.0);
        let transp = 1.0 - (intensity - self.cthresh - self.range * (1.0 - limb)) / self.transcale;
        let transp = if transp.is_nan() {
            1.0
        } else {
            transp.clamp(0.0, 1.0)
        };
        surface.transp = transp;
        let opacity = 1.0 - transp;
        surface.diffuse *= opacity * (1.0 - self.scale + self.scale * intensity);
        surface.ambient *= opacity;
    }
}

/// How far Rayshade's cloud sphere (the unit sphere at the origin) is from its
/// limb along the ray from `origin` in direction `dir` (any length): 1 through
/// the centre, 0 grazing, negative outside; `None` if the ray starts inside
/// (|origin|² < 1 + ε, Rayshade's test).
///
/// (cos φ − cos φ_max)/(1 − cos φ_max) loses every digit in f32 for a far eye,
/// where both cosines are within 1e-7 of 1. The same quantity, written
/// 1 − (1 − cos φ)/(1 − cos φ_max) with 1 − cos φ = sin²φ/(1 + cos φ) and
/// 1 − cos φ_max = (1/d²)/(1 + cos φ_max), is 1 − b²(1 + cos φ_max)/(1 + cos φ),
/// b = |O × dir| the ray's distance from the centre: no cancellation.
#[inline]
pub fn limb_factor(origin: Vec3, dir: Vec3) -> Option<f32> {
    const INSIDE_EPSILON: f32 = 1e-5;
    let dir = dir.try_normalize()?;
    let d_squared = origin.dot(origin);
    if d_squared < 1.0 + INSIDE_EPSILON {
        return None;
    }
    let d = d_squared.sqrt();
    let cos_phi = -origin.dot(dir) / d;
    let cos_phi_max = (d_squared - 1.0).sqrt() / d;
    let b_squared = origin.cross(dir).length_squared();
    Some(1.0 - b_squared * (1.0 + cos_phi_max) / (1.0 + cos_phi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rayshade's limb factor as `cloud.c` writes it, in f64.
    fn limb_as_rayshade_writes_it(origin: [f64; 3], dir: [f64; 3]) -> f64 {
        let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        let dir = dir.map(|c| c / len);
        let d_squared = origin.iter().map(|c| c * c).sum::<f64>();
        let d = d_squared.sqrt();
        let beta = (d_squared - 1.0).sqrt() / d;
        let alpha = -(origin[0] * dir[0] + origin[1] * dir[1] + origin[2] * dir[2]) / d;
        (alpha - beta) / (1.0 - beta)
    }

    fn lit() -> Surface {
        Surface {
            ambient: Color::ONE,
            diffuse: Color::ONE,
            ..Surface::default()
        }
    }

    #[test]
    fn limb_factor_is_one_through_the_centre_zero_at_the_silhouette() {
        let eye = Vec3::new(0.0, 0.0, -5.0);
        assert!((limb_factor(eye, Vec3::Z).unwrap() - 1.0).abs() < 1e-6);
        // The tangent from (0, 0, -5): sin φ_max = 1/5.
        let sin = 0.2f32;
        let tangent = Vec3::new(sin, 0.0, (1.0 - sin * sin).sqrt());
        assert!(limb_factor(eye, tangent).unwrap().abs() < 1e-5);
        // Halfway in angle, against Rayshade's own expression.
        let half = (0.5 * sin.asin()).sin();
        let dir = Vec3::new(half, 0.0, (1.0 - half * half).sqrt());
        let expected =
            limb_as_rayshade_writes_it([0.0, 0.0, -5.0], [dir.x as f64, 0.0, dir.z as f64]);
        assert!(
            (limb_factor(eye, dir).unwrap() as f64 - expected).abs() < 1e-5,
            "{expected}"
        );
        assert!(expected > 0.6 && expected < 0.8, "{expected}");
        // A far eye: the cancellation-free form keeps its digits; limb → 1 − b².
        let far = Vec3::new(0.0, 0.0, -2000.0);
        let b = 0.6f32;
        let towards = Vec3::new(b, 0.0, 2000.0);
        let limb = limb_factor(far, towards).unwrap();
        assert!((limb - (1.0 - b * b)).abs() < 1e-3, "{limb}");
        // Inside the sphere there is no limb.
        assert_eq!(limb_factor(Vec3::new(0.0, 0.5, 0.0), Vec3::X), None);
    }

    #[test]
    fn transparency_follows_rayshades_formula_at_two_angles() {
        // No clamping for these thresholds: transp = 1 − (I − 0.1 − 0.2 (1 − limb)) / 2.
        let (cthresh, lthresh, transcale) = (0.1f32, 0.3f32, 2.0f32);
        let cloud = CloudTexture::new(0.5, 0.5, 2.0, 4, cthresh, lthresh, transcale);
        let eye = Vec3::new(0.3, -4.0, 0.2);
        let point = Vec3::new(0.1, -0.9, 0.3);
        // Through the centre: the limb factor is 1, as without a ray.
        let mut without_ray = lit();
        cloud.apply(
            &TextureContext {
                point,
                ..TextureContext::default()
            },
            &mut without_ray,
        );
        let mut head_on = lit();
        let ctx = |dir: Vec3| TextureContext {
            point,
            ray_origin: eye,
            ray_dir: dir,
            ..TextureContext::default()
        };
        cloud.apply(&ctx(-eye * 3.0), &mut head_on);
        assert!((head_on.transp - without_ray.transp).abs() < 1e-6);
        assert!(
            head_on.transp > 0.0 && head_on.transp < 1.0,
            "{}",
            head_on.transp
        );
        // The intensity the formula used, recovered from the head-on value.
        let intensity = cthresh + (1.0 - head_on.transp) * transcale;
        for (side, up) in [(0.6f32, 0.0f32), (0.0, 0.8)] {
            let to_centre = -eye;
            let across = Vec3::new(1.0, 0.0, 0.0) * side + Vec3::Z * up;
            let dir = to_centre + across;
            let limb = limb_as_rayshade_writes_it(
                [eye.x as f64, eye.y as f64, eye.z as f64],
                [dir.x as f64, dir.y as f64, dir.z as f64],
            ) as f32;
            assert!(limb < 0.95 && limb > 0.0, "{limb}");
            let mut s = lit();
            cloud.apply(&ctx(dir), &mut s);
            let expected =
                1.0 - (intensity - cthresh - (lthresh - cthresh) * (1.0 - limb)) / transcale;
            assert!(
                (s.transp - expected).abs() < 1e-4,
                "limb {limb}: {} vs {expected}",
                s.transp
            );
            assert!(s.transp > head_on.transp);
            // Ambient by the opacity, diffuse also by 1 − SCALE + SCALE·I.
            assert!((s.ambient.x - (1.0 - s.transp)).abs() < 1e-5);
            let diffuse = (1.0 - s.transp) * (1.0 - 0.5 + 0.5 * intensity);
            assert!((s.diffuse.x - diffuse).abs() < 1e-4);
        }
    }

    #[test]
    fn a_ray_from_inside_the_cloud_sees_it_clear() {
        let cloud = CloudTexture::new(0.5, 0.5, 2.0, 4, 0.0, 0.1, 0.1);
        let mut s = lit();
        let ctx = TextureContext {
            point: Vec3::new(0.0, 0.0, 1.0),
            ray_origin: Vec3::new(0.0, 0.0, 0.5),
            ray_dir: Vec3::Z,
            ..TextureContext::default()
        };
        cloud.apply(&ctx, &mut s);
        assert_eq!(s.transp, 1.0);
        assert_eq!(s.ambient, Color::ZERO);
        assert_eq!(s.diffuse, Color::ZERO);
    }

    #[test]
    fn cloud_transparency_is_in_range_varies_and_thins_at_the_limb() {
        let cloud = CloudTexture::new(0.5, 0.5, 2.0, 4, 0.45, 0.6, 0.1);
        let (mut low, mut high) = (1.0f32, 0.0f32);
        let mut thinner_at_limb = 0;
        for i in 0..2000 {
            let ctx = TextureContext {
                point: Vec3::new(i as f32 * 0.05, (i % 13) as f32 * 0.3, 0.2),
                ..TextureContext::default()
            };
            let fresh = || Surface {
                ambient: Color::ONE,
                diffuse: Color::ONE,
                ..Surface::default()
            };
            let mut centre = fresh();
            cloud.apply(&ctx, &mut centre);
            let mut edge = fresh();
            cloud.apply_with_limb(&ctx, 0.0, &mut edge);
            for s in [&centre, &edge] {
                assert!((0.0..=1.0).contains(&s.transp));
                assert!((s.ambient.x - (1.0 - s.transp)).abs() < 1e-6);
            }
            assert!(edge.transp >= centre.transp);
            if edge.transp > centre.transp {
                thinner_at_limb += 1;
            }
            low = low.min(centre.transp);
            high = high.max(centre.transp);
        }
        assert!(high - low > 0.5, "{low}..{high}");
        assert!(thinner_at_limb > 100, "{thinner_at_limb}");
    }
}
