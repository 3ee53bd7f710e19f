//! Affine transforms: Rayshade's `translate`, `scale`, `rotate` and `transform`.
//!
//! Rayshade (`transform.c`) multiplies row vectors, `p' = p·M + t`, and composes
//! the transforms written after an object in the order they are written: the
//! first one listed moves the object first. Here the matrix is stored for column
//! vectors (`p' = M p + t`), so a Rayshade matrix appears transposed; the
//! `transform` statement's first three numbers are the image of the x axis.
//!
//! Normals go through the inverse transpose, which keeps them perpendicular to
//! the surface under non-uniform scale.

use crate::math::Vec3;

/// `p ↦ M p + t` with `M` stored by rows (`rows[i]` is row i of M).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub rows: [Vec3; 3],
    pub translation: Vec3,
}

impl Default for Transform {
    fn default() -> Transform {
        Transform::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        rows: [Vec3::X, Vec3::Y, Vec3::Z],
        translation: Vec3::ZERO,
    };

    pub fn translate(offset: Vec3) -> Transform {
        Transform {
            translation: offset,
            ..Transform::IDENTITY
        }
    }

    pub fn scale(factors: Vec3) -> Transform {
        Transform {
            rows: [
                Vec3::new(factors.x, 0.0, 0.0),
                Vec3::new(0.0, factors.y, 0.0),
                Vec3::new(0.0, 0.0, factors.z),
            ],
            translation: Vec3::ZERO,
        }
    }

    /// A right-handed rotation by `degrees` about `axis` (Rodrigues' formula);
    /// `None` for a zero axis.
    pub fn rotate(axis: Vec3, degrees: f32) -> Option<Transform> {
        Some(Transform::rodrigues(axis.try_normalize()?, degrees))
    }

    /// Rayshade's matrix for a rotation axis it cannot normalise (rotate.c:
    /// shorter than its EPSILON, 1e-5, zero included): the same formula with
    /// the axis as written, so cos θ times the identity plus terms in the
    /// axis's tiny components. A zero axis scales by cos θ (by −1 at 180°);
    /// at 90° the matrix is singular.
    pub fn rotate_about_short_axis(axis: Vec3, degrees: f32) -> Transform {
        Transform::rodrigues(axis, degrees)
    }

    fn rodrigues(n: Vec3, degrees: f32) -> Transform {
        let (s, c) = (degrees as f64).to_radians().sin_cos();
        let (s, c) = (s as f32, c as f32);
        let k = 1.0 - c;
        Transform {
            rows: [
                Vec3::new(
                    n.x * n.x * k + c,
                    n.x * n.y * k - n.z * s,
                    n.x * n.z * k + n.y * s,
                ),
                Vec3::new(
                    n.y * n.x * k + n.z * s,
                    n.y * n.y * k + c,
                    n.y * n.z * k - n.x * s,
                ),
                Vec3::new(
                    n.z * n.x * k - n.y * s,
                    n.z * n.y * k + n.x * s,
                    n.z * n.z * k + c,
                ),
            ],
            translation: Vec3::ZERO,
        }
    }

    /// Rayshade's `transform a b c d e f g h i [tx ty tz]`: `(a, b, c)` is where
    /// the x axis goes, `(d, e, f)` the y axis, `(g, h, i)` the z axis.
    pub fn from_axis_images(x: Vec3, y: Vec3, z: Vec3, translation: Vec3) -> Transform {
        Transform {
            rows: [
                Vec3::new(x.x, y.x, z.x),
                Vec3::new(x.y, y.y, z.y),
                Vec3::new(x.z, y.z, z.z),
            ],
            translation,
        }
    }

    /// `self` first, then `next` (Rayshade's order of transforms in a file).
    pub fn then(&self, next: &Transform) -> Transform {
        let column = |j: usize| Vec3::new(self.rows[0][j], self.rows[1][j], self.rows[2][j]);
        let (c0, c1, c2) = (column(0), column(1), column(2));
        let row = |i: usize| {
            let r = next.rows[i];
            Vec3::new(r.dot(c0), r.dot(c1), r.dot(c2))
        };
        Transform {
            rows: [row(0), row(1), row(2)],
            translation: next.apply_vector(self.translation) + next.translation,
        }
    }

    /// The component-wise blend `(1 − f) self + f other` of both matrices
    /// and translations (a keyframe table's value between two keys).
    pub fn lerp(&self, other: &Transform, f: f32) -> Transform {
        Transform {
            rows: [
                self.rows[0].lerp(other.rows[0], f),
                self.rows[1].lerp(other.rows[1], f),
                self.rows[2].lerp(other.rows[2], f),
            ],
            translation: self.translation.lerp(other.translation, f),
        }
    }

