//! Rayshade's cylinders and cones (`cylinder.c`, `cone.c`): open surfaces of
//! revolution about the axis from `base` to `apex`, with no end caps. A
//! cylinder is the cone whose two radii are equal.
//!
//! Texture coordinates as Rayshade's: `u` is the angle about the axis as a
//! fraction of a turn (from the first axis of [`super::rayshade_axis_frame`],
//! Rayshade's `CoordSysTransform`, toward the second),
//! `v` runs from 0 at the base to 1 at the apex. Normals point away from the axis
//! (toward it on the negative nappe of a double cone, as Rayshade's do).

use std::f32::consts::PI;

use super::{check_finite, pad_bounds, rayshade_axis_frame, GeometryError, HitGeometry, ShapeHit};
use crate::math::{Aabb, Ray, RayPacket, Vec2, Vec3, F4, PACKET_LANES};

#[derive(Clone, Debug)]
pub struct Cone {
    base: Vec3,
    /// Halfway from base to apex: rays from further than `far` from it are
    /// solved from their closest approach to it.
    middle: Vec3,
    far: f32,
    /// Unit, from base to apex.
    axis: Vec3,
    length: f32,
    base_radius: f32,
    /// d(radius)/d(height).
    slope: f32,
    u_axis: Vec3,
    v_axis: Vec3,
    bounds: Aabb,
}

impl Cone {
    /// A cylinder of `radius` from `bottom` to `top`.
    pub fn cylinder(radius: f32, bottom: Vec3, top: Vec3) -> Result<Cone, GeometryError> {
        Cone::new(radius, bottom, radius, top)
    }

    pub fn new(
        base_radius: f32,
        base: Vec3,
        apex_radius: f32,
        apex: Vec3,
    ) -> Result<Cone, GeometryError> {
        check_finite(base)?;
        check_finite(apex)?;
        for r in [base_radius, apex_radius] {
            if !r.is_finite() {
                return Err(GeometryError::NonFinite);
            }
        }
        // Radii of opposite signs are Rayshade's double cone: the radius runs
        // through zero between the ends, and `cone.c` draws both nappes. Both
        // negative (nothing drawn there) or one negative beside a zero (a
        // singular matrix there) stay errors.
        let double = base_radius * apex_radius < 0.0;
        if (base_radius < 0.0 || apex_radius < 0.0) && !double {
            return Err(GeometryError::NegativeRadius);
        }
        // `ConeCreate` puts the smaller radius at the base, swapping the ends
        // of a cone written wide end first; that decides its texture frame
        // (v from the narrow end, u about the axis from there). Radii within
        // Rayshade's EPSILON of each other make its parser build a cylinder,
        // which keeps the ends as written.
        let (base_radius, base, apex_radius, apex) =
            if f64::from(base_radius) - f64::from(apex_radius) >= 1e-5 {
                (apex_radius, apex, base_radius, base)
            } else {
                (base_radius, base, apex_radius, apex)
            };
        if base_radius == 0.0 && apex_radius == 0.0 {
            return Err(GeometryError::ZeroRadius);
        }
        let along = apex - base;
        let length = along.length();
        if length == 0.0 || !length.is_finite() {
            return Err(GeometryError::Degenerate("cylinder or cone of zero length"));
        }
        let axis = along / length;
        let (u_axis, v_axis) = rayshade_axis_frame(axis);
        // A unit disc about `axis` reaches sqrt(1 - axis_i²) along axis i.
        let e = Vec3::new(
            1.0 - axis.x * axis.x,
            1.0 - axis.y * axis.y,
            1.0 - axis.z * axis.z,
        )
        .max(Vec3::ZERO);
        let e = Vec3::new(e.x.sqrt(), e.y.sqrt(), e.z.sqrt());
        let (e0, e1) = (e * base_radius.abs(), e * apex_radius.abs());
        let bounds =
            pad_bounds(Aabb::new(base - e0, base + e0).union(Aabb::new(apex - e1, apex + e1)));
        if !bounds.min.is_finite() || !bounds.max.is_finite() {
            return Err(GeometryError::NonFinite);
        }
        Ok(Cone {
            base,
            middle: base + along * 0.5,
            far: 8.0 * (length + base_radius.abs().max(apex_radius.abs())),
            axis,
            length,
            base_radius,
            slope: (apex_radius - base_radius) / length,
            u_axis,
            v_axis,
            bounds,
        })
    }

