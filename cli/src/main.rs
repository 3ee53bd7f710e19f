//! `stochray`: the command line. Parses options (Rayshade's where they exist),
//! reads and builds the scene, renders with a progress bar, writes the image.
//! Exit codes: 0 ok, 1 render or write failed, 2 bad input or usage.

mod animation;
mod diff;
mod flip;
mod limits;
mod paths;
mod ssim;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use signal_hook::consts::{SIGINT, SIGTERM};

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use stochray::image_io::{merge_films, read_film, write_film, write_image, OutputFormat, PartInfo};
use stochray::render::{
    render_resumable, CheckpointFn, Film, FilterKind, PixelFilter, Progress, Region, RenderConfig,
    RenderHooks,
};
use stochray::sampling::SamplerKind;
use stochray::scene::description::TextureFilter;
use stochray::Error;

#[derive(Parser)]
#[command(
    name = "stochray",
    version,
    about = "A Cook-style distribution ray tracer for Rayshade 4.0 scene files",
    long_about = "stochray renders Rayshade 4.0 (.ray) scenes with distribution ray tracing: \
                  jittered supersampling, soft shadows, glossy reflection, frosted refraction \
                  and depth of field. Run `stochray render --help` for the render options."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a Rayshade scene file to an image.
    Render(Box<RenderArgs>),
    /// Combine film files (EXR parts rendered with --crop or --samples-from/-to)
    /// into the image one render would have made, byte for byte.
    Merge {
        /// The parts: EXR files written by `stochray render -o PART.exr`.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// The merged image; format by extension.
        #[arg(short = 'o', long = "output", value_name = "FILE")]
        output: PathBuf,
        /// Display gamma for 8-bit output.
        #[arg(short = 'G', long = "gamma", default_value_t = 1.0)]
        gamma: f32,
    },
    /// Continue an interrupted render from its checkpoint, to the same image it
    /// would have made in one go.
    Resume {
        /// The checkpoint written by `render --checkpoint FILE`.
        checkpoint: PathBuf,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar and no summary line.
        #[arg(short = 'q', long = "quiet")]
        quiet: bool,
    },
    /// Compare an image with a reference: prints RMSE, relative MSE, PSNR and
    /// mean absolute error over all pixels and channels.
    Diff {
        /// The image to judge (any readable format).
        image: PathBuf,
        /// The reference, e.g. a converged EXR.
        reference: PathBuf,
        /// Also write a false-colour picture of the per-pixel error
        /// (black: none, white: four times the RMSE or more).
        #[arg(long, value_name = "OUT")]
        error_image: Option<PathBuf>,
        /// Measure only pixels X0 ≤ x < X1, Y0 ≤ y < Y1.
        #[arg(long, num_args = 4, value_names = ["X0", "X1", "Y0", "Y1"])]
        region: Option<Vec<u32>>,
        /// Measure only the pixels that are brighter than half in this image.
        #[arg(long, value_name = "FILE")]
        mask: Option<PathBuf>,
        /// Also print the FLIP perceptual error (0: indistinguishable, 1: as
        /// different as it gets), for a viewer at PPD pixels per degree
        /// (67: a 0.7 m wide 4K monitor seen from 0.7 m).
        #[arg(long, value_name = "PPD")]
        flip: Option<Option<f64>>,
    },
    /// Convert an image from one format to another (any format stochray reads
    /// to any it writes, by extension; a film EXR converts as its image).
    Convert {
        /// The image to read.
        input: PathBuf,
        /// The image to write; the format follows the extension.
        output: PathBuf,
        /// Display gamma for 8-bit output (`pixel = value^(1/GAMMA)`).
        #[arg(short = 'G', long = "gamma", default_value_t = 1.0)]
        gamma: f32,
    },
    /// Write a procedural texture image (used by the example scenes).
    Texture {
        /// Which texture to draw.
        #[arg(value_enum)]
        kind: TextureArg,
        /// Output image; the format follows the extension (.png, .ppm, .jpg, .exr).
        output: PathBuf,
        /// Width and height of the image in pixels.
        #[arg(long, default_value_t = 256)]
        size: u32,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum TextureArg {
    /// A brick wall: reddish bricks with light mortar.
    Brick,
}

#[derive(Clone, Copy, ValueEnum)]
enum SamplerArg {
    /// Cook's decorrelated jittered strata: each dimension its own N×N pattern.
    Stratified,
    /// Independent uniform random numbers (a baseline for comparisons).
    Independent,
    /// Owen-scrambled Sobol points, shuffled per dimension (best with N a power of two).
    Sobol,
}

#[derive(Clone, Copy, ValueEnum)]
enum FilterArg {
    /// Rayshade's default: each sample counts in its own pixel only.
    Box,
    /// Rayshade's Gaussian (σ = 1 pixel), width 1.8, falling to 0 at its edge.
    Gaussian,
    /// Mitchell–Netravali, B = C = 1/3, width 4: sharper, with small negative lobes.
    Mitchell,
}

#[derive(Clone, Copy, ValueEnum)]
enum TextureFilterArg {
    /// The texel under each sample; procedural textures point-sampled.
    Nearest,
    /// Bilinear on the full image (nearest for unsmoothed images), no mip-map.
    Bilinear,
    /// Mip-mapped by the footprint's longest extent.
    Trilinear,
    /// Elliptical weighted average over the anisotropic footprint.
    Ewa,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file (.ray), or a mesh (.obj, .ply) to render alone.
    scene: PathBuf,
    /// Output image; the format follows the extension: .png, .ppm, .jpg/.jpeg, .exr
    /// (linear float). Default: the scene's `outfile`, else SCENE.png.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    output: Option<PathBuf>,
    /// Same as -o (Rayshade's spelling).
    #[arg(short = 'O', value_name = "FILE", conflicts_with = "output")]
    rayshade_output: Option<PathBuf>,
    /// N×N jittered samples per pixel (overrides the scene's `samples`); in a
    /// converging render (--target-error/--time/--mean-spp) only the samples'
    /// texture footprint, pixel / N.
    #[arg(short = 'S', long = "samples", value_name = "N")]
    samples: Option<u32>,
    /// Image size in pixels (overrides the scene's `screen`).
    #[arg(short = 'R', long = "resolution", num_args = 2, value_names = ["X", "Y"])]
    resolution: Option<Vec<u32>>,
    /// Maximum ray-tree depth (overrides the scene's `maxdepth`).
    #[arg(short = 'D', long = "maxdepth", value_name = "DEPTH")]
    max_depth: Option<u32>,
    /// Preview: one sample per pixel, no jitter.
    #[arg(short = 'p', long = "preview")]
    preview: bool,
    /// Trace no shadow rays.
    #[arg(short = 'n', long = "no-shadows")]
    no_shadows: bool,
    /// Display gamma for 8-bit output: pixel = value^(1/GAMMA). EXR is always linear.
    #[arg(short = 'G', long = "gamma", default_value_t = 1.0)]
    gamma: f32,
    /// Worker threads (default: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Seed of every random pattern; the same seed gives the same image, byte for byte.
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// How the samples of each dimension are placed.
    #[arg(long, value_enum, default_value_t = SamplerArg::Stratified)]
    sampler: SamplerArg,
    /// Shadow rays per hit with many lights: K lights drawn by their expected
    /// contribution (unbiased); 0 traces every light. Default: every light up
    /// to 8 lights, else 4 drawn.
    #[arg(long, value_name = "K")]
    light_samples: Option<u32>,
    /// The pixel filter samples are weighted with (default: box).
    #[arg(long, value_enum, conflicts_with = "gaussian")]
    filter: Option<FilterArg>,
    /// The filter's support in pixels, edge to edge (default: box 1, gaussian
    /// 1.8, mitchell 4).
    #[arg(long, value_name = "W")]
    filter_width: Option<f32>,
    /// Rayshade's -g: the Gaussian filter (same as --filter gaussian).
    #[arg(short = 'g')]
    gaussian: bool,
    /// How textures are filtered by the ray footprint.
    #[arg(long, value_enum, default_value_t = TextureFilterArg::Trilinear)]
    texture_filter: TextureFilterArg,
    /// Render only pixels X0 ≤ x < X1, Y0 ≤ y < Y1 (a part to merge later).
    #[arg(long, num_args = 4, value_names = ["X0", "X1", "Y0", "Y1"])]
    crop: Option<Vec<u32>>,
    /// Render only samples FROM.. of each pixel's N×N (a pass to merge later).
    #[arg(long, value_name = "FROM")]
    samples_from: Option<u32>,
    /// Render only samples ..TO (exclusive) of each pixel's N×N.
    #[arg(long, value_name = "TO")]
    samples_to: Option<u32>,
    /// Write the film so far to FILE (an EXR) every --checkpoint-every, and on
    /// Ctrl-C or SIGTERM (then exit 130/143); `stochray resume FILE` continues.
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
    /// How often to write the checkpoint: 60s, 5m, 500ms, or seconds.
    #[arg(long, value_name = "DURATION", default_value = "60s", value_parser = parse_duration)]
    checkpoint_every: Duration,
    /// Refuse renders that would need more memory than this (e.g. 4G, 512M).
    /// Default: half of the machine's physical memory.
    #[arg(long, value_name = "SIZE", value_parser = parse_size)]
    max_memory: Option<u64>,
    /// No progress bar and no summary line.
    #[arg(short = 'q', long = "quiet")]
    quiet: bool,
    // ----- Rayshade's image options -----
    /// Rayshade's window: render only pixels XMIN..=XMAX, YMIN..=YMAX, with y
    /// counted from the bottom row (overrides the scene's `window`). The image
    /// written holds only those pixels.
    #[arg(short = 'W', num_args = 4, value_names = ["XMIN", "XMAX", "YMIN", "YMAX"],
          conflicts_with = "crop")]
    window: Option<Vec<u32>>,
    /// Rayshade's crop: render only these fractions of the window (overrides
    /// the scene's `crop`).
    #[arg(short = 'X', num_args = 4, value_names = ["LEFT", "RIGHT", "BOTTOM", "TOP"],
          allow_negative_numbers = true, conflicts_with = "crop")]
    crop_fractions: Option<Vec<f32>>,
    /// Render the left eye's view of a stereo pair (needs `eyesep` or -E).
    #[arg(short = 'l', conflicts_with = "right_eye")]
    left_eye: bool,
    /// Render the right eye's view of a stereo pair (needs `eyesep` or -E).
    #[arg(short = 'r')]
    right_eye: bool,
    /// Eye separation for -l/-r (overrides the scene's `eyesep`).
    #[arg(short = 'E', value_name = "SEP")]
    eyesep: Option<f32>,
    /// Toggle jittering of the samples (Rayshade's -j).
    #[arg(short = 'j')]
    toggle_jitter: bool,
    /// Print the scene's statistics (what was read and built) before rendering.
    #[arg(short = 'v', long = "verbose")]
    verbose: bool,
    /// Continue an interrupted render (Rayshade's -c): with --checkpoint FILE,
    /// start from FILE's film if it exists (as `stochray resume FILE` does),
    /// else from scratch.
    #[arg(short = 'c', requires = "checkpoint")]
    continue_render: bool,
    // ----- preprocessor (stochray's in-process cpp) -----
    /// Preprocessor arguments, as Rayshade passes them to cpp: -P "-DFOO=2 -Ibar".
    /// Only -D NAME[=VALUE] and -I DIR are understood. May be repeated.
    #[arg(short = 'P', value_name = "ARGS", allow_hyphen_values = true)]
    preprocessor_args: Vec<String>,
    /// Another folder to search for #include files (after the including file's own).
    #[arg(short = 'I', value_name = "DIR")]
    include_dirs: Vec<PathBuf>,
    /// Define a preprocessor macro, like cpp's -D (-D is Rayshade's maxdepth here).
    #[arg(long = "define", value_name = "NAME[=VALUE]")]
    defines: Vec<String>,
    // ----- animation -----
    /// Render this many frames (overrides the scene's `frames`); several frames
    /// go to numbered files: out.0000.png, out.0001.png, ...
    #[arg(short = 'N', long = "frames", value_name = "N")]
    frames: Option<u32>,
    /// The number of the first frame to render (Rayshade's -A).
    #[arg(short = 'A', long = "first-frame", value_name = "FRAME")]
    first_frame: Option<u32>,
    // ----- converging: sample each pixel until its error target is met -----
    /// Sample each pixel until the estimated relative error of its mean is below
    /// E (e.g. 0.01), in batches of 8 Sobol samples (see README).
    #[arg(long, value_name = "E")]
    target_error: Option<f32>,
    /// Wall-clock budget of a converging render (30s, 5m): samples go where
    /// they lower the image's error most until it runs out.
    #[arg(long = "time", value_name = "DURATION", value_parser = parse_duration)]
    time_budget: Option<Duration>,
    /// Spend N samples per pixel on average, each where it lowers the error
    /// most (as --time spends its time, but the same image on any machine).
    #[arg(long, value_name = "N")]
    mean_spp: Option<u32>,
    /// The most samples a pixel of a converging render gets (default 4096).
    #[arg(long, value_name = "N")]
    max_spp: Option<u32>,
    /// Extra images: `samples` writes each pixel's sample count beside the
    /// output as OUT.samples.exr (the counts) and OUT.samples.png (scaled so the
    /// largest count is white); `samples=FILE` writes FILE instead (counts in an
    /// .exr, scaled in any other format).
    #[arg(long, value_name = "samples[=FILE]")]
    aov: Vec<String>,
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

