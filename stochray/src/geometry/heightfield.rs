//! Rayshade's height field (`hf.c`): a square grid of heights over the unit
//! square, `z = height(x, y)` for `0 ≤ x, y ≤ 1`, each grid cell split into
//! two triangles along the diagonal from `(x+1, y)` to `(x, y+1)`.
//!
//! File format (Rayshade's): a 32-bit integer `N` (the samples per side), then
//! `N × N` 32-bit floats, row by row: row `i` holds the heights at
//! `y = i / (N-1)`, sample `j` of a row the height at `x = j / (N-1)`. Rayshade
//! wrote them in the byte order of the machine; stochray reads little-endian,
//! and big-endian when only that reading of `N` matches the file's length
//! (files from old workstations). Heights at or below -1000 (Rayshade's
//! `HF_UNSET`), NaN or infinite are holes: triangles touching them are not
//! there.
//!
//! Intersection: the ray is clipped to the field's bounding box, then a 2-D DDA
//! walks blocks of `BLOCK × BLOCK` cells, skipping any block whose min/max
//! height the ray's height over the block misses, and inside a block walks its
//! cells the same way, testing the two triangles of each cell it must. Cells
//! are visited front to back, so the first cell with a hit holds the nearest.
//! All in `f64`: no allocation.
//!
//! Normals: the triangle's, facing +z. Texture coordinates: `(x, y)`, as Rayshade's
//! `HfUV`; dP/du and dP/dv follow the triangle's slope.

use std::path::Path;

use super::{pad_bounds, GeometryError, HitGeometry, ShapeHit};
use crate::math::{Aabb, Ray, Vec2, Vec3};

/// Rayshade's `HF_UNSET`: heights at or below it are holes.
const UNSET: f32 = -1000.0;

/// Cells per block side for the min/max hierarchy.
const BLOCK: usize = 8;

/// The largest number of samples per side accepted (a 1 GiB file of floats).
pub const MAX_SAMPLES_PER_SIDE: usize = 16384;

#[derive(Clone, Debug)]
pub struct Heightfield {
    /// Samples per side.
    samples: usize,
    /// Cells per side (`samples - 1`).
    cells: usize,
    heights: Vec<f32>,
    /// Per cell (`cells × cells`), the min and max of its set corners;
    /// `min > max` for a cell without triangles.
    cell_range: Vec<(f32, f32)>,
    blocks: usize,
    block_range: Vec<(f32, f32)>,
    bounds: Aabb,
}

impl Heightfield {
    /// Reads a height field file; the message says what is wrong with it.
    pub fn load(path: &Path) -> Result<Heightfield, String> {
        let shown = path.display();
        let largest = 4 + 4 * (MAX_SAMPLES_PER_SIDE as u64).pow(2);
        // The limit leaves room for trailing bytes, which `from_bytes` ignores.
        let bytes =
            crate::image_io::read_input_file(path, largest + (1 << 20)).map_err(|e| {
                match e.kind() {
                    std::io::ErrorKind::NotFound => {
                        format!("cannot open height field file '{shown}': no such file")
                    }
                    _ => format!(
                        "cannot read height field file '{shown}': {}",
                        crate::files::io_message(&e)
                    ),
                }
            })?;
        Heightfield::from_bytes(&bytes, &shown.to_string())
    }

    /// Decodes a height field file held in memory (Rayshade's format: the
    /// number of samples per side as a 32-bit integer, then that many squared
    /// 32-bit floats, in either byte order). `shown` names it in messages.
    pub fn from_bytes(bytes: &[u8], shown: &str) -> Result<Heightfield, String> {
        let Some(header) = bytes.first_chunk::<4>() else {
            return Err(format!(
                "height field file '{shown}' is too short for its size"
            ));
        };
        let length = bytes.len();
        let expected_length = |n: u32| 4 + 4 * (n as u128) * (n as u128);
        let (little, big) = (u32::from_le_bytes(*header), u32::from_be_bytes(*header));
        let length_wide = length as u128;
        let big_endian =
            expected_length(little) != length_wide && expected_length(big) == length_wide;
        let declared = if big_endian { big } else { little };
        let samples = declared as usize;
        // Refuse before allocating anything of the declared size.
        if !(2..=MAX_SAMPLES_PER_SIDE).contains(&samples) {
            return Err(format!(
                "height field file '{shown}' declares {} samples per side \
                 (allowed: 2 to {MAX_SAMPLES_PER_SIDE})",
                declared as i32
            ));
        }
        if length_wide < expected_length(declared) {
            return Err(format!(
                "height field file '{shown}' is truncated: {samples}×{samples} heights \
                 need {} bytes, the file has {length}",
                expected_length(declared)
            ));
        }
        let heights = bytes[4..4 + 4 * samples * samples]
            .chunks_exact(4)
            .map(|b| {
                let b = [b[0], b[1], b[2], b[3]];
                if big_endian {
                    f32::from_be_bytes(b)
                } else {
                    f32::from_le_bytes(b)
                }
            })
            .collect();
        Heightfield::new(samples, heights).map_err(|e| format!("height field '{shown}': {e}"))
    }

