//! Owen-scrambled Sobol points with shuffled indices: a low-discrepancy
//! pattern per stochastic dimension, decorrelated between dimensions and pixels
//! by hashing (Burley 2020, "Practical Hash-based Owen Scrambling", JCGT 9(4)).
//!
//! - Each 2-D pattern is the first two dimensions of Sobol's sequence (the
//!   van der Corput sequence and the one whose generator matrix is Pascal's
//!   triangle mod 2). Together they are a (0,2)-sequence in base 2: every
//!   aligned block of 2^k consecutive points is a (0,k,2)-net, one point in each
//!   elementary interval of area 2^-k (Sobol 1967; Niederreiter 1992, §4.5).
//!   A 1-D pattern is the van der Corput sequence, a (0,1)-sequence.
//! - Each coordinate is Owen-scrambled (nested uniform scrambling, Owen 1995):
//!   every half-interval at every level is swapped or not at random. Nets stay
//!   nets, the points become randomised (the estimate is unbiased), and for
//!   smooth integrands the variance falls as N^-3 (log N)^(s-1) (Owen 1997),
//!   for integrands with edges about N^-1.5 (RMS ∝ N^-0.75).
//! - The sample index is shuffled by the same kind of scramble, keyed by
//!   (pixel, dimension): that is what decorrelates two dimensions of one path,
//!   which would otherwise use the same Sobol point (Burley 2020, §4). The
//!   scramble maps each aligned block of 2^k indices onto an aligned block, so
//!   the first 2^k samples of a pixel are still a net.
//!
//! Any sample count works; powers of two (4×4, 8×8, 16×16 … samples) give
//! complete nets and the best convergence, other counts a prefix of the next
//! net (still better than independent sampling, but not by as much).
//!
//! Every value is a pure function of (pixel key, dimension, index), like the
//! stratified patterns, so merges and checkpoints see the same bits.

use super::rng::{hash4_64, mix32, unit_f32};
use crate::math::Vec2;

/// Purpose tags for the per-(pixel, dimension) seeds, away from the tags of
/// the stratified and independent patterns (which use 0..=5).
const TAG_SOBOL_2D: u32 = 16;
const TAG_SOBOL_1D: u32 = 17;
/// Derives the y coordinate's scramble seed from the x one (the fractional part of √17).
const SECOND_AXIS_KEY: u32 = 0x1f83_d9ab;

/// Direction numbers of Sobol's second dimension, most significant bit first:
/// column k of the generator matrix is row k of Pascal's triangle mod 2, so
/// each is the previous one xor itself shifted right by one.
const SECOND_DIMENSION_DIRECTIONS: [u32; 32] = {
    let mut directions = [0u32; 32];
    let mut v = 1u32 << 31;
    let mut k = 0;
    while k < 32 {
        directions[k] = v;
        v ^= v >> 1;
        k += 1;
    }
    directions
};

/// The second dimension's generator matrix times every byte value, one table
/// per byte of the index: `SECOND_DIMENSION_BYTES[j][b]` is the xor of the
/// direction numbers of the set bits of `b << 8j` (4 KiB). The samples use
/// the reversed tables below; these serve the reference formulas of the tests.
#[cfg(test)]
const SECOND_DIMENSION_BYTES: [[u32; 256]; 4] = {
    let mut tables = [[0u32; 256]; 4];
    let mut j = 0;
    while j < 4 {
        let mut b = 0;
        while b < 256 {
            let mut value = 0;
            let mut bit = 0;
            while bit < 8 {
                if (b >> bit) & 1 != 0 {
                    value ^= SECOND_DIMENSION_DIRECTIONS[8 * j + bit];
                }
                bit += 1;
            }
            tables[j][b] = value;
            b += 1;
        }
        j += 1;
    }
    tables
};

/// Sobol's second dimension at `index` as a 0.32 fixed-point value: the xor of
/// the direction numbers of the index's set bits, a byte at a time. (Shuffled
/// indices have random high bits, so a loop over the bits would run 32 times:
/// it was the larger part of a Sobol sample's cost.)
#[cfg(test)]
fn sobol_second(index: u32) -> u32 {
    let t = &SECOND_DIMENSION_BYTES;
    t[0][(index & 0xff) as usize]
        ^ t[1][((index >> 8) & 0xff) as usize]
        ^ t[2][((index >> 16) & 0xff) as usize]
        ^ t[3][(index >> 24) as usize]
}

