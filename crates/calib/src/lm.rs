//! [`calibrate`]: Levenberg–Marquardt over the geometric parameters of a nominal serial chain,
//! from observed joint vectors and end-effector poses.
//!
//! # Parameters
//!
//! Every joint origin `O_i` and the tip transform get a right perturbation,
//! `O_i ← O_i · exp(ξ_i)` with `ξ_i = [ω; v] ∈ R⁶`: `6·(n + 1)` parameters for `n` joints.
//! This covers what a DH or URDF table can be wrong about — link lengths, twists, offsets
//! along and about the axes, tilted axes (a tilted axis is a rotated joint origin and the
//! opposite rotation in the next one) — and the joint offsets too: a joint offset is the
//! rotation of the joint's origin about its own axis (for a prismatic joint, the translation
//! along it). A base transform is the first origin's left factor and needs no parameters of
//! its own.
//!
//! The set is deliberately redundant (6 per joint where a minimal model has 4, plus offsets
//! that duplicate origin rotations). The unidentifiable combinations are removed at every
//! iteration by truncating the singular value decomposition of the column-scaled Jacobian:
//! directions whose singular value is below `rank_tolerance · σ_max` are not moved, so the
//! step is the minimum-norm one in the identifiable subspace and redundant parameters stay at
//! their nominal values. [`CalibReport::identifiable`] is the rank found.
//!
//! # Residual and Jacobian
//!
//! Per observation `(q, T)`, the residual is the body-frame twist `e = log(K(q)⁻¹ · T)`
//! (kinedec-lie's [`Se3::error_tangent`]), weighted `[w·ω; v]` with `w` the orientation weight
//! in metres per radian. A perturbation `ξ_i` of origin `i` moves the pose by
//! `K′ = K · exp(Ad(B_i⁻¹) ξ_i)` where `B_i = M_i(q_i) · O_{i+1} ⋯ tip · tool` is the chain after
//! that origin, so the Jacobian is exact and analytic:
//! `∂e/∂ξ_i = −J_l(e)⁻¹ · Ad(B_i⁻¹)` ([`Se3::left_jacobian_inverse`]). A step is applied by
//! composing `exp(ξ_i)` onto the origins, so the chain itself holds the current estimate.
//!
//! # Iteration
//!
//! Columns are scaled to unit norm (rotation and translation parameters compare), the scaled
//! Jacobian is reduced by a QR factorisation to its `P × P` triangle and decomposed by SVD; the
//! damped step `δ = −Σ σ_k/(σ_k² + λ) (u_kᵀ g) v_k` over the retained directions is accepted
//! when it lowers the cost (`λ /= 3`) and retried with `λ *= 4` otherwise. The iteration stops
//! when the largest parameter change is below `step_tolerance` or no damping lowers the cost
//! any further (the minimum at machine precision).

use kinedec_chain::SerialChain;
use kinedec_lie::{Se3, Vector6};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::CalibError;

/// Settings of [`calibrate`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibOptions {
    /// Most Levenberg–Marquardt iterations (Jacobian evaluations).
    pub max_iterations: usize,
    /// Weight of the orientation residual, metres per radian (0.1: a degree of orientation
    /// error counts like 1.7 mm of position error).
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
    fn validate(&self) -> Result<(), CalibError> {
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

/// How a calibration went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibReport {
    /// Observations used.
    pub observations: usize,
    /// Parameters of the (redundant) model, `6·(n + 1)`.
    pub parameters: usize,
    /// Identifiable directions: the rank of the last Jacobian.
    pub identifiable: usize,
    /// Jacobian evaluations.
    pub iterations: usize,
    /// Whether the step or the cost stopped changing before `max_iterations`.
    pub converged: bool,
    /// Root mean square position residual at the end, metres.
    pub rms_position: f64,
    /// Root mean square orientation residual at the end, radians.
    pub rms_orientation: f64,
}

/// A calibrated chain and its report.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The nominal chain with identified origins and tip.
    pub chain: SerialChain,
    /// How it went.
    pub report: CalibReport,
}

/// Checks the observations against the chain: pairs, lengths, finiteness.
fn check_data(chain: &SerialChain, joints: &[Vec<f64>], poses: &[Se3]) -> Result<(), CalibError> {
    if joints.is_empty() {
        return Err(CalibError::NoObservations);
    }
    if poses.len() != joints.len() {
        return Err(CalibError::WrongLength {
            what: "poses".into(),
            got: poses.len(),
            expected: joints.len(),
        });
    }
    for (s, (q, t)) in joints.iter().zip(poses).enumerate() {
        if q.len() != chain.dof() {
            return Err(CalibError::WrongLength {
                what: format!("joint vector of observation {s}"),
                got: q.len(),
                expected: chain.dof(),
            });
        }
        if let Some((j, &v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CalibError::NonFinite {
                what: format!("joint {} of observation {s}", j + 1),
                value: v,
            });
        }
        if !t.is_finite() {
            let v = t.to_vec12().into_iter().find(|v| !v.is_finite());
            return Err(CalibError::NonFinite {
                what: format!("pose of observation {s}"),
                value: v.unwrap_or(f64::NAN),
            });
        }
    }
    Ok(())
}

