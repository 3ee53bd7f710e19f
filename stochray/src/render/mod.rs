//! Rendering: the camera, and the loop that turns a scene into pixels — tiles on
//! every core, each pixel a pure function of (pixel, sample, seed), so the image
//! is the same whatever the thread count or the order tiles finish in.

mod adaptive;
mod camera;
mod converge;
mod film;
mod window;

pub use adaptive::render_adaptive;
pub use camera::Camera;
pub use converge::{
    render_converged, sample_count_image, ConvergeTarget, ConvergedOutput, DEFAULT_BATCH_SIZE,
    DEFAULT_LUMINANCE_FLOOR, DEFAULT_MAX_SPP, DEFAULT_MIN_BATCHES,
};
pub use film::{Film, PixelAccumulator, PixelSum, Region, MAX_SAMPLE_VALUE};
pub use window::{stereo_camera, window_region, Eye};

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::image_io::RgbImage;
use crate::sampling::{PatternCache, PixelSampler, SamplerKind};
use crate::scene::Scene;
use crate::shading::{Integrator, RayStats, SampleRef};

/// Tiles are square, this many pixels a side: small enough to balance two to a
/// hundred threads, large enough that per-tile overhead vanishes.
const TILE_SIZE: u32 = 16;

/// The camera sample dimension of the ray's time (0 is the pixel position, 1
/// the lens; the integrator's own dimensions start after it).
const TIME_DIMENSION: u32 = 2;

/// How to render, beyond what the scene says.
#[derive(Clone, Debug)]
pub struct RenderConfig {
    /// Worker threads; 0 means one per core.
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
        }
    }
}

