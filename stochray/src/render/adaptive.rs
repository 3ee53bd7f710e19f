//! Rayshade's adaptive refinement (`contrast R G B`, its raytrace.c): every
//! pixel first gets one sample, the pixels on the border of the image all of
//! theirs; then wherever a pixel and its four neighbours differ by more than
//! the contrast threshold in some channel — (max − min) / (max + min) over the
//! five — all five get their full N×N, and that is repeated until no
//! high-contrast neighbourhood has a pixel left to refine.
//!
//! The single sample is sample 0 of the pixel's pattern and refinement adds
//! samples 1..N², so a refined pixel is exactly (bit for bit) the pixel the
//! full render makes. Rayshade walks the scanlines in order and refines as it
//! goes; here each round looks at the whole image, then refines in parallel —
//! the same rule, so the same pixels up to the order the rounds see them in.
//!
//! The rule judges each pixel by the plain mean of its own samples, as
//! Rayshade does; the film receives the samples through the job's pixel
//! filter like every other mode's. A crop's film, as a converging render's,
//! takes the splats of the crop's own pixels only.

use std::sync::atomic::Ordering;
use std::time::Instant;

use super::{
    checked_region, render_pixels, thread_pool, Film, PixelSum, Progress, Region, RenderConfig,
    RenderHooks, RenderOutput,
};
use crate::error::{Error, Result};
use crate::math::Color;
use crate::scene::Scene;
use crate::shading::{Integrator, RayStats};

/// Rayshade's EPSILON: neighbourhoods darker than this never count as contrasty.
const EPSILON: f32 = 1e-5;

/// Renders the configured region with adaptive refinement at `contrast`;
/// `hooks.cancel` stops it between rounds, `hooks.snapshot` sees the film
/// after a round (checkpoints are not taken).
pub fn render_adaptive(
    scene: &Scene,
    config: &RenderConfig,
    contrast: Color,
    hooks: &RenderHooks,
) -> Result<RenderOutput> {
    let region = checked_region(scene, config)?;
    if config.sample_range.is_some() {
        return Err(Error::Usage(
            "adaptive refinement ('contrast') renders whole pixels: it cannot take a sample range"
                .into(),
        ));
    }
    Ok(thread_pool(config.threads)?.install(|| refine(scene, config, region, contrast, hooks)))
}

fn refine(
    scene: &Scene,
    config: &RenderConfig,
    region: Region,
    contrast: Color,
    hooks: &RenderHooks,
) -> RenderOutput {
    let integrator = Integrator::with_light_samples(scene, config.shadows, config.light_samples);
    let spp = scene.settings.samples * scene.settings.samples;
    let (width, height) = (scene.settings.width, scene.settings.height);
    let mut film = Film::covering(width, height, region, config.filter).keeping_aovs(config.aovs);
    let mut stats = RayStats::default();
    let pixels_total = u64::from(region.width()) * u64::from(region.height());
    let report = |stats: &RayStats| {
        (hooks.progress)(Progress {
            pixels_done: pixels_total,
            pixels_total,
            rays_traced: stats.total(),
        })
    };
    let area = film.area;
    let index = |(x, y): (u32, u32)| {
        (y - area.y0) as usize * area.width() as usize + (x - area.x0) as usize
    };
    let on_border = |(x, y): (u32, u32)| {
        x == region.x0 || y == region.y0 || x + 1 == region.x1 || y + 1 == region.y1
    };
    let all: Vec<(u32, u32)> = (region.y0..region.y1)
        .flat_map(|y| (region.x0..region.x1).map(move |x| (x, y)))
        .collect();
    let (border, inside): (Vec<_>, Vec<_>) = all.iter().partition(|&&p| on_border(p) || spp == 1);

    // Each pixel's own samples, whose means the rule compares.
    let mut own = vec![PixelSum::default(); film.pixels.len()];
    let render = |film: &mut Film,
                  own: &mut [PixelSum],
                  stats: &mut RayStats,
                  pixels: &[(u32, u32)],
                  samples: (u32, u32)| {
        let made = render_pixels(scene, &integrator, config, region, pixels, samples);
        stats.add(&made.stats);
        film.add(&made.update);
        for (&p, sum) in pixels.iter().zip(&made.update.sums) {
            own[index(p)].merge(sum);
        }
    };
    render(&mut film, &mut own, &mut stats, &border, (0, spp));
    render(&mut film, &mut own, &mut stats, &inside, (0, 1));
    let mut last_snapshot = Instant::now();
    let mut show = |film: &Film| {
        if let Some((sink, interval)) = hooks.snapshot {
            if last_snapshot.elapsed() >= interval {
                sink(film);
                last_snapshot = Instant::now();
            }
        }
    };
    show(&film);

    // Each round looks at the neighbourhoods around what the last one changed
    // (at first: everywhere), refines, and updates the means it changed.
    let mut means: Vec<Color> = own.iter().map(|p| p.mean()).collect();
    let is_inside = |(x, y): (u32, u32)| {
        x > region.x0 && y > region.y0 && x + 1 < region.x1 && y + 1 < region.y1
    };
    let mut queued = vec![false; film.pixels.len()];
    let mut looked_at = vec![0u32; film.pixels.len()];
    let mut centres = inside.clone();
    let mut complete = true;
    for round in 1.. {
        if hooks.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            complete = false;
            break;
        }
        let mut refine = Vec::new();
        for &(x, y) in &centres {
            // Inside pixels have all four neighbours in the region.
            let plus = [(x, y), (x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)];
            if !excessive_contrast(plus.map(|p| means[index(p)]), contrast) {
                continue;
            }
            for p in plus {
                let i = index(p);
                if own[i].count < spp && !queued[i] {
                    queued[i] = true;
                    refine.push(p);
                }
            }
        }
        if refine.is_empty() {
            break;
        }
        render(&mut film, &mut own, &mut stats, &refine, (1, spp));
        for &p in &refine {
            means[index(p)] = own[index(p)].mean();
        }
        report(&stats);
        show(&film);
        centres.clear();
        for &(x, y) in &refine {
            for p in [(x, y), (x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)] {
                if is_inside(p) && looked_at[index(p)] != round {
                    looked_at[index(p)] = round;
                    centres.push(p);
                }
            }
        }
    }
    report(&stats);
    RenderOutput {
        image: film.crop_image(&region),
        film,
        stats,
        complete,
    }
}

