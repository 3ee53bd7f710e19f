//! Solid noise, in the manner of Rayshade's `noise.c` (Robert Skinner's
//! Perlin-style noise) and the sums built on it in `textaux.c`.
//!
//! The lattice noise. Every integer lattice point c carries a value a_c and a
//! gradient g_c, each component uniform in [−1, 1] (Rayshade draws them from a
//! table of 16-bit random numbers; stochray hashes the lattice coordinates
//! straight to 16-bit numbers, so the noise has no period). Near c the noise
//! is the linear function L_c(p) = a_c / 2 + g_c · (p − c), and the eight
//! corners of p's cell are blended with the weights s(f)·s(f)·s(f) of the
//! smoothstep s(t) = t²(3 − 2t). So the noise is zero-mean, about ±0.5 at the
//! lattice points, rarely beyond ±1, and C¹: its gradient is continuous.
//!
//! `dnoise3`, Rayshade's `DNoise3`, is a vector noise used to tilt normals.
//! Rayshade sums three more independent tables; stochray takes the analytic
//! gradient of the lattice noise (a second, independent field), scaled so each
//! component has the spread of [`noise3`]. Being a gradient, the bumps it makes
//! are those of a real height field.
//!
//! Sums of octaves, as `textaux.c` builds them: [`chaos`] (frequency doubling,
//! amplitude halving: Perlin's turbulence without the absolute value), [`fbm`]
//! and [`vector_fbm`] (frequency ×λ, amplitude ×ω per octave, Musgrave's
//! fractional Brownian motion with ω = λ^(−(1+2H)/2)), and [`marble`].

use crate::math::Vec3;

/// Seeds of the two independent fields.
const SCALAR_FIELD: u64 = 0x5EED_0000_0000_0001;
const VECTOR_FIELD: u64 = 0x5EED_0000_0000_0002;

/// Makes the components of [`dnoise3`] as wide as [`noise3`]: the ratio of the
/// root-mean-square of noise3 (≈ 0.29) to that of one gradient component
/// (≈ 0.71), measured over 10⁶ random points (the test
/// `dnoise_components_spread_like_noise` checks it).
const GRADIENT_TO_DNOISE: f32 = 0.41;

