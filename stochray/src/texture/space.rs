//! Rayshade's texture space: where a texture looks its point up.
//!
//! Rayshade (`surfshade.c`, `texture.c`) applies an object's textures with the
//! hit point expressed in the space the object is *placed in*: its own
//! transforms have been applied, those of the objects that contain it (a
//! `list`, a CSG object, a named object's instances) have not. So the textures
//! of a named object's parts move with every instance, and the textures of a
//! list move with the list, while a texture written after a top-level
//! object's own `translate` stays put in the world. A texture's own transforms
//! (`texture checker red scale 2 2 2`) then move the texture: the point is
//! carried by their inverse. The normal stays in the object's placed ("model")
//! space, as Rayshade passes it; (u, v) of a mapped texture are computed at
//! the model-space point and carried by the inverse of the texture's
//! transforms as the point (u, v, 0).

use crate::geometry::Transform;
use crate::math::{RayshadeMatrix, Vec3};

use super::{footprint_ellipse, TextureContext};

/// World ↔ model, for an object placed inside transformed objects.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Frame {
    to_local: Transform,
    to_outer: Transform,
    /// How much lengths grow going to the local space (the cube root of the
    /// volume ratio): footprints are world widths.
    length_scale: f32,
    /// Whether `to_local` scales every direction alike (a turn and a uniform
    /// scale): a footprint's widths then just scale by `length_scale`. An
    /// uneven scale (a picture box `scale 600 550 1`) stretches the footprint
    /// more along some directions than others, and it is carried as an
    /// ellipse instead ([`Frame::footprint_to_local`]).
    similar: bool,
}

impl Frame {
    /// `None` for the identity (no work at the hit); `Err` if singular.
    fn new(local_to_outer: &Transform) -> Result<Option<Frame>, ()> {
        if local_to_outer.is_identity() {
            return Ok(None);
        }
        let to_local = local_to_outer.inverse().ok_or(())?;
        Ok(Some(Frame::between(to_local, *local_to_outer)))
    }

    fn between(to_local: Transform, to_outer: Transform) -> Frame {
        let length_scale = to_local.determinant().abs().cbrt();
        Frame {
            to_local,
            to_outer,
            length_scale,
            similar: scales_evenly(&to_local, length_scale),
        }
    }

    #[inline]
    fn normal_to_local(&self, n: Vec3) -> Vec3 {
        self.to_outer
            .apply_transpose(n)
            .try_normalize()
            .unwrap_or(n)
    }

    #[inline]
    fn normal_to_outer(&self, n: Vec3) -> Vec3 {
        self.to_local
            .apply_transpose(n)
            .try_normalize()
            .unwrap_or(n)
    }

    /// The footprint in the local space: `(footprint, footprint_axes,
    /// cone_width)` of [`TextureContext`]. A linear map takes the footprint
    /// ellipse to an ellipse (its semi-axes map as vectors), but not a cone's
    /// width to a width: under an uneven scale the ellipse is carried itself,
    /// and the isotropic width becomes the longest extent of the disc it
    /// stands for.
    #[inline]
    fn footprint_to_local(&self, ctx: &TextureContext) -> (f32, Option<(Vec3, Vec3)>, f32) {
        let carried = |axes: Option<(Vec3, Vec3)>| {
            axes.map(|(a, b)| (self.to_local.apply_vector(a), self.to_local.apply_vector(b)))
        };
        let cone_width = ctx.cone_width * self.length_scale;
        if self.similar {
            let footprint = ctx.footprint * self.length_scale;
            return (footprint, carried(ctx.footprint_axes), cone_width);
        }
        let axes = carried(footprint_ellipse(ctx));
        let footprint = match ctx.normal.try_normalize() {
            Some(n) => {
                let (t, b) = n.orthonormal_basis();
                let stretch =
                    longest_semi_axis(self.to_local.apply_vector(t), self.to_local.apply_vector(b));
                ctx.footprint * stretch
            }
            None => ctx.footprint * self.length_scale,
        };
        (footprint, axes, cone_width)
    }

    /// The context with point, normal, derivatives, ray direction and
    /// footprint in the local space.
    #[inline]
    fn context_to_local(&self, ctx: &TextureContext) -> TextureContext {
        let (footprint, footprint_axes, cone_width) = self.footprint_to_local(ctx);
        TextureContext {
            point: self.to_local.apply_point(ctx.point),
            normal: self.normal_to_local(ctx.normal),
            uv: ctx.uv,
            dpdu: self.to_local.apply_vector(ctx.dpdu),
            dpdv: self.to_local.apply_vector(ctx.dpdv),
            footprint,
            footprint_axes,
            ray_dir: self.to_local.apply_vector(ctx.ray_dir),
            cone_width,
            ray_origin: self.to_local.apply_point(ctx.ray_origin),
            stratum: ctx.stratum,
            time: ctx.time,
        }
    }
}

