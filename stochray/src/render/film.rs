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

impl PixelSum {
    #[inline]
    pub fn add(&mut self, c: Color) {
        for (s, v) in self.sum.iter_mut().zip([c.x, c.y, c.z]) {
            let v = if v.is_nan() {
                0.0
            } else {
                v.clamp(-MAX_SAMPLE_VALUE, MAX_SAMPLE_VALUE)
            };
            *s += i128::from((f64::from(v) * FIXED_ONE) as i64);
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
