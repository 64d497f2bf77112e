//! The [`Se3`] pose type: composition, inverse, action, homogeneous and 12-vector forms.

use std::ops::Mul;

use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::{Deserialize, Serialize};

use crate::vec12::{raw_rotation, raw_translation, vec12_from_parts};
use crate::{LieError, Projection};

/// The 12 free entries of a homogeneous matrix, as learners predict them:
/// rotation row-major, then translation — `[r00 r01 r02 r10 r11 r12 r20 r21 r22 tx ty tz]`.
pub type Vec12 = [f64; 12];

/// Default tolerance on `‖RᵀR − I‖` when a rotation is given by the user.
const ROTATION_TOLERANCE: f64 = 1e-6;

/// A rigid motion `a_T_b`: rotation `R ∈ SO(3)` and translation `t ∈ R³`, acting as
/// `p_a = R · p_b + t`.
///
/// Constructors that take user numbers check them ([`Se3::from_parts`],
/// [`Se3::from_homogeneous`], [`Se3::from_rows`]); the `*_unchecked` ones are for callers that
/// already hold a rotation.
///
/// ```
/// use kinedec_lie::{Se3, Matrix3, Vector3};
/// let a_t_b = Se3::from_translation(Vector3::new(1.0, 0.0, 0.0));
/// let b_t_c = Se3::from_rotation_z(std::f64::consts::FRAC_PI_2);
/// let a_t_c = &a_t_b * &b_t_c;
/// let p = a_t_c.transform_point(&Vector3::new(1.0, 0.0, 0.0));
/// assert!((p - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
/// assert!((&a_t_c * &a_t_c.inverse()).translation().norm() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Se3 {
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

fn check_finite<'a>(
    values: impl IntoIterator<Item = &'a f64>,
    describe: impl Fn(usize) -> String,
) -> Result<(), LieError> {
    for (i, &value) in values.into_iter().enumerate() {
        if !value.is_finite() {
            return Err(LieError::NonFinite {
                location: describe(i),
                value,
            });
        }
    }
    Ok(())
}

fn check_rotation(r: &Matrix3<f64>) -> Result<(), LieError> {
    let orthonormality_error = (r.transpose() * r - Matrix3::identity()).norm();
    let determinant = r.determinant();
    if orthonormality_error > ROTATION_TOLERANCE || determinant <= 0.0 {
        return Err(LieError::NotARotation {
            orthonormality_error,
            determinant,
            tolerance: ROTATION_TOLERANCE,
        });
    }
    Ok(())
}

impl Se3 {
    /// The identity motion.
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A pose from a rotation and a translation, checking that `rotation` is a rotation
    /// (orthonormal to 1e-6, determinant positive) and that everything is finite.
    pub fn from_parts(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Result<Self, LieError> {
        check_finite(rotation.transpose().iter(), |i| {
            format!("rotation row {}, column {}", i / 3, i % 3)
        })?;
        check_finite(translation.iter(), |i| format!("translation entry {i}"))?;
        check_rotation(&rotation)?;
        Ok(Self {
            rotation,
            translation,
        })
    }

    /// A pose from parts the caller guarantees to be a finite rotation and translation.
    pub fn from_parts_unchecked(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A pure translation.
    pub fn from_translation(translation: Vector3<f64>) -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation,
        }
    }

    /// A pure rotation about the z axis by `angle` radians.
    pub fn from_rotation_z(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self::from_parts_unchecked(
            Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
            Vector3::zeros(),
        )
    }

    /// A pure rotation about the x axis by `angle` radians.
    pub fn from_rotation_x(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self::from_parts_unchecked(
            Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            Vector3::zeros(),
        )
    }

    /// A pure rotation about the y axis by `angle` radians.
    pub fn from_rotation_y(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self::from_parts_unchecked(
            Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            Vector3::zeros(),
        )
    }

    /// Whether every entry is finite. Poses from the checked constructors always are; the
    /// unchecked ones and [`Se3::exp`] of a non-finite twist may not be.
    pub fn is_finite(&self) -> bool {
        self.rotation
            .iter()
            .chain(self.translation.iter())
            .all(|v| v.is_finite())
    }

    /// The rotation part `R`.
    pub fn rotation(&self) -> &Matrix3<f64> {
        &self.rotation
    }

    /// The translation part `t`.
    pub fn translation(&self) -> &Vector3<f64> {
        &self.translation
    }

