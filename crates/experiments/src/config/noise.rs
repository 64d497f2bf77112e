//! The noise-floor study's configuration (docs/THEORY.md §11): how the learned model's error
//! falls with movements under tracker noise, per learning method, and the headline run that
//! the command line reproduces.

use serde::{Deserialize, Serialize};

use super::common::{ConfigError, GridBasis, NoiseSpec, RobotSpec, check_positive};
use super::gmm::EmSettings;

/// Precision against movements under observation noise: every method of a level is learned
/// from each movement budget of [`NoiseFloorStudy::samples`] and scored on the true robot; the
/// [`NoiseGoal`] is one run through exactly what `kinedec learn` does with the same options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseFloorStudy {
    /// The robot.
    pub robot: RobotSpec,
    /// Uniform random test configurations (noise-free truth).
    pub test_points: usize,
    /// Movement budgets (all blocks together; each block gets an equal share).
    pub samples: Vec<usize>,
    /// Seeded repetitions per point.
    pub seeds: usize,
    /// The learning methods compared.
    pub methods: Vec<NoiseMethod>,
    /// The noise levels, each with the methods run at it.
    pub levels: Vec<NoiseLevel>,
    /// The headline run.
    pub goal: NoiseGoal,
}

/// How a method learns: its learner, split, prefix and refinement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseMethod {
    /// Short name for tables and legends.
    pub label: String,
    /// The block learner.
    pub learner: NoiseLearner,
    /// Block sizes in joint order.
    pub blocks: Vec<usize>,
    /// A random prefix per sample (`--per-sample-prefix`) instead of Algorithm 2's fixed one.
    pub per_sample_prefix: bool,
    /// With the fixed prefix: observations averaged on SE(3) per reference movement
    /// (`--reference-observations`), one when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_observations: Option<usize>,
    /// Joint refinement sweeps over all movements (`--refine`), none when absent; the rotation
    /// weight is the level's `σ_position / σ_orientation`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine: Option<usize>,
}

/// The learner of every block of a [`NoiseMethod`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseLearner {
    /// A grid learner fitted by least squares from the block's random movements.
    Grid {
        /// The per-joint basis.
        basis: GridBasis,
        /// Nodes per joint.
        nodes: usize,
    },
    /// A Gaussian mixture fitted on the block's random movements.
    Gmm {
        /// Components per block.
        components: usize,
        /// EM settings.
        em: EmSettings,
    },
}

/// One noise level and the methods (indices into [`NoiseFloorStudy::methods`]) run at it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseLevel {
    /// The observation noise.
    pub noise: NoiseSpec,
    /// Methods run at this level.
    pub methods: Vec<usize>,
}

/// The headline run, reproducible with `kinedec learn`: noise in SI units exactly as given to
/// `--noise`, the method (a grid learner), the movement budget and the `--seed`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseGoal {
    /// Position noise per axis, metres.
    pub sigma_m: f64,
    /// Orientation noise per rotation-vector component, radians.
    pub sigma_rad: f64,
    /// Index into [`NoiseFloorStudy::methods`].
    pub method: usize,
    /// Movement budget.
    pub samples: usize,
    /// The precision to reach, mm (mean position error).
    pub target_mm: f64,
    /// `--seed` of the run.
    pub seed: u64,
}

impl NoiseMethod {
    /// Movements per block for a budget of `samples`.
    pub fn per_block(&self, samples: usize) -> usize {
        samples / self.blocks.len().max(1)
    }

    /// Nodes of block `j`'s grid (1 for a GMM, which needs no grid).
    pub fn nodes_of(&self, j: usize) -> usize {
        match self.learner {
            NoiseLearner::Grid { nodes, .. } => {
                nodes.saturating_pow(self.blocks.get(j).copied().unwrap_or(0) as u32)
            }
            NoiseLearner::Gmm { components, .. } => components,
        }
    }
}

