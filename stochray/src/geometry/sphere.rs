//! Spheres.
//!
//! Texture coordinates as Rayshade's `SphereUV`: `v` runs from 0 at the south pole
//! (−z) to 1 at the north pole, `u` is the longitude as a fraction of a turn from +x
//! toward +y, in `[0, 1)`. At the poles `u` is 0.

use std::f32::consts::PI;

use super::{
    check_bounds, check_finite, check_radius, check_radius_squared, pad_bounds, GeometryError,
};
use super::{HitGeometry, ShapeHit};
use crate::math::{Aabb, Ray, RayPacket, Vec2, Vec3, F4, PACKET_LANES};

/// The nearer of two roots (`near <= far`) beyond `t_min`, if either is.
#[inline(always)]
fn first_beyond(near: f32, far: f32, t_min: f32) -> Option<f32> {
    if near > t_min {
        Some(near)
    } else if far > t_min {
        Some(far)
    } else {
        None
    }
}

#[derive(Clone, Debug)]
pub struct Sphere {
    center: Vec3,
    radius: f32,
    radius_sq: f32,
}

impl Sphere {
    pub fn new(center: Vec3, radius: f32) -> Result<Sphere, GeometryError> {
        check_finite(center)?;
        check_radius(radius)?;
        let sphere = Sphere {
            center,
            radius,
            radius_sq: radius * radius,
        };
        check_radius_squared(sphere.radius_sq)?;
        check_bounds(sphere.bounds())?;
        Ok(sphere)
    }

