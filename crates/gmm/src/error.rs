//! The crate's single error type, [`GmmError`].

use thiserror::Error;

/// Everything that can go wrong when fitting, loading or querying a mixture.
///
/// Messages carry the offending values and, where there is one, the fix
/// ("increase `reg_covar`").
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GmmError {
    /// A hyper-parameter is out of its valid range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter (`n_components`, `reg_covar`, ...).
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// What the valid range is.
        reason: &'static str,
    },
    /// The dimension `d` is zero.
    #[error("the data dimension must be at least 1, got d = 0")]
    ZeroDimension,
    /// A flat row-major buffer does not hold a whole number of rows.
    #[error("data of length {len} is not a whole number of rows of dimension {dim}")]
    RaggedData {
        /// Length of the buffer.
        len: usize,
        /// Row length (the dimension).
        dim: usize,
    },
    /// A vector or matrix has the wrong size.
    #[error("{what} has length {got}, expected {expected}")]
    SizeMismatch {
        /// What was measured.
        what: &'static str,
        /// Length found.
        got: usize,
        /// Length required.
        expected: usize,
    },
    /// The data contain a NaN or an infinity.
    #[error("non-finite value {value} in {what} at row {row}, column {col}")]
    NonFinite {
        /// Which input (`data`, `x`, ...).
        what: &'static str,
        /// Row of the bad entry.
        row: usize,
        /// Column of the bad entry.
        col: usize,
        /// The value itself.
        value: f64,
    },
    /// No rows were given where at least one is needed.
    #[error("no samples given")]
    NoSamples,
    /// Fewer samples than components.
    #[error(
        "{n_samples} samples are too few for {n_components} components: need at least one sample per component (use fewer components)"
    )]
    TooFewSamples {
        /// Number of samples given.
        n_samples: usize,
        /// Number of components requested.
        n_components: usize,
    },
    /// A covariance matrix lost positive definiteness.
    #[error(
        "covariance of component {component} is not positive definite (reg_covar = {reg_covar:e}); increase reg_covar, use fewer components, or rescale the data"
    )]
    SingularCovariance {
        /// Index of the component.
        component: usize,
        /// The regularisation that was in use.
        reg_covar: f64,
    },
    /// The mean log-likelihood stopped being finite during EM.
    #[error(
        "the log-likelihood became non-finite at EM iteration {iteration} (reg_covar = {reg_covar:e}); rescale the data, increase reg_covar or use fewer components"
    )]
    NonFiniteLikelihood {
        /// The iteration at which it happened.
        iteration: usize,
        /// The regularisation that was in use.
        reg_covar: f64,
    },
    /// A model read from outside (file, `from_parts`) is inconsistent.
    #[error("invalid model: {0}")]
    InvalidModel(String),
    /// The conditioning set of [`crate::Gmm::condition`] is unusable.
    #[error("invalid conditioning set {given:?} for a {dim}-dimensional mixture: {reason}")]
    InvalidConditioning {
        /// The indices given.
        given: Vec<usize>,
        /// The mixture's dimension.
        dim: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// (De)serialisation failed.
    #[error("model (de)serialisation failed: {0}")]
    Serde(String),
}
