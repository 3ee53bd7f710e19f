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
//! Each enclosing level adds its gate ([`GatedShape::gates`]), in the space
//! of that level's aggregate.
//!
//! A grid tests a member only from its voxels: walking the voxels the ray
//! crosses, it tests the member in a voxel the member's box touches when the
//! box around the ray's stretch inside that voxel overlaps the member's box
//! (grid.c `CheckVoxel`). So a plane in a list inside a grid shows through a
//! region near that list's box, stretched along the ray by up to a voxel
//! ([`Gate::GridMember`]).

use super::{HitGeometry, Shape, ShapeHit};
use crate::math::{Aabb, Ray, Transform, Vec3};

/// What a ray must pass to reach a gated shape, in some aggregate's space.
#[derive(Clone, Debug, PartialEq)]
pub enum Gate {
    /// A list's: the ray starts inside the box or meets it.
    Box(Aabb),
    /// A grid's, for one member: Rayshade's voxel walk reaches the member.
    GridMember(GridMember),
}

/// A grid's voxels and one member's box, in double precision as Rayshade
/// walks them.
#[derive(Clone, Debug, PartialEq)]
pub struct GridMember {
    low: [f64; 3],
    high: [f64; 3],
    voxels: [i64; 3],
    voxel_size: [f64; 3],
    member_low: [f64; 3],
    member_high: [f64; 3],
    /// The voxels the member was put in (grid.c `engrid`), inclusive.
    first_voxel: [i64; 3],
    last_voxel: [i64; 3],
}

/// Rayshade's EPSILON: a direction component below it does not step.
const EPSILON: f64 = 1e-5;

impl GridMember {
    /// The member of box `member` in a grid of box `grid` (the union of its
    /// bounded members' boxes) and `voxels` voxels along x, y and z.
    pub fn new(grid: Aabb, voxels: [u32; 3], member: Aabb) -> GridMember {
        let f = |v: Vec3| [v.x as f64, v.y as f64, v.z as f64];
        let (low, high) = (f(grid.min), f(grid.max));
        let voxels = voxels.map(|n| n.max(1) as i64);
        let voxel_size = std::array::from_fn(|i| (high[i] - low[i]) / voxels[i] as f64);
        let mut g = GridMember {
            low,
            high,
            voxels,
            voxel_size,
            member_low: f(member.min),
            member_high: f(member.max),
            first_voxel: [0; 3],
            last_voxel: [0; 3],
        };
        g.first_voxel = std::array::from_fn(|i| g.voxel_of(i, g.member_low[i]));
        g.last_voxel = std::array::from_fn(|i| g.voxel_of(i, g.member_high[i]));
        g
    }

    /// grid.c `pos2grid` along one axis: truncated, the far face in the last voxel.
    fn voxel_of(&self, axis: usize, x: f64) -> i64 {
        let index = ((x - self.low[axis]) / self.voxel_size[axis]) as i64;
        if index == self.voxels[axis] {
            index - 1
        } else {
            index
        }
    }

