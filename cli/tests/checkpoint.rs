//! Checkpoints: a render interrupted by SIGINT or SIGTERM writes its film and
//! exits 130 or 143; `stochray resume` finishes it, and the result equals the
//! render made in one go, byte for byte. Damaged or foreign checkpoints are
//! refused with a clear message.

use std::path::{Path, PathBuf};
use std::process::Child;

mod common;
use common::{interrupt, scratch, start_checkpointed_with, stochray};

/// Takes a few seconds at 16×16 samples: long enough to interrupt.
const SCENE: &str = "screen 160 120\nsamples 16\neyep 0 -8 2.5\nlookp 0 0 0.8\n\
    light 1 extended 1.5 4 -5 8\n\
    surface red ambient 0.1 0.02 0.02 diffuse 0.8 0.1 0.1 specular 0.4 0.4 0.4 specpow 30\n\
    surface chrome specular 0.9 0.9 0.9 specpow 50 reflect 0.9 glossy\n\
    surface floor ambient 0.1 0.1 0.1 diffuse 0.7 0.7 0.7\n\
    sphere red 1 -1.2 0 1\nsphere chrome 1 1.2 0.5 1\nplane floor 0 0 0 0 0 1\n";

fn start_checkpointed(dir: &Path) -> Child {
    start_checkpointed_with(dir, &[])
}

fn setup(name: &str) -> PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = stochray()
        .current_dir(&dir)
        .args(["render", "-q", "s.ray", "-o", "once.png"])
        .output()
        .unwrap();
    assert!(o.status.success());
    dir
}

fn resume(dir: &Path, checkpoint: &str) -> std::process::Output {
    stochray()
        .current_dir(dir)
        .args(["resume", "-q", checkpoint])
        .output()
        .unwrap()
}

#[test]
fn sigint_then_resume_equals_the_uninterrupted_render() {
    let dir = setup("sigint");
    let mut child = start_checkpointed(&dir);
    assert_eq!(interrupt(&mut child, &dir, "-INT"), 130);
    assert!(dir.join("ck.exr").exists() && dir.join("ck.preview.png").exists());
    assert!(
        !dir.join("out.png").exists(),
        "no final image from an interrupted render"
    );
    let o = resume(&dir, "ck.exr");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        std::fs::read(dir.join("once.png")).unwrap()
    );
    assert!(
        !dir.join("ck.exr").exists(),
        "the checkpoint is removed once the image is written"
    );
}

#[test]
fn sigterm_exits_143_and_resumes_too() {
    let dir = setup("sigterm");
    let mut child = start_checkpointed(&dir);
    assert_eq!(interrupt(&mut child, &dir, "-TERM"), 143);
    // Resume from another folder: the checkpoint knows where the render ran.
    let o = stochray()
        .current_dir(std::env::temp_dir())
        .args(["resume", "-q"])
        .arg(dir.join("ck.exr"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        std::fs::read(dir.join("once.png")).unwrap()
    );
}

/// An unfinished render's checkpoint is work no other command may throw
/// away: a second render naming it as its checkpoint (without `-c`) used to
/// write over it and remove it at the end, exit 0. Every kind of output that
/// names it is refused; the render it belongs to still resumes.
#[test]
fn no_command_writes_over_an_unfinished_renders_checkpoint() {
    let dir = setup("foreign-output");
    let mut child = start_checkpointed(&dir);
    assert_eq!(interrupt(&mut child, &dir, "-INT"), 130);
    let kept = std::fs::read(dir.join("ck.exr")).unwrap();
    std::fs::write(
        dir.join("other.ray"),
        SCENE.replace("screen 160 120", "screen 8 8"),
    )
    .unwrap();
    for args in [
        &[
            "render",
            "-q",
            "other.ray",
            "-o",
            "o.png",
            "--checkpoint",
            "ck.exr",
        ][..],
        &["render", "-q", "other.ray", "-o", "ck.exr"],
        &[
            "render",
            "-q",
            "other.ray",
            "-o",
            "o.png",
            "--aov",
            "samples=ck.exr",
            "--mean-spp",
            "8",
        ],
        &["convert", "once.png", "ck.exr"],
        &["texture", "brick", "ck.exr", "--size", "4"],
        &["diff", "once.png", "once.png", "--error-image", "ck.exr"],
    ] {
        let o = stochray().current_dir(&dir).args(args).output().unwrap();
        let message = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {message}");
        assert!(
            message.contains("checkpoint of an unfinished render"),
            "{args:?}: {message}"
        );
        assert_eq!(std::fs::read(dir.join("ck.exr")).unwrap(), kept, "{args:?}");
    }
    let o = resume(&dir, "ck.exr");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        std::fs::read(dir.join("once.png")).unwrap()
    );
}

