//! Learning from free observations (docs/THEORY.md §12): any joint configurations with their
//! measured poses — or the positions of one to three reflectors on the last link — fitted
//! jointly on the composed product `N1(θ_B1)·…·Nd(θ_Bd)`.
//!
//! The planned learners of [`crate::learn`] choose where the robot goes; a measurement campaign
//! does not: its poses were chosen by an engineer, on a Cartesian grid or at random, over the
//! joints' whole ranges. Every sample is then an observation of the whole product, and the
//! blocks are fitted together. Blocks must be linear in their weights
//! ([`crate::PoseModel::linear_basis`]); during the fit they are raw affine maps (no projection,
//! [`crate::OutputProjection::None`]), so the product is linear in any one block once the others
//! are fixed:
//!
//! - block-wise alternating least squares ([`FreeFitOptions::sweeps`]), each step the
//!   closed-form minimiser for its block, so the cost never rises;
//! - then a joint Levenberg–Marquardt polish over all blocks
//!   ([`FreeFitOptions::max_iterations`]), which converges in a few iterations where
//!   alternation crawls along the valleys the gauge freedom and the coupled blocks make;
//! - a ridge toward the start ([`FreeFitOptions::ridge`]) on every block's departure from its
//!   start weights, which also fixes the gauge directions the data leave free.
//!
//! Positions only: the residual is the position of each reflector. The last block is then fitted
//! as the reflectors' points (three coordinates per basis function and reflector) and turned
//! back into a block afterwards with the reflectors' offsets in its frame (a gauge choice:
//! reflector 1 at the origin, 2 on the x axis, 3 in the xy plane, at the measured distances);
//! what the data cannot determine is recorded in the model ([`Observed`]).
//!
//! The start: [`fit_free`] starts from the model's current weights (for example the exact
//! conversion of a nominal robot's blocks into their bases); [`fit_free_from_data`] needs no
//! model of the robot and searches seeded random starts until two agree
//! ([`FreeFitOptions::starts`]), refusing with [`crate::CoreError::NoStart`] when none does.

mod data;
mod fit;
mod observed;
mod predict;
mod solve;
mod start;
mod sweep;

pub use data::{FreeObservations, MAX_REFLECTORS, Measured};
pub use fit::{
    FreeReport, STATIC_TOLERANCE, StartOutcome, fit_free, fit_free_from_data, parameter_count,
};
pub use observed::Observed;
pub use predict::{PositionErrors, pose_errors};

use crate::{CoreError, Result};

/// The default relative ridge toward the start: far below any measurement noise (its effect on
/// the fitted product is of the order of `1e-9` of the residual), but it makes every block's
/// normal equations positive definite, so the directions the data leave free (the gauge of the
/// product, an unobserved rotation) stay where the start put them.
pub const DEFAULT_FREE_RIDGE: f64 = 1e-9;

/// Settings of [`fit_free`] and [`fit_free_from_data`]; [`FreeFitOptions::default`] documents
/// the defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct FreeFitOptions {
    /// Metres per radian: the factor on rotation-entry residuals of pose samples
    /// (`σ_position / σ_orientation` weighs both by their precision). Default 1 (a milliradian
    /// counts as a millimetre). Finite and `> 0`.
    pub rotation_weight: f64,
    /// Ridge toward the start: each block's cost gains `ridge · h̄_j · ‖w_j − w_j⁰‖²`, `h̄_j`
    /// the mean diagonal of its normal equations at the start. Default
    /// [`DEFAULT_FREE_RIDGE`]; larger values keep a nominal start where data are scarce.
    pub ridge: f64,
    /// Alternating least-squares sweeps before the joint polish (default 8).
    pub sweeps: usize,
    /// Levenberg–Marquardt iterations at most (default 60).
    pub max_iterations: usize,
    /// Relative decrease of the cost below which an iteration ends the fit (default `1e-10`).
    pub tolerance: f64,
    /// Random starts [`fit_free_from_data`] tries at most (default 8), in rounds of two.
    pub starts: usize,
    /// Two starts agree when their RMS residuals differ by at most this fraction (default
    /// 0.01): the search stops at the first two that agree with the best.
    pub agreement: f64,
    /// An RMS residual (m) consistent with the data: a start reaching it is accepted at once.
    /// `None` (the default) relies on agreement alone.
    pub accept_rms: Option<f64>,
}

impl Default for FreeFitOptions {
    fn default() -> Self {
        Self {
            rotation_weight: 1.0,
            ridge: DEFAULT_FREE_RIDGE,
            sweeps: 200,
            max_iterations: 0,
            tolerance: 1e-4,
            starts: 8,
            agreement: 0.01,
            accept_rms: None,
        }
    }
}

impl FreeFitOptions {
    fn check(&self) -> Result<()> {
        let bad = |what: &str, v: f64| {
            Err(CoreError::InvalidParameter(format!(
                "free fit: {what} {v} is out of range"
            )))
        };
        if !(self.rotation_weight.is_finite() && self.rotation_weight > 0.0) {
            return bad(
                "rotation weight (m/rad, finite and > 0)",
                self.rotation_weight,
            );
        }
        if !(self.ridge.is_finite() && self.ridge >= 0.0) {
            return bad("ridge (finite and >= 0)", self.ridge);
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return bad("tolerance (finite and >= 0)", self.tolerance);
        }
        if !(self.agreement.is_finite() && self.agreement >= 0.0) {
            return bad("agreement (finite and >= 0)", self.agreement);
        }
        if let Some(a) = self.accept_rms
            && !(a.is_finite() && a > 0.0)
        {
            return bad("accepted RMS (m, finite and > 0)", a);
        }
        if self.sweeps + self.max_iterations == 0 {
            return Err(CoreError::InvalidParameter(
                "free fit: no sweeps and no iterations".into(),
            ));
        }
        if self.starts == 0 {
            return Err(CoreError::InvalidParameter(
                "free fit: at least one start is needed".into(),
            ));
        }
        Ok(())
    }
}
