//! Rendering: the camera, and the loop that turns a scene into pixels — tiles on
//! every core, each pixel a pure function of (pixel, sample, seed), so the image
//! is the same whatever the thread count or the order tiles finish in.

mod camera;
mod film;

pub use camera::Camera;
pub use film::{Film, PixelSum, Region, MAX_SAMPLE_VALUE};

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::image_io::RgbImage;
use crate::sampling::{PatternCache, PixelSampler, SamplerKind};
use crate::scene::Scene;
use crate::shading::{Integrator, RayStats, SampleRef};

/// Tiles are square, this many pixels a side: small enough to balance two to a
/// hundred threads, large enough that per-tile overhead vanishes.
const TILE_SIZE: u32 = 16;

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
}

/// How far a render has got, reported after each tile.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub pixels_done: u64,
    pub pixels_total: u64,
    pub rays_traced: u64,
}

/// Renders the whole image. `progress` is called from worker threads after each tile.
pub fn render(
    scene: &Scene,
    config: &RenderConfig,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<RenderOutput> {
    let (width, height) = (scene.settings.width, scene.settings.height);
    let region = config.region.unwrap_or(Region::full(width, height));
    if region.is_empty() || region.x1 > width || region.y1 > height {
        return Err(Error::Usage(format!(
            "crop {}..{} x {}..{} is empty or outside the {width}x{height} image",
            region.x0, region.x1, region.y0, region.y1
        )));
    }
    let spp = scene.settings.samples * scene.settings.samples;
    if let Some((from, to)) = config.sample_range {
        if from >= to || to > spp {
            return Err(Error::Usage(format!(
                "sample range {from}..{to} is empty or beyond the {spp} samples per pixel"
            )));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| Error::Usage(format!("cannot start {} threads: {e}", config.threads)))?;
    Ok(pool.install(|| render_in_pool(scene, config, region, progress)))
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
    progress: &(dyn Fn(Progress) + Sync),
) -> RenderOutput {
    let (width, height) = (scene.settings.width, scene.settings.height);
    let mut tiles = Vec::new();
    for y0 in (region.y0..region.y1).step_by(TILE_SIZE as usize) {
        for x0 in (region.x0..region.x1).step_by(TILE_SIZE as usize) {
            tiles.push(Tile {
                x0,
                y0,
                x1: (x0 + TILE_SIZE).min(region.x1),
                y1: (y0 + TILE_SIZE).min(region.y1),
            });
        }
    }
    let done = AtomicU64::new(0);
    let rays = AtomicU64::new(0);
    let pixels_total = region.width() as u64 * region.height() as u64;
    let integrator = Integrator::new(scene, config.shadows);
    let rendered: Vec<(Vec<PixelSum>, RayStats)> = tiles
        .par_iter()
        .map(|tile| {
            let result = render_tile(scene, &integrator, config, tile);
            let pixels = ((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as u64;
            progress(Progress {
                pixels_done: done.fetch_add(pixels, Ordering::Relaxed) + pixels,
                pixels_total,
                rays_traced: rays.fetch_add(result.1.total(), Ordering::Relaxed) + result.1.total(),
            });
            result
        })
        .collect();

    let mut film = Film::new(width, height);
    let mut stats = RayStats::default();
    for (tile, (pixels, tile_stats)) in tiles.iter().zip(&rendered) {
        let tile_width = (tile.x1 - tile.x0) as usize;
        for (row, y) in (tile.y0..tile.y1).enumerate() {
            let start = (y * width + tile.x0) as usize;
            film.pixels[start..start + tile_width]
                .copy_from_slice(&pixels[row * tile_width..(row + 1) * tile_width]);
        }
        stats.add(tile_stats);
    }
    RenderOutput {
        image: film.to_image(),
        film,
        stats,
    }
}

fn render_tile(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    tile: &Tile,
) -> (Vec<PixelSum>, RayStats) {
    let n = scene.settings.samples;
    let (first, end) = config.sample_range.unwrap_or((0, n * n));
    // Each of the N×N samples covers 1/N of the pixel: its cone starts that wide.
    let cone_spread = scene.camera.pixel_angle() / n as f32;
    let mut stats = RayStats::default();
    let mut cache = PatternCache::default();
    let mut pixels = Vec::with_capacity(((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as usize);
    for y in tile.y0..tile.y1 {
        for x in tile.x0..tile.x1 {
            let sampler =
                PixelSampler::new(config.sampler, x, y, config.seed, n, scene.settings.jitter);
            let mut sum = PixelSum::default();
            for index in first..end {
                let offset = sampler.sample_2d_cached(&mut cache, index, 0);
                let lens = if scene.camera.has_lens() {
                    sampler.sample_2d_cached(&mut cache, index, 1)
                } else {
                    offset
                };
                let ray = scene
                    .camera
                    .generate_ray(x as f32 + offset.x, y as f32 + offset.y, lens);
                let mut s = SampleRef {
                    sampler: &sampler,
                    cache: &mut cache,
                    index,
                };
                sum.add(integrator.camera_ray(&ray, cone_spread, &mut s, &mut stats));
            }
            pixels.push(sum);
        }
    }
    (pixels, stats)
}
