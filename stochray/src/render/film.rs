//! The film: per pixel, the sum of its samples and how many there were.
//!
//! Sums are kept in fixed point (units of 2⁻³² in an `i128`), where addition
//! is exact and therefore associative: a pixel's sum does not depend on how its
//! samples were split into crops, passes or threads. That is what lets partial
//! renders merge into the single render byte for byte (`stochray merge`).
//!
//! With a pixel filter other than Rayshade's box, a pixel's `sum` is Σ w·c over
//! every sample whose filter support covers the pixel (its own and its
//! neighbours'), and the film keeps Σ w beside it, also in fixed point; the
//! pixel's value is Σ w·c / Σ w. `count` stays the number of the pixel's own
//! samples, which is what tells a finished tile from an untouched one.
//!
//! A film may also keep the AOVs (albedo, normal, depth) as channels of
//! their own, summed from the same samples with the same weights and in the
//! same fixed point, so they too merge, crop and resume exactly.

use super::filter::{PixelFilter, MAX_MARGIN};
use crate::image_io::RgbImage;
use crate::math::{Color, Vec2};

/// 2³²: one unit of the fixed-point sums is 2⁻³² of a colour unit.
const FIXED_ONE: f64 = 4_294_967_296.0;
/// Sample values are clamped to ±this before summing (NaN counts as 0), so a
/// sample's fixed-point value fits an `i64` (converted with one instruction)
/// and no sum can overflow its `i128` (2⁶⁴ samples of headroom).
pub const MAX_SAMPLE_VALUE: f32 = 2e9;

/// The AOV channels a film keeps per pixel: Σ w·albedo (3), Σ w·normal (3),
/// Σ w·depth over the samples that hit something, and Σ w of those samples.
pub const AOV_CHANNELS: usize = 8;
/// A pixel's AOV sums in fixed point (see [`AOV_CHANNELS`]).
pub type AovSum = [i128; AOV_CHANNELS];
/// One sample's AOV values, in the order of [`AovSum`] (the last is 1 for a
/// hit, 0 for a miss).
pub type AovSample = [f32; AOV_CHANNELS];

/// Adds `w × sample` to `sum` in fixed point (`w` = 1 for the box).
#[inline]
pub(super) fn add_aov(sum: &mut AovSum, w: f32, sample: &AovSample) {
    for (s, v) in sum.iter_mut().zip(sample) {
        *s += i128::from(fixed_point(w * v));
    }
}

/// A pixel rectangle `x0 ≤ x < x1`, `y0 ≤ y < y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Region {
    pub x0: u32,
    pub x1: u32,
    pub y0: u32,
    pub y1: u32,
}

impl Region {
    /// This region grown by `margin` pixels on every side, kept inside `bounds`:
    /// the pixels a filter of that radius spreads this region's samples over.
    pub fn grown_within(&self, margin: u32, bounds: Region) -> Region {
        Region {
            x0: self.x0.saturating_sub(margin).max(bounds.x0),
            x1: (self.x1 + margin).min(bounds.x1),
            y0: self.y0.saturating_sub(margin).max(bounds.y0),
            y1: (self.y1 + margin).min(bounds.y1),
        }
    }

    pub fn full(width: u32, height: u32) -> Region {
        Region {
            x0: 0,
            x1: width,
            y0: 0,
            y1: height,
        }
    }

    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    pub fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    pub fn overlaps(&self, o: &Region) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    pub fn contains(&self, x: u32, y: u32) -> bool {
        (self.x0..self.x1).contains(&x) && (self.y0..self.y1).contains(&y)
    }
}

/// Exact running sum of one pixel's samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelSum {
    pub sum: [i128; 3],
    pub count: u32,
}

/// [`FIXED_ONE`] in f32: scaling by a power of two is exact in f32 as in f64
/// (no sample value is near the exponent limits), so either gives the same integer.
const FIXED_ONE_F32: f32 = 4_294_967_296.0;

