//! The `brick MortarSurf W H M` texture (a stochray extension): a running-bond
//! wall in (u, v). Bricks W×H (mortar joints included) form rows of height H;
//! every other row is shifted by half a brick. Joints of width M are centred on
//! the cell boundaries. Bricks keep the object's surface; mortar takes
//! `MortarSurf`.
//!
//! The texture is antialiased analytically: for a ray footprint of widths
//! (w_u, w_v) it computes the fraction of the box [u ± w_u/2] × [v ± w_v/2]
//! covered by mortar, and blends the two surfaces by it, as Rayshade's
//! `SurfaceBlend` blends textured surfaces.
//!
//! The derivation. Write the brick indicator as a sum over the two row parities
//! p ∈ {0, 1}:
//!
//! ```text
//! brick(u, v) = Σ_p  row_p(v) · column(u − p·W/2)
//! ```
//!
//! where `row_p` is 1 on the brick part of rows of parity p (a pulse train of
//! period 2H: [pH + M/2, (p+1)H − M/2)) and `column` is 1 on the brick part of
//! each cell along u (period W: [M/2, W − M/2)). Each term is a product of a
//! function of v and a function of u, so its box average is the product of two
//! 1-D box averages, and each of those is a difference of the pulse train's
//! antiderivative, which has a closed form (see [`pulse_integral`]). The mortar
//! fraction is one minus the sum of the two products. Far away it tends to the
//! mortar's share of the wall, 1 − (W − M)(H − M)/(W H).

use super::mapping::TextureMapping;
use super::{blend_surfaces, footprint_box_in_uv, footprint_in_uv, TextureContext, TextureFilter};
use crate::image_io::RgbImage;
use crate::math::Color;
use crate::shading::Surface;

#[derive(Clone, Debug)]
pub struct BrickTexture {
    mortar: Surface,
    brick_width: f32,
    brick_height: f32,
    mortar_width: f32,
    mapping: TextureMapping,
    filter: TextureFilter,
}

impl BrickTexture {
    /// Bricks `brick_width` × `brick_height` (joints included), joints
    /// `mortar_width` wide. The caller checks that the sizes are positive.
    pub fn new(mortar: Surface, brick_width: f32, brick_height: f32, mortar_width: f32) -> Self {
        BrickTexture {
            mortar,
            brick_width,
            brick_height,
            mortar_width: mortar_width.max(0.0),
            mapping: TextureMapping::Uv,
            filter: TextureFilter::default(),
        }
    }

    /// The same wall filtered as `filter` says: point-sampled for `nearest`
    /// and `bilinear`, by the isotropic footprint for `trilinear`, by the box
    /// around the anisotropic footprint for `ewa`.
    pub fn with_filter(self, filter: TextureFilter) -> Self {
        BrickTexture { filter, ..self }
    }

    /// The same wall laid out by `mapping` instead of the primitive's (u, v).
    pub fn with_mapping(self, mapping: TextureMapping) -> Self {
        BrickTexture { mapping, ..self }
    }

    pub fn mapping(&self) -> &TextureMapping {
        &self.mapping
    }

    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface) {
        let (width_u, width_v) = match self.filter {
            TextureFilter::Nearest | TextureFilter::Bilinear => (0.0, 0.0),
            TextureFilter::Trilinear => footprint_in_uv(ctx),
            TextureFilter::Ewa => footprint_box_in_uv(ctx),
        };
        let mortar = self.mortar_coverage(ctx.uv.x, ctx.uv.y, width_u, width_v);
        blend_surfaces(surface, &self.mortar, mortar);
    }

    /// True if the point (u, v) is mortar.
    pub fn is_mortar(&self, u: f32, v: f32) -> bool {
        let (w, h, half_m) = (
            f64::from(self.brick_width),
            f64::from(self.brick_height),
            0.5 * f64::from(self.mortar_width),
        );
        let (u, v) = (f64::from(u), f64::from(v));
        let row = (v / h).floor();
        let across = v - row * h;
        if across < half_m || across >= h - half_m {
            return true;
        }
        let shift = if (row as i64).rem_euclid(2) == 1 {
            0.5 * w
        } else {
            0.0
        };
        let along = (u - shift).rem_euclid(w);
        along < half_m || along >= w - half_m
    }

    /// The fraction of the box [u ± width_u/2] × [v ± width_v/2] that is mortar.
    /// A zero width point-samples that direction.
    pub fn mortar_coverage(&self, u: f32, v: f32, width_u: f32, width_v: f32) -> f32 {
        let (w, h, half_m) = (
            f64::from(self.brick_width),
            f64::from(self.brick_height),
            0.5 * f64::from(self.mortar_width),
        );
        let (u, v) = (f64::from(u), f64::from(v));
        let (width_u, width_v) = (f64::from(width_u), f64::from(width_v));
        let column = |x: f64| box_mean_of_pulses(x, width_u, w, half_m, w - half_m);
        let row = |parity: f64| {
            let start = parity * h + half_m;
            let end = (parity + 1.0) * h - half_m;
            box_mean_of_pulses(v, width_v, 2.0 * h, start, end)
        };
        let brick = row(0.0) * column(u) + row(1.0) * column(u - 0.5 * w);
        (1.0 - brick).clamp(0.0, 1.0) as f32
    }
}

