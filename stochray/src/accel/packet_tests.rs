//! A packet of rays must find, lane by lane, the hits single rays find.

use super::*;
use crate::geometry::{AxisBox, Cone, Disc, Plane, Sphere};
use crate::sampling::rng::SplitMix64;

fn uniform(rng: &mut SplitMix64, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * ((rng.next() >> 40) as f32 / (1u64 << 24) as f32)
}

fn floor(v: Vec3) -> Vec3 {
    Vec3::new(v.x.floor(), v.y.floor(), v.z.floor())
}

fn point(rng: &mut SplitMix64, lo: f32, hi: f32) -> Vec3 {
    Vec3::new(
        uniform(rng, lo, hi),
        uniform(rng, lo, hi),
        uniform(rng, lo, hi),
    )
}

/// A random scene of every primitive the packets test at once, and some
/// they test lane by lane; boxes with faces on integer planes, so that rays
/// from integer points graze them.
fn scene(rng: &mut SplitMix64, count: usize) -> Vec<Shape> {
    let mut shapes = vec![Shape::Plane(
        Plane::new(Vec3::new(0.0, 0.0, -6.0), Vec3::new(0.1, 0.2, 1.0)).unwrap(),
    )];
    for i in 0..count {
        let c = point(rng, -5.0, 5.0);
        let r = uniform(rng, 0.2, 1.5);
        shapes.push(match i % 4 {
            0 => Shape::Sphere(Sphere::new(c, r).unwrap()),
            1 => Shape::Box(AxisBox::new(floor(c), floor(c) + Vec3::splat(1.0)).unwrap()),
            2 => Shape::Cone(Box::new(
                Cone::cylinder(r * 0.5, c, c + point(rng, -1.0, 1.0)).unwrap(),
            )),
            _ => Shape::Disc(Disc::new(c, point(rng, -1.0, 1.0), r).unwrap()),
        });
    }
    shapes
}

/// Four rays from near one eye through nearby points, as a pixel's samples
/// are, or (every other packet) four unrelated rays.
fn packet(rng: &mut SplitMix64, coherent: bool) -> [Ray; PACKET_LANES] {
    let eye = point(rng, -12.0, 12.0);
    let target = point(rng, -4.0, 4.0);
    [0; PACKET_LANES].map(|_| {
        let (o, t) = if coherent {
            (eye, target + point(rng, -0.3, 0.3))
        } else {
            (point(rng, -12.0, 12.0), point(rng, -4.0, 4.0))
        };
        // Some origins on integer points: on the boxes' face planes.
        let o = if rng.next().is_multiple_of(4) {
            floor(o)
        } else {
            o
        };
        Ray::new(o, (t - o).normalize())
    })
}

#[test]
fn packets_find_the_hits_single_rays_find() {
    let mut rng = SplitMix64::new(17);
    let mut hits = 0;
    for (round, count) in [1, 3, 4, 9, 40, 200].into_iter().enumerate() {
        let accel = Accelerator::new(scene(&mut rng, count));
        for k in 0..2_000 {
            let rays = packet(&mut rng, k % 2 == 0);
            let active = match k % 5 {
                0 => 0b0001,
                1 => 0b0111,
                2 => 0b1010,
                _ => 0b1111,
            };
            let together = accel.closest_hit_packet(&rays, active);
            for (lane, ray) in rays.iter().enumerate() {
                let alone = if active >> lane & 1 == 1 {
                    accel.closest_hit(ray, 0.0, f32::INFINITY)
                } else {
                    None
                };
                match (together[lane], alone) {
                    (Some((a, ha)), Some((b, hb))) => {
                        assert_eq!(a, b, "round {round}, packet {k}, lane {lane}");
                        assert_eq!(ha.t.to_bits(), hb.t.to_bits());
                        assert_eq!(ha.param, hb.param);
                        hits += 1;
                    }
                    (None, None) => {}
                    other => panic!("round {round}, packet {k}, lane {lane}: {other:?}"),
                }
            }
        }
    }
    assert!(hits > 10_000, "only {hits} hits: the test sees too little");
}

