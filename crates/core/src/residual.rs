//! A global model with a local residual correction: [`Corrected`].
//!
//! A global model of the kinematics — a learned [`Decomposed`] product, a calibrated chain —
//! is right on average over the whole workspace; what it leaves is local (a gear's
//! eccentricity, a cable's pull in one posture, the tracker's own systematic error). A
//! regression of those residuals on the joints, fitted after the global model, takes them up.
//! The composition is
//!
//! ```text
//! position:  p(q) = p_g(q) + r(q)                      (Correction::Position, r ∈ R³)
//! pose:      R(q) = exp([ω(q)]×) · R_g(q),  p(q) = p_g(q) + v(q)   (Correction::Pose, r = [ω; v])
//! ```
//!
//! both in the global model's output frame. Its Jacobian is exact when the residual model's is:
//! `ω = exp(ω_r) · ω_g + J_l(ω_r) · ∂ω_r/∂q` (`J_l` the left Jacobian of SO(3)) and
//! `v = v_g + ∂v_r/∂q`, so inverse kinematics ([`crate::solve_ik`]'s Newton steps need only a
//! pose and a Jacobian) runs on the corrected model as on any other.
//!
//! The core sees the residual learner only through [`ResidualModel`] (vectors in, vectors out)
//! and the global model through [`GlobalModel`].

use kinedec_lie::{Se3, Vector3, so3};
use nalgebra::Matrix6xX;
use serde::{Deserialize, Serialize};

use crate::{CoreError, Decomposed, PoseJacobian, PoseModel, Result};

/// A regression `R^k → R^m` fitted to residuals: the learner side of [`Corrected`].
pub trait ResidualModel: Send + Sync {
    /// Inputs `k`.
    fn inputs(&self) -> usize;
    /// Outputs `m`.
    fn outputs(&self) -> usize;
    /// The prediction at `x` (`x.len() == inputs()`), `m` entries.
    fn predict(&self, x: &[f64]) -> Result<Vec<f64>>;
    /// `∂prediction/∂x`, `m × k` row-major (entry `(o, i)` at `o·k + i`).
    fn jacobian(&self, x: &[f64]) -> Result<Vec<f64>>;
}

/// A model of the end-effector pose over the whole joint space, the part [`Corrected`]
/// corrects.
pub trait GlobalModel: Send + Sync {
    /// Joints.
    fn dof(&self) -> usize;
    /// The pose at `q`.
    fn pose(&self, q: &[f64]) -> Result<Se3>;
    /// The pose and its geometric Jacobian (rows `[ω; v]`, output frame) at `q`.
    fn pose_jacobian(&self, q: &[f64]) -> Result<PoseJacobian>;
}

impl<M: PoseModel> GlobalModel for Decomposed<M> {
    fn dof(&self) -> usize {
        Decomposed::dof(self)
    }

    fn pose(&self, q: &[f64]) -> Result<Se3> {
        self.predict(q)
    }

    fn pose_jacobian(&self, q: &[f64]) -> Result<PoseJacobian> {
        self.jacobian(q)
    }
}

/// What the residual corrects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Correction {
    /// The position: the residual model has 3 outputs (metres).
    Position,
    /// Orientation and position: 6 outputs `[ω; v]` (a rotation vector, radians, applied on
    /// the left, then metres).
    Pose,
}

impl Correction {
    /// Outputs the residual model must have.
    pub fn outputs(self) -> usize {
        match self {
            Correction::Position => 3,
            Correction::Pose => 6,
        }
    }
}

/// A global model plus a residual correction of its output (module documentation); saved and
/// loaded with serde like its parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Corrected<G, R> {
    /// The global model.
    pub global: G,
    /// The residual model, a function of the joints.
    pub residual: R,
    /// What it corrects.
    pub correction: Correction,
}

impl<G: GlobalModel, R: ResidualModel> Corrected<G, R> {
    /// The composition, checking that the residual model takes the joints and has the outputs
    /// `correction` needs.
    pub fn new(global: G, residual: R, correction: Correction) -> Result<Self> {
        if residual.inputs() != global.dof() {
            return Err(CoreError::InvalidModel(format!(
                "the residual model takes {} inputs, the global model has {} joints",
                residual.inputs(),
                global.dof()
            )));
        }
        if residual.outputs() != correction.outputs() {
            return Err(CoreError::InvalidModel(format!(
                "a {correction:?} correction needs {} residual outputs, the model has {}",
                correction.outputs(),
                residual.outputs()
            )));
        }
        Ok(Corrected {
            global,
            residual,
            correction,
        })
    }

