//! `light I spot x y z tx ty tz coef [inner outer]`: a point light aimed at a
//! target, falling off as cos^coef of the angle off its axis, and faded
//! smoothly to zero between the inner and outer angles (Rayshade's spot.c
//! semantics: a cubic ramp in the cosine). The parser gives a spot without
//! angles Rayshade's 0 and 0, a cone that lights nothing.

use super::{direction_and_distance, LightSample};
use crate::math::{Color, Vec3};

#[derive(Clone, Debug)]
pub struct SpotLight {
    pub position: Vec3,
    /// Unit axis from the light toward its target.
    pub axis: Vec3,
    pub exponent: f32,
    /// Cosines of the inner and outer angles, if the spot has a soft edge.
    pub cos_cone: Option<(f32, f32)>,
}

impl SpotLight {
    pub fn new(
        position: Vec3,
        target: Vec3,
        exponent: f32,
        cone: Option<(f32, f32)>,
    ) -> Result<SpotLight, String> {
        let axis = (target - position)
            .try_normalize()
            .ok_or("spot light's position and target coincide")?;
        if !position.is_finite() || !exponent.is_finite() {
            return Err("spot light parameters are not finite".into());
        }
        let cos_cone = match cone {
            Some((inner, outer)) if inner > outer => {
                return Err(format!(
                    "spot light's inner angle {inner} exceeds its outer angle {outer}"
                ))
            }
            Some((inner, outer)) => Some((inner.to_radians().cos(), outer.to_radians().cos())),
            None => None,
        };
        Ok(SpotLight {
            position,
            axis,
            exponent,
            cos_cone,
        })
    }

    /// Attenuation for light leaving along unit `dir_from_light`.
    pub fn attenuation(&self, dir_from_light: Vec3) -> f32 {
        let cos = dir_from_light.dot(self.axis);
        if cos <= 0.0 {
            return 0.0;
        }
        let mut atten = cos.powf(self.exponent);
        if let Some((cos_inner, cos_outer)) = self.cos_cone {
            // Rayshade applies the ramp only when the inner angle is under 90°.
            if cos_inner > 0.0 {
                atten *= smooth_ramp(cos_outer, cos_inner, cos);
            }
        }
        atten
    }

    #[inline]
    pub fn sample(&self, point: Vec3) -> Option<LightSample> {
        let (direction, dist) = direction_and_distance(point, self.position);
        let atten = self.attenuation(-direction);
        (atten > 0.0).then_some(LightSample {
            direction,
            shadow_direction: direction,
            shadow_distance: dist,
            intensity: Color::splat(atten),
        })
    }
}

/// Cubic ramp from 0 at `left` to 1 at `right` (3x² − 2x³).
fn smooth_ramp(left: f32, right: f32, at: f32) -> f32 {
    if at <= left {
        return 0.0;
    }
    if at >= right {
        return 1.0;
    }
    let x = (at - left) / (right - left);
    (3.0 - 2.0 * x) * x * x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spot_is_full_on_axis_and_dark_behind() {
        let s = SpotLight::new(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0), 2.0, None).unwrap();
        assert!((s.attenuation(-Vec3::Z) - 1.0).abs() < 1e-6);
        assert_eq!(s.attenuation(Vec3::Z), 0.0);
        // cos 60° = 0.5, squared.
        let d = Vec3::new(60f32.to_radians().sin(), 0.0, -60f32.to_radians().cos());
        assert!((s.attenuation(d) - 0.25).abs() < 1e-5);
    }

    #[test]
    fn soft_edge_ramps_between_inner_and_outer() {
        let s = SpotLight::new(Vec3::ZERO, -Vec3::Z, 0.0, Some((10.0, 20.0))).unwrap();
        let at = |deg: f32| {
            s.attenuation(Vec3::new(
                deg.to_radians().sin(),
                0.0,
                -deg.to_radians().cos(),
            ))
        };
        assert_eq!(at(5.0), 1.0);
        assert_eq!(at(25.0), 0.0);
        let mid = at(15.0);
        assert!(mid > 0.0 && mid < 1.0);
        assert!(at(12.0) > at(18.0));
    }

    #[test]
    fn a_cone_of_zero_angles_is_dark_everywhere() {
        // spot.c: the ramp from cos 0 to cos 0 is 0 below, at and (up to
        // roundoff past 1) above its single point, so the spot lights nothing.
        let s = SpotLight::new(Vec3::ZERO, -Vec3::Z, 2.0, Some((0.0, 0.0))).unwrap();
        for deg in [0.0f32, 0.01, 1.0, 30.0, 89.0] {
            let d = Vec3::new(deg.to_radians().sin(), 0.0, -deg.to_radians().cos());
            assert_eq!(s.attenuation(d), 0.0, "{deg}°");
        }
        assert!(s.sample(Vec3::new(0.3, 0.0, -5.0)).is_none());
    }

    #[test]
    fn inverted_cone_is_rejected() {
        assert!(SpotLight::new(Vec3::ZERO, -Vec3::Z, 1.0, Some((30.0, 10.0))).is_err());
    }
}
