//! Runs of plain triangles gathered as the parser reads them: the objects of
//! a run (one surface, one kind, no textures or transforms of their own)
//! become one [`ShapeDesc::TriangleList`] once there are
//! [`MIN_TRIANGLE_RUN`] of them, so a list of a million triangles is held as
//! one indexed mesh rather than a million objects. The builder turns the same
//! runs into the same meshes either way (`scene::builder`), so the image
//! does not change.

use std::sync::{mpsc, Arc};
use std::thread;

use crate::geometry::mesh::{MeshBuilder, MeshData};
use crate::math::{Vec2, Vec3};
use crate::scene::description::{
    ObjectDesc, ShapeDesc, SurfaceId, TriangleListDesc, TrianglePlaces, MIN_TRIANGLE_RUN,
};

/// What triangles of one run share: the surface, normals or not, (u, v)s or
/// not, and the file they are written in.
type RunKind = (Option<SurfaceId>, bool, bool, Arc<str>);

/// The run being gathered for one list of objects (the scene's, or a
/// `list`'s body).
#[derive(Default)]
pub(super) struct TriangleRun {
    kind: Option<RunKind>,
    /// The run's first triangles, kept as objects while it is short.
    first: Vec<ObjectDesc>,
    long: Option<LongRun>,
    /// Plain statements read from the text (`TokenSource::plain_triangles`),
    /// on their way to the builder.
    plain_text: Vec<u8>,
}

/// A run long enough to be a mesh: the mesh so far, its first triangle (its
/// surface and location stand for the run's), and where each triangle is.
struct LongRun {
    builder: RunBuilder,
    first: ObjectDesc,
    places: TrianglePlaces,
}

/// Triangles a long run gathers before its vertices are shared on a thread
/// of their own: past this, a list is long enough for the thread to pay.
const BUILD_BESIDE_AFTER: usize = 1 << 16;

/// Triangles handed to that thread at a time.
const BATCH: usize = 4096;

/// One triangle as the parser read it: vertices, normals, (u, v)s.
type RunTriangle = ([Vec3; 3], Option<[Vec3; 3]>, Option<[Vec2; 3]>);

/// Triangles on their way to the thread: read by the parser, or plain
/// statements' numbers as text (9 or 18 a line), read there.
enum Batch {
    Read(Vec<RunTriangle>),
    Plain { text: Vec<u8>, numbers: usize },
}

/// The triangle of one plain statement's numbers: `p1 p2 p3`, or `p1 n1 p2
/// n2 p3 n3` (as `parse_triangle` reads them).
fn plain_triangle(values: &[f32]) -> ([Vec3; 3], Option<[Vec3; 3]>) {
    let v = |k: usize| Vec3::new(values[3 * k], values[3 * k + 1], values[3 * k + 2]);
    if values.len() == 9 {
        ([v(0), v(1), v(2)], None)
    } else {
        ([v(0), v(2), v(4)], Some([v(1), v(3), v(5)]))
    }
}

/// The mesh of a long run, built here or, once the run is long, on a thread
/// beside the parser: the vertex sharing (a hash lookup per corner) then
/// overlaps the reading of the next triangles. The thread takes the
/// triangles in the order read, so the mesh is the same either way.
enum RunBuilder {
    Here(MeshBuilder),
    Beside {
        batch: Vec<RunTriangle>,
        sender: mpsc::SyncSender<Batch>,
        worker: thread::JoinHandle<MeshData>,
    },
}

impl RunBuilder {
    fn push(&mut self, vertices: &[Vec3; 3], normals: Option<&[Vec3; 3]>, uvs: Option<&[Vec2; 3]>) {
        match self {
            RunBuilder::Here(builder) => {
                builder.push(vertices, normals, uvs);
                if builder.triangle_count() == BUILD_BESIDE_AFTER {
                    self.move_beside();
                }
            }
            RunBuilder::Beside { batch, sender, .. } => {
                batch.push((*vertices, normals.copied(), uvs.copied()));
                if batch.len() == BATCH {
                    let full = std::mem::replace(batch, Vec::with_capacity(BATCH));
                    // The thread ends only when the sender goes, or if it
                    // panicked; `finish` then reports that.
                    let _ = sender.send(Batch::Read(full));
                }
            }
        }
    }

