//! Rayshade's `blotch MIX SURF` (`blotch.c`): where the solid noise rises
//! above MIX ("the average noise value at a point"), the surface blends toward
//! SURF, all the way where the noise reaches 1.

use super::noise::noise3;
use super::{blend_surfaces, TextureContext};
use crate::shading::Surface;

#[derive(Clone, Debug)]
pub struct BlotchTexture {
    mix: f32,
    other: Surface,
}

impl BlotchTexture {
    pub fn new(mix: f32, other: Surface) -> BlotchTexture {
        BlotchTexture { mix, other }
    }

    /// The weight of the blotch surface at `value` of the noise.
    pub fn weight(&self, value: f32) -> f32 {
        if value > self.mix && self.mix < 1.0 {
            ((value - self.mix) / (1.0 - self.mix)).min(1.0)
        } else {
            0.0
        }
    }

    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface) {
        let weight = self.weight(noise3(ctx.texture_point()));
        blend_surfaces(surface, &self.other, weight);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Color, Vec3};

    #[test]
    fn weight_ramps_from_mix_to_one() {
        let b = BlotchTexture::new(0.2, Surface::default());
        assert_eq!(b.weight(0.1), 0.0);
        assert_eq!(b.weight(0.2), 0.0);
        assert!((b.weight(0.6) - 0.5).abs() < 1e-6);
        assert_eq!(b.weight(1.0), 1.0);
        assert_eq!(b.weight(1.4), 1.0);
    }

    #[test]
    fn blotches_cover_part_of_the_surface() {
        let other = Surface {
            diffuse: Color::ONE,
            ..Surface::default()
        };
        let b = BlotchTexture::new(0.0, other);
        let (mut touched, n) = (0, 2000);
        for i in 0..n {
            let ctx = TextureContext {
                point: Vec3::new(i as f32 * 0.37, (i % 17) as f32 * 0.61, 0.3),
                ..TextureContext::default()
            };
            let mut s = Surface::default();
            b.apply(&ctx, &mut s);
            assert!((0.0..=1.0).contains(&s.diffuse.x));
            if s.diffuse.x > 0.0 {
                touched += 1;
            }
        }
        // Zero-mean noise exceeds 0 about half the time.
        assert!((600..1400).contains(&touched), "{touched} of {n}");
    }
}
