//! An in-process C preprocessor for `.ray` files, between the text and the
//! Rayshade lexer (Rayshade 4.0 ran every scene through the system `cpp`).
//!
//! Each source line is split into C preprocessing tokens (identifiers,
//! pp-numbers, strings, punctuators) that know their `file:line:column`.
//! Directive lines are obeyed; other lines are macro-expanded and written back
//! as text, which the ordinary Rayshade [`Lexer`] reads. A map from every
//! column of that text to the source place of the preprocessing token there
//! turns the lexer's locations back into real ones, so errors name the right
//! file and line through includes; a token that came out of a macro expansion
//! is located at the macro's use site.
//!
//! What is read: `#include "f"` and `<f>` (both searched in the including
//! file's folder, then in the `-I` folders), `#define` object- and
//! function-like macros, `#undef`, `#if #ifdef #ifndef #elif #else #endif`
//! with C's integer constant expressions and `defined`, `#line` (and cpp's own
//! `# N "file"` markers), `#error`, backslash-newline continuation. `#pragma`,
//! `#ident` and `#warning` are ignored. Function-like macros take `#`, `##`
//! and variadic parameters (`...` as `__VA_ARGS__`, GNU's `NAME...`).
//!
//! Directive mistakes are warnings, not errors: GNU cpp reports them and goes
//! on, and Rayshade renders what cpp wrote (it never looks at cpp's exit
//! status). So a line like `# a comment` or `#!`, an unknown directive, a
//! malformed `#define` or `#line`, `#error`, an `#else` or `#endif` without
//! its `#if`, or an `#if` left open at the end of its file is reported and
//! dropped as cpp drops it; an `#if` whose expression is malformed counts as
//! false. What cpp stops on (an include it cannot open) stays an error.
//!
//! Comments: `/* */` as always, and also `//` to the end of the line. Rayshade's
//! own lexer has no `//`, but its scenes were read through cpp, and every cpp
//! since C99 (and GNU cpp before that) strips `//` comments; so does stochray.
//!
//! Macro expansion follows C: arguments are expanded before substitution, the
//! result is rescanned, and a macro is never expanded inside its own
//! expansion (Prosser's hide sets). The text Rayshade reads is what cpp
//! writes: tokens that were adjacent in the source stay adjacent (so
//! `surf-N` with `N` defined as `3` reads as the word `surf-3`, as with cpp),
//! and a space is put between an expansion and a neighbour it would
//! otherwise glue to.
//!
//! Every input terminates: includes nest at most [`MAX_INCLUDE_DEPTH`] deep and
//! a file that includes itself (directly or not) is an error unless an include
//! guard stops it, one line's macro expansion may produce at most
//! [`MAX_EXPANSION_TOKENS`] tokens, and nesting is bounded wherever it recurses.

use std::collections::{HashMap, VecDeque};
use std::io::Read;
use std::path::{Component, Path, PathBuf};
use std::rc::Rc;
use std::sync::Arc;

use super::lexer::Lexer;
use super::token::{PlainTriangles, Token, TokenKind, TokenSource};
use crate::error::{Error, Result, SourceLocation, Warning};

/// Deeper include nesting than this is an error (cpp allows 200; no scene needs 64).
pub const MAX_INCLUDE_DEPTH: usize = 64;
/// The tokens one source line may expand to, counting intermediate rescans.
pub const MAX_EXPANSION_TOKENS: usize = 1_000_000;
/// Files opened by `#include` in one parse; beyond this an include tree is runaway.
const MAX_INCLUDES: usize = 100_000;
/// Nesting of macro calls inside macro arguments, and of `#if` parentheses.
const MAX_NESTING: u32 = 200;
/// Macros expanded inside each other's expansions (a token's hide set): a
/// chain `#define M0 M1`, `#define M1 M2`, ... is refused beyond this, as
/// each link's hide set is a copy of the one before (cost quadratic in the
/// chain; 100 000 links took minutes). cpp has no limit; no scene needs one.
const MAX_EXPANSION_DEPTH: usize = 1000;
/// Text handed to the lexer at once; lines are batched for speed.
const CHUNK_BYTES: usize = 32 * 1024;
/// A scene file is read in blocks of this size, not whole.
const STREAM_BLOCK_BYTES: usize = 1 << 20;

/// The macros GNU cpp (12, x86-64 Linux: the cpp Rayshade 4.0.6 runs)
/// defines before the file, as far as a scene could ask for them: the system
/// (`#ifdef unix`), the compiler and the C standard. `__LINE__` is
/// [`LINE_MACRO`]; `__FILE__` is not read. Every name contains `unix` or `linux` or
/// starts with `__` (see [`may_name_predefined`]).
const PREDEFINED_MACROS: &[(&str, &str)] = &[
    ("unix", "1"),
    ("linux", "1"),
    ("__unix", "1"),
    ("__unix__", "1"),
    ("__linux", "1"),
    ("__linux__", "1"),
    ("__gnu_linux__", "1"),
    ("__ELF__", "1"),
    ("__x86_64", "1"),
    ("__x86_64__", "1"),
    ("__amd64", "1"),
    ("__amd64__", "1"),
    ("__LP64__", "1"),
    ("__STDC__", "1"),
    ("__STDC_HOSTED__", "1"),
    ("__STDC_VERSION__", "201710L"),
    ("__GNUC__", "12"),
    ("__GNUC_MINOR__", "2"),
    ("__GNUC_PATCHLEVEL__", "0"),
    ("__CHAR_BIT__", "8"),
    ("__SIZEOF_INT__", "4"),
    ("__SIZEOF_LONG__", "8"),
    ("__SIZEOF_POINTER__", "8"),
    ("__SIZEOF_FLOAT__", "4"),
    ("__SIZEOF_DOUBLE__", "8"),
];

/// The one dynamic macro read: the line of its use (GNU cpp's `__LINE__`).
const LINE_MACRO: &str = "__LINE__";

/// Whether a line (ASCII) could name one of [`PREDEFINED_MACROS`]: it holds
/// `__`, `unix` or `linux`. One pass, so that lines of a scene that defines
/// no macro of its own need not be split into words.
fn may_name_predefined(line: &[u8]) -> bool {
    line.iter().enumerate().any(|(i, &b)| {
        let rest = &line[i..];
        match b {
            b'_' => rest.starts_with(b"__"),
            b'u' => rest.starts_with(b"unix"),
            b'l' => rest.starts_with(b"linux"),
            _ => false,
        }
    })
}

/// Reads a file's bytes whole (in-memory scenes, tests, fuzzing).
pub type FileReader = Box<dyn FnMut(&Path) -> std::io::Result<Vec<u8>>>;

/// Opens a file to be read a block at a time, as the scene file is.
pub type FileOpener = Box<dyn FnMut(&Path) -> std::io::Result<Box<dyn Read>>>;

/// How `#include` files are read: whole, or opened and read in blocks of
/// [`STREAM_BLOCK_BYTES`] (from disk: a large include is never held whole).
/// Both read the same text, so tokens, places and errors are the same.
pub enum IncludeFiles {
    Whole(FileReader),
    Streamed(FileOpener),
}

impl From<FileReader> for IncludeFiles {
    fn from(reader: FileReader) -> IncludeFiles {
        IncludeFiles::Whole(reader)
    }
}

impl IncludeFiles {
    /// A scanner over the file at `path`, if it can be opened.
    fn open(&mut self, path: &Path) -> std::io::Result<Scanner> {
        let name = Arc::from(path.display().to_string());
        Ok(match self {
            IncludeFiles::Whole(read) => {
                let text = String::from_utf8(read(path)?)
                    .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned());
                Scanner::new(text, name)
            }
            IncludeFiles::Streamed(open) => {
                Scanner::streaming(open(path)?, name, STREAM_BLOCK_BYTES)
            }
        })
    }
}

// ----- preprocessing tokens -----

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PpKind {
    Identifier,
    Number,
    /// A `"..."` or `'...'` literal, quotes included.
    Literal,
    Punctuator,
}

/// Names of the macros a token must not be expanded by (a hide set).
type HideSet = Option<Rc<Vec<Rc<str>>>>;

#[derive(Clone, Debug)]
struct PpToken {
    kind: PpKind,
    text: Rc<str>,
    /// Where it is in the source; for a token of a macro expansion, the use site.
    location: SourceLocation,
    /// White space (or a line break) before it.
    space_before: bool,
    /// Produced by a macro expansion rather than read from the source.
    expanded: bool,
    hide: HideSet,
}

impl PpToken {
    fn is_punct(&self, text: &str) -> bool {
        self.kind == PpKind::Punctuator && &*self.text == text
    }

    fn identifier(&self) -> Option<&str> {
        (self.kind == PpKind::Identifier).then_some(&*self.text)
    }

    fn is_hidden_from(&self, name: &str) -> bool {
        self.hide
            .as_ref()
            .is_some_and(|set| set.iter().any(|n| &**n == name))
    }
}

fn hide_union(a: &HideSet, b: &HideSet) -> HideSet {
    match (a, b) {
        (None, x) | (x, None) => x.clone(),
        (Some(a), Some(b)) => {
            let mut names: Vec<Rc<str>> = a.to_vec();
            for name in b.iter() {
                if !names.contains(name) {
                    names.push(name.clone());
                }
            }
            Some(Rc::new(names))
        }
    }
}

fn hide_intersection(a: &HideSet, b: &HideSet) -> HideSet {
    match (a, b) {
        (Some(a), Some(b)) => {
            let names: Vec<Rc<str>> = a.iter().filter(|n| b.contains(n)).cloned().collect();
            (!names.is_empty()).then(|| Rc::new(names))
        }
        _ => None,
    }
}

// ----- the scanner: characters → lines of preprocessing tokens -----

/// True if `word` (ASCII) is the name of a macro, `__LINE__` included.
fn is_macro_name(word: &[u8], macros: &HashMap<Rc<str>, Macro>) -> bool {
    std::str::from_utf8(word).is_ok_and(|w| macros.contains_key(w) || w == LINE_MACRO)
}

/// Splits one file into logical lines of tokens, removing comments and
/// backslash-newlines.
struct Scanner {
    text: String,
    pos: usize,
    /// Physical line and column of `pos`, 1-based, columns in characters.
    line: u32,
    column: u32,
    /// The name errors print; `#line` may change it.
    file: Arc<str>,
    /// Added to physical lines, set by `#line`.
    line_delta: i64,
    /// Where a line's first NUL byte outside comments was passed: GNU cpp
    /// reads a NUL as white space and warns once for the line.
    null_characters: Vec<SourceLocation>,
    /// Where a comment that the file ends in began: GNU cpp reports it and
    /// keeps what came before (Rayshade renders that), so it is a warning.
    unterminated_comment: Option<SourceLocation>,
    /// The rest of the file when it is read in blocks: `text` then holds
    /// only a window of it, from a little before `pos` to at least the end
    /// of the logical line at `pos`.
    stream: Option<TextStream>,
    /// Why the stream stopped early, reported by the next line.
    read_failure: Option<Error>,
}

impl Scanner {
    fn new(text: String, file: Arc<str>) -> Scanner {
        Scanner {
            text: normalize_line_breaks(text),
            pos: 0,
            line: 1,
            column: 1,
            file,
            line_delta: 0,
            null_characters: Vec::new(),
            unterminated_comment: None,
            stream: None,
            read_failure: None,
        }
    }

    /// A scanner that reads `reader` a block at a time, so that a large
    /// scene is never held whole; it reads the text exactly as
    /// [`Scanner::new`] reads the whole file decoded (lossy UTF-8, line
    /// breaks made `\n`, a leading byte order mark dropped).
    fn streaming(reader: Box<dyn Read>, file: Arc<str>, block_bytes: usize) -> Scanner {
        let mut scanner = Scanner::new(String::new(), file);
        scanner.stream = Some(TextStream {
            reader,
            carry: Vec::new(),
            at_start: true,
            error: None,
            block_bytes,
        });
        scanner.make_line_whole();
        scanner
    }

    /// Drops the text before `pos` once there is much of it, then reads on
    /// until the window holds the whole logical line at `pos` (through a
    /// line break that no backslash continues) or the file has ended.
    fn make_line_whole(&mut self) {
        let Some(stream) = &self.stream else {
            return;
        };
        if self.pos >= stream.block_bytes {
            self.text.drain(..self.pos);
            self.pos = 0;
        }
        self.read_through_line_end();
    }

    /// [`Scanner::make_line_whole`] without dropping text, so positions
    /// held by the caller stay valid. A read error ends the text; the next
    /// line reports it.
    fn read_through_line_end(&mut self) {
        let mut from = self.pos;
        while let Some(stream) = &mut self.stream {
            if logical_line_end(self.text.as_bytes(), from).is_some() {
                return;
            }
            // Look again from just before the old end: a `\\` there may
            // now be followed by the line break that it continues.
            from = self.text.len().saturating_sub(1).max(self.pos);
            if stream.read_block(&mut self.text) {
                continue;
            }
            let error = stream.error.take();
            self.stream = None;
            if let Some(error) = error {
                let message = crate::files::io_message(&error);
                let what = if self.pos == 0 && self.text.is_empty() {
                    "the file"
                } else {
                    "the rest of the file"
                };
                self.read_failure = Some(Error::scene(
                    &self.location(),
                    format!("cannot read {what}: {message}"),
                ));
            }
        }
    }

    /// Length of a backslash-newline at byte `at`, 0 if none.
    fn splice_at(&self, at: usize) -> usize {
        let bytes = self.text.as_bytes();
        match (bytes.get(at), bytes.get(at + 1), bytes.get(at + 2)) {
            (Some(b'\\'), Some(b'\n'), _) => 2,
            (Some(b'\\'), Some(b'\r'), Some(b'\n')) => 3,
            _ => 0,
        }
    }

    /// The character `ahead` characters on, looking through backslash-newlines.
    fn peek(&self, ahead: usize) -> Option<char> {
        let bytes = self.text.as_bytes();
        let mut at = self.pos;
        let mut remaining = ahead;
        loop {
            // Fast path: an ASCII byte other than `\\` is a whole character
            // and cannot start a backslash-newline.
            if let Some(&byte) = bytes.get(at) {
                if byte.is_ascii() && byte != b'\\' {
                    if remaining == 0 {
                        return Some(byte as char);
                    }
                    remaining -= 1;
                    at += 1;
                    continue;
                }
            }
            let splice = self.splice_at(at);
            if splice > 0 {
                at += splice;
                continue;
            }
            let c = self.text[at..].chars().next()?;
            if remaining == 0 {
                return Some(c);
            }
            remaining -= 1;
            at += c.len_utf8();
        }
    }

    fn skip_splices(&mut self) {
        loop {
            let splice = self.splice_at(self.pos);
            if splice == 0 {
                return;
            }
            self.pos += splice;
            self.line = self.line.saturating_add(1);
            self.column = 1;
        }
    }

    fn bump(&mut self) -> Option<char> {
        let c = match self.text.as_bytes().get(self.pos) {
            // As in `peek`: no splice can start here, and the byte is the character.
            Some(&byte) if byte.is_ascii() && byte != b'\\' => byte as char,
            _ => {
                self.skip_splices();
                self.text[self.pos..].chars().next()?
            }
        };
        self.pos += c.len_utf8();
        if c == '\n' {
            self.line = self.line.saturating_add(1);
            self.column = 1;
            // A comment may go on over the line break.
            self.read_through_line_end();
        } else {
            self.column = self.column.saturating_add(1);
        }
        Some(c)
    }

    fn location(&self) -> SourceLocation {
        let line = (self.line as i64 + self.line_delta).clamp(1, u32::MAX as i64) as u32;
        SourceLocation {
            file: self.file.clone(),
            line,
            column: self.column,
        }
    }

    /// The place just after the last character, where the end of file is reported.
    fn end_location(&mut self) -> SourceLocation {
        self.skip_splices();
        self.location()
    }

