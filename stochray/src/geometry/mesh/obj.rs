//! Wavefront OBJ, read by a reader of our own (one pass over the bytes, no
//! allocation a line), and its MTL materials (read by the `tobj` crate)
//! mapped to Rayshade surfaces.
//!
//! What is read: `v` (with an optional `w` that divides, or an RGB colour
//! that is ignored), `vt`, `vn`, `f` in every index form (`v`, `v/vt`,
//! `v//vn`, `v/vt/vn`, negative indices counting back from the element
//! before the face), polygons fanned from their first vertex (halved
//! round, beyond 64 corners: [`super::triangulate`]), `mtllib` and
//! `usemtl`; `o`, `g`, `s`, lines and points are ignored. A positive index
//! may name an element defined further on (tobj allows that up to the next
//! `o`, `g` or `usemtl`), so it is checked at the end. The faces of each material form one part; a vertex that several
//! of a part's faces use with the same position, normal and (u, v) indices
//! is shared, numbered in the order of first use (as tobj numbers it, so the
//! meshes are the same as when tobj read them). Vertex normals give smooth
//! (Phong) shading, texture coordinates the (u, v) that textures read; both
//! are used only if every vertex of the part has them.

use std::collections::HashMap;
use std::io::{BufRead, Read};
use std::path::Path;

use super::{BuildVertexHasher, MeshData, MeshPart};
use crate::math::Color;
use crate::shading::Surface;

/// The largest MTL file read: materials are a few lines each.
const MAX_MTL_BYTES: u64 = 64 << 20;

/// An index an OBJ face vertex leaves out.
const MISSING: u32 = u32::MAX;

/// Reads an OBJ file's bytes; `folder` is where its `mtllib` files are.
/// Errors are `LINE:COLUMN: message`. A material library that cannot be
/// read or parsed is no error (the parts then have no material), but a
/// warning: its `mtllib` line and what is wrong.
pub fn read(bytes: &[u8], folder: &Path) -> Result<(Vec<MeshPart>, Vec<MeshWarning>), String> {
    let mut reader = ObjReader::default();
    let mut line_number = 0usize;
    let mut rest = bytes;
    while !rest.is_empty() {
        line_number += 1;
        let length = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let mut line = &rest[..length];
        rest = rest.get(length + 1..).unwrap_or(&[]);
        if let [head @ .., b'\r'] = line {
            line = head;
        }
        reader
            .line(line, line_number, folder)
            .map_err(|(column, message)| format!("{line_number}:{column}: {message}"))?;
    }
    reader.finish()
}

/// Where a word starts in its line (1-based column) and its bytes.
type Word<'a> = (usize, &'a [u8]);

/// The words of a line, split at ASCII white space.
fn words(line: &[u8]) -> impl Iterator<Item = Word<'_>> {
    let mut at = 0;
    std::iter::from_fn(move || {
        while line.get(at).is_some_and(|b| b.is_ascii_whitespace()) {
            at += 1;
        }
        let start = at;
        while line.get(at).is_some_and(|b| !b.is_ascii_whitespace()) {
            at += 1;
        }
        (at > start).then(|| (start + 1, &line[start..at]))
    })
}

/// One material's faces, as tobj gathers one model's.
struct PartBuilder {
    material: Option<usize>,
    /// Each vertex's (position, uv, normal) indices, in order of first use.
    corners: Vec<[u32; 3]>,
    index_of: HashMap<[u32; 3], u32, BuildVertexHasher>,
    triangles: Vec<[u32; 3]>,
}

#[derive(Default)]
struct ObjReader {
    positions: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    normals: Vec<[f32; 3]>,
    materials: Vec<tobj::Material>,
    material_index: HashMap<String, usize>,
    parts: Vec<PartBuilder>,
    /// Each material's part in `parts`: a file of 50 000 `usemtl` looked
    /// through the parts for each, 1.2 * 10^9 comparisons.
    part_of_material: HashMap<Option<usize>, usize>,
    /// The part faces go to now (`usemtl` changes it).
    current: Option<usize>,
    current_material: Option<usize>,
    /// Positive indices beyond what was defined when their face was read:
    /// (kind 0 position, 1 uv, 2 normal; index; line; column).
    forward: Vec<(usize, u32, usize, usize)>,
    warnings: Vec<MeshWarning>,
    /// A face's corners, reused from face to face.
    face: Vec<[u32; 3]>,
    /// Their vertex numbers in the part, likewise.
    corners: Vec<u32>,
    /// For each position, the last vertex made of it: (part, uv index,
    /// normal index, vertex index in the part).
    last_use: Vec<[u32; 4]>,
}

