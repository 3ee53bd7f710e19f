//! The boxes Rayshade gives its objects, which decide where a plane inside
//! an aggregate can be seen (`geometry::gated`).
//!
//! Rayshade bounds every object by its own primitive's or aggregate's box,
//! widened by its EPSILON (1e-5), carried through the object's transform as
//! the box around the eight transformed corners (bounds.c `BoundsTransform`)
//! and widened again (geom.c `GeomBounds`, `GeomComputeBounds`). An
//! aggregate's box is the union of its bounded members' boxes; an instance's
//! is its body's, carried through the instance's transform. So a turned
//! instance has a box larger than its turned parts, and a slanted cylinder
//! the box of its canonical box turned (cylinder.c `CylinderBounds`).

use std::collections::HashMap;

use crate::geometry::{place_untextured, rayshade_axis_frame};
use crate::math::{Aabb, Transform, Vec3};
use crate::scene::description::{CsgOperation, ObjectDesc, ShapeDesc};

/// Rayshade's EPSILON, by which every object's box is widened twice.
const EPSILON: f64 = 1e-5;

/// An object's box as Rayshade computes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum RayshadeBox {
    Bounded(Aabb),
    /// A plane, or an aggregate of nothing but unbounded objects.
    Unbounded,
    /// Not computed here (height fields, meshes, moving objects): the
    /// builder takes the box of the parts as placed instead.
    Unknown,
}

/// A box in double precision, as Rayshade keeps its boxes.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    low: [f64; 3],
    high: [f64; 3],
}

impl Bounds {
    fn around(points: impl IntoIterator<Item = Vec3>) -> Option<Bounds> {
        let mut b: Option<Bounds> = None;
        for p in points {
            let p = [p.x as f64, p.y as f64, p.z as f64];
            let b = b.get_or_insert(Bounds { low: p, high: p });
            b.low = std::array::from_fn(|i| b.low[i].min(p[i]));
            b.high = std::array::from_fn(|i| b.high[i].max(p[i]));
        }
        b
    }

    fn from_aabb(b: Aabb) -> Bounds {
        Bounds {
            low: [b.min.x as f64, b.min.y as f64, b.min.z as f64],
            high: [b.max.x as f64, b.max.y as f64, b.max.z as f64],
        }
    }

    fn union(self, o: Bounds) -> Bounds {
        Bounds {
            low: std::array::from_fn(|i| self.low[i].min(o.low[i])),
            high: std::array::from_fn(|i| self.high[i].max(o.high[i])),
        }
    }

    fn widened(self, by: f64) -> Bounds {
        Bounds {
            low: self.low.map(|l| l - by),
            high: self.high.map(|h| h + by),
        }
    }

    /// `BoundsTransform`: the box of the eight transformed corners.
    fn transformed(self, t: &Transform) -> Bounds {
        let rows = [t.rows[0], t.rows[1], t.rows[2]];
        let origin = [t.translation.x, t.translation.y, t.translation.z];
        let mut out = Bounds {
            low: origin.map(f64::from),
            high: origin.map(f64::from),
        };
        for (i, row) in rows.iter().enumerate() {
            let row = [row.x as f64, row.y as f64, row.z as f64];
            for (j, m) in row.into_iter().enumerate() {
                let (a, b) = (m * self.low[j], m * self.high[j]);
                out.low[i] += a.min(b);
                out.high[i] += a.max(b);
            }
        }
        out
    }

    /// Rounded outwards to single precision.
    fn to_aabb(self) -> Aabb {
        let down = |x: f64| {
            let f = x as f32;
            if f as f64 > x {
                f.next_down()
            } else {
                f
            }
        };
        let up = |x: f64| {
            let f = x as f32;
            if (f as f64) < x {
                f.next_up()
            } else {
                f
            }
        };
        Aabb {
            min: Vec3::new(down(self.low[0]), down(self.low[1]), down(self.low[2])),
            max: Vec3::new(up(self.high[0]), up(self.high[1]), up(self.high[2])),
        }
    }
}

/// What Rayshade knows of a box while combining them: CSG intersections
/// of disjoint boxes and of an unbounded operand come out empty, which
/// Rayshade then takes for unbounded.
#[derive(Clone, Copy, Debug)]
enum Known {
    Bounded(Bounds),
    Unbounded,
    Unknown,
}

