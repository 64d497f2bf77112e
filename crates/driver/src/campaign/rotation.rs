//! Rotation conventions to rotation matrices: quaternions (either order), rotation vectors,
//! Euler angles (any sequence, intrinsic or extrinsic) and matrices, each checked the way a
//! driver's poses are.

use kinedec_lie::{Matrix3, Vector3};
use nalgebra::{Quaternion, UnitQuaternion};
use serde::Serialize;

use super::mapping::{EulerFrame, QuaternionOrder};

/// Largest `|‖q‖ − 1|` of a quaternion that is normalised rather than rejected.
pub const QUATERNION_TOLERANCE: f64 = 1e-6;

/// A rotation convention resolved against a table: what the numbers of a row mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Convention {
    /// Positions only.
    None,
    /// A unit quaternion.
    Quaternion {
        /// Its column order.
        order: QuaternionOrder,
    },
    /// A rotation vector (radians after unit conversion).
    RotationVector,
    /// Euler angles (radians after unit conversion).
    Euler {
        /// The axes, 0 = X, 1 = Y, 2 = Z.
        #[serde(serialize_with = "axes_name")]
        axes: [usize; 3],
        /// Intrinsic or extrinsic.
        frame: EulerFrame,
    },
    /// A rotation matrix, row by row.
    Matrix,
}

fn axes_name<S: serde::Serializer>(axes: &[usize; 3], s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&axes.iter().map(|&a| ['X', 'Y', 'Z'][a]).collect::<String>())
}

impl Convention {
    /// How many columns it reads.
    pub fn columns(self) -> usize {
        match self {
            Convention::None => 0,
            Convention::Quaternion { .. } => 4,
            Convention::RotationVector | Convention::Euler { .. } => 3,
            Convention::Matrix => 9,
        }
    }

    /// Whether its numbers are angles (converted by the angle unit).
    pub fn is_angles(self) -> bool {
        matches!(self, Convention::RotationVector | Convention::Euler { .. })
    }

    /// The rotation matrix of `v` (angles already in radians). Matrices are returned as read:
    /// [`crate::protocol::pose_from_parts`] checks them.
    pub fn matrix(self, v: &[f64]) -> Result<Matrix3<f64>, String> {
        match (self, v) {
            (Convention::Quaternion { order }, &[a, b, c, d]) => {
                let (w, x, y, z) = match order {
                    QuaternionOrder::Wxyz => (a, b, c, d),
                    QuaternionOrder::Xyzw => (d, a, b, c),
                };
                let q = Quaternion::new(w, x, y, z);
                let norm = q.norm();
                if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
                    return Err(format!(
                        "quaternion (qw, qx, qy, qz) = ({w}, {x}, {y}, {z}) has norm {norm}, must be 1 (within {QUATERNION_TOLERANCE:e})"
                    ));
                }
                Ok(UnitQuaternion::from_quaternion(q)
                    .to_rotation_matrix()
                    .into_inner())
            }
            (Convention::RotationVector, &[x, y, z]) => {
                Ok(kinedec_lie::so3::exp(&Vector3::new(x, y, z)))
            }
            (Convention::Euler { axes, frame }, &[a, b, c]) => Ok(euler(axes, frame, [a, b, c])),
            (Convention::Matrix, m) if m.len() == 9 => Ok(Matrix3::from_fn(|i, j| m[3 * i + j])),
            (c, v) => Err(format!(
                "{} rotation values for a convention of {}",
                v.len(),
                c.columns()
            )),
        }
    }
}

/// The rotation about axis `axis` (0 = X, 1 = Y, 2 = Z) by `angle`.
pub fn axis_rotation(axis: usize, angle: f64) -> Matrix3<f64> {
    let mut w = Vector3::zeros();
    w[axis.min(2)] = angle;
    kinedec_lie::so3::exp(&w)
}

/// Euler angles `angles` about `axes`: intrinsic `R_A(a)·R_B(b)·R_C(c)`, extrinsic
/// `R_C(c)·R_B(b)·R_A(a)`.
pub fn euler(axes: [usize; 3], frame: EulerFrame, angles: [f64; 3]) -> Matrix3<f64> {
    let r: [Matrix3<f64>; 3] = std::array::from_fn(|k| axis_rotation(axes[k], angles[k]));
    match frame {
        EulerFrame::Intrinsic => r[0] * r[1] * r[2],
        EulerFrame::Extrinsic => r[2] * r[1] * r[0],
    }
}
