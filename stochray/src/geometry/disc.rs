//! Discs: the points of a plane within a radius of a centre; hit from both sides,
//! the rim included.
//!
//! Texture coordinates are Rayshade's `DiscUV`: `v` is the distance from the
//! centre over the radius (0 at the centre, 1 on the rim) and `u` the arccosine
//! of x over that distance as a fraction of a turn, mirrored (1 − u) where y is
//! negative, with x and y the hit's coordinates in the disc's own space: from
//! the origin of that space, not from the centre, and whatever the normal. So
//! a disc centred on the origin facing ±z maps as a polar grid, and a disc off
//! the origin gets u = ½ wherever |x| exceeds the distance (as Rayshade 4.0.6
//! draws it; the project's rule is to render files as Rayshade renders them).
//! A disc whose transform was baked into it remembers where the origin of its
//! own space went (`space_origin`).

use std::f32::consts::PI;

use super::project_onto_plane;
use super::{
    check_bounds, check_finite, check_radius, check_radius_squared, pad_bounds, plane_offset,
};
use super::{GeometryError, HitGeometry, ShapeHit};
use crate::math::{Aabb, Ray, RayPacket, Vec2, Vec3, F4, PACKET_LANES};

/// Rayshade's EPSILON: hits nearer the centre than its square root map to (0, 0).
const RAYSHADE_EPSILON: f32 = 1e-5;

#[derive(Clone, Debug)]
pub struct Disc {
    center: Vec3,
    /// Unit normal of the disc's plane.
    normal: Vec3,
    radius: f32,
    radius_sq: f32,
    /// x and y of the centre in the disc's own space (Rayshade measures `u`
    /// from that space's origin); the centre itself unless a transform was
    /// baked into it. Two numbers, not a point: a shape stays in one line.
    center_in_own_space: Vec2,
}

impl Disc {
    pub fn new(center: Vec3, normal: Vec3, radius: f32) -> Result<Disc, GeometryError> {
        check_finite(center)?;
        check_finite(normal)?;
        check_radius(radius)?;
        let normal = normal
            .try_normalize()
            .ok_or(GeometryError::Degenerate("zero disc normal"))?;
        let radius_sq = radius * radius;
        check_radius_squared(radius_sq)?;
        let disc = Disc {
            center,
            normal,
            radius,
            radius_sq,
            center_in_own_space: Vec2::new(center.x, center.y),
        };
        check_bounds(disc.bounds())?;
        Ok(disc)
    }

    /// The disc as placed by a translation (and uniform scale) that moved the
    /// origin of its own space to `origin`.
    pub fn with_space_origin(self, origin: Vec3) -> Disc {
        let own = self.center - origin;
        Disc {
            center_in_own_space: Vec2::new(own.x, own.y),
            ..self
        }
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        // From the ray's closest approach to the centre, `shift` along it, so that
        // the hit point keeps the digits a small disc far from the origin needs.
        let shift = (self.center - ray.origin).dot(ray.dir);
        let origin = ray.origin + ray.dir * shift;
        let local_t = self.normal.dot(self.center - origin) / self.normal.dot(ray.dir);
        let t = shift + local_t;
        // Rejects NaN and ±∞ from rays parallel to the disc.
        if !(t > t_min && t < t_max) {
            return None;
        }
        let from_center = origin + ray.dir * local_t - self.center;
        (from_center.length_squared() <= self.radius_sq)
            .then_some(ShapeHit::new(t, Vec2::default()))
    }

