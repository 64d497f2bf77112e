//! Deformations: new robots built from a robot by a longer tool, encoder offsets, a moved base
//! or random DH parameter errors (the changes the paper's online experiments adapt to).

use kinedec_lie::{Se3, Vector3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::joint::JointKind;
use crate::{Convention, DhError, DhRobot};

fn check_sigma(name: &'static str, value: f64) -> Result<(), DhError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(DhError::InvalidParameter {
            name,
            value,
            reason: "a standard deviation must be finite and ≥ 0",
        })
    }
}

impl DhRobot {
    /// The robot with its last link `extra_len` metres longer (the paper's tool-use
    /// experiment, +0.4 m): a translation `Tx(extra_len)` inserted between the last link frame
    /// and the tool, i.e. `K′(q) = K(q) · P` with `P = tool⁻¹ · Tx(extra_len) · tool`.
    ///
    /// In the standard convention this is exactly the last joint's `a` grown by `extra_len`
    /// (`Tx(a)·Rx(α)·Tx(e) = Tx(a + e)·Rx(α)`), and that is how it is stored; in the modified
    /// convention the last link's length lives in no joint, so the tool becomes
    /// `Tx(extra_len) · tool`.
    ///
    /// ```
    /// let arm = kinedec_dh::presets::paper_arm(5)?;
    /// let longer = arm.with_tool_extension(0.4)?;
    /// assert!((longer.joints()[4].a - 0.6).abs() < 1e-15);
    /// let q = [0.0; 5];
    /// assert!((longer.fk(&q)?.translation().x - 1.4).abs() < 1e-12);
    /// # Ok::<(), kinedec_dh::DhError>(())
    /// ```
    pub fn with_tool_extension(&self, extra_len: f64) -> Result<Self, DhError> {
        if !extra_len.is_finite() {
            return Err(DhError::InvalidParameter {
                name: "extra_len",
                value: extra_len,
                reason: "must be a finite length in metres",
            });
        }
        let mut joints = self.joints().to_vec();
        let mut tool = *self.tool();
        match self.convention() {
            Convention::Standard => {
                if let Some(last) = joints.last_mut() {
                    last.a += extra_len;
                }
            }
            Convention::Modified => {
                tool = Se3::from_translation(Vector3::new(extra_len, 0.0, 0.0)) * tool;
            }
        }
        DhRobot::new(self.name(), self.convention(), joints, *self.base(), tool)
    }

    /// The robot with `flange_t` appended after its tool: `tool′ = tool · flange_t`, so
    /// `K′(q) = K(q) · flange_t` (Appendix B's `K·P`).
    pub fn with_tool(&self, flange_t: &Se3) -> Result<Self, DhError> {
        DhRobot::new(
            self.name(),
            self.convention(),
            self.joints().to_vec(),
            *self.base(),
            self.tool() * flange_t,
        )
    }

    /// The robot moved as a whole by `world_t`: `base′ = world_t · base`, so
    /// `K′(q) = world_t · K(q)` (a moved base or camera, `P·K`).
    pub fn with_base(&self, world_t: &Se3) -> Result<Self, DhError> {
        DhRobot::new(
            self.name(),
            self.convention(),
            self.joints().to_vec(),
            world_t * self.base(),
            *self.tool(),
        )
    }

    /// The robot with miscalibrated encoders: joint `i` moves as if commanded `q_i + delta[i]`
    /// (`delta[i]` is added to its `offset`; radians or metres by joint type). Limits still
    /// bound the commanded value.
    pub fn with_encoder_offsets(&self, delta: &[f64]) -> Result<Self, DhError> {
        self.check_joint_vector(delta)?;
        let mut joints = self.joints().to_vec();
        for (j, d) in joints.iter_mut().zip(delta) {
            j.offset += d;
        }
        DhRobot::new(
            self.name(),
            self.convention(),
            joints,
            *self.base(),
            *self.tool(),
        )
    }

    /// [`DhRobot::with_encoder_offsets`] with the same `delta` on every joint (the paper's
    /// +10° experiment: `with_uniform_encoder_offset(10° in radians)`).
    pub fn with_uniform_encoder_offset(&self, delta: f64) -> Result<Self, DhError> {
        self.with_encoder_offsets(&vec![delta; self.dof()])
    }

    /// The robot with random DH parameter errors: every length parameter (`a`, and `d` of
    /// revolute / `offset` of prismatic joints) gets `N(0, sigma_len²)` metres added, every
    /// angle parameter (`α`, and `offset` of revolute / `θ` of prismatic joints)
    /// `N(0, sigma_angle²)` radians. Draws in joint order, per joint `a, α, d|θ, offset`;
    /// base, tool and limits unchanged.
    pub fn perturbed<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        sigma_len: f64,
        sigma_angle: f64,
    ) -> Result<Self, DhError> {
        check_sigma("sigma_len", sigma_len)?;
        check_sigma("sigma_angle", sigma_angle)?;
        let mut draw = |sigma: f64| -> f64 {
            let z: f64 = StandardNormal.sample(rng);
            sigma * z
        };
        let mut joints = self.joints().to_vec();
        for j in &mut joints {
            j.a += draw(sigma_len);
            j.alpha += draw(sigma_angle);
            match &mut j.kind {
                JointKind::Revolute { d } => {
                    *d += draw(sigma_len);
                    j.offset += draw(sigma_angle);
                }
                JointKind::Prismatic { theta } => {
                    *theta += draw(sigma_angle);
                    j.offset += draw(sigma_len);
                }
            }
        }
        DhRobot::new(
            self.name(),
            self.convention(),
            joints,
            *self.base(),
            *self.tool(),
        )
    }
}
