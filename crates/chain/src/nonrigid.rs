//! Arms that are not rigid: joints deflected by gravity through their stiffness, and coupled
//! joints (belt or cable drives), as functions of the commanded joint vector.
//!
//! A rigid serial arm's forward kinematics is a product of one-joint transforms; that is what
//! a DH table or a URDF states, and what a decomposition into single-joint blocks can
//! represent exactly. Real arms are not rigid. [`NonRigid`] wraps a [`SerialChain`] and moves
//! it to the *actual* joint vector
//!
//! ```text
//! q_c   = C · q                 coupling: q_c[j] = q[j] + Σ ratio · q[driver]
//! q_act = q_c + K⁻¹ · τ(q_c)     compliance: each joint deflects by its gravity torque
//! K(q)  = chain.fk(q_act)
//! ```
//!
//! where `τ_i(q_c) = a_i · Σ_{k ≥ i} (c_k − o_i) × m_k g` is the gravity torque about joint
//! `i`'s world axis `a_i` through its origin `o_i` from the links it carries (mass `m_k`,
//! centre of mass `c_k`), and `K = diag(k_i)` the joint stiffnesses (a prismatic joint: the
//! force along its axis over a stiffness in N/m). The deflection is the static equilibrium
//! linearised at the undeflected configuration: its own effect on the torque is of second
//! order in the (milliradian) deflection. Both effects make the kinematics a function of
//! several joints at once, so it is no longer a product of one-joint transforms: a coupling
//! inside a block is learned by that block, one across blocks is not, and the gravity
//! torques depend on every joint before and after.
//!
//! The configuration ([`NonRigidEffects`]) is serde data, so studies and users state it in
//! JSON.

use kinedec_lie::{Se3, Vector3};
use nalgebra::{DMatrix, Matrix6xX};
use serde::{Deserialize, Serialize};

use crate::{ChainError, Kinematics, SerialChain};

/// Joint `joint`'s actual angle gains `ratio · q[driver]`: a belt or cable drive through
/// the driver's joint (joints numbered from 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    /// The joint whose actual value changes (index from 0).
    pub joint: usize,
    /// The joint whose commanded value drives it (index from 0, not `joint`).
    pub driver: usize,
    /// Actual `q[joint]` per commanded `q[driver]` (dimensionless for two rotary joints).
    pub ratio: f64,
}

/// The mass of the link a joint moves and its centre of mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkMass {
    /// Mass, kg (≥ 0).
    pub mass: f64,
    /// Centre of mass in the joint's child frame (the frame the joint moves), metres.
    pub com: [f64; 3],
}

/// Joint compliance under gravity: link masses and joint stiffnesses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Compliance {
    /// Gravitational acceleration in the chain's world frame, m/s² (e.g. `[0, 0, −9.81]`).
    pub gravity: [f64; 3],
    /// One link per joint, base first: the link joint `i` moves.
    pub links: Vec<LinkMass>,
    /// Stiffness per joint: N·m/rad for a rotary joint, N/m for a prismatic one; `None` is
    /// a rigid joint (infinite stiffness).
    pub stiffness: Vec<Option<f64>>,
}

impl Compliance {
    /// Standard gravity along `−z` of the world frame, m/s².
    pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

    /// Lumped links: link `i` has mass `mass[i]` at the middle of the segment from joint `i`'s
    /// origin to the next joint's origin (the tip link after the last joint), and joint `i`
    /// the stiffness `stiffness[i]`; gravity [`Compliance::GRAVITY`]. Lengths are checked by
    /// [`NonRigid::new`].
    pub fn lumped(chain: &SerialChain, mass: &[f64], stiffness: &[Option<f64>]) -> Self {
        let joints = chain.joints();
        let links = (0..joints.len())
            .map(|i| {
                let next = joints
                    .get(i + 1)
                    .map_or(*chain.tip().translation(), |j| *j.origin.translation());
                LinkMass {
                    mass: mass.get(i).copied().unwrap_or(f64::NAN),
                    com: (next * 0.5).into(),
                }
            })
            .collect();
        Compliance {
            gravity: Self::GRAVITY,
            links,
            stiffness: stiffness.to_vec(),
        }
    }
}

