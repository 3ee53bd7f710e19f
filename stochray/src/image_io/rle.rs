//! Utah Raster Toolkit RLE images: the texture and heightfield format of
//! Rayshade-era scenes.
//!
//! The format (Spencer W. Thomas, "Design of the Utah RLE Format", 1987): a
//! little-endian header, optional background colour, colour map and comments,
//! then a stream of two-byte instructions (`SkipLines`, `SetColor`,
//! `SkipPixels`, `ByteData`, `RunData`, `EOF`; bit 0x40 marks a 16-bit operand)
//! that paint scanlines from the BOTTOM of the picture upward, one channel at a
//! time. Only 8-bit pixels exist in practice; that is all we accept.
//!
//! An alpha channel (header flag 0x4, channel 255) is kept apart
//! ([`decode_with_alpha`]): Rayshade reads it (`ImageRead` with the toolkit)
//! and an image texture uses it as coverage. Colour maps are applied, which
//! Rayshade does not do (its `ImageRead` copies the indices): a deliberate
//! difference, docs/LANGUAGE.md.

use super::read::check_size;
use super::RgbImage;
use crate::math::Color;

/// First two bytes of every RLE file: 0xCC52 stored little-endian.
const MAGIC: [u8; 2] = [0x52, 0xCC];

const FLAG_CLEAR_FIRST: u8 = 0x1;
const FLAG_NO_BACKGROUND: u8 = 0x2;
const FLAG_ALPHA: u8 = 0x4;
const FLAG_COMMENT: u8 = 0x8;

const OP_SKIP_LINES: u8 = 1;
const OP_SET_COLOR: u8 = 2;
const OP_SKIP_PIXELS: u8 = 3;
const OP_BYTE_DATA: u8 = 5;
const OP_RUN_DATA: u8 = 6;
const OP_EOF: u8 = 7;
const LONG_OPERAND: u8 = 0x40;

/// Images of more pixels than this must be explained by the file's length:
/// one 4-byte `RunData` paints at most 65536 pixels of one channel, so a real
/// picture of many megapixels is never a few bytes long. Without the check a
/// 58-byte header claiming 8962×14995 pixels made us allocate 2 GB (found by
/// the `image_rle` fuzz target).
const PLAUSIBLE_WITHOUT_CHECK: u64 = 1 << 24;
const MAX_PIXELS_PER_BYTE: u64 = 16384;

/// The channel number `SetColor` uses for alpha.
const ALPHA_CHANNEL: usize = 255;

pub(super) fn is_rle(first_bytes: [u8; 2]) -> bool {
    first_bytes == MAGIC
}

/// A cursor over the file's bytes that reports truncation instead of panicking.
struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    fn u8(&mut self) -> Result<u8, String> {
        let b = *self.data.get(self.at).ok_or_else(truncated)?;
        self.at += 1;
        Ok(b)
    }

    fn u16(&mut self) -> Result<u16, String> {
        Ok(u16::from(self.u8()?) | u16::from(self.u8()?) << 8)
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).ok_or_else(truncated)?;
        let slice = self.data.get(self.at..end).ok_or_else(truncated)?;
        self.at = end;
        Ok(slice)
    }

    /// The next `n` bytes, or as many as are left.
    fn take_up_to(&mut self, n: usize) -> &'a [u8] {
        let start = self.at.min(self.data.len());
        let end = start.saturating_add(n).min(self.data.len());
        self.at = end;
        &self.data[start..end]
    }
}

fn truncated() -> String {
    "truncated RLE image".to_owned()
}

/// Decodes a whole RLE file into an image with row 0 at the top.
pub(super) fn decode(data: &[u8]) -> Result<RgbImage, String> {
    decode_with_alpha(data).map(|(image, _, _)| image)
}

