//! The plain-data description of a scene: what a front end (the Rayshade parser,
//! or a program using the library) produces, and what [`super::build`] turns into
//! a render-ready [`super::Scene`]. Nothing here knows about syntax or about BVHs.
//!
//! Coordinates are world space. File names are already resolved against the
//! folder of the scene file that named them.

use std::path::PathBuf;
use std::sync::Arc;

use crate::error::SourceLocation;
use crate::geometry::mesh::MeshData;
pub use crate::math::Transform;
use crate::math::{Color, RayshadeTrans, Vec2, Vec3};
pub use crate::scene::animation::{AnimatedTransform, AnimationSettings};

#[derive(Clone, Debug)]
pub struct SceneDescription {
    pub camera: CameraDesc,
    pub render: RenderSettings,
    /// Rayshade's `light I ambient`: the colour that multiplies every surface's
    /// ambient coefficient. Default white.
    pub ambient: Color,
    /// With no lights at all, Rayshade adds one directional light; the builder
    /// does that, so this list holds only what the file said.
    pub lights: Vec<LightDesc>,
    /// Every surface, named or inline, indexed by [`SurfaceId`].
    pub surfaces: Vec<NamedSurface>,
    /// The objects of the world, in file order.
    pub objects: Vec<ObjectDesc>,
    /// Rayshade's `atmosphere [INDEX] EFFECT...`: the medium rays start in.
    pub atmosphere: AtmosphereDesc,
    /// `frames`, `starttime`, `framelength`, `shutter`.
    pub animation: AnimationSettings,
    /// `window`, `crop`, `eyesep`, `contrast`, `shadowtransp`, `report`.
    pub image: ImageOptions,
    /// What the front end read but does not honour fully: for the caller to print.
    pub warnings: Vec<crate::error::Warning>,
}

/// Rayshade's options about which pixels to render and how to report, that
/// the command line may override (`-W`, `-X`, `-l`/`-r`, `-v`, `-q`).
#[derive(Clone, Debug, PartialEq)]
pub struct ImageOptions {
    /// `window XMIN XMAX YMIN YMAX`: render only these pixels, bounds
    /// included, y counted from the top row as in Rayshade 4.0.6.
    pub window: Option<[u32; 4]>,
    /// Where the `window` statement is, to blame when it is not inside the image.
    pub window_location: Option<SourceLocation>,
    /// Where the `outfile` statement names its file, to blame when the name
    /// lies outside the scene's folder.
    pub outfile_location: Option<SourceLocation>,
    /// `crop LEFT RIGHT BOTTOM TOP`: fractions of the window to render.
    pub crop: Option<[f32; 4]>,
    /// `eyesep D`: the distance between the eyes of a stereo pair (`-l`/`-r`).
    pub eyesep: Option<f32>,
    /// `contrast R G B`: Rayshade's adaptive refinement threshold.
    pub contrast: Option<Color>,
    /// Whether shadow rays pass through transparent objects (attenuated);
    /// Rayshade's default, toggled by each `shadowtransp`.
    pub shadow_transparency: bool,
    /// `report verbose`: print the scene's statistics.
    pub verbose: bool,
    /// `report quiet`: no progress reports.
    pub quiet: bool,
    /// How image and procedural textures are filtered (`--texture-filter`).
    pub texture_filter: TextureFilter,
    /// `filter box|gauss [WIDTH]`: the pixel filter; `None`, Rayshade's
    /// default, is the one-pixel box.
    pub filter: Option<PixelFilterDesc>,
}

/// A pixel filter as the scene names it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelFilterDesc {
    /// Rayshade's Gaussian (`gauss`), else its box.
    pub gaussian: bool,
    /// The support in pixels, edge to edge; `None`: the filter's default.
    pub width: Option<f32>,
}

/// How textures are filtered by the ray footprint. Rayshade's `smooth` keeps
/// its meaning under every filter: an unsmoothed image magnifies nearest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum TextureFilter {
    /// The texel under the point; procedural textures point-sampled.
    Nearest,
    /// Bilinear on the full-resolution image (nearest if not `smooth`), no
    /// mip-map; procedural textures point-sampled.
    Bilinear,
    /// Mip-mapped by the isotropic footprint (its longest extent). The
    /// default: with N×N supersampling each sample's footprint is 1/N of a
    /// pixel, so the samples themselves resolve what EWA adds, and EWA cost
    /// +68% render time on model1-spec30.
    #[default]
    Trilinear,
    /// Elliptical weighted average over the anisotropic footprint.
    Ewa,
}