/// Whether the linear part of `t` maps every unit vector to length `scale`
/// (its columns orthogonal and `scale` long, to single-precision roundoff).
fn scales_evenly(t: &Transform, scale: f32) -> bool {
    let column = |j: usize| Vec3::new(t.rows[0][j], t.rows[1][j], t.rows[2][j]);
    let (x, y, z) = (column(0), column(1), column(2));
    let s2 = scale * scale;
    let tolerance = 1e-4 * s2;
    let close = |a: f32, b: f32| (a - b).abs() <= tolerance;
    close(x.dot(x), s2)
        && close(y.dot(y), s2)
        && close(z.dot(z), s2)
        && close(x.dot(y), 0.0)
        && close(y.dot(z), 0.0)
        && close(z.dot(x), 0.0)
}

/// The longest semi-axis of the ellipse with conjugate semi-axes `a`, `b`:
/// the square root of the larger eigenvalue of their Gram matrix
/// [[a·a, a·b], [a·b, b·b]].
fn longest_semi_axis(a: Vec3, b: Vec3) -> f32 {
    let (aa, ab, bb) = (a.dot(a), a.dot(b), b.dot(b));
    let half_trace = 0.5 * (aa + bb);
    let det = aa * bb - ab * ab;
    (half_trace + (half_trace * half_trace - det).max(0.0).sqrt()).sqrt()
}

/// The motion of an object that moves while the shutter is open, for the
/// textures inside it: they were placed where the object is when the shutter
/// opens, so a hit at a later time is carried back there first (by
/// T_open ∘ T_t⁻¹, see `geometry::MovingShape::rest_placement`), and a normal
/// a texture changed comes back by the inverse. Built per hit, only on moving
/// objects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionFrame(Frame);

impl MotionFrame {
    /// `to_rest`: world at the ray's time → world at the opening;
    /// `from_rest` its inverse.
    #[inline]
    pub fn new(to_rest: Transform, from_rest: Transform) -> MotionFrame {
        MotionFrame(Frame::between(to_rest, from_rest))
    }

    /// The context (point, normal, derivatives, ray, footprint) where the
    /// object was at the opening, and the shading normal there.
    #[inline]
    pub fn to_rest(&self, ctx: &TextureContext, normal: Vec3) -> (TextureContext, Vec3) {
        (self.0.context_to_local(ctx), self.0.normal_to_local(normal))
    }

    /// A shading normal changed at rest, back on the object at the ray's time.
    #[inline]
    pub fn normal_from_rest(&self, normal: Vec3) -> Vec3 {
        self.0.normal_to_outer(normal)
    }
}

/// Where one texture of one object is evaluated. Built once per material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureSpace {
    /// World → the object's placed space; `None` when that is the world.
    model: Option<Frame>,
    /// Model → texture (the inverse of the texture's own transforms); `None`
    /// for a texture without transforms.
    texture: Option<Frame>,
    /// The same map as Rayshade computes it in double precision, for a
    /// texture whose own transforms turn ([`TextureSpace::with_rayshade_turn`]).
    rayshade_turn: Option<RayshadeMatrix>,
}

impl TextureSpace {
    /// `model_to_world`: the transforms of the objects enclosing the textured
    /// object (not its own); `texture_transform`: the texture's own transforms.
    /// `None` when both are the identity (the texture then reads world space
    /// directly). An error names the singular transform.
    pub fn new(
        model_to_world: &Transform,
        texture_transform: &Transform,
    ) -> Result<Option<TextureSpace>, String> {
        let model = Frame::new(model_to_world)
            .map_err(|()| "the enclosing object's transforms are not invertible".to_owned())?;
        let texture = Frame::new(texture_transform)
            .map_err(|()| "the texture's transforms are not invertible".to_owned())?;
        Ok(
            (model.is_some() || texture.is_some()).then_some(TextureSpace {
                model,
                texture,
                rayshade_turn: None,
            }),
        )
    }

    /// The space with Rayshade's own double-precision model → texture matrix
    /// (the inverse it builds of the texture's transforms) beside stochray's.
    pub fn with_rayshade_turn(self, model_to_texture: RayshadeMatrix) -> TextureSpace {
        TextureSpace {
            rayshade_turn: Some(model_to_texture),
            ..self
        }
    }

