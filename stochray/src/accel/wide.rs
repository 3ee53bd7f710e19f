//! The 8-wide BVH traversed by the queries: the binary SAH tree of [`super::bvh`]
//! collapsed so that each node holds the boxes of up to eight children, stored
//! as arrays of eight floats per bound and axis, so that one ray is tested
//! against all eight boxes at once: in AVX instructions where the CPU has
//! them (detected at run time, see [`wide_instructions`]), otherwise in a
//! plain loop. Both do the same arithmetic in the same order (no fused
//! multiply-add), so every CPU finds the same hits.
//!
//! Collapse: a node takes its binary node's two children, then repeatedly
//! replaces the interior child of largest surface area by its own two
//! children until it has eight (Wald et al., "Getting Rid of Packets", 2008,
//! build their 4- and 16-wide trees this way). The boxes are the binary
//! tree's, so a ray reaches exactly the leaves it did in the binary tree.
//! With eight children a ray's path down the tree crosses a third fewer
//! levels than in a 4-wide tree, at nodes twice the size: fewer dependent
//! loads a ray.
//!
//! Slots: a node's children are placed so that a ray meets them roughly in
//! the order `slot ^ octant` ([`octant_slots`]), where the octant holds the
//! signs of its direction. The closest-hit traversal sorts the children it
//! enters by distance and takes equals in that order; the any-hit traversal
//! takes them in it, backwards, without sorting. Both tree arrays of a large
//! mesh, the nodes and the triangle packets, ask for huge pages
//! ([`advise_huge_pages`]).

#[cfg(test)]
use super::bvh::binary::BvhNode;
use crate::math::{Aabb, Vec3, F4};

/// Children per node.
pub const WIDTH: usize = 8;

/// A child that is a leaf: this bit, its primitive count less one in
/// [`COUNT_SHIFT`].., and the position of its first primitive below.
const LEAF_BIT: u32 = 1 << 31;
const COUNT_SHIFT: u32 = 29;
const OFFSET_MASK: u32 = (1 << COUNT_SHIFT) - 1;
/// Most primitives a tree can hold: leaf positions take 29 bits.
pub const MAX_PRIMITIVES: usize = 1 << COUNT_SHIFT;
/// An unused child slot; its box is inverted, so no ray enters it.
const NO_CHILD: u32 = u32::MAX;

/// Most entries a traversal stack can hold: each node visited leaves at most
/// seven siblings waiting, and no tree is deeper than the binary one.
pub const STACK_SIZE: usize = (WIDTH - 1) * super::bvh::MAX_DEPTH + 1;

/// Eight children's boxes and references in 108 bytes (128 in an array,
/// two cache lines). The boxes are quantised to the node's own box (Mahovsky
/// and Wyvill, "Memory-Conserving Bounding Volume Hierarchies with Coherent
/// Raytracing", 2006; Embree's compact nodes do the same): a plane is
/// `origin + q × step` for a byte `q`, with `step` a power of two, and `q`
/// rounded outwards so that each box holds its child's whole box, also after
/// the rounding of that sum (which the traversal computes exactly so).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct WideNode {
    /// The lower corner of the box around the children.
    origin: [f32; 3],
    /// One quantisation step along each axis (0 where the box is flat).
    step: [f32; 3],
    children: [u32; WIDTH],
    /// `planes[axis][slot]`: the children's minima along `axis`, in steps
    /// above `origin`; `planes[3 + axis]` their maxima.
    planes: [[u8; WIDTH]; 6],
    /// Bit `slot` set for a slot that holds a child.
    used: u32,
}

const _: () = assert!(std::mem::size_of::<WideNode>() == 128);

impl WideNode {
    /// The node over these children, slot by slot (at most [`WIDTH`]); a
    /// slot whose reference is [`NO_CHILD`] stays empty.
    pub(super) fn new(children: &[(Aabb, u32)]) -> WideNode {
        debug_assert!(children.len() <= WIDTH);
        let mut node = WideNode {
            origin: [0.0; 3],
            step: [0.0; 3],
            children: [NO_CHILD; WIDTH],
            planes: [[0; WIDTH]; 6],
            used: 0,
        };
        let used = || children.iter().filter(|c| c.1 != NO_CHILD);
        for axis in 0..3 {
            let low = used().map(|c| c.0.min[axis]).fold(f32::INFINITY, f32::min);
            let high = used()
                .map(|c| c.0.max[axis])
                .fold(f32::NEG_INFINITY, f32::max);
            if low > high {
                // No child at all (a placeholder).
                continue;
            }
            let step = quantisation_step(low, high);
            node.origin[axis] = low;
            node.step[axis] = step;
            if step != 0.0 {
                let mut minima = [low; WIDTH];
                let mut maxima = [low; WIDTH];
                let mut used_mask = 0u32;
                for (slot, (bounds, child)) in children.iter().enumerate() {
                    if *child != NO_CHILD {
                        minima[slot] = bounds.min[axis];
                        maxima[slot] = bounds.max[axis];
                        used_mask |= 1 << slot;
                    }
                }
                node.planes[axis] = quantised_below(&minima, used_mask, low, step);
                node.planes[3 + axis] = quantised_above(&maxima, used_mask, low, step);
                continue;
            }
            for (slot, (bounds, child)) in children.iter().enumerate() {
                if *child != NO_CHILD {
                    node.planes[axis][slot] = step_below(bounds.min[axis], low, step);
                    node.planes[3 + axis][slot] = step_above(bounds.max[axis], low, step);
                }
            }
        }
        for (slot, &(_, child)) in children.iter().enumerate() {
            node.children[slot] = child;
            node.used |= ((child != NO_CHILD) as u32) << slot;
        }
        node
    }

    /// Plane `q` of `axis`, as both box tests compute it.
    #[inline(always)]
    fn plane(&self, axis: usize, q: u8) -> f32 {
        plane(self.origin[axis], self.step[axis], q)
    }
}

