//! What each command reads and writes, checked before any work: no output may
//! be an input (the scene, an include, a texture, the checkpoint resumed) or
//! another output of the same command, and every output's folder must exist
//! and be writable. The checks themselves are `stochray::files`.

use std::path::{Component, Path, PathBuf};

use stochray::error::SourceLocation;
use stochray::files::{
    check_outputs, lock_beside, remove_stale_temporaries, FileIdentity, FileLock, LockRefused, Role,
};
use stochray::image_io::is_checkpoint;
use stochray::scene::description::InputFile;
use stochray::Error;

use crate::animation::numbered_output;

/// The files a render writes besides its image.
pub struct RenderOutputs<'a> {
    /// The image, or the name frames are numbered from.
    pub output: &'a Path,
    /// The first and last frame numbers of an animation (`None`: a still).
    pub frames: Option<(u32, u32)>,
    pub checkpoint: Option<&'a Path>,
    /// `--aov` files.
    pub aov: &'a [PathBuf],
    /// Those of `aov` named from the output, not by the user.
    pub derived_aov: &'a [PathBuf],
    /// `--force`: files at names made from the output may be written over.
    pub force: bool,
    /// The render continues from its checkpoint (`resume`, `-c`), which it
    /// then writes again.
    pub resuming: bool,
}

/// Where an interrupted render's preview goes, beside its checkpoint.
pub fn checkpoint_preview(checkpoint: &Path) -> PathBuf {
    checkpoint.with_extension("preview.png")
}

/// Refuses a render whose outputs collide with its inputs (`sources`: the
/// scene and its includes; `data`: the textures, colour maps and height
/// fields it will read) or with each other; then removes what killed runs
/// left beside the outputs.
pub fn check_render_files(
    sources: &[PathBuf],
    data: &[InputFile],
    outputs: &RenderOutputs,
) -> Result<(), Error> {
    let mut inputs: Vec<Role> = Vec::with_capacity(sources.len() + data.len());
    for (i, source) in sources.iter().enumerate() {
        let what = if i == 0 {
            "the scene"
        } else {
            "the include file"
        };
        inputs.push(Role::new(what, source));
    }
    inputs.extend(
        data.iter()
            .map(|file| Role::new(file.kind.role(), &file.path)),
    );
    let mut written = Vec::new();
    match outputs.frames {
        None => written.push(Role::new("the output", outputs.output)),
        Some((first, last)) => {
            written.push(Role::new(
                "the first frame",
                numbered_output(outputs.output, first),
            ));
            // Only the frames an input could be: listing a million names
            // would take longer than the check is worth.
            for input in &inputs {
                if let Some(frame) = frame_number_of(outputs.output, &input.path) {
                    if (first..=last).contains(&frame) && frame != first {
                        written.push(Role::new(
                            format!("frame {frame}"),
                            numbered_output(outputs.output, frame),
                        ));
                    }
                }
            }
        }
    }
    if let Some(checkpoint) = outputs.checkpoint {
        written.push(Role::new("the checkpoint", checkpoint));
        written.push(Role::new(
            "the checkpoint's preview",
            checkpoint_preview(checkpoint),
        ));
    }
    written.extend(
        outputs
            .aov
            .iter()
            .map(|file| Role::new("the --aov file", file)),
    );
    check_outputs(&inputs, &written)?;
    let own_checkpoint = outputs.checkpoint.filter(|_| outputs.resuming);
    refuse_writing_over_checkpoints(&written, own_checkpoint)?;
    refuse_a_used_checkpoint_name(outputs)?;
    if !outputs.force {
        refuse_derived_names_that_exist(outputs)?;
    }
    for output in &written {
        remove_stale_temporaries(&output.path, &inputs);
    }
    Ok(())
}

/// Where a scene's `outfile` is written: beside the scene (or below it). A
/// scene from elsewhere naming the absolute path of a user's thesis or
/// `../x.png` would write over a file of the user's far from it, so such a
/// name keeps only its last part, written beside the scene, with a warning
/// naming the statement's place (the render goes on, as Rayshade's would).
/// `-o` writes anywhere.
pub fn outfile_path(
    name: &str,
    scene: &Path,
    location: Option<&SourceLocation>,
) -> (PathBuf, Option<String>) {
    let folder = scene.parent().unwrap_or(Path::new(""));
    let climbs = Path::new(name)
        .components()
        .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir));
    if !climbs {
        return (folder.join(name), None);
    }
    let path = match Path::new(name).file_name() {
        Some(last) => folder.join(last),
        None => scene.with_extension("png"),
    };
    let place = match location {
        Some(location) => format!("{location}: "),
        None => format!("{}: ", scene.display()),
    };
    let warning = format!(
        "{place}warning: outfile {name} lies outside the scene's folder; writing {} instead (give -o {name} to write there)",
        path.display()
    );
    (path, Some(warning))
}