/// [`sobol_second`] by the definition, bit by bit: what the tables are checked against.
#[cfg(test)]
fn sobol_second_by_bits(mut index: u32) -> u32 {
    let mut value = 0;
    let mut k = 0;
    while index != 0 {
        if index & 1 != 0 {
            value ^= SECOND_DIMENSION_DIRECTIONS[k];
        }
        index >>= 1;
        k += 1;
    }
    value
}

/// Sobol's first dimension at `index`: the bits of the index mirrored about
/// the binary point (the van der Corput radical inverse), as a 0.32 fixed-point value.
#[cfg(test)]
fn sobol_first(index: u32) -> u32 {
    index.reverse_bits()
}

/// The second dimension in reversed bit order on both sides:
/// `SECOND_DIMENSION_REVERSED_BYTES[k][b]` is the reversed xor of the direction
/// numbers that the set bits of `b << 8k` select once the index is reversed
/// (bit p of a reversed index is bit 31 − p of the index).
const SECOND_DIMENSION_REVERSED_BYTES: [[u32; 256]; 4] = {
    let mut tables = [[0u32; 256]; 4];
    let mut k = 0;
    while k < 4 {
        let mut b = 0;
        while b < 256 {
            let mut value = 0u32;
            let mut bit = 0;
            while bit < 8 {
                if (b >> bit) & 1 != 0 {
                    value ^= SECOND_DIMENSION_DIRECTIONS[31 - (8 * k + bit)].reverse_bits();
                }
                bit += 1;
            }
            tables[k][b] = value;
            b += 1;
        }
        k += 1;
    }
    tables
};

/// `sobol_second(reversed.reverse_bits()).reverse_bits()` without either
/// reversal: the Owen scramble works on reversed values and the shuffle yields
/// a reversed index, so the second coordinate is wanted in that order anyway.
#[inline]
fn sobol_second_reversed(reversed_index: u32) -> u32 {
    let t = &SECOND_DIMENSION_REVERSED_BYTES;
    t[0][(reversed_index & 0xff) as usize]
        ^ t[1][((reversed_index >> 8) & 0xff) as usize]
        ^ t[2][((reversed_index >> 16) & 0xff) as usize]
        ^ t[3][(reversed_index >> 24) as usize]
}

/// A hash of `x` whose bit b depends only on bits 0..=b of `x` (and on `seed`),
/// and flips bit b by a function of the lower bits: the Laine–Karras
/// permutation (Laine & Karras 2011, "Stratified sampling for stochastic
/// transparency"), with the multipliers Burley (2020, listing 1) found to mix
/// best. Each step keeps that property: adding a constant (carries move
/// upward), and xor with `x` times an even constant (the product's bit b
/// depends on bits below b).
#[inline]
fn laine_karras_permutation(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// Nested uniform (Owen) scrambling of a 0.32 fixed-point value: in reversed
/// bit order the Laine–Karras permutation flips each digit by a hash of the
/// digits above it, which is what Owen's scramble does (Burley 2020, §3).
/// A bijection on `u32`; values that share their top k bits still share them
/// (possibly changed) afterwards, so elementary intervals map to elementary intervals.
#[cfg(test)]
fn owen_scramble(value: u32, seed: u32) -> u32 {
    laine_karras_permutation(value.reverse_bits(), seed).reverse_bits()
}

/// The Sobol index that sample `index` uses, shuffled by `seed`. A permutation of
/// `u32` that maps each aligned block of 2^k indices onto an aligned block,
/// because bit j of the result depends only on bits j and above of `index`.
#[cfg(test)]
fn shuffled_index(index: u32, seed: u32) -> u32 {
    owen_scramble(index, seed)
}

/// The scramble seeds of one (pixel, dimension) 2-D pattern: a pure function
/// of (pixel key, dimension), worth keeping while a pixel's samples are drawn
/// (a [`super::PatternCache`] does).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sobol2dSeeds {
    shuffle: u32,
    x: u32,
    y: u32,
}

impl Sobol2dSeeds {
    #[inline]
    pub fn new(pixel_key: u32, dim: u32) -> Sobol2dSeeds {
        let seeds = hash4_64(pixel_key, dim, TAG_SOBOL_2D, 0);
        let x = seeds as u32;
        Sobol2dSeeds {
            shuffle: (seeds >> 32) as u32,
            x,
            y: mix32(x ^ SECOND_AXIS_KEY),
        }
    }
}

