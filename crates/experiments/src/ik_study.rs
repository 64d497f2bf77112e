//! The IK study (T5, docs/THEORY.md §3): inverse kinematics through learned models — single
//! and decomposed PSOM, the trigonometric basis, Gaussian mixtures — on the paper's arm and on
//! published arms, with every solution scored on the *true* robot, `‖K(θ_ik) − T‖`.
//!
//! A user who asks a learned model for joints wants them to put the *real* arm on the target;
//! the residual on the model says only how well the model was inverted. So every target is the
//! true pose of a random joint vector inside the limits (reachable by construction), the model
//! is inverted by `kinedec_core::solve_ik`, and the returned joints are moved on the true robot:
//! a target is solved when both the position and the orientation error there are below the
//! study's bounds. The robot is any `kinedec_chain::Kinematics` (a DH arm or a URDF chain); the
//! core still sees it only as a `kinedec_robot::Robot` while learning.

use kinedec_chain::{JointType, Kinematics, Simulated};
use kinedec_core::{
    Blocks, Decomposed, ErrorStats, IkOptions, LearnOptions, LearnerSpec, PoseModel, learn,
    solve_ik, uniform_configs,
};
use kinedec_dh::{DhRobot, JointKind};
use kinedec_learners::{AxisKind, PsomSpec};
use kinedec_lie::Se3;
use rayon::prelude::*;

use crate::Error;
use crate::config::{GridBasis, IkModel, IkRobotSpec, IkStudy, Method};
use crate::grid::{Grid, blocks_label};
use crate::learners::{Inputs, gmm_spec};
use crate::progress::Task;
use crate::results::{IkPoint, IkResult, IkRobotResult, Quantiles};
use crate::seeds::task_rng;
use crate::testset::{TestSet, learning_error};

/// A robot of the study, loaded: the true kinematics and which joints are prismatic.
struct Loaded<K> {
    name: String,
    robot: K,
    prismatic: Vec<bool>,
}

/// `count` configurations uniform in the centred `fraction` of each joint's limits, from the
/// named stream; the limits must be finite (a reachable target needs a bounded joint).
fn targets(
    id: &str,
    limits: &[(f64, f64)],
    count: usize,
    fraction: f64,
    master: u64,
    stream: &str,
) -> Result<Vec<Vec<f64>>, Error> {
    if let Some((j, &(lo, hi))) = limits
        .iter()
        .enumerate()
        .find(|(_, (lo, hi))| !(lo.is_finite() && hi.is_finite() && lo < hi))
    {
        return Err(learning_error(
            id,
            format!(
                "joint {} has limits [{lo}, {hi}]: IK targets need finite limits",
                j + 1
            ),
        ));
    }
    let band: Vec<(f64, f64)> = limits
        .iter()
        .map(|&(lo, hi)| {
            let (c, h) = ((lo + hi) / 2.0, fraction * (hi - lo) / 2.0);
            (c - h, c + h)
        })
        .collect();
    let mut rng = task_rng(master, stream, 0);
    uniform_configs(&band, count, &mut rng).map_err(|e| learning_error(id, e))
}

/// The true poses of `robot` at `configs` (batch FK).
fn poses<K: Kinematics>(id: &str, robot: &K, configs: &[Vec<f64>]) -> Result<Vec<Se3>, Error> {
    let flat: Vec<f64> = configs.iter().flatten().copied().collect();
    let mut out = vec![Se3::identity(); configs.len()];
    robot
        .fk_batch(&flat, &mut out)
        .map_err(|e| learning_error(id, e))?;
    Ok(out)
}

/// The PSOM spec of one block of a grid model: the trigonometric basis puts a linear
/// (equidistant) axis on a prismatic joint, on which the kinematics is exactly linear.
fn block_spec(basis: GridBasis, grid: &Grid, prismatic: &[bool]) -> PsomSpec {
    let kinds = prismatic
        .iter()
        .map(|&p| match basis {
            GridBasis::Equidistant => AxisKind::Equidistant,
            GridBasis::Chebyshev => AxisKind::Chebyshev,
            GridBasis::Trigonometric if p => AxisKind::Equidistant,
            GridBasis::Trigonometric => AxisKind::Trigonometric,
        })
        .collect();
    PsomSpec::per_joint(grid.nodes().to_vec(), kinds)
}

