//! Textures after an object (`yacc.y`: `Textures`, `Texture`, `Texturetype`,
//! `ImageText`, `ImageTextOption`, `Mapping`), applied in file order.
//!
//! ```text
//! texture checker SURF
//! texture blotch MIX SURF
//! texture bump SCALE
//! texture marble [COLORMAP]
//! texture fbm OFFSET SCALE H LAMBDA OCTAVES THRESH [COLORMAP]
//! texture fbmbump OFFSET SCALE H LAMBDA OCTAVES
//! texture wood
//! texture gloss GLOSSINESS
//! texture cloud SCALE H LAMBDA OCTAVES CTHRESH LTHRESH TRANSCALE
//! texture sky SCALE H LAMBDA OCTAVES CTHRESH LTHRESH
//! texture stripe SURF WIDTH BUMP [MAPPING]
//! texture image FILE [OPTION...]
//!     component ambient|diffuse|specular|specpow|reflect|transp|body|index|bump
//!     range HIGH LOW          image value 1 maps to HIGH, 0 to LOW (Rayshade's order)
//!     smooth                  interpolate between texels
//!     textsurf SURFACE        the surface the image modulates instead of the object's
//!     tile U V                repeat count (0: forever)
//!     MAPPING
//!     mode modulate|replace   stochray extension: modulate (default) or replace the colour
//! texture brick MORTAR W H M [MAPPING]    stochray extension
//!
//! MAPPING: map uv
//!        | map spherical   [ORIGIN UP UAXIS]
//!        | map cylindrical [ORIGIN UP UAXIS]
//!        | map planar      [ORIGIN VAXIS UAXIS]
//! ```
//!
//! OCTAVES is Rayshade's `IExpr`, truncated toward zero. A COLORMAP is a file
//! name, resolved against the scene's folder.

use super::keywords::{did_you_mean, is_rayshade_keyword, suggestion_suffix};
use super::parser::Parser;
use super::surfaces::Following;
use super::token::{TokenKind, TokenSource};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::scene::description::{
    ImageTextureDesc, Mapping, SurfaceComponent, TextureDesc, TextureKind, TextureMode,
};

const TEXTURE_TYPES: &[&str] = &[
    "image", "brick", "checker", "blotch", "bump", "marble", "fbm", "fbmbump", "wood", "gloss",
    "cloud", "sky", "stripe", "mount", "windy",
];