type LineError = (usize, String);

impl ObjReader {
    fn line(&mut self, line: &[u8], number: usize, folder: &Path) -> Result<(), LineError> {
        let mut words = words(line);
        let Some((_, keyword)) = words.next() else {
            return Ok(());
        };
        match keyword {
            b"v" => {
                let end = line.len() + 1;
                let [x, y, z] = numbers::<3>(&mut words, end, "a vertex position")?;
                match words.next() {
                    None => self.positions.push([x, y, z]),
                    Some(w) => match (words.next(), words.next(), words.next()) {
                        (None, _, _) => {
                            let w_value = number_of(w)?;
                            if w_value == 0.0 {
                                return Err((w.0, "a vertex's w is 0".into()));
                            }
                            self.positions.push([x / w_value, y / w_value, z / w_value]);
                        }
                        // An RGB colour, which is not used.
                        (Some(_), Some(_), None) => self.positions.push([x, y, z]),
                        _ => {
                            return Err((
                                w.0,
                                "a vertex has 3 coordinates, then a w or an RGB colour".into(),
                            ))
                        }
                    },
                }
            }
            b"vt" => {
                let [u, v] = numbers::<2>(&mut words, line.len() + 1, "a texture coordinate")?;
                self.uvs.push([u, v]);
            }
            b"vn" => {
                let normal = numbers::<3>(&mut words, line.len() + 1, "a normal")?;
                self.normals.push(normal);
            }
            b"f" => self.face(words, number)?,
            b"usemtl" => {
                let name = rest_of_line(line);
                if name.is_empty() {
                    return Err((line.len() + 1, "usemtl needs a material name".into()));
                }
                self.current_material = self.material_index.get(name.as_str()).copied();
                self.current = None;
            }
            b"mtllib" => {
                let name = rest_of_line(line);
                match load_materials(&folder.join(&name)) {
                    Ok((materials, names)) => {
                        let offset = self.materials.len();
                        self.materials.extend(materials);
                        for (name, index) in names {
                            self.material_index.insert(name, index + offset);
                        }
                    }
                    Err(message) => self.warnings.push(MeshWarning {
                        line: number,
                        message: format!(
                            "material library {message}; its materials are not used (the parts take the scene's surface)"
                        ),
                    }),
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn face<'a>(
        &mut self,
        words: impl Iterator<Item = Word<'a>>,
        number: usize,
    ) -> Result<(), LineError> {
        let counts = [self.positions.len(), self.uvs.len(), self.normals.len()];
        self.face.clear();
        for (column, word) in words {
            let mut corner = [MISSING; 3];
            for (kind, text) in word.split(|&b| b == b'/').enumerate() {
                if kind >= 3 {
                    return Err((column, "a face vertex has at most 3 indices".into()));
                }
                if text.is_empty() {
                    if kind == 0 {
                        return Err((column, "a face vertex needs a position index".into()));
                    }
                    continue;
                }
                let index = parse_index(text).ok_or_else(|| {
                    (
                        column,
                        format!("'{}' is not an index", String::from_utf8_lossy(word)),
                    )
                })?;
                let count = counts[kind] as i64;
                let resolved = if index < 0 { count + index } else { index - 1 };
                if resolved < 0 || resolved >= MISSING as i64 {
                    return Err((column, format!("index {index} names no element")));
                }
                if resolved >= count {
                    self.forward.push((kind, resolved as u32, number, column));
                }
                corner[kind] = resolved as u32;
            }
            self.face.push(corner);
        }
        // Points and lines are not surfaces.
        if self.face.len() < 3 {
            return Ok(());
        }
        let part = match self.current {
            Some(part) => part,
            None => {
                let material = self.current_material;
                let parts = &mut self.parts;
                let part = *self.part_of_material.entry(material).or_insert_with(|| {
                    parts.push(PartBuilder {
                        material,
                        corners: Vec::new(),
                        index_of: HashMap::with_hasher(BuildVertexHasher),
                        triangles: Vec::new(),
                    });
                    parts.len() - 1
                });
                self.current = Some(part);
                part
            }
        };
        let part_number = part as u32;
        let part = &mut self.parts[part];
        let defined = self.positions.len();
        let last_use = &mut self.last_use;
        if last_use.len() < defined {
            last_use.resize(defined, [u32::MAX; 4]);
        }
        let mut vertex = |corner: [u32; 3]| -> u32 {
            // Most positions come with one (uv, normal) in one part: the
            // position's last vertex answers without hashing.
            let quick = last_use.get_mut(corner[0] as usize);
            if let Some(&[p, uv, normal, index]) = quick.as_deref() {
                if p == part_number && uv == corner[1] && normal == corner[2] {
                    return index;
                }
            }
            let next = part.corners.len() as u32;
            let index = *part.index_of.entry(corner).or_insert_with(|| {
                part.corners.push(corner);
                next
            });
            if let Some(entry) = quick {
                *entry = [part_number, corner[1], corner[2], index];
            }
            index
        };
        // Numbered in the order of the corners, as tobj numbers them.
        self.corners.clear();
        self.corners
            .extend(self.face.iter().map(|&corner| vertex(corner)));
        super::triangulate(&self.corners, |t| part.triangles.push(t));
        Ok(())
    }

    fn finish(self) -> Result<(Vec<MeshPart>, Vec<MeshWarning>), String> {
        let counts = [self.positions.len(), self.uvs.len(), self.normals.len()];
        const NAMES: [&str; 3] = ["vertex", "texture coordinate", "normal"];
        if let Some(&(kind, index, line, column)) = self
            .forward
            .iter()
            .find(|(kind, index, _, _)| *index as usize >= counts[*kind])
        {
            return Err(format!(
                "{line}:{column}: {} {} of {}: no such element",
                NAMES[kind],
                index as u64 + 1,
                counts[kind]
            ));
        }
        let parts = self
            .parts
            .into_iter()
            .map(|part| {
                let with_uvs = part.corners.iter().all(|c| c[1] != MISSING);
                let with_normals = part.corners.iter().all(|c| c[2] != MISSING);
                let mesh = MeshData {
                    positions: part
                        .corners
                        .iter()
                        .map(|c| self.positions[c[0] as usize])
                        .collect(),
                    normals: if with_normals {
                        part.corners
                            .iter()
                            .map(|c| self.normals[c[2] as usize])
                            .collect()
                    } else {
                        Vec::new()
                    },
                    uvs: if with_uvs {
                        part.corners
                            .iter()
                            .map(|c| self.uvs[c[1] as usize])
                            .collect()
                    } else {
                        Vec::new()
                    },
                    colors: Vec::new(),
                    triangles: part.triangles,
                };
                let surface = part
                    .material
                    .and_then(|id| self.materials.get(id))
                    .map(surface_of_material);
                MeshPart { mesh, surface }
            })
            .collect();
        Ok((parts, self.warnings))
    }
}

/// The text after a line's keyword, trimmed (a file or material name may
/// hold spaces).
fn rest_of_line(line: &[u8]) -> String {
    let text = String::from_utf8_lossy(line);
    let text = text.trim_start();
    let after = text.find(char::is_whitespace).map_or("", |i| &text[i..]);
    after.trim().to_string()
}

/// `N` numbers from `words`; `end` is the column reported when words run out.
fn numbers<'a, const N: usize>(
    words: &mut impl Iterator<Item = Word<'a>>,
    end: usize,
    what: &str,
) -> Result<[f32; N], LineError> {
    let mut values = [0.0; N];
    for value in values.iter_mut() {
        let word = words
            .next()
            .ok_or_else(|| (end, format!("{what} needs {N} numbers")))?;
        *value = number_of(word)?;
    }
    Ok(values)
}

fn number_of((column, text): Word) -> Result<f32, LineError> {
    let shown = || String::from_utf8_lossy(text);
    let value =
        parse_f32(text).ok_or_else(|| (column, format!("'{}' is not a number", shown())))?;
    // A NaN or infinite coordinate makes every triangle it touches vanish,
    // and a mesh of them ended with "no triangles" and no place (as a PLY
    // file's is refused where it is written).
    if !value.is_finite() {
        return Err((
            column,
            format!(
                "'{}' is not a finite number (infinite or NaN in 32 bits)",
                shown()
            ),
        ));
    }
    Ok(value)
}

/// A decimal as `str::parse::<f32>` reads it, the common short forms by a
/// fast path that gives the same bits: with at most 2^24 as digits and a
/// power of ten up to 10^10, both are exact in f32 and one correctly rounded
/// division or multiplication is the correctly rounded value (Clinger's fast
/// path, "How to read floating point numbers accurately", PLDI 1990).
fn parse_f32(text: &[u8]) -> Option<f32> {
    const POWERS_OF_TEN: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];
    let (negative, digits_text) = match text {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, text),
    };
    let mut digits: u32 = 0;
    let mut scale = 0usize;
    let mut in_fraction = false;
    let mut any_digit = false;
    let mut fast = digits_text.len() <= 24;
    for &b in digits_text {
        match b {
            b'0'..=b'9' if fast => {
                any_digit = true;
                digits = digits * 10 + (b - b'0') as u32;
                if digits > 1 << 24 {
                    fast = false;
                }
                if in_fraction {
                    scale += 1;
                }
            }
            b'.' if !in_fraction => in_fraction = true,
            _ => fast = false,
        }
        if !fast {
            break;
        }
    }
    if fast && any_digit && scale <= 10 {
        let magnitude = digits as f32 / POWERS_OF_TEN[scale];
        return Some(if negative { -magnitude } else { magnitude });
    }
    std::str::from_utf8(text).ok()?.parse().ok()
}

