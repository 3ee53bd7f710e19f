//! Ray–scene intersection: a BVH over the bounded shapes, and a short list of
//! unbounded ones (planes) tested one by one.
//!
//! The hot loop: the ray's reciprocal direction computed once; at a node the
//! boxes of its (up to eight) children are tested at once, and the nearest one
//! the ray enters is visited first (equals in the order of the ray's octant)
//! while the others wait on a fixed-size stack with the distances at which the
//! ray enters them, so that they are skipped if a closer hit turns up
//! meanwhile. An any-hit query takes the children farthest first by octant,
//! unsorted. Shapes are stored in leaf order, so a leaf's primitives sit side
//! by side in memory. No allocation and no dynamic dispatch per ray.

mod bvh;
mod flat;
mod tie;
mod wide;

pub use bvh::{Leaves, GAP, PACKET};
use flat::Flat;
pub(crate) use wide::advise_huge_pages;
pub use wide::MAX_PRIMITIVES;
use wide::{WideNode, WideRay, STACK_SIZE, WIDTH};

use std::mem::MaybeUninit;
use std::ops::Range;

use crate::geometry::{Shape, ShapeHit};
use crate::math::{Aabb, Ray, RayPacket, Vec3, PACKET_LANES};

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
    /// A tree of one leaf of plain primitives is walked without its nodes.
    flat: Option<Flat>,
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
        let (tree, order) = Hierarchy::build(bounded.len(), Leaves::BySah, |k| bounded[k].1);
        let ordered_ids: Vec<u32> = order.iter().map(|&k| bounded[k as usize].0).collect();
        let ordered: Vec<Shape> = ordered_ids
            .iter()
            .map(|&i| shapes[i as usize].clone())
            .collect();
        let flat = Flat::of(&ordered, |k| bounded[order[k] as usize].1);
        Accelerator {
            shapes,
            ordered,
            ordered_ids,
            tree,
            unbounded,
            bounds,
            flat,
        }
    }

    /// The same shapes walked through their tree even where the flat walk
    /// would be taken, for tests that compare the two.
    #[cfg(test)]
    fn through_the_tree(mut self) -> Accelerator {
        self.flat = None;
        self
    }

    /// Whether queries take the flat walk ([`flat`]).
    #[cfg(test)]
    fn is_flat(&self) -> bool {
        self.flat.is_some()
    }

    /// The shapes in the order given to [`Accelerator::new`].
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// The bounds of the bounded shapes; [`Aabb::EMPTY`] if there are none.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The nearest hit with `t_min < t < t_max`, and the id of the shape hit;
    /// of hits at the same distance (within [`tie::TIE`]) the one Rayshade
    /// shows ([`tie::rank`]).
    pub fn closest_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(u32, ShapeHit)> {
        let mut best = None;
        let mut floor = t_max;
        let mut bound = t_max;
        for &id in &self.unbounded {
            if let Some(hit) = self.shapes[id as usize].intersect(ray, t_min, bound) {
                let offered = tie::offer(&self.shapes, &mut best, &mut floor, t_max, id, hit);
                bound = offered.unwrap_or(bound);
            }
        }
        if let Some(flat) = &self.flat {
            // The leaf's shapes in its order, each if the ray enters its box
            // before the bound so far.
            let (mut inside, entry) = flat.enter(ray, t_min, bound);
            while inside != 0 {
                let k = inside.trailing_zeros() as usize;
                inside &= inside - 1;
                if entry.0[k] > bound {
                    continue;
                }
                if let Some(hit) = self.ordered[k].intersect(ray, t_min, bound) {
                    let id = self.ordered_ids[k];
                    let offered = tie::offer(&self.shapes, &mut best, &mut floor, t_max, id, hit);
                    bound = offered.unwrap_or(bound);
                }
            }
            return best;
        }
        // The walk culls by the distance the leaves hand back: the bound of
        // the tie zone, while the hit itself is kept in `best`.
        self.tree.closest_hit(ray, t_min, bound, |leaf, bound| {
            self.leaf_closest_hit(leaf, ray, t_min, bound, t_max, (&mut best, &mut floor))
        });
        best
    }

    /// [`Accelerator::closest_hit`] with `t_min` 0 and no `t_max` for each of
    /// the rays in `active` (bit `i` for `rays[i]`; the others are left
    /// `None`), traced together: the tree is walked once for the packet, a
    /// node's subtree visited when any of its lanes enters it, and each
    /// primitive tests the lanes that reach it at once
    /// ([`Shape::intersect_packet`]). Each lane gets the hit the single ray
    /// gets, ties included (the same [`tie::replaces`]).
    pub fn closest_hit_packet(
        &self,
        rays: &[Ray; PACKET_LANES],
        active: u32,
    ) -> [Option<(u32, ShapeHit)>; PACKET_LANES] {
        let packet = RayPacket::new(rays);
        // Per lane, as the single ray: `closest` bounds the tie zone past
        // the hit kept in `best`.
        let mut closest = [f32::INFINITY; PACKET_LANES];
        let mut floor = [f32::INFINITY; PACKET_LANES];
        let mut best = [None; PACKET_LANES];
        let mut record = |id: u32,
                          (mask, hits): (u32, [ShapeHit; PACKET_LANES]),
                          closest: &mut [f32; PACKET_LANES]| {
            let mut lanes = mask;
            while lanes != 0 {
                let lane = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                let (best, floor) = (&mut best[lane], &mut floor[lane]);
                let hit = hits[lane];
                if let Some(bound) = tie::offer(&self.shapes, best, floor, f32::INFINITY, id, hit) {
                    closest[lane] = bound;
                }
            }
        };
        for &id in &self.unbounded {
            let hits =
                self.shapes[id as usize].intersect_packet(rays, &packet, 0.0, &closest, active);
            record(id, hits, &mut closest);
        }
        if let Some(flat) = &self.flat {
            let inv = flat::packet_inverses(rays);
            for k in 0..flat.count() {
                let lanes = flat.enter_packet(&packet, &inv, k, &closest, active);
                if lanes != 0 {
                    let shape = &self.ordered[k];
                    let hits = shape.intersect_packet(rays, &packet, 0.0, &closest, lanes);
                    record(self.ordered_ids[k], hits, &mut closest);
                }
            }
            return best;
        }
        self.tree
            .closest_hit_packet(rays, active, &mut closest, |leaf, lanes, closest| {
                for k in leaf {
                    let hits = self.ordered[k].intersect_packet(rays, &packet, 0.0, closest, lanes);
                    record(self.ordered_ids[k], hits, closest);
                }
            });
        best
    }

    /// The shapes of a leaf hit before `bound`, each offered to the nearest
    /// hit so far and its floor ([`tie::offer`]); if one was taken, the new
    /// bound (in the `t` of the hit returned).
    #[inline(always)]
    fn leaf_closest_hit(
        &self,
        leaf: Range<usize>,
        ray: &Ray,
        t_min: f32,
        mut bound: f32,
        t_max: f32,
        (best, floor): (&mut Option<(u32, ShapeHit)>, &mut f32),
    ) -> Option<(u32, ShapeHit)> {
        let mut taken = None;
        for k in leaf {
            if let Some(hit) = self.ordered[k].intersect(ray, t_min, bound) {
                let id = self.ordered_ids[k];
                if let Some(new_bound) = tie::offer(&self.shapes, best, floor, t_max, id, hit) {
                    bound = new_bound;
                    taken = Some((id, ShapeHit { t: bound, ..hit }));
                }
            }
        }
        taken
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
        if let Some(flat) = &self.flat {
            let (mut inside, _) = flat.enter(ray, t_min, t_max);
            while inside != 0 {
                let k = inside.trailing_zeros() as usize;
                inside &= inside - 1;
                if self.ordered[k].intersect(ray, t_min, t_max).is_some()
                    && accept(self.ordered_ids[k])
                {
                    return true;
                }
            }
            return false;
        }
        self.tree.any_hit(ray, t_min, t_max, |leaf| {
            leaf.into_iter().any(|k| {
                self.ordered[k].intersect(ray, t_min, t_max).is_some()
                    && accept(self.ordered_ids[k])
            })
        })
    }

    /// [`Accelerator::any_hit`] with `t_min` 0 and every shape accepted, for
    /// the rays in `active` (bit `i` for `rays[i]`), lane `i` bounded by
    /// `t_max[i]`, traced together: the lanes that hit something. A lane
    /// leaves the walk at its first hit; each lane's answer is the single
    /// ray's, as each primitive finds each lane's hits
    /// ([`Shape::intersect_packet`]).
    pub fn any_hit_packet(
        &self,
        rays: &[Ray; PACKET_LANES],
        t_max: &[f32; PACKET_LANES],
        active: u32,
    ) -> u32 {
        let packet = RayPacket::new(rays);
        let mut blocked = 0;
        for &id in &self.unbounded {
            let open = active & !blocked;
            if open == 0 {
                return blocked;
            }
            let (mask, _) =
                self.shapes[id as usize].intersect_packet(rays, &packet, 0.0, t_max, open);
            blocked |= mask;
        }
        let open = active & !blocked;
        if open == 0 {
            return blocked;
        }
        if let Some(flat) = &self.flat {
            let inv = flat::packet_inverses(rays);
            for (k, shape) in self.ordered.iter().enumerate() {
                let open = active & !blocked;
                if open == 0 {
                    break;
                }
                let lanes = flat.enter_packet(&packet, &inv, k, t_max, open);
                if lanes != 0 {
                    blocked |= shape.intersect_packet(rays, &packet, 0.0, t_max, lanes).0;
                }
            }
            return blocked;
        }
        blocked
            | self.tree.any_hit_packet(rays, t_max, open, |leaf, lanes| {
                let mut hit = 0;
                for k in leaf {
                    let shape = &self.ordered[k];
                    let open = lanes & !hit;
                    // Those with a four-lane test (a cone's for two or more
                    // lanes, as `intersect_packet` picks it).
                    let four_lane = matches!(
                        shape,
                        Shape::Sphere(_)
                            | Shape::Plane(_)
                            | Shape::Box(_)
                            | Shape::Disc(_)
                            | Shape::Cone(_)
                    );
                    if four_lane {
                        hit |= shape.intersect_packet(rays, &packet, 0.0, t_max, open).0;
                    } else {
                        // No four-lane test: each lane alone, with no hit
                        // record to fill.
                        let mut left = open;
                        while left != 0 {
                            let lane = left.trailing_zeros() as usize;
                            left &= left - 1;
                            if shape.intersect(&rays[lane], 0.0, t_max[lane]).is_some() {
                                hit |= 1 << lane;
                            }
                        }
                    }
                    if hit == lanes {
                        break;
                    }
                }
                hit
            })
    }
}