/// Rayshade's box of `object` in the space it is written in (its own
/// transform included).
pub(crate) fn rayshade_box(object: &ObjectDesc) -> RayshadeBox {
    match object_bounds(object) {
        Known::Bounded(b) => RayshadeBox::Bounded(b.to_aabb()),
        Known::Unbounded => RayshadeBox::Unbounded,
        Known::Unknown => RayshadeBox::Unknown,
    }
}

/// Whether `object` is, or holds as the builder flattens it (through lists
/// and instances, a CSG object counting as one), an object Rayshade counts as
/// unbounded: a plane, or a CSG object it gives no box, such as
/// `intersect(plane, box)` although every hit of that lies in the box.
/// Transforms and motion do not change that. `cache` keeps the answers by
/// the object's address, so that shared bodies instanced at every level of
/// a nested plant are asked once each: it must not outlive the objects (the
/// builder keeps one for the description it builds).
pub(crate) fn holds_unbounded(
    object: &ObjectDesc,
    cache: &mut HashMap<*const ObjectDesc, bool>,
) -> bool {
    let children = match &object.shape {
        ShapeDesc::List { children, .. } => children.as_slice(),
        ShapeDesc::Instance { object: body, .. } => std::slice::from_ref(body.as_ref()),
        ShapeDesc::Plane { .. } => return true,
        csg @ ShapeDesc::Csg { .. } => return matches!(own_bounds(csg), Known::Unbounded),
        // Bounded, or (height fields, meshes) bounded by their parts.
        _ => return false,
    };
    // Only aggregates are remembered: the leaves answer at once.
    let key = object as *const ObjectDesc;
    if let Some(&known) = cache.get(&key) {
        return known;
    }
    let found = children.iter().any(|c| holds_unbounded(c, cache));
    cache.insert(key, found);
    found
}

fn object_bounds(object: &ObjectDesc) -> Known {
    if object.motion.is_some() {
        return Known::Unknown;
    }
    let own = match own_bounds(&object.shape) {
        Known::Bounded(b) => b,
        other => return other,
    };
    let mut b = own.widened(EPSILON);
    if !object.transform.is_identity() {
        b = b.transformed(&object.transform);
    }
    Known::Bounded(b.widened(EPSILON))
}

/// The box of the primitive or aggregate itself (Rayshade's `bounds` method).
fn own_bounds(shape: &ShapeDesc) -> Known {
    let bounded = |b: Option<Bounds>| b.map_or(Known::Unbounded, Known::Bounded);
    match shape {
        ShapeDesc::Plane { .. } => Known::Unbounded,
        ShapeDesc::Sphere { center, radius } => {
            let r = Vec3::splat(*radius);
            bounded(Bounds::around([*center - r, *center + r]))
        }
        ShapeDesc::Box { corner_a, corner_b } => bounded(Bounds::around([*corner_a, *corner_b])),
        ShapeDesc::Triangle { vertices, .. } => bounded(Bounds::around(vertices.iter().copied())),
        ShapeDesc::Polygon { vertices } => bounded(Bounds::around(vertices.iter().copied())),
        ShapeDesc::TriangleList(list) => bounded(Bounds::around(
            list.mesh
                .positions
                .iter()
                .map(|&[x, y, z]| Vec3::new(x, y, z)),
        )),
        ShapeDesc::Cylinder {
            radius,
            bottom,
            top,
        } => {
            // The canonical cylinder's box [-1, 1]² × [0, 1] through
            // `CoordSysTransform` (radius, length, Rayshade's axis frame).
            let axis = *top - *bottom;
            let length = axis.length();
            if length <= 0.0 {
                return Known::Unknown;
            }
            let up = axis / length;
            let (u, v) = rayshade_axis_frame(up);
            let r = *radius as f64;
            let b = [bottom.x, bottom.y, bottom.z].map(f64::from);
            let u = [u.x, u.y, u.z].map(f64::from);
            let v = [v.x, v.y, v.z].map(f64::from);
            let a = [axis.x, axis.y, axis.z].map(f64::from);
            Known::Bounded(Bounds {
                low: std::array::from_fn(|i| b[i] - r * (u[i].abs() + v[i].abs()) + a[i].min(0.0)),
                high: std::array::from_fn(|i| b[i] + r * (u[i].abs() + v[i].abs()) + a[i].max(0.0)),
            })
        }
        // Discs, cones, tori, blobs: their tight boxes (Rayshade's may be a
        // little larger for slanted ones).
        ShapeDesc::Disc { .. }
        | ShapeDesc::Cone { .. }
        | ShapeDesc::Torus { .. }
        | ShapeDesc::Blob { .. } => match place_untextured(shape, &Transform::IDENTITY) {
            Ok(placed) => placed
                .bounds()
                .map_or(Known::Unknown, |b| Known::Bounded(Bounds::from_aabb(b))),
            Err(_) => Known::Unknown,
        },
        ShapeDesc::Heightfield { .. } | ShapeDesc::Mesh { .. } => Known::Unknown,
        ShapeDesc::List { children, .. } => {
            let mut union: Option<Bounds> = None;
            for child in children {
                match object_bounds(child) {
                    Known::Bounded(b) => union = Some(union.map_or(b, |u| u.union(b))),
                    Known::Unbounded => {}
                    Known::Unknown => return Known::Unknown,
                }
            }
            bounded(union)
        }
        ShapeDesc::Instance { object, .. } => object_bounds(object),
        ShapeDesc::Csg {
            operation,
            children,
        } => {
            let mut operands = children.iter().map(object_bounds);
            let Some(mut combined) = operands.next() else {
                return Known::Unknown;
            };
            for right in operands {
                combined = csg_bounds(*operation, combined, right);
            }
            combined
        }
    }
}