/// `resume` of a checkpoint not vouched for (`--trust`): the command it
/// records may come from anyone, so the images it writes must lie in the
/// checkpoint's own folder (or below it) and must not exist yet; a forged
/// checkpoint could otherwise name any image of the user's to write over.
pub fn check_resumed_outputs(checkpoint: &Path, outputs: &[Role]) -> Result<(), Error> {
    let folder = checkpoint.parent().unwrap_or(Path::new("."));
    let folder = std::fs::canonicalize(folder).map_err(|e| Error::file(folder.display(), e))?;
    for output in outputs {
        let identity =
            FileIdentity::of(&output.path).map_err(|e| Error::file(output.path.display(), e))?;
        let advice =
            "the file may come from anyone; if the checkpoint is yours, resume it with --trust";
        if !identity.canonical().starts_with(&folder) {
            return Err(Error::Usage(format!(
                "the checkpoint's command writes {} {} outside the checkpoint's folder {}; resume writes only beside its checkpoint ({advice})",
                output.what,
                identity.canonical().display(),
                folder.display()
            )));
        }
        if std::fs::symlink_metadata(&output.path).is_ok() {
            return Err(Error::Usage(format!(
                "the checkpoint's command writes {} {}, which exists; resume writes over no file ({advice}, or move the file away)",
                output.what,
                identity.canonical().display()
            )));
        }
    }
    Ok(())
}

/// A render's checkpoint is its scratch file: written over while it runs and
/// removed when it ends. Named over a file that is there already (a
/// finished film, anything), that file would be lost; only the checkpoint
/// a render continues (`-c`, `resume`) may exist.
fn refuse_a_used_checkpoint_name(outputs: &RenderOutputs) -> Result<(), Error> {
    match outputs.checkpoint {
        Some(checkpoint)
            if !outputs.resuming && std::fs::symlink_metadata(checkpoint).is_ok() =>
        {
            Err(Error::Usage(format!(
                "the checkpoint {} exists; a render writes its checkpoint over the file and removes it at the end, so name one that does not exist",
                checkpoint.display()
            )))
        }
        _ => Ok(()),
    }
}

/// The frames of `-N` and `--aov`'s default names are made from the output's
/// name: the user never typed them, and a file there may be anyone's (a
/// photo called `out.0001.png`, another render's `out.albedo.exr`), which
/// the render cannot tell from its own earlier output. Such a file stops
/// the render before any work unless `--force` says to write over it, as
/// `ffmpeg` and `cp -n` keep what they were not told to replace.
fn refuse_derived_names_that_exist(outputs: &RenderOutputs) -> Result<(), Error> {
    let refuse = |path: &Path, what: &str| {
        Error::Usage(format!(
            "{} exists, and {what} would be written over it (a name made from the output {}); move it away, or give --force to write over it",
            path.display(),
            outputs.output.display()
        ))
    };
    for derived in outputs.derived_aov {
        let written = outputs.aov.contains(derived);
        if written && std::fs::symlink_metadata(derived).is_ok() {
            return Err(refuse(derived, "an --aov image"));
        }
    }
    let Some((first, last)) = outputs.frames else {
        return Ok(());
    };
    // One look at the folder, however many frames: a million names asked
    // for one by one would take longer than the render of a small frame.
    let folder = match outputs.output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let Ok(entries) = std::fs::read_dir(folder) else {
        return Ok(());
    };
    let mut existing: Option<u32> = None;
    for entry in entries.flatten() {
        let candidate = folder.join(entry.file_name());
        if let Some(frame) = frame_number_of(outputs.output, &candidate) {
            if (first..=last).contains(&frame) && existing.is_none_or(|e| frame < e) {
                existing = Some(frame);
            }
        }
    }
    match existing {
        Some(frame) => Err(refuse(
            &numbered_output(outputs.output, frame),
            &format!("frame {frame}"),
        )),
        None => Ok(()),
    }
}

/// Refuses outputs that are an unfinished render's checkpoint (`resumed`,
/// the one this render continues from, excepted): writing over one, or
/// removing it at the end as a render does its own, throws away hours of
/// work that `stochray resume` would have finished.
fn refuse_writing_over_checkpoints(outputs: &[Role], resumed: Option<&Path>) -> Result<(), Error> {
    for output in outputs {
        if Some(output.path.as_path()) == resumed || !is_checkpoint(&output.path) {
            continue;
        }
        let path = output.path.display();
        return Err(Error::Usage(format!(
            "{} {path} already holds the checkpoint of an unfinished render; finish it with \
             `stochray resume {path}` (or `-c`), or remove it to write there",
            output.what
        )));
    }
    Ok(())
}

/// " of user N" where another user than this one owns the lock file.
fn another_users(lock: &Path) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        // SAFETY: geteuid has no preconditions and cannot fail.
        let user = unsafe { libc::geteuid() };
        if let Ok(owner) = std::fs::symlink_metadata(lock).map(|m| m.uid()) {
            if owner != user {
                return format!(" of user {owner}");
            }
        }
    }
    let _ = lock;
    String::new()
}

