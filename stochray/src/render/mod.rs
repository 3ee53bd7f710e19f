//! Rendering: the camera, and the loop that turns a scene into pixels — tiles on
//! every core, each pixel a pure function of (pixel, sample, seed), so the image
//! is the same whatever the thread count or the order tiles finish in.

mod adaptive;
mod aov;
mod camera;
mod converge;
mod film;
mod filter;
mod window;

pub use adaptive::render_adaptive;
pub use aov::{Aov, AovImages};
pub use camera::{rayshade_lens_sample, rayshade_stratum_offset, Camera};
pub use converge::{
    render_converged, render_converged_from, sample_count_image, ConvergeTarget, ConvergedOutput,
    DEFAULT_BATCH_SIZE, DEFAULT_LUMINANCE_FLOOR, DEFAULT_MAX_SPP, DEFAULT_MIN_BATCHES,
};
pub use film::{
    AovSample, AovSum, Convergence, Film, PixelAccumulator, PixelSum, Region, AOV_CHANNELS,
    MAX_SAMPLE_VALUE,
};
pub use filter::{FilterKind, PixelFilter, MAX_FILTER_WIDTH};
pub use window::{stereo_camera, swapped_crop_pairs, window_region, Eye};

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::image_io::RgbImage;
use crate::math::{Color, Vec2, PACKET_LANES};
use crate::sampling::{PatternCache, PixelSampler, SamplerKind};
use crate::scene::Scene;
use crate::shading::{Integrator, RayStats, SampleRef};
use film::{add_aov, AovSample as Aovs, FilmUpdate, SplatTile};

/// Tiles are square, this many pixels a side: small enough to balance two to a
/// hundred threads, large enough that per-tile overhead vanishes.
const TILE_SIZE: u32 = 16;

/// The side of a region's tiles: [`TILE_SIZE`], or half of it for a region of
/// fewer than 256 such tiles (under about 256² pixels), where one costly tile
/// left to the end keeps a thread busy while the others wait: a 96² CSG scene
/// (`csg-goblets` at 8×8 samples) took 1.78 s on two threads with 36 tiles and
/// 1.39 s with 144, for the same CPU time and the same image. It depends on the
/// region alone, never on the thread count; the image never depends on it, and
/// a film resumed from whole tiles of one side is made of whole tiles of the
/// other (8 divides 16, both counted from the region's corner).
fn tile_side(region: Region) -> u32 {
    let tiles =
        region.width().div_ceil(TILE_SIZE) as u64 * region.height().div_ceil(TILE_SIZE) as u64;
    if tiles < 256 {
        TILE_SIZE / 2
    } else {
        TILE_SIZE
    }
}

/// The camera sample dimension of the ray's time (0 is the pixel position, 1
/// the lens; the integrator's own dimensions start after it).
const TIME_DIMENSION: u32 = 2;

/// More worker threads than this is a typo (each thread has its own stack and
/// sample buffers; no machine we know of has more cores). Front ends refuse
/// larger counts.
pub const MAX_THREADS: usize = 1024;

/// How to render, beyond what the scene says.
#[derive(Clone, Debug)]
pub struct RenderConfig {
    /// Worker threads; 0 means one per core, at most [`MAX_THREADS`].
    pub threads: usize,
    pub seed: u32,
    pub sampler: SamplerKind,
    /// Rayshade's `-n`: trace no shadow rays.
    pub shadows: bool,
    /// Render only these pixels (`--crop`); `None`: the whole frame.
    pub region: Option<Region>,
    /// Render only samples `from..to` of each pixel's N×N (`--samples-from/-to`);
    /// `None`: all of them.
    pub sample_range: Option<(u32, u32)>,
    /// How many lights each hit traces shadow rays to (`--light-samples`).
    pub light_samples: crate::light::LightSamples,
    /// How samples are weighted into pixels (`--filter`); the box by default.
    pub filter: PixelFilter,
    /// Keep the AOVs (albedo, normal, depth) in the film beside the colour.
    pub aovs: bool,
}

impl Default for RenderConfig {
    fn default() -> RenderConfig {
        RenderConfig {
            threads: 0,
            seed: 0,
            sampler: SamplerKind::Stratified,
            shadows: true,
            region: None,
            sample_range: None,
            light_samples: crate::light::LightSamples::Automatic,
            filter: PixelFilter::BOX,
            aovs: false,
        }
    }
}

pub struct RenderOutput {
    /// The film of the rendered region (the whole frame without a crop).
    pub film: Film,
    /// The film's values: the rendered region's image.
    pub image: RgbImage,
    pub stats: RayStats,
    /// False if the render was cancelled before every tile was done.
    pub complete: bool,
}

/// How far a render has got, reported after each tile.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub pixels_done: u64,
    pub pixels_total: u64,
    pub rays_traced: u64,
}

/// Bytes a film of `width × height` pixels needs beyond the scene: the film
/// (exact sums and counts, its AOV sums if `aovs`), its image, and the output
/// encoder's copies.
pub fn frame_memory_bytes(width: u32, height: u32, aovs: bool) -> u64 {
    let pixels = u64::from(width) * u64::from(height);
    let mut per_pixel = std::mem::size_of::<PixelSum>() as u64 // the film
        + std::mem::size_of::<i128>() as u64 // its filter weights
        + 2 * std::mem::size_of::<crate::math::Color>() as u64 // its image, the tiles' copies
        + 21 * 4; // an EXR film file's 21 channels while encoding
    if aovs {
        // The sums, their images, and their channels in the file.
        per_pixel += std::mem::size_of::<AovSum>() as u64
            + 3 * std::mem::size_of::<crate::math::Color>() as u64
            + (4 * AOV_CHANNELS as u64 + 7) * 4;
    }
    // Saturating: a size no image may have (2^31 a side) must not wrap to a small need.
    pixels.saturating_mul(per_pixel)
}

/// Receives the film so far, for a checkpoint.
pub type CheckpointFn<'a> = &'a (dyn Fn(&Film) + Sync);

/// When the next checkpoint is due: an interval after the last one was
/// written, and never sooner than four times as long as writing it took, so
/// that checkpoints take at most a fifth of the render however short the
/// interval (`--checkpoint-every 0` wrote without pause: ten times slower).
#[derive(Clone, Copy, Debug)]
pub(crate) struct CheckpointClock {
    last: Instant,
    took: Duration,
}

impl CheckpointClock {
    pub(crate) fn new(start: Instant) -> CheckpointClock {
        CheckpointClock {
            last: start,
            took: Duration::ZERO,
        }
    }

