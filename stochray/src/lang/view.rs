//! Viewing and render options (`yacc.y`: `Eyep Lookp Up Fov Screen Aperture
//! Focaldist Sample Background Maxdepth Cutoff Outfile`).
//!
//! ```text
//! eyep X Y Z            lookp X Y Z           up X Y Z
//! fov H [V]             screen W H            (resolution is a synonym)
//! aperture A            focaldist D
//! sample N [jitter|nojitter]                  (stochray also reads 'samples')
//! background R G B      maxdepth N            cutoff C | cutoff R G B
//! outfile NAME
//! frames N              starttime T           framelength L
//! shutter S
//! window XMIN XMAX YMIN YMAX                  crop LEFT RIGHT BOTTOM TOP
//! eyesep D              contrast R G B        shadowtransp
//! report [verbose] [quiet] [FREQ] [FILE]
//! ```
//!
//! Integers are Rayshade's `IExpr`: any number, truncated toward zero.

use super::keywords::is_rayshade_keyword;
use super::parser::Parser;
use super::token::{TokenKind, TokenSource};
use crate::error::{Error, Result, SourceLocation, Warning};
use crate::render::MAX_FILTER_WIDTH;
use crate::scene::description::PixelFilterDesc;

/// Limits that keep a malformed file from asking for absurd amounts of memory or
/// time; far beyond any real scene.
const MAX_RESOLUTION: u32 = 32768;
pub const MAX_SAMPLES: u32 = 256;
pub const MAX_DEPTH: u32 = 1000;
/// More frames than this is surely a typo (a day of film at 24 frames a second).
pub const MAX_FRAMES: u32 = 24 * 3600 * 24;

impl<S: TokenSource> Parser<S> {
    /// `eyep POINT [Transforms]`: Rayshade's grammar takes transforms after the
    /// eye (`Eyep: tEYEP Vector Transforms`) but its action never applies
    /// them, so they are read and ignored here too, with a warning.
    pub(super) fn parse_eyep(&mut self, location: SourceLocation) -> Result<()> {
        self.scene.camera.eye = self.expect_vector("the eye position")?;
        if let Some(word) = self.peek_word()? {
            if super::objects::TRANSFORMS.contains(&word.as_str()) {
                let at = self.peek()?.location.clone();
                self.parse_transforms()?;
                self.scene.warnings.push(Warning {
                    location: at,
                    message: "transforms after 'eyep' are ignored, as Rayshade ignores them".into(),
                });
            }
        }
        self.camera_location = Some(location);
        Ok(())
    }

    pub(super) fn parse_lookp(&mut self, location: SourceLocation) -> Result<()> {
        self.scene.camera.look = self.expect_vector("the look point")?;
        self.camera_location = Some(location);
        Ok(())
    }

    pub(super) fn parse_up(&mut self, location: SourceLocation) -> Result<()> {
        self.scene.camera.up = self.expect_vector("the up vector")?;
        self.camera_location = Some(location);
        Ok(())
    }

    pub(super) fn parse_fov(&mut self) -> Result<()> {
        self.scene.camera.hfov = self.expect_angle("the horizontal field of view")?;
        self.scene.camera.vfov = if self.next_starts_number()? {
            Some(self.expect_angle("the vertical field of view")?)
        } else {
            None
        };
        Ok(())
    }

    fn expect_angle(&mut self, what: &str) -> Result<f32> {
        let (degrees, location) = self.expect_number_at(what)?;
        if !(degrees > 0.0 && degrees < 180.0) {
            return Err(Error::scene(
                &location,
                format!("{what} must be between 0 and 180 degrees (got {degrees})"),
            ));
        }
        Ok(degrees)
    }

    pub(super) fn parse_screen(&mut self) -> Result<()> {
        let width = self.expect_count("the image width", 1, MAX_RESOLUTION)?;
        let height = self.expect_count("the image height", 1, MAX_RESOLUTION)?;
        self.scene.render.width = width;
        self.scene.render.height = height;
        Ok(())
    }

    pub(super) fn parse_aperture(&mut self) -> Result<()> {
        self.scene.camera.aperture =
            self.with_far_clamped(|p| p.expect_non_negative("the aperture"))?;
        Ok(())
    }

    /// Any number, as Rayshade reads it: without an aperture it is never
    /// used (a program's `focaldist 0` renders), and with one a distance of
    /// zero or less aims the lens rays as Rayshade's formula does.
    pub(super) fn parse_focaldist(&mut self) -> Result<()> {
        let focal = self.with_far_clamped(|p| p.expect_number("the focal distance"))?;
        self.scene.camera.focal_dist = Some(focal);
        Ok(())
    }

