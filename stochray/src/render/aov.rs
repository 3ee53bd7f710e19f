//! Arbitrary output variables (AOVs) beside the colour: per pixel, the first
//! hit's albedo, shading normal and distance for each of the pixel's samples
//! (the same camera rays as the colour's, so the same positions, lens points
//! and times). They guide the denoiser and help compositing.
//!
//! They are channels of the film ([`Film::aovs`]): every sample adds them
//! with the weight it adds its colour with (the box's 1, or the pixel
//! filter's), in the same fixed point, so they crop, merge and resume
//! exactly as the colour does, in every mode.

use super::film::{AovSample, AOV_CHANNELS};
use crate::image_io::RgbImage;
use crate::math::Color;
use crate::render::{Film, Region};
use crate::scene::Scene;
use crate::shading::FirstHit;

/// The per-pixel variables there are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Aov {
    /// The first hit's albedo in [0, 1] (the background's colour on a miss).
    Albedo,
    /// The first hit's world-space shading normal, facing the camera, in [−1, 1]
    /// (0 on a miss).
    Normal,
    /// The distance from the camera to the first hit (R = G = B; 0 on a miss).
    Depth,
}

impl Aov {
    pub const ALL: [Aov; 3] = [Aov::Albedo, Aov::Normal, Aov::Depth];

    pub fn name(self) -> &'static str {
        match self {
            Aov::Albedo => "albedo",
            Aov::Normal => "normal",
            Aov::Depth => "depth",
        }
    }

    pub fn from_name(name: &str) -> Option<Aov> {
        Aov::ALL.into_iter().find(|a| a.name() == name)
    }

    /// Its channels' names in an EXR file or a viewer (`albedo.R`, ...),
    /// one per component it has (the depth has one).
    pub fn channel_names(self) -> &'static [&'static str] {
        match self {
            Aov::Albedo => &["albedo.R", "albedo.G", "albedo.B"],
            Aov::Normal => &["normal.X", "normal.Y", "normal.Z"],
            Aov::Depth => &["depth.Z"],
        }
    }

    /// Its place among the film's AOV values ([`Film::aov_value`]).
    pub fn channel(self) -> usize {
        match self {
            Aov::Albedo => 0,
            Aov::Normal => 1,
            Aov::Depth => 2,
        }
    }
}

/// The AOV images of a render's region, one per [`Aov`] asked for, in that order.
pub struct AovImages {
    pub images: Vec<(Aov, RgbImage)>,
}

impl AovImages {
    pub fn get(&self, aov: Aov) -> Option<&RgbImage> {
        self.images.iter().find(|(a, _)| *a == aov).map(|(_, i)| i)
    }

    /// The images of `aovs` over `region` of `film`, or `None` if the film
    /// keeps no AOVs or none are asked for.
    pub fn from_film(film: &Film, aovs: &[Aov], region: &Region) -> Option<AovImages> {
        if aovs.is_empty() {
            return None;
        }
        let images = aovs
            .iter()
            .map(|&aov| Some((aov, film.aov_image(aov.channel(), region)?)))
            .collect::<Option<Vec<_>>>()?;
        Some(AovImages { images })
    }
}