#[inline(always)]
fn plane(origin: f32, step: f32, q: u8) -> f32 {
    origin + q as f32 * step
}

/// The smallest power of two `step` with `low + 255 step >= high` (0 if
/// `low == high`): exact products `q × step`, and the top plane at or above
/// `high` since rounding to nearest is monotonic.
fn quantisation_step(low: f32, high: f32) -> f32 {
    let needed = (high as f64 - low as f64) / 255.0;
    if needed <= 0.0 {
        return 0.0;
    }
    // The exponent of the power of two at or above `needed` (a normal f64:
    // at least 2^-149 / 255), read from its bits; no smaller than that of
    // the smallest positive f32, a subnormal power of two.
    let bits = needed.to_bits();
    let exponent = (bits >> 52) as i32 - 1023 + (bits & ((1 << 52) - 1) != 0) as i32;
    f64::from_bits(((exponent.max(-149) + 1023) as u64) << 52) as f32
}

/// [`step_below`] of each used slot's value (0 for the others), four slots
/// at once in lanes: a first guess from a product by the step's inverse,
/// one step down and one up where the planes say so, and a check that the
/// answer is the largest `q` whose plane is at or below the value. That `q`
/// is unique (the planes never decrease with `q`), so where the check holds
/// it is [`step_below`]'s answer; where it fails (a step far below the
/// spacing of floats near `origin`, planes that repeat), [`step_below`]
/// settles that slot.
fn quantised_below(values: &[f32; WIDTH], used: u32, origin: f32, step: f32) -> [u8; WIDTH] {
    let lanes = QuantisationLanes::new(origin, step);
    let mut out = [0u8; WIDTH];
    for half in 0..WIDTH / 4 {
        let v = F4(std::array::from_fn(|i| values[4 * half + i]));
        let mut q = lanes.guess(v);
        // Down one where the plane of the guess lies above the value.
        q = F4::select(lanes.plane(q).gt(v), q - F4::splat(1.0), q);
        q = q.max(F4::splat(0.0));
        // Up one where the next plane is still at or below it.
        let next = (q + F4::splat(1.0)).min(F4::splat(255.0));
        let up = lanes.plane(next).le(v) & q.lt(F4::splat(255.0));
        q = F4::select(up, next, q);
        let next = (q + F4::splat(1.0)).min(F4::splat(255.0));
        let settled = lanes.plane(q).le(v) & (lanes.plane(next).gt(v) | q.eq(F4::splat(255.0)));
        let lanes_out = &mut out[4 * half..4 * half + 4];
        let values = &values[4 * half..4 * half + 4];
        settle(lanes_out, q, settled.bits(), used >> (4 * half), |i| {
            step_below(values[i], origin, step)
        });
    }
    out
}

/// [`step_above`] of each used slot's value (0 for the others), in lanes as
/// [`quantised_below`]: the answer checked to be the smallest `q` whose
/// plane is at or above the value.
fn quantised_above(values: &[f32; WIDTH], used: u32, origin: f32, step: f32) -> [u8; WIDTH] {
    let lanes = QuantisationLanes::new(origin, step);
    let mut out = [0u8; WIDTH];
    for half in 0..WIDTH / 4 {
        let v = F4(std::array::from_fn(|i| values[4 * half + i]));
        let mut q = lanes.guess(v);
        // Up one where the plane of the guess lies below the value.
        let next = (q + F4::splat(1.0)).min(F4::splat(255.0));
        q = F4::select(lanes.plane(q).lt(v), next, q);
        // Down one where the plane before is still at or above it.
        let before = (q - F4::splat(1.0)).max(F4::splat(0.0));
        let down = v.le(lanes.plane(before)) & q.gt(F4::splat(0.0));
        q = F4::select(down, before, q);
        let before = (q - F4::splat(1.0)).max(F4::splat(0.0));
        let settled = v.le(lanes.plane(q)) & (lanes.plane(before).lt(v) | q.eq(F4::splat(0.0)));
        let lanes_out = &mut out[4 * half..4 * half + 4];
        let values = &values[4 * half..4 * half + 4];
        settle(lanes_out, q, settled.bits(), used >> (4 * half), |i| {
            step_above(values[i], origin, step)
        });
    }
    out
}

/// Four slots' planes from the lanes `q` where bit `i` of `settled` says
/// the check held, from `search(i)` where it did not; 0 for the slots not in
/// `used`.
fn settle(out: &mut [u8], q: F4, settled: u32, used: u32, search: impl Fn(usize) -> u8) {
    for (i, plane) in out.iter_mut().enumerate() {
        *plane = match (used >> i & 1, settled >> i & 1) {
            (0, _) => 0,
            (_, 1) => q.0[i] as u8,
            _ => search(i),
        };
    }
}

/// An axis's origin and step in lanes, for [`quantised_below`] and
/// [`quantised_above`].
struct QuantisationLanes {
    origin: F4,
    step: F4,
    /// The step's inverse (a power of two, exact where it is a normal
    /// float; only a first guess rests on it).
    inverse: F4,
}

impl QuantisationLanes {
    fn new(origin: f32, step: f32) -> QuantisationLanes {
        QuantisationLanes {
            origin: F4::splat(origin),
            step: F4::splat(step),
            inverse: F4::splat(1.0 / step),
        }
    }

    /// Plane `q` (whole numbers in lanes), as [`plane`] computes it.
    #[inline(always)]
    fn plane(&self, q: F4) -> F4 {
        self.origin + q * self.step
    }

    /// `(value - origin) / step` truncated into 0..=255 (NaN to 0): within
    /// one of the answer but for steps the floats near `origin` cannot
    /// resolve, which the checks after it catch.
    #[inline(always)]
    fn guess(&self, value: F4) -> F4 {
        let scaled = ((value - self.origin) * self.inverse)
            .max(F4::splat(0.0))
            .min(F4::splat(255.0));
        F4(scaled.truncate().map(|q| q as f32))
    }
}

