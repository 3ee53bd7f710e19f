//! The Rayshade 4.0 scene language: text → [`SceneDescription`].
//!
//! The front end is a pipeline of small stages:
//! [`preprocess`] (an in-process C preprocessor: `#include`, `#define`, `#if`;
//! it hands macro-expanded text to the [`lexer`], characters → located
//! tokens, and maps every token back to its file and line) →
//! [`token::TokenSource`] → the parser (`parser.rs` and one file per family of
//! statements) → the plain [`SceneDescription`] that [`crate::scene`] builds from.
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

mod atmosphere;
mod coincident;
mod expr;
mod keywords;
mod lexer;
mod lights;
mod objects;
mod parser;
mod preprocess;
mod surfaces;
mod textures;
mod token;
mod triangle_runs;
mod view;

#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

pub(crate) use objects::MAX_INSTANCED_PRIMITIVES;

use crate::error::{Error, Result};
use crate::scene::description::SceneDescription;

pub use preprocess::{
    FileOpener, FileReader, IncludeFiles, MAX_EXPANSION_TOKENS, MAX_INCLUDE_DEPTH,
};
/// The scene's own limits, which the command line's options share.
pub use view::{MAX_DEPTH, MAX_FRAMES, MAX_SAMPLES};

/// The longest scene or include file we read. Real scenes are at most tens of
/// megabytes; the limit stops `#include "/dev/zero"`-like mistakes early.
pub const MAX_SCENE_FILE_BYTES: u64 = 1 << 30;

/// How include files are read from disk: opened to be read in blocks, and
/// only if they are regular files of at most [`MAX_SCENE_FILE_BYTES`].
fn disk_opener() -> FileOpener {
    Box::new(|p: &Path| Ok(Box::new(open_limited(p)?) as Box<dyn std::io::Read>))
}

/// A scene or include file opened for reading in blocks, if it is a regular
/// file of at most [`MAX_SCENE_FILE_BYTES`].
fn open_limited(path: &Path) -> std::io::Result<std::io::Take<std::fs::File>> {
    let file = crate::files::open_input(path)?;
    let length = file.metadata()?.len();
    if length > MAX_SCENE_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("the file is too large ({length} bytes; at most {MAX_SCENE_FILE_BYTES})"),
        ));
    }
    // `take`: a file that grows while it is read still stops at the limit.
    Ok(std::io::Read::take(file, MAX_SCENE_FILE_BYTES))
}
pub use surfaces::rayshade_default_surface;

/// What the preprocessor is given besides the file: cpp's `-D` and `-I`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ParseOptions {
    /// `(NAME, VALUE)` macros defined before the file is read, in order
    /// (`-DNAME` is `(NAME, "1")`, as in cpp).
    pub defines: Vec<(String, String)>,
    /// Folders searched for `#include` files after the including file's own.
    pub include_dirs: Vec<PathBuf>,
}

impl ParseOptions {
    /// Adds `NAME` (defined as `1`) or `NAME=VALUE`, as cpp's `-D` reads it.
    pub fn define(&mut self, definition: &str) {
        let (name, value) = definition.split_once('=').unwrap_or((definition, "1"));
        self.defines.push((name.to_string(), value.to_string()));
    }

    /// Adds the cpp arguments of Rayshade's `-P` option, e.g. `"-DFOO=2 -Ibar"`:
    /// `-D NAME[=VALUE]`, `-I DIR` (attached or as the next word). Words are
    /// split at white space; single or double quotes keep one word together.
    pub fn add_cpp_args(&mut self, arguments: &str) -> Result<()> {
        let words = split_words(arguments)?;
        let mut words = words.iter();
        while let Some(word) = words.next() {
            let (option, attached) = match word.get(..2) {
                Some(option @ ("-D" | "-I")) => (option, &word[2..]),
                _ => {
                    return Err(Error::Usage(format!(
                        "preprocessor argument '{word}' is not supported (only -D and -I)"
                    )))
                }
            };
            let value = if attached.is_empty() {
                match words.next() {
                    Some(value) => value.as_str(),
                    None => return Err(Error::Usage(format!("{option} needs a value"))),
                }
            } else {
                attached
            };
            if option == "-D" {
                self.define(value);
            } else {
                self.include_dirs.push(PathBuf::from(value));
            }
        }
        Ok(())
    }
}

