//! `light I area p1 p2 usamp p3 vsamp`: a parallelogram of light. Rayshade models it
//! as a usamp × vsamp grid of jittered point lights, each fully shaded; one sample
//! of the light's stratified 2-D dimension picks one point, so over a pixel's
//! samples the strata cover the grid (and finer), with the same expectation.

use super::{direction_and_distance, LightSample};
use crate::math::{Color, Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct AreaLight {
    pub corner: Vec3,
    pub u_edge: Vec3,
    pub v_edge: Vec3,
    /// How many lights Rayshade makes of it (usamp × vsamp jittered point
    /// lights, each of that share of the intensity); only a translucent
    /// surface lit from behind tells them apart from one light
    /// (`shading::integrator`).
    pub rayshade_lights: u32,
}

impl AreaLight {
    pub fn new(corner: Vec3, u_edge: Vec3, v_edge: Vec3) -> Result<AreaLight, String> {
        if !(corner.is_finite() && u_edge.is_finite() && v_edge.is_finite()) {
            return Err("area light corners are not finite".into());
        }
        // Parallel edges (a line of light) are Rayshade's too: `AreaLightCreate`
        // checks only each edge's length (the parser's test), and its jittered
        // points lie on the line.
        Ok(AreaLight {
            corner,
            u_edge,
            v_edge,
            rayshade_lights: 1,
        })
    }

    /// The light Rayshade makes `count` point lights of (at least one).
    pub fn as_rayshade_lights(self, count: u32) -> AreaLight {
        AreaLight {
            rayshade_lights: count.max(1),
            ..self
        }
    }

    #[inline]
    pub fn sample(&self, point: Vec3, u: Vec2) -> LightSample {
        let on_light = self.corner + self.u_edge * u.x + self.v_edge * u.y;
        let (direction, dist) = direction_and_distance(point, on_light);
        LightSample {
            direction,
            shadow_direction: direction,
            shadow_distance: dist,
            intensity: Color::ONE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_edges_make_a_line_of_light() {
        // Rayshade renders `light 1 area 0 0 4 0 0 0 2 0 0 0 2` (both edges
        // down to the origin): its samples lie on the segment.
        let light = AreaLight::new(Vec3::new(0.0, 0.0, 4.0), -4.0 * Vec3::Z, -4.0 * Vec3::Z)
            .expect("a line of light is a light");
        let s = light.sample(Vec3::new(1.0, 0.0, 2.0), Vec2::new(0.25, 0.25));
        // 4 - 4 (0.25 + 0.25) = 2: straight across from the point.
        assert!((s.direction - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-6);
        assert!((s.shadow_distance - 1.0).abs() < 1e-6);
        assert!(AreaLight::new(Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 0.0)).is_err());
    }
}