/// What every model of one robot shares: the study, the robot, the uniform test set, the
/// targets and their true poses.
struct Bench<'a, K> {
    id: &'a str,
    study: &'a IkStudy,
    robot: &'a Loaded<K>,
    test: TestSet,
    goals: Vec<Se3>,
    master: u64,
    task: &'a Task,
}

/// What one target's solve returned.
struct Solved {
    joints: Vec<f64>,
    model_residual: f64,
    converged: bool,
    iterations: usize,
    starts: usize,
}

impl<K: Kinematics + Clone + Sync> Bench<'_, K> {
    /// Learns a model on a fresh simulated copy of the robot.
    fn learn<S: LearnerSpec>(
        &self,
        label: &str,
        sizes: &[usize],
        specs: &[S],
    ) -> Result<Decomposed<S::Model>, Error> {
        let id = self.id;
        let blocks = Blocks::from_sizes(sizes).map_err(|e| learning_error(id, e))?;
        let mut sim = Simulated::new(self.robot.robot.clone());
        let stream = format!("{id}/{}/{label}/learn", self.robot.name);
        let mut rng = task_rng(self.master, &stream, 0);
        learn(&mut sim, specs, &LearnOptions::new(blocks), &mut rng)
            .map_err(|e| learning_error(id, format!("{}, {label}: {e}", self.robot.name)))
    }

    /// Solves every target on `model` (in parallel, one seed per target) and scores the
    /// solutions on the true robot.
    fn score<M: PoseModel + Sync>(
        &self,
        label: String,
        learner: &str,
        model: &Decomposed<M>,
    ) -> Result<IkPoint, Error> {
        let (id, study) = (self.id, self.study);
        let mut options = IkOptions::new();
        options.starts = study.starts;
        options.max_iterations = study.max_iterations;
        let stream = format!("{id}/{}/{label}/ik", self.robot.name);
        let solved: Vec<Solved> = self
            .goals
            .par_iter()
            .enumerate()
            .with_max_len(4)
            .map(|(i, goal)| {
                let mut rng = task_rng(self.master, &stream, i as u64);
                let s = solve_ik(model, goal, &options, &mut rng)
                    .map_err(|e| learning_error(id, format!("{label}, target {}: {e}", i + 1)))?;
                self.task.inc(1, &label);
                Ok(Solved {
                    joints: s.joints,
                    model_residual: s.position_residual,
                    converged: s.converged,
                    iterations: s.iterations,
                    starts: s.starts,
                })
            })
            .collect::<Result<_, Error>>()?;
        let joints: Vec<Vec<f64>> = solved.iter().map(|s| s.joints.clone()).collect();
        let reached = poses(id, &self.robot.robot, &joints)?;
        let position: Vec<f64> = reached
            .iter()
            .zip(&self.goals)
            .map(|(r, g)| r.translation_distance(g))
            .collect();
        let orientation: Vec<f64> = reached
            .iter()
            .zip(&self.goals)
            .map(|(r, g)| r.rotation_angle(g))
            .collect();
        let bound = study.success;
        let successes = position
            .iter()
            .zip(&orientation)
            .filter(|&(&p, &o)| {
                p * 1e3 < bound.position_mm && o.to_degrees() < bound.orientation_deg
            })
            .count();
        let true_robot =
            ErrorStats::from_errors(&position, &orientation).map_err(|e| learning_error(id, e))?;
        let per_target = |f: fn(&Solved) -> f64| solved.iter().map(f).collect::<Vec<f64>>();
        let mm: Vec<f64> = position.iter().map(|p| p * 1e3).collect();
        let deg: Vec<f64> = orientation.iter().map(|o| o.to_degrees()).collect();
        Ok(IkPoint {
            method: if model.blocks().len() == 1 {
                Method::Single
            } else {
                Method::Decomposition
            },
            learner: learner.to_owned(),
            samples: model.samples(),
            model: self.test.evaluate(id, model)?,
            true_robot,
            position_mm: Quantiles::of(&mm),
            orientation_deg: Quantiles::of(&deg),
            iterations: Quantiles::of(&per_target(|s| s.iterations as f64)),
            starts: Quantiles::of(&per_target(|s| s.starts as f64)),
            model_residual_mean_mm: per_target(|s| s.model_residual).iter().sum::<f64>() * 1e3
                / solved.len().max(1) as f64,
            converged: solved.iter().filter(|s| s.converged).count(),
            successes,
            targets: self.goals.len(),
            label,
        })
    }

    /// Learns and scores one model of the study.
    fn model(&self, m: &IkModel) -> Result<IkPoint, Error> {
        let id = self.id;
        match m {
            IkModel::Grid { basis, grids } => {
                let mut specs = Vec::with_capacity(grids.len());
                let mut first = 0;
                for g in grids {
                    let flags = self
                        .robot
                        .prismatic
                        .get(first..first + g.dof())
                        .ok_or_else(|| {
                            learning_error(
                                id,
                                format!(
                                    "{}: grids {} cover more than its {} joints",
                                    self.robot.name,
                                    blocks_label(grids),
                                    self.robot.prismatic.len()
                                ),
                            )
                        })?;
                    specs.push(block_spec(*basis, g, flags));
                    first += g.dof();
                }
                let grid_label = if grids.len() == 1 {
                    grids[0].label()
                } else {
                    blocks_label(grids)
                };
                let label = format!("{} {grid_label}", basis.label());
                let sizes: Vec<usize> = grids.iter().map(Grid::dof).collect();
                let model = self.learn(&label, &sizes, &specs)?;
                self.score(label, basis.label(), &model)
            }
            IkModel::Gmm {
                blocks,
                samples,
                components,
                em,
            } => {
                let specs: Vec<_> = blocks
                    .iter()
                    .map(|_| gmm_spec(&Inputs::Random(*samples), *components, em))
                    .collect();
                let label = format!(
                    "GMM {} ({samples} random, {components} components per block)",
                    blocks
                        .iter()
                        .map(usize::to_string)
                        .collect::<Vec<_>>()
                        .join("+")
                );
                let model = self.learn(&label, blocks, &specs)?;
                self.score(label, "GMM", &model)
            }
        }
    }
}

