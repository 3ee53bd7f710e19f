//! The scene's fingerprint: a hash of everything that decides a render's
//! sample values, so parts of one render can be told from parts of another
//! (`stochray merge`) and a checkpoint is resumed only by the render that
//! wrote it.
//!
//! It hashes (BLAKE3) a canonical binary encoding of the description — every
//! field in a fixed order, numbers by their bits, every list by its length —
//! then the sampling options' text, then the contents of every file the scene
//! reads: the scene file and its includes, image textures, colour maps,
//! height fields and meshes. Files enter by their contents only, never their
//! paths, so parts rendered from copies of a scene in other folders merge.
//! Source locations, warnings, `report` and `outfile` are left out: they do
//! not change a sample.
//!
//! The encoding is linear in the size of the description: a named object's
//! body is encoded where it is first instanced and stands as its number after.
//! Any change to the encoding must bump [`ENCODING_VERSION`] (a test pins the
//! fingerprint of a small scene, so an unnoticed change fails it).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::math::{Transform, Vec2, Vec3};
use crate::scene::animation::{
    AnimatedTransform, AnimationSettings, BinaryOp, Function, TimeExpr, TransformStep,
};
use crate::scene::description::*;

/// The version of the encoding below; part of every fingerprint.
pub const ENCODING_VERSION: u32 = 2;

/// A scene's fingerprint and what it is made of.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fingerprint {
    /// The hash of everything: what parts and checkpoints compare.
    pub hash: u64,
    /// Each ingredient on its own, named for messages ("the image texture
    /// wood.png"): when two fingerprints differ, these say what changed.
    pub parts: Vec<(String, u64)>,
}

impl Fingerprint {
    /// What differs between `self` and `earlier`, for a message: "the image
    /// texture wood.png changed". `None` if the parts cannot say (the same
    /// parts, or `earlier` recorded none).
    pub fn what_changed_since(&self, earlier: &[(String, u64)]) -> Option<String> {
        if earlier.is_empty() {
            return None;
        }
        for (name, digest) in &self.parts {
            match earlier.iter().find(|(known, _)| known == name) {
                Some((_, before)) if before != digest => return Some(format!("{name} changed")),
                None => return Some(format!("{name} is new")),
                _ => {}
            }
        }
        let gone = earlier
            .iter()
            .find(|(name, _)| !self.parts.iter().any(|(now, _)| now == name));
        gone.map(|(name, _)| format!("{name} is no longer read"))
    }
}

/// The fingerprint of `desc` read from the files `sources` (the scene file
/// and its includes) with the sampling options `options` (seed, sampler, ...
/// as the caller spells them). Fails only if a file cannot be read.
pub fn fingerprint(
    desc: &SceneDescription,
    sources: &[PathBuf],
    options: &str,
) -> Result<Fingerprint> {
    fingerprint_with(desc, sources, options, &mut FileDigests::default())
}

/// The digests of the files a scene read, each taken once: a loaded scene
/// keeps them, so it renders again with other options without reading its
/// files again (they may be gone or changed since; the scene built from them
/// is what renders).
#[derive(Debug, Default)]
pub struct FileDigests(HashMap<PathBuf, u64>);

impl FileDigests {
    /// Records the digest of `path` from the BLAKE3 `hash` of its contents,
    /// taken by whoever read it (the parser), so it is not read again.
    pub fn insert_hash(&mut self, path: &Path, hash: &blake3::Hash) {
        self.0.insert(path.to_path_buf(), digest_of(*hash));
    }

    fn get(&mut self, path: &Path) -> Result<u64> {
        if let Some(digest) = self.0.get(path) {
            return Ok(*digest);
        }
        let digest = file_digest(path)?;
        self.0.insert(path.to_path_buf(), digest);
        Ok(digest)
    }
}

