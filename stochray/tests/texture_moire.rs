//! Moiré at 1 spp (issue 4): a checkerboard floor running to the horizon,
//! rendered with one unjittered sample per pixel (the worst case: aliasing
//! stays structured instead of turning into noise), against a 16×16 jittered
//! reference with point-sampled textures, which converges to the true
//! box-filtered image. Moiré is error at low spatial frequencies, so the test
//! measures the energy of the difference in the lowest eighth of the spectrum
//! with a direct DFT. Both the procedural `checker` and an image texture of a
//! checkerboard are tested, and point sampling must fail the same threshold.

mod common;

use common::*;
use stochray::image_io::{write_image, RgbImage};
use stochray::math::{Color, Vec3};
use stochray::scene::description::*;
use stochray::shading::Surface;

const WIDTH: u32 = 96;
const HEIGHT: u32 = 48;

fn surface(desc: &mut SceneDescription, grey: f32) -> SurfaceId {
    desc.add_surface(NamedSurface {
        name: None,
        surface: Surface {
            ambient: Color::splat(grey),
            diffuse: Color::ZERO,
            ..Surface::default()
        },
        location: here(),
    })
}

/// A floor at z = −0.5 under a camera 1 unit above it, looking 3° down, so
/// the horizon crosses the upper part of the image. Lit by ambient light only,
/// so each pixel is the mean of the two surfaces' ambient colours by coverage.
/// (Mid-cell in z: on the checker's cell boundary z = 0 the board would mix
/// in Rayshade's roundoff of the hit point, which this test is not about.)
fn floor_scene(texture: TextureKind, light: SurfaceId) -> SceneDescription {
    let mut desc = SceneDescription::default();
    let mut floor = object(
        ShapeDesc::Plane {
            point: Vec3::new(0.0, 0.0, -0.5),
            normal: Vec3::Z,
        },
        light,
    );
    floor.textures.push(TextureDesc {
        kind: texture,
        location: here(),
    });
    desc.objects.push(floor);
    desc.camera = CameraDesc {
        eye: Vec3::new(0.3, 0.0, 0.5),
        look: Vec3::new(0.3, 20.0, -0.5),
        up: Vec3::Z,
        hfov: 60.0,
        ..CameraDesc::default()
    };
    desc.render.width = WIDTH;
    desc.render.height = HEIGHT;
    desc.render.max_depth = 0;
    desc
}

fn scene_pair(image_file: Option<&std::path::Path>) -> SceneDescription {
    let mut desc = SceneDescription::default();
    let dark = surface(&mut desc, 0.1);
    let light = surface(&mut desc, 0.9);
    let kind = match image_file {
        None => TextureKind::Checker { surface: dark },
        Some(file) => TextureKind::Image(ImageTextureDesc {
            file: file.to_path_buf(),
            component: None,
            range: (0.0, 1.0),
            smooth: true,
            textsurf: None,
            tile: (0.0, 0.0),
            // Unit squares of the floor: one image (2×2 cells) per 2 units.
            mapping: Mapping::Planar {
                origin: Vec3::ZERO,
                v_axis: Vec3::new(0.0, 2.0, 0.0),
                u_axis: Vec3::new(2.0, 0.0, 0.0),
            },
            mode: TextureMode::Replace,
        }),
    };
    let mut scene = floor_scene(kind, light);
    scene.surfaces = desc.surfaces;
    scene
}

fn render_with(
    desc: &SceneDescription,
    filter: TextureFilter,
    samples: u32,
    jitter: bool,
) -> Vec<f32> {
    let mut desc = desc.clone();
    desc.image.texture_filter = filter;
    desc.render.samples = samples;
    desc.render.jitter = jitter;
    // Pixel p covers screen positions p ± ½ and an unjittered single sample
    // sits at its corner (Rayshade's rules). The thresholds below were measured
    // with pixel p covering p .. p + 1 and single samples at its centre: the same
    // grid is a screen one pixel larger (two for corner samples) with pixels of
    // the same size, its first rows and columns dropped.
    let extra = if samples == 1 && !jitter { 2 } else { 1 };
    on_shifted_screen(desc, extra)
}

