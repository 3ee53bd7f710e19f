//! One render job: a scene (a file or its text), macros, and every render
//! option, turned into an image. The command line, a language binding or a
//! distributed worker all render through here: [`load`] parses a scene once,
//! [`LoadedScene::render`] applies the options (size, samples, window, stereo
//! eye, mode, ...), guards memory, builds the scene (kept while the options
//! that shape it stay the same) and runs the mode's driver with the caller's
//! hooks for progress, cancellation and checkpoints.

mod memory;
mod options;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, RwLock, RwLockReadGuard};

use serde::{Deserialize, Serialize};

pub use memory::{bytes_text, default_memory_limit};
pub use options::{check_thread_environment, start_worker_threads, Mode, RenderOptions};

use crate::error::{Error, Result, Warning};
use crate::image_io::{PartInfo, RgbImage};
use crate::lang::ParseOptions;
use crate::light::LightSamples;
use crate::math::Color;
use crate::render::{
    AovImages, ConvergeTarget, Film, FilterKind, PixelFilter, Progress, Region, RenderConfig,
    RenderHooks,
};
use crate::sampling::SamplerKind;
use crate::scene::animation::FrameTime;
use crate::scene::description::{
    AnimationSettings, CameraDesc, ImageOptions, RenderSettings, SceneDescription,
};
use crate::scene::{Fingerprint, Scene};
use crate::shading::RayStats;

/// Where a scene comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SceneSource {
    /// A `.ray` file; includes and textures resolve against its folder.
    Path(PathBuf),
    /// Scene text; `name` is what messages call it. Relative file names
    /// resolve against the current folder.
    Text { name: String, text: String },
}

/// A whole render request: the scene, macros defined before it is read
/// (cpp's `-D NAME=VALUE`), and the options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderJob {
    pub scene: SceneSource,
    pub defines: Vec<(String, String)>,
    pub options: RenderOptions,
}

/// Receives the film so far and what it is a part of, for a checkpoint.
pub type CheckpointSink<'a> = &'a (dyn Fn(&Film, &PartInfo) + Sync);

/// Hooks into a running render, all optional (`JobHooks::default()`: none).
#[derive(Clone, Copy, Default)]
pub struct JobHooks<'a> {
    /// Called from worker threads as the render advances.
    pub progress: Option<&'a (dyn Fn(&Progress) + Sync)>,
    /// When set, the render stops soon and returns what it has
    /// ([`RenderResult::complete`] false).
    pub cancel: Option<&'a AtomicBool>,
    /// Called with the film so far at most once per
    /// [`RenderOptions::checkpoint_every`].
    pub checkpoint: Option<CheckpointSink<'a>>,
    /// Called with the film so far at most once per the interval, for a live
    /// preview (every mode; `contrast` after each round of refinement).
    pub snapshot: Option<(SnapshotSink<'a>, std::time::Duration)>,
}

/// Receives the film so far, for a live preview.
pub type SnapshotSink<'a> = &'a (dyn Fn(&Film) + Sync);

/// What a render made.
pub struct RenderResult {
    /// The samples: sums, counts and filter weights (a part to merge).
    pub film: Film,
    /// The region's pixels (the whole frame without a crop or window), linear
    /// RGB, top row first.
    pub image: RgbImage,
    pub stats: RayStats,
    /// The pixels rendered.
    pub region: Region,
    /// What the film is a part of (write it beside the film to merge or resume).
    pub part: PartInfo,
    /// False if the cancel flag stopped the render.
    pub complete: bool,
    /// Pixels that met a converging render's target error.
    pub converged_pixels: Option<u64>,
    /// The [`RenderOptions::aovs`] asked for, of the region (none if empty).
    pub aovs: Option<AovImages>,
}

/// A checkpoint to continue from: its film and what it recorded.
pub struct Resume {
    pub film: Film,
    pub part: PartInfo,
}