    /// The centre and radius of each end, the narrower (the base) first, and
    /// the unit axis from base to apex; `None` for a double cone, whose radius
    /// runs through zero between its ends.
    pub fn ends(&self) -> Option<([(Vec3, f32); 2], Vec3)> {
        let apex_radius = self.base_radius + self.slope * self.length;
        (self.base_radius >= 0.0 && apex_radius >= 0.0).then(|| {
            (
                [
                    (self.base, self.base_radius),
                    (self.base + self.axis * self.length, apex_radius),
                ],
                self.axis,
            )
        })
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        self.hits_within_height(ray)
            .into_iter()
            .flatten()
            .find(|hit| hit.t > t_min && hit.t < t_max)
    }

    /// [`Self::intersect`] for the four rays of a packet (`rays` and `packet`
    /// the same four), lane `i` bounded by `t_max[i]`: bit `i` of the mask is
    /// set for a hit, whose entry is the one `intersect` finds (the others'
    /// mean nothing). The single ray's operations in its order, four lanes at
    /// once — the f32 part in `F4`, the quadratic in f64 lanes, each branch of
    /// the scalar solve a select — so each lane finds the single ray's bits.
    /// Out of line, as the disc's test.
    #[inline(never)]
    pub fn intersect_packet(
        &self,
        rays: &[Ray; PACKET_LANES],
        packet: &RayPacket,
        t_min: f32,
        t_max: &[f32; PACKET_LANES],
    ) -> (u32, [ShapeHit; PACKET_LANES]) {
        let shift = F4(std::array::from_fn(|lane| self.shift(&rays[lane])));
        let [ox, oy, oz] = packet.origin;
        let [dx, dy, dz] = packet.dir;
        let splat = |v: Vec3| (F4::splat(v.x), F4::splat(v.y), F4::splat(v.z));
        let (bx, by, bz) = splat(self.base);
        let (wx, wy, wz) = splat(self.axis);
        let (rx, ry, rz) = (
            (ox + dx * shift) - bx,
            (oy + dy * shift) - by,
            (oz + dz * shift) - bz,
        );
        let rel_w = rx * wx + ry * wy + rz * wz;
        let dir_w = dx * wx + dy * wy + dz * wz;
        let (opx, opy, opz) = (rx - wx * rel_w, ry - wy * rel_w, rz - wz * rel_w);
        let (dpx, dpy, dpz) = (dx - wx * dir_w, dy - wy * dir_w, dz - wz * dir_w);
        let wide = |v: F4| v.0.map(f64::from);
        let (oz, dz) = (wide(rel_w), wide(dir_w));
        let dp_dp = wide(dpx * dpx + dpy * dpy + dpz * dpz);
        let op_dp = wide(opx * dpx + opy * dpy + opz * dpz);
        let op_op = wide(opx * opx + opy * opy + opz * opz);
        let (k, r0) = (self.slope as f64, self.base_radius as f64);
        let a_magnitude = 1.0 + k * k;
        let length = self.length as f64;
        fn lanes(f: impl FnMut(usize) -> f64) -> [f64; PACKET_LANES] {
            std::array::from_fn(f)
        }
        let radius_at_origin = lanes(|i| r0 + k * oz[i]);
        let a = lanes(|i| dp_dp[i] - k * k * dz[i] * dz[i]);
        let half_b = lanes(|i| op_dp[i] - k * dz[i] * radius_at_origin[i]);
        let c = lanes(|i| op_op[i] - radius_at_origin[i] * radius_at_origin[i]);
        // `solve_quadratic`, both of its ways, for every lane.
        let discriminant = lanes(|i| half_b[i] * half_b[i] - a[i] * c[i]);
        let q = lanes(|i| -(half_b[i] + discriminant[i].sqrt().copysign(half_b[i])));
        let near = lanes(|i| if q[i] == 0.0 { 0.0 } else { q[i] / a[i] });
        let far = lanes(|i| if q[i] == 0.0 { 0.0 } else { c[i] / q[i] });
        let linear_root = lanes(|i| -c[i] / (2.0 * half_b[i]));
        let mut mask = 0;
        let mut hits = [ShapeHit::new(0.0, Vec2::default()); PACKET_LANES];
        for lane in 0..PACKET_LANES {
            let linear = a[lane].abs() <= 1e-12 * a_magnitude;
            let (first, second) = if near[lane] <= far[lane] {
                (near[lane], far[lane])
            } else {
                (far[lane], near[lane])
            };
            let (first, first_exists, second_exists) = if linear {
                (linear_root[lane], half_b[lane] != 0.0, false)
            } else {
                // A NaN goes on (to fail the height test), as in the scalar solve.
                let real = discriminant[lane] >= 0.0 || discriminant[lane].is_nan();
                (first, real, real)
            };
            let shift = shift.0[lane] as f64;
            let accept = |root: f64| {
                let z = oz[lane] + root * dz[lane];
                let t = (shift + root) as f32;
                ((0.0..=length).contains(&z) && t > t_min && t < t_max[lane]).then_some(t)
            };
            let found = if first_exists {
                accept(first).map(|t| (t, first))
            } else {
                None
            }
            .or_else(|| {
                if second_exists {
                    accept(second).map(|t| (t, second))
                } else {
                    None
                }
            });
            if let Some((t, root)) = found {
                hits[lane] = ShapeHit::new(t, Vec2::new(root as f32, 0.0));
                mask |= 1 << lane;
            }
        }
        (mask, hits)
    }

