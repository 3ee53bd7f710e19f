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
use crate::math::Vec3;

use super::TextureContext;

/// World ↔ model, for an object placed inside transformed objects.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Frame {
    to_local: Transform,
    to_outer: Transform,
    /// How much lengths grow going to the local space (the cube root of the
    /// volume ratio): footprints are world widths.
    length_scale: f32,
}

impl Frame {
    /// `None` for the identity (no work at the hit); `Err` if singular.
    fn new(local_to_outer: &Transform) -> Result<Option<Frame>, ()> {
        if local_to_outer.is_identity() {
            return Ok(None);
        }
        let to_local = local_to_outer.inverse().ok_or(())?;
        Ok(Some(Frame {
            to_local,
            to_outer: *local_to_outer,
            length_scale: to_local.determinant().abs().cbrt(),
        }))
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

    /// The context with point, normal, derivatives, ray direction and
    /// footprint in the local space.
    #[inline]
    fn context_to_local(&self, ctx: &TextureContext) -> TextureContext {
        TextureContext {
            point: self.to_local.apply_point(ctx.point),
            normal: self.normal_to_local(ctx.normal),
            uv: ctx.uv,
            dpdu: self.to_local.apply_vector(ctx.dpdu),
            dpdv: self.to_local.apply_vector(ctx.dpdv),
            footprint: ctx.footprint * self.length_scale,
            ray_dir: self.to_local.apply_vector(ctx.ray_dir),
            cone_width: ctx.cone_width * self.length_scale,
            ray_origin: self.to_local.apply_point(ctx.ray_origin),
            stratum: ctx.stratum,
        }
    }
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
        MotionFrame(Frame {
            to_local: to_rest,
            to_outer: from_rest,
            length_scale: to_rest.determinant().abs().cbrt(),
        })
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
        Ok((model.is_some() || texture.is_some()).then_some(TextureSpace { model, texture }))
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

    /// A model-space context with its point (and the normal and footprint
    /// used to filter) in texture space, for the solid textures.
    #[inline]
    pub(super) fn solid(&self, model: &TextureContext) -> TextureContext {
        match &self.texture {
            Some(frame) => TextureContext {
                point: frame.to_local.apply_point(model.point),
                normal: frame.normal_to_local(model.normal),
                footprint: model.footprint * frame.length_scale,
                ray_dir: frame.to_local.apply_vector(model.ray_dir),
                cone_width: model.cone_width * frame.length_scale,
                ray_origin: frame.to_local.apply_point(model.ray_origin),
                ..*model
            },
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
    fn singular_transforms_are_errors() {
        let flat = Transform::from_axis_images(Vec3::X, Vec3::X, Vec3::Z, Vec3::ZERO);
        assert!(TextureSpace::new(&Transform::IDENTITY, &flat).is_err());
        assert!(TextureSpace::new(&flat, &Transform::IDENTITY).is_err());
    }
}