/// A face index: an optionally signed decimal integer.
fn parse_index(text: &[u8]) -> Option<i64> {
    let (negative, digits) = match text {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, text),
    };
    if digits.is_empty() || digits.len() > 12 {
        return None;
    }
    let mut value: i64 = 0;
    for &b in digits {
        if !b.is_ascii_digit() {
            return None;
        }
        value = value * 10 + (b - b'0') as i64;
    }
    Some(if negative { -value } else { value })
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
        assert!(error.starts_with("5:7: "), "{error}");
    }

    #[test]
    fn line_counting_names_the_line_being_parsed() {
        let text = b"v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n";
        let error = read(text, Path::new(".")).unwrap_err();
        assert!(error.starts_with("3:7: "), "{error}");
    }

    /// Every triangle of a part as its corners' bits (position, normal,
    /// (u, v)), with the part's diffuse colour, sorted: what a render sees.
    fn resolved(parts: &[(MeshData, Option<[u32; 3]>)]) -> Vec<(Option<[u32; 3]>, Vec<u32>)> {
        let mut all = Vec::new();
        for (mesh, diffuse) in parts {
            for triangle in &mesh.triangles {
                let mut bits = Vec::new();
                for &i in triangle {
                    let i = i as usize;
                    bits.extend(mesh.positions[i].map(f32::to_bits));
                    bits.extend(mesh.normals.get(i).map_or([0; 3], |n| n.map(f32::to_bits)));
                    bits.extend(mesh.uvs.get(i).map_or([0; 2], |t| t.map(f32::to_bits)));
                }
                all.push((*diffuse, bits));
            }
        }
        all.sort();
        all
    }

    fn by_tobj(text: &[u8], folder: &Path) -> Vec<(MeshData, Option<[u32; 3]>)> {
        let options = tobj::LoadOptions {
            single_index: true,
            triangulate: true,
            ignore_points: true,
            ignore_lines: true,
        };
        let (models, materials) = tobj::load_obj_buf(&mut &text[..], &options, |name| {
            load_materials(&folder.join(name)).map_err(|_| tobj::LoadError::MaterialParseError)
        })
        .unwrap();
        let materials = materials.unwrap_or_default();
        models
            .into_iter()
            .map(|model| {
                let m = model.mesh;
                let n = m.positions.len() / 3;
                let diffuse = m
                    .material_id
                    .and_then(|id| materials.get(id))
                    .and_then(|mat| mat.diffuse)
                    .map(|d| d.map(f32::to_bits));
                let data = MeshData {
                    positions: m.positions.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
                    normals: if m.normals.len() == 3 * n {
                        m.normals.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
                    } else {
                        Vec::new()
                    },
                    uvs: if m.texcoords.len() == 2 * n {
                        m.texcoords.chunks(2).map(|c| [c[0], c[1]]).collect()
                    } else {
                        Vec::new()
                    },
                    colors: Vec::new(),
                    triangles: m.indices.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
                };
                (data, diffuse)
            })
            .collect()
    }

    /// Random well-formed OBJ files (every index form, negative indices, polygons, materials from a library, groups and
    /// comments) read by this reader and by tobj give the same triangles
    /// with the same materials, bit for bit; a file of one material gives
    /// the very same mesh (vertex order and all).
    #[test]
    fn random_files_read_as_tobj_reads_them() {
        use proptest::prelude::*;
        let dir = std::env::temp_dir().join(format!("stochray-obj-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("lib.mtl"),
            "newmtl red\nKd 0.8 0.1 0.1\nnewmtl blue\nKd 0.1 0.1 0.9\n",
        )
        .unwrap();
        let number = prop_oneof![
            (-2000i32..2000).prop_map(|i| format!("{}", i as f32 / 1000.0)),
            (-99999i32..99999).prop_map(|i| format!("{:.5}", i as f64 / 1e5)),
            any::<f32>()
                .prop_filter("finite", |f| f.is_finite())
                .prop_map(|f| format!("{f:e}")),
            (0u32..1 << 30).prop_map(|i| format!("-{i}.{}", i % 97)),
        ];
        // (kind, numbers) where kind 0 v, 1 vt, 2 vn.
        let element = (0usize..3, proptest::collection::vec(number, 3));
        // A face: corners as (position, uv, normal) choices, a line kind.
        let face = proptest::collection::vec((any::<u16>(), any::<u16>(), any::<u16>()), 3..7);
        let line = prop_oneof![
            4 => element.prop_map(|(k, n)| match k {
                0 => format!("v {} {} {}", n[0], n[1], n[2]),
                1 => format!("vt {} {}", n[0], n[1]),
                _ => format!("vn {} {} {}", n[0], n[1], n[2]),
            }),
            4 => (face, any::<bool>()).prop_map(|(f, negative)| format!("f {}", {
                // Placeholders resolved against the counts below.
                f.iter()
                    .map(|(a, b, c)| format!("@{a}@{b}@{c}@{}", negative as u8))
                    .collect::<Vec<_>>()
                    .join(" ")
            })),
            1 => prop_oneof![
                Just("usemtl red".to_string()),
                Just("usemtl blue".to_string()),
                Just("usemtl nowhere".to_string()),
                Just("g side".to_string()),
                Just("o thing".to_string()),
                Just("s 1".to_string()),
                Just("# a comment".to_string()),
                Just(String::new()),
            ],
        ];
        let file = (
            proptest::collection::vec(line, 1..60),
            0usize..4,
            any::<bool>(),
        );
        let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
            cases: 300,
            ..ProptestConfig::default()
        });
        runner
            .run(&file, |(lines, form, library)| {
                // Three of each element first, so every face can name some.
                let mut text = String::new();
                if library {
                    text.push_str("mtllib lib.mtl\n");
                }
                text.push_str("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n");
                text.push_str("vn 0 0 1\nvn 0 1 0\nvn 1 0 0\n");
                let mut counts = [3usize; 3];
                for line in &lines {
                    for (k, key) in ["v ", "vt ", "vn "].iter().enumerate() {
                        counts[k] += line.starts_with(key) as usize;
                    }
                    if let Some(corners) = line.strip_prefix("f ") {
                        let mut face = Vec::new();
                        for corner in corners.split(' ') {
                            let n: Vec<usize> = corner
                                .split('@')
                                .skip(1)
                                .map(|x| x.parse().unwrap())
                                .collect();
                            let index = |k: usize| {
                                if n[3] == 1 {
                                    format!("-{}", 1 + n[k] % counts[k])
                                } else {
                                    format!("{}", 1 + n[k] % counts[k])
                                }
                            };
                            face.push(match form {
                                0 => index(0),
                                1 => format!("{}/{}", index(0), index(1)),
                                2 => format!("{}//{}", index(0), index(2)),
                                _ => format!("{}/{}/{}", index(0), index(1), index(2)),
                            });
                        }
                        text.push_str(&format!("f {}\n", face.join(" ")));
                    } else {
                        text.push_str(line);
                        text.push('\n');
                    }
                }
                let expected = by_tobj(text.as_bytes(), &dir);
                let (parts, warnings) = read(text.as_bytes(), &dir).unwrap();
                prop_assert!(warnings.is_empty());
                let ours: Vec<(MeshData, Option<[u32; 3]>)> = parts
                    .into_iter()
                    .map(|p| {
                        let diffuse = p
                            .surface
                            .map(|s| [s.diffuse.x, s.diffuse.y, s.diffuse.z].map(f32::to_bits));
                        (p.mesh, diffuse)
                    })
                    .collect();
                prop_assert_eq!(resolved(&ours), resolved(&expected));
                let tobj_triangles = expected.iter().filter(|(m, _)| !m.triangles.is_empty());
                if tobj_triangles.count() == 1 && ours.len() == 1 {
                    let tobj_mesh = &expected
                        .iter()
                        .find(|(m, _)| !m.triangles.is_empty())
                        .unwrap()
                        .0;
                    prop_assert_eq!(&ours[0].0, tobj_mesh);
                }
                Ok(())
            })
            .unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
