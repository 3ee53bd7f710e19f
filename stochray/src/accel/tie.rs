//! Coincident surfaces: which of two hits at the same distance is the one
//! seen, the way Rayshade decides it (see [`TieClass`]).
//!
//! Rayshade computes the distances of an object standing on another (a
//! glass's bottom disc on a table's top) alike in double precision, so they
//! tie exactly and the rule of its tests decides. Ours differ by rounding
//! (f32, other orders of operations, a transformed ray), and the order of
//! the BVH's leaves would decide instead: speckle. So hits closer together
//! than [`TIE`] of their distance count as a tie, and a tie goes to the shape
//! with the higher [`rank`]. A nearer hit beyond the tie wins as before; the
//! walk only has to look a little past the nearest hit so far
//! ([`tie_bound`]), and ranks are looked at only when two hits tie.

use crate::geometry::{Shape, ShapeHit, TieClass};

/// Hits nearer to each other than this fraction of their distance are the
/// same surface: about eight f32 roundings, far less than the 1e-5 Rayshade
/// tells surfaces apart by at unit distances.
pub(crate) const TIE: f32 = 1.0 / (1u32 << 20) as f32;

/// How far past a hit at `t` the walk still looks for a tying one, at most
/// the query's own `t_max`.
#[inline(always)]
pub(crate) fn tie_bound(t: f32, t_max: f32) -> f32 {
    let bound = t + t.abs() * TIE;
    if bound < t_max {
        bound
    } else {
        t_max
    }
}

/// Whether a hit at `t` is nearer than a hit at `best` by more than a tie.
#[inline(always)]
pub(crate) fn clearly_nearer(t: f32, best: f32) -> bool {
    t < best - best.abs() * TIE
}

/// The rank of shape `id` (in the order written) hit by `hit`: of two tying
/// hits the higher rank is seen. A class that takes ties beats the others;
/// within it the first written wins (Rayshade tests a list from the last
/// written, and the last tested takes the tie), within the others the last
/// written (tested first, it keeps the tie).
#[cold]
pub(crate) fn rank(shape: &Shape, id: u32, hit: &ShapeHit) -> u64 {
    let class = shape.tie_class(hit);
    let order = match class {
        TieClass::TakesTies => u32::MAX - id,
        TieClass::Unbounded | TieClass::KeepsFirst => id,
    };
    ((class as u64) << 32) | order as u64
}

/// Whether `hit` of shape `id` replaces `best` (a hit no farther than
/// [`tie_bound`] of the best's distance): nearer beyond a tie, or tying with
/// the higher [`rank`]. `shapes` are indexed by id.
#[inline(always)]
pub(crate) fn replaces(
    shapes: &[Shape],
    id: u32,
    hit: &ShapeHit,
    best: &Option<(u32, ShapeHit)>,
) -> bool {
    match best {
        None => true,
        Some((best_id, best_hit)) => {
            clearly_nearer(hit.t, best_hit.t)
                || rank(&shapes[id as usize], id, hit)
                    > rank(&shapes[*best_id as usize], *best_id, best_hit)
        }
    }
}
