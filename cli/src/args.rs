//! The `render` command's arguments, and their mapping onto the library's
//! [`RenderOptions`] and [`ParseOptions`]: the command line adds no render
//! logic of its own.

use std::path::PathBuf;
use std::time::Duration;

use stochray::job::{Mode, RenderOptions};
use stochray::lang::ParseOptions;
use stochray::render::{Eye, FilterKind};
use stochray::sampling::SamplerKind;
use stochray::scene::description::TextureFilter;
use stochray::Error;

use crate::{FilterArg, SamplerArg, TextureFilterArg};

#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene file (.ray), or a mesh (.obj, .ply) to render alone.
    pub scene: PathBuf,
    /// Output image; the format follows the extension: .png, .ppm, .jpg/.jpeg, .exr
    /// (linear float). Default: the scene's `outfile`, else SCENE.png.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Same as -o (Rayshade's spelling).
    #[arg(short = 'O', value_name = "FILE", conflicts_with = "output")]
    pub rayshade_output: Option<PathBuf>,
    /// N×N jittered samples per pixel (overrides the scene's `samples`); in a
    /// converging render (--target-error/--time/--mean-spp) only the samples'
    /// texture footprint, pixel / N.
    #[arg(short = 'S', long = "samples", value_name = "N")]
    pub samples: Option<u32>,
    /// Image size in pixels (overrides the scene's `screen`).
    #[arg(short = 'R', long = "resolution", num_args = 2, value_names = ["X", "Y"])]
    pub resolution: Option<Vec<u32>>,
    /// Maximum ray-tree depth (overrides the scene's `maxdepth`).
    #[arg(short = 'D', long = "maxdepth", value_name = "DEPTH")]
    pub max_depth: Option<u32>,
    /// Preview: one sample per pixel, no jitter.
    #[arg(short = 'p', long = "preview")]
    pub preview: bool,
    /// Trace no shadow rays.
    #[arg(short = 'n', long = "no-shadows")]
    pub no_shadows: bool,
    /// Display gamma for 8-bit output: pixel = value^(1/GAMMA). EXR is always linear.
    #[arg(short = 'G', long = "gamma", default_value_t = 1.0)]
    pub gamma: f32,
    /// Worker threads (default: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Seed of every random pattern; the same seed gives the same image, byte for byte.
    #[arg(long, default_value_t = 0)]
    pub seed: u32,
    /// How the samples of each dimension are placed.
    #[arg(long, value_enum, default_value_t = SamplerArg::Stratified)]
    pub sampler: SamplerArg,
    /// Shadow rays per hit with many lights: K lights drawn by their expected
    /// contribution (unbiased); 0 traces every light. Default: every light up
    /// to 8 lights, else 4 drawn.
    #[arg(long, value_name = "K")]
    pub light_samples: Option<u32>,
    /// The pixel filter samples are weighted with (default: box).
    #[arg(long, value_enum, conflicts_with = "gaussian")]
    pub filter: Option<FilterArg>,
    /// The filter's support in pixels, edge to edge (default: box 1, gaussian
    /// 1.8, mitchell 4).
    #[arg(long, value_name = "W")]
    pub filter_width: Option<f32>,
    /// Rayshade's -g: the Gaussian filter (same as --filter gaussian).
    #[arg(short = 'g')]
    pub gaussian: bool,
    /// How textures are filtered by the ray footprint.
    /// Default: trilinear, or under `nojitter` Rayshade's own lookups
    /// (bilinear: procedural textures point-sampled).
    #[arg(long, value_enum)]
    pub texture_filter: Option<TextureFilterArg>,
    /// Render only pixels X0 ≤ x < X1, Y0 ≤ y < Y1 (a part to merge later).
    #[arg(long, num_args = 4, value_names = ["X0", "X1", "Y0", "Y1"])]
    pub crop: Option<Vec<u32>>,
    /// Render only samples FROM.. of each pixel's N×N (a pass to merge later).
    #[arg(long, value_name = "FROM")]
    pub samples_from: Option<u32>,
    /// Render only samples ..TO (exclusive) of each pixel's N×N.
    #[arg(long, value_name = "TO")]
    pub samples_to: Option<u32>,
    /// Write the film so far to FILE (an EXR) every --checkpoint-every, and on
    /// Ctrl-C or SIGTERM (then exit 130/143); `stochray resume FILE` continues.
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// How often to write the checkpoint: 60s, 5m, 500ms, or seconds.
    #[arg(long, value_name = "DURATION", default_value = "60s", value_parser = parse_duration)]
    pub checkpoint_every: Duration,
    /// Refuse renders that would need more memory than this (e.g. 4G, 512M).
    /// Default: half of the machine's physical memory.
    #[arg(long, value_name = "SIZE", value_parser = parse_size)]
    pub max_memory: Option<u64>,
    /// No progress bar and no summary line.
    #[arg(short = 'q', long = "quiet")]
    pub quiet: bool,
    // ----- Rayshade's image options -----
    /// Rayshade's window: render only pixels XMIN..=XMAX, YMIN..=YMAX, with y
    /// counted from the bottom row (overrides the scene's `window`). The image
    /// written holds only those pixels.
    #[arg(short = 'W', num_args = 4, value_names = ["XMIN", "XMAX", "YMIN", "YMAX"],
          conflicts_with = "crop")]
    pub window: Option<Vec<u32>>,
    /// Rayshade's crop: render only these fractions of the window (overrides
    /// the scene's `crop`).
    #[arg(short = 'X', num_args = 4, value_names = ["LEFT", "RIGHT", "BOTTOM", "TOP"],
          allow_negative_numbers = true, conflicts_with = "crop")]
    pub crop_fractions: Option<Vec<f32>>,
    /// Render the left eye's view of a stereo pair (needs `eyesep` or -E).
    #[arg(short = 'l', conflicts_with = "right_eye")]
    pub left_eye: bool,
    /// Render the right eye's view of a stereo pair (needs `eyesep` or -E).
    #[arg(short = 'r')]
    pub right_eye: bool,
    /// Eye separation for -l/-r (overrides the scene's `eyesep`).
    #[arg(short = 'E', value_name = "SEP")]
    pub eyesep: Option<f32>,
    /// Toggle jittering of the samples (Rayshade's -j).
    #[arg(short = 'j')]
    pub toggle_jitter: bool,
    /// Print the scene's statistics (what was read and built) before rendering.
    #[arg(short = 'v', long = "verbose")]
    pub verbose: bool,
    /// Continue an interrupted render (Rayshade's -c): with --checkpoint FILE,
    /// start from FILE's film if it exists (as `stochray resume FILE` does),
    /// else from scratch.
    #[arg(short = 'c', requires = "checkpoint")]
    pub continue_render: bool,
    // ----- preprocessor (stochray's in-process cpp) -----
    /// Preprocessor arguments, as Rayshade passes them to cpp: -P "-DFOO=2 -Ibar".
    /// Only -D NAME[=VALUE] and -I DIR are understood. May be repeated.
    #[arg(short = 'P', value_name = "ARGS", allow_hyphen_values = true)]
    pub preprocessor_args: Vec<String>,
    /// Another folder to search for #include files (after the including file's own).
    #[arg(short = 'I', value_name = "DIR")]
    pub include_dirs: Vec<PathBuf>,
    /// Define a preprocessor macro, like cpp's -D (-D is Rayshade's maxdepth here).
    #[arg(long = "define", value_name = "NAME[=VALUE]")]
    pub defines: Vec<String>,
    // ----- animation -----
    /// Render this many frames (overrides the scene's `frames`); several frames
    /// go to numbered files: out.0000.png, out.0001.png, ...
    #[arg(short = 'N', long = "frames", value_name = "N")]
    pub frames: Option<u32>,
    /// The number of the first frame to render (Rayshade's -A).
    #[arg(short = 'A', long = "first-frame", value_name = "FRAME")]
    pub first_frame: Option<u32>,
    /// Rayshade's adaptive refinement with this contrast threshold (its `-T`,
    /// overriding the scene's `contrast`): one sample a pixel first, then all
    /// N×N where the neighbourhood's contrast exceeds R G B. `-T 0 0 0` refines
    /// every pixel that is not flat, as Rayshade does with it.
    #[arg(short = 'T', long = "contrast", num_args = 3, value_names = ["R", "G", "B"],
          conflicts_with_all = ["target_error", "time_budget", "mean_spp"])]
    pub contrast: Option<Vec<f32>>,
    // ----- converging: sample each pixel until its error target is met -----
    /// Sample each pixel until the estimated relative error of its mean is below
    /// E (e.g. 0.01), in batches of 8 Sobol samples (see README).
    #[arg(long, value_name = "E")]
    pub target_error: Option<f32>,
    /// Wall-clock budget of a converging render (30s, 5m): samples go where
    /// they lower the image's error most until it runs out.
    #[arg(long = "time", value_name = "DURATION", value_parser = parse_duration)]
    pub time_budget: Option<Duration>,
    /// Spend N samples per pixel on average, each where it lowers the error
    /// most (as --time spends its time, but the same image on any machine).
    #[arg(long, value_name = "N")]
    pub mean_spp: Option<u32>,
    /// The most samples a pixel of a converging render gets (default 4096).
    #[arg(long, value_name = "N")]
    pub max_spp: Option<u32>,
    /// Extra images, comma-separated or repeated: `albedo` (the first hit's,
    /// in [0, 1]), `normal` (its world-space shading normal), `depth` (its
    /// distance) to OUT.NAME.exr, each the mean over the pixel's samples
    /// weighted by the pixel filter, kept in the film (an .exr film output
    /// holds them as layers, and they merge and resume like the colour);
    /// `samples`: each pixel's sample count as OUT.samples.exr (the counts) and
    /// OUT.samples.png (scaled so the largest count is white). NAME=FILE
    /// writes FILE instead (for samples: counts in an .exr, scaled otherwise).
    #[arg(long, value_name = "NAME[=FILE],...")]
    pub aov: Vec<String>,
    /// Write over files that exist at the names made from the output: the
    /// numbered frames of -N (OUT.0001.png) and --aov's default names
    /// (OUT.albedo.exr, OUT.samples.png). Without it such a file stops the
    /// render before any work: it may be anyone's, not an earlier render's.
    #[arg(short = 'f', long = "force")]
    pub force: bool,
    /// Denoise the image with Intel Open Image Denoise before writing it (needs
    /// the box filter; install the library with `pip install pyoidn`).
    #[arg(long)]
    pub denoise: bool,
    /// The OIDN shared library (or its folder) for --denoise; default:
    /// $STOCHRAY_OIDN_LIB, else the one the `pyoidn` Python package ships.
    #[arg(long, value_name = "PATH", requires = "denoise")]
    pub oidn_lib: Option<PathBuf>,
    // ----- watching the render -----
    /// Send the image as it renders to the tev viewer listening at HOST:PORT
    /// (tev's default is 127.0.0.1:14158): changed tiles every 250 ms.
    #[arg(long, value_name = "HOST:PORT")]
    pub display_server: Option<String>,
    /// Serve a page showing the image as it renders, its progress, the
    /// samples per pixel and a stop button, at http://127.0.0.1:PORT/ (this
    /// machine only; default port 8765, 0 for any free one).
    #[arg(long, value_name = "PORT", num_args = 0..=1, default_missing_value = "8765")]
    pub preview_http: Option<u16>,
}