/// [`fingerprint`], with the file digests taken from (and added to) `digests`.
pub fn fingerprint_with(
    desc: &SceneDescription,
    sources: &[PathBuf],
    options: &str,
    digests: &mut FileDigests,
) -> Result<Fingerprint> {
    let inputs = desc.input_files();
    let mut parts = Vec::with_capacity(sources.len() + inputs.len() + 2);
    for source in sources {
        parts.push((
            format!("the scene file {}", source.display()),
            digests.get(source)?,
        ));
    }
    for input in &inputs {
        let name = format!("{} {}", input.kind.role(), input.path.display());
        // A file gone since the scene was read (a Python `Scene` renders
        // again later): named where the scene names it, as the build would.
        let digest = digests.get(&input.path).map_err(|e| match e {
            Error::File { message, .. } => {
                Error::scene(&input.location, format!("cannot read {name}: {message}"))
            }
            other => other,
        })?;
        parts.push((name, digest));
    }
    let (description, _) = encode_description(desc, &inputs);
    parts.push(("the scene".to_string(), description));
    parts.push((
        "the sampling options".to_string(),
        digest_of(blake3::hash(options.as_bytes())),
    ));
    let mut all = blake3::Hasher::new();
    all.update(&ENCODING_VERSION.to_le_bytes());
    all.update(&(parts.len() as u64).to_le_bytes());
    for (_, digest) in &parts {
        all.update(&digest.to_le_bytes());
    }
    Ok(Fingerprint {
        hash: digest_of(all.finalize()),
        parts,
    })
}

/// The first 64 bits of a BLAKE3 hash.
fn digest_of(hash: blake3::Hash) -> u64 {
    let bytes: [u8; 8] = hash.as_bytes()[..8]
        .try_into()
        .expect("a hash has 32 bytes");
    u64::from_le_bytes(bytes)
}

/// A file's contents hashed as they are read, never held whole.
fn file_digest(path: &Path) -> Result<u64> {
    let failed = |e: std::io::Error| Error::file(path.display(), crate::files::io_message(&e));
    let file = std::fs::File::open(path).map_err(failed)?;
    let mut hasher = blake3::Hasher::new();
    hasher.update_reader(file).map_err(failed)?;
    Ok(digest_of(hasher.finalize()))
}

/// The digest of the description's encoding and the number of objects the
/// encoder visited (each shared body once). `inputs` numbers the files.
fn encode_description(desc: &SceneDescription, inputs: &[InputFile]) -> (u64, u64) {
    let mut e = Encoder {
        hasher: blake3::Hasher::new(),
        buffer: Vec::with_capacity(BUFFER_BYTES),
        files: inputs
            .iter()
            .enumerate()
            .map(|(i, f)| (f.path.as_path(), i as u32))
            .collect(),
        bodies: HashMap::new(),
        visits: 0,
    };
    // Every field named, so a new one does not compile until it is encoded.
    let SceneDescription {
        camera,
        render,
        ambient,
        lights,
        surfaces,
        objects,
        atmosphere,
        animation,
        image,
        warnings: _,
    } = desc;
    e.u32(ENCODING_VERSION);
    camera.encode(&mut e);
    render.encode(&mut e);
    ambient.encode(&mut e);
    e.list(lights);
    e.list(surfaces);
    atmosphere.encode(&mut e);
    animation.encode(&mut e);
    image.encode(&mut e);
    e.objects(objects);
    let visits = e.visits;
    (digest_of(e.finish()), visits)
}

const BUFFER_BYTES: usize = 1 << 16;

/// A field-less enum's byte in the encoding, written out per variant: a
/// cast (`as u8`) would follow declaration order, so reordering the enum
/// would silently change every fingerprint. A new variant takes a new number.
trait Tag {
    fn tag(&self) -> u8;
}

impl Tag for CsgOperation {
    fn tag(&self) -> u8 {
        match self {
            CsgOperation::Union => 0,
            CsgOperation::Intersection => 1,
            CsgOperation::Difference => 2,
        }
    }
}

impl Tag for TextureFilter {
    fn tag(&self) -> u8 {
        match self {
            TextureFilter::Nearest => 0,
            TextureFilter::Bilinear => 1,
            TextureFilter::Trilinear => 2,
            TextureFilter::Ewa => 3,
        }
    }
}

impl Tag for BinaryOp {
    fn tag(&self) -> u8 {
        match self {
            BinaryOp::Add => 0,
            BinaryOp::Subtract => 1,
            BinaryOp::Multiply => 2,
            BinaryOp::Divide => 3,
            BinaryOp::Remainder => 4,
            BinaryOp::Power => 5,
        }
    }
}