    /// The length in bytes of the next physical line (without its line
    /// break) if the lexer may read it exactly as written: no directive, no
    /// comment, no backslash, no literal, nothing but ASCII, and no
    /// identifier that names a macro. Such a line preprocesses to itself
    /// (give or take white space), so it need not be split into tokens,
    /// expanded and spelled again; most lines of a large scene are like that.
    /// `only_predefined`: `macros` holds no macro but [`PREDEFINED_MACROS`].
    fn plain_line_length(
        &mut self,
        macros: &HashMap<Rc<str>, Macro>,
        only_predefined: bool,
    ) -> Option<usize> {
        self.make_line_whole();
        if self.read_failure.is_some() {
            return None; // the slow path reports it
        }
        let rest = &self.text.as_bytes()[self.pos..];
        if rest.is_empty() {
            return None; // the end of the file: the slow path closes it
        }
        if only_predefined {
            return plain_line_without_macros(rest);
        }
        let length = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let line = &rest[..length];
        if line
            .iter()
            .find(|b| !matches!(b, b' ' | b'\t'))
            .is_some_and(|&b| b == b'#')
        {
            return None;
        }
        let mut previous = 0u8;
        let mut word_start = None;
        for (i, &b) in line.iter().enumerate() {
            if !b.is_ascii() || matches!(b, b'\\' | b'"' | b'\'' | 0) {
                return None;
            }
            if previous == b'/' && matches!(b, b'*' | b'/') {
                return None;
            }
            previous = b;
            if !only_predefined {
                let word_byte = b.is_ascii_alphanumeric() || b == b'_';
                match (word_start, word_byte) {
                    (None, true) => word_start = Some(i),
                    (Some(start), false) => {
                        if is_macro_name(&line[start..i], macros) {
                            return None;
                        }
                        word_start = None;
                    }
                    _ => {}
                }
            }
        }
        if let Some(start) = word_start {
            if is_macro_name(&line[start..], macros) {
                return None;
            }
        }
        if only_predefined && may_name_predefined(line) {
            return None;
        }
        Some(length)
    }

    /// Moves past a line of `length` bytes that [`Scanner::plain_line_length`]
    /// accepted, and its line break.
    fn skip_plain_line(&mut self, length: usize) {
        self.pos += length;
        if self.text.as_bytes().get(self.pos) == Some(&b'\n') {
            self.pos += 1;
            self.line = self.line.saturating_add(1);
            self.column = 1;
        } else {
            // The file's last line: the end of input is located after it.
            self.column = self.column.saturating_add(length as u32);
        }
    }

    /// The tokens of the next logical line, `None` at the end of the file.
    fn next_line(&mut self) -> Result<Option<Vec<PpToken>>> {
        self.make_line_whole();
        if let Some(error) = self.read_failure.take() {
            return Err(error);
        }
        if self.peek(0).is_none() {
            self.skip_splices();
            return Ok(None);
        }
        let mut tokens = Vec::new();
        let mut space_before = true;
        let mut null_seen = false;
        while let Some(c) = self.peek(0) {
            match c {
                '\n' => {
                    self.bump();
                    break;
                }
                '\0' => {
                    if !null_seen {
                        self.skip_splices();
                        self.null_characters.push(self.location());
                        null_seen = true;
                    }
                    self.bump();
                    space_before = true;
                }
                ' ' | '\t' | '\r' | '\x0b' | '\x0c' => {
                    self.bump();
                    space_before = true;
                }
                '/' if self.peek(1) == Some('*') => {
                    self.skip_splices();
                    let start = self.location();
                    self.bump();
                    self.bump();
                    loop {
                        match self.bump() {
                            Some('*') if self.peek(0) == Some('/') => {
                                self.bump();
                                break;
                            }
                            Some(_) => {}
                            None => {
                                self.unterminated_comment = Some(start);
                                break;
                            }
                        }
                    }
                    space_before = true;
                }
                '/' if self.peek(1) == Some('/') => {
                    while self.peek(0).is_some_and(|c| c != '\n') {
                        self.bump();
                    }
                    space_before = true;
                }
                _ => {
                    tokens.push(self.scan_token(space_before));
                    space_before = false;
                }
            }
        }
        Ok(Some(tokens))
    }

    fn scan_token(&mut self, space_before: bool) -> PpToken {
        self.skip_splices();
        let location = self.location();
        let first = self
            .peek(0)
            .expect("scan_token is called before a character");
        let second = self.peek(1);
        let mut text = String::new();
        let kind = if first.is_ascii_alphabetic() || first == '_' {
            while let Some(c) = self
                .peek(0)
                .filter(|c| c.is_ascii_alphanumeric() || *c == '_')
            {
                text.push(c);
                self.bump();
            }
            PpKind::Identifier
        } else if first.is_ascii_digit()
            || (first == '.' && second.is_some_and(|c| c.is_ascii_digit()))
        {
            // A pp-number: digits, letters, '_', '.', and a sign after an exponent letter.
            loop {
                match (self.peek(0), self.peek(1)) {
                    (Some(e @ ('e' | 'E' | 'p' | 'P')), Some(sign @ ('+' | '-'))) => {
                        text.push(e);
                        text.push(sign);
                        self.bump();
                        self.bump();
                    }
                    (Some(c), _) if c.is_ascii_alphanumeric() || c == '_' || c == '.' => {
                        text.push(c);
                        self.bump();
                    }
                    _ => break,
                }
            }
            PpKind::Number
        } else if first == '"' || first == '\'' {
            match self.scan_literal(first) {
                Some(literal) => {
                    text = literal;
                    PpKind::Literal
                }
                None => {
                    // An unmatched quote (an apostrophe in prose) is one character, as in cpp.
                    text.push(first);
                    self.bump();
                    PpKind::Punctuator
                }
            }
        } else {
            const PAIRS: [&str; 9] = ["&&", "||", "==", "!=", "<=", ">=", "<<", ">>", "##"];
            let pair: String = [first].into_iter().chain(second).collect();
            if PAIRS.contains(&pair.as_str()) {
                self.bump();
                self.bump();
                text = pair;
            } else {
                self.bump();
                text.push(first);
            }
            PpKind::Punctuator
        };
        PpToken {
            kind,
            text: Rc::from(text),
            location,
            space_before,
            expanded: false,
            hide: None,
        }
    }

    /// A literal closed on the same line, consumed; `None` (nothing consumed) if unclosed.
    fn scan_literal(&mut self, quote: char) -> Option<String> {
        let mut ahead = 1;
        let mut escaped = false;
        loop {
            match self.peek(ahead)? {
                '\n' => return None,
                '\\' if !escaped => escaped = true,
                c if c == quote && !escaped => break,
                _ => escaped = false,
            }
            ahead += 1;
        }
        let mut text = String::new();
        for _ in 0..=ahead {
            text.push(self.bump().expect("peeked"));
        }
        Some(text)
    }
}

/// Bytes a plain line may hold that need no second look: ASCII but the
/// line break, `/` (a comment?), `_`, `u` and `l` (a predefined macro's
/// name?), and what [`Scanner::plain_line_length`] refuses outright.
const PASSES_PLAIN_LINE: [bool; 256] = {
    let mut table = [false; 256];
    let mut b = 0;
    while b < 128 {
        table[b] = !matches!(
            b as u8,
            b'\n' | b'/' | b'_' | b'u' | b'l' | b'\\' | b'"' | b'\'' | 0
        );
        b += 1;
    }
    table
};

/// [`Scanner::plain_line_length`] for a scene that defines no macro of its
/// own, in one pass over the line: its length if it is plain.
fn plain_line_without_macros(rest: &[u8]) -> Option<usize> {
    let mut i = rest
        .iter()
        .position(|&b| b != b' ' && b != b'\t')
        .unwrap_or(rest.len());
    if rest.get(i) == Some(&b'#') {
        return None;
    }
    while let Some(&b) = rest.get(i) {
        if !PASSES_PLAIN_LINE[b as usize] {
            let after = &rest[i..];
            match b {
                b'\n' => return Some(i),
                b'/' if matches!(after.get(1), Some(b'*' | b'/')) => return None,
                b'_' if after.starts_with(b"__") => return None,
                b'u' if after.starts_with(b"unix") => return None,
                b'l' if after.starts_with(b"linux") => return None,
                b'/' | b'_' | b'u' | b'l' => {}
                _ => return None,
            }
        }
        i += 1;
    }
    Some(i)
}

/// The byte index of the first line break at or after `from` that no
/// backslash continues (the end of a logical line), if the text holds one.
fn logical_line_end(bytes: &[u8], from: usize) -> Option<usize> {
    let mut search = from.min(bytes.len());
    loop {
        let i = search + bytes[search..].iter().position(|&b| b == b'\n')?;
        if i > 0 && bytes[i - 1] == b'\\' {
            search = i + 1;
        } else {
            return Some(i);
        }
    }
}

/// A file read in blocks and decoded as [`normalize_line_breaks`] and a
/// lossy UTF-8 decoding of the whole file would decode it.
struct TextStream {
    reader: Box<dyn Read>,
    /// Bytes read but not decoded yet: a character cut by the block's end,
    /// or a `\r` whose `\n` may start the next block.
    carry: Vec<u8>,
    /// Nothing decoded yet (a byte order mark is dropped there).
    at_start: bool,
    /// The error that ended the reading early, if one did.
    error: Option<std::io::Error>,
    /// Bytes read at a time ([`STREAM_BLOCK_BYTES`]; less in tests).
    block_bytes: usize,
}

impl TextStream {
    /// Decodes the next block onto `text`; `false` once the file has ended
    /// (or failed: see `error`) and nothing more was added.
    fn read_block(&mut self, text: &mut String) -> bool {
        let mut bytes = std::mem::take(&mut self.carry);
        let kept = bytes.len();
        let block = self.block_bytes.max(1);
        // Read into spare capacity, never zeroed first: a buffer of a whole
        // block zeroed for each of 100 000 one-line included files was
        // 200 GB of memset (6 CPU-s before the include limit refused them).
        // `read_to_end` retries reads that were interrupted and keeps what
        // it read before an error.
        let finished = match (&mut self.reader)
            .take(block as u64)
            .read_to_end(&mut bytes)
        {
            Ok(_) => bytes.len() - kept < block,
            Err(e) => {
                self.error = Some(e);
                true
            }
        };
        if !finished {
            // Hold back what the next block may complete.
            let mut cut = match std::str::from_utf8(&bytes) {
                Ok(_) => bytes.len(),
                Err(e) if e.error_len().is_none() => e.valid_up_to(),
                Err(_) => utf8_prefix_end(&bytes),
            };
            if cut > 0 && bytes[cut - 1] == b'\r' {
                cut -= 1;
            }
            self.carry = bytes.split_off(cut);
        }
        if self.at_start && (bytes.starts_with(&[0xff, 0xfe]) || bytes.starts_with(&[0xfe, 0xff])) {
            // Read as bytes, every other one a NUL: "expected a statement,
            // found '�'" at 1:1 said nothing of why.
            self.error = Some(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "it is UTF-16 text (it starts with a UTF-16 byte order mark); \
                 scenes are ASCII or UTF-8: save it as UTF-8",
            ));
            self.carry.clear();
            return false;
        }
        if let Some(kind) = self.at_start.then(|| binary_kind(&bytes)).flatten() {
            // A PNG given as the scene read as "expected a statement,
            // found '�'" at 1:1.
            self.error = Some(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("it is {kind}, not a scene (scenes are Rayshade's text)"),
            ));
            self.carry.clear();
            return false;
        }
        if bytes.is_empty() && finished {
            return false;
        }
        // Checked first as it mostly is, valid: the lossy decoder's walk
        // over every character is several times slower.
        let mut decoded = match std::str::from_utf8(&bytes) {
            Ok(valid) => std::borrow::Cow::Borrowed(valid),
            Err(_) => String::from_utf8_lossy(&bytes),
        };
        if self.at_start && !decoded.is_empty() {
            self.at_start = false;
            if let Some(rest) = decoded.strip_prefix('\u{feff}') {
                decoded = rest.to_string().into();
            }
        }
        if decoded.contains('\r') {
            text.push_str(&decoded.replace("\r\n", "\n").replace('\r', "\n"));
        } else {
            text.push_str(&decoded);
        }
        true
    }
}

/// What a file that starts with `bytes` is, where its first bytes say it
/// is no text: an image, an archive, a program, a PLY mesh.
fn binary_kind(bytes: &[u8]) -> Option<&'static str> {
    const SIGNATURES: [(&[u8], &str); 14] = [
        (b"\x89PNG\r\n\x1a\n", "a PNG image"),
        (b"\xff\xd8\xff", "a JPEG image"),
        (b"v/1\x01", "an OpenEXR image"),
        (b"#?RADIANCE", "a Radiance HDR image"),
        (b"#?RGBE", "a Radiance HDR image"),
        (b"\x52\xcc", "a Utah RLE image"),
        (b"GIF8", "a GIF image"),
        (b"II*\0", "a TIFF image"),
        (b"MM\0*", "a TIFF image"),
        (b"\x1f\x8b", "gzip-compressed (uncompress it first)"),
        (b"PK\x03\x04", "a ZIP archive"),
        (b"\x7fELF", "a program (ELF)"),
        (b"%PDF", "a PDF document"),
        (b"ply\n", "a PLY mesh (a scene names it: mesh FILE)"),
    ];
    SIGNATURES
        .iter()
        .find(|(signature, _)| bytes.starts_with(signature))
        .map(|(_, kind)| *kind)
}

/// Where the bytes stop that the next block cannot change the decoding of:
/// before a last character that is incomplete, after an invalid sequence.
fn utf8_prefix_end(bytes: &[u8]) -> usize {
    let mut end = 0;
    for chunk in bytes.utf8_chunks() {
        end += chunk.valid().len();
        let invalid = chunk.invalid();
        if end + invalid.len() == bytes.len()
            && std::str::from_utf8(invalid).is_err_and(|e| e.error_len().is_none())
        {
            return end;
        }
        end += invalid.len();
    }
    end
}

/// A file's text with a leading UTF-8 byte order mark removed and every line
/// break made `\n`: `\r\n` (DOS) and a lone `\r` (old Macintosh) end a line
/// too. Line and column numbers stay those an editor shows.
fn normalize_line_breaks(text: String) -> String {
    let text = match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    };
    if !text.contains('\r') {
        return text;
    }
    text.replace("\r\n", "\n").replace('\r', "\n")
}

/// Tokens of a text that is not a file (a `--define` value).
fn tokenize(text: &str, file: &str) -> Result<Vec<PpToken>> {
    let mut scanner = Scanner::new(text.replace('\n', " "), Arc::from(file));
    Ok(scanner.next_line()?.unwrap_or_default())
}

// ----- macros, files, conditionals -----

#[derive(Debug)]
struct Macro {
    /// `Some` for a function-like macro.
    parameters: Option<Vec<Rc<str>>>,
    /// The last parameter takes the rest of the arguments, commas and all
    /// (`...` as `__VA_ARGS__`, or GNU's `NAME...`).
    variadic: bool,
    body: Vec<PpToken>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Branch {
    /// This branch is being read.
    Taking,
    /// No branch taken yet; a later `#elif`/`#else` may be.
    Waiting,
    /// A branch was taken; the rest are skipped.
    Done,
    /// The whole conditional is inside a skipped region.
    Dead,
}

struct Conditional {
    location: SourceLocation,
    branch: Branch,
    seen_else: bool,
}

struct OpenFile {
    scanner: Scanner,
    /// Where `"..."` includes of this file are looked for.
    folder: PathBuf,
    /// The path, lexically normalised, to recognise an include cycle.
    key: PathBuf,
    conditionals: Vec<Conditional>,
    /// A line read ahead while looking for a macro's arguments.
    pending_line: Option<Vec<PpToken>>,
    /// `X` if the file's first line is `#ifndef X` (an include guard).
    guard: Option<String>,
    seen_first_line: bool,
}

impl OpenFile {
    fn is_active(&self) -> bool {
        self.conditionals
            .last()
            .is_none_or(|c| c.branch == Branch::Taking)
    }

    fn next_line(&mut self) -> Result<Option<Vec<PpToken>>> {
        if let Some(line) = self.pending_line.take() {
            return Ok(Some(line));
        }
        self.scanner.next_line()
    }
}

/// Where each column of a lexer chunk came from.
struct ChunkMap {
    /// (chunk line, chunk column, source place, whether columns inside count on).
    entries: Vec<(u32, u32, SourceLocation, bool)>,
    /// The entry of the token located last: tokens come in order, so the
    /// next one is found by stepping on from it rather than by a search.
    cursor: usize,
}

impl ChunkMap {
    fn new(entries: Vec<(u32, u32, SourceLocation, bool)>) -> ChunkMap {
        ChunkMap { entries, cursor: 0 }
    }

    /// The source place of the chunk's `line` and `column`.
    fn locate_at(&mut self, line: u32, column: u32) -> SourceLocation {
        let at = (line, column);
        let starts = |entry: &(u32, u32, SourceLocation, bool)| (entry.0, entry.1);
        // Amortised constant: the cursor only moves forward over a chunk.
        let index = if self
            .entries
            .get(self.cursor)
            .is_some_and(|e| starts(e) <= at)
        {
            let mut i = self.cursor + 1;
            while self.entries.get(i).is_some_and(|e| starts(e) <= at) {
                i += 1;
            }
            i
        } else {
            self.entries.partition_point(|entry| starts(entry) <= at)
        };
        let Some(i) = index.checked_sub(1) else {
            let file = self.entries.first().map(|e| e.2.file.clone());
            return SourceLocation::new(file.unwrap_or_else(|| Arc::from("")), line, column);
        };
        self.cursor = i;
        let (entry_line, entry_column, location, exact) = &self.entries[i];
        if *exact && *entry_line == line {
            SourceLocation {
                column: location.column.saturating_add(column - entry_column),
                ..location.clone()
            }
        } else {
            location.clone()
        }
    }

