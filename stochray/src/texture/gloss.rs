//! Rayshade's `gloss GLOSSINESS` (`gloss.c`): the shading normal tilts by
//! (1 − GLOSSINESS) times a point of the square [−1, 1]², in the normal's
//! tangent frame, and is renormalised, so reflections blur. (Rayshade's
//! `UnitCirclePoint` is named for a disc but, by its own admission, draws
//! from the square; the square's corners blur further, so stochray keeps it.)
//!
//! Rayshade jitters the point within the cell of the ray's sample number:
//! of the N×N cells of the square, sample k takes cell (k mod N, k div N), at
//! every hit of its ray tree (a glass slab's entry and exit tilt alike, within
//! a cell), with a fresh jitter inside it each time. stochray does the same
//! with the cell of the sample's [`SampleStratum`] (one cell per sample of
//! the pixel) and a jitter hashed from the hit point's bits, so the image
//! stays a pure function of (pixel, sample, seed). Without a stratum (the
//! denoiser's guides) the hash places the point anywhere in the square.

use super::TextureContext;
use crate::math::Vec3;
use crate::sampling::rng::{hash3_64, unit_pair};

#[derive(Clone, Debug)]
pub struct GlossTexture {
    /// Rayshade's `1 − glossiness`: the largest tilt.
    spread: f32,
}

impl GlossTexture {
    pub fn new(glossiness: f32) -> GlossTexture {
        GlossTexture {
            spread: 1.0 - glossiness,
        }
    }

    pub fn apply(&self, ctx: &TextureContext, normal: &mut Vec3) {
        let p = ctx.point;
        let bits = hash3_64(p.x.to_bits(), p.y.to_bits(), p.z.to_bits());
        let (a, b) = unit_pair(bits);
        let (a, b) = match ctx.stratum {
            Some(stratum) => {
                let (column, row) = stratum.cell();
                let n = stratum.per_axis.max(1) as f32;
                ((column as f32 + a) / n, (row as f32 + b) / n)
            }
            None => (a, b),
        };
        let (x, y) = (2.0 * a - 1.0, 2.0 * b - 1.0);
        let (u_axis, v_axis) = normal.orthonormal_basis();
        let tilted = *normal + (u_axis * x + v_axis * y) * self.spread;
        if let Some(n) = tilted.try_normalize() {
            *normal = n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;
    use crate::texture::SampleStratum;

    #[test]
    fn gloss_tilts_within_its_spread() {
        let texture = GlossTexture::new(0.8);
        // The square's corner: 0.2·√2 off the normal.
        let max_tilt = (0.2f32 * 2f32.sqrt()).atan();
        let mut beyond_disc = 0;
        let mut moved = 0;
        for i in 0..500 {
            let ctx = TextureContext {
                point: Vec3::new(i as f32 * 0.01, 1.0, 0.0),
                ..TextureContext::default()
            };
            let mut n = Vec3::Z;
            texture.apply(&ctx, &mut n);
            assert!((n.length() - 1.0).abs() < 1e-5);
            let tilt = n.dot(Vec3::Z).clamp(-1.0, 1.0).acos();
            assert!(tilt <= max_tilt + 1e-4, "tilt {tilt}");
            if tilt > 0.01 {
                moved += 1;
            }
            if tilt > 0.2f32.atan() + 1e-4 {
                beyond_disc += 1;
            }
        }
        assert!(moved > 450, "{moved}");
        // The square's corners (1 − π/4 ≈ 21% of it) lie outside the disc.
        assert!((60..160).contains(&beyond_disc), "{beyond_disc}");
        let mut n = Vec3::Z;
        GlossTexture::new(1.0).apply(&TextureContext::default(), &mut n);
        assert_eq!(n, Vec3::Z);
    }

    #[test]
    fn a_samples_tilts_stay_in_its_cell_of_the_square() {
        // Rayshade's sample k of N×N tilts by a point of cell
        // (k mod N, k div N) of [−1, 1]², at every hit: with spread 1 and the
        // normal +z, the tilted normal's x/z and y/z are that point.
        let texture = GlossTexture::new(0.0);
        let n = 4;
        for k in 0..n * n {
            let (column, row) = (k % n, k / n);
            let stratum = SampleStratum {
                point: Vec2::new(
                    (column as f32 + 0.3) / n as f32,
                    (row as f32 + 0.6) / n as f32,
                ),
                per_axis: n,
            };
            for hit in 0..50 {
                let ctx = TextureContext {
                    point: Vec3::new(hit as f32 * 0.37, k as f32, 1.0),
                    stratum: Some(stratum),
                    ..TextureContext::default()
                };
                let mut normal = Vec3::Z;
                texture.apply(&ctx, &mut normal);
                let (u, v) = Vec3::Z.orthonormal_basis();
                let (x, y) = (normal.dot(u) / normal.z, normal.dot(v) / normal.z);
                let cell = |t: f32| ((t + 1.0) / 2.0 * n as f32).floor() as u32;
                assert_eq!((cell(x), cell(y)), (column, row), "sample {k}, hit {hit}");
            }
        }
    }
}
