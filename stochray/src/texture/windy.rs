//! Rayshade's `windy SCALE WINDSCALE CHAOSSCALE BUMPSCALE OCTAVES TSCALE
//! HSCALE OFFSET` (`windy.c`): the shading normal tilts by SCALE times the
//! wind-rippled vector noise of [`super::noise::windy`], and is renormalised.

use super::noise::windy;
use super::TextureContext;
use crate::math::Vec3;

#[derive(Clone, Debug)]
pub struct WindyTexture {
    pub scale: f32,
    pub wind_scale: f32,
    pub chaos_scale: f32,
    pub bump_scale: f32,
    pub octaves: u32,
    pub t_scale: f32,
    pub h_scale: f32,
    pub offset: f32,
}

impl WindyTexture {
    pub fn apply(&self, ctx: &TextureContext, normal: &mut Vec3) {
        let bump = windy(
            ctx.texture_point(),
            self.wind_scale,
            self.chaos_scale,
            self.bump_scale,
            self.octaves,
            self.t_scale,
            self.h_scale,
            self.offset,
        );
        if let Some(n) = (*normal + bump * self.scale).try_normalize() {
            *normal = n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::noise::dnoise3;

    fn texture(chaos_scale: f32, octaves: u32, offset: f32) -> WindyTexture {
        WindyTexture {
            scale: 0.5,
            wind_scale: 1.0,
            chaos_scale,
            bump_scale: 0.3,
            octaves,
            t_scale: 2.0,
            h_scale: 0.5,
            offset,
        }
    }

    #[test]
    fn without_wind_or_octaves_it_is_a_scaled_bump() {
        // chaos scale 0 makes the wind field 1; no octaves leaves the base
        // noise times bump scale, times (1 + offset).
        let t = texture(0.0, 0, 0.5);
        for i in 0..100 {
            let p = Vec3::new(i as f32 * 0.21, 0.4, i as f32 * 0.07);
            let ctx = TextureContext {
                point: p,
                ..TextureContext::default()
            };
            let mut n = Vec3::Z;
            t.apply(&ctx, &mut n);
            let expected = (Vec3::Z + dnoise3(p) * (0.3 * 1.5 * 0.5)).normalize();
            assert!((n - expected).length() < 1e-5, "{n:?} vs {expected:?}");
        }
    }

    #[test]
    fn octaves_add_ripples_and_the_normal_stays_unit() {
        let (plain, rippled) = (texture(1.0, 0, 0.2), texture(1.0, 4, 0.2));
        let mut differ = 0;
        for i in 0..200 {
            let ctx = TextureContext {
                point: Vec3::new(i as f32 * 0.113, i as f32 * 0.029, 0.8),
                ..TextureContext::default()
            };
            let (mut a, mut b) = (Vec3::Z, Vec3::Z);
            plain.apply(&ctx, &mut a);
            rippled.apply(&ctx, &mut b);
            assert!((b.length() - 1.0).abs() < 1e-5);
            differ += ((a - b).length() > 1e-4) as usize;
        }
        assert!(differ > 150, "octaves changed only {differ} of 200 normals");
    }
}