/// A parsed scene that renders any number of times without being read again.
pub struct LoadedScene {
    /// Written only while a build or fingerprint swaps the options' settings
    /// in (and out again), so the objects are never copied.
    description: RwLock<SceneDescription>,
    sources: Vec<PathBuf>,
    built: Mutex<Option<Built>>,
    /// The digests of the scene's files: the scene file and its includes
    /// hashed as the parser read them, the others at the first fingerprint.
    digests: Mutex<crate::scene::FileDigests>,
}

/// The last build, kept while the options that shape the scene stay the same.
struct Built {
    settings: SceneSettings,
    scene: Arc<Scene>,
    warnings: Vec<Warning>,
    /// The last fingerprint: (the sampling options' text, the fingerprint).
    fingerprint: Option<(String, Fingerprint)>,
}

/// The parts of the description the options change.
#[derive(Clone, Debug, PartialEq)]
struct SceneSettings {
    camera: CameraDesc,
    render: RenderSettings,
    image: ImageOptions,
    animation: AnimationSettings,
    frame: Option<u32>,
}

/// A mode with everything it needs resolved.
enum Driver {
    Uniform,
    Contrast(Color),
    Converge(ConvergeTarget),
}

/// A converging render's samples have footprints of at most pixel / 8: a
/// scene's N is what its uniform render prefilters textures by, and a
/// converging render gives the noisy pixels many more than N² samples, which
/// with a small N (Rayshade's default is 3) would blur textures by a third of
/// a pixel. With N ≥ 8 the blur beyond the pixel's box is at most 1/8 pixel,
/// and the image converges to what a uniform render of the scene's own N
/// (if ≥ 8) converges to. (It used to be raised to √max-spp, 64: footprints
/// so sharp that minified textures carried more noise per sample than the
/// budget could remove — FLIP 14–18% worse than uniform sampling on the
/// frosted seed scenes at 64 spp.)
const CONVERGE_MIN_FOOTPRINT_N: u32 = 8;

/// The most samples a converging pixel may be given.
const MAX_CONVERGE_SPP: u32 = 1 << 24;

/// Parses and builds `source` with `defines`; parse errors carry file:line:col.
pub fn load(source: &SceneSource, defines: &[(String, String)]) -> Result<LoadedScene> {
    let options = ParseOptions {
        defines: defines.to_vec(),
        include_dirs: Vec::new(),
    };
    let loaded = parse(source, &options)?;
    loaded.scene(&RenderOptions::default())?;
    Ok(loaded)
}

/// Parses `source` (the build waits for the first render, which knows the
/// options that shape it).
pub fn parse(source: &SceneSource, options: &ParseOptions) -> Result<LoadedScene> {
    check_thread_environment()?;
    let mut digests = crate::scene::FileDigests::default();
    let (description, sources) = match source {
        // A model alone (.obj, .ply): framed by a default camera and light.
        SceneSource::Path(path) if crate::scene::model::is_mesh_file(path) => (
            crate::scene::model::describe_mesh_file(path)?,
            vec![path.clone()],
        ),
        SceneSource::Path(path) => {
            let (description, sources) = crate::lang::parse_file_listing_sources(path, options)
                .map_err(|e| match e {
                    // The scene file itself is the caller's input.
                    Error::File { path, message } => Error::Input { path, message },
                    e => e,
                })?;
            (description, hashed_as_read(sources, &mut digests))
        }
        SceneSource::Text { name, text } => {
            let (description, sources) =
                crate::lang::parse_str_listing_sources(text, name, Path::new(""), options)?;
            (description, hashed_as_read(sources, &mut digests))
        }
    };
    Ok(LoadedScene {
        description: RwLock::new(description),
        sources,
        built: Mutex::new(None),
        digests: Mutex::new(digests),
    })
}

