//! How much work a ray that meets an object does: the primitives it is
//! expected to test, so a scene of instances stacked over each other (a
//! triangle doubled 31 times through named objects, each copy where the
//! last was) is refused at once instead of rendering for ever. Such a scene
//! passes the count of primitives (2^31 is far below 2^40), and its build
//! is quick (every level is one shared group), but every ray meets every
//! copy.
//!
//! The estimate is the surface-area rule of bounding volume hierarchies: of
//! the lines that meet a convex box, those meeting a convex box inside it
//! are the ratio of their surface areas. So a ray that enters a group is
//! expected to enter its part `p` with probability `area(p) / area(group)`,
//! and the group's work is the sum over its parts of that probability times
//! the part's own work; a primitive (or a mesh, which has its own hierarchy)
//! is one test, a CSG object tests both its operands. Copies side by side in
//! a large group are each met rarely; copies over each other are each met
//! by every ray, and the work doubles with each doubling. Early ends (a hit
//! in front hiding what is behind) are left out: the estimate is high for
//! deep stacks of opaque surfaces seen face on, which is why the limit is
//! far above any scene one renders on purpose.

use std::collections::HashMap;

use crate::geometry::{Group, Shape};
use crate::math::Aabb;

/// A ray that meets an object is expected to test more primitives than
/// this: a warning, the render will be slow (at some 10^8 tests a second a
/// core, a 64x48 image of 9 samples a pixel then takes some hours).
pub const WARN_TESTS_PER_RAY: f64 = (1u64 << 20) as f64;

/// More than this is refused: over a second a ray, a 32x32 image would take
/// days.
pub const MAX_TESTS_PER_RAY: f64 = (1u64 << 27) as f64;

/// The work estimates of groups already seen, by address (instances share
/// their group, so each is weighed once).
#[derive(Default)]
pub struct WorkEstimate {
    groups: HashMap<*const Group, f64>,
}

impl WorkEstimate {
    /// The primitives a ray that meets `shape` is expected to test.
    pub fn tests(&mut self, shape: &Shape) -> f64 {
        match shape {
            Shape::Group(group) => {
                let key = std::sync::Arc::as_ptr(group);
                if let Some(&known) = self.groups.get(&key) {
                    return known;
                }
                let bounds = group.bounds();
                let work = group
                    .parts()
                    .iter()
                    .map(|part| met_inside(part.bounds(), bounds) * self.tests(part))
                    .sum::<f64>()
                    .max(1.0);
                self.groups.insert(key, work);
                work
            }
            Shape::Transformed(placed) => self.tests(placed.shape()),
            Shape::Moving(moving) => self.tests(moving.shape()),
            Shape::Gated(gated) => self.tests(gated.shape()),
            Shape::Csg(csg) => csg.operands().iter().map(|s| self.tests(s)).sum(),
            _ => 1.0,
        }
    }
}

/// Whether `shape` may stand for more than one test: a shared group, or a
/// shape that wraps one (placed, moving, gated, or a CSG operand).
pub fn holds_instances(shape: &Shape) -> bool {
    matches!(
        shape,
        Shape::Group(_)
            | Shape::Transformed(_)
            | Shape::Moving(_)
            | Shape::Gated(_)
            | Shape::Csg(_)
    )
}

/// The share of the lines meeting `outer` that meet `inner` inside it (1
/// where either is unbounded or `outer` is flat: no share is known).
pub(super) fn met_inside(inner: Option<Aabb>, outer: Option<Aabb>) -> f64 {
    match (inner, outer) {
        (Some(inner), Some(outer)) if outer.surface_area() > 0.0 => {
            (f64::from(inner.surface_area()) / f64::from(outer.surface_area())).min(1.0)
        }
        _ => 1.0,
    }
}