/// The scramble seeds of one (pixel, dimension) 1-D pattern.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sobol1dSeeds {
    shuffle: u32,
    value: u32,
}

impl Sobol1dSeeds {
    #[inline]
    pub fn new(pixel_key: u32, dim: u32) -> Sobol1dSeeds {
        let seeds = hash4_64(pixel_key, dim, TAG_SOBOL_1D, 0);
        Sobol1dSeeds {
            shuffle: (seeds >> 32) as u32,
            value: seeds as u32,
        }
    }
}

// How the samples below are computed. With R the bit reversal and LK the
// Laine–Karras permutation, the definitions are (Burley 2020, listing 2)
//   shuffled index  i = R(LK(R(index), s))
//   x = R(LK(R(sobol_first(i)), sx))   with sobol_first = R, so x = R(LK(i, sx))
//   y = R(LK(R(sobol_second(i)), sy)).
// Working with the reversed shuffled index r = R(i) = LK(R(index), s) directly,
// x = R(LK(R(r), sx)) and y = R(LK(sobol_second_reversed(r), sy)): four
// reversals instead of seven, and the last two are done as one 64-bit
// reversal. (x86-64 has no bit-reverse instruction: each costs a byte swap
// and three mask-shift-or steps.) The values are the same bits.

/// Sample `index` of the 2-D pattern with `seeds`, in [0,1)².
#[inline]
pub fn sobol_2d_with_seeds(seeds: Sobol2dSeeds, index: u32) -> Vec2 {
    let reversed_index = laine_karras_permutation(index.reverse_bits(), seeds.shuffle);
    let scrambled_x = laine_karras_permutation(reversed_index.reverse_bits(), seeds.x);
    let scrambled_y = laine_karras_permutation(sobol_second_reversed(reversed_index), seeds.y);
    // Reversing (y, x) as one u64 reverses each half and swaps them.
    let both = ((u64::from(scrambled_y) << 32) | u64::from(scrambled_x)).reverse_bits();
    Vec2::new(unit_f32((both >> 32) as u32), unit_f32(both as u32))
}

/// Sample `index` of the 1-D pattern with `seeds`, in [0,1).
#[inline]
pub fn sobol_1d_with_seeds(seeds: Sobol1dSeeds, index: u32) -> f32 {
    let reversed_index = laine_karras_permutation(index.reverse_bits(), seeds.shuffle);
    let scrambled = laine_karras_permutation(reversed_index.reverse_bits(), seeds.value);
    unit_f32(scrambled.reverse_bits())
}

/// Sample `index` of the 2-D pattern of dimension `dim` of the pixel with key
/// `pixel_key`, in [0,1)².
#[inline]
pub fn sobol_2d(pixel_key: u32, dim: u32, index: u32) -> Vec2 {
    sobol_2d_with_seeds(Sobol2dSeeds::new(pixel_key, dim), index)
}

/// Sample `index` of the 1-D pattern of dimension `dim`, in [0,1): a shuffled,
/// Owen-scrambled van der Corput sequence, independent of the 2-D pattern of
/// the same dimension number.
#[inline]
pub fn sobol_1d(pixel_key: u32, dim: u32, index: u32) -> f32 {
    sobol_1d_with_seeds(Sobol1dSeeds::new(pixel_key, dim), index)
}

/// [`sobol_2d`] as first written, from the definitions: what the faster
/// formulas are checked against, bit for bit.
#[cfg(test)]
fn sobol_2d_reference(pixel_key: u32, dim: u32, index: u32) -> Vec2 {
    let seeds = hash4_64(pixel_key, dim, TAG_SOBOL_2D, 0);
    let (shuffle_seed, x_seed) = ((seeds >> 32) as u32, seeds as u32);
    let y_seed = mix32(x_seed ^ SECOND_AXIS_KEY);
    let i = shuffled_index(index, shuffle_seed);
    Vec2::new(
        unit_f32(owen_scramble(sobol_first(i), x_seed)),
        unit_f32(owen_scramble(sobol_second(i), y_seed)),
    )
}

