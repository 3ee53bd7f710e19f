//! Rayshade's adaptive refinement (`contrast R G B`, `-T`), in the order of
//! its raytrace.c: every pixel first gets one sample, the top row and the
//! left and right columns all of theirs; then the rows are judged from the
//! top down, each row's centres (all but its first and last pixel) in passes
//! from left to right until a pass refines nothing: wherever a centre and its
//! four neighbours differ by more than the contrast threshold in some
//! channel — (max − min) / (max + min) over the five, and only where
//! max + min exceeds Rayshade's EPSILON, so an all-black neighbourhood never
//! counts — all five get their full N×N at once. A row once judged is not
//! judged again (the refinements of the rows below can still refine its
//! pixels, as the centres' upper neighbours). The bottom row is single
//! sampled while it is judged, against one more row of single samples below
//! the image (traced and never written, as Rayshade's scanline past the
//! last), and gets its full samples last.
//!
//! The single sample is sample 0 of the pixel's pattern and refinement adds
//! samples 1..N², so a refined pixel is exactly (bit for bit) the pixel the
//! full render makes. The judging is sequential, as Rayshade's is; the
//! tracing is not: the neighbourhoods the first samples already call
//! contrasty are traced in parallel ahead of the walk, and the pixels of a
//! contrasty neighbourhood the walk finds that are not ready yet are traced
//! as one batch (split between two threads): the walk reads none of the
//! five means before all five are refined, so nothing is traced on
//! speculation there. What is traced ahead and never refined is dropped.
//!
//! The rule judges each pixel by the plain mean of its own samples, as
//! Rayshade does; the film receives the samples through the job's pixel
//! filter like every other mode's. A crop's film, as a converging render's,
//! takes the splats of the crop's own pixels only.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use super::{
    checked_region, render_job, render_pixels, thread_pool, Film, FilmUpdate, PixelSum, Progress,
    Region, RenderConfig, RenderHooks, RenderOutput,
};
use crate::error::{Error, Result};
use crate::math::Color;
use crate::sampling::PatternCache;
use crate::scene::Scene;
use crate::shading::{Integrator, RayStats};

/// Rayshade's EPSILON: neighbourhoods darker than this never count as contrasty.
const EPSILON: f32 = 1e-5;

/// Renders the configured region with adaptive refinement at `contrast`;
/// `hooks.cancel` stops it between rows, `hooks.snapshot` sees the film
/// after a row (checkpoints are not taken).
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

/// Where a pixel stands in the walk: a single sample, or all of them.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Sampled {
    Once,
    Fully,
}

/// The walk's picture of a region `width` wide and `height` + 1 high (the
/// last row lies below the image): each pixel's mean so far and whether it
/// is fully sampled. Coordinates are relative to the region.
struct Walk {
    width: u32,
    height: u32,
    means: Vec<Color>,
    state: Vec<Sampled>,
}

impl Walk {
    fn index(&self, (x, y): (u32, u32)) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// The pixels raytrace.c samples fully before it judges anything.
    fn starts_full(width: u32, (x, y): (u32, u32)) -> bool {
        y == 0 || x == 0 || x + 1 == width
    }

    /// Rayshade's walk. `refine(pixels)` fully samples `pixels` (the ones of
    /// a contrasty neighbourhood not yet full, or of the bottom row) and
    /// returns their new means in order; `after_row(row)` is told each
    /// finished row and returns false to stop there (the walk then returns
    /// false and leaves the bottom row as it is).
    fn run(
        &mut self,
        contrast: Color,
        mut refine: impl FnMut(&[(u32, u32)]) -> Vec<Color>,
        mut after_row: impl FnMut(u32) -> bool,
    ) -> bool {
        let (width, height) = (self.width, self.height);
        // True if some of `pixels` were not fully sampled yet. Rayshade
        // refines them one after the other, but reads none of their means
        // in between: refining them together decides the same.
        let mut refine_all = |walk: &mut Walk, pixels: &mut dyn Iterator<Item = (u32, u32)>| {
            let wanted: Vec<(u32, u32)> = pixels
                .filter(|&p| walk.state[walk.index(p)] == Sampled::Once)
                .collect();
            if wanted.is_empty() {
                return false;
            }
            for (p, mean) in wanted.iter().zip(refine(&wanted)) {
                let i = walk.index(*p);
                walk.means[i] = mean;
                walk.state[i] = Sampled::Fully;
            }
            true
        };
        for y in 1..height {
            loop {
                let mut refined = false;
                for x in 1..width.saturating_sub(1) {
                    let plus = [(x - 1, y), (x, y - 1), (x + 1, y), (x, y + 1), (x, y)];
                    if excessive_contrast(plus.map(|p| self.means[self.index(p)]), contrast) {
                        refined |= refine_all(self, &mut plus.into_iter());
                    }
                }
                if !refined {
                    break;
                }
            }
            if !after_row(y) {
                return false;
            }
        }
        refine_all(self, &mut (0..width).map(|x| (x, height - 1)));
        true
    }