    /// A field of `samples × samples` heights, row by row (row `i` at `y = i/(samples-1)`).
    pub fn new(samples: usize, mut heights: Vec<f32>) -> Result<Heightfield, GeometryError> {
        if samples < 2 || heights.len() != samples * samples {
            return Err(GeometryError::Degenerate(
                "height field needs at least 2×2 heights",
            ));
        }
        for h in &mut heights {
            // Rayshade 4.0.6 renders a NaN or infinite height as a hole (the
            // triangles through it have no normal and are never hit).
            if !h.is_finite() || *h <= UNSET {
                *h = UNSET;
            }
        }
        let cells = samples - 1;
        let mut cell_range = vec![(f32::INFINITY, f32::NEG_INFINITY); cells * cells];
        for y in 0..cells {
            for x in 0..cells {
                let corners = [
                    heights[y * samples + x],
                    heights[y * samples + x + 1],
                    heights[(y + 1) * samples + x],
                    heights[(y + 1) * samples + x + 1],
                ];
                let range = &mut cell_range[y * cells + x];
                // A triangle exists if its three corners are set; the cell's
                // range covers the set corners of the triangles that exist.
                let tri1 = [corners[0], corners[1], corners[2]];
                let tri2 = [corners[1], corners[3], corners[2]];
                for tri in [tri1, tri2] {
                    if tri.iter().all(|&h| h > UNSET) {
                        for h in tri {
                            range.0 = range.0.min(h);
                            range.1 = range.1.max(h);
                        }
                    }
                }
            }
        }
        let blocks = cells.div_ceil(BLOCK);
        let mut block_range = vec![(f32::INFINITY, f32::NEG_INFINITY); blocks * blocks];
        for y in 0..cells {
            for x in 0..cells {
                let (lo, hi) = cell_range[y * cells + x];
                let range = &mut block_range[(y / BLOCK) * blocks + x / BLOCK];
                range.0 = range.0.min(lo);
                range.1 = range.1.max(hi);
            }
        }
        let (min_z, max_z) = block_range
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &(lo, hi)| {
                (a.min(lo), b.max(hi))
            });
        if min_z > max_z {
            return Err(GeometryError::Degenerate(
                "height field has no triangles (every cell touches an unset height)",
            ));
        }
        let bounds = pad_bounds(Aabb::new(
            Vec3::new(0.0, 0.0, min_z),
            Vec3::new(1.0, 1.0, max_z),
        ));
        super::check_bounds(bounds)?;
        Ok(Heightfield {
            samples,
            cells,
            heights,
            cell_range,
            blocks,
            block_range,
            bounds,
        })
    }

    fn height(&self, x: usize, y: usize) -> f64 {
        self.heights[y * self.samples + x] as f64
    }

    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let o = [
            ray.origin.x as f64,
            ray.origin.y as f64,
            ray.origin.z as f64,
        ];
        let d = [ray.dir.x as f64, ray.dir.y as f64, ray.dir.z as f64];
        // Clip to the bounding box (slabs).
        let (mut t0, mut t1) = (t_min as f64, t_max as f64);
        let lo = [0.0, 0.0, self.bounds.min.z as f64];
        let hi = [1.0, 1.0, self.bounds.max.z as f64];
        for k in 0..3 {
            if d[k] == 0.0 {
                if o[k] < lo[k] || o[k] > hi[k] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        if t0 > t1 {
            return None;
        }
        let (t_min, t_max) = (t_min as f64, t_max as f64);
        let scale = self.cells as f64;
        let block_scale = scale / BLOCK as f64;
        let all_blocks = (0, self.blocks);
        let hit = walk_grid(
            o,
            d,
            t0,
            t1,
            block_scale,
            all_blocks,
            all_blocks,
            |bx, by, ta, tb| {
                let (lo, hi) = self.block_range[by * self.blocks + bx];
                if !z_overlaps(o[2], d[2], ta, tb, lo, hi) {
                    return None;
                }
                let x_cells = (bx * BLOCK, ((bx + 1) * BLOCK).min(self.cells));
                let y_cells = (by * BLOCK, ((by + 1) * BLOCK).min(self.cells));
                walk_grid(o, d, ta, tb, scale, x_cells, y_cells, |x, y, ca, cb| {
                    let (lo, hi) = self.cell_range[y * self.cells + x];
                    if !z_overlaps(o[2], d[2], ca, cb, lo, hi) {
                        return None;
                    }
                    self.intersect_cell(o, d, x, y, t_min, t_max)
                })
            },
        )?;
        Some(hit)
    }

    /// The nearer hit with either triangle of cell `(x, y)`.
    fn intersect_cell(
        &self,
        o: [f64; 3],
        d: [f64; 3],
        x: usize,
        y: usize,
        t_min: f64,
        t_max: f64,
    ) -> Option<ShapeHit> {
        let n = self.cells as f64;
        let (h00, h10) = (self.height(x, y), self.height(x + 1, y));
        let (h01, h11) = (self.height(x, y + 1), self.height(x + 1, y + 1));
        let unset = UNSET as f64;
        // Cell coordinates along the ray: f = (o + t d)·n - cell.
        let (fx0, fy0) = (o[0] * n - x as f64, o[1] * n - y as f64);
        let (fxd, fyd) = (d[0] * n, d[1] * n);
        let mut best: Option<(f64, usize)> = None;
        for which in 0..2 {
            // Plane z = base + sx·fx + sy·fy over the triangle.
            let (corners_set, base, sx, sy) = if which == 0 {
                (
                    h00 > unset && h10 > unset && h01 > unset,
                    h00,
                    h10 - h00,
                    h01 - h00,
                )
            } else {
                // z = h11 + (h11 - h01)(fx - 1) + (h11 - h10)(fy - 1).
                let (sx, sy) = (h11 - h01, h11 - h10);
                (
                    h10 > unset && h11 > unset && h01 > unset,
                    h11 - sx - sy,
                    sx,
                    sy,
                )
            };
            if !corners_set {
                continue;
            }
            // g(t) = base + sx fx(t) + sy fy(t) - z(t) = g0 + g1 t.
            let g0 = base + sx * fx0 + sy * fy0 - o[2];
            let g1 = sx * fxd + sy * fyd - d[2];
            if g1 == 0.0 {
                continue;
            }
            let t = -g0 / g1;
            if !(t > t_min && t < t_max) || best.is_some_and(|(b, _)| t >= b) {
                continue;
            }
            let (fx, fy) = (fx0 + t * fxd, fy0 + t * fyd);
            let eps = 1e-9;
            let inside = fx >= -eps
                && fy >= -eps
                && fx <= 1.0 + eps
                && fy <= 1.0 + eps
                && if which == 0 {
                    fx + fy <= 1.0 + eps
                } else {
                    fx + fy >= 1.0 - eps
                };
            if inside {
                best = Some((t, which));
            }
        }
        let (t, which) = best?;
        let t = t as f32;
        (t > t_min as f32 && t < t_max as f32).then_some(ShapeHit::new(
            t,
            // The cell and triangle, for `hit_geometry` (exact in f32 below 2²⁴).
            Vec2::new(x as f32, (2 * y + which) as f32),
        ))
    }

    /// The hit triangle's slopes dz/dx and dz/dy.
    fn slopes(&self, hit: &ShapeHit) -> (f32, f32) {
        let x = (hit.param.x as usize).min(self.cells - 1);
        let code = hit.param.y as usize;
        let (y, which) = ((code / 2).min(self.cells - 1), code % 2);
        let n = self.cells as f64;
        let (sx, sy) = if which == 0 {
            (
                self.height(x + 1, y) - self.height(x, y),
                self.height(x, y + 1) - self.height(x, y),
            )
        } else {
            (
                self.height(x + 1, y + 1) - self.height(x, y + 1),
                self.height(x + 1, y + 1) - self.height(x + 1, y),
            )
        };
        ((sx * n) as f32, (sy * n) as f32)
    }

    /// A corner of the hit triangle, in the unit square.
    fn triangle_corner(&self, hit: &ShapeHit) -> Vec3 {
        let x = (hit.param.x as usize).min(self.cells - 1);
        let code = hit.param.y as usize;
        let (y, which) = ((code / 2).min(self.cells - 1), code % 2);
        let (cx, cy) = if which == 0 { (x, y) } else { (x + 1, y + 1) };
        let n = self.cells as f32;
        Vec3::new(cx as f32 / n, cy as f32 / n, self.height(cx, cy) as f32)
    }

    pub fn hit_geometry(&self, ray: &Ray, hit: &ShapeHit) -> HitGeometry {
        let (dzdx, dzdy) = self.slopes(hit);
        let dpdu = Vec3::new(1.0, 0.0, dzdx);
        let dpdv = Vec3::new(0.0, 1.0, dzdy);
        let normal = dpdu.cross(dpdv).normalize();
        // Back onto the triangle's plane: from a far eye `ray.at(t)` is only as
        // good as the f32 resolution of `t`, and a shadow ray would start below.
        let corner = self.triangle_corner(hit);
        let point = ray.at(hit.t);
        let point = point - normal * normal.dot(point - corner);
        HitGeometry {
            point,
            geometric_normal: normal,
            shading_normal: normal,
            uv: Vec2::new(point.x, point.y),
            dpdu,
            dpdv,
        }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
}

/// Whether the ray's height over `[ta, tb]` meets `[lo, hi]` (empty if `lo > hi`).
fn z_overlaps(oz: f64, dz: f64, ta: f64, tb: f64, lo: f32, hi: f32) -> bool {
    let (za, zb) = (oz + ta * dz, oz + tb * dz);
    let slack = 1e-7 * (1.0 + za.abs().max(zb.abs()));
    za.min(zb) <= hi as f64 + slack && za.max(zb) >= lo as f64 - slack
}

/// A 2-D DDA over the grid of `scale × scale` squares covering the unit
/// square, limited to columns `x_range` and rows `y_range` (half-open) and to
/// the ray's `[t0, t1]`: calls `visit(column, row, t_enter, t_leave)` front to
/// back until it returns a hit.
#[allow(clippy::too_many_arguments)]
fn walk_grid<R>(
    o: [f64; 3],
    d: [f64; 3],
    t0: f64,
    t1: f64,
    scale: f64,
    x_range: (usize, usize),
    y_range: (usize, usize),
    mut visit: impl FnMut(usize, usize, f64, f64) -> Option<R>,
) -> Option<R> {
    if t0 > t1 || x_range.0 >= x_range.1 || y_range.0 >= y_range.1 {
        return None;
    }
    // The square holding the ray at the middle of its first stretch: the
    // entry point itself may sit on a boundary.
    let t_probe = t0 + 1e-9 * (t1 - t0).min(1.0);
    let cell_of = |axis: usize, range: (usize, usize)| {
        let c = ((o[axis] + t_probe * d[axis]) * scale).floor();
        (c.max(range.0 as f64) as usize).min(range.1 - 1)
    };
    let (mut x, mut y) = (cell_of(0, x_range), cell_of(1, y_range));
    let next_crossing = |axis: usize, cell: usize| {
        if d[axis] > 0.0 {
            ((cell + 1) as f64 / scale - o[axis]) / d[axis]
        } else if d[axis] < 0.0 {
            (cell as f64 / scale - o[axis]) / d[axis]
        } else {
            f64::INFINITY
        }
    };
    let (mut next_x, mut next_y) = (next_crossing(0, x), next_crossing(1, y));
    let mut ta = t0;
    loop {
        let tb = next_x.min(next_y).min(t1);
        if let Some(hit) = visit(x, y, ta, tb.max(ta)) {
            return Some(hit);
        }
        if tb >= t1 {
            return None;
        }
        if next_x <= next_y {
            if d[0] > 0.0 {
                x += 1;
                if x >= x_range.1 {
                    return None;
                }
            } else {
                if x == x_range.0 {
                    return None;
                }
                x -= 1;
            }
            next_x = next_crossing(0, x);
        } else {
            if d[1] > 0.0 {
                y += 1;
                if y >= y_range.1 {
                    return None;
                }
            } else {
                if y == y_range.0 {
                    return None;
                }
                y -= 1;
            }
            next_y = next_crossing(1, y);
        }
        ta = tb;
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;
    use std::io::Write;

    /// Writes a height field file (little-endian) into a fresh temporary file.
    fn write_file(name: &str, declared: i32, heights: &[f32]) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("stochray-hf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        let mut f = std::fs::File::create(&path).unwrap();
        f.write_all(&declared.to_le_bytes()).unwrap();
        for h in heights {
            f.write_all(&h.to_le_bytes()).unwrap();
        }
        path
    }

    fn hit_t(h: &Heightfield, origin: [f32; 3], dir: [f32; 3]) -> Option<f32> {
        h.intersect(&ray(origin, dir), 0.0, f32::INFINITY)
            .map(|h| h.t)
    }

    #[test]
    fn flat_field_is_hit_at_its_height() {
        let path = write_file("flat", 5, &[0.3; 25]);
        let h = Heightfield::load(&path).unwrap();
        for (x, y) in [(0.1, 0.1), (0.5, 0.5), (0.99, 0.02), (0.37, 0.81)] {
            assert_close(hit_t(&h, [x, y, 2.0], [0.0, 0.0, -1.0]).unwrap(), 1.7, 1e-5);
            // From below too (the field is a surface, not a solid).
            assert_close(hit_t(&h, [x, y, -1.0], [0.0, 0.0, 1.0]).unwrap(), 1.3, 1e-5);
        }
        // A slanted ray: it crosses z = 0.3 at the analytic distance.
        let dir = v(0.3, 0.2, -1.0).normalize();
        let origin = v(0.2, 0.3, 1.3);
        let t = h
            .intersect(&Ray::new(origin, dir), 0.0, f32::INFINITY)
            .unwrap()
            .t;
        assert_close(t, 1.0 / -dir.z, 1e-5);
        let g = h.hit_geometry(
            &Ray::new(origin, dir),
            &ShapeHit::new(
                t,
                h.intersect(&Ray::new(origin, dir), 0.0, f32::INFINITY)
                    .unwrap()
                    .param,
            ),
        );
        assert_vec_close(g.geometric_normal, Vec3::Z, 1e-6);
        assert_close(g.uv.x, g.point.x, 1e-6);
    }

    #[test]
    fn ramp_gives_the_analytic_hit_and_normal() {
        // z = x over a 20×20 grid (crosses several blocks of 8 cells).
        let n = 20;
        let heights: Vec<f32> = (0..n * n)
            .map(|k| (k % n) as f32 / (n - 1) as f32)
            .collect();
        let h = Heightfield::new(n, heights).unwrap();
        let expected_normal = v(-1.0, 0.0, 1.0).normalize();
        for i in 0..50 {
            let a = i as f32 * 0.61;
            let origin = v(-0.5 + 0.1 * a.sin(), 0.5 + 0.4 * a.cos(), 2.0);
            let dir = v(1.0, 0.2 * (1.7 * a).sin(), -0.8).normalize();
            let r = Ray::new(origin, dir);
            // Analytic: o.z + t d.z = o.x + t d.x.
            let t_expected = (origin.z - origin.x) / (dir.x - dir.z);
            let p = r.at(t_expected);
            let inside = (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y);
            match h.intersect(&r, 0.0, f32::INFINITY) {
                Some(hit) => {
                    assert!(inside, "ray {i} hit outside the square");
                    assert_close(hit.t, t_expected, 1e-4);
                    let g = h.hit_geometry(&r, &hit);
                    assert_vec_close(g.geometric_normal, expected_normal, 1e-4);
                    assert_close(g.dpdu.dot(g.geometric_normal), 0.0, 1e-5);
                }
                None => assert!(!inside, "ray {i} missed at {p:?}"),
            }
        }
    }

    #[test]
    fn bumps_agree_with_a_fine_march_over_the_triangles() {
        // A bumpy 12×12 field (two blocks per side); compare against marching
        // the piecewise-linear surface defined by the two-triangle split.
        let n = 12;
        let heights: Vec<f32> = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f32, (k / n) as f32);
                0.2 * (1.3 * x).sin() * (0.9 * y).cos()
            })
            .collect();
        let h = Heightfield::new(n, heights.clone()).unwrap();
        let cells = (n - 1) as f32;
        let surface = |px: f32, py: f32| {
            let (gx, gy) = (px * cells, py * cells);
            let (x, y) = (
                (gx.floor() as usize).min(n - 2),
                (gy.floor() as usize).min(n - 2),
            );
            let (fx, fy) = (gx - x as f32, gy - y as f32);
            let at = |i: usize, j: usize| heights[j * n + i];
            if fx + fy <= 1.0 {
                at(x, y) + (at(x + 1, y) - at(x, y)) * fx + (at(x, y + 1) - at(x, y)) * fy
            } else {
                at(x + 1, y + 1)
                    + (at(x + 1, y + 1) - at(x, y + 1)) * (fx - 1.0)
                    + (at(x + 1, y + 1) - at(x + 1, y)) * (fy - 1.0)
            }
        };
        let mut hits = 0;
        for i in 0..80 {
            let a = i as f32 * 0.77;
            let origin = v(0.5 + 0.8 * a.cos(), 0.5 + 0.8 * a.sin(), 0.6);
            let target = v(
                0.5 + 0.3 * (2.1 * a).sin(),
                0.5 + 0.3 * (1.1 * a).cos(),
                -0.1,
            );
            let r = Ray::new(origin, (target - origin).normalize());
            let mut marched = None;
            for k in 0..40000 {
                let t = 3.0 * k as f32 / 40000.0;
                let p = r.at(t);
                if (0.0..=1.0).contains(&p.x)
                    && (0.0..=1.0).contains(&p.y)
                    && p.z <= surface(p.x, p.y)
                {
                    marched = Some(t);
                    break;
                }
            }
            let solved = h.intersect(&r, 0.0, f32::INFINITY).map(|h| h.t);
            match (solved, marched) {
                (Some(s), Some(m)) => {
                    assert_close(s, m, 2e-3);
                    hits += 1;
                }
                (None, None) => {}
                (s, m) => panic!("ray {i}: solver {s:?}, marching {m:?}"),
            }
        }
        assert!(hits > 30, "only {hits} hits");
    }

    #[test]
    fn rays_outside_the_square_miss() {
        let h = Heightfield::new(3, vec![0.5; 9]).unwrap();
        assert!(hit_t(&h, [1.2, 0.5, 2.0], [0.0, 0.0, -1.0]).is_none());
        assert!(hit_t(&h, [0.5, -0.01, 2.0], [0.0, 0.0, -1.0]).is_none());
        // Parallel to the field above and below it.
        assert!(hit_t(&h, [-1.0, 0.5, 0.6], [1.0, 0.0, 0.0]).is_none());
        assert!(hit_t(&h, [-1.0, 0.5, 0.4], [1.0, 0.0, 0.0]).is_none());
        // Pointing away.
        assert!(hit_t(&h, [0.5, 0.5, 2.0], [0.0, 0.0, 1.0]).is_none());
        // A hole: unset heights remove the triangles that touch them.
        let mut heights = vec![0.5; 9];
        heights[4] = -5000.0;
        let holed = Heightfield::new(3, heights).unwrap();
        assert!(hit_t(&holed, [0.4, 0.4, 2.0], [0.0, 0.0, -1.0]).is_none());
        // NaN and infinite heights are holes too (Rayshade 4.0.6 draws a hole
        // there); the rest of the field is still hit.
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut heights = vec![0.5; 9];
            heights[4] = bad;
            let holed = Heightfield::new(3, heights).unwrap();
            assert!(hit_t(&holed, [0.4, 0.4, 2.0], [0.0, 0.0, -1.0]).is_none());
            let t = hit_t(&holed, [0.1, 0.1, 2.0], [0.0, 0.0, -1.0]).unwrap();
            assert!((t - 1.5).abs() < 1e-4, "{t}");
        }
    }

    #[test]
    fn bad_files_are_errors() {
        let truncated = write_file("truncated", 4, &[0.0; 15]);
        let message = Heightfield::load(&truncated).unwrap_err();
        assert!(message.contains("truncated"), "{message}");
        // A huge declared size is refused before allocating it.
        let huge = write_file("huge", i32::MAX, &[0.0; 4]);
        let message = Heightfield::load(&huge).unwrap_err();
        assert!(message.contains("samples per side"), "{message}");
        let negative = write_file("negative", -3, &[0.0; 9]);
        assert!(Heightfield::load(&negative).is_err());
        let missing = std::env::temp_dir().join("stochray-hf-surely-missing/none");
        assert!(Heightfield::load(&missing)
            .unwrap_err()
            .contains("cannot open"));
        let empty = write_file("empty", 0, &[]);
        std::fs::write(&empty, [1u8, 0]).unwrap();
        assert!(Heightfield::load(&empty).is_err());
    }

    #[test]
    fn big_endian_files_are_read() {
        let dir = std::env::temp_dir().join(format!("stochray-hf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("big");
        let mut bytes = 2i32.to_be_bytes().to_vec();
        for _ in 0..4 {
            bytes.extend(0.25f32.to_be_bytes());
        }
        std::fs::write(&path, bytes).unwrap();
        let h = Heightfield::load(&path).unwrap();
        assert_close(
            hit_t(&h, [0.5, 0.5, 1.0], [0.0, 0.0, -1.0]).unwrap(),
            0.75,
            1e-6,
        );
    }
}
