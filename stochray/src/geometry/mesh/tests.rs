use super::super::test_util::*;
use super::super::{Shape, Triangle};
use super::*;

/// A unit square in z = 0 as two triangles sharing the diagonal.
fn square() -> MeshData {
    MeshData {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        ..MeshData::default()
    }
}

#[test]
fn hits_match_lone_triangles_bit_for_bit() {
    // A wavy grid: each ray's hit on the mesh must equal the hit on the same
    // triangle built alone (the renderer's images must not change when a
    // `.ray` triangle list becomes a mesh).
    let n = 12;
    let mut data = MeshData::default();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
            data.positions
                .push([x, y, 0.1 * (7.0 * x).sin() * (5.0 * y).cos()]);
            data.normals.push([0.1 * x, -0.2 * y, 1.0]);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            data.triangles.push([a, a + 1, a + n + 2]);
            data.triangles.push([a, a + n + 2, a + n + 1]);
        }
    }
    let lone: Vec<Triangle> = data
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|i| vec3(data.positions[i as usize]));
            let n = t.map(|i| vec3(data.normals[i as usize]));
            Triangle::new(p, Some(n), None).unwrap()
        })
        .collect();
    let (mesh, dropped) = Mesh::new(data).unwrap();
    let mesh = mesh.unwrap();
    assert!(dropped.is_empty());
    let mut hits = 0;
    for k in 0..400 {
        let (x, y) = (
            (k % 20) as f32 / 19.0 * 1.2 - 0.1,
            (k / 20) as f32 / 19.0 * 1.2 - 0.1,
        );
        let r = ray([x, y, 2.0], [0.05, -0.03, -1.0]);
        let expected = lone
            .iter()
            .filter_map(|t| t.intersect(&r, 0.0, f32::INFINITY).map(|h| (h, t)))
            .min_by(|a, b| a.0.t.total_cmp(&b.0.t));
        let got = mesh.intersect(&r, 0.0, f32::INFINITY);
        match (expected, got) {
            (None, None) => {}
            (Some((want, triangle)), Some(hit)) => {
                hits += 1;
                assert_eq!(want.t.to_bits(), hit.t.to_bits());
                let a = triangle.hit_geometry(&r, &want);
                let b = mesh.hit_geometry(&r, &hit);
                // A ray through a shared edge may take either neighbour.
                if want.param == hit.param {
                    assert_eq!(a, b);
                } else {
                    assert_vec_close(a.point, b.point, 1e-5);
                }
            }
            (want, got) => panic!("ray {k}: lone {want:?}, mesh {got:?}"),
        }
    }
    assert!(hits > 250, "{hits}");
}

#[test]
fn degenerate_triangles_are_dropped_and_reported_by_number() {
    let mut data = square();
    data.positions.push([2.0, 2.0, 0.0]);
    data.triangles.push([0, 2, 4]); // collinear: (0,0), (1,1), (2,2)
    let (mesh, dropped) = Mesh::new(data).unwrap();
    assert_eq!(mesh.unwrap().triangle_count(), 2);
    assert_eq!(dropped.len(), 1);
    assert_eq!(dropped[0].0, 2);
    let mut bad = square();
    bad.positions[1][0] = f32::NAN;
    assert_eq!(Mesh::new(bad).unwrap_err().0, 0);
}

#[test]
fn a_mirroring_transform_keeps_the_normal_with_the_mesh() {
    let mut data = square();
    data.transform(&Transform::scale(v(1.0, 1.0, -1.0)))
        .unwrap();
    let mesh = Mesh::new(data).unwrap().0.unwrap();
    let r = ray([0.3, 0.6, 5.0], [0.0, 0.0, -1.0]);
    let hit = mesh.intersect(&r, 0.0, f32::INFINITY).unwrap();
    let g = mesh.hit_geometry(&r, &hit);
    // The square's normal was +z; mirrored in z it is -z.
    assert_vec_close(g.geometric_normal, v(0.0, 0.0, -1.0), 1e-6);
    assert_close(hit.t, 5.0, 1e-6);
}

#[test]
fn a_mesh_inside_a_group_reports_its_triangle() {
    let mesh = Mesh::new(square()).unwrap().0.unwrap();
    let shape = Shape::Mesh(std::sync::Arc::new(mesh));
    let group = super::super::Group::new(vec![shape], vec![3]);
    let r = ray([0.8, 0.1, 1.0], [0.0, 0.0, -1.0]);
    let hit = group.intersect(&r, 0.0, f32::INFINITY).unwrap();
    let (g, material) = group.hit_surface(&r, &hit);
    assert_eq!(material, Some(3));
    assert_vec_close(g.point, v(0.8, 0.1, 0.0), 1e-6);
    // Rayshade's triangle (u, v): u = b1 / (b0 + b1), v = b2 for the first
    // triangle (0, 1, 2): at (0.8, 0.1), b1 = 0.7, b2 = 0.1.
    assert_close(g.uv.y, 0.1, 1e-6);
    assert_close(g.uv.x, 0.7 / 0.9, 1e-6);
}

#[test]
fn indices_out_of_range_are_found() {
    let mut data = square();
    data.triangles.push([0, 1, 9]);
    let message = data.check_indices().unwrap_err();
    assert!(
        message.contains("triangle 3") && message.contains('9'),
        "{message}"
    );
    let mut data = square();
    data.normals.push([0.0, 0.0, 1.0]);
    assert!(data.check_indices().is_err());
}
