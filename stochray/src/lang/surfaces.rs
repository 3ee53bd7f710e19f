//! Surfaces (`yacc.y`: `SurfDef`, `Surface`, `NamedSurf`, `ModifyNamedSurf`,
//! `SurfSpec`, `SurfComponent`, `CurSurf`).
//!
//! ```text
//! surface NAME [SURFACE]       a named surface; with no SURFACE, black (SurfaceCreate)
//! applysurf SURFACE            the surface of later objects that name none
//!
//! SURFACE is one of
//!   NAME                       a named surface
//!   cursurf                    the applied surface, or Rayshade's default surface
//!   PROPERTY...                a new surface: black, then the properties
//!   NAME PROPERTY...           a copy of a named surface, then the properties
//!   cursurf PROPERTY...        a copy of the current surface, then the properties
//!
//! PROPERTY: ambient R G B | diffuse R G B | specular R G B | specpow E
//!         | reflect[ive] K | transp[arent] K | body R G B | index N
//!         | translu[cency] K R G B E | extinct K | noshadow
//!         | glossy [E] | frosted E                        (stochray extensions)
//! ```
//!
//! `glossy` and `frosted` are not reserved: where a surface name may stand, a
//! defined surface of that name wins. `glossy`'s exponent is optional; when the
//! surface is followed by an object's numbers, the count of numbers decides
//! whether the first is the exponent (`sphere glossy 1 0 0 0` is a sphere of
//! radius 1 with the default exponent; `sphere glossy 30 1 0 0 0` has E = 30).

use super::keywords::{
    did_you_mean, is_rayshade_keyword, suggestion_suffix, supported_statements, SURFACE_EXTENSIONS,
    SURFACE_PROPERTIES,
};
use super::parser::Parser;
use super::token::{TokenKind, TokenSource};
use crate::error::{Error, Result, SourceLocation};
use crate::scene::description::{NamedSurface, Surface, SurfaceId};

pub use crate::shading::rayshade_default_surface;

/// Below this, Rayshade treats a surface as opaque (its `EPSILON`).
const OPAQUE_TRANSPARENCY: f32 = 1e-5;

/// A surface as written: an existing one, or a new one to be added.
pub(super) enum SurfaceSpec {
    Existing(SurfaceId),
    New(Surface, SourceLocation),
}

/// What follows a surface in its statement; decides whether a number after
/// `glossy` is its exponent.
#[derive(Clone, Copy)]
pub(super) enum Following {
    /// No numbers (`surface`, `applysurf`, `textsurf`): a number after `glossy` is E.
    NoNumbers,
    /// One of these counts of numbers (a sphere's 4, a triangle's 9 or 18).
    NumberCounts(&'static [usize]),
    /// Any multiple of three (a polygon's vertices).
    Triples,
    /// One more than a multiple of five (a blob's threshold and metaballs).
    OnePlusFives,
}

impl<S: TokenSource> Parser<S> {
    /// `surface NAME [SURFACE]`.
    pub(super) fn parse_surface_definition(&mut self, location: SourceLocation) -> Result<()> {
        let token = self.advance()?;
        let name = match token.kind {
            TokenKind::Word(name) if !is_rayshade_keyword(&name) => name,
            other => {
                return Err(Error::scene(
                    &token.location,
                    format!("expected a name for the surface, found {other}"),
                ))
            }
        };
        let surface = match self.parse_surface_spec(Following::NoNumbers)? {
            Some(SurfaceSpec::Existing(id)) => self.scene.surface(id).clone(),
            Some(SurfaceSpec::New(surface, _)) => surface,
            None => Surface::default(),
        };
        let id = self.scene.add_surface(NamedSurface {
            name: Some(name.clone()),
            surface,
            location,
        });
        self.surface_names.insert(name, id);
        Ok(())
    }

    /// `applysurf SURFACE`.
    pub(super) fn parse_applysurf(&mut self) -> Result<()> {
        let id = self.expect_surface("applysurf", Following::NoNumbers)?;
        *self
            .applied_surfaces
            .last_mut()
            .expect("the top level is always on the stack") = Some(id);
        Ok(())
    }

    /// A surface that must be there (after `applysurf`, `textsurf`, `brick`).
    pub(super) fn expect_surface(&mut self, what: &str, following: Following) -> Result<SurfaceId> {
        match self.parse_surface_spec(following)? {
            Some(spec) => Ok(self.add_surface_spec(spec)),
            None => {
                let token = self.peek()?.clone();
                Err(Error::scene(
                    &token.location,
                    format!(
                        "expected a surface (a name or surface properties) for {what}, found {}",
                        token.kind
                    ),
                ))
            }
        }
    }

