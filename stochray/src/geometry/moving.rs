//! A shape whose transform changes while the shutter is open (motion blur).
//!
//! The builder samples the object's animated transform at
//! [`MOTION_SEGMENTS`]` + 1` evenly spaced times of the shutter interval; a ray
//! at time `t` sees the object through the component-wise linear interpolation
//! of the two keys around `t`, inverted for that ray (a 3×3 inverse: no
//! allocation, no call through a pointer).
//!
//! Error of the table: translations linear in time (`linear`, `time × k`) are
//! reproduced exactly. A rotation by Δθ per segment is replaced by the chord
//! between its keys, off the true arc by at most `1 − cos(Δθ/2) ≈ Δθ²/8` of
//! the radius: for a whole turn during the shutter, Δθ = 2π/64 and the error is
//! 1.2·10⁻³ of the distance from the axis. Other non-linear motion is followed
//! to second order in the same way.
//!
//! Bounds: every interpolated transform maps a point `p` to a convex
//! combination of its images under the two neighbouring keys, so the union
//! of the boxes around the shape at each key contains the shape at every time.

use super::transformed::{
    hit_surface_through, intersect_through, normal_and_material_through, transform_bounds,
};
use super::{HitGeometry, Shape, ShapeHit, Transform};
use crate::math::{Aabb, Ray, Vec3};

/// Linear segments of the keyframe table over one shutter interval.
pub const MOTION_SEGMENTS: usize = 64;

#[derive(Clone, Debug)]
pub struct MovingShape {
    shape: Shape,
    /// The time of the first key (the shutter opens).
    open: f32,
    /// Segments per unit of time.
    segments_per_time: f32,
    /// Object to world at evenly spaced times; at least two.
    keys: Box<[Transform]>,
    /// World to object when the shutter opens (`keys[0]` inverted).
    open_to_object: Transform,
    bounds: Option<Aabb>,
}

impl MovingShape {
    /// `keys[i]` is the object-to-world transform at
    /// `open + shutter × i / (keys.len() − 1)`. `None` if there are fewer than
    /// two keys, the shutter is not positive, or some key is singular.
    pub fn new(shape: Shape, open: f32, shutter: f32, keys: Vec<Transform>) -> Option<MovingShape> {
        if keys.len() < 2 || !(shutter > 0.0 && shutter.is_finite()) {
            return None;
        }
        if keys.iter().any(|k| k.inverse().is_none()) {
            return None;
        }
        let open_to_object = keys[0].inverse()?;
        let bounds = shape.bounds().map(|b| {
            keys.iter()
                .fold(Aabb::EMPTY, |acc, k| acc.union(transform_bounds(k, b)))
        });
        Some(MovingShape {
            open,
            segments_per_time: (keys.len() - 1) as f32 / shutter,
            open_to_object,
            keys: keys.into_boxed_slice(),
            shape,
            bounds,
        })
    }

    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// Object to world at `time` (clamped to the shutter interval).
    #[inline]
    pub fn to_world_at(&self, time: f32) -> Transform {
        let last = self.keys.len() - 1;
        let position = ((time - self.open) * self.segments_per_time).clamp(0.0, last as f32);
        // NaN times clamp to NaN; `as` turns them into segment 0.
        let segment = (position as usize).min(last - 1);
        let f = position - segment as f32;
        self.keys[segment].lerp(&self.keys[segment + 1], f)
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let to_object = self.to_world_at(ray.time).inverse()?;
        intersect_through(&self.shape, &to_object, ray, t_min, t_max)
    }

    pub fn hit_surface(&self, ray: &Ray, hit: &ShapeHit) -> (HitGeometry, Option<u32>) {
        let to_world = self.to_world_at(ray.time);
        // Keys are invertible, and so (checked per ray in `intersect`) is the
        // blend that produced this hit.
        let to_object = to_world.inverse().unwrap_or(Transform::IDENTITY);
        hit_surface_through(&self.shape, &to_world, &to_object, ray, hit)
    }

    pub fn normal_and_material(&self, ray: &Ray, hit: &ShapeHit) -> (Vec3, Option<u32>) {
        let to_object = self
            .to_world_at(ray.time)
            .inverse()
            .unwrap_or(Transform::IDENTITY);
        normal_and_material_through(&self.shape, &to_object, ray, hit)
    }