impl TextureFilter {
    /// The filter when none is asked for: [`TextureFilter::Trilinear`] for
    /// jittered samples, where the footprint smooths what the jitter would
    /// leave as noise; under `nojitter` Rayshade's own lookups
    /// ([`TextureFilter::Bilinear`]: procedural textures point-sampled), since
    /// then stochray traces Rayshade's very rays and the image is Rayshade's
    /// (a `sample 2 nojitter` checker floor: 31.0 dB from Rayshade's image
    /// with trilinear, 57.9 dB point-sampled).
    pub fn default_for(jitter: bool) -> TextureFilter {
        if jitter {
            TextureFilter::Trilinear
        } else {
            TextureFilter::Bilinear
        }
    }
}

impl Default for ImageOptions {
    fn default() -> ImageOptions {
        ImageOptions {
            window: None,
            window_location: None,
            outfile_location: None,
            crop: None,
            eyesep: None,
            contrast: None,
            shadow_transparency: true,
            verbose: false,
            quiet: false,
            texture_filter: TextureFilter::default(),
            filter: None,
        }
    }
}

impl Default for SceneDescription {
    fn default() -> SceneDescription {
        SceneDescription {
            camera: CameraDesc::default(),
            render: RenderSettings::default(),
            ambient: Color::ONE,
            lights: Vec::new(),
            surfaces: Vec::new(),
            objects: Vec::new(),
            atmosphere: AtmosphereDesc::default(),
            animation: AnimationSettings::default(),
            image: ImageOptions::default(),
            warnings: Vec::new(),
        }
    }
}

/// The top medium ("air"): its index of refraction and the effects applied to
/// rays travelling in it. The last `atmosphere` statement's effects replace
/// earlier ones, as in Rayshade.
#[derive(Clone, Debug, PartialEq)]
pub struct AtmosphereDesc {
    pub index: f32,
    /// In file order; Rayshade applies them last first.
    pub effects: Vec<AtmosphereEffect>,
}

impl Default for AtmosphereDesc {
    fn default() -> AtmosphereDesc {
        AtmosphereDesc {
            index: 1.0,
            effects: Vec::new(),
        }
    }
}

/// One atmospheric effect (Rayshade's `EffectType`). A thinness is the
/// distance over which a channel's transmission halves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AtmosphereEffect {
    /// `fog R G B THINR THING THINB`: uniform fog.
    Fog { color: Color, thinness: Color },
    /// `mist R G B THINR THING THINB ZERO SCALE`: fog of density
    /// `exp(ZERO − z / SCALE)`, thick low down.
    Mist {
        color: Color,
        thinness: Color,
        zero: f32,
        scale: f32,
    },
    /// `fogdeck ALT OFFSET SX SY SZ CHAOSSCALE OCTAVES R G B THINR THING THINB`:
    /// fog beyond the plane `z = ALT`, its thinness divided by
    /// `OFFSET + CHAOSSCALE × Σ|noise|` at the crossing point (scaled by S).
    Fogdeck {
        altitude: f32,
        offset: f32,
        scale: Vec3,
        chaos_scale: f32,
        octaves: u32,
        color: Color,
        thinness: Color,
    },
}

impl SceneDescription {
    /// Adds a surface and returns its id.
    pub fn add_surface(&mut self, surface: NamedSurface) -> SurfaceId {
        self.surfaces.push(surface);
        SurfaceId(self.surfaces.len() as u32 - 1)
    }

    pub fn surface(&self, id: SurfaceId) -> &Surface {
        &self.surfaces[id.0 as usize].surface
    }

    /// Adds a named surface (a scene built in code) and returns its id.
    pub fn add_named_surface(&mut self, name: &str, surface: Surface) -> SurfaceId {
        self.add_surface(NamedSurface {
            name: Some(name.to_string()),
            surface,
            location: SourceLocation::in_code(),
        })
    }

    /// Adds a light that casts shadows (a scene built in code).
    pub fn add_light(&mut self, color: Color, kind: LightKind) {
        self.lights.push(LightDesc {
            color,
            kind,
            casts_shadows: true,
            location: SourceLocation::in_code(),
        });
    }

