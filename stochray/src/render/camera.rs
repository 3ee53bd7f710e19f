//! Rayshade's pinhole-or-thin-lens camera (its viewing.c semantics, reimplemented):
//! the screen is a plane at the look point, `hfov` wide, row 0 at the top, pixel
//! (x, y) centred on Rayshade's screen position (x, y) (see [`Camera::new`]); an open
//! `aperture` moves the ray origin over a square lens in the screen's plane,
//! `aperture` from its centre to each side (Rayshade's `UnitCirclePoint` is, as
//! its own comment admits, a square), and aims it at the point `focaldist` along
//! the pinhole ray.

use crate::math::{Ray, Vec2, Vec3};
use crate::scene::description::CameraDesc;

/// How many strata further along Rayshade's samples take their lens cell and
/// shutter interval at N samples a side. It numbers a pixel's N×N samples with
/// a dither table (raytrace.c), and for N = 6, 7 and 8 its tables hold 1..=N²
/// where the smaller ones hold 0..N² (sampling.c turns number k into lens cell
/// (k mod N, k div N), and raytrace.c into the shutter's interval k of N²): at
/// those N the lens loses its lower-left cell and gains one above its top-left
/// one, and the shutter effectively opens and closes shutter / N² late.
pub fn rayshade_stratum_offset(n: u32) -> u32 {
    u32::from((6..=8).contains(&n))
}

/// Moves a lens sample `u` of an N×N-stratified pattern (`n` strata a side) to
/// the cell Rayshade's numbering gives it ([`rayshade_stratum_offset`]), keeping
/// its place inside the cell: the result's y reaches (N + 1) / N for the cell
/// that moves past the top row.
pub fn rayshade_lens_sample(u: Vec2, n: u32) -> Vec2 {
    let offset = rayshade_stratum_offset(n);
    if offset == 0 {
        return u;
    }
    let side = n as f32;
    let (fx, fy) = (u.x * side, u.y * side);
    let (cx, cy) = (
        (fx as u32).min(n - 1), // `as` floors these non-negative values
        (fy as u32).min(n - 1),
    );
    let cell = cy * n + cx + offset;
    Vec2::new(
        ((cell % n) as f32 + (fx - cx as f32)) / side,
        ((cell / n) as f32 + (fy - cy as f32)) / side,
    )
}

#[derive(Clone, Debug)]
pub struct Camera {
    eye: Vec3,
    /// From the eye to the top-left corner of the screen. These three are kept in
    /// f64: with the eye 10⁶ units away and a field of view of 0.001°, a pixel is
    /// a 10⁻¹⁰ part of the distance to the screen, below f32's resolution.
    corner: [f64; 3],
    /// One pixel to the right and one pixel down, on the screen.
    pixel_x: [f64; 3],
    pixel_y: [f64; 3],
    /// Unit right and up vectors of the screen (the lens's plane).
    right: Vec3,
    up: Vec3,
    aperture: f32,
    focal_dist: f32,
    /// Angle one pixel subtends at the centre of the screen (for ray cones).
    pixel_angle: f32,
    /// When the shutter opens, and for how long (0: every ray at `shutter_open`).
    shutter_open: f32,
    shutter_duration: f32,
}

