//! The error type of the pose maths.

/// What can go wrong when building a pose from user-supplied numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LieError {
    /// An entry was NaN or infinite.
    #[error("non-finite value {value} at {location}")]
    NonFinite {
        /// Where the value sits (e.g. `"row 1, column 3"` or `"entry 7"`).
        location: String,
        /// The offending value.
        value: f64,
    },
    /// A matrix claimed to be a rotation is not orthonormal with determinant +1.
    #[error(
        "not a rotation: orthonormality error {orthonormality_error:e}, determinant {determinant} (tolerance {tolerance:e})"
    )]
    NotARotation {
        /// `‖RᵀR − I‖` (Frobenius norm).
        orthonormality_error: f64,
        /// `det R`.
        determinant: f64,
        /// The tolerance that was exceeded.
        tolerance: f64,
    },
    /// The last row of a homogeneous matrix was not `[0 0 0 1]`.
    #[error("homogeneous matrix last row must be [0, 0, 0, 1], got {row:?}")]
    BadLastRow {
        /// The row as given.
        row: [f64; 4],
    },
    /// The real part of a raw dual quaternion was (near) zero, so it cannot be normalised.
    #[error(
        "dual quaternion real part has norm {real_norm:e}: cannot normalise (need a norm above 1e-12)"
    )]
    DegenerateDualQuaternion {
        /// The norm of the real part as given.
        real_norm: f64,
    },
    /// A slice had the wrong number of entries.
    #[error("wrong length: expected {expected} entries, got {got}")]
    WrongLength {
        /// Entries expected.
        expected: usize,
        /// Entries given.
        got: usize,
    },
}
