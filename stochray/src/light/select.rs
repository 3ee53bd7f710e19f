//! Many-light sampling: instead of one shadow ray to every light, draw K lights
//! per shading point from a distribution proportional to each light's estimated
//! unshadowed contribution, and weight each drawn light by 1/(K·pmf).
//!
//! The K draws are systematic sampling of the discrete CDF (one uniform number
//! u; draw j takes the light whose CDF interval holds (j + u)/K — stratified
//! inversion, Cochran, *Sampling Techniques*, §8): draw j alone is distributed
//! as K·pmf restricted to the j-th stratum of the CDF, so light ℓ is drawn
//! K·pmf(ℓ) times in expectation and Σ_j f(ℓ_j)/(K·pmf(ℓ_j)) is unbiased for
//! Σ_ℓ f(ℓ) whenever pmf(ℓ) > 0 wherever f(ℓ) can be non-zero. A light of
//! pmf ≥ 1/K is drawn at least ⌊K·pmf⌋ times on every sample — the bright
//! lights are always traced, the dim many share the rest.
//!
//! Nothing here allocates: weights live in a stack buffer of
//! [`MAX_BUFFERED_LIGHTS`]; more lights are streamed (their weights computed
//! twice, the same bits both times), and the picks fit [`LightPicks`].

use super::{Light, LightShape};
use crate::math::{Color, Vec3};

/// The most lights a shading point may draw (`--light-samples` is capped here),
/// so the picks fit a fixed array and the sample dimensions stay bounded.
pub const MAX_LIGHT_SAMPLES: u32 = 64;

/// Weights of up to this many lights are kept on the stack (1 KiB); scenes
/// with more lights compute each weight twice instead.
pub const MAX_BUFFERED_LIGHTS: usize = 256;

/// With more lights than this, the automatic mode samples them (see
/// BENCHMARKS.md, "Many lights": below it, tracing every light costs little
/// and has no selection noise).
pub const AUTO_LIGHT_THRESHOLD: usize = 8;

/// Lights drawn per shading point in the automatic mode.
pub const AUTO_LIGHT_SAMPLES: u32 = 4;

/// How many lights each shading point traces shadow rays to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightSamples {
    /// Every light up to [`AUTO_LIGHT_THRESHOLD`] lights, else
    /// [`AUTO_LIGHT_SAMPLES`] drawn by contribution.
    #[default]
    Automatic,
    /// One shadow ray to every light (Rayshade's way; `--light-samples 0`).
    Every,
    /// K lights drawn by contribution, 1 ≤ K ≤ [`MAX_LIGHT_SAMPLES`].
    Draw(u32),
}

impl LightSamples {
    /// From the command line's K: 0 means every light; K is capped at
    /// [`MAX_LIGHT_SAMPLES`].
    pub fn from_count(k: u32) -> LightSamples {
        match k {
            0 => LightSamples::Every,
            k => LightSamples::Draw(k.min(MAX_LIGHT_SAMPLES)),
        }
    }

    /// Draws per shading point for a scene of `light_count` lights, or `None`
    /// for "trace every light" (also when K would reach every light anyway:
    /// then the exact sum is cheaper and has no noise).
    pub fn draws_for(self, light_count: usize) -> Option<u32> {
        let k = match self {
            LightSamples::Every => return None,
            LightSamples::Automatic if light_count <= AUTO_LIGHT_THRESHOLD => return None,
            LightSamples::Automatic => AUTO_LIGHT_SAMPLES,
            LightSamples::Draw(k) => k.clamp(1, MAX_LIGHT_SAMPLES),
        };
        (light_count > k as usize).then_some(k)
    }
}

/// The selection weight of a light's estimated (unshadowed) colour: the channel
/// sum, which is 0 only if every channel is.
#[inline]
pub fn selection_weight(estimate: Color) -> f32 {
    let w = estimate.x + estimate.y + estimate.z;
    // NaN and negative weights are never drawn.
    if w > 0.0 {
        w
    } else {
        0.0
    }
}

/// One drawn light.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightPick {
    /// Index of the light in the scene.
    pub light: u32,
    /// Which of the K draws this is (selects its sample dimension).
    pub draw: u32,
    /// Times drawn (consecutive draws of a light merged, when allowed) / (K·pmf).
    pub weight: f32,
}

/// The lights drawn for one shading point.
#[derive(Clone, Copy, Debug)]
pub struct LightPicks {
    picks: [LightPick; MAX_LIGHT_SAMPLES as usize],
    len: usize,
    /// True when the weights could not be normalised (an infinite sum): the
    /// caller must then shade every light.
    pub overflowed: bool,
}

impl LightPicks {
    pub fn as_slice(&self) -> &[LightPick] {
        &self.picks[..self.len]
    }

    fn push(&mut self, pick: LightPick) {
        self.picks[self.len] = pick;
        self.len += 1;
    }
}

/// Draws `draws` lights out of `count` with probability ∝ `weight(i)` (which
/// must return the same value each time it is called with the same `i`), by
/// systematic sampling with the uniform number `u` ∈ [0, 1). Lights of weight 0
/// are never drawn. `merge(i)` says whether repeated consecutive draws of light
/// `i` may be merged into one pick of summed weight (true for lights whose
/// shadow ray does not depend on the draw).
pub fn draw_lights(
    count: usize,
    draws: u32,
    u: f32,
    mut weight: impl FnMut(usize) -> f32,
    merge: impl Fn(usize) -> bool,
) -> LightPicks {
    draw_lights_in_blocks(
        count,
        draws,
        u,
        |start, out| {
            for (offset, w) in out.iter_mut().enumerate() {
                *w = weight(start + offset);
            }
        },
        merge,
    )
}