impl Camera {
    pub fn new(desc: &CameraDesc, width: u32, height: u32) -> Result<Camera, String> {
        let view = sub64(wide(desc.look), wide(desc.eye));
        let look_dist = dot64(view, view).sqrt();
        if !(look_dist > 0.0 && look_dist.is_finite()) {
            return Err("the eye and look points coincide".into());
        }
        let dir = scale64(view, 1.0 / look_dist);
        let right = cross64(dir, wide(desc.up));
        let right_len = dot64(right, right).sqrt();
        if right_len.is_nan() || right_len <= 1e-12 {
            return Err("the view and up directions are parallel".into());
        }
        let right = scale64(right, 1.0 / right_len);
        let up = cross64(right, dir);
        if !(desc.hfov > 0.0 && desc.hfov < 180.0) {
            return Err(format!(
                "field of view {} must be between 0 and 180 degrees",
                desc.hfov
            ));
        }
        // Rayshade derives the vertical field of view linearly from the aspect
        // ratio (not through the tangent); we keep that so framing matches.
        let vfov = desc
            .vfov
            .unwrap_or(desc.hfov * height as f32 / width as f32);
        if !(vfov > 0.0 && vfov < 180.0) {
            return Err(format!(
                "vertical field of view {vfov} must be between 0 and 180 degrees"
            ));
        }
        let half_w = look_dist * (0.5 * desc.hfov as f64).to_radians().tan();
        let half_h = look_dist * (0.5 * vfov as f64).to_radians().tan();
        let pixel_x = scale64(right, 2.0 * half_w / width as f64);
        let pixel_y = scale64(up, -2.0 * half_h / height as f64);
        // Rayshade's screen position s lies s pixels from the screen's edge, and
        // its pixel x covers positions x − ½ .. x + ½ (its box filter is one
        // pixel wide, centred on x: raytrace.c's `x − 0.5·filterwidth`). Our
        // pixel x covers x .. x + 1, so our position p is Rayshade's p − ½: the
        // image sits half a pixel left of and above the screen's centre, as
        // Rayshade's does.
        let corner = sub64(
            sub64(view, scale64(pixel_x, 0.5 * width as f64 + 0.5)),
            scale64(pixel_y, 0.5 * height as f64 + 0.5),
        );
        let focal_dist = desc.focal_dist.unwrap_or(look_dist as f32);
        if desc.aperture < 0.0 || !desc.aperture.is_finite() {
            return Err(format!("aperture {} must not be negative", desc.aperture));
        }
        if !focal_dist.is_finite() {
            return Err(format!("focal distance {focal_dist} is not finite"));
        }
        Ok(Camera {
            eye: desc.eye,
            corner,
            pixel_x,
            pixel_y,
            right: narrow(right),
            up: narrow(up),
            aperture: desc.aperture,
            focal_dist,
            pixel_angle: (2.0 * half_w / width as f64 / look_dist) as f32,
            shutter_open: 0.0,
            shutter_duration: 0.0,
        })
    }

    /// The camera with its shutter open from `open` for `duration` (Rayshade's
    /// frame start and `shutter`).
    pub fn with_shutter(self, open: f32, duration: f32) -> Camera {
        Camera {
            shutter_open: open,
            shutter_duration: duration.max(0.0),
            ..self
        }
    }

    /// True if rays of one frame are traced at different times (motion blur).
    #[inline]
    pub fn has_shutter(&self) -> bool {
        self.shutter_duration > 0.0
    }

    /// The time of a camera ray whose time sample is `u` in [0, 1): uniform
    /// over the open shutter (Cook 1984: time is one more dimension of the
    /// pixel's stratified pattern).
    #[inline]
    pub fn ray_time(&self, u: f32) -> f32 {
        self.shutter_open + self.shutter_duration * u
    }

    /// The camera ray through continuous screen position (x, y) in pixels
    /// (x to the right, y down from the top-left corner), through lens point
    /// `lens`: [0,1)² spans the square lens, left to right and bottom to top
    /// (values beyond it reach past the lens's edge, as Rayshade's do).
    /// Always inlined: as a call it returned its ray through memory.
    #[inline(always)]
    pub fn generate_ray(&self, x: f32, y: f32, lens: Vec2) -> Ray {
        let (x, y) = (x as f64, y as f64);
        let d: [f64; 3] =
            std::array::from_fn(|i| self.corner[i] + self.pixel_x[i] * x + self.pixel_y[i] * y);
        let dir = narrow(scale64(d, 1.0 / dot64(d, d).sqrt()));
        if self.aperture <= 0.0 {
            return Ray::new(self.eye, dir);
        }
        let (lx, ly) = (2.0 * lens.x - 1.0, 2.0 * lens.y - 1.0);
        let offset = self.right * (self.aperture * lx) + self.up * (self.aperture * ly);
        // Rayshade aims each lens ray at `focaldist` along the pinhole ray;
        // a distance of zero or less (which it accepts) aims it at or behind
        // the eye. A lens point on the focus itself keeps the pinhole ray.
        let focus = dir * self.focal_dist;
        Ray::new(
            self.eye + offset,
            (focus - offset).try_normalize().unwrap_or(dir),
        )
    }

    /// Angle subtended by one pixel: the spread of a ray cone per pixel.
    pub fn pixel_angle(&self) -> f32 {
        self.pixel_angle
    }

    pub fn has_lens(&self) -> bool {
        self.aperture > 0.0
    }
}

fn wide(v: Vec3) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

