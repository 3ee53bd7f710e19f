//! Rayshade's `bump SCALE` (`bump.c`): the shading normal tilts by the vector
//! noise ([`super::noise::dnoise3`]) times SCALE, and is renormalised.

use super::noise::dnoise3;
use super::TextureContext;
use crate::math::Vec3;

#[derive(Clone, Debug)]
pub struct BumpTexture {
    scale: f32,
}

impl BumpTexture {
    pub fn new(scale: f32) -> BumpTexture {
        BumpTexture { scale }
    }

    pub fn apply(&self, ctx: &TextureContext, normal: &mut Vec3) {
        let tilted = *normal + dnoise3(ctx.texture_point()) * self.scale;
        if let Some(n) = tilted.try_normalize() {
            *normal = n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bump_tilts_the_normal_and_keeps_it_unit() {
        let bump = BumpTexture::new(0.5);
        let mut tilted = 0;
        for i in 0..500 {
            let ctx = TextureContext {
                point: Vec3::new(i as f32 * 0.173, i as f32 * 0.071, 1.3),
                normal: Vec3::Z,
                ..TextureContext::default()
            };
            let mut n = Vec3::Z;
            bump.apply(&ctx, &mut n);
            assert!((n.length() - 1.0).abs() < 1e-5);
            if n.dot(Vec3::Z) < 0.999 {
                tilted += 1;
            }
        }
        assert!(tilted > 400, "only {tilted} of 500 normals moved");
        // Zero scale leaves it alone.
        let mut n = Vec3::Z;
        BumpTexture::new(0.0).apply(&TextureContext::default(), &mut n);
        assert_eq!(n, Vec3::Z);
    }
}
