//! The accelerator must answer exactly as testing every shape would.

use proptest::prelude::*;

use super::bvh::MAX_LEAF_SIZE;
use super::*;
use crate::geometry::{AxisBox, Disc, Plane, Polygon, Sphere, Triangle};
use crate::math::Vec3;

/// SplitMix64: a small deterministic generator for the large fixed tests.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        let unit = (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * unit
    }

    fn point(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(
            self.uniform(lo, hi),
            self.uniform(lo, hi),
            self.uniform(lo, hi),
        )
    }
}

fn brute_closest(shapes: &[Shape], ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
    shapes
        .iter()
        .filter_map(|s| s.intersect(ray, t_min, t_max))
        .map(|h| h.t)
        .min_by(f32::total_cmp)
}

fn brute_any(
    shapes: &[Shape],
    ray: &Ray,
    t_min: f32,
    t_max: f32,
    accept: impl Fn(u32) -> bool,
) -> bool {
    shapes
        .iter()
        .enumerate()
        .any(|(i, s)| s.intersect(ray, t_min, t_max).is_some() && accept(i as u32))
}

fn contains(outer: &Aabb, inner: &Aabb) -> bool {
    outer.min.x <= inner.min.x
        && outer.min.y <= inner.min.y
        && outer.min.z <= inner.min.z
        && outer.max.x >= inner.max.x
        && outer.max.y >= inner.max.y
        && outer.max.z >= inner.max.z
}

/// Checks the tree's invariants and returns its depth (root = 0).
fn validate(acc: &Accelerator) -> usize {
    let bounded: Vec<u32> = (0..acc.shapes.len() as u32)
        .filter(|&i| acc.shapes[i as usize].bounds().is_some())
        .collect();
    let mut ids = acc.ordered_ids.clone();
    ids.sort_unstable();
    assert_eq!(
        ids, bounded,
        "every bounded shape exactly once in the leaves"
    );
    for (k, &id) in acc.ordered_ids.iter().enumerate() {
        assert_eq!(acc.ordered[k].bounds(), acc.shapes[id as usize].bounds());
    }
    assert_eq!(acc.tree.nodes.is_empty(), bounded.is_empty());
    if acc.tree.nodes.is_empty() {
        return 0;
    }
    let root_bounds = acc.tree.nodes[0]
        .used_slots()
        .fold(Aabb::EMPTY, |b, (child, _)| b.union(child));
    assert!(contains(&root_bounds, &acc.bounds));
    let mut covered = vec![false; acc.ordered.len()];
    let mut visited = vec![false; acc.tree.nodes.len()];
    let depth = walk(acc, 0, &root_bounds, 0, &mut covered, &mut visited);
    assert!(
        covered.iter().all(|&c| c),
        "leaves cover the primitive list"
    );
    assert!(visited.iter().all(|&v| v), "every node is reachable");
    assert!(depth < bvh::MAX_DEPTH, "depth {depth}");
    depth
}

/// Checks the subtree of wide node `index`, reached through boxes whose
/// common part is `bounds` (every primitive below must lie in all the boxes
/// on its way: the quantised boxes of a node's children may stick out of the
/// box its parent holds for it, never out of their own primitives); returns
/// its depth.
fn walk(
    acc: &Accelerator,
    index: usize,
    bounds: &Aabb,
    depth: usize,
    covered: &mut [bool],
    visited: &mut [bool],
) -> usize {
    assert!(!visited[index], "a node reached twice");
    visited[index] = true;
    let node = &acc.tree.nodes[index];
    assert!(node.used_slots().count() >= 1);
    let mut deepest = depth;
    for (child_bounds, child) in node.used_slots() {
        let child_bounds = Aabb {
            min: child_bounds.min.max(bounds.min),
            max: child_bounds.max.min(bounds.max),
        };
        match wide::leaf_range(child) {
            Some(leaf) => {
                assert!(leaf.len() <= MAX_LEAF_SIZE, "leaf of {}", leaf.len());
                for (seen, shape) in covered[leaf.clone()].iter_mut().zip(&acc.ordered[leaf]) {
                    assert!(!*seen, "a primitive in two leaves");
                    *seen = true;
                    assert!(contains(&child_bounds, &shape.bounds().unwrap()));
                }
            }
            None => {
                let child = child as usize;
                assert!(child > index && child < acc.tree.nodes.len());
                let below = walk(acc, child, &child_bounds, depth + 1, covered, visited);
                deepest = deepest.max(below);
            }
        }
    }
    deepest
}