/// A sample channel in fixed point (clamped, NaN as 0): what [`PixelSum`] adds.
#[inline(always)]
pub(super) fn fixed_point(v: f32) -> i64 {
    let v = if v.is_nan() {
        0.0
    } else {
        v.clamp(-MAX_SAMPLE_VALUE, MAX_SAMPLE_VALUE)
    };
    let scaled = v * FIXED_ONE_F32;
    // SAFETY: |v| <= MAX_SAMPLE_VALUE = 2e9, so |scaled| <= 8.6e18 < 2^63:
    // finite and inside i64, where `as` would give the same integer (the
    // unchecked form drops its saturation checks: ~6 instructions a channel).
    const _: () = assert!(MAX_SAMPLE_VALUE * FIXED_ONE_F32 < 9.2e18);
    unsafe { scaled.to_int_unchecked::<i64>() }
}

impl PixelSum {
    #[inline]
    pub fn add(&mut self, c: Color) {
        for (s, v) in self.sum.iter_mut().zip([c.x, c.y, c.z]) {
            *s += i128::from(fixed_point(v));
        }
        self.count += 1;
    }

    pub fn merge(&mut self, o: &PixelSum) {
        for (s, v) in self.sum.iter_mut().zip(o.sum) {
            *s += v;
        }
        self.count += o.count;
    }

    /// The mean of the samples (black for a pixel without samples).
    pub fn mean(&self) -> Color {
        if self.count == 0 {
            return Color::ZERO;
        }
        let scale = 1.0 / (FIXED_ONE * f64::from(self.count));
        let [r, g, b] = self.sum.map(|s| (s as f64 * scale) as f32);
        Color::new(r, g, b)
    }
}

/// Sums one pixel's samples like [`PixelSum::add`], but in `i64` while that
/// cannot overflow (always, for ordinary colours), spilling into the `i128` sum
/// when it would. Integer addition is exact, so the result is the same
/// [`PixelSum`] bit for bit, only cheaper per sample.
#[derive(Clone, Copy, Debug, Default)]
pub struct PixelAccumulator {
    partial: [i64; 3],
    total: PixelSum,
}

impl PixelAccumulator {
    #[inline]
    pub fn add(&mut self, c: Color) {
        for (k, v) in [c.x, c.y, c.z].into_iter().enumerate() {
            let v = fixed_point(v);
            match self.partial[k].checked_add(v) {
                Some(s) => self.partial[k] = s,
                None => self.spill(k, v),
            }
        }
        self.total.count += 1;
    }

    #[cold]
    #[inline(never)]
    fn spill(&mut self, channel: usize, v: i64) {
        self.total.sum[channel] += i128::from(self.partial[channel]);
        self.partial[channel] = v;
    }

    /// The exact sum of every sample added.
    #[inline]
    pub fn finish(&self) -> PixelSum {
        let mut total = self.total;
        for (s, p) in total.sum.iter_mut().zip(self.partial) {
            *s += i128::from(p);
        }
        total
    }
}

/// The film of a frame's `area` (the whole frame, or the crop a part
/// renders): pixels outside it have no samples and take no memory. Pixels
/// are stored row by row from the area's top-left corner; every method takes
/// frame coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// The frame's size (not the area's).
    pub width: u32,
    pub height: u32,
    /// The pixels the film holds, inside the frame.
    pub area: Region,
    pub pixels: Vec<PixelSum>,
    /// The filter the samples were splatted with.
    pub filter: PixelFilter,
    /// Per pixel Σ w in fixed point; empty for [`PixelFilter::BOX`], whose
    /// weights are the counts.
    pub weights: Vec<i128>,
    /// A converging render's state, which lets it resume from the film.
    pub convergence: Option<Convergence>,
    /// Per pixel the AOV sums (see [`AOV_CHANNELS`]); empty when the film
    /// keeps no AOVs.
    pub aovs: Vec<AovSum>,
}

/// What a converging render needs to go on from its film: per pixel the
/// statistics of its batch means, and where its budget stands.
#[derive(Clone, Debug, PartialEq)]
pub struct Convergence {
    /// The target it converges to, as text: the film resumes only to the same.
    pub target: String,
    /// Per pixel (as the film's `pixels`): Σ of its batch means' luminance
    /// and Σ of their squares, in the order the batches came.
    pub batch_sums: Vec<[f64; 2]>,
    /// Per pixel, in a budgeted render's allocation round: the batches the
    /// round gives it in all, and its place in the round's order (from 1; 0:
    /// not in the round). Empty before the first such round.
    pub round: Vec<[u32; 2]>,
    /// The samples of a `mean_spp` budget not yet spent.
    pub samples_left: Option<u64>,
    /// For a time budget: the time rendered so far, in seconds.
    pub seconds_spent: Option<f64>,
}

