//! [`DhRobot`]: a validated DH chain with base and tool; FK, link frames, Jacobians, batches.

use kinedec_lie::{Affine, Se3, Vector3};
use nalgebra::Matrix6xX;
use rand::{Rng, RngExt};

use crate::DhError;
use crate::joint::{Convention, Joint, JointKind};
use crate::kernel::Chain;

/// A serial robot described by Denavit–Hartenberg parameters, with base and tool transforms.
///
/// The end-effector pose is `world_T_ee = base · A1(q1) ⋯ An(qn) · tool`, where `Ai` is the
/// DH matrix of joint `i` in the robot's [`Convention`]. A `DhRobot` is immutable and always
/// valid (finite parameters, ordered limits, at least one joint, rigid base and tool); the
/// deformations (`with_*`, [`DhRobot::perturbed`]) build new robots.
///
/// Forward kinematics accepts joint values outside the limits: limits describe what the
/// robot may be *commanded* to do, and are enforced by [`crate::SimulatedRobot`] and the
/// `kinedec fk` command line.
///
/// ```
/// use kinedec_dh::{Convention, DhRobot, Joint};
/// use kinedec_lie::Se3;
/// // A planar 2R arm with unit links.
/// let arm = DhRobot::new(
///     "planar-2r",
///     Convention::Standard,
///     vec![Joint::revolute(1.0, 0.0, 0.0), Joint::revolute(1.0, 0.0, 0.0)],
///     Se3::identity(),
///     Se3::identity(),
/// )?;
/// let pose = arm.fk(&[std::f64::consts::FRAC_PI_2, 0.0])?;
/// assert!((pose.translation().y - 2.0).abs() < 1e-12);
/// # Ok::<(), kinedec_dh::DhError>(())
/// ```
///
/// A `DhRobot` is `Serialize` and `Deserialize` in the robot-file format of docs/THEORY.md §10,
/// with the same validation as [`DhRobot::from_json_str`], so it can sit in a user's own
/// config struct; wrap the deserializer in `serde_path_to_error` to get the full field path
/// of an error (`cell.robot.joints[2].limits: lower 1.0 > upper 0.5`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "crate::json::RawRobot", into = "crate::json::RawRobot")]
pub struct DhRobot {
    name: String,
    convention: Convention,
    joints: Vec<Joint>,
    base: Se3,
    tool: Se3,
    chain: Chain,
}

fn check_param(field: String, value: f64) -> Result<(), DhError> {
    if !value.is_finite() {
        return Err(DhError::invalid(
            field,
            format!("{value} is not a finite number"),
        ));
    }
    if value.abs() > DhRobot::MAX_MAGNITUDE {
        return Err(DhError::invalid(
            field,
            format!(
                "{value:e} is too large: parameters and limits must lie within ±{:e} (metres \
                 or radians), so that poses and their errors stay finite",
                DhRobot::MAX_MAGNITUDE
            ),
        ));
    }
    Ok(())
}

fn check_rigid(field: &str, t: &Se3) -> Result<(), DhError> {
    Se3::from_homogeneous(&t.to_homogeneous())
        .map(|_| ())
        .map_err(|e| DhError::invalid(field, e.to_string()))?;
    let p = t.translation();
    for (i, x) in [p.x, p.y, p.z].into_iter().enumerate() {
        check_param(format!("{field}[{i}][3]"), x)?;
    }
    Ok(())
}

impl DhRobot {
    /// The largest magnitude of a DH parameter, joint limit or base/tool translation
    /// (metres or radians). Far beyond any robot, and small enough that sums and squares in
    /// FK and in error statistics cannot overflow.
    pub const MAX_MAGNITUDE: f64 = 1e9;

    /// A robot from its parts, validated: at least one joint, every parameter finite and
    /// within ±[`DhRobot::MAX_MAGNITUDE`], limits with `lower ≤ upper`, base and tool rigid
    /// motions. Errors name the field
    /// (`joints[2].limits: lower 1.0 > upper 0.5`).
    pub fn new(
        name: impl Into<String>,
        convention: Convention,
        joints: Vec<Joint>,
        base: Se3,
        tool: Se3,
    ) -> Result<Self, DhError> {
        if joints.is_empty() {
            return Err(DhError::invalid(
                "joints",
                "the chain is empty; a robot needs at least one joint",
            ));
        }
        for (i, j) in joints.iter().enumerate() {
            check_param(format!("joints[{i}].a"), j.a)?;
            check_param(format!("joints[{i}].alpha"), j.alpha)?;
            check_param(format!("joints[{i}].offset"), j.offset)?;
            match j.kind {
                JointKind::Revolute { d } => check_param(format!("joints[{i}].d"), d)?,
                JointKind::Prismatic { theta } => check_param(format!("joints[{i}].theta"), theta)?,
            }
            if let Some((lo, hi)) = j.limits {
                check_param(format!("joints[{i}].limits[0]"), lo)?;
                check_param(format!("joints[{i}].limits[1]"), hi)?;
                if lo > hi {
                    return Err(DhError::invalid(
                        format!("joints[{i}].limits"),
                        format!("lower {lo:?} > upper {hi:?}"),
                    ));
                }
            }
        }
        check_rigid("base", &base)?;
        check_rigid("tool", &tool)?;
        let chain = Chain::new(convention, &joints, &base, &tool);
        Ok(DhRobot {
            name: name.into(),
            convention,
            joints,
            base,
            tool,
            chain,
        })
    }

