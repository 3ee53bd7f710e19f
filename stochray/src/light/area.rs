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
}

impl AreaLight {
    pub fn new(corner: Vec3, u_edge: Vec3, v_edge: Vec3) -> Result<AreaLight, String> {
        if !(corner.is_finite() && u_edge.is_finite() && v_edge.is_finite()) {
            return Err("area light corners are not finite".into());
        }
        if u_edge.cross(v_edge).length_squared() == 0.0 {
            return Err("area light has zero area".into());
        }
        Ok(AreaLight {
            corner,
            u_edge,
            v_edge,
        })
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
