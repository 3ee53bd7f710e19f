//! Several frames of an animation (Rayshade's `frames`, `-N`, `-A`): each is
//! built at its own time and written to a numbered file, `out.0000.png`,
//! `out.0001.png`, … (the number is the frame's, so `-A 10` starts at
//! `out.0010.png`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use stochray::image_io::write_image;
use stochray::job::{JobHooks, LoadedScene, RenderOptions};
use stochray::render::{Progress, Region};
use stochray::scene::animation::FrameTime;
use stochray::Error;

use crate::args::RenderArgs;
use crate::{progress_bar, si};

/// `out.png` and frame 7 → `out.0007.png`; a name without extension gets the
/// number at its end.
pub fn numbered_output(output: &Path, frame: u32) -> PathBuf {
    let stem = output.file_stem().unwrap_or_default().to_string_lossy();
    let name = match output.extension() {
        Some(ext) => format!("{stem}.{frame:04}.{}", ext.to_string_lossy()),
        None => format!("{stem}.{frame:04}"),
    };
    output.with_file_name(name)
}

/// Renders `frames` of the animation to numbered files beside `output`.
pub fn render_frames(
    args: &RenderArgs,
    loaded: &LoadedScene,
    options: &RenderOptions,
    frames: &[FrameTime],
    output: &Path,
) -> Result<(), Error> {
    if args.checkpoint.is_some() || args.samples_from.is_some() || args.samples_to.is_some() {
        return Err(Error::Usage(
            "--checkpoint, --samples-from and --samples-to render one frame; \
             use -N 1 -A FRAME to render a frame of an animation alone"
                .into(),
        ));
    }
    let start = Instant::now();
    for frame in frames {
        let options = RenderOptions {
            frame: Some(frame.number),
            ..options.clone()
        };
        let (scene, warnings) = loaded.scene(&options)?;
        crate::render::say_warnings(&warnings, args.verbose);
        let (width, height) = (scene.settings.width, scene.settings.height);
        let bar = progress_bar(args.quiet, width as u64 * height as u64);
        let report = |p: &Progress| bar.set_position(p.pixels_done);
        let hooks = JobHooks {
            progress: Some(&report),
            ..JobHooks::default()
        };
        let out = loaded.render(&options, &hooks)?;
        bar.finish_and_clear();
        let path = numbered_output(output, frame.number);
        write_image(&path, &out.image, args.gamma)?;
        if !args.quiet {
            say!(
                "stochray: frame {} (time {}{}): {}rays -> {}",
                frame.number,
                frame.open,
                if frame.shutter > 0.0 {
                    format!(" + {}", frame.shutter)
                } else {
                    String::new()
                },
                si(out.stats.total() as f64),
                path.display()
            );
        }
    }
    if !args.quiet {
        say!(
            "stochray: {} frames in {:.2} s",
            frames.len(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// The crop region of `args`, as the single-frame path reads it.
pub fn region_of(args: &RenderArgs) -> Option<Region> {
    args.crop.as_ref().map(|c| Region {
        x0: c[0],
        x1: c[1],
        y0: c[2],
        y1: c[3],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_go_before_the_extension() {
        assert_eq!(
            numbered_output(Path::new("dir/out.png"), 0),
            PathBuf::from("dir/out.0000.png")
        );
        assert_eq!(
            numbered_output(Path::new("a.b.exr"), 12),
            PathBuf::from("a.b.0012.exr")
        );
        assert_eq!(
            numbered_output(Path::new("film"), 3),
            PathBuf::from("film.0003")
        );
        assert_eq!(
            numbered_output(Path::new("x.ppm"), 12345),
            PathBuf::from("x.12345.ppm")
        );
    }
}
