//! Scenes and renders: `stochray.load`, `stochray.render`,
//! `stochray.render_film` and the `Scene` they share, all on the library's
//! render job (`stochray::job`). This file only maps Python arguments onto
//! [`RenderOptions`].

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use numpy::PyArray3;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use stochray::job::{self, JobHooks, LoadedScene, Mode, RenderOptions, RenderResult, SceneSource};
use stochray::lang::{MAX_DEPTH, MAX_FRAMES, MAX_SAMPLES};
use stochray::render::{Eye, FilterKind, Region, MAX_THREADS};
use stochray::sampling::SamplerKind;
use stochray::scene::description::TextureFilter;

use crate::errors::to_py_err;
use crate::film::Film;
use crate::image::to_numpy;
use crate::wait::run_interruptible;

/// What error messages call a scene given as text.
const TEXT_SCENE_NAME: &str = "<string>";

/// A parsed scene: renders any number of times, with any options, without
/// reading its files again (the built scene is also kept while the options
/// that shape it — size, samples, depth — stay the same).
#[pyclass(module = "stochray", frozen)]
pub struct Scene {
    loaded: Arc<LoadedScene>,
    name: String,
}

#[pymethods]
impl Scene {
    /// render(**options)
    /// --
    ///
    /// Renders the scene: a float32 array (height, width, 3), linear RGB,
    /// row 0 at the top. See `stochray.render` for the options.
    #[pyo3(signature = (*, progress = None, **options))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        progress: Option<&Bound<'py, PyAny>>,
        options: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let options = render_options(options, false)?.0;
        let result = render_loaded(py, &self.loaded, &options, progress)?;
        Ok(to_numpy(py, &result.image))
    }

    /// render_film(**options)
    /// --
    ///
    /// Renders the scene into a `Film` (exact sample sums, to merge with other
    /// parts). See `stochray.render` for the options.
    #[pyo3(signature = (*, progress = None, **options))]
    fn render_film(
        &self,
        py: Python<'_>,
        progress: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Film> {
        let options = render_options(options, false)?.0;
        let result = render_loaded(py, &self.loaded, &options, progress)?;
        Ok(film_of(result))
    }

    /// The image size the scene asks for, (width, height).
    #[getter]
    fn size(&self) -> (u32, u32) {
        let description = self.loaded.description();
        (description.render.width, description.render.height)
    }

    /// N of the scene's N×N samples per pixel.
    #[getter]
    fn samples_per_axis(&self) -> u32 {
        self.loaded.description().render.samples
    }

    /// The scene's warnings (problems that do not stop a render), as lines
    /// `file:line:col: warning: ...`.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.loaded
            .warnings()
            .iter()
            .map(ToString::to_string)
            .collect()
    }

    /// Every file the scene was read from: the scene file and its includes.
    #[getter]
    fn sources(&self) -> Vec<PathBuf> {
        self.loaded.sources().to_vec()
    }

    /// Every file the scene's build reads (image textures, colour maps, height
    /// fields, meshes), as the scene names them resolved against its folder:
    /// with `sources`, what a machine without this file system needs.
    #[getter]
    fn data_files(&self) -> Vec<PathBuf> {
        let description = self.loaded.description();
        description
            .input_files()
            .into_iter()
            .map(|f| f.path)
            .collect()
    }

    fn __repr__(&self) -> String {
        let (width, height) = self.size();
        format!("<stochray.Scene {} {width}x{height}>", self.name)
    }
}

/// load(scene, defines=None)
/// --
///
/// Reads a scene once, to render it many times: `scene` is a path (`str` or
/// `os.PathLike`) or `.ray` text (a `str` containing a newline); `defines`
/// are preprocessor macros set before it is read (`{"NAME": value}`, or a
/// list of `"NAME=VALUE"` / `"NAME"` strings, as cpp's `-D`). A parse error
/// raises `SceneError` (a `ValueError`) with `file`, `line`, `column`; a
/// missing file `OSError`.
#[pyfunction]
#[pyo3(signature = (scene, defines = None))]
pub fn load(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    defines: Option<&Bound<'_, PyAny>>,
) -> PyResult<Scene> {
    let source = scene_source(scene)?;
    let defines = defines
        .map(macro_definitions)
        .transpose()?
        .unwrap_or_default();
    let name = match &source {
        SceneSource::Path(path) => path.display().to_string(),
        SceneSource::Text { name, .. } => name.clone(),
    };
    let loaded = py
        .detach(|| job::load(&source, &defines))
        .map_err(to_py_err)?;
    Ok(Scene {
        loaded: Arc::new(loaded),
        name,
    })
}