/// The files the parser read, their hashes (taken as they were read) kept in
/// `digests` for the fingerprint.
fn hashed_as_read(
    sources: Vec<(PathBuf, blake3::Hash)>,
    digests: &mut crate::scene::FileDigests,
) -> Vec<PathBuf> {
    for (path, hash) in &sources {
        digests.insert_hash(path, hash);
    }
    sources.into_iter().map(|(path, _)| path).collect()
}

/// Loads the job's scene and renders it.
pub fn run(job: &RenderJob, hooks: &JobHooks) -> Result<RenderResult> {
    let options = ParseOptions {
        defines: job.defines.clone(),
        include_dirs: Vec::new(),
    };
    parse(&job.scene, &options)?.render(&job.options, hooks)
}

impl LoadedScene {
    /// A scene built in code (no `.ray` text), ready to render like a loaded
    /// one; it is built once here, so what the builder refuses is an error
    /// now. Files it names (textures, meshes) are read relative to the
    /// current folder unless absolute.
    pub fn from_description(description: SceneDescription) -> Result<LoadedScene> {
        let loaded = LoadedScene {
            description: RwLock::new(description),
            sources: Vec::new(),
            built: Mutex::new(None),
            digests: Mutex::default(),
        };
        loaded.scene(&RenderOptions::default())?;
        Ok(loaded)
    }