    pub(super) fn add_surface_spec(&mut self, spec: SurfaceSpec) -> SurfaceId {
        match spec {
            SurfaceSpec::Existing(id) => id,
            SurfaceSpec::New(surface, location) => {
                let key = surface.key();
                let folded = key.folded();
                if let Some(&id) = self.unnamed_surfaces.get(&folded) {
                    if self.scene.surface(id).key() == key {
                        return id;
                    }
                }
                let id = self.scene.add_surface(NamedSurface {
                    name: None,
                    surface,
                    location,
                });
                // A fold shared by another surface keeps the first.
                self.unnamed_surfaces.entry(folded).or_insert(id);
                id
            }
        }
    }

    /// Rayshade's `Surface`, if one starts at the next token.
    pub(super) fn parse_surface_spec(
        &mut self,
        following: Following,
    ) -> Result<Option<SurfaceSpec>> {
        // Surface properties, the common case (a program's `applysurf
        // diffuse ...` before each object), are told from the token without
        // copying its word.
        if self
            .peek()?
            .word()
            .is_some_and(|w| SURFACE_PROPERTIES.contains(&w))
        {
            let location = self.peek()?.location.clone();
            let mut surface = Surface::default();
            self.parse_surface_properties(&mut surface, &location, following)?;
            return Ok(Some(SurfaceSpec::New(surface, location)));
        }
        let Some(word) = self.peek_word()? else {
            return Ok(None);
        };
        let location = self.peek()?.location.clone();
        if word == "cursurf" {
            self.advance()?;
            let base = self.current_surface(&location);
            if self.next_is_property()? {
                let mut surface = self.scene.surface(base).clone();
                self.parse_surface_properties(&mut surface, &location, following)?;
                return Ok(Some(SurfaceSpec::New(surface, location)));
            }
            return Ok(Some(SurfaceSpec::Existing(base)));
        }
        let is_extension = SURFACE_EXTENSIONS.contains(&word.as_str());
        if SURFACE_PROPERTIES.contains(&word.as_str())
            || (is_extension && !self.surface_names.contains_key(&word))
        {
            let mut surface = Surface::default();
            self.parse_surface_properties(&mut surface, &location, following)?;
            return Ok(Some(SurfaceSpec::New(surface, location)));
        }
        if is_rayshade_keyword(&word) {
            return Ok(None);
        }
        self.advance()?;
        let named = self.lookup_surface(&word, &location)?;
        if self.next_is_property()? {
            let mut surface = self.scene.surface(named).clone();
            self.parse_surface_properties(&mut surface, &location, following)?;
            return Ok(Some(SurfaceSpec::New(surface, location)));
        }
        Ok(Some(SurfaceSpec::Existing(named)))
    }

    /// True if the next token is a surface property; after a surface name or
    /// another property, the extension words are always properties.
    fn next_is_property(&mut self) -> Result<bool> {
        Ok(self
            .peek()?
            .word()
            .is_some_and(|w| SURFACE_PROPERTIES.contains(&w) || SURFACE_EXTENSIONS.contains(&w)))
    }

    /// What `cursurf` means: the applied surface, else Rayshade's default.
    fn current_surface(&mut self, location: &SourceLocation) -> SurfaceId {
        if let Some(Some(applied)) = self.applied_surfaces.last() {
            return *applied;
        }
        if let Some(default) = self.default_surface {
            return default;
        }
        let id = self.scene.add_surface(NamedSurface {
            name: None,
            surface: rayshade_default_surface(),
            location: location.clone(),
        });
        self.default_surface = Some(id);
        id
    }

    fn lookup_surface(&self, name: &str, location: &SourceLocation) -> Result<SurfaceId> {
        if let Some(id) = self.surface_names.get(name) {
            return Ok(*id);
        }
        let candidates = self
            .surface_names
            .keys()
            .map(String::as_str)
            .chain(SURFACE_PROPERTIES.iter().copied())
            .chain(SURFACE_EXTENSIONS.iter().copied())
            .chain(supported_statements().map(|w| -> &str { w }))
            .chain(std::iter::once("cursurf"));
        let suggestion = did_you_mean(name, candidates);
        Err(Error::scene(
            location,
            format!("unknown surface '{name}'{}", suggestion_suffix(suggestion)),
        ))
    }