/// The largest `q` whose plane is at or below `value` (>= `origin`).
fn step_below(value: f32, origin: f32, step: f32) -> u8 {
    if step == 0.0 {
        return 0;
    }
    // A first guess (conversion truncates, a floor for these non-negative
    // numbers; `f64::floor` is a library call without SSE4.1); the loops
    // settle the exact answer from any start.
    let mut q = steps_above_origin(value, origin, step) as u8;
    while q > 0 && plane(origin, step, q) > value {
        q -= 1;
    }
    while q < 255 && plane(origin, step, q + 1) <= value {
        q += 1;
    }
    debug_assert!(plane(origin, step, q) <= value);
    q
}

/// `(value - origin) / step` within [0, 255], roughly: a first guess for
/// [`step_below`] and [`step_above`]. A product by the inverse, as a division
/// takes several times as long (and is no more exact for the loops after).
#[inline(always)]
fn steps_above_origin(value: f32, origin: f32, step: f32) -> f64 {
    ((value as f64 - origin as f64) * (1.0 / step as f64)).clamp(0.0, 255.0)
}

/// The smallest `q` whose plane is at or above `value` (within the step's
/// range).
fn step_above(value: f32, origin: f32, step: f32) -> u8 {
    if step == 0.0 {
        return 0;
    }
    let scaled = steps_above_origin(value, origin, step);
    let mut q = scaled as u8;
    q += ((q as f64) < scaled) as u8;
    while q < 255 && plane(origin, step, q) < value {
        q += 1;
    }
    while q > 0 && plane(origin, step, q - 1) >= value {
        q -= 1;
    }
    debug_assert!(plane(origin, step, q) >= value);
    q
}

/// A child reference: a leaf (its primitives' range) or an interior node.
#[inline(always)]
pub fn leaf_range(child: u32) -> Option<std::ops::Range<usize>> {
    (child & LEAF_BIT != 0).then(|| {
        let start = (child & OFFSET_MASK) as usize;
        let count = ((child & !LEAF_BIT) >> COUNT_SHIFT) as usize + 1;
        start..start + count
    })
}

/// The reference to a leaf of these primitives (one to four).
pub(super) fn leaf_reference(range: std::ops::Range<usize>) -> u32 {
    debug_assert!((1..=4).contains(&range.len()) && range.end <= MAX_PRIMITIVES);
    LEAF_BIT | ((range.len() as u32 - 1) << COUNT_SHIFT) | range.start as u32
}

/// Places the leaves of `nodes` (over positions `0..count`) in aligned
/// groups of `lanes` positions, each leaf within one group, and rewrites
/// their references; returns the new positions' old ones,
/// [`super::bvh::GAP`] in the gaps.
///
/// The leaves are taken in their order and each goes to the group with the
/// least room that holds it among the latest group left with one, two, ...
/// `lanes - 1` free positions (best fit, so a leaf of three and one of one
/// share a group), else to a new group. A group is given up only when a
/// newer one has as much room left, which happens only to groups with one
/// free position (a leaf that found no room is longer than every room
/// open): so at most `count / 3` gaps, and a few at the end.
pub(super) fn pad_leaves(nodes: &mut [WideNode], count: usize, lanes: usize) -> Vec<u32> {
    // At each leaf's first position, its length, then its new start.
    let mut placed = vec![0u32; count];
    for node in nodes.iter() {
        for slot in 0..WIDTH {
            if node.used >> slot & 1 == 1 {
                if let Some(leaf) = leaf_range(node.children[slot]) {
                    placed[leaf.start] = leaf.len() as u32;
                }
            }
        }
    }
    let mut positions = Vec::with_capacity(count + count / 4 + lanes);
    // `open[room]`: the latest group with `room` free positions at its end.
    let mut open = [None::<usize>; WIDTH];
    debug_assert!(lanes <= WIDTH);
    let mut k = 0;
    while k < count {
        let len = placed[k] as usize;
        assert!((1..=lanes).contains(&len), "position {k} starts no leaf");
        let fit = (len..lanes).find(|&room| open[room].is_some());
        let start = match fit {
            Some(room) => {
                let group = open[room].take().expect("an open group");
                if room > len {
                    open[room - len] = Some(group);
                }
                group * lanes + lanes - room
            }
            None => {
                let group = positions.len() / lanes;
                positions.resize(positions.len() + lanes, super::bvh::GAP);
                if len < lanes {
                    open[lanes - len] = Some(group);
                }
                group * lanes
            }
        };
        placed[k] = start as u32;
        for (i, position) in positions[start..start + len].iter_mut().enumerate() {
            *position = (k + i) as u32;
        }
        k += len;
    }
    // No gaps past the last leaf.
    while positions.last() == Some(&super::bvh::GAP) {
        positions.pop();
    }
    assert!(
        positions.len() <= MAX_PRIMITIVES,
        "more primitives and gaps than a BVH leaf can name"
    );
    for node in nodes.iter_mut() {
        for slot in 0..WIDTH {
            if node.used >> slot & 1 == 1 {
                if let Some(leaf) = leaf_range(node.children[slot]) {
                    let start = placed[leaf.start] as usize;
                    node.children[slot] = leaf_reference(start..start + leaf.len());
                }
            }
        }
    }
    positions
}

impl WideNode {
    /// A node whose children are filled in later.
    pub(super) const PLACEHOLDER: WideNode = WideNode {
        origin: [0.0; 3],
        step: [0.0; 3],
        children: [NO_CHILD; WIDTH],
        planes: [[0; WIDTH]; 6],
        used: 0,
    };

