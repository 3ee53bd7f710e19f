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
//! **Rounds and determinism.** With a target error alone, all pixels first get
//! `min_batches` batches; then each round gives every pixel that has not
//! converged one more batch. A pixel's decision to stop depends only on its own
//! batches, never on the clock, the thread count or the other pixels, so the
//! image is the same bytes on any machine.
//!
//! **Budgets.** With `--time` or `--mean-spp` the samples are shared out to
//! lower the whole image's error the most (see [`budgeted_rounds`]): pixels get
//! batches in proportion to the spread of their samples, noisiest first. The
//! budget is checked between slices of a round; every pixel gets its first
//! batch whatever the budget, and a timed render stops at most one slice of
//! batches (a few thousand pixel batches in parallel) after its time. A timed
//! render is inherently not reproducible; a `--mean-spp` one is (the sample
//! count, not the clock, ends it, at a whole batch).

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use super::{
    checked_region, render_jobs, thread_pool, Convergence, Film, Progress, Region, RenderConfig,
    RenderHooks, RenderOutput,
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
    /// Samples for the whole region, on average this many per pixel, spent
    /// where they lower the error most (as a time budget spends its time, but
    /// the same bytes on any machine); `None`: unlimited.
    pub mean_spp: Option<u32>,
    /// Samples per pixel at most (rounded down to whole batches). Any number:
    /// the scene's `samples N` only sets the samples' cone footprint (pixel / N).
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

    /// What a converging film records of its target, to resume only to it.
    pub fn text(&self) -> String {
        format!(
            "error {} time {:?} mean-spp {:?} max-spp {} batch {} min-batches {} floor {}",
            self.relative_error,
            self.time_budget,
            self.mean_spp,
            self.max_spp,
            self.batch_size,
            self.min_batches,
            self.luminance_floor
        )
    }

    fn validate(&self, config: &RenderConfig) -> Result<()> {
        let usage = |m: String| Err(Error::Usage(m));
        if !(self.relative_error >= 0.0 && self.relative_error.is_finite()) {
            return usage(format!(
                "target error {} must be a finite number ≥ 0",
                self.relative_error
            ));
        }
        if self.mean_spp == Some(0) {
            return usage("a budget of 0 samples per pixel renders nothing".into());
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
            mean_spp: None,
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
    /// Per pixel of the region (row-major, as the film): the estimated
    /// relative error of its mean when it stopped.
    pub estimated_error: Vec<f32>,
    /// Pixels that met the target error (the others ran out of samples or time).
    pub converged_pixels: u64,
    /// True if the time or sample budget (or a cancel) ended the render;
    /// `render.complete` is false only after a cancel.
    pub out_of_time: bool,
}

/// Renders the configured region (whole frame by default), each pixel until
/// `target` is met; `hooks.progress` sees the pixels finished so far,
/// `hooks.cancel` stops the render as the time budget does, and
/// `hooks.checkpoint` receives the film (with its [`Convergence`]) between
/// slices of batches.
pub fn render_converged(
    scene: &Scene,
    config: &RenderConfig,
    target: &ConvergeTarget,
    hooks: &RenderHooks,
) -> Result<ConvergedOutput> {
    render_converged_from(scene, config, target, None, hooks)
}

/// [`render_converged`], continuing from `start`: the film of an interrupted
/// converging render of the same scene, region and target. With a target
/// error or a sample budget the result is, bit for bit, what the render would
/// have made without the interruption; a time budget goes on for the time it
/// had left.
pub fn render_converged_from(
    scene: &Scene,
    config: &RenderConfig,
    target: &ConvergeTarget,
    start: Option<Film>,
    hooks: &RenderHooks,
) -> Result<ConvergedOutput> {
    let region = checked_region(scene, config)?;
    target.validate(config)?;
    let start = match start {
        None => None,
        Some(film) => {
            let refuse = |why: &str| {
                Err(Error::Usage(format!(
                    "the film cannot resume this converging render: {why}"
                )))
            };
            let Some(convergence) = &film.convergence else {
                return refuse("it is no converging render's film");
            };
            if convergence.target != target.text() {
                return refuse(&format!(
                    "it converged to {}, this render to {}",
                    convergence.target,
                    target.text()
                ));
            }
            if film.area != region || film.filter != config.filter {
                return refuse("its crop or filter differ");
            }
            if film.has_aovs() != config.aovs {
                return refuse("it differs from this render in keeping AOVs (--aov)");
            }
            let n = film.pixels.len();
            if convergence.batch_sums.len() != n
                || !(convergence.round.is_empty() || convergence.round.len() == n)
            {
                return refuse("its batch statistics do not match its pixels");
            }
            Some(film)
        }
    };
    Ok(thread_pool(config.threads)?
        .install(|| converge(scene, config, region, target, start, hooks)))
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

    /// The mean of the batch means and their sample variance (two batches or more).
    fn mean_and_variance(&self) -> (f64, f64) {
        let k = f64::from(self.batches);
        let mean = self.sum / k;
        let variance = ((self.sum_of_squares - k * mean * mean) / (k - 1.0)).max(0.0);
        (mean, variance)
    }

    /// The relative standard deviation of one sample, from the spread of the
    /// batch means (each of `batch` samples): √(B · Var(batch mean) / (mean² +
    /// [`BUDGET_EPSILON`])); 0 with fewer than two batches.
    fn sample_spread(&self, batch: u32) -> f64 {
        if self.batches < 2 {
            return 0.0;
        }
        let (mean, variance) = self.mean_and_variance();
        (variance * f64::from(batch) / (mean * mean + BUDGET_EPSILON)).sqrt()
    }

    /// The variance of one batch mean relative to max(mean, floor)²; `None`
    /// with fewer than two batches.
    fn relative_variance(&self, floor: f64) -> Option<f64> {
        if self.batches < 2 {
            return None;
        }
        let (mean, variance) = self.mean_and_variance();
        Some(variance / mean.max(floor).powi(2))
    }

    /// Upper 95% confidence bound on the standard error of the mean, relative
    /// to max(mean, floor) (see the module notes). Needs two batches or more.
    fn relative_error_bound(&self, floor: f64) -> f64 {
        let (mean, variance) = self.mean_and_variance();
        let k = f64::from(self.batches);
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

/// What one converging render keeps per pixel and in total.
struct State {
    film: Film,
    means: Vec<BatchMeans>,
    estimated_error: Vec<f32>,
    stats: RayStats,
    converged_pixels: u64,
    /// Per pixel, the batches it is expected to need in all (see
    /// [`expect_batches`]), and Σ of the batches still expected over every
    /// pixel: with [`State::rays_per_batch`], the work left of a render
    /// without a budget.
    expected_batches: Vec<u32>,
    batches_left: f64,
    /// Rays one pixel's batch has cost lately: an average over about the
    /// last round, so it follows the pixels still open (the costly ones
    /// remain when the cheap ones stop).
    rays_per_batch: f64,
    /// A budgeted allocation round's plan (see [`Convergence::round`]).
    round: Vec<[u32; 2]>,
}

impl State {
    /// The film with what resuming from it needs.
    fn film_with_convergence(&self, run: &Run) -> Film {
        let mut film = self.film.clone();
        film.convergence = Some(Convergence {
            target: run.target.text(),
            batch_sums: self
                .means
                .iter()
                .map(|m| [m.sum, m.sum_of_squares])
                .collect(),
            round: self.round.clone(),
            samples_left: run.target.mean_spp.map(|_| run.samples_left),
            seconds_spent: run
                .target
                .time_budget
                .map(|_| run.spent_before + run.start.elapsed().as_secs_f64()),
        });
        film
    }

    /// Adds what `jobs` (at film indices `indices`) made: each batch's own
    /// mean to its pixel's statistics, the samples to the film.
    fn add(&mut self, indices: &[u32], made: &super::JobSums) {
        self.stats.add(&made.stats);
        for (&i, sum) in indices.iter().zip(&made.update.sums) {
            let before = self.left(i);
            self.means[i as usize].add(luminance(sum.mean()));
            self.batches_left += self.left(i) - before;
        }
        self.film.add(&made.update);
    }

    /// The batches pixel `i` is still expected to need.
    fn left(&self, i: u32) -> f64 {
        let expected = self.expected_batches[i as usize].max(1);
        f64::from(expected.saturating_sub(self.means[i as usize].batches))
    }

    /// Sets pixel `i`'s expected batches to `batches`, keeping the sum left.
    fn expect(&mut self, i: u32, batches: u32) {
        let before = self.left(i);
        self.expected_batches[i as usize] = batches;
        self.batches_left += self.left(i) - before;
    }

    /// Folds a slice of `batches` pixel batches that traced `rays` into
    /// [`State::rays_per_batch`], weighted as `share` of a round.
    fn measure_cost(&mut self, rays: u64, batches: usize, share: f64) {
        if batches == 0 {
            return;
        }
        let cost = rays as f64 / batches as f64;
        self.rays_per_batch = if self.rays_per_batch == 0.0 {
            cost
        } else {
            let weight = share.clamp(0.0, 1.0);
            self.rays_per_batch * (1.0 - weight) + cost * weight
        };
    }

    /// The part of a render without a budget that is done: rays traced over
    /// those and the rays its pixels are still expected to need (their
    /// batches left at the recent cost of a batch). Pixels' costs differ by
    /// far (a sky pixel traces one ray, a mirror many), so counting batches
    /// or pixels made the time left far too optimistic.
    fn fraction_done(&self) -> f64 {
        let done = self.stats.total() as f64;
        let left = self.batches_left * self.rays_per_batch;
        if done + left > 0.0 {
            done / (done + left)
        } else {
            0.0
        }
    }
}

fn converge(
    scene: &Scene,
    config: &RenderConfig,
    region: Region,
    target: &ConvergeTarget,
    resume: Option<Film>,
    hooks: &RenderHooks,
) -> ConvergedOutput {
    let start = Instant::now();
    let integrator = Integrator::with_light_samples(scene, config.shadows, config.light_samples);
    let mut film = resume.unwrap_or_else(|| {
        Film::covering(
            scene.settings.width,
            scene.settings.height,
            region,
            config.filter,
        )
        .keeping_aovs(config.aovs)
    });
    let saved = film.convergence.take();
    let pixels = film.pixels.len();
    // A resumed pixel's statistics: its batches (its samples, whole batches)
    // and their sums, bit for bit as they were.
    let means: Vec<BatchMeans> = match &saved {
        Some(c) => film
            .pixels
            .iter()
            .zip(&c.batch_sums)
            .map(|(p, &[sum, sum_of_squares])| BatchMeans {
                batches: p.count / target.batch_size,
                sum,
                sum_of_squares,
            })
            .collect(),
        None => vec![BatchMeans::default(); pixels],
    };
    let spent_before = saved.as_ref().and_then(|c| c.seconds_spent).unwrap_or(0.0);
    let deadline = target
        .time_budget
        .map(|b| start + b.saturating_sub(Duration::from_secs_f64(spent_before)));
    let mut state = State {
        film,
        means,
        estimated_error: vec![0f32; pixels],
        stats: RayStats::default(),
        converged_pixels: 0,
        expected_batches: vec![target.min_batches.min(target.max_spp / target.batch_size); pixels],
        batches_left: 0.0,
        rays_per_batch: 0.0,
        round: saved.as_ref().map_or(Vec::new(), |c| c.round.clone()),
    };
    state.batches_left = (0..pixels as u32).map(|i| state.left(i)).sum();
    let pixels_total = u64::from(region.width()) * u64::from(region.height());
    let floor = f64::from(target.luminance_floor);
    let goal = f64::from(target.relative_error);
    // Pixels still sampling, as indices into the film (of the region).
    let mut active: Vec<u32> = (0..pixels as u32).collect();
    let mut run = Run {
        scene,
        integrator: &integrator,
        config,
        region,
        hooks,
        target,
        deadline,
        samples_left: match saved.as_ref().and_then(|c| c.samples_left) {
            Some(left) => left,
            None => target
                .mean_spp
                .map_or(u64::MAX, |n| u64::from(n) * pixels_total),
        },
        start,
        spent_before,
        last_checkpoint: super::CheckpointClock::new(start),
        sample_budget: target.mean_spp.map(|n| u64::from(n) * pixels_total),
        pixels_total,
        // Every pixel's first batch is rendered whatever the budget says.
        first_job: state.film.pixels.iter().any(|p| p.count == 0),
        shown: std::cell::Cell::new(0),
        stopped: None,
        last_snapshot: Instant::now(),
    };
    if deadline.is_some() || target.mean_spp.is_some() {
        budgeted_rounds(&mut run, &mut state, &mut active, target);
    } else {
        uniform_rounds(&mut run, &mut state, &mut active, target);
    }
    // Whatever is still active stopped at max-spp or the clock (and may have
    // met the target with its last batch): record its error.
    for &i in &active {
        let m = &state.means[i as usize];
        let error = if m.batches >= 2 {
            m.relative_error_bound(floor)
        } else {
            f64::INFINITY
        };
        state.estimated_error[i as usize] = error as f32;
        state.converged_pixels += u64::from(goal > 0.0 && error <= goal);
    }
    (hooks.progress)(Progress {
        pixels_done: pixels_total,
        pixels_total,
        rays_traced: state.stats.total(),
    });
    let cancelled = run.stopped == Some(Stop::Cancelled);
    let film = state.film_with_convergence(&run);
    ConvergedOutput {
        render: RenderOutput {
            image: film.crop_image(&region),
            film,
            stats: state.stats,
            complete: !cancelled,
        },
        estimated_error: state.estimated_error,
        converged_pixels: state.converged_pixels,
        out_of_time: run.stopped.is_some(),
    }
}

/// Why a render ended before it had nothing left to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stop {
    /// The time or the sample budget is spent.
    OutOfBudget,
    Cancelled,
}

/// What rendering batches needs, and whether the clock or a cancel has ended it.
struct Run<'a> {
    scene: &'a Scene,
    integrator: &'a Integrator<'a>,
    config: &'a RenderConfig,
    region: Region,
    hooks: &'a RenderHooks<'a>,
    target: &'a ConvergeTarget,
    deadline: Option<Instant>,
    /// Samples that may still be taken (a `mean_spp` budget), or `u64::MAX`.
    samples_left: u64,
    /// The render's start and its sample budget, for the progress of a budget.
    start: Instant,
    /// Seconds rendered before a resume.
    spent_before: f64,
    last_checkpoint: super::CheckpointClock,
    sample_budget: Option<u64>,
    pixels_total: u64,
    /// The very first slice is rendered whatever the clock says.
    first_job: bool,
    /// The progress last shown, which never goes back.
    shown: std::cell::Cell<u64>,
    stopped: Option<Stop>,
    /// When `hooks.snapshot` was last called.
    last_snapshot: Instant,
}

impl Run<'_> {
    /// Renders `jobs` (film index, samples) slice by slice into `state`,
    /// looking at the clock and the cancel flag before each slice except those
    /// of the first call (every pixel's first batch). False once stopped.
    fn render(&mut self, state: &mut State, jobs: &[(u32, (u32, u32))]) -> bool {
        let mut batch = Vec::with_capacity(SLICE_PIXELS.min(jobs.len()));
        let mut indices = Vec::with_capacity(SLICE_PIXELS.min(jobs.len()));
        for slice in jobs.chunks(SLICE_PIXELS) {
            if !self.first_job {
                if self.hooks.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                    self.stopped = Some(Stop::Cancelled);
                } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
                    self.stopped = Some(Stop::OutOfBudget);
                }
                if self.stopped.is_some() {
                    return false;
                }
            }
            // The whole jobs the sample budget still pays for.
            let mut affordable = slice.len();
            let mut cost = 0u64;
            for (k, &(_, (first, end))) in slice.iter().enumerate() {
                let job = u64::from(end - first);
                if !self.first_job && cost + job > self.samples_left {
                    affordable = k;
                    break;
                }
                cost += job;
            }
            self.samples_left = self.samples_left.saturating_sub(cost);
            batch.clear();
            indices.clear();
            for &(i, samples) in &slice[..affordable] {
                batch.push((state.film.coordinates(i as usize), samples));
                indices.push(i);
            }
            if !batch.is_empty() {
                let made = render_jobs(
                    self.scene,
                    self.integrator,
                    self.config,
                    self.region,
                    &batch,
                );
                let round_share = batch.len() as f64 / jobs.len() as f64;
                state.measure_cost(made.stats.total(), batch.len(), round_share);
                state.add(&indices, &made);
                self.report_budget(state);
                if let Some((sink, interval)) = self.hooks.snapshot {
                    if self.last_snapshot.elapsed() >= interval {
                        sink(&state.film);
                        self.last_snapshot = Instant::now();
                    }
                }
                self.checkpoint(state);
            }
            if affordable < slice.len() {
                self.stopped = Some(Stop::OutOfBudget);
                return false;
            }
        }
        self.first_job = false;
        true
    }

    /// Hands the film to the checkpoint hook when its interval has passed.
    fn checkpoint(&mut self, state: &State) {
        if let Some((write, interval)) = self.hooks.checkpoint {
            if self.last_checkpoint.is_due(interval) {
                let started = Instant::now();
                write(&state.film_with_convergence(self));
                self.last_checkpoint.written(started);
            }
        }
    }

    /// With a budget, progress is the part of it spent (time or samples),
    /// shown as that fraction of the pixels.
    fn report_budget(&self, state: &State) {
        if self.deadline.is_none() && self.sample_budget.is_none() {
            let done = ((state.fraction_done() * self.pixels_total as f64) as u64)
                .min(self.pixels_total)
                .max(self.shown.get());
            self.shown.set(done);
            (self.hooks.progress)(Progress {
                pixels_done: done,
                pixels_total: self.pixels_total,
                rays_traced: state.stats.total(),
            });
            return;
        }
        let by_time = self.deadline.map_or(0.0, |d| {
            let total = d.saturating_duration_since(self.start).as_secs_f64();
            let spent = self.start.elapsed().as_secs_f64();
            if total > 0.0 {
                spent / total
            } else {
                1.0
            }
        });
        let by_samples = self.sample_budget.map_or(0.0, |b| {
            1.0 - self.samples_left.min(b) as f64 / b.max(1) as f64
        });
        let fraction = by_time.max(by_samples).clamp(0.0, 1.0);
        (self.hooks.progress)(Progress {
            pixels_done: (fraction * self.pixels_total as f64) as u64,
            pixels_total: self.pixels_total,
            rays_traced: state.stats.total(),
        });
    }
}

