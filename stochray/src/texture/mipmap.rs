//! A mip-map pyramid (Williams, "Pyramidal Parametrics", SIGGRAPH 1983) and its
//! filtered lookups: nearest or bilinear magnification, trilinear or
//! elliptical weighted average (EWA) minification.
//!
//! EWA (Greene & Heckbert, "Creating Raster Omnimax Images from Multiple
//! Perspective Views Using the Elliptical Weighted Average Filter", IEEE CG&A
//! 1986; Heckbert, "Fundamentals of Texture Mapping and Image Warping", 1989,
//! §3.5): the footprint is an ellipse in texture space; texels inside it are
//! averaged with Gaussian weights of the ellipse's quadratic form. The level
//! is chosen from the ellipse's minor axis, so the filter is only as wide
//! across the ray as the footprint is, and long along it; the ratio of the
//! axes is clamped at [`MAX_ANISOTROPY`] to bound the number of taps.
//!
//! Texture space is the unit square, periodic in both directions (Rayshade's
//! image textures repeat), with v = 0 at the BOTTOM of the picture: Rayshade
//! read its images with the Utah toolkit, whose scanline 0 is the bottom one.
//! Levels are therefore stored bottom row first.

use std::fmt;

use crate::image_io::RgbImage;
use crate::math::{Color, Vec2};

/// The longest EWA footprint relative to its width. Beyond it the minor axis
/// is widened (blurring across the ray) rather than the major shortened
/// (which would alias along it). Taps grow linearly with the ratio, about
/// 12·ratio per level; 8 keeps a grazing lookup under ~200 taps (pbrt-v4 uses
/// 8 too) while sharpening a floor to within 7° of the horizon
/// (1/sin 7° ≈ 8) — the cone stretch itself stops at 20.
pub const MAX_ANISOTROPY: f32 = 8.0;

/// The EWA Gaussian is cut where the quadratic form reaches this (2σ): the
/// weight there is e⁻² ≈ 0.14 of the centre's, and is shifted to 0 so that
/// the filter has no step at its edge.
const EWA_CUTOFF_R2: f32 = 4.0;

/// The variance (texels², at the level filtered) of the reconstruction
/// filter added to the footprint, as Heckbert does: it keeps at least a few
/// texel centres inside the smallest ellipse, so no lookup falls between them.
const EWA_RECONSTRUCTION_VARIANCE: f32 = 0.25;

/// Entries of the Gaussian weight table, indexed by r²/cutoff.
const GAUSSIAN_TABLE_SIZE: usize = 64;

/// One level of the pyramid, row 0 at v = 0 (the bottom of the picture).
struct MipLevel {
    width: u32,
    height: u32,
    texels: Vec<Color>,
}

impl MipLevel {
    /// Wraps integer texel coordinates into the level (the texture repeats).
    #[inline]
    fn wrap(&self, x: i64, y: i64) -> (usize, usize) {
        (
            x.rem_euclid(i64::from(self.width)) as usize,
            y.rem_euclid(i64::from(self.height)) as usize,
        )
    }

    #[inline]
    fn at(&self, x: usize, y: usize) -> Color {
        self.texels[y * self.width as usize + x]
    }

    /// The texel at integer coordinates, wrapped into the level.
    #[inline]
    fn texel(&self, x: i64, y: i64) -> Color {
        let (x, y) = self.wrap(x, y);
        self.at(x, y)
    }

    #[inline]
    fn nearest(&self, u: f32, v: f32) -> Color {
        // `as i64` saturates and maps NaN to 0: no coordinate can index out of bounds.
        let x = (u * self.width as f32).floor() as i64;
        let y = (v * self.height as f32).floor() as i64;
        self.texel(x, y)
    }

