//! Rayshade's `checker SURF` (`checker.c`): a solid checkerboard of unit
//! cubes. Where the three cell indices sum to an odd number the surface
//! becomes SURF; elsewhere it stays the object's.
//!
//! Rayshade's cell index along an axis is the integer part of t for t > 0
//! and of 1 − t otherwise. Between integers its parity is that of ⌊t⌋; on an
//! integer k it picks the cell on the side away from the cell (0, 1): [k, k+1)
//! for k > 0, [k−1, k) for k ≤ 0. That matters for every face lying on a cell
//! boundary (a floor z = 0, a box from −1 to 1, a ceiling z = 3): the whole
//! face takes that cell, whichever way it faces. Hit points carry roundoff, so
//! a coordinate within a hair of an integer counts as the integer — except
//! on a face perpendicular to an axis, where Rayshade's own roundoff decides
//! (below).
//!
//! Rayshade's roundoff. It finds the hit on a face a = k (a plane, a box's
//! side, a disc) at t = (k − o)/d and then places the point at o + t·d, both in
//! double precision; that coordinate is k exactly for most rays and k plus one
//! unit in the last place for the others, never less (for o above the face).
//! The share of rays that land above k depends on the binades of t and d — it
//! runs from about 4 % to 22 % on a floor seen from a few units up — so a
//! checkered floor at z = 0 shows bands where Rayshade mixes in the other
//! cell. The checker repeats that computation in double precision from the
//! ray it was given, and takes the side it lands on.
//!
//! Antialiasing. Write the board as the product of three square waves,
//! s(x)·s(y)·s(z) with s(t) = +1 where ⌊t⌋ is even and −1 where it is odd:
//! the product is −1 exactly on SURF's cubes. The mean of a product of
//! functions of separate coordinates over an axis-aligned box is the product
//! of the 1-D means, and the 1-D mean of s over [t − w/2, t + w/2] is
//! (T(t + w/2) − T(t − w/2))/w, where T, the antiderivative of s, is the
//! triangle wave of period 2 rising from 0 to 1 and back. SURF's share of the
//! box is then (1 − mean)/2, and the two surfaces are blended by it.
//!
//! The box is the one around the ray's footprint laid on the surface, the
//! ellipse of [`super::footprint_ellipse`] with semi-axes A and B: along world
//! axis a it is `2·√(A_a² + B_a²)` wide. (The isotropic `trilinear` filter
//! takes a disc `footprint` wide instead, `footprint · √(1 − n_a²)` along a,
//! which blurs across the ray as much as along it.) So a floor z = c is
//! point-sampled in z, and takes Rayshade's cell there.

use super::{blend_surfaces, footprint_ellipse, TextureContext, TextureFilter};
use crate::math::{RayshadeMatrix, RayshadeTrans, Transform, Vec3};
use crate::shading::Surface;

#[derive(Clone, Debug)]
pub struct CheckerTexture {
    other: Surface,
    filter: TextureFilter,
}

impl CheckerTexture {
    pub fn new(other: Surface) -> CheckerTexture {
        CheckerTexture {
            other,
            filter: TextureFilter::default(),
        }
    }

    /// The same board filtered as `filter` says: point-sampled for `nearest`
    /// and `bilinear`, by the isotropic disc for `trilinear`, by the box
    /// around the anisotropic footprint for `ewa`.
    pub fn with_filter(self, filter: TextureFilter) -> CheckerTexture {
        CheckerTexture { filter, ..self }
    }

    pub fn apply(&self, ctx: &TextureContext, surface: &mut Surface) {
        self.apply_with_exact(ctx, surface, |axis, k| exact_in_texture_space(ctx, axis, k));
    }

    /// [`CheckerTexture::apply`] for a texture with its own transforms or
    /// on an object whose own transforms turn: `ctx` in texture space,
    /// `model` the same hit in model space (the space the object is placed
    /// in), `to_texture` the map between them (`None`: the same space).
    /// On a face perpendicular to an axis of the primitive's space (a floor
    /// under a turned board, a box's side under its own turn) the side of a
    /// cell boundary is the one Rayshade's double-precision point lands on
    /// ([`rayshade_chain_coordinate`]).
    ///
    /// `rayshade_turn` is Rayshade's own double-precision model-to-texture
    /// matrix (for texture transforms that turn), followed rather than
    /// stochray's f32 one, whose terms of 10⁻⁸ stand where Rayshade's are
    /// 10⁻¹⁶; `own_turn` the object's own transforms as Rayshade composes
    /// them (primitive space to model space).
    pub(super) fn apply_placed(
        &self,
        ctx: &TextureContext,
        model: &TextureContext,
        to_texture: Option<&Transform>,
        rayshade_turn: Option<&RayshadeMatrix>,
        own_turn: Option<&RayshadeTrans>,
        surface: &mut Surface,
    ) {
        // Where Rayshade's own matrices are at hand the chain decides on
        // every integer; with stochray's f32 texture matrix only on 0, where
        // the sign of the sum does not depend on the f32 rounding of a
        // factor like 1/3 (on 1 it would: 3·f32(1/3) is 1 + 3·10⁻⁸, above 1
        // on every ray, where Rayshade's 3·(1/3) is 1).
        let exact_chain = own_turn.is_some() || rayshade_turn.is_some();
        self.apply_with_exact(ctx, surface, |axis, k| {
            let chain = (exact_chain || k == 0.0)
                .then(|| {
                    let of_f32 = to_texture.map(RayshadeMatrix::of);
                    let matrix = rayshade_turn.or(of_f32.as_ref());
                    rayshade_chain_coordinate(model, own_turn, matrix, axis, k)
                })
                .flatten();
            chain.unwrap_or_else(|| exact_in_texture_space(ctx, axis, k))
        });
    }

