//! Rayshade's transforms as Rayshade computes them, in double precision
//! (`libcommon/transform.c`, `rotate.c`): a forward matrix and the inverse
//! built beside it, each a 3 × 3 part and a translation, points carried as
//! row vectors (`PointTransform`: x·m₀ + y·m₁ + z·m₂ + t).
//!
//! stochray's own transforms are f32 and composed its own way; these are kept
//! only where Rayshade's last bits decide what is seen: a solid texture's cell
//! on a face lying on a cell boundary under a turn about a tilted axis, where
//! the ±10⁻¹⁶ terms of Rayshade's turn (sin 180°, and n² = 0.4999999999999999
//! for the axis (1, 1, 0) normalised by dividing by √2) pick the cell.

/// Rayshade's `RSMatrix`: `m[row][column]` and the translation row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayshadeMatrix {
    pub m: [[f64; 3]; 3],
    pub t: [f64; 3],
}

impl RayshadeMatrix {
    pub const IDENTITY: RayshadeMatrix = RayshadeMatrix {
        m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        t: [0.0; 3],
    };

    /// stochray's f32 transform carried in double (its rows are this
    /// matrix's columns), for the same sums where Rayshade's own was not kept.
    pub fn of(transform: &crate::math::Transform) -> RayshadeMatrix {
        let rows = &transform.rows;
        RayshadeMatrix {
            m: std::array::from_fn(|i| std::array::from_fn(|j| f64::from(rows[j][i]))),
            t: std::array::from_fn(|j| f64::from(transform.translation[j])),
        }
    }

    /// `PointTransform`, in its order of operations.
    #[inline]
    pub fn apply_point(&self, p: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        std::array::from_fn(|j| p[0] * m[0][j] + p[1] * m[1][j] + p[2] * m[2][j] + self.t[j])
    }

    /// Coordinate `axis` of [`RayshadeMatrix::apply_point`].
    #[inline]
    pub fn apply_point_axis(&self, p: [f64; 3], axis: usize) -> f64 {
        let m = &self.m;
        p[0] * m[0][axis] + p[1] * m[1][axis] + p[2] * m[2][axis] + self.t[axis]
    }

    /// `VecTransform`: the 3 × 3 part alone, in `PointTransform`'s order.
    #[inline]
    pub fn apply_vector(&self, v: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        std::array::from_fn(|j| v[0] * m[0][j] + v[1] * m[1][j] + v[2] * m[2][j])
    }

    /// A normal of the space this matrix maps to, carried back to the space
    /// it maps from (up to length): with points as row vectors p·M, a normal
    /// there is M·n (`NormalTransform` by the transpose of the inverse).
    #[inline]
    pub fn carry_normal_back(&self, n: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        std::array::from_fn(|i| m[i][0] * n[0] + m[i][1] * n[1] + m[i][2] * n[2])
    }

    /// `MatrixMult(self, next)`: `self` first, then `next`.
    pub fn then(&self, next: &RayshadeMatrix) -> RayshadeMatrix {
        let (a, b) = (&self.m, &next.m);
        let m = std::array::from_fn(|i| {
            std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j])
        });
        let t = std::array::from_fn(|j| {
            self.t[0] * b[0][j] + self.t[1] * b[1][j] + self.t[2] * b[2][j] + next.t[j]
        });
        RayshadeMatrix { m, t }
    }

    /// `MatrixInvert`: the adjugate over the determinant, in Rayshade's
    /// order (the cofactors, `d` from the first row, the signs by dividing
    /// by `d` and by `−d`); `None` where Rayshade stops ("Singular matrix.").
    pub fn inverse(&self) -> Option<RayshadeMatrix> {
        let a = &self.m;
        let mut c = [[0.0f64; 3]; 3];
        c[0][0] = a[1][1] * a[2][2] - a[1][2] * a[2][1];
        c[1][0] = a[1][0] * a[2][2] - a[1][2] * a[2][0];
        c[2][0] = a[1][0] * a[2][1] - a[1][1] * a[2][0];
        c[0][1] = a[0][1] * a[2][2] - a[0][2] * a[2][1];
        c[1][1] = a[0][0] * a[2][2] - a[0][2] * a[2][0];
        c[2][1] = a[0][0] * a[2][1] - a[0][1] * a[2][0];
        c[0][2] = a[0][1] * a[1][2] - a[0][2] * a[1][1];
        c[1][2] = a[0][0] * a[1][2] - a[0][2] * a[1][0];
        c[2][2] = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let d = a[0][0] * c[0][0] - a[0][1] * c[1][0] + a[0][2] * c[2][0];
        // (A NaN determinant is singular too.)
        if d.is_nan() || d.abs() < 1e-10 {
            return None;
        }
        for (i, j) in [(0, 0), (0, 2), (1, 1), (2, 0), (2, 2)] {
            c[i][j] /= d;
        }
        for (i, j) in [(0, 1), (1, 0), (1, 2), (2, 1)] {
            c[i][j] /= -d;
        }
        let s = &self.t;
        let t = std::array::from_fn(|j| -(c[0][j] * s[0] + c[1][j] * s[1] + c[2][j] * s[2]));
        Some(RayshadeMatrix { m: c, t })
    }
}

/// Rayshade's `Trans`: the forward matrix and its inverse, each built as
/// Rayshade builds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayshadeTrans {
    pub trans: RayshadeMatrix,
    pub itrans: RayshadeMatrix,
}