/// Fires one packet at every shape with random per-lane `t_max` (infinite,
/// exactly at the single ray's hit, or anywhere up to 20) and checks each
/// lane against the single ray ([`lanes_match_single_rays`]); the hits found.
fn packet_against_shapes(
    rng: &mut SplitMix64,
    shapes: &[Shape],
    rays: &[Ray; PACKET_LANES],
    t_min: f32,
    active: u32,
) -> usize {
    let packed = RayPacket::new(rays);
    let mut hits = 0;
    for shape in shapes {
        let exact = |lane: usize| shape.intersect(&rays[lane], t_min, f32::INFINITY);
        let t_max = [0, 1, 2, 3].map(|lane| match rng.next() % 4 {
            0 => f32::INFINITY,
            // At the hit itself: `t < t_max` fails there.
            1 => exact(lane).map_or(2.0, |h| h.t),
            _ => uniform(rng, 0.0, 20.0),
        });
        hits += lanes_match_single_rays(shape, rays, &packed, t_min, &t_max, active);
    }
    hits
}

/// Tests `shape` with the packet's `active` lanes and each such lane alone:
/// the same hits, the same distance bits and parameters; inactive lanes
/// find nothing. Returns the number of hits.
fn lanes_match_single_rays(
    shape: &Shape,
    rays: &[Ray; PACKET_LANES],
    packed: &RayPacket,
    t_min: f32,
    t_max: &[f32; PACKET_LANES],
    active: u32,
) -> usize {
    let (mask, found) = shape.intersect_packet(rays, packed, t_min, t_max, active);
    let mut hits = 0;
    for lane in 0..PACKET_LANES {
        let alone = (active >> lane & 1 == 1)
            .then(|| shape.intersect(&rays[lane], t_min, t_max[lane]))
            .flatten();
        assert_eq!(
            mask >> lane & 1 == 1,
            alone.is_some(),
            "{shape:?} {:?}",
            rays[lane]
        );
        if let Some(h) = alone {
            assert_eq!(found[lane].t.to_bits(), h.t.to_bits());
            assert_eq!(found[lane].param, h.param);
            hits += 1;
        }
    }
    hits
}

#[test]
fn primitives_test_four_lanes_as_four_single_rays() {
    let mut rng = SplitMix64::new(29);
    let shapes = scene(&mut rng, 60);
    let mut hits = 0;
    for k in 0..4_000 {
        let rays = packet(&mut rng, k % 3 != 0);
        let packed = RayPacket::new(&rays);
        let t_min = if k % 7 == 0 { 0.5 } else { 0.0 };
        let t_max = [0; PACKET_LANES].map(|_| match rng.next() % 3 {
            0 => f32::INFINITY,
            _ => uniform(&mut rng, 1.0, 30.0),
        });
        for shape in &shapes {
            hits += lanes_match_single_rays(shape, &rays, &packed, t_min, &t_max, 0b1111);
        }
    }
    assert!(hits > 5_000, "only {hits} hits");
}

/// Any-hit packets answer, lane by lane, what single any-hit rays answer:
/// random per-lane `t_max` (some infinite, some just short of or past a
/// shape), partial lane masks, rays from integer points on the boxes' faces
/// and from the scene's surfaces.
#[test]
fn any_hit_packets_answer_what_single_rays_answer() {
    let mut rng = SplitMix64::new(41);
    let (mut blocked, mut open) = (0, 0);
    for (round, count) in [1, 2, 4, 9, 40, 200].into_iter().enumerate() {
        let accel = Accelerator::new(scene(&mut rng, count));
        for k in 0..2_000 {
            let mut rays = packet(&mut rng, k % 2 == 0);
            // Every third packet leaves from the hits of the first: shadow
            // rays from surfaces toward a point light.
            if k % 3 == 0 {
                let light = point(&mut rng, -10.0, 10.0);
                let hits = accel.closest_hit_packet(&rays, 0b1111);
                for (ray, hit) in rays.iter_mut().zip(hits) {
                    if let Some((_, h)) = hit {
                        let p = ray.at(h.t);
                        *ray = Ray::new(p, (light - p).normalize());
                    }
                }
            }
            let t_max = [0; PACKET_LANES].map(|_| match rng.next() % 4 {
                0 => f32::INFINITY,
                1 => uniform(&mut rng, 0.0, 2.0),
                _ => uniform(&mut rng, 1.0, 30.0),
            });
            let active = match k % 6 {
                0 => 0b0001,
                1 => 0b0110,
                2 => 0b1011,
                3 => 0,
                _ => 0b1111,
            };
            let together = accel.any_hit_packet(&rays, &t_max, active);
            assert_eq!(together & !active, 0, "lanes outside the mask reported");
            for lane in 0..PACKET_LANES {
                if active >> lane & 1 == 0 {
                    continue;
                }
                let alone = accel.any_hit(&rays[lane], 0.0, t_max[lane], |_| true);
                assert_eq!(
                    together >> lane & 1 == 1,
                    alone,
                    "round {round}, packet {k}, lane {lane}: {:?} to {}",
                    rays[lane],
                    t_max[lane]
                );
                if alone {
                    blocked += 1;
                } else {
                    open += 1;
                }
            }
        }
    }
    assert!(
        blocked > 3_000 && open > 3_000,
        "{blocked} blocked, {open} open: the test sees too little of one"
    );
}