impl Tag for Function {
    fn tag(&self) -> u8 {
        match self {
            Function::Sin => 0,
            Function::Cos => 1,
            Function::Tan => 2,
            Function::Asin => 3,
            Function::Acos => 4,
            Function::Atan => 5,
            Function::Sqrt => 6,
        }
    }
}

impl Tag for SurfaceComponent {
    fn tag(&self) -> u8 {
        match self {
            SurfaceComponent::Ambient => 0,
            SurfaceComponent::Diffuse => 1,
            SurfaceComponent::Specular => 2,
            SurfaceComponent::Specpow => 3,
            SurfaceComponent::Reflect => 4,
            SurfaceComponent::Transp => 5,
            SurfaceComponent::Body => 6,
            SurfaceComponent::Index => 7,
            SurfaceComponent::Bump => 8,
        }
    }
}

impl Tag for TextureMode {
    fn tag(&self) -> u8 {
        match self {
            TextureMode::Modulate => 0,
            TextureMode::Replace => 1,
        }
    }
}

/// Writes the encoding into the hash, a buffer at a time.
struct Encoder<'a> {
    hasher: blake3::Hasher,
    buffer: Vec<u8>,
    /// Each input file's number.
    files: HashMap<&'a Path, u32>,
    /// Each named object's body encoded so far, by identity, and its number.
    bodies: HashMap<*const ObjectDesc, u32>,
    /// Objects encoded.
    visits: u64,
}

impl<'a> Encoder<'a> {
    fn bytes(&mut self, bytes: &[u8]) {
        if self.buffer.len() + bytes.len() > BUFFER_BYTES {
            self.hasher.update(&self.buffer);
            self.buffer.clear();
        }
        self.buffer.extend_from_slice(bytes);
    }

    fn finish(mut self) -> blake3::Hash {
        self.hasher.update(&self.buffer);
        self.hasher.finalize()
    }

    fn u8(&mut self, v: u8) {
        self.bytes(&[v]);
    }

    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }

    fn len(&mut self, n: usize) {
        self.bytes(&(n as u64).to_le_bytes());
    }

    fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }

    fn f64(&mut self, v: f64) {
        self.bytes(&v.to_bits().to_le_bytes());
    }

    fn bool(&mut self, v: bool) {
        self.u8(u8::from(v));
    }

    fn str(&mut self, s: &str) {
        self.len(s.len());
        self.bytes(s.as_bytes());
    }

    fn option<T>(&mut self, value: &Option<T>, encode: impl FnOnce(&mut Self, &T)) {
        match value {
            None => self.u8(0),
            Some(v) => {
                self.u8(1);
                encode(self, v);
            }
        }
    }

    /// A counted array of 32-bit words (mesh arrays, as their bits).
    fn words(&mut self, words: impl ExactSizeIterator<Item = u32>) {
        self.len(words.len());
        for word in words {
            self.u32(word);
        }
    }

    fn list<T: Encode>(&mut self, items: &[T]) {
        self.len(items.len());
        for item in items {
            item.encode(self);
        }
    }

    /// A file the scene reads, by its number: its contents are hashed apart.
    fn file(&mut self, path: &Path) {
        let number = self.files.get(path).copied().unwrap_or(u32::MAX);
        self.u32(number);
    }

    /// The object tree in preorder, each list prefixed by its length, with an
    /// explicit stack so no nesting overflows it.
    fn objects(&mut self, objects: &'a [ObjectDesc]) {
        self.len(objects.len());
        let mut pending: Vec<&'a ObjectDesc> = objects.iter().rev().collect();
        while let Some(object) = pending.pop() {
            self.visits += 1;
            let ObjectDesc {
                shape,
                surface,
                textures,
                transform,
                motion,
                texture_transforms,
                texture_motions,
                // Rayshade's double-precision form of `transform` and
                // `texture_transforms`, read from the same numbers.
                turns: _,
                location: _,
            } = object;
            self.option(surface, |e, id| e.u32(id.0));
            self.list(textures);
            transform.encode(self);
            self.option(motion, |e, m| m.encode(e));
            self.list(texture_transforms);
            self.len(texture_motions.len());
            for motion in texture_motions {
                self.option(motion, |e, m| m.encode(e));
            }
            match shape {
                ShapeDesc::List { children, grid } => {
                    self.u8(100);
                    self.option(grid, |e, counts| counts.iter().for_each(|&n| e.u32(n)));
                    self.len(children.len());
                    pending.extend(children.iter().rev());
                }
                ShapeDesc::Csg {
                    operation,
                    children,
                } => {
                    self.u8(101);
                    self.u8(operation.tag());
                    self.len(children.len());
                    pending.extend(children.iter().rev());
                }
                ShapeDesc::Instance { name, object: body } => {
                    self.u8(102);
                    self.str(name);
                    let next = self.bodies.len() as u32;
                    match self.bodies.get(&Arc::as_ptr(body)) {
                        Some(&known) => {
                            self.u8(0);
                            self.u32(known);
                        }
                        None => {
                            self.bodies.insert(Arc::as_ptr(body), next);
                            self.u8(1);
                            pending.push(body);
                        }
                    }
                }
                primitive => primitive.encode(self),
            }
        }
    }
}

