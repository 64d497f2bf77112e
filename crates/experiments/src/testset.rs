//! Seeded uniform test sets with their true poses, computed once and shared by every model.

use kinedec_core::{Decomposed, ErrorStats, PoseModel};
use kinedec_dh::DhRobot;
use kinedec_lie::Se3;

use crate::Error;
use crate::seeds::task_rng;

/// Test configurations and the true end-effector poses of one robot at them.
#[derive(Debug, Clone)]
pub struct TestSet {
    /// Joint vectors, uniform inside the robot's limits.
    pub configs: Vec<Vec<f64>>,
    /// True poses `K(q)` at them.
    pub truth: Vec<Se3>,
}

pub(crate) fn learning_error(id: &str, e: impl std::fmt::Display) -> Error {
    Error::Learning {
        id: id.to_owned(),
        reason: e.to_string(),
    }
}

impl TestSet {
    /// `count` uniform configurations from the named seed stream, with `robot`'s true poses.
    pub fn new(
        id: &str,
        robot: &DhRobot,
        count: usize,
        master: u64,
        stream: &str,
    ) -> Result<Self, Error> {
        let mut rng = task_rng(master, stream, 0);
        let configs = robot
            .random_configurations(count, &mut rng)
            .map_err(|e| learning_error(id, e))?;
        let truth = Self::poses(id, robot, &configs)?;
        Ok(Self { configs, truth })
    }

    /// The true poses of `robot` at `configs` (batch FK).
    pub fn poses(id: &str, robot: &DhRobot, configs: &[Vec<f64>]) -> Result<Vec<Se3>, Error> {
        let flat: Vec<f64> = configs.iter().flatten().copied().collect();
        robot.fk_many(&flat).map_err(|e| learning_error(id, e))
    }

    /// The same configurations with another robot's poses (a deformed robot).
    pub fn with_robot(&self, id: &str, robot: &DhRobot) -> Result<Self, Error> {
        Ok(Self {
            configs: self.configs.clone(),
            truth: Self::poses(id, robot, &self.configs)?,
        })
    }

    /// Error statistics of a model on this set.
    pub fn evaluate<M: PoseModel>(
        &self,
        id: &str,
        model: &Decomposed<M>,
    ) -> Result<ErrorStats, Error> {
        // The core's batch prediction evaluates each block once for all points (one dense
        // product per PSOM block), which is what makes E1's 7⁸ map affordable.
        let predicted = model
            .predict_batch(&self.configs)
            .map_err(|e| learning_error(id, e))?;
        ErrorStats::from_poses(&predicted, &self.truth).map_err(|e| learning_error(id, e))
    }

    /// Mean position error (mm) of a model on this set.
    pub fn mean_mm<M: PoseModel>(&self, id: &str, model: &Decomposed<M>) -> Result<f64, Error> {
        Ok(self.evaluate(id, model)?.position_mean_mm())
    }
}
