//! Per-pixel sample patterns: Cook's scheme of one stratified pattern per
//! stochastic dimension, each shuffled independently so the dimensions are
//! decorrelated (Cook, Porter & Carpenter 1984; Cook 1986, "Stochastic sampling
//! in computer graphics").
//!
//! Sample `index` of dimension `dim` in a pixel is a pure function of
//! `(pixel, seed, dim, index)`, so any sample can be computed in any order on
//! any thread and gives the same bits. For n ≤ [`MAX_TABLED_STRATA_PER_AXIS`]
//! the shuffles are Fisher–Yates shuffles driven by a counter-based hash of
//! (pixel, dim, round, position): exactly uniform over permutations (up to the
//! hash), and cheap when a [`PatternCache`] keeps each dimension's shuffle for
//! the pixel being rendered (a few ns per sample instead of a whole shuffle).
//! Larger n (thousands of strata) use hash-keyed permutations evaluated
//! pointwise instead: [`permute_square`] (a Feistel network on the n×n grid of
//! strata) for the order of the strata, Kensler's [`permute`] for the sub-strata.
//!
//! A stratified 2-D pattern is correlated multi-jittered in the sense of
//! Kensler (2013, "Correlated Multi-Jittered Sampling", Pixar Technical Memo 13-01):
//! sample `index` lands in coarse cell `perm_dim(index)` of the n×n grid, and
//! inside that cell in one of n×n sub-cells chosen so that the n² samples also
//! occupy each of the n² columns and each of the n² rows exactly once (the
//! N-rooks property of Chiu, Shirley & Wang 1994, "Multi-jittered sampling").
//! That costs two more (cheap, length-n) permutations per sample and makes the 1-D
//! projections (e.g. the time or the lens radius alone) as well stratified as a
//! 1-D pattern of n² strata.

use super::rng::{
    hash3, hash4_64, hash4_64_from_prefix, hash4_64_prefix, mix32, unit_f32, unit_pair, SplitMix64,
    ONE_MINUS_EPSILON,
};
use super::sobol::{
    sobol_1d, sobol_1d_with_seeds, sobol_2d, sobol_2d_with_seeds, Sobol1dSeeds, Sobol2dSeeds,
};
use crate::math::Vec2;

/// How a [`PixelSampler`] places its samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SamplerKind {
    /// One jittered (or centred) sample per stratum, strata shuffled per dimension.
    Stratified,
    /// Independent uniform samples: the baseline stratification is measured against.
    Independent,
    /// Owen-scrambled Sobol points with per-(pixel, dimension) shuffled indices
    /// ([`super::sobol`]): a (0,2)-sequence per 2-D dimension. Best with a
    /// power-of-two sample count (n = 2, 4, 8, 16 …); `jitter` does not affect it.
    Sobol,
}

/// Strata per axis are capped so that n² ≤ 2²⁴: stratum indices then stay exact
/// in `f32`, and n² fits a `u32` with room for rounds of further samples.
pub const MAX_STRATA_PER_AXIS: u32 = 4096;

/// Up to this many strata per axis (4096 strata), stratum orders are
/// Fisher–Yates shuffles (tables of n² + 2n entries); above, pointwise permutations.
pub const MAX_TABLED_STRATA_PER_AXIS: u32 = 64;

/// Dimensions 0..CACHED_DIMS keep their shuffles in a [`PatternCache`].
pub const CACHED_DIMS: u32 = 64;

/// Purpose tags that separate the hashes drawn for one (pixel, dimension, round),
/// so the 1-D and 2-D patterns of one dimension number are independent too.
const TAG_CELL_ORDER_2D: u32 = 0;
const TAG_CELL_ORDER_1D: u32 = 1;
const TAG_JITTER_2D: u32 = 2;
const TAG_JITTER_1D: u32 = 3;
const TAG_INDEPENDENT_2D: u32 = 4;
const TAG_INDEPENDENT_1D: u32 = 5;
/// Derives the row sub-strata seed from the column one (the fractional part of √11).
const SUB_ROW_KEY: u32 = 0x510e_527f;

/// The sample patterns of one pixel. Cheap to build (one hash) and `Copy`.
#[derive(Clone, Copy, Debug)]
pub struct PixelSampler {
    kind: SamplerKind,
    strata_per_axis: u32,
    strata: u32,
    /// 1 / `strata` where that is exact (a power of two), else 0: what
    /// [`point_in_stratum`] divides by, found once.
    strata_reciprocal: f32,
    pixel_key: u32,
    /// (px, py, seed): what a [`PatternCache`] checks to know whose tables it holds.
    pixel: (u32, u32, u32),
    jitter: bool,
    /// What a [`PatternCache`] can serve for this sampler.
    cached_by: CachedBy,
}

/// What a [`PatternCache`] keeps for a sampler's dimensions below [`CACHED_DIMS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum CachedBy {
    /// Nothing: independent samples, or stratified ones too large for tables.
    Nothing,
    /// The composed shuffles of round 0 (indices below n²).
    StratifiedTables,
    /// Nothing kept, the shuffles made in the cache's scratch for each
    /// lookup: a job of one sample, which would use one entry of the tables.
    StratifiedScratch,
    /// The scramble seeds, which serve every index.
    SobolSeeds,
}

impl PixelSampler {
    /// `n`: strata per axis (N of Rayshade's `samples N`); samples per pixel = n*n.
    /// `n` is clamped to 1..=[`MAX_STRATA_PER_AXIS`]. `jitter` false puts each
    /// stratified sample at its stratum's centre (Rayshade's `nojitter`); it does
    /// not affect [`SamplerKind::Independent`] or [`SamplerKind::Sobol`].
    pub fn new(
        kind: SamplerKind,
        px: u32,
        py: u32,
        seed: u32,
        n: u32,
        jitter: bool,
    ) -> PixelSampler {
        let strata_per_axis = n.clamp(1, MAX_STRATA_PER_AXIS);
        let strata = strata_per_axis * strata_per_axis;
        PixelSampler {
            kind,
            strata_per_axis,
            strata,
            strata_reciprocal: if strata.is_power_of_two() {
                1.0 / strata as f32
            } else {
                0.0
            },
            pixel_key: hash3(px, py, seed),
            pixel: (px, py, seed),
            jitter,
            cached_by: match kind {
                SamplerKind::Stratified if strata_per_axis <= MAX_TABLED_STRATA_PER_AXIS => {
                    CachedBy::StratifiedTables
                }
                SamplerKind::Sobol => CachedBy::SobolSeeds,
                _ => CachedBy::Nothing,
            },
        }
    }