    pub fn bounds(&self) -> Option<Aabb> {
        self.bounds
    }

    /// The box around `b`, a box in the shape's own space, at every key.
    pub fn swept_bounds(&self, b: Aabb) -> Aabb {
        self.keys
            .iter()
            .fold(Aabb::EMPTY, |acc, k| acc.union(transform_bounds(k, b)))
    }

    /// `(to_rest, from_rest)`: world at `time` → world when the shutter
    /// opens (T_open ∘ T_time⁻¹), and its inverse. A hit at `time` carried by
    /// `to_rest` lands on the same point of the object, where the object is
    /// placed at the opening — where the textures inside it were placed.
    /// `None` when the object is where it was at the opening (no work).
    #[inline]
    pub fn rest_placement(&self, time: f32) -> Option<(Transform, Transform)> {
        let to_world = self.to_world_at(time);
        if to_world == self.keys[0] {
            return None;
        }
        let to_object = to_world.inverse()?;
        Some((
            to_object.then(&self.keys[0]),
            self.open_to_object.then(&to_world),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::Sphere;
    use super::*;
    use crate::math::Vec3;

    fn unit_sphere() -> Shape {
        Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0).unwrap())
    }

    /// A sphere moving from x = 0 at time 2 to x = 4 at time 3.
    fn sliding() -> MovingShape {
        let keys = (0..=MOTION_SEGMENTS)
            .map(|i| Transform::translate(v(4.0 * i as f32 / MOTION_SEGMENTS as f32, 0.0, 0.0)))
            .collect();
        MovingShape::new(unit_sphere(), 2.0, 1.0, keys).unwrap()
    }

    fn ray_at(origin: [f32; 3], dir: [f32; 3], time: f32) -> Ray {
        Ray {
            time,
            ..ray(origin, dir)
        }
    }

    #[test]
    fn rays_see_the_shape_where_it_is_at_their_time() {
        let s = sliding();
        for (time, centre) in [
            (2.0, 0.0),
            (2.25, 1.0),
            (2.5, 2.0),
            (2.99, 3.96),
            (3.0, 4.0),
        ] {
            let r = ray_at([centre, 0.0, 10.0], [0.0, 0.0, -1.0], time);
            let hit = s.intersect(&r, 0.0, f32::INFINITY).expect("hit");
            assert_close(hit.t, 9.0, 1e-4);
            let (g, _) = s.hit_surface(&r, &hit);
            assert_vec_close(g.point, v(centre, 0.0, 1.0), 1e-4);
            assert_vec_close(g.geometric_normal, Vec3::Z, 1e-4);
            // 1.5 to the side of the centre misses.
            let beside = ray_at([centre + 1.5, 0.0, 10.0], [0.0, 0.0, -1.0], time);
            assert!(s.intersect(&beside, 0.0, f32::INFINITY).is_none());
        }
        // Times outside the shutter hold the ends.
        let before = ray_at([0.0, 0.0, 10.0], [0.0, 0.0, -1.0], -5.0);
        assert!(s.intersect(&before, 0.0, f32::INFINITY).is_some());
        let after = ray_at([4.0, 0.0, 10.0], [0.0, 0.0, -1.0], 99.0);
        assert!(s.intersect(&after, 0.0, f32::INFINITY).is_some());
    }

    #[test]
    fn bounds_cover_the_whole_sweep() {
        let b = sliding().bounds().unwrap();
        assert_close(b.min.x, -1.0, 1e-4);
        assert_close(b.max.x, 5.0, 1e-4);
        assert_close(b.max.y, 1.0, 1e-4);
        // A spinning box: at every time its corners stay inside the bounds.
        let cube =
            Shape::Box(super::super::AxisBox::new(v(0.5, -0.5, -0.5), v(2.0, 0.5, 0.5)).unwrap());
        let keys: Vec<Transform> = (0..=MOTION_SEGMENTS)
            .map(|i| Transform::rotate(Vec3::Z, 180.0 * i as f32 / MOTION_SEGMENTS as f32).unwrap())
            .collect();
        let spin = MovingShape::new(cube, 0.0, 1.0, keys).unwrap();
        let b = spin.bounds().unwrap();
        for k in 0..=200 {
            let m = spin.to_world_at(k as f32 / 200.0);
            for corner in [v(2.0, 0.5, 0.5), v(2.0, -0.5, -0.5), v(0.5, 0.5, 0.5)] {
                let p = m.apply_point(corner);
                assert!(p.x >= b.min.x && p.x <= b.max.x && p.y >= b.min.y && p.y <= b.max.y);
            }
        }
    }

    #[test]
    fn interpolated_rotation_stays_near_the_arc() {
        // Half a turn over the shutter: 64 chords, each off the arc by at most
        // 1 - cos(π/128) of the radius.
        let keys: Vec<Transform> = (0..=MOTION_SEGMENTS)
            .map(|i| Transform::rotate(Vec3::Z, 180.0 * i as f32 / MOTION_SEGMENTS as f32).unwrap())
            .collect();
        let spin = MovingShape::new(unit_sphere(), 0.0, 1.0, keys).unwrap();
        let bound = 1.0 - (std::f32::consts::PI / 128.0).cos();
        let mut worst = 0.0f32;
        for k in 0..=1000 {
            let t = k as f32 / 1000.0;
            let p = spin.to_world_at(t).apply_point(v(2.0, 0.0, 0.0));
            let exact = Transform::rotate(Vec3::Z, 180.0 * t)
                .unwrap()
                .apply_point(v(2.0, 0.0, 0.0));
            worst = worst.max((p - exact).length() / 2.0);
        }
        assert!(worst <= bound * 1.01 + 1e-6, "worst {worst} > {bound}");
        assert!(worst > bound * 0.5, "the table is interpolated ({worst})");
    }

    #[test]
    fn rest_placement_carries_a_hit_back_to_the_same_object_point_at_the_opening() {
        let s = sliding();
        assert_eq!(s.rest_placement(2.0), None);
        // Object point (0.6, 0.8, 0) of the unit sphere: at time 2.5 the sphere
        // is centred at x = 2, at the opening at x = 0.
        let (to_rest, from_rest) = s.rest_placement(2.5).expect("moved");
        assert_vec_close(
            to_rest.apply_point(v(2.6, 0.8, 0.0)),
            v(0.6, 0.8, 0.0),
            1e-5,
        );
        assert_vec_close(
            from_rest.apply_point(v(0.6, 0.8, 0.0)),
            v(2.6, 0.8, 0.0),
            1e-5,
        );
        assert_vec_close(
            to_rest.apply_vector(v(0.0, 1.0, 0.0)),
            v(0.0, 1.0, 0.0),
            1e-6,
        );
        // A quarter turn about z over the shutter.
        let keys: Vec<Transform> = (0..=MOTION_SEGMENTS)
            .map(|i| Transform::rotate(Vec3::Z, 90.0 * i as f32 / MOTION_SEGMENTS as f32).unwrap())
            .collect();
        let spin = MovingShape::new(unit_sphere(), 0.0, 1.0, keys).unwrap();
        let (to_rest, from_rest) = spin.rest_placement(1.0).expect("turned");
        // Object point +x is at world +y at the end; back at the opening, +x.
        assert_vec_close(
            to_rest.apply_point(v(0.0, 1.0, 0.0)),
            v(1.0, 0.0, 0.0),
            1e-5,
        );
        assert_vec_close(
            from_rest.apply_point(v(1.0, 0.0, 0.0)),
            v(0.0, 1.0, 0.0),
            1e-5,
        );
    }

    #[test]
    fn invalid_tables_are_rejected() {
        let one = vec![Transform::IDENTITY];
        assert!(MovingShape::new(unit_sphere(), 0.0, 1.0, one).is_none());
        let two = vec![Transform::IDENTITY, Transform::IDENTITY];
        assert!(MovingShape::new(unit_sphere(), 0.0, 0.0, two.clone()).is_none());
        let flat = vec![Transform::IDENTITY, Transform::scale(v(1.0, 0.0, 1.0))];
        assert!(MovingShape::new(unit_sphere(), 0.0, 1.0, flat).is_none());
        assert!(MovingShape::new(unit_sphere(), 0.0, 1.0, two).is_some());
    }
}
