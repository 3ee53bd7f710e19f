//! Pixel reconstruction filters: how much a sample at offset (dx, dy) from a
//! pixel's centre counts towards that pixel. Every filter here is separable,
//! w(dx, dy) = f(dx)·f(dy), and zero outside its radius.
//!
//! - **box** of width 1 is Rayshade's default: each sample counts only in its
//!   own pixel, with weight 1 (the renderer keeps its unfiltered path for it).
//! - **gaussian** is Rayshade's `-g` (its sampling.c): e^(−x²/2) in pixel units
//!   (σ = 1 pixel) over a support of width 1.8 pixels; truncated as pbrt does
//!   (Pharr, Jakob, Humphreys, *PBRT* 4th ed., §8.8.2), with the value at the
//!   radius subtracted so the filter falls continuously to 0.
//! - **mitchell** is Mitchell & Netravali's cubic ("Reconstruction Filters in
//!   Computer Graphics", SIGGRAPH 1988) with B = C = 1/3, its [−2, 2] support
//!   scaled to the filter's radius (2 by default). Its negative lobes sharpen.

use std::fmt;

/// The filter families.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum FilterKind {
    Box,
    Gaussian,
    Mitchell,
}

impl FilterKind {
    /// The name used on the command line and in film files.
    pub fn name(self) -> &'static str {
        match self {
            FilterKind::Box => "box",
            FilterKind::Gaussian => "gaussian",
            FilterKind::Mitchell => "mitchell",
        }
    }

    pub fn from_name(name: &str) -> Option<FilterKind> {
        [FilterKind::Box, FilterKind::Gaussian, FilterKind::Mitchell]
            .into_iter()
            .find(|k| k.name() == name)
    }

    /// The support's width (twice the radius) when none is given: Rayshade's
    /// 1 for the box and 1.8 for its Gaussian; Mitchell–Netravali's 4.
    pub fn default_width(self) -> f32 {
        match self {
            FilterKind::Box => 1.0,
            FilterKind::Gaussian => 1.8,
            FilterKind::Mitchell => 4.0,
        }
    }
}

/// The widest support accepted, in pixels: a sample then reaches 4 pixels
/// each way, and [`MAX_MARGIN`] bounds the per-sample weight arrays.
pub const MAX_FILTER_WIDTH: f32 = 8.0;

/// The most pixels a sample can reach beyond its own, each way.
pub const MAX_MARGIN: usize = 4;

/// Rayshade's Gaussian: e^(−x²/(2σ²)) with σ = 1 pixel.
const GAUSSIAN_SIGMA: f32 = 1.0;

/// A filter: its family and the radius of its support, in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelFilter {
    kind: FilterKind,
    radius: f32,
    /// For the Gaussian: the value at the radius, subtracted so it reaches 0.
    gaussian_floor: f32,
}

impl Default for PixelFilter {
    fn default() -> PixelFilter {
        PixelFilter::BOX
    }
}

impl fmt::Display for PixelFilter {
    /// "gaussian 1.8": the name and the width (round-trips through `parse`).
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{} {}", self.kind.name(), self.width())
    }
}

impl PixelFilter {
    /// Rayshade's box over the pixel: today's (unfiltered) rendering.
    pub const BOX: PixelFilter = PixelFilter {
        kind: FilterKind::Box,
        radius: 0.5,
        gaussian_floor: 0.0,
    };

    /// A filter of `kind` whose support is `width` pixels wide (default: the
    /// kind's own), refusing widths that are not in (0, [`MAX_FILTER_WIDTH`]].
    pub fn new(kind: FilterKind, width: Option<f32>) -> Result<PixelFilter, String> {
        let width = width.unwrap_or(kind.default_width());
        if !(width > 0.0 && width <= MAX_FILTER_WIDTH) {
            return Err(format!(
                "filter width {width} must be above 0 and at most {MAX_FILTER_WIDTH} pixels"
            ));
        }
        let radius = width / 2.0;
        let gaussian_floor = match kind {
            FilterKind::Gaussian => gaussian(radius),
            _ => 0.0,
        };
        Ok(PixelFilter {
            kind,
            radius,
            gaussian_floor,
        })
    }

