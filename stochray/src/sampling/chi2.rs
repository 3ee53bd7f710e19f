//! Chi-square goodness-of-fit tests for samplers: does a warp really produce the
//! density it claims? In the spirit of Nori's `warptest` (Jakob): draw many
//! samples, histogram them, integrate the claimed density numerically over every
//! histogram cell, pool cells with too few expected samples, and compare with
//! Pearson's statistic. Public (not test-only) so every module's tests — lights,
//! shading, cameras — can check their own samplers.
//!
//! The tests are deterministic (hashed inputs from a fixed seed), so a test either
//! always passes or always fails; the significance level is still corrected for
//! the number of tests in a suite (Šidák) so that a suite of k correct samplers
//! passes with probability 1 − α over the choice of seeds.

use std::fmt;

use super::rng::{hash3_64, unit_pair};
use super::warp::Frame;
use crate::math::{Vec2, Vec3};

/// The outcome of Pearson's chi-square test on binned counts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chi2Outcome {
    pub statistic: f64,
    pub degrees_of_freedom: u32,
    /// Probability of a statistic at least this large if the claimed density is right.
    pub p_value: f64,
    /// Cells merged into pooled cells because their expected counts were small.
    pub pooled_cells: u32,
    /// Samples that landed in cells whose expected count is (numerically) zero:
    /// any such sample refutes the claimed density outright.
    pub hits_where_none_expected: f64,
}

/// Expected counts below this make the chi-square approximation unreliable
/// (the usual rule of thumb; Nori uses the same).
pub const DEFAULT_MIN_EXPECTED: f64 = 5.0;

/// Below this an expected count counts as zero (numerical integration noise).
const ZERO_EXPECTED: f64 = 1e-8;

/// Pearson's statistic after pooling: cells are taken in increasing order of
/// expected count, and cells expected to receive fewer than `min_expected`
/// samples are merged until the pool is expected to receive at least that many.
/// Degrees of freedom = cells after pooling − 1 (the total is fixed).
pub fn pooled_chi2(observed: &[f64], expected: &[f64], min_expected: f64) -> Chi2Outcome {
    assert_eq!(
        observed.len(),
        expected.len(),
        "one expected count per cell"
    );
    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));

    let mut statistic = 0.0;
    let mut cells = 0u32;
    let mut pooled_cells = 0u32;
    let mut hits_where_none_expected = 0.0;
    let (mut pool_observed, mut pool_expected) = (0.0f64, 0.0f64);
    for &i in &order {
        let (o, e) = (observed[i], expected[i]);
        if e < ZERO_EXPECTED {
            hits_where_none_expected += o;
            continue;
        }
        if e < min_expected || (pool_expected > 0.0 && pool_expected < min_expected) {
            pool_observed += o;
            pool_expected += e;
            pooled_cells += 1;
            continue;
        }
        statistic += (o - e) * (o - e) / e;
        cells += 1;
    }
    if pool_expected > 0.0 {
        statistic += (pool_observed - pool_expected).powi(2) / pool_expected;
        cells += 1;
    }
    let degrees_of_freedom = cells.saturating_sub(1);
    let p_value = if degrees_of_freedom == 0 {
        1.0
    } else {
        chi2_survival(statistic, f64::from(degrees_of_freedom))
    };
    Chi2Outcome {
        statistic,
        degrees_of_freedom,
        p_value,
        pooled_cells,
        hits_where_none_expected,
    }
}

/// The per-test significance level that keeps the chance of any false rejection
/// among `tests` independent tests at `alpha` (Šidák): 1 − (1 − α)^(1/k).
pub fn sidak_significance(alpha: f64, tests: u32) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / f64::from(tests.max(1)))
}

/// P[χ²_dof ≥ statistic] = Q(dof/2, statistic/2).
pub fn chi2_survival(statistic: f64, degrees_of_freedom: f64) -> f64 {
    regularized_gamma_q(0.5 * degrees_of_freedom, 0.5 * statistic)
}

