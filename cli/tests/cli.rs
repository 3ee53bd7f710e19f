//! The command line end to end: good scenes render to every format; every kind
//! of bad input prints one `FILE:LINE:COL: message` line, exits with code 2,
//! writes no image and never panics.

use std::path::Path;
use std::process::Output;

mod common;
use common::{scratch, stochray};

const TINY: &str = "screen 24 16\nsamples 2\neyep 0 -6 2\nlookp 0 0 0.5\n\
    light 1 point 4 -4 8\n\
    surface red ambient 0.1 0 0 diffuse 0.8 0.1 0.1 specular 0.3 0.3 0.3 specpow 20\n\
    sphere red 1 0 0 1\nplane red 0 0 0 0 0 1\n";

fn render(dir: &Path, scene: &str, out: &str) -> Output {
    let path = dir.join("scene.ray");
    std::fs::write(&path, scene).unwrap();
    stochray()
        .arg("render")
        .arg(&path)
        .arg("-o")
        .arg(dir.join(out))
        .arg("-q")
        .output()
        .unwrap()
}

#[test]
fn renders_every_output_format() {
    let dir = scratch("formats");
    for out in ["a.png", "a.ppm", "a.jpg", "a.exr"] {
        let o = render(&dir, TINY, out);
        assert!(
            o.status.success(),
            "{out}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let img = image::open(dir.join(out)).unwrap_or_else(|e| panic!("{out} decodes: {e}"));
        assert_eq!((img.width(), img.height()), (24, 16));
    }
    // The directory holds only the scene and the four images: no temporary left behind.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 5);
}

#[test]
fn command_line_overrides_resolution() {
    let dir = scratch("override");
    let path = dir.join("scene.ray");
    std::fs::write(&path, TINY).unwrap();
    let out = dir.join("o.png");
    let o = stochray()
        .args(["render", "-q", "-R", "10", "7", "-S", "1"])
        .arg(&path)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (10, 7));
}

#[test]
fn help_explains_every_option() {
    let o = stochray().args(["render", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "-o",
        "-S",
        "-R",
        "-D",
        "-p",
        "-n",
        "-G",
        "--threads",
        "--seed",
        "--quiet",
        "--sampler",
    ] {
        assert!(help.contains(flag), "help mentions {flag}:\n{help}");
    }
}

/// Runs a bad scene and checks the contract; returns stderr for further checks.
fn expect_bad_input(name: &str, scene: &str, line: u32, column: u32) -> String {
    let dir = scratch(name);
    let o = render(&dir, scene, "out.png");
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{name}: exit code, stderr: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    let location = format!("scene.ray:{line}:{column}: ");
    assert!(
        stderr.contains(&location),
        "{name}: expected '{location}' in: {stderr}"
    );
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "{name}: one line: {stderr}"
    );
    assert!(!dir.join("out.png").exists(), "{name}: no image written");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "{name}: nothing but the scene"
    );
    stderr
}

#[test]
fn unknown_keyword() {
    let e = expect_bad_input("unknown", "sphere 1 0 0 0\n  frobnicate 3\n", 2, 3);
    assert!(e.contains("frobnicate"), "{e}");
}

#[test]
fn missing_argument_at_end_of_file() {
    expect_bad_input("missing", "light 1 point 0 0 5\nsphere 1 0 0", 2, 13);
}

#[test]
fn non_numeric_argument() {
    let e = expect_bad_input("nonnumeric", "sphere 1 0 abc 0\n", 1, 12);
    assert!(e.contains("abc"), "{e}");
}

#[test]
fn undefined_surface_name_suggests_the_nearest() {
    let e = expect_bad_input(
        "undefined",
        "surface chrome specular 1 1 1\nsphere chrom 1 0 0 0\n",
        2,
        8,
    );
    assert!(e.contains("chrome"), "suggests the defined name: {e}");
}

#[test]
fn missing_texture_file() {
    let e = expect_bad_input(
        "texture",
        "surface s diffuse 1 1 1\nsphere s 1 0 0 0\n  texture image nowhere.png\n",
        3,
        3,
    );
    assert!(e.contains("nowhere.png"), "{e}");
}

#[test]
fn negative_radius_alone_leaves_nothing_to_render() {
    // As in Rayshade: the sphere is dropped with a warning ("Degenerate
    // sphere"), and a scene with nothing left is refused.
    let e = expect_bad_input("radius", "sphere -1 0 0 0\n", 1, 1);
    assert!(e.contains("no objects"), "{e}");
}

#[test]
fn empty_file() {
    expect_bad_input("empty", "", 1, 1);
}

#[test]
fn unknown_output_format_is_a_usage_error() {
    let dir = scratch("format");
    let o = render(&dir, TINY, "out.bmpx");
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.join("out.bmpx").exists());
}

#[test]
fn missing_scene_file() {
    let o = stochray()
        .args(["render", "-q", "no-such-scene.ray"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-scene.ray"));
}

/// Runs `stochray render` with extra arguments on the tiny scene; expects a
/// refusal (exit 2, one line containing `needle`, no image).
fn expect_refusal(name: &str, extra: &[&str], needle: &str) {
    let dir = scratch(name);
    let path = dir.join("scene.ray");
    std::fs::write(&path, TINY).unwrap();
    let out = dir.join("o.png");
    let o = stochray()
        .args(["render", "-q"])
        .arg(&path)
        .arg("-o")
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
    assert!(
        stderr.contains(needle),
        "{name}: expected '{needle}' in {stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn a_frame_too_big_for_memory_is_refused_before_rendering() {
    // 60000² pixels need hundreds of GiB: refused at once, saying how much.
    expect_refusal("huge", &["-R", "60000", "60000"], "GiB");
    expect_refusal(
        "limit",
        &["--max-memory", "1K"],
        "more than the limit of 1 KiB",
    );
}

#[test]
fn overflowing_sizes_and_sample_counts_are_refused() {
    expect_refusal("wide", &["-R", "100000", "10"], "exceeds the limit");
    // -S is capped where the scene's `samples` is.
    expect_refusal("samples", &["-S", "100000"], "out of range (1 to 256)");
    expect_refusal("zero", &["-S", "0"], "out of range (1 to 256)");
}
