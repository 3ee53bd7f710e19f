use std::sync::atomic::{AtomicBool, Ordering};

use super::*;

/// A sphere on a floor under an extended light: shadows, a silhouette.
const BALL: &str = "screen 24 20\nsamples 2\neyep 0 -8 3\nlookp 0 0 0.5\n\
    light 1 extended 1 3 -4 6\nsurface red diffuse 0.8 0.2 0.2\n\
    surface grey diffuse 0.6 0.6 0.6\nsphere red 1 0 0 1\nplane grey 0 0 0 0 0 1\n";

fn text(source: &str) -> SceneSource {
    SceneSource::Text {
        name: "ball.ray".into(),
        text: source.into(),
    }
}

fn two_threads() -> RenderOptions {
    RenderOptions {
        threads: 2,
        ..RenderOptions::default()
    }
}

#[test]
fn a_parse_error_keeps_its_file_line_and_column() {
    let Err(error) = load(&text("screen 8 8\nsphere nosuch 1 0 0 0\n"), &[]) else {
        panic!("an unknown surface must be refused");
    };
    let Error::Scene { location, .. } = &error else {
        panic!("not a scene error: {error}");
    };
    assert_eq!((&*location.file, location.line), ("ball.ray", 2));
    assert!(error.to_string().starts_with("ball.ray:2:"), "{error}");
}

#[test]
fn defines_reach_the_preprocessor() {
    let source = text("#ifdef BIG\nscreen 12 10\n#else\nscreen 6 5\n#endif\nsphere 1 0 0 0\n");
    let big = load(&source, &[("BIG".into(), "1".into())]).unwrap();
    let small = load(&source, &[]).unwrap();
    let size = |s: &LoadedScene| {
        let image = s
            .render(&two_threads(), &JobHooks::default())
            .unwrap()
            .image;
        (image.width, image.height)
    };
    assert_eq!(size(&big), (12, 10));
    assert_eq!(size(&small), (6, 5));
}

#[test]
fn a_loaded_scene_renders_many_times_and_run_does_both() {
    let loaded = load(&text(BALL), &[]).unwrap();
    let first = loaded.render(&two_threads(), &JobHooks::default()).unwrap();
    let second = loaded.render(&two_threads(), &JobHooks::default()).unwrap();
    assert!(first.film == second.film);
    // Options that reshape the scene rebuild it; going back gives the first again.
    let larger = RenderOptions {
        size: Some((30, 25)),
        ..two_threads()
    };
    let resized = loaded.render(&larger, &JobHooks::default()).unwrap();
    assert_eq!((resized.image.width, resized.image.height), (30, 25));
    let again = loaded.render(&two_threads(), &JobHooks::default()).unwrap();
    assert!(again.film == first.film);
    let job = RenderJob {
        scene: text(BALL),
        defines: Vec::new(),
        options: two_threads(),
    };
    assert!(run(&job, &JobHooks::default()).unwrap().film == first.film);
}

#[test]
fn a_crop_returns_its_pixels_as_the_frame_has_them() {
    let loaded = load(&text(BALL), &[]).unwrap();
    let full = loaded.render(&two_threads(), &JobHooks::default()).unwrap();
    let region = Region {
        x0: 5,
        x1: 17,
        y0: 3,
        y1: 11,
    };
    let crop = RenderOptions {
        crop: Some(region),
        ..two_threads()
    };
    let part = loaded.render(&crop, &JobHooks::default()).unwrap();
    assert_eq!((part.image.width, part.image.height), (12, 8));
    for y in 0..8 {
        for x in 0..12 {
            assert_eq!(part.image.pixel(x, y), full.image.pixel(x + 5, y + 3));
        }
    }
    assert_eq!(part.part.region, region);
}

#[test]
fn a_cancelled_render_resumes_to_the_uninterrupted_film() {
    let loaded = load(&text(BALL), &[]).unwrap();
    let full = loaded.render(&two_threads(), &JobHooks::default()).unwrap();
    let cancel = AtomicBool::new(false);
    let stop = |_: &Progress| cancel.store(true, Ordering::Relaxed);
    let hooks = JobHooks {
        progress: Some(&stop),
        cancel: Some(&cancel),
        ..JobHooks::default()
    };
    let one_thread = RenderOptions {
        threads: 1,
        ..RenderOptions::default()
    };
    let partial = loaded.render(&one_thread, &hooks).unwrap();
    assert!(!partial.complete);
    let resume = Resume {
        film: partial.film,
        part: partial.part.clone(),
    };
    let resumed = loaded
        .render_from(&two_threads(), Some(resume), &JobHooks::default())
        .unwrap();
    assert!(resumed.complete);
    assert!(resumed.film == full.film);
    // Another seed is another render: its checkpoint is refused.
    let reseeded = RenderOptions {
        seed: 7,
        ..two_threads()
    };
    let resume = Resume {
        film: full.film.clone(),
        part: full.part.clone(),
    };
    assert!(loaded
        .render_from(&reseeded, Some(resume), &JobHooks::default())
        .is_err());
}

