//! PLY (Stanford polygon files): ASCII, binary little-endian and binary
//! big-endian, read by a reader of our own.
//!
//! What is read: the `vertex` element's `x y z`, `nx ny nz`, texture
//! coordinates (`u v`, `s t`, `texture_u texture_v`, `texture_s texture_t`)
//! and colours (`red green blue`: integers scaled by their type's maximum,
//! floats as they are), and the `face` element's index list
//! (`vertex_indices` or `vertex_index`); polygons of more than three vertices
//! are split into a fan (halved round beyond 64 vertices:
//! [`super::triangulate`]). Other properties and elements are skipped.
//!
//! Every count in the header is checked against the file's size before
//! anything is allocated for it, so a header cannot ask for more memory than
//! the file could fill. Errors name the line (ASCII, and the header) or the
//! byte offset (binary data) where the file goes wrong.

use super::MeshData;

/// A PLY file's trouble: where (`line N` or `byte N`) and what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlyError {
    pub place: Place,
    pub message: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Place {
    Line(usize),
    Byte(usize),
}

impl PlyError {
    /// `LINE: message` or ` byte N: message`, to follow a file name and a
    /// colon.
    pub fn describe(&self) -> String {
        match self.place {
            Place::Line(n) => format!("{n}: {}", self.message),
            Place::Byte(n) => format!(" byte {n}: {}", self.message),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    LittleEndian,
    BigEndian,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// What a colour of this type means full intensity by.
    fn color_scale(self) -> f64 {
        match self {
            Scalar::I8 => 127.0,
            Scalar::U8 => 255.0,
            Scalar::I16 => 32767.0,
            Scalar::U16 => 65535.0,
            Scalar::I32 => 2147483647.0,
            Scalar::U32 => 4294967295.0,
            Scalar::F32 | Scalar::F64 => 1.0,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// Whether an integer written in an ASCII file fits the type the header
    /// gives it (300 is no `uchar`; a binary file cannot hold one).
    fn holds(self, value: f64) -> bool {
        let (low, high) = match self {
            Scalar::I8 => (i8::MIN as f64, i8::MAX as f64),
            Scalar::U8 => (0.0, u8::MAX as f64),
            Scalar::I16 => (i16::MIN as f64, i16::MAX as f64),
            Scalar::U16 => (0.0, u16::MAX as f64),
            Scalar::I32 => (i32::MIN as f64, i32::MAX as f64),
            Scalar::U32 => (0.0, u32::MAX as f64),
            Scalar::F32 | Scalar::F64 => return true,
        };
        (low..=high).contains(&value)
    }
}

#[derive(Clone, Debug)]
enum PropertyKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: PropertyKind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
    line: usize,
}

/// Where a vertex property goes: a slot of `[x y z nx ny nz u v r g b]`.
const SLOTS: usize = 11;

fn vertex_slot(name: &str) -> Option<usize> {
    Some(match name {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        "nx" => 3,
        "ny" => 4,
        "nz" => 5,
        "u" | "s" | "texture_u" | "texture_s" => 6,
        "v" | "t" | "texture_v" | "texture_t" => 7,
        "red" | "r" => 8,
        "green" | "g" => 9,
        "blue" | "b" => 10,
        _ => return None,
    })
}

/// Reads a PLY file's bytes.
pub fn read(bytes: &[u8]) -> Result<MeshData, PlyError> {
    let (format, elements, body_start, body_line) = read_header(bytes)?;
    let mut reader = match format {
        Format::Ascii => Reader::Ascii(AsciiReader {
            bytes,
            position: body_start,
            line: body_line,
        }),
        _ => Reader::Binary(BinaryReader {
            bytes,
            position: body_start,
            big_endian: format == Format::BigEndian,
        }),
    };
    let mut mesh = MeshData::default();
    for element in &elements {
        match element.name.as_str() {
            "vertex" => read_vertices(&mut reader, element, &mut mesh)?,
            "face" => read_faces(&mut reader, element, &mut mesh)?,
            _ => {
                for _ in 0..element.count {
                    skip_record(&mut reader, element)?;
                }
            }
        }
    }
    if let Some((k, t)) = mesh
        .triangles
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&i| i as usize >= mesh.positions.len()))
    {
        let index = t.iter().max().copied().unwrap_or(0);
        return Err(PlyError {
            place: reader.place(),
            message: format!(
                "face {} uses vertex {index}, but there are {} vertices",
                k + 1,
                mesh.positions.len()
            ),
        });
    }
    Ok(mesh)
}

fn header_error(line: usize, message: impl Into<String>) -> PlyError {
    PlyError {
        place: Place::Line(line),
        message: message.into(),
    }
}

/// The format, the elements, where the data starts and its line number.
fn read_header(bytes: &[u8]) -> Result<(Format, Vec<Element>, usize, usize), PlyError> {
    let mut position = 0;
    let mut line_number = 0;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    // Each record takes at least a byte: no count may exceed the file size.
    let limit = bytes.len();
    loop {
        line_number += 1;
        let Some(end) = bytes[position..].iter().position(|&b| b == b'\n') else {
            return Err(header_error(
                line_number,
                "the header ends before 'end_header'",
            ));
        };
        let raw = &bytes[position..position + end];
        position += end + 1;
        let text = std::str::from_utf8(raw)
            .map_err(|_| header_error(line_number, "the header is not text"))?;
        let words: Vec<&str> = text.split_ascii_whitespace().collect();
        if line_number == 1 {
            if words != ["ply"] {
                return Err(header_error(
                    1,
                    "not a PLY file (it does not start with 'ply')",
                ));
            }
            continue;
        }
        match words.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                format = Some(match words.get(1..) {
                    Some(["ascii", "1.0"]) => Format::Ascii,
                    Some(["binary_little_endian", "1.0"]) => Format::LittleEndian,
                    Some(["binary_big_endian", "1.0"]) => Format::BigEndian,
                    _ => {
                        return Err(header_error(
                            line_number,
                            format!("unknown format '{}'", words[1..].join(" ")),
                        ))
                    }
                })
            }
            Some("element") => {
                let [_, name, count] = words[..] else {
                    return Err(header_error(line_number, "expected 'element NAME COUNT'"));
                };
                let count: usize = count
                    .parse()
                    .ok()
                    .filter(|&c| c <= limit && c <= u32::MAX as usize)
                    .ok_or_else(|| {
                        header_error(
                            line_number,
                            format!("element {name} {count}: more than this file can hold"),
                        )
                    })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    line: line_number,
                });
            }
            Some("property") => {
                let Some(element) = elements.last_mut() else {
                    return Err(header_error(line_number, "a property before any element"));
                };
                let bad_type =
                    |name: &str| header_error(line_number, format!("unknown type '{name}'"));
                let property =
                    match words[1..] {
                        ["list", count, item, name] => Property {
                            name: name.to_string(),
                            kind: PropertyKind::List {
                                count: match Scalar::parse(count) {
                                    Some(scalar) if scalar.is_integer() => scalar,
                                    Some(_) => {
                                        return Err(header_error(
                                            line_number,
                                            format!(
                                                "a list's count must be of an integer type, \
                                                 not '{count}'"
                                            ),
                                        ))
                                    }
                                    None => return Err(bad_type(count)),
                                },
                                item: Scalar::parse(item).ok_or_else(|| bad_type(item))?,
                            },
                        },
                        [kind, name] => Property {
                            name: name.to_string(),
                            kind: PropertyKind::Scalar(
                                Scalar::parse(kind).ok_or_else(|| bad_type(kind))?,
                            ),
                        },
                        _ => return Err(header_error(
                            line_number,
                            "expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'",
                        )),
                    };
                element.properties.push(property);
            }
            Some("end_header") => break,
            Some(other) => {
                return Err(header_error(
                    line_number,
                    format!("unknown header line '{other}'"),
                ))
            }
        }
    }
    let format = format.ok_or_else(|| header_error(line_number, "no 'format' line"))?;
    let vertex = elements.iter().find(|e| e.name == "vertex");
    match vertex {
        Some(v)
            if ["x", "y", "z"].iter().all(|axis| {
                v.properties
                    .iter()
                    .any(|p| p.name == *axis && matches!(p.kind, PropertyKind::Scalar(_)))
            }) => {}
        Some(v) => {
            return Err(header_error(v.line, "the vertices have no x, y and z"));
        }
        None => return Err(header_error(line_number, "no 'element vertex'")),
    }
    if let Some(face) = elements.iter().find(|e| e.name == "face") {
        if face_list(face).is_none() {
            return Err(header_error(
                face.line,
                "the faces have no 'vertex_indices' list",
            ));
        }
    }
    Ok((format, elements, position, line_number + 1))
}