    /// The robot's name (free text, e.g. `"ur5"`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The DH convention of the parameters.
    pub fn convention(&self) -> Convention {
        self.convention
    }

    /// The joints, base first.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The base transform `world_T_base` (pre-multiplies the chain).
    pub fn base(&self) -> &Se3 {
        &self.base
    }

    /// The tool transform `flange_T_ee` (post-multiplies the chain).
    pub fn tool(&self) -> &Se3 {
        &self.tool
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Joint limits `(lower, upper)` per joint; a joint without limits gives `(−∞, ∞)`.
    pub fn limits(&self) -> Vec<(f64, f64)> {
        self.joints.iter().map(Joint::limits_or_unbounded).collect()
    }

    /// The same robot under another name.
    pub fn renamed(&self, name: impl Into<String>) -> Self {
        DhRobot {
            name: name.into(),
            ..self.clone()
        }
    }

    /// Checks that `q` has [`DhRobot::dof`] finite entries (limits are *not* checked).
    pub fn check_joint_vector(&self, q: &[f64]) -> Result<(), DhError> {
        if q.len() != self.dof() {
            return Err(DhError::WrongJointCount {
                got: q.len(),
                expected: self.dof(),
            });
        }
        match q.iter().position(|v| !v.is_finite()) {
            Some(joint) => Err(DhError::NonFiniteJoint {
                joint,
                value: q[joint],
            }),
            None => Ok(()),
        }
    }

    /// End-effector pose `world_T_ee` at joint vector `q`, after checking its length and
    /// finiteness. Values outside the limits are accepted.
    pub fn fk(&self, q: &[f64]) -> Result<Se3, DhError> {
        self.check_joint_vector(q)?;
        Ok(self.chain.fk(q).to_se3())
    }

    /// [`DhRobot::fk`] without the finiteness check: the fast path for callers that have
    /// already validated `q` (non-finite values give a non-finite pose).
    ///
    /// # Panics
    /// If `q.len() != self.dof()` (a programming error, like an out-of-bounds index).
    pub fn fk_unchecked(&self, q: &[f64]) -> Se3 {
        assert_eq!(
            q.len(),
            self.dof(),
            "fk_unchecked: joint vector length differs from the robot's dof"
        );
        self.chain.fk(q).to_se3()
    }

    /// FK of many configurations: `qs` is row-major, `out.len()` configurations of
    /// [`DhRobot::dof`] joints each; pose `k` is written to `out[k]`.
    ///
    /// No allocation per configuration; batches of at least 4096 configurations run in
    /// parallel on rayon's pool (the result does not depend on the thread count).
    /// A non-finite joint value is an error naming the first one; `out` is then unspecified.
    ///
    /// ```
    /// # use kinedec_dh::presets;
    /// # use kinedec_lie::Se3;
    /// let arm = presets::paper_arm(8)?;
    /// let qs = vec![0.1; 3 * 8];
    /// let mut poses = vec![Se3::identity(); 3];
    /// arm.fk_batch(&qs, &mut poses)?;
    /// assert_eq!(poses[2], arm.fk(&qs[16..24])?);
    /// # Ok::<(), kinedec_dh::DhError>(())
    /// ```
    pub fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), DhError> {
        let dof = self.dof();
        if qs.len() != out.len() * dof {
            return Err(DhError::BatchShape {
                len: qs.len(),
                dof,
                configs: out.len(),
            });
        }
        self.chain
            .fk_batch(qs, out)
            .map_err(|k| DhError::NonFiniteJoint {
                joint: k % dof,
                value: qs[k],
            })
    }

    /// FK of many configurations (row-major `qs`, a multiple of [`DhRobot::dof`] long),
    /// returning the poses; see [`DhRobot::fk_batch`].
    pub fn fk_many(&self, qs: &[f64]) -> Result<Vec<Se3>, DhError> {
        let dof = self.dof();
        if !qs.len().is_multiple_of(dof) {
            return Err(DhError::BatchShape {
                len: qs.len(),
                dof,
                configs: qs.len().div_ceil(dof),
            });
        }
        let mut out = vec![Se3::identity(); qs.len() / dof];
        self.fk_batch(qs, &mut out)?;
        Ok(out)
    }