/// Without a time budget: every pixel that has not met the target gets one
/// more batch per round, worst first, until it meets the target or max-spp.
/// A pixel's stopping depends only on its own batches, so the image is the
/// same bytes on any machine.
fn uniform_rounds(
    run: &mut Run,
    state: &mut State,
    active: &mut Vec<u32>,
    target: &ConvergeTarget,
) {
    let batch = target.batch_size;
    let max_batches = target.max_spp / batch;
    let min_batches = target.min_batches.min(max_batches);
    let floor = f64::from(target.luminance_floor);
    let goal = f64::from(target.relative_error);
    let mut jobs = Vec::with_capacity(active.len());
    for round in 0..max_batches {
        if round >= 2 {
            expect_batches(state, active, target);
        }
        if round >= min_batches {
            retire_converged(state, active, goal, floor, min_batches);
            active.sort_by(|&a, &b| {
                state.estimated_error[b as usize]
                    .total_cmp(&state.estimated_error[a as usize])
                    .then(a.cmp(&b))
            });
        }
        if active.is_empty() {
            break;
        }
        // Every active pixel has `round` batches, except after a resume,
        // where those that had their batch of the interrupted round wait.
        let samples = (round * batch, (round + 1) * batch);
        jobs.clear();
        jobs.extend(
            active
                .iter()
                .filter(|&&i| state.means[i as usize].batches == round)
                .map(|&i| (i, samples)),
        );
        if !jobs.is_empty() && !run.render(state, &jobs) {
            break;
        }
    }
}