/// ln Γ(x) for x > 0: shift x up to ≥ 10 with Γ(x) = Γ(x+1)/x, then Stirling's
/// series ln Γ(x) ≈ (x − ½) ln x − x + ½ ln 2π + Σ B₂ₖ / (2k(2k−1) x^(2k−1)),
/// whose first omitted term at x = 10 is below 1e-14.
pub fn ln_gamma(x: f64) -> f64 {
    assert!(x > 0.0, "ln_gamma needs x > 0, got {x}");
    let mut x = x;
    let mut shift = 0.0;
    while x < 10.0 {
        shift -= x.ln();
        x += 1.0;
    }
    let inv = 1.0 / x;
    let inv2 = inv * inv;
    // Bernoulli numbers B₂ = 1/6, B₄ = −1/30, B₆ = 1/42, B₈ = −1/30, B₁₀ = 5/66.
    let series = inv
        * (1.0 / 12.0
            - inv2 * (1.0 / 360.0 - inv2 * (1.0 / 1260.0 - inv2 * (1.0 / 1680.0 - inv2 / 1188.0))));
    shift + (x - 0.5) * x.ln() - x + 0.5 * std::f64::consts::TAU.ln() + series
}

/// The regularized lower incomplete gamma function P(a, x) = γ(a, x) / Γ(a).
pub fn regularized_gamma_p(a: f64, x: f64) -> f64 {
    1.0 - regularized_gamma_q(a, x)
}

/// The regularized upper incomplete gamma function Q(a, x) = Γ(a, x) / Γ(a).
///
/// For x < a + 1 by the power series γ(a,x) = e^(−x) x^a Σₙ xⁿ / (a(a+1)…(a+n)),
/// which converges fast there; otherwise by Legendre's continued fraction
/// Γ(a,x) = e^(−x) x^a / (x + 1 − a − 1·(1−a) / (x + 3 − a − 2·(2−a) / …))
/// (Abramowitz & Stegun 6.5.31), evaluated with Lentz's method. Returning Q
/// directly from the continued fraction keeps tiny p-values accurate.
pub fn regularized_gamma_q(a: f64, x: f64) -> f64 {
    assert!(a > 0.0, "regularized_gamma_q needs a > 0, got {a}");
    if x <= 0.0 {
        return 1.0;
    }
    if x.is_infinite() {
        return 0.0;
    }
    let log_prefactor = -x + a * x.ln() - ln_gamma(a);
    const EPS: f64 = 1e-15;
    const MAX_TERMS: u32 = 100_000;
    if x < a + 1.0 {
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut denominator = a;
        for _ in 0..MAX_TERMS {
            denominator += 1.0;
            term *= x / denominator;
            sum += term;
            if term.abs() < sum.abs() * EPS {
                break;
            }
        }
        (1.0 - sum * log_prefactor.exp()).clamp(0.0, 1.0)
    } else {
        const TINY: f64 = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut fraction = d;
        for i in 1..MAX_TERMS {
            let i = f64::from(i);
            let an = -i * (i - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let delta = d * c;
            fraction *= delta;
            if (delta - 1.0).abs() < EPS {
                break;
            }
        }
        (fraction * log_prefactor.exp()).clamp(0.0, 1.0)
    }
}

/// Composite 3-point Gauss–Legendre rule on [lo, hi] with `steps` panels: exact
/// for polynomials of degree 5 per panel, and it never evaluates the endpoints,
/// so densities that jump on a cell boundary (a cone's rim, a disk's edge when
/// aligned) are integrated without picking a side.
fn gauss_legendre_nodes(lo: f64, hi: f64, steps: u32) -> impl Iterator<Item = (f64, f64)> {
    // Nodes 0, ±√(3/5) with weights 8/9, 5/9 on [−1, 1].
    let offset = (0.6f64).sqrt();
    let rule = [(-offset, 5.0 / 9.0), (0.0, 8.0 / 9.0), (offset, 5.0 / 9.0)];
    let steps = steps.max(1);
    let width = (hi - lo) / f64::from(steps);
    (0..steps).flat_map(move |s| {
        let centre = lo + (f64::from(s) + 0.5) * width;
        rule.into_iter()
            .map(move |(x, w)| (centre + 0.5 * width * x, 0.5 * width * w))
    })
}

/// ∫∫ f over [x0,x1]×[y0,y1] with the composite Gauss–Legendre rule on both axes.
fn integrate_2d(x: (f64, f64), y: (f64, f64), steps: u32, f: &impl Fn(f64, f64) -> f64) -> f64 {
    let mut total = 0.0;
    for (xi, wx) in gauss_legendre_nodes(x.0, x.1, steps) {
        for (yi, wy) in gauss_legendre_nodes(y.0, y.1, steps) {
            total += wx * wy * f(xi, yi);
        }
    }
    total
}

/// Everything a failed test should show: the statistic, the corrected level,
/// and the cells that contributed most.
#[derive(Clone, Debug)]
pub struct Chi2Report {
    pub outcome: Chi2Outcome,
    /// The per-test level the p-value is compared with (after the Šidák correction).
    pub significance: f64,
    pub samples: u32,
    /// Samples that were NaN, not unit length (directions) or outside the domain.
    pub invalid_samples: u32,
    /// ∫ pdf over the whole domain, numerically; should be 1.
    pub pdf_integral: f64,
    /// The few cells with the largest (O − E)²/E: (description, observed, expected).
    pub worst_cells: Vec<(String, f64, f64)>,
}

/// How far the numerical integral of a density over its domain may be from 1.
/// Generous, because a density that jumps inside a cell (e.g. a disk's edge
/// crossing a square cell) integrates to only a few digits.
pub const PDF_INTEGRAL_TOLERANCE: f64 = 0.01;

impl Chi2Report {
    /// True when nothing refutes the claimed density.
    pub fn passed(&self) -> bool {
        self.invalid_samples == 0
            && self.outcome.hits_where_none_expected == 0.0
            && (self.pdf_integral - 1.0).abs() <= PDF_INTEGRAL_TOLERANCE
            && self.outcome.p_value > self.significance
    }

    /// Tests the tallied counts (pooling cells below `min_expected`) at the
    /// per-test level `significance`.
    fn from_tally(
        tally: &Tally,
        significance: f64,
        min_expected: f64,
        describe: impl Fn(usize) -> String,
    ) -> Chi2Report {
        let (observed, expected) = (&tally.observed, &tally.expected);
        let contribution = |i: usize| {
            let e = expected[i].max(ZERO_EXPECTED);
            (observed[i] - expected[i]).powi(2) / e
        };
        let mut order: Vec<usize> = (0..observed.len()).collect();
        order.sort_by(|&a, &b| contribution(b).total_cmp(&contribution(a)));
        let worst_cells = order
            .into_iter()
            .take(5)
            .map(|i| (describe(i), observed[i], expected[i]))
            .collect();
        Chi2Report {
            outcome: pooled_chi2(observed, expected, min_expected),
            significance,
            samples: tally.samples,
            invalid_samples: tally.invalid_samples,
            pdf_integral: expected.iter().sum::<f64>() / f64::from(tally.samples.max(1)),
            worst_cells,
        }
    }
}

/// Counts per cell, the expected counts, and the samples that fit no cell.
struct Tally {
    observed: Vec<f64>,
    expected: Vec<f64>,
    samples: u32,
    invalid_samples: u32,
}

impl fmt::Display for Chi2Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let o = &self.outcome;
        write!(
            f,
            "chi² = {:.1} with {} dof, p = {:.3e} (level {:.3e}); {} samples, {} invalid, \
             {} in zero-density cells, {} cells pooled, ∫pdf = {:.5}; worst cells:",
            o.statistic,
            o.degrees_of_freedom,
            o.p_value,
            self.significance,
            self.samples,
            self.invalid_samples,
            o.hits_where_none_expected,
            o.pooled_cells,
            self.pdf_integral,
        )?;
        for (cell, observed, expected) in &self.worst_cells {
            write!(f, " [{cell}: observed {observed}, expected {expected:.1}]")?;
        }
        Ok(())
    }
}

