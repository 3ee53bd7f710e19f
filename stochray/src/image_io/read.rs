//! Reading images for textures and heightfields.
//!
//! Integer samples map linearly to [0,1] (`v / max`), with no gamma change:
//! that is what Rayshade did with its RLE images, so old scenes keep their look.
//! Float formats (EXR, HDR) are returned as stored.

use std::io::Cursor;
use std::panic::{self, AssertUnwindSafe};
use std::path::Path;

use image::{DynamicImage, ImageDecoder, ImageFormat, ImageReader, Limits};

use super::{rle, RgbImage};
use crate::error::{Error, Result};
use crate::math::Color;

/// The largest image we agree to decode (2^28 pixels = 3 GiB as float RGB).
/// Checked against the header before any pixel memory is allocated.
pub const MAX_PIXELS: u64 = 1 << 28;

const KNOWN_INPUT_FORMATS: &str =
    "PPM/PGM, PNG, JPEG, OpenEXR, Radiance HDR, Utah RLE or Rayshade's raw `W H` image";

/// Read PPM/PGM (P2, P3, P5, P6, including 16-bit), PNG (8/16-bit, grey; alpha
/// ignored), JPEG, OpenEXR, Radiance HDR and Utah RLE. 8/16-bit values map to
/// [0,1] with no gamma change (Rayshade semantics); EXR/HDR as stored.
///
/// Errors are [`Error::File`] with a clear message (missing file, unknown
/// format, corrupt or truncated data); absurd sizes are refused before
/// allocating.
pub fn read_image(path: &Path) -> Result<RgbImage> {
    let bytes = read_input_file(path, MAX_IMAGE_FILE_BYTES).map_err(|e| {
        Error::file(
            path.display(),
            format!("cannot open image: {}", crate::files::io_message(&e)),
        )
    })?;
    decode_image_bytes(&bytes, path)
}

/// An image file as an image texture reads it.
#[derive(Clone, Debug)]
pub struct TextureImage {
    pub image: RgbImage,
    /// Its alpha channel as a grey image where the file has one that
    /// Rayshade reads: a Utah RLE alpha channel (Rayshade's image textures
    /// take it as coverage). Other formats' alpha is not read.
    pub alpha: Option<RgbImage>,
    /// The colour channels Rayshade's `ImageRead` finds in the file, for the
    /// formats it reads: a Utah RLE's count (alpha aside), 3 for its raw
    /// `W H` images (which always have 3); `None` for the other formats.
    /// Rayshade refuses some counts for some components.
    pub rayshade_channels: Option<u8>,
}

/// [`read_image`] for an image texture: the image, its alpha channel and
/// Rayshade's count of its channels ([`TextureImage`]).
pub fn read_texture_image(path: &Path) -> Result<TextureImage> {
    let bytes = read_input_file(path, MAX_IMAGE_FILE_BYTES).map_err(|e| {
        Error::file(
            path.display(),
            format!("cannot open image: {}", crate::files::io_message(&e)),
        )
    })?;
    if bytes.len() >= 2 && rle::is_rle([bytes[0], bytes[1]]) {
        let (image, alpha, channels) =
            rle::decode_with_alpha(&bytes).map_err(|m| Error::file(path.display(), m))?;
        return Ok(TextureImage {
            image,
            alpha,
            rayshade_channels: Some(channels),
        });
    }
    if let Some(image) = decode_rayshade_raw(&bytes) {
        return Ok(TextureImage {
            image: image.map_err(|m| Error::file(path.display(), m))?,
            alpha: None,
            rayshade_channels: Some(3),
        });
    }
    Ok(TextureImage {
        image: decode_image_bytes(&bytes, path)?,
        alpha: None,
        rayshade_channels: None,
    })
}

/// The largest image file we read: a raw float RGBA image of [`MAX_PIXELS`]
/// pixels plus headers. Anything longer is not an image we could decode.
pub const MAX_IMAGE_FILE_BYTES: u64 = MAX_PIXELS * 16 + (64 << 20);

