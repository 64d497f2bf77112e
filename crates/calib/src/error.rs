//! The error type of the calibration crate.

use kinedec_chain::ChainError;
use kinedec_core::CoreError;

/// What can go wrong while calibrating or evaluating a calibrated chain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibError {
    /// Joint vectors and poses do not pair up, or a joint vector does not fit the chain.
    #[error("{what} has {got} entries, expected {expected}")]
    WrongLength {
        /// What the vector is (`poses`, `joint vector 3`).
        what: String,
        /// Entries given.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A joint value or pose entry is NaN or infinite.
    #[error("{what} is not finite ({value})")]
    NonFinite {
        /// Where the value sits (`joint 2 of observation 7`).
        what: String,
        /// The value.
        value: f64,
    },
    /// No observation to calibrate from.
    #[error("calibration needs at least one observed pose")]
    NoObservations,
    /// An option is out of its range.
    #[error("{name} = {value} is invalid: {reason}")]
    InvalidOption {
        /// The option's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is expected.
        reason: &'static str,
    },
    /// Calibration identifies the whole chain, so it is one block of all joints.
    #[error(
        "calibration identifies the whole chain of {chain} joints, not a block of {block}: \
         learn it as a single block"
    )]
    NotWholeChain {
        /// Joints of the block given.
        block: usize,
        /// Joints of the nominal chain.
        chain: usize,
    },
    /// The least-squares problem produced a non-finite residual (a diverged step).
    #[error("iteration {iteration}: the residual is not finite ({value})")]
    Diverged {
        /// Iteration, from 1.
        iteration: usize,
        /// The offending value.
        value: f64,
    },
    /// The gravity-compliance term does not fit the chain.
    #[error("gravity term: {0}")]
    BadGravityTerm(String),
    /// The data cannot determine what is asked (points on a line, too few pairs).
    #[error("{0}")]
    Degenerate(String),
    /// The chain refused an edit or an evaluation.
    #[error("chain: {0}")]
    Chain(#[from] ChainError),
}

impl From<CalibError> for CoreError {
    fn from(e: CalibError) -> Self {
        CoreError::learner(e)
    }
}