    /// The scene as read (before any option is applied).
    pub fn description(&self) -> RwLockReadGuard<'_, SceneDescription> {
        self.description
            .read()
            .expect("no thread panics holding the description")
    }

    /// Every file the preprocessor read: the scene (when it is a file) and
    /// its includes.
    pub fn sources(&self) -> &[PathBuf] {
        &self.sources
    }

    /// The parser's warnings and the last build's.
    pub fn warnings(&self) -> Vec<Warning> {
        let mut warnings = self.description().warnings.clone();
        if let Some(built) = self
            .built
            .lock()
            .expect("no panics holding the build")
            .as_ref()
        {
            warnings.extend(built.warnings.iter().cloned());
        }
        warnings
    }

    /// The frames an animation renders with `options` (one for a still).
    pub fn frame_times(&self, options: &RenderOptions) -> Result<Vec<FrameTime>> {
        let settings = self.settings(options)?;
        Ok(settings.animation.frame_times().collect())
    }

    /// The built scene for `options`, and the build's warnings: built at the
    /// first call, kept while the options that shape it stay the same. The
    /// memory guard runs first.
    pub fn scene(&self, options: &RenderOptions) -> Result<(Arc<Scene>, Vec<Warning>)> {
        let (mut settings, driver) = self.settings_and_driver(options)?;
        if let Driver::Converge(_) = driver {
            raise_footprint(&mut settings, options);
        }
        self.built_scene(&settings, options)
    }

    fn built_scene(
        &self,
        settings: &SceneSettings,
        options: &RenderOptions,
    ) -> Result<(Arc<Scene>, Vec<Warning>)> {
        let mut built = self.built.lock().expect("no panics holding the build");
        if let Some(b) = built.as_ref().filter(|b| b.settings == *settings) {
            return Ok((b.scene.clone(), b.warnings.clone()));
        }
        // The film the render allocates: its region and the filter's margin.
        let (width, height) = (settings.render.width, settings.render.height);
        let frame = Region::full(width, height);
        let region = render_region(settings, options)?.unwrap_or(frame);
        let margin = pixel_filter(options, &settings.image)?.margin();
        let film = region.grown_within(margin, frame);
        memory::check_memory(
            &self.description(),
            (
                film.x1.saturating_sub(film.x0),
                film.y1.saturating_sub(film.y0),
            ),
            options.max_memory,
            !options.aovs.is_empty(),
        )?;
        let (scene, warnings) = self.with_settings(settings, |desc| match settings.frame {
            Some(n) => crate::scene::build_frame(desc, desc.animation.frame(n)),
            None => crate::scene::build(desc),
        })?;
        let scene = Arc::new(scene);
        *built = Some(Built {
            settings: settings.clone(),
            scene: scene.clone(),
            warnings: warnings.clone(),
            fingerprint: None,
        });
        Ok((scene, warnings))
    }

    /// The fingerprint of the description with `settings`, the files it
    /// reads and the sampling options `text`: what decides every sample's value.
    fn fingerprint(&self, settings: &SceneSettings, text: String) -> Result<Fingerprint> {
        let mut built = self.built.lock().expect("no panics holding the build");
        if let Some((known, print)) = built.as_ref().and_then(|b| b.fingerprint.as_ref()) {
            if *known == text {
                return Ok(print.clone());
            }
        }
        let print = self.with_settings(settings, |desc| {
            let mut digests = self.digests.lock().expect("no panics holding the digests");
            crate::scene::fingerprint_with(desc, &self.sources, &text, &mut digests)
        })?;
        if let Some(b) = built.as_mut().filter(|b| b.settings == *settings) {
            b.fingerprint = Some((text, print.clone()));
        }
        Ok(print)
    }

    /// Runs `f` on the description with `settings` in place of its own.
    fn with_settings<T>(
        &self,
        settings: &SceneSettings,
        f: impl FnOnce(&SceneDescription) -> T,
    ) -> T {
        let mut desc = self
            .description
            .write()
            .expect("no thread panics holding the description");
        let swap = |desc: &mut SceneDescription, s: &mut SceneSettings| {
            std::mem::swap(&mut desc.camera, &mut s.camera);
            std::mem::swap(&mut desc.render, &mut s.render);
            std::mem::swap(&mut desc.image, &mut s.image);
            std::mem::swap(&mut desc.animation, &mut s.animation);
        };
        let mut own = settings.clone();
        swap(&mut desc, &mut own);
        let result = f(&desc);
        swap(&mut desc, &mut own);
        result
    }

    /// The scene's settings with `options` applied.
    fn settings(&self, o: &RenderOptions) -> Result<SceneSettings> {
        let desc = self.description();
        let mut render = desc.render.clone();
        if let Some(n) = o.samples {
            render.samples = n;
        }
        if let Some((width, height)) = o.size {
            (render.width, render.height) = (width, height);
        }
        if let Some(depth) = o.max_depth {
            render.max_depth = depth;
        }
        if o.preview {
            render.samples = 1;
            render.jitter = false;
        }
        if o.toggle_jitter {
            render.jitter = !render.jitter;
        }
        let mut image = desc.image.clone();
        image.texture_filter = o
            .texture_filter
            .unwrap_or(crate::texture::TextureFilter::default_for(render.jitter));
        // A stereo eye: the camera moved by half the eye separation.
        let camera = match o.eye {
            Some(eye) => {
                let Some(separation) = o.eye_separation.or(desc.image.eyesep) else {
                    return Err(Error::Usage(
                        "stereo rendering (-l/-r) needs an eye separation: 'eyesep' in the scene or -E"
                            .into(),
                    ));
                };
                crate::render::stereo_camera(&desc.camera, separation, eye).map_err(Error::Usage)?
            }
            None => desc.camera.clone(),
        };
        let mut animation = desc.animation;
        if let Some(frames) = o.frames {
            if frames == 0 {
                return Err(Error::Usage("-N: at least one frame".into()));
            }
            animation.frames = frames;
        }
        if let Some(first) = o.first_frame {
            animation.first_frame = first;
        }
        Ok(SceneSettings {
            camera,
            render,
            image,
            animation,
            frame: o.frame,
        })
    }

    /// The settings and the mode's driver, with what the mode cannot combine
    /// with refused.
    fn settings_and_driver(&self, o: &RenderOptions) -> Result<(SceneSettings, Driver)> {
        let settings = self.settings(o)?;
        let scene_contrast = settings.image.contrast;
        let mode = o.mode.clone().unwrap_or(match scene_contrast {
            Some(_) => Mode::Contrast { threshold: None },
            None => Mode::Uniform,
        });
        let driver = match mode {
            Mode::Uniform => Driver::Uniform,
            Mode::Contrast { threshold } => {
                let Some(contrast) = threshold
                    .map(|[r, g, b]| Color::new(r, g, b))
                    .or(scene_contrast)
                else {
                    return Err(Error::Usage(
                        "adaptive refinement needs a contrast threshold (the scene's 'contrast')"
                            .into(),
                    ));
                };
                Driver::Contrast(contrast)
            }
            Mode::Converge {
                target_error,
                time,
                mean_spp,
                max_spp,
            } => {
                let clash = if o.preview {
                    Some("-p (the sample count is adaptive; use --max-spp)")
                } else if o.samples_from.is_some() || o.samples_to.is_some() {
                    Some("--samples-from/--samples-to")
                } else if scene_contrast.is_some() {
                    Some("the scene's 'contrast' (another adaptive mode)")
                } else if settings.animation.frames > 1 {
                    Some("an animation")
                } else {
                    None
                };
                if let Some(what) = clash {
                    return Err(Error::Usage(format!(
                        "--target-error/--time/--mean-spp cannot be combined with {what}"
                    )));
                }
                let max_spp = max_spp.unwrap_or(crate::render::DEFAULT_MAX_SPP);
                if !(8..=MAX_CONVERGE_SPP).contains(&max_spp) {
                    return Err(Error::Usage(format!(
                        "--max-spp {max_spp} must be between 8 and {MAX_CONVERGE_SPP}"
                    )));
                }
                Driver::Converge(ConvergeTarget {
                    relative_error: target_error.unwrap_or(0.0),
                    time_budget: time,
                    mean_spp,
                    max_spp,
                    ..ConvergeTarget::default()
                })
            }
        };
        Ok((settings, driver))
    }

    /// The pixel filter a render with `options` splats its samples with.
    pub fn pixel_filter(&self, options: &RenderOptions) -> Result<PixelFilter> {
        pixel_filter(options, &self.settings(options)?.image)
    }

    /// Renders with `options`.
    pub fn render(&self, options: &RenderOptions, hooks: &JobHooks) -> Result<RenderResult> {
        self.render_from(options, None, hooks)
    }

    /// Renders with `options`, continuing from `resume` (a checkpoint of the
    /// same scene and options) if given: the result is the one an
    /// uninterrupted render makes, bit for bit.
    pub fn render_from(
        &self,
        o: &RenderOptions,
        resume: Option<Resume>,
        hooks: &JobHooks,
    ) -> Result<RenderResult> {
        let (mut settings, driver) = self.settings_and_driver(o)?;
        if let Driver::Converge(_) = driver {
            raise_footprint(&mut settings, o);
        }
        let (width, height) = (settings.render.width, settings.render.height);
        let (scene, _) = self.built_scene(&settings, o)?;
        let n_total = scene.settings.samples * scene.settings.samples;
        let config = RenderConfig {
            threads: o.threads,
            seed: o.seed,
            sampler: match (&driver, o.sampler) {
                (Driver::Converge(_), SamplerKind::Stratified) => SamplerKind::Sobol,
                (_, sampler) => sampler,
            },
            shadows: o.shadows,
            region: render_region(&settings, o)?,
            sample_range: match (o.samples_from, o.samples_to) {
                (None, None) => None,
                (from, to) => Some((from.unwrap_or(0), to.unwrap_or(n_total))),
            },
            light_samples: o
                .light_samples
                .map_or(LightSamples::Automatic, LightSamples::from_count),
            filter: pixel_filter(o, &settings.image)?,
            aovs: !o.aovs.is_empty(),
        };
        let region = config.region.unwrap_or(Region::full(width, height));
        let mut sampling = format!(
            "seed {} sampler {:?} shadows {}",
            config.seed, config.sampler, config.shadows
        );
        // Without these options the fingerprint stays what it was.
        if let Some(k) = o.light_samples {
            sampling.push_str(&format!(" light-samples {k}"));
        }
        // The frame of an animation other than its first, which the
        // description alone renders (its time decides where things are).
        if let Some(frame) = settings
            .frame
            .filter(|&n| n != settings.animation.first_frame)
        {
            sampling.push_str(&format!(" frame {frame}"));
        }
        let print = self.fingerprint(&settings, sampling)?;
        let mut part = PartInfo {
            scene_hash: print.hash,
            width,
            height,
            samples_per_axis: scene.settings.samples,
            region,
            sample_range: config.sample_range.unwrap_or((0, n_total)),
            command: Vec::new(),
            seed: Some(config.seed),
            inputs: print.parts.clone(),
            sampling: vec![
                (
                    "sampler".into(),
                    format!("{:?}", config.sampler).to_lowercase(),
                ),
                (
                    "shadows".into(),
                    if config.shadows { "on" } else { "off" }.into(),
                ),
                (
                    "light-samples".into(),
                    o.light_samples
                        .map_or("automatic".into(), |k| k.to_string()),
                ),
            ],
        };
        let start = match resume {
            Some(Resume { film, part: saved }) => {
                if film.filter != config.filter {
                    return Err(Error::Usage(format!(
                        "the checkpoint was rendered with the {} filter, this render asks for {}; it cannot be resumed",
                        film.filter, config.filter
                    )));
                }
                if (saved.scene_hash, saved.region, saved.sample_range)
                    != (part.scene_hash, part.region, part.sample_range)
                {
                    let message = match changed_option(&saved, &part) {
                        Some(option) => format!("{option}; it cannot be resumed"),
                        None => format!(
                            "{} since the checkpoint was written; it cannot be resumed",
                            print
                                .what_changed_since(&saved.inputs)
                                .unwrap_or_else(|| "the scene or its options changed".into())
                        ),
                    };
                    return Err(Error::Usage(message));
                }
                part.command = saved.command;
                Some(film)
            }
            None => None,
        };
        let progress = |p: Progress| {
            if let Some(report) = hooks.progress {
                report(&p);
            }
        };
        let checkpoint = |film: &Film| {
            if let Some(sink) = hooks.checkpoint {
                sink(film, &part);
            }
        };
        let render_hooks = RenderHooks {
            progress: &progress,
            cancel: hooks.cancel,
            checkpoint: hooks.checkpoint.map(|_| {
                (
                    &checkpoint as crate::render::CheckpointFn,
                    o.checkpoint_every,
                )
            }),
            snapshot: hooks.snapshot,
        };
        let (out, converged_pixels) = match driver {
            Driver::Converge(target) => {
                let out = crate::render::render_converged_from(
                    &scene,
                    &config,
                    &target,
                    start,
                    &render_hooks,
                )?;
                (out.render, Some(out.converged_pixels))
            }
            Driver::Contrast(contrast) => {
                if hooks.checkpoint.is_some() || start.is_some() {
                    return Err(Error::Usage(
                        "'contrast' (adaptive refinement) cannot be checkpointed or resumed".into(),
                    ));
                }
                let out = crate::render::render_adaptive(&scene, &config, contrast, &render_hooks)?;
                (out, None)
            }
            Driver::Uniform => (
                crate::render::render_resumable(&scene, &config, start, &render_hooks)?,
                None,
            ),
        };
        let aovs = AovImages::from_film(&out.film, &o.aovs, &region);
        Ok(RenderResult {
            film: out.film,
            image: out.image,
            stats: out.stats,
            region,
            part,
            complete: out.complete,
            converged_pixels,
            aovs,
        })
    }
}

