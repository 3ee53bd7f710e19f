//! A bounding volume hierarchy: binned SAH build and the flattened node array.
//!
//! Build: top-down; at each node the primitives' centroids are sorted into
//! [`BIN_COUNT`] bins along each axis and the split between bins with the lowest
//! surface area heuristic cost is taken (Wald, "On fast Construction of SAH-based
//! Bounding Volume Hierarchies", 2007). A node with at most [`MAX_LEAF_SIZE`]
//! primitives becomes a leaf when splitting would not be cheaper, or always
//! for a mesh's triangles ([`Leaves::Packets`], without binning it). Where the SAH
//! cannot split (all centroids equal) or the tree is already [`SAH_DEPTH_LIMIT`]
//! deep, the primitives are halved at their median, so no tree is deeper than
//! [`MAX_DEPTH`] whatever the input, and traversal can use a fixed-size stack.
//!
//! The binary tree is not stored: [`build_wide`] makes the 8-wide tree of
//! [`super::wide`] straight from the splits (see there), so the build holds
//! the primitives' records and the wide nodes, nothing else.
//!
//! Parallel: the two children of a node of at least [`PARALLEL_PRIMITIVES`]
//! primitives are split at once (`rayon::join`), and the subtrees of such a
//! wide node's children are built at once, each into an array of its own
//! that is then appended in slot order with its indices moved; so the tree is
//! the one a single thread builds, node for node, whatever the number of
//! threads.

use super::wide::{self, WideNode, WIDTH};
use crate::math::{Aabb, Vec3, F4};

/// Most primitives in a leaf.
pub const MAX_LEAF_SIZE: usize = 4;
/// Deepest a tree can be: [`SAH_DEPTH_LIMIT`] levels of SAH splits, then at most
/// 32 median halvings of a `u32` count of primitives.
pub const MAX_DEPTH: usize = SAH_DEPTH_LIMIT + 33;

const BIN_COUNT: usize = 16;
const SAH_DEPTH_LIMIT: usize = 30;
/// Cost of visiting a node relative to testing one primitive.
const TRAVERSAL_COST: f32 = 2.0;
/// Nodes with at least this many primitives build their children in
/// parallel: below it, a subtree takes less time than handing it over.
const PARALLEL_PRIMITIVES: usize = 8192;
/// How a tree's leaves are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Leaves {
    /// A node of at most [`MAX_LEAF_SIZE`] primitives becomes a leaf where
    /// the SAH finds no cheaper split: for a scene's shapes, each tested on
    /// its own, so that four in a leaf cost four tests.
    BySah,
    /// Every node of at most [`MAX_LEAF_SIZE`] primitives becomes a leaf,
    /// without binning it, and each leaf lies within one aligned group of
    /// [`PACKET`] positions of the leaf order, groups filled best fit and
    /// gaps ([`GAP`]) left where no leaf fits (`wide::pad_leaves`): for
    /// a mesh's triangles, four to a packet
    /// tested at once, so that a leaf of up to four costs one packet's
    /// load and test, as a leaf of one does (BENCHMARKS.md, "Round 7").
    Packets,
}

/// The positions a packet of [`Leaves::Packets`] holds.
pub const PACKET: usize = 4;
const _: () = assert!(MAX_LEAF_SIZE <= PACKET);

/// A position of a [`Leaves::Packets`] order that no primitive takes.
pub const GAP: u32 = u32::MAX;

/// What a build follows: its leaf rule, and how deep SAH splits go (median
/// splits below).
#[derive(Clone, Copy)]
struct Rules {
    leaves: Leaves,
    sah_depth_limit: usize,
}

impl Rules {
    #[cfg(test)]
    fn sah(sah_depth_limit: usize) -> Rules {
        Rules {
            leaves: Leaves::BySah,
            sah_depth_limit,
        }
    }
}

/// Nodes with at least this many primitives bin them into two sets of bins
/// (see [`best_sah_split`]); below it, merging the sets costs more.
const TWO_BIN_SETS: usize = 256;

/// A primitive's box with its number in the fourth lane of the minimum, in
/// 32 bytes aligned to 16: two SSE registers in the build's inner loops. The
/// number is kept as the bits of an f32, offset by [`INDEX_BITS_OFFSET`] so
/// that the lane (which unions and halvings touch, and nothing reads as a
/// number) never holds a subnormal, slow on some CPUs.
#[derive(Clone, Copy)]
#[repr(C, align(16))]
struct BuildPrimitive {
    bounds: Box4,
}

impl BuildPrimitive {
    #[inline(always)]
    fn new(index: u32, b: Aabb) -> BuildPrimitive {
        BuildPrimitive {
            bounds: Box4 {
                min: F4([
                    b.min.x,
                    b.min.y,
                    b.min.z,
                    f32::from_bits(index + INDEX_BITS_OFFSET),
                ]),
                max: F4([b.max.x, b.max.y, b.max.z, 0.0]),
            },
        }
    }

    #[inline(always)]
    fn index(&self) -> u32 {
        self.bounds.min.0[3].to_bits() - INDEX_BITS_OFFSET
    }

    /// The box (its fourth lane carries no meaning).
    #[inline(always)]
    fn box4(&self) -> Box4 {
        self.bounds
    }

    /// The centroid in the first three lanes (the fourth carries no meaning).
    #[inline(always)]
    fn centroid(&self) -> F4 {
        // Halves first: no overflow for bounds near f32::MAX.
        let half = F4::splat(0.5);
        self.bounds.min * half + self.bounds.max * half
    }
}