/// Re-estimates the batches each active pixel will need. Its standard error
/// e (from k batches) falls as 1/√batches, and it stops once e times the
/// confidence factor f is below the goal g, so it needs about k·(e·f/g)² =
/// v·(f/g)² batches, v the variance of one batch mean relative to the
/// pixel's mean — at least `min_batches` and one more than it has, at most
/// `max_batches`. f falls with the batches the bound is taken from (1.80 at
/// 8 batches, 1.27 at 32), so n = v·(f(n − 1)/g)² is solved by a few fixed-
/// point steps from `min_batches` (f taken at `min_batches` alone counted
/// twice the batches a pixel stopping at 32 needs). Without
/// a goal every pixel runs to `max_batches`. The progress this gives counts
/// the samples still to come, so it neither stalls on the first rounds nor
/// jumps when the easy pixels stop.
///
/// v is the larger of the pixel's own and the mean over its 3×3
/// neighbourhood: from two or three batches a pixel's own v is mostly too
/// small (a highlight or a light's edge is rare among few samples, so its
/// variance shows late), which made the time left far too optimistic at
/// first; nine pixels' batches see the rare samples sooner. Only the progress
/// uses this, never a pixel's stopping.
fn expect_batches(state: &mut State, active: &[u32], target: &ConvergeTarget) {
    let max_batches = target.max_spp / target.batch_size;
    let min_batches = target.min_batches.min(max_batches);
    let goal = f64::from(target.relative_error);
    let floor = f64::from(target.luminance_floor);
    let (width, height) = (state.film.width, state.film.height);
    for &i in active {
        let m = state.means[i as usize];
        if m.batches < 2 {
            continue;
        }
        let needed = if goal > 0.0 {
            let (x, y) = (i % width, i / width);
            let (mut sum, mut count) = (0.0, 0u32);
            for ny in y.saturating_sub(1)..(y + 2).min(height) {
                for nx in x.saturating_sub(1)..(x + 2).min(width) {
                    if let Some(v) =
                        state.means[(ny * width + nx) as usize].relative_variance(floor)
                    {
                        sum += v;
                        count += 1;
                    }
                }
            }
            let own = m.relative_variance(floor).unwrap_or(0.0);
            let variance = own.max(sum / f64::from(count.max(1)));
            let fewest = f64::from(min_batches.max(2).min(max_batches.max(1)));
            let mut needed = fewest;
            for _ in 0..4 {
                let factor = sigma_bound_factor((needed as u32).saturating_sub(1));
                needed = (variance * (factor / goal).powi(2))
                    .ceil()
                    .min(f64::from(max_batches))
                    .max(fewest);
            }
            needed as u32
        } else {
            max_batches
        };
        let needed = needed.max(min_batches).max(m.batches + 1).min(max_batches);
        state.expect(i, needed);
    }
}

