//! Rayshade's blob (`blob.c`): metaballs. Each ball `i` has a centre `c_i`, a
//! radius of influence `r_i` and a strength `s_i`, and a density
//!
//! ```text
//! d_i(p) = s_i (1 - |p - c_i|² / r_i²)²    for |p - c_i| < r_i, else 0
//! ```
//!
//! (Rayshade's `c4 R⁴ + c2 R² + c0` with `c4 = s/r⁴`, `c2 = -2s/r²`, `c0 = s`:
//! zero with zero slope at `r_i`, so the sum is smooth). The surface is where
//! the summed density equals the threshold `T`; inside is where it exceeds it.
//!
//! Along a ray each density is a quartic in `t` inside the ball's sphere of
//! influence, so the sum is a piecewise quartic whose pieces end where the ray
//! enters or leaves a sphere. Intersection walks the pieces in order and finds
//! the first root of `sum - T` on each by isolating roots through derivatives
//! (the quadratic's roots split the cubic into monotonic pieces, the cubic's
//! split the quartic), then bisecting each sign change — all in `f64`, with each
//! piece's polynomial expanded about the piece's start so the coefficients stay
//! small. A ray that only touches the surface (a double root) is found when the
//! field's local maximum along the ray reaches `T` to within rounding of the
//! `f64` polynomial (about 1e-12 of the strengths); thinner parts are missed.
//!
//! Cost: O(n log n) per ray for the n balls it meets (their spheres' ends,
//! sorted); a piece covered by few balls sums them afresh, one covered by
//! many updates a running sum as balls enter and leave. No allocation per
//! ray: the walk's lists are reused by each thread.
//!
//! Normals: outward, `-∇(sum of densities)`. Texture coordinates: none (zero),
//! as in Rayshade, which gives blobs no `uv` method.

use super::{check_finite, pad_bounds, GeometryError, HitGeometry, ShapeHit};
use crate::math::{Aabb, Ray, Vec2, Vec3};
use crate::scene::description::Metaball;

#[derive(Clone, Debug)]
pub struct Blob {
    threshold: f64,
    balls: Vec<Ball>,
    bounds: Aabb,
}

/// A metaball with its density's coefficients in `U = |p - c|²`:
/// `d(U) = c4 U² + c2 U + c0` for `U < radius_sq`.
#[derive(Clone, Copy, Debug)]
struct Ball {
    center: [f64; 3],
    radius_sq: f64,
    c0: f64,
    c2: f64,
    c4: f64,
}

impl Ball {
    /// The density along the ray `p + s dir` as ascending coefficients in `s`.
    fn polynomial(&self, p: [f64; 3], dir: [f64; 3], a2: f64) -> [f64; 5] {
        let q = sub(p, self.center);
        let (a1, a0) = (dot(q, dir), dot(q, q));
        // U(s) = a2 s² + 2 a1 s + a0; d = c4 U² + c2 U + c0.
        let (c0, c2, c4) = (self.c0, self.c2, self.c4);
        [
            (c4 * a0 + c2) * a0 + c0,
            2.0 * a1 * (2.0 * c4 * a0 + c2),
            c4 * (4.0 * a1 * a1 + 2.0 * a2 * a0) + c2 * a2,
            4.0 * c4 * a2 * a1,
            c4 * a2 * a2,
        ]
    }
}

/// Pieces covered by at most this many balls sum their balls afresh, in the
/// balls' order; above it a running sum is updated as balls enter and leave
/// (Rayshade's way), so that a ray through n overlapping balls costs
/// O(n log n), not O(n²) (100 000 coincident balls took minutes at 8×8).
const EXACT_SUM_BALLS: usize = 32;

/// A ray's walk through a blob: reused by each thread, ray after ray.
#[derive(Default)]
struct Walk {
    /// Where the ray enters (`true`) and leaves each ball's sphere, in order.
    events: Vec<(f64, u32, bool)>,
    /// The balls covering the current piece, in no order.
    active: Vec<u32>,
    /// Each active ball's place in `active`.
    slot: Vec<u32>,
}