    /// Reads what [`Display`](fmt::Display) writes: "NAME WIDTH".
    pub fn parse(text: &str) -> Result<PixelFilter, String> {
        let mut words = text.split_whitespace();
        let (Some(name), Some(width), None) = (words.next(), words.next(), words.next()) else {
            return Err(format!("'{text}' is not a filter name and width"));
        };
        let kind = FilterKind::from_name(name).ok_or_else(|| format!("unknown filter '{name}'"))?;
        let width: f32 = width
            .parse()
            .map_err(|_| format!("bad filter width '{width}'"))?;
        PixelFilter::new(kind, Some(width))
    }

    pub fn kind(&self) -> FilterKind {
        self.kind
    }

    pub fn radius(&self) -> f32 {
        self.radius
    }

    pub fn width(&self) -> f32 {
        2.0 * self.radius
    }

    /// True for the box over exactly the pixel: each sample lands in its own
    /// pixel with weight 1, so no splatting and no weights are needed.
    pub fn is_pixel_box(&self) -> bool {
        *self == PixelFilter::BOX
    }

    /// How many pixels beyond its own a sample can reach, each way. A sample
    /// of pixel p lies in [p, p + 1); it reaches pixel q when |p + o − (q + ½)|
    /// < radius for some o in [0, 1), that is when |p − q| < radius + ½.
    pub fn margin(&self) -> u32 {
        ((self.radius + 0.5).ceil() as u32).saturating_sub(1)
    }

    /// The 1D weight at offset `x` from a pixel centre (0 outside the radius).
    #[inline]
    pub fn weight_1d(&self, x: f32) -> f32 {
        let x = x.abs();
        if x >= self.radius {
            return 0.0;
        }
        match self.kind {
            FilterKind::Box => 1.0,
            FilterKind::Gaussian => (gaussian(x) - self.gaussian_floor).max(0.0),
            FilterKind::Mitchell => mitchell_netravali(2.0 * x / self.radius),
        }
    }

    /// The weight of a sample at (dx, dy) from a pixel centre.
    #[inline]
    pub fn weight(&self, dx: f32, dy: f32) -> f32 {
        self.weight_1d(dx) * self.weight_1d(dy)
    }
}

#[inline]
fn gaussian(x: f32) -> f32 {
    (-x * x / (2.0 * GAUSSIAN_SIGMA * GAUSSIAN_SIGMA)).exp()
}

