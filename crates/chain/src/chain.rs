//! [`SerialChain`]: a validated general serial chain with base, tip and tool transforms; FK,
//! batches, the geometric Jacobian, sampling, and its JSON form.

use kinedec_lie::{Se3, Vector3};
use nalgebra::Matrix6xX;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::ChainError;
use crate::joint::{ChainJoint, JointType, rows};
use crate::kernel::Kernel;
/// Axes shorter than this are treated as zero.
const MIN_AXIS_NORM: f64 = 1e-9;

/// A serial chain of fixed transforms and one-variable joints, with base and tool.
///
/// The end-effector pose is
/// `world_T_ee = base · O1·M1(q1 + o1) ⋯ On·Mn(qn + on) · tip · tool`, where `Oi` is joint
/// `i`'s [`ChainJoint::origin`], `Mi` its rotation about / translation along its unit axis,
/// `oi` its offset, `tip` the fixed transform from the last joint frame to the tip link (URDF
/// fixed joints after the last moving one) and `tool` a user transform after the tip
/// (identity unless a deformation adds one). `base` maps the chain's base link into the world
/// (identity for a chain loaded from URDF: poses are *tip in base link*).
///
/// A `SerialChain` is immutable and always valid: at least one joint, rigid transforms with
/// translations, offsets and finite limits within ±[`SerialChain::MAX_MAGNITUDE`], unit axes,
/// ordered limits, no limits on continuous joints. Forward kinematics
/// accepts joint values outside the limits (limits are enforced by [`crate::Simulated`]).
///
/// ```
/// use kinedec_chain::{ChainJoint, JointType, SerialChain, xyz_rpy};
/// use kinedec_lie::{Se3, Vector3};
/// // A planar 2R arm with unit links, the second axis given as −z.
/// let joints = vec![
///     ChainJoint::new("j1", JointType::Revolute, Se3::identity(), Vector3::z()),
///     ChainJoint::new("j2", JointType::Continuous, xyz_rpy([1.0, 0.0, 0.0], [0.0; 3]), -Vector3::z()),
/// ];
/// let arm = SerialChain::new("planar-2r", joints, xyz_rpy([1.0, 0.0, 0.0], [0.0; 3]))?;
/// let pose = arm.fk(&[std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2])?;
/// assert!((pose.translation() - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
/// # Ok::<(), kinedec_chain::ChainError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ChainDescription", into = "ChainDescription")]
pub struct SerialChain {
    desc: ChainDescription,
    kernel: Kernel,
}

/// The data of a [`SerialChain`], as it is written to and read from JSON.
///
/// Poses are row-major 4×4 arrays, axes 3-arrays, limits `[lower, upper]` or `null`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainDescription {
    /// Free text, e.g. the URDF robot name.
    pub name: String,
    /// Name of the base frame (the URDF base link).
    pub base_link: String,
    /// Name of the tip frame (the URDF tip link).
    pub tip_link: String,
    /// `world_T_base_link`.
    #[serde(with = "rows")]
    pub base: Se3,
    /// The moving joints, base first.
    pub joints: Vec<ChainJoint>,
    /// `last_joint_T_tip_link`.
    #[serde(with = "rows")]
    pub tip: Se3,
    /// `tip_link_T_ee`.
    #[serde(with = "rows")]
    pub tool: Se3,
}

fn check_rigid(field: String, t: &Se3) -> Result<(), ChainError> {
    Se3::from_homogeneous(&t.to_homogeneous())
        .map(|_| ())
        .map_err(|e| ChainError::invalid(field, e.to_string()))
}

fn check_finite(field: String, value: f64) -> Result<(), ChainError> {
    if !value.is_finite() {
        return Err(ChainError::invalid(
            field,
            format!("{value} is not a finite number"),
        ));
    }
    if value.abs() > SerialChain::MAX_MAGNITUDE {
        return Err(ChainError::invalid(
            field,
            format!(
                "{value:e} is too large: lengths, offsets and limits must lie within ±{:e} \
                 (metres or radians), so that poses and their errors stay finite",
                SerialChain::MAX_MAGNITUDE
            ),
        ));
    }
    Ok(())
}

/// A rigid transform whose translation lies within ±[`SerialChain::MAX_MAGNITUDE`].
fn check_transform(field: String, t: &Se3) -> Result<(), ChainError> {
    for (k, &v) in t.translation().iter().enumerate() {
        check_finite(format!("{field}.translation[{k}]"), v)?;
    }
    check_rigid(field, t)
}