/// As [`draw_lights`], with the weights computed a block at a time:
/// `fill_block(start, out)` writes the weights of lights `start..start +
/// out.len()` (blocks of at most [`MAX_BUFFERED_LIGHTS`]; the same bits each
/// time it is asked for the same block), so a caller can compute many weights
/// in one vectorised loop ([`LightSelectionTable::fill_weights`]).
///
/// The scan for the K targets skips whole groups of [`GROUP`] lights by their
/// sums, so a draw costs O(N/8 + 8K) comparisons rather than O(N). The CDF is
/// the running sum of the group sums (in order), and a target inside a group
/// goes to the light whose running sum inside the group first passes it —
/// capped at the group's end, so the groups' intervals partition [0, total)
/// exactly whatever the rounding.
pub fn draw_lights_in_blocks(
    count: usize,
    draws: u32,
    u: f32,
    mut fill_block: impl FnMut(usize, &mut [f32]),
    merge: impl Fn(usize) -> bool,
) -> LightPicks {
    let draws = draws.clamp(1, MAX_LIGHT_SAMPLES);
    let mut picks = LightPicks {
        picks: [LightPick::default(); MAX_LIGHT_SAMPLES as usize],
        len: 0,
        overflowed: false,
    };
    let mut buffer = [0.0f32; MAX_BUFFERED_LIGHTS];
    let mut group_sums = [0.0f32; MAX_BUFFERED_LIGHTS / GROUP];
    let buffered = count <= MAX_BUFFERED_LIGHTS;
    let mut total = 0.0f32;
    // The last group of positive weight, as (block start, group in block).
    let mut last_positive_group = None;
    let mut start = 0;
    while start < count {
        let len = (count - start).min(MAX_BUFFERED_LIGHTS);
        weigh_block(&mut fill_block, start, &mut buffer[..len], &mut group_sums);
        for (g, &sum) in group_sums[..len.div_ceil(GROUP)].iter().enumerate() {
            if sum > 0.0 {
                last_positive_group = Some((start, g));
            }
            total += sum;
        }
        start += len;
    }
    if total <= 0.0 {
        // Nothing can reach the point: every contribution is 0.
        return picks;
    }
    if !total.is_finite() {
        picks.overflowed = true;
        return picks;
    }
    let k = draws as f32;
    let target = |j: u32| (j as f32 + u) / k * total;
    let mut next = 0u32;
    let mut next_target = target(0);
    let mut cumulative = 0.0f32;
    let mut start = 0;
    while start < count {
        let len = (count - start).min(MAX_BUFFERED_LIGHTS);
        if !buffered {
            weigh_block(&mut fill_block, start, &mut buffer[..len], &mut group_sums);
        }
        for (g, group) in buffer[..len].chunks(GROUP).enumerate() {
            let group_end = cumulative + group_sums[g];
            if next_target >= group_end {
                cumulative = group_end;
                continue;
            }
            let mut running = cumulative;
            let mut last_in_group = None;
            for (offset, &w) in group.iter().enumerate() {
                if w <= 0.0 {
                    continue;
                }
                let i = start + g * GROUP + offset;
                last_in_group = Some((i, w));
                let passed = running + w;
                running = if passed < group_end {
                    passed
                } else {
                    group_end
                };
                while next < draws && next_target < running {
                    push_pick(&mut picks, i, next, total / (k * w), merge(i));
                    next += 1;
                    next_target = target(next);
                }
            }
            // Rounding inside the group left targets below its end: they
            // belong to its last light that can be drawn.
            if let Some((i, w)) = last_in_group {
                while next < draws && next_target < group_end {
                    push_pick(&mut picks, i, next, total / (k * w), merge(i));
                    next += 1;
                    next_target = target(next);
                }
            }
            if next == draws {
                return picks;
            }
            cumulative = group_end;
        }
        start += len;
    }
    // Rounding left the last targets at or just beyond the total: they
    // belong to the last light that can be drawn.
    if let Some((block_start, g)) = last_positive_group {
        let len = (count - block_start).min(MAX_BUFFERED_LIGHTS);
        if !buffered {
            weigh_block(
                &mut fill_block,
                block_start,
                &mut buffer[..len],
                &mut group_sums,
            );
        }
        let group = &buffer[g * GROUP..((g + 1) * GROUP).min(len)];
        if let Some(offset) = group.iter().rposition(|&w| w > 0.0) {
            let i = block_start + g * GROUP + offset;
            let per_draw = total / (k * group[offset]);
            while next < draws {
                push_pick(&mut picks, i, next, per_draw, merge(i));
                next += 1;
            }
        }
    }
    picks
}

/// Lights per group whose weights are summed together, so a draw can skip a
/// group whole.
pub const GROUP: usize = 8;

/// Fills one block's weights (NaN and negative ones set to 0: never drawn)
/// and its groups' sums, the same bits every time for the same block.
fn weigh_block(
    fill_block: &mut impl FnMut(usize, &mut [f32]),
    start: usize,
    block: &mut [f32],
    group_sums: &mut [f32; MAX_BUFFERED_LIGHTS / GROUP],
) {
    fill_block(start, block);
    for w in block.iter_mut() {
        // A select, not a branch: the loop vectorises.
        *w = if *w > 0.0 { *w } else { 0.0 };
    }
    let full = block.len() / GROUP;
    let (whole, rest) = block.split_at(full * GROUP);
    for (sum, group) in group_sums.iter_mut().zip(whole.chunks_exact(GROUP)) {
        *sum = group_sum(group.try_into().expect("chunks of GROUP"));
    }
    if !rest.is_empty() {
        let mut lanes = [0.0f32; GROUP];
        lanes[..rest.len()].copy_from_slice(rest);
        group_sums[full] = group_sum(&lanes);
    }
}