/// One camera ray's AOVs from what its guides saw: the albedo, normal,
/// distance and 1, or on a miss the background (clamped to [0, 1]) as albedo
/// and zeros.
#[inline]
pub(super) fn sample(scene: &Scene, guides: Option<FirstHit>) -> AovSample {
    let mut out = [0.0; AOV_CHANNELS];
    match guides {
        Some(hit) => {
            out[..3].copy_from_slice(&[hit.albedo.x, hit.albedo.y, hit.albedo.z]);
            out[3..6].copy_from_slice(&[hit.normal.x, hit.normal.y, hit.normal.z]);
            out[6] = hit.distance;
            out[7] = 1.0;
        }
        None => {
            let b = scene.settings.background.max(Color::ZERO).min(Color::ONE);
            out[..3].copy_from_slice(&[b.x, b.y, b.z]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{render, FilterKind, PixelFilter, RenderConfig};

    fn scene(text: &str) -> Scene {
        let desc = crate::lang::parse_str(text, "aov.ray", std::path::Path::new("")).unwrap();
        crate::scene::build(&desc).unwrap().0
    }

    /// A red floor (diffuse 0.8 0.1 0.1) seen from above, with sky at the top.
    const FLOOR: &str = "screen 16 16\nsamples 2\neyep 0 -10 3\nlookp 0 0 0\nup 0 0 1\nfov 40\n\
        background 0.2 0.3 0.4\nlight 1 point 0 0 10\n\
        surface red diffuse 0.8 0.1 0.1\nplane red 0 0 0 0 0 1\n";

    fn aovs(scene: &Scene, config: &RenderConfig) -> AovImages {
        let config = RenderConfig {
            aovs: true,
            ..config.clone()
        };
        let film = render(scene, &config, &|_| {}).unwrap().film;
        AovImages::from_film(&film, &Aov::ALL, &film.area).unwrap()
    }

    #[test]
    fn a_diffuse_floor_has_its_colour_its_normal_and_its_distance() {
        let scene = scene(FLOOR);
        let config = RenderConfig {
            threads: 1,
            ..RenderConfig::default()
        };
        let out = aovs(&scene, &config);
        let (albedo, normal, depth) = (
            out.get(Aov::Albedo).unwrap(),
            out.get(Aov::Normal).unwrap(),
            out.get(Aov::Depth).unwrap(),
        );
        // The bottom row sees only floor: the diffuse colour, +z, and a distance
        // between the camera's height (3) and the distance to the look point.
        for x in 0..16 {
            let a = albedo.pixel(x, 15);
            assert!(
                (a.x - 0.8).abs() < 1e-6 && (a.y - 0.1).abs() < 1e-6,
                "{a:?}"
            );
            let nz = normal.pixel(x, 15).z;
            assert!((nz - 1.0).abs() < 1e-5, "{nz}");
            let d = depth.pixel(x, 15).x;
            assert!(d > 3.0 && d < 109f32.sqrt(), "{d}");
        }
        // The top row sees only sky: the background as albedo, no normal, no depth.
        let sky = albedo.pixel(8, 0);
        assert!((sky.y - 0.3).abs() < 1e-6 && normal.pixel(8, 0).z == 0.0);
        assert_eq!(depth.pixel(8, 0).x, 0.0);
    }

    #[test]
    fn a_wide_filter_keeps_a_flat_floor_flat_and_blends_the_horizon() {
        // Σ w·a / Σ w of a constant is the constant: the floor's rows stay
        // exactly its colour and normal; the horizon's row mixes sky and floor.
        let scene = scene(FLOOR);
        let config = RenderConfig {
            filter: PixelFilter::new(FilterKind::Gaussian, Some(3.0)).unwrap(),
            ..RenderConfig::default()
        };
        let out = aovs(&scene, &config);
        let albedo = out.get(Aov::Albedo).unwrap();
        let a = albedo.pixel(8, 15);
        assert!(
            (a.x - 0.8).abs() < 1e-5 && (a.z - 0.1).abs() < 1e-5,
            "{a:?}"
        );
        let column: Vec<f32> = (0..16).map(|y| albedo.pixel(8, y).x).collect();
        assert!(column.iter().any(|&r| r > 0.25 && r < 0.75), "{column:?}");
    }

    #[test]
    fn a_crop_has_the_same_values_as_the_whole_frame() {
        let scene = scene(FLOOR);
        let whole = aovs(&scene, &RenderConfig::default());
        let region = Region {
            x0: 3,
            x1: 11,
            y0: 5,
            y1: 16,
        };
        let config = RenderConfig {
            region: Some(region),
            ..RenderConfig::default()
        };
        let crop = aovs(&scene, &config);
        let (w, c) = (
            whole.get(Aov::Normal).unwrap(),
            crop.get(Aov::Normal).unwrap(),
        );
        for y in region.y0..region.y1 {
            for x in region.x0..region.x1 {
                assert_eq!(w.pixel(x, y), c.pixel(x - region.x0, y - region.y0));
            }
        }
    }

    /// The floor as a mirror reflecting half the light (specular 0.5, reflect
    /// 1, nothing diffuse) under a red ceiling at z = 6.
    const MIRROR: &str = "screen 16 16\nsamples 2\neyep 0 -10 3\nlookp 0 0 0\nup 0 0 1\nfov 40\n\
        background 0.2 0.3 0.4\nlight 1 point 0 0 5\n\
        surface mirror specular 0.5 0.5 0.5 reflect 1\n\
        surface red diffuse 0.8 0.1 0.1\nplane mirror 0 0 0 0 0 1\nplane red 0 0 6 0 0 -1\n";

    #[test]
    fn a_perfect_mirror_shows_the_albedo_and_normal_of_what_it_reflects() {
        let scene = scene(MIRROR);
        let out = aovs(&scene, &RenderConfig::default());
        let (albedo, normal, depth) = (
            out.get(Aov::Albedo).unwrap(),
            out.get(Aov::Normal).unwrap(),
            out.get(Aov::Depth).unwrap(),
        );
        // The bottom row sees the mirror: half the ceiling's red, the
        // ceiling's normal (facing the reflected ray: −z), and the distance
        // to the mirror (not to the ceiling).
        for x in 0..16 {
            let a = albedo.pixel(x, 15);
            assert!(
                (a.x - 0.4).abs() < 1e-6 && (a.y - 0.05).abs() < 1e-6,
                "{a:?}"
            );
            let nz = normal.pixel(x, 15).z;
            assert!((nz + 1.0).abs() < 1e-5, "{nz}");
            let d = depth.pixel(x, 15).x;
            assert!(d > 3.0 && d < 109f32.sqrt(), "{d}");
        }
    }

    #[test]
    fn a_clear_pane_shows_what_is_behind_it_and_a_frosted_one_itself() {
        // A transparent plane at z = 1 (transmitting 0.7, index 1) above the red floor.
        let pane = |frost: &str| {
            scene(&format!(
                "{FLOOR}surface glass transp 0.7 body 1 1 1 index 1 {frost}\n\
                 plane glass 0 0 1 0 0 1\n"
            ))
        };
        let clear = aovs(&pane(""), &RenderConfig::default());
        let a = clear.get(Aov::Albedo).unwrap().pixel(8, 15);
        assert!(
            (a.x - 0.56).abs() < 1e-6 && (a.z - 0.07).abs() < 1e-6,
            "{a:?}"
        );
        assert!((clear.get(Aov::Normal).unwrap().pixel(8, 15).z - 1.0).abs() < 1e-5);
        // A frosted pane is not a perfect lobe: its own weight, white.
        let frosted = aovs(&pane("frosted 20"), &RenderConfig::default());
        let a = frosted.get(Aov::Albedo).unwrap().pixel(8, 15);
        assert!(
            (a.x - 0.7).abs() < 1e-6 && (a.z - 0.7).abs() < 1e-6,
            "{a:?}"
        );
    }

    #[test]
    fn rays_inside_a_mirror_sphere_stop_and_give_its_full_reflectance() {
        // Every ray reflects forever inside; the walk stops at maxdepth or its
        // ray budget and counts the rest with its weight (1 at every bounce).
        let scene = scene(
            "screen 4 4\nsamples 1\neyep 0 0 0\nlookp 0 1 0\nup 0 0 1\nmaxdepth 20\n\
             light 1 point 0 0 0\nsurface m specular 1 1 1 reflect 1\nsphere m 5 0 0 0\n",
        );
        let out = aovs(&scene, &RenderConfig::default());
        let a = out.get(Aov::Albedo).unwrap().pixel(1, 2);
        assert!((a.x - 1.0).abs() < 1e-6, "{a:?}");
        assert!((out.get(Aov::Depth).unwrap().pixel(1, 2).x - 5.0).abs() < 1e-3);
    }

    #[test]
    fn asking_for_aovs_leaves_the_colour_bit_for_bit() {
        // Glossy and mirror reflection, refraction and soft light: the guides
        // draw no sample numbers, so the colour film is the same.
        let text = format!(
            "{MIRROR}light 0.5 extended 1 3 -3 4\n\
             surface gl specular 0.9 0.9 0.9 reflect 0.8 glossy 30\n\
             surface glass transp 0.9 body 1 1 1 index 1.5 specular 0.1 0.1 0.1 reflect 1\n\
             sphere gl 1 -1 0 1\nsphere glass 1 1 0 1\n"
        );
        let scene = scene(&text);
        let plain = render(&scene, &RenderConfig::default(), &|_| {})
            .unwrap()
            .film;
        let with = RenderConfig {
            aovs: true,
            ..RenderConfig::default()
        };
        let guided = render(&scene, &with, &|_| {}).unwrap().film;
        assert_eq!(plain.to_image().pixels, guided.to_image().pixels);
    }
}