fn face_list(face: &Element) -> Option<usize> {
    face.properties.iter().position(|p| {
        matches!(p.kind, PropertyKind::List { .. })
            && (p.name == "vertex_indices" || p.name == "vertex_index")
    })
}

fn read_vertices(
    reader: &mut Reader,
    element: &Element,
    mesh: &mut MeshData,
) -> Result<(), PlyError> {
    let slots: Vec<Option<usize>> = element
        .properties
        .iter()
        .map(|p| match p.kind {
            PropertyKind::Scalar(_) => vertex_slot(&p.name),
            PropertyKind::List { .. } => None,
        })
        .collect();
    let has = |slot: usize| slots.contains(&Some(slot));
    let (normals, uvs, colors) = ((3..6).all(has), (6..8).all(has), (8..11).all(has));
    let color_scale: Vec<f64> = element
        .properties
        .iter()
        .map(|p| match p.kind {
            PropertyKind::Scalar(s) => s.color_scale(),
            PropertyKind::List { .. } => 1.0,
        })
        .collect();
    mesh.positions.reserve_exact(element.count);
    if normals {
        mesh.normals.reserve_exact(element.count);
    }
    if uvs {
        mesh.uvs.reserve_exact(element.count);
    }
    if colors {
        mesh.colors.reserve_exact(element.count);
    }
    let mut values = [0.0f64; SLOTS];
    for _ in 0..element.count {
        reader.start_record()?;
        for (k, property) in element.properties.iter().enumerate() {
            match (&property.kind, slots[k]) {
                (PropertyKind::Scalar(s), Some(slot)) => {
                    let place = reader.place();
                    let value = reader.scalar(*s)?;
                    // Kept as f32: a double beyond its range would be an
                    // infinite coordinate, and its triangles would vanish.
                    if slot < 8 && value.abs() > f32::MAX as f64 {
                        return Err(PlyError {
                            place,
                            message: format!("{value:e} is beyond the range of 32-bit floats"),
                        });
                    }
                    values[slot] = if slot >= 8 {
                        value / color_scale[k]
                    } else {
                        value
                    };
                }
                _ => skip_property(reader, &property.kind)?,
            }
        }
        reader.end_record()?;
        let f = |i: usize| values[i] as f32;
        mesh.positions.push([f(0), f(1), f(2)]);
        if normals {
            mesh.normals.push([f(3), f(4), f(5)]);
        }
        if uvs {
            mesh.uvs.push([f(6), f(7)]);
        }
        if colors {
            mesh.colors
                .push([f(8), f(9), f(10)].map(|c| c.clamp(0.0, 1.0)));
        }
    }
    Ok(())
}

