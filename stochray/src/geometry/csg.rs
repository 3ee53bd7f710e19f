//! Constructive solid geometry of two closed objects (Rayshade's `csg.c`
//! semantics): `union`, `intersect` and `difference`. Operands may be any
//! shape, including groups and other CSG objects, so CSG nests.
//!
//! The ray is walked through the operands' surface crossings in order. Whether
//! a crossing enters or leaves an operand is read from the operand's outward
//! normal, and whether the ray starts inside an operand from its first
//! crossing (a ray whose first crossing leaves started inside). The CSG
//! surface is the first crossing at which "inside the combination" changes.
//! The hit reports the surface of the operand crossed; in a difference the
//! subtracted operand's normal is flipped, as it bounds the result from outside.

use super::{HitGeometry, Shape, ShapeHit};
use crate::math::{Aabb, Ray};
use crate::scene::description::CsgOperation;

/// Crossings examined per ray before giving up (a bound for malformed,
/// non-closed operands; closed ones need at most the sum of their crossings).
const MAX_CROSSINGS: usize = 256;

#[derive(Debug)]
pub struct Csg {
    operation: CsgOperation,
    /// The operands and their materials.
    operands: [(Shape, u32); 2],
    bounds: Option<Aabb>,
}

#[derive(Clone, Copy)]
struct Crossing {
    /// The operand's own hit (its path leads to the part crossed).
    hit: ShapeHit,
    entering: bool,
}

impl Csg {
    pub fn new(operation: CsgOperation, left: (Shape, u32), right: (Shape, u32)) -> Csg {
        let (a, b) = (left.0.bounds(), right.0.bounds());
        let bounds = match operation {
            CsgOperation::Union => a.zip(b).map(|(a, b)| a.union(b)),
            CsgOperation::Intersection => match (a, b) {
                (Some(a), Some(b)) => Some(Aabb {
                    min: a.min.max(b.min),
                    max: a.max.min(b.max),
                }),
                (one, other) => one.or(other),
            },
            CsgOperation::Difference => a,
        };
        Csg {
            operation,
            operands: [left, right],
            bounds,
        }
    }

    fn inside(&self, in_left: bool, in_right: bool) -> bool {
        match self.operation {
            CsgOperation::Union => in_left || in_right,
            CsgOperation::Intersection => in_left && in_right,
            CsgOperation::Difference => in_left && !in_right,
        }
    }

    fn crossing(shape: &Shape, ray: &Ray, after: f32) -> Option<Crossing> {
        let hit = shape.intersect(ray, after, f32::INFINITY)?;
        // Only the normal's side matters: skip texture coordinates.
        let normal = shape.hit_surface_untextured(ray, &hit).0.geometric_normal;
        Some(Crossing {
            hit,
            entering: normal.dot(ray.dir) < 0.0,
        })
    }

