//! Indexed triangle meshes: one shape for a whole mesh, with shared vertex,
//! normal and (u, v) arrays, triangles as three vertex indices, and a BVH of
//! its own over its triangles.
//!
//! A triangle of a mesh is intersected and shaded exactly as a lone
//! [`super::Triangle`] with the same vertices (the same watertight test and
//! the same hit geometry, see `triangle.rs`), so turning a `.ray` triangle
//! list into a mesh changes no pixel; what changes is the memory: about 40
//! bytes a triangle (indices, a share of the vertices, BVH nodes) against
//! some 350 for a triangle shape in the scene's BVH. What a hit needs beyond
//! the vertices (the plane, unit normals) is computed when a ray hits, from
//! the shared arrays.
//!
//! The file formats are read in [`obj`] and [`ply`]; both give a
//! [`MeshData`].

mod builder;
pub mod obj;
pub mod ply;
pub use obj::MeshWarning;

use builder::BuildVertexHasher;
pub use builder::MeshBuilder;

use std::path::Path;

use super::triangle::{vertices_hit_geometry, RayShear, TriangleAttributes, TrianglePackets};
use super::{GeometryError, HitGeometry, ShapeHit, Transform};
use crate::accel::{Hierarchy, Leaves, GAP};
use crate::math::{Aabb, Color, Ray, Vec2, Vec3};

/// A mesh as a file describes it: vertex arrays and triangles as indices
/// into them. `normals`, `uvs` and `colors` are empty or hold one entry per
/// position.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    /// Linear RGB in [0, 1] (PLY vertex colours).
    pub colors: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl MeshData {
    /// The box around the vertices that triangles use; `None` for no triangle.
    pub fn bounds(&self) -> Option<Aabb> {
        let mut bounds = Aabb::EMPTY;
        for triangle in &self.triangles {
            for &i in triangle {
                bounds = bounds.grow(vec3(self.positions[i as usize]));
            }
        }
        (!self.triangles.is_empty()).then_some(bounds)
    }

    /// The mean vertex colour, if the vertices have colours.
    pub fn mean_color(&self) -> Option<Color> {
        if self.colors.is_empty() {
            return None;
        }
        let sum = self.colors.iter().fold([0.0f64; 3], |s, c| {
            [s[0] + c[0] as f64, s[1] + c[1] as f64, s[2] + c[2] as f64]
        });
        let n = self.colors.len() as f64;
        Some(Color::new(
            (sum[0] / n) as f32,
            (sum[1] / n) as f32,
            (sum[2] / n) as f32,
        ))
    }

    /// Moves the mesh by `transform` (object to world), as a triangle's
    /// vertices move: points by the transform, normals by its inverse
    /// transpose, and a mirroring transform swaps two vertices of every
    /// triangle so the geometric normal follows the transformed one.
    pub fn transform(&mut self, transform: &Transform) -> Result<(), GeometryError> {
        if transform.is_identity() {
            return Ok(());
        }
        let inverse = transform.inverse().ok_or(GeometryError::Degenerate(
            "singular transform (a scale of zero?)",
        ))?;
        for p in &mut self.positions {
            *p = array(transform.apply_point(vec3(*p)));
        }
        for n in &mut self.normals {
            *n = array(inverse.apply_transpose(vec3(*n)));
        }
        if transform.determinant() < 0.0 {
            for t in &mut self.triangles {
                t.swap(1, 2);
            }
        }
        Ok(())
    }

    /// Checks that every index names a vertex and every optional array has
    /// one entry per vertex.
    pub fn check_indices(&self) -> Result<(), String> {
        let n = self.positions.len();
        for (name, len) in [
            ("normals", self.normals.len()),
            ("texture coordinates", self.uvs.len()),
            ("colours", self.colors.len()),
        ] {
            if len != 0 && len != n {
                return Err(format!("{len} {name} for {n} vertices"));
            }
        }
        if let Some((k, t)) = self
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&i| i as usize >= n))
        {
            return Err(format!(
                "triangle {} uses vertex {} of {n}",
                k + 1,
                t.iter().max().copied().unwrap_or(0)
            ));
        }
        Ok(())
    }
}

/// The largest mesh file read (it is read whole): some 50M triangles.
pub const MAX_MESH_FILE_BYTES: u64 = 2 << 30;

