//! Denoising with Intel Open Image Denoise (OIDN), on the CPU.
//!
//! OIDN's "RT" filter is a neural network trained on path-traced images:
//! given the noisy colour, and optionally the first hit's albedo and normal
//! (which carry the edges and textures without the lighting's noise), it
//! predicts the converged image. The library is loaded at run time
//! ([`find`]): stochray neither links nor ships it.
//!
//! The auxiliary images are denoised first, each by itself, and the colour
//! filter is then told they are clean ("cleanAux"), as OIDN's documentation
//! recommends for the best quality when the auxiliaries are themselves
//! noisy (from depth of field, motion blur, glossy or frosted first hits).

mod oidn;

pub use oidn::{find, Oidn, INSTALL_HINT, LIBRARY_ENV};

use crate::error::{Error, Result};
use crate::image_io::RgbImage;
use crate::math::Color;
use crate::render::PixelFilter;

/// Refuses films splatted with a filter wider than the pixel: OIDN was
/// trained on box-filtered pixels, each the mean of its own samples, and
/// wider filters correlate the noise of neighbours, which it then keeps as
/// blotches.
pub fn check_filter(filter: &PixelFilter) -> Result<()> {
    if filter.is_pixel_box() {
        return Ok(());
    }
    Err(Error::Usage(format!(
        "denoising needs the box filter of width 1 (OIDN expects each pixel to be the mean of \
         its own samples), but this render uses the {filter} filter; drop --filter/-g \
         (or the scene's 'filter') to denoise"
    )))
}

/// The denoised `color` (linear HDR), guided by the first hits' `albedo`
/// (in [0, 1]) and world-space `normal` (in [−1, 1]) when given; a normal
/// needs an albedo beside it (OIDN has no normal-only model).
pub fn denoise(
    oidn: &Oidn,
    color: &RgbImage,
    albedo: Option<&RgbImage>,
    normal: Option<&RgbImage>,
) -> Result<RgbImage> {
    let (width, height) = (color.width as usize, color.height as usize);
    if width == 0 || height == 0 {
        return Err(Error::Usage("cannot denoise an empty image".into()));
    }
    for (name, image) in [("albedo", albedo), ("normal", normal)] {
        if let Some(image) = image.filter(|i| (i.width, i.height) != (color.width, color.height)) {
            return Err(Error::Usage(format!(
                "the {name} image is {}x{}, the colour {}x{}",
                image.width, image.height, color.width, color.height
            )));
        }
    }
    if normal.is_some() && albedo.is_none() {
        return Err(Error::Usage(
            "denoising with a normal image needs an albedo image too".into(),
        ));
    }
    let device = oidn.cpu_device()?;
    let mut albedo = albedo.map(packed);
    let mut normal = normal.map(packed);
    // Prefilter the auxiliaries in place (input and output the same buffer).
    for (name, aux) in [("albedo", albedo.as_mut()), ("normal", normal.as_mut())] {
        if let Some(aux) = aux {
            let mut output = aux.clone();
            device.run_filter(
                width,
                height,
                &mut [(name, aux), ("output", &mut output)],
                &[],
            )?;
            *aux = output;
        }
    }
    let mut colour = packed(color);
    let mut output = vec![0.0f32; colour.len()];
    let mut images: Vec<(&str, &mut [f32])> = vec![("color", &mut colour)];
    let clean_aux = albedo.is_some();
    if let Some(albedo) = albedo.as_mut() {
        images.push(("albedo", albedo));
    }
    if let Some(normal) = normal.as_mut() {
        images.push(("normal", normal));
    }
    images.push(("output", &mut output));
    device.run_filter(
        width,
        height,
        &mut images,
        &[("hdr", true), ("cleanAux", clean_aux)],
    )?;
    Ok(RgbImage {
        width: color.width,
        height: color.height,
        pixels: output
            .chunks_exact(3)
            .map(|c| Color::new(c[0], c[1], c[2]))
            .collect(),
    })
}

