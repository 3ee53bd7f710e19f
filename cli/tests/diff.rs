//! `stochray diff`: identical images have no error; a known offset gives the
//! analytic RMSE and PSNR; mismatched sizes and unreadable files are refused.

use std::path::Path;

use image::{DynamicImage, Rgb, Rgb32FImage};

mod common;
use common::{scratch, stochray};

/// A float image whose channels vary across it, plus `offset` everywhere.
fn write_exr(path: &Path, width: u32, height: u32, offset: f32) {
    let image = Rgb32FImage::from_fn(width, height, |x, y| {
        let v = (x + 3 * y) as f32 / (width + 3 * height) as f32;
        Rgb([v + offset, 2.0 * v + offset, 0.25 + offset])
    });
    DynamicImage::ImageRgb32F(image).save(path).unwrap();
}

/// The value printed after `label` on its line.
fn measure(stdout: &str, label: &str) -> f64 {
    let line = stdout
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no '{label}' in {stdout}"));
    line[label.len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

fn diff(dir: &Path, args: &[&str]) -> std::process::Output {
    let o = stochray()
        .current_dir(dir)
        .arg("diff")
        .args(args)
        .output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
    o
}

#[test]
fn identical_images_have_zero_error_and_infinite_psnr() {
    let dir = scratch("same");
    write_exr(&dir.join("a.exr"), 16, 9, 0.0);
    let o = diff(&dir, &["a.exr", "a.exr"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(measure(&out, "RMSE"), 0.0);
    assert_eq!(measure(&out, "relative MSE"), 0.0);
    assert_eq!(measure(&out, "mean absolute error"), 0.0);
    assert_eq!(measure(&out, "PSNR"), f64::INFINITY);
}

#[test]
fn a_known_offset_gives_the_analytic_errors() {
    // Every channel of every pixel off by δ = 0.0625 (exact in f32 and in
    // EXR's float channels): RMSE = MAE = δ, PSNR = −20·log₁₀ δ = 24.0824 dB.
    let dir = scratch("offset");
    write_exr(&dir.join("a.exr"), 20, 12, 0.0625);
    write_exr(&dir.join("b.exr"), 20, 12, 0.0);
    let o = diff(&dir, &["a.exr", "b.exr", "--error-image", "err.png"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!((measure(&out, "RMSE") - 0.0625).abs() < 1e-6, "{out}");
    assert!(
        (measure(&out, "mean absolute error") - 0.0625).abs() < 1e-6,
        "{out}"
    );
    assert!((measure(&out, "PSNR") - 24.0824).abs() < 1e-3, "{out}");
    // The error image has the inputs' size.
    let picture = image::open(dir.join("err.png")).unwrap();
    assert_eq!((picture.width(), picture.height()), (20, 12));
}

#[test]
fn relative_mse_follows_its_definition() {
    // Constant images 0.75 against 0.5: (0.25)² / (0.5² + 0.01) = 0.240385.
    let dir = scratch("relative");
    for (name, v) in [("a.exr", 0.75f32), ("b.exr", 0.5)] {
        let image = Rgb32FImage::from_pixel(5, 4, Rgb([v, v, v]));
        DynamicImage::ImageRgb32F(image)
            .save(dir.join(name))
            .unwrap();
    }
    let o = diff(&dir, &["a.exr", "b.exr"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        (measure(&out, "relative MSE") - 0.0625 / 0.26).abs() < 1e-6,
        "{out}"
    );
}

#[test]
fn different_sizes_and_missing_files_are_refused() {
    let dir = scratch("refused");
    write_exr(&dir.join("a.exr"), 8, 8, 0.0);
    write_exr(&dir.join("b.exr"), 8, 7, 0.0);
    let o = diff(&dir, &["a.exr", "b.exr"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("differ in size"));
    let o = diff(&dir, &["a.exr", "missing.exr"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.exr"));
}

#[test]
fn sobol_renders_are_thread_independent_and_close_to_stratified_ones() {
    // A soft shadow and glossy reflection: several sample dimensions in play.
    let dir = scratch("sobol");
    let scene = "screen 24 16\nsamples 4\neyep 0 -6 2\nlookp 0 0 0.5\n\
        light 1 extended 1 3 -4 6\n\
        surface chrome specular 0.9 0.9 0.9 specpow 20 reflect 0.8 glossy\n\
        surface floor ambient 0.1 0.1 0.1 diffuse 0.7 0.7 0.7\n\
        sphere chrome 1 0 0 1\nplane floor 0 0 0 0 0 1\n";
    std::fs::write(dir.join("s.ray"), scene).unwrap();
    let render = |args: &[&str]| {
        let o = stochray()
            .current_dir(&dir)
            .args(["render", "-q", "s.ray"])
            .args(args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    render(&["--sampler", "sobol", "--threads", "1", "-o", "one.exr"]);
    render(&["--sampler", "sobol", "--threads", "2", "-o", "two.exr"]);
    render(&["--sampler", "stratified", "-o", "strat.exr"]);
    let o = diff(&dir, &["one.exr", "two.exr"]);
    assert_eq!(measure(&String::from_utf8_lossy(&o.stdout), "RMSE"), 0.0);
    // Same scene, other sampler: a different but unbiased noisy estimate. At
    // 16 spp the pixel noise is a few percent of values of order 0.1–1.
    let o = diff(&dir, &["one.exr", "strat.exr"]);
    let rmse = measure(&String::from_utf8_lossy(&o.stdout), "RMSE");
    assert!(rmse > 0.0 && rmse < 0.1, "sobol vs stratified RMSE {rmse}");
}

#[test]
fn flip_and_region_are_measured_and_a_bad_region_is_refused() {
    let dir = scratch("flip");
    write_exr(&dir.join("a.exr"), 16, 9, 0.0);
    write_exr(&dir.join("b.exr"), 16, 9, 0.125);
    // Without --flip there is no FLIP line; with it, one in (0, 1].
    let plain = diff(&dir, &["a.exr", "b.exr"]);
    assert!(!String::from_utf8_lossy(&plain.stdout).contains("FLIP"));
    let o = diff(&dir, &["a.exr", "b.exr", "--flip"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let flip = measure(&String::from_utf8_lossy(&o.stdout), "FLIP");
    assert!(flip > 0.0 && flip <= 1.0, "{flip}");
    // The offset is the same everywhere: any region has RMSE 0.125.
    let o = diff(&dir, &["a.exr", "b.exr", "--region", "2", "5", "1", "4"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rmse = measure(&String::from_utf8_lossy(&o.stdout), "RMSE");
    assert!((rmse - 0.125).abs() < 1e-6, "{rmse}");
    for bad in [
        &["--region", "0", "17", "0", "9"][..],
        &["--flip", "-3"][..],
    ] {
        let o = diff(&dir, &[&["a.exr", "b.exr"][..], bad].concat());
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        assert!(!String::from_utf8_lossy(&o.stderr).is_empty());
    }
}
