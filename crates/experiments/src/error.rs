//! The harness's error type.

use std::path::PathBuf;

/// Everything that can go wrong in the harness.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A grid specification could not be parsed or is empty.
    #[error("grid '{grid}' is invalid: {reason}")]
    BadGrid {
        /// The offending specification.
        grid: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An experiment configuration is inconsistent (the reason names the experiment).
    #[error("{field}: {reason}")]
    BadConfig {
        /// Experiment id, e.g. `E1`.
        id: String,
        /// Path of the offending field inside the experiment, e.g. `kind.online.rates`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A plan cannot be read: not the schema's JSON, or a study's validation failed.
    #[error("{file}: {path}: {reason}")]
    BadPlan {
        /// The plan file (or `plan 'name'` for a plan built in code).
        file: String,
        /// Path of the offending field, e.g. `experiments[2].kind.online.rates`.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// `--only` named an experiment the plan does not contain.
    #[error("unknown experiment '{id}' (the plan has {known})")]
    UnknownExperiment {
        /// The requested id.
        id: String,
        /// The ids available, comma-separated.
        known: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A result or config file is not valid JSON of the expected shape.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: serde_json::Error,
    },
    /// A result file does not hold what its configuration says (e.g. an online result under
    /// a grid-study configuration).
    #[error("experiment {id}: {reason}")]
    BadResult {
        /// Experiment id.
        id: String,
        /// What does not fit.
        reason: String,
    },
    /// A figure could not be drawn.
    #[error("figure {path}: {reason}")]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// The backend's message.
        reason: String,
    },
    /// Building, learning or evaluating a model failed in a library crate.
    #[error("experiment {id}: {reason}")]
    Learning {
        /// Experiment id.
        id: String,
        /// The library's message.
        reason: String,
    },
}
