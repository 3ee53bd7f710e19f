//! Rayshade colour maps (`ColormapRead` in `textaux.c`): a text file of up to
//! 256 lines `R G B`, integers (0–255 by intent, not clamped), entry i on line
//! i + 1. Lines past 256 are ignored and missing entries are black, as in
//! Rayshade; anything after the third number of a line is ignored. `marble`
//! and `fbm` index the map by their value in [0, 1].

use std::path::Path;

use crate::error::{Error, Result, SourceLocation};
use crate::math::Color;

/// The largest colour map file read.
const MAX_MAP_FILE_BYTES: u64 = 1 << 20;

pub const COLORMAP_ENTRIES: usize = 256;

#[derive(Clone, Debug, PartialEq)]
pub struct ColorMap {
    entries: Box<[Color; COLORMAP_ENTRIES]>,
}

impl ColorMap {
    /// Parses the text of a map; a bad line is an error at its own line and
    /// column of `file_name`. Each line is read as C's `sscanf("%d %d %d")`
    /// reads it: three integers, each after optional white space, ending at
    /// the first character that cannot continue it (`255 0 0;` and
    /// `1 2 3 # red` are fine, `1.5 0 0` is not: green would start at `.5`).
    pub fn parse(text: &str, file_name: &str) -> Result<ColorMap> {
        let mut entries = Box::new([Color::ZERO; COLORMAP_ENTRIES]);
        for (index, line) in text.lines().take(COLORMAP_ENTRIES).enumerate() {
            let line_number = index as u32 + 1;
            let mut rest = 0;
            let mut channel = [0.0f32; 3];
            for (c, name) in channel.iter_mut().zip(["red", "green", "blue"]) {
                let located =
                    |column: usize| SourceLocation::new(file_name, line_number, column as u32 + 1);
                match scan_integer(line, rest) {
                    Ok((value, end)) => {
                        *c = value as f32 / 255.0;
                        rest = end;
                    }
                    Err(column) if column == line.len() => {
                        return Err(Error::scene(
                            &located(column),
                            format!("bad colour map entry: expected 3 integers (red green blue), missing {name}"),
                        ))
                    }
                    Err(column) => {
                        let found = line[column..].split_whitespace().next().unwrap_or("");
                        return Err(Error::scene(
                            &located(column),
                            format!("bad colour map entry: {name} must be an integer 0-255, found '{found}'"),
                        ));
                    }
                }
            }
            entries[index] = Color::new(channel[0], channel[1], channel[2]);
        }
        Ok(ColorMap { entries })
    }

    /// Reads `path`; an unreadable file is an error message for the caller to
    /// locate at the texture, a malformed one an error inside the file.
    pub fn read(path: &Path) -> std::result::Result<Result<ColorMap>, std::io::Error> {
        // A map has 256 short lines: 1 MiB is far more than any real one, and
        // a device or a huge file named by mistake is refused, not read forever.
        let bytes = crate::image_io::read_input_file(path, MAX_MAP_FILE_BYTES)?;
        // Rayshade reads bytes: a comment in Latin-1 after the numbers is fine.
        let text = String::from_utf8_lossy(&bytes);
        Ok(ColorMap::parse(&text, &path.display().to_string()))
    }

    /// The entry for `value` in [0, 1]: index ⌊255·value⌋, clamped (Rayshade's
    /// `fbm` rule; `marble`'s values never leave the range).
    #[inline]
    pub fn lookup(&self, value: f32) -> Color {
        let index = (255.0 * value).clamp(0.0, 255.0) as usize;
        self.entries[index]
    }

    pub fn entry(&self, index: usize) -> Color {
        self.entries[index]
    }
}