/// Reads a whole input file (scene, include, texture, height field), refusing
/// what is not a regular file (`/dev/zero`, a FIFO, a folder) before opening
/// it, and files longer than `max_bytes`: [`crate::files::read_input`].
pub fn read_input_file(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    crate::files::read_input(path, max_bytes)
}

/// The size an image file declares in its header, read without decoding the
/// pixels, so that a render can count the image against its memory limit
/// first. `None` when the header cannot be read: decoding will then say why.
pub fn image_dimensions(path: &Path) -> Option<(u32, u32)> {
    use std::io::{BufReader, Read, Seek, SeekFrom};
    let mut file = crate::files::open_input(path).ok()?;
    let mut header = [0u8; 10];
    if file.read_exact(&mut header).is_ok() && rle::is_rle([header[0], header[1]]) {
        // Utah RLE: origin, then width and height, little-endian 16-bit.
        let width = u16::from_le_bytes([header[6], header[7]]);
        let height = u16::from_le_bytes([header[8], header[9]]);
        return Some((width.into(), height.into()));
    }
    file.seek(SeekFrom::Start(0)).ok()?;
    ImageReader::new(BufReader::new(file))
        .with_guessed_format()
        .ok()?
        .into_dimensions()
        .ok()
}

/// Bytes a decoded image of `width` × `height` pixels takes at the peak of
/// reading it: the decoder's buffer (at most 16 bytes a pixel, RGBA float)
/// beside our float RGB copy (16: a colour is padded to 16 bytes). The
/// mip-map that follows reuses the copy as its base level and adds a third
/// of it (21 bytes a pixel in all), less than that peak.
pub fn decoded_image_bytes(width: u32, height: u32) -> u64 {
    u64::from(width) * u64::from(height) * (16 + 16)
}

/// Decodes an image held in memory: what [`read_image`] does after reading
/// the file. The format is recognised from the contents; `name` names the
/// image in errors, and its extension is the fallback when the contents are
/// not recognised (so a corrupt PNG is reported by the PNG decoder).
pub fn decode_image_bytes(bytes: &[u8], name: &Path) -> Result<RgbImage> {
    let fail = |message: String| Error::file(name.display(), message);
    if bytes.len() >= 2 && rle::is_rle([bytes[0], bytes[1]]) {
        return rle::decode(bytes).map_err(fail);
    }
    if let Some(image) = decode_rayshade_raw(bytes) {
        return image.map_err(fail);
    }

    let image_reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| fail(format!("cannot read image: {e}")))?;
    let supported = |f: &ImageFormat| {
        matches!(
            f,
            ImageFormat::Pnm
                | ImageFormat::Png
                | ImageFormat::Jpeg
                | ImageFormat::OpenExr
                | ImageFormat::Hdr
        )
    };
    let mut image_reader = match image_reader.format() {
        Some(format) if supported(&format) => image_reader,
        Some(format) => {
            return Err(fail(format!(
                "unsupported image format {} (expected {KNOWN_INPUT_FORMATS})",
                format
                    .extensions_str()
                    .first()
                    .unwrap_or(&"?")
                    .to_uppercase()
            )))
        }
        None => {
            // Content not recognised. If the name says what the file should be,
            // let that decoder explain what is wrong with it ("corrupt PNG" says
            // more than "unknown format").
            match ImageFormat::from_path(name).ok().filter(supported) {
                Some(format) => {
                    let mut by_extension = image_reader;
                    by_extension.set_format(format);
                    by_extension
                }
                None => {
                    return Err(fail(format!(
                        "unknown image format (expected {KNOWN_INPUT_FORMATS})"
                    )))
                }
            }
        }
    };
    if image_reader.format() == Some(ImageFormat::Jpeg) && !jpeg_is_complete(bytes) {
        return Err(fail(
            "truncated JPEG image (no end-of-image marker)".to_owned(),
        ));
    }
    let mut limits = Limits::default();
    // Our own pixel limit below is the one that matters; keep the decoders'
    // allocation limit out of its way (the largest decode buffer is RGBA f32).
    limits.max_alloc = Some(MAX_PIXELS * 16 + (64 << 20));
    image_reader.limits(limits);

    // Decoders are third-party code reading hostile input: a panic inside one
    // must become an error, not a crash.
    let decoded = panic::catch_unwind(AssertUnwindSafe(|| {
        decode_checked(image_reader, bytes.len() as u64)
    }));
    match decoded {
        Ok(Ok(image)) => Ok(image),
        Ok(Err(message)) => Err(fail(message)),
        Err(_) => Err(fail("the image decoder failed on corrupt data".to_owned())),
    }
}