    /// Adds an object to the world.
    pub fn add_object(&mut self, object: ObjectDesc) {
        self.objects.push(object);
    }

    /// Every file the builder will read: image textures, colour maps and
    /// height fields, each once, in the order first named. A named object's
    /// body is visited once however often it is instanced, and without
    /// recursion, so deep chains of instances cost no stack.
    pub fn input_files(&self) -> Vec<InputFile> {
        let mut files: Vec<InputFile> = Vec::new();
        let mut add = |kind: InputKind, path: &PathBuf, location: &SourceLocation| {
            if !files.iter().any(|f| f.path == *path) {
                files.push(InputFile {
                    kind,
                    path: path.clone(),
                    location: location.clone(),
                });
            }
        };
        let mut visited = std::collections::HashSet::new();
        let mut pending: Vec<&ObjectDesc> = self.objects.iter().rev().collect();
        while let Some(object) = pending.pop() {
            for texture in &object.textures {
                let at = &texture.location;
                match &texture.kind {
                    TextureKind::Image(image) => add(InputKind::Image, &image.file, at),
                    TextureKind::Marble {
                        colormap: Some(map),
                    }
                    | TextureKind::Fbm {
                        colormap: Some(map),
                        ..
                    }
                    | TextureKind::Mount { colormap: map, .. } => add(InputKind::ColorMap, map, at),
                    _ => {}
                }
            }
            match &object.shape {
                ShapeDesc::Heightfield { path } => {
                    add(InputKind::Heightfield, path, &object.location)
                }
                ShapeDesc::Mesh { path } => add(InputKind::Mesh, path, &object.location),
                ShapeDesc::List { children, .. } | ShapeDesc::Csg { children, .. } => {
                    pending.extend(children.iter().rev());
                }
                ShapeDesc::Instance { object: body, .. } if visited.insert(Arc::as_ptr(body)) => {
                    pending.push(body);
                }
                _ => {}
            }
        }
        files
    }
}

/// A file a scene names: what [`SceneDescription::input_files`] lists.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputFile {
    pub kind: InputKind,
    pub path: PathBuf,
    /// Where the scene first names it.
    pub location: SourceLocation,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// An image texture.
    Image,
    /// The colour map of `marble` or `fbm`.
    ColorMap,
    Heightfield,
    Mesh,
}

impl InputKind {
    /// What the file is, for messages: "the image texture".
    pub fn role(self) -> &'static str {
        match self {
            InputKind::Image => "the image texture",
            InputKind::ColorMap => "the colour map",
            InputKind::Heightfield => "the height field",
            InputKind::Mesh => "the mesh",
        }
    }
}

/// Index into [`SceneDescription::surfaces`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SurfaceId(pub u32);

#[derive(Clone, Debug)]
pub struct NamedSurface {
    /// `None` for an inline surface.
    pub name: Option<String>,
    pub surface: Surface,
    pub location: SourceLocation,
}

/// Rayshade's default Phong exponent for `specpow` and `translu`'s exponent.
pub const DEFAULT_PHONG_EXPONENT: f32 = 15.0;

/// A surface's coefficients (User's Guide ch. 5) and stochray's `glossy` and
/// `frosted`: what the shading model reads at a hit.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    pub ambient: Color,
    pub diffuse: Color,
    pub specular: Color,
    /// Phong exponent of the specular highlight (`specpow`).
    pub specpow: f32,
    /// Fraction of `specular` that is mirror-reflected (`reflect`).
    pub reflect: f32,
    /// Fraction of light transmitted by refraction (`transp`).
    pub transp: f32,
    /// Filter colour of transmitted light (`body`).
    pub body: Color,
    /// Index of refraction (`index`).
    pub index: f32,
    /// Fraction of light from behind the surface that is diffusely transmitted.
    pub translucency: f32,
    /// Diffuse colour for light from behind the surface (`translu`'s colour).
    pub translu_color: Color,
    /// Phong exponent for light from behind the surface (`translu`'s exponent).
    pub translu_exponent: f32,
    /// Transmission per unit distance inside the body (`extinct`): light that
    /// travels `d` inside is scaled by `statten^d` (1 = no attenuation).
    pub statten: f32,
    /// `noshadow`: points on this surface are never in shadow (no shadow rays are cast from it).
    pub noshadow: bool,
    /// `glossy [E]`: reflected rays follow a Phong lobe of this exponent about the
    /// mirror direction. `Some(None)` means "use `specpow`".
    pub glossy: Option<Option<f32>>,
    /// `frosted E`: refracted rays follow a Phong lobe of this exponent about the
    /// refracted direction.
    pub frosted: Option<f32>,
}

