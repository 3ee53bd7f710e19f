//! Ray–scene intersection: a BVH over the bounded shapes, and a short list of
//! unbounded ones (planes) tested one by one.
//!
//! The hot loop: the ray's reciprocal direction computed once; at an interior node
//! both children's boxes are tested, and the near one (by the sign of the ray's
//! direction on the node's split axis) is visited first while the far one waits on
//! a fixed-size stack on the stack, with the distance at which the ray enters it,
//! so that it is skipped if a closer hit turns up meanwhile. Shapes are stored in
//! leaf order, so a leaf's primitives sit side by side in memory. No allocation and
//! no dynamic dispatch per ray.

mod bvh;

use bvh::{BvhNode, MAX_DEPTH};

use std::ops::Range;

use crate::geometry::{Shape, ShapeHit};
use crate::math::{Aabb, Ray, Vec3};

/// The scene's shapes, ready to be intersected.
#[derive(Debug)]
pub struct Accelerator {
    /// As given to [`Accelerator::new`].
    shapes: Vec<Shape>,
    /// The bounded shapes again, in BVH leaf order. Cheap: the bulky parts of a
    /// shape (triangle attributes, polygon vertices) are shared, not copied.
    ordered: Vec<Shape>,
    /// `ordered_ids[k]`: index in `shapes` of `ordered[k]`.
    ordered_ids: Vec<u32>,
    tree: Hierarchy,
    /// Indices in `shapes` of the unbounded shapes.
    unbounded: Vec<u32>,
    bounds: Aabb,
}

impl Accelerator {
    /// Builds the BVH (binned SAH, leaves of at most 4 shapes). Shape `i` of
    /// `shapes` is reported as id `i` by the queries.
    pub fn new(shapes: Vec<Shape>) -> Accelerator {
        assert!(
            shapes.len() <= u32::MAX as usize,
            "more shapes than a u32 can name"
        );
        let mut bounded = Vec::with_capacity(shapes.len());
        let mut unbounded = Vec::new();
        for (i, shape) in shapes.iter().enumerate() {
            match shape.bounds() {
                Some(b) if b.min.is_finite() && b.max.is_finite() && !b.is_empty() => {
                    bounded.push((i as u32, b))
                }
                _ => unbounded.push(i as u32),
            }
        }
        let bounds = bounded
            .iter()
            .fold(Aabb::EMPTY, |acc, (_, b)| acc.union(*b));
        let (tree, order) = Hierarchy::build(bounded.len(), |k| bounded[k].1);
        let ordered_ids: Vec<u32> = order.iter().map(|&k| bounded[k as usize].0).collect();
        let ordered = ordered_ids
            .iter()
            .map(|&i| shapes[i as usize].clone())
            .collect();
        Accelerator {
            shapes,
            ordered,
            ordered_ids,
            tree,
            unbounded,
            bounds,
        }
    }

    /// The shapes in the order given to [`Accelerator::new`].
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// The bounds of the bounded shapes; [`Aabb::EMPTY`] if there are none.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The nearest hit with `t_min < t < t_max`, and the id of the shape hit.
    pub fn closest_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(u32, ShapeHit)> {
        let mut closest = t_max;
        let mut best = None;
        for &id in &self.unbounded {
            if let Some(hit) = self.shapes[id as usize].intersect(ray, t_min, closest) {
                closest = hit.t;
                best = Some((id, hit));
            }
        }
        self.tree
            .closest_hit(ray, t_min, closest, |leaf, closest| {
                self.leaf_closest_hit(leaf, ray, t_min, closest)
            })
            .or(best)
    }

    /// The nearest hit in (t_min, t_max) among the shapes of a leaf.
    #[inline(always)]
    fn leaf_closest_hit(
        &self,
        leaf: Range<usize>,
        ray: &Ray,
        t_min: f32,
        mut closest: f32,
    ) -> Option<(u32, ShapeHit)> {
        let mut best = None;
        for k in leaf {
            if let Some(hit) = self.ordered[k].intersect(ray, t_min, closest) {
                closest = hit.t;
                best = Some((self.ordered_ids[k], hit));
            }
        }
        best
    }

