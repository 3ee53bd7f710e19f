//! Wavefront OBJ, read by the `tobj` crate, and its MTL materials mapped to
//! Rayshade surfaces.
//!
//! Faces are triangulated (fans); a vertex that several faces use with the
//! same position, normal and (u, v) indices is shared. Vertex normals give
//! smooth (Phong) shading, texture coordinates the (u, v) that textures
//! read; both are used only if every vertex of the object has them.
//!
//! tobj reports what went wrong but not where: the reader counts the lines
//! it hands over, so an error names the line being parsed; for an index out
//! of range, which tobj notices only when an object ends, the line is found
//! by a scan of the face lines.

use std::io::{BufRead, Read};
use std::path::Path;

use super::{MeshData, MeshPart};
use crate::math::Color;
use crate::shading::Surface;

/// The largest MTL file read: materials are a few lines each.
const MAX_MTL_BYTES: u64 = 64 << 20;

/// Reads an OBJ file's bytes; `folder` is where its `mtllib` files are.
/// Errors are `LINE: message`. A material library that cannot be read or
/// parsed is no error (the parts then have no material, as for tobj), but a
/// warning: its `mtllib` line and what is wrong.
pub fn read(bytes: &[u8], folder: &Path) -> Result<(Vec<MeshPart>, Vec<MeshWarning>), String> {
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = LineCounter {
        inner: bytes,
        lines: 0,
    };
    // Each library that failed, in `mtllib` order, with why.
    let material_errors = std::cell::RefCell::new(Vec::new());
    let loaded = tobj::load_obj_buf(&mut reader, &options, |name| {
        load_materials(&folder.join(name)).map_err(|message| {
            material_errors.borrow_mut().push(message);
            tobj::LoadError::MaterialParseError
        })
    });
    let (models, materials) = match loaded {
        Ok(loaded) => loaded,
        Err(error) => {
            let line = match error {
                tobj::LoadError::FaceVertexOutOfBounds
                | tobj::LoadError::FaceNormalOutOfBounds
                | tobj::LoadError::FaceTexCoordOutOfBounds
                | tobj::LoadError::FaceColorOutOfBounds => {
                    line_of_bad_index(bytes).unwrap_or(reader.lines)
                }
                _ => reader.lines.max(1),
            };
            return Err(format!("{line}: {error}"));
        }
    };
    // A failed `mtllib` is not fatal for tobj: the file's other libraries
    // (if any) still count, and each failure is a warning at its line.
    let materials = materials.unwrap_or_default();
    let mut library_lines = bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .filter(|(_, line)| {
            String::from_utf8_lossy(line).split_whitespace().next() == Some("mtllib")
        })
        .map(|(number, _)| number + 1);
    let warnings = material_errors
        .into_inner()
        .into_iter()
        .map(|message| MeshWarning {
            line: library_lines.next().unwrap_or(1),
            message: format!(
                "material library {message}; its materials are not used (the parts take the scene's surface)"
            ),
        })
        .collect();
    let mut parts = Vec::with_capacity(models.len());
    for model in models {
        let mesh = model.mesh;
        let vertex_count = mesh.positions.len() / 3;
        let triples = |flat: &[f32]| -> Vec<[f32; 3]> {
            flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
        };
        let data = MeshData {
            positions: triples(&mesh.positions),
            normals: if mesh.normals.len() == vertex_count * 3 {
                triples(&mesh.normals)
            } else {
                Vec::new()
            },
            uvs: if mesh.texcoords.len() == vertex_count * 2 {
                mesh.texcoords
                    .chunks_exact(2)
                    .map(|c| [c[0], c[1]])
                    .collect()
            } else {
                Vec::new()
            },
            colors: Vec::new(),
            triangles: mesh
                .indices
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect(),
        };
        let surface = mesh
            .material_id
            .and_then(|id| materials.get(id))
            .map(surface_of_material);
        parts.push(MeshPart {
            mesh: data,
            surface,
        });
    }
    Ok((parts, warnings))
}

/// Something in a mesh file that does not stop it being read, and its line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshWarning {
    pub line: usize,
    pub message: String,
}

type MaterialNames = std::collections::HashMap<String, usize>;

fn load_materials(path: &Path) -> Result<(Vec<tobj::Material>, MaterialNames), String> {
    let shown = path.display();
    let bytes = crate::files::read_input(path, MAX_MTL_BYTES)
        .map_err(|e| format!("{shown}: {}", crate::files::io_message(&e)))?;
    let mut reader = LineCounter {
        inner: &bytes[..],
        lines: 0,
    };
    tobj::load_mtl_buf(&mut reader).map_err(|e| format!("{shown}:{}: {e}", reader.lines.max(1)))
}