impl Default for Surface {
    /// Rayshade's `SurfaceCreate`: everything black and zero, except a white body,
    /// index 1, no attenuation and the default exponents.
    fn default() -> Surface {
        Surface {
            ambient: Color::ZERO,
            diffuse: Color::ZERO,
            specular: Color::ZERO,
            specpow: DEFAULT_PHONG_EXPONENT,
            reflect: 0.0,
            transp: 0.0,
            body: Color::ONE,
            index: 1.0,
            translucency: 0.0,
            translu_color: Color::ZERO,
            translu_exponent: DEFAULT_PHONG_EXPONENT,
            statten: 1.0,
            noshadow: false,
            glossy: None,
            frosted: None,
        }
    }
}

/// Every field of a [`Surface`] as bits: two surfaces with the same key shade
/// alike, so programs that write a surface per object (Fractint's
/// `applysurf` before each triangle) can share one. Bits rather than values:
/// `-0.0` and `0.0` stay apart, which only loses a share.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct SurfaceKey([u32; 27]);

impl SurfaceKey {
    /// The words folded into one (FxHash's multiply and rotate): a map keyed
    /// by this holds 8 bytes a surface instead of 108, and SipHash over 108
    /// bytes a lookup would cost more than the rest of a surface's parsing.
    /// Two keys may share a fold; a map keyed by it checks the surface found.
    pub fn folded(&self) -> u64 {
        self.0.iter().fold(0u64, |h, &word| {
            (h.rotate_left(5) ^ u64::from(word)).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95)
        })
    }
}

impl Surface {
    pub fn key(&self) -> SurfaceKey {
        let colors = [
            self.ambient,
            self.diffuse,
            self.specular,
            self.body,
            self.translu_color,
        ];
        let mut bits = [0u32; 27];
        for (out, color) in bits.chunks_mut(3).zip(colors) {
            out.copy_from_slice(&[color.x.to_bits(), color.y.to_bits(), color.z.to_bits()]);
        }
        let glossy = match self.glossy {
            None => [0, 0],
            Some(None) => [1, 0],
            Some(Some(exponent)) => [2, exponent.to_bits()],
        };
        let frosted = self.frosted.map_or([0, 0], |v| [1, v.to_bits()]);
        bits[15..].copy_from_slice(&[
            self.specpow.to_bits(),
            self.reflect.to_bits(),
            self.transp.to_bits(),
            self.index.to_bits(),
            self.translucency.to_bits(),
            self.translu_exponent.to_bits(),
            self.statten.to_bits(),
            u32::from(self.noshadow),
            glossy[0],
            glossy[1],
            frosted[0],
            frosted[1],
        ]);
        SurfaceKey(bits)
    }
}

/// Rayshade's viewing parameters (User's Guide ch. 3).
#[derive(Clone, Debug, PartialEq)]
pub struct CameraDesc {
    pub eye: Vec3,
    pub look: Vec3,
    pub up: Vec3,
    /// Horizontal field of view in degrees.
    pub hfov: f32,
    /// Vertical field of view in degrees; `None` derives it from the aspect ratio.
    pub vfov: Option<f32>,
    /// Rayshade's `aperture`: half the side of its square lens; 0 is a pinhole.
    pub aperture: f32,
    /// Distance to the plane in focus; `None` means the distance from eye to look point.
    pub focal_dist: Option<f32>,
}

impl Default for CameraDesc {
    fn default() -> CameraDesc {
        CameraDesc {
            eye: Vec3::new(0.0, -10.0, 0.0),
            look: Vec3::ZERO,
            up: Vec3::Z,
            hfov: 45.0,
            vfov: None,
            aperture: 0.0,
            focal_dist: None,
        }
    }
}

