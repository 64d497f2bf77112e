//! Seeded uniform test sets with their true poses, computed once and shared by every model.

use kinedec_core::{Decomposed, ErrorStats as CoreStats, OutputProjection, PoseModel};
use kinedec_dh::DhRobot;
use kinedec_lie::Se3;

use crate::Error;
use crate::seeds::task_rng;
use crate::stats::ErrorStats;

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

    /// Error statistics of a model on this set (the core's statistics, converted to mm and °).
    pub fn evaluate<M: PoseModel>(
        &self,
        id: &str,
        model: &Decomposed<M>,
    ) -> Result<ErrorStats, Error> {
        let predicted = predict_batch(model, &self.configs).map_err(|e| learning_error(id, e))?;
        let s =
            CoreStats::from_poses(&predicted, &self.truth).map_err(|e| learning_error(id, e))?;
        Ok(ErrorStats::from_core(&s))
    }

    /// Mean position error (mm) of a model on this set.
    pub fn mean_mm<M: PoseModel>(&self, id: &str, model: &Decomposed<M>) -> Result<f64, Error> {
        Ok(self.evaluate(id, model)?.mean_mm)
    }
}

/// [`Decomposed::predict`] at many configurations, with each block evaluated by its model's
/// *batch* evaluation ([`PoseModel::predict_raw_batch`]: one dense product for a PSOM).
///
/// The core's [`Decomposed::predict_batch`] evaluates point by point, which for the large single
/// maps of E1 and E2 (up to 6⁸ nodes) is the harness's whole run time; this helper composes the
/// same projected block outputs in the same order (`N1·…·Nd`) from batched block evaluations.
/// With [`OutputProjection::None`] it defers to the core.
pub fn predict_batch<M: PoseModel>(
    model: &Decomposed<M>,
    configs: &[Vec<f64>],
) -> kinedec_core::Result<Vec<Se3>> {
    let projection = model.projection();
    if projection == OutputProjection::None {
        return model.predict_batch(configs);
    }
    let p = projection.pose_projection();
    let mut poses = vec![Se3::identity(); configs.len()];
    for (m, r) in model.models().iter().zip(model.blocks().ranges()) {
        let sub: Vec<Vec<f64>> = configs
            .iter()
            .map(|q| q.get(r.clone()).map(<[f64]>::to_vec).unwrap_or_default())
            .collect();
        let raw = m.predict_raw_batch(&sub)?;
        for (pose, v) in poses.iter_mut().zip(&raw) {
            *pose = *pose * Se3::from_vec12(v, p)?;
        }
    }
    Ok(poses)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::GridBasis;
    use crate::learners::GridSpecs;
    use crate::offline::learn_grids;

    #[test]
    fn batched_prediction_equals_the_cores_point_by_point_prediction() {
        let robot = kinedec_dh::presets::paper_arm(5).expect("preset");
        let grids: Vec<crate::grid::Grid> = ["4^2*3", "3^2"]
            .iter()
            .map(|s| s.parse().expect("grid"))
            .collect();
        let (model, samples) = learn_grids(
            "T",
            &GridSpecs,
            GridBasis::Equidistant,
            &robot,
            &grids,
            5,
            None,
        )
        .expect("learns");
        assert_eq!(
            samples,
            48 + 9,
            "the reference movement is block 2's centre node"
        );
        let test = TestSet::new("T", &robot, 50, 3, "t").expect("test set");
        let fast = predict_batch(&model, &test.configs).expect("batch");
        for (q, p) in test.configs.iter().zip(&fast) {
            let slow = model.predict(q).expect("point");
            assert!(p.translation_distance(&slow) < 1e-12);
            assert!(p.rotation_angle(&slow) < 1e-12);
        }
        // Wrong lengths are errors, not panics.
        assert!(predict_batch(&model, &[vec![0.0; 3]]).is_err());
    }
}
