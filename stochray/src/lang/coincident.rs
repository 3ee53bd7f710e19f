//! Primitives written twice in one list, exactly alike: Rayshade shows one of
//! them, always the same one, and so must we.
//!
//! Two objects with the same shape and the same transform, bit for bit, are
//! hit at the same distance by every ray, and which one Rayshade keeps
//! follows from two of its habits: a list (the world is one) tests its
//! objects from the last written to the first, a `grid`'s voxels from the
//! first to the last; and each primitive's test takes a hit at the distance
//! found so far, or not. Spheres, cylinders, cones, boxes and tori do not
//! (the copy tested first stays: the last written in a list, the first in a
//! grid), discs do (the copy tested last: the first written in a list, the
//! last in a grid), and of triangles and polygons the first written is seen
//! either way (all measured on Rayshade 4.0.6, two copies with different
//! surfaces). The hidden copy is never seen, and a ray leaving the seen one
//! steps past it as well, so it is dropped here. Left in, the tie would be
//! broken by the order of the BVH's leaves instead, which moves whenever the
//! objects around change (a run of triangles becoming one mesh, say):
//! program-written files (atoms clamped into a box, bonds written twice)
//! hold many such copies.

use std::collections::HashMap;

use crate::scene::description::{ObjectDesc, ShapeDesc};

/// Where the objects are: Rayshade tests a grid's in the order written, a
/// list's the other way round.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Aggregate {
    /// A `list`, or the top level.
    List,
    Grid,
}

/// Drops from `objects` every primitive that a copy of it (same shape and
/// transform, bit for bit) hides, keeping the order of the rest.
pub(super) fn drop_hidden_copies(objects: &mut Vec<ObjectDesc>, aggregate: Aggregate) {
    if objects.len() < 2 {
        return;
    }
    let mut words = Vec::new();
    let mut other = Vec::new();
    // The key's hash to the copy seen so far; a different key with the same
    // hash (unheard of with 64 bits) only keeps an object it could drop.
    let mut seen: HashMap<u64, usize> = HashMap::new();
    let mut hidden = vec![false; objects.len()];
    let mut any = false;
    for k in 0..objects.len() {
        words.clear();
        let Some(first_shown) = geometry_words(&objects[k], aggregate, &mut words) else {
            continue;
        };
        let hash = hash_words(&words);
        let Some(&earlier) = seen.get(&hash) else {
            seen.insert(hash, k);
            continue;
        };
        other.clear();
        geometry_words(&objects[earlier], aggregate, &mut other);
        if other != words {
            continue;
        }
        any = true;
        if first_shown {
            hidden[k] = true;
        } else {
            hidden[earlier] = true;
            seen.insert(hash, k);
        }
    }
    if any {
        let mut k = 0;
        objects.retain(|_| {
            k += 1;
            !hidden[k - 1]
        });
    }
}

/// The bits of `object`'s shape and placement, written into `words`, and
/// whether Rayshade shows the first written of its copies in `aggregate`;
/// `None` (nothing to compare) for aggregates, instances, files, moving
/// objects and planes (Rayshade tests unbounded objects apart from the rest).
fn geometry_words(object: &ObjectDesc, aggregate: Aggregate, words: &mut Vec<u32>) -> Option<bool> {
    if object.motion.is_some() {
        return None;
    }
    // A grid tests its objects in the order written, a list the other way.
    let in_order = aggregate == Aggregate::Grid;
    let mut put = |values: &[f32]| words.extend(values.iter().map(|v| v.to_bits()));
    match &object.shape {
        ShapeDesc::Sphere { center, radius } => {
            put(&[1.0, *radius, center.x, center.y, center.z]);
        }
        ShapeDesc::Triangle {
            vertices,
            normals,
            uvs,
        } => {
            put(&[2.0]);
            for v in vertices {
                put(&[v.x, v.y, v.z]);
            }
            if let Some(normals) = normals {
                for n in normals {
                    put(&[n.x, n.y, n.z]);
                }
            }
            if let Some(uvs) = uvs {
                for uv in uvs {
                    put(&[uv.x, uv.y]);
                }
            }
            put(&[normals.is_some() as u8 as f32, uvs.is_some() as u8 as f32]);
        }
        ShapeDesc::Polygon { vertices } => {
            put(&[3.0, vertices.len() as f32]);
            for v in vertices {
                put(&[v.x, v.y, v.z]);
            }
        }
        ShapeDesc::Disc {
            center,
            normal,
            radius,
        } => put(&[
            4.0, *radius, center.x, center.y, center.z, normal.x, normal.y, normal.z,
        ]),
        ShapeDesc::Box { corner_a, corner_b } => put(&[
            5.0, corner_a.x, corner_a.y, corner_a.z, corner_b.x, corner_b.y, corner_b.z,
        ]),
        ShapeDesc::Cylinder {
            radius,
            bottom,
            top,
        } => put(&[
            6.0, *radius, bottom.x, bottom.y, bottom.z, top.x, top.y, top.z,
        ]),
        ShapeDesc::Cone {
            base_radius,
            base,
            apex_radius,
            apex,
        } => put(&[
            7.0,
            *base_radius,
            base.x,
            base.y,
            base.z,
            *apex_radius,
            apex.x,
            apex.y,
            apex.z,
        ]),
        ShapeDesc::Torus {
            swept_radius,
            tube_radius,
            center,
            up,
        } => put(&[
            8.0,
            *swept_radius,
            *tube_radius,
            center.x,
            center.y,
            center.z,
            up.x,
            up.y,
            up.z,
        ]),
        _ => return None,
    }
    let t = &object.transform;
    for row in [t.rows[0], t.rows[1], t.rows[2], t.translation] {
        put(&[row.x, row.y, row.z]);
    }
    Some(match &object.shape {
        ShapeDesc::Triangle { .. } | ShapeDesc::Polygon { .. } => true,
        ShapeDesc::Disc { .. } => !in_order,
        _ => in_order,
    })
}