/// Compares every query against brute force for one ray, with the box test
/// the CPU runs and with the plain loop.
fn check_ray(acc: &Accelerator, ray: &Ray, t_min: f32, t_max: f32, mask: u64) {
    for plain in [false, true] {
        wide::force_plain_loop(plain);
        check_ray_once(acc, ray, t_min, t_max, mask);
    }
    wide::force_plain_loop(false);
}

fn check_ray_once(acc: &Accelerator, ray: &Ray, t_min: f32, t_max: f32, mask: u64) {
    let shapes = acc.shapes();
    let expected = brute_closest(shapes, ray, t_min, t_max);
    let got = acc.closest_hit(ray, t_min, t_max);
    assert_eq!(got.map(|(_, h)| h.t), expected, "closest t for {ray:?}");
    if let Some((id, hit)) = got {
        let own = shapes[id as usize].intersect(ray, t_min, t_max);
        assert_eq!(own, Some(hit), "the id names the shape that was hit");
    }
    let accept = |i: u32| (mask >> (i % 64)) & 1 == 1;
    assert_eq!(
        acc.any_hit(ray, t_min, t_max, accept),
        brute_any(shapes, ray, t_min, t_max, accept)
    );
    assert_eq!(acc.any_hit(ray, t_min, t_max, |_| true), expected.is_some());
}

fn small_triangles(rng: &mut Rng, count: usize, spread: f32, size: f32) -> Vec<Shape> {
    let mut shapes = Vec::with_capacity(count);
    while shapes.len() < count {
        let a = rng.point(-spread, spread);
        let tri = Triangle::new(
            [a, a + rng.point(-size, size), a + rng.point(-size, size)],
            None,
            None,
        );
        if let Ok(t) = tri {
            shapes.push(Shape::Triangle(t));
        }
    }
    shapes
}

#[test]
fn empty_scene() {
    let acc = Accelerator::new(Vec::new());
    let r = Ray::new(Vec3::ZERO, Vec3::Z);
    assert!(acc.closest_hit(&r, 0.0, f32::INFINITY).is_none());
    assert!(!acc.any_hit(&r, 0.0, f32::INFINITY, |_| true));
    assert!(acc.bounds().is_empty());
    assert!(acc.shapes().is_empty());
    assert_eq!(validate(&acc), 0);
}

#[test]
fn one_shape() {
    let sphere = Sphere::new(Vec3::new(0.0, 0.0, 5.0), 1.0).unwrap();
    let acc = Accelerator::new(vec![Shape::Sphere(sphere)]);
    assert_eq!(acc.tree.nodes.len(), 1);
    let up = Ray::new(Vec3::ZERO, Vec3::Z);
    let (id, hit) = acc.closest_hit(&up, 0.0, f32::INFINITY).unwrap();
    assert_eq!(id, 0);
    assert!((hit.t - 4.0).abs() < 1e-6);
    assert!(acc.closest_hit(&up, 0.0, 3.5).is_none());
    let down = Ray::new(Vec3::ZERO, -Vec3::Z);
    assert!(acc.closest_hit(&down, 0.0, f32::INFINITY).is_none());
    assert!(!acc.any_hit(&down, 0.0, f32::INFINITY, |_| true));
    assert_eq!(acc.bounds(), acc.shapes()[0].bounds().unwrap());
}

#[test]
fn planes_only_are_tested_without_a_tree() {
    let floor = Plane::new(Vec3::ZERO, Vec3::Z).unwrap();
    let ceiling = Plane::new(Vec3::new(0.0, 0.0, 10.0), Vec3::Z).unwrap();
    let acc = Accelerator::new(vec![Shape::Plane(ceiling), Shape::Plane(floor)]);
    assert!(acc.tree.nodes.is_empty());
    assert!(acc.bounds().is_empty());
    let r = Ray::new(Vec3::new(0.0, 0.0, 3.0), Vec3::Z);
    let (id, hit) = acc.closest_hit(&r, 0.0, f32::INFINITY).unwrap();
    assert_eq!((id, hit.t), (0, 7.0));
    let r = Ray::new(Vec3::new(0.0, 0.0, 3.0), -Vec3::Z);
    assert_eq!(acc.closest_hit(&r, 0.0, f32::INFINITY).unwrap().0, 1);
}

