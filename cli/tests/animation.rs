//! Animations from the command line: `frames N` (or `-N`) writes numbered
//! files whose objects sit where `time` puts them in each frame.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::scratch;

/// A self-lit sphere moving one unit in x per unit of time, 64×16 pixels.
const MOVING: &str = "screen 64 16\nsamples 1\n\
    surface glow ambient 1 1 1 diffuse 0 0 0\n\
    sphere glow 0.5 0 0 0 translate (time - 1.5) 0 0\n";

fn run(dir: &Path, scene: &str, extra: &[&str]) -> Output {
    let path = dir.join("scene.ray");
    std::fs::write(&path, scene).unwrap();
    Command::new(env!("CARGO_BIN_EXE_stochray"))
        .arg("render")
        .arg(&path)
        .arg("-o")
        .arg(dir.join("out.png"))
        .arg("-q")
        .args(extra)
        .output()
        .unwrap()
}

/// The mean column of the lit pixels of the middle row.
fn lit_centre(path: &Path) -> f64 {
    let img = image::open(path).unwrap().to_rgb8();
    let y = img.height() / 2;
    let lit: Vec<u32> = (0..img.width())
        .filter(|&x| img.get_pixel(x, y)[0] > 128)
        .collect();
    assert!(!lit.is_empty(), "{} shows the sphere", path.display());
    lit.iter().sum::<u32>() as f64 / lit.len() as f64
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn frames_go_to_numbered_files_that_follow_time() {
    let dir = scratch("frames");
    let o = run(&dir, &format!("frames 3\n{MOVING}"), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        files_in(&dir),
        ["out.0000.png", "out.0001.png", "out.0002.png", "scene.ray"]
    );
    // x = time - 1.5 for time 0, 1, 2; at the screen plane 10 from the eye a
    // unit is 64 / (2·10·tan 22.5°) pixels.
    let pixels_per_unit = 64.0 / (20.0 * 22.5f64.to_radians().tan());
    let centres: Vec<f64> = (0..3)
        .map(|k| lit_centre(&dir.join(format!("out.{k:04}.png"))))
        .collect();
    for (k, centre) in centres.iter().enumerate() {
        let expected = 32.0 + (k as f64 - 1.5) * pixels_per_unit;
        assert!(
            (centre + 0.5 - expected).abs() < 1.0,
            "frame {k}: sphere at column {centre}, expected {expected}"
        );
    }
}

#[test]
fn n_and_a_choose_the_frames() {
    let dir = scratch("n-a");
    let o = run(&dir, MOVING, &["-N", "2", "-A", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        files_in(&dir),
        ["out.0001.png", "out.0002.png", "scene.ray"]
    );
    // One frame is a still, written under the plain name, at the frame's time.
    let still = scratch("still");
    let o = run(&still, MOVING, &["-A", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(files_in(&still), ["out.png", "scene.ray"]);
    assert!(
        (lit_centre(&still.join("out.png")) - lit_centre(&dir.join("out.0002.png"))).abs() < 1e-9
    );
    let o = run(&dir, MOVING, &["-N", "0"]);
    assert_eq!(o.status.code(), Some(2));
}
