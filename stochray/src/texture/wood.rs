//! Rayshade's `wood` (`wood.c`, after Robert Skinner): rings of
//! sin(sin(8·chaos + 7x + 3y)), grain along z, and brown and green layers
//! combined into a colour that multiplies ambient and diffuse.

use super::noise::chaos;
use super::{scale_ambient_diffuse, TextureContext};
use crate::math::{Color, Vec3};
use crate::shading::Surface;

#[derive(Clone, Copy, Debug, Default)]
pub struct WoodTexture;

impl WoodTexture {
    /// The wood colour at `p`, each channel in [0, 1].
    pub fn color(p: Vec3) -> Color {
        let turbulence = chaos(p, 7);
        let rings = (8.0 * turbulence + 7.0 * p.x + 3.0 * p.y).sin().sin().abs();
        let grain = (40.0 * turbulence + 50.0 * p.z).sin().abs();
        let brown_grain = 0.6 * grain + 0.3;
        let green_grain = 0.2 * grain + 0.8;
        let green_channel_grain = 0.15 * grain + 0.85;
        let base = 0.5 * rings.powf(0.3);
        let layer = (0.5 * (rings + 1.0)).powf(0.6);
        let brown = layer * brown_grain;
        let green = layer * green_grain;
        let red = (0.5 * brown + 0.35 * green) * 2.0 * base;
        let blue = (0.25 * brown + 0.35 * green) * 2.0 * base;
        let grn = base * brown.max(green) * green_channel_grain;
        Color::new(red, grn, blue)
    }

    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface) {
        scale_ambient_diffuse(surface, WoodTexture::color(ctx.texture_point()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wood_colours_are_in_range_brownish_and_vary() {
        let (mut low, mut high) = (f32::MAX, f32::MIN);
        for i in 0..3000 {
            let p = Vec3::new(
                i as f32 * 0.011,
                (i % 37) as f32 * 0.05,
                (i % 11) as f32 * 0.3,
            );
            let c = WoodTexture::color(p);
            for channel in [c.x, c.y, c.z] {
                assert!((0.0..=1.0).contains(&channel), "{c:?}");
            }
            // Red dominates blue: brown, not grey or blue.
            assert!(c.x >= c.z, "{c:?}");
            low = low.min(c.x);
            high = high.max(c.x);
        }
        assert!(high - low > 0.3, "{low}..{high}");
    }
}