    fn locate(&mut self, at: &SourceLocation) -> SourceLocation {
        let index = self
            .entries
            .partition_point(|(line, column, _, _)| (*line, *column) <= (at.line, at.column));
        if index == 0 {
            return at.clone();
        }
        self.locate_at(at.line, at.column)
    }

    fn relocate(&mut self, error: Error) -> Error {
        match error {
            Error::Scene { location, message } => Error::Scene {
                location: self.locate(&location),
                message,
            },
            other => other,
        }
    }
}

struct Chunk {
    lexer: Lexer,
    map: ChunkMap,
}

/// The preprocessor, a [`TokenSource`] of Rayshade tokens.
pub struct Preprocessor {
    files: Vec<OpenFile>,
    macros: HashMap<Rc<str>, Macro>,
    include_dirs: Vec<PathBuf>,
    include_files: IncludeFiles,
    chunk: Option<Chunk>,
    /// An error met while filling a chunk, raised after the chunk's tokens so
    /// that errors come in file order.
    deferred_error: Option<Error>,
    end_of_input: Option<SourceLocation>,
    includes_opened: usize,
    /// No macro has been defined but [`PREDEFINED_MACROS`] (some may be undefined).
    only_predefined_macros: bool,
    /// Directive mistakes that cpp reports and goes on after (see the module doc).
    warnings: Vec<Warning>,
}

impl Preprocessor {
    /// `defines` are `(NAME, VALUE)` pairs as from `-DNAME=VALUE`.
    pub fn new(
        source: String,
        file_name: &str,
        folder: &Path,
        defines: &[(String, String)],
        include_dirs: &[PathBuf],
        include_files: impl Into<IncludeFiles>,
    ) -> Result<Preprocessor> {
        let scanner = Scanner::new(source, Arc::from(file_name));
        Preprocessor::with_scanner(
            scanner,
            file_name,
            folder,
            defines,
            include_dirs,
            include_files,
        )
    }

    /// [`Preprocessor::new`] for a scene read from `source` a block at a
    /// time: the text is never held whole (a million-triangle scene is
    /// some 140 MB of it).
    pub fn streaming(
        source: Box<dyn Read>,
        file_name: &str,
        folder: &Path,
        defines: &[(String, String)],
        include_dirs: &[PathBuf],
        include_files: impl Into<IncludeFiles>,
    ) -> Result<Preprocessor> {
        let scanner = Scanner::streaming(source, Arc::from(file_name), STREAM_BLOCK_BYTES);
        Preprocessor::with_scanner(
            scanner,
            file_name,
            folder,
            defines,
            include_dirs,
            include_files,
        )
    }

    fn with_scanner(
        scanner: Scanner,
        file_name: &str,
        folder: &Path,
        defines: &[(String, String)],
        include_dirs: &[PathBuf],
        include_files: impl Into<IncludeFiles>,
    ) -> Result<Preprocessor> {
        let mut macros = HashMap::new();
        for (name, value) in PREDEFINED_MACROS {
            macros.insert(
                Rc::from(*name),
                Macro {
                    parameters: None,
                    variadic: false,
                    body: tokenize(value, "<built-in>")?,
                },
            );
        }
        for (name, value) in defines {
            let valid = name
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
            if !valid || name == "defined" {
                return Err(Error::Usage(format!(
                    "'{name}' cannot be defined: a macro name is a C identifier"
                )));
            }
            let body = tokenize(value, "<command line>")?;
            macros.insert(
                Rc::from(name.as_str()),
                Macro {
                    parameters: None,
                    variadic: false,
                    body,
                },
            );
        }
        let main = OpenFile {
            scanner,
            folder: folder.to_path_buf(),
            key: normalize(&folder.join(file_name_only(file_name))),
            conditionals: Vec::new(),
            pending_line: None,
            guard: None,
            seen_first_line: false,
        };
        Ok(Preprocessor {
            files: vec![main],
            macros,
            include_dirs: include_dirs.to_vec(),
            include_files: include_files.into(),
            chunk: None,
            deferred_error: None,
            end_of_input: None,
            includes_opened: 0,
            only_predefined_macros: defines.is_empty(),
            warnings: Vec::new(),
        })
    }

    /// The next line of expanded text tokens; `None` once every file is read.
    fn next_text_line(&mut self) -> Result<Option<Vec<PpToken>>> {
        loop {
            let Some(file) = self.files.last_mut() else {
                return Ok(None);
            };
            let Some(line) = file.next_line()? else {
                self.close_file()?;
                continue;
            };
            for location in file.scanner.null_characters.drain(..) {
                self.warnings.push(Warning {
                    location,
                    message: "null character(s) ignored".to_string(),
                });
            }
            if let Some(location) = file.scanner.unterminated_comment.take() {
                self.warnings.push(Warning {
                    location,
                    message: "unterminated comment; it runs to the end of the file, as in cpp"
                        .to_string(),
                });
            }
            let first_line = !file.seen_first_line && !line.is_empty();
            if first_line {
                file.seen_first_line = true;
            }
            if line.first().is_some_and(|t| t.is_punct("#")) {
                if first_line && line.get(1).is_some_and(|t| &*t.text == "ifndef") {
                    file.guard = line
                        .get(2)
                        .and_then(PpToken::identifier)
                        .map(str::to_string);
                }
                self.directive(line)?;
                continue;
            }
            if line.is_empty() || !file.is_active() {
                continue;
            }
            let mut input = VecDeque::from(line);
            let mut budget = MAX_EXPANSION_TOKENS;
            let expanded = self.expand(&mut input, true, &mut budget, 0)?;
            if !expanded.is_empty() {
                return Ok(Some(expanded));
            }
        }
    }

    fn close_file(&mut self) -> Result<()> {
        let mut file = self.files.pop().expect("a file is open");
        if let Some(open) = file.conditionals.first() {
            // cpp closes it at the end of the file.
            self.warnings.push(Warning {
                location: open.location.clone(),
                message: "unterminated conditional: this #if has no #endif in its file; \
                          it ends with the file, as in cpp"
                    .to_string(),
            });
        }
        if self.files.is_empty() {
            self.end_of_input = Some(file.scanner.end_location());
        }
        Ok(())
    }

    /// Fills the next chunk of text for the lexer.
    fn fill_chunk(&mut self) -> Result<Option<Chunk>> {
        let mut text = String::new();
        let mut entries = Vec::new();
        let mut line_number = 0u32;
        while text.len() < CHUNK_BYTES {
            if let Some(file) = self.files.last_mut() {
                if file.pending_line.is_none() && file.is_active() {
                    if let Some(length) = file
                        .scanner
                        .plain_line_length(&self.macros, self.only_predefined_macros)
                    {
                        let scanner = &mut file.scanner;
                        let line = &scanner.text[scanner.pos..scanner.pos + length];
                        if line.bytes().any(|b| !b.is_ascii_whitespace()) {
                            file.seen_first_line = true;
                            line_number += 1;
                            if line_number > 1 {
                                text.push('\n');
                            }
                            // Columns of the chunk are the file's columns.
                            entries.push((line_number, 1, scanner.location(), true));
                            text.push_str(line);
                        }
                        scanner.skip_plain_line(length);
                        continue;
                    }
                }
            }
            let line = match self.next_text_line() {
                Ok(Some(line)) => line,
                Ok(None) => break,
                Err(e) if text.is_empty() => return Err(e),
                Err(e) => {
                    self.deferred_error = Some(e);
                    break;
                }
            };
            line_number += 1;
            if line_number > 1 {
                text.push('\n');
            }
            let mut column = 1u32;
            let mut previous: Option<&PpToken> = None;
            for token in &line {
                if let Some(previous) = previous {
                    if token.space_before
                        || ((previous.expanded || token.expanded) && would_glue(previous, token))
                    {
                        text.push(' ');
                        column = column.saturating_add(1);
                    }
                }
                entries.push((line_number, column, token.location.clone(), !token.expanded));
                text.push_str(&token.text);
                column = column.saturating_add(token.text.chars().count() as u32);
                previous = Some(token);
            }
        }
        if line_number == 0 {
            return Ok(None);
        }
        let file = entries
            .first()
            .map(|(_, _, location, _)| location.file.clone())
            .unwrap_or_else(|| Arc::from(""));
        Ok(Some(Chunk {
            lexer: Lexer::new(text, file),
            map: ChunkMap::new(entries),
        }))
    }

    // ----- directives -----

    /// Obeys a directive line; a mistake cpp reports and goes on after becomes
    /// a warning, and the line is dropped.
    fn directive(&mut self, line: Vec<PpToken>) -> Result<()> {
        // cpp stops at an include it cannot read; so does stochray.
        let include = line.get(1).is_some_and(|t| &*t.text == "include");
        match self.obey_directive(line) {
            Err(Error::Scene { location, message }) if !include => {
                self.warnings.push(Warning {
                    location,
                    message: format!("{message}; the line is ignored, as cpp ignores it"),
                });
                Ok(())
            }
            other => other,
        }
    }

    fn obey_directive(&mut self, line: Vec<PpToken>) -> Result<()> {
        let hash = &line[0];
        let active = self.current().is_active();
        let Some(name_token) = line.get(1) else {
            return Ok(()); // the null directive
        };
        let arguments = &line[2..];
        let name = match name_token.kind {
            PpKind::Identifier => &*name_token.text,
            // cpp's own output marks lines as `# 12 "file"`.
            PpKind::Number if active => return self.line_directive(&line[1..], hash),
            _ if !active => return Ok(()),
            _ => {
                return Err(Error::scene(
                    &name_token.location,
                    format!("invalid preprocessor directive '#{}'", name_token.text),
                ))
            }
        };
        match name {
            "if" | "ifdef" | "ifndef" => {
                let branch = if !active {
                    Branch::Dead
                } else if self.condition_or_false(name, arguments, name_token) {
                    Branch::Taking
                } else {
                    Branch::Waiting
                };
                self.current().conditionals.push(Conditional {
                    location: hash.location.clone(),
                    branch,
                    seen_else: false,
                });
                Ok(())
            }
            "elif" | "else" => {
                let Some(open) = self.current().conditionals.last() else {
                    return Err(Error::scene(&hash.location, format!("#{name} without #if")));
                };
                // After an #else, cpp reports a second #else or an #elif but
                // still ends the group taken so far.
                let after_else = open.seen_else.then(|| {
                    Error::scene(
                        &hash.location,
                        format!(
                            "#{name} after the #else of the #if at line {}",
                            open.location.line
                        ),
                    )
                });
                let current_branch = open.branch;
                let branch = match current_branch {
                    Branch::Taking => Branch::Done,
                    Branch::Waiting if name == "else" => Branch::Taking,
                    Branch::Waiting => {
                        if self.condition_or_false("if", arguments, name_token) {
                            Branch::Taking
                        } else {
                            Branch::Waiting
                        }
                    }
                    other => other,
                };
                let open = self
                    .current()
                    .conditionals
                    .last_mut()
                    .expect("checked above");
                open.branch = branch;
                open.seen_else |= name == "else";
                after_else.map_or(Ok(()), Err)
            }
            "endif" => match self.current().conditionals.pop() {
                Some(_) => Ok(()),
                None => Err(Error::scene(&hash.location, "#endif without #if")),
            },
            _ if !active => Ok(()),
            "include" => self.include(arguments, hash),
            "define" => self.define(arguments, name_token),
            "undef" => {
                let name = macro_name(arguments, name_token, "#undef")?;
                self.macros.remove(name.as_str());
                Ok(())
            }
            "line" => self.line_directive(arguments, name_token),
            "error" => Err(Error::scene(
                &hash.location,
                format!("#error {}", spell(arguments)),
            )),
            // GNU cpp warns and goes on; there is no warning channel here yet.
            "pragma" | "ident" | "sccs" | "warning" => Ok(()),
            other => Err(Error::scene(
                &name_token.location,
                format!("unknown preprocessor directive '#{other}'"),
            )),
        }
    }

    fn current(&mut self) -> &mut OpenFile {
        self.files.last_mut().expect("a file is open")
    }

    /// Whether an `#if`, `#ifdef` or `#ifndef` holds; one cpp cannot read
    /// counts as false, with a warning, as cpp reports it and goes on.
    fn condition_or_false(&mut self, kind: &str, arguments: &[PpToken], at: &PpToken) -> bool {
        self.condition_holds(kind, arguments, at)
            .unwrap_or_else(|error| {
                let (location, message) = match error {
                    Error::Scene { location, message } => (location, message),
                    other => (at.location.clone(), other.to_string()),
                };
                self.warnings.push(Warning {
                    location,
                    message: format!("{message}; the condition counts as false, as in cpp"),
                });
                false
            })
    }

    /// Whether `name` is a macro, `__LINE__` included.
    fn is_defined(&self, name: &str) -> bool {
        self.macros.contains_key(name) || name == LINE_MACRO
    }

    fn condition_holds(&mut self, kind: &str, arguments: &[PpToken], at: &PpToken) -> Result<bool> {
        if kind != "if" {
            let name = macro_name(arguments, at, &format!("#{kind}"))?;
            return Ok(self.is_defined(&name) == (kind == "ifdef"));
        }
        // `defined X` and `defined(X)` are read before macro expansion.
        let mut input = VecDeque::new();
        let mut i = 0;
        while i < arguments.len() {
            let token = &arguments[i];
            if token.identifier() != Some("defined") {
                input.push_back(token.clone());
                i += 1;
                continue;
            }
            let parenthesised = arguments.get(i + 1).is_some_and(|t| t.is_punct("("));
            let name_at = if parenthesised { i + 2 } else { i + 1 };
            let name = arguments.get(name_at).and_then(PpToken::identifier);
            let closed =
                !parenthesised || arguments.get(name_at + 1).is_some_and(|t| t.is_punct(")"));
            let (Some(name), true) = (name, closed) else {
                return Err(Error::scene(
                    &token.location,
                    "'defined' needs a macro name: defined(NAME) or defined NAME",
                ));
            };
            let value = if self.is_defined(name) { "1" } else { "0" };
            input.push_back(PpToken {
                kind: PpKind::Number,
                text: Rc::from(value),
                ..token.clone()
            });
            i = name_at + if parenthesised { 2 } else { 1 };
        }
        let mut budget = MAX_EXPANSION_TOKENS;
        let tokens = self.expand(&mut input, false, &mut budget, 0)?;
        let (value, warnings) = evaluate_condition(&tokens, &at.location)?;
        self.warnings.extend(warnings);
        Ok(value != 0)
    }

    fn define(&mut self, arguments: &[PpToken], at: &PpToken) -> Result<()> {
        let name = macro_name(&arguments[..arguments.len().min(1)], at, "#define")?;
        let function_like = arguments
            .get(1)
            .is_some_and(|t| t.is_punct("(") && !t.space_before);
        let is_ellipsis =
            |at: usize| (at..at + 3).all(|k| arguments.get(k).is_some_and(|t| t.is_punct(".")));
        let mut variadic = false;
        let (parameters, body_start) = if function_like {
            let mut parameters: Vec<Rc<str>> = Vec::new();
            let mut i = 2;
            loop {
                let token = arguments.get(i);
                match token {
                    Some(t) if t.is_punct(")") && parameters.is_empty() => break,
                    Some(t) if t.kind == PpKind::Identifier => {
                        if parameters.contains(&t.text) {
                            return Err(Error::scene(
                                &t.location,
                                format!("macro parameter '{}' appears twice", t.text),
                            ));
                        }
                        parameters.push(t.text.clone());
                        if is_ellipsis(i + 1) {
                            variadic = true;
                            i += 3;
                        }
                    }
                    Some(_) if is_ellipsis(i) => {
                        parameters.push(Rc::from("__VA_ARGS__"));
                        variadic = true;
                        i += 2;
                    }
                    _ => {
                        let location = token.map_or(&at.location, |t| &t.location);
                        return Err(Error::scene(
                            location,
                            format!("expected a parameter name in the definition of '{name}'"),
                        ));
                    }
                }
                match arguments.get(i + 1) {
                    Some(t) if t.is_punct(",") && variadic => {
                        return Err(Error::scene(
                            &t.location,
                            format!("the variadic parameter of '{name}' must come last"),
                        ))
                    }
                    Some(t) if t.is_punct(",") => i += 2,
                    Some(t) if t.is_punct(")") => {
                        i += 1;
                        break;
                    }
                    other => {
                        let location = other.map_or(&at.location, |t| &t.location);
                        return Err(Error::scene(
                            location,
                            format!("expected ',' or ')' in the parameters of '{name}'"),
                        ));
                    }
                }
            }
            (Some(parameters), i + 1)
        } else {
            (None, 1)
        };
        let body = arguments[body_start.min(arguments.len())..].to_vec();
        // A redefinition replaces the macro, as cpp does after its warning.
        self.only_predefined_macros = false;
        self.macros.insert(
            Rc::from(name.as_str()),
            Macro {
                parameters,
                variadic,
                body,
            },
        );
        Ok(())
    }