/// Rayshade's own image format, the one a Rayshade built without the Utah
/// Raster Toolkit reads for `image` textures (and writes with `-O`): a text
/// line `W H`, then W×H RGB bytes. Rayshade indexes the rows as it reads them,
/// so the file's first row is v = 0, the picture's bottom. `None` when the
/// bytes are not such a file: the first line must start with two positive
/// integers and the pixels must all be there (Rayshade ignores bytes after
/// them, and so do we).
fn decode_rayshade_raw(bytes: &[u8]) -> Option<std::result::Result<RgbImage, String>> {
    let line_end = bytes.iter().take(32).position(|&b| b == b'\n')?;
    let line = std::str::from_utf8(&bytes[..line_end]).ok()?;
    let mut numbers = line.split_ascii_whitespace();
    let width: u32 = numbers.next()?.parse().ok()?;
    let height: u32 = numbers.next()?.parse().ok()?;
    // Rayshade reads the line with `sscanf("%d %d")`: words after the two
    // numbers (`4 4 255`) do not matter.
    if width == 0 || height == 0 {
        return None;
    }
    let data = &bytes[line_end + 1..];
    let needed = u64::from(width) * u64::from(height) * 3;
    if (data.len() as u64) < needed {
        return None;
    }
    if let Err(message) = check_size(width, height) {
        return Some(Err(message));
    }
    let (w, h) = (width as usize, height as usize);
    let mut pixels = Vec::with_capacity(w * h);
    for top_row in 0..h {
        let row = &data[(h - 1 - top_row) * w * 3..(h - top_row) * w * 3];
        pixels.extend(row.chunks_exact(3).map(|p| {
            Color::new(
                f32::from(p[0]) / 255.0,
                f32::from(p[1]) / 255.0,
                f32::from(p[2]) / 255.0,
            )
        }));
    }
    Some(Ok(RgbImage {
        width,
        height,
        pixels,
    }))
}

/// Decoded pixel data above this size must be explained by the file's length:
/// no format we read packs more than [`MAX_EXPANSION`] bytes of pixels into one
/// byte of file (deflate, in PNG and EXR, tops out near 1032:1; JPEG and RLE
/// schemes well below). Without the check, a 100-byte header claiming
/// 16384×16384 16-bit pixels makes the decoder allocate 2 GiB before it finds
/// the data missing.
const PLAUSIBLE_WITHOUT_CHECK: u64 = 64 << 20;
const MAX_EXPANSION: u64 = 2048;

fn decode_checked(
    image_reader: ImageReader<Cursor<&[u8]>>,
    file_bytes: u64,
) -> std::result::Result<RgbImage, String> {
    let decoder = image_reader
        .into_decoder()
        .map_err(|e| format!("corrupt or unsupported image: {e}"))?;
    let (width, height) = decoder.dimensions();
    check_size(width, height)?;
    let pixel_bytes = decoder.total_bytes();
    if pixel_bytes > PLAUSIBLE_WITHOUT_CHECK && pixel_bytes / MAX_EXPANSION > file_bytes {
        return Err(format!(
            "the file ({file_bytes} bytes) is far too short for a {width}x{height} image: \
             corrupt or truncated"
        ));
    }
    let dynamic =
        DynamicImage::from_decoder(decoder).map_err(|e| format!("corrupt image data: {e}"))?;
    Ok(to_rgb_image(dynamic))
}

/// Refuses empty and absurdly large images.
pub(super) fn check_size(width: u32, height: u32) -> std::result::Result<(), String> {
    if width == 0 || height == 0 {
        return Err(format!("the image is empty ({width}x{height})"));
    }
    if u64::from(width) * u64::from(height) > MAX_PIXELS {
        return Err(format!(
            "the image is too large ({width}x{height}; at most {MAX_PIXELS} pixels)"
        ));
    }
    Ok(())
}