/// A part of a mesh file with one material.
#[derive(Debug)]
pub struct MeshPart {
    pub mesh: MeshData,
    /// The part's own material as a Rayshade surface: an OBJ part's `usemtl`
    /// material, a PLY file's mean vertex colour as the diffuse colour.
    pub surface: Option<crate::shading::Surface>,
}

/// Why a mesh file gives no mesh.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MeshFileError {
    /// The file cannot be read (the message does not name it).
    Unreadable(String),
    /// What is wrong inside, and where: `FILE:LINE` or `FILE: byte N`.
    Malformed { place: String, message: String },
}

/// What [`load`] gives: the parts and what did not stop them being read.
pub type LoadedMesh = (Vec<MeshPart>, Vec<MeshWarning>);

/// A mesh file read once already and kept for the next [`load`] of the same
/// unchanged file: `render model.obj` reads the file to frame it, then the
/// builder takes the parts from here instead of reading it again.
static KEPT: std::sync::Mutex<Option<KeptMesh>> = std::sync::Mutex::new(None);

struct KeptMesh {
    path: std::path::PathBuf,
    stamp: FileStamp,
    mesh: LoadedMesh,
}

/// A file's length and modification time: a file changed since it was kept
/// is read again.
type FileStamp = (u64, Option<std::time::SystemTime>);

fn stamp_of(path: &Path) -> Option<FileStamp> {
    let metadata = std::fs::metadata(path).ok()?;
    Some((metadata.len(), metadata.modified().ok()))
}

/// Keeps `mesh`, read from `path`, for the next [`load`] of it (one mesh is
/// kept at a time).
pub fn keep_for_next_load(path: &Path, mesh: LoadedMesh) {
    let Some(stamp) = stamp_of(path) else {
        return;
    };
    let kept = KeptMesh {
        path: path.to_path_buf(),
        stamp,
        mesh,
    };
    *KEPT.lock().unwrap_or_else(|e| e.into_inner()) = Some(kept);
}

fn take_kept(path: &Path) -> Option<LoadedMesh> {
    let mut slot = KEPT.lock().unwrap_or_else(|e| e.into_inner());
    let matches = slot
        .as_ref()
        .is_some_and(|k| k.path == path && Some(k.stamp) == stamp_of(path));
    matches.then(|| slot.take().map(|k| k.mesh)).flatten()
}

/// Reads an OBJ (`.obj`) or PLY (`.ply`) file, by its extension, with what
/// in it did not stop it being read (an OBJ's missing material library).
pub fn load(path: &Path) -> Result<LoadedMesh, MeshFileError> {
    if let Some(kept) = take_kept(path) {
        return Ok(kept);
    }
    let shown = path.display().to_string();
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let is_obj = match extension.as_deref() {
        Some("obj") => true,
        Some("ply") => false,
        _ => {
            return Err(MeshFileError::Unreadable(
                "not a mesh file: the name must end in .obj or .ply".into(),
            ))
        }
    };
    let bytes = crate::files::read_input(path, MAX_MESH_FILE_BYTES)
        .map_err(|e| MeshFileError::Unreadable(crate::files::io_message(&e)))?;
    let (parts, warnings) = if is_obj {
        let folder = path.parent().unwrap_or(Path::new(""));
        obj::read(&bytes, folder).map_err(|e| malformed(&shown, &e))?
    } else {
        let mesh = ply::read(&bytes).map_err(|e| malformed(&shown, &e.describe()))?;
        let surface = mesh.mean_color().map(|color| {
            let mut surface = crate::shading::rayshade_default_surface();
            surface.diffuse = color;
            surface
        });
        (vec![MeshPart { mesh, surface }], Vec::new())
    };
    for part in &parts {
        part.mesh
            .check_indices()
            .map_err(|message| MeshFileError::Malformed {
                place: shown.clone(),
                message,
            })?;
    }
    Ok((parts, warnings))
}

/// A reader's `PLACE: message` (`PLACE` a line number, or ` byte N`) as an
/// error of the file `shown`.
fn malformed(shown: &str, described: &str) -> MeshFileError {
    let (place, message) = described.split_once(": ").unwrap_or(("", described));
    MeshFileError::Malformed {
        place: format!("{shown}:{place}"),
        message: message.to_string(),
    }
}