    /// The same patterns, jittered or not (the cached tables do not depend on
    /// it): Rayshade jitters its lens points even under `nojitter`.
    #[inline]
    pub fn with_jitter(self, jitter: bool) -> PixelSampler {
        PixelSampler { jitter, ..self }
    }

    #[inline]
    pub fn samples_per_pixel(&self) -> u32 {
        self.strata
    }

    #[inline]
    pub fn kind(&self) -> SamplerKind {
        self.kind
    }

    #[inline]
    pub fn strata_per_axis(&self) -> u32 {
        self.strata_per_axis
    }

    /// The same patterns, for a job that draws one sample: a cache serving it
    /// shuffles each lookup's pattern in its scratch and keeps nothing, rather
    /// than composing tables of n² entries of which the job reads one. The
    /// values are identical.
    #[inline]
    pub fn for_one_sample(self) -> PixelSampler {
        let cached_by = match self.cached_by {
            CachedBy::StratifiedTables => CachedBy::StratifiedScratch,
            other => other,
        };
        PixelSampler { cached_by, ..self }
    }

    /// Point in [0,1)² for sample `index` of dimension `dim` (any u32).
    ///
    /// Indices 0..n² form one stratified, multi-jittered pattern; each further
    /// block of n² indices (a "round") is another such pattern, shuffled afresh,
    /// so adaptive refinement can keep drawing well-distributed samples.
    #[inline]
    pub fn sample_2d(&self, index: u32, dim: u32) -> Vec2 {
        match self.kind {
            SamplerKind::Independent => {
                let (x, y) = unit_pair(hash4_64(self.pixel_key, dim, index, TAG_INDEPENDENT_2D));
                Vec2::new(x, y)
            }
            SamplerKind::Stratified => self.stratified_2d(index, dim),
            SamplerKind::Sobol => sobol_2d(self.pixel_key, dim, index),
        }
    }

    /// Value in [0,1) for sample `index` of dimension `dim`, stratified over n*n
    /// 1-D strata (each round of n² indices hits each stratum once).
    #[inline]
    pub fn sample_1d(&self, index: u32, dim: u32) -> f32 {
        match self.kind {
            SamplerKind::Independent => {
                unit_f32((hash4_64(self.pixel_key, dim, index, TAG_INDEPENDENT_1D) >> 32) as u32)
            }
            SamplerKind::Sobol => sobol_1d(self.pixel_key, dim, index),
            SamplerKind::Stratified => {
                let local = index % self.strata;
                let stratum = if self.is_tabled() {
                    let mut table = [0u16; TABLE_CAPACITY];
                    let table = &mut table[..self.strata as usize];
                    self.fill_order_1d(index / self.strata, dim, table);
                    u32::from(table[local as usize])
                } else {
                    self.pointwise_order_1d(index, dim)
                };
                self.place_1d(stratum, index, dim)
            }
        }
    }

    /// [`Self::sample_2d`], with the shuffles (or Sobol's scramble seeds) of
    /// dimensions below [`CACHED_DIMS`] kept in `cache` (which follows the
    /// pixel: give it samples of another pixel and it starts afresh). The
    /// values are identical.
    #[inline(always)]
    pub fn sample_2d_cached(&self, cache: &mut PatternCache, index: u32, dim: u32) -> Vec2 {
        if dim >= CACHED_DIMS {
            return self.sample_2d_uncached(index, dim);
        }
        match self.cached_by {
            CachedBy::StratifiedTables if index < self.strata => {
                self.stratified_2d_cached(cache, index, dim)
            }
            CachedBy::SobolSeeds => sobol_2d_with_seeds(cache.sobol_seeds_2d(self, dim), index),
            CachedBy::StratifiedScratch if index < self.strata => {
                cache.one_sample_2d(self, index, dim)
            }
            _ => self.sample_2d_uncached(index, dim),
        }
    }

    /// The tabled case of [`Self::sample_2d_cached`].
    #[inline(always)]
    fn stratified_2d_cached(&self, cache: &mut PatternCache, index: u32, dim: u32) -> Vec2 {
        let (fine, jitter_prefix) = cache.fine_strata_2d(self, dim);
        let [fine_x, fine_y] = fine[index as usize];
        let (fine_x, fine_y) = (u32::from(fine_x), u32::from(fine_y));
        if !self.jitter {
            // Unjittered samples sit at the centres of the coarse cells.
            let n = self.strata_per_axis;
            return Vec2::new(
                point_in_stratum(fine_x / n, 0.5, n),
                point_in_stratum(fine_y / n, 0.5, n),
            );
        }
        // `place_fine_2d` with the (pixel, dim) half of its hash cached: same bits.
        let (jx, jy) = unit_pair(hash4_64_from_prefix(jitter_prefix, index, TAG_JITTER_2D));
        Vec2::new(
            self.point_in_fine_stratum(fine_x, jx),
            self.point_in_fine_stratum(fine_y, jy),
        )
    }

    /// [`point_in_stratum`] of the n² fine strata, its reciprocal found once.
    #[inline(always)]
    fn point_in_fine_stratum(&self, stratum: u32, offset: f32) -> f32 {
        let x = stratum as f32 + offset;
        let q = if self.strata_reciprocal > 0.0 {
            x * self.strata_reciprocal
        } else {
            x / self.strata as f32
        };
        below_one(q)
    }

    /// The rare case of [`Self::sample_2d_cached`], kept out of line so that the
    /// cached lookup inlines small.
    #[inline(never)]
    fn sample_2d_uncached(&self, index: u32, dim: u32) -> Vec2 {
        self.sample_2d(index, dim)
    }

    /// [`Self::sample_1d`], with cached shuffles as in [`Self::sample_2d_cached`].
    #[inline]
    pub fn sample_1d_cached(&self, cache: &mut PatternCache, index: u32, dim: u32) -> f32 {
        if dim >= CACHED_DIMS {
            return self.sample_1d(index, dim);
        }
        match self.cached_by {
            CachedBy::StratifiedTables if index < self.strata => {
                let stratum = u32::from(cache.table_1d(self, dim)[index as usize]);
                self.place_1d(stratum, index, dim)
            }
            CachedBy::SobolSeeds => sobol_1d_with_seeds(cache.sobol_seeds_1d(self, dim), index),
            CachedBy::StratifiedScratch if index < self.strata => {
                cache.one_sample_1d(self, index, dim)
            }
            _ => self.sample_1d(index, dim),
        }
    }

    #[inline]
    fn is_tabled(&self) -> bool {
        self.strata_per_axis <= MAX_TABLED_STRATA_PER_AXIS
    }

