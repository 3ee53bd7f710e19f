//! A perceptual difference in the manner of FLIP (Andersson, Nilsson,
//! Akenine-Möller, Oskarsson, Åström and Fairchild, "FLIP: A Difference
//! Evaluator for Alternating Images", HPG 2020): the error a viewer sees when
//! flipping between two images, per pixel in [0, 1], averaged over the image.
//!
//! The pipeline and its constants are the paper's (LDR version):
//! - colour: both images go to the linear opponent space YCxCz, are blurred by
//!   the contrast-sensitivity filters of each channel (Gaussians fitted to the
//!   CSFs, sized by the pixels per degree of visual angle), come back to
//!   linear RGB clamped to [0, 1], then to CIELAB with the Hunt adjustment
//!   (chroma scaled by 0.01·L); their HyAB distance, raised to q_c, is
//!   compressed so that the largest difference of the gamut (green against
//!   blue) maps to 1, with a knee at p_c·c_max ↦ p_t;
//! - features: edges (first derivative of a Gaussian) and points (second
//!   derivative) of the luminance; the larger difference of their magnitudes,
//!   over √2, raised to q_f, is the feature error ΔE_f;
//! - per pixel, ΔE = ΔE_c^(1 − ΔE_f): a feature difference pushes the colour
//!   error up towards 1.
//!
//! What this implementation decides itself: the images are taken as what a
//! viewer of stochray's 8-bit output sees, so a linear value v is shown as the
//! sRGB code value clamp(v, 0, 1) (stochray writes linear values, gamma 1, by
//! default, as Rayshade did); the filters are evaluated separably, each Gaussian
//! normalised on its discrete support; image borders repeat the edge pixel.

use stochray::image_io::RgbImage;

/// Pixels per degree of a 0.7 m wide, 3840-pixel monitor seen from 0.7 m, the
/// paper's default viewing condition.
pub const DEFAULT_PIXELS_PER_DEGREE: f64 = 67.0;

const Q_C: f64 = 0.7;
const P_C: f64 = 0.4;
const P_T: f64 = 0.95;
const FEATURE_WIDTH_DEGREES: f64 = 0.082;
const Q_F: f64 = 0.5;

/// The contrast sensitivity filter of each YCxCz channel as the sum of two
/// Gaussians a·√(π/b)·exp(−π²r²/b), r in degrees: (a1, b1, a2, b2).
const CSF: [(f64, f64, f64, f64); 3] = [
    (1.0, 0.0047, 0.0, 1e-5),
    (1.0, 0.0053, 0.0, 1e-5),
    (34.1, 0.04, 13.5, 0.025),
];

/// Linear sRGB to CIE XYZ (D65).
const RGB_TO_XYZ: [[f64; 3]; 3] = [
    [0.412_456_4, 0.357_576_1, 0.180_437_5],
    [0.212_672_9, 0.715_152_2, 0.072_175_0],
    [0.019_333_9, 0.119_192_0, 0.950_304_1],
];

/// An image as three planes of f64, row by row.
#[derive(Clone)]
struct Planes {
    width: usize,
    height: usize,
    planes: [Vec<f64>; 3],
}

impl Planes {
    fn map(width: usize, height: usize, pixels: impl Iterator<Item = [f64; 3]>) -> Planes {
        let mut planes = [
            Vec::with_capacity(width * height),
            Vec::with_capacity(width * height),
            Vec::with_capacity(width * height),
        ];
        for p in pixels {
            for (plane, v) in planes.iter_mut().zip(p) {
                plane.push(v);
            }
        }
        Planes {
            width,
            height,
            planes,
        }
    }

    fn pixel(&self, i: usize) -> [f64; 3] {
        [self.planes[0][i], self.planes[1][i], self.planes[2][i]]
    }
}

fn multiply(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    m.map(|row| row[0] * v[0] + row[1] * v[1] + row[2] * v[2])
}

fn invert(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let cofactor = |r: usize, c: usize| {
        let (r0, r1) = ((r + 1) % 3, (r + 2) % 3);
        let (c0, c1) = ((c + 1) % 3, (c + 2) % 3);
        m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
    };
    let mut inverse = [[0.0; 3]; 3];
    for (r, row) in inverse.iter_mut().enumerate() {
        for (c, value) in row.iter_mut().enumerate() {
            *value = cofactor(c, r) / det;
        }
    }
    inverse
}

/// The white point: XYZ of linear RGB (1, 1, 1), so white has no chroma.
fn white() -> [f64; 3] {
    multiply(&RGB_TO_XYZ, [1.0; 3])
}

/// The sRGB electro-optical transfer: code value to linear light.
fn srgb_to_linear(code: f64) -> f64 {
    if code <= 0.040_45 {
        code / 12.92
    } else {
        ((code + 0.055) / 1.055).powf(2.4)
    }
}