    /// The board at `ctx`, where `exact(axis, k)` gives the coordinate
    /// Rayshade has for a texture-space coordinate within roundoff of the
    /// integer k.
    fn apply_with_exact(
        &self,
        ctx: &TextureContext,
        surface: &mut Surface,
        exact: impl Fn(usize, f32) -> f64,
    ) {
        let p = rayshade_side_of_boundaries_along(ctx.texture_point(), exact);
        let widths = match self.filter {
            TextureFilter::Nearest | TextureFilter::Bilinear => Vec3::ZERO,
            TextureFilter::Trilinear => isotropic_widths(ctx),
            TextureFilter::Ewa => match footprint_ellipse(ctx) {
                Some((a, b)) => {
                    let extent = |a: f32, b: f32| 2.0 * (a * a + b * b).sqrt();
                    Vec3::new(extent(a.x, b.x), extent(a.y, b.y), extent(a.z, b.z))
                }
                None => isotropic_widths(ctx),
            },
        };
        let widths = Vec3::new(finite(widths.x), finite(widths.y), finite(widths.z));
        blend_surfaces(surface, &self.other, other_coverage(p, widths));
    }
}

/// The box around a disc `footprint` wide in the tangent plane: along axis a,
/// `footprint · √(1 − n_a²)`.
fn isotropic_widths(ctx: &TextureContext) -> Vec3 {
    let n = ctx.normal;
    let width = |n_a: f32| ctx.footprint * (1.0 - n_a * n_a).max(0.0).sqrt();
    Vec3::new(width(n.x), width(n.y), width(n.z))
}

/// A width that is not finite point-samples instead.
fn finite(width: f32) -> f32 {
    if width.is_finite() {
        width
    } else {
        0.0
    }
}

/// How close to an integer a coordinate must be to count as lying on it: the
/// roundoff of a hit point on a face at that integer, a few f32 ulps.
fn on_boundary_tolerance(t: f32) -> f32 {
    4e-6 * (1.0 + t.abs())
}

/// The point with every coordinate that lies on an integer k (within
/// roundoff) moved just into the cell Rayshade gives it: above k for k > 0,
/// below k for k ≤ 0. Between integers nothing moves.
pub fn rayshade_side_of_boundaries(p: Vec3) -> Vec3 {
    rayshade_side_of_boundaries_along(p, |_, k| f64::from(k))
}

/// [`rayshade_side_of_boundaries`] where `exact(a, k)` gives the coordinate
/// Rayshade's double-precision point has along axis a when ours lies on the
/// integer k (within roundoff): the cell Rayshade's index of it names
/// ([`rayshade_takes_cell_above`]) decides.
fn rayshade_side_of_boundaries_along(p: Vec3, exact: impl Fn(usize, f32) -> f64) -> Vec3 {
    let mut q = [p.x, p.y, p.z];
    for (axis, coordinate) in q.iter_mut().enumerate() {
        let t = *coordinate;
        let k = round_by_cast(t);
        let tolerance = on_boundary_tolerance(t);
        if (t - k).abs() > tolerance {
            continue;
        }
        let above = rayshade_takes_cell_above(exact(axis, k), k);
        *coordinate = if above {
            k + 2.0 * tolerance
        } else {
            k - 2.0 * tolerance
        };
    }
    Vec3::new(q[0], q[1], q[2])
}

/// Whether `checker.c`'s index of the double-precision coordinate `e`, a
/// hair from the integer k, names the cell [k, k + 1) (else [k − 1, k)):
/// `(int)(e > 0 ? e : 1 − e)`, computed as Rayshade computes it. Above 0
/// that is e's side of k; at or below 0 the index of e = k is that of the
/// cell below, and `1 − e` rounds: on k = −2, e = −1.9999999999999998
/// (−2 + 2⁻⁵², one ulp above −2) gives 1 − e = 3 − 2⁻⁵², which rounds to 3,
/// the index of −2 itself (a box top z = 2 under a texture's `rotate 0 1 0
/// 180` has such coordinates wherever x·sin 180° passes half an ulp of 2,
/// and Rayshade shows one cell there).
fn rayshade_takes_cell_above(e: f64, k: f32) -> bool {
    let index = if e > 0.0 {
        floor_by_cast(e)
    } else {
        -floor_by_cast(1.0 - e)
    };
    index == f64::from(k)
}