    /// Bilinear interpolation between the four texel centres around (u, v);
    /// texel (i, j) has its centre at ((i + ½)/w, (j + ½)/h).
    #[inline]
    fn bilinear(&self, u: f32, v: f32) -> Color {
        let fx = u * self.width as f32 - 0.5;
        let fy = v * self.height as f32 - 0.5;
        let x0 = fx.floor();
        let y0 = fy.floor();
        let tx = fx - x0;
        let ty = fy - y0;
        // Wrap before stepping to the neighbour: `x0 + 1` could overflow for
        // absurd coordinates (the casts saturate).
        let (x0, y0) = self.wrap(x0 as i64, y0 as i64);
        let x1 = if x0 + 1 == self.width as usize {
            0
        } else {
            x0 + 1
        };
        let y1 = if y0 + 1 == self.height as usize {
            0
        } else {
            y0 + 1
        };
        let bottom = self.at(x0, y0).lerp(self.at(x1, y0), tx);
        let top = self.at(x0, y1).lerp(self.at(x1, y1), tx);
        bottom.lerp(top, ty)
    }
}

/// A decoded image with all its box-filtered reductions, down to 1×1.
pub struct MipMap {
    levels: Vec<MipLevel>,
    /// exp(−r²/2) − exp(−cutoff/2) for r² = cutoff·i/(N−1), i < N: the EWA
    /// weights, tabulated once to keep `exp` out of the per-texel loop.
    gaussian: [f32; GAUSSIAN_TABLE_SIZE],
}

impl fmt::Debug for MipMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MipMap")
            .field("width", &self.width())
            .field("height", &self.height())
            .field("levels", &self.levels.len())
            .finish()
    }
}

impl MipMap {
    /// Builds the pyramid of `image` (row 0 at the top, as every [`RgbImage`]),
    /// taking its pixels as the base level so a large texture is never held
    /// twice. An empty image becomes a single black texel.
    pub fn new(image: RgbImage) -> MipMap {
        let (width, height) = (image.width as usize, image.height as usize);
        let base = if width == 0 || height == 0 || image.pixels.len() != width * height {
            MipLevel {
                width: 1,
                height: 1,
                texels: vec![Color::ZERO],
            }
        } else {
            // Flip in place: our row 0 is v = 0, the bottom of the picture.
            let mut texels = image.pixels;
            for row in 0..height / 2 {
                let (top, bottom) = texels.split_at_mut((height - 1 - row) * width);
                top[row * width..(row + 1) * width].swap_with_slice(&mut bottom[..width]);
            }
            MipLevel {
                width: image.width,
                height: image.height,
                texels,
            }
        };
        let mut levels = vec![base];
        loop {
            let last = levels.last().expect("the base level exists");
            if last.width == 1 && last.height == 1 {
                break;
            }
            let next = downsample(last);
            levels.push(next);
        }
        let edge = (-0.5 * EWA_CUTOFF_R2).exp();
        let gaussian = std::array::from_fn(|i| {
            let r2 = EWA_CUTOFF_R2 * i as f32 / (GAUSSIAN_TABLE_SIZE - 1) as f32;
            (-0.5 * r2).exp() - edge
        });
        MipMap { levels, gaussian }
    }

    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Size of a level.
    pub fn level_size(&self, level: usize) -> (u32, u32) {
        (self.levels[level].width, self.levels[level].height)
    }

    /// Texel `(x, y)` of a level, counting rows from v = 0 (the bottom), wrapping.
    pub fn texel(&self, level: usize, x: i64, y: i64) -> Color {
        self.levels[level].texel(x, y)
    }

    /// The texel of `level` that contains (u, v).
    pub fn nearest(&self, level: usize, u: f32, v: f32) -> Color {
        self.levels[level].nearest(u, v)
    }

    /// Bilinear interpolation of `level` at (u, v).
    pub fn bilinear(&self, level: usize, u: f32, v: f32) -> Color {
        self.levels[level].bilinear(u, v)
    }