    /// Both crossings beyond `t_min` from one solve, nearest first: what
    /// [`Self::intersect`] finds from `t_min` and then from that first hit's
    /// `t` on (a CSG operand's list of its crossings).
    #[inline]
    pub fn crossings(&self, ray: &Ray, t_min: f32) -> [Option<ShapeHit>; 2] {
        let beyond = |after: f32| move |hit: &ShapeHit| hit.t > after && hit.t < f32::INFINITY;
        match self.hits_within_height(ray) {
            [Some(first), second] if beyond(t_min)(&first) => {
                [Some(first), second.filter(beyond(first.t))]
            }
            [_, second] => [second.filter(beyond(t_min)), None],
        }
    }

    /// The roots of the ray's quadratic that lie within the cone's height,
    /// smaller first, whatever their distance.
    #[inline(always)]
    fn hits_within_height(&self, ray: &Ray) -> [Option<ShapeHit>; 2] {
        // |perp(o) + t perp(d)|² = (r0 + k (oz + t dz))², in f64: the quadratic's
        // coefficients cancel badly in f32 for long thin shapes.
        // Solved from the ray's closest approach to the middle of the axis, `shift`
        // along it: from a far origin, |perp(o)|² - r² would keep none of the
        // digits a thin cylinder needs (an eye 33 000 units away, radius 0.1).
        let shift = self.shift(ray);
        let origin = ray.origin + ray.dir * shift;
        let w = self.axis;
        let rel = origin - self.base;
        let (oz, dz) = (rel.dot(w) as f64, ray.dir.dot(w) as f64);
        let op = rel - w * rel.dot(w);
        let dp = ray.dir - w * ray.dir.dot(w);
        let (k, r0) = (self.slope as f64, self.base_radius as f64);
        let radius_at_origin = r0 + k * oz;
        let a = dp.dot(dp) as f64 - k * k * dz * dz;
        let half_b = op.dot(dp) as f64 - k * dz * radius_at_origin;
        let c = op.dot(op) as f64 - radius_at_origin * radius_at_origin;
        // `a` is dimensionless (|d| = 1): its terms are at most 1 and k².
        let Some(roots) = solve_quadratic(a, 1.0 + k * k, half_b, c) else {
            return [None, None];
        };
        roots.map(|root| {
            let t = root?;
            let z = oz + t * dz;
            (0.0..=self.length as f64)
                .contains(&z)
                .then(|| ShapeHit::new((shift as f64 + t) as f32, Vec2::new(t as f32, 0.0)))
        })
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let w = self.axis;
        let (z, radial) = self.height_and_radial(ray, hit);
        let radius = self.base_radius + self.slope * z;
        let signed_radial = Self::signed_radial(radial, radius);
        // Back onto the surface: removes the rounding of t.
        let point = self.base + w * z + signed_radial * radius;
        let normal = self.normal_from_radial(signed_radial);
        // On a double cone's nappe of negative radius `cone.c` gives u = 0
        // (its canonical height is below its EPSILON there).
        let u = if radius < 0.0 {
            0.0
        } else {
            super::turn_fraction(radial.dot(self.v_axis), radial.dot(self.u_axis))
        };
        let tangent = w.cross(radial);
        HitGeometry {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv: Vec2::new(u, z / self.length),
            dpdu: tangent * (2.0 * PI * radius.abs().max(1e-6 * self.length)),
            dpdv: w * self.length + signed_radial * (self.slope * self.length),
        }
    }

