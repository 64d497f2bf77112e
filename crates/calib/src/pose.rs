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
//! The damped, rank-truncated Levenberg–Marquardt iteration of the crate (its `lm` module),
//! started at the nominal chain.

use kinedec_chain::SerialChain;
use kinedec_lie::{Se3, Vector6};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::CalibError;
use crate::lm::{CalibOptions, Problem, solve};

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
pub(crate) fn pose_and_suffixes(chain: &SerialChain, q: &[f64]) -> (Se3, Vec<Se3>) {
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

/// The chain with `step` (6 per origin, then 6 for the tip, at least `6·(n + 1)` entries)
/// composed onto its transforms.
pub(crate) fn apply(chain: &SerialChain, step: &[f64]) -> Result<SerialChain, CalibError> {
    let mut desc = chain.description().clone();
    let twist = |g: usize| Se3::exp(&Vector6::from_column_slice(&step[6 * g..6 * g + 6]));
    let n = desc.joints.len();
    for (g, j) in desc.joints.iter_mut().enumerate() {
        j.origin = j.origin * twist(g);
    }
    desc.tip = desc.tip * twist(n);
    Ok(SerialChain::try_from(desc)?)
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
    let problem = PoseProblem {
        joints,
        poses,
        w,
        groups: nominal.dof() + 1,
    };
    let solution = solve(&problem, nominal.clone(), options)?;
    let r = &solution.residual;
    let n_obs = joints.len() as f64;
    let (mut pos, mut ori) = (0.0, 0.0);
    for s in 0..joints.len() {
        let e = r.fixed_rows::<6>(6 * s);
        ori += (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) / (w * w);
        pos += e[3] * e[3] + e[4] * e[4] + e[5] * e[5];
    }
    Ok(Calibration {
        chain: solution.state,
        report: CalibReport {
            observations: joints.len(),
            parameters: problem.parameters(),
            identifiable: solution.rank,
            iterations: solution.iterations,
            converged: solution.converged,
            rms_position: (pos / n_obs).sqrt(),
            rms_orientation: (ori / n_obs).sqrt(),
        },
    })
}

/// Pose twists of a chain whose origins and tip move.
struct PoseProblem<'a> {
    joints: &'a [Vec<f64>],
    poses: &'a [Se3],
    w: f64,
    groups: usize,
}

impl Problem for PoseProblem<'_> {
    type State = SerialChain;

    fn parameters(&self) -> usize {
        6 * self.groups
    }

    fn linearise(
        &self,
        chain: &SerialChain,
        with_jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), CalibError> {
        Ok(linearise(
            chain,
            self.joints,
            self.poses,
            self.w,
            with_jacobian,
        ))
    }

    fn apply(&self, chain: &SerialChain, step: &DVector<f64>) -> Result<SerialChain, CalibError> {
        apply(chain, step.as_slice())
    }
}
