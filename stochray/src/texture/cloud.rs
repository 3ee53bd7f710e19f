//! Rayshade's `cloud SCALE H LAMBDA OCTAVES CTHRESH LTHRESH TRANSCALE`
//! (`cloud.c`): Gardner's textured ellipsoid, meant for a unit sphere at the
//! origin of its texture space. The fBm value I, brought to [0, 1], sets the
//! transparency transp = 1 − (I − CTHRESH − (LTHRESH − CTHRESH)(1 − limb)) /
//! TRANSCALE, so the cloud thins toward its limb; diffuse is scaled by
//! (1 − transp)(1 − SCALE + SCALE·I) and ambient by (1 − transp).
//!
//! `limb` is 1 where the line of sight passes through the sphere's centre and
//! 0 where it grazes the sphere. Rayshade computes it from the ray; the
//! texture interface does not carry the ray yet, so [`CloudTexture::apply`]
//! uses the centre value 1 (no thinning toward the edge) and
//! [`CloudTexture::apply_with_limb`] takes it from a caller that knows it
//! (for an eye far away, limb ≈ (n · view)²).
//!
//! Rayshade's normalisation divides by 1/(1 − β) with β = 1 + 2H, a negative
//! number: I = 1/2 − H·fBm. stochray keeps that, so that cloud parameters of
//! Rayshade scenes give the same clouds.

use super::noise::{fbm, fbm_omega};
use super::TextureContext;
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
        self.apply_with_limb(ctx, 1.0, surface);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Color, Vec3};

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
