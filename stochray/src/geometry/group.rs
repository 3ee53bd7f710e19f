//! A group of shapes with its own BVH: the shared body of a named object that
//! several instances place with their own transforms, and the operands of CSG.
//!
//! Each part carries the material the builder gave it, so a hit reports the
//! surface of the part that was hit.

use super::{HitGeometry, Shape, ShapeHit, TieClass};
use crate::accel::Accelerator;
use crate::math::{Aabb, Ray, Vec3};

#[derive(Debug)]
pub struct Group {
    parts: Accelerator,
    /// `materials[i]`: the material of part `i`.
    materials: Vec<u32>,
    /// Bits a part number takes in a [`super::HitPath`].
    part_bits: u32,
    bounds: Option<Aabb>,
    /// [`Shape::rayshade_box`]: the box of the bounded parts.
    rayshade_box: Aabb,
    /// Every part is a closed solid ([`Shape::is_closed_solid`]).
    parts_closed: bool,
}

impl Group {
    /// Parts and their materials; at least one part.
    pub fn new(parts: Vec<Shape>, materials: Vec<u32>) -> Group {
        assert_eq!(parts.len(), materials.len());
        assert!(!parts.is_empty(), "a group has parts");
        let bounded = parts.iter().all(|p| p.bounds().is_some());
        let rayshade_box = parts
            .iter()
            .map(Shape::rayshade_box)
            .filter(super::rayshade_bounded)
            .fold(Aabb::EMPTY, Aabb::union);
        let parts_closed = parts.iter().all(Shape::is_closed_solid);
        let parts = Accelerator::new(parts);
        let bounds = bounded.then(|| parts.bounds());
        Group {
            part_bits: super::part_bits(materials.len()),
            parts,
            materials,
            bounds,
            rayshade_box,
            parts_closed,
        }
    }

    /// The nearest part's hit, with the part added to its path.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let (id, hit) = self.parts.closest_hit(ray, t_min, t_max)?;
        Some(ShapeHit {
            path: hit.path.push(id, self.part_bits),
            ..hit
        })
    }

    /// [`Shape::tie_class`] of the part hit ([`TieClass::Curved`], the
    /// nearer wins, for a hit whose path was lost).
    pub fn tie_class(&self, hit: &ShapeHit) -> TieClass {
        match hit.path.pop(self.part_bits) {
            Some((id, path)) => {
                self.parts.shapes()[id as usize].tie_class(&ShapeHit { path, ..*hit })
            }
            None => TieClass::Curved,
        }
    }

    pub fn hit_surface(&self, ray: &Ray, hit: &ShapeHit) -> (HitGeometry, Option<u32>) {
        let (id, part_hit) = match hit.path.pop(self.part_bits) {
            Some((id, path)) => (id, ShapeHit { path, ..*hit }),
            None => match self.search_near(ray, hit.t) {
                Some(found) => found,
                None => return (HitGeometry::facing(ray, hit.t), None),
            },
        };
        let part = &self.parts.shapes()[id as usize];
        let (geometry, inner) = part.hit_surface(ray, &part_hit);
        (geometry, Some(inner.unwrap_or(self.materials[id as usize])))
    }

    /// [`Shape::normal_and_material`] of the part hit.
    pub fn normal_and_material(&self, ray: &Ray, hit: &ShapeHit) -> (Vec3, Option<u32>) {
        let Some((id, path)) = hit.path.pop(self.part_bits) else {
            let (geometry, material) = self.hit_surface(ray, hit);
            return (geometry.geometric_normal, material);
        };
        let part = &self.parts.shapes()[id as usize];
        let (normal, inner) = part.normal_and_material(ray, &ShapeHit { path, ..*hit });
        (normal, Some(inner.unwrap_or(self.materials[id as usize])))
    }

    /// The part nearest to distance `t` along the ray, for a hit whose path
    /// was lost (see [`super::HitPath`]): the closest hit from just before `t`.
    fn search_near(&self, ray: &Ray, t: f32) -> Option<(u32, ShapeHit)> {
        let before = t * (1.0 - 1e-4);
        self.parts
            .closest_hit(ray, before, f32::INFINITY)
            .or_else(|| self.parts.closest_hit(ray, 0.0, f32::INFINITY))
    }

    pub fn bounds(&self) -> Option<Aabb> {
        self.bounds
    }

    pub fn rayshade_box(&self) -> Aabb {
        self.rayshade_box
    }

    pub fn parts_closed(&self) -> bool {
        self.parts_closed
    }

    pub fn materials(&self) -> &[u32] {
        &self.materials
    }

    /// The parts, numbered as hit paths number them.
    pub fn parts(&self) -> &[Shape] {
        self.parts.shapes()
    }

    /// Bits a part number takes in a hit path.
    pub fn part_bits(&self) -> u32 {
        self.part_bits
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::{Sphere, Transform};
    use super::*;
    use std::sync::Arc;

    fn sphere(x: f32) -> Shape {
        Shape::Sphere(Sphere::new(v(x, 0.0, 0.0), 1.0).unwrap())
    }

    #[test]
    fn reports_the_material_of_the_part_hit() {
        let g = Group::new(vec![sphere(-3.0), sphere(3.0)], vec![7, 9]);
        for (x, material) in [(-3.0, 7), (3.0, 9)] {
            let r = ray([x, -10.0, 0.0], [0.0, 1.0, 0.0]);
            let hit = g.intersect(&r, 0.0, f32::INFINITY).unwrap();
            assert_close(hit.t, 9.0, 1e-5);
            let (geometry, m) = g.hit_surface(&r, &hit);
            assert_eq!(m, Some(material));
            assert_vec_close(geometry.geometric_normal, v(0.0, -1.0, 0.0), 1e-5);
        }
        assert!(g
            .intersect(&ray([0.0, -10.0, 0.0], [0.0, 1.0, 0.0]), 0.0, f32::INFINITY)
            .is_none());
    }

    #[test]
    fn instances_share_one_group_and_land_where_placed() {
        let body = Arc::new(Group::new(vec![sphere(0.0), sphere(3.0)], vec![0, 1]));
        let place = |offset: f32| {
            super::super::wrap(
                Shape::Group(body.clone()),
                &Transform::translate(v(0.0, 0.0, offset)),
            )
            .unwrap()
        };
        let (low, high) = (place(-5.0), place(5.0));
        let down = |x: f32, z: f32| ray([x, -10.0, z], [0.0, 1.0, 0.0]);
        assert!(low
            .intersect(&down(3.0, -5.0), 0.0, f32::INFINITY)
            .is_some());
        assert!(low.intersect(&down(3.0, 5.0), 0.0, f32::INFINITY).is_none());
        let r = down(3.0, 5.0);
        let hit = high.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let (g, m) = high.hit_surface(&r, &hit);
        assert_eq!(m, Some(1));
        assert_vec_close(g.point, v(3.0, -1.0, 5.0), 1e-4);
        assert_eq!(Arc::strong_count(&body), 3);
    }
}