/// FNV-1a over the words: a key is a few dozen words, hashed once.
fn hash_words(words: &[u32]) -> u64 {
    words.iter().fold(0xcbf2_9ce4_8422_2325, |h, &w| {
        (h ^ u64::from(w)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::lang::parse_str;
    use crate::scene::description::{ObjectDesc, ShapeDesc};

    const SURFACES: &str = "surface red diffuse 1 0 0\nsurface green diffuse 0 1 0\n\
                            surface blue diffuse 0 0 1\n";

    fn objects(body: &str) -> Vec<ObjectDesc> {
        parse_str(&format!("{SURFACES}{body}"), "test.ray", Path::new("."))
            .expect("parses")
            .objects
    }

    fn surface_names(objects: &[ObjectDesc], body: &str) -> Vec<String> {
        let desc =
            parse_str(&format!("{SURFACES}{body}"), "test.ray", Path::new(".")).expect("parses");
        objects
            .iter()
            .map(|o| {
                let id = o.surface.expect("a named surface");
                desc.surfaces[id.0 as usize]
                    .name
                    .clone()
                    .unwrap_or_default()
            })
            .collect()
    }

    fn children(object: &ObjectDesc) -> &[ObjectDesc] {
        match &object.shape {
            ShapeDesc::List { children, .. } => children,
            other => panic!("not a list: {other:?}"),
        }
    }

    #[test]
    fn the_last_copy_is_kept_at_the_top_level_and_in_a_list() {
        let body = "sphere red 1 0 0 0\nsphere green 1 0 0 0\nsphere blue 1 0 0 0\n\
                    sphere red 1 3 0 0\n";
        let top = objects(body);
        assert_eq!(surface_names(&top, body), ["blue", "red"]);
        let listed = format!("list\n{body}end\n");
        let list = objects(&listed);
        assert_eq!(surface_names(children(&list[0]), &listed), ["blue", "red"]);
    }

    #[test]
    fn the_first_copy_is_kept_in_a_grid() {
        let body = "grid 2 2 2\nsphere red 1 0 0 0\nsphere green 1 0 0 0\n\
                    sphere blue 1 0 0 0\nsphere red 1 3 0 0\nend\n";
        let grid = objects(body);
        assert_eq!(surface_names(children(&grid[0]), body), ["red", "red"]);
    }

    #[test]
    fn of_triangles_and_polygons_the_first_copy_is_kept_and_of_discs_the_one_tested_last() {
        let body = "triangle red 0 0 0 1 0 0 0 1 0\ntriangle green 0 0 0 1 0 0 0 1 0\n\
                    poly blue 0 0 0 1 0 0 1 1 0\npoly red 0 0 0 1 0 0 1 1 0\n\
                    disc green 1 0 0 0 0 0 1\ndisc blue 1 0 0 0 0 0 1\n";
        assert_eq!(
            surface_names(&objects(body), body),
            ["red", "blue", "green"]
        );
        let grid = format!("grid 1 1 1\n{body}end\n");
        let children = children(&objects(&grid)[0]).to_vec();
        assert_eq!(surface_names(&children, &grid), ["red", "blue", "blue"]);
    }

    #[test]
    fn objects_placed_or_shaped_apart_by_one_bit_are_all_kept() {
        let body = "sphere red 1 0 0 0\nsphere green 1 0 0 0 translate 0 0 0.000001\n\
                    sphere blue 1.0000001 0 0 0\ndisc red 1 0 0 0 0 0 1\n\
                    disc green 1 0 0 0 0 0 -1\ncylinder red 1 0 0 0 0 0 1\n\
                    cone red 1 0 0 0 0 0 0 1\nplane red 0 0 0 0 0 1\nplane green 0 0 0 0 0 1\n";
        assert_eq!(objects(body).len(), 9);
        // The same again, each written twice: one of each pair goes (the
        // planes, tested apart by Rayshade, stay).
        let twice: String = body.lines().flat_map(|l| [l, "\n", l, "\n"]).collect();
        assert_eq!(objects(&twice).len(), 9 + 2);
    }

    #[test]
    fn textures_do_not_keep_a_hidden_copy() {
        let body = "sphere red 1 0 0 0 texture checker green\nsphere blue 1 0 0 0\n";
        let top = objects(body);
        assert_eq!(top.len(), 1);
        assert!(top[0].textures.is_empty());
    }
}
