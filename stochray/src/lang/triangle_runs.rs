//! Runs of plain triangles gathered as the parser reads them: the objects of
//! a run (one surface, one kind, no textures or transforms of their own)
//! become one [`ShapeDesc::TriangleList`] once there are
//! [`MIN_TRIANGLE_RUN`] of them, so a list of a million triangles is held as
//! one indexed mesh rather than a million objects. The builder turns the same
//! runs into the same meshes either way (`scene::builder`), so the image
//! does not change.

use std::sync::Arc;

use crate::geometry::mesh::MeshBuilder;
use crate::scene::description::{
    ObjectDesc, ShapeDesc, SurfaceId, TriangleListDesc, MIN_TRIANGLE_RUN,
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
}

/// A run long enough to be a mesh: the mesh so far, its first triangle (its
/// surface and location stand for the run's), and where each triangle is.
struct LongRun {
    builder: MeshBuilder,
    first: ObjectDesc,
    places: Vec<(u32, u32)>,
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
            let mut builder = MeshBuilder::new(with_normals, with_uvs);
            let mut places = Vec::new();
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

fn add_triangle(builder: &mut MeshBuilder, places: &mut Vec<(u32, u32)>, object: &ObjectDesc) {
    if let ShapeDesc::Triangle {
        vertices,
        normals,
        uvs,
    } = &object.shape
    {
        builder.push(vertices, normals.as_ref(), uvs.as_ref());
        places.push((object.location.line, object.location.column));
    }
}