    pub(super) fn parse_samples(&mut self) -> Result<()> {
        self.scene.render.samples = self.expect_count("the number of samples", 1, MAX_SAMPLES)?;
        if self.eat_word("jitter")? {
            self.scene.render.jitter = true;
        } else if self.eat_word("nojitter")? {
            self.scene.render.jitter = false;
        }
        Ok(())
    }

    pub(super) fn parse_background(&mut self) -> Result<()> {
        self.scene.render.background = self.expect_color("the background colour")?;
        Ok(())
    }

    /// Rayshade takes any depth, and its cutoff (0.002 by default) ends a
    /// ray tree long before 1000 levels unless a surface reflects or
    /// transmits fully; there its own recursion overflows its stack
    /// (measured: two facing mirrors of `reflect 1` at `maxdepth 1000`). So
    /// a larger depth is clamped to [`MAX_DEPTH`] with a warning: the same
    /// image wherever Rayshade renders one, and a bounded stack here.
    pub(super) fn parse_maxdepth(&mut self) -> Result<()> {
        let (value, at) = self.expect_number_at("the maximum depth")?;
        if value.is_nan() || value.trunc() < 0.0 {
            return Err(Error::scene(
                &at,
                format!("the maximum depth must not be negative (got {value})"),
            ));
        }
        let depth = value.trunc().min(u32::MAX as f32) as u32;
        if depth > MAX_DEPTH {
            self.scene.warnings.push(Warning {
                location: at,
                message: format!(
                    "maxdepth {depth} taken as {MAX_DEPTH}: Rayshade's cutoff ends its ray \
                     trees before that (where a surface reflects fully, Rayshade itself \
                     overflows its stack)"
                ),
            });
        }
        self.scene.render.max_depth = depth.min(MAX_DEPTH);
        Ok(())
    }

    pub(super) fn parse_cutoff(&mut self) -> Result<()> {
        self.scene.render.cutoff = self.expect_intensity("the cutoff")?;
        Ok(())
    }

    pub(super) fn parse_outfile(&mut self) -> Result<()> {
        // Written where the renderer runs, as Rayshade does: not resolved.
        let (name, location) = self.expect_file_name("the output file")?;
        self.scene.render.outfile = Some(name);
        self.scene.image.outfile_location = Some(location);
        Ok(())
    }

    /// Rayshade's `frames N`: the number of frames of the animation.
    pub(super) fn parse_frames(&mut self) -> Result<()> {
        self.scene.animation.frames = self.expect_count("the number of frames", 1, MAX_FRAMES)?;
        Ok(())
    }

    /// Rayshade's `starttime T`: the time at which frame 0 starts.
    pub(super) fn parse_starttime(&mut self) -> Result<()> {
        self.scene.animation.start_time = self.expect_number("the start time")?;
        Ok(())
    }

    /// Rayshade's `framelength L`: the time between the starts of two frames.
    pub(super) fn parse_framelength(&mut self) -> Result<()> {
        self.scene.animation.frame_length = self.expect_non_negative("the frame length")?;
        Ok(())
    }

    /// Rayshade's `shutter S`: how long the shutter is open in each frame.
    pub(super) fn parse_shutter(&mut self) -> Result<()> {
        self.scene.animation.shutter = self.expect_non_negative("the shutter time")?;
        Ok(())
    }

    /// `window XMIN XMAX YMIN YMAX`: pixel numbers, bounds included (an
    /// empty or inverted window is refused here; the bounds are checked
    /// against the resolution when the render starts, since `screen` may follow).
    pub(super) fn parse_window(&mut self, location: SourceLocation) -> Result<()> {
        let mut bounds = [0u32; 4];
        for (bound, what) in bounds.iter_mut().zip(["left", "right", "bottom", "top"]) {
            *bound = self.expect_count(&format!("the window's {what} pixel"), 0, MAX_RESOLUTION)?;
        }
        let [left, right, bottom, top] = bounds;
        if left > right || bottom > top {
            return Err(Error::scene(
                &location,
                format!(
                    "window {left} {right} {bottom} {top} is empty: it is XMIN XMAX YMIN YMAX, \
                     each low before high (bounds included)"
                ),
            ));
        }
        self.scene.image.window = Some(bounds);
        self.scene.image.window_location = Some(location);
        Ok(())
    }

