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

/// A face of `n` corners round the unit circle in z = 0, counter-clockwise.
fn circle(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            [a.cos() as f32, a.sin() as f32, 0.0]
        })
        .collect()
}

fn triangles_of(face: &[u32]) -> Vec<[u32; 3]> {
    let mut triangles = Vec::new();
    triangulate(face, |t| triangles.push(t));
    triangles
}

#[test]
fn small_faces_are_fanned_and_large_ones_cover_the_same_face() {
    // Up to the limit, the fan every reader makes (tobj's: the OBJ
    // reader's proptest compares with it).
    let face: Vec<u32> = (10..10 + FAN_LIMIT as u32).collect();
    let fan: Vec<[u32; 3]> = (1..face.len() - 1)
        .map(|i| [face[0], face[i], face[i + 1]])
        .collect();
    assert_eq!(triangles_of(&face), fan);
    // Beyond it, for any count: n - 2 triangles, each turning as the face
    // does (positive area), adding up to the face's area, and every edge of
    // the face in exactly one triangle: a triangulation of a convex face.
    for n in [FAN_LIMIT + 1, 100, 127, 128, 129, 1000, 4097] {
        let points = circle(n);
        let face: Vec<u32> = (0..n as u32).collect();
        let triangles = triangles_of(&face);
        assert_eq!(triangles.len(), n - 2, "{n}");
        let area = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|i| points[i as usize].map(f64::from));
            0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
        };
        assert!(triangles.iter().all(|t| area(t) > 0.0), "{n}");
        let total: f64 = triangles.iter().map(area).sum();
        let face_area: f64 = (0..n)
            .map(|i| area(&[0, i as u32, (i as u32 + 1) % n as u32]))
            .sum();
        // Sums of n terms in f64 from f32 corners: far below 1e-9 apart.
        assert!((total - face_area).abs() < 1e-9, "{n}: {total} {face_area}");
        let mut edges = std::collections::HashMap::new();
        for t in &triangles {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        for i in 0..n as u32 {
            assert_eq!(
                edges.get(&(i, (i + 1) % n as u32)),
                Some(&1),
                "{n}: edge {i}"
            );
        }
    }
}

#[test]
fn a_large_face_is_cut_so_rays_meet_few_of_its_triangles() {
    // The tree's SAH figure is the expected work of a ray through the
    // mesh's box. A fan of 20 000 slivers reaching one corner gives every
    // ray hundreds of triangles; the halving gives it a few at each size.
    let n = 20_000;
    let face: Vec<u32> = (0..n as u32).collect();
    let fan: Vec<[u32; 3]> = (1..n as u32 - 1).map(|i| [0, i, i + 1]).collect();
    let cost = |triangles: Vec<[u32; 3]>| {
        let data = MeshData {
            positions: circle(n),
            triangles,
            ..MeshData::default()
        };
        Mesh::new(data).unwrap().0.unwrap().tree.sah_cost()
    };
    let fanned = cost(fan);
    let halved = cost(triangles_of(&face));
    // A tenth at least: the fan's every box reaches the first corner, so
    // its figure grows with the corners, the halving's with their log;
    // the margin leaves room for changes to the tree's build.
    assert!(halved * 10.0 < fanned, "halved {halved}, fanned {fanned}");
}

