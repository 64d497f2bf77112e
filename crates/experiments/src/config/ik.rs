//! The IK study's configuration (T5, docs/THEORY.md §3): inverse kinematics through learned
//! models — single and decomposed PSOM, the trigonometric basis, Gaussian mixtures — on the
//! paper's arm and published arms, scored on the true robot, with its validation.

use serde::{Deserialize, Serialize};

use super::arms::ArmSpec;
use super::common::{ConfigError, GridBasis, RobotSpec, check_blocks, check_positive};
use super::gmm::EmSettings;
use crate::grid::Grid;

/// Inverse kinematics (full pose) through learned models: targets are the true poses of
/// random configurations inside a fraction of the limits (so they are reachable), and every
/// solution is scored on the *true* robot, `‖K(θ_ik) − T‖`; a target counts as solved when
/// both errors are below [`IkSuccess`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkStudy {
    /// The robots, each with the models learned on it.
    pub robots: Vec<IkRobot>,
    /// Number of targets per robot.
    pub targets: usize,
    /// Targets come from configurations uniform in this fraction of each joint's range,
    /// centred (1: the whole range).
    pub target_fraction: f64,
    /// Uniform random test configurations for every model's own forward error.
    pub test_points: usize,
    /// IK starts per target (the first at the middle of the ranges, the others random).
    pub starts: usize,
    /// Levenberg–Marquardt iterations per start.
    pub max_iterations: usize,
    /// When a target counts as solved on the true robot.
    pub success: IkSuccess,
}

/// The errors on the true robot below which an IK solution counts as a success.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkSuccess {
    /// Position error bound, mm.
    pub position_mm: f64,
    /// Orientation error bound, degrees.
    pub orientation_deg: f64,
}

/// One robot of the IK study and the models learned on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkRobot {
    /// The robot.
    pub robot: IkRobotSpec,
    /// The models, each learned on a fresh simulated copy of the robot.
    pub models: Vec<IkModel>,
}

/// A robot of the IK study: a simulated DH arm or a published arm from its URDF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IkRobotSpec {
    /// A simulated DH robot (the paper's arms).
    Dh(RobotSpec),
    /// A published arm, restricted as the arms study restricts it: rotary joints
    /// `±range_deg` about the middle of their limits, prismatic joints the central
    /// `prismatic_fraction` of their travel.
    Urdf {
        /// The URDF file and chain.
        arm: ArmSpec,
        /// Half-width of a rotary joint's range, degrees.
        range_deg: f64,
        /// The part of a prismatic joint's travel used, centred.
        prismatic_fraction: f64,
    },
}

impl IkRobotSpec {
    /// A name for tables and figure titles.
    pub fn name(&self) -> String {
        match self {
            IkRobotSpec::Dh(r) => r.label(),
            IkRobotSpec::Urdf { arm, range_deg, .. } => {
                format!("{} (URDF, rotary joints ±{range_deg}°)", arm.name)
            }
        }
    }
}

/// A learned model of the IK study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IkModel {
    /// A grid learner (PSOM, C-PSOM or trigonometric basis) with one grid per block; a single
    /// grid is the single map.
    Grid {
        /// The per-joint basis.
        basis: GridBasis,
        /// One grid per block.
        grids: Vec<Grid>,
    },
    /// Gaussian mixtures, one per block, fitted on uniform random movements.
    Gmm {
        /// Block sizes (one entry: the single mixture).
        blocks: Vec<usize>,
        /// Random training movements per block.
        samples: usize,
        /// Components per block.
        components: usize,
        /// EM settings.
        em: EmSettings,
    },
}

impl IkModel {
    /// Joints the model covers.
    pub fn dof(&self) -> usize {
        match self {
            IkModel::Grid { grids, .. } => grids.iter().map(Grid::dof).sum(),
            IkModel::Gmm { blocks, .. } => blocks.iter().sum(),
        }
    }
}

