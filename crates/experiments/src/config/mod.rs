//! The plan schema: a [`Plan`] is a master seed and a list of [`Experiment`]s, each one kind of
//! study; the built-in `full` and `quick` plans are the JSON files in `plans/` of this crate.
//!
//! Each kind of study owns one module here with its configuration type and that type's
//! `validate` (which names the offending field); [`ExperimentKind`] has one variant per kind.
//! A new kind of study is one new module, one variant, and its runner and report module.
//!
//! Plans are read with field paths in their errors (`experiments[2].kind.online.rates: …`), so
//! a user's own plan file (`cargo xtask reproduce --plan my_plan.json`) fails with one line
//! naming the file and the field.

mod arms;
mod common;
mod gmm;
mod ik;
mod noise;
mod nonrigid;
mod offline;
mod online;
mod real;

use serde::{Deserialize, Serialize};
use std::path::Path;

pub use arms::{ArmSpec, ArmsStudy, BasisSweep, MAX_ARM_SAMPLES};
pub use common::{ConfigError, GridBasis, Method, NoiseSpec, Reference, RobotSpec};
pub use gmm::{Arrangement, EmSettings, GmmStudy};
pub use ik::{IkModel, IkRobot, IkRobotSpec, IkStudy, IkSuccess};
pub use noise::{NoiseFloorStudy, NoiseGoal, NoiseLearner, NoiseLevel, NoiseMethod};
pub use nonrigid::{
    ArmSource, LearnedMethod, MAX_NONRIGID_SAMPLES, NonRigidArm, NonRigidStudy, Variant,
};
pub use offline::{
    GridStudy, GridVariant, HypothesisSpec, LeastSquaresSpec, MAX_LEAST_SQUARES_NODES,
    VariantLearner,
};
pub use online::{Deformation, OnlineStudy};
pub use real::{ModelKind, RealArmStudy, RealGoals, RealReference, TransferSet};

use crate::Error;

/// The paper's settings (docs/THEORY.md §7), sized to finish in under 15 minutes on 2 cores.
const FULL: &str = include_str!("../../plans/full.json");
/// The same pipeline on smaller grids and fewer seeds: under 2 minutes on 2 cores, and still
/// enough single grids with `ns ≥ 1000` for a meaningful hypothesis check.
const QUICK: &str = include_str!("../../plans/quick.json");

/// A whole run: a master seed and the experiments to run, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// `full` or `quick` (or a user's name for a custom plan).
    pub name: String,
    /// Master seed; every task's seed is derived from it ([`crate::seeds`]).
    pub seed: u64,
    /// The experiments.
    pub experiments: Vec<Experiment>,
}

/// One experiment: an id (`E1` …), a title, what to run, and numbers to compare with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Short id used for file names and `--only`: a capital letter and digits, e.g. `E1`.
    pub id: String,
    /// Human-readable title, e.g. `Table I, Figs 2–5: 8 DOF offline`.
    pub title: String,
    /// What to run.
    pub kind: ExperimentKind,
    /// Numbers measured elsewhere that the report sets beside ours.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub references: Vec<Reference>,
}

/// The kinds of study the runner knows, one variant (and one config module) each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExperimentKind {
    /// Offline precision against samples, single grid learner against a decomposition (E1, E2,
    /// and the studies beyond the paper T1–T4).
    GridStudy(GridStudy),
    /// Online adaptation to a deformed robot (E3, E4).
    Online(OnlineStudy),
    /// Gaussian mixtures, single against decomposition (E5).
    Gmm(GmmStudy),
    /// Inverse kinematics on learned models, scored on the true robot (docs/THEORY.md §3).
    Ik(IkStudy),
    /// The published arms (URDF), single map against decompositions (docs/THEORY.md §8).
    Arms(ArmsStudy),
    /// Arms that are not rigid, and parametric calibration against learning
    /// (docs/THEORY.md §8).
    NonRigid(NonRigidStudy),
    /// Precision against movements under tracker noise, and the headline run that the command
    /// line reproduces (docs/THEORY.md §11).
    NoiseFloor(NoiseFloorStudy),
    /// A real robot's measurement campaign: calibration against learning from free
    /// observations, positions only (R1).
    RealArm(RealArmStudy),
}

impl ExperimentKind {
    /// The variant's name in plan files (`grid_study`, `online`, `gmm`, `ik`, `arms`).
    pub fn name(&self) -> &'static str {
        match self {
            ExperimentKind::GridStudy(_) => "grid_study",
            ExperimentKind::Online(_) => "online",
            ExperimentKind::Gmm(_) => "gmm",
            ExperimentKind::Ik(_) => "ik",
            ExperimentKind::Arms(_) => "arms",
            ExperimentKind::NonRigid(_) => "non_rigid",
            ExperimentKind::NoiseFloor(_) => "noise_floor",
            ExperimentKind::RealArm(_) => "real_arm",
        }
    }

    /// The study's own validation.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self {
            ExperimentKind::GridStudy(s) => s.validate(),
            ExperimentKind::Online(s) => s.validate(),
            ExperimentKind::Gmm(s) => s.validate(),
            ExperimentKind::Ik(s) => s.validate(),
            ExperimentKind::Arms(s) => s.validate(),
            ExperimentKind::NonRigid(s) => s.validate(),
            ExperimentKind::NoiseFloor(s) => s.validate(),
            ExperimentKind::RealArm(s) => s.validate(),
        }
    }
}

