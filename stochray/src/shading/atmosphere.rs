//! Atmospheric effects of the top medium (Rayshade's `fog.c`, `mist.c`,
//! `fogdeck.c`, `atmosphere.c`): after a ray travelling in "air" is shaded (or
//! misses everything), its colour is blended toward each effect's colour by
//! how much of the light the effect absorbs over the ray's length. Rays inside
//! transparent bodies are not affected (Rayshade: `if (!ray->media && AtmosEffects)`).
//!
//! Transmission over distance `d` through a channel of thinness `t` is
//! Rayshade's `ExpAtten`: `0.5^(d / t)` (so light halves every `t` units),
//! taken as exactly 0 once the exponent `ln ½ · d / t` is below −10, and 0 for
//! `t < EPSILON`. The blend is `c' = a·c + (1 − a)·fog_colour` per channel.

use crate::math::{Color, Ray, Vec3};
use crate::scene::description::{AtmosphereDesc, AtmosphereEffect};
use crate::shading::MediumStack;
use crate::texture::noise::noise3;

/// Rayshade's `FAR_AWAY`: the length given to rays that hit nothing.
pub const FAR_AWAY: f32 = 1.0e14;

/// Rayshade's `EPSILON`.
const EPSILON: f32 = 1.0e-5;

/// The render-ready top medium.
#[derive(Clone, Debug)]
pub struct Atmosphere {
    /// Index of refraction of the top medium.
    pub index: f32,
    /// In the order they are applied (the file's last effect first).
    effects: Vec<AtmosphereEffect>,
}

impl Default for Atmosphere {
    fn default() -> Atmosphere {
        Atmosphere::new(&AtmosphereDesc::default())
    }
}

impl Atmosphere {
    pub fn new(desc: &AtmosphereDesc) -> Atmosphere {
        // Rayshade's parser prepends each effect to its list.
        let effects = desc.effects.iter().rev().copied().collect();
        Atmosphere {
            index: desc.index,
            effects,
        }
    }

    pub fn has_effects(&self) -> bool {
        !self.effects.is_empty()
    }

    /// The colour of a ray that travelled `distance` (infinite on a miss) in
    /// `media` and arrived with `color`: unchanged unless the ray is in the top
    /// medium and there are effects.
    #[inline]
    pub fn apply(&self, ray: &Ray, media: &MediumStack, distance: f32, color: Color) -> Color {
        if self.effects.is_empty() || !media.in_top_medium() {
            return color;
        }
        self.apply_effects(ray, distance, color)
    }

    /// Every effect over the ray's length, without the medium test.
    pub fn apply_effects(&self, ray: &Ray, distance: f32, mut color: Color) -> Color {
        let distance = distance.min(FAR_AWAY);
        let end = ray.at(distance);
        for effect in &self.effects {
            color = apply_effect(effect, ray, end, distance, color);
        }
        color
    }
}

/// Rayshade's `ExpAtten`: the fraction of light left after `distance` through
/// a medium whose transmission halves every `thinness`.
#[inline]
pub fn exp_atten(distance: f32, thinness: f32) -> f32 {
    if thinness < EPSILON {
        return 0.0;
    }
    let exponent = std::f32::consts::LN_2 * -distance / thinness;
    if exponent < -10.0 {
        0.0
    } else {
        exponent.exp()
    }
}

/// `a·c + (1 − a)·fog` per channel, with `a` from each channel's thinness.
#[inline]
fn blend(color: Color, fog: Color, distance: f32, thinness: Color) -> Color {
    let a = Vec3::new(
        exp_atten(distance, thinness.x),
        exp_atten(distance, thinness.y),
        exp_atten(distance, thinness.z),
    );
    color * a + fog * (Vec3::ONE - a)
}

fn apply_effect(
    effect: &AtmosphereEffect,
    ray: &Ray,
    end: Vec3,
    distance: f32,
    color: Color,
) -> Color {
    match *effect {
        AtmosphereEffect::Fog {
            color: fog,
            thinness,
        } => blend(color, fog, distance, thinness),
        AtmosphereEffect::Mist {
            color: fog,
            thinness,
            zero,
            scale,
        } => {
            let density = mist_mean_density(ray.origin.z, end.z, zero, scale);
            blend(color, fog, distance * density, thinness)
        }
        AtmosphereEffect::Fogdeck {
            altitude,
            offset,
            scale,
            chaos_scale,
            octaves,
            color: fog,
            thinness,
        } => {
            // Fog fills the ray from where it crosses z = altitude to its end.
            // Rayshade 4.0.6 skips the ray when `abs(dir.z) < EPSILON` with
            // C's integer `abs`: every ray whose unit direction has |z| < 1,
            // which is all but the vertical ones (the oracle draws no deck on
            // any other ray, whatever its thinness).
            if ray.dir.z.abs() < ray.dir.length() {
                return color;
            }
            let crossing = (altitude - ray.origin.z) / ray.dir.z;
            if crossing < EPSILON || crossing > distance {
                return color;
            }
            let at = ray.at(crossing) * scale;
            let density = offset + chaos_scale * absolute_chaos(at, octaves);
            let thinness = if density < EPSILON {
                // Rayshade's HUGE: no fog where the density vanishes.
                return color;
            } else {
                thinness / density
            };
            blend(color, fog, distance - crossing, thinness)
        }
    }
}