    /// [`TextureSpace::with_rayshade_turn`]'s matrix, if any.
    #[inline]
    pub(super) fn rayshade_turn(&self) -> Option<&RayshadeMatrix> {
        self.rayshade_turn.as_ref()
    }

    /// The context in model space, and the shading normal there.
    #[inline]
    pub(super) fn in_model_space(
        &self,
        ctx: &TextureContext,
        normal: Vec3,
    ) -> (TextureContext, Vec3) {
        match &self.model {
            Some(frame) => (frame.context_to_local(ctx), frame.normal_to_local(normal)),
            None => (*ctx, normal),
        }
    }

    /// A shading normal changed in model space, back in the world.
    #[inline]
    pub(super) fn normal_to_world(&self, normal: Vec3) -> Vec3 {
        match &self.model {
            Some(frame) => frame.normal_to_outer(normal),
            None => normal,
        }
    }

    /// Model → texture space (the inverse of the texture's own transforms);
    /// `None` for a texture without transforms.
    #[inline]
    pub(super) fn model_to_texture(&self) -> Option<&Transform> {
        self.texture.as_ref().map(|frame| &frame.to_local)
    }

    /// A model-space context with its point (and the normal and footprint
    /// used to filter) in texture space, for the solid textures.
    #[inline]
    pub(super) fn solid(&self, model: &TextureContext) -> TextureContext {
        match &self.texture {
            Some(frame) => {
                let (footprint, footprint_axes, cone_width) = frame.footprint_to_local(model);
                TextureContext {
                    point: frame.to_local.apply_point(model.point),
                    normal: frame.normal_to_local(model.normal),
                    footprint,
                    footprint_axes,
                    ray_dir: frame.to_local.apply_vector(model.ray_dir),
                    cone_width,
                    ray_origin: frame.to_local.apply_point(model.ray_origin),
                    ..*model
                }
            }
            None => *model,
        }
    }

    /// A mapped context's (u, v) carried into texture space as the point
    /// (u, v, 0), with ∂P/∂u and ∂P/∂v by the chain rule through the texture's
    /// transforms, so footprints stay true.
    #[inline]
    pub(super) fn mapped(&self, mapped: TextureContext) -> TextureContext {
        let Some(frame) = &self.texture else {
            return mapped;
        };
        let uv = frame
            .to_local
            .apply_point(Vec3::new(mapped.uv.x, mapped.uv.y, 0.0));
        // (u, v) as a function of the texture's (u', v'): the outer transform.
        let m = &frame.to_outer.rows;
        TextureContext {
            uv: crate::math::Vec2::new(uv.x, uv.y),
            dpdu: mapped.dpdu * m[0].x + mapped.dpdv * m[1].x,
            dpdv: mapped.dpdu * m[0].y + mapped.dpdv * m[1].y,
            ..mapped
        }
    }
}

/// The space of a texture whose own transforms change while the shutter is
/// open (`texture checker s translate (time) 0 0`): Rayshade takes them at
/// every ray's time. The enclosing objects' frame is fixed; the texture's
/// transform is tabled at evenly spaced times over the shutter, as a moving
/// object's is (`geometry::moving`), and blended between the two keys around
/// the hit's time.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimatedTextureSpace {
    model: Option<Frame>,
    open: f32,
    segments_per_time: f32,
    /// The texture's transform (texture to model space) at the keys.
    keys: Box<[Transform]>,
    /// The space at the opening, for a blend of keys that is singular.
    at_open: TextureSpace,
}

impl AnimatedTextureSpace {
    /// `keys[i]`: the texture's transform at `open + shutter × i / (n − 1)`.
    /// An error names a singular transform; `None` for fewer than two keys
    /// or a shutter that is not positive.
    pub fn new(
        model_to_world: &Transform,
        open: f32,
        shutter: f32,
        keys: Vec<Transform>,
    ) -> Result<Option<AnimatedTextureSpace>, String> {
        if keys.len() < 2 || !(shutter > 0.0 && shutter.is_finite()) {
            return Ok(None);
        }
        let model = Frame::new(model_to_world)
            .map_err(|()| "the enclosing object's transforms are not invertible".to_owned())?;
        let singular = || "the texture's animated transforms are not invertible".to_owned();
        if keys.iter().any(|k| k.inverse().is_none()) {
            return Err(singular());
        }
        let texture = Frame::new(&keys[0]).map_err(|()| singular())?;
        Ok(Some(AnimatedTextureSpace {
            model,
            open,
            segments_per_time: (keys.len() - 1) as f32 / shutter,
            keys: keys.into_boxed_slice(),
            at_open: TextureSpace {
                model,
                texture,
                rayshade_turn: None,
            },
        }))
    }

