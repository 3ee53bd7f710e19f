//! Textures: what changes a surface from point to point.
//!
//! One file per kind: Rayshade's [`image`] (mip-mapped by [`mipmap`]),
//! [`checker`], [`blotch`], [`bump`], [`marble`], [`fbm`], [`fbmbump`],
//! [`wood`], [`gloss`], [`cloud`], [`sky`] and [`stripe`], and stochray's
//! analytically antialiased [`brick`] wall. The solid textures share Rayshade's
//! noise and its octave sums ([`noise`]); `marble` and `fbm` may take a colour
//! map ([`colormap`]); `image`, `stripe` and `brick` read (u, v) through a
//! [`mapping`]. Textures are resolved once, when the scene is built, by
//! [`TextureLoader`]; at a hit the renderer calls [`Texture::apply`], which
//! neither allocates nor dispatches dynamically.
//!
//! `image`, `brick` and `checker` filter by the ray's footprint: the ray
//! cone's cross-section laid on the surface as an ellipse, one cone width
//! across the ray and width/|cos θ| along its projected direction
//! ([`footprint_ellipse`]), turned into texture space by the surface's
//! parametric derivatives ([`footprint_ellipse_in_uv`]). Image textures then
//! filter with an elliptical weighted average (EWA, see [`mipmap`]); the
//! global [`TextureFilter`] can select cheaper filters instead.
//!
//! Texture space ([`space`]). Rayshade evaluates an object's textures in the
//! space the object is placed in (after its own transforms, before those of
//! the objects containing it), moved by the texture's own transforms. The
//! renderer passes world-space hits; [`Texture::apply`] carries the context
//! into that space, so every texture reads its point through
//! [`TextureContext::texture_point`] already in texture space.

mod blotch;
mod brick;
mod bump;
pub mod checker;
mod cloud;
pub mod colormap;
mod fbm;
mod fbmbump;
mod gloss;
mod image;
pub mod mapping;
mod marble;
mod mipmap;
mod mount;
pub mod noise;
mod sky;
pub mod space;
mod stripe;
mod windy;
mod wood;

pub use blotch::BlotchTexture;
pub use brick::{brick_image, BrickTexture};
pub use bump::BumpTexture;
pub use checker::CheckerTexture;
pub use cloud::CloudTexture;
pub use colormap::ColorMap;
pub use fbm::FbmTexture;
pub use fbmbump::FbmBumpTexture;
pub use gloss::GlossTexture;
pub use image::ImageTexture;
pub use mapping::TextureMapping;
pub use marble::MarbleTexture;
pub use mipmap::MipMap;
pub use mount::MountTexture;
pub use sky::SkyTexture;
pub use space::{AnimatedTextureSpace, MotionFrame, TextureSpace};
pub use stripe::{StripeRegion, StripeTexture};
pub use windy::WindyTexture;
pub use wood::WoodTexture;

use std::collections::HashMap;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{Error, Result, SourceLocation};
use crate::geometry::Transform;
use crate::image_io::read_texture_image;
use crate::math::{Color, Vec2, Vec3};
pub use crate::scene::description::TextureFilter;
use crate::scene::description::{Mapping, SurfaceComponent, SurfaceId, TextureDesc, TextureKind};
use crate::shading::Surface;

/// What a texture needs to know about a hit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TextureContext {
    pub point: Vec3,
    pub normal: Vec3,
    pub uv: Vec2,
    /// ∂P/∂u and ∂P/∂v: how far the point moves in the world per unit of u, v.
    pub dpdu: Vec3,
    pub dpdv: Vec3,
    /// Width of the ray's footprint at the hit (world units; from ray cones/differentials). 0 = point sample.
    /// The isotropic bound: the cone width stretched by 1/|cos θ| in every direction.
    pub footprint: f32,
    /// The incoming ray's direction (need not be unit length); zero when
    /// unknown, and the footprint is then a disc `footprint` wide.
    pub ray_dir: Vec3,
    /// The ray cone's width at the hit across the ray, before the surface's
    /// tilt stretches it (world units); 0 when unknown.
    pub cone_width: f32,
    /// Where the incoming ray starts (the `cloud` texture's limb needs the
    /// eye's position relative to the cloud sphere); meaningful only with a
    /// non-zero `ray_dir`.
    pub ray_origin: Vec3,
    /// The pixel sample this hit belongs to, for the textures Rayshade keys
    /// to its sample number (`gloss`); `None` when there is none (the
    /// denoiser's guides, tests).
    pub stratum: Option<SampleStratum>,
    /// The footprint ellipse's semi-axes `(major, minor)` once a transform
    /// that scales unevenly has carried the context out of the world (a cone
    /// width does not survive such a map, an ellipse does); `None` where
    /// [`footprint_ellipse`] derives them from the cone.
    pub footprint_axes: Option<(Vec3, Vec3)>,
    /// The ray's time, where animated texture transforms are taken.
    pub time: f32,
}

/// A pixel sample's place among the pixel's N×N samples: a point of the unit
/// square in its own cell of the N×N grid (each of the pixel's samples has
/// its own cell), the same for every hit of the sample's ray tree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleStratum {
    pub point: Vec2,
    pub per_axis: u32,
}

impl SampleStratum {
    /// The cell (column, row) of the N×N grid the point lies in.
    pub fn cell(&self) -> (u32, u32) {
        let n = self.per_axis.max(1);
        let cell = |u: f32| ((u * n as f32) as u32).min(n - 1);
        (cell(self.point.x), cell(self.point.y))
    }
}

impl TextureContext {
    /// The point at which solid textures and mappings are evaluated: by the
    /// time a pattern sees the context, [`Texture::apply`] has carried it into
    /// the texture's space (see [`space`]).
    #[inline]
    pub fn texture_point(&self) -> Vec3 {
        self.point
    }
}

/// What a texture does, by kind; [`Texture`] adds where it is evaluated.
#[derive(Clone, Debug)]
pub enum Pattern {
    Image(ImageTexture),
    Brick(BrickTexture),
    Checker(CheckerTexture),
    Blotch(BlotchTexture),
    Bump(BumpTexture),
    Marble(MarbleTexture),
    Fbm(FbmTexture),
    FbmBump(FbmBumpTexture),
    Wood(WoodTexture),
    Gloss(GlossTexture),
    Cloud(CloudTexture),
    Sky(SkyTexture),
    Stripe(StripeTexture),
    Mount(MountTexture),
    Windy(WindyTexture),
}

impl Pattern {
    /// The mapping of a texture that reads (u, v); `None` for solid textures.
    #[inline]
    fn mapping(&self) -> Option<&TextureMapping> {
        match self {
            Pattern::Image(texture) => Some(texture.mapping()),
            Pattern::Brick(texture) => Some(texture.mapping()),
            Pattern::Stripe(texture) => Some(texture.mapping()),
            _ => None,
        }
    }

    /// A (u, v) texture at an already mapped context.
    #[inline]
    fn apply_mapped(&self, mapped: &TextureContext, surface: &mut Surface, normal: &mut Vec3) {
        match self {
            Pattern::Image(texture) => texture.apply(mapped, surface, normal),
            Pattern::Brick(texture) => texture.apply(mapped, surface),
            Pattern::Stripe(texture) => texture.apply_mapped(mapped, surface, normal),
            _ => self.apply_solid(mapped, surface, normal),
        }
    }