/// 2^-125 and up: a number below 2^29 plus this, as f32 bits, is a normal
/// float, and so is its half.
const INDEX_BITS_OFFSET: u32 = 1 << 24;

/// Builds the 8-wide tree over primitives `0..count` with bounds
/// `bounds_of(i)` (finite and non-empty); returns its nodes (the root first,
/// none for no primitives) and the leaf order: `order[k]` is the primitive
/// that goes `k`-th ([`GAP`] where none does, for [`Leaves::Packets`]).
///
/// The binary SAH tree is never stored: a wide node takes the two children
/// of its binary node and opens the interior child of largest area (the
/// first of equals) until it has [`WIDTH`], as [`super::wide`] describes,
/// each binary split chosen when its node first becomes a child. A split
/// depends only on the primitives of its node, so this is the tree the
/// binary build and its collapse make, node for node, in their layout.
pub fn build_wide(
    count: usize,
    leaves: Leaves,
    bounds_of: impl Fn(usize) -> Aabb + Sync,
) -> (Vec<WideNode>, Vec<u32>) {
    use rayon::prelude::*;
    let mut prims: Vec<BuildPrimitive> = (0..count)
        .into_par_iter()
        .map(|i| BuildPrimitive::new(i as u32, bounds_of(i)))
        .collect();
    let rules = Rules {
        leaves,
        sah_depth_limit: SAH_DEPTH_LIMIT,
    };
    let mut nodes = build_wide_primitives(&mut prims, rules);
    wide::advise_huge_pages(&nodes);
    let order: Vec<u32> = prims.iter().map(|p| p.index()).collect();
    drop(prims);
    if leaves == Leaves::BySah {
        return (nodes, order);
    }
    let mut padded = wide::pad_leaves(&mut nodes, count, PACKET);
    for k in padded.iter_mut().filter(|k| **k != GAP) {
        *k = order[*k as usize];
    }
    (nodes, padded)
}

/// [`build_wide`] by `rules`, before any gaps are made; `prims` end in leaf
/// order.
fn build_wide_primitives(prims: &mut [BuildPrimitive], rules: Rules) -> Vec<WideNode> {
    if prims.is_empty() {
        return Vec::new();
    }
    let extent = extent_of(prims);
    let Some(split) = split_node(prims, &extent, 0, rules) else {
        let leaf = wide::leaf_reference(0..prims.len());
        return vec![WideNode::new(&[(extent.bounds.aabb(), leaf)])];
    };
    let mut nodes = Vec::with_capacity(wide_capacity(prims.len()));
    if prims.len() < PARALLEL_PRIMITIVES {
        wide_node(prims, 0, split, 0, rules, &mut nodes);
        trim(&mut nodes);
        return nodes;
    }
    // The root's children one after the other, each subtree built in
    // parallel as runs and copied here before the next: memory freed by one
    // child's runs serves the next one's, so the build holds the nodes once
    // and a child's subtree twice (a whole second copy at 10M triangles).
    let (children, count) = wide_children(prims, split, 0, rules);
    let children = &children[..count];
    let mut slots = leaf_slots(children, 0);
    nodes.push(WideNode::PLACEHOLDER);
    for (slot, child) in slots.iter_mut().zip(children) {
        let Some(split) = child.split else { continue };
        let part = &mut prims[child.start..child.start + child.len];
        let start = nodes.len() as u32;
        slot.1 = start;
        if part.len() < PARALLEL_PRIMITIVES {
            wide_node(part, child.start, split, child.depth, rules, &mut nodes);
            continue;
        }
        for run in wide_runs(part, child.start, split, child.depth, rules) {
            nodes.extend(run.nodes.into_iter().map(|mut node| {
                node.shift_interior_children(start + run.shift);
                node
            }));
        }
    }
    nodes[0] = WideNode::by_octant(&slots[..count]);
    trim(&mut nodes);
    nodes
}

/// Gives back the unused end of the nodes' room where it is small. A large
/// one is kept: shrinking an array of 64-byte aligned nodes copies it (the
/// system allocator cannot resize an over-aligned block in place), which
/// made the end of the build the peak of a large mesh's memory, the nodes
/// held twice; and the room past the last node was never written, so it
/// holds address space, not memory.
fn trim(nodes: &mut Vec<WideNode>) {
    const KEPT_ROOM: usize = 1 << 20;
    if (nodes.capacity() - nodes.len()) * std::mem::size_of::<WideNode>() < KEPT_ROOM {
        nodes.shrink_to_fit();
    }
}

/// Room for the wide nodes over `count` primitives: about one node for
/// every six to eight (leaves of two to four, eight a node).
fn wide_capacity(count: usize) -> usize {
    count / 5 + 1
}

/// Consecutive nodes of a tree built in parts: their references to interior
/// nodes count from where the run is placed less `shift`.
struct Run {
    nodes: Vec<WideNode>,
    shift: u32,
}