fn read_faces(reader: &mut Reader, element: &Element, mesh: &mut MeshData) -> Result<(), PlyError> {
    let list = face_list(element).expect("checked with the header");
    mesh.triangles.reserve(element.count);
    let mut polygon: Vec<u32> = Vec::with_capacity(8);
    for _ in 0..element.count {
        reader.start_record()?;
        for (k, property) in element.properties.iter().enumerate() {
            if k != list {
                skip_property(reader, &property.kind)?;
                continue;
            }
            let PropertyKind::List { count, item } = property.kind else {
                unreachable!("face_list finds a list");
            };
            let place = reader.place();
            let n = reader.count(count)?;
            if n < 3 {
                return Err(PlyError {
                    place,
                    message: format!("a face of {n} vertices (at least 3)"),
                });
            }
            polygon.clear();
            for _ in 0..n {
                let place = reader.place();
                let index = reader.scalar(item)?;
                if !(index >= 0.0 && index <= u32::MAX as f64 && index.fract() == 0.0) {
                    return Err(PlyError {
                        place,
                        message: format!("'{index}' is not a vertex index"),
                    });
                }
                polygon.push(index as u32);
            }
            super::triangulate(&polygon, |t| mesh.triangles.push(t));
        }
        reader.end_record()?;
    }
    Ok(())
}

fn skip_record(reader: &mut Reader, element: &Element) -> Result<(), PlyError> {
    reader.start_record()?;
    for property in &element.properties {
        skip_property(reader, &property.kind)?;
    }
    reader.end_record()
}

fn skip_property(reader: &mut Reader, kind: &PropertyKind) -> Result<(), PlyError> {
    match *kind {
        PropertyKind::Scalar(s) => reader.scalar(s).map(|_| ()),
        PropertyKind::List { count, item } => {
            let n = reader.count(count)?;
            for _ in 0..n {
                reader.scalar(item)?;
            }
            Ok(())
        }
    }
}