/// The non-rigid effects of an arm; the default is none (a rigid arm).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NonRigidEffects {
    /// Coupled joints, applied to the commanded vector (not chained).
    #[serde(default)]
    pub couplings: Vec<Coupling>,
    /// Compliance under gravity, evaluated at the coupled configuration.
    #[serde(default)]
    pub compliance: Option<Compliance>,
}

/// A serial chain whose joints move to the actual joint vector of [`NonRigidEffects`] (module
/// documentation); a [`Kinematics`] model, so `Simulated<NonRigid>` is a robot.
///
/// ```
/// use kinedec_chain::{ChainJoint, Compliance, JointType, Kinematics, NonRigid, NonRigidEffects,
///     SerialChain, xyz_rpy};
/// use kinedec_lie::{Se3, Vector3};
/// // One horizontal link of 0.5 m about y, 2 kg at its end, 1000 N·m/rad.
/// let j = ChainJoint::new("j", JointType::Revolute, Se3::identity(), Vector3::y());
/// let chain = SerialChain::new("beam", vec![j], xyz_rpy([0.5, 0.0, 0.0], [0.0; 3]))?;
/// let mut compliance = Compliance::lumped(&chain, &[2.0], &[Some(1000.0)]);
/// compliance.links[0].com = [0.5, 0.0, 0.0];
/// let arm = NonRigid::new(chain, NonRigidEffects { couplings: vec![], compliance: Some(compliance) })?;
/// // The joint sags by m·g·L / k = 2 · 9.81 · 0.5 / 1000 rad.
/// assert!((arm.actual_joints(&[0.0])?[0] - 9.81e-3).abs() < 1e-15);
/// # Ok::<(), kinedec_chain::ChainError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "NonRigidDescription", into = "NonRigidDescription")]
pub struct NonRigid {
    chain: SerialChain,
    effects: NonRigidEffects,
}

/// The JSON form of a [`NonRigid`] arm: the chain and its effects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NonRigidDescription {
    /// The rigid chain.
    pub chain: SerialChain,
    /// What makes it non-rigid.
    pub effects: NonRigidEffects,
}

impl TryFrom<NonRigidDescription> for NonRigid {
    type Error = ChainError;
    fn try_from(d: NonRigidDescription) -> Result<Self, ChainError> {
        NonRigid::new(d.chain, d.effects)
    }
}

impl From<NonRigid> for NonRigidDescription {
    fn from(n: NonRigid) -> Self {
        NonRigidDescription {
            chain: n.chain,
            effects: n.effects,
        }
    }
}

fn check_number(field: String, v: f64) -> Result<(), ChainError> {
    if v.is_finite() && v.abs() <= SerialChain::MAX_MAGNITUDE {
        Ok(())
    } else {
        Err(ChainError::invalid(
            field,
            format!(
                "{v} must be a finite number within ±{:e}",
                SerialChain::MAX_MAGNITUDE
            ),
        ))
    }
}

impl NonRigid {
    /// The chain with `effects`, validated: coupled and driving joints exist and differ,
    /// ratios finite; one link and one stiffness per joint, masses finite and ≥ 0, centres
    /// of mass and gravity finite, stiffnesses positive (or `None`).
    pub fn new(chain: SerialChain, effects: NonRigidEffects) -> Result<Self, ChainError> {
        let n = chain.dof();
        for (i, c) in effects.couplings.iter().enumerate() {
            let field = |what: &str| format!("couplings[{i}].{what}");
            for (what, j) in [("joint", c.joint), ("driver", c.driver)] {
                if j >= n {
                    return Err(ChainError::invalid(
                        field(what),
                        format!("joint index {j} (from 0) is beyond the chain's {n} joints"),
                    ));
                }
            }
            if c.joint == c.driver {
                return Err(ChainError::invalid(
                    field("driver"),
                    format!("joint {} cannot drive itself", c.joint),
                ));
            }
            check_number(field("ratio"), c.ratio)?;
        }
        if let Some(comp) = &effects.compliance {
            for (what, len) in [
                ("compliance.links", comp.links.len()),
                ("compliance.stiffness", comp.stiffness.len()),
            ] {
                if len != n {
                    return Err(ChainError::invalid(
                        what,
                        format!("{len} entries for a chain of {n} joints (one per joint)"),
                    ));
                }
            }
            for (k, &g) in comp.gravity.iter().enumerate() {
                check_number(format!("compliance.gravity[{k}]"), g)?;
            }
            for (i, l) in comp.links.iter().enumerate() {
                check_number(format!("compliance.links[{i}].mass"), l.mass)?;
                if l.mass < 0.0 {
                    return Err(ChainError::invalid(
                        format!("compliance.links[{i}].mass"),
                        format!("{} kg is negative", l.mass),
                    ));
                }
                for (k, &c) in l.com.iter().enumerate() {
                    check_number(format!("compliance.links[{i}].com[{k}]"), c)?;
                }
            }
            for (i, s) in comp.stiffness.iter().enumerate() {
                if let Some(k) = *s
                    && (k.is_nan() || k <= 0.0)
                {
                    return Err(ChainError::invalid(
                        format!("compliance.stiffness[{i}]"),
                        format!("{k} must be positive (null for a rigid joint)"),
                    ));
                }
            }
        }
        Ok(NonRigid { chain, effects })
    }