    /// The texture's space at `time` (clamped to the shutter interval).
    #[inline]
    pub(super) fn at(&self, time: f32) -> TextureSpace {
        let last = self.keys.len() - 1;
        let position = ((time - self.open) * self.segments_per_time).clamp(0.0, last as f32);
        // A NaN time clamps to NaN, which `as` turns into key 0.
        let key = (position as usize).min(last - 1);
        let blend = self.keys[key].lerp(&self.keys[key + 1], position - key as f32);
        match Frame::new(&blend) {
            Ok(texture) => TextureSpace {
                model: self.model,
                texture,
                rayshade_turn: None,
            },
            Err(()) => self.at_open,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).abs().max_component() < 1e-5
    }

    #[test]
    fn identities_need_no_space() {
        assert_eq!(
            TextureSpace::new(&Transform::IDENTITY, &Transform::IDENTITY),
            Ok(None)
        );
    }

    #[test]
    fn the_point_goes_back_through_the_enclosing_then_the_texture_transforms() {
        let enclosing = Transform::translate(Vec3::new(10.0, 0.0, 0.0));
        let texture = Transform::scale(Vec3::splat(2.0));
        let space = TextureSpace::new(&enclosing, &texture).unwrap().unwrap();
        let ctx = TextureContext {
            point: Vec3::new(12.0, 4.0, -6.0),
            normal: Vec3::Z,
            footprint: 1.0,
            ..TextureContext::default()
        };
        let (model, _) = space.in_model_space(&ctx, Vec3::Z);
        assert!(close(model.point, Vec3::new(2.0, 4.0, -6.0)));
        let solid = space.solid(&model);
        assert!(close(solid.point, Vec3::new(1.0, 2.0, -3.0)));
        assert!((solid.footprint - 0.5).abs() < 1e-6);
    }

    #[test]
    fn normals_go_to_model_space_and_back() {
        let rotate = Transform::rotate(Vec3::Z, 90.0).unwrap();
        let space = TextureSpace::new(&rotate, &Transform::IDENTITY)
            .unwrap()
            .unwrap();
        // The world's +y is the model's +x after a quarter turn about z.
        let (_, n) = space.in_model_space(&TextureContext::default(), Vec3::Y);
        assert!(close(n, Vec3::X), "{n:?}");
        assert!(close(space.normal_to_world(n), Vec3::Y));
    }

    #[test]
    fn mapped_coordinates_follow_the_texture_transforms() {
        // A texture scaled by 2 in u and moved by 1 in v.
        let texture = Transform::scale(Vec3::new(2.0, 1.0, 1.0))
            .then(&Transform::translate(Vec3::new(0.0, 1.0, 0.0)));
        let space = TextureSpace::new(&Transform::IDENTITY, &texture)
            .unwrap()
            .unwrap();
        let mapped = space.mapped(TextureContext {
            uv: Vec2::new(3.0, 2.5),
            dpdu: Vec3::X,
            dpdv: Vec3::Y,
            ..TextureContext::default()
        });
        assert!((mapped.uv.x - 1.5).abs() < 1e-6 && (mapped.uv.y - 1.5).abs() < 1e-6);
        // One unit of u' is two of u: the point moves twice as far.
        assert!(close(mapped.dpdu, Vec3::new(2.0, 0.0, 0.0)));
        assert!(close(mapped.dpdv, Vec3::Y));
    }

    #[test]
    fn motion_frames_carry_the_hit_to_rest_and_normals_back() {
        // The object turned a quarter about z and moved 5 along x since the
        // opening: world at t → at the opening undoes both.
        let from_rest = Transform::rotate(Vec3::Z, 90.0)
            .unwrap()
            .then(&Transform::translate(Vec3::new(5.0, 0.0, 0.0)));
        let to_rest = from_rest.inverse().unwrap();
        let motion = MotionFrame::new(to_rest, from_rest);
        let ctx = TextureContext {
            point: Vec3::new(5.0, 1.0, 0.0),
            normal: Vec3::Y,
            dpdu: Vec3::new(0.0, 2.0, 0.0),
            ray_dir: Vec3::new(0.0, -1.0, 0.0),
            ray_origin: Vec3::new(5.0, 4.0, 0.0),
            footprint: 0.5,
            ..TextureContext::default()
        };
        let (rest, n) = motion.to_rest(&ctx, Vec3::Y);
        assert!(close(rest.point, Vec3::X), "{:?}", rest.point);
        assert!(close(rest.normal, Vec3::X) && close(n, Vec3::X));
        assert!(close(rest.dpdu, Vec3::new(2.0, 0.0, 0.0)));
        assert!(close(rest.ray_dir, -Vec3::X));
        assert!(close(rest.ray_origin, Vec3::new(4.0, 0.0, 0.0)));
        assert!((rest.footprint - 0.5).abs() < 1e-6);
        // A normal tilted at rest toward +y comes back tilted toward −x.
        let tilted = Vec3::new(1.0, 1.0, 0.0).normalize();
        let back = motion.normal_from_rest(tilted);
        assert!(
            close(back, Vec3::new(-1.0, 1.0, 0.0).normalize()),
            "{back:?}"
        );
    }

