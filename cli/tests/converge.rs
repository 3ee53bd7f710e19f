//! The converging mode from the command line: `--target-error`, `--time`,
//! `--max-spp` and `--aov samples`, and the combinations it refuses.

use std::path::Path;
use std::process::Output;

mod common;
use common::{scratch, stochray};

/// A floor seen from above, a sphere over it and an extended light to one
/// side: a penumbra left of the sphere, evenly lit floor right of it.
const SOFT_SHADOW: &str = "screen 24 24\neyep 0 0 10\nlookp 0 0 0\nup 0 1 0\nfov 30\n\
    light 1 extended 2.5 4 0 6\nsurface grey diffuse 0.8 0.8 0.8\n\
    plane grey 0 0 0 0 0 1\nsphere grey 0.8 0.8 0 2\n";

fn run(dir: &Path, scene: &str, args: &[&str]) -> Output {
    let path = dir.join("scene.ray");
    std::fs::write(&path, scene).unwrap();
    stochray()
        .current_dir(dir)
        .arg("render")
        .arg(&path)
        .arg("-q")
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The red channel of an EXR, row-major.
fn exr_values(path: &Path) -> (u32, Vec<f32>) {
    let img = image::open(path).unwrap().to_rgb32f();
    (img.width(), img.pixels().map(|p| p.0[0]).collect())
}

#[test]
fn target_error_writes_the_image_and_the_sample_counts() {
    let dir = scratch("aov");
    let o = run(
        &dir,
        SOFT_SHADOW,
        &[
            "--target-error",
            "0.03",
            "--aov",
            "samples",
            "-o",
            "out.png",
        ],
    );
    ok(&o);
    for file in ["out.png", "out.samples.exr", "out.samples.png"] {
        assert!(dir.join(file).exists(), "{file}");
    }
    let (width, counts) = exr_values(&dir.join("out.samples.exr"));
    assert_eq!((width, counts.len()), (24, 24 * 24));
    // Whole batches of 8, at least 8 of them, at most the default 4096.
    for &c in &counts {
        assert!((64.0..=4096.0).contains(&c) && c % 8.0 == 0.0, "{c}");
    }
    let mean = |x0: usize, x1: usize, y0: usize, y1: usize| {
        let mut sum = 0.0;
        for y in y0..y1 {
            for x in x0..x1 {
                sum += counts[y * 24 + x];
            }
        }
        sum / ((x1 - x0) * (y1 - y0)) as f32
    };
    let (penumbra, lit) = (mean(0, 9, 6, 18), mean(20, 24, 0, 24));
    assert!(penumbra > 2.0 * lit, "penumbra {penumbra}, lit {lit}");
    // The scaled PNG has its largest count white.
    let png = image::open(dir.join("out.samples.png")).unwrap().to_rgb8();
    assert_eq!(png.pixels().map(|p| p.0[0]).max(), Some(255));
}

#[test]
fn the_same_target_gives_the_same_bytes_on_any_thread_count() {
    let dir = scratch("determinism");
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let image = format!("t{threads}.png");
        let counts = format!("samples=t{threads}.exr");
        ok(&run(
            &dir,
            SOFT_SHADOW,
            &[
                "--target-error",
                "0.05",
                "--threads",
                threads,
                "--seed",
                "3",
                "--aov",
                &counts,
                "-o",
                &image,
            ],
        ));
        outputs.push((
            std::fs::read(dir.join(&image)).unwrap(),
            std::fs::read(dir.join(format!("t{threads}.exr"))).unwrap(),
        ));
    }
    assert!(outputs[0] == outputs[1], "the renders differ");
}