/// A converging render's N (its samples' footprint) is at least
/// [`CONVERGE_MIN_FOOTPRINT_N`] unless the options set it.
/// The option a resume changed, for its one-line refusal: "the checkpoint
/// was rendered at 160x120, this render asks for 80x60". `None` where those
/// the film records are the same (the scene or its files changed, or a film
/// of an older version records no sampling options: the fingerprint's parts
/// say which).
fn changed_option(saved: &PartInfo, now: &PartInfo) -> Option<String> {
    let region = |r: &Region| format!("x {}..{}, y {}..{}", r.x0, r.x1, r.y0, r.y1);
    let range = |(from, to): (u32, u32)| format!("{from}..{to}");
    let (was, is, option) = if (saved.width, saved.height) != (now.width, now.height) {
        (
            format!("{}x{}", saved.width, saved.height),
            format!("{}x{}", now.width, now.height),
            "the resolution (-R or the scene's screen)",
        )
    } else if saved.samples_per_axis != now.samples_per_axis {
        (
            format!("{}", saved.samples_per_axis),
            format!("{}", now.samples_per_axis),
            "the samples per axis (-S or the scene's samples)",
        )
    } else if saved.seed.is_some_and(|seed| Some(seed) != now.seed) {
        (
            format!("{}", saved.seed.unwrap_or_default()),
            format!("{}", now.seed.unwrap_or_default()),
            "the seed (--seed)",
        )
    } else if saved.region != now.region {
        (
            region(&saved.region),
            region(&now.region),
            "the region (--crop, -W, -X or the scene's window or crop)",
        )
    } else if saved.sample_range != now.sample_range {
        (
            range(saved.sample_range),
            range(now.sample_range),
            "the sample range (--samples-from/--samples-to)",
        )
    } else if let Some(((name, was), (_, is))) = saved
        .sampling
        .iter()
        .zip(&now.sampling)
        .find(|((a, was), (b, is))| a == b && was != is)
    {
        let option = match name.as_str() {
            "sampler" => "the sampler (--sampler)",
            "shadows" => "shadows (--no-shadows)",
            "light-samples" => "the light samples (--light-samples)",
            _ => "a sampling option",
        };
        (was.clone(), is.clone(), option)
    } else {
        return None;
    };
    Some(format!(
        "{option} changed: the checkpoint has {was}, this render asks for {is}"
    ))
}