    fn line_directive(&mut self, arguments: &[PpToken], at: &PpToken) -> Result<()> {
        let mut input: VecDeque<PpToken> = arguments.iter().cloned().collect();
        let mut budget = MAX_EXPANSION_TOKENS;
        let tokens = self.expand(&mut input, false, &mut budget, 0)?;
        let number = tokens
            .first()
            .filter(|t| t.kind == PpKind::Number)
            .and_then(|t| t.text.parse::<u32>().ok());
        let Some(number) = number else {
            return Err(Error::scene(
                &at.location,
                "#line needs a line number (and optionally \"FILE\")",
            ));
        };
        let file_name = match tokens.get(1) {
            Some(t) if t.kind == PpKind::Literal && t.text.starts_with('"') => {
                Some(t.text[1..t.text.len() - 1].to_string())
            }
            None => None,
            Some(t) => {
                return Err(Error::scene(
                    &t.location,
                    "#line takes a number and optionally a \"FILE\" name",
                ))
            }
        };
        let scanner = &mut self.current().scanner;
        // `number` names the line that follows the directive.
        scanner.line_delta = number as i64 - scanner.line as i64;
        // An empty name (`#line 5 ""`) keeps the file's own: a message must
        // name a file.
        if let Some(name) = file_name.filter(|name| !name.is_empty()) {
            scanner.file = Arc::from(name);
        }
        Ok(())
    }

    fn include(&mut self, arguments: &[PpToken], hash: &PpToken) -> Result<()> {
        let name = match header_name(arguments) {
            Some(name) => Some(name),
            None => {
                // `#include NAME` with NAME a macro for "file" or <file>.
                let mut input: VecDeque<PpToken> = arguments.iter().cloned().collect();
                let mut budget = MAX_EXPANSION_TOKENS;
                let tokens = self.expand(&mut input, false, &mut budget, 0)?;
                header_name(&tokens)
            }
        };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return Err(Error::scene(
                &hash.location,
                "#include expects \"FILE\" or <FILE>",
            ));
        };
        if self.files.len() >= MAX_INCLUDE_DEPTH {
            return Err(Error::scene(
                &hash.location,
                format!("#include nested more than {MAX_INCLUDE_DEPTH} deep (at '{name}')"),
            ));
        }
        self.includes_opened += 1;
        if self.includes_opened > MAX_INCLUDES {
            return Err(Error::scene(
                &hash.location,
                format!("more than {MAX_INCLUDES} files included; is an include tree runaway?"),
            ));
        }
        let folder = self.current().folder.clone();
        let candidates: Vec<PathBuf> = std::iter::once(&folder)
            .chain(&self.include_dirs)
            .map(|dir| dir.join(&name))
            .collect();
        let mut first_error = None;
        let mut found = None;
        for candidate in &candidates {
            match self.include_files.open(candidate) {
                Ok(scanner) => {
                    found = Some((candidate.clone(), scanner));
                    break;
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        let Some((path, scanner)) = found else {
            let looked_in: Vec<String> = candidates
                .iter()
                .map(|c| c.parent().unwrap_or(Path::new("")).display().to_string())
                .map(|d| if d.is_empty() { ".".to_string() } else { d })
                .collect();
            let reason = match first_error {
                Some(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    format!(": {}", crate::files::io_message(&e))
                }
                _ => String::new(),
            };
            return Err(Error::scene(
                &hash.location,
                format!(
                    "cannot open include file '{name}' (looked in {}){reason}",
                    looked_in.join(", ")
                ),
            ));
        };
        let key = normalize(&path);
        if let Some(first) = self.files.iter().position(|f| f.key == key) {
            // A guarded header may include itself harmlessly; anything else would never end.
            let guarded = self.files[first]
                .guard
                .as_ref()
                .is_some_and(|g| self.macros.contains_key(g.as_str()));
            if !guarded {
                let chain: Vec<String> = self.files[first..]
                    .iter()
                    .map(|f| f.scanner.file.to_string())
                    .chain(std::iter::once(path.display().to_string()))
                    .collect();
                return Err(Error::scene(
                    &hash.location,
                    format!("#include cycle: {}", chain.join(" -> ")),
                ));
            }
        }
        self.files.push(OpenFile {
            scanner,
            folder: path.parent().unwrap_or(Path::new("")).to_path_buf(),
            key,
            conditionals: Vec::new(),
            pending_line: None,
            guard: None,
            seen_first_line: false,
        });
        Ok(())
    }

    // ----- macro expansion -----

    /// Expands every macro in `input`. With `fetch`, a function-like macro's
    /// arguments may continue on the current file's next lines.
    fn expand(
        &mut self,
        input: &mut VecDeque<PpToken>,
        fetch: bool,
        budget: &mut usize,
        depth: u32,
    ) -> Result<Vec<PpToken>> {
        let mut output = Vec::new();
        while let Some(token) = input.pop_front() {
            let expansion = match token.identifier() {
                Some(name) if !token.is_hidden_from(name) => {
                    self.expand_macro(&token, input, fetch, budget, depth)?
                }
                _ => None,
            };
            match expansion {
                Some(tokens) => {
                    for t in tokens.into_iter().rev() {
                        input.push_front(t);
                    }
                }
                None => output.push(token),
            }
        }
        Ok(output)
    }

    /// The replacement of the macro `name` names, `None` if it is no macro
    /// (or a function-like macro without arguments).
    fn expand_macro(
        &mut self,
        name: &PpToken,
        input: &mut VecDeque<PpToken>,
        fetch: bool,
        budget: &mut usize,
        depth: u32,
    ) -> Result<Option<Vec<PpToken>>> {
        let Some(definition) = self.macros.get(&name.text) else {
            if &*name.text == LINE_MACRO {
                return Ok(Some(vec![PpToken {
                    kind: PpKind::Number,
                    text: Rc::from(name.location.line.to_string()),
                    expanded: true,
                    ..name.clone()
                }]));
            }
            return Ok(None);
        };
        if name
            .hide
            .as_ref()
            .is_some_and(|h| h.len() >= MAX_EXPANSION_DEPTH)
        {
            return Err(Error::scene(
                &name.location,
                format!(
                    "macros expanded more than {MAX_EXPANSION_DEPTH} deep inside each other (at '{}')",
                    name.text
                ),
            ));
        }
        let Some(parameters) = &definition.parameters else {
            let hide = hide_union(&name.hide, &Some(Rc::new(vec![name.text.clone()])));
            let body = definition.body.clone();
            return Ok(Some(substitute(name, &body, None, hide, budget)?));
        };
        let parameters = parameters.clone();
        let variadic = definition.variadic;
        let body = definition.body.clone();
        if fetch {
            self.fetch_while_empty(input)?;
        }
        if !input.front().is_some_and(|t| t.is_punct("(")) {
            return Ok(None);
        }
        if depth >= MAX_NESTING {
            return Err(Error::scene(
                &name.location,
                "macro calls nested too deeply in arguments",
            ));
        }
        input.pop_front();
        let (arguments, close) = self.collect_arguments(name, input, fetch)?;
        let mut arguments =
            if parameters.is_empty() && arguments.len() == 1 && arguments[0].is_empty() {
                Vec::new()
            } else {
                arguments
            };
        let mut variadic_omitted = None;
        if variadic {
            // The variadic parameter takes the rest, commas and all; it may
            // be left out altogether (`F(x)` for `F(x, ...)`), as GNU cpp allows.
            let fixed = parameters.len() - 1;
            // GNU cpp 12 counts `G()` for `G(...)` as leaving it out too (but
            // not `F(1,)`, whose variadic argument is there and empty).
            variadic_omitted = Some(
                arguments.len() == fixed
                    || (fixed == 0 && arguments.len() == 1 && arguments[0].is_empty()),
            );
            if arguments.len() == fixed {
                arguments.push(Vec::new());
            }
            if arguments.len() > parameters.len() {
                let comma = PpToken {
                    kind: PpKind::Punctuator,
                    text: Rc::from(","),
                    space_before: false,
                    ..close.clone()
                };
                let rest = arguments.split_off(fixed);
                let mut joined = Vec::new();
                for (k, argument) in rest.into_iter().enumerate() {
                    if k > 0 {
                        joined.push(comma.clone());
                    }
                    joined.extend(argument);
                }
                arguments.push(joined);
            }
        }
        if arguments.len() != parameters.len() {
            let plural = if parameters.len() == 1 { "" } else { "s" };
            return Err(Error::scene(
                &name.location,
                format!(
                    "macro '{}' takes {} argument{plural}, not {}",
                    name.text,
                    parameters.len(),
                    arguments.len()
                ),
            ));
        }
        let mut expanded_arguments = Vec::with_capacity(arguments.len());
        for argument in &arguments {
            let mut argument_input = VecDeque::from(argument.clone());
            expanded_arguments.push(self.expand(&mut argument_input, false, budget, depth + 1)?);
        }
        let hide = hide_union(
            &hide_intersection(&name.hide, &close.hide),
            &Some(Rc::new(vec![name.text.clone()])),
        );
        let call = Call {
            parameters: &parameters,
            raw: &arguments,
            expanded: &expanded_arguments,
            variadic_omitted,
        };
        Ok(Some(substitute(name, &body, Some(&call), hide, budget)?))
    }

    /// Reads the current file's next lines into `input` while it is empty,
    /// stopping before a directive or at the end of the file.
    fn fetch_while_empty(&mut self, input: &mut VecDeque<PpToken>) -> Result<()> {
        while input.is_empty() {
            let file = self.current();
            match file.next_line()? {
                None => return Ok(()),
                Some(line) if line.first().is_some_and(|t| t.is_punct("#")) => {
                    file.pending_line = Some(line);
                    return Ok(());
                }
                Some(line) => input.extend(line),
            }
        }
        Ok(())
    }

    /// The arguments of a call, the `(` consumed, and the closing `)`.
    fn collect_arguments(
        &mut self,
        name: &PpToken,
        input: &mut VecDeque<PpToken>,
        fetch: bool,
    ) -> Result<(Vec<Vec<PpToken>>, PpToken)> {
        let mut arguments = vec![Vec::new()];
        let mut depth = 0usize;
        // Calls of function-like macros written inside the arguments, as
        // they nest: `F(F(F(x)))` is refused here, at the innermost call too
        // deep, before any argument is copied for expansion (each level of
        // which would hold the rest of the text again).
        let mut open_calls: Vec<bool> = Vec::new();
        let mut nested_calls = 0u32;
        // The name of a function-like macro just read: a `(` next opens its call.
        let mut previous_call: Option<SourceLocation> = None;
        loop {
            if fetch {
                self.fetch_while_empty(input)?;
            }
            let Some(token) = input.pop_front() else {
                return Err(Error::scene(
                    &name.location,
                    format!("unterminated argument list of macro '{}'", name.text),
                ));
            };
            let is_call = token.identifier().is_some_and(|name| {
                self.macros
                    .get(name)
                    .is_some_and(|m| m.parameters.is_some())
            });
            let call = previous_call.take();
            if token.is_punct("(") {
                depth += 1;
                open_calls.push(call.is_some());
                if let Some(call) = call {
                    nested_calls += 1;
                    if nested_calls >= MAX_NESTING {
                        return Err(Error::scene(
                            &call,
                            format!(
                                "macro calls nested more than {MAX_NESTING} deep in the arguments of '{}'",
                                name.text
                            ),
                        ));
                    }
                }
            } else if token.is_punct(")") {
                if depth == 0 {
                    return Ok((arguments, token));
                }
                depth -= 1;
                if open_calls.pop() == Some(true) {
                    nested_calls -= 1;
                }
            } else if token.is_punct(",") && depth == 0 {
                arguments.push(Vec::new());
                continue;
            }
            if is_call {
                previous_call = Some(token.location.clone());
            }
            arguments.last_mut().expect("never empty").push(token);
        }
    }
}

/// The arguments of a function-like macro's call: as written (for `#` and
/// `##`) and macro-expanded (everywhere else).
struct Call<'a> {
    parameters: &'a [Rc<str>],
    raw: &'a [Vec<PpToken>],
    expanded: &'a [Vec<PpToken>],
    /// For a variadic macro: whether the call left the variadic argument out.
    variadic_omitted: Option<bool>,
}

impl Call<'_> {
    fn parameter(&self, token: &PpToken) -> Option<usize> {
        let id = token.identifier()?;
        self.parameters.iter().position(|p| &**p == id)
    }
}

/// cpp's `#`: the argument as written, as a string literal (white space
/// between tokens becomes one space; quotes and backslashes inside literals
/// are escaped).
fn stringize(argument: &[PpToken], at: &PpToken) -> PpToken {
    let mut text = String::from("\"");
    for (i, token) in argument.iter().enumerate() {
        if i > 0 && token.space_before {
            text.push(' ');
        }
        if token.kind == PpKind::Literal {
            for c in token.text.chars() {
                if c == '"' || c == '\\' {
                    text.push('\\');
                }
                text.push(c);
            }
        } else {
            text.push_str(&token.text);
        }
    }
    text.push('"');
    PpToken {
        kind: PpKind::Literal,
        text: Rc::from(text),
        ..at.clone()
    }
}

/// cpp's `##`: `left` and `right` glued into one token, or an error if the
/// text is not one token.
fn paste(left: &PpToken, right: &PpToken, name: &PpToken) -> Result<PpToken> {
    let text = format!("{}{}", left.text, right.text);
    let mut tokens = tokenize(&text, "")?;
    match (tokens.pop(), tokens.is_empty()) {
        (Some(token), true) => Ok(PpToken {
            kind: token.kind,
            text: token.text,
            ..left.clone()
        }),
        _ => Err(Error::scene(
            &name.location,
            format!(
                "pasting '{}' and '{}' in macro '{}' does not give one token",
                left.text, right.text, name.text
            ),
        )),
    }
}

/// A macro's body with the call's arguments in place of its parameters
/// (`#` stringizes one, `##` pastes its neighbours), located at the use
/// site `name`.
fn substitute(
    name: &PpToken,
    body: &[PpToken],
    call: Option<&Call>,
    hide: HideSet,
    budget: &mut usize,
) -> Result<Vec<PpToken>> {
    let is_paste = |i: usize| body.get(i).is_some_and(|t| t.is_punct("##"));
    if is_paste(0) || (!body.is_empty() && is_paste(body.len() - 1)) {
        return Err(Error::scene(
            &name.location,
            format!("'##' cannot start or end the body of macro '{}'", name.text),
        ));
    }
    let mut result: Vec<PpToken> = Vec::with_capacity(body.len());
    // After a `##`: the next piece's first token is glued to the last one
    // pushed, unless the piece before the `##` was empty (a placemarker).
    let mut paste_next = false;
    let mut last_piece_empty = false;
    let mut i = 0;
    while i < body.len() {
        let token = &body[i];
        if is_paste(i) {
            paste_next = true;
            i += 1;
            continue;
        }
        // GNU's `, ## __VA_ARGS__`: without a variadic argument the comma
        // goes; with one the `##` does nothing and the argument is expanded.
        if let Some((omitted, variadic)) = call.and_then(|c| Some((c.variadic_omitted?, c))) {
            let is_variadic =
                |t: &PpToken| variadic.parameter(t) == Some(variadic.parameters.len() - 1);
            if token.is_punct(",") && is_paste(i + 1) && body.get(i + 2).is_some_and(is_variadic) {
                if !omitted {
                    let start = result.len();
                    result.push(token.clone());
                    result.extend(variadic.expanded[variadic.parameters.len() - 1].clone());
                    if let Some(first) = result.get_mut(start + 1) {
                        first.space_before = body[i + 2].space_before;
                    }
                }
                paste_next = false;
                last_piece_empty = false;
                i += 3;
                continue;
            }
        }
        let beside_paste = (i > 0 && is_paste(i - 1)) || is_paste(i + 1);
        let piece: Vec<PpToken> = match call {
            Some(call) if token.is_punct("#") => {
                let Some(index) = body.get(i + 1).and_then(|t| call.parameter(t)) else {
                    return Err(Error::scene(
                        &name.location,
                        format!(
                            "'#' in macro '{}' must be followed by a parameter",
                            name.text
                        ),
                    ));
                };
                i += 1;
                vec![stringize(&call.raw[index], token)]
            }
            Some(call) => match call.parameter(token) {
                Some(index) if beside_paste => call.raw[index].clone(),
                Some(index) => call.expanded[index].clone(),
                None => vec![token.clone()],
            },
            None => vec![token.clone()],
        };
        i += 1;
        let start = result.len();
        let piece_empty = piece.is_empty();
        let pasting = std::mem::take(&mut paste_next) && !last_piece_empty;
        let mut rest = piece.into_iter();
        if pasting {
            if let Some(right) = rest.next() {
                match result.pop() {
                    Some(left) => result.push(paste(&left, &right, name)?),
                    None => result.push(right),
                }
            }
        }
        result.extend(rest);
        // An empty argument is a placemarker: `x ## EMPTY` leaves `x` to paste on.
        last_piece_empty = piece_empty && !pasting;
        if let Some(first) = result.get_mut(start) {
            first.space_before = token.space_before;
        }
    }
    if result.len() > *budget {
        return Err(Error::scene(
            &name.location,
            format!(
                "the expansion of macro '{}' is longer than {MAX_EXPANSION_TOKENS} tokens",
                name.text
            ),
        ));
    }
    *budget -= result.len();
    for token in &mut result {
        token.location = name.location.clone();
        token.expanded = true;
        token.hide = hide_union(&token.hide, &hide);
    }
    if let Some(first) = result.first_mut() {
        first.space_before = name.space_before;
    }
    Ok(result)
}

impl TokenSource for Preprocessor {
    fn take_warnings(&mut self) -> Vec<Warning> {
        std::mem::take(&mut self.warnings)
    }