    /// The centres whose neighbourhoods are contrasty now, and the pixels
    /// of those neighbourhoods not yet fully sampled.
    fn contrasty_now(&self, contrast: Color) -> Vec<(u32, u32)> {
        let mut seen = vec![false; self.means.len()];
        let mut wanted = Vec::new();
        for y in 1..self.height {
            for x in 1..self.width.saturating_sub(1) {
                let plus = [(x - 1, y), (x, y - 1), (x + 1, y), (x, y + 1), (x, y)];
                if excessive_contrast(plus.map(|p| self.means[self.index(p)]), contrast) {
                    for p in plus {
                        let i = self.index(p);
                        if self.state[i] == Sampled::Once && !seen[i] {
                            seen[i] = true;
                            wanted.push(p);
                        }
                    }
                }
            }
        }
        wanted
    }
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
    let film = Film::covering(width, height, region, config.filter).keeping_aovs(config.aovs);
    let pixels_total = u64::from(region.width()) * u64::from(region.height());
    let (w, h) = (region.width(), region.height());
    let absolute = |(x, y): (u32, u32)| (region.x0 + x, region.y0 + y);
    // The row below the region is traced against the region grown by it.
    let below = Region {
        y1: region.y1 + 1,
        ..region
    };
    // The remaining N×N - 1 samples of relative pixel `p`, as its own film
    // update (a pixel traced ahead may be dropped), on the calling thread:
    // the row below the region is traced against the region grown by it.
    let trace_one = |p: (u32, u32), cache: &mut PatternCache, stats: &mut RayStats| {
        let bounds = if p.1 < h { region } else { below };
        let mut update = FilmUpdate::default();
        let job = (absolute(p), (1, spp));
        render_job(
            scene,
            &integrator,
            config,
            bounds,
            job,
            cache,
            stats,
            &mut update,
        );
        update
    };
    // The same for many pixels at once, in two halves in parallel.
    let trace_many = |pixels: &[(u32, u32)], stats: &mut RayStats| -> Vec<FilmUpdate> {
        let half = |pixels: &[(u32, u32)]| {
            let (mut cache, mut stats) = (PatternCache::default(), RayStats::default());
            let made: Vec<_> = pixels
                .iter()
                .map(|&p| trace_one(p, &mut cache, &mut stats))
                .collect();
            (made, stats)
        };
        let (first, second) = pixels.split_at(pixels.len() / 2);
        let ((mut made, first_stats), (rest, second_stats)) =
            rayon::join(|| half(first), || half(second));
        made.extend(rest);
        stats.add(&first_stats);
        stats.add(&second_stats);
        made
    };