/// The plans shipped with the harness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Builtin {
    /// `plans/full.json`: the paper's settings.
    Full,
    /// `plans/quick.json`: the same pipeline on smaller grids (CI runs it).
    Quick,
}

impl Builtin {
    /// The plan file's name and text.
    pub fn source(self) -> (&'static str, &'static str) {
        match self {
            Builtin::Full => ("plans/full.json", FULL),
            Builtin::Quick => ("plans/quick.json", QUICK),
        }
    }
}

/// Whether `id` can name result files (`E1.json`): a capital letter followed by digits.
pub fn is_experiment_id(id: &str) -> bool {
    let mut c = id.chars();
    c.next().is_some_and(|f| f.is_ascii_uppercase())
        && id.len() > 1
        && c.all(|d| d.is_ascii_digit())
}

impl Experiment {
    /// Checks the id, the study's parameters and the references; the error's field path is
    /// relative to the experiment (`kind.online.rates`).
    pub fn check(&self) -> Result<(), ConfigError> {
        if !is_experiment_id(&self.id) {
            return Err(ConfigError::new(
                "id",
                format!(
                    "'{}' is not an experiment id (a capital letter and digits, e.g. E1)",
                    self.id
                ),
            ));
        }
        self.kind.validate().map_err(|e| {
            ConfigError::new(
                format!("kind.{}.{}", self.kind.name(), e.field),
                format!("experiment {}: {}", self.id, e.reason),
            )
        })?;
        for (i, r) in self.references.iter().enumerate() {
            r.validate().map_err(|e| {
                ConfigError::new(
                    format!("references[{i}].{}", e.field),
                    format!("experiment {}: {}", self.id, e.reason),
                )
            })?;
        }
        Ok(())
    }

    /// [`Experiment::check`] as the harness's error.
    pub fn validate(&self) -> Result<(), Error> {
        self.check().map_err(|e| Error::BadConfig {
            id: self.id.clone(),
            field: e.field,
            reason: e.reason,
        })
    }
}

impl Plan {
    /// A built-in plan, parsed and validated.
    pub fn builtin(which: Builtin) -> Result<Self, Error> {
        let (name, text) = which.source();
        Self::from_json(text, name)
    }

    /// The full plan with master seed `seed`.
    pub fn full(seed: u64) -> Result<Self, Error> {
        Ok(Self::builtin(Builtin::Full)?.with_seed(seed))
    }

    /// The quick plan with master seed `seed`.
    pub fn quick(seed: u64) -> Result<Self, Error> {
        Ok(Self::builtin(Builtin::Quick)?.with_seed(seed))
    }

    /// Parses and validates a plan from JSON; errors name `source` (a file name) and the
    /// field path, e.g. `experiments[2].kind.online.rates`.
    pub fn from_json(text: &str, source: &str) -> Result<Self, Error> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let plan: Plan = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            Error::BadPlan {
                file: source.to_owned(),
                path: if path == "." {
                    "(top level)".into()
                } else {
                    path
                },
                reason: e.into_inner().to_string(),
            }
        })?;
        plan.check().map_err(|e| Error::BadPlan {
            file: source.to_owned(),
            path: e.field,
            reason: e.reason,
        })?;
        Ok(plan)
    }

    /// Reads, parses and validates a plan file.
    pub fn load(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// The same plan with another master seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The plan as pretty JSON, the form of the files in `plans/`.
    pub fn to_json(&self) -> String {
        // A plan holds only strings, numbers, lists and maps with string keys: it serialises.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Keeps only the experiments whose ids are listed (case-insensitive), in plan order.
    pub fn only(mut self, ids: &[String]) -> Result<Self, Error> {
        let known: Vec<String> = self.experiments.iter().map(|e| e.id.clone()).collect();
        for id in ids {
            if !known.iter().any(|k| k.eq_ignore_ascii_case(id)) {
                return Err(Error::UnknownExperiment {
                    id: id.clone(),
                    known: known.join(","),
                });
            }
        }
        self.experiments
            .retain(|e| ids.iter().any(|id| id.eq_ignore_ascii_case(&e.id)));
        Ok(self)
    }

    /// Checks every experiment and that ids are distinct; the field path is relative to the
    /// plan (`experiments[2].kind.online.rates`).
    pub fn check(&self) -> Result<(), ConfigError> {
        for (i, e) in self.experiments.iter().enumerate() {
            e.check().map_err(|err| {
                ConfigError::new(format!("experiments[{i}].{}", err.field), err.reason)
            })?;
            if let Some(j) = self.experiments[..i].iter().position(|o| o.id == e.id) {
                return Err(ConfigError::new(
                    format!("experiments[{i}].id"),
                    format!("'{}' is also the id of experiments[{j}]", e.id),
                ));
            }
        }
        Ok(())
    }

    /// [`Plan::check`] as the harness's error.
    pub fn validate(&self) -> Result<(), Error> {
        self.check().map_err(|e| Error::BadPlan {
            file: format!("plan '{}'", self.name),
            path: e.field,
            reason: e.reason,
        })
    }
}

#[cfg(test)]
mod tests;
