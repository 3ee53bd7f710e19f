//! A scene built in code (the example `scene_in_code`) renders through the
//! job as the same scene written in Rayshade's language does, and looks as
//! its lighting says it must.

use stochray::job::{load, JobHooks, LoadedScene, RenderOptions, SceneSource};

#[path = "../examples/scene_in_code.rs"]
#[allow(dead_code)]
mod example;

/// The example's scene, written as `.ray` text by hand.
const SCENE_TEXT: &str = "\
screen 96 72
eyep 0 -8 2
lookp 0 0 0.8
fov 40
background 0.1 0.1 0.2
surface red ambient 0.1 0.02 0.02 diffuse 0.8 0.1 0.1 specular 0.4 0.4 0.4 specpow 30
surface floor ambient 0.1 0.1 0.1 diffuse 0.7 0.7 0.7
light 1 point 2 -8 6
sphere red 1 0 0 1
plane floor 0 0 0 0 0 1
";

#[test]
fn a_scene_built_in_code_renders_as_its_ray_text() {
    let options = RenderOptions::default();
    let hooks = JobHooks::default();
    let in_code = LoadedScene::from_description(example::scene())
        .unwrap()
        .render(&options, &hooks)
        .unwrap();
    let source = SceneSource::Text {
        name: "sphere.ray".into(),
        text: SCENE_TEXT.into(),
    };
    let as_text = load(&source, &[])
        .unwrap()
        .render(&options, &hooks)
        .unwrap();
    assert_eq!(
        (in_code.image.width, in_code.image.height),
        (as_text.image.width, as_text.image.height)
    );
    assert!(
        in_code.image.pixels == as_text.image.pixels,
        "the two front ends made different images"
    );
    // Nothing a sample depends on differs, so neither does the fingerprint.
    assert_eq!(in_code.part.scene_hash, as_text.part.scene_hash);

    // The eye's ray through the centre meets the sphere on its lit side; the
    // top left corner looks above the horizon at the background.
    let image = &in_code.image;
    let pixel = |x: u32, y: u32| image.pixels[(y * image.width + x) as usize];
    let (centre, corner) = (pixel(48, 36), pixel(0, 0));
    assert!((corner.x - 0.1).abs() < 1e-6 && (corner.z - 0.2).abs() < 1e-6);
    assert!(centre.x > corner.x + 0.3, "centre {centre:?}");
    assert!(centre.x > 2.0 * centre.y, "the sphere is red: {centre:?}");
}