    /// Moves the references to interior children by `by` positions: for a
    /// subtree built in an array of its own and appended to another.
    pub(super) fn shift_interior_children(&mut self, by: u32) {
        for (slot, child) in self.children.iter_mut().enumerate() {
            if self.used >> slot & 1 == 1 && *child & LEAF_BIT == 0 {
                *child += by;
            }
        }
    }
}

#[cfg(test)]
impl PartialEq for WideNode {
    fn eq(&self, other: &WideNode) -> bool {
        let bits = |v: [f32; 3]| v.map(f32::to_bits);
        bits(self.origin) == bits(other.origin)
            && bits(self.step) == bits(other.step)
            && self.children == other.children
            && self.planes == other.planes
            && self.used == other.used
    }
}

#[cfg(test)]
fn leaf_child(node: &BvhNode) -> u32 {
    leaf_reference(node.primitives())
}

/// The wide tree of a binary one (depth-first, the root first); empty for
/// an empty tree. A tree that is one leaf becomes a root with one child.
///
/// The build makes the same tree without the binary one
/// ([`super::bvh::build_wide`]); this is what it is tested against.
#[cfg(test)]
pub fn collapse(binary: &[BvhNode]) -> Vec<WideNode> {
    let mut wide = Vec::with_capacity(binary.len() / 4 + 1);
    match binary.first() {
        None => {}
        Some(root) if root.count > 0 => {
            wide.push(WideNode::new(&[(root.bounds(), leaf_child(root))]));
        }
        Some(_) => {
            collapse_node(binary, 0, &mut wide);
        }
    }
    wide.shrink_to_fit();
    advise_huge_pages(&wide);
    wide
}