    /// A solid texture at the context's point.
    #[inline]
    fn apply_solid(&self, ctx: &TextureContext, surface: &mut Surface, normal: &mut Vec3) {
        match self {
            Pattern::Checker(texture) => texture.apply(ctx, surface),
            Pattern::Blotch(texture) => texture.apply(ctx, surface),
            Pattern::Bump(texture) => texture.apply(ctx, normal),
            Pattern::Marble(texture) => texture.apply(ctx, surface),
            Pattern::Fbm(texture) => texture.apply(ctx, surface),
            Pattern::FbmBump(texture) => texture.apply(ctx, normal),
            Pattern::Wood(texture) => texture.apply(ctx, surface),
            Pattern::Gloss(texture) => texture.apply(ctx, normal),
            Pattern::Cloud(texture) => texture.apply(ctx, surface),
            Pattern::Sky(texture) => texture.apply(ctx, surface),
            Pattern::Mount(texture) => texture.apply(ctx, surface, *normal),
            Pattern::Windy(texture) => texture.apply(ctx, normal),
            Pattern::Image(_) | Pattern::Brick(_) | Pattern::Stripe(_) => {
                self.apply_mapped(ctx, surface, normal)
            }
        }
    }
}

/// A texture of one object: its pattern, and the space it is evaluated in
/// (see [`space`]). Without transforms anywhere it reads world space directly.
#[derive(Clone, Debug)]
pub struct Texture {
    pattern: Pattern,
    space: Option<TextureSpace>,
    /// Its own transforms change while the shutter is open: the space at
    /// each hit's time (then `space` is unused).
    animated: Option<Arc<AnimatedTextureSpace>>,
    /// Placed inside an object that moves during the shutter, where it is at
    /// the opening: it follows the object through a [`MotionFrame`].
    follows_motion: bool,
    /// The textured object's own transforms, when they turn, as Rayshade
    /// composes them in double precision (a checker reads them on faces
    /// lying on its cell boundaries); `None` for most textures.
    own_turn: Option<Box<crate::math::RayshadeTrans>>,
}

impl Texture {
    /// Whether it reads the hit's (u, v) or dP/du, dP/dv (the mapped
    /// textures: image, brick, stripe); solid textures read the point, the
    /// normal and the ray alone, so a hit textured only by them can skip its
    /// texture coordinates.
    #[inline]
    pub fn reads_uv(&self) -> bool {
        self.pattern.mapping().is_some()
    }

    /// Whether it reads the hit's [`TextureContext::stratum`] (only `gloss`
    /// does), so that shading draws one only where it is read.
    pub fn reads_stratum(&self) -> bool {
        matches!(self.pattern, Pattern::Gloss(_))
    }

    /// A texture evaluated in world space.
    pub fn new(pattern: Pattern) -> Texture {
        Texture {
            pattern,
            space: None,
            animated: None,
            follows_motion: false,
            own_turn: None,
        }
    }

    pub fn pattern(&self) -> &Pattern {
        &self.pattern
    }

    /// The texture of an object placed by `model_to_world` (the transforms of
    /// the objects that contain it, not its own), moved by its own
    /// `texture_transform`, as Rayshade places it. Errors name a singular
    /// transform.
    pub fn placed(
        self,
        model_to_world: &Transform,
        texture_transform: &Transform,
    ) -> std::result::Result<Texture, String> {
        Ok(Texture {
            space: TextureSpace::new(model_to_world, texture_transform)?,
            ..self
        })
    }

    /// The texture with Rayshade's double-precision inverse of its own
    /// (turning) transforms, `model_to_texture`, beside stochray's: a checker
    /// reads it on faces lying on a cell boundary. Nothing changes for a
    /// texture without transforms.
    pub fn with_rayshade_turn(
        self,
        model_to_texture: Option<&crate::math::RayshadeMatrix>,
    ) -> Texture {
        match (model_to_texture, self.space) {
            (Some(m), Some(space)) => Texture {
                space: Some(space.with_rayshade_turn(*m)),
                ..self
            },
            _ => self,
        }
    }

    /// The texture of an object whose own transforms turn, with those
    /// transforms as Rayshade composes them (`own_turn`: primitive space to
    /// the space the object is placed in): a checker reads them on faces
    /// lying on a cell boundary. Only a checker keeps them.
    pub fn with_rayshade_own_turn(self, own_turn: Option<&crate::math::RayshadeTrans>) -> Texture {
        match (own_turn, &self.pattern) {
            (Some(turn), Pattern::Checker(_)) => Texture {
                own_turn: Some(Box::new(*turn)),
                ..self
            },
            _ => self,
        }
    }

    /// The texture whose own transforms move while the shutter is open,
    /// evaluated in `space` taken at each hit's time.
    pub fn animated(self, space: AnimatedTextureSpace) -> Texture {
        Texture {
            animated: Some(Arc::new(space)),
            ..self
        }
    }

    /// The texture of a part of an object that moves while the shutter is
    /// open, placed (by [`Texture::placed`]) where the object is when the
    /// shutter opens: the renderer carries each hit back there through the
    /// object's [`MotionFrame`] (see [`Texture::apply_moving`]).
    pub fn following_motion(self) -> Texture {
        Texture {
            follows_motion: true,
            ..self
        }
    }

    pub fn follows_motion(&self) -> bool {
        self.follows_motion
    }

    /// [`Texture::apply`] on a hit of a moving object, `motion` carrying the
    /// ray's time to the shutter's opening (`None`: not moving, or at the
    /// opening). Textures that do not follow the motion (the moving object's
    /// own, which Rayshade evaluates where the object is placed, in the world)
    /// see the hit as it is.
    #[inline]
    pub fn apply_moving(
        &self,
        ctx: &TextureContext,
        motion: Option<&MotionFrame>,
        surface: &mut Surface,
        normal: &mut Vec3,
    ) {
        match motion {
            Some(motion) if self.follows_motion => {
                let (at_rest, mut rest_normal) = motion.to_rest(ctx, *normal);
                let before = rest_normal;
                self.apply(&at_rest, surface, &mut rest_normal);
                if rest_normal != before {
                    *normal = motion.normal_from_rest(rest_normal);
                }
            }
            _ => self.apply(ctx, surface, normal),
        }
    }

    /// Modify the surface (and possibly the shading normal) at the hit, Rayshade-style.
    #[inline]
    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface, normal: &mut Vec3) {
        match &self.animated {
            Some(animated) => self.apply_in(Some(&animated.at(ctx.time)), ctx, surface, normal),
            None => self.apply_in(self.space.as_ref(), ctx, surface, normal),
        }
    }

    /// [`Texture::apply`] with the texture evaluated in `space`.
    #[inline]
    fn apply_in(
        &self,
        space: Option<&TextureSpace>,
        ctx: &TextureContext,
        surface: &mut Surface,
        normal: &mut Vec3,
    ) {
        let own_turn = self.own_turn.as_deref();
        let Some(space) = space else {
            if let (Pattern::Checker(checker), Some(_)) = (&self.pattern, own_turn) {
                checker.apply_placed(ctx, ctx, None, None, own_turn, surface);
                return;
            }
            match self.pattern.mapping() {
                Some(mapping) => self
                    .pattern
                    .apply_mapped(&mapping.apply(ctx), surface, normal),
                None => self.pattern.apply_solid(ctx, surface, normal),
            }
            return;
        };
        let (model, mut model_normal) = space.in_model_space(ctx, *normal);
        let before = model_normal;
        match self.pattern.mapping() {
            Some(mapping) => {
                let mapped = space.mapped(mapping.apply(&model));
                self.pattern
                    .apply_mapped(&mapped, surface, &mut model_normal);
            }
            None => {
                let solid = space.solid(&model);
                match (&self.pattern, space.model_to_texture()) {
                    (Pattern::Checker(checker), to_texture)
                        if to_texture.is_some() || own_turn.is_some() =>
                    {
                        checker.apply_placed(
                            &solid,
                            &model,
                            to_texture,
                            space.rayshade_turn(),
                            own_turn,
                            surface,
                        )
                    }
                    _ => self.pattern.apply_solid(&solid, surface, &mut model_normal),
                }
            }
        }
        if model_normal != before {
            *normal = space.normal_to_world(model_normal);
        }
    }
}

