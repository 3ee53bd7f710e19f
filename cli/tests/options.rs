//! Rayshade's image options on the command line: -W/-X windows render exactly
//! the full render's pixels there, -l/-r render the two eyes of a stereo
//! pair, -j toggles jitter, -v prints statistics, -c needs a checkpoint.

use std::path::Path;
use std::process::Output;

mod common;
use common::{scratch, stochray};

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

#[test]
fn dash_t_refines_what_has_contrast_and_leaves_flat_sky_alone() {
    // A sphere against a flat background: with -T 0 0 0 (Rayshade's "refine
    // wherever the contrast is above 0") the sky's pixels keep one sample,
    // the sphere's get all 4×4, and the image is the full render's where the
    // sky is flat (every sample of a sky pixel sees the same colour).
    let dir = scratch("dash-t");
    let scene = "screen 32 32\nsamples 4\neyep 0 -6 0\nlookp 0 0 0\nbackground 0.2 0.3 0.5\n\
        light 1 point 4 -4 8\nsurface red ambient 0.1 0 0 diffuse 0.8 0.1 0.1\nsphere red 1 0 0 0\n";
    ok(&render(&dir, scene, "full.ppm", &["-q"]));
    let refined = render(&dir, scene, "t.ppm", &["-T", "0", "0", "0"]);
    ok(&refined);
    let report = String::from_utf8_lossy(&refined.stderr).to_string();
    let spp: f32 = report
        .split(" spp on average")
        .next()
        .and_then(|head| head.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no average in {report:?}"));
    assert!(spp > 1.0 && spp < 16.0, "{spp} spp on average");
    let (full, t) = (image(&dir.join("full.ppm")), image(&dir.join("t.ppm")));
    assert_eq!(full.get_pixel(0, 0), t.get_pixel(0, 0));
    assert_eq!(full.get_pixel(31, 31), t.get_pixel(31, 31));
    // Not a threshold: refused before any work, exit 2.
    let bad = render(&dir, scene, "bad.ppm", &["-T", "nan", "0", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(!dir.join("bad.ppm").exists());
}