/// csg.c `CsgSetBounds`: a union's box is both boxes' (with an unbounded
/// operand's box as Rayshade marks it), an intersection's
/// their overlap (empty, so unbounded, if they do not meet or one is
/// unbounded), a difference's the first operand's.
fn csg_bounds(operation: CsgOperation, left: Known, right: Known) -> Known {
    use Known::*;
    match (operation, left, right) {
        (_, Unknown, _) | (_, _, Unknown) => Unknown,
        (CsgOperation::Difference, left, _) => left,
        (CsgOperation::Union, Bounded(a), Bounded(b)) => Bounded(a.union(b)),
        // The unbounded box (a plane's) runs in x from 1 down to -1 and is
        // empty in y and z, and the union takes it as it is: the bounded
        // box, stretched in x to meet [-1, 1].
        (CsgOperation::Union, Bounded(mut a), Unbounded)
        | (CsgOperation::Union, Unbounded, Bounded(mut a)) => {
            a.low[0] = a.low[0].min(1.0);
            a.high[0] = a.high[0].max(-1.0);
            Bounded(a)
        }
        (CsgOperation::Union, Unbounded, Unbounded) => Unbounded,
        (CsgOperation::Intersection, Bounded(a), Bounded(b)) => {
            let low = std::array::from_fn(|i| a.low[i].max(b.low[i]));
            let high = std::array::from_fn(|i| a.high[i].min(b.high[i]));
            if low[0] > high[0] {
                Unbounded
            } else {
                Bounded(Bounds { low, high })
            }
        }
        (CsgOperation::Intersection, _, _) => Unbounded,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::SourceLocation;

    fn object(shape: ShapeDesc, transform: Transform) -> ObjectDesc {
        let mut o = ObjectDesc::new(
            shape,
            None,
            SourceLocation::new(std::sync::Arc::from("t"), 1, 1),
        );
        o.transform = transform;
        o
    }

    /// The plane z = 0, untransformed.
    fn floor() -> ObjectDesc {
        object(
            ShapeDesc::Plane {
                point: Vec3::ZERO,
                normal: Vec3::Z,
            },
            Transform::IDENTITY,
        )
    }

    fn bounded(b: RayshadeBox) -> Aabb {
        match b {
            RayshadeBox::Bounded(b) => b,
            other => panic!("not bounded: {other:?}"),
        }
    }

    #[test]
    fn a_turned_instance_has_its_body_box_turned() {
        // A body with a plane and a 2 × 0.4 box along x, turned 45° about
        // z: the 8 corners of the body's box (x ∈ [-1, 1], y ∈ [-0.2, 0.2])
        // turned lie within ±(1 + 0.2)·√½ = ±0.8485 in x and y, where the
        // turned box itself reaches only as far.
        let body = object(
            ShapeDesc::List {
                children: vec![
                    object(
                        ShapeDesc::Box {
                            corner_a: Vec3::new(-1.0, -0.2, 0.0),
                            corner_b: Vec3::new(1.0, 0.2, 0.3),
                        },
                        Transform::IDENTITY,
                    ),
                    floor(),
                ],
                grid: None,
            },
            Transform::IDENTITY,
        );
        let turn = Transform::rotate(Vec3::Z, 45.0).unwrap();
        let instance = object(
            ShapeDesc::Instance {
                name: "thing".into(),
                object: std::sync::Arc::new(body),
            },
            turn,
        );
        let b = bounded(rayshade_box(&instance));
        // Widened by 1e-5 six times (the box primitive, the body list and
        // the instance, each twice), all but the last before the turn:
        // (1.2 + 2·5e-5)·√½ + 1e-5.
        let reach = (1.2 + 1e-4) * std::f64::consts::FRAC_1_SQRT_2 + 1e-5;
        for (got, want) in [(b.max.x, reach), (b.max.y, reach), (-b.min.x, reach)] {
            assert!((got as f64 - want).abs() < 1e-6, "{got} vs {want}");
        }
        // The turned corners' box is what Rayshade uses, not the turned
        // box's own extent along each axis, which is the same here; the
        // plane adds nothing (unbounded).
        assert!((b.max.z as f64 - (0.3 + 6e-5)).abs() < 1e-6);
    }

    #[test]
    fn planes_alone_are_unbounded_and_csg_intersections_of_disjoint_boxes_too() {
        let plane = floor();
        let list = object(
            ShapeDesc::List {
                children: vec![plane.clone()],
                grid: None,
            },
            Transform::IDENTITY,
        );
        assert_eq!(rayshade_box(&list), RayshadeBox::Unbounded);
        let sphere = |x: f32| {
            object(
                ShapeDesc::Sphere {
                    center: Vec3::new(x, 0.0, 0.0),
                    radius: 1.0,
                },
                Transform::IDENTITY,
            )
        };
        let apart = object(
            ShapeDesc::Csg {
                operation: CsgOperation::Intersection,
                children: vec![sphere(0.0), sphere(5.0)],
            },
            Transform::IDENTITY,
        );
        assert_eq!(rayshade_box(&apart), RayshadeBox::Unbounded);
        let with_plane = object(
            ShapeDesc::Csg {
                operation: CsgOperation::Union,
                children: vec![sphere(0.0), plane],
            },
            Transform::IDENTITY,
        );
        let b = bounded(rayshade_box(&with_plane));
        assert!((b.max.x - 1.0).abs() < 1e-4 && (b.min.x + 1.0).abs() < 1e-4);
    }

    #[test]
    fn a_slanted_cylinder_has_its_canonical_box_turned() {
        // Radius 0.5 from the origin to (1, 1, 1). Rayshade's frame for the
        // axis (1, 1, 1)/√3 (worked by hand from `RotationMatrix`): u =
        // (0.78868, −0.21132, −0.57735), v = (−0.21132, 0.78868, −0.57735).
        // The canonical box's corners reach 0.5·(|uᵢ| + |vᵢ|) about the
        // ends: 0.5 in x and y, 0.57735 in z, where the cylinder itself
        // reaches only 0.5·√(2/3) = 0.408 in each.
        let cylinder = object(
            ShapeDesc::Cylinder {
                radius: 0.5,
                bottom: Vec3::ZERO,
                top: Vec3::ONE,
            },
            Transform::IDENTITY,
        );
        let b = bounded(rayshade_box(&cylinder));
        // 2e-5: the two widenings by Rayshade's EPSILON.
        let near = |got: f32, want: f64| (got as f64 - want).abs() < 2e-5 + 1e-6;
        assert!(
            near(b.min.x, -0.5 - 2e-5) && near(b.max.y, 1.5 + 2e-5),
            "{b:?}"
        );
        assert!(
            near(b.min.z, -0.57735 - 2e-5) && near(b.max.z, 1.57735 + 2e-5),
            "{b:?}"
        );
    }

    #[test]
    fn csg_boxes_combine_the_operands_boxes_marks_and_all() {
        // bounds.c: a plane's box runs in x from 1 down to -1 (unbounded)
        // and CsgSetBounds combines it like any other box.
        let ball = || {
            object(
                ShapeDesc::Sphere {
                    center: Vec3::new(3.0, 0.0, 0.0),
                    radius: 0.5,
                },
                Transform::IDENTITY,
            )
        };
        let csg = |operation, children| {
            object(
                ShapeDesc::Csg {
                    operation,
                    children,
                },
                Transform::IDENTITY,
            )
        };
        // A union is bounded: the ball's box, stretched in x to meet 1 (the
        // measured image shows the plane from x = 1 to the ball). 4e-5: the
        // sphere's and the union's widenings by EPSILON.
        let b = bounded(rayshade_box(&csg(
            CsgOperation::Union,
            vec![floor(), ball()],
        )));
        let near = |got: f32, want: f64| (got as f64 - want).abs() < 4e-5 + 1e-6;
        assert!(near(b.min.x, 1.0) && near(b.max.x, 3.5), "{b:?}");
        assert!(near(b.min.y, -0.5) && near(b.max.y, 0.5), "{b:?}");
        // An intersection with a plane or a difference from one is
        // unbounded, though every hit of the intersection lies in the ball;
        // a difference takes its first operand's box.
        for (operation, children) in [
            (CsgOperation::Intersection, vec![floor(), ball()]),
            (CsgOperation::Intersection, vec![ball(), floor()]),
            (CsgOperation::Difference, vec![floor(), ball()]),
        ] {
            let cut = csg(operation, children);
            assert_eq!(rayshade_box(&cut), RayshadeBox::Unbounded, "{operation:?}");
            assert!(holds_unbounded(&cut, &mut HashMap::new()));
        }
        let b = bounded(rayshade_box(&csg(
            CsgOperation::Difference,
            vec![ball(), floor()],
        )));
        assert!(near(b.min.x, 2.5) && near(b.max.x, 3.5), "{b:?}");
        // A ball cut by a triangle (z = 0.5): the boxes' overlap, a slab,
        // which the enclosing list's box (and so the gate) follows.
        let triangle = object(
            ShapeDesc::Triangle {
                vertices: [
                    Vec3::new(-3.0, -3.0, 0.5),
                    Vec3::new(3.0, -3.0, 0.5),
                    Vec3::new(0.0, 3.0, 0.5),
                ],
                normals: None,
                uvs: None,
            },
            Transform::IDENTITY,
        );
        let big_ball = object(
            ShapeDesc::Sphere {
                center: Vec3::ZERO,
                radius: 2.0,
            },
            Transform::IDENTITY,
        );
        let b = bounded(rayshade_box(&csg(
            CsgOperation::Intersection,
            vec![big_ball, triangle],
        )));
        assert!(b.max.z - b.min.z < 1e-3, "{b:?}");
    }

    #[test]
    fn unbounded_objects_are_found_through_lists_and_instances_not_in_csg() {
        let plane = floor();
        let sphere = object(
            ShapeDesc::Sphere {
                center: Vec3::ZERO,
                radius: 1.0,
            },
            Transform::IDENTITY,
        );
        let list = |children| {
            object(
                ShapeDesc::List {
                    children,
                    grid: None,
                },
                Transform::IDENTITY,
            )
        };
        let body = std::sync::Arc::new(list(vec![sphere.clone(), plane.clone()]));
        let instance = object(
            ShapeDesc::Instance {
                name: "b".into(),
                object: body,
            },
            Transform::rotate(Vec3::Z, 30.0).unwrap(),
        );
        // (Objects that live as long as the cache: it knows them by address.)
        let (with_plane, without) = (list(vec![instance]), list(vec![sphere.clone()]));
        let mut cache = HashMap::new();
        assert!(holds_unbounded(&with_plane, &mut cache));
        assert!(!holds_unbounded(&without, &mut cache));
        // A union with a plane is bounded as a whole (its plane is gated
        // because its part is unbounded in stochray, not by this).
        let union = object(
            ShapeDesc::Csg {
                operation: CsgOperation::Union,
                children: vec![plane, sphere],
            },
            Transform::IDENTITY,
        );
        assert!(!holds_unbounded(&union, &mut HashMap::new()));
    }
}
