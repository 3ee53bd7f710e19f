//! Partial renders merge exactly: four crops, and four sample passes, give the
//! single render's image byte for byte; parts of another scene, overlapping
//! parts, gaps and damaged files are refused with a clear message.

use std::path::{Path, PathBuf};

mod common;
use common::{scratch, stochray};

/// Soft shadows, glossy reflection, frosted glass and depth of field: every
/// sample dimension is exercised, so a sampling that depended on the split
/// would show.
const SCENE: &str = "screen 37 29\nsamples 4\neyep 0 -7 2.5\nlookp 0 0 0.8\naperture 0.05\n\
    light 1 extended 1.5 4 -5 8\n\
    surface red ambient 0.1 0.02 0.02 diffuse 0.8 0.1 0.1 specular 0.4 0.4 0.4 specpow 30\n\
    surface chrome specular 0.9 0.9 0.9 specpow 20 reflect 0.9 glossy\n\
    surface glass specular 0.3 0.3 0.3 transp 0.9 index 1.5 frosted 40\n\
    surface floor ambient 0.1 0.1 0.1 diffuse 0.7 0.7 0.7\n\
    sphere red 1 -1.5 0 1\nsphere chrome 0.8 1.2 0.5 0.8\nsphere glass 0.6 0 -1.5 0.6\n\
    plane floor 0 0 0 0 0 1\n";

fn run(args: &[&str], dir: &Path) -> std::process::Output {
    let o = stochray().current_dir(dir).args(args).output().unwrap();
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
    o
}

fn ok(args: &[&str], dir: &Path) {
    let o = run(args, dir);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn setup(name: &str) -> PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    ok(&["render", "-q", "s.ray", "-o", "full.exr"], &dir);
    ok(&["render", "-q", "s.ray", "-o", "full.png"], &dir);
    dir
}

/// Merges `exr_order` to `STEM.exr` and `png_order` to `STEM.png` and checks
/// each against the single render `FULL.exr` / `FULL.png`: the order of the
/// parts must not matter.
fn merges_into<S: AsRef<str>>(
    dir: &Path,
    stem: &str,
    exr_order: &[S],
    png_order: &[S],
    full: &str,
) {
    for (order, ext) in [(exr_order, "exr"), (png_order, "png")] {
        let out = format!("{stem}.{ext}");
        let mut args = vec!["merge"];
        args.extend(order.iter().map(AsRef::as_ref));
        args.extend(["-o", &out]);
        ok(&args, dir);
        same_bytes(dir, &out, &format!("{full}.{ext}"));
    }
}

fn same_bytes(dir: &Path, a: &str, b: &str) {
    let (x, y) = (
        std::fs::read(dir.join(a)).unwrap(),
        std::fs::read(dir.join(b)).unwrap(),
    );
    assert!(x == y, "{a} and {b} differ");
}

#[test]
fn four_crops_merge_into_the_single_render() {
    let dir = setup("crops");
    // Uneven cuts across tile borders (tiles are 16 pixels).
    for (i, crop) in [
        ["0", "20", "0", "13"],
        ["20", "37", "0", "13"],
        ["0", "9", "13", "29"],
        ["9", "37", "13", "29"],
    ]
    .iter()
    .enumerate()
    {
        let out = format!("c{i}.exr");
        let mut args = vec!["render", "-q", "s.ray", "-o", &out, "--crop"];
        args.extend(crop.iter().copied());
        ok(&args, &dir);
    }
    merges_into(
        &dir,
        "m",
        &["c0.exr", "c1.exr", "c2.exr", "c3.exr"],
        &["c3.exr", "c1.exr", "c0.exr", "c2.exr"],
        "full",
    );
}

#[test]
fn four_sample_passes_merge_into_the_single_render() {
    let dir = setup("passes");
    for (i, (from, to)) in [("0", "3"), ("3", "8"), ("8", "9"), ("9", "16")]
        .iter()
        .enumerate()
    {
        let out = format!("p{i}.exr");
        ok(
            &[
                "render",
                "-q",
                "s.ray",
                "-o",
                &out,
                "--samples-from",
                from,
                "--samples-to",
                to,
            ],
            &dir,
        );
    }
    merges_into(
        &dir,
        "m",
        &["p2.exr", "p0.exr", "p3.exr", "p1.exr"],
        &["p0.exr", "p1.exr", "p2.exr", "p3.exr"],
        "full",
    );
}

#[test]
fn thin_crops_at_every_frame_edge_merge_with_a_wide_filter() {
    // Mitchell 8 pixels wide reaches 4 pixels out: wider than the strips
    // along the four edges, whose films hold their own pixels only.
    let dir = setup("edges");
    let wide = ["--filter", "mitchell", "--filter-width", "8"];
    let render = |out: &str, crop: Option<[&str; 4]>| {
        let mut args = vec!["render", "-q", "s.ray", "-o", out];
        args.extend(wide);
        if let Some(crop) = &crop {
            args.push("--crop");
            args.extend(crop.iter().copied());
        }
        ok(&args, &dir);
    };
    render("wfull.exr", None);
    render("wfull.png", None);
    let crops = [
        ["0", "37", "0", "2"],   // the top rows
        ["0", "37", "27", "29"], // the bottom rows
        ["0", "3", "2", "27"],   // the left columns
        ["34", "37", "2", "27"], // the right columns
        ["3", "34", "2", "27"],  // the middle
    ];
    let mut parts = Vec::new();
    for (i, crop) in crops.iter().enumerate() {
        let out = format!("e{i}.exr");
        render(&out, Some(*crop));
        parts.push(out);
    }
    // A part's file holds its crop: the 3-pixel strip is far smaller than the frame.
    let size = |f: &str| std::fs::metadata(dir.join(f)).unwrap().len();
    assert!(size("e2.exr") * 4 < size("wfull.exr"));
    let reversed: Vec<String> = parts.iter().rev().cloned().collect();
    merges_into(&dir, "wm", &reversed, &parts, "wfull");
}

