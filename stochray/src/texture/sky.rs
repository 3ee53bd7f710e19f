//! Rayshade's `sky SCALE H LAMBDA OCTAVES CTHRESH LTHRESH` (`sky.c`): fBm
//! mapped from [−m, m] (m = 1/(1 − ω), the largest fBm value) to [0, 1],
//! then ramped from LTHRESH (clear) to CTHRESH (cloud) and raised to SCALE
//! (unless 0). The result I makes the surface opaque where there is cloud:
//! transp = 1 − I, ambient and diffuse × I.

use super::noise::{fbm, fbm_omega};
use super::TextureContext;
use crate::math::Vec3;
use crate::shading::Surface;

#[derive(Clone, Debug)]
pub struct SkyTexture {
    scale: f32,
    omega: f32,
    lambda: f32,
    octaves: u32,
    cthresh: f32,
    lthresh: f32,
}

impl SkyTexture {
    /// The caller checks that `cthresh` ≠ `lthresh`.
    pub fn new(
        scale: f32,
        h: f32,
        lambda: f32,
        octaves: u32,
        cthresh: f32,
        lthresh: f32,
    ) -> SkyTexture {
        SkyTexture {
            scale,
            omega: fbm_omega(h, lambda),
            lambda,
            octaves,
            cthresh,
            lthresh,
        }
    }

    /// Cloud density at `p`, in [0, 1].
    pub fn density(&self, p: Vec3) -> f32 {
        let max = 1.0 / (1.0 - self.omega);
        let raw = fbm(p, self.omega, self.lambda, self.octaves);
        let unit = (max + raw) * 0.5 / max;
        let mut density = ((unit - self.lthresh) / (self.cthresh - self.lthresh)).clamp(0.0, 1.0);
        if self.scale != 0.0 {
            density = density.powf(self.scale);
        }
        if density.is_nan() {
            0.0
        } else {
            density
        }
    }

    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface) {
        let density = self.density(ctx.texture_point());
        surface.transp = 1.0 - density;
        surface.diffuse *= density;
        surface.ambient *= density;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sky_density_is_in_range_and_varies() {
        let sky = SkyTexture::new(1.0, 0.5, 2.0, 6, 0.6, 0.4);
        let (mut clear, mut cloud) = (0, 0);
        for i in 0..4000 {
            let p = Vec3::new(i as f32 * 0.093, (i % 53) as f32 * 0.17, 0.0);
            let d = sky.density(p);
            assert!((0.0..=1.0).contains(&d));
            let mut s = Surface {
                diffuse: Vec3::ONE,
                ..Surface::default()
            };
            sky.apply(
                &TextureContext {
                    point: p,
                    ..TextureContext::default()
                },
                &mut s,
            );
            assert!((s.transp + s.diffuse.x - 1.0).abs() < 1e-6);
            if d == 0.0 {
                clear += 1;
            } else if d == 1.0 {
                cloud += 1;
            }
        }
        assert!(clear > 100 && cloud > 100, "clear {clear}, cloud {cloud}");
    }
}
