//! Rigid-motion maths for kinedec.
//!
//! Learning forward kinematics means predicting end-effector *poses*: elements of the special
//! Euclidean group SE(3). Learners (PSOM, GMM) know nothing of groups; they predict the 12 free
//! entries of a homogeneous matrix as a plain vector, which is in general *not* a rigid motion.
//! This crate is the bridge: it holds the [`Se3`] pose type, the fixed 12-vector layout that
//! learners predict ([`Vec12`]), and the projections back onto the group ([`Projection`]) that
//! must happen before any product or inverse of learned poses (docs/THEORY.md §1).
//!
//! Beyond that it holds the Lie-group tools that inverse kinematics and pose statistics need:
//! the exponential and logarithm of SO(3) ([`so3`]) and SE(3) ([`Se3::exp`], [`Se3::log`]),
//! the adjoint, geodesic interpolation, the SE(3) Jacobians, and unit dual quaternions
//! ([`DualQuaternion`]) as an alternative pose representation. Every function works on
//! fixed-size nalgebra types and allocates nothing; every branch that would divide `0/0` at
//! small angles, or lose the axis near a half turn, has a series or a second formula.
//!
//! # Conventions (pinned by tests)
//!
//! * **12-vector layout**: rotation row-major, then translation:
//!   `[r00 r01 r02 r10 r11 r12 r20 r21 r22 tx ty tz]`.
//! * **Frames**: a pose `a_T_b` maps coordinates in frame `b` to frame `a`;
//!   `a_T_b * b_T_c = a_T_c`.
//! * **Tangent order**: a twist is a [`Vector6`] `ξ = [ω; v]` — rotation vector (radians)
//!   first, then the linear part (metres); `hat6(ξ) = [[ω^, v], [0, 0]]`. The adjoint and all
//!   Jacobians use the same order.
//! * **Perturbation side**: *right* perturbations, `T ← T · exp(δ)`, with `δ` in the body
//!   frame of `T` (for an end-effector pose: the tool frame). [`Se3::right_jacobian`] is the
//!   Jacobian for that side, [`Se3::error_tangent`] returns `log(T⁻¹ · T_target)` so that
//!   `T · exp(e) = T_target`, and [`Se3::adjoint`] converts to the left (base-frame) side,
//!   `T · exp(δ) = exp(Ad_T δ) · T`. Left Jacobians are provided for completeness.
//! * **Jacobians** are nalgebra matrices with rows in tangent order `[ω; v]`:
//!   [`Se3::right_jacobian`] and its relatives are [`Matrix6`]; the projection derivatives
//!   ([`Projection::derivative`], [`gram_schmidt_derivative`], [`polar_derivative`]) are
//!   directional, `Matrix3 → Matrix3`. A derivative of a 12-vector uses the [`Vec12`] layout
//!   ([`raw_derivative`] gives its 4×4 form, last row zero).
//! * **Pitfall**: `nalgebra::Isometry3::new(t, ω)` is *not* the SE(3) exponential (it puts `t`
//!   in the translation as is); use [`Se3::exp`].
//! * Units are SI: metres and radians.
//!
//! ```
//! use kinedec_lie::{Se3, Vector6};
//! // Right perturbation: T · exp(δ) with δ = [ω; v] in the body frame.
//! let t = Se3::from_rotation_z(std::f64::consts::FRAC_PI_2);
//! let moved = t * Se3::exp(&Vector6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0));
//! // One metre along the body x axis is one metre along the base y axis.
//! assert!((moved.translation().y - 1.0).abs() < 1e-15);
//! ```
#![deny(missing_docs)]

mod affine;
mod dual_quat;
mod error;
mod jacobians;
mod project;
mod se3;
mod se3_exp_log;
pub mod so3;
pub mod trig;
mod vec12;

pub use affine::Affine;
pub use dual_quat::DualQuaternion;
pub use error::LieError;
pub use project::{Projection, gram_schmidt, gram_schmidt_derivative, polar, polar_derivative};
pub use se3::{Se3, Vec12};
pub use se3_exp_log::{hat6, split_tangent, tangent, vee6};
pub use vec12::{
    compose_raw, raw_affine, raw_derivative, raw_rotation, raw_translation, to_vec12,
    vec12_from_parts,
};

/// Re-export of the nalgebra types used in this crate's public API.
pub use nalgebra::{Matrix3, Matrix4, Matrix6, UnitDualQuaternion, Vector3, Vector6};