impl Film {
    /// A whole-frame film for Rayshade's box filter (one sample, one pixel, weight 1).
    pub fn new(width: u32, height: u32) -> Film {
        Film::with_filter(width, height, PixelFilter::BOX)
    }

    /// A whole-frame film for `filter`.
    pub fn with_filter(width: u32, height: u32, filter: PixelFilter) -> Film {
        Film::covering(width, height, Region::full(width, height), filter)
    }

    /// A film of the pixels `area` of a `width × height` frame. A crop's
    /// film needs no margin for a wide filter: the samples of the pixels
    /// around the crop are splatted onto the crop's pixels only.
    pub fn covering(width: u32, height: u32, area: Region, filter: PixelFilter) -> Film {
        debug_assert!(area.x1 <= width && area.y1 <= height);
        let n = area.width() as usize * area.height() as usize;
        Film {
            width,
            height,
            area,
            pixels: vec![PixelSum::default(); n],
            filter,
            weights: if filter.is_pixel_box() {
                Vec::new()
            } else {
                vec![0; n]
            },
            convergence: None,
            aovs: Vec::new(),
        }
    }

    /// This film, keeping AOV channels if `keep` (all zero so far).
    pub fn keeping_aovs(mut self, keep: bool) -> Film {
        self.aovs = if keep {
            vec![[0; AOV_CHANNELS]; self.pixels.len()]
        } else {
            Vec::new()
        };
        self
    }

    /// True if the film keeps AOV channels.
    pub fn has_aovs(&self) -> bool {
        !self.aovs.is_empty()
    }

    /// The index into `pixels` (and `weights`) of frame pixel (x, y), which
    /// must be inside the area.
    #[inline]
    pub fn index(&self, x: u32, y: u32) -> usize {
        debug_assert!(self.area.contains(x, y), "({x}, {y}) outside the film");
        (y - self.area.y0) as usize * self.area.width() as usize + (x - self.area.x0) as usize
    }

    /// The frame coordinates of `pixels[index]`.
    #[inline]
    pub fn coordinates(&self, index: usize) -> (u32, u32) {
        let w = self.area.width() as usize;
        (
            self.area.x0 + (index % w) as u32,
            self.area.y0 + (index / w) as u32,
        )
    }

    /// Frame pixel (x, y)'s sums; a pixel outside the area has none.
    pub fn pixel(&self, x: u32, y: u32) -> PixelSum {
        if self.area.contains(x, y) {
            self.pixels[self.index(x, y)]
        } else {
            PixelSum::default()
        }
    }

    /// The value of pixel `index` (of `pixels`): the mean of its samples for
    /// the box, else Σ w·c / Σ w. A pixel whose Σ w ≤ 0 (no sample reached it,
    /// or — for Mitchell's negative lobes, in principle — they cancelled) is black.
    pub fn value(&self, index: usize) -> Color {
        if self.weights.is_empty() {
            return self.pixels[index].mean();
        }
        let weight = self.weights[index];
        if weight <= 0 {
            return Color::ZERO;
        }
        let scale = 1.0 / weight as f64;
        let [r, g, b] = self.pixels[index].sum.map(|s| (s as f64 * scale) as f32);
        Color::new(r, g, b)
    }

    /// The AOVs of pixel `index` (the film must keep them): albedo, normal
    /// and depth, each weighted as the colour is; the depth is the mean over
    /// the samples that hit something (0 where none did).
    pub fn aov_value(&self, index: usize) -> [Color; 3] {
        let sum = &self.aovs[index];
        let weight = if self.weights.is_empty() {
            i128::from(self.pixels[index].count) << 32
        } else {
            self.weights[index]
        };
        let ratio = |s: i128, w: i128| {
            if w <= 0 {
                0.0
            } else {
                (s as f64 / w as f64) as f32
            }
        };
        let albedo = Color::new(
            ratio(sum[0], weight),
            ratio(sum[1], weight),
            ratio(sum[2], weight),
        );
        let normal = Color::new(
            ratio(sum[3], weight),
            ratio(sum[4], weight),
            ratio(sum[5], weight),
        );
        let depth = Color::splat(ratio(sum[6], sum[7]));
        [albedo, normal, depth]
    }

