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
    /// For each operand whose crossings can be listed (see [`listable`]), a
    /// number no other operand in the process has: its crossing lists' key.
    list_keys: [Option<u64>; 2],
    bounds: Option<Aabb>,
    /// Both operands are closed solids.
    operands_closed: bool,
}

/// Crossings one list holds: four parts of at most two crossings each.
const LIST_LEN: usize = 8;

/// Lists kept per thread (an operand's list sits in slot `key % LIST_SLOTS`).
const LIST_SLOTS: usize = 16;

/// Most crossings one ray can have with `shape` if it is a primitive whose
/// hits do not depend on where the search starts (each root is computed
/// the same way whatever `t_min` is, and the first one beyond it returned),
/// so that listing them once answers every later query exactly.
fn most_crossings(shape: &Shape) -> Option<usize> {
    match shape {
        Shape::Sphere(_) | Shape::Box(_) | Shape::Cone(_) => Some(2),
        Shape::Disc(_) | Shape::Plane(_) | Shape::Triangle(_) | Shape::Polygon(_) => Some(1),
        _ => None,
    }
}

/// True if every crossing of `shape` along a ray fits one list: such a
/// primitive, or a group of a few of them (a Rayshade `list` of a cone and
/// two discs, the usual closed operand).
fn listable(shape: &Shape) -> bool {
    let total = match shape {
        Shape::Group(group) => group
            .parts()
            .iter()
            .map(most_crossings)
            .try_fold(0, |sum, n| n.map(|n| sum + n)),
        _ => most_crossings(shape),
    };
    total.is_some_and(|n| n <= LIST_LEN)
}

/// Every crossing of one operand along one ray beyond `from`, nearest first.
/// A CSG walk asks an operand for its next crossing again and again along
/// the same ray (after each crossing of the other operand, and again each
/// time an enclosing walk or a shadow ray's next layer starts over), and
/// each such query used to search the operand's parts from scratch.
#[derive(Clone, Copy)]
struct CrossingList {
    key: u64,
    /// The ray's origin and direction, as bits.
    ray: [u32; 6],
    from: f32,
    len: usize,
    hits: [ShapeHit; LIST_LEN],
}

impl CrossingList {
    const EMPTY: CrossingList = CrossingList {
        key: u64::MAX,
        ray: [0; 6],
        from: f32::INFINITY,
        len: 0,
        hits: [ShapeHit::new(0.0, crate::math::Vec2::new(0.0, 0.0)); LIST_LEN],
    };

    #[inline]
    fn ray_bits(ray: &Ray) -> [u32; 6] {
        let (o, d) = (ray.origin, ray.dir);
        [o.x, o.y, o.z, d.x, d.y, d.z].map(f32::to_bits)
    }

    /// Lists the crossings of `shape` (a [`listable`] one) beyond `from`.
    fn fill(&mut self, key: u64, ray: &Ray, ray_bits: [u32; 6], shape: &Shape, from: f32) {
        self.key = key;
        self.ray = ray_bits;
        self.from = from;
        self.len = 0;
        match shape {
            Shape::Group(group) => {
                let bits = group.part_bits();
                for (id, part) in group.parts().iter().enumerate() {
                    self.add_crossings(part, ray, from, |hit| ShapeHit {
                        path: hit.path.push(id as u32, bits),
                        ..hit
                    });
                }
            }
            _ => self.add_crossings(shape, ray, from, |hit| hit),
        }
    }

    /// Adds a primitive's crossings beyond `from` in order of distance
    /// (after any equal one already listed, as a group's search keeps the
    /// first part it finds at a distance).
    fn add_crossings(
        &mut self,
        part: &Shape,
        ray: &Ray,
        from: f32,
        named: impl Fn(ShapeHit) -> ShapeHit,
    ) {
        // Both roots from one solve: the same hits as two queries.
        let both = match part {
            Shape::Cone(cone) => Some(cone.crossings(ray, from)),
            Shape::Sphere(sphere) => Some(sphere.crossings(ray, from)),
            Shape::Box(axis_box) => Some(axis_box.crossings(ray, from)),
            _ => None,
        };
        if let Some(both) = both {
            for hit in both.into_iter().flatten() {
                if !self.insert(named(hit)) {
                    return;
                }
            }
            return;
        }
        let mut after = from;
        for _ in 0..most_crossings(part).unwrap_or(0) {
            let Some(hit) = part.intersect(ray, after, f32::INFINITY) else {
                break;
            };
            after = hit.t;
            if !self.insert(named(hit)) {
                return;
            }
        }
    }

