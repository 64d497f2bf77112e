//! Rigid-motion maths for kinedec.
//!
//! Learning forward kinematics means predicting end-effector *poses*: elements of the special
//! Euclidean group SE(3). Learners (PSOM, GMM) know nothing of groups; they predict the 12 free
//! entries of a homogeneous matrix as a plain vector, which is in general *not* a rigid motion.
//! This crate is the bridge: it holds the [`Se3`] pose type, the fixed 12-vector layout that
//! learners predict ([`Vec12`]), and the projections back onto the group ([`Projection`]) that
//! must happen before any product or inverse of learned poses (SPEC §1).
//!
//! # Conventions (pinned by tests)
//!
//! * **12-vector layout**: rotation row-major, then translation:
//!   `[r00 r01 r02 r10 r11 r12 r20 r21 r22 tx ty tz]`.
//! * **Frames**: a pose `a_T_b` maps coordinates in frame `b` to frame `a`;
//!   `a_T_b * b_T_c = a_T_c`.
//! * Units are SI: metres and radians.
#![deny(missing_docs)]

mod error;
mod project;
mod se3;

pub use error::LieError;
pub use project::{Projection, gram_schmidt, polar};
pub use se3::{Se3, Vec12, compose_raw};

/// Re-export of the nalgebra types used in this crate's public API.
pub use nalgebra::{Matrix3, Matrix4, Vector3};