    /// [`Self::hit_geometry`] without (u, v) and its derivatives (left zero):
    /// the same point and normal, without the angle around the axis.
    #[inline]
    pub fn hit_point_normal(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let (z, radial) = self.height_and_radial(ray, hit);
        let radius = self.base_radius + self.slope * z;
        let signed_radial = Self::signed_radial(radial, radius);
        let point = self.base + self.axis * z + signed_radial * radius;
        let normal = self.normal_from_radial(signed_radial);
        HitGeometry {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv: Vec2::default(),
            dpdu: Vec3::ZERO,
            dpdv: Vec3::ZERO,
        }
    }

    /// The outward normal at a hit, as [`Self::hit_geometry`] gives it.
    #[inline]
    pub fn normal(&self, ray: &Ray, hit: &ShapeHit) -> Vec3 {
        let (z, radial) = self.height_and_radial(ray, hit);
        let radius = self.base_radius + self.slope * z;
        self.normal_from_radial(Self::signed_radial(radial, radius))
    }

    /// The direction from the axis to the hit, turned round where the radius
    /// is negative (a double cone's other nappe): `signed_radial * radius` is
    /// the hit's offset from the axis, and the normal built on it is
    /// Rayshade's, which points toward the axis on that nappe.
    #[inline]
    fn signed_radial(radial: Vec3, radius: f32) -> Vec3 {
        if radius < 0.0 {
            -radial
        } else {
            radial
        }
    }

    /// The hit's height along the axis (within the cone) and the unit
    /// direction from the axis to it.
    #[inline]
    fn height_and_radial(&self, ray: &Ray, hit: &ShapeHit) -> (f32, Vec3) {
        let w = self.axis;
        let rel = self.hit_point(ray, hit) - self.base;
        let z = rel.dot(w).clamp(0.0, self.length);
        let radial_offset = rel - w * rel.dot(w);
        (z, radial_offset.try_normalize().unwrap_or(self.u_axis))
    }