/// A BVH's nodes without the primitives: its leaves name ranges of the
/// caller's primitives, stored in the tree's leaf order. The scene's
/// [`Accelerator`] keeps shapes there; a mesh keeps its triangles' indices.
///
/// Built as a binary SAH tree ([`bvh`]), traversed as an 8-wide one ([`wide`]).
#[derive(Debug, Default)]
pub struct Hierarchy {
    /// The root first; empty for no primitives.
    nodes: Vec<WideNode>,
}

impl Hierarchy {
    /// The tree over `count` primitives with (finite, non-empty) bounds
    /// `bounds_of(i)`, its leaves chosen by `leaves`, and the leaf order:
    /// `order[k]` is the primitive that goes `k`-th, or [`GAP`] (only for
    /// [`Leaves::Packets`], at most a third of `count` more positions and a
    /// few).
    /// Built on the current rayon pool's threads; the same tree on any number.
    pub fn build(
        count: usize,
        leaves: Leaves,
        bounds_of: impl Fn(usize) -> Aabb + Sync,
    ) -> (Hierarchy, Vec<u32>) {
        assert!(
            count <= wide::MAX_PRIMITIVES,
            "more primitives than a BVH leaf can name"
        );
        let (nodes, order) = bvh::build_wide(count, leaves, bounds_of);
        (Hierarchy { nodes }, order)
    }