    /// True if some shape `i` with `accept(i)` is hit in (t_min, t_max); early exit.
    pub fn any_hit(&self, ray: &Ray, t_min: f32, t_max: f32, accept: impl Fn(u32) -> bool) -> bool {
        for &id in &self.unbounded {
            if self.shapes[id as usize]
                .intersect(ray, t_min, t_max)
                .is_some()
                && accept(id)
            {
                return true;
            }
        }
        self.tree.any_hit(ray, t_min, t_max, |leaf| {
            leaf.into_iter().any(|k| {
                self.ordered[k].intersect(ray, t_min, t_max).is_some()
                    && accept(self.ordered_ids[k])
            })
        })
    }
}

/// A BVH's nodes without the primitives: its leaves name ranges of the
/// caller's primitives, stored in the tree's leaf order. The scene's
/// [`Accelerator`] keeps shapes there; a mesh keeps its triangles' indices.
#[derive(Debug, Default)]
pub(crate) struct Hierarchy {
    nodes: Vec<BvhNode>,
}

impl Hierarchy {
    /// The tree over `count` primitives with (finite, non-empty) bounds
    /// `bounds_of(i)`, and the leaf order: `order[k]` is the primitive that
    /// goes `k`-th.
    pub fn build(count: usize, bounds_of: impl Fn(usize) -> Aabb) -> (Hierarchy, Vec<u32>) {
        let tree = bvh::build_with(count, bounds_of);
        (Hierarchy { nodes: tree.nodes }, tree.order)
    }

    /// The bytes the nodes take.
    pub fn memory(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<BvhNode>()
    }

    /// The nearest hit with `t_min < t < t_max`: `leaf_hit(range, closest)`
    /// answers for the primitives of a leaf, nearer than `closest`.
    ///
    /// The ray's reciprocal direction is computed once; at an interior node
    /// both children's boxes are tested, and the near one is visited first
    /// while the far one waits on the stack with the distance at which the ray
    /// enters it, to be skipped if a closer hit turns up meanwhile.
    #[inline(always)]
    pub fn closest_hit<T>(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        mut leaf_hit: impl FnMut(Range<usize>, f32) -> Option<(T, ShapeHit)>,
    ) -> Option<(T, ShapeHit)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut closest = t_max;
        let mut best = None;
        let slabs = SlabRay::new(ray);
        let root = &self.nodes[0];
        slabs.entry(&root.bounds(), t_min, closest)?;
        if root.count > 0 {
            // A tree that is one leaf (small scenes) needs no stack.
            return leaf_hit(root.primitives(), closest);
        }
        // Pending subtrees with the distance at which the ray enters them.
        let mut stack = [(0u32, 0.0f32); MAX_DEPTH];
        let mut stack_len = 0;
        let mut node_index = 0usize;
        'visit: loop {
            let node = &self.nodes[node_index];
            if node.count == 0 {
                let (near, far) = slabs.children_near_first(node, node_index);
                let near_entry = slabs.entry(&self.nodes[near as usize].bounds(), t_min, closest);
                let far_entry = slabs.entry(&self.nodes[far as usize].bounds(), t_min, closest);
                match (near_entry, far_entry) {
                    (Some(_), Some(far_t)) => {
                        stack[stack_len] = (far, far_t);
                        stack_len += 1;
                        node_index = near as usize;
                        continue;
                    }
                    (Some(_), None) => {
                        node_index = near as usize;
                        continue;
                    }
                    (None, Some(_)) => {
                        node_index = far as usize;
                        continue;
                    }
                    (None, None) => {}
                }
            } else if let Some(hit) = leaf_hit(node.primitives(), closest) {
                closest = hit.1.t;
                best = Some(hit);
            }
            // Resume the most recent pending subtree that the ray enters before
            // the closest hit found so far.
            while stack_len > 0 {
                stack_len -= 1;
                let (index, entry) = stack[stack_len];
                if entry <= closest {
                    node_index = index as usize;
                    continue 'visit;
                }
            }
            return best;
        }
    }

    /// Whether `leaf_hit(range)` is true for some leaf the ray passes through
    /// within (t_min, t_max); stops at the first.
    #[inline(always)]
    pub fn any_hit(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        mut leaf_hit: impl FnMut(Range<usize>) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let slabs = SlabRay::new(ray);
        let root = &self.nodes[0];
        if slabs.entry(&root.bounds(), t_min, t_max).is_none() {
            return false;
        }
        if root.count > 0 {
            return leaf_hit(root.primitives());
        }
        let mut stack = [0u32; MAX_DEPTH];
        let mut stack_len = 0;
        let mut node_index = 0usize;
        loop {
            let node = &self.nodes[node_index];
            if node.count == 0 {
                let (near, far) = slabs.children_near_first(node, node_index);
                let near_hit = slabs.entry(&self.nodes[near as usize].bounds(), t_min, t_max);
                let far_hit = slabs.entry(&self.nodes[far as usize].bounds(), t_min, t_max);
                match (near_hit.is_some(), far_hit.is_some()) {
                    (true, true) => {
                        stack[stack_len] = far;
                        stack_len += 1;
                        node_index = near as usize;
                        continue;
                    }
                    (true, false) => {
                        node_index = near as usize;
                        continue;
                    }
                    (false, true) => {
                        node_index = far as usize;
                        continue;
                    }
                    (false, false) => {}
                }
            } else if leaf_hit(node.primitives()) {
                return true;
            }
            if stack_len == 0 {
                return false;
            }
            stack_len -= 1;
            node_index = stack[stack_len] as usize;
        }
    }
}

