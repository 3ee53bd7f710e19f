//! Data safety and bounded cost on the command line: no output replaces an
//! input or another output (refused with exit code 2 before any work, every
//! file left as it was), a render removes only files it created, bad output
//! folders and out-of-range options are found before rendering, non-regular
//! files are refused without blocking, and large images are counted against
//! the memory limit before they are decoded.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{finishes_within, interrupt, scratch, signal_when, start_checkpointed_with, stochray};

const SCENE: &str = "screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n";

/// Runs stochray in `dir` with `args`, stdin closed.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    stochray()
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `args` must be refused with exit code 2, naming `needle`, leaving every
/// file of `dir` as it was and adding none.
fn refused_untouched(dir: &Path, args: &[&str], needle: &str) {
    let before = snapshot(dir);
    let o = run_in(dir, args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    assert_eq!(snapshot(dir), before, "{args:?} changed the folder");
}

fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect();
    files.sort();
    files
}

#[test]
fn the_default_output_never_replaces_a_scene_named_like_an_image() {
    let dir = scratch("default");
    std::fs::write(dir.join("scene.png"), SCENE).unwrap();
    refused_untouched(&dir, &["render", "-q", "scene.png"], "the scene");
}

#[test]
fn no_output_replaces_an_input_or_another_output() {
    let dir = scratch("collide");
    std::fs::write(dir.join("s.exr"), format!("{SCENE}texture image tex.png\n")).unwrap();
    let o = run_in(&dir, &["texture", "brick", "tex.png", "--size", "8"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::create_dir(dir.join("sub")).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink("s.exr", dir.join("link.exr")).unwrap();
    let cases: &[&[&str]] = &[
        &["-o", "s.exr"],
        &["-o", "./sub/../s.exr"],
        #[cfg(unix)]
        &["-o", "link.exr"],
        &["-o", "tex.png"],
        &["--checkpoint", "out.exr", "-o", "out.exr"],
        &["--checkpoint", "ck.exr", "-o", "ck.preview.png"],
        &["--checkpoint", "s.exr", "-o", "o.png"],
        &[
            "--aov",
            "samples=out.png",
            "-o",
            "out.png",
            "--mean-spp",
            "8",
        ],
        &["--aov", "samples=tex.png", "-o", "o.png", "--mean-spp", "8"],
    ];
    for extra in cases {
        let mut args = vec!["render", "-q", "s.exr"];
        args.extend_from_slice(extra);
        refused_untouched(&dir, &args, "");
    }
    let o = run_in(&dir, &["render", "-q", "s.exr", "-o", "tex.png"]);
    assert!(stderr(&o).contains("the image texture"), "{}", stderr(&o));
}

#[test]
fn an_outfile_naming_an_include_is_refused() {
    let dir = scratch("include");
    std::fs::write(dir.join("s.ray"), "outfile inc.png\n#include \"inc.png\"\n").unwrap();
    std::fs::write(dir.join("inc.png"), SCENE).unwrap();
    refused_untouched(&dir, &["render", "-q", "s.ray"], "the include file");
}

#[test]
fn merge_and_diff_never_write_over_their_inputs() {
    let dir = scratch("merge");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "part.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    refused_untouched(&dir, &["merge", "part.exr", "-o", "./part.exr"], "the part");
    refused_untouched(
        &dir,
        &["diff", "part.exr", "part.exr", "--error-image", "part.exr"],
        "the image",
    );
}

#[test]
fn a_finished_render_removes_only_its_own_checkpoint() {
    let dir = scratch("cleanup");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    std::fs::write(dir.join("ck.preview.png"), "not the render's").unwrap();
    let o = run_in(
        &dir,
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "o.png",
            "--checkpoint",
            "ck.exr",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.join("ck.preview.png")).unwrap(),
        b"not the render's"
    );
    assert!(dir.join("o.png").exists());
}

#[test]
fn stale_temporaries_of_dead_runs_are_removed_and_others_kept() {
    let dir = scratch("stale");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    // No process has the largest pid a 32-bit pid_t holds.
    std::fs::write(dir.join(".o.png.2147483647.0.tmp"), "partial").unwrap();
    std::fs::write(dir.join(".o.png.notes.tmp"), "someone's").unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "o.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!dir.join(".o.png.2147483647.0.tmp").exists());
    assert!(dir.join(".o.png.notes.tmp").exists());
}

#[test]
fn a_bad_output_folder_is_found_before_rendering() {
    let dir = scratch("folder");
    // Large enough that rendering first would take a noticeable time.
    std::fs::write(
        dir.join("s.ray"),
        SCENE.replace("screen 8 8", "screen 2000 2000"),
    )
    .unwrap();
    let start = Instant::now();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "no-such-dir/x.png"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no folder no-such-dir"),
        "{}",
        stderr(&o)
    );
    assert!(start.elapsed() < Duration::from_secs(2));
}

