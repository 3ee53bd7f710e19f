//! The Rayshade 4.0 scene language: text → [`SceneDescription`].
//!
//! The front end is a pipeline of small stages:
//! [`lexer`] (characters → located tokens) → [`token::TokenSource`] (the seam
//! where a preprocessor for `#include`/`#define` will sit) → the parser
//! (`parser.rs` and one file per family of statements) → the plain
//! [`SceneDescription`] that [`crate::scene`] builds from.
//!
//! What is read today: viewing (`eyep lookp up fov screen aperture
//! focaldist`), render options (`sample(s) background maxdepth cutoff
//! outfile`), every light type, named and inline surfaces with `applysurf` and
//! `cursurf`, the primitives `sphere triangle triangleuv poly(gon) plane disc
//! box`, image textures, parenthesised expressions and `define`, and stochray's
//! extensions (`glossy`, `frosted`, `texture brick`, `mode`). Every other
//! construct of the language is reported as "not supported yet" where it stands.
//!
//! Every error is [`Error::Scene`] and prints as `FILE:LINE:COLUMN: message`.

mod expr;
mod keywords;
mod lexer;
mod lights;
mod objects;
mod parser;
mod surfaces;
mod textures;
mod token;
mod view;

#[cfg(test)]
mod tests;

use std::path::Path;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::scene::description::SceneDescription;

pub use surfaces::rayshade_default_surface;

/// Reads and parses a scene file. Texture file names resolve against the
/// file's folder; error messages name the file as `path` displays.
pub fn parse_file(path: &Path) -> Result<SceneDescription> {
    let bytes = std::fs::read(path).map_err(|e| Error::file(path.display(), e))?;
    // Old scene files carry Latin-1 in their comments; that must not stop them.
    let source = String::from_utf8(bytes)
        .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned());
    let base_dir = path.parent().unwrap_or(Path::new(""));
    parse_source(source, &path.display().to_string(), base_dir)
}

/// Parses scene text. `file_name` is what error messages print; relative file
/// names (textures) resolve against `base_dir`.
pub fn parse_str(source: &str, file_name: &str, base_dir: &Path) -> Result<SceneDescription> {
    parse_source(source.to_string(), file_name, base_dir)
}

fn parse_source(source: String, file_name: &str, base_dir: &Path) -> Result<SceneDescription> {
    let lexer = lexer::Lexer::new(source, Arc::from(file_name));
    parser::Parser::new(lexer, base_dir).parse_scene()
}
