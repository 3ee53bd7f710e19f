//! `stochray render` and `stochray resume`: the arguments mapped onto a
//! render job, the job run with a progress bar and the signals it stops on,
//! and its outputs written (image or film, checkpoint, sample counts).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use clap::Parser;

use stochray::image_io::{read_film, write_film, write_image, OutputFormat, PartInfo};
use stochray::job::{self, JobHooks, SceneSource};
use stochray::render::{Aov, Film, Progress, Region};
use stochray::Error;

use crate::args::{parse_options, render_options, RenderArgs};
use crate::{animation, limits, paths, preview, progress_bar, si, signals, Cli, Command};

/// What `--aov` asks for: the sample counts' files, and the other
/// variables with the file each goes to.
#[derive(Default)]
struct AovRequest {
    samples: Option<Vec<PathBuf>>,
    files: Vec<(Aov, PathBuf)>,
    /// The files named from the output (OUT.NAME.exr), not by the user.
    derived: Vec<PathBuf>,
}

impl AovRequest {
    /// Every file the request writes.
    fn paths(&self) -> Vec<PathBuf> {
        let mut paths = self.samples.clone().unwrap_or_default();
        paths.extend(self.files.iter().map(|(_, p)| p.clone()));
        paths
    }
}

/// Reads `--aov NAME[=FILE][,NAME[=FILE]...]` (repeatable): `samples`
/// writes OUT.samples.exr and OUT.samples.png by default, the others
/// (albedo, normal, depth) OUT.NAME.exr.
fn aov_request(aovs: &[String], output: &Path) -> Result<AovRequest, Error> {
    let mut request = AovRequest::default();
    for aov in aovs
        .iter()
        .flat_map(|a| a.split(','))
        .filter(|a| !a.is_empty())
    {
        let (name, file) = match aov.split_once('=') {
            Some((name, file)) => (name, Some(PathBuf::from(file))),
            None => (aov, None),
        };
        if let Some(file) = &file {
            OutputFormat::from_path(file)?;
        }
        if name == "samples" {
            request.samples = Some(match file {
                Some(file) => vec![file],
                None => {
                    let names = vec![
                        output.with_extension("samples.exr"),
                        output.with_extension("samples.png"),
                    ];
                    request.derived.extend(names.iter().cloned());
                    names
                }
            });
            continue;
        }
        let Some(kind) = Aov::from_name(name) else {
            return Err(Error::Usage(format!(
                "unknown --aov '{name}' (known: albedo, normal, depth, samples)"
            )));
        };
        let file = file.unwrap_or_else(|| {
            let derived = output.with_extension(format!("{name}.exr"));
            request.derived.push(derived.clone());
            derived
        });
        request.files.retain(|(k, _)| *k != kind);
        request.files.push((kind, file));
    }
    Ok(request)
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

/// Exit codes of an interrupted render whose checkpoint was written (128 + signal).
const EXIT_SIGINT: u8 = 130;
const EXIT_SIGTERM: u8 = 143;

/// `-c`: a render that starts from its checkpoint when there is one.
pub fn run_render_or_continue(args: RenderArgs) -> Result<ExitCode, Error> {
    // Held until the render ends, before the checkpoint is looked at.
    let _lock = match &args.checkpoint {
        Some(checkpoint) => paths::lock_checkpoint(checkpoint)?,
        None => None,
    };
    match &args.checkpoint {
        Some(checkpoint) if args.continue_render && checkpoint.exists() => {
            let saved = read_film(checkpoint)?;
            // A film that records no render to resume is someone's finished
            // image (`-o film.exr`): continued, it was removed at the end as
            // a render removes its own checkpoint.
            if saved.1.command.is_empty() {
                return Err(Error::Usage(format!(
                    "{} is a film but not a checkpoint (it records no render to resume); -c continues only a checkpoint, and removes it when done",
                    checkpoint.display()
                )));
            }
            run_render(args, Some(saved), None)
        }
        _ => run_render(args, None, None),
    }
}

/// What `stochray resume` is given besides the checkpoint.
pub struct ResumeArgs {
    pub threads: Option<usize>,
    pub quiet: bool,
    pub oidn_lib: Option<PathBuf>,
    /// The checkpoint is the user's own: its command runs as recorded,
    /// outputs and viewer included.
    pub trust: bool,
    /// `--force`: files at names made from the output may be written over.
    pub force: bool,
}

pub fn run_resume(checkpoint: &Path, given: ResumeArgs) -> Result<ExitCode, Error> {
    let ResumeArgs {
        threads,
        quiet,
        oidn_lib,
        trust,
        force,
    } = given;
    if let Some(threads) = threads {
        limits::check_threads(threads)?;
    }
    // Held until the render ends, before the checkpoint is read.
    let _lock = paths::lock_checkpoint(checkpoint)?;
    let (film, info) = read_film(checkpoint)?;
    let Some((folder, command)) = info.command.split_first() else {
        return Err(Error::Usage(format!(
            "{} is a film but not a checkpoint (it records no render to resume)",
            checkpoint.display()
        )));
    };
    let checkpoint =
        std::path::absolute(checkpoint).map_err(|e| Error::file(checkpoint.display(), e))?;
    // Named here, so found from here: made absolute before entering the
    // render's folder (a bare name stays ./NAME).
    let oidn_lib = oidn_lib
        .map(|path| std::path::absolute(&path).map_err(|e| Error::file(path.display(), e)))
        .transpose()?;
    std::env::set_current_dir(folder).map_err(|e| {
        Error::Usage(format!(
            "cannot enter the render's folder {folder}: {}",
            stochray::files::io_message(&e)
        ))
    })?;
    let cli =
        Cli::try_parse_from(std::iter::once("stochray".to_string()).chain(command.iter().cloned()))
            .map_err(|e| {
                Error::Usage(format!(
                    "the checkpoint's command is invalid: {}",
                    crate::usage::message(&e)
                ))
            })?;
    let Command::Render(args) = cli.command else {
        return Err(Error::Usage(
            "the checkpoint's command is not a render".into(),
        ));
    };
    let mut args = *args;
    // A checkpoint is data: its command may come from anyone. The library it
    // names is not loaded; only one named to resume itself.
    if let (Some(recorded), None) = (&args.oidn_lib, &oidn_lib) {
        return Err(Error::Usage(format!(
            "the checkpoint's command names the OIDN library {}; resume loads no library a checkpoint names (the file may come from anyone): name it yourself with stochray resume {} --oidn-lib PATH",
            recorded.display(),
            checkpoint.display()
        )));
    }
    args.oidn_lib = oidn_lib;
    args.threads = threads.unwrap_or(args.threads);
    args.quiet = quiet;
    // A recorded --force counts only for a checkpoint vouched for.
    args.force = force || (trust && args.force);
    if !trust {
        // Nor is the image sent to a host it names.
        if let Some(address) = args.display_server.take() {
            say!(
                "stochray: the checkpoint's command sends the image to {address} (--display-server); resume sends it to no host a checkpoint names (if the checkpoint is yours, resume it with --trust)"
            );
        }
        // Nor does it open a port the checkpoint names: the page would show
        // the render to, and take a stop from, whatever else runs here.
        if let Some(port) = args.preview_http.take() {
            say!(
                "stochray: the checkpoint's command serves a preview page on port {port} (--preview-http); resume opens no port a checkpoint names (if the checkpoint is yours, resume it with --trust)"
            );
        }
    }
    let confined = (!trust).then(|| checkpoint.clone());
    args.checkpoint = Some(checkpoint);
    run_render(args, Some((film, info)), confined.as_deref())
}

/// Renders `args`, continuing `resume`'s film if given. `confined`: the
/// checkpoint of a `resume` not vouched for, beside which every image the
/// command writes must be (`paths::check_resumed_outputs`).
fn run_render(
    args: RenderArgs,
    resume: Option<(Film, PartInfo)>,
    confined: Option<&Path>,
) -> Result<ExitCode, Error> {
    limits::check_render_options(&args)?;
    if args.scene == Path::new("-") && !args.scene.exists() {
        return Err(Error::Usage(
            "-: scenes are not read from standard input; give the scene's file \
             (its #includes are found beside it)"
                .into(),
        ));
    }
    let resumed = resume.is_some();
    if !(args.gamma > 0.0 && args.gamma.is_finite()) {
        return Err(Error::Usage(format!(
            "gamma {} must be positive",
            args.gamma
        )));
    }
    let start = Instant::now();
    let mut options = render_options(&args)?;
    let preprocessor = parse_options(&args)?;
    say_include_dirs_not_folders(&preprocessor.include_dirs);
    if let Some(swapped) = options
        .crop_fractions
        .as_ref()
        .and_then(stochray::render::swapped_crop_pairs)
    {
        say!("stochray: warning: -X: {swapped}; rendered swapped, as Rayshade does");
    }
    let loaded = job::parse(&SceneSource::Path(args.scene.clone()), &preprocessor)?;
    let parse_secs = start.elapsed().as_secs_f64();
    let frames = loaded.frame_times(&options)?;
    let desc = loaded.description();
    let quiet = args.quiet || desc.image.quiet;
    let verbose = args.verbose || desc.image.verbose;
    say_warnings(&desc.warnings, verbose);
    let output = match args.output.clone().or(args.rayshade_output.clone()) {
        Some(path) => path,
        None => match &desc.render.outfile {
            Some(name) => {
                let (path, warning) =
                    paths::outfile_path(name, &args.scene, desc.image.outfile_location.as_ref());
                if let Some(warning) = warning {
                    say!("stochray: {warning}");
                }
                path
            }
            None => args.scene.with_extension("png"),
        },
    };
    // Refuse an output we cannot write before spending time on the render.
    OutputFormat::from_path(&output)?;
    let aov = aov_request(&args.aov, &output)?;
    let samples_aov = aov.samples.clone();
    let aov_paths = aov.paths();
    if !aov_paths.is_empty() && frames.len() > 1 {
        return Err(Error::Usage("--aov is for single frames".into()));
    }
    if (args.display_server.is_some() || args.preview_http.is_some()) && frames.len() > 1 {
        return Err(Error::Usage(
            "--display-server and --preview-http are for single frames".into(),
        ));
    }
    if let Some(checkpoint) = confined {
        let mut written = vec![stochray::files::Role::new("the output", &output)];
        written.extend(
            aov_paths
                .iter()
                .map(|path| stochray::files::Role::new("the --aov file", path)),
        );
        paths::check_resumed_outputs(checkpoint, &written)?;
    }
    options.aovs = aov.files.iter().map(|(kind, _)| *kind).collect();
    // Denoising: the library and the filter checked before any work; the
    // albedo and normal guide it.
    let oidn = if args.denoise {
        for kind in [Aov::Albedo, Aov::Normal] {
            if !options.aovs.contains(&kind) {
                options.aovs.push(kind);
            }
        }
        if frames.len() > 1 {
            return Err(Error::Usage("--denoise is for single frames".into()));
        }
        stochray::denoise::check_filter(&loaded.pixel_filter(&options)?)?;
        Some(stochray::denoise::find(args.oidn_lib.as_deref())?)
    } else {
        None
    };
    // No output may replace an input or another output; found before any work.
    paths::check_render_files(
        loaded.sources(),
        &desc.input_files(),
        &paths::RenderOutputs {
            output: &output,
            frames: (frames.len() > 1).then(|| (frames[0].number, frames[frames.len() - 1].number)),
            checkpoint: args.checkpoint.as_deref(),
            aov: &aov_paths,
            derived_aov: &aov.derived,
            force: args.force,
            resuming: resumed,
        },
    )?;
    drop(desc);
    if frames.len() > 1 {
        animation::render_frames(&args, &loaded, &options, &frames, &output)?;
        return Ok(ExitCode::SUCCESS);
    }

    let build_start = Instant::now();
    let (scene, warnings) = loaded.scene(&options)?;
    let build_secs = build_start.elapsed().as_secs_f64();
    say_warnings(&warnings, verbose);
    if verbose {
        say!("{}", scene_statistics(&loaded.description(), &scene));
        say!(
            "stochray: loading: {parse_secs:.3} s reading the scene, {build_secs:.3} s building it"
        );
    }

    // The checkpoint's preview is a name the user never typed: a file there
    // that no interrupted run of this render wrote (one is resumed) is
    // someone's image, kept.
    let foreign_preview = match &args.checkpoint {
        Some(checkpoint) if !resumed => {
            std::fs::symlink_metadata(paths::checkpoint_preview(checkpoint)).is_ok()
        }
        // The interrupted run wrote its preview just after its last
        // checkpoint: an older file there is not its preview.
        Some(checkpoint) => {
            let modified = |path: &Path| std::fs::metadata(path).and_then(|m| m.modified()).ok();
            match (
                modified(&paths::checkpoint_preview(checkpoint)),
                modified(checkpoint),
            ) {
                (None, _) => false,
                (Some(preview), Some(film)) => preview < film,
                (Some(_), None) => true,
            }
        }
        None => false,
    };
    // Checkpoints: the film so far, periodically and when interrupted.
    let interrupted = Arc::new(AtomicBool::new(false));
    let terminated = Arc::new(AtomicBool::new(false));
    let mut command = Vec::new();
    if let Some(path) = &args.checkpoint {
        if OutputFormat::from_path(path)? != OutputFormat::Exr {
            return Err(Error::Usage(format!(
                "the checkpoint {} must be an .exr file",
                path.display()
            )));
        }
        // A resumed film keeps the command it records (see `with_command`).
        if !resumed {
            let folder = std::env::current_dir()
                .map_err(|e| Error::Usage(format!("no current folder: {e}")))?;
            // The command is kept as text in the film: a name that is not UTF-8
            // panicked here (`env::args`), and a lossy copy would resume elsewhere.
            let not_text = |what: String| {
                Error::Usage(format!(
                    "--checkpoint records the render's folder and arguments to resume it, and {what} is not UTF-8 text; rename it, or render without --checkpoint"
                ))
            };
            let Some(folder_text) = folder.to_str() else {
                return Err(not_text(format!("the folder {}", folder.display())));
            };
            command.push(folder_text.to_owned());
            for argument in std::env::args_os().skip(1) {
                let argument = argument
                    .into_string()
                    .map_err(|a| not_text(format!("the argument {}", Path::new(&a).display())))?;
                command.push(argument);
            }
        }
    }
    // A checkpointed render writes its checkpoint when interrupted, a
    // converging one the image it has; others stop at once.
    let converging =
        args.target_error.is_some() || args.time_budget.is_some() || args.mean_spp.is_some();
    if args.checkpoint.is_some() || converging {
        // A second signal while the first is being handled ends the process.
        signals::stop_gracefully(signals::StopFlags {
            interrupted: interrupted.clone(),
            terminated: terminated.clone(),
        })?;
    }
    // A checkpoint records the command that resumes it (a resumed one keeps its own).
    let with_command = |part: &PartInfo| {
        let mut part = part.clone();
        if part.command.is_empty() {
            part.command = command.clone();
        }
        part
    };
    // A periodic checkpoint that cannot be written (a full disk) is a
    // warning: the render goes on, and its image is written at the end (it
    // failed then with the whole render lost); the last checkpoint written,
    // whole, stays for a resume until then.
    let checkpoint_failed = AtomicBool::new(false);
    // Whether the checkpoint file is this run's to remove at the end.
    let checkpoint_written = AtomicBool::new(false);
    let write_checkpoint = |film: &Film, part: &PartInfo| {
        if let Some(path) = &args.checkpoint {
            checkpoint_written.store(true, Ordering::Relaxed);
            if let Err(e) = write_film(path, film, &with_command(part)) {
                if !checkpoint_failed.swap(true, Ordering::Relaxed) {
                    say!("stochray: {e}; the render goes on, to write its image at the end");
                }
            }
        }
    };

    // Watching: the snapshots go to tev and to the page from their threads.
    let live = (args.display_server.is_some() || args.preview_http.is_some()).then(|| {
        Arc::new(preview::LiveImage::new(
            scene.settings.width,
            scene.settings.height,
            interrupted.clone(),
        ))
    });
    let scene_name = args.scene.display().to_string();
    let tev = match (&args.display_server, &live) {
        (Some(address), Some(live)) => Some(
            preview::tev::start(address, scene_name.clone(), live.clone()).map_err(|e| {
                Error::Usage(format!(
                    "--display-server {address}: cannot connect ({}); is tev running?",
                    stochray::files::io_message(&e)
                ))
            })?,
        ),
        _ => None,
    };
    if let (Some(port), Some(live)) = (args.preview_http, &live) {
        let info = preview::http::PageInfo {
            scene: scene_name,
            gamma: args.gamma,
        };
        let address = preview::http::start(port, info, live.clone()).map_err(|e| {
            Error::Usage(format!(
                "--preview-http {port}: {}",
                stochray::files::io_message(&e)
            ))
        })?;
        say!("stochray: preview at http://{address}/");
    }

    let bar = progress_bar(
        quiet,
        scene.settings.width as u64 * scene.settings.height as u64,
    );
    let render_start = Instant::now();
    let report = |p: &Progress| {
        bar.set_position(p.pixels_done);
        let secs = render_start.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!("{}rays/s", si(p.rays_traced as f64 / secs)));
        if let Some(live) = &live {
            live.progress(p);
        }
    };
    let snapshot = |film: &Film| {
        if let Some(live) = &live {
            live.snapshot(film);
        }
    };
    let hooks = JobHooks {
        progress: Some(&report),
        cancel: Some(&interrupted),
        checkpoint: args
            .checkpoint
            .as_ref()
            .map(|_| &write_checkpoint as job::CheckpointSink),
        snapshot: live
            .as_ref()
            .map(|_| (&snapshot as job::SnapshotSink, preview::SNAPSHOT_EVERY)),
    };
    let resume = resume.map(|(film, part)| job::Resume { film, part });
    let out = loaded.render_from(&options, resume, &hooks)?;
    bar.finish_and_clear();
    if let Some(live) = &live {
        live.finish(&out.film);
    }
    if let Some(tev) = tev {
        // The last tiles reach the viewer before the process ends.
        let _ = tev.join();
    }
    let render_secs = render_start.elapsed().as_secs_f64();
    let region = out.region;

    let code = if terminated.load(Ordering::Relaxed) {
        EXIT_SIGTERM
    } else {
        EXIT_SIGINT
    };
    if !out.complete && args.checkpoint.is_none() {
        // A converging render: its image so far is as good as a shorter budget's.
        write_image(&output, &out.image, args.gamma)?;
        say!(
            "stochray: interrupted; the image so far is in {}",
            output.display()
        );
        return Ok(ExitCode::from(code));
    }
    if !out.complete {
        let checkpoint = args
            .checkpoint
            .as_ref()
            .expect("only checkpointed or converging renders are interrupted");
        write_film(checkpoint, &out.film, &with_command(&out.part))?;
        let preview = paths::checkpoint_preview(checkpoint);
        let preview_note = if foreign_preview {
            format!("no preview: {} was there before", preview.display())
        } else {
            write_image(&preview, &out.image, args.gamma)?;
            format!("preview {}", preview.display())
        };
        say!(
            "stochray: interrupted; checkpoint {} ({preview_note}); continue with: stochray resume {}",
            checkpoint.display(),
            checkpoint.display()
        );
        return Ok(ExitCode::from(code));
    }

    // A converged film is no part to merge (its counts vary): it is written
    // as its image, with the AOVs as layers of an EXR; so is a denoised one.
    let is_exr = OutputFormat::from_path(&output)? == OutputFormat::Exr;
    let write_flat = |image: &stochray::image_io::RgbImage| match out.aovs.as_ref() {
        Some(aovs) if is_exr => {
            let layers: Vec<_> = aovs
                .images
                .iter()
                .map(|(kind, layer)| (kind.channel_names(), layer))
                .collect();
            stochray::image_io::write_exr_with_layers(&output, image, &layers)
        }
        _ => write_image(&output, image, args.gamma),
    };
    let mut denoise_secs = None;
    if let Some(oidn) = &oidn {
        let denoise_start = Instant::now();
        let guide = |kind| out.aovs.as_ref().and_then(|a| a.get(kind));
        let clean =
            stochray::denoise::denoise(oidn, &out.image, guide(Aov::Albedo), guide(Aov::Normal))?;
        denoise_secs = Some(denoise_start.elapsed().as_secs_f64());
        write_flat(&clean)?;
    } else if out.converged_pixels.is_none() && is_exr {
        let mut part = out.part.clone();
        part.command.clear();
        write_film(&output, &out.film, &part)?;
    } else {
        write_flat(&out.image)?;
    }
    if let Some(paths) = &samples_aov {
        write_samples_aov(paths, &out.film, &region)?;
    }
    for (kind, path) in &aov.files {
        let image = out
            .aovs
            .as_ref()
            .and_then(|a| a.get(*kind))
            .expect("every AOV asked for is rendered");
        write_image(path, image, 1.0)?;
    }
    if !quiet {
        let rays = out.stats.total();
        let n = out.part.samples_per_axis;
        let spp = match out.converged_pixels {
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
        let denoised = denoise_secs.map_or(String::new(), |s| format!(", {s:.2} s denoising"));
        say!(
            "stochray: {}x{}, {}: {:.2} s ({:.2} s rendering{denoised}), {}rays ({}rays/s) -> {}",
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
        if resumed && !foreign_preview {
            let _ = std::fs::remove_file(paths::checkpoint_preview(checkpoint));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// An `-I` (or `-P "-I..."`) naming a file, not a folder, is searched for
/// nothing: cpp warns "not a directory" and goes on, and so does this. One
/// that does not exist is passed over without a word, as cpp does (a missing
/// include then names the folders searched).
fn say_include_dirs_not_folders(dirs: &[PathBuf]) {
    for dir in dirs {
        if std::fs::metadata(dir).is_ok_and(|m| !m.is_dir()) {
            say!(
                "stochray: warning: -I {}: not a folder; no #include is searched for in it",
                dir.display()
            );
        }
    }
}

/// What the summary line says of the samples: "16 spp" when every pixel of
/// the region has the same count (`nominal` when it has none), else the mean
/// (an adaptive `contrast` render, a `--samples-from` pass is its own count).
/// Warnings printed before the rest are summed up in one line (all with
/// `-v`): 100 000 `mtllib` lines naming missing files, or as many malformed
/// `#define`s, printed one line each.
const SHOWN_WARNINGS: usize = 100;

/// Prints `warnings`, the first [`SHOWN_WARNINGS`] of them unless `all`,
/// then how many more there were and where the last was.
pub(crate) fn say_warnings(warnings: &[stochray::Warning], all: bool) {
    let shown = if all {
        warnings.len()
    } else {
        warnings.len().min(SHOWN_WARNINGS)
    };
    for w in &warnings[..shown] {
        say!("stochray: {w}");
    }
    if let Some(last) = warnings.last().filter(|_| shown < warnings.len()) {
        say!(
            "stochray: {}: warning: and {} more warnings, the last here (-v shows all)",
            last.location,
            warnings.len() - shown
        );
    }
}

fn samples_per_pixel_text(film: &Film, region: &Region, nominal: u32) -> String {
    let mut total = 0u64;
    let (mut least, mut most) = (u32::MAX, 0u32);
    for y in region.y0..region.y1 {
        for x in region.x0..region.x1 {
            let count = film.pixel(x, y).count;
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
