//! Unit dual quaternions: an alternative pose representation (8 numbers) with conversions to
//! and from [`Se3`], composition, inverse and normalisation.
//!
//! The paper notes that the decomposition holds for any representation of the group in which
//! composition is the group product; unit dual quaternions are the usual one besides
//! matrices. This is a thin wrapper around nalgebra's [`UnitDualQuaternion`] that fixes the
//! conversions and the coefficient layout used in kinedec.

use std::ops::Mul;

use nalgebra::{Quaternion, Rotation3, Translation3, UnitDualQuaternion, UnitQuaternion, Vector3};

use crate::{LieError, Se3};

/// Below this norm the real part of a raw dual quaternion is degenerate.
const TINY_REAL_NORM: f64 = 1e-12;

/// A unit dual quaternion `q_r + ε q_d` representing a rigid motion.
///
/// `q_r` is the unit quaternion of the rotation and `q_d = ½ t q_r` (`t` the translation as a
/// pure quaternion). `q` and `−q` represent the same motion, so compare poses through
/// [`DualQuaternion::to_se3`], not coefficients. Composition is the dual-quaternion product and
/// agrees with [`Se3`] composition: `dq(a) · dq(b) = dq(a · b)`.
///
/// The 8-coefficient layout of [`DualQuaternion::to_array`] is
/// `[rw rx ry rz dw dx dy dz]`: real part `(w, x, y, z)`, then dual part `(w, x, y, z)`.
///
/// ```
/// use kinedec_lie::{DualQuaternion, Se3, Vector3};
/// let a = Se3::from_rotation_z(0.7) * Se3::from_translation(Vector3::new(1.0, 2.0, 3.0));
/// let b = Se3::from_rotation_x(-1.2) * Se3::from_translation(Vector3::new(0.0, -1.0, 0.5));
/// let ab = DualQuaternion::from_se3(&a) * DualQuaternion::from_se3(&b);
/// assert!((ab.to_se3().to_homogeneous() - (a * b).to_homogeneous()).norm() < 1e-14);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualQuaternion(UnitDualQuaternion<f64>);

impl Default for DualQuaternion {
    fn default() -> Self {
        Self::identity()
    }
}

/// Scales a raw `(real, dual)` pair onto the unit dual quaternions: `|q_r| = 1` and
/// `q_r · q_d = 0` (the dual part loses its component along the real part).
fn normalise_parts(
    real: Quaternion<f64>,
    dual: Quaternion<f64>,
) -> Result<(Quaternion<f64>, Quaternion<f64>), LieError> {
    let n = real.norm();
    if !(n > TINY_REAL_NORM && n.is_finite()) {
        return Err(LieError::DegenerateDualQuaternion { real_norm: n });
    }
    let r = real / n;
    let d = dual / n;
    let d = d - r * r.dot(&d);
    Ok((r, d))
}

impl DualQuaternion {
    /// The identity motion, `1 + ε 0`.
    pub fn identity() -> Self {
        Self(UnitDualQuaternion::identity())
    }

    /// The dual quaternion of a pose.
    pub fn from_se3(pose: &Se3) -> Self {
        let rotation = Rotation3::from_matrix_unchecked(*pose.rotation());
        let q = UnitQuaternion::from_rotation_matrix(&rotation);
        // Renormalise: a rotation matrix with rounding error gives a quaternion off unit norm.
        let q = UnitQuaternion::new_normalize(q.into_inner());
        Self(UnitDualQuaternion::from_parts(
            Translation3::from(*pose.translation()),
            q,
        ))
    }

    /// The pose this dual quaternion represents.
    pub fn to_se3(&self) -> Se3 {
        let rotation = self.0.rotation().to_rotation_matrix().into_inner();
        Se3::from_parts_unchecked(rotation, self.0.translation().vector)
    }

