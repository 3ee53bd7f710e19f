//! Rayshade's own solid noise (Robert Skinner's Perlin-style `Noise3` and
//! `DNoise3` in Rayshade's `noise.c`) and the octave sums of its `textaux.c`,
//! reproduced value for value, so that a Rayshade scene's marble, wood, fBm,
//! bumps, blotches, clouds and skies come out with Rayshade's very pattern.
//!
//! Two tables drive the noise, both fixed when Rayshade starts:
//!
//! - A permutation P of 0..4095: the identity shuffled from the top down
//!   (for i = 4095 … 1, swap P[i] with P[⌊4096·drand48()⌋]) right after
//!   `srand48(1)`. Rayshade seeds the generator itself just before the
//!   shuffle, so the permutation does not depend on any earlier draw.
//! - 267 values V[i] = crc/32768 − 1 in [−1, 1), crc being the CRC-16/ARC of
//!   the 24 bytes of three little-endian IEEE doubles, all equal to i·0.12345
//!   (Rayshade hashes the memory of a point; this is what it holds on x86-64).
//!
//! The lattice point (i, j, k) picks m = P[P[P[i′] ⊕ j′] ⊕ k′] mod 256, the
//! primes meaning (· + 10⁶) mod 4096 (Rayshade shifts points by 10⁶ to make
//! them positive before truncating); so the noise repeats every 4096 units.
//! Near the lattice point c the noise is the linear function
//! L_c(p) = V[m]/2 + (V[m+1], V[m+2], V[m+3]) · (p − c), and the eight corners
//! of p's cell are blended with the weights s(f)·s(f)·s(f) of the smoothstep
//! s(t) = t²(3 − 2t). Its value at a lattice point is V[m]/2.
//!
//! `DNoise3`, the vector noise that tilts normals, blends three such linear
//! functions per corner, from V[m..], V[m+4..] and V[m+8..]: its x component
//! is [`noise3`] itself.
//!
//! The arithmetic is in f32 (Rayshade's is in f64); the difference is far
//! below what an 8-bit image shows.

use crate::math::{Vec3, F4};

/// Rayshade's shift that makes lattice coordinates positive.
const LATTICE_SHIFT: i32 = 1_000_000;
/// The permutation's size (and the noise's period).
const HASH_SIZE: usize = 4096;
/// Enough values for `DNoise3`'s last read, V[255 + 11].
const VALUE_COUNT: usize = 267;

/// The permutation, built by the compiler.
static PERMUTATION: [u16; HASH_SIZE] = shuffled_permutation();

/// The values, built by the compiler.
static VALUES: [f32; VALUE_COUNT] = crc_values();

/// A corner's linear function from the table at m, as one aligned load:
/// row m is (V[m]/2, V[m + 1], V[m + 2], V[m + 3]) (halving is exact).
static ROWS: [F4; VALUE_COUNT - 3] = value_rows();

const fn value_rows() -> [F4; VALUE_COUNT - 3] {
    let mut rows = [F4([0.0; 4]); VALUE_COUNT - 3];
    let mut m = 0;
    while m < rows.len() {
        rows[m] = F4([0.5 * VALUES[m], VALUES[m + 1], VALUES[m + 2], VALUES[m + 3]]);
        m += 1;
    }
    rows
}

/// The POSIX 48-bit linear congruential generator behind `srand48`/`drand48`:
/// x' = (0x5DEECE66D·x + 0xB) mod 2⁴⁸.
const fn drand48_step(state: u64) -> u64 {
    const MULTIPLIER: u64 = 0x5_DEEC_E66D;
    const INCREMENT: u64 = 0xB;
    const MASK: u64 = (1 << 48) - 1;
    state.wrapping_mul(MULTIPLIER).wrapping_add(INCREMENT) & MASK
}

/// `srand48(seed)`: the high 32 bits of the state are the seed, the low 16
/// are 0x330E.
const fn srand48_state(seed: u32) -> u64 {
    ((seed as u64) << 16) | 0x330E
}

/// Rayshade's shuffled permutation. ⌊4096 · x/2⁴⁸⌋ is x >> 36 exactly, the
/// product being exact in a double.
const fn shuffled_permutation() -> [u16; HASH_SIZE] {
    let mut table = [0u16; HASH_SIZE];
    let mut i = 0;
    while i < HASH_SIZE {
        table[i] = i as u16;
        i += 1;
    }
    let mut state = srand48_state(1);
    let mut i = HASH_SIZE - 1;
    while i > 0 {
        state = drand48_step(state);
        let j = (state >> 36) as usize;
        let held = table[i];
        table[i] = table[j];
        table[j] = held;
        i -= 1;
    }
    table
}