pub struct RenderOutput {
    /// The whole frame's film; pixels outside the region have no samples.
    pub film: Film,
    /// The film's means: the rendered image.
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

/// Bytes a render of `width × height` pixels needs beyond the scene: the film
/// (exact sums and counts), its image, and the output encoder's copies.
pub fn frame_memory_bytes(width: u32, height: u32) -> u64 {
    let pixels = u64::from(width) * u64::from(height);
    let per_pixel = std::mem::size_of::<PixelSum>() as u64 // the film
        + 2 * std::mem::size_of::<crate::math::Color>() as u64 // its image, the tiles' copies
        + 17 * 4; // an EXR film file's 17 channels while encoding
    pixels * per_pixel
}

/// Receives the film so far, for a checkpoint.
pub type CheckpointFn<'a> = &'a (dyn Fn(&Film) + Sync);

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
        Some(film) => film,
        None => Film::new(width, height),
    };
    Ok(thread_pool(config.threads)?.install(|| render_in_pool(scene, config, region, film, hooks)))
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
        .build()
        .map_err(|e| Error::Usage(format!("cannot start {threads} threads: {e}")))
}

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
    let width = scene.settings.width;
    // A tile of a resumed film is either finished (every pixel has its samples)
    // or untouched: tiles are stored whole.
    let finished = |t: &Tile| {
        (t.y0..t.y1).all(|y| (t.x0..t.x1).all(|x| start.pixel(x, y).count == end - first))
    };
    let mut tiles = Vec::new();
    let mut pixels_already = 0u64;
    for y0 in (region.y0..region.y1).step_by(TILE_SIZE as usize) {
        for x0 in (region.x0..region.x1).step_by(TILE_SIZE as usize) {
            let tile = Tile {
                x0,
                y0,
                x1: (x0 + TILE_SIZE).min(region.x1),
                y1: (y0 + TILE_SIZE).min(region.y1),
            };
            if finished(&tile) {
                pixels_already += ((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as u64;
            } else {
                tiles.push(tile);
            }
        }
    }
    let done = AtomicU64::new(pixels_already);
    let rays = AtomicU64::new(0);
    let pixels_total = region.width() as u64 * region.height() as u64;
    let integrator = Integrator::new(scene, config.shadows);
    let film = Mutex::new(start);
    let stats = Mutex::new(RayStats::default());
    let last_checkpoint = Mutex::new(Instant::now());
    let cancelled = || hooks.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    tiles.par_iter().for_each(|tile| {
        if cancelled() {
            return;
        }
        let (pixels, tile_stats) = render_tile(scene, &integrator, config, tile);
        let tile_width = (tile.x1 - tile.x0) as usize;
        {
            let mut film = film.lock().expect("no thread panics holding the film");
            for (row, y) in (tile.y0..tile.y1).enumerate() {
                let start = (y * width + tile.x0) as usize;
                film.pixels[start..start + tile_width]
                    .copy_from_slice(&pixels[row * tile_width..(row + 1) * tile_width]);
            }
            if let Some((write, interval)) = hooks.checkpoint {
                let mut last = last_checkpoint
                    .lock()
                    .expect("no thread panics holding the clock");
                if last.elapsed() >= interval {
                    write(&film);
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
        image: film.to_image(),
        film,
        stats: stats
            .into_inner()
            .expect("no thread panics holding the stats"),
        complete,
    }
}

fn render_tile(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    tile: &Tile,
) -> (Vec<PixelSum>, RayStats) {
    let n = scene.settings.samples;
    let samples = config.sample_range.unwrap_or((0, n * n));
    let mut stats = RayStats::default();
    let mut cache = PatternCache::default();
    let mut pixels = Vec::with_capacity(((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as usize);
    for y in tile.y0..tile.y1 {
        for x in tile.x0..tile.x1 {
            pixels.push(render_pixel(
                scene,
                integrator,
                config,
                (x, y),
                samples,
                &mut cache,
                &mut stats,
            ));
        }
    }
    (pixels, stats)
}

/// Samples `first..end` of pixel (x, y): the one place camera rays are made.
fn render_pixel(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    (x, y): (u32, u32),
    (first, end): (u32, u32),
    cache: &mut PatternCache,
    stats: &mut RayStats,
) -> PixelSum {
    let n = scene.settings.samples;
    // Each of the N×N samples covers 1/N of the pixel: its cone starts that wide.
    let cone_spread = scene.camera.pixel_angle() / n as f32;
    let sampler = PixelSampler::new(config.sampler, x, y, config.seed, n, scene.settings.jitter);
    let mut sum = PixelAccumulator::default();
    for index in first..end {
        let offset = sampler.sample_2d_cached(cache, index, 0);
        let lens = if scene.camera.has_lens() {
            sampler.sample_2d_cached(cache, index, 1)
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
            scene.camera.ray_time(u)
        } else {
            scene.camera.ray_time(0.0)
        };
        let mut s = SampleRef {
            sampler: &sampler,
            cache,
            index,
        };
        sum.add(integrator.camera_ray(&ray, cone_spread, &mut s, stats));
    }
    sum.finish()
}

/// Samples `samples` of each of `pixels`, in parallel on the current pool,
/// in the order given.
fn render_pixels(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    pixels: &[(u32, u32)],
    samples: (u32, u32),
) -> (Vec<PixelSum>, RayStats) {
    let chunks: Vec<(Vec<PixelSum>, RayStats)> = pixels
        .par_chunks(TILE_SIZE as usize * TILE_SIZE as usize)
        .map(|chunk| {
            let mut stats = RayStats::default();
            let mut cache = PatternCache::default();
            let sums = chunk
                .iter()
                .map(|&p| {
                    render_pixel(
                        scene, integrator, config, p, samples, &mut cache, &mut stats,
                    )
                })
                .collect();
            (sums, stats)
        })
        .collect();
    let mut stats = RayStats::default();
    let mut sums = Vec::with_capacity(pixels.len());
    for (chunk, chunk_stats) in chunks {
        sums.extend(chunk);
        stats.add(&chunk_stats);
    }
    (sums, stats)
}