    /// Adds the triangles of plain statements' numbers (`numbers` a line):
    /// read on the thread if there is one, else here. `text` is left empty.
    fn push_plain(&mut self, text: &mut Vec<u8>, numbers: usize) {
        if let RunBuilder::Beside { batch, sender, .. } = self {
            // In order: the triangles read before these go first.
            if !batch.is_empty() {
                let _ = sender.send(Batch::Read(std::mem::take(batch)));
            }
            let text = std::mem::take(text);
            let _ = sender.send(Batch::Plain { text, numbers });
            return;
        }
        super::lexer::plain_triangle_numbers(text, numbers, |values| {
            let (vertices, normals) = plain_triangle(values);
            self.push(&vertices, normals.as_ref(), None);
        });
        text.clear();
    }

    /// Hands the builder to a thread of its own, if one can be made (else
    /// it goes on here).
    fn move_beside(&mut self) {
        // Two batches in flight at most: the parser waits rather than hold
        // the whole list as triangles.
        let (sender, batches) = mpsc::sync_channel::<Batch>(2);
        let (give_builder, take_builder) = mpsc::channel::<MeshBuilder>();
        let spawned = thread::Builder::new()
            .name("triangle run".into())
            .spawn(move || {
                let mut builder = take_builder.recv().expect("the builder is sent first");
                for batch in batches {
                    match batch {
                        Batch::Read(triangles) => {
                            for (vertices, normals, uvs) in &triangles {
                                builder.push(vertices, normals.as_ref(), uvs.as_ref());
                            }
                        }
                        Batch::Plain { text, numbers } => {
                            super::lexer::plain_triangle_numbers(&text, numbers, |values| {
                                let (vertices, normals) = plain_triangle(values);
                                builder.push(&vertices, normals.as_ref(), None);
                            });
                        }
                    }
                }
                builder.finish()
            });
        let Ok(worker) = spawned else {
            return;
        };
        let here = std::mem::replace(
            self,
            RunBuilder::Beside {
                batch: Vec::with_capacity(BATCH),
                sender,
                worker,
            },
        );
        if let RunBuilder::Here(builder) = here {
            give_builder
                .send(builder)
                .expect("the thread waits for the builder");
        }
    }

    fn finish(self) -> MeshData {
        match self {
            RunBuilder::Here(builder) => builder.finish(),
            RunBuilder::Beside {
                batch,
                sender,
                worker,
            } => {
                let _ = sender.send(Batch::Read(batch));
                drop(sender);
                worker
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            }
        }
    }
}

fn run_kind(object: &ObjectDesc) -> Option<RunKind> {
    match &object.shape {
        ShapeDesc::Triangle { normals, uvs, .. }
            if object.textures.is_empty()
                && object.motion.is_none()
                && object.transform.is_identity() =>
        {
            Some((
                object.surface,
                normals.is_some(),
                uvs.is_some(),
                object.location.file.clone(),
            ))
        }
        _ => None,
    }
}

impl TriangleRun {
    /// The surface, numbers a statement (9, or 18 with normals) and file of
    /// the run if it is long and its next triangles may come as plain
    /// statements (`TokenSource::plain_triangles`).
    pub(super) fn plain_kind(&self) -> Option<(SurfaceId, usize, Arc<str>)> {
        self.long.as_ref()?;
        match self.kind.as_ref()? {
            (Some(surface), normals, false, file) => {
                Some((*surface, if *normals { 18 } else { 9 }, file.clone()))
            }
            _ => None,
        }
    }

    /// The buffers plain statements are read into: their numbers' text and
    /// the run's places (with `plain_kind`'s run long, so there).
    pub(super) fn plain_buffers(&mut self) -> (&mut Vec<u8>, &mut TrianglePlaces) {
        let long = self
            .long
            .as_mut()
            .expect("plain statements join a long run");
        (&mut self.plain_text, &mut long.places)
    }

    /// Adds the plain statements read into `plain_buffers` to the run.
    pub(super) fn plain_read(&mut self, numbers: usize) {
        let long = self
            .long
            .as_mut()
            .expect("plain statements join a long run");
        long.builder.push_plain(&mut self.plain_text, numbers);
    }

