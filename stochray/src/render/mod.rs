//! Rendering: the camera, and the loop that turns a scene into pixels — tiles on
//! every core, each pixel a pure function of (pixel, sample, seed), so the image
//! is the same whatever the thread count or the order tiles finish in.

mod camera;

pub use camera::Camera;

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::image_io::RgbImage;
use crate::math::Color;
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
}

impl Default for RenderConfig {
    fn default() -> RenderConfig {
        RenderConfig {
            threads: 0,
            seed: 0,
            sampler: SamplerKind::Stratified,
            shadows: true,
        }
    }
}

pub struct RenderOutput {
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
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads)
        .build()
        .map_err(|e| Error::Usage(format!("cannot start {} threads: {e}", config.threads)))?;
    Ok(pool.install(|| render_in_pool(scene, config, progress)))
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
    progress: &(dyn Fn(Progress) + Sync),
) -> RenderOutput {
    let (width, height) = (scene.settings.width, scene.settings.height);
    let mut tiles = Vec::new();
    for y0 in (0..height).step_by(TILE_SIZE as usize) {
        for x0 in (0..width).step_by(TILE_SIZE as usize) {
            tiles.push(Tile {
                x0,
                y0,
                x1: (x0 + TILE_SIZE).min(width),
                y1: (y0 + TILE_SIZE).min(height),
            });
        }
    }
    let done = AtomicU64::new(0);
    let rays = AtomicU64::new(0);
    let pixels_total = width as u64 * height as u64;
    let integrator = Integrator::new(scene, config.shadows);
    let rendered: Vec<(Vec<Color>, RayStats)> = tiles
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

    let mut image = RgbImage {
        width,
        height,
        pixels: vec![Color::ZERO; (width * height) as usize],
    };
    let mut stats = RayStats::default();
    for (tile, (pixels, tile_stats)) in tiles.iter().zip(&rendered) {
        let tile_width = (tile.x1 - tile.x0) as usize;
        for (row, y) in (tile.y0..tile.y1).enumerate() {
            let start = (y * width + tile.x0) as usize;
            image.pixels[start..start + tile_width]
                .copy_from_slice(&pixels[row * tile_width..(row + 1) * tile_width]);
        }
        stats.add(tile_stats);
    }
    RenderOutput { image, stats }
}

fn render_tile(
    scene: &Scene,
    integrator: &Integrator,
    config: &RenderConfig,
    tile: &Tile,
) -> (Vec<Color>, RayStats) {
    let n = scene.settings.samples;
    let spp = n * n;
    let weight = 1.0 / spp as f32;
    // Each of the N×N samples covers 1/N of the pixel: its cone starts that wide.
    let cone_spread = scene.camera.pixel_angle() / n as f32;
    let mut stats = RayStats::default();
    let mut cache = PatternCache::default();
    let mut pixels = Vec::with_capacity(((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as usize);
    for y in tile.y0..tile.y1 {
        for x in tile.x0..tile.x1 {
            let sampler =
                PixelSampler::new(config.sampler, x, y, config.seed, n, scene.settings.jitter);
            let mut sum = Color::ZERO;
            for index in 0..spp {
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
                sum += integrator.camera_ray(&ray, cone_spread, &mut s, &mut stats);
            }
            pixels.push(sum * weight);
        }
    }
    (pixels, stats)
}