    /// Every leaf's range, for tests.
    #[cfg(test)]
    pub(crate) fn leaves(&self) -> Vec<Range<usize>> {
        let slots = self.nodes.iter().flat_map(|node| node.used_slots());
        slots
            .filter_map(|(_, child)| wide::leaf_range(child))
            .collect()
    }

    /// The surface area heuristic's figure for the tree ([`wide::sah_cost`]).
    pub fn sah_cost(&self) -> f64 {
        wide::sah_cost(&self.nodes)
    }

    /// Interior node `index`, a reference found in the tree.
    #[inline(always)]
    fn node(&self, index: u32) -> &WideNode {
        debug_assert!((index as usize) < self.nodes.len());
        // SAFETY: the traversal follows only references that the collapse
        // wrote into the nodes, each the position of a node it pushed.
        unsafe { self.nodes.get_unchecked(index as usize) }
    }

    /// The bytes the nodes take (not the room after the last, which the
    /// build leaves unwritten, see `bvh::trim`).
    pub fn memory(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<WideNode>()
    }

    /// The nearest hit with `t_min < t < t_max`: `leaf_hit(range, closest)`
    /// answers for the primitives of a leaf, nearer than `closest`.
    ///
    /// At a node the ray is tested against the eight children's boxes at once;
    /// the nearest child it enters is visited next while the others wait on a
    /// fixed-size stack, farthest at the bottom, each with the distance at
    /// which the ray enters it, to be skipped if a closer hit turns up
    /// meanwhile.
    #[inline(always)]
    pub fn closest_hit<T>(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        leaf_hit: impl FnMut(Range<usize>, f32) -> Option<(T, ShapeHit)>,
    ) -> Option<(T, ShapeHit)> {
        self.closest_hit_prefetching(ray, t_min, t_max, leaf_hit, |_| {})
    }