fn xyz_to_ycxcz(xyz: [f64; 3], white: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = [xyz[0] / white[0], xyz[1] / white[1], xyz[2] / white[2]];
    [116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z)]
}

fn ycxcz_to_xyz(c: [f64; 3], white: [f64; 3]) -> [f64; 3] {
    let y = (c[0] + 16.0) / 116.0;
    let x = y + c[1] / 500.0;
    let z = y - c[2] / 200.0;
    [x * white[0], y * white[1], z * white[2]]
}

fn xyz_to_lab(xyz: [f64; 3], white: [f64; 3]) -> [f64; 3] {
    const DELTA: f64 = 6.0 / 29.0;
    let f = |t: f64| {
        if t > DELTA * DELTA * DELTA {
            t.cbrt()
        } else {
            t / (3.0 * DELTA * DELTA) + 4.0 / 29.0
        }
    };
    let [fx, fy, fz] = [
        f(xyz[0] / white[0]),
        f(xyz[1] / white[1]),
        f(xyz[2] / white[2]),
    ];
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// CIELAB with the Hunt effect: chroma grows with lightness.
fn hunt_lab(linear_rgb: [f64; 3], white: [f64; 3]) -> [f64; 3] {
    let [l, a, b] = xyz_to_lab(multiply(&RGB_TO_XYZ, linear_rgb), white);
    [l, 0.01 * l * a, 0.01 * l * b]
}

fn hyab(p: [f64; 3], q: [f64; 3]) -> f64 {
    (p[0] - q[0]).abs() + ((p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
}

/// Convolves `plane` with the separable kernel `across(x)·down(y)`; both
/// kernels have odd length, centred; borders repeat the edge pixel.
fn convolve(plane: &[f64], width: usize, height: usize, across: &[f64], down: &[f64]) -> Vec<f64> {
    let clamp = |i: isize, n: usize| i.clamp(0, n as isize - 1) as usize;
    let (ra, rd) = ((across.len() / 2) as isize, (down.len() / 2) as isize);
    let mut rows = vec![0.0; width * height];
    for y in 0..height {
        let row = &plane[y * width..(y + 1) * width];
        for x in 0..width {
            rows[y * width + x] = across
                .iter()
                .enumerate()
                .map(|(k, w)| w * row[clamp(x as isize + k as isize - ra, width)])
                .sum();
        }
    }
    let mut out = vec![0.0; width * height];
    for y in 0..height {
        for x in 0..width {
            out[y * width + x] = down
                .iter()
                .enumerate()
                .map(|(k, w)| w * rows[clamp(y as isize + k as isize - rd, height) * width + x])
                .sum();
        }
    }
    out
}

/// exp(−π²x²/b) at pixel offsets −r..=r, x = offset/ppd degrees.
fn csf_gaussian(b: f64, radius: usize, ppd: f64) -> Vec<f64> {
    let r = radius as isize;
    (-r..=r)
        .map(|i| {
            let x = i as f64 / ppd;
            (-std::f64::consts::PI.powi(2) * x * x / b).exp()
        })
        .collect()
}

/// Each YCxCz channel blurred by its contrast sensitivity filter.
fn csf_filter(ycxcz: &Planes, ppd: f64) -> Planes {
    // The widest Gaussian decides the support: 3 standard deviations,
    // σ = √(b/(2π²)) degrees.
    let widest = CSF.iter().map(|c| c.1.max(c.3)).fold(0.0, f64::max);
    let sigma_degrees = (widest / (2.0 * std::f64::consts::PI.powi(2))).sqrt();
    let radius = (3.0 * sigma_degrees * ppd).ceil().max(1.0) as usize;
    let mut out = ycxcz.clone();
    for (channel, &(a1, b1, a2, b2)) in CSF.iter().enumerate() {
        let plane = &ycxcz.planes[channel];
        let (g1, g2) = (csf_gaussian(b1, radius, ppd), csf_gaussian(b2, radius, ppd));
        // Weights of the two 2-D Gaussians and the discrete kernel's total,
        // Σ_xy w·g(x)g(y) = w·(Σ g)², so the filter keeps a flat image flat.
        let (w1, w2) = (
            a1 * (std::f64::consts::PI / b1).sqrt(),
            a2 * (std::f64::consts::PI / b2).sqrt(),
        );
        let (s1, s2): (f64, f64) = (g1.iter().sum(), g2.iter().sum());
        let total = w1 * s1 * s1 + w2 * s2 * s2;
        let first = convolve(plane, ycxcz.width, ycxcz.height, &g1, &g1);
        let result: Vec<f64> = if w2 > 0.0 {
            let second = convolve(plane, ycxcz.width, ycxcz.height, &g2, &g2);
            first
                .iter()
                .zip(&second)
                .map(|(p, q)| (w1 * p + w2 * q) / total)
                .collect()
        } else {
            first.iter().map(|p| w1 * p / total).collect()
        };
        out.planes[channel] = result;
    }
    out
}

/// The feature detectors' 1-D kernels at σ pixels: the Gaussian (sum 1), its
/// first derivative (positive part sums to 1) and its second derivative
/// (positive part 1, negative part −1).
fn feature_kernels(sigma: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let r = (3.0 * sigma).ceil().max(1.0) as isize;
    let g: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let sum: f64 = g.iter().sum();
    let gaussian: Vec<f64> = g.iter().map(|v| v / sum).collect();
    let first: Vec<f64> = (-r..=r).zip(&g).map(|(i, v)| -(i as f64) * v).collect();
    let positive: f64 = first.iter().filter(|v| **v > 0.0).sum();
    let first = first.iter().map(|v| v / positive).collect();
    let second: Vec<f64> = (-r..=r)
        .zip(&g)
        .map(|(i, v)| ((i * i) as f64 / (sigma * sigma) - 1.0) * v)
        .collect();
    let positive: f64 = second.iter().filter(|v| **v > 0.0).sum();
    let negative: f64 = -second.iter().filter(|v| **v < 0.0).sum::<f64>();
    let second = second
        .iter()
        .map(|&v| if v > 0.0 { v / positive } else { v / negative })
        .collect();
    (gaussian, first, second)
}

/// Edge and point strengths of a luminance plane.
fn features(luminance: &[f64], width: usize, height: usize, ppd: f64) -> (Vec<f64>, Vec<f64>) {
    let sigma = 0.5 * FEATURE_WIDTH_DEGREES * ppd;
    let (gaussian, first, second) = feature_kernels(sigma);
    let magnitude = |a: Vec<f64>, b: Vec<f64>| -> Vec<f64> {
        a.iter().zip(&b).map(|(x, y)| x.hypot(*y)).collect()
    };
    let edges = magnitude(
        convolve(luminance, width, height, &first, &gaussian),
        convolve(luminance, width, height, &gaussian, &first),
    );
    let points = magnitude(
        convolve(luminance, width, height, &second, &gaussian),
        convolve(luminance, width, height, &gaussian, &second),
    );
    (edges, points)
}

struct Prepared {
    hunt_lab: Planes,
    edges: Vec<f64>,
    points: Vec<f64>,
}

fn prepare(image: &RgbImage, ppd: f64) -> Prepared {
    let white = white();
    let (width, height) = (image.width as usize, image.height as usize);
    let linear: Vec<[f64; 3]> = image
        .pixels
        .iter()
        .map(|c| {
            [c.x, c.y, c.z].map(|v| {
                let code = if v.is_nan() {
                    0.0
                } else {
                    f64::from(v).clamp(0.0, 1.0)
                };
                srgb_to_linear(code)
            })
        })
        .collect();
    let ycxcz = Planes::map(
        width,
        height,
        linear
            .iter()
            .map(|&rgb| xyz_to_ycxcz(multiply(&RGB_TO_XYZ, rgb), white)),
    );
    // The feature detectors see the unfiltered luminance, (Y' + 16)/116 = Y/Yn.
    let luminance: Vec<f64> = ycxcz.planes[0].iter().map(|y| (y + 16.0) / 116.0).collect();
    let (edges, points) = features(&luminance, width, height, ppd);
    let filtered = csf_filter(&ycxcz, ppd);
    let xyz_to_rgb = invert(&RGB_TO_XYZ);
    let hunt = Planes::map(
        width,
        height,
        (0..width * height).map(|i| {
            let rgb = multiply(&xyz_to_rgb, ycxcz_to_xyz(filtered.pixel(i), white));
            hunt_lab(rgb.map(|v| v.clamp(0.0, 1.0)), white)
        }),
    );
    Prepared {
        hunt_lab: hunt,
        edges,
        points,
    }
}

/// The per-pixel FLIP error of `image` against `reference` (same size; the
/// caller checks), each in [0, 1], row by row.
pub fn flip_map(image: &RgbImage, reference: &RgbImage, ppd: f64) -> Vec<f64> {
    let (test, truth) = (prepare(image, ppd), prepare(reference, ppd));
    let white = white();
    let c_max = hyab(
        hunt_lab([0.0, 1.0, 0.0], white),
        hunt_lab([0.0, 0.0, 1.0], white),
    )
    .powf(Q_C);
    let knee = P_C * c_max;
    (0..test.edges.len())
        .map(|i| {
            let distance = hyab(test.hunt_lab.pixel(i), truth.hunt_lab.pixel(i)).powf(Q_C);
            let colour = if distance < knee {
                distance * P_T / knee
            } else {
                P_T + (distance - knee) / (c_max - knee) * (1.0 - P_T)
            };
            let feature = ((test.edges[i] - truth.edges[i])
                .abs()
                .max((test.points[i] - truth.points[i]).abs())
                / std::f64::consts::SQRT_2)
                .powf(Q_F);
            colour.powf(1.0 - feature)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use stochray::math::Color;

    fn flat(v: f32) -> RgbImage {
        RgbImage::new(24, 20, Color::new(v, v, v))
    }

    fn mean(map: &[f64]) -> f64 {
        map.iter().sum::<f64>() / map.len() as f64
    }

    #[test]
    fn identical_images_have_no_error() {
        let mut image = flat(0.3);
        *image.pixel_mut(5, 7) = Color::new(1.0, 0.2, 0.0);
        assert!(flip_map(&image, &image, DEFAULT_PIXELS_PER_DEGREE)
            .iter()
            .all(|&e| e == 0.0));
    }

    #[test]
    fn black_against_white_gives_the_analytic_error() {
        // Flat images have no features, so ΔE = ΔE_c. White is L* = 100,
        // black L* = 0, both without chroma: HyAB = 100, 100^0.7 = 25.119.
        // c_max from CIELAB green (87.735, −86.183, 83.179) and blue
        // (32.297, 79.188, −107.860) after the Hunt scaling (a, b × L/100):
        // |87.735 − 32.297| + |(−75.612, 72.977) − (25.575, −34.836)| =
        // 55.438 + 147.860 = 203.297, and c_max = 203.297^0.7 = 41.275.
        // Above the knee p_c·c_max = 16.510:
        // 0.95 + (25.119 − 16.510)/(41.275 − 16.510)·0.05 = 0.96738.
        let e = mean(&flip_map(&flat(1.0), &flat(0.0), DEFAULT_PIXELS_PER_DEGREE));
        assert!((e - 0.967_38).abs() < 1e-4, "{e}");
        // A small grey step stays below the knee, where the error is linear
        // in HyAB^0.7: two steps of lightness compare as (ΔL₁/ΔL₂)^0.7.
        let small = mean(&flip_map(&flat(0.50), &flat(0.48), 67.0));
        let smaller = mean(&flip_map(&flat(0.50), &flat(0.49), 67.0));
        assert!(small < P_T && smaller < small, "{small} {smaller}");
    }

    #[test]
    fn noise_scores_higher_the_stronger_it_is() {
        let reference = flat(0.5);
        let noisy = |amplitude: f32| {
            let mut image = reference.clone();
            for (i, p) in image.pixels.iter_mut().enumerate() {
                // A fixed ±amplitude pattern (no randomness needed).
                let sign = if (i * 7919) % 13 < 6 { 1.0 } else { -1.0 };
                *p += Color::new(1.0, 1.0, 1.0) * (sign * amplitude);
            }
            image
        };
        let errors: Vec<f64> = [0.01, 0.05, 0.2]
            .iter()
            .map(|&a| mean(&flip_map(&noisy(a), &reference, 67.0)))
            .collect();
        assert!(errors[0] < errors[1] && errors[1] < errors[2], "{errors:?}");
        // A single bright speck: errors stay in [0, 1] and peak at the speck.
        let mut speck = reference.clone();
        *speck.pixel_mut(12, 10) = Color::new(0.9, 0.9, 0.9);
        let map = flip_map(&speck, &reference, 67.0);
        let peak = map.iter().cloned().fold(0.0, f64::max);
        assert!(peak <= 1.0 && map[10 * 24 + 12] == peak, "{peak}");
    }

    #[test]
    fn the_feature_kernels_are_normalised() {
        let (g, d1, d2) = feature_kernels(2.747);
        assert!((g.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let pos = |k: &[f64]| k.iter().filter(|v| **v > 0.0).sum::<f64>();
        let neg = |k: &[f64]| k.iter().filter(|v| **v < 0.0).sum::<f64>();
        assert!((pos(&d1) - 1.0).abs() < 1e-12 && (neg(&d1) + 1.0).abs() < 1e-12);
        assert!((pos(&d2) - 1.0).abs() < 1e-12 && (neg(&d2) + 1.0).abs() < 1e-12);
        // A linear ramp has constant edge strength and no point response
        // away from the borders: the derivative kernel measures the slope.
        let (w, h) = (40, 3);
        let ramp: Vec<f64> = (0..w * h).map(|i| (i % w) as f64 * 0.01).collect();
        let (edges, points) = features(&ramp, w, h, 67.0);
        let centre = w + w / 2;
        assert!(edges[centre] > 0.0 && points[centre].abs() < 1e-12);
        let r = (d1.len() / 2) as isize;
        let slope_response: f64 = (-r..=r).zip(&d1).map(|(i, k)| k * (i as f64 * 0.01)).sum();
        assert!((edges[centre] - slope_response.abs()).abs() < 1e-12);
    }
}