/// The four-lane disc test against the single ray's on the cases that
/// decide its comparisons: rays in the disc's plane (a zero denominator:
/// NaN or ±∞), through the rim exactly, from origins on the plane (t = 0
/// against `t_min` 0), direction components of ±0, and `t_max` at the hit
/// itself; with random discs, per-lane `t_max` and partial lane masks.
#[test]
fn discs_test_four_lanes_as_four_single_rays() {
    let mut rng = SplitMix64::new(41);
    let unit = Disc::new(Vec3::ZERO, Vec3::Z, 1.0).unwrap();
    let special = [
        Ray::new(Vec3::new(-3.0, 0.0, 0.0), Vec3::X),
        Ray::new(Vec3::new(-3.0, 0.5, 0.0), Vec3::new(1.0, -0.0, 0.0)),
        Ray::new(Vec3::new(1.0, 0.0, 2.0), -Vec3::Z),
        Ray::new(Vec3::new(0.0, -1.0, -2.0), Vec3::Z),
        Ray::new(Vec3::new(0.25, 0.25, 0.0), Vec3::Z),
        Ray::new(Vec3::new(0.25, 0.25, 0.0), -Vec3::Z),
        Ray::new(Vec3::new(1.0000001, 0.0, 1.0), -Vec3::Z),
        Ray::new(Vec3::new(0.5, 0.0, 5.0), Vec3::new(-0.0, 0.0, -1.0)),
    ];
    let mut hits = 0;
    let mut shapes = vec![Shape::Disc(unit)];
    for _ in 0..30 {
        let c = point(&mut rng, -3.0, 3.0);
        let n = point(&mut rng, -1.0, 1.0);
        shapes.push(Shape::Disc(
            Disc::new(c, n, uniform(&mut rng, 0.2, 2.0)).unwrap(),
        ));
    }
    for k in 0..6_000 {
        let rays = if k % 4 == 0 {
            [0; PACKET_LANES].map(|_| special[(rng.next() % special.len() as u64) as usize])
        } else {
            packet(&mut rng, k % 3 != 0)
        };
        let t_min = if k % 7 == 0 { 0.5 } else { 0.0 };
        let active = [0b1111, 0b0101, 0b1000, 0][k % 4];
        hits += packet_against_shapes(&mut rng, &shapes, &rays, t_min, active);
    }
    assert!(hits > 5_000, "only {hits} hits");
}