#[test]
fn no_time_is_refused_and_a_short_budget_gives_whole_batches() {
    let dir = scratch("time");
    // A budget of nothing is a mistake, not a request for one batch.
    let o = run(
        &dir,
        SOFT_SHADOW,
        &["--time", "0s", "--aov", "samples=n.exr", "-o", "out.exr"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.join("out.exr").exists());
    // A short budget stops and writes whole batches, at least one a pixel.
    ok(&run(
        &dir,
        SOFT_SHADOW,
        &["--time", "200ms", "--aov", "samples=m.exr", "-o", "out.png"],
    ));
    let (_, counts) = exr_values(&dir.join("m.exr"));
    assert!(counts.iter().all(|&c| c >= 8.0 && c % 8.0 == 0.0));
}

#[test]
fn a_mean_spp_budget_spends_exactly_that_and_unevenly() {
    let dir = scratch("mean-spp");
    ok(&run(
        &dir,
        SOFT_SHADOW,
        &[
            "--mean-spp",
            "48",
            "--aov",
            "samples=n.exr",
            "-o",
            "out.png",
        ],
    ));
    let (_, counts) = exr_values(&dir.join("n.exr"));
    let total: f32 = counts.iter().sum();
    let budget = 48.0 * counts.len() as f32;
    // Whole batches of 8 until the next would overspend.
    assert!(
        total <= budget && total > budget - 8.0,
        "{total} of {budget}"
    );
    let (least, most) = counts
        .iter()
        .fold((f32::INFINITY, 0f32), |(l, m), &c| (l.min(c), m.max(c)));
    assert!(least == 16.0 && most > 4.0 * 48.0, "counts {least}..{most}");
}

#[test]
fn the_footprint_is_the_scenes_n_at_least_8_or_what_s_says() {
    // A checkered floor to the horizon: how much the minified checks are
    // prefiltered depends on the samples' footprint, pixel / N.
    let scene = "screen 24 16\nsamples 2\neyep 0 -10 1\nlookp 0 0 0.5\nfov 40\n\
        light 1 directional 0 -1 1\nsurface white diffuse 0.9 0.9 0.9\n\
        surface black diffuse 0.1 0.1 0.1\nplane white 0 0 0 0 0 1 texture checker black\n";
    let dir = scratch("footprint");
    let render = |extra: &[&str], out: &str| {
        let mut args = vec!["--mean-spp", "16", "--seed", "1", "-o", out];
        args.extend_from_slice(extra);
        ok(&run(&dir, scene, &args));
        std::fs::read(dir.join(out)).unwrap()
    };
    let default = render(&[], "default.ppm");
    let eight = render(&["-S", "8"], "eight.ppm");
    let one = render(&["-S", "1"], "one.ppm");
    let sixty_four = render(&["-S", "64"], "sixty-four.ppm");
    assert!(default == eight, "the scene's N = 2 is raised to 8");
    assert!(one != eight && sixty_four != eight, "-S sets the footprint");
}

#[test]
fn nonsense_combinations_are_usage_errors() {
    let dir = scratch("refused");
    let contrast = format!("{SOFT_SHADOW}contrast 0.1 0.1 0.1\n");
    for (scene, args) in [
        (SOFT_SHADOW, vec!["--target-error", "0.01", "-p"]),
        (
            SOFT_SHADOW,
            vec!["--target-error", "0.01", "--samples-from", "4"],
        ),
        (SOFT_SHADOW, vec!["--max-spp", "256"]),
        (SOFT_SHADOW, vec!["--mean-spp", "0"]),
        (SOFT_SHADOW, vec!["--mean-spp", "16", "-p"]),
        (
            SOFT_SHADOW,
            vec!["--target-error", "0.01", "--max-spp", "4"],
        ),
        (SOFT_SHADOW, vec!["--target-error", "-1"]),
        (SOFT_SHADOW, vec!["--aov", "normals"]),
        (contrast.as_str(), vec!["--target-error", "0.01"]),
    ] {
        let mut args = args.clone();
        args.extend(["-o", "x.png"]);
        let o = run(&dir, scene, &args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!dir.join("x.png").exists(), "{args:?}");
    }
}