    fn pointwise_order_1d(&self, index: u32, dim: u32) -> u32 {
        let (round, local) = (index / self.strata, index % self.strata);
        let order_seed = (hash4_64(self.pixel_key, dim, round, TAG_CELL_ORDER_1D) >> 32) as u32;
        permute_square(local, self.strata_per_axis, order_seed)
    }

    #[inline]
    fn place_1d(&self, stratum: u32, index: u32, dim: u32) -> f32 {
        let offset = if self.jitter {
            unit_f32((hash4_64(self.pixel_key, dim, index, TAG_JITTER_1D) >> 32) as u32)
        } else {
            0.5
        };
        self.point_in_fine_stratum(stratum, offset)
    }

    /// The order of the n² 1-D strata for `round` of `dim`: a Fisher–Yates shuffle.
    fn fill_order_1d(&self, round: u32, dim: u32, table: &mut [u16]) {
        let seed = (hash4_64(self.pixel_key, dim, round, TAG_CELL_ORDER_1D) >> 32) as u32;
        shuffle(table, seed);
    }

    /// The tables of one 2-D pattern: cell order (n²), then the sub-column of
    /// each row (n), then the sub-row of each column (n).
    fn fill_tables_2d(&self, round: u32, dim: u32, tables: &mut [u16]) {
        let n = self.strata_per_axis as usize;
        let seeds = hash4_64(self.pixel_key, dim, round, TAG_CELL_ORDER_2D);
        let (order, subs) = tables.split_at_mut(n * n);
        let (sub_columns, sub_rows) = subs.split_at_mut(n);
        shuffle(order, (seeds >> 32) as u32);
        shuffle(sub_columns, seeds as u32);
        shuffle(sub_rows, mix32(seeds as u32 ^ SUB_ROW_KEY));
    }

    fn stratified_2d(&self, index: u32, dim: u32) -> Vec2 {
        let n = self.strata_per_axis;
        let (round, local) = (index / self.strata, index % self.strata);
        let (column, row, sub_column, sub_row) = if self.is_tabled() {
            let mut tables = [0u16; TABLE_CAPACITY];
            let nu = n as usize;
            let tables = &mut tables[..nu * nu + 2 * nu];
            self.fill_tables_2d(round, dim, tables);
            let cell = u32::from(tables[local as usize]);
            let (column, row) = (cell % n, cell / n);
            (
                column,
                row,
                u32::from(tables[nu * nu + row as usize]),
                u32::from(tables[nu * nu + nu + column as usize]),
            )
        } else {
            // One 64-bit hash gives the seeds of the cell order and of the column
            // sub-stratum permutation; the row sub-strata's seed is the latter
            // re-mixed (a bijection, so a different but equally random seed). All
            // depend on (pixel, dim, round) only, never on `index`.
            let seeds = hash4_64(self.pixel_key, dim, round, TAG_CELL_ORDER_2D);
            let cell = permute_square(local, n, (seeds >> 32) as u32);
            let (column, row) = (cell % n, cell / n);
            (
                column,
                row,
                permute(row, n, seeds as u32),
                permute(column, n, mix32(seeds as u32 ^ SUB_ROW_KEY)),
            )
        };
        self.place_2d(column, row, sub_column, sub_row, index, dim)
    }

    /// The point of sample `index` in cell (column, row), given the sub-strata.
    ///
    /// Correlated multi-jitter (Kensler 2013, §4): the sub-column used inside a
    /// cell depends only on the cell's row and the sub-row only on its column,
    /// each through a permutation of 0..n. Hence within any column the n cells
    /// use n distinct sub-columns, and the n² x-values fall in n² distinct fine
    /// strata (likewise for y).
    #[inline]
    fn place_2d(
        &self,
        column: u32,
        row: u32,
        sub_column: u32,
        sub_row: u32,
        index: u32,
        dim: u32,
    ) -> Vec2 {
        let n = self.strata_per_axis;
        if !self.jitter {
            return Vec2::new(
                point_in_stratum(column, 0.5, n),
                point_in_stratum(row, 0.5, n),
            );
        }
        self.place_fine_2d(column * n + sub_column, row * n + sub_row, index, dim)
    }

    /// The jittered point of sample `index` in fine strata (`fine_x`, `fine_y`)
    /// of the n² × n² grid.
    #[inline(always)]
    fn place_fine_2d(&self, fine_x: u32, fine_y: u32, index: u32, dim: u32) -> Vec2 {
        let (jx, jy) = unit_pair(hash4_64(self.pixel_key, dim, index, TAG_JITTER_2D));
        Vec2::new(
            self.point_in_fine_stratum(fine_x, jx),
            self.point_in_fine_stratum(fine_y, jy),
        )
    }
}

/// Room for the tables of one 2-D pattern at the largest tabled n.
const TABLE_CAPACITY: usize = (MAX_TABLED_STRATA_PER_AXIS * MAX_TABLED_STRATA_PER_AXIS
    + 2 * MAX_TABLED_STRATA_PER_AXIS) as usize;

/// Fills `table` with a permutation of 0..len: Fisher–Yates (Knuth's Algorithm
/// P), driven by the SplitMix64 sequence started at `seed` (Steele, Lea & Flood
/// 2014), each 64-bit output serving two positions. A pure function of `seed`;
/// with an ideal generator every permutation is equally likely.
fn shuffle(table: &mut [u16], seed: u32) {
    for (i, slot) in table.iter_mut().enumerate() {
        *slot = i as u16;
    }
    let mut sequence = SplitMix64::new(u64::from(seed) ^ SHUFFLE_KEY);
    let mut i = table.len();
    while i > 1 {
        let bits = sequence.next();
        i -= 1;
        table.swap(i, below((bits >> 32) as u32, i as u32 + 1) as usize);
        if i > 1 {
            i -= 1;
            table.swap(i, below(bits as u32, i as u32 + 1) as usize);
        }
    }
}

/// Starts the shuffles' sequences away from the hashes' inputs (the fractional
/// part of √13).
const SHUFFLE_KEY: u64 = 0x9b05_688c_2b3e_6c1f;