fn split_words(text: &str) -> Result<Vec<String>> {
    let mut words = Vec::new();
    let mut word: Option<String> = None;
    let mut quote = None;
    for c in text.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.get_or_insert_with(String::new).push(c),
            (None, '"' | '\'') => {
                quote = Some(c);
                word.get_or_insert_with(String::new);
            }
            (None, c) if c.is_whitespace() => words.extend(word.take()),
            (None, c) => word.get_or_insert_with(String::new).push(c),
        }
    }
    if quote.is_some() {
        return Err(Error::Usage(format!(
            "unbalanced quote in preprocessor arguments '{text}'"
        )));
    }
    words.extend(word);
    Ok(words)
}

/// Reads and parses a scene file. `#include` and texture file names resolve
/// against the file's folder; error messages name files as their paths display.
pub fn parse_file(path: &Path) -> Result<SceneDescription> {
    parse_file_with(path, &ParseOptions::default())
}

/// [`parse_file`] with macros defined and include folders given beforehand.
pub fn parse_file_with(path: &Path, options: &ParseOptions) -> Result<SceneDescription> {
    let file = open_scene_file(path)?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    parse_source(
        Source::Stream(Box::new(file)),
        &path.display().to_string(),
        base_dir,
        options,
        IncludeFiles::Streamed(disk_opener()),
    )
}

/// The scene file opened by [`open_limited`], its errors the file's.
fn open_scene_file(path: &Path) -> Result<std::io::Take<std::fs::File>> {
    open_limited(path).map_err(|e| Error::file(path.display(), crate::files::io_message(&e)))
}

/// Bytes read through it are hashed on the way.
struct HashingReader<R> {
    inner: R,
    hasher: std::rc::Rc<std::cell::RefCell<blake3::Hasher>>,
}

impl<R: std::io::Read> std::io::Read for HashingReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.hasher.borrow_mut().update(&buf[..n]);
        Ok(n)
    }
}

/// [`parse_file_with`], returning beside the scene every file the
/// preprocessor read (the scene and its includes, each once, in the order
/// read), so that a command can refuse to write over any of them, each with
/// the BLAKE3 hash of its bytes as they were read: the scene's fingerprint
/// takes them from here instead of reading the files again. The scene file
/// is hashed as it is parsed, a block at a time.
pub fn parse_file_listing_sources(
    path: &Path,
    options: &ParseOptions,
) -> Result<(SceneDescription, Vec<(PathBuf, blake3::Hash)>)> {
    let hasher = std::rc::Rc::new(std::cell::RefCell::new(blake3::Hasher::new()));
    let file = HashingReader {
        inner: open_scene_file(path)?,
        hasher: hasher.clone(),
    };
    let base_dir = path.parent().unwrap_or(Path::new(""));
    let (desc, mut sources) = parse_listing_sources(
        Source::Stream(Box::new(file)),
        &path.display().to_string(),
        base_dir,
        options,
    )?;
    // The parse read the file to its end, so the hash covers all of it; an
    // include of the scene itself read the same bytes.
    sources.retain(|(known, _)| known != path);
    sources.insert(0, (path.to_path_buf(), hasher.borrow().finalize()));
    Ok((desc, sources))
}

/// [`parse_str_with`], returning beside the scene every file its
/// `#include`s read (each once, with its hash, as
/// [`parse_file_listing_sources`] does): what the scene's fingerprint must
/// cover and what must travel with the text to a machine without these files.
pub fn parse_str_listing_sources(
    source: &str,
    file_name: &str,
    base_dir: &Path,
    options: &ParseOptions,
) -> Result<(SceneDescription, Vec<(PathBuf, blake3::Hash)>)> {
    parse_listing_sources(
        Source::Text(source.to_string()),
        file_name,
        base_dir,
        options,
    )
}

/// A scene's text: whole, or a file read a block at a time.
pub(crate) enum Source {
    Text(String),
    Stream(Box<dyn std::io::Read>),
}

