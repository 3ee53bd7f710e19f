//! Writing images. A file is written to a temporary name beside its destination
//! and renamed over it only when complete, so a failed or interrupted render never
//! leaves a truncated image where a good one was expected.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use image::codecs::jpeg::JpegEncoder;
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};

use super::{OutputFormat, RgbImage};
use crate::error::{Error, Result};

const JPEG_QUALITY: u8 = 95;

/// Write `image`; 8-bit formats clamp to [0,1] after applying Rayshade's gamma
/// (`value^(1/gamma)`, gamma default 1) and truncate to 0..=255 as Rayshade does;
/// EXR stores linear f32 RGB, no
/// gamma. Writes to a temporary file in the same folder and renames it over
/// `path`, so a failure never leaves a truncated or partial file (and the
/// temporary is removed on failure). JPEG quality 95.
pub fn write_image(path: &Path, image: &RgbImage, gamma: f32) -> Result<()> {
    let format = OutputFormat::from_path(path)?;
    if !(gamma.is_finite() && gamma > 0.0) {
        return Err(Error::Usage(format!(
            "gamma must be a positive number, not {gamma}"
        )));
    }
    write_checked(path, format, image, gamma, &[])
}

/// A layer of an EXR file: its channel names (`albedo.R`, `albedo.G`,
/// `albedo.B`, or `depth.Z` alone) and the image whose first components
/// fill them.
pub type ExrLayer<'a> = (&'a [&'a str], &'a RgbImage);

/// Writes `image` (and, to an EXR, `layers`) after checking it holds its pixels.
fn write_checked(
    path: &Path,
    format: OutputFormat,
    image: &RgbImage,
    gamma: f32,
    layers: &[ExrLayer],
) -> Result<()> {
    let pixel_count = image.width as usize * image.height as usize;
    if image.width == 0 || image.height == 0 || image.pixels.len() != pixel_count {
        return Err(Error::file(
            path.display(),
            format!(
                "cannot write a {}x{} image holding {} pixels",
                image.width,
                image.height,
                image.pixels.len()
            ),
        ));
    }

    write_atomically(path, |file| encode(file, format, image, gamma, layers))
}

/// Creates `path` through a temporary file in the same folder that `write`
/// fills and that is renamed over `path` only once complete and synced, so a
/// failure (or a crash) never leaves a truncated file; on failure the
/// temporary is removed and any old file at `path` is kept. A symbolic link
/// to a file is written through (the file it names is replaced, the link
/// kept, as a shell's `>` would), not replaced by a file of its own.
pub(crate) fn write_atomically(
    path: &Path,
    write: impl FnOnce(File) -> std::result::Result<(), String>,
) -> Result<()> {
    let shown = path.display();
    crate::files::refuse_shared_folder_traps(path)?;
    let linked = fs::symlink_metadata(path)
        .is_ok_and(|m| m.file_type().is_symlink())
        .then(|| fs::canonicalize(path).ok())
        .flatten();
    let path = linked.as_deref().unwrap_or(path);
    crate::files::refuse_read_only(path)?;
    let (temporary, _in_progress, file) =
        create_temporary_beside(path, temporary_number).map_err(|e| {
            Error::file(
                &shown,
                format!("cannot create file: {}", crate::files::io_message(&e)),
            )
        })?;
    // The file replaced keeps its permissions (a private 600 image stays
    // private), if it is ours, without set-id bits; a new one (or one of
    // another user's, whose 777 an image should not take on) gets the usual
    // ones.
    if let Some(mode) = kept_mode(path) {
        let _ = file.set_permissions(mode);
    }

    let written = write(file)
        .and_then(|()| fs::rename(&temporary, path).map_err(|e| crate::files::io_message(&e)));
    match written {
        Ok(()) => Ok(()),
        Err(message) => {
            // Best effort: the temporary is ours and useless now.
            let _ = fs::remove_file(&temporary);
            Err(Error::file(
                &shown,
                format!(
                    "cannot write image: {}",
                    crate::files::without_os_error_number(&message)
                ),
            ))
        }
    }
}

