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
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: SSE2 is part of x86_64, so these instructions exist on
            // every such CPU; the loads read whole rows of `node.bounds`.
            unsafe { self.enter_sse(node, t_min, t_max) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self.enter_portable(node, t_min, t_max)
        }
    }

    /// [`WideRay::enter`] in plain Rust.
    #[cfg_attr(target_arch = "x86_64", allow(dead_code))]
    #[inline(always)]
    pub fn enter_portable(&self, node: &WideNode, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]) {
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

    /// [`WideRay::enter_portable`] in SSE instructions, operation for
    /// operation: `_mm_max_ps(a, b)` is `if a > b { a } else { b }` and
    /// `_mm_min_ps(a, b)` is `if a < b { a } else { b }`, lane by lane, so
    /// both give the same bits.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn enter_sse(&self, node: &WideNode, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]) {
        use std::arch::x86_64::*;
        let mut entry = _mm_set1_ps(t_min);
        let mut exit = _mm_set1_ps(f32::INFINITY);
        for axis in 0..3 {
            let origin = _mm_set1_ps(self.origin[axis]);
            let inv = _mm_set1_ps(self.inv_dir[axis]);
            let near = _mm_load_ps(node.bounds[self.near_row[axis]].as_ptr());
            let far = _mm_load_ps(node.bounds[self.far_row[axis]].as_ptr());
            entry = _mm_max_ps(entry, _mm_mul_ps(_mm_sub_ps(near, origin), inv));
            exit = _mm_min_ps(exit, _mm_mul_ps(_mm_sub_ps(far, origin), inv));
        }
        let limit = _mm_min_ps(
            _mm_mul_ps(exit, _mm_set1_ps(super::SLAB_ROUNDING)),
            _mm_set1_ps(t_max),
        );
        let mask = _mm_movemask_ps(_mm_cmple_ps(entry, limit)) as u32;
        let mut entries = [0.0f32; WIDTH];
        _mm_storeu_ps(entries.as_mut_ptr(), entry);
        (mask, entries)
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    /// A number in [-10, 10) from the project's SplitMix64.
    fn next(rng: &mut crate::sampling::rng::SplitMix64) -> f32 {
        (rng.next() >> 40) as f32 / (1u64 << 24) as f32 * 20.0 - 10.0
    }

    #[test]
    fn the_instructions_and_the_plain_loop_agree_bit_for_bit() {
        let mut state = crate::sampling::rng::SplitMix64::new(5);
        for case in 0..20_000 {
            let mut node = WideNode::EMPTY;
            // Up to four boxes; some slots left empty.
            for slot in 0..(case % WIDTH) + 1 {
                let a = Vec3::new(next(&mut state), next(&mut state), next(&mut state));
                let b = Vec3::new(next(&mut state), next(&mut state), next(&mut state));
                node.set_child(slot, Aabb::new(a, b), slot as u32);
            }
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
            let (fast_mask, fast_entry) = ray.enter(&node, t_min, t_max);
            assert_eq!(mask, fast_mask, "case {case}");
            assert_eq!(entry.map(f32::to_bits), fast_entry.map(f32::to_bits));
            // And against the slab test of one box at a time.
            for slot in 0..WIDTH {
                let inside = node.children[slot] != NO_CHILD && {
                    let b = Aabb {
                        min: Vec3::new(
                            node.bounds[0][slot],
                            node.bounds[1][slot],
                            node.bounds[2][slot],
                        ),
                        max: Vec3::new(
                            node.bounds[3][slot],
                            node.bounds[4][slot],
                            node.bounds[5][slot],
                        ),
                    };
                    slab_entry(&b, origin, dir, t_min, t_max).is_some()
                };
                assert_eq!(mask >> slot & 1 == 1, inside, "case {case} slot {slot}");
            }
        }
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
