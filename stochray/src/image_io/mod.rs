//! Image files: the float image the renderer produces and textures consume, and
//! reading and writing it in the formats Rayshade users meet.
//!
//! - [`write_image`]: PPM (P6), PNG, JPEG (8-bit, with Rayshade's gamma) and
//!   OpenEXR (linear `f32`), chosen by [`OutputFormat::from_path`]. Files are
//!   written whole or not at all.
//! - [`read_image`]: PPM/PGM, PNG, JPEG, OpenEXR, Radiance HDR and Utah RLE,
//!   recognised by their contents (the extension is only a fallback).

mod part;
mod read;
mod rle;
mod write;

pub use part::{
    film_bytes, film_from_bytes, is_checkpoint, merge_films, read_film, write_film, PartInfo,
};
pub use read::{
    decode_image_bytes, decoded_image_bytes, image_dimensions, read_image, read_input_file,
    read_texture_image, TextureImage, MAX_IMAGE_FILE_BYTES, MAX_PIXELS,
};
pub use write::{png_bytes, write_exr_with_layers, write_image, ExrLayer};

use std::path::Path;

use crate::error::{Error, Result};
use crate::math::Color;

/// A linear RGB float image, row 0 at the TOP.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    pub width: u32,
    pub height: u32,
    /// `width * height` pixels, row by row from the top, left to right.
    pub pixels: Vec<Color>,
}

impl RgbImage {
    /// An image of one colour.
    pub fn new(width: u32, height: u32, fill: Color) -> RgbImage {
        RgbImage {
            width,
            height,
            pixels: vec![fill; width as usize * height as usize],
        }
    }

    /// The pixel in column `x` of row `y` (row 0 at the top).
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> Color {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    #[inline]
    pub fn pixel_mut(&mut self, x: u32, y: u32) -> &mut Color {
        &mut self.pixels[y as usize * self.width as usize + x as usize]
    }
}

/// The kind of file [`write_image`] produces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// Binary PPM (P6), 8 bits per channel.
    Ppm,
    Png,
    Jpeg,
    /// OpenEXR, linear 32-bit float RGB.
    Exr,
}

/// Extensions [`OutputFormat::from_path`] understands, for error messages.
const KNOWN_OUTPUT_EXTENSIONS: &str = ".ppm, .png, .jpg, .jpeg, .exr";

impl OutputFormat {
    /// The format named by the file's extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<OutputFormat> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match extension.as_deref() {
            Some("ppm") => Ok(OutputFormat::Ppm),
            Some("png") => Ok(OutputFormat::Png),
            Some("jpg") | Some("jpeg") => Ok(OutputFormat::Jpeg),
            Some("exr") => Ok(OutputFormat::Exr),
            Some(other) => Err(Error::Usage(format!(
                "{}: unknown output format '.{other}' (known: {KNOWN_OUTPUT_EXTENSIONS})",
                path.display()
            ))),
            // The shell's and many tools' name for standard output.
            None if path == Path::new("-") => Err(Error::Usage(format!(
                "-: images are not written to standard output; name a file ({KNOWN_OUTPUT_EXTENSIONS})"
            ))),
            None => Err(Error::Usage(format!(
                "{}: the output file needs an extension that names its format ({KNOWN_OUTPUT_EXTENSIONS})",
                path.display()
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_format_from_extension_ignores_case() {
        let cases = [
            ("a.ppm", OutputFormat::Ppm),
            ("a.PNG", OutputFormat::Png),
            ("dir.x/a.Jpg", OutputFormat::Jpeg),
            ("a.jpeg", OutputFormat::Jpeg),
            ("a.EXR", OutputFormat::Exr),
        ];
        for (name, expected) in cases {
            assert_eq!(OutputFormat::from_path(Path::new(name)).unwrap(), expected);
        }
    }

    #[test]
    fn unknown_output_extension_is_a_usage_error_naming_the_known_ones() {
        for name in ["a.tif", "noextension"] {
            match OutputFormat::from_path(Path::new(name)) {
                Err(Error::Usage(message)) => {
                    assert!(
                        message.contains(".png") && message.contains(".exr"),
                        "{message}"
                    )
                }
                other => panic!("expected a usage error for {name}, got {other:?}"),
            }
        }
        // `-o -`, asked of standard output, is told so.
        let message = OutputFormat::from_path(Path::new("-"))
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("not written to standard output"),
            "{message}"
        );
    }

    #[test]
    fn pixel_indexing_is_row_major_from_the_top() {
        let mut image = RgbImage::new(3, 2, Color::ZERO);
        *image.pixel_mut(2, 1) = Color::ONE;
        assert_eq!(image.pixels[5], Color::ONE);
        assert_eq!(image.pixel(2, 1), Color::ONE);
        assert_eq!(image.pixel(1, 0), Color::ZERO);
    }
}
