//! Axis-aligned boxes between two corners (Rayshade's `box`): a closed solid, so a
//! ray from inside meets the face where it leaves.
//!
//! `ShapeHit::param.x` is the face that was hit: `2 × axis + 1` for the face at the
//! box's maximum along that axis (normal `+axis`), `2 × axis` for the minimum face.
//!
//! Texture coordinates as Rayshade's: its box has no (u, v) of its own, so a
//! primitive-space mapping (`map uv`, the default of `image` and `stripe`) sees
//! (u, v) = (0, 0) everywhere on it, with dP/du = x and dP/dv = y (`PrimUV`'s
//! defaults). A texture that should vary over a box takes a `planar`,
//! `cylindrical` or `spherical` mapping.

use super::{check_finite, GeometryError, HitGeometry, ShapeHit};
use crate::math::{Aabb, Ray, RayPacket, Vec2, Vec3, F4, PACKET_LANES};

/// A ray's slab test against a box ([`AxisBox::slabs`]).
struct Slabs {
    near: [f32; 3],
    far: [f32; 3],
    positive: [bool; 3],
    entry: f32,
    exit: f32,
}

impl Slabs {
    /// The entry, or else the exit, beyond `t_min`, with its face: that of
    /// the first axis reaching the entry (or exit) distance, the one a scan
    /// keeping strict improvements would keep.
    #[inline(always)]
    fn first_beyond(&self, t_min: f32) -> Option<ShapeHit> {
        let (t, face) = if self.entry > t_min {
            let axis = (0..3).find(|&a| self.near[a] == self.entry).unwrap_or(0);
            (self.entry, 2 * axis + !self.positive[axis] as usize)
        } else if self.exit > t_min {
            let axis = (0..3).find(|&a| self.far[a] == self.exit).unwrap_or(0);
            (self.exit, 2 * axis + self.positive[axis] as usize)
        } else {
            return None;
        };
        Some(ShapeHit::new(t, Vec2::new(face as f32, 0.0)))
    }
}

#[derive(Clone, Debug)]
pub struct AxisBox {
    min: Vec3,
    max: Vec3,
}

fn axis_unit(axis: usize) -> Vec3 {
    match axis {
        0 => Vec3::X,
        1 => Vec3::Y,
        _ => Vec3::Z,
    }
}

fn with_component(mut v: Vec3, axis: usize, value: f32) -> Vec3 {
    match axis {
        0 => v.x = value,
        1 => v.y = value,
        _ => v.z = value,
    }
    v
}

impl AxisBox {
    pub fn new(corner_a: Vec3, corner_b: Vec3) -> Result<AxisBox, GeometryError> {
        check_finite(corner_a)?;
        check_finite(corner_b)?;
        let b = AxisBox {
            min: corner_a.min(corner_b),
            max: corner_a.max(corner_b),
        };
        let size = b.max - b.min;
        if !size.is_finite() {
            return Err(GeometryError::NonFinite);
        }
        if size.min_component() <= 0.0 {
            return Err(GeometryError::Degenerate("box has zero thickness"));
        }
        Ok(b)
    }