/// Asks the kernel to back `items` with 2 MB pages where it can (Linux's
/// transparent huge pages, at once if it can, else in the background; a
/// no-op elsewhere, for arrays under 4 MB, or if refused). A large mesh's
/// nodes and triangle packets are read at random, and with 4 KB pages most
/// of those reads also miss the TLB. Embree's allocator asks the same of its
/// BVH.
pub(crate) fn advise_huge_pages<T>(items: &[T]) {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        const HUGE_PAGE: usize = 2 << 20;
        let start = items.as_ptr() as usize;
        let end = start + std::mem::size_of_val(items);
        // Only whole huge pages inside the array: its neighbours keep theirs.
        let (first, last) = (
            start.next_multiple_of(HUGE_PAGE),
            end / HUGE_PAGE * HUGE_PAGE,
        );
        if last >= first + 2 * HUGE_PAGE {
            let address = first as *mut libc::c_void;
            // SAFETY: both advices change how the pages are backed, never
            // their contents; the range lies inside `items`, page-aligned.
            // A refusal (an old kernel, no THP) leaves things as they were.
            unsafe {
                libc::madvise(address, last - first, libc::MADV_HUGEPAGE);
                libc::madvise(address, last - first, libc::MADV_COLLAPSE);
            }
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    let _ = items;
}

/// Appends the wide node for binary interior node `index` and its subtree;
/// returns its position.
#[cfg(test)]
fn collapse_node(binary: &[BvhNode], index: usize, wide: &mut Vec<WideNode>) -> u32 {
    let position = wide.len();
    // A placeholder until the children's positions are known.
    wide.push(WideNode::new(&[]));
    let children_of = |i: usize| [i + 1, binary[i].offset as usize];
    let mut children = [0usize; WIDTH];
    children[..2].copy_from_slice(&children_of(index));
    let mut count = 2;
    while count < WIDTH {
        // The interior child of largest area opens up (the first of equals).
        let mut widest = None;
        let mut widest_area = f32::NEG_INFINITY;
        for (slot, &child) in children[..count].iter().enumerate() {
            let node = &binary[child];
            let area = node.bounds().surface_area();
            if node.count == 0 && area > widest_area {
                widest = Some(slot);
                widest_area = area;
            }
        }
        let Some(slot) = widest else { break };
        let [first, second] = children_of(children[slot]);
        children.copy_within(slot + 1..count, slot + 2);
        children[slot] = first;
        children[slot + 1] = second;
        count += 1;
    }
    let centre = |i: usize| {
        let b = binary[i].bounds();
        (b.min + b.max) * 0.5
    };
    let slot_of = octant_slots(centre(index), children[..count].iter().map(|&c| centre(c)));
    let mut slots = [(Aabb::EMPTY, NO_CHILD); WIDTH];
    for (&child, &slot) in children[..count].iter().zip(&slot_of) {
        let node = &binary[child];
        let reference = if node.count > 0 {
            leaf_child(node)
        } else {
            collapse_node(binary, child, wide)
        };
        slots[slot] = (node.bounds(), reference);
    }
    wide[position] = WideNode::new(&slots);
    position as u32
}

/// The surface area heuristic's figure for a wide tree: the nodes a ray
/// through the root's box visits and the primitives it tests, on average
/// over uniformly distributed lines (a child's box entered with the ratio of
/// its area to the root's), one unit each. Lower is a better tree; for
/// comparing builds.
pub fn sah_cost(nodes: &[WideNode]) -> f64 {
    let Some(root) = nodes.first() else {
        return 0.0;
    };
    let root_area = root
        .used_slots()
        .fold(Aabb::EMPTY, |u, (b, _)| u.union(b))
        .surface_area() as f64;
    if root_area <= 0.0 {
        return 1.0;
    }
    let mut cost = 1.0;
    let mut waiting = vec![0u32];
    while let Some(index) = waiting.pop() {
        for (bounds, child) in nodes[index as usize].used_slots() {
            let entered = bounds.surface_area() as f64 / root_area;
            match leaf_range(child) {
                Some(range) => cost += entered * range.len() as f64,
                None => {
                    cost += entered;
                    waiting.push(child);
                }
            }
        }
    }
    cost
}

impl WideNode {
    /// The node over these children (at most [`WIDTH`]), each in the slot
    /// [`octant_slots`] gives it about the centre of their union: the build's
    /// nodes, which the tests check against [`collapse`]'s.
    pub(super) fn by_octant(children: &[(Aabb, u32)]) -> WideNode {
        let centre = |b: &Aabb| (b.min + b.max) * 0.5;
        let parent = children.iter().fold(Aabb::EMPTY, |u, &(b, _)| u.union(b));
        let slot_of = octant_slots(centre(&parent), children.iter().map(|(b, _)| centre(b)));
        let mut slots = [(Aabb::EMPTY, NO_CHILD); WIDTH];
        for (&child, &slot) in children.iter().zip(&slot_of) {
            slots[slot] = child;
        }
        WideNode::new(&slots)
    }
}

/// The slot of each child (given by the centres of their boxes) such that a
/// ray whose direction has the signs of octant `o` (bit `axis` set where the
/// direction is negative) meets the children roughly in the order of
/// `slot ^ o`: no sorting during the traversal (Ylitie et al., "Efficient
/// Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs", 2017,
/// §3.2). Slot `j` wants the child lying farthest back along the diagonal
/// `d_j` of octant `j`, that is the smallest `(centre - parent) · d_j`; the
/// pairs are taken greedily, cheapest first (the first of equals: the lower
/// child, then the lower slot).
fn octant_slots(parent: Vec3, centres: impl Iterator<Item = Vec3>) -> [usize; WIDTH] {
    // Each pair as one integer key that orders as the cost (by
    // `f32::total_cmp`), then the child, then the slot: no two keys are
    // equal, so an unstable sort of plain integers gives the one order.
    let mut keys = [0u64; WIDTH * WIDTH];
    let mut pairs = 0;
    let mut count = 0;
    for (child, centre) in centres.enumerate() {
        let offset = centre - parent;
        for slot in 0..WIDTH {
            let diagonal = Vec3::new(
                octant_sign(slot, 0),
                octant_sign(slot, 1),
                octant_sign(slot, 2),
            );
            let cost = total_order_key(offset.dot(diagonal));
            keys[pairs] = (cost as u64) << 32 | (child as u64) << 8 | slot as u64;
            pairs += 1;
        }
        count += 1;
    }
    // Greedy: the smallest key whose child and slot are both free, again
    // and again, which is the first such key of the sorted list each time
    // (a key once passed over stays unusable). A pair is struck out by
    // making its key the largest; a search for the least of up to 64 keys
    // without branches costs less than sorting them.
    let keys = &mut keys[..pairs];
    keys.sort_unstable();
    let mut slot_of = [usize::MAX; WIDTH];
    let mut taken = 0u32;
    let mut placed = 0;
    for &key in keys.iter() {
        if placed == count {
            break;
        }
        let (child, slot) = ((key >> 8) as u8 as usize, key as u8 as usize);
        if slot_of[child] == usize::MAX && taken >> slot & 1 == 0 {
            slot_of[child] = slot;
            taken |= 1 << slot;
            placed += 1;
        }
    }
    slot_of
}

/// An unsigned integer that orders as `x` does by [`f32::total_cmp`]:
/// negative numbers' magnitude bits reversed, then the sign bit flipped.
#[inline(always)]
fn total_order_key(x: f32) -> u32 {
    let bits = x.to_bits();
    let flip = ((bits as i32 >> 31) as u32 >> 1) | 1 << 31;
    bits ^ flip
}

/// The sign along `axis` of the diagonal of octant `octant`.
fn octant_sign(octant: usize, axis: usize) -> f32 {
    if octant >> axis & 1 == 1 {
        -1.0
    } else {
        1.0
    }
}

/// The bits of an eight-bit slot mask moved from slot `j` to position `j ^
/// octant`: the order in which a ray of that octant takes the slots (see
/// [`octant_slots`]). No branches: the three swaps are kept or undone by
/// masks.
#[inline(always)]
pub fn in_octant_order(mask: u32, octant: u32) -> u32 {
    let keep = |bit: u32| ((octant >> bit) & 1).wrapping_sub(1);
    let swap = |m: u32, shift: u32, low: u32, bit: u32| {
        let swapped = ((m & low) << shift) | ((m >> shift) & low);
        let keep = keep(bit);
        (m & keep) | (swapped & !keep)
    };
    let m = swap(mask, 1, 0x55, 0);
    let m = swap(m, 2, 0x33, 1);
    swap(m, 4, 0x0f, 2)
}

/// A ray prepared for testing a node's boxes at once.
pub struct WideRay {
    origin: [f32; 3],
    /// 1/dir, with ±f32::MAX in place of ±∞ (see `SlabRay` in the parent).
    inv_dir: [f32; 3],
    /// Rows of [`WideNode::bounds`] with the planes the ray meets first and
    /// last along each axis (minima for a positive direction).
    near_row: [usize; 3],
    far_row: [usize; 3],
    /// Bit `axis` set where the direction is negative (see [`octant_slots`]).
    pub octant: u32,
}

impl WideRay {
    #[inline(always)]
    pub fn new(origin: [f32; 3], inv_dir: [f32; 3]) -> WideRay {
        let negative = inv_dir.map(|d| d < 0.0);
        WideRay {
            origin,
            inv_dir,
            near_row: [0, 1, 2].map(|axis| axis + 3 * negative[axis] as usize),
            far_row: [0, 1, 2].map(|axis| axis + 3 * !negative[axis] as usize),
            octant: negative[0] as u32 | (negative[1] as u32) << 1 | (negative[2] as u32) << 2,
        }
    }

    /// Which children's boxes the ray passes through within [t_min, t_max]
    /// (bit `i` for child `i`), and where it enters each, in plain Rust.
    ///
    /// The same slab test as the parent's `SlabRay::entry`, per lane: the near
    /// plane on each axis is the one `min` would pick there, as the products
    /// keep the order of the planes. An unused slot's inverted box gives an
    /// entry of +∞ and an exit of -∞.
    #[inline(always)]
    pub fn enter_portable(&self, node: &WideNode, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]) {
        let mut entry = [t_min; WIDTH];
        let mut exit = [f32::INFINITY; WIDTH];
        for axis in 0..3 {
            let (origin, inv) = (self.origin[axis], self.inv_dir[axis]);
            let near = &node.planes[self.near_row[axis]];
            let far = &node.planes[self.far_row[axis]];
            for lane in 0..WIDTH {
                let (near, far) = (node.plane(axis, near[lane]), node.plane(axis, far[lane]));
                entry[lane] = max(entry[lane], (near - origin) * inv);
                exit[lane] = min(exit[lane], (far - origin) * inv);
            }
        }
        let mut mask = 0;
        for lane in 0..WIDTH {
            let inside = entry[lane] <= min(exit[lane] * super::SLAB_ROUNDING, t_max);
            mask |= (inside as u32) << lane;
        }
        (mask & node.used, entry)
    }

    /// [`WideRay::enter_portable`] in AVX2 instructions, operation for
    /// operation: `_mm256_max_ps(a, b)` is `if a > b { a } else { b }` and
    /// `_mm256_min_ps(a, b)` is `if a < b { a } else { b }`, lane by lane, and
    /// a byte widened to an integer and converted is exact, so both give the
    /// same bits.
    ///
    /// # Safety
    /// The CPU must have AVX2; the caller is compiled with it enabled, so that
    /// the instructions are inlined.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub unsafe fn enter_avx2(
        &self,
        node: &WideNode,
        t_min: f32,
        t_max: f32,
    ) -> (u32, [f32; WIDTH]) {
        use std::arch::x86_64::*;
        let mut entry = _mm256_set1_ps(t_min);
        let mut exit = _mm256_set1_ps(f32::INFINITY);
        for axis in 0..3 {
            let origin = _mm256_set1_ps(self.origin[axis]);
            let inv = _mm256_set1_ps(self.inv_dir[axis]);
            let low = _mm256_set1_ps(node.origin[axis]);
            let step = _mm256_set1_ps(node.step[axis]);
            let plane = |row: &[u8; WIDTH]| {
                let bytes = _mm_loadl_epi64(row.as_ptr() as *const __m128i);
                let q = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes));
                _mm256_add_ps(low, _mm256_mul_ps(q, step))
            };
            let near = plane(&node.planes[self.near_row[axis]]);
            let far = plane(&node.planes[self.far_row[axis]]);
            entry = _mm256_max_ps(entry, _mm256_mul_ps(_mm256_sub_ps(near, origin), inv));
            exit = _mm256_min_ps(exit, _mm256_mul_ps(_mm256_sub_ps(far, origin), inv));
        }
        let limit = _mm256_min_ps(
            _mm256_mul_ps(exit, _mm256_set1_ps(super::SLAB_ROUNDING)),
            _mm256_set1_ps(t_max),
        );
        let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(entry, limit)) as u32;
        let mut entries = [0.0f32; WIDTH];
        _mm256_storeu_ps(entries.as_mut_ptr(), entry);
        (mask & node.used, entries)
    }
}