    let all: Vec<(u32, u32)> = (0..=h).flat_map(|y| (0..w).map(move |x| (x, y))).collect();
    let (full, once): (Vec<_>, Vec<_>) = all
        .iter()
        .filter(|&&(x, y)| y < h || (x > 0 && x + 1 < w))
        .partition(|&&p| spp == 1 || (p.1 < h && Walk::starts_full(w, p)));
    let mut walk = Walk {
        width: w,
        height: h,
        means: vec![Color::ZERO; all.len()],
        state: vec![Sampled::Once; all.len()],
    };
    let mut sums = vec![PixelSum::default(); all.len()];
    let mut film = film;
    let mut first_stats = RayStats::default();
    // The first samples: every pixel's, traced as batches (one for the image,
    // one for the row below it), which render in parallel chunks. Per pixel,
    // a single sample costs less than setting up its job.
    for (pixels, samples, state) in [
        (&full, (0, spp), Sampled::Fully),
        (&once, (0, 1), Sampled::Once),
    ] {
        let (inside, under): (Vec<_>, Vec<_>) =
            pixels.iter().copied().partition(|p: &(u32, u32)| p.1 < h);
        for (group, bounds) in [(inside, region), (under, below)] {
            if group.is_empty() {
                continue;
            }
            let at: Vec<(u32, u32)> = group.iter().map(|&p| absolute(p)).collect();
            let made = render_pixels(scene, &integrator, config, bounds, &at, samples);
            first_stats.add(&made.stats);
            for (&p, sum) in group.iter().zip(&made.update.sums) {
                let i = walk.index(p);
                sums[i].merge(sum);
                walk.means[i] = sums[i].mean();
                walk.state[i] = state;
            }
            if bounds == region {
                film.add(&made.update);
            }
        }
    }
    let film = RefCell::new(film);
    let stats = RefCell::new(first_stats);
    // Adds what was traced of relative pixel `p` and returns its mean so far.
    let mut take = |p: (u32, u32), made: FilmUpdate| {
        if p.1 < h {
            film.borrow_mut().add(&made);
        }
        let sum = &mut sums[p.1 as usize * w as usize + p.0 as usize];
        sum.merge(&made.sums[0]);
        sum.mean()
    };
    let report = |rows: u32| {
        (hooks.progress)(Progress {
            pixels_done: pixels_total * u64::from(rows) / u64::from(h.max(1)),
            pixels_total,
            rays_traced: stats.borrow().total(),
        })
    };
    let mut last_snapshot = Instant::now();
    let mut show = || {
        if let Some((sink, interval)) = hooks.snapshot {
            if last_snapshot.elapsed() >= interval {
                sink(&film.borrow());
                last_snapshot = Instant::now();
            }
        }
    };
    show();

    let cancel = hooks.cancel;
    let cancelled = move || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    // The neighbourhoods the first samples already call contrasty are
    // refined ahead of the walk by the pool's other threads; the walk traces
    // what it needs itself, in its own thread, so the two overlap and no
    // batch of the walk waits on a join.
    let ahead = Ahead::new(
        if spp > 1 && !cancelled() {
            walk.contrasty_now(contrast)
        } else {
            Vec::new()
        },
        &walk,
    );
    let helpers = rayon::current_num_threads().saturating_sub(1);
    let helper_stats = Mutex::new(RayStats::default());
    let mut complete = false;
    rayon::in_place_scope(|s| {
        for _ in 0..helpers {
            s.spawn(|_| {
                let (mut cache, mut stats) = (PatternCache::default(), RayStats::default());
                ahead.work(|p| trace_one(p, &mut cache, &mut stats), &cancelled);
                helper_stats
                    .lock()
                    .expect("no thread panics holding the stats")
                    .add(&stats);
            });
        }
        let mut cache = PatternCache::default();
        complete = !cancelled()
            && walk.run(
                contrast,
                |pixels| {
                    let (mut one_stats, mut many_stats) =
                        (RayStats::default(), RayStats::default());
                    let made = ahead.take(
                        pixels,
                        |p| trace_one(p, &mut cache, &mut one_stats),
                        |many| trace_many(many, &mut many_stats),
                    );
                    stats.borrow_mut().add(&one_stats);
                    stats.borrow_mut().add(&many_stats);
                    made.into_iter()
                        .zip(pixels)
                        .map(|(made, &p)| take(p, made))
                        .collect()
                },
                |row| {
                    report(row);
                    show();
                    !cancelled()
                },
            );
        ahead.stop.store(true, Ordering::Relaxed);
    });
    stats.borrow_mut().add(
        &helper_stats
            .into_inner()
            .expect("no thread panics holding the stats"),
    );
    report(h);
    let film = film.into_inner();
    RenderOutput {
        image: film.crop_image(&region),
        film,
        stats: stats.into_inner(),
        complete,
    }
}

/// Pixels refined ahead of the walk, in the order the walk will likely want
/// them (row by row). Each is traced by exactly one thread: the first to
/// claim it, a helper working down the list or the walk needing it now.
struct Ahead {
    width: u32,
    order: Vec<(u32, u32)>,
    /// Per pixel of the walk, its place in `order` (or `NOT_AHEAD`).
    place: Vec<u32>,
    slots: Vec<Slot>,
    /// The next place in `order` a thread looking for work tries.
    next: AtomicUsize,
    /// Set when the walk is over: helpers stop.
    stop: AtomicBool,
}