/// The canonical encoding of one value.
trait Encode {
    fn encode(&self, e: &mut Encoder);
}

impl Encode for Vec2 {
    fn encode(&self, e: &mut Encoder) {
        e.f32(self.x);
        e.f32(self.y);
    }
}

impl Encode for Vec3 {
    fn encode(&self, e: &mut Encoder) {
        e.f32(self.x);
        e.f32(self.y);
        e.f32(self.z);
    }
}

impl Encode for Transform {
    fn encode(&self, e: &mut Encoder) {
        let Transform { rows, translation } = self;
        for row in rows {
            row.encode(e);
        }
        translation.encode(e);
    }
}

impl<T: Encode, const N: usize> Encode for [T; N] {
    fn encode(&self, e: &mut Encoder) {
        for item in self {
            item.encode(e);
        }
    }
}

impl Encode for CameraDesc {
    fn encode(&self, e: &mut Encoder) {
        let CameraDesc {
            eye,
            look,
            up,
            hfov,
            vfov,
            aperture,
            focal_dist,
        } = self;
        eye.encode(e);
        look.encode(e);
        up.encode(e);
        e.f32(*hfov);
        e.option(vfov, |e, v| e.f32(*v));
        e.f32(*aperture);
        e.option(focal_dist, |e, v| e.f32(*v));
    }
}

impl Encode for RenderSettings {
    fn encode(&self, e: &mut Encoder) {
        let RenderSettings {
            width,
            height,
            samples,
            jitter,
            background,
            max_depth,
            cutoff,
            outfile: _,
        } = self;
        e.u32(*width);
        e.u32(*height);
        e.u32(*samples);
        e.bool(*jitter);
        background.encode(e);
        e.u32(*max_depth);
        cutoff.encode(e);
    }
}

impl Encode for LightDesc {
    fn encode(&self, e: &mut Encoder) {
        let LightDesc {
            color,
            kind,
            casts_shadows,
            location: _,
        } = self;
        color.encode(e);
        e.bool(*casts_shadows);
        match kind {
            LightKind::Point { position } => {
                e.u8(0);
                position.encode(e);
            }
            LightKind::Directional { direction } => {
                e.u8(1);
                direction.encode(e);
            }
            LightKind::Extended { position, radius } => {
                e.u8(2);
                position.encode(e);
                e.f32(*radius);
            }
            LightKind::Spot {
                position,
                target,
                exponent,
                cone,
            } => {
                e.u8(3);
                position.encode(e);
                target.encode(e);
                e.f32(*exponent);
                e.option(cone, |e, (inner, outer)| {
                    e.f32(*inner);
                    e.f32(*outer);
                });
            }
            LightKind::Area {
                corner,
                u_edge,
                u_samples,
                v_edge,
                v_samples,
            } => {
                e.u8(4);
                corner.encode(e);
                u_edge.encode(e);
                e.u32(*u_samples);
                v_edge.encode(e);
                e.u32(*v_samples);
            }
        }
    }
}