impl Walk {
    fn start(&mut self, balls: usize) {
        self.events.clear();
        self.active.clear();
        if self.slot.len() < balls {
            self.slot.resize(balls, 0);
        }
    }

    fn enter(&mut self, ball: u32) {
        self.slot[ball as usize] = self.active.len() as u32;
        self.active.push(ball);
    }

    fn leave(&mut self, ball: u32) {
        let place = self.slot[ball as usize] as usize;
        self.active.swap_remove(place);
        if let Some(&moved) = self.active.get(place) {
            self.slot[moved as usize] = place as u32;
        }
    }
}

thread_local! {
    static WALK: std::cell::RefCell<Walk> = std::cell::RefCell::new(Walk::default());
}

/// A ray in `f64`: `origin + t dir`.
struct Line {
    origin: [f64; 3],
    dir: [f64; 3],
}

impl Line {
    fn at(&self, t: f64) -> [f64; 3] {
        [
            self.origin[0] + t * self.dir[0],
            self.origin[1] + t * self.dir[1],
            self.origin[2] + t * self.dir[2],
        ]
    }
}

/// `a + sign b`, coefficient by coefficient.
fn add(mut a: [f64; 5], sign: f64, b: [f64; 5]) -> [f64; 5] {
    for (a, b) in a.iter_mut().zip(b) {
        *a += sign * b;
    }
    a
}

/// The polynomial `k(s + d)`, by Horner's Taylor shift.
fn shifted(mut k: [f64; 5], d: f64) -> [f64; 5] {
    for i in 0..4 {
        for j in (i..4).rev() {
            k[j] += d * k[j + 1];
        }
    }
    k
}

impl Blob {
    pub fn new(threshold: f32, metaballs: &[Metaball]) -> Result<Blob, GeometryError> {
        if !threshold.is_finite() {
            return Err(GeometryError::NonFinite);
        }
        if metaballs.is_empty() {
            return Err(GeometryError::Degenerate("blob without metaballs"));
        }
        if threshold <= 0.0 {
            return Err(GeometryError::Degenerate(
                "blob threshold is not positive (no surface)",
            ));
        }
        let mut balls = Vec::with_capacity(metaballs.len());
        let mut bounds = Aabb::EMPTY;
        for m in metaballs {
            check_finite(m.center)?;
            if !m.strength.is_finite() {
                return Err(GeometryError::NonFinite);
            }
            super::check_radius(m.radius)?;
            // Rayshade refuses non-positive strengths ("degenerate metaball").
            if m.strength <= 0.0 {
                return Err(GeometryError::Degenerate(
                    "metaball with a strength that is not positive",
                ));
            }
            let (s, r_sq) = (m.strength as f64, m.radius as f64 * m.radius as f64);
            balls.push(Ball {
                center: [m.center.x as f64, m.center.y as f64, m.center.z as f64],
                radius_sq: r_sq,
                c0: s,
                c2: -2.0 * s / r_sq,
                c4: s / (r_sq * r_sq),
            });
            let extent = Vec3::splat(m.radius);
            bounds = bounds.union(Aabb::new(m.center - extent, m.center + extent));
        }
        let blob = Blob {
            threshold: threshold as f64,
            balls,
            bounds: pad_bounds(bounds),
        };
        super::check_bounds(blob.bounds)?;
        Ok(blob)
    }

    /// The summed density at `p`, and its gradient.
    fn field_and_gradient(&self, p: [f64; 3]) -> (f64, [f64; 3]) {
        let mut value = 0.0;
        let mut gradient = [0.0; 3];
        for ball in &self.balls {
            let q = sub(p, ball.center);
            let u = dot(q, q);
            if u < ball.radius_sq {
                value += (ball.c4 * u + ball.c2) * u + ball.c0;
                // dd/dp = d'(U) · 2q.
                let slope = 2.0 * (2.0 * ball.c4 * u + ball.c2);
                for k in 0..3 {
                    gradient[k] += slope * q[k];
                }
            }
        }
        (value, gradient)
    }