/// `--target-error`/`--time`/`--mean-spp`/`--max-spp`: the converging mode's
/// target, or `None` for an ordinary render. Refuses what it cannot combine.
/// The scene's N (whose pixel / N is each sample's ray-cone footprint, i.e. how
/// much textures are prefiltered) is kept, but raised to at least
/// [`CONVERGE_MIN_FOOTPRINT_N`]; `-S N` sets it exactly.
fn converge_target(
    args: &RenderArgs,
    desc: &mut stochray::scene::description::SceneDescription,
) -> Result<Option<stochray::render::ConvergeTarget>, Error> {
    if args.target_error.is_none() && args.time_budget.is_none() && args.mean_spp.is_none() {
        if args.max_spp.is_some() {
            return Err(Error::Usage(
                "--max-spp needs --target-error, --time or --mean-spp".into(),
            ));
        }
        return Ok(None);
    }
    let clash = if args.preview {
        Some("-p (the sample count is adaptive; use --max-spp)")
    } else if args.checkpoint.is_some() {
        Some("--checkpoint")
    } else if args.samples_from.is_some() || args.samples_to.is_some() {
        Some("--samples-from/--samples-to")
    } else if desc.image.contrast.is_some() {
        Some("the scene's 'contrast' (another adaptive mode)")
    } else if desc.animation.frames > 1 {
        Some("an animation")
    } else {
        None
    };
    if let Some(what) = clash {
        return Err(Error::Usage(format!(
            "--target-error/--time/--mean-spp cannot be combined with {what}"
        )));
    }
    let max_spp = args.max_spp.unwrap_or(stochray::render::DEFAULT_MAX_SPP);
    if !(8..=1 << 24).contains(&max_spp) {
        return Err(Error::Usage(format!(
            "--max-spp {max_spp} must be between 8 and {}",
            1 << 24
        )));
    }
    if args.samples.is_none() {
        desc.render.samples = desc.render.samples.max(CONVERGE_MIN_FOOTPRINT_N);
    }
    Ok(Some(stochray::render::ConvergeTarget {
        relative_error: args.target_error.unwrap_or(0.0),
        time_budget: args.time_budget,
        mean_spp: args.mean_spp,
        max_spp,
        ..stochray::render::ConvergeTarget::default()
    }))
}

