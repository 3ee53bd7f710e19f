//! Textures after an object (`yacc.y`: `Textures`, `Texture`, `ImageText`,
//! `ImageTextOption`, `Mapping`), applied in file order.
//!
//! ```text
//! texture image FILE [OPTION...]
//!     component ambient|diffuse|specular|specpow|reflect|transp|body|index|bump
//!     range HIGH LOW          image value 1 maps to HIGH, 0 to LOW (Rayshade's order)
//!     smooth                  interpolate between texels
//!     textsurf SURFACE        the surface the image modulates instead of the object's
//!     tile U V                repeat count (0: forever)
//!     map uv                  the primitive's own (u, v)
//!     mode modulate|replace   stochray extension: modulate (default) or replace the colour
//! texture brick MORTAR W H M [map uv]    stochray extension (SPEC §3)
//! ```

use super::keywords::{did_you_mean, suggestion_suffix, UNSUPPORTED_TEXTURES};
use super::parser::{not_supported, Parser};
use super::surfaces::Following;
use super::token::TokenSource;
use crate::error::{Error, Result};
use crate::scene::description::{
    ImageTextureDesc, Mapping, SurfaceComponent, TextureDesc, TextureKind, TextureMode,
};

const TEXTURE_TYPES: &[&str] = &["image", "brick"];

const IMAGE_OPTIONS: &[&str] = &[
    "component",
    "range",
    "smooth",
    "textsurf",
    "tile",
    "map",
    "mode",
];

impl<S: TokenSource> Parser<S> {
    /// Zero or more `texture ...`.
    pub(super) fn parse_textures(&mut self) -> Result<Vec<TextureDesc>> {
        let mut textures = Vec::new();
        while self.peek()?.is_word("texture") {
            let location = self.advance()?.location;
            let type_token = self.advance()?;
            let kind = match type_token.word() {
                Some("image") => TextureKind::Image(self.parse_image_texture()?),
                Some("brick") => self.parse_brick_texture()?,
                Some(w) if UNSUPPORTED_TEXTURES.contains(&w) => {
                    return Err(not_supported(&type_token.location, &format!("texture {w}")))
                }
                word => {
                    let suggestion = word.and_then(|w| {
                        did_you_mean(w, TEXTURE_TYPES.iter().chain(UNSUPPORTED_TEXTURES).copied())
                    });
                    return Err(Error::scene(
                        &type_token.location,
                        format!(
                            "expected a texture type, found {}{}",
                            type_token.kind,
                            suggestion_suffix(suggestion)
                        ),
                    ));
                }
            };
            textures.push(TextureDesc { kind, location });
        }
        Ok(textures)
    }

    fn parse_image_texture(&mut self) -> Result<ImageTextureDesc> {
        let (name, _) = self.expect_file_name("the image texture")?;
        let mut image = ImageTextureDesc {
            file: self.resolve_path(&name),
            component: None,
            range: (0.0, 1.0),
            smooth: false,
            textsurf: None,
            tile: (0.0, 0.0),
            mapping: Mapping::Uv,
            mode: TextureMode::Modulate,
        };
        while let Some(option) = self.peek_word()? {
            if !IMAGE_OPTIONS.contains(&option.as_str()) {
                break;
            }
            self.advance()?;
            match option.as_str() {
                "component" => image.component = Some(self.parse_component()?),
                "range" => {
                    let high = self.expect_number("the high end of the range")?;
                    let low = self.expect_number("the low end of the range")?;
                    image.range = (low, high);
                }
                "smooth" => image.smooth = true,
                "textsurf" => {
                    image.textsurf = Some(self.expect_surface("textsurf", Following::NoNumbers)?)
                }
                "tile" => {
                    let u = self.expect_number("the tile count in u")?;
                    let v = self.expect_number("the tile count in v")?;
                    image.tile = (u, v);
                }
                "map" => image.mapping = self.parse_mapping()?,
                "mode" => image.mode = self.parse_mode()?,
                _ => unreachable!("IMAGE_OPTIONS lists {option}"),
            }
        }
        Ok(image)
    }

    /// Rayshade's `SurfCompName`.
    fn parse_component(&mut self) -> Result<SurfaceComponent> {
        let token = self.advance()?;
        let component = match token.word() {
            Some("ambient") => SurfaceComponent::Ambient,
            Some("diffuse") => SurfaceComponent::Diffuse,
            Some("specular") => SurfaceComponent::Specular,
            Some("specpow") => SurfaceComponent::Specpow,
            Some("reflect" | "reflective") => SurfaceComponent::Reflect,
            Some("transp" | "transparent") => SurfaceComponent::Transp,
            Some("body") => SurfaceComponent::Body,
            Some("index") => SurfaceComponent::Index,
            Some("bump") => SurfaceComponent::Bump,
            _ => {
                return Err(Error::scene(
                    &token.location,
                    format!(
                        "expected a surface component (ambient, diffuse, specular, specpow, \
                         reflect, transp, body, index or bump), found {}",
                        token.kind
                    ),
                ))
            }
        };
        Ok(component)
    }

    /// `map METHOD`, the `map` already read.
    fn parse_mapping(&mut self) -> Result<Mapping> {
        let token = self.advance()?;
        match token.word() {
            Some("uv") => Ok(Mapping::Uv),
            Some(method @ ("spherical" | "cylindrical" | "planar")) => {
                Err(not_supported(&token.location, &format!("map {method}")))
            }
            _ => Err(Error::scene(
                &token.location,
                format!(
                    "expected a mapping (uv, spherical, cylindrical or planar), found {}",
                    token.kind
                ),
            )),
        }
    }

    fn parse_mode(&mut self) -> Result<TextureMode> {
        let token = self.advance()?;
        match token.word() {
            Some("modulate") => Ok(TextureMode::Modulate),
            Some("replace") => Ok(TextureMode::Replace),
            _ => Err(Error::scene(
                &token.location,
                format!("expected 'modulate' or 'replace', found {}", token.kind),
            )),
        }
    }

    /// `brick MORTAR W H M [map uv]`, the `brick` already read.
    fn parse_brick_texture(&mut self) -> Result<TextureKind> {
        let mortar = self.expect_surface("the brick mortar", Following::NumberCounts(&[3]))?;
        let brick_width = self.expect_positive("the brick width")?;
        let brick_height = self.expect_positive("the brick height")?;
        let mortar_width = self.expect_non_negative("the mortar width")?;
        let mapping = if self.eat_word("map")? {
            self.parse_mapping()?
        } else {
            Mapping::Uv
        };
        Ok(TextureKind::Brick {
            mortar,
            brick_width,
            brick_height,
            mortar_width,
            mapping,
        })
    }

    fn expect_positive(&mut self, what: &str) -> Result<f32> {
        let (value, location) = self.expect_number_at(what)?;
        if value <= 0.0 {
            return Err(Error::scene(
                &location,
                format!("{what} must be positive (got {value})"),
            ));
        }
        Ok(value)
    }
}