/// The CRC-16/ARC byte table (reflected polynomial 0xA001), the one Rayshade
/// spells out in `noise.c`.
const fn crc16_table() -> [u16; 256] {
    let mut table = [0u16; 256];
    let mut byte = 0;
    while byte < 256 {
        let mut crc = byte as u16;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xA001
            } else {
                crc >> 1
            };
            bit += 1;
        }
        table[byte] = crc;
        byte += 1;
    }
    table
}

const CRC16_TABLE: [u16; 256] = crc16_table();

/// CRC-16/ARC of `bytes` (zero initial value, no final xor).
const fn crc16(bytes: &[u8]) -> u16 {
    let mut crc = 0u16;
    let mut k = 0;
    while k < bytes.len() {
        crc = (crc >> 8) ^ CRC16_TABLE[((crc ^ bytes[k] as u16) & 0xFF) as usize];
        k += 1;
    }
    crc
}

/// V[i]: the CRC of the point (i·0.12345)(1, 1, 1) as three doubles,
/// brought to [−1, 1). k/32768 − 1 is exact in f32.
const fn crc_values() -> [f32; VALUE_COUNT] {
    let mut values = [0f32; VALUE_COUNT];
    let mut i = 0;
    while i < VALUE_COUNT {
        let coordinate = (i as f64 * 0.12345).to_bits().to_le_bytes();
        let mut point = [0u8; 24];
        let mut k = 0;
        while k < 24 {
            point[k] = coordinate[k % 8];
            k += 1;
        }
        values[i] = (crc16(&point) as f64 * (2.0 / 65536.0) - 1.0) as f32;
        i += 1;
    }
    values
}

/// Rayshade's `Hash3d` of a lattice point, reduced to a value-table index.
/// (The tests' reference for [`Corners`]' hashing.)
#[cfg(test)]
fn lattice_index(ix: i32, iy: i32, iz: i32) -> usize {
    let wrap = |c: i32| (c.wrapping_add(LATTICE_SHIFT) & 0xFFF) as usize;
    let p = &PERMUTATION;
    let h = p[p[p[wrap(ix)] as usize ^ wrap(iy)] as usize ^ wrap(iz)];
    (h & 0xFF) as usize
}

/// The eight corners of p's lattice cell, in the order x fastest, then y,
/// then z (corner c has bit 0, 1, 2 set for the upper x, y, z): for each the
/// value-table index m and, in lanes — the lower z half's four corners in
/// `[0]`, the upper's in `[1]` — the smoothstep weight and p minus the
/// corner. Each lane holds the very bits of the one-corner-at-a-time
/// arithmetic: weight (s_x·s_y)·s_z with s = t²(3 − 2t) or 1 − that, the
/// offset t or t − 1.
struct Corners {
    index: [u8; 8],
    weight: [F4; 2],
    offset: [[F4; 3]; 2],
}

impl Corners {
    #[inline(always)]
    fn of(p: Vec3) -> Corners {
        let point = F4([p.x, p.y, p.z, 0.0]);
        let cell = point.floor();
        let frac = point - cell;
        let upper = frac * frac * (F4::splat(3.0) - F4::splat(2.0) * frac);
        let lower = F4::splat(1.0) - upper;
        let frac_up = frac - F4::splat(1.0);
        let [lower, upper, frac, frac_up] = [lower.0, upper.0, frac.0, frac_up.0];

        // Rayshade's lattice point (c + 10⁶) mod 4096 on each axis; the upper
        // corner's is the next one, mod 4096. Permutation values are below
        // 4096, so the masks in the chain change nothing.
        let base = cell.to_i32_saturating();
        let wrap = |c: i32| (c.wrapping_add(LATTICE_SHIFT) & 0xFFF) as usize;
        let mut lattice = [[0usize; 2]; 3];
        for axis in 0..3 {
            lattice[axis] = [wrap(base[axis]), wrap(base[axis].wrapping_add(1))];
        }
        let [xs, ys, zs] = lattice;
        let p = &PERMUTATION;
        let hx = [p[xs[0]] as usize, p[xs[1]] as usize];
        let mut hxy = [0usize; 4];
        for c in 0..4 {
            hxy[c] = p[(hx[c & 1] ^ ys[c >> 1]) & 0xFFF] as usize;
        }
        // m = the hash mod 256, so m + 11 is within the table.
        let mut index = [0u8; 8];
        for c in 0..8 {
            index[c] = p[(hxy[c & 3] ^ zs[c >> 2]) & 0xFFF] as u8;
        }

        let weight_xy = F4([lower[0], upper[0], lower[0], upper[0]])
            * F4([lower[1], lower[1], upper[1], upper[1]]);
        let offset_x = F4([frac[0], frac_up[0], frac[0], frac_up[0]]);
        let offset_y = F4([frac[1], frac[1], frac_up[1], frac_up[1]]);
        Corners {
            index,
            weight: [
                weight_xy * F4::splat(lower[2]),
                weight_xy * F4::splat(upper[2]),
            ],
            offset: [
                [offset_x, offset_y, F4::splat(frac[2])],
                [offset_x, offset_y, F4::splat(frac_up[2])],
            ],
        }
    }