/// An MTL material as a Rayshade surface:
/// - `Kd` → `diffuse`; `Ka` → `ambient` (else Rayshade's default surface's);
/// - `Ks` → `specular`, `Ns` → `specpow` (both Phong exponents);
/// - `d` (dissolve, 1 = opaque) → `transp 1 - d`, with `Ni` → `index`;
/// - `illum` 3 or more (ray-traced reflection) → `reflect 1`, so the
///   specular colour is mirrored too.
pub fn surface_of_material(material: &tobj::Material) -> Surface {
    let color = |c: Option<[f32; 3]>| c.map(|[r, g, b]| Color::new(r, g, b));
    let mut surface = crate::shading::rayshade_default_surface();
    if let Some(diffuse) = color(material.diffuse) {
        surface.diffuse = diffuse;
    }
    if let Some(ambient) = color(material.ambient) {
        surface.ambient = ambient;
    }
    if let Some(specular) = color(material.specular) {
        surface.specular = specular;
    }
    if let Some(shininess) = material.shininess.filter(|s| s.is_finite() && *s > 0.0) {
        surface.specpow = shininess;
    }
    if let Some(dissolve) = material.dissolve.filter(|d| d.is_finite()) {
        surface.transp = (1.0 - dissolve).clamp(0.0, 1.0);
    }
    if let Some(index) = material
        .optical_density
        .filter(|n| n.is_finite() && *n > 0.0)
    {
        surface.index = index;
    }
    if material.illumination_model.is_some_and(|i| i >= 3) {
        surface.reflect = 1.0;
    }
    surface
}

/// The first face line (1-based) with a vertex, texture or normal index
/// that names no element: tobj resolves indices when an object ends, so a
/// positive index counts against the whole file, a negative one back from
/// the face.
fn line_of_bad_index(bytes: &[u8]) -> Option<usize> {
    let kind_of = |word: Option<&str>| match word {
        Some("v") => Some(0),
        Some("vt") => Some(1),
        Some("vn") => Some(2),
        _ => None,
    };
    let lines = || bytes.split(|&b| b == b'\n').map(String::from_utf8_lossy);
    let mut totals = [0i64; 3];
    for line in lines() {
        if let Some(k) = kind_of(line.split_whitespace().next()) {
            totals[k] += 1;
        }
    }
    let mut so_far = [0i64; 3];
    for (number, line) in lines().enumerate() {
        let mut words = line.split_whitespace();
        let first = words.next();
        if let Some(k) = kind_of(first) {
            so_far[k] += 1;
        } else if first == Some("f") {
            for word in words {
                for (k, index) in word.split('/').enumerate().take(3) {
                    let Ok(i) = index.parse::<i64>() else {
                        continue;
                    };
                    if i == 0 || i > totals[k] || -i > so_far[k] {
                        return Some(number + 1);
                    }
                }
            }
        }
    }
    None
}

/// A reader that counts the lines it has handed out, so that an error from
/// a line-by-line parser can name its line.
struct LineCounter<'a> {
    inner: &'a [u8],
    lines: usize,
}

impl Read for LineCounter<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.len().min(buf.len());
        buf[..n].copy_from_slice(&self.inner[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for LineCounter<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(self.inner)
    }

    fn consume(&mut self, amount: usize) {
        let (taken, rest) = self.inner.split_at(amount);
        // A line is counted when its first byte is handed out.
        if !taken.is_empty() {
            self.lines += taken.iter().filter(|&&b| b == b'\n').count();
            if !taken.ends_with(b"\n") {
                self.lines += 1;
            }
        }
        self.inner = rest;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_normals_uvs_and_materials() {
        let dir = std::env::temp_dir().join(format!("stochray-obj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("m.mtl"),
            "newmtl red\nKd 0.8 0.1 0.1\nKs 0.2 0.2 0.2\nNs 30\nd 0.25\nNi 1.5\nillum 3\n",
        )
        .unwrap();
        let text = b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
            vn 0 0 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl red\n\
            f 1/1/1 2/2/1 3/3/1 4/4/1\n";
        let (parts, warnings) = read(text, &dir).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(warnings, []);
        assert_eq!(parts.len(), 1);
        let mesh = &parts[0].mesh;
        assert_eq!(mesh.triangles.len(), 2, "a quad is two triangles");
        assert_eq!(mesh.positions.len(), 4);
        assert_eq!(mesh.normals, vec![[0.0, 0.0, 1.0]; 4]);
        let corner = mesh
            .positions
            .iter()
            .position(|p| *p == [1.0, 1.0, 0.0])
            .unwrap();
        assert_eq!(mesh.uvs[corner], [1.0, 1.0]);
        mesh.check_indices().unwrap();
        let surface = parts[0].surface.as_ref().unwrap();
        assert_eq!(surface.diffuse, Color::new(0.8, 0.1, 0.1));
        assert_eq!(surface.specpow, 30.0);
        assert_eq!(surface.transp, 0.75);
        assert_eq!(surface.index, 1.5);
        assert_eq!(surface.reflect, 1.0);
    }

    #[test]
    fn a_missing_material_library_is_a_warning_at_its_line() {
        let text = b"# a quad\nmtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl red\nf 1 2 3\n";
        let (parts, warnings) = read(text, Path::new("no-such-folder")).unwrap();
        assert_eq!(parts.len(), 1);
        assert!(parts[0].surface.is_none(), "no material was read");
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert_eq!(warnings[0].line, 2);
        assert!(
            warnings[0].message.contains("gone.mtl"),
            "{}",
            warnings[0].message
        );
    }

    #[test]
    fn an_index_out_of_range_names_its_face_line() {
        let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 5\nv 5 5 5\nf -1 -2 -3\n";
        let error = read(text, Path::new(".")).unwrap_err();
        assert!(error.starts_with("5: "), "{error}");
    }

    #[test]
    fn line_counting_names_the_line_being_parsed() {
        let text = b"v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n";
        let error = read(text, Path::new(".")).unwrap_err();
        assert!(error.starts_with("3: "), "{error}");
    }
}