    /// Whether `GridIntersect`'s walk of the ray from `t_min` reaches the
    /// member before passing `t_max`.
    fn admits(&self, origin: [f64; 3], dir: [f64; 3], t_min: f64, t_max: f64) -> bool {
        let at = |t: f64| -> [f64; 3] { std::array::from_fn(|i| origin[i] + t * dir[i]) };
        let mut current = at(t_min);
        let inside = (0..3).all(|i| current[i] >= self.low[i] && current[i] <= self.high[i]);
        let offset = if inside {
            t_min
        } else {
            match bounds_intersect(&self.low, &self.high, origin, dir, t_min, t_max) {
                Some(t) => {
                    current = at(t);
                    t
                }
                None => return false,
            }
        };
        let mut voxel = [0i64; 3];
        let mut t_next = [f64::INFINITY; 3];
        let mut t_delta = [0.0; 3];
        let mut step = [0i64; 3];
        let mut out = [i64::MIN; 3];
        for i in 0..3 {
            voxel[i] = ((current[i] - self.low[i]) / self.voxel_size[i]) as i64;
            if voxel[i] == self.voxels[i] {
                voxel[i] -= 1;
            }
            if dir[i].abs() < EPSILON {
                continue;
            }
            let face = if dir[i] < 0.0 { voxel[i] } else { voxel[i] + 1 };
            let face = face as f64 * self.voxel_size[i] + self.low[i];
            t_next[i] = offset + (face - current[i]) / dir[i];
            t_delta[i] = self.voxel_size[i] / dir[i].abs();
            (step[i], out[i]) = if dir[i] < 0.0 {
                (-1, -1)
            } else {
                (1, self.voxels[i])
            };
        }
        if t_next.iter().all(|t| t.is_infinite()) {
            // No component steps (Rayshade's walk is undefined then): the
            // member's box alone decides.
            return bounds_intersect(
                &self.member_low,
                &self.member_high,
                origin,
                dir,
                t_min,
                t_max,
            )
            .is_some()
                || (0..3).all(|i| {
                    current[i] >= self.member_low[i] && current[i] <= self.member_high[i]
                });
        }
        let mut exits: [[f64; 3]; 3] = std::array::from_fn(|i| at(t_next[i]));
        let limit = self.voxels.iter().sum::<i64>() + 3;
        for _ in 0..limit {
            let axis = if t_next[0] < t_next[1] && t_next[0] < t_next[2] {
                0
            } else if t_next[2] < t_next[1] {
                2
            } else {
                1
            };
            let exit = exits[axis];
            if (0..3).all(|i| voxel[i] >= self.first_voxel[i] && voxel[i] <= self.last_voxel[i]) {
                // The box of the ray's stretch in this voxel against the member's.
                let overlaps = (0..3).all(|i| {
                    let (lo, hi) = if dir[i] < 0.0 && dir[i].abs() >= EPSILON {
                        (exit[i], current[i])
                    } else {
                        (current[i], exit[i])
                    };
                    self.member_low[i] <= hi && self.member_high[i] >= lo
                });
                if overlaps {
                    return true;
                }
            }
            voxel[axis] += step[axis];
            if t_max < t_next[axis] || voxel[axis] == out[axis] {
                return false;
            }
            t_next[axis] += t_delta[axis];
            current = exit;
            for i in 0..3 {
                exits[axis][i] += t_delta[axis] * dir[i];
            }
        }
        false
    }
}

/// bounds.c `BoundsIntersect` for a ray starting outside the box: the
/// distance it enters (or leaves) the box within `[t_min, t_max)`.
fn bounds_intersect(
    low: &[f64; 3],
    high: &[f64; 3],
    origin: [f64; 3],
    dir: [f64; 3],
    t_min: f64,
    t_max: f64,
) -> Option<f64> {
    let (mut near, mut far) = (t_min, t_max);
    for i in 0..3 {
        let (d, p) = (dir[i], origin[i]);
        if d == 0.0 {
            if p < low[i] || p > high[i] {
                return None;
            }
            continue;
        }
        let (enter, leave) = if d < 0.0 {
            (high[i], low[i])
        } else {
            (low[i], high[i])
        };
        let t = (leave - p) / d;
        if t < near {
            return None;
        }
        if t <= far {
            far = t;
        }
        let t = (enter - p) / d;
        if t >= near {
            if t > far {
                return None;
            }
            near = t;
        }
    }
    let t = if near == t_min { far } else { near };
    (t < t_max).then_some(t)
}

/// A gate and the transform from the gated shape's space into the space
/// of the gate's aggregate (`None`: the same space).
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedGate {
    pub gate: Gate,
    pub to_local: Option<Transform>,
}

impl PlacedGate {
    #[inline]
    fn admits(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        // An affine map keeps the ray's parameter: no renormalising.
        let (origin, dir) = match &self.to_local {
            Some(t) => (t.apply_point(ray.origin), t.apply_vector(ray.dir)),
            None => (ray.origin, ray.dir),
        };
        match &self.gate {
            Gate::Box(b) => {
                let inv_dir = Vec3::new(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z);
                b.hit(origin, inv_dir, t_min, t_max).is_some()
            }
            Gate::GridMember(g) => {
                let f = |v: Vec3| [v.x as f64, v.y as f64, v.z as f64];
                g.admits(f(origin), f(dir), t_min as f64, t_max as f64)
            }
        }
    }
}

#[derive(Clone, Debug)]
pub struct GatedShape {
    shape: Shape,
    /// A ray must pass every one of these to hit.
    gates: Vec<PlacedGate>,
}

impl GatedShape {
    /// `shape` seen only through `gate`; a shape already gated keeps its own
    /// gates and adds this one.
    pub fn new(shape: Shape, gate: PlacedGate) -> GatedShape {
        match shape {
            Shape::Gated(inner) => {
                let mut gated = (*inner).clone();
                if !gated.gates.contains(&gate) {
                    gated.gates.push(gate);
                }
                gated
            }
            shape => GatedShape {
                shape,
                gates: vec![gate],
            },
        }
    }