#[test]
fn any_hit_honours_accept_and_t_max() {
    // Spheres 0 and 1 at z = 5 and z = 10 on the ray; shape 2 off to the side.
    let shapes = vec![
        Shape::Sphere(Sphere::new(Vec3::new(0.0, 0.0, 5.0), 1.0).unwrap()),
        Shape::Sphere(Sphere::new(Vec3::new(0.0, 0.0, 10.0), 1.0).unwrap()),
        Shape::Sphere(Sphere::new(Vec3::new(5.0, 0.0, 5.0), 1.0).unwrap()),
    ];
    let acc = Accelerator::new(shapes);
    let r = Ray::new(Vec3::ZERO, Vec3::Z);
    assert!(acc.any_hit(&r, 0.0, f32::INFINITY, |i| i == 1));
    assert!(!acc.any_hit(&r, 0.0, f32::INFINITY, |i| i == 2));
    assert!(!acc.any_hit(&r, 0.0, f32::INFINITY, |_| false));
    assert!(
        !acc.any_hit(&r, 0.0, 8.5, |i| i == 1),
        "sphere 1 starts at 9"
    );
    assert!(acc.any_hit(&r, 0.0, 8.5, |i| i == 0));
    assert_eq!(acc.closest_hit(&r, 0.0, f32::INFINITY).unwrap().0, 0);
    assert_eq!(acc.closest_hit(&r, 6.5, f32::INFINITY).unwrap().0, 1);
}

#[test]
fn hundred_thousand_triangles_agree_with_brute_force() {
    let mut rng = Rng(7);
    let shapes = small_triangles(&mut rng, 100_000, 10.0, 0.3);
    let acc = Accelerator::new(shapes);
    let depth = validate(&acc);
    assert!(depth < 40, "a balanced-ish tree, depth {depth}");
    let mut hits = 0;
    for _ in 0..300 {
        let origin = rng.point(-15.0, 15.0);
        let target = rng.point(-8.0, 8.0);
        let r = Ray::new(origin, (target - origin).normalize());
        check_ray(&acc, &r, 1e-4, f32::INFINITY, rng.next_u64());
        hits += acc.closest_hit(&r, 1e-4, f32::INFINITY).is_some() as u32;
    }
    assert!(hits > 100, "most rays into the cloud hit something: {hits}");
}

#[test]
fn coincident_shapes_build_a_bounded_tree() {
    let shapes: Vec<Shape> = (0..100_000)
        .map(|_| Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0).unwrap()))
        .collect();
    let acc = Accelerator::new(shapes);
    validate(&acc);
    let r = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
    let (_, hit) = acc.closest_hit(&r, 0.0, f32::INFINITY).unwrap();
    assert!((hit.t - 4.0).abs() < 1e-6);
    assert!(acc.any_hit(&r, 0.0, f32::INFINITY, |i| i == 99_999));
}

#[test]
fn exponentially_spaced_shapes_stay_within_the_depth_limit() {
    // Each SAH split can only peel off the largest sphere: the worst case for depth.
    let shapes: Vec<Shape> = (0..300)
        .map(|i| {
            let x = 1.15f32.powi(i);
            Shape::Sphere(Sphere::new(Vec3::new(x, 0.0, 0.0), x * 0.1).unwrap())
        })
        .collect();
    let acc = Accelerator::new(shapes);
    validate(&acc);
    let mut rng = Rng(3);
    for i in (0..300).step_by(7) {
        let x = 1.15f32.powi(i);
        let r = Ray::new(Vec3::new(x, -3.0 * x, 0.0), Vec3::Y);
        check_ray(&acc, &r, 0.0, f32::INFINITY, rng.next_u64());
        assert_eq!(acc.closest_hit(&r, 0.0, f32::INFINITY).unwrap().0, i as u32);
    }
}

#[test]
fn axis_aligned_rays_through_box_faces() {
    // Rays with zero direction components whose origins lie on node box faces:
    // the 0 × ∞ case the slab test must not turn into a miss.
    let mut shapes = Vec::new();
    for i in 0..50 {
        let x = i as f32;
        shapes.push(Shape::Box(
            AxisBox::new(Vec3::new(x, 0.0, 0.0), Vec3::new(x + 1.0, 1.0, 1.0)).unwrap(),
        ));
    }
    let acc = Accelerator::new(shapes);
    validate(&acc);
    for i in 0..50 {
        let x = i as f32;
        // Along +z with x on the shared face of boxes i-1 and i.
        let r = Ray::new(Vec3::new(x, 0.5, -3.0), Vec3::Z);
        let (_, hit) = acc.closest_hit(&r, 0.0, f32::INFINITY).unwrap();
        assert_eq!(hit.t, 3.0);
        check_ray(&acc, &r, 0.0, f32::INFINITY, u64::MAX);
    }
}

