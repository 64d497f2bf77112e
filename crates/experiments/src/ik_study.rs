//! The IK study (T5, docs/THEORY.md §3): inverse kinematics on learned decompositions, with the solution
//! scored on the *true* robot, `‖K(θ_ik) − T‖`, beside the model's own forward error.

use kinedec_core::{ErrorStats, IkOptions, solve_ik};
use kinedec_dh::DhRobot;
use rand::RngExt;
use rayon::prelude::*;

use crate::Error;
use crate::config::{GridBasis, IkStudy};
use crate::grid::{Grid, blocks_label};
use crate::offline::{Fit, GridModel, Setting, learn_grids};
use crate::progress::Task;
use crate::results::{IkPoint, IkResult};
use crate::seeds::task_rng;
use crate::testset::{TestSet, learning_error};

/// `count` configurations uniform in the centred `fraction` of each joint's range.
fn targets(
    id: &str,
    robot: &DhRobot,
    count: usize,
    fraction: f64,
    master: u64,
) -> Result<Vec<Vec<f64>>, Error> {
    let limits = robot.limits();
    if let Some((j, &(lo, hi))) = limits
        .iter()
        .enumerate()
        .find(|(_, (lo, hi))| !(lo.is_finite() && hi.is_finite() && lo < hi))
    {
        return Err(learning_error(
            id,
            format!("joint {j} has limits [{lo}, {hi}]: IK targets need finite limits"),
        ));
    }
    let mut rng = task_rng(master, &format!("{id}/targets"), 0);
    Ok((0..count)
        .map(|_| {
            limits
                .iter()
                .map(|&(lo, hi)| {
                    let (c, h) = ((lo + hi) / 2.0, fraction * (hi - lo) / 2.0);
                    rng.random_range(c - h..=c + h)
                })
                .collect()
        })
        .collect())
}

/// Runs an IK study: one learned model per decomposition (in turn), the targets solved in
/// parallel with per-target seeds, so the result does not depend on the thread count.
pub fn run(
    id: &str,
    study: &IkStudy,
    robot: &DhRobot,
    master: u64,
    task_for: impl FnOnce(u64) -> Task,
) -> Result<IkResult, Error> {
    let test = TestSet::new(id, robot, study.test_points, master, &format!("{id}/test"))?;
    let configs = targets(id, robot, study.targets, study.target_fraction, master)?;
    let goals = TestSet::poses(id, robot, &configs)?;
    let mut options = IkOptions::new();
    options.starts = study.starts;
    options.max_iterations = study.max_iterations;
    let task = task_for((study.decomposed.len() * study.targets) as u64);
    let mut points = Vec::with_capacity(study.decomposed.len());
    for grids in &study.decomposed {
        let label = blocks_label(grids);
        let at = Setting {
            id,
            robot,
            seed: master,
            noise: None,
        };
        let what = GridModel {
            basis: GridBasis::Equidistant,
            grids,
            fit: Fit::Interpolate,
        };
        let (model, samples) = learn_grids(&at, &what)?;
        let stream = format!(
            "{id}/ik/{}",
            grids
                .iter()
                .map(Grid::to_string)
                .collect::<Vec<_>>()
                .join("+")
        );
        let solved: Vec<(Vec<f64>, f64, bool)> = goals
            .par_iter()
            .enumerate()
            .with_max_len(4)
            .map(|(i, goal)| {
                let mut rng = task_rng(master, &stream, i as u64);
                let s = solve_ik(&model, goal, &options, &mut rng)
                    .map_err(|e| learning_error(id, e))?;
                task.inc(1, &stream);
                Ok((s.joints, s.position_residual, s.converged))
            })
            .collect::<Result<_, Error>>()?;
        let joints: Vec<Vec<f64>> = solved.iter().map(|s| s.0.clone()).collect();
        let reached = TestSet::poses(id, robot, &joints)?;
        let true_robot =
            ErrorStats::from_poses(&reached, &goals).map_err(|e| learning_error(id, e))?;
        let residual = solved.iter().map(|s| s.1).sum::<f64>() / solved.len().max(1) as f64;
        let point = IkPoint {
            label: label.clone(),
            grids: grids.clone(),
            samples,
            model: test.evaluate(id, &model)?,
            true_robot,
            model_residual_mean_mm: residual * 1e3,
            converged: solved.iter().filter(|s| s.2).count(),
            targets: goals.len(),
        };
        task.println(&format!(
            "{label} ({samples} samples): IK on the true robot {} mm mean, model {} mm",
            crate::report::mm(point.true_robot.position_mean_mm()),
            crate::report::mm(point.model.position_mean_mm())
        ));
        points.push(point);
    }
    task.finish();
    Ok(IkResult { points })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::ProgressMode;

    #[test]
    fn targets_lie_inside_the_central_fraction_of_the_limits() {
        let robot = kinedec_dh::presets::paper_arm(3).expect("preset");
        let qs = targets("T", &robot, 200, 0.8, 7).expect("targets");
        let h = 0.8 * 45f64.to_radians();
        assert!(qs.iter().flatten().all(|q| q.abs() <= h + 1e-12));
        // They fill the band, not only its middle.
        assert!(qs.iter().flatten().any(|q| q.abs() > 0.9 * h));
        assert_eq!(qs, targets("T", &robot, 200, 0.8, 7).expect("same seed"));
    }

    #[test]
    fn ik_on_a_fine_model_is_accurate_on_the_true_robot() {
        // 4 DOF arm, 2+2 blocks with 7 nodes per joint: the model error is far below a
        // millimetre, and so must be the IK solution's error on the true robot.
        let robot = kinedec_dh::presets::paper_arm(4).expect("preset");
        let g: Grid = "7^2".parse().expect("grid");
        let study = IkStudy {
            robot: crate::config::RobotSpec::PaperArm { dof: 4 },
            decomposed: vec![vec![g.clone(), g]],
            targets: 8,
            target_fraction: 0.8,
            test_points: 50,
            starts: 2,
            max_iterations: 100,
        };
        let r = run("T", &study, &robot, 3, |n| {
            Task::new(ProgressMode::Silent, "T", n)
        })
        .expect("runs");
        let p = &r.points[0];
        // Odd node counts: the middle node is block 1's node and block 2's reference at once.
        assert_eq!((p.targets, p.samples), (8, 2 * 49 - 1));
        let (model, ik) = (&p.model, &p.true_robot);
        assert!(
            model.position_mean_mm() < 0.5,
            "model {} mm",
            model.position_mean_mm()
        );
        assert!(
            ik.position_mean_mm() < 2.0 * model.position_max_mm() + 1e-3,
            "IK {} mm against model max {} mm",
            ik.position_mean_mm(),
            model.position_max_mm()
        );
        assert!(
            ik.orientation_max_deg() < 1.0,
            "{}°",
            ik.orientation_max_deg()
        );
    }
}