/// The render options of the arguments (the scene's own settings where an
/// option is not given).
pub fn render_options(args: &RenderArgs) -> Result<RenderOptions, Error> {
    let converging =
        args.target_error.is_some() || args.time_budget.is_some() || args.mean_spp.is_some();
    if let Some(c) = &args.contrast {
        if c.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(Error::Usage(format!(
                "-T {} {} {}: a contrast threshold is three numbers of 0 or more",
                c[0], c[1], c[2]
            )));
        }
    }
    if !converging && args.max_spp.is_some() {
        return Err(Error::Usage(
            "--max-spp needs --target-error, --time or --mean-spp".into(),
        ));
    }
    let quad = |v: &Option<Vec<u32>>| v.as_ref().map(|v| [v[0], v[1], v[2], v[3]]);
    Ok(RenderOptions {
        size: args.resolution.as_ref().map(|r| (r[0], r[1])),
        samples: args.samples,
        preview: args.preview,
        toggle_jitter: args.toggle_jitter,
        max_depth: args.max_depth,
        shadows: !args.no_shadows,
        seed: args.seed,
        sampler: match args.sampler {
            SamplerArg::Stratified => SamplerKind::Stratified,
            SamplerArg::Independent => SamplerKind::Independent,
            SamplerArg::Sobol => SamplerKind::Sobol,
        },
        filter: match (args.filter, args.gaussian) {
            (_, true) | (Some(FilterArg::Gaussian), _) => Some(FilterKind::Gaussian),
            (Some(FilterArg::Mitchell), _) => Some(FilterKind::Mitchell),
            (Some(FilterArg::Box), _) => Some(FilterKind::Box),
            (None, false) => None,
        },
        filter_width: args.filter_width,
        light_samples: args.light_samples,
        texture_filter: args.texture_filter.map(|filter| match filter {
            TextureFilterArg::Nearest => TextureFilter::Nearest,
            TextureFilterArg::Bilinear => TextureFilter::Bilinear,
            TextureFilterArg::Trilinear => TextureFilter::Trilinear,
            TextureFilterArg::Ewa => TextureFilter::Ewa,
        }),
        crop: crate::animation::region_of(args),
        window: quad(&args.window),
        crop_fractions: args
            .crop_fractions
            .as_ref()
            .map(|c| [c[0], c[1], c[2], c[3]]),
        samples_from: args.samples_from,
        samples_to: args.samples_to,
        eye: match (args.left_eye, args.right_eye) {
            (true, _) => Some(Eye::Left),
            (false, true) => Some(Eye::Right),
            (false, false) => None,
        },
        eye_separation: args.eyesep,
        frames: args.frames,
        first_frame: args.first_frame,
        frame: None,
        threads: args.threads,
        mode: if converging {
            Some(Mode::Converge {
                target_error: args.target_error,
                time: args.time_budget,
                mean_spp: args.mean_spp,
                max_spp: args.max_spp,
            })
        } else {
            args.contrast.as_ref().map(|c| Mode::Contrast {
                threshold: Some([c[0], c[1], c[2]]),
            })
        },
        checkpoint_every: args.checkpoint_every,
        max_memory: args.max_memory,
        aovs: Vec::new(),
    })
}

