//! The one place a [`SceneDescription`] becomes a [`Scene`]: shapes are validated
//! and put in the BVH, surfaces and textures become materials (image files are
//! loaded here, once each), lights and camera are set up. Every error names the
//! place in the scene file that caused it.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use super::animation::{AnimatedTransform, FrameTime};
use super::description::{
    AtmosphereEffect, CameraDesc, CsgOperation, InputKind, LightKind, ObjectDesc, SceneDescription,
    ShapeDesc, SurfaceId, SurfaceKey, TextureDesc, MIN_TRIANGLE_RUN,
};
use super::rayshade_boxes::{holds_unbounded, rayshade_box, RayshadeBox};
use super::rayshade_sizes::{small_shape, small_triangles};
use super::work;
use super::{Material, Scene};
use crate::accel::Accelerator;
use crate::error::{Error, Result, SourceLocation, Warning};
use crate::geometry::mesh::{self, MeshBuilder, MeshFileError};
use crate::geometry::{
    place, place_untextured, wrap, Csg, Gate, GatedShape, GeometryError, GridMember, Group,
    Heightfield, Mesh, MeshData, MovingShape, PlacedGate, Shape, Transform, MOTION_SEGMENTS,
};
use crate::lang::MAX_INSTANCED_PRIMITIVES;
use crate::light::Light;
use crate::math::{Aabb, Color, Vec3};
use crate::render::{rayshade_stratum_offset, Camera};
use crate::scene::description::LightDesc;
use crate::shading::{rayshade_default_surface, Surface};
use crate::texture::{AnimatedTextureSpace, TextureLoader};

/// Largest image side: 65536² pixels keep every pixel index in a `u32`.
pub const MAX_RESOLUTION: u32 = 65_536;
/// Largest N of `samples N`: N² = 16.7M samples per pixel still counts in a `u32`.
pub const MAX_SAMPLES_PER_AXIS: u32 = 4096;

/// Builds the render-ready scene of the first frame to render (the only one
/// of a still). Warnings (dropped degenerate shapes, ...) are returned beside
/// it for the caller to print.
pub fn build(desc: &SceneDescription) -> Result<(Scene, Vec<Warning>)> {
    build_frame(desc, desc.animation.first())
}

/// Builds the scene as it is during `frame`: animated transforms are taken at
/// the frame's start, or, for those that move while the shutter is open,
/// sampled over the shutter interval into a [`MovingShape`].
pub fn build_frame(desc: &SceneDescription, frame: FrameTime) -> Result<(Scene, Vec<Warning>)> {
    let mut warnings = Vec::new();
    let settings = desc.render.clone();
    let first_location = || {
        desc.objects
            .first()
            .map(|o| o.location.clone())
            .unwrap_or_else(|| SourceLocation::new("<scene>", 1, 1))
    };
    if settings.width == 0 || settings.height == 0 {
        return Err(Error::Usage(format!(
            "image size {}x{} must be at least 1x1",
            settings.width, settings.height
        )));
    }
    if settings.samples == 0 {
        return Err(Error::Usage("samples must be at least 1".into()));
    }
    if settings.width > MAX_RESOLUTION || settings.height > MAX_RESOLUTION {
        return Err(Error::Usage(format!(
            "image size {}x{} exceeds the limit of {MAX_RESOLUTION} pixels a side",
            settings.width, settings.height
        )));
    }
    if settings.samples > MAX_SAMPLES_PER_AXIS {
        return Err(Error::Usage(format!(
            "samples {} exceeds the limit of {MAX_SAMPLES_PER_AXIS} ({} samples per pixel)",
            settings.samples,
            MAX_SAMPLES_PER_AXIS * MAX_SAMPLES_PER_AXIS
        )));
    }
    if !(frame.open.is_finite() && frame.shutter >= 0.0 && frame.shutter.is_finite()) {
        return Err(Error::Usage(format!(
            "frame {} opens at time {} for {}: not a valid time",
            frame.number, frame.open, frame.shutter
        )));
    }
    // At 6 to 8 samples a side Rayshade's sample numbering puts every ray's
    // time one interval of the shutter's N² late (camera.rs): its shutter, and
    // the span motion is tabled over, start that much later.
    let n = settings.samples;
    let frame = FrameTime {
        open: frame.open
            + frame.shutter * rayshade_stratum_offset(n) as f32 / (n as f32 * n as f32),
        ..frame
    };
    let origin = world_origin(desc);
    let view = CameraDesc {
        eye: desc.camera.eye - origin,
        look: desc.camera.look - origin,
        ..desc.camera.clone()
    };
    let camera = Camera::new(&view, settings.width, settings.height)
        .map_err(|m| Error::scene(&first_location(), format!("invalid view: {m}")))?
        .with_shutter(frame.open, frame.shutter);

    let lights = build_lights(desc, origin)?;

    let mut builder = ObjectBuilder {
        desc,
        loader: TextureLoader::with_filter(desc.image.texture_filter),
        materials: Vec::new(),
        material_ids: HashMap::new(),
        untextured: vec![None; desc.surfaces.len() + 1],
        untextured_by_key: HashMap::new(),
        groups: HashMap::new(),
        textured: HashMap::new(),
        holds_unbounded: HashMap::new(),
        warnings: &mut warnings,
        frame,
        small_left_out: 0,
        small_last: None,
        primitives: 0,
    };
    // Everything is placed relative to `origin`; textures are carried back to
    // the description's own coordinates through `frame`.
    let to_origin = Transform::translate(-origin);
    let world = Context {
        surface: None,
        textures: Vec::new(),
        transform: to_origin,
        frame: to_origin,
        in_motion: false,
    };
    let mut parts = Vec::with_capacity(desc.objects.len());
    let mut members = Vec::new();
    let mut rest = &desc.objects[..];
    while !rest.is_empty() {
        let first = parts.len();
        let taken = builder.add_triangle_run(rest, &world, &mut parts)?;
        let taken = if taken == 0 {
            builder.add_object(&rest[0], &world, &mut parts)?;
            1
        } else {
            taken
        };
        members.push(Member::of(&rest[..taken], first..parts.len()));
        rest = &rest[taken..];
    }
    // Rayshade's world is a list like any other.
    gate_unbounded_parts(
        &mut parts,
        &members,
        None,
        &world.transform,
        &mut builder.holds_unbounded,
    );
    builder.finish_small_left_out();
    let materials = builder.materials;
    check_work(&parts, &members, &mut warnings)?;
    warn_of_empty_colormaps(desc, &mut warnings);
    if parts.is_empty() {
        return Err(Error::scene(
            &first_location(),
            "the scene has no objects to render",
        ));
    }
    let shape_material: Vec<u32> = parts.iter().map(|p| p.material).collect();
    // With `shadowtransp` turned off, transparent shapes cast opaque shadows.
    let has_transparency = desc.image.shadow_transparency && parts.iter().any(|p| !p.opaque);
    let shapes: Vec<Shape> = parts.into_iter().map(|p| p.shape).collect();
    let geometry = Accelerator::new(shapes);
    let bounds = geometry.bounds();
    let extent = bounds.min.abs().max(bounds.max.abs()).max_component();
    let offset_scale = crate::math::offset_scale(extent, view.eye.abs().max_component());
    let scene = Scene {
        camera,
        settings,
        ambient: desc.ambient,
        lights,
        geometry,
        materials,
        shape_material,
        has_transparency,
        atmosphere: crate::shading::Atmosphere::new(&desc.atmosphere),
        origin,
        offset_scale,
    };
    Ok((scene, warnings))
}

/// Refuses a scene where a ray that meets one of the world's members is
/// expected to test more than [`work::MAX_TESTS_PER_RAY`] primitives
/// (instances over each other: see [`work`]), at that member; warns above
/// [`work::WARN_TESTS_PER_RAY`].
fn check_work(parts: &[Part], members: &[Member], warnings: &mut Vec<Warning>) -> Result<()> {
    let mut estimate = work::WorkEstimate::default();
    let mut costliest: Option<(f64, &Member)> = None;
    for member in members {
        let parts = &parts[member.parts.clone()];
        // A member of primitives alone costs at most its parts, which it
        // holds in memory: only instances (and what holds them) multiply.
        if !parts.iter().any(|part| work::holds_instances(&part.shape)) {
            continue;
        }
        // A member's parts (a list's, placed in the world) are weighed as
        // a group's are: each by its share of the member's box.
        let boxes: Vec<Option<Aabb>> = parts.iter().map(|part| part.shape.bounds()).collect();
        let bounds = boxes
            .iter()
            .copied()
            .reduce(|a, b| a.zip(b).map(|(a, b)| a.union(b)))
            .flatten();
        let tests = parts
            .iter()
            .zip(&boxes)
            .map(|(part, &part_box)| {
                work::met_inside(part_box, bounds) * estimate.tests(&part.shape)
            })
            .sum::<f64>();
        if costliest.is_none_or(|(most, _)| tests > most) {
            costliest = Some((tests, member));
        }
    }
    let Some((tests, member)) = costliest else {
        return Ok(());
    };
    let Some(location) = member.objects.first().map(|o| o.location.clone()) else {
        return Ok(());
    };
    let what = format!(
        "a ray that meets this object is expected to test some 2^{:.0} primitives \
         (copies placed over each other through instances of named objects, each met by every ray)",
        tests.log2()
    );
    if tests > work::MAX_TESTS_PER_RAY {
        return Err(Error::scene(
            &location,
            format!(
                "{what}: more than 2^{:.0}, a render of it would never end",
                work::MAX_TESTS_PER_RAY.log2()
            ),
        ));
    }
    if tests > work::WARN_TESTS_PER_RAY {
        warnings.push(Warning {
            location,
            message: format!("{what}: the render will be very slow"),
        });
    }
    Ok(())
}

/// An empty colour map file gives black for every value, as Rayshade's
/// `ColormapRead` leaves its zeroed table; said, since it is surely not what
/// was meant (a line that is blank or short is an error, as in Rayshade).
fn warn_of_empty_colormaps(desc: &SceneDescription, warnings: &mut Vec<Warning>) {
    for file in desc.input_files() {
        let empty = std::fs::metadata(&file.path).is_ok_and(|m| m.is_file() && m.len() == 0);
        if file.kind == InputKind::ColorMap && empty {
            warnings.push(Warning {
                location: file.location,
                message: format!(
                    "the colour map {} is empty: every colour it gives is black, as in Rayshade",
                    file.path.display()
                ),
            });
        }
    }
}

/// A shape ready for a BVH, with its material and whether it blocks shadow
/// rays outright (for aggregates: whether every part does).
struct Part {
    shape: Shape,
    material: u32,
    opaque: bool,
}

/// What an object inherits from the objects that contain it.
#[derive(Clone)]
struct Context<'a> {
    /// The innermost surface named on the way down.
    surface: Option<SurfaceId>,
    /// Textures of the enclosing objects, innermost first.
    textures: Vec<PlacedTexture<'a>>,
    /// Object to the space its shapes are placed in (the world, or a shared
    /// group's own space).
    transform: Transform,
    /// Object to world, always: where textures are evaluated from.
    frame: Transform,
    /// Inside an object that moves during the shutter (`frame` is then taken
    /// at the opening): textures placed here follow the motion.
    in_motion: bool,
}

/// A texture and the space Rayshade evaluates it in (`texture::space`): the
/// space its object is placed in, moved by the texture's own transforms.
#[derive(Clone)]
struct PlacedTexture<'a> {
    desc: &'a TextureDesc,
    /// The enclosing objects' transforms (model space to world).
    model_to_world: Transform,
    /// The transforms written after the texture (when animated, their value
    /// when the frame's shutter opens).
    transform: Transform,
    /// Animated transforms written after the texture, in the order Rayshade
    /// composes them ([`rayshade_texture_chain`]).
    motion: Option<Arc<AnimatedTransform>>,
    /// Placed inside a moving object, where it is at the opening.
    follows_motion: bool,
    /// Constant transforms after the texture that turn, as Rayshade composes
    /// them in double precision.
    turn: Option<&'a crate::math::RayshadeTrans>,
    /// The textured object's own transforms, when they turn, in Rayshade's
    /// double precision: primitive space to model space, for the parts
    /// placed directly under them (none for parts with transforms of their
    /// own in between).
    own_turn: Option<&'a crate::math::RayshadeTrans>,
}

impl PlacedTexture<'_> {
    /// Identity and placement, as bits, for sharing materials.
    fn key(&self) -> (*const TextureDesc, [u32; 24], bool, bool) {
        let mut bits = [0u32; 24];
        bits[..12].copy_from_slice(&transform_bits(&self.model_to_world));
        bits[12..].copy_from_slice(&transform_bits(&self.transform));
        let own_turn = self.own_turn.is_some();
        (
            self.desc as *const TextureDesc,
            bits,
            self.follows_motion,
            own_turn,
        )
    }
}