/// A pixel of [`Ahead`]: whether some thread has claimed it, and what it made.
struct Slot {
    state: AtomicU8,
    made: Mutex<Option<FilmUpdate>>,
}

const NOT_AHEAD: u32 = u32::MAX;
const FREE: u8 = 0;
const CLAIMED: u8 = 1;
const DONE: u8 = 2;

impl Ahead {
    fn new(order: Vec<(u32, u32)>, walk: &Walk) -> Ahead {
        let mut place = vec![NOT_AHEAD; walk.means.len()];
        for (i, &p) in order.iter().enumerate() {
            place[walk.index(p)] = i as u32;
        }
        let slots = order
            .iter()
            .map(|_| Slot {
                state: AtomicU8::new(FREE),
                made: Mutex::new(None),
            })
            .collect();
        Ahead {
            width: walk.width,
            place,
            slots,
            order,
            next: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
        }
    }

    fn place_of(&self, (x, y): (u32, u32)) -> u32 {
        self.place[y as usize * self.width as usize + x as usize]
    }

    fn claim(&self, i: usize) -> bool {
        self.slots[i]
            .state
            .compare_exchange(FREE, CLAIMED, Ordering::Acquire, Ordering::Relaxed)
            .is_ok()
    }

    /// Claims and traces the next free pixel of the list, keeping what it
    /// made; false when the list is used up.
    fn trace_next(&self, trace: &mut impl FnMut((u32, u32)) -> FilmUpdate) -> bool {
        loop {
            let i = self.next.fetch_add(1, Ordering::Relaxed);
            if i >= self.order.len() {
                return false;
            }
            if self.claim(i) {
                let made = trace(self.order[i]);
                *self.slots[i]
                    .made
                    .lock()
                    .expect("no thread panics holding a slot") = Some(made);
                self.slots[i].state.store(DONE, Ordering::Release);
                return true;
            }
        }
    }

    /// A helper's loop: down the list until it is used up or the walk ends.
    fn work(&self, mut trace: impl FnMut((u32, u32)) -> FilmUpdate, cancelled: &dyn Fn() -> bool) {
        while !self.stop.load(Ordering::Relaxed) && !cancelled() {
            if !self.trace_next(&mut trace) {
                break;
            }
        }
    }