    /// `crop LEFT RIGHT BOTTOM TOP`: fractions of the window (Rayshade orders
    /// and clamps them).
    /// `crop LEFT RIGHT BOTTOM TOP`: a pair written high before low is
    /// swapped, as Rayshade swaps it without a word; here with a warning.
    pub(super) fn parse_crop(&mut self) -> Result<()> {
        let at = self.peek()?.location.clone();
        let mut fractions = [0f32; 4];
        for (fraction, what) in fractions.iter_mut().zip(["left", "right", "bottom", "top"]) {
            *fraction = self.expect_number(&format!("the crop's {what} fraction"))?;
        }
        if let Some(swapped) = crate::render::swapped_crop_pairs(&fractions) {
            self.scene.warnings.push(Warning {
                location: at,
                message: format!("crop {swapped}; rendered swapped, as Rayshade does"),
            });
        }
        self.scene.image.crop = Some(fractions);
        Ok(())
    }

    pub(super) fn parse_eyesep(&mut self) -> Result<()> {
        // A negative separation swaps the eyes; Rayshade takes it as written.
        let eyesep = self.with_far_clamped(|p| p.expect_number("the eye separation"))?;
        self.scene.image.eyesep = Some(eyesep);
        Ok(())
    }

    /// `contrast R G B`: render with Rayshade's adaptive refinement.
    pub(super) fn parse_contrast(&mut self) -> Result<()> {
        self.scene.image.contrast = Some(self.expect_color("the contrast threshold")?);
        Ok(())
    }

    /// `filter box [WIDTH]` or `filter gauss [WIDTH]`: the pixel filter
    /// (Rayshade's box, or its Gaussian, default width 1.8); the command
    /// line's `--filter`/`-g` override it.
    pub(super) fn parse_filter(&mut self) -> Result<()> {
        let gaussian = if self.eat_word("box")? {
            false
        } else if self.eat_word("gauss")? {
            true
        } else {
            let token = self.peek()?;
            return Err(Error::scene(
                &token.location,
                format!(
                    "expected 'box' or 'gauss' after 'filter', found {}",
                    token.kind
                ),
            ));
        };
        let width = if self.next_starts_number()? {
            let (width, location) = self.expect_number_at("the filter width")?;
            if !(width > 0.0 && width <= MAX_FILTER_WIDTH) {
                return Err(Error::scene(
                    &location,
                    format!(
                        "the filter width must be in (0, {MAX_FILTER_WIDTH}] pixels, not {width}"
                    ),
                ));
            }
            Some(width)
        } else {
            None
        };
        self.scene.image.filter = Some(PixelFilterDesc { gaussian, width });
        Ok(())
    }

    /// `shadowtransp`: toggles whether shadow rays see through transparent objects.
    pub(super) fn parse_shadowtransp(&mut self) -> Result<()> {
        let image = &mut self.scene.image;
        image.shadow_transparency = !image.shadow_transparency;
        Ok(())
    }