/// The image of a screen `extra` pixels wider and taller than `desc`'s, with
/// pixels of the same size, less its first `extra` rows and columns.
fn on_shifted_screen(mut desc: SceneDescription, extra: u32) -> Vec<f32> {
    let (w, h) = (desc.render.width, desc.render.height);
    let hfov = desc.camera.hfov;
    let vfov = desc.camera.vfov.unwrap_or(hfov * h as f32 / w as f32);
    let widen = |fov: f32, n: u32| {
        2.0 * ((0.5 * fov).to_radians().tan() * (n + extra) as f32 / n as f32)
            .atan()
            .to_degrees()
    };
    desc.camera.hfov = widen(hfov, w);
    desc.camera.vfov = Some(widen(vfov, h));
    desc.render.width = w + extra;
    desc.render.height = h + extra;
    let image = render_desc(&desc, 0);
    (extra..h + extra)
        .flat_map(|y| (extra..w + extra).map(move |x| (x, y)))
        .map(|(x, y)| image.pixels[(y * (w + extra) + x) as usize].average())
        .collect()
}

/// Mean squared magnitude of the difference's DFT over frequencies with
/// |kx| ≤ W/16 and |ky| ≤ H/16 (the lowest eighth of each axis' band, DC
/// included), normalised by Parseval so that it is the part of the mean
/// squared error carried by those frequencies.
fn low_frequency_energy(a: &[f32], b: &[f32]) -> f64 {
    let (w, h) = (WIDTH as usize, HEIGHT as usize);
    let difference: Vec<f64> = a.iter().zip(b).map(|(x, y)| f64::from(x - y)).collect();
    let (kx_max, ky_max) = (w as i64 / 16, h as i64 / 16);
    let mut energy = 0.0;
    for ky in -ky_max..=ky_max {
        for kx in -kx_max..=kx_max {
            let (mut re, mut im) = (0.0f64, 0.0f64);
            for y in 0..h {
                for x in 0..w {
                    let phase = -std::f64::consts::TAU
                        * (kx as f64 * x as f64 / w as f64 + ky as f64 * y as f64 / h as f64);
                    let d = difference[y * w + x];
                    re += d * phase.cos();
                    im += d * phase.sin();
                }
            }
            energy += re * re + im * im;
        }
    }
    let n = (w * h) as f64;
    energy / (n * n)
}

/// The low-frequency error allowed: an RMS of 0.025 in those frequencies, 3%
/// of the board's contrast of 0.8 — a few times the smallest luminance
/// contrast the eye detects in low-frequency gratings (≈ 1%). Measured (this
/// scene, 96×48): EWA 1.9e-4 (checker) and 4.4e-4 (image), trilinear
/// 2.0e-4 and 5.2e-4, point sampling 2.7e-3 and 6.7e-3: point sampling is
/// 4× and 10× over the threshold. Part of the filtered images' residual is
/// the difference between the footprint's box and the pixel's true one.
const THRESHOLD: f64 = 0.025 * 0.025;

fn check(desc: &SceneDescription, what: &str) {
    let reference = render_with(desc, TextureFilter::Nearest, 16, true);
    let ewa = low_frequency_energy(&render_with(desc, TextureFilter::Ewa, 1, false), &reference);
    let trilinear = low_frequency_energy(
        &render_with(desc, TextureFilter::Trilinear, 1, false),
        &reference,
    );
    let point = low_frequency_energy(
        &render_with(desc, TextureFilter::Nearest, 1, false),
        &reference,
    );
    eprintln!("{what}: low-frequency error energy ewa {ewa:.2e} trilinear {trilinear:.2e} point {point:.2e}");
    assert!(ewa < THRESHOLD, "{what}: EWA moiré energy {ewa:e}");
    assert!(
        point > 4.0 * THRESHOLD,
        "{what}: point sampling {point:e} should fail widely"
    );
    // The anisotropic filter is no worse than the isotropic one.
    assert!(
        ewa <= trilinear * 1.02,
        "{what}: EWA {ewa:e} vs trilinear {trilinear:e}"
    );
}

#[test]
fn a_procedural_checker_floor_has_no_moire_at_one_sample() {
    check(&scene_pair(None), "checker");
}

#[test]
fn an_image_checker_floor_has_no_moire_at_one_sample() {
    let dir = std::env::temp_dir().join(format!("stochray-moire-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("checker.png");
    // 2×2 cells of 16 texels each, dark and light as the procedural board.
    let mut image = RgbImage::new(32, 32, Color::splat(0.9));
    for y in 0..32 {
        for x in 0..32 {
            if (x / 16 + y / 16) % 2 == 1 {
                *image.pixel_mut(x, y) = Color::splat(0.1);
            }
        }
    }
    write_image(&file, &image, 1.0).unwrap();
    check(&scene_pair(Some(&file)), "image");
    let _ = std::fs::remove_dir_all(&dir);
}