    /// ∇(|perp| - r(z)) = radial - slope · axis, normalised (on a nappe of
    /// negative radius, with `radial` turned round, its negative).
    #[inline]
    fn normal_from_radial(&self, radial: Vec3) -> Vec3 {
        (radial - self.axis * self.slope).normalize()
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// How far along the ray [`Self::intersect`] moves its origin: to the closest
    /// approach to the middle if that is far, else nowhere (near rays keep
    /// their own rounding, as they always had).
    #[inline]
    fn shift(&self, ray: &Ray) -> f32 {
        let to_middle = self.middle - ray.origin;
        if to_middle.abs().max_component() > self.far {
            to_middle.dot(ray.dir)
        } else {
            0.0
        }
    }

    /// The hit point, from the shifted origin [`Self::intersect`] solved from and
    /// the distance from there it put in `param.x`: `ray.at(t)` would round to
    /// the f32 resolution of `t` (0.004 at 33 000 units). A hit whose `t` does
    /// not agree (made by someone else) falls back on `ray.at(t)`.
    fn hit_point(&self, ray: &Ray, hit: &ShapeHit) -> Vec3 {
        let shift = self.shift(ray);
        let local_t = hit.param.x;
        if (shift + local_t - hit.t).abs() <= 1e-5 * hit.t.abs().max(1.0) {
            ray.origin + ray.dir * shift + ray.dir * local_t
        } else {
            ray.at(hit.t)
        }
    }
}

/// Real roots of `a t² + 2 half_b t + c`, smaller first; a linear equation when
/// `a` is negligible beside `a_magnitude`, the size of the terms it was summed
/// from. `None` if there are none at all.
///
/// `a` is judged against its own terms, not against `half_b` and `c`: those
/// grow with the coordinates (length and length²), so a test relative to them
/// took a ray crossing a cylinder of radius 10⁵ at right angles, 10⁸ units
/// away, for one parallel to its axis, and its linear root for a hit.
fn solve_quadratic(a: f64, a_magnitude: f64, half_b: f64, c: f64) -> Option<[Option<f64>; 2]> {
    if a.abs() <= 1e-12 * a_magnitude {
        if half_b == 0.0 {
            return None;
        }
        return Some([Some(-c / (2.0 * half_b)), None]);
    }
    let discriminant = half_b * half_b - a * c;
    if discriminant < 0.0 {
        return None;
    }
    // The root of larger magnitude first, the other from the product (no cancellation).
    let q = -(half_b + discriminant.sqrt().copysign(half_b));
    let (r0, r1) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
    Some(if r0 <= r1 {
        [Some(r0), Some(r1)]
    } else {
        [Some(r1), Some(r0)]
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    fn cylinder() -> Cone {
        Cone::cylinder(1.0, v(0.0, 0.0, 0.0), v(0.0, 0.0, 2.0)).unwrap()
    }

    fn hit_t(c: &Cone, origin: [f32; 3], dir: [f32; 3]) -> Option<f32> {
        c.intersect(&ray(origin, dir), 0.0, f32::INFINITY)
            .map(|h| h.t)
    }

    #[test]
    fn thin_cylinder_seen_from_far_away_has_analytic_t_and_normal() {
        // Radius 0.1 about the z axis, a ray 0.06 off the axis from 10⁵ away.
        let c = Cone::cylinder(0.1, v(0.0, 0.0, 0.0), v(0.0, 0.0, 8.0)).unwrap();
        let r = ray([0.06, -1e5, 4.0], [0.0, 1.0, 0.0]);
        let hit = c.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let depth = (0.1f64 * 0.1 - 0.06 * 0.06).sqrt();
        assert!((hit.t as f64 - (1e5 - depth)).abs() < 0.01, "t {}", hit.t);
        let g = c.hit_geometry(&r, &hit);
        assert_vec_close(g.geometric_normal, v(0.6, -0.8, 0.0), 1e-3);
        assert_vec_close(g.point, v(0.06, -0.08, 4.0), 1e-4);
        // 0.101 off the axis misses; before the shift, c lost every digit here.
        assert!(hit_t(&c, [0.101, -1e5, 4.0], [0.0, 1.0, 0.0]).is_none());
        assert!(hit_t(&c, [0.099, -1e5, 4.0], [0.0, 1.0, 0.0]).is_some());
        // A cylinder 10⁵ from the origin, the ray starting beside it.
        let far = Cone::cylinder(1.0, v(1e5, 0.0, 0.0), v(1e5, 0.0, 1.0)).unwrap();
        let r = ray([1e5 + 0.6, -10.0, 0.5], [0.0, 1.0, 0.0]);
        // 1e5 + 0.6 rounds to 1e5 + 0.6015625 in f32.
        let x = r.origin.x - 1e5;
        let depth = (1.0 - x * x).sqrt();
        let hit = far.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 10.0 - depth, 1e-4);
        let normal = far.hit_geometry(&r, &hit).geometric_normal;
        assert_vec_close(normal, v(x, -depth, 0.0), 1e-2);
    }

    #[test]
    fn large_cylinder_far_away_is_missed_by_a_ray_that_passes_it() {
        // Radius 10⁵, the ray from 10⁸ away passes 10⁶ from its axis (at
        // y = 0, x is 1.9·10⁵ against the axis at 1.2·10⁶): no root at all.
        let c = Cone::cylinder(1e5, v(1.2e6, 0.0, -1.5e6), v(1.2e6, 0.0, 1.5e6)).unwrap();
        let r = ray([0.0, -1e8, 0.0], [0.0019389893, 0.9999486, 0.009950637]);
        assert!(c.intersect(&r, 0.0, f32::INFINITY).is_none());
        // The same ray aimed at the axis hits at its near side.
        let toward_axis = Vec3::new(1.2e6, 1e8, 0.0).normalize();
        let r = ray(
            [0.0, -1e8, 0.0],
            [toward_axis.x, toward_axis.y, toward_axis.z],
        );
        let hit = c.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let analytic = (1.2e6f64.powi(2) + 1e16).sqrt() - 1e5;
        assert!(
            (hit.t as f64 - analytic).abs() < 1e-5 * analytic,
            "t {}",
            hit.t
        );
    }

    #[test]
    fn cylinder_hit_miss_grazing_inside_behind() {
        let c = cylinder();
        assert_close(
            hit_t(&c, [-5.0, 0.0, 1.0], [1.0, 0.0, 0.0]).unwrap(),
            4.0,
            1e-5,
        );
        assert!(hit_t(&c, [-5.0, 1.5, 1.0], [1.0, 0.0, 0.0]).is_none());
        // Above the top: open, so no cap.
        assert!(hit_t(&c, [-5.0, 0.0, 2.5], [1.0, 0.0, 0.0]).is_none());
        // Down the axis: no caps to hit.
        assert!(hit_t(&c, [0.0, 0.0, 5.0], [0.0, 0.0, -1.0]).is_none());
        // Grazing the side at y = 1.
        assert_close(
            hit_t(&c, [-5.0, 1.0, 1.0], [1.0, 0.0, 0.0]).unwrap(),
            5.0,
            1e-3,
        );
        // From inside: the far wall.
        assert_close(
            hit_t(&c, [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]).unwrap(),
            1.0,
            1e-5,
        );
        // Behind the ray.
        assert!(hit_t(&c, [5.0, 0.0, 1.0], [1.0, 0.0, 0.0]).is_none());
        // Through the open top, out the side.
        let t = hit_t(&c, [0.0, 0.0, 3.0], [1.0, 0.0, -1.0]).unwrap();
        assert_close(t, 2.0f32.sqrt(), 1e-5);
    }

    #[test]
    fn cylinder_normals_uv_and_derivatives() {
        let c = cylinder();
        let r = ray([0.0, -5.0, 0.5], [0.0, 1.0, 0.0]);
        let hit = c.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let g = c.hit_geometry(&r, &hit);
        assert_vec_close(g.geometric_normal, v(0.0, -1.0, 0.0), 1e-5);
        assert_vec_close(g.point, v(0.0, -1.0, 0.5), 1e-5);
        assert_close(g.uv.y, 0.25, 1e-5);
        // u from +x toward +y: -y is three quarters of a turn.
        assert_close(g.uv.x, 0.75, 1e-5);
        let at = |u: f32, v: f32| {
            let phi = 2.0 * PI * u;
            Vec3::new(phi.cos(), phi.sin(), 2.0 * v)
        };
        assert_derivatives(&g, at, 1e-3);
    }

    #[test]
    fn cone_hits_and_tilted_normals() {
        // Radius 1 at z = 0 to a point at z = 1: a 45° cone.
        let c = Cone::new(1.0, v(0.0, 0.0, 0.0), 0.0, v(0.0, 0.0, 1.0)).unwrap();
        assert_close(
            hit_t(&c, [-5.0, 0.0, 0.5], [1.0, 0.0, 0.0]).unwrap(),
            4.5,
            1e-5,
        );
        assert!(
            hit_t(&c, [-5.0, 0.0, 1.5], [1.0, 0.0, 0.0]).is_none(),
            "no second nappe"
        );
        assert!(hit_t(&c, [-5.0, 0.0, -0.5], [1.0, 0.0, 0.0]).is_none());
        let r = ray([-5.0, 0.0, 0.5], [1.0, 0.0, 0.0]);
        let g = c.hit_geometry(&r, &c.intersect(&r, 0.0, f32::INFINITY).unwrap());
        assert_vec_close(g.geometric_normal, v(-1.0, 0.0, 1.0).normalize(), 1e-5);
        // Parallel to the side (a = 0): one crossing.
        let t = hit_t(&c, [-2.0, 0.0, -1.0], [1.0, 0.0, 1.0]);
        assert!(
            t.is_none(),
            "a ray along a line parallel to the side, outside, misses"
        );
        // (-0.5 + s, -0.5 + s) meets x = 1 - z at s = 1: the point (0.5, 0, 0.5).
        let t = hit_t(&c, [-0.5, 0.0, -0.5], [1.0, 0.0, 1.0]).unwrap();
        assert_close(t, 2.0f32.sqrt(), 1e-5);
        // Truncated cone: radius 2 at the base, 1 at the top.
        let c = Cone::new(2.0, v(0.0, 0.0, 0.0), 1.0, v(0.0, 0.0, 2.0)).unwrap();
        assert_close(
            hit_t(&c, [-5.0, 0.0, 1.0], [1.0, 0.0, 0.0]).unwrap(),
            3.5,
            1e-5,
        );
        let b = c.bounds();
        assert_close(b.max.x, 2.0, 1e-4);
        assert_close(b.max.z, 2.0, 1e-4);
    }

    #[test]
    fn u_turns_about_the_axis_from_rayshades_first_axis() {
        // Along +x, CoordSysTransform's canonical x is world -z and its y is
        // world +y (worked from RotationMatrix): u = 0 on the side facing
        // down, ¼ on the side facing +y, ½ on top.
        let c = Cone::cylinder(1.0, v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0)).unwrap();
        for (origin, dir, u) in [
            ([1.0, 0.0, -5.0], [0.0, 0.0, 1.0], 0.0),
            ([1.0, 5.0, 0.0], [0.0, -1.0, 0.0], 0.25),
            ([1.0, 0.0, 5.0], [0.0, 0.0, -1.0], 0.5),
        ] {
            let r = ray(origin, dir);
            let g = c.hit_geometry(&r, &c.intersect(&r, 0.0, f32::INFINITY).unwrap());
            let du = (g.uv.x - u).abs();
            assert!(du.min(1.0 - du) < 1e-4, "{origin:?}: u {}", g.uv.x);
            assert_close(g.uv.y, 0.5, 1e-4);
        }
    }

    #[test]
    fn a_cone_written_wide_end_first_has_rayshades_texture_frame() {
        // cone.c swaps the ends so that the smaller radius is the base: v is
        // 0 at the narrow end whichever end the file writes first, and the
        // same cone written either way has the same u and v at every point.
        let wide_first = Cone::new(1.0, v(0.0, 0.0, 0.0), 0.25, v(0.0, 0.0, 2.0)).unwrap();
        let narrow_first = Cone::new(0.25, v(0.0, 0.0, 2.0), 1.0, v(0.0, 0.0, 0.0)).unwrap();
        for (x, z) in [(0.3, 1.7), (-0.5, 1.0), (0.7, 0.4)] {
            let r = ray([x, -5.0, z], [0.0, 1.0, 0.0]);
            let a = wide_first.intersect(&r, 0.0, f32::INFINITY).unwrap();
            let b = narrow_first.intersect(&r, 0.0, f32::INFINITY).unwrap();
            let (ga, gb) = (
                wide_first.hit_geometry(&r, &a),
                narrow_first.hit_geometry(&r, &b),
            );
            assert_close(a.t, b.t, 1e-5);
            assert_close(ga.uv.x, gb.uv.x, 1e-5);
            assert_close(ga.uv.y, gb.uv.y, 1e-5);
            // v runs from the narrow end (z = 2) to the wide one (z = 0).
            assert_close(ga.uv.y, 1.0 - ga.point.z / 2.0, 1e-4);
            assert_vec_close(ga.geometric_normal, gb.geometric_normal, 1e-5);
        }
        // Radii closer than 1e-5 keep the ends as written (a cylinder there).
        let nearly = Cone::new(0.5, v(0.0, 0.0, 0.0), 0.499995, v(0.0, 0.0, 2.0)).unwrap();
        let r = ray([0.0, -5.0, 0.5], [0.0, 1.0, 0.0]);
        let g = nearly.hit_geometry(&r, &nearly.intersect(&r, 0.0, f32::INFINITY).unwrap());
        assert_close(g.uv.y, 0.25, 1e-4);
    }

    #[test]
    fn radii_of_opposite_signs_make_rayshades_double_cone() {
        // Radius -0.5 at z = -1 to 0.5 at z = 1: |r| = |z| / 2, both nappes.
        let c = Cone::new(-0.5, v(0.0, 0.0, -1.0), 0.5, v(0.0, 0.0, 1.0)).unwrap();
        for z in [0.5, -0.5] {
            let r = ray([-5.0, 0.0, z], [1.0, 0.0, 0.0]);
            let hit = c.intersect(&r, 0.0, f32::INFINITY).unwrap();
            assert_close(hit.t, 4.75, 1e-5);
            let g = c.hit_geometry(&r, &hit);
            assert_vec_close(g.point, v(-0.25, 0.0, z), 1e-5);
            // cone.c's normal, (x z, y z, -(x² + y²)) on its canonical cone
            // (here scaled by 0.5, 0.5, 1), taken back to world space: it
            // points away from the axis on the upper nappe and toward it on
            // the lower one.
            let (x, cz) = (-0.25 / 0.5, z);
            let rayshade = v(x * cz / 0.5, 0.0, -(x * x)).normalize();
            assert_vec_close(g.geometric_normal, rayshade, 1e-5);
            assert_vec_close(c.normal(&r, &hit), rayshade, 1e-5);
        }
        // The waist: a ray along z = 0, 0.01 off the axis, passes the point.
        assert!(hit_t(&c, [-5.0, 0.01, 0.0], [1.0, 0.0, 0.0]).is_none());
        // The bounds hold the wider end: 0.5 at both ends.
        let b = c.bounds();
        assert_close(b.min.x, -0.5, 1e-4);
        assert_close(b.max.y, 0.5, 1e-4);
        // Unequal nappes, the negative radius at the apex end.
        let c = Cone::new(0.6, v(0.0, 0.0, 0.0), -0.2, v(0.0, 0.0, 2.0)).unwrap();
        // The radius is 0.6 - 0.4 z: zero at z = 1.5, -0.2 at z = 2.
        assert_close(
            hit_t(&c, [-5.0, 0.0, 1.75], [1.0, 0.0, 0.0]).unwrap(),
            4.9,
            1e-5,
        );
    }

    #[test]
    fn degenerate_cones_are_rejected() {
        // Both negative (Rayshade draws nothing) and a negative radius beside
        // a zero one (Rayshade stops: a singular matrix).
        assert_eq!(
            Cone::new(-0.2, Vec3::ZERO, -0.6, Vec3::Z).unwrap_err(),
            GeometryError::NegativeRadius
        );
        assert_eq!(
            Cone::new(0.0, Vec3::ZERO, -0.5, Vec3::Z).unwrap_err(),
            GeometryError::NegativeRadius
        );
        assert_eq!(
            Cone::cylinder(-1.0, Vec3::ZERO, Vec3::Z).unwrap_err(),
            GeometryError::NegativeRadius
        );
        assert_eq!(
            Cone::new(0.0, Vec3::ZERO, 0.0, Vec3::Z).unwrap_err(),
            GeometryError::ZeroRadius
        );
        assert!(matches!(
            Cone::cylinder(1.0, Vec3::Z, Vec3::Z),
            Err(GeometryError::Degenerate(_))
        ));
        assert_eq!(
            Cone::cylinder(1.0, v(f32::NAN, 0.0, 0.0), Vec3::Z).unwrap_err(),
            GeometryError::NonFinite
        );
    }

    #[test]
    fn oblique_cylinder_bounds_contain_hits() {
        let c = Cone::cylinder(0.5, v(1.0, 2.0, 3.0), v(4.0, -1.0, 5.0)).unwrap();
        let b = c.bounds();
        for i in 0..50 {
            let s = i as f32 / 49.0;
            let target = v(1.0, 2.0, 3.0).lerp(v(4.0, -1.0, 5.0), s);
            let origin = target + v(10.0, 3.0, -7.0);
            let r = Ray::new(origin, (target - origin).normalize());
            if let Some(hit) = c.intersect(&r, 0.0, f32::INFINITY) {
                let p = c.hit_geometry(&r, &hit).point;
                assert!(
                    p.min(b.min) == b.min && p.max(b.max) == b.max,
                    "{p:?} outside {b:?}"
                );
            }
        }
    }
}