/// Runs the study on one loaded robot.
fn run_robot<K: Kinematics + Clone + Sync>(
    id: &str,
    study: &IkStudy,
    models: &[IkModel],
    robot: &Loaded<K>,
    master: u64,
    task: &Task,
) -> Result<IkRobotResult, Error> {
    let limits = robot.robot.limits();
    let name = &robot.name;
    let mut rng = task_rng(master, &format!("{id}/{name}/test"), 0);
    let configs = uniform_configs(&limits, study.test_points, &mut rng)
        .map_err(|e| learning_error(id, format!("{name}: {e}")))?;
    let truth = poses(id, &robot.robot, &configs)?;
    let goal_configs = targets(
        id,
        &limits,
        study.targets,
        study.target_fraction,
        master,
        &format!("{id}/{name}/targets"),
    )?;
    let bench = Bench {
        id,
        study,
        robot,
        test: TestSet { configs, truth },
        goals: poses(id, &robot.robot, &goal_configs)?,
        master,
        task,
    };
    let mut points = Vec::with_capacity(models.len());
    for m in models {
        let point = bench.model(m)?;
        task.println(&format!(
            "{name}, {} ({} samples): {}/{} solved on the true robot, median {} mm / {}°, \
             model {} mm",
            point.label,
            point.samples,
            point.successes,
            point.targets,
            crate::report::mm(point.position_mm.q50),
            crate::report::mm(point.orientation_deg.q50),
            crate::report::mm(point.model.position_mean_mm())
        ));
        points.push(point);
    }
    Ok(IkRobotResult {
        name: name.clone(),
        dof: limits.len(),
        points,
    })
}