    /// AOV `k` (0 albedo, 1 normal, 2 depth) of `region` as an image of its
    /// size, black outside the area; `None` if the film keeps no AOVs.
    pub fn aov_image(&self, k: usize, region: &Region) -> Option<RgbImage> {
        if !self.has_aovs() {
            return None;
        }
        let mut pixels = Vec::with_capacity((region.width() * region.height()) as usize);
        for y in region.y0..region.y1 {
            for x in region.x0..region.x1 {
                pixels.push(if self.area.contains(x, y) {
                    self.aov_value(self.index(x, y))[k]
                } else {
                    Color::ZERO
                });
            }
        }
        Some(RgbImage {
            width: region.width(),
            height: region.height(),
            pixels,
        })
    }

    /// The whole frame's image (black outside the area).
    pub fn to_image(&self) -> RgbImage {
        self.crop_image(&Region::full(self.width, self.height))
    }

    /// The values of `region` (of the frame) only, as an image of the
    /// region's size, black outside the area.
    pub fn crop_image(&self, region: &Region) -> RgbImage {
        let mut pixels = Vec::with_capacity((region.width() * region.height()) as usize);
        for y in region.y0..region.y1 {
            for x in region.x0..region.x1 {
                pixels.push(if self.area.contains(x, y) {
                    self.value(self.index(x, y))
                } else {
                    Color::ZERO
                });
            }
        }
        RgbImage {
            width: region.width(),
            height: region.height(),
            pixels,
        }
    }

    /// Adds another film's samples (same frame and filter, an area inside
    /// this one's) to this one.
    pub fn merge(&mut self, other: &Film) {
        debug_assert_eq!((self.width, self.height), (other.width, other.height));
        debug_assert_eq!(self.filter, other.filter);
        debug_assert!(other.aovs.is_empty() || self.has_aovs());
        let a = other.area;
        assert!(
            a.is_empty()
                || (self.area.contains(a.x0, a.y0) && self.area.contains(a.x1 - 1, a.y1 - 1)),
            "merging a film of {a:?} into one of {:?}",
            self.area
        );
        let row = a.width() as usize;
        for y in a.y0..a.y1 {
            let to = self.index(a.x0, y);
            let from = other.index(a.x0, y);
            for (p, q) in self.pixels[to..to + row]
                .iter_mut()
                .zip(&other.pixels[from..from + row])
            {
                p.merge(q);
            }
            if !self.weights.is_empty() {
                for (w, v) in self.weights[to..to + row]
                    .iter_mut()
                    .zip(&other.weights[from..from + row])
                {
                    *w += v;
                }
            }
            if other.has_aovs() {
                for (s, v) in self.aovs[to..to + row]
                    .iter_mut()
                    .zip(&other.aovs[from..from + row])
                {
                    for (a, b) in s.iter_mut().zip(v) {
                        *a += b;
                    }
                }
            }
        }
    }

    /// This film moved onto `area`: the same samples, or `None` if some of
    /// them lie outside `area` (for a checkpoint written before films covered
    /// their crop only, whose pixels outside the crop are empty).
    pub fn moved_to(&self, area: Region) -> Option<Film> {
        let mut moved = Film::covering(self.width, self.height, area, self.filter)
            .keeping_aovs(self.has_aovs());
        for (i, p) in self.pixels.iter().enumerate() {
            let weight = self.weights.get(i).copied().unwrap_or(0);
            let aov = self.aovs.get(i).copied().unwrap_or_default();
            let (x, y) = self.coordinates(i);
            if area.contains(x, y) {
                let j = moved.index(x, y);
                moved.pixels[j] = *p;
                if !moved.weights.is_empty() {
                    moved.weights[j] = weight;
                }
                if moved.has_aovs() {
                    moved.aovs[j] = aov;
                }
            } else if *p != PixelSum::default() || weight != 0 || aov != AovSum::default() {
                return None;
            }
        }
        Some(moved)
    }