/// [`decode`], the alpha channel when the file has one, as a grey image
/// (0 to 1, row 0 at the top), and the number of colour channels. Pixels the file never paints have alpha 0, as
/// the toolkit's `rle_getrow` clears them (or leaves the fresh memory Rayshade
/// reads them into).
pub(super) fn decode_with_alpha(data: &[u8]) -> Result<(RgbImage, Option<RgbImage>, u8), String> {
    let mut bytes = Bytes { data, at: 0 };
    if bytes.take(2)? != MAGIC {
        return Err("not an RLE image".to_owned());
    }
    // The picture's position on the original frame buffer does not matter here.
    let _x_origin = bytes.u16()?;
    let _y_origin = bytes.u16()?;
    let width = bytes.u16()?;
    let height = bytes.u16()?;
    let flags = bytes.u8()?;
    let channel_count = usize::from(bytes.u8()?);
    let pixel_bits = bytes.u8()?;
    let colormap_channels = usize::from(bytes.u8()?);
    let colormap_length_log2 = bytes.u8()?;
    check_size(u32::from(width), u32::from(height))?;
    let pixels = u64::from(width) * u64::from(height);
    if pixels > PLAUSIBLE_WITHOUT_CHECK && pixels / MAX_PIXELS_PER_BYTE > data.len() as u64 {
        return Err(format!(
            "the file ({} bytes) is far too short for a {width}x{height} RLE image: \
             corrupt or truncated",
            data.len()
        ));
    }
    if pixel_bits != 8 {
        return Err(format!(
            "RLE images with {pixel_bits} bits per pixel are not supported"
        ));
    }
    if channel_count == 0 || channel_count > 254 {
        return Err(format!("RLE image with {channel_count} colour channels"));
    }
    if colormap_length_log2 > 16 {
        return Err("corrupt RLE colour map size".to_owned());
    }

    // The 15-byte header plus the background block always has even length.
    let background = if flags & FLAG_NO_BACKGROUND == 0 {
        let block = bytes.take(channel_count / 2 * 2 + 1)?;
        block[..channel_count].to_vec()
    } else {
        bytes.take(1)?;
        vec![0; channel_count]
    };
    let colormap_length = 1usize << colormap_length_log2;
    let mut colormap = Vec::with_capacity(colormap_channels.min(3));
    for _ in 0..colormap_channels {
        let mut channel = Vec::with_capacity(colormap_length.min(data.len()));
        for _ in 0..colormap_length {
            channel.push(bytes.u16()?);
        }
        colormap.push(channel);
    }
    if flags & FLAG_COMMENT != 0 {
        let length = usize::from(bytes.u16()?);
        bytes.take(length + (length & 1))?;
    }

    // Decode into one plane per channel, rows from the bottom, as the file does.
    let (w, h) = (usize::from(width), usize::from(height));
    let fill = |c: usize| {
        if flags & FLAG_CLEAR_FIRST != 0 {
            background[c]
        } else {
            0
        }
    };
    let mut planes: Vec<Vec<u8>> = (0..channel_count.min(3))
        .map(|c| vec![fill(c); w * h])
        .collect();
    let mut alpha = (flags & FLAG_ALPHA != 0).then(|| vec![0u8; w * h]);

    // The instructions, read as the toolkit's `rle_getrow` reads them for
    // Rayshade's `ImageRead`, which asks for every row of the header's height
    // and never looks at the end of the file: a file cut short keeps what it
    // painted before the cut (an instruction's operand cut off paints as
    // `rle_getrow` paints it, below), and the rows after it stay as they were
    // cleared. Only an unknown instruction stops, as it stops the toolkit.
    let mut row = 0usize; // counted from the bottom, relative to y_origin
    let mut channel = 0usize;
    let mut x = 0usize; // relative to x_origin

    // Until the end of the file, with or without an EOF instruction.
    while let Ok(instruction) = bytes.take(2) {
        let (opcode, short_operand) = (instruction[0], instruction[1]);
        let operand = if opcode & LONG_OPERAND != 0 {
            match bytes.u16() {
                Ok(operand) => usize::from(operand),
                // Cut inside a long operand: the toolkit's count comes out
                // negative and nothing more is painted.
                Err(_) => break,
            }
        } else {
            usize::from(short_operand)
        };
        match opcode & !LONG_OPERAND {
            OP_SKIP_LINES => {
                row = row.saturating_add(operand);
                x = 0;
            }
            OP_SET_COLOR => {
                channel = operand;
                x = 0;
            }
            OP_SKIP_PIXELS => x = x.saturating_add(operand),
            OP_BYTE_DATA => {
                let count = operand + 1;
                // Cut inside the data: `fread` paints the bytes that are there.
                let values = bytes.take_up_to(count + (count & 1));
                let painted = &values[..count.min(values.len())];
                if let Some((planes, plane)) = plane_of(&mut planes, &mut alpha, channel) {
                    paint(planes, plane, row, x, w, h, painted);
                }
                if painted.len() < count {
                    break;
                }
                x = x.saturating_add(count);
            }
            OP_RUN_DATA => {
                let count = operand + 1;
                // The value is the low byte of a 16-bit word; cut before it,
                // `getc`'s EOF (−1) makes it 255.
                let word = bytes.take_up_to(2);
                let value = word.first().copied().unwrap_or(0xFF);
                if let Some((planes, plane)) = plane_of(&mut planes, &mut alpha, channel) {
                    paint_run(planes, plane, row, x, w, h, value, count);
                }
                if word.len() < 2 {
                    break;
                }
                x = x.saturating_add(count);
            }
            OP_EOF => break,
            other => return Err(format!("corrupt RLE image (unknown instruction {other})")),
        }
    }

    let map = |c: usize, v: u8| -> f32 {
        // Colour-map entries keep the value in their high byte.
        let v = match colormap.get(c) {
            Some(channel_map) => channel_map
                .get(usize::from(v))
                .map_or(v, |e| (e >> 8) as u8),
            None => v,
        };
        f32::from(v) / 255.0
    };
    let mut pixels = Vec::with_capacity(w * h);
    for top_row in 0..h {
        let file_row = h - 1 - top_row;
        for column in 0..w {
            let i = file_row * w + column;
            let color = if planes.len() >= 3 {
                Color::new(
                    map(0, planes[0][i]),
                    map(1, planes[1][i]),
                    map(2, planes[2][i]),
                )
            } else if planes.len() == 2 {
                // Rayshade's image texture reads channels 0, 1 and 2 of the
                // picture (`ImageTextApply`): red and green here, and a blue
                // from past the two it holds, an undefined value: 0.
                Color::new(map(0, planes[0][i]), map(1, planes[1][i]), 0.0)
            } else if colormap.len() >= 3 {
                // A grey index into a colour map: pseudo-colour.
                let v = planes[0][i];
                Color::new(map(0, v), map(1, v), map(2, v))
            } else {
                Color::splat(map(0, planes[0][i]))
            };
            pixels.push(color);
        }
    }
    let top_down = |plane: &[u8]| -> Vec<Color> {
        (0..h)
            .flat_map(|top_row| {
                let file_row = h - 1 - top_row;
                plane[file_row * w..(file_row + 1) * w]
                    .iter()
                    .map(|&a| Color::splat(f32::from(a) / 255.0))
            })
            .collect()
    };
    let alpha = alpha.map(|plane| RgbImage {
        width: u32::from(width),
        height: u32::from(height),
        pixels: top_down(&plane),
    });
    let image = RgbImage {
        width: u32::from(width),
        height: u32::from(height),
        pixels,
    };
    Ok((image, alpha, channel_count as u8))
}