/// Rayshade's coordinate along `axis` for a point of `ctx` (in texture space)
/// lying on the integer k: on a face perpendicular to that axis, where its
/// hit point lands ([`rayshade_face_coordinate`]); elsewhere k itself.
fn exact_in_texture_space(ctx: &TextureContext, axis: usize, k: f32) -> f64 {
    if ctx.normal[axis].abs() > FACE_NORMAL_COS {
        rayshade_face_coordinate(ctx.ray_origin, ctx.ray_dir, axis, k)
    } else {
        f64::from(k)
    }
}

/// Coordinate `axis` of the texture-space point as Rayshade computes it, in
/// double precision, when ours lies on the integer k, at a hit on a face
/// perpendicular to an axis b of the primitive's space (`surfshade.c`,
/// `texture.c`):
///
/// 1. the model-space ray carried into primitive space by the object's own
///    inverse (`RayTransform`: `PointTransform`, `VecTransform`, then
///    `VecNormalize`), when the object's transforms turn (`own`);
/// 2. the hit there at t = (f − o_b)/d_b on the face b = f, and the point
///    o + t·d (`BoundsIntersect`, `PlaneIntersect`, then `VecAddScaled`);
/// 3. that point carried to model space by the object's forward matrix,
///    then to texture space by `to_texture` (`PointTransform`, in its
///    order: x·m₀ + y·m₁ + z·m₂ + t): Rayshade's own for a texture whose
///    transforms turn, else stochray's carried in double.
///
/// The face is the one the chain maps onto the plane `axis = k`: its
/// plane f = (k − t)/m_b, the number written in the file, rounded to it
/// (our own hit point is a few f32 ulps off it). Under a turn the
/// coordinate is then the face's roundoff plus terms as small as
/// cos 90° = 6·10⁻¹⁷ times the other coordinates, and its sign (or, on
/// k ≠ 0, its rounding at k's magnitude) decides the cell: a floor z = 0
/// under `rotate 1 0 0 90` takes one cell where y > 0 and the other where
/// y < 0. `None` off such faces, and where the chain maps the face onto a
/// plane other than `axis = k` (it then meets k along a line only).
fn rayshade_chain_coordinate(
    model: &TextureContext,
    own: Option<&RayshadeTrans>,
    to_texture: Option<&RayshadeMatrix>,
    axis: usize,
    k: f32,
) -> Option<f64> {
    let wide = |v: Vec3| [f64::from(v.x), f64::from(v.y), f64::from(v.z)];
    let (n, o, d) = (
        wide(model.normal),
        wide(model.ray_origin),
        wide(model.ray_dir),
    );
    rayshade_chain_coordinate_of_ray(n, o, d, own, to_texture, axis, k)
}

/// [`rayshade_chain_coordinate`] for the model-space normal `n` and ray
/// (`o`, `d`) in double precision.
fn rayshade_chain_coordinate_of_ray(
    n: [f64; 3],
    o: [f64; 3],
    d: [f64; 3],
    own: Option<&RayshadeTrans>,
    to_texture: Option<&RayshadeMatrix>,
    axis: usize,
    k: f32,
) -> Option<f64> {
    // Primitive → texture, for the face and its plane only.
    let chain = match (own, to_texture) {
        (Some(own), Some(m)) => own.trans.then(m),
        (Some(own), None) => own.trans,
        (None, Some(m)) => *m,
        (None, None) => RayshadeMatrix::IDENTITY,
    };
    // The normal in primitive space (the forward matrix carries normals
    // back), and the face it is perpendicular to.
    let n = match own {
        Some(own) => own.trans.carry_normal_back(n),
        None => n,
    };
    let length = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let face_axis = (0..3).find(|&b| n[b].abs() > f64::from(FACE_NORMAL_COS) * length)?;
    let along = chain.m[face_axis][axis];
    let across: f64 = (0..3)
        .filter(|&j| j != face_axis)
        .map(|j| chain.m[j][axis].abs())
        .sum();
    if !(along.abs() > 1e-9 && across <= 1e-9 * along.abs()) {
        return None;
    }
    let face = f64::from(((f64::from(k) - chain.t[axis]) / along) as f32);
    let (o, d) = match own {
        Some(own) => {
            let d = own.itrans.apply_vector(d);
            (own.itrans.apply_point(o), normalize_as_rayshade(d)?)
        }
        None => (o, d),
    };
    let (ob, db) = (o[face_axis], d[face_axis]);
    if db == 0.0 || !db.is_finite() || !ob.is_finite() {
        return None;
    }
    let t = (face - ob) / db;
    let hit: [f64; 3] = std::array::from_fn(|j| o[j] + t * d[j]);
    let placed = match own {
        Some(own) => own.trans.apply_point(hit),
        None => hit,
    };
    Some(match to_texture {
        Some(m) => m.apply_point_axis(placed, axis),
        None => placed[axis],
    })
}

/// `VecNormalize`: each component divided by the length (`None` for a zero
/// or non-finite vector).
fn normalize_as_rayshade(v: [f64; 3]) -> Option<[f64; 3]> {
    let length = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (length > 0.0 && length.is_finite()).then(|| v.map(|c| c / length))
}

/// A surface whose normal is within about 0.8° of an axis counts as a face
/// perpendicular to it.
const FACE_NORMAL_COS: f32 = 0.9999;