    /// `report [verbose] [quiet] [FREQ] [FILE]`: verbose prints the scene's
    /// statistics, quiet silences progress; the frequency and statistics file
    /// of Rayshade's line-by-line reports have no use beside a progress bar
    /// and are read and ignored.
    pub(super) fn parse_report(&mut self) -> Result<()> {
        if self.eat_word("verbose")? {
            self.scene.image.verbose = true;
        }
        if self.eat_word("quiet")? {
            self.scene.image.quiet = true;
        }
        if self.next_starts_number()? {
            self.expect_count("the report frequency", 0, u32::MAX)?;
        }
        let is_file = match &self.peek()?.kind {
            TokenKind::Path(_) => true,
            TokenKind::Word(w) => !is_rayshade_keyword(w),
            _ => false,
        };
        if is_file {
            self.expect_file_name("the statistics file")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::parse_str;
    use crate::scene::animation::AnimationSettings;
    use std::path::Path;

    fn animation(text: &str) -> Result<AnimationSettings, String> {
        parse_str(&format!("{text}\nsphere 1 0 0 0"), "v.ray", Path::new(""))
            .map(|scene| scene.animation)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn animation_settings_are_read() {
        assert_eq!(animation(""), Ok(AnimationSettings::default()));
        let a = animation("frames 24 starttime (1/2) framelength 0.25 shutter 0.1").unwrap();
        assert_eq!(
            (a.frames, a.start_time, a.frame_length, a.shutter),
            (24, 0.5, 0.25, 0.1)
        );
        // Counts are truncated like Rayshade's IExpr.
        assert_eq!(animation("frames 3.9").unwrap().frames, 3);
        assert_eq!(animation("starttime -2").unwrap().start_time, -2.0);
    }

    #[test]
    fn bad_animation_settings_are_located_errors() {
        assert_eq!(
            animation("frames 0").unwrap_err(),
            format!(
                "v.ray:1:8: the number of frames must be between 1 and {} (got 0)",
                super::MAX_FRAMES
            )
        );
        assert_eq!(
            animation("shutter -1").unwrap_err(),
            "v.ray:1:9: the shutter time must not be negative (got -1)"
        );
        assert_eq!(
            animation("framelength -0.5").unwrap_err(),
            "v.ray:1:13: the frame length must not be negative (got -0.5)"
        );
        assert!(animation("shutter (time)")
            .unwrap_err()
            .contains("cannot vary with time"));
    }
}

#[cfg(test)]
mod option_tests {
    use std::path::Path;

    use crate::math::Color;

    fn parse(source: &str) -> crate::scene::description::SceneDescription {
        crate::lang::parse_str(source, "o.ray", Path::new("")).unwrap()
    }

    #[test]
    fn transforms_after_eyep_are_read_and_ignored_as_in_rayshade() {
        // Rayshade 4.0.6 renders `eyep 0 -8 3 rotate 0 0 1 40` exactly as
        // `eyep 0 -8 3` (checked on its output): the grammar reads the
        // transforms, the action never applies them.
        let d = parse("eyep 0 -8 3 rotate 0 0 1 40 translate 1 2 3\nsphere 1 0 0 0\n");
        assert_eq!(d.camera.eye, crate::math::Vec3::new(0.0, -8.0, 3.0));
        assert_eq!(d.warnings.len(), 1);
        assert_eq!(d.warnings[0].location.to_string(), "o.ray:1:13");
        assert_eq!(parse("eyep 0 -8 3\nsphere 1 0 0 0\n").warnings.len(), 0);
    }

    #[test]
    fn window_crop_and_eyesep_are_read() {
        let d = parse("window 10 19 0 4\ncrop 0.5 1 0 (1/4)\neyesep 0.25\nsphere 1 0 0 0\n");
        assert_eq!(d.image.window, Some([10, 19, 0, 4]));
        assert_eq!(d.image.crop, Some([0.5, 1.0, 0.0, 0.25]));
        assert_eq!(d.image.eyesep, Some(0.25));
        assert!(d.warnings.is_empty());
    }

    #[test]
    fn focaldist_and_eyesep_take_any_number_as_rayshade_does() {
        // Rayshade 4.0.6 renders each of these (measured): `focaldist 0`
        // without an aperture is the plain pinhole image, and a negative
        // `eyesep` only swaps the eyes of a stereo pair.
        for (text, focal) in [("focaldist 0", 0.0), ("focaldist -3", -3.0)] {
            let d = parse(&format!("{text}\nsphere 1 0 0 0\n"));
            assert_eq!(d.camera.focal_dist, Some(focal), "{text}");
        }
        let d = parse("eyesep -0.5\nsphere 1 0 0 0\n");
        assert_eq!(d.image.eyesep, Some(-0.5));
    }

    #[test]
    fn contrast_shadowtransp_and_report_are_read() {
        let d = parse(
            "contrast 0.1 0.2 0.3\nshadowtransp\nreport verbose 10 stats.txt\n\
             sphere 1 0 0 0\n",
        );
        assert_eq!(d.image.contrast, Some(Color::new(0.1, 0.2, 0.3)));
        assert!(!d.image.shadow_transparency);
        assert!(d.image.verbose && !d.image.quiet);
        assert!(d.warnings.is_empty());
        // A second toggle restores Rayshade's default.
        let d = parse("shadowtransp shadowtransp report quiet\nsphere 1 0 0 0\n");
        assert!(d.image.shadow_transparency && d.image.quiet && !d.image.verbose);
        // A bad window is an error where it is.
        let e = crate::lang::parse_str("window 1 2 x 4\n", "o.ray", Path::new("")).unwrap_err();
        assert!(e.to_string().starts_with("o.ray:1:12: "), "{e}");
        // An empty or inverted one too, at its statement.
        for window in ["window 5 2 5 2", "window 2 5 5 2", "window 5 2 2 5"] {
            let text = format!("screen 8 8\n  {window}\nsphere 1 0 0 0\n");
            let e = crate::lang::parse_str(&text, "o.ray", Path::new("")).unwrap_err();
            assert!(e.to_string().starts_with("o.ray:2:3: window "), "{e}");
        }
        let d = parse("window 3 3 4 4\nsphere 1 0 0 0\n");
        assert_eq!(d.image.window, Some([3, 3, 4, 4]), "one pixel is a window");
    }
}