/// A checkpoint held by one render or resume, for as long as it runs: two
/// renders of one checkpoint wrote their films over each other's, and the
/// first to end removed the file the other would resume from. `None` where
/// no lock can be made (a missing or read-only folder: the checks of the
/// outputs say so, before any work).
pub fn lock_checkpoint(checkpoint: &Path) -> Result<Option<FileLock>, Error> {
    lock_beside(checkpoint).map_err(|refused| match refused {
        LockRefused::Held(lock) => Error::Usage(format!(
            "the checkpoint {} is in use: another render or resume{} holds its lock {}; wait for it to end, or name another checkpoint",
            checkpoint.display(),
            another_users(&lock),
            lock.display()
        )),
        LockRefused::Foreign { lock, owner } => Error::Usage(format!(
            "the checkpoint {} may be in use: its lock file {} is user {owner}'s, who may be \
             rendering it, and this user cannot open it; if their render has ended, they \
             (or root) may remove it, or name another checkpoint",
            checkpoint.display(),
            lock.display()
        )),
        LockRefused::Unsafe { lock, why } => Error::Usage(format!(
            "cannot lock the checkpoint {}: its lock file {} is taken ({why}); \
             stochray does not follow or share it: remove it, or name another checkpoint",
            checkpoint.display(),
            lock.display()
        )),
    })
}

/// The frame number `candidate` would have as a numbered output of `output`
/// (`out.0012.png` of `out.png`: 12), compared by file name only.
fn frame_number_of(output: &Path, candidate: &Path) -> Option<u32> {
    let name = candidate.file_name()?.to_str()?;
    let stem = output.file_stem()?.to_str()?;
    let rest = name.strip_prefix(stem)?.strip_prefix('.')?;
    let digits = match output.extension() {
        Some(ext) => rest.strip_suffix(ext.to_str()?)?.strip_suffix('.')?,
        None => rest,
    };
    let frame: u32 = digits.parse().ok()?;
    (format!("{frame:04}") == digits).then_some(frame)
}

/// `merge`: the output is none of the parts.
pub fn check_merge_files(parts: &[PathBuf], output: &Path) -> Result<(), Error> {
    let inputs: Vec<Role> = parts.iter().map(|p| Role::new("the part", p)).collect();
    check_one_output(&inputs, Role::new("the output", output))
}

/// The checks of a command with one output (`merge`, `diff --error-image`,
/// `convert`, `denoise`, `texture`): it is none of `inputs`, and no
/// unfinished render's checkpoint; then what killed runs left beside it goes.
fn check_one_output(inputs: &[Role], output: Role) -> Result<(), Error> {
    let written = [output];
    check_outputs(inputs, &written)?;
    refuse_writing_over_checkpoints(&written, None)?;
    remove_stale_temporaries(&written[0].path, inputs);
    Ok(())
}

/// `diff --error-image`: the picture is neither image compared nor the mask.
pub fn check_diff_files(
    image: &Path,
    reference: &Path,
    mask: Option<&Path>,
    error_image: Option<&Path>,
) -> Result<(), Error> {
    let Some(error_image) = error_image else {
        return Ok(());
    };
    let mut inputs = vec![
        Role::new("the image", image),
        Role::new("the reference", reference),
    ];
    inputs.extend(mask.map(|m| Role::new("the mask", m)));
    check_one_output(&inputs, Role::new("the error image", error_image))
}

/// `convert`: the output is not the input.
pub fn check_convert_files(input: &Path, output: &Path) -> Result<(), Error> {
    check_one_output(
        &[Role::new("the image converted", input)],
        Role::new("the output", output),
    )
}

/// `denoise`: the output is neither the image denoised nor a guide image.
pub fn check_denoise_files(
    input: &Path,
    albedo: Option<&Path>,
    normal: Option<&Path>,
    output: &Path,
) -> Result<(), Error> {
    let mut inputs = vec![Role::new("the image denoised", input)];
    inputs.extend(albedo.map(|a| Role::new("the albedo image", a)));
    inputs.extend(normal.map(|n| Role::new("the normal image", n)));
    check_one_output(&inputs, Role::new("the output", output))
}

/// `texture`: only the output's folder is checked.
pub fn check_texture_output(output: &Path) -> Result<(), Error> {
    check_one_output(&[], Role::new("the output", output))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_are_read_back_from_numbered_names() {
        let output = Path::new("dir/out.png");
        for frame in [0, 7, 12345] {
            assert_eq!(
                frame_number_of(output, &numbered_output(output, frame)),
                Some(frame)
            );
        }
        assert_eq!(frame_number_of(output, Path::new("out.7.png")), None);
        assert_eq!(frame_number_of(output, Path::new("out.png")), None);
        assert_eq!(frame_number_of(output, Path::new("out.0001.exr")), None);
        assert_eq!(
            frame_number_of(Path::new("film"), Path::new("film.0003")),
            Some(3)
        );
    }
}
