//! Coincident surfaces: which of two hits at the same distance is the one
//! seen, the way Rayshade decides it (see [`TieClass`]).
//!
//! Rayshade computes the distances of an object standing on another (a
//! glass's bottom disc on a table's top) alike in double precision, so they
//! tie exactly and the rule of its tests decides. Ours differ by rounding
//! (f32, other orders of operations, a transformed ray), and the order of
//! the BVH's leaves would decide instead: speckle. So hits closer together
//! than [`TIE`] of their distance count as a tie, and a tie goes to the shape
//! with the higher [`rank`]. A nearer hit beyond the tie wins as before; the
//! walk only has to look a little past the nearest hit so far
//! ([`tie_bound`]), and ranks are looked at only when two hits tie.

use crate::geometry::{Shape, ShapeHit, TieClass};

/// Hits nearer to each other than this fraction of their distance are the
/// same surface: about eight f32 roundings, far less than the 1e-5 Rayshade
/// tells surfaces apart by at unit distances.
pub(crate) const TIE: f32 = 1.0 / (1u32 << 20) as f32;

/// How far past a hit at `t` the walk still looks for a tying one, at most
/// the query's own `t_max`.
#[inline(always)]
pub(crate) fn tie_bound(t: f32, t_max: f32) -> f32 {
    let bound = t + t.abs() * TIE;
    if bound < t_max {
        bound
    } else {
        t_max
    }
}

/// Hits below this are nearer than a hit at `t` by more than a tie.
#[inline(always)]
pub(crate) fn tie_floor(t: f32) -> f32 {
    t - t.abs() * TIE
}

/// Offers `hit` of shape `id` (`shapes` indexed by id), found before the
/// last bound returned, to the nearest hit so far `best`, whose
/// [`tie_floor`] is `floor` (`t_max` while there is none): taken if nearer
/// beyond a tie, or tying with the higher [`rank`] (the nearer if either is
/// curved). If taken, the new bound to look for hits within.
#[inline(always)]
pub(crate) fn offer(
    shapes: &[Shape],
    best: &mut Option<(u32, ShapeHit)>,
    floor: &mut f32,
    t_max: f32,
    id: u32,
    hit: ShapeHit,
) -> Option<f32> {
    if hit.t < *floor || loses_tie(shapes, best, id, &hit) {
        *floor = tie_floor(hit.t);
        *best = Some((id, hit));
        Some(tie_bound(hit.t, t_max))
    } else {
        None
    }
}

/// Whether `best` loses a tie with `hit` of shape `id`.
#[cold]
fn loses_tie(shapes: &[Shape], best: &Option<(u32, ShapeHit)>, id: u32, hit: &ShapeHit) -> bool {
    let Some((best_id, best)) = best else {
        return false;
    };
    match (
        rank(&shapes[id as usize], id, hit),
        rank(&shapes[*best_id as usize], *best_id, best),
    ) {
        (Some(rank), Some(best_rank)) => rank > best_rank,
        _ => hit.t < best.t,
    }
}

/// The rank of shape `id` (in the order written) hit by `hit`: of two tying
/// hits the higher rank is seen. A class that takes ties beats the others;
/// within it the first written wins (Rayshade tests a list from the last
/// written, and the last tested takes the tie), within the others the last
/// written (tested first, it keeps the tie). `None` for a curved surface.
#[cold]
pub(crate) fn rank(shape: &Shape, id: u32, hit: &ShapeHit) -> Option<u64> {
    let class = shape.tie_class(hit);
    let order = match class {
        TieClass::Curved => return None,
        TieClass::TakesTies => u32::MAX - id,
        TieClass::Unbounded | TieClass::KeepsFirst => id,
    };
    Some(((class as u64) << 32) | order as u64)
}

#[cfg(test)]
mod tests {
    use super::super::Accelerator;
    use crate::geometry::{AxisBox, Disc, Plane, Polygon, Shape, Triangle};
    use crate::math::{Ray, Vec3, PACKET_LANES};

    /// Coincident surfaces at z = 0 (a box's top, the others lying in the
    /// plane), each covering the square |x|, |y| < 1 seen from above.
    fn kind(name: &str) -> Shape {
        let z = |x: f32, y: f32| Vec3::new(x, y, 0.0);
        match name {
            "disc" => Shape::Disc(Disc::new(z(0.0, 0.0), Vec3::new(0.0, 0.0, 1.0), 1.5).unwrap()),
            "box" => Shape::Box(AxisBox::new(Vec3::new(-1.2, -1.2, -1.0), z(1.2, 1.2)).unwrap()),
            "plane" => Shape::Plane(Plane::new(z(0.0, 0.0), Vec3::new(0.0, 0.0, 1.0)).unwrap()),
            "polygon" => Shape::Polygon(
                Polygon::new(&[z(-1.2, -1.2), z(1.2, -1.2), z(1.2, 1.2), z(-1.2, 1.2)]).unwrap(),
            ),
            "triangle" => Shape::Triangle(
                Triangle::new([z(-3.0, -3.0), z(3.0, -3.0), z(0.0, 3.0)], None, None).unwrap(),
            ),
            _ => unreachable!(),
        }
    }

