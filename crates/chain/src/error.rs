//! The error type of the chain crate: every message names the offending joint, link, field or
//! value, and for URDF files the line it sits on.

use kinedec_robot::RobotError;

/// What can go wrong when building, loading, deforming or evaluating a serial chain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ChainError {
    /// A joint vector had the wrong number of entries.
    #[error("joint vector has {got} entries, the chain has {expected} joints")]
    WrongJointCount {
        /// Entries given.
        got: usize,
        /// Moving joints of the chain.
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
        /// Joints of the chain.
        dof: usize,
        /// Configurations expected (the output length).
        configs: usize,
    },
    /// A chain built in code (or read from chain JSON) is invalid; `field` says where
    /// (e.g. `joints[2].axis`).
    #[error("{field}: {reason}")]
    InvalidChain {
        /// Path of the offending field: `joints[2].axis`, `tip`.
        field: String,
        /// What is wrong with it.
        reason: String,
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
    /// Uniform sampling was asked for a joint without finite limits.
    #[error(
        "joint {joint} (`{name}`) has no finite limits, so it has no uniform distribution; give it a range"
    )]
    Unbounded {
        /// Joint index, from 0.
        joint: usize,
        /// Joint name.
        name: String,
    },
    /// A file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The URDF text is not well-formed XML.
    #[error("malformed XML at line {line}: {message}")]
    Xml {
        /// 1-based line of the error.
        line: usize,
        /// The parser's message.
        message: String,
    },
    /// The document's root element is not `<robot>`.
    #[error("line {line}: the root element is <{found}>, a URDF file has <robot>")]
    NotUrdf {
        /// The root element found.
        found: String,
        /// 1-based line.
        line: usize,
    },
    /// A `<link>` or `<joint>` lacks an attribute or child element URDF requires.
    #[error("line {line}: {element} has no {missing}")]
    Missing {
        /// The element, e.g. ``joint `elbow` ``.
        element: String,
        /// What is missing, e.g. `name attribute`, `<parent link=...>`.
        missing: &'static str,
        /// 1-based line of the element.
        line: usize,
    },
    /// An attribute that must hold numbers holds something else (or NaN / infinity).
    #[error("line {line}: {element}: {attribute}=\"{value}\" is not {expected}")]
    InvalidNumber {
        /// The element, e.g. ``joint `elbow` <origin>``.
        element: String,
        /// The attribute, e.g. `xyz`.
        attribute: String,
        /// The text found.
        value: String,
        /// What was expected, e.g. `three finite numbers`.
        expected: &'static str,
        /// 1-based line.
        line: usize,
    },
    /// Two `<link>` elements have the same name.
    #[error("line {line}: link `{link}` is declared twice (first at line {first_line})")]
    DuplicateLink {
        /// The name.
        link: String,
        /// Line of the second declaration.
        line: usize,
        /// Line of the first.
        first_line: usize,
    },
    /// Two `<joint>` elements have the same name.
    #[error("line {line}: joint `{joint}` is declared twice (first at line {first_line})")]
    DuplicateJoint {
        /// The name.
        joint: String,
        /// Line of the second declaration.
        line: usize,
        /// Line of the first.
        first_line: usize,
    },
    /// A joint's `type` is not a URDF joint type.
    #[error(
        "line {line}: joint `{joint}` has unknown type \"{kind}\" (URDF knows revolute, continuous, prismatic, fixed, floating, planar)"
    )]
    UnknownJointType {
        /// The joint.
        joint: String,
        /// The type given.
        kind: String,
        /// 1-based line.
        line: usize,
    },
    /// A joint names a parent or child link that no `<link>` declares.
    #[error("line {line}: joint `{joint}` has {role} link `{link}`, which is not declared")]
    UndeclaredLink {
        /// The joint.
        joint: String,
        /// The link it names.
        link: String,
        /// `parent` or `child`.
        role: &'static str,
        /// 1-based line of the joint.
        line: usize,
    },
    /// A link is the child of two joints.
    #[error("link `{link}` has two parents: joints `{first}` and `{second}`")]
    TwoParents {
        /// The link.
        link: String,
        /// One joint with it as child.
        first: String,
        /// Another.
        second: String,
    },
    /// Following parents from a link never reaches a root: the joints form a cycle.
    #[error("no root link: link `{link}` is on a cycle of joints")]
    Cycle {
        /// A link on the cycle.
        link: String,
    },
    /// The file has several root links, so there is no default base.
    #[error("the URDF has several root links ({roots}); choose a base link")]
    SeveralRoots {
        /// The roots, comma separated.
        roots: String,
    },
    /// A base or tip link given by the user is not in the file.
    #[error("{role} link `{link}` is not declared in the URDF (links: {known})")]
    UnknownLink {
        /// The name given.
        link: String,
        /// `base` or `tip`.
        role: &'static str,
        /// Declared links, comma separated (at most 20).
        known: String,
    },
    /// The tip link is not a descendant of the base link.
    #[error("tip link `{tip}` is not below base link `{base}`")]
    TipNotBelowBase {
        /// The tip.
        tip: String,
        /// The base.
        base: String,
    },
    /// No tip was given and the base has several leaves below it.
    #[error("link `{base}` has several leaf links below it ({leaves}); choose a tip link")]
    SeveralLeaves {
        /// The base.
        base: String,
        /// The leaves, comma separated.
        leaves: String,
    },
    /// The chain from base to tip has no moving joint.
    #[error("the chain from `{base}` to `{tip}` has no moving joint")]
    NoMovingJoint {
        /// The base.
        base: String,
        /// The tip.
        tip: String,
    },
    /// A floating or planar joint lies on the chain (not a one-variable joint).
    #[error(
        "line {line}: joint `{joint}` on the chain is {kind}; only revolute, continuous, prismatic and fixed joints can form a serial chain"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// `floating` or `planar`.
        kind: String,
        /// 1-based line.
        line: usize,
    },
    /// A mimic joint lies on the chain.
    #[error(
        "line {line}: joint `{joint}` on the chain mimics joint `{leader}`; mimic joints are not supported on the chain"
    )]
    MimicJoint {
        /// The joint.
        joint: String,
        /// The joint it mimics.
        leader: String,
        /// 1-based line.
        line: usize,
    },
    /// A revolute or prismatic joint on the chain has no `<limit>`.
    #[error("line {line}: {kind} joint `{joint}` has no <limit> (URDF requires one)")]
    MissingLimit {
        /// The joint.
        joint: String,
        /// `revolute` or `prismatic`.
        kind: &'static str,
        /// 1-based line.
        line: usize,
    },
    /// A joint's limits are not ordered.
    #[error("joint `{joint}`: lower limit {lower} > upper limit {upper}")]
    InvalidLimits {
        /// The joint.
        joint: String,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A moving joint's axis is the zero vector.
    #[error(
        "line {line}: joint `{joint}` has a zero axis ({axis:?}); a moving joint needs a direction"
    )]
    ZeroAxis {
        /// The joint.
        joint: String,
        /// The axis given.
        axis: [f64; 3],
        /// 1-based line.
        line: usize,
    },
    /// `urdf-rs` rejected the file for a reason the checks before it did not catch.
    #[error("URDF: {message}")]
    Urdf {
        /// urdf-rs's message.
        message: String,
    },
    /// Chain JSON is not valid.
    #[error("invalid chain JSON at line {line}, column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
}

impl ChainError {
    /// An [`ChainError::InvalidChain`] for `field`.
    pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        ChainError::InvalidChain {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

impl From<ChainError> for RobotError {
    fn from(e: ChainError) -> Self {
        match e {
            ChainError::WrongJointCount { got, expected } => {
                RobotError::WrongJointCount { got, expected }
            }
            ChainError::NonFiniteJoint { joint, value } => RobotError::NonFinite { joint, value },
            other => RobotError::Refused {
                reason: other.to_string(),
            },
        }
    }
}