/// Retires the active pixels with `min_batches` or more whose error bound is
/// at most `goal`, recording every judged pixel's estimate.
fn retire_converged(
    state: &mut State,
    active: &mut Vec<u32>,
    goal: f64,
    floor: f64,
    min_batches: u32,
) {
    active.retain(|&i| {
        let m = &state.means[i as usize];
        if m.batches < min_batches.max(2) {
            return true;
        }
        let error = m.relative_error_bound(floor);
        state.estimated_error[i as usize] = error as f32;
        let done = goal > 0.0 && error <= goal;
        state.converged_pixels += u64::from(done);
        if done {
            let batches = state.means[i as usize].batches;
            state.expect(i, batches);
        }
        !done
    });
}

/// The error a budget minimises is the relative MSE of `stochray diff`,
/// (a − b)² / (b² + ε) with this ε: pixels darker than about 10% of white
/// count by their absolute error. (Measured on the peer scene at a budget of
/// 64 spp, relative MSE 8.9e-6 with this against 1.7e-5 with the 1% floor
/// of `--target-error`, whose weighting oversamples near-black pixels; RMSE
/// and FLIP improve too.)
pub const BUDGET_EPSILON: f64 = 0.01;

/// Batches every pixel gets before a time-budgeted render starts to share
/// the rest out: two, the fewest that give a spread (pooled over the 3×3
/// neighbourhood, see [`budgeted_rounds`]).
pub const PILOT_BATCHES: u32 = 2;