/// Render options that a scene file may set and the command line may override.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// N of Rayshade's `samples N`: N×N samples per pixel.
    pub samples: u32,
    /// `jitter` (default) or `nojitter`: whether samples are jittered in their strata.
    pub jitter: bool,
    pub background: Color,
    pub max_depth: u32,
    /// Rays whose contribution falls below this in every channel are not traced.
    pub cutoff: Color,
    /// Rayshade's `outfile`, used when the command line names no output.
    pub outfile: Option<String>,
}

impl Default for RenderSettings {
    fn default() -> RenderSettings {
        RenderSettings {
            width: 512,
            height: 512,
            samples: 3,
            jitter: true,
            background: Color::ZERO,
            max_depth: 5,
            cutoff: Color::splat(0.002),
            outfile: None,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct LightDesc {
    pub color: Color,
    pub kind: LightKind,
    /// False after `noshadow`: the light casts no shadows.
    pub casts_shadows: bool,
    pub location: SourceLocation,
}

#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    Point {
        position: Vec3,
    },
    /// Light from infinitely far away; `direction` points from the scene toward the light.
    Directional {
        direction: Vec3,
    },
    /// A sphere of light: soft shadows.
    Extended {
        position: Vec3,
        radius: f32,
    },
    /// A point light shining toward `target`, falling off as `cos^exponent`, with an
    /// optional smooth edge between `inner` and `outer` (degrees).
    Spot {
        position: Vec3,
        target: Vec3,
        exponent: f32,
        cone: Option<(f32, f32)>,
    },
    /// A parallelogram `corner + s*u_edge + t*v_edge`, Rayshade's grid of
    /// `u_samples × v_samples` jittered point lights.
    Area {
        corner: Vec3,
        u_edge: Vec3,
        u_samples: u32,
        v_edge: Vec3,
        v_samples: u32,
    },
}

/// One object of the world: a primitive, an aggregate of objects, or an
/// instance of a named object.
///
/// Rayshade's inheritance: an object without a surface takes the surface of the
/// object that contains it (a list, a CSG object, an instance), or Rayshade's
/// default at the top. Textures of an enclosing object apply after the
/// object's own. `transform` maps the object's own space to its parent's.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectDesc {
    pub shape: ShapeDesc,
    /// `None`: the object takes the surface of the enclosing object, or Rayshade's default.
    pub surface: Option<SurfaceId>,
    /// Applied in order at every hit.
    pub textures: Vec<TextureDesc>,
    /// The transforms written after the object, composed in file order
    /// (identity if none).
    pub transform: Transform,
    /// When some transform's arguments mention `time` or `frame`: the whole
    /// chain, evaluated per frame and per ray time by the builder (it then
    /// replaces `transform`, which holds its value at time 0, frame 0).
    pub motion: Option<Arc<AnimatedTransform>>,
    /// `texture_transforms[i]`: the transforms written after `textures[i]`;
    /// textures past the end of this list have none (so it is empty unless some
    /// texture is transformed). The builder places each texture by them (`texture::space`).
    pub texture_transforms: Vec<Transform>,
    /// `texture_motions[i]`: the transforms written after `textures[i]` as
    /// written, when some argument mentions `time` or `frame` (then
    /// `texture_transforms[i]` holds their value at time 0, frame 0); empty
    /// unless some texture is animated. The builder takes them at each ray's
    /// time, in Rayshade's order (`scene::builder`).
    pub texture_motions: Vec<Option<Arc<AnimatedTransform>>>,
    /// Constant transforms that turn (`rotate`, `transform`) as Rayshade
    /// composes them in double precision: the object's own (kept only for
    /// an object with textures) and those written after each texture;
    /// `None` unless something is turned (boxed, so that an object without
    /// them grows by one pointer: the memory guard counts every object). A
    /// checker reads them on faces lying on its cell boundaries
    /// (`texture::checker`).
    pub turns: Option<Box<RayshadeTurns>>,
    pub location: SourceLocation,
}

/// [`ObjectDesc::turns`]: transforms that turn, as Rayshade composes them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RayshadeTurns {
    /// The object's own transforms (primitive space to the space it is
    /// placed in), when they turn and the object has textures.
    pub own: Option<RayshadeTrans>,
    /// `textures[i]`: those written after texture i, when they turn.
    pub textures: Vec<Option<RayshadeTrans>>,
}

impl ObjectDesc {
    /// The turn written after texture i, if it has one.
    pub fn texture_turn(&self, i: usize) -> Option<&RayshadeTrans> {
        self.turns.as_ref()?.textures.get(i)?.as_ref()
    }