/// Parses `source` with includes opened from disk, recording every file the
/// preprocessor reads and the hash of its bytes (taken as they are read:
/// a successful parse reads each file to its end).
fn parse_listing_sources(
    source: Source,
    file_name: &str,
    base_dir: &Path,
    options: &ParseOptions,
) -> Result<(SceneDescription, Vec<(PathBuf, blake3::Hash)>)> {
    use std::cell::RefCell;
    use std::rc::Rc;
    type Hashed = Vec<(PathBuf, Rc<RefCell<blake3::Hasher>>)>;
    let opened: Rc<RefCell<Hashed>> = Rc::default();
    let mut disk = disk_opener();
    let recorded = opened.clone();
    let opener: FileOpener = Box::new(move |p: &Path| {
        let file = disk(p)?;
        let mut list = recorded.borrow_mut();
        if list.iter().any(|(known, _)| known == p) {
            // Included again: hashed the first time.
            return Ok(file);
        }
        let hasher = Rc::new(RefCell::new(blake3::Hasher::new()));
        list.push((p.to_path_buf(), hasher.clone()));
        Ok(Box::new(HashingReader {
            inner: file,
            hasher,
        }))
    });
    let includes = IncludeFiles::Streamed(opener);
    let desc = parse_source(source, file_name, base_dir, options, includes)?;
    let sources = opened
        .borrow()
        .iter()
        .map(|(path, hasher)| (path.clone(), hasher.borrow().finalize()))
        .collect();
    Ok((desc, sources))
}

/// Parses scene text. `file_name` is what error messages print; relative file
/// names (includes, textures) resolve against `base_dir`.
pub fn parse_str(source: &str, file_name: &str, base_dir: &Path) -> Result<SceneDescription> {
    parse_str_with(source, file_name, base_dir, &ParseOptions::default())
}

/// [`parse_str`] with macros defined and include folders given beforehand.
pub fn parse_str_with(
    source: &str,
    file_name: &str,
    base_dir: &Path,
    options: &ParseOptions,
) -> Result<SceneDescription> {
    parse_source(
        Source::Text(source.to_string()),
        file_name,
        base_dir,
        options,
        IncludeFiles::Streamed(disk_opener()),
    )
}

/// [`parse_str_with`] with `#include` files read by `read_file` instead of
/// from disk (in-memory scenes, fuzzing). Texture and height field files named
/// by the scene are still only names here; the builder reads them.
pub fn parse_str_with_reader(
    source: &str,
    file_name: &str,
    base_dir: &Path,
    options: &ParseOptions,
    read_file: FileReader,
) -> Result<SceneDescription> {
    parse_source(
        Source::Text(source.to_string()),
        file_name,
        base_dir,
        options,
        read_file,
    )
}

/// Runs the preprocessor and lexer alone over `source` to the end of the
/// input and returns how many Rayshade tokens it produced: the first stage of
/// [`parse_str_with_reader`], for tests and fuzzing.
pub fn preprocess_str(
    source: &str,
    file_name: &str,
    options: &ParseOptions,
    read_file: FileReader,
) -> Result<usize> {
    use token::{TokenKind, TokenSource};
    let mut tokens = preprocess::Preprocessor::new(
        source.to_string(),
        file_name,
        Path::new(""),
        &options.defines,
        &options.include_dirs,
        read_file,
    )?;
    let mut count = 0;
    while tokens.next_token()?.kind != TokenKind::Eof {
        count += 1;
    }
    Ok(count)
}

/// Preprocesses, lexes and parses `source` (text, or a file read in blocks).
fn parse_source(
    source: Source,
    file_name: &str,
    base_dir: &Path,
    options: &ParseOptions,
    include_files: impl Into<IncludeFiles>,
) -> Result<SceneDescription> {
    let (defines, dirs) = (&options.defines, &options.include_dirs);
    let tokens = match source {
        Source::Text(text) => {
            preprocess::Preprocessor::new(text, file_name, base_dir, defines, dirs, include_files)?
        }
        Source::Stream(stream) => preprocess::Preprocessor::streaming(
            stream,
            file_name,
            base_dir,
            defines,
            dirs,
            include_files,
        )?,
    };
    parser::Parser::new(tokens, base_dir).parse_scene()
}