impl Encode for NamedSurface {
    fn encode(&self, e: &mut Encoder) {
        let NamedSurface {
            name,
            surface,
            location: _,
        } = self;
        e.option(name, |e, n| e.str(n));
        let Surface {
            ambient,
            diffuse,
            specular,
            specpow,
            reflect,
            transp,
            body,
            index,
            translucency,
            translu_color,
            translu_exponent,
            statten,
            noshadow,
            glossy,
            frosted,
        } = surface;
        ambient.encode(e);
        diffuse.encode(e);
        specular.encode(e);
        e.f32(*specpow);
        e.f32(*reflect);
        e.f32(*transp);
        body.encode(e);
        e.f32(*index);
        e.f32(*translucency);
        translu_color.encode(e);
        e.f32(*translu_exponent);
        e.f32(*statten);
        e.bool(*noshadow);
        e.option(glossy, |e, g| e.option(g, |e, v| e.f32(*v)));
        e.option(frosted, |e, v| e.f32(*v));
    }
}

impl Encode for AtmosphereDesc {
    fn encode(&self, e: &mut Encoder) {
        let AtmosphereDesc { index, effects } = self;
        e.f32(*index);
        e.list(effects);
    }
}

impl Encode for AtmosphereEffect {
    fn encode(&self, e: &mut Encoder) {
        match self {
            AtmosphereEffect::Fog { color, thinness } => {
                e.u8(0);
                color.encode(e);
                thinness.encode(e);
            }
            AtmosphereEffect::Mist {
                color,
                thinness,
                zero,
                scale,
            } => {
                e.u8(1);
                color.encode(e);
                thinness.encode(e);
                e.f32(*zero);
                e.f32(*scale);
            }
            AtmosphereEffect::Fogdeck {
                altitude,
                offset,
                scale,
                chaos_scale,
                octaves,
                color,
                thinness,
            } => {
                e.u8(2);
                e.f32(*altitude);
                e.f32(*offset);
                scale.encode(e);
                e.f32(*chaos_scale);
                e.u32(*octaves);
                color.encode(e);
                thinness.encode(e);
            }
        }
    }
}

impl Encode for AnimationSettings {
    fn encode(&self, e: &mut Encoder) {
        let AnimationSettings {
            frames,
            first_frame,
            start_time,
            frame_length,
            shutter,
        } = self;
        e.u32(*frames);
        e.u32(*first_frame);
        e.f32(*start_time);
        e.f32(*frame_length);
        e.f32(*shutter);
    }
}

impl Encode for ImageOptions {
    fn encode(&self, e: &mut Encoder) {
        let ImageOptions {
            window,
            window_location: _,
            outfile_location: _,
            crop,
            eyesep,
            contrast,
            shadow_transparency,
            verbose: _,
            quiet: _,
            texture_filter,
            filter,
        } = self;
        e.option(window, |e, w| w.iter().for_each(|v| e.u32(*v)));
        e.option(crop, |e, c| c.iter().for_each(|v| e.f32(*v)));
        e.option(eyesep, |e, v| e.f32(*v));
        e.option(contrast, |e, c| c.encode(e));
        e.bool(*shadow_transparency);
        e.u8(texture_filter.tag());
        e.option(filter, |e, f| {
            let PixelFilterDesc { gaussian, width } = f;
            e.bool(*gaussian);
            e.option(width, |e, v| e.f32(*v));
        });
    }
}

impl Encode for AnimatedTransform {
    fn encode(&self, e: &mut Encoder) {
        e.list(&self.steps);
    }
}

impl Encode for TransformStep {
    fn encode(&self, e: &mut Encoder) {
        match self {
            TransformStep::Fixed(t) => {
                e.u8(0);
                t.encode(e);
            }
            TransformStep::Translate(args) => {
                e.u8(1);
                args.encode(e);
            }
            TransformStep::Scale(args) => {
                e.u8(2);
                args.encode(e);
            }
            TransformStep::Rotate(args) => {
                e.u8(3);
                args.encode(e);
            }
            TransformStep::Matrix(args) => {
                e.u8(4);
                args.encode(e);
            }
        }
    }
}

impl Encode for TimeExpr {
    /// Recursive: the parser folds constants, and expressions are short.
    fn encode(&self, e: &mut Encoder) {
        match self {
            TimeExpr::Constant(v) => {
                e.u8(0);
                e.f64(*v);
            }
            TimeExpr::Time => e.u8(1),
            TimeExpr::Frame => e.u8(2),
            TimeExpr::Negate(x) => {
                e.u8(3);
                x.encode(e);
            }
            TimeExpr::Binary(op, a, b) => {
                e.u8(4);
                e.u8(op.tag());
                a.encode(e);
                b.encode(e);
            }
            TimeExpr::Call(function, x) => {
                e.u8(5);
                e.u8(function.tag());
                x.encode(e);
            }
            TimeExpr::Hypot(a, b) => {
                e.u8(6);
                a.encode(e);
                b.encode(e);
            }
            TimeExpr::Linear(args) => {
                e.u8(7);
                args.encode(e);
            }
        }
    }
}

