//! The Levenberg–Marquardt iteration every calibration of this crate runs, whatever its
//! residual: pose twists ([`crate::calibrate`]) or reflector positions
//! ([`crate::calibrate_points`]).
//!
//! Columns of the Jacobian are scaled to unit norm (rotation, translation and compliance
//! parameters compare), the scaled Jacobian is reduced by a QR factorisation to its `P × P`
//! triangle and decomposed by SVD; directions whose singular value is below
//! `rank_tolerance · σ_max` are unidentifiable and not moved, so the step is the minimum-norm
//! one in the identifiable subspace and redundant parameters stay where they started. The
//! damped step `δ = −Σ σ_k/(σ_k² + λ) (u_kᵀ g) v_k` over the retained directions is accepted
//! when it lowers the cost (`λ /= 3`) and retried with `λ *= 4` otherwise. The iteration stops
//! when the largest parameter change is below `step_tolerance` or no damping lowers the cost
//! any further (the minimum at machine precision).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::CalibError;

/// Settings of the Levenberg–Marquardt iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibOptions {
    /// Most Levenberg–Marquardt iterations (Jacobian evaluations).
    pub max_iterations: usize,
    /// Weight of the orientation residual, metres per radian (0.1: a degree of orientation
    /// error counts like 1.7 mm of position error). Unused by position-only calibration.
    pub orientation_weight: f64,
    /// Singular values below this fraction of the largest are unidentifiable directions.
    pub rank_tolerance: f64,
    /// Converged when no parameter moves by more than this (metres or radians).
    pub step_tolerance: f64,
}

impl Default for CalibOptions {
    fn default() -> Self {
        CalibOptions {
            max_iterations: 100,
            orientation_weight: 0.1,
            rank_tolerance: 1e-9,
            step_tolerance: 1e-13,
        }
    }
}

impl CalibOptions {
    pub(crate) fn validate(&self) -> Result<(), CalibError> {
        let checks = [
            (
                "orientation_weight",
                self.orientation_weight,
                "a weight must be finite and > 0",
            ),
            (
                "rank_tolerance",
                self.rank_tolerance,
                "a tolerance must be finite and in (0, 1)",
            ),
            (
                "step_tolerance",
                self.step_tolerance,
                "a tolerance must be finite and > 0",
            ),
        ];
        for (name, value, reason) in checks {
            if !(value.is_finite() && value > 0.0) || (name == "rank_tolerance" && value >= 1.0) {
                return Err(CalibError::InvalidOption {
                    name,
                    value,
                    reason,
                });
            }
        }
        if self.max_iterations == 0 {
            return Err(CalibError::InvalidOption {
                name: "max_iterations",
                value: 0.0,
                reason: "at least one iteration",
            });
        }
        Ok(())
    }
}

/// A least-squares problem over a state `S` moved by parameter steps.
pub(crate) trait Problem {
    /// The current estimate (a chain, frames, ...).
    type State: Clone;
    /// Parameters a step has.
    fn parameters(&self) -> usize;
    /// The weighted residual at `s` and, when asked, its Jacobian.
    fn linearise(
        &self,
        s: &Self::State,
        with_jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), CalibError>;
    /// `s` moved by `step`.
    fn apply(&self, s: &Self::State, step: &DVector<f64>) -> Result<Self::State, CalibError>;
}

/// Where the iteration ended.
pub(crate) struct Solution<S> {
    /// The estimate.
    pub state: S,
    /// Its weighted residual.
    pub residual: DVector<f64>,
    /// Jacobian evaluations.
    pub iterations: usize,
    /// Whether the step or the cost stopped changing before `max_iterations`.
    pub converged: bool,
    /// The rank of the last Jacobian.
    pub rank: usize,
}

/// Half the squared norm, non-finite as infinity.
fn cost(r: &DVector<f64>) -> f64 {
    let c = 0.5 * r.norm_squared();
    if c.is_finite() { c } else { f64::INFINITY }
}

/// Runs the iteration of the module documentation from `start`.
pub(crate) fn solve<P: Problem>(
    problem: &P,
    start: P::State,
    options: &CalibOptions,
) -> Result<Solution<P::State>, CalibError> {
    options.validate()?;
    let p = problem.parameters();
    let mut state = start;
    let (mut r, _) = problem.linearise(&state, false)?;
    let mut c = cost(&r);
    if !c.is_finite() {
        return Err(CalibError::Diverged {
            iteration: 0,
            value: c,
        });
    }
    let mut lambda: Option<f64> = None;
    let mut converged = false;
    let mut iterations = 0;
    let mut rank = 0;
    while iterations < options.max_iterations && !converged {
        iterations += 1;
        let (_, jac) = problem.linearise(&state, true)?;
        let Some(mut jac) = jac else { break };
        let scale: Vec<f64> = (0..p)
            .map(|k| {
                let norm = jac.column(k).norm();
                if norm > 0.0 { norm } else { 1.0 }
            })
            .collect();
        for (k, s) in scale.iter().enumerate() {
            jac.column_mut(k).unscale_mut(*s);
        }
        let qr = jac.qr();
        let mut g = r.clone();
        qr.q_tr_mul(&mut g);
        let tri = qr.r();
        let m = tri.nrows();
        let g = g.rows(0, m).into_owned();
        let svd = tri.svd(true, true);
        let (Some(u), Some(v_t)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
            break;
        };
        let sigma_max = svd.singular_values.max();
        if !(sigma_max.is_finite() && sigma_max > 0.0) {
            return Err(CalibError::Diverged {
                iteration: iterations,
                value: sigma_max,
            });
        }
        let keep: Vec<usize> = (0..svd.singular_values.len())
            .filter(|&k| svd.singular_values[k] > options.rank_tolerance * sigma_max)
            .collect();
        rank = keep.len();
        let proj: Vec<f64> = keep.iter().map(|&k| u.column(k).dot(&g)).collect();
        let mut lam = lambda.unwrap_or(1e-6 * sigma_max * sigma_max);
        let mut accepted = false;
        for _ in 0..40 {
            let mut step = DVector::zeros(p);
            for (&k, &pk) in keep.iter().zip(&proj) {
                let s = svd.singular_values[k];
                step.axpy(-s / (s * s + lam) * pk, &v_t.row(k).transpose(), 1.0);
            }
            for (k, s) in scale.iter().enumerate() {
                step[k] /= s;
            }
            let candidate = problem.apply(&state, &step)?;
            let (r2, _) = problem.linearise(&candidate, false)?;
            let c2 = cost(&r2);
            if c2 < c {
                state = candidate;
                r = r2;
                c = c2;
                lam /= 3.0;
                accepted = true;
                if step.amax() < options.step_tolerance {
                    converged = true;
                }
                break;
            }
            lam *= 4.0;
        }
        lambda = Some(lam);
        if !accepted {
            // No damping lowers the cost: the minimum at machine precision.
            converged = true;
        }
    }
    Ok(Solution {
        state,
        residual: r,
        iterations,
        converged,
        rank,
    })
}
