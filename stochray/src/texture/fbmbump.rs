//! Rayshade's `fbmbump OFFSET SCALE H LAMBDA OCTAVES` (`fbmbump.c`): the
//! normal moves by OFFSET + SCALE × the fractal vector noise
//! ([`super::noise::vector_fbm`]) in every component, and is left
//! unnormalised, as Rayshade leaves it. Its length then scales the diffuse
//! term and bends the mirror direction (Rayshade's shading uses the normal as
//! it comes), which is what makes strong `fbmbump`s speckle white. A later
//! `bump` or `gloss`, or a transform of an enclosing object, renormalises it,
//! as in Rayshade.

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
        *normal += Vec3::splat(self.offset) + disp * self.scale;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fbmbump_adds_offset_and_scaled_vector_fbm_without_normalising() {
        // Scale 0: every component moves by OFFSET, the length grows.
        let shift = FbmBumpTexture::new(0.5, 0.0, 0.5, 2.0, 6);
        let mut n = Vec3::Y;
        shift.apply(&TextureContext::default(), &mut n);
        assert_eq!(n, Vec3::new(0.5, 1.5, 0.5));

        let texture = FbmBumpTexture::new(0.0, 0.4, 0.5, 2.0, 6);
        let mut longer = 0;
        for i in 0..300 {
            let point = Vec3::new(i as f32 * 0.31, 0.7, i as f32 * 0.05);
            let ctx = TextureContext {
                point,
                ..TextureContext::default()
            };
            let mut n = Vec3::Y;
            texture.apply(&ctx, &mut n);
            let expected = Vec3::Y + vector_fbm(point, 0.5, 2.0, 6) * 0.4;
            assert!((n - expected).length() < 1e-6);
            if (n.length() - 1.0).abs() > 0.05 {
                longer += 1;
            }
        }
        assert!(longer > 100, "only {longer} normals changed length");
    }
}