/// Each allocation round of a time-budgeted render aims to add this fraction
/// of the samples taken so far (rounds grow geometrically, so a render of T
/// seconds has about log₁.₅(T / pilot time) of them).
const ROUND_GROWTH: f64 = 0.5;

/// With a time budget: after [`PILOT_BATCHES`] everywhere, the samples go where
/// they lower the image's error the most.
///
/// **Allocation.** The error measured is the sum over pixels of the squared
/// relative error of each mean, Σ s_i² / n_i, with s_i the relative standard
/// deviation of one sample of pixel i (its batch means' spread × √B over
/// max(mean, floor)) and n_i its sample count. For a total of samples fixed
/// (the budget), that sum is smallest when n_i ∝ s_i (Lagrange: ∂/∂n_i of
/// s_i²/n_i + λ n_i = 0), which is what rounds aim at: each round sets a level
/// L so that raising every pixel to min(L·s_i, max-spp) samples would add
/// [`ROUND_GROWTH`] of the samples taken so far, and gives each pixel the whole
/// batches it lacks — largest s_i first, so when the clock runs out mid-round
/// the time has gone where it counts most. (Uniform sampling, n_i = n, is
/// worse by the factor N Σ s_i² / (Σ s_i)², large when the noise is in a
/// fraction of the image: penumbrae, glossy reflections.)
///
/// **Robust spreads.** s_i from a few batches is itself noisy, and a pixel in a
/// penumbra whose first batches agreed by luck would get nothing more. Each
/// pixel therefore uses the largest s of its 3×3 neighbourhood, so that a
/// noisy region's borders keep sampling. A pixel whose whole neighbourhood had
/// no spread at all (a constant background, an evenly lit floor) gets no
/// further samples. Pixels that meet `--target-error` (after
/// `min_batches`) are retired as without a budget.
fn budgeted_rounds(
    run: &mut Run,
    state: &mut State,
    active: &mut Vec<u32>,
    target: &ConvergeTarget,
) {
    let batch = target.batch_size;
    let max_batches = target.max_spp / batch;
    let floor = f64::from(target.luminance_floor);
    let goal = f64::from(target.relative_error);
    let min_batches = target.min_batches.min(max_batches);
    let pilot = PILOT_BATCHES.min(max_batches);
    let area = state.film.area;
    let mut jobs: Vec<(u32, (u32, u32))> = Vec::with_capacity(active.len());
    for round in 0..pilot {
        jobs.clear();
        jobs.extend(
            active
                .iter()
                .filter(|&&i| state.means[i as usize].batches == round)
                .map(|&i| (i, (round * batch, (round + 1) * batch))),
        );
        if !jobs.is_empty() && !run.render(state, &jobs) {
            return;
        }
    }
    // A resumed render first finishes the round it was interrupted in.
    if !state.round.is_empty() {
        let mut planned: Vec<(u32, u32, u32)> = (0..state.round.len() as u32)
            .filter_map(|i| {
                let [want, rank] = state.round[i as usize];
                (rank > 0).then_some((rank, i, want))
            })
            .collect();
        planned.sort_unstable();
        jobs.clear();
        for &(_, i, want) in &planned {
            for k in state.means[i as usize].batches..want {
                jobs.push((i, (k * batch, (k + 1) * batch)));
            }
        }
        if !jobs.is_empty() && !run.render(state, &jobs) {
            return;
        }
    }
    let mut spread = vec![0f64; state.film.pixels.len()];
    let mut pooled = vec![0f64; state.film.pixels.len()];
    let mut order: Vec<(u32, u32)> = Vec::with_capacity(active.len());
    let mut candidates: Vec<(u32, u32, f64)> = Vec::with_capacity(active.len());
    loop {
        retire_converged(state, active, goal, floor, min_batches);
        // Every pixel's spread from its batches so far (retired ones too: a
        // function of the film alone, so a resumed render pools the same).
        for (s, m) in spread.iter_mut().zip(&state.means) {
            *s = m.sample_spread(batch);
        }
        max_filter_3x3(&spread, &mut pooled, area.width() as usize);
        // The pixels that could take more: (film index, batches so far, s).
        candidates.clear();
        candidates.extend(active.iter().filter_map(|&i| {
            let have = state.film.pixels[i as usize].count / batch;
            let s = pooled[i as usize];
            (s > 0.0 && have < max_batches).then_some((i, have, s))
        }));
        let taken: f64 = active
            .iter()
            .map(|&i| f64::from(state.film.pixels[i as usize].count))
            .sum();
        let level = allocation_level(&candidates, batch, max_batches, taken * ROUND_GROWTH);
        order.clear();
        for &(i, have, s) in &candidates {
            let want = (level * s / f64::from(batch))
                .ceil()
                .min(f64::from(max_batches)) as u32;
            if want > have {
                order.push((i, want - have));
            }
        }
        if order.is_empty() {
            return;
        }
        order.sort_by(|a, b| {
            pooled[b.0 as usize]
                .total_cmp(&pooled[a.0 as usize])
                .then(a.0.cmp(&b.0))
        });
        // The round's plan, which a checkpoint keeps.
        state.round.clear();
        state.round.resize(spread.len(), [0, 0]);
        for (rank, &(i, more)) in order.iter().enumerate() {
            let have = state.film.pixels[i as usize].count / batch;
            state.round[i as usize] = [have + more, rank as u32 + 1];
        }
        jobs.clear();
        for &(i, more) in &order {
            let have = state.film.pixels[i as usize].count / batch;
            for k in have..have + more {
                jobs.push((i, (k * batch, (k + 1) * batch)));
            }
        }
        if !run.render(state, &jobs) {
            return;
        }
    }
}