    /// The object's own transforms in Rayshade's double precision, if they
    /// turn and the object has textures.
    pub fn own_turn(&self) -> Option<&RayshadeTrans> {
        self.turns.as_ref()?.own.as_ref()
    }

    /// An untransformed object without textures.
    pub fn new(
        shape: ShapeDesc,
        surface: Option<SurfaceId>,
        location: SourceLocation,
    ) -> ObjectDesc {
        ObjectDesc {
            shape,
            surface,
            textures: Vec::new(),
            transform: Transform::IDENTITY,
            motion: None,
            texture_transforms: Vec::new(),
            texture_motions: Vec::new(),
            turns: None,
            location,
        }
    }

    /// An object built in code: `shape`, untransformed, with no surface of
    /// its own (it takes its container's, or Rayshade's default).
    pub fn of(shape: ShapeDesc) -> ObjectDesc {
        ObjectDesc::new(shape, None, SourceLocation::in_code())
    }

    /// The object with `surface` as its own.
    pub fn with_surface(self, surface: SurfaceId) -> ObjectDesc {
        ObjectDesc {
            surface: Some(surface),
            ..self
        }
    }

    /// The object with `texture` applied after its other textures.
    pub fn with_texture(mut self, texture: TextureKind) -> ObjectDesc {
        self.textures.push(TextureDesc {
            kind: texture,
            location: SourceLocation::in_code(),
        });
        self
    }

