//! The crate's error type, [`PsomError`].

use thiserror::Error;

/// Everything that can go wrong when building, evaluating, training, searching or loading a PSOM.
///
/// Every variant carries the offending values so that the message alone says what to fix.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PsomError {
    /// A grid needs at least one dimension.
    #[error("the grid has no dimensions; give at least one axis")]
    EmptyGrid,
    /// An axis with zero nodes.
    #[error("axis {axis} has 0 nodes; every axis needs at least 1")]
    ZeroNodes {
        /// The axis index.
        axis: usize,
    },
    /// An axis with more nodes than [`crate::MAX_NODES_PER_AXIS`].
    #[error("axis {axis} has {nodes} nodes; at most {max} per axis are supported")]
    TooManyNodes {
        /// The axis index.
        axis: usize,
        /// Node count given.
        nodes: usize,
        /// The limit.
        max: usize,
    },
    /// An axis range that is not finite or has `lo >= hi`.
    #[error("axis {axis} has range [{lo}, {hi}]; need finite lo < hi")]
    BadRange {
        /// The axis index.
        axis: usize,
        /// Lower end given.
        lo: f64,
        /// Upper end given.
        hi: f64,
    },
    /// A trigonometric axis needs an odd number of nodes `q = 2p + 1`.
    #[error("trigonometric axis {axis} has {nodes} nodes; it needs an odd count q = 2p + 1")]
    TrigEvenNodes {
        /// The axis index.
        axis: usize,
        /// Node count given.
        nodes: usize,
    },
    /// A trigonometric axis must span less than one period (2π).
    #[error(
        "trigonometric axis {axis} spans [{lo}, {hi}] (width {width}); it must be narrower than 2π"
    )]
    TrigRangeTooWide {
        /// The axis index.
        axis: usize,
        /// Lower end given.
        lo: f64,
        /// Upper end given.
        hi: f64,
        /// `hi - lo`.
        width: f64,
    },
    /// The grid has more nodes (or weights) than can be addressed.
    #[error("the grid is too large: {what} overflows what this machine can address")]
    GridTooLarge {
        /// What overflowed.
        what: &'static str,
    },
    /// A PSOM needs at least one output.
    #[error("a PSOM needs at least one output (got 0)")]
    ZeroOutputs,
    /// A slice or vector has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    LengthMismatch {
        /// Which argument.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A NaN or infinite number where a finite one is required.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// The position inside it.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A node index past the end of the grid.
    #[error("node index {index} is out of range for a grid of {len} nodes")]
    NodeOutOfRange {
        /// The index given.
        index: usize,
        /// The number of nodes.
        len: usize,
    },
    /// A learning rate that is not finite and positive.
    #[error("learning rate {rate} is invalid; it must be finite and > 0 (stable range: {stable})")]
    BadRate {
        /// The rate given.
        rate: f64,
        /// Human-readable stable range for this rule.
        stable: &'static str,
    },
    /// An L-PSOM window of size zero.
    #[error("local window size m = {m} is invalid; it must be at least 1")]
    BadWindow {
        /// The window size given.
        m: usize,
    },
    /// A best-match weight that is negative or not finite.
    #[error("best-match weight for component {index} is {weight}; weights must be finite and >= 0")]
    BadWeight {
        /// The embedding component (inputs first, then outputs).
        index: usize,
        /// The weight given.
        weight: f64,
    },
    /// A best-match query that constrains nothing.
    #[error("the best-match query has no component with a positive weight")]
    EmptyQuery,
    /// A best-match query component index past the embedding dimension.
    #[error("best-match component {index} is out of range for an embedding of {len} components")]
    ComponentOutOfRange {
        /// The index given.
        index: usize,
        /// `dims + outputs`.
        len: usize,
    },
    /// Search bounds that are not finite or have `lo > hi`.
    #[error("search bounds for dimension {axis} are [{lo}, {hi}]; need finite lo <= hi")]
    BadBounds {
        /// The dimension.
        axis: usize,
        /// Lower bound given.
        lo: f64,
        /// Upper bound given.
        hi: f64,
    },
    /// A best-match option that is out of range.
    #[error("best-match option {what} = {value} is invalid: {why}")]
    BadOption {
        /// The option name.
        what: &'static str,
        /// Its value.
        value: f64,
        /// What is required.
        why: &'static str,
    },
    /// A least-squares fit with fewer samples than nodes and no ridge.
    #[error(
        "least-squares fit: {samples} samples for {nodes} nodes is underdetermined; give at \
         least {nodes} samples or a ridge > 0"
    )]
    Underdetermined {
        /// Samples given.
        samples: usize,
        /// Grid nodes (unknowns per output).
        nodes: usize,
    },
    /// A least-squares fit on a grid too large for the dense normal equations.
    #[error(
        "least-squares fit: the grid has {nodes} nodes; the dense solve supports at most {max} \
         (MAX_LEAST_SQUARES_NODES); use fewer nodes per axis or a decomposition"
    )]
    LeastSquaresTooLarge {
        /// Grid nodes.
        nodes: usize,
        /// The limit.
        max: usize,
    },
    /// A ridge that is negative or not finite.
    #[error("least-squares ridge = {ridge} is invalid; it must be finite and >= 0")]
    BadRidge {
        /// The ridge given.
        ridge: f64,
    },
    /// The normal equations are singular (samples do not determine every node's weight).
    #[error(
        "least-squares fit: the normal equations are singular at node {pivot} ({samples} samples, \
         {nodes} nodes, ridge {ridge}); spread the samples over the whole grid or increase the \
         ridge (e.g. 1e-9)"
    )]
    SingularFit {
        /// Samples given.
        samples: usize,
        /// Grid nodes.
        nodes: usize,
        /// The relative ridge used.
        ridge: f64,
        /// Index of the failing Cholesky pivot.
        pivot: usize,
    },
    /// JSON (de)serialisation failed.
    #[error("PSOM JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A binary PSOM blob is malformed.
    #[error("PSOM binary data is malformed: {0}")]
    Binary(String),
}