    /// Rays from above (and off the vertical, so that every rounding of the
    /// distances differs) through points of the square.
    fn rays() -> Vec<Ray> {
        let mut rays = Vec::new();
        for i in 0..16 {
            for j in 0..16 {
                let target = Vec3::new(-0.9 + 0.12 * i as f32, -0.9 + 0.12 * j as f32, 0.0);
                let eye = Vec3::new(0.37, -0.21, 6.3);
                rays.push(Ray::new(eye, (target - eye).normalize()));
            }
        }
        rays
    }

    /// The id every ray sees, single and in packets of four alike.
    fn seen(shapes: Vec<Shape>) -> Vec<u32> {
        let accel = Accelerator::new(shapes);
        let rays = rays();
        let single: Vec<u32> = rays
            .iter()
            .map(|r| accel.closest_hit(r, 0.0, f32::INFINITY).expect("a hit").0)
            .collect();
        for (k, four) in rays.chunks(PACKET_LANES).enumerate() {
            let four: [Ray; PACKET_LANES] = four.try_into().unwrap();
            let hits = accel.closest_hit_packet(&four, 0b1111);
            for lane in 0..PACKET_LANES {
                assert_eq!(
                    hits[lane].map(|h| h.0),
                    Some(single[k * PACKET_LANES + lane]),
                    "ray {}: packet and single ray disagree",
                    k * PACKET_LANES + lane
                );
            }
        }
        single
    }

    /// Rayshade 4.0.6's winner (measured: green first, red second, both
    /// orders, at the top level, in lists and instances, moved and turned).
    #[test]
    fn ties_go_to_the_surface_rayshade_shows() {
        // (first written, second written, winner in either order or "first")
        let cases = [
            ("disc", "box", "disc"),
            ("disc", "plane", "disc"),
            ("disc", "polygon", "first"),
            ("disc", "triangle", "first"),
            ("polygon", "triangle", "first"),
            ("polygon", "box", "polygon"),
            ("triangle", "box", "triangle"),
            ("polygon", "plane", "polygon"),
            ("triangle", "plane", "triangle"),
            ("plane", "box", "plane"),
        ];
        for (a, b, winner) in cases {
            for (first, second) in [(a, b), (b, a)] {
                let ids = seen(vec![kind(first), kind(second)]);
                let expected = match winner {
                    "first" => 0,
                    w if w == first => 0,
                    _ => 1,
                };
                let wrong = ids.iter().filter(|&&id| id != expected).count();
                assert_eq!(
                    wrong, 0,
                    "{first} then {second}: {wrong} rays see the loser"
                );
            }
        }
    }

    /// Two boxes sharing a face: the last written is seen (Rayshade tests a
    /// list from its end, and a box keeps the hit it has).
    #[test]
    fn of_two_boxes_sharing_a_face_the_last_written_shows() {
        let lower =
            || Shape::Box(AxisBox::new(Vec3::splat(-1.2), Vec3::new(1.2, 1.2, 0.0)).unwrap());
        let upper_half = || {
            Shape::Box(AxisBox::new(Vec3::new(-1.2, -1.2, -0.5), Vec3::new(1.2, 1.2, 0.0)).unwrap())
        };
        assert!(seen(vec![lower(), upper_half()]).iter().all(|&id| id == 1));
        assert!(seen(vec![upper_half(), lower()]).iter().all(|&id| id == 1));
    }

    /// A sphere standing on a box (touching it at a point) and a box: the
    /// nearer is seen, as without the tie rule.
    #[test]
    fn curved_surfaces_leave_the_nearer_hit() {
        let sphere =
            Shape::Sphere(crate::geometry::Sphere::new(Vec3::new(0.0, 0.0, 1.0), 1.0).unwrap());
        let accel = Accelerator::new(vec![sphere, kind("box")]);
        for ray in rays() {
            let (id, hit) = accel.closest_hit(&ray, 0.0, f32::INFINITY).unwrap();
            let sphere_t = accel.shapes()[0]
                .intersect(&ray, 0.0, f32::INFINITY)
                .map(|h| h.t);
            let box_t = accel.shapes()[1]
                .intersect(&ray, 0.0, f32::INFINITY)
                .unwrap()
                .t;
            let nearest = match sphere_t {
                Some(s) if s < box_t => (0, s),
                _ => (1, box_t),
            };
            assert_eq!((id, hit.t), nearest);
        }
    }

    /// A surface nearer by more than a tie is seen whatever its kind.
    #[test]
    fn a_nearer_surface_beats_a_tie_winner() {
        let raised = Shape::Box(
            AxisBox::new(Vec3::new(-1.2, -1.2, -1.0), Vec3::new(1.2, 1.2, 1e-4)).unwrap(),
        );
        assert!(seen(vec![kind("disc"), raised]).iter().all(|&id| id == 1));
        let raised = Shape::Box(
            AxisBox::new(Vec3::new(-1.2, -1.2, -1.0), Vec3::new(1.2, 1.2, 1e-4)).unwrap(),
        );
        assert!(seen(vec![raised, kind("plane")]).iter().all(|&id| id == 0));
    }

    #[test]
    fn the_tie_zone_is_a_few_roundings_wide() {
        assert_eq!(super::tie_bound(1.0, f32::INFINITY), 1.0 + super::TIE);
        assert_eq!(super::tie_bound(1.0, 1.0), 1.0);
        assert!(1.0 - 4.0 * f32::EPSILON > super::tie_floor(1.0));
        assert!(0.999 < super::tie_floor(1.0));
    }
}