/// Materials are shared by every part with the same surface and textures
/// placed alike.
type MaterialKey = (
    Option<SurfaceId>,
    Vec<(*const TextureDesc, [u32; 24], bool, bool)>,
);

/// Instances of one named object in one material context share one group
/// (and, if the body has textures, in one placement).
type GroupKey = (*const ObjectDesc, MaterialKey, Option<[u32; 12]>);

/// The triangles of a run (all `ShapeDesc::Triangle` of one kind) as an
/// indexed mesh, as the parser makes a [`ShapeDesc::TriangleList`].
fn triangle_run_mesh(run: &[ObjectDesc]) -> MeshData {
    let with = |object: &ObjectDesc| match &object.shape {
        ShapeDesc::Triangle { normals, uvs, .. } => (normals.is_some(), uvs.is_some()),
        _ => unreachable!("a run holds triangles only"),
    };
    let (with_normals, with_uvs) = run.first().map(with).unwrap_or((false, false));
    let mut builder = MeshBuilder::new(with_normals, with_uvs);
    builder.reserve(run.len());
    for object in run {
        if let ShapeDesc::Triangle {
            vertices,
            normals,
            uvs,
        } = &object.shape
        {
            builder.push(vertices, normals.as_ref(), uvs.as_ref());
        }
    }
    builder.finish()
}

/// More primitives than this in one instanced body are shared as a group with
/// its own BVH; fewer are copied into the enclosing BVH, which traces faster.
const SHARE_INSTANCES_ABOVE: usize = 8;

/// Bodies of up to this many primitives are copied too when the instance is
/// placed by a translation and a uniform scale, which every bounded primitive
/// takes into its own parameters (see [`place`]): the copy needs no transform
/// at all, where a shared group would carry every ray query (and every CSG
/// operand query inside it) through one.
const COPY_SCALED_INSTANCES_UP_TO: usize = 64;

struct ObjectBuilder<'a, 'w> {
    desc: &'a SceneDescription,
    loader: TextureLoader,
    materials: Vec<Material>,
    material_ids: HashMap<MaterialKey, u32>,
    /// The material of each surface (by id; the last slot for none, Rayshade's
    /// default) where no texture applies, once made.
    untextured: Vec<Option<u32>>,
    /// Those materials by their surface's fields: equal surfaces written
    /// apart (a program's `surface s17 ...` per object) share one.
    untextured_by_key: HashMap<SurfaceKey, u32>,
    /// Each shared body's group, whether it is opaque, and the primitives it
    /// stands for (see `primitives`).
    groups: HashMap<GroupKey, (Arc<Group>, bool, u64)>,
    /// Whether a named object has textures anywhere inside (memoised: bodies
    /// may instance each other deeply).
    textured: HashMap<*const ObjectDesc, bool>,
    /// [`holds_unbounded`] of the objects asked about, by address.
    holds_unbounded: HashMap<*const ObjectDesc, bool>,
    warnings: &'w mut Vec<Warning>,
    /// The frame being built: when animated transforms are taken.
    frame: FrameTime,
    /// How many primitives were left out for Rayshade's size limit
    /// ([`super::rayshade_sizes`]); the first few are warned about one by one.
    small_left_out: usize,
    /// Where the last one not warned about was.
    small_last: Option<SourceLocation>,
    /// The primitives placed so far, a mesh's triangles one by one and a
    /// shared group's each time it is placed: at most
    /// [`MAX_INSTANCED_PRIMITIVES`]. The parser's own count takes a mesh
    /// file (not read yet) as one primitive.
    primitives: u64,
}

/// How many primitives left out for their size are warned about one by one
/// (a program's fine mesh can lose thousands); the rest are counted.
const SMALL_WARNINGS: usize = 5;