/// Where `--aov samples[=FILE]` writes, or `None` without it.
fn samples_aov_paths(aovs: &[String], output: &Path) -> Result<Option<Vec<PathBuf>>, Error> {
    let mut paths = None;
    for aov in aovs {
        let (name, file) = match aov.split_once('=') {
            Some((name, file)) => (name, Some(PathBuf::from(file))),
            None => (aov.as_str(), None),
        };
        if name != "samples" {
            return Err(Error::Usage(format!(
                "unknown --aov '{name}' (the one there is: samples)"
            )));
        }
        let files = match file {
            Some(file) => {
                OutputFormat::from_path(&file)?;
                vec![file]
            }
            None => vec![
                output.with_extension("samples.exr"),
                output.with_extension("samples.png"),
            ],
        };
        paths = Some(files);
    }
    Ok(paths)
}

/// Writes the sample counts: as they are to an EXR, scaled to the largest
/// count (white) to 8-bit formats.
fn write_samples_aov(paths: &[PathBuf], film: &Film, region: &Region) -> Result<(), Error> {
    let counts = stochray::render::sample_count_image(film, region);
    for path in paths {
        if OutputFormat::from_path(path)? == OutputFormat::Exr {
            write_image(path, &counts, 1.0)?;
        } else {
            let most = counts.pixels.iter().map(|c| c.x).fold(1.0, f32::max);
            let mut scaled = counts.clone();
            for c in &mut scaled.pixels {
                *c = *c / most;
            }
            write_image(path, &scaled, 1.0)?;
        }
    }
    Ok(())
}