/// C's `%d` from byte `from` of `line`: white space, an optional sign, then
/// digits, up to the first byte that is not one (out-of-range values
/// saturate). The value and the byte after it, or the column where no
/// integer starts.
fn scan_integer(line: &str, from: usize) -> std::result::Result<(i32, usize), usize> {
    let bytes = line.as_bytes();
    let mut at = from;
    while at < bytes.len() && bytes[at].is_ascii_whitespace() {
        at += 1;
    }
    let start = at;
    let negative = bytes.get(at) == Some(&b'-');
    if matches!(bytes.get(at), Some(b'-' | b'+')) {
        at += 1;
    }
    let digits_start = at;
    let mut magnitude: i64 = 0;
    while let Some(digit) = bytes.get(at).filter(|b| b.is_ascii_digit()) {
        magnitude = (magnitude * 10 + i64::from(digit - b'0')).min(1 << 32);
        at += 1;
    }
    if at == digits_start {
        return Err(start);
    }
    let value = if negative { -magnitude } else { magnitude };
    Ok((value.clamp(i32::MIN.into(), i32::MAX.into()) as i32, at))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_device_is_refused_not_read_forever() {
        let err = ColorMap::read(Path::new("/dev/zero")).unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{err}");
    }

    #[test]
    fn a_map_parses_line_by_line() {
        let text = "0 0 0\n255 128 0   trailing comment\n  10 20 30\n";
        let map = ColorMap::parse(text, "m.map").unwrap();
        assert_eq!(map.entry(0), Color::ZERO);
        assert_eq!(map.entry(1), Color::new(1.0, 128.0 / 255.0, 0.0));
        assert_eq!(
            map.entry(2),
            Color::new(10.0 / 255.0, 20.0 / 255.0, 30.0 / 255.0)
        );
        // Missing entries are black.
        assert_eq!(map.entry(255), Color::ZERO);
    }

    #[test]
    fn lookup_indexes_by_value_and_clamps() {
        let text: String = (0..256).map(|i| format!("{i} {} 0\n", 255 - i)).collect();
        let map = ColorMap::parse(&text, "ramp.map").unwrap();
        assert_eq!(map.lookup(0.0), Color::new(0.0, 1.0, 0.0));
        assert_eq!(map.lookup(1.0), Color::new(1.0, 0.0, 0.0));
        assert_eq!(map.lookup(0.5).x, 127.0 / 255.0);
        assert_eq!(map.lookup(-3.0), map.lookup(0.0));
        assert_eq!(map.lookup(7.0), map.lookup(1.0));
        assert_eq!(map.lookup(f32::NAN), map.lookup(0.0));
    }

    #[test]
    fn a_malformed_line_is_a_located_error() {
        let cases = [
            ("0 0 0\n1 2\n", 2, 4, "missing blue"),
            ("0 0 0\n0 0 0\n7 x 9\n", 3, 3, "found 'x'"),
            ("\n", 1, 1, "missing red"),
            (
                "1.5 0 0\n",
                1,
                2,
                "green must be an integer 0-255, found '.5'",
            ),
            ("10,20,30\n", 1, 3, "found ',20,30'"),
        ];
        for (text, line, column, part) in cases {
            match ColorMap::parse(text, "maps/bad.map") {
                Err(Error::Scene { location, message }) => {
                    assert_eq!(location, SourceLocation::new("maps/bad.map", line, column));
                    assert!(message.contains(part), "{message}");
                }
                other => panic!("expected an error for {text:?}, got {other:?}"),
            }
        }
    }

    #[test]
    fn a_line_reads_as_sscanf_reads_three_integers() {
        // What C's sscanf("%d %d %d") takes from each line (Rayshade's
        // ColormapRead): numbers end at the first byte that cannot continue
        // them, and the rest of the line is never looked at.
        let text = "255 0 0;\n1 2 3# red\n\t+4\t-5 6x\n7 8 9 10 11\n1-2-3\n300 0 0\n";
        let map = ColorMap::parse(text, "m.map").unwrap();
        let entry = |i: usize| map.entry(i) * 255.0;
        let close = |a: Color, b: Color| (a - b).abs().max_component() < 1e-4;
        assert!(close(entry(0), Color::new(255.0, 0.0, 0.0)));
        assert!(close(entry(1), Color::new(1.0, 2.0, 3.0)));
        assert!(close(entry(2), Color::new(4.0, -5.0, 6.0)));
        assert!(close(entry(3), Color::new(7.0, 8.0, 9.0)));
        assert!(close(entry(4), Color::new(1.0, -2.0, -3.0)));
        // Not clamped: Rayshade divides by 255 and keeps the result.
        assert!(close(entry(5), Color::new(300.0, 0.0, 0.0)));
        // CR-only line ends make one line, as for fgets: one entry.
        let map = ColorMap::parse("9 9 9\r8 8 8\r", "mac.map").unwrap();
        assert!(close(map.entry(0) * 255.0, Color::splat(9.0)));
        assert_eq!(map.entry(1), Color::ZERO);
    }

    #[test]
    fn lines_after_256_are_ignored() {
        let mut text: String = "1 1 1\n".repeat(256);
        text.push_str("not a colour\n");
        assert!(ColorMap::parse(&text, "long.map").is_ok());
    }
}