#[test]
fn damaged_and_foreign_checkpoints_are_refused() {
    let dir = setup("damaged");
    let mut child = start_checkpointed(&dir);
    assert_eq!(interrupt(&mut child, &dir, "-INT"), 130);
    let bytes = std::fs::read(dir.join("ck.exr")).unwrap();
    std::fs::write(dir.join("cut.exr"), &bytes[..bytes.len() / 3]).unwrap();
    std::fs::write(dir.join("junk.exr"), b"not an exr at all").unwrap();
    for (file, needle) in [("cut.exr", "cut.exr"), ("junk.exr", "junk.exr")] {
        let o = resume(&dir, file);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {stderr}");
        assert!(
            stderr.contains(needle) && !stderr.contains("panicked"),
            "{stderr}"
        );
    }
    // A film that is not a checkpoint (a finished render's EXR).
    let o = stochray()
        .current_dir(&dir)
        .args(["render", "-q", "s.ray", "-R", "8", "6", "-o", "plain.exr"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = resume(&dir, "plain.exr");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a checkpoint"));
    // The scene changed since the checkpoint.
    std::fs::write(
        dir.join("s.ray"),
        SCENE.replace("samples 16", "samples 16\nbackground 0 0 1"),
    )
    .unwrap();
    let o = resume(&dir, "ck.exr");
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("changed"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn a_gaussian_filtered_render_resumes_to_the_same_bytes() {
    // Tiles splat into their neighbours: a checkpoint holds finished tiles'
    // splats in unfinished tiles' pixels, and the resume must add the rest.
    let dir = setup("gaussian");
    let once = stochray()
        .current_dir(&dir)
        .args(["render", "-q", "s.ray", "-o", "once-g.png", "-g"])
        .output()
        .unwrap();
    assert!(once.status.success());
    assert_ne!(
        std::fs::read(dir.join("once-g.png")).unwrap(),
        std::fs::read(dir.join("once.png")).unwrap(),
        "the filter changes the image"
    );
    let mut child = start_checkpointed_with(&dir, &["-g"]);
    assert_eq!(interrupt(&mut child, &dir, "-INT"), 130);
    let o = resume(&dir, "ck.exr");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        std::fs::read(dir.join("once-g.png")).unwrap()
    );
}

/// Editing a texture between the interrupt and the resume would mix two
/// images in one render: the resume is refused, and says which file changed.
#[test]
fn an_edited_texture_refuses_the_resume_and_is_named() {
    let dir = scratch("texture");
    std::fs::write(dir.join("tex.ppm"), b"P3 2 1 255 200 20 20 20 20 200\n").unwrap();
    let textured = SCENE.replace(
        "sphere red 1 -1.2 0 1\n",
        "sphere red 1 -1.2 0 1 texture image tex.ppm map spherical\n",
    );
    std::fs::write(dir.join("s.ray"), textured).unwrap();
    let mut child = start_checkpointed(&dir);
    assert_eq!(interrupt(&mut child, &dir, "-INT"), 130);
    std::fs::write(dir.join("tex.ppm"), b"P3 2 1 255 20 200 20 20 20 200\n").unwrap();
    let o = resume(&dir, "ck.exr");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("the image texture") && stderr.contains("tex.ppm changed"),
        "{stderr}"
    );
    // Put back as it was, the texture resumes.
    std::fs::write(dir.join("tex.ppm"), b"P3 2 1 255 200 20 20 20 20 200\n").unwrap();
    let o = resume(&dir, "ck.exr");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn interrupted_converging_renders_resume_to_the_same_bytes() {
    // Deterministic budgets: a sample budget, and a target error.
    for (name, budget) in [
        ("mean-spp", ["--mean-spp", "48"]),
        ("target-error", ["--target-error", "0.05"]),
    ] {
        let dir = setup(name);
        let straight = stochray()
            .current_dir(&dir)
            .args(["render", "-q", "s.ray", "-o", "straight.png"])
            .args(budget)
            .output()
            .unwrap();
        assert!(straight.status.success());
        let mut child = start_checkpointed_with(&dir, &budget);
        assert_eq!(interrupt(&mut child, &dir, "-INT"), 130, "{name}");
        assert!(!dir.join("out.png").exists(), "{name}: no final image yet");
        let o = resume(&dir, "ck.exr");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            std::fs::read(dir.join("out.png")).unwrap()
                == std::fs::read(dir.join("straight.png")).unwrap(),
            "{name}: the resumed image differs"
        );
    }
}

#[test]
fn resume_writes_over_a_derived_name_only_with_force() {
    let dir = setup("resume-force");
    let mut child = start_checkpointed_with(&dir, &["--aov", "albedo"]);
    assert_eq!(interrupt(&mut child, &dir, "-INT"), 130);
    // While the render waits, a file of the user's appears at the name the
    // albedo layer would take (made from `-o out.png`).
    std::fs::write(dir.join("out.albedo.exr"), b"precious").unwrap();
    let resume_with = |extra: &[&str]| {
        stochray()
            .current_dir(&dir)
            .args(["resume", "-q"])
            .args(extra)
            .arg("ck.exr")
            .output()
            .unwrap()
    };
    // A checkpoint not vouched for writes over nothing, --force or not; one
    // vouched for writes over a derived name only with --force.
    for (extra, needle) in [
        (&[][..], "--trust"),
        (&["--force"][..], "--trust"),
        (&["--trust"][..], "--force"),
    ] {
        let o = resume_with(extra);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {stderr}");
        assert!(
            stderr.contains("out.albedo.exr") && stderr.contains(needle),
            "{extra:?}: {stderr}"
        );
        assert_eq!(
            std::fs::read(dir.join("out.albedo.exr")).unwrap(),
            b"precious"
        );
        assert!(!dir.join("out.png").exists());
    }
    let o = resume_with(&["--trust", "--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_ne!(
        std::fs::read(dir.join("out.albedo.exr")).unwrap(),
        b"precious"
    );
    assert_eq!(
        std::fs::read(dir.join("out.png")).unwrap(),
        std::fs::read(dir.join("once.png")).unwrap()
    );
}
