//! Light sources, Rayshade's five kinds. A light answers one question per shading
//! point and sample: from which direction does it shine on `point`, how strongly,
//! and along which shadow ray must the way be clear ([`LightSample`]).
//!
//! Light does not fall off with distance (Rayshade semantics), and lights are
//! never seen by camera rays.

mod area;
mod directional;
mod extended;
mod point;
pub mod select;
mod spot;

pub use area::AreaLight;
pub use directional::DirectionalLight;
pub use extended::ExtendedLight;
pub use point::PointLight;
pub use select::{draw_lights, selection_weight, LightPick, LightPicks, LightSamples};
pub use spot::SpotLight;

use crate::math::{Color, Vec2, Vec3};
use crate::scene::description::{LightDesc, LightKind};

/// How one light reaches one point, for one sample of the light's 2-D dimension.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the point toward the light, used for shading.
    pub direction: Vec3,
    /// Unit direction of the shadow ray. Equal to `direction` except for extended
    /// lights, whose sample point only decides visibility (Rayshade semantics).
    pub shadow_direction: Vec3,
    /// Length of the shadow ray (`f32::INFINITY` for directional lights).
    pub shadow_distance: f32,
    /// Intensity arriving at the point (spot attenuation included).
    pub intensity: Color,
}

#[derive(Clone, Debug)]
pub enum LightShape {
    Point(PointLight),
    Directional(DirectionalLight),
    Extended(ExtendedLight),
    Spot(SpotLight),
    Area(AreaLight),
}

#[derive(Clone, Debug)]
pub struct Light {
    pub shape: LightShape,
    pub intensity: Color,
    pub casts_shadows: bool,
}

impl Light {
    /// The render-ready light for a description. `Err` carries a message for an
    /// invalid light (zero-length direction, negative radius, ...).
    pub fn from_desc(desc: &LightDesc) -> Result<Light, String> {
        let shape = match desc.kind {
            LightKind::Point { position } => LightShape::Point(PointLight::new(position)?),
            LightKind::Directional { direction } => {
                LightShape::Directional(DirectionalLight::new(direction)?)
            }
            LightKind::Extended { position, radius } => {
                LightShape::Extended(ExtendedLight::new(position, radius)?)
            }
            LightKind::Spot {
                position,
                target,
                exponent,
                cone,
            } => LightShape::Spot(SpotLight::new(position, target, exponent, cone)?),
            LightKind::Area {
                corner,
                u_edge,
                u_samples,
                v_edge,
                v_samples,
            } => LightShape::Area(
                AreaLight::new(corner, u_edge, v_edge)?
                    .as_rayshade_lights(u_samples.saturating_mul(v_samples)),
            ),
        };
        // A negative intensity is allowed: Rayshade adds every light's term
        // as it is, so a negative light darkens what it reaches.
        if !desc.color.is_finite() {
            return Err("light intensity must be finite".into());
        }
        Ok(Light {
            shape,
            intensity: desc.color,
            casts_shadows: desc.casts_shadows,
        })
    }

    /// How many lights Rayshade makes of this one: usamp × vsamp for an
    /// `area` light, else 1.
    pub fn rayshade_lights(&self) -> u32 {
        match &self.shape {
            LightShape::Area(a) => a.rayshade_lights,
            _ => 1,
        }
    }

    /// Whether this light's answer depends on the sample `u` (if not, one shadow
    /// ray per point would do; the integrator still draws one per sample).
    pub fn is_soft(&self) -> bool {
        matches!(self.shape, LightShape::Extended(_) | LightShape::Area(_))
    }

    /// Whether some channel of the intensity is negative (a light that
    /// subtracts): such a light cannot be drawn in proportion to its
    /// contribution.
    pub fn subtracts(&self) -> bool {
        self.intensity.min_component() < 0.0
    }

    /// How the light reaches `point`; `None` where it does not (outside a spot's cone).
    /// Inlined for point and directional lights (a few instructions each);
    /// the other kinds are called.
    #[inline(always)]
    pub fn sample(&self, point: Vec3, u: Vec2) -> Option<LightSample> {
        let mut s = match &self.shape {
            LightShape::Point(l) => l.sample(point),
            LightShape::Directional(l) => l.sample(),
            _ => return self.sample_other(point, u),
        };
        s.intensity *= self.intensity;
        Some(s)
    }

    /// [`Self::sample`] for the kinds it does not inline.
    #[inline(never)]
    fn sample_other(&self, point: Vec3, u: Vec2) -> Option<LightSample> {
        let mut s = match &self.shape {
            LightShape::Point(l) => l.sample(point),
            LightShape::Directional(l) => l.sample(),
            LightShape::Extended(l) => l.sample(point, u),
            LightShape::Spot(l) => l.sample(point)?,
            LightShape::Area(l) => l.sample(point, u),
        };
        s.intensity *= self.intensity;
        Some(s)
    }

