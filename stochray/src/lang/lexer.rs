//! Text → tokens, following Rayshade 4.0's `lex.l`:
//!
//! - white space is blank, tab, newline (and, for DOS files, CR, FF, VT);
//! - `/* ... */` comments; `//` is not a comment in Rayshade's lexer, so it is
//!   reported as an error rather than silently half-understood;
//! - numbers are `{digit}+`, `{digit}+.{digit}*[exp]`, `{digit}*.{digit}+[exp]`,
//!   `{digit}+{exp}`, unsigned;
//! - words are a letter followed by letters, digits, `.`, `_` or `-`
//!   (so `my-surf` and `brick.ppm` are single words); stochray also lets a
//!   word start with `_`, which in Rayshade is an error;
//! - file names are words joined by `/`, optionally led by `/` or `//` and by
//!   `./` or `../` components;
//! - anything else is a one-character symbol.
//!
//! Lines and columns are 1-based; columns count characters (a tab or an `é`
//! is one column).

use std::sync::Arc;

use super::token::{Token, TokenKind, TokenSource};
use crate::error::{Error, Result, SourceLocation};

pub struct Lexer {
    source: String,
    /// Byte offset of the next character.
    pos: usize,
    line: u32,
    column: u32,
    file: Arc<str>,
}

impl Lexer {
    /// The lexer owns its text, so a preprocessor can hold lexers of several
    /// files at once.
    pub fn new(source: impl Into<String>, file: Arc<str>) -> Lexer {
        Lexer {
            source: source.into(),
            pos: 0,
            line: 1,
            column: 1,
            file,
        }
    }

    /// The byte `ahead` bytes on. Every character of the syntax is ASCII, so
    /// looking at bytes is enough; a byte of a multibyte character never
    /// equals an ASCII one.
    fn byte(&self, ahead: usize) -> Option<u8> {
        self.source.as_bytes().get(self.pos + ahead).copied()
    }

    fn byte_at(&self, index: usize) -> Option<u8> {
        self.source.as_bytes().get(index).copied()
    }

    /// Consumes one whole character.
    fn bump(&mut self) -> Option<char> {
        let c = self.source[self.pos..].chars().next()?;
        self.pos += c.len_utf8();
        if c == '\n' {
            self.line = self.line.saturating_add(1);
            self.column = 1;
        } else {
            self.column = self.column.saturating_add(1);
        }
        Some(c)
    }

    /// Consumes `n` bytes of ASCII text.
    fn bump_ascii(&mut self, n: usize) {
        self.pos += n;
        self.column = self.column.saturating_add(n as u32);
    }

    fn location(&self) -> SourceLocation {
        SourceLocation {
            file: self.file.clone(),
            line: self.line,
            column: self.column,
        }
    }

    /// Skips white space and comments.
    fn skip_blanks(&mut self) -> Result<()> {
        loop {
            match self.byte(0) {
                Some(b' ' | b'\t' | b'\n' | b'\r' | b'\x0b' | b'\x0c') => {
                    self.bump();
                }
                Some(b'/') if self.byte(1) == Some(b'*') => {
                    let start = self.location();
                    self.bump_ascii(2);
                    loop {
                        match self.bump() {
                            Some('*') if self.byte(0) == Some(b'/') => {
                                self.bump_ascii(1);
                                break;
                            }
                            Some(_) => {}
                            None => return Err(Error::scene(&start, "unterminated comment")),
                        }
                    }
                }
                _ => return Ok(()),
            }
        }
    }

    /// Scans a number starting at the current position, which is a digit or a
    /// `.` followed by a digit.
    fn scan_number(&mut self, location: SourceLocation) -> Result<Token> {
        let start = self.pos;
        let digit_at =
            |lexer: &Lexer, i: usize| lexer.byte_at(i).is_some_and(|b| b.is_ascii_digit());
        let mut end = start;
        while digit_at(self, end) {
            end += 1;
        }
        if self.byte_at(end) == Some(b'.') {
            end += 1;
            while digit_at(self, end) {
                end += 1;
            }
        }
        // An exponent only counts when digits follow: `1e` is `1` then the word `e`.
        if matches!(self.byte_at(end), Some(b'e' | b'E')) {
            let digits_from = if matches!(self.byte_at(end + 1), Some(b'+' | b'-')) {
                end + 2
            } else {
                end + 1
            };
            if digit_at(self, digits_from) {
                end = digits_from;
                while digit_at(self, end) {
                    end += 1;
                }
            }
        }
        let text = &self.source[start..end];
        let parsed = text.parse::<f64>();
        let error = || {
            let shown = if text.len() > 40 { &text[..40] } else { text };
            Error::scene(&location, format!("number {shown} is out of range"))
        };
        let token = match parsed {
            Ok(value) if value.is_finite() && value <= f32::MAX as f64 => Token {
                kind: TokenKind::Number(value),
                location: location.clone(),
            },
            _ => return Err(error()),
        };
        self.bump_ascii(end - start);
        Ok(token)
    }

