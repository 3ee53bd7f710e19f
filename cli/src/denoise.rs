//! `stochray denoise` and `render --denoise`: Open Image Denoise on the
//! image (with the albedo and normal when the film has them).

use std::path::PathBuf;

use stochray::denoise;
use stochray::image_io::{read_film, write_image, OutputFormat};
use stochray::render::Aov;
use stochray::Error;

use crate::diff::read_input_image;
use crate::paths;

/// The `denoise` command's arguments.
#[derive(clap::Args)]
pub struct DenoiseArgs {
    /// A film (the EXR `stochray render -o FILE.exr` writes) or any image.
    pub input: PathBuf,
    /// The denoised image; the format follows the extension.
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,
    /// An albedo image to guide the denoiser (default: the film's albedo layer, if any).
    #[arg(long, value_name = "FILE")]
    pub albedo: Option<PathBuf>,
    /// A normal image to guide the denoiser (needs an albedo; default: the film's normal layer).
    #[arg(long, value_name = "FILE")]
    pub normal: Option<PathBuf>,
    /// Display gamma for 8-bit output.
    #[arg(short = 'G', long = "gamma", default_value_t = 1.0)]
    pub gamma: f32,
    /// The OIDN shared library (or its folder); default: $STOCHRAY_OIDN_LIB,
    /// else the one the `pyoidn` Python package ships.
    #[arg(long, value_name = "PATH")]
    pub oidn_lib: Option<PathBuf>,
}

pub fn run_denoise(args: &DenoiseArgs) -> Result<(), Error> {
    OutputFormat::from_path(&args.output)?;
    paths::check_denoise_files(
        &args.input,
        args.albedo.as_deref(),
        args.normal.as_deref(),
        &args.output,
    )?;
    // A film says how it was filtered, and may keep the albedo and normal
    // (`--aov`); any other image is taken as it is.
    let (color, film_albedo, film_normal) = match read_film(&args.input) {
        Ok((film, _)) => {
            denoise::check_filter(&film.filter)?;
            let guide = |aov: Aov| film.aov_image(aov.channel(), &film.area);
            (
                film.crop_image(&film.area),
                guide(Aov::Albedo),
                guide(Aov::Normal),
            )
        }
        Err(_) => (read_input_image(&args.input)?, None, None),
    };
    let albedo = match &args.albedo {
        Some(path) => Some(read_input_image(path)?),
        None => film_albedo,
    };
    let normal = match &args.normal {
        Some(path) => Some(read_input_image(path)?),
        None => film_normal,
    };
    // Found after the images are read, so that a bad image is reported as
    // such whether or not this machine has the library.
    let oidn = denoise::find(args.oidn_lib.as_deref())?;
    let clean = denoise::denoise(&oidn, &color, albedo.as_ref(), normal.as_ref())?;
    write_image(&args.output, &clean, args.gamma)
}