/// The subtree of [`wide_node`] for a node of at least
/// [`PARALLEL_PRIMITIVES`] primitives, as runs to be joined in order (in the
/// depth-first layout one thread makes, the node first), with references
/// counted from the start of the first: the children's subtrees are built at
/// once, each smaller one into an array of its own, and nothing is copied
/// until the whole tree is done.
fn wide_runs(
    prims: &mut [BuildPrimitive],
    first: usize,
    split: Split,
    depth: usize,
    rules: Rules,
) -> Vec<Run> {
    use rayon::prelude::*;
    let (children, count) = wide_children(prims, split, depth, rules);
    let children = &children[..count];
    let mut parts = Vec::with_capacity(count);
    let mut rest = prims;
    for child in children {
        let (part, tail) = std::mem::take(&mut rest).split_at_mut(child.len);
        rest = tail;
        parts.push((part, child));
    }
    let subtrees: Vec<Vec<Run>> = parts
        .into_par_iter()
        .map(|(part, child)| {
            let start = first + child.start;
            match child.split {
                None => Vec::new(),
                Some(split) if part.len() >= PARALLEL_PRIMITIVES => {
                    wide_runs(part, start, split, child.depth, rules)
                }
                Some(split) => {
                    let mut nodes = Vec::with_capacity(wide_capacity(part.len()));
                    wide_node(part, start, split, child.depth, rules, &mut nodes);
                    vec![Run { nodes, shift: 0 }]
                }
            }
        })
        .collect();
    let mut slots = leaf_slots(children, first);
    let mut runs = vec![Run {
        nodes: Vec::new(),
        shift: 0,
    }];
    let mut placed = 1;
    for (slot, subtree) in slots.iter_mut().zip(subtrees) {
        if subtree.is_empty() {
            continue;
        }
        let start = placed;
        slot.1 = start;
        for mut run in subtree {
            run.shift += start;
            placed += run.nodes.len() as u32;
            runs.push(run);
        }
    }
    runs[0].nodes.push(WideNode::by_octant(&slots[..count]));
    runs
}

/// A child of a wide node while the node is assembled: a run of the node's
/// primitives, with their extent, their depth in the binary tree and the
/// split chosen for them (`None`: a leaf).
#[derive(Clone, Copy)]
struct Child {
    start: usize,
    len: usize,
    extent: Extent,
    depth: usize,
    split: Option<Split>,
}

impl Child {
    const NONE: Child = Child {
        start: 0,
        len: 0,
        extent: Extent::EMPTY,
        depth: 0,
        split: None,
    };
}

/// Appends the wide node for the binary node over `prims` (the `first`
/// primitive on, at `depth`, divided by `split`) and its subtree to `nodes`;
/// returns its position.
fn wide_node(
    prims: &mut [BuildPrimitive],
    first: usize,
    split: Split,
    depth: usize,
    rules: Rules,
    nodes: &mut Vec<WideNode>,
) -> u32 {
    let (children, count) = wide_children(prims, split, depth, rules);
    let position = nodes.len();
    nodes.push(WideNode::PLACEHOLDER);
    let children = &children[..count];
    let mut slots = leaf_slots(children, first);
    for (slot, child) in slots.iter_mut().zip(children) {
        if let Some(split) = child.split {
            let part = &mut prims[child.start..child.start + child.len];
            let start = first + child.start;
            slot.1 = wide_node(part, start, split, child.depth, rules, nodes);
        }
    }
    nodes[position] = WideNode::by_octant(&slots[..count]);
    position as u32
}

/// The children of the wide node for the binary node over `prims` (at
/// `depth`, divided by `split`): its two, then the interior child of largest
/// area (the first of equals) opened up, until there are [`WIDTH`] or no
/// interior child is left; with how many there are.
fn wide_children(
    prims: &mut [BuildPrimitive],
    split: Split,
    depth: usize,
    rules: Rules,
) -> ([Child; WIDTH], usize) {
    let mut children = [Child::NONE; WIDTH];
    let whole = Child {
        start: 0,
        len: prims.len(),
        extent: Extent::EMPTY,
        depth,
        split: Some(split),
    };
    children[..2].copy_from_slice(&open(prims, &whole, rules));
    let mut count = 2;
    while count < WIDTH {
        let mut widest = None;
        let mut widest_area = f32::NEG_INFINITY;
        for (slot, child) in children[..count].iter().enumerate() {
            let area = child.extent.bounds.aabb().surface_area();
            if child.split.is_some() && area > widest_area {
                widest = Some(slot);
                widest_area = area;
            }
        }
        let Some(slot) = widest else { break };
        let halves = open(prims, &children[slot], rules);
        children.copy_within(slot + 1..count, slot + 2);
        children[slot..slot + 2].copy_from_slice(&halves);
        count += 1;
    }
    (children, count)
}

/// The children's boxes, with the references of those that are leaves
/// (those of interior ones are filled in once built).
fn leaf_slots(children: &[Child], first: usize) -> [(Aabb, u32); WIDTH] {
    let mut slots = [(Aabb::EMPTY, 0u32); WIDTH];
    for (slot, child) in slots.iter_mut().zip(children) {
        slot.0 = child.extent.bounds.aabb();
        if child.split.is_none() {
            let start = first + child.start;
            slot.1 = wide::leaf_reference(start..start + child.len);
        }
    }
    slots
}

/// The two children of an interior `child` (by its split), each with its
/// own split chosen: at once for a node of [`PARALLEL_PRIMITIVES`] or more.
fn open(prims: &mut [BuildPrimitive], child: &Child, rules: Rules) -> [Child; 2] {
    let split = child.split.expect("an interior child");
    let depth = child.depth + 1;
    let run = &mut prims[child.start..child.start + child.len];
    let (first, second) = run.split_at_mut(split.mid);
    let split_of =
        |part: &mut [BuildPrimitive], extent: &Extent| split_node(part, extent, depth, rules);
    let (first_split, second_split) = if child.len >= PARALLEL_PRIMITIVES {
        rayon::join(
            || split_of(first, &split.first),
            || split_of(second, &split.second),
        )
    } else {
        (
            split_of(first, &split.first),
            split_of(second, &split.second),
        )
    };
    [
        Child {
            start: child.start,
            len: split.mid,
            extent: split.first,
            depth,
            split: first_split,
        },
        Child {
            start: child.start + split.mid,
            len: child.len - split.mid,
            extent: split.second,
            depth,
            split: second_split,
        },
    ]
}