impl<'a> ObjectBuilder<'a, '_> {
    /// Adds the parts of `object` (placed and dressed by `parent`) to `out`.
    fn add_object(
        &mut self,
        object: &'a ObjectDesc,
        parent: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<()> {
        // Rayshade applies an object's textures in the space the object is
        // placed in: its parent's frame, before the parent's own transforms.
        let mut textures = Vec::with_capacity(object.textures.len() + parent.textures.len());
        for (i, desc) in object.textures.iter().enumerate() {
            let motion = match object.texture_motions.get(i) {
                Some(Some(motion)) => Some(Arc::new(rayshade_texture_chain(motion))),
                _ => None,
            };
            let transform = match &motion {
                Some(motion) => self.transform_at(&desc.location, motion, self.frame.open)?,
                None => object
                    .texture_transforms
                    .get(i)
                    .copied()
                    .unwrap_or(Transform::IDENTITY),
            };
            textures.push(PlacedTexture {
                desc,
                model_to_world: parent.frame,
                transform,
                turn: match motion {
                    Some(_) => None,
                    None => object.texture_turn(i),
                },
                own_turn: object.own_turn().filter(|_| object.motion.is_none()),
                motion,
                follows_motion: parent.in_motion,
            });
        }
        // An enclosing object's own turn reaches a primitive's hit only
        // when nothing in between moves it.
        let moved = !object.transform.is_identity() || object.motion.is_some();
        textures.extend(parent.textures.iter().map(|t| PlacedTexture {
            own_turn: t.own_turn.filter(|_| !moved),
            ..t.clone()
        }));
        let surface = object.surface.or(parent.surface);
        let shutter_open = self.frame.shutter > 0.0;
        let own = match &object.motion {
            None => object.transform,
            Some(motion) if shutter_open && motion.varies_within_frame() => {
                // Built whole in its own space, then moved as one. Textures
                // inside are placed where the object is when the shutter
                // opens; the renderer carries each hit back there
                // (`MovingShape::rest_placement`), so they follow the motion.
                // The object's own textures stay where it is placed.
                let at_open = self.transform_at(&object.location, motion, self.frame.open)?;
                let local = Context {
                    surface,
                    textures,
                    transform: Transform::IDENTITY,
                    frame: at_open.then(&parent.frame),
                    in_motion: true,
                };
                let chain = motion.then(&AnimatedTransform::fixed(parent.transform));
                return self.add_moving(object, &chain, &local, out);
            }
            Some(motion) => self.transform_at(&object.location, motion, self.frame.open)?,
        };
        let context = Context {
            surface,
            textures,
            transform: own.then(&parent.transform),
            frame: own.then(&parent.frame),
            in_motion: parent.in_motion,
        };
        self.add_placed(object, &context, out)
    }

    /// An animated transform's value at `time` of the frame being built.
    fn transform_at(
        &self,
        location: &SourceLocation,
        motion: &AnimatedTransform,
        time: f32,
    ) -> Result<Transform> {
        motion
            .at(time as f64, self.frame.number as f64)
            .map_err(|e| Error::scene(location, format!("{e} at time {time}")))
    }

    /// An animated transform's values at the [`MOTION_SEGMENTS`]` + 1` keys
    /// evenly spaced over the frame's shutter.
    fn shutter_keys(
        &self,
        location: &SourceLocation,
        motion: &AnimatedTransform,
    ) -> Result<Vec<Transform>> {
        let (open, shutter) = (self.frame.open, self.frame.shutter);
        (0..=MOTION_SEGMENTS)
            .map(|i| {
                let time = open + shutter * (i as f32 / MOTION_SEGMENTS as f32);
                self.transform_at(location, motion, time)
            })
            .collect()
    }

    /// An object that moves while the shutter is open: its parts, placed in its
    /// own space by `local`, become one shape (a group if several) seen
    /// through `chain` (object to world) sampled over the shutter.
    fn add_moving(
        &mut self,
        object: &'a ObjectDesc,
        chain: &AnimatedTransform,
        local: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<()> {
        let (open, shutter) = (self.frame.open, self.frame.shutter);
        let keys = self.shutter_keys(&object.location, chain)?;
        let mut parts = Vec::new();
        self.add_placed(object, local, &mut parts)?;
        let part = match parts.len() {
            0 => return Ok(()),
            1 => parts.pop().expect("one part"),
            _ => {
                let opaque = parts.iter().all(|p| p.opaque);
                let (shapes, materials) = parts.into_iter().map(|p| (p.shape, p.material)).unzip();
                Part {
                    shape: Shape::Group(Arc::new(Group::new(shapes, materials))),
                    material: self.material(local)?,
                    opaque,
                }
            }
        };
        let shape = if keys.iter().all(|k| *k == keys[0]) {
            // Animated, but still during this frame's shutter.
            wrap(part.shape, &keys[0]).map_err(|e| Error::scene(&object.location, e.to_string()))?
        } else {
            let moving = MovingShape::new(part.shape, open, shutter, keys).ok_or_else(|| {
                Error::scene(&object.location, "the animated transform is singular")
            })?;
            Shape::Moving(Arc::new(moving))
        };
        out.push(Part { shape, ..part });
        Ok(())
    }

    /// The parts of `object`, already placed by `context` (its own transform
    /// included), added to `out`.
    fn add_placed(
        &mut self,
        object: &'a ObjectDesc,
        context: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<()> {
        match &object.shape {
            ShapeDesc::List { children, grid } => {
                if children.is_empty() {
                    self.warn(object, "empty aggregate; ignored");
                }
                let mut instances_seen = Vec::new();
                let mut members = Vec::new();
                let mut rest = &children[..];
                while let Some(child) = rest.first() {
                    let first = out.len();
                    let taken = self.add_triangle_run(rest, context, out)?;
                    if taken > 0 {
                        members.push(Member::of(&rest[..taken], first..out.len()));
                        rest = &rest[taken..];
                        continue;
                    }
                    rest = &rest[1..];
                    if let Some(key) = plain_instance_key(child) {
                        if instances_seen.contains(&key) {
                            // Coincident copies render as one; kept, a graph
                            // of lists that each hold two copies of the last
                            // would cost every ray 2^depth intersections.
                            self.warn(
                                child,
                                "an identical copy of an instance in the same list; ignored",
                            );
                            continue;
                        }
                        instances_seen.push(key);
                    }
                    self.add_object(child, context, out)?;
                    members.push(Member::of(std::slice::from_ref(child), first..out.len()));
                }
                gate_unbounded_parts(
                    out,
                    &members,
                    *grid,
                    &context.transform,
                    &mut self.holds_unbounded,
                );
                Ok(())
            }
            ShapeDesc::Instance { object: body, .. } => {
                self.add_instance(object, body, context, out)
            }
            ShapeDesc::Csg {
                operation,
                children,
            } => self.add_csg(object, *operation, children, context, out),
            ShapeDesc::Mesh { path } => self.add_mesh(object, path, context, out),
            ShapeDesc::TriangleList(list) if context.transform.is_identity() => {
                // Built from the description's positions, not a copy of them.
                let mesh = &list.mesh;
                let mut triangles = mesh.triangles.clone();
                let kept = self.leave_out_small_triangles(
                    &mesh.positions,
                    &mesh.normals,
                    &mut triangles,
                    |k| list.location(k),
                );
                let built = Mesh::with_positions(
                    &mesh.positions,
                    mesh.normals.clone(),
                    mesh.uvs.clone(),
                    triangles,
                );
                let location = |k: usize| list.location(kept.as_ref().map_or(k, |m| m[k]));
                self.add_built_mesh(built, location, context, out)
            }
            ShapeDesc::TriangleList(list) => {
                self.add_indexed_triangles(list.mesh.clone(), |k| list.location(k), context, out)
            }
            ShapeDesc::Heightfield { path } => {
                // Read here rather than in `Shape::from_desc`, so that the error
                // says what is wrong with the file, at the object's location.
                let field = Heightfield::load(path)
                    .map_err(|message| Error::scene(&object.location, message))?;
                let shape = wrap(Shape::Heightfield(Arc::new(field)), &context.transform)
                    .map_err(|e| Error::scene(&object.location, e.to_string()))?;
                self.push_part(shape, &object.location, context, out)
            }
            primitive => {
                let placed = if context.textures.is_empty() {
                    place_untextured(primitive, &context.transform)
                } else {
                    place(primitive, &context.transform)
                };
                let shape = match placed {
                    Ok(shape) => shape,
                    // Rayshade too drops a sphere, cylinder, cone, disc or
                    // torus of zero or negative radius with a warning
                    // ("Degenerate sphere"), and renders the rest.
                    Err(
                        e @ (GeometryError::Degenerate(_)
                        | GeometryError::ZeroRadius
                        | GeometryError::NegativeRadius),
                    ) => {
                        self.warn(object, &format!("{e}; object ignored"));
                        return Ok(());
                    }
                    // Numbers within f32 whose square or bounds are not (a
                    // sphere of radius 2e19): Rayshade, in double, draws
                    // nothing of such spheres either (the quadratic's terms
                    // cancel, or the hits lie past its FAR_AWAY, 1e14); a
                    // box or triangle that large it draws (docs/CONFORMANCE.md).
                    Err(GeometryError::NonFinite) => {
                        self.warn(object, "too large to compute with in f32; object ignored");
                        return Ok(());
                    }
                    Err(e) => return Err(Error::scene(&object.location, e.to_string())),
                };
                // Checked after the shape's own tests, which name what is
                // wrong with a shape that has no size at all.
                if let Some(why) = small_shape(primitive) {
                    self.leave_out_small(&object.location, why);
                    return Ok(());
                }
                self.push_part(shape, &object.location, context, out)
            }
        }
    }

    /// A mesh file's parts, each one mesh shape. A surface named in the scene
    /// (on the statement or an enclosing object) is used for all of them;
    /// otherwise each part's own (its OBJ material, a PLY file's mean vertex
    /// colour), else Rayshade's default.
    fn add_mesh(
        &mut self,
        object: &'a ObjectDesc,
        path: &Path,
        context: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<()> {
        let (parts, warnings) = mesh::load(path).map_err(|e| match e {
            MeshFileError::Unreadable(message) => Error::scene(
                &object.location,
                format!("cannot read the mesh {}: {message}", path.display()),
            ),
            MeshFileError::Malformed { place, message } => Error::Input {
                path: place,
                message,
            },
        })?;
        let shown: std::sync::Arc<str> = path.display().to_string().into();
        for warning in warnings {
            self.warnings.push(Warning {
                location: SourceLocation::new(shown.clone(), warning.line as u32, 1),
                message: warning.message,
            });
        }
        let mut dropped = 0;
        let mut any = false;
        let mut earlier_triangles = std::collections::HashSet::new();
        let count = parts.len();
        for (number, part) in parts.into_iter().enumerate() {
            let mut data = part.mesh;
            data.transform(&context.transform)
                .map_err(|e| Error::scene(&object.location, e.to_string()))?;
            // A file of one part (any PLY file) makes no set, which for a
            // million triangles took some 77 MB beside the build; the last
            // part's triangles are looked up, not recorded, and the set is
            // freed before its mesh is built.
            let last = number + 1 == count;
            let copies_earlier_parts =
                count > 1 && !keep_new_triangles(&mut data, &mut earlier_triangles, !last);
            if last {
                earlier_triangles = std::collections::HashSet::new();
            }
            let (mesh, degenerate) = Mesh::new(data).map_err(|(k, e)| {
                Error::scene(
                    &object.location,
                    format!("{}: triangle {}: {e}", path.display(), k + 1),
                )
            })?;
            dropped += degenerate.len();
            let Some(mesh) = mesh else {
                continue;
            };
            any = true;
            let material = match part.surface {
                Some(surface) if context.surface.is_none() => {
                    self.new_material(surface, context)?
                }
                _ => self.material(context)?,
            };
            if copies_earlier_parts {
                continue;
            }
            self.count_primitives(mesh.triangle_count() as u64, &object.location)?;
            let opaque = self.materials[material as usize].is_opaque();
            out.push(Part {
                shape: Shape::Mesh(Arc::new(mesh)),
                material,
                opaque,
            });
        }
        if dropped > 0 {
            self.warn(
                object,
                &format!(
                    "{dropped} degenerate triangles of {} ignored",
                    path.display()
                ),
            );
        }
        if !any {
            self.warn(
                object,
                &format!("{} has no triangles; ignored", path.display()),
            );
        }
        Ok(())
    }

    /// If `objects` starts with a run of [`MIN_TRIANGLE_RUN`] or more plain
    /// triangles (no transform, texture or motion of their own) of one
    /// surface and one kind (flat, Phong, `triangleuv`), adds them as one
    /// indexed mesh and returns how many it took; else adds nothing and
    /// returns 0. Each triangle is intersected and shaded as the lone
    /// triangle it replaces, and one that is degenerate is dropped with the
    /// same warning.
    fn add_triangle_run(
        &mut self,
        objects: &'a [ObjectDesc],
        context: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<usize> {
        let kind = |object: &ObjectDesc| match &object.shape {
            ShapeDesc::Triangle { normals, uvs, .. }
                if object.textures.is_empty()
                    && object.motion.is_none()
                    && object.transform.is_identity() =>
            {
                Some((object.surface, normals.is_some(), uvs.is_some()))
            }
            _ => None,
        };
        let Some(first) = objects.first().and_then(kind) else {
            return Ok(0);
        };
        let length = objects
            .iter()
            .position(|o| kind(o) != Some(first))
            .unwrap_or(objects.len());
        if length < MIN_TRIANGLE_RUN
            || (!context.transform.is_identity() && context.transform.inverse().is_none())
        {
            return Ok(0);
        }
        let run = &objects[..length];
        let local = Context {
            surface: first.0.or(context.surface),
            ..context.clone()
        };
        self.add_indexed_triangles(
            triangle_run_mesh(run),
            |k| run[k].location.clone(),
            &local,
            out,
        )?;
        Ok(length)
    }

    /// Triangles as one mesh placed by `context`; `location(k)` is where
    /// triangle `k` was written, for errors and warnings about it.
    fn add_indexed_triangles(
        &mut self,
        mut data: MeshData,
        location: impl Fn(usize) -> SourceLocation,
        context: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<()> {
        let mut triangles = std::mem::take(&mut data.triangles);
        let kept = self.leave_out_small_triangles(
            &data.positions,
            &data.normals,
            &mut triangles,
            &location,
        );
        data.triangles = triangles;
        let location = |k: usize| location(kept.as_ref().map_or(k, |m| m[k]));
        data.transform(&context.transform)
            .map_err(|e| Error::scene(&location(0), e.to_string()))?;
        self.add_built_mesh(Mesh::new(data), location, context, out)
    }

    /// Leaves out of `triangles` those below Rayshade's size limit as written
    /// ([`super::rayshade_sizes`]), warning at their places; if any went, the
    /// number in the original list of each triangle kept.
    fn leave_out_small_triangles(
        &mut self,
        positions: &[[f32; 3]],
        normals: &[[f32; 3]],
        triangles: &mut Vec<[u32; 3]>,
        location: impl Fn(usize) -> SourceLocation,
    ) -> Option<Vec<usize>> {
        let small = small_triangles(positions, normals, triangles);
        if small.is_empty() {
            return None;
        }
        for &(k, why) in &small {
            self.leave_out_small(&location(k), why);
        }
        let mut lost = small.iter().map(|&(k, _)| k).peekable();
        let kept: Vec<usize> = (0..triangles.len())
            .filter(|&k| {
                let gone = lost.peek() == Some(&k);
                if gone {
                    lost.next();
                }
                !gone
            })
            .collect();
        *triangles = kept.iter().map(|&k| triangles[k]).collect();
        Some(kept)
    }

    /// Warns that a primitive at `location` is left out for its size (the
    /// first [`SMALL_WARNINGS`] of them; the rest are counted).
    fn leave_out_small(&mut self, location: &SourceLocation, why: &str) {
        self.small_left_out += 1;
        if self.small_left_out <= SMALL_WARNINGS {
            self.warnings.push(Warning {
                location: location.clone(),
                message: format!("{why}; object ignored"),
            });
        } else {
            self.small_last = Some(location.clone());
        }
    }

    /// The count of primitives left out for their size beyond those warned about.
    fn finish_small_left_out(&mut self) {
        if self.small_left_out > SMALL_WARNINGS {
            if let Some(location) = self.small_last.take() {
                self.warnings.push(Warning {
                    location,
                    message: format!(
                        "and {} more primitives smaller than Rayshade 4.0 draws ignored",
                        self.small_left_out - SMALL_WARNINGS
                    ),
                });
            }
        }
    }

    /// A mesh as [`Mesh::new`] built it (or why not), its dropped triangles
    /// warned about at their places.
    #[allow(clippy::type_complexity)]
    fn add_built_mesh(
        &mut self,
        built: Result<(Option<Mesh>, Vec<(usize, GeometryError)>), (usize, GeometryError)>,
        location: impl Fn(usize) -> SourceLocation,
        context: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<()> {
        let (mesh, dropped) = built.map_err(|(k, e)| Error::scene(&location(k), e.to_string()))?;
        for (k, e) in dropped {
            self.warnings.push(Warning {
                location: location(k),
                message: format!("{e}; object ignored"),
            });
        }
        if let Some(mesh) = mesh {
            self.push_part(Shape::Mesh(Arc::new(mesh)), &location(0), context, out)?;
        }
        Ok(())
    }

    /// A placed primitive (written at `location`) joins `out` with the
    /// context's material.
    fn push_part(
        &mut self,
        shape: Shape,
        location: &SourceLocation,
        context: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<()> {
        let primitives = match &shape {
            Shape::Mesh(mesh) => mesh.triangle_count() as u64,
            _ => 1,
        };
        self.count_primitives(primitives, location)?;
        let material = self.material(context)?;
        let opaque = self.materials[material as usize].is_opaque();
        out.push(Part {
            shape,
            material,
            opaque,
        });
        Ok(())
    }

    /// Counts `primitives` more placed (see `ObjectBuilder::primitives`); past
    /// [`MAX_INSTANCED_PRIMITIVES`], refused at `location`, the object that
    /// went past it.
    fn count_primitives(&mut self, primitives: u64, location: &SourceLocation) -> Result<()> {
        self.primitives = self.primitives.saturating_add(primitives);
        if self.primitives > MAX_INSTANCED_PRIMITIVES {
            return Err(Error::scene(
                location,
                "with this object the scene stands for more than 2^40 primitives \
                 (a mesh's triangles counted one by one) through instances of named \
                 objects: a render of it would never end",
            ));
        }
        Ok(())
    }

    /// An instance: small bodies are copied with the instance's transform baked
    /// in (larger ones too where that transform is a translation and a uniform
    /// scale); larger ones become one shared group per material context, placed by
    /// the instance's transform.
    fn add_instance(
        &mut self,
        instance: &'a ObjectDesc,
        body: &'a Arc<ObjectDesc>,
        context: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<()> {
        let copy_up_to = if context.transform.uniform_scale().is_some() {
            COPY_SCALED_INSTANCES_UP_TO
        } else {
            SHARE_INSTANCES_ABOVE
        };
        if count_primitives_up_to(body, copy_up_to + 1) <= copy_up_to {
            return self.add_object(body, context, out);
        }
        // Textures inside the body are placed by the instance's frame, so a
        // textured body is shared only by instances placed alike.
        let frame = self
            .has_textures(body)
            .then(|| transform_bits(&context.frame));
        let key: GroupKey = (Arc::as_ptr(body), self.material_key(context), frame);
        let (group, opaque) = match self.groups.get(&key) {
            Some((group, opaque, primitives)) => {
                let (group, opaque, primitives) = (group.clone(), *opaque, *primitives);
                self.count_primitives(primitives, &instance.location)?;
                (group, opaque)
            }
            None => {
                let before = self.primitives;
                let local = Context {
                    transform: Transform::IDENTITY,
                    ..context.clone()
                };
                let mut parts = Vec::new();
                self.add_object(body, &local, &mut parts)?;
                if parts.is_empty() {
                    return Ok(());
                }
                let opaque = parts.iter().all(|p| p.opaque);
                let (shapes, materials) = parts.into_iter().map(|p| (p.shape, p.material)).unzip();
                let group = Arc::new(Group::new(shapes, materials));
                let primitives = self.primitives - before;
                self.groups.insert(key, (group.clone(), opaque, primitives));
                (group, opaque)
            }
        };
        let shape = wrap(Shape::Group(group), &context.transform)
            .map_err(|e| Error::scene(&instance.location, e.to_string()))?;
        let material = self.material(context)?;
        out.push(Part {
            shape,
            material,
            opaque,
        });
        Ok(())
    }

    /// CSG: each child becomes one operand (a group if it has several parts),
    /// combined from the left; every part is placed in world space.
    fn add_csg(
        &mut self,
        object: &'a ObjectDesc,
        operation: CsgOperation,
        children: &'a [ObjectDesc],
        context: &Context<'a>,
        out: &mut Vec<Part>,
    ) -> Result<()> {
        let mut operands = Vec::with_capacity(children.len());
        for child in children {
            let mut parts = Vec::new();
            self.add_object(child, context, &mut parts)?;
            if parts.is_empty() {
                continue;
            }
            operands.push(self.operand(parts));
        }
        let mut operands = operands.into_iter();
        let Some(mut combined) = operands.next() else {
            self.warn(object, "CSG object with nothing in it; ignored");
            return Ok(());
        };
        for right in operands {
            combined = Part {
                opaque: combined.opaque && right.opaque,
                shape: Shape::Csg(Arc::new(Csg::new(
                    operation,
                    (combined.shape, combined.material),
                    (right.shape, right.material),
                ))),
                material: combined.material,
            };
        }
        combined.material = self.material(context)?;
        out.push(combined);
        Ok(())
    }

    fn operand(&self, mut parts: Vec<Part>) -> Part {
        if parts.len() == 1 {
            return parts.pop().expect("one part");
        }
        let opaque = parts.iter().all(|p| p.opaque);
        let material = parts[0].material;
        let (shapes, materials) = parts.into_iter().map(|p| (p.shape, p.material)).unzip();
        Part {
            shape: Shape::Group(Arc::new(Group::new(shapes, materials))),
            material,
            opaque,
        }
    }

    fn material_key(&self, context: &Context<'a>) -> MaterialKey {
        (
            context.surface,
            context.textures.iter().map(PlacedTexture::key).collect(),
        )
    }

    /// True if `object` or anything inside it (through instances) has a texture.
    fn has_textures(&mut self, object: &ObjectDesc) -> bool {
        let key = object as *const ObjectDesc;
        if let Some(&known) = self.textured.get(&key) {
            return known;
        }
        let found = !object.textures.is_empty()
            || match &object.shape {
                ShapeDesc::List { children, .. } | ShapeDesc::Csg { children, .. } => {
                    children.iter().any(|c| self.has_textures(c))
                }
                ShapeDesc::Instance { object: body, .. } => self.has_textures(body),
                _ => false,
            };
        self.textured.insert(key, found);
        found
    }

    fn material(&mut self, context: &Context<'a>) -> Result<u32> {
        if context.textures.is_empty() {
            return self.untextured_material(context);
        }
        let key = self.material_key(context);
        if let Some(&id) = self.material_ids.get(&key) {
            return Ok(id);
        }
        let id = self.new_material(surface_for(self.desc, context.surface), context)?;
        self.material_ids.insert(key, id);
        Ok(id)
    }

    /// [`ObjectBuilder::material`] with no textures: the surface's alone,
    /// by its id, else by its fields.
    fn untextured_material(&mut self, context: &Context<'a>) -> Result<u32> {
        let slot = context
            .surface
            .map_or(self.desc.surfaces.len(), |id| id.0 as usize);
        if let Some(id) = self.untextured[slot] {
            return Ok(id);
        }
        let surface = surface_for(self.desc, context.surface);
        let key = surface.key();
        let id = match self.untextured_by_key.get(&key) {
            Some(&id) => id,
            None => {
                let id = self.new_material(surface, context)?;
                self.untextured_by_key.insert(key, id);
                id
            }
        };
        self.untextured[slot] = Some(id);
        Ok(id)
    }

    /// A material of its own for `surface` with the context's textures.
    fn new_material(&mut self, surface: Surface, context: &Context<'a>) -> Result<u32> {
        let desc = self.desc;
        let surface_of = |id: SurfaceId| desc.surface(id).clone();
        let textures = context
            .textures
            .iter()
            .map(|t| {
                let at = &t.desc.location;
                let mut texture = self
                    .loader
                    .load(t.desc, &surface_of)?
                    .placed(&t.model_to_world, &t.transform)
                    .map_err(|message| Error::scene(at, message))?
                    .with_rayshade_turn(t.turn.map(|turn| &turn.itrans))
                    .with_rayshade_own_turn(t.own_turn);
                if let Some(motion) = &t.motion {
                    if self.frame.shutter > 0.0 && motion.varies_within_frame() {
                        let keys = self.shutter_keys(at, motion)?;
                        let (open, shutter) = (self.frame.open, self.frame.shutter);
                        if let Some(space) =
                            AnimatedTextureSpace::new(&t.model_to_world, open, shutter, keys)
                                .map_err(|message| Error::scene(at, message))?
                        {
                            texture = texture.animated(space);
                        }
                    }
                }
                Ok(if t.follows_motion {
                    texture.following_motion()
                } else {
                    texture
                })
            })
            .collect::<Result<Vec<_>>>()?;
        self.warnings.extend(self.loader.take_warnings());
        self.materials.push(Material { surface, textures });
        Ok(self.materials.len() as u32 - 1)
    }

    fn warn(&mut self, object: &ObjectDesc, message: &str) {
        self.warnings.push(Warning {
            location: object.location.clone(),
            message: message.to_string(),
        });
    }
}

/// Rayshade's order for a texture's animated transforms (`texture.c` composes
/// the chain at each ray's time): the runs of constant statements keep their
/// order, but the chain of runs and animated statements is composed last
/// first. Measured on Rayshade 4.0.6: `texture checker s scale 2 2 2
/// translate (time) 0 0` at time 1 is `translate 1 0 0 scale 2 2 2`, and
/// `scale 2 1 1 rotate 0 0 1 30 translate (time) 0 0 scale 2 1 1` is
/// `scale 2 1 1 translate 1 0 0 scale 2 1 1 rotate 0 0 1 30`. Constant
/// texture transforms and every object transform compose in file order.
fn rayshade_texture_chain(written: &AnimatedTransform) -> AnimatedTransform {
    AnimatedTransform {
        steps: written.steps.iter().rev().cloned().collect(),
    }
}

/// One member of an aggregate: the objects it was written as (one object,
/// or a run of triangles built as one mesh) and its parts in the builder's
/// output.
struct Member<'a> {
    objects: &'a [ObjectDesc],
    parts: std::ops::Range<usize>,
}

impl Member<'_> {
    fn of(objects: &[ObjectDesc], parts: std::ops::Range<usize>) -> Member<'_> {
        Member { objects, parts }
    }

    /// Rayshade's box of the member, in the aggregate's space.
    fn rayshade_box(&self) -> RayshadeBox {
        self.objects
            .iter()
            .map(rayshade_box)
            .reduce(|a, b| match (a, b) {
                (RayshadeBox::Unknown, _) | (_, RayshadeBox::Unknown) => RayshadeBox::Unknown,
                (RayshadeBox::Bounded(a), RayshadeBox::Bounded(b)) => {
                    RayshadeBox::Bounded(a.union(b))
                }
                (RayshadeBox::Bounded(a), _) | (_, RayshadeBox::Bounded(a)) => {
                    RayshadeBox::Bounded(a)
                }
                _ => RayshadeBox::Unbounded,
            })
            .unwrap_or(RayshadeBox::Unbounded)
    }
}

/// Rayshade's aggregates (lists, grids and the world) test their bounded
/// members only for rays through the box of those members (list.c's
/// `ListIntersect`), unbounded ones always; a grid tests a member only from
/// the voxels it walks (grid.c, `geometry::gated::GridMember`). A member
/// with a box is a bounded member, and the unbounded parts inside it (a
/// plane in a list of spheres) come with it: they are gated by this
/// aggregate's box or its voxel walk (see [`GatedShape`]). The boxes are
/// Rayshade's (`scene::rayshade_boxes`: a turned member's is its own box
/// turned, larger than its turned parts), in the aggregate's own space,
/// which `to_placed` takes to the space the parts are placed in. A member
/// whose Rayshade box is not computed (a height field, a mesh, a moving
/// object) is bounded by its placed parts' box.
fn gate_unbounded_parts(
    parts: &mut [Part],
    members: &[Member],
    grid: Option<[u32; 3]>,
    to_placed: &Transform,
    unbounded_cache: &mut HashMap<*const ObjectDesc, bool>,
) {
    // Nothing to gate when every part is bounded, and bounded as Rayshade
    // counts it too (`intersect(plane, box)` is not: see below).
    let start = members.first().map_or(parts.len(), |m| m.parts.start);
    if parts[start..].iter().all(|p| p.shape.bounds().is_some())
        && !members
            .iter()
            .flat_map(|m| m.objects)
            .any(|o| holds_unbounded(o, unbounded_cache))
    {
        return;
    }
    let to_local = if to_placed.is_identity() {
        None
    } else {
        to_placed.inverse()
    };
    // Each member's box in the aggregate's space.
    let boxes: Vec<Option<Aabb>> = members
        .iter()
        .map(|m| match m.rayshade_box() {
            RayshadeBox::Bounded(b) => Some(b),
            RayshadeBox::Unbounded => None,
            RayshadeBox::Unknown => {
                let placed = parts[m.parts.clone()]
                    .iter()
                    .filter_map(|p| p.shape.bounds())
                    .filter(|b| b.min.is_finite() && b.max.is_finite())
                    .reduce(Aabb::union)?;
                Some(match &to_local {
                    Some(t) => corners_box(t, placed),
                    None => placed,
                })
            }
        })
        .collect();
    let aggregate = boxes
        .iter()
        .flatten()
        .copied()
        .fold(Aabb::EMPTY, Aabb::union);
    if aggregate.is_empty() {
        return;
    }
    // Under a translation alone (the world's, toward the scene's origin)
    // the boxes move instead of every ray.
    let (aggregate, boxes, to_local) = if to_local.is_some() && to_placed.is_translation() {
        let shift = |b: Aabb| Aabb::new(to_placed.apply_point(b.min), to_placed.apply_point(b.max));
        let boxes = boxes.into_iter().map(|b| b.map(shift)).collect();
        (shift(aggregate), boxes, None)
    } else {
        (aggregate, boxes, to_local)
    };
    for (member, member_box) in members.iter().zip(&boxes) {
        // An unbounded member (a plane, a list of planes): always tested.
        let Some(member_box) = member_box else {
            continue;
        };
        let gate = match grid {
            Some(voxels) => Gate::GridMember(GridMember::new(aggregate, voxels, *member_box)),
            None => Gate::Box(aggregate),
        };
        // A part hit within the member's box (a grid's) or the aggregate's
        // (a list's) is found by Rayshade too; the gate is for the others.
        let region = if grid.is_some() {
            *member_box
        } else {
            aggregate
        };
        let outside = |p: &Part| match p.shape.bounds() {
            None => true,
            Some(b) => {
                let b = match &to_local {
                    Some(t) => corners_box(t, b),
                    None => b,
                };
                !(b.min.x >= region.min.x
                    && b.min.y >= region.min.y
                    && b.min.z >= region.min.z
                    && b.max.x <= region.max.x
                    && b.max.y <= region.max.y
                    && b.max.z <= region.max.z)
            }
        };
        let gate = PlacedGate { gate, to_local };
        // Its planes, a shared instance holding one (unbounded as a whole;
        // its bounded parts lie inside the gate anyway), a CSG object
        // Rayshade counts as bounded though part of it is not
        // (`union(plane, sphere)`), and one it counts as unbounded that lies
        // outside the box (an `intersect(plane, box)` beside a sphere in a
        // list: unbounded in that list, so tested there on every ray, but the
        // list is bounded by the sphere alone in the aggregate around it).
        for part in parts[member.parts.clone()]
            .iter_mut()
            .filter(|p| outside(p))
        {
            part.shape = Shape::Gated(Arc::new(GatedShape::new(part.shape.clone(), gate.clone())));
        }
    }
}

/// The box around the eight corners of `b` moved by `t`.
fn corners_box(t: &Transform, b: Aabb) -> Aabb {
    (0..8)
        .map(|corner| {
            Vec3::new(
                if corner & 1 == 0 { b.min.x } else { b.max.x },
                if corner & 2 == 0 { b.min.y } else { b.max.y },
                if corner & 4 == 0 { b.min.z } else { b.max.z },
            )
        })
        .fold(Aabb::EMPTY, |acc, p| acc.grow(t.apply_point(p)))
}

/// What makes an instance with no textures and no motion of its own what it
/// is: its body, surface and transform. Two in one list with the same key
/// are the same surfaces in the same place.
fn plain_instance_key(
    object: &ObjectDesc,
) -> Option<(*const ObjectDesc, Option<SurfaceId>, [u32; 12])> {
    match &object.shape {
        ShapeDesc::Instance { object: body, .. }
            if object.textures.is_empty() && object.motion.is_none() =>
        {
            Some((
                Arc::as_ptr(body),
                object.surface,
                transform_bits(&object.transform),
            ))
        }
        _ => None,
    }
}

fn transform_bits(t: &Transform) -> [u32; 12] {
    let mut bits = [0u32; 12];
    for (v, out) in [t.rows[0], t.rows[1], t.rows[2], t.translation]
        .iter()
        .zip(bits.chunks_mut(3))
    {
        out.copy_from_slice(&[v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]);
    }
    bits
}

/// The number of primitives an object expands to (through instances), or some
/// number at least `limit` if it has that many: stops counting there, so deep
/// chains of instances cost no more than `limit` steps.
fn count_primitives_up_to(object: &ObjectDesc, limit: usize) -> usize {
    match &object.shape {
        ShapeDesc::List { children, .. } | ShapeDesc::Csg { children, .. } => {
            let mut total = 0;
            for child in children {
                total += count_primitives_up_to(child, limit - total);
                if total >= limit {
                    break;
                }
            }
            total
        }
        ShapeDesc::Instance { object, .. } => count_primitives_up_to(object, limit),
        ShapeDesc::TriangleList(list) => list.mesh.triangles.len(),
        // A mesh file's triangles are not known before it is read: counted
        // as many, so a body holding one is shared, never copied (each copy
        // read the file again and built its own mesh and tree).
        ShapeDesc::Mesh { .. } => limit,
        _ => 1,
    }
}

fn surface_for(desc: &SceneDescription, id: Option<SurfaceId>) -> Surface {
    id.map(|id| desc.surface(id).clone())
        .unwrap_or_else(rayshade_default_surface)
}

/// Where the built scene's coordinates are measured from: the look point,
/// when it is far from the description's origin and the eye is nearer to it
/// than the origin is (the view is of things around it, not of the origin
/// seen along a far-away direction); else the origin itself.
///
/// Positions are f32: 10⁷ units from the origin they are multiples of 1,
/// and rays, hit points and secondary-ray offsets there would be as coarse.
/// Measured from a point near what is seen, they keep their digits (a scene
/// placed far away by one `translate` becomes exactly local). Mist and
/// fog decks depend on altitude and noise at world positions: with them the
/// scene stays where it is.
fn world_origin(desc: &SceneDescription) -> Vec3 {
    let look = desc.camera.look;
    let far = look.abs().max_component() > RECENTRE_BEYOND;
    let seen_from_near = (look - desc.camera.eye).length() < 0.5 * look.length();
    let altitude_matters = desc.atmosphere.effects.iter().any(|effect| {
        matches!(
            effect,
            AtmosphereEffect::Mist { .. } | AtmosphereEffect::Fogdeck { .. }
        )
    });
    if far && seen_from_near && !altitude_matters {
        look
    } else {
        Vec3::ZERO
    }
}

/// Look points nearer to the origin than this keep the scene where it is
/// (f32 keeps 10⁻³ of a unit there).
const RECENTRE_BEYOND: f32 = 8192.0;

/// `desc` measured from `origin`.
fn light_from(desc: &LightDesc, origin: Vec3) -> LightDesc {
    let kind = match desc.kind {
        LightKind::Point { position } => LightKind::Point {
            position: position - origin,
        },
        LightKind::Extended { position, radius } => LightKind::Extended {
            position: position - origin,
            radius,
        },
        LightKind::Spot {
            position,
            target,
            exponent,
            cone,
        } => LightKind::Spot {
            position: position - origin,
            target: target - origin,
            exponent,
            cone,
        },
        LightKind::Area {
            corner,
            u_edge,
            u_samples,
            v_edge,
            v_samples,
        } => LightKind::Area {
            corner: corner - origin,
            u_edge,
            u_samples,
            v_edge,
            v_samples,
        },
        LightKind::Directional { direction } => LightKind::Directional { direction },
    };
    LightDesc {
        kind,
        ..desc.clone()
    }
}

fn build_lights(desc: &SceneDescription, origin: Vec3) -> Result<Vec<Light>> {
    if desc.lights.is_empty() {
        // Rayshade: with no light at all, one directional light toward (1, -1, 1).
        let default = LightDesc {
            color: Color::ONE,
            kind: LightKind::Directional {
                direction: Vec3::new(1.0, -1.0, 1.0),
            },
            casts_shadows: true,
            location: SourceLocation::new("<default light>", 1, 1),
        };
        return Ok(vec![
            Light::from_desc(&default).expect("the default light is valid")
        ]);
    }
    desc.lights
        .iter()
        .map(|l| Light::from_desc(&light_from(l, origin)).map_err(|m| Error::scene(&l.location, m)))
        .collect()
}

/// Leaves out of a mesh file's part `data` the triangles that are exact
/// copies of earlier parts' ones (their corners' bits, in turning order,
/// recorded in `earlier`), records the rest (unless not `record`), and says
/// whether any was new.
/// A copy of an earlier part's triangle is never seen: a mesh takes ties,
/// and of tying hits the first written wins ([`crate::accel`]'s tie rule),
/// for camera and shadow rays alike (a shadow ray crosses surfaces by
/// closest hits too). 50 000 coincident parts of 50 000 materials, each one
/// triangle or each a copy of the first part's triangle beside one of its
/// own, made every ray test every part. A part of copies only is left
/// whole (the caller drops it); copies within one part are kept, as its
/// own tie rule decides between them.
fn keep_new_triangles(
    data: &mut MeshData,
    earlier: &mut std::collections::HashSet<[u32; 9]>,
    record: bool,
) -> bool {
    let key_of = |triangle: &[u32; 3]| {
        let mut key = [0u32; 9];
        for (corner, &index) in triangle.iter().enumerate() {
            let position = data
                .positions
                .get(index as usize)
                .copied()
                .unwrap_or([f32::NAN; 3]);
            for axis in 0..3 {
                key[3 * corner + axis] = position[axis].to_bits();
            }
        }
        key
    };
    let keys: Vec<[u32; 9]> = data.triangles.iter().map(key_of).collect();
    let copies = keys.iter().filter(|key| earlier.contains(*key)).count();
    if copies == keys.len() {
        return false;
    }
    if copies > 0 {
        let mut k = 0;
        data.triangles.retain(|_| {
            k += 1;
            !earlier.contains(&keys[k - 1])
        });
    }
    if record {
        earlier.extend(keys);
    }
    true
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::light::LightShape;
    use crate::math::Ray;

    /// A fresh folder of this test process for a test's files, named `what`.
    fn test_folder(what: &str) -> std::path::PathBuf {
        let dir =
            std::env::temp_dir().join(format!("stochray-build-{what}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn scene(source: &str) -> Scene {
        let desc = crate::lang::parse_str(source, "t.ray", Path::new("")).unwrap();
        build(&desc).unwrap().0
    }

    /// Rayshade's size limit applies to the numbers as written: a strip of
    /// triangles of 0.003 cells (twice the area 9e-6) is left out even where
    /// its list is enlarged a thousandfold, one of 0.005 cells (2.5e-5) is kept;
    /// the first few are warned about at their lines, the rest counted.
    #[test]
    fn equal_surfaces_share_one_material_and_others_keep_their_own() {
        // Fractint's and VMD's way: a surface written out before each
        // object, most of them the same; a named surface equal to one of them.
        let source = "eyep 0 -10 0 lookp 0 0 0 light 1 point 0 -10 10
            applysurf diffuse 1 0 0 sphere 1 -3 0 0
            applysurf diffuse 1 0 0 sphere 1 0 0 0
            surface red diffuse 1 0 0
            sphere red 1 3 0 0
            applysurf diffuse 0 0 1 sphere 1 6 0 0
            applysurf diffuse 1 0 0 specpow 15 sphere 1 9 0 0
            sphere diffuse 1 0 0 reflect 0.5 1 12 0 0";
        let desc = crate::lang::parse_str(source, "t.ray", Path::new("")).unwrap();
        // Unnamed: red (three times, `specpow 15` being the default), blue,
        // red and reflective; and the named one.
        assert_eq!(desc.surfaces.len(), 4);
        let (scene, _) = build(&desc).unwrap();
        assert_eq!(scene.materials.len(), 3);
        let diffuse: Vec<_> = (0..6)
            .map(|shape| scene.material_of(shape).surface.diffuse)
            .collect();
        let (red, blue) = (Color::new(1.0, 0.0, 0.0), Color::new(0.0, 0.0, 1.0));
        assert_eq!(diffuse, [red, red, red, blue, red, red]);
        assert_eq!(scene.material_of(5).surface.reflect, 0.5);
        assert_eq!(scene.material_of(4).surface.reflect, 0.0);
    }

    #[test]
    fn primitives_below_rayshades_size_limit_are_left_out_as_written() {
        let strip = |cell: f32, y: f32| {
            (0..20)
                .map(|k| {
                    let x = k as f32 * cell;
                    format!(
                        "triangle {x} {y} 0 {} {y} 0 {} {} 0\n",
                        x + cell,
                        x + cell,
                        y + cell
                    )
                })
                .collect::<String>()
        };
        let source = format!(
            "list\n{}{}box -1 -1 -0.02 1 1 -0.019995\nend scale 1000 1000 1000\nsphere 10 0 0 -50\n",
            strip(0.003, 0.0),
            strip(0.005, 0.01)
        );
        let desc = crate::lang::parse_str(&source, "t.ray", Path::new("")).unwrap();
        let (scene, warnings) = build(&desc).unwrap();
        let hits = |x: f32, y: f32| {
            let ray = Ray::new(Vec3::new(x, y, 10.0), -Vec3::Z);
            scene
                .geometry
                .closest_hit(&ray, 0.0, f32::INFINITY)
                .map(|(_, h)| h.t)
        };
        // The small strip (at z = 0) and the thin box (z = -20) are gone: the
        // ray goes down to the sphere's top near z = -40.
        assert_eq!(hits(1.5, 1.0).map(|t| t.round()), Some(50.0));
        // The kept strip, at z = 0.
        assert_eq!(hits(2.5, 10.0 + 2.0).map(|t| t.round()), Some(10.0));
        assert_eq!(warnings.len(), 6, "{warnings:?}");
        let lines: Vec<u32> = warnings.iter().map(|w| w.location.line).collect();
        assert_eq!(lines, [2, 3, 4, 5, 6, 42], "{warnings:?}");
        assert!(
            warnings[0].message.contains("1e-5"),
            "{}",
            warnings[0].message
        );
        assert!(
            warnings[5].message.contains("16 more"),
            "{}",
            warnings[5].message
        );
    }

    /// A molecule viewer's bond between two atoms 4e-6 apart: its cylinder
    /// and cap discs (their normals the bond vector as printed) are under
    /// Rayshade's limit and left out, as Rayshade 4.0.6 leaves them
    /// ("Degenerate cylinder.", "Degenerate disc normal."); a disc and a plane
    /// whose normals are 1e20 long, too long for f32's squares, are ordinary
    /// ones to Rayshade and drawn.
    #[test]
    fn near_zero_bonds_are_left_out_and_long_normals_kept() {
        let source = "disc 0.3 0 0 0 0 0 4e-6\ncylinder 0.3 0 0 0 0 0 4e-6\n\
                      disc 0.3 0 0 4e-6 0 0 -4e-6\ndisc 0.5 3 0 -1 0 0 1e20\n\
                      plane 0 0 -5 0 0 1e20\n";
        let desc = crate::lang::parse_str(source, "t.ray", Path::new("")).unwrap();
        let (scene, warnings) = build(&desc).unwrap();
        let hit_t = |x: f32| {
            let ray = Ray::new(Vec3::new(x, 0.0, 10.0), -Vec3::Z);
            scene
                .geometry
                .closest_hit(&ray, 0.0, f32::INFINITY)
                .map(|(_, h)| h.t.round())
        };
        assert_eq!(
            hit_t(0.0),
            Some(15.0),
            "the bond's caps are gone: the plane"
        );
        assert_eq!(hit_t(3.0), Some(11.0), "the disc of normal 1e20");
        let lines: Vec<u32> = warnings.iter().map(|w| w.location.line).collect();
        assert_eq!(lines, [1, 2, 3], "{warnings:?}");
    }

    /// The diffuse red of what a ray down -z at (x, y) hits, or None.
    fn red_below(scene: &Scene, x: f32, y: f32) -> Option<f32> {
        let ray = Ray::new(Vec3::new(x, y, 50.0), -Vec3::Z);
        let (id, hit) = scene.geometry.closest_hit(&ray, 0.0, f32::INFINITY)?;
        let shape = &scene.geometry.shapes()[id as usize];
        let (_, part) = shape.hit_surface(&ray, &hit);
        let material = part.map_or(scene.material_of(id), |m| &scene.materials[m as usize]);
        Some(material.surface.diffuse.x)
    }

    /// The diffuse red after texturing, at what a ray down -z at (x, y) hits.
    fn textured_red_below(scene: &Scene, x: f32, y: f32) -> f32 {
        let ray = Ray::new(Vec3::new(x, y, 50.0), -Vec3::Z);
        let (id, hit) = scene
            .geometry
            .closest_hit(&ray, 0.0, f32::INFINITY)
            .expect("a hit");
        let shape = &scene.geometry.shapes()[id as usize];
        let (geom, part) = shape.hit_surface(&ray, &hit);
        let material = part.map_or(scene.material_of(id), |m| &scene.materials[m as usize]);
        let ctx = crate::texture::TextureContext {
            point: geom.point,
            normal: geom.shading_normal,
            uv: geom.uv,
            dpdu: geom.dpdu,
            dpdv: geom.dpdv,
            footprint: 0.0,
            ..crate::texture::TextureContext::default()
        };
        let mut surface = material.surface.clone();
        let mut normal = geom.shading_normal;
        for texture in &material.textures {
            texture.apply(&ctx, &mut surface, &mut normal);
        }
        surface.diffuse.x
    }

    /// Points of a 0.3-spaced grid over [-3, 3]², off the checker's cell edges.
    fn sample_points() -> impl Iterator<Item = (f32, f32)> {
        (0..20).flat_map(|i| {
            (0..20).map(move |j| (-3.0 + 0.3 * i as f32 + 0.01, -3.0 + 0.3 * j as f32 + 0.02))
        })
    }

    #[test]
    fn a_texture_scale_of_two_doubles_the_checker_period() {
        let plain = scene(&format!(
            "{SURFACES}plane a 0 0 0 0 0 1 texture checker b\n"
        ));
        let scaled = scene(&format!(
            "{SURFACES}plane a 0 0 0 0 0 1 texture checker b scale 2 2 2\n"
        ));
        let mut differs = 0;
        for (x, y) in sample_points() {
            // z = 0 scales to 0: the scaled checker at p is the plain one at p / 2.
            assert_eq!(
                textured_red_below(&scaled, x, y),
                textured_red_below(&plain, x / 2.0, y / 2.0),
                "at ({x}, {y})"
            );
            differs +=
                (textured_red_below(&scaled, x, y) != textured_red_below(&plain, x, y)) as u32;
        }
        assert!(differs > 50, "the scale changed nothing ({differs})");
    }

    #[test]
    fn a_far_scene_is_built_about_its_look_point_and_keeps_its_textures() {
        let far = scene(&format!(
            "{SURFACES}eyep 10000000 -10 10000005\nlookp 10000000 0 10000000\n\
             list plane a 0 0 0 0 0 1 texture checker b end \
             translate 10000000 0 10000000\n\
             light 1 point 10000003 -4 10000008\n"
        ));
        let near = scene(&format!(
            "{SURFACES}plane a 0 0 0 0 0 1 texture checker b\n"
        ));
        assert_eq!(far.origin, Vec3::new(1e7, 0.0, 1e7));
        assert_eq!(near.origin, Vec3::ZERO);
        // The scene and its light are measured from the look point: the
        // plane is at z = 0, and its checker is the near one (f32 keeps whole
        // units at 10⁷, so unmoved, (x, y) would round to whole numbers).
        for (x, y) in sample_points() {
            assert_eq!(
                textured_red_below(&far, x, y),
                textured_red_below(&near, x, y),
                "at ({x}, {y})"
            );
        }
        let LightShape::Point(light) = &far.lights[0].shape else {
            panic!("a point light")
        };
        assert_eq!(light.position, Vec3::new(3.0, -4.0, 8.0));
        // A look point far away along a direction seen from near the origin
        // keeps the scene where it is.
        let along = scene(&format!(
            "{SURFACES}eyep 0 -10 0\nlookp 0 1000000 0\nplane a 0 0 0 0 0 1\n"
        ));
        assert_eq!(along.origin, Vec3::ZERO);
    }

    #[test]
    fn textures_move_with_the_enclosing_object() {
        let plain = scene(&format!(
            "{SURFACES}plane a 0 0 0 0 0 1 texture checker b\n"
        ));
        // A list translated by 1 in x and rotated a quarter turn about z:
        // the texture of its part goes along.
        let moved = scene(&format!(
            "{SURFACES}list plane a 0 0 0 0 0 1 texture checker b end \
             translate 1 0 0 rotate 0 0 1 90\n"
        ));
        for (x, y) in sample_points() {
            // World (x, y) is the list's (y, -(x)) - (1, 0) before the moves.
            let (mx, my) = (y - 1.0, -x);
            assert_eq!(
                textured_red_below(&moved, x, y),
                textured_red_below(&plain, mx, my),
                "at ({x}, {y})"
            );
        }
        // Rayshade evaluates an object's textures after its own transforms:
        // a top-level plane moved along itself shows the world's checker.
        let own = scene(&format!(
            "{SURFACES}plane a 0 0 0 0 0 1 translate 1 0 0 texture checker b\n"
        ));
        for (x, y) in sample_points() {
            assert_eq!(
                textured_red_below(&own, x, y),
                textured_red_below(&plain, x, y)
            );
        }
    }

    #[test]
    fn shared_textured_instances_each_carry_their_texture() {
        // Nine boxes: large enough to be shared as a group when untextured.
        let mut body = String::from("name tiles list\n");
        for i in 0..9 {
            let x = -4.5 + i as f32;
            body += &format!("  box {x} -4 -1 {} 4 0\n", x + 1.0);
        }
        body += "end texture checker b\n";
        // Turned half a turn about z (so shared, not copied: a translated and
        // uniformly scaled body of this size is copied): the checker's cells
        // land on cells of the same parity.
        let s = scene(&format!(
            "{SURFACES}{body}object a tiles rotate 0 0 1 180\n\
             object a tiles rotate 0 0 1 180 translate 1 0 -10\n"
        ));
        assert!(matches!(s.geometry.shapes()[0], Shape::Transformed(_)));
        let plain = scene(&format!(
            "{SURFACES}plane a 0 0 0 0 0 1 texture checker b\n"
        ));
        for (x, y) in sample_points() {
            // The top faces at z = 0 (first instance) and the plane agree.
            assert_eq!(
                textured_red_below(&s, x, y),
                textured_red_below(&plain, x, y)
            );
        }
        // The second instance is under the first; seen alone, its checker is
        // shifted by one cell in x (a flip) and by ten in z (no change).
        let second = scene(&format!(
            "{SURFACES}{body}object a tiles rotate 0 0 1 180 translate 1 0 -10\n"
        ));
        for (x, y) in sample_points() {
            assert_ne!(
                textured_red_below(&second, x, y),
                textured_red_below(&plain, x, y),
                "at ({x}, {y})"
            );
        }
        // Untextured, the two instances share one body.
        let untextured = body.replace("texture checker b", "");
        let s = scene(&format!(
            "{SURFACES}{untextured}object a tiles rotate 0 0 1 180\n\
             object a tiles rotate 0 0 1 180 translate 1 0 -10\n"
        ));
        assert_eq!(s.geometry.shapes().len(), 2);
        // Translated, each is a copy: nine boxes each, no transform.
        let s = scene(&format!(
            "{SURFACES}{untextured}object a tiles translate 0 0 0\nobject a tiles translate 1 0 -10\n"
        ));
        assert_eq!(s.geometry.shapes().len(), 18);
    }

    const SURFACES: &str = "surface a diffuse 0.25 0 0\nsurface b diffuse 0.5 0 0\n\
                            surface c diffuse 0.75 0 0\n";

    /// What a ray straight down at (x, y) hits first: its diffuse red (1 for
    /// the sphere, 0 for the floor), or `None` for the background.
    fn hit_below(source: &str, x: f32, y: f32) -> Option<f32> {
        red_below(&scene(source), x, y)
    }

    /// A plane in a list of bounded objects shows only through the box of the
    /// bounded objects of the list around that list (Rayshade's image of such
    /// a floor in a program's `list ... end`: the floor inside the outline of
    /// the spheres' box, background around it; list.c tests a list's bounded
    /// members only for rays through their box).
    #[test]
    fn a_plane_inside_a_list_of_bounded_objects_shows_through_their_box() {
        const HEAD: &str = "eyep 0 -10 3\nlookp 0 0 0\nlight 1 point 0 0 20\n\
                            surface red diffuse 1 0 0\nsurface green diffuse 0 1 0\n";
        let in_list = format!("{HEAD}list sphere red 1 0 0 0 plane green 0 0 -1 0 0 1 end\n");
        assert_eq!(hit_below(&in_list, 0.2, 0.2), Some(1.0));
        // Beside the sphere, within its box: the floor below.
        assert_eq!(hit_below(&in_list, 0.9, 0.9), Some(0.0));
        // Outside the box: nothing.
        assert_eq!(hit_below(&in_list, 3.0, 0.0), None);
        // Written at the top level the plane is everywhere.
        let top = format!("{HEAD}sphere red 1 0 0 0\nplane green 0 0 -1 0 0 1\n");
        assert_eq!(hit_below(&top, 3.0, 0.0), Some(0.0));
        // A list holding only planes is unbounded: tested everywhere.
        let planes = format!("{HEAD}sphere red 1 0 0 0\nlist plane green 0 0 -1 0 0 1 end\n");
        assert_eq!(hit_below(&planes, 3.0, 0.0), Some(0.0));
        // The box is that of the enclosing list's bounded members: a sphere
        // at x = 5 beside the list widens the world's box to x = 6.
        let wider = format!("{in_list}sphere red 1 5 0 0\n");
        assert_eq!(hit_below(&wider, 3.0, 0.0), Some(0.0));
        assert_eq!(hit_below(&wider, 3.0, 2.0), None);
        // Nested: the plane's list inside another list with a sphere at
        // x = -3; both boxes gate it.
        let nested = format!(
            "{HEAD}list sphere red 1 -3 0 0 list sphere red 0.5 0 0 0 \
             plane green 0 0 -1 0 0 1 end end\nsphere red 1 0 8 0\n"
        );
        assert_eq!(hit_below(&nested, -1.8, 0.9), Some(0.0));
        assert_eq!(hit_below(&nested, 0.0, 4.0), None);
        // Instances too: the body's plane comes with the instance.
        let instanced = format!(
            "{HEAD}name thing list sphere red 1 0 0 0 plane green 0 0 -1 0 0 1 end\n\
             object thing translate 10 0 0\n"
        );
        assert_eq!(hit_below(&instanced, 10.9, 0.9), Some(0.0));
        assert_eq!(hit_below(&instanced, 3.0, 0.0), None);
        // A body too large to copy, shared by an instance turned and
        // stretched: the box is the instance's (its body's box, turned).
        let balls: String = (0..10)
            .map(|i| format!("sphere red 0.2 {} 0 0\n", i as f32 * 0.4 - 1.8))
            .collect();
        let shared = format!(
            "{HEAD}name thing list {balls}plane green 0 0 -1 0 0 1 end\n\
             object thing rotate 0 0 1 90 scale 1 1 1.5 translate 10 0 0\n"
        );
        let built = scene(&shared);
        assert!(built
            .geometry
            .shapes()
            .iter()
            .any(|s| matches!(s, Shape::Gated(g) if matches!(g.shape(), Shape::Transformed(_)))));
        assert_eq!(red_below(&built, 10.15, 1.2), Some(0.0));
        assert_eq!(red_below(&built, 10.0, 1.0), Some(1.0));
        assert_eq!(red_below(&built, 12.0, 0.0), None);
        assert_eq!(red_below(&built, 10.0, 2.5), None);
    }

    /// CSG with a plane among its operands, gated as Rayshade gates it (its
    /// images of these scenes, seen from above): bounds.c's boxes decide
    /// whether the CSG object is a bounded member of its list.
    #[test]
    fn csg_of_a_plane_shows_through_the_boxes_rayshade_gives_it() {
        const HEAD: &str = "eyep 0 -10 3\nlookp 0 0 0\nlight 1 point 0 0 20\n\
                            surface red diffuse 1 0 0\nsurface green diffuse 0 1 0\n";
        // A union of a plane and a sphere is bounded by the sphere's box,
        // stretched in x to meet [-1, 1]: the plane shows through that box
        // only (it was everywhere).
        let union = format!("{HEAD}union plane green 0 0 -1 0 0 1 sphere red 0.5 3 0 0 end\n");
        assert_eq!(hit_below(&union, 3.0, 0.0), Some(1.0));
        assert_eq!(hit_below(&union, 3.4, 0.4), Some(0.0));
        assert_eq!(hit_below(&union, 1.5, 0.0), Some(0.0));
        assert_eq!(hit_below(&union, 0.5, 0.0), None);
        assert_eq!(hit_below(&union, 3.0, 0.7), None);
        // An intersection of a plane and a box is unbounded: at the top
        // level it is tested for every ray...
        let cut = "intersect plane green 0 0 0 0 0 1 box green -1 -1 -1 1 1 1 end";
        assert_eq!(hit_below(&format!("{HEAD}{cut}\n"), 0.0, 0.0), Some(0.0));
        // ...and in a list beside a sphere, the list's box is the sphere's
        // alone: the cut box is out of sight (it was drawn).
        let listed = format!("{HEAD}list sphere red 0.5 5 0 0 {cut} end\n");
        assert_eq!(hit_below(&listed, 0.0, 0.0), None);
        assert_eq!(hit_below(&listed, 5.0, 0.0), Some(1.0));
        // Closed operands keep their own box: a difference of two spheres
        // beside the sphere is drawn where it is.
        let closed = format!(
            "{HEAD}list sphere red 0.5 5 0 0 \
             difference sphere green 1 0 0 0 sphere red 0.5 0 0 1 end end\n"
        );
        assert_eq!(hit_below(&closed, 0.0, 0.8), Some(0.0));
        assert_eq!(hit_below(&closed, 0.0, 0.0), Some(1.0));
    }

    #[test]
    fn instances_appear_where_their_transforms_put_them() {
        // Nine spheres make the body large enough to be shared as a group.
        let mut body = String::from("name row list\n");
        for i in 0..9 {
            body += &format!("  sphere 0.4 {i} 0 0\n");
        }
        body += "end\n";
        // Half a turn about z, then moved: sphere i at (8 - i, 10, 0).
        let source = format!(
            "{SURFACES}{body}object a row rotate 0 0 1 180 translate 8 10 0\n\
             object b row rotate 0 0 1 90\n"
        );
        let s = scene(&source);
        assert_eq!(
            s.geometry.shapes().len(),
            2,
            "two instances of one shared body"
        );
        assert!(matches!(s.geometry.shapes()[0], Shape::Transformed(_)));
        assert_eq!(red_below(&s, 4.0, 10.0), Some(0.25));
        // Rotated a quarter turn: the row runs along +y.
        assert_eq!(red_below(&s, 0.0, 4.0), Some(0.5));
        assert_eq!(red_below(&s, 4.0, 0.0), None);
        assert_eq!(red_below(&s, 4.0, 5.0), None);
    }

    #[test]
    fn small_instances_are_copied_and_surfaces_inherit() {
        let s = scene(&format!(
            "{SURFACES}name pair list sphere 0.4 0 0 0 sphere c 0.4 1 0 0 end\n\
             object a pair translate 0 5 0\nobject pair translate 0 -5 0\n"
        ));
        assert_eq!(s.geometry.shapes().len(), 4);
        // The instance's surface applies to the child without one.
        assert_eq!(red_below(&s, 0.0, 5.0), Some(0.25));
        // A child's own surface wins.
        assert_eq!(red_below(&s, 1.0, 5.0), Some(0.75));
        assert_eq!(red_below(&s, 1.0, -5.0), Some(0.75));
        // No surface anywhere: Rayshade's default.
        let default = rayshade_default_surface().diffuse.x;
        assert_eq!(red_below(&s, 0.0, -5.0), Some(default));
    }

    #[test]
    fn scaled_instances_of_larger_bodies_are_copied_and_land_where_placed() {
        // Twenty spheres along x: above the copying limit for a rotated
        // instance (shared, one wrapped group), below it for a translated and
        // uniformly scaled one (copied, no transform).
        let body: String = (0..20)
            .map(|i| format!("sphere 0.4 {} 0 0 ", i as f32))
            .collect();
        let scaled = scene(&format!(
            "{SURFACES}name row list {body}end\nobject a row scale 2 2 2 translate 0 5 0\n"
        ));
        assert_eq!(scaled.geometry.shapes().len(), 20);
        assert!(scaled
            .geometry
            .shapes()
            .iter()
            .all(|s| matches!(s, Shape::Sphere(_))));
        // Sphere k sits at (2k, 5, 0) with radius 0.8: its top at z = 0.8.
        for k in [0.0f32, 7.0, 19.0] {
            let ray = Ray::new(Vec3::new(2.0 * k, 5.0, 10.0), -Vec3::Z);
            let (_, hit) = scaled
                .geometry
                .closest_hit(&ray, 0.0, f32::INFINITY)
                .unwrap();
            assert!((hit.t - 9.2).abs() < 1e-4, "sphere {k}: t = {}", hit.t);
        }
        let turned = scene(&format!(
            "{SURFACES}name row list {body}end\nobject a row rotate 0 0 1 30\n"
        ));
        assert_eq!(turned.geometry.shapes().len(), 1);
    }

    #[test]
    fn csg_difference_has_a_hole() {
        let s = scene(&format!(
            "{SURFACES}difference box a -2 -2 -1 2 2 1 box b -0.5 -0.5 -3 0.5 0.5 3 end\n"
        ));
        // Down the square bore: through.
        assert_eq!(red_below(&s, 0.0, 0.0), None);
        assert_eq!(red_below(&s, 0.3, 0.2), None);
        // Beside it: the box's top.
        assert_eq!(red_below(&s, 1.0, 1.0), Some(0.25));
    }

    #[test]
    fn transformed_primitives_are_baked_or_wrapped() {
        let s = scene(
            "triangle 0 0 0 1 0 0 0 1 0 rotate 0 0 1 90\n\
             sphere 1 0 0 0 scale 2 2 2 translate 0 0 -20\n\
             sphere 1 0 0 0 scale 1 1 3 translate 10 0 0\n",
        );
        let shapes = s.geometry.shapes();
        assert!(matches!(shapes[0], Shape::Triangle(_)));
        assert!(matches!(shapes[1], Shape::Sphere(_)));
        assert!(matches!(shapes[2], Shape::Transformed(_)));
        // The ellipsoid's top is at z = 3.
        let ray = Ray::new(Vec3::new(10.0, 0.0, 50.0), -Vec3::Z);
        let (_, hit) = s.geometry.closest_hit(&ray, 0.0, f32::INFINITY).unwrap();
        assert!((hit.t - 47.0).abs() < 1e-4, "{}", hit.t);
        // The rotated triangle covers (-0.2, 0.2), not (0.2, 0.2).
        assert!(red_below(&s, -0.2, 0.2).is_some());
        let ray = Ray::new(Vec3::new(0.2, 0.2, 0.5), -Vec3::Z);
        assert!(s.geometry.closest_hit(&ray, 0.0, 1.0).is_none());
    }

    /// An empty colour map gives black everywhere (Rayshade's zeroed
    /// table: it reads no line and says nothing); said now, at the texture.
    /// A map with a line is not.
    #[test]
    fn an_empty_colour_map_is_a_warning_at_its_texture() {
        let dir = test_folder("map");
        std::fs::write(dir.join("empty.map"), "").unwrap();
        std::fs::write(dir.join("red.map"), "255 0 0\n").unwrap();
        let warnings = |map: &str| {
            let source = format!("sphere 1 0 0 0\n  texture marble {map}\n");
            let desc = crate::lang::parse_str(&source, "t.ray", &dir).unwrap();
            let (_, warnings) = build(&desc).unwrap();
            warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>()
        };
        let empty = warnings("empty.map");
        let red = warnings("red.map");
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(empty.len(), 1, "{empty:?}");
        assert!(
            empty[0].starts_with("t.ray:2:3: warning: the colour map ")
                && empty[0].ends_with(
                    "empty.map is empty: every colour it gives is black, as in Rayshade"
                ),
            "{empty:?}"
        );
        assert_eq!(red, Vec::<String>::new());
    }

    #[test]
    fn height_field_files_are_read_and_bad_ones_are_located_errors() {
        let dir = test_folder("hf");
        let mut bytes = 3i32.to_le_bytes().to_vec();
        for _ in 0..9 {
            bytes.extend(0.5f32.to_le_bytes());
        }
        std::fs::write(dir.join("flat.hf"), &bytes).unwrap();
        std::fs::write(dir.join("short.hf"), &bytes[..20]).unwrap();
        let build_in = |source: &str| {
            let desc = crate::lang::parse_str(source, "t.ray", &dir).unwrap();
            build(&desc)
        };
        // Scaled by 10 in x and y: a ray down at (5, 5) meets z = 0.5.
        let (s, _) = build_in("heightfield flat.hf scale 10 10 1\n").unwrap();
        let ray = Ray::new(Vec3::new(5.0, 5.0, 50.0), -Vec3::Z);
        let (_, hit) = s.geometry.closest_hit(&ray, 0.0, f32::INFINITY).unwrap();
        assert!((hit.t - 49.5).abs() < 1e-4, "{}", hit.t);
        for (file, why) in [("short.hf", "truncated"), ("none.hf", "cannot open")] {
            let Err(error) = build_in(&format!("sphere 1 0 0 0\n  heightfield {file}\n")) else {
                panic!("{file} was accepted");
            };
            let message = error.to_string();
            assert!(message.starts_with("t.ray:2:3: "), "{message}");
            assert!(message.contains(why), "{message}");
        }
        // A blob of one metaball is there; one without metaballs is dropped
        // with a warning, as Rayshade does.
        let (s, warnings) = build_in("blob 0.5 1 2 0 0 0\nblob 0.5\n").unwrap();
        assert_eq!(s.geometry.shapes().len(), 1);
        assert_eq!(warnings.len(), 1);
    }

    #[test]
    fn mesh_files_build_with_their_colours_and_bad_ones_name_their_line() {
        let dir = test_folder("mesh");
        let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
            property float y\nproperty float z\nproperty uchar red\nproperty uchar green\n\
            property uchar blue\nelement face 1\nproperty list uchar int vertex_indices\n\
            end_header\n0 0 0 255 0 0\n1 0 0 255 0 0\n0 1 0 255 0 0\n3 0 1 2\n";
        std::fs::write(dir.join("red.ply"), ply).unwrap();
        std::fs::write(
            dir.join("bad.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 one 0\nf 1 2 3\n",
        )
        .unwrap();
        let build_in = |source: &str| {
            let desc = crate::lang::parse_str(source, "t.ray", &dir).unwrap();
            build(&desc)
        };
        // Scaled by 10: the triangle covers (2, 2); its vertices are red.
        let (s, _) = build_in("mesh red.ply scale 10 10 1\n").unwrap();
        assert_eq!(red_below(&s, 2.0, 2.0), Some(1.0));
        assert_eq!(red_below(&s, 8.0, 8.0), None);
        // A surface named on the statement wins over the file's colours.
        let (s, _) =
            build_in("surface blue diffuse 0 0 1\nmesh blue red.ply scale 10 10 1\n").unwrap();
        assert_eq!(red_below(&s, 2.0, 2.0), Some(0.0));
        let error_of = |source: &str| match build_in(source) {
            Ok(_) => panic!("{source} was accepted"),
            Err(e) => e.to_string(),
        };
        let message = error_of("mesh bad.obj\n");
        assert!(message.contains("bad.obj:3:5: "), "{message}");
        let message = error_of("mesh none.ply\n");
        assert!(
            message.starts_with("t.ray:1:1: ") && message.contains("no such file"),
            "{message}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// An OBJ of a red triangle, an exact copy of it in green, a blue one
    /// that copies it and adds another: the copy is never seen (the first
    /// written wins a tie) and is dropped; the part with a new triangle stays,
    /// without its copy (50 000 parts of a copy and a triangle of their own
    /// were as slow as 50 000 copies). What rays see is what they saw with every part a shape (the tie rule
    /// chooses red where they coincide), measured on a grid of rays from
    /// above and below: 50 000 such copies made every ray test each one.
    #[test]
    fn mesh_parts_that_only_copy_earlier_parts_are_dropped_unseen() {
        let dir = test_folder("copies");
        std::fs::write(
            dir.join("m.mtl"),
            "newmtl red\nKd 1 0 0\nnewmtl green\nKd 0.5 1 0\nnewmtl blue\nKd 0.25 0 1\n",
        )
        .unwrap();
        let corners = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nv 2 2 0\nv 3 2 0\nv 2 3 0\n";
        std::fs::write(
            dir.join("copies.obj"),
            format!(
                "mtllib m.mtl\n{corners}usemtl red\nf 1 2 3\nusemtl green\nf 1 2 3\n\
                 usemtl blue\nf 1 2 3\nf 4 5 6\n"
            ),
        )
        .unwrap();
        // Turned (2 3 1): the same triangle, but not bit for bit: kept.
        std::fs::write(
            dir.join("turned.obj"),
            format!("mtllib m.mtl\n{corners}usemtl red\nf 1 2 3\nusemtl green\nf 2 3 1\n"),
        )
        .unwrap();
        let desc = crate::lang::parse_str("mesh copies.obj\n", "t.ray", &dir).unwrap();
        let (s, _) = build(&desc).unwrap();
        assert_eq!(
            s.geometry.shapes().len(),
            2,
            "red, and blue for its new triangle"
        );
        let triangles: usize = s
            .geometry
            .shapes()
            .iter()
            .map(|shape| match shape {
                Shape::Mesh(mesh) => mesh.triangle_count(),
                other => panic!("not a mesh: {other:?}"),
            })
            .sum();
        assert_eq!(triangles, 2, "blue's copy of red's triangle left out");
        for (x, y) in [(0.0, 0.0), (-0.5, -0.5), (0.2, 0.5), (2.2, 2.2)] {
            let expected = if x > 1.0 { 0.25 } else { 1.0 };
            assert_eq!(red_below(&s, x, y), Some(expected), "at ({x}, {y})");
            let up = Ray::new(Vec3::new(x, y, -50.0), Vec3::Z);
            let (id, hit) = s.geometry.closest_hit(&up, 0.0, f32::INFINITY).unwrap();
            assert_eq!(s.material_of(id).surface.diffuse.x, expected, "from below");
            // The plane z = 0, 50 away: f32 rounding of the distance only.
            assert!((hit.t - 50.0).abs() < 1e-4, "{}", hit.t);
        }
        let desc = crate::lang::parse_str("mesh turned.obj\n", "t.ray", &dir).unwrap();
        assert_eq!(build(&desc).unwrap().0.geometry.shapes().len(), 2);
        // A copy as the last part (looked up, not recorded) is dropped too.
        std::fs::write(
            dir.join("last.obj"),
            format!("mtllib m.mtl\n{corners}usemtl red\nf 1 2 3\nusemtl green\nf 1 2 3\n"),
        )
        .unwrap();
        let desc = crate::lang::parse_str("mesh last.obj\n", "t.ray", &dir).unwrap();
        assert_eq!(build(&desc).unwrap().0.geometry.shapes().len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Three instances of a body holding a mesh file share one built mesh:
    /// none is a copy of its own (which read the file once an instance).
    #[test]
    fn instances_of_a_mesh_file_share_one_mesh() {
        let dir = test_folder("shared");
        std::fs::write(dir.join("one.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let source = "name o0 mesh one.obj\nobject o0 translate 2 0 0\n\
            object o0 translate 4 0 0\nobject o0 scale 2 2 2 translate 8 0 0\n";
        let desc = crate::lang::parse_str(source, "t.ray", &dir).unwrap();
        let (s, _) = build(&desc).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let shapes = s.geometry.shapes();
        assert_eq!(shapes.len(), 3);
        assert!(
            shapes.iter().all(|shape| !matches!(shape, Shape::Mesh(_))),
            "every instance is a placed shared group, not a mesh of its own"
        );
        // The shared body still draws at each place: the triangle's corner
        // (0.25, 0.25) moved by each instance's transform.
        let hit_at = |x: f32| {
            let ray = Ray::new(Vec3::new(x, 0.25, 5.0), -Vec3::Z);
            s.geometry.closest_hit(&ray, 0.0, f32::INFINITY).is_some()
        };
        for x in [2.25, 4.25, 8.5] {
            assert!(hit_at(x), "x = {x}");
        }
        assert!(!hit_at(6.5), "nothing between the second and third");
    }

    /// A two-triangle mesh doubled through named objects, each copy over
    /// the last (moved by 0.001): 2^27 copies passed the count (2^40) and
    /// built at once, and every ray met every copy: a 32x32 render never
    /// ended. The estimate a ray's work gives 2^levels (each level's two
    /// copies share nearly all their box): past 2^27 it is refused, at the
    /// instance, past 2^20 a warning. The same copies side by side (moved
    /// by 2^i) are each met by few rays and are built without a word.
    #[test]
    fn instances_stacked_over_each_other_are_refused_for_their_work() {
        let dir = test_folder("stacked");
        std::fs::write(
            dir.join("two.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n",
        )
        .unwrap();
        let doubled = |levels: usize, step: &dyn Fn(usize) -> f64| {
            let mut source = String::from("name o0 mesh two.obj\n");
            for i in 1..=levels {
                source += &format!(
                    "name o{i} list object o{} object o{} translate {} 0 0 end\n",
                    i - 1,
                    i - 1,
                    step(i)
                );
            }
            source + &format!("sphere 1 0 0 -5\nobject o{levels}\n")
        };
        let built = |source: String| {
            let desc = crate::lang::parse_str(&source, "t.ray", &dir).unwrap();
            build(&desc).map(|(_, warnings)| warnings)
        };
        let over = |_: usize| 0.001;
        let beside = |i: usize| (1u64 << i) as f64;
        let message = built(doubled(28, &over)).unwrap_err().to_string();
        assert!(
            message.starts_with(
                "t.ray:31:1: a ray that meets this object is expected to test some 2^28 primitives"
            ) && message.ends_with("more than 2^27, a render of it would never end"),
            "{message}"
        );
        let warnings = built(doubled(24, &over)).unwrap();
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(
            warnings[0].to_string().starts_with(
                "t.ray:27:1: warning: a ray that meets this object is expected to test some 2^24"
            ) && warnings[0]
                .message
                .ends_with("the render will be very slow"),
            "{}",
            warnings[0]
        );
        assert_eq!(built(doubled(19, &over)).unwrap(), []);
        assert_eq!(built(doubled(30, &beside)).unwrap(), []);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The share of a ray's box the rule gives: the lines that meet a unit
    /// cube inside a cube of side 2 are 6 / 24 of those meeting the larger
    /// (Cauchy's surface-area formula for convex bodies); unbounded, all.
    #[test]
    fn a_part_is_met_by_its_share_of_the_surface_area() {
        let cube = |side: f32| Aabb {
            min: Vec3::ZERO,
            max: Vec3::splat(side),
        };
        assert_eq!(work::met_inside(Some(cube(1.0)), Some(cube(2.0))), 0.25);
        assert_eq!(work::met_inside(None, Some(cube(2.0))), 1.0);
        assert_eq!(work::met_inside(Some(cube(3.0)), Some(cube(2.0))), 1.0);
    }

    /// The parser counts a mesh file as one primitive; the builder counts
    /// its triangles against the same 2^40. A two-triangle mesh doubled 39
    /// times stands for 2^40 triangles and is built (each level one shared
    /// group); doubled 40 times, 2^41, it is refused at the instance that
    /// went past (the parser let both through: 2^39 and 2^40 "primitives").
    #[test]
    fn instanced_meshes_count_their_triangles_against_the_limit() {
        let dir = test_folder("triangles");
        std::fs::write(
            dir.join("two.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n",
        )
        .unwrap();
        // Each copy beside the last (moved by 2^i at level i): copies over
        // each other are refused for their work (see the next test).
        let doubled = |levels: usize| {
            let mut source = String::from("name o0 mesh two.obj\n");
            for i in 1..=levels {
                source += &format!(
                    "name o{i} list object o{} object o{} translate {} 0 0 end\n",
                    i - 1,
                    i - 1,
                    1u64 << i
                );
            }
            source + &format!("object o{levels}\n")
        };
        let built = |levels| {
            let desc = crate::lang::parse_str(&doubled(levels), "t.ray", &dir).unwrap();
            build(&desc).map(|_| ())
        };
        assert!(built(39).is_ok(), "2^40 triangles are allowed");
        let message = built(40).unwrap_err().to_string();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(
            message.contains("more than 2^40 primitives (a mesh's triangles counted one by one)"),
            "{message}"
        );
        // Located at an instance statement, one of the `object` lines.
        assert!(message.starts_with("t.ray:"), "{message}");
    }

    /// The diffuse red of what a ray down -z at (x, y) at `time` hits.
    fn red_below_at(scene: &Scene, x: f32, y: f32, time: f32) -> Option<f32> {
        let ray = Ray {
            time,
            ..Ray::new(Vec3::new(x, y, 50.0), -Vec3::Z)
        };
        let (id, hit) = scene.geometry.closest_hit(&ray, 0.0, f32::INFINITY)?;
        let shape = &scene.geometry.shapes()[id as usize];
        let (_, part) = shape.hit_surface(&ray, &hit);
        let material = part.map_or(scene.material_of(id), |m| &scene.materials[m as usize]);
        Some(material.surface.diffuse.x)
    }

    fn frame_scene(source: &str, number: u32) -> Result<Scene> {
        let desc = crate::lang::parse_str(source, "t.ray", Path::new("")).unwrap();
        build_frame(&desc, desc.animation.frame(number)).map(|(scene, _)| scene)
    }

    #[test]
    fn moving_lists_move_whole_and_keep_their_parts_materials() {
        // Two spheres in a list sliding +10 in y over the shutter [1, 1.5].
        let source = format!(
            "{SURFACES}starttime 1 shutter 0.5\n\
             list sphere a 1 0 0 0 sphere b 1 5 0 0 end translate 0 (20 * (time - 1)) 0\n"
        );
        let s = frame_scene(&source, 0).unwrap();
        assert_eq!(s.geometry.shapes().len(), 1);
        assert!(matches!(s.geometry.shapes()[0], Shape::Moving(_)));
        assert_eq!(red_below_at(&s, 0.0, 0.0, 1.0), Some(0.25));
        assert_eq!(red_below_at(&s, 5.0, 0.0, 1.0), Some(0.5));
        assert_eq!(red_below_at(&s, 0.0, 0.0, 1.5), None);
        assert_eq!(red_below_at(&s, 0.0, 10.0, 1.5), Some(0.25));
        assert_eq!(red_below_at(&s, 5.0, 5.0, 1.25), Some(0.5));
        // The box of the BVH holds the whole sweep.
        let b = s.geometry.shapes()[0].bounds().unwrap();
        assert!(b.min.y <= -1.0 && b.max.y >= 11.0);
    }

    #[test]
    fn at_six_to_eight_samples_a_side_the_shutter_runs_one_interval_late() {
        // Rayshade's tables number the 6×6, 7×7 and 8×8 samples from 1
        // (raytrace.c), and its time for sample k is shutter · (k + jitter) / N²:
        // at 8 samples and a shutter of 1 the times span [1/64, 65/64).
        for (n, late) in [
            (1, 0.0),
            (5, 0.0),
            (6, 1.0 / 36.0),
            (7, 1.0 / 49.0),
            (8, 1.0 / 64.0),
            (9, 0.0),
        ] {
            let source = format!(
                "{SURFACES}samples {n}\nstarttime 2 shutter 1\n\
                 sphere a 1 0 0 0 translate (100 * time) 0 0\n"
            );
            let s = frame_scene(&source, 0).unwrap();
            assert!(
                (s.camera.ray_time(0.0) - (2.0 + late)).abs() < 1e-6,
                "n = {n}"
            );
            // The motion is tabled over the same late span: at its very end
            // the sphere is at 100 · t, 1.6 units past where a table ending
            // at time 3 would have left it (at 8 samples).
            let end = 3.0 + late;
            assert!(red_below_at(&s, 100.0 * end, 0.0, end).is_some(), "n = {n}");
        }
    }

    #[test]
    fn frames_take_transforms_at_their_start() {
        // frame moves the sphere by whole units; without a shutter it is baked.
        let source = "framelength 2 sphere 1 0 0 0 translate (frame + time) 0 0\n";
        for frame in 0..3 {
            let s = frame_scene(source, frame).unwrap();
            assert!(matches!(s.geometry.shapes()[0], Shape::Sphere(_)));
            let x = 3.0 * frame as f32;
            assert!(red_below_at(&s, x, 0.0, 0.0).is_some(), "frame {frame}");
            assert!(red_below_at(&s, x + 1.5, 0.0, 0.0).is_none());
        }
        // `frame` alone does not move during the shutter: no moving wrapper.
        let s = frame_scene("shutter 1 sphere 1 0 0 0 translate (frame) 0 0\n", 2).unwrap();
        assert!(matches!(s.geometry.shapes()[0], Shape::Sphere(_)));
    }

    #[test]
    fn animated_transforms_that_fail_are_located_errors() {
        let source = "shutter 1\nsphere 1 0 0 0 scale (1 - time) 1 1\n";
        let e = frame_scene(source, 0).err().expect("singular at time 1");
        assert_eq!(
            e.to_string(),
            "t.ray:2:1: the animated transforms make a singular matrix (a scale of zero?) at time 1"
        );
        // Frame 0 with a closed shutter never reaches time 1.
        assert!(frame_scene("sphere 1 0 0 0 scale (1 - time) 1 1\n", 0).is_ok());
    }
}