/// The renderer shares one accelerator between its threads.
#[allow(dead_code)]
fn accelerator_is_shareable_between_threads() {
    fn check<T: Send + Sync>() {}
    check::<Accelerator>();
}

/// A ray prepared for slab tests against many boxes.
struct SlabRay {
    origin: Vec3,
    /// 1/dir, with ±f32::MAX in place of ±∞ for zero components: then a box face
    /// through the origin gives 0 × MAX = 0 rather than 0 × ∞ = NaN, and the slab
    /// test needs no special cases.
    inv_dir: Vec3,
    dir_is_negative: [bool; 3],
}

/// Slab distances are inflated by this factor before comparison, so rounding never
/// makes a ray that touches a box miss it (pbrt-v4's `1 + 2 γ(3)`, Pharr et al.,
/// *Physically Based Rendering*, 4th ed., §6.8).
const SLAB_ROUNDING: f32 =
    1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

#[inline]
fn safe_inverse(d: f32) -> f32 {
    let inv = 1.0 / d;
    if inv.is_finite() {
        inv
    } else {
        f32::MAX.copysign(d)
    }
}

// Plain comparisons, not f32::min/max: they compile to single instructions, and
// no NaN can reach them (see `SlabRay::inv_dir`).
#[inline(always)]
fn min(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn max(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

impl SlabRay {
    #[inline]
    fn new(ray: &Ray) -> SlabRay {
        let d = ray.dir;
        SlabRay {
            origin: ray.origin,
            inv_dir: Vec3::new(safe_inverse(d.x), safe_inverse(d.y), safe_inverse(d.z)),
            dir_is_negative: [d.x < 0.0, d.y < 0.0, d.z < 0.0],
        }
    }

    /// Where the ray enters `b`, if it passes through it within `[t_min, t_max]`.
    #[inline(always)]
    fn entry(&self, b: &Aabb, t_min: f32, t_max: f32) -> Option<f32> {
        let t0 = (b.min - self.origin).mul_elem(self.inv_dir);
        let t1 = (b.max - self.origin).mul_elem(self.inv_dir);
        let near = max(
            max(min(t0.x, t1.x), min(t0.y, t1.y)),
            max(min(t0.z, t1.z), t_min),
        );
        let far = min(min(max(t0.x, t1.x), max(t0.y, t1.y)), max(t0.z, t1.z));
        (near <= min(far * SLAB_ROUNDING, t_max)).then_some(near)
    }

    /// The children of an interior node, the one nearer along the ray first.
    #[inline(always)]
    fn children_near_first(&self, node: &BvhNode, node_index: usize) -> (u32, u32) {
        let first = node_index as u32 + 1;
        if self.dir_is_negative[node.axis as usize] {
            (node.offset, first)
        } else {
            (first, node.offset)
        }
    }
}

#[cfg(test)]
mod tests;