/// The preprocessor's `-D`/`-I` from `-P`, `-I` and `--define`, in that order.
fn parse_options(args: &RenderArgs) -> Result<stochray::lang::ParseOptions, Error> {
    let mut options = stochray::lang::ParseOptions::default();
    for words in &args.preprocessor_args {
        options.add_cpp_args(words)?;
    }
    options
        .include_dirs
        .extend(args.include_dirs.iter().cloned());
    for definition in &args.defines {
        options.define(definition);
    }
    Ok(options)
}

fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let (number, unit) = match t.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => t.split_at(i),
        None => (t, ""),
    };
    let value: f64 = number
        .parse()
        .map_err(|_| format!("'{text}' is not a size like 4G or 512M"))?;
    let scale = match unit
        .to_ascii_uppercase()
        .trim_end_matches("IB")
        .trim_end_matches('B')
    {
        "" => 1.0,
        "K" => 1024.0,
        "M" => 1024.0 * 1024.0,
        "G" => 1024.0 * 1024.0 * 1024.0,
        "T" => 1024.0f64.powi(4),
        _ => return Err(format!("unknown unit in '{text}' (use K, M, G or T)")),
    };
    let bytes = value * scale;
    if !(bytes.is_finite() && bytes >= 0.0) {
        return Err(format!("size '{text}' is out of range"));
    }
    Ok(bytes as u64)
}

/// Image textures decoded and mip-mapped, counted from their headers against
/// the memory `limit` (with `needed` already taken) before any is decoded.
fn check_texture_memory(
    files: &[stochray::scene::description::InputFile],
    needed: u64,
    limit: u64,
) -> Result<(), Error> {
    use stochray::scene::description::InputKind;
    let mut total = needed;
    for file in files.iter().filter(|f| f.kind == InputKind::Image) {
        let Some((width, height)) = stochray::image_io::image_dimensions(&file.path) else {
            continue;
        };
        total = total.saturating_add(stochray::image_io::decoded_image_bytes(width, height));
        if total > limit {
            return Err(Error::Usage(format!(
                "{}: a {width}x{height} image texture; decoded and mip-mapped with the rest of the render it needs about {}, more than the limit of {} (see --max-memory)",
                file.path.display(),
                bytes_text(total),
                bytes_text(limit)
            )));
        }
    }
    Ok(())
}

/// Half the physical memory (from /proc/meminfo), or 8 GiB where that is
/// unknown; under an address-space limit (`ulimit -v`), at most three
/// quarters of it (the rest is for code, stacks and allocator slack).
fn default_memory_limit() -> u64 {
    let physical = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|info| {
            let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib * 1024 / 2)
        })
        .unwrap_or(8 << 30);
    match stochray::files::address_space_limit() {
        Some(cap) => physical.min(cap / 4 * 3),
        None => physical,
    }
}

/// "1.5 GiB"-style sizes for messages.
fn bytes_text(bytes: u64) -> String {
    let gib = bytes as f64 / f64::from(1u32 << 30);
    if gib >= 1.0 {
        format!("{gib:.1} GiB")
    } else if bytes >= 1 << 20 {
        format!("{:.0} MiB", bytes as f64 / f64::from(1u32 << 20))
    } else {
        format!("{:.0} KiB", bytes as f64 / 1024.0)
    }
}

fn parse_duration(text: &str) -> Result<Duration, String> {
    let (number, unit) = match text.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => text.split_at(i),
        None => (text, "s"),
    };
    let value: f64 = number
        .trim()
        .parse()
        .map_err(|_| format!("'{text}' is not a duration like 60s, 5m or 500ms"))?;
    let seconds = match unit {
        "ms" => value / 1000.0,
        "s" => value,
        "m" | "min" => value * 60.0,
        "h" => value * 3600.0,
        _ => {
            return Err(format!(
                "unknown unit '{unit}' in '{text}' (use ms, s, m or h)"
            ))
        }
    };
    if !(0.0..1e9).contains(&seconds) {
        return Err(format!("duration '{text}' is out of range"));
    }
    Ok(Duration::from_secs_f64(seconds))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let done = |r: Result<(), Error>| r.map(|()| ExitCode::SUCCESS);
    let result = match cli.command {
        Command::Render(args) => run_render_or_continue(*args),
        Command::Resume {
            checkpoint,
            threads,
            quiet,
        } => run_resume(&checkpoint, threads, quiet),
        Command::Merge {
            parts,
            output,
            gamma,
        } => done(run_merge(&parts, &output, gamma)),
        Command::Diff {
            image,
            reference,
            error_image,
            region,
            mask,
            flip,
        } => done(diff::run_diff(
            &image,
            &reference,
            diff::DiffArgs {
                region,
                mask,
                flip,
                error_image,
            },
        )),
        Command::Convert {
            input,
            output,
            gamma,
        } => done(run_convert(&input, &output, gamma)),
        Command::Texture {
            kind: TextureArg::Brick,
            output,
            size,
        } => done(run_texture(&output, size)),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("stochray: {e}");
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}

fn run_convert(input: &Path, output: &Path, gamma: f32) -> Result<(), Error> {
    OutputFormat::from_path(output)?;
    paths::check_convert_files(input, output)?;
    let image = stochray::image_io::read_image(input)?;
    stochray::image_io::write_image(output, &image, gamma)
}

