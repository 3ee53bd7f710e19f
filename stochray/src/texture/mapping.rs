//! Rayshade's texture mappings (`mapping.c`): how a point of the texture
//! space becomes (u, v) for the textures that need it (`image`, `stripe`,
//! `brick`).
//!
//! Besides (u, v), each mapping gives the true derivatives ∂P/∂u and ∂P/∂v
//! (world units per unit of u and v), which the footprint filter needs
//! ([`super::footprint_in_uv`]) and whose directions tilt bumped normals.
//! Rayshade gives unit axes instead; the directions agree.

use super::TextureContext;
use crate::math::{Vec2, Vec3};
use crate::scene::description::Mapping;

use std::f32::consts::{PI, TAU};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TextureMapping {
    /// The primitive's own (u, v).
    Uv,
    Spherical(Axes),
    Cylindrical(Axes),
    Planar(PlanarAxes),
}

/// An orthonormal frame at `origin`: `up` is the pole or cylinder axis,
/// `u_axis` where u = 0, `v_axis` = up × u_axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes {
    origin: Vec3,
    up: Vec3,
    u_axis: Vec3,
    v_axis: Vec3,
}

/// P = u·u_axis + v·v_axis + w·normal, solved for (u, v) through the rows of
/// the inverse matrix. The origin is not used: Rayshade (`LinearMapping`)
/// builds the matrix with the origin as its translation but applies it with
/// `VecTransform`, which leaves translations out, so `map planar ORIGIN V U`
/// reads (u, v) from the texture space's own origin whatever ORIGIN says (seen
/// in Rayshade 4.0.6's images).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarAxes {
    u_axis: Vec3,
    v_axis: Vec3,
    to_u: Vec3,
    to_v: Vec3,
}

impl TextureMapping {
    /// Resolves a description; degenerate axes (zero, or `up` parallel to
    /// `u_axis`) are an error message for the caller to locate.
    pub fn new(mapping: &Mapping) -> Result<TextureMapping, String> {
        match *mapping {
            Mapping::Uv => Ok(TextureMapping::Uv),
            Mapping::Spherical { origin, up, u_axis } => {
                Ok(TextureMapping::Spherical(Axes::new(origin, up, u_axis)?))
            }
            Mapping::Cylindrical { origin, up, u_axis } => {
                Ok(TextureMapping::Cylindrical(Axes::new(origin, up, u_axis)?))
            }
            Mapping::Planar {
                origin: _,
                v_axis,
                u_axis,
            } => Ok(TextureMapping::Planar(PlanarAxes::new(u_axis, v_axis)?)),
        }
    }

    /// The context with (u, v) and its derivatives replaced by this mapping's.
    #[inline]
    pub fn apply(&self, ctx: &TextureContext) -> TextureContext {
        let p = ctx.texture_point();
        let (uv, dpdu, dpdv) = match self {
            TextureMapping::Uv => return *ctx,
            TextureMapping::Spherical(axes) => axes.spherical(p),
            TextureMapping::Cylindrical(axes) => axes.cylindrical(p),
            TextureMapping::Planar(axes) => axes.planar(p),
        };
        TextureContext {
            uv,
            dpdu,
            dpdv,
            ..*ctx
        }
    }
}

impl Axes {
    fn new(origin: Vec3, up: Vec3, u_axis: Vec3) -> Result<Axes, String> {
        let up_unit = up
            .try_normalize()
            .ok_or_else(|| "degenerate mapping: the up vector is zero".to_owned())?;
        let v_axis = up_unit.cross(u_axis).try_normalize().ok_or_else(|| {
            "degenerate mapping: the u axis is zero or parallel to the up vector".to_owned()
        })?;
        Ok(Axes {
            origin,
            up: up_unit,
            u_axis: v_axis.cross(up_unit),
            v_axis,
        })
    }