    /// Within the chunk the lexer is reading; its end, and everything the
    /// chunk map would have to say, is for [`TokenSource::next_token`].
    fn plain_number(&mut self, signed: bool) -> Option<f64> {
        self.chunk.as_mut()?.lexer.plain_number(signed)
    }

    /// Within the chunk, whose map gives each statement's place.
    fn plain_triangles(
        &mut self,
        run: &mut PlainTriangles,
        from: &SourceLocation,
    ) -> Option<SourceLocation> {
        let Chunk { lexer, map } = self.chunk.as_mut()?;
        lexer.plain_triangles(run, from, |line, column| map.locate_at(line, column))
    }

    fn next_token(&mut self) -> Result<Token> {
        loop {
            if let Some(chunk) = &mut self.chunk {
                let (kind, line, column) =
                    chunk.lexer.next_kind().map_err(|e| chunk.map.relocate(e))?;
                if kind != TokenKind::Eof {
                    return Ok(Token {
                        location: chunk.map.locate_at(line, column),
                        kind,
                    });
                }
                self.chunk = None;
            }
            if let Some(error) = self.deferred_error.take() {
                return Err(error);
            }
            match self.fill_chunk()? {
                Some(chunk) => self.chunk = Some(chunk),
                None => {
                    let location = self
                        .end_of_input
                        .clone()
                        .unwrap_or_else(|| SourceLocation::new("", 1, 1));
                    return Ok(Token {
                        kind: TokenKind::Eof,
                        location,
                    });
                }
            }
        }
    }
}

// ----- helpers -----

/// True if cpp would separate `left` and `right` so they do not read as one token.
fn would_glue(left: &PpToken, right: &PpToken) -> bool {
    let (Some(a), Some(b)) = (left.text.chars().last(), right.text.chars().next()) else {
        return false;
    };
    let wordy = |c: char| c.is_ascii_alphanumeric() || c == '_';
    (wordy(a) && wordy(b))
        || (left.kind == PpKind::Number && matches!(b, '.' | '+' | '-'))
        || (a == '.' && (b.is_ascii_digit() || b == '.'))
        || matches!(
            (a, b),
            ('-', '-')
                | ('+', '+')
                | ('/', '/')
                | ('/', '*')
                | ('*', '/')
                | ('&', '&')
                | ('|', '|')
        )
        || (matches!(a, '<' | '>' | '=' | '!') && b == '=')
}

fn macro_name(arguments: &[PpToken], at: &PpToken, directive: &str) -> Result<String> {
    match arguments.first() {
        Some(t) if t.kind == PpKind::Identifier && &*t.text != "defined" => Ok(t.text.to_string()),
        Some(t) => Err(Error::scene(
            &t.location,
            format!("{directive} needs a macro name, found '{}'", t.text),
        )),
        None => Err(Error::scene(
            &at.location,
            format!("{directive} needs a macro name"),
        )),
    }
}

/// The file of `"name"` or `<name>`, if the tokens are one.
fn header_name(tokens: &[PpToken]) -> Option<String> {
    let first = tokens.first()?;
    if first.kind == PpKind::Literal && first.text.starts_with('"') {
        return Some(first.text[1..first.text.len() - 1].to_string());
    }
    if !first.is_punct("<") {
        return None;
    }
    let close = tokens.iter().position(|t| t.is_punct(">"))?;
    let mut name = String::new();
    for (i, token) in tokens[1..close].iter().enumerate() {
        if i > 0 && token.space_before {
            name.push(' ');
        }
        name.push_str(&token.text);
    }
    Some(name)
}

/// Tokens as text, for `#error`.
fn spell(tokens: &[PpToken]) -> String {
    let mut text = String::new();
    for (i, token) in tokens.iter().enumerate() {
        if i > 0 && token.space_before {
            text.push(' ');
        }
        text.push_str(&token.text);
    }
    text
}

/// The last component of a name, for the main file's key.
fn file_name_only(name: &str) -> &Path {
    Path::new(name)
        .file_name()
        .map_or(Path::new(name), Path::new)
}

/// `a/./b/../c` → `a/c`, without touching the file system (which a test's
/// in-memory files are not on).
fn normalize(path: &Path) -> PathBuf {
    let mut result = PathBuf::new();
    for component in path.components() {
        match component {
            Component::CurDir => {}
            Component::ParentDir => {
                if !result.pop() {
                    result.push("..");
                }
            }
            other => result.push(other.as_os_str()),
        }
    }
    result
}

// ----- #if expressions -----

/// The value of a `#if` expression, in C's `intmax_t`/`uintmax_t` arithmetic
/// as GNU cpp does it (a `u` suffix, or a literal too big to be signed, makes
/// a value unsigned, and an operation with an unsigned operand is unsigned:
/// `-1 > 0u` holds), and what cpp reports about it and goes on after: an
/// operation that overflowed (the value wraps), a division by zero (GNU cpp
/// calls it an error, yet writes its output with the quotient taken as the
/// dividend, and Rayshade renders that) and a literal beyond 64 bits (its low
/// 64 bits).
fn evaluate_condition(tokens: &[PpToken], at: &SourceLocation) -> Result<(i64, Vec<Warning>)> {
    if tokens.is_empty() {
        return Err(Error::scene(at, "#if with no expression"));
    }
    let mut evaluator = ConditionEvaluator {
        tokens,
        position: 0,
        at,
        depth: 0,
        warnings: Vec::new(),
    };
    let value = evaluator.conditional(true)?;
    if let Some(extra) = tokens.get(evaluator.position) {
        return Err(Error::scene(
            &extra.location,
            format!("unexpected '{}' in #if expression", extra.text),
        ));
    }
    Ok((value.bits, evaluator.warnings))
}

/// A `#if` value: 64 bits, read as `intmax_t` or as `uintmax_t`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CppInt {
    bits: i64,
    unsigned: bool,
}

impl CppInt {
    fn signed(bits: i64) -> CppInt {
        CppInt {
            bits,
            unsigned: false,
        }
    }

    fn truth(holds: bool) -> CppInt {
        CppInt::signed(holds as i64)
    }

    fn is_true(self) -> bool {
        self.bits != 0
    }

    fn as_unsigned(self) -> u64 {
        self.bits as u64
    }
}

struct ConditionEvaluator<'a> {
    tokens: &'a [PpToken],
    position: usize,
    /// The directive, blamed when the expression ends too early.
    at: &'a SourceLocation,
    depth: u32,
    warnings: Vec<Warning>,
}

/// Binary operators by precedence, loosest first (C's table below `?:`).
const BINARY_LEVELS: &[&[&str]] = &[
    &["||"],
    &["&&"],
    &["|"],
    &["^"],
    &["&"],
    &["==", "!="],
    &["<", ">", "<=", ">="],
    &["<<", ">>"],
    &["+", "-"],
    &["*", "/", "%"],
];

impl ConditionEvaluator<'_> {
    fn peek_is(&self, text: &str) -> bool {
        self.tokens
            .get(self.position)
            .is_some_and(|t| t.is_punct(text))
    }

    fn location(&self) -> &SourceLocation {
        self.tokens
            .get(self.position)
            .map_or(self.at, |t| &t.location)
    }

    fn error(&self, message: &str) -> Error {
        Error::scene(self.location(), message)
    }

    /// `checked`'s value, or `wrapped` with a warning at `at` where the
    /// operation overflowed in an evaluated operand: GNU cpp warns "integer
    /// overflow in preprocessor expression" and goes on with the wrapped
    /// value, and so do we (`#if 0 && ...` operands are not evaluated, no warning).
    fn overflow_checked(
        &mut self,
        checked: Option<i64>,
        wrapped: i64,
        live: bool,
        at: &SourceLocation,
    ) -> i64 {
        checked.unwrap_or_else(|| {
            if live {
                self.warn(at, OVERFLOW_WARNING);
            }
            wrapped
        })
    }

    fn warn(&mut self, at: &SourceLocation, message: &str) {
        self.warnings.push(Warning {
            location: at.clone(),
            message: message.to_string(),
        });
    }

    /// `live` is false in an operand that C does not evaluate (`0 && x`),
    /// where dividing by zero is no error.
    fn conditional(&mut self, live: bool) -> Result<CppInt> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(self.error("#if expression nested too deeply"));
        }
        let condition = self.binary(0, live)?;
        let value = if self.peek_is("?") {
            self.position += 1;
            let if_true = self.conditional(live && condition.is_true())?;
            if !self.peek_is(":") {
                return Err(self.error("expected ':' in #if expression"));
            }
            self.position += 1;
            let if_false = self.conditional(live && !condition.is_true())?;
            // As in C, the result has the common type of both branches.
            let chosen = if condition.is_true() {
                if_true
            } else {
                if_false
            };
            CppInt {
                bits: chosen.bits,
                unsigned: if_true.unsigned || if_false.unsigned,
            }
        } else {
            condition
        };
        self.depth -= 1;
        Ok(value)
    }

    fn binary(&mut self, level: usize, live: bool) -> Result<CppInt> {
        if level == BINARY_LEVELS.len() {
            return self.unary(live);
        }
        let mut left = self.binary(level + 1, live)?;
        loop {
            let Some(operator) = self
                .tokens
                .get(self.position)
                .filter(|t| t.kind == PpKind::Punctuator)
                .map(|t| t.text.clone())
                .filter(|text| BINARY_LEVELS[level].contains(&&**text))
            else {
                return Ok(left);
            };
            let operator_at = self.location().clone();
            self.position += 1;
            let right_live = match &*operator {
                "&&" => live && left.is_true(),
                "||" => live && !left.is_true(),
                _ => live,
            };
            let right = self.binary(level + 1, right_live)?;
            left = self.apply(&operator, left, right, live, &operator_at);
        }
    }

    /// `left OPERATOR right` after C's usual arithmetic conversions: unsigned
    /// when either operand is (shifts: when the left one is).
    fn apply(
        &mut self,
        operator: &str,
        left: CppInt,
        right: CppInt,
        live: bool,
        at: &SourceLocation,
    ) -> CppInt {
        let unsigned = left.unsigned || right.unsigned;
        let (l, r) = (left.bits, right.bits);
        let (lu, ru) = (left.as_unsigned(), right.as_unsigned());
        let ordered = |signed: bool, unsigned_holds: bool| {
            CppInt::truth(if unsigned { unsigned_holds } else { signed })
        };
        let bits = match operator {
            "||" => return CppInt::truth(left.is_true() || right.is_true()),
            "&&" => return CppInt::truth(left.is_true() && right.is_true()),
            "==" => return CppInt::truth(l == r),
            "!=" => return CppInt::truth(l != r),
            "<" => return ordered(l < r, lu < ru),
            ">" => return ordered(l > r, lu > ru),
            "<=" => return ordered(l <= r, lu <= ru),
            ">=" => return ordered(l >= r, lu >= ru),
            "<<" | ">>" => return self.shift(operator == "<<", left, right, live, at),
            "|" => l | r,
            "^" => l ^ r,
            "&" => l & r,
            "/" | "%" if r == 0 => {
                if live {
                    self.warn(
                        at,
                        "division by zero in #if (an error in cpp, which takes the \
                         dividend and goes on)",
                    );
                }
                l
            }
            "+" | "-" | "*" | "/" | "%" if unsigned => match operator {
                "+" => lu.wrapping_add(ru) as i64,
                "-" => lu.wrapping_sub(ru) as i64,
                "*" => lu.wrapping_mul(ru) as i64,
                "/" => (lu / ru) as i64,
                _ => (lu % ru) as i64,
            },
            "+" => self.overflow_checked(l.checked_add(r), l.wrapping_add(r), live, at),
            "-" => self.overflow_checked(l.checked_sub(r), l.wrapping_sub(r), live, at),
            "*" => self.overflow_checked(l.checked_mul(r), l.wrapping_mul(r), live, at),
            "/" => self.overflow_checked(l.checked_div(r), l.wrapping_div(r), live, at),
            "%" => self.overflow_checked(l.checked_rem(r), l.wrapping_rem(r), live, at),
            _ => unreachable!("operator {operator} is in BINARY_LEVELS"),
        };
        CppInt { bits, unsigned }
    }

    /// GNU cpp's shifts: the result has the left operand's type; a negative
    /// (signed) count shifts the other way; a count of 64 or more leaves 0
    /// (or -1, shifting a negative signed value right); a signed left shift
    /// that loses bits overflows.
    fn shift(
        &mut self,
        left_shift: bool,
        value: CppInt,
        count: CppInt,
        live: bool,
        at: &SourceLocation,
    ) -> CppInt {
        let (left_shift, amount) = if !count.unsigned && count.bits < 0 {
            (!left_shift, count.bits.unsigned_abs())
        } else {
            (left_shift, count.as_unsigned())
        };
        let bits = if left_shift {
            let shifted = if amount >= 64 {
                0
            } else {
                value.bits.wrapping_shl(amount as u32)
            };
            let lost = if amount >= 64 {
                value.bits != 0
            } else {
                shifted.wrapping_shr(amount as u32) != value.bits
            };
            if lost && !value.unsigned && live {
                self.warn(at, OVERFLOW_WARNING);
            }
            shifted
        } else if value.unsigned {
            value.as_unsigned().checked_shr(amount as u32).unwrap_or(0) as i64
        } else {
            let amount = amount.min(63) as u32;
            value.bits >> amount
        };
        CppInt {
            bits,
            unsigned: value.unsigned,
        }
    }

    fn unary(&mut self, live: bool) -> Result<CppInt> {
        let Some(token) = self.tokens.get(self.position) else {
            return Err(Error::scene(self.at, "#if expression ends too early"));
        };
        self.position += 1;
        match (token.kind, &*token.text) {
            (PpKind::Punctuator, "(") => {
                let value = self.conditional(live)?;
                if !self.peek_is(")") {
                    return Err(self.error("expected ')' in #if expression"));
                }
                self.position += 1;
                Ok(value)
            }
            (PpKind::Punctuator, op @ ("!" | "~" | "-" | "+")) => {
                self.depth += 1;
                if self.depth > MAX_NESTING {
                    return Err(self.error("#if expression nested too deeply"));
                }
                let operand = self.unary(live)?;
                self.depth -= 1;
                let bits = match op {
                    "!" => return Ok(CppInt::truth(!operand.is_true())),
                    "~" => !operand.bits,
                    "-" if operand.unsigned => operand.bits.wrapping_neg(),
                    "-" => self.overflow_checked(
                        operand.bits.checked_neg(),
                        operand.bits.wrapping_neg(),
                        live,
                        &token.location,
                    ),
                    _ => operand.bits,
                };
                Ok(CppInt { bits, ..operand })
            }
            (PpKind::Number, text) => match integer_literal(text) {
                Ok(literal) => {
                    if live && literal.overflowed {
                        self.warn(
                            &token.location,
                            &format!(
                                "integer constant '{text}' is too large for its type \
                                 (more than 64 bits); its low 64 bits are used, as in cpp"
                            ),
                        );
                    } else if live && literal.too_big_to_be_signed {
                        self.warn(
                            &token.location,
                            &format!(
                                "integer constant '{text}' is so large that it is \
                                 unsigned, as in cpp"
                            ),
                        );
                    }
                    Ok(literal.value)
                }
                Err(why) => Err(Error::scene(&token.location, format!("'{text}' {why}"))),
            },
            (PpKind::Literal, text) if text.starts_with('\'') => {
                let inner = &text[1..text.len() - 1];
                let mut chars = inner.chars();
                let value = match (chars.next(), chars.next()) {
                    (Some('\\'), Some(escaped)) => match escaped {
                        'n' => 10,
                        't' => 9,
                        '0' => 0,
                        other => other as i64,
                    },
                    (Some(c), _) => c as i64,
                    (None, _) => 0,
                };
                Ok(CppInt::signed(value))
            }
            // Identifiers left after expansion are 0 in C.
            (PpKind::Identifier, _) => Ok(CppInt::signed(0)),
            (_, text) => Err(Error::scene(
                &token.location,
                format!("unexpected '{text}' in #if expression"),
            )),
        }
    }
}