    /// [`Self::intersect`] for the four rays of a packet, lane `i` bounded
    /// by `t_max[i]`: bit `i` of the mask is set for a hit at distance `t[i]`.
    /// The single ray's operations in its order, lane by lane (as
    /// [`super::Sphere::intersect_packet`]), so each lane finds its bits.
    /// Out of line: inlined, it made the dispatch in `Shape::intersect_packet`
    /// dearer for every other shape.
    #[inline(never)]
    pub fn intersect_packet(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: &[f32; PACKET_LANES],
    ) -> (u32, [f32; PACKET_LANES]) {
        let [ox, oy, oz] = rays.origin;
        let [dx, dy, dz] = rays.dir;
        let (cx, cy, cz) = (
            F4::splat(self.center.x),
            F4::splat(self.center.y),
            F4::splat(self.center.z),
        );
        let (nx, ny, nz) = (
            F4::splat(self.normal.x),
            F4::splat(self.normal.y),
            F4::splat(self.normal.z),
        );
        let shift = (cx - ox) * dx + (cy - oy) * dy + (cz - oz) * dz;
        let (px, py, pz) = (ox + dx * shift, oy + dy * shift, oz + dz * shift);
        let local_t =
            (nx * (cx - px) + ny * (cy - py) + nz * (cz - pz)) / (nx * dx + ny * dy + nz * dz);
        let t = shift + local_t;
        let (fx, fy, fz) = (
            (px + dx * local_t) - cx,
            (py + dy * local_t) - cy,
            (pz + dz * local_t) - cz,
        );
        let inside = (fx * fx + fy * fy + fz * fz).le(F4::splat(self.radius_sq));
        let hit = t.gt(F4::splat(t_min)) & t.lt(F4(*t_max)) & inside;
        (hit.bits(), t.0)
    }

    pub fn center(&self) -> Vec3 {
        self.center
    }

    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// The outward normal (the same at every hit).
    #[inline]
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// [`Self::hit_geometry`] without (u, v) and its derivatives (left zero):
    /// the same point, on the disc's plane, without the polar angle.
    #[inline]
    pub fn hit_point_normal(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let plane_d = plane_offset(self.normal, self.center);
        HitGeometry {
            point: project_onto_plane(ray.at(hit.t), self.normal, plane_d),
            geometric_normal: self.normal,
            shading_normal: self.normal,
            uv: Vec2::default(),
            dpdu: Vec3::ZERO,
            dpdv: Vec3::ZERO,
        }
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let plane_d = plane_offset(self.normal, self.center);
        let point = project_onto_plane(ray.at(hit.t), self.normal, plane_d);
        let up = if self.normal.z < 0.0 {
            -self.normal
        } else {
            self.normal
        };
        let from_center = point - self.center;
        let distance = from_center.length();
        let (uv, radial) = if distance * distance >= RAYSHADE_EPSILON {
            let own_x = from_center.x + self.center_in_own_space.x;
            let own_y = from_center.y + self.center_in_own_space.y;
            let cos = own_x / distance;
            let u = if cos.abs() > 1.0 {
                0.5
            } else if own_y < 0.0 {
                1.0 - cos.acos() / (2.0 * PI)
            } else {
                cos.acos() / (2.0 * PI)
            };
            (Vec2::new(u, distance / self.radius), from_center / distance)
        } else {
            let (x_axis, _) = super::rayshade_coord_sys(up);
            (Vec2::new(0.0, 0.0), x_axis)
        };
        // The polar frame about the centre: dP/dv along the radius, dP/du
        // around it (a floor on the distance keeps its direction there).
        let dpdv = radial * self.radius;
        let dpdu = up.cross(radial) * (2.0 * PI * distance.max(1e-6 * self.radius));
        HitGeometry {
            point,
            geometric_normal: self.normal,
            shading_normal: self.normal,
            uv,
            dpdu,
            dpdv,
        }
    }