    /// Longitude and colatitude from the −up pole: u = θ/2π with θ from u_axis
    /// toward v_axis, v = φ/π with φ = 0 at −up.
    fn spherical(&self, p: Vec3) -> (Vec2, Vec3, Vec3) {
        let offset = p - self.origin;
        let radius = offset.length();
        if radius.is_nan() || radius <= 0.0 {
            return (Vec2::new(0.0, 0.0), Vec3::ZERO, Vec3::ZERO);
        }
        let d = offset / radius;
        let (x, y, z) = (self.u_axis.dot(d), self.v_axis.dot(d), self.up.dot(d));
        let phi = (-z).clamp(-1.0, 1.0).acos();
        let sin_phi = phi.sin();
        let theta = y.atan2(x).rem_euclid(TAU);
        let v = phi / PI;
        // At the poles the longitude is undefined; Rayshade sets u = 0.
        let u = if sin_phi < 1e-6 { 0.0 } else { theta / TAU };
        let (cos_t, sin_t) = (theta.cos(), theta.sin());
        let around = self.v_axis * cos_t - self.u_axis * sin_t;
        let meridian = (self.u_axis * cos_t + self.v_axis * sin_t) * phi.cos() + self.up * sin_phi;
        let dpdu = around * (TAU * radius * sin_phi);
        let dpdv = meridian * (PI * radius);
        (Vec2::new(u, v), dpdu, dpdv)
    }

    /// u = θ/2π about `up` from u_axis toward v_axis, v the height along `up`.
    fn cylindrical(&self, p: Vec3) -> (Vec2, Vec3, Vec3) {
        let offset = p - self.origin;
        let (x, y, v) = (
            self.u_axis.dot(offset),
            self.v_axis.dot(offset),
            self.up.dot(offset),
        );
        let radius = x.hypot(y);
        if radius < 1e-6 {
            return (Vec2::new(0.0, v), Vec3::ZERO, self.up);
        }
        let theta = y.atan2(x).rem_euclid(TAU);
        let tangent = self.v_axis * (x / radius) - self.u_axis * (y / radius);
        // Rayshade's ∂P/∂u points along up × P, the point taken from the
        // texture space's origin rather than the mapping's (`CylinderMapping`
        // crosses with `pos`, not with the offset): the tangent only for a
        // mapping centred at the origin. Bumps (`stripe`) tilt along it, so
        // keep its direction, with the true length 2πr for the footprint.
        let around = self.up.cross(p).try_normalize().unwrap_or(tangent);
        (Vec2::new(theta / TAU, v), around * (TAU * radius), self.up)
    }
}

impl PlanarAxes {
    fn new(u_axis: Vec3, v_axis: Vec3) -> Result<PlanarAxes, String> {
        let normal = u_axis.cross(v_axis);
        let det = normal.length_squared();
        if det.is_nan() || det <= 1e-12 || !det.is_finite() {
            return Err("degenerate mapping: the u and v axes are zero or parallel".to_owned());
        }
        // The rows of [u v n]⁻¹ that give u and v: (v × n)/det and (n × u)/det,
        // with det = (u × v)·n = |n|².
        Ok(PlanarAxes {
            u_axis,
            v_axis,
            to_u: v_axis.cross(normal) / det,
            to_v: normal.cross(u_axis) / det,
        })
    }