impl TryFrom<ChainDescription> for SerialChain {
    type Error = ChainError;

    /// Validates the description and normalises the axes (see [`SerialChain`]).
    fn try_from(mut desc: ChainDescription) -> Result<Self, ChainError> {
        if desc.joints.is_empty() {
            return Err(ChainError::invalid(
                "joints",
                "the chain is empty; a chain needs at least one moving joint",
            ));
        }
        check_transform("base".into(), &desc.base)?;
        check_transform("tip".into(), &desc.tip)?;
        check_transform("tool".into(), &desc.tool)?;
        for (i, j) in desc.joints.iter_mut().enumerate() {
            let field = |what: &str| format!("joints[{i}] (`{}`).{what}", j.name);
            check_transform(field("origin"), &j.origin)?;
            check_finite(field("offset"), j.offset)?;
            if let Some((lower, upper)) = j.limits {
                for (what, v) in [("limits[0]", lower), ("limits[1]", upper)] {
                    if !v.is_infinite() && !v.is_nan() {
                        check_finite(field(what), v)?;
                    }
                }
            }
            let norm = j.axis.norm();
            if !(norm.is_finite() && norm > MIN_AXIS_NORM) {
                return Err(ChainError::invalid(
                    format!("joints[{i}].axis"),
                    format!(
                        "joint `{}` has axis {:?}; a moving joint needs a finite non-zero direction",
                        j.name,
                        [j.axis.x, j.axis.y, j.axis.z]
                    ),
                ));
            }
            j.axis /= norm;
            match (j.kind, j.limits) {
                (JointType::Continuous, Some(_)) => {
                    return Err(ChainError::invalid(
                        format!("joints[{i}].limits"),
                        format!("continuous joint `{}` cannot have limits", j.name),
                    ));
                }
                (_, Some((lower, upper))) if lower.is_nan() || upper.is_nan() || lower > upper => {
                    return Err(ChainError::InvalidLimits {
                        joint: j.name.clone(),
                        lower,
                        upper,
                    });
                }
                _ => {}
            }
        }
        let kernel = Kernel::new(&desc.base, &desc.joints, &desc.tip, &desc.tool);
        Ok(SerialChain { desc, kernel })
    }
}

impl From<SerialChain> for ChainDescription {
    fn from(chain: SerialChain) -> Self {
        chain.desc
    }
}

impl SerialChain {
    /// The largest magnitude of a translation coordinate, offset or finite limit (metres or
    /// radians), as `kinedec_dh::DhRobot::MAX_MAGNITUDE`: far beyond any robot, and small
    /// enough that sums and squares in FK and in error statistics cannot overflow.
    pub const MAX_MAGNITUDE: f64 = 1e9;

    /// A chain from its joints and tip transform, with identity base and tool, frames named
    /// `base` and `tip`; validated as described on [`SerialChain`].
    pub fn new(
        name: impl Into<String>,
        joints: Vec<ChainJoint>,
        tip: Se3,
    ) -> Result<Self, ChainError> {
        SerialChain::try_from(ChainDescription {
            name: name.into(),
            base_link: "base".into(),
            tip_link: "tip".into(),
            base: Se3::identity(),
            joints,
            tip,
            tool: Se3::identity(),
        })
    }

    /// The chain's data (a copy can be edited and turned back into a chain with
    /// `SerialChain::try_from`).
    pub fn description(&self) -> &ChainDescription {
        &self.desc
    }

    /// The same chain with its base and tip frames named (URDF link names).
    pub fn with_frame_names(&self, base_link: &str, tip_link: &str) -> Self {
        let mut out = self.clone();
        out.desc.base_link = base_link.into();
        out.desc.tip_link = tip_link.into();
        out
    }

    /// The same chain under another name.
    pub fn renamed(&self, name: impl Into<String>) -> Self {
        let mut out = self.clone();
        out.desc.name = name.into();
        out
    }

    /// The chain's name.
    pub fn name(&self) -> &str {
        &self.desc.name
    }

    /// The moving joints, base first (axes normalised).
    pub fn joints(&self) -> &[ChainJoint] {
        &self.desc.joints
    }

    /// `world_T_base_link`.
    pub fn base(&self) -> &Se3 {
        &self.desc.base
    }