    #[inline]
    pub fn apply_point(&self, p: Vec3) -> Vec3 {
        self.apply_vector(p) + self.translation
    }

    #[inline]
    pub fn apply_vector(&self, v: Vec3) -> Vec3 {
        Vec3::new(
            self.rows[0].dot(v),
            self.rows[1].dot(v),
            self.rows[2].dot(v),
        )
    }

    /// `Mᵀ v`: with `self` the inverse of a transform, this carries that
    /// transform's normals (not normalised).
    #[inline]
    pub fn apply_transpose(&self, v: Vec3) -> Vec3 {
        self.rows[0] * v.x + self.rows[1] * v.y + self.rows[2] * v.z
    }

    pub fn determinant(&self) -> f32 {
        let [a, b, c] = self.rows;
        a.dot(b.cross(c))
    }

    /// The inverse; `None` if the matrix is singular (or nearly: a scale of 0 in
    /// some direction) or not finite.
    pub fn inverse(&self) -> Option<Transform> {
        let [a, b, c] = self.rows;
        let det = a.dot(b.cross(c));
        let scale = a.length() * b.length() * c.length();
        if !det.is_finite() || det.abs() <= 1e-12 * scale.max(f32::MIN_POSITIVE) || scale == 0.0 {
            return None;
        }
        // The inverse's columns are the cross products of the rows over det.
        let (c0, c1, c2) = (b.cross(c) / det, c.cross(a) / det, a.cross(b) / det);
        let rows = [
            Vec3::new(c0.x, c1.x, c2.x),
            Vec3::new(c0.y, c1.y, c2.y),
            Vec3::new(c0.z, c1.z, c2.z),
        ];
        let linear = Transform {
            rows,
            translation: Vec3::ZERO,
        };
        let inverse = Transform {
            rows,
            translation: -linear.apply_vector(self.translation),
        };
        (inverse.rows.iter().all(|r| r.is_finite()) && inverse.translation.is_finite())
            .then_some(inverse)
    }

    pub fn is_identity(&self) -> bool {
        *self == Transform::IDENTITY
    }

    /// True if the transform only moves points (exactly).
    pub fn is_translation(&self) -> bool {
        self.rows == Transform::IDENTITY.rows
    }

