//! Rayshade's `window` and `crop` (which pixels to render) and `eyesep`
//! stereo pairs (`viewing.c`).

use super::Region;
use crate::scene::description::CameraDesc;

/// The pixels Rayshade renders for `window XMIN XMAX YMIN YMAX` and
/// `crop LEFT RIGHT BOTTOM TOP` (`ViewingSetup`): the crop fractions are
/// applied inside the window (whole screen by default, bounds included),
/// truncated to whole pixels as Rayshade truncates them. y counts from the
/// top row, as in Rayshade 4.0.6 built without the Utah Raster Toolkit (its
/// plain image output is written top row first, and its screen's row 0 is
/// the top: viewing.c flips the screen's y for it), and as stochray's film
/// does.
pub fn window_region(
    width: u32,
    height: u32,
    window: Option<[u32; 4]>,
    crop: Option<[f32; 4]>,
) -> Result<Region, String> {
    let [wx0, wx1, wy0, wy1] = window.unwrap_or([0, width - 1, 0, height - 1]);
    if wx0 > wx1 || wy0 > wy1 || wx1 >= width || wy1 >= height {
        return Err(format!(
            "window {wx0} {wx1} {wy0} {wy1} is not inside the {width}x{height} image \
             (x from 0 to {}, y from 0 to {}, low before high)",
            width - 1,
            height - 1
        ));
    }
    let [mut left, mut right, mut bottom, mut top] = crop.unwrap_or([0.0, 1.0, 0.0, 1.0]);
    if !(left.is_finite() && right.is_finite() && bottom.is_finite() && top.is_finite()) {
        return Err("crop fractions must be finite".to_owned());
    }
    // Rayshade orders each pair and clamps it to [0, 1].
    if left > right {
        std::mem::swap(&mut left, &mut right);
    }
    if bottom > top {
        std::mem::swap(&mut bottom, &mut top);
    }
    let (left, right) = (left.max(0.0), right.min(1.0));
    let (bottom, top) = (bottom.max(0.0), top.min(1.0));
    let span_x = (wx1 - wx0) as f32;
    let span_y = (wy1 - wy0) as f32;
    let x0 = wx0 + (left * span_x) as u32;
    let x1 = wx0 + (right * span_x) as u32;
    let y0 = wy0 + (bottom * span_y) as u32;
    let y1 = wy0 + (top * span_y) as u32;
    Ok(Region {
        x0,
        x1: x1 + 1,
        y0,
        y1: y1 + 1,
    })
}

/// What a crop written with a pair high before low says, for a warning
/// ("left 0.8 is right of right 0.2"), or `None` if both pairs are in order.
/// [`window_region`] swaps such a pair, as Rayshade does.
pub fn swapped_crop_pairs(crop: &[f32; 4]) -> Option<String> {
    let [left, right, bottom, top] = *crop;
    let mut said = Vec::new();
    if left > right {
        said.push(format!("left {left} is right of right {right}"));
    }
    if bottom > top {
        said.push(format!("bottom {bottom} is above top {top}"));
    }
    (!said.is_empty()).then(|| said.join(" and "))
}

/// Which eye of a stereo pair (`-l`, `-r`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Eye {
    Left,
    Right,
}

