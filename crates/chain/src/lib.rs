//! General serial kinematic chains: the robot model behind URDF files.
//!
//! The learning side of kinedec never sees a kinematic model; it moves a robot and watches
//! the end effector. To score what it learns on the arms people own, we need those arms'
//! true kinematics, and arms are published as URDF: a tree of links joined by joints with an
//! `<origin>` (`xyz` + `rpy`), an `<axis>` in any direction, and a type. A DH table cannot
//! hold an arbitrary URDF chain without re-deriving frames by hand, so this crate models
//! what URDF states directly.
//!
//! * [`SerialChain`]: fixed transforms and one-variable joints — revolute, continuous
//!   (unlimited, the angle wraps) and prismatic — about or along arbitrary unit axes, with
//!   base, tip and tool transforms. Forward kinematics single and batched
//!   ([`SerialChain::fk_batch`]: every fixed transform between two joint axes compiled into
//!   its DH form, so a chain runs on the DH step kernel of [`batch`] — vectorised across
//!   configurations with runtime-chosen AVX-512, AVX2 or baseline instructions, bit-identical
//!   on every path and to the single call), the
//!   analytic geometric Jacobian ([`SerialChain::jacobian`], rows `[ω; v]`, the convention
//!   of `kinedec-dh`), uniform sampling inside the limits, and a JSON form
//!   ([`ChainDescription`]).
//! * **URDF loading** ([`SerialChain::from_urdf_str`], [`SerialChain::from_urdf_file`]) with
//!   `urdf-rs`, choosing the chain by base and tip link names, folding fixed joints, ignoring
//!   branches and every non-kinematic element, and reporting every kind of bad file as a
//!   [`ChainError`] that names the joint or link and its line.
//! * **Simulation** ([`Simulated`]): any [`Kinematics`] model behind
//!   [`kinedec_robot::Robot`] with limits enforced, seeded observation noise and a movement
//!   counter; and the **deformations** (tool, base, encoder offsets, longer last link as
//!   trait methods; [`SerialChain::perturbed`] for random errors of origins and axes).
//! * **Arms that are not rigid** ([`NonRigid`]): joint compliance under gravity and coupled
//!   joints, functions of the joint vector that make the kinematics more than a product of
//!   one-joint transforms.
//!
//! # Layering
//!
//! `kinedec-chain` depends on `kinedec-lie` (poses, the FK building blocks) and
//! `kinedec-robot` (the trait it implements), and on nothing that learns. `kinedec-dh`
//! depends on it, not the other way round: a DH table is one way of writing down a serial
//! chain, so the general model, the [`Kinematics`] trait, the [`Simulated`] wrapper and the
//! observation noise are owned here once, and the DH crate implements [`Kinematics`] for
//! `DhRobot`, converts a DH robot into an equal chain (`DhRobot::to_chain`) and compiles its
//! table straight into the shared step kernel ([`batch::StepKernel`], in its own standard or
//! modified convention), with `SimulatedRobot = Simulated<DhRobot>`. The core still sees only
//! `kinedec_robot::Robot`.
//!
//! ```
//! use kinedec_chain::{SerialChain, Simulated};
//! use kinedec_robot::Robot;
//! let urdf = r#"<robot name="slider">
//!   <link name="world"/> <link name="carriage"/> <link name="finger"/> <link name="tool"/>
//!   <joint name="rail" type="prismatic">
//!     <parent link="world"/> <child link="carriage"/> <axis xyz="0 -1 0"/>
//!     <limit lower="0" upper="0.5" effort="10" velocity="1"/>
//!   </joint>
//!   <joint name="finger_joint" type="prismatic"> <!-- a branch: not on the chain -->
//!     <parent link="carriage"/> <child link="finger"/>
//!     <limit lower="0" upper="0.04" effort="1" velocity="1"/>
//!   </joint>
//!   <joint name="flange" type="fixed">
//!     <parent link="carriage"/> <child link="tool"/> <origin xyz="0 0 0.1" rpy="3.14159 0 0"/>
//!   </joint>
//! </robot>"#;
//! let chain = SerialChain::from_urdf_str(urdf, None, Some("tool"))?;
//! let mut robot = Simulated::new(chain);
//! let pose = robot.move_and_observe(&[0.2]).unwrap();
//! assert!((pose.translation().y + 0.2).abs() < 1e-12);
//! assert!((pose.translation().z - 0.1).abs() < 1e-12);
//! assert!(robot.move_and_observe(&[0.6]).is_err()); // beyond the rail's limit
//! # Ok::<(), kinedec_chain::ChainError>(())
//! ```
#![deny(missing_docs)]

pub mod batch;
mod chain;
mod deform;
mod error;
mod joint;
mod kernel;
mod kinematics;
mod nonrigid;
mod scan;
mod sim;
mod urdf;

pub use chain::{ChainDescription, SerialChain, random_configuration};
pub use error::ChainError;
pub use joint::{ChainJoint, JointType, xyz_rpy};
pub use kinematics::Kinematics;
pub use nonrigid::{
    Compliance, Coupling, LinkMass, NonRigid, NonRigidDescription, NonRigidEffects,
};
pub use sim::{ObservationNoise, Simulated};

/// Re-export of the nalgebra type of [`SerialChain::jacobian`].
pub use nalgebra::Matrix6xX;

impl Kinematics for SerialChain {
    type Error = ChainError;

    fn name(&self) -> &str {
        SerialChain::name(self)
    }

    fn dof(&self) -> usize {
        SerialChain::dof(self)
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        SerialChain::limits(self)
    }

    fn fk(&self, q: &[f64]) -> Result<kinedec_lie::Se3, ChainError> {
        SerialChain::fk(self, q)
    }

    fn fk_unchecked(&self, q: &[f64]) -> kinedec_lie::Se3 {
        SerialChain::fk_unchecked(self, q)
    }

    fn fk_batch(&self, qs: &[f64], out: &mut [kinedec_lie::Se3]) -> Result<(), ChainError> {
        SerialChain::fk_batch(self, qs, out)
    }

    fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, ChainError> {
        SerialChain::jacobian(self, q)
    }

    fn with_tool(&self, flange_t: &kinedec_lie::Se3) -> Result<Self, ChainError> {
        SerialChain::with_tool(self, flange_t)
    }

    fn with_base(&self, world_t: &kinedec_lie::Se3) -> Result<Self, ChainError> {
        SerialChain::with_base(self, world_t)
    }

    fn with_encoder_offsets(&self, delta: &[f64]) -> Result<Self, ChainError> {
        SerialChain::with_encoder_offsets(self, delta)
    }

    fn with_tool_extension(&self, extra_len: f64) -> Result<Self, ChainError> {
        SerialChain::with_tool_extension(self, extra_len)
    }
}