/// Each lane of `position` (in bins from the first) clamped to `0..=last`,
/// NaN to 0, and truncated: the same bin numbers as a saturating `as i32`
/// then a clamp, in a few SSE instructions.
#[inline(always)]
fn bin_numbers(position: F4, last: F4) -> [u32; 4] {
    position
        .max(F4::splat(0.0))
        .min(last)
        .truncate()
        .map(|bin| bin as u32)
}

/// A box as two sets of lanes (the fourth lane unused), for the build's
/// inner loops: a union is two SSE instructions.
#[derive(Clone, Copy)]
#[repr(C)]
struct Box4 {
    min: F4,
    max: F4,
}

impl Box4 {
    const EMPTY: Box4 = Box4 {
        min: F4([f32::INFINITY; 4]),
        max: F4([f32::NEG_INFINITY; 4]),
    };

    #[inline(always)]
    fn union(self, o: Box4) -> Box4 {
        Box4 {
            min: o.min.min(self.min),
            max: o.max.max(self.max),
        }
    }

    #[inline(always)]
    fn grow(self, p: F4) -> Box4 {
        self.union(Box4 { min: p, max: p })
    }

    /// As [`Aabb::surface_area`].
    #[inline(always)]
    fn surface_area(&self) -> f32 {
        let (min, max) = (self.min.0, self.max.0);
        if (0..3).any(|i| min[i] > max[i]) {
            return 0.0;
        }
        let d: [f32; 3] = std::array::from_fn(|i| max[i] - min[i]);
        2.0 * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0])
    }

    fn aabb(&self) -> Aabb {
        let (a, b) = (self.min.0, self.max.0);
        Aabb {
            min: Vec3::new(a[0], a[1], a[2]),
            max: Vec3::new(b[0], b[1], b[2]),
        }
    }
}

/// The box around some primitives and the box around their centroids.
#[derive(Clone, Copy)]
struct Extent {
    bounds: Box4,
    centroids: Box4,
}

impl Extent {
    const EMPTY: Extent = Extent {
        bounds: Box4::EMPTY,
        centroids: Box4::EMPTY,
    };

    #[inline(always)]
    fn add(&mut self, bounds: Box4, centroid: F4) {
        self.bounds = self.bounds.union(bounds);
        self.centroids = self.centroids.grow(centroid);
    }
}

fn extent_of(prims: &[BuildPrimitive]) -> Extent {
    let mut extent = Extent::EMPTY;
    for p in prims {
        extent.add(p.box4(), p.centroid());
    }
    extent
}

/// How a node's primitives divide: the first `mid` (in their new order) go
/// to the first child.
#[derive(Clone, Copy)]
struct Split {
    /// The axis of the split (the binary tree keeps it).
    #[cfg_attr(not(test), allow(dead_code))]
    axis: usize,
    mid: usize,
    first: Extent,
    second: Extent,
}

/// Chooses how to divide the primitives of a node (whose extent is `extent`)
/// and moves them so: the extents of the children are gathered by the pass
/// that partitions them, so a level of the tree takes two passes over the
/// primitives, one to bin them on all three axes and one to partition them.
/// `None`: the node is a leaf.
fn split_node(
    prims: &mut [BuildPrimitive],
    extent: &Extent,
    depth: usize,
    rules: Rules,
) -> Option<Split> {
    if prims.len() == 1 || (rules.leaves == Leaves::Packets && prims.len() <= MAX_LEAF_SIZE) {
        return None;
    }
    let bounds = extent.bounds.aabb();
    let sah = if depth < rules.sah_depth_limit {
        best_sah_split(prims, &extent.centroids.aabb())
    } else {
        None
    };
    let leaf_cost = prims.len() as f32 * bounds.surface_area();
    match sah {
        Some(split)
            if prims.len() > MAX_LEAF_SIZE
                || TRAVERSAL_COST * bounds.surface_area() + split.cost < leaf_cost =>
        {
            let (mid, first, second) = partition(prims, &split);
            Some(Split {
                axis: split.axis,
                mid,
                first,
                second,
            })
        }
        _ if prims.len() <= MAX_LEAF_SIZE => None,
        _ => {
            let (axis, mid) = median_split(prims, &extent.centroids.aabb());
            Some(Split {
                axis,
                mid,
                first: extent_of(&prims[..mid]),
                second: extent_of(&prims[mid..]),
            })
        }
    }
}

struct SahSplit {
    axis: usize,
    /// Bins `0..=last_left_bin` go to the first child.
    last_left_bin: u32,
    binning: Binning,
    /// Σ area × count over both children (the SAH without the constant factors).
    cost: f32,
}

/// Where centroids fall among a node's bins, on the three axes at once.
#[derive(Clone, Copy)]
struct Binning {
    /// The centroids' lowest corner.
    origin: F4,
    /// Bins per unit of length, on each axis.
    scale: F4,
    /// The last bin's number, in every lane.
    last: F4,
}

impl Binning {
    /// The bin of `centroid` on each axis (lanes 0 to 2): the bin count times
    /// the centroid's fraction of the way across, truncated, kept within the
    /// bins (NaN, where all centroids share the coordinate, to the first).
    #[inline(always)]
    fn bins(&self, centroid: F4) -> [u32; 4] {
        bin_numbers((centroid - self.origin) * self.scale, self.last)
    }
}