/// Creates a new temporary `.NAME.PID.N.tmp` beside `path`, `N` from
/// `number`, listed in progress before it exists (a signal that ends the
/// process removes it). `create_new` (O_EXCL) never follows a link: a name
/// taken (a file, or a link planted at the predictable name) moves on to the
/// next number rather than failing the write after the work.
fn create_temporary_beside(
    path: &Path,
    mut number: impl FnMut() -> u32,
) -> std::io::Result<(PathBuf, crate::files::TemporaryInProgress, File)> {
    let mut attempts = 0;
    loop {
        let temporary = crate::files::temporary_beside(path, number());
        let in_progress = crate::files::TemporaryInProgress::new(&temporary);
        match OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temporary)
        {
            Ok(file) => return Ok((temporary, in_progress, file)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempts < 100 => {
                attempts += 1;
            }
            Err(e) => return Err(e),
        }
    }
}

/// The permissions of the file at `path` a new one replacing it keeps: its
/// read, write and execute bits, if the running user owns it.
#[cfg(unix)]
fn kept_mode(path: &Path) -> Option<fs::Permissions> {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let old = fs::metadata(path).ok()?;
    // SAFETY: geteuid has no preconditions and cannot fail.
    let ours = old.uid() == unsafe { libc::geteuid() };
    ours.then(|| fs::Permissions::from_mode(old.mode() & 0o777))
}

#[cfg(not(unix))]
fn kept_mode(path: &Path) -> Option<fs::Permissions> {
    fs::metadata(path).ok().map(|m| m.permissions())
}

/// A fresh number for a temporary, counting this process's writes.
fn temporary_number() -> u32 {
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    COUNTER.fetch_add(1, Ordering::Relaxed)
}

fn encode(
    file: File,
    format: OutputFormat,
    image: &RgbImage,
    gamma: f32,
    layers: &[ExrLayer],
) -> std::result::Result<(), String> {
    let mut writer = BufWriter::new(file);
    match format {
        OutputFormat::Ppm => {
            write!(writer, "P6\n{} {}\n255\n", image.width, image.height)
                .map_err(|e| e.to_string())?;
            writer
                .write_all(&to_8bit(image, gamma))
                .map_err(|e| e.to_string())?;
        }
        OutputFormat::Png => PngEncoder::new(&mut writer)
            .write_image(
                &to_8bit(image, gamma),
                image.width,
                image.height,
                ExtendedColorType::Rgb8,
            )
            .map_err(|e| e.to_string())?,
        OutputFormat::Jpeg => JpegEncoder::new_with_quality(&mut writer, JPEG_QUALITY)
            .write_image(
                &to_8bit(image, gamma),
                image.width,
                image.height,
                ExtendedColorType::Rgb8,
            )
            .map_err(|e| e.to_string())?,
        OutputFormat::Exr => write_exr(&mut writer, image, layers)?,
    }
    let file = writer
        .into_inner()
        .map_err(|e| crate::files::io_message(e.error()))?;
    // The rename must not overtake the data on its way to the disk.
    file.sync_all().map_err(|e| crate::files::io_message(&e))
}

/// `image` as R, G, B and `layers` beside them, f32, losslessly compressed.
fn write_exr(
    writer: &mut BufWriter<File>,
    image: &RgbImage,
    layers: &[ExrLayer],
) -> std::result::Result<(), String> {
    use exr::prelude::{AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer};
    use exr::prelude::{LayerAttributes, WritableImage};
    let component = |c: crate::math::Color, k: usize| [c.x, c.y, c.z][k];
    let rgb: ExrLayer = (&["R", "G", "B"], image);
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    for (names, layer) in std::iter::once(&rgb).chain(layers) {
        for (k, name) in names.iter().enumerate() {
            let values = layer.pixels.iter().map(|&c| component(c, k)).collect();
            channels.push(AnyChannel::new(*name, FlatSamples::F32(values)));
        }
    }
    let layer = Layer::new(
        (image.width as usize, image.height as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels.into()),
    );
    Image::from_layer(layer)
        .write()
        .to_buffered(writer)
        .map_err(|e| e.to_string())
}

