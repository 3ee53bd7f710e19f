//! The 4-wide BVH traversed by the queries: the binary SAH tree of [`super::bvh`]
//! collapsed so that each node holds the boxes of up to four children, stored
//! as arrays of four floats per bound and axis, so that one ray is tested
//! against all four boxes at once (the loops over the four lanes compile to
//! SSE instructions; the same arithmetic in the same order on every target, so
//! every build finds the same hits).
//!
//! Collapse: a node takes its binary node's two children, then repeatedly
//! replaces the interior child of largest surface area by its own two
//! children until it has four (Wald et al., "Getting Rid of Packets", 2008,
//! build their 4- and 16-wide trees this way). The boxes are the binary
//! tree's, so a ray reaches exactly the leaves it did in the binary tree.

use super::bvh::BvhNode;
use crate::math::Aabb;

/// Children per node.
pub const WIDTH: usize = 4;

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
/// three siblings waiting, and no tree is deeper than the binary one.
pub const STACK_SIZE: usize = (WIDTH - 1) * super::bvh::MAX_DEPTH + 1;

/// Four children's boxes and references: 112 bytes, aligned to cache lines
/// (128 bytes in an array, as Embree's 4-wide node).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct WideNode {
    /// `bounds[axis]` the children's minima along `axis`, `bounds[3 + axis]`
    /// their maxima.
    bounds: [[f32; WIDTH]; 6],
    children: [u32; WIDTH],
}

impl WideNode {
    const EMPTY: WideNode = WideNode {
        bounds: [
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
        ],
        children: [NO_CHILD; WIDTH],
    };

    fn set_child(&mut self, slot: usize, bounds: Aabb, child: u32) {
        for axis in 0..3 {
            self.bounds[axis][slot] = bounds.min[axis];
            self.bounds[3 + axis][slot] = bounds.max[axis];
        }
        self.children[slot] = child;
    }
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

fn leaf_child(node: &BvhNode) -> u32 {
    let range = node.primitives();
    debug_assert!((1..=4).contains(&range.len()) && range.end <= MAX_PRIMITIVES);
    LEAF_BIT | ((range.len() as u32 - 1) << COUNT_SHIFT) | range.start as u32
}

/// The wide tree of a binary one (depth-first, the root first); empty for
/// an empty tree. A tree that is one leaf becomes a root with one child.
pub fn collapse(binary: &[BvhNode]) -> Vec<WideNode> {
    let mut wide = Vec::with_capacity(binary.len() / 3 + 1);
    match binary.first() {
        None => {}
        Some(root) if root.count > 0 => {
            let mut node = WideNode::EMPTY;
            node.set_child(0, root.bounds(), leaf_child(root));
            wide.push(node);
        }
        Some(_) => {
            collapse_node(binary, 0, &mut wide);
        }
    }
    wide.shrink_to_fit();
    wide
}

/// Appends the wide node for binary interior node `index` and its subtree;
/// returns its position.
fn collapse_node(binary: &[BvhNode], index: usize, wide: &mut Vec<WideNode>) -> u32 {
    let position = wide.len();
    wide.push(WideNode::EMPTY);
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
    for (slot, &child) in children[..count].iter().enumerate() {
        let node = &binary[child];
        let reference = if node.count > 0 {
            leaf_child(node)
        } else {
            collapse_node(binary, child, wide)
        };
        wide[position].set_child(slot, node.bounds(), reference);
    }
    position as u32
}

/// A ray prepared for testing four boxes at once.
pub struct WideRay {
    origin: [f32; 3],
    /// 1/dir, with ±f32::MAX in place of ±∞ (see `SlabRay` in the parent).
    inv_dir: [f32; 3],
    /// Rows of [`WideNode::bounds`] with the planes the ray meets first and
    /// last along each axis (minima for a positive direction).
    near_row: [usize; 3],
    far_row: [usize; 3],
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
        }
    }

    /// Which children's boxes the ray passes through within [t_min, t_max]
    /// (bit `i` for child `i`), and where it enters each.
    ///
    /// The same slab test as the parent's `SlabRay::entry`, per lane: the near
    /// plane on each axis is the one `min` would pick there, as the products
    /// keep the order of the planes. An unused slot's inverted box gives an
    /// entry of +∞ and an exit of -∞.
    #[inline(always)]
    pub fn enter(&self, node: &WideNode, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]) {
        let mut entry = [t_min; WIDTH];
        let mut exit = [f32::INFINITY; WIDTH];
        for axis in 0..3 {
            let (origin, inv) = (self.origin[axis], self.inv_dir[axis]);
            let near = &node.bounds[self.near_row[axis]];
            let far = &node.bounds[self.far_row[axis]];
            for lane in 0..WIDTH {
                entry[lane] = max(entry[lane], (near[lane] - origin) * inv);
                exit[lane] = min(exit[lane], (far[lane] - origin) * inv);
            }
        }
        let mut mask = 0;
        for lane in 0..WIDTH {
            let inside = entry[lane] <= min(exit[lane] * super::SLAB_ROUNDING, t_max);
            mask |= (inside as u32) << lane;
        }
        (mask, entry)
    }
}

impl WideNode {
    #[inline(always)]
    pub fn child(&self, slot: u32) -> u32 {
        self.children[slot as usize]
    }

    /// The used slots' boxes and references.
    #[cfg(test)]
    pub fn used_slots(&self) -> impl Iterator<Item = (Aabb, u32)> + '_ {
        use crate::math::Vec3;
        (0..WIDTH)
            .filter(|&slot| self.children[slot] != NO_CHILD)
            .map(|slot| {
                let row = |r: usize| self.bounds[r][slot];
                let bounds = Aabb {
                    min: Vec3::new(row(0), row(1), row(2)),
                    max: Vec3::new(row(3), row(4), row(5)),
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