/// Rayshade has no limit; past ~30 octaves of λ = 2 the frequencies exceed
/// what f32 coordinates resolve.
const MAX_OCTAVES: u32 = 64;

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
                Some(w) if TEXTURE_TYPES.contains(&w) => self.parse_solid_texture(w)?,
                word => {
                    let suggestion =
                        word.and_then(|w| did_you_mean(w, TEXTURE_TYPES.iter().copied()));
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

    /// `map METHOD [ORIGIN AXIS AXIS]`, the `map` already read.
    fn parse_mapping(&mut self) -> Result<Mapping> {
        let token = self.advance()?;
        let method = match token.word() {
            Some(method @ ("uv" | "spherical" | "cylindrical" | "planar")) => method.to_owned(),
            _ => {
                return Err(Error::scene(
                    &token.location,
                    format!(
                        "expected a mapping (uv, spherical, cylindrical or planar), found {}",
                        token.kind
                    ),
                ))
            }
        };
        if method == "uv" {
            return Ok(Mapping::Uv);
        }
        let vectors = if self.next_starts_number()? {
            let second = if method == "planar" {
                "v axis"
            } else {
                "up vector"
            };
            let origin = self.expect_vector(&format!("the {method} mapping's origin"))?;
            let axis_a = self.expect_vector(&format!("the {method} mapping's {second}"))?;
            let u_axis = self.expect_vector(&format!("the {method} mapping's u axis"))?;
            (origin, axis_a, u_axis)
        } else if method == "planar" {
            (Vec3::ZERO, Vec3::Y, Vec3::X)
        } else {
            (Vec3::ZERO, Vec3::Z, Vec3::X)
        };
        let (origin, axis_a, u_axis) = vectors;
        let mapping = match method.as_str() {
            "spherical" => Mapping::Spherical {
                origin,
                up: axis_a,
                u_axis,
            },
            "cylindrical" => Mapping::Cylindrical {
                origin,
                up: axis_a,
                u_axis,
            },
            _ => Mapping::Planar {
                origin,
                v_axis: axis_a,
                u_axis,
            },
        };
        // Degenerate axes are the builder's to refuse (it resolves the mapping).
        Ok(mapping)
    }

    /// `[map ...]`: the primitive's (u, v) unless a mapping follows.
    fn parse_optional_mapping(&mut self) -> Result<Mapping> {
        if self.eat_word("map")? {
            self.parse_mapping()
        } else {
            Ok(Mapping::Uv)
        }
    }

    /// Every texture but `image` and `brick`, its name already read.
    fn parse_solid_texture(&mut self, name: &str) -> Result<TextureKind> {
        let kind = match name {
            "checker" => TextureKind::Checker {
                surface: self.expect_surface("the checker texture", Following::NoNumbers)?,
            },
            "blotch" => {
                let mix = self.expect_number("the blotch mix")?;
                let surface = self.expect_surface("the blotch texture", Following::NoNumbers)?;
                TextureKind::Blotch { mix, surface }
            }
            "bump" => TextureKind::Bump {
                scale: self.expect_number("the bump scale")?,
            },
            "marble" => TextureKind::Marble {
                colormap: self.parse_optional_colormap()?,
            },
            "fbm" => {
                let offset = self.expect_number("the fbm offset")?;
                let scale = self.expect_number("the fbm scale")?;
                let h = self.expect_number("the fbm H")?;
                let lambda = self.expect_lambda("the fbm lambda")?;
                let octaves = self.expect_count("the fbm octaves", 0, MAX_OCTAVES)?;
                let threshold = self.expect_number("the fbm threshold")?;
                let colormap = self.parse_optional_colormap()?;
                TextureKind::Fbm {
                    offset,
                    scale,
                    h,
                    lambda,
                    octaves,
                    threshold,
                    colormap,
                }
            }
            "fbmbump" => {
                let offset = self.expect_number("the fbmbump offset")?;
                let scale = self.expect_number("the fbmbump scale")?;
                let h = self.expect_number("the fbmbump H")?;
                let lambda = self.expect_lambda("the fbmbump lambda")?;
                let octaves = self.expect_count("the fbmbump octaves", 0, MAX_OCTAVES)?;
                TextureKind::FbmBump {
                    offset,
                    scale,
                    h,
                    lambda,
                    octaves,
                }
            }
            "wood" => TextureKind::Wood,
            "gloss" => TextureKind::Gloss {
                glossiness: self.expect_number("the glossiness")?,
            },
            "cloud" => {
                let scale = self.expect_number("the cloud scale")?;
                let h = self.expect_number("the cloud H")?;
                let lambda = self.expect_lambda("the cloud lambda")?;
                let octaves = self.expect_count("the cloud octaves", 0, MAX_OCTAVES)?;
                let cthresh = self.expect_number("the cloud threshold")?;
                let lthresh = self.expect_number("the cloud limb threshold")?;
                let (transcale, at) = self.expect_number_at("the cloud transparency scale")?;
                if transcale == 0.0 {
                    return Err(Error::scene(
                        &at,
                        "the cloud transparency scale must not be 0",
                    ));
                }
                TextureKind::Cloud {
                    scale,
                    h,
                    lambda,
                    octaves,
                    cthresh,
                    lthresh,
                    transcale,
                }
            }
            "sky" => {
                let scale = self.expect_number("the sky scale")?;
                let h = self.expect_number("the sky H")?;
                let lambda = self.expect_lambda("the sky lambda")?;
                let octaves = self.expect_count("the sky octaves", 0, MAX_OCTAVES)?;
                let cthresh = self.expect_number("the sky cloud threshold")?;
                let (lthresh, at) = self.expect_number_at("the sky clear threshold")?;
                if lthresh == cthresh {
                    return Err(Error::scene(
                        &at,
                        "the sky's clear and cloud thresholds must differ",
                    ));
                }
                TextureKind::Sky {
                    scale,
                    h,
                    lambda,
                    octaves,
                    cthresh,
                    lthresh,
                }
            }
            "stripe" => {
                let surface =
                    self.expect_surface("the stripe texture", Following::NumberCounts(&[2]))?;
                let width = self.expect_number("the stripe width")?;
                let bump = self.expect_number("the stripe bump")?;
                let mapping = self.parse_optional_mapping()?;
                TextureKind::Stripe {
                    surface,
                    width,
                    bump,
                    mapping,
                }
            }
            "mount" => {
                let (name, _) = self.expect_file_name("the mount colour map")?;
                let colormap = self.resolve_path(&name);
                let turbulence = self.expect_number("the mount turbulence")?;
                let slope = self.expect_number("the mount slope")?;
                TextureKind::Mount {
                    colormap,
                    turbulence,
                    slope,
                }
            }
            "windy" => {
                let scale = self.expect_number("the windy scale")?;
                let wind_scale = self.expect_number("the windy wind scale")?;
                let chaos_scale = self.expect_number("the windy chaos scale")?;
                let bump_scale = self.expect_number("the windy bump scale")?;
                let octaves = self.expect_count("the windy octaves", 0, MAX_OCTAVES)?;
                let t_scale = self.expect_number("the windy octave scale")?;
                let h_scale = self.expect_number("the windy octave weight")?;
                let offset = self.expect_number("the windy offset")?;
                TextureKind::Windy {
                    scale,
                    wind_scale,
                    chaos_scale,
                    bump_scale,
                    octaves,
                    t_scale,
                    h_scale,
                    offset,
                }
            }
            other => unreachable!("TEXTURE_TYPES lists {other}"),
        };
        Ok(kind)
    }

    /// fBm's λ: a positive number (ω = λ^(−(1+2H)/2) needs it).
    fn expect_lambda(&mut self, what: &str) -> Result<f32> {
        self.expect_positive(what)
    }

    /// Rayshade's optional `Filename` after `marble` and `fbm`: a path, or a
    /// word that is not a keyword (a keyword starts what follows the texture).
    fn parse_optional_colormap(&mut self) -> Result<Option<std::path::PathBuf>> {
        let is_file = match &self.peek()?.kind {
            TokenKind::Path(_) => true,
            TokenKind::Word(word) => !is_rayshade_keyword(word),
            _ => false,
        };
        if !is_file {
            return Ok(None);
        }
        let (name, _) = self.expect_file_name("the colour map")?;
        Ok(Some(self.resolve_path(&name)))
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

    /// `brick MORTAR W H M [map ...]`, the `brick` already read.
    fn parse_brick_texture(&mut self) -> Result<TextureKind> {
        let mortar = self.expect_surface("the brick mortar", Following::NumberCounts(&[3]))?;
        let brick_width = self.expect_positive("the brick width")?;
        let brick_height = self.expect_positive("the brick height")?;
        let mortar_width = self.expect_non_negative("the mortar width")?;
        let mapping = self.parse_optional_mapping()?;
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

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use crate::error::Error;
    use crate::lang::parse_str;
    use crate::math::Vec3;
    use crate::scene::description::{Mapping, SceneDescription, SurfaceId, TextureKind};

    const RED: &str = "surface red diffuse 1 0 0\n";

    fn parse(source: &str) -> Result<SceneDescription, Error> {
        parse_str(source, "t.ray", Path::new("scenes"))
    }

    /// The kinds of the only object's textures.
    fn kinds(textures: &str) -> Vec<TextureKind> {
        let source = format!("{RED}sphere 1 0 0 0 {textures}");
        let scene = parse(&source).unwrap_or_else(|e| panic!("{source}: {e}"));
        assert_eq!(scene.objects.len(), 1, "{source}");
        scene.objects[0]
            .textures
            .iter()
            .map(|t| t.kind.clone())
            .collect()
    }

    fn kind(texture: &str) -> TextureKind {
        let mut all = kinds(texture);
        assert_eq!(all.len(), 1, "{texture}");
        all.remove(0)
    }

    fn error(source: &str) -> String {
        match parse(&format!("{RED}{source}")) {
            Ok(scene) => panic!("expected an error for {source:?}, parsed {scene:?}"),
            Err(e) => e.to_string(),
        }
    }

    /// `red` is the first surface defined.
    const RED_ID: SurfaceId = SurfaceId(0);

    #[test]
    fn every_solid_texture_parses_with_its_arguments() {
        assert_eq!(
            kind("texture checker red"),
            TextureKind::Checker { surface: RED_ID }
        );
        assert_eq!(
            kind("texture blotch 0.4 red"),
            TextureKind::Blotch {
                mix: 0.4,
                surface: RED_ID
            }
        );
        assert_eq!(kind("texture bump 0.3"), TextureKind::Bump { scale: 0.3 });
        assert_eq!(
            kind("texture marble"),
            TextureKind::Marble { colormap: None }
        );
        assert_eq!(
            kind("texture marble maps/veins.map"),
            TextureKind::Marble {
                colormap: Some(PathBuf::from("scenes/maps/veins.map"))
            }
        );
        assert_eq!(
            kind("texture fbm 0 1 0.5 2 6.9 0.1"),
            TextureKind::Fbm {
                offset: 0.0,
                scale: 1.0,
                h: 0.5,
                lambda: 2.0,
                octaves: 6,
                threshold: 0.1,
                colormap: None
            }
        );
        assert_eq!(
            kind("texture fbm 0 1 0.5 2 6 0 planet.map"),
            TextureKind::Fbm {
                offset: 0.0,
                scale: 1.0,
                h: 0.5,
                lambda: 2.0,
                octaves: 6,
                threshold: 0.0,
                colormap: Some(PathBuf::from("scenes/planet.map"))
            }
        );
        assert_eq!(
            kind("texture fbmbump 0 -0.2 0.5 2 4"),
            TextureKind::FbmBump {
                offset: 0.0,
                scale: -0.2,
                h: 0.5,
                lambda: 2.0,
                octaves: 4
            }
        );
        assert_eq!(kind("texture wood"), TextureKind::Wood);
        assert_eq!(
            kind("texture gloss 0.9"),
            TextureKind::Gloss { glossiness: 0.9 }
        );
        assert_eq!(
            kind("texture cloud 0.5 0.5 2 6 0.45 0.6 0.1"),
            TextureKind::Cloud {
                scale: 0.5,
                h: 0.5,
                lambda: 2.0,
                octaves: 6,
                cthresh: 0.45,
                lthresh: 0.6,
                transcale: 0.1
            }
        );
        assert_eq!(
            kind("texture sky 1 0.5 2 6 0.6 0.4"),
            TextureKind::Sky {
                scale: 1.0,
                h: 0.5,
                lambda: 2.0,
                octaves: 6,
                cthresh: 0.6,
                lthresh: 0.4
            }
        );
        assert_eq!(
            kind("texture stripe red 0.1 0.5"),
            TextureKind::Stripe {
                surface: RED_ID,
                width: 0.1,
                bump: 0.5,
                mapping: Mapping::Uv
            }
        );
    }

    #[test]
    fn textures_follow_one_another_in_order() {
        let all = kinds("texture wood texture marble texture bump 1 texture checker red");
        assert_eq!(all.len(), 4);
        assert_eq!(all[0], TextureKind::Wood);
        assert_eq!(all[1], TextureKind::Marble { colormap: None });
        assert_eq!(all[2], TextureKind::Bump { scale: 1.0 });
        // A texture's inline surface: checker with a surface specification.
        let inline = kind("texture checker diffuse 0 0 1");
        assert!(matches!(inline, TextureKind::Checker { surface } if surface != RED_ID));
    }

    #[test]
    fn mappings_parse_with_and_without_axes() {
        let mapping = |text: &str| match kind(&format!("texture stripe red 0.1 0.5 {text}")) {
            TextureKind::Stripe { mapping, .. } => mapping,
            other => panic!("{other:?}"),
        };
        let v = Vec3::new;
        assert_eq!(mapping("map uv"), Mapping::Uv);
        assert_eq!(
            mapping("map spherical"),
            Mapping::Spherical {
                origin: Vec3::ZERO,
                up: Vec3::Z,
                u_axis: Vec3::X
            }
        );
        assert_eq!(
            mapping("map cylindrical 1 2 3 0 1 0 1 0 0"),
            Mapping::Cylindrical {
                origin: v(1.0, 2.0, 3.0),
                up: Vec3::Y,
                u_axis: Vec3::X
            }
        );
        assert_eq!(
            mapping("map planar"),
            Mapping::Planar {
                origin: Vec3::ZERO,
                v_axis: Vec3::Y,
                u_axis: Vec3::X
            }
        );
        assert_eq!(
            mapping("map planar 0 0 1 0 0 2 3 0 0"),
            Mapping::Planar {
                origin: Vec3::Z,
                v_axis: v(0.0, 0.0, 2.0),
                u_axis: v(3.0, 0.0, 0.0)
            }
        );
        // Image textures take every mapping too.
        match kind("texture image a.ppm map spherical 0 0 0 0 0 1 1 0 0 smooth") {
            TextureKind::Image(image) => {
                assert!(image.smooth);
                assert!(matches!(image.mapping, Mapping::Spherical { .. }));
            }
            other => panic!("{other:?}"),
        }
        // So does brick.
        match kind("texture brick red 1 0.5 0.1 map planar") {
            TextureKind::Brick { mapping, .. } => {
                assert!(matches!(mapping, Mapping::Planar { .. }))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_wrong_argument_count_is_a_located_error() {
        let cases = [
            (
                "sphere 1 0 0 0 texture bump",
                "t.ray:2:28: expected a number for the bump scale, found end of file",
            ),
            (
                "sphere 1 0 0 0 texture fbm 0 1 0.5 2 6",
                "t.ray:2:39: expected a number for the fbm threshold, found end of file",
            ),
            (
                "sphere 1 0 0 0 texture fbmbump 0 1 0.5 2\nsphere 1 0 0 0",
                "t.ray:3:1: expected a number for the fbmbump octaves, found 'sphere'",
            ),
            (
                "sphere 1 0 0 0 texture cloud 0.5 0.5 2 6 0.45 0.6",
                "t.ray:2:50: expected a number for the cloud transparency scale, found end of file",
            ),
            (
                "sphere 1 0 0 0 texture sky 1 0.5 2 6 0.6",
                "t.ray:2:41: expected a number for the sky clear threshold, found end of file",
            ),
            (
                "sphere 1 0 0 0 texture gloss",
                "t.ray:2:29: expected a number for the glossiness, found end of file",
            ),
            (
                "sphere 1 0 0 0 texture stripe red 0.1",
                "t.ray:2:38: expected a number for the stripe bump, found end of file",
            ),
            (
                "sphere 1 0 0 0 texture blotch red",
                "t.ray:2:31: expected a number for the blotch mix, found 'red'",
            ),
            (
                "sphere 1 0 0 0 texture checker",
                "t.ray:2:31: expected a surface (a name or surface properties) for the checker texture, found end of file",
            ),
            (
                "sphere 1 0 0 0 texture stripe red 0.1 0.5 map planar 0 0 0 1 0 0",
                "t.ray:2:65: expected 3 numbers for the planar mapping's u axis, found end of file",
            ),
        ];
        for (source, expected) in cases {
            assert_eq!(error(source), expected, "for {source:?}");
        }
        // One number too many is left over for the next statement.
        let extra = error("sphere 1 0 0 0 texture bump 1 2");
        assert!(
            extra.starts_with("t.ray:2:31: expected a statement"),
            "{extra}"
        );
    }

    #[test]
    fn bad_values_are_located_errors() {
        let cases = [
            (
                "sphere 1 0 0 0 texture fbm 0 1 0.5 0 6 0",
                "t.ray:2:36: the fbm lambda must be positive (got 0)",
            ),
            (
                "sphere 1 0 0 0 texture sky 1 0.5 2 -1 0.6 0.4",
                "t.ray:2:36: the sky octaves must be between 0 and 64 (got -1)",
            ),
            (
                "sphere 1 0 0 0 texture sky 1 0.5 2 6 0.5 0.5",
                "t.ray:2:42: the sky's clear and cloud thresholds must differ",
            ),
            (
                "sphere 1 0 0 0 texture cloud 0.5 0.5 2 6 0.45 0.6 0",
                "t.ray:2:51: the cloud transparency scale must not be 0",
            ),
            (
                "sphere 1 0 0 0 texture image a.ppm map conical",
                "t.ray:2:40: expected a mapping (uv, spherical, cylindrical or planar), found 'conical'",
            ),
            (
                "sphere 1 0 0 0 texture marbel",
                "t.ray:2:24: expected a texture type, found 'marbel' (did you mean 'marble'?)",
            ),
        ];
        for (source, expected) in cases {
            assert_eq!(error(source), expected, "for {source:?}");
        }
    }
}