/// The preprocessor's `-D`/`-I` from `-P`, `-I` and `--define`, in that order.
pub fn parse_options(args: &RenderArgs) -> Result<ParseOptions, Error> {
    let mut options = ParseOptions::default();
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

pub fn parse_size(text: &str) -> Result<u64, String> {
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
    // `as u64` would saturate without a word: a limit no machine can reach
    // is a typing slip (a unit too many), not a wish for no limit.
    if bytes >= 2f64.powi(64) {
        return Err(format!(
            "size '{text}' is 2^64 bytes (16 EiB) or more, beyond any memory; give a size like 4G or 512M"
        ));
    }
    Ok(bytes as u64)
}

pub fn parse_duration(text: &str) -> Result<Duration, String> {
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

#[cfg(test)]
mod tests {
    use super::parse_size;

    /// Sizes at and past 2^64 bytes were taken as 2^64 - 1 without a word.
    #[test]
    fn sizes_beyond_64_bits_are_refused_and_others_read() {
        assert_eq!(parse_size("4G"), Ok(4 << 30));
        assert_eq!(parse_size("512MiB"), Ok(512 << 20));
        assert_eq!(parse_size("18446744073709549568"), Ok(u64::MAX - 2047));
        for text in [
            "18446744073709551616",
            "16777216T",
            "1000000000000000000000",
            "99999999999999999999G",
        ] {
            let error = parse_size(text).unwrap_err();
            assert!(error.contains("2^64"), "{text}: {error}");
        }
        assert!(parse_size("-1").is_err() && parse_size("4Q").is_err());
    }
}
