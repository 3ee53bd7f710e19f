//! A shape seen through an affine transform: the ray is carried into the shape's
//! own space, intersected there, and the hit carried back (Rayshade's
//! `RayTransform` and `NormalTransform`).
//!
//! Only shapes whose transform cannot be baked into their parameters exactly get
//! this wrapper (see [`super::place`]); untransformed shapes never pay for it.

use super::{HitGeometry, Shape, ShapeHit, Transform};
use crate::math::{Aabb, Ray, Vec3};

#[derive(Clone, Debug)]
pub struct TransformedShape {
    /// Object to world.
    to_world: Transform,
    /// World to object: rays go through this.
    to_object: Transform,
    shape: Shape,
    bounds: Option<Aabb>,
}

impl TransformedShape {
    /// `None` if the transform is singular.
    pub fn new(shape: Shape, to_world: Transform) -> Option<TransformedShape> {
        let to_object = to_world.inverse()?;
        let bounds = shape.bounds().map(|b| transform_bounds(&to_world, b));
        Some(TransformedShape {
            to_world,
            to_object,
            shape,
            bounds,
        })
    }

    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    pub fn to_world(&self) -> &Transform {
        &self.to_world
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        intersect_through(&self.shape, &self.to_object, ray, t_min, t_max)
    }

    pub fn hit_surface(&self, ray: &Ray, hit: &ShapeHit) -> (HitGeometry, Option<u32>) {
        hit_surface_through(&self.shape, &self.to_world, &self.to_object, ray, hit)
    }

    pub fn normal_and_material(&self, ray: &Ray, hit: &ShapeHit) -> (Vec3, Option<u32>) {
        normal_and_material_through(&self.shape, &self.to_object, ray, hit)
    }

    pub fn bounds(&self) -> Option<Aabb> {
        self.bounds
    }
}

/// The ray in object space with a unit direction, and the factor that turns
/// world distances into object distances.
#[inline]
fn object_ray(to_object: &Transform, ray: &Ray) -> (Ray, f32) {
    let dir = to_object.apply_vector(ray.dir);
    let scale = dir.length();
    let object_ray = Ray {
        origin: to_object.apply_point(ray.origin),
        dir: dir / scale,
        time: ray.time,
    };
    (object_ray, scale)
}

/// `shape`'s nearest hit in world distances, the ray carried into its space
/// by `to_object` (shared by fixed and moving transforms).
#[inline]
pub(super) fn intersect_through(
    shape: &Shape,
    to_object: &Transform,
    ray: &Ray,
    t_min: f32,
    t_max: f32,
) -> Option<ShapeHit> {
    let (object_ray, scale) = object_ray(to_object, ray);
    if scale == 0.0 || !scale.is_finite() {
        return None;
    }
    let hit = shape.intersect(&object_ray, t_min * scale, t_max * scale)?;
    let t = hit.t / scale;
    // Rounding of the rescaling must not move the hit out of the interval.
    (t > t_min && t < t_max).then_some(ShapeHit { t, ..hit })
}

/// The object-space ray and hit of a hit of [`intersect_through`].
#[inline]
fn object_ray_and_hit(to_object: &Transform, ray: &Ray, hit: &ShapeHit) -> (Ray, ShapeHit) {
    let (object_ray, scale) = object_ray(to_object, ray);
    let object_hit = ShapeHit {
        t: hit.t * scale,
        ..*hit
    };
    (object_ray, object_hit)
}

/// An object-space normal in world space (normals go through the inverse
/// transpose).
#[inline]
fn world_normal(to_object: &Transform, n: Vec3) -> Vec3 {
    to_object.apply_transpose(n).try_normalize().unwrap_or(n)
}

/// The surface at a hit of [`intersect_through`], carried back to world space.
pub(super) fn hit_surface_through(
    shape: &Shape,
    to_world: &Transform,
    to_object: &Transform,
    ray: &Ray,
    hit: &ShapeHit,
) -> (HitGeometry, Option<u32>) {
    let (object_ray, object_hit) = object_ray_and_hit(to_object, ray, hit);
    let (g, material) = shape.hit_surface(&object_ray, &object_hit);
    let normal = |n: Vec3| world_normal(to_object, n);
    let geometry = HitGeometry {
        point: to_world.apply_point(g.point),
        geometric_normal: normal(g.geometric_normal),
        shading_normal: normal(g.shading_normal),
        uv: g.uv,
        dpdu: to_world.apply_vector(g.dpdu),
        dpdv: to_world.apply_vector(g.dpdv),
    };
    (geometry, material)
}

/// The geometric normal and material of [`hit_surface_through`], without
/// the rest.
pub(super) fn normal_and_material_through(
    shape: &Shape,
    to_object: &Transform,
    ray: &Ray,
    hit: &ShapeHit,
) -> (Vec3, Option<u32>) {
    let (object_ray, object_hit) = object_ray_and_hit(to_object, ray, hit);
    let (normal, material) = shape.normal_and_material(&object_ray, &object_hit);
    (world_normal(to_object, normal), material)
}