/// Multiplies the ambient and diffuse colours by `factor` (what Rayshade's
/// solid colour textures do; specular is left alone).
#[inline]
pub(crate) fn scale_ambient_diffuse(surface: &mut Surface, factor: Color) {
    surface.ambient = surface.ambient.mul_elem(factor);
    surface.diffuse = surface.diffuse.mul_elem(factor);
}

/// Rayshade's `MakeBump`: tilts `normal` for a height field with slopes
/// (fu, fv) in (u, v): `n' = normalize(n + fu (n × t_v) − fv (n × t_u))`, with
/// t_u, t_v the unit directions of ∂P/∂u, ∂P/∂v (a tangent frame of the
/// normal where those are unknown).
pub(crate) fn make_bump(normal: &mut Vec3, dpdu: Vec3, dpdv: Vec3, fu: f32, fv: f32) {
    let n = *normal;
    let (fallback_u, fallback_v) = n.orthonormal_basis();
    let tangent_u = dpdu.try_normalize().unwrap_or(fallback_u);
    let tangent_v = dpdv.try_normalize().unwrap_or(fallback_v);
    let bumped = n + n.cross(tangent_v) * fu - n.cross(tangent_u) * fv;
    if let Some(b) = bumped.try_normalize() {
        *normal = b;
    }
}

/// The footprint's widths in texture space, (along u, along v): the world
/// width divided by |∂P/∂u| and |∂P/∂v|. A direction whose derivative is
/// unknown (zero) is point-sampled.
#[inline]
pub fn footprint_in_uv(ctx: &TextureContext) -> (f32, f32) {
    if !ctx.footprint.is_finite() || ctx.footprint <= 0.0 {
        return (0.0, 0.0);
    }
    let along = |dp: Vec3| {
        let speed = dp.length();
        let width = ctx.footprint / speed;
        if speed > 0.0 && width.is_finite() {
            width
        } else {
            0.0
        }
    };
    (along(ctx.dpdu), along(ctx.dpdv))
}

/// The smallest |cos θ| the footprint is stretched for: a grazing hit would
/// otherwise blur along the ray over the whole texture (and cost as much).
pub const MIN_FOOTPRINT_COS: f32 = 0.05;

/// The ray footprint on the surface as an ellipse in the tangent plane, by
/// its two semi-axes (world vectors, each half the footprint's extent in its
/// direction): `(major, minor)`. With the ray direction known, the minor axis
/// lies across the ray's projection and is half the cone width long, the major
/// along it, stretched by 1/|cos θ| (clamped at [`MIN_FOOTPRINT_COS`]). With
/// only `footprint` known, a disc of that width. `None`: point-sample.
#[inline]
pub fn footprint_ellipse(ctx: &TextureContext) -> Option<(Vec3, Vec3)> {
    if ctx.footprint_axes.is_some() {
        return ctx.footprint_axes;
    }
    let n = ctx.normal.try_normalize()?;
    let (basis_u, basis_v) = n.orthonormal_basis();
    let valid = |w: f32| w.is_finite() && w > 0.0;
    if let (Some(d), true) = (ctx.ray_dir.try_normalize(), valid(ctx.cone_width)) {
        let half = 0.5 * ctx.cone_width;
        let cos = d.dot(n);
        // Seen head-on the footprint is a disc; any tangent will do.
        let along = (d - n * cos).try_normalize().unwrap_or(basis_u);
        let stretch = 1.0 / cos.abs().max(MIN_FOOTPRINT_COS);
        return Some((along * (half * stretch), n.cross(along) * half));
    }
    if valid(ctx.footprint) {
        let half = 0.5 * ctx.footprint;
        return Some((basis_u * half, basis_v * half));
    }
    None
}

/// A world vector in the tangent plane as (du, dv): the least-squares
/// solution of `du ∂P/∂u + dv ∂P/∂v = vector` (the normal equations), which
/// is exact for a vector in the plane the derivatives span, orthogonal or
/// not. A degenerate pair falls back to projecting on each derivative alone;
/// a zero derivative gives 0 in its direction (point-sampled).
#[inline]
fn world_to_uv(ctx: &TextureContext, vector: Vec3) -> Vec2 {
    let (e, f, g) = (
        ctx.dpdu.dot(ctx.dpdu),
        ctx.dpdu.dot(ctx.dpdv),
        ctx.dpdv.dot(ctx.dpdv),
    );
    let (pu, pv) = (ctx.dpdu.dot(vector), ctx.dpdv.dot(vector));
    let det = e * g - f * f;
    let finite_or_zero = |x: f32| if x.is_finite() { x } else { 0.0 };
    // Well conditioned unless the derivatives are (nearly) parallel.
    if det > 1e-6 * e * g && det.is_finite() {
        return Vec2::new(
            finite_or_zero((g * pu - f * pv) / det),
            finite_or_zero((e * pv - f * pu) / det),
        );
    }
    let along = |p: f32, length2: f32| {
        if length2 > 0.0 {
            finite_or_zero(p / length2)
        } else {
            0.0
        }
    };
    Vec2::new(along(pu, e), along(pv, g))
}

/// [`footprint_ellipse`] carried into (u, v) by ∂P/∂u and ∂P/∂v: the
/// semi-axes `(major, minor)` of the footprint in texture space (the image of
/// an ellipse under a linear map is an ellipse; these are conjugate
/// semi-axes, not necessarily orthogonal, which is all EWA needs). Without a
/// normal, the per-direction widths of [`footprint_in_uv`] along u and v.
#[inline]
pub fn footprint_ellipse_in_uv(ctx: &TextureContext) -> Option<(Vec2, Vec2)> {
    match footprint_ellipse(ctx) {
        Some((major, minor)) => Some((world_to_uv(ctx, major), world_to_uv(ctx, minor))),
        None => {
            let (along_u, along_v) = footprint_in_uv(ctx);
            (along_u > 0.0 || along_v > 0.0)
                .then(|| (Vec2::new(0.5 * along_u, 0.0), Vec2::new(0.0, 0.5 * along_v)))
        }
    }
}

/// The full widths (along u, along v) of the box around the anisotropic
/// footprint in (u, v): the bounding box of [`footprint_ellipse_in_uv`]
/// (half-extent √(a_u² + b_u²) for conjugate semi-axes a, b). Never wider
/// than [`footprint_in_uv`] for the same hit.
#[inline]
pub fn footprint_box_in_uv(ctx: &TextureContext) -> (f32, f32) {
    match footprint_ellipse_in_uv(ctx) {
        Some((a, b)) => (
            2.0 * (a.x * a.x + b.x * b.x).sqrt(),
            2.0 * (a.y * a.y + b.y * b.y).sqrt(),
        ),
        None => (0.0, 0.0),
    }
}