    pub fn center(&self) -> Vec3 {
        self.center
    }

    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// A ray from inside meets the far side. A ray exactly tangent (discriminant
    /// exactly zero) touches the sphere at one point and counts as a hit there.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let (near, far) = self.roots(ray)?;
        let t = first_beyond(near, far, t_min)?;
        (t < t_max).then_some(ShapeHit::new(t, Vec2::default()))
    }

    /// Both crossings beyond `t_min` from one solve, nearest first: what
    /// [`Self::intersect`] finds from `t_min` and then from that first hit's
    /// `t` on (a CSG operand's list of its crossings).
    #[inline]
    pub fn crossings(&self, ray: &Ray, t_min: f32) -> [Option<ShapeHit>; 2] {
        let Some((near, far)) = self.roots(ray) else {
            return [None, None];
        };
        let beyond = |after: f32| first_beyond(near, far, after).filter(|t| *t < f32::INFINITY);
        let first = beyond(t_min);
        let second = first.and_then(beyond);
        [first, second].map(|t| t.map(|t| ShapeHit::new(t, Vec2::default())))
    }

    /// The two roots along the ray, smaller first (whatever their sign).
    #[inline(always)]
    fn roots(&self, ray: &Ray) -> Option<(f32, f32)> {
        // Roots of |o + t d - c|² = r² with |d| = 1. The discriminant is taken as
        // r² - |perpendicular offset|², not b² - c, and the smaller-magnitude root
        // from c / q: both avoid cancellation for distant or small spheres
        // (Haines et al., "Precision Improvements for Ray/Sphere Intersection",
        // Ray Tracing Gems, 2019, ch. 7).
        let to_center = self.center - ray.origin;
        let b = to_center.dot(ray.dir);
        let perpendicular = to_center - ray.dir * b;
        let discriminant = self.radius_sq - perpendicular.length_squared();
        if discriminant < 0.0 {
            return None;
        }
        let c = to_center.length_squared() - self.radius_sq;
        let q = b + discriminant.sqrt().copysign(b);
        Some(if q == 0.0 {
            // Tangent at the origin itself: a double root at 0.
            (0.0, 0.0)
        } else {
            let (r0, r1) = (c / q, q);
            if r0 <= r1 {
                (r0, r1)
            } else {
                (r1, r0)
            }
        })
    }

    /// [`Self::intersect`] for each ray of a packet, the lane `i` bounded by
    /// `t_max[i]`: bit `i` of the mask is set for a hit at distance `t[i]`.
    /// The same operations in the same order, lane by lane, without branches.
    #[inline]
    pub fn intersect_packet(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: &[f32; PACKET_LANES],
    ) -> (u32, [f32; PACKET_LANES]) {
        let [ox, oy, oz] = rays.origin;
        let [dx, dy, dz] = rays.dir;
        let center = self.center;
        let (cx, cy, cz) = (
            F4::splat(center.x) - ox,
            F4::splat(center.y) - oy,
            F4::splat(center.z) - oz,
        );
        let b = cx * dx + cy * dy + cz * dz;
        let (px, py, pz) = (cx - dx * b, cy - dy * b, cz - dz * b);
        let radius_sq = F4::splat(self.radius_sq);
        let discriminant = radius_sq - (px * px + py * py + pz * pz);
        let c = (cx * cx + cy * cy + cz * cz) - radius_sq;
        let q = b + discriminant.sqrt().copysign(b);
        let r0 = c / q;
        let ordered = r0.le(q);
        let zero = F4::splat(0.0);
        let tangent = q.eq(zero);
        let near = F4::select(tangent, zero, F4::select(ordered, r0, q));
        let far = F4::select(tangent, zero, F4::select(ordered, q, r0));
        let t_min = F4::splat(t_min);
        let nearest = F4::select(near.gt(t_min), near, far);
        // `!(d < 0)`, as the single ray's test rejects: NaN goes on (to a miss).
        let hit = !discriminant.lt(zero) & nearest.gt(t_min) & nearest.lt(F4(*t_max));
        (hit.bits(), nearest.0)
    }

    /// [`Self::hit_geometry`] without (u, v) and its derivatives (left zero).
    #[inline]
    pub fn hit_point_normal(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let normal = (ray.at(hit.t) - self.center)
            .try_normalize()
            .unwrap_or(Vec3::Z);
        HitGeometry {
            point: self.center + normal * self.radius,
            geometric_normal: normal,
            shading_normal: normal,
            uv: Vec2::default(),
            dpdu: Vec3::ZERO,
            dpdv: Vec3::ZERO,
        }
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let offset = ray.at(hit.t) - self.center;
        let normal = offset.try_normalize().unwrap_or(Vec3::Z);
        // Put the point back on the sphere: removes the rounding of `t`.
        let point = self.center + normal * self.radius;

        // Latitude from the south pole: acos(-z) / π.
        let v = (-normal.z.clamp(-1.0, 1.0)).acos() / PI;
        let ring = (normal.x * normal.x + normal.y * normal.y).sqrt();
        let (cos_phi, sin_phi) = if ring > 0.0 {
            (normal.x / ring, normal.y / ring)
        } else {
            (1.0, 0.0)
        };
        let u = if ring > 0.0 {
            super::turn_fraction(normal.y, normal.x)
        } else {
            0.0
        };
        // P(u, v) = c + r (sinθ cosφ, sinθ sinφ, -cosθ) with φ = 2πu, θ = πv.
        // At the poles dP/du vanishes; a tiny ring radius keeps it a usable direction.
        let ring_for_dpdu = ring.max(1e-6);
        let dpdu = Vec3::new(-sin_phi, cos_phi, 0.0) * (2.0 * PI * self.radius * ring_for_dpdu);
        let cos_theta = -normal.z;
        let dpdv = Vec3::new(cos_theta * cos_phi, cos_theta * sin_phi, ring) * (PI * self.radius);
        HitGeometry {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv: Vec2::new(u, v),
            dpdu,
            dpdv,
        }
    }

    pub fn bounds(&self) -> Aabb {
        let r = Vec3::splat(self.radius);
        pad_bounds(Aabb::new(self.center - r, self.center + r))
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    fn unit_sphere_at(c: Vec3) -> Sphere {
        Sphere::new(c, 1.0).unwrap()
    }

    #[test]
    fn hit_at_analytic_distance() {
        let s = Sphere::new(v(0.0, 5.0, 0.0), 2.0).unwrap();
        let r = ray([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert_close(s.intersect(&r, 0.0, f32::INFINITY).unwrap().t, 3.0, 1e-6);
        // Off-centre: the ray at x = 1 meets the circle of radius 2 at y = 5 - √3.
        let r = ray([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let t = s.intersect(&r, 0.0, f32::INFINITY).unwrap().t;
        assert_close(t, 5.0 - 3.0f32.sqrt(), 1e-5);
    }

    #[test]
    fn miss_and_behind_origin() {
        let s = unit_sphere_at(v(0.0, 5.0, 0.0));
        assert!(s
            .intersect(&ray([1.5, 0.0, 0.0], [0.0, 1.0, 0.0]), 0.0, f32::INFINITY)
            .is_none());
        assert!(s
            .intersect(&ray([0.0, 0.0, 0.0], [0.0, -1.0, 0.0]), 0.0, f32::INFINITY)
            .is_none());
    }

    #[test]
    fn tangent_ray_touches_once_and_a_hair_outside_misses() {
        let s = unit_sphere_at(Vec3::ZERO);
        let tangent = ray([1.0, -5.0, 0.0], [0.0, 1.0, 0.0]);
        let hit = s.intersect(&tangent, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 5.0, 1e-6);
        let g = s.hit_geometry(&tangent, &hit);
        assert_vec_close(g.geometric_normal, Vec3::X, 1e-6);
        let outside = ray([1.0001, -5.0, 0.0], [0.0, 1.0, 0.0]);
        assert!(s.intersect(&outside, 0.0, f32::INFINITY).is_none());
        let inside = ray([0.9999, -5.0, 0.0], [0.0, 1.0, 0.0]);
        assert!(s.intersect(&inside, 0.0, f32::INFINITY).is_some());
    }

    #[test]
    fn from_inside_returns_the_far_root_with_outward_normal() {
        let s = Sphere::new(Vec3::ZERO, 2.0).unwrap();
        let r = ray([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let hit = s.intersect(&r, 1e-4, f32::INFINITY).unwrap();
        assert_close(hit.t, 1.5, 1e-6);
        let g = s.hit_geometry(&r, &hit);
        assert_vec_close(g.geometric_normal, Vec3::X, 1e-6);
        assert_vec_close(g.point, v(2.0, 0.0, 0.0), 1e-6);
    }

    #[test]
    fn t_limits_are_exclusive_and_respected() {
        let s = unit_sphere_at(v(0.0, 5.0, 0.0));
        let r = ray([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert!(s.intersect(&r, 0.0, 3.9).is_none());
        assert!(s.intersect(&r, 0.0, 4.0).is_none(), "t_max is exclusive");
        assert_close(s.intersect(&r, 0.0, 4.1).unwrap().t, 4.0, 1e-6);
        // Skipping the near root by t_min gives the far one.
        assert_close(s.intersect(&r, 4.5, 100.0).unwrap().t, 6.0, 1e-6);
        assert!(s.intersect(&r, 6.5, 100.0).is_none());
    }

    #[test]
    fn sphere_seen_from_far_away_has_analytic_t_and_normal() {
        let s = Sphere::new(Vec3::ZERO, 0.5).unwrap();
        let r = ray([0.3, -1e5, 0.0], [0.0, 1.0, 0.0]);
        let hit = s.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert!((hit.t - (1e5 - 0.4)).abs() < 0.01, "t {}", hit.t);
        let g = s.hit_geometry(&r, &hit);
        assert_vec_close(g.geometric_normal, v(0.6, -0.8, 0.0), 2e-2);
        // And one 10⁵ from the origin, hit from beside it.
        let s = Sphere::new(v(1e5, 1e5, 0.0), 0.5).unwrap();
        let r = ray([1e5 + 0.3, 1e5 - 10.0, 0.0], [0.0, 1.0, 0.0]);
        let hit = s.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 9.6, 1e-2);
        assert_vec_close(
            s.hit_geometry(&r, &hit).geometric_normal,
            v(0.6, -0.8, 0.0),
            2e-2,
        );
    }

    #[test]
    fn far_away_small_sphere_is_accurate() {
        // b² - c would lose all digits here; the perpendicular form does not.
        let s = Sphere::new(v(0.0, 1e4, 0.0), 0.01).unwrap();
        let r = ray([0.005, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let t = s.intersect(&r, 0.0, f32::INFINITY).unwrap().t;
        let expected = 1e4 - (0.01f64 * 0.01 - 0.005 * 0.005).sqrt();
        assert!(((t as f64) - expected).abs() < 2e-3, "{t} vs {expected}");
        // The ray 0.011 off axis misses.
        let r = ray([0.011, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert!(s.intersect(&r, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn uv_at_known_points_follow_rayshade() {
        let s = Sphere::new(v(1.0, 2.0, 3.0), 2.0).unwrap();
        let toward_center = |from: Vec3| {
            let d = (s.center() - from).normalize();
            let r = Ray::new(from, d);
            let hit = s.intersect(&r, 0.0, f32::INFINITY).unwrap();
            s.hit_geometry(&r, &hit)
        };
        let c = s.center();
        // (direction from centre, u, v)
        let cases = [
            (v(1.0, 0.0, 0.0), 0.0, 0.5),
            (v(0.0, 1.0, 0.0), 0.25, 0.5),
            (v(-1.0, 0.0, 0.0), 0.5, 0.5),
            (v(0.0, -1.0, 0.0), 0.75, 0.5),
            (v(0.0, 0.0, -1.0), 0.0, 0.0),
            (v(0.0, 0.0, 1.0), 0.0, 1.0),
            (v(1.0, 0.0, 1.0), 0.0, 0.75),
        ];
        for (dir, u, vv) in cases {
            let g = toward_center(c + dir.normalize() * 10.0);
            assert_close(g.uv.x, u, 1e-5);
            assert_close(g.uv.y, vv, 1e-5);
            assert_vec_close(g.geometric_normal, dir.normalize(), 1e-5);
            assert_vec_close(g.point, c + dir.normalize() * 2.0, 1e-5);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let s = Sphere::new(v(1.0, 2.0, 3.0), 2.0).unwrap();
        let point_at = |u: f32, vv: f32| {
            let (phi, theta) = (2.0 * PI * u, PI * vv);
            s.center()
                + v(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    -theta.cos(),
                ) * s.radius()
        };
        let dir = v(0.3, 0.5, -0.4).normalize();
        let r = Ray::new(s.center() + dir * 10.0, -dir);
        let hit = s.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let g = s.hit_geometry(&r, &hit);
        assert_derivatives(&g, point_at, 2e-2);
        // u increases counter-clockwise seen from +z, v toward the north pole:
        // dP/du × dP/dv points outward.
        assert!(g.dpdu.cross(g.dpdv).dot(g.geometric_normal) > 0.0);
    }

    #[test]
    fn derivatives_at_poles_are_not_zero() {
        let s = unit_sphere_at(Vec3::ZERO);
        let r = ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
        let g = s.hit_geometry(&r, &s.intersect(&r, 0.0, f32::INFINITY).unwrap());
        assert!(g.dpdu.length() > 0.0 && g.dpdv.length() > 0.0);
    }

    #[test]
    fn degenerate_spheres_are_rejected() {
        assert_eq!(
            Sphere::new(Vec3::ZERO, -1.0).unwrap_err(),
            GeometryError::NegativeRadius
        );
        assert_eq!(
            Sphere::new(Vec3::ZERO, 0.0).unwrap_err(),
            GeometryError::ZeroRadius
        );
        assert_eq!(
            Sphere::new(Vec3::ZERO, f32::INFINITY).unwrap_err(),
            GeometryError::NonFinite
        );
        assert_eq!(
            Sphere::new(v(0.0, f32::NAN, 0.0), 1.0).unwrap_err(),
            GeometryError::NonFinite
        );
        assert_eq!(
            Sphere::new(Vec3::ZERO, 1e30).unwrap_err(),
            GeometryError::NonFinite,
            "radius² overflows"
        );
        assert_eq!(
            Sphere::new(Vec3::ZERO, 1e-30).unwrap_err(),
            GeometryError::ZeroRadius,
            "radius² underflows"
        );
    }

    #[test]
    fn both_crossings_from_one_solve_are_two_queries() {
        // `crossings` (one solve) against `intersect` asked twice, the second
        // time from the first hit, bit for bit, on rays from outside, from
        // inside, from the surface and grazing it; and each pair lies on the
        // sphere, its midpoint inside (a membership test).
        let s = Sphere::new(v(0.5, -1.0, 2.0), 1.5).unwrap();
        let mut rng = crate::sampling::rng::SplitMix64::new(3);
        let mut unit = || (rng.next() >> 40) as f32 / (1u64 << 24) as f32;
        let mut pairs = 0;
        for case in 0..100_000 {
            let spread = [6.0, 1.0, 3.0][case % 3];
            let origin = s.center + v(unit() - 0.5, unit() - 0.5, unit() - 0.5) * (2.0 * spread);
            let target = match case % 4 {
                // Grazing: aimed at a point 1.5 from the centre.
                0 => s.center + v(unit() - 0.5, unit() - 0.5, unit() - 0.5).normalize() * 1.5,
                _ => s.center + v(unit() - 0.5, unit() - 0.5, unit() - 0.5) * 2.0,
            };
            let Some(dir) = (target - origin).try_normalize() else {
                continue;
            };
            let r = Ray::new(origin, dir);
            let from = [0.0, 1e-4, unit() * 4.0][case % 3];
            let first = s.intersect(&r, from, f32::INFINITY);
            let second = first.and_then(|hit| s.intersect(&r, hit.t, f32::INFINITY));
            assert_eq!(s.crossings(&r, from), [first, second], "case {case}");
            if let (Some(a), Some(b)) = (first, second) {
                pairs += 1;
                for t in [a.t, b.t] {
                    assert_close((r.at(t) - s.center).length(), 1.5, 1e-4);
                }
                // (Within rounding of the surface for a grazing ray.)
                assert!((r.at((a.t + b.t) / 2.0) - s.center).length() < 1.5 + 1e-4);
            }
        }
        assert!(pairs > 20_000, "only {pairs} pairs of crossings");
    }

    #[test]
    fn bounds_contain_the_sphere() {
        let s = Sphere::new(v(1.0, -2.0, 3.0), 0.5).unwrap();
        let b = s.bounds();
        assert!(b.min.x <= 0.5 && b.max.x >= 1.5 && b.min.z <= 2.5 && b.max.z >= 3.5);
        assert!(b.max.x < 1.5001 && b.min.y > -2.5001);
    }
}