/// The shuffles of the first [`CACHED_DIMS`] dimensions of one pixel, computed
/// when first asked for. One per thread, reused from pixel to pixel: it never
/// allocates after the first pixel of a sample count.
#[derive(Default)]
pub struct PatternCache {
    /// The pixel, seed, n and kind of cache the tables belong to. (The kind
    /// too, so that the stratified tables are sized for n exactly when a
    /// stratified sampler uses them: Sobol's n may be far beyond tabling.)
    owner: Option<((u32, u32, u32), u32, CachedBy)>,
    stride_2d: usize,
    stride_1d: usize,
    /// Scratch for the shuffles of one 2-D pattern.
    tables_2d: Vec<u16>,
    /// Per cached dimension, n² entries: the fine x and y strata (0..n²) of each
    /// sample of round 0, the shuffles already composed, so that a lookup needs
    /// no division.
    fine_2d: Vec<[u16; 2]>,
    /// Per cached dimension, the (pixel, dim) half of the jitter hash.
    jitter_prefix_2d: Vec<u64>,
    tables_1d: Vec<u16>,
    /// Per cached dimension, the Sobol scramble seeds of the 2-D and 1-D patterns.
    sobol_2d: Vec<Sobol2dSeeds>,
    sobol_1d: Vec<Sobol1dSeeds>,
    /// Bit d: the entries of dimension d are filled in.
    valid_2d: u64,
    valid_1d: u64,
}

impl PatternCache {
    #[inline(always)]
    fn follow(&mut self, sampler: &PixelSampler) {
        let owner = Some((sampler.pixel, sampler.strata_per_axis, sampler.cached_by));
        if self.owner != owner {
            self.restart(sampler);
        }
    }

    #[cold]
    #[inline(never)]
    fn restart(&mut self, sampler: &PixelSampler) {
        self.owner = Some((sampler.pixel, sampler.strata_per_axis, sampler.cached_by));
        self.valid_2d = 0;
        self.valid_1d = 0;
        match sampler.cached_by {
            CachedBy::StratifiedTables | CachedBy::StratifiedScratch => {
                self.size_stratified_tables(sampler)
            }
            CachedBy::SobolSeeds => {
                self.sobol_2d
                    .resize(CACHED_DIMS as usize, Sobol2dSeeds::default());
                self.sobol_1d
                    .resize(CACHED_DIMS as usize, Sobol1dSeeds::default());
            }
            CachedBy::Nothing => {}
        }
    }

    fn size_stratified_tables(&mut self, sampler: &PixelSampler) {
        let n = sampler.strata_per_axis as usize;
        self.stride_2d = n * n + 2 * n;
        self.stride_1d = n * n;
        self.tables_2d.resize(self.stride_2d, 0);
        self.jitter_prefix_2d.resize(CACHED_DIMS as usize, 0);
        // The per-dimension tables grow as dimensions are first used (most
        // renders use one or two): zeroing room for all of them cost more
        // than a tile's worth of lookups.
    }

    /// The Sobol seeds of the 2-D pattern of `dim` (`dim < CACHED_DIMS`).
    #[inline(always)]
    fn sobol_seeds_2d(&mut self, sampler: &PixelSampler, dim: u32) -> Sobol2dSeeds {
        self.follow(sampler);
        if self.valid_2d & (1 << dim) == 0 {
            self.fill_sobol_seeds_2d(sampler, dim);
        }
        self.sobol_2d[dim as usize]
    }

    #[cold]
    #[inline(never)]
    fn fill_sobol_seeds_2d(&mut self, sampler: &PixelSampler, dim: u32) {
        self.sobol_2d[dim as usize] = Sobol2dSeeds::new(sampler.pixel_key, dim);
        self.valid_2d |= 1 << dim;
    }

    /// The Sobol seeds of the 1-D pattern of `dim` (`dim < CACHED_DIMS`).
    #[inline(always)]
    fn sobol_seeds_1d(&mut self, sampler: &PixelSampler, dim: u32) -> Sobol1dSeeds {
        self.follow(sampler);
        if self.valid_1d & (1 << dim) == 0 {
            self.fill_sobol_seeds_1d(sampler, dim);
        }
        self.sobol_1d[dim as usize]
    }

    #[cold]
    #[inline(never)]
    fn fill_sobol_seeds_1d(&mut self, sampler: &PixelSampler, dim: u32) {
        self.sobol_1d[dim as usize] = Sobol1dSeeds::new(sampler.pixel_key, dim);
        self.valid_1d |= 1 << dim;
    }

    /// The fine strata of round 0 of `dim` (`dim < CACHED_DIMS`), n² entries.
    #[inline(always)]
    fn fine_strata_2d(&mut self, sampler: &PixelSampler, dim: u32) -> (&[[u16; 2]], u64) {
        self.follow(sampler);
        let range = dim as usize * self.stride_1d..(dim as usize + 1) * self.stride_1d;
        if self.valid_2d & (1 << dim) == 0 {
            self.fill_fine_2d(sampler, dim);
        }
        (&self.fine_2d[range], self.jitter_prefix_2d[dim as usize])
    }

    #[cold]
    #[inline(never)]
    fn fill_fine_2d(&mut self, sampler: &PixelSampler, dim: u32) {
        let n = sampler.strata_per_axis as usize;
        let tables = &mut self.tables_2d[..n * n + 2 * n];
        sampler.fill_tables_2d(0, dim, tables);
        let (order, subs) = tables.split_at(n * n);
        let (sub_columns, sub_rows) = subs.split_at(n);
        // As in `stratified_2d` and `place_2d`: cell (column, row), then the
        // sub-column chosen by the row and the sub-row chosen by the column.
        // One pass in sample order; for the usual power-of-two n the cell's
        // row and column are a shift and a mask.
        let end = (dim as usize + 1) * n * n;
        if self.fine_2d.len() < end {
            self.fine_2d.resize(end, [0; 2]);
        }
        let fine = &mut self.fine_2d[dim as usize * n * n..end];
        let compose = |column: usize, row: usize| {
            [
                (column * n) as u16 + sub_columns[row],
                (row * n) as u16 + sub_rows[column],
            ]
        };
        if n.is_power_of_two() {
            let (shift, mask) = (n.trailing_zeros(), n - 1);
            for (slot, &cell) in fine.iter_mut().zip(order) {
                let cell = usize::from(cell);
                *slot = compose(cell & mask, cell >> shift);
            }
        } else {
            let n32 = n as u32;
            for (slot, &cell) in fine.iter_mut().zip(order) {
                let cell = u32::from(cell);
                *slot = compose((cell % n32) as usize, (cell / n32) as usize);
            }
        }
        self.jitter_prefix_2d[dim as usize] = hash4_64_prefix(sampler.pixel_key, dim);
        self.valid_2d |= 1 << dim;
    }