    /// How the light shades `point` before shadows, for estimating its
    /// contribution (light selection): exactly [`Self::sample`]'s direction and
    /// intensity for every kind but `area`, whose direction varies with the
    /// sample and which answers for its centre (see [`Self::area_corners`]).
    #[inline]
    pub fn shading_sample(&self, point: Vec3) -> Option<LightSample> {
        let mut s = match &self.shape {
            LightShape::Point(l) => l.sample(point),
            LightShape::Directional(l) => l.sample(),
            // The shading direction is the centre's; the sample point on the
            // sphere only decides visibility.
            LightShape::Extended(l) => PointLight { position: l.center }.sample(point),
            LightShape::Spot(l) => l.sample(point)?,
            LightShape::Area(l) => l.sample(point, Vec2::new(0.5, 0.5)),
        };
        s.intensity *= self.intensity;
        Some(s)
    }

    /// The four corners of an `area` light (whose sample directions are
    /// bounded by them: a linear function is positive somewhere on the
    /// parallelogram iff at one of its corners); `None` for other kinds.
    pub fn area_corners(&self) -> Option<[Vec3; 4]> {
        match &self.shape {
            LightShape::Area(a) => Some([
                a.corner,
                a.corner + a.u_edge,
                a.corner + a.v_edge,
                a.corner + a.u_edge + a.v_edge,
            ]),
            _ => None,
        }
    }
}

/// Unit direction and distance from `from` to `to`; a point on the light itself
/// gets an arbitrary direction and zero distance rather than NaN. A light
/// past about 1.8e19 units (a sun a file puts "at infinity") has a squared
/// distance beyond f32: that rare case is measured in f64.
#[inline]
fn direction_and_distance(from: Vec3, to: Vec3) -> (Vec3, f32) {
    let d = to - from;
    let dist = d.length();
    if dist > 0.0 && dist.is_finite() {
        (d * (1.0 / dist), dist)
    } else if dist.is_infinite() && d.is_finite() {
        let wide = [d.x, d.y, d.z].map(f64::from);
        let dist = wide.iter().map(|c| c * c).sum::<f64>().sqrt();
        let [x, y, z] = wide.map(|c| (c / dist) as f32);
        (Vec3::new(x, y, z), dist as f32)
    } else {
        (Vec3::Z, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::SourceLocation;

    #[test]
    fn a_light_past_single_precision_squares_still_has_a_direction() {
        // Rayshade (doubles) lights a scene from (1e20, -1e20, 1e20); the
        // squared distance, 3e40, overflows f32.
        let (direction, dist) =
            direction_and_distance(Vec3::new(0.0, 0.0, -1.5), Vec3::new(1e20, -1e20, 1e20));
        let third = 1.0 / 3.0f32.sqrt();
        assert!((direction.x - third).abs() < 1e-6, "{direction:?}");
        assert!((direction.y + third).abs() < 1e-6, "{direction:?}");
        assert!((direction.z - third).abs() < 1e-6, "{direction:?}");
        assert!((dist / (1e20 * 3.0f32.sqrt()) - 1.0).abs() < 1e-6, "{dist}");
        // The ordinary case is unchanged.
        let (direction, dist) = direction_and_distance(Vec3::ZERO, Vec3::new(0.0, 3.0, 4.0));
        assert!((direction - Vec3::new(0.0, 0.6, 0.8)).length() < 1e-6 && dist == 5.0);
    }

    fn point_light(color: Color) -> Result<Light, String> {
        Light::from_desc(&LightDesc {
            color,
            kind: LightKind::Point {
                position: Vec3::new(0.0, 0.0, 2.0),
            },
            casts_shadows: true,
            location: SourceLocation::in_code(),
        })
    }

    #[test]
    fn a_negative_light_subtracts_its_intensity() {
        // Rayshade adds `diffuse * cos θ * intensity` as it is: a light of
        // -0.4 darkens by 0.4 of what a light of 1 brightens.
        let light = point_light(Color::new(-0.4, 0.2, -1.0)).unwrap();
        assert!(light.subtracts());
        let s = light.sample(Vec3::ZERO, Vec2::default()).unwrap();
        assert_eq!(s.intensity, Color::new(-0.4, 0.2, -1.0));
        assert_eq!(s.direction, Vec3::Z);
        assert!(!point_light(Color::splat(0.5)).unwrap().subtracts());
        assert!(point_light(Color::new(f32::NAN, 0.0, 0.0)).is_err());
        assert!(point_light(Color::splat(f32::INFINITY)).is_err());
    }
}