/// Rayshade's `ExcessiveContrast`: in some channel, (max − min) / (max + min)
/// over the five pixels exceeds that channel's threshold.
fn excessive_contrast(colors: [Color; 5], contrast: Color) -> bool {
    (0..3).any(|c| {
        let values = colors.map(|color| color[c]);
        let max = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let min = values.iter().copied().fold(f32::INFINITY, f32::min);
        let sum = max + min;
        sum > EPSILON && (max - min) / sum > contrast[c]
    })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::render::render;

    fn scene(text: &str) -> Scene {
        let desc = crate::lang::parse_str(text, "a.ray", Path::new("")).expect("parses");
        crate::scene::build(&desc).expect("builds").0
    }

    /// A grey floor filling the view, lit evenly by a directional light, and
    /// optionally a white sphere in the middle of it.
    fn floor(with_sphere: bool) -> Scene {
        scene(&format!(
            "screen 32 32\nsamples 4\neyep 0 0 10\nlookp 0 0 0\nup 0 1 0\nfov 20\n\
             light 1 directional 0 0 1\nsurface g diffuse 0.5 0.5 0.5\n\
             surface w diffuse 1 1 1\nplane g 0 0 0 0 0 1\n{}",
            if with_sphere {
                "sphere w 0.8 0 0 1\n"
            } else {
                ""
            }
        ))
    }

    fn adaptive(scene: &Scene, contrast: f32) -> RenderOutput {
        let config = RenderConfig {
            threads: 2,
            ..RenderConfig::default()
        };
        let hooks = RenderHooks {
            progress: &|_| {},
            cancel: None,
            checkpoint: None,
            snapshot: None,
        };
        render_adaptive(scene, &config, Color::splat(contrast), &hooks).unwrap()
    }

    #[test]
    fn a_cancelled_refinement_returns_what_it_has() {
        let s = floor(true);
        let cancel = std::sync::atomic::AtomicBool::new(true);
        let hooks = RenderHooks {
            progress: &|_| {},
            cancel: Some(&cancel),
            checkpoint: None,
            snapshot: None,
        };
        let config = RenderConfig {
            threads: 2,
            ..RenderConfig::default()
        };
        let out = render_adaptive(&s, &config, Color::splat(0.1), &hooks).unwrap();
        assert!(!out.complete);
        // Cancelled before the first round: the border has all its samples,
        // the inside its one, and nothing was refined.
        let full = adaptive(&s, 0.1);
        let refined = |film: &Film| film.pixels.iter().filter(|p| p.count == 16).count();
        assert_eq!(refined(&out.film), 4 * 31);
        assert!(refined(&full.film) > 4 * 31);
    }

    #[test]
    fn a_flat_image_keeps_one_sample_inside_and_all_on_the_border() {
        let out = adaptive(&floor(false), 0.1);
        for y in 0..32 {
            for x in 0..32 {
                let border = x == 0 || y == 0 || x == 31 || y == 31;
                let expected = if border { 16 } else { 1 };
                assert_eq!(out.film.pixel(x, y).count, expected, "({x}, {y})");
            }
        }
    }

    #[test]
    fn edges_are_refined_to_exactly_the_full_render() {
        let s = floor(true);
        let out = adaptive(&s, 0.1);
        let full = render(&s, &RenderConfig::default(), &|_| {}).unwrap();
        let mut refined = 0;
        for (a, b) in out.film.pixels.iter().zip(&full.film.pixels) {
            assert!(a.count == 1 || a.count == 16);
            if a.count == 16 {
                refined += 1;
                assert_eq!(a, b, "a refined pixel is the full render's");
            }
        }
        // The sphere's silhouette (radius 0.8 seen from 9 units with a 20°
        // field over 32 px: about 15 px across, a circumference of ~46 px) is
        // refined, and so is the ring inside it where the shading falls off
        // towards the limb; the flat floor and the sphere's middle are not.
        let border = 4 * 31;
        assert!(refined - border >= 46, "{refined}");
        assert!(refined - border < 30 * 30 / 2, "{refined}");
        assert_eq!(out.film.pixel(16, 16).count, 1, "the sphere's centre");
        assert_eq!(out.film.pixel(4, 4).count, 1, "the floor");
    }

    #[test]
    fn the_contrast_test_is_rayshades() {
        let grey = Color::splat(0.5);
        let flat = [grey; 5];
        assert!(!excessive_contrast(flat, Color::splat(0.0)));
        let mut edge = flat;
        edge[2] = Color::new(0.5, 0.5, 1.0);
        // Blue: (1 − 0.5) / (1 + 0.5) = 1/3.
        assert!(excessive_contrast(edge, Color::new(1.0, 1.0, 0.33)));
        assert!(!excessive_contrast(edge, Color::new(0.0, 0.0, 0.34)));
        // Black neighbourhoods never count.
        assert!(!excessive_contrast([Color::ZERO; 5], Color::ZERO));
    }
}