impl RayshadeTrans {
    pub const IDENTITY: RayshadeTrans = RayshadeTrans {
        trans: RayshadeMatrix::IDENTITY,
        itrans: RayshadeMatrix::IDENTITY,
    };

    /// `translate x y z` (`TranslationMatrix` and its negation).
    pub fn translate(v: [f64; 3]) -> RayshadeTrans {
        let at = |t: [f64; 3]| RayshadeMatrix {
            t,
            ..RayshadeMatrix::IDENTITY
        };
        RayshadeTrans {
            trans: at(v),
            itrans: at(v.map(|c| -c)),
        }
    }

    /// `scale x y z` (`ScaleMatrix` of the factors and of their reciprocals).
    pub fn scale(f: [f64; 3]) -> RayshadeTrans {
        let diagonal = |f: [f64; 3]| RayshadeMatrix {
            m: [[f[0], 0.0, 0.0], [0.0, f[1], 0.0], [0.0, 0.0, f[2]]],
            t: [0.0; 3],
        };
        RayshadeTrans {
            trans: diagonal(f),
            itrans: diagonal(f.map(|c| 1.0 / c)),
        }
    }

    /// `rotate x y z degrees` (`RotationMatrix` from the normalised axis and
    /// `deg2rad`, the inverse by `MatrixInvert`); `None` for an axis of zero
    /// length or a singular result.
    pub fn rotate(axis: [f64; 3], degrees: f64) -> Option<RayshadeTrans> {
        let length = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if length.is_nan() || length <= 0.0 {
            return None;
        }
        let [n1, n2, n3] = axis.map(|c| c / length);
        let theta = degrees * std::f64::consts::PI / 180.0;
        let (s, c) = (theta.sin(), theta.cos());
        let m = [
            [
                n1 * n1 + (1.0 - n1 * n1) * c,
                n1 * n2 * (1.0 - c) + n3 * s,
                n1 * n3 * (1.0 - c) - n2 * s,
            ],
            [
                n1 * n2 * (1.0 - c) - n3 * s,
                n2 * n2 + (1.0 - n2 * n2) * c,
                n2 * n3 * (1.0 - c) + n1 * s,
            ],
            [
                n1 * n3 * (1.0 - c) + n2 * s,
                n2 * n3 * (1.0 - c) - n1 * s,
                n3 * n3 + (1.0 - n3 * n3) * c,
            ],
        ];
        let trans = RayshadeMatrix { m, t: [0.0; 3] };
        Some(RayshadeTrans {
            trans,
            itrans: trans.inverse()?,
        })
    }

    /// `transform` with the images of the axes as rows and a translation
    /// (`ArbitraryMatrix`, the inverse by `MatrixInvert`).
    pub fn matrix(rows: [[f64; 3]; 3], t: [f64; 3]) -> Option<RayshadeTrans> {
        let trans = RayshadeMatrix { m: rows, t };
        Some(RayshadeTrans {
            trans,
            itrans: trans.inverse()?,
        })
    }

    /// `TransCompose(self, next)`: `self` first, then `next`; the inverse is
    /// the product of the inverses the other way round.
    pub fn then(&self, next: &RayshadeTrans) -> RayshadeTrans {
        RayshadeTrans {
            trans: self.trans.then(&next.trans),
            itrans: next.itrans.then(&self.itrans),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_half_turn_about_a_tilted_axis_keeps_rayshades_tiny_terms() {
        // Worked by hand from rotate.c and VecNormalize: n1 = n2 = 1/√2 by a
        // division (n1² = 0.4999999999999999 in double), sin π =
        // 1.2246467991473532e-16, cos π = −1.
        let t = RayshadeTrans::rotate([1.0, 1.0, 0.0], 180.0).unwrap();
        let n = 1.0 / 2f64.sqrt();
        let n_sq = n * n;
        assert_eq!(n_sq, 0.4999999999999999);
        let s = std::f64::consts::PI.sin();
        assert_eq!(t.trans.m[0][0], n_sq - (1.0 - n_sq));
        assert_eq!(t.trans.m[0][1], n_sq * 2.0);
        assert_eq!(t.trans.m[2][1], -n * s);
        assert!(t.trans.m[0][0] != 0.0 && t.trans.m[0][0].abs() < 1e-15);
        // The inverse is Rayshade's adjugate over the determinant: close to
        // the transpose, with tiny terms of its own.
        for i in 0..3 {
            for j in 0..3 {
                assert!((t.itrans.m[i][j] - t.trans.m[j][i]).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn composing_keeps_the_order_written() {
        // `translate 1 0 0 scale 2 2 2`: the point moves, then scales.
        let t = RayshadeTrans::translate([1.0, 0.0, 0.0]).then(&RayshadeTrans::scale([2.0; 3]));
        assert_eq!(t.trans.apply_point([0.0, 1.0, 0.0]), [2.0, 2.0, 0.0]);
        assert_eq!(t.itrans.apply_point([2.0, 2.0, 0.0]), [0.0, 1.0, 0.0]);
        assert!(RayshadeTrans::rotate([0.0; 3], 30.0).is_none());
        assert!(RayshadeTrans::matrix(
            [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
            [0.0; 3]
        )
        .is_none());
    }
}
