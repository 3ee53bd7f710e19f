//! `stochray`: the command line. Parses options (Rayshade's where they exist),
//! reads and builds the scene, renders with a progress bar, writes the image.
//! Exit codes: 0 ok, 1 render or write failed, 2 bad input or usage.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use stochray::image_io::{write_image, OutputFormat};
use stochray::render::{render, Progress, RenderConfig};
use stochray::sampling::SamplerKind;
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
    Render(RenderArgs),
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
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file (.ray).
    scene: PathBuf,
    /// Output image; the format follows the extension: .png, .ppm, .jpg/.jpeg, .exr
    /// (linear float). Default: the scene's `outfile`, else SCENE.png.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    output: Option<PathBuf>,
    /// Same as -o (Rayshade's spelling).
    #[arg(short = 'O', value_name = "FILE", conflicts_with = "output")]
    rayshade_output: Option<PathBuf>,
    /// N×N jittered samples per pixel (overrides the scene's `samples`).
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
    /// No progress bar and no summary line.
    #[arg(short = 'q', long = "quiet")]
    quiet: bool,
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => run_render(args),
        Command::Texture {
            kind: TextureArg::Brick,
            output,
            size,
        } => run_texture(&output, size),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stochray: {e}");
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}

fn run_texture(output: &Path, size: u32) -> Result<(), Error> {
    if size == 0 || size > 8192 {
        return Err(Error::Usage(format!(
            "texture size {size} must be between 1 and 8192"
        )));
    }
    OutputFormat::from_path(output)?;
    write_image(output, &stochray::texture::brick_image(size, size), 1.0)
}

fn run_render(args: RenderArgs) -> Result<(), Error> {
    if !(args.gamma > 0.0 && args.gamma.is_finite()) {
        return Err(Error::Usage(format!(
            "gamma {} must be positive",
            args.gamma
        )));
    }
    let start = Instant::now();
    let parse_options = parse_options(&args)?;
    let mut desc =
        stochray::lang::parse_file_with(&args.scene, &parse_options).map_err(|e| match e {
            Error::File { path, message } => Error::Input { path, message },
            e => e,
        })?;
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
    let output = match args.output.or(args.rayshade_output) {
        Some(path) => path,
        None => match &settings.outfile {
            Some(name) => args.scene.parent().unwrap_or(Path::new("")).join(name),
            None => args.scene.with_extension("png"),
        },
    };
    // Refuse an output we cannot write before spending time on the render.
    OutputFormat::from_path(&output)?;

    let (scene, warnings) = stochray::scene::build(&desc)?;
    for w in &warnings {
        eprintln!("stochray: {w}");
    }
    let config = RenderConfig {
        threads: args.threads,
        seed: args.seed,
        sampler: match args.sampler {
            SamplerArg::Stratified => SamplerKind::Stratified,
            SamplerArg::Independent => SamplerKind::Independent,
        },
        shadows: !args.no_shadows,
    };

    let bar = progress_bar(
        args.quiet,
        scene.settings.width as u64 * scene.settings.height as u64,
    );
    let render_start = Instant::now();
    let report = |p: Progress| {
        bar.set_position(p.pixels_done);
        let secs = render_start.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!("{}rays/s", si(p.rays_traced as f64 / secs)));
    };
    let out = render(&scene, &config, &report)?;
    bar.finish_and_clear();
    let render_secs = render_start.elapsed().as_secs_f64();

    write_image(&output, &out.image, args.gamma)?;
    if !args.quiet {
        let rays = out.stats.total();
        let n = scene.settings.samples;
        eprintln!(
            "stochray: {}x{}, {} spp: {:.2} s ({:.2} s rendering), {}rays ({}rays/s) -> {}",
            scene.settings.width,
            scene.settings.height,
            n * n,
            start.elapsed().as_secs_f64(),
            render_secs,
            si(rays as f64),
            si(rays as f64 / render_secs.max(1e-9)),
            output.display()
        );
    }
    Ok(())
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