    /// Adds `object` to `objects`, or to the run of triangles before it.
    pub(super) fn push(&mut self, objects: &mut Vec<ObjectDesc>, object: ObjectDesc) {
        let Some(kind) = run_kind(&object) else {
            self.finish(objects);
            objects.push(object);
            return;
        };
        if self.kind.as_ref() != Some(&kind) {
            self.finish(objects);
            self.kind = Some(kind);
        }
        if let Some(LongRun {
            builder, places, ..
        }) = &mut self.long
        {
            add_triangle(builder, places, &object);
            return;
        }
        self.first.push(object);
        if self.first.len() == MIN_TRIANGLE_RUN {
            let (_, with_normals, with_uvs, _) = self.kind.clone().expect("set above");
            let mut builder = RunBuilder::Here(MeshBuilder::new(with_normals, with_uvs));
            let mut places = TrianglePlaces::default();
            for triangle in &self.first {
                add_triangle(&mut builder, &mut places, triangle);
            }
            let mut first = std::mem::take(&mut self.first);
            first.truncate(1);
            self.long = Some(LongRun {
                builder,
                first: first.pop().expect("one triangle"),
                places,
            });
        }
    }

    /// Ends the run: its objects, or its one mesh, join `objects`.
    pub(super) fn finish(&mut self, objects: &mut Vec<ObjectDesc>) {
        self.kind = None;
        if let Some(LongRun {
            builder,
            first,
            mut places,
        }) = self.long.take()
        {
            places.shrink_to_fit();
            let list = TriangleListDesc {
                mesh: builder.finish(),
                file: first.location.file.clone(),
                places,
            };
            objects.push(ObjectDesc::new(
                ShapeDesc::TriangleList(Box::new(list)),
                first.surface,
                first.location,
            ));
        }
        objects.append(&mut self.first);
    }
}