/// Mitchell & Netravali's cubic on [0, 2) for B = C = 1/3 (their eq. 8),
/// as polynomials in |x| divided by 6.
#[inline]
fn mitchell_netravali(x: f32) -> f32 {
    const B: f32 = 1.0 / 3.0;
    const C: f32 = 1.0 / 3.0;
    let x = x.abs();
    let k = if x < 1.0 {
        (12.0 - 9.0 * B - 6.0 * C) * x * x * x
            + (-18.0 + 12.0 * B + 6.0 * C) * x * x
            + (6.0 - 2.0 * B)
    } else if x < 2.0 {
        (-B - 6.0 * C) * x * x * x
            + (6.0 * B + 30.0 * C) * x * x
            + (-12.0 * B - 48.0 * C) * x
            + (8.0 * B + 24.0 * C)
    } else {
        0.0
    };
    k / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ f over [−r, r] by the composite Simpson rule, in f64.
    fn integral_1d(filter: &PixelFilter) -> f64 {
        let r = f64::from(filter.radius());
        let n = 20_000;
        let h = 2.0 * r / n as f64;
        let mut sum = 0.0;
        for i in 0..=n {
            let x = -r + i as f64 * h;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            sum += w * f64::from(filter.weight_1d(x as f32));
        }
        sum * h / 3.0
    }

    /// erf by its Maclaurin series (fine for the small arguments used here).
    fn erf(x: f64) -> f64 {
        let mut term = x;
        let mut sum = x;
        for n in 1..60 {
            term *= -x * x / n as f64;
            sum += term / (2 * n + 1) as f64;
        }
        sum * 2.0 / std::f64::consts::PI.sqrt()
    }

    #[test]
    fn each_filter_integrates_to_its_analytic_value() {
        for width in [1.0f32, 1.8, 3.0, 4.0] {
            let r = f64::from(width / 2.0);
            let boxf = PixelFilter::new(FilterKind::Box, Some(width)).unwrap();
            let expected_box = 2.0 * r;
            // ∫ e^(−x²/2) − e^(−r²/2) over [−r, r] = √(2π)·erf(r/√2) − 2r·e^(−r²/2).
            let gauss = PixelFilter::new(FilterKind::Gaussian, Some(width)).unwrap();
            let expected_gauss = (2.0 * std::f64::consts::PI).sqrt()
                * erf(r / std::f64::consts::SQRT_2)
                - 2.0 * r * (-r * r / 2.0).exp();
            // The cubic integrates to 1 over [−2, 2]; scaled to [−r, r]: r/2.
            let mitchell = PixelFilter::new(FilterKind::Mitchell, Some(width)).unwrap();
            let expected_mitchell = r / 2.0;
            for (filter, expected) in [
                (boxf, expected_box),
                (gauss, expected_gauss),
                (mitchell, expected_mitchell),
            ] {
                let got = integral_1d(&filter);
                assert!(
                    (got - expected).abs() < 2e-4 * expected.max(1.0),
                    "{filter}: integral {got}, expected {expected}"
                );
                // Separable: the 2D integral is the square of the 1D one.
                let got_2d = got * got;
                assert!((got_2d - expected * expected).abs() < 5e-4 * expected.max(1.0));
            }
        }
    }

    #[test]
    fn mitchell_is_a_partition_of_unity_on_the_integer_lattice() {
        // With B + 2C = 1 the cubic's integer translates sum to 1 everywhere.
        let filter = PixelFilter::new(FilterKind::Mitchell, None).unwrap();
        for i in 0..50 {
            let x = i as f32 / 50.0;
            let sum: f32 = (-3..=3).map(|k| filter.weight_1d(x - k as f32)).sum();
            assert!((sum - 1.0).abs() < 1e-5, "at {x}: {sum}");
        }
        // And it has negative lobes between 1 and 2.
        assert!(filter.weight_1d(1.5) < 0.0);
    }

    #[test]
    fn the_gaussian_reaches_zero_at_its_radius_and_is_rayshades_in_between() {
        let g = PixelFilter::new(FilterKind::Gaussian, None).unwrap();
        assert_eq!(g.width(), 1.8);
        assert_eq!(g.weight_1d(0.9), 0.0);
        assert!(g.weight_1d(0.8999) < 1e-4);
        let floor = (-0.405f32).exp();
        assert!((g.weight_1d(0.0) - (1.0 - floor)).abs() < 1e-6);
        assert!((g.weight_1d(0.5) - ((-0.125f32).exp() - floor)).abs() < 1e-6);
    }

    #[test]
    fn margins_cover_exactly_the_pixels_a_sample_reaches() {
        for width in [0.5f32, 1.0, 1.5, 1.8, 2.0, 3.0, 4.0, 8.0] {
            let filter = PixelFilter::new(FilterKind::Box, Some(width)).unwrap();
            let m = filter.margin() as i32;
            // Brute force: offsets o in [0, 1), pixel distances d.
            let mut reach = 0;
            for d in 0..10 {
                for k in 0..1000 {
                    let o = k as f32 / 1000.0;
                    if filter.weight_1d(d as f32 + o - 0.5) != 0.0
                        || filter.weight_1d(-(d as f32) + o - 0.5) != 0.0
                    {
                        reach = reach.max(d);
                    }
                }
            }
            assert_eq!(m, reach, "width {width}");
            assert!(m as usize <= MAX_MARGIN);
        }
    }

    #[test]
    fn names_and_widths_round_trip_and_bad_widths_are_refused() {
        for kind in [FilterKind::Box, FilterKind::Gaussian, FilterKind::Mitchell] {
            for width in [None, Some(1.25f32), Some(3.7)] {
                let f = PixelFilter::new(kind, width).unwrap();
                assert_eq!(PixelFilter::parse(&f.to_string()).unwrap(), f);
            }
        }
        assert!(PixelFilter::new(FilterKind::Box, None)
            .unwrap()
            .is_pixel_box());
        assert!(!PixelFilter::new(FilterKind::Box, Some(2.0))
            .unwrap()
            .is_pixel_box());
        for bad in [0.0, -1.0, f32::NAN, 8.5, f32::INFINITY] {
            assert!(PixelFilter::new(FilterKind::Gaussian, Some(bad)).is_err());
        }
        assert!(PixelFilter::parse("lanczos 2").is_err());
    }
}