/// The cheapest split between bins over all three axes; `None` if no axis has
/// centroids spread over more than one bin. The three axes are binned in one
/// pass over the primitives, into up to [`BIN_COUNT`] bins.
fn best_sah_split(prims: &[BuildPrimitive], centroid_bounds: &Aabb) -> Option<SahSplit> {
    // Fewer bins for few primitives: most nodes are small, and their bins'
    // sweeps would cost more than the binning.
    let bin_count = prims.len().clamp(2, BIN_COUNT);
    let mut origin = [0.0f32; 4];
    let mut scale = [0.0f32; 4];
    let mut usable = [false; 3];
    for axis in 0..3 {
        origin[axis] = centroid_bounds.min[axis];
        let extent = centroid_bounds.max[axis] - origin[axis];
        scale[axis] = bin_count as f32 / extent;
        usable[axis] = extent > 0.0 && scale[axis].is_finite();
    }
    if !usable.iter().any(|&u| u) {
        return None;
    }
    let binning = Binning {
        origin: F4(origin),
        scale: F4(scale),
        last: F4::splat((bin_count - 1) as f32),
    };
    // Bin numbers are below BIN_COUNT, a power of two: the mask only lets
    // the compiler drop the bounds checks.
    const MASK: u32 = BIN_COUNT as u32 - 1;
    const _: () = assert!(BIN_COUNT.is_power_of_two());
    let mut counts = [[0u32; BIN_COUNT]; 3];
    let mut boxes = [[Box4::EMPTY; BIN_COUNT]; 3];
    let add = |counts: &mut [[u32; BIN_COUNT]; 3],
               boxes: &mut [[Box4; BIN_COUNT]; 3],
               p: &BuildPrimitive| {
        let (bounds, bins) = (p.box4(), binning.bins(p.centroid()));
        for axis in 0..3 {
            let bin = (bins[axis] & MASK) as usize;
            counts[axis][bin] += 1;
            boxes[axis][bin] = boxes[axis][bin].union(bounds);
        }
    };
    if prims.len() < TWO_BIN_SETS {
        for p in prims {
            add(&mut counts, &mut boxes, p);
        }
    } else {
        // Neighbours in the array tend to fall in the same bin, and each
        // would wait for the previous one's union to be stored: two sets of
        // bins, for the even and the odd primitives, halve that chain.
        let mut other_counts = [[0u32; BIN_COUNT]; 3];
        let mut other_boxes = [[Box4::EMPTY; BIN_COUNT]; 3];
        let mut pairs = prims.chunks_exact(2);
        for pair in &mut pairs {
            add(&mut counts, &mut boxes, &pair[0]);
            add(&mut other_counts, &mut other_boxes, &pair[1]);
        }
        for p in pairs.remainder() {
            add(&mut counts, &mut boxes, p);
        }
        for axis in 0..3 {
            for bin in 0..bin_count {
                counts[axis][bin] += other_counts[axis][bin];
                boxes[axis][bin] = boxes[axis][bin].union(other_boxes[axis][bin]);
            }
        }
    }
    // The cost of every split, the three axes swept side by side (three
    // independent chains of unions): from the right for the cost of each
    // right-hand side, then from the left.
    let mut costs = [[f32::INFINITY; BIN_COUNT]; 3];
    let mut right_boxes = [Box4::EMPTY; 3];
    let mut right_counts = [0u32; 3];
    for i in (1..bin_count).rev() {
        for axis in 0..3 {
            right_boxes[axis] = right_boxes[axis].union(boxes[axis][i]);
            right_counts[axis] += counts[axis][i];
            costs[axis][i - 1] = if right_counts[axis] == 0 {
                f32::INFINITY
            } else {
                right_boxes[axis].surface_area() * right_counts[axis] as f32
            };
        }
    }
    let mut left_boxes = [Box4::EMPTY; 3];
    let mut left_counts = [0u32; 3];
    for i in 0..bin_count - 1 {
        for axis in 0..3 {
            left_boxes[axis] = left_boxes[axis].union(boxes[axis][i]);
            left_counts[axis] += counts[axis][i];
            costs[axis][i] = if left_counts[axis] == 0 {
                f32::INFINITY
            } else {
                left_boxes[axis].surface_area() * left_counts[axis] as f32 + costs[axis][i]
            };
        }
    }
    let mut best: Option<SahSplit> = None;
    for axis in (0..3).filter(|&axis| usable[axis]) {
        for (i, &cost) in costs[axis][..bin_count - 1].iter().enumerate() {
            if cost < best.as_ref().map_or(f32::INFINITY, |b| b.cost) {
                best = Some(SahSplit {
                    axis,
                    last_left_bin: i as u32,
                    binning,
                    cost,
                });
            }
        }
    }
    best
}

/// Halves the primitives at the median centroid along the widest axis (by position
/// in the list if all centroids coincide). Always makes two non-empty halves.
fn median_split(prims: &mut [BuildPrimitive], centroid_bounds: &Aabb) -> (usize, usize) {
    let axis = centroid_bounds.diagonal().max_axis();
    let mid = prims.len() / 2;
    prims.select_nth_unstable_by(mid, |a, b| {
        a.centroid().0[axis].total_cmp(&b.centroid().0[axis])
    });
    (axis, mid)
}