    /// Sample `index` (below n²) of the 2-D pattern of `dim`, its shuffles
    /// made in the scratch: [`PixelSampler::stratified_2d`] without its table
    /// on the stack.
    #[inline(never)]
    fn one_sample_2d(&mut self, sampler: &PixelSampler, index: u32, dim: u32) -> Vec2 {
        self.follow(sampler);
        let n = sampler.strata_per_axis as usize;
        let tables = &mut self.tables_2d[..n * n + 2 * n];
        sampler.fill_tables_2d(0, dim, tables);
        let cell = u32::from(tables[index as usize]);
        let (column, row) = (cell % n as u32, cell / n as u32);
        let sub_column = u32::from(tables[n * n + row as usize]);
        let sub_row = u32::from(tables[n * n + n + column as usize]);
        sampler.place_2d(column, row, sub_column, sub_row, index, dim)
    }

    /// Sample `index` (below n²) of the 1-D pattern of `dim`, its shuffle
    /// made in the scratch: [`PixelSampler::sample_1d`] without its table on
    /// the stack.
    #[inline(never)]
    fn one_sample_1d(&mut self, sampler: &PixelSampler, index: u32, dim: u32) -> f32 {
        self.follow(sampler);
        let strata = sampler.strata as usize;
        if self.tables_1d.len() < strata {
            self.tables_1d.resize(strata, 0);
        }
        let table = &mut self.tables_1d[..strata];
        sampler.fill_order_1d(0, dim, table);
        sampler.place_1d(u32::from(table[index as usize]), index, dim)
    }

    #[inline]
    fn table_1d(&mut self, sampler: &PixelSampler, dim: u32) -> &[u16] {
        self.follow(sampler);
        let range = dim as usize * self.stride_1d..(dim as usize + 1) * self.stride_1d;
        if self.valid_1d & (1 << dim) == 0 {
            if self.tables_1d.len() < range.end {
                self.tables_1d.resize(range.end, 0);
            }
            sampler.fill_order_1d(0, dim, &mut self.tables_1d[range.clone()]);
            self.valid_1d |= 1 << dim;
        }
        &self.tables_1d[range]
    }
}

/// `(stratum + offset) / count`, clamped below 1: f32 rounding of the top
/// stratum plus an offset near 1 would otherwise give exactly 1.0.
#[inline]
fn point_in_stratum(stratum: u32, offset: f32, count: u32) -> f32 {
    let x = stratum as f32 + offset;
    // Dividing by a power of two is multiplying by its exact reciprocal (the
    // same bits), and a multiply is far cheaper; n² is a power of two for the
    // usual sample counts (Rayshade's `samples 4`, `8`, `16`...).
    let q = if count.is_power_of_two() {
        x * (1.0 / count as f32)
    } else {
        x / count as f32
    };
    below_one(q)
}

/// `q.min(ONE_MINUS_EPSILON)` without its NaN case (a NaN `q` gives the
/// bound either way): one instruction.
#[inline(always)]
fn below_one(q: f32) -> f32 {
    if q < ONE_MINUS_EPSILON {
        q
    } else {
        ONE_MINUS_EPSILON
    }
}

/// Rounds of the Feistel network in [`permute_square`]. Four make a
/// pseudo-random permutation of a large domain (Luby & Rackoff 1988); strata
/// grids have halves of 2–64 values, where six still left pairs of positions
/// measurably non-uniform (n = 3) and eight passed every test below.
const FEISTEL_ROUNDS: u32 = 8;

/// 2³²/φ, the usual Weyl-sequence increment: makes successive round keys distinct.
const GOLDEN_RATIO_32: u32 = 0x9e37_79b9;
/// Separates the final rotation's hash from the round keys' (the fractional part of √7).
const ROTATION_KEY: u32 = 0xa54f_f53a;

/// A uniform integer in 0..n from 32 random bits (multiply-shift range
/// reduction: bias below n/2³², no division).
#[inline]
fn below(bits: u32, n: u32) -> u32 {
    ((u64::from(bits) * u64::from(n)) >> 32) as u32
}

/// A pseudo-random permutation of 0..n², selected by `seed`, evaluated at
/// `index`: the order in which the strata of one dimension are visited.
///
/// An index is a pair (a, b) ∈ Z_n × Z_n (index = a·n + b), and each Feistel
/// round adds to one half, modulo n, a hash of the other half and the round
/// key. Every round is a bijection whatever the hash, so the network is a
/// permutation (Luby & Rackoff 1988, "How to construct pseudorandom
/// permutations from pseudorandom functions"; the modular-addition form for
/// arbitrary radix is that of the FFX/FF1 format-preserving ciphers, Bellare,
/// Rogaway & Spies 2010). Because the domain is exactly n², unlike a binary
/// Feistel network it needs no cycle walking. A final seeded rotation makes
/// every position exactly uniform over seeds.
///
/// Quality matters here because the same sample index is used in every
/// dimension: the pairing between two dimensions' strata is σ = π₂ ∘ π₁⁻¹, and
/// if σ had structure the dimensions would be correlated although each is
/// perfectly stratified. Tests check that (π(0), π(1)) and (σ(0), σ(1)) are
/// uniform over pairs for n = 2…8, and all 24 orderings equally likely for n = 2.
/// Kensler's hash permutation ([`permute`]) fails those tests for most n ≤ 5
/// (for n = 2 it reaches only 8 of the 24 orderings), which is why it is not
/// used for stratum orders.
#[inline]
pub fn permute_square(index: u32, n: u32, seed: u32) -> u32 {
    debug_assert!(n > 0 && n <= MAX_STRATA_PER_AXIS && index < n * n);
    let (mut high, mut low) = (index / n, index % n);
    let mut round_key = seed;
    for _ in 0..FEISTEL_ROUNDS / 2 {
        round_key = round_key.wrapping_add(GOLDEN_RATIO_32);
        high += below(mix32(low ^ round_key), n);
        if high >= n {
            high -= n;
        }
        round_key = round_key.wrapping_add(GOLDEN_RATIO_32);
        low += below(mix32(high ^ round_key), n);
        if low >= n {
            low -= n;
        }
    }
    let len = n * n;
    let rotated = high * n + low + below(mix32(seed ^ ROTATION_KEY), len);
    if rotated >= len {
        rotated - len
    } else {
        rotated
    }
}

