//! Shadow rays through transparent surfaces (Rayshade's `shadow.c` with
//! `shadowtransp`, its default): the light is filtered by `transp × body` at
//! every surface crossed and by `extinct`^distance inside bodies, and stopped
//! by the first opaque surface or once what is left falls below Rayshade's
//! `EPSILON` in every channel.
//!
//! The crossings are taken nearest first, each query of the scene starting a
//! ray epsilon past the last crossing. (Gathering the shapes along the
//! segment once and asking each again only when its answer may have changed,
//! with CSG trees walked over operand lists made once per ray, gives the same
//! crossings but was slower on glass CSG: see BENCHMARKS.md, "CSG and
//! instances, round 4".)

use crate::geometry::ShapeHit;
use crate::math::{ray_epsilon, Color, Ray};
use crate::scene::Scene;

/// Rayshade's EPSILON for "is this colour channel non-zero".
const EPSILON: f32 = 1e-5;

/// At most this many transparent surfaces are walked through by one shadow ray.
const MAX_SHADOW_LAYERS: u32 = 64;

/// The light `intensity` left at the end of the shadow ray `ray` of length
/// `t_max`, or `None` if it is blocked. Most shadow rays cross nothing, and
/// then this is a single traversal.
#[inline]
pub(crate) fn light_through(
    scene: &Scene,
    ray: &Ray,
    t_max: f32,
    intensity: Color,
) -> Option<Color> {
    let mut filter = Filter {
        light: intensity,
        t_min: 0.0,
        inside_statten: None,
    };
    for _ in 0..MAX_SHADOW_LAYERS {
        let Some((id, hit)) = scene.geometry.closest_hit(ray, filter.t_min, t_max) else {
            return Some(filter.light);
        };
        filter.cross(scene, ray, id, &hit)?;
    }
    None
}

/// What is left of the light along the walk, and where the next query starts.
struct Filter {
    light: Color,
    t_min: f32,
    /// Inside a body: its `extinct` (Rayshade's `statten`).
    inside_statten: Option<f32>,
}

impl Filter {
    /// Filters the light through the surface of shape `id` at `hit`; `None`
    /// if that stops it.
    #[inline]
    fn cross(&mut self, scene: &Scene, ray: &Ray, id: u32, hit: &ShapeHit) -> Option<()> {
        // Only the material and the side crossed matter here.
        let (normal, part_material) =
            scene.geometry.shapes()[id as usize].normal_and_material(ray, hit);
        let material = match part_material {
            Some(m) => &scene.materials[m as usize],
            None => scene.material_of(id),
        };
        if material.is_opaque() {
            return None;
        }
        let surface = &material.surface;
        if let Some(statten) = self.inside_statten {
            if statten != 1.0 {
                self.light *= statten.powf(hit.t - self.t_min);
            }
        }
        self.inside_statten = (ray.dir.dot(normal) < 0.0).then_some(surface.statten);
        self.light *= surface.body * surface.transp;
        if self.light.max_component() < EPSILON {
            return None;
        }
        // Rayshade goes on from `EPSILON` past the surface crossed (shadow.c).
        self.t_min = hit.t + ray_epsilon(ray.at(hit.t), scene.offset_scale).max(EPSILON);
        Some(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    fn scene(source: &str) -> Scene {
        let desc = crate::lang::parse_str(source, "shadow.ray", std::path::Path::new("."))
            .expect("the scene parses");
        crate::scene::build(&desc).expect("the scene builds").0
    }

    /// A shadow ray straight up the z axis from the origin to z = 10.
    fn up() -> Ray {
        Ray {
            origin: Vec3::ZERO,
            dir: Vec3::Z,
            time: 0.0,
        }
    }

    /// Two glass surfaces (in and out of a sphere) each pass `transp × body`,
    /// and the body's `extinct` acts over the chord between them: 0.6 × 0.5
    /// per surface and 0.8^2 over the diameter 2 (Rayshade's shadow.c).
    #[test]
    fn a_glass_sphere_filters_twice_and_by_its_extinction_over_the_chord() {
        let scene = scene(
            "surface glass diffuse 0.1 0.1 0.1 transp 0.6 body 0.5 0.5 0.5 extinct 0.8 index 1.5\n\
             light 1 point 0 0 20\n\
             sphere glass 1 0 0 5\n",
        );
        let light = light_through(&scene, &up(), 10.0, Color::ONE).expect("not blocked");
        let expected = 0.3 * 0.3 * 0.8f32.powf(2.0);
        for c in [light.x, light.y, light.z] {
            assert!((c - expected).abs() < 1e-4, "{light:?} against {expected}");
        }
    }

    #[test]
    fn an_opaque_surface_behind_glass_blocks_and_one_beyond_the_light_does_not() {
        let source = "surface glass diffuse 0.1 0.1 0.1 transp 0.9 body 1 1 1\n\
             surface red diffuse 0.8 0 0\n\
             light 1 point 0 0 20\n\
             sphere glass 1 0 0 3\n\
             box red -1 -1 6 1 1 7\n";
        let scene = scene(source);
        assert_eq!(light_through(&scene, &up(), 10.0, Color::ONE), None);
        // Ending at z = 5.5 the segment stops short of the box.
        let light = light_through(&scene, &up(), 5.5, Color::ONE).expect("not blocked");
        assert!((light.x - 0.81).abs() < 1e-5, "{light:?}");
    }

    /// Light that falls below EPSILON in every channel is stopped, as an
    /// opaque surface stops it.
    #[test]
    fn light_filtered_below_epsilon_is_blocked() {
        let scene = scene(
            "surface dark diffuse 0.1 0.1 0.1 transp 0.01 body 0.01 0.01 0.01\n\
             light 1 point 0 0 20\n\
             sphere dark 1 0 0 5\n",
        );
        // 1e-4 after the first surface, 1e-8 after the second.
        assert_eq!(light_through(&scene, &up(), 10.0, Color::ONE), None);
        let bright = light_through(&scene, &up(), 10.0, Color::splat(1e4)).expect("bright");
        assert!((bright.x - 1e-4).abs() < 1e-7, "{bright:?}");
    }
}
