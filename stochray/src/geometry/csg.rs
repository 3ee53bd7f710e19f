//! Constructive solid geometry of two objects, walked as Rayshade's `csg.c`
//! walks it: `union`, `intersect` and `difference`. Operands may be any shape,
//! including groups and other CSG objects, so CSG nests.
//!
//! Rayshade keeps no "inside" state along the ray. It looks at the next
//! crossing of each operand, and whether that crossing enters or leaves its
//! operand (from the operand's outward normal), and decides locally: in a
//! union, the nearer crossing is the surface unless the farther operand's next
//! crossing leaves it (the nearer one is then inside it), in which case the
//! nearer operand's next crossing beyond the farther one is tried; in an
//! intersection the nearer crossing is the surface if the farther operand's
//! next crossing leaves it; in a difference A − B, A's crossing is the surface
//! if B's next crossing is farther and enters B, and B's crossing is the
//! surface if A's next crossing is farther and leaves A. For closed solids
//! this is the set operation; for open surfaces (a disc, an open cylinder) it
//! is what Rayshade draws — a disc subtracted from a sphere removes nothing.
//! Each step past a crossing starts [`step_past`] beyond it, as Rayshade's
//! `EPSILON` does. The hit reports the surface of the operand crossed; in a
//! difference the subtracted operand's normal is flipped, as it bounds the
//! result from outside.

use super::{HitGeometry, Shape, ShapeHit};
use crate::math::{Aabb, Ray, Vec3};
use crate::scene::description::CsgOperation;

/// Steps of a walk per ray before giving up (a bound for malformed operands;
/// closed ones need at most the sum of their crossings).
const MAX_CROSSINGS: usize = 256;

/// Operand crossings one query of an outermost CSG object may look for, its
/// nested CSG operands' included. A walk looks at each operand at least once
/// and, where the ray is inside the other operand, again, so nested CSG can
/// cost up to 2^depth operand queries on an unlucky ray (Rayshade's walk
/// too); past this budget the query is a miss, so no ray can take long.
/// Real nesting (a few levels) stays far below it: a ray through 10 levels of
/// closed solids needs a few dozen.
const CROSSINGS_PER_QUERY: u32 = 1 << 12;

/// The budget of [`CROSSINGS_PER_QUERY`], counted per thread across nested
/// `Csg::intersect` calls: the outermost call opens it.
struct QueryBudget;

thread_local! {
    /// (nesting depth of CSG queries, crossings looked for in the outermost one)
    static QUERY: std::cell::Cell<(u32, u32)> = const { std::cell::Cell::new((0, 0)) };
}

impl QueryBudget {
    /// Opens (outermost) or joins the current query; closed when dropped.
    #[inline]
    fn enter() -> QueryBudget {
        QUERY.with(|q| {
            let (depth, spent) = q.get();
            q.set((depth + 1, if depth == 0 { 0 } else { spent }));
        });
        QueryBudget
    }

    /// Counts one crossing; false once the budget is spent.
    #[inline]
    fn spend() -> bool {
        QUERY.with(|q| {
            let (depth, spent) = q.get();
            q.set((depth, spent.saturating_add(1)));
            spent < CROSSINGS_PER_QUERY
        })
    }
}

impl Drop for QueryBudget {
    #[inline]
    fn drop(&mut self) {
        QUERY.with(|q| {
            let (depth, spent) = q.get();
            q.set((depth.saturating_sub(1), spent));
        });
    }
}

/// Where the search for the next crossing starts after one at `t`: Rayshade's
/// `EPSILON` (10⁻⁵) beyond it, or a few ulps of `t` where that is larger, so
/// that the same surface is not found again at a rounding error's distance.
#[inline]
fn step_past(t: f32) -> f32 {
    t + (t.abs() * 2e-6).max(1e-5)
}

#[derive(Debug)]
pub struct Csg {
    operation: CsgOperation,
    /// The operands and their materials.
    operands: [(Shape, u32); 2],
    bounds: Option<Aabb>,
}

/// An operand's next crossing. Whether it enters the operand is asked only
/// when a walk needs it (each walk step reads one crossing's side, and the
/// nearer operand's first crossing often never), since that costs a normal.
#[derive(Clone, Copy)]
struct Crossing<'a> {
    /// The operand's own hit (its path leads to the part crossed).
    hit: ShapeHit,
    shape: &'a Shape,
    ray: &'a Ray,
}

