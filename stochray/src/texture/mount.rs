//! Rayshade's `mount COLORMAP TURBULENCE SLOPE` (`mount.c`): a colour map
//! entry chosen by height — the texture point's z, wavered by
//! TURBULENCE × [`super::noise::chaos`] (7 octaves) and lowered by SLOPE × (1 − n_z)
//! where the surface is steep — multiplies the ambient, diffuse and specular
//! colours. Entry = ⌊256 · height⌋, clamped to the map's 256 entries.

use std::sync::Arc;

use super::colormap::ColorMap;
use super::noise::chaos;
use super::TextureContext;
use crate::math::Vec3;
use crate::shading::Surface;

#[derive(Clone, Debug)]
pub struct MountTexture {
    colormap: Arc<ColorMap>,
    turbulence: f32,
    slope: f32,
}

impl MountTexture {
    pub fn new(colormap: Arc<ColorMap>, turbulence: f32, slope: f32) -> MountTexture {
        MountTexture {
            colormap,
            turbulence,
            slope,
        }
    }

    /// The colour map entry at a point with shading normal `normal`.
    fn entry(&self, point: Vec3, normal: Vec3) -> usize {
        let height = point.z + self.turbulence * chaos(point, 7) - self.slope * (1.0 - normal.z);
        // Rayshade converts to an int (towards zero) and then clamps; a NaN
        // height reads as 0.
        ((height * 256.0) as i64).clamp(0, 255) as usize
    }

    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface, normal: Vec3) {
        let colour = self.colormap.entry(self.entry(ctx.texture_point(), normal));
        surface.ambient *= colour;
        surface.diffuse *= colour;
        surface.specular *= colour;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Color;

    /// Entry i is (i, 0, 255 − i) / 255: the red channel reads the index.
    fn ramp() -> Arc<ColorMap> {
        let text: String = (0..256).map(|i| format!("{i} 0 {}\n", 255 - i)).collect();
        Arc::new(ColorMap::parse(&text, "ramp.map").unwrap())
    }

    fn red_at(texture: &MountTexture, point: Vec3, normal: Vec3) -> f32 {
        let ctx = TextureContext {
            point,
            normal,
            ..TextureContext::default()
        };
        let mut s = Surface {
            ambient: Color::ONE,
            diffuse: Color::ONE,
            specular: Color::ONE,
            ..Surface::default()
        };
        texture.apply(&ctx, &mut s, normal);
        assert_eq!(s.ambient, s.diffuse);
        assert_eq!(s.diffuse, s.specular);
        s.diffuse.x
    }

    #[test]
    fn without_turbulence_the_entry_is_the_height() {
        let flat = MountTexture::new(ramp(), 0.0, 0.0);
        // z = 0.5 on a level surface: entry 128 (⌊0.5 · 256⌋).
        let red = red_at(&flat, Vec3::new(0.3, 0.7, 0.5), Vec3::Z);
        assert!((red - 128.0 / 255.0).abs() < 1e-6, "{red}");
        // Below 0 and above 1 the ends of the map.
        assert_eq!(red_at(&flat, Vec3::new(0.0, 0.0, -3.0), Vec3::Z), 0.0);
        assert_eq!(red_at(&flat, Vec3::new(0.0, 0.0, 7.0), Vec3::Z), 1.0);
    }

    #[test]
    fn slope_lowers_steep_surfaces() {
        let sloped = MountTexture::new(ramp(), 0.0, 0.25);
        // A vertical wall (n_z = 0) at z = 0.5 reads height 0.25: entry 64.
        let red = red_at(&sloped, Vec3::new(0.0, 0.0, 0.5), Vec3::X);
        assert!((red - 64.0 / 255.0).abs() < 1e-6, "{red}");
    }

    #[test]
    fn turbulence_moves_the_entry_by_the_noise() {
        let turbulent = MountTexture::new(ramp(), 0.2, 0.0);
        let mut changed = 0;
        for i in 0..200 {
            let p = Vec3::new(i as f32 * 0.137, i as f32 * 0.051, 0.5);
            let expected = ((p.z + 0.2 * chaos(p, 7)) * 256.0) as i64;
            let red = red_at(&turbulent, p, Vec3::Z);
            assert!((red * 255.0 - expected.clamp(0, 255) as f32).abs() < 1e-3);
            changed += (expected != 128) as usize;
        }
        assert!(
            changed > 150,
            "the noise moved only {changed} of 200 entries"
        );
    }
}
