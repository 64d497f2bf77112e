//! The error type of the DH crate: every message names the offending value and where it sits.

use kinedec_robot::RobotError;

/// What can go wrong when building, loading or evaluating a DH robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DhError {
    /// A joint vector had the wrong number of entries.
    #[error("joint vector has {got} entries, the robot has {expected} joints")]
    WrongJointCount {
        /// Entries given.
        got: usize,
        /// Joints of the robot.
        expected: usize,
    },
    /// A joint value was NaN or infinite.
    #[error("joint {joint} is not finite ({value})")]
    NonFiniteJoint {
        /// Joint index, from 0.
        joint: usize,
        /// The value given.
        value: f64,
    },
    /// A flat batch of joint values does not match the output buffer.
    #[error(
        "batch holds {len} joint values, but {configs} configurations of {dof} joints need {}",
        configs * dof
    )]
    BatchShape {
        /// Joint values given.
        len: usize,
        /// Joints of the robot.
        dof: usize,
        /// Configurations expected (the output length).
        configs: usize,
    },
    /// A robot description is invalid; `field` says where (e.g. `joints[2].limits`).
    #[error("{field}: {reason}")]
    InvalidRobot {
        /// Path of the offending field, JSON style: `joints[2].limits`, `base[1][3]`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A robot description is not syntactically valid JSON.
    #[error("invalid JSON at line {line}, column {column}: {message}")]
    Json {
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A robot file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// Uniform sampling was asked for a joint without limits.
    #[error("joint {joint} has no limits, so it has no uniform distribution; give it limits")]
    Unbounded {
        /// Joint index, from 0.
        joint: usize,
    },
    /// A named preset does not exist.
    #[error("unknown preset `{name}` (known: {known})")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The names that exist, comma separated.
        known: String,
    },
    /// A numeric parameter of an operation (noise level, perturbation size, ...) is invalid.
    #[error("{name} = {value} is invalid: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is expected instead.
        reason: &'static str,
    },
}

impl DhError {
    /// An [`DhError::InvalidRobot`] for `field`.
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        DhError::InvalidRobot {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

impl From<DhError> for RobotError {
    fn from(e: DhError) -> Self {
        match e {
            DhError::WrongJointCount { got, expected } => {
                RobotError::WrongJointCount { got, expected }
            }
            DhError::NonFiniteJoint { joint, value } => RobotError::NonFinite { joint, value },
            other => RobotError::Refused {
                reason: other.to_string(),
            },
        }
    }
}