/// Uniform inputs for the sampler under test: independent (not stratified, which
/// would make the counts too even and the test too lenient), hashed from the seed.
#[inline]
fn test_input(seed: u32, index: u32) -> Vec2 {
    let (x, y) = unit_pair(hash3_64(seed, index, 0x00c4_1250));
    Vec2::new(x, y)
}

/// A chi-square test of a direction sampler against its density per solid angle.
///
/// Cells are equal-area: uniform in cos θ over [`cos_theta_min`, 1] and in φ,
/// measured in `frame` (θ from `frame.n`). Directions with cos θ below
/// `cos_theta_min` fall in `phi_bins` "tail" cells (split by φ only), so a sharp
/// lobe can be binned finely about its axis while the rest of the sphere is
/// still checked. Put discontinuities of the density (a cone's rim, a surface
/// plane) on cell boundaries: cos θ = `cos_theta_min` or a multiple of the bin
/// width.
///
/// [`cos_theta_min`]: SphereChi2::cos_theta_min
#[derive(Clone, Copy, Debug)]
pub struct SphereChi2 {
    pub frame: Frame,
    /// Must be below 1; −1 bins the whole sphere uniformly.
    pub cos_theta_min: f32,
    pub cos_theta_bins: u32,
    pub phi_bins: u32,
    pub samples: u32,
    pub seed: u32,
    /// Family-wise significance level α.
    pub significance: f64,
    /// How many chi-square tests the suite runs (k of the Šidák correction).
    pub tests_in_suite: u32,
    pub min_expected: f64,
    /// Gauss–Legendre panels per cell and axis.
    pub integration_steps: u32,
}