/// The camera of one eye: Rayshade moves the eye by half the separation
/// along the screen's horizontal (view direction × up), left eye to the
/// left, and keeps the look point, so the two views converge there.
pub fn stereo_camera(camera: &CameraDesc, eyesep: f32, eye: Eye) -> Result<CameraDesc, String> {
    if !eyesep.is_finite() {
        return Err(format!("eye separation {eyesep} is not finite"));
    }
    let right = (camera.look - camera.eye)
        .cross(camera.up)
        .try_normalize()
        .ok_or("the view and up directions are parallel")?;
    let half = match eye {
        Eye::Left => -0.5 * eyesep,
        Eye::Right => 0.5 * eyesep,
    };
    Ok(CameraDesc {
        eye: camera.eye + right * half,
        ..camera.clone()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Vec2, Vec3};
    use crate::render::Camera;

    #[test]
    fn no_window_no_crop_is_the_whole_image() {
        assert_eq!(window_region(40, 30, None, None), Ok(Region::full(40, 30)));
    }

    #[test]
    fn a_window_is_inclusive_and_counts_y_from_the_top() {
        // Columns 10..=19, the top five rows of a 40x30 image. (Rayshade 4.0.6
        // given `window 10 70 5 60` on a 96x72 screen wrote the 61x56 pixels
        // whose top-left one is (10, 5) of its full image.)
        let r = window_region(40, 30, Some([10, 19, 0, 4]), None).unwrap();
        assert_eq!(
            r,
            Region {
                x0: 10,
                x1: 20,
                y0: 0,
                y1: 5
            }
        );
        let r = window_region(96, 72, Some([10, 70, 5, 60]), None).unwrap();
        assert_eq!((r.x0, r.x1, r.y0, r.y1), (10, 71, 5, 61));
        assert!(window_region(40, 30, Some([10, 40, 0, 4]), None).is_err());
        assert!(window_region(40, 30, Some([19, 10, 0, 4]), None).is_err());
    }

    #[test]
    fn crop_fractions_apply_inside_the_window_and_truncate() {
        // The right half of the screen's width (0..=99 spans 99 pixels: 49.5
        // truncates to 49), the bottom quarter of its height.
        let r = window_region(100, 80, None, Some([0.5, 1.0, 0.75, 1.0])).unwrap();
        assert_eq!((r.x0, r.x1), (49, 100));
        // y from 59 (0.75 * 79 = 59.25) to 79, counted from the top.
        assert_eq!((r.y0, r.y1), (59, 80));
        // Swapped and out-of-range fractions are ordered and clamped.
        let swapped = window_region(100, 80, None, Some([1.5, 0.5, 1.0, 0.75])).unwrap();
        assert_eq!(swapped, r);
        // Inside a window: fractions of the window.
        let w = window_region(100, 80, Some([20, 40, 10, 30]), Some([0.0, 0.5, 0.0, 0.5])).unwrap();
        assert_eq!((w.x0, w.x1, w.y0, w.y1), (20, 31, 10, 21));
        // Rayshade's own figures for `crop 0.1 0.8 0.2 0.9` on 96x72: 68x50
        // pixels from (9, 14).
        let c = window_region(96, 72, None, Some([0.1, 0.8, 0.2, 0.9])).unwrap();
        assert_eq!((c.x0, c.x1, c.y0, c.y1), (9, 77, 14, 64));
    }

    /// The screen x where `camera` sees `point` on the middle row, found by
    /// scanning the camera's rays.
    fn screen_x(camera: &CameraDesc, width: u32, height: u32, point: Vec3) -> f32 {
        let cam = Camera::new(camera, width, height).unwrap();
        let target = (point - camera.eye).normalize();
        let mut best = (f32::INFINITY, 0.0);
        for i in 0..=width * 1000 {
            let x = i as f32 / 1000.0;
            let ray = cam.generate_ray(x, height as f32 / 2.0, Vec2::new(0.5, 0.5));
            let miss = ray.dir.cross(target).length();
            if miss < best.0 {
                best = (miss, x);
            }
        }
        best.1
    }

    #[test]
    fn stereo_eyes_see_the_analytic_parallax() {
        let centre = CameraDesc {
            eye: Vec3::ZERO,
            look: Vec3::new(0.0, 10.0, 0.0),
            up: Vec3::Z,
            hfov: 40.0,
            ..CameraDesc::default()
        };
        let sep = 0.6;
        let left = stereo_camera(&centre, sep, Eye::Left).unwrap();
        let right = stereo_camera(&centre, sep, Eye::Right).unwrap();
        assert!((left.eye - Vec3::new(-0.3, 0.0, 0.0)).length() < 1e-6);
        assert!((right.eye - Vec3::new(0.3, 0.0, 0.0)).length() < 1e-6);
        let (w, h) = (64, 32);
        // The look point is where the views converge: the centre in both
        // (Rayshade's screen position 32, our 32.5).
        let look = centre.look;
        assert!((screen_x(&left, w, h, look) - 32.5).abs() < 0.01);
        assert!((screen_x(&right, w, h, look) - 32.5).abs() < 0.01);
        // A point straight ahead at depth D: the left eye, toed in toward the
        // look point at L, sees it at angle tanθ = (e/2)(L − D) / ((e/2)² + D L)
        // to the right of its axis; the right eye mirrors that.
        let (l, d, half) = (10.0f32, 30.0f32, sep / 2.0);
        let tan_theta = half * (l - d) / (half * half + d * l);
        let expected_left = 32.5 + 32.0 * tan_theta / 20f32.to_radians().tan();
        let far = Vec3::new(0.0, d, 0.0);
        let seen_left = screen_x(&left, w, h, far);
        let seen_right = screen_x(&right, w, h, far);
        assert!(
            (seen_left - expected_left).abs() < 0.01,
            "{seen_left} vs {expected_left}"
        );
        assert!(
            (seen_right - (65.0 - expected_left)).abs() < 0.01,
            "{seen_right}"
        );
        // Uncrossed parallax: beyond the convergence point, left of centre in the left eye.
        assert!(seen_left < 31.0 && seen_right > 33.0);
        // A negative separation (Rayshade reads it as written) swaps the eyes.
        let swapped = stereo_camera(&centre, -1.0, Eye::Left).unwrap();
        let right = stereo_camera(&centre, 1.0, Eye::Right).unwrap();
        assert!((swapped.eye - right.eye).length() < 1e-6);
    }

    #[test]
    fn a_window_renders_exactly_the_full_renders_pixels_there() {
        let source = "screen 24 16\nsamples 2\neyep 0 -6 1\nlight 1 point 2 -4 5\n\
                      sphere 1.5 0 0 0\nplane 0 0 -1.5 0 0 1\n";
        let desc = crate::lang::parse_str(source, "w.ray", std::path::Path::new("")).unwrap();
        let (scene, _) = crate::scene::build(&desc).unwrap();
        let config = crate::render::RenderConfig {
            threads: 1,
            ..Default::default()
        };
        let full = crate::render::render(&scene, &config, &|_| {}).unwrap();
        let region =
            window_region(24, 16, Some([3, 17, 2, 12]), Some([0.2, 0.9, 0.1, 1.0])).unwrap();
        let part = crate::render::render(
            &scene,
            &crate::render::RenderConfig {
                region: Some(region),
                ..config
            },
            &|_| {},
        )
        .unwrap();
        let mut inside = 0;
        for y in 0..16 {
            for x in 0..24 {
                let count = part.film.pixel(x, y).count;
                if region.contains(x, y) {
                    inside += 1;
                    // The part's image is the region's.
                    let own = part.image.pixel(x - region.x0, y - region.y0);
                    assert_eq!(own, full.image.pixel(x, y), "({x}, {y})");
                    assert!(count > 0);
                } else {
                    assert_eq!(count, 0, "({x}, {y}) was rendered");
                }
            }
        }
        // x: 3 + ⌊0.2·14⌋ = 5 to 3 + ⌊0.9·14⌋ = 15; y: 2 + ⌊0.1·10⌋ = 3 to
        // 12 from the bottom: 11 × 10 pixels.
        assert_eq!(inside, 11 * 10);
    }
}