const OVERFLOW_WARNING: &str =
    "integer overflow in #if expression: the result wraps modulo 2^64, as in cpp";

/// A `#if` integer literal as GNU cpp reads it.
#[derive(Debug, PartialEq)]
struct IntegerLiteral {
    value: CppInt,
    /// Beyond 64 bits: the value is its low 64 bits, and stays signed.
    overflowed: bool,
    /// A decimal literal of 2^63 or more without a `u` suffix (cpp warns; a
    /// hexadecimal or octal one is unsigned without a word).
    too_big_to_be_signed: bool,
}

/// C's integer literal (decimal, octal, hex; `u`/`l` suffixes). Unsigned with
/// a `u` suffix, or when it does not fit in 63 bits and did not overflow 64
/// (GNU cpp's rule); one beyond 64 bits is its value modulo 2^64, as cpp
/// takes it after its warning.
fn integer_literal(text: &str) -> std::result::Result<IntegerLiteral, &'static str> {
    const NOT_AN_INTEGER: &str = "is not an integer; #if computes with integers only";
    let digits = text.trim_end_matches(['u', 'U', 'l', 'L']);
    let suffixed_unsigned = text[digits.len()..].contains(['u', 'U']);
    let (radix, digits) = if let Some(hex) = digits
        .strip_prefix("0x")
        .or_else(|| digits.strip_prefix("0X"))
    {
        (16, hex)
    } else if digits.len() > 1 && digits.starts_with('0') {
        (8, &digits[1..])
    } else {
        (10, digits)
    };
    if digits.is_empty() {
        return Err(NOT_AN_INTEGER);
    }
    let mut value: u64 = 0;
    let mut overflowed = false;
    for c in digits.chars() {
        let digit = c.to_digit(radix).ok_or(NOT_AN_INTEGER)?;
        let (times, o1) = value.overflowing_mul(radix as u64);
        let (sum, o2) = times.overflowing_add(digit as u64);
        overflowed |= o1 || o2;
        value = sum;
    }
    let too_big = !overflowed && !suffixed_unsigned && value > i64::MAX as u64;
    Ok(IntegerLiteral {
        value: CppInt {
            bits: value as i64,
            unsigned: suffixed_unsigned || too_big,
        },
        overflowed,
        too_big_to_be_signed: too_big && radix == 10,
    })
}

#[cfg(test)]
mod tests {
    use super::super::{parse_file_with, parse_source, ParseOptions, Source};
    use super::*;
    use crate::scene::description::{SceneDescription, ShapeDesc};
    use proptest::prelude::*;

    /// A file reader over in-memory files, keyed by normalised path.
    fn memory_files(files: &[(&str, &str)]) -> FileReader {
        let files: HashMap<PathBuf, Vec<u8>> = files
            .iter()
            .map(|(path, text)| (normalize(Path::new(path)), text.as_bytes().to_vec()))
            .collect();
        Box::new(move |path: &Path| {
            files
                .get(&normalize(path))
                .cloned()
                .ok_or_else(|| std::io::Error::from(std::io::ErrorKind::NotFound))
        })
    }

    fn preprocessor(main: &str, files: &[(&str, &str)], options: &ParseOptions) -> Preprocessor {
        Preprocessor::new(
            main.to_string(),
            "s/main.ray",
            Path::new("s"),
            &options.defines,
            &options.include_dirs,
            memory_files(files),
        )
        .unwrap()
    }

    /// The Rayshade tokens the preprocessor hands on, written out.
    fn output(
        main: &str,
        files: &[(&str, &str)],
        options: &ParseOptions,
    ) -> Result<String, String> {
        let mut source = preprocessor(main, files, options);
        let mut words = Vec::new();
        loop {
            let token = source.next_token().map_err(|e| e.to_string())?;
            words.push(match token.kind {
                TokenKind::Eof => return Ok(words.join(" ")),
                TokenKind::Number(v) => v.to_string(),
                TokenKind::Word(w) | TokenKind::Path(w) => w,
                TokenKind::Symbol(c) => c.to_string(),
            });
        }
    }

    fn text(main: &str) -> Result<String, String> {
        output(main, &[], &ParseOptions::default())
    }

    fn scene(
        main: &str,
        files: &[(&str, &str)],
        options: &ParseOptions,
    ) -> Result<SceneDescription, String> {
        parse_source(
            Source::Text(main.to_string()),
            "s/main.ray",
            Path::new("s"),
            options,
            memory_files(files),
        )
        .map_err(|e| e.to_string())
    }

    fn sphere_radii(scene: &SceneDescription) -> Vec<f32> {
        scene
            .objects
            .iter()
            .map(|o| match o.shape {
                ShapeDesc::Sphere { radius, .. } => radius,
                _ => panic!("not a sphere: {o:?}"),
            })
            .collect()
    }

    fn none() -> ParseOptions {
        ParseOptions::default()
    }

    // ----- includes -----

    /// A scene read a few bytes at a time gives the tokens, places,
    /// warnings and errors of the same bytes read whole: characters, `\r\n`
    /// and backslash-newlines cut by a block's end, comments over lines,
    /// a byte order mark, Latin-1 bytes.
    #[test]
    fn a_stream_read_in_small_blocks_reads_as_the_whole_text() {
        let scenes: [&[u8]; 7] = [
            b"\xef\xbb\xbfsphere 1 0 0 0\r\n/* a\r\nb \xc3\xa9\xe2\x82\xac */ sphere 2 \\\n 0 0 0\n",
            b"#define R 3\nsphere R 0 0 0 /* caf\xe9 */\rsphere 1 1 1 1\n#if 0\nbad\n#endif\n",
            b"triangle 0 0 0 1 0 0 0 1 0\ntriangle 0 0 0 \\\r\n1 0 0\\\n\\\n 0 1 0 // x\n",
            b"sphere 1 0 0 0\n  /* never closed\n\n",
            b"#define F(a, b) a b\nsphere F(1,\n 2) 0 0\n\xff\xfe\x00sphere 1 0 0 0",
            b"\r\r\n\n\r",
            b"",
        ];
        let run = |mut p: Preprocessor| {
            let mut seen = Vec::new();
            loop {
                match p.next_token() {
                    Ok(t) if t.kind == TokenKind::Eof => {
                        seen.push(format!("end {}", t.location));
                        break;
                    }
                    Ok(t) => seen.push(format!("{:?} {}", t.kind, t.location)),
                    Err(e) => {
                        seen.push(format!("error {e}"));
                        break;
                    }
                }
            }
            for w in p.take_warnings() {
                seen.push(format!("warning {}: {}", w.location, w.message));
            }
            seen
        };
        for scene in scenes {
            let text = String::from_utf8_lossy(scene).into_owned();
            let whole =
                Preprocessor::new(text, "s.ray", Path::new(""), &[], &[], memory_files(&[]));
            let expected = run(whole.unwrap());
            assert!(expected.len() > 1 || scene.len() < 8, "{expected:?}");
            for block in [1, 2, 3, 5, 64] {
                let scanner = Scanner::streaming(
                    Box::new(std::io::Cursor::new(scene.to_vec())),
                    Arc::from("s.ray"),
                    block,
                );
                let streamed = Preprocessor::with_scanner(
                    scanner,
                    "s.ray",
                    Path::new(""),
                    &[],
                    &[],
                    memory_files(&[]),
                );
                assert_eq!(run(streamed.unwrap()), expected, "block {block}: {scene:?}");
            }
        }
    }

    /// A scene saved as UTF-16 (Windows Notepad's "Unicode") is refused at
    /// 1:1 saying so, in either byte order; read as bytes it was "expected a
    /// statement, found '\u{fffd}'".
    #[test]
    fn a_utf16_scene_is_refused_as_utf16() {
        for mark in [[0xffu8, 0xfe], [0xfe, 0xff]] {
            let mut bytes = mark.to_vec();
            for b in "sphere 1 0 0 0\n".bytes() {
                bytes.extend(if mark[0] == 0xff { [b, 0] } else { [0, b] });
            }
            let error = first_error_of_stream(bytes);
            assert!(
                error.starts_with("s.ray:1:1: cannot read the file: it is UTF-16 text"),
                "{error}"
            );
        }
    }

    /// The error of the first token of `bytes` streamed as the scene `s.ray`.
    fn first_error_of_stream(bytes: Vec<u8>) -> String {
        let scanner = Scanner::streaming(
            Box::new(std::io::Cursor::new(bytes)),
            Arc::from("s.ray"),
            STREAM_BLOCK_BYTES,
        );
        let mut p = Preprocessor::with_scanner(
            scanner,
            "s.ray",
            Path::new(""),
            &[],
            &[],
            memory_files(&[]),
        )
        .unwrap();
        p.next_token().unwrap_err().to_string()
    }

    /// A PNG, an EXR or a PLY mesh given as the scene (or included) said
    /// "expected a statement, found '?'" at 1:1; it is named now.
    #[test]
    fn a_binary_file_is_named_for_what_it_is() {
        for (bytes, kind) in [
            (
                &b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR"[..],
                "it is a PNG image, not a scene",
            ),
            (&b"v/1\x01\x02\0\0\0"[..], "it is an OpenEXR image"),
            (
                &b"ply\nformat ascii 1.0\n"[..],
                "it is a PLY mesh (a scene names it: mesh FILE)",
            ),
            (&b"\x1f\x8b\x08\0"[..], "it is gzip-compressed"),
        ] {
            let error = first_error_of_stream(bytes.to_vec());
            assert!(
                error.starts_with(&format!("s.ray:1:1: cannot read the file: {kind}")),
                "{error}"
            );
        }
    }

    #[test]
    fn includes_nest_through_relative_folders() {
        let files = [
            ("s/inc/a.h", "sphere 1 0 0 0\n#include \"deeper/b.h\"\n"),
            ("s/inc/deeper/b.h", "sphere 2 0 0 0\n#include \"../c.h\""),
            ("s/inc/c.h", "sphere 3 0 0 0\n"),
        ];
        let scene = scene("#include \"inc/a.h\"\nsphere 4 0 0 0", &files, &none()).unwrap();
        assert_eq!(sphere_radii(&scene), vec![1.0, 2.0, 3.0, 4.0]);
        // Each object is located in its own file.
        let places: Vec<String> = scene
            .objects
            .iter()
            .map(|o| o.location.to_string())
            .collect();
        assert_eq!(
            places,
            [
                "s/inc/a.h:1:1",
                "s/inc/deeper/b.h:1:1",
                "s/inc/deeper/../c.h:1:1",
                "s/main.ray:2:1"
            ]
        );
    }

    #[test]
    fn angle_includes_are_found_through_include_dirs() {
        let files = [("lib/colors.h", "surface red diffuse 1 0 0\n")];
        let main = "#include <colors.h>\nsphere red 1 0 0 0";
        let missing = scene(main, &files, &none()).unwrap_err();
        assert_eq!(
            missing,
            "s/main.ray:1:1: cannot open include file 'colors.h' (looked in s)"
        );
        let options = ParseOptions {
            include_dirs: vec![PathBuf::from("elsewhere"), PathBuf::from("lib")],
            ..ParseOptions::default()
        };
        let scene = scene(main, &files, &options).unwrap();
        assert_eq!(scene.surfaces.len(), 1);
        assert!(scene.objects[0].surface.is_some());
        // The including file's folder comes first.
        let shadowed = [
            ("s/colors.h", "#define R 5\n"),
            ("lib/colors.h", "#define R 6\n"),
        ];
        let options = ParseOptions {
            include_dirs: vec![PathBuf::from("lib")],
            ..ParseOptions::default()
        };
        assert_eq!(
            output("#include \"colors.h\"\nR", &shadowed, &options),
            Ok("5".into())
        );
    }

    #[test]
    fn an_include_cycle_is_an_error_naming_the_files() {
        let files = [
            ("s/a.ray", "sphere 1 0 0 0\n#include \"b.ray\"\n"),
            ("s/b.ray", "\n\n#include \"a.ray\"\n"),
        ];
        let err = scene("#include \"a.ray\"", &files, &none()).unwrap_err();
        assert_eq!(
            err,
            "s/b.ray:3:1: #include cycle: s/a.ray -> s/b.ray -> s/a.ray"
        );
        // Including oneself is the shortest cycle.
        let err = scene("#include \"main.ray\"", &[("s/main.ray", "")], &none()).unwrap_err();
        assert_eq!(
            err,
            "s/main.ray:1:1: #include cycle: s/main.ray -> s/main.ray"
        );
    }

    #[test]
    fn guarded_headers_may_include_each_other() {
        let files = [
            (
                "s/a.h",
                "#ifndef A_H\n#define A_H\n#include \"b.h\"\n#define FROM_A 1\n#endif\n",
            ),
            (
                "s/b.h",
                "#ifndef B_H\n#define B_H\n#include \"a.h\"\n#define FROM_B 2\n#endif\n",
            ),
        ];
        assert_eq!(
            output(
                "#include \"a.h\"\n#include \"b.h\"\nFROM_A FROM_B",
                &files,
                &none()
            ),
            Ok("1 2".into())
        );
    }

    #[test]
    fn include_depth_is_bounded() {
        let names: Vec<String> = (0..100).map(|i| format!("s/f{i}.h")).collect();
        let texts: Vec<String> = (0..100)
            .map(|i| format!("#include \"f{}.h\"\n", i + 1))
            .collect();
        let files: Vec<(&str, &str)> = names
            .iter()
            .map(String::as_str)
            .zip(texts.iter().map(String::as_str))
            .collect();
        let err = output("#include \"f0.h\"", &files, &none()).unwrap_err();
        assert_eq!(
            err,
            "s/f62.h:1:1: #include nested more than 64 deep (at 'f63.h')"
        );
    }

    #[test]
    fn include_errors_are_located_at_the_directive() {
        assert_eq!(
            text("\n  #  include \"nope.h\"").unwrap_err(),
            "s/main.ray:2:3: cannot open include file 'nope.h' (looked in s)"
        );
        assert_eq!(
            text("#include nope.h").unwrap_err(),
            "s/main.ray:1:1: #include expects \"FILE\" or <FILE>"
        );
        assert_eq!(
            text("#include <oops").unwrap_err(),
            "s/main.ray:1:1: #include expects \"FILE\" or <FILE>"
        );
        // A macro may name the file.
        let files = [("s/x.h", "7")];
        assert_eq!(
            output("#define FILE \"x.h\"\n#include FILE", &files, &none()),
            Ok("7".into())
        );
    }

    #[test]
    fn an_error_in_an_included_file_names_that_file_and_line() {
        let files = [(
            "s/parts/walls.ray",
            "/* walls */\nsphere 1 0 0 0\n\nsphere 1 0 0 oops\n",
        )];
        let err = scene(
            "sphere 1 0 0 0\n#include \"parts/walls.ray\"\nsphere 1 0 0 0",
            &files,
            &none(),
        )
        .unwrap_err();
        assert_eq!(
            err,
            "s/parts/walls.ray:4:14: expected 3 numbers for the sphere's center, found 'oops'"
        );
        // Back in the includer, lines are its own again.
        let files = [("s/ok.ray", "sphere 1 0 0 0\n\n\n\n")];
        let err = scene("#include \"ok.ray\"\nsphere x", &files, &none()).unwrap_err();
        assert_eq!(err, "s/main.ray:2:8: unknown surface 'x'");
    }