#[test]
fn a_job_survives_serialisation() {
    let job = RenderJob {
        scene: SceneSource::Path("scenes/ball.ray".into()),
        defines: vec![("N".into(), "3".into())],
        options: RenderOptions {
            crop: Some(Region {
                x0: 1,
                x1: 2,
                y0: 3,
                y1: 4,
            }),
            mode: Some(Mode::Converge {
                target_error: Some(0.01),
                time: Some(std::time::Duration::from_millis(1500)),
                mean_spp: None,
                max_spp: Some(256),
            }),
            filter: Some(FilterKind::Mitchell),
            ..RenderOptions::default()
        },
    };
    let text = serde_json::to_string(&job).unwrap();
    let back: RenderJob = serde_json::from_str(&text).unwrap();
    assert_eq!(back, job);
    // Options left out take their defaults.
    let sparse: RenderOptions = serde_json::from_str(r#"{"seed": 5}"#).unwrap();
    assert_eq!(
        sparse,
        RenderOptions {
            seed: 5,
            ..RenderOptions::default()
        }
    );
}

/// Twelve coloured point lights over a ball: with more than eight lights a
/// hit draws four of them unless told otherwise.
fn many_lights() -> String {
    let mut text = String::from(
        "screen 24 20\nsamples 2\neyep 0 -8 3\nlookp 0 0 0.5\n\
         surface grey diffuse 0.7 0.7 0.7\nsphere grey 1 0 0 1\nplane grey 0 0 0 0 0 1\n",
    );
    for k in 0u8..12 {
        let (x, y) = (f32::from(k % 4) * 2.0 - 3.0, f32::from(k / 4) * 2.0 - 2.0);
        let c = [0.3, 0.1, 0.05][usize::from(k % 3)];
        text += &format!("light {c} {} 0.1 point {x} {y} 4\n", 0.35 - c);
    }
    text
}

fn modes() -> [(&'static str, Mode); 3] {
    [
        ("uniform", Mode::Uniform),
        (
            "contrast",
            Mode::Contrast {
                threshold: Some([0.05; 3]),
            },
        ),
        (
            "converge",
            Mode::Converge {
                target_error: None,
                time: None,
                mean_spp: Some(16),
                max_spp: Some(64),
            },
        ),
    ]
}

#[test]
fn every_sampling_option_changes_the_image_in_every_mode() {
    let loaded = load(&text(&many_lights()), &[]).unwrap();
    let image = |options: &RenderOptions| {
        loaded
            .render(options, &JobHooks::default())
            .unwrap()
            .image
            .pixels
    };
    for (name, mode) in modes() {
        let base = RenderOptions {
            mode: Some(mode),
            light_samples: Some(1),
            ..two_threads()
        };
        let reference = image(&base);
        assert_eq!(image(&base), reference, "{name}: not repeatable");
        let variants = [
            (
                "light samples 0",
                RenderOptions {
                    light_samples: Some(0),
                    ..base.clone()
                },
            ),
            (
                "seed",
                RenderOptions {
                    seed: 9,
                    ..base.clone()
                },
            ),
            (
                "sampler",
                RenderOptions {
                    sampler: SamplerKind::Independent,
                    ..base.clone()
                },
            ),
        ];
        for (option, options) in variants {
            assert_ne!(image(&options), reference, "{name}: {option} ignored");
        }
    }
}

#[test]
fn a_converging_render_filters_its_samples() {
    let loaded = load(&text(BALL), &[]).unwrap();
    let converge = |filter: Option<FilterKind>| RenderOptions {
        mode: Some(modes()[2].1.clone()),
        filter,
        ..two_threads()
    };
    let render = |o: &RenderOptions| loaded.render(o, &JobHooks::default()).unwrap();
    let boxed = render(&converge(None));
    let mitchell = render(&converge(Some(FilterKind::Mitchell)));
    assert_ne!(mitchell.image.pixels, boxed.image.pixels);
    assert!(mitchell.film.filter != boxed.film.filter);
    // The same samples, only weighted otherwise: each pixel keeps its count.
    let counts = |r: &RenderResult| r.film.pixels.iter().map(|p| p.count).collect::<Vec<_>>();
    assert_eq!(counts(&mitchell), counts(&boxed));
    // And a filter normalises: a constant background stays that constant.
    let flat = load(
        &text("screen 16 12\nbackground 0.25 0.5 0.75\nsphere 0.1 0 -20 0\n"),
        &[],
    )
    .unwrap();
    let gaussian = flat
        .render(&converge(Some(FilterKind::Gaussian)), &JobHooks::default())
        .unwrap();
    for p in &gaussian.image.pixels {
        assert!(
            (p.x - 0.25).abs() < 1e-5 && (p.z - 0.75).abs() < 1e-5,
            "{p:?}"
        );
    }
}

#[test]
fn a_text_scenes_includes_are_its_sources_and_in_its_fingerprint() {
    let folder = std::env::temp_dir().join(format!("stochray-text-include-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let part = folder.join("part.ray");
    let source = text(&format!(
        "screen 6 5\nsamples 1\n#include \"{}\"\nlight 1 point 0 -5 5\n",
        part.display()
    ));
    // Only a comment differs: the description is the same, the file is not.
    let hash = |comment: &str| {
        std::fs::write(&part, format!("/* {comment} */ sphere 1 0 0 0\n")).unwrap();
        let loaded = load(&source, &[]).unwrap();
        assert_eq!(loaded.sources(), [part.clone()]);
        let result = loaded.render(&two_threads(), &JobHooks::default()).unwrap();
        result.part.scene_hash
    };
    let (before, after) = (hash("before"), hash("after"));
    std::fs::remove_dir_all(&folder).unwrap();
    assert_ne!(
        before, after,
        "editing the included file must change the fingerprint"
    );
}