enum Reader<'a> {
    Ascii(AsciiReader<'a>),
    Binary(BinaryReader<'a>),
}

impl Reader<'_> {
    fn place(&self) -> Place {
        match self {
            Reader::Ascii(r) => Place::Line(r.line),
            Reader::Binary(r) => Place::Byte(r.position),
        }
    }

    #[inline]
    fn scalar(&mut self, kind: Scalar) -> Result<f64, PlyError> {
        match self {
            Reader::Ascii(r) => r.number(kind),
            Reader::Binary(r) => r.scalar(kind),
        }
    }

    /// A list's length: a non-negative integer no larger than what is left
    /// of the file (each item takes at least a byte).
    fn count(&mut self, kind: Scalar) -> Result<usize, PlyError> {
        let place = self.place();
        let value = self.scalar(kind)?;
        let left = match self {
            Reader::Ascii(r) => r.bytes.len() - r.position,
            Reader::Binary(r) => r.bytes.len() - r.position,
        };
        if value < 0.0 || value > left as f64 {
            let why = if value < 0.0 {
                "a list cannot have fewer than 0"
            } else {
                "more than the rest of the file holds"
            };
            return Err(PlyError {
                place,
                message: format!("a list of {value} items: {why}"),
            });
        }
        Ok(value as usize)
    }

    fn start_record(&mut self) -> Result<(), PlyError> {
        match self {
            Reader::Ascii(r) => r.start_line(),
            Reader::Binary(_) => Ok(()),
        }
    }

    fn end_record(&mut self) -> Result<(), PlyError> {
        match self {
            Reader::Ascii(r) => r.end_line(),
            Reader::Binary(_) => Ok(()),
        }
    }
}

/// ASCII data: one record a line, numbers separated by blanks.
struct AsciiReader<'a> {
    bytes: &'a [u8],
    position: usize,
    line: usize,
}

impl AsciiReader<'_> {
    fn error(&self, message: impl Into<String>) -> PlyError {
        PlyError {
            place: Place::Line(self.line),
            message: message.into(),
        }
    }

    /// Skips spaces, tabs and carriage returns.
    #[inline]
    fn skip_blanks(&mut self) {
        while self.position < self.bytes.len()
            && matches!(self.bytes[self.position], b' ' | b'\t' | b'\r')
        {
            self.position += 1;
        }
    }

    /// Skips blank lines before a record.
    fn start_line(&mut self) -> Result<(), PlyError> {
        loop {
            self.skip_blanks();
            match self.bytes.get(self.position) {
                Some(b'\n') => {
                    self.position += 1;
                    self.line += 1;
                }
                Some(_) => return Ok(()),
                None => return Err(self.error("the file ends before its last record")),
            }
        }
    }

    fn end_line(&mut self) -> Result<(), PlyError> {
        self.skip_blanks();
        match self.bytes.get(self.position) {
            Some(b'\n') => {
                self.position += 1;
                self.line += 1;
                Ok(())
            }
            None => Ok(()),
            Some(_) => Err(self.error("more numbers on the line than the header lists")),
        }
    }

    #[inline]
    fn number(&mut self, kind: Scalar) -> Result<f64, PlyError> {
        self.skip_blanks();
        let start = self.position;
        while self.position < self.bytes.len()
            && !matches!(self.bytes[self.position], b' ' | b'\t' | b'\r' | b'\n')
        {
            self.position += 1;
        }
        let word = &self.bytes[start..self.position];
        if word.is_empty() {
            return Err(self.error("fewer numbers on the line than the header lists"));
        }
        // Only ASCII bytes reach a number, so this cannot fail for one.
        let text = std::str::from_utf8(word).unwrap_or("");
        let value = if kind.is_integer() {
            text.parse::<i64>()
                .ok()
                .map(|v| v as f64)
                .filter(|v| kind.holds(*v))
        } else {
            text.parse::<f64>().ok().filter(|v| v.is_finite())
        };
        value.ok_or_else(|| {
            let shown: String = String::from_utf8_lossy(word).chars().take(32).collect();
            self.error(format!("'{shown}' is not a number of type {kind:?}").to_lowercase())
        })
    }
}

/// Binary data: values packed back to back in the file's byte order.
struct BinaryReader<'a> {
    bytes: &'a [u8],
    position: usize,
    big_endian: bool,
}