    /// The crossing that is the surface: the operand's hit, the operand's
    /// index added to its path.
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let mut next = [
            Self::crossing(&self.operands[0].0, ray, t_min),
            Self::crossing(&self.operands[1].0, ray, t_min),
        ];
        let mut inside = next.map(|c| c.is_some_and(|c| !c.entering));
        for _ in 0..MAX_CROSSINGS {
            let (side, crossing) = match next {
                [None, None] => return None,
                [Some(a), Some(b)] if b.hit.t < a.hit.t => (1, b),
                [Some(a), _] => (0, a),
                [None, Some(b)] => (1, b),
            };
            if crossing.hit.t >= t_max {
                return None;
            }
            let before = self.inside(inside[0], inside[1]);
            inside[side] = crossing.entering;
            if self.inside(inside[0], inside[1]) != before {
                return Some(ShapeHit {
                    path: crossing.hit.path.push(side as u32, 1),
                    ..crossing.hit
                });
            }
            next[side] = Self::crossing(&self.operands[side].0, ray, crossing.hit.t);
        }
        None
    }

    pub fn hit_surface(&self, ray: &Ray, hit: &ShapeHit) -> (HitGeometry, Option<u32>) {
        match hit.path.pop(1) {
            Some((side, path)) => {
                self.operand_surface(side as usize, ray, &ShapeHit { path, ..*hit })
            }
            None => self.surface_near(ray, hit.t),
        }
    }

    /// The surface of operand `side` at its own hit `hit`; the subtracted
    /// operand of a difference faces the other way.
    fn operand_surface(
        &self,
        side: usize,
        ray: &Ray,
        hit: &ShapeHit,
    ) -> (HitGeometry, Option<u32>) {
        let (shape, material) = &self.operands[side];
        let (mut geometry, inner) = shape.hit_surface(ray, hit);
        if self.operation == CsgOperation::Difference && side == 1 {
            geometry.geometric_normal = -geometry.geometric_normal;
            geometry.shading_normal = -geometry.shading_normal;
        }
        (geometry, Some(inner.unwrap_or(*material)))
    }

    /// For a hit whose path was lost (see [`super::HitPath`]): the nearer
    /// operand surface from just before `t`.
    fn surface_near(&self, ray: &Ray, t: f32) -> (HitGeometry, Option<u32>) {
        let before = t * (1.0 - 1e-4);
        let hits = self
            .operands
            .each_ref()
            .map(|(shape, _)| shape.intersect(ray, before, f32::INFINITY));
        match hits {
            [Some(a), Some(b)] if b.t < a.t => self.operand_surface(1, ray, &b),
            [Some(a), _] => self.operand_surface(0, ray, &a),
            [None, Some(b)] => self.operand_surface(1, ray, &b),
            [None, None] => (HitGeometry::facing(ray, t), None),
        }
    }

    pub fn bounds(&self) -> Option<Aabb> {
        self.bounds
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::{AxisBox, Sphere};
    use super::*;
    use crate::math::Vec3;
    use std::sync::Arc;

    fn sphere(c: Vec3, r: f32) -> Shape {
        Shape::Sphere(Sphere::new(c, r).unwrap())
    }

    fn cube(half: f32) -> Shape {
        Shape::Box(AxisBox::new(Vec3::splat(-half), Vec3::splat(half)).unwrap())
    }

    fn csg(op: CsgOperation, a: Shape, b: Shape) -> Csg {
        Csg::new(op, (a, 1), (b, 2))
    }

    #[test]
    fn difference_dents_where_the_sphere_was() {
        // A cube minus a sphere centred on its front face (y = -1): a dent.
        let d = csg(
            CsgOperation::Difference,
            cube(1.0),
            sphere(v(0.0, -1.0, 0.0), 0.5),
        );
        // Through the middle of the dent: the dent's floor at y = -0.5, normal
        // flipped to face the ray (out of the solid, toward -y).
        let r = ray([0.0, -5.0, 0.0], [0.0, 1.0, 0.0]);
        let hit = d.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 4.5, 1e-5);
        let (g, m) = d.hit_surface(&r, &hit);
        assert_eq!(m, Some(2), "the subtracted part's surface");
        assert_vec_close(g.geometric_normal, v(0.0, -1.0, 0.0), 1e-5);
        // Beside the dent: the cube's face at y = -1.
        let r = ray([0.8, -5.0, 0.8], [0.0, 1.0, 0.0]);
        let hit = d.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 4.0, 1e-5);
        assert_eq!(d.hit_surface(&r, &hit).1, Some(1));
    }

    #[test]
    fn a_tunnel_through_a_difference_lets_rays_through() {
        // A box minus a long thin box along y: rays down the tunnel miss.
        let tunnel = Shape::Box(AxisBox::new(v(-0.2, -2.0, -0.2), v(0.2, 2.0, 0.2)).unwrap());
        let d = csg(CsgOperation::Difference, cube(1.0), tunnel);
        assert!(d
            .intersect(&ray([0.0, -5.0, 0.0], [0.0, 1.0, 0.0]), 0.0, f32::INFINITY)
            .is_none());
        assert!(d
            .intersect(&ray([0.5, -5.0, 0.0], [0.0, 1.0, 0.0]), 0.0, f32::INFINITY)
            .is_some());
        // Sideways through the tunnel's walls: enter at x=-1, exit into the
        // tunnel at x=-0.2.
        let r = ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let first = d.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_close(first.t, 4.0, 1e-5);
        let second = d.intersect(&r, first.t, f32::INFINITY).unwrap();
        assert_close(second.t, 4.8, 1e-5);
        let (g, _) = d.hit_surface(&r, &second);
        assert_vec_close(g.geometric_normal, v(1.0, 0.0, 0.0), 1e-5);
    }

    /// Deterministic pseudo-random numbers in [0, 1) for the membership tests.
    fn uniform(state: &mut u64) -> f32 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 40) as f32 / (1u64 << 24) as f32
    }

    #[test]
    fn classification_matches_point_membership_on_random_rays() {
        let (ca, ra) = (v(-0.4, 0.0, 0.0), 1.0);
        let (cb, rb) = (v(0.5, 0.2, 0.0), 0.8);
        let in_a = |p: Vec3| (p - ca).length() < ra;
        let in_b = |p: Vec3| (p - cb).length() < rb;
        let mut state = 1u64;
        for (op, member) in [
            (
                CsgOperation::Union,
                &(|p| in_a(p) || in_b(p)) as &dyn Fn(Vec3) -> bool,
            ),
            (CsgOperation::Intersection, &|p| in_a(p) && in_b(p)),
            (CsgOperation::Difference, &|p| in_a(p) && !in_b(p)),
        ] {
            let shape = csg(op, sphere(ca, ra), sphere(cb, rb));
            let mut hits = 0;
            for _ in 0..300 {
                let origin = v(
                    uniform(&mut state) * 6.0 - 3.0,
                    uniform(&mut state) * 6.0 - 3.0,
                    uniform(&mut state) * 2.0 - 1.0,
                );
                let target = v(
                    uniform(&mut state) * 2.0 - 1.0,
                    uniform(&mut state) * 2.0 - 1.0,
                    uniform(&mut state) * 1.0 - 0.5,
                );
                let r = Ray::new(origin, (target - origin).normalize());
                // Walk every CSG surface along the ray: membership must flip at
                // each, and nowhere between.
                let mut t = 0.0;
                let mut inside = member(origin);
                for _ in 0..8 {
                    let next = shape.intersect(&r, t, f32::INFINITY);
                    let end = next.map_or(10.0, |h| h.t);
                    // Between surfaces membership is constant.
                    for k in 1..8 {
                        let s = t + (end - t) * k as f32 / 8.0;
                        let p = r.at(s);
                        let near_surface = ((p - ca).length() - ra).abs() < 1e-3
                            || ((p - cb).length() - rb).abs() < 1e-3;
                        if !near_surface {
                            assert_eq!(member(p), inside, "{op:?} at t = {s}");
                        }
                    }
                    let Some(hit) = next else { break };
                    hits += 1;
                    let (g, _) = shape.hit_surface(&r, &hit);
                    // Entering the solid iff the (outward) normal faces the ray.
                    assert_eq!(g.geometric_normal.dot(r.dir) < 0.0, !inside, "{op:?}");
                    inside = !inside;
                    t = hit.t;
                }
            }
            assert!(hits > 100, "{op:?}: only {hits} surface crossings tested");
        }
    }

    #[test]
    fn csg_nests_and_reports_inner_materials() {
        let inner = Shape::Csg(Arc::new(csg(
            CsgOperation::Union,
            sphere(v(-1.0, 0.0, 0.0), 1.0),
            sphere(v(1.0, 0.0, 0.0), 1.0),
        )));
        let outer = Csg::new(CsgOperation::Intersection, (inner, 9), (cube(1.5), 3));
        let r = ray([-1.0, -5.0, 0.0], [0.0, 1.0, 0.0]);
        let hit = outer.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 4.0, 1e-5);
        assert_eq!(outer.hit_surface(&r, &hit).1, Some(1));
        // Clipped by the cube at x = -1.5.
        let r = ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let hit = outer.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 3.5, 1e-5);
        assert_eq!(outer.hit_surface(&r, &hit).1, Some(3));
    }
}
