//! Infinite planes. Unbounded: the accelerator tests them one by one beside its BVH.
//!
//! Texture coordinates as Rayshade's `PlaneUV`: distances from the plane's defining
//! point along the two axes of Rayshade's `VecCoordSys` for the normal facing the
//! ray (Rayshade flips the normal toward the ray before texturing): for a normal
//! along +z seen from above, `u` = x, `v` = y relative to the point; seen from
//! below, `u` = −x, `v` = y. dP/du and dP/dv are those unit axes.

use super::{check_finite, plane_offset, project_onto_plane, rayshade_coord_sys};
use super::{GeometryError, HitGeometry, ShapeHit};
use crate::math::{Ray, RayPacket, Vec2, Vec3, F4, PACKET_LANES};

#[derive(Clone, Debug)]
pub struct Plane {
    /// Unit normal of `normal·p = plane_d`.
    normal: Vec3,
    plane_d: f32,
    point: Vec3,
}

impl Plane {
    pub fn new(point: Vec3, normal: Vec3) -> Result<Plane, GeometryError> {
        check_finite(point)?;
        check_finite(normal)?;
        let normal = normal
            .try_normalize()
            .ok_or(GeometryError::Degenerate("zero plane normal"))?;
        Ok(Plane {
            normal,
            plane_d: plane_offset(normal, point),
            point,
        })
    }

    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// A ray parallel to the plane misses, even one lying in it.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let t = (self.plane_d - self.normal.dot(ray.origin)) / self.normal.dot(ray.dir);
        // Rejects NaN and ±∞ from parallel rays too.
        (t > t_min && t < t_max).then_some(ShapeHit::new(t, Vec2::default()))
    }

    /// [`Self::intersect`] for each ray of a packet, as
    /// [`super::Sphere::intersect_packet`].
    #[inline]
    pub fn intersect_packet(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: &[f32; PACKET_LANES],
    ) -> (u32, [f32; PACKET_LANES]) {
        let [ox, oy, oz] = rays.origin;
        let [dx, dy, dz] = rays.dir;
        let n = self.normal;
        let (nx, ny, nz) = (F4::splat(n.x), F4::splat(n.y), F4::splat(n.z));
        let t = (F4::splat(self.plane_d) - (nx * ox + ny * oy + nz * oz))
            / (nx * dx + ny * dy + nz * dz);
        let hit = t.gt(F4::splat(t_min)) & t.lt(F4(*t_max));
        (hit.bits(), t.0)
    }

    /// [`Self::hit_geometry`] without (u, v) and its derivatives (left zero).
    #[inline]
    pub fn hit_point_normal(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        HitGeometry {
            point: project_onto_plane(ray.at(hit.t), self.normal, self.plane_d),
            geometric_normal: self.normal,
            shading_normal: self.normal,
            uv: Vec2::default(),
            dpdu: Vec3::ZERO,
            dpdv: Vec3::ZERO,
        }
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let point = project_onto_plane(ray.at(hit.t), self.normal, self.plane_d);
        let facing = if ray.dir.dot(self.normal) > 0.0 {
            -self.normal
        } else {
            self.normal
        };
        let (du, dv) = rayshade_coord_sys(facing);
        let offset = point - self.point;
        HitGeometry {
            point,
            geometric_normal: self.normal,
            shading_normal: self.normal,
            uv: Vec2::new(offset.dot(du), offset.dot(dv)),
            dpdu: du,
            dpdv: dv,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    #[test]
    fn hit_at_analytic_distance_from_either_side() {
        let p = Plane::new(v(0.0, 0.0, 2.0), v(0.0, 0.0, 5.0)).unwrap();
        let r = ray([1.0, 1.0, 0.0], [0.0, 0.6, 0.8]);
        assert_close(p.intersect(&r, 0.0, f32::INFINITY).unwrap().t, 2.5, 1e-6);
        let r = ray([1.0, 1.0, 4.0], [0.0, 0.0, -1.0]);
        assert_close(p.intersect(&r, 0.0, f32::INFINITY).unwrap().t, 2.0, 1e-6);
    }

    #[test]
    fn miss_behind_parallel_and_beyond_t_max() {
        let p = Plane::new(v(0.0, 0.0, 2.0), Vec3::Z).unwrap();
        let away = ray([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]);
        assert!(p.intersect(&away, 0.0, f32::INFINITY).is_none());
        let parallel = ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        assert!(p.intersect(&parallel, 0.0, f32::INFINITY).is_none());
        let in_plane = ray([0.0, 0.0, 2.0], [1.0, 0.0, 0.0]);
        assert!(p.intersect(&in_plane, 0.0, f32::INFINITY).is_none());
        let up = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        assert!(p.intersect(&up, 0.0, 2.0).is_none());
        assert!(p.intersect(&up, 0.0, 2.001).is_some());
    }

    #[test]
    fn normal_and_uv_follow_rayshade() {
        let p = Plane::new(v(1.0, 2.0, 0.0), v(0.0, 0.0, 3.0)).unwrap();
        let r = ray([4.0, -1.0, 5.0], [0.0, 0.0, -1.0]);
        let g = p.hit_geometry(&r, &p.intersect(&r, 0.0, f32::INFINITY).unwrap());
        assert_vec_close(g.geometric_normal, Vec3::Z, 1e-6);
        assert_vec_close(g.point, v(4.0, -1.0, 0.0), 1e-6);
        assert_close(g.uv.x, 3.0, 1e-6);
        assert_close(g.uv.y, -3.0, 1e-6);
        assert_vec_close(g.dpdu, Vec3::X, 1e-6);
        assert_vec_close(g.dpdv, Vec3::Y, 1e-6);

        // A tilted plane: u and v are distances along two orthonormal in-plane axes.
        let n = v(1.0, 1.0, 1.0).normalize();
        let p = Plane::new(Vec3::ZERO, n).unwrap();
        let target = v(1.0, -1.0, 0.0);
        let r = Ray::new(target + n * 3.0, -n);
        let g = p.hit_geometry(&r, &p.intersect(&r, 0.0, f32::INFINITY).unwrap());
        assert_vec_close(g.dpdu * g.uv.x + g.dpdv * g.uv.y, target, 1e-5);
        assert_vec_close(g.dpdu.cross(g.dpdv), n, 1e-5);
    }

    #[test]
    fn uv_seen_from_behind_uses_the_flipped_normal() {
        // Rayshade's VecCoordSys for (0, 0, -1): u = (n.z, 0, -n.x) = (-1, 0, 0),
        // v = n × u = (0, 1, 0); its image of a plane seen from below is
        // mirrored in x against the one from above.
        let p = Plane::new(v(1.0, 2.0, 0.0), Vec3::Z).unwrap();
        let r = ray([4.0, -1.0, -5.0], [0.0, 0.0, 1.0]);
        let g = p.hit_geometry(&r, &p.intersect(&r, 0.0, f32::INFINITY).unwrap());
        assert_close(g.uv.x, -3.0, 1e-6);
        assert_close(g.uv.y, -3.0, 1e-6);
        assert_vec_close(g.dpdu, -Vec3::X, 1e-6);
        assert_vec_close(g.dpdv, Vec3::Y, 1e-6);
    }

    #[test]
    fn zero_or_bad_normal_is_rejected() {
        assert_eq!(
            Plane::new(Vec3::ZERO, Vec3::ZERO).unwrap_err(),
            GeometryError::Degenerate("zero plane normal")
        );
        assert_eq!(
            Plane::new(v(f32::INFINITY, 0.0, 0.0), Vec3::Z).unwrap_err(),
            GeometryError::NonFinite
        );
    }
}