/// Mean over [x − width/2, x + width/2] of the pulse train of period `period`
/// that is 1 on [start, end) of every period (0 ≤ start, end ≤ period).
fn box_mean_of_pulses(x: f64, width: f64, period: f64, start: f64, end: f64) -> f64 {
    let end = end.max(start);
    // Reduce x to one period first: the antiderivative grows with x, and the
    // difference of two large values would lose the small footprint's digits.
    let x = x.rem_euclid(period);
    if width.is_nan() || width <= 1e-9 * period {
        // Point sample.
        return if x >= start && x < end { 1.0 } else { 0.0 };
    }
    let half = 0.5 * width;
    // Most footprints lie wholly inside a pulse or a gap: no integral needed.
    // (Pulses cover [start, end] + k·period; the gaps around x are
    // [end − period, start] and [end, start + period].)
    let (a, b) = (x - half, x + half);
    if start <= a && b <= end {
        return 1.0;
    }
    if (end - period <= a && b <= start) || (end <= a && b <= start + period) {
        return 0.0;
    }
    let integral =
        pulse_integral(x + half, period, start, end) - pulse_integral(x - half, period, start, end);
    integral / width
}

/// ∫₀ˣ of the pulse train: whole periods contribute their pulse length each,
/// the partial period the part of [start, end) below x's remainder.
fn pulse_integral(x: f64, period: f64, start: f64, end: f64) -> f64 {
    let periods = (x / period).floor();
    let remainder = x - periods * period;
    periods * (end - start) + (remainder - start).clamp(0.0, end - start)
}

/// Columns and rows of bricks in [`brick_image`]; rows even so that the
/// half-brick offset also tiles vertically.
const PICTURE_COLUMNS: u32 = 4;
const PICTURE_ROWS: u32 = 8;

/// A procedural brick-wall picture for the example scenes: reddish bricks with
/// a little per-brick variation, light mortar, 4 bricks across and 8 rows, so
/// that the picture tiles seamlessly. Row 0 is the top, as in every image.
pub fn brick_image(width: u32, height: u32) -> RgbImage {
    let mut image = RgbImage::new(width, height, Color::ZERO);
    if width == 0 || height == 0 {
        return image;
    }
    let brick_w = width as f32 / PICTURE_COLUMNS as f32;
    let brick_h = height as f32 / PICTURE_ROWS as f32;
    let joint = (0.12 * brick_h.min(brick_w)).max(1.0);
    let mortar_colour = Color::new(0.62, 0.60, 0.56);
    let brick_colour = Color::new(0.45, 0.12, 0.07);

    // 2×2 samples a pixel keep the joints' edges smooth.
    const SUBSAMPLES: u32 = 2;
    for y in 0..height {
        for x in 0..width {
            let mut sum = Color::ZERO;
            for sy in 0..SUBSAMPLES {
                for sx in 0..SUBSAMPLES {
                    let px = x as f32 + (sx as f32 + 0.5) / SUBSAMPLES as f32;
                    let py = y as f32 + (sy as f32 + 0.5) / SUBSAMPLES as f32;
                    let row = ((py / brick_h) as u32).min(PICTURE_ROWS - 1);
                    let shifted = px + if row % 2 == 1 { 0.5 * brick_w } else { 0.0 };
                    let column_f = (shifted / brick_w).floor();
                    let column = (column_f as u32) % PICTURE_COLUMNS;
                    let along = shifted - column_f * brick_w;
                    let across = py - row as f32 * brick_h;
                    let in_joint = along < 0.5 * joint
                        || along >= brick_w - 0.5 * joint
                        || across < 0.5 * joint
                        || across >= brick_h - 0.5 * joint;
                    sum += if in_joint {
                        mortar_colour
                    } else {
                        // Each brick a little lighter or darker, warmer or cooler.
                        let shade = 0.8 + 0.4 * unit_hash(row * 31 + column * 7 + 1);
                        let warmth = 0.9 + 0.2 * unit_hash(row * 131 + column * 17 + 5);
                        Color::new(
                            brick_colour.x * shade * warmth,
                            brick_colour.y * shade,
                            brick_colour.z * shade / warmth,
                        )
                    };
                }
            }
            // A faint grain, so that large bricks are not flat.
            let grain = 0.95 + 0.1 * unit_hash(y.wrapping_mul(65_537) ^ x.wrapping_mul(7_919));
            *image.pixel_mut(x, y) = sum * (grain / (SUBSAMPLES * SUBSAMPLES) as f32);
        }
    }
    image
}

