//! Deformations of a chain: a longer last link, a tool, a moved base, encoder offsets and
//! random errors of the origins and axes (the changes the online experiments adapt to).

use kinedec_lie::{Se3, Vector3, so3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::{ChainDescription, ChainError, SerialChain};

/// Below this length the tip coincides with the last joint's origin.
const MIN_SEGMENT: f64 = 1e-12;

fn check_sigma(name: &'static str, value: f64) -> Result<(), ChainError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ChainError::InvalidParameter {
            name,
            value,
            reason: "a standard deviation must be finite and ≥ 0",
        })
    }
}

/// One `N(0, sigma²)` draw.
fn normal<R: Rng + ?Sized>(rng: &mut R, sigma: f64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    sigma * z
}

/// `t` with `N(0, sigma_len²)` added to each translation coordinate and a right rotation
/// `exp(N(0, sigma_angle² I₃))`; six draws, translation first. Zero sigmas return `t`.
fn perturb_pose<R: Rng + ?Sized>(rng: &mut R, t: &Se3, sigma_len: f64, sigma_angle: f64) -> Se3 {
    let dp = Vector3::from_fn(|_, _| normal(rng, sigma_len));
    let dw = Vector3::from_fn(|_, _| normal(rng, sigma_angle));
    if sigma_angle == 0.0 {
        return Se3::from_parts_unchecked(*t.rotation(), t.translation() + dp);
    }
    Se3::from_parts_unchecked(t.rotation() * so3::exp(&dw), t.translation() + dp)
}

impl SerialChain {
    fn edited(&self, edit: impl FnOnce(&mut ChainDescription)) -> Result<Self, ChainError> {
        let mut desc = self.description().clone();
        edit(&mut desc);
        SerialChain::try_from(desc)
    }

    /// The chain with `flange_t` appended after its tool: `tool′ = tool · flange_t`, so
    /// `K′(q) = K(q) · flange_t`.
    pub fn with_tool(&self, flange_t: &Se3) -> Result<Self, ChainError> {
        self.edited(|d| d.tool = d.tool * flange_t)
    }

    /// The chain moved as a whole by `world_t`: `base′ = world_t · base`, so
    /// `K′(q) = world_t · K(q)`.
    pub fn with_base(&self, world_t: &Se3) -> Result<Self, ChainError> {
        self.edited(|d| d.base = world_t * d.base)
    }

    /// The chain with miscalibrated encoders: joint `i` moves as if commanded `q_i + delta[i]`
    /// (`delta[i]` is added to its offset). Limits still bound the commanded value.
    pub fn with_encoder_offsets(&self, delta: &[f64]) -> Result<Self, ChainError> {
        self.check_joint_vector(delta)?;
        self.edited(|d| {
            for (j, x) in d.joints.iter_mut().zip(delta) {
                j.offset += x;
            }
        })
    }

    /// [`SerialChain::with_encoder_offsets`] with the same `delta` on every joint.
    pub fn with_uniform_encoder_offset(&self, delta: f64) -> Result<Self, ChainError> {
        self.with_encoder_offsets(&vec![delta; self.dof()])
    }

    /// The last link `extra_len` metres longer: the straight segment from the last joint's
    /// origin to the tip link grows by `extra_len` along its own direction (the tip moves
    /// away from the last joint; the tip's orientation is unchanged). `K′(q) = K(q) · P` with
    /// `P` a translation of length `|extra_len|`.
    ///
    /// An error when the tip sits on the last joint's origin (there is no segment to
    /// lengthen: use [`SerialChain::with_tool`]).
    ///
    /// ```
    /// use kinedec_chain::{ChainJoint, JointType, SerialChain, xyz_rpy};
    /// use kinedec_lie::{Se3, Vector3};
    /// let j = ChainJoint::new("j", JointType::Revolute, Se3::identity(), Vector3::z());
    /// let arm = SerialChain::new("one", vec![j], xyz_rpy([0.3, 0.0, 0.4], [0.0, 0.0, 1.0]))?;
    /// let longer = arm.with_tool_extension(0.5)?;
    /// let p = longer.fk(&[0.0])?.translation().clone();
    /// assert!((p - Vector3::new(0.6, 0.0, 0.8)).norm() < 1e-12);
    /// # Ok::<(), kinedec_chain::ChainError>(())
    /// ```
    pub fn with_tool_extension(&self, extra_len: f64) -> Result<Self, ChainError> {
        if !extra_len.is_finite() {
            return Err(ChainError::InvalidParameter {
                name: "extra_len",
                value: extra_len,
                reason: "must be a finite length in metres",
            });
        }
        let segment = *self.tip().translation();
        let len = segment.norm();
        if len < MIN_SEGMENT {
            return Err(ChainError::InvalidParameter {
                name: "extra_len",
                value: extra_len,
                reason: "the tip sits on the last joint's origin, so there is no last link to lengthen (add a tool instead)",
            });
        }
        let moved = segment * ((len + extra_len) / len);
        self.edited(|d| d.tip = Se3::from_parts_unchecked(*d.tip.rotation(), moved))
    }

    /// The chain with random errors of its geometry: every joint origin and the tip get
    /// `N(0, sigma_len²)` metres on each translation coordinate and a rotation
    /// `exp(N(0, sigma_angle² I₃))` after it (right perturbation); every axis is tilted by
    /// `sigma_angle` radians per direction orthogonal to it (two draws, renormalised).
    /// Draws per joint: origin translation x, y, z, origin rotation x, y, z, axis tilt u, v;
    /// then the tip's six. Base, tool, offsets and limits unchanged.
    pub fn perturbed<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        sigma_len: f64,
        sigma_angle: f64,
    ) -> Result<Self, ChainError> {
        check_sigma("sigma_len", sigma_len)?;
        check_sigma("sigma_angle", sigma_angle)?;
        let mut desc = self.description().clone();
        for j in &mut desc.joints {
            j.origin = perturb_pose(rng, &j.origin, sigma_len, sigma_angle);
            let q = crate::kernel::frame_for_axis(&j.axis);
            let u = normal(rng, sigma_angle);
            let v = normal(rng, sigma_angle);
            if sigma_angle > 0.0 {
                j.axis = (j.axis + q.column(0) * u + q.column(1) * v).normalize();
            }
        }
        desc.tip = perturb_pose(rng, &desc.tip, sigma_len, sigma_angle);
        SerialChain::try_from(desc)
    }
}