/// Pairwise: short dependency chains, and one fixed order.
#[inline(always)]
fn group_sum(w: &[f32; GROUP]) -> f32 {
    ((w[0] + w[1]) + (w[2] + w[3])) + ((w[4] + w[5]) + (w[6] + w[7]))
}

fn push_pick(picks: &mut LightPicks, light: usize, draw: u32, weight: f32, merge: bool) {
    let light = light as u32;
    if merge && picks.len > 0 && picks.picks[picks.len - 1].light == light {
        picks.picks[picks.len - 1].weight += weight;
    } else {
        picks.push(LightPick {
            light,
            draw,
            weight,
        });
    }
}

/// Rayshade's EPSILON: a surface less translucent than this is lit from the
/// front only, and a Phong exponent below it has no highlight.
const EPSILON: f32 = 1e-5;

/// A shading point as the selection weights see it: where it is, its normals,
/// its mirror direction and Rayshade's Phong lobe for each side a light may
/// arrive on (the table weighs each lobe's colours by each light's intensity).
#[derive(Clone, Copy, Debug)]
pub struct SelectionPoint {
    pub point: Vec3,
    /// Shading and geometric normals, both facing the incoming ray.
    pub normal: Vec3,
    pub geometric_normal: Vec3,
    /// The incoming ray mirrored about the shading normal.
    pub mirror: Vec3,
    /// Light from the side the normals face.
    pub front: SelectionLobe,
    /// Light from behind (translucency; all zero for an untranslucent surface).
    pub back: SelectionLobe,
}

/// One side's `diffuse × cos θ + specular × cos^exponent α` (Rayshade's
/// `Lighting`), colours scaled by what multiplies them (translucency behind).
#[derive(Clone, Copy, Debug)]
pub struct SelectionLobe {
    pub diffuse: Color,
    pub specular: Color,
    pub exponent: f32,
}

impl SelectionLobe {
    /// The lobe as the weights use it: colours by magnitude (so a channel that
    /// can be non-zero always weighs, whatever its sign) and no highlight
    /// where Rayshade has none (exponent below EPSILON).
    fn normalised(self) -> SelectionLobe {
        let has_highlight = self.exponent >= EPSILON && self.specular.max_component() > 0.0;
        SelectionLobe {
            diffuse: self.diffuse.abs(),
            specular: if has_highlight {
                self.specular.abs()
            } else {
                Color::ZERO
            },
            exponent: if has_highlight { self.exponent } else { 0.0 },
        }
    }
}

impl SelectionPoint {
    /// The point of a surface: `translucency` below EPSILON lights it from
    /// the front only (Rayshade), else `back` is scaled by it.
    pub fn new(
        point: Vec3,
        normal: Vec3,
        geometric_normal: Vec3,
        mirror: Vec3,
        front: SelectionLobe,
        back: SelectionLobe,
        translucency: f32,
    ) -> SelectionPoint {
        let back = if translucency >= EPSILON {
            SelectionLobe {
                diffuse: back.diffuse * translucency,
                specular: back.specular * translucency,
                exponent: back.exponent,
            }
        } else {
            SelectionLobe {
                diffuse: Color::ZERO,
                specular: Color::ZERO,
                exponent: 0.0,
            }
        };
        SelectionPoint {
            point,
            normal,
            geometric_normal,
            mirror,
            front: front.normalised(),
            back: back.normalised(),
        }
    }
}

/// Every light's shading position (or direction) and intensity as a
/// structure of arrays, built once per scene, so the selection weights of all
/// lights at a hit are one branch-free loop the compiler vectorises.
///
/// Point, extended (shaded from the centre), directional and spot lights get
/// their exact unshadowed contribution, up to [`fast_pow_unit`]'s rounding;
/// area lights, whose direction varies across the light, are listed in
/// [`Self::exact_lights`] for the caller to weigh exactly.
#[derive(Clone, Debug, Default)]
pub struct LightSelectionTable {
    /// Position of a positional light; unit direction toward a directional one.
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// 1 for a positional light, 0 for a directional one: the direction to
    /// the light is `(x, y, z) − positional × point`.
    positional: Vec<f32>,
    red: Vec<f32>,
    green: Vec<f32>,
    blue: Vec<f32>,
    /// Spot lights: 1 for a spot (0 otherwise), its unit axis, exponent and
    /// the cosines where its soft edge starts and ends (−2, −1 for none).
    spot: Vec<f32>,
    axis_x: Vec<f32>,
    axis_y: Vec<f32>,
    axis_z: Vec<f32>,
    spot_exponent: Vec<f32>,
    edge_outer: Vec<f32>,
    edge_inner: Vec<f32>,
    has_spots: bool,
    exact: Vec<u32>,
}

