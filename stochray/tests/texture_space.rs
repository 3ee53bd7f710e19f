//! Where textures are evaluated, end to end: animated texture transforms are
//! taken at each ray's time in the order Rayshade composes them, and a
//! picture on an unevenly scaled instance is filtered as the same picture
//! written in world units.

use std::path::Path;

use stochray::image_io::RgbImage;
use stochray::render::{render, RenderConfig};
use stochray::scene::build_frame;

fn render_source(source: &str, folder: &Path) -> RgbImage {
    let desc = stochray::lang::parse_str(source, "texture_space.ray", folder).unwrap();
    let (scene, _) = build_frame(&desc, desc.animation.first()).unwrap();
    render(&scene, &RenderConfig::default(), &|_| {})
        .unwrap()
        .image
}

/// The mean and the largest difference of the red channels.
fn red_differences(a: &RgbImage, b: &RgbImage) -> (f32, f32) {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let diffs: Vec<f32> = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(p, q)| (p.x - q.x).abs())
        .collect();
    let mean = diffs.iter().sum::<f32>() / diffs.len() as f32;
    (mean, diffs.iter().cloned().fold(0.0, f32::max))
}

/// A self-lit red and black checker on the plane z = −0.5 (mid-cell in z),
/// seen from above; `settings` before, the texture's `transforms` after it.
fn checker_floor(settings: &str, transforms: &str) -> String {
    format!(
        "screen 48 48\nsamples 4\n{settings}\n\
         eyep 0 0 10\nlookp 0 0 0\nup 0 1 0\nfov 40\n\
         surface red ambient 1 0 0 diffuse 0 0 0\n\
         surface black ambient 0 0 0 diffuse 0 0 0\n\
         plane black 0 0 -0.5 0 0 1 texture checker red {transforms}\n"
    )
}

#[test]
fn an_animated_texture_chain_composes_last_statement_first() {
    // Rayshade 4.0.6 renders `scale 2 1 1 rotate 0 0 1 30 translate
    // (time*0.7) 0 0` at time 1 byte for byte as the constant `translate 0.7
    // 0 0 scale 2 1 1 rotate 0 0 1 30`: the constant run keeps its order, the
    // chain of run and animated statement is composed last first.
    let animated = render_source(
        &checker_floor(
            "starttime 1",
            "scale 2 1 1 rotate 0 0 1 30 translate (time*0.7) 0 0",
        ),
        Path::new(""),
    );
    let rayshade_order = render_source(
        &checker_floor("", "translate 0.7 0 0 scale 2 1 1 rotate 0 0 1 30"),
        Path::new(""),
    );
    let file_order = render_source(
        &checker_floor("", "scale 2 1 1 rotate 0 0 1 30 translate 0.7 0 0"),
        Path::new(""),
    );
    let (mean, _) = red_differences(&animated, &rayshade_order);
    assert!(mean < 1e-3, "Rayshade's order: mean difference {mean}");
    let (mean, _) = red_differences(&animated, &file_order);
    assert!(mean > 0.05, "the file's order should differ: {mean}");
}

#[test]
fn a_texture_moving_while_the_shutter_is_open_blurs() {
    // The board moves two cells along x while the shutter is open: every
    // point of the floor is red half the time.
    let image = render_source(
        &checker_floor("shutter 1\nsamples 8", "translate (2*time) 0 0"),
        Path::new(""),
    );
    let reds: Vec<f32> = image.pixels.iter().map(|p| p.x).collect();
    let mean = reds.iter().sum::<f32>() / reds.len() as f32;
    assert!((mean - 0.5).abs() < 0.02, "mean red {mean}");
    let worst = reds.iter().map(|r| (r - 0.5).abs()).fold(0.0, f32::max);
    assert!(worst < 0.25, "a pixel {worst} from half red");
    // With the shutter closed it is the sharp board.
    let still = render_source(&checker_floor("", "translate (2*time) 0 0"), Path::new(""));
    let sharp = still
        .pixels
        .iter()
        .filter(|p| p.x < 0.05 || p.x > 0.95)
        .count();
    assert!(sharp > still.pixels.len() / 2, "{sharp} sharp pixels");
}

/// A 256 × 256 picture in Rayshade's plain format (a "W H" line, then RGB
/// bytes): white and black cells 8 texels wide and 12 high, coarse enough to
/// stay visible under the footprint of one sample per pixel below.
fn write_cells(path: &Path) {
    let size = 256;
    let mut bytes = format!("{size} {size}\n").into_bytes();
    for y in 0..size {
        for x in 0..size {
            let value = if (x / 8 + y / 12) % 2 == 0 { 255 } else { 0 };
            bytes.extend([value; 3]);
        }
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn a_picture_on_a_scaled_instance_is_filtered_as_in_world_units() {
    // The tutorial's IMAGE.RAY places a unit box, textured in its own space,
    // by `scale 600 550 1`. Filtered by the footprint carried through that
    // uneven scale, it is the picture on a 600 × 550 box in the world.
    let folder = std::env::temp_dir().join(format!("stochray-texspace-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    write_cells(&folder.join("cells.img"));
    let view = "screen 64 64\nsamples 1\neyep 300 275 800\nlookp 300 275 0\nup 0 1 0\nfov 45\n\
                surface white ambient 1 1 1 diffuse 0 0 0\n";
    let world = format!(
        "{view}box white 0 0 -1 600 550 0 \
         texture image cells.img map planar scale 600 550 1\n"
    );
    let instance = format!(
        "{view}name photo box white 0 0 -1 1 1 0 texture image cells.img map planar\n\
         object photo scale 600 550 1\n"
    );
    let world = render_source(&world, &folder);
    let instance = render_source(&instance, &folder);
    let _ = std::fs::remove_dir_all(&folder);
    // The cells show (the test could fail): the world picture has contrast.
    let reds: Vec<f32> = world.pixels.iter().map(|p| p.x).collect();
    let mean = reds.iter().sum::<f32>() / reds.len() as f32;
    let spread = (reds.iter().map(|r| (r - mean).powi(2)).sum::<f32>() / reds.len() as f32).sqrt();
    assert!(spread > 0.2, "the world picture's spread {spread}");
    let (mean, worst) = red_differences(&world, &instance);
    assert!(mean < 2e-3 && worst < 0.05, "mean {mean}, worst {worst}");
}