/// The planes and the index in them that channel `channel` paints: the
/// alpha plane for channel 255 when the file has one (else nothing).
fn plane_of<'p>(
    planes: &'p mut [Vec<u8>],
    alpha: &'p mut Option<Vec<u8>>,
    channel: usize,
) -> Option<(&'p mut [Vec<u8>], usize)> {
    match (alpha, channel) {
        (Some(a), ALPHA_CHANNEL) => Some((std::slice::from_mut(a), 0)),
        (None, ALPHA_CHANNEL) => None,
        _ => Some((planes, channel)),
    }
}

/// Writes `values` into one row of a plane, ignoring alpha, extra channels and
/// anything outside the picture (the format allows it; we just drop it).
fn paint(
    planes: &mut [Vec<u8>],
    channel: usize,
    row: usize,
    x: usize,
    width: usize,
    height: usize,
    values: &[u8],
) {
    if channel >= planes.len() || row >= height || x >= width {
        return;
    }
    let n = values.len().min(width - x);
    let start = row * width + x;
    planes[channel][start..start + n].copy_from_slice(&values[..n]);
}

#[allow(clippy::too_many_arguments)]
fn paint_run(
    planes: &mut [Vec<u8>],
    channel: usize,
    row: usize,
    x: usize,
    width: usize,
    height: usize,
    value: u8,
    count: usize,
) {
    if channel >= planes.len() || row >= height || x >= width {
        return;
    }
    let n = count.min(width - x);
    let start = row * width + x;
    planes[channel][start..start + n].fill(value);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_file_claiming_a_huge_image_is_refused_before_allocating() {
        // The fuzzer's input: 8962 × 14995 pixels, three channels, 58 bytes.
        let mut bytes = vec![
            0x52, 0xCC, 0, 0, 0, 0, 0x02, 0x23, 0x93, 0x3A, 0x02, 3, 8, 0, 0, 0,
        ];
        bytes.extend([
            2, 0, 5, 1, 0, 0xC8, 2, 1, 5, 1, 1, 0xC8, 2, 2, 5, 1, 2, 0xC8, 1, 0x81,
        ]);
        bytes.extend([
            2, 0, 5, 1, 10, 0xC8, 2, 1, 5, 1, 11, 0xC8, 2, 2, 5, 1, 12, 0xC8,
        ]);
        bytes.extend([1, 1, 7, 0]);
        let message = decode(&bytes).unwrap_err();
        assert!(message.contains("far too short"), "{message}");
        assert!(message.contains("8962x14995"), "{message}");
    }

    /// A minimal RLE writer for the tests: per row, per channel, either one
    /// run (when the row is constant) or byte data.
    fn encode(width: u16, height: u16, channels: &[Vec<u8>], long_ops: bool) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        for v in [0u16, 0, width, height] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&[FLAG_NO_BACKGROUND, channels.len() as u8, 8, 0, 0]);
        out.push(0); // filler for the absent background
        let op = |out: &mut Vec<u8>, code: u8, operand: usize| {
            if long_ops {
                out.extend_from_slice(&[code | LONG_OPERAND, 0]);
                out.extend_from_slice(&(operand as u16).to_le_bytes());
            } else {
                out.extend_from_slice(&[code, operand as u8]);
            }
        };
        for row in 0..usize::from(height) {
            for (c, plane) in channels.iter().enumerate() {
                op(&mut out, OP_SET_COLOR, c);
                let w = usize::from(width);
                let line = &plane[row * w..(row + 1) * w];
                if line.iter().all(|&v| v == line[0]) {
                    op(&mut out, OP_RUN_DATA, w - 1);
                    out.extend_from_slice(&[line[0], 0]);
                } else {
                    op(&mut out, OP_BYTE_DATA, w - 1);
                    out.extend_from_slice(line);
                    if w % 2 == 1 {
                        out.push(0);
                    }
                }
            }
            if row + 1 < usize::from(height) {
                op(&mut out, OP_SKIP_LINES, 1);
            }
        }
        op(&mut out, OP_EOF, 0);
        out
    }

    #[test]
    fn decodes_rows_bottom_up_into_a_top_down_image() {
        // Bottom row (file row 0) is red ramp 0, 51; top row constant 255.
        let r = vec![0, 51, 255, 255];
        let g = vec![0, 0, 255, 255];
        let b = vec![0, 0, 102, 102];
        for long_ops in [false, true] {
            let image =
                decode(&encode(2, 2, &[r.clone(), g.clone(), b.clone()], long_ops)).unwrap();
            assert_eq!((image.width, image.height), (2, 2));
            assert_eq!(image.pixel(0, 0), Color::new(1.0, 1.0, 0.4));
            assert_eq!(image.pixel(1, 0), Color::new(1.0, 1.0, 0.4));
            assert_eq!(image.pixel(0, 1), Color::ZERO);
            assert_eq!(image.pixel(1, 1), Color::new(0.2, 0.0, 0.0));
        }
    }

    #[test]
    fn an_alpha_channel_is_read_apart_and_unpainted_pixels_are_clear() {
        // 3 × 2, three colours and alpha (flag 0x4, channel 255). The bottom
        // row paints alpha 0, 128 and 255 and red in full; the top row paints
        // only its colours, so its alpha stays 0 (the toolkit clears it).
        let mut bytes = MAGIC.to_vec();
        for v in [0u16, 0, 3, 2] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(&[FLAG_NO_BACKGROUND | FLAG_ALPHA, 3, 8, 0, 0, 0]);
        let ops: &[u8] = &[
            OP_SET_COLOR,
            255,
            OP_BYTE_DATA,
            2,
            0,
            128,
            255,
            0, // alpha, padded
            OP_SET_COLOR,
            0,
            OP_RUN_DATA,
            2,
            255,
            0, // red
            OP_SKIP_LINES,
            1, //
            OP_SET_COLOR,
            1,
            OP_RUN_DATA,
            2,
            51,
            0, // green on the top row
            OP_EOF,
            0,
        ];
        bytes.extend_from_slice(ops);
        let (image, alpha, channels) = decode_with_alpha(&bytes).unwrap();
        assert_eq!(channels, 3);
        let alpha = alpha.expect("the file has alpha");
        assert_eq!((alpha.width, alpha.height), (3, 2));
        // Row 0 is the top: the file's second scanline.
        assert_eq!(alpha.pixels[..3], [Color::ZERO; 3]);
        let bottom: Vec<f32> = alpha.pixels[3..].iter().map(|c| c.x).collect();
        assert_eq!(bottom, vec![0.0, 128.0 / 255.0, 1.0]);
        assert_eq!(image.pixel(0, 1), Color::new(1.0, 0.0, 0.0));
        assert_eq!(image.pixel(2, 0), Color::new(0.0, 0.2, 0.0));
        // Without the flag there is no alpha, and channel 255 is dropped.
        let plain = encode(2, 1, &[vec![1, 2], vec![3, 4], vec![5, 6]], false);
        assert!(decode_with_alpha(&plain).unwrap().1.is_none());
    }

    #[test]
    fn grey_images_fill_all_three_channels() {
        let image = decode(&encode(3, 1, &[vec![0, 102, 255]], false)).unwrap();
        assert_eq!(
            image.pixels,
            vec![Color::ZERO, Color::splat(0.4), Color::ONE]
        );
    }

    /// A 3 × 3 grey file (`flags`, background `background` when given):
    /// bytes 10 20 30 on the bottom row, 40 50 60 on the middle one, a run
    /// of 70 on the top one, then EOF. Returns the bytes and the offsets of
    /// the middle row's data and of the top row's run value.
    fn three_rows(flags: u8, background: Option<u8>) -> (Vec<u8>, usize, usize) {
        let mut out = MAGIC.to_vec();
        for v in [0u16, 0, 3, 3] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let flags = flags
            | if background.is_none() {
                FLAG_NO_BACKGROUND
            } else {
                0
            };
        out.extend_from_slice(&[flags, 1, 8, 0, 0]);
        out.push(background.unwrap_or(0)); // the background, or the filler
        out.extend_from_slice(&[OP_SET_COLOR, 0, OP_BYTE_DATA, 2, 10, 20, 30, 0]);
        out.extend_from_slice(&[OP_SKIP_LINES, 1, OP_SET_COLOR, 0, OP_BYTE_DATA, 2]);
        let middle = out.len();
        out.extend_from_slice(&[40, 50, 60, 0, OP_SKIP_LINES, 1, OP_SET_COLOR, 0]);
        out.extend_from_slice(&[OP_RUN_DATA, 2]);
        let top = out.len();
        out.extend_from_slice(&[70, 0, OP_EOF, 0]);
        (out, middle, top)
    }

    /// The grey values, top row first.
    fn greys(image: &RgbImage) -> Vec<u8> {
        image
            .pixels
            .iter()
            .map(|c| (c.x * 255.0).round() as u8)
            .collect()
    }

    #[test]
    fn a_file_cut_short_keeps_what_it_painted_as_rle_getrow_reads_it() {
        let (full, middle, top) = three_rows(0, None);
        assert_eq!(
            greys(&decode(&full).unwrap()),
            [70, 70, 70, 40, 50, 60, 10, 20, 30]
        );
        // Cut inside the middle row's data: `fread` paints the two bytes
        // there; the rows after stay cleared (0 without a background).
        let image = decode(&full[..middle + 2]).unwrap();
        assert_eq!(greys(&image), [0, 0, 0, 40, 50, 0, 10, 20, 30]);
        // Cut before the run's value: `getc`'s EOF makes the value 255; with
        // one byte of the value there, that byte.
        assert_eq!(greys(&decode(&full[..top]).unwrap())[..3], [255; 3]);
        assert_eq!(greys(&decode(&full[..top + 1]).unwrap())[..3], [70; 3]);
        // Without the EOF instruction the image is whole.
        assert_eq!(
            greys(&decode(&full[..full.len() - 2]).unwrap()),
            greys(&decode(&full).unwrap())
        );
        // A header and nothing else: every row is cleared.
        assert_eq!(greys(&decode(&full[..16]).unwrap()), [0; 9]);
        // Clear-first with a background: the rows the cut leaves are that
        // colour.
        let (cleared, middle, _) = three_rows(FLAG_CLEAR_FIRST, Some(99));
        let image = decode(&cleared[..middle]).unwrap();
        assert_eq!(greys(&image), [99, 99, 99, 99, 99, 99, 10, 20, 30]);
        // A header cut short is refused (Rayshade: "Error reading header").
        for keep in 0..16 {
            assert!(
                decode(&full[..keep]).is_err(),
                "accepted a header of {keep}"
            );
        }
    }

    #[test]
    fn cuts_and_garbage_never_panic_and_unknown_instructions_are_errors() {
        let full = encode(5, 4, &[vec![7; 20], (0..20).collect(), vec![1; 20]], false);
        for keep in 16..full.len() {
            assert!(decode(&full[..keep]).is_ok(), "refused a cut at {keep}");
        }
        let mut corrupt = full.clone();
        let header_end = 16;
        corrupt[header_end] = 0x3F; // not an instruction: rle_getrow exits
        assert!(decode(&corrupt)
            .unwrap_err()
            .contains("unknown instruction"));
        // Flipping every byte after the header must never panic.
        for i in header_end..full.len() {
            let mut bytes = full.clone();
            bytes[i] ^= 0xA5;
            let _ = decode(&bytes);
        }
    }

    #[test]
    fn the_colour_channel_count_is_reported_and_extra_channels_dropped() {
        let grey_and_more = encode(2, 1, &[vec![51, 102], vec![255, 255]], false);
        let (image, alpha, channels) = decode_with_alpha(&grey_and_more).unwrap();
        assert_eq!((channels, alpha.is_none()), (2, true));
        // Two channels are red and green (Rayshade's channels 0 and 1), blue 0.
        assert_eq!(
            image.pixels,
            vec![Color::new(0.2, 1.0, 0.0), Color::new(0.4, 1.0, 0.0)]
        );
        let four = encode(1, 1, &[vec![51], vec![102], vec![153], vec![204]], false);
        let (image, _, channels) = decode_with_alpha(&four).unwrap();
        assert_eq!(channels, 4);
        assert_eq!(image.pixels, vec![Color::new(0.2, 0.4, 0.6)]);
    }

    #[test]
    fn header_sizes_are_checked() {
        let mut empty = encode(1, 1, &[vec![0]], false);
        empty[6] = 0; // width 0
        empty[7] = 0;
        assert!(decode(&empty).unwrap_err().contains("empty"));
    }
}
