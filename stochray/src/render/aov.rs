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
use crate::math::{Color, Ray};
use crate::render::{Film, Region};
use crate::scene::Scene;
use crate::shading::Integrator;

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

/// One camera ray's AOVs: the first hit's albedo, normal, distance and 1, or
/// on a miss the background (clamped to [0, 1]) as albedo and zeros.
#[inline]
pub(super) fn sample(
    scene: &Scene,
    integrator: &Integrator,
    ray: &Ray,
    cone_spread: f32,
) -> AovSample {
    let mut out = [0.0; AOV_CHANNELS];
    match integrator.first_hit(ray, cone_spread) {
        Some(hit) => {
            out[..3].copy_from_slice(&[hit.albedo.x, hit.albedo.y, hit.albedo.z]);
            out[3..6].copy_from_slice(&[hit.normal.x, hit.normal.y, hit.normal.z]);
            out[6] = hit.distance;
            out[7] = 1.0;
        }
        None => {
            let b = clamp01(scene.settings.background);
            out[..3].copy_from_slice(&[b.x, b.y, b.z]);
        }
    }
    out
}

fn clamp01(c: Color) -> Color {
    Color::new(
        c.x.clamp(0.0, 1.0),
        c.y.clamp(0.0, 1.0),
        c.z.clamp(0.0, 1.0),
    )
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
}
