//! The Rayshade conformance suite: every scene in `tests/conformance/` rendered
//! at 8×8 samples must come within a PSNR floor (35 dB unless the scene names a
//! lower one, with its reason) of the image Rayshade 4.0.6 made of it, which is
//! committed beside it. docs/CONFORMANCE.md justifies the tolerance.

use std::path::{Path, PathBuf};
use std::process::Command;

const DEFAULT_FLOOR_DB: f64 = 35.0;

fn suite() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance")
}

/// The floor a scene declares in its first lines as
/// `/* conformance: min-psnr 30 -- reason */`, else the default.
fn floor_of(scene_text: &str) -> f64 {
    scene_text
        .lines()
        .take(5)
        .find_map(|line| {
            let rest = line.split("conformance: min-psnr").nth(1)?;
            rest.split_whitespace().next()?.parse().ok()
        })
        .unwrap_or(DEFAULT_FLOOR_DB)
}

/// True if the scene asks to be rendered at its own `samples` setting
/// (`conformance: own-samples` in its first lines) rather than 8×8.
fn own_samples(scene_text: &str) -> bool {
    scene_text
        .lines()
        .take(5)
        .any(|l| l.contains("conformance: own-samples"))
}

fn psnr(image: &Path, reference: &Path) -> Result<f64, String> {
    let out = Command::new(env!("CARGO_BIN_EXE_stochray"))
        .arg("diff")
        .arg(image)
        .arg(reference)
        .output()
        .map_err(|e| e.to_string())?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    text.lines()
        .find_map(|l| l.strip_prefix("PSNR ")?.strip_suffix(" dB")?.parse().ok())
        .ok_or_else(|| format!("no PSNR in {text:?}"))
}

#[test]
fn every_scene_renders_as_rayshade_renders_it() {
    let dir = suite();
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/conformance exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ray"))
        .collect();
    scenes.sort();
    assert!(!scenes.is_empty(), "no conformance scenes in {dir:?}");
    let out = tempfile_dir();
    let mut failures = Vec::new();
    let mut table = String::new();
    for scene in &scenes {
        let name = scene.file_stem().unwrap().to_string_lossy().into_owned();
        let reference = scene.with_extension("png");
        let text = std::fs::read_to_string(scene).unwrap();
        let floor = floor_of(&text);
        let samples: &[&str] = if own_samples(&text) {
            &[]
        } else {
            &["-S", "8"]
        };
        let image = out.join(format!("{name}.png"));
        let render = Command::new(env!("CARGO_BIN_EXE_stochray"))
            .current_dir(&dir)
            .args(["render", "-q"])
            .args(samples)
            .arg("-o")
            .arg(&image)
            .arg(scene.file_name().unwrap())
            .output()
            .unwrap();
        let result = if !render.status.success() {
            Err(String::from_utf8_lossy(&render.stderr).into_owned())
        } else if !reference.exists() {
            Err("no reference image (run make-references.sh)".into())
        } else {
            psnr(&image, &reference)
        };
        match result {
            Ok(db) => {
                table.push_str(&format!("{name:40} {db:7.2} dB (floor {floor})\n"));
                if db < floor {
                    failures.push(format!("{name}: {db:.2} dB < {floor} dB"));
                }
            }
            Err(e) => failures.push(format!("{name}: {}", e.trim())),
        }
    }
    println!("{table}");
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        failures.is_empty(),
        "{} of {} scenes fail:\n{}",
        failures.len(),
        scenes.len(),
        failures.join("\n")
    );
}

/// A fresh folder for the renders, removed at the end.
fn tempfile_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stochray-conformance-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn floors_are_read_from_the_scene_header() {
    assert_eq!(
        floor_of("/* conformance: min-psnr 28.5 -- a reason */\n"),
        28.5
    );
    assert_eq!(floor_of("screen 8 8\n"), DEFAULT_FLOOR_DB);
}