fn raise_footprint(settings: &mut SceneSettings, o: &RenderOptions) {
    if o.samples.is_none() {
        settings.render.samples = settings.render.samples.max(CONVERGE_MIN_FOOTPRINT_N);
    }
}

/// The pixels a render with `o` covers: `--crop`, else the window and
/// Rayshade's crop, else (`None`) the whole frame.
fn render_region(settings: &SceneSettings, o: &RenderOptions) -> Result<Option<Region>> {
    if o.crop.is_some() {
        return Ok(o.crop);
    }
    let (width, height) = (settings.render.width, settings.render.height);
    match (
        o.window.or(settings.image.window),
        o.crop_fractions.or(settings.image.crop),
    ) {
        (None, None) => Ok(None),
        (window, crop) => crate::render::window_region(width, height, window, crop)
            .map(Some)
            .map_err(|message| {
                // The scene's own window (not overridden by the options) is
                // blamed where it is.
                match (&o.window, &settings.image.window_location) {
                    (None, Some(location)) => Error::scene(location, message),
                    _ => Error::Usage(message),
                }
            }),
    }
}

/// The filter of the options, else the scene's `filter` statement, else the box.
fn pixel_filter(o: &RenderOptions, image: &ImageOptions) -> Result<PixelFilter> {
    let (kind, scene_width) = match (o.filter, image.filter) {
        (Some(kind), _) => (kind, None),
        (None, Some(desc)) if desc.gaussian => (FilterKind::Gaussian, desc.width),
        (None, Some(desc)) => (FilterKind::Box, desc.width),
        (None, None) => (FilterKind::Box, None),
    };
    PixelFilter::new(kind, o.filter_width.or(scene_width)).map_err(Error::Usage)
}

#[cfg(test)]
mod tests;