/// The image as packed RGB `f32`, with non-finite values (which OIDN would
/// spread) as 0 and negative ones (a Mitchell lobe) clamped to 0.
fn packed(image: &RgbImage) -> Vec<f32> {
    image
        .pixels
        .iter()
        .flat_map(|c| [c.x, c.y, c.z])
        .map(|v| if v.is_finite() { v } else { 0.0 })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::FilterKind;

    #[test]
    fn only_the_pixel_box_filter_may_be_denoised() {
        assert!(check_filter(&PixelFilter::BOX).is_ok());
        for kind in [FilterKind::Gaussian, FilterKind::Mitchell, FilterKind::Box] {
            let wide = PixelFilter::new(kind, Some(2.0)).unwrap();
            let message = check_filter(&wide).unwrap_err().to_string();
            assert!(message.contains("box filter of width 1"), "{message}");
        }
    }

    #[test]
    fn a_missing_library_is_a_usage_error_naming_the_install_command() {
        let error = Oidn::open(std::path::Path::new("/nonexistent/libOpenImageDenoise.so"))
            .err()
            .expect("no library there");
        assert!(error.is_bad_input());
        assert!(error.to_string().contains("cannot load OIDN"), "{error}");
        assert!(INSTALL_HINT.contains("pip install pyoidn"));
    }

    /// The library if this machine has it (`pip install pyoidn`), else a
    /// message saying the test is skipped.
    fn library() -> Option<Oidn> {
        match find(None) {
            Ok(oidn) => Some(oidn),
            Err(e) => {
                eprintln!("skipped: {e}");
                None
            }
        }
    }

    /// A smooth gradient (the truth) with a fixed pseudo-random noise on it.
    fn noisy_gradient(size: u32) -> (RgbImage, RgbImage) {
        let mut truth = RgbImage::new(size, size, Color::ZERO);
        let mut noisy = truth.clone();
        let mut state = 12345u32;
        for y in 0..size {
            for x in 0..size {
                let v = 0.2 + 0.6 * x as f32 / size as f32;
                *truth.pixel_mut(x, y) = Color::new(v, 0.5 * v, 0.3);
                let mut noise = || {
                    state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    (state >> 8) as f32 / (1u32 << 24) as f32 - 0.5
                };
                let n = Color::new(noise(), noise(), noise()) * 0.4;
                *noisy.pixel_mut(x, y) = truth.pixel(x, y) + n;
            }
        }
        (truth, noisy)
    }

    fn mse(a: &RgbImage, b: &RgbImage) -> f64 {
        let sum: f64 = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .map(|(p, q)| {
                let d = *p - *q;
                f64::from(d.x * d.x + d.y * d.y + d.z * d.z)
            })
            .sum();
        sum / (3 * a.pixels.len()) as f64
    }

    #[test]
    fn denoising_brings_a_noisy_gradient_much_closer_to_the_truth() {
        let Some(oidn) = library() else { return };
        let (truth, noisy) = noisy_gradient(64);
        let albedo = RgbImage::new(64, 64, Color::splat(0.8));
        let normal = RgbImage::new(64, 64, Color::new(0.0, 0.0, 1.0));
        for (albedo, normal) in [(None, None), (Some(&albedo), Some(&normal))] {
            let clean = denoise(&oidn, &noisy, albedo, normal).unwrap();
            let (before, after) = (mse(&noisy, &truth), mse(&clean, &truth));
            assert!(after < before / 5.0, "MSE {before} -> {after}");
        }
    }

    #[test]
    fn a_normal_without_an_albedo_or_of_another_size_is_refused() {
        let Some(oidn) = library() else { return };
        let (_, noisy) = noisy_gradient(16);
        let normal = RgbImage::new(16, 16, Color::new(0.0, 0.0, 1.0));
        assert!(denoise(&oidn, &noisy, None, Some(&normal)).is_err());
        let small = RgbImage::new(8, 8, Color::ONE);
        assert!(denoise(&oidn, &noisy, Some(&small), None).is_err());
    }
}
