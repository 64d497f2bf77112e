//! The non-rigid study's configuration (docs/THEORY.md §8): arms with joint compliance under
//! gravity and coupled joints, learned by grid learners of several block sizes and calibrated
//! parametrically from the same observations, with its validation.

use kinedec_chain::Coupling;
use serde::{Deserialize, Serialize};

use super::arms::ArmSpec;
use super::common::{ConfigError, GridBasis, NoiseSpec};

/// Where an arm of the study comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArmSource {
    /// The paper's arm of `dof` joints (a = 200 mm, α = 90°, ±45°).
    PaperArm {
        /// Number of joints.
        dof: usize,
    },
    /// A published arm from its URDF, rotary joints `±range_deg` about the middle of their
    /// limits (clipped to them), prismatic joints the central third of their travel.
    Urdf {
        /// The file and chain.
        arm: ArmSpec,
        /// Half-width of the rotary joints' ranges, degrees.
        range_deg: f64,
    },
}

/// What the simulated arm does besides its geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// Rigid: a product of one-joint transforms (with manufacturing errors).
    Rigid,
    /// Joints deflected by gravity torque over stiffness.
    Gravity,
    /// Coupled joints.
    Coupled,
    /// Both.
    Both,
}

impl Variant {
    /// A label for tables.
    pub fn label(&self) -> &'static str {
        match self {
            Variant::Rigid => "rigid",
            Variant::Gravity => "gravity",
            Variant::Coupled => "coupled",
            Variant::Both => "gravity + coupled",
        }
    }

    /// Whether the arm is not rigid.
    pub fn is_rigid(&self) -> bool {
        *self == Variant::Rigid
    }
}

/// One arm: its geometry, masses, stiffnesses and couplings, and the variants studied.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NonRigidArm {
    /// Name in tables and figure titles.
    pub name: String,
    /// The kinematic chain.
    pub source: ArmSource,
    /// Link masses, kg, one per joint (or one for all), lumped at the middle of each link.
    pub masses_kg: Vec<f64>,
    /// Joint stiffnesses, N·m/rad (N/m for a prismatic joint), one per joint (or one for all).
    pub stiffness: Vec<f64>,
    /// Coupled joints (indices from 0).
    pub couplings: Vec<Coupling>,
    /// The variants studied.
    pub variants: Vec<Variant>,
}

/// One learned method: a basis, a block count and its node sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedMethod {
    /// The per-joint basis.
    pub basis: GridBasis,
    /// Blocks by the paper's rule: 1 is the single map; a count at least the arm's joints
    /// means single-joint blocks.
    pub blocks: usize,
    /// Nodes per joint, increasing (odd for the trigonometric basis).
    pub nodes: Vec<usize>,
    /// Least squares from this many random movements per grid node (absent: one sample per
    /// node, interpolation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub least_squares: Option<usize>,
    /// A random prefix per sample (`PrefixMode::PerSample`) instead of the fixed reference
    /// prefix: no single reference observation whose noise every target inherits.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub per_sample_prefix: bool,
}

/// Arms that are not rigid, and calibration against learning: every (arm, variant, noise)
/// condition is a simulated arm with manufacturing errors; each learned method's models are
/// learned with more nodes until the finest target or the budget, each model's own
/// observations are also given to a parametric calibration of the nominal arm, and a
/// calibration from random poses is swept over `calibration_poses`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NonRigidStudy {
    /// The arms.
    pub arms: Vec<NonRigidArm>,
    /// Standard deviation of the manufacturing errors of lengths, mm (DH `a`, `d` for the paper
    /// arm; origin translations of a URDF arm).
    pub manufacturing_mm: f64,
    /// Standard deviation of the manufacturing errors of angles (twists, offsets, axis tilts),
    /// degrees.
    pub manufacturing_deg: f64,
    /// Observation noise levels (zero for none).
    pub noise: Vec<NoiseSpec>,
    /// Uniform random test configurations per arm.
    pub test_points: usize,
    /// The learned methods.
    pub methods: Vec<LearnedMethod>,
    /// Random poses per calibration of the calibration curve, increasing.
    pub calibration_poses: Vec<usize>,
    /// A learned model's observations are calibrated on too when there are at most this many.
    pub max_calibration_poses: usize,
    /// Mean position errors whose cost in samples the study reports, mm.
    pub targets_mm: Vec<f64>,
    /// A model whose grid nodes (times the least-squares factor) exceed this is not learned.
    pub max_samples: usize,
}

/// The largest budget a plan may state (see `MAX_ARM_SAMPLES`).
pub const MAX_NONRIGID_SAMPLES: usize = 1_000_000;