fn run_merge(parts: &[PathBuf], output: &Path, gamma: f32) -> Result<(), Error> {
    let format = OutputFormat::from_path(output)?;
    paths::check_merge_files(parts, output)?;
    let films = parts
        .iter()
        .map(|p| read_film(p).map(|(film, info)| (film, info, p.display().to_string())))
        .collect::<Result<Vec<_>, Error>>()?;
    let (film, info) = merge_films(&films)?;
    if format == OutputFormat::Exr {
        write_film(output, &film, &info)
    } else {
        write_image(output, &film.to_image(), gamma)
    }
}

fn run_texture(output: &Path, size: u32) -> Result<(), Error> {
    if size == 0 || size > 8192 {
        return Err(Error::Usage(format!(
            "texture size {size} must be between 1 and 8192"
        )));
    }
    OutputFormat::from_path(output)?;
    paths::check_texture_output(output)?;
    write_image(output, &stochray::texture::brick_image(size, size), 1.0)
}

/// Exit codes of an interrupted render whose checkpoint was written (128 + signal).
const EXIT_SIGINT: u8 = 130;
const EXIT_SIGTERM: u8 = 143;

/// `-c`: a render that starts from its checkpoint when there is one.
fn run_render_or_continue(args: RenderArgs) -> Result<ExitCode, Error> {
    match &args.checkpoint {
        Some(checkpoint) if args.continue_render && checkpoint.exists() => {
            let saved = read_film(checkpoint)?;
            run_render(args, Some(saved))
        }
        _ => run_render(args, None),
    }
}

fn run_resume(checkpoint: &Path, threads: Option<usize>, quiet: bool) -> Result<ExitCode, Error> {
    if let Some(threads) = threads {
        limits::check_threads(threads)?;
    }
    let (film, info) = read_film(checkpoint)?;
    let Some((folder, command)) = info.command.split_first() else {
        return Err(Error::Usage(format!(
            "{} is a film but not a checkpoint (it records no render to resume)",
            checkpoint.display()
        )));
    };
    let checkpoint =
        std::path::absolute(checkpoint).map_err(|e| Error::file(checkpoint.display(), e))?;
    std::env::set_current_dir(folder)
        .map_err(|e| Error::Usage(format!("cannot enter the render's folder {folder}: {e}")))?;
    let cli =
        Cli::try_parse_from(std::iter::once("stochray".to_string()).chain(command.iter().cloned()))
            .map_err(|e| Error::Usage(format!("the checkpoint's command is invalid: {e}")))?;
    let Command::Render(args) = cli.command else {
        return Err(Error::Usage(
            "the checkpoint's command is not a render".into(),
        ));
    };
    let mut args = *args;
    args.threads = threads.unwrap_or(args.threads);
    args.quiet = quiet;
    args.checkpoint = Some(checkpoint);
    run_render(args, Some((film, info)))
}