fn to_rgb_image(dynamic: DynamicImage) -> RgbImage {
    let (width, height) = (dynamic.width(), dynamic.height());
    let from_8bit = |v: u8| f32::from(v) / 255.0;
    let from_16bit = |v: u16| f32::from(v) / 65535.0;
    let pixels: Vec<Color> = match dynamic {
        DynamicImage::ImageLuma8(b) => b.pixels().map(|p| Color::splat(from_8bit(p[0]))).collect(),
        DynamicImage::ImageLumaA8(b) => b.pixels().map(|p| Color::splat(from_8bit(p[0]))).collect(),
        DynamicImage::ImageRgb8(b) => b
            .pixels()
            .map(|p| Color::new(from_8bit(p[0]), from_8bit(p[1]), from_8bit(p[2])))
            .collect(),
        DynamicImage::ImageRgba8(b) => b
            .pixels()
            .map(|p| Color::new(from_8bit(p[0]), from_8bit(p[1]), from_8bit(p[2])))
            .collect(),
        DynamicImage::ImageLuma16(b) => {
            b.pixels().map(|p| Color::splat(from_16bit(p[0]))).collect()
        }
        DynamicImage::ImageLumaA16(b) => {
            b.pixels().map(|p| Color::splat(from_16bit(p[0]))).collect()
        }
        DynamicImage::ImageRgb16(b) => b
            .pixels()
            .map(|p| Color::new(from_16bit(p[0]), from_16bit(p[1]), from_16bit(p[2])))
            .collect(),
        DynamicImage::ImageRgba16(b) => b
            .pixels()
            .map(|p| Color::new(from_16bit(p[0]), from_16bit(p[1]), from_16bit(p[2])))
            .collect(),
        DynamicImage::ImageRgb32F(b) => b.pixels().map(|p| Color::new(p[0], p[1], p[2])).collect(),
        DynamicImage::ImageRgba32F(b) => b.pixels().map(|p| Color::new(p[0], p[1], p[2])).collect(),
        // Layouts a future `image` may add: its own conversion (also linear).
        other => other
            .into_rgb32f()
            .pixels()
            .map(|p| Color::new(p[0], p[1], p[2]))
            .collect(),
    };
    RgbImage {
        width,
        height,
        pixels,
    }
}