/// The DH robot of a spec with its prismatic joints.
fn dh_robot(id: &str, spec: crate::config::RobotSpec) -> Result<Loaded<DhRobot>, Error> {
    let robot = crate::runner::robot(id, spec)?;
    let prismatic = robot
        .joints()
        .iter()
        .map(|j| matches!(j.kind, JointKind::Prismatic { .. }))
        .collect();
    Ok(Loaded {
        name: spec.label(),
        robot,
        prismatic,
    })
}

/// Runs an IK study: robot after robot, model after model, the targets of a model solved in
/// parallel with per-target seeds, so the result does not depend on the thread count.
pub fn run(
    id: &str,
    study: &IkStudy,
    master: u64,
    task_for: impl FnOnce(u64) -> Task,
) -> Result<IkResult, Error> {
    let models: usize = study.robots.iter().map(|r| r.models.len()).sum();
    let task = task_for((models * study.targets) as u64);
    let mut robots = Vec::with_capacity(study.robots.len());
    for r in &study.robots {
        let result = match &r.robot {
            IkRobotSpec::Dh(spec) => {
                run_robot(id, study, &r.models, &dh_robot(id, *spec)?, master, &task)?
            }
            IkRobotSpec::Urdf {
                arm,
                range_deg,
                prismatic_fraction,
            } => {
                let chain = crate::arms_study::load_arm(id, arm)?;
                let (chain, _) = crate::arms_study::restrict_to(
                    id,
                    &arm.name,
                    &chain,
                    range_deg.to_radians(),
                    *prismatic_fraction,
                )?;
                let prismatic = chain
                    .joints()
                    .iter()
                    .map(|j| j.kind == JointType::Prismatic)
                    .collect();
                let loaded = Loaded {
                    name: arm.name.clone(),
                    robot: chain,
                    prismatic,
                };
                check_models(id, &loaded, &r.models)?;
                run_robot(id, study, &r.models, &loaded, master, &task)?
            }
        };
        robots.push(result);
    }
    task.finish();
    Ok(IkResult { robots })
}