    /// The filtered colour at (u, v) for a footprint `footprint_texels` wide,
    /// measured in texels of the full-resolution image.
    ///
    /// Footprints up to one texel magnify: bilinear when `smooth`, else the
    /// nearest texel (Rayshade's hard-edged look). Wider ones blend the two
    /// levels around `log2(footprint_texels)` (trilinear); for unsmoothed
    /// textures the finest level is sampled nearest, so the look changes
    /// continuously as a surface recedes.
    #[inline]
    pub fn lookup(&self, u: f32, v: f32, footprint_texels: f32, smooth: bool) -> Color {
        let base = &self.levels[0];
        // Point-sample when the footprint is small or unknown.
        if footprint_texels.is_nan() || footprint_texels <= 1.0 {
            return if smooth {
                base.bilinear(u, v)
            } else {
                base.nearest(u, v)
            };
        }
        let level = footprint_texels.log2();
        let coarsest = self.levels.len() - 1;
        if level >= coarsest as f32 {
            return self.levels[coarsest].bilinear(u, v);
        }
        let fine = level.floor() as usize;
        let t = level - fine as f32;
        let fine_colour = if fine == 0 && !smooth {
            base.nearest(u, v)
        } else {
            self.levels[fine].bilinear(u, v)
        };
        fine_colour.lerp(self.levels[fine + 1].bilinear(u, v), t)
    }
}

impl MipMap {
    /// The EWA-filtered colour at (u, v) for a footprint ellipse of conjugate
    /// semi-axes `axis_a`, `axis_b` in (u, v) (each half the footprint's
    /// extent along it; see [`super::footprint_ellipse_in_uv`]). The Gaussian
    /// has one standard deviation per semi-axis.
    ///
    /// A footprint no wider than one texel magnifies as [`MipMap::lookup`]
    /// does (bilinear, or nearest when not `smooth`); a wider one is averaged
    /// over the two levels around log2 of its minor width in texels, blended
    /// linearly, so the result varies continuously with distance.
    pub fn lookup_ewa(&self, u: f32, v: f32, axis_a: Vec2, axis_b: Vec2, smooth: bool) -> Color {
        let base = &self.levels[0];
        // One period is enough (the texture repeats), and keeps the texel
        // loops below from counting at magnitudes where x + 1 == x.
        let (u, v) = (u.rem_euclid(1.0), v.rem_euclid(1.0));
        let (w, h) = (base.width as f32, base.height as f32);
        // Axes in texels of the full-resolution image.
        let mut major = Vec2::new(axis_a.x * w, axis_a.y * h);
        let mut minor = Vec2::new(axis_b.x * w, axis_b.y * h);
        let length = |a: Vec2| (a.x * a.x + a.y * a.y).sqrt();
        if length(minor) > length(major) {
            std::mem::swap(&mut major, &mut minor);
        }
        let (major_length, mut minor_length) = (length(major), length(minor));
        // Small or unknown footprints (NaN fails the test) magnify.
        if !(major_length > 0.5 && major_length.is_finite() && u.is_finite() && v.is_finite()) {
            return if smooth {
                base.bilinear(u, v)
            } else {
                base.nearest(u, v)
            };
        }
        if minor_length * MAX_ANISOTROPY < major_length {
            // Widen the minor axis, keeping it conjugate: perpendicular to the
            // major is one valid choice when the old one is degenerate.
            let widened = major_length / MAX_ANISOTROPY;
            minor = if minor_length > 0.0 {
                minor * (widened / minor_length)
            } else {
                Vec2::new(-major.y, major.x) * (widened / major_length)
            };
            minor_length = widened;
        }
        // The level where the minor width (2 semi-axes) spans one texel.
        let level = (2.0 * minor_length).log2().max(0.0);
        let coarsest = self.levels.len() - 1;
        if level >= coarsest as f32 {
            return self.levels[coarsest].bilinear(u, v);
        }
        let fine = level as usize;
        let t = level - fine as f32;
        let fine_colour = self.ewa_level(fine, u, v, major, minor);
        if t == 0.0 {
            return fine_colour;
        }
        fine_colour.lerp(self.ewa_level(fine + 1, u, v, major, minor), t)
    }

