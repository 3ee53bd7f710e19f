//! `light I directional x y z`: light from infinitely far away in direction (x, y, z).

use super::LightSample;
use crate::math::{Color, Vec3};

#[derive(Clone, Debug)]
pub struct DirectionalLight {
    /// Unit vector from the scene toward the light.
    pub direction: Vec3,
}

impl DirectionalLight {
    pub fn new(direction: Vec3) -> Result<DirectionalLight, String> {
        let direction = direction
            .try_normalize()
            .ok_or("directional light needs a non-zero direction")?;
        Ok(DirectionalLight { direction })
    }

    #[inline]
    pub fn sample(&self) -> LightSample {
        LightSample {
            direction: self.direction,
            shadow_direction: self.direction,
            shadow_distance: f32::INFINITY,
            intensity: Color::ONE,
        }
    }
}