impl LightSelectionTable {
    pub fn new(lights: &[Light]) -> LightSelectionTable {
        let mut table = LightSelectionTable::default();
        for (i, light) in lights.iter().enumerate() {
            let (position, positional, intensity) = match &light.shape {
                LightShape::Point(l) => (l.position, 1.0, light.intensity),
                LightShape::Extended(l) => (l.center, 1.0, light.intensity),
                LightShape::Directional(l) => (l.direction, 0.0, light.intensity),
                LightShape::Spot(l) => (l.position, 1.0, light.intensity),
                LightShape::Area(_) => {
                    // Its slot weighs 0 until the caller overwrites it.
                    table.exact.push(i as u32);
                    (Vec3::ZERO, 0.0, Color::ZERO)
                }
            };
            table.x.push(position.x);
            table.y.push(position.y);
            table.z.push(position.z);
            table.positional.push(positional);
            table.red.push(intensity.x);
            table.green.push(intensity.y);
            table.blue.push(intensity.z);
            let (spot, axis, exponent, (outer, inner)) = match &light.shape {
                LightShape::Spot(l) => (
                    1.0,
                    l.axis,
                    l.exponent,
                    // Rayshade ramps only when the inner angle is under 90°.
                    l.cos_cone
                        .filter(|&(cos_inner, _)| cos_inner > 0.0)
                        .map_or((-2.0, -1.0), |(cos_inner, cos_outer)| {
                            (cos_outer, cos_inner)
                        }),
                ),
                _ => (0.0, Vec3::ZERO, 0.0, (-2.0, -1.0)),
            };
            table.has_spots |= spot > 0.0;
            table.spot.push(spot);
            table.axis_x.push(axis.x);
            table.axis_y.push(axis.y);
            table.axis_z.push(axis.z);
            table.spot_exponent.push(exponent);
            table.edge_outer.push(outer);
            table.edge_inner.push(inner);
        }
        table
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Indices (ascending) of the lights whose weight [`Self::fill_weights`]
    /// leaves at 0 for the caller to compute exactly (area lights).
    pub fn exact_lights(&self) -> &[u32] {
        &self.exact
    }

    /// The selection weights of lights `start..start + out.len()` at `at`:
    /// the channel sum of `intensity × (diffuse cos θ + specular cos^e α)` for
    /// the side each light arrives on (Rayshade's model, as the integrator
    /// shades), 0 where it cannot light the point. A highlight that is
    /// positive is weighed at least 2⁻¹⁰⁰ of its specular colour, so a light
    /// that can contribute is never left out.
    pub fn fill_weights(&self, at: &SelectionPoint, start: usize, out: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            unsafe { self.fill_weights_avx2(at, start, out) };
            return;
        }
        self.fill_weights_portable(at, start, out);
    }

    /// The same loop compiled for 8 lanes. Without FMA (never enabled here,
    /// and Rust never fuses a multiply and an add by itself) every lane
    /// rounds as the portable loop does: the same bits on any x86-64.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_weights_avx2(&self, at: &SelectionPoint, start: usize, out: &mut [f32]) {
        self.fill_weights_portable(at, start, out);
    }

    #[inline(always)]
    fn fill_weights_portable(&self, at: &SelectionPoint, start: usize, out: &mut [f32]) {
        let end = start + out.len();
        let has_highlights =
            at.front.specular.max_component() > 0.0 || at.back.specular.max_component() > 0.0;
        // A matte surface skips the highlight's logarithm and exponential.
        if has_highlights {
            self.fill::<true>(at, start..end, out);
        } else {
            self.fill::<false>(at, start..end, out);
        }
        if self.has_spots {
            self.attenuate_spots(at, start..end, out);
        }
    }

    /// Scales the spots' weights by their attenuation toward the point
    /// (`SpotLight::attenuation`, with [`fast_pow_unit`] for its power: positive
    /// wherever the true one is, 0 outside the cone).
    #[inline(always)]
    fn attenuate_spots(&self, at: &SelectionPoint, range: std::ops::Range<usize>, out: &mut [f32]) {
        let p = at.point;
        let spots = self.x[range.clone()]
            .iter()
            .zip(&self.y[range.clone()])
            .zip(&self.z[range.clone()])
            .zip(&self.spot[range.clone()])
            .zip(&self.axis_x[range.clone()])
            .zip(&self.axis_y[range.clone()])
            .zip(&self.axis_z[range.clone()])
            .zip(&self.spot_exponent[range.clone()])
            .zip(&self.edge_outer[range.clone()])
            .zip(&self.edge_inner[range]);
        for (w, (((((((((&x, &y), &z), &spot), &ax), &ay), &az), &e), &outer), &inner)) in
            out.iter_mut().zip(spots)
        {
            // Light leaves the spot along (p − position), unnormalised here.
            let (dx, dy, dz) = (p.x - x, p.y - y, p.z - z);
            let len_sq = dx * dx + dy * dy + dz * dz;
            let at_light = len_sq <= 0.0;
            let inv = if at_light { 0.0 } else { 1.0 / len_sq.sqrt() };
            // At the light itself the direction to it is +Z, so it leaves along −Z.
            let cos = if at_light {
                -az
            } else {
                (dx * ax + dy * ay + dz * az) * inv
            };
            let power = if cos > 0.0 {
                fast_pow_unit(cos, e)
            } else {
                0.0
            };
            // `smooth_ramp`'s cubic, the same operations.
            let s = (cos - outer) / (inner - outer);
            let ramp = if cos <= outer {
                0.0
            } else if cos >= inner {
                1.0
            } else {
                (3.0 - 2.0 * s) * s * s
            };
            let attenuation = if spot > 0.0 { power * ramp } else { 1.0 };
            *w *= attenuation;
        }
    }

    #[inline(always)]
    fn fill<const HIGHLIGHTS: bool>(
        &self,
        at: &SelectionPoint,
        range: std::ops::Range<usize>,
        out: &mut [f32],
    ) {
        let (p, n, gn, m) = (at.point, at.normal, at.geometric_normal, at.mirror);
        let (front, back) = (at.front, at.back);
        let lights = self.x[range.clone()]
            .iter()
            .zip(&self.y[range.clone()])
            .zip(&self.z[range.clone()])
            .zip(&self.positional[range.clone()])
            .zip(&self.red[range.clone()])
            .zip(&self.green[range.clone()])
            .zip(&self.blue[range]);
        for (w, ((((((&x, &y), &z), &positional), &r), &g), &b)) in out.iter_mut().zip(lights) {
            let dx = x - positional * p.x;
            let dy = y - positional * p.y;
            let dz = z - positional * p.z;
            let len_sq = dx * dx + dy * dy + dz * dz;
            // A point on the light itself looks up +Z (as `direction_and_distance`).
            let at_light = len_sq <= 0.0;
            let inv = if at_light { 0.0 } else { 1.0 / len_sq.sqrt() };
            let (dx, dy, dz) = (dx * inv, dy * inv, if at_light { 1.0 } else { dz * inv });
            let cos_shading = dx * n.x + dy * n.y + dz * n.z;
            let cos_geometric = dx * gn.x + dy * gn.y + dz * gn.z;
            // Where the shading normal turns away but the true surface faces the
            // light, the true surface is trusted (as `ShadingFrame::facing`).
            let cos_theta = if cos_shading <= 0.0 && cos_geometric > 0.0 {
                cos_geometric
            } else {
                cos_shading
            };
            let lit_front = cos_theta > 0.0;
            let lobe_diffuse = if lit_front {
                front.diffuse
            } else {
                back.diffuse
            };
            let diffuse = r * lobe_diffuse.x + g * lobe_diffuse.y + b * lobe_diffuse.z;
            let mut weight = diffuse * cos_theta.abs();
            if HIGHLIGHTS {
                let cos_mirror = dx * m.x + dy * m.y + dz * m.z;
                let cos_alpha = if lit_front { cos_mirror } else { -cos_mirror };
                let lobe = if lit_front { front } else { back };
                let specular = r * lobe.specular.x + g * lobe.specular.y + b * lobe.specular.z;
                let highlight = if cos_alpha > 0.0 {
                    fast_pow_unit(cos_alpha, lobe.exponent)
                } else {
                    0.0
                };
                weight += specular * highlight;
            }
            *w = weight;
        }
    }
}

