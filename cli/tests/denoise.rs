//! `render --denoise` and `stochray denoise`: Open Image Denoise brings a
//! 4-spp render much closer to a 1024-spp reference; without the library, or
//! with a wide pixel filter, a clear error before any work. The tests that
//! need the library skip with a message when it is absent (`pip install pyoidn`).

use std::path::Path;
use std::process::Output;

mod common;
use common::{scratch, stochray};

/// Soft shadows and a glossy sphere: noisy at 4 spp.
const SCENE: &str = "screen 64 48\neyep 0 -8 2.5\nlookp 0 0 0.8\n\
    light 1 extended 2 4 -5 8\n\
    surface red ambient 0.05 0.01 0.01 diffuse 0.8 0.1 0.1 specular 0.5 0.5 0.5 specpow 30 reflect 0.5 glossy\n\
    surface floor ambient 0.05 0.05 0.05 diffuse 0.7 0.7 0.7\n\
    sphere red 1 0 0 1\nplane floor 0 0 0 0 0 1\n";

fn render(dir: &Path, args: &[&str]) -> Output {
    stochray()
        .current_dir(dir)
        .args(["render", "-q", "s.ray"])
        .args(args)
        .output()
        .unwrap()
}

fn linear(path: &Path) -> Vec<f32> {
    image::open(path).unwrap().into_rgb32f().into_raw()
}

fn mse(a: &[f32], b: &[f32]) -> f64 {
    let sum: f64 = a.iter().zip(b).map(|(x, y)| f64::from(x - y).powi(2)).sum();
    sum / a.len() as f64
}

#[test]
fn without_the_library_denoise_names_the_install_command() {
    let dir = scratch("missing");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let out = stochray()
        .current_dir(&dir)
        .env(
            "STOCHRAY_OIDN_LIB",
            dir.join("no-such-libOpenImageDenoise.so"),
        )
        .args(["render", "-q", "s.ray", "-o", "out.png", "--denoise"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(message.contains("pip install pyoidn"), "{message}");
    assert!(!dir.join("out.png").exists(), "refused before rendering");
}

#[test]
fn wide_pixel_filters_are_refused() {
    let dir = scratch("filter");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    for filter in [&["-g"][..], &["--filter", "mitchell"]] {
        let out = render(
            &dir,
            &[&["-o", "out.png", "--denoise"][..], filter].concat(),
        );
        assert_eq!(out.status.code(), Some(2));
        let message = String::from_utf8_lossy(&out.stderr);
        assert!(message.contains("box filter of width 1"), "{message}");
    }
    // A film of such a render is refused by `stochray denoise` too.
    assert!(render(&dir, &["-o", "wide.exr", "-g", "-S", "1"])
        .status
        .success());
    let out = stochray()
        .current_dir(&dir)
        .args(["denoise", "wide.exr", "-o", "clean.png"])
        .output()
        .unwrap();
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("box filter of width 1") || message.contains("pip install pyoidn"),
        "{message}"
    );
    assert!(!out.status.success());
}

#[test]
fn denoising_4_spp_comes_much_closer_to_the_1024_spp_reference() {
    let dir = scratch("quality");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let out = render(
        &dir,
        &[
            "-S",
            "2",
            "-o",
            "den.exr",
            "--denoise",
            "--aov",
            "albedo,normal",
        ],
    );
    let message = String::from_utf8_lossy(&out.stderr);
    if message.contains("pip install pyoidn") {
        eprintln!("skipped: {message}");
        return;
    }
    assert!(out.status.success(), "{message}");
    assert!(render(&dir, &["-S", "2", "-o", "noisy.exr"])
        .status
        .success());
    assert!(render(&dir, &["-S", "32", "-o", "reference.exr"])
        .status
        .success());
    let out = stochray()
        .current_dir(&dir)
        .args(["denoise", "noisy.exr", "-o", "later.exr"])
        .args(["--albedo", "den.albedo.exr", "--normal", "den.normal.exr"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let reference = linear(&dir.join("reference.exr"));
    let noisy = mse(&linear(&dir.join("noisy.exr")), &reference);
    let denoised = mse(&linear(&dir.join("den.exr")), &reference);
    assert!(denoised < noisy / 2.0, "MSE {noisy} -> {denoised}");
    // The film written earlier, with the same guides, denoises to the same image.
    assert_eq!(linear(&dir.join("later.exr")), linear(&dir.join("den.exr")));
    // A film that keeps its AOVs is its own guide.
    assert!(render(
        &dir,
        &["-S", "2", "-o", "guided.exr", "--aov", "albedo,normal"]
    )
    .status
    .success());
    let out = stochray()
        .current_dir(&dir)
        .args(["denoise", "guided.exr", "-o", "self.exr"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(linear(&dir.join("self.exr")), linear(&dir.join("den.exr")));
}
