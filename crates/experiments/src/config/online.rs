//! The online study's configuration (E3, E4): Algorithm 3 after a deformation of the robot,
//! against the single learner's NLMS, with its validation.

use serde::{Deserialize, Serialize};

use super::common::{ConfigError, RobotSpec, check_blocks, check_positive, check_single};
use crate::grid::Grid;

/// A deformation of the robot after the offline models were learned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Deformation {
    /// The last link (tool) longer by this many metres along its x axis (E3: 0.4 m).
    ToolExtension {
        /// Extra length, metres.
        metres: f64,
    },
    /// The same constant offset on every encoder (E4: 10° = 0.1745 rad).
    EncoderOffsets {
        /// Offset, radians.
        radians: f64,
    },
}

impl Deformation {
    /// A label for reports.
    pub fn label(&self) -> String {
        match *self {
            Deformation::ToolExtension { metres } => {
                format!("last link {:+.0} mm", metres * 1e3)
            }
            Deformation::EncoderOffsets { radians } => {
                format!("{:+.1}° on every encoder", radians.to_degrees())
            }
        }
    }
}

/// Online adaptation (Algorithm 3) after a deformation, against the single learner's NLMS.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OnlineStudy {
    /// The intact robot the offline models are learned on.
    pub robot: RobotSpec,
    /// What changes afterwards.
    pub deformation: Deformation,
    /// The single PSOM's grid (paper: 5⁵).
    pub single: Grid,
    /// The decomposition's block grids (paper: 5³ + 5²).
    pub decomposed: Vec<Grid>,
    /// Online samples per run (paper: 1500).
    pub samples: usize,
    /// Evaluate the test error every this many samples.
    pub eval_every: usize,
    /// Uniform random test configurations.
    pub test_points: usize,
    /// Independent runs (sample sequences); curves are mean ± std over them.
    pub seeds: usize,
    /// Per-block rates of Algorithm 3 with all blocks learning (paper: 0.5, 0.5).
    pub rates: Vec<f64>,
    /// Rates tried when only one block learns (best reported).
    pub only_rates: Vec<f64>,
    /// Rates tried for the single PSOM's NLMS (paper's fairness: best of 0.25, 0.5, 1).
    pub single_rates: Vec<f64>,
}

impl OnlineStudy {
    /// Checks grids against the robot, one rate per block, rates in `(0, 1]`, positive counts.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.robot.validate()?;
        let n = self.robot.dof();
        check_single("single".into(), &self.single, n)?;
        check_blocks("decomposed".into(), &self.decomposed, n)?;
        if self.rates.len() != self.decomposed.len() {
            return Err(ConfigError::new(
                "rates",
                format!(
                    "{} rates for {} blocks",
                    self.rates.len(),
                    self.decomposed.len()
                ),
            ));
        }
        check_positive(&[
            ("samples", self.samples),
            ("eval_every", self.eval_every),
            ("seeds", self.seeds),
            ("test_points", self.test_points),
        ])?;
        if self.single_rates.is_empty() {
            return Err(ConfigError::new("single_rates", "needs at least one rate"));
        }
        for (name, rates) in [
            ("rates", &self.rates),
            ("only_rates", &self.only_rates),
            ("single_rates", &self.single_rates),
        ] {
            if let Some((i, r)) = rates
                .iter()
                .enumerate()
                .find(|(_, r)| !(**r > 0.0 && **r <= 1.0))
            {
                return Err(ConfigError::new(
                    format!("{name}[{i}]"),
                    format!("rate {r} is outside (0, 1]"),
                ));
            }
        }
        let bad = match self.deformation {
            Deformation::ToolExtension { metres: v } => ("deformation.tool_extension.metres", v),
            Deformation::EncoderOffsets { radians: v } => {
                ("deformation.encoder_offsets.radians", v)
            }
        };
        if !bad.1.is_finite() {
            return Err(ConfigError::new(bad.0, format!("{} is not finite", bad.1)));
        }
        Ok(())
    }
}
