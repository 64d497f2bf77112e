//! The error type of the decomposition core.

use kinedec_lie::LieError;
use kinedec_robot::RobotError;

/// Everything that can go wrong while learning, composing, adapting or inverting a
/// decomposed model.
///
/// Errors raised inside one block or for one sample are wrapped in [`CoreError::InBlock`] /
/// [`CoreError::AtSample`] so the message says where it happened.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// The robot refused a movement or an observation.
    #[error("robot: {0}")]
    Robot(RobotError),
    /// A pose could not be built (non-finite learner output, ...).
    #[error("pose: {0}")]
    Pose(LieError),
    /// A learner failed (fit, prediction, update); the message comes from the learner crate.
    #[error("learner: {0}")]
    Learner(Box<dyn std::error::Error + Send + Sync>),
    /// An error inside the sub-model of one block.
    #[error("block {}: {error}", .block + 1)]
    InBlock {
        /// Block index, from 0 (shown to people from 1, as the command line numbers blocks).
        block: usize,
        /// What went wrong.
        error: Box<CoreError>,
    },
    /// An error while handling one sample (training, online or test).
    #[error("sample {sample}: {error}")]
    AtSample {
        /// Sample index, from 0.
        sample: usize,
        /// What went wrong.
        error: Box<CoreError>,
    },
    /// A vector had the wrong number of entries.
    #[error("{what} has {got} entries, expected {expected}")]
    WrongLength {
        /// What the vector is ("joint vector", "reference", ...).
        what: String,
        /// Entries given.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A value was NaN or infinite.
    #[error("{what} is not finite ({value})")]
    NonFinite {
        /// What the value is ("joint 3 of the reference", ...).
        what: String,
        /// The value.
        value: f64,
    },
    /// A joint value lies outside the range used for learning.
    #[error("{what}: joint {} = {value} is outside its range [{min}, {max}]", .joint + 1)]
    OutOfRange {
        /// Which vector ("reference", "prefix", "training input 4 of block 1", ...).
        what: String,
        /// Joint index, from 0 (over the whole robot unless stated otherwise); shown from 1.
        joint: usize,
        /// The value.
        value: f64,
        /// Lower end of the range.
        min: f64,
        /// Upper end of the range.
        max: f64,
    },
    /// A joint has infinite limits, so no training range is known.
    #[error(
        "joint {} has limits [{min}, {max}]; learning needs finite ranges, give them explicitly (e.g. --ranges)",
        .joint + 1
    )]
    UnboundedJoint {
        /// Joint index, from 0 (shown from 1).
        joint: usize,
        /// Lower limit.
        min: f64,
        /// Upper limit.
        max: f64,
    },
    /// A block split is invalid.
    #[error("invalid blocks: {0}")]
    InvalidBlocks(String),
    /// Learning rates that are out of range or overshoot.
    #[error("invalid rates: {0}")]
    InvalidRates(String),
    /// Any other invalid option or parameter.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// The learner of a block cannot be updated online.
    #[error("this learner does not support online updates")]
    UpdateUnsupported,
    /// A model file is inconsistent or has an unknown version.
    #[error("invalid model: {0}")]
    InvalidModel(String),
    /// A request needs more memory than it is allowed ([`crate::MemoryBudget`]); nothing was
    /// allocated.
    #[error(
        "{what} needs {}, more than the memory limit of {}; ask for less or raise the limit (--max-memory)",
        crate::memory::describe_bytes(*needed),
        crate::memory::describe_bytes(u128::from(*limit))
    )]
    TooLarge {
        /// What was requested ("learning 2 blocks (the largest, block 0: PSOM of 100^4 = 1.0e8 nodes)", "1.0e11 random joint vectors", ...).
        what: String,
        /// Bytes it needs (`u128::MAX`: more than can be counted).
        needed: u128,
        /// The limit in bytes.
        limit: u64,
    },
    /// Free observations too few for the model's identifiable parameters
    /// ([`crate::fit_free`]).
    #[error(
        "{samples} samples give {equations} equations for {identifiable} identifiable \
         parameters ({parameters} weights minus {gauge} of the product's gauge freedom); give \
         at least {needed} samples or a smaller basis"
    )]
    TooFewSamples {
        /// Samples given.
        samples: usize,
        /// Scalar equations they give (rows per sample × samples).
        equations: usize,
        /// Weights of the model's blocks.
        parameters: usize,
        /// Directions of the weights that do not change the product.
        gauge: usize,
        /// `parameters − gauge`.
        identifiable: usize,
        /// The fewest samples that give as many equations.
        needed: usize,
    },
    /// A joint that never moves in the data while its block's basis depends on it.
    #[error(
        "joint {} never moves in the data (always {value}): what moving it does cannot be \
         learned; hold it constant (a basis without it)",
        .joint + 1
    )]
    StaticJoint {
        /// Joint index, from 0 (shown from 1).
        joint: usize,
        /// Its value in every sample.
        value: f64,
    },
    /// No start of a fit from the data alone reached a residual consistent with the data.
    #[error(
        "no start reached a residual consistent with the data: the best of {starts} starts \
         left {best_rms_mm:.3} mm RMS{detail}"
    )]
    NoStart {
        /// Starts tried.
        starts: usize,
        /// The lowest RMS residual reached (mm).
        best_rms_mm: f64,
        /// Why it was not accepted.
        detail: String,
    },
    /// A model file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

impl CoreError {
    /// Wraps a learner crate's error.
    pub fn learner(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        CoreError::Learner(Box::new(e))
    }

    /// Adds the block index as context.
    pub fn in_block(self, block: usize) -> Self {
        CoreError::InBlock {
            block,
            error: Box::new(self),
        }
    }

    /// Adds the sample index as context.
    pub fn at_sample(self, sample: usize) -> Self {
        CoreError::AtSample {
            sample,
            error: Box::new(self),
        }
    }
}

// Messages carry the inner error's text, so no `source()` chain (it would repeat it).
impl From<RobotError> for CoreError {
    fn from(e: RobotError) -> Self {
        CoreError::Robot(e)
    }
}

impl From<LieError> for CoreError {
    fn from(e: LieError) -> Self {
        CoreError::Pose(e)
    }
}

/// Result alias of this crate.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;
