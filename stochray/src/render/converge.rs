//! Sampling until the error target is met (`--target-error`, `--time`,
//! `--max-spp`): each pixel gets samples in batches until the estimated
//! relative error of its mean is below the target, the sample budget is spent,
//! or the wall-clock budget runs out.
//!
//! **Batches.** Batch k of a pixel is its samples `[kB, (k+1)B)`. With the Sobol
//! sampler every such aligned block of B = 2^m indices is a (0,m,2)-net in
//! every 2-D dimension (the index shuffle maps aligned blocks onto aligned
//! blocks, `sampling/sobol.rs`), so each batch is itself a well stratified
//! estimate of the pixel, and the first kB samples are exactly the first kB
//! samples of a uniform render: a pixel that stops at c samples is, bit for
//! bit, that pixel of `render` with samples `0..c`.
//!
//! **Error estimate: batch means.** The k batch means m_j of a pixel's
//! luminance estimate its mean M = Σ m_j / k, and s² = Σ (m_j − M)² / (k − 1)
//! the variance of one batch mean, so s / √k is the standard error of M as if
//! the batches were independent (the batch-means method, e.g. Law & Kelton,
//! *Simulation Modeling and Analysis*, §9.5). Owen-scrambled batches of one
//! sequence are negatively correlated — together they form a larger net, which
//! has lower variance than k independent nets — so s / √k overestimates the
//! error of M and the rule errs on the conservative side (more samples, never
//! fewer). Because s itself comes from only k − 1 degrees of freedom, a pixel
//! stops on an upper confidence bound instead of s: σ ≤ s·√((k−1)/χ²_{k−1}(α))
//! with probability 1 − α (α = 5%, χ² quantile by Wilson & Hilferty 1931), so
//! four lucky batches in a penumbra do not end it at once.
//!
//! **Relative error** is that bound divided by max(M, floor): the floor (1% of
//! white by default, about 2.5 levels of an 8-bit image at gamma 1) makes black
//! and near-black pixels stop once their absolute error is below target × floor,
//! instead of chasing a relative error of a mean that is (almost) zero.
//!
//! **Rounds and determinism.** All pixels first get `min_batches` batches; then
//! each round gives every pixel that has not converged one more batch. A
//! pixel's decision to stop depends only on its own batches, never on the clock,
//! the thread count or the other pixels, so for a target error (without
//! `--time`) the image is the same bytes on any machine. Within a round the
//! pixels are rendered worst first (largest estimated error; ties in scan
//! order): when the wall-clock budget runs out mid-round, the time left has
//! gone to the worst pixels. The budget is checked between slices of a round;
//! every pixel gets its first batch whatever the budget, and a render stops at
//! most one slice of batches after the budget (a slice is a few thousand pixel
//! batches in parallel). A timed render is inherently not reproducible.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use super::{
    checked_region, render_pixels, thread_pool, Film, Progress, Region, RenderConfig, RenderHooks,
    RenderOutput,
};
use crate::error::{Error, Result};
use crate::image_io::RgbImage;
use crate::math::Color;
use crate::scene::Scene;
use crate::shading::{Integrator, RayStats};

/// Samples per pixel at most, unless asked otherwise: 64×64. The error of a
/// mean falls as 1/√spp at worst, so 4096 samples reach a relative error
/// of 1% wherever one sample's relative standard deviation is below 0.64 — every
/// pixel but the noisiest (a penumbra seen through frosted glass, say).
pub const DEFAULT_MAX_SPP: u32 = 4096;
/// Samples per batch: a (0,3,2)-net, one sample in each of 8 elementary
/// intervals of every shape (8×1, 4×2, 2×4, 1×8) in every pair of dimensions.
pub const DEFAULT_BATCH_SIZE: u32 = 8;
/// Batches before a pixel may stop: eight give the variance estimate seven
/// degrees of freedom, so the confidence bound is 1.8 s (with four it would be
/// 2.9 s, and four lucky batches in a penumbra stopped pixels early in tests).
/// Easy pixels thus cost 64 samples.
pub const DEFAULT_MIN_BATCHES: u32 = 8;
/// The luminance below which errors count as relative to this instead of the mean.
pub const DEFAULT_LUMINANCE_FLOOR: f32 = 0.01;

/// Pixels per slice of a round: between slices the clock and the cancel flag
/// are looked at. 16 of `render_pixels`' parallel chunks of 256.
const SLICE_PIXELS: usize = 4096;

