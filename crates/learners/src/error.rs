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