    /// Where the ray is inside the ball's sphere of influence, `(enter, leave)`.
    fn influence(ball: &Ball, origin: [f64; 3], dir: [f64; 3], a2: f64) -> Option<(f64, f64)> {
        let q = sub(origin, ball.center);
        let b = dot(q, dir) / a2;
        let disc = b * b - (dot(q, q) - ball.radius_sq) / a2;
        // A tangent ray (one root) sees zero density: skip it, as Rayshade does.
        if disc <= 0.0 {
            return None;
        }
        let root = disc.sqrt();
        Some((-b - root, -b + root))
    }

    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        self.intersect_summing_exactly_up_to(ray, t_min, t_max, EXACT_SUM_BALLS)
    }

    /// [`Blob::intersect`], summing each piece's polynomial afresh while at
    /// most `exact_up_to` balls cover it, else by updating a running sum.
    fn intersect_summing_exactly_up_to(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        exact_up_to: usize,
    ) -> Option<ShapeHit> {
        let line = Line {
            origin: [
                ray.origin.x as f64,
                ray.origin.y as f64,
                ray.origin.z as f64,
            ],
            dir: [ray.dir.x as f64, ray.dir.y as f64, ray.dir.z as f64],
        };
        let (t_min, t_max) = (t_min as f64, t_max as f64);
        WALK.with(|walk| {
            // A fresh walk only if this thread's is in use (never, today).
            let mut owned = Walk::default();
            let mut borrowed = walk.try_borrow_mut();
            let walk = match borrowed.as_deref_mut() {
                Ok(walk) => walk,
                Err(_) => &mut owned,
            };
            let hit = self.walk_pieces(walk, &line, t_min, t_max, exact_up_to)?;
            Some(ShapeHit::new(hit as f32, Vec2::default()))
        })
    }

    /// The first `t` in `(t_min, t_max)` where the field reaches the
    /// threshold: the pieces between the ends of the balls' spheres, in order.
    fn walk_pieces(
        &self,
        walk: &mut Walk,
        line: &Line,
        t_min: f64,
        t_max: f64,
        exact_up_to: usize,
    ) -> Option<f64> {
        let a2 = dot(line.dir, line.dir);
        let density =
            |ball: u32, t: f64| self.balls[ball as usize].polynomial(line.at(t), line.dir, a2);
        walk.start(self.balls.len());
        for (i, ball) in self.balls.iter().enumerate() {
            if let Some((enter, leave)) = Self::influence(ball, line.origin, line.dir, a2) {
                if leave > t_min {
                    walk.events.push((enter, i as u32, true));
                    walk.events.push((leave, i as u32, false));
                }
            }
        }
        walk.events.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        // While more than `exact_up_to` balls overlap: their summed density,
        // expanded about the time it was last changed.
        let mut running: Option<([f64; 5], f64)> = None;
        let mut next = 0;
        // `start` is where the current piece begins.
        let mut start = t_min;
        loop {
            while let Some(&(t, ball, entering)) = walk.events.get(next).filter(|e| e.0 <= start) {
                next += 1;
                if entering {
                    walk.enter(ball);
                } else {
                    walk.leave(ball);
                }
                running = if walk.active.len() <= exact_up_to {
                    None
                } else if let Some((sum, at)) = running {
                    let sign = if entering { 1.0 } else { -1.0 };
                    Some((add(shifted(sum, t - at), sign, density(ball, t)), t))
                } else {
                    let sum = walk
                        .active
                        .iter()
                        .fold([0.0; 5], |sum, &b| add(sum, 1.0, density(b, t)));
                    Some((sum, t))
                };
            }
            let &(end, ..) = walk.events.get(next)?;
            if start >= t_max {
                return None;
            }
            let end = end.min(t_max);
            // Ascending coefficients of the summed density in s = t - start.
            let mut k = match running {
                Some((sum, at)) => shifted(sum, start - at),
                None => {
                    // In the balls' order, as the fresh sum has always been made.
                    let (mut few, mut many) = ([0u32; EXACT_SUM_BALLS], Vec::new());
                    let order: &mut [u32] = match few.get_mut(..walk.active.len()) {
                        Some(few) => {
                            few.copy_from_slice(&walk.active);
                            few
                        }
                        // Only when a test asks for fresh sums of many balls.
                        None => {
                            many.extend_from_slice(&walk.active);
                            &mut many
                        }
                    };
                    order.sort_unstable();
                    order
                        .iter()
                        .fold([0.0; 5], |k, &b| add(k, 1.0, density(b, start)))
                }
            };
            k[0] -= self.threshold;
            let mut roots = [0.0; 4];
            let count = roots_in(&k, 4, 0.0, end - start, &mut roots, false);
            if let Some(s) = roots[..count].iter().copied().find(|&s| s > 0.0) {
                let t = start + s;
                if t > t_min && t < t_max {
                    return Some(t);
                }
            }
            if end >= t_max {
                return None;
            }
            start = end;
        }
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let point = ray.at(hit.t);
        let p = [point.x as f64, point.y as f64, point.z as f64];
        let (_, g) = self.field_and_gradient(p);
        let outward = Vec3::new(-g[0] as f32, -g[1] as f32, -g[2] as f32);
        let normal = outward.try_normalize().unwrap_or(-ray.dir);
        let (dpdu, dpdv) = super::rayshade_coord_sys(normal);
        HitGeometry {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv: Vec2::default(),
            dpdu,
            dpdv,
        }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn eval(k: &[f64; 5], degree: usize, x: f64) -> f64 {
    let mut value = 0.0;
    for i in (0..=degree).rev() {
        value = value * x + k[i];
    }
    value
}

/// The smallest root in `[lo, hi]` of the polynomial with ascending
/// coefficients `k[..=degree]` (degree ≤ 4).
#[cfg(test)]
fn first_root(k: &[f64; 5], degree: usize, lo: f64, hi: f64) -> Option<f64> {
    let mut roots = [0.0; 4];
    (roots_in(k, degree, lo, hi, &mut roots, true) > 0).then_some(roots[0])
}

/// The one root of the polynomial `k` (derivative `dk`) in `[a, b]`, where it
/// is monotonic and changes sign (negative at `a` if `a_negative`), to within
/// `tolerance`: Newton's steps while they stay inside the bracket, which
/// shrinks with every evaluation, and halving where a step would leave it.
/// (Newton converges in a few steps where bisection needs some 45.)
fn root_in_bracket(
    k: &[f64; 5],
    dk: &[f64; 5],
    degree: usize,
    mut a: f64,
    mut b: f64,
    a_negative: bool,
    tolerance: f64,
) -> f64 {
    let mut x = 0.5 * (a + b);
    for _ in 0..200 {
        let f = eval(k, degree, x);
        if f == 0.0 {
            return x;
        }
        if (f < 0.0) == a_negative {
            a = x;
        } else {
            b = x;
        }
        if b - a <= tolerance {
            break;
        }
        let slope = eval(dk, degree - 1, x);
        let next = x - f / slope;
        if next > a && next < b {
            let step = (next - x).abs();
            x = next;
            if step <= tolerance {
                return x;
            }
        } else {
            x = 0.5 * (a + b);
        }
    }
    0.5 * (a + b)
}

/// [`roots_in`] for a true quadratic, in closed form (the cancellation-free
/// pair q/a, c/q); a vertex within rounding of zero counts as a (tangent) root.
fn quadratic_roots_in(
    k: &[f64; 5],
    lo: f64,
    hi: f64,
    out: &mut [f64; 4],
    first_only: bool,
) -> usize {
    let (c, b, a) = (k[0], k[1], k[2]);
    let disc = b * b - 4.0 * a * c;
    let mut roots = [0.0; 2];
    let found = if disc < 0.0 {
        let vertex = -b / (2.0 * a);
        let scale = a.abs().max(b.abs()).max(c.abs());
        if eval(k, 2, vertex).abs() <= 1e-12 * scale {
            roots[0] = vertex;
            1
        } else {
            0
        }
    } else {
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        if q == 0.0 {
            // b = 0 and c = 0: a double root at 0.
            1
        } else {
            let (r1, r2) = (q / a, c / q);
            roots = [r1.min(r2), r1.max(r2)];
            2
        }
    };
    let mut count = 0;
    for &root in &roots[..found] {
        if root >= lo && root <= hi && (count == 0 || root > out[count - 1]) {
            out[count] = root;
            count += 1;
            if first_only {
                break;
            }
        }
    }
    count
}

/// The roots in `[lo, hi]` of the polynomial with ascending coefficients
/// `k[..=degree]`, in increasing order, into `out`; their count. The
/// derivative's roots split `[lo, hi]` into monotonic pieces, each holding at
/// most one root, found by bisection where the ends differ in sign. A local
/// extremum within rounding of zero (a tangent) counts as a root. With
/// `first_only`, stops at the first root.
fn roots_in(
    k: &[f64; 5],
    degree: usize,
    lo: f64,
    hi: f64,
    out: &mut [f64; 4],
    first_only: bool,
) -> usize {
    if degree == 0 || lo > hi {
        return 0;
    }
    if degree == 1 {
        if k[1] == 0.0 {
            return 0;
        }
        let root = -k[0] / k[1];
        if root >= lo && root <= hi {
            out[0] = root;
            return 1;
        }
        return 0;
    }
    if degree == 2 && k[2] != 0.0 {
        return quadratic_roots_in(k, lo, hi, out, first_only);
    }
    let mut derivative = [0.0; 5];
    for i in 1..=degree {
        derivative[i - 1] = i as f64 * k[i];
    }
    let mut breaks = [lo, hi, hi, hi, hi, hi];
    let mut inner = [0.0; 4];
    let critical = roots_in(&derivative, degree - 1, lo, hi, &mut inner, false);
    breaks[1..=critical].copy_from_slice(&inner[..critical]);
    breaks[critical + 1] = hi;
    // Rounding of the polynomial near a root, for tangent (double) roots.
    let scale = k[..=degree].iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let near_zero = |value: f64| value.abs() <= 1e-12 * scale;
    let tolerance = 1e-13 * (1.0 + hi.abs().max(lo.abs()));
    let mut count = 0;
    for piece in 0..=critical {
        let (a, b) = (breaks[piece], breaks[piece + 1]);
        let (fa, fb) = (eval(k, degree, a), eval(k, degree, b));
        let root = if fa == 0.0 || (piece > 0 && near_zero(fa)) {
            a
        } else if fb != 0.0 && (fa < 0.0) == (fb < 0.0) {
            continue;
        } else {
            root_in_bracket(k, &derivative, degree, a, b, fa < 0.0, tolerance)
        };
        if count > 0 && root <= out[count - 1] {
            continue;
        }
        out[count] = root;
        count += 1;
        if first_only || count == 4 {
            break;
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    fn ball(strength: f32, radius: f32, center: Vec3) -> Metaball {
        Metaball {
            strength,
            radius,
            center,
        }
    }

    fn hit_t(b: &Blob, origin: [f32; 3], dir: [f32; 3]) -> Option<f32> {
        b.intersect(&ray(origin, dir), 0.0, f32::INFINITY)
            .map(|h| h.t)
    }

    #[test]
    fn polynomial_roots_are_found_in_order() {
        // (x - 1)(x - 2)(x - 3)(x - 4) = x⁴ - 10x³ + 35x² - 50x + 24.
        let k = [24.0, -50.0, 35.0, -10.0, 1.0];
        assert!((first_root(&k, 4, 0.0, 10.0).unwrap() - 1.0).abs() < 1e-9);
        assert!((first_root(&k, 4, 1.5, 10.0).unwrap() - 2.0).abs() < 1e-9);
        assert!((first_root(&k, 4, 3.5, 10.0).unwrap() - 4.0).abs() < 1e-9);
        assert!(first_root(&k, 4, 4.5, 10.0).is_none());
        // A double root (x - 1)² (x² + 1) touches zero without a sign change.
        let k = [1.0, -2.0, 2.0, -2.0, 1.0];
        assert!((first_root(&k, 4, 0.0, 3.0).unwrap() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn every_root_of_random_quartics_is_found_to_full_precision() {
        // Quartics built from four known roots, 0.05 or more apart, scaled
        // and signed at random: all four found, in order, to 1e-9.
        let mut rng = crate::sampling::rng::SplitMix64::new(7);
        let mut unit = || (rng.next() >> 11) as f64 / (1u64 << 53) as f64;
        for _ in 0..2000 {
            let mut r: Vec<f64> = (0..4).map(|_| unit() * 10.0).collect();
            r.sort_by(f64::total_cmp);
            if r.windows(2).any(|w| w[1] - w[0] < 0.05) {
                continue;
            }
            let scale = (unit() * 6.0 - 3.0).exp() * if unit() < 0.5 { -1.0 } else { 1.0 };
            // Ascending coefficients of scale · Π (x − rᵢ).
            let mut k = [scale, 0.0, 0.0, 0.0, 0.0];
            for (degree, &root) in r.iter().enumerate() {
                for i in (0..=degree + 1).rev() {
                    let lower = if i > 0 { k[i - 1] } else { 0.0 };
                    k[i] = lower - root * k[i];
                }
            }
            let mut roots = [0.0; 4];
            assert_eq!(roots_in(&k, 4, 0.0, 10.0, &mut roots, false), 4, "{r:?}");
            for (found, want) in roots.iter().zip(&r) {
                assert!((found - want).abs() < 1e-9, "{roots:?} against {r:?}");
            }
        }
    }

    #[test]
    fn one_ball_is_a_sphere_of_the_iso_radius() {
        let (s, r, t) = (2.0f32, 1.5f32, 0.5f32);
        let center = v(1.0, -2.0, 0.5);
        let b = Blob::new(t, &[ball(s, r, center)]).unwrap();
        // s (1 - R²/r²)² = T  ⇒  R = r √(1 - √(T/s)).
        let iso = r * (1.0 - (t / s).sqrt()).sqrt();
        let origin = [1.0, -2.0, -9.5];
        assert_close(
            hit_t(&b, origin, [0.0, 0.0, 1.0]).unwrap(),
            10.0 - iso,
            1e-5,
        );
        // Off axis: the chord of a sphere of radius `iso`.
        let offset = 0.4 * iso;
        let expected = 10.0 - (iso * iso - offset * offset).sqrt();
        let origin = [1.0 + offset, -2.0, -9.5];
        assert_close(hit_t(&b, origin, [0.0, 0.0, 1.0]).unwrap(), expected, 1e-5);
        // From inside: the far wall.
        assert_close(
            hit_t(&b, [1.0, -2.0, 0.5], [1.0, 0.0, 0.0]).unwrap(),
            iso,
            1e-5,
        );
        // Passing outside the iso-sphere but inside the influence: a miss.
        assert!(hit_t(&b, [1.0 + 1.05 * iso, -2.0, -9.5], [0.0, 0.0, 1.0]).is_none());
        // Behind the ray and beyond t_max: misses.
        assert!(hit_t(&b, [1.0, -2.0, 9.5], [0.0, 0.0, 1.0]).is_none());
        assert!(b
            .intersect(&ray(origin, [0.0, 0.0, 1.0]), 0.0, 5.0)
            .is_none());
    }

    #[test]
    fn two_balls_merge_when_close_and_part_when_far() {
        // A ray along y through the midpoint between two balls on the x axis.
        let between = |gap: f32| {
            let b = Blob::new(
                0.5,
                &[
                    ball(1.0, 1.0, v(-gap / 2.0, 0.0, 0.0)),
                    ball(1.0, 1.0, v(gap / 2.0, 0.0, 0.0)),
                ],
            )
            .unwrap();
            hit_t(&b, [0.0, -5.0, 0.0], [0.0, 1.0, 0.0])
        };
        // Close (gap 1): at the midpoint each density is (1 - 0.25)² = 0.5625,
        // the sum 1.125 > 0.5, so the ray meets the neck.
        assert!(between(1.0).is_some());
        // Far (gap 1.9): each contributes (1 - 0.9025)² ≈ 0.0095 at the midpoint.
        assert!(between(1.9).is_none());
        // A ball alone would reach only 0.54 from its centre, so the midpoint
        // of a gap of 1.2 (0.6 away) is outside either ball's iso-sphere; the
        // sum 2 (1 - 0.36)² = 0.82 > 0.5 still joins them.
        assert!(between(1.2).is_some());
    }

    #[test]
    fn normals_are_unit_and_match_the_field_gradient() {
        let b = Blob::new(
            0.4,
            &[
                ball(1.0, 1.2, v(0.0, 0.0, 0.0)),
                ball(0.8, 1.0, v(0.9, 0.3, 0.1)),
                ball(1.5, 0.7, v(-0.4, 0.8, -0.2)),
            ],
        )
        .unwrap();
        let mut hits = 0;
        for i in 0..60 {
            let a = i as f32 * 0.37;
            let origin = v(4.0 * a.cos(), 4.0 * a.sin(), 2.0 * (0.7 * a).sin());
            let target = v(0.3 * (1.3 * a).sin(), 0.3 * a.cos(), 0.1);
            let r = Ray::new(origin, (target - origin).normalize());
            let Some(hit) = b.intersect(&r, 0.0, f32::INFINITY) else {
                continue;
            };
            hits += 1;
            let g = b.hit_geometry(&r, &hit);
            assert_close(g.geometric_normal.length(), 1.0, 1e-5);
            // The field at the hit is the threshold.
            let p = [g.point.x as f64, g.point.y as f64, g.point.z as f64];
            let (value, _) = b.field_and_gradient(p);
            assert!((value - 0.4).abs() < 1e-4, "field {value} at the hit");
            // Finite differences of the field, independent of the analytic gradient.
            let h = 1e-5;
            let mut fd = [0.0f64; 3];
            for k in 0..3 {
                let (mut plus, mut minus) = (p, p);
                plus[k] += h;
                minus[k] -= h;
                fd[k] = (b.field_and_gradient(plus).0 - b.field_and_gradient(minus).0) / (2.0 * h);
            }
            let expected = Vec3::new(-fd[0] as f32, -fd[1] as f32, -fd[2] as f32).normalize();
            assert_vec_close(g.geometric_normal, expected, 1e-3);
            // Outward: the ray, coming from outside, meets it head-on.
            assert!(g.geometric_normal.dot(r.dir) < 0.0);
        }
        assert!(hits > 20, "only {hits} hits");
    }

    #[test]
    fn no_nan_inside_or_outside_and_agrees_with_marching() {
        let b = Blob::new(
            0.3,
            &[
                ball(1.0, 1.0, v(0.0, 0.0, 0.0)),
                ball(1.0, 1.0, v(1.1, 0.0, 0.0)),
            ],
        )
        .unwrap();
        let field = |p: Vec3| b.field_and_gradient([p.x as f64, p.y as f64, p.z as f64]).0 - 0.3;
        for i in 0..100 {
            let a = i as f32 * 0.53;
            // Half the origins inside the blob (near the centres), half outside.
            let origin = if i % 2 == 0 {
                v(0.55 + 0.3 * a.cos(), 0.2 * a.sin(), 0.1)
            } else {
                v(3.0 * a.cos(), 3.0 * a.sin(), (1.7 * a).sin())
            };
            let dir = v((0.9 * a).sin(), (1.3 * a).cos(), (0.4 * a).sin() + 0.1).normalize();
            let r = Ray::new(origin, dir);
            let solved = b.intersect(&r, 0.0, f32::INFINITY).map(|h| h.t);
            if let Some(t) = solved {
                assert!(t.is_finite() && t > 0.0);
                let g = b.hit_geometry(&r, &ShapeHit::new(t, Vec2::default()));
                assert!(g.geometric_normal.is_finite() && g.point.is_finite());
            }
            // The first sign change by fine marching agrees.
            let mut marched = None;
            let mut previous = field(r.at(0.0));
            for k in 1..=20000 {
                let s = 8.0 * k as f32 / 20000.0;
                let value = field(r.at(s));
                if (value < 0.0) != (previous < 0.0) {
                    marched = Some(s);
                    break;
                }
                previous = value;
            }
            match (solved, marched) {
                (Some(a), Some(m)) => assert_close(a, m, 1e-3),
                (None, None) => {}
                (a, m) => panic!("ray {i}: solver {a:?}, marching {m:?}"),
            }
        }
    }

    #[test]
    fn a_running_sum_finds_the_hits_a_fresh_sum_finds() {
        let mut rng = crate::sampling::rng::SplitMix64::new(11);
        let mut unit = || ((rng.next() >> 40) as f32) / (1u32 << 24) as f32;
        let (mut rays, mut compared, mut disagreed) = (0, 0, 0);
        for _ in 0..200 {
            let count = 2 + (unit() * 60.0) as usize;
            let balls: Vec<Metaball> = (0..count)
                .map(|_| {
                    let c = Vec3::new(unit(), unit(), unit()) * 2.0;
                    ball(0.5 + unit(), 0.3 + unit(), c)
                })
                .collect();
            let blob = Blob::new(0.5 + unit() * 2.0, &balls).unwrap();
            for _ in 0..20 {
                let target = Vec3::new(unit(), unit(), unit()) * 2.0;
                let origin = [-3.0, unit() * 4.0 - 1.0, unit() * 4.0 - 1.0];
                let d = [
                    target.x - origin[0],
                    target.y - origin[1],
                    target.z - origin[2],
                ];
                let probe = ray(origin, d);
                let fresh = blob.intersect_summing_exactly_up_to(&probe, 1e-4, 1e30, usize::MAX);
                let running = blob.intersect_summing_exactly_up_to(&probe, 1e-4, 1e30, 0);
                rays += 1;
                match (fresh, running) {
                    (Some(a), Some(b)) if (a.t - b.t).abs() <= 1e-4 * a.t.max(1.0) => compared += 1,
                    (None, None) => {}
                    // A ray grazing the surface may be found by one sum's
                    // rounding and not by the other's.
                    _ => disagreed += 1,
                }
                // The default is the fresh sum wherever few balls overlap.
                if count <= EXACT_SUM_BALLS {
                    let default = blob.intersect(&probe, 1e-4, 1e30);
                    assert_eq!(default.map(|h| h.t), fresh.map(|h| h.t));
                }
            }
        }
        assert!(compared > 1000, "only {compared} hits compared");
        assert!(
            disagreed * 200 <= rays,
            "{disagreed} of {rays} rays disagreed"
        );
    }

    #[test]
    fn a_ray_through_many_coincident_balls_is_quick() {
        // Each piece summed afresh, 50 000 balls cost 10^10 steps a ray.
        let balls: Vec<Metaball> = (0..50_000)
            .map(|i| ball(1.0, 1.0, Vec3::new(i as f32 * 1e-6, 0.0, 0.0)))
            .collect();
        let blob = Blob::new(0.5, &balls).unwrap();
        let started = std::time::Instant::now();
        let t = hit_t(&blob, [-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]).expect("the ray hits");
        assert!(t > 3.0 && t < 5.0, "t = {t}");
        assert!(
            started.elapsed().as_secs_f64() < 5.0,
            "{:?}",
            started.elapsed()
        );
    }

    #[test]
    fn bad_blobs_are_refused() {
        let one = [ball(1.0, 1.0, Vec3::ZERO)];
        assert!(matches!(
            Blob::new(0.0, &one),
            Err(GeometryError::Degenerate(_))
        ));
        assert!(matches!(
            Blob::new(0.5, &[]),
            Err(GeometryError::Degenerate(_))
        ));
        assert!(matches!(
            Blob::new(0.5, &[ball(-1.0, 1.0, Vec3::ZERO)]),
            Err(GeometryError::Degenerate(_))
        ));
        assert_eq!(
            Blob::new(0.5, &[ball(1.0, -1.0, Vec3::ZERO)]).unwrap_err(),
            GeometryError::NegativeRadius
        );
    }
}