    /// Length in bytes of the Rayshade `{string}` starting at byte `at`, 0 if
    /// none starts there.
    fn word_length_at(&self, at: usize) -> usize {
        match self.byte_at(at) {
            Some(b) if b.is_ascii_alphabetic() || b == b'_' => {}
            _ => return 0,
        }
        let mut end = at + 1;
        while self
            .byte_at(end)
            .is_some_and(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
        {
            end += 1;
        }
        end - at
    }

    /// Longest word or file name starting at the current position, as
    /// `(length in bytes, has_slash)`; `None` if neither starts here.
    fn scan_word_or_path(&self) -> Option<(usize, bool)> {
        let start = self.pos;
        let mut i = start;
        let mut leading_slashes = 0;
        while leading_slashes < 2 && self.byte_at(i) == Some(b'/') {
            i += 1;
            leading_slashes += 1;
        }
        // A file name ends with a word; `./` and `../` may only lead into one.
        let mut longest = None;
        loop {
            let word = self.word_length_at(i);
            if word > 0 {
                longest = Some(i + word);
                if self.byte_at(i + word) == Some(b'/') {
                    i += word + 1;
                    continue;
                }
                break;
            }
            let dots = match (self.byte_at(i), self.byte_at(i + 1), self.byte_at(i + 2)) {
                (Some(b'.'), Some(b'.'), Some(b'/')) => 3,
                (Some(b'.'), Some(b'/'), _) => 2,
                _ => 0,
            };
            if dots == 0 {
                break;
            }
            i += dots;
        }
        let end = longest?;
        let has_slash = self.source.as_bytes()[start..end].contains(&b'/');
        Some((end - start, has_slash))
    }
}

impl TokenSource for Lexer {
    fn next_token(&mut self) -> Result<Token> {
        self.skip_blanks()?;
        let location = self.location();
        let Some(b) = self.byte(0) else {
            return Ok(Token {
                kind: TokenKind::Eof,
                location,
            });
        };
        let next_is_digit = self.byte(1).is_some_and(|d| d.is_ascii_digit());
        if b.is_ascii_digit() || (b == b'.' && next_is_digit) {
            return self.scan_number(location);
        }
        if b.is_ascii_alphabetic() || matches!(b, b'_' | b'/' | b'.') {
            if let Some((length, has_slash)) = self.scan_word_or_path() {
                let text = self.source[self.pos..self.pos + length].to_string();
                self.bump_ascii(length);
                let kind = if has_slash {
                    TokenKind::Path(text)
                } else {
                    TokenKind::Word(text)
                };
                return Ok(Token { kind, location });
            }
            if b == b'/' && self.byte(1) == Some(b'/') {
                return Err(Error::scene(
                    &location,
                    "'//' does not start a comment in Rayshade; use /* ... */",
                ));
            }
        }
        let c = self.bump().expect("a byte is there, so a character is");
        Ok(Token {
            kind: TokenKind::Symbol(c),
            location,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lex(source: &str) -> Result<Vec<Token>> {
        let mut lexer = Lexer::new(source, Arc::from("t.ray"));
        let mut tokens = Vec::new();
        loop {
            let token = lexer.next_token()?;
            if token.kind == TokenKind::Eof {
                return Ok(tokens);
            }
            tokens.push(token);
        }
    }

    fn kinds(source: &str) -> Vec<TokenKind> {
        lex(source).unwrap().into_iter().map(|t| t.kind).collect()
    }

    fn word(w: &str) -> TokenKind {
        TokenKind::Word(w.to_string())
    }

    fn path(p: &str) -> TokenKind {
        TokenKind::Path(p.to_string())
    }

    use TokenKind::{Number, Symbol};

    #[test]
    fn numbers_in_every_rayshade_form() {
        assert_eq!(
            kinds("1 1.5 .5 5. 1e-3 2E+2 1.e2 007"),
            vec![
                Number(1.0),
                Number(1.5),
                Number(0.5),
                Number(5.0),
                Number(0.001),
                Number(200.0),
                Number(100.0),
                Number(7.0)
            ]
        );
    }

    #[test]
    fn signs_are_separate_symbols() {
        assert_eq!(
            kinds("-2 +3 - 4"),
            vec![
                Symbol('-'),
                Number(2.0),
                Symbol('+'),
                Number(3.0),
                Symbol('-'),
                Number(4.0)
            ]
        );
    }

    #[test]
    fn an_exponent_needs_digits() {
        assert_eq!(kinds("1e"), vec![Number(1.0), word("e")]);
        assert_eq!(
            kinds("1e+x"),
            vec![Number(1.0), word("e"), Symbol('+'), word("x")]
        );
        assert_eq!(kinds("2x"), vec![Number(2.0), word("x")]);
    }

    #[test]
    fn a_number_too_large_for_f32_is_an_error() {
        let err = lex("sphere 1e39").unwrap_err().to_string();
        assert_eq!(err, "t.ray:1:8: number 1e39 is out of range");
        assert!(lex("1e99999").is_err());
        assert!(lex(&"9".repeat(400)).is_err());
    }

    #[test]
    fn words_take_dots_underscores_and_dashes() {
        assert_eq!(
            kinds("my-surf brick.ppm a_b2 _x"),
            vec![word("my-surf"), word("brick.ppm"), word("a_b2"), word("_x")]
        );
        // A dash after a number is a minus sign, not part of a word.
        assert_eq!(kinds("0-1"), vec![Number(0.0), Symbol('-'), Number(1.0)]);
    }

    #[test]
    fn file_names_with_slashes() {
        assert_eq!(
            kinds("maps/brick.ppm ../tex/a.ppm ./a /abs/b //net/c a/b/ x"),
            vec![
                path("maps/brick.ppm"),
                path("../tex/a.ppm"),
                path("./a"),
                path("/abs/b"),
                path("//net/c"),
                path("a/b"),
                Symbol('/'),
                word("x")
            ]
        );
        // A file name must end with a word.
        assert_eq!(kinds("a/1"), vec![word("a"), Symbol('/'), Number(1.0)]);
    }

    #[test]
    fn comments_are_skipped_even_right_after_a_word() {
        assert_eq!(
            kinds("a/* x */b /* multi\nline ** */ 1/**/2"),
            vec![word("a"), word("b"), Number(1.0), Number(2.0)]
        );
    }

    #[test]
    fn unterminated_comment_points_at_its_start() {
        let err = lex("sphere\n  /* oops").unwrap_err().to_string();
        assert_eq!(err, "t.ray:2:3: unterminated comment");
    }

    #[test]
    fn double_slash_is_not_a_comment() {
        let err = lex("eyep 0 0 0 // camera").unwrap_err().to_string();
        assert!(err.starts_with("t.ray:1:12: '//'"), "{err}");
    }

    #[test]
    fn other_characters_are_symbols() {
        assert_eq!(
            kinds("( ) , # é"),
            vec![
                Symbol('('),
                Symbol(')'),
                Symbol(','),
                Symbol('#'),
                Symbol('é')
            ]
        );
    }

    #[test]
    fn columns_count_characters_after_tabs_and_multibyte_text() {
        let tokens = lex("a\tb\n/* é€ */ c\r\n  d").unwrap();
        let places: Vec<(u32, u32)> = tokens
            .iter()
            .map(|t| (t.location.line, t.location.column))
            .collect();
        // 'b' follows one tab: column 3. "/* é€ */ " is 9 characters: 'c' at 10.
        assert_eq!(places, vec![(1, 1), (1, 3), (2, 10), (3, 3)]);
    }

    #[test]
    fn eof_repeats_and_is_located_after_the_text() {
        let mut lexer = Lexer::new("x\n", Arc::from("t.ray"));
        lexer.next_token().unwrap();
        for _ in 0..3 {
            let token = lexer.next_token().unwrap();
            assert_eq!(token.kind, TokenKind::Eof);
            assert_eq!((token.location.line, token.location.column), (2, 1));
        }
    }
}
