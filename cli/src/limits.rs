//! The command line's limits: each option that the scene language also has is
//! capped where the scene's statement is (`-S` like `samples`, `-D` like
//! `maxdepth`, `-N` like `frames`), and the others where a larger value can
//! only be a mistake that would hang or crash the render.

use std::time::Duration;

use stochray::lang::{MAX_DEPTH, MAX_FRAMES, MAX_SAMPLES};
use stochray::Error;

use crate::args::RenderArgs;

pub use stochray::render::MAX_THREADS;

/// Refuses options out of range, before the scene is read.
pub fn check_render_options(args: &RenderArgs) -> Result<(), Error> {
    if let Some(n) = args.samples {
        in_range("-S (samples per axis)", u64::from(n), 1, MAX_SAMPLES.into())?;
    }
    if let Some(depth) = args.max_depth {
        in_range("-D (maximum ray depth)", depth.into(), 0, MAX_DEPTH.into())?;
    }
    if let Some(frames) = args.frames {
        in_range("-N (frames)", frames.into(), 1, MAX_FRAMES.into())?;
    }
    if let Some(first) = args.first_frame {
        in_range("-A (first frame)", first.into(), 0, MAX_FRAMES.into())?;
    }
    check_threads(args.threads)?;
    if let Some(error) = args.target_error {
        if !(error > 0.0 && error.is_finite()) {
            return Err(Error::Usage(format!(
                "--target-error {error} must be a positive relative error, e.g. 0.01"
            )));
        }
    }
    if args.time_budget == Some(Duration::ZERO) {
        return Err(Error::Usage(
            "--time must be longer than zero, e.g. 30s".into(),
        ));
    }
    if args.mean_spp == Some(0) {
        return Err(Error::Usage("--mean-spp must be at least 1".into()));
    }
    Ok(())
}

/// `--threads N`: 0 (one per core) up to [`MAX_THREADS`].
pub fn check_threads(threads: usize) -> Result<(), Error> {
    in_range("--threads", threads as u64, 0, MAX_THREADS as u64)
}

fn in_range(option: &str, value: u64, least: u64, most: u64) -> Result<(), Error> {
    if (least..=most).contains(&value) {
        Ok(())
    } else {
        Err(Error::Usage(format!(
            "{option} {value} is out of range ({least} to {most})"
        )))
    }
}
