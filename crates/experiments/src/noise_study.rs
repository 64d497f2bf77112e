//! The noise-floor study (docs/THEORY.md §11): how the error of a learned model falls with the
//! number of movements when every observation carries tracker noise, per learning method, and
//! the headline run with the exact `kinedec learn` command that reproduces it.
//!
//! Every run learns on a fresh simulated robot whose observations carry Gaussian noise, seeded
//! the way the command line seeds it (`--seed s`: training inputs from `s`, the noise from
//! `ObservationNoise::stream_seed(s)`), so the headline run and its command are the same
//! computation; the models are scored on the noise-free robot.

use kinedec_core::{
    Blocks, Decomposed, ErrorStats, LearnOptions, PrefixMode, RefineOptions, learn, seeded_rng,
};
use kinedec_dh::{DhRobot, ObservationNoise, SimulatedRobot};
use kinedec_learners::{AnyModel, AnySpec};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

use crate::Error;
use crate::config::{GridBasis, NoiseFloorStudy, NoiseLearner, NoiseMethod, RobotSpec};
use crate::grid::Grid;
use crate::learners::{Inputs, gmm_spec, grid_spec, least_squares_spec};
use crate::progress::Task;
use crate::seeds::derive_seed;
use crate::testset::{TestSet, learning_error};

/// One learned model of the study and its error on the true robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoisePoint {
    /// Index into the study's levels.
    pub level: usize,
    /// Index into the study's methods.
    pub method: usize,
    /// The movement budget asked for.
    pub budget: usize,
    /// Repetition (0-based).
    pub repetition: usize,
    /// Robot movements made (reference movements included).
    pub samples: usize,
    /// Error on the test set.
    pub stats: ErrorStats,
}

/// The headline run: its noise, error and the `kinedec learn` arguments that reproduce it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseFloorClaim {
    /// Position noise per axis, metres (as given to `--noise`).
    pub sigma_m: f64,
    /// Orientation noise per rotation-vector component, radians.
    pub sigma_rad: f64,
    /// Mean position error on the test set, mm.
    pub mean_mm: f64,
    /// Mean orientation error, degrees.
    pub orientation_mean_deg: f64,
    /// Robot movements made.
    pub samples: usize,
    /// `kinedec learn …` with every argument (the model goes to `--out noise-floor.json`).
    pub command: Vec<String>,
    /// The precision aimed at, mm.
    pub target_mm: f64,
}

/// What the study measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseFloorResult {
    /// The robot's label.
    pub robot: String,
    /// Every run, in the order levels × methods × budgets × repetitions.
    pub points: Vec<NoisePoint>,
    /// The headline run.
    pub goal: NoiseFloorClaim,
}

impl NoiseFloorResult {
    /// The CSV form: one row per run (the headline run is in the JSON).
    pub fn to_csv(&self) -> String {
        let mut out =
            String::from("level,method,budget,repetition,samples,mean_mm,q95_mm,max_mm,mean_deg\n");
        for p in &self.points {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{}",
                p.level,
                p.method,
                p.budget,
                p.repetition,
                p.samples,
                p.stats.position_mean_mm(),
                p.stats.position_q95 * 1e3,
                p.stats.position_max * 1e3,
                p.stats.orientation_mean.to_degrees()
            );
        }
        out
    }
}

/// The `kinedec` preset name of a study robot.
fn preset(robot: RobotSpec) -> String {
    match robot {
        RobotSpec::PaperArm { dof } => format!("paper-arm-{dof}"),
        RobotSpec::PaperGmmArm { dof } => format!("paper-gmm-arm-{dof}"),
    }
}

/// The weight of rotation residuals in the refinement: `σ_position / σ_orientation` (m/rad).
fn rotation_weight(noise: ObservationNoise) -> f64 {
    noise.position_sigma / noise.orientation_sigma
}