impl BinaryReader<'_> {
    #[inline]
    fn take<const N: usize>(&mut self) -> Result<[u8; N], PlyError> {
        let Some(slice) = self.bytes.get(self.position..self.position + N) else {
            return Err(PlyError {
                place: Place::Byte(self.position),
                message: "the file ends in the middle of its data (truncated?)".into(),
            });
        };
        self.position += N;
        let mut array: [u8; N] = slice.try_into().expect("N bytes");
        if self.big_endian {
            array.reverse();
        }
        Ok(array)
    }

    #[inline]
    fn scalar(&mut self, kind: Scalar) -> Result<f64, PlyError> {
        let start = self.position;
        let value = match kind {
            Scalar::I8 => i8::from_le_bytes(self.take()?) as f64,
            Scalar::U8 => u8::from_le_bytes(self.take()?) as f64,
            Scalar::I16 => i16::from_le_bytes(self.take()?) as f64,
            Scalar::U16 => u16::from_le_bytes(self.take()?) as f64,
            Scalar::I32 => i32::from_le_bytes(self.take()?) as f64,
            Scalar::U32 => u32::from_le_bytes(self.take()?) as f64,
            Scalar::F32 => f32::from_le_bytes(self.take()?) as f64,
            Scalar::F64 => f64::from_le_bytes(self.take()?),
        };
        if !value.is_finite() {
            return Err(PlyError {
                place: Place::Byte(start),
                message: "a number that is infinite or NaN".into(),
            });
        }
        debug_assert_eq!(self.position - start, kind.size());
        Ok(value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const ASCII_SQUARE: &str = "ply\nformat ascii 1.0\ncomment a unit square\n\
        element vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
        property uchar red\nproperty uchar green\nproperty uchar blue\n\
        element face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0 255 0 0\n1 0 0 255 0 0\n1 1 0 0 0 255\n0 1 0 0 0 255\n4 0 1 2 3\n";

    /// The same mesh as binary PLY: positions, normals, (u, v), and one
    /// quad, with an extra ignored element between.
    fn binary_square(big_endian: bool) -> Vec<u8> {
        let format = if big_endian {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut bytes = format!(
            "ply\nformat {format} 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
             property float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
             property double s\nproperty double t\nelement edge 1\nproperty int a\n\
             property list ushort short stuff\nelement face 1\n\
             property int flags\nproperty list uchar uint vertex_indices\nend_header\n"
        )
        .into_bytes();
        let mut put = |b: &[u8]| {
            let mut b = b.to_vec();
            if big_endian {
                b.reverse();
            }
            bytes.extend_from_slice(&b);
        };
        for [x, y] in [[0.0f32, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]] {
            for c in [x, y, 0.0, 0.0, 0.0, 1.0] {
                put(&c.to_le_bytes());
            }
            put(&(x as f64).to_le_bytes());
            put(&(y as f64).to_le_bytes());
        }
        put(&7i32.to_le_bytes());
        put(&2u16.to_le_bytes());
        put(&(-1i16).to_le_bytes());
        put(&5i16.to_le_bytes());
        put(&0i32.to_le_bytes());
        put(&[4u8]);
        for i in [0u32, 1, 2, 3] {
            put(&i.to_le_bytes());
        }
        bytes
    }

    #[test]
    fn ascii_with_colours_and_a_quad() {
        let mesh = read(ASCII_SQUARE.as_bytes()).unwrap();
        assert_eq!(mesh.positions.len(), 4);
        assert_eq!(mesh.positions[2], [1.0, 1.0, 0.0]);
        // The quad becomes a fan of two triangles.
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(mesh.colors[0], [1.0, 0.0, 0.0]);
        assert_eq!(mesh.colors[3], [0.0, 0.0, 1.0]);
        assert!(mesh.normals.is_empty() && mesh.uvs.is_empty());
        let mean = mesh.mean_color().unwrap();
        assert_eq!((mean.x, mean.y, mean.z), (0.5, 0.0, 0.5));
    }

    #[test]
    fn both_byte_orders_read_the_same_mesh() {
        let little = read(&binary_square(false)).unwrap();
        let big = read(&binary_square(true)).unwrap();
        assert_eq!(little, big);
        assert_eq!(little.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(little.normals, vec![[0.0, 0.0, 1.0]; 4]);
        assert_eq!(little.uvs[2], [1.0, 1.0]);
        // And the ASCII file's positions.
        assert_eq!(
            little.positions,
            read(ASCII_SQUARE.as_bytes()).unwrap().positions
        );
    }

    #[test]
    fn errors_name_the_line_or_the_byte() {
        let bad_number = ASCII_SQUARE.replace("1 1 0 0 0 255", "1 one 0 0 0 255");
        let e = read(bad_number.as_bytes()).unwrap_err();
        // Header: 13 lines; the third vertex is line 16.
        assert_eq!(e.place, Place::Line(16), "{e:?}");
        assert!(e.message.contains("'one'"), "{e:?}");
        let short_line = ASCII_SQUARE.replace("1 0 0 255 0 0", "1 0 0 255");
        assert_eq!(
            read(short_line.as_bytes()).unwrap_err().place,
            Place::Line(15)
        );
        let bad_index = ASCII_SQUARE.replace("4 0 1 2 3", "3 0 1 9");
        let e = read(bad_index.as_bytes()).unwrap_err();
        assert!(e.message.contains("vertex 9"), "{e:?}");
        let bad_type = ASCII_SQUARE.replace("property float y", "property real y");
        assert_eq!(read(bad_type.as_bytes()).unwrap_err().place, Place::Line(6));
        // A list counted by a float: a type PLY has, but not for a count.
        let float_count = ASCII_SQUARE.replace("property list uchar", "property list float");
        let e = read(float_count.as_bytes()).unwrap_err();
        assert!(
            e.message
                .contains("must be of an integer type, not 'float'"),
            "{e:?}"
        );
        let not_ply = read(b"solid cube\n").unwrap_err();
        assert_eq!(not_ply.place, Place::Line(1));
        let bytes = binary_square(false);
        let header = bytes.len() - (4 * 40 + 4 + 6 + 4 + 1 + 16);
        let e = read(&bytes[..bytes.len() - 3]).unwrap_err();
        // The last index starts 4 bytes before the end.
        assert_eq!(
            e.place,
            Place::Byte(bytes.len() - 4),
            "{e:?} (header {header})"
        );
    }

    #[test]
    fn header_counts_cannot_ask_for_more_than_the_file_holds() {
        let huge = ASCII_SQUARE.replace("element vertex 4", "element vertex 4000000000");
        let e = read(huge.as_bytes()).unwrap_err();
        assert_eq!(e.place, Place::Line(4));
        let long_list = ASCII_SQUARE.replace("4 0 1 2 3", "200 0 1 2 3");
        assert!(read(long_list.as_bytes()).is_err());
    }

    proptest! {
        #[test]
        fn every_truncation_is_an_error_not_a_panic(cut in 0usize..400, big in any::<bool>()) {
            let bytes = binary_square(big);
            let cut = cut.min(bytes.len() - 1);
            prop_assert!(read(&bytes[..cut]).is_err());
            let text = ASCII_SQUARE.as_bytes();
            let cut = cut.min(text.len() - 2);
            // Cutting the last line's end keeps a whole record: only shorter
            // cuts must fail.
            prop_assert!(read(&text[..cut]).is_err());
        }

        #[test]
        fn corrupted_bytes_never_panic(position in 0usize..400, value in any::<u8>()) {
            let mut bytes = binary_square(false);
            let position = position % bytes.len();
            bytes[position] = value;
            if let Ok(mesh) = read(&bytes) {
                prop_assert!(mesh.check_indices().is_ok());
            }
        }

        #[test]
        fn random_meshes_round_trip_through_ascii(
            points in proptest::collection::vec((-1e3f32..1e3, -1e3f32..1e3, -1e3f32..1e3), 3..20),
            seed in any::<u64>(),
        ) {
            let n = points.len() as u64;
            let triangles: Vec<[u32; 3]> = (0..n)
                .map(|k| {
                    let pick = |s: u64| ((seed.wrapping_mul(s * 2654435761 + k + 1) >> 7) % n) as u32;
                    [pick(1), pick(2), pick(3)]
                })
                .collect();
            let mut text = format!(
                "ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\n\
                 property float z\nelement face {}\nproperty list uchar uint vertex_index\nend_header\n",
                triangles.len()
            );
            for (x, y, z) in &points {
                text += &format!("{x:?} {y:?} {z:?}\n");
            }
            for [a, b, c] in &triangles {
                text += &format!("3 {a} {b} {c}\n");
            }
            let mesh = read(text.as_bytes()).unwrap();
            let expected: Vec<[f32; 3]> = points.iter().map(|&(x, y, z)| [x, y, z]).collect();
            prop_assert_eq!(mesh.positions, expected);
            prop_assert_eq!(mesh.triangles, triangles);
        }
    }
}