/// A well-mixed 64-bit hash of a lattice point (SplitMix64's finaliser over a
/// combination of the coordinates).
#[inline]
fn lattice_hash(ix: i32, iy: i32, iz: i32, seed: u64) -> u64 {
    let mut h = seed
        ^ (ix as u32 as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (iy as u32 as u64)
            .wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
            .rotate_left(21)
        ^ (iz as u32 as u64)
            .wrapping_mul(0x1656_67B1_9E37_79F9)
            .rotate_left(42);
    h ^= h >> 30;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^= h >> 31;
    h
}

/// Four numbers uniform in [−1, 1) from the four 16-bit parts of `h`.
#[inline]
fn lattice_numbers(h: u64) -> [f32; 4] {
    let part = |shift: u32| ((h >> shift) & 0xFFFF) as f32 * (2.0 / 65536.0) - 1.0;
    [part(0), part(16), part(32), part(48)]
}

/// The lattice noise and its gradient at `p`.
#[inline]
fn lattice_noise(p: Vec3, seed: u64) -> (f32, Vec3) {
    let cell = [p.x.floor(), p.y.floor(), p.z.floor()];
    let frac = [p.x - cell[0], p.y - cell[1], p.z - cell[2]];
    // Weight of the upper corner per axis, and its derivative.
    let smooth = frac.map(|t| t * t * (3.0 - 2.0 * t));
    let slope = frac.map(|t| 6.0 * t * (1.0 - t));
    let base = cell.map(|c| c as i32);

    let mut value = 0.0;
    let mut gradient = Vec3::ZERO;
    for corner in 0..8u32 {
        let upper = [corner & 1 != 0, corner & 2 != 0, corner & 4 != 0];
        let mut w = [0.0f32; 3];
        let mut dw = [0.0f32; 3];
        let mut d = [0.0f32; 3];
        for axis in 0..3 {
            if upper[axis] {
                w[axis] = smooth[axis];
                dw[axis] = slope[axis];
                d[axis] = frac[axis] - 1.0;
            } else {
                w[axis] = 1.0 - smooth[axis];
                dw[axis] = -slope[axis];
                d[axis] = frac[axis];
            }
        }
        let h = lattice_hash(
            base[0].wrapping_add(upper[0] as i32),
            base[1].wrapping_add(upper[1] as i32),
            base[2].wrapping_add(upper[2] as i32),
            seed,
        );
        let [a, gx, gy, gz] = lattice_numbers(h);
        let linear = 0.5 * a + gx * d[0] + gy * d[1] + gz * d[2];
        let weight = w[0] * w[1] * w[2];
        value += weight * linear;
        gradient += Vec3::new(
            dw[0] * w[1] * w[2] * linear + weight * gx,
            w[0] * dw[1] * w[2] * linear + weight * gy,
            w[0] * w[1] * dw[2] * linear + weight * gz,
        );
    }
    (value, gradient)
}

/// Rayshade's `Noise3`: scalar solid noise, zero mean, mostly within ±0.7.
#[inline]
pub fn noise3(p: Vec3) -> f32 {
    lattice_noise(p, SCALAR_FIELD).0
}

/// [`noise3`] and its exact gradient.
#[inline]
pub fn noise3_with_gradient(p: Vec3) -> (f32, Vec3) {
    lattice_noise(p, SCALAR_FIELD)
}

/// The field whose scaled gradient [`dnoise3`] is (independent of [`noise3`]).
#[inline]
pub fn dnoise_potential(p: Vec3) -> f32 {
    lattice_noise(p, VECTOR_FIELD).0
}

/// Rayshade's `DNoise3`: vector noise, each component zero-mean with the
/// spread of [`noise3`]; `GRADIENT_TO_DNOISE × ∇`[`dnoise_potential`].
#[inline]
pub fn dnoise3(p: Vec3) -> Vec3 {
    lattice_noise(p, VECTOR_FIELD).1 * GRADIENT_TO_DNOISE
}

/// Rayshade's `Chaos`: Σ noise3(2ⁱp) / 2ⁱ over `octaves` octaves.
pub fn chaos(p: Vec3, octaves: u32) -> f32 {
    let mut sum = 0.0;
    let mut amplitude = 1.0;
    let mut q = p;
    for _ in 0..octaves {
        sum += noise3(q) * amplitude;
        amplitude *= 0.5;
        q *= 2.0;
    }
    sum
}

/// ω for Hurst exponent `h` and lacunarity `lambda`: λ^(−(1 + 2H)/2), as
/// Rayshade's `FBmCreate` computes it.
pub fn fbm_omega(h: f32, lambda: f32) -> f32 {
    lambda.powf(-0.5 * (1.0 + 2.0 * h))
}

/// Rayshade's `fBm`: Σ ωⁱ noise3(λⁱp) over `octaves` octaves.
pub fn fbm(p: Vec3, omega: f32, lambda: f32, octaves: u32) -> f32 {
    let mut sum = 0.0;
    let mut amplitude = 1.0;
    let mut q = p;
    for _ in 0..octaves {
        sum += amplitude * noise3(q);
        q *= lambda;
        amplitude *= omega;
    }
    sum
}

/// Rayshade's `VfBm`: Σ ωⁱ dnoise3(λⁱp), stopping once ωⁱ is negligible.
pub fn vector_fbm(p: Vec3, omega: f32, lambda: f32, octaves: u32) -> Vec3 {
    const NEGLIGIBLE: f32 = 1e-5;
    let mut sum = Vec3::ZERO;
    let mut amplitude = 1.0;
    let mut q = p;
    for _ in 0..octaves {
        sum += dnoise3(q) * amplitude;
        amplitude *= omega;
        if amplitude < NEGLIGIBLE {
            break;
        }
        q *= lambda;
    }
    sum
}

/// Rayshade's `Marble`: ((sin(8·chaos(p, 6) + 7z) + 1) / 2)^0.77, in [0, 1].
pub fn marble(p: Vec3) -> f32 {
    let wave = (8.0 * chaos(p, 6) + 7.0 * p.z).sin() + 1.0;
    (0.5 * wave).max(0.0).powf(0.77)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::rng::{mix32, unit_f32};

    /// Deterministic pseudo-random points in a cube of side `size` about the origin.
    fn points(count: u32, size: f32) -> impl Iterator<Item = Vec3> {
        (0..count).map(move |i| {
            let u = |k: u32| (test_random(i * 3 + k) - 0.5) * size;
            Vec3::new(u(0), u(1), u(2))
        })
    }

    fn test_random(i: u32) -> f32 {
        unit_f32(mix32(i.wrapping_mul(0x9E37_79B9) ^ 0x1234_5678))
    }

    #[test]
    fn noise_has_zero_mean_and_bounded_values() {
        let n = 200_000;
        let (mut sum, mut sum_sq, mut max) = (0.0f64, 0.0f64, 0.0f32);
        for p in points(n, 200.0) {
            let v = noise3(p);
            sum += f64::from(v);
            sum_sq += f64::from(v) * f64::from(v);
            max = max.max(v.abs());
        }
        let mean = sum / f64::from(n);
        let rms = (sum_sq / f64::from(n)).sqrt();
        // Standard error of the mean ≈ rms/√n ≈ 0.0007 (neighbouring samples of
        // a 200-unit cube are nearly independent); 0.005 is ~7 standard errors.
        assert!(mean.abs() < 0.005, "mean {mean}");
        assert!((0.2..0.4).contains(&rms), "rms {rms}");
        // |a/2| ≤ 0.5 and |g·d| ≤ √3·√3 = 3 bound the noise by 3.5 in theory;
        // in practice the blend keeps it well inside ±1.5.
        assert!(max < 1.5, "max {max}");
        assert!(max > 0.5, "max {max}: the noise barely varies");
    }

    #[test]
    fn noise_is_continuous_across_cells() {
        // Small steps give small changes, also across lattice planes.
        let step = 1e-3;
        for p in points(2_000, 20.0) {
            let (_, gradient) = noise3_with_gradient(p);
            let bound = 2.0 * gradient.length() * step + 1e-4;
            for dir in [Vec3::X, Vec3::Y, Vec3::Z] {
                let change = (noise3(p + dir * step) - noise3(p)).abs();
                assert!(change < bound.max(0.02), "jump {change} at {p:?}");
            }
        }
        // Right at a lattice plane, from both sides.
        let below = noise3(Vec3::new(3.0 - 1e-4, 0.3, 0.7));
        let above = noise3(Vec3::new(3.0 + 1e-4, 0.3, 0.7));
        assert!((below - above).abs() < 1e-3);
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let h = 1e-3;
        for p in points(500, 30.0) {
            let (_, gradient) = noise3_with_gradient(p);
            let d = |axis: Vec3| (noise3(p + axis * h) - noise3(p - axis * h)) / (2.0 * h);
            let numeric = Vec3::new(d(Vec3::X), d(Vec3::Y), d(Vec3::Z));
            assert!(
                (numeric - gradient).length() < 0.02,
                "at {p:?}: analytic {gradient:?}, numeric {numeric:?}"
            );
            let scaled = Vec3::new(
                dnoise_potential(p + Vec3::X * h) - dnoise_potential(p - Vec3::X * h),
                dnoise_potential(p + Vec3::Y * h) - dnoise_potential(p - Vec3::Y * h),
                dnoise_potential(p + Vec3::Z * h) - dnoise_potential(p - Vec3::Z * h),
            ) * (GRADIENT_TO_DNOISE / (2.0 * h));
            assert!((scaled - dnoise3(p)).length() < 0.01);
        }
    }

    #[test]
    fn dnoise_components_spread_like_noise() {
        let n = 100_000;
        let (mut noise_sq, mut vector_sq, mut vector_sum) = (0.0f64, 0.0f64, Vec3::ZERO);
        for p in points(n, 300.0) {
            noise_sq += f64::from(noise3(p)).powi(2);
            let d = dnoise3(p);
            vector_sq += f64::from(d.length_squared()) / 3.0;
            vector_sum += d;
        }
        let ratio = (vector_sq / noise_sq).sqrt();
        assert!((0.85..1.15).contains(&ratio), "rms ratio {ratio}");
        let mean = vector_sum / n as f32;
        assert!(mean.abs().max_component() < 0.01, "mean {mean:?}");
    }

    #[test]
    fn noise_fields_are_independent() {
        let n = 50_000;
        let mut cross = 0.0f64;
        let mut own = 0.0f64;
        for p in points(n, 100.0) {
            cross += f64::from(noise3(p) * dnoise_potential(p));
            own += f64::from(noise3(p) * noise3(p));
        }
        assert!((cross / own).abs() < 0.05, "correlation {}", cross / own);
    }

    #[test]
    fn octave_sums_follow_their_definitions() {
        let p = Vec3::new(0.3, -1.7, 2.2);
        let expected = noise3(p) + 0.5 * noise3(p * 2.0) + 0.25 * noise3(p * 4.0);
        assert!((chaos(p, 3) - expected).abs() < 1e-6);
        let omega = fbm_omega(0.5, 2.0);
        assert!((omega - 0.5).abs() < 1e-6, "H = 0.5, λ = 2 gives ω = 1/2");
        let expected = noise3(p) + omega * noise3(p * 2.0);
        assert!((fbm(p, omega, 2.0, 2) - expected).abs() < 1e-6);
        assert_eq!(fbm(p, omega, 2.0, 0), 0.0);
        let expected = dnoise3(p) + dnoise3(p * 3.0) * 0.25;
        assert!((vector_fbm(p, 0.25, 3.0, 2) - expected).length() < 1e-6);
    }

    #[test]
    fn marble_stays_in_the_unit_range_and_varies() {
        let (mut low, mut high) = (f32::MAX, f32::MIN);
        for p in points(20_000, 10.0) {
            let v = marble(p);
            assert!((0.0..=1.0).contains(&v), "{v}");
            low = low.min(v);
            high = high.max(v);
        }
        assert!(low < 0.1 && high > 0.9, "range {low}..{high}");
    }
}