    /// Adds a tile's splats (and nothing else) to the film.
    pub(super) fn add_splats(&mut self, tile: &SplatTile) {
        let area = tile.area;
        let row = area.width() as usize;
        for (k, y) in (area.y0..area.y1).enumerate() {
            let start = self.index(area.x0, y);
            let sums = &tile.sums[k * row..(k + 1) * row];
            let weights = &tile.weights[k * row..(k + 1) * row];
            for (p, s) in self.pixels[start..start + row].iter_mut().zip(sums) {
                for (a, b) in p.sum.iter_mut().zip(s) {
                    *a += b;
                }
            }
            for (a, w) in self.weights[start..start + row].iter_mut().zip(weights) {
                *a += w;
            }
            if !tile.aovs.is_empty() {
                let aovs = &tile.aovs[k * row..(k + 1) * row];
                for (a, v) in self.aovs[start..start + row].iter_mut().zip(aovs) {
                    for (s, t) in a.iter_mut().zip(v) {
                        *s += t;
                    }
                }
            }
        }
    }

    /// Adds what some samples made: the one way samples enter a film, in
    /// every mode. With the box each pixel's own sums (and AOV sums) are
    /// added; with a wide filter its count, and the splats carry the values.
    pub(super) fn add(&mut self, update: &FilmUpdate) {
        let splatting = !self.filter.is_pixel_box();
        for (k, (&(x, y), sum)) in update.pixels.iter().zip(&update.sums).enumerate() {
            let i = self.index(x, y);
            if splatting {
                self.pixels[i].count += sum.count;
            } else {
                self.pixels[i].merge(sum);
                if let Some(aov) = update.aovs.get(k) {
                    for (s, v) in self.aovs[i].iter_mut().zip(aov) {
                        *s += v;
                    }
                }
            }
        }
        for tile in &update.splats {
            self.add_splats(tile);
        }
    }
}

/// What some samples add to a film ([`Film::add`]): per pixel (frame
/// coordinates) the sum of its own samples — its pixel-box estimate, which
/// the adaptive modes judge by — and, for a film keeping AOVs, their AOV
/// sums (box only); with a wide filter, the splats.
#[derive(Default)]
pub(super) struct FilmUpdate {
    pub pixels: Vec<(u32, u32)>,
    pub sums: Vec<PixelSum>,
    pub aovs: Vec<AovSum>,
    pub splats: Vec<SplatTile>,
}

impl FilmUpdate {
    pub(super) fn extend(&mut self, other: FilmUpdate) {
        self.pixels.extend(other.pixels);
        self.sums.extend(other.sums);
        self.aovs.extend(other.aovs);
        self.splats.extend(other.splats);
    }
}

/// A tile's filtered samples before they go to the film: Σ w·c and Σ w for
/// every pixel of `area` (the tile's pixels and the margin its samples reach,
/// clipped to the rendered region), summed exactly like the film.
pub(super) struct SplatTile {
    area: Region,
    sums: Vec<[i128; 3]>,
    weights: Vec<i128>,
    /// The AOV sums, when the film keeps them (else empty).
    aovs: Vec<AovSum>,
}

impl SplatTile {
    pub(super) fn new(area: Region, aovs: bool) -> SplatTile {
        let n = area.width() as usize * area.height() as usize;
        SplatTile {
            area,
            sums: vec![[0; 3]; n],
            weights: vec![0; n],
            aovs: if aovs {
                vec![[0; AOV_CHANNELS]; n]
            } else {
                Vec::new()
            },
        }
    }