impl Default for SphereChi2 {
    fn default() -> SphereChi2 {
        SphereChi2 {
            frame: Frame::from_axis(Vec3::Z),
            cos_theta_min: -1.0,
            cos_theta_bins: 20,
            phi_bins: 40,
            samples: 1_000_000,
            seed: 0,
            significance: 0.01,
            tests_in_suite: 1,
            min_expected: DEFAULT_MIN_EXPECTED,
            integration_steps: 4,
        }
    }
}

impl SphereChi2 {
    /// Runs `sample` on `samples` uniform inputs and tests the directions
    /// against `pdf` (per unit solid angle, world space).
    pub fn run(
        &self,
        mut sample: impl FnMut(Vec2) -> Vec3,
        pdf: impl Fn(Vec3) -> f32,
    ) -> Chi2Report {
        assert!(self.cos_theta_min < 1.0 && self.cos_theta_bins > 0 && self.phi_bins > 0);
        let cos_min = f64::from(self.cos_theta_min.max(-1.0));
        let (cos_bins, phi_bins) = (self.cos_theta_bins as usize, self.phi_bins as usize);
        let tau = std::f64::consts::TAU;
        // Cell layout: cos_bins × phi_bins cap cells, then phi_bins tail cells.
        let cap_cells = cos_bins * phi_bins;
        let mut observed = vec![0.0f64; cap_cells + phi_bins];
        let mut invalid = 0u32;
        for i in 0..self.samples {
            let d = sample(test_input(self.seed, i));
            let length = d.length();
            if !d.is_finite() || (length - 1.0).abs() > 1e-3 {
                invalid += 1;
                continue;
            }
            let local = self.frame.to_local(d) * (1.0 / length);
            let cos_theta = f64::from(local.z).clamp(-1.0, 1.0);
            let mut phi = f64::from(local.y).atan2(f64::from(local.x));
            if phi < 0.0 {
                phi += tau;
            }
            let phi_bin = ((phi / tau * phi_bins as f64) as usize).min(phi_bins - 1);
            let cell = if cos_theta < cos_min {
                cap_cells + phi_bin
            } else {
                let t = (cos_theta - cos_min) / (1.0 - cos_min);
                let cos_bin = ((t * cos_bins as f64) as usize).min(cos_bins - 1);
                cos_bin * phi_bins + phi_bin
            };
            observed[cell] += 1.0;
        }

        let frame = self.frame;
        let density = |cos_theta: f64, phi: f64| {
            let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
            let local = Vec3::new(
                (sin_theta * phi.cos()) as f32,
                (sin_theta * phi.sin()) as f32,
                cos_theta as f32,
            );
            f64::from(pdf(frame.to_world(local)))
        };
        let cos_width = (1.0 - cos_min) / cos_bins as f64;
        let phi_width = tau / phi_bins as f64;
        let cos_range = |cell: usize| {
            if cell < cap_cells {
                let c = cos_min + (cell / phi_bins) as f64 * cos_width;
                (c, c + cos_width)
            } else {
                (-1.0, cos_min)
            }
        };
        let phi_range = |cell: usize| {
            let p = (cell % phi_bins) as f64 * phi_width;
            (p, p + phi_width)
        };
        let scale = f64::from(self.samples);
        let expected: Vec<f64> = (0..observed.len())
            .map(|cell| {
                // The tail spans a wider range of cos θ: give it as many panels
                // per unit of cos θ as the cap cells get.
                let (c0, c1) = cos_range(cell);
                let steps = if cell < cap_cells {
                    self.integration_steps
                } else {
                    let panels = ((c1 - c0) / cos_width).ceil().max(1.0) as u32;
                    self.integration_steps * panels.min(1024)
                };
                let integral = if c1 > c0 {
                    integrate_cos_phi(
                        (c0, c1),
                        phi_range(cell),
                        steps,
                        self.integration_steps,
                        &density,
                    )
                } else {
                    0.0
                };
                integral * scale
            })
            .collect();

        let describe = |cell: usize| {
            let (c0, c1) = cos_range(cell);
            let (p0, p1) = phi_range(cell);
            format!("cos θ ∈ [{c0:.4}, {c1:.4}), φ ∈ [{p0:.3}, {p1:.3})")
        };
        let tally = Tally {
            observed,
            expected,
            samples: self.samples,
            invalid_samples: invalid,
        };
        Chi2Report::from_tally(
            &tally,
            sidak_significance(self.significance, self.tests_in_suite),
            self.min_expected,
            describe,
        )
    }
}