    #[test]
    fn an_uneven_scale_carries_the_footprint_as_an_ellipse() {
        // A picture box scaled 600 × 550 × 1 (the tutorial's IMAGE.RAY), seen
        // head-on: a footprint 11 world units wide is 11/600 of the model's
        // unit across x and 11/550 across y; its longest extent is 11/550.
        let enclosing = Transform::scale(Vec3::new(600.0, 550.0, 1.0));
        let space = TextureSpace::new(&enclosing, &Transform::IDENTITY)
            .unwrap()
            .unwrap();
        let ctx = TextureContext {
            point: Vec3::new(300.0, 275.0, 0.0),
            normal: Vec3::Z,
            footprint: 11.0,
            ray_dir: -Vec3::Z,
            cone_width: 11.0,
            ..TextureContext::default()
        };
        let (model, _) = space.in_model_space(&ctx, Vec3::Z);
        assert!(
            (model.footprint - 11.0 / 550.0).abs() < 1e-6,
            "{}",
            model.footprint
        );
        let (a, b) = super::footprint_ellipse(&model).unwrap();
        // Conjugate semi-axes: the box around them is half the widths.
        let half_x = (a.x * a.x + b.x * b.x).sqrt();
        let half_y = (a.y * a.y + b.y * b.y).sqrt();
        assert!((half_x - 5.5 / 600.0).abs() < 1e-6, "{half_x}");
        assert!((half_y - 5.5 / 550.0).abs() < 1e-6, "{half_y}");
        // A turn and a uniform scale keep the plain width, scaled.
        let even = Transform::rotate(Vec3::Z, 30.0)
            .unwrap()
            .then(&Transform::scale(Vec3::splat(4.0)));
        let space = TextureSpace::new(&even, &Transform::IDENTITY)
            .unwrap()
            .unwrap();
        let (model, _) = space.in_model_space(&ctx, Vec3::Z);
        assert_eq!(model.footprint_axes, None);
        assert!((model.footprint - 11.0 / 4.0).abs() < 1e-5);
    }

    #[test]
    fn an_animated_texture_space_is_taken_at_the_hit_time() {
        // `translate (time) 0 0` over a shutter from 1 to 1.5, two keys.
        let keys = vec![
            Transform::translate(Vec3::new(1.0, 0.0, 0.0)),
            Transform::translate(Vec3::new(1.5, 0.0, 0.0)),
        ];
        let animated = AnimatedTextureSpace::new(&Transform::IDENTITY, 1.0, 0.5, keys)
            .unwrap()
            .unwrap();
        let ctx = TextureContext {
            point: Vec3::new(2.0, 0.0, 0.0),
            ..TextureContext::default()
        };
        for (time, x) in [(1.0, 1.0), (1.2, 0.8), (1.5, 0.5), (9.0, 0.5), (0.0, 1.0)] {
            let space = animated.at(time);
            let (model, _) = space.in_model_space(&ctx, Vec3::Z);
            let solid = space.solid(&model);
            assert!(
                close(solid.point, Vec3::new(x, 0.0, 0.0)),
                "{time}: {solid:?}"
            );
        }
        let flat = Transform::scale(Vec3::new(0.0, 1.0, 1.0));
        let keys = vec![Transform::IDENTITY, flat];
        assert!(AnimatedTextureSpace::new(&Transform::IDENTITY, 0.0, 1.0, keys).is_err());
    }

    #[test]
    fn singular_transforms_are_errors() {
        let flat = Transform::from_axis_images(Vec3::X, Vec3::X, Vec3::Z, Vec3::ZERO);
        assert!(TextureSpace::new(&Transform::IDENTITY, &flat).is_err());
        assert!(TextureSpace::new(&flat, &Transform::IDENTITY).is_err());
    }
}
