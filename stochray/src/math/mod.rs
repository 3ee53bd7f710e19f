//! Vectors, rays, boxes and the few numeric helpers everything else uses.

mod ray;
mod vec3;

pub use ray::{Aabb, Ray};
pub use vec3::{Color, Vec2, Vec3};

/// Distance by which secondary rays start off the surface they leave, relative
/// to the scale of the hit point's coordinates (f32 carries ~7 digits).
#[inline]
pub fn ray_epsilon(p: Vec3) -> f32 {
    1e-4 * (1.0 + p.abs().max_component())
}