/// How a node's eight boxes are tested: the traversal is compiled once for
/// each way.
pub trait BoxTest {
    fn enter(ray: &WideRay, node: &WideNode, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]);
}

/// [`WideRay::enter_portable`]: any CPU.
pub struct PlainLoop;

impl BoxTest for PlainLoop {
    #[inline(always)]
    fn enter(ray: &WideRay, node: &WideNode, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]) {
        ray.enter_portable(node, t_min, t_max)
    }
}

/// [`WideRay::enter_avx2`]: only inside code compiled for AVX2, on a CPU
/// that has it ([`wide_instructions`]).
#[cfg(target_arch = "x86_64")]
pub struct Avx2;

#[cfg(target_arch = "x86_64")]
impl BoxTest for Avx2 {
    #[inline(always)]
    fn enter(ray: &WideRay, node: &WideNode, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]) {
        // SAFETY: `Avx2` is used only behind `wide_instructions()`.
        unsafe { ray.enter_avx2(node, t_min, t_max) }
    }
}

/// Whether this CPU runs [`Avx2`] (the check is a cached flag). Tests can turn
/// it off on their thread with [`force_plain_loop`], to run the fallback.
#[inline(always)]
pub fn wide_instructions() -> bool {
    #[cfg(test)]
    if PLAIN_LOOP_ONLY.with(|only| only.get()) {
        return false;
    }
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(test)]
thread_local! {
    static PLAIN_LOOP_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Makes this thread's queries use [`PlainLoop`] (`true`) or whatever the CPU
/// has (`false`).
#[cfg(test)]
pub fn force_plain_loop(only: bool) {
    PLAIN_LOOP_ONLY.with(|flag| flag.set(only));
}

/// Asks the CPU to start loading a node that will be visited soon.
#[inline(always)]
pub fn prefetch(nodes: &[WideNode], child: u32) {
    #[cfg(target_arch = "x86_64")]
    if let Some(node) = nodes.get(child as usize) {
        let address = node as *const WideNode as *const i8;
        // SAFETY: a prefetch is a hint; it reads nothing the program sees,
        // and the address is inside `nodes`.
        unsafe {
            use std::arch::x86_64::*;
            _mm_prefetch::<_MM_HINT_T0>(address);
            _mm_prefetch::<_MM_HINT_T0>(address.add(64));
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (nodes, child);
}

impl WideNode {
    #[inline(always)]
    pub fn child(&self, slot: u32) -> u32 {
        self.children[slot as usize]
    }

    /// The used slots' boxes (as the box tests see them) and references.
    pub fn used_slots(&self) -> impl Iterator<Item = (Aabb, u32)> + '_ {
        (0..WIDTH)
            .filter(|&slot| self.used >> slot & 1 == 1)
            .map(|slot| {
                let corner = |row: usize| {
                    let q = |axis: usize| self.plane(axis, self.planes[row + axis][slot]);
                    Vec3::new(q(0), q(1), q(2))
                };
                let bounds = Aabb {
                    min: corner(0),
                    max: corner(3),
                };
                (bounds, self.children[slot])
            })
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    /// A number in [-10, 10) from the project's SplitMix64.
    fn next(rng: &mut crate::sampling::rng::SplitMix64) -> f32 {
        (rng.next() >> 40) as f32 / (1u64 << 24) as f32 * 20.0 - 10.0
    }

    /// Up to eight random boxes in a node, and the boxes.
    fn random_node(
        state: &mut crate::sampling::rng::SplitMix64,
        count: usize,
    ) -> (WideNode, Vec<Aabb>) {
        let boxes: Vec<Aabb> = (0..count)
            .map(|_| {
                let a = Vec3::new(next(state), next(state), next(state));
                let b = Vec3::new(next(state), next(state), next(state));
                Aabb::new(a, b)
            })
            .collect();
        let slots: Vec<(Aabb, u32)> = boxes
            .iter()
            .enumerate()
            .map(|(i, b)| (*b, i as u32))
            .collect();
        (WideNode::new(&slots), boxes)
    }

    #[test]
    fn the_octant_order_moves_slot_j_to_position_j_xor_octant() {
        for octant in 0..8u32 {
            for mask in 0..256u32 {
                let mut expected = 0;
                for slot in 0..8 {
                    expected |= (mask >> slot & 1) << (slot ^ octant);
                }
                assert_eq!(in_octant_order(mask, octant), expected);
            }
        }
    }

    #[test]
    fn children_at_the_corners_take_the_slots_that_meet_them_first() {
        // Child `c` at the corner whose coordinate on `axis` is negative
        // where bit `axis` of `c` is set. A ray of octant `o` (negative
        // along the axes of `o`'s bits) meets first the corner opposite to
        // its direction, `o ^ 7`, and that child must sit in slot `o`,
        // where `slot ^ o == 0`.
        let corner = |c: usize| {
            let sign = |axis: usize| if c >> axis & 1 == 1 { -1.0 } else { 1.0 };
            Vec3::new(sign(0), sign(1), sign(2))
        };
        let slots = octant_slots(Vec3::ZERO, (0..8).map(corner));
        for (child, &slot) in slots.iter().enumerate() {
            assert_eq!(slot, child ^ 7, "child {child}");
        }
        // Fewer children than slots: each gets its own slot, and the order
        // along the main diagonal is kept for a ray of octant 0.
        let mut state = crate::sampling::rng::SplitMix64::new(3);
        for count in 1..=WIDTH {
            let centres: Vec<Vec3> = (0..count)
                .map(|_| Vec3::new(next(&mut state), next(&mut state), next(&mut state)))
                .collect();
            let slots = octant_slots(Vec3::ZERO, centres.iter().copied());
            let mut seen = 0u32;
            for &slot in &slots[..count] {
                assert!(slot < WIDTH && seen >> slot & 1 == 0, "{slots:?}");
                seen |= 1 << slot;
            }
        }
        let line: Vec<Vec3> = (0..3).map(|i| Vec3::splat(i as f32 - 1.0)).collect();
        let slots = octant_slots(Vec3::ZERO, line.iter().copied());
        assert!(slots[0] < slots[1] && slots[1] < slots[2], "{slots:?}");
    }

    #[test]
    fn total_order_keys_order_as_total_cmp() {
        let values = [
            f32::NEG_INFINITY,
            f32::MIN,
            -1.5,
            -1.0,
            -f32::MIN_POSITIVE,
            -1e-45,
            -0.0,
            0.0,
            1e-45,
            f32::MIN_POSITIVE,
            1.0,
            1.5,
            f32::MAX,
            f32::INFINITY,
            f32::NAN,
            -f32::NAN,
        ];
        for &a in &values {
            for &b in &values {
                assert_eq!(
                    total_order_key(a).cmp(&total_order_key(b)),
                    a.total_cmp(&b),
                    "{a} against {b}"
                );
            }
        }
    }

    #[test]
    fn quantising_in_lanes_gives_the_planes_of_the_scalar_search() {
        // The lanes' answer (or their fallback) against the scalar search,
        // at every scale: steps far below the spacing of floats near the
        // origin (planes that repeat), huge steps whose top planes overflow.
        let mut state = crate::sampling::rng::SplitMix64::new(19);
        let mut unit = || (state.next() >> 40) as f32 / (1u64 << 24) as f32;
        for case in 0..20_000 {
            let origin = [0.0, 1.0, -3.5, 1e6, -1e6, 1e30, 3e37, 1e-30][case % 8];
            let extent = [1.0, 1e-3, 1e-9, 1e3, 1e30, 3e38, 1e-40, 0.37][case / 8 % 8];
            let high = (origin as f64 + extent).min(f32::MAX as f64) as f32;
            let step = quantisation_step(origin, high);
            if step == 0.0 {
                continue;
            }
            let used = (case as u32 * 37) % 255 + 1;
            let mut minima = [origin; WIDTH];
            let mut maxima = [origin; WIDTH];
            for slot in 0..WIDTH {
                let (a, b) = (unit(), unit());
                let (a, b) = (a.min(b), a.max(b));
                let at = |t: f32| {
                    let v = (origin as f64 + (high as f64 - origin as f64) * t as f64) as f32;
                    v.clamp(origin, high)
                };
                // Some values on the bounds themselves.
                minima[slot] = if slot % 3 == 0 { origin } else { at(a) };
                maxima[slot] = if slot % 4 == 1 { high } else { at(b) };
            }
            let below = quantised_below(&minima, used, origin, step);
            let above = quantised_above(&maxima, used, origin, step);
            for slot in 0..WIDTH {
                let (want_below, want_above) = if used >> slot & 1 == 1 {
                    (
                        step_below(minima[slot], origin, step),
                        step_above(maxima[slot], origin, step),
                    )
                } else {
                    (0, 0)
                };
                assert_eq!(below[slot], want_below, "case {case} slot {slot}");
                assert_eq!(above[slot], want_above, "case {case} slot {slot}");
            }
        }
    }

    #[test]
    fn quantised_boxes_hold_their_children_at_every_scale() {
        let mut state = crate::sampling::rng::SplitMix64::new(16);
        for case in 0..5_000 {
            let (_, mut boxes) = random_node(&mut state, case % WIDTH + 1);
            // Huge, tiny, far from the origin, flat.
            let scale = [1.0, 1e-30, 1e30, 3e37][case % 4];
            let shift = [0.0, 1e6, -3e4, 0.5][case / 4 % 4];
            for b in &mut boxes {
                b.min = b.min * scale + Vec3::splat(shift);
                b.max = b.max * scale + Vec3::splat(shift);
                if case % 7 == 0 {
                    b.max.z = b.min.z;
                }
            }
            let slots: Vec<(Aabb, u32)> = boxes.iter().map(|b| (*b, 0)).collect();
            let node = WideNode::new(&slots);
            let quantised: Vec<Aabb> = node.used_slots().map(|(b, _)| b).collect();
            assert_eq!(quantised.len(), boxes.len());
            for (q, b) in quantised.iter().zip(&boxes) {
                for axis in 0..3 {
                    assert!(
                        q.min[axis] <= b.min[axis] && q.max[axis] >= b.max[axis],
                        "case {case}"
                    );
                }
                // Outwards by at most one step and a rounding on each side:
                // the box grows by at most 1/127 of the node's extent.
                let node_box = boxes.iter().fold(Aabb::EMPTY, |u, b| u.union(*b));
                for axis in 0..3 {
                    let extent = node_box.max[axis] as f64 - node_box.min[axis] as f64;
                    if extent > f32::MAX as f64 / 2.0 {
                        // Steps so large that `q × step` overflows for the
                        // top bytes: those planes are +∞, so boxes are loose
                        // (but whole) on such axes.
                        continue;
                    }
                    let slack = extent / 127.0
                        + node_box.max[axis].abs().max(node_box.min[axis].abs()) as f64 * 1e-6;
                    assert!(
                        b.min[axis] as f64 - q.min[axis] as f64 <= slack,
                        "case {case}"
                    );
                    // Near f32::MAX the top planes may round up to +∞.
                    let overflowed = q.max[axis] == f32::INFINITY
                        && b.max[axis] as f64 + slack > f32::MAX as f64;
                    assert!(
                        q.max[axis] as f64 - b.max[axis] as f64 <= slack || overflowed,
                        "case {case}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_instructions_and_the_plain_loop_agree_bit_for_bit() {
        let mut state = crate::sampling::rng::SplitMix64::new(5);
        for case in 0..20_000 {
            // Up to eight boxes; some slots left empty.
            let (node, _) = random_node(&mut state, case % WIDTH + 1);
            let mut dir = [next(&mut state), next(&mut state), next(&mut state)];
            // Zero components (and negative zeros), as axis-aligned rays have.
            for (axis, d) in dir.iter_mut().enumerate() {
                match (case >> (2 * axis)) % 5 {
                    0 => *d = 0.0,
                    1 => *d = -0.0,
                    _ => {}
                }
            }
            let origin = [next(&mut state), next(&mut state), next(&mut state)];
            let ray = WideRay::new(origin, dir.map(super::super::safe_inverse));
            let t_min = if case % 3 == 0 {
                0.0
            } else {
                next(&mut state).abs()
            };
            let t_max = if case % 2 == 0 {
                f32::INFINITY
            } else {
                next(&mut state).abs()
            };
            let (mask, entry) = ray.enter_portable(&node, t_min, t_max);
            #[cfg(target_arch = "x86_64")]
            if wide_instructions() {
                // SAFETY: the CPU has AVX2.
                let (fast_mask, fast_entry) = unsafe { enter_with_avx2(&ray, &node, t_min, t_max) };
                assert_eq!(mask, fast_mask, "case {case}");
                for slot in 0..WIDTH {
                    if mask >> slot & 1 == 1 {
                        assert_eq!(entry[slot].to_bits(), fast_entry[slot].to_bits());
                    }
                }
            }
            // And against the slab test of one (quantised) box at a time.
            let mut expected = 0;
            for (slot, (b, _)) in node.used_slots().enumerate() {
                expected |= (slab_entry(&b, origin, dir, t_min, t_max).is_some() as u32) << slot;
            }
            assert_eq!(mask, expected, "case {case}");
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn enter_with_avx2(
        ray: &WideRay,
        node: &WideNode,
        t_min: f32,
        t_max: f32,
    ) -> (u32, [f32; WIDTH]) {
        ray.enter_avx2(node, t_min, t_max)
    }

    /// The textbook slab test (min and max of the two planes' distances).
    fn slab_entry(
        b: &Aabb,
        origin: [f32; 3],
        dir: [f32; 3],
        t_min: f32,
        t_max: f32,
    ) -> Option<f32> {
        let mut near = t_min;
        let mut far = f32::INFINITY;
        for axis in 0..3 {
            let inv = super::super::safe_inverse(dir[axis]);
            let t0 = (b.min[axis] - origin[axis]) * inv;
            let t1 = (b.max[axis] - origin[axis]) * inv;
            near = near.max(t0.min(t1));
            far = far.min(t0.max(t1));
        }
        (near <= (far * super::super::SLAB_ROUNDING).min(t_max)).then_some(near)
    }
}
