//! [`SimulatedRobot`]: a DH robot behind the [`kinedec_robot::Robot`] trait — the generic
//! [`kinedec_chain::Simulated`] wrapper (limits, optional Gaussian observation noise from a
//! seeded generator, a movement counter) over [`DhRobot`]'s [`Kinematics`] implementation.
//!
//! ```
//! use kinedec_dh::{presets, SimulatedRobot};
//! use kinedec_robot::Robot;
//! let mut robot = SimulatedRobot::new(presets::paper_arm(5)?);
//! let pose = robot.move_and_observe(&[0.1, 0.2, 0.3, 0.4, 0.5]).unwrap();
//! assert!(robot.move_and_observe(&[1.0, 0.0, 0.0, 0.0, 0.0]).is_err()); // beyond 45°
//! assert_eq!(robot.movements(), 1);
//! # Ok::<(), kinedec_dh::DhError>(())
//! ```

use kinedec_chain::{Kinematics, Simulated};
use kinedec_lie::Se3;
use nalgebra::Matrix6xX;

use crate::{DhError, DhRobot};

pub use kinedec_chain::ObservationNoise;

/// A simulated DH robot: moves within its limits and reports only the end-effector pose
/// (see [`kinedec_chain::Simulated`]).
pub type SimulatedRobot = Simulated<DhRobot>;

impl Kinematics for DhRobot {
    type Error = DhError;

    fn name(&self) -> &str {
        DhRobot::name(self)
    }

    fn dof(&self) -> usize {
        DhRobot::dof(self)
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        DhRobot::limits(self)
    }

    fn fk(&self, q: &[f64]) -> Result<Se3, DhError> {
        DhRobot::fk(self, q)
    }

    fn fk_unchecked(&self, q: &[f64]) -> Se3 {
        DhRobot::fk_unchecked(self, q)
    }

    fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), DhError> {
        DhRobot::fk_batch(self, qs, out)
    }

    fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, DhError> {
        DhRobot::jacobian(self, q)
    }

    fn with_tool(&self, flange_t: &Se3) -> Result<Self, DhError> {
        DhRobot::with_tool(self, flange_t)
    }

    fn with_base(&self, world_t: &Se3) -> Result<Self, DhError> {
        DhRobot::with_base(self, world_t)
    }

    fn with_encoder_offsets(&self, delta: &[f64]) -> Result<Self, DhError> {
        DhRobot::with_encoder_offsets(self, delta)
    }

    fn with_tool_extension(&self, extra_len: f64) -> Result<Self, DhError> {
        DhRobot::with_tool_extension(self, extra_len)
    }
}
