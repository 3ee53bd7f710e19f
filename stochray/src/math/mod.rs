//! Vectors, rays, boxes and the few numeric helpers everything else uses.

mod lanes;
mod ray;
mod rayshade_matrix;
mod transform;
mod vec3;

pub use lanes::{F4, M4};
pub use ray::{Aabb, Ray, RayPacket, PACKET_LANES};
pub use rayshade_matrix::{RayshadeMatrix, RayshadeTrans};
pub use transform::Transform;
pub use vec3::{Color, Vec2, Vec3};

/// Distance by which secondary rays start off the surface they leave. Near the
/// origin (coordinates up to 64) it is 10⁻⁴ of the coordinates' scale, as it
/// always was; beyond, it grows by about 4 f32 ulps of the largest coordinate
/// (5·10⁻⁷ of it) rather than 10⁻⁴: a unit object 10⁵ units from the origin
/// gets 0.056 instead of 10, so its neighbours still shadow it, while a hit
/// point rounded to an ulp or two (the primitives put it back on their
/// surface) still starts on the right side.
#[inline]
pub fn ray_epsilon(p: Vec3) -> f32 {
    let (near, far) = ray_epsilon_parts(p);
    near + far
}

/// [`ray_epsilon`] in its two parts: the one that applies near the origin, and
/// the growth with the coordinates beyond it (zero up to 64). A secondary ray
/// moves off the surface by the first along the normal and by the second along
/// its own direction: along the normal, 0.15 units at 3·10⁵ would move a
/// shadow's edge by 0.15 × the tangent of the light's angle, a pixel or two.
#[inline]
pub fn ray_epsilon_parts(p: Vec3) -> (f32, f32) {
    let scale = p.abs().max_component();
    (
        1e-4 * (1.0 + scale.min(64.0)),
        5e-7 * (scale - 64.0).max(0.0),
    )
}
