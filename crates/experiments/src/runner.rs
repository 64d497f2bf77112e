//! The generic runner: any [`Plan`] through the decomposition core, results to files, report.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use kinedec_dh::{DhRobot, presets};

use crate::Error;
use crate::arms_study;
use crate::config::{Experiment, ExperimentKind, Plan, RobotSpec};
use crate::gmm_study;
use crate::ik_study;
use crate::manifest::{self, Manifest};
use crate::noise_study;
use crate::nonrigid_study;
use crate::offline;
use crate::online;
use crate::progress::{ProgressMode, Task};
use crate::real_study;
use crate::report::{self, Summary};
use crate::results::{ExperimentResult, ResultFile, write_json};
use crate::testset::learning_error;

/// Where and how to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder (created).
    pub out: PathBuf,
    /// Progress display.
    pub progress: ProgressMode,
    /// Write `manifest.json` (with wall times) and regenerate the report after the run.
    pub report: bool,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The results, in plan order.
    pub results: Vec<ResultFile>,
    /// The summary (when the report was generated).
    pub summary: Option<Summary>,
    /// Wall time per experiment, seconds.
    pub wall_time_s: BTreeMap<String, f64>,
}

impl Outcome {
    /// Whether E1's hypothesis check passed (`None` when no experiment ran it).
    pub fn hypothesis_holds(&self) -> Option<bool> {
        self.results.iter().find_map(|r| match &r.result {
            ExperimentResult::GridStudy(g) => g.hypothesis.as_ref().map(|h| h.holds),
            _ => None,
        })
    }
}

/// The simulated robot of a spec.
pub fn robot(id: &str, spec: RobotSpec) -> Result<DhRobot, Error> {
    match spec {
        RobotSpec::PaperArm { dof } => presets::paper_arm(dof),
        RobotSpec::PaperGmmArm { dof } => presets::paper_gmm_arm(dof),
    }
    .map_err(|e| learning_error(id, e))
}

/// Runs one experiment.
pub fn run_experiment(
    e: &Experiment,
    seed: u64,
    progress: ProgressMode,
) -> Result<ExperimentResult, Error> {
    e.validate()?;
    let id = e.id.as_str();
    let task_for = |total| {
        let t = Task::new(progress, id, total);
        t.println(&format!("{id}: {}", e.title));
        t
    };
    Ok(match &e.kind {
        ExperimentKind::GridStudy(s) => {
            let robot = robot(id, s.robot)?;
            ExperimentResult::GridStudy(offline::run(id, s, &robot, seed, task_for)?)
        }
        ExperimentKind::Online(s) => {
            let robot = robot(id, s.robot)?;
            ExperimentResult::Online(online::run(id, s, &robot, seed, task_for)?)
        }
        ExperimentKind::Gmm(s) => {
            let robot = robot(id, s.robot)?;
            ExperimentResult::Gmm(gmm_study::run(id, s, &robot, seed, task_for)?)
        }
        ExperimentKind::Ik(s) => ExperimentResult::Ik(ik_study::run(id, s, seed, task_for)?),
        ExperimentKind::Arms(s) => ExperimentResult::Arms(arms_study::run(id, s, seed, task_for)?),
        ExperimentKind::NonRigid(s) => {
            ExperimentResult::NonRigid(nonrigid_study::run(id, s, seed, task_for)?)
        }
        ExperimentKind::NoiseFloor(s) => {
            let robot = robot(id, s.robot)?;
            ExperimentResult::NoiseFloor(noise_study::run(id, s, &robot, seed, task_for)?)
        }
        ExperimentKind::RealArm(s) => {
            ExperimentResult::RealArm(real_study::run(id, s, seed, task_for)?)
        }
    })
}

/// Runs every experiment of `plan` in order, writing `<id>.json` and `<id>.csv` as each
/// finishes, then `manifest.json`, the figures, `REPORT.md` and `summary.json`.
pub fn run_plan(plan: &Plan, options: &RunOptions) -> Result<Outcome, Error> {
    plan.validate()?;
    std::fs::create_dir_all(&options.out).map_err(|source| Error::Io {
        path: options.out.clone(),
        source,
    })?;
    let started = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let t0 = Instant::now();
    let mut results = Vec::new();
    let mut wall_time_s = BTreeMap::new();
    for e in &plan.experiments {
        let t = Instant::now();
        let result = run_experiment(e, plan.seed, options.progress)?;
        let file = ResultFile {
            plan: plan.name.clone(),
            seed: plan.seed,
            experiment: e.clone(),
            result,
        };
        file.write(&options.out)?;
        wall_time_s.insert(e.id.clone(), t.elapsed().as_secs_f64());
        results.push(file);
    }
    let mut summary = None;
    if options.report {
        let (git_revision, git_dirty) =
            manifest::git_state(&std::env::current_dir().unwrap_or_default());
        let m = Manifest {
            git_revision,
            git_dirty,
            plan: plan.name.clone(),
            seed: plan.seed,
            experiments: plan.experiments.iter().map(|e| e.id.clone()).collect(),
            wall_time_s: wall_time_s.clone(),
            total_wall_time_s: t0.elapsed().as_secs_f64(),
            threads: rayon::current_num_threads(),
            crate_versions: manifest::crate_versions(),
            rustc: manifest::rustc_version(),
            started_unix_s: started,
        };
        write_json(&options.out.join("manifest.json"), &m)?;
        summary = Some(report::generate(&options.out)?);
    }
    Ok(Outcome {
        results,
        summary,
        wall_time_s,
    })
}