    /// The rigid chain (the nominal kinematics the effects act on).
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }

    /// The effects.
    pub fn effects(&self) -> &NonRigidEffects {
        &self.effects
    }

    fn with_chain(&self, chain: SerialChain) -> Self {
        NonRigid {
            chain,
            effects: self.effects.clone(),
        }
    }

    /// `C · q`: the commanded vector with the couplings applied.
    fn coupled(&self, q: &[f64]) -> Vec<f64> {
        let mut qc = q.to_vec();
        for c in &self.effects.couplings {
            qc[c.joint] += c.ratio * q[c.driver];
        }
        qc
    }

    /// World axis and origin of each joint, and each link's centre of mass and gravity force,
    /// at `qc`.
    fn statics(&self, comp: &Compliance, qc: &[f64]) -> Statics {
        let g = Vector3::from(comp.gravity);
        let mut t = *self.chain.base();
        let mut s = Statics::default();
        for ((j, &qi), l) in self.chain.joints().iter().zip(qc).zip(&comp.links) {
            t = t * j.origin * j.motion(qi);
            s.axis.push(t.rotation() * j.axis);
            s.origin.push(*t.translation());
            s.com.push(t.transform_point(&Vector3::from(l.com)));
            s.force.push(g * l.mass);
            s.rotary.push(j.kind.is_rotary());
        }
        s
    }

    /// Gravity torque (N·m; a force in N for a prismatic joint) about each joint's axis at the
    /// coupled configuration of `q`, all zeros without compliance. `q` is checked.
    pub fn gravity_torques(&self, q: &[f64]) -> Result<Vec<f64>, ChainError> {
        self.chain.check_joint_vector(q)?;
        let qc = self.coupled(q);
        Ok(match &self.effects.compliance {
            Some(comp) => self.statics(comp, &qc).torques(),
            None => vec![0.0; q.len()],
        })
    }

    /// The actual joint vector the chain moves to for commanded `q` (module documentation);
    /// `q` is checked for length and finiteness.
    pub fn actual_joints(&self, q: &[f64]) -> Result<Vec<f64>, ChainError> {
        self.chain.check_joint_vector(q)?;
        Ok(self.actual_unchecked(q))
    }

    fn actual_unchecked(&self, q: &[f64]) -> Vec<f64> {
        let mut qa = self.coupled(q);
        if let Some(comp) = &self.effects.compliance {
            let tau = self.statics(comp, &qa).torques();
            for ((x, t), k) in qa.iter_mut().zip(tau).zip(&comp.stiffness) {
                if let Some(k) = k {
                    *x += t / k;
                }
            }
        }
        qa
    }

    /// `∂q_act/∂q`, n × n: `(I + K⁻¹ ∂τ/∂q_c) · C`, analytic.
    pub fn actual_jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>, ChainError> {
        self.chain.check_joint_vector(q)?;
        let n = q.len();
        let mut c = DMatrix::<f64>::identity(n, n);
        for cp in &self.effects.couplings {
            c[(cp.joint, cp.driver)] += cp.ratio;
        }
        let Some(comp) = &self.effects.compliance else {
            return Ok(c);
        };
        let qc = self.coupled(q);
        let mut d = self.statics(comp, &qc).torque_jacobian();
        for (i, k) in comp.stiffness.iter().enumerate() {
            let inv = k.map_or(0.0, |k| 1.0 / k);
            for j in 0..n {
                d[(i, j)] *= inv;
            }
            d[(i, i)] += 1.0;
        }
        Ok(d * c)
    }
}

