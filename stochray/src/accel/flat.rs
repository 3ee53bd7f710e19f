//! A scene of at most four bounded shapes, walked without its tree.
//!
//! Such a tree is one leaf under a root of one child, so every query pays a
//! node visit (eight boxes per lane, a sort, a stack) to learn whether the
//! ray meets the union of four boxes. Here the shapes' own boxes are tested
//! instead, four at once: for a single ray the four lanes are the four shapes,
//! for a packet the four lanes are its rays, one shape at a time. The shapes
//! are still tested in the leaf's order, each by the lanes that enter its box
//! before their nearest hit so far, so every query returns what the tree's
//! walk returns: a lane skipped here enters the shape's box beyond its bound
//! (or not at all), so the shape's own test would have found nothing before
//! that bound either.
//!
//! That holds only for shapes whose hits lie in their boxes; the rule is kept
//! to the plain primitives ([`Flat::of`]), whose boxes are padded against the
//! rounding of the slab test and of the primitives' own tests.

use crate::geometry::Shape;
use crate::math::{Aabb, Ray, RayPacket, F4, PACKET_LANES};

/// At most this many bounded shapes take the flat walk: the tree's leaf size,
/// so the leaf's order is the order tested.
pub(crate) const FLAT_SHAPES: usize = 4;

/// The padded boxes of the (up to four) bounded shapes, in leaf order, as
/// four lanes per bound; lanes past the shapes hold empty boxes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Flat {
    /// How many shapes there are.
    count: usize,
    min: [F4; 3],
    max: [F4; 3],
}

impl Flat {
    /// The flat walk for `shapes` with bounds `box_of(k)` (leaf order), if there
    /// are at most [`FLAT_SHAPES`] and each is a primitive whose hits lie in
    /// its box.
    pub(crate) fn of(shapes: &[Shape], box_of: impl Fn(usize) -> Aabb) -> Option<Flat> {
        if shapes.is_empty() || shapes.len() > FLAT_SHAPES {
            return None;
        }
        let plain = shapes.iter().all(|s| {
            matches!(
                s,
                Shape::Sphere(_)
                    | Shape::Box(_)
                    | Shape::Cone(_)
                    | Shape::Disc(_)
                    | Shape::Triangle(_)
                    | Shape::Polygon(_)
            )
        });
        if !plain {
            return None;
        }
        let mut min = [F4::splat(f32::INFINITY); 3];
        let mut max = [F4::splat(f32::NEG_INFINITY); 3];
        for k in 0..shapes.len() {
            let b = box_of(k);
            // A grazing sphere's f32 hit may stray from the true surface by
            // ~√ε of its radius (3e-4), and the slab test's distances round
            // too: a margin of 2^-10 of the box's size and of its distance
            // from the origin keeps every hit inside, and costs almost no
            // culling.
            let size = (b.max - b.min).max_component();
            let far = b.min.abs().max(b.max.abs()).max_component();
            let pad = (size + far) * (1.0 / 1024.0);
            for axis in 0..3 {
                min[axis].0[k] = b.min[axis] - pad;
                max[axis].0[k] = b.max[axis] + pad;
            }
        }
        Some(Flat {
            count: shapes.len(),
            min,
            max,
        })
    }

    /// How many shapes there are.
    #[inline(always)]
    pub(crate) fn count(&self) -> usize {
        self.count
    }

    /// The shapes whose boxes `ray` meets within (t_min, t_max) (bit `k` for
    /// shape `k`), and where it enters each.
    #[inline(always)]
    pub(crate) fn enter(&self, ray: &Ray, t_min: f32, t_max: f32) -> (u32, F4) {
        let inv = super::safe_inverses(ray.dir);
        let o = ray.origin;
        let (mut near, mut far) = (F4::splat(t_min), F4::splat(t_max));
        for axis in 0..3 {
            let (o, inv) = (F4::splat(o[axis]), F4::splat(inv[axis]));
            let a = (self.min[axis] - o) * inv;
            let b = (self.max[axis] - o) * inv;
            near = near.max(a.min(b));
            far = far.min(a.max(b));
        }
        // Not `near <= far`: a NaN (an infinite origin) keeps the shape in.
        ((!near.gt(far)).bits() & self.lanes(), near)
    }

    /// The lanes of `packet` in `active` that meet shape `k`'s box within
    /// (0, bound) of each lane.
    #[inline(always)]
    pub(crate) fn enter_packet(
        &self,
        packet: &RayPacket,
        inv: &[F4; 3],
        k: usize,
        bound: &[f32; PACKET_LANES],
        active: u32,
    ) -> u32 {
        let (mut near, mut far) = (F4::splat(0.0), F4(*bound));
        let axes = packet.origin.iter().zip(inv).zip(&self.min).zip(&self.max);
        for (((&o, &inv), min), max) in axes {
            let a = (F4::splat(min.0[k]) - o) * inv;
            let b = (F4::splat(max.0[k]) - o) * inv;
            near = near.max(a.min(b));
            far = far.min(a.max(b));
        }
        (!near.gt(far)).bits() & active
    }

    /// Bit `k` for each shape.
    #[inline(always)]
    fn lanes(&self) -> u32 {
        (1 << self.count) - 1
    }
}

/// The packet's reciprocal directions as the box tests take them
/// ([`super::safe_inverses`] of each ray), axis by axis.
#[inline(always)]
pub(crate) fn packet_inverses(rays: &[Ray; PACKET_LANES]) -> [F4; 3] {
    let inv = rays.map(|r| super::safe_inverses(r.dir));
    [0, 1, 2].map(|axis| F4(inv.map(|i| i[axis])))
}