/// A render-ready indexed triangle mesh.
#[derive(Debug)]
pub struct Mesh {
    /// The triangles' vertices in the BVH's leaf order, so a leaf's
    /// triangles are side by side in one packet (and no index is followed
    /// to test them); the order's gaps ([`Leaves::Packets`]) are lanes no
    /// leaf names.
    vertices: TrianglePackets,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    /// The vertex indices, in the same order, for the normals and (u, v)s
    /// ([`NO_TRIANGLE`] in the gaps); empty if there are neither.
    triangles: Vec<[u32; 3]>,
    /// Triangles, gaps not counted.
    triangle_count: usize,
    tree: Hierarchy,
    bounds: Aabb,
    /// Bits a triangle number takes in a [`HitPath`].
    triangle_bits: u32,
}

impl Mesh {
    /// The mesh of `data`'s usable triangles, and the triangles dropped for
    /// being degenerate (zero area, a zero vertex normal) with why, by their
    /// number in `data`; no mesh if none is left. A triangle with a
    /// coordinate that is not finite is an error, with its number. Indices
    /// must be valid ([`MeshData::check_indices`]).
    #[allow(clippy::type_complexity)]
    pub fn new(
        data: MeshData,
    ) -> Result<(Option<Mesh>, Vec<(usize, GeometryError)>), (usize, GeometryError)> {
        let MeshData {
            positions,
            normals,
            uvs,
            triangles,
            ..
        } = data;
        Mesh::with_positions(&positions, normals, uvs, triangles)
    }

    /// [`Mesh::new`] of the mesh with these arrays, the positions borrowed:
    /// the mesh keeps its own copies of the triangles' vertices, so a
    /// description's positions need no copy while the mesh is built.
    #[allow(clippy::type_complexity)]
    pub fn with_positions(
        positions: &[[f32; 3]],
        normals: Vec<[f32; 3]>,
        uvs: Vec<[f32; 2]>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<(Option<Mesh>, Vec<(usize, GeometryError)>), (usize, GeometryError)> {
        let mut mesh = Mesh {
            vertices: TrianglePackets::default(),
            normals,
            uvs,
            triangles: Vec::new(),
            tree: Hierarchy::default(),
            bounds: Aabb::EMPTY,
            triangle_bits: 0,
            triangle_count: 0,
        };
        let vertices_of = |t: [u32; 3]| t.map(|i| positions[i as usize]);
        let mut kept = triangles;
        let mut dropped = Vec::new();
        let mut number = 0;
        let mut failure = None;
        kept.retain(|&t| {
            number += 1;
            match mesh.attributes_of(vertices_of(t), t) {
                Ok(_) => true,
                Err(e @ GeometryError::NonFinite) => {
                    failure.get_or_insert((number - 1, e));
                    false
                }
                Err(e) => {
                    dropped.push((number - 1, e));
                    false
                }
            }
        });
        if let Some(failure) = failure {
            return Err(failure);
        }
        if kept.is_empty() {
            return Ok((None, dropped));
        }
        // The tree's gaps add at most a third of the triangles' positions.
        if kept.len() > crate::accel::MAX_PRIMITIVES / 2 {
            return Err((
                0,
                GeometryError::Degenerate("more triangles than a mesh's tree can name"),
            ));
        }
        let bounds_of = |t: [u32; 3]| {
            let [a, b, c] = vertices_of(t).map(vec3);
            Aabb::new(a, b).grow(c)
        };
        let build = |kept: &[[u32; 3]]| {
            Hierarchy::build(kept.len(), Leaves::Packets, |k| bounds_of(kept[k]))
        };
        let (mut tree, mut order) = build(&kept);
        let corner_key = |i: u32| {
            let i = i as usize;
            let n = mesh.normals.get(i).copied().unwrap_or_default();
            let uv = mesh.uvs.get(i).copied().unwrap_or_default();
            let [x, y, z] = positions[i];
            [x, y, z, n[0], n[1], n[2], uv[0], uv[1]].map(f32::to_bits)
        };
        if let Some(unique) = without_copies(&kept, &order, bounds_of, corner_key) {
            // Copies stand in runs of equal boxes no split can part, each
            // ray testing them all; the tree is built again without them.
            kept = unique;
            (tree, order) = build(&kept);
        }
        mesh.bounds = kept.iter().fold(Aabb::EMPTY, |b, &t| b.union(bounds_of(t)));
        mesh.triangle_count = kept.len();
        // Reordered in place of a copy: the largest array is not held twice.
        let mut ordered = Vec::with_capacity(order.len());
        ordered.extend(order.iter().map(|&k| match k {
            GAP => NO_TRIANGLE,
            k => kept[k as usize],
        }));
        drop(order);
        drop(kept);
        mesh.triangle_bits = super::part_bits(ordered.len());
        mesh.vertices = TrianglePackets::new(
            ordered
                .iter()
                .map(|&t| (t != NO_TRIANGLE).then(|| vertices_of(t))),
        );
        if mesh.normals.is_empty() && mesh.uvs.is_empty() {
            drop(ordered);
        } else {
            mesh.triangles = ordered;
        }
        mesh.tree = tree;
        Ok((Some(mesh), dropped))
    }

    pub fn triangle_count(&self) -> usize {
        self.triangle_count
    }

    /// The bytes the mesh holds: vertex arrays, triangles and BVH.
    pub fn memory(&self) -> usize {
        self.vertices.memory()
            + self.normals.capacity() * 12
            + self.uvs.capacity() * 8
            + self.triangles.capacity() * 12
            + self.tree.memory()
    }

    /// The attributes of the triangle with these vertices and vertex indices.
    fn attributes_of(
        &self,
        vertices: [[f32; 3]; 3],
        t: [u32; 3],
    ) -> Result<TriangleAttributes, GeometryError> {
        let normals = (!self.normals.is_empty()).then(|| t.map(|i| vec3(self.normals[i as usize])));
        let uvs = (!self.uvs.is_empty()).then(|| {
            t.map(|i| {
                let [u, v] = self.uvs[i as usize];
                Vec2::new(u, v)
            })
        });
        TriangleAttributes::new(vertices.map(vec3), normals, uvs)
    }

    /// The nearest triangle's hit, with the triangle added to its path.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let (k, hit) = self.closest(ray, t_min, t_max)?;
        Some(ShapeHit {
            path: hit.path.push(k, self.triangle_bits),
            ..hit
        })
    }

