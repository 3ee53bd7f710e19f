//! Rayshade's image options on the command line: -W/-X windows render exactly
//! the full render's pixels there, -l/-r render the two eyes of a stereo
//! pair, -j toggles jitter, -v prints statistics, -c needs a checkpoint.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn stochray() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stochray"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stochray-opt-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const TINY: &str = "screen 24 16\nsamples 2\neyep 0 -6 2\nlookp 0 0 0.5\n\
    light 1 point 4 -4 8\n\
    surface red ambient 0.1 0 0 diffuse 0.8 0.1 0.1 specular 0.3 0.3 0.3 specpow 20\n\
    sphere red 1 0 0 1\nplane red 0 0 0 0 0 1\n";

/// Renders `scene` with `args` to `out` (PPM) in `dir`.
fn render(dir: &Path, scene: &str, out: &str, args: &[&str]) -> Output {
    let path = dir.join("scene.ray");
    std::fs::write(&path, scene).unwrap();
    stochray()
        .arg("render")
        .arg(&path)
        .arg("-o")
        .arg(dir.join(out))
        .args(args)
        .output()
        .unwrap()
}

fn image(path: &Path) -> image::RgbImage {
    image::open(path).unwrap().to_rgb8()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_window_holds_exactly_the_full_renders_pixels_there() {
    let dir = scratch("window");
    ok(&render(&dir, TINY, "full.ppm", &["-q"]));
    // Columns 3..=17, rows 2..=12 counted from the top (Rayshade 4.0.6's y).
    ok(&render(
        &dir,
        TINY,
        "w.ppm",
        &["-q", "-W", "3", "17", "2", "12"],
    ));
    let (full, part) = (image(&dir.join("full.ppm")), image(&dir.join("w.ppm")));
    assert_eq!(part.dimensions(), (15, 11));
    for (x, y, p) in part.enumerate_pixels() {
        assert_eq!(p, full.get_pixel(3 + x, 2 + y), "({x}, {y})");
    }
    // The crop fractions of the whole screen: the left half.
    ok(&render(
        &dir,
        TINY,
        "x.ppm",
        &["-q", "-X", "0", "0.5", "0", "1"],
    ));
    let half = image(&dir.join("x.ppm"));
    // 0.5 × 23 = 11.5 truncates to 11: columns 0..=11.
    assert_eq!(half.dimensions(), (12, 16));
    for (x, y, p) in half.enumerate_pixels() {
        assert_eq!(p, full.get_pixel(x, y));
    }
    // The scene's own window, when the command line names none.
    ok(&render(
        &dir,
        &format!("{TINY}window 3 17 2 12\n"),
        "s.ppm",
        &["-q"],
    ));
    assert_eq!(image(&dir.join("s.ppm")), part);
    // A window outside the image is a usage error.
    let o = render(&dir, TINY, "bad.ppm", &["-q", "-W", "3", "30", "2", "12"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("window"));
}

#[test]
fn stereo_eyes_need_a_separation_and_see_different_views() {
    let dir = scratch("stereo");
    let o = render(&dir, TINY, "l.ppm", &["-q", "-l"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("eye separation"));
    ok(&render(&dir, TINY, "c.ppm", &["-q"]));
    ok(&render(&dir, TINY, "l.ppm", &["-q", "-l", "-E", "0.8"]));
    ok(&render(
        &dir,
        &format!("eyesep 0.8\n{TINY}"),
        "r.ppm",
        &["-q", "-r"],
    ));
    let (c, l, r) = (
        image(&dir.join("c.ppm")),
        image(&dir.join("l.ppm")),
        image(&dir.join("r.ppm")),
    );
    assert_ne!(l, c);
    assert_ne!(r, c);
    assert_ne!(l, r);
}

#[test]
fn j_toggles_jitter_and_v_prints_statistics() {
    let dir = scratch("jitter");
    ok(&render(&dir, TINY, "a.ppm", &["-q"]));
    ok(&render(&dir, TINY, "b.ppm", &["-q", "-j"]));
    assert_ne!(image(&dir.join("a.ppm")), image(&dir.join("b.ppm")));
    // Toggling the scene's `nojitter` back on gives the default image.
    let nojitter = TINY.replace("samples 2", "samples 2 nojitter");
    ok(&render(&dir, &nojitter, "c.ppm", &["-q", "-j"]));
    assert_eq!(image(&dir.join("a.ppm")), image(&dir.join("c.ppm")));
    let o = render(&dir, TINY, "v.ppm", &["-q", "-v"]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("2 objects read, 2 shapes built, 1 light, 1 surface"),
        "{err}"
    );
    // -c without --checkpoint is a usage error.
    let o = render(&dir, TINY, "c2.ppm", &["-q", "-c"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn contrast_refines_adaptively_and_refuses_checkpoints() {
    let dir = scratch("contrast");
    let flat = "screen 16 16\nsamples 4\neyep 0 0 10\nlookp 0 0 0\nup 0 1 0\nfov 20\n\
                light 1 directional 0 0 1\nsurface g diffuse 0.5 0.5 0.5\n\
                plane g 0 0 0 0 0 1\ncontrast 0.1 0.1 0.1\n";
    let run = render(&dir, flat, "c.png", &[]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    // A flat image: the 60 border pixels get 16 samples, the 196 inside one
    // each; every camera ray hits the floor and casts one shadow ray:
    // 2 × (960 + 196) = 2312 rays.
    let summary = String::from_utf8_lossy(&run.stderr);
    assert!(summary.contains(" 2.3krays"), "{summary}");
    let checkpoint = dir.join("c.exr");
    let refused = render(
        &dir,
        flat,
        "c.png",
        &["--checkpoint", checkpoint.to_str().unwrap()],
    );
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("cannot be checkpointed"));
}

#[test]
fn the_scenes_filter_statement_is_the_default_and_the_command_line_overrides_it() {
    let dir = scratch("filter");
    let gauss = format!("filter gauss\n{TINY}");
    let wide = format!("filter gauss 3\n{TINY}");
    ok(&render(&dir, TINY, "plain.ppm", &["-q"]));
    ok(&render(&dir, TINY, "g.ppm", &["-q", "-g"]));
    ok(&render(&dir, &gauss, "scene-g.ppm", &["-q"]));
    ok(&render(&dir, &gauss, "box.ppm", &["-q", "--filter", "box"]));
    ok(&render(&dir, &wide, "wide.ppm", &["-q"]));
    ok(&render(
        &dir,
        TINY,
        "wide-cli.ppm",
        &["-q", "-g", "--filter-width", "3"],
    ));
    let read = |name: &str| image(&dir.join(name));
    assert_eq!(read("scene-g.ppm"), read("g.ppm"));
    assert_eq!(read("box.ppm"), read("plain.ppm"));
    assert_eq!(read("wide.ppm"), read("wide-cli.ppm"));
    // The Gaussian really blurs: it differs from the box, and width matters.
    assert_ne!(read("g.ppm"), read("plain.ppm"));
    assert_ne!(read("wide.ppm"), read("g.ppm"));
}
