//! Rayshade's torus (`torus.c`): a tube of radius `tube_radius` swept around a
//! circle of radius `swept_radius` about the axis `up` through `center`.
//!
//! The ray meets it where a quartic vanishes. Rather than Ferrari's formula,
//! whose cancellations lose roots in f32 and even f64, the quartic is solved
//! by splitting the interval inside the bounding sphere at the real roots of
//! its derivative (a cubic, solved in closed form): on each piece the quartic
//! is monotonic, so a sign change brackets exactly one root, found by
//! Newton's steps kept inside the bracket. The ray origin is first moved to where it enters the bounding
//! sphere, which keeps the coefficients small.
//!
//! Texture coordinates as Rayshade's `TorusUV`: `u` is the angle about the
//! axis (from the first axis of Rayshade's `CoordSysTransform`), `v` the angle
//! about the tube from the inner equator (½ on the outer equator, ¾ on top),
//! both as fractions of a turn.

use std::f32::consts::PI;

use super::{check_finite, pad_bounds, rayshade_axis_frame, GeometryError, HitGeometry, ShapeHit};
use crate::math::{Aabb, Ray, Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Torus {
    center: Vec3,
    /// Local axes: `axes[2]` is the unit `up`.
    axes: [Vec3; 3],
    swept_radius: f32,
    tube_radius: f32,
}

impl Torus {
    pub fn new(
        swept_radius: f32,
        tube_radius: f32,
        center: Vec3,
        up: Vec3,
    ) -> Result<Torus, GeometryError> {
        check_finite(center)?;
        check_finite(up)?;
        for r in [swept_radius, tube_radius] {
            super::check_radius(r)?;
        }
        let w = up
            .try_normalize()
            .ok_or(GeometryError::Degenerate("torus with a zero up vector"))?;
        let (u, v) = rayshade_axis_frame(w);
        let torus = Torus {
            center,
            axes: [u, v, w],
            swept_radius,
            tube_radius,
        };
        super::check_bounds(torus.bounds())?;
        Ok(torus)
    }

    fn to_local(&self, p: Vec3) -> Vec3 {
        Vec3::new(
            p.dot(self.axes[0]),
            p.dot(self.axes[1]),
            p.dot(self.axes[2]),
        )
    }

    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let o = self.to_local(ray.origin - self.center);
        let d = self.to_local(ray.dir);
        let (big, small) = (self.swept_radius as f64, self.tube_radius as f64);
        let o = [o.x as f64, o.y as f64, o.z as f64];
        let d = [d.x as f64, d.y as f64, d.z as f64];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        // The bounding sphere of radius R + r.
        let bound = big + small;
        let b = dot(o, d);
        let disc = b * b - (dot(o, o) - bound * bound);
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        let start = (-b - root).max(t_min as f64);
        let end = (-b + root).min(t_max as f64);
        if start > end || !self.may_meet_tube(o, d, start, end) {
            return None;
        }
        let o = [
            o[0] + start * d[0],
            o[1] + start * d[1],
            o[2] + start * d[2],
        ];
        let g = dot(o, d);
        let e = dot(o, o) + big * big - small * small;
        let four_r2 = 4.0 * big * big;
        let coefficients = [
            e * e - four_r2 * (o[0] * o[0] + o[1] * o[1]),
            4.0 * g * e - 2.0 * four_r2 * (o[0] * d[0] + o[1] * d[1]),
            4.0 * g * g + 2.0 * e - four_r2 * (d[0] * d[0] + d[1] * d[1]),
            4.0 * g,
        ];
        let s = first_root_of_monic_quartic(coefficients, end - start)?;
        let t = (start + s) as f32;
        (t > t_min && t < t_max).then_some(ShapeHit::new(t, Vec2::default()))
    }

    /// False if the ray (local `o + t d`) cannot meet the tube for `start ≤ t
    /// ≤ end`: it stays above or below the tube's slab `|z| ≤ r` there, or,
    /// within the slab, inside the hole (`ρ < R − r`; `ρ²` is convex in `t`,
    /// so it is largest at an end). A cheap rejection before the quartic for
    /// the rays the bounding sphere lets through; it only ever rejects rays
    /// that miss, with a margin far above the quartic's rounding.
    #[inline]
    fn may_meet_tube(&self, o: [f64; 3], d: [f64; 3], start: f64, end: f64) -> bool {
        let (big, small) = (self.swept_radius as f64, self.tube_radius as f64);
        let margin = 1e-4 * (big + small);
        let half = small + margin;
        let (mut lo, mut hi) = (start, end);
        if d[2] != 0.0 {
            let (a, b) = ((-half - o[2]) / d[2], (half - o[2]) / d[2]);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        } else if o[2].abs() > half {
            return false;
        }
        if lo > hi {
            return false;
        }
        let hole = big - small - margin;
        if hole <= 0.0 {
            return true;
        }
        let rho_sq = |t: f64| (o[0] + t * d[0]).powi(2) + (o[1] + t * d[1]).powi(2);
        rho_sq(lo).max(rho_sq(hi)) >= hole * hole
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let angles = self.angles(ray, hit);
        let TorusAngles {
            cos_phi,
            sin_phi,
            theta_u,
            sin_t,
            cos_t,
        } = angles;
        let (r_big, r_small) = (self.swept_radius, self.tube_radius);
        let ring = r_big + r_small * cos_t;
        let local_point = Vec3::new(ring * cos_phi, ring * sin_phi, r_small * sin_t);
        let normal = self.normal_from_angles(&angles);
        HitGeometry {
            point: self.center + self.to_world(local_point),
            geometric_normal: normal,
            shading_normal: normal,
            // `TorusUV`'s v is half a turn from the angle about the tube:
            // 0 on the inner equator, 0.75 on top.
            uv: Vec2::new(
                super::turn_fraction(sin_phi, cos_phi),
                (theta_u + 0.5).fract(),
            ),
            dpdu: self.to_world(Vec3::new(-sin_phi, cos_phi, 0.0)) * (2.0 * PI * ring.max(1e-6)),
            dpdv: self.to_world(Vec3::new(-sin_t * cos_phi, -sin_t * sin_phi, cos_t))
                * (2.0 * PI * r_small),
        }
    }

    /// The outward normal at a hit, as [`Self::hit_geometry`] gives it.
    #[inline]
    pub fn normal(&self, ray: &Ray, hit: &ShapeHit) -> Vec3 {
        self.normal_from_angles(&self.angles(ray, hit))
    }

    /// Where on the torus a hit is: the angle about the axis, φ, and around
    /// the tube, θ (as the fraction of a turn `theta_u` and its sine and cosine).
    #[inline]
    fn angles(&self, ray: &Ray, hit: &ShapeHit) -> TorusAngles {
        let q = self.to_local(ray.at(hit.t) - self.center);
        let rho = (q.x * q.x + q.y * q.y).sqrt();
        let (cos_phi, sin_phi) = if rho > 0.0 {
            (q.x / rho, q.y / rho)
        } else {
            (1.0, 0.0)
        };
        let theta_u = super::turn_fraction(q.z, rho - self.swept_radius);
        let (sin_t, cos_t) = (2.0 * PI * theta_u).sin_cos();
        TorusAngles {
            cos_phi,
            sin_phi,
            theta_u,
            sin_t,
            cos_t,
        }
    }

    #[inline]
    fn normal_from_angles(&self, a: &TorusAngles) -> Vec3 {
        let local_normal = Vec3::new(a.cos_t * a.cos_phi, a.cos_t * a.sin_phi, a.sin_t);
        self.to_world(local_normal).normalize()
    }

    /// A vector in the torus's frame (axis along z) in world axes.
    #[inline]
    fn to_world(&self, v: Vec3) -> Vec3 {
        self.axes[0] * v.x + self.axes[1] * v.y + self.axes[2] * v.z
    }

    pub fn bounds(&self) -> Aabb {
        let w = self.axes[2];
        let (outer, r) = (self.swept_radius + self.tube_radius, self.tube_radius);
        let extent = |wi: f32| outer * (1.0 - wi * wi).max(0.0).sqrt() + r * wi.abs();
        let e = Vec3::new(extent(w.x), extent(w.y), extent(w.z));
        pad_bounds(Aabb::new(self.center - e, self.center + e))
    }
}

