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

use crate::math::Color;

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
// The index is the light's number (for `weight`, `merge` and the picks), not
// only a position in the buffer.
#[allow(clippy::needless_range_loop)]
pub fn draw_lights(
    count: usize,
    draws: u32,
    u: f32,
    mut weight: impl FnMut(usize) -> f32,
    merge: impl Fn(usize) -> bool,
) -> LightPicks {
    let draws = draws.clamp(1, MAX_LIGHT_SAMPLES);
    let mut picks = LightPicks {
        picks: [LightPick::default(); MAX_LIGHT_SAMPLES as usize],
        len: 0,
        overflowed: false,
    };
    let mut buffer = [0.0f32; MAX_BUFFERED_LIGHTS];
    let buffered = count <= MAX_BUFFERED_LIGHTS;
    let mut total = 0.0f32;
    for i in 0..count {
        let w = weight(i);
        if buffered {
            buffer[i] = w;
        }
        total += w;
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
    let mut cumulative = 0.0f32;
    let mut last_positive = None;
    for i in 0..count {
        let w = if buffered { buffer[i] } else { weight(i) };
        if w <= 0.0 {
            continue;
        }
        last_positive = Some((i, w));
        cumulative += w;
        while next < draws && target(next) < cumulative {
            push_pick(&mut picks, i, next, total / (k * w), merge(i));
            next += 1;
        }
        if next == draws {
            return picks;
        }
    }
    // Rounding left the last targets just beyond the final cumulative sum:
    // they belong to the last light that can be drawn.
    if let Some((i, w)) = last_positive {
        let per_draw = total / (k * w);
        while next < draws {
            push_pick(&mut picks, i, next, per_draw, merge(i));
            next += 1;
        }
    }
    picks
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
}