impl IkStudy {
    /// Checks every model against its robot's joints, positive counts, the target fraction and
    /// the success bounds.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.robots.is_empty() {
            return Err(ConfigError::new("robots", "the study has no robot"));
        }
        for (i, r) in self.robots.iter().enumerate() {
            let dof = match &r.robot {
                IkRobotSpec::Dh(spec) => {
                    spec.validate().map_err(|e| {
                        ConfigError::new(format!("robots[{i}].{}", e.field), e.reason)
                    })?;
                    Some(spec.dof())
                }
                IkRobotSpec::Urdf {
                    arm,
                    range_deg,
                    prismatic_fraction,
                } => {
                    if arm.urdf.trim().is_empty() {
                        return Err(ConfigError::new(
                            format!("robots[{i}].robot.urdf.arm.urdf"),
                            "must name a URDF file",
                        ));
                    }
                    if !(range_deg.is_finite() && *range_deg > 0.0) {
                        return Err(ConfigError::new(
                            format!("robots[{i}].robot.urdf.range_deg"),
                            format!("{range_deg} is not a positive angle"),
                        ));
                    }
                    if !(*prismatic_fraction > 0.0 && *prismatic_fraction <= 1.0) {
                        return Err(ConfigError::new(
                            format!("robots[{i}].robot.urdf.prismatic_fraction"),
                            format!("{prismatic_fraction} is outside (0, 1]"),
                        ));
                    }
                    // The joint count is known once the URDF is read (the runner checks it).
                    None
                }
            };
            if r.models.is_empty() {
                return Err(ConfigError::new(
                    format!("robots[{i}].models"),
                    "the robot has no model",
                ));
            }
            for (m, model) in r.models.iter().enumerate() {
                let field = format!("robots[{i}].models[{m}]");
                Self::check_model(&field, model, dof)?;
            }
        }
        check_positive(&[
            ("targets", self.targets),
            ("test_points", self.test_points),
            ("starts", self.starts),
            ("max_iterations", self.max_iterations),
        ])?;
        if !(self.target_fraction > 0.0 && self.target_fraction <= 1.0) {
            return Err(ConfigError::new(
                "target_fraction",
                format!("{} is outside (0, 1]", self.target_fraction),
            ));
        }
        for (name, v) in [
            ("success.position_mm", self.success.position_mm),
            ("success.orientation_deg", self.success.orientation_deg),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::new(
                    name,
                    format!("{v} is not a positive bound"),
                ));
            }
        }
        Ok(())
    }

    /// Checks one model; `dof` is the robot's joint count when known before loading it.
    fn check_model(field: &str, model: &IkModel, dof: Option<usize>) -> Result<(), ConfigError> {
        match model {
            IkModel::Grid { grids, .. } => {
                let n = dof.unwrap_or_else(|| model.dof());
                check_blocks(format!("{field}.grid.grids"), grids, n)
            }
            IkModel::Gmm {
                blocks,
                samples,
                components,
                em,
            } => {
                let total: usize = blocks.iter().sum();
                if blocks.is_empty() || blocks.contains(&0) || dof.is_some_and(|n| n != total) {
                    return Err(ConfigError::new(
                        format!("{field}.gmm.blocks"),
                        format!(
                            "{blocks:?} must be positive block sizes covering the robot's {} \
                             joints",
                            dof.map_or_else(|| "all".to_owned(), |n| n.to_string())
                        ),
                    ));
                }
                if *components == 0 || *samples < *components {
                    return Err(ConfigError::new(
                        format!("{field}.gmm.components"),
                        format!(
                            "{components} components from {samples} samples per block: need \
                             at least one component and a sample per component"
                        ),
                    ));
                }
                if em.n_init == 0 || !(em.reg_covar.is_finite() && em.reg_covar >= 0.0) {
                    return Err(ConfigError::new(
                        format!("{field}.gmm.em"),
                        format!(
                            "n_init {} must be positive and reg_covar {} finite and ≥ 0",
                            em.n_init, em.reg_covar
                        ),
                    ));
                }
                Ok(())
            }
        }
    }
}