/// render(scene, *, progress=None, **options)
/// --
///
/// Renders `scene` — a `Scene` from `load`, a path (`str` or `os.PathLike`),
/// or `.ray` text (a `str` containing a newline) — and returns the image: a
/// float32 array (height, width, 3), linear RGB, row 0 at the top (only the
/// crop or window's pixels when one is set).
///
/// Options (all keywords; None or absent: the scene's setting, else the
/// command line's default):
///   spp: samples per pixel, a square N*N (`-S N`);
///   size: (width, height) (`-R`); max_depth (`-D`);
///   crop: (x0, x1, y0, y1) pixels x0 <= x < x1, y0 <= y < y1 from the top;
///   window: Rayshade's (xmin, xmax, ymin, ymax), y from the top (`-W`);
///   sample_range: (from, to), samples from <= i < to of each pixel's N*N;
///   seed (default 0); threads (default 0: every core);
///   defines: macros, as for `load` (not with a `Scene`);
///   time: seconds (a float) of a converging render's budget (`--time`);
///   target_error: relative error each pixel samples down to;
///   mean_spp, max_spp: a converging render's budget and cap;
///   sampler: "stratified", "independent" or "sobol";
///   filter: "box", "gaussian" or "mitchell"; filter_width: pixels;
///   light_samples: shadow rays per hit with many lights (0: every light);
///   texture_filter: "nearest", "bilinear", "trilinear" or "ewa";
///   shadows: False for no shadow rays (`-n`); preview: True for one
///   centred sample per pixel (`-p`); eye: "left" or "right", with
///   eye_separation (`-l`, `-r`, `-E`); frame: the animation frame.
///
/// `progress(done, total)`, if given, is called every 0.1 s and at the end
/// with the pixels finished so far, from the calling thread; an exception it
/// raises stops the render and propagates. The interpreter is released while
/// rendering; Ctrl-C stops the render within about a tenth of a second plus
/// the samples in flight, raising KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scene, *, progress = None, **options))]
pub fn render<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    progress: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let result = render_any(py, scene, progress, options)?;
    Ok(to_numpy(py, &result.image))
}

/// render_film(scene, *, progress=None, **options)
/// --
///
/// Like `render`, but returns the `Film`: the exact sums of the samples, which
/// `stochray.merge` adds to other parts (crops, sample ranges) of the same
/// render, and which pickles to send between processes.
#[pyfunction]
#[pyo3(signature = (scene, *, progress = None, **options))]
pub fn render_film<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    progress: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Film> {
    Ok(film_of(render_any(py, scene, progress, options)?))
}

fn film_of(result: RenderResult) -> Film {
    Film {
        film: result.film,
        info: result.part,
        rays: result.stats.total(),
    }
}

/// Renders a `Scene`, a path or scene text with `options`.
fn render_any(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    progress: Option<&Bound<'_, PyAny>>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<RenderResult> {
    if let Ok(scene) = scene.cast::<Scene>() {
        let options = render_options(options, false)?.0;
        return render_loaded(py, &scene.get().loaded, &options, progress);
    }
    let source = scene_source(scene)?;
    let (options, defines) = render_options(options, true)?;
    let loaded = py
        .detach(|| job::parse(&source, &parse_options(defines)))
        .map_err(to_py_err)?;
    render_loaded(py, &loaded, &options, progress)
}

fn parse_options(defines: Vec<(String, String)>) -> stochray::lang::ParseOptions {
    stochray::lang::ParseOptions {
        defines,
        include_dirs: Vec::new(),
    }
}