    /// The inverse motion `b_T_a = (Rᵀ, −Rᵀ t)`.
    pub fn inverse(&self) -> Self {
        let rt = self.rotation.transpose();
        Self {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// `self * other`.
    pub fn compose(&self, other: &Se3) -> Self {
        Self {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// Maps a point: `R p + t`.
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Maps a free vector (direction): `R v`.
    pub fn transform_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * v
    }

    /// The 4×4 homogeneous matrix.
    pub fn to_homogeneous(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// A pose from a 4×4 homogeneous matrix, checked (finite, rotation block a rotation,
    /// last row `[0 0 0 1]`).
    pub fn from_homogeneous(m: &Matrix4<f64>) -> Result<Self, LieError> {
        check_finite(m.transpose().iter(), |i| {
            format!("row {}, column {}", i / 4, i % 4)
        })?;
        let row = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
        if row != [0.0, 0.0, 0.0, 1.0] {
            let off = row
                .iter()
                .zip([0.0, 0.0, 0.0, 1.0])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if off > ROTATION_TOLERANCE {
                return Err(LieError::BadLastRow { row });
            }
        }
        Self::from_parts(
            m.fixed_view::<3, 3>(0, 0).into_owned(),
            m.fixed_view::<3, 1>(0, 3).into_owned(),
        )
    }

    /// The homogeneous matrix as row-major nested arrays (the JSON pose format).
    pub fn to_rows(&self) -> [[f64; 4]; 4] {
        let m = self.to_homogeneous();
        std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
    }

    /// A pose from row-major nested arrays (the JSON pose format), checked as
    /// [`Se3::from_homogeneous`].
    pub fn from_rows(rows: &[[f64; 4]; 4]) -> Result<Self, LieError> {
        Self::from_homogeneous(&Matrix4::from_fn(|i, j| rows[i][j]))
    }

    /// The 12-vector form (rotation row-major, then translation).
    pub fn to_vec12(&self) -> Vec12 {
        vec12_from_parts(&self.rotation, &self.translation)
    }

    /// Projects a raw (learner-predicted) 12-vector onto SE(3) with `projection`.
    ///
    /// The translation is taken as is; the 3×3 block is projected onto SO(3). Non-finite
    /// entries are an error (a projection of NaN would hide a broken learner).
    pub fn from_vec12(v: &Vec12, projection: Projection) -> Result<Self, LieError> {
        if !v.iter().all(|x| x.is_finite()) {
            check_finite(v.iter(), |i| format!("entry {i}"))?;
        }
        let raw = raw_rotation(v);
        Ok(Self {
            rotation: projection.apply(&raw),
            translation: raw_translation(v),
        })
    }

    /// A pose from a 12-vector that already holds a rotation, checked like
    /// [`Se3::from_parts`].
    pub fn try_from_vec12(v: &Vec12) -> Result<Self, LieError> {
        Self::from_parts(raw_rotation(v), raw_translation(v))
    }

    /// Distance between the translations, `‖t_a − t_b‖` (metres).
    pub fn translation_distance(&self, other: &Se3) -> f64 {
        (self.translation - other.translation).norm()
    }

    /// Geodesic angle between the rotations, `acos((tr(R_aᵀ R_b) − 1)/2)` in radians,
    /// computed stably near 0 and π.
    pub fn rotation_angle(&self, other: &Se3) -> f64 {
        let d = self.rotation.transpose() * other.rotation;
        // atan2(|sin|, cos) is accurate for all angles, unlike acos near 0.
        let axis = Vector3::new(
            d[(2, 1)] - d[(1, 2)],
            d[(0, 2)] - d[(2, 0)],
            d[(1, 0)] - d[(0, 1)],
        );
        let sin2 = axis.norm(); // = 2 sin θ
        let cos2 = d.trace() - 1.0; // = 2 cos θ
        sin2.atan2(cos2)
    }
}

impl Mul<&Se3> for &Se3 {
    type Output = Se3;
    fn mul(self, rhs: &Se3) -> Se3 {
        self.compose(rhs)
    }
}

impl Mul<Se3> for Se3 {
    type Output = Se3;
    fn mul(self, rhs: Se3) -> Se3 {
        self.compose(&rhs)
    }
}

impl Mul<&Se3> for Se3 {
    type Output = Se3;
    fn mul(self, rhs: &Se3) -> Se3 {
        self.compose(rhs)
    }
}

impl Mul<Se3> for &Se3 {
    type Output = Se3;
    fn mul(self, rhs: Se3) -> Se3 {
        self.compose(&rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose_raw;

    #[test]
    fn vec12_layout_is_rotation_row_major_then_translation() {
        let m = Matrix4::new(
            0.0, -1.0, 0.0, 7.0, //
            1.0, 0.0, 0.0, 8.0, //
            0.0, 0.0, 1.0, 9.0, //
            0.0, 0.0, 0.0, 1.0,
        );
        let p = Se3::from_homogeneous(&m).unwrap();
        assert_eq!(
            p.to_vec12(),
            [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 7.0, 8.0, 9.0]
        );
        assert_eq!(Se3::try_from_vec12(&p.to_vec12()).unwrap(), p);
    }

    #[test]
    fn bad_homogeneous_input_is_an_error_naming_the_entry() {
        let mut m = Matrix4::identity();
        m[(1, 3)] = f64::NAN;
        let e = Se3::from_homogeneous(&m).unwrap_err();
        assert!(e.to_string().contains("row 1, column 3"), "{e}");
        let mut m = Matrix4::identity();
        m[(0, 0)] = 2.0;
        assert!(matches!(
            Se3::from_homogeneous(&m),
            Err(LieError::NotARotation { .. })
        ));
        let mut m = Matrix4::identity();
        m[(3, 0)] = 1.0;
        assert!(matches!(
            Se3::from_homogeneous(&m),
            Err(LieError::BadLastRow { .. })
        ));
    }

    #[test]
    fn compose_raw_matches_se3_on_rotations() {
        let a = Se3::from_rotation_z(0.3) * Se3::from_translation(Vector3::new(1.0, 2.0, 3.0));
        let b = Se3::from_rotation_x(-1.1) * Se3::from_translation(Vector3::new(-0.5, 0.0, 2.0));
        let raw = compose_raw(&a.to_vec12(), &b.to_vec12());
        let exact = (a * b).to_vec12();
        for (x, y) in raw.iter().zip(exact) {
            assert!((x - y).abs() < 1e-14);
        }
    }

    #[test]
    fn rotation_angle_is_accurate_small_and_near_pi() {
        let id = Se3::identity();
        for angle in [1e-9, 0.3, std::f64::consts::PI - 1e-6] {
            let r = Se3::from_rotation_x(angle);
            assert!((id.rotation_angle(&r) - angle).abs() < 1e-12 * angle.max(1.0));
        }
    }
}