/// Mixes `other` into `surface` with weight `other_weight` (and `surface`'s own
/// weight `1 − other_weight`), every coefficient linearly, as Rayshade's
/// `SurfaceBlend` does. The blend casts a shadow unless both surfaces are
/// `noshadow`. For the distribution extensions, exponents blend when both
/// surfaces have one, and otherwise the heavier surface decides.
pub fn blend_surfaces(surface: &mut Surface, other: &Surface, other_weight: f32) {
    let q = other_weight.clamp(0.0, 1.0);
    // Rayshade's threshold: a negligible weight leaves the surface as it is.
    const NEGLIGIBLE: f32 = 1e-6;
    if q.is_nan() || q < NEGLIGIBLE {
        return;
    }
    if q > 1.0 - NEGLIGIBLE {
        *surface = other.clone();
        return;
    }
    let p = 1.0 - q;
    let mix = |a: f32, b: f32| a * p + b * q;
    let s = surface;
    s.ambient = s.ambient * p + other.ambient * q;
    s.diffuse = s.diffuse * p + other.diffuse * q;
    s.specular = s.specular * p + other.specular * q;
    s.translu_color = s.translu_color * p + other.translu_color * q;
    s.body = s.body * p + other.body * q;
    s.specpow = mix(s.specpow, other.specpow);
    s.translu_exponent = mix(s.translu_exponent, other.translu_exponent);
    s.reflect = mix(s.reflect, other.reflect);
    s.transp = mix(s.transp, other.transp);
    s.translucency = mix(s.translucency, other.translucency);
    s.statten = mix(s.statten, other.statten);
    s.index = mix(s.index, other.index);
    s.noshadow = s.noshadow && other.noshadow;
    let other_dominates = q > 0.5;
    s.glossy = match (s.gloss_exponent(), other.gloss_exponent()) {
        (Some(a), Some(b)) => Some(Some(mix(a, b))),
        _ if other_dominates => other.glossy,
        _ => s.glossy,
    };
    s.frosted = match (s.frosted, other.frosted) {
        (Some(a), Some(b)) => Some(mix(a, b)),
        _ if other_dominates => other.frosted,
        (own, _) => own,
    };
}

/// A decoded, mip-mapped picture and its coverage (alpha), if it has one.
/// An image, its alpha, and Rayshade's count of its colour channels
/// ([`crate::image_io::TextureImage::rayshade_channels`]).
type CachedImage = (Arc<MipMap>, Option<Arc<MipMap>>, Option<u8>);

/// Caches decoded, mip-mapped images and colour maps by canonical path so a
/// file is loaded once per scene.
#[derive(Default)]
pub struct TextureLoader {
    images: HashMap<PathBuf, CachedImage>,
    colormaps: HashMap<PathBuf, Arc<ColorMap>>,
    filter: TextureFilter,
    /// What the textures loaded so far warn of ([`TextureLoader::take_warnings`]).
    warnings: Vec<crate::error::Warning>,
}

impl TextureLoader {
    /// A loader whose image, checker and brick textures filter with `filter`.
    pub fn with_filter(filter: TextureFilter) -> TextureLoader {
        TextureLoader {
            filter,
            ..TextureLoader::default()
        }
    }

    /// `warning`, unless the same was given already (a texture loaded for
    /// many materials).
    fn warn_once(&mut self, warning: crate::error::Warning) {
        if !self.warnings.contains(&warning) {
            self.warnings.push(warning);
        }
    }

    /// The warnings of the textures loaded since the last call.
    pub fn take_warnings(&mut self) -> Vec<crate::error::Warning> {
        std::mem::take(&mut self.warnings)
    }

    /// Build a texture from its description; `surface_of` resolves SurfaceIds
    /// (textsurf, brick mortar, the checker's, blotch's and stripe's surface).
    /// A missing/unreadable image is Error::Scene at desc.location: "cannot read
    /// texture 'FILE': reason"; likewise a colour map ("cannot read colour map
    /// 'FILE': reason"), whose malformed lines are errors at their place in the map.
    pub fn load(
        &mut self,
        desc: &TextureDesc,
        surface_of: &dyn Fn(SurfaceId) -> Surface,
    ) -> Result<Texture> {
        let location = &desc.location;
        let finite = |values: &[f32], what: &str| -> Result<()> {
            if values.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(Error::scene(location, format!("{what} must be finite")))
            }
        };
        let lambda_ok = |lambda: f32| -> Result<()> {
            if lambda > 0.0 {
                Ok(())
            } else {
                Err(Error::scene(
                    location,
                    format!("the lacunarity (lambda) must be positive, not {lambda}"),
                ))
            }
        };
        let mapping_of = |mapping: &Mapping| {
            TextureMapping::new(mapping).map_err(|message| Error::scene(location, message))
        };
        let texture = match &desc.kind {
            TextureKind::Image(image_desc) => {
                let (tile_u, tile_v) = image_desc.tile;
                let (low, high) = image_desc.range;
                if !(tile_u.is_finite() && tile_v.is_finite()) {
                    return Err(Error::scene(location, "texture 'tile' must be finite"));
                }
                if !(low.is_finite() && high.is_finite()) {
                    return Err(Error::scene(location, "texture 'range' must be finite"));
                }
                let mapping = mapping_of(&image_desc.mapping)?;
                let image = self.image(&image_desc.file).map_err(|reason| {
                    Error::scene(
                        location,
                        format!(
                            "cannot read texture '{}': {reason}",
                            image_desc.file.display()
                        ),
                    )
                })?;
                let (image, alpha, channels) = image;
                if channels == Some(2) && image_desc.component.is_none() {
                    self.warn_once(crate::error::Warning {
                        location: location.clone(),
                        message: format!(
                            "texture '{}' has 2 colour channels: red is the first and green \
                             the second, as in Rayshade, and blue is 0 (Rayshade reads its \
                             blue from memory past the pixel, an undefined value)",
                            image_desc.file.display()
                        ),
                    });
                }
                if let Some(reason) =
                    channels.and_then(|channels| refused_channels(channels, image_desc.component))
                {
                    return Err(Error::scene(
                        location,
                        format!(
                            "cannot use texture '{}': {reason}",
                            image_desc.file.display()
                        ),
                    ));
                }
                let textsurf = image_desc.textsurf.map(surface_of);
                Pattern::Image(
                    ImageTexture::new(image, image_desc, textsurf)
                        .with_alpha(alpha)
                        .with_mapping(mapping)
                        .with_filter(self.filter),
                )
            }
            TextureKind::Brick {
                mortar,
                brick_width,
                brick_height,
                mortar_width,
                mapping,
            } => {
                let positive = |x: f32| x.is_finite() && x > 0.0;
                if !positive(*brick_width) || !positive(*brick_height) {
                    return Err(Error::scene(
                        location,
                        format!("brick size must be positive, not {brick_width} x {brick_height}"),
                    ));
                }
                if !(mortar_width.is_finite() && *mortar_width >= 0.0) {
                    return Err(Error::scene(
                        location,
                        format!("brick mortar width must be zero or more, not {mortar_width}"),
                    ));
                }
                Pattern::Brick(
                    BrickTexture::new(
                        surface_of(*mortar),
                        *brick_width,
                        *brick_height,
                        *mortar_width,
                    )
                    .with_mapping(mapping_of(mapping)?)
                    .with_filter(self.filter),
                )
            }
            TextureKind::Checker { surface } => {
                Pattern::Checker(CheckerTexture::new(surface_of(*surface)).with_filter(self.filter))
            }
            TextureKind::Blotch { mix, surface } => {
                finite(&[*mix], "the blotch mix")?;
                Pattern::Blotch(BlotchTexture::new(*mix, surface_of(*surface)))
            }
            TextureKind::Bump { scale } => {
                finite(&[*scale], "the bump scale")?;
                Pattern::Bump(BumpTexture::new(*scale))
            }
            TextureKind::Marble { colormap } => {
                let colormap = self.optional_colormap(colormap.as_deref(), location)?;
                Pattern::Marble(MarbleTexture::new(colormap))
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
                finite(
                    &[*offset, *scale, *h, *lambda, *threshold],
                    "fbm parameters",
                )?;
                lambda_ok(*lambda)?;
                let colormap = self.optional_colormap(colormap.as_deref(), location)?;
                Pattern::Fbm(FbmTexture::new(
                    *offset, *scale, *h, *lambda, *octaves, *threshold, colormap,
                ))
            }
            TextureKind::FbmBump {
                offset,
                scale,
                h,
                lambda,
                octaves,
            } => {
                finite(&[*offset, *scale, *h, *lambda], "fbmbump parameters")?;
                lambda_ok(*lambda)?;
                Pattern::FbmBump(FbmBumpTexture::new(*offset, *scale, *h, *lambda, *octaves))
            }
            TextureKind::Wood => Pattern::Wood(WoodTexture),
            TextureKind::Gloss { glossiness } => {
                finite(&[*glossiness], "the glossiness")?;
                Pattern::Gloss(GlossTexture::new(*glossiness))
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
                finite(
                    &[*scale, *h, *lambda, *cthresh, *lthresh, *transcale],
                    "cloud parameters",
                )?;
                lambda_ok(*lambda)?;
                if *transcale == 0.0 {
                    return Err(Error::scene(
                        location,
                        "the cloud's transcale must not be 0",
                    ));
                }
                Pattern::Cloud(CloudTexture::new(
                    *scale, *h, *lambda, *octaves, *cthresh, *lthresh, *transcale,
                ))
            }
            TextureKind::Sky {
                scale,
                h,
                lambda,
                octaves,
                cthresh,
                lthresh,
            } => {
                finite(&[*scale, *h, *lambda, *cthresh, *lthresh], "sky parameters")?;
                lambda_ok(*lambda)?;
                if cthresh == lthresh {
                    return Err(Error::scene(
                        location,
                        "the sky's two thresholds must differ",
                    ));
                }
                Pattern::Sky(SkyTexture::new(
                    *scale, *h, *lambda, *octaves, *cthresh, *lthresh,
                ))
            }
            TextureKind::Stripe {
                surface,
                width,
                bump,
                mapping,
            } => {
                finite(&[*width, *bump], "stripe parameters")?;
                Pattern::Stripe(StripeTexture::new(
                    surface_of(*surface),
                    *width,
                    *bump,
                    mapping_of(mapping)?,
                ))
            }
            TextureKind::Mount {
                colormap,
                turbulence,
                slope,
            } => {
                finite(&[*turbulence, *slope], "mount parameters")?;
                let Some(colormap) = self.optional_colormap(Some(colormap), location)? else {
                    unreachable!("a colour map was named")
                };
                Pattern::Mount(MountTexture::new(colormap, *turbulence, *slope))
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
                let values = [
                    *scale,
                    *wind_scale,
                    *chaos_scale,
                    *bump_scale,
                    *t_scale,
                    *h_scale,
                    *offset,
                ];
                finite(&values, "windy parameters")?;
                Pattern::Windy(WindyTexture {
                    scale: *scale,
                    wind_scale: *wind_scale,
                    chaos_scale: *chaos_scale,
                    bump_scale: *bump_scale,
                    octaves: *octaves,
                    t_scale: *t_scale,
                    h_scale: *h_scale,
                    offset: *offset,
                })
            }
        };
        Ok(Texture::new(texture))
    }

    fn optional_colormap(
        &mut self,
        file: Option<&Path>,
        location: &SourceLocation,
    ) -> Result<Option<Arc<ColorMap>>> {
        let Some(file) = file else {
            return Ok(None);
        };
        let cannot_read = |reason: String| {
            Error::scene(
                location,
                format!("cannot read colour map '{}': {reason}", file.display()),
            )
        };
        let canonical =
            std::fs::canonicalize(file).map_err(|e| cannot_read(describe_io_error(&e)))?;
        if let Some(map) = self.colormaps.get(&canonical) {
            return Ok(Some(Arc::clone(map)));
        }
        let map = ColorMap::read(file).map_err(|e| cannot_read(describe_io_error(&e)))??;
        let map = Arc::new(map);
        self.colormaps.insert(canonical, Arc::clone(&map));
        Ok(Some(map))
    }

    /// The mip-mapped image in `file` and its alpha channel if it has one
    /// Rayshade reads (a Utah RLE alpha), decoded on first use.
    fn image(&mut self, file: &Path) -> std::result::Result<CachedImage, String> {
        let canonical = std::fs::canonicalize(file).map_err(|e| describe_io_error(&e))?;
        if let Some(image) = self.images.get(&canonical) {
            return Ok(image.clone());
        }
        let read = read_texture_image(&canonical).map_err(|e| match e {
            Error::File { message, .. } => message,
            other => other.to_string(),
        })?;
        let entry = (
            Arc::new(MipMap::new(read.image)),
            read.alpha.map(|a| Arc::new(MipMap::new(a))),
            read.rayshade_channels,
        );
        self.images.insert(canonical, entry.clone());
        Ok(entry)
    }
}