fn run_render(args: RenderArgs, resume: Option<(Film, PartInfo)>) -> Result<ExitCode, Error> {
    limits::check_render_options(&args)?;
    let resumed = resume.is_some();
    if !(args.gamma > 0.0 && args.gamma.is_finite()) {
        return Err(Error::Usage(format!(
            "gamma {} must be positive",
            args.gamma
        )));
    }
    let start = Instant::now();
    let parse_options = parse_options(&args)?;
    let (mut desc, sources) = if stochray::scene::model::is_mesh_file(&args.scene) {
        // A model alone: framed by a default camera and light.
        let desc = stochray::scene::model::describe_mesh_file(&args.scene)?;
        (desc, vec![args.scene.clone()])
    } else {
        stochray::lang::parse_file_listing_sources(&args.scene, &parse_options).map_err(
            |e| match e {
                Error::File { path, message } => Error::Input { path, message },
                e => e,
            },
        )?
    };
    let settings = &mut desc.render;
    if let Some(n) = args.samples {
        settings.samples = n;
    }
    if let Some(r) = &args.resolution {
        (settings.width, settings.height) = (r[0], r[1]);
    }
    if let Some(d) = args.max_depth {
        settings.max_depth = d;
    }
    if args.preview {
        settings.samples = 1;
        settings.jitter = false;
    }
    if args.toggle_jitter {
        settings.jitter = !settings.jitter;
    }
    desc.image.texture_filter = match args.texture_filter {
        TextureFilterArg::Nearest => TextureFilter::Nearest,
        TextureFilterArg::Bilinear => TextureFilter::Bilinear,
        TextureFilterArg::Trilinear => TextureFilter::Trilinear,
        TextureFilterArg::Ewa => TextureFilter::Ewa,
    };
    let quiet = args.quiet || desc.image.quiet;
    let verbose = args.verbose || desc.image.verbose;
    // Rayshade's window and crop (the command line's replace the scene's).
    let window = match &args.window {
        Some(w) => Some([w[0], w[1], w[2], w[3]]),
        None => desc.image.window,
    };
    let crop_fractions = match &args.crop_fractions {
        Some(c) => Some([c[0], c[1], c[2], c[3]]),
        None => desc.image.crop,
    };
    let window_region = if window.is_some() || crop_fractions.is_some() {
        let (w, h) = (desc.render.width, desc.render.height);
        Some(stochray::render::window_region(w, h, window, crop_fractions).map_err(Error::Usage)?)
    } else {
        None
    };
    // A stereo eye: the camera moved by half the eye separation.
    if args.left_eye || args.right_eye {
        let eye = if args.left_eye {
            stochray::render::Eye::Left
        } else {
            stochray::render::Eye::Right
        };
        let Some(separation) = args.eyesep.or(desc.image.eyesep) else {
            return Err(Error::Usage(
                "stereo rendering (-l/-r) needs an eye separation: 'eyesep' in the scene or -E"
                    .into(),
            ));
        };
        desc.camera =
            stochray::render::stereo_camera(&desc.camera, separation, eye).map_err(Error::Usage)?;
    }
    for w in &desc.warnings {
        eprintln!("stochray: {w}");
    }
    let settings = &desc.render;
    let output = match args.output.clone().or(args.rayshade_output.clone()) {
        Some(path) => path,
        None => match &settings.outfile {
            Some(name) => args.scene.parent().unwrap_or(Path::new("")).join(name),
            None => args.scene.with_extension("png"),
        },
    };
    // Refuse an output we cannot write before spending time on the render.
    OutputFormat::from_path(&output)?;
    if let Some(frames) = args.frames {
        if frames == 0 {
            return Err(Error::Usage("-N: at least one frame".into()));
        }
        desc.animation.frames = frames;
    }
    if let Some(first) = args.first_frame {
        desc.animation.first_frame = first;
    }
    let converge = converge_target(&args, &mut desc)?;
    let samples_aov = samples_aov_paths(&args.aov, &output)?;
    if samples_aov.is_some() && desc.animation.frames > 1 {
        return Err(Error::Usage("--aov is for single frames".into()));
    }
    // No output may replace an input or another output; found before any work.
    let animation = &desc.animation;
    let data_files = desc.input_files();
    paths::check_render_files(
        &sources,
        &data_files,
        &paths::RenderOutputs {
            output: &output,
            frames: (animation.frames > 1).then(|| {
                let first = animation.first_frame;
                (first, first.saturating_add(animation.frames - 1))
            }),
            checkpoint: args.checkpoint.as_deref(),
            aov: samples_aov.as_deref().unwrap_or_default(),
        },
    )?;
    let settings = &desc.render;
    // And a frame that cannot fit, before allocating it.
    let limit = args.max_memory.unwrap_or_else(default_memory_limit);
    let frame = stochray::render::frame_memory_bytes(settings.width, settings.height);
    // Shapes, their BVH and materials: a generous 400 bytes an object.
    let needed = frame.saturating_add(400 * desc.objects.len() as u64);
    if needed > limit {
        return Err(Error::Usage(format!(
            "this render needs about {} ({}x{} pixels, {} objects), more than the limit of {} (see --max-memory)",
            bytes_text(needed),
            settings.width,
            settings.height,
            desc.objects.len(),
            bytes_text(limit)
        )));
    }
    check_texture_memory(&data_files, needed, limit)?;

    if desc.animation.frames > 1 {
        let config = RenderConfig {
            threads: args.threads,
            seed: args.seed,
            sampler: sampler_kind(args.sampler),
            shadows: !args.no_shadows,
            region: animation::region_of(&args).or(window_region),
            sample_range: None,
            light_samples: light_samples_of(&args),
            filter: pixel_filter(&args, desc.image.filter)?,
        };
        animation::render_frames(&args, &desc, &output, &config)?;
        return Ok(ExitCode::SUCCESS);
    }

    let (scene, warnings) = stochray::scene::build(&desc)?;
    let n_total = scene.settings.samples * scene.settings.samples;
    for w in &warnings {
        eprintln!("stochray: {w}");
    }
    if verbose {
        eprintln!("{}", scene_statistics(&desc, &scene));
    }
    let config = RenderConfig {
        threads: args.threads,
        seed: args.seed,
        // Converging needs batches that are each well spread: Sobol's aligned
        // blocks are nets, the stratified pattern's prefixes are not.
        sampler: match (&converge, args.sampler) {
            (Some(_), SamplerArg::Stratified) => SamplerKind::Sobol,
            (_, sampler) => sampler_kind(sampler),
        },
        shadows: !args.no_shadows,
        region: animation::region_of(&args).or(window_region),
        sample_range: match (args.samples_from, args.samples_to) {
            (None, None) => None,
            (from, to) => Some((from.unwrap_or(0), to.unwrap_or(n_total))),
        },
        light_samples: light_samples_of(&args),
        filter: pixel_filter(&args, desc.image.filter)?,
    };
    let fingerprint = stochray::scene::fingerprint(
        &desc,
        &match args.light_samples {
            // Without the option the fingerprint stays what it was.
            None => format!(
                "seed {} sampler {:?} shadows {}",
                config.seed, config.sampler, config.shadows
            ),
            Some(k) => format!(
                "seed {} sampler {:?} shadows {} light-samples {k}",
                config.seed, config.sampler, config.shadows
            ),
        },
    );
    // The description (some 300 bytes a triangle) is not needed to render.
    let contrast = desc.image.contrast;
    drop(desc);

    let region = config
        .region
        .unwrap_or(Region::full(scene.settings.width, scene.settings.height));
    let mut info = PartInfo {
        scene_hash: fingerprint,
        width: scene.settings.width,
        height: scene.settings.height,
        samples_per_axis: scene.settings.samples,
        region,
        sample_range: config.sample_range.unwrap_or((0, n_total)),
        command: Vec::new(),
        seed: Some(config.seed),
    };
    let start_film = match resume {
        Some((film, saved)) => {
            if film.filter != config.filter {
                return Err(Error::Usage(format!(
                    "the checkpoint was rendered with the {} filter, this render asks for {}; it cannot be resumed",
                    film.filter, config.filter
                )));
            }
            if (saved.scene_hash, saved.region, saved.sample_range)
                != (info.scene_hash, info.region, info.sample_range)
            {
                return Err(Error::Usage(
                    "the scene or its options changed since the checkpoint was written; it cannot be resumed".into(),
                ));
            }
            info.command = saved.command;
            Some(film)
        }
        None => None,
    };

    // Checkpoints: the film so far, periodically and when interrupted.
    let interrupted = Arc::new(AtomicBool::new(false));
    let terminated = Arc::new(AtomicBool::new(false));
    if let Some(path) = &args.checkpoint {
        if OutputFormat::from_path(path)? != OutputFormat::Exr {
            return Err(Error::Usage(format!(
                "the checkpoint {} must be an .exr file",
                path.display()
            )));
        }
        if info.command.is_empty() {
            let folder = std::env::current_dir()
                .map_err(|e| Error::Usage(format!("no current folder: {e}")))?;
            info.command.push(folder.display().to_string());
            info.command.extend(std::env::args().skip(1));
        }
        for signal in [SIGINT, SIGTERM] {
            // A second signal while the first is being handled exits at once.
            signal_hook::flag::register_conditional_shutdown(
                signal,
                128 + signal,
                interrupted.clone(),
            )
            .and_then(|_| signal_hook::flag::register(signal, interrupted.clone()))
            .map_err(|e| Error::Usage(format!("cannot handle signals: {e}")))?;
        }
        signal_hook::flag::register(SIGTERM, terminated.clone())
            .map_err(|e| Error::Usage(format!("cannot handle signals: {e}")))?;
    }
    let checkpoint_error = std::sync::Mutex::new(None);
    // Whether the checkpoint file is this run's to remove at the end.
    let checkpoint_written = AtomicBool::new(false);
    let write_checkpoint = |film: &Film| {
        if let Some(path) = &args.checkpoint {
            checkpoint_written.store(true, Ordering::Relaxed);
            if let Err(e) = write_film(path, film, &info) {
                *checkpoint_error
                    .lock()
                    .expect("no panics while holding the error") = Some(e);
            }
        }
    };

    let bar = progress_bar(
        quiet,
        scene.settings.width as u64 * scene.settings.height as u64,
    );
    let render_start = Instant::now();
    let report = |p: Progress| {
        bar.set_position(p.pixels_done);
        let secs = render_start.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!("{}rays/s", si(p.rays_traced as f64 / secs)));
    };
    let hooks = RenderHooks {
        progress: &report,
        cancel: Some(&interrupted),
        checkpoint: args
            .checkpoint
            .as_ref()
            .map(|_| (&write_checkpoint as CheckpointFn, args.checkpoint_every)),
    };
    let mut converged_pixels = None;
    let out = match (&converge, contrast) {
        (Some(target), _) => {
            let out = stochray::render::render_converged(&scene, &config, target, &hooks)?;
            converged_pixels = Some(out.converged_pixels);
            out.render
        }
        // Rayshade's adaptive refinement: whole pixels, no checkpoints.
        (None, Some(contrast)) => {
            if args.checkpoint.is_some() || start_film.is_some() {
                return Err(Error::Usage(
                    "'contrast' (adaptive refinement) cannot be checkpointed or resumed".into(),
                ));
            }
            stochray::render::render_adaptive(&scene, &config, contrast, &report)?
        }
        (None, None) => render_resumable(&scene, &config, start_film, &hooks)?,
    };
    bar.finish_and_clear();
    let render_secs = render_start.elapsed().as_secs_f64();
    if let Some(e) = checkpoint_error
        .into_inner()
        .expect("no panics while holding the error")
    {
        return Err(e);
    }

    if !out.complete {
        let checkpoint = args
            .checkpoint
            .as_ref()
            .expect("only checkpointed renders are interrupted");
        write_film(checkpoint, &out.film, &info)?;
        let preview = paths::checkpoint_preview(checkpoint);
        write_image(&preview, &out.image, args.gamma)?;
        eprintln!(
            "stochray: interrupted; checkpoint {} (preview {}); continue with: stochray resume {}",
            checkpoint.display(),
            preview.display(),
            checkpoint.display()
        );
        let code = if terminated.load(Ordering::Relaxed) {
            EXIT_SIGTERM
        } else {
            EXIT_SIGINT
        };
        return Ok(ExitCode::from(code));
    }

    if converge.is_some() && config.region.is_some() {
        write_image(&output, &out.film.crop_image(&region), args.gamma)?;
    } else if converge.is_some() {
        // Not a film file: its counts vary, so it is no part to merge.
        write_image(&output, &out.image, args.gamma)?;
    } else if OutputFormat::from_path(&output)? == OutputFormat::Exr {
        info.command.clear();
        write_film(&output, &out.film, &info)?;
    } else if config.region.is_some() {
        write_image(&output, &out.film.crop_image(&region), args.gamma)?;
    } else {
        write_image(&output, &out.image, args.gamma)?;
    }
    if let Some(paths) = &samples_aov {
        write_samples_aov(paths, &out.film, &region)?;
    }
    if !quiet {
        let rays = out.stats.total();
        let n = scene.settings.samples;
        let spp = match converged_pixels {
            Some(converged) => {
                let samples: u64 = out.film.pixels.iter().map(|p| u64::from(p.count)).sum();
                let pixels = u64::from(region.width()) * u64::from(region.height());
                let mean = samples as f64 / pixels as f64;
                // Only an error target has pixels that converge; a budget alone
                // (--time, --mean-spp) spends samples where they help most.
                if args.target_error.is_some() {
                    format!("{mean:.1} spp on average, {converged} of {pixels} pixels converged")
                } else {
                    format!("{mean:.1} spp on average")
                }
            }
            None => samples_per_pixel_text(&out.film, &region, n * n),
        };
        eprintln!(
            "stochray: {}x{}, {}: {:.2} s ({:.2} s rendering), {}rays ({}rays/s) -> {}",
            region.width(),
            region.height(),
            spp,
            start.elapsed().as_secs_f64(),
            render_secs,
            si(rays as f64),
            si(rays as f64 / render_secs.max(1e-9)),
            output.display()
        );
    }
    if let Some(checkpoint) = &args.checkpoint {
        // The image is written: the checkpoint has served its purpose. Only
        // files of this render are removed: the checkpoint if this run wrote
        // it or resumed from it, the preview if the interrupted run wrote it.
        if resumed || checkpoint_written.load(Ordering::Relaxed) {
            let _ = std::fs::remove_file(checkpoint);
        }
        if resumed {
            let _ = std::fs::remove_file(paths::checkpoint_preview(checkpoint));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// What the summary line says of the samples: "16 spp" when every pixel of
/// the region has the same count (`nominal` when it has none), else the mean
/// (an adaptive `contrast` render, a `--samples-from` pass is its own count).
fn samples_per_pixel_text(film: &Film, region: &Region, nominal: u32) -> String {
    let mut total = 0u64;
    let (mut least, mut most) = (u32::MAX, 0u32);
    for y in region.y0..region.y1 {
        for x in region.x0..region.x1 {
            let count = film.pixels[y as usize * film.width as usize + x as usize].count;
            total += u64::from(count);
            (least, most) = (least.min(count), most.max(count));
        }
    }
    let pixels = u64::from(region.width()) * u64::from(region.height());
    match (pixels, least == most) {
        (0, _) => format!("{nominal} spp"),
        (_, true) => format!("{most} spp"),
        (_, false) => format!("{:.1} spp on average", total as f64 / pixels as f64),
    }
}

/// A point or vector for messages: "(0, -6, 2)".
fn vector_text(v: stochray::math::Vec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

fn light_samples_of(args: &RenderArgs) -> stochray::light::LightSamples {
    args.light_samples.map_or(
        stochray::light::LightSamples::Automatic,
        stochray::light::LightSamples::from_count,
    )
}

/// The filter of `--filter`/`-g` and `--filter-width`, else the scene's
/// `filter` statement, else the box.
fn pixel_filter(
    args: &RenderArgs,
    scene: Option<stochray::scene::description::PixelFilterDesc>,
) -> Result<PixelFilter, Error> {
    let from_scene = |gaussian: bool| {
        if gaussian {
            FilterKind::Gaussian
        } else {
            FilterKind::Box
        }
    };
    let (kind, scene_width) = match (args.filter, args.gaussian, scene) {
        (_, true, _) | (Some(FilterArg::Gaussian), _, _) => (FilterKind::Gaussian, None),
        (Some(FilterArg::Mitchell), _, _) => (FilterKind::Mitchell, None),
        (Some(FilterArg::Box), false, _) => (FilterKind::Box, None),
        (None, false, Some(desc)) => (from_scene(desc.gaussian), desc.width),
        (None, false, None) => (FilterKind::Box, None),
    };
    PixelFilter::new(kind, args.filter_width.or(scene_width)).map_err(Error::Usage)
}

fn sampler_kind(arg: SamplerArg) -> SamplerKind {
    match arg {
        SamplerArg::Stratified => SamplerKind::Stratified,
        SamplerArg::Independent => SamplerKind::Independent,
        SamplerArg::Sobol => SamplerKind::Sobol,
    }
}

/// What `-v` prints: the scene as read and as built.
fn scene_statistics(
    desc: &stochray::scene::description::SceneDescription,
    scene: &stochray::scene::Scene,
) -> String {
    let s = &scene.settings;
    format!(
        "stochray: scene: {}, {}, {}, {}, {}\n\
         stochray: image: {}x{}, {}x{} samples ({}), maxdepth {}, eye {}, look {}",
        counted(desc.objects.len(), "object", "objects", " read"),
        counted(scene.geometry.shapes().len(), "shape", "shapes", " built"),
        counted(scene.lights.len(), "light", "lights", ""),
        counted(desc.surfaces.len(), "surface", "surfaces", ""),
        counted(scene.materials.len(), "material", "materials", ""),
        s.width,
        s.height,
        s.samples,
        s.samples,
        if s.jitter { "jittered" } else { "not jittered" },
        s.max_depth,
        vector_text(desc.camera.eye),
        vector_text(desc.camera.look),
    )
}

/// "1 light", "2 lights" (then `after`).
fn counted(n: usize, one: &str, many: &str, after: &str) -> String {
    format!("{n} {}{after}", if n == 1 { one } else { many })
}

fn progress_bar(quiet: bool, total: u64) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}%  {msg}  eta {eta}")
            .expect("the progress template is valid"),
    );
    bar
}