impl NoiseFloorStudy {
    /// Checks counts, blocks against the robot, every budget against every block's grid,
    /// method indices, noise levels and the goal.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.robot.validate()?;
        check_positive(&[("test_points", self.test_points), ("seeds", self.seeds)])?;
        if self.samples.is_empty() || self.methods.is_empty() || self.levels.is_empty() {
            return Err(ConfigError::new(
                "samples",
                "the study needs movement budgets, methods and noise levels",
            ));
        }
        let n = self.robot.dof();
        for (m, method) in self.methods.iter().enumerate() {
            let field = format!("methods[{m}]");
            if method.blocks.is_empty()
                || method.blocks.contains(&0)
                || method.blocks.iter().sum::<usize>() != n
            {
                return Err(ConfigError::new(
                    format!("{field}.blocks"),
                    format!(
                        "{:?} must be positive sizes covering the robot's {n} joints",
                        method.blocks
                    ),
                ));
            }
            if method.reference_observations == Some(0)
                || (method.per_sample_prefix && method.reference_observations.is_some())
            {
                return Err(ConfigError::new(
                    format!("{field}.reference_observations"),
                    "at least 1, and only with the fixed prefix",
                ));
            }
            if method.refine == Some(0) {
                return Err(ConfigError::new(
                    format!("{field}.refine"),
                    "give at least 1 sweep, or leave refine out",
                ));
            }
            match &method.learner {
                NoiseLearner::Grid { basis, nodes } => {
                    if *nodes < 2 || (*basis == GridBasis::Trigonometric && nodes.is_multiple_of(2))
                    {
                        return Err(ConfigError::new(
                            format!("{field}.learner.grid.nodes"),
                            format!(
                                "{nodes} nodes: need 2 or more (odd for the trigonometric basis)"
                            ),
                        ));
                    }
                }
                NoiseLearner::Gmm { components, em } => {
                    if *components == 0
                        || em.n_init == 0
                        || !(em.reg_covar.is_finite() && em.reg_covar >= 0.0)
                    {
                        return Err(ConfigError::new(
                            format!("{field}.learner.gmm"),
                            "components and n_init must be positive, reg_covar finite and ≥ 0",
                        ));
                    }
                    if method.refine.is_some() {
                        return Err(ConfigError::new(
                            format!("{field}.refine"),
                            "a GMM is not linear in its weights: it cannot be refined",
                        ));
                    }
                }
            }
            for &s in &self.samples {
                for j in 0..method.blocks.len() {
                    if method.per_block(s) < method.nodes_of(j) {
                        return Err(ConfigError::new(
                            "samples",
                            format!(
                                "{s} movements give method {m} ({}) {} per block, fewer than \
                                 block {}'s {} nodes or components",
                                method.label,
                                method.per_block(s),
                                j + 1,
                                method.nodes_of(j)
                            ),
                        ));
                    }
                }
            }
        }
        for (l, level) in self.levels.iter().enumerate() {
            level
                .noise
                .validate()
                .map_err(|e| ConfigError::new(format!("levels[{l}].{}", e.field), e.reason))?;
            if level.noise.position_mm <= 0.0 || level.noise.orientation_deg <= 0.0 {
                return Err(ConfigError::new(
                    format!("levels[{l}].noise"),
                    "a noise level needs both deviations > 0",
                ));
            }
            if level.methods.is_empty() || level.methods.iter().any(|&m| m >= self.methods.len()) {
                return Err(ConfigError::new(
                    format!("levels[{l}].methods"),
                    format!(
                        "{:?} must name methods 0..{}",
                        level.methods,
                        self.methods.len()
                    ),
                ));
            }
        }
        let g = &self.goal;
        let method = self.methods.get(g.method).ok_or_else(|| {
            ConfigError::new(
                "goal.method",
                format!(
                    "{} is not a method index (0..{})",
                    g.method,
                    self.methods.len()
                ),
            )
        })?;
        if !matches!(method.learner, NoiseLearner::Grid { .. }) {
            return Err(ConfigError::new(
                "goal.method",
                "the headline run must be a grid learner (what `kinedec learn --samples` fits)",
            ));
        }
        for (name, v) in [
            ("goal.sigma_m", g.sigma_m),
            ("goal.sigma_rad", g.sigma_rad),
            ("goal.target_mm", g.target_mm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::new(
                    name,
                    format!("{v} must be finite and > 0"),
                ));
            }
        }
        if (0..method.blocks.len()).any(|j| method.per_block(g.samples) < method.nodes_of(j)) {
            return Err(ConfigError::new(
                "goal.samples",
                format!(
                    "{} movements are too few for the method's blocks",
                    g.samples
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Builtin, ExperimentKind, Plan};

    fn study() -> NoiseFloorStudy {
        let plan = Plan::builtin(Builtin::Quick).expect("quick plan");
        plan.experiments
            .into_iter()
            .find_map(|e| match e.kind {
                ExperimentKind::NoiseFloor(s) => Some(s),
                _ => None,
            })
            .expect("the quick plan has a noise-floor study")
    }

    #[test]
    fn the_shipped_study_is_valid_and_its_goal_is_the_issue_s() {
        let s = study();
        s.validate().expect("valid");
        assert_eq!((s.goal.sigma_m, s.goal.sigma_rad), (0.001, 0.0017453));
        assert!(s.goal.samples <= 5000 && s.goal.target_mm == 0.2);
    }

    #[test]
    fn bad_studies_name_the_field() {
        let check = |f: &dyn Fn(&mut NoiseFloorStudy), field: &str| {
            let mut s = study();
            f(&mut s);
            let e = s.validate().expect_err("must be refused");
            assert!(e.field.starts_with(field), "{} vs {field}", e.field);
        };
        check(&|s| s.methods[0].blocks = vec![4, 3], "methods[0].blocks");
        check(&|s| s.methods[0].refine = Some(0), "methods[0].refine");
        check(&|s| s.samples = vec![10], "samples");
        check(&|s| s.levels[0].methods = vec![99], "levels[0].methods");
        check(&|s| s.levels[0].noise.position_mm = 0.0, "levels[0].noise");
        check(&|s| s.goal.method = 99, "goal.method");
        check(&|s| s.goal.sigma_rad = f64::NAN, "goal.sigma_rad");
        let gmm = study()
            .methods
            .iter()
            .position(|m| matches!(m.learner, NoiseLearner::Gmm { .. }))
            .expect("a GMM method");
        check(&|s| s.goal.method = gmm, "goal.method");
        check(
            &|s| s.methods[gmm].refine = Some(3),
            &format!("methods[{gmm}].refine"),
        );
    }
}