/// When to stop sampling a pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvergeTarget {
    /// Stop a pixel once its estimated relative error of the mean (upper 95%
    /// bound, see the module notes) is at most this; 0: never (sample until
    /// `max_spp` or the time budget).
    pub relative_error: f32,
    /// Wall-clock budget for the whole render; `None`: unlimited.
    pub time_budget: Option<Duration>,
    /// Samples per pixel at most (rounded down to whole batches); at most N²
    /// of the scene's `samples N`, whose cone spread (pixel / N) the samples use.
    pub max_spp: u32,
    /// Samples per batch: a power of two, so that batches are Sobol nets.
    pub batch_size: u32,
    /// Batches every pixel gets before its error is judged (≥ 2).
    pub min_batches: u32,
    /// Relative errors are of max(mean luminance, this).
    pub luminance_floor: f32,
}

impl ConvergeTarget {
    /// A target relative error with the defaults for everything else.
    pub fn relative(relative_error: f32) -> ConvergeTarget {
        ConvergeTarget {
            relative_error,
            ..ConvergeTarget::default()
        }
    }

    fn validate(&self, scene: &Scene, config: &RenderConfig) -> Result<()> {
        let usage = |m: String| Err(Error::Usage(m));
        if !(self.relative_error >= 0.0 && self.relative_error.is_finite()) {
            return usage(format!(
                "target error {} must be a finite number ≥ 0",
                self.relative_error
            ));
        }
        if self.relative_error == 0.0 && self.time_budget.is_none() && self.max_spp == 0 {
            return usage(
                "converging needs a target error, a time budget or a sample budget".into(),
            );
        }
        if !self.batch_size.is_power_of_two() {
            return usage(format!(
                "batch size {} must be a power of two",
                self.batch_size
            ));
        }
        if self.max_spp < self.batch_size {
            return usage(format!(
                "max-spp {} is less than one batch of {} samples",
                self.max_spp, self.batch_size
            ));
        }
        let n = scene.settings.samples;
        if u64::from(n) * u64::from(n) < u64::from(self.max_spp) {
            return usage(format!(
                "max-spp {} needs the scene's samples N with N×N ≥ {} (it has {n})",
                self.max_spp, self.max_spp
            ));
        }
        if self.min_batches < 2 {
            return usage("at least two batches are needed to estimate an error".into());
        }
        if !(self.luminance_floor > 0.0 && self.luminance_floor.is_finite()) {
            return usage(format!(
                "luminance floor {} must be positive",
                self.luminance_floor
            ));
        }
        if config.sample_range.is_some() {
            return usage(
                "a converged render chooses its own samples: it cannot take a sample range".into(),
            );
        }
        Ok(())
    }
}

impl Default for ConvergeTarget {
    fn default() -> ConvergeTarget {
        ConvergeTarget {
            relative_error: 0.01,
            time_budget: None,
            max_spp: DEFAULT_MAX_SPP,
            batch_size: DEFAULT_BATCH_SIZE,
            min_batches: DEFAULT_MIN_BATCHES,
            luminance_floor: DEFAULT_LUMINANCE_FLOOR,
        }
    }
}

/// A converged render: the film (each pixel's count is the samples it got)
/// and what the stopping rule saw.
pub struct ConvergedOutput {
    pub render: RenderOutput,
    /// Per pixel of the frame (row-major; 0 outside the region): the
    /// estimated relative error of its mean when it stopped.
    pub estimated_error: Vec<f32>,
    /// Pixels that met the target error (the others ran out of samples or time).
    pub converged_pixels: u64,
    /// True if the time budget (or a cancel) ended the render; `render.complete`
    /// is false only after a cancel.
    pub out_of_time: bool,
}

/// Renders the configured region (whole frame by default), each pixel until
/// `target` is met; `hooks.progress` sees the pixels finished so far,
/// `hooks.cancel` stops the render as the time budget does. Checkpoints are
/// not supported (a Usage error).
pub fn render_converged(
    scene: &Scene,
    config: &RenderConfig,
    target: &ConvergeTarget,
    hooks: &RenderHooks,
) -> Result<ConvergedOutput> {
    let region = checked_region(scene, config)?;
    target.validate(scene, config)?;
    if hooks.checkpoint.is_some() {
        return Err(Error::Usage(
            "a converged render (--target-error/--time) cannot be checkpointed".into(),
        ));
    }
    Ok(thread_pool(config.threads)?.install(|| converge(scene, config, region, target, hooks)))
}