/// Writes `image` as an EXR file (atomically, like [`write_image`]) with
/// `layers` beside its R, G and B, each of `image`'s size: the AOVs of a
/// render whose film is not written (a converged or denoised one).
pub fn write_exr_with_layers(path: &Path, image: &RgbImage, layers: &[ExrLayer]) -> Result<()> {
    let format = OutputFormat::from_path(path)?;
    if format != OutputFormat::Exr {
        return Err(Error::Usage(format!(
            "{}: layers are written to an .exr file only",
            path.display()
        )));
    }
    let size = (image.width, image.height);
    if let Some((names, _)) = layers
        .iter()
        .find(|(names, layer)| (layer.width, layer.height) != size || names.len() > 3)
    {
        return Err(Error::file(
            path.display(),
            format!("the layer {} does not fit the image", names.join(",")),
        ));
    }
    write_checked(path, format, image, 1.0, layers)
}

/// The PNG file of `image` (8-bit, display `gamma`) in memory, as
/// [`write_image`] would write it: for sending it elsewhere (the live preview).
pub fn png_bytes(image: &RgbImage, gamma: f32) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    PngEncoder::new(&mut bytes)
        .write_image(
            &to_8bit(image, gamma),
            image.width,
            image.height,
            ExtendedColorType::Rgb8,
        )
        .map_err(|e| Error::file("png", e))?;
    Ok(bytes)
}

/// Interleaved 8-bit RGB with Rayshade's display gamma.
fn to_8bit(image: &RgbImage, gamma: f32) -> Vec<u8> {
    let inverse_gamma = 1.0 / gamma;
    image
        .pixels
        .iter()
        .flat_map(|c| [c.x, c.y, c.z])
        .map(|v| encode_channel(v, inverse_gamma))
        .collect()
}