/// Checks a URDF arm's models against its joint count (known only once the file is read).
fn check_models<K>(id: &str, robot: &Loaded<K>, models: &[IkModel]) -> Result<(), Error> {
    let n = robot.prismatic.len();
    for (i, m) in models.iter().enumerate() {
        let covered = m.dof();
        if covered != n {
            return Err(learning_error(
                id,
                format!(
                    "{}: model {} covers {covered} joints, the arm has {n}",
                    robot.name,
                    i + 1
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ArmSpec, EmSettings, IkRobot, IkSuccess, RobotSpec};
    use crate::progress::ProgressMode;

    fn study(robots: Vec<IkRobot>, targets: usize) -> IkStudy {
        IkStudy {
            robots,
            targets,
            target_fraction: 0.8,
            test_points: 50,
            starts: 3,
            max_iterations: 100,
            success: IkSuccess {
                position_mm: 1.0,
                orientation_deg: 0.1,
            },
        }
    }

    fn grid(basis: GridBasis, grids: &[&str]) -> IkModel {
        IkModel::Grid {
            basis,
            grids: grids.iter().map(|g| g.parse().expect("grid")).collect(),
        }
    }

    fn run_silent(s: &IkStudy) -> IkResult {
        run("T", s, 3, |n| Task::new(ProgressMode::Silent, "T", n)).expect("runs")
    }

    #[test]
    fn targets_lie_inside_the_central_fraction_of_the_limits() {
        let limits = vec![(-1.0, 1.0); 3];
        let qs = targets("T", &limits, 200, 0.8, 7, "s").expect("targets");
        assert!(qs.iter().flatten().all(|q| q.abs() <= 0.8 + 1e-12));
        // They fill the band, not only its middle.
        assert!(qs.iter().flatten().any(|q| q.abs() > 0.72));
        assert_eq!(
            qs,
            targets("T", &limits, 200, 0.8, 7, "s").expect("same seed")
        );
        let err = targets("T", &[(0.0, 1.0), (f64::NEG_INFINITY, 1.0)], 2, 1.0, 7, "s")
            .expect_err("unbounded");
        // Joints are numbered from 1, as users count them.
        assert!(err.to_string().contains("joint 2 has limits"), "{err}");
    }

    #[test]
    fn exact_and_fine_models_solve_on_the_true_robot_and_coarse_ones_do_not() {
        // 4 DOF paper arm: the trigonometric 3²+3² decomposition is exact (docs/THEORY.md §8),
        // so IK through it must put the true robot on every target well inside 1 mm and 0.1°;
        // the 2²+2² PSOM (tens of mm of model error) can solve none of them; a GMM is scored
        // the same way.
        let robot = IkRobot {
            robot: IkRobotSpec::Dh(RobotSpec::PaperArm { dof: 4 }),
            models: vec![
                grid(GridBasis::Trigonometric, &["3^2", "3^2"]),
                grid(GridBasis::Equidistant, &["2^2", "2^2"]),
                grid(GridBasis::Equidistant, &["7^4"]),
                IkModel::Gmm {
                    blocks: vec![2, 2],
                    samples: 200,
                    components: 8,
                    em: EmSettings {
                        reg_covar: 1e-8,
                        n_init: 1,
                    },
                },
            ],
        };
        let r = run_silent(&study(vec![robot], 12));
        let pts = &r.robots[0].points;
        assert_eq!(r.robots[0].dof, 4);
        let (exact, coarse, single, gmm) = (&pts[0], &pts[1], &pts[2], &pts[3]);
        assert_eq!((exact.targets, exact.successes), (12, 12), "{exact:?}");
        assert!(exact.position_mm.max < 1e-3, "{:?}", exact.position_mm);
        assert!(exact.converged == 12 && exact.iterations.mean >= 1.0);
        assert_eq!(coarse.successes, 0, "{coarse:?}");
        assert!(coarse.position_mm.q50 > 1.0);
        assert_eq!(
            (single.method, single.samples, single.learner.as_str()),
            (Method::Single, 7usize.pow(4), "PSOM")
        );
        // Single 7⁴ PSOM: model error well below a millimetre, and IK on the true robot within
        // a few times the model's own worst error.
        assert!(single.model.position_mean_mm() < 0.5, "{:?}", single.model);
        assert!(
            single.position_mm.q50 < 2.0 * single.model.position_max_mm(),
            "{:?}",
            single.position_mm
        );
        assert_eq!((gmm.learner.as_str(), gmm.samples), ("GMM", 2 * 200 + 1));
        assert!(gmm.position_mm.mean.is_finite());
        // Quantiles are ordered.
        for p in pts {
            let q = &p.position_mm;
            assert!(q.q50 <= q.q90 && q.q90 <= q.q99 && q.q99 <= q.max, "{q:?}");
        }
    }

    #[test]
    fn a_published_arm_from_its_urdf_is_solved_through_its_exact_basis() {
        let arm = IkRobot {
            robot: IkRobotSpec::Urdf {
                arm: ArmSpec {
                    name: "UR5e".into(),
                    urdf: "robots/ur5e.urdf".into(),
                    base: Some("base_link".into()),
                    tip: Some("tool0".into()),
                },
                range_deg: 60.0,
                prismatic_fraction: 0.5,
            },
            models: vec![grid(GridBasis::Trigonometric, &["3^3", "3^3"])],
        };
        let r = run_silent(&study(vec![arm.clone()], 10));
        let p = &r.robots[0].points[0];
        assert_eq!((r.robots[0].dof, p.samples), (6, 2 * 27 - 1));
        assert_eq!(p.successes, 10, "{p:?}");
        // A model over the wrong number of joints is refused naming the arm.
        let mut wrong = arm;
        wrong.models = vec![grid(GridBasis::Trigonometric, &["3^3", "3^2"])];
        let err = run("T", &study(vec![wrong], 2), 3, |n| {
            Task::new(ProgressMode::Silent, "T", n)
        })
        .expect_err("5 of 6 joints");
        assert!(
            err.to_string().contains("UR5e: model 1 covers 5 joints"),
            "{err}"
        );
    }
}