/// 12345678.0 → "12.3M".
fn si(v: f64) -> String {
    match v {
        v if v >= 1e9 => format!("{:.2}G", v / 1e9),
        v if v >= 1e6 => format!("{:.1}M", v / 1e6),
        v if v >= 1e3 => format!("{:.1}k", v / 1e3),
        v => format!("{v:.0} "),
    }
}

#[cfg(test)]
mod preprocessor_option_tests {
    use super::*;

    fn options(words: &[&str]) -> stochray::lang::ParseOptions {
        let cli = Cli::try_parse_from(["stochray", "render", "s.ray"].iter().chain(words)).unwrap();
        let Command::Render(args) = cli.command else {
            panic!("not a render command")
        };
        parse_options(&args).unwrap()
    }

    #[test]
    fn p_i_and_define_feed_the_preprocessor_in_order() {
        let parsed = options(&[
            "-P",
            "-DFOO=2 -Ibar",
            "-I",
            "inc",
            "--define",
            "HIRES",
            "--define",
            "N=3",
            "-D",
            "4",
        ]);
        assert_eq!(
            parsed.defines,
            vec![
                ("FOO".to_string(), "2".to_string()),
                ("HIRES".to_string(), "1".to_string()),
                ("N".to_string(), "3".to_string()),
            ]
        );
        assert_eq!(
            parsed.include_dirs,
            vec![PathBuf::from("bar"), PathBuf::from("inc")]
        );
        assert_eq!(options(&[]), stochray::lang::ParseOptions::default());
    }
}