    fn planar(&self, p: Vec3) -> (Vec2, Vec3, Vec3) {
        (
            Vec2::new(self.to_u.dot(p), self.to_v.dot(p)),
            self.u_axis,
            self.v_axis,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(p: Vec3) -> TextureContext {
        TextureContext {
            point: p,
            normal: Vec3::Z,
            uv: Vec2::new(0.25, 0.75),
            dpdu: Vec3::X,
            dpdv: Vec3::Y,
            footprint: 0.0,
            ..TextureContext::default()
        }
    }

    fn map(mapping: &Mapping, p: Vec3) -> TextureContext {
        TextureMapping::new(mapping).unwrap().apply(&at(p))
    }

    fn close(a: Vec2, u: f32, v: f32) -> bool {
        (a.x - u).abs() < 1e-5 && (a.y - v).abs() < 1e-5
    }

    fn default_axes() -> (Vec3, Vec3, Vec3) {
        (Vec3::ZERO, Vec3::Z, Vec3::X)
    }

    #[test]
    fn uv_mapping_keeps_the_primitive_coordinates() {
        let ctx = map(&Mapping::Uv, Vec3::new(5.0, 6.0, 7.0));
        assert_eq!(ctx, at(Vec3::new(5.0, 6.0, 7.0)));
    }

    #[test]
    fn spherical_mapping_of_known_points() {
        let (origin, up, u_axis) = default_axes();
        let m = Mapping::Spherical { origin, up, u_axis };
        // Equator at +x: u = 0, v = 1/2; at +y a quarter turn; at −x half.
        assert!(close(map(&m, Vec3::X * 2.0).uv, 0.0, 0.5));
        assert!(close(map(&m, Vec3::Y).uv, 0.25, 0.5));
        assert!(close(map(&m, -Vec3::X).uv, 0.5, 0.5));
        assert!(close(map(&m, -Vec3::Y * 3.0).uv, 0.75, 0.5));
        // Poles: v = 0 at −up, 1 at +up.
        assert!(close(map(&m, -Vec3::Z).uv, 0.0, 0.0));
        assert!(close(map(&m, Vec3::Z).uv, 0.0, 1.0));
        // 45° above the equator at +x: v = 3/4.
        let p = Vec3::new(1.0, 0.0, 1.0);
        assert!(close(map(&m, p).uv, 0.0, 0.75));
    }

    #[test]
    fn spherical_mapping_follows_its_origin_and_axes() {
        // Up along +x, u = 0 along +y, centred at (1, 1, 1).
        let m = Mapping::Spherical {
            origin: Vec3::ONE,
            up: Vec3::X * 5.0,
            u_axis: Vec3::Y,
        };
        assert!(close(map(&m, Vec3::new(1.0, 2.0, 1.0)).uv, 0.0, 0.5));
        // v axis = up × u = x × y = z: a quarter turn.
        assert!(close(map(&m, Vec3::new(1.0, 1.0, 3.0)).uv, 0.25, 0.5));
        assert!(close(map(&m, Vec3::new(2.0, 1.0, 1.0)).uv, 0.0, 1.0));
    }

    #[test]
    fn cylindrical_mapping_of_known_points() {
        let (origin, up, u_axis) = default_axes();
        let m = Mapping::Cylindrical { origin, up, u_axis };
        assert!(close(map(&m, Vec3::new(2.0, 0.0, 0.5)).uv, 0.0, 0.5));
        assert!(close(map(&m, Vec3::new(0.0, 1.0, -2.0)).uv, 0.25, -2.0));
        assert!(close(map(&m, Vec3::new(-1.0, 0.0, 3.0)).uv, 0.5, 3.0));
        assert!(close(map(&m, Vec3::new(0.0, -1.0, 0.0)).uv, 0.75, 0.0));
        // A non-orthogonal u axis is made orthogonal to up (Rayshade's rule).
        let tilted = Mapping::Cylindrical {
            origin: Vec3::new(0.0, 0.0, 1.0),
            up: Vec3::Z,
            u_axis: Vec3::new(1.0, 0.0, 1.0),
        };
        assert!(close(map(&tilted, Vec3::new(0.0, 1.0, 1.0)).uv, 0.25, 0.0));
    }

    #[test]
    fn planar_mapping_of_known_points() {
        let m = Mapping::Planar {
            origin: Vec3::ZERO,
            v_axis: Vec3::Y,
            u_axis: Vec3::X,
        };
        assert!(close(map(&m, Vec3::new(0.3, 0.7, 9.0)).uv, 0.3, 0.7));
        // Scaled axes: u counts u_axis lengths.
        let m = Mapping::Planar {
            origin: Vec3::new(1.0, 0.0, 0.0),
            v_axis: Vec3::new(0.0, 0.0, 2.0),
            u_axis: Vec3::new(0.0, 4.0, 0.0),
        };
        assert!(close(map(&m, Vec3::new(5.0, 2.0, 1.0)).uv, 0.5, 0.5));
        // The origin moves nothing, as in Rayshade: there, `map planar
        // -2.5 -1 0  0 0 2  2 0 0` on the face y = -1 shows texel column
        // 8·frac(x/2) at x (column 6 at x = -2.5), not 8·(x + 2.5)/2.
        let m = Mapping::Planar {
            origin: Vec3::new(-2.5, -1.0, 0.0),
            v_axis: Vec3::new(0.0, 0.0, 2.0),
            u_axis: Vec3::new(2.0, 0.0, 0.0),
        };
        assert!(close(map(&m, Vec3::new(-2.5, -1.0, 0.5)).uv, -1.25, 0.25));
    }

    #[test]
    fn cylindrical_du_follows_rayshades_cross_product_with_the_point() {
        // Mapping about x = 2 (up z): at P = (3, 0, 0.5), on the mapping's +x
        // side, Rayshade's dP/du is normalize(z × P) = normalize((0, 3, 0)) =
        // +y, the tangent; at P = (2, 1, 0), on its +y side, it is
        // normalize(z × (2, 1, 0)) = (−1, 2, 0)/√5, not the tangent −x.
        let m = Mapping::Cylindrical {
            origin: Vec3::new(2.0, 0.0, 0.0),
            up: Vec3::Z,
            u_axis: Vec3::X,
        };
        let unit = |p: Vec3| map(&m, p).dpdu.normalize();
        assert!((unit(Vec3::new(3.0, 0.0, 0.5)) - Vec3::Y).length() < 1e-5);
        let expected = Vec3::new(-1.0, 2.0, 0.0) / 5f32.sqrt();
        assert!((unit(Vec3::new(2.0, 1.0, 0.0)) - expected).length() < 1e-5);
        // The length stays 2πr (r = 1) for the footprint.
        let length = map(&m, Vec3::new(2.0, 1.0, 0.0)).dpdu.length();
        assert!((length - TAU).abs() < 1e-4, "{length}");
    }

    #[test]
    fn derivatives_agree_with_finite_differences() {
        // Move the point by ε·∂P/∂u: u must grow by ε and v stay put.
        let (origin, up, u_axis) = default_axes();
        let mappings = [
            Mapping::Spherical { origin, up, u_axis },
            Mapping::Cylindrical { origin, up, u_axis },
            Mapping::Planar {
                origin,
                v_axis: Vec3::new(0.0, 1.0, 1.0),
                u_axis: Vec3::new(2.0, 0.0, 0.0),
            },
        ];
        let p = Vec3::new(0.6, 0.5, 0.3);
        let eps = 1e-3;
        for m in &mappings {
            let here = map(m, p);
            let along_u = map(m, p + here.dpdu * eps);
            let along_v = map(m, p + here.dpdv * eps);
            let du = (along_u.uv - here.uv) * (1.0 / eps);
            let dv = (along_v.uv - here.uv) * (1.0 / eps);
            assert!(
                close(du, 1.0, 0.0) || (du.x - 1.0).abs() < 0.01,
                "{m:?}: {du:?}"
            );
            assert!(du.y.abs() < 0.01, "{m:?}: {du:?}");
            // Spherical: moving along ∂P/∂v leaves the sphere slightly; allow it.
            assert!(
                dv.x.abs() < 0.01 && (dv.y - 1.0).abs() < 0.02,
                "{m:?}: {dv:?}"
            );
        }
    }

    #[test]
    fn degenerate_axes_are_errors() {
        let bad = [
            Mapping::Spherical {
                origin: Vec3::ZERO,
                up: Vec3::ZERO,
                u_axis: Vec3::X,
            },
            Mapping::Cylindrical {
                origin: Vec3::ZERO,
                up: Vec3::Z,
                u_axis: Vec3::Z * 2.0,
            },
            Mapping::Planar {
                origin: Vec3::ZERO,
                v_axis: Vec3::X,
                u_axis: Vec3::X * 3.0,
            },
        ];
        for m in &bad {
            let message = TextureMapping::new(m).unwrap_err();
            assert!(message.starts_with("degenerate mapping"), "{message}");
        }
    }
}