/// The per-pixel sample counts of `region` as an image (R = G = B = count).
pub fn sample_count_image(film: &Film, region: &Region) -> RgbImage {
    let mut pixels = Vec::with_capacity((region.width() * region.height()) as usize);
    for y in region.y0..region.y1 {
        for x in region.x0..region.x1 {
            pixels.push(Color::splat(film.pixel(x, y).count as f32));
        }
    }
    RgbImage {
        width: region.width(),
        height: region.height(),
        pixels,
    }
}

/// Rec. 709 luminance, the quantity whose error is judged.
fn luminance(c: Color) -> f64 {
    0.2126 * f64::from(c.x) + 0.7152 * f64::from(c.y) + 0.0722 * f64::from(c.z)
}

/// The running statistics of one pixel's batch means.
#[derive(Clone, Copy, Debug, Default)]
struct BatchMeans {
    batches: u32,
    sum: f64,
    sum_of_squares: f64,
}

impl BatchMeans {
    fn add(&mut self, batch_mean: f64) {
        self.batches += 1;
        self.sum += batch_mean;
        self.sum_of_squares += batch_mean * batch_mean;
    }

    /// Upper 95% confidence bound on the standard error of the mean, relative
    /// to max(mean, floor) (see the module notes). Needs two batches or more.
    fn relative_error_bound(&self, floor: f64) -> f64 {
        let k = f64::from(self.batches);
        let mean = self.sum / k;
        let variance = ((self.sum_of_squares - k * mean * mean) / (k - 1.0)).max(0.0);
        let standard_error = (variance / k).sqrt() * sigma_bound_factor(self.batches - 1);
        standard_error / mean.max(floor)
    }
}

/// √(ν / χ²_ν(0.05)): with probability 95%, σ ≤ s times this when s² has ν
/// degrees of freedom. χ²_ν(p) by Wilson & Hilferty's cube-root normal
/// approximation, ν (1 − 2/(9ν) + z_p √(2/(9ν)))³, accurate to a few percent
/// from ν = 3 (3.02 here against the exact 2.92 at ν = 3: on the safe side).
fn sigma_bound_factor(degrees_of_freedom: u32) -> f64 {
    /// The standard normal's 5% quantile.
    const Z_05: f64 = -1.644_853_6;
    let nu = f64::from(degrees_of_freedom.max(1));
    let c = 2.0 / (9.0 * nu);
    let cube_root = (1.0 - c + Z_05 * c.sqrt()).max(0.05);
    (1.0 / cube_root.powi(3)).sqrt()
}