/// Moves the primitives whose centroids fall in the first child's bins of
/// `split` to the front; returns how many there are and the extents of both
/// sides.
///
/// A primitive goes first where its position in bins along the split's axis
/// is below `last_left_bin + 1` (or NaN): the very primitives whose bin, as
/// [`Binning::bins`] clamps and truncates it, is at most `last_left_bin`,
/// found with one scalar product and comparison instead of the three lanes
/// of bins read back from memory.
fn partition(prims: &mut [BuildPrimitive], split: &SahSplit) -> (usize, Extent, Extent) {
    let axis = split.axis;
    let origin = split.binning.origin.0[axis];
    let scale = split.binning.scale.0[axis];
    let first_right = (split.last_left_bin + 1) as f32;
    let goes_right = |c: F4| (c.0[axis] - origin) * scale >= first_right;
    let (mut left, mut right) = (Extent::EMPTY, Extent::EMPTY);
    let mut mid = 0;
    for i in 0..prims.len() {
        let p = prims[i];
        let (bounds, centroid) = (p.box4(), p.centroid());
        if !goes_right(centroid) {
            left.add(bounds, centroid);
            prims.swap(i, mid);
            mid += 1;
        } else {
            right.add(bounds, centroid);
        }
    }
    (mid, left, right)
}

/// The binary tree itself, which the wide build makes without storing it:
/// kept for the tests, which collapse it and compare.
#[cfg(test)]
pub mod binary {
    use super::*;

    /// 32 bytes: two nodes to a cache line.
    #[derive(Clone, Copy, Debug, PartialEq)]
    #[repr(C)]
    pub struct BvhNode {
        /// The node's box, as plain floats: an [`Aabb`] of 16-byte vectors would
        /// make the node 48 bytes.
        min: [f32; 3],
        max: [f32; 3],
        /// Leaf: index of the first primitive in the tree's primitive order.
        /// Interior: index of the second child.
        pub offset: u32,
        /// Number of primitives in a leaf; 0 marks an interior node.
        pub count: u16,
        /// Interior: the split axis (0, 1, 2).
        pub axis: u16,
    }

    const _: () = assert!(std::mem::size_of::<BvhNode>() == 32);

    impl BvhNode {
        fn new(bounds: Aabb, offset: u32, count: u16, axis: u16) -> BvhNode {
            let (min, max) = (bounds.min, bounds.max);
            BvhNode {
                min: [min.x, min.y, min.z],
                max: [max.x, max.y, max.z],
                offset,
                count,
                axis,
            }
        }

        /// A leaf's primitives, as positions in the tree's leaf order.
        #[inline(always)]
        pub fn primitives(&self) -> std::ops::Range<usize> {
            let start = self.offset as usize;
            start..start + self.count as usize
        }

        #[inline(always)]
        pub fn bounds(&self) -> Aabb {
            let (a, b) = (self.min, self.max);
            Aabb {
                min: Vec3::new(a[0], a[1], a[2]),
                max: Vec3::new(b[0], b[1], b[2]),
            }
        }
    }

    pub struct Bvh {
        pub nodes: Vec<BvhNode>,
        /// `order[k]` is the index (in the caller's list) of the k-th primitive in leaf order.
        pub order: Vec<u32>,
    }

    /// Builds a tree over `(index, bounds)` pairs; bounds must be finite and non-empty.
    pub fn build(items: &[(u32, Aabb)]) -> Bvh {
        build_limited(items, SAH_DEPTH_LIMIT)
    }

    /// [`build`] with SAH splits only down to `sah_depth_limit`, median splits below.
    pub fn build_limited(items: &[(u32, Aabb)], sah_depth_limit: usize) -> Bvh {
        build_by(items, Rules::sah(sah_depth_limit))
    }

    /// [`build`] by `rules`.
    pub(super) fn build_by(items: &[(u32, Aabb)], rules: Rules) -> Bvh {
        let mut prims: Vec<BuildPrimitive> = items
            .iter()
            .map(|&(index, b)| BuildPrimitive::new(index, b))
            .collect();
        let mut nodes = Vec::new();
        if !prims.is_empty() {
            let extent = extent_of(&prims);
            build_node(&mut prims, extent, 0, 0, rules, &mut nodes);
        }
        Bvh {
            nodes,
            order: prims.iter().map(|p| p.index()).collect(),
        }
    }

    /// Builds the subtree over `prims` (whose extent is `extent`) at the end
    /// of `nodes`, on one thread; depth-first, the first child after its
    /// parent.
    fn build_node(
        prims: &mut [BuildPrimitive],
        extent: Extent,
        first: usize,
        depth: usize,
        rules: Rules,
        nodes: &mut Vec<BvhNode>,
    ) {
        let node_index = nodes.len();
        let bounds = extent.bounds.aabb();
        nodes.push(BvhNode::new(bounds, first as u32, prims.len() as u16, 0));
        let Some(split) = split_node(prims, &extent, depth, rules) else {
            return;
        };
        let (first_prims, second_prims) = prims.split_at_mut(split.mid);
        build_node(first_prims, split.first, first, depth + 1, rules, nodes);
        let second_child = nodes.len();
        let second_first = first + split.mid;
        build_node(
            second_prims,
            split.second,
            second_first,
            depth + 1,
            rules,
            nodes,
        );
        nodes[node_index] = BvhNode::new(bounds, second_child as u32, 0, split.axis as u16);
    }
}

#[cfg(test)]
mod tests {
    use super::binary::{build, build_by, build_limited, BvhNode};
    use super::*;

    fn unit_box_at(x: f32, y: f32, z: f32) -> Aabb {
        Aabb::new(Vec3::new(x, y, z), Vec3::new(x + 1.0, y + 1.0, z + 1.0))
    }

