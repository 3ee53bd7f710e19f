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
    /// Every part is a closed solid ([`Shape::is_closed_solid`]), or the
    /// parts close one together ([`is_capped_cone`]).
    parts_closed: bool,
}

impl Group {
    /// Parts and their materials; at least one part.
    pub fn new(parts: Vec<Shape>, materials: Vec<u32>) -> Group {
        assert_eq!(parts.len(), materials.len());
        assert!(!parts.is_empty(), "a group has parts");
        let bounded = parts.iter().all(|p| p.bounds().is_some());
        let parts_closed = parts.iter().all(Shape::is_closed_solid) || is_capped_cone(&parts);
        let parts = Accelerator::new(parts);
        let bounds = bounded.then(|| parts.bounds());
        Group {
            part_bits: super::part_bits(materials.len()),
            parts,
            materials,
            bounds,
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

/// A cone or cylinder closed by a disc over each end of non-zero radius,
/// each as wide as its end and facing out of the cone, all under the same
/// transform: the closed "cone" real files write (`cone` and two `disc`s in a
/// list). A ray inside it leaves through its next crossing, the discs'
/// normals saying so as Rayshade's `PrimEnter` reads them, so a CSG walk
/// treats it as a solid and its hits there lie in its box. (A disc wider than
/// its end, or facing into the cone, leaves it open.)
fn is_capped_cone(parts: &[Shape]) -> bool {
    // The same transform around every part (a list under an uneven scale):
    // judged inside it.
    if let Some(Shape::Transformed(first)) = parts.first() {
        let inner: Option<Vec<Shape>> = parts
            .iter()
            .map(|p| match p {
                Shape::Transformed(t) if t.to_world() == first.to_world() => {
                    Some(t.shape().clone())
                }
                _ => None,
            })
            .collect();
        return inner.is_some_and(|inner| is_capped_cone(&inner));
    }
    let mut cones = parts.iter().filter_map(|p| match p {
        Shape::Cone(c) => Some(c),
        _ => None,
    });
    let (Some(cone), None) = (cones.next(), cones.next()) else {
        return false;
    };
    let Some((ends, axis)) = cone.ends() else {
        return false;
    };
    let mut discs: Vec<&super::Disc> = Vec::new();
    for part in parts {
        match part {
            Shape::Cone(_) => {}
            Shape::Disc(d) => discs.push(d),
            _ => return false,
        }
    }
    // Printed coordinates agree to their digits: a millionth of the cone's size.
    let size = (ends[1].0 - ends[0].0).length() + ends[0].1.max(ends[1].1);
    let near = |a: f32, b: f32| (a - b).abs() <= 1e-6 * size;
    let caps_end = |d: &super::Disc, (center, radius): (Vec3, f32), outward: f32| {
        (d.center() - center).length() <= 1e-6 * size
            && near(d.radius(), radius)
            && d.normal().dot(axis) * outward > 1.0 - 1e-6
    };
    let open_ends: Vec<_> = ends
        .into_iter()
        .zip([-1.0, 1.0])
        .filter(|((_, radius), _)| *radius > 0.0)
        .collect();
    discs.len() == open_ends.len()
        && open_ends
            .iter()
            .all(|&(end, outward)| discs.iter().any(|d| caps_end(d, end, outward)))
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

    fn capped(cone: (f32, f32), caps: &[(f32, f32, f32)]) -> Vec<Shape> {
        // A cone along z from z = -1 (radius cone.0) to z = 1 (radius
        // cone.1); each cap (z, radius, normal z).
        let mut parts = vec![Shape::Cone(Box::new(
            super::super::Cone::new(cone.0, v(0.0, 0.0, -1.0), cone.1, v(0.0, 0.0, 1.0)).unwrap(),
        ))];
        for &(z, r, nz) in caps {
            parts.push(Shape::Disc(
                super::super::Disc::new(v(0.0, 0.0, z), v(0.0, 0.0, nz), r).unwrap(),
            ));
        }
        parts
    }

    #[test]
    fn a_cone_capped_by_discs_facing_out_is_closed() {
        let closed = |parts: Vec<Shape>| {
            let n = parts.len();
            Group::new(parts, vec![0; n]).parts_closed()
        };
        // As csg-closed-lists writes them: a cylinder and a cone (wide end
        // first, which the cone swaps) with a cap on each end, in any order.
        assert!(closed(capped(
            (1.2, 1.2),
            &[(1.0, 1.2, 1.0), (-1.0, 1.2, -1.0)]
        )));
        assert!(closed(capped(
            (0.8, 0.3),
            &[(1.0, 0.3, 1.0), (-1.0, 0.8, -1.0)]
        )));
        // A pointed cone needs one cap, at its base.
        assert!(closed(capped((0.8, 0.0), &[(-1.0, 0.8, -1.0)])));
        // Open: a cap missing, facing into the cone, wider or narrower than
        // its end, off its end, two caps on one end.
        for caps in [
            &[(1.0, 1.2, 1.0)][..],
            &[(1.0, 1.2, -1.0), (-1.0, 1.2, -1.0)],
            &[(1.0, 1.5, 1.0), (-1.0, 1.2, -1.0)],
            &[(1.0, 1.0, 1.0), (-1.0, 1.2, -1.0)],
            &[(0.9, 1.2, 1.0), (-1.0, 1.2, -1.0)],
            &[(1.0, 1.2, 1.0), (1.0, 1.2, 1.0)],
        ] {
            assert!(!closed(capped((1.2, 1.2), caps)), "{caps:?}");
        }
        // The same under one transform (a list under an uneven scale), and
        // not under two.
        let stretch = Transform::scale(Vec3::new(1.0, 2.0, 0.5));
        let other = Transform::scale(Vec3::new(1.0, 2.0, 0.6));
        let parts = capped((1.2, 1.2), &[(1.0, 1.2, 1.0), (-1.0, 1.2, -1.0)]);
        let moved = |ts: [&Transform; 3]| -> Vec<Shape> {
            parts
                .iter()
                .zip(ts)
                .map(|(p, t)| super::super::wrap(p.clone(), t).unwrap())
                .collect()
        };
        assert!(closed(moved([&stretch; 3])));
        assert!(!closed(moved([&stretch, &stretch, &other])));
    }
}