/// Learns `method` from `budget` movements of `robot` observed with `noise`, seeded as
/// `kinedec learn --seed seed` seeds it.
pub fn learn_run(
    id: &str,
    robot: &DhRobot,
    method: &NoiseMethod,
    noise: ObservationNoise,
    budget: usize,
    seed: u64,
) -> Result<Decomposed<AnyModel>, Error> {
    let blocks = Blocks::from_sizes(&method.blocks).map_err(|e| learning_error(id, e))?;
    let per = method.per_block(budget);
    let specs = method
        .blocks
        .iter()
        .map(|&k| {
            Ok(match &method.learner {
                NoiseLearner::Grid { basis, nodes } => {
                    least_squares_spec(grid_spec(*basis, &Grid::uniform(*nodes, k)?), per).into()
                }
                NoiseLearner::Gmm { components, em } => {
                    gmm_spec(&Inputs::Random(per), *components, em).into()
                }
            })
        })
        .collect::<Result<Vec<AnySpec>, Error>>()?;
    let mut options = LearnOptions::new(blocks);
    if method.per_sample_prefix {
        options = options.prefix_mode(PrefixMode::PerSample);
    }
    if let Some(k) = method.reference_observations {
        options = options.reference_observations(k);
    }
    if let Some(sweeps) = method.refine {
        options = options.refine(RefineOptions::new(sweeps, rotation_weight(noise)));
    }
    let mut sim =
        SimulatedRobot::with_noise(robot.clone(), noise, ObservationNoise::stream_seed(seed))
            .map_err(|e| learning_error(id, e))?;
    learn(&mut sim, &specs, &options, &mut seeded_rng(seed)).map_err(|e| learning_error(id, e))
}

