//! `light I point x y z`: a point light.

use super::{direction_and_distance, LightSample};
use crate::math::{Color, Vec3};

#[derive(Clone, Debug)]
pub struct PointLight {
    pub position: Vec3,
}

impl PointLight {
    pub fn new(position: Vec3) -> Result<PointLight, String> {
        if !position.is_finite() {
            return Err("light position is not finite".into());
        }
        Ok(PointLight { position })
    }

    #[inline]
    pub fn sample(&self, point: Vec3) -> LightSample {
        let (direction, dist) = direction_and_distance(point, self.position);
        LightSample {
            direction,
            shadow_direction: direction,
            shadow_distance: dist,
            intensity: Color::ONE,
        }
    }
}