    #[test]
    fn two_clusters_split_between_them() {
        // Four overlapping boxes near x = 0 and four near x = 100: the root splits
        // on x, with the low cluster in the first child, and splitting a cluster
        // further would not pay.
        let mut items = Vec::new();
        for i in 0..4 {
            items.push((i, unit_box_at(0.0, i as f32 * 0.01, 0.0)));
            items.push((i + 4, unit_box_at(100.0, i as f32 * 0.01, 0.0)));
        }
        let bvh = build(&items);
        let root = bvh.nodes[0];
        assert_eq!(root.count, 0);
        assert_eq!(root.axis, 0);
        let first = bvh.nodes[1];
        let second = bvh.nodes[root.offset as usize];
        assert!(first.bounds().max.x <= 1.0 && second.bounds().min.x >= 100.0);
        assert_eq!(bvh.nodes.len(), 3, "each cluster of four is one leaf");
        let mut order = bvh.order.clone();
        order.sort();
        assert_eq!(order, (0..8).collect::<Vec<_>>());
    }

    /// The wide build over `items` (numbered `0..`) by `rules`, before
    /// gaps, on a pool of `threads`.
    fn wide_on(threads: usize, items: &[(u32, Aabb)], rules: Rules) -> (Vec<WideNode>, Vec<u32>) {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut prims: Vec<BuildPrimitive> = items
                    .iter()
                    .map(|&(index, b)| BuildPrimitive::new(index, b))
                    .collect();
                let nodes = build_wide_primitives(&mut prims, rules);
                (nodes, prims.iter().map(|p| p.index()).collect())
            })
    }

    /// Boxes in clusters (so that subtrees differ in size), enough for
    /// several levels of parallel children.
    fn clustered_boxes(count: u32) -> Vec<(u32, Aabb)> {
        let mut state = crate::sampling::rng::SplitMix64::new(15);
        let mut next = || (state.next() >> 40) as f32 / (1 << 24) as f32 * 100.0;
        (0..count)
            .map(|i| {
                let cluster = (i % 7) as f32 * 300.0;
                (i, unit_box_at(cluster + next(), next(), next() * 0.1))
            })
            .collect()
    }

    #[test]
    fn one_thread_and_two_build_the_same_tree() {
        let items = clustered_boxes(8 * PARALLEL_PRIMITIVES as u32);
        let (one, one_order) = wide_on(1, &items, Rules::sah(SAH_DEPTH_LIMIT));
        let (two, two_order) = wide_on(2, &items, Rules::sah(SAH_DEPTH_LIMIT));
        assert!(one == two);
        assert_eq!(one_order, two_order);
        let mut order = one_order.clone();
        order.sort_unstable();
        assert_eq!(order, (0..items.len() as u32).collect::<Vec<_>>());
    }

    #[test]
    fn the_wide_build_is_the_collapsed_binary_tree() {
        // Clustered boxes over several parallel levels, random boxes with
        // median splits below two SAH levels, coincident boxes (median
        // splits only), and the smallest sets.
        let mut state = crate::sampling::rng::SplitMix64::new(17);
        let mut next = || (state.next() >> 40) as f32 / (1 << 24) as f32 * 100.0;
        let random: Vec<_> = (0..100_000)
            .map(|i| (i, unit_box_at(next(), next(), next())))
            .collect();
        let coincident: Vec<_> = (0..1000).map(|i| (i, unit_box_at(0.0, 0.0, 0.0))).collect();
        let cases: Vec<(Vec<(u32, Aabb)>, usize)> = vec![
            (
                clustered_boxes(5 * PARALLEL_PRIMITIVES as u32),
                SAH_DEPTH_LIMIT,
            ),
            (random.clone(), SAH_DEPTH_LIMIT),
            (random, 2),
            (coincident, SAH_DEPTH_LIMIT),
            (vec![(0, unit_box_at(0.0, 0.0, 0.0))], SAH_DEPTH_LIMIT),
            (
                (0..3)
                    .map(|i| (i, unit_box_at(i as f32, 0.0, 0.0)))
                    .collect(),
                SAH_DEPTH_LIMIT,
            ),
            (Vec::new(), SAH_DEPTH_LIMIT),
        ];
        for (case, (items, limit)) in cases.iter().enumerate() {
            for leaves in [Leaves::BySah, Leaves::Packets] {
                let rules = Rules {
                    leaves,
                    sah_depth_limit: *limit,
                };
                let binary = build_by(items, rules);
                let collapsed = wide::collapse(&binary.nodes);
                for threads in [1, 2] {
                    let (nodes, order) = wide_on(threads, items, rules);
                    assert!(
                        nodes == collapsed,
                        "case {case}, {leaves:?}, {threads} thread(s)"
                    );
                    assert_eq!(order, binary.order, "case {case}, {leaves:?}");
                }
            }
        }
    }

    #[test]
    fn packet_leaves_take_every_node_of_four_and_lie_in_one_packet() {
        // Random boxes: the SAH would split some nodes of two to four
        // (`by_sah` below shows it does), the packet rule never does.
        let mut state = crate::sampling::rng::SplitMix64::new(23);
        let mut next = || (state.next() >> 40) as f32 / (1 << 24) as f32 * 100.0;
        let items: Vec<_> = (0..20_000)
            .map(|i| (i, unit_box_at(next(), next(), next())))
            .collect();
        let interior_of_few = |bvh: &binary::Bvh| {
            let mut sizes = vec![0usize; bvh.nodes.len()];
            for index in (0..bvh.nodes.len()).rev() {
                let node = bvh.nodes[index];
                sizes[index] = if node.count > 0 {
                    node.count as usize
                } else {
                    sizes[index + 1] + sizes[node.offset as usize]
                };
            }
            (0..bvh.nodes.len())
                .filter(|&i| bvh.nodes[i].count == 0 && sizes[i] <= MAX_LEAF_SIZE)
                .count()
        };
        let by_sah = build(&items);
        assert!(interior_of_few(&by_sah) > 0);
        let packets = build_by(
            &items,
            Rules {
                leaves: Leaves::Packets,
                sah_depth_limit: SAH_DEPTH_LIMIT,
            },
        );
        assert_eq!(interior_of_few(&packets), 0);
        assert!(packets
            .nodes
            .iter()
            .all(|n| n.count as usize <= MAX_LEAF_SIZE));
        // With its gaps: each leaf within one packet, every box once, and
        // the leaves' positions name the boxes they held before the gaps.
        let (nodes, order) = build_wide(items.len(), Leaves::Packets, |i| items[i].1);
        let mut seen = vec![false; items.len()];
        let mut leaves = Vec::new();
        let mut stack = vec![0usize];
        while let Some(index) = stack.pop() {
            for (bounds, child) in nodes[index].used_slots() {
                let Some(range) = wide::leaf_range(child) else {
                    stack.push(child as usize);
                    continue;
                };
                leaves.push(range.clone());
                assert!(range.len() <= MAX_LEAF_SIZE);
                assert_eq!(range.start / PACKET, (range.end - 1) / PACKET, "{range:?}");
                for k in range {
                    let item = order[k];
                    assert_ne!(item, GAP);
                    assert!(!seen[item as usize], "box {item} twice");
                    seen[item as usize] = true;
                    let b = items[item as usize].1;
                    assert!(bounds.min.x <= b.min.x && b.max.x <= bounds.max.x);
                }
            }
        }
        assert!(seen.iter().all(|&s| s));
        assert_eq!(
            leaves.len(),
            packets.nodes.iter().filter(|n| n.count > 0).count()
        );
        // No more gaps than a third of the boxes (and a few at the end),
        // and fewer than leaving a gap wherever the next leaf in the build's
        // order would straddle two packets.
        let gaps = order.iter().filter(|&&k| k == GAP).count();
        assert_eq!(order.len(), items.len() + gaps);
        assert!(gaps <= items.len() / 3 + 6, "{gaps}");
        let mut end = 0;
        for leaf in packets.nodes.iter().filter(|n| n.count > 0) {
            if end % PACKET + leaf.count as usize > PACKET {
                end = end.next_multiple_of(PACKET);
            }
            end += leaf.count as usize;
        }
        let straddling_gaps = end - items.len();
        assert!(gaps < straddling_gaps, "{gaps} against {straddling_gaps}");
    }

    #[test]
    fn bins_are_the_saturating_truncation_clamped() {
        // What the bins were before they were computed in lanes: the
        // truncation `as i32` (saturating, NaN to 0), then clamped.
        let reference = |x: f32, last: u32| (x as i32).clamp(0, last as i32) as u32;
        let values = [
            0.0,
            -0.0,
            0.5,
            0.999_999_9,
            1.0,
            3.7,
            14.999_999,
            15.0,
            15.5,
            16.0,
            1e30,
            -0.5,
            -1.0,
            -1e30,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE,
            f32::MAX,
            f32::MIN,
        ];
        for last in [1u32, 3, 15] {
            for chunk in values.chunks(4) {
                let mut lanes = [0.0f32; 4];
                lanes[..chunk.len()].copy_from_slice(chunk);
                let bins = bin_numbers(F4(lanes), F4::splat(last as f32));
                for (lane, &x) in lanes.iter().enumerate() {
                    assert_eq!(bins[lane], reference(x, last), "{x} with last bin {last}");
                }
            }
        }
    }

    #[test]
    fn small_sets_become_one_leaf() {
        let items: Vec<_> = (0..3)
            .map(|i| (i, unit_box_at(i as f32 * 0.1, 0.0, 0.0)))
            .collect();
        let bvh = build(&items);
        assert_eq!(bvh.nodes.len(), 1);
        assert_eq!(bvh.nodes[0].count, 3);
    }

    #[test]
    fn coincident_primitives_still_split_into_small_leaves() {
        let items: Vec<_> = (0..1000).map(|i| (i, unit_box_at(0.0, 0.0, 0.0))).collect();
        let bvh = build(&items);
        assert!(bvh.nodes.iter().all(|n| n.count as usize <= MAX_LEAF_SIZE));
        assert_eq!(bvh.order.len(), 1000);
    }

    fn depth(nodes: &[BvhNode], index: usize) -> usize {
        let node = nodes[index];
        if node.count > 0 {
            return 0;
        }
        1 + depth(nodes, index + 1).max(depth(nodes, node.offset as usize))
    }

    #[test]
    fn below_the_sah_depth_limit_nodes_are_halved() {
        // With a limit of 2 SAH levels, the rest of the tree over 10 000 boxes is
        // made of median splits: depth 2 + ⌈log2(10 000 / 4)⌉ at most.
        let mut state = 1u32;
        let mut next = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1 << 24) as f32 * 100.0
        };
        let items: Vec<_> = (0..10_000)
            .map(|i| (i, unit_box_at(next(), next(), next())))
            .collect();
        let bvh = build_limited(&items, 2);
        let d = depth(&bvh.nodes, 0);
        assert!(d <= 2 + 12, "{d}");
        assert!(bvh.nodes.iter().all(|n| n.count as usize <= MAX_LEAF_SIZE));
        let mut order = bvh.order.clone();
        order.sort_unstable();
        assert_eq!(order, (0..10_000).collect::<Vec<_>>());
        // The full SAH build of the same boxes is shallower than the median one.
        assert!(depth(&build(&items).nodes, 0) < 40);
    }
}