/// The `kinedec learn` arguments of [`learn_run`] for a grid method (`None` for a GMM).
pub fn command(
    robot: RobotSpec,
    method: &NoiseMethod,
    noise: ObservationNoise,
    budget: usize,
    seed: u64,
) -> Option<Vec<String>> {
    let NoiseLearner::Grid { basis, nodes } = method.learner else {
        return None;
    };
    let learner = match basis {
        GridBasis::Equidistant => "psom",
        GridBasis::Chebyshev => "psom-chebyshev",
        GridBasis::Trigonometric => "psom-trig",
    };
    let blocks: Vec<String> = method.blocks.iter().map(usize::to_string).collect();
    let mut c: Vec<String> = [
        "kinedec",
        "learn",
        "--preset",
        &preset(robot),
        "--learner",
        learner,
        "--nodes",
        &nodes.to_string(),
        "--blocks",
        &blocks.join(","),
        "--samples",
        &method.per_block(budget).to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if method.per_sample_prefix {
        c.push("--per-sample-prefix".into());
    }
    if let Some(k) = method.reference_observations {
        c.extend(["--reference-observations".into(), k.to_string()]);
    }
    if let Some(sweeps) = method.refine {
        c.extend([
            "--refine".into(),
            sweeps.to_string(),
            "--refine-weight".into(),
            rotation_weight(noise).to_string(),
        ]);
    }
    c.extend([
        "--noise".into(),
        format!("{},{}", noise.position_sigma, noise.orientation_sigma),
        "--seed".into(),
        seed.to_string(),
        "--out".into(),
        "noise-floor.json".into(),
    ]);
    Some(c)
}

/// Runs the headline run alone (what the summary's `noise_floor` states), on the study's test
/// set for master seed `master`.
pub fn goal(id: &str, study: &NoiseFloorStudy, master: u64) -> Result<NoiseFloorClaim, Error> {
    let robot = crate::runner::robot(id, study.robot)?;
    let test = TestSet::new(id, &robot, study.test_points, master, &format!("{id}/test"))?;
    goal_on(id, study, &robot, &test)
}

fn goal_on(
    id: &str,
    study: &NoiseFloorStudy,
    robot: &DhRobot,
    test: &TestSet,
) -> Result<NoiseFloorClaim, Error> {
    let g = &study.goal;
    let method = study
        .methods
        .get(g.method)
        .ok_or_else(|| learning_error(id, format!("goal method {} does not exist", g.method)))?;
    let noise = ObservationNoise {
        position_sigma: g.sigma_m,
        orientation_sigma: g.sigma_rad,
    };
    let model = learn_run(id, robot, method, noise, g.samples, g.seed)?;
    let stats = test.evaluate(id, &model)?;
    let command = command(study.robot, method, noise, g.samples, g.seed)
        .ok_or_else(|| learning_error(id, "the goal method has no command line"))?;
    Ok(NoiseFloorClaim {
        sigma_m: g.sigma_m,
        sigma_rad: g.sigma_rad,
        mean_mm: stats.position_mean_mm(),
        orientation_mean_deg: stats.orientation_mean.to_degrees(),
        samples: model.samples(),
        command,
        target_mm: g.target_mm,
    })
}

/// Runs the study: every level × method × budget × repetition in parallel (per-run seeds from
/// the master seed), then the headline run.
pub fn run(
    id: &str,
    study: &NoiseFloorStudy,
    robot: &DhRobot,
    master: u64,
    task_for: impl FnOnce(u64) -> Task,
) -> Result<NoiseFloorResult, Error> {
    let test = TestSet::new(id, robot, study.test_points, master, &format!("{id}/test"))?;
    let mut runs = Vec::new();
    for (l, level) in study.levels.iter().enumerate() {
        for &m in &level.methods {
            for &budget in &study.samples {
                for rep in 0..study.seeds {
                    runs.push((l, m, budget, rep));
                }
            }
        }
    }
    let task = task_for(runs.len() as u64 + 1);
    let points = runs
        .par_iter()
        .with_max_len(1)
        .map(|&(l, m, budget, rep)| {
            let level = &study.levels[l];
            let method = &study.methods[m];
            let noise = ObservationNoise {
                position_sigma: level.noise.position_mm * 1e-3,
                orientation_sigma: level.noise.orientation_deg.to_radians(),
            };
            let seed = derive_seed(master, &format!("{id}/l{l}/m{m}/n{budget}"), rep as u64);
            let model = learn_run(id, robot, method, noise, budget, seed)?;
            let stats = test.evaluate(id, &model)?;
            task.inc(
                1,
                &format!(
                    "{} at {} mm, {}°, {} movements: {} mm",
                    method.label,
                    level.noise.position_mm,
                    level.noise.orientation_deg,
                    model.samples(),
                    crate::report::mm(stats.position_mean_mm())
                ),
            );
            Ok(NoisePoint {
                level: l,
                method: m,
                budget,
                repetition: rep,
                samples: model.samples(),
                stats,
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    let goal = goal_on(id, study, robot, &test)?;
    task.inc(
        1,
        &format!("headline run: {} mm", crate::report::mm(goal.mean_mm)),
    );
    task.finish();
    Ok(NoiseFloorResult {
        robot: study.robot.label(),
        points,
        goal,
    })
}

/// The least-squares slope of `ln y` against `ln x` (the exponent `b` of `y ∝ x^b`), `None`
/// with fewer than two distinct `x` or a non-positive value.
pub fn loglog_slope(points: &[(f64, f64)]) -> Option<f64> {
    if points.iter().any(|&(x, y)| !(x > 0.0 && y > 0.0)) {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| {
        (a + x.ln() / n, b + y.ln() / n)
    });
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(a, b), &(x, y)| {
        let dx = x.ln() - mx;
        (a + dx * (y.ln() - my), b + dx * dx)
    });
    (sxx > 1e-12).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loglog_slope_recovers_power_laws() {
        for b in [-0.5, -1.0, 0.3] {
            let pts: Vec<(f64, f64)> = [100.0, 300.0, 1000.0, 5000.0]
                .iter()
                .map(|&x: &f64| (x, 2.5 * x.powf(b)))
                .collect();
            let s = loglog_slope(&pts).unwrap();
            assert!((s - b).abs() < 1e-12, "{s} vs {b}");
        }
        assert_eq!(loglog_slope(&[(10.0, 1.0), (10.0, 2.0)]), None);
        assert_eq!(loglog_slope(&[(10.0, 1.0), (20.0, 0.0)]), None);
    }
}