#[test]
fn options_beyond_their_limits_are_refused() {
    let dir = scratch("limits");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    for (option, needle) in [
        (&["-D", "1500"][..], "-D"),
        (&["--threads", "100000"], "--threads"),
        (&["--threads", "18446744073709551615"], "--threads"),
        (&["-N", "4294967295"], "-N"),
        (&["-S", "300"], "-S"),
        (&["--time", "0s"], "--time"),
        (&["--target-error", "0"], "--target-error"),
    ] {
        let mut args = vec!["render", "-q", "s.ray", "-o", "o.png"];
        args.extend_from_slice(option);
        refused_untouched(&dir, &args, needle);
    }
    let o = run_in(&dir, &["resume", "x.exr", "--threads", "5000"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn unreadable_inputs_are_bad_input_with_clear_messages() {
    let dir = scratch("messages");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "a.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_in(&dir, &["diff", "a.png", "missing.png"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!stderr(&o).contains("os error"), "{}", stderr(&o));
    assert!(stderr(&o).contains("missing.png"), "{}", stderr(&o));
    let o = run_in(&dir, &["resume", "s.ray"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not a stochray film"), "{}", stderr(&o));
    // convert reads its input as diff does: missing or not an image, exit 2.
    for input in ["missing.png", "s.ray"] {
        let o = run_in(&dir, &["convert", input, "c.png"]);
        assert_eq!(o.status.code(), Some(2), "{input}: {}", stderr(&o));
    }
    // --flip's viewing distance sizes its filters: an absurd one is refused,
    // not a panic or an endless convolution.
    for ppd in ["1e308", "1e6", "0", "nan"] {
        let o = run_in(&dir, &["diff", "a.png", "a.png", &format!("--flip={ppd}")]);
        assert_eq!(o.status.code(), Some(2), "--flip={ppd}: {}", stderr(&o));
    }
    let o = run_in(&dir, &["render", "-q", "missing.ray"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("missing.ray: no such file") && !stderr(&o).contains("os error"),
        "{}",
        stderr(&o)
    );
}

#[cfg(unix)]
#[test]
fn fifos_are_refused_without_waiting_for_a_writer() {
    let dir = scratch("fifo");
    for name in ["f.ray", "f.png", "f.exr"] {
        let made = Command::new("mkfifo").arg(dir.join(name)).status().unwrap();
        assert!(made.success());
    }
    std::fs::write(dir.join("inc.ray"), format!("{SCENE}#include \"f.ray\"\n")).unwrap();
    std::fs::write(dir.join("tex.ray"), format!("{SCENE}texture image f.png\n")).unwrap();
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let cases: &[&[&str]] = &[
        &["render", "-q", "f.ray", "-o", "o.png"],
        // The loader blocked on a FIFO named as the OIDN library.
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "o.png",
            "--denoise",
            "--oidn-lib",
            "f.png",
        ],
        &["render", "-q", "inc.ray", "-o", "o.png"],
        &["render", "-q", "tex.ray", "-o", "o.png"],
        &["resume", "f.exr"],
        &["merge", "f.exr", "-o", "o.exr"],
        &["diff", "f.png", "f.png"],
    ];
    for args in cases {
        // A case that waits on its FIFO is killed and fails.
        let o = finishes_within(stochray().current_dir(&dir).args(*args), 20);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn image_textures_count_against_the_memory_limit_before_decoding() {
    let dir = scratch("memory");
    let side = 2048u32;
    let black = vec![0u8; (side * side * 3) as usize];
    image::save_buffer(
        dir.join("big.png"),
        &black,
        side,
        side,
        image::ExtendedColorType::Rgb8,
    )
    .unwrap();
    std::fs::write(
        dir.join("s.ray"),
        format!(
            "{SCENE}texture image big.png
"
        ),
    )
    .unwrap();
    // 2048² pixels decoded (float RGB) and mip-mapped are far above 64 MiB;
    // the frame and the one sphere far below.
    let o = run_in(
        &dir,
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "o.png",
            "--max-memory",
            "64M",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2048x2048 image texture"),
        "{}",
        stderr(&o)
    );
    // Named at the texture statement (line 6), as every scene error is.
    assert!(
        stderr(&o).starts_with("stochray: s.ray:6:"),
        "{}",
        stderr(&o)
    );
    let o = run_in(
        &dir,
        &["render", "-q", "s.ray", "-o", "o.png", "--max-memory", "1G"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_window_outside_the_image_or_inverted_is_refused_at_its_statement() {
    let dir = scratch("window");
    for (window, line) in [("window 5 2 5 2", 6), ("window 0 20 0 4", 6)] {
        std::fs::write(dir.join("s.ray"), format!("{SCENE}{window}\n")).unwrap();
        let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "o.png"]);
        assert_eq!(o.status.code(), Some(2), "{window}: {}", stderr(&o));
        assert!(
            stderr(&o).starts_with(&format!("stochray: s.ray:{line}:1: window ")),
            "{window}: {}",
            stderr(&o)
        );
        assert!(!dir.join("o.png").exists(), "{window}: no image is written");
    }
}

#[test]
fn an_obj_whose_material_library_is_missing_warns_at_its_line() {
    let dir = scratch("mtllib");
    std::fs::write(
        dir.join("m.obj"),
        "# a triangle\nmtllib gone.mtl\nv -1 0 -1\nv 1 0 -1\nv 0 0 1\nusemtl red\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(dir.join("s.ray"), format!("{SCENE}mesh m.obj\n")).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "o.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("m.obj:2:1: warning: material library")
            && stderr(&o).contains("gone.mtl"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_output_behind_a_link_is_written_through_and_a_device_refused() {
    let dir = scratch("links");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    std::fs::write(dir.join("real.png"), "old").unwrap();
    std::os::unix::fs::symlink("real.png", dir.join("link.png")).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "link.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let link = std::fs::symlink_metadata(dir.join("link.png")).unwrap();
    assert!(link.file_type().is_symlink(), "the link is kept");
    let written = std::fs::read(dir.join("real.png")).unwrap();
    assert!(
        written.starts_with(b"\x89PNG"),
        "the file it names is the image"
    );
    // A link to a device: refused before rendering, the link and the device kept.
    std::os::unix::fs::symlink("/dev/null", dir.join("null.png")).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "null.png"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("device"), "{}", stderr(&o));
    let link = std::fs::symlink_metadata(dir.join("null.png")).unwrap();
    assert!(link.file_type().is_symlink(), "the link is kept");
}

#[test]
fn denoise_never_writes_over_its_guide_images() {
    let dir = scratch("denoise-guides");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "f.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "guide.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Refused before the library is looked for: the same on every machine.
    refused_untouched(
        &dir,
        &[
            "denoise",
            "f.exr",
            "-o",
            "./guide.png",
            "--albedo",
            "guide.png",
        ],
        "the albedo image",
    );
    refused_untouched(
        &dir,
        &[
            "denoise",
            "f.exr",
            "-o",
            "guide.png",
            "--albedo",
            "f.exr",
            "--normal",
            "guide.png",
        ],
        "the normal image",
    );
}

#[test]
fn denoise_inputs_that_cannot_be_read_are_bad_input() {
    let dir = scratch("denoise-inputs");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "f.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let film = std::fs::read(dir.join("f.exr")).unwrap();
    std::fs::write(dir.join("cut.exr"), &film[..film.len() / 3]).unwrap();
    // Exit 2 naming the file, whether or not this machine has OIDN (the
    // images are read before the library is looked for).
    for (args, name) in [
        (&["denoise", "cut.exr", "-o", "d.png"][..], "cut.exr"),
        (&["denoise", "s.ray", "-o", "d.png"][..], "s.ray"),
        (
            &["denoise", "missing.exr", "-o", "d.png"][..],
            "missing.exr",
        ),
        (
            &["denoise", "f.exr", "-o", "d.png", "--albedo", "s.ray"][..],
            "s.ray",
        ),
        (
            &["denoise", "f.exr", "-o", "d.png", "--albedo", "/dev/zero"][..],
            "/dev/zero",
        ),
    ] {
        let o = run_in(&dir, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(name), "{args:?}: {}", stderr(&o));
    }
    assert!(!dir.join("d.png").exists());
}

#[test]
fn output_names_the_file_system_cannot_take_are_refused_before_rendering() {
    let dir = scratch("output-names");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let too_long = format!("{}.png", "a".repeat(300));
    for (args, needle) in [
        (vec!["-o", "x.png/"], "ending in '/'"),
        (
            vec!["-o", "o.png", "--aov", "albedo=al.exr/"],
            "ending in '/'",
        ),
        (
            vec!["-o", "o.png", "--checkpoint", "ck.exr/"],
            "ending in '/'",
        ),
        (vec!["-o", too_long.as_str()], "longer than 255 bytes"),
    ] {
        let mut all = vec!["render", "-q", "s.ray"];
        all.extend(args);
        refused_untouched(&dir, &all, needle);
    }
    // The longest legal name is written (its temporary's name is cut to fit).
    let longest = format!("{}.png", "a".repeat(251));
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", &longest]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join(&longest).is_file());
}

#[test]
fn an_oidn_library_named_bare_is_the_file_in_the_current_folder() {
    let dir = scratch("oidn-bare");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "f.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Not a library: the loader must read this file, not search its own path
    // for a library of that name (and report "no such file").
    std::fs::write(dir.join("junk.so"), [0u8; 4096]).unwrap();
    let o = run_in(
        &dir,
        &["denoise", "f.exr", "-o", "d.png", "--oidn-lib", "junk.so"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("junk.so") && !stderr(&o).contains("No such file"),
        "{}",
        stderr(&o)
    );
}

#[cfg(unix)]
#[test]
fn a_closed_or_full_standard_output_or_error_is_no_panic() {
    let dir = scratch("closed-streams");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "a.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    // diff's report is its product: a full disk under it is an error (exit 1).
    let o = stochray()
        .current_dir(&dir)
        .args(["diff", "a.png", "a.png"])
        .stdout(full())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("standard output"), "{}", stderr(&o));
    // Messages to a full standard error are dropped; the render still
    // succeeds, and a refusal is still exit 2.
    for (args, code) in [
        (&["render", "s.ray", "-o", "b.png"][..], 0),
        (&["render", "-q", "missing.ray"][..], 2),
    ] {
        let status = stochray()
            .current_dir(&dir)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(full())
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(code), "{args:?}");
    }
    assert!(dir.join("b.png").is_file());
}

#[test]
fn a_resumed_checkpoint_loads_no_library_it_names() {
    let dir = scratch("forged-checkpoint");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "part.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A checkpoint is a file anyone may have written: this one records a
    // render that denoises with a library of its choosing.
    let (film, mut info) = stochray::image_io::read_film(&dir.join("part.exr")).unwrap();
    info.command = [
        dir.to_str().unwrap(),
        "render",
        "-q",
        "s.ray",
        "-o",
        "o.png",
        "--denoise",
        "--oidn-lib",
        "recorded.so",
    ]
    .map(String::from)
    .to_vec();
    stochray::image_io::write_film(&dir.join("ck.exr"), &film, &info).unwrap();
    std::fs::write(dir.join("recorded.so"), [0u8; 4096]).unwrap();
    std::fs::write(dir.join("mine.so"), [0u8; 4096]).unwrap();
    let before = snapshot(&dir);
    let o = run_in(&dir, &["resume", "ck.exr"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("recorded.so")
            && stderr(&o).contains("--oidn-lib PATH")
            && !stderr(&o).contains("cannot load"),
        "the recorded library was tried: {}",
        stderr(&o)
    );
    // A library named to resume is the one loaded (this one is no library).
    let o = run_in(&dir, &["resume", "ck.exr", "--oidn-lib", "mine.so"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("mine.so") && !stderr(&o).contains("recorded.so"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        snapshot(&dir),
        before,
        "a refused resume changed the folder"
    );
}

#[test]
fn denoising_imports_no_python_module_from_the_current_folder() {
    let dir = scratch("pyoidn-here");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "f.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // `python3 -c "import pyoidn"`, asked where the package is, imported a
    // pyoidn.py lying in the scene's folder first: code the folder chose.
    let marker = dir.join("imported");
    std::fs::write(
        dir.join("pyoidn.py"),
        format!("open({:?}, 'w').write('ran')\n", marker.to_str().unwrap()),
    )
    .unwrap();
    for args in [
        &["render", "-q", "s.ray", "-o", "o.png", "--denoise"][..],
        &["denoise", "f.exr", "-o", "d.png"],
    ] {
        let o = stochray()
            .current_dir(&dir)
            .args(args)
            .env_remove("STOCHRAY_OIDN_LIB")
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
        assert!(!marker.exists(), "{args:?} ran the folder's pyoidn.py");
    }
}

#[test]
fn thread_settings_in_the_environment_beyond_limits_are_refused() {
    let dir = scratch("thread-environment");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    // RAYON_NUM_THREADS=100000 hung starting the threads; a minimum stack
    // no thread can have panicked at the pool's first use.
    for (variable, value, needle) in [
        ("RAYON_NUM_THREADS", "100000", "RAYON_NUM_THREADS"),
        ("RUST_MIN_STACK", "99999999999999", "threads"),
    ] {
        let o = finishes_within(
            stochray()
                .current_dir(&dir)
                .args(["render", "-q", "s.ray", "-o", "o.png"])
                .env(variable, value),
            30,
        );
        assert_eq!(o.status.code(), Some(2), "{variable}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(needle) && !stderr(&o).contains("panicked"),
            "{variable}: {}",
            stderr(&o)
        );
        assert!(!dir.join("o.png").exists());
    }
    // In range: as --threads would be.
    let o = finishes_within(
        stochray()
            .current_dir(&dir)
            .args(["render", "-q", "s.ray", "-o", "o.png"])
            .env("RAYON_NUM_THREADS", "3"),
        30,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A checkpoint of `s.ray` in `dir` (complete: resuming it only writes),
/// recording `command` as the render to resume, run in `folder`.
fn forged_checkpoint(dir: &Path, folder: &Path, command: &[&str]) {
    let o = run_in(dir, &["render", "-q", "s.ray", "-o", "part.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (film, mut info) = stochray::image_io::read_film(&dir.join("part.exr")).unwrap();
    info.command = std::iter::once(folder.to_str().unwrap())
        .chain(command.iter().copied())
        .map(String::from)
        .collect();
    stochray::image_io::write_film(&dir.join("ck.exr"), &film, &info).unwrap();
    std::fs::remove_file(dir.join("part.exr")).unwrap();
}

#[test]
fn a_resumed_checkpoint_writes_only_new_files_beside_itself() {
    let root = scratch("forged-outputs");
    let (dir, user) = (root.join("downloads"), root.join("user"));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    std::fs::write(user.join("thesis.png"), b"precious").unwrap();
    std::fs::write(dir.join("holiday.png"), b"mine").unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(user.join("thesis.png"), dir.join("link.png")).unwrap();
    let thesis = user.join("thesis.png");
    let thesis = thesis.to_str().unwrap();
    let albedo = format!("albedo={}", user.join("a.exr").display());
    let cases: [(&[&str], &str); 5] = [
        (&["-o", thesis], "outside the checkpoint's folder"),
        (
            &["-o", "../user/thesis.png"],
            "outside the checkpoint's folder",
        ),
        (
            &["-o", "o.png", "--aov", albedo.as_str()],
            "outside the checkpoint's folder",
        ),
        (&["-o", "holiday.png"], "which exists"),
        (&["-o", "link.png"], "outside the checkpoint's folder"),
    ];
    for (outputs, needle) in cases {
        let mut command = vec!["render", "-q", "s.ray", "--checkpoint", "ck.exr"];
        command.extend(outputs);
        forged_checkpoint(&dir, &dir, &command);
        let before = (snapshot(&dir), snapshot(&user));
        let o = run_in(&dir, &["resume", "-q", "ck.exr"]);
        assert_eq!(o.status.code(), Some(2), "{outputs:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(needle) && stderr(&o).contains("--trust"),
            "{outputs:?}: {}",
            stderr(&o)
        );
        assert_eq!((snapshot(&dir), snapshot(&user)), before, "{outputs:?}");
    }
    // The checkpoint's folder itself is the file's to choose: the outputs
    // are bounded by where the checkpoint is, not by what it records.
    forged_checkpoint(
        &dir,
        &user,
        &["render", "-q", "../downloads/s.ray", "-o", "thesis.png"],
    );
    let o = run_in(&dir, &["resume", "-q", "ck.exr"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("outside the checkpoint's folder"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(user.join("thesis.png")).unwrap(), b"precious");
    // A checkpoint of one's own runs as recorded.
    forged_checkpoint(&dir, &dir, &["render", "-q", "s.ray", "-o", thesis]);
    let o = run_in(&dir, &["resume", "-q", "--trust", "ck.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(user.join("thesis.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    // A new file beside the checkpoint is written without --trust.
    forged_checkpoint(&dir, &dir, &["render", "-q", "s.ray", "-o", "new.png"]);
    let o = run_in(&dir, &["resume", "-q", "ck.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("new.png").is_file() && !dir.join("ck.exr").exists());
}

#[test]
fn a_resumed_checkpoint_sends_nothing_to_the_host_it_names() {
    let dir = scratch("forged-viewer");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let viewer = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    viewer.set_nonblocking(true).unwrap();
    let address = viewer.local_addr().unwrap().to_string();
    // Nor is a page served on the port it names: that port is taken here,
    // so a resume that tried to serve there would fail.
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    forged_checkpoint(
        &dir,
        &dir,
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "o.png",
            "--display-server",
            address.as_str(),
            "--preview-http",
            port.as_str(),
        ],
    );
    let o = run_in(&dir, &["resume", "-q", "ck.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for named in [&address, &format!("port {port}")] {
        assert!(
            stderr(&o).contains(named.as_str()) && stderr(&o).contains("--trust"),
            "{}",
            stderr(&o)
        );
    }
    assert!(dir.join("o.png").is_file());
    assert!(
        viewer.accept().is_err(),
        "the recorded viewer was contacted"
    );
}

#[test]
fn a_scenes_outfile_names_a_file_beside_it() {
    let root = scratch("outfile-outside");
    let dir = root.join("scene");
    std::fs::create_dir_all(dir.join("renders")).unwrap();
    std::fs::write(root.join("thesis.png"), b"precious").unwrap();
    let thesis = root.join("thesis.png");
    for name in [
        thesis.to_str().unwrap(),
        "../thesis.png",
        "renders/../../thesis.png",
    ] {
        std::fs::write(dir.join("s.ray"), format!("outfile {name}\n{SCENE}")).unwrap();
        // The render goes on (Rayshade renders such a scene), writing the
        // name's last part beside the scene, with a warning at its place.
        let _ = std::fs::remove_file(dir.join("thesis.png"));
        let o = run_in(&dir, &["render", "-q", "s.ray"]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("s.ray:1:9: warning: outfile") && stderr(&o).contains("-o"),
            "{name}: {}",
            stderr(&o)
        );
        assert_eq!(std::fs::read(&thesis).unwrap(), b"precious");
        assert!(
            dir.join("thesis.png").is_file(),
            "{name}: not written beside the scene"
        );
        // Named on the command line, the same file is the user's choice.
        let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "renders/mine.png"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    std::fs::write(
        dir.join("s.ray"),
        format!("outfile ./renders/x.png\n{SCENE}"),
    )
    .unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("renders/x.png").is_file());
}

#[test]
fn an_input_named_like_a_dead_runs_temporary_is_kept() {
    let dir = scratch("input-like-temporary");
    // `.o.png.PID.N.tmp` with no process PID: what a killed write of o.png
    // leaves, and what the next render of o.png removes, but for inputs.
    let scene = ".o.png.2147483647.0.tmp";
    let include = ".o.png.2147483647.1.tmp";
    std::fs::write(dir.join(scene), format!("#include \"{include}\"\n{SCENE}")).unwrap();
    std::fs::write(dir.join(include), "sphere 0.5 1 0 0\n").unwrap();
    std::fs::write(dir.join(".o.png.2147483647.2.tmp"), b"left by a killed run").unwrap();
    let o = run_in(&dir, &["render", "-q", scene, "-o", "o.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join(scene).is_file() && dir.join(include).is_file());
    assert!(!dir.join(".o.png.2147483647.2.tmp").exists());
}

#[test]
fn a_read_only_output_is_refused_before_work() {
    let dir = scratch("read-only-output");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    std::fs::write(dir.join("kept.png"), b"kept").unwrap();
    let mut permissions = std::fs::metadata(dir.join("kept.png"))
        .unwrap()
        .permissions();
    permissions.set_readonly(true);
    std::fs::set_permissions(dir.join("kept.png"), permissions).unwrap();
    refused_untouched(
        &dir,
        &["render", "-q", "s.ray", "-o", "kept.png"],
        "read-only",
    );
    refused_untouched(
        &dir,
        &["texture", "brick", "kept.png", "--size", "8"],
        "read-only",
    );
}

/// Temporaries (`.NAME.PID.N.tmp`) in `dir`.
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".tmp"))
        .collect()
}

/// Runs `command` under a file-size limit of `bytes` (`ulimit -f`).
#[cfg(unix)]
fn with_file_size_limit(command: &mut Command, bytes: u64) {
    use std::os::unix::process::CommandExt;
    // SAFETY: setrlimit is async-signal-safe; the limit is the child's own.
    unsafe {
        command.pre_exec(move || {
            let limit = libc::rlimit {
                rlim_cur: bytes,
                rlim_max: bytes,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &limit) == 0 {
                Ok(())
            } else {
                Err(std::io::Error::last_os_error())
            }
        });
    }
}

#[cfg(unix)]
#[test]
fn a_write_beyond_the_file_size_limit_fails_and_leaves_nothing() {
    let dir = scratch("file-size-limit");
    std::fs::write(
        dir.join("s.ray"),
        SCENE.replace("screen 8 8", "screen 128 128"),
    )
    .unwrap();
    std::fs::write(dir.join("o.exr"), b"old").unwrap();
    let mut command = stochray();
    command
        .current_dir(&dir)
        .args(["render", "-q", "s.ray", "-o", "o.exr"]);
    with_file_size_limit(&mut command, 1024);
    let o = finishes_within(&mut command, 60);
    // SIGXFSZ ended the process mid-write, leaving the temporary.
    assert_eq!(o.status.code(), Some(1), "{:?}: {}", o.status, stderr(&o));
    assert!(
        stderr(&o).contains("o.exr: cannot write image"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(dir.join("o.exr")).unwrap(), b"old");
    assert_eq!(temporaries(&dir), Vec::<String>::new());
}

#[cfg(unix)]
#[test]
fn a_signal_during_the_write_leaves_the_old_file_and_no_temporary() {
    use std::os::unix::process::ExitStatusExt;
    let dir = scratch("signal-mid-write");
    // A large PNG: its compression takes long enough to be caught.
    std::fs::write(
        dir.join("s.ray"),
        SCENE.replace("screen 8 8", "screen 1600 1600"),
    )
    .unwrap();
    for signal in ["-TERM", "-HUP", "-INT"] {
        std::fs::write(dir.join("o.png"), b"old").unwrap();
        let mut child = stochray()
            .current_dir(&dir)
            .args(["render", "-q", "-S", "1", "s.ray", "-o", "o.png"])
            .stdin(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let status = signal_when(&mut child, || !temporaries(&dir).is_empty(), signal);
        let old = std::fs::read(dir.join("o.png")).unwrap();
        if status.success() {
            // The write won the race: the image is whole.
            assert!(old.starts_with(b"\x89PNG"), "{signal}");
        } else {
            assert!(status.signal().is_some(), "{signal}: {status:?}");
            assert_eq!(old, b"old", "{signal}");
        }
        assert_eq!(temporaries(&dir), Vec::<String>::new(), "{signal}");
    }
}

#[test]
fn an_interrupted_render_keeps_a_file_where_its_preview_would_go() {
    let dir = scratch("foreign-preview");
    let slow = "screen 160 120\nsamples 16\neyep 0 -5 0\nlookp 0 0 0\n\
        light 1 extended 1 0 -5 5\nsphere 1 0 0 0\n";
    std::fs::write(dir.join("s.ray"), slow).unwrap();
    // A file of the user's, named as the checkpoint's preview would be.
    std::fs::write(dir.join("ck.preview.png"), b"mine").unwrap();
    let mut child = start_checkpointed_with(&dir, &[]);
    assert_eq!(interrupt(&mut child, &dir, "-INT"), 130);
    let mut message = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut message).unwrap();
    assert!(message.contains("no preview"), "{message}");
    assert_eq!(std::fs::read(dir.join("ck.preview.png")).unwrap(), b"mine");
    // The resumed render, ending, removes its checkpoint and not that file.
    let o = run_in(&dir, &["resume", "-q", "ck.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("out.png").is_file() && !dir.join("ck.exr").exists());
    assert_eq!(std::fs::read(dir.join("ck.preview.png")).unwrap(), b"mine");
}

#[cfg(unix)]
#[test]
fn a_checkpoint_that_cannot_be_written_does_not_lose_the_render() {
    let dir = scratch("checkpoint-too-large");
    let slow = "screen 160 120\nsamples 16\neyep 0 -5 0\nlookp 0 0 0\n\
        light 1 extended 1 0 -5 5\nsphere 1 0 0 0\n";
    std::fs::write(dir.join("s.ray"), slow).unwrap();
    let mut command = stochray();
    command
        .current_dir(&dir)
        .args([
            "render",
            "-q",
            "s.ray",
            "-o",
            "o.png",
            "--checkpoint",
            "ck.exr",
        ])
        .args(["--checkpoint-every", "20ms"]);
    // The film (sums and counts of every pixel) is far larger than the
    // image: under this limit no checkpoint fits, the PNG does (as a disk
    // that fills up during the render).
    with_file_size_limit(&mut command, 16 << 10);
    let o = finishes_within(&mut command, 120);
    assert!(o.status.success(), "{:?}: {}", o.status, stderr(&o));
    assert!(stderr(&o).contains("the render goes on"), "{}", stderr(&o));
    assert!(dir.join("o.png").is_file());
    assert_eq!(temporaries(&dir), Vec::<String>::new());
}

#[test]
fn a_checkpoint_is_never_named_over_a_file_that_exists() {
    let dir = scratch("checkpoint-over-a-film");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    // A finished film (no command to resume): a checkpoint named over it
    // wrote over it while the render ran and removed it at the end.
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "final.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(dir.join("notes.exr"), b"notes").unwrap();
    for name in ["final.exr", "notes.exr"] {
        refused_untouched(
            &dir,
            &["render", "-q", "s.ray", "-o", "o.png", "--checkpoint", name],
            "exists",
        );
    }
    // -c continues a checkpoint that exists; a finished film is no checkpoint.
    let o = run_in(
        &dir,
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "o.png",
            "-c",
            "--checkpoint",
            "new.exr",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn names_made_from_the_output_write_over_no_file_without_force() {
    let dir = scratch("derived-names");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    // Files the user has at names a render makes from `-o o.png`.
    for name in ["o.albedo.exr", "o.samples.png", "o.0002.png"] {
        let dir = dir.join(name.replace('.', "-"));
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("s.ray"), SCENE).unwrap();
        std::fs::write(dir.join(name), b"precious").unwrap();
        let cases: [&[&str]; 3] = [
            &["--aov", "albedo"],
            &["--aov", "samples", "--mean-spp", "4"],
            &["-N", "3"],
        ];
        let case = match name {
            "o.albedo.exr" => cases[0],
            "o.samples.png" => cases[1],
            _ => cases[2],
        };
        let mut args = vec!["render", "-q", "s.ray", "-o", "o.png"];
        args.extend_from_slice(case);
        refused_untouched(&dir, &args, "--force");
        assert!(stderr(&run_in(&dir, &args)).contains(name));
        // Named, or with --force, the file is the render's to write.
        args.push("--force");
        let o = run_in(&dir, &args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert_ne!(std::fs::read(dir.join(name)).unwrap(), b"precious");
    }
    // A name the user typed is written over as before.
    std::fs::write(dir.join("a.exr"), b"old").unwrap();
    let o = run_in(
        &dir,
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "o.png",
            "--aov",
            "albedo=a.exr",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(std::fs::read(dir.join("a.exr")).unwrap(), b"old");
}

#[test]
fn two_renders_never_share_a_checkpoint() {
    let dir = scratch("checkpoint-lock");
    std::fs::write(
        dir.join("s.ray"),
        "screen 512 512\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\nsphere 1 0 0 0\n",
    )
    .unwrap();
    let mut first = start_checkpointed_with(&dir, &["-S", "16", "--threads", "1"]);
    let lock = dir.join(".ck.exr.lock");
    let deadline = Instant::now() + Duration::from_secs(30);
    while !dir.join("ck.exr").exists() {
        assert!(Instant::now() < deadline, "no checkpoint came");
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(lock.exists());
    // A second render, or a resume, of the checkpoint while the first runs.
    let second = run_in(
        &dir,
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "b.png",
            "--checkpoint",
            "ck.exr",
            "-c",
        ],
    );
    let resumed = run_in(&dir, &["resume", "-q", "ck.exr"]);
    for o in [&second, &resumed] {
        assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
        assert!(stderr(o).contains("in use"), "{}", stderr(o));
    }
    assert!(!dir.join("b.png").exists());
    assert!(
        first.try_wait().unwrap().is_none(),
        "the first render ended"
    );
    assert_eq!(interrupt(&mut first, &dir, "-INT"), 130);
    // Its lock is gone with it, and its checkpoint is its own, whole.
    assert!(!lock.exists());
    assert!(stochray::image_io::is_checkpoint(&dir.join("ck.exr")));
}

#[cfg(unix)]
#[test]
fn a_checkpointed_render_of_a_name_that_is_not_text_is_refused_not_a_panic() {
    use std::os::unix::ffi::OsStrExt;
    let dir = scratch("latin1");
    let scene = std::ffi::OsStr::from_bytes(b"s\xff.ray");
    std::fs::write(dir.join(scene), SCENE).unwrap();
    let render = |extra: &[&str]| {
        stochray()
            .current_dir(&dir)
            .args(["render", "-q", "-o", "o.png"])
            .arg(scene)
            .args(extra)
            .stdin(Stdio::null())
            .output()
            .unwrap()
    };
    // The checkpoint records its command as text: the name panicked there.
    let o = render(&["--checkpoint", "ck.exr"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not UTF-8"), "{}", stderr(&o));
    assert!(!dir.join("o.png").exists() && !dir.join("ck.exr").exists());
    // Without a checkpoint the name is only a file name.
    let o = render(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn continuing_a_finished_film_is_refused_and_the_film_kept() {
    let dir = scratch("continue-film");
    std::fs::write(dir.join("s.ray"), SCENE).unwrap();
    let o = run_in(&dir, &["render", "-q", "s.ray", "-o", "film.exr"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // `-c` took the finished film for a checkpoint, rendered nothing, wrote
    // the image and removed the film as a render removes its checkpoint.
    refused_untouched(
        &dir,
        &[
            "render",
            "-q",
            "s.ray",
            "-o",
            "o.png",
            "--checkpoint",
            "film.exr",
            "-c",
        ],
        "not a checkpoint",
    );
}

#[test]
fn ray_trees_of_a_thousand_levels_render_on_every_thread_count() {
    // Two facing full mirrors, each also specular under a light: every
    // camera ray is reflected `maxdepth` (1000) times, one recursion a
    // level. The render workers' stacks must hold that, whether the render
    // runs on the shared pool (the default thread count) or a pool of its
    // own: the shared pool once kept rayon's 2 MiB and aborted with a stack
    // overflow at about 500 levels.
    let dir = scratch("deep-mirrors");
    std::fs::write(
        dir.join("m.ray"),
        "screen 16 16\ncutoff 0\nmaxdepth 1000\neyep 0 0 0\nlookp 0 1 0\nfov 10\n\
         light 1 point 0 0 1\n\
         surface m reflect 1 specular 1 1 1 diffuse .2 .2 .2\n\
         plane m 0 -1 0 0 5 0\nplane m 0 1 0 0 -5 0\n",
    )
    .unwrap();
    for threads in [None, Some("1"), Some("3")] {
        let mut args = vec!["render", "-q", "m.ray", "-o", "o.png", "-S", "1"];
        if let Some(n) = threads {
            args.extend(["--threads", n]);
        }
        let o = run_in(&dir, &args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(dir.join("o.png").exists());
        std::fs::remove_file(dir.join("o.png")).unwrap();
    }
}