    /// `Some(s)` if the linear part is `s` times the identity (s > 0): a
    /// translation plus a uniform scale, which maps spheres to spheres and keeps
    /// their texture coordinates.
    pub fn uniform_scale(&self) -> Option<f32> {
        let s = self.rows[0].x;
        let expected = Transform::scale(Vec3::splat(s)).rows;
        (s > 0.0 && self.rows == expected).then_some(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_util::{assert_vec_close, v};

    #[test]
    fn rotation_is_right_handed() {
        let r = Transform::rotate(Vec3::Z, 90.0).unwrap();
        assert_vec_close(r.apply_point(Vec3::X), Vec3::Y, 1e-6);
        assert_vec_close(r.apply_point(Vec3::Y), -Vec3::X, 1e-6);
        let r = Transform::rotate(Vec3::X, 90.0).unwrap();
        assert_vec_close(r.apply_point(Vec3::Y), Vec3::Z, 1e-6);
        let r = Transform::rotate(v(1.0, 1.0, 1.0), 120.0).unwrap();
        // A third of a turn about the diagonal cycles the axes.
        assert_vec_close(r.apply_point(Vec3::X), Vec3::Y, 1e-5);
        assert_vec_close(r.apply_point(Vec3::Z), Vec3::X, 1e-5);
        assert!(Transform::rotate(Vec3::ZERO, 10.0).is_none());
    }

    #[test]
    fn a_short_axis_makes_rayshades_matrix() {
        // Measured with Rayshade 4.0.6: `rotate 0 0 0 60` draws a box as
        // `scale 0.5 0.5 0.5` does, bit for bit, and `rotate 0 0 0 120` as
        // `scale -0.5 -0.5 -0.5`.
        let half = Transform::rotate_about_short_axis(Vec3::ZERO, 60.0);
        assert_vec_close(half.apply_point(v(2.0, -4.0, 6.0)), v(1.0, -2.0, 3.0), 1e-6);
        let flip = Transform::rotate_about_short_axis(Vec3::ZERO, 120.0);
        assert_vec_close(
            flip.apply_point(v(2.0, -4.0, 6.0)),
            v(-1.0, 2.0, -3.0),
            1e-6,
        );
        // A 1e-6 axis adds terms of that size only.
        let tiny = Transform::rotate_about_short_axis(v(1e-6, 0.0, 0.0), 60.0);
        assert_vec_close(tiny.apply_point(v(0.0, 2.0, 0.0)), v(0.0, 1.0, 0.0), 1e-5);
        // A huge axis is an ordinary rotation.
        let r = Transform::rotate(v(0.0, 0.0, 1e20), 90.0).unwrap();
        assert_vec_close(r.apply_point(Vec3::X), Vec3::Y, 1e-6);
    }

    #[test]
    fn composition_applies_the_first_transform_first() {
        let t = Transform::translate(v(1.0, 0.0, 0.0));
        let r = Transform::rotate(Vec3::Z, 90.0).unwrap();
        // translate 1 0 0 then rotate 0 0 1 90: (0,0,0) → (1,0,0) → (0,1,0).
        assert_vec_close(t.then(&r).apply_point(Vec3::ZERO), Vec3::Y, 1e-6);
        // rotate then translate: (0,0,0) → (0,0,0) → (1,0,0).
        assert_vec_close(r.then(&t).apply_point(Vec3::ZERO), Vec3::X, 1e-6);
        // (2,0,0): scale 1 2 3 then translate 0 0 1 → (2,0,1); the reverse: (2,0,3).
        let s = Transform::scale(v(1.0, 2.0, 3.0));
        let up = Transform::translate(Vec3::Z);
        assert_vec_close(
            s.then(&up).apply_point(v(2.0, 0.0, 0.0)),
            v(2.0, 0.0, 1.0),
            1e-6,
        );
        assert_vec_close(
            up.then(&s).apply_point(v(2.0, 0.0, 0.0)),
            v(2.0, 0.0, 3.0),
            1e-6,
        );
    }

    #[test]
    fn axis_images_are_columns() {
        let m = Transform::from_axis_images(
            v(0.0, 1.0, 0.0),
            v(-1.0, 0.0, 0.0),
            v(0.0, 0.0, 2.0),
            v(5.0, 0.0, 0.0),
        );
        assert_vec_close(m.apply_point(Vec3::X), v(5.0, 1.0, 0.0), 1e-6);
        assert_vec_close(m.apply_point(Vec3::Z), v(5.0, 0.0, 2.0), 1e-6);
    }

    #[test]
    fn inverse_undoes_and_singular_is_rejected() {
        let m = Transform::scale(v(2.0, 0.5, 3.0))
            .then(&Transform::rotate(v(1.0, 2.0, -1.0), 33.0).unwrap())
            .then(&Transform::translate(v(1.0, -2.0, 4.0)));
        let inv = m.inverse().unwrap();
        for p in [v(0.0, 0.0, 0.0), v(1.0, 2.0, 3.0), v(-4.0, 0.5, 2.0)] {
            assert_vec_close(inv.apply_point(m.apply_point(p)), p, 1e-5);
        }
        assert!(Transform::scale(v(1.0, 0.0, 1.0)).inverse().is_none());
        assert!(Transform::scale(v(1.0, f32::NAN, 1.0)).inverse().is_none());
    }

    #[test]
    fn inverse_transpose_keeps_normals_perpendicular() {
        let m = Transform::scale(v(4.0, 1.0, 1.0)).then(&Transform::rotate(Vec3::Z, 30.0).unwrap());
        let inv = m.inverse().unwrap();
        // The plane x + y = 0 with normal (1, 1, 0); a tangent (1, -1, 0).
        let (n, tangent) = (v(1.0, 1.0, 0.0), v(1.0, -1.0, 0.0));
        let n_world = inv.apply_transpose(n);
        let t_world = m.apply_vector(tangent);
        assert!(n_world.dot(t_world).abs() < 1e-5);
        // The naive image of the normal is not perpendicular.
        assert!(m.apply_vector(n).dot(t_world).abs() > 1.0);
    }

    #[test]
    fn classifications() {
        assert!(Transform::IDENTITY.is_identity());
        assert!(Transform::translate(Vec3::X).is_translation());
        assert_eq!(
            Transform::scale(Vec3::splat(2.0)).uniform_scale(),
            Some(2.0)
        );
        assert_eq!(Transform::scale(v(2.0, 2.0, 1.0)).uniform_scale(), None);
        assert_eq!(Transform::scale(Vec3::splat(-2.0)).uniform_scale(), None);
        assert!((Transform::scale(v(2.0, 3.0, 4.0)).determinant() - 24.0).abs() < 1e-5);
    }
}
