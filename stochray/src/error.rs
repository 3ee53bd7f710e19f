//! Errors as values. Every error a user can cause carries the place in the input
//! that caused it, and prints as one line: `scene.ray:12:7: unknown surface 'chrom'`.

use std::fmt;
use std::sync::Arc;

/// A position in a scene file: 1-based line and column (columns count characters).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct SourceLocation {
    pub file: Arc<str>,
    pub line: u32,
    pub column: u32,
}

impl SourceLocation {
    pub fn new(file: impl Into<Arc<str>>, line: u32, column: u32) -> SourceLocation {
        SourceLocation {
            file: file.into(),
            line,
            column,
        }
    }

    /// Where a scene built in code says something: no file, line 0.
    pub fn in_code() -> SourceLocation {
        SourceLocation::new("<code>", 0, 0)
    }
}

impl fmt::Display for SourceLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", printable(&self.file), self.line, self.column)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad scene input, at a place in a scene file.
    #[error("{location}: {}", printable(.message))]
    Scene {
        location: SourceLocation,
        message: String,
    },
    /// A file that could not be read or written, with no place in a scene to blame.
    #[error("{}: {}", printable(.path), printable(.message))]
    File { path: String, message: String },
    /// An input file (the scene itself) that could not be read: bad input, not a failure.
    #[error("{}: {}", printable(.path), printable(.message))]
    Input { path: String, message: String },
    /// Options that do not make sense together, or out of range.
    #[error("{}", printable(.0))]
    Usage(String),
}

impl Error {
    pub fn scene(location: &SourceLocation, message: impl Into<String>) -> Error {
        Error::Scene {
            location: location.clone(),
            message: message.into(),
        }
    }

    pub fn file(path: impl fmt::Display, message: impl fmt::Display) -> Error {
        Error::File {
            path: path.to_string(),
            message: message.to_string(),
        }
    }

    /// True for errors caused by the input or the command line (exit code 2),
    /// as opposed to a failure while rendering or writing (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::Scene { .. } | Error::Input { .. } | Error::Usage(_)
        )
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A problem that does not stop the render (a degenerate triangle that is
/// dropped, a texture option that has no effect), reported with its place.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    pub location: SourceLocation,
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: warning: {}",
            self.location,
            printable(&self.message)
        )
    }
}

/// The most characters of one part of a message (a file name, the text
/// after the place) that are printed.
const MAX_PRINTED_CHARS: usize = 400;

/// `text` as one line of bounded length, whatever the input put in it: file
/// names and quoted tokens come from the user, and a 50 MB identifier or a
/// file name with a line break must not make a message of 50 MB or of two
/// lines. Control characters are escaped (`\n`, `\u{1b}`); beyond
/// [`MAX_PRINTED_CHARS`] the text is cut and ends in "...".
pub fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    let plain = text.len() <= MAX_PRINTED_CHARS && !text.chars().any(char::is_control);
    if plain {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::new();
    for (count, c) in text.chars().enumerate() {
        if count == MAX_PRINTED_CHARS {
            out.push_str("...");
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_stay_one_bounded_line() {
        let long = "x".repeat(1_000_000);
        let error = Error::scene(
            &SourceLocation::new("a\nb.ray", 2, 3),
            format!("unknown keyword '{long}'"),
        );
        let text = error.to_string();
        assert!(
            text.starts_with("a\\nb.ray:2:3: unknown keyword 'xxx"),
            "{text}"
        );
        assert!(text.ends_with("..."), "{text}");
        assert!(
            text.chars().count() < 2 * MAX_PRINTED_CHARS,
            "{}",
            text.len()
        );
        assert!(!text.contains('\n'));
        let usage = Error::Usage("bad\u{1b}[2Jname".into()).to_string();
        assert_eq!(usage, "bad\\u{1b}[2Jname");
        assert_eq!(printable("plain text"), "plain text");
    }
}