/// The world quantities the gravity torques are made of, per joint.
#[derive(Debug, Default)]
struct Statics {
    axis: Vec<Vector3<f64>>,
    origin: Vec<Vector3<f64>>,
    com: Vec<Vector3<f64>>,
    force: Vec<Vector3<f64>>,
    rotary: Vec<bool>,
}

impl Statics {
    /// `τ_i = a_i · Σ_{k≥i} (c_k − o_i) × f_k` (rotary), `a_i · Σ_{k≥i} f_k` (prismatic).
    fn torques(&self) -> Vec<f64> {
        let n = self.axis.len();
        (0..n)
            .map(|i| {
                let a = self.axis[i];
                (i..n)
                    .map(|k| {
                        if self.rotary[i] {
                            a.dot(&(self.com[k] - self.origin[i]).cross(&self.force[k]))
                        } else {
                            a.dot(&self.force[k])
                        }
                    })
                    .sum()
            })
            .collect()
    }

    /// `∂τ_i/∂q_j`: a rotary joint `j` turns everything after it about `a_j` through `o_j`
    /// (`ȧ = a_j × a`, `ċ = a_j × (c − o_j)`), a prismatic one shifts it along `a_j`; gravity
    /// forces stay fixed in the world.
    fn torque_jacobian(&self) -> DMatrix<f64> {
        let n = self.axis.len();
        let mut d = DMatrix::zeros(n, n);
        for i in 0..n {
            let ai = self.axis[i];
            for j in 0..n {
                let aj = self.axis[j];
                let mut sum = 0.0;
                for k in i.max(j)..n {
                    let f = self.force[k];
                    let r = self.com[k] - self.origin[i];
                    sum += match (self.rotary[i], self.rotary[j], j <= i) {
                        // Joint j before i: a_i and r_ik turn together.
                        (true, true, true) => {
                            aj.cross(&ai).dot(&r.cross(&f)) + ai.dot(&aj.cross(&r).cross(&f))
                        }
                        (false, true, true) => aj.cross(&ai).dot(&f),
                        (_, false, true) => 0.0,
                        // Joint j after i: only the centres of mass beyond j move.
                        (true, true, false) => {
                            ai.dot(&aj.cross(&(self.com[k] - self.origin[j])).cross(&f))
                        }
                        (true, false, false) => ai.dot(&aj.cross(&f)),
                        (false, _, false) => 0.0,
                    };
                }
                d[(i, j)] = sum;
            }
        }
        d
    }
}

impl Kinematics for NonRigid {
    type Error = ChainError;

    fn name(&self) -> &str {
        self.chain.name()
    }

    fn dof(&self) -> usize {
        self.chain.dof()
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        self.chain.limits()
    }

    fn fk(&self, q: &[f64]) -> Result<Se3, ChainError> {
        self.chain.fk(&self.actual_joints(q)?)
    }

    fn fk_unchecked(&self, q: &[f64]) -> Se3 {
        self.chain.fk_unchecked(&self.actual_unchecked(q))
    }

    fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), ChainError> {
        let dof = self.dof();
        crate::chain::check_batch_shape(qs.len(), dof, out.len())?;
        let mut actual = Vec::with_capacity(qs.len());
        for q in qs.chunks_exact(dof) {
            actual.extend(self.actual_joints(q)?);
        }
        self.chain.fk_batch(&actual, out)
    }

    fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, ChainError> {
        let qa = self.actual_joints(q)?;
        let j = self.chain.jacobian(&qa)?;
        let d = self.actual_jacobian(q)?;
        Ok(j * d)
    }

    fn with_tool(&self, flange_t: &Se3) -> Result<Self, ChainError> {
        Ok(self.with_chain(self.chain.with_tool(flange_t)?))
    }

    fn with_base(&self, world_t: &Se3) -> Result<Self, ChainError> {
        Ok(self.with_chain(self.chain.with_base(world_t)?))
    }

    fn with_encoder_offsets(&self, delta: &[f64]) -> Result<Self, ChainError> {
        Ok(self.with_chain(self.chain.with_encoder_offsets(delta)?))
    }

    fn with_tool_extension(&self, extra_len: f64) -> Result<Self, ChainError> {
        Ok(self.with_chain(self.chain.with_tool_extension(extra_len)?))
    }
}