/// A shape from a kind and twelve numbers in [-10, 10]; `None` when degenerate.
fn make_shape(kind: u8, p: [f32; 12]) -> Option<Shape> {
    let v = |i: usize| Vec3::new(p[i], p[i + 1], p[i + 2]);
    let small = |i: usize| v(i) * 0.1;
    match kind {
        0..=2 => Triangle::new([v(0), v(3), v(6)], None, None)
            .ok()
            .map(Shape::Triangle),
        3..=5 => Triangle::new([v(0), v(0) + small(3), v(0) + small(6)], None, None)
            .ok()
            .map(Shape::Triangle),
        6 | 7 => Sphere::new(v(0), 0.05 + p[3].abs() * 0.2)
            .ok()
            .map(Shape::Sphere),
        8 => Disc::new(v(0), v(3), 0.1 + p[6].abs() * 0.2)
            .ok()
            .map(Shape::Disc),
        9 => AxisBox::new(v(0), v(0) + small(3).abs() + Vec3::splat(0.01))
            .ok()
            .map(Shape::Box),
        10 => {
            let (c, a, b) = (v(0), small(3), small(6));
            Polygon::new(&[c, c + a, c + a * 0.5 + b * 0.2, c + b])
                .ok()
                .map(Shape::Polygon)
        }
        _ => Plane::new(v(0), v(3)).ok().map(Shape::Plane),
    }
}

fn arb_shape() -> impl Strategy<Value = Option<Shape>> {
    // Kind 11 (planes) comes up one time in 24.
    (
        prop_oneof![23 => 0u8..11, 1 => Just(11u8)],
        prop::array::uniform12(-10.0f32..10.0),
    )
        .prop_map(|(kind, p)| make_shape(kind, p))
}

#[derive(Debug, Clone)]
struct RayCase {
    ray: Ray,
    t_min: f32,
    t_max: f32,
    mask: u64,
}