fn add_triangle(builder: &mut RunBuilder, places: &mut TrianglePlaces, object: &ObjectDesc) {
    if let ShapeDesc::Triangle {
        vertices,
        normals,
        uvs,
    } = &object.shape
    {
        builder.push(vertices, normals.as_ref(), uvs.as_ref());
        places.push(object.location.line, object.location.column);
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::lang::parse_str;
    use crate::scene::description::{ShapeDesc, MIN_TRIANGLE_RUN};

    /// `count` flat triangles on a strip, each sharing an edge with the last.
    fn strip(count: usize, surface: &str) -> String {
        (0..count)
            .map(|i| {
                let x = i as f32;
                format!("triangle {surface} {x} 0 0  {} 0 0  {x} 1 0\n", x + 1.0)
            })
            .collect()
    }

    fn scene(body: &str) -> String {
        format!("surface a diffuse 1 0 0\nsurface b diffuse 0 1 0\n{body}")
    }

    /// Places held as runs read back as the places pushed, whatever their order.
    #[test]
    fn triangle_places_give_back_every_place() {
        let mut places = crate::scene::description::TrianglePlaces::default();
        let mut plain = Vec::new();
        let mut state = 0x9e37_79b9u64;
        let (mut line, mut column) = (1u32, 1u32);
        for _ in 0..5000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            match (state >> 60) % 4 {
                0 => column += 3,
                1 => line += 2,
                _ => line += 1,
            }
            if (state >> 50).is_multiple_of(7) {
                column = 1;
            }
            places.push(line, column);
            plain.push((line, column));
        }
        assert_eq!(places.len(), plain.len());
        for (k, &place) in plain.iter().enumerate() {
            assert_eq!(places.get(k), Some(place), "triangle {k}");
        }
        assert_eq!(places.get(plain.len()), None);
    }

    #[test]
    fn a_long_run_is_one_mesh_with_shared_vertices_and_each_triangles_place() {
        let desc = parse_str(&scene(&strip(40, "a")), "t.ray", Path::new("")).unwrap();
        assert_eq!(desc.objects.len(), 1);
        let ShapeDesc::TriangleList(list) = &desc.objects[0].shape else {
            panic!("{:?}", desc.objects[0].shape);
        };
        assert_eq!(list.mesh.triangles.len(), 40);
        // Vertices (i, 0, 0), (i + 1, 0, 0), (i, 1, 0): 41 on the x axis, 40 above.
        assert_eq!(list.mesh.positions.len(), 81);
        assert!(list.mesh.normals.is_empty());
        // The strip starts on line 3; triangle k is on line 3 + k, column 1.
        assert_eq!(list.location(7).line, 10);
        assert_eq!(list.location(7).column, 1);
        assert_eq!(desc.objects[0].location.line, 3);
        let surface = desc.objects[0].surface.expect("surface a");
        assert_eq!(desc.surfaces[surface.0 as usize].name.as_deref(), Some("a"));
    }

    /// A run long enough to be built on a thread beside the parser gives the
    /// mesh that one builder fed the same triangles in order gives.
    #[test]
    fn a_run_built_beside_the_parser_is_the_mesh_built_in_order() {
        let count = super::BUILD_BESIDE_AFTER + 3 * super::BATCH + 17;
        let desc = parse_str(&scene(&strip(count, "a")), "t.ray", Path::new("")).unwrap();
        let ShapeDesc::TriangleList(list) = &desc.objects[0].shape else {
            panic!("{:?}", desc.objects[0].shape);
        };
        let mut builder = crate::geometry::mesh::MeshBuilder::new(false, false);
        for i in 0..count {
            let x = i as f32;
            let v = |x: f32, y: f32| crate::math::Vec3::new(x, y, 0.0);
            builder.push(&[v(x, 0.0), v(x + 1.0, 0.0), v(x, 1.0)], None, None);
        }
        let expected = builder.finish();
        assert_eq!(list.mesh.triangles.len(), count);
        assert_eq!(list.mesh, expected);
        assert_eq!(list.location(count - 1).line, 3 + count as u32 - 1);
    }

    /// A list of `count` triangles on a grid, written in the forms the plain
    /// statements take and in forms they do not (a comment, an exponent, a
    /// sign apart from its digits, a statement over two lines, a longer
    /// surface name, a transform on the next line), mixed by a seed.
    fn mixed_list(count: usize, seed: u64) -> String {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            state >> 33
        };
        let number = |value: f32, form: u64| match form % 6 {
            0 => format!("{value}"),
            1 => format!("{value:.5}"),
            2 if value >= 0.0 => format!("+{value}"),
            3 if value.fract() == 0.0 => format!("{value}."),
            4 if value.abs() < 1.0 && value != 0.0 => {
                let text = format!("{value}");
                text.replacen("0.", ".", 1)
            }
            _ => format!("{value:.3}"),
        };
        let mut text = String::new();
        for k in 0..count {
            let (i, j) = ((k / 2 % 50) as f32, (k / 100) as f32);
            let z = |a: f32, b: f32| ((a * 0.37 + b * 0.11).sin() * 10.0).round() / 8.0 - 0.5;
            let corners = if k % 2 == 0 {
                [(i, j), (i + 1.0, j), (i + 1.0, j + 1.0)]
            } else {
                [(i, j), (i + 1.0, j + 1.0), (i, j + 1.0)]
            };
            let with_normals = (k / 700) % 2 == 1;
            let mut fields = Vec::new();
            for (a, b) in corners {
                fields.extend([a, b, z(a, b)].map(|v| number(v, next())));
                if with_normals {
                    fields.extend([-0.25, z(b, a), 1.0].map(|v| number(v, next())));
                }
            }
            let blank = if next() % 5 == 0 { "\t " } else { " " };
            let indent = if next() % 7 == 0 { "  " } else { "" };
            let surface = if next() % 97 == 0 { "s2" } else { "s" };
            let form = next() % 61;
            match form {
                1 => fields[1] = "5e-1".into(),
                2 => fields[2] = "- 0.5".into(),
                3 => fields[3] = format!("\n{}", fields[3]),
                _ => {}
            }
            let mut line = format!("{indent}triangle{blank}{surface} {}", fields.join(blank));
            match form {
                0 => line.push_str(" /* a comment */"),
                4 => line.push_str("\n    translate 0 0 1"),
                _ => {}
            }
            text.push_str(&line);
            text.push('\n');
        }
        text
    }

    /// The triangles read as plain statements (straight from the text) make
    /// the very objects, meshes and places that the tokens make of the same
    /// statements, for runs built here and on the thread beside the parser.
    #[test]
    fn plain_statements_read_as_the_tokens_read_them() {
        for (count, seed) in [(300, 1), (2000, 7), (super::BUILD_BESIDE_AFTER + 9000, 3)] {
            let list = mixed_list(count, seed);
            let head = "surface s diffuse 1 0 0\nsurface s2 diffuse 0 1 0\n";
            let plain = parse_str(&format!("{head}{list}"), "t.ray", Path::new("")).unwrap();
            // A comment at the end of each line leaves its tokens as they
            // were but makes no line a plain statement.
            let commented = list.replace('\n', " /**/\n");
            let tokens = parse_str(&format!("{head}{commented}"), "t.ray", Path::new("")).unwrap();
            assert_eq!(plain.objects.len(), tokens.objects.len(), "{count}");
            let mut meshes = 0;
            for (a, b) in plain.objects.iter().zip(&tokens.objects) {
                assert_eq!(a.location, b.location);
                assert_eq!(a.surface, b.surface);
                assert_eq!(a.transform, b.transform);
                match (&a.shape, &b.shape) {
                    (ShapeDesc::TriangleList(a), ShapeDesc::TriangleList(b)) => {
                        assert_eq!(a.mesh, b.mesh);
                        assert_eq!(a.places.len(), b.places.len());
                        for k in 0..a.places.len() {
                            assert_eq!(a.location(k), b.location(k), "triangle {k}");
                        }
                        meshes += 1;
                    }
                    (a, b) => assert_eq!(a, b),
                }
            }
            assert!(meshes >= 2, "{meshes} meshes of {count}");
        }
    }

    /// A mistake after plain statements is reported where the tokens
    /// report it, on its own line and column.
    #[test]
    fn a_mistake_after_plain_statements_keeps_its_place() {
        let mut body = strip(400, "a");
        body.push_str("triangle a 0 0 0  1 0 0  1 x 0\n");
        body.push_str(&strip(30, "a"));
        let error = parse_str(&scene(&body), "t.ray", Path::new("")).unwrap_err();
        let commented = body.replace('\n', " /**/\n");
        let expected = parse_str(&scene(&commented), "t.ray", Path::new("")).unwrap_err();
        assert_eq!(error.to_string(), expected.to_string());
        // Two lines of surfaces, 400 triangles, then the mistake.
        assert!(error.to_string().starts_with("t.ray:403:28: "), "{error}");
    }

    #[test]
    fn short_runs_stay_triangles_and_other_objects_or_surfaces_break_runs() {
        let short = strip(MIN_TRIANGLE_RUN - 1, "a");
        let body = format!(
            "{short}sphere a 1 0 0 0\n{}{}",
            strip(MIN_TRIANGLE_RUN, "a"),
            strip(MIN_TRIANGLE_RUN, "b")
        );
        let desc = parse_str(&scene(&body), "t.ray", Path::new("")).unwrap();
        let kinds: Vec<&str> = desc
            .objects
            .iter()
            .map(|o| match &o.shape {
                ShapeDesc::Triangle { .. } => "triangle",
                ShapeDesc::TriangleList(_) => "list",
                ShapeDesc::Sphere { .. } => "sphere",
                _ => "other",
            })
            .collect();
        let mut expected = vec!["triangle"; MIN_TRIANGLE_RUN - 1];
        expected.extend(["sphere", "list", "list"]);
        assert_eq!(kinds, expected);
    }

    #[test]
    fn triangles_in_a_list_gather_but_csg_operands_and_transformed_ones_do_not() {
        let in_list = format!("list\n{}end\n", strip(20, "a"));
        let desc = parse_str(&scene(&in_list), "t.ray", Path::new("")).unwrap();
        let ShapeDesc::List { children, .. } = &desc.objects[0].shape else {
            panic!("a list");
        };
        assert_eq!(children.len(), 1);
        assert!(matches!(children[0].shape, ShapeDesc::TriangleList(_)));

        let in_union = format!("union\n{}end\n", strip(20, "a"));
        let desc = parse_str(&scene(&in_union), "t.ray", Path::new("")).unwrap();
        let ShapeDesc::Csg { children, .. } = &desc.objects[0].shape else {
            panic!("a CSG object");
        };
        assert_eq!(children.len(), 20);

        let moved = strip(20, "a").replace('\n', " translate 1 0 0\n");
        let desc = parse_str(&scene(&moved), "t.ray", Path::new("")).unwrap();
        assert_eq!(desc.objects.len(), 20);
    }

    #[test]
    fn a_degenerate_triangle_of_a_mesh_is_reported_at_its_own_line() {
        let mut body = strip(20, "a");
        // Triangle 6 (line 3 + 5 = 8) collapses to a line.
        let lines: Vec<&str> = body.lines().collect();
        let mut lines: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        lines[5] = "triangle a 0 0 0  1 0 0  2 0 0".to_string();
        body = lines.join("\n") + "\n";
        let desc = parse_str(&scene(&body), "t.ray", Path::new("")).unwrap();
        assert_eq!(desc.objects.len(), 1);
        let (_, warnings) = crate::scene::build(&desc).unwrap();
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert_eq!(
            (warnings[0].location.line, warnings[0].location.column),
            (8, 1)
        );
        assert!(
            warnings[0].message.ends_with("object ignored"),
            "{}",
            warnings[0].message
        );
    }
}
