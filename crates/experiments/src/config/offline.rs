//! The offline grid study's configuration (E1, E2, T1–T4): precision against samples, a single
//! grid learner against a decomposition, with its validation.

use serde::{Deserialize, Serialize};

use super::common::{
    ConfigError, GridBasis, NoiseSpec, RobotSpec, check_blocks, check_positive, check_single,
};
use crate::grid::Grid;

/// Offline precision against samples: a single grid learner over `single` grids, and a
/// decomposition over `decomposed` (one grid per block; block sizes are the grids' lengths).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridStudy {
    /// The robot.
    pub robot: RobotSpec,
    /// The learner's basis.
    pub basis: GridBasis,
    /// Uniform random test configurations.
    pub test_points: usize,
    /// The single learner's grids (each over all joints).
    pub single: Vec<Grid>,
    /// The decomposition's grids, one list of block grids per point of the curve.
    pub decomposed: Vec<Vec<Grid>>,
    /// Run the hypothesis check on the two curves (E1).
    pub hypothesis: Option<HypothesisSpec>,
    /// Gaussian observation noise on the training movements (the test set stays exact).
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// Least-squares fits from more random movements than nodes, besides the interpolating
    /// grids above (docs/THEORY.md §8).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub least_squares: Option<LeastSquaresSpec>,
    /// Decompositions learned with the exact trigonometric basis (docs/THEORY.md §8), besides
    /// the study's own basis (block grids, normally 3 nodes per revolute joint).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exact: Vec<Vec<Grid>>,
    /// The paper's other grid learners (C-PSOM, local PSOM) on grids of the study, at equal
    /// samples: each a series beside the study's own basis.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<GridVariant>,
}

/// Another grid learner on the same grids as the study's own basis, so at the same samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridVariant {
    /// The learner.
    pub learner: VariantLearner,
    /// Single grids (each over all joints).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub single: Vec<Grid>,
    /// Decompositions (block grids).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub decomposed: Vec<Vec<Grid>>,
}

/// The grid learners a [`GridVariant`] can be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VariantLearner {
    /// C-PSOM: Lagrange polynomials on Chebyshev zeros (same node counts).
    Chebyshev,
    /// Local PSOM: the equidistant grid evaluated on the `window` nearest nodes per axis.
    Local {
        /// Nodes per axis of the window (even, at least 2: a continuous map).
        window: usize,
    },
}

impl VariantLearner {
    /// A label for reports, e.g. `C-PSOM` or `local PSOM (m = 4)`.
    pub fn label(&self) -> String {
        match self {
            VariantLearner::Chebyshev => GridBasis::Chebyshev.label().to_owned(),
            VariantLearner::Local { window } => format!("local PSOM (m = {window})"),
        }
    }
}

/// Settings of the hypothesis check (docs/THEORY.md §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HypothesisSpec {
    /// Only single grids with at least this many samples count.
    pub min_ns: f64,
    /// Accepted band of the mean ratio.
    pub band: [f64; 2],
    /// Fewest counted rows for the check to be meaningful.
    pub min_rows: usize,
}

/// Least-squares PSOM fits (docs/THEORY.md §8): every block (or the single map) is fitted from
/// `per_node × nodes` uniformly random movements instead of one movement per node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeastSquaresSpec {
    /// Movements per node, e.g. 4 and 16: one series of models per entry.
    pub per_node: Vec<usize>,
    /// Single grids (at most 10 000 nodes: the fit is a dense `N × N` solve).
    pub single: Vec<Grid>,
    /// Decompositions (block grids).
    pub decomposed: Vec<Vec<Grid>>,
}

/// Largest single map a least-squares fit accepts: its normal equations are a dense `N × N`
/// matrix.
pub const MAX_LEAST_SQUARES_NODES: usize = 10_000;

impl GridStudy {
    /// Checks grid lengths against the robot, the test set, the hypothesis band, the noise and
    /// the least-squares settings.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.robot.validate()?;
        let n = self.robot.dof();
        check_positive(&[("test_points", self.test_points)])?;
        if self.single.is_empty() && self.decomposed.is_empty() && self.exact.is_empty() {
            return Err(ConfigError::new(
                "decomposed",
                "the study has no model: give single, decomposed or exact grids",
            ));
        }
        for (i, g) in self.single.iter().enumerate() {
            check_single(format!("single[{i}]"), g, n)?;
        }
        for (i, gs) in self.decomposed.iter().enumerate() {
            check_blocks(format!("decomposed[{i}]"), gs, n)?;
        }
        for (i, gs) in self.exact.iter().enumerate() {
            check_blocks(format!("exact[{i}]"), gs, n)?;
        }
        for (v, variant) in self.variants.iter().enumerate() {
            let field = format!("variants[{v}]");
            if let VariantLearner::Local { window } = variant.learner
                && (window < 2 || !window.is_multiple_of(2))
            {
                return Err(ConfigError::new(
                    format!("{field}.learner.local.window"),
                    format!("{window} must be even and at least 2 (a continuous map)"),
                ));
            }
            if variant.single.is_empty() && variant.decomposed.is_empty() {
                return Err(ConfigError::new(
                    format!("{field}.decomposed"),
                    "the variant has no model: give single or decomposed grids",
                ));
            }
            for (i, g) in variant.single.iter().enumerate() {
                check_single(format!("{field}.single[{i}]"), g, n)?;
            }
            for (i, gs) in variant.decomposed.iter().enumerate() {
                check_blocks(format!("{field}.decomposed[{i}]"), gs, n)?;
            }
        }
        if let Some(h) = &self.hypothesis {
            let [lo, hi] = h.band;
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(ConfigError::new(
                    "hypothesis.band",
                    format!("[{lo}, {hi}] is not a finite interval"),
                ));
            }
            if h.min_ns.is_nan() {
                return Err(ConfigError::new("hypothesis.min_ns", "is NaN"));
            }
            if self.decomposed.is_empty() {
                return Err(ConfigError::new(
                    "hypothesis",
                    "the check needs a decomposition curve (decomposed is empty)",
                ));
            }
        }
        if let Some(noise) = &self.noise {
            noise.validate()?;
        }
        if let Some(ls) = &self.least_squares {
            if ls.per_node.is_empty() || ls.per_node.contains(&0) {
                return Err(ConfigError::new(
                    "least_squares.per_node",
                    format!(
                        "{:?} must be a non-empty list of positive counts",
                        ls.per_node
                    ),
                ));
            }
            for (i, g) in ls.single.iter().enumerate() {
                let field = format!("least_squares.single[{i}]");
                check_single(field.clone(), g, n)?;
                if g.size() > MAX_LEAST_SQUARES_NODES {
                    return Err(ConfigError::new(
                        field,
                        format!(
                            "grid {g} has {} nodes; a least-squares single map takes at most \
                             {MAX_LEAST_SQUARES_NODES} (dense normal equations)",
                            g.size()
                        ),
                    ));
                }
            }
            for (i, gs) in ls.decomposed.iter().enumerate() {
                check_blocks(format!("least_squares.decomposed[{i}]"), gs, n)?;
            }
        }
        Ok(())
    }
}
