//! The film: per pixel, the sum of its samples and how many there were.
//!
//! Sums are kept in fixed point (units of 2⁻³² in an `i128`), where addition
//! is exact and therefore associative: a pixel's sum does not depend on how its
//! samples were split into crops, passes or threads. That is what lets partial
//! renders merge into the single render byte for byte (`stochray merge`).

use crate::image_io::RgbImage;
use crate::math::Color;

/// 2³²: one unit of the fixed-point sums is 2⁻³² of a colour unit.
const FIXED_ONE: f64 = 4_294_967_296.0;
/// Sample values are clamped to ±this before summing (NaN counts as 0), so a
/// sample's fixed-point value fits an `i64` (converted with one instruction)
/// and no sum can overflow its `i128` (2⁶⁴ samples of headroom).
pub const MAX_SAMPLE_VALUE: f32 = 2e9;

/// A pixel rectangle `x0 ≤ x < x1`, `y0 ≤ y < y1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    pub x0: u32,
    pub x1: u32,
    pub y0: u32,
    pub y1: u32,
}

impl Region {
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
fn fixed_point(v: f32) -> i64 {
    let v = if v.is_nan() {
        0.0
    } else {
        v.clamp(-MAX_SAMPLE_VALUE, MAX_SAMPLE_VALUE)
    };
    (v * FIXED_ONE_F32) as i64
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

/// The film of a whole frame (pixels outside a crop simply have no samples).
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<PixelSum>,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Film {
        Film {
            width,
            height,
            pixels: vec![PixelSum::default(); width as usize * height as usize],
        }
    }

    pub fn pixel(&self, x: u32, y: u32) -> &PixelSum {
        &self.pixels[(y * self.width + x) as usize]
    }

    /// Each pixel's mean: the image (Rayshade's box filter over the pixel).
    pub fn to_image(&self) -> RgbImage {
        RgbImage {
            width: self.width,
            height: self.height,
            pixels: self.pixels.iter().map(PixelSum::mean).collect(),
        }
    }

    /// The means of `region` only, as an image of the region's size.
    pub fn crop_image(&self, region: &Region) -> RgbImage {
        let mut pixels = Vec::with_capacity((region.width() * region.height()) as usize);
        for y in region.y0..region.y1 {
            for x in region.x0..region.x1 {
                pixels.push(self.pixel(x, y).mean());
            }
        }
        RgbImage {
            width: region.width(),
            height: region.height(),
            pixels,
        }
    }

    /// Adds another film's samples (same size) to this one.
    pub fn merge(&mut self, other: &Film) {
        debug_assert_eq!((self.width, self.height), (other.width, other.height));
        for (a, b) in self.pixels.iter_mut().zip(&other.pixels) {
            a.merge(b);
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
