use std::sync::atomic::{AtomicBool, Ordering};

use super::*;
use crate::render::Aov;
use crate::texture::TextureFilter;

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
        assert_eq!(loaded.sources(), std::slice::from_ref(&part));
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

/// A sphere that moves with the frame's time.
const MOVING: &str = "screen 16 8\nsamples 2\nframes 6\n\
    surface glow ambient 1 1 1 diffuse 0 0 0\n\
    sphere glow 0.5 0 0 0 translate (time - 1.5) 0 0\n";

#[test]
fn a_checkpoint_of_one_frame_does_not_resume_as_another() {
    let loaded = load(&text(MOVING), &[]).unwrap();
    let frame = |n: u32| RenderOptions {
        frame: Some(n),
        mode: Some(Mode::Uniform),
        ..two_threads()
    };
    let three = loaded.render(&frame(3), &JobHooks::default()).unwrap();
    let four = loaded.render(&frame(4), &JobHooks::default()).unwrap();
    assert_ne!(three.part.scene_hash, four.part.scene_hash);
    // The first frame is what the description alone renders: its
    // fingerprint is a still's, whether or not it is named.
    let first = loaded.render(&frame(0), &JobHooks::default()).unwrap();
    let unnamed = loaded
        .render(
            &RenderOptions {
                mode: Some(Mode::Uniform),
                ..two_threads()
            },
            &JobHooks::default(),
        )
        .unwrap();
    assert_eq!(first.part.scene_hash, unnamed.part.scene_hash);
    let resume = Resume {
        film: three.film,
        part: three.part,
    };
    let Err(error) = loaded.render_from(&frame(4), Some(resume), &JobHooks::default()) else {
        panic!("frame 3's checkpoint resumed as frame 4");
    };
    assert!(error.to_string().contains("cannot be resumed"), "{error}");
}

/// A resume with other options names the option and both values, where
/// it said "the scene changed" (the options are in the fingerprint too).
#[test]
fn a_resume_with_other_options_names_the_option() {
    let loaded = load(&text("screen 8 6\nsamples 2\nsphere 1 0 0 0\n"), &[]).unwrap();
    let first = loaded.render(&two_threads(), &JobHooks::default()).unwrap();
    let cases = [
        (
            RenderOptions {
                size: Some((4, 3)),
                ..two_threads()
            },
            "the resolution (-R or the scene's screen) changed: the checkpoint has 8x6, \
             this render asks for 4x3; it cannot be resumed",
        ),
        (
            RenderOptions {
                samples: Some(3),
                ..two_threads()
            },
            "the samples per axis (-S or the scene's samples) changed: the checkpoint has 2, \
             this render asks for 3",
        ),
        (
            RenderOptions {
                seed: first.part.seed.unwrap() + 1,
                ..two_threads()
            },
            "the seed (--seed) changed",
        ),
        (
            RenderOptions {
                crop: Some(Region {
                    x0: 0,
                    x1: 4,
                    y0: 0,
                    y1: 6,
                }),
                ..two_threads()
            },
            "the region (--crop, -W, -X or the scene's window or crop) changed: \
             the checkpoint has x 0..8, y 0..6, this render asks for x 0..4, y 0..6",
        ),
        (
            RenderOptions {
                samples_from: Some(1),
                ..two_threads()
            },
            "the sample range (--samples-from/--samples-to) changed: the checkpoint has 0..4",
        ),
        // These said only "the sampling options changed" (the film held
        // them as a digest); it records their values now.
        (
            RenderOptions {
                sampler: SamplerKind::Independent,
                ..two_threads()
            },
            "the sampler (--sampler) changed: the checkpoint has stratified, \
             this render asks for independent; it cannot be resumed",
        ),
        (
            RenderOptions {
                shadows: false,
                ..two_threads()
            },
            "shadows (--no-shadows) changed: the checkpoint has on, this render asks for off",
        ),
        (
            RenderOptions {
                light_samples: Some(4),
                ..two_threads()
            },
            "the light samples (--light-samples) changed: the checkpoint has automatic, \
             this render asks for 4",
        ),
    ];
    for (options, expected) in cases {
        let resume = Resume {
            film: first.film.clone(),
            part: first.part.clone(),
        };
        let Err(error) = loaded.render_from(&options, Some(resume), &JobHooks::default()) else {
            panic!("resumed with {options:?}");
        };
        assert!(error.to_string().contains(expected), "{error}");
    }
    // A checkpoint of an older version records no sampling options: with
    // the same options it resumes (they are not in the fingerprint), with
    // another sampler it is refused as before, in general words.
    let old = Resume {
        film: first.film.clone(),
        part: PartInfo {
            sampling: Vec::new(),
            ..first.part.clone()
        },
    };
    let (film, part) = crate::image_io::film_from_bytes(
        &crate::image_io::film_bytes(&old.film, &old.part).unwrap(),
        "old.exr",
    )
    .unwrap();
    assert!(part.sampling.is_empty());
    let resumed = loaded
        .render_from(
            &two_threads(),
            Some(Resume { film, part }),
            &JobHooks::default(),
        )
        .unwrap();
    assert_eq!(resumed.film, first.film, "nothing was left to render");
    let Err(error) = loaded.render_from(
        &RenderOptions {
            sampler: SamplerKind::Sobol,
            ..two_threads()
        },
        Some(old),
        &JobHooks::default(),
    ) else {
        panic!("an old checkpoint resumed with another sampler");
    };
    assert!(
        error
            .to_string()
            .contains("the sampling options changed since the checkpoint was written"),
        "{error}"
    );
}