impl Encode for TextureDesc {
    fn encode(&self, e: &mut Encoder) {
        let TextureDesc { kind, location: _ } = self;
        match kind {
            TextureKind::Image(image) => {
                e.u8(0);
                let ImageTextureDesc {
                    file,
                    component,
                    range,
                    smooth,
                    textsurf,
                    tile,
                    mapping,
                    mode,
                } = image;
                e.file(file);
                e.option(component, |e, c| e.u8(c.tag()));
                e.f32(range.0);
                e.f32(range.1);
                e.bool(*smooth);
                e.option(textsurf, |e, id| e.u32(id.0));
                e.f32(tile.0);
                e.f32(tile.1);
                mapping.encode(e);
                e.u8(mode.tag());
            }
            TextureKind::Brick {
                mortar,
                brick_width,
                brick_height,
                mortar_width,
                mapping,
            } => {
                e.u8(1);
                e.u32(mortar.0);
                e.f32(*brick_width);
                e.f32(*brick_height);
                e.f32(*mortar_width);
                mapping.encode(e);
            }
            TextureKind::Checker { surface } => {
                e.u8(2);
                e.u32(surface.0);
            }
            TextureKind::Blotch { mix, surface } => {
                e.u8(3);
                e.f32(*mix);
                e.u32(surface.0);
            }
            TextureKind::Bump { scale } => {
                e.u8(4);
                e.f32(*scale);
            }
            TextureKind::Marble { colormap } => {
                e.u8(5);
                e.option(colormap, |e, path| e.file(path));
            }
            TextureKind::Fbm {
                offset,
                scale,
                h,
                lambda,
                octaves,
                threshold,
                colormap,
            } => {
                e.u8(6);
                [*offset, *scale, *h, *lambda]
                    .iter()
                    .for_each(|v| e.f32(*v));
                e.u32(*octaves);
                e.f32(*threshold);
                e.option(colormap, |e, path| e.file(path));
            }
            TextureKind::FbmBump {
                offset,
                scale,
                h,
                lambda,
                octaves,
            } => {
                e.u8(7);
                [*offset, *scale, *h, *lambda]
                    .iter()
                    .for_each(|v| e.f32(*v));
                e.u32(*octaves);
            }
            TextureKind::Wood => e.u8(8),
            TextureKind::Gloss { glossiness } => {
                e.u8(9);
                e.f32(*glossiness);
            }
            TextureKind::Cloud {
                scale,
                h,
                lambda,
                octaves,
                cthresh,
                lthresh,
                transcale,
            } => {
                e.u8(10);
                [*scale, *h, *lambda].iter().for_each(|v| e.f32(*v));
                e.u32(*octaves);
                [*cthresh, *lthresh, *transcale]
                    .iter()
                    .for_each(|v| e.f32(*v));
            }
            TextureKind::Sky {
                scale,
                h,
                lambda,
                octaves,
                cthresh,
                lthresh,
            } => {
                e.u8(11);
                [*scale, *h, *lambda].iter().for_each(|v| e.f32(*v));
                e.u32(*octaves);
                [*cthresh, *lthresh].iter().for_each(|v| e.f32(*v));
            }
            TextureKind::Stripe {
                surface,
                width,
                bump,
                mapping,
            } => {
                e.u8(12);
                e.u32(surface.0);
                e.f32(*width);
                e.f32(*bump);
                mapping.encode(e);
            }
            TextureKind::Mount {
                colormap,
                turbulence,
                slope,
            } => {
                e.u8(13);
                e.file(colormap);
                e.f32(*turbulence);
                e.f32(*slope);
            }
            TextureKind::Windy {
                scale,
                wind_scale,
                chaos_scale,
                bump_scale,
                octaves,
                t_scale,
                h_scale,
                offset,
            } => {
                e.u8(14);
                [*scale, *wind_scale, *chaos_scale, *bump_scale]
                    .iter()
                    .for_each(|v| e.f32(*v));
                e.u32(*octaves);
                [*t_scale, *h_scale, *offset].iter().for_each(|v| e.f32(*v));
            }
        }
    }
}