fn per_joint_ok(field: &str, v: &[f64], positive: bool) -> Result<(), ConfigError> {
    if v.is_empty() {
        return Err(ConfigError::new(field, "needs one value, or one per joint"));
    }
    if let Some(x) = v
        .iter()
        .find(|x| !(x.is_finite() && (**x > 0.0 || (!positive && **x == 0.0))))
    {
        return Err(ConfigError::new(
            field,
            format!(
                "{x} must be finite and {}",
                if positive { "> 0" } else { "≥ 0" }
            ),
        ));
    }
    Ok(())
}

fn increasing(field: &str, v: &[usize]) -> Result<(), ConfigError> {
    if v.is_empty() || v.contains(&0) || v.windows(2).any(|w| w[0] >= w[1]) {
        return Err(ConfigError::new(
            field,
            format!("{v:?} must be a non-empty increasing list of positive counts"),
        ));
    }
    Ok(())
}

impl NonRigidStudy {
    /// Checks arms, magnitudes, noise, methods, sweeps, targets and the budget.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.arms.is_empty() {
            return Err(ConfigError::new("arms", "the study needs at least one arm"));
        }
        for (i, a) in self.arms.iter().enumerate() {
            let f = |what: &str| format!("arms[{i}].{what}");
            if a.name.trim().is_empty() || a.name.contains(',') {
                return Err(ConfigError::new(
                    f("name"),
                    format!("'{}' must be non-empty without commas", a.name),
                ));
            }
            if let Some(j) = self.arms[..i].iter().position(|o| o.name == a.name) {
                return Err(ConfigError::new(
                    f("name"),
                    format!("'{}' is also the name of arms[{j}]", a.name),
                ));
            }
            match &a.source {
                ArmSource::PaperArm { dof } if *dof == 0 => {
                    return Err(ConfigError::new(f("source"), "the arm needs joints"));
                }
                ArmSource::Urdf { range_deg, .. } if !(*range_deg > 0.0 && *range_deg < 180.0) => {
                    return Err(ConfigError::new(
                        f("source.urdf.range_deg"),
                        format!("{range_deg} is outside (0, 180) degrees"),
                    ));
                }
                _ => {}
            }
            per_joint_ok(&f("masses_kg"), &a.masses_kg, false)?;
            per_joint_ok(&f("stiffness"), &a.stiffness, true)?;
            if a.variants.is_empty() {
                return Err(ConfigError::new(
                    f("variants"),
                    "needs at least one variant",
                ));
            }
            let coupled = a
                .variants
                .iter()
                .any(|v| matches!(v, Variant::Coupled | Variant::Both));
            if coupled && a.couplings.is_empty() {
                return Err(ConfigError::new(
                    f("couplings"),
                    "a coupled variant needs at least one coupling",
                ));
            }
        }
        for (name, v) in [
            ("manufacturing_mm", self.manufacturing_mm),
            ("manufacturing_deg", self.manufacturing_deg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ConfigError::new(
                    name,
                    format!("{v} must be finite and ≥ 0"),
                ));
            }
        }
        if self.noise.is_empty() {
            return Err(ConfigError::new(
                "noise",
                "needs at least one level ({\"position_mm\": 0, \"orientation_deg\": 0} for none)",
            ));
        }
        for (i, n) in self.noise.iter().enumerate() {
            n.validate().map_err(|e| {
                ConfigError::new(
                    format!("noise[{i}].{}", e.field.trim_start_matches("noise.")),
                    e.reason,
                )
            })?;
        }
        if self.test_points == 0 {
            return Err(ConfigError::new("test_points", "must be positive"));
        }
        for (i, m) in self.methods.iter().enumerate() {
            let field = format!("methods[{i}].nodes");
            increasing(&field, &m.nodes)?;
            if m.blocks == 0 {
                return Err(ConfigError::new(
                    format!("methods[{i}].blocks"),
                    "must be ≥ 1",
                ));
            }
            if m.basis == GridBasis::Trigonometric
                && let Some(q) = m.nodes.iter().find(|q| *q % 2 == 0)
            {
                return Err(ConfigError::new(
                    field,
                    format!("the trigonometric basis needs odd node counts, not {q}"),
                ));
            }
            if m.least_squares == Some(0) {
                return Err(ConfigError::new(
                    format!("methods[{i}].least_squares"),
                    "needs at least one movement per node",
                ));
            }
        }
        increasing("calibration_poses", &self.calibration_poses)?;
        if self.targets_mm.is_empty()
            || self.targets_mm.iter().any(|t| !(t.is_finite() && *t > 0.0))
        {
            return Err(ConfigError::new(
                "targets_mm",
                format!("{:?} must be positive errors", self.targets_mm),
            ));
        }
        if self.max_samples == 0 || self.max_samples > MAX_NONRIGID_SAMPLES {
            return Err(ConfigError::new(
                "max_samples",
                format!("{} is outside 1..={MAX_NONRIGID_SAMPLES}", self.max_samples),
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
