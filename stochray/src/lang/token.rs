//! Tokens of the Rayshade language, each with the place it came from.
//!
//! The parser reads tokens through [`TokenSource`], not from text, so that a
//! preprocessor (`#include`, `#define`, with file and line tracking through
//! includes) can sit between the lexer and the parser without either changing.

use std::fmt;

use crate::error::{Result, SourceLocation, Warning};
use crate::scene::description::TrianglePlaces;

#[derive(Clone, Debug, PartialEq)]
pub enum TokenKind {
    /// An unsigned number (`3`, `.5`, `1e-3`). As in Rayshade's lexer, a sign is
    /// a separate [`TokenKind::Symbol`] token that the parser folds in.
    Number(f64),
    /// Rayshade's `{alpha}({alpha}|{digit}|[._-])*`: a keyword, a surface or
    /// variable name, or a file name without `/`. Keywords are recognised by the
    /// parser, so stochray's extension words stay usable as names.
    Word(String),
    /// A file name with `/` in it (`../maps/brick.ppm`), Rayshade's `tFILENAME`.
    Path(String),
    /// Any other single character: `( ) , + - * / % ^ #` and stray ones.
    Symbol(char),
    /// The end of the input. A source keeps returning it once reached.
    Eof,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub kind: TokenKind,
    /// Where the token's first character is.
    pub location: SourceLocation,
}

impl Token {
    /// The token's text if it is a word.
    pub fn word(&self) -> Option<&str> {
        match &self.kind {
            TokenKind::Word(w) => Some(w),
            _ => None,
        }
    }

    pub fn is_word(&self, text: &str) -> bool {
        self.word() == Some(text)
    }

    pub fn is_symbol(&self, c: char) -> bool {
        self.kind == TokenKind::Symbol(c)
    }

    /// True if a number (Rayshade's `Expr`) can start with this token:
    /// a literal, a sign, or a parenthesised expression.
    pub fn starts_number(&self) -> bool {
        matches!(
            self.kind,
            TokenKind::Number(_) | TokenKind::Symbol('-' | '+' | '(')
        )
    }
}

/// How a token reads in an error message: "found end of file", "found 'box'".
impl fmt::Display for TokenKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TokenKind::Number(v) => write!(f, "number {v}"),
            TokenKind::Word(w) => write!(f, "'{}'", shorten(w)),
            TokenKind::Path(p) => write!(f, "file name '{}'", shorten(p)),
            TokenKind::Symbol(c) if c.is_control() || c.is_whitespace() => {
                write!(f, "character {}", c.escape_unicode())
            }
            TokenKind::Symbol(c) => write!(f, "'{c}'"),
            TokenKind::Eof => f.write_str("end of file"),
        }
    }
}

/// Keeps messages one line long whatever the input.
fn shorten(text: &str) -> String {
    const MAX_CHARS: usize = 40;
    if text.chars().count() <= MAX_CHARS {
        text.to_string()
    } else {
        let head: String = text.chars().take(MAX_CHARS).collect();
        format!("{head}...")
    }
}

/// A stream of tokens: the lexer today, a preprocessor wrapping lexers later.
pub trait TokenSource {
    /// The next token; after the end, [`TokenKind::Eof`] again and again.
    fn next_token(&mut self) -> Result<Token>;

    /// The next number, signed if `signed`, if the next tokens are plain
    /// white space, maybe a sign, and a number literal: consumed and its
    /// value returned without making tokens. `None` (nothing consumed)
    /// whenever [`TokenSource::next_token`] has to look: a source may always
    /// answer `None`.
    fn plain_number(&mut self, _signed: bool) -> Option<f64> {
        None
    }

    /// Plain triangle statements of a run read straight from the text, past
    /// the `triangle` word at `from` that the parser has just read ahead:
    /// see [`PlainTriangles`]. Gives the place of the `triangle` word it
    /// leaves read ahead (the source is just past it, as after `from`), or
    /// `None` with nothing consumed; a source may always answer `None`.
    fn plain_triangles(
        &mut self,
        _run: &mut PlainTriangles,
        _from: &SourceLocation,
    ) -> Option<SourceLocation> {
        None
    }

    /// Problems met so far that did not stop the input (the preprocessor's).
    fn take_warnings(&mut self) -> Vec<Warning> {
        Vec::new()
    }
}

/// The triangles of a long run (one surface, named; normals or not) that a
/// [`TokenSource`] may read without tokens: statements that are one line
/// each, `triangle SURFACE` and 9 (or 18) plain literals, each with an
/// optional sign, separated by blanks, followed by a line that starts with
/// `triangle` again (so no transform or texture follows). Anything else,
/// a comment, an expression, a long literal, a statement spread over lines,
/// is left to the tokens, which then read it as before.
pub struct PlainTriangles<'a> {
    /// The surface's name, as written after `triangle`.
    pub surface: &'a str,
    /// The numbers a statement has: 9, or 18 with normals.
    pub numbers: usize,
    /// The file of the run: a statement of another file ends it.
    pub file: &'a str,
    /// The numbers of each statement read, a line each (`\n`-terminated),
    /// for `lexer::plain_triangle_numbers`.
    pub text: &'a mut Vec<u8>,
    /// Each statement's place, as its `triangle` word's.
    pub places: &'a mut TrianglePlaces,
}