/// ∫∫ f(cos θ, φ) d(cos θ) dφ, with separate panel counts for the two axes.
fn integrate_cos_phi(
    cos_range: (f64, f64),
    phi_range: (f64, f64),
    cos_steps: u32,
    phi_steps: u32,
    f: &impl Fn(f64, f64) -> f64,
) -> f64 {
    let mut total = 0.0;
    for (c, wc) in gauss_legendre_nodes(cos_range.0, cos_range.1, cos_steps) {
        for (p, wp) in gauss_legendre_nodes(phi_range.0, phi_range.1, phi_steps) {
            total += wc * wp * f(c, p);
        }
    }
    total
}

/// A chi-square test of a sampler of points in the plane against its density
/// per unit area, binned in a `x_bins`×`y_bins` grid over [`min`, `max`], which
/// must contain the whole support (samples outside count as invalid).
///
/// [`min`]: PlanarChi2::min
/// [`max`]: PlanarChi2::max
#[derive(Clone, Copy, Debug)]
pub struct PlanarChi2 {
    pub min: Vec2,
    pub max: Vec2,
    pub x_bins: u32,
    pub y_bins: u32,
    pub samples: u32,
    pub seed: u32,
    pub significance: f64,
    pub tests_in_suite: u32,
    pub min_expected: f64,
    /// Gauss–Legendre panels per cell and axis (densities that jump inside a
    /// cell need many).
    pub integration_steps: u32,
}

impl Default for PlanarChi2 {
    fn default() -> PlanarChi2 {
        PlanarChi2 {
            min: Vec2::new(0.0, 0.0),
            max: Vec2::new(1.0, 1.0),
            x_bins: 32,
            y_bins: 32,
            samples: 1_000_000,
            seed: 0,
            significance: 0.01,
            tests_in_suite: 1,
            min_expected: DEFAULT_MIN_EXPECTED,
            integration_steps: 12,
        }
    }
}