    /// Whether some triangle is hit with `t_min < t < t_max`; stops at the first.
    pub fn occludes(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let shear = RayShear::new(ray);
        self.tree.any_hit_prefetching(
            ray,
            t_min,
            t_max,
            |leaf| self.vertices.any(leaf, &shear, ray, t_min, t_max),
            |leaf| self.vertices.prefetch(leaf),
        )
    }

    fn closest(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(u32, ShapeHit)> {
        let shear = RayShear::new(ray);
        self.tree.closest_hit_prefetching(
            ray,
            t_min,
            t_max,
            |leaf, closest| {
                self.vertices
                    .closest(leaf, &shear, ray, t_min, closest)
                    .map(|(k, hit)| (k as u32, hit))
            },
            |leaf| self.vertices.prefetch(leaf),
        )
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let found = match hit.path.pop(self.triangle_bits) {
            Some((k, path)) => Some((k, ShapeHit { path, ..*hit })),
            // A path lost in deep nesting: the triangle nearest to the hit.
            None => self
                .closest(ray, hit.t * (1.0 - 1e-4), f32::INFINITY)
                .or_else(|| self.closest(ray, 0.0, f32::INFINITY)),
        };
        let Some((k, triangle_hit)) = found else {
            return HitGeometry::facing(ray, hit.t);
        };
        let vertices = self.vertices.vertices(k as usize);
        let indices = self.triangles.get(k as usize).copied().unwrap_or_default();
        match self.attributes_of(vertices, indices) {
            Ok(attributes) => vertices_hit_geometry(&vertices, &attributes, ray, &triangle_hit),
            // Checked when the mesh was made; unreachable in practice.
            Err(_) => HitGeometry::facing(ray, hit.t),
        }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
}

/// The vertex indices in a gap of the leaf order: no triangle.
const NO_TRIANGLE: [u32; 3] = [u32::MAX; 3];

/// Runs of more triangles than this with one box, side by side in a tree's
/// leaf order, are looked through for copies: more than two full leaves
/// (of four) of triangles no split can tell apart.
const COPY_RUN: usize = 8;

/// `triangles` without the copies of others (the same corners, positions,
/// normals and (u, v)s bit for bit by `corner_key`, in the same turning
/// order; the first in `triangles` stays), if `order`, the leaf order of a
/// tree over them (its gaps passed over), shows any: copies have one box, so they end side by side
/// in runs of equal boxes, and only runs longer than [`COPY_RUN`] are looked
/// through. `None` if none is found, the usual case, after one pass over the
/// boxes.
///
/// A copy changes no pixel (the ray meets it at the very distance of the
/// triangle it copies, with the same attributes) but makes every ray that
/// reaches it test all its copies: 66 666 copies of one triangle took 10 s
/// at 32×32 pixels.
fn without_copies(
    triangles: &[[u32; 3]],
    order: &[u32],
    bounds_of: impl Fn([u32; 3]) -> Aabb,
    corner_key: impl Fn(u32) -> [u32; 8],
) -> Option<Vec<[u32; 3]>> {
    use std::hash::{Hash, Hasher};
    // A triangle's key turned to start at its least corner, so the three
    // ways of writing one triangle in one turning order are one key.
    let key_of = |t: [u32; 3]| {
        let corners = t.map(&corner_key);
        let first = (0..3).min_by_key(|&k| corners[k]).unwrap_or(0);
        [0, 1, 2].map(|k| corners[(first + k) % 3])
    };
    let order: Vec<u32> = order.iter().copied().filter(|&k| k != GAP).collect();
    let mut copy: Vec<bool> = Vec::new();
    let mut start = 0;
    while start < order.len() {
        let bounds = bounds_of(triangles[order[start] as usize]);
        let mut end = start + 1;
        while end < order.len() && bounds_of(triangles[order[end] as usize]) == bounds {
            end += 1;
        }
        if end - start > COPY_RUN {
            // Sorted by the key's hash, then by number: each key's first
            // triangle leads its group; one whose key differs (a collision
            // of hashes) is kept.
            let mut run: Vec<(u64, u32)> = order[start..end]
                .iter()
                .map(|&k| {
                    let mut hasher = std::hash::DefaultHasher::new();
                    key_of(triangles[k as usize]).hash(&mut hasher);
                    (hasher.finish(), k)
                })
                .collect();
            run.sort_unstable();
            let mut group = 0;
            for i in 1..run.len() {
                if run[i].0 != run[group].0 {
                    group = i;
                } else if key_of(triangles[run[i].1 as usize])
                    == key_of(triangles[run[group].1 as usize])
                {
                    if copy.is_empty() {
                        copy = vec![false; triangles.len()];
                    }
                    copy[run[i].1 as usize] = true;
                }
            }
        }
        start = end;
    }
    if copy.is_empty() {
        return None;
    }
    Some(
        triangles
            .iter()
            .zip(&copy)
            .filter(|(_, &copy)| !copy)
            .map(|(&t, _)| t)
            .collect(),
    )
}

/// Faces of more corners than this are cut by [`triangulate`]'s halving, not
/// fanned.
const FAN_LIMIT: usize = 64;

/// Splits a face (corners `face`, at least three) into triangles in its
/// turning order, each given to `push`. Up to [`FAN_LIMIT`] corners, a fan
/// from the first corner, as most readers split a face (tobj among them).
/// Beyond, ears of three neighbouring corners are cut all round the face,
/// every other corner staying, then again round what is left, until one
/// triangle remains: the same cover of a convex face as the fan, in
/// triangles that are small near the face's edge and few at each size, so
/// a ray's walk meets a few at each of the log2(corners) sizes. A fan's
/// slivers all reach the first corner, so a ray anywhere on a face of 10^6
/// corners met the boxes of a large share of them (20 s at 32×32 pixels).
pub fn triangulate(face: &[u32], mut push: impl FnMut([u32; 3])) {
    if face.len() <= FAN_LIMIT {
        for i in 1..face.len().saturating_sub(1) {
            push([face[0], face[i], face[i + 1]]);
        }
        return;
    }
    let mut ring = face.to_vec();
    while ring.len() > 3 {
        let last = ring.len() - 1;
        for i in (0..last - 1).step_by(2) {
            push([ring[i], ring[i + 1], ring[i + 2]]);
        }
        // Corners 0, 2, 4, ... stay, and the last one.
        let mut kept = 0;
        for i in (0..=last).filter(|&i| i % 2 == 0 || i == last) {
            ring[kept] = ring[i];
            kept += 1;
        }
        ring.truncate(kept);
    }
    push([ring[0], ring[1], ring[2]]);
}

fn vec3(p: [f32; 3]) -> Vec3 {
    Vec3::new(p[0], p[1], p[2])
}

fn array(v: Vec3) -> [f32; 3] {
    [v.x, v.y, v.z]
}

#[cfg(test)]
mod tests;