    /// EWA over one level; the axes are in texels of level 0.
    fn ewa_level(&self, level: usize, u: f32, v: f32, major: Vec2, minor: Vec2) -> Color {
        let texels = &self.levels[level];
        let (w, h) = (texels.width as f32, texels.height as f32);
        let (scale_x, scale_y) = (w / self.width() as f32, h / self.height() as f32);
        let a = Vec2::new(major.x * scale_x, major.y * scale_y);
        let b = Vec2::new(minor.x * scale_x, minor.y * scale_y);
        // The footprint's covariance Σ = a aᵀ + b bᵀ (conjugate semi-axes as
        // one standard deviation each) plus the reconstruction filter's.
        let sxx = a.x * a.x + b.x * b.x + EWA_RECONSTRUCTION_VARIANCE;
        let sxy = a.x * a.y + b.x * b.y;
        let syy = a.y * a.y + b.y * b.y + EWA_RECONSTRUCTION_VARIANCE;
        let det = sxx * syy - sxy * sxy;
        // Texel (i, j) has its centre at (i + ½, j + ½): work in coordinates
        // where centres are integers.
        let (cx, cy) = (u * w - 0.5, v * h - 0.5);
        // r² = dᵀ Σ⁻¹ d = syy (dx − m dy)²/det + dy²/syy with m = sxy/syy:
        // each row's texels inside r² ≤ cutoff form one run around cx + m dy.
        let slope = sxy / syy;
        let y_extent = (EWA_CUTOFF_R2 * syy).sqrt();
        let table_scale = (GAUSSIAN_TABLE_SIZE - 1) as f32 / EWA_CUTOFF_R2;
        let mut sum = Color::ZERO;
        let mut weight_sum = 0.0f32;
        let (y_first, y_last) = ((cy - y_extent).ceil(), (cy + y_extent).floor());
        let mut y = y_first;
        while y <= y_last {
            let dy = y - cy;
            let row_r2 = dy * dy / syy;
            let x_extent = ((EWA_CUTOFF_R2 - row_r2).max(0.0) * det / syy).sqrt();
            let x_centre = cx + slope * dy;
            let (x_first, x_last) = ((x_centre - x_extent).ceil(), (x_centre + x_extent).floor());
            let (mut column, row) = texels.wrap(x_first as i64, y as i64);
            let row_texels = &texels.texels[row * texels.width as usize..][..texels.width as usize];
            let mut x = x_first;
            while x <= x_last {
                let dx = x - x_centre;
                let r2 = row_r2 + dx * dx * syy / det;
                // r2 ≤ cutoff up to rounding; the index clamp covers that.
                let index = ((r2 * table_scale) as usize).min(GAUSSIAN_TABLE_SIZE - 1);
                let weight = self.gaussian[index];
                sum += row_texels[column] * weight;
                weight_sum += weight;
                column += 1;
                if column == row_texels.len() {
                    column = 0;
                }
                x += 1.0;
            }
            y += 1.0;
        }
        if weight_sum > 0.0 {
            sum * (1.0 / weight_sum)
        } else {
            texels.bilinear(u, v)
        }
    }
}

