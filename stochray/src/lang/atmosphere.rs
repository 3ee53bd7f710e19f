//! Atmospheric effects (`yacc.y`: `GlobalEffects`, `Effects`, `EffectType`).
//!
//! ```text
//! atmosphere [INDEX] EFFECT...
//!   fog R G B THINR THING THINB
//!   mist R G B THINR THING THINB ZERO SCALE
//!   fogdeck ALT OFFSET SX SY SZ CHAOSSCALE OCTAVES R G B THINR THING THINB
//! ```
//!
//! A statement's effects replace those of any earlier `atmosphere`; `INDEX`
//! (the top medium's index of refraction) is kept when a later statement
//! gives none. Rayshade reads `INDEX` as an integer (`IExpr`), which makes
//! 1.33 into 1; stochray keeps the number as written. Rayshade's grammar has
//! no per-surface atmosphere, so neither does stochray. Rayshade 4.0.6's
//! fog deck tests `abs(ray->dir.z) < EPSILON` with C's integer `abs`, which
//! truncates the slope of every ray but a vertical one to 0: its fog deck
//! touches only rays with |dir.z| ≥ 1, and stochray's does the same (with a
//! warning, since the statement then does next to nothing).

use super::parser::Parser;
use super::token::TokenSource;
use crate::error::{Error, Result};
use crate::scene::description::AtmosphereEffect;

const EFFECTS: &[&str] = &["fog", "mist", "fogdeck"];

/// Noise octaves beyond this add nothing visible and only cost time.
const MAX_OCTAVES: u32 = 32;

impl<S: TokenSource> Parser<S> {
    pub(super) fn parse_atmosphere(&mut self) -> Result<()> {
        if self.next_starts_number()? {
            let (index, at) = self.expect_number_at("the atmosphere's index of refraction")?;
            if index.is_nan() || index <= 0.0 {
                return Err(Error::scene(
                    &at,
                    format!("the index of refraction must be positive (got {index})"),
                ));
            }
            self.scene.atmosphere.index = index;
        }
        let mut effects = Vec::new();
        while let Some(word) = self.peek_word()? {
            if !EFFECTS.contains(&word.as_str()) {
                break;
            }
            let at = self.peek()?.location.clone();
            self.advance()?;
            effects.push(self.parse_effect(&word)?);
            if word == "fogdeck" {
                self.scene.warnings.push(crate::error::Warning {
                    location: at,
                    message: "Rayshade 4.0.6 draws a fog deck only along vertical rays (it \
                              tests the ray's slope with C's integer abs), so this one is \
                              all but invisible, as there"
                        .into(),
                });
            }
        }
        self.scene.atmosphere.effects = effects;
        Ok(())
    }

