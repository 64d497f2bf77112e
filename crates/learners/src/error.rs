//! The error type of the learner adapters.

use kinedec_core::CoreError;
use kinedec_gmm::GmmError;
use kinedec_psom::PsomError;

/// What can go wrong in an adapter; converted into [`CoreError::Learner`] at the seam.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LearnerError {
    /// The PSOM crate failed.
    #[error("PSOM: {0}")]
    Psom(#[from] PsomError),
    /// The GMM crate failed.
    #[error("GMM: {0}")]
    Gmm(#[from] GmmError),
    /// The learner's hyper-parameters do not fit the block.
    #[error("{0}")]
    InvalidSpec(String),
    /// The training data do not match what the learner asked for.
    #[error("{0}")]
    BadData(String),
    /// A learner name no registration has.
    #[error("unknown {name:?} (use {hint})")]
    UnknownLearner {
        /// The name given.
        name: String,
        /// The names that are registered.
        hint: String,
    },
    /// `gmm:K` with a `K` that is not a positive whole number.
    #[error("the component count {text:?} is not a positive number")]
    BadComponentCount {
        /// The text after `gmm:`.
        text: String,
    },
    /// `NAME:ARG` for a learner that takes no argument.
    #[error("only {takes} (use {hint})")]
    NoArgument {
        /// Which learners take which argument (`gmm takes a component count`).
        takes: String,
        /// The names that are registered.
        hint: String,
    },
    /// A request that cannot be read or written, or a learner that cannot serve it.
    #[error("{0}")]
    BadRequest(String),
    /// A split that does not fit the robot (the core's check of `blocks` / `chains`).
    #[error("{0}")]
    Split(CoreError),
    /// A field of a request with a value out of its range or a length that does not fit.
    #[error("{option}: {message}")]
    BadValue {
        /// The field, as the caller spells it.
        option: String,
        /// What is wrong with it.
        message: String,
    },
    /// An option the chosen learner does not use.
    #[error("{option} means nothing to {learner}; it is for {instead}")]
    OptionNotFor {
        /// The option, as the caller spells it.
        option: String,
        /// The learner given.
        learner: String,
        /// The learners it is for.
        instead: String,
    },
    /// Joint refinement asked of a learner whose models are not linear in their weights.
    #[error(
        "{option} is for PSOM learners and others linear in their weights ({linear}); \
         {learner} is not"
    )]
    NotLinear {
        /// The option, as the caller spells it.
        option: String,
        /// The learner given.
        learner: String,
        /// The learners that are linear.
        linear: String,
    },
    /// A split into several blocks for a learner of the whole chain.
    #[error("{learner} learns the whole chain as one block; the split {blocks:?} has more")]
    WholeChain {
        /// The learner given.
        learner: String,
        /// The split asked for.
        blocks: Vec<usize>,
    },
    /// Node counts given neither once nor once per joint.
    #[error("{option}: {given} entries for a robot with {dof} joints (give 1 or {dof})")]
    NodeCount {
        /// The option, as the caller spells it.
        option: String,
        /// Entries given.
        given: usize,
        /// Joints of the robot.
        dof: usize,
    },
    /// A joint with fewer than two nodes.
    #[error(
        "{option}: joint {joint} has {nodes} node(s); a grid needs at least 2 per joint (one \
         node can only learn a constant)"
    )]
    TooFewNodes {
        /// The option, as the caller spells it.
        option: String,
        /// The joint, numbered from 1.
        joint: usize,
        /// Its node count.
        nodes: usize,
    },
    /// An even node count on a trigonometric (revolute) axis.
    #[error(
        "{option}: psom-trig needs an odd node count on revolute joints (joint {joint} has \
         {nodes})"
    )]
    EvenTrigonometricNodes {
        /// The option, as the caller spells it.
        option: String,
        /// The joint, numbered from 1.
        joint: usize,
        /// Its node count.
        nodes: usize,
    },
    /// Random GMM samples asked of a learner that is not a GMM.
    #[error("{option} is for gmm learners; use {instead} with {learner}")]
    GmmSamplesNotGmm {
        /// The option given, as the caller spells it.
        option: String,
        /// The least-squares option, as the caller spells it.
        instead: String,
        /// The learner given.
        learner: String,
    },
    /// Least-squares samples asked of a learner that is not a PSOM.
    #[error("{option} is for PSOM learners; use {instead} with gmm")]
    SamplesNotPsom {
        /// The option given, as the caller spells it.
        option: String,
        /// The GMM option, as the caller spells it.
        instead: String,
    },
    /// Fewer least-squares samples than a block has nodes.
    #[error(
        "{option} {samples}: block {block} has {nodes} nodes; least squares needs at least one \
         movement per node"
    )]
    TooFewSamples {
        /// The option, as the caller spells it.
        option: String,
        /// Samples per block asked for.
        samples: usize,
        /// The block, numbered from 1.
        block: usize,
        /// Its node count.
        nodes: usize,
    },
}

impl From<LearnerError> for CoreError {
    fn from(e: LearnerError) -> Self {
        CoreError::learner(e)
    }
}

pub(crate) fn psom_err(e: PsomError) -> CoreError {
    LearnerError::Psom(e).into()
}

pub(crate) fn gmm_err(e: GmmError) -> CoreError {
    LearnerError::Gmm(e).into()
}