/// Renders on a thread of its own, the interpreter released, Ctrl-C and the
/// progress callback served from this thread.
fn render_loaded(
    py: Python<'_>,
    loaded: &LoadedScene,
    options: &RenderOptions,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<RenderResult> {
    run_interruptible(py, progress, |cancel, done| {
        let report = |p: &stochray::render::Progress| done.report(p.pixels_done, p.pixels_total);
        let hooks = JobHooks {
            progress: Some(&report),
            cancel: Some(cancel),
            ..JobHooks::default()
        };
        loaded.render(options, &hooks)
    })
}

/// A path (`os.PathLike`, or a `str` without a newline) or scene text (a
/// `str` with one): scene text always has more than one line, a path never.
fn scene_source(scene: &Bound<'_, PyAny>) -> PyResult<SceneSource> {
    if scene.is_instance_of::<PyString>() {
        let text: String = scene.extract()?;
        if text.contains('\n') {
            return Ok(SceneSource::Text {
                name: TEXT_SCENE_NAME.to_string(),
                text,
            });
        }
    }
    match scene.extract::<PathBuf>() {
        Ok(path) => Ok(SceneSource::Path(path)),
        Err(_) => Err(PyTypeError::new_err(format!(
            "a scene is a stochray.Scene, a path or .ray text (a str with a newline), not {}",
            scene.get_type().name()?
        ))),
    }
}

/// `{"NAME": value}` (value as `str(value)`) or `["NAME=VALUE", "NAME"]`.
fn macro_definitions(defines: &Bound<'_, PyAny>) -> PyResult<Vec<(String, String)>> {
    if let Ok(dict) = defines.cast::<PyDict>() {
        return dict
            .iter()
            .map(|(name, value)| Ok((name.extract()?, value.str()?.extract::<String>()?)))
            .collect();
    }
    let mut options = stochray::lang::ParseOptions::default();
    for definition in defines.try_iter()? {
        options.define(&definition?.extract::<String>()?);
    }
    Ok(options.defines)
}

/// The option names `render` understands, for the message about any other.
const OPTION_NAMES: [&str; 23] = [
    "spp",
    "size",
    "max_depth",
    "crop",
    "window",
    "sample_range",
    "seed",
    "threads",
    "defines",
    "time",
    "target_error",
    "mean_spp",
    "max_spp",
    "sampler",
    "filter",
    "filter_width",
    "light_samples",
    "texture_filter",
    "shadows",
    "preview",
    "eye",
    "eye_separation",
    "frame",
];

/// The render options of `render`'s keywords, and the macros (only where
/// `defines_allowed`: a loaded scene has been read already).
fn render_options(
    options: Option<&Bound<'_, PyDict>>,
    defines_allowed: bool,
) -> PyResult<(RenderOptions, Vec<(String, String)>)> {
    let mut o = RenderOptions::default();
    let mut defines = Vec::new();
    let (mut target_error, mut time, mut mean_spp, mut max_spp) = (None, None, None, None);
    for (key, value) in options.into_iter().flat_map(|d| d.iter()) {
        let key: String = key.extract()?;
        if value.is_none() {
            continue;
        }
        match key.as_str() {
            "spp" => o.samples = Some(samples_per_axis(value.extract()?)?),
            "size" => o.size = Some(value.extract()?),
            "max_depth" => o.max_depth = Some(at_most("max_depth", value.extract()?, MAX_DEPTH)?),
            "crop" => {
                let (x0, x1, y0, y1) = value.extract()?;
                o.crop = Some(Region { x0, x1, y0, y1 });
            }
            "window" => {
                let (x0, x1, y0, y1) = value.extract()?;
                o.window = Some([x0, x1, y0, y1]);
            }
            "sample_range" => {
                let (from, to) = value.extract()?;
                (o.samples_from, o.samples_to) = (Some(from), Some(to));
            }
            "seed" => o.seed = value.extract()?,
            "threads" => o.threads = at_most("threads", value.extract()?, MAX_THREADS)?,
            "defines" if defines_allowed => defines = macro_definitions(&value)?,
            "defines" => {
                return Err(PyValueError::new_err(
                    "a loaded Scene has been read already: give defines to stochray.load",
                ))
            }
            "time" => time = Some(seconds(value.extract()?)?),
            "target_error" => target_error = Some(value.extract()?),
            "mean_spp" => mean_spp = Some(value.extract()?),
            "max_spp" => max_spp = Some(value.extract()?),
            "sampler" => o.sampler = sampler(&value.extract::<String>()?)?,
            "filter" => o.filter = Some(filter(&value.extract::<String>()?)?),
            "filter_width" => o.filter_width = Some(value.extract()?),
            "light_samples" => o.light_samples = Some(value.extract()?),
            "texture_filter" => {
                o.texture_filter = Some(texture_filter(&value.extract::<String>()?)?)
            }
            "shadows" => o.shadows = value.extract()?,
            "preview" => o.preview = value.extract()?,
            "eye" => o.eye = Some(eye(&value.extract::<String>()?)?),
            "eye_separation" => o.eye_separation = Some(value.extract()?),
            "frame" => o.frame = Some(at_most("frame", value.extract()?, MAX_FRAMES)?),
            other => {
                return Err(PyTypeError::new_err(format!(
                    "unknown render option '{other}' (known: {})",
                    OPTION_NAMES.join(", ")
                )))
            }
        }
    }
    if target_error.is_some() || time.is_some() || mean_spp.is_some() || max_spp.is_some() {
        o.mode = Some(Mode::Converge {
            target_error,
            time,
            mean_spp,
            max_spp,
        });
    }
    Ok((o, defines))
}

/// N of N×N for `spp` samples per pixel, which must be a square of at most
/// the command line's `-S` limit.
fn samples_per_axis(spp: u32) -> PyResult<u32> {
    let n = (f64::from(spp).sqrt().round()) as u32;
    if spp == 0 || u64::from(n) * u64::from(n) != u64::from(spp) {
        return Err(PyValueError::new_err(format!(
            "spp {spp} is not a square: stochray takes N*N samples per pixel (1, 4, 9, 16, ...)"
        )));
    }
    at_most("spp per axis", n, MAX_SAMPLES)
}

/// `value` if it is at most `most` (the command line's limit for the same
/// option: a larger one would crash or hang the render, or is a typo).
fn at_most<T: PartialOrd + std::fmt::Display>(option: &str, value: T, most: T) -> PyResult<T> {
    if value <= most {
        Ok(value)
    } else {
        Err(PyValueError::new_err(format!(
            "{option} {value} is out of range (at most {most})"
        )))
    }
}

fn seconds(value: f64) -> PyResult<Duration> {
    Duration::try_from_secs_f64(value)
        .ok()
        .filter(|d| !d.is_zero())
        .ok_or_else(|| {
            // `{:?}`: 1e-300, where `{}` wrote its 300 zeros out.
            PyValueError::new_err(format!(
                "time {value:?} must be a positive number of seconds (at least 1 ns)"
            ))
        })
}

fn choice<T: Copy>(what: &str, name: &str, choices: &[(&str, T)]) -> PyResult<T> {
    choices
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, value)| *value)
        .ok_or_else(|| {
            let names: Vec<_> = choices.iter().map(|(n, _)| format!("'{n}'")).collect();
            PyValueError::new_err(format!(
                "unknown {what} '{name}' (known: {})",
                names.join(", ")
            ))
        })
}

fn sampler(name: &str) -> PyResult<SamplerKind> {
    choice(
        "sampler",
        name,
        &[
            ("stratified", SamplerKind::Stratified),
            ("independent", SamplerKind::Independent),
            ("sobol", SamplerKind::Sobol),
        ],
    )
}

fn filter(name: &str) -> PyResult<FilterKind> {
    choice(
        "filter",
        name,
        &[
            ("box", FilterKind::Box),
            ("gaussian", FilterKind::Gaussian),
            ("mitchell", FilterKind::Mitchell),
        ],
    )
}

fn texture_filter(name: &str) -> PyResult<TextureFilter> {
    choice(
        "texture filter",
        name,
        &[
            ("nearest", TextureFilter::Nearest),
            ("bilinear", TextureFilter::Bilinear),
            ("trilinear", TextureFilter::Trilinear),
            ("ewa", TextureFilter::Ewa),
        ],
    )
}

fn eye(name: &str) -> PyResult<Eye> {
    choice("eye", name, &[("left", Eye::Left), ("right", Eye::Right)])
}