/// Coordinate `axis` of the hit of the ray (origin, dir) with the face
/// `axis = k`, as Rayshade computes it: t = (k − o)/d, then o + t·d, in double
/// precision. (A ray along the face, d = 0, gives k.)
fn rayshade_face_coordinate(origin: Vec3, dir: Vec3, axis: usize, k: f32) -> f64 {
    let (o, d) = match axis {
        0 => (origin.x, dir.x),
        1 => (origin.y, dir.y),
        _ => (origin.z, dir.z),
    };
    let (o, d, k) = (f64::from(o), f64::from(d), f64::from(k));
    if d == 0.0 || !d.is_finite() || !o.is_finite() {
        return k;
    }
    let t = (k - o) / d;
    o + t * d
}

/// True where the point checker picks the other surface: ⌊x⌋+⌊y⌋+⌊z⌋ odd
/// (for a point already moved off the cell boundaries by
/// [`rayshade_side_of_boundaries`]).
pub fn is_other(p: Vec3) -> bool {
    let parity = p.x.floor() as i64 + p.y.floor() as i64 + p.z.floor() as i64;
    parity.rem_euclid(2) == 1
}

/// The fraction of the box centred at `p` with edge lengths `widths` where
/// [`is_other`] holds (a zero width point-samples that axis).
pub fn other_coverage(p: Vec3, widths: Vec3) -> f32 {
    let mean = square_wave_mean(p.x, widths.x)
        * square_wave_mean(p.y, widths.y)
        * square_wave_mean(p.z, widths.z);
    (0.5 * (1.0 - mean)).clamp(0.0, 1.0) as f32
}

/// Mean of s (±1 by the parity of ⌊t⌋) over [t − w/2, t + w/2].
fn square_wave_mean(t: f32, width: f32) -> f64 {
    // Reduce to one period first so that the small footprint's digits survive.
    let t = rem_two(f64::from(t));
    let width = f64::from(width);
    if width.is_nan() || width < 1e-9 {
        return if t < 1.0 { 1.0 } else { -1.0 };
    }
    let half = 0.5 * width;
    (triangle_wave(t + half) - triangle_wave(t - half)) / width
}

/// ∫₀ᵗ s: 0 at even integers, 1 at odd ones, linear between.
fn triangle_wave(t: f64) -> f64 {
    let r = rem_two(t);
    if r < 1.0 {
        r
    } else {
        2.0 - r
    }
}

/// `t.rem_euclid(2.0)` without `fmod` (a software routine of ~100
/// instructions here: 7 % of a checkered scene). `t − 2⌊t/2⌋` is the same
/// number: `t/2` and `2⌊t/2⌋` are exact, and the difference is the exact
/// remainder (plus 2 for a negative `t`, rounded once, as `rem_euclid`
/// rounds `r + 2`); only a zero's sign may differ, which no caller sees.
#[inline]
fn rem_two(t: f64) -> f64 {
    t - 2.0 * floor_by_cast(t * 0.5)
}

/// `v.floor()` by a truncating conversion (baseline x86-64 has no rounding
/// instruction, so `floor` is a library call); from 2⁵² on every `f64` is
/// an integer already (and ±∞, NaN stay as they are). `-0.0` gives `+0.0`.
#[inline]
fn floor_by_cast(v: f64) -> f64 {
    if v.is_nan() || v.abs() >= 4_503_599_627_370_496.0 {
        return v;
    }
    let t = v as i64 as f64;
    if t > v {
        t - 1.0
    } else {
        t
    }
}