    /// Slab test; the face is worked out only for a hit.
    ///
    /// Branch-free over the axes: a direction component of ±0 makes its
    /// reciprocal ±∞, so a ray parallel to a slab gets (−∞, +∞) from it when
    /// inside (NaN on a face plane, which the comparisons skip: the slab is
    /// inclusive) and an empty interval when outside, as if that axis were
    /// tested by hand. Which plane is near follows the reciprocal's sign, so
    /// the planes keep their order also for ±∞.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let slabs = self.slabs(ray)?;
        let hit = slabs.first_beyond(t_min)?;
        (hit.t < t_max).then_some(hit)
    }

    /// Both crossings beyond `t_min` from one slab test, nearest first: what
    /// [`Self::intersect`] finds from `t_min` and then from that first hit's
    /// `t` on (a CSG operand's list of its crossings).
    #[inline]
    pub fn crossings(&self, ray: &Ray, t_min: f32) -> [Option<ShapeHit>; 2] {
        let Some(slabs) = self.slabs(ray) else {
            return [None, None];
        };
        let beyond = |after: f32| {
            slabs
                .first_beyond(after)
                .filter(|hit| hit.t < f32::INFINITY)
        };
        let first = beyond(t_min);
        [first, first.and_then(|hit| beyond(hit.t))]
    }

    /// The slab test: the ray's entry and exit, and each axis' planes.
    #[inline(always)]
    fn slabs(&self, ray: &Ray) -> Option<Slabs> {
        let d = ray.dir;
        let inv = Vec3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
        let t_lo = (self.min - ray.origin).mul_elem(inv);
        let t_hi = (self.max - ray.origin).mul_elem(inv);
        let positive = [inv.x > 0.0, inv.y > 0.0, inv.z > 0.0];
        let mut near = [0.0f32; 3];
        let mut far = [0.0f32; 3];
        let mut entry = f32::NEG_INFINITY;
        let mut exit = f32::INFINITY;
        for axis in 0..3 {
            (near[axis], far[axis]) = if positive[axis] {
                (t_lo[axis], t_hi[axis])
            } else {
                (t_hi[axis], t_lo[axis])
            };
            // `if a > b { a } else { b }`: skips a NaN, as the test by hand did.
            entry = if near[axis] > entry {
                near[axis]
            } else {
                entry
            };
            exit = if far[axis] < exit { far[axis] } else { exit };
        }
        (entry <= exit).then_some(Slabs {
            near,
            far,
            positive,
            entry,
            exit,
        })
    }

    /// [`Self::intersect`] for each ray of a packet, as
    /// [`super::Sphere::intersect_packet`], with each lane's hit (the face
    /// found for the lanes hit only).
    #[inline]
    pub fn intersect_packet(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: &[f32; PACKET_LANES],
    ) -> (u32, [ShapeHit; PACKET_LANES]) {
        let mut near = [F4::splat(0.0); 3];
        let mut far = [F4::splat(0.0); 3];
        let mut positive = [0u32; 3];
        let mut entry = F4::splat(f32::NEG_INFINITY);
        let mut exit = F4::splat(f32::INFINITY);
        let one = F4::splat(1.0);
        for axis in 0..3 {
            let o = rays.origin[axis];
            let inv = one / rays.dir[axis];
            let t_lo = (F4::splat(self.min[axis]) - o) * inv;
            let t_hi = (F4::splat(self.max[axis]) - o) * inv;
            let up = inv.gt(F4::splat(0.0));
            positive[axis] = up.bits();
            let (n, f) = (F4::select(up, t_lo, t_hi), F4::select(up, t_hi, t_lo));
            near[axis] = n;
            far[axis] = f;
            entry = F4::select(n.gt(entry), n, entry);
            exit = F4::select(f.lt(exit), f, exit);
        }
        let t_min_lanes = F4::splat(t_min);
        let nearest = F4::select(entry.gt(t_min_lanes), entry, exit);
        let t = nearest.0;
        let mask = (!entry.gt(exit) & nearest.gt(t_min_lanes) & nearest.lt(F4(*t_max))).bits();
        let (entry, exit) = (entry.0, exit.0);
        let up = |axis: usize, lane: usize| positive[axis] >> lane & 1 == 1;
        let mut hits = [ShapeHit::new(0.0, Vec2::default()); PACKET_LANES];
        let mut lanes = mask;
        while lanes != 0 {
            let lane = lanes.trailing_zeros() as usize;
            lanes &= lanes - 1;
            let face = if entry[lane] > t_min {
                let axis = (0..3)
                    .find(|&a| near[a].0[lane] == entry[lane])
                    .unwrap_or(0);
                2 * axis + !up(axis, lane) as usize
            } else {
                let axis = (0..3).find(|&a| far[a].0[lane] == exit[lane]).unwrap_or(0);
                2 * axis + up(axis, lane) as usize
            };
            hits[lane] = ShapeHit::new(t[lane], Vec2::new(face as f32, 0.0));
        }
        (mask, hits)
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let face = (hit.param.x as usize).min(5);
        let axis = face / 2;
        let on_max = face % 2 == 1;
        let face_value = if on_max {
            self.max[axis]
        } else {
            self.min[axis]
        };
        // Put the point exactly on its face, inside the face's rectangle.
        let point = with_component(ray.at(hit.t), axis, face_value)
            .max(self.min)
            .min(self.max);
        let normal = Self::normal(hit);
        HitGeometry {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv: Vec2::new(0.0, 0.0),
            dpdu: Vec3::X,
            dpdv: Vec3::Y,
        }
    }

    /// The outward normal of the face hit.
    #[inline]
    pub fn normal(hit: &ShapeHit) -> Vec3 {
        let face = (hit.param.x as usize).min(5);
        let axis = axis_unit(face / 2);
        if face % 2 == 1 {
            axis
        } else {
            -axis
        }
    }

    pub fn bounds(&self) -> Aabb {
        Aabb {
            min: self.min,
            max: self.max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    /// A random unit direction whose components are +0 or -0 a tenth of the
    /// time each (rays parallel to the faces, the slab test's hard case), from
    /// `unit`'s uniform draws; `None` if all three came out zero.
    fn edge_direction(unit: &mut impl FnMut() -> f32) -> Option<Vec3> {
        let mut dir = [0.0f32; 3];
        for c in &mut dir {
            let u = unit();
            *c = match (u * 10.0) as u32 {
                0 => 0.0,
                1 => -0.0,
                _ => u - 0.5,
            };
        }
        Vec3::new(dir[0], dir[1], dir[2]).try_normalize()
    }

    fn cube() -> AxisBox {
        AxisBox::new(v(1.0, 1.0, 1.0), v(-1.0, -1.0, -1.0)).unwrap()
    }

    fn geometry(b: &AxisBox, r: &Ray, t_min: f32) -> (ShapeHit, HitGeometry) {
        let hit = b.intersect(r, t_min, f32::INFINITY).unwrap();
        (hit, b.hit_geometry(r, &hit))
    }

    #[test]
    fn hit_each_face_with_outward_normal() {
        let b = cube();
        for axis in 0..3 {
            for sign in [1.0f32, -1.0] {
                let n = axis_unit(axis) * sign;
                let origin = with_component(v(0.1, 0.2, 0.3), axis, 5.0 * sign);
                let r = Ray::new(origin, -n);
                let (hit, g) = geometry(&b, &r, 0.0);
                assert_close(hit.t, 4.0, 1e-6);
                assert_vec_close(g.geometric_normal, n, 0.0);
                assert_close(g.point[axis], sign, 0.0);
            }
        }
    }

    #[test]
    fn oblique_hit_at_analytic_distance() {
        let b = AxisBox::new(v(0.0, 0.0, 0.0), v(2.0, 3.0, 4.0)).unwrap();
        // From (-1, 1, 1) along (1, 1, 0)/√2: enters x = 0 at t = √2.
        let r = ray([-1.0, 1.0, 1.0], [1.0, 1.0, 0.0]);
        let (hit, g) = geometry(&b, &r, 0.0);
        assert_close(hit.t, 2.0f32.sqrt(), 1e-6);
        assert_vec_close(g.geometric_normal, -Vec3::X, 0.0);
    }

    #[test]
    fn misses_beside_behind_and_beyond_t_max() {
        let b = cube();
        let beside = ray([1.5, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert!(b.intersect(&beside, 0.0, f32::INFINITY).is_none());
        let behind = ray([0.0, 0.0, 5.0], [0.0, 0.0, 1.0]);
        assert!(b.intersect(&behind, 0.0, f32::INFINITY).is_none());
        let toward = ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert!(b.intersect(&toward, 0.0, 4.0).is_none());
        assert!(b.intersect(&toward, 0.0, 4.01).is_some());
        // Diagonal that passes by a corner.
        let by_corner = ray([3.0, 0.0, 0.0], [-1.0, 1.0, 0.0]);
        assert!(b.intersect(&by_corner, 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn from_inside_meets_the_exit_face() {
        let b = cube();
        let r = ray([0.5, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let (hit, g) = geometry(&b, &r, 1e-4);
        assert_close(hit.t, 1.0, 1e-6);
        assert_vec_close(g.geometric_normal, Vec3::Y, 0.0);
        // Starting on a face and going in: the far face.
        let r = ray([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let (hit, g) = geometry(&b, &r, 1e-4);
        assert_close(hit.t, 2.0, 1e-6);
        assert_vec_close(g.geometric_normal, Vec3::X, 0.0);
    }

    #[test]
    fn ray_sliding_along_a_face_counts_as_inside_that_slab() {
        // dir.x = 0 with the origin on the x = 1 face: the slab is inclusive.
        let b = cube();
        let r = ray([1.0, -5.0, 0.0], [0.0, 1.0, 0.0]);
        let (hit, g) = geometry(&b, &r, 0.0);
        assert_close(hit.t, 4.0, 1e-6);
        assert_vec_close(g.geometric_normal, -Vec3::Y, 0.0);
    }

    #[test]
    fn every_face_has_rayshades_default_uv() {
        // Rayshade's box has no uv method; `PrimUV` then gives (0, 0) with
        // dP/du = x, dP/dv = y on every face.
        let b = AxisBox::new(v(0.0, 0.0, 0.0), v(2.0, 4.0, 8.0)).unwrap();
        for (origin, dir) in [
            ([5.0, 1.0, 6.0], [-1.0, 0.0, 0.0]),
            ([1.0, -3.0, 2.0], [0.0, 1.0, 0.0]),
            ([0.5, 3.0, 10.0], [0.0, 0.0, -1.0]),
        ] {
            let (_, g) = geometry(&b, &ray(origin, dir), 0.0);
            assert_eq!(g.uv, Vec2::new(0.0, 0.0));
            assert_vec_close(g.dpdu, Vec3::X, 0.0);
            assert_vec_close(g.dpdv, Vec3::Y, 0.0);
            assert_vec_close(g.geometric_normal, -v(dir[0], dir[1], dir[2]), 0.0);
        }
    }

    /// The slab test as it was written before it was made branch-free: axis
    /// by axis, a parallel axis tested by hand, faces kept as it goes.
    fn intersect_by_axis(b: &AxisBox, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let (mut entry, mut entry_face) = (f32::NEG_INFINITY, 0);
        let (mut exit, mut exit_face) = (f32::INFINITY, 0);
        for axis in 0..3 {
            let (o, d) = (ray.origin[axis], ray.dir[axis]);
            let (lo, hi) = (b.min[axis], b.max[axis]);
            if d == 0.0 {
                if o < lo || o > hi {
                    return None;
                }
                continue;
            }
            let inv = 1.0 / d;
            let (t_lo, t_hi) = ((lo - o) * inv, (hi - o) * inv);
            let (near, near_face, far, far_face) = if d > 0.0 {
                (t_lo, 2 * axis, t_hi, 2 * axis + 1)
            } else {
                (t_hi, 2 * axis + 1, t_lo, 2 * axis)
            };
            if near > entry {
                (entry, entry_face) = (near, near_face);
            }
            if far < exit {
                (exit, exit_face) = (far, far_face);
            }
        }
        if entry > exit {
            return None;
        }
        let (t, face) = if entry > t_min {
            (entry, entry_face)
        } else if exit > t_min {
            (exit, exit_face)
        } else {
            return None;
        };
        (t < t_max).then_some(ShapeHit::new(t, Vec2::new(face as f32, 0.0)))
    }

    #[test]
    fn branch_free_slabs_give_the_same_hits_and_faces_bit_for_bit() {
        let b = AxisBox::new(v(-1.0, -0.5, 0.0), v(1.0, 2.0, 0.25)).unwrap();
        let mut rng = crate::sampling::rng::SplitMix64::new(11);
        let mut unit = || (rng.next() >> 40) as f32 / (1u64 << 24) as f32;
        // Coordinates on the faces' planes, and components of ±0, on purpose.
        let pick = |u: f32, axis: usize, from: &AxisBox| match (u * 8.0) as u32 {
            0 => from.min[axis],
            1 => from.max[axis],
            _ => (u - 0.5) * 6.0,
        };
        let mut hits = 0;
        for _ in 0..200_000 {
            let origin = Vec3::new(
                pick(unit(), 0, &b),
                pick(unit(), 1, &b),
                pick(unit(), 2, &b),
            );
            let Some(dir) = edge_direction(&mut unit) else {
                continue;
            };
            let r = Ray::new(origin, dir);
            let t_min = if unit() < 0.5 { 0.0 } else { 1e-4 };
            let t_max = if unit() < 0.5 { f32::INFINITY } else { 3.0 };
            let ours = b.intersect(&r, t_min, t_max);
            let reference = intersect_by_axis(&b, &r, t_min, t_max);
            assert_eq!(
                ours.map(|h| (h.t.to_bits(), h.param)),
                reference.map(|h| (h.t.to_bits(), h.param)),
                "origin {origin:?} dir {dir:?}"
            );
            hits += ours.is_some() as u32;
        }
        assert!(hits > 20_000, "too few hits to mean anything: {hits}");
    }

    #[test]
    fn both_crossings_from_one_slab_test_are_two_queries() {
        // `crossings` (one slab test) against `intersect` asked twice, the
        // second time from the first hit, bit for bit with the faces, on rays
        // from outside, inside and on the faces' planes, components of ±0 on
        // purpose; and the two crossings of a ray that enters lie on the
        // box's faces at the slab test's analytic entry and exit.
        let b = AxisBox::new(v(-1.0, -0.5, 0.0), v(1.0, 2.0, 0.25)).unwrap();
        let mut rng = crate::sampling::rng::SplitMix64::new(5);
        let mut unit = || (rng.next() >> 40) as f32 / (1u64 << 24) as f32;
        let pick = |u: f32, axis: usize| match (u * 8.0) as u32 {
            0 => b.min[axis],
            1 => b.max[axis],
            _ => (u - 0.5) * 6.0,
        };
        let mut pairs = 0;
        for _ in 0..100_000 {
            let origin = Vec3::new(pick(unit(), 0), pick(unit(), 1), pick(unit(), 2));
            let Some(dir) = edge_direction(&mut unit) else {
                continue;
            };
            let r = Ray::new(origin, dir);
            let from = [0.0, 1e-4, unit() * 3.0][(unit() * 3.0) as usize % 3];
            let first = b.intersect(&r, from, f32::INFINITY);
            let second = first.and_then(|hit| b.intersect(&r, hit.t, f32::INFINITY));
            let bits = |h: [Option<ShapeHit>; 2]| h.map(|h| h.map(|h| (h.t.to_bits(), h.param)));
            assert_eq!(
                bits(b.crossings(&r, from)),
                bits([first, second]),
                "{r:?} from {from}"
            );
            if let (Some(a), Some(c)) = (first, second) {
                pairs += 1;
                assert!(a.t < c.t);
                for hit in [a, c] {
                    let p = r.at(hit.t);
                    let face = hit.param.x as usize;
                    let plane = if face % 2 == 1 { b.max } else { b.min }[face / 2];
                    assert!((p[face / 2] - plane).abs() < 1e-5, "{p:?} off face {face}");
                }
            }
        }
        assert!(pairs > 2_000, "only {pairs} pairs of crossings");
    }

    #[test]
    fn degenerate_boxes_are_rejected() {
        assert_eq!(
            AxisBox::new(v(0.0, 0.0, 0.0), v(1.0, 0.0, 1.0)).unwrap_err(),
            GeometryError::Degenerate("box has zero thickness")
        );
        assert_eq!(
            AxisBox::new(v(0.0, 0.0, 0.0), v(1.0, f32::NAN, 1.0)).unwrap_err(),
            GeometryError::NonFinite
        );
        assert_eq!(
            AxisBox::new(v(-3e38, 0.0, 0.0), v(3e38, 1.0, 1.0)).unwrap_err(),
            GeometryError::NonFinite
        );
    }
}