/// [`sobol_1d`] as first written, from the definitions.
#[cfg(test)]
fn sobol_1d_reference(pixel_key: u32, dim: u32, index: u32) -> f32 {
    let seeds = hash4_64(pixel_key, dim, TAG_SOBOL_1D, 0);
    let (shuffle_seed, value_seed) = ((seeds >> 32) as u32, seeds as u32);
    let i = shuffled_index(index, shuffle_seed);
    unit_f32(owen_scramble(sobol_first(i), value_seed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_dimension_matches_its_definition() {
        // The first points of Sobol's second dimension, by hand from the
        // generator matrix: 0, 1/2, 3/4, 1/4, 5/8, 1/8, 3/8, 7/8.
        let expected = [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875];
        for (i, &e) in expected.iter().enumerate() {
            let v = f64::from(sobol_second(i as u32)) / 4_294_967_296.0;
            assert_eq!(v, e, "index {i}");
        }
        assert_eq!(SECOND_DIMENSION_DIRECTIONS[4], 0x8800_0000);
    }

    #[test]
    fn byte_tables_equal_the_bitwise_definition() {
        let mut x = 0x9e37_79b9u32;
        for i in 0..200_000u32 {
            // Small indices, then well-spread 32-bit ones (as shuffles give).
            let index = if i < 4096 { i } else { x };
            assert_eq!(
                sobol_second(index),
                sobol_second_by_bits(index),
                "index {index:#x}"
            );
            x = mix32(x.wrapping_add(i));
        }
        assert_eq!(sobol_second(u32::MAX), sobol_second_by_bits(u32::MAX));
    }

    #[test]
    fn reversed_second_dimension_tables_equal_the_definition() {
        let mut x = 0x2545_f491u32;
        for i in 0..100_000u32 {
            let reversed = if i < 4096 { i } else { x };
            assert_eq!(
                sobol_second_reversed(reversed),
                sobol_second_by_bits(reversed.reverse_bits()).reverse_bits(),
                "reversed index {reversed:#x}"
            );
            x = mix32(x ^ i);
        }
        for reversed in [u32::MAX, 1 << 31, 1] {
            assert_eq!(
                sobol_second_reversed(reversed),
                sobol_second_by_bits(reversed.reverse_bits()).reverse_bits()
            );
        }
    }

    #[test]
    fn fast_samples_equal_the_reference_formulas_bit_for_bit() {
        // Pixel keys and dimensions structured and hashed; indices small (every
        // one below 2^12), around 2^16 and 2^24, spread over u32 and the top.
        let mut keys = vec![0, 1, 0x8000_0000, u32::MAX];
        keys.extend((0..60).map(|k| mix32(k ^ 0x1234_5678)));
        let mut indices: Vec<u32> = (0..4096).collect();
        for around in [1u32 << 16, 1 << 24, 1 << 31] {
            indices.extend(around - 8..around + 8);
        }
        indices.extend((0..2000).map(|k| mix32(k ^ 0xabcd_ef01)));
        indices.extend(u32::MAX - 8..=u32::MAX);
        let mut checked = 0u32;
        for (k, &pixel_key) in keys.iter().enumerate() {
            for dim in [0, 1, 2, 63, 64, 1000, u32::MAX, mix32(k as u32)] {
                // Every index for a few (key, dim), a stride for the others.
                let step = if k < 4 { 1 } else { 37 };
                for &index in indices.iter().step_by(step) {
                    let (fast, reference) = (
                        sobol_2d(pixel_key, dim, index),
                        sobol_2d_reference(pixel_key, dim, index),
                    );
                    assert_eq!(
                        (fast.x.to_bits(), fast.y.to_bits()),
                        (reference.x.to_bits(), reference.y.to_bits()),
                        "2-D key {pixel_key:#x} dim {dim} index {index:#x}"
                    );
                    assert_eq!(
                        sobol_1d(pixel_key, dim, index).to_bits(),
                        sobol_1d_reference(pixel_key, dim, index).to_bits(),
                        "1-D key {pixel_key:#x} dim {dim} index {index:#x}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 100_000, "{checked}");
    }

    #[test]
    fn unscrambled_pairs_are_nets() {
        // Without scrambling, the first 2^k points are a (0,k,2)-net: checks
        // the direction numbers before any randomisation can hide a mistake.
        for k in 1..=10u32 {
            for split in 0..=k {
                let mut hit = vec![false; 1 << k];
                for i in 0..1u32 << k {
                    let (x, y) = (sobol_first(i), sobol_second(i));
                    let (cx, cy) = (
                        x.checked_shr(32 - split).unwrap_or(0),
                        y.checked_shr(32 - (k - split)).unwrap_or(0),
                    );
                    let cell = (cy << split | cx) as usize;
                    assert!(!hit[cell], "k {k} split {split}: cell {cell} twice");
                    hit[cell] = true;
                }
            }
        }
    }

    #[test]
    fn owen_scramble_keeps_prefixes_together() {
        // Values sharing their top k bits still share their top k bits, and the
        // scramble is injective: what makes it map nets to nets.
        for seed in [0, 1, 0xdead_beef, u32::MAX] {
            let mut seen = std::collections::HashSet::new();
            for i in 0..4096u32 {
                let a = i.wrapping_mul(0x9e37_79b9);
                assert!(seen.insert(owen_scramble(a, seed)));
                for k in [1, 5, 12, 20, 31] {
                    let b = a ^ (1 << (31 - k)); // differs first at bit k from the top
                    let (sa, sb) = (owen_scramble(a, seed), owen_scramble(b, seed));
                    assert_eq!(sa >> (32 - k), sb >> (32 - k), "seed {seed} k {k}");
                }
            }
        }
    }

    #[test]
    fn owen_scramble_flips_each_top_digit_half_the_time() {
        // Over seeds, each of the top 16 digits of a scrambled value should be
        // a fair coin (it is flipped by a hash of the digits above it).
        let trials = 20_000u32;
        for digit in 0..16 {
            let mut ones = 0u32;
            for t in 0..trials {
                let seed = mix32(t ^ 0x5151_5151);
                ones += (owen_scramble(0x1234_5678, seed) >> (31 - digit)) & 1;
            }
            // Binomial(20000, ½): σ ≈ 71, allow 5σ.
            let deviation = (f64::from(ones) - f64::from(trials) / 2.0).abs();
            assert!(deviation < 355.0, "digit {digit}: {ones} ones");
        }
    }

    use crate::sampling::chi2::pooled_chi2;
    use crate::sampling::{PatternCache, PixelSampler, SamplerKind};

    fn sobol_sampler(px: u32, py: u32, seed: u32, n: u32) -> PixelSampler {
        PixelSampler::new(SamplerKind::Sobol, px, py, seed, n, true)
    }

    /// Whether samples `first..first + 2^k` of `dim` put exactly one point in
    /// every elementary interval of area 2^-k (all 2^-a × 2^-(k-a) boxes).
    fn assert_net(sampler: &PixelSampler, dim: u32, first: u32, k: u32) {
        let count = 1u32 << k;
        for split in 0..=k {
            let (columns, rows) = (1u32 << split, 1u32 << (k - split));
            let mut hit = vec![0u8; count as usize];
            for i in first..first + count {
                let p = sampler.sample_2d(i, dim);
                assert!((0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y));
                // Exact: the coordinates are multiples of 2^-24 and k ≤ 24.
                let (cx, cy) = ((p.x * columns as f32) as u32, (p.y * rows as f32) as u32);
                hit[(cy * columns + cx) as usize] += 1;
            }
            assert!(
                hit.iter().all(|&h| h == 1),
                "dim {dim}, samples {first}..+{count}, {columns}×{rows} boxes: {hit:?}"
            );
        }
    }

    #[test]
    fn every_2d_pattern_is_a_0_2_net_for_powers_of_two() {
        for k in 2..=8 {
            for (px, py, seed) in [(0, 0, 0), (17, 3, 0), (5, 900, 12345), (u32::MAX, 1, 7)] {
                let sampler = sobol_sampler(px, py, seed, 16);
                for dim in [0, 1, 2, 5, 63, 64, 1000, u32::MAX] {
                    assert_net(&sampler, dim, 0, k);
                    // Later aligned blocks (more rounds of samples) are nets too.
                    assert_net(&sampler, dim, 3 << k, k);
                }
            }
        }
    }

    #[test]
    fn every_1d_pattern_is_stratified_for_powers_of_two() {
        for k in 0..=10 {
            let count = 1u32 << k;
            for (px, seed) in [(0, 0), (31, 4), (7, 99)] {
                let sampler = sobol_sampler(px, 2, seed, 8);
                for dim in [0, 2, 3, 64, 4097] {
                    let mut hit = vec![0u8; count as usize];
                    for i in count..2 * count {
                        let u = sampler.sample_1d(i, dim);
                        assert!((0.0..1.0).contains(&u));
                        hit[(u * count as f32) as usize] += 1;
                    }
                    assert!(hit.iter().all(|&h| h == 1), "k {k} dim {dim}: {hit:?}");
                }
            }
        }
    }

    fn assert_cached_equals_pure(
        cache: &mut PatternCache,
        sampler: &PixelSampler,
        index: u32,
        dim: u32,
    ) {
        let (cached, pure) = (
            sampler.sample_2d_cached(cache, index, dim),
            sampler.sample_2d(index, dim),
        );
        assert_eq!(
            (cached.x.to_bits(), cached.y.to_bits()),
            (pure.x.to_bits(), pure.y.to_bits()),
            "{:?} 2-D index {index} dim {dim}",
            sampler.kind()
        );
        assert_eq!(
            sampler.sample_1d_cached(cache, index, dim).to_bits(),
            sampler.sample_1d(index, dim).to_bits(),
            "{:?} 1-D index {index} dim {dim}",
            sampler.kind()
        );
    }

    #[test]
    fn cached_samples_equal_pure_samples() {
        // The cache keeps the seeds of dimensions below CACHED_DIMS for every
        // index: beyond n² (converged renders draw up to 4096 samples and
        // more), at 2^16 and up to u32::MAX, and for n far beyond the
        // stratified tables. Pixels alternate, and so do sampler kinds sharing
        // one cache (a render's stratified pass, then a Sobol one).
        let mut cache = PatternCache::default();
        let far_indices = [
            4095,
            4096,
            4097,
            1 << 16,
            (1 << 16) + 1,
            1 << 24,
            u32::MAX - 1,
            u32::MAX,
        ];
        for n in [1, 3, 4, 8, 128, 4096] {
            for (px, py) in [(0, 0), (4, 1), (0, 0)] {
                let sampler = sobol_sampler(px, py, 11, n);
                for dim in [0, 1, 7, 63, 64, 500] {
                    let near = 0..(2 * n * n).min(600);
                    for index in near.chain(far_indices) {
                        assert_cached_equals_pure(&mut cache, &sampler, index, dim);
                    }
                }
            }
        }
        for n in [2, 8, 100] {
            for kind in [
                SamplerKind::Sobol,
                SamplerKind::Stratified,
                SamplerKind::Independent,
                SamplerKind::Sobol,
            ] {
                let sampler = PixelSampler::new(kind, 6, 6, 2, n, true);
                for dim in [0, 2, 5, 63] {
                    for index in (0..2 * n * n).step_by(7).chain(far_indices) {
                        assert_cached_equals_pure(&mut cache, &sampler, index, dim);
                    }
                }
            }
        }
    }

    #[test]
    fn samples_are_pure_functions_of_pixel_index_dimension_and_seed() {
        let a = sobol_sampler(9, 4, 77, 4);
        let forward: Vec<(Vec2, f32)> = (0..64)
            .map(|i| (a.sample_2d(i, 3), a.sample_1d(i, 3)))
            .collect();
        let b = sobol_sampler(9, 4, 77, 4);
        for i in (0..64).rev() {
            assert_eq!(forward[i as usize].0, b.sample_2d(i, 3));
            assert_eq!(forward[i as usize].1.to_bits(), b.sample_1d(i, 3).to_bits());
        }
        // The pattern depends on the seed, the pixel and the dimension.
        for other in [sobol_sampler(9, 4, 78, 4), sobol_sampler(10, 4, 77, 4)] {
            assert_ne!(forward[0].0, other.sample_2d(0, 3));
        }
        assert_ne!(forward[0].0, a.sample_2d(0, 4));
    }

    /// Pearson correlation of `pairs`.
    fn correlation(pairs: &[(f64, f64)]) -> f64 {
        let n = pairs.len() as f64;
        let (mx, my) = pairs
            .iter()
            .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
        let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
        for &(x, y) in pairs {
            sxy += (x - mx) * (y - my);
            sxx += (x - mx) * (x - mx);
            syy += (y - my) * (y - my);
        }
        sxy / (sxx * syy).sqrt()
    }

    #[test]
    fn dimensions_of_one_pixel_are_decorrelated() {
        // 4096 pixels × 16 samples. If the pairing of two dimensions' points
        // were random, the sample correlation would have standard error
        // 1/√65536 ≈ 0.0039; 5σ is 0.02. Without the index shuffle every
        // dimension would use the same Sobol point and x₃ = x₅ up to a
        // scramble, giving |correlation| of order 1 in each pixel.
        let (pixels, spp) = (64u32, 16u32);
        let mut same_kind = Vec::new();
        let mut cross = Vec::new();
        let mut one_d = Vec::new();
        let mut joint = vec![0.0f64; 64];
        for px in 0..pixels {
            for py in 0..pixels {
                let s = sobol_sampler(px, py, 3, 4);
                for i in 0..spp {
                    let (a, b) = (s.sample_2d(i, 3), s.sample_2d(i, 5));
                    same_kind.push((f64::from(a.x), f64::from(b.x)));
                    cross.push((f64::from(a.y), f64::from(s.sample_1d(i, 3))));
                    one_d.push((f64::from(s.sample_1d(i, 2)), f64::from(s.sample_1d(i, 6))));
                    joint[((a.x * 8.0) as usize) * 8 + (b.x * 8.0) as usize] += 1.0;
                }
            }
        }
        for (what, pairs) in [
            ("x3/x5", &same_kind),
            ("y3/1-D 3", &cross),
            ("1-D 2/6", &one_d),
        ] {
            let r = correlation(pairs);
            assert!(r.abs() < 0.02, "{what}: correlation {r}");
        }
        // The joint histogram of (x₃, x₅) is uniform too (any dependence, not
        // only a linear one). Stratification makes the marginals more even
        // than chance, so the statistic can only be smaller, never larger.
        let expected = vec![f64::from(pixels * pixels * spp) / 64.0; 64];
        let outcome = pooled_chi2(&joint, &expected, 5.0);
        assert!(outcome.p_value > 0.001, "{outcome:?}");
    }

    #[test]
    fn neighbouring_pixels_get_unrelated_patterns() {
        let mut pairs = Vec::new();
        for p in 0..4096 {
            let (a, b) = (sobol_sampler(p, 0, 0, 4), sobol_sampler(p + 1, 0, 0, 4));
            for i in 0..16 {
                pairs.push((
                    f64::from(a.sample_2d(i, 0).x),
                    f64::from(b.sample_2d(i, 0).x),
                ));
            }
        }
        let r = correlation(&pairs);
        assert!(r.abs() < 0.02, "correlation {r}");
    }

    /// RMS error over `pixels` pixels of the `spp`-sample estimate of ∫f over [0,1)².
    fn rms_error(
        kind: SamplerKind,
        spp_per_axis: u32,
        pixels: u32,
        f: impl Fn(f64, f64) -> f64,
        exact: f64,
    ) -> f64 {
        let mut sum_sq = 0.0;
        for p in 0..pixels {
            let s = PixelSampler::new(kind, p % 97, p / 97, 21, spp_per_axis, true);
            let spp = s.samples_per_pixel();
            let mut estimate = 0.0;
            for i in 0..spp {
                let u = s.sample_2d(i, 4);
                estimate += f(f64::from(u.x), f64::from(u.y));
            }
            let error = estimate / f64::from(spp) - exact;
            sum_sq += error * error;
        }
        (sum_sq / f64::from(pixels)).sqrt()
    }

    /// A disc of radius 0.4 about (0.45, 0.5): an edge, like a shadow boundary.
    fn disc(x: f64, y: f64) -> f64 {
        f64::from(u8::from((x - 0.45).powi(2) + (y - 0.5).powi(2) < 0.16))
    }
    const DISC_AREA: f64 = std::f64::consts::PI * 0.16;

    /// exp(−((x−½)² + (y−½)²)/(2·0.2²)): smooth; its integral over the square
    /// is 2π·0.2²·(erf(0.5/(0.2√2)))², with erf(1.767767) = 0.987580669 (A&S 7.1).
    fn bump(x: f64, y: f64) -> f64 {
        (-((x - 0.5).powi(2) + (y - 0.5).powi(2)) / 0.08).exp()
    }
    fn bump_integral() -> f64 {
        2.0 * std::f64::consts::PI * 0.04 * 0.987_580_669f64.powi(2)
    }

    /// Least-squares slope of log RMS against log spp.
    fn slope(points: &[(f64, f64)]) -> f64 {
        let logs: Vec<(f64, f64)> = points.iter().map(|&(n, e)| (n.ln(), e.ln())).collect();
        let n = logs.len() as f64;
        let (mx, my) = logs
            .iter()
            .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
        let sxy: f64 = logs.iter().map(|&(x, y)| (x - mx) * (y - my)).sum();
        let sxx: f64 = logs.iter().map(|&(x, _)| (x - mx) * (x - mx)).sum();
        sxy / sxx
    }

    #[test]
    fn sobol_converges_faster_than_independent_sampling() {
        // Owen-scrambled nets: variance O(N^-1.5) for an integrand with a
        // smooth edge (RMS slope −0.75) and O(N^-3) for a smooth one (slope
        // −1.5), against −0.5 for independent samples (Owen 1997; Owen 1998,
        // "Scrambling Sobol' and Niederreiter–Xing points"). 2000 pixels give
        // each RMS to about ±1.6% (√(1/2P)), so the fitted slopes are good
        // to a few hundredths. Measured: −0.81 (disc) and −1.37 (bump, whose
        // 16-spp point is not yet asymptotic).
        let pixels = 2000;
        let sizes = [4u32, 8, 16, 32];
        let disc_errors: Vec<(f64, f64)> = sizes
            .iter()
            .map(|&n| {
                (
                    f64::from(n * n),
                    rms_error(SamplerKind::Sobol, n, pixels, disc, DISC_AREA),
                )
            })
            .collect();
        let bump_errors: Vec<(f64, f64)> = sizes
            .iter()
            .map(|&n| {
                (
                    f64::from(n * n),
                    rms_error(SamplerKind::Sobol, n, pixels, bump, bump_integral()),
                )
            })
            .collect();
        let (disc_slope, bump_slope) = (slope(&disc_errors), slope(&bump_errors));
        assert!(
            disc_slope < -0.65 && disc_slope > -0.9,
            "disc slope {disc_slope}: {disc_errors:?}"
        );
        assert!(
            bump_slope < -1.2,
            "bump slope {bump_slope}: {bump_errors:?}"
        );
        // And at 64 spp well below independent sampling (measured 2.6×).
        let independent = rms_error(SamplerKind::Independent, 8, pixels, disc, DISC_AREA);
        assert!(
            disc_errors[1].1 * 2.0 < independent,
            "{disc_errors:?} vs {independent}"
        );
    }

    #[test]
    fn sobol_beats_stratified_at_64_spp_on_a_smooth_integrand() {
        // The stratified patterns are correlated multi-jittered: jittered
        // cells (variance O(N^-2) for smooth f) plus 1-D projections as fine as
        // Sobol's. On a smooth, non-separable integrand Owen's O(N^-3) wins by a
        // ratio that grows as N^-0.5: measured ≈ 2.2× at 64 spp (and ≈ 5× at 256,
        // 11× at 1024); demand 1.5×, far outside the ±2% noise of 4000 pixels.
        let exact = (1f64.cos() + 2f64.cos() - 3f64.cos() - 1.0) / 2.0;
        let wave = |x: f64, y: f64| (x + 2.0 * y).cos();
        let pixels = 4000;
        let sobol = rms_error(SamplerKind::Sobol, 8, pixels, wave, exact);
        let stratified = rms_error(SamplerKind::Stratified, 8, pixels, wave, exact);
        assert!(
            sobol * 1.5 < stratified,
            "cos(x+2y): sobol {sobol} stratified {stratified}"
        );
        // On an edge both converge as N^-0.75 and multi-jitter's constant is
        // the smaller one (measured: Sobol ≈ 1.15× its RMSE at 64 spp); check
        // Sobol stays within 1.3× so a regression of the scrambling shows.
        let sobol_disc = rms_error(SamplerKind::Sobol, 8, pixels, disc, DISC_AREA);
        let stratified_disc = rms_error(SamplerKind::Stratified, 8, pixels, disc, DISC_AREA);
        assert!(
            sobol_disc < 1.3 * stratified_disc,
            "disc: sobol {sobol_disc} stratified {stratified_disc}"
        );
    }
}