    /// Joints.
    pub fn dof(&self) -> usize {
        self.global.dof()
    }

    /// The corrected pose at `q` (with [`Correction::Position`] its orientation is the global
    /// model's).
    pub fn predict(&self, q: &[f64]) -> Result<Se3> {
        let g = self.global.pose(q)?;
        let r = self.residual.predict(q)?;
        self.apply(&g, &r)
    }

    /// The corrected position at `q`.
    pub fn position(&self, q: &[f64]) -> Result<Vector3<f64>> {
        Ok(*self.predict(q)?.translation())
    }

    fn apply(&self, g: &Se3, r: &[f64]) -> Result<Se3> {
        let pose = match self.correction {
            Correction::Position => Se3::from_parts_unchecked(
                *g.rotation(),
                g.translation() + Vector3::new(r[0], r[1], r[2]),
            ),
            Correction::Pose => {
                let w = Vector3::new(r[0], r[1], r[2]);
                Se3::from_parts_unchecked(
                    so3::exp(&w) * g.rotation(),
                    g.translation() + Vector3::new(r[3], r[4], r[5]),
                )
            }
        };
        if pose.is_finite() {
            Ok(pose)
        } else {
            Err(CoreError::InvalidModel(
                "the corrected pose is not finite".into(),
            ))
        }
    }

    /// The corrected pose and its geometric Jacobian (module documentation).
    pub fn jacobian(&self, q: &[f64]) -> Result<PoseJacobian> {
        let g = self.global.pose_jacobian(q)?;
        let r = self.residual.predict(q)?;
        let dr = self.residual.jacobian(q)?;
        let n = self.dof();
        let pose = self.apply(&g.pose, &r)?;
        let mut jac = Matrix6xX::zeros(n);
        let (rot, jl) = match self.correction {
            Correction::Position => (None, None),
            Correction::Pose => {
                let w = Vector3::new(r[0], r[1], r[2]);
                (Some(so3::exp(&w)), Some(so3::left_jacobian(&w)))
            }
        };
        let v_row = match self.correction {
            Correction::Position => 0,
            Correction::Pose => 3,
        };
        for c in 0..n {
            let wg = Vector3::new(g.jacobian[(0, c)], g.jacobian[(1, c)], g.jacobian[(2, c)]);
            let vg = Vector3::new(g.jacobian[(3, c)], g.jacobian[(4, c)], g.jacobian[(5, c)]);
            let dv = Vector3::new(
                dr[v_row * n + c],
                dr[(v_row + 1) * n + c],
                dr[(v_row + 2) * n + c],
            );
            let w = match (rot, jl) {
                (Some(rot), Some(jl)) => {
                    let dw = Vector3::new(dr[c], dr[n + c], dr[2 * n + c]);
                    rot * wg + jl * dw
                }
                _ => wg,
            };
            jac.fixed_view_mut::<3, 1>(0, c).copy_from(&w);
            jac.fixed_view_mut::<3, 1>(3, c).copy_from(&(vg + dv));
        }
        Ok(PoseJacobian {
            pose,
            jacobian: jac,
        })
    }
}

impl<G: GlobalModel, R: ResidualModel> GlobalModel for Corrected<G, R> {
    fn dof(&self) -> usize {
        Corrected::dof(self)
    }

    fn pose(&self, q: &[f64]) -> Result<Se3> {
        self.predict(q)
    }

    fn pose_jacobian(&self, q: &[f64]) -> Result<PoseJacobian> {
        self.jacobian(q)
    }
}

/// The position residuals `y_s − p_g(q_s)` of `global` against measured positions, the
/// training targets of a [`Correction::Position`] residual model.
pub fn position_residuals<G: GlobalModel>(
    global: &G,
    joints: &[Vec<f64>],
    measured: &[Vector3<f64>],
) -> Result<Vec<Vec<f64>>> {
    if joints.len() != measured.len() {
        return Err(CoreError::WrongLength {
            what: "measured positions".into(),
            got: measured.len(),
            expected: joints.len(),
        });
    }
    joints
        .iter()
        .zip(measured)
        .enumerate()
        .map(|(s, (q, y))| {
            let p = global.pose(q).map_err(|e| e.at_sample(s))?;
            let d = y - p.translation();
            if d.iter().all(|v| v.is_finite()) {
                Ok(vec![d.x, d.y, d.z])
            } else {
                Err(CoreError::InvalidModel(format!(
                    "sample {s}: a non-finite residual"
                )))
            }
        })
        .collect()
}