/// Halves a level with an exact box filter. An odd size n shrinks to ⌊n/2⌋
/// texels, each the area-weighted mean of the n/⌊n/2⌋ input texels it covers,
/// so every level keeps the image's mean exactly (up to rounding).
fn downsample(level: &MipLevel) -> MipLevel {
    let (w, h) = (level.width as usize, level.height as usize);
    let (new_w, new_h) = ((w / 2).max(1), (h / 2).max(1));
    let across = box_weights(w, new_w);
    let down = box_weights(h, new_h);

    // Each output row: the source rows under it filtered across (in f64), then
    // summed down in the order of their taps, then back to f32. Working one
    // output row at a time keeps the scratch to two rows of the new width,
    // however large the texture.
    let mut texels = Vec::with_capacity(new_w * new_h);
    let mut across_row = vec![[0f64; 3]; new_w];
    let mut sums = vec![[0f64; 3]; new_w];
    for taps in &down {
        sums.fill([0.0; 3]);
        for &(j, row_weight) in taps {
            let src = &level.texels[j * w..(j + 1) * w];
            for (out, taps) in across_row.iter_mut().zip(&across) {
                let mut sum = [0f64; 3];
                for &(i, weight) in taps {
                    let c = src[i];
                    sum[0] += weight * f64::from(c.x);
                    sum[1] += weight * f64::from(c.y);
                    sum[2] += weight * f64::from(c.z);
                }
                *out = sum;
            }
            for (sum, c) in sums.iter_mut().zip(&across_row) {
                sum[0] += row_weight * c[0];
                sum[1] += row_weight * c[1];
                sum[2] += row_weight * c[2];
            }
        }
        texels.extend(
            sums.iter()
                .map(|s| Color::new(s[0] as f32, s[1] as f32, s[2] as f32)),
        );
    }
    MipLevel {
        width: new_w as u32,
        height: new_h as u32,
        texels,
    }
}