    /// Adds sample `c` of pixel (x, y), at `offset` in it, to every pixel of
    /// the area its filter reaches, with weight w = filter(Δx)·filter(Δy)
    /// measured from each pixel's centre.
    #[inline]
    pub(super) fn splat(
        &mut self,
        filter: &PixelFilter,
        (x, y): (u32, u32),
        offset: Vec2,
        c: Color,
        aov: Option<&AovSample>,
    ) {
        let margin = filter.margin();
        let a = self.area;
        let (qx0, qx1) = (
            x.saturating_sub(margin).max(a.x0),
            (x + margin + 1).min(a.x1),
        );
        let (qy0, qy1) = (
            y.saturating_sub(margin).max(a.y0),
            (y + margin + 1).min(a.y1),
        );
        if qx0 >= qx1 || qy0 >= qy1 {
            return;
        }
        // Separable: the 1D weights of the columns and the rows, once each.
        let mut wx = [0.0f32; 2 * MAX_MARGIN + 1];
        for (w, qx) in wx.iter_mut().zip(qx0..qx1) {
            *w = filter.weight_1d((i64::from(x) - i64::from(qx)) as f32 + offset.x - 0.5);
        }
        let row_width = a.width() as usize;
        for qy in qy0..qy1 {
            let wy = filter.weight_1d((i64::from(y) - i64::from(qy)) as f32 + offset.y - 0.5);
            if wy == 0.0 {
                continue;
            }
            let row = (qy - a.y0) as usize * row_width;
            for (&wx, qx) in wx.iter().zip(qx0..qx1) {
                let w = wx * wy;
                if w == 0.0 {
                    continue;
                }
                let k = row + (qx - a.x0) as usize;
                for (s, v) in self.sums[k].iter_mut().zip([c.x, c.y, c.z]) {
                    *s += i128::from(fixed_point(w * v));
                }
                self.weights[k] += i128::from(fixed_point(w));
                if let Some(aov) = aov {
                    add_aov(&mut self.aovs[k], w, aov);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_are_exact_in_any_grouping() {
        // Values that f32 (and even f64) summation would round differently by order.
        let values = [1e7f32, 1e-7, -1e7, 0.1, 3.3333333, 1e-3, 123.456, -0.25];
        let mut sequential = PixelSum::default();
        for &v in &values {
            sequential.add(Color::splat(v));
        }
        let mut a = PixelSum::default();
        let mut b = PixelSum::default();
        for &v in values.iter().rev().step_by(2) {
            a.add(Color::splat(v));
        }
        for &v in values.iter().rev().skip(1).step_by(2) {
            b.add(Color::splat(v));
        }
        b.merge(&a);
        assert_eq!(sequential, b);
        let exact: f64 = values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len() as f64;
        assert!((f64::from(sequential.mean().x) - exact).abs() < 1e-6);
    }

    #[test]
    fn accumulator_equals_pixel_sum_even_when_i64_overflows() {
        // Near-maximal values overflow an i64 after two samples; ordinary ones never.
        let values = [
            MAX_SAMPLE_VALUE,
            MAX_SAMPLE_VALUE,
            0.5,
            -MAX_SAMPLE_VALUE,
            MAX_SAMPLE_VALUE,
            MAX_SAMPLE_VALUE,
            MAX_SAMPLE_VALUE,
            f32::NAN,
            -3.25,
            1e-9,
        ];
        let mut reference = PixelSum::default();
        let mut fast = PixelAccumulator::default();
        for &v in &values {
            let c = Color::new(v, -v, v * 0.5);
            reference.add(c);
            fast.add(c);
        }
        assert_eq!(fast.finish(), reference);
        // And the sum is the exact integer one: 5 × MAX − MAX + small terms.
        let unit = i128::from((f64::from(MAX_SAMPLE_VALUE) * FIXED_ONE) as i64);
        let small = i128::from((0.5 * FIXED_ONE) as i64)
            + i128::from((-3.25 * FIXED_ONE) as i64)
            + i128::from((1e-9f64 as f32 as f64 * FIXED_ONE) as i64);
        assert_eq!(reference.sum[0], 4 * unit + small);
    }

    #[test]
    fn nan_and_infinity_do_not_poison_the_sum() {
        let mut p = PixelSum::default();
        p.add(Color::new(f32::NAN, f32::INFINITY, -f32::INFINITY));
        p.add(Color::splat(1.0));
        let m = p.mean();
        assert!(m.is_finite());
        assert_eq!(m.x, 0.5);
    }

    #[test]
    fn regions_overlap_only_when_they_share_a_pixel() {
        let a = Region {
            x0: 0,
            x1: 10,
            y0: 0,
            y1: 10,
        };
        let b = Region {
            x0: 10,
            x1: 20,
            y0: 0,
            y1: 10,
        };
        let c = Region {
            x0: 9,
            x1: 20,
            y0: 9,
            y1: 10,
        };
        assert!(!a.overlaps(&b));
        assert!(a.overlaps(&c));
    }
}