impl Encode for Mapping {
    fn encode(&self, e: &mut Encoder) {
        let (tag, axes) = match self {
            Mapping::Uv => (0, None),
            Mapping::Spherical { origin, up, u_axis } => (1, Some([origin, up, u_axis])),
            Mapping::Cylindrical { origin, up, u_axis } => (2, Some([origin, up, u_axis])),
            Mapping::Planar {
                origin,
                v_axis,
                u_axis,
            } => (3, Some([origin, v_axis, u_axis])),
        };
        e.u8(tag);
        if let Some(axes) = axes {
            axes.iter().for_each(|v| v.encode(e));
        }
    }
}

impl Encode for Metaball {
    fn encode(&self, e: &mut Encoder) {
        let Metaball {
            strength,
            radius,
            center,
        } = self;
        e.f32(*strength);
        e.f32(*radius);
        center.encode(e);
    }
}

impl Encode for ShapeDesc {
    /// A primitive; aggregates and instances are [`Encoder::objects`]'s.
    fn encode(&self, e: &mut Encoder) {
        match self {
            ShapeDesc::Sphere { center, radius } => {
                e.u8(0);
                center.encode(e);
                e.f32(*radius);
            }
            ShapeDesc::Triangle {
                vertices,
                normals,
                uvs,
            } => {
                e.u8(1);
                vertices.encode(e);
                e.option(normals, |e, n| n.encode(e));
                e.option(uvs, |e, uv| uv.encode(e));
            }
            ShapeDesc::Polygon { vertices } => {
                e.u8(2);
                e.list(vertices);
            }
            ShapeDesc::Plane { point, normal } => {
                e.u8(3);
                point.encode(e);
                normal.encode(e);
            }
            ShapeDesc::Disc {
                center,
                normal,
                radius,
            } => {
                e.u8(4);
                center.encode(e);
                normal.encode(e);
                e.f32(*radius);
            }
            ShapeDesc::Box { corner_a, corner_b } => {
                e.u8(5);
                corner_a.encode(e);
                corner_b.encode(e);
            }
            ShapeDesc::Cylinder {
                radius,
                bottom,
                top,
            } => {
                e.u8(6);
                e.f32(*radius);
                bottom.encode(e);
                top.encode(e);
            }
            ShapeDesc::Cone {
                base_radius,
                base,
                apex_radius,
                apex,
            } => {
                e.u8(7);
                e.f32(*base_radius);
                base.encode(e);
                e.f32(*apex_radius);
                apex.encode(e);
            }
            ShapeDesc::Torus {
                swept_radius,
                tube_radius,
                center,
                up,
            } => {
                e.u8(8);
                e.f32(*swept_radius);
                e.f32(*tube_radius);
                center.encode(e);
                up.encode(e);
            }
            ShapeDesc::Blob {
                threshold,
                metaballs,
            } => {
                e.u8(9);
                e.f32(*threshold);
                e.list(metaballs);
            }
            ShapeDesc::Heightfield { path } => {
                e.u8(10);
                e.file(path);
            }
            ShapeDesc::Mesh { path } => {
                e.u8(11);
                e.file(path);
            }
            ShapeDesc::TriangleList(list) => {
                // The arrays, not the places: a location is not part of the image.
                let mesh = &list.mesh;
                e.u8(12);
                e.words(mesh.positions.as_flattened().iter().map(|v| v.to_bits()));
                e.words(mesh.normals.as_flattened().iter().map(|v| v.to_bits()));
                e.words(mesh.uvs.as_flattened().iter().map(|v| v.to_bits()));
                e.words(mesh.colors.as_flattened().iter().map(|v| v.to_bits()));
                e.words(mesh.triangles.as_flattened().iter().copied());
            }
            ShapeDesc::List { .. } | ShapeDesc::Csg { .. } | ShapeDesc::Instance { .. } => {
                unreachable!("aggregates are encoded by Encoder::objects")
            }
        }
    }
}

#[cfg(test)]
mod tests;