    pub(crate) fn is_due(&self, interval: Duration) -> bool {
        self.last.elapsed() >= interval.max(self.took * 4)
    }

    /// A checkpoint begun at `started` (the copy of the film included) is written.
    pub(crate) fn written(&mut self, started: Instant) {
        self.last = Instant::now();
        self.took = self.last - started;
    }
}

/// Hooks into a running render, all optional.
pub struct RenderHooks<'a> {
    /// Called from worker threads after each tile.
    pub progress: &'a (dyn Fn(Progress) + Sync),
    /// When set (by a signal handler, say), no new tile starts; tiles in
    /// flight finish, and the render returns what it has.
    pub cancel: Option<&'a AtomicBool>,
    /// Called with the film so far (finished tiles only) after a tile, at most
    /// once per interval: for checkpoints.
    pub checkpoint: Option<(CheckpointFn<'a>, Duration)>,
    /// Like `checkpoint`, for a live preview: uniform renders call it after a
    /// tile, converging ones after a slice of pixels, `contrast` after a
    /// round, at most once per interval.
    pub snapshot: Option<(CheckpointFn<'a>, Duration)>,
}

/// Renders the whole image (or the configured crop and sample range).
/// `progress` is called from worker threads after each tile.
pub fn render(
    scene: &Scene,
    config: &RenderConfig,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<RenderOutput> {
    let hooks = RenderHooks {
        progress,
        cancel: None,
        checkpoint: None,
        snapshot: None,
    };
    render_resumable(scene, config, None, &hooks)
}

/// [`render`], continuing from `start` (a checkpoint's film: its pixels that
/// have all their samples are kept, the others rendered), with `hooks`.
/// Because every pixel is a pure function of (pixel, sample, seed), a render
/// resumed any number of times equals the render made in one go, bit for bit.
pub fn render_resumable(
    scene: &Scene,
    config: &RenderConfig,
    start: Option<Film>,
    hooks: &RenderHooks,
) -> Result<RenderOutput> {
    let (width, height) = (scene.settings.width, scene.settings.height);
    let region = checked_region(scene, config)?;
    let spp = scene.settings.samples * scene.settings.samples;
    if let Some((from, to)) = config.sample_range {
        if from >= to || to > spp {
            return Err(Error::Usage(format!(
                "sample range {from}..{to} is empty or beyond the {spp} samples per pixel"
            )));
        }
    }
    let film = match start {
        Some(film) if (film.width, film.height) != (width, height) => {
            return Err(Error::Usage(format!(
                "the checkpoint is {}x{}, the render {width}x{height}",
                film.width, film.height
            )))
        }
        Some(film) if film.filter != config.filter => {
            return Err(Error::Usage(format!(
                "the checkpoint was rendered with the {} filter, this render uses {}",
                film.filter, config.filter
            )))
        }
        Some(film) if film.has_aovs() != config.aovs => {
            return Err(Error::Usage(
                "the checkpoint and this render differ in keeping AOVs (--aov)".into(),
            ))
        }
        Some(film) if film.area == region => film,
        // A whole-frame checkpoint of a crop (as films were before they
        // covered their crop only) moves onto the crop.
        Some(film) => film.moved_to(region).ok_or_else(|| {
            Error::Usage(format!(
                "the checkpoint has samples outside the crop {}..{} x {}..{}",
                region.x0, region.x1, region.y0, region.y1
            ))
        })?,
        None => Film::covering(width, height, region, config.filter).keeping_aovs(config.aovs),
    };
    let job = || render_in_pool(scene, config, region, film, hooks);
    // The shared pool (the scene build's, started with rayon's default
    // size) serves a render that asks for its size: a pool of its own would
    // start as many threads again, a sizeable share of a tiny render. The
    // tiles fall to the pool's workers either way, and the image never
    // depends on which thread traces a tile.
    let shared_fits = SHARED_POOL_HOLDS_RAY_TREES.load(std::sync::atomic::Ordering::Acquire)
        && rayon::current_thread_index().is_none()
        && (config.threads == 0 || config.threads == rayon::current_num_threads());
    if shared_fits {
        return Ok(job());
    }
    Ok(thread_pool(config.threads)?.install(job))
}

/// The configured region (the whole frame by default), if it is inside the image.
fn checked_region(scene: &Scene, config: &RenderConfig) -> Result<Region> {
    let (width, height) = (scene.settings.width, scene.settings.height);
    let region = config.region.unwrap_or(Region::full(width, height));
    if region.is_empty() || region.x1 > width || region.y1 > height {
        return Err(Error::Usage(format!(
            "crop {}..{} x {}..{} is empty or outside the {width}x{height} image",
            region.x0, region.x1, region.y0, region.y1
        )));
    }
    Ok(region)
}

/// A pool of `threads` workers (0: one per core).
fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .stack_size(ray_tree_stack())
        .build()
        .map_err(|e| Error::Usage(format!("cannot start {threads} threads: {e}")))
}

/// The workers' stack: a ray tree recurses once per level, a few KiB a
/// level, up to `maxdepth` (at most [`crate::lang::MAX_DEPTH`], 1000)
/// levels where every surface reflects or transmits fully (two facing
/// `reflect 1` mirrors). The default 2 MiB overflowed at about 500 levels;
/// this leaves four times what 1000 levels took there.
const RAY_TREE_STACK: usize = 16 << 20;

/// The workers' stack size: [`RAY_TREE_STACK`], or `RUST_MIN_STACK` where
/// that asks for more (a size no thread can have is then an error when the
/// pool starts, as rayon's own default would be).
pub(crate) fn ray_tree_stack() -> usize {
    std::env::var("RUST_MIN_STACK")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .map_or(RAY_TREE_STACK, |asked| asked.max(RAY_TREE_STACK))
}

/// Whether the shared pool was started with [`ray_tree_stack`] stacks (by
/// [`crate::job::start_worker_threads`]); a pool rayon started on its own
/// has the default 2 MiB, too little for a deep ray tree, and never serves
/// a render.
pub(crate) static SHARED_POOL_HOLDS_RAY_TREES: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

struct Tile {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

fn render_in_pool(
    scene: &Scene,
    config: &RenderConfig,
    region: Region,
    start: Film,
    hooks: &RenderHooks,
) -> RenderOutput {
    let n = scene.settings.samples;
    let (first, end) = config.sample_range.unwrap_or((0, n * n));
    // A tile of a resumed film is either finished (every pixel has its samples)
    // or untouched: tiles are stored whole.
    let finished = |t: &Tile| {
        (t.y0..t.y1).all(|y| (t.x0..t.x1).all(|x| start.pixel(x, y).count == end - first))
    };
    let side = tile_side(region);
    let mut tiles = Vec::new();
    let mut pixels_already = 0u64;
    for y0 in (region.y0..region.y1).step_by(side as usize) {
        for x0 in (region.x0..region.x1).step_by(side as usize) {
            let tile = Tile {
                x0,
                y0,
                x1: (x0 + side).min(region.x1),
                y1: (y0 + side).min(region.y1),
            };
            if finished(&tile) {
                pixels_already += ((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as u64;
            } else {
                tiles.push(tile);
            }
        }
    }
    // Rows of tiles in bit-reversed order (0, ½, ¼, ¾, ...), so that cheap
    // rows (sky) and costly ones (the scene) alternate and the progress and
    // its ETA follow the work from the start; the image does not depend on it.
    tiles.sort_by_key(|t| ((t.y0 / side).reverse_bits(), t.x0));
    let done = AtomicU64::new(pixels_already);
    let rays = AtomicU64::new(0);
    let pixels_total = region.width() as u64 * region.height() as u64;
    let integrator = Integrator::with_light_samples(scene, config.shadows, config.light_samples);
    let film = Mutex::new(start);
    let stats = Mutex::new(RayStats::default());
    let last_checkpoint = Mutex::new(CheckpointClock::new(Instant::now()));
    let last_snapshot = Mutex::new(Instant::now());
    let cancelled = || hooks.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    tiles.par_iter().for_each(|tile| {
        if cancelled() {
            return;
        }
        let (update, tile_stats) = if config.filter.is_pixel_box() {
            render_tile(scene, &integrator, config, tile)
        } else {
            splat_tile(scene, &integrator, config, region, tile)
        };
        film.lock()
            .expect("no thread panics holding the film")
            .add(&update);
        if let Some((write, interval)) = hooks.checkpoint {
            // The film is copied under its lock and written outside it, so
            // workers go on adding tiles while the file is encoded. The clock's
            // lock, held while writing, keeps checkpoints one at a time and in
            // order; a worker finding it taken skips this checkpoint.
            if let Ok(mut clock) = last_checkpoint.try_lock() {
                if clock.is_due(interval) {
                    let started = Instant::now();
                    let snapshot = film
                        .lock()
                        .expect("no thread panics holding the film")
                        .clone();
                    write(&snapshot);
                    clock.written(started);
                }
            }
        }
        if let Some((show, interval)) = hooks.snapshot {
            // A live preview copies only what it shows: it looks at the film
            // under its lock, at most once per interval.
            if let Ok(mut last) = last_snapshot.try_lock() {
                if last.elapsed() >= interval {
                    show(&film.lock().expect("no thread panics holding the film"));
                    *last = Instant::now();
                }
            }
        }
        stats
            .lock()
            .expect("no thread panics holding the stats")
            .add(&tile_stats);
        let pixels = ((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as u64;
        (hooks.progress)(Progress {
            pixels_done: done.fetch_add(pixels, Ordering::Relaxed) + pixels,
            pixels_total,
            rays_traced: rays.fetch_add(tile_stats.total(), Ordering::Relaxed) + tile_stats.total(),
        });
    });
    let film = film
        .into_inner()
        .expect("no thread panics holding the film");
    let complete = done.load(Ordering::Relaxed) == pixels_total;
    RenderOutput {
        image: film.crop_image(&region),
        film,
        stats: stats
            .into_inner()
            .expect("no thread panics holding the stats"),
        complete,
    }
}

/// Renders a tile's samples with a filter: its own pixels' and, where the tile
/// touches the region's edge, those of the pixels just outside whose samples
/// reach into the region; every sample splats onto the pixels of the region
/// its filter covers. Each pixel outside the region is sampled by exactly one
/// tile, so crops that tile the frame sum to the full render.
fn splat_tile(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    region: Region,
    tile: &Tile,
) -> (FilmUpdate, RayStats) {
    let n = scene.settings.samples;
    let samples = config.sample_range.unwrap_or((0, n * n));
    let filter = config.filter;
    let m = filter.margin();
    let (width, height) = (scene.settings.width, scene.settings.height);
    // A tile on the region's border also samples the pixels just outside it
    // (within the image) whose splats reach into the region.
    let reach = |low: u32, high: u32, region_low: u32, region_high: u32, size: u32| {
        (
            if low == region_low {
                low.saturating_sub(m)
            } else {
                low
            },
            if high == region_high {
                (high + m).min(size)
            } else {
                high
            },
        )
    };
    let (x0, x1) = reach(tile.x0, tile.x1, region.x0, region.x1, width);
    let (y0, y1) = reach(tile.y0, tile.y1, region.y0, region.y1, height);
    let sampled = Region { x0, x1, y0, y1 };
    let area = sampled.grown_within(m, region);
    let mut splats = SplatTile::new(area, config.aovs);
    let mut stats = RayStats::default();
    let mut cache = PatternCache::default();
    for y in sampled.y0..sampled.y1 {
        for x in sampled.x0..sampled.x1 {
            trace_samples(
                scene,
                integrator,
                config,
                (x, y),
                samples,
                &mut cache,
                &mut stats,
                |offset, c, aov| splats.splat(&filter, (x, y), offset, c, aov),
            );
        }
    }
    // The tile's own pixels have had their samples (the margin's belong to
    // the neighbouring crop).
    let mut update = FilmUpdate {
        splats: vec![splats],
        ..FilmUpdate::default()
    };
    let count = PixelSum {
        sum: [0; 3],
        count: samples.1 - samples.0,
    };
    for y in tile.y0..tile.y1 {
        for x in tile.x0..tile.x1 {
            update.pixels.push((x, y));
            update.sums.push(count);
        }
    }
    (update, stats)
}

/// Renders a tile's pixels with the box: each pixel's own samples summed.
fn render_tile(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    tile: &Tile,
) -> (FilmUpdate, RayStats) {
    let n = scene.settings.samples;
    let samples = config.sample_range.unwrap_or((0, n * n));
    let mut stats = RayStats::default();
    let mut cache = PatternCache::default();
    let pixels = ((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as usize;
    let mut update = FilmUpdate {
        pixels: Vec::with_capacity(pixels),
        sums: Vec::with_capacity(pixels),
        ..FilmUpdate::default()
    };
    for y in tile.y0..tile.y1 {
        for x in tile.x0..tile.x1 {
            let (sum, aov) = render_pixel(
                scene,
                integrator,
                config,
                (x, y),
                samples,
                &mut cache,
                &mut stats,
            );
            update.pixels.push((x, y));
            update.sums.push(sum);
            if config.aovs {
                update.aovs.push(aov);
            }
        }
    }
    (update, stats)
}

/// Samples `first..end` of pixel (x, y), each weighted 1 into the pixel's
/// sum (Rayshade's box filter), and into its AOV sums if the film keeps them.
fn render_pixel(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    pixel: (u32, u32),
    samples: (u32, u32),
    cache: &mut PatternCache,
    stats: &mut RayStats,
) -> (PixelSum, AovSum) {
    let mut sum = PixelAccumulator::default();
    let mut aovs = AovSum::default();
    trace_samples(
        scene,
        integrator,
        config,
        pixel,
        samples,
        cache,
        stats,
        |_, c, aov| {
            sum.add(c);
            if let Some(aov) = aov {
                add_aov(&mut aovs, 1.0, aov);
            }
        },
    );
    (sum.finish(), aovs)
}

/// Traces samples `first..end` of pixel (x, y), giving each one's position
/// in the pixel and its colour to `sink`: the one place camera rays are made.
/// (Generic over the sink, so no dynamic call per sample.)
#[allow(clippy::too_many_arguments)]
#[inline]
fn trace_samples(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    (x, y): (u32, u32),
    (first, end): (u32, u32),
    cache: &mut PatternCache,
    stats: &mut RayStats,
    mut sink: impl FnMut(Vec2, Color, Option<&Aovs>),
) {
    let n = scene.settings.samples;
    // Each of the N×N samples covers 1/N of the pixel: its cone starts that wide.
    let cone_spread = scene.camera.pixel_angle() / n as f32;
    let sampler = PixelSampler::new(config.sampler, x, y, config.seed, n, scene.settings.jitter);
    // A job of one sample (the adaptive walk's first samples, `samples 1`)
    // reads one entry of each pattern: no tables composed for it.
    let sampler = if end - first == 1 {
        sampler.for_one_sample()
    } else {
        sampler
    };
    let mut first = first;
    if !config.aovs {
        // Camera rays four at a time: their closest hits found together, then
        // each shaded as it would be alone. A last one to three samples (and
        // the adaptive modes' jobs of a sample or two) go singly below, as do
        // all with AOVs (the guides follow each ray's own hit).
        let packets = (end - first) / PACKET_LANES as u32;
        for start in (first..).step_by(PACKET_LANES).take(packets as usize) {
            let mut offsets = [Vec2::default(); PACKET_LANES];
            let mut rays =
                [crate::math::Ray::new(Default::default(), Default::default()); PACKET_LANES];
            for lane in 0..PACKET_LANES {
                let index = start + lane as u32;
                (offsets[lane], rays[lane]) = camera_sample(scene, &sampler, cache, (x, y), index);
            }
            let hits = scene
                .geometry
                .closest_hit_packet(&rays, (1 << PACKET_LANES) - 1);
            if integrator.packs_shadow_rays() {
                let colors = integrator.camera_packet(
                    &rays,
                    hits,
                    cone_spread,
                    &sampler,
                    cache,
                    start,
                    stats,
                );
                for (offset, c) in offsets.into_iter().zip(colors) {
                    sink(offset, c, None);
                }
                continue;
            }
            for lane in 0..PACKET_LANES {
                let mut s = SampleRef {
                    sampler: &sampler,
                    cache,
                    index: start + lane as u32,
                };
                let c = integrator.camera_ray_from_hit(
                    &rays[lane],
                    hits[lane],
                    cone_spread,
                    &mut s,
                    stats,
                );
                sink(offsets[lane], c, None);
            }
        }
        first += packets * PACKET_LANES as u32;
    }
    for index in first..end {
        let (offset, ray) = camera_sample(scene, &sampler, cache, (x, y), index);
        let mut s = SampleRef {
            sampler: &sampler,
            cache,
            index,
        };
        if config.aovs {
            let (c, guides) = integrator.camera_ray_with_guides(&ray, cone_spread, &mut s, stats);
            sink(offset, c, Some(&aov::sample(scene, guides)));
        } else {
            let c = integrator.camera_ray(&ray, cone_spread, &mut s, stats);
            sink(offset, c, None);
        }
    }
}

/// Sample `index` of pixel (x, y): its offset in the pixel and its camera ray
/// (with the lens and shutter time drawn from the sample's dimensions 1 and 2).
/// Always inlined: as a call it cost ~25 instructions a sample in saved
/// registers and the ray returned through memory.
#[inline(always)]
pub(crate) fn camera_sample(
    scene: &Scene,
    sampler: &PixelSampler,
    cache: &mut PatternCache,
    (x, y): (u32, u32),
    index: u32,
) -> (Vec2, crate::math::Ray) {
    // Rayshade's `nojitter` puts sample (i, j) of the N×N grid at the corner
    // of its cell, (i/N, j/N) from the pixel's corner (raytrace.c), not at the
    // cell's centre where the pattern puts it.
    let unjittered_shift = if scene.settings.jitter {
        0.0
    } else {
        0.5 / scene.settings.samples as f32
    };
    let raw = sampler.sample_2d_cached(cache, index, 0);
    let offset = Vec2::new(raw.x - unjittered_shift, raw.y - unjittered_shift);
    let lens = if scene.camera.has_lens() {
        // Rayshade jitters its lens points even under `nojitter` (sampling.c),
        // in the lens cells its sample numbering gives (camera.rs).
        let lens_sampler = sampler.with_jitter(true);
        let u = lens_sampler.sample_2d_cached(cache, index, 1);
        rayshade_lens_sample(u, scene.settings.samples)
    } else {
        offset
    };
    let mut ray = scene
        .camera
        .generate_ray(x as f32 + offset.x, y as f32 + offset.y, lens);
    // Dimension 2 is the time's; drawn only while the shutter is
    // open, so stills trace exactly what they did before animation.
    ray.time = if scene.camera.has_shutter() {
        let u = sampler.sample_1d_cached(cache, index, TIME_DIMENSION);
        // Under `nojitter` Rayshade's times are the starts of their
        // intervals (raytrace.c's SampleTime), not their middles.
        let n = scene.settings.samples as f32;
        let u = if scene.settings.jitter {
            u
        } else {
            (u - 0.5 / (n * n)).max(0.0)
        };
        scene.camera.ray_time(u)
    } else {
        scene.camera.ray_time(0.0)
    };
    (offset, ray)
}

/// Samples `samples` of each of `pixels`, in parallel on the current pool,
/// in the order given, splatting onto `region` with a wide filter.
fn render_pixels(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    region: Region,
    pixels: &[(u32, u32)],
    samples: (u32, u32),
) -> JobSums {
    let jobs: Vec<PixelJob> = pixels.iter().map(|&p| (p, samples)).collect();
    render_jobs(scene, integrator, config, region, &jobs)
}

/// One pixel (x, y) and the samples `first..end` to trace in it.
type PixelJob = ((u32, u32), (u32, u32));

/// What a list of pixel jobs made, in the jobs' order: what goes to the
/// film (each job's own samples summed — its pixel-box estimate, which the
/// adaptive modes judge by — and, with a wide filter, its splats onto the
/// region), and the rays traced.
struct JobSums {
    update: FilmUpdate,
    stats: RayStats,
}

/// Renders each job's samples, in parallel chunks (jobs of one pixel next to
/// each other share that chunk's pattern cache): the one loop the adaptive
/// modes' samples go through, with the configured integrator, sampler and filter.
fn render_jobs(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    region: Region,
    jobs: &[PixelJob],
) -> JobSums {
    let chunks: Vec<JobSums> = jobs
        .par_chunks(TILE_SIZE as usize * TILE_SIZE as usize)
        .map(|chunk| {
            let mut stats = RayStats::default();
            let mut cache = PatternCache::default();
            let mut update = FilmUpdate {
                pixels: Vec::with_capacity(chunk.len()),
                sums: Vec::with_capacity(chunk.len()),
                ..FilmUpdate::default()
            };
            for &job in chunk {
                render_job(
                    scene,
                    integrator,
                    config,
                    region,
                    job,
                    &mut cache,
                    &mut stats,
                    &mut update,
                );
            }
            JobSums { update, stats }
        })
        .collect();
    let mut all = JobSums {
        update: FilmUpdate::default(),
        stats: RayStats::default(),
    };
    for chunk in chunks {
        all.update.extend(chunk.update);
        all.stats.add(&chunk.stats);
    }
    all
}

/// Traces one pixel job and appends what it made to `update`: the pixel, its
/// sum, and its AOV sums or (with a wide filter) its splats onto `region` as
/// the film keeps them. The body of [`render_jobs`]; the adaptive walk calls it
/// a pixel at a time.
#[allow(clippy::too_many_arguments)]
fn render_job(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    region: Region,
    ((x, y), samples): PixelJob,
    cache: &mut PatternCache,
    stats: &mut RayStats,
    update: &mut FilmUpdate,
) {
    let filter = config.filter;
    let mut sum = PixelAccumulator::default();
    if !filter.is_pixel_box() {
        let pixel = Region {
            x0: x,
            x1: x + 1,
            y0: y,
            y1: y + 1,
        };
        let mut tile = SplatTile::new(pixel.grown_within(filter.margin(), region), config.aovs);
        trace_samples(
            scene,
            integrator,
            config,
            (x, y),
            samples,
            cache,
            stats,
            |offset, c, aov| {
                sum.add(c);
                tile.splat(&filter, (x, y), offset, c, aov);
            },
        );
        update.splats.push(tile);
    } else {
        let mut aovs = AovSum::default();
        trace_samples(
            scene,
            integrator,
            config,
            (x, y),
            samples,
            cache,
            stats,
            |_, c, aov| {
                sum.add(c);
                if let Some(aov) = aov {
                    add_aov(&mut aovs, 1.0, aov);
                }
            },
        );
        if config.aovs {
            update.aovs.push(aovs);
        }
    }
    update.pixels.push((x, y));
    update.sums.push(sum.finish());
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(source: &str) -> Scene {
        let desc = crate::lang::parse_str(source, "t.ray", std::path::Path::new("")).unwrap();
        crate::scene::build(&desc).unwrap().0
    }

    fn filters() -> [PixelFilter; 3] {
        [
            PixelFilter::new(FilterKind::Gaussian, None).unwrap(),
            PixelFilter::new(FilterKind::Mitchell, None).unwrap(),
            PixelFilter::new(FilterKind::Box, Some(2.5)).unwrap(),
        ]
    }

    fn config(filter: PixelFilter) -> RenderConfig {
        RenderConfig {
            threads: 2,
            filter,
            ..RenderConfig::default()
        }
    }

    /// Soft shadow, glossy reflection and depth of field across 16-pixel tiles.
    const BUSY: &str = "screen 37 29\nsamples 3\neyep 0 -7 2.5\nlookp 0 0 0.8\naperture 0.05\n\
        light 1 extended 1.5 4 -5 8\n\
        surface red ambient 0.1 0.02 0.02 diffuse 0.8 0.1 0.1 specular 0.4 0.4 0.4 specpow 30\n\
        surface chrome specular 0.9 0.9 0.9 specpow 20 reflect 0.9 glossy\n\
        surface floor ambient 0.1 0.1 0.1 diffuse 0.7 0.7 0.7\n\
        sphere red 1 -1.5 0 1\nsphere chrome 0.8 1.2 0.5 0.8\nplane floor 0 0 0 0 0 1\n";

    /// The scene's image traced in camera packets equals the one traced a
    /// ray at a time (the AOV path), bit for bit, and is not flat.
    fn assert_packets_trace_as_single_rays(scene: &Scene) {
        let render_with = |aovs: bool| {
            let config = RenderConfig {
                threads: 1,
                aovs,
                ..RenderConfig::default()
            };
            render(scene, &config, &|_| {}).unwrap().image
        };
        let (packets, singly) = (render_with(false), render_with(true));
        let bits = |image: &RgbImage| {
            image
                .pixels
                .iter()
                .flat_map(|c| [c.x.to_bits(), c.y.to_bits(), c.z.to_bits()])
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&packets), bits(&singly));
        let first = packets.pixels[0];
        assert!(
            packets.pixels.iter().any(|&c| c != first),
            "a flat image tests nothing"
        );
    }

    /// Camera packets (and their shadow rays traced four at a time) shade
    /// every lane as a single ray: the image equals the one traced a ray at
    /// a time (the AOV path), bit for bit. Five lights (one past the
    /// packets' four; one soft, traced in the shading), blockers that shadow
    /// some lanes of a packet and not others, a translucent sheet lit from
    /// behind, a textured sphere, and background in some lanes.
    #[test]
    fn packets_shade_every_lane_as_a_single_ray() {
        let scene = scene(
            "screen 24 20\nsamples 4\neyep 0 -8 3\nlookp 0 0 0.5\nfov 50\n\
            light 0.5 point 3 -4 6\nlight 0.4 directional -1 -2 3\n\
            light 1.2 spot -3 -5 6 0 0 -2 8 25 35\nlight 0.3 extended 0.5 -2 -3 5\n\
            light 0.2 point 0 2 0.3\n\
            surface floor ambient 0.1 0.1 0.1 diffuse 0.7 0.7 0.7 specular 0.3 0.3 0.3 specpow 12\n\
            surface red ambient 0.1 0 0 diffuse 0.8 0.1 0.1\n\
            surface sheet ambient 0.05 0.05 0.05 diffuse 0.6 0.6 0.6 translu 0.7 0.8 0.8 0.8 10\n\
            sphere red 0.8 -1 0 0.8 texture checker floor scale 0.3 0.3 0.3\n\
            box red 0.5 -0.5 0 1.5 0.5 1\ncylinder floor 0.3 0 1 0 0 1 1.6\n\
            disc sheet 0.9 -2.2 1.5 1.2 0 1 -0.3\nplane floor 0 0 0 0 0 1\n",
        );
        assert_packets_trace_as_single_rays(&scene);
    }

    /// The packets' inline shading (every light answered by the packet, no
    /// reflected or transmitted ray) gives the single-ray image bit for bit:
    /// three hard lights, one casting no shadows, one below the floor (behind
    /// most points), a `noshadow` surface, blockers, a mirror (shaded in
    /// full), a textured sphere and background.
    #[test]
    fn packets_shade_plain_lanes_inline_as_a_single_ray() {
        let scene = scene(
            "screen 24 20\nsamples 4\neyep 0 -8 3\nlookp 0 0 0.5\nfov 50\n\
            light 0.5 point 3 -4 6\nlight 0.4 directional -1 -2 3 noshadow\n\
            light 0.3 point 1 -1 -2\n\
            surface floor ambient 0.1 0.1 0.1 diffuse 0.7 0.7 0.7 specular 0.3 0.3 0.3 specpow 12\n\
            surface red ambient 0.1 0 0 diffuse 0.8 0.1 0.1 specular 0.5 0.5 0.5 specpow 30\n\
            surface pale ambient 0.1 0.1 0.1 diffuse 0.5 0.5 0.6 noshadow\n\
            surface mirror diffuse 0.1 0.1 0.1 specular 0.8 0.8 0.8 specpow 40 reflect 0.9\n\
            sphere red 0.8 -1 0 0.8\nsphere mirror 0.5 1.4 -0.5 0.5\n\
            sphere red 0.4 -1.8 -1.5 0.4 texture checker floor scale 0.3 0.3 0.3\n\
            box pale 0.5 -0.5 0 1.5 0.5 1\ncylinder floor 0.3 0 1 0 0 1 1.6\n\
            disc pale 0.9 -2.2 1.5 1.2 0 1 -0.3\nplane floor 0 0 0 0 0 1\n",
        );
        assert_packets_trace_as_single_rays(&scene);
    }

    #[test]
    fn nojitter_times_start_their_intervals_and_lens_points_stay_jittered() {
        // Rayshade's `nojitter` (raytrace.c's SampleTime): sample k of the N²
        // is traced at shutter · k / N², unjittered, while its lens point is
        // jittered all the same (sampling.c's UnitCirclePoint always is).
        let s = scene("screen 4 4\nsamples 4 nojitter\nshutter 2\naperture 0.5\nsphere 1 0 0 0\n");
        let sampler = PixelSampler::new(SamplerKind::Stratified, 1, 2, 0, 4, false);
        let mut cache = PatternCache::default();
        let (mut times, mut lens_x) = (Vec::new(), Vec::new());
        for index in 0..16 {
            let (_, ray) = camera_sample(&s, &sampler, &mut cache, (1, 2), index);
            times.push(ray.time);
            lens_x.push(ray.origin.x); // the default view's right is +x
        }
        times.sort_by(f32::total_cmp);
        for (k, t) in times.iter().enumerate() {
            assert!((t - 2.0 * k as f32 / 16.0).abs() < 1e-6, "{times:?}");
        }
        // Cell centres would give 4 values of x (one per column of cells).
        lens_x.sort_by(f32::total_cmp);
        lens_x.dedup();
        assert_eq!(lens_x.len(), 16, "{lens_x:?}");
    }

    #[test]
    fn a_constant_scene_renders_constant_with_every_filter() {
        // Only the background (the one sphere is behind the eye): every sample is the same colour, so Σw·c / Σw
        // must give it back everywhere, frame edges and corners included.
        let s = scene(
            "screen 23 19\nsamples 2\nbackground 0.3 0.5 0.7\neyep 0 -10 0\nlookp 0 0 0\n\
             sphere 0.1 0 -20 0\n",
        );
        for filter in filters() {
            let out = render(&s, &config(filter), &|_| {}).unwrap();
            for p in &out.image.pixels {
                for (got, want) in [(p.x, 0.3f32), (p.y, 0.5), (p.z, 0.7)] {
                    assert!((got - want).abs() < 1e-5, "{filter}: {got} for {want}");
                }
            }
        }
    }

    /// A 256² frame is 256 tiles of 16 and is tiled by 16; a 96² crop of it
    /// is tiled by 8, from its own corner: every pixel of the crop is the
    /// frame's, bit for bit, so the tiles' side never shows in an image.
    #[test]
    fn tiles_of_either_side_make_the_same_pixels() {
        let crop = Region {
            x0: 40,
            x1: 136,
            y0: 52,
            y1: 148,
        };
        assert_eq!(tile_side(Region::full(256, 256)), 16);
        assert_eq!(tile_side(crop), 8);
        let s = scene(&BUSY.replace("screen 37 29\nsamples 3", "screen 256 256\nsamples 1"));
        let full = render(&s, &config(PixelFilter::BOX), &|_| {}).unwrap().film;
        let part = RenderConfig {
            region: Some(crop),
            ..config(PixelFilter::BOX)
        };
        let part = render(&s, &part, &|_| {}).unwrap().film;
        let mut lit = 0;
        for y in crop.y0..crop.y1 {
            for x in crop.x0..crop.x1 {
                let (a, b) = (part.pixel(x, y), full.pixel(x, y));
                assert!(a == b, "({x}, {y}): {a:?} against {b:?}");
                assert_eq!(a.count, 1);
                lit += (a.sum[0] > 0) as u32;
            }
        }
        assert!(lit > 1000, "the crop must see the scene: {lit} pixels lit");
    }

    #[test]
    fn the_shared_pool_and_a_pool_of_its_own_make_the_same_pixels() {
        // From outside any pool a render at the shared pool's size runs on
        // it when `job::start_worker_threads` started that pool with the
        // ray-tree stacks; here rayon started it, so a pool of its own is
        // started, as inside another pool or at another size. Whichever
        // pool, the pixels are the same (the command line, which starts the
        // shared pool, is checked by the CLI's safety and conformance tests).
        let s = scene(BUSY);
        let shared = rayon::current_num_threads();
        let at = |threads| {
            render(
                &s,
                &RenderConfig {
                    threads,
                    ..config(PixelFilter::BOX)
                },
                &|_| {},
            )
            .unwrap()
            .film
        };
        let on_shared = at(shared);
        let other = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let on_own = other.install(|| at(shared));
        let single = at(1);
        let mut lit = 0;
        for y in 0..29 {
            for x in 0..37 {
                let a = on_shared.pixel(x, y);
                assert!(
                    a == on_own.pixel(x, y) && a == single.pixel(x, y),
                    "({x}, {y})"
                );
                lit += (a.sum[0] > 0) as u32;
            }
        }
        assert!(lit > 500, "the render must see the scene: {lit} pixels lit");
    }

    #[test]
    fn four_crops_and_two_sample_passes_sum_to_the_full_filtered_render() {
        let s = scene(BUSY);
        for filter in filters() {
            let full = render(&s, &config(filter), &|_| {}).unwrap().film;
            // Uneven cuts across the 16-pixel tiles.
            let mut crops = Film::with_filter(37, 29, filter);
            for (x0, x1, y0, y1) in [
                (0, 20, 0, 13),
                (20, 37, 0, 13),
                (0, 9, 13, 29),
                (9, 37, 13, 29),
            ] {
                let part = RenderConfig {
                    region: Some(Region { x0, x1, y0, y1 }),
                    ..config(filter)
                };
                crops.merge(&render(&s, &part, &|_| {}).unwrap().film);
            }
            assert!(crops == full, "{filter}: crops differ");
            let mut passes = Film::with_filter(37, 29, filter);
            for range in [(0, 4), (4, 9)] {
                let part = RenderConfig {
                    sample_range: Some(range),
                    ..config(filter)
                };
                passes.merge(&render(&s, &part, &|_| {}).unwrap().film);
            }
            assert!(passes == full, "{filter}: passes differ");
            assert!(full.pixels.iter().all(|p| p.count == 9));
        }
    }

    #[test]
    fn a_resumed_filtered_render_equals_the_one_made_in_one_go() {
        let s = scene(BUSY);
        let filter = PixelFilter::new(FilterKind::Gaussian, None).unwrap();
        let full = render(&s, &config(filter), &|_| {}).unwrap().film;
        // Cancel after the first tile (one thread), then resume.
        let cancel = AtomicBool::new(false);
        let progress = |_: Progress| cancel.store(true, Ordering::Relaxed);
        let hooks = RenderHooks {
            progress: &progress,
            cancel: Some(&cancel),
            checkpoint: None,
            snapshot: None,
        };
        let one_thread = RenderConfig {
            threads: 1,
            ..config(filter)
        };
        let partial = render_resumable(&s, &one_thread, None, &hooks).unwrap();
        assert!(!partial.complete);
        let quiet = RenderHooks {
            progress: &|_| {},
            cancel: None,
            checkpoint: None,
            snapshot: None,
        };
        let resumed = render_resumable(&s, &config(filter), Some(partial.film), &quiet).unwrap();
        assert!(resumed.complete);
        assert!(resumed.film == full);
        // A checkpoint of another filter is refused.
        let boxed = render(&s, &RenderConfig::default(), &|_| {}).unwrap().film;
        assert!(render_resumable(&s, &config(filter), Some(boxed), &quiet).is_err());
    }

    #[test]
    fn a_crop_film_covers_the_crop_and_resumes_from_a_whole_frame_checkpoint() {
        let s = scene(BUSY);
        let filter = PixelFilter::new(FilterKind::Mitchell, Some(8.0)).unwrap();
        let crop = Region {
            x0: 33,
            x1: 37,
            y0: 0,
            y1: 3,
        };
        let part = RenderConfig {
            region: Some(crop),
            ..config(filter)
        };
        let straight = render(&s, &part, &|_| {}).unwrap();
        assert_eq!(straight.film.area, crop);
        assert_eq!(straight.film.pixels.len(), 12);
        assert_eq!((straight.image.width, straight.image.height), (4, 3));
        // Its pixels are those of the full render (the filter reaches 4
        // pixels beyond the crop, which is at the frame's corner).
        let full = render(&s, &config(filter), &|_| {}).unwrap().film;
        for y in crop.y0..crop.y1 {
            for x in crop.x0..crop.x1 {
                assert_eq!(straight.film.pixel(x, y), full.pixel(x, y), "({x}, {y})");
                let (i, j) = (straight.film.index(x, y), full.index(x, y));
                assert_eq!(straight.film.weights[i], full.weights[j]);
            }
        }
        // A checkpoint as films were before: the whole frame, samples in the
        // crop only (here: none yet). It resumes to the same film.
        let quiet = RenderHooks {
            progress: &|_| {},
            cancel: None,
            checkpoint: None,
            snapshot: None,
        };
        let old = Film::with_filter(37, 29, filter);
        let resumed = render_resumable(&s, &part, Some(old.clone()), &quiet).unwrap();
        assert!(resumed.film == straight.film);
        // One with samples outside the crop is refused.
        let mut stray = old;
        stray.pixels[0].count = 1;
        assert!(render_resumable(&s, &part, Some(stray), &quiet).is_err());
    }

    #[test]
    fn workers_go_on_while_a_slow_checkpoint_is_written() {
        // 32x16 = 512 small tiles (of 8 pixels: 256x128 is under 256 tiles
        // of 16) on two threads; the first checkpoint takes 400 ms, during
        // which the other worker must keep finishing tiles.
        let s = scene(
            "screen 256 128\nsamples 1\neyep 0 -10 0\nlookp 0 0 0\n\
             light 1 point 0 -10 10\nsurface s diffuse 0.8 0.8 0.8\nsphere s 3 0 0 0\n",
        );
        let side = tile_side(Region::full(256, 128));
        assert_eq!(side, 8);
        let tiles_done = AtomicU64::new(0);
        let during = Mutex::new(None);
        let progress = |_: Progress| {
            tiles_done.fetch_add(1, Ordering::SeqCst);
        };
        let checkpoint = |film: &Film| {
            let mut during = during.lock().unwrap();
            if during.is_some() {
                return;
            }
            let before = tiles_done.load(Ordering::SeqCst);
            // The snapshot has whole tiles only.
            let counted = film.pixels.iter().filter(|p| p.count == 1).count();
            assert_eq!(counted % (side * side) as usize, 0);
            std::thread::sleep(Duration::from_millis(400));
            *during = Some(tiles_done.load(Ordering::SeqCst) - before);
        };
        let hooks = RenderHooks {
            progress: &progress,
            cancel: None,
            checkpoint: Some((&checkpoint, Duration::ZERO)),
            snapshot: None,
        };
        let out = render_resumable(&s, &config(PixelFilter::BOX), None, &hooks).unwrap();
        assert!(out.complete);
        let during = during
            .into_inner()
            .unwrap()
            .expect("a checkpoint was written");
        assert!(
            during >= 4,
            "only {during} tiles finished during the checkpoint"
        );
    }

    #[test]
    fn checkpoints_at_a_zero_interval_take_at_most_a_fifth_of_the_render() {
        // Each write takes at least 20 ms; with no pause after it the writing
        // worker wrote again after every tile it finished.
        let s = scene(
            "screen 384 384\nsamples 2\neyep 0 -10 0\nlookp 0 0 0\n\
             light 1 point 0 -10 10\nsurface s diffuse 0.8 0.8 0.8\nsphere s 3 0 0 0\n",
        );
        let writes = AtomicU64::new(0);
        let checkpoint = |_: &Film| {
            std::thread::sleep(Duration::from_millis(20));
            writes.fetch_add(1, Ordering::SeqCst);
        };
        let hooks = RenderHooks {
            progress: &|_| {},
            cancel: None,
            checkpoint: Some((&checkpoint, Duration::ZERO)),
            snapshot: None,
        };
        let started = Instant::now();
        let out = render_resumable(&s, &config(PixelFilter::BOX), None, &hooks).unwrap();
        let elapsed = started.elapsed().as_secs_f64();
        assert!(out.complete);
        let writes = writes.load(Ordering::SeqCst);
        // Writes start at least 5 x 20 ms apart.
        assert!(
            writes >= 1 && writes as f64 <= 1.0 + elapsed / 0.1,
            "{writes} checkpoints in {elapsed:.3} s"
        );
    }

    #[test]
    fn the_splat_path_with_box_weights_equals_the_box_path() {
        // The pixel box goes through render_tile; fed through splat_tile it
        // must give the same sums, and weights that are exactly the counts.
        let s = scene(BUSY);
        let integrator = Integrator::new(&s, true);
        let config = RenderConfig::default();
        let region = Region::full(37, 29);
        let tile = Tile {
            x0: 16,
            y0: 0,
            x1: 32,
            y1: 16,
        };
        let (pixels, _) = render_tile(&s, &integrator, &config, &tile);
        let (splats, _) = splat_tile(&s, &integrator, &config, region, &tile);
        let mut film = Film::with_filter(
            37,
            29,
            PixelFilter::new(FilterKind::Box, Some(2.0)).unwrap(),
        );
        film.add(&splats);
        for (k, p) in pixels.sums.iter().enumerate() {
            let (x, y) = (16 + k as u32 % 16, k as u32 / 16);
            let i = (y * 37 + x) as usize;
            assert_eq!(film.pixels[i].sum, p.sum, "({x}, {y})");
            assert_eq!(film.weights[i], i128::from(p.count) << 32);
        }
    }

    /// ∫ f over [a, b] (midpoint rule).
    fn integral(filter: &PixelFilter, a: f32, b: f32) -> f64 {
        let n = 10_000;
        let h = (b - a) / n as f32;
        (0..n)
            .map(|i| f64::from(filter.weight_1d(a + (i as f32 + 0.5) * h)) * f64::from(h))
            .sum()
    }

    #[test]
    fn a_gaussian_widens_an_edge_by_what_the_filter_predicts() {
        // A white half-plane seen head on, its edge half a pixel left of the
        // view axis (which passes through the centre of column 16): the edge
        // falls on the boundary between columns 15 and 16 of 32.
        let s = scene(
            "screen 32 8\nsamples 8\neyep 0 -10 0\nlookp 0 0 0\nup 0 0 1\nfov 20\n\
             define e (-10 * tan(10 * dtor) / 32)\n\
             surface white ambient 1 1 1 diffuse 0 0 0\n\
             polygon white -50 0 -50 (e) 0 -50 (e) 0 50 -50 0 50\n",
        );
        let row = |filter: PixelFilter| -> Vec<f32> {
            let image = render(&s, &config(filter), &|_| {}).unwrap().image;
            (0..32).map(|x| image.pixel(x, 4).x).collect()
        };
        let boxed = row(PixelFilter::BOX);
        // Which side is white depends on the camera's handedness.
        let white_left = boxed[0] > 0.5;
        let side = |v: &[f32]| -> Vec<f32> {
            if white_left {
                v.to_vec()
            } else {
                v.iter().rev().copied().collect()
            }
        };
        let boxed = side(&boxed);
        // The box: a hard step, no pixel in between.
        for (x, &v) in boxed.iter().enumerate() {
            let want = if x < 16 { 1.0 } else { 0.0 };
            assert!((v - want).abs() < 1e-6, "box column {x}: {v}");
        }
        let filter = PixelFilter::new(FilterKind::Gaussian, None).unwrap();
        let gauss = side(&row(filter));
        // The pixels whose centres are within the radius (0.9) of the edge,
        // columns 15 and 16 at ±0.5, take the share of the filter on the white
        // side; all others stay pure.
        let total = integral(&filter, -0.9, 0.9);
        let white_share_outside = integral(&filter, 0.5, 0.9) / total;
        let predicted = [1.0 - white_share_outside, white_share_outside];
        for (x, &v) in gauss.iter().enumerate() {
            let want = match x {
                15 => predicted[0],
                16 => predicted[1],
                x if x < 15 => 1.0,
                _ => 0.0,
            };
            // 64 stratified samples a pixel: the estimate is within a few 1e-3.
            assert!(
                (f64::from(v) - want).abs() < 0.01,
                "gaussian column {x}: {v}, predicted {want}"
            );
        }
        assert!(white_share_outside > 0.05);
    }
}
