//! Rayshade's `fbmbump OFFSET SCALE H LAMBDA OCTAVES` (`fbmbump.c`): the
//! normal moves by OFFSET + SCALE × the fractal vector noise
//! ([`super::noise::vector_fbm`]) in every component. Rayshade leaves the
//! result unnormalised; stochray renormalises it, as every shading normal is.

use super::noise::{fbm_omega, vector_fbm};
use super::TextureContext;
use crate::math::Vec3;

#[derive(Clone, Debug)]
pub struct FbmBumpTexture {
    offset: f32,
    scale: f32,
    omega: f32,
    lambda: f32,
    octaves: u32,
}

impl FbmBumpTexture {
    pub fn new(offset: f32, scale: f32, h: f32, lambda: f32, octaves: u32) -> FbmBumpTexture {
        FbmBumpTexture {
            offset,
            scale,
            omega: fbm_omega(h, lambda),
            lambda,
            octaves,
        }
    }

    pub fn apply(&self, ctx: &TextureContext, normal: &mut Vec3) {
        let disp = vector_fbm(ctx.texture_point(), self.omega, self.lambda, self.octaves);
        let tilted = *normal + Vec3::splat(self.offset) + disp * self.scale;
        if let Some(n) = tilted.try_normalize() {
            *normal = n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fbmbump_tilts_the_normal_and_keeps_it_unit() {
        let texture = FbmBumpTexture::new(0.0, 0.4, 0.5, 2.0, 6);
        let (mut total_tilt, mut largest) = (0.0, 0.0f32);
        for i in 0..300 {
            let ctx = TextureContext {
                point: Vec3::new(i as f32 * 0.31, 0.7, i as f32 * 0.05),
                ..TextureContext::default()
            };
            let mut n = Vec3::Y;
            texture.apply(&ctx, &mut n);
            assert!((n.length() - 1.0).abs() < 1e-5);
            total_tilt += 1.0 - n.dot(Vec3::Y);
            largest = largest.max(n.dot(Vec3::Y).clamp(-1.0, 1.0).acos());
        }
        // 1 − cos of a typical tilt of 0.1–0.2 rad is 0.005–0.02.
        assert!(
            total_tilt / 300.0 > 0.003,
            "mean tilt {}",
            total_tilt / 300.0
        );
        assert!(largest > 0.2, "largest tilt {largest} rad");
    }
}
