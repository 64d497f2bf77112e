//! The IK study's configuration (T5, docs/THEORY.md §3): inverse kinematics on learned
//! decompositions, scored on the true robot, with its validation.

use serde::{Deserialize, Serialize};

use super::common::{ConfigError, RobotSpec, check_blocks, check_positive};
use crate::grid::Grid;

/// Inverse kinematics (full pose) on learned decompositions: targets are the true poses of
/// random configurations inside a fraction of the limits (so they are reachable), and the
/// solution is scored on the *true* robot, `‖K(θ_ik) − T‖`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkStudy {
    /// The robot.
    pub robot: RobotSpec,
    /// The decompositions (block grids), one model each.
    pub decomposed: Vec<Vec<Grid>>,
    /// Number of targets.
    pub targets: usize,
    /// Targets come from configurations uniform in this fraction of each joint's range,
    /// centred (e.g. 0.8).
    pub target_fraction: f64,
    /// Uniform random test configurations for the model's own forward error.
    pub test_points: usize,
    /// IK starts per target (the first at the middle of the ranges).
    pub starts: usize,
    /// Levenberg–Marquardt iterations per start.
    pub max_iterations: usize,
}

impl IkStudy {
    /// Checks block grids against the robot, positive counts and the target fraction.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.robot.validate()?;
        let n = self.robot.dof();
        for (i, gs) in self.decomposed.iter().enumerate() {
            check_blocks(format!("decomposed[{i}]"), gs, n)?;
        }
        check_positive(&[
            ("targets", self.targets),
            ("test_points", self.test_points),
            ("starts", self.starts),
            ("max_iterations", self.max_iterations),
        ])?;
        if !(self.target_fraction > 0.0 && self.target_fraction <= 1.0) {
            return Err(ConfigError::new(
                "target_fraction",
                format!("{} is outside (0, 1]", self.target_fraction),
            ));
        }
        Ok(())
    }
}