/// A hit's place on the torus (see [`Torus::angles`]).
struct TorusAngles {
    cos_phi: f32,
    sin_phi: f32,
    theta_u: f32,
    sin_t: f32,
    cos_t: f32,
}

/// The smallest root in `(0, length]` of `s⁴ + c[3] s³ + c[2] s² + c[1] s + c[0]`.
fn first_root_of_monic_quartic(c: [f64; 4], length: f64) -> Option<f64> {
    let f = |s: f64| (((s + c[3]) * s + c[2]) * s + c[1]) * s + c[0];
    // Critical points: roots of 4 s³ + 3 c3 s² + 2 c2 s + c1.
    let mut breaks = [0.0, length, length, length, length];
    let mut count = 1;
    for root in cubic_roots(0.75 * c[3], 0.5 * c[2], 0.25 * c[1])
        .into_iter()
        .flatten()
    {
        if root > 0.0 && root < length {
            breaks[count] = root;
            count += 1;
        }
    }
    breaks[..count].sort_by(f64::total_cmp);
    breaks[count] = length;
    let tolerance = 1e-9 * (1.0 + length);
    for k in 0..count {
        let (mut lo, mut hi) = (breaks[k], breaks[k + 1]);
        let (f_lo, f_hi) = (f(lo), f(hi));
        if f_lo == 0.0 && lo > 0.0 {
            return Some(lo);
        }
        if f_lo.signum() == f_hi.signum() && f_hi != 0.0 {
            continue;
        }
        // Monotonic on [lo, hi], one root: Newton's steps from the middle,
        // each kept inside the bracket (a step that would leave it halves
        // the bracket instead), so it converges in a few steps where plain
        // halving took some thirty.
        let rising = f_hi > f_lo;
        let slope = |s: f64| ((4.0 * s + 3.0 * c[3]) * s + 2.0 * c[2]) * s + c[1];
        let mut s = 0.5 * (lo + hi);
        for _ in 0..80 {
            let value = f(s);
            if value == 0.0 {
                lo = s;
                hi = s;
                break;
            }
            if (value < 0.0) == rising {
                lo = s;
            } else {
                hi = s;
            }
            if hi - lo <= tolerance {
                break;
            }
            let step = s - value / slope(s);
            let next = if step > lo && step < hi {
                step
            } else {
                0.5 * (lo + hi)
            };
            if (next - s).abs() <= tolerance {
                lo = next;
                hi = next;
                break;
            }
            s = next;
        }
        let root = 0.5 * (lo + hi);
        if root > 0.0 {
            return Some(root);
        }
    }
    None
}

