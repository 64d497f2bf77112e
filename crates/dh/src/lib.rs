//! Simulated serial robots described by Denavit–Hartenberg parameters.
//!
//! The learning side of kinedec never sees a kinematic model: it moves a robot and watches the
//! end effector. To run the paper's experiments (and many more) we still need robots whose
//! true kinematics we know exactly, so that a learned model can be scored against them. This
//! crate supplies them: [`DhRobot`] is a serial chain in the standard or modified (Craig) DH
//! convention, with revolute and prismatic joints, joint offsets and limits, and base and tool
//! transforms; [`SimulatedRobot`] puts one behind the [`kinedec_robot::Robot`] trait, with
//! limits enforced, optional observation noise and a movement counter.
//!
//! Around that core:
//! * **Forward kinematics** of the end effector ([`DhRobot::fk`]) and of every link frame
//!   ([`DhRobot::link_frames`]), the analytic geometric Jacobian ([`DhRobot::jacobian`], rows
//!   `[ω; v]`), and a batch API ([`DhRobot::fk_batch`]) fast enough to score learners on
//!   millions of configurations: the DH table compiles into the kernel every chain in kinedec
//!   shares (`kinedec_chain::batch::StepKernel`: one DH step and one vectorised `sin_cos` per
//!   joint, AVX-512, AVX2 or baseline chosen at run time, every batch pose bit-identical to the
//!   single call).
//! * **The JSON format** of docs/THEORY.md §10 ([`DhRobot::from_json_str`],
//!   [`DhRobot::to_json_string`]), validated on load with errors that name the field. It is
//!   the serde form of [`DhRobot`], so a robot embeds in a user's own config unchanged.
//! * **Presets** ([`presets`]): the paper's uniform arms and published arms such as the
//!   PUMA 560, UR5, Stanford arm and Panda.
//! * **Deformations** (`with_tool_extension`, `with_uniform_encoder_offset`, `with_base`,
//!   `with_tool`, `perturbed`): the changed robots the online experiments adapt to.
//!
//! The crate knows nothing of learning; it depends on `kinedec-lie` for poses and on
//! `kinedec-robot` for the trait it implements.
//!
//! ```
//! use kinedec_dh::{presets, SimulatedRobot};
//! use kinedec_robot::Robot;
//! use rand::SeedableRng;
//! use rand_xoshiro::Xoshiro256PlusPlus;
//!
//! let arm = presets::paper_arm(8)?;
//! let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
//! let q = arm.random_configuration(&mut rng)?;
//! let mut robot = SimulatedRobot::new(arm.with_tool_extension(0.4)?);
//! let observed = robot.move_and_observe(&q).unwrap();
//! // The longer tool moves the end effector by exactly 0.4 m.
//! assert!((observed.translation_distance(&arm.fk(&q)?) - 0.4).abs() < 1e-12);
//! # Ok::<(), kinedec_dh::DhError>(())
//! ```
#![deny(missing_docs)]

mod deform;
mod error;
mod joint;
mod json;
mod kernel;
pub mod presets;
mod robot;
mod sim;
mod to_chain;

pub use error::DhError;
pub use joint::{Convention, Joint, JointKind};
pub use robot::DhRobot;
pub use sim::{ObservationNoise, SimulatedRobot};

/// Re-export of the nalgebra type of [`DhRobot::jacobian`].
pub use nalgebra::Matrix6xX;
