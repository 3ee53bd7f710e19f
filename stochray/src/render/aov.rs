//! Arbitrary output variables (AOVs) beside the colour: per pixel, the mean
//! over the pixel's own samples (the same camera rays as the colour's, so the
//! same positions, lens points and times) of the first hit's albedo, shading
//! normal and distance. They guide the denoiser and help compositing.
//!
//! They are computed in a pass of their own after the colour, over the
//! render's region and sample range, with the box filter: a pixel's value
//! depends only on the pixel, so crops and tiles give the same values; they
//! are not kept in the film (no merge or resume of them).

use rayon::prelude::*;

use super::{camera_sample, thread_pool, RenderConfig};
use crate::error::Result;
use crate::image_io::RgbImage;
use crate::math::Color;
use crate::render::Region;
use crate::sampling::{PatternCache, PixelSampler};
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
}

/// The AOV images of a render's region, one per [`Aov`] asked for, in that order.
pub struct AovImages {
    pub images: Vec<(Aov, RgbImage)>,
}

impl AovImages {
    pub fn get(&self, aov: Aov) -> Option<&RgbImage> {
        self.images.iter().find(|(a, _)| *a == aov).map(|(_, i)| i)
    }
}

/// Renders `aovs` over the configured region and sample range of `scene`.
pub fn render_aovs(scene: &Scene, config: &RenderConfig, aovs: &[Aov]) -> Result<AovImages> {
    let (width, height) = (scene.settings.width, scene.settings.height);
    let region = config.region.unwrap_or(Region::full(width, height));
    let n = scene.settings.samples;
    let (first, end) = config.sample_range.unwrap_or((0, n * n));
    let cone_spread = scene.camera.pixel_angle() / n as f32;
    let background = scene.settings.background;
    let integrator = Integrator::with_light_samples(scene, config.shadows, config.light_samples);
    let rows: Vec<Vec<[Color; 3]>> = thread_pool(config.threads)?.install(|| {
        (region.y0..region.y1)
            .into_par_iter()
            .map(|y| {
                let mut cache = PatternCache::default();
                (region.x0..region.x1)
                    .map(|x| {
                        let sampler = PixelSampler::new(
                            config.sampler,
                            x,
                            y,
                            config.seed,
                            n,
                            scene.settings.jitter,
                        );
                        let (mut albedo, mut normal, mut depth) =
                            (Color::ZERO, Color::ZERO, 0.0f32);
                        let mut hits = 0u32;
                        for index in first..end {
                            let (_, ray) =
                                camera_sample(scene, &sampler, &mut cache, (x, y), index);
                            match integrator.first_hit(&ray, cone_spread) {
                                Some(hit) => {
                                    albedo += hit.albedo;
                                    normal += hit.normal;
                                    depth += hit.distance;
                                    hits += 1;
                                }
                                None => albedo += clamp01(background),
                            }
                        }
                        let samples = (end - first).max(1) as f32;
                        let depth = if hits > 0 { depth / hits as f32 } else { 0.0 };
                        [albedo / samples, normal / samples, Color::splat(depth)]
                    })
                    .collect()
            })
            .collect()
    });
    let images = aovs
        .iter()
        .map(|&aov| {
            let k = match aov {
                Aov::Albedo => 0,
                Aov::Normal => 1,
                Aov::Depth => 2,
            };
            let pixels = rows.iter().flatten().map(|p| p[k]).collect();
            let image = RgbImage {
                width: region.width(),
                height: region.height(),
                pixels,
            };
            (aov, image)
        })
        .collect();
    Ok(AovImages { images })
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

    fn scene(text: &str) -> Scene {
        let desc = crate::lang::parse_str(text, "aov.ray", std::path::Path::new("")).unwrap();
        crate::scene::build(&desc).unwrap().0
    }

    /// A red floor (diffuse 0.8 0.1 0.1) seen from above, with sky at the top.
    const FLOOR: &str = "screen 16 16\nsamples 2\neyep 0 -10 3\nlookp 0 0 0\nup 0 0 1\nfov 40\n\
        background 0.2 0.3 0.4\nlight 1 point 0 0 10\n\
        surface red diffuse 0.8 0.1 0.1\nplane red 0 0 0 0 0 1\n";

    #[test]
    fn a_diffuse_floor_has_its_colour_its_normal_and_its_distance() {
        let scene = scene(FLOOR);
        let config = RenderConfig {
            threads: 1,
            ..RenderConfig::default()
        };
        let out = render_aovs(&scene, &config, &Aov::ALL).unwrap();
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
    fn a_crop_has_the_same_values_as_the_whole_frame() {
        let scene = scene(FLOOR);
        let whole = render_aovs(&scene, &RenderConfig::default(), &[Aov::Normal]).unwrap();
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
        let crop = render_aovs(&scene, &config, &[Aov::Normal]).unwrap();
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