fn converge(
    scene: &Scene,
    config: &RenderConfig,
    region: Region,
    target: &ConvergeTarget,
    hooks: &RenderHooks,
) -> ConvergedOutput {
    let start = Instant::now();
    let deadline = target.time_budget.map(|b| start + b);
    let integrator = Integrator::new(scene, config.shadows);
    let batch = target.batch_size;
    let max_batches = target.max_spp / batch;
    let min_batches = target.min_batches.min(max_batches);
    let floor = f64::from(target.luminance_floor);
    let goal = f64::from(target.relative_error);
    let width = scene.settings.width;
    let mut film = Film::new(width, scene.settings.height);
    let mut means = vec![BatchMeans::default(); film.pixels.len()];
    let mut estimated_error = vec![0f32; film.pixels.len()];
    let mut stats = RayStats::default();
    let pixels_total = u64::from(region.width()) * u64::from(region.height());
    let mut pixels_done = 0u64;
    let mut converged_pixels = 0u64;
    let mut out_of_time = false;
    let mut cancelled = false;

    // Pixels still sampling, as indices into the film; all have had the same
    // number of batches at the start of each round.
    let mut active: Vec<u32> = (region.y0..region.y1)
        .flat_map(|y| (region.x0..region.x1).map(move |x| y * width + x))
        .collect();
    let mut coords = Vec::with_capacity(SLICE_PIXELS);
    'rounds: for round in 0..max_batches {
        if round >= min_batches {
            // Retire the pixels that have met the target; worst first for the rest.
            active.retain(|&i| {
                let error = means[i as usize].relative_error_bound(floor);
                estimated_error[i as usize] = error as f32;
                let done = goal > 0.0 && error <= goal;
                converged_pixels += u64::from(done);
                pixels_done += u64::from(done);
                !done
            });
            active.sort_by(|&a, &b| {
                estimated_error[b as usize]
                    .total_cmp(&estimated_error[a as usize])
                    .then(a.cmp(&b))
            });
            (hooks.progress)(Progress {
                pixels_done,
                pixels_total,
                rays_traced: stats.total(),
            });
        }
        if active.is_empty() {
            break;
        }
        let samples = (round * batch, (round + 1) * batch);
        for slice in active.chunks(SLICE_PIXELS) {
            // Every pixel gets its first batch; after that, the clock decides.
            if round > 0 {
                cancelled = hooks.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
                let late = deadline.is_some_and(|d| Instant::now() >= d);
                if cancelled || late {
                    out_of_time = true;
                    break 'rounds;
                }
            }
            coords.clear();
            coords.extend(slice.iter().map(|&i| (i % width, i / width)));
            let (sums, s) = render_pixels(scene, &integrator, config, &coords, samples);
            stats.add(&s);
            for (&i, sum) in slice.iter().zip(sums) {
                means[i as usize].add(luminance(sum.mean()));
                film.pixels[i as usize].merge(&sum);
            }
        }
    }
    // Whatever is still active stopped at max-spp or the clock (and may have
    // met the target with its last batch): record its error.
    for &i in &active {
        let m = &means[i as usize];
        let error = if m.batches >= 2 {
            m.relative_error_bound(floor)
        } else {
            f64::INFINITY
        };
        estimated_error[i as usize] = error as f32;
        converged_pixels += u64::from(goal > 0.0 && error <= goal);
    }
    (hooks.progress)(Progress {
        pixels_done: pixels_total,
        pixels_total,
        rays_traced: stats.total(),
    });
    ConvergedOutput {
        render: RenderOutput {
            image: film.to_image(),
            film,
            stats,
            complete: !cancelled,
        },
        estimated_error,
        converged_pixels,
        out_of_time,
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::render::render;
    use crate::sampling::SamplerKind;

    const SIDE: u32 = 32;

    /// A grey floor seen from above, a sphere over it and an extended light of
    /// radius 2.5 to one side: a wide penumbra left of the sphere, the floor
    /// evenly lit elsewhere (the light does not fall off with distance).
    fn soft_shadow_scene(samples: u32) -> Scene {
        let text = format!(
            "screen {SIDE} {SIDE}\nsamples {samples}\neyep 0 0 10\nlookp 0 0 0\nup 0 1 0\n\
             fov 30\nlight 1 extended 2.5 4 0 6\nsurface grey diffuse 0.8 0.8 0.8\n\
             plane grey 0 0 0 0 0 1\nsphere grey 0.8 0.8 0 2\n"
        );
        let desc = crate::lang::parse_str(&text, "soft.ray", Path::new("")).expect("parses");
        crate::scene::build(&desc).expect("builds").0
    }

    fn sobol(threads: usize, seed: u32) -> RenderConfig {
        RenderConfig {
            threads,
            seed,
            sampler: SamplerKind::Sobol,
            ..RenderConfig::default()
        }
    }

    fn no_hooks() -> RenderHooks<'static> {
        RenderHooks {
            progress: &|_| {},
            cancel: None,
            checkpoint: None,
        }
    }

    fn lum(image: &RgbImage) -> Vec<f64> {
        image.pixels.iter().map(|&c| luminance(c)).collect()
    }

    /// Per pixel, |converged − reference| / max(reference, floor) in luminance.
    fn relative_errors(image: &RgbImage, reference: &RgbImage) -> Vec<f64> {
        let floor = f64::from(DEFAULT_LUMINANCE_FLOOR);
        lum(image)
            .iter()
            .zip(lum(reference))
            .map(|(a, r)| (a - r).abs() / r.max(floor))
            .collect()
    }

    fn quantile(values: &[f64], q: f64) -> f64 {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * q) as usize]
    }

    /// 4096 Sobol samples a pixel, with another seed than the renders judged
    /// against it (so its samples are not theirs).
    fn reference() -> &'static RenderOutput {
        static REFERENCE: std::sync::OnceLock<RenderOutput> = std::sync::OnceLock::new();
        REFERENCE.get_or_init(|| render(&soft_shadow_scene(64), &sobol(2, 99), &|_| {}).unwrap())
    }

    fn total_samples(film: &Film) -> u64 {
        film.pixels.iter().map(|p| u64::from(p.count)).sum()
    }

    #[test]
    fn reaches_the_target_error_with_fewer_samples_than_uniform_sampling() {
        let scene = soft_shadow_scene(64);
        let target = ConvergeTarget::relative(0.02);
        let out = render_converged(&scene, &sobol(2, 0), &target, &no_hooks()).unwrap();
        let errors = relative_errors(&out.render.image, &reference().image);
        // A pixel stops when a 95% upper bound on its standard error is below
        // the target; its error is then within 2σ ≤ 2 × target with about 95%
        // probability (normal errors), so at least 95% of the pixels must be.
        // (The reference's own error, ~0.1% here, is far below that.)
        let within = errors.iter().filter(|&&e| e <= 2.0 * 0.02).count();
        let pixels = (SIDE * SIDE) as usize;
        let total = total_samples(&out.render.film);
        eprintln!(
            "converged: {within}/{pixels} within 0.04, p95 {:.4}, total {total}",
            quantile(&errors, 0.95)
        );
        assert!(within * 100 >= pixels * 95, "{within} of {pixels}");
        // Flat pixels stop at the minimum (64 samples), the penumbra takes
        // hundreds, the dark edge of the sphere's self-shadow (mean near 0) up to
        // the maximum: about 500 a pixel on average. Stated bound: 600 a pixel
        // (a seventh of the 4096 a uniform render at max-spp takes).
        assert!(total <= 600 * pixels as u64, "{total} samples");
        // Uniform sampling with about twice as many samples in all (1024 a pixel)
        // still leaves the worst 1% of the pixels worse off: the samples went
        // where they were needed.
        let uniform_p99 = |spp: u32| {
            let config = RenderConfig {
                sample_range: Some((0, spp)),
                ..sobol(2, 0)
            };
            let uniform = render(&scene, &config, &|_| {}).unwrap();
            assert!(total_samples(&uniform.film) >= spp as u64 * pixels as u64);
            quantile(&relative_errors(&uniform.image, &reference().image), 0.99)
        };
        let converged_p99 = quantile(&errors, 0.99);
        let (p512, p1024) = (uniform_p99(512), uniform_p99(1024));
        eprintln!("p99: converged {converged_p99:.4}, uniform 512 {p512:.4}, 1024 {p1024:.4}");
        assert!(p1024 > converged_p99, "{p1024} vs {converged_p99}");
    }

    #[test]
    fn the_penumbra_gets_more_samples_than_the_lit_floor() {
        let scene = soft_shadow_scene(64);
        let out = render_converged(
            &scene,
            &sobol(2, 0),
            &ConvergeTarget::relative(0.02),
            &no_hooks(),
        )
        .unwrap();
        let counts = sample_count_image(&out.render.film, &Region::full(SIDE, SIDE));
        let mean_count = |x0: u32, x1: u32, y0: u32, y1: u32| {
            let mut sum = 0.0;
            for y in y0..y1 {
                for x in x0..x1 {
                    sum += counts.pixel(x, y).x;
                }
            }
            sum / ((x1 - x0) * (y1 - y0)) as f32
        };
        // The penumbra left of the sphere; the floor right of it, lit by the
        // whole light (its luminance in the reference varies only with cos θ).
        let penumbra = mean_count(0, 12, 8, 24);
        let lit = mean_count(26, 32, 0, 32);
        let reference = &reference().image;
        assert!(reference.pixel(28, 16).x > 0.6 && reference.pixel(6, 16).x < 0.4);
        let least = (DEFAULT_BATCH_SIZE * DEFAULT_MIN_BATCHES) as f32;
        assert!(lit < 1.1 * least, "lit {lit}");
        assert!(penumbra > 3.0 * lit, "penumbra {penumbra}, lit {lit}");
    }

    #[test]
    fn the_same_target_gives_the_same_bits_on_any_thread_count() {
        let scene = soft_shadow_scene(64);
        let target = ConvergeTarget::relative(0.05);
        let one = render_converged(&scene, &sobol(1, 7), &target, &no_hooks()).unwrap();
        let two = render_converged(&scene, &sobol(2, 7), &target, &no_hooks()).unwrap();
        assert_eq!(one.render.film, two.render.film);
        assert_eq!(one.estimated_error, two.estimated_error);
        // And a pixel that stopped at c samples is the uniform render's samples 0..c.
        let most = (0..SIDE * SIDE)
            .max_by_key(|&i| one.render.film.pixels[i as usize].count)
            .unwrap();
        let (x, y) = (most % SIDE, most / SIDE);
        let stopped = *one.render.film.pixel(x, y);
        assert!(stopped.count > DEFAULT_BATCH_SIZE * DEFAULT_MIN_BATCHES);
        let config = RenderConfig {
            region: Some(Region {
                x0: x,
                x1: x + 1,
                y0: y,
                y1: y + 1,
            }),
            sample_range: Some((0, stopped.count)),
            ..sobol(1, 7)
        };
        let uniform = render(&scene, &config, &|_| {}).unwrap();
        assert_eq!(*uniform.film.pixel(x, y), stopped);
    }

    #[test]
    fn a_time_budget_stops_between_whole_batches() {
        let scene = soft_shadow_scene(64);
        let timed = |budget: Duration| ConvergeTarget {
            relative_error: 0.0,
            time_budget: Some(budget),
            ..ConvergeTarget::default()
        };
        // No time at all: every pixel still gets its first batch, and no more.
        let out =
            render_converged(&scene, &sobol(2, 0), &timed(Duration::ZERO), &no_hooks()).unwrap();
        assert!(out.out_of_time);
        assert!(out.render.complete);
        assert!(out
            .render
            .film
            .pixels
            .iter()
            .all(|p| p.count == DEFAULT_BATCH_SIZE));
        // Some time: rounds of one batch each, cut off mid-round, so every count
        // is k or k + 1 batches for one k.
        let out = render_converged(
            &scene,
            &sobol(2, 0),
            &timed(Duration::from_millis(100)),
            &no_hooks(),
        )
        .unwrap();
        let counts: Vec<u32> = out.render.film.pixels.iter().map(|p| p.count).collect();
        let least = *counts.iter().min().unwrap();
        assert!(least >= DEFAULT_BATCH_SIZE && least % DEFAULT_BATCH_SIZE == 0);
        assert!(counts
            .iter()
            .all(|&c| c == least || c == least + DEFAULT_BATCH_SIZE));
        assert!(out.out_of_time || counts.iter().all(|&c| c == DEFAULT_MAX_SPP));
        assert_eq!(out.converged_pixels, 0, "a target of 0 is never met");
    }

    #[test]
    fn impossible_targets_are_usage_errors() {
        let scene = soft_shadow_scene(8);
        let run = |target: ConvergeTarget| {
            render_converged(&scene, &sobol(1, 0), &target, &no_hooks()).err()
        };
        let too_many = ConvergeTarget::relative(0.01); // 4096 > 8×8
        assert!(matches!(run(too_many), Some(Error::Usage(_))));
        let small = |t: ConvergeTarget| ConvergeTarget { max_spp: 64, ..t };
        for bad in [
            ConvergeTarget {
                batch_size: 12,
                ..small(ConvergeTarget::default())
            },
            ConvergeTarget {
                relative_error: f32::NAN,
                ..small(ConvergeTarget::default())
            },
            ConvergeTarget {
                min_batches: 1,
                ..small(ConvergeTarget::default())
            },
        ] {
            assert!(matches!(run(bad), Some(Error::Usage(_))));
        }
        assert!(run(small(ConvergeTarget::default())).is_none());
    }

    #[test]
    fn the_sigma_bound_matches_chi_square_quantiles() {
        // √(ν / χ²_ν(0.05)) from tables of the χ² distribution.
        for (nu, exact) in [
            (3, 2.920),
            (7, 1.797),
            (10, 1.593),
            (30, 1.274),
            (100, 1.136),
        ] {
            let factor = sigma_bound_factor(nu);
            assert!(
                factor >= exact * 0.99 && factor <= exact * 1.05,
                "ν = {nu}: {factor} vs {exact}"
            );
        }
    }

    #[test]
    fn batch_means_give_the_textbook_standard_error() {
        let mut m = BatchMeans::default();
        for v in [1.0, 2.0, 3.0, 4.0] {
            m.add(v);
        }
        // Mean 2.5, s² = 5/3, standard error √(5/12), times the ν = 3 factor.
        let expected = (5.0f64 / 12.0).sqrt() * sigma_bound_factor(3) / 2.5;
        assert!((m.relative_error_bound(0.01) - expected).abs() < 1e-12);
        // Below the floor, errors count against the floor.
        let mut dark = BatchMeans::default();
        for v in [0.001, 0.002, 0.001, 0.002] {
            dark.add(v);
        }
        let bound = dark.relative_error_bound(0.01);
        let absolute = (0.000_001f64 / 3.0 / 4.0).sqrt() * sigma_bound_factor(3);
        assert!((bound - absolute / 0.01).abs() < 1e-9, "{bound}");
    }
}