/// Why Rayshade will not texture with an image of `channels` colour channels
/// (in a format it reads: Utah RLE, its raw images) for `component`, or
/// `None` where it does. `ImageTextSetComponent` stops ("must have 1 or 3
/// channels", "must have 1 channel") for a named component: the colours
/// take 1 or 3, the scalars and `bump` exactly 1. Without a component it
/// checks nothing and reads channels 0, 1 and 2 (a grey image's channel 0
/// three times): 4 or more colour channels give the first three, and a
/// 2-channel image its two as red and green, with a blue read from past
/// the pixel's values (taken as 0 here, with a warning).
fn refused_channels(channels: u8, component: Option<SurfaceComponent>) -> Option<String> {
    use SurfaceComponent::*;
    let rayshade = match component {
        None => return None,
        Some(Ambient | Diffuse | Specular | Body) if channels == 1 || channels == 3 => return None,
        Some(Ambient | Diffuse | Specular | Body) => "must have 1 or 3 channels",
        Some(_) if channels == 1 => return None,
        Some(_) => "must have 1 channel",
    };
    Some(format!(
        "the image has {channels} colour channel{}, and for this component it {rayshade} \
         (as Rayshade requires)",
        if channels == 1 { "" } else { "s" }
    ))
}

fn describe_io_error(error: &io::Error) -> String {
    match error.kind() {
        io::ErrorKind::NotFound => "no such file".to_owned(),
        io::ErrorKind::PermissionDenied => "permission denied".to_owned(),
        _ => error.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::SourceLocation;
    use crate::image_io::{write_image, RgbImage};
    use crate::math::Color;
    use crate::scene::description::{ImageTextureDesc, Mapping, TextureMode};
    use std::fs;

    fn image_desc(file: PathBuf) -> TextureDesc {
        TextureDesc {
            kind: TextureKind::Image(ImageTextureDesc {
                file,
                component: None,
                range: (0.0, 1.0),
                smooth: false,
                textsurf: None,
                tile: (0.0, 0.0),
                mapping: Mapping::Uv,
                mode: TextureMode::Modulate,
            }),
            location: SourceLocation::new("scene.ray", 12, 7),
        }
    }

    fn no_surfaces(_: SurfaceId) -> Surface {
        Surface::default()
    }

    fn scratch(label: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("stochray-texture-{label}-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_missing_file_is_an_error_at_the_texture() {
        let mut loader = TextureLoader::default();
        let desc = image_desc(PathBuf::from("no/such/bricks.png"));
        match loader.load(&desc, &no_surfaces) {
            Err(Error::Scene { location, message }) => {
                assert_eq!(location, SourceLocation::new("scene.ray", 12, 7));
                assert_eq!(
                    message,
                    "cannot read texture 'no/such/bricks.png': no such file"
                );
            }
            other => panic!("expected a located scene error, got {other:?}"),
        }
    }

    #[test]
    fn an_unreadable_file_says_why() {
        let dir = scratch("corrupt");
        let path = dir.join("broken.png");
        fs::write(&path, b"\x89PNG\r\n\x1a\n and then nothing useful").unwrap();
        let mut loader = TextureLoader::default();
        let result = loader.load(&image_desc(path), &no_surfaces);
        fs::remove_dir_all(&dir).unwrap();
        match result {
            Err(Error::Scene { message, .. }) => {
                assert!(message.starts_with("cannot read texture '"), "{message}");
                assert!(message.contains("broken.png': "), "{message}");
            }
            other => panic!("expected a scene error, got {other:?}"),
        }
    }

    #[test]
    fn components_refuse_the_channel_counts_rayshade_refuses() {
        // Rayshade 4.0.6 stops on `component reflect` (and transp, specpow,
        // bump, index) with its raw 3-channel image: "Image quad4.raw must
        // have 1 channel" (measured); `component diffuse` renders it.
        let dir = scratch("channels");
        let path = dir.join("quad.raw");
        let mut raw = b"2 2\n".to_vec();
        raw.extend([10u8; 12]);
        fs::write(&path, raw).unwrap();
        let with = |component| {
            let mut desc = image_desc(path.clone());
            if let TextureKind::Image(d) = &mut desc.kind {
                d.component = component;
            }
            TextureLoader::default().load(&desc, &no_surfaces)
        };
        for scalar in [
            SurfaceComponent::Reflect,
            SurfaceComponent::Transp,
            SurfaceComponent::Specpow,
            SurfaceComponent::Bump,
            SurfaceComponent::Index,
        ] {
            match with(Some(scalar)) {
                Err(Error::Scene { location, message }) => {
                    assert_eq!(location, SourceLocation::new("scene.ray", 12, 7));
                    assert!(message.contains("must have 1 channel"), "{message}");
                }
                other => panic!("{scalar:?}: expected a located error, got {other:?}"),
            }
        }
        assert!(with(Some(SurfaceComponent::Diffuse)).is_ok());
        assert!(with(None).is_ok());
        fs::remove_dir_all(&dir).unwrap();
        // The rule for the counts a Utah RLE file can have.
        use SurfaceComponent::{Ambient, Body, Reflect};
        assert!(refused_channels(1, Some(Reflect)).is_none());
        assert!(refused_channels(1, Some(Ambient)).is_none());
        assert!(refused_channels(3, Some(Body)).is_none());
        assert!(refused_channels(2, Some(Ambient))
            .unwrap()
            .contains("1 or 3"));
        assert!(refused_channels(4, Some(Ambient))
            .unwrap()
            .contains("1 or 3"));
        assert!(refused_channels(4, Some(Reflect))
            .unwrap()
            .contains("1 channel"));
        assert!(refused_channels(4, None).is_none());
        assert!(refused_channels(2, None).is_none());
    }

    #[test]
    fn an_image_is_decoded_once_per_canonical_path() {
        let dir = scratch("cache");
        let path = dir.join("b.png");
        write_image(&path, &brick_image(16, 16), 1.0).unwrap();
        let mut loader = TextureLoader::default();
        let first = loader
            .load(&image_desc(path.clone()), &no_surfaces)
            .unwrap();
        // The same file by another spelling of its path.
        let other_spelling = dir.join(".").join("b.png");
        let second = loader
            .load(&image_desc(other_spelling), &no_surfaces)
            .unwrap();
        fs::remove_dir_all(&dir).unwrap();
        match (first.pattern(), second.pattern()) {
            (Pattern::Image(a), Pattern::Image(b)) => {
                assert!(Arc::ptr_eq(a.image(), b.image()));
                assert_eq!((a.image().width(), a.image().height()), (16, 16));
            }
            _ => panic!("expected image textures"),
        }
    }

    #[test]
    fn textsurf_and_mortar_resolve_through_the_callback() {
        let dir = scratch("resolve");
        let path = dir.join("white.ppm");
        write_image(&path, &RgbImage::new(2, 2, Color::ONE), 1.0).unwrap();
        let marked = |id: SurfaceId| Surface {
            diffuse: Color::splat(id.0 as f32 / 10.0),
            ..Surface::default()
        };
        let mut desc = image_desc(path);
        if let TextureKind::Image(d) = &mut desc.kind {
            d.textsurf = Some(SurfaceId(3));
        }
        let mut loader = TextureLoader::default();
        let texture = loader.load(&desc, &marked).unwrap();
        fs::remove_dir_all(&dir).unwrap();
        let ctx = TextureContext {
            uv: Vec2::new(0.5, 0.5),
            ..TextureContext::default()
        };
        let mut surface = Surface::default();
        let mut normal = Vec3::Z;
        texture.apply(&ctx, &mut surface, &mut normal);
        assert_eq!(surface.diffuse, Color::splat(0.3));

        let brick = TextureDesc {
            kind: TextureKind::Brick {
                mortar: SurfaceId(7),
                brick_width: 2.0,
                brick_height: 1.0,
                mortar_width: 0.2,
                mapping: Mapping::Uv,
            },
            location: SourceLocation::new("scene.ray", 3, 1),
        };
        let texture = loader.load(&brick, &marked).unwrap();
        let ctx = TextureContext {
            uv: Vec2::new(0.0, 0.5), // a head joint
            ..TextureContext::default()
        };
        let mut surface = Surface::default();
        texture.apply(&ctx, &mut surface, &mut normal);
        assert_eq!(surface.diffuse, Color::splat(0.7));
    }

    #[test]
    fn bad_brick_sizes_are_located_errors() {
        let mut loader = TextureLoader::default();
        for (w, h, m) in [
            (0.0, 1.0, 0.1),
            (1.0, -1.0, 0.1),
            (1.0, 1.0, -0.1),
            (f32::NAN, 1.0, 0.1),
        ] {
            let desc = TextureDesc {
                kind: TextureKind::Brick {
                    mortar: SurfaceId(0),
                    brick_width: w,
                    brick_height: h,
                    mortar_width: m,
                    mapping: Mapping::Uv,
                },
                location: SourceLocation::new("wall.ray", 4, 9),
            };
            match loader.load(&desc, &no_surfaces) {
                Err(Error::Scene { location, .. }) => {
                    assert_eq!(location, SourceLocation::new("wall.ray", 4, 9))
                }
                other => panic!("expected an error for {w} {h} {m}, got {other:?}"),
            }
        }
    }

    #[test]
    fn colour_maps_load_once_and_their_errors_are_located() {
        let dir = scratch("colormap");
        let good = dir.join("grey.map");
        let ramp: String = (0..256).map(|i| format!("{i} {i} {i}\n")).collect();
        fs::write(&good, ramp).unwrap();
        let bad = dir.join("bad.map");
        fs::write(&bad, "1 2 3\n4 five 6\n").unwrap();
        let marble = |file: PathBuf| TextureDesc {
            kind: TextureKind::Marble {
                colormap: Some(file),
            },
            location: SourceLocation::new("stone.ray", 5, 3),
        };
        let mut loader = TextureLoader::default();
        let first = loader.load(&marble(good.clone()), &no_surfaces);
        let second = loader.load(&marble(dir.join(".").join("grey.map")), &no_surfaces);
        let missing = loader.load(&marble(dir.join("none.map")), &no_surfaces);
        let malformed = loader.load(&marble(bad.clone()), &no_surfaces);
        fs::remove_dir_all(&dir).unwrap();
        assert!(first.is_ok() && second.is_ok());
        assert_eq!(loader.colormaps.len(), 1);
        match missing {
            Err(Error::Scene { location, message }) => {
                assert_eq!(location, SourceLocation::new("stone.ray", 5, 3));
                assert!(message.starts_with("cannot read colour map '"), "{message}");
                assert!(message.ends_with("none.map': no such file"), "{message}");
            }
            other => panic!("expected a located error, got {other:?}"),
        }
        match malformed {
            Err(Error::Scene { location, message }) => {
                let file = bad.display().to_string();
                assert_eq!(location, SourceLocation::new(file.as_str(), 2, 3));
                assert!(message.contains("found 'five'"), "{message}");
            }
            other => panic!("expected an error in the map, got {other:?}"),
        }
    }

    #[test]
    fn every_kind_resolves_its_surfaces_and_mappings() {
        let marked = |id: SurfaceId| Surface {
            diffuse: Color::splat(id.0 as f32 / 10.0),
            ..Surface::default()
        };
        let at = |kind| TextureDesc {
            kind,
            location: SourceLocation::new("k.ray", 2, 2),
        };
        let mut loader = TextureLoader::default();
        // The checker's other surface on an odd cell.
        let checker = loader
            .load(
                &at(TextureKind::Checker {
                    surface: SurfaceId(4),
                }),
                &marked,
            )
            .unwrap();
        let ctx = TextureContext {
            point: Vec3::new(1.5, 0.5, 0.5),
            normal: Vec3::Z,
            ..TextureContext::default()
        };
        let mut surface = Surface::default();
        let mut normal = Vec3::Z;
        checker.apply(&ctx, &mut surface, &mut normal);
        assert_eq!(surface.diffuse, Color::splat(0.4));
        // A stripe through a planar mapping: x = 0.05 is in the groove.
        let stripe = loader
            .load(
                &at(TextureKind::Stripe {
                    surface: SurfaceId(2),
                    width: 0.1,
                    bump: 0.3,
                    mapping: Mapping::Planar {
                        origin: Vec3::ZERO,
                        v_axis: Vec3::Y,
                        u_axis: Vec3::X,
                    },
                }),
                &marked,
            )
            .unwrap();
        let ctx = TextureContext {
            point: Vec3::new(3.05, 0.5, 0.0),
            uv: Vec2::new(0.5, 0.5),
            normal: Vec3::Z,
            ..TextureContext::default()
        };
        let mut surface = Surface::default();
        stripe.apply(&ctx, &mut surface, &mut normal);
        assert_eq!(surface.diffuse, Color::splat(0.2));
        // Degenerate mappings and bad parameters are errors at the texture.
        let bad = [
            TextureKind::Stripe {
                surface: SurfaceId(0),
                width: 0.1,
                bump: 0.3,
                mapping: Mapping::Cylindrical {
                    origin: Vec3::ZERO,
                    up: Vec3::ZERO,
                    u_axis: Vec3::X,
                },
            },
            TextureKind::Sky {
                scale: 1.0,
                h: 0.5,
                lambda: 2.0,
                octaves: 4,
                cthresh: 0.5,
                lthresh: 0.5,
            },
            TextureKind::FbmBump {
                offset: 0.0,
                scale: 1.0,
                h: 0.5,
                lambda: -2.0,
                octaves: 4,
            },
            TextureKind::Bump { scale: f32::NAN },
        ];
        for kind in bad {
            match loader.load(&at(kind.clone()), &marked) {
                Err(Error::Scene { location, .. }) => {
                    assert_eq!(location, SourceLocation::new("k.ray", 2, 2))
                }
                other => panic!("expected an error for {kind:?}, got {other:?}"),
            }
        }
    }

    #[test]
    fn footprint_converts_by_the_parametric_speed() {
        let ctx = TextureContext {
            dpdu: Vec3::new(0.0, 4.0, 0.0),
            dpdv: Vec3::new(0.5, 0.0, 0.0),
            footprint: 2.0,
            ..TextureContext::default()
        };
        assert_eq!(footprint_in_uv(&ctx), (0.5, 4.0));
        let unknown = TextureContext {
            footprint: 2.0,
            ..TextureContext::default()
        };
        assert_eq!(footprint_in_uv(&unknown), (0.0, 0.0));
        let point = TextureContext {
            footprint: 0.0,
            ..ctx
        };
        assert_eq!(footprint_in_uv(&point), (0.0, 0.0));
    }

    fn close2(a: Vec2, b: Vec2, tolerance: f32) -> bool {
        (a.x - b.x).abs() <= tolerance && (a.y - b.y).abs() <= tolerance
    }

    #[test]
    fn a_tilted_ray_stretches_the_footprint_along_its_projection_only() {
        // A floor z = 0 seen at 14° above it: cos θ = 0.25.
        let sin = 0.25f32;
        let cos_in_plane = (1.0 - sin * sin).sqrt();
        let ctx = TextureContext {
            normal: Vec3::Z,
            dpdu: Vec3::X,
            dpdv: Vec3::Y,
            ray_dir: Vec3::new(0.0, cos_in_plane, -sin) * 3.0, // any length
            cone_width: 0.1,
            footprint: 0.4,
            ..TextureContext::default()
        };
        let (major, minor) = footprint_ellipse(&ctx).expect("a footprint");
        // Major: along +y (the ray's projection), 0.05 / 0.25 long.
        assert!(
            (major - Vec3::new(0.0, 0.2, 0.0)).length() < 1e-5,
            "{major:?}"
        );
        // Minor: across, the cone's half width.
        assert!((minor.length() - 0.05).abs() < 1e-6 && minor.dot(Vec3::Y).abs() < 1e-6);
        assert!(minor.dot(Vec3::Z).abs() < 1e-6);
        // In (u, v), with derivatives of length 1: the same, and the box is
        // 0.1 wide in u, 0.4 in v, where the isotropic one is 0.4 in both.
        let (a, b) = footprint_ellipse_in_uv(&ctx).unwrap();
        assert!(close2(a, Vec2::new(0.0, 0.2), 1e-5));
        assert!((b.x.abs() - 0.05).abs() < 1e-5 && b.y.abs() < 1e-6);
        let (box_u, box_v) = footprint_box_in_uv(&ctx);
        assert!((box_u - 0.1).abs() < 1e-5 && (box_v - 0.4).abs() < 1e-5);
        assert_eq!(footprint_in_uv(&ctx), (0.4, 0.4));
        // Grazing: the stretch stops at 1 / MIN_FOOTPRINT_COS.
        let grazing = TextureContext {
            ray_dir: Vec3::new(0.0, 1.0, -1e-4),
            ..ctx
        };
        let (major, _) = footprint_ellipse(&grazing).unwrap();
        assert!((major.length() - 0.05 / MIN_FOOTPRINT_COS).abs() < 1e-4);
    }

    #[test]
    fn without_a_ray_direction_the_footprint_is_a_disc() {
        let ctx = TextureContext {
            normal: Vec3::new(0.0, 0.6, 0.8),
            footprint: 0.5,
            ..TextureContext::default()
        };
        let (a, b) = footprint_ellipse(&ctx).unwrap();
        for axis in [a, b] {
            assert!((axis.length() - 0.25).abs() < 1e-6);
            assert!(axis.dot(ctx.normal).abs() < 1e-6);
        }
        assert!(a.dot(b).abs() < 1e-6);
        assert_eq!(footprint_ellipse(&TextureContext::default()), None);
    }

    #[test]
    fn world_vectors_reach_uv_by_least_squares_on_skewed_derivatives() {
        // Non-orthogonal, unequal derivatives: the exact inverse on their plane.
        let ctx = TextureContext {
            dpdu: Vec3::new(2.0, 0.0, 0.0),
            dpdv: Vec3::new(1.0, 1.0, 0.0),
            ..TextureContext::default()
        };
        let vector = ctx.dpdu * 3.0 - ctx.dpdv * 0.5;
        assert!(close2(
            world_to_uv(&ctx, vector),
            Vec2::new(3.0, -0.5),
            1e-5
        ));
        // Off the plane: the normal component is ignored.
        let lifted = vector + Vec3::Z * 7.0;
        assert!(close2(
            world_to_uv(&ctx, lifted),
            Vec2::new(3.0, -0.5),
            1e-5
        ));
        // Parallel derivatives: each projected alone, no NaN.
        let parallel = TextureContext {
            dpdu: Vec3::X,
            dpdv: Vec3::X * 2.0,
            ..TextureContext::default()
        };
        assert!(close2(
            world_to_uv(&parallel, Vec3::X),
            Vec2::new(1.0, 0.5),
            1e-6
        ));
        // A zero derivative point-samples its direction.
        let flat = TextureContext {
            dpdu: Vec3::X,
            ..TextureContext::default()
        };
        assert!(close2(
            world_to_uv(&flat, Vec3::new(1.0, 1.0, 0.0)),
            Vec2::new(1.0, 0.0),
            1e-6
        ));
    }

    #[test]
    fn the_anisotropic_box_is_never_wider_than_the_isotropic_one() {
        // Random tilts, ray directions and (non-orthogonal) derivatives, with
        // `footprint` set as the integrator sets it.
        let mut state = 0x1234_5678u32;
        let mut random = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state as f32 / u32::MAX as f32 * 2.0 - 1.0
        };
        for _ in 0..500 {
            let mut vector = || Vec3::new(random(), random(), random());
            let normal = vector().try_normalize().unwrap_or(Vec3::Z);
            let (t, s) = normal.orthonormal_basis();
            let dpdu = t * 2.0;
            let dpdv = t * 0.3 + s * 0.7;
            let Some(ray_dir) = vector().try_normalize() else {
                continue;
            };
            let cone_width = 0.01;
            let cos = ray_dir.dot(normal).abs().max(MIN_FOOTPRINT_COS);
            let ctx = TextureContext {
                normal,
                dpdu,
                dpdv,
                ray_dir,
                cone_width,
                footprint: cone_width / cos,
                ..TextureContext::default()
            };
            let (box_u, box_v) = footprint_box_in_uv(&ctx);
            // The disc of the same width laid in the plane, in (u, v): its
            // box is the old per-direction widths when dpdu ⟂ dpdv; here they
            // are not, so compare with the disc's own box.
            let disc = TextureContext {
                ray_dir: Vec3::ZERO,
                ..ctx
            };
            let (disc_u, disc_v) = footprint_box_in_uv(&disc);
            assert!(box_u <= disc_u * 1.0001 && box_v <= disc_v * 1.0001);
            assert!(box_u > 0.0 && box_v > 0.0);
        }
    }

    #[test]
    fn blending_is_linear_in_every_coefficient() {
        let a = Surface {
            ambient: Color::splat(0.2),
            diffuse: Color::new(1.0, 0.0, 0.0),
            specpow: 10.0,
            reflect: 0.0,
            index: 1.0,
            glossy: Some(Some(100.0)),
            ..Surface::default()
        };
        let b = Surface {
            ambient: Color::splat(0.6),
            diffuse: Color::new(0.0, 1.0, 0.0),
            specpow: 30.0,
            reflect: 1.0,
            index: 2.0,
            glossy: Some(None), // = specpow 30
            noshadow: true,
            ..Surface::default()
        };
        let mut blended = a.clone();
        blend_surfaces(&mut blended, &b, 0.25);
        assert!((blended.ambient - Color::splat(0.3)).abs().max_component() < 1e-6);
        assert!(
            (blended.diffuse - Color::new(0.75, 0.25, 0.0))
                .abs()
                .max_component()
                < 1e-6
        );
        assert!((blended.specpow - 15.0).abs() < 1e-5);
        assert!((blended.reflect - 0.25).abs() < 1e-6);
        assert!((blended.index - 1.25).abs() < 1e-6);
        assert_eq!(blended.glossy, Some(Some(82.5)));
        assert!(!blended.noshadow);

        let mut untouched = a.clone();
        blend_surfaces(&mut untouched, &b, 0.0);
        assert_eq!(untouched, a);
        let mut replaced = a.clone();
        blend_surfaces(&mut replaced, &b, 1.0);
        assert_eq!(replaced, b);
    }

    /// Shading skips (u, v) and dP/du, dP/dv for a hit whose textures all
    /// say they do not read them: every solid pattern must then give the
    /// same bits whatever those hold, and the mapped ones must say they read.
    #[test]
    fn solid_textures_read_no_texture_coordinates() {
        let other = Surface {
            diffuse: Color::new(0.1, 0.7, 0.3),
            specular: Color::splat(0.4),
            ..Surface::default()
        };
        let map = Arc::new(
            ColorMap::parse(
                &(0..256)
                    .map(|i| format!("{i} {} 40\n", 255 - i))
                    .collect::<String>(),
                "ramp.map",
            )
            .unwrap(),
        );
        let solid = [
            Pattern::Checker(CheckerTexture::new(other.clone())),
            Pattern::Checker(CheckerTexture::new(other.clone()).with_filter(TextureFilter::Ewa)),
            Pattern::Blotch(BlotchTexture::new(0.3, other.clone())),
            Pattern::Bump(BumpTexture::new(0.8)),
            Pattern::Marble(MarbleTexture::new(Some(map.clone()))),
            Pattern::Fbm(FbmTexture::new(0.1, 0.9, 0.5, 2.0, 6, -0.5, None)),
            Pattern::FbmBump(FbmBumpTexture::new(0.0, 0.4, 0.5, 2.0, 5)),
            Pattern::Wood(WoodTexture),
            Pattern::Gloss(GlossTexture::new(0.7)),
            Pattern::Cloud(CloudTexture::new(1.0, 0.5, 2.0, 6, 0.4, 0.6, 1.0)),
            Pattern::Sky(SkyTexture::new(1.0, 0.5, 2.0, 6, 0.3, 0.7)),
            Pattern::Mount(MountTexture::new(map, 0.3, 0.5)),
            Pattern::Windy(WindyTexture {
                scale: 1.0,
                wind_scale: 0.5,
                chaos_scale: 1.0,
                bump_scale: 0.3,
                octaves: 5,
                t_scale: 2.0,
                h_scale: 0.5,
                offset: 0.2,
            }),
        ];
        let bits = |s: &Surface, n: Vec3| {
            let c = |c: Color| [c.x, c.y, c.z].map(f32::to_bits);
            (
                c(s.ambient),
                c(s.diffuse),
                c(s.specular),
                s.glossy,
                [n.x, n.y, n.z].map(f32::to_bits),
            )
        };
        for pattern in solid {
            let texture = Texture::new(pattern);
            assert!(!texture.reads_uv(), "{texture:?}");
            for i in 0..200 {
                let f = i as f32;
                let bare = TextureContext {
                    point: Vec3::new(0.37 * f - 20.0, (0.61 * f).sin() * 5.0, 0.013 * f),
                    normal: Vec3::new(0.1, -0.2, 1.0).normalize(),
                    footprint: 0.01 * (1.0 + (f * 0.3).cos()),
                    cone_width: 0.004,
                    ray_dir: Vec3::new(0.3, 0.9, -0.4).normalize(),
                    ray_origin: Vec3::new(0.0, -8.0, 3.0),
                    ..TextureContext::default()
                };
                let full = TextureContext {
                    uv: Vec2::new(f * 0.7, -f),
                    dpdu: Vec3::new(2.0, 0.5, 0.0),
                    dpdv: Vec3::new(0.0, -1.0, 3.0),
                    ..bare
                };
                let start = Surface {
                    ambient: Color::splat(0.2),
                    diffuse: Color::new(0.8, 0.6, 0.4),
                    ..Surface::default()
                };
                let (mut a, mut b) = (start.clone(), start);
                let (mut na, mut nb) = (bare.normal, bare.normal);
                texture.apply(&bare, &mut a, &mut na);
                texture.apply(&full, &mut b, &mut nb);
                assert_eq!(bits(&a, na), bits(&b, nb), "{texture:?} at {i}");
            }
        }
        let mapped = [
            Pattern::Brick(BrickTexture::new(other.clone(), 2.0, 1.0, 0.2)),
            Pattern::Stripe(StripeTexture::new(other, 0.1, 0.5, TextureMapping::Uv)),
        ];
        for pattern in mapped {
            assert!(Texture::new(pattern).reads_uv());
        }
    }
}