#[inline]
fn encode_channel(value: f32, inverse_gamma: f32) -> u8 {
    // NaN and negatives are black; pow of a negative base would be NaN.
    let v = if value > 0.0 { value } else { 0.0 };
    let v = if inverse_gamma == 1.0 {
        v
    } else {
        v.powf(inverse_gamma)
    };
    // Rayshade's picture.c writes `(unsigned char)(x * 255.)`: C truncates,
    // so a value between two levels takes the lower (0.5 is 127). Rounding
    // instead would lift every pixel half a level above Rayshade's images.
    (f64::from(v.min(1.0)) * 255.0) as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image_io::read_image;
    use crate::math::Color;

    /// A private folder under the system's temporary folder, removed on drop.
    struct ScratchDir(PathBuf);

    impl ScratchDir {
        fn new(label: &str) -> ScratchDir {
            static N: AtomicU32 = AtomicU32::new(0);
            let dir = std::env::temp_dir().join(format!(
                "stochray-{label}-{}-{}",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed)
            ));
            fs::create_dir_all(&dir).unwrap();
            ScratchDir(dir)
        }

        fn entries(&self) -> Vec<String> {
            let mut names: Vec<String> = fs::read_dir(&self.0)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            names
        }
    }

    impl Drop for ScratchDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    /// A small image with every kind of value: a ramp, out-of-range values, NaN.
    fn test_image() -> RgbImage {
        let (width, height) = (7u32, 5u32);
        let mut pixels = Vec::new();
        for y in 0..height {
            for x in 0..width {
                let t = (y * width + x) as f32 / (width * height - 1) as f32;
                pixels.push(Color::new(t, 1.0 - t, (t * 7.3).fract()));
            }
        }
        RgbImage {
            width,
            height,
            pixels,
        }
    }

    #[test]
    fn eight_bit_formats_round_trip_within_a_level_below() {
        let scratch = ScratchDir::new("roundtrip8");
        let image = test_image();
        for name in ["a.ppm", "a.png"] {
            let path = scratch.0.join(name);
            write_image(&path, &image, 1.0).unwrap();
            let back = read_image(&path).unwrap();
            assert_eq!((back.width, back.height), (image.width, image.height));
            for (a, b) in image.pixels.iter().zip(&back.pixels) {
                for i in 0..3 {
                    // Truncated: at or below the value, by less than a level.
                    let a = a[i].clamp(0.0, 1.0);
                    assert!(
                        b[i] <= a + 1e-6 && a - b[i] < 1.0 / 255.0 + 1e-6,
                        "{name}: {a:?} vs {b:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn eight_bit_levels_are_rayshades_truncation() {
        // probe of Rayshade 4.0.6: backgrounds 0.25, 0.3, 0.5, 0.9, 0.999,
        // 0.0039 come out as 63, 76, 127, 229, 254, 0 (floor of 255 x).
        for (value, level) in [
            (0.25, 63),
            (0.3, 76),
            (0.5, 127),
            (0.9, 229),
            (0.999, 254),
            (0.0039, 0),
            (1.0, 255),
            (7.0, 255),
            (-1.0, 0),
        ] {
            assert_eq!(encode_channel(value, 1.0), level, "{value}");
        }
    }

    #[test]
    fn jpeg_round_trips_approximately() {
        let scratch = ScratchDir::new("roundtripjpg");
        // Smooth content: JPEG's error at quality 95 stays small there.
        let mut image = RgbImage::new(32, 16, Color::ZERO);
        for y in 0..16 {
            for x in 0..32 {
                *image.pixel_mut(x, y) = Color::new(x as f32 / 31.0, y as f32 / 15.0, 0.5);
            }
        }
        let path = scratch.0.join("a.jpg");
        write_image(&path, &image, 1.0).unwrap();
        let back = read_image(&path).unwrap();
        assert_eq!((back.width, back.height), (32, 16));
        let mean_error: f32 = image
            .pixels
            .iter()
            .zip(&back.pixels)
            .map(|(a, b)| (*a - *b).abs().average())
            .sum::<f32>()
            / image.pixels.len() as f32;
        assert!(mean_error < 0.02, "mean error {mean_error}");
    }

    #[test]
    fn exr_round_trip_is_bit_exact_and_keeps_out_of_range_values() {
        let scratch = ScratchDir::new("roundtripexr");
        let mut image = test_image();
        image.pixels[0] = Color::new(1234.5678, -0.25, 1e-30);
        image.pixels[1] = Color::new(std::f32::consts::PI, 0.1, 65504.0 * 3.0);
        let path = scratch.0.join("a.exr");
        // Gamma must not touch EXR.
        write_image(&path, &image, 2.2).unwrap();
        let back = read_image(&path).unwrap();
        assert_eq!((back.width, back.height), (image.width, image.height));
        for (a, b) in image.pixels.iter().zip(&back.pixels) {
            for i in 0..3 {
                assert_eq!(a[i].to_bits(), b[i].to_bits(), "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn layers_are_written_beside_the_image_and_read_back_exactly() {
        use exr::prelude::{read, FlatSamples, ReadChannels, ReadLayers};
        let scratch = ScratchDir::new("layersexr");
        let image = test_image();
        let mut other = test_image();
        for c in &mut other.pixels {
            *c = Color::new(c.z * 3.0, -c.x, 0.5);
        }
        let path = scratch.0.join("a.exr");
        write_exr_with_layers(
            &path,
            &image,
            &[(&["n.X", "n.Y", "n.Z"], &other), (&["d.Z"], &image)],
        )
        .unwrap();
        // The image reads back as the image.
        assert!(read_image(&path).unwrap().pixels == image.pixels);
        let file = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_file(&path)
            .unwrap();
        let channel = |name: &str| -> Vec<f32> {
            let found = file.layer_data.channel_data.list.iter();
            let found = found.clone().find(|c| c.name.to_string() == name);
            match &found
                .unwrap_or_else(|| panic!("no channel {name}"))
                .sample_data
            {
                FlatSamples::F32(v) => v.clone(),
                _ => panic!("{name} is not f32"),
            }
        };
        let component = |i: &RgbImage, k: usize| i.pixels.iter().map(|c| c[k]).collect::<Vec<_>>();
        assert_eq!(channel("n.X"), component(&other, 0));
        assert_eq!(channel("n.Y"), component(&other, 1));
        assert_eq!(channel("n.Z"), component(&other, 2));
        assert_eq!(channel("d.Z"), component(&image, 0));
        // A layer of another size, or a format without layers, is refused.
        let small = RgbImage {
            width: 1,
            height: 1,
            pixels: vec![Color::new(0.0, 0.0, 0.0)],
        };
        assert!(write_exr_with_layers(&path, &image, &[(&["d.Z"], &small)]).is_err());
        assert!(write_exr_with_layers(&scratch.0.join("a.png"), &image, &[]).is_err());
    }

    #[test]
    fn gamma_applies_to_eight_bit_output_only() {
        let scratch = ScratchDir::new("gamma");
        let image = RgbImage::new(2, 1, Color::new(0.25, 0.5, 1.0));
        let path = scratch.0.join("g.ppm");
        write_image(&path, &image, 2.0).unwrap();
        let bytes = fs::read(&path).unwrap();
        let header = b"P6\n2 1\n255\n";
        assert_eq!(&bytes[..header.len()], header);
        // 0.25^(1/2) = 0.5 → 127.5 → 127; 0.5^(1/2) = 0.7071 → 180.3 → 180.
        assert_eq!(&bytes[header.len()..], &[127, 180, 255, 127, 180, 255]);
    }

    #[test]
    fn eight_bit_output_clamps_and_blackens_nan() {
        let scratch = ScratchDir::new("clamp");
        let image = RgbImage {
            width: 2,
            height: 1,
            pixels: vec![Color::new(-3.0, 7.0, f32::NAN), Color::new(0.5, 1.0, 0.0)],
        };
        let path = scratch.0.join("c.ppm");
        write_image(&path, &image, 1.0).unwrap();
        let bytes = fs::read(&path).unwrap();
        assert_eq!(&bytes[bytes.len() - 6..], &[0, 255, 0, 127, 255, 0]);
    }

    #[test]
    fn no_temporary_files_are_left_behind() {
        let scratch = ScratchDir::new("notemp");
        let image = test_image();
        for name in ["a.ppm", "a.png", "a.jpg", "a.exr"] {
            write_image(&scratch.0.join(name), &image, 1.0).unwrap();
            // Overwriting an existing file replaces it in place.
            write_image(&scratch.0.join(name), &image, 1.0).unwrap();
        }
        assert_eq!(scratch.entries(), ["a.exr", "a.jpg", "a.png", "a.ppm"]);
    }

    #[test]
    fn a_failed_write_leaves_no_file_and_keeps_the_old_one() {
        let scratch = ScratchDir::new("failwrite");
        let good = test_image();
        let path = scratch.0.join("keep.png");
        write_image(&path, &good, 1.0).unwrap();
        let before = fs::read(&path).unwrap();
        // An image whose pixel count does not match its size cannot be written.
        let broken = RgbImage {
            width: 4,
            height: 4,
            pixels: vec![Color::ONE; 3],
        };
        assert!(matches!(
            write_image(&path, &broken, 1.0),
            Err(Error::File { .. })
        ));
        assert_eq!(fs::read(&path).unwrap(), before);
        assert_eq!(scratch.entries(), ["keep.png"]);
    }

    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_permissions_and_a_read_only_one_is_kept() {
        use std::os::unix::fs::PermissionsExt;
        let scratch = ScratchDir::new("modes");
        let image = test_image();
        let private = scratch.0.join("private.png");
        fs::write(&private, b"old").unwrap();
        fs::set_permissions(&private, fs::Permissions::from_mode(0o600)).unwrap();
        write_image(&private, &image, 1.0).unwrap();
        let mode = fs::metadata(&private).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        assert!(read_image(&private).is_ok());
        let kept = scratch.0.join("kept.exr");
        fs::write(&kept, b"old").unwrap();
        fs::set_permissions(&kept, fs::Permissions::from_mode(0o444)).unwrap();
        let error = write_image(&kept, &image, 1.0).unwrap_err();
        assert!(error.to_string().contains("read-only"), "{error}");
        assert_eq!(fs::read(&kept).unwrap(), b"old");
        assert_eq!(scratch.entries(), ["kept.exr", "private.png"]);
    }

    /// Links planted at the temporaries' predictable names (`.NAME.PID.N.tmp`)
    /// are neither followed nor a failure: the next free number is taken,
    /// and the files the links name are neither created nor changed.
    #[cfg(unix)]
    #[test]
    fn links_planted_at_temporary_names_are_passed_over_not_followed() {
        let scratch = ScratchDir::new("planted");
        let output = scratch.0.join("out.png");
        let victim = scratch.0.join("victim");
        fs::write(&victim, b"keep").unwrap();
        for n in 0..3 {
            let target = if n == 1 {
                scratch.0.join("absent")
            } else {
                victim.clone()
            };
            std::os::unix::fs::symlink(&target, crate::files::temporary_beside(&output, n))
                .unwrap();
        }
        let mut next = 0..;
        let (temporary, _listed, _file) =
            create_temporary_beside(&output, || next.next().unwrap()).unwrap();
        assert_eq!(temporary, crate::files::temporary_beside(&output, 3));
        assert!(fs::symlink_metadata(&temporary).unwrap().is_file());
        assert_eq!(fs::read(&victim).unwrap(), b"keep");
        assert!(!scratch.0.join("absent").exists());
    }

    /// In a sticky, world-writable folder (like /tmp) a link of another
    /// user's is not written through (it would replace the file it names,
    /// of their choosing), and a replaced file of theirs lends the image no
    /// set-id or world-writable bits. Needs root (to give files away).
    #[cfg(unix)]
    #[test]
    fn another_users_link_or_mode_in_a_shared_folder_is_not_taken() {
        use std::os::unix::fs::{lchown, PermissionsExt};
        let scratch = ScratchDir::new("shared");
        fs::set_permissions(&scratch.0, fs::Permissions::from_mode(0o1777)).unwrap();
        let victim = scratch.0.join("victim.png");
        fs::write(&victim, b"keep").unwrap();
        let link = scratch.0.join("out.png");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        let nobody = 65534;
        if lchown(&link, Some(nobody), Some(nobody)).is_err() {
            eprintln!("skipped: not root, cannot give a link away");
            return;
        }
        let error = write_image(&link, &test_image(), 1.0).unwrap_err();
        assert!(
            error
                .to_string()
                .contains("symbolic link of another user's"),
            "{error}"
        );
        assert_eq!(fs::read(&victim).unwrap(), b"keep");
        // Our own link there is written through, as before.
        lchown(&link, Some(0), Some(0)).unwrap();
        write_image(&link, &test_image(), 1.0).unwrap();
        assert!(read_image(&victim).is_ok());
        let theirs = scratch.0.join("theirs.png");
        fs::write(&theirs, b"old").unwrap();
        fs::set_permissions(&theirs, fs::Permissions::from_mode(0o6777)).unwrap();
        lchown(&theirs, Some(nobody), Some(nobody)).unwrap();
        write_image(&theirs, &test_image(), 1.0).unwrap();
        let mode = fs::metadata(&theirs).unwrap().permissions().mode();
        assert_eq!(mode & 0o7002, 0, "{mode:o}");
    }

    #[test]
    fn writing_into_a_missing_folder_fails_cleanly() {
        let scratch = ScratchDir::new("missingdir");
        let path = scratch.0.join("no/such/folder/out.png");
        match write_image(&path, &test_image(), 1.0) {
            Err(Error::File { path: p, message }) => {
                assert!(p.ends_with("out.png"), "{p}");
                assert!(message.contains("cannot create"), "{message}");
            }
            other => panic!("expected a file error, got {other:?}"),
        }
        assert!(scratch.entries().is_empty());
    }

    #[test]
    fn bad_gamma_is_a_usage_error() {
        let scratch = ScratchDir::new("badgamma");
        for gamma in [0.0, -1.0, f32::NAN] {
            assert!(matches!(
                write_image(&scratch.0.join("x.png"), &test_image(), gamma),
                Err(Error::Usage(_))
            ));
        }
        assert!(scratch.entries().is_empty());
    }
}