impl Crossing<'_> {
    /// True if the ray enters the operand here (from its outward normal;
    /// only the normal's side matters: no point, texture coordinates or
    /// materials).
    #[inline]
    fn entering(&self) -> bool {
        let normal = self.shape.normal_and_material(self.ray, &self.hit).0;
        normal.dot(self.ray.dir) < 0.0
    }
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

    fn crossing<'a>(shape: &'a Shape, ray: &'a Ray, after: f32) -> Option<Crossing<'a>> {
        if !QueryBudget::spend() {
            return None;
        }
        let hit = shape.intersect(ray, after, f32::INFINITY)?;
        Some(Crossing { hit, shape, ray })
    }

    /// The crossing that is the surface: the operand's hit, the operand's
    /// index added to its path.
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let _query = QueryBudget::enter();
        let first = |side: usize| Self::crossing(&self.operands[side].0, ray, t_min);
        let next =
            |side: usize, after: f32| Self::crossing(&self.operands[side].0, ray, step_past(after));
        let (side, crossing) = match self.operation {
            CsgOperation::Union => self.union_walk(first(0), first(1), next)?,
            CsgOperation::Intersection => self.intersection_walk(first(0)?, first(1)?, next)?,
            CsgOperation::Difference => self.difference_walk(first(0)?, first(1), next)?,
        };
        (crossing.hit.t < t_max).then(|| ShapeHit {
            path: crossing.hit.path.push(side as u32, 1),
            ..crossing.hit
        })
    }

    /// Rayshade's union: (side, crossing) of the surface, if any.
    fn union_walk<'a>(
        &self,
        a: Option<Crossing<'a>>,
        b: Option<Crossing<'a>>,
        next: impl Fn(usize, f32) -> Option<Crossing<'a>>,
    ) -> Option<(usize, Crossing<'a>)> {
        // `near` is the nearer crossing, `far` the other operand's next one.
        let (mut near, mut far) = match (a, b) {
            (None, None) => return None,
            (Some(a), Some(b)) if b.hit.t < a.hit.t => ((1, b), Some((0, a))),
            (Some(a), b) => ((0, a), b.map(|b| (1, b))),
            (None, Some(b)) => ((1, b), None),
        };
        for _ in 0..MAX_CROSSINGS {
            match far {
                Some((far_side, f)) if !f.entering() => {
                    // Inside the far operand at the near crossing: go on from
                    // the far one with the near operand's next crossing.
                    let Some(n) = next(near.0, f.hit.t) else {
                        return Some((far_side, f));
                    };
                    let near_side = near.0;
                    near = (far_side, f);
                    far = Some((near_side, n));
                }
                _ => return Some(near),
            }
        }
        None
    }

    /// Rayshade's intersection: both operands must be crossed.
    fn intersection_walk<'a>(
        &self,
        a: Crossing<'a>,
        b: Crossing<'a>,
        next: impl Fn(usize, f32) -> Option<Crossing<'a>>,
    ) -> Option<(usize, Crossing<'a>)> {
        let (mut near, mut far) = if b.hit.t < a.hit.t {
            ((1, b), (0, a))
        } else {
            ((0, a), (1, b))
        };
        for _ in 0..MAX_CROSSINGS {
            if !far.1.entering() {
                return Some(near);
            }
            let n = next(near.0, far.1.hit.t)?;
            near = far;
            far = (1 - far.0, n);
        }
        None
    }

    /// Rayshade's difference A − B: A must be crossed; B need not be.
    fn difference_walk<'a>(
        &self,
        mut a: Crossing<'a>,
        mut b: Option<Crossing<'a>>,
        next: impl Fn(usize, f32) -> Option<Crossing<'a>>,
    ) -> Option<(usize, Crossing<'a>)> {
        for _ in 0..MAX_CROSSINGS {
            match b {
                Some(bc) if bc.hit.t <= a.hit.t => {
                    if !a.entering() {
                        // Inside A where B is crossed: B's surface bounds the result.
                        return Some((1, bc));
                    }
                    b = next(1, a.hit.t);
                    if b.is_none() {
                        return Some((0, a));
                    }
                }
                Some(bc) if !bc.entering() => a = next(0, bc.hit.t)?,
                _ => return Some((0, a)),
            }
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

    /// [`Shape::normal_and_material`] of the operand crossed, the normal
    /// flipped as [`Self::operand_surface`] flips it.
    pub fn normal_and_material(&self, ray: &Ray, hit: &ShapeHit) -> (Vec3, Option<u32>) {
        let Some((side, path)) = hit.path.pop(1) else {
            let (geometry, material) = self.surface_near(ray, hit.t);
            return (geometry.geometric_normal, material);
        };
        let (shape, material) = &self.operands[side as usize];
        let (normal, inner) = shape.normal_and_material(ray, &ShapeHit { path, ..*hit });
        let normal = if self.operation == CsgOperation::Difference && side == 1 {
            -normal
        } else {
            normal
        };
        (normal, Some(inner.unwrap_or(*material)))
    }

    /// For a hit whose path was lost (see [`super::HitPath`]): the nearer
    /// operand surface from just before `t`.
    fn surface_near(&self, ray: &Ray, t: f32) -> (HitGeometry, Option<u32>) {
        let before = t * (1.0 - 1e-4);
        // Inside deep nesting every level below may search again: the query
        // budget bounds the whole search.
        let _query = QueryBudget::enter();
        let hits = self.operands.each_ref().map(|(shape, _)| {
            QueryBudget::spend()
                .then(|| shape.intersect(ray, before, f32::INFINITY))
                .flatten()
        });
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
    fn a_disc_subtracted_from_a_sphere_removes_nothing() {
        // Rayshade's walk (its image of this scene, seen from above, shows the
        // whole sphere): a ray that meets the disc from the side its normal
        // faces "enters" it, and a sphere crossing before or after that
        // stays the surface.
        let disc = || Shape::Disc(super::super::Disc::new(v(0.0, 0.0, 0.5), Vec3::Z, 2.0).unwrap());
        let d = csg(CsgOperation::Difference, sphere(Vec3::ZERO, 1.5), disc());
        for (origin, dir) in [
            ([0.3, 0.0, 5.0], [0.0, 0.0, -1.0]),
            ([1.4, 0.0, 5.0], [0.0, 0.0, -1.0]),
            ([-5.0, 0.0, 1.5], [1.0, 0.0, -0.5]),
        ] {
            let r = ray(origin, dir);
            let plain = sphere(Vec3::ZERO, 1.5)
                .intersect(&r, 0.0, f32::INFINITY)
                .unwrap();
            let hit = d.intersect(&r, 0.0, f32::INFINITY).unwrap();
            assert_close(hit.t, plain.t, 1e-5);
            assert_eq!(d.hit_surface(&r, &hit).1, Some(1), "the sphere's surface");
        }
        // From below, the disc is met from behind ("leaving" it), so the ray was
        // inside it at the sphere's crossing: the walk goes on, and the disc,
        // met inside the sphere, is the surface (at t = |(0, 5, 1)|).
        let r = ray([0.0, -5.0, -0.5], [0.0, 1.0, 0.2]);
        let hit = d.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 26f32.sqrt(), 1e-5);
        assert_eq!(d.hit_surface(&r, &hit).1, Some(2));
    }

    #[test]
    fn deeply_nested_csg_is_bounded_per_ray() {
        // 60 alternating unions and differences of a sphere with spheres that
        // the ray passes through: deeper than a hit path holds, so every
        // crossing's surface is searched again at each level below (without
        // the budget, 2^30 and more operand queries: the red-team chain).
        let mut shape = sphere(Vec3::ZERO, 1.0);
        for i in 0..60 {
            let op = if i % 2 == 0 {
                CsgOperation::Union
            } else {
                CsgOperation::Difference
            };
            let small = sphere(v(0.01 * i as f32, -1.0, 0.0), 0.3);
            shape = Shape::Csg(Arc::new(Csg::new(op, (shape, 1), (small, 2))));
        }
        let start = std::time::Instant::now();
        for k in 0..20 {
            let r = ray([0.02 * k as f32, -5.0, 0.0], [0.0, 1.0, 0.0]);
            if let Some(hit) = shape.intersect(&r, 0.0, f32::INFINITY) {
                let _ = shape.hit_surface(&r, &hit);
            }
        }
        // 20 rays of a bounded number of queries each: well under a minute;
        // unbounded, this loop would not end today.
        assert!(start.elapsed().as_secs() < 60, "{:?}", start.elapsed());
        // And a shallow CSG is answered exactly as before (the budget is far off).
        let d = csg(
            CsgOperation::Difference,
            cube(1.0),
            sphere(v(0.0, -1.0, 0.0), 0.5),
        );
        let r = ray([0.0, -5.0, 0.0], [0.0, 1.0, 0.0]);
        assert_close(d.intersect(&r, 0.0, f32::INFINITY).unwrap().t, 4.5, 1e-5);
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
