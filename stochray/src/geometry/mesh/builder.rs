//! Triangles given one by one, vertices and all (a `.ray` triangle list, or
//! triangles made in code), gathered into an indexed [`MeshData`]: a vertex
//! that several triangles share, bit for bit the same position, normal and
//! (u, v), is stored once.

use std::collections::HashMap;

use super::MeshData;
use crate::math::{Vec2, Vec3};

/// Gathers triangles into a [`MeshData`]; every triangle has normals if the
/// first had, and (u, v)s likewise (the caller keeps to one kind).
pub struct MeshBuilder {
    data: MeshData,
    index_of: HashMap<[u32; 8], u32, BuildVertexHasher>,
    with_normals: bool,
    with_uvs: bool,
}

impl MeshBuilder {
    pub fn new(with_normals: bool, with_uvs: bool) -> MeshBuilder {
        MeshBuilder {
            data: MeshData::default(),
            index_of: HashMap::with_hasher(BuildVertexHasher),
            with_normals,
            with_uvs,
        }
    }

    /// Room for `triangles` more triangles (and, as in smooth meshes, about
    /// half as many new vertices).
    pub fn reserve(&mut self, triangles: usize) {
        self.data.triangles.reserve_exact(triangles);
        self.index_of.reserve(triangles / 2);
    }

    pub fn triangle_count(&self) -> usize {
        self.data.triangles.len()
    }

    /// Adds a triangle; `normals` and `uvs` are read only if the builder was
    /// made to keep them (zero otherwise, as the key of a vertex).
    pub fn push(
        &mut self,
        vertices: &[Vec3; 3],
        normals: Option<&[Vec3; 3]>,
        uvs: Option<&[Vec2; 3]>,
    ) {
        let mut triangle = [0u32; 3];
        for (k, corner) in triangle.iter_mut().enumerate() {
            let p = vertices[k];
            let n = normals.map(|n| n[k]).unwrap_or(Vec3::ZERO);
            let uv = uvs.map(|uv| [uv[k].x, uv[k].y]).unwrap_or([0.0; 2]);
            let key = [p.x, p.y, p.z, n.x, n.y, n.z, uv[0], uv[1]].map(f32::to_bits);
            let data = &mut self.data;
            let (with_normals, with_uvs) = (self.with_normals, self.with_uvs);
            *corner = *self.index_of.entry(key).or_insert_with(|| {
                data.positions.push([p.x, p.y, p.z]);
                if with_normals {
                    data.normals.push([n.x, n.y, n.z]);
                }
                if with_uvs {
                    data.uvs.push(uv);
                }
                data.positions.len() as u32 - 1
            });
        }
        self.data.triangles.push(triangle);
    }

    /// The mesh, its arrays trimmed to their length.
    pub fn finish(self) -> MeshData {
        let mut data = self.data;
        drop(self.index_of);
        data.positions.shrink_to_fit();
        data.normals.shrink_to_fit();
        data.uvs.shrink_to_fit();
        data.triangles.shrink_to_fit();
        data
    }
}

/// A fast hash for vertex keys (FxHash's multiply and rotate): the default
/// SipHash would take much of a large mesh's time.
#[derive(Clone, Copy, Default)]
pub(super) struct BuildVertexHasher;

impl std::hash::BuildHasher for BuildVertexHasher {
    type Hasher = VertexHasher;
    fn build_hasher(&self) -> VertexHasher {
        VertexHasher(0)
    }
}

pub(super) struct VertexHasher(u64);

impl std::hash::Hasher for VertexHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        // A key is eight words: four 64-bit steps.
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }

    fn write_u64(&mut self, value: u64) {
        self.0 = (self.0.rotate_left(5) ^ value).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_vertices_are_stored_once_and_indices_keep_the_order() {
        let (a, b, c, d) = (
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        );
        let mut builder = MeshBuilder::new(false, false);
        builder.push(&[a, b, c], None, None);
        builder.push(&[a, c, d], None, None);
        let data = builder.finish();
        assert_eq!(data.positions.len(), 4);
        assert_eq!(data.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert!(data.normals.is_empty() && data.uvs.is_empty());
    }

    #[test]
    fn a_vertex_with_another_normal_is_another_vertex() {
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let mut builder = MeshBuilder::new(true, false);
        builder.push(&p, Some(&[Vec3::Z; 3]), None);
        builder.push(&p, Some(&[Vec3::Z, Vec3::Z, -Vec3::Z]), None);
        let data = builder.finish();
        assert_eq!(data.positions.len(), 4);
        assert_eq!(data.normals.len(), 4);
        assert_eq!(data.triangles, vec![[0, 1, 2], [0, 1, 3]]);
        assert_eq!(data.normals[3], [0.0, 0.0, -1.0]);
    }
}