fn arb_ray() -> impl Strategy<Value = RayCase> {
    (
        prop::array::uniform3(-15.0f32..15.0),
        prop::array::uniform3(-1.0f32..1.0),
        // Bit k set: direction component k is exactly 0.
        0u8..8,
        prop_oneof![Just(0.0f32), Just(1e-4f32), 0.0f32..5.0],
        prop_oneof![Just(f32::INFINITY), 1.0f32..40.0],
        any::<u64>(),
    )
        .prop_filter_map("zero direction", |(o, d, zeros, t_min, t_max, mask)| {
            let mut d = Vec3::new(d[0], d[1], d[2]);
            if zeros & 1 == 1 && zeros != 7 {
                d.x = 0.0;
            }
            if zeros & 2 == 2 && zeros != 7 {
                d.y = 0.0;
            }
            if zeros & 4 == 4 && zeros != 7 {
                d.z = 0.0;
            }
            let dir = d.try_normalize().filter(|_| d.length() > 1e-3)?;
            Some(RayCase {
                ray: Ray::new(Vec3::new(o[0], o[1], o[2]), dir),
                t_min,
                t_max,
                mask,
            })
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn queries_agree_with_brute_force(
        shapes in prop::collection::vec(arb_shape(), 0..300),
        rays in prop::collection::vec(arb_ray(), 1..40),
    ) {
        let shapes: Vec<Shape> = shapes.into_iter().flatten().collect();
        let acc = Accelerator::new(shapes);
        validate(&acc);
        for case in &rays {
            check_ray(&acc, &case.ray, case.t_min, case.t_max, case.mask);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// A mesh (the wide BVH with triangle leaves) against every triangle
    /// tested alone: the same nearest distance, and the same answer to
    /// "is anything hit".
    #[test]
    fn triangle_soups_agree_with_brute_force(
        corners in prop::collection::vec(prop::array::uniform9(-10.0f32..10.0), 1..400),
        rays in prop::collection::vec(arb_ray(), 1..40),
    ) {
        use crate::geometry::{Mesh, MeshData};
        let mut data = MeshData::default();
        for c in &corners {
            let first = data.positions.len() as u32;
            data.positions.extend([[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]]);
            data.triangles.push([first, first + 1, first + 2]);
        }
        let lone: Vec<Shape> = corners
            .iter()
            .filter_map(|c| {
                let v = |i: usize| Vec3::new(c[i], c[i + 1], c[i + 2]);
                Triangle::new([v(0), v(3), v(6)], None, None).ok().map(Shape::Triangle)
            })
            .collect();
        let (mesh, _) = Mesh::new(data).unwrap();
        for (case, plain) in rays.iter().flat_map(|case| [(case, false), (case, true)]) {
            wide::force_plain_loop(plain);
            let (ray, t_min, t_max) = (&case.ray, case.t_min, case.t_max);
            let expected = brute_closest(&lone, ray, t_min, t_max);
            let got = mesh.as_ref().and_then(|m| m.intersect(ray, t_min, t_max)).map(|h| h.t);
            prop_assert_eq!(got, expected);
            let blocked = mesh.as_ref().is_some_and(|m| m.occludes(ray, t_min, t_max));
            prop_assert_eq!(blocked, expected.is_some());
        }
        wide::force_plain_loop(false);
    }
}

/// The surface of the cube [-1, 1]³, each face a `k` × `k` grid of squares
/// cut in two, scaled by `scale` and moved by `shift`: closed, so every ray
/// from inside hits it, and flat, so axis-aligned rays run parallel to four
/// of its faces and many hits fall on shared edges and vertices.
fn closed_cube(k: usize, scale: f32, shift: Vec3) -> crate::geometry::MeshData {
    let mut data = crate::geometry::MeshData::default();
    for face in 0..6 {
        let (axis, side) = (face / 2, if face % 2 == 0 { 1.0 } else { -1.0 });
        let first = data.positions.len() as u32;
        for i in 0..=k {
            for j in 0..=k {
                let mut p = [0.0f32; 3];
                p[axis] = side;
                p[(axis + 1) % 3] = 2.0 * i as f32 / k as f32 - 1.0;
                p[(axis + 2) % 3] = 2.0 * j as f32 / k as f32 - 1.0;
                data.positions.push([
                    p[0] * scale + shift.x,
                    p[1] * scale + shift.y,
                    p[2] * scale + shift.z,
                ]);
            }
        }
        let index = |i: usize, j: usize| first + (i * (k + 1) + j) as u32;
        for i in 0..k {
            for j in 0..k {
                data.triangles
                    .push([index(i, j), index(i + 1, j), index(i + 1, j + 1)]);
                data.triangles
                    .push([index(i, j), index(i + 1, j + 1), index(i, j + 1)]);
            }
        }
    }
    data
}

/// Rays from inside a closed mesh, the case where the boxes around the
/// origin all share the entry `t_min` and the traversal orders them by the
/// ray's octant: the nearest distance is brute force's, and every ray is
/// blocked, with the AVX2 and the plain box test, at huge and tiny scales.
#[test]
fn rays_from_inside_a_closed_mesh_agree_with_brute_force() {
    use crate::geometry::Mesh;
    let mut rng = Rng(17);
    for (scale, shift) in [
        (1.0, Vec3::ZERO),
        (1e-15, Vec3::ZERO),
        (1e15, Vec3::ZERO),
        (0.5, Vec3::new(1e4, -3e3, 7.0)),
    ] {
        let data = closed_cube(12, scale, shift);
        let lone: Vec<Shape> = data
            .triangles
            .iter()
            .map(|t| {
                let v = |i: u32| {
                    let [x, y, z] = data.positions[i as usize];
                    Vec3::new(x, y, z)
                };
                Shape::Triangle(Triangle::new([v(t[0]), v(t[1]), v(t[2])], None, None).unwrap())
            })
            .collect();
        let (mesh, _) = Mesh::new(data).unwrap();
        let mesh = mesh.unwrap();
        for case in 0..400 {
            let origin = rng.point(-0.9, 0.9) * scale + shift;
            let mut dir = rng.point(-1.0, 1.0);
            // Axis-aligned and diagonal directions, parallel to faces.
            match case % 5 {
                0 => dir = Vec3::new(dir.x, 0.0, 0.0),
                1 => dir = Vec3::new(0.0, -0.0, dir.z),
                2 => dir = Vec3::new(1.0, if dir.y < 0.0 { -1.0 } else { 1.0 }, 0.0),
                _ => {}
            }
            if dir.length() < 1e-3 {
                continue;
            }
            let ray = Ray::new(origin, dir.normalize());
            for plain in [false, true] {
                wide::force_plain_loop(plain);
                let expected = brute_closest(&lone, &ray, 0.0, f32::INFINITY);
                assert!(expected.is_some(), "a closed mesh: {ray:?}");
                let got = mesh.intersect(&ray, 0.0, f32::INFINITY).map(|h| h.t);
                assert_eq!(got, expected, "scale {scale}, {ray:?}, plain {plain}");
                assert!(mesh.occludes(&ray, 0.0, f32::INFINITY));
                // Limited: blocked only if the hit lies before t_max.
                let t = expected.unwrap();
                assert!(!mesh.occludes(&ray, 0.0, t * 0.999));
                assert!(mesh.occludes(&ray, 0.0, t * 1.001 + f32::MIN_POSITIVE));
            }
            wide::force_plain_loop(false);
        }
    }
}