/// `x^e` for `x` ∈ (0, 1] and `e` ≥ 0, as `2^(e·log2 x)` by bit manipulation
/// and short series (no libm call, so loops over it vectorise): log2 to
/// about 1e-7 plus f32 rounding, 2^y to 3e-6 (a relative error of about
/// 1e-4 at e = 200). Clamped below at
/// 2⁻¹⁰⁰ so it is positive wherever the true power is (a selection weight
/// must not vanish where the light can still add something).
#[inline(always)]
pub fn fast_pow_unit(x: f32, e: f32) -> f32 {
    // A normal number, so the exponent bits are log2's integer part.
    let x = if x > f32::MIN_POSITIVE {
        x
    } else {
        f32::MIN_POSITIVE
    };
    let bits = x.to_bits();
    let exponent = ((bits >> 23) as i32 - 127) as f32;
    let mantissa = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000); // [1, 2)
                                                                       // Centre the mantissa on 1, in [√½, √2), so t below is small (and a
                                                                       // cosine near 1 keeps its digits: no −1 + 0.999 cancellation).
    let high = mantissa > std::f32::consts::SQRT_2;
    let mantissa = if high { mantissa * 0.5 } else { mantissa };
    let exponent = if high { exponent + 1.0 } else { exponent };
    // log2 m = (2/ln 2)·atanh t with t = (m − 1)/(m + 1) ∈ [−0.172, 0.172]:
    // the odd series t + t³/3 + t⁵/5 + t⁷/7 leaves < |t|⁹/9·(2/ln 2) ≈ 4e-8.
    let t = (mantissa - 1.0) / (mantissa + 1.0);
    let t2 = t * t;
    let series = t * (1.0 + t2 * (1.0 / 3.0 + t2 * (1.0 / 5.0 + t2 * (1.0 / 7.0))));
    let log2 = exponent + series * (2.0 * std::f32::consts::LOG2_E);
    let y = e * log2;
    let y = y.clamp(-100.0, 0.0);
    // 2^y = 2^i · 2^f with i = round(y) ∈ [−100, 0] and f = y − i ∈
    // [−1/2, 1/2]: e^(f ln 2) by Taylor to f⁵ (remainder < 0.35⁶/720 ≈
    // 2.5e-6). Adding 1.5·2²³ rounds y to an integer held in the low mantissa
    // bits (float and integer lane operations only: no saturating cast, so
    // the loop stays vectorised).
    const ROUNDER: f32 = 12_582_912.0;
    let shifted = y + ROUNDER;
    let i = shifted.to_bits() as i32 - ROUNDER.to_bits() as i32;
    let f = (y - (shifted - ROUNDER)) * std::f32::consts::LN_2;
    let poly = 1.0 + f * (1.0 + f * (0.5 + f * (1.0 / 6.0 + f * (1.0 / 24.0 + f * (1.0 / 120.0)))));
    let scale = f32::from_bits(((i + 127) as u32) << 23);
    poly * scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2::pooled_chi2;
    use crate::sampling::rng::{hash2, unit_f32};

    fn weights() -> Vec<f32> {
        // Spread over four orders of magnitude, with zeros among them.
        (0..40)
            .map(|i| {
                if i % 7 == 3 {
                    0.0
                } else {
                    0.01 + ((i * 37 % 11) as f32).powi(3)
                }
            })
            .collect()
    }

    /// Histogram of the lights drawn over `trials` uniform numbers, each pick's
    /// draw count recovered from its weight.
    fn histogram(w: &[f32], draws: u32, trials: u32, merge: bool) -> Vec<f64> {
        let total: f32 = w.iter().sum();
        let mut counts = vec![0.0f64; w.len()];
        for t in 0..trials {
            let u = unit_f32(hash2(t, 77));
            let picks = draw_lights(w.len(), draws, u, |i| w[i], |_| merge);
            let mut n = 0;
            for p in picks.as_slice() {
                let per_draw = total / (draws as f32 * w[p.light as usize]);
                let times = (p.weight / per_draw).round();
                assert!((p.weight / per_draw - times).abs() < 1e-3);
                counts[p.light as usize] += times as f64;
                n += times as u32;
            }
            assert_eq!(n, draws, "every draw is accounted for");
        }
        counts
    }

    #[test]
    fn draws_follow_the_weights_chi_square() {
        let w = weights();
        let total: f64 = w.iter().map(|&x| x as f64).sum();
        for (draws, merge) in [(1u32, false), (3, true), (8, false)] {
            let trials = 20_000;
            let observed = histogram(&w, draws, trials, merge);
            let expected: Vec<f64> = w
                .iter()
                .map(|&x| x as f64 / total * (trials * draws) as f64)
                .collect();
            let outcome = pooled_chi2(&observed, &expected, 5.0);
            assert_eq!(
                outcome.hits_where_none_expected, 0.0,
                "zero-weight light drawn"
            );
            // Systematic sampling has less spread than multinomial draws, so a
            // correct pmf passes easily; a wrong one (e.g. uniform) fails by far.
            assert!(outcome.p_value > 1e-3, "K={draws}: {outcome:?}");
        }
    }

    #[test]
    fn a_uniform_pmf_would_fail_the_same_test() {
        // The test above can fail: against the uniform distribution it does.
        let w = weights();
        let trials = 20_000;
        let observed = histogram(&w, 1, trials, false);
        let expected = vec![trials as f64 / w.len() as f64; w.len()];
        assert!(pooled_chi2(&observed, &expected, 5.0).p_value < 1e-6);
    }

    #[test]
    fn estimator_is_exact_for_a_proportional_integrand() {
        // f ∝ weight: every draw gives Σf exactly (zero variance), whatever u.
        let w = weights();
        let f: Vec<f32> = w.iter().map(|x| 2.5 * x).collect();
        let sum: f32 = f.iter().sum();
        for t in 0..100 {
            let u = unit_f32(hash2(t, 5));
            let picks = draw_lights(w.len(), 3, u, |i| w[i], |_| true);
            let est: f32 = picks
                .as_slice()
                .iter()
                .map(|p| f[p.light as usize] * p.weight)
                .sum();
            assert!((est - sum).abs() < 1e-3 * sum, "{est} vs {sum}");
        }
    }

    #[test]
    fn heavy_lights_are_drawn_on_every_sample() {
        // pmf 0.75 with K = 4: drawn exactly 3 times per sample, never 2 or 4.
        let w = [3.0f32, 0.5, 0.5];
        for t in 0..200 {
            let u = unit_f32(hash2(t, 9));
            let picks = draw_lights(3, 4, u, |i| w[i], |_| true);
            let heavy: f32 = picks
                .as_slice()
                .iter()
                .filter(|p| p.light == 0)
                .map(|p| p.weight)
                .sum();
            // 3 draws × total/(K·w) = 3 × 4/(4·3) = 1.
            assert!((heavy - 1.0).abs() < 1e-5, "{heavy}");
        }
    }

    #[test]
    fn streaming_beyond_the_buffer_draws_the_same_lights() {
        // Same weights for the first lights, padded with zeros past the buffer:
        // the streamed path must pick exactly what the buffered path picks.
        let n = MAX_BUFFERED_LIGHTS + 50;
        let w: Vec<f32> = (0..n)
            .map(|i| if i < 100 { 1.0 + (i % 5) as f32 } else { 0.0 })
            .collect();
        for t in 0..50 {
            let u = unit_f32(hash2(t, 3));
            let streamed = draw_lights(n, 5, u, |i| w[i], |_| false);
            let buffered = draw_lights(100, 5, u, |i| w[i], |_| false);
            assert_eq!(streamed.as_slice(), buffered.as_slice());
        }
    }

    #[test]
    fn no_light_is_drawn_where_none_contributes() {
        let picks = draw_lights(5, 4, 0.3, |_| 0.0, |_| true);
        assert!(picks.as_slice().is_empty() && !picks.overflowed);
        let picks = draw_lights(2, 1, 0.3, |_| f32::MAX, |_| true);
        assert!(picks.overflowed);
    }

    #[test]
    fn automatic_mode_samples_only_many_lights() {
        assert_eq!(
            LightSamples::Automatic.draws_for(AUTO_LIGHT_THRESHOLD),
            None
        );
        assert_eq!(
            LightSamples::Automatic.draws_for(100),
            Some(AUTO_LIGHT_SAMPLES)
        );
        assert_eq!(LightSamples::from_count(0).draws_for(100), None);
        assert_eq!(LightSamples::from_count(2).draws_for(3), Some(2));
        assert_eq!(LightSamples::from_count(3).draws_for(3), None);
        assert_eq!(
            LightSamples::from_count(1000),
            LightSamples::Draw(MAX_LIGHT_SAMPLES)
        );
    }

    #[test]
    fn fast_pow_tracks_powf_and_stays_positive() {
        for xi in 1..=400 {
            // Cosines from 1e-6 to 1, denser near 1 where highlights live.
            let x = if xi <= 200 {
                10f64.powf(-6.0 + 6.0 * xi as f64 / 200.0) as f32
            } else {
                1.0 - (xi - 200) as f32 / 201.0 * 0.2
            };
            for e in [
                0.0f32, 1e-3, 0.5, 1.0, 3.0, 10.0, 30.0, 100.0, 200.0, 5000.0,
            ] {
                let exact = (x as f64).powf(e as f64);
                let fast = fast_pow_unit(x, e) as f64;
                assert!(fast > 0.0, "x={x} e={e}: must stay positive");
                if exact > 2f64.powi(-99) {
                    // log2 to f32 rounding of |log2 x| ≤ 20 (2e-6), times
                    // e·ln 2, plus the exponential's own 3e-6.
                    let tolerance = 2e-6 * 0.7 * (e as f64).max(1.0) + 1e-5;
                    assert!(
                        (fast / exact - 1.0).abs() < tolerance,
                        "x={x} e={e}: {fast} vs {exact}"
                    );
                } else {
                    // Clamped: bounded below by 2^-100, never far above it.
                    assert!(fast >= 2f64.powi(-100) * 0.999 && fast < 2f64.powi(-98));
                }
            }
        }
        assert_eq!(fast_pow_unit(1.0, 37.0), 1.0);
    }

    use crate::scene::description::{LightDesc, LightKind};
    use crate::SourceLocation;

    fn light_of(color: Color, kind: LightKind) -> Light {
        Light::from_desc(&LightDesc {
            color,
            kind,
            casts_shadows: true,
            location: SourceLocation::new("t.ray", 1, 1),
        })
        .unwrap()
    }

    /// An independent scalar reference of Rayshade's unshadowed shading, in
    /// f64: the channel sum of I·(kd cos θ + ks cos^e α) on the lit side.
    fn reference_weight(at: &SelectionPoint, to_light: Vec3, intensity: Color) -> f64 {
        let d = to_light.normalize();
        let dot = |a: Vec3, b: Vec3| {
            a.x as f64 * b.x as f64 + a.y as f64 * b.y as f64 + a.z as f64 * b.z as f64
        };
        let mut cos = dot(d, at.normal);
        if cos <= 0.0 && dot(d, at.geometric_normal) > 0.0 {
            cos = dot(d, at.geometric_normal);
        }
        let (lobe, cos, cos_alpha) = if cos > 0.0 {
            (at.front, cos, dot(d, at.mirror))
        } else {
            (at.back, -cos, -dot(d, at.mirror))
        };
        let sum = |c: Color| dot(c.mul_elem(intensity), Vec3::ONE);
        let mut w = sum(lobe.diffuse) * cos;
        if cos_alpha > 0.0 && lobe.exponent > 0.0 {
            w += sum(lobe.specular) * cos_alpha.powf(lobe.exponent as f64);
        }
        w
    }

    fn some_points() -> Vec<SelectionPoint> {
        let mut points = Vec::new();
        for t in 0..40u32 {
            let r = |k: u32| unit_f32(hash2(t, k));
            let p = Vec3::new(r(1) * 4.0 - 2.0, r(2) * 4.0 - 2.0, r(3) - 0.5);
            // A shading normal tilted off the geometric one on odd points.
            let gn = Vec3::new(r(4) - 0.5, r(5) - 0.5, 1.0).normalize();
            let n = if t % 2 == 1 {
                (gn + Vec3::new(0.4 * r(6) - 0.2, 0.4 * r(7) - 0.2, 0.0)).normalize()
            } else {
                gn
            };
            let incoming = Vec3::new(r(8) - 0.5, r(9) - 0.5, -1.0).normalize();
            let mirror = incoming + n * (2.0 * -incoming.dot(n));
            let front = SelectionLobe {
                diffuse: Color::new(0.8, 0.1 * (t % 3) as f32, 0.3),
                specular: Color::splat(if t % 4 == 0 { 0.0 } else { 0.5 }),
                exponent: [1.0, 30.0, 200.0, 7.5][(t % 4) as usize],
            };
            let back = SelectionLobe {
                diffuse: Color::new(0.2, 0.6, 0.1),
                specular: Color::splat(0.7),
                exponent: 12.0,
            };
            let translucency = if t % 3 == 0 { 0.0 } else { 0.6 };
            points.push(SelectionPoint::new(
                p,
                n,
                gn,
                mirror,
                front,
                back,
                translucency,
            ));
        }
        points
    }

    fn some_lights() -> Vec<Light> {
        let mut lights = Vec::new();
        for j in 0..37u32 {
            let r = |k: u32| unit_f32(hash2(j, 100 + k));
            let colour = Color::new(r(1), r(2), r(3)) * 0.1;
            let position = Vec3::new(r(4) * 10.0 - 5.0, r(5) * 10.0 - 5.0, r(6) * 8.0 - 2.0);
            let kind = match j % 5 {
                0 | 1 => LightKind::Point { position },
                2 => LightKind::Extended {
                    position,
                    radius: 0.5,
                },
                3 => LightKind::Directional {
                    direction: position,
                },
                _ if j % 3 != 0 => LightKind::Spot {
                    position,
                    target: Vec3::new(r(7) - 0.5, r(8) - 0.5, 0.0) * 3.0,
                    exponent: [3.0, 0.0, 40.0][(j % 3) as usize],
                    cone: (j % 2 == 0).then_some((10.0 + 20.0 * r(9), 35.0 + 20.0 * r(10))),
                },
                _ => LightKind::Area {
                    corner: position,
                    u_edge: Vec3::X,
                    u_samples: 2,
                    v_edge: Vec3::Y,
                    v_samples: 2,
                },
            };
            lights.push(light_of(colour, kind));
        }
        lights
    }

    #[test]
    fn table_weights_are_the_unshadowed_contribution() {
        let lights = some_lights();
        let table = LightSelectionTable::new(&lights);
        assert_eq!(table.len(), lights.len());
        let mut checked = [0usize; 4];
        for at in some_points() {
            let mut w = vec![f32::NAN; lights.len()];
            table.fill_weights(&at, 0, &mut w);
            for (i, light) in lights.iter().enumerate() {
                let mut attenuation = 1.0;
                let (to_light, slot) = match &light.shape {
                    LightShape::Point(l) => (l.position - at.point, 0),
                    LightShape::Extended(l) => (l.center - at.point, 0),
                    LightShape::Directional(l) => (l.direction, 1),
                    LightShape::Spot(l) => {
                        // The light's own (libm) attenuation.
                        attenuation = l.attenuation((at.point - l.position).normalize()) as f64;
                        (l.position - at.point, 2)
                    }
                    _ => {
                        assert!(table.exact_lights().contains(&(i as u32)));
                        assert_eq!(w[i], 0.0, "left for the exact estimate");
                        checked[3] += 1;
                        continue;
                    }
                };
                let expected = attenuation * reference_weight(&at, to_light, light.intensity);
                let got = w[i] as f64;
                assert!(
                    (got - expected).abs() <= 2e-3 * expected + 1e-9,
                    "light {i}: {got} vs {expected}"
                );
                // Positive exactly where the light can contribute.
                assert_eq!(got > 0.0, expected > 0.0, "light {i}");
                checked[slot] += 1;
            }
        }
        assert!(checked.iter().all(|&c| c > 50), "{checked:?}");
        assert_eq!(table.exact_lights().len() * some_points().len(), checked[3]);
    }

    #[test]
    fn a_block_weighs_as_the_whole_table_does() {
        // Weights of lights 10..30 alone are the same bits as in a full fill,
        // whichever code path (vector width) runs.
        let lights = some_lights();
        let table = LightSelectionTable::new(&lights);
        for at in some_points() {
            let mut all = vec![0.0; lights.len()];
            table.fill_weights(&at, 0, &mut all);
            let mut part = vec![0.0; 20];
            table.fill_weights(&at, 10, &mut part);
            assert_eq!(&all[10..30], &part[..]);
            let mut portable = vec![0.0; lights.len()];
            table.fill_weights_portable(&at, 0, &mut portable);
            assert_eq!(all, portable, "the wide loop rounds as the portable one");
        }
    }

    #[test]
    fn streamed_and_grouped_draws_follow_the_weights_chi_square() {
        // Past the stack buffer (streamed in blocks), with whole groups of
        // zeros, and groups split by the block boundary.
        let n = MAX_BUFFERED_LIGHTS + 45;
        let w: Vec<f32> = (0..n)
            .map(|i| match i {
                16..=31 => 0.0,
                _ if i % 13 == 5 => 0.0,
                _ => 0.05 + ((i * 29 % 17) as f32).powi(2),
            })
            .collect();
        let total: f64 = w.iter().map(|&x| x as f64).sum();
        for draws in [1u32, 4] {
            let trials = 40_000;
            let mut observed = vec![0.0f64; n];
            for t in 0..trials {
                let u = unit_f32(hash2(t, 1234));
                let picks = draw_lights_in_blocks(
                    n,
                    draws,
                    u,
                    |start, out| {
                        for (o, x) in out.iter_mut().enumerate() {
                            *x = w[start + o];
                        }
                    },
                    |_| false,
                );
                assert_eq!(picks.as_slice().len(), draws as usize);
                for p in picks.as_slice() {
                    observed[p.light as usize] += 1.0;
                    let expected_weight = total as f32 / (draws as f32 * w[p.light as usize]);
                    assert!((p.weight / expected_weight - 1.0).abs() < 1e-3);
                }
            }
            let expected: Vec<f64> = w
                .iter()
                .map(|&x| x as f64 / total * (trials * draws) as f64)
                .collect();
            let outcome = pooled_chi2(&observed, &expected, 5.0);
            assert_eq!(outcome.hits_where_none_expected, 0.0);
            assert!(outcome.p_value > 1e-3, "K={draws}: {outcome:?}");
        }
    }

    #[test]
    fn every_target_is_drawn_even_at_the_ends_of_the_cdf() {
        // u at 0 and just below 1, single light at either end of the list.
        for (w, light) in [([0.0f32, 0.0, 0.0, 2.0], 3u32), ([2.0, 0.0, 0.0, 0.0], 0)] {
            for u in [0.0f32, 0.5, 1.0 - f32::EPSILON] {
                let picks = draw_lights(4, 3, u, |i| w[i], |_| false);
                assert_eq!(picks.as_slice().len(), 3);
                assert!(picks.as_slice().iter().all(|p| p.light == light));
                let weight: f32 = picks.as_slice().iter().map(|p| p.weight).sum();
                assert!((weight - 1.0).abs() < 1e-6);
            }
        }
    }
}
