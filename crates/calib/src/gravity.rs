//! The gravity-compliance term of a calibration: joint `i` deflects by `c_i · τ_i(q)`, its
//! gravity torque times a fitted compliance.
//!
//! The torque is `kinedec-chain`'s model of joint compliance ([`kinedec_chain::NonRigid`]:
//! `τ_i = a_i · Σ_{k ≥ i} (c_k − o_i) × m_k g` from lumped link masses), evaluated on the
//! nominal chain: what the calibration fits is one compliance per chosen joint, in rad per N·m.
//! Only the mass *distribution* matters (a common scale of the masses is absorbed by the
//! compliances), so published link masses of the arm are good enough; gravity points along
//! `−z` of the chain's world (base) frame, as it does for an arm standing on the floor.

use kinedec_chain::{Compliance, NonRigid, NonRigidEffects, SerialChain};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::CalibError;

/// Which joints get a gravity-compliance term, and the link masses the torques come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityTerm {
    /// Joints (from 0) that deflect under gravity, e.g. `[1, 2, 3]` for a UR's shoulder,
    /// elbow and first wrist joint.
    pub joints: Vec<usize>,
    /// One mass per link, kg, lumped at the middle of the link
    /// ([`kinedec_chain::Compliance::lumped`]).
    pub masses: Vec<f64>,
}

impl GravityTerm {
    /// Universal Robots' published link masses of the UR10 (kg), base to flange.
    pub const UR10_MASSES: [f64; 6] = [7.1, 12.7, 4.27, 2.0, 2.0, 0.365];
}

/// A fitted gravity-compliance term: the torque model of the nominal chain and one compliance
/// per chosen joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityCompliance {
    /// The nominal chain with the lumped link masses and unit stiffness on the chosen joints
    /// (so its deflection is the gravity torque itself).
    torques: NonRigid,
    /// The chosen joints, from 0, increasing.
    joints: Vec<usize>,
    /// Fitted compliance per chosen joint, rad per N·m (m per N for a prismatic joint).
    compliance: Vec<f64>,
}

impl GravityCompliance {
    /// The term of `term` on `nominal`, every compliance 0 (a rigid start). Errors name a
    /// joint beyond the chain, a repeated joint, or masses of the wrong count or sign.
    pub fn new(nominal: &SerialChain, term: &GravityTerm) -> Result<Self, CalibError> {
        let n = nominal.dof();
        let mut joints = term.joints.clone();
        joints.sort_unstable();
        for w in joints.windows(2) {
            if w[0] == w[1] {
                return Err(CalibError::BadGravityTerm(format!(
                    "joint {} is named twice",
                    w[0]
                )));
            }
        }
        if let Some(&j) = joints.iter().find(|&&j| j >= n) {
            return Err(CalibError::BadGravityTerm(format!(
                "joint {j} (from 0) is beyond the chain's {n} joints"
            )));
        }
        if joints.is_empty() {
            return Err(CalibError::BadGravityTerm("no joint chosen".into()));
        }
        if term.masses.len() != n {
            return Err(CalibError::BadGravityTerm(format!(
                "{} masses for a chain of {n} joints (one per link)",
                term.masses.len()
            )));
        }
        let stiffness: Vec<Option<f64>> =
            (0..n).map(|i| joints.contains(&i).then_some(1.0)).collect();
        let compliance = Compliance::lumped(nominal, &term.masses, &stiffness);
        let torques = NonRigid::new(
            nominal.clone(),
            NonRigidEffects {
                couplings: vec![],
                compliance: Some(compliance),
            },
        )
        .map_err(|e| CalibError::BadGravityTerm(e.to_string()))?;
        Ok(GravityCompliance {
            compliance: vec![0.0; joints.len()],
            joints,
            torques,
        })
    }

    /// The chosen joints, from 0, increasing.
    pub fn joints(&self) -> &[usize] {
        &self.joints
    }

    /// The fitted compliance per chosen joint, rad per N·m.
    pub fn compliance(&self) -> &[f64] {
        &self.compliance
    }

    pub(crate) fn set_compliance(&mut self, c: Vec<f64>) {
        self.compliance = c;
    }

    /// The gravity torque about each chosen joint at commanded `q`, N·m.
    pub fn torques(&self, q: &[f64]) -> Result<Vec<f64>, CalibError> {
        let tau = self.torques.gravity_torques(q)?;
        Ok(self.joints.iter().map(|&j| tau[j]).collect())
    }

    /// The joint vector the arm reaches for commanded `q`: `q_i + c_i · τ_i(q)`.
    pub fn actual_joints(&self, q: &[f64]) -> Result<Vec<f64>, CalibError> {
        let tau = self.torques(q)?;
        let mut qa = q.to_vec();
        for ((&j, c), t) in self.joints.iter().zip(&self.compliance).zip(tau) {
            qa[j] += c * t;
        }
        Ok(qa)
    }

    /// `∂q_act/∂q`, n × n: `I + diag(c) · ∂τ/∂q`.
    pub fn actual_jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>, CalibError> {
        // With unit stiffness on the chosen joints the model's own Jacobian is I + ∂τ/∂q on
        // their rows.
        let mut d = self.torques.actual_jacobian(q)?;
        let n = q.len();
        for i in 0..n {
            let c = self
                .joints
                .iter()
                .position(|&j| j == i)
                .map_or(0.0, |k| self.compliance[k]);
            for j in 0..n {
                let delta = if i == j { 1.0 } else { 0.0 };
                d[(i, j)] = delta + c * (d[(i, j)] - delta);
            }
        }
        Ok(d)
    }
}