    /// [`Hierarchy::closest_hit`], calling `prefetch_leaf(range)` for each
    /// leaf put aside to be visited later, so that its primitives can be
    /// loaded meanwhile.
    #[inline(always)]
    pub fn closest_hit_prefetching<T>(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        leaf_hit: impl FnMut(Range<usize>, f32) -> Option<(T, ShapeHit)>,
        prefetch_leaf: impl Fn(Range<usize>),
    ) -> Option<(T, ShapeHit)> {
        #[cfg(target_arch = "x86_64")]
        if wide::wide_instructions() {
            // SAFETY: the CPU has AVX2.
            return unsafe { self.closest_hit_avx(ray, t_min, t_max, leaf_hit, prefetch_leaf) };
        }
        self.closest_hit_with::<wide::PlainLoop, T>(ray, t_min, t_max, leaf_hit, prefetch_leaf)
    }

    /// [`Hierarchy::closest_hit_with`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn closest_hit_avx<T>(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        leaf_hit: impl FnMut(Range<usize>, f32) -> Option<(T, ShapeHit)>,
        prefetch_leaf: impl Fn(Range<usize>),
    ) -> Option<(T, ShapeHit)> {
        self.closest_hit_with::<wide::Avx2, T>(ray, t_min, t_max, leaf_hit, prefetch_leaf)
    }

    /// [`Hierarchy::closest_hit_prefetching`] with boxes tested by `B`.
    #[inline(always)]
    fn closest_hit_with<B: wide::BoxTest, T>(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        mut leaf_hit: impl FnMut(Range<usize>, f32) -> Option<(T, ShapeHit)>,
        prefetch_leaf: impl Fn(Range<usize>),
    ) -> Option<(T, ShapeHit)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut closest = t_max;
        let mut best = None;
        let wide_ray = prepared(ray);
        // Left uninitialised: zeroing its 3.5 KB costs more than a small
        // scene's whole traversal.
        let mut stack = [const { MaybeUninit::<(u32, f32)>::uninit() }; STACK_SIZE];
        let mut stack_len = 0;
        // The root is node 0 and never a leaf.
        let mut current = 0u32;
        let octant = wide_ray.octant;
        'visit: loop {
            if let Some(leaf) = wide::leaf_range(current) {
                if let Some(hit) = leaf_hit(leaf, closest) {
                    closest = hit.1.t;
                    best = Some(hit);
                }
            } else {
                let node = self.node(current);
                let (mask, entry) = B::enter(&wide_ray, node, t_min, closest);
                if mask != 0 {
                    // The children in the order of the ray's octant (bit k:
                    // slot k ^ octant), so that a sort by entry keeps that
                    // order among equals: boxes that hold the origin all
                    // have the entry `t_min`, and the octant puts those
                    // lying ahead first.
                    let mut bits = wide::in_octant_order(mask, octant);
                    let first = bits.trailing_zeros() ^ octant;
                    bits &= bits - 1;
                    if bits == 0 {
                        current = node.child(first);
                        continue 'visit;
                    }
                    // Two or more children: sorted by entry, nearest first.
                    let mut order = [(0.0f32, 0u32); WIDTH];
                    order[0] = (entry[first as usize], node.child(first));
                    let mut count = 1;
                    while bits != 0 {
                        let slot = bits.trailing_zeros() ^ octant;
                        bits &= bits - 1;
                        let item = (entry[slot as usize], node.child(slot));
                        let mut at = count;
                        while at > 0 && order[at - 1].0 > item.0 {
                            order[at] = order[at - 1];
                            at -= 1;
                        }
                        order[at] = item;
                        count += 1;
                    }
                    for &(t, child) in order[1..count].iter().rev() {
                        match wide::leaf_range(child) {
                            Some(leaf) => prefetch_leaf(leaf),
                            None => wide::prefetch(&self.nodes, child),
                        }
                        debug_assert!(stack_len < STACK_SIZE);
                        // SAFETY: a node leaves at most WIDTH - 1 entries a
                        // level, and no path is deeper than the binary
                        // tree's, so STACK_SIZE is never reached.
                        unsafe { stack.get_unchecked_mut(stack_len) }.write((child, t));
                        stack_len += 1;
                    }
                    current = order[0].1;
                    continue 'visit;
                }
            }
            // Resume the most recent pending subtree that the ray enters before
            // the closest hit found so far.
            while stack_len > 0 {
                stack_len -= 1;
                // SAFETY: entries below `stack_len` have been written.
                let (child, entry) = unsafe { stack[stack_len].assume_init() };
                if entry <= closest {
                    current = child;
                    continue 'visit;
                }
            }
            return best;
        }
    }

    /// The walk of [`Hierarchy::closest_hit`] for a packet of rays starting at
    /// `t_min` 0, lanes `active`, lane `i` bounded by `closest[i]`:
    /// `leaf_hit(range, lanes, closest)` tests a leaf's primitives for the
    /// lanes that reach it, lowering their `closest`. A node's children are
    /// tested lane by lane; a child is visited, nearest first (by its lanes'
    /// nearest entry), with the lanes that enter it, and skipped on the stack
    /// once every one of them has a hit nearer than its entry.
    #[inline(always)]
    pub fn closest_hit_packet(
        &self,
        rays: &[Ray; PACKET_LANES],
        active: u32,
        closest: &mut [f32; PACKET_LANES],
        leaf_hit: impl FnMut(Range<usize>, u32, &mut [f32; PACKET_LANES]),
    ) {
        #[cfg(target_arch = "x86_64")]
        if wide::wide_instructions() {
            // SAFETY: the CPU has AVX2.
            return unsafe { self.closest_hit_packet_avx(rays, active, closest, leaf_hit) };
        }
        self.closest_hit_packet_with::<wide::PlainLoop>(rays, active, closest, leaf_hit)
    }

    /// [`Hierarchy::closest_hit_packet_with`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn closest_hit_packet_avx(
        &self,
        rays: &[Ray; PACKET_LANES],
        active: u32,
        closest: &mut [f32; PACKET_LANES],
        leaf_hit: impl FnMut(Range<usize>, u32, &mut [f32; PACKET_LANES]),
    ) {
        self.closest_hit_packet_with::<wide::Avx2>(rays, active, closest, leaf_hit)
    }

    /// [`Hierarchy::closest_hit_packet`] with boxes tested by `B`.
    #[inline(always)]
    fn closest_hit_packet_with<B: wide::BoxTest>(
        &self,
        rays: &[Ray; PACKET_LANES],
        active: u32,
        closest: &mut [f32; PACKET_LANES],
        mut leaf_hit: impl FnMut(Range<usize>, u32, &mut [f32; PACKET_LANES]),
    ) {
        if self.nodes.is_empty() || active == 0 {
            return;
        }
        let wide_rays = rays.map(|r| prepared(&r));
        /// A subtree put aside: its node, the lanes that enter it, and where.
        type Pending = (u32, u32, [f32; PACKET_LANES]);
        let mut stack = [const { MaybeUninit::<Pending>::uninit() }; STACK_SIZE];
        let mut stack_len = 0;
        let mut current = 0u32;
        let mut lanes = active;
        'visit: loop {
            if let Some(leaf) = wide::leaf_range(current) {
                leaf_hit(leaf, lanes, closest);
            } else {
                let node = &self.nodes[current as usize];
                // Per child slot: the lanes entering it, and their entries.
                let mut entering = [0u32; WIDTH];
                let mut entries = [[f32::INFINITY; PACKET_LANES]; WIDTH];
                let mut any = 0u32;
                let mut left = lanes;
                while left != 0 {
                    let lane = left.trailing_zeros() as usize;
                    left &= left - 1;
                    let (mut mask, entry) = B::enter(&wide_rays[lane], node, 0.0, closest[lane]);
                    any |= mask;
                    while mask != 0 {
                        let slot = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        entering[slot] |= 1 << lane;
                        entries[slot][lane] = entry[slot];
                    }
                }
                if any != 0 {
                    let nearest_entry =
                        |slot: usize| entries[slot].iter().fold(f32::INFINITY, |a, &b| a.min(b));
                    let first = any.trailing_zeros() as usize;
                    any &= any - 1;
                    if any == 0 {
                        current = node.child(first as u32);
                        lanes = entering[first];
                        continue 'visit;
                    }
                    // Two or more children: sorted by entry, nearest first.
                    let mut order = [(0.0f32, 0usize); WIDTH];
                    order[0] = (nearest_entry(first), first);
                    let mut count = 1;
                    while any != 0 {
                        let slot = any.trailing_zeros() as usize;
                        any &= any - 1;
                        let item = (nearest_entry(slot), slot);
                        let mut at = count;
                        while at > 0 && order[at - 1].0 > item.0 {
                            order[at] = order[at - 1];
                            at -= 1;
                        }
                        order[at] = item;
                        count += 1;
                    }
                    for &(_, slot) in order[1..count].iter().rev() {
                        let child = node.child(slot as u32);
                        if wide::leaf_range(child).is_none() {
                            wide::prefetch(&self.nodes, child);
                        }
                        stack[stack_len].write((child, entering[slot], entries[slot]));
                        stack_len += 1;
                    }
                    let slot = order[0].1;
                    current = node.child(slot as u32);
                    lanes = entering[slot];
                    continue 'visit;
                }
            }
            // Resume the most recent pending subtree that some lane still
            // enters before its closest hit so far.
            while stack_len > 0 {
                stack_len -= 1;
                // SAFETY: entries below `stack_len` have been written.
                let (child, entering, entry) = unsafe { stack[stack_len].assume_init() };
                let mut still = 0;
                for lane in 0..PACKET_LANES {
                    still |= ((entry[lane] <= closest[lane]) as u32) << lane;
                }
                if entering & still != 0 {
                    current = child;
                    lanes = entering & still;
                    continue 'visit;
                }
            }
            return;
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
        leaf_hit: impl FnMut(Range<usize>) -> bool,
    ) -> bool {
        self.any_hit_prefetching(ray, t_min, t_max, leaf_hit, |_| {})
    }

    /// [`Hierarchy::any_hit`], with `prefetch_leaf` as in
    /// [`Hierarchy::closest_hit_prefetching`].
    #[inline(always)]
    pub fn any_hit_prefetching(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        leaf_hit: impl FnMut(Range<usize>) -> bool,
        prefetch_leaf: impl Fn(Range<usize>),
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if wide::wide_instructions() {
            // SAFETY: the CPU has AVX2.
            return unsafe { self.any_hit_avx(ray, t_min, t_max, leaf_hit, prefetch_leaf) };
        }
        self.any_hit_with::<wide::PlainLoop>(ray, t_min, t_max, leaf_hit, prefetch_leaf)
    }

    /// [`Hierarchy::any_hit_with`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn any_hit_avx(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        leaf_hit: impl FnMut(Range<usize>) -> bool,
        prefetch_leaf: impl Fn(Range<usize>),
    ) -> bool {
        self.any_hit_with::<wide::Avx2>(ray, t_min, t_max, leaf_hit, prefetch_leaf)
    }

    /// [`Hierarchy::any_hit_prefetching`] with boxes tested by `B`.
    #[inline(always)]
    fn any_hit_with<B: wide::BoxTest>(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        mut leaf_hit: impl FnMut(Range<usize>) -> bool,
        prefetch_leaf: impl Fn(Range<usize>),
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let wide_ray = prepared(ray);
        let mut stack = [const { MaybeUninit::<u32>::uninit() }; STACK_SIZE];
        let mut stack_len = 0;
        let mut current = 0u32;
        let octant = wide_ray.octant;
        loop {
            if let Some(leaf) = wide::leaf_range(current) {
                if leaf_hit(leaf) {
                    return true;
                }
            } else {
                let node = self.node(current);
                let (mask, _) = B::enter(&wide_ray, node, t_min, t_max);
                if mask != 0 {
                    // Far first: the octant order backwards. Measured against
                    // near first and the plain slot order (BENCHMARKS.md,
                    // "After round 4"): a ray leaving a surface or the inside
                    // of a closed mesh meets nothing near where it starts,
                    // its hits lie ahead.
                    let reversed = octant ^ 7;
                    let mut order = wide::in_octant_order(mask, reversed);
                    current = node.child(order.trailing_zeros() ^ reversed);
                    order &= order - 1;
                    while order != 0 {
                        let last = 31 - order.leading_zeros();
                        order ^= 1 << last;
                        let child = node.child(last ^ reversed);
                        match wide::leaf_range(child) {
                            Some(leaf) => prefetch_leaf(leaf),
                            None => wide::prefetch(&self.nodes, child),
                        }
                        debug_assert!(stack_len < STACK_SIZE);
                        // SAFETY: as in `closest_hit_with`.
                        unsafe { stack.get_unchecked_mut(stack_len) }.write(child);
                        stack_len += 1;
                    }
                    continue;
                }
            }
            if stack_len == 0 {
                return false;
            }
            stack_len -= 1;
            // SAFETY: entries below `stack_len` have been written.
            current = unsafe { stack[stack_len].assume_init() };
        }
    }

    /// The walk of [`Hierarchy::any_hit`] for a packet of rays starting at
    /// `t_min` 0, lanes `active`, lane `i` bounded by `t_max[i]`:
    /// `leaf_hit(range, lanes)` answers which of `lanes` hit a leaf's
    /// primitives. A child is visited with the lanes that enter it and have
    /// not hit yet; the walk ends when every lane has hit. Returns the lanes
    /// that hit.
    #[inline(always)]
    pub fn any_hit_packet(
        &self,
        rays: &[Ray; PACKET_LANES],
        t_max: &[f32; PACKET_LANES],
        active: u32,
        leaf_hit: impl FnMut(Range<usize>, u32) -> u32,
    ) -> u32 {
        #[cfg(target_arch = "x86_64")]
        if wide::wide_instructions() {
            // SAFETY: the CPU has AVX2.
            return unsafe { self.any_hit_packet_avx(rays, t_max, active, leaf_hit) };
        }
        self.any_hit_packet_with::<wide::PlainLoop>(rays, t_max, active, leaf_hit)
    }

    /// [`Hierarchy::any_hit_packet_with`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn any_hit_packet_avx(
        &self,
        rays: &[Ray; PACKET_LANES],
        t_max: &[f32; PACKET_LANES],
        active: u32,
        leaf_hit: impl FnMut(Range<usize>, u32) -> u32,
    ) -> u32 {
        self.any_hit_packet_with::<wide::Avx2>(rays, t_max, active, leaf_hit)
    }

    /// [`Hierarchy::any_hit_packet`] with boxes tested by `B`.
    #[inline(always)]
    fn any_hit_packet_with<B: wide::BoxTest>(
        &self,
        rays: &[Ray; PACKET_LANES],
        t_max: &[f32; PACKET_LANES],
        active: u32,
        mut leaf_hit: impl FnMut(Range<usize>, u32) -> u32,
    ) -> u32 {
        if self.nodes.is_empty() || active == 0 {
            return 0;
        }
        let wide_rays = rays.map(|r| prepared(&r));
        // Far first in the octant of the first lane (the order changes how
        // soon a lane stops, never whether it hits).
        let reversed = wide_rays[active.trailing_zeros() as usize].octant ^ 7;
        // A subtree put aside, and the lanes that enter it.
        let mut stack = [const { MaybeUninit::<(u32, u32)>::uninit() }; STACK_SIZE];
        let mut stack_len = 0;
        let mut current = 0u32;
        let mut lanes = active;
        let mut blocked = 0u32;
        'visit: loop {
            if let Some(leaf) = wide::leaf_range(current) {
                blocked |= leaf_hit(leaf, lanes);
                if blocked == active {
                    return blocked;
                }
            } else {
                let node = self.node(current);
                // Per child slot: the lanes entering it.
                let mut entering = [0u32; WIDTH];
                let mut any = 0u32;
                let mut left = lanes;
                while left != 0 {
                    let lane = left.trailing_zeros() as usize;
                    left &= left - 1;
                    let (mut mask, _) = B::enter(&wide_rays[lane], node, 0.0, t_max[lane]);
                    any |= mask;
                    while mask != 0 {
                        let slot = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        entering[slot] |= 1 << lane;
                    }
                }
                if any != 0 {
                    let mut order = wide::in_octant_order(any, reversed);
                    let first = (order.trailing_zeros() ^ reversed) as usize;
                    order &= order - 1;
                    while order != 0 {
                        let last = 31 - order.leading_zeros();
                        order ^= 1 << last;
                        let slot = (last ^ reversed) as usize;
                        let child = node.child(slot as u32);
                        if wide::leaf_range(child).is_none() {
                            wide::prefetch(&self.nodes, child);
                        }
                        debug_assert!(stack_len < STACK_SIZE);
                        // SAFETY: as in `closest_hit_with`.
                        unsafe { stack.get_unchecked_mut(stack_len) }
                            .write((child, entering[slot]));
                        stack_len += 1;
                    }
                    current = node.child(first as u32);
                    lanes = entering[first];
                    continue 'visit;
                }
            }
            // Resume the most recent pending subtree with lanes not yet hit.
            while stack_len > 0 {
                stack_len -= 1;
                // SAFETY: entries below `stack_len` have been written.
                let (child, entering) = unsafe { stack[stack_len].assume_init() };
                if entering & !blocked != 0 {
                    current = child;
                    lanes = entering & !blocked;
                    continue 'visit;
                }
            }
            return blocked;
        }
    }
}