fn narrow(v: [f64; 3]) -> Vec3 {
    Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

fn sub64(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale64(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn dot64(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross64(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(width: u32, height: u32) -> Camera {
        Camera::new(&CameraDesc::default(), width, height).unwrap()
    }

    #[test]
    fn centre_ray_looks_at_the_look_point() {
        // The view axis passes through Rayshade's screen position (256, 256),
        // our (256.5, 256.5): the centre of pixel (256, 256).
        let c = camera(512, 512);
        let r = c.generate_ray(256.5, 256.5, Vec2::new(0.5, 0.5));
        assert!((r.dir - Vec3::Y).length() < 1e-6);
        assert_eq!(r.origin, Vec3::new(0.0, -10.0, 0.0));
    }

    #[test]
    fn corners_span_the_horizontal_field_of_view() {
        let c = camera(512, 512);
        // Default: eye on -y looking at +y, up +z; right is +x.
        let left = c.generate_ray(0.0, 256.0, Vec2::new(0.5, 0.5)).dir;
        let right = c.generate_ray(512.0, 256.0, Vec2::new(0.5, 0.5)).dir;
        let angle = left.dot(right).acos().to_degrees();
        assert!((angle - 45.0).abs() < 1e-3, "angle {angle}");
        assert!(right.x > 0.0 && left.x < 0.0);
        let top = c.generate_ray(256.0, 0.0, Vec2::new(0.5, 0.5)).dir;
        assert!(top.z > 0.0, "row 0 is the top");
    }

    #[test]
    fn lens_rays_converge_on_the_focal_point() {
        let desc = CameraDesc {
            aperture: 0.5,
            focal_dist: Some(7.0),
            ..CameraDesc::default()
        };
        let c = Camera::new(&desc, 64, 64).unwrap();
        let pinhole = Camera::new(&CameraDesc::default(), 64, 64).unwrap();
        let p = pinhole.generate_ray(10.3, 40.7, Vec2::new(0.5, 0.5));
        let focus = p.at(7.0);
        for lens in [
            Vec2::new(0.1, 0.9),
            Vec2::new(0.8, 0.3),
            Vec2::new(0.5, 0.05),
        ] {
            let r = c.generate_ray(10.3, 40.7, lens);
            let off = r.origin - p.origin;
            assert!(off.x.abs() <= 0.5 + 1e-5 && off.z.abs() <= 0.5 + 1e-5 && off.y.abs() < 1e-5);
            let t = (focus - r.origin).length();
            assert!((r.at(t) - focus).length() < 1e-4);
        }
    }

    #[test]
    fn focal_distances_of_zero_or_less_aim_as_rayshade_does() {
        // Rayshade 4.0.6 renders `aperture 0.1` with `focaldist -3` as the
        // bare background (every lens ray turned back through a point behind
        // the eye) and with `focaldist 0` as one grey blur: its rays aim at
        // `focaldist` along the pinhole ray, wherever that is.
        let pinhole = Camera::new(&CameraDesc::default(), 64, 64).unwrap();
        for focal in [-3.0f32, 0.0] {
            let desc = CameraDesc {
                aperture: 0.5,
                focal_dist: Some(focal),
                ..CameraDesc::default()
            };
            let c = Camera::new(&desc, 64, 64).unwrap();
            let p = pinhole.generate_ray(20.0, 30.0, Vec2::new(0.5, 0.5));
            let focus = p.at(focal);
            let r = c.generate_ray(20.0, 30.0, Vec2::new(0.9, 0.2));
            let to_focus = (focus - r.origin).normalize();
            assert!((r.dir - to_focus).length() < 1e-5, "{focal}: {:?}", r.dir);
            if focal < 0.0 {
                assert!(r.dir.dot(p.dir) < 0.0, "turned back toward the eye");
            }
            // The lens centre on the focus itself: the pinhole ray, not NaN.
            let centre = c.generate_ray(20.0, 30.0, Vec2::new(0.5, 0.5));
            assert!(centre.dir.is_finite());
        }
    }

    #[test]
    fn the_lens_is_a_square_aperture_from_centre_to_side() {
        // Default view: right is +x, up +z. Rayshade's lens point is (2u − 1,
        // 2v − 1) · aperture on those axes, so the corners of [0,1)² reach the
        // square's corners, √2 · aperture from the centre (a disc of radius
        // `aperture` would stop at aperture).
        let desc = CameraDesc {
            aperture: 0.5,
            ..CameraDesc::default()
        };
        let c = Camera::new(&desc, 64, 64).unwrap();
        let eye = CameraDesc::default().eye;
        for (lens, want) in [
            (Vec2::new(0.0, 0.0), Vec3::new(-0.5, 0.0, -0.5)),
            (Vec2::new(1.0, 1.0), Vec3::new(0.5, 0.0, 0.5)),
            (Vec2::new(1.0, 0.0), Vec3::new(0.5, 0.0, -0.5)),
            (Vec2::new(0.5, 0.5), Vec3::ZERO),
            (Vec2::new(0.75, 0.5), Vec3::new(0.25, 0.0, 0.0)),
        ] {
            let r = c.generate_ray(32.0, 32.0, lens);
            assert!((r.origin - eye - want).length() < 1e-6, "{lens:?}");
        }
    }

    #[test]
    fn lens_cells_follow_rayshades_numbering() {
        // One sample in the middle of each cell of an N×N lens pattern.
        let cells = |n: u32| -> Vec<(u32, u32)> {
            let mut out: Vec<(u32, u32)> = (0..n * n)
                .map(|k| {
                    let u = Vec2::new(
                        ((k % n) as f32 + 0.25) / n as f32,
                        ((k / n) as f32 + 0.75) / n as f32,
                    );
                    let v = rayshade_lens_sample(u, n);
                    // The place inside the cell is kept.
                    let (fx, fy) = (v.x * n as f32, v.y * n as f32);
                    assert!((fx.fract() - 0.25).abs() < 1e-4 && (fy.fract() - 0.75).abs() < 1e-4);
                    (fx as u32, fy as u32)
                })
                .collect();
            out.sort_unstable();
            out
        };
        // raytrace.c's tables for N ≤ 5 number the samples 0..N²: the lens
        // cells are the N×N grid itself.
        for n in 1..=5 {
            let mut grid: Vec<(u32, u32)> = (0..n * n).map(|k| (k % n, k / n)).collect();
            grid.sort_unstable();
            assert_eq!(cells(n), grid, "n = {n}");
        }
        // For N = 6, 7, 8 they number 1..=N²: cell (k mod N, k div N) for those k.
        for n in 6..=8 {
            let mut shifted: Vec<(u32, u32)> = (1..=n * n).map(|k| (k % n, k / n)).collect();
            shifted.sort_unstable();
            assert_eq!(cells(n), shifted, "n = {n}");
            assert!(!shifted.contains(&(0, 0)) && shifted.contains(&(0, n)));
        }
        assert_eq!(rayshade_stratum_offset(9), 0);
    }

    #[test]
    fn vertical_fov_follows_rayshade_linear_rule() {
        // 2:1 image: vfov = hfov / 2 = 22.5 degrees.
        let c = camera(512, 256);
        let top = c.generate_ray(256.0, 0.0, Vec2::new(0.5, 0.5)).dir;
        let bottom = c.generate_ray(256.0, 256.0, Vec2::new(0.5, 0.5)).dir;
        assert!((top.dot(bottom).acos().to_degrees() - 22.5).abs() < 1e-3);
    }

    #[test]
    fn ray_times_span_the_open_shutter() {
        let still = camera(8, 8);
        assert!(!still.has_shutter());
        assert_eq!(still.ray_time(0.7), 0.0);
        let c = camera(8, 8).with_shutter(2.0, 0.5);
        assert!(c.has_shutter());
        assert_eq!(c.ray_time(0.0), 2.0);
        assert_eq!(c.ray_time(0.5), 2.25);
        assert!(c.ray_time(0.999_999) < 2.5);
        // A closed shutter keeps every ray at the frame's start.
        let closed = camera(8, 8).with_shutter(3.0, 0.0);
        assert!(!closed.has_shutter());
        assert_eq!(closed.ray_time(0.9), 3.0);
    }

    #[test]
    fn degenerate_views_are_rejected() {
        let same = CameraDesc {
            look: Vec3::new(0.0, -10.0, 0.0),
            ..CameraDesc::default()
        };
        assert!(Camera::new(&same, 8, 8).is_err());
        let parallel = CameraDesc {
            up: Vec3::Y,
            ..CameraDesc::default()
        };
        assert!(Camera::new(&parallel, 8, 8).is_err());
    }
}