/// The box around the eight transformed corners of `b`.
pub fn transform_bounds(t: &Transform, b: Aabb) -> Aabb {
    let mut out = Aabb::EMPTY;
    for corner in 0..8 {
        let p = Vec3::new(
            if corner & 1 == 0 { b.min.x } else { b.max.x },
            if corner & 2 == 0 { b.min.y } else { b.max.y },
            if corner & 4 == 0 { b.min.z } else { b.max.z },
        );
        out = out.grow(t.apply_point(p));
    }
    super::pad_bounds(out)
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::{AxisBox, Sphere};
    use super::*;

    fn sphere() -> Shape {
        Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0).unwrap())
    }

    #[test]
    fn scaled_sphere_is_an_ellipsoid() {
        // Semi-axes 3, 1, 1.
        let t = Transform::scale(v(3.0, 1.0, 1.0));
        let e = TransformedShape::new(sphere(), t).unwrap();
        let along_x = ray([10.0, 0.0, 0.0], [-1.0, 0.0, 0.0]);
        assert_close(
            e.intersect(&along_x, 0.0, f32::INFINITY).unwrap().t,
            7.0,
            1e-5,
        );
        let along_y = ray([0.0, 10.0, 0.0], [0.0, -1.0, 0.0]);
        assert_close(
            e.intersect(&along_y, 0.0, f32::INFINITY).unwrap().t,
            9.0,
            1e-5,
        );
        assert!(e
            .intersect(&ray([0.0, 1.1, 5.0], [0.0, 0.0, -1.0]), 0.0, f32::INFINITY)
            .is_none());
        let b = e.bounds().unwrap();
        assert_close(b.max.x, 3.0, 1e-4);
        assert_close(b.max.y, 1.0, 1e-4);
    }

    #[test]
    fn ellipsoid_normals_are_perpendicular_to_the_surface() {
        // Finite differences: points of the surface near the hit lie in the plane
        // perpendicular to the normal, to first order.
        let t = Transform::scale(v(3.0, 1.0, 0.5))
            .then(&Transform::rotate(v(1.0, 1.0, 0.0), 40.0).unwrap());
        let e = TransformedShape::new(sphere(), t).unwrap();
        let surface_point = |theta: f32, phi: f32| {
            t.apply_point(Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ))
        };
        for (theta, phi) in [(0.7f32, 0.3f32), (1.9, 2.5), (1.2, -1.0)] {
            let target = surface_point(theta, phi);
            let origin = target * 3.0 + v(0.1, 0.2, 0.3);
            let r = Ray::new(origin, (target - origin).normalize());
            let hit = e.intersect(&r, 0.0, f32::INFINITY).unwrap();
            let (g, _) = e.hit_surface(&r, &hit);
            assert_vec_close(g.point, target, 1e-3);
            let h = 1e-3;
            let d_theta = surface_point(theta + h, phi) - surface_point(theta - h, phi);
            let d_phi = surface_point(theta, phi + h) - surface_point(theta, phi - h);
            assert!(g.geometric_normal.dot(d_theta.normalize()).abs() < 2e-3);
            assert!(g.geometric_normal.dot(d_phi.normalize()).abs() < 2e-3);
            // Outward: away from the centre.
            assert!(g.geometric_normal.dot(g.point) > 0.0);
        }
    }

    #[test]
    fn rotated_box_silhouette_matches_the_projection() {
        // The unit cube [-1,1]^3 turned 45° about z: seen along -y, its shadow
        // on the x axis reaches ±√2; along x it spans ±√2 at z = 0, edges at |z| ≤ 1.
        let cube = Shape::Box(AxisBox::new(v(-1.0, -1.0, -1.0), v(1.0, 1.0, 1.0)).unwrap());
        let t = Transform::rotate(Vec3::Z, 45.0).unwrap();
        let turned = TransformedShape::new(cube, t).unwrap();
        let half_width = 2.0f32.sqrt();
        for i in 0..=40 {
            let x = -2.0 + 0.1 * i as f32;
            for z in [-1.2f32, -0.9, 0.0, 0.9, 1.2] {
                let r = ray([x, -10.0, z], [0.0, 1.0, 0.0]);
                let hit = turned.intersect(&r, 0.0, f32::INFINITY);
                let inside = x.abs() < half_width - 1e-3 && z.abs() < 1.0;
                let outside = x.abs() > half_width + 1e-3 || z.abs() > 1.0;
                if inside {
                    let hit = hit.expect("inside the silhouette");
                    // The near faces are at y = -(√2 - |x|).
                    assert_close(hit.t, 10.0 - (half_width - x.abs()), 1e-4);
                    let (g, _) = turned.hit_surface(&r, &hit);
                    let expected = if x < 0.0 {
                        v(-1.0, -1.0, 0.0)
                    } else {
                        v(1.0, -1.0, 0.0)
                    };
                    if x.abs() > 1e-3 {
                        assert_vec_close(g.geometric_normal, expected.normalize(), 1e-4);
                    }
                } else if outside {
                    assert!(hit.is_none(), "x = {x}, z = {z}");
                }
            }
        }
    }

    #[test]
    fn singular_transforms_are_rejected() {
        assert!(TransformedShape::new(sphere(), Transform::scale(v(1.0, 0.0, 1.0))).is_none());
    }

    #[test]
    fn interval_is_in_world_distances() {
        let e = TransformedShape::new(sphere(), Transform::scale(Vec3::splat(2.0))).unwrap();
        let r = ray([0.0, 0.0, 10.0], [0.0, 0.0, -1.0]);
        assert!(e.intersect(&r, 0.0, 7.9).is_none());
        assert_close(e.intersect(&r, 0.0, 8.1).unwrap().t, 8.0, 1e-5);
        // Past the near side, the far side at 12.
        assert_close(e.intersect(&r, 8.5, f32::INFINITY).unwrap().t, 12.0, 1e-5);
    }
}