    /// Inserts `hit` after the listed ones not farther; false if the list
    /// is full.
    #[inline]
    fn insert(&mut self, hit: ShapeHit) -> bool {
        if self.len == LIST_LEN {
            // Cannot happen for a listable shape; a key nothing matches
            // sends every query back to the shape itself.
            self.key = u64::MAX;
            return false;
        }
        let mut k = self.len;
        while k > 0 && self.hits[k - 1].t > hit.t {
            self.hits[k] = self.hits[k - 1];
            k -= 1;
        }
        self.hits[k] = hit;
        self.len += 1;
        true
    }

    /// Whether this list answers queries of `key` along the ray from `after`.
    #[inline]
    fn answers(&self, key: u64, ray_bits: &[u32; 6], after: f32) -> bool {
        // (Not `from <= after`: a NaN start is answered, as it always was.)
        let starts_later = self.from > after;
        self.key == key && !starts_later && self.ray == *ray_bits
    }

    /// The first listed crossing beyond `after`, if this list answers
    /// queries of `key` along the ray from there.
    #[inline]
    fn next(&self, key: u64, ray_bits: &[u32; 6], after: f32) -> Option<Option<ShapeHit>> {
        if !self.answers(key, ray_bits, after) {
            return None;
        }
        Some(self.hits[..self.len].iter().find(|h| h.t > after).copied())
    }
}

thread_local! {
    static CROSSING_LISTS: std::cell::RefCell<[CrossingList; LIST_SLOTS]> =
        const { std::cell::RefCell::new([CrossingList::EMPTY; LIST_SLOTS]) };
}

