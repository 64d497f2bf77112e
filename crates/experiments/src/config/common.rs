//! Pieces every study's configuration shares: the robot, the grid basis, observation noise,
//! the two methods compared, reference numbers, and the error a study's validation returns.

use serde::{Deserialize, Serialize};
use std::fmt;

use crate::grid::{Grid, blocks_label};

/// What is wrong with one field of a study's configuration: the field's path inside the study
/// (`rates`, `least_squares.per_node`, `single[3]`) and the reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigError {
    /// Path of the offending field inside the study's configuration.
    pub field: String,
    /// What is wrong with it, with the offending value.
    pub reason: String,
}

impl ConfigError {
    /// An error for `field`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.reason)
    }
}

/// Which simulated robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotSpec {
    /// `n` segments with α = 90°, a = 200 mm, d = 0, joints ±45° (docs/THEORY.md §7).
    PaperArm {
        /// Number of joints.
        dof: usize,
    },
    /// The GMM variant: a = 100 mm, joints ±22.5°.
    PaperGmmArm {
        /// Number of joints.
        dof: usize,
    },
}

impl RobotSpec {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        match *self {
            RobotSpec::PaperArm { dof } | RobotSpec::PaperGmmArm { dof } => dof,
        }
    }

    /// A label for reports.
    pub fn label(&self) -> String {
        match *self {
            RobotSpec::PaperArm { dof } => {
                format!("paper arm, {dof} DOF (a = 200 mm, α = 90°, ±45°)")
            }
            RobotSpec::PaperGmmArm { dof } => {
                format!("paper GMM arm, {dof} DOF (a = 100 mm, α = 90°, ±22.5°)")
            }
        }
    }

    /// Checks that the robot has joints (field `robot`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.dof() == 0 {
            return Err(ConfigError::new(
                "robot",
                "the robot needs at least one joint",
            ));
        }
        Ok(())
    }
}

/// The per-joint basis of a grid learner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GridBasis {
    /// The paper's PSOM: Lagrange polynomials on equidistant nodes, ends included.
    Equidistant,
    /// C-PSOM: Lagrange polynomials on Chebyshev zeros.
    Chebyshev,
    /// The exact trigonometric basis `1, cos θ, sin θ` (docs/THEORY.md §8).
    Trigonometric,
}

impl GridBasis {
    /// A label for reports.
    pub fn label(&self) -> &'static str {
        match self {
            GridBasis::Equidistant => "PSOM",
            GridBasis::Chebyshev => "C-PSOM",
            GridBasis::Trigonometric => "trigonometric grid",
        }
    }
}

/// Gaussian observation noise of the simulated robot while learning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Standard deviation of the position noise per axis, mm.
    pub position_mm: f64,
    /// Standard deviation of the orientation noise, degrees.
    pub orientation_deg: f64,
}

impl NoiseSpec {
    /// Checks that both deviations are finite and not negative (field `noise`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, v) in [
            ("position_mm", self.position_mm),
            ("orientation_deg", self.orientation_deg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::new(
                    format!("noise.{name}"),
                    format!("{v} is not a finite, non-negative standard deviation"),
                ));
            }
        }
        Ok(())
    }
}

/// The two ways of learning the robot that every study compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// One learner over all joints.
    Single,
    /// One learner per block of joints (docs/THEORY.md §2).
    Decomposition,
}

impl Method {
    /// Both methods, single first.
    pub const ALL: [Method; 2] = [Method::Single, Method::Decomposition];

    /// The name used in tables and CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Single => "single",
            Method::Decomposition => "decomposition",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A number measured elsewhere (the paper, an independent implementation) that the report sets
/// beside ours. A reference is matched to our model of the same method (and arrangement, when
/// given) by `label` and `samples` (±1: counts differ by the reference movement), by `samples`
/// alone when it has no label, or by the nearest `samples` when `nearest` is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Who measured it, e.g. `paper, Table I`.
    pub source: String,
    /// The method of the model.
    pub method: Method,
    /// The model's label in our notation (`3⁸`, `4⁴+4⁴`), when the reference names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// How the training data was arranged (GMM studies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arrangement: Option<crate::config::Arrangement>,
    /// The model's samples (robot movements).
    pub samples: f64,
    /// Match our model with the nearest sample count (on a log scale) instead of the same one,
    /// for a reference stated as "at about 10⁶ samples".
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub nearest: bool,
    /// The model's mean position error, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub precision_mm: Option<f64>,
    /// For a single map: the decomposition's samples at the same precision.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matched_samples: Option<f64>,
}

impl Reference {
    /// Checks the numbers (field `references[i]` is added by the caller).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.source.trim().is_empty() {
            return Err(ConfigError::new("source", "must name who measured it"));
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.samples) {
            return Err(ConfigError::new(
                "samples",
                format!("{} is not a positive sample count", self.samples),
            ));
        }
        for (name, v) in [
            ("precision_mm", self.precision_mm),
            ("matched_samples", self.matched_samples),
        ] {
            if let Some(v) = v.filter(|v| !positive(*v)) {
                return Err(ConfigError::new(name, format!("{v} is not positive")));
            }
        }
        if self.precision_mm.is_none() && self.matched_samples.is_none() {
            return Err(ConfigError::new(
                "precision_mm",
                "a reference needs precision_mm, matched_samples or both",
            ));
        }
        Ok(())
    }
}

/// Checks that a single learner's grid covers all `dof` joints.
pub(crate) fn check_single(field: String, grid: &Grid, dof: usize) -> Result<(), ConfigError> {
    if grid.dof() != dof {
        return Err(ConfigError::new(
            field,
            format!("grid {grid} has {} joints, the robot has {dof}", grid.dof()),
        ));
    }
    Ok(())
}

/// Checks that a decomposition's block grids cover all `dof` joints together.
pub(crate) fn check_blocks(field: String, grids: &[Grid], dof: usize) -> Result<(), ConfigError> {
    let total: usize = grids.iter().map(Grid::dof).sum();
    if grids.is_empty() || total != dof {
        return Err(ConfigError::new(
            field,
            format!(
                "block grids {} cover {total} joints, the robot has {dof}",
                blocks_label(grids)
            ),
        ));
    }
    Ok(())
}

/// Checks that every count named in `fields` is positive.
pub(crate) fn check_positive(fields: &[(&str, usize)]) -> Result<(), ConfigError> {
    match fields.iter().find(|(_, v)| *v == 0) {
        Some((name, _)) => Err(ConfigError::new(*name, "must be positive")),
        None => Ok(()),
    }
}