#[test]
fn copies_of_a_triangle_are_kept_once() {
    let mut data = square();
    // 1000 copies of the first triangle, written from each of its corners.
    for k in 0..1000 {
        let t = [0, 1, 2];
        data.triangles
            .push([t[k % 3], t[(k + 1) % 3], t[(k + 2) % 3]]);
    }
    let (mesh, dropped) = Mesh::new(data.clone()).unwrap();
    let mesh = mesh.unwrap();
    assert!(dropped.is_empty());
    assert_eq!(mesh.triangle_count(), 2);
    // The copy kept is the first: a ray gets the very hit of the square's
    // own first triangle.
    let lone = Mesh::new(square()).unwrap().0.unwrap();
    for (x, y) in [(0.8, 0.1), (0.6, 0.5), (0.2, 0.7)] {
        let r = ray([x, y, 1.0], [0.0, 0.0, -1.0]);
        let want = lone.intersect(&r, 0.0, f32::INFINITY).unwrap();
        let got = mesh.intersect(&r, 0.0, f32::INFINITY).unwrap();
        assert_eq!(want.t.to_bits(), got.t.to_bits());
        assert_eq!(lone.hit_geometry(&r, &want), mesh.hit_geometry(&r, &got));
    }
    // Not copies: the triangle turned the other way, and the same corners
    // at another vertex (its position is the same, its (u, v) not).
    data.triangles.extend([[0, 2, 1]; 20]);
    data.positions.push([0.0, 0.0, 0.0]);
    data.uvs = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];
    data.triangles.extend([[4, 1, 2]; 20]);
    assert_eq!(Mesh::new(data).unwrap().0.unwrap().triangle_count(), 4);
    // Eight copies or fewer stay as written: only runs longer than two
    // leaves are looked through.
    let mut few = square();
    few.triangles.extend([[0, 1, 2]; 3]);
    assert_eq!(Mesh::new(few).unwrap().0.unwrap().triangle_count(), 5);
}

#[test]
fn packet_leaves_hold_every_triangle_once_and_the_walk_finds_what_brute_force_finds() {
    // Clusters of small random triangles with vertex normals (so the mesh
    // keeps its index array, gaps and all): each leaf of the tree holds at
    // most four triangles within one packet, every triangle once and no gap,
    // and each ray's nearest hit and whether anything is hit are those of
    // testing every triangle alone.
    let mut state = crate::sampling::rng::SplitMix64::new(29);
    let mut unit = move || (state.next() >> 40) as f32 / (1u64 << 24) as f32;
    let mut data = MeshData::default();
    for k in 0..3000 {
        let centre = [(k % 5) as f32 * 3.0 + unit(), 2.0 * unit(), 2.0 * unit()];
        let first = data.positions.len() as u32;
        for _ in 0..3 {
            data.positions.push(centre.map(|c| c + 0.3 * unit()));
            data.normals.push([0.0, 0.0, 1.0]);
        }
        data.triangles.push([first, first + 1, first + 2]);
    }
    let lone: Vec<Triangle> = data
        .triangles
        .iter()
        .filter_map(|t| Triangle::new(t.map(|i| vec3(data.positions[i as usize])), None, None).ok())
        .collect();
    let (mesh, dropped) = Mesh::new(data).unwrap();
    let mesh = mesh.unwrap();
    assert_eq!(mesh.triangle_count() + dropped.len(), 3000);
    assert_eq!(mesh.triangle_count(), lone.len());
    let mut seen = vec![0; mesh.triangles.len()];
    for leaf in mesh.tree.leaves() {
        assert!(
            leaf.len() <= 4 && leaf.start / 4 == (leaf.end - 1) / 4,
            "{leaf:?}"
        );
        for k in leaf {
            seen[k] += 1;
        }
    }
    for (k, t) in mesh.triangles.iter().enumerate() {
        let want = if *t == NO_TRIANGLE { 0 } else { 1 };
        assert_eq!(seen[k], want, "position {k}");
    }
    assert_eq!(seen.iter().sum::<usize>(), lone.len());
    let mut hits = 0;
    for case in 0..3000 {
        let origin = [17.0 * unit() - 1.0, 4.0 * unit() - 1.0, 4.0 * unit() - 1.0];
        let dir = [unit() - 0.5, unit() - 0.5, unit() - 0.5];
        let r = ray(origin, dir);
        let t_max = if case % 2 == 0 {
            f32::INFINITY
        } else {
            4.0 * unit()
        };
        let expected = lone
            .iter()
            .filter_map(|t| t.intersect(&r, 0.0, t_max))
            .map(|h| h.t)
            .min_by(f32::total_cmp);
        let got = mesh.intersect(&r, 0.0, t_max).map(|h| h.t);
        assert_eq!(
            got.map(f32::to_bits),
            expected.map(f32::to_bits),
            "ray {case}"
        );
        assert_eq!(
            mesh.occludes(&r, 0.0, t_max),
            expected.is_some(),
            "ray {case}"
        );
        hits += expected.is_some() as usize;
    }
    // Enough of both answers that the comparison says something.
    assert!((300..2700).contains(&hits), "{hits}");
}