/// Real roots of `x³ + a x² + b x + c` (Cardano / the trigonometric method).
fn cubic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 3] {
    let shift = a / 3.0;
    let p = b - a * a / 3.0;
    let q = 2.0 * a * a * a / 27.0 - a * b / 3.0 + c;
    let disc = q * q / 4.0 + p * p * p / 27.0;
    if disc > 0.0 {
        let root = disc.sqrt();
        let u = (-q / 2.0 + root).cbrt();
        let v = (-q / 2.0 - root).cbrt();
        [Some(u + v - shift), None, None]
    } else if p == 0.0 {
        [Some(-shift), None, None]
    } else {
        let m = 2.0 * (-p / 3.0).sqrt();
        let arg = (3.0 * q / (p * m)).clamp(-1.0, 1.0);
        let theta = arg.acos() / 3.0;
        let third = 2.0 * std::f64::consts::PI / 3.0;
        [
            Some(m * theta.cos() - shift),
            Some(m * (theta - third).cos() - shift),
            Some(m * (theta - 2.0 * third).cos() - shift),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    fn torus() -> Torus {
        Torus::new(2.0, 0.5, Vec3::ZERO, Vec3::Z).unwrap()
    }

    fn hit_t(t: &Torus, origin: [f32; 3], dir: [f32; 3]) -> Option<f32> {
        t.intersect(&ray(origin, dir), 0.0, f32::INFINITY)
            .map(|h| h.t)
    }

    #[test]
    fn torus_seen_from_far_away_has_analytic_t_and_normal() {
        // (ρ - 2)² + z² = 0.5²: the ray x = 2, z = 0.3 meets the outer side where
        // ρ = 2.4, y = -√(2.4² - 4).
        let t = Torus::new(2.0, 0.5, Vec3::ZERO, Vec3::Z).unwrap();
        let r = ray([2.0, -1e5, 0.3], [0.0, 1.0, 0.0]);
        let hit = t.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let y = -(2.4f64 * 2.4 - 4.0).sqrt();
        assert!((hit.t as f64 - (1e5 + y)).abs() < 0.01, "t {}", hit.t);
        let ring = v(2.0, y as f32, 0.0) / 2.4;
        let normal = v(ring.x * 0.8, ring.y * 0.8, 0.6);
        assert_vec_close(t.hit_geometry(&r, &hit).geometric_normal, normal, 2e-2);
    }

    #[test]
    fn hits_misses_hole_inside_behind_grazing() {
        let t = torus();
        // Along x through the middle: outer wall at x = -2.5.
        assert_close(
            hit_t(&t, [-10.0, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap(),
            7.5,
            1e-4,
        );
        // Down through the tube at x = 2.
        assert_close(
            hit_t(&t, [2.0, 0.0, 5.0], [0.0, 0.0, -1.0]).unwrap(),
            4.5,
            1e-4,
        );
        // Down the hole.
        assert!(hit_t(&t, [0.0, 0.0, 5.0], [0.0, 0.0, -1.0]).is_none());
        assert!(hit_t(&t, [-10.0, 0.0, 0.6], [1.0, 0.0, 0.0]).is_none());
        // Behind.
        assert!(hit_t(&t, [10.0, 0.0, 0.0], [1.0, 0.0, 0.0]).is_none());
        // Inside the tube: the tube wall at x = 2.5.
        assert_close(
            hit_t(&t, [2.0, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap(),
            0.5,
            1e-4,
        );
        // Across the hole from inside the tube: the inner wall at x = 1.5, 0.5 away.
        assert_close(
            hit_t(&t, [2.0, 0.0, 0.0], [-1.0, 0.0, 0.0]).unwrap(),
            0.5,
            1e-4,
        );
        // Grazing the top at z = 0.5 over x = 2: a double root.
        let graze = hit_t(&t, [2.0, -10.0, 0.5], [0.0, 1.0, 0.0]);
        if let Some(g) = graze {
            assert_close(g, 10.0, 0.05);
        }
        // Just above it: a miss.
        assert!(hit_t(&t, [2.0, -10.0, 0.51], [0.0, 1.0, 0.0]).is_none());
    }

    #[test]
    fn normals_and_uv() {
        let t = Torus::new(2.0, 0.5, v(1.0, 1.0, 1.0), v(0.0, 0.0, 2.0)).unwrap();
        let r = ray([3.0, 1.0, 5.0], [0.0, 0.0, -1.0]);
        let hit = t.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let g = t.hit_geometry(&r, &hit);
        assert_vec_close(g.point, v(3.0, 1.0, 1.5), 1e-4);
        assert_vec_close(g.geometric_normal, Vec3::Z, 1e-4);
        // TorusUV: cos φ = -(ρ - a)/b = 0 on top, v = acos(0)/2π = ¼, and
        // 1 - ¼ since z > 0.
        assert_close(g.uv.y, 0.75, 1e-4);
        // A slanted ray: the normal is perpendicular to the surface (finite
        // differences of the parameterisation).
        let r = ray([-6.0, -3.0, 2.0], [1.0, 0.7, -0.3]);
        let hit = t.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let g = t.hit_geometry(&r, &hit);
        assert_close(g.dpdu.normalize().dot(g.geometric_normal), 0.0, 1e-4);
        assert_close(g.dpdv.normalize().dot(g.geometric_normal), 0.0, 1e-4);
        let at = |u: f32, w: f32| {
            let (phi, theta) = (2.0 * PI * u, 2.0 * PI * (w - 0.5));
            let ring = 2.0 + 0.5 * theta.cos();
            v(1.0, 1.0, 1.0) + v(ring * phi.cos(), ring * phi.sin(), 0.5 * theta.sin())
        };
        assert_derivatives(&g, at, 2e-3);
        assert_vec_close(g.point, at(g.uv.x, g.uv.y), 1e-4);
    }

    #[test]
    fn matches_brute_force_marching_on_many_rays() {
        // The first sign change of the implicit function along the ray, found by
        // fine marching, agrees with the quartic solver.
        let t = Torus::new(1.5, 0.4, v(0.2, -0.1, 0.3), v(0.3, 1.0, 0.5)).unwrap();
        let implicit = |p: Vec3| {
            let q = t.to_local(p - t.center);
            let rho = (q.x * q.x + q.y * q.y).sqrt();
            (rho - 1.5).powi(2) + q.z * q.z - 0.16
        };
        let mut agreed = 0;
        for i in 0..200 {
            let a = i as f32 * 0.731;
            let origin = v(5.0 * a.cos(), 5.0 * a.sin(), 3.0 * (1.3 * a).sin());
            let target = v(0.8 * (2.1 * a).sin(), 0.8 * (1.7 * a).cos(), 0.2 * a.cos());
            let r = Ray::new(origin, (target - origin).normalize());
            let solved = t.intersect(&r, 0.0, f32::INFINITY).map(|h| h.t);
            let mut marched = None;
            let steps = 20000;
            let mut previous = implicit(r.at(0.0));
            for k in 1..=steps {
                let s = 12.0 * k as f32 / steps as f32;
                let value = implicit(r.at(s));
                if (value < 0.0) != (previous < 0.0) {
                    marched = Some(s);
                    break;
                }
                previous = value;
            }
            match (solved, marched) {
                (Some(a), Some(b)) => {
                    assert_close(a, b, 2e-3);
                    agreed += 1;
                }
                (None, None) => {}
                // Tangent rays may differ; they are rare.
                (a, b) => panic!("ray {i}: solver {a:?}, marching {b:?}"),
            }
        }
        assert!(agreed > 40, "only {agreed} hits compared");
    }

    #[test]
    fn the_tube_test_rejects_rays_through_the_hole_and_past_the_slab_only() {
        // R = 2, r = 0.25 about z: the bounding sphere (radius 2.25) lets
        // these through, the tube test does not.
        let t = Torus::new(2.0, 0.25, Vec3::ZERO, Vec3::Z).unwrap();
        let local = |origin: [f64; 3], dir: [f64; 3]| {
            let len = dir.iter().map(|c| c * c).sum::<f64>().sqrt();
            (origin, dir.map(|c| c / len))
        };
        // Down the axis, through the hole.
        let (o, d) = local([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert!(!t.may_meet_tube(o, d, 2.75, 7.25));
        // Level at z = 1: inside the sphere, above the tube.
        let (o, d) = local([-5.0, 0.0, 1.0], [1.0, 0.0, 0.0]);
        assert!(!t.may_meet_tube(o, d, 3.0, 7.0));
        // Through the tube itself, and one that only grazes its top.
        let (o, d) = local([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        assert!(t.may_meet_tube(o, d, 2.75, 7.25));
        let (o, d) = local([-5.0, 0.0, 0.2499], [1.0, 0.0, 0.0]);
        assert!(t.may_meet_tube(o, d, 2.76, 7.24));
        for (o, d) in [
            ([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]),
            ([-5.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ] {
            let ray = Ray::new(v(o[0], o[1], o[2]), v(d[0], d[1], d[2]));
            assert!(t.intersect(&ray, 0.0, f32::INFINITY).is_none());
        }
        let grazing = Ray::new(v(-5.0, 0.0, 0.2499), Vec3::X);
        assert!(t.intersect(&grazing, 0.0, f32::INFINITY).is_some());
    }

    #[test]
    fn degenerate_tori_are_rejected() {
        assert_eq!(
            Torus::new(-1.0, 0.5, Vec3::ZERO, Vec3::Z).unwrap_err(),
            GeometryError::NegativeRadius
        );
        assert_eq!(
            Torus::new(1.0, 0.0, Vec3::ZERO, Vec3::Z).unwrap_err(),
            GeometryError::ZeroRadius
        );
        assert!(matches!(
            Torus::new(1.0, 0.5, Vec3::ZERO, Vec3::ZERO),
            Err(GeometryError::Degenerate(_))
        ));
    }
}