    /// `shape` seen only through the box `gate`, in the shape's own space.
    pub fn through_box(shape: Shape, gate: Aabb) -> GatedShape {
        GatedShape::new(
            shape,
            PlacedGate {
                gate: Gate::Box(gate),
                to_local: None,
            },
        )
    }

    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    pub fn gates(&self) -> &[PlacedGate] {
        &self.gates
    }

    /// Whether the ray from `t_min` to `t_max` passes every gate.
    #[inline]
    fn admits(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.gates.iter().all(|gate| gate.admits(ray, t_min, t_max))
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
        Shape::Gated(std::sync::Arc::new(GatedShape::through_box(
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
        let twice = GatedShape::through_box(floor, Aabb::new(v(2.0, -1.0, -1.0), v(3.0, 1.0, 1.0)));
        assert_eq!(twice.gates().len(), 2);
        assert!(twice.bounds().is_none());
        // Through the first box only.
        let one = ray([0.5, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert!(twice.intersect(&one, 0.0, f32::INFINITY).is_none());
        // Through both.
        let both = ray([-0.5, 0.0, 0.0], [1.0, 0.0, -0.05]);
        assert!(twice.intersect(&both, 0.0, f32::INFINITY).is_some());
    }

    #[test]
    fn a_grid_admits_a_ray_whose_stretch_in_a_voxel_has_a_box_overlapping_the_member() {
        // A grid over [0, 4]³ and a member in [0.2, 0.8]³; the ray runs
        // along x + y = 3 at z = 0.5, never entering the member's box
        // (x + y ≤ 1.6 there). In one voxel, its stretch from (3, 0) to (0, 3) has the
        // box [0, 3]² around it, which overlaps the member's: Rayshade tests
        // the member (grid.c CheckVoxel). In a 4³ grid of unit voxels the
        // member is in voxel (0, 0, 0) alone, which the ray does not cross.
        let grid = Aabb::new(v(0.0, 0.0, 0.0), v(4.0, 4.0, 4.0));
        let member = Aabb::new(v(0.2, 0.2, 0.2), v(0.8, 0.8, 0.8));
        let diagonal = ray([3.5, -0.5, 0.5], [-1.0, 1.0, 0.0]);
        let gated = |gate: Gate| PlacedGate {
            gate,
            to_local: None,
        };
        let coarse = gated(Gate::GridMember(GridMember::new(grid, [1, 1, 1], member)));
        assert!(coarse.admits(&diagonal, 0.0, f32::INFINITY));
        // Not if the nearest hit so far is before the grid.
        assert!(!coarse.admits(&diagonal, 0.0, 0.4));
        let fine = gated(Gate::GridMember(GridMember::new(grid, [4, 4, 4], member)));
        assert!(!fine.admits(&diagonal, 0.0, f32::INFINITY));
        // A list's box gate takes the ray only through the box itself.
        assert!(!gated(Gate::Box(member)).admits(&diagonal, 0.0, f32::INFINITY));
        // Beside the member, the stretch's box misses the member's in z.
        let above = ray([3.5, 0.5, 2.5], [-1.0, 0.0, 0.0]);
        assert!(!coarse.admits(&above, 0.0, f32::INFINITY));
        // Through the member's box: every gate admits.
        let through = ray([3.5, 0.5, 0.5], [-1.0, 0.0, 0.0]);
        for gate in [coarse, fine, gated(Gate::Box(member))] {
            assert!(gate.admits(&through, 0.0, f32::INFINITY));
        }
    }

    #[test]
    fn a_gate_in_another_space_takes_the_ray_there() {
        // The gate's box is in a space moved by +10 in x from the plane's.
        let plane = Plane::new(v(0.0, 0.0, -1.0), Vec3::Z).unwrap();
        let gate = PlacedGate {
            gate: Gate::Box(Aabb::new(v(-1.0, -1.0, -1.0), v(1.0, 1.0, 1.0))),
            to_local: Some(Transform::translate(v(10.0, 0.0, 0.0))),
        };
        let floor = GatedShape::new(Shape::Plane(plane), gate);
        let down = |x: f32| ray([x, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert!(floor.intersect(&down(-10.0), 0.0, f32::INFINITY).is_some());
        assert!(floor.intersect(&down(0.0), 0.0, f32::INFINITY).is_none());
    }
}
