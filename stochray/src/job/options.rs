//! What a render job may ask for beyond the scene: every option of the
//! command line's `render`, as plain data with the command line's defaults.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::render::{Aov, Eye, FilterKind, Region};
use crate::sampling::SamplerKind;
use crate::scene::description::TextureFilter;

/// How a render spends its samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Mode {
    /// Every pixel gets its N×N samples (or the sample range's).
    Uniform,
    /// Rayshade's adaptive refinement (`contrast R G B`): one sample a pixel,
    /// all N×N where the neighbourhood's contrast exceeds `threshold`
    /// (`None`: the scene's `contrast` statement).
    Contrast { threshold: Option<[f32; 3]> },
    /// Sampling each pixel until its error target is met or the budget is
    /// spent (`--target-error`, `--time`, `--mean-spp`, `--max-spp`).
    Converge {
        target_error: Option<f32>,
        time: Option<Duration>,
        mean_spp: Option<u32>,
        /// Samples per pixel at most (default [`crate::render::DEFAULT_MAX_SPP`]).
        max_spp: Option<u32>,
    },
}

/// Every render option. `None` means "what the scene says" (its `screen`,
/// `samples`, `maxdepth`, `filter`, `window`, `contrast`, ...), else the
/// command line's default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RenderOptions {
    /// Image size in pixels (`-R`).
    pub size: Option<(u32, u32)>,
    /// N of N×N samples per pixel (`-S`); in a converging render only the
    /// samples' texture footprint, pixel / N.
    pub samples: Option<u32>,
    /// One sample per pixel, no jitter (`-p`).
    pub preview: bool,
    /// Turn the scene's jitter off (or on) (`-j`).
    pub toggle_jitter: bool,
    /// Maximum ray-tree depth (`-D`).
    pub max_depth: Option<u32>,
    /// Trace shadow rays (`-n` turns them off).
    pub shadows: bool,
    /// Seed of every random pattern.
    pub seed: u32,
    /// How samples are placed. A converging render takes Sobol for the
    /// stratified pattern: its batches must each be well spread, and Sobol's
    /// aligned blocks are nets where the stratified pattern's prefixes are not.
    pub sampler: SamplerKind,
    /// The pixel filter (`--filter`, `-g`); `None`: the scene's, else the box.
    pub filter: Option<FilterKind>,
    /// The filter's support in pixels, edge to edge (`--filter-width`).
    pub filter_width: Option<f32>,
    /// Shadow rays per hit with many lights (`--light-samples`; 0: every light).
    pub light_samples: Option<u32>,
    /// How textures are filtered (`--texture-filter`); `None`: the default
    /// for the sampling ([`TextureFilter::default_for`]).
    pub texture_filter: Option<TextureFilter>,
    /// Render only these pixels (`--crop`); overrides the window.
    pub crop: Option<Region>,
    /// Rayshade's window `XMIN XMAX YMIN YMAX` (y from the top; `-W`).
    pub window: Option<[u32; 4]>,
    /// Rayshade's crop: fractions of the window (`-X`).
    pub crop_fractions: Option<[f32; 4]>,
    /// Render only samples `from..` / `..to` of each pixel's N×N.
    pub samples_from: Option<u32>,
    pub samples_to: Option<u32>,
    /// One eye of a stereo pair (`-l`, `-r`), and the separation (`-E`).
    pub eye: Option<Eye>,
    pub eye_separation: Option<f32>,
    /// The animation's frame count and first frame (`-N`, `-A`).
    pub frames: Option<u32>,
    pub first_frame: Option<u32>,
    /// The frame to render; `None`: the first.
    pub frame: Option<u32>,
    /// Worker threads; 0: one per core.
    pub threads: usize,
    /// `None`: contrast refinement if the scene has `contrast`, else uniform.
    pub mode: Option<Mode>,
    /// How often the checkpoint sink gets the film so far.
    pub checkpoint_every: Duration,
    /// Refuse renders needing more memory than this; `None`: half the
    /// machine's physical memory.
    pub max_memory: Option<u64>,
    /// Per-pixel variables to keep in the film beside the colour (every mode).
    pub aovs: Vec<Aov>,
}

impl Default for RenderOptions {
    fn default() -> RenderOptions {
        RenderOptions {
            size: None,
            samples: None,
            preview: false,
            toggle_jitter: false,
            max_depth: None,
            shadows: true,
            seed: 0,
            sampler: SamplerKind::Stratified,
            filter: None,
            filter_width: None,
            light_samples: None,
            texture_filter: None,
            crop: None,
            window: None,
            crop_fractions: None,
            samples_from: None,
            samples_to: None,
            eye: None,
            eye_separation: None,
            frames: None,
            first_frame: None,
            frame: None,
            threads: 0,
            mode: None,
            checkpoint_every: Duration::from_secs(60),
            max_memory: None,
            aovs: Vec::new(),
        }
    }
}

/// `RAYON_NUM_THREADS` sizes every pool started without a number of threads
/// (the scene build's, a render's at `threads: 0`): held to
/// [`MAX_THREADS`](crate::render::MAX_THREADS) as `--threads` is (100 000
/// hung the start). A value rayon does not read as a number it ignores, and
/// so does this.
pub fn check_thread_environment() -> crate::Result<()> {
    let most = crate::render::MAX_THREADS;
    let asked = std::env::var_os("RAYON_NUM_THREADS")
        .and_then(|value| value.to_str().and_then(|v| v.parse::<usize>().ok()));
    match asked {
        Some(n) if n > most => Err(crate::Error::Usage(format!(
            "RAYON_NUM_THREADS={n} is out of range (0 to {most})"
        ))),
        _ => Ok(()),
    }
}

/// Starts the shared pool of worker threads (the scene build's) now, for a
/// process that has not used it yet: a pool that cannot start (threads
/// refused, `RUST_MIN_STACK` beyond memory) is an error here, not a panic at
/// its first use.
pub fn start_worker_threads() -> crate::Result<()> {
    check_thread_environment()?;
    rayon::ThreadPoolBuilder::new()
        .stack_size(crate::render::ray_tree_stack())
        .build_global()
        .map_err(|e| crate::Error::Usage(format!("cannot start the worker threads: {e}")))?;
    crate::render::SHARED_POOL_HOLDS_RAY_TREES.store(true, std::sync::atomic::Ordering::Release);
    Ok(())
}