/// The pose at `q` and, per parameter group (origins, then the tip), the transform `B` after
/// it: `K = A · exp(ξ) · B` for the group's perturbation `ξ`.
fn pose_and_suffixes(chain: &SerialChain, q: &[f64]) -> (Se3, Vec<Se3>) {
    let joints = chain.joints();
    let n = joints.len();
    let mut after = vec![Se3::identity(); n + 1];
    after[n] = *chain.tool();
    let mut suffix = chain.tip() * chain.tool();
    for i in (0..n).rev() {
        suffix = joints[i].motion(q[i]) * suffix;
        after[i] = suffix;
        suffix = joints[i].origin * suffix;
    }
    (chain.base() * suffix, after)
}

/// The weighted residual of every observation (6 rows each) and, when asked, its Jacobian.
fn linearise(
    chain: &SerialChain,
    joints: &[Vec<f64>],
    poses: &[Se3],
    w: f64,
    with_jacobian: bool,
) -> (DVector<f64>, Option<DMatrix<f64>>) {
    let groups = chain.dof() + 1;
    let mut r = DVector::zeros(6 * joints.len());
    let mut jac = with_jacobian.then(|| DMatrix::zeros(6 * joints.len(), 6 * groups));
    for (s, (q, t)) in joints.iter().zip(poses).enumerate() {
        let (k, after) = pose_and_suffixes(chain, q);
        let e = k.error_tangent(t);
        let weighted = weigh(&e, w);
        r.fixed_rows_mut::<6>(6 * s).copy_from(&weighted);
        if let Some(jac) = jac.as_mut() {
            let jl = Se3::left_jacobian_inverse(&e);
            for (g, b) in after.iter().enumerate() {
                let block = -(jl * b.inverse().adjoint());
                for c in 0..6 {
                    let col = weigh(&block.column(c).into_owned(), w);
                    jac.fixed_view_mut::<6, 1>(6 * s, 6 * g + c).copy_from(&col);
                }
            }
        }
    }
    (r, jac)
}

/// `[w·ω; v]`.
fn weigh(e: &Vector6<f64>, w: f64) -> Vector6<f64> {
    Vector6::new(w * e[0], w * e[1], w * e[2], e[3], e[4], e[5])
}

/// The chain with `step` (6 per origin, then 6 for the tip) composed onto its transforms.
fn apply(chain: &SerialChain, step: &DVector<f64>) -> Result<SerialChain, CalibError> {
    let mut desc = chain.description().clone();
    let twist = |g: usize| Se3::exp(&step.fixed_rows::<6>(6 * g).into_owned());
    let n = desc.joints.len();
    for (g, j) in desc.joints.iter_mut().enumerate() {
        j.origin = j.origin * twist(g);
    }
    desc.tip = desc.tip * twist(n);
    Ok(SerialChain::try_from(desc)?)
}

/// Half the squared norm, non-finite as infinity.
fn cost(r: &DVector<f64>) -> f64 {
    let c = 0.5 * r.norm_squared();
    if c.is_finite() { c } else { f64::INFINITY }
}

/// Identifies the geometric parameters of `nominal` from poses `poses[s]` observed at joint
/// vectors `joints[s]` (module documentation). Returns the calibrated chain — the nominal one
/// with corrected origins and tip; names, axes, limits, base and tool kept — and a report.
///
/// Errors: no observations, unpaired or wrongly sized joint vectors, non-finite values,
/// invalid options, a non-finite residual at the nominal chain.
pub fn calibrate(
    nominal: &SerialChain,
    joints: &[Vec<f64>],
    poses: &[Se3],
    options: &CalibOptions,
) -> Result<Calibration, CalibError> {
    options.validate()?;
    check_data(nominal, joints, poses)?;
    let w = options.orientation_weight;
    let p = 6 * (nominal.dof() + 1);
    let mut chain = nominal.clone();
    let (mut r, _) = linearise(&chain, joints, poses, w, false);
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
        let (_, jac) = linearise(&chain, joints, poses, w, true);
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
            let candidate = apply(&chain, &step)?;
            let (r2, _) = linearise(&candidate, joints, poses, w, false);
            let c2 = cost(&r2);
            if c2 < c {
                chain = candidate;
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
    let n_obs = joints.len() as f64;
    let (mut pos, mut ori) = (0.0, 0.0);
    for s in 0..joints.len() {
        let e = r.fixed_rows::<6>(6 * s);
        ori += (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) / (w * w);
        pos += e[3] * e[3] + e[4] * e[4] + e[5] * e[5];
    }
    Ok(Calibration {
        chain,
        report: CalibReport {
            observations: joints.len(),
            parameters: p,
            identifiable: rank,
            iterations,
            converged,
            rms_position: (pos / n_obs).sqrt(),
            rms_orientation: (ori / n_obs).sqrt(),
        },
    })
}