    pub fn bounds(&self) -> Aabb {
        // The disc's extent along axis i is r √(1 - n_i²).
        let n = self.normal;
        let extent = Vec3::new(
            (1.0 - n.x * n.x).max(0.0).sqrt(),
            (1.0 - n.y * n.y).max(0.0).sqrt(),
            (1.0 - n.z * n.z).max(0.0).sqrt(),
        ) * self.radius;
        pad_bounds(Aabb::new(self.center - extent, self.center + extent))
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    fn down_at(x: f32, y: f32) -> Ray {
        ray([x, y, 5.0], [0.0, 0.0, -1.0])
    }

    #[test]
    fn small_disc_seen_from_far_away_has_analytic_t() {
        // Radius 0.1 facing -y at the origin, rays from 10⁵ away.
        let d = Disc::new(Vec3::ZERO, v(0.0, -1.0, 0.0), 0.1).unwrap();
        let r = ray([0.07, -1e5, 0.07], [0.0, 1.0, 0.0]);
        let hit = d.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert!((hit.t - 1e5).abs() < 0.01, "t {}", hit.t);
        assert_vec_close(
            d.hit_geometry(&r, &hit).geometric_normal,
            v(0.0, -1.0, 0.0),
            1e-6,
        );
        let miss = ray([0.071, -1e5, 0.071], [0.0, 1.0, 0.0]);
        assert!(d.intersect(&miss, 0.0, f32::INFINITY).is_none());
        // An oblique ray: before the shift its hit point was off by f32's 0.008 at 10⁵.
        let dir = v(0.0, 1.0, 1.0).normalize();
        let r = Ray::new(v(0.0, -1e5, -1e5 + 0.095), dir);
        assert!(d.intersect(&r, 0.0, f32::INFINITY).is_some());
        let r = Ray::new(v(0.0, -1e5, -1e5 + 0.105), dir);
        assert!(d.intersect(&r, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn hit_inside_rim_included_miss_outside() {
        let d = Disc::new(v(0.0, 0.0, 1.0), Vec3::Z, 2.0).unwrap();
        assert_close(
            d.intersect(&down_at(0.5, 0.5), 0.0, f32::INFINITY)
                .unwrap()
                .t,
            4.0,
            1e-6,
        );
        assert!(d
            .intersect(&down_at(2.0, 0.0), 0.0, f32::INFINITY)
            .is_some());
        assert!(d
            .intersect(&down_at(1.5, 1.5), 0.0, f32::INFINITY)
            .is_none());
        let behind = ray([0.0, 0.0, 5.0], [0.0, 0.0, 1.0]);
        assert!(d.intersect(&behind, 0.0, f32::INFINITY).is_none());
        let edge_on = ray([-5.0, 0.0, 1.0], [1.0, 0.0, 0.0]);
        assert!(d.intersect(&edge_on, 0.0, f32::INFINITY).is_none());
        assert!(d.intersect(&down_at(0.0, 0.0), 0.0, 4.0).is_none());
    }

    #[test]
    fn tilted_disc_hit_at_analytic_distance() {
        let n = v(0.0, 1.0, 1.0).normalize();
        let d = Disc::new(v(0.0, 0.0, 0.0), n, 1.0).unwrap();
        // Plane y + z = 0; the ray down from (0.5, 0.25, 5) meets it at z = -0.25.
        let hit = d
            .intersect(&down_at(0.5, 0.25), 0.0, f32::INFINITY)
            .unwrap();
        assert_close(hit.t, 5.25, 1e-6);
        let g = d.hit_geometry(&down_at(0.5, 0.25), &hit);
        assert_vec_close(g.geometric_normal, n, 1e-6);
        assert_vec_close(g.point, v(0.5, 0.25, -0.25), 1e-6);
    }

    #[test]
    fn uv_matches_rayshade_for_a_disc_at_the_origin() {
        for normal in [Vec3::Z, -Vec3::Z] {
            let d = Disc::new(Vec3::ZERO, normal, 2.0).unwrap();
            // (x, y) → (u, v): angle from +x toward +y, radius over 2.
            for (x, y, u, vv) in [
                (1.0, 0.0, 0.0, 0.5),
                (0.0, 1.0, 0.25, 0.5),
                (-2.0, 0.0, 0.5, 1.0),
                (0.0, -0.5, 0.75, 0.25),
            ] {
                let r = down_at(x, y);
                let g = d.hit_geometry(&r, &d.intersect(&r, 0.0, f32::INFINITY).unwrap());
                assert_close(g.uv.x, u, 1e-5);
                assert_close(g.uv.y, vv, 1e-5);
                assert_vec_close(g.geometric_normal, normal, 1e-6);
            }
        }
    }

    #[test]
    fn derivatives_are_true_on_a_disc_at_the_origin() {
        let d = Disc::new(Vec3::ZERO, Vec3::Z, 2.0).unwrap();
        let r = down_at(0.3, 1.1);
        let g = d.hit_geometry(&r, &d.intersect(&r, 0.0, f32::INFINITY).unwrap());
        let p_at = |u: f32, vv: f32| {
            let a = 2.0 * PI * u;
            v(a.cos(), a.sin(), 0.0) * (2.0 * vv)
        };
        assert_derivatives(&g, p_at, 1e-3);
        // At the centre uv is (0, 0) and the derivatives still point somewhere.
        let r = down_at(0.0, 0.0);
        let g = d.hit_geometry(&r, &d.intersect(&r, 0.0, f32::INFINITY).unwrap());
        assert_eq!(g.uv, Vec2::new(0.0, 0.0));
        assert!(g.dpdu.length() > 0.0 && g.dpdv.length() > 0.0);
    }

    #[test]
    fn uv_of_a_disc_off_the_origin_is_rayshades() {
        // DiscUV: v = |p − c| / r; u = acos(p.x / |p − c|) / 2π with p from
        // the origin of the disc's space, 1 − u where p.y < 0, and ½ where
        // |p.x| exceeds |p − c|.
        let uv = |d: &Disc, x: f32, y: f32| {
            let r = down_at(x, y);
            d.hit_geometry(&r, &d.intersect(&r, 0.0, f32::INFINITY).unwrap())
                .uv
        };
        let d = Disc::new(v(3.0, -1.0, 2.0), Vec3::Z, 2.0).unwrap();
        // p = (3, 0): 1 from the centre, p.x / 1 = 3 > 1.
        assert_close(uv(&d, 3.0, 0.0).x, 0.5, 1e-6);
        assert_close(uv(&d, 3.0, 0.0).y, 0.5, 1e-5);
        let d = Disc::new(v(0.5, 0.0, 0.0), Vec3::Z, 2.0).unwrap();
        // p = (0.5, 1.5): 1.5 from the centre, acos(1/3) / 2π.
        let want = (1.0f32 / 3.0).acos() / (2.0 * PI);
        assert_close(uv(&d, 0.5, 1.5).x, want, 1e-5);
        assert_close(uv(&d, 0.5, -1.5).x, 1.0 - want, 1e-5);
        assert_close(uv(&d, 0.5, 1.5).y, 0.75, 1e-5);
        // The same disc written at the origin and translated by (0.5, 0, 0):
        // its space moved with it, so it maps as the disc at the origin.
        let moved = Disc::new(v(0.5, 0.0, 0.0), Vec3::Z, 2.0)
            .unwrap()
            .with_space_origin(v(0.5, 0.0, 0.0));
        assert_close(uv(&moved, 0.5, 1.5).x, 0.25, 1e-5);
        assert_close(uv(&moved, 0.5, -1.5).x, 0.75, 1e-5);
    }

    #[test]
    fn bounds_are_tight_and_contain_the_rim() {
        let d = Disc::new(v(1.0, 2.0, 3.0), Vec3::Z, 2.0).unwrap();
        let b = d.bounds();
        assert!(b.min.x <= -1.0 && b.max.x >= 3.0 && b.min.y <= 0.0 && b.max.y >= 4.0);
        assert!(b.max.z - b.min.z < 1e-5);
        let tilted = Disc::new(Vec3::ZERO, v(1.0, 0.0, 1.0), 1.0).unwrap();
        let b = tilted.bounds();
        assert_close(b.max.x, 0.5f32.sqrt(), 1e-5);
        assert_close(b.max.y, 1.0, 1e-5);
    }

    #[test]
    fn degenerate_discs_are_rejected() {
        assert_eq!(
            Disc::new(Vec3::ZERO, Vec3::Z, -1.0).unwrap_err(),
            GeometryError::NegativeRadius
        );
        assert_eq!(
            Disc::new(Vec3::ZERO, Vec3::Z, 0.0).unwrap_err(),
            GeometryError::ZeroRadius
        );
        assert_eq!(
            Disc::new(Vec3::ZERO, Vec3::ZERO, 1.0).unwrap_err(),
            GeometryError::Degenerate("zero disc normal")
        );
        assert_eq!(
            Disc::new(Vec3::ZERO, v(0.0, f32::NAN, 1.0), 1.0).unwrap_err(),
            GeometryError::NonFinite
        );
    }
}
