//! Rayshade's `fbm OFFSET SCALE H LAMBDA OCTAVES THRESH [COLORMAP]`
//! (`fbm.c`): fractional Brownian motion v = [`super::noise::fbm`]; below
//! THRESH the value is OFFSET, above it OFFSET + SCALE·(v − THRESH). That value
//! multiplies the ambient and diffuse colours, or indexes the colour map.

use std::sync::Arc;

use super::colormap::ColorMap;
use super::noise::{fbm, fbm_omega};
use super::{scale_ambient_diffuse, TextureContext};
use crate::math::{Color, Vec3};
use crate::shading::Surface;

#[derive(Clone, Debug)]
pub struct FbmTexture {
    offset: f32,
    scale: f32,
    omega: f32,
    lambda: f32,
    octaves: u32,
    threshold: f32,
    colormap: Option<Arc<ColorMap>>,
}

impl FbmTexture {
    pub fn new(
        offset: f32,
        scale: f32,
        h: f32,
        lambda: f32,
        octaves: u32,
        threshold: f32,
        colormap: Option<Arc<ColorMap>>,
    ) -> FbmTexture {
        FbmTexture {
            offset,
            scale,
            omega: fbm_omega(h, lambda),
            lambda,
            octaves,
            threshold,
            colormap,
        }
    }

    /// The texture's value at `p`, before the colour map.
    pub fn value(&self, p: Vec3) -> f32 {
        let v = fbm(p, self.omega, self.lambda, self.octaves);
        if v < self.threshold {
            self.offset
        } else {
            self.offset + self.scale * (v - self.threshold)
        }
    }

    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface) {
        let value = self.value(ctx.texture_point());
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

    #[test]
    fn fbm_values_respect_offset_and_threshold_and_vary() {
        let texture = FbmTexture::new(0.2, 0.5, 0.5, 2.0, 6, 0.0, None);
        let (mut low, mut high) = (f32::MAX, f32::MIN);
        let mut at_offset = 0;
        for i in 0..5000 {
            let p = Vec3::new(i as f32 * 0.137, (i % 71) as f32 * 0.29, 0.5);
            let v = texture.value(p);
            // fBm of 6 octaves with ω = 1/2 stays within ±2·1.5; offset + scale·that.
            assert!((0.2..=0.2 + 0.5 * 3.0).contains(&v), "{v}");
            if v == 0.2 {
                at_offset += 1;
            }
            low = low.min(v);
            high = high.max(v);
        }
        // About half the points lie below the zero threshold.
        assert!((1500..3500).contains(&at_offset), "{at_offset}");
        assert!(high - low > 0.2, "{low}..{high}");
    }
}