    /// The object moved by `transform` after the transforms it has (an
    /// animated object's `motion` is left as it is).
    pub fn transformed(self, transform: &Transform) -> ObjectDesc {
        ObjectDesc {
            transform: self.transform.then(transform),
            ..self
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum ShapeDesc {
    Sphere {
        center: Vec3,
        radius: f32,
    },
    /// A triangle, flat (`normals: None`) or Phong-shaded; `uvs` from `triangleuv`.
    Triangle {
        vertices: [Vec3; 3],
        normals: Option<[Vec3; 3]>,
        uvs: Option<[Vec2; 3]>,
    },
    /// A run of plain triangles of one kind (the same surface, all flat or
    /// all Phong-shaded, with or without (u, v)s; no textures or transforms of
    /// their own) as one indexed mesh, which is how the builder builds such
    /// a run anyway: a `.ray` triangle list of a million triangles is one
    /// object with its arrays. The parser makes these for runs of at least
    /// [`MIN_TRIANGLE_RUN`]; its shading and image are those of the triangles.
    TriangleList(Box<TriangleListDesc>),
    /// A planar polygon of three or more vertices.
    Polygon {
        vertices: Vec<Vec3>,
    },
    Plane {
        point: Vec3,
        normal: Vec3,
    },
    Disc {
        center: Vec3,
        normal: Vec3,
        radius: f32,
    },
    /// An axis-aligned box between two opposite corners.
    Box {
        corner_a: Vec3,
        corner_b: Vec3,
    },
    /// Rayshade's open cylinder (no end caps) from `bottom` to `top`.
    Cylinder {
        radius: f32,
        bottom: Vec3,
        top: Vec3,
    },
    /// Rayshade's open truncated cone: radius `base_radius` at `base`,
    /// `apex_radius` at `apex` (either may be zero, not both).
    Cone {
        base_radius: f32,
        base: Vec3,
        apex_radius: f32,
        apex: Vec3,
    },
    /// A torus about the axis `up` through `center`: the tube of radius
    /// `tube_radius` swept around a circle of radius `swept_radius`.
    Torus {
        swept_radius: f32,
        tube_radius: f32,
        center: Vec3,
        up: Vec3,
    },
    /// Rayshade's blob: metaballs whose summed density equals `threshold`
    /// on the surface (Rayshade's `blob`).
    Blob {
        threshold: f32,
        metaballs: Vec<Metaball>,
    },
    /// Rayshade's height field over the unit square, read from `path` (already
    /// resolved against the scene's folder) when the scene is built.
    Heightfield {
        path: PathBuf,
    },
    /// stochray's `mesh` extension: an OBJ or PLY file (already resolved
    /// against the scene's folder) read when the scene is built.
    Mesh {
        path: PathBuf,
    },
    /// `list ... end` and `grid X Y Z ... end`: a group of objects. The BVH
    /// serves both; a grid's voxel counts (`grid: Some([x, y, z])`) only
    /// decide which rays see a plane inside one of its members, as
    /// Rayshade's voxel walk does (`geometry::gated`).
    List {
        children: Vec<ObjectDesc>,
        grid: Option<[u32; 3]>,
    },
    /// `union`, `intersect`, `difference` of closed objects; more than two
    /// children combine from the left (`a - b - c` is `(a - b) - c`).
    Csg {
        operation: CsgOperation,
        children: Vec<ObjectDesc>,
    },
    /// An instance of a named object (`object NAME`): the definition is shared,
    /// the instance adds its own transform, surface and textures.
    Instance {
        name: String,
        object: Arc<ObjectDesc>,
    },
}

/// Runs of at least this many plain triangles become one indexed mesh; a few
/// triangles trace as fast in the scene's own BVH.
pub const MIN_TRIANGLE_RUN: usize = 16;

/// The triangles of a [`ShapeDesc::TriangleList`]: the mesh, in the order the
/// triangles were given, and where each was written (for the builder's
/// warnings about degenerate ones).
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleListDesc {
    pub mesh: MeshData,
    /// The file all the triangles are in.
    pub file: Arc<str>,
    /// `(line, column)` of each triangle's keyword, by triangle number.
    pub places: TrianglePlaces,
}

/// Where each triangle of a list was written, held as runs of triangles
/// written one a line at the same column (a generated list is one run):
/// a few bytes for the whole list instead of 8 a triangle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrianglePlaces {
    /// (first triangle number, its line, the run's column), by first number.
    runs: Vec<(u32, u32, u32)>,
    count: u32,
}

impl TrianglePlaces {
    /// The place of the next triangle.
    pub fn push(&mut self, line: u32, column: u32) {
        let k = self.count;
        self.count = self.count.saturating_add(1);
        if let Some(&(first, first_line, run_column)) = self.runs.last() {
            if run_column == column && first_line.checked_add(k - first) == Some(line) {
                return;
            }
        }
        self.runs.push((k, line, column));
    }

    /// `(line, column)` of triangle number `k`.
    pub fn get(&self, k: usize) -> Option<(u32, u32)> {
        if k >= self.count as usize {
            return None;
        }
        let run = self
            .runs
            .partition_point(|&(first, _, _)| first as usize <= k)
            - 1;
        let (first, line, column) = self.runs[run];
        Some((line + (k as u32 - first), column))
    }

    pub fn len(&self) -> usize {
        self.count as usize
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    pub fn shrink_to_fit(&mut self) {
        self.runs.shrink_to_fit();
    }
}

impl TriangleListDesc {
    /// Where triangle number `k` was written.
    pub fn location(&self, k: usize) -> SourceLocation {
        let (line, column) = self.places.get(k).unwrap_or((1, 1));
        SourceLocation {
            file: self.file.clone(),
            line,
            column,
        }
    }
}

/// One metaball of a blob, as the scene gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metaball {
    pub strength: f32,
    pub radius: f32,
    pub center: Vec3,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsgOperation {
    Union,
    Intersection,
    Difference,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TextureDesc {
    pub kind: TextureKind,
    pub location: SourceLocation,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TextureKind {
    Image(ImageTextureDesc),
    /// stochray extension: `brick MortarSurf W H M`.
    Brick {
        mortar: SurfaceId,
        brick_width: f32,
        brick_height: f32,
        mortar_width: f32,
        mapping: Mapping,
    },
    /// `checker SURF`: unit cubes of the texture space alternate between the
    /// object's surface and `surface` (Rayshade's parity of ⌊x⌋+⌊y⌋+⌊z⌋).
    Checker {
        surface: SurfaceId,
    },
    /// `blotch MIX SURF`: where the noise exceeds `mix`, blend toward `surface`.
    Blotch {
        mix: f32,
        surface: SurfaceId,
    },
    /// `bump SCALE`: tilt the normal by vector noise times `scale`.
    Bump {
        scale: f32,
    },
    /// `marble [COLORMAP]`: the colour map file, already resolved.
    Marble {
        colormap: Option<PathBuf>,
    },
    /// `fbm OFFSET SCALE H LAMBDA OCTAVES THRESH [COLORMAP]`.
    Fbm {
        offset: f32,
        scale: f32,
        h: f32,
        lambda: f32,
        octaves: u32,
        threshold: f32,
        colormap: Option<PathBuf>,
    },
    /// `fbmbump OFFSET SCALE H LAMBDA OCTAVES`.
    FbmBump {
        offset: f32,
        scale: f32,
        h: f32,
        lambda: f32,
        octaves: u32,
    },
    /// `wood`.
    Wood,
    /// `gloss GLOSSINESS` (0..1; 1 leaves the normal alone).
    Gloss {
        glossiness: f32,
    },
    /// `cloud SCALE H LAMBDA OCTAVES CTHRESH LTHRESH TRANSCALE`.
    Cloud {
        scale: f32,
        h: f32,
        lambda: f32,
        octaves: u32,
        cthresh: f32,
        lthresh: f32,
        transcale: f32,
    },
    /// `sky SCALE H LAMBDA OCTAVES CTHRESH LTHRESH`.
    Sky {
        scale: f32,
        h: f32,
        lambda: f32,
        octaves: u32,
        cthresh: f32,
        lthresh: f32,
    },
    /// `stripe SURF WIDTH BUMP [map ...]`: raised tiles with `surface` in the grooves.
    Stripe {
        surface: SurfaceId,
        width: f32,
        bump: f32,
        mapping: Mapping,
    },
    /// `mount COLORMAP TURBULENCE SLOPE`: a colour by height, wavered by
    /// noise, and darker where the surface is steep (the colour map file,
    /// already resolved).
    Mount {
        colormap: PathBuf,
        turbulence: f32,
        slope: f32,
    },
    /// `windy SCALE WINDSCALE CHAOSSCALE BUMPSCALE OCTAVES TSCALE HSCALE
    /// OFFSET`: wind-driven ripples that tilt the normal.
    Windy {
        scale: f32,
        wind_scale: f32,
        chaos_scale: f32,
        bump_scale: f32,
        octaves: u32,
        t_scale: f32,
        h_scale: f32,
        offset: f32,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct ImageTextureDesc {
    pub file: PathBuf,
    /// `component C`: the one surface property the image drives; `None` modulates
    /// ambient, diffuse and specular colour (Rayshade's default).
    pub component: Option<SurfaceComponent>,
    /// `(low, high)`: how an image value maps to a scalar component (the file says
    /// `range high low`; the parser swaps them). Default (0, 1).
    pub range: (f32, f32),
    /// `smooth`: interpolate between texels (Rayshade's meaning).
    pub smooth: bool,
    /// `textsurf S`: the surface the image colour multiplies (Rayshade's imagetext.c),
    /// instead of the object's own, for the default (colour) component.
    pub textsurf: Option<SurfaceId>,
    /// `tile U V`: repeat count; 0 repeats forever.
    pub tile: (f32, f32),
    pub mapping: Mapping,
    /// stochray extension `mode modulate|replace`.
    pub mode: TextureMode,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceComponent {
    Ambient,
    Diffuse,
    Specular,
    Specpow,
    Reflect,
    Transp,
    Body,
    Index,
    /// Rayshade's `bump`: the image perturbs the normal.
    Bump,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TextureMode {
    #[default]
    Modulate,
    Replace,
}

/// How a hit point becomes texture coordinates.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Mapping {
    /// The primitive's own (u, v): barycentric for `triangleuv`.
    #[default]
    Uv,
    /// `map spherical [ORIGIN UP UAXIS]`: v from the −UP pole (0) to the +UP
    /// pole (1), u the longitude from UAXIS. Defaults: origin 0, up +z, u +x.
    Spherical {
        origin: Vec3,
        up: Vec3,
        u_axis: Vec3,
    },
    /// `map cylindrical [ORIGIN UP UAXIS]`: u the angle about UP from UAXIS
    /// (0..1), v the height along UP. Defaults as for spherical.
    Cylindrical {
        origin: Vec3,
        up: Vec3,
        u_axis: Vec3,
    },
    /// `map planar [ORIGIN VAXIS UAXIS]` (Rayshade's order): the point is
    /// written u·UAXIS + v·VAXIS + w·(UAXIS × VAXIS) (Rayshade ignores ORIGIN).
    /// Defaults: origin 0, u +x, v +y.
    Planar {
        origin: Vec3,
        v_axis: Vec3,
        u_axis: Vec3,
    },
}
