//! Rayshade's `gloss GLOSSINESS` (`gloss.c`): the shading normal tilts by
//! (1 − GLOSSINESS) times a point of the unit disc, in the normal's tangent
//! frame, and is renormalised, so reflections blur.
//!
//! Rayshade draws the disc point from the ray's sample number. The texture
//! interface has no sample number, so stochray hashes the hit point's bits to
//! a disc point (Shirley–Chiu concentric map): every sample of a pixel hits a
//! different point and so gets its own tilt, and the image stays a pure
//! function of (pixel, sample, seed).

use super::TextureContext;
use crate::math::{Vec2, Vec3};
use crate::sampling::rng::{hash3_64, unit_pair};
use crate::sampling::sample_concentric_disk;

#[derive(Clone, Debug)]
pub struct GlossTexture {
    /// Rayshade's `1 − glossiness`: the largest tilt.
    spread: f32,
}

impl GlossTexture {
    pub fn new(glossiness: f32) -> GlossTexture {
        GlossTexture {
            spread: 1.0 - glossiness,
        }
    }

    pub fn apply(&self, ctx: &TextureContext, normal: &mut Vec3) {
        let p = ctx.point;
        let bits = hash3_64(p.x.to_bits(), p.y.to_bits(), p.z.to_bits());
        let (a, b) = unit_pair(bits);
        let disc = sample_concentric_disk(Vec2::new(a, b));
        let (u_axis, v_axis) = normal.orthonormal_basis();
        let tilted = *normal + (u_axis * disc.x + v_axis * disc.y) * self.spread;
        if let Some(n) = tilted.try_normalize() {
            *normal = n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gloss_tilts_within_its_spread() {
        let texture = GlossTexture::new(0.8);
        let max_tilt = 0.2f32.atan();
        let mut moved = 0;
        for i in 0..500 {
            let ctx = TextureContext {
                point: Vec3::new(i as f32 * 0.01, 1.0, 0.0),
                ..TextureContext::default()
            };
            let mut n = Vec3::Z;
            texture.apply(&ctx, &mut n);
            assert!((n.length() - 1.0).abs() < 1e-5);
            let tilt = n.dot(Vec3::Z).clamp(-1.0, 1.0).acos();
            assert!(tilt <= max_tilt + 1e-4, "tilt {tilt}");
            if tilt > 0.01 {
                moved += 1;
            }
        }
        assert!(moved > 450, "{moved}");
        let mut n = Vec3::Z;
        GlossTexture::new(1.0).apply(&TextureContext::default(), &mut n);
        assert_eq!(n, Vec3::Z);
    }
}
