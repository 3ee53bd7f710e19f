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
/// surface) still starts on the right side. `small_scale` is the scene's
/// [`offset_scale`]: 1 for any scene reaching a unit from the origin.
#[inline]
pub fn ray_epsilon(p: Vec3, small_scale: f32) -> f32 {
    let (near, far) = ray_epsilon_parts(p, small_scale);
    near + far
}

/// [`ray_epsilon`] in its two parts: the one that applies near the origin, and
/// the growth with the coordinates beyond it (zero up to 64). A secondary ray
/// moves off the surface by the first along the normal and by the second along
/// its own direction: along the normal, 0.15 units at 3·10⁵ would move a
/// shadow's edge by 0.15 × the tangent of the light's angle, a pixel or two.
#[inline]
pub fn ray_epsilon_parts(p: Vec3, small_scale: f32) -> (f32, f32) {
    let scale = p.abs().max_component();
    (
        1e-4 * (small_scale + scale.min(64.0)),
        5e-7 * (scale - 64.0).max(0.0),
    )
}

/// The least scale of [`ray_epsilon`] in a scene whose bounded objects lie
/// within `extent` of the origin (the largest absolute coordinate of their
/// box) and whose eye is `eye` from it: the larger, capped at 1. A scene drawn
/// in units of 10⁻³ (a molecule in micrometres, atoms of radius 1.6·10⁻⁴)
/// would otherwise keep the floor of 10⁻⁴ that suits a unit scene, and its
/// shadow rays would start past the neighbouring atoms that shadow them.
/// Rayshade's own offsets are distances along the ray, 10⁻⁵ (4·10⁻⁵ for
/// shadows) in double precision, too small to matter at either scale: it
/// draws such a scene as it draws the same scene in units of 1.
pub fn offset_scale(extent: f32, eye: f32) -> f32 {
    let scale = extent.max(eye);
    if scale.is_finite() && scale > 0.0 {
        scale.min(1.0)
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_keep_their_unit_floor_in_any_scene_reaching_a_unit() {
        // Scenes a unit across or more, or seen from a unit away: the floor of
        // 10⁻⁴ that every earlier image was made with.
        assert_eq!(offset_scale(1.0, 0.2), 1.0);
        assert_eq!(offset_scale(0.01, 30.0), 1.0);
        assert_eq!(offset_scale(1e6, 1e6), 1.0);
        // Only planes (an empty box: infinite extent) or nothing measurable.
        assert_eq!(offset_scale(f32::INFINITY, 0.0), 1.0);
        assert_eq!(offset_scale(0.0, 0.0), 1.0);
        assert_eq!(offset_scale(f32::NAN, f32::NAN), 1.0);
        let p = Vec3::new(0.3, -2.0, 1.0);
        assert_eq!(ray_epsilon(p, 1.0), 1e-4 * 3.0);
    }

    #[test]
    fn offsets_in_a_small_scene_scale_with_it() {
        // A scene 0.8 from the origin seen from 0.32 (its offsets floored at
        // 0.32 instead of 1), and the same in units of 10⁻² and 10⁻⁴: the
        // offset at a point shrinks with the scene (to f32 rounding). With the
        // unit floor it stayed 10⁻⁴ or more at every scale.
        let p = Vec3::new(0.08, -0.05, 0.02);
        let base = ray_epsilon(p, offset_scale(0.08, 0.32));
        assert!((base - 1e-4 * (0.32 + 0.08)).abs() < 1e-10, "{base}");
        for k in [1e-2f32, 1e-4] {
            let small = ray_epsilon(p * k, offset_scale(0.08 * k, 0.32 * k));
            assert!((small - base * k).abs() <= base * k * 1e-5, "{k}: {small}");
        }
    }
}