#[test]
fn the_memory_guard_counts_the_film_of_the_crop_not_of_the_frame() {
    // A 4096² frame's film takes about 0.8 GB; a 16×16 crop's (with the
    // Gaussian's margin) a few hundred kB.
    let huge = |crop: Option<Region>| RenderOptions {
        size: Some((4096, 4096)),
        samples: Some(1),
        crop,
        filter: Some(FilterKind::Gaussian),
        max_memory: Some(64 << 20),
        mode: Some(Mode::Uniform),
        ..two_threads()
    };
    let crop = Region {
        x0: 2000,
        x1: 2016,
        y0: 1000,
        y1: 1016,
    };
    let loaded = parse(&text(BALL), &ParseOptions::default()).unwrap();
    let out = loaded
        .render(&huge(Some(crop)), &JobHooks::default())
        .unwrap();
    assert_eq!(out.film.area, crop);
    let loaded = parse(&text(BALL), &ParseOptions::default()).unwrap();
    let Err(error) = loaded.render(&huge(None), &JobHooks::default()) else {
        panic!("a 4096x4096 film must not fit in 64 MiB");
    };
    assert!(error.to_string().contains("--max-memory"), "{error}");
}

#[test]
fn a_scene_file_is_read_once_and_its_digest_is_of_what_was_read() {
    let dir = std::env::temp_dir().join(format!("stochray-job-once-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ball.ray");
    std::fs::write(&path, BALL).unwrap();
    let loaded = parse(&SceneSource::Path(path.clone()), &ParseOptions::default()).unwrap();
    // Gone before the first render, which fingerprints it: the digest was
    // taken as the parser read it.
    std::fs::remove_file(&path).unwrap();
    let out = loaded.render(&two_threads(), &JobHooks::default()).unwrap();
    let hash = blake3::hash(BALL.as_bytes());
    let want = u64::from_le_bytes(hash.as_bytes()[..8].try_into().unwrap());
    let (name, digest) = &out.part.inputs[0];
    assert!(name.starts_with("the scene file"), "{name}");
    assert_eq!(*digest, want);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_degenerate_texture_mapping_is_refused_by_the_builder_with_its_place() {
    // The u axis along the up vector: no frame can be made of them. The
    // parser takes the axes as data; the builder, which resolves the
    // mapping, refuses them at the texture.
    let source = text(
        "screen 8 8\nsurface s diffuse 1 1 1\n\
         sphere s 1 0 0 0 texture stripe s 0.1 0.5 map spherical 0 0 0 0 0 1 0 0 2\n",
    );
    let loaded = parse(&source, &ParseOptions::default()).expect("the description is plain data");
    let Err(error) = loaded.scene(&RenderOptions::default()) else {
        panic!("degenerate axes must be refused");
    };
    assert_eq!(
        error.to_string(),
        "ball.ray:3:18: degenerate mapping: the u axis is zero or parallel to the up vector"
    );
}

#[test]
fn contrast_renders_with_the_jobs_filter_and_shows_snapshots() {
    let loaded = load(&text(BALL), &[]).unwrap();
    let options = |mode| RenderOptions {
        mode: Some(mode),
        filter: Some(FilterKind::Gaussian),
        ..two_threads()
    };
    // A negative threshold refines every lit neighbourhood: every pixel gets
    // all its samples, and the film is the uniform render's, bit for bit.
    let shown = AtomicBool::new(false);
    let snapshot = |_: &Film| shown.store(true, Ordering::Relaxed);
    let hooks = JobHooks {
        snapshot: Some((&snapshot, std::time::Duration::ZERO)),
        ..JobHooks::default()
    };
    let contrast = loaded
        .render(
            &options(Mode::Contrast {
                threshold: Some([-1.0; 3]),
            }),
            &hooks,
        )
        .unwrap();
    let uniform = loaded
        .render(&options(Mode::Uniform), &JobHooks::default())
        .unwrap();
    assert!(!contrast.film.weights.is_empty());
    assert!(contrast.film == uniform.film);
    assert!(
        shown.load(Ordering::Relaxed),
        "no snapshot of a contrast render"
    );
    // A high threshold refines little: the filter still blurs the image
    // (a box and a Gaussian film of it differ).
    let coarse = |filter| RenderOptions {
        filter: Some(filter),
        mode: Some(Mode::Contrast {
            threshold: Some([0.5; 3]),
        }),
        ..two_threads()
    };
    let boxed = loaded
        .render(&coarse(FilterKind::Box), &JobHooks::default())
        .unwrap();
    let gauss = loaded
        .render(&coarse(FilterKind::Gaussian), &JobHooks::default())
        .unwrap();
    assert_ne!(boxed.image.pixels, gauss.image.pixels);
}

fn with_aovs(o: RenderOptions) -> RenderOptions {
    RenderOptions {
        aovs: vec![Aov::Albedo, Aov::Normal, Aov::Depth],
        filter: Some(FilterKind::Mitchell),
        ..o
    }
}

#[test]
fn aovs_of_merged_parts_equal_the_single_render_bit_for_bit() {
    let loaded = load(&text(BALL), &[]).unwrap();
    let whole = loaded
        .render(&with_aovs(two_threads()), &JobHooks::default())
        .unwrap();
    assert!(whole.film.has_aovs());
    let mut parts = Vec::new();
    for (crop, range) in [
        ((0, 13, 0, 20), (0, 4)),
        ((13, 24, 0, 9), (0, 4)),
        ((13, 24, 9, 20), (0, 1)),
        ((13, 24, 9, 20), (1, 4)),
    ] {
        let (x0, x1, y0, y1) = crop;
        let options = RenderOptions {
            crop: Some(Region { x0, x1, y0, y1 }),
            samples_from: Some(range.0),
            samples_to: Some(range.1),
            ..with_aovs(two_threads())
        };
        let out = loaded.render(&options, &JobHooks::default()).unwrap();
        // Each part travels as a film file and is read back.
        let bytes = crate::image_io::film_bytes(&out.film, &out.part).unwrap();
        let (film, part) = crate::image_io::film_from_bytes(&bytes, "part").unwrap();
        assert!(film == out.film, "a film file keeps the AOV sums exactly");
        parts.push((film, part, format!("part {x0} {y0}")));
    }
    let (merged, _) = crate::image_io::merge_films(&parts).unwrap();
    assert!(merged.aovs == whole.film.aovs);
    assert!(merged == whole.film);
    // And the images the job returns are those of the film.
    let albedo = whole.aovs.as_ref().unwrap().get(Aov::Albedo).unwrap();
    assert_eq!(
        albedo.pixels,
        merged.aov_image(0, &merged.area).unwrap().pixels
    );
}

#[test]
fn a_resumed_render_keeps_its_aovs() {
    let loaded = load(&text(BALL), &[]).unwrap();
    let one_thread = with_aovs(RenderOptions {
        threads: 1,
        mode: Some(Mode::Uniform),
        ..RenderOptions::default()
    });
    let whole = loaded.render(&one_thread, &JobHooks::default()).unwrap();
    // Cancelled after the first tile.
    let cancel = AtomicBool::new(false);
    let stop = |_: &Progress| cancel.store(true, Ordering::Relaxed);
    let hooks = JobHooks {
        progress: Some(&stop),
        cancel: Some(&cancel),
        ..JobHooks::default()
    };
    let partial = loaded.render(&one_thread, &hooks).unwrap();
    assert!(!partial.complete);
    assert!(partial.film.aovs != whole.film.aovs);
    let bytes = crate::image_io::film_bytes(&partial.film, &partial.part).unwrap();
    let (film, part) = crate::image_io::film_from_bytes(&bytes, "checkpoint").unwrap();
    let resumed = loaded
        .render_from(
            &one_thread,
            Some(Resume { film, part }),
            &JobHooks::default(),
        )
        .unwrap();
    assert!(resumed.complete);
    assert!(resumed.film == whole.film);
    // A checkpoint without AOVs does not resume a render that keeps them.
    let plain = RenderOptions {
        aovs: Vec::new(),
        ..one_thread.clone()
    };
    let without = loaded.render(&plain, &hooks).unwrap();
    let resume = Resume {
        film: without.film,
        part: without.part,
    };
    assert!(loaded
        .render_from(&one_thread, Some(resume), &JobHooks::default())
        .is_err());
}

#[test]
fn a_film_file_has_aov_layers_a_reader_sees() {
    use exr::prelude::*;
    let loaded = load(&text(BALL), &[]).unwrap();
    let out = loaded
        .render(&with_aovs(two_threads()), &JobHooks::default())
        .unwrap();
    let bytes = crate::image_io::film_bytes(&out.film, &out.part).unwrap();
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .unwrap();
    let layer = |name: &str| -> Vec<f32> {
        let channel = image
            .layer_data
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .unwrap_or_else(|| panic!("no channel {name}"));
        match &channel.sample_data {
            FlatSamples::F32(v) => v.clone(),
            _ => panic!("{name} is not f32"),
        }
    };
    let aovs = out.aovs.as_ref().unwrap();
    for aov in Aov::ALL {
        let image = aovs.get(aov).unwrap();
        for (c, name) in aov.channel_names().iter().enumerate() {
            let want: Vec<f32> = image.pixels.iter().map(|p| [p.x, p.y, p.z][c]).collect();
            assert_eq!(layer(name), want, "{name}");
        }
    }
    // The floor's normal is +z: the bottom row's normal.Z is 1.
    let z = layer("normal.Z");
    assert!((z[z.len() - 1] - 1.0).abs() < 1e-5, "{}", z[z.len() - 1]);
}

#[test]
fn the_memory_guard_counts_objects_inside_aggregates_and_runs_of_triangles() {
    // 20 000 objects at 1 KiB each (triangles 192 bytes) need 3.7-20 MiB, more than 3 MiB
    // allow, whether they stand at the top, inside a list (one top-level
    // object), inside a grid inside an instanced named list, or form one run
    // of triangles.
    let spheres: String = (0..20_000)
        .map(|i| format!("sphere 0.01 {} 0 0\n", i as f32 * 0.001))
        .collect();
    let triangles: String = (0..20_000)
        .map(|i| format!("triangle {i} 0 0 {i} 1 0 {i} 0 1\n"))
        .collect();
    let view = "screen 8 8\neyep 0 -5 0\nlookp 0 0 0\nlight 1 point 0 -5 5\n";
    let small = RenderOptions {
        max_memory: Some(3 << 20),
        mode: Some(Mode::Uniform),
        ..two_threads()
    };
    for (what, body) in [
        ("at the top", spheres.clone()),
        ("in a list", format!("list\n{spheres}end\n")),
        (
            "in an instanced grid",
            format!(
                "name g list grid 4 4 4 {spheres}end end\nobject g\nobject g translate 1 0 0\n"
            ),
        ),
        ("as triangles", triangles),
    ] {
        let loaded = parse(&text(&format!("{view}{body}")), &ParseOptions::default()).unwrap();
        let Err(error) = loaded.render(&small, &JobHooks::default()) else {
            panic!("20 000 objects {what} fit in 3 MiB");
        };
        assert!(
            error.to_string().contains("--max-memory"),
            "{what}: {error}"
        );
    }
    // The same scene with a few objects fits.
    let loaded = parse(
        &text(&format!("{view}list\nsphere 1 0 0 0\nend\n")),
        &ParseOptions::default(),
    )
    .unwrap();
    loaded.render(&small, &JobHooks::default()).unwrap();
}

#[test]
fn a_film_no_image_may_have_is_refused_not_overflowed() {
    // 2^62 pixels at about 200 bytes each is beyond u64: the need saturates
    // (it overflowed: a panic where overflow is checked, a need of 0 bytes
    // where it wraps).
    let loaded = parse(&text(BALL), &ParseOptions::default()).unwrap();
    for size in [(1 << 31, 1 << 31), (u32::MAX, u32::MAX)] {
        let options = RenderOptions {
            size: Some(size),
            ..two_threads()
        };
        let Err(error) = loaded.render(&options, &JobHooks::default()) else {
            panic!("{size:?} rendered");
        };
        assert!(
            error.to_string().contains("--max-memory"),
            "{size:?}: {error}"
        );
    }
}

#[test]
fn nojitter_takes_rayshade_lookups_unless_a_texture_filter_is_asked_for() {
    // Under `nojitter` stochray traces Rayshade's very rays, so by default it
    // looks textures up as Rayshade does; jittered samples keep the footprint.
    let floor = |sampling: &str| {
        format!(
            "screen 8 8\n{sampling}\nsurface red diffuse 0.8 0.2 0.2\n\
             plane 0 0 0 0 0 1 texture checker red\n"
        )
    };
    let filter_of = |source: &str, options: &RenderOptions| {
        let loaded = load(&text(source), &[]).unwrap();
        loaded.settings(options).unwrap().image.texture_filter
    };
    let default = RenderOptions::default();
    let nojitter = floor("samples 2 nojitter");
    let jitter = floor("samples 2 jitter");
    assert_eq!(filter_of(&nojitter, &default), TextureFilter::Bilinear);
    assert_eq!(filter_of(&jitter, &default), TextureFilter::Trilinear);
    // Rayshade's -j toggles the scene's jitter, and the default with it.
    let toggled = RenderOptions {
        toggle_jitter: true,
        ..RenderOptions::default()
    };
    assert_eq!(filter_of(&jitter, &toggled), TextureFilter::Bilinear);
    let asked = RenderOptions {
        texture_filter: Some(TextureFilter::Ewa),
        ..RenderOptions::default()
    };
    assert_eq!(filter_of(&nojitter, &asked), TextureFilter::Ewa);
}

/// Films of two sizes: refused as parts of another render. The union of
/// their areas fell outside the first film's frame, a panic (an assertion
/// in debug builds, the Python package's) before the sizes were compared.
#[test]
fn films_of_other_sizes_are_refused_not_merged() {
    let small = load(&text(BALL), &[]).unwrap();
    let options = RenderOptions {
        threads: 1,
        ..RenderOptions::default()
    };
    let a = small.render(&options, &JobHooks::default()).unwrap();
    let larger = RenderOptions {
        size: Some((a.film.width * 2, a.film.height * 2)),
        ..options
    };
    let b = small.render(&larger, &JobHooks::default()).unwrap();
    let parts = vec![
        (a.film, a.part, "small".to_string()),
        (b.film, b.part, "large".to_string()),
    ];
    let error = crate::image_io::merge_films(&parts)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("large is a part of another render than small: its image is"),
        "{error}"
    );
}
