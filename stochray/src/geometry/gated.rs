//! An unbounded shape (a plane) that only rays through some boxes can hit:
//! Rayshade's way with a plane written inside a `list` or `grid` that also
//! holds bounded objects.
//!
//! Rayshade gives an aggregate the box of its bounded members only, and an
//! aggregate tests its bounded members only for a ray that starts inside
//! that box or meets it before the nearest hit found so far (`ListIntersect`
//! in list.c, `GridIntersect` in grid.c, `BoundsIntersect` in bounds.c). A
//! list of a sphere and a plane is such a bounded member of the list around
//! it, so its plane is tested only for rays through the outer list's box:
//! seen from outside, the plane shows through the box's outline and nowhere
//! else (a floor written in a program's `list ... end` of everything). A hit
//! found may lie outside the box: only the ray has to pass through it.
//! Each enclosing level adds its box ([`GatedShape::gates`]).

use super::{HitGeometry, Shape, ShapeHit};
use crate::math::{Aabb, Ray, Vec3};

#[derive(Clone, Debug)]
pub struct GatedShape {
    shape: Shape,
    /// A ray must meet every one of these (in the shape's space) to hit.
    gates: Vec<Aabb>,
}

impl GatedShape {
    /// `shape` seen only through `gate`; a shape already gated keeps its own
    /// gates and adds this one.
    pub fn new(shape: Shape, gate: Aabb) -> GatedShape {
        match shape {
            Shape::Gated(inner) => {
                let mut gated = (*inner).clone();
                gated.gates.push(gate);
                gated
            }
            shape => GatedShape {
                shape,
                gates: vec![gate],
            },
        }
    }

    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    pub fn gates(&self) -> &[Aabb] {
        &self.gates
    }

    /// Whether the ray from `t_min` to `t_max` passes through every gate
    /// (starting inside one counts).
    #[inline]
    fn admits(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let inv_dir = Vec3::new(1.0 / ray.dir.x, 1.0 / ray.dir.y, 1.0 / ray.dir.z);
        self.gates
            .iter()
            .all(|gate| gate.hit(ray.origin, inv_dir, t_min, t_max).is_some())
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        if self.admits(ray, t_min, t_max) {
            self.shape.intersect(ray, t_min, t_max)
        } else {
            None
        }
    }

    pub fn hit_surface(&self, ray: &Ray, hit: &ShapeHit) -> (HitGeometry, Option<u32>) {
        self.shape.hit_surface(ray, hit)
    }

    pub fn normal_and_material(&self, ray: &Ray, hit: &ShapeHit) -> (Vec3, Option<u32>) {
        self.shape.normal_and_material(ray, hit)
    }

    pub fn bounds(&self) -> Option<Aabb> {
        self.shape.bounds()
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::Plane;
    use super::*;

    fn floor_seen_through_unit_box() -> Shape {
        let plane = Plane::new(v(0.0, 0.0, -1.0), Vec3::Z).unwrap();
        let gate = Aabb::new(v(-1.0, -1.0, -1.0), v(1.0, 1.0, 1.0));
        Shape::Gated(std::sync::Arc::new(GatedShape::new(
            Shape::Plane(plane),
            gate,
        )))
    }

    #[test]
    fn a_gated_plane_ties_as_a_plane() {
        // Gating changes which rays reach the plane, not how it ties with a
        // box or a disc lying in it (accel::tie).
        let floor = floor_seen_through_unit_box();
        let down = ray([0.5, 0.0, 5.0], [0.0, 0.0, -1.0]);
        let hit = floor.intersect(&down, 0.0, f32::INFINITY).unwrap();
        assert_eq!(floor.tie_class(&hit), crate::geometry::TieClass::Unbounded);
    }

    #[test]
    fn only_rays_through_the_gate_reach_the_plane() {
        let floor = floor_seen_through_unit_box();
        // Straight down through the box: the floor at its bottom face.
        let through = ray([0.5, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert_close(
            floor.intersect(&through, 0.0, f32::INFINITY).unwrap().t,
            6.0,
            1e-5,
        );
        // Down beside the box: no floor, though the plane is there.
        let beside = ray([3.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert!(floor.intersect(&beside, 0.0, f32::INFINITY).is_none());
        // Through the box and on to the floor well outside it: a hit.
        let slanted = ray([0.0, 0.0, 0.0], [1.0, 0.0, -0.2]);
        let t = floor.intersect(&slanted, 0.0, f32::INFINITY).unwrap().t;
        assert_close(slanted.at(t).x, 5.0, 1e-4);
        // Starting inside the box, any direction.
        let inside = ray([0.2, 0.2, 0.5], [0.3, 0.0, -0.05]);
        assert!(floor.intersect(&inside, 0.0, f32::INFINITY).is_some());
        // Up through the plane outside the box (at t = 2.24), then into the
        // box (at 4.47): the hit only if the ray may go as far as the box.
        let rising = ray([5.0, 0.0, -2.0], [-1.0, 0.0, 0.5]);
        assert!(floor.intersect(&rising, 0.0, 3.0).is_none());
        let t = floor.intersect(&rising, 0.0, f32::INFINITY).unwrap().t;
        assert_close(t, 5f32.sqrt(), 1e-5);
    }

    #[test]
    fn gating_twice_keeps_both_gates_and_stays_unbounded() {
        let floor = floor_seen_through_unit_box();
        let twice = GatedShape::new(floor, Aabb::new(v(2.0, -1.0, -1.0), v(3.0, 1.0, 1.0)));
        assert_eq!(twice.gates().len(), 2);
        assert!(twice.bounds().is_none());
        // Through the first box only.
        let one = ray([0.5, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert!(twice.intersect(&one, 0.0, f32::INFINITY).is_none());
        // Through both.
        let both = ray([-0.5, 0.0, 0.0], [1.0, 0.0, -0.05]);
        assert!(twice.intersect(&both, 0.0, f32::INFINITY).is_some());
    }
}
