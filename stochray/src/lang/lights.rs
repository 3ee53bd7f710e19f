//! Lights (`yacc.y`: `Light`, `LightType`, `Lightdef`).
//!
//! ```text
//! light I ambient
//! light I point X Y Z                          [noshadow]
//! light I directional DX DY DZ                 [noshadow]   (toward the light)
//! light I extended RADIUS X Y Z                [noshadow]
//! light I spot FROM TO EXPONENT [INNER OUTER]  [noshadow]   (angles in degrees;
//!                                                            without them: dark)
//! light I area CORNER UPOINT USAMPLES VPOINT VSAMPLES [noshadow]
//! ```
//!
//! `I` is one number or three. The area light's second and third points are
//! the ends of its two edges from the corner (Rayshade's `AreaLightCreate`
//! subtracts the corner); the description stores the edges.

use super::keywords::{did_you_mean, suggestion_suffix};
use super::parser::Parser;
use super::token::TokenSource;
use crate::error::{Error, Result, SourceLocation, Warning};
use crate::math::Vec3;
use crate::scene::description::{LightDesc, LightKind};

/// Rayshade's `EPSILON`: the shortest edge `AreaLightCreate` takes, and the
/// shortest direction `InfiniteCreate` and `SpotCreate` take.
const RAYSHADE_EPSILON: f64 = 1e-5;

const LIGHT_TYPES: &[&str] = &[
    "ambient",
    "point",
    "directional",
    "extended",
    "spot",
    "area",
];

/// Each area light sample is a fully shaded light; this keeps it bounded.
const MAX_AREA_SAMPLES: u32 = 256;

impl<S: TokenSource> Parser<S> {
    pub(super) fn parse_light(&mut self, location: SourceLocation) -> Result<()> {
        // Rayshade whitens every point a light of 1e39 reaches.
        let color = self.with_far_clamped(|p| p.expect_intensity("the light's intensity"))?;
        let type_token = self.advance()?;
        let light_type = type_token.word().unwrap_or_default().to_string();
        let kind = match light_type.as_str() {
            "ambient" => {
                self.scene.ambient = color;
                return Ok(());
            }
            "point" => LightKind::Point {
                position: self.expect_vector("the light's position")?,
            },
            "directional" => {
                let (direction, at) = self.expect_vector_at("the light's direction")?;
                if direction.length_squared() == 0.0 {
                    return Err(Error::scene(
                        &at,
                        "a directional light needs a nonzero direction",
                    ));
                }
                if shorter_than_rayshade_takes(direction) {
                    return Err(Error::scene(
                        &at,
                        "a directional light's direction must be at least 1e-5 long \
                         (Rayshade 4.0 stops: \"Invalid directional light.\")",
                    ));
                }
                LightKind::Directional { direction }
            }
            "extended" => {
                // Rayshade jitters over [-r, r] in two directions: a
                // negative radius is the same light as its magnitude.
                let radius = self.expect_number("the light's radius")?.abs();
                let position = self.expect_vector("the light's position")?;
                LightKind::Extended { position, radius }
            }
            "spot" => self.parse_spot_light(&type_token.location)?,
            "area" => self.parse_area_light()?,
            _ => {
                let suggestion = type_token
                    .word()
                    .and_then(|w| did_you_mean(w, LIGHT_TYPES.iter().copied()));
                return Err(Error::scene(
                    &type_token.location,
                    format!(
                        "expected a light type (point, directional, extended, spot, area or \
                         ambient), found {}{}",
                        type_token.kind,
                        suggestion_suffix(suggestion)
                    ),
                ));
            }
        };
        let casts_shadows = !self.eat_word("noshadow")?;
        self.scene.lights.push(LightDesc {
            color,
            kind,
            casts_shadows,
            location,
        });
        Ok(())
    }

    /// Without INNER OUTER, Rayshade 4.0's grammar gives the spot the angles
    /// 0 and 0, and its ramp from cos 0 to cos 0 is 0 at every angle: the
    /// light is dark (spot.c's `rampup`). The cone (0, 0) draws it so here.
    fn parse_spot_light(&mut self, spot_at: &SourceLocation) -> Result<LightKind> {
        let (position, at) = self.expect_vector_at("the spotlight's position")?;
        let target = self.expect_vector("the spotlight's target")?;
        if target == position {
            return Err(Error::scene(
                &at,
                "a spotlight cannot point at its own position",
            ));
        }
        if shorter_than_rayshade_takes(target - position) {
            return Err(Error::scene(
                &at,
                "a spotlight's target must be at least 1e-5 from its position \
                 (Rayshade 4.0 stops: \"Invalid spotlight specification.\")",
            ));
        }
        let exponent = self.expect_number("the spotlight's exponent")?;
        let cone = if self.next_starts_number()? {
            let (inner, at) = self.expect_number_at("the spotlight's inner angle")?;
            let outer = self.expect_number("the spotlight's outer angle")?;
            if inner > outer {
                return Err(Error::scene(
                    &at,
                    format!(
                        "the spotlight's inner angle ({inner}) exceeds its outer angle ({outer})"
                    ),
                ));
            }
            Some((inner, outer))
        } else {
            self.scene.warnings.push(Warning {
                location: spot_at.clone(),
                message: "a spot light without cone angles is dark in Rayshade 4.0 (its cone is \
                          0° wide); give INNER OUTER angles after the exponent for a lit cone"
                    .into(),
            });
            Some((0.0, 0.0))
        };
        Ok(LightKind::Spot {
            position,
            target,
            exponent,
            cone,
        })
    }

    fn parse_area_light(&mut self) -> Result<LightKind> {
        let corner = self.expect_vector("the area light's corner")?;
        let (u_end, u_at) = self.expect_vector_at("the end of the area light's first edge")?;
        let u_samples =
            self.expect_count("the samples along the first edge", 1, MAX_AREA_SAMPLES)?;
        let (v_end, v_at) = self.expect_vector_at("the end of the area light's second edge")?;
        let v_samples =
            self.expect_count("the samples along the second edge", 1, MAX_AREA_SAMPLES)?;
        let u_edge = u_end - corner;
        let v_edge = v_end - corner;
        for (edge, at) in [(u_edge, &u_at), (v_edge, &v_at)] {
            if !edge.is_finite() {
                return Err(Error::scene(at, "the area light's edge is out of range"));
            }
            // `AreaLightCreate` stops on an edge shorter than its EPSILON.
            if f64::from(edge.length()) < RAYSHADE_EPSILON {
                return Err(Error::scene(
                    at,
                    "degenerate area light: an edge is shorter than 1e-5",
                ));
            }
        }
        Ok(LightKind::Area {
            corner,
            u_edge,
            u_samples,
            v_edge,
            v_samples,
        })
    }
}

/// Whether Rayshade's `VecNormalize` answers 0 for `v`: its length, in the
/// doubles Rayshade computes with, is under its EPSILON of 1e-5 (a light so
/// specified stops Rayshade). A direction too long for f32's squares is fine.
fn shorter_than_rayshade_takes(v: Vec3) -> bool {
    let [x, y, z] = [v.x, v.y, v.z].map(f64::from);
    (x * x + y * y + z * z).sqrt() < RAYSHADE_EPSILON
}