    /// `last_joint_T_tip_link`.
    pub fn tip(&self) -> &Se3 {
        &self.desc.tip
    }

    /// `tip_link_T_ee`.
    pub fn tool(&self) -> &Se3 {
        &self.desc.tool
    }

    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.desc.joints.len()
    }

    /// Joint limits `(lower, upper)` per joint; a joint without limits gives `(−∞, ∞)`.
    pub fn limits(&self) -> Vec<(f64, f64)> {
        self.desc
            .joints
            .iter()
            .map(ChainJoint::limits_or_unbounded)
            .collect()
    }

    /// `q` with every continuous joint's value wrapped into `(−π, π]` (the same pose).
    pub fn wrap_continuous(&self, q: &[f64]) -> Vec<f64> {
        use std::f64::consts::{PI, TAU};
        q.iter()
            .zip(&self.desc.joints)
            .map(|(&v, j)| {
                if j.kind == JointType::Continuous {
                    let w = v - TAU * (v / TAU).round();
                    if w <= -PI { w + TAU } else { w }
                } else {
                    v
                }
            })
            .collect()
    }

    /// Checks that `q` has [`SerialChain::dof`] finite entries (limits are *not* checked).
    pub fn check_joint_vector(&self, q: &[f64]) -> Result<(), ChainError> {
        if q.len() != self.dof() {
            return Err(ChainError::WrongJointCount {
                got: q.len(),
                expected: self.dof(),
            });
        }
        match q.iter().position(|v| !v.is_finite()) {
            Some(joint) => Err(ChainError::NonFiniteJoint {
                joint,
                value: q[joint],
            }),
            None => Ok(()),
        }
    }

    /// End-effector pose `world_T_ee` at `q`, after checking its length and finiteness.
    /// Values outside the limits are accepted.
    pub fn fk(&self, q: &[f64]) -> Result<Se3, ChainError> {
        self.check_joint_vector(q)?;
        Ok(self.kernel.fk(q).to_se3())
    }

    /// [`SerialChain::fk`] without the finiteness check (non-finite values give a
    /// non-finite pose).
    ///
    /// # Panics
    /// If `q.len() != self.dof()` (a programming error, like an out-of-bounds index).
    pub fn fk_unchecked(&self, q: &[f64]) -> Se3 {
        assert_eq!(
            q.len(),
            self.dof(),
            "fk_unchecked: joint vector length differs from the chain's dof"
        );
        self.kernel.fk(q).to_se3()
    }

    /// FK of many configurations: `qs` is row-major, `out.len()` configurations of
    /// [`SerialChain::dof`] joints each; pose `k` is written to `out[k]`.
    ///
    /// No allocation per configuration; batches of at least 4096 configurations run in
    /// parallel on rayon's pool. Every pose is bit-identical to [`SerialChain::fk`] of the
    /// same configuration, whatever the thread count.
    /// A non-finite joint value is an error naming the first one; `out` is then unspecified.
    pub fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), ChainError> {
        let dof = self.dof();
        check_batch_shape(qs.len(), dof, out.len())?;
        self.kernel
            .fk_batch(qs, out)
            .map_err(|k| ChainError::NonFiniteJoint {
                joint: k % dof,
                value: qs[k],
            })
    }

    /// FK of many configurations (row-major `qs`, a multiple of [`SerialChain::dof`] long),
    /// returning the poses; see [`SerialChain::fk_batch`].
    pub fn fk_many(&self, qs: &[f64]) -> Result<Vec<Se3>, ChainError> {
        let dof = self.dof();
        if !qs.len().is_multiple_of(dof) {
            return Err(ChainError::BatchShape {
                len: qs.len(),
                dof,
                configs: qs.len().div_ceil(dof),
            });
        }
        let mut out = vec![Se3::identity(); qs.len() / dof];
        self.fk_batch(qs, &mut out)?;
        Ok(out)
    }

    /// The world frame of each joint after its motion — the child link frame of joint `i`
    /// (URDF) is `joint_frames(q)[i]`; `dof` poses.
    pub fn joint_frames(&self, q: &[f64]) -> Result<Vec<Se3>, ChainError> {
        self.check_joint_vector(q)?;
        let mut frames = Vec::with_capacity(self.dof());
        let mut t = *self.base();
        for (j, &qi) in self.desc.joints.iter().zip(q) {
            t = t * j.origin * j.motion(qi);
            frames.push(t);
        }
        Ok(frames)
    }

    /// The geometric Jacobian, 6 × dof, in the world frame, rows `[ω; v]` (kinedec-lie's
    /// tangent order), the convention of `kinedec-dh`: column `i` holds the angular velocity
    /// `ω` of the end effector and the linear velocity `v` of its origin, in world
    /// coordinates, per unit speed of joint `i`: `dR/dt = [ω]× R`, `dp/dt = v` for
    /// `world_T_ee = (R, p)`.
    ///
    /// A rotary joint with world axis `a` through `o` gives `[a; a × (p − o)]`, a prismatic
    /// joint `[0; a]`. Computed analytically from the joint frames of the compiled kernel.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, ChainError> {
        self.check_joint_vector(q)?;
        let frames = self.kernel.joint_frames(q);
        let p_ee = Vector3::from(frames[self.dof()].p);
        let mut jac = Matrix6xX::zeros(self.dof());
        for (i, joint) in self.desc.joints.iter().enumerate() {
            let a = Vector3::from(frames[i].c[2]);
            let o = Vector3::from(frames[i].p);
            let (w, v) = if joint.kind.is_rotary() {
                (a, a.cross(&(p_ee - o)))
            } else {
                (Vector3::zeros(), a)
            };
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&w);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&v);
        }
        Ok(jac)
    }

    /// The body Jacobian, 6 × dof, rows `[ω; v]` in end-effector coordinates:
    /// `K(q + δ) ≈ K(q) · exp(J_b δ)` to first order (`J_b = diag(Rᵀ, Rᵀ) · J`).
    pub fn jacobian_body(&self, q: &[f64]) -> Result<Matrix6xX<f64>, ChainError> {
        let jac = self.jacobian(q)?;
        let rt = self.kernel.fk(q).to_se3().rotation().transpose();
        let mut body = Matrix6xX::zeros(self.dof());
        for i in 0..self.dof() {
            let w = rt * jac.fixed_view::<3, 1>(0, i);
            let v = rt * jac.fixed_view::<3, 1>(3, i);
            body.fixed_view_mut::<3, 1>(0, i).copy_from(&w);
            body.fixed_view_mut::<3, 1>(3, i).copy_from(&v);
        }
        Ok(body)
    }

    /// A joint vector drawn uniformly inside the limits (see [`random_configuration`]).
    pub fn random_configuration<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
    ) -> Result<Vec<f64>, ChainError> {
        random_configuration(&self.desc.joints, rng)
    }

    /// The chain as pretty JSON ([`ChainDescription`]).
    pub fn to_json_string(&self) -> String {
        // A description holds only finite numbers and strings: serialisation cannot fail.
        serde_json::to_string_pretty(&self.desc).unwrap_or_default()
    }

    /// A chain from JSON written by [`SerialChain::to_json_string`], validated.
    pub fn from_json_str(text: &str) -> Result<Self, ChainError> {
        let desc: ChainDescription = serde_json::from_str(text).map_err(|e| ChainError::Json {
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        SerialChain::try_from(desc)
    }
}

/// That `len` joint values are `configs` configurations of `dof` joints.
pub(crate) fn check_batch_shape(len: usize, dof: usize, configs: usize) -> Result<(), ChainError> {
    if len == configs * dof {
        Ok(())
    } else {
        Err(ChainError::BatchShape { len, dof, configs })
    }
}

/// A joint vector drawn uniformly inside the limits of `joints`: `lower + (upper − lower)·u`,
/// `u ∈ [0, 1)`, one draw per joint, base first (the same stream as
/// `kinedec_dh::DhRobot::random_configuration`). A joint without finite limits is an error.
pub fn random_configuration<R: Rng + ?Sized>(
    joints: &[ChainJoint],
    rng: &mut R,
) -> Result<Vec<f64>, ChainError> {
    let bounded: Vec<(f64, f64)> = joints
        .iter()
        .enumerate()
        .map(|(joint, j)| match j.limits {
            Some((lo, hi)) if lo.is_finite() && hi.is_finite() => Ok((lo, hi)),
            _ => Err(ChainError::Unbounded {
                joint,
                name: j.name.clone(),
            }),
        })
        .collect::<Result<_, _>>()?;
    Ok(bounded
        .iter()
        .map(|&(lo, hi)| lo + (hi - lo) * rng.random::<f64>())
        .collect())
}