/// The ray with its reciprocal direction, for the box tests.
#[inline(always)]
fn prepared(ray: &Ray) -> WideRay {
    let o = ray.origin;
    WideRay::new([o.x, o.y, o.z], safe_inverses(ray.dir))
}

/// [`safe_inverse`] of each component of `d`, in one SSE division on x86-64
/// (~15 fewer instructions a query than three scalar ones), bit for bit the same.
#[inline(always)]
fn safe_inverses(d: Vec3) -> [f32; 3] {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE is part of x86-64; `Vec3` is `repr(C, align(16))` with four
    // `f32` lanes, so the aligned load reads exactly it (the fourth lane's
    // result is dropped).
    unsafe {
        use std::arch::x86_64::*;
        let d = _mm_load_ps(&d as *const Vec3 as *const f32);
        let inv = _mm_div_ps(_mm_set1_ps(1.0), d);
        let sign_bit = _mm_set1_ps(-0.0);
        // |inv| < ∞ is false for ±∞ and NaN, as `is_finite` is.
        let finite = _mm_cmplt_ps(_mm_andnot_ps(sign_bit, inv), _mm_set1_ps(f32::INFINITY));
        let largest = _mm_or_ps(_mm_and_ps(d, sign_bit), _mm_set1_ps(f32::MAX));
        let r = _mm_or_ps(_mm_and_ps(finite, inv), _mm_andnot_ps(finite, largest));
        let mut lanes = [0.0f32; 4];
        _mm_storeu_ps(lanes.as_mut_ptr(), r);
        [lanes[0], lanes[1], lanes[2]]
    }
    #[cfg(not(target_arch = "x86_64"))]
    [safe_inverse(d.x), safe_inverse(d.y), safe_inverse(d.z)]
}