    /// A unit dual quaternion from 8 raw coefficients `[rw rx ry rz dw dx dy dz]` (e.g. a
    /// learner's output), normalised: divided by `|q_r|`, then the dual part made orthogonal
    /// to the real part.
    ///
    /// Non-finite coefficients and a real part of norm ≤ 1e-12 are errors.
    ///
    /// ```
    /// use kinedec_lie::{DualQuaternion, Se3, Vector3};
    /// let g = Se3::from_rotation_x(0.3) * Se3::from_translation(Vector3::new(0.1, 0.2, 0.3));
    /// let raw = DualQuaternion::from_se3(&g).to_array().map(|c| 2.0 * c);
    /// let back = DualQuaternion::from_raw(&raw).unwrap().to_se3();
    /// assert!((back.to_homogeneous() - g.to_homogeneous()).norm() < 1e-14);
    /// assert!(DualQuaternion::from_raw(&[0.0; 8]).is_err());
    /// ```
    pub fn from_raw(coefficients: &[f64; 8]) -> Result<Self, LieError> {
        for (i, &value) in coefficients.iter().enumerate() {
            if !value.is_finite() {
                return Err(LieError::NonFinite {
                    location: format!("dual quaternion coefficient {i}"),
                    value,
                });
            }
        }
        let c = coefficients;
        let (r, d) = normalise_parts(
            Quaternion::new(c[0], c[1], c[2], c[3]),
            Quaternion::new(c[4], c[5], c[6], c[7]),
        )?;
        Ok(Self(UnitDualQuaternion::new_unchecked(
            nalgebra::DualQuaternion::from_real_and_dual(r, d),
        )))
    }

    /// The 8 coefficients `[rw rx ry rz dw dx dy dz]`.
    pub fn to_array(&self) -> [f64; 8] {
        let r = &self.0.as_ref().real;
        let d = &self.0.as_ref().dual;
        [r.w, r.i, r.j, r.k, d.w, d.i, d.j, d.k]
    }

    /// Re-imposes the unit constraints (`|q_r| = 1`, `q_r · q_d = 0`) that long chains of
    /// products erode by rounding.
    pub fn normalize(&self) -> Self {
        let dq = self.0.as_ref();
        match normalise_parts(dq.real, dq.dual) {
            Ok((r, d)) => Self(UnitDualQuaternion::new_unchecked(
                nalgebra::DualQuaternion::from_real_and_dual(r, d),
            )),
            // Unreachable for a value built by this type (|q_r| stays ≈ 1).
            Err(_) => Self::identity(),
        }
    }

    /// `self * other`, the motion `self` after `other` (as [`Se3::compose`]).
    pub fn compose(&self, other: &DualQuaternion) -> Self {
        Self(self.0 * other.0)
    }

    /// The quaternion conjugate of both parts, `q_r* + ε q_d*`; for a unit dual quaternion
    /// this is the inverse motion.
    pub fn conjugate(&self) -> Self {
        Self(self.0.conjugate())
    }

    /// The inverse motion (equal to [`DualQuaternion::conjugate`] for unit dual quaternions).
    pub fn inverse(&self) -> Self {
        Self(self.0.inverse())
    }

    /// Maps a point: `R p + t`.
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.0.transform_point(&(*p).into()).coords
    }

    /// The wrapped nalgebra value.
    pub fn as_nalgebra(&self) -> &UnitDualQuaternion<f64> {
        &self.0
    }
}

impl From<UnitDualQuaternion<f64>> for DualQuaternion {
    fn from(q: UnitDualQuaternion<f64>) -> Self {
        Self(q)
    }
}

impl From<&Se3> for DualQuaternion {
    fn from(pose: &Se3) -> Self {
        Self::from_se3(pose)
    }
}

impl From<Se3> for DualQuaternion {
    fn from(pose: Se3) -> Self {
        Self::from_se3(&pose)
    }
}

impl From<DualQuaternion> for Se3 {
    fn from(q: DualQuaternion) -> Self {
        q.to_se3()
    }
}

impl Mul<&DualQuaternion> for &DualQuaternion {
    type Output = DualQuaternion;
    fn mul(self, rhs: &DualQuaternion) -> DualQuaternion {
        self.compose(rhs)
    }
}

impl Mul<DualQuaternion> for DualQuaternion {
    type Output = DualQuaternion;
    fn mul(self, rhs: DualQuaternion) -> DualQuaternion {
        self.compose(&rhs)
    }
}

impl Mul<&DualQuaternion> for DualQuaternion {
    type Output = DualQuaternion;
    fn mul(self, rhs: &DualQuaternion) -> DualQuaternion {
        self.compose(rhs)
    }
}

impl Mul<DualQuaternion> for &DualQuaternion {
    type Output = DualQuaternion;
    fn mul(self, rhs: DualQuaternion) -> DualQuaternion {
        self.compose(&rhs)
    }
}