/// JPEG decoders conceal truncation (they fill the missing blocks with grey).
/// A complete JPEG has an end-of-image marker (FF D9) after the start of its
/// last scan (FF DA); inside entropy-coded data FF is always followed by 00 or
/// a restart marker, so markers found there are real.
fn jpeg_is_complete(bytes: &[u8]) -> bool {
    let mut seen_scan = false;
    let mut ended_after_last_scan = false;
    for pair in bytes.windows(2) {
        if pair[0] == 0xFF {
            match pair[1] {
                0xDA => {
                    seen_scan = true;
                    ended_after_last_scan = false;
                }
                0xD9 => ended_after_last_scan = true,
                _ => {}
            }
        }
    }
    seen_scan && ended_after_last_scan
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicU32, Ordering};

    struct Scratch(PathBuf);

    impl Scratch {
        fn new(label: &str) -> Scratch {
            static N: AtomicU32 = AtomicU32::new(0);
            let dir = std::env::temp_dir().join(format!(
                "stochray-read-{label}-{}-{}",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed)
            ));
            fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }

        fn file(&self, name: &str, bytes: &[u8]) -> PathBuf {
            let path = self.0.join(name);
            fs::write(&path, bytes).unwrap();
            path
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    fn expect_file_error(result: Result<RgbImage>, needle: &str) {
        match result {
            Err(Error::File { message, .. }) => {
                assert!(message.contains(needle), "'{message}' lacks '{needle}'")
            }
            other => panic!("expected a file error containing '{needle}', got {other:?}"),
        }
    }

    #[test]
    fn ascii_and_binary_pnm_variants_map_linearly() {
        let scratch = Scratch::new("pnm");
        // P2: grey, maxval 255, two pixels.
        let p2 = read_image(&scratch.file("a.pgm", b"P2\n2 1\n255\n0 51\n")).unwrap();
        assert_eq!(p2.pixels, vec![Color::ZERO, Color::splat(0.2)]);
        // P3: colour.
        let p3 = read_image(&scratch.file("b.ppm", b"P3\n1 1\n255\n255 0 102\n")).unwrap();
        assert_eq!(p3.pixels, vec![Color::new(1.0, 0.0, 0.4)]);
        // P5: binary grey, two rows: row 0 at the top.
        let p5 = read_image(&scratch.file("c.pgm", b"P5\n1 2\n255\n\xff\x00")).unwrap();
        assert_eq!(p5.pixels, vec![Color::ONE, Color::ZERO]);
        // P6, 16-bit big-endian samples.
        let p6 = read_image(&scratch.file("d.ppm", b"P6\n1 1\n65535\n\xff\xff\x80\x00\x00\x00"))
            .unwrap();
        let expected = Color::new(1.0, 32768.0 / 65535.0, 0.0);
        assert!((p6.pixels[0] - expected).abs().max_component() < 1e-6);
    }

    #[test]
    fn png_grey_sixteen_bit_and_alpha() {
        use image::{ImageBuffer, Luma, LumaA, Rgba};
        let scratch = Scratch::new("png");
        let grey16: ImageBuffer<Luma<u16>, Vec<u16>> =
            ImageBuffer::from_raw(2, 1, vec![0u16, 13107]).unwrap();
        let path = scratch.0.join("g16.png");
        grey16.save(&path).unwrap();
        let image = read_image(&path).unwrap();
        assert!((image.pixels[1] - Color::splat(0.2)).abs().max_component() < 1e-6);

        // Alpha is ignored: colour comes through unscaled.
        let rgba: ImageBuffer<Rgba<u8>, Vec<u8>> =
            ImageBuffer::from_raw(1, 1, vec![255, 0, 51, 0]).unwrap();
        let path = scratch.0.join("rgba.png");
        rgba.save(&path).unwrap();
        assert_eq!(
            read_image(&path).unwrap().pixels,
            vec![Color::new(1.0, 0.0, 0.2)]
        );

        let grey_alpha: ImageBuffer<LumaA<u8>, Vec<u8>> =
            ImageBuffer::from_raw(1, 1, vec![102, 7]).unwrap();
        let path = scratch.0.join("la.png");
        grey_alpha.save(&path).unwrap();
        assert_eq!(read_image(&path).unwrap().pixels, vec![Color::splat(0.4)]);
    }

    #[test]
    fn radiance_hdr_keeps_values_above_one() {
        use image::codecs::hdr::HdrEncoder;
        use image::Rgb;
        let scratch = Scratch::new("hdr");
        let path = scratch.0.join("a.hdr");
        let file = fs::File::create(&path).unwrap();
        let pixels = [Rgb([4.0f32, 0.5, 0.0]), Rgb([0.0, 1.0, 16.0])];
        HdrEncoder::new(file).encode(&pixels, 2, 1).unwrap();
        let image = read_image(&path).unwrap();
        // RGBE keeps 8 bits of mantissa: these values are exact in it.
        assert_eq!(
            image.pixels,
            vec![Color::new(4.0, 0.5, 0.0), Color::new(0.0, 1.0, 16.0)]
        );
    }

    #[test]
    fn rayshades_raw_images_read_with_the_first_row_at_the_bottom() {
        // 2×2: file row 0 (v = 0 in Rayshade's `ImageTextApply`) red, black;
        // file row 1 white, grey 51.
        let mut bytes = b"2 2\n".to_vec();
        bytes.extend_from_slice(&[255, 0, 0, 0, 0, 0, 255, 255, 255, 51, 51, 51]);
        let image = decode_image_bytes(&bytes, Path::new("t.raw")).unwrap();
        assert_eq!((image.width, image.height), (2, 2));
        // Top-down: the file's second row comes first.
        assert_eq!(image.pixels[0], Color::ONE);
        assert_eq!(image.pixels[1], Color::splat(0.2));
        assert_eq!(image.pixels[2], Color::new(1.0, 0.0, 0.0));
        assert_eq!(image.pixels[3], Color::ZERO);
        // Short of pixels, or a header that does not start with two numbers:
        // not this format.
        assert!(decode_rayshade_raw(&bytes[..10]).is_none());
        assert!(decode_rayshade_raw(b"P6\n2 2\n255\n").is_none());
        // Words after the two numbers are ignored, as Rayshade's
        // `sscanf("%d %d")` ignores them (Rayshade 4.0.6 renders such a file).
        let image = decode_rayshade_raw(b"2 1 255\n000000").unwrap().unwrap();
        assert_eq!((image.width, image.height), (2, 1));
    }

    #[test]
    fn missing_file_is_a_clean_error() {
        let scratch = Scratch::new("missing");
        expect_file_error(read_image(&scratch.0.join("nope.png")), "cannot open");
    }

    #[test]
    fn garbage_is_an_unknown_format() {
        let scratch = Scratch::new("garbage");
        let path = scratch.file("junk.dat", b"this is not an image at all, just text\n");
        expect_file_error(read_image(&path), "unknown image format");
        let empty = scratch.file("empty.bin", b"");
        expect_file_error(read_image(&empty), "unknown image format");
    }

    #[test]
    fn other_known_formats_are_named_as_unsupported() {
        let scratch = Scratch::new("gif");
        let path = scratch.file("a.gif", b"GIF89a\x01\x00\x01\x00\x00\x00\x00;");
        expect_file_error(read_image(&path), "unsupported image format GIF");
    }

    #[test]
    fn garbage_with_an_image_extension_is_corrupt_not_a_crash() {
        let scratch = Scratch::new("garbage-ext");
        for name in ["junk.png", "junk.jpg", "junk.exr", "junk.hdr", "junk.ppm"] {
            let path = scratch.file(name, b"\x00\x01\x02 definitely not what the name says");
            assert!(
                matches!(read_image(&path), Err(Error::File { .. })),
                "{name}"
            );
        }
    }

    #[test]
    fn truncated_files_are_clean_errors() {
        use crate::image_io::write_image;
        let scratch = Scratch::new("truncated");
        let mut image = RgbImage::new(64, 64, Color::ZERO);
        for (i, p) in image.pixels.iter_mut().enumerate() {
            *p = Color::new((i % 7) as f32 / 7.0, (i % 13) as f32 / 13.0, 0.5);
        }
        for name in ["t.png", "t.jpg", "t.exr", "t.ppm"] {
            let full = scratch.0.join(name);
            write_image(&full, &image, 1.0).unwrap();
            let bytes = fs::read(&full).unwrap();
            for keep in [bytes.len() / 2, bytes.len() - 10, 20] {
                let cut = scratch.file(&format!("cut-{keep}-{name}"), &bytes[..keep]);
                assert!(
                    matches!(read_image(&cut), Err(Error::File { .. })),
                    "{name} cut at {keep} bytes was accepted"
                );
            }
        }
    }

    #[test]
    fn absurd_sizes_are_refused_before_decoding() {
        let scratch = Scratch::new("huge");
        // A header claiming 100000 x 100000 pixels, and no data.
        let path = scratch.file("huge.ppm", b"P6\n100000 100000\n255\n\x00\x00\x00");
        expect_file_error(read_image(&path), "too large");
        // Within the pixel limit, but a few bytes cannot hold 16384² 16-bit
        // RGB pixels (1.5 GiB): refused before the decoder allocates them.
        let header_only = b"P6\n16384 16384\n65535\n\x00\x00\x00\x00\x00\x00";
        let path = scratch.file("short.ppm", header_only);
        expect_file_error(read_image(&path), "far too short");
        // The same from memory, with no file at all.
        match decode_image_bytes(header_only, Path::new("short.ppm")) {
            Err(Error::File { path, message }) => {
                assert_eq!(path, "short.ppm");
                assert!(message.contains("16384x16384"), "{message}");
            }
            other => panic!("accepted: {other:?}"),
        }
        assert!(check_size(1 << 14, 1 << 14).is_ok());
        assert!(check_size(1 << 15, 1 << 14).is_err());
        assert!(check_size(0, 5).is_err());
    }
}