/// Cylinders and cones test four lanes as four single rays would: random
/// cylinders, cones and double cones; far eyes (the solve from the closest
/// approach to the middle), rays along the axis (the linear case), through
/// it and grazing the ends; `t_max` at the hit itself; partial lane masks.
#[test]
fn cones_test_four_lanes_as_four_single_rays() {
    let mut rng = SplitMix64::new(43);
    let unit = Cone::cylinder(1.0, Vec3::ZERO, Vec3::Z).unwrap();
    let special = [
        Ray::new(Vec3::new(0.5, 0.0, -3.0), Vec3::Z),
        Ray::new(Vec3::new(0.0, 0.0, -3.0), Vec3::Z),
        Ray::new(Vec3::new(1.0, 0.0, -3.0), Vec3::Z),
        Ray::new(Vec3::new(-3.0, 0.0, 0.5), Vec3::X),
        Ray::new(Vec3::new(-3.0, 1.0, 0.5), Vec3::X),
        Ray::new(Vec3::new(-3.0, 0.0, 1.0), Vec3::new(1.0, -0.0, 0.0)),
        Ray::new(Vec3::new(-3.0, 0.0, 0.0), Vec3::X),
        Ray::new(Vec3::new(0.0, -40_000.0, 0.5), Vec3::Y),
        Ray::new(Vec3::new(0.25, 0.25, 0.5), Vec3::Z),
    ];
    let mut shapes = vec![Shape::Cone(Box::new(unit))];
    for i in 0..30 {
        let c = point(&mut rng, -3.0, 3.0);
        let r = uniform(&mut rng, 0.1, 1.5);
        let top = c + point(&mut rng, -2.0, 2.0);
        let other = match i % 3 {
            0 => r,
            1 => uniform(&mut rng, 0.0, 2.0),
            _ => -uniform(&mut rng, 0.1, 1.0),
        };
        shapes.push(Shape::Cone(Box::new(Cone::new(r, c, other, top).unwrap())));
    }
    let mut hits = 0;
    for k in 0..6_000 {
        let rays = match k % 5 {
            0 => [0; PACKET_LANES].map(|_| special[(rng.next() % special.len() as u64) as usize]),
            1 => {
                // An eye far away, as the far-eye scenes have it.
                let eye = point(&mut rng, -1.0, 1.0) * 50_000.0;
                [0; PACKET_LANES].map(|_| {
                    let target = point(&mut rng, -3.0, 3.0);
                    Ray::new(eye, (target - eye).normalize())
                })
            }
            _ => packet(&mut rng, k % 3 != 0),
        };
        let t_min = if k % 7 == 0 { 0.5 } else { 0.0 };
        let active = [0b1111, 0b0101, 0b1000, 0b0111, 0][k % 5];
        hits += packet_against_shapes(&mut rng, &shapes, &rays, t_min, active);
    }
    assert!(hits > 5_000, "only {hits} hits");
}

/// A scene of up to four plain primitives (and planes) is walked without its
/// tree (`flat.rs`): every query must answer what the tree's walk answers,
/// to the bit — single rays and packets, closest and any hit, with `t_min`
/// above 0 and finite `t_max`, grazing rays from integer points included.
/// Shapes of every kind the flat walk takes: spheres, boxes, cylinders,
/// discs, triangles and polygons.
#[test]
fn the_flat_walk_answers_what_the_tree_answers() {
    use crate::geometry::{Polygon, Triangle};
    let mut rng = SplitMix64::new(23);
    let (mut hits, mut blocked) = (0, 0);
    for round in 0..40 {
        let count = 1 + round % 4;
        let mut shapes = scene(&mut rng, count);
        // Flat shapes on integer planes beside the quadrics, every other round.
        if round % 2 == 1 && count < 4 {
            let c = floor(point(&mut rng, -4.0, 4.0));
            shapes.push(if round % 4 == 1 {
                Shape::Triangle(
                    Triangle::new([c, c + Vec3::X * 2.0, c + Vec3::Y * 2.0], None, None).unwrap(),
                )
            } else {
                let square = [c, c + Vec3::X, c + Vec3::X + Vec3::Z, c + Vec3::Z];
                Shape::Polygon(Polygon::new(&square).unwrap())
            });
        }
        let flat = Accelerator::new(shapes.clone());
        assert!(flat.is_flat(), "round {round}: {shapes:?}");
        let tree = Accelerator::new(shapes).through_the_tree();
        for k in 0..1_000 {
            let rays = packet(&mut rng, k % 2 == 0);
            let active = [0b1111, 0b0101, 0b1000][k % 3];
            let (a, b) = (
                flat.closest_hit_packet(&rays, active),
                tree.closest_hit_packet(&rays, active),
            );
            for lane in 0..PACKET_LANES {
                let bits =
                    |h: Option<(u32, ShapeHit)>| h.map(|(id, h)| (id, h.t.to_bits(), h.param));
                assert_eq!(bits(a[lane]), bits(b[lane]), "round {round}, packet {k}");
                hits += usize::from(a[lane].is_some());
                let ray = &rays[lane];
                let t_min = [0.0, 0.5, 3.0][k % 3];
                let t_max = match k % 4 {
                    0 => f32::INFINITY,
                    // At the hit itself: `t < t_max` fails there.
                    1 => a[lane].map_or(7.0, |(_, h)| h.t),
                    _ => uniform(&mut rng, 0.0, 25.0),
                };
                assert_eq!(
                    bits(flat.closest_hit(ray, t_min, t_max)),
                    bits(tree.closest_hit(ray, t_min, t_max)),
                    "round {round}, packet {k}, lane {lane}"
                );
                let any = flat.any_hit(ray, t_min, t_max, |id| id % 2 == 1);
                assert_eq!(any, tree.any_hit(ray, t_min, t_max, |id| id % 2 == 1));
            }
            let t_max = [0; PACKET_LANES].map(|_| uniform(&mut rng, 0.0, 25.0));
            let shadowed = flat.any_hit_packet(&rays, &t_max, active);
            assert_eq!(shadowed, tree.any_hit_packet(&rays, &t_max, active));
            blocked += shadowed.count_ones();
        }
    }
    assert!(
        hits > 10_000 && blocked > 5_000,
        "{hits} hits, {blocked} blocked: the test sees too little"
    );
    // Five bounded shapes, or a kind whose hits may leave its box, take the tree.
    assert!(!Accelerator::new(scene(&mut rng, 5)).is_flat());
}