/// A pseudo-random permutation of 0..len, selected by `seed`, evaluated at
/// `index` without storing it (Kensler 2013, "Correlated Multi-Jittered
/// Sampling", listing 3; the multipliers and shifts are the paper's, found by
/// its search for good avalanche).
///
/// Every step is a bijection on the low k bits (k = bits of `len − 1`) whose low
/// bits depend only on lower bits: xor with a constant, multiplication by an odd
/// number, `x ^= (x & mask) >> s`. The composition is therefore a permutation of
/// 0..2^k, and cycle walking (re-applying it until the value falls below `len`)
/// restricts it to 0..len in fewer than two passes on average.
///
/// Cheap (about a third of [`permute_square`]), but on small lengths it reaches
/// few orderings and its orderings for two seeds are correlated; it is used
/// where any permutation will do (the sub-strata of multi-jittering).
#[inline]
pub fn permute(index: u32, len: u32, seed: u32) -> u32 {
    debug_assert!(len > 0 && index < len);
    let mut mask = len - 1;
    mask |= mask >> 1;
    mask |= mask >> 2;
    mask |= mask >> 4;
    mask |= mask >> 8;
    mask |= mask >> 16;
    let p = seed;
    let mut i = index;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & mask) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & mask) >> 1;
        i = i.wrapping_mul(1 | (p >> 27));
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & mask) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & mask) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & mask) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= mask;
        i ^= i >> 5;
        if i < len {
            break;
        }
    }
    // (i + p) mod len, without overflow of i + p.
    ((u64::from(i) + u64::from(p)) % u64::from(len)) as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::{pooled_chi2, sidak_significance};

    const STRATIFIED: SamplerKind = SamplerKind::Stratified;
    const INDEPENDENT: SamplerKind = SamplerKind::Independent;

    fn cell_of(p: Vec2, n: u32) -> u32 {
        let (cx, cy) = ((p.x * n as f32) as u32, (p.y * n as f32) as u32);
        assert!(cx < n && cy < n, "{p:?} outside [0,1)²");
        cy * n + cx
    }

    #[test]
    fn permute_is_a_permutation_for_many_lengths_and_seeds() {
        for len in (1..=70).chain([127, 128, 129, 1000, 4096]) {
            for seed in [0, 1, 0xdead_beef, 0x8000_0000, u32::MAX] {
                let mut hit = vec![false; len as usize];
                for i in 0..len {
                    let j = permute(i, len, seed);
                    assert!(j < len);
                    assert!(!hit[j as usize], "len {len} seed {seed}: {j} twice");
                    hit[j as usize] = true;
                }
            }
        }
    }

    #[test]
    fn permute_square_is_a_permutation_for_many_sizes_and_seeds() {
        for n in (1..=40).chain([63, 64, 65, 300]) {
            for seed in [0, 1, 0xdead_beef, 0x8000_0000, u32::MAX] {
                let len = n * n;
                let mut hit = vec![false; len as usize];
                for i in 0..len {
                    let j = permute_square(i, n, seed);
                    assert!(j < len);
                    assert!(!hit[j as usize], "n {n} seed {seed}: {j} twice");
                    hit[j as usize] = true;
                }
            }
        }
        // The largest grid: no overflow, values in range.
        let n = MAX_STRATA_PER_AXIS;
        for i in [0, 1, n * n / 2, n * n - 1] {
            assert!(permute_square(i, n, 12345) < n * n);
        }
    }

    #[test]
    fn permute_square_picks_the_24_orderings_of_four_uniformly() {
        let mut counts = std::collections::HashMap::new();
        let trials = 60_000u32;
        for t in 0..trials {
            let seed = hash3(t, 4, 99);
            let order: Vec<u32> = (0..4).map(|i| permute_square(i, 2, seed)).collect();
            *counts.entry(order).or_insert(0.0f64) += 1.0;
        }
        assert_eq!(counts.len(), 24, "some orderings never occur");
        let observed: Vec<f64> = counts.values().copied().collect();
        let expected = vec![f64::from(trials) / 24.0; 24];
        let outcome = pooled_chi2(&observed, &expected, 5.0);
        assert!(outcome.p_value > 0.01, "{outcome:?}");
    }

    #[test]
    fn permuted_pairs_are_uniform() {
        // For a uniformly random permutation π, (π(0), π(1)) is uniform over the
        // len·(len − 1) ordered pairs of distinct values. So is (σ(0), σ(1)) for
        // the relative permutation σ = π₂ ∘ π₁⁻¹ of two seeds, which is what
        // pairs the strata of two dimensions: structure there (say σ(1) = σ(0)
        // + 1 too often) would correlate dimensions even though each alone is
        // perfectly stratified.
        let sizes = [2u32, 3, 4, 5, 6, 7, 8];
        let level = sidak_significance(0.01, 2 * sizes.len() as u32);
        for n in sizes {
            let len = n * n;
            let trials = 40 * len * (len - 1);
            let mut pairs = vec![0.0f64; (len * len) as usize];
            let mut relative_pairs = vec![0.0f64; (len * len) as usize];
            for t in 0..trials {
                let (seed_a, seed_b) = (hash3(t, len, 1), hash3(t, len, 2));
                let first = permute_square(0, n, seed_a);
                pairs[(first * len + permute_square(1, n, seed_a)) as usize] += 1.0;
                // π₁⁻¹(0) and π₁⁻¹(1), then σ(v) = π₂(π₁⁻¹(v)).
                let mut inverse = [0u32; 2];
                for i in 0..len {
                    let v = permute_square(i, n, seed_a);
                    if v < 2 {
                        inverse[v as usize] = i;
                    }
                }
                let s0 = permute_square(inverse[0], n, seed_b);
                let s1 = permute_square(inverse[1], n, seed_b);
                relative_pairs[(s0 * len + s1) as usize] += 1.0;
            }
            let expected: Vec<f64> = (0..len * len)
                .map(|c| if c / len == c % len { 0.0 } else { 40.0 })
                .collect();
            for (what, observed) in [("π pairs", &pairs), ("σ pairs", &relative_pairs)] {
                let outcome = pooled_chi2(observed, &expected, 5.0);
                assert!(
                    outcome.hits_where_none_expected == 0.0,
                    "n {n}: not a permutation"
                );
                assert!(outcome.p_value > level, "n {n}, {what}: {outcome:?}");
            }
        }
    }

    #[test]
    fn every_2d_cell_is_hit_exactly_once_per_dimension() {
        for n in [1, 2, 3, 5, 8, 16] {
            for dim in [0, 1, 2, 7, 1000, u32::MAX] {
                for (px, py) in [(0, 0), (13, 7)] {
                    let sampler = PixelSampler::new(STRATIFIED, px, py, 42, n, true);
                    for round in 0..2 {
                        let mut hits = vec![0u32; (n * n) as usize];
                        for i in 0..n * n {
                            let p = sampler.sample_2d(round * n * n + i, dim);
                            hits[cell_of(p, n) as usize] += 1;
                        }
                        assert!(hits.iter().all(|&h| h == 1), "n {n} dim {dim}: {hits:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn cached_samples_equal_pure_samples() {
        // The cache is only a memo: same bits for every (pixel, n, dim, index),
        // also when pixels alternate and when dimensions lie beyond the cache.
        let mut cache = PatternCache::default();
        for n in [1, 2, 3, 8, 16] {
            for round in 0..2 {
                for (px, py) in [(0, 0), (5, 1), (0, 0), (7, 7)] {
                    let sampler = PixelSampler::new(STRATIFIED, px, py, 3, n, true);
                    // A one-sample job's sampler too, jittered or not, and
                    // interleaved with the tabled one on the same cache.
                    for jitter in [true, false] {
                        let sampler = sampler.with_jitter(jitter);
                        for dim in [0, 1, 2, 17, 63, 64, 1000] {
                            for local in 0..n * n {
                                let index = round * n * n + local;
                                let pure = sampler.sample_2d(index, dim);
                                let pure_1d = sampler.sample_1d(index, dim).to_bits();
                                let one = sampler.for_one_sample();
                                assert_eq!(sampler.sample_2d_cached(&mut cache, index, dim), pure);
                                assert_eq!(one.sample_2d_cached(&mut cache, index, dim), pure);
                                assert_eq!(
                                    sampler.sample_1d_cached(&mut cache, index, dim).to_bits(),
                                    pure_1d
                                );
                                assert_eq!(
                                    one.sample_1d_cached(&mut cache, index, dim).to_bits(),
                                    pure_1d
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn stratified_2d_patterns_are_multi_jittered() {
        // Each of the n² columns and each of the n² rows holds exactly one sample.
        for n in [2, 3, 4, 7, 8] {
            for dim in [0, 5, 99] {
                let sampler = PixelSampler::new(STRATIFIED, 3, 4, 1, n, true);
                let fine = n * n;
                let mut columns = vec![0u32; fine as usize];
                let mut rows = vec![0u32; fine as usize];
                for i in 0..fine {
                    let p = sampler.sample_2d(i, dim);
                    columns[(p.x * fine as f32) as usize] += 1;
                    rows[(p.y * fine as f32) as usize] += 1;
                }
                assert!(
                    columns.iter().all(|&h| h == 1),
                    "n {n}: columns {columns:?}"
                );
                assert!(rows.iter().all(|&h| h == 1), "n {n}: rows {rows:?}");
            }
        }
    }

    #[test]
    fn every_1d_stratum_is_hit_exactly_once_per_dimension() {
        for n in [1, 2, 3, 4, 8, 11] {
            for dim in [0, 1, 3, 64, u32::MAX] {
                let sampler = PixelSampler::new(STRATIFIED, 9, 2, 7, n, true);
                let strata = n * n;
                for round in 0..3 {
                    let mut hits = vec![0u32; strata as usize];
                    for i in 0..strata {
                        let u = sampler.sample_1d(round * strata + i, dim);
                        assert!((0.0..1.0).contains(&u));
                        hits[(u * strata as f32) as usize] += 1;
                    }
                    assert!(hits.iter().all(|&h| h == 1), "n {n} dim {dim}: {hits:?}");
                }
            }
        }
    }

    #[test]
    fn unjittered_samples_sit_at_stratum_centres() {
        let n = 4;
        let sampler = PixelSampler::new(STRATIFIED, 1, 2, 3, n, false);
        for i in 0..n * n {
            let p = sampler.sample_2d(i, 5);
            for c in [p.x, p.y] {
                let scaled = c * n as f32;
                assert!((scaled - scaled.floor() - 0.5).abs() < 1e-6, "{p:?}");
            }
            let u = sampler.sample_1d(i, 5) * (n * n) as f32;
            assert!((u - u.floor() - 0.5).abs() < 1e-5, "{u}");
        }
    }

    /// Mean number of sample indices (per pixel) at which two patterns put
    /// their samples in the same stratum, over `pixels`² pixels.
    fn mean_coincidences(
        n: u32,
        pixels: u32,
        stratum: impl Fn(&PixelSampler, u32) -> (u32, u32),
    ) -> f64 {
        let mut coincidences = 0u64;
        for px in 0..pixels {
            for py in 0..pixels {
                let sampler = PixelSampler::new(STRATIFIED, px, py, 5, n, true);
                for i in 0..n * n {
                    let (a, b) = stratum(&sampler, i);
                    coincidences += u64::from(a == b);
                }
            }
        }
        coincidences as f64 / f64::from(pixels * pixels)
    }

    #[test]
    fn dimensions_are_decorrelated() {
        // If dimension 1 were a fixed function of dimension 0 (e.g. the same
        // permutation), the strata would coincide at every index. For two
        // independent random permutations the number of coinciding indices per
        // pixel is the number of fixed points of a random permutation: mean 1,
        // variance 1, so over 4096 pixels the mean is 1 ± 0.016 (σ), i.e. the
        // fraction of equal pairs is ≈ 1/n².
        for n in [2, 4, 8] {
            let two_d = mean_coincidences(n, 64, |s, i| {
                (cell_of(s.sample_2d(i, 0), n), cell_of(s.sample_2d(i, 1), n))
            });
            assert!(
                (two_d - 1.0).abs() < 0.08,
                "n {n}: 2-D dims share {two_d} strata"
            );
            let strata = (n * n) as f32;
            let one_d = mean_coincidences(n, 64, |s, i| {
                (
                    (s.sample_1d(i, 2) * strata) as u32,
                    (s.sample_1d(i, 3) * strata) as u32,
                )
            });
            assert!(
                (one_d - 1.0).abs() < 0.08,
                "n {n}: 1-D dims share {one_d} strata"
            );
            // The 1-D and 2-D patterns of the same dimension number are independent too.
            let mixed = mean_coincidences(n, 64, |s, i| {
                (
                    cell_of(s.sample_2d(i, 4), n),
                    (s.sample_1d(i, 4) * strata) as u32,
                )
            });
            assert!(
                (mixed - 1.0).abs() < 0.08,
                "n {n}: 1-D vs 2-D share {mixed}"
            );
        }
    }

    #[test]
    fn pixels_get_different_patterns() {
        // Same reasoning across pixels: sample 0..n² of neighbouring pixels
        // should coincide in stratum about once per pixel pair, not always.
        let n = 4;
        let mut coincidences = 0u32;
        let pixels = 4096;
        for p in 0..pixels {
            let a = PixelSampler::new(STRATIFIED, p, 0, 0, n, true);
            let b = PixelSampler::new(STRATIFIED, p + 1, 0, 0, n, true);
            for i in 0..n * n {
                coincidences +=
                    u32::from(cell_of(a.sample_2d(i, 0), n) == cell_of(b.sample_2d(i, 0), n));
            }
        }
        let mean = f64::from(coincidences) / f64::from(pixels);
        assert!(
            (mean - 1.0).abs() < 0.08,
            "neighbouring pixels share {mean} strata"
        );
    }

    #[test]
    fn samples_are_pure_functions_of_their_coordinates() {
        let make = || PixelSampler::new(STRATIFIED, 17, 4, 1234, 3, true);
        let (dims, count) = (6u32, 3 * 9u32);
        let mut forward = Vec::new();
        let a = make();
        for i in 0..count {
            for d in 0..dims {
                forward.push((a.sample_2d(i, d), a.sample_1d(i, d)));
            }
        }
        // A fresh sampler, visiting dimension-major and backwards, then a
        // scattered order, must reproduce every bit.
        let b = make();
        for d in (0..dims).rev() {
            for i in (0..count).rev() {
                let (p, u) = forward[(i * dims + d) as usize];
                let (q, v) = (b.sample_2d(i, d), b.sample_1d(i, d));
                assert_eq!(
                    (p.x.to_bits(), p.y.to_bits(), u.to_bits()),
                    (q.x.to_bits(), q.y.to_bits(), v.to_bits())
                );
            }
        }
        for k in 0..count * dims {
            let j = permute(k, count * dims, 77);
            let (i, d) = (j / dims, j % dims);
            assert_eq!(forward[j as usize].0, b.sample_2d(i, d));
        }
        // And the pattern really depends on the seed and the pixel.
        let other_seed = PixelSampler::new(STRATIFIED, 17, 4, 1235, 3, true);
        let other_pixel = PixelSampler::new(STRATIFIED, 18, 4, 1234, 3, true);
        assert_ne!(forward[0].0, other_seed.sample_2d(0, 0));
        assert_ne!(forward[0].0, other_pixel.sample_2d(0, 0));
    }

    #[test]
    fn independent_samples_are_deterministic_too() {
        let a = PixelSampler::new(INDEPENDENT, 1, 1, 9, 4, true);
        let b = PixelSampler::new(INDEPENDENT, 1, 1, 9, 4, false);
        for i in (0..40).rev() {
            assert_eq!(a.sample_2d(i, 3), b.sample_2d(i, 3));
            assert_eq!(a.sample_1d(i, 3).to_bits(), b.sample_1d(i, 3).to_bits());
        }
    }

    #[test]
    fn samples_stay_below_one_even_in_the_top_stratum() {
        for count in [1, 2, 3, 7, 9, 100, 255, 256, 1000, 4095 * 4095, 4096 * 4096] {
            let top = point_in_stratum(count - 1, ONE_MINUS_EPSILON, count);
            assert!(top < 1.0, "count {count}: {top}");
        }
        for kind in [STRATIFIED, INDEPENDENT] {
            for n in [1, 3, 8, 64] {
                let s = PixelSampler::new(kind, 0, 0, 0, n, true);
                for i in 0..20_000 {
                    let p = s.sample_2d(i, i % 5);
                    let u = s.sample_1d(i, i % 5);
                    assert!(
                        (0.0..1.0).contains(&p.x)
                            && (0.0..1.0).contains(&p.y)
                            && (0.0..1.0).contains(&u)
                    );
                }
            }
        }
    }

    #[test]
    fn one_dimensional_samples_have_the_moments_of_u01() {
        for kind in [STRATIFIED, INDEPENDENT] {
            let (mut sum, mut sum_sq, mut count) = (0.0f64, 0.0f64, 0u32);
            for px in 0..100 {
                let s = PixelSampler::new(kind, px, 3, 1, 5, true);
                for i in 0..2 * s.samples_per_pixel() {
                    let u = f64::from(s.sample_1d(i, px % 3));
                    sum += u;
                    sum_sq += u * u;
                    count += 1;
                }
            }
            let mean = sum / f64::from(count);
            let var = sum_sq / f64::from(count) - mean * mean;
            // n = 5000: standard errors 0.0041 (mean) and 0.0011 (variance) for
            // independent samples; stratified ones are far tighter.
            assert!((mean - 0.5).abs() < 0.016, "{kind:?} mean {mean}");
            assert!((var - 1.0 / 12.0).abs() < 0.0045, "{kind:?} variance {var}");
        }
    }

    /// RMS error, over `pixels` pixels, of the n×n-sample estimate of the
    /// integral of cos(x + 2y) over the unit square.
    fn rms_error_2d(kind: SamplerKind, n: u32, pixels: u32) -> f64 {
        // ∫₀¹∫₀¹ cos(x + 2y) dx dy = (cos 1 + cos 2 − cos 3 − 1) / 2.
        let exact = (1f64.cos() + 2f64.cos() - 3f64.cos() - 1.0) / 2.0;
        let mut sum_sq = 0.0;
        for p in 0..pixels {
            let s = PixelSampler::new(kind, p % 61, p / 61, 8, n, true);
            let spp = s.samples_per_pixel();
            let mut estimate = 0.0;
            for i in 0..spp {
                let u = s.sample_2d(i, 2);
                estimate += (f64::from(u.x) + 2.0 * f64::from(u.y)).cos();
            }
            let error = estimate / f64::from(spp) - exact;
            sum_sq += error * error;
        }
        (sum_sq / f64::from(pixels)).sqrt()
    }

    #[test]
    fn stratification_beats_independent_sampling_and_converges_faster() {
        let pixels = 3000;
        let strat: Vec<f64> = [2, 4, 8]
            .iter()
            .map(|&n| rms_error_2d(STRATIFIED, n, pixels))
            .collect();
        let indep: Vec<f64> = [2, 4, 8]
            .iter()
            .map(|&n| rms_error_2d(INDEPENDENT, n, pixels))
            .collect();
        // Jittered sampling of a smooth 2-D integrand has variance ∝ spp⁻² (RMS
        // ∝ spp⁻¹), independent sampling ∝ spp⁻¹ (RMS ∝ spp^-½). Slopes of log
        // RMS against log spp over 4 → 64 spp:
        let slope = |e: &[f64]| (e[0] / e[2]).ln() / 16f64.ln();
        assert!(
            slope(&indep) > 0.4 && slope(&indep) < 0.6,
            "independent slope {}",
            slope(&indep)
        );
        assert!(
            slope(&strat) > 0.85,
            "stratified slope {} (errors {strat:?})",
            slope(&strat)
        );
        // At 64 spp the theory predicts a ratio of about 1/8 times a constant;
        // demand a clear factor of 4.
        assert!(
            strat[2] * 4.0 < indep[2],
            "stratified {strat:?} vs independent {indep:?}"
        );
    }
}