/// Numbers for [`Csg::list_keys`].
static NEXT_LIST_KEY: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The first crossing of `shape` beyond `after`, from its list along this
/// ray (made now if there is none that reaches back to `after`).
fn listed_crossing(key: u64, shape: &Shape, ray: &Ray, after: f32) -> Option<ShapeHit> {
    let ray_bits = CrossingList::ray_bits(ray);
    let answered = CROSSING_LISTS.with(|lists| {
        let mut lists = lists.borrow_mut();
        let list = &mut lists[(key % LIST_SLOTS as u64) as usize];
        if let Some(found) = list.next(key, &ray_bits, after) {
            return Some(found);
        }
        list.fill(key, ray, ray_bits, shape, after);
        list.next(key, &ray_bits, after)
    });
    answered.unwrap_or_else(|| shape.intersect(ray, after, f32::INFINITY))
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
        // A walk returns a crossing of one operand where the other's next
        // crossing leaves it. Beside a solid, that is a point inside it; beside
        // an open surface (a triangle, a disc) it may be anywhere along the
        // ray, in neither's box but its own. So the hits lie in the box of
        // every solid that judges them, or else in either operand's.
        let solid = [left.0.is_closed_solid(), right.0.is_closed_solid()];
        let either = a.zip(b).map(|(a, b)| a.union(b));
        let bounds = match (operation, solid) {
            (CsgOperation::Union, _) => either,
            (CsgOperation::Intersection, [true, true]) => a.zip(b).map(|(a, b)| Aabb {
                min: a.min.max(b.min),
                max: a.max.min(b.max),
            }),
            (CsgOperation::Intersection, [true, false]) => a,
            (CsgOperation::Intersection, [false, true]) => b,
            (CsgOperation::Intersection, [false, false]) => either,
            (CsgOperation::Difference, [true, _]) => a,
            (CsgOperation::Difference, [false, _]) => either,
        };
        let list_key = |shape: &Shape| {
            listable(shape)
                .then(|| NEXT_LIST_KEY.fetch_add(1, std::sync::atomic::Ordering::Relaxed))
        };
        let list_keys = [list_key(&left.0), list_key(&right.0)];
        Csg {
            operation,
            operands: [left, right],
            list_keys,
            bounds,
            operands_closed: solid == [true, true],
        }
    }

    /// [`Csg::new`] without crossing lists: every operand query searches the
    /// operand itself (the walk the lists must agree with).
    #[cfg(test)]
    fn without_lists(operation: CsgOperation, left: (Shape, u32), right: (Shape, u32)) -> Csg {
        Csg {
            list_keys: [None, None],
            ..Csg::new(operation, left, right)
        }
    }

    fn crossing<'a>(&'a self, side: usize, ray: &'a Ray, after: f32) -> Option<Crossing<'a>> {
        if !QueryBudget::spend() {
            return None;
        }
        let shape = &self.operands[side].0;
        let hit = match self.list_keys[side] {
            Some(key) => listed_crossing(key, shape, ray, after)?,
            None => shape.intersect(ray, after, f32::INFINITY)?,
        };
        Some(Crossing { hit, shape, ray })
    }

    /// False if the ray surely misses the bounds within `(t_min, t_max)`
    /// (a box test on the way in: the enclosing BVH tests a leaf's shapes
    /// without their own boxes, and a walk costs several operand queries).
    #[inline]
    fn may_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let Some(b) = self.bounds else {
            return true;
        };
        let inv = Vec3::new(1.0 / ray.dir.x, 1.0 / ray.dir.y, 1.0 / ray.dir.z);
        let t0 = (b.min - ray.origin).mul_elem(inv);
        let t1 = (b.max - ray.origin).mul_elem(inv);
        let near = t0.min(t1).max_component().max(t_min);
        let far = t0.max(t1).min_component().min(t_max);
        // NaN (a ray in a slab's plane) is no proof of a miss.
        near.partial_cmp(&far) != Some(std::cmp::Ordering::Greater)
    }

    /// The crossing that is the surface: the operand's hit, the operand's
    /// index added to its path.
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        if !self.may_hit(ray, t_min, t_max) {
            return None;
        }
        let found = match self.list_keys {
            [Some(a), Some(b)] => self.walk_listed([a, b], ray, t_min),
            _ => None,
        };
        let (side, hit) = match found {
            Some(found) => found?,
            None => {
                let _query = QueryBudget::enter();
                let first = |side: usize| self.crossing(side, ray, t_min);
                let next = |side: usize, after: f32| self.crossing(side, ray, step_past(after));
                let (side, crossing) = self.walk(first, next)?;
                (side, crossing.hit)
            }
        };
        (hit.t < t_max).then(|| ShapeHit {
            path: hit.path.push(side as u32, 1),
            ..hit
        })
    }

    /// The walk of this CSG's operation, its operands' crossings asked of
    /// `first` (from the query's start) and `next` (beyond a crossing).
    #[inline(always)]
    fn walk<'a>(
        &self,
        first: impl Fn(usize) -> Option<Crossing<'a>>,
        next: impl Fn(usize, f32) -> Option<Crossing<'a>>,
    ) -> Option<(usize, Crossing<'a>)> {
        match self.operation {
            CsgOperation::Union => self.union_walk(first(0), first(1), next),
            CsgOperation::Intersection => self.intersection_walk(first(0)?, first(1)?, next),
            CsgOperation::Difference => self.difference_walk(first(0)?, first(1), next),
        }
    }

    /// [`Self::intersect`]'s walk where both operands' crossings are listed
    /// (`keys`, their lists' keys): each list is looked up or made once, and
    /// the walk reads both in place, where the general walk looks a list up
    /// for every crossing it asks for. The same crossings, and so the same
    /// answer, as [`Self::crossing`] gives; the query budget is spent as
    /// there, one crossing at a time. `None` if the lists cannot answer (a
    /// list overflowed, or the two would share a slot): then the general
    /// walk runs.
    #[inline]
    fn walk_listed(
        &self,
        keys: [u64; 2],
        ray: &Ray,
        t_min: f32,
    ) -> Option<Option<(usize, ShapeHit)>> {
        let slots = keys.map(|key| (key % LIST_SLOTS as u64) as usize);
        if slots[0] == slots[1] {
            return None;
        }
        // The budget as `QueryBudget::enter` opens or joins it: neither
        // operand is a CSG, so nothing else spends from it meanwhile.
        let (depth, spent_before) = QUERY.with(|q| q.get());
        let spent_before = if depth == 0 { 0 } else { spent_before };
        let spent = std::cell::Cell::new(spent_before);
        let found = CROSSING_LISTS.with(|lists| {
            let mut lists = lists.borrow_mut();
            let ray_bits = CrossingList::ray_bits(ray);
            for side in 0..2 {
                let list = &mut lists[slots[side]];
                if !list.answers(keys[side], &ray_bits, t_min) {
                    list.fill(keys[side], ray, ray_bits, &self.operands[side].0, t_min);
                    if list.key != keys[side] {
                        return None;
                    }
                }
                // An intersection or a difference needs the first operand
                // crossed: without, the walk asks for nothing more.
                if side == 0
                    && self.operation != CsgOperation::Union
                    && !list.hits[..list.len].iter().any(|h| h.t > t_min)
                {
                    spent.set(spent.get().saturating_add(1));
                    return Some(None);
                }
            }
            // Neither operand holds a CSG, so the walk's normals touch no list.
            let lists = [&lists[slots[0]], &lists[slots[1]]];
            let crossing = |side: usize, after: f32| {
                let n = spent.get();
                spent.set(n.saturating_add(1));
                if n >= CROSSINGS_PER_QUERY {
                    return None;
                }
                let list = lists[side];
                let hit = *list.hits[..list.len].iter().find(|h| h.t > after)?;
                let shape = &self.operands[side].0;
                Some(Crossing { hit, shape, ray })
            };
            let first = |side: usize| crossing(side, t_min);
            let next = |side: usize, after: f32| crossing(side, step_past(after));
            Some(self.walk(first, next).map(|(side, c)| (side, c.hit)))
        });
        if depth > 0 {
            QUERY.with(|q| q.set((depth, spent.get())));
        }
        found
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

    /// Whether both operands are closed solids ([`Shape::is_closed_solid`]).
    pub fn operands_closed(&self) -> bool {
        self.operands_closed
    }

    /// The two operands, left then right.
    pub fn operands(&self) -> [&Shape; 2] {
        [&self.operands[0].0, &self.operands[1].0]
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

    /// The ray's first entry into the lower half of the unit ball
    /// ({|p| < 1, z < 0}): the later of its entries into the ball and into
    /// the half-space, if that comes before the earlier of its exits.
    fn enters_lower_half_ball(r: &Ray) -> Option<f32> {
        let (o, d) = (r.origin, r.dir);
        let b = o.dot(d);
        let disc = b * b - (o.dot(o) - 1.0);
        if disc <= 0.0 {
            return None;
        }
        let (t0, t1) = (-b - disc.sqrt(), -b + disc.sqrt());
        // The half-space z < 0 along the ray.
        let tp = -o.z / d.z;
        let (h0, h1) = if d.z < 0.0 {
            (tp, f32::INFINITY)
        } else {
            (f32::NEG_INFINITY, tp)
        };
        let (enter, leave) = (t0.max(h0), t1.min(h1));
        (enter < leave && enter > 0.0).then_some(enter)
    }

    #[test]
    fn a_plane_intersected_with_a_sphere_is_the_half_ball_behind_the_plane() {
        // Rayshade's walk takes a plane as the half-space its normal points
        // away from (a ray meeting it against the normal enters it): the
        // plane z = 0 facing +z cuts the unit ball to its lower half, flat
        // face up (its image: a cap seen from above, a dome from below).
        let floor = || Shape::Plane(super::super::Plane::new(Vec3::ZERO, Vec3::Z).unwrap());
        let half = csg(CsgOperation::Intersection, floor(), sphere(Vec3::ZERO, 1.0));
        // Down onto the flat face: the plane's surface, facing up.
        let down = ray([0.5, 0.0, 5.0], [0.0, 0.0, -1.0]);
        let hit = half.intersect(&down, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 5.0, 1e-5);
        let (g, m) = half.hit_surface(&down, &hit);
        assert_eq!(m, Some(1), "the plane's surface");
        assert_vec_close(g.geometric_normal, Vec3::Z, 1e-6);
        // Up from below: the ball's underside.
        let up = ray([0.5, 0.0, -5.0], [0.0, 0.0, 1.0]);
        let hit = half.intersect(&up, 0.0, f32::INFINITY).unwrap();
        assert_close(hit.t, 5.0 - 0.75f32.sqrt(), 1e-5);
        assert_eq!(half.hit_surface(&up, &hit).1, Some(2));
        // Level through the upper half: nothing (and a level ray never meets
        // the plane, so the lower half is missed too: Rayshade's
        // intersection needs a crossing of each operand).
        assert!(half
            .intersect(&ray([-5.0, 0.0, 0.5], [1.0, 0.0, 0.0]), 0.0, f32::INFINITY)
            .is_none());
        // Rayshade's intersection needs, after the nearer crossing, the
        // other operand's next crossing to leave it; a plane is crossed once,
        // so a ray that enters the half-space outside the ball and then the
        // ball below the plane is a miss (measured: seen from the side just
        // above the plane, Rayshade draws the flat face edge-on and nothing
        // of the ball's lower half).
        let side = ray([4.0, 0.0, 0.4], [-4.0, 0.0, -0.9]);
        assert!(enters_lower_half_ball(&side).is_some());
        assert!(half.intersect(&side, 0.0, f32::INFINITY).is_none());
        // Random rays from below the plane that cross it ahead of them: the
        // first surface is where the ray first enters the half ball, or
        // nothing.
        let mut state = 5u64;
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..4000 {
            let origin = v(
                uniform(&mut state) * 6.0 - 3.0,
                uniform(&mut state) * 6.0 - 3.0,
                -uniform(&mut state) * 3.0,
            );
            if origin.length() < 1.2 {
                continue;
            }
            let target = v(
                uniform(&mut state) * 2.4 - 1.2,
                uniform(&mut state) * 2.4 - 1.2,
                uniform(&mut state) * 1.2,
            );
            let r = Ray::new(origin, (target - origin).normalize());
            let tp = -r.origin.z / r.dir.z;
            if tp.is_nan() || tp <= 1e-3 || r.dir.z < 1e-3 {
                continue;
            }
            let expected = enters_lower_half_ball(&r);
            let found = half.intersect(&r, 0.0, f32::INFINITY);
            // Where rounding may decide: a ray grazing the ball, or meeting
            // the plane at the cap's rim.
            let grazing = |t: f32| {
                let p = r.at(t);
                let b = r.origin.dot(r.dir);
                let disc = b * b - (r.origin.dot(r.origin) - 1.0);
                disc.abs() < 1e-3 || (p.z.abs() < 1e-3 && (p.length() - 1.0).abs() < 1e-3)
            };
            match (expected, found) {
                (Some(t), Some(hit)) => {
                    // Both are one root of the same quadratic, in f32.
                    assert_close(hit.t, t, 1e-4 * t.max(1.0));
                    let p = r.at(hit.t);
                    assert!(p.z <= 1e-4 && p.length() <= 1.0 + 1e-4, "{p:?}");
                    hits += 1;
                }
                (None, None) => misses += 1,
                (Some(t), None) | (None, Some(ShapeHit { t, .. })) => {
                    assert!(grazing(t), "{r:?}: expected {expected:?}, found at {t}");
                }
            }
        }
        assert!(hits > 300 && misses > 300, "{hits} hits, {misses} misses");
    }

    #[test]
    fn csg_of_open_operands_keeps_its_hits_in_its_bounds() {
        // A sphere intersected with a triangle that crosses it: a ray
        // through the ball that meets the triangle's plane beyond it, outside
        // the ball, leaves the triangle there, so the walk returns the ball's
        // entry, far outside the triangle's box (Rayshade's image shows it as
        // a shadow of the ball cast where only the triangle's box is lit).
        use super::super::Triangle;
        let triangle = Shape::Triangle(
            Triangle::new(
                [v(-3.0, -3.0, 0.5), v(3.0, -3.0, 0.5), v(0.0, 3.0, 0.5)],
                None,
                None,
            )
            .unwrap(),
        );
        let cut = csg(
            CsgOperation::Intersection,
            sphere(Vec3::ZERO, 2.0),
            triangle,
        );
        let r = ray([-0.5, 0.0, -5.0], [0.05, -0.4, 1.0]);
        let hit = cut.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_eq!(cut.hit_surface(&r, &hit).1, Some(1), "the ball's entry");
        let bounds = cut.bounds().unwrap();
        let p = r.at(hit.t);
        assert!(p.z < 0.0, "below the triangle: {p:?}");
        let inside = |p: Vec3, b: Aabb| {
            p.x >= b.min.x
                && p.y >= b.min.y
                && p.z >= b.min.z
                && p.x <= b.max.x
                && p.y <= b.max.y
                && p.z <= b.max.z
        };
        assert!(inside(p, bounds), "{p:?} outside {bounds:?}");
        // (Rayshade's own box of it is the boxes' intersection, a slab at
        // z = 0.5: scene::rayshade_boxes, whose tests ask for it.)
        // Two solids keep the intersection of their boxes.
        let lens = csg(
            CsgOperation::Intersection,
            sphere(v(0.0, 0.0, -0.5), 1.0),
            sphere(v(0.0, 0.0, 0.5), 1.0),
        );
        let b = lens.bounds().unwrap();
        assert_close(b.min.z, -0.5, 1e-5);
        assert_close(b.max.z, 0.5, 1e-5);
    }

    #[test]
    fn csg_with_a_plane_is_bounded_where_its_hits_lie() {
        // (Rayshade's boxes of these, which decide where they can be seen
        // in an aggregate, are scene::rayshade_boxes'.)
        let floor = || Shape::Plane(super::super::Plane::new(Vec3::ZERO, Vec3::Z).unwrap());
        let ball = || sphere(v(3.0, 0.0, 0.0), 0.5);
        let union = csg(CsgOperation::Union, floor(), ball());
        assert!(union.bounds().is_none(), "the plane is hit anywhere");
        // Every hit of the intersection, and of a difference from the ball,
        // lies in the ball.
        let cut = csg(CsgOperation::Intersection, floor(), ball());
        assert_eq!(cut.bounds(), ball().bounds());
        let cut = csg(CsgOperation::Difference, ball(), floor());
        assert_eq!(cut.bounds(), ball().bounds());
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

    /// A random closed operand: a sphere, a box, a cone or cylinder closed
    /// by two discs (a Rayshade list), placed by a random transform (baked,
    /// or wrapped when it turns or stretches it).
    fn random_operand(state: &mut u64) -> Shape {
        use super::super::{Cone, Disc, Group, Transform};
        let mut u = || uniform(state);
        let centre = v(u() * 2.0 - 1.0, u() * 2.0 - 1.0, u() * 2.0 - 1.0);
        let shape = match (u() * 4.0) as u32 {
            0 => sphere(centre, 0.3 + u()),
            1 => {
                let half = v(0.2 + u(), 0.2 + u(), 0.2 + u());
                Shape::Box(AxisBox::new(centre - half, centre + half).unwrap())
            }
            _ => {
                let (r0, r1, h) = (0.2 + u(), 0.1 + u(), 0.5 + u() * 1.5);
                let (base, apex) = (centre - v(0.0, 0.0, h / 2.0), centre + v(0.0, 0.0, h / 2.0));
                let cone = Shape::Cone(Box::new(Cone::new(r0, base, r1, apex).unwrap()));
                let bottom = Shape::Disc(Disc::new(base, -Vec3::Z, r0).unwrap());
                let top = Shape::Disc(Disc::new(apex, Vec3::Z, r1).unwrap());
                Shape::Group(Arc::new(Group::new(vec![cone, bottom, top], vec![4, 5, 6])))
            }
        };
        let transform = match (u() * 3.0) as u32 {
            0 => Transform::IDENTITY,
            1 => Transform::scale(Vec3::splat(0.5 + u())).then(&Transform::translate(v(
                u() - 0.5,
                u() - 0.5,
                0.0,
            ))),
            _ => Transform::rotate(v(u(), u(), 0.5), 360.0 * u())
                .unwrap()
                .then(&Transform::scale(v(1.0, 0.6 + u(), 1.0))),
        };
        super::super::wrap(shape, &transform).unwrap()
    }

    /// The same random CSG tree twice: with crossing lists, and without.
    fn random_tree(state: &mut u64, depth: u32) -> (Shape, Shape) {
        if depth == 0 || uniform(state) < 0.25 {
            let seed = *state;
            let a = random_operand(state);
            let mut again = seed;
            return (a, random_operand(&mut again));
        }
        let op = [
            CsgOperation::Union,
            CsgOperation::Intersection,
            CsgOperation::Difference,
        ][(uniform(state) * 3.0) as usize % 3];
        let (l, l_plain) = random_tree(state, depth - 1);
        let (r, r_plain) = random_tree(state, depth - 1);
        (
            Shape::Csg(Arc::new(Csg::new(op, (l, 1), (r, 2)))),
            Shape::Csg(Arc::new(Csg::without_lists(op, (l_plain, 1), (r_plain, 2)))),
        )
    }

    #[test]
    fn crossing_lists_answer_as_the_operands_themselves_do() {
        // Random trees of unions, intersections and differences of closed
        // operands (lists of a cone and two discs, spheres, boxes; baked,
        // scaled, turned), walked with the lists and without: every surface
        // along each ray the same, at the same distance, of the same part.
        let mut state = 7u64;
        let (mut trees, mut surfaces) = (0, 0);
        while trees < 60 {
            let (listed, plain) = random_tree(&mut state, 3);
            if !matches!(listed, Shape::Csg(_)) {
                continue;
            }
            trees += 1;
            for _ in 0..200 {
                let origin = v(
                    uniform(&mut state) * 8.0 - 4.0,
                    uniform(&mut state) * 8.0 - 4.0,
                    uniform(&mut state) * 8.0 - 4.0,
                );
                let target = v(
                    uniform(&mut state) * 2.0 - 1.0,
                    uniform(&mut state) * 2.0 - 1.0,
                    uniform(&mut state) * 2.0 - 1.0,
                );
                let r = Ray::new(origin, (target - origin).normalize());
                let mut t = 0.0;
                for _ in 0..16 {
                    let a = listed.intersect(&r, t, f32::INFINITY);
                    let b = plain.intersect(&r, t, f32::INFINITY);
                    assert_eq!(a, b, "tree {trees}, ray {r:?} from t = {t}");
                    let Some(hit) = a else { break };
                    let (ga, ma) = listed.hit_surface(&r, &hit);
                    let (gb, mb) = plain.hit_surface(&r, &hit);
                    assert_eq!((ga, ma), (gb, mb));
                    surfaces += 1;
                    t = hit.t;
                }
            }
        }
        assert!(surfaces > 3000, "only {surfaces} surfaces compared");
    }

    #[test]
    fn a_walk_over_both_lists_spends_the_budget_as_the_general_walk() {
        // Both operands listed (`walk_listed`) against neither: inside an
        // enclosing query whose budget is nearly spent, the same answer and
        // the same crossings spent, for every operation, on rays that cross
        // both operands, one, or none.
        use super::super::{Cone, Disc, Group};
        let closed_cone = || {
            let (base, apex) = (v(0.3, 0.0, -1.0), v(0.3, 0.0, 1.0));
            let cone = Shape::Cone(Box::new(Cone::new(0.9, base, 0.4, apex).unwrap()));
            let bottom = Shape::Disc(Disc::new(base, -Vec3::Z, 0.9).unwrap());
            let top = Shape::Disc(Disc::new(apex, Vec3::Z, 0.4).unwrap());
            Shape::Group(Arc::new(Group::new(vec![cone, bottom, top], vec![4, 5, 6])))
        };
        let mut state = 3u64;
        let mut compared = 0;
        for op in [
            CsgOperation::Union,
            CsgOperation::Intersection,
            CsgOperation::Difference,
        ] {
            let listed = Csg::new(op, (cube(0.8), 1), (closed_cone(), 2));
            let plain = Csg::without_lists(op, (cube(0.8), 1), (closed_cone(), 2));
            assert!(matches!(listed.list_keys, [Some(_), Some(_)]));
            for _ in 0..400 {
                let origin = v(
                    uniform(&mut state) * 6.0 - 3.0,
                    uniform(&mut state) * 6.0 - 3.0,
                    uniform(&mut state) * 6.0 - 3.0,
                );
                let target = v(
                    uniform(&mut state) * 2.0 - 1.0,
                    uniform(&mut state) * 2.0 - 1.0,
                    uniform(&mut state) * 2.0 - 1.0,
                );
                let r = Ray::new(origin, (target - origin).normalize());
                for spent in [0, 4090, 4093, 4095, 4096, 5000] {
                    let run = |csg: &Csg| {
                        QUERY.with(|q| q.set((1, spent)));
                        let hit = csg.intersect(&r, 0.0, f32::INFINITY);
                        (hit, QUERY.with(|q| q.get()))
                    };
                    assert_eq!(run(&listed), run(&plain), "{op:?}, {r:?}, {spent} spent");
                    compared += 1;
                }
                // Outermost (the budget opened afresh): the same answer.
                QUERY.with(|q| q.set((0, 0)));
                let a = listed.intersect(&r, 0.0, f32::INFINITY);
                assert_eq!(a, plain.intersect(&r, 0.0, f32::INFINITY));
            }
        }
        QUERY.with(|q| q.set((0, 0)));
        assert!(compared > 5000);
    }

    #[test]
    fn a_cone_lists_both_crossings_as_two_queries_find_them() {
        // `Cone::crossings` (one solve) against `intersect` asked twice, the
        // second time from the first hit, on random cones and cylinders and
        // rays from outside, inside and along the axis; and, the truncated
        // cone being convex, the point halfway between two crossings lies
        // in the solid (a brute-force membership test).
        use super::super::Cone;
        let mut state = 11u64;
        let mut pairs = 0;
        for case in 0..20_000 {
            let mut u = || uniform(&mut state);
            let base = v(u() * 2.0 - 1.0, u() * 2.0 - 1.0, u() * 2.0 - 1.0);
            let axis = v(u() - 0.5, u() - 0.5, u() - 0.5).normalize();
            let length = 0.3 + u() * 2.0;
            let r0 = 0.1 + u();
            let r1 = if case % 3 == 0 { r0 } else { u() * 1.5 };
            let apex = base + axis * length;
            let Ok(cone) = Cone::new(r0, base, r1, apex) else {
                continue;
            };
            let origin = match case % 4 {
                0 => base + (apex - base) * u(),
                _ => v(u() * 8.0 - 4.0, u() * 8.0 - 4.0, u() * 8.0 - 4.0),
            };
            let target = match case % 5 {
                0 => origin + axis,
                _ => base + (apex - base) * u() + v(u() - 0.5, u() - 0.5, u() - 0.5),
            };
            let Some(dir) = (target - origin).try_normalize() else {
                continue;
            };
            let r = Ray::new(origin, dir);
            let from = if case % 7 == 0 { u() * 3.0 } else { 0.0 };
            let first = cone.intersect(&r, from, f32::INFINITY);
            let second = first.and_then(|hit| cone.intersect(&r, hit.t, f32::INFINITY));
            assert_eq!(cone.crossings(&r, from), [first, second], "case {case}");
            if let (Some(a), Some(b)) = (first, second) {
                pairs += 1;
                let p = r.at((a.t + b.t) / 2.0) - base;
                let z = p.dot(axis);
                let radius = r0 + (r1 - r0) * z / length;
                let off_axis = (p - axis * z).length();
                assert!(z > -1e-3 && z < length + 1e-3, "case {case}: z = {z}");
                assert!(
                    off_axis <= radius + 1e-3,
                    "case {case}: {off_axis} > {radius}"
                );
            }
        }
        assert!(pairs > 2000, "only {pairs} pairs of crossings");
    }
}
