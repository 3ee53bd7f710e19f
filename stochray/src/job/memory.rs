//! The memory guard: a render that cannot fit is refused before anything is
//! allocated or decoded.

use std::collections::HashSet;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::scene::description::{InputFile, InputKind, ObjectDesc, SceneDescription, ShapeDesc};

/// An object's shape, its place in the BVH, its transform and surface, as
/// described and as built: 729-988 bytes allocated at the peak of the parse
/// and the build (spheres to cylinders; a list of one sphere 1 948 for the
/// two), 534-846 resident over 200 000 of a kind; cylinders 1 040 after the
/// merges of session 13, 1 093 (a list of one sphere 2 208 for the two) after
/// round 11's texture turns, one pointer more in every object's description
/// (measured by tests/memory_estimate.rs). (1.25 KiB refused 2.5 million
/// spheres under a 4 GB address-space cap as 3.0 GiB; they took 1.2 GB
/// resident, 1.9 GiB of address space.)
const BYTES_PER_OBJECT: u64 = 1120;
/// A triangle of a run of triangles, or a ball of a blob: 150 bytes
/// allocated a triangle; 184 and 147 resident (a million-triangle mesh:
/// 114 MiB resident, 115 MiB of address space beyond an empty scene's).
const BYTES_PER_ELEMENT: u64 = 192;
/// An object with textures builds a textured wrapper of its own: a textured
/// sphere allocated 4 117 bytes in all; 3.3 KB resident for the first
/// texture, 0.1 KB for each further one.
const BYTES_PER_TEXTURED_OBJECT: u64 = 4096;
const BYTES_PER_TEXTURE: u64 = 128;
/// A polygon's vertices beyond its object: a quadrilateral allocated 1 100
/// bytes in all (its vertices described and built, the outline's 2D copy,
/// and the frame a polygon under a transform is intersected in).
const BYTES_PER_POLYGON_VERTEX: u64 = 64;

/// Refuses a render of `desc` whose film (`film_pixels` of the region with
/// its filter margin; with AOV channels if `aovs`), objects and decoded image
/// textures need more than `limit` bytes (`None`: [`default_memory_limit`]).
pub fn check_memory(
    desc: &SceneDescription,
    film_pixels: (u32, u32),
    limit: Option<u64>,
    aovs: bool,
) -> Result<()> {
    let limit = limit.unwrap_or_else(default_memory_limit);
    let (width, height) = film_pixels;
    let frame = crate::render::frame_memory_bytes(width, height, aovs);
    let (objects, object_bytes) = described_objects(desc);
    let needed = frame.saturating_add(object_bytes);
    if needed > limit {
        return Err(Error::Usage(format!(
            "this render needs about {} ({width}x{height} pixels, {objects} objects), more than the limit of {} (see --max-memory)",
            bytes_text(needed),
            bytes_text(limit)
        )));
    }
    check_texture_memory(&desc.input_files(), needed, limit)
}

/// The objects `desc` holds, however nested, and the bytes they need built:
/// the children of aggregates and CSG objects, each triangle of a run of
/// triangles and each ball of a blob (a `list` of a million spheres is a
/// million objects, not one); a named object's body once however often it is
/// instanced. Without recursion, so deep chains cost no stack.
fn described_objects(desc: &SceneDescription) -> (u64, u64) {
    let mut count = 0u64;
    let mut bytes = 0u64;
    let mut visited = HashSet::new();
    let mut pending: Vec<&ObjectDesc> = desc.objects.iter().collect();
    while let Some(object) = pending.pop() {
        count += 1;
        bytes = bytes.saturating_add(BYTES_PER_OBJECT);
        if !object.textures.is_empty() {
            bytes = bytes.saturating_add(
                BYTES_PER_TEXTURED_OBJECT + BYTES_PER_TEXTURE * object.textures.len() as u64,
            );
        }
        let elements = match &object.shape {
            ShapeDesc::List { children, .. } | ShapeDesc::Csg { children, .. } => {
                pending.extend(children);
                0
            }
            ShapeDesc::Instance { object: body, .. } => {
                if visited.insert(Arc::as_ptr(body)) {
                    pending.push(body);
                }
                0
            }
            ShapeDesc::TriangleList(list) => list.places.len() as u64,
            ShapeDesc::Blob { metaballs, .. } => metaballs.len() as u64,
            ShapeDesc::Polygon { vertices } => {
                bytes = bytes
                    .saturating_add(BYTES_PER_POLYGON_VERTEX.saturating_mul(vertices.len() as u64));
                0
            }
            _ => 0,
        };
        count += elements;
        bytes = bytes.saturating_add(BYTES_PER_ELEMENT.saturating_mul(elements));
    }
    (count, bytes)
}

/// Image textures decoded and mip-mapped, counted from their headers against
/// the memory `limit` (with `needed` already taken) before any is decoded.
fn check_texture_memory(files: &[InputFile], needed: u64, limit: u64) -> Result<()> {
    let mut total = needed;
    for file in files.iter().filter(|f| f.kind == InputKind::Image) {
        let Some((width, height)) = crate::image_io::image_dimensions(&file.path) else {
            continue;
        };
        total = total.saturating_add(crate::image_io::decoded_image_bytes(width, height));
        if total > limit {
            return Err(Error::scene(
                &file.location,
                format!(
                    "{}: a {width}x{height} image texture; decoded and mip-mapped with the rest of the render it needs about {}, more than the limit of {} (see --max-memory)",
                    file.path.display(),
                    bytes_text(total),
                    bytes_text(limit)
                ),
            ));
        }
    }
    Ok(())
}

/// Half the physical memory (from /proc/meminfo), or 8 GiB where that is
/// unknown; under an address-space limit (`ulimit -v`), at most three
/// quarters of it (the rest is for code, stacks and allocator slack).
pub fn default_memory_limit() -> u64 {
    let physical = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|info| {
            let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib * 1024 / 2)
        })
        .unwrap_or(8 << 30);
    match crate::files::address_space_limit() {
        Some(cap) => physical.min(cap / 4 * 3),
        None => physical,
    }
}

/// "1.5 GiB"-style sizes for messages.
pub fn bytes_text(bytes: u64) -> String {
    let gib = bytes as f64 / f64::from(1u32 << 30);
    if gib >= 1.0 {
        format!("{gib:.1} GiB")
    } else if bytes >= 1 << 20 {
        format!("{:.0} MiB", bytes as f64 / f64::from(1u32 << 20))
    } else {
        format!("{:.0} KiB", bytes as f64 / 1024.0)
    }
}