/// The level L at which raising each candidate (film index, batches so far,
/// spread s) to min(L·s, cap) samples adds `wanted` samples (or as many as
/// the caps allow), by bisection.
fn allocation_level(
    candidates: &[(u32, u32, f64)],
    batch: u32,
    max_batches: u32,
    wanted: f64,
) -> f64 {
    let cap = f64::from(max_batches * batch);
    let added = |level: f64| -> f64 {
        candidates
            .iter()
            .map(|&(_, have, s)| {
                let have = f64::from(have * batch);
                (level * s).min(cap).max(have) - have
            })
            .sum()
    };
    let (mut low, mut high) = (0.0f64, 1.0f64);
    while added(high) < wanted && high < 1e30 {
        low = high;
        high *= 4.0;
    }
    // 30 halvings leave the level within 1e-9 of its bracket.
    for _ in 0..30 {
        let mid = 0.5 * (low + high);
        if added(mid) < wanted {
            low = mid;
        } else {
            high = mid;
        }
    }
    high
}

/// `out[i]` = the largest `values` of pixel i's 3×3 neighbourhood, in an
/// image `width` pixels wide (the film's area).
fn max_filter_3x3(values: &[f64], out: &mut [f64], width: usize) {
    let height = values.len() / width.max(1);
    for y in 0..height {
        for x in 0..width {
            let mut m = 0.0f64;
            for ny in y.saturating_sub(1)..(y + 2).min(height) {
                for nx in x.saturating_sub(1)..(x + 2).min(width) {
                    m = m.max(values[ny * width + nx]);
                }
            }
            out[y * width + x] = m;
        }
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
            snapshot: None,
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

    /// The mean of `image`'s red channel over x0 ≤ x < x1, y0 ≤ y < y1.
    fn mean_in(image: &RgbImage, x0: u32, x1: u32, y0: u32, y1: u32) -> f32 {
        let mut sum = 0.0;
        for y in y0..y1 {
            for x in x0..x1 {
                sum += image.pixel(x, y).x;
            }
        }
        sum / ((x1 - x0) * (y1 - y0)) as f32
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
        // Uniform sampling with more samples in all (512 a pixel, against the
        // ~475 spent here) leaves the worst 1% of the pixels far worse off
        // (measured: 0.061 against 0.036): the samples went where they were needed.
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
        let p512 = uniform_p99(512);
        eprintln!("p99: converged {converged_p99:.4}, uniform 512 {p512:.4}");
        assert!(p512 > 1.3 * converged_p99, "{p512} vs {converged_p99}");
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
        let mean_count = |x0, x1, y0, y1| mean_in(&counts, x0, x1, y0, y1);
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
        let stopped = one.render.film.pixel(x, y);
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
        assert_eq!(uniform.film.pixel(x, y), stopped);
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
        // Some time: whole batches, at least one each, and the render ends by
        // the clock or because nothing is left to gain (max-spp or no spread).
        let out = render_converged(
            &scene,
            &sobol(2, 0),
            &timed(Duration::from_millis(100)),
            &no_hooks(),
        )
        .unwrap();
        let counts: Vec<u32> = out.render.film.pixels.iter().map(|p| p.count).collect();
        assert!(counts
            .iter()
            .all(|&c| c >= DEFAULT_BATCH_SIZE && c % DEFAULT_BATCH_SIZE == 0));
        assert!(out.render.complete);
        assert_eq!(out.converged_pixels, 0, "a target of 0 is never met");
    }

    fn budget(mean_spp: u32) -> ConvergeTarget {
        ConvergeTarget {
            relative_error: 0.0,
            mean_spp: Some(mean_spp),
            ..ConvergeTarget::default()
        }
    }

    /// The soft-shadow scene (N = 64) with a budget of `mean_spp`, Sobol.
    fn render_budget(threads: usize, seed: u32, mean_spp: u32) -> ConvergedOutput {
        render_converged(
            &soft_shadow_scene(64),
            &sobol(threads, seed),
            &budget(mean_spp),
            &no_hooks(),
        )
        .unwrap()
    }

    /// Mean over pixels of the squared relative error (in luminance, against
    /// max(reference, 1%)).
    fn relative_mse(image: &RgbImage) -> f64 {
        let errors = relative_errors(image, &reference().image);
        errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64
    }

    #[test]
    fn a_sample_budget_is_spent_exactly_and_the_same_on_any_thread_count() {
        let (one, two) = (render_budget(1, 3, 40), render_budget(2, 3, 40));
        assert_eq!(one.render.film, two.render.film);
        assert!(one.out_of_time, "the budget ended it");
        // Whole batches: the budget is spent to within one batch.
        let total = total_samples(&one.render.film);
        let budgeted = 40 * u64::from(SIDE * SIDE);
        assert!(
            total <= budgeted && total + u64::from(DEFAULT_BATCH_SIZE) > budgeted,
            "{total}"
        );
    }

    /// A penumbra over 4800 pixels: more than one slice of jobs per round,
    /// so a cancel can stop a render in the middle of a round.
    fn wide_scene() -> Scene {
        let text = "screen 80 60\nsamples 8\neyep 0 0 10\nlookp 0 0 0\nup 0 1 0\n\
             fov 30\nlight 1 extended 2.5 4 0 6\nsurface grey diffuse 0.8 0.8 0.8\n\
             plane grey 0 0 0 0 0 1\nsphere grey 0.8 0.8 0 2\n";
        let desc = crate::lang::parse_str(text, "wide.ray", Path::new("")).expect("parses");
        crate::scene::build(&desc).expect("builds").0
    }

    /// `target` rendered straight, and cancelled after `slices` slices of
    /// jobs, its film written to film-file bytes and read back, then resumed.
    fn straight_and_resumed(
        target: &ConvergeTarget,
        slices: usize,
    ) -> (ConvergedOutput, ConvergedOutput) {
        let scene = wide_scene();
        let straight = render_converged(&scene, &sobol(2, 5), target, &no_hooks()).unwrap();
        let cancel = std::sync::atomic::AtomicBool::new(false);
        let seen = std::sync::atomic::AtomicUsize::new(0);
        let progress = |_: Progress| {
            if seen.fetch_add(1, Ordering::SeqCst) + 1 >= slices {
                cancel.store(true, Ordering::SeqCst);
            }
        };
        let hooks = RenderHooks {
            progress: &progress,
            cancel: Some(&cancel),
            checkpoint: None,
            snapshot: None,
        };
        let partial = render_converged(&scene, &sobol(2, 5), target, &hooks).unwrap();
        assert!(!partial.render.complete, "cancelled");
        assert!(total_samples(&partial.render.film) < total_samples(&straight.render.film));
        let info = crate::image_io::PartInfo {
            scene_hash: 1,
            width: 80,
            height: 60,
            samples_per_axis: 8,
            region: Region::full(80, 60),
            sample_range: (0, 64),
            command: Vec::new(),
            seed: Some(5),
            inputs: Vec::new(),
            sampling: Vec::new(),
        };
        let bytes = crate::image_io::film_bytes(&partial.render.film, &info).unwrap();
        let (film, _) = crate::image_io::film_from_bytes(&bytes, "checkpoint").unwrap();
        assert_eq!(film, partial.render.film, "the film file keeps the state");
        let resumed =
            render_converged_from(&scene, &sobol(1, 5), target, Some(film), &no_hooks()).unwrap();
        (straight, resumed)
    }

    #[test]
    fn an_interrupted_target_error_render_resumes_to_the_same_bits() {
        let target = ConvergeTarget::relative(0.05);
        // After the first round and a half, and in the middle of a late round.
        for slices in [3, 19] {
            let (straight, resumed) = straight_and_resumed(&target, slices);
            assert!(resumed.render.complete);
            assert!(
                resumed.render.film == straight.render.film,
                "after {slices}"
            );
            assert_eq!(resumed.estimated_error, straight.estimated_error);
            assert_eq!(resumed.converged_pixels, straight.converged_pixels);
            assert!(straight.converged_pixels > 0);
        }
    }

    #[test]
    fn an_interrupted_sample_budget_resumes_to_the_same_bits() {
        let target = ConvergeTarget {
            relative_error: 0.0,
            mean_spp: Some(40),
            ..ConvergeTarget::default()
        };
        // In the pilot batches, and in an allocation round.
        for slices in [1, 5] {
            let (straight, resumed) = straight_and_resumed(&target, slices);
            assert!(resumed.render.complete);
            assert!(
                resumed.render.film == straight.render.film,
                "after {slices}"
            );
            assert_eq!(
                total_samples(&resumed.render.film),
                total_samples(&straight.render.film)
            );
        }
        // A film resumes only to its own target.
        let scene = wide_scene();
        let (_, resumed) = straight_and_resumed(&target, 1);
        let other = ConvergeTarget {
            mean_spp: Some(41),
            ..target
        };
        let refused = render_converged_from(
            &scene,
            &sobol(1, 5),
            &other,
            Some(resumed.render.film),
            &no_hooks(),
        );
        assert!(refused.is_err());
    }

    #[test]
    fn a_budget_reports_the_part_of_it_spent_as_progress() {
        let seen = std::sync::Mutex::new(Vec::new());
        let report = |p: Progress| seen.lock().unwrap().push((p.pixels_done, p.pixels_total));
        let hooks = RenderHooks {
            progress: &report,
            cancel: None,
            checkpoint: None,
            snapshot: None,
        };
        render_converged(&soft_shadow_scene(64), &sobol(2, 3), &budget(40), &hooks).unwrap();
        let seen = seen.into_inner().unwrap();
        let total = u64::from(SIDE * SIDE);
        assert!(seen.iter().all(|&(_, t)| t == total));
        assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "{seen:?}");
        // Between the first slice and the end, something in between was shown.
        assert!(seen.iter().any(|&(d, _)| d > 0 && d < total), "{seen:?}");
        assert_eq!(seen.last().unwrap().0, total);
    }

    #[test]
    fn a_target_error_shows_progress_from_the_first_batches_on() {
        let seen = std::sync::Mutex::new(Vec::new());
        let report = |p: Progress| seen.lock().unwrap().push((p.pixels_done, p.rays_traced));
        let hooks = RenderHooks {
            progress: &report,
            cancel: None,
            checkpoint: None,
            snapshot: None,
        };
        let target = ConvergeTarget::relative(0.02);
        let out = render_converged(&soft_shadow_scene(64), &sobol(2, 0), &target, &hooks).unwrap();
        let seen = seen.into_inner().unwrap();
        let total = u64::from(SIDE * SIDE);
        assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "{seen:?}");
        assert_eq!(seen.last().unwrap().0, total);
        // Every pixel's first batch is 1/8 of the 8 every pixel gets before
        // it may stop: the first report says so (not 0, not most of it).
        assert!(seen[0].0 > 0 && seen[0].0 <= total / 4, "{seen:?}");
        // The progress follows the work, not the pixels that stopped (which
        // showed 93% after the first eight batches), nor the batches (a
        // pixel's batch costs what its rays cost): when it first shows half
        // done, most of half the render's rays are traced (22% when each
        // pixel counted alike), and when it first shows 90%, most of 90%
        // (50% then).
        let rays = out.render.stats.total() as f64;
        let share_at = |shown: u64| {
            let &(_, traced) = seen.iter().find(|&&(d, _)| d >= shown).unwrap();
            traced as f64 / rays
        };
        let (half, most) = (share_at(total / 2), share_at(total * 9 / 10));
        assert!(half >= 0.4 && most >= 0.8, "50%: {half}, 90%: {most}");
    }

    #[test]
    fn a_sample_budget_beats_uniform_sampling_with_the_same_samples() {
        // 64 samples a pixel on average, placed by the budget, against 64 in
        // every pixel (Sobol, and the default stratified 8×8). The noise of
        // this scene is in the penumbra (about a third of the pixels) and on
        // the sphere's shadowed rim; the lit floor has none. Moving the lit
        // floor's samples there lowers the image's relative MSE by more than
        // the factor 1.5 asserted here (measured: see the eprintln).
        let adaptive = render_budget(2, 5, 64);
        assert_eq!(
            total_samples(&adaptive.render.film),
            64 * u64::from(SIDE * SIDE)
        );
        let uniform_sobol = render(
            &soft_shadow_scene(64),
            &RenderConfig {
                sample_range: Some((0, 64)),
                ..sobol(2, 5)
            },
            &|_| {},
        )
        .unwrap();
        let stratified = RenderConfig {
            threads: 2,
            seed: 5,
            ..RenderConfig::default()
        };
        let uniform_stratified = render(&soft_shadow_scene(8), &stratified, &|_| {}).unwrap();
        let (a, s, t) = (
            relative_mse(&adaptive.render.image),
            relative_mse(&uniform_sobol.image),
            relative_mse(&uniform_stratified.image),
        );
        eprintln!(
            "relative MSE at 64 spp: budget {a:.3e}, uniform Sobol {s:.3e}, stratified {t:.3e}"
        );
        // Measured: 2.1x below uniform Sobol, 1.38x below stratified.
        assert!(
            a * 1.25 < s && a * 1.25 < t,
            "budget {a}, Sobol {s}, stratified {t}"
        );
    }

    #[test]
    fn a_sample_budget_goes_to_the_penumbra() {
        let out = render_budget(2, 0, 64);
        let counts = sample_count_image(&out.render.film, &Region::full(SIDE, SIDE));
        let mean_count = |x0, x1, y0, y1| mean_in(&counts, x0, x1, y0, y1);
        // The regions of the test above: the penumbra left of the sphere, the
        // evenly lit floor right of it (its only spread is cos θ across a pixel).
        let penumbra = mean_count(0, 12, 8, 24);
        let lit = mean_count(26, 32, 0, 32);
        eprintln!("mean samples: penumbra {penumbra}, lit {lit}");
        // More than the uniform share (64) in the penumbra, under half of it on
        // the lit floor (the rest goes to the dark rim of the sphere's shadow).
        assert!(lit < 0.5 * 64.0, "lit {lit}");
        assert!(
            penumbra > 64.0 && penumbra > 4.0 * lit,
            "penumbra {penumbra}, lit {lit}"
        );
    }

    #[test]
    fn impossible_targets_are_usage_errors() {
        let scene = soft_shadow_scene(8);
        let run = |target: ConvergeTarget| {
            render_converged(&scene, &sobol(1, 0), &target, &no_hooks()).err()
        };
        // More samples than the scene's N×N are fine: N sets the footprint only.
        let many = ConvergeTarget {
            max_spp: 256,
            ..ConvergeTarget::relative(0.5)
        };
        assert!(run(many).is_none());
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
