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
    /// A learner name that is none of the families.
    #[error("unknown {name:?} ({hint})", hint = crate::choice::LEARNER_HINT)]
    UnknownLearner {
        /// The name given.
        name: String,
    },
    /// `gmm:K` with a `K` that is not a positive whole number.
    #[error("the component count {text:?} is not a positive number")]
    BadComponentCount {
        /// The text after `gmm:`.
        text: String,
    },
    /// A component count after a family other than `gmm`.
    #[error("only gmm takes a component count ({hint})", hint = crate::choice::LEARNER_HINT)]
    ComponentsNotGmm,
    /// Node counts given neither once nor once per joint.
    #[error("{option}: {given} entries for a robot with {dof} joints (give 1 or {dof})")]
    NodeCount {
        /// The option, as the caller spells it.
        option: &'static str,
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
        option: &'static str,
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
        option: &'static str,
        /// The joint, numbered from 1.
        joint: usize,
        /// Its node count.
        nodes: usize,
    },
    /// Random GMM samples asked of a learner that is not a GMM.
    #[error("{option} is for gmm learners; use {instead} with {learner}")]
    GmmSamplesNotGmm {
        /// The option given, as the caller spells it.
        option: &'static str,
        /// The least-squares option, as the caller spells it.
        instead: &'static str,
        /// The learner given.
        learner: String,
    },
    /// Least-squares samples asked of a learner that is not a PSOM.
    #[error("{option} is for PSOM learners; use {instead} with gmm")]
    SamplesNotPsom {
        /// The option given, as the caller spells it.
        option: &'static str,
        /// The GMM option, as the caller spells it.
        instead: &'static str,
    },
    /// Fewer least-squares samples than a block has nodes.
    #[error(
        "{option} {samples}: block {block} has {nodes} nodes; least squares needs at least one \
         movement per node"
    )]
    TooFewSamples {
        /// The option, as the caller spells it.
        option: &'static str,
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
