//! Rayshade's `marble [COLORMAP]` (`marble.c`): veins from
//! [`super::noise::marble`] along z. The value in [0, 1] multiplies the
//! ambient and diffuse colours, or picks their multiplier from the colour map.

use std::sync::Arc;

use super::colormap::ColorMap;
use super::noise::marble;
use super::{scale_ambient_diffuse, TextureContext};
use crate::math::Color;
use crate::shading::Surface;

#[derive(Clone, Debug)]
pub struct MarbleTexture {
    colormap: Option<Arc<ColorMap>>,
}

impl MarbleTexture {
    pub fn new(colormap: Option<Arc<ColorMap>>) -> MarbleTexture {
        MarbleTexture { colormap }
    }

    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface) {
        let value = marble(ctx.texture_point());
        let factor = match &self.colormap {
            Some(map) => map.lookup(value),
            None => Color::splat(value),
        };
        scale_ambient_diffuse(surface, factor);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    #[test]
    fn marble_scales_ambient_and_diffuse_within_range() {
        let texture = MarbleTexture::new(None);
        let (mut low, mut high) = (1.0f32, 0.0f32);
        for i in 0..2000 {
            let ctx = TextureContext {
                point: Vec3::new(0.3, 0.2, i as f32 * 0.01),
                ..TextureContext::default()
            };
            let mut s = Surface {
                ambient: Color::ONE,
                diffuse: Color::ONE,
                specular: Color::ONE,
                ..Surface::default()
            };
            texture.apply(&ctx, &mut s);
            assert_eq!(s.ambient, s.diffuse);
            assert_eq!(s.specular, Color::ONE);
            low = low.min(s.diffuse.x);
            high = high.max(s.diffuse.x);
        }
        assert!(low >= 0.0 && high <= 1.0);
        assert!(high - low > 0.8, "marble barely varies: {low}..{high}");
    }

    #[test]
    fn a_colour_map_picks_the_multiplier() {
        // A map that is red below the middle and blue above.
        let text: String = (0..256)
            .map(|i| if i < 128 { "255 0 0\n" } else { "0 0 255\n" })
            .collect();
        let map = Arc::new(ColorMap::parse(&text, "rb.map").unwrap());
        let texture = MarbleTexture::new(Some(map));
        for i in 0..200 {
            let ctx = TextureContext {
                point: Vec3::new(0.1, 0.4, i as f32 * 0.05),
                ..TextureContext::default()
            };
            let mut s = Surface {
                diffuse: Color::splat(0.5),
                ..Surface::default()
            };
            texture.apply(&ctx, &mut s);
            let red = marble(ctx.point) < 128.0 / 255.0;
            let expected = if red {
                Color::new(0.5, 0.0, 0.0)
            } else {
                Color::new(0.0, 0.0, 0.5)
            };
            assert_eq!(s.diffuse, expected);
        }
    }
}