/// For each of `m` output texels, the input texels (of `n`) it overlaps and
/// their weights: output i covers [i·n/m, (i+1)·n/m) in input texel units.
/// Working in units of 1/m keeps the overlaps exact integers.
fn box_weights(n: usize, m: usize) -> Vec<Vec<(usize, f64)>> {
    (0..m)
        .map(|i| {
            let (start, end) = (i * n, (i + 1) * n);
            (start / m..end.div_ceil(m))
                .filter_map(|j| {
                    let overlap = end.min((j + 1) * m).saturating_sub(start.max(j * m));
                    (overlap > 0).then_some((j, overlap as f64 / n as f64))
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An image whose every texel differs, in all three channels.
    fn varied_image(width: u32, height: u32) -> RgbImage {
        let mut image = RgbImage::new(width, height, Color::ZERO);
        for y in 0..height {
            for x in 0..width {
                let k = (x * 7 + y * 13) as f32;
                *image.pixel_mut(x, y) = Color::new(
                    (k * 0.37).sin().abs(),
                    (x as f32 * 0.1).fract(),
                    (y as f32 * 0.29).fract(),
                );
            }
        }
        image
    }

    fn mean(colors: impl Iterator<Item = Color>) -> [f64; 3] {
        let mut sum = [0f64; 3];
        let mut n = 0usize;
        for c in colors {
            sum[0] += f64::from(c.x);
            sum[1] += f64::from(c.y);
            sum[2] += f64::from(c.z);
            n += 1;
        }
        sum.map(|s| s / n as f64)
    }

    fn level_mean(mipmap: &MipMap, level: usize) -> [f64; 3] {
        let (w, h) = mipmap.level_size(level);
        mean(
            (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| mipmap.texel(level, i64::from(x), i64::from(y))),
        )
    }

    fn assert_close(a: Color, b: Color, tolerance: f32) {
        assert!(
            (a - b).abs().max_component() <= tolerance,
            "{a:?} differs from {b:?}"
        );
    }

    #[test]
    fn every_level_keeps_the_image_mean_for_odd_and_even_sizes() {
        for (w, h) in [(8, 8), (7, 5), (13, 1), (1, 6), (31, 17)] {
            let image = varied_image(w, h);
            let expected = mean(image.pixels.iter().copied());
            let mipmap = MipMap::new(image.clone());
            assert_eq!(mipmap.level_size(mipmap.level_count() - 1), (1, 1));
            for level in 0..mipmap.level_count() {
                let got = level_mean(&mipmap, level);
                for c in 0..3 {
                    assert!(
                        (got[c] - expected[c]).abs() < 1e-5 * (1.0 + expected[c].abs()),
                        "{w}x{h} level {level}: {got:?} vs {expected:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn box_weights_of_an_odd_size_cover_each_input_equally() {
        let weights = box_weights(7, 3);
        let mut per_input = [0f64; 7];
        for taps in &weights {
            let total: f64 = taps.iter().map(|t| t.1).sum();
            assert!((total - 1.0).abs() < 1e-12);
            for &(j, w) in taps {
                per_input[j] += w;
            }
        }
        for w in per_input {
            assert!((w - 3.0 / 7.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_footprint_covering_the_whole_image_returns_its_mean() {
        let image = varied_image(12, 9);
        let m = mean(image.pixels.iter().copied());
        let expected = Color::new(m[0] as f32, m[1] as f32, m[2] as f32);
        let mipmap = MipMap::new(image.clone());
        for (u, v) in [(0.1, 0.2), (0.77, 0.5), (-3.3, 8.9)] {
            for smooth in [false, true] {
                assert_close(mipmap.lookup(u, v, 12.0, smooth), expected, 1e-5);
                assert_close(mipmap.lookup(u, v, 1e6, smooth), expected, 1e-5);
            }
        }
    }

    #[test]
    fn bilinear_returns_texels_at_centres_and_averages_midway() {
        let image = varied_image(5, 4);
        let mipmap = MipMap::new(image.clone());
        let centre = |x: u32, y: u32| ((x as f32 + 0.5) / 5.0, (y as f32 + 0.5) / 4.0);
        for y in 0..4 {
            for x in 0..5 {
                let (u, v) = centre(x, y);
                // Row y counted from the bottom is image row 3 - y.
                assert_close(mipmap.bilinear(0, u, v), image.pixel(x, 3 - y), 1e-6);
            }
        }
        // Midway between two horizontal neighbours, and among four.
        let (u, v) = centre(1, 2);
        let right = image.pixel(2, 1);
        let here = image.pixel(1, 1);
        assert_close(mipmap.bilinear(0, u + 0.1, v), (here + right) * 0.5, 1e-6);
        let above = image.pixel(1, 0);
        let diagonal = image.pixel(2, 0);
        assert_close(
            mipmap.bilinear(0, u + 0.1, v + 0.125),
            (here + right + above + diagonal) * 0.25,
            1e-6,
        );
    }

    #[test]
    fn the_base_level_is_the_picture_upside_down_for_odd_and_even_heights() {
        for (w, h) in [(3, 5), (4, 1), (2, 6), (1, 7)] {
            let image = varied_image(w, h);
            let mipmap = MipMap::new(image.clone());
            for y in 0..h {
                for x in 0..w {
                    let (u, v) = ((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
                    assert_close(mipmap.bilinear(0, u, v), image.pixel(x, h - 1 - y), 1e-6);
                }
            }
        }
    }

    #[test]
    fn bilinear_wraps_across_the_edges() {
        let image = varied_image(4, 3);
        let mipmap = MipMap::new(image.clone());
        // u = 0 lies midway between the last column's centre and the first's.
        let left = image.pixel(0, 2);
        let right = image.pixel(3, 2);
        assert_close(
            mipmap.bilinear(0, 0.0, 0.5 / 3.0),
            (left + right) * 0.5,
            1e-6,
        );
        // Whole periods away, the same value.
        assert_close(
            mipmap.bilinear(0, 0.3 + 5.0, 0.4 - 2.0),
            mipmap.bilinear(0, 0.3, 0.4),
            1e-5,
        );
    }

    #[test]
    fn nearest_is_constant_within_a_texel_and_smooth_is_not() {
        let image = varied_image(4, 4);
        let mipmap = MipMap::new(image.clone());
        let texel = image.pixel(2, 3); // column 2, bottom row
        for (u, v) in [(0.51, 0.01), (0.6, 0.2), (0.74, 0.24)] {
            assert_eq!(mipmap.lookup(u, v, 0.0, false), texel);
        }
        let a = mipmap.lookup(0.51, 0.01, 0.0, true);
        let b = mipmap.lookup(0.74, 0.24, 0.0, true);
        assert!((a - b).abs().max_component() > 1e-3);
        // At the texel centre both filters agree.
        assert_close(mipmap.lookup(0.625, 0.125, 0.0, true), texel, 1e-6);
    }

    #[test]
    fn minification_blends_levels_continuously() {
        let image = varied_image(16, 16);
        let mipmap = MipMap::new(image.clone());
        let (u, v) = (0.3, 0.6);
        // At a footprint of exactly 2^k texels, the lookup is level k alone.
        assert_close(
            mipmap.lookup(u, v, 4.0, true),
            mipmap.bilinear(2, u, v),
            1e-6,
        );
        // Halfway in log2 between levels 1 and 2: their average.
        let between = mipmap.lookup(u, v, 2f32.powf(1.5), true);
        assert_close(
            between,
            (mipmap.bilinear(1, u, v) + mipmap.bilinear(2, u, v)) * 0.5,
            1e-5,
        );
        // Continuous at one texel for the unsmoothed look.
        let just_above = mipmap.lookup(u, v, 1.0001, false);
        assert_close(just_above, mipmap.nearest(0, u, v), 1e-3);
    }

    /// 64×64 stripes 4 texels wide (period 8): along v when `along_v`
    /// (varying with u), else along u.
    fn stripes(along_v: bool) -> MipMap {
        let mut image = RgbImage::new(64, 64, Color::ZERO);
        for y in 0..64 {
            for x in 0..64 {
                let across = if along_v { x } else { y };
                if (across / 4) % 2 == 0 {
                    *image.pixel_mut(x, y) = Color::ONE;
                }
            }
        }
        MipMap::new(image.clone())
    }

    /// Max − min of the red channel over 64 positions across two periods
    /// of the stripes (at a fixed point along them).
    fn contrast(lookup: impl Fn(f32) -> Color) -> f32 {
        let values: Vec<f32> = (0..64)
            .map(|i| lookup(0.31 + i as f32 / 64.0 * 0.25).x)
            .collect();
        let max = values.iter().copied().fold(f32::MIN, f32::max);
        let min = values.iter().copied().fold(f32::MAX, f32::min);
        max - min
    }

    #[test]
    fn ewa_keeps_stripes_along_the_footprint_sharp_where_trilinear_blurs_them() {
        // A footprint 8 texels long along v and 1 across (a floor seen at
        // 1/8 grazing): semi-axes 4 and 0.5 texels.
        let (major, minor) = (Vec2::new(0.0, 4.0 / 64.0), Vec2::new(0.5 / 64.0, 0.0));
        let along = stripes(true);
        let ewa = contrast(|u| along.lookup_ewa(u, 0.4, major, minor, true));
        // Trilinear takes the longer extent, 8 texels, in both directions:
        // level 3, whose texels each hold one whole period.
        let trilinear = contrast(|u| along.lookup(u, 0.4, 8.0, true));
        assert!(ewa > 0.6, "EWA contrast {ewa}");
        assert!(trilinear < 0.05, "trilinear contrast {trilinear}");
        // The same footprint over stripes across it must not alias: the
        // Gaussian of σ = 4 texels leaves under 10% of a period-8 square wave.
        let across = stripes(false);
        let aliased = contrast(|v| across.lookup_ewa(0.4, v, major, minor, true));
        assert!(aliased < 0.1, "EWA contrast along the footprint {aliased}");
    }

    #[test]
    fn ewa_of_a_minified_texture_averages_to_its_mean() {
        let image = varied_image(32, 32);
        let m = mean(image.pixels.iter().copied());
        let expected = Color::new(m[0] as f32, m[1] as f32, m[2] as f32);
        let mipmap = MipMap::new(image.clone());
        // A footprint over the whole image is its mean.
        for (u, v) in [(0.1, 0.2), (0.77, 0.5), (-3.3, 8.9)] {
            let whole = mipmap.lookup_ewa(u, v, Vec2::new(2.0, 0.0), Vec2::new(0.0, 2.0), true);
            assert_close(whole, expected, 1e-5);
        }
        // A skewed, anisotropic footprint a few texels long (levels 1–2),
        // looked up on a grid finer than the texels: the lookups average to
        // the mean, since every weight is normalised and the grid covers the
        // period evenly.
        let (major, minor) = (
            Vec2::new(3.0 / 32.0, 2.0 / 32.0),
            Vec2::new(-0.4 / 32.0, 0.7 / 32.0),
        );
        let n = 96;
        let average = mean((0..n * n).map(|k| {
            let (i, j) = (k % n, k / n);
            let (u, v) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            mipmap.lookup_ewa(u, v, major, minor, true)
        }));
        for c in 0..3 {
            assert!(
                (average[c] - m[c]).abs() < 0.01 * m[c].max(0.05),
                "channel {c}: {average:?} vs {m:?}"
            );
        }
    }

    #[test]
    fn ewa_magnifies_small_footprints_like_the_other_filters() {
        let mipmap = MipMap::new(varied_image(8, 8));
        let (major, minor) = (Vec2::new(0.3 / 8.0, 0.1 / 8.0), Vec2::new(0.0, 0.2 / 8.0));
        for (u, v) in [(0.13, 0.71), (0.5, 0.5), (0.99, 0.01)] {
            assert_eq!(
                mipmap.lookup_ewa(u, v, major, minor, true),
                mipmap.bilinear(0, u, v)
            );
            assert_eq!(
                mipmap.lookup_ewa(u, v, major, minor, false),
                mipmap.nearest(0, u, v)
            );
        }
    }

    #[test]
    fn ewa_clamps_the_anisotropy_and_varies_continuously() {
        let mipmap = stripes(true);
        // Stripes along v, a footprint 64 texels long along them and 0 wide:
        // the minor axis widens to 64/8 = 8 texels (semi-axis 4), so the
        // period-8 stripes blur away instead of the lookup reading 0 texels.
        let clamped = contrast(|u| {
            mipmap.lookup_ewa(u, 0.4, Vec2::new(0.0, 32.0 / 64.0), Vec2::default(), true)
        });
        assert!(clamped < 0.1, "clamped contrast {clamped}");
        // Continuous in the footprint's size across a level boundary.
        let at = |scale: f32| {
            mipmap.lookup_ewa(
                0.37,
                0.4,
                Vec2::new(0.0, 4.0 * scale / 64.0),
                Vec2::new(scale / 64.0, 0.0),
                true,
            )
        };
        assert_close(at(0.999), at(1.001), 0.01);
    }

    #[test]
    fn odd_inputs_never_panic() {
        let mipmap = MipMap::new(RgbImage::new(0, 0, Color::ONE));
        assert_eq!(mipmap.lookup(0.5, 0.5, 0.0, false), Color::ZERO);
        let mipmap = MipMap::new(varied_image(3, 2));
        for x in [f32::NAN, f32::INFINITY, -f32::INFINITY, 1e30, -1e30] {
            let _ = mipmap.lookup(x, 0.5, 0.0, false);
            let _ = mipmap.lookup(0.5, x, 3.0, true);
            let _ = mipmap.lookup(0.5, 0.5, x, true);
            let axis = Vec2::new(x, 0.1);
            let _ = mipmap.lookup_ewa(x, 0.5, Vec2::new(0.3, 0.2), Vec2::new(0.1, 0.0), true);
            let _ = mipmap.lookup_ewa(0.5, 0.5, axis, Vec2::new(0.0, 0.1), true);
            let _ = mipmap.lookup_ewa(0.5, 0.5, Vec2::new(0.0, 0.1), axis, false);
        }
    }
}
