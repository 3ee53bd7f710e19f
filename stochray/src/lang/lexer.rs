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

use super::token::{PlainTriangles, Token, TokenKind, TokenSource};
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
        self.location_at(self.line, self.column)
    }

    fn location_at(&self, line: u32, column: u32) -> SourceLocation {
        SourceLocation {
            file: self.file.clone(),
            line,
            column,
        }
    }

    /// Skips white space and comments.
    fn skip_blanks(&mut self) -> Result<()> {
        loop {
            match self.byte(0) {
                Some(b'\n') => {
                    self.pos += 1;
                    self.line = self.line.saturating_add(1);
                    self.column = 1;
                }
                Some(b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c') => self.bump_ascii(1),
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
    fn scan_number(&mut self, line: u32, column: u32) -> Result<TokenKind> {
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
        let parsed = match parse_short_decimal(text.as_bytes()) {
            Some(value) => Ok(value),
            None => text.parse::<f64>(),
        };
        // Any magnitude is read, as Rayshade reads it (in double; past
        // double's range, infinite): the parser decides what a number past
        // f32's range means where it stands (`Parser::check_finite`).
        match parsed {
            Ok(value) => {
                self.bump_ascii(end - start);
                Ok(TokenKind::Number(value))
            }
            Err(_) => {
                let shown = if text.len() > 40 { &text[..40] } else { text };
                Err(Error::scene(
                    &self.location_at(line, column),
                    format!("number {shown} is out of range"),
                ))
            }
        }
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

impl Lexer {
    /// The next token's kind and its line and column in this lexer's text:
    /// [`TokenSource::next_token`] without building a location, for the
    /// preprocessor, which maps the place back to the source itself.
    pub fn next_kind(&mut self) -> Result<(TokenKind, u32, u32)> {
        self.skip_blanks()?;
        let (line, column) = (self.line, self.column);
        let Some(b) = self.byte(0) else {
            return Ok((TokenKind::Eof, line, column));
        };
        let next_is_digit = self.byte(1).is_some_and(|d| d.is_ascii_digit());
        if b.is_ascii_digit() || (b == b'.' && next_is_digit) {
            return Ok((self.scan_number(line, column)?, line, column));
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
                return Ok((kind, line, column));
            }
            if b == b'/' && self.byte(1) == Some(b'/') {
                return Err(Error::scene(
                    &self.location(),
                    "'//' does not start a comment in Rayshade; use /* ... */",
                ));
            }
        }
        let c = self.bump().expect("a byte is there, so a character is");
        Ok((TokenKind::Symbol(c), line, column))
    }
}

impl Lexer {
    /// The value of the next number literal, after white space and (if
    /// `signed`) a `+` or `-` with white space after it, consumed; `None`
    /// with nothing consumed if anything else comes first (a comment, a
    /// word, a literal out of range, the end of the text). What
    /// [`Lexer::next_kind`] would read as the sign and number tokens, read
    /// straight from the bytes: no token and no place is made, so lists of
    /// numbers (a million triangles' vertices) go at the speed of the text.
    pub fn plain_number(&mut self, signed: bool) -> Option<f64> {
        let bytes = self.source.as_bytes();
        let (mut at, mut line, mut line_start) = (self.pos, self.line, None);
        let mut skip_white = |at: &mut usize, line: &mut u32| loop {
            match bytes.get(*at) {
                Some(b'\n') => {
                    *line = line.saturating_add(1);
                    line_start = Some(*at + 1);
                }
                Some(b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c') => {}
                _ => return,
            }
            *at += 1;
        };
        skip_white(&mut at, &mut line);
        let mut sign = 1.0;
        if signed && matches!(bytes.get(at), Some(b'-' | b'+')) {
            if bytes[at] == b'-' {
                sign = -1.0;
            }
            at += 1;
            skip_white(&mut at, &mut line);
        }
        let (value, end) = literal_value(bytes, at)?;
        // Every byte passed is ASCII: columns are bytes.
        self.column = match line_start {
            Some(line_start) => 1 + (end - line_start) as u32,
            None => self.column.saturating_add((end - self.pos) as u32),
        };
        self.line = line;
        self.pos = end;
        Some(sign * value)
    }

    /// [`TokenSource::plain_triangles`] over this text; `locate` gives the
    /// source place of one of its lines and columns.
    pub fn plain_triangles(
        &mut self,
        run: &mut PlainTriangles,
        from: &SourceLocation,
        mut locate: impl FnMut(u32, u32) -> SourceLocation,
    ) -> Option<SourceLocation> {
        let bytes = self.source.as_bytes();
        let (mut at, mut line, mut place) = (self.pos, self.line, from.clone());
        let mut column_after = None;
        while let Some((numbers, end)) =
            plain_triangle_rest(bytes, at, run.surface.as_bytes(), run.numbers)
        {
            // The next line must start another triangle: then nothing (a
            // transform, a texture, more numbers) belongs to this one.
            let next_line = end + 1;
            let mut word = next_line;
            while matches!(bytes.get(word), Some(b' ' | b'\t')) {
                word += 1;
            }
            if !(bytes[word..].starts_with(b"triangle")
                && matches!(bytes.get(word + 8), Some(b' ' | b'\t')))
            {
                break;
            }
            run.text.extend_from_slice(&bytes[numbers..=end]);
            run.places.push(place.line, place.column);
            // Blanks are ASCII: columns are bytes.
            let column = (word - next_line) as u32 + 1;
            line = line.saturating_add(1);
            place = locate(line, column);
            at = word + 8;
            column_after = Some(column + 8);
            if &*place.file != run.file {
                break;
            }
        }
        self.column = column_after?;
        self.pos = at;
        self.line = line;
        Some(place)
    }
}

/// The rest of a plain triangle statement after its `triangle` word at
/// `at` (see [`PlainTriangles`]): blanks, `surface`, then `count` literals
/// of at most 15 digits, no exponent, each after blanks and with an optional
/// sign, then blanks and a line break. Gives where the numbers start and
/// where the line break is.
fn plain_triangle_rest(
    bytes: &[u8],
    at: usize,
    surface: &[u8],
    count: usize,
) -> Option<(usize, usize)> {
    let blank_at = |i: usize| matches!(bytes.get(i), Some(b' ' | b'\t'));
    let digit_at = |i: usize| bytes.get(i).is_some_and(u8::is_ascii_digit);
    let mut i = at;
    let skip_blanks = |i: &mut usize| {
        if !blank_at(*i) {
            return false;
        }
        while blank_at(*i) {
            *i += 1;
        }
        true
    };
    if !skip_blanks(&mut i) || !bytes[i..].starts_with(surface) {
        return None;
    }
    i += surface.len();
    let numbers = i;
    for _ in 0..count {
        if !skip_blanks(&mut i) {
            return None;
        }
        if matches!(bytes.get(i), Some(b'-' | b'+')) {
            i += 1;
        }
        let mut digits = 0;
        while digit_at(i) {
            i += 1;
            digits += 1;
        }
        if bytes.get(i) == Some(&b'.') {
            i += 1;
            while digit_at(i) {
                i += 1;
                digits += 1;
            }
        }
        if !(1..=15).contains(&digits) {
            return None;
        }
    }
    while blank_at(i) {
        i += 1;
    }
    (bytes.get(i) == Some(&b'\n')).then_some((numbers, i))
}

/// The numbers of plain triangle statements as [`Lexer::plain_triangles`]
/// gathered them, `count` a line, handed to `each` line by line: the values
/// the tokens (or [`Lexer::plain_number`]) read.
pub(super) fn plain_triangle_numbers(text: &[u8], count: usize, mut each: impl FnMut(&[f32])) {
    let mut values = [0f32; 18];
    let mut i = 0;
    while i < text.len() {
        for value in &mut values[..count] {
            while matches!(text[i], b' ' | b'\t') {
                i += 1;
            }
            let sign = match text[i] {
                b'-' => -1.0,
                _ => 1.0,
            };
            i += matches!(text[i], b'-' | b'+') as usize;
            let (magnitude, end) =
                literal_value(text, i).expect("a literal checked by plain_triangle_rest");
            *value = (sign * magnitude) as f32;
            i = end;
        }
        while text[i] != b'\n' {
            i += 1;
        }
        i += 1;
        each(&values[..count]);
    }
}

impl TokenSource for Lexer {
    fn next_token(&mut self) -> Result<Token> {
        let (kind, line, column) = self.next_kind()?;
        Ok(Token {
            kind,
            location: self.location_at(line, column),
        })
    }

    fn plain_number(&mut self, signed: bool) -> Option<f64> {
        Lexer::plain_number(self, signed)
    }

    fn plain_triangles(
        &mut self,
        run: &mut PlainTriangles,
        from: &SourceLocation,
    ) -> Option<SourceLocation> {
        let file = self.file.clone();
        Lexer::plain_triangles(self, run, from, |line, column| SourceLocation {
            file: file.clone(),
            line,
            column,
        })
    }
}

/// The value of the unsigned number literal at `start` and the offset just
/// past it, as [`Lexer::next_kind`] reads it; `None` if no literal starts
/// there or its value is out of f32's range (`next_kind` reports that).
fn literal_value(bytes: &[u8], start: usize) -> Option<(f64, usize)> {
    let digit_at = |i: usize| bytes.get(i).is_some_and(u8::is_ascii_digit);
    if !(digit_at(start) || (bytes.get(start) == Some(&b'.') && digit_at(start + 1))) {
        return None;
    }
    // The digits are gathered as they are passed: most literals of a
    // long list are short decimals, whose value is then one division
    // (as in `parse_short_decimal`).
    let (mut end, mut mantissa, mut digits) = (start, 0u64, 0u32);
    let mut gather = |end: &mut usize| {
        while let Some(&b) = bytes.get(*end).filter(|b| b.is_ascii_digit()) {
            mantissa = mantissa.wrapping_mul(10).wrapping_add((b - b'0') as u64);
            digits += 1;
            *end += 1;
        }
    };
    gather(&mut end);
    let integer_end = end;
    let mut fraction_digits = 0;
    if bytes.get(end) == Some(&b'.') {
        end += 1;
        gather(&mut end);
        fraction_digits = end - integer_end - 1;
    }
    let mut short = digits <= 15 && fraction_digits <= 22;
    if matches!(bytes.get(end), Some(b'e' | b'E')) {
        let digits_from = end + 1 + matches!(bytes.get(end + 1), Some(b'+' | b'-')) as usize;
        if digit_at(digits_from) {
            end = digits_from;
            while digit_at(end) {
                end += 1;
            }
            short = false;
        }
    }
    let value = if short {
        // At most 15 digits: below 2^53, exact in f64.
        mantissa as f64 / POWERS_OF_TEN[fraction_digits]
    } else {
        let text = &bytes[start..end];
        match parse_short_decimal(text) {
            Some(value) => value,
            None => std::str::from_utf8(text).ok()?.parse::<f64>().ok()?,
        }
    };
    if !(value.is_finite() && value <= f32::MAX as f64) {
        return None;
    }
    Some((value, end))
}

/// The powers of ten that f64 holds exactly.
const POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The value of a decimal literal (digits, an optional `.` and digits, an
/// optional exponent) when it is exactly the quotient or product of two
/// integers that f64 holds exactly: at most 2^53 as digits without the point,
/// times a power of ten up to 10^22. One correctly rounded division or
/// multiplication then gives the correctly rounded value, the same as
/// `str::parse` (Clinger's fast path, "How to read floating point numbers
/// accurately", PLDI 1990); `None` for anything else, which `str::parse` reads.
fn parse_short_decimal(text: &[u8]) -> Option<f64> {
    let mut digits: u64 = 0;
    let mut scale: i32 = 0;
    let mut i = 0;
    let mut in_fraction = false;
    while let Some(&b) = text.get(i) {
        match b {
            b'0'..=b'9' => {
                digits = digits.checked_mul(10)?.checked_add((b - b'0') as u64)?;
                if in_fraction {
                    scale -= 1;
                }
            }
            b'.' if !in_fraction => in_fraction = true,
            b'e' | b'E' => break,
            _ => return None,
        }
        i += 1;
    }
    if let Some(b'e' | b'E') = text.get(i) {
        let (negative, from) = match text.get(i + 1) {
            Some(b'-') => (true, i + 2),
            Some(b'+') => (false, i + 2),
            _ => (false, i + 1),
        };
        let exponent_digits = text.get(from..)?;
        if exponent_digits.is_empty() || exponent_digits.len() > 4 {
            return None;
        }
        let mut exponent: i32 = 0;
        for &b in exponent_digits {
            if !b.is_ascii_digit() {
                return None;
            }
            exponent = exponent * 10 + (b - b'0') as i32;
        }
        scale += if negative { -exponent } else { exponent };
    }
    if digits > 1 << 53 {
        return None;
    }
    let mantissa = digits as f64;
    match scale {
        0 => Some(mantissa),
        1..=22 => Some(mantissa * POWERS_OF_TEN[scale as usize]),
        -22..=-1 => Some(mantissa / POWERS_OF_TEN[(-scale) as usize]),
        _ => None,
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
    fn numbers_past_f32_are_read_as_rayshade_reads_them() {
        // In double, as Rayshade's `atof`; past double's range, infinite.
        assert_eq!(kinds("1e39"), vec![Number(1e39)]);
        assert_eq!(kinds("1e300 1e-320"), vec![Number(1e300), Number(1e-320)]);
        assert_eq!(kinds("1e99999"), vec![Number(f64::INFINITY)]);
        assert_eq!(kinds(&"9".repeat(400)), vec![Number(f64::INFINITY)]);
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

    /// What `plain_number` reads, the tokens read it as: the same value (a
    /// sign folded in) and the lexer left at the same place; where it
    /// declines, nothing is consumed.
    #[test]
    fn plain_numbers_read_as_the_tokens_read() {
        let pieces = [
            "0",
            "007",
            "1.5",
            ".25",
            "5.",
            "1e-3",
            "2E+2",
            "1.e2",
            "123456789012345",
            "1234567890123456",
            "0.1234567890123456789",
            "1e39",
            "3x",
            "1e",
            "-",
            "+",
            "- ",
            "\n",
            " ",
            "\t",
            "/* c */",
            "-(",
            "a",
            ".",
            "..5",
            "9007199254740993",
            "1.0000000000000000000001",
        ];
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..20_000 {
            let text: String = (0..4)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    pieces[(state % pieces.len() as u64) as usize]
                })
                .collect();
            for signed in [false, true] {
                let mut fast = Lexer::new(text.clone(), Arc::from("t.ray"));
                let mut slow = Lexer::new(text.clone(), Arc::from("t.ray"));
                let Some(value) = fast.plain_number(signed) else {
                    assert_eq!((fast.pos, fast.line, fast.column), (0, 1, 1), "{text:?}");
                    continue;
                };
                let mut kind = slow.next_kind().unwrap().0;
                let mut sign = 1.0;
                if signed && matches!(kind, Symbol('-' | '+')) {
                    if kind == Symbol('-') {
                        sign = -1.0;
                    }
                    kind = slow.next_kind().unwrap().0;
                }
                let Number(expected) = kind else {
                    panic!("{text:?}: {kind:?}");
                };
                assert_eq!(value.to_bits(), (sign * expected).to_bits(), "{text:?}");
                assert_eq!(
                    (fast.pos, fast.line, fast.column),
                    (slow.pos, slow.line, slow.column),
                    "{text:?}"
                );
            }
        }
    }

    /// The fast path must give `str::parse`'s correctly rounded value for
    /// every literal it accepts: a deterministic sweep over digit counts,
    /// points and exponents, and the edges of the exact range.
    #[test]
    fn short_decimals_read_as_str_parse_reads_them() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut accepted = 0;
        let mut literals: Vec<String> = [
            "9007199254740992",
            "9007199254740993",
            "1e22",
            "1e23",
            "0.1",
            "1.e2",
            ".5",
            "007",
            "3.14159265358979",
            "1e-22",
            "123456789012345678901234567890",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for _ in 0..200_000 {
            let digits = 1 + next() % 19;
            let mut text: String = (0..digits)
                .map(|_| char::from(b'0' + (next() % 10) as u8))
                .collect();
            let point = next() % (digits + 2);
            if point <= digits {
                text.insert(point as usize, '.');
            }
            if next() % 3 == 0 {
                let sign = ["", "-", "+"][(next() % 3) as usize];
                text.push_str(&format!("e{sign}{}", next() % 30));
            }
            if text == "." || text.starts_with(".e") {
                continue;
            }
            literals.push(text);
        }
        for text in &literals {
            if let Some(value) = parse_short_decimal(text.as_bytes()) {
                accepted += 1;
                let expected: f64 = text.parse().unwrap();
                assert_eq!(value.to_bits(), expected.to_bits(), "{text}");
            }
        }
        // Most literals of a scene file take the fast path.
        assert!(
            accepted > literals.len() / 2,
            "{accepted} of {}",
            literals.len()
        );
        assert_eq!(parse_short_decimal(b"9007199254740993"), None);
        assert_eq!(parse_short_decimal(b"1e23"), None);
    }
}
