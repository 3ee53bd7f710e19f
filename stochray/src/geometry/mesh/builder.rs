//! Triangles given one by one, vertices and all (a `.ray` triangle list, or
//! triangles made in code), gathered into an indexed [`MeshData`]: a vertex
//! that several triangles share, bit for bit the same position, normal and
//! (u, v), is stored once.

use super::MeshData;
use crate::math::{Vec2, Vec3};

/// Gathers triangles into a [`MeshData`]; every triangle has normals if the
/// first had, and (u, v)s likewise (the caller keeps to one kind).
pub struct MeshBuilder {
    data: MeshData,
    index_of: VertexTable,
    with_normals: bool,
    with_uvs: bool,
}

/// The vertices stored so far, found by their bits: an open-addressing
/// table of vertex numbers (plus one; 0 is an empty slot), linear probing,
/// at most half full. A slot is 4 bytes where a map from the key would
/// hold the key's 32 as well; the key is read back from the vertex arrays.
///
/// In front of it, `recent`: a small direct-mapped cache of vertices met
/// lately (vertex number plus one, by other bits of the same hash). A
/// smooth mesh names each vertex again within a row or two of triangles,
/// so most corners are found there, in cache, without a miss in the table.
#[derive(Default)]
struct VertexTable {
    slots: Vec<u32>,
    recent: Vec<u32>,
}

/// Entries of [`VertexTable::recent`] (a power of two: 32 KB).
const RECENT_VERTICES: usize = 8192;

impl MeshBuilder {
    pub fn new(with_normals: bool, with_uvs: bool) -> MeshBuilder {
        MeshBuilder {
            data: MeshData::default(),
            index_of: VertexTable::default(),
            with_normals,
            with_uvs,
        }
    }

    /// Room for `triangles` more triangles (and, as in smooth meshes, about
    /// half as many new vertices).
    pub fn reserve(&mut self, triangles: usize) {
        self.data.triangles.reserve_exact(triangles);
        let vertices = self.data.positions.len() + triangles / 2;
        if 2 * vertices > self.index_of.slots.len() {
            self.rehash((2 * vertices).next_power_of_two());
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.data.triangles.len()
    }

    /// The key of stored vertex `i`, as [`MeshBuilder::push`] made it.
    fn key_of(&self, i: usize) -> [u32; 8] {
        let data = &self.data;
        let [x, y, z] = data.positions[i];
        let [nx, ny, nz] = data.normals.get(i).copied().unwrap_or([0.0; 3]);
        let [u, v] = data.uvs.get(i).copied().unwrap_or([0.0; 2]);
        [x, y, z, nx, ny, nz, u, v].map(f32::to_bits)
    }

    /// A table of `capacity` slots (a power of two) holding every vertex.
    fn rehash(&mut self, capacity: usize) {
        let mut slots = vec![0u32; capacity];
        let mask = capacity - 1;
        for i in 0..self.data.positions.len() {
            let mut slot = hash_key(&self.key_of(i)) as usize & mask;
            while slots[slot] != 0 {
                slot = (slot + 1) & mask;
            }
            slots[slot] = i as u32 + 1;
        }
        self.index_of.slots = slots;
    }

    /// The number of the vertex with this key, stored now if it is new.
    fn vertex_index(&mut self, key: [u32; 8]) -> u32 {
        if 2 * (self.data.positions.len() + 1) > self.index_of.slots.len() {
            self.rehash((2 * self.index_of.slots.len()).max(64));
        }
        let hash = hash_key(&key);
        if self.index_of.recent.is_empty() {
            self.index_of.recent = vec![0; RECENT_VERTICES];
        }
        let recent = (hash >> 40) as usize & (RECENT_VERTICES - 1);
        let seen = self.index_of.recent[recent];
        if seen != 0 && self.key_of(seen as usize - 1) == key {
            return seen - 1;
        }
        let mask = self.index_of.slots.len() - 1;
        let mut slot = hash as usize & mask;
        loop {
            match self.index_of.slots[slot] {
                0 => break,
                stored if self.key_of(stored as usize - 1) == key => {
                    self.index_of.recent[recent] = stored;
                    return stored - 1;
                }
                _ => slot = (slot + 1) & mask,
            }
        }
        let f = key.map(f32::from_bits);
        self.data.positions.push([f[0], f[1], f[2]]);
        if self.with_normals {
            self.data.normals.push([f[3], f[4], f[5]]);
        }
        if self.with_uvs {
            self.data.uvs.push([f[6], f[7]]);
        }
        let index = self.data.positions.len() as u32;
        self.index_of.slots[slot] = index;
        self.index_of.recent[recent] = index;
        index - 1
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
            let n = normals
                .filter(|_| self.with_normals)
                .map(|n| n[k])
                .unwrap_or(Vec3::ZERO);
            let uv = uvs
                .filter(|_| self.with_uvs)
                .map(|uv| [uv[k].x, uv[k].y])
                .unwrap_or([0.0; 2]);
            *corner =
                self.vertex_index([p.x, p.y, p.z, n.x, n.y, n.z, uv[0], uv[1]].map(f32::to_bits));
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

/// The hash of a vertex key: [`VertexHasher`]'s steps over its four 64-bit
/// words, the high bits (which every key bit reaches) brought down.
fn hash_key(key: &[u32; 8]) -> u64 {
    let mut hasher = VertexHasher(0);
    for pair in key.chunks_exact(2) {
        std::hash::Hasher::write_u64(&mut hasher, pair[0] as u64 | (pair[1] as u64) << 32);
    }
    hasher.0.rotate_left(26)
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

    /// A grid of 200 x 200 squares, row by row: (201)^2 vertices found again
    /// through the table's growth and the recent cache, each triangle
    /// naming its own corners.
    #[test]
    fn a_large_grid_stores_each_vertex_once() {
        let n = 200;
        let at = |i: usize, j: usize| Vec3::new(i as f32 * 0.1, j as f32 * 0.1, (i * j) as f32);
        let mut builder = MeshBuilder::new(true, false);
        let mut expected = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                for t in [[a, b, c], [a, c, d]] {
                    builder.push(&t, Some(&[Vec3::Z; 3]), None);
                    expected.push(t);
                }
            }
        }
        let data = builder.finish();
        assert_eq!(data.positions.len(), (n + 1) * (n + 1));
        assert_eq!(data.normals.len(), data.positions.len());
        for (t, corners) in data.triangles.iter().zip(&expected) {
            for (&i, p) in t.iter().zip(corners) {
                assert_eq!(data.positions[i as usize], [p.x, p.y, p.z]);
            }
        }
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