/// Mist's density `exp(zero − z / scale)` averaged over heights `z0..z1`
/// (the ray's), which is what Rayshade multiplies the distance by:
/// `(e^(zero − z0/s) − e^(zero − z1/s)) / ((z1 − z0)/s)`, or the density at
/// `z1` when the ray is level. In f64: a ray that misses ends 10¹⁴ away, and
/// the exponentials would overflow f32 (and their difference turn to NaN).
fn mist_mean_density(z0: f32, z1: f32, zero: f32, scale: f32) -> f32 {
    let inv_scale = 1.0 / f64::from(scale);
    let (z0, z1, zero) = (f64::from(z0), f64::from(z1), f64::from(zero));
    let delta = inv_scale * (z1 - z0);
    let at_end = (zero - z1 * inv_scale).exp();
    let mean = if delta.abs() > f64::from(EPSILON) {
        ((zero - z0 * inv_scale).exp() - at_end) / delta
    } else {
        at_end
    };
    if mean.is_nan() {
        // Both ends infinitely dense: as opaque as a mist gets.
        f32::INFINITY
    } else {
        mean as f32
    }
}

/// Rayshade's `PAChaos`: Σ |noise3(2ⁱp)| / 2ⁱ over `octaves` octaves.
pub fn absolute_chaos(p: Vec3, octaves: u32) -> f32 {
    let mut sum = 0.0;
    let mut amplitude = 1.0;
    let mut q = p;
    for _ in 0..octaves {
        sum += (noise3(q) * amplitude).abs();
        amplitude *= 0.5;
        q *= 2.0;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    fn atmosphere(effects: Vec<AtmosphereEffect>) -> Atmosphere {
        Atmosphere::new(&AtmosphereDesc {
            index: 1.0,
            effects,
        })
    }

    fn fog(color: Color, thinness: Color) -> AtmosphereEffect {
        AtmosphereEffect::Fog { color, thinness }
    }

    fn close(a: f32, b: f32, tolerance: f32) -> bool {
        (a - b).abs() <= tolerance
    }

    #[test]
    fn fog_halves_the_colour_at_the_thinness() {
        // Rayshade: a = exp(ln½ · d / t), so d = t gives exactly one half.
        let a = atmosphere(vec![fog(Color::ZERO, Color::new(2.0, 4.0, 8.0))]);
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        let c = a.apply(&ray, &MediumStack::default(), 4.0, Color::ONE);
        assert!(
            close(c.x, 0.25, 1e-6),
            "two thinnesses: a quarter, got {}",
            c.x
        );
        assert!(close(c.y, 0.5, 1e-6), "one thinness: a half, got {}", c.y);
        assert!(
            close(c.z, 0.5f32.sqrt(), 1e-6),
            "half a thinness, got {}",
            c.z
        );
    }

    #[test]
    fn fog_blends_toward_its_colour() {
        let fog_colour = Color::new(0.8, 0.6, 0.4);
        let a = atmosphere(vec![fog(fog_colour, Color::splat(3.0))]);
        let ray = Ray::new(Vec3::ZERO, Vec3::Y);
        let c = a.apply(&ray, &MediumStack::default(), 3.0, Color::ZERO);
        assert!(close(c.x, 0.4, 1e-6) && close(c.y, 0.3, 1e-6) && close(c.z, 0.2, 1e-6));
    }

    #[test]
    fn a_miss_becomes_the_fog_colour() {
        let fog_colour = Color::new(0.7, 0.7, 0.9);
        let a = atmosphere(vec![fog(fog_colour, Color::splat(1000.0))]);
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        let c = a.apply(&ray, &MediumStack::default(), f32::INFINITY, Color::ONE);
        assert_eq!(c, fog_colour);
    }

    #[test]
    fn attenuation_snaps_to_zero_past_rayshades_cut_off() {
        // ln½ · d / t < −10 ⇔ d / t > 10 / ln 2 ≈ 14.43.
        assert!(exp_atten(14.4, 1.0) > 0.0);
        assert_eq!(exp_atten(14.5, 1.0), 0.0);
        assert_eq!(exp_atten(1.0, 0.0), 0.0, "zero thinness is opaque");
    }

    #[test]
    fn rays_inside_bodies_are_untouched() {
        let a = atmosphere(vec![fog(Color::ZERO, Color::splat(1.0))]);
        let inside = MediumStack::default().pushed(1.5, 1.0);
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(a.apply(&ray, &inside, 10.0, Color::ONE), Color::ONE);
    }

    #[test]
    fn effects_apply_last_first() {
        // Red fog then blue fog in the file: blue is applied first, red last,
        // so over one thinness each the result is ½·(½·1 + ½·blue) + ½·red.
        let red = fog(Color::new(1.0, 0.0, 0.0), Color::splat(1.0));
        let blue = fog(Color::new(0.0, 0.0, 1.0), Color::splat(1.0));
        let a = atmosphere(vec![red, blue]);
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        let c = a.apply(&ray, &MediumStack::default(), 1.0, Color::ZERO);
        assert!(close(c.x, 0.5, 1e-6) && close(c.z, 0.25, 1e-6), "{c:?}");
    }

    #[test]
    fn mist_density_follows_height() {
        // Level ray at height z: distance scaled by exp(zero − z/scale).
        let mist = |z: f32| {
            let a = atmosphere(vec![AtmosphereEffect::Mist {
                color: Color::ZERO,
                thinness: Color::splat(1.0),
                zero: 0.0,
                scale: 2.0,
            }]);
            let ray = Ray::new(Vec3::new(0.0, 0.0, z), Vec3::X);
            a.apply(&ray, &MediumStack::default(), 1.0, Color::ONE).x
        };
        // At z = 0 density 1: one thinness halves. At z = 2·ln 2 density ½.
        assert!(close(mist(0.0), 0.5, 1e-6));
        assert!(close(mist(2.0 * 2f32.ln()), 0.5f32.powf(0.5), 1e-6));
        assert!(mist(10.0) > mist(1.0), "mist thins with height");
    }

    #[test]
    fn mist_on_a_slanted_ray_uses_the_mean_density() {
        // From z = 0 up to z = 1 with scale 1, zero 0: mean of e^(−z) is 1 − e^(−1).
        let mean = mist_mean_density(0.0, 1.0, 0.0, 1.0);
        assert!(close(mean, 1.0 - (-1f32).exp(), 1e-6));
        // Symmetric in the direction of travel.
        assert!(close(mist_mean_density(1.0, 0.0, 0.0, 1.0), mean, 1e-6));
        // A downward miss is infinitely dense, never NaN.
        assert!(!mist_mean_density(0.0, -1e14, 0.0, 1.0).is_nan());
    }

    #[test]
    fn fogdeck_values_are_finite_blends() {
        let fog_colour = Color::new(0.9, 0.8, 0.7);
        let a = atmosphere(vec![AtmosphereEffect::Fogdeck {
            altitude: 1.0,
            offset: 0.2,
            scale: Vec3::splat(0.7),
            chaos_scale: 1.5,
            octaves: 5,
            color: fog_colour,
            thinness: Color::splat(3.0),
        }]);
        let surface = Color::new(0.1, 0.2, 0.3);
        // As in Rayshade 4.0.6, a slanted ray passes the deck untouched ...
        for i in 0..200 {
            let angle = i as f32 * 0.1;
            let dir = Vec3::new(angle.cos(), angle.sin(), -0.5).normalize();
            let ray = Ray::new(Vec3::new(0.0, 0.0, 3.0), dir);
            for distance in [1.0, 5.0, 20.0, f32::INFINITY] {
                let c = a.apply(&ray, &MediumStack::default(), distance, surface);
                assert_eq!(c, surface, "a slanted ray through the deck");
            }
        }
        // ... and a vertical one is fogged from the deck on.
        let down = Ray::new(Vec3::new(0.3, -0.2, 3.0), -Vec3::Z);
        for distance in [1.0, 5.0, 20.0, f32::INFINITY] {
            let c = a.apply(&down, &MediumStack::default(), distance, surface);
            for (v, lo, hi) in [(c.x, 0.1, 0.9), (c.y, 0.2, 0.8), (c.z, 0.3, 0.7)] {
                assert!(v.is_finite() && v >= lo - 1e-6 && v <= hi + 1e-6, "{c:?}");
            }
            if distance == 1.0 {
                // Does not reach the deck (it is 2 away).
                assert_eq!(c, surface);
            } else {
                assert_ne!(c, surface, "{distance} through the deck");
            }
            if distance.is_infinite() {
                assert_eq!(c, fog_colour, "an infinite path through the deck");
            }
        }
        // Level rays never cross the deck.
        let level = Ray::new(Vec3::new(0.0, 0.0, 3.0), Vec3::X);
        assert_eq!(
            a.apply(&level, &MediumStack::default(), 1e6, surface),
            surface
        );
    }

    #[test]
    fn absolute_chaos_is_non_negative_and_bounded() {
        for i in 0..500 {
            let p = Vec3::new(i as f32 * 0.37, i as f32 * 0.11, -(i as f32) * 0.23);
            let v = absolute_chaos(p, 6);
            // Each octave's |noise| is below 1 and the amplitudes sum below 2.
            assert!((0.0..2.0).contains(&v), "{v}");
        }
        assert_eq!(absolute_chaos(Vec3::ONE, 0), 0.0);
    }
}