/// The renderer shares one accelerator between its threads.
#[allow(dead_code)]
fn accelerator_is_shareable_between_threads() {
    fn check<T: Send + Sync>() {}
    check::<Accelerator>();
}

/// Slab distances are inflated by this factor before comparison, so rounding never
/// makes a ray that touches a box miss it (pbrt-v4's `1 + 2 γ(3)`, Pharr et al.,
/// *Physically Based Rendering*, 4th ed., §6.8).
pub(crate) const SLAB_ROUNDING: f32 =
    1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// 1/d, with ±f32::MAX in place of ±∞ for zero components: then a box face
/// through the origin gives 0 × MAX = 0 rather than 0 × ∞ = NaN, and the slab
/// test needs no special cases.
#[inline]
#[cfg_attr(all(target_arch = "x86_64", not(test)), allow(dead_code))]
fn safe_inverse(d: f32) -> f32 {
    let inv = 1.0 / d;
    if inv.is_finite() {
        inv
    } else {
        f32::MAX.copysign(d)
    }
}

#[cfg(test)]
mod packet_tests;
#[cfg(test)]
mod tests;

#[cfg(test)]
mod inverse_tests {
    use super::*;

    #[test]
    fn lane_inverses_equal_the_scalar_ones_bit_for_bit() {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-39,
            -1e-39,
            f32::MIN_POSITIVE,
            3e-38,
            0.3,
            -0.7,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        let mut rng = crate::sampling::rng::SplitMix64::new(7);
        let mut values: Vec<f32> = special.to_vec();
        for _ in 0..2000 {
            values.push(f32::from_bits((rng.next() >> 32) as u32));
        }
        for w in values.windows(3) {
            let d = Vec3::new(w[0], w[1], w[2]);
            let lanes = safe_inverses(d);
            let scalar = [safe_inverse(d.x), safe_inverse(d.y), safe_inverse(d.z)];
            for (a, b) in lanes.iter().zip(scalar) {
                // NaN inputs give ±MAX, never NaN, so bits compare.
                assert_eq!(a.to_bits(), b.to_bits(), "d = {d:?}");
            }
        }
    }
}
