//! The published-arms study's configuration (T6, docs/THEORY.md §8): URDF arms learned by a
//! single map and by decompositions, samples needed for given mean position errors, with its
//! validation.

use serde::{Deserialize, Serialize};

use super::common::{ConfigError, GridBasis};

/// One arm of the study: a URDF file and the chain in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// Name in tables and figure titles, e.g. `Franka Panda`.
    pub name: String,
    /// The URDF file. A relative path is looked up in the current directory first, then in
    /// the kinedec repository (the built-in plans name `robots/panda.urdf` and so on).
    pub urdf: String,
    /// The chain's base link (default: the URDF's root link).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// The chain's tip link (default: the only leaf below the base).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<String>,
}

/// One learner family of the study and the node counts per joint it sweeps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasisSweep {
    /// The per-joint basis. The trigonometric basis puts its nodes on rotary joints only; a
    /// prismatic joint gets a linear (2-node equidistant) axis, on which the kinematics is
    /// exactly linear.
    pub basis: GridBasis,
    /// Nodes per joint, increasing: the models of one curve (odd counts for the trigonometric
    /// basis).
    pub nodes: Vec<usize>,
}

/// Every published arm learned with ranges about the middle of its limits: for each basis and
/// each block count `d` (1 = the single map; blocks by `Blocks::paper_rule`), node counts per
/// joint are increased until the smallest target error is reached or the next model would
/// need more than `max_samples` movements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmsStudy {
    /// The arms.
    pub arms: Vec<ArmSpec>,
    /// Half-width of the range of a rotary joint about the middle of its limits (about 0 for a
    /// continuous joint), degrees; clipped to the limits.
    pub range_deg: f64,
    /// The part of a prismatic joint's travel used, centred (e.g. 1/3: the middle third).
    pub prismatic_fraction: f64,
    /// Uniform random test configurations per arm.
    pub test_points: usize,
    /// Block counts: 1 is the single map, `d ≥ 2` a decomposition by the paper's rule.
    pub blocks: Vec<usize>,
    /// The learners and their node sweeps.
    pub bases: Vec<BasisSweep>,
    /// Mean position errors whose cost in samples the study reports, mm (e.g. 1 and 0.1).
    pub targets_mm: Vec<f64>,
    /// Size budget: a model whose grid nodes (an upper bound of its movements) exceed this is
    /// not learned, and its curve ends there.
    pub max_samples: usize,
}

/// The largest budget a plan may state: a single map of this many nodes holds
/// `12 · 8 B · 4·10⁶ ≈ 0.4 GB` of weights.
pub const MAX_ARM_SAMPLES: usize = 4_000_000;

impl ArmsStudy {
    /// Checks the arms, ranges, counts, sweeps and targets.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.arms.is_empty() {
            return Err(ConfigError::new("arms", "the study needs at least one arm"));
        }
        for (i, a) in self.arms.iter().enumerate() {
            if a.name.trim().is_empty() {
                return Err(ConfigError::new(format!("arms[{i}].name"), "is empty"));
            }
            if a.name.contains(',') {
                return Err(ConfigError::new(
                    format!("arms[{i}].name"),
                    format!("'{}' has a comma (the CSV file's separator)", a.name),
                ));
            }
            if a.urdf.trim().is_empty() {
                return Err(ConfigError::new(
                    format!("arms[{i}].urdf"),
                    "must name a URDF file",
                ));
            }
            if let Some(j) = self.arms[..i].iter().position(|o| o.name == a.name) {
                return Err(ConfigError::new(
                    format!("arms[{i}].name"),
                    format!("'{}' is also the name of arms[{j}]", a.name),
                ));
            }
        }
        if !(self.range_deg > 0.0 && self.range_deg < 180.0) {
            return Err(ConfigError::new(
                "range_deg",
                format!("{} is outside (0, 180) degrees", self.range_deg),
            ));
        }
        if !(self.prismatic_fraction > 0.0 && self.prismatic_fraction <= 1.0) {
            return Err(ConfigError::new(
                "prismatic_fraction",
                format!("{} is outside (0, 1]", self.prismatic_fraction),
            ));
        }
        if self.test_points == 0 {
            return Err(ConfigError::new("test_points", "must be positive"));
        }
        if self.blocks.is_empty() || self.blocks.contains(&0) {
            return Err(ConfigError::new(
                "blocks",
                format!(
                    "{:?} must be a non-empty list of block counts ≥ 1",
                    self.blocks
                ),
            ));
        }
        if let Some(i) =
            (1..self.blocks.len()).find(|&i| self.blocks[..i].contains(&self.blocks[i]))
        {
            return Err(ConfigError::new(
                format!("blocks[{i}]"),
                format!("{} blocks are listed twice", self.blocks[i]),
            ));
        }
        if self.bases.is_empty() {
            return Err(ConfigError::new(
                "bases",
                "the study needs at least one basis",
            ));
        }
        for (i, b) in self.bases.iter().enumerate() {
            let field = format!("bases[{i}].nodes");
            if b.nodes.is_empty() || b.nodes.contains(&0) {
                return Err(ConfigError::new(
                    field,
                    format!("{:?} must be a non-empty list of positive counts", b.nodes),
                ));
            }
            if b.nodes.windows(2).any(|w| w[0] >= w[1]) {
                return Err(ConfigError::new(
                    field,
                    format!("{:?} must increase", b.nodes),
                ));
            }
            if b.basis == GridBasis::Trigonometric
                && let Some(q) = b.nodes.iter().find(|q| *q % 2 == 0)
            {
                return Err(ConfigError::new(
                    field,
                    format!("the trigonometric basis needs odd node counts, not {q}"),
                ));
            }
            if let Some(j) = self.bases[..i].iter().position(|o| o.basis == b.basis) {
                return Err(ConfigError::new(
                    format!("bases[{i}].basis"),
                    format!("{} is also bases[{j}]", b.basis.label()),
                ));
            }
        }
        if self.targets_mm.is_empty()
            || self.targets_mm.iter().any(|t| !(t.is_finite() && *t > 0.0))
        {
            return Err(ConfigError::new(
                "targets_mm",
                format!(
                    "{:?} must be a non-empty list of positive errors",
                    self.targets_mm
                ),
            ));
        }
        if self.max_samples == 0 || self.max_samples > MAX_ARM_SAMPLES {
            return Err(ConfigError::new(
                "max_samples",
                format!(
                    "{} is outside 1..={MAX_ARM_SAMPLES} (a single map of that many nodes)",
                    self.max_samples
                ),
            ));
        }
        Ok(())
    }

    /// The smallest target, mm: a curve stops once it is reached.
    pub fn finest_target_mm(&self) -> f64 {
        self.targets_mm
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }
}
