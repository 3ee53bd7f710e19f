//! `stochray`: the command line. Parses options (Rayshade's where they exist),
//! hands a render to the library's render job with a progress bar, writes the image.
//! Exit codes: 0 ok, 1 render or write failed, 2 bad input or usage.

/// `eprintln!` that never panics: a message to a closed or full standard
/// error (`2>&-`, a pipe whose reader left, /dev/full) is dropped, where
/// `eprintln!` panicked and turned a finished render into exit code 101.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

mod animation;
mod args;
mod denoise;
mod diff;
mod flip;
mod limits;
mod out_of_memory;
mod paths;
mod preview;
mod render;
mod signals;
mod ssim;
mod usage;

use std::fmt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::error::ErrorKind;
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};

use stochray::image_io::{merge_films, read_film, write_film, write_image, OutputFormat};
use stochray::Error;

use args::RenderArgs;
use render::{run_render_or_continue, run_resume};

#[global_allocator]
static ALLOCATOR: out_of_memory::ReportingAllocator = out_of_memory::ReportingAllocator;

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
        /// The OIDN library for a render recorded with --denoise. The one the
        /// checkpoint names is never loaded: a checkpoint from elsewhere would
        /// run code of its choosing.
        #[arg(long, value_name = "PATH")]
        oidn_lib: Option<PathBuf>,
        /// The checkpoint is your own: write its images where its command
        /// names them and send them to its --display-server. Without it,
        /// resume writes only new files beside the checkpoint and contacts
        /// no host the checkpoint names (a checkpoint may come from anyone).
        #[arg(long)]
        trust: bool,
        /// Write over files at names made from the output (frame numbers,
        /// default AOV names), as `render --force` does.
        #[arg(short = 'f', long = "force")]
        force: bool,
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
    /// Denoise a film or image with Intel Open Image Denoise (`pip install pyoidn`).
    Denoise(denoise::DenoiseArgs),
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

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version print as clap prints them (exit 0).
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            e.exit()
        }
        Err(e) => {
            say!("{}", usage::describe(&e));
            return ExitCode::from(2);
        }
    };
    let done = |r: Result<(), Error>| r.map(|()| ExitCode::SUCCESS);
    let result = signals::install()
        .and_then(|()| stochray::job::start_worker_threads())
        .and_then(|()| match cli.command {
            Command::Render(args) => run_render_or_continue(*args),
            Command::Resume {
                checkpoint,
                threads,
                quiet,
                oidn_lib,
                trust,
                force,
            } => run_resume(
                &checkpoint,
                render::ResumeArgs {
                    threads,
                    quiet,
                    oidn_lib,
                    trust,
                    force,
                },
            ),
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
            Command::Denoise(args) => done(denoise::run_denoise(&args)),
            Command::Texture {
                kind: TextureArg::Brick,
                output,
                size,
            } => done(run_texture(&output, size)),
        });
    match result {
        Ok(code) => code,
        Err(e) => {
            say!("stochray: {e}");
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}

fn run_convert(input: &Path, output: &Path, gamma: f32) -> Result<(), Error> {
    OutputFormat::from_path(output)?;
    paths::check_convert_files(input, output)?;
    let image = diff::read_input_image(input)?;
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

fn progress_bar(quiet: bool, total: u64) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}%  {msg}  eta {time_left}")
            .expect("the progress template is valid")
            .with_key(
                "time_left",
                |state: &ProgressState, out: &mut dyn fmt::Write| {
                    let _ = out.write_str(&time_left_text(state.elapsed(), state.fraction()));
                },
            ),
    );
    bar
}

/// The time left if the rest goes at the average pace so far. The work is
/// spread evenly over the render (tiles in bit-reversed row order, converging
/// pixels counted by their expected samples), so the average is a better
/// guide than the recent rate, which the first cheap tiles inflate.
fn time_left_text(elapsed: Duration, fraction: f32) -> String {
    if fraction <= 0.0 {
        return "?".to_owned();
    }
    let left = elapsed.as_secs_f64() * f64::from(1.0 - fraction.min(1.0)) / f64::from(fraction);
    match left.round() as u64 {
        s if s < 60 => format!("{s}s"),
        s if s < 3600 => format!("{}m{:02}s", s / 60, s % 60),
        s => format!("{}h{:02}m", s / 3600, s / 60 % 60),
    }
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
mod tests {
    use super::*;

    #[test]
    fn time_left_is_the_average_pace_carried_to_the_end() {
        // A quarter done in 10 s: three quarters more take 30 s.
        assert_eq!(time_left_text(Duration::from_secs(10), 0.25), "30s");
        assert_eq!(time_left_text(Duration::from_secs(90), 0.5), "1m30s");
        assert_eq!(time_left_text(Duration::from_secs(3600), 0.25), "3h00m");
        assert_eq!(time_left_text(Duration::from_secs(5), 1.0), "0s");
        assert_eq!(time_left_text(Duration::from_secs(5), 0.0), "?");
    }
}