    /// What `pixels` (relative, in the walk) made, in order: each traced now
    /// by `trace` unless a helper has it, many at once by `trace_many`; while
    /// a helper is still tracing one, the walk traces further pixels of the
    /// list.
    fn take(
        &self,
        pixels: &[(u32, u32)],
        mut trace: impl FnMut((u32, u32)) -> FilmUpdate,
        trace_many: impl FnOnce(&[(u32, u32)]) -> Vec<FilmUpdate>,
    ) -> Vec<FilmUpdate> {
        // The pixels no helper holds are this thread's now.
        let mut made: Vec<Option<FilmUpdate>> = Vec::with_capacity(pixels.len());
        let mut mine = Vec::new();
        for (k, p) in pixels.iter().enumerate() {
            let place = self.place_of(*p);
            if place == NOT_AHEAD || self.claim(place as usize) {
                mine.push(k);
            }
            made.push(None);
        }
        // A batch larger than a neighbourhood (the bottom row) in parallel.
        if mine.len() > 5 {
            let wanted: Vec<(u32, u32)> = mine.iter().map(|&k| pixels[k]).collect();
            for (k, m) in mine.iter().zip(trace_many(&wanted)) {
                made[*k] = Some(m);
            }
        } else {
            for &k in &mine {
                made[k] = Some(trace(pixels[k]));
            }
        }
        for (k, p) in pixels.iter().enumerate() {
            if made[k].is_some() {
                continue;
            }
            let slot = &self.slots[self.place_of(*p) as usize];
            while slot.state.load(Ordering::Acquire) != DONE {
                if !self.trace_next(&mut trace) {
                    std::thread::yield_now();
                }
            }
            made[k] = slot
                .made
                .lock()
                .expect("no thread panics holding a slot")
                .take();
        }
        made.into_iter()
            .map(|m| m.expect("every pixel was traced"))
            .collect()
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
        // Cancelled before the walk: the top row and the side columns have
        // all their samples, everything else its one, and nothing was refined.
        let full = adaptive(&s, 0.1);
        let refined = |film: &Film| film.pixels.iter().filter(|p| p.count == 16).count();
        assert_eq!(refined(&out.film), 32 + 2 * 31);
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

    /// A walk over a `width` × `height` region (plus its row below) whose
    /// first samples are `once` everywhere except `first`, and whose full
    /// means are `full` (0 elsewhere); returns the fully sampled pixels.
    fn walk(
        (width, height): (u32, u32),
        first: &[((u32, u32), f32)],
        full: &[((u32, u32), f32)],
    ) -> Vec<(u32, u32)> {
        let n = (width * (height + 1)) as usize;
        let mut walk = Walk {
            width,
            height,
            means: vec![Color::ZERO; n],
            state: vec![Sampled::Once; n],
        };
        let full_mean = |p| full.iter().find(|f| f.0 == p).map_or(0.0, |f| f.1);
        for y in 0..=height {
            for x in 0..width {
                let i = walk.index((x, y));
                if y < height && Walk::starts_full(width, (x, y)) {
                    walk.state[i] = Sampled::Fully;
                    walk.means[i] = Color::splat(full_mean((x, y)));
                } else if let Some(f) = first.iter().find(|f| f.0 == (x, y)) {
                    walk.means[i] = Color::splat(f.1);
                }
            }
        }
        assert!(walk.run(
            Color::ZERO,
            |pixels| pixels.iter().map(|&p| Color::splat(full_mean(p))).collect(),
            |_| true
        ));
        let mut refined: Vec<(u32, u32)> = (0..=height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .filter(|&p| walk.state[walk.index(p)] == Sampled::Fully)
            .filter(|&p| p.1 < height && !Walk::starts_full(width, p))
            .collect();
        refined.sort_by_key(|&(x, y)| (y, x));
        refined
    }

    #[test]
    fn the_walk_is_rayshades_row_order() {
        // raytrace.c at contrast 0, on a 5 × 6 region: a first sample of 1
        // at (2, 4) makes centre (2, 3) contrasty (row 3 is judged after
        // rows 1 and 2 saw only black), which refines its five; (2, 3) and
        // (2, 2) turn out bright, so centres (1, 3) and (3, 3) refine theirs
        // in the next pass; (1, 2) and (3, 2) come from those. Centre (2, 2),
        // judged before (2, 2) was bright, is not judged again, so (2, 1) is
        // not refined (a walk that went back would refine it). Then rows 4
        // and 5 and finally all of the bottom row.
        let bright = [((2, 3), 1.0), ((2, 2), 1.0), ((2, 4), 1.0)];
        let got = walk((5, 6), &[((2, 4), 1.0)], &bright);
        assert!(!got.contains(&(2, 1)), "{got:?}");
        for p in [(1, 2), (2, 2), (3, 2), (1, 3), (2, 3), (3, 3), (2, 4)] {
            assert!(got.contains(&p), "{p:?} in {got:?}");
        }
        // Nothing bright: only the border, the bottom row last.
        assert_eq!(walk((5, 6), &[], &[]), [(1, 5), (2, 5), (3, 5)]);
    }

    #[test]
    fn the_bottom_row_is_judged_by_its_first_samples_and_the_row_below() {
        // A bottom-row pixel whose first sample missed a bright object: the
        // centre above it sees black, so only the bottom row's final pass
        // refines it, and the pixel above it keeps its one sample.
        let got = walk((5, 4), &[], &[((2, 3), 1.0)]);
        assert_eq!(got, [(1, 3), (2, 3), (3, 3)]);
        // A bright first sample in the row below the region: the bottom
        // row's centre (2, 3) refines its upper neighbour (2, 2), bright as
        // it turns out; (1, 2) and (3, 2) are neighbours of the centres of
        // row 2 only, judged before, so they keep their one sample.
        let got = walk((5, 4), &[((2, 4), 1.0)], &[((2, 2), 1.0)]);
        assert_eq!(got, [(2, 2), (1, 3), (2, 3), (3, 3)]);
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