fn refused(dir: &Path, args: &[&str], needle: &str) {
    let o = run(args, dir);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(
        stderr.contains(needle),
        "{args:?}: expected '{needle}' in {stderr}"
    );
    assert!(!dir.join("bad.png").exists());
}

#[test]
fn bad_merges_are_refused() {
    let dir = setup("refused");
    ok(
        &[
            "render", "-q", "s.ray", "-o", "left.exr", "--crop", "0", "20", "0", "29",
        ],
        &dir,
    );
    ok(
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "right.exr",
            "--crop",
            "20",
            "37",
            "0",
            "29",
        ],
        &dir,
    );
    ok(
        &[
            "render", "-q", "s.ray", "-o", "wide.exr", "--crop", "10", "37", "0", "29",
        ],
        &dir,
    );
    std::fs::write(
        dir.join("t.ray"),
        SCENE.replace("samples 4", "samples 4\nbackground 0 0 1"),
    )
    .unwrap();
    ok(
        &[
            "render",
            "-q",
            "t.ray",
            "-o",
            "other.exr",
            "--crop",
            "20",
            "37",
            "0",
            "29",
        ],
        &dir,
    );
    refused(
        &dir,
        &["merge", "left.exr", "other.exr", "-o", "bad.png"],
        "another render",
    );
    refused(
        &dir,
        &["merge", "left.exr", "wide.exr", "-o", "bad.png"],
        "overlaps",
    );
    refused(&dir, &["merge", "left.exr", "-o", "bad.png"], "gap");
    let bytes = std::fs::read(dir.join("right.exr")).unwrap();
    std::fs::write(dir.join("cut.exr"), &bytes[..bytes.len() / 2]).unwrap();
    refused(
        &dir,
        &["merge", "left.exr", "cut.exr", "-o", "bad.png"],
        "cut.exr",
    );
    // A plain EXR from elsewhere is not a film.
    let image = image::Rgb32FImage::new(4, 4);
    image::DynamicImage::ImageRgb32F(image)
        .save(dir.join("plain.exr"))
        .unwrap();
    refused(
        &dir,
        &["merge", "plain.exr", "-o", "bad.png"],
        "not a stochray film",
    );
    // And the good pair still works.
    ok(&["merge", "left.exr", "right.exr", "-o", "good.png"], &dir);
    same_bytes(&dir, "good.png", "full.png");
}

#[test]
fn gaussian_crops_and_passes_merge_and_other_filters_are_refused() {
    let dir = setup("gaussian");
    let g = ["--filter", "gaussian"];
    let render = |out: &str, extra: &[&str]| {
        let mut args = vec!["render", "-q", "s.ray", "-o", out];
        args.extend(g);
        args.extend(extra);
        ok(&args, &dir);
    };
    render("gfull.exr", &[]);
    render("gfull.png", &[]);
    // Rayshade's -g is the same filter.
    ok(&["render", "-q", "s.ray", "-g", "-o", "g.png"], &dir);
    same_bytes(&dir, "g.png", "gfull.png");
    for (i, crop) in [
        ["0", "20", "0", "13"],
        ["20", "37", "0", "13"],
        ["0", "9", "13", "29"],
        ["9", "37", "13", "29"],
    ]
    .iter()
    .enumerate()
    {
        let mut extra = vec!["--crop"];
        extra.extend(crop.iter().copied());
        render(&format!("gc{i}.exr"), &extra);
    }
    merges_into(
        &dir,
        "gm",
        &["gc2.exr", "gc0.exr", "gc3.exr", "gc1.exr"],
        &["gc0.exr", "gc1.exr", "gc2.exr", "gc3.exr"],
        "gfull",
    );
    render("gp0.exr", &["--samples-to", "7"]);
    render("gp1.exr", &["--samples-from", "7"]);
    ok(&["merge", "gp1.exr", "gp0.exr", "-o", "gpm.png"], &dir);
    same_bytes(&dir, "gpm.png", "gfull.png");
    // The box (full.exr) and the Gaussian do not mix, nor do two widths.
    ok(
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "box-left.exr",
            "--crop",
            "0",
            "9",
            "13",
            "29",
        ],
        &dir,
    );
    refused(
        &dir,
        &[
            "merge",
            "gc0.exr",
            "gc1.exr",
            "box-left.exr",
            "gc3.exr",
            "-o",
            "bad.png",
        ],
        "filter",
    );
    render(
        "wide-left.exr",
        &["--filter-width", "2.5", "--crop", "0", "9", "13", "29"],
    );
    refused(
        &dir,
        &[
            "merge",
            "gc0.exr",
            "gc1.exr",
            "wide-left.exr",
            "gc3.exr",
            "-o",
            "bad.png",
        ],
        "gaussian 2.5",
    );
    refused(
        &dir,
        &[
            "render",
            "-q",
            "s.ray",
            "--filter",
            "mitchell",
            "--filter-width",
            "0",
            "-o",
            "bad.png",
        ],
        "filter width",
    );
}