    fn parse_effect(&mut self, name: &str) -> Result<AtmosphereEffect> {
        Ok(match name {
            "fog" => AtmosphereEffect::Fog {
                color: self.expect_color("the fog's colour")?,
                thinness: self.expect_color("the fog's thinness (R G B)")?,
            },
            "mist" => AtmosphereEffect::Mist {
                color: self.expect_color("the mist's colour")?,
                thinness: self.expect_color("the mist's thinness (R G B)")?,
                zero: self.expect_number("the mist's zero altitude")?,
                scale: {
                    let (scale, at) = self.expect_number_at("the mist's altitude scale")?;
                    if scale == 0.0 {
                        return Err(Error::scene(&at, "the mist's altitude scale must not be 0"));
                    }
                    scale
                },
            },
            _ => AtmosphereEffect::Fogdeck {
                altitude: self.expect_number("the fog deck's altitude")?,
                offset: self.expect_number("the fog deck's density offset")?,
                scale: self.expect_vector("the fog deck's noise scale")?,
                chaos_scale: self.expect_number("the fog deck's noise amplitude")?,
                octaves: self.expect_count("the fog deck's octaves", 0, MAX_OCTAVES)?,
                color: self.expect_color("the fog deck's colour")?,
                thinness: self.expect_color("the fog deck's thinness (R G B)")?,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::error::Error;
    use crate::math::{Color, Vec3};
    use crate::scene::description::{AtmosphereEffect, SceneDescription};

    const OBJECT: &str = "sphere 1 0 0 0\n";

    fn parse(source: &str) -> crate::error::Result<SceneDescription> {
        crate::lang::parse_str(&format!("{OBJECT}{source}"), "t.ray", Path::new(""))
    }

    /// The (line, column) and message of a scene error.
    fn error(source: &str) -> (u32, u32, String) {
        match parse(source) {
            Err(Error::Scene { location, message }) => (location.line, location.column, message),
            other => panic!("expected a scene error, got {other:?}"),
        }
    }

    #[test]
    fn fog_reads_colour_and_thinness() {
        let d = parse("atmosphere fog 0.5 0.6 0.7 1 2 3\n").unwrap();
        assert_eq!(d.atmosphere.index, 1.0);
        assert_eq!(
            d.atmosphere.effects,
            vec![AtmosphereEffect::Fog {
                color: Color::new(0.5, 0.6, 0.7),
                thinness: Color::new(1.0, 2.0, 3.0),
            }]
        );
    }

    #[test]
    fn mist_and_fogdeck_read_every_argument() {
        let d = parse(
            "atmosphere 1.25 mist 1 1 1 4 5 6 0.5 2\n\
             fogdeck 3 0.1 1 2 3 0.75 4 0.9 0.9 0.9 7 8 9\n",
        )
        .unwrap();
        assert_eq!(d.atmosphere.index, 1.25);
        assert_eq!(
            d.atmosphere.effects,
            vec![
                AtmosphereEffect::Mist {
                    color: Color::ONE,
                    thinness: Color::new(4.0, 5.0, 6.0),
                    zero: 0.5,
                    scale: 2.0,
                },
                AtmosphereEffect::Fogdeck {
                    altitude: 3.0,
                    offset: 0.1,
                    scale: Vec3::new(1.0, 2.0, 3.0),
                    chaos_scale: 0.75,
                    octaves: 4,
                    color: Color::splat(0.9),
                    thinness: Color::new(7.0, 8.0, 9.0),
                },
            ]
        );
    }

    #[test]
    fn a_later_statement_replaces_the_effects_and_keeps_the_index() {
        let d = parse("atmosphere 1.5 fog 1 1 1 1 1 1\natmosphere mist 0 0 0 1 1 1 0 1\n").unwrap();
        assert_eq!(d.atmosphere.index, 1.5);
        assert_eq!(d.atmosphere.effects.len(), 1);
        assert!(matches!(
            d.atmosphere.effects[0],
            AtmosphereEffect::Mist { .. }
        ));
    }

    #[test]
    fn statements_follow_the_effects() {
        let d = parse("atmosphere fog 0 0 0 1 1 1\nsphere 2 0 0 0\n").unwrap();
        assert_eq!(d.objects.len(), 2);
        assert_eq!(d.atmosphere.effects.len(), 1);
    }

    #[test]
    fn too_few_arguments_are_located() {
        // The effect is on line 2; the missing number is reported at the
        // statement that follows it, where it was expected.
        let (line, column, message) = error("atmosphere fog 1 1 1 1 1\nsphere 1 0 0 0\n");
        assert_eq!((line, column), (3, 1), "{message}");
        assert!(message.contains("fog's thinness"), "{message}");

        let (line, _, message) = error("atmosphere mist 1 1 1 1 1 1 0\nsphere 1 0 0 0\n");
        assert_eq!(line, 3, "{message}");
        assert!(message.contains("altitude scale"), "{message}");

        let (line, _, message) =
            error("atmosphere fogdeck 3 0.1 1 2 3 0.75 4 0.9 0.9 0.9 7 8\nsphere 1 0 0 0\n");
        assert_eq!(line, 3, "{message}");
        assert!(message.contains("fog deck's thinness"), "{message}");
    }

    #[test]
    fn too_many_arguments_are_located() {
        let (line, column, message) = error("atmosphere fog 1 1 1 1 1 1 9\n");
        assert_eq!((line, column), (2, 28), "{message}");
        assert!(message.contains("too many numbers"), "{message}");
    }

    #[test]
    fn bad_values_are_located() {
        let (line, column, message) = error("atmosphere -1 fog 0 0 0 1 1 1\n");
        assert_eq!((line, column), (2, 12), "{message}");
        assert!(message.contains("positive"), "{message}");

        let (_, column, message) = error("atmosphere mist 0 0 0 1 1 1 0 0\n");
        assert_eq!(column, 31, "{message}");
        assert!(message.contains("must not be 0"), "{message}");

        let (_, column, message) =
            error("atmosphere fogdeck 3 0.1 1 2 3 0.75 -2 0.9 0.9 0.9 7 8 9\n");
        assert_eq!(column, 37, "{message}");
        assert!(message.contains("octaves"), "{message}");
    }
}