impl PlanarChi2 {
    pub fn run(
        &self,
        mut sample: impl FnMut(Vec2) -> Vec2,
        pdf: impl Fn(Vec2) -> f32,
    ) -> Chi2Report {
        assert!(
            self.max.x > self.min.x
                && self.max.y > self.min.y
                && self.x_bins > 0
                && self.y_bins > 0
        );
        let (nx, ny) = (self.x_bins as usize, self.y_bins as usize);
        let (x0, y0) = (f64::from(self.min.x), f64::from(self.min.y));
        let width = (f64::from(self.max.x) - x0) / nx as f64;
        let height = (f64::from(self.max.y) - y0) / ny as f64;
        let mut observed = vec![0.0f64; nx * ny];
        let mut invalid = 0u32;
        for i in 0..self.samples {
            let p = sample(test_input(self.seed, i));
            let (fx, fy) = (
                (f64::from(p.x) - x0) / width,
                (f64::from(p.y) - y0) / height,
            );
            // Negated comparisons so NaN counts as outside.
            if !(fx >= 0.0 && fy >= 0.0 && fx < nx as f64 && fy < ny as f64) {
                invalid += 1;
                continue;
            }
            observed[fy as usize * nx + fx as usize] += 1.0;
        }
        let scale = f64::from(self.samples);
        let density = |x: f64, y: f64| f64::from(pdf(Vec2::new(x as f32, y as f32)));
        let cell_box = |cell: usize| {
            let (cx, cy) = ((cell % nx) as f64, (cell / nx) as f64);
            (
                (x0 + cx * width, x0 + (cx + 1.0) * width),
                (y0 + cy * height, y0 + (cy + 1.0) * height),
            )
        };
        let expected: Vec<f64> = (0..observed.len())
            .map(|cell| {
                let (xr, yr) = cell_box(cell);
                integrate_2d(xr, yr, self.integration_steps, &density) * scale
            })
            .collect();
        let describe = |cell: usize| {
            let ((a, b), (c, d)) = cell_box(cell);
            format!("x ∈ [{a:.3}, {b:.3}), y ∈ [{c:.3}, {d:.3})")
        };
        let tally = Tally {
            observed,
            expected,
            samples: self.samples,
            invalid_samples: invalid,
        };
        Chi2Report::from_tally(
            &tally,
            sidak_significance(self.significance, self.tests_in_suite),
            self.min_expected,
            describe,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::warp::{phong_lobe_pdf, sample_phong_lobe};

    #[test]
    fn ln_gamma_matches_factorials_and_half_integers() {
        let mut factorial = 1.0f64;
        for n in 1..30u32 {
            // Γ(n) = (n − 1)!
            assert!(
                (ln_gamma(f64::from(n)) - factorial.ln()).abs() < 1e-12 * (1.0 + factorial.ln()),
                "n {n}"
            );
            factorial *= f64::from(n);
        }
        let sqrt_pi = std::f64::consts::PI.sqrt();
        assert!((ln_gamma(0.5) - sqrt_pi.ln()).abs() < 1e-13);
        assert!((ln_gamma(1.5) - (0.5 * sqrt_pi).ln()).abs() < 1e-13);
        // Near 0, Γ(x) = 1/x − γ + (γ²/2 + π²/12) x + O(x²): Γ(0.001) = 999.42377…,
        // whose logarithm is 6.90717888538385 (also what C's lgamma returns).
        assert!((ln_gamma(1e-3) - 6.907_178_885_383_85).abs() < 1e-10);
    }

    #[test]
    fn incomplete_gamma_matches_closed_forms() {
        for x in [0.01f64, 0.5, 1.0, 3.0, 10.0, 40.0] {
            // Q(1, x) = e^−x; Q(2, x) = (1 + x) e^−x; Q(½, x) = erfc(√x) (checked via a ≥ 1 recurrence below).
            assert!((regularized_gamma_q(1.0, x) - (-x).exp()).abs() < 1e-14 + 1e-12 * (-x).exp());
            let q2 = (1.0 + x) * (-x).exp();
            assert!(
                (regularized_gamma_q(2.0, x) - q2).abs() < 1e-14 + 1e-12 * q2,
                "x {x}"
            );
            // Recurrence Q(a+1, x) = Q(a, x) + x^a e^−x / Γ(a+1).
            let a = 3.7;
            let step = (a * x.ln() - x - ln_gamma(a + 1.0)).exp();
            let lhs = regularized_gamma_q(a + 1.0, x);
            let rhs = regularized_gamma_q(a, x) + step;
            assert!((lhs - rhs).abs() < 1e-12, "a {a} x {x}: {lhs} vs {rhs}");
            assert!((regularized_gamma_p(2.0, x) + q2 - 1.0).abs() < 1e-13);
        }
        assert_eq!(regularized_gamma_q(3.0, 0.0), 1.0);
        assert_eq!(regularized_gamma_q(3.0, f64::INFINITY), 0.0);
    }

    #[test]
    fn chi2_survival_matches_tabulated_quantiles() {
        // Upper quantiles of the chi-square distribution from standard tables
        // (e.g. NIST/SEMATECH e-Handbook, table 1.3.6.7.4).
        for (dof, quantile, p) in [
            (1.0, 3.841, 0.05),
            (1.0, 6.635, 0.01),
            (10.0, 18.307, 0.05),
            (10.0, 23.209, 0.01),
            (50.0, 67.505, 0.05),
            (100.0, 135.807, 0.01),
        ] {
            let q = chi2_survival(quantile, dof);
            assert!((q - p).abs() < 2e-4, "dof {dof}: {q} vs {p}");
        }
        // Large dof: the statistic is ≈ normal with mean k, variance 2k, so
        // k + 2.326·√(2k) is close to the 1% point (Wilson–Hilferty is closer).
        let k = 1000.0f64;
        let wilson_hilferty =
            k * (1.0 - 2.0 / (9.0 * k) + 2.326_348 * (2.0 / (9.0 * k)).sqrt()).powi(3);
        assert!((chi2_survival(wilson_hilferty, k) - 0.01).abs() < 5e-4);
    }

    #[test]
    fn pooling_merges_small_cells_and_flags_impossible_hits() {
        let observed = [10.0, 0.0, 1.0, 2.0, 987.0];
        let expected = [10.0, 0.0, 1.0, 2.0, 987.0];
        let outcome = pooled_chi2(&observed, &expected, 5.0);
        assert_eq!(outcome.statistic, 0.0);
        // Cells: {1.0, 2.0} pooled with 10.0 (pool reaches 13 ≥ 5) → one, plus 987 → 2 cells, 1 dof.
        assert_eq!(outcome.degrees_of_freedom, 1);
        assert_eq!(outcome.pooled_cells, 3);
        assert_eq!(outcome.hits_where_none_expected, 0.0);
        let outcome = pooled_chi2(&[3.0, 997.0], &[0.0, 1000.0], 5.0);
        assert_eq!(outcome.hits_where_none_expected, 3.0);
        // By hand: (60 − 50)²/50 + (40 − 50)²/50 = 4 with 1 dof, and
        // P[χ²₁ ≥ 4] = erfc(√2) = 0.0455003.
        let outcome = pooled_chi2(&[60.0, 40.0], &[50.0, 50.0], 5.0);
        assert!((outcome.statistic - 4.0).abs() < 1e-12);
        assert_eq!(outcome.degrees_of_freedom, 1);
        assert!((outcome.p_value - 0.045_500_3).abs() < 1e-6, "{outcome:?}");
    }

    #[test]
    fn gauss_legendre_is_exact_for_quintics() {
        let integral: f64 = gauss_legendre_nodes(-1.0, 2.0, 1)
            .map(|(x, w)| w * (x.powi(5) - 3.0 * x.powi(2)))
            .sum();
        // ∫₋₁² x⁵ − 3x² dx = (64 − 1)/6 − (8 + 1) = 1.5
        assert!((integral - 1.5).abs() < 1e-12, "{integral}");
    }

    #[test]
    fn harness_accepts_a_correct_sampler_and_rejects_wrong_ones() {
        let test = SphereChi2 {
            cos_theta_min: 0.0,
            samples: 200_000,
            ..SphereChi2::default()
        };
        let right = test.run(|u| sample_phong_lobe(u, 5.0), |d| phong_lobe_pdf(d.z, 5.0));
        assert!(right.passed(), "{right}");
        // A slightly wrong exponent, a wrong normalisation, a density rotated
        // off the axis, and a sampler that emits NaN must all be rejected.
        let wrong_shape = test.run(|u| sample_phong_lobe(u, 5.0), |d| phong_lobe_pdf(d.z, 5.5));
        assert!(!wrong_shape.passed(), "{wrong_shape}");
        let wrong_scale = test.run(
            |u| sample_phong_lobe(u, 5.0),
            |d| 1.1 * phong_lobe_pdf(d.z, 5.0),
        );
        assert!(!wrong_scale.passed(), "{wrong_scale}");
        let tilted = test.run(
            |u| sample_phong_lobe(u, 5.0),
            |d| phong_lobe_pdf(0.995 * d.z + 0.0998 * d.x, 5.0),
        );
        assert!(!tilted.passed(), "{tilted}");
        let nan = test.run(
            |u| {
                if u.x < 1e-4 {
                    Vec3::splat(f32::NAN)
                } else {
                    sample_phong_lobe(u, 5.0)
                }
            },
            |d| phong_lobe_pdf(d.z, 5.0),
        );
        assert!(!nan.passed() && nan.invalid_samples > 0, "{nan}");
    }

    #[test]
    fn planar_harness_accepts_the_right_density_and_rejects_a_wrong_one() {
        let test = PlanarChi2 {
            samples: 200_000,
            ..PlanarChi2::default()
        };
        let uniform = test.run(|u| u, |_| 1.0);
        assert!(uniform.passed(), "{uniform}");
        // x = √u has density 2x on [0, 1) (its cdf is x²), not 1.
        let warp = |u: Vec2| Vec2::new(u.x.sqrt(), u.y);
        let right = test.run(warp, |p| 2.0 * p.x);
        assert!(right.passed(), "{right}");
        let wrong = test.run(warp, |_| 1.0);
        assert!(!wrong.passed(), "{wrong}");
        let escaped = test.run(|u| Vec2::new(u.x * 1.01, u.y), |_| 1.0);
        assert!(
            !escaped.passed() && escaped.invalid_samples > 0,
            "{escaped}"
        );
    }
}