/// `t.round()` (half away from zero) by a truncating conversion, as
/// [`floor_by_cast`]: the fraction `t − trunc(t)` is exact.
#[inline]
fn round_by_cast(t: f32) -> f32 {
    if t.is_nan() || t.abs() >= 8_388_608.0 {
        return t;
    }
    let whole = t as i32 as f32;
    let rounded = if (t - whole).abs() >= 0.5 {
        whole + 1.0f32.copysign(t)
    } else {
        whole
    };
    rounded.copysign(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Color, RayshadeTrans, Vec2};
    use crate::sampling::rng::{mix32, unit_f32};

    #[test]
    fn the_cast_rounding_equals_the_library_rounding() {
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -2.5,
            0.49999997,
            -0.49999997,
            2.0,
            -2.0,
            -1e-30,
            8_388_607.5,
            -8_388_608.0,
            1e30,
            -3e38,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        for i in 0..20_000u32 {
            values.push(f32::from_bits(mix32(i)));
            values.push((random(i) - 0.5) * 40.0);
        }
        // Equal, or both NaN, or zeros of either sign.
        let same64 = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
        for &v in &values {
            let r = round_by_cast(v);
            assert!(
                r.to_bits() == v.round().to_bits() || (r.is_nan() && v.is_nan()),
                "{v}"
            );
            let w = f64::from(v);
            assert!(same64(rem_two(w), w.rem_euclid(2.0)), "{v}");
            assert!(same64(floor_by_cast(w), w.floor()), "{v}");
            let small = w * 1e-3;
            assert!(same64(rem_two(small), small.rem_euclid(2.0)), "{small}");
        }
    }

    fn random(i: u32) -> f32 {
        unit_f32(mix32(i.wrapping_mul(0x2545_F491) ^ 0xABCD_1234))
    }

    #[test]
    fn point_values_follow_the_parity_of_the_cell() {
        assert!(!is_other(Vec3::new(0.5, 0.5, 0.5)));
        assert!(is_other(Vec3::new(1.5, 0.5, 0.5)));
        assert!(!is_other(Vec3::new(1.5, 1.5, 0.5)));
        assert!(is_other(Vec3::new(1.5, 1.5, 1.5)));
        // Negative coordinates: ⌊−0.5⌋ = −1 is odd.
        assert!(is_other(Vec3::new(-0.5, 0.5, 0.5)));
        assert!(!is_other(Vec3::new(-0.5, -0.5, 0.5)));
        assert!(!is_other(Vec3::new(-1.5, 0.2, 0.2)));
        // Point-sampled coverage is the indicator.
        for i in 0..1000 {
            let p = Vec3::new(random(3 * i), random(3 * i + 1), random(3 * i + 2)) * 20.0
                - Vec3::splat(10.0);
            let expected = if is_other(p) { 1.0 } else { 0.0 };
            assert_eq!(other_coverage(p, Vec3::ZERO), expected);
        }
    }

    /// Rayshade's cell index along one axis, `(int)(t > 0 ? t : 1 - t)`,
    /// worked in double precision as `checker.c` does.
    fn rayshade_index(t: f64) -> i64 {
        (if t > 0.0 { t } else { 1.0 - t }) as i64
    }

    fn rayshade_is_other(p: [f64; 3]) -> bool {
        (rayshade_index(p[0]) + rayshade_index(p[1]) + rayshade_index(p[2])) % 2 == 1
    }

    #[test]
    fn faces_on_cell_boundaries_take_rayshades_cell() {
        // Worked by hand from `checker.c`: on z = 0 the index is 1 − 0 = 1
        // (odd); on z = 1 it is 1; on z = 2, 2; on z = −1, 1 + 1 = 2; on x = 0
        // with y, z inside the first cell, 1.
        let cases = [
            ([0.5, 0.5, 0.0], true),
            ([0.5, 0.5, 1.0], true),
            ([0.5, 0.5, 2.0], false),
            ([0.5, 0.5, -1.0], false),
            ([0.5, 0.5, -2.0], true),
            ([0.0, 0.5, 0.5], true),
            ([3.0, -1.0, 0.5], true),
        ];
        for (p, expected) in cases {
            assert_eq!(rayshade_is_other(p), expected, "formula at {p:?}");
            let q = Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32);
            assert_eq!(is_other(rayshade_side_of_boundaries(q)), expected, "{p:?}");
            // A hit point a few ulps either side of the face lands in the same cell.
            for wobble in [-3e-7f32, 3e-7] {
                let r = q + Vec3::splat(wobble) * (Vec3::ONE + q.abs());
                assert_eq!(is_other(rayshade_side_of_boundaries(r)), expected, "{r:?}");
            }
        }
    }

    #[test]
    fn a_floor_on_a_cell_boundary_takes_the_side_rayshades_roundoff_gives() {
        // Rays from (8, −5, 4) down to the floor z = 0: Rayshade's point
        // o + ((0 − o)/d)·d is 0 or one ulp above it, never below (worked in
        // f64 here as in Rayshade), and the cell follows: index 1 on 0, index
        // 0 just above (different parities).
        let origin = Vec3::new(8.0, -5.0, 4.0);
        let (mut above, mut on) = (0, 0);
        for i in 0..4000 {
            let target = Vec3::new(random(2 * i) * 40.0 - 20.0, random(2 * i + 1) * 40.0, 0.0);
            let dir = (target - origin).normalize();
            let t = (0.0 - f64::from(origin.z)) / f64::from(dir.z);
            let z = f64::from(origin.z) + t * f64::from(dir.z);
            assert!(z >= 0.0, "{z}");
            let exact = [f64::from(target.x) + 0.25, 0.5, z];
            let point = Vec3::new(exact[0] as f32, 0.5, 0.0);
            let ctx_point = rayshade_side_of_boundaries_along(point, |axis, k| match axis {
                2 => rayshade_face_coordinate(origin, dir, axis, k),
                _ => f64::from(k),
            });
            assert_eq!(is_other(ctx_point), rayshade_is_other(exact), "{target:?}");
            if z > 0.0 {
                above += 1;
            } else {
                on += 1;
            }
        }
        // Both happen, so the test sees both sides.
        assert!(above > 100 && on > 100, "{above} above, {on} on");
    }

    #[test]
    fn a_floor_under_a_quarter_turn_takes_the_cell_of_rayshades_tiny_terms() {
        // `plane 0 0 0 0 0 1 texture checker red rotate 1 0 0 90`. Rayshade's
        // rotation (rotate.c, axis x, c = cos 90° = 6.1e-17 in double) has
        // rows (1 0 0) (0 c 1) (0 −1 c), and MatrixInvert's cofactors give
        // the model-to-texture rows (1 −0 0) (−0 c −1) (0 1 c): a floor point
        // (x, y, z) goes to (x, c·y + z, −y + c·z), z being 0 or an ulp above
        // (o + t·d). Its texture y is a few 1e-17 of either sign, and
        // checker.c's (int)(t > 0 ? t : 1 − t) puts y > 0 and y < 0 in
        // different cells (measured on the oracle: the floor's halves differ).
        let c = std::f64::consts::FRAC_PI_2.cos();
        let to_texture = Transform::rotate(Vec3::X, 90.0).unwrap().inverse().unwrap();
        let origin = Vec3::new(0.3, -8.0, 5.0);
        let (mut positive, mut negative) = (0, 0);
        for i in 0..2000 {
            let (u, v) = (random(2 * i), random(2 * i + 1));
            let target = Vec3::new(u * 20.0 - 10.0, v * 20.0 - 10.0, 0.0);
            let dir = (target - origin).normalize();
            let z = rayshade_face_coordinate(origin, dir, 2, 0.0);
            let (x, y) = (f64::from(target.x), f64::from(target.y));
            let rayshade = [x, c * y + z, -y + c * z];
            let model = TextureContext {
                point: target,
                normal: Vec3::Z,
                ray_dir: dir,
                ray_origin: origin,
                ..TextureContext::default()
            };
            let texture = TextureContext {
                point: to_texture.apply_point(target),
                normal: to_texture.apply_vector(Vec3::Z),
                ..model
            };
            let point = rayshade_side_of_boundaries_along(texture.point, |axis, k| {
                let matrix = RayshadeMatrix::of(&to_texture);
                rayshade_chain_coordinate(&model, None, Some(&matrix), axis, k)
                    .unwrap_or_else(|| exact_in_texture_space(&texture, axis, k))
            });
            assert_eq!(is_other(point), rayshade_is_other(rayshade), "{target:?}");
            if rayshade[1] > 0.0 {
                positive += 1;
            } else {
                negative += 1;
            }
        }
        assert!(positive > 500 && negative > 500, "{positive} / {negative}");
    }

    /// A texture matrix, a face's axis, a ray's direction, a texture axis on
    /// a boundary, its integer, and Rayshade's coordinate there.
    type Measured<'a> = (&'a RayshadeMatrix, usize, [f64; 3], usize, f32, f64);

    #[test]
    fn faces_on_boundaries_other_than_0_take_the_cell_rayshade_computed() {
        // Measured on Rayshade 4.0.6 (its CheckerApply's point and ray, read
        // with a debugger at one sample a pixel from the eye (3, -8, 6)):
        // boxes -1 -1 -1 1 1 1 under `texture checker ... rotate 1 1 1 120`
        // and -1 -1 0 1 1 2 under `rotate 0 1 0 180`. Each row: the texture
        // matrix, the face's axis in model space, the ray's direction, the
        // texture axis on a boundary, its integer, and Rayshade's coordinate.
        let eye = [3.0, -8.0, 6.0];
        let turned =
            |axis: [f64; 3], degrees: f64| RayshadeTrans::rotate(axis, degrees).unwrap().itrans;
        let tilted = turned([1.0, 1.0, 1.0], 120.0);
        let half = turned([0.0, 1.0, 0.0], 180.0);
        #[rustfmt::skip]
        let cases: [Measured; 5] = [
            (&tilted, 1, [-0.34105137062185775, 0.7551940037038378, -0.5597910140103359], 0, -1.0, -1.0000000000000009),
            (&tilted, 2, [-0.3286286269187886, 0.8178359834634699, -0.47238493807678766], 1, 1.0, 0.9999999999999999),
            (&tilted, 2, [-0.3367969776869254, 0.799163503079946, -0.4979010857248073], 1, 1.0, 0.9999999999999999),
            (&tilted, 2, [-0.37327571013666044, 0.8009152811047894, -0.46818795020248877], 1, 1.0, 1.0),
            // x·sin 180° passes half an ulp of 2 on the top z = 2: the
            // coordinate is −2 + 2⁻⁵², and checker.c's 1 − t rounds it back
            // to 3, the index of −2 itself.
            (&half, 2, [-0.2043326034060659, 0.8940825625617022, -0.39857817113886124], 2, -2.0, -1.9999999999999998),
        ];
        for (matrix, face, dir, axis, k, rayshade) in cases {
            let mut normal = [0.0; 3];
            normal[face] = 1.0;
            let ours =
                rayshade_chain_coordinate_of_ray(normal, eye, dir, None, Some(matrix), axis, k);
            assert_eq!(ours, Some(rayshade), "{dir:?}");
            // checker.c's index of Rayshade's coordinate names our cell.
            let index = rayshade_index(rayshade);
            let floor_equivalent = if rayshade > 0.0 { index } else { -index };
            assert_eq!(
                rayshade_takes_cell_above(rayshade, k),
                floor_equivalent == k as i64,
                "{rayshade}"
            );
        }
        assert!(!rayshade_takes_cell_above(-1.9999999999999998, -2.0));
        assert!(rayshade_takes_cell_above(-1.9999999999999996, -2.0));
        assert!(!rayshade_takes_cell_above(0.9999999999999999, 1.0));
        assert!(rayshade_takes_cell_above(1.0, 1.0) && !rayshade_takes_cell_above(0.0, 0.0));
    }

    #[test]
    fn an_objects_own_turn_is_followed_through_its_primitive_space() {
        // `box 0 0 0 1 1 1 rotate 1 1 0 180`: the face x' = 0 of the box is
        // the model plane y = 0 (the turn swaps x and y and flips z). The
        // coordinate there is Rayshade's sum, worked here step by step from
        // surfshade.c and intersect.c: the ray carried into the box's space
        // and normalised, t = (0 − o'x)/d'x, o' + t·d', then the forward
        // matrix (terms −2.2e-16 and ±8.7e-17 beside 1).
        let own = RayshadeTrans::rotate([1.0, 1.0, 0.0], 180.0).unwrap();
        let o = [3.0, -8.0, 6.0];
        let towards = |target: [f64; 3]| {
            normalize_as_rayshade(std::array::from_fn(|i| target[i] - o[i])).unwrap()
        };
        let d = towards([0.3, 0.0, -0.6]);
        let o_prim = own.itrans.apply_point(o);
        let d_prim = normalize_as_rayshade(own.itrans.apply_vector(d)).unwrap();
        let t = (0.0 - o_prim[0]) / d_prim[0];
        let hit: [f64; 3] = std::array::from_fn(|j| o_prim[j] + t * d_prim[j]);
        let m = &own.trans.m;
        let rayshade = hit[0] * m[0][1] + hit[1] * m[1][1] + hit[2] * m[2][1] + own.trans.t[1];
        let y = [0.0, 1.0, 0.0];
        let ours = rayshade_chain_coordinate_of_ray(y, o, d, Some(&own), None, 1, 0.0);
        assert_eq!(ours, Some(rayshade));
        // Its sign is the tiny terms' (the turn's −2.2e-16·x and
        // −8.7e-17·z beside the face's own roundoff), where stochray's f32
        // point has 0 to within an f32 ulp.
        assert!(rayshade != 0.0 && rayshade.abs() < 1e-15, "{rayshade}");
        // A face the chain maps onto a plane other than x = k meets it along
        // a line only: not for this rule.
        let slanted = RayshadeTrans::rotate([0.0, 0.0, 1.0], 30.0).unwrap();
        let x = [1.0, 0.0, 0.0];
        assert_eq!(
            rayshade_chain_coordinate_of_ray(x, o, d, Some(&slanted), None, 0, 0.0),
            None
        );
    }

    #[test]
    fn away_from_boundaries_the_cells_are_rayshades() {
        for i in 0..2000 {
            let p = Vec3::new(random(3 * i), random(3 * i + 1), random(3 * i + 2)) * 20.0
                - Vec3::splat(10.0);
            let formula = rayshade_is_other([f64::from(p.x), f64::from(p.y), f64::from(p.z)]);
            assert_eq!(is_other(rayshade_side_of_boundaries(p)), formula, "{p:?}");
        }
    }

    #[test]
    fn filtered_coverage_matches_brute_force() {
        let boxes = [
            (Vec3::new(0.3, 0.6, 0.1), Vec3::new(0.5, 0.5, 0.0)),
            (Vec3::new(0.9, -1.2, 0.5), Vec3::new(1.3, 0.2, 0.7)),
            (Vec3::new(10.01, 3.99, -0.5), Vec3::new(0.05, 0.05, 0.05)),
            (Vec3::new(2.5, 2.5, 0.5), Vec3::new(3.7, 0.0, 0.0)),
        ];
        let n = 40_000;
        for (k, (centre, widths)) in boxes.into_iter().enumerate() {
            let mut hits = 0;
            for i in 0..n {
                let seed = (k as u32 * n + i) * 3;
                let offset =
                    Vec3::new(random(seed), random(seed + 1), random(seed + 2)) - Vec3::splat(0.5);
                if is_other(centre + offset.mul_elem(widths)) {
                    hits += 1;
                }
            }
            let brute = hits as f32 / n as f32;
            // Binomial standard error ≤ 0.5/√n = 0.0025; allow 4 of them.
            let analytic = other_coverage(centre, widths);
            assert!(
                (brute - analytic).abs() < 0.01,
                "box {centre:?} ± {widths:?}: brute {brute}, analytic {analytic}"
            );
        }
    }

    #[test]
    fn a_wide_footprint_tends_to_an_even_mix() {
        let c = other_coverage(Vec3::new(0.37, 0.81, 0.5), Vec3::new(200.0, 200.0, 0.0));
        assert!((c - 0.5).abs() < 0.01, "{c}");
    }

    #[test]
    fn a_floor_on_a_cell_boundary_does_not_flicker() {
        let other = Surface {
            diffuse: Color::ONE,
            ..Surface::default()
        };
        let texture = CheckerTexture::new(other);
        let mut seen = Vec::new();
        for z in [0.0, 1e-7, -1e-7] {
            let ctx = TextureContext {
                point: Vec3::new(0.5, 0.5, z),
                normal: Vec3::Z,
                uv: Vec2::new(0.0, 0.0),
                ..TextureContext::default()
            };
            let mut surface = Surface::default();
            texture.apply(&ctx, &mut surface);
            seen.push(surface.diffuse);
        }
        assert!(seen.iter().all(|&c| c == seen[0]), "{seen:?}");
        // Rayshade's index on z = 0 is 1 − 0 = 1: the other surface.
        assert_eq!(seen[0], Color::ONE);
    }

    /// A white floor with black checks seen from 1 unit up, toward the
    /// horizon, rendered through the whole pipeline at `samples`² per pixel.
    fn render_floor(samples: u32) -> crate::image_io::RgbImage {
        use crate::error::SourceLocation;
        use crate::render::{render, RenderConfig};
        use crate::scene::description::*;
        let here = || SourceLocation::new("floor.ray", 1, 1);
        let mut desc = SceneDescription::default();
        let white = desc.add_surface(NamedSurface {
            name: None,
            surface: Surface {
                ambient: Color::splat(0.2),
                diffuse: Color::splat(0.8),
                ..Surface::default()
            },
            location: here(),
        });
        // Not quite black, so that every floor pixel is brighter than the
        // black background.
        let black = desc.add_surface(NamedSurface {
            name: None,
            surface: Surface {
                ambient: Color::splat(0.05),
                ..Surface::default()
            },
            location: here(),
        });
        // Mid-cell in z (a floor on a cell boundary would mix in Rayshade's
        // roundoff, which this test is not about).
        let mut floor = ObjectDesc::new(
            ShapeDesc::Plane {
                point: Vec3::new(0.0, 0.0, -0.5),
                normal: Vec3::Z,
            },
            Some(white),
            here(),
        );
        floor.textures.push(TextureDesc {
            kind: TextureKind::Checker { surface: black },
            location: here(),
        });
        desc.objects.push(floor);
        desc.lights.push(LightDesc {
            color: Color::ONE,
            kind: LightKind::Directional { direction: Vec3::Z },
            casts_shadows: true,
            location: here(),
        });
        desc.camera = CameraDesc {
            eye: Vec3::new(0.3, 0.2, 0.5),
            look: Vec3::new(0.3, 30.2, -1.5),
            up: Vec3::Z,
            hfov: 60.0,
            ..CameraDesc::default()
        };
        desc.render.width = 96;
        desc.render.height = 64;
        desc.render.samples = samples;
        let (scene, _) = crate::scene::build(&desc).expect("the floor builds");
        let config = RenderConfig {
            threads: 2,
            ..RenderConfig::default()
        };
        render(&scene, &config, &|_| {}).expect("renders").image
    }

    #[test]
    fn a_checkerboard_to_the_horizon_does_not_alias_at_one_sample() {
        let one = render_floor(1);
        let reference = render_floor(16);
        let (w, h) = (one.width as usize, one.height as usize);
        let at = |image: &crate::image_io::RgbImage, x: usize, y: usize| image.pixels[y * w + x].x;
        // The floor lies below the horizon, which is a little above the middle
        // (the camera looks down by atan(2/30) ≈ 3.8° of a ≈ 41° vertical field);
        // "far away" is the band of rows just below it, where cells are smaller
        // than a pixel.
        let floor_rows: Vec<usize> = (0..h)
            .filter(|&y| (0..w).all(|x| reference.pixels[y * w + x].x > 0.0))
            .collect();
        // The far band: the five rows below the one holding the horizon, where
        // a pixel spans two cells or more in depth.
        let far_rows = &floor_rows[1..6];
        assert!(
            floor_rows.len() > 20,
            "the floor covers {} rows",
            floor_rows.len()
        );
        let rmse = |rows: &[usize]| {
            let mut sum = 0.0f64;
            for &y in rows {
                for x in 0..w {
                    sum += f64::from(at(&one, x, y) - at(&reference, x, y)).powi(2);
                }
            }
            (sum / (rows.len() * w) as f64).sqrt()
        };
        // Point-sampled, a far pixel is white (1.0) or black (0.05) at random
        // against a reference near their mean: an error of half the contrast,
        // ≈ 0.47. Filtered, the far band is the mean too; allow an eighth.
        let far = rmse(far_rows);
        assert!(far < 0.06, "far-field RMSE {far}");
        // Nearer, cells are a pixel or more wide and every pixel is an edge; a
        // single jittered sample with a one-pixel box filter still differs from
        // the 256-sample pixel there (noise, not aliasing), so the bound over
        // the whole floor only rules out gross errors.
        let whole = rmse(&floor_rows);
        assert!(whole < 0.2, "whole-floor RMSE {whole}");
        // High-frequency energy far away: neighbouring pixels differ little.
        let mut energy = 0.0f64;
        for &y in far_rows {
            for x in 1..w {
                energy += f64::from(at(&one, x, y) - at(&one, x - 1, y)).powi(2);
            }
        }
        let energy = energy / (far_rows.len() * (w - 1)) as f64;
        // A point-sampled far band would give 2·0.47² ≈ 0.45.
        assert!(energy < 0.01, "neighbour-difference energy {energy}");
    }
}