/// An untextured hit skips (u, v) and dP/du, dP/dv, but its point and normals
/// are the full hit geometry's, to the bit, for every kind that skips them
/// (spheres, planes, cylinders, cones, discs) and the others; so are the
/// point and normal `plain_point_normal` answers for the plain kinds (and
/// boxes), which have one normal.
#[test]
fn untextured_hits_keep_the_full_point_and_normals() {
    let mut rng = SplitMix64::new(29);
    let mut cones = 0;
    let mut plain = 0;
    for _ in 0..20 {
        let mut shapes = scene(&mut rng, 8);
        let c = point(&mut rng, -5.0, 5.0);
        let tip = c + point(&mut rng, -2.0, 2.0);
        shapes.push(Shape::Cone(Box::new(Cone::new(0.8, c, -0.3, tip).unwrap())));
        for k in 0..500 {
            for ray in packet(&mut rng, k % 2 == 0) {
                for shape in &shapes {
                    let Some(hit) = shape.intersect(&ray, 0.0, f32::INFINITY) else {
                        continue;
                    };
                    let (full, _) = shape.hit_surface(&ray, &hit);
                    let (bare, _) = shape.hit_surface_untextured(&ray, &hit);
                    let bits = |v: Vec3| [v.x, v.y, v.z].map(f32::to_bits);
                    assert_eq!(bits(full.point), bits(bare.point), "{shape:?} {ray:?}");
                    assert_eq!(bits(full.geometric_normal), bits(bare.geometric_normal));
                    assert_eq!(bits(full.shading_normal), bits(bare.shading_normal));
                    cones += usize::from(matches!(shape, Shape::Cone(_)));
                    let is_plain = matches!(
                        shape,
                        Shape::Sphere(_)
                            | Shape::Plane(_)
                            | Shape::Box(_)
                            | Shape::Cone(_)
                            | Shape::Disc(_)
                    );
                    let answer = shape.plain_point_normal(&ray, &hit);
                    assert_eq!(answer.is_some(), is_plain, "{shape:?}");
                    if let Some((p, normal)) = answer {
                        assert_eq!(bits(full.point), bits(p), "{shape:?} {ray:?}");
                        assert_eq!(bits(full.geometric_normal), bits(normal));
                        assert_eq!(bits(full.shading_normal), bits(normal));
                        plain += 1;
                    }
                }
            }
        }
    }
    assert!(
        cones > 1_000 && plain > 10_000,
        "only {cones} cone hits, {plain} plain hits: the test sees too little"
    );
}