/// A well-mixed hash of `n` to [0, 1) (the finaliser of MurmurHash3).
fn unit_hash(n: u32) -> f32 {
    let mut h = n ^ 0x9E37_79B9;
    h ^= h >> 16;
    h = h.wrapping_mul(0x85EB_CA6B);
    h ^= h >> 13;
    h = h.wrapping_mul(0xC2B2_AE35);
    h ^= h >> 16;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Vec2, Vec3};

    fn wall() -> BrickTexture {
        let mortar = Surface {
            diffuse: Color::splat(0.8),
            ..Surface::default()
        };
        BrickTexture::new(mortar, 2.0, 1.0, 0.2)
    }

    /// A small deterministic generator (xorshift64*), enough for Monte Carlo checks.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn point_samples_find_mortar_in_joints_and_brick_in_centres() {
        let wall = wall();
        // Row 0 (v in [0,1)): bricks centred at u = 1 (+2k), joints at u = 0 (+2k).
        assert!(!wall.is_mortar(1.0, 0.5));
        assert!(wall.is_mortar(0.05, 0.5));
        assert!(wall.is_mortar(1.95, 0.5));
        // Bed joints at v = 0, 1, 2 …
        assert!(wall.is_mortar(1.0, 0.05));
        assert!(wall.is_mortar(1.0, 0.97));
        // Row 1 is shifted by half a brick: joint at u = 1, brick centre at u = 0.
        assert!(wall.is_mortar(1.0, 1.5));
        assert!(!wall.is_mortar(0.0, 1.5));
        // Negative coordinates follow the same pattern (row −1 is odd).
        assert!(!wall.is_mortar(-2.0, -0.5));
        assert!(wall.is_mortar(-1.0, -0.5));
        // The coverage with a zero footprint agrees with the point test.
        for (u, v) in [
            (1.0, 0.5),
            (0.05, 0.5),
            (1.0, 1.5),
            (0.0, 1.5),
            (-1.0, -0.5),
        ] {
            let expected = if wall.is_mortar(u, v) { 1.0 } else { 0.0 };
            assert_eq!(wall.mortar_coverage(u, v, 0.0, 0.0), expected, "({u}, {v})");
        }
    }

    #[test]
    fn coverage_matches_a_brute_force_estimate_for_random_footprints() {
        let wall = wall();
        let mut rng = Rng(0x1234_5678_9ABC_DEF1);
        for trial in 0..20 {
            let u = (rng.next() * 40.0 - 20.0) as f32;
            let v = (rng.next() * 40.0 - 20.0) as f32;
            // From a fraction of a joint to several bricks wide, anisotropic.
            let width_u = (0.05 * 100f64.powf(rng.next())) as f32;
            let width_v = (0.05 * 100f64.powf(rng.next())) as f32;
            let analytic = wall.mortar_coverage(u, v, width_u, width_v);
            let samples = 100_000;
            let mut hits = 0u32;
            for _ in 0..samples {
                let su = u + (rng.next() as f32 - 0.5) * width_u;
                let sv = v + (rng.next() as f32 - 0.5) * width_v;
                hits += u32::from(wall.is_mortar(su, sv));
            }
            let estimate = hits as f32 / samples as f32;
            assert!(
                (analytic - estimate).abs() < 1e-2,
                "trial {trial}: box ({u}, {v}) ± ({width_u}, {width_v}): analytic {analytic}, sampled {estimate}"
            );
        }
    }

    #[test]
    fn a_huge_footprint_sees_the_mortar_share_of_the_wall() {
        let wall = wall();
        let (w, h, m) = (2.0f32, 1.0f32, 0.2f32);
        let share = 1.0 - (w - m) * (h - m) / (w * h);
        for (u, v) in [(0.3, 0.7), (1234.5, -987.25)] {
            let coverage = wall.mortar_coverage(u, v, 1e4, 1e4);
            assert!((coverage - share).abs() < 1e-3, "{coverage} vs {share}");
        }
    }

    #[test]
    fn coverage_is_exact_far_from_the_origin() {
        // Far out, u and v keep few fractional digits in f32; the filter must
        // still see the joint, not noise.
        let wall = wall();
        let (u, v) = (4096.0, 2048.5); // a head joint in an even row
        assert_eq!(wall.mortar_coverage(u, v, 0.0, 0.0), 1.0);
        let c = wall.mortar_coverage(u, v, 0.4, 0.0);
        assert!((c - 0.5).abs() < 1e-4, "{c}");
    }

    #[test]
    fn degenerate_walls_are_all_mortar_or_all_brick() {
        let all_mortar = BrickTexture::new(Surface::default(), 1.0, 1.0, 3.0);
        assert_eq!(all_mortar.mortar_coverage(0.5, 0.5, 0.1, 0.1), 1.0);
        assert!(all_mortar.is_mortar(0.5, 0.5));
        let no_mortar = BrickTexture::new(Surface::default(), 1.0, 1.0, 0.0);
        assert_eq!(no_mortar.mortar_coverage(0.0, 0.0, 0.3, 0.3), 0.0);
        assert_eq!(no_mortar.mortar_coverage(0.0, 0.0, 0.0, 0.0), 0.0);
    }

    #[test]
    fn apply_blends_toward_the_mortar_by_its_coverage() {
        let wall = wall();
        let brick_surface = Surface {
            diffuse: Color::new(0.6, 0.1, 0.1),
            ..Surface::default()
        };
        let mut ctx = TextureContext {
            point: Vec3::ZERO,
            normal: Vec3::Z,
            uv: Vec2::new(1.0, 0.5),
            dpdu: Vec3::X,
            dpdv: Vec3::Y,
            footprint: 0.0,
            ..TextureContext::default()
        };
        let mut surface = brick_surface.clone();
        wall.apply(&ctx, &mut surface);
        assert_eq!(surface, brick_surface);

        ctx.uv = Vec2::new(0.0, 0.5); // in a head joint
        let mut surface = brick_surface.clone();
        wall.apply(&ctx, &mut surface);
        assert_eq!(surface.diffuse, Color::splat(0.8));

        // Far away: the mean of the two by the mortar share.
        ctx.footprint = 1e4;
        let mut surface = brick_surface.clone();
        wall.apply(&ctx, &mut surface);
        let share = 1.0 - 1.8 * 0.8 / 2.0;
        let expected = brick_surface.diffuse * (1.0 - share) + Color::splat(0.8) * share;
        assert!((surface.diffuse - expected).abs().max_component() < 1e-3);
    }

    #[test]
    fn brick_picture_has_light_mortar_reddish_varied_bricks_and_tiles() {
        let (w, h) = (128, 128);
        let image = brick_image(w, h);
        assert_eq!(
            (image.width, image.height, image.pixels.len()),
            (w, h, 128 * 128)
        );
        // Brick size 32×16. The top row of pixels is a bed joint.
        let joint = image.pixel(10, 0);
        // Centres of two bricks of row 0.
        let brick_a = image.pixel(16, 8);
        let brick_b = image.pixel(48, 8);
        for brick in [brick_a, brick_b] {
            assert!(
                brick.x > 1.5 * brick.y && brick.x > 1.5 * brick.z,
                "{brick:?}"
            );
            assert!(joint.average() > 2.0 * brick.average());
        }
        assert!((brick_a - brick_b).abs().max_component() > 0.01);
        // Row 1 is offset by half a brick: x = 16 is a head joint there.
        assert!(image.pixel(16, 24).average() > 2.0 * brick_a.average());
        // Seamless tiling: the left and right edges are both inside joints or
        // bricks of the same kind (joint at the cell boundary of even rows).
        for y in [4, 8, 12] {
            let left = image.pixel(0, y).average();
            let right = image.pixel(w - 1, y).average();
            assert!((left - right).abs() < 0.1, "row {y}: {left} vs {right}");
        }
    }
}