    #[test]
    fn fixture_files_on_disk() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lang/preprocess");
        let options = ParseOptions {
            include_dirs: vec![dir.join("lib")],
            ..ParseOptions::default()
        };
        let scene =
            parse_file_with(&dir.join("main.ray"), &options).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(sphere_radii(&scene), vec![1.0, 2.0, 3.0, 0.5]);
        assert_eq!(scene.surfaces.len(), 1);
        let mut with_big = options.clone();
        with_big.define("BIG");
        let scene = parse_file_with(&dir.join("main.ray"), &with_big).unwrap();
        assert_eq!(sphere_radii(&scene), vec![1.0, 2.0, 3.0, 10.0]);
    }

    // ----- macros -----

    #[test]
    fn object_macros_stand_for_numbers_and_names() {
        let main = "#define R 2\n#define SURF red\n#define ORIGIN 0 0 0\n\
                    surface SURF diffuse 1 0 0\nsphere SURF R ORIGIN\nsphere SURF (R * R) ORIGIN";
        let scene = scene(main, &[], &none()).unwrap();
        assert_eq!(sphere_radii(&scene), vec![2.0, 4.0]);
        assert_eq!(scene.objects[0].surface, scene.objects[1].surface);
        assert!(scene.objects[0].surface.is_some());
    }

    #[test]
    fn function_macros_substitute_arguments() {
        let main = "#define ADD(a, b) ((a) + (b))\n#define SQ(x) ((x) * (x))\n\
                    #define FIRST(a, b) a\n#define NONE() 8\n\
                    sphere SQ(ADD(1, (2))) 0 0 0\n\
                    sphere FIRST((1 + 2), ignored) 0 0 0\n\
                    sphere NONE() 0 0 0\nsphere SQ\n(\n2\n) 0 0 0";
        let scene = scene(main, &[], &none()).unwrap();
        assert_eq!(sphere_radii(&scene), vec![9.0, 3.0, 8.0, 4.0]);
        // A function-like name without arguments is just a word.
        assert_eq!(text("#define F(x) x\nF + F(1)"), Ok("F + 1".into()));
        assert_eq!(
            text("#define F(x) [x]\nF(F(F(1)))"),
            Ok("[ [ [ 1 ] ] ]".into())
        );
        // Arguments are expanded before substitution and the result rescanned.
        assert_eq!(
            text("#define G(f) f(2)\n#define H(y) y y\n#define TWO 2\nG(H) H(TWO)"),
            Ok("2 2 2 2".into())
        );
    }

    #[test]
    fn hash_hash_pastes_the_arguments_as_written() {
        assert_eq!(
            text("#define CAT(a, b) a ## b\n#define xy 7\nCAT(x, y) CAT(1, 2) CAT(, z) CAT(w, )"),
            Ok("7 12 z w".into())
        );
        // Operands of ## are not expanded first; the pasted token is rescanned.
        assert_eq!(
            text("#define ONE 1\n#define CAT(a, b) a ## b\nCAT(ONE, 0) CAT(O, NE)"),
            Ok("ONE0 1".into())
        );
        // Chained, with an empty operand in the middle (a placemarker).
        assert_eq!(
            text("#define CAT3(a, b, c) a ## b ## c\nCAT3(p, , q) CAT3(1, 2, 3)"),
            Ok("pq 123".into())
        );
        // In an object-like macro too.
        assert_eq!(text("#define N 4 ## 2\nN"), Ok("42".into()));
        for bad in [
            "#define P(a, b) a ## b\nP(+, 3)",
            "#define E ## x\nE",
            "#define F(a) a ##\nF(1)",
            "#define BAD(a) # 3\nBAD(1)",
        ] {
            let error = text(bad).unwrap_err();
            assert!(error.starts_with("s/main.ray:2:1: "), "{bad}: {error}");
        }
    }

    #[test]
    fn hash_makes_a_string_of_the_argument_as_written() {
        let at = |text: &str, space_before: bool| PpToken {
            kind: if text.starts_with('"') {
                PpKind::Literal
            } else {
                PpKind::Identifier
            },
            text: Rc::from(text),
            location: SourceLocation::new("t", 1, 1),
            space_before,
            expanded: false,
            hide: None,
        };
        let argument = [
            at("a", true),
            at("+", true),
            at("b", false),
            at("\"q\\\"", true),
        ];
        let string = stringize(&argument, &at("#", false));
        assert_eq!(string.kind, PpKind::Literal);
        assert_eq!(&*string.text, r#""a +b \"q\\\"""#);
        assert_eq!(&*stringize(&[], &at("#", false)).text, "\"\"");
        // Through a macro: an argument in a string, not expanded first.
        let mut source = preprocessor(
            "#define ONE 1\n#define S(x) #x\nS(ONE)",
            &[],
            &ParseOptions::default(),
        );
        let mut words = Vec::new();
        loop {
            match source.next_token().unwrap().kind {
                TokenKind::Eof => break,
                TokenKind::Word(w) => words.push(w),
                TokenKind::Symbol(c) => words.push(c.to_string()),
                other => words.push(format!("{other:?}")),
            }
        }
        assert_eq!(words, ["\"", "ONE", "\""]);
    }

    #[test]
    fn macros_never_expand_inside_themselves() {
        assert_eq!(text("#define x (x + 1)\nx"), Ok("( x + 1 )".into()));
        assert_eq!(text("#define A B\n#define B A\nA B"), Ok("A B".into()));
        assert_eq!(text("#define F(a) F(a) a\nF(1)"), Ok("F ( 1 ) 1".into()));
    }

    #[test]
    fn expansion_is_bounded() {
        let mut main = String::from("#define M0 1 1\n");
        for i in 1..40 {
            main.push_str(&format!("#define M{i} M{} M{}\n", i - 1, i - 1));
        }
        main.push_str("sphere M39");
        let err = text(&main).unwrap_err();
        assert!(
            err.starts_with("s/main.ray:41:8: the expansion of macro 'M"),
            "{err}"
        );
        assert!(err.ends_with("is longer than 1000000 tokens"), "{err}");
    }

    #[test]
    fn gnu_comma_paste_drops_the_comma_before_a_left_out_variadic_argument() {
        // `cpp -P` (GNU cpp 12) on these: f(1), f(1 ,), f(1 , 2), f(1 , 7),
        // f(1 , 2, 3), g(0), g(0,7).
        let defs = "#define E 7\n#define F(x, ...) f(x , ## __VA_ARGS__)\n\
                    #define G(...) g(0, ## __VA_ARGS__)\n";
        for (call, want) in [
            ("F(1)", "f ( 1 )"),
            ("F(1,)", "f ( 1 , )"),
            ("F(1, 2)", "f ( 1 , 2 )"),
            ("F(1, E)", "f ( 1 , 7 )"),
            ("F(1, 2, 3)", "f ( 1 , 2 , 3 )"),
            ("G()", "g ( 0 )"),
            ("G(E)", "g ( 0 , 7 )"),
        ] {
            assert_eq!(
                text(&format!("{defs}{call}")),
                Ok(want.to_string()),
                "{call}"
            );
        }
    }

    #[test]
    fn variadic_macros_take_the_rest_of_the_arguments() {
        // What GNU cpp 12 writes for each (`cpp -P`).
        let cases = [
            ("#define F(x, ...) (x + __VA_ARGS__)\nF(1, 2)", "( 1 + 2 )"),
            (
                "#define F(x, ...) g(__VA_ARGS__) x\nF(1, 2, (3, 4), 5)",
                "g ( 2 , ( 3 , 4 ) , 5 ) 1",
            ),
            ("#define F(...) [__VA_ARGS__]\nF()", "[ ]"),
            ("#define F(x, ...) x [__VA_ARGS__]\nF(1)", "1 [ ]"),
            ("#define F(args...) <args>\nF(a, b)", "< a , b >"),
        ];
        for (main, want) in cases {
            assert_eq!(text(main), Ok(want.to_string()), "for {main:?}");
        }
        let (_, warnings) = recovered("#define F(..., x) x\n", &[]);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("must come last"), "{warnings:?}");
    }

    #[test]
    fn macro_argument_errors() {
        assert_eq!(
            text("#define F(a, b) a\n  F(1)").unwrap_err(),
            "s/main.ray:2:3: macro 'F' takes 2 arguments, not 1"
        );
        assert_eq!(
            text("#define F(a) a\nF(1, (2\n").unwrap_err(),
            "s/main.ray:2:1: unterminated argument list of macro 'F'"
        );
        // A definition cpp refuses is left out, as cpp leaves it out.
        assert_eq!(
            recovered("#define F(a, a) a\nF(1, 2)", &[]),
            (
                "F ( 1 , 2 )".to_string(),
                vec!["s/main.ray:1:14: macro parameter 'a' appears twice; \
                      the line is ignored, as cpp ignores it"
                    .to_string()]
            )
        );
        let deep = format!("#define F(x) x\n{}1{}", "F(".repeat(300), ")".repeat(300));
        assert_eq!(
            text(&deep).unwrap_err(),
            "s/main.ray:2:401: macro calls nested more than 200 deep in the arguments of 'F'"
        );
    }

    #[test]
    fn an_error_in_an_expansion_is_located_at_the_use_site() {
        let main = "#define BAD oops\n#define CENTER(z) 0 0 z\nsphere 1 0 0 BAD\n";
        assert_eq!(
            scene(main, &[], &none()).unwrap_err(),
            "s/main.ray:3:14: expected 3 numbers for the sphere's center, found 'oops'"
        );
        let main = "#define CENTER(z) 0 0 z\n\n  sphere 1 CENTER(x)";
        assert_eq!(
            scene(main, &[], &none()).unwrap_err(),
            "s/main.ray:3:12: expected 3 numbers for the sphere's center, found 'x'"
        );
        // Columns after an expansion are exact again.
        let main = "#define R 1.5\nsphere R 0 0 bad";
        assert_eq!(
            scene(main, &[], &none()).unwrap_err(),
            "s/main.ray:2:14: expected 3 numbers for the sphere's center, found 'bad'"
        );
    }

    #[test]
    fn plain_lines_go_to_the_lexer_as_written_and_mix_with_the_others() {
        // Lines without directives, comments, literals or macro names skip the
        // token-by-token path; every kind of line interleaves in order, and an
        // error on a plain line keeps its exact column (tabs and runs of spaces
        // included), also on a CRLF line and on a last line without a newline.
        let main = "#define R 2\nsphere  1   0 0 0\r\n\tsphere R 0 0 0 /* c */\n\n\
                    sphere 3 0 0 0 // done\nsphere 4\t0 0 0\nsphere 5 0 0";
        assert_eq!(
            scene(main, &[], &none()).unwrap_err(),
            "s/main.ray:7:13: expected 3 numbers for the sphere's center, found end of file"
        );
        let main = "#define R 2\nsphere  1   0 0 0\r\n\tsphere R 0 0 0 /* c */\n\n\
                    sphere 3 0 0 0 // done\nsphere 4\t0 0 0\n  sphere 5 0 0 oops\n";
        assert_eq!(
            scene(main, &[], &none()).unwrap_err(),
            "s/main.ray:7:16: expected 3 numbers for the sphere's center, found 'oops'"
        );
        let good = main.replace("oops", "0");
        let radii = sphere_radii(&scene(&good, &[], &none()).unwrap());
        assert_eq!(radii, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
        // A macro defined later turns a line that was plain into an expansion.
        let main = "sphere 1 0 0 Z\n#define Z 0\nsphere 2 0 0 Z\n";
        assert_eq!(
            scene(main, &[], &none()).unwrap_err(),
            "s/main.ray:1:14: expected 3 numbers for the sphere's center, found 'Z'"
        );
    }

    #[test]
    fn text_is_written_the_way_cpp_writes_it() {
        // Adjacent tokens stay adjacent: a Rayshade word with '-' takes in the number.
        assert_eq!(text("#define N 3\nsurf-N"), Ok("surf-3".into()));
        // An expansion does not glue to its neighbours.
        assert_eq!(
            text("#define N 3\n#define M 4\nN.M -N"),
            Ok("3 . 4 - 3".into())
        );
        // `1ONE` is one pp-number, so ONE does not expand there (Rayshade reads 1 ONE).
        assert_eq!(text("#define ONE 1\n1ONE ONE2"), Ok("1 ONE ONE2".into()));
        // File names and numbers pass through untouched.
        assert_eq!(
            text("../maps/a.ppm 1.e2 .5 1e-3"),
            Ok("../maps/a.ppm 100 0.5 0.001".into())
        );
        // Inside strings nothing expands; an apostrophe alone is one character.
        assert_eq!(
            text("#define x 1\n\"x\" don't x"),
            Ok("\" x \" don ' t 1".into())
        );
    }

    #[test]
    fn defines_from_options_come_before_the_file() {
        let main = "#ifndef SIZE\n#define SIZE 1\n#endif\nsphere SIZE 0 0 0";
        assert_eq!(sphere_radii(&scene(main, &[], &none()).unwrap()), vec![1.0]);
        let mut options = ParseOptions::default();
        options.define("SIZE=3");
        assert_eq!(
            sphere_radii(&scene(main, &[], &options).unwrap()),
            vec![3.0]
        );
        let mut options = ParseOptions::default();
        options
            .add_cpp_args("-DHIRES -D SIZE=(2*3) -Ilib -I 'other dir'")
            .unwrap();
        assert_eq!(
            options,
            ParseOptions {
                defines: vec![
                    ("HIRES".into(), "1".into()),
                    ("SIZE".into(), "(2*3)".into())
                ],
                include_dirs: vec![PathBuf::from("lib"), PathBuf::from("other dir")],
            }
        );
        assert_eq!(
            sphere_radii(&scene(main, &[], &options).unwrap()),
            vec![6.0]
        );
        assert!(ParseOptions::default()
            .add_cpp_args("-traditional")
            .is_err());
        assert!(ParseOptions::default().add_cpp_args("-D").is_err());
        let mut bad = ParseOptions::default();
        bad.define("2X=1");
        assert!(matches!(scene(main, &[], &bad), Err(e) if e.contains("2X")));
    }

    // ----- conditionals -----

    #[test]
    fn conditionals_in_every_form() {
        let main = "#define A 2\n\
            #ifdef A\na\n#else\nnot_a\n#endif\n\
            #ifndef A\nnot_a\n#elif A == 2\nelif_a\n#else\nnot_a\n#endif\n\
            #if 0\nzero\n#elif 0\nzero\n#elif 1\none\n#elif 1\nsecond_true\n#else\nelse\n#endif\n\
            #if defined(B) || defined A\n  #if A > 1\n    #ifdef B\nb\n    #else\nnested\n    #endif\n  #endif\n#endif\n\
            #if 0\n  #if 1\n  dead\n  #else\n  dead_too\n  #endif\n#else\nalive\n#endif\n\
            #undef A\n#ifdef A\nstill\n#endif\nend";
        assert_eq!(text(main), Ok("a elif_a one nested alive end".into()));
    }

    /// Whether `#if EXPRESSION` takes its branch, after the `prelude` lines.
    fn if_branch(prelude: &str, expression: &str) -> bool {
        let main = format!("{prelude}#if {expression}\nyes\n#else\nno\n#endif");
        match &*recovered(&main, &[]).0 {
            "yes" => true,
            "no" => false,
            other => panic!("#if {expression} left {other:?}"),
        }
    }

    #[test]
    fn if_expressions_compute_like_c() {
        let cases = [
            ("(2 + 3) * 4 == 20", true),
            ("7 % 4 == 3 && 7 / 2 == 3", true),
            ("1 < 2 && 2 <= 2 && 3 > 2 && 3 >= 4", false),
            ("!0 && !!5 && -1 < 0 && 1 != 2", true),
            ("0 || 0", false),
            ("0 && 1 / 0", false),
            ("1 || 1 % 0", true),
            ("0x10 == 16 && 010 == 8 && 5u == 5", true),
            ("(1 ? 2 : 3) == 2 && (0 ? 1 / 0 : 4) == 4", true),
            (
                "(1 << 4) == 16 && (~0 & 7) == 7 && (6 ^ 3) == 5 && (4 | 1) == 5",
                true,
            ),
            ("UNDEFINED_NAME", false),
            ("defined UNDEFINED_NAME", false),
            ("defined(ONE) && ONE + ONE == 2", true),
            ("'a' == 97", true),
        ];
        for (expression, expected) in cases {
            let taken = if_branch("#define ONE 1\n", expression);
            assert_eq!(taken, expected, "for #if {expression}");
        }
    }

    #[test]
    fn if_arithmetic_is_unsigned_where_cpp_makes_it_unsigned() {
        // Each line's branch is the one GNU cpp 12 (`cpp -P`) took for it.
        let cases = [
            ("-1 > 0u", true),
            ("-1 < 0 && !(-1 < 0u)", true),
            ("(0u - 1) >> 63 == 1", true),
            ("-1 >> 63 == -1", true),
            ("(1 ? -1 : 0u) > 0", true),
            ("(0 ? 1u : -1) > 0", true),
            ("-1 / 2u > 1000", true),
            ("-1 % 2u == 1", true),
            ("(-1u) % 3 == 0", true),
            ("~0u == 18446744073709551615u", true),
            ("0x8000000000000000 > 0", true),
            ("18446744073709551615 == -1", true),
            ("('a' - 'b') < 0u", false),
            ("(2 || 0u) - 2 < 0", true),
            ("-(1u) > 0", true),
            ("3 > 2u - 5", false),
            ("(-1u >> 60) == 15", true),
            // Negative counts shift the other way; 64 or more clear the value.
            ("1 << -1", false),
            ("(4 >> -1) == 8", true),
            ("(1u << -1) == 0", true),
            ("(-16 >> 2) == -4", true),
            ("(-1 >> 64) == -1", true),
            // Beyond 64 bits a literal keeps its low bits and stays signed.
            ("36893488147419103231 < 0", true),
        ];
        for (expression, expected) in cases {
            assert_eq!(if_branch("", expression), expected, "for #if {expression}");
        }
        // cpp's warnings: a decimal literal too big to be signed, and a
        // signed shift that loses bits.
        let (_, warnings) = recovered("#if 9223372036854775808 > 0\n#endif\n", &[]);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(
            warnings[0].contains("so large that it is unsigned"),
            "{warnings:?}"
        );
        let (_, warnings) = recovered("#if (1 << 63) < 0 && 0x8000000000000000\n#endif\n", &[]);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(
            warnings[0].starts_with("s/main.ray:1:8: integer overflow"),
            "{warnings:?}"
        );
    }

    #[test]
    fn gnu_cpp_predefines_the_system_and_the_compiler() {
        // What Rayshade 4.0.6's cpp (GNU cpp 12, x86-64 Linux) printed for
        // each `#ifdef NAME print 1 #else print 0 #endif` and `print (NAME)`.
        let defined = [
            "unix",
            "linux",
            "__unix__",
            "__linux__",
            "__unix",
            "__linux",
            "__gnu_linux__",
            "__STDC__",
            "__GNUC__",
            "__x86_64__",
            "__STDC_VERSION__",
            "__ELF__",
            "__CHAR_BIT__",
            "__SIZEOF_INT__",
            "__LINE__",
        ];
        let undefined = [
            "i386",
            "__i386__",
            "sun",
            "vax",
            "mips",
            "__OPTIMIZE__",
            "MSDOS",
            "_WIN32",
            "__APPLE__",
            "__cplusplus",
        ];
        for (names, want) in [(&defined[..], "yes"), (&undefined[..], "no")] {
            for name in names {
                let main = format!("#ifdef {name}\nyes\n#else\nno\n#endif");
                assert_eq!(text(&main), Ok(want.to_string()), "for #ifdef {name}");
            }
        }
        assert_eq!(
            text("#if __STDC_VERSION__ >= 199901L && __GNUC__ == 12 && unix + linux == 2\nyes\n#endif"),
            Ok("yes".to_string())
        );
        assert_eq!(text("\n\nline __LINE__"), Ok("line 3".to_string()));
        assert_eq!(text("#define A 1\nA __LINE__"), Ok("1 2".to_string()));
        // A scene may still take the names back.
        assert_eq!(
            text("#undef unix\n#define linux 7\nunix linux"),
            Ok("unix 7".to_string())
        );
    }

    #[test]
    fn if_division_by_zero_and_huge_literals_go_on_as_cpp_does() {
        // GNU cpp reports `1/0` as an error yet takes the dividend (Rayshade
        // 4.0.6 printed 1 for `#if 5/0 == 5` and 0 for `#if 0/0`), and takes a
        // literal beyond 64 bits modulo 2^64 after a warning.
        let cases = [
            ("5/0 == 5", "yes", "1:6: division by zero"),
            ("7%0 == 7", "yes", "1:6: division by zero"),
            ("0/0", "no", "1:6: division by zero"),
            ("99999999999999999999", "yes", "1:5: integer constant"),
            ("18446744073709551616", "no", "1:5: integer constant"),
        ];
        for (expression, want, warning) in cases {
            let main = format!("#if {expression}\nyes\n#else\nno\n#endif");
            let (text, warnings) = recovered(&main, &[]);
            assert_eq!(text, want, "for #if {expression}");
            assert_eq!(warnings.len(), 1, "for #if {expression}: {warnings:?}");
            assert!(
                warnings[0].starts_with(&format!("s/main.ray:{warning}")),
                "for #if {expression}: {warnings:?}"
            );
        }
    }

    /// The text and the warnings of a file whose directive mistakes cpp reports
    /// and goes on after.
    fn recovered(main: &str, files: &[(&str, &str)]) -> (String, Vec<String>) {
        let mut source = preprocessor(main, files, &none());
        let mut words = Vec::new();
        loop {
            let token = source.next_token().unwrap();
            words.push(match token.kind {
                TokenKind::Eof => break,
                TokenKind::Number(v) => v.to_string(),
                TokenKind::Word(w) | TokenKind::Path(w) => w,
                TokenKind::Symbol(c) => c.to_string(),
            });
        }
        let warnings = source.take_warnings();
        (
            words.join(" "),
            warnings
                .iter()
                .map(|w| format!("{}: {}", w.location, w.message))
                .collect(),
        )
    }

    #[test]
    fn if_arithmetic_overflow_wraps_as_in_cpp_with_a_located_warning() {
        // GNU cpp 12 on the same lines: the same branches taken, and
        // "integer overflow in preprocessor expression" for each but the
        // operand it does not evaluate.
        let overflow =
            "integer overflow in #if expression: the result wraps modulo 2^64, as in cpp";
        let cases = [
            ("9223372036854775807 + 1 < 0", Some(25)),
            ("-9223372036854775807 - 2 > 0", Some(26)),
            ("4611686018427387904 * 2 < 0", Some(25)),
            ("-(-9223372036854775807 - 1) < 0", Some(5)),
            ("(-9223372036854775807 - 1) / -1 < 0", Some(32)),
            ("0 && 9223372036854775807 * 2 || 1", None),
        ];
        for (expression, column) in cases {
            let (text, warnings) =
                recovered(&format!("#if {expression}\nyes\n#else\nno\n#endif"), &[]);
            assert_eq!(text, "yes", "for #if {expression}");
            let expected: Vec<String> = column
                .map(|c| format!("s/main.ray:1:{c}: {overflow}"))
                .into_iter()
                .collect();
            assert_eq!(warnings, expected, "for #if {expression}");
        }
    }

    #[test]
    fn conditional_mistakes_are_located_warnings_and_read_as_cpp_reads_them() {
        // The text each case keeps is what GNU cpp 12 writes for it (`cpp -P`),
        // which is what Rayshade renders.
        let cases = [
            (
                "\n#if 1\nA",
                "A",
                "s/main.ray:2:1: unterminated conditional: this #if has no #endif in its file; it ends with the file, as in cpp",
            ),
            ("#else\nA", "A", "s/main.ray:1:1: #else without #if; the line is ignored, as cpp ignores it"),
            ("#elif 1\nA", "A", "s/main.ray:1:1: #elif without #if; the line is ignored, as cpp ignores it"),
            ("#endif\nA", "A", "s/main.ray:1:1: #endif without #if; the line is ignored, as cpp ignores it"),
            (
                "#if 1\nA\n#else\nB\n#else\nC\n#endif",
                "A",
                "s/main.ray:5:1: #else after the #else of the #if at line 1; the line is ignored, as cpp ignores it",
            ),
            (
                "#if 0\nA\n#else\nB\n#elif 1\nC\n#endif",
                "B",
                "s/main.ray:5:1: #elif after the #else of the #if at line 1; the line is ignored, as cpp ignores it",
            ),
            ("#if\nA\n#else\nB\n#endif", "B", "s/main.ray:1:2: #if with no expression; the condition counts as false, as in cpp"),
            (
                "#if 1 +\nA\n#else\nB\n#endif",
                "B",
                "s/main.ray:1:2: #if expression ends too early; the condition counts as false, as in cpp",
            ),
            (
                "#if 1.5\nA\n#else\nB\n#endif",
                "B",
                "s/main.ray:1:5: '1.5' is not an integer; #if computes with integers only; the condition counts as false, as in cpp",
            ),
            (
                "#if (1\nA\n#else\nB\n#endif",
                "B",
                "s/main.ray:1:2: expected ')' in #if expression; the condition counts as false, as in cpp",
            ),
            (
                "#if 1 2\nA\n#else\nB\n#endif",
                "B",
                "s/main.ray:1:7: unexpected '2' in #if expression; the condition counts as false, as in cpp",
            ),
            (
                "#if defined(\nA\n#else\nB\n#endif",
                "B",
                "s/main.ray:1:5: 'defined' needs a macro name: defined(NAME) or defined NAME; the condition counts as false, as in cpp",
            ),
            (
                "#ifdef\nA\n#else\nB\n#endif",
                "B",
                "s/main.ray:1:2: #ifdef needs a macro name; the condition counts as false, as in cpp",
            ),
            (
                "#if 0\nA\n#elif 1 +\nB\n#else\nC\n#endif",
                "C",
                "s/main.ray:3:2: #if expression ends too early; the condition counts as false, as in cpp",
            ),
        ];
        for (source, kept, warning) in cases {
            let (text, warnings) = recovered(source, &[]);
            assert_eq!(text, kept, "for {source:?}");
            assert_eq!(warnings, [warning], "for {source:?}");
        }
        // An #endif in an included file cannot close the includer's #if.
        let files = [("s/x.h", "#endif\n")];
        let (text, warnings) = recovered("#if 0\n#else\n#include \"x.h\"\nA\n#endif\nB", &files);
        assert_eq!(text, "A B");
        assert_eq!(
            warnings,
            ["s/x.h:1:1: #endif without #if; the line is ignored, as cpp ignores it"]
        );
    }

    // ----- other directives, comments, continuations -----

    #[test]
    fn other_directives() {
        assert_eq!(text("#pragma once\n#ident \"x\"\n#\nok"), Ok("ok".into()));
        // Lines cpp reports and drops: Rayshade renders the rest, and so does stochray.
        let ignored = "; the line is ignored, as cpp ignores it";
        let cases = [
            (
                "\n #frobnicate 1\nok",
                "s/main.ray:2:3: unknown preprocessor directive '#frobnicate'",
            ),
            (
                "# a comment, don't\nok",
                "s/main.ray:1:3: unknown preprocessor directive '#a'",
            ),
            (
                "#!/usr/bin/rayshade\nok",
                "s/main.ray:1:2: invalid preprocessor directive '#!'",
            ),
            (
                "#error no \"lights\" here\nok",
                "s/main.ray:1:1: #error no \"lights\" here",
            ),
            (
                "#define 3 x\nok",
                "s/main.ray:1:9: #define needs a macro name, found '3'",
            ),
            (
                "#line x\nok",
                "s/main.ray:1:2: #line needs a line number (and optionally \"FILE\")",
            ),
        ];
        for (source, warning) in cases {
            let (text, warnings) = recovered(source, &[]);
            assert_eq!(text, "ok", "for {source:?}");
            assert_eq!(warnings, [format!("{warning}{ignored}")], "for {source:?}");
        }
        // What cpp stops on stays an error.
        assert_eq!(
            text("#include \"missing.inc\"\nok").unwrap_err(),
            "s/main.ray:1:1: cannot open include file 'missing.inc' (looked in s)"
        );
        // The parser hands the preprocessor's warnings on with the scene.
        let warnings = scene("# made by hand\nsphere 1 0 0 0\n", &[], &none())
            .unwrap()
            .warnings;
        assert_eq!(warnings.len(), 1);
        assert_eq!(warnings[0].location.to_string(), "s/main.ray:1:3");
        // A '#' inside a line is no directive; the parser rejects it.
        assert_eq!(
            scene("sphere 1 0 0 0 #include \"x\"", &[], &none()).unwrap_err(),
            "s/main.ray:1:16: '#' is only valid at the start of a line (a preprocessor directive)"
        );
        // Unknown directives in skipped code are no error, as in C.
        assert_eq!(text("#if 0\n#frobnicate\n#endif\nok"), Ok("ok".into()));
        // #line and cpp's markers renumber the following lines.
        assert_eq!(
            scene("#line 100 \"orig.ray\"\nsphere x", &[], &none()).unwrap_err(),
            "orig.ray:100:8: unknown surface 'x'"
        );
        assert_eq!(
            scene("# 20\n\nsphere x", &[], &none()).unwrap_err(),
            "s/main.ray:21:8: unknown surface 'x'"
        );
        // An empty name renumbers but keeps the file's own name.
        assert_eq!(
            scene("#line 5 \"\"\nsphere x", &[], &none()).unwrap_err(),
            "s/main.ray:5:8: unknown surface 'x'"
        );
    }

    #[test]
    fn comments_and_continuations() {
        assert_eq!(
            text("#define R 1 /* one */ + \\\n  2 // two\nR /* a\nmulti-line */ R // end"),
            Ok("1 + 2 1 + 2".into())
        );
        // A comment inside a directive continues it onto the next line.
        assert_eq!(text("#define X 1 /*\n*/ 2\nX"), Ok("1 2".into()));
        // cpp reports a comment the file ends in and keeps what came
        // before; Rayshade renders that.
        assert_eq!(text("ok\n /* never closed"), Ok("ok".into()));
        // A line joined by a backslash keeps the place of each part.
        assert_eq!(
            scene("sphere 1 0 \\\n 0 oops", &[], &none()).unwrap_err(),
            "s/main.ray:2:4: expected 3 numbers for the sphere's center, found 'oops'"
        );
    }

    #[test]
    fn errors_stay_in_file_order() {
        // The parse error on line 1 is reported, not the directive error far below it.
        let main = format!("sphere x\n{}#frobnicate\n", "sphere 1 0 0 0\n".repeat(10));
        assert_eq!(
            scene(&main, &[], &none()).unwrap_err(),
            "s/main.ray:1:8: unknown surface 'x'"
        );
    }

    #[test]
    fn end_of_file_is_located_after_the_main_file() {
        let files = [("s/a.h", "\n\n\n\n\n")];
        assert_eq!(
            scene("#include \"a.h\"\n  ", &files, &none()).unwrap_err(),
            "s/main.ray:2:3: no objects in scene"
        );
    }

    // ----- nothing panics or hangs -----

    const DIRECTIVE_SOUP: &[&str] = &[
        "#define A 1",
        "#define A A A",
        "#define F(x) F(x) x x",
        "#define G(a,b) b a G",
        "#define E",
        "#undef A",
        "#undef F",
        "#if A",
        "#if F(1) > 0",
        "#if defined(A) && 1/A",
        "#ifdef A",
        "#ifndef B",
        "#elif 1",
        "#elif A",
        "#else",
        "#endif",
        "#include \"x.h\"",
        "#include \"y.h\"",
        "#include <z.h>",
        "#include",
        "#line 5",
        "#pragma x",
        "#foo",
        "#",
        "A",
        "F(",
        "F(1)",
        "G(A, F)",
        "G(",
        ")",
        ",",
        "(",
        "sphere 1 0 0 0",
        "sphere A 0 0 0",
        "/*",
        "*/",
        "//",
        "\\",
        "\"",
        "'",
        "E",
        "B",
        "#define B F(B)",
    ];

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn random_directive_soups_never_panic_or_hang(
            main in proptest::collection::vec(proptest::sample::select(DIRECTIVE_SOUP), 0..40),
            x in proptest::collection::vec(proptest::sample::select(DIRECTIVE_SOUP), 0..15),
            y in proptest::collection::vec(proptest::sample::select(DIRECTIVE_SOUP), 0..15),
            joiners in proptest::collection::vec(proptest::sample::select(&["\n", " ", "\\\n"][..]), 40),
        ) {
            let join = |lines: &[&str]| {
                lines.iter().zip(joiners.iter().cycle()).map(|(l, j)| format!("{l}{j}")).collect::<String>()
            };
            let (main, x, y) = (join(&main), join(&x), join(&y));
            let files = [("s/x.h", x.as_str()), ("s/y.h", y.as_str()), ("s/z.h", "#include \"x.h\"")];
            if let Err(e) = scene(&main, &files, &none()) {
                prop_assert!(!e.contains('\n'), "{}", e);
                // A `#line N "NAME"` of the soup renames the file (as cpp
                // does): then the message names NAME instead.
                prop_assert!(e.starts_with("s/") || main.contains("#line"), "{}", e);
            }
        }

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            let _ = scene(&text, &[], &none());
        }
    }
}
