//! The structural similarity index (Wang, Bovik, Sheikh & Simoncelli 2004,
//! "Image quality assessment: from error visibility to structural
//! similarity"), as `stochray diff` prints it: per colour channel, local
//! means, variances and covariance under an 11×11 Gaussian window of σ = 1.5
//! pixels (the paper's), C₁ = (0.01 L)², C₂ = (0.03 L)² with L = 1, averaged
//! over every pixel and channel. Near the border the window is cut off and
//! renormalised, so small images keep all their pixels.
//!
//! 1 for identical images; a structure that differs (a shifted edge, a
//! different texture) brings it down far more than a uniform change of
//! brightness does.

use stochray::image_io::RgbImage;

const SIGMA: f64 = 1.5;
const RADIUS: i64 = 5;
const C1: f64 = 0.01 * 0.01;
const C2: f64 = 0.03 * 0.03;

/// Mean SSIM of `a` against `b` (same size, which the caller checks).
pub fn ssim(a: &RgbImage, b: &RgbImage) -> f64 {
    let (w, h) = (a.width as usize, a.height as usize);
    let weights: Vec<f64> = (-RADIUS..=RADIUS)
        .map(|d| (-(d * d) as f64 / (2.0 * SIGMA * SIGMA)).exp())
        .collect();
    let mut total = 0.0;
    for channel in 0..3 {
        let value = |img: &RgbImage, i: usize| {
            let c = img.pixels[i];
            f64::from([c.x, c.y, c.z][channel])
        };
        let x: Vec<f64> = (0..w * h).map(|i| value(a, i)).collect();
        let y: Vec<f64> = (0..w * h).map(|i| value(b, i)).collect();
        let product =
            |p: &[f64], q: &[f64]| -> Vec<f64> { p.iter().zip(q).map(|(p, q)| p * q).collect() };
        let fields = [product(&x, &x), product(&y, &y), product(&x, &y), x, y];
        let [xx, yy, xy, mean_x, mean_y] = fields.map(|f| blur(&f, w, h, &weights));
        for i in 0..w * h {
            let (mx, my) = (mean_x[i], mean_y[i]);
            let vx = (xx[i] - mx * mx).max(0.0);
            let vy = (yy[i] - my * my).max(0.0);
            let cov = xy[i] - mx * my;
            total += ((2.0 * mx * my + C1) * (2.0 * cov + C2))
                / ((mx * mx + my * my + C1) * (vx + vy + C2));
        }
    }
    total / (3 * w * h).max(1) as f64
}

/// The separable Gaussian average of `field` (row-major, `w`×`h`), the window
/// cut off at the image's edges and renormalised.
fn blur(field: &[f64], w: usize, h: usize, weights: &[f64]) -> Vec<f64> {
    let pass = |input: &[f64], along_x: bool| -> Vec<f64> {
        let mut out = vec![0.0; w * h];
        for py in 0..h {
            for px in 0..w {
                let (mut sum, mut norm) = (0.0, 0.0);
                for (k, wt) in weights.iter().enumerate() {
                    let d = k as i64 - RADIUS;
                    let (qx, qy) = if along_x {
                        (px as i64 + d, py as i64)
                    } else {
                        (px as i64, py as i64 + d)
                    };
                    if qx < 0 || qy < 0 || qx >= w as i64 || qy >= h as i64 {
                        continue;
                    }
                    sum += wt * input[qy as usize * w + qx as usize];
                    norm += wt;
                }
                out[py * w + px] = sum / norm;
            }
        }
        out
    };
    pass(&pass(field, true), false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stochray::math::Color;

    fn checkerboard(n: u32, low: f32, high: f32) -> RgbImage {
        let mut image = RgbImage::new(n, n, Color::new(0.0, 0.0, 0.0));
        for y in 0..n {
            for x in 0..n {
                let v = if (x / 2 + y / 2) % 2 == 0 { low } else { high };
                *image.pixel_mut(x, y) = Color::new(v, v, v);
            }
        }
        image
    }

    #[test]
    fn identical_images_score_one() {
        let a = checkerboard(16, 0.1, 0.9);
        assert!((ssim(&a, &a) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn flat_images_score_their_luminance_term() {
        // No variance anywhere: SSIM is (2ab + C1)/(a² + b² + C1) exactly.
        let flat = |v| RgbImage::new(8, 8, Color::new(v, v, v));
        let (a, b) = (0.25f64, 0.5f64);
        let expected = (2.0 * a * b + C1) / (a * a + b * b + C1);
        let got = ssim(&flat(0.25), &flat(0.5));
        assert!((got - expected).abs() < 1e-9, "{got} vs {expected}");
    }

    #[test]
    fn a_shifted_structure_scores_lower_than_a_brightness_change() {
        let a = checkerboard(24, 0.1, 0.9);
        let brighter = checkerboard(24, 0.15, 0.95);
        let inverted = checkerboard(24, 0.9, 0.1);
        let (s_bright, s_inverted) = (ssim(&a, &brighter), ssim(&a, &inverted));
        assert!(s_bright > 0.95, "{s_bright}");
        assert!(s_inverted < 0.0, "{s_inverted}");
    }
}