    /// Frames after each link, all in the world frame:
    /// `[base, base·A1, base·A1·A2, …, base·A1⋯An, base·A1⋯An·tool]` —
    /// `dof + 2` poses; the first is the base (link 0), the last is the end effector and
    /// equals [`DhRobot::fk`].
    pub fn link_frames(&self, q: &[f64]) -> Result<Vec<Se3>, DhError> {
        self.check_joint_vector(q)?;
        let frames = self.affine_frames(q);
        let mut out: Vec<Se3> = frames.iter().map(|f| f.to_se3()).collect();
        let last = frames[frames.len() - 1];
        out.push(if self.chain.tool_is_identity {
            last.to_se3()
        } else {
            last.mul(&self.chain.tool).to_se3()
        });
        Ok(out)
    }

    /// `[base, base·A1, …, base·A1⋯An]`, `dof + 1` affine frames.
    fn affine_frames(&self, q: &[f64]) -> Vec<Affine> {
        self.chain.frames(q)
    }

    /// The geometric Jacobian, 6 × dof, in the world frame (the frame `base` is given in),
    /// rows `[ω; v]` (kinedec-lie's tangent order): column `i` holds the angular velocity `ω`
    /// of the end effector and the linear velocity `v` of its origin, both in world
    /// coordinates, per unit speed of joint `i`:
    /// `dR/dt = [ω]× R`, `dp/dt = v` for `world_T_ee = (R, p)`.
    ///
    /// A revolute joint with axis `z` through `o` gives `[z; z × (p − o)]`, a prismatic joint
    /// `[0; z]`. Computed analytically from the link frames.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, DhError> {
        self.check_joint_vector(q)?;
        let frames = self.affine_frames(q);
        let ee = {
            let last = frames[frames.len() - 1];
            if self.chain.tool_is_identity {
                last
            } else {
                last.mul(&self.chain.tool)
            }
        };
        let p_ee = Vector3::from(ee.p);
        let mut jac = Matrix6xX::zeros(self.dof());
        for (i, joint) in self.joints.iter().enumerate() {
            // Standard DH: joint i moves about z of frame i−1; modified: about z of frame i.
            let frame = match self.convention {
                Convention::Standard => &frames[i],
                Convention::Modified => &frames[i + 1],
            };
            let z = Vector3::from(frame.c[2]);
            let o = Vector3::from(frame.p);
            let (w, v) = if joint.is_revolute() {
                (z, z.cross(&(p_ee - o)))
            } else {
                (Vector3::zeros(), z)
            };
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&w);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&v);
        }
        Ok(jac)
    }

    /// The body Jacobian, 6 × dof, rows `[ω; v]` in end-effector coordinates: the
    /// right-perturbation Jacobian, `K(q + δ) ≈ K(q) · exp(J_b δ)` to first order
    /// (`J_b = diag(Rᵀ, Rᵀ) · J` with `J` from [`DhRobot::jacobian`]).
    pub fn jacobian_body(&self, q: &[f64]) -> Result<Matrix6xX<f64>, DhError> {
        let jac = self.jacobian(q)?;
        let rt = self.chain.fk(q).to_se3().rotation().transpose();
        let mut body = Matrix6xX::zeros(self.dof());
        for i in 0..self.dof() {
            let w = rt * jac.fixed_view::<3, 1>(0, i);
            let v = rt * jac.fixed_view::<3, 1>(3, i);
            body.fixed_view_mut::<3, 1>(0, i).copy_from(&w);
            body.fixed_view_mut::<3, 1>(3, i).copy_from(&v);
        }
        Ok(body)
    }

    /// A joint vector drawn uniformly inside the limits (`lower + (upper − lower)·u`,
    /// `u ∈ [0, 1)`, one draw per joint, base first). Joints without limits are an error.
    pub fn random_configuration<R: Rng + ?Sized>(&self, rng: &mut R) -> Result<Vec<f64>, DhError> {
        let bounded = self.bounded_limits()?;
        Ok(bounded
            .iter()
            .map(|&(lo, hi)| lo + (hi - lo) * rng.random::<f64>())
            .collect())
    }

    /// `count` joint vectors drawn as by [`DhRobot::random_configuration`], in order (the
    /// experiments' seeded uniform test sets).
    pub fn random_configurations<R: Rng + ?Sized>(
        &self,
        count: usize,
        rng: &mut R,
    ) -> Result<Vec<Vec<f64>>, DhError> {
        let bounded = self.bounded_limits()?;
        Ok((0..count)
            .map(|_| {
                bounded
                    .iter()
                    .map(|&(lo, hi)| lo + (hi - lo) * rng.random::<f64>())
                    .collect()
            })
            .collect())
    }

    fn bounded_limits(&self) -> Result<Vec<(f64, f64)>, DhError> {
        self.joints
            .iter()
            .enumerate()
            .map(|(joint, j)| j.limits.ok_or(DhError::Unbounded { joint }))
            .collect()
    }
}
