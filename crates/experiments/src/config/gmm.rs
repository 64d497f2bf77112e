//! The GMM study's configuration (E5): a single Gaussian mixture against a decomposition of
//! mixtures, on grid and random data, with its validation.

use serde::{Deserialize, Serialize};
use std::fmt;

use super::common::{ConfigError, RobotSpec, check_blocks, check_positive, check_single};
use crate::grid::Grid;

/// How the GMM training inputs are arranged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Arrangement {
    /// On a grid (as the paper's Fig. 10).
    Grid,
    /// Uniform random inside the limits.
    Random,
}

impl Arrangement {
    /// Both arrangements, grid first.
    pub const ALL: [Arrangement; 2] = [Arrangement::Grid, Arrangement::Random];

    /// The name used in tables and CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Arrangement::Grid => "grid",
            Arrangement::Random => "random",
        }
    }
}

impl fmt::Display for Arrangement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// EM settings of the GMM fits (iterations and tolerance are `kinedec-gmm`'s defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmSettings {
    /// Added to covariance diagonals.
    pub reg_covar: f64,
    /// Restarts.
    pub n_init: usize,
}

/// Single GMM against a decomposition of GMMs (E5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GmmStudy {
    /// The robot (paper: 8 DOF, a = 100 mm, ±22.5°).
    pub robot: RobotSpec,
    /// Uniform random test configurations.
    pub test_points: usize,
    /// Uniform random validation configurations for choosing the component count.
    pub validation_points: usize,
    /// Grid-arranged single GMMs.
    pub single_grids: Vec<Grid>,
    /// Grid-arranged decompositions (block grids).
    pub decomposed_grids: Vec<Vec<Grid>>,
    /// Random-arranged single GMMs: sample counts.
    pub single_random: Vec<usize>,
    /// Random-arranged decompositions: samples per block, with these block sizes.
    pub decomposed_random: Vec<usize>,
    /// Block sizes of the random-arranged decomposition (paper: 4, 4).
    pub blocks: Vec<usize>,
    /// Candidate samples-per-component ratios; the count `K ≈ samples / ratio` is chosen by
    /// validation error among them.
    pub samples_per_component: Vec<f64>,
    /// Bounds on `K`.
    pub components: [usize; 2],
    /// EM settings.
    pub em: EmSettings,
}

impl GmmStudy {
    /// Checks grids and blocks against the robot, the component range and the EM settings.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.robot.validate()?;
        let n = self.robot.dof();
        check_positive(&[
            ("test_points", self.test_points),
            ("validation_points", self.validation_points),
            ("em.n_init", self.em.n_init),
        ])?;
        for (i, g) in self.single_grids.iter().enumerate() {
            check_single(format!("single_grids[{i}]"), g, n)?;
        }
        for (i, gs) in self.decomposed_grids.iter().enumerate() {
            check_blocks(format!("decomposed_grids[{i}]"), gs, n)?;
        }
        if self.blocks.contains(&0) || self.blocks.iter().sum::<usize>() != n {
            return Err(ConfigError::new(
                "blocks",
                format!("{:?} do not split {n} joints into blocks", self.blocks),
            ));
        }
        if let Some((i, _)) = self
            .single_random
            .iter()
            .chain(&self.decomposed_random)
            .enumerate()
            .find(|(_, m)| **m == 0)
        {
            let field = if i < self.single_random.len() {
                format!("single_random[{i}]")
            } else {
                format!("decomposed_random[{}]", i - self.single_random.len())
            };
            return Err(ConfigError::new(field, "sample counts must be positive"));
        }
        if let Some((i, r)) = self
            .samples_per_component
            .iter()
            .enumerate()
            .find(|(_, r)| !(r.is_finite() && **r > 0.0))
        {
            return Err(ConfigError::new(
                format!("samples_per_component[{i}]"),
                format!("{r} is not a positive ratio"),
            ));
        }
        if self.samples_per_component.is_empty() {
            return Err(ConfigError::new(
                "samples_per_component",
                "needs at least one ratio",
            ));
        }
        if self.components[0] == 0 || self.components[0] > self.components[1] {
            return Err(ConfigError::new(
                "components",
                format!("{:?} is not a range of positive counts", self.components),
            ));
        }
        if !(self.em.reg_covar.is_finite() && self.em.reg_covar >= 0.0) {
            return Err(ConfigError::new(
                "em.reg_covar",
                format!("{} is not finite and non-negative", self.em.reg_covar),
            ));
        }
        Ok(())
    }
}