    /// Σ weight · (V[m + k]/2 + (V[m + k + 1], V[m + k + 2], V[m + k + 3]) ·
    /// offset) over the corners in order, from 0: one noise of the corners'
    /// linear functions, from the table at m + `k`.
    #[inline(always)]
    fn blend(&self, k: usize) -> f32 {
        let mut sum = 0.0;
        for half in 0..2 {
            let mut rows = [F4::splat(0.0); 4];
            for (c, row) in rows.iter_mut().enumerate() {
                *row = ROWS[usize::from(self.index[4 * half + c]) + k];
            }
            let [half_v0, v1, v2, v3] = F4::transpose(rows);
            let [dx, dy, dz] = self.offset[half];
            let linear = half_v0 + v1 * dx + v2 * dy + v3 * dz;
            for term in (self.weight[half] * linear).0 {
                sum += term;
            }
        }
        sum
    }
}

/// Rayshade's `Noise3`: scalar solid noise, V[m]/2 at the lattice points,
/// zero-mean and mostly within ±0.7.
#[inline]
pub fn noise3(p: Vec3) -> f32 {
    Corners::of(p).blend(0)
}

/// Rayshade's `DNoise3`: three noises from the tables at m, m + 4 and m + 8;
/// the x component equals [`noise3`].
#[inline]
pub fn dnoise3(p: Vec3) -> Vec3 {
    let corners = Corners::of(p);
    Vec3::new(corners.blend(0), corners.blend(4), corners.blend(8))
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

/// Rayshade's `VfBm`: Σ ωⁱ dnoise3(λⁱp), stopping once ωⁱ falls below
/// Rayshade's EPSILON (10⁻⁵).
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

/// Rayshade's `Windy` (the `windy` texture's bump vector): vector noise at
/// `p` times `bump_scale`, plus `octaves` octaves of vector noise at
/// `t_scale`ⁱ·p weighted by a wind field times `h_scale`ⁱ; the sum is scaled
/// by the wind field plus `offset`. The wind field is `chaos_scale` times
/// [`chaos`] of p·`wind_scale` over 7 octaves (1 when `chaos_scale` is 0).
#[allow(clippy::too_many_arguments)]
pub fn windy(
    p: Vec3,
    wind_scale: f32,
    chaos_scale: f32,
    bump_scale: f32,
    octaves: u32,
    t_scale: f32,
    h_scale: f32,
    offset: f32,
) -> Vec3 {
    let wind = if chaos_scale != 0.0 {
        chaos_scale * chaos(p * wind_scale, 7)
    } else {
        1.0
    };
    let mut sum = dnoise3(p) * bump_scale;
    let mut frequency = 1.0;
    let mut weight = wind;
    for _ in 0..octaves {
        frequency *= t_scale;
        sum += dnoise3(p * frequency) * weight;
        weight *= h_scale;
    }
    sum * (wind + offset)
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
    fn drand48_matches_the_posix_recurrence_and_its_published_values() {
        // x₀ = 1·2¹⁶ + 0x330E, x' = (0x5DEECE66D x + 0xB) mod 2⁴⁸, in u128.
        let mut x: u128 = (1 << 16) | 0x330E;
        let mut state = srand48_state(1);
        for _ in 0..1000 {
            x = (x * 0x5_DEEC_E66D + 0xB) % (1u128 << 48);
            state = drand48_step(state);
            assert_eq!(u128::from(state), x);
        }
        // The first drand48() values after srand48(1), as glibc prints them
        // (drand48 is the state over 2⁴⁸, exact in a double).
        let mut state = srand48_state(1);
        for expected in [
            0.041_630_344_771_878_214,
            0.454_492_444_728_629_15,
            0.834_817_218_166_914_9,
            0.335_986_030_145_200_23,
        ] {
            state = drand48_step(state);
            assert_eq!(state as f64 / (1u64 << 48) as f64, expected);
        }
    }

    #[test]
    fn crc16_is_crc16_arc() {
        // The standard check value of CRC-16/ARC, and the table Rayshade lists.
        assert_eq!(crc16(b"123456789"), 0xBB3D);
        assert_eq!(CRC16_TABLE[1], 0xC0C1);
        assert_eq!(CRC16_TABLE[255], 0x4040);
    }

    #[test]
    fn tables_are_rayshades() {
        let p = &PERMUTATION;
        // The shuffle after srand48(1), computed with glibc's drand48.
        assert_eq!(p[..8], [2682, 395, 1334, 1921, 537, 217, 1855, 1283]);
        assert_eq!(p[4088..], [1580, 45, 7, 3848, 1376, 3980, 1861, 170]);
        // Still a permutation.
        let mut seen = [false; HASH_SIZE];
        for &v in p.iter() {
            assert!(!seen[v as usize]);
            seen[v as usize] = true;
        }
        // V[0] is the CRC of sixteen zero bytes and eight more: 0, so −1.
        let v = &VALUES;
        assert_eq!(v[0], -1.0);
        // V[i] = crc/32768 − 1, the CRCs as a C program computed them.
        for (index, crc) in [(1, 25938), (2, 21871), (3, 60927), (4, 50535), (266, 7960)] {
            assert_eq!(v[index], crc as f32 / 32768.0 - 1.0, "V[{index}]");
        }
    }

    /// The corner-by-corner noise the lanes of [`Corners`] replaced: for each
    /// corner in order its weight and offsets axis by axis, then its linear
    /// function from the table at m + `k`.
    fn reference_blend(p: Vec3, k: usize) -> f32 {
        let cell = [p.x.floor(), p.y.floor(), p.z.floor()];
        let frac = [p.x - cell[0], p.y - cell[1], p.z - cell[2]];
        let upper = frac.map(|t| t * t * (3.0 - 2.0 * t));
        let base = cell.map(|c| c as i32);
        let mut sum = 0.0;
        for corner in 0..8u32 {
            let mut weight = 1.0;
            let mut d = [0.0f32; 3];
            let mut lattice = base;
            for axis in 0..3 {
                if corner & (1 << axis) != 0 {
                    weight *= upper[axis];
                    d[axis] = frac[axis] - 1.0;
                    lattice[axis] = lattice[axis].wrapping_add(1);
                } else {
                    weight *= 1.0 - upper[axis];
                    d[axis] = frac[axis];
                }
            }
            let m = lattice_index(lattice[0], lattice[1], lattice[2]) + k;
            let v = &VALUES[m..m + 4];
            sum += weight * (0.5 * v[0] + v[1] * d[0] + v[2] * d[1] + v[3] * d[2]);
        }
        sum
    }

    #[test]
    fn noise_in_lanes_gives_the_corner_by_corner_bits() {
        let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let mut coordinates = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            -0.25,
            1e-30,
            -1e-30,
            4095.5,
            -4096.5,
            8_388_607.5,
            -8_388_608.0,
            1e9,
            3e9,
            -3e9,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        for p in points(300, 2.0) {
            coordinates.push(p.x);
        }
        let mut checked = 0;
        for (i, &x) in coordinates.iter().enumerate() {
            for &y in coordinates.iter().skip(i % 5).step_by(5) {
                let z = coordinates[(i * 7 + 3) % coordinates.len()];
                let p = Vec3::new(x, y, z);
                assert!(same(noise3(p), reference_blend(p, 0)), "noise3{p:?}");
                let d = dnoise3(p);
                for (got, k) in [(d.x, 0), (d.y, 4), (d.z, 8)] {
                    assert!(
                        same(got, reference_blend(p, k)),
                        "dnoise3{p:?}, table at m + {k}"
                    );
                }
                checked += 1;
            }
        }
        // Points at every scale the textures use, fBm's octaves included.
        for scale in [0.01, 1.0, 37.0, 5000.0, 3e6] {
            for p in points(4000, scale) {
                assert!(same(noise3(p), reference_blend(p, 0)), "noise3{p:?}");
                assert!(same(dnoise3(p).z, reference_blend(p, 8)), "dnoise3{p:?}");
                checked += 1;
            }
        }
        assert!(checked > 20_000);
    }

    #[test]
    fn noise_at_lattice_points_is_half_the_table_value() {
        // At a lattice point only that corner weighs, and its offset is zero.
        for (x, want) in [
            (0.0, -0.033_920_29),
            (1.0, -0.107_849_12),
            (2.0, 0.333_206_18),
            (3.0, 0.491_516_1),
        ] {
            let v = noise3(Vec3::new(x, 0.0, 0.0));
            assert!(
                (v - want).abs() < 1e-6,
                "noise3({x}, 0, 0) = {v}, want {want}"
            );
        }
        for p in points(200, 400.0) {
            let c = Vec3::new(p.x.round(), p.y.round(), p.z.round());
            let m = lattice_index(c.x as i32, c.y as i32, c.z as i32);
            assert_eq!(noise3(c), 0.5 * VALUES[m]);
            let d = dnoise3(c);
            assert_eq!(d.y, 0.5 * VALUES[m + 4]);
            assert_eq!(d.z, 0.5 * VALUES[m + 8]);
        }
    }

    #[test]
    fn noise_at_lattice_points_matches_rayshades_image() {
        // Rayshade 4.0.6 rendering, 64×64 at -S 8 -T 0 0 0, a plane z = 0 seen
        // straight down (eyep 4 3 10, lookp 4 3 0, up 0 1 0, fov 43.60281897,
        // 1/8 unit per pixel) with surface `ambient 1 1 1 diffuse 0 0 0` and
        // `texture fbm 0 1 0.5 2 1 -0.5`: the red byte of pixel (8i, 8j) is
        // 255·(noise3(i, 7 − j, 0) + 0.5), truncated.
        const RAYSHADE_BYTES: [[u8; 8]; 8] = [
            [124, 100, 58, 236, 79, 212, 159, 151],
            [128, 235, 206, 177, 156, 252, 251, 66],
            [197, 193, 164, 206, 124, 133, 125, 147],
            [63, 108, 149, 194, 65, 156, 236, 138],
            [173, 26, 35, 124, 67, 133, 206, 160],
            [176, 88, 147, 236, 198, 24, 195, 241],
            [184, 157, 43, 159, 28, 212, 236, 210],
            [118, 101, 212, 252, 189, 242, 176, 242],
        ];
        for (j, row) in RAYSHADE_BYTES.iter().enumerate() {
            for (i, &byte) in row.iter().enumerate() {
                let p = Vec3::new(i as f32, 7.0 - j as f32, 0.0);
                let ours = 255.0 * (noise3(p) + 0.5);
                // Truncation (half a level), and the pixel averaging the
                // curved noise over ±1/16 unit (up to ~2 levels here); a
                // wrong table entry is off by tens of levels.
                assert!(
                    (ours - f32::from(byte) - 0.5).abs() < 2.5,
                    "noise3{p:?}: {ours} vs Rayshade's {byte}"
                );
            }
        }
    }

    #[test]
    fn noise_repeats_every_4096_units_and_dnoise_x_is_noise() {
        for p in points(500, 50.0) {
            let v = noise3(p);
            let shifted = noise3(p + Vec3::new(4096.0, -4096.0, 8192.0));
            assert!((v - shifted).abs() < 1e-2, "{v} vs {shifted} at {p:?}");
            assert!((dnoise3(p).x - v).abs() < 1e-6);
        }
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
        // The 256 table slots make the mean that of a few hundred numbers, not
        // of 200 000: allow ~0.05.
        assert!(mean.abs() < 0.05, "mean {mean}");
        assert!((0.15..0.5).contains(&rms), "rms {rms}");
        assert!(max < 2.0, "max {max}");
        assert!(max > 0.5, "max {max}: the noise barely varies");
    }

    #[test]
    fn noise_is_continuous_across_cells() {
        let step = 1e-3;
        for p in points(2_000, 20.0) {
            for dir in [Vec3::X, Vec3::Y, Vec3::Z] {
                let change = (noise3(p + dir * step) - noise3(p)).abs();
                // |∇noise| ≤ Σ|V| + smoothstep slopes, a few units at most.
                assert!(change < 0.02, "jump {change} at {p:?}");
            }
        }
        let below = noise3(Vec3::new(3.0 - 1e-4, 0.3, 0.7));
        let above = noise3(Vec3::new(3.0 + 1e-4, 0.3, 0.7));
        assert!((below - above).abs() < 1e-3);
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