    /// One or more properties, applied to `surface` in order.
    fn parse_surface_properties(
        &mut self,
        surface: &mut Surface,
        start: &SourceLocation,
        following: Following,
    ) -> Result<()> {
        while self.next_is_property()? {
            let token = self.advance()?;
            let property = token.word().unwrap_or_default();
            match property {
                "ambient" => surface.ambient = self.expect_color("the ambient colour")?,
                "diffuse" => surface.diffuse = self.expect_color("the diffuse colour")?,
                "specular" => surface.specular = self.expect_color("the specular colour")?,
                "specpow" => surface.specpow = self.expect_number("the specular exponent")?,
                "reflect" | "reflective" => {
                    surface.reflect = self.expect_number("the reflectivity")?
                }
                "transp" | "transparent" => {
                    surface.transp = self.expect_number("the transparency")?
                }
                "body" => surface.body = self.expect_color("the body colour")?,
                "index" => surface.index = self.expect_number("the index of refraction")?,
                "translu" | "translucency" => {
                    surface.translucency = self.expect_number("the translucency")?;
                    surface.translu_color = self.expect_color("the translucent colour")?;
                    surface.translu_exponent =
                        self.expect_number("the translucent Phong exponent")?;
                }
                "extinct" => surface.statten = self.expect_number("the extinction")?,
                "noshadow" => surface.noshadow = true,
                "glossy" => {
                    surface.glossy = if self.glossy_takes_number(following)? {
                        Some(Some(self.expect_non_negative("the glossy exponent")?))
                    } else {
                        Some(None)
                    };
                }
                "frosted" => {
                    surface.frosted = Some(self.expect_non_negative("the frosted exponent")?)
                }
                _ => unreachable!("next_is_property accepted {property}"),
            }
        }
        if surface.transp > OPAQUE_TRANSPARENCY && surface.index <= 0.0 {
            return Err(Error::scene(
                start,
                format!(
                    "the index of refraction of a transparent surface must be positive (got {})",
                    surface.index
                ),
            ));
        }
        Ok(())
    }

    /// Whether the number after `glossy` is its exponent or the first of the
    /// numbers that follow the surface.
    fn glossy_takes_number(&mut self, following: Following) -> Result<bool> {
        if !self.next_starts_number()? {
            return Ok(false);
        }
        let (run, then_property) = match following {
            Following::NoNumbers => return Ok(true),
            _ => self.count_numbers_ahead()?,
        };
        if then_property {
            // Numbers then another property: only glossy can own one of them.
            return Ok(true);
        }
        Ok(match following {
            Following::NoNumbers => true,
            Following::NumberCounts(counts) => !counts.contains(&run),
            Following::Triples => run % 3 != 0,
            Following::OnePlusFives => run % 5 != 1,
        })
    }

    /// How many numbers follow (without consuming them), and whether a surface
    /// property comes right after them.
    fn count_numbers_ahead(&mut self) -> Result<(usize, bool)> {
        let mut ahead = 0;
        let mut numbers = 0;
        loop {
            let token = self.peek_nth(ahead)?;
            let sign = token.is_symbol('-') || token.is_symbol('+');
            if sign {
                ahead += 1;
            }
            let token = self.peek_nth(ahead)?;
            match token.kind {
                TokenKind::Number(_) => ahead += 1,
                TokenKind::Symbol('(') => ahead = self.skip_parenthesised(ahead)?,
                _ if sign => return Ok((numbers, false)),
                _ => break,
            }
            numbers += 1;
        }
        let then_property = self
            .peek_nth(ahead)?
            .word()
            .is_some_and(|w| SURFACE_PROPERTIES.contains(&w) || SURFACE_EXTENSIONS.contains(&w));
        Ok((numbers, then_property))
    }

    /// The lookahead index just past the group opened at `open`.
    fn skip_parenthesised(&mut self, open: usize) -> Result<usize> {
        let mut depth = 0usize;
        let mut ahead = open;
        loop {
            let token = self.peek_nth(ahead)?;
            ahead += 1;
            match token.kind {
                TokenKind::Symbol('(') => depth += 1,
                TokenKind::Symbol(')') => {
                    depth -= 1;
                    if depth == 0 {
                        return Ok(ahead);
                    }
                }
                TokenKind::Eof => return Ok(ahead - 1),
                _ => {}
            }
        }
    }
}
