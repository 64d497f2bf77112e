//! The real-arm study's configuration (R1): a measurement campaign of a real robot read through
//! its column mapping, split by row into training and test sets, calibration against learning
//! from free observations, learning curves and the transfer to another tracker placement.

use serde::{Deserialize, Serialize};

use super::common::{ConfigError, check_positive};

/// The real UR10 study: Series C of the ipa laser-tracker campaign (or any campaign of a
/// 6-joint UR10 read through a mapping).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealArmStudy {
    /// The campaign's measurement table, relative to the kinedec repository or absolute.
    pub data: String,
    /// Its column mapping (JSON, `kinedec_driver::campaign::Mapping`).
    pub mapping: String,
    /// Rows whose 0-based index `i` has `i % test_every == test_offset` are the test set.
    pub test_every: usize,
    /// See [`RealArmStudy::test_every`].
    pub test_offset: usize,
    /// Training sizes of the learning curves: the first `n` training rows in file order; the
    /// largest is the table's.
    pub curve: Vec<usize>,
    /// The rows of the table to fit (default: every [`ModelKind::ALL`]).
    #[serde(default = "all_models")]
    pub models: Vec<ModelKind>,
    /// Joints (from 0) with a gravity-compliance term in the calibration that has one.
    pub gravity_joints: Vec<usize>,
    /// The harmonic order of the Fourier blocks (one block per joint).
    pub fourier_order: usize,
    /// Metres per radian of the full-pose model's rotation residuals (the data's position
    /// noise over its orientation noise).
    pub rotation_weight: f64,
    /// Ridge toward the calibrated start of the hybrid (relative, `kinedec_core`'s free fit).
    pub hybrid_ridge: f64,
    /// Most samples the kernel ridge residual's hyper-parameter selection decomposes.
    pub kernel_selection: usize,
    /// Whether the learning curves include the kernel-ridge residual models (slow on the
    /// largest sizes: an `n × n` kernel matrix).
    pub curve_residuals: bool,
    /// Other placements of the tracker: each re-fits only the tracker ← base transform from a
    /// few of its poses and predicts the rest with the models of the largest training size.
    #[serde(default)]
    pub transfer: Vec<TransferSet>,
    /// Goals the held-out numbers are checked against, mm.
    pub goals: RealGoals,
    /// Held-out means measured independently on the same split, set beside ours.
    #[serde(default)]
    pub references: Vec<RealReference>,
}

/// A held-out mean measured elsewhere on the same split.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealReference {
    /// Who measured it.
    pub source: String,
    /// The row it corresponds to.
    pub model: ModelKind,
    /// Training rows.
    pub samples: usize,
    /// Held-out mean, mm.
    pub mean_mm: f64,
}

/// The rows of the study's table, in table order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The nominal UR10 with only the tracker ← base and flange → probe transforms fitted.
    NominalFrames,
    /// Calibration of every joint frame, the base and the probe.
    Calibration,
    /// The same with a gravity-compliance term.
    CalibrationGravity,
    /// The calibration plus a kernel-ridge residual.
    CalibrationResidual,
    /// Learned from positions only, no nominal model.
    LearnedNoNominal,
    /// Learned from positions, started at the nominal model with its frames.
    LearnedNominalStart,
    /// Learned from full poses (positions and orientations), no nominal model.
    LearnedPoses,
    /// Learned from positions, started at the calibrated chain, ridge toward it.
    Hybrid,
    /// The hybrid plus a kernel-ridge residual.
    HybridResidual,
}

impl ModelKind {
    /// Every row, in table order.
    pub const ALL: [ModelKind; 9] = [
        ModelKind::NominalFrames,
        ModelKind::Calibration,
        ModelKind::CalibrationGravity,
        ModelKind::CalibrationResidual,
        ModelKind::LearnedNoNominal,
        ModelKind::LearnedNominalStart,
        ModelKind::LearnedPoses,
        ModelKind::Hybrid,
        ModelKind::HybridResidual,
    ];

    /// The row's label.
    pub fn label(self) -> &'static str {
        match self {
            ModelKind::NominalFrames => "nominal UR10, tracker and probe frames fitted",
            ModelKind::Calibration => "calibration (every joint frame, base, probe)",
            ModelKind::CalibrationGravity => "calibration + gravity compliance",
            ModelKind::CalibrationResidual => "calibration + kernel-ridge residual",
            ModelKind::LearnedNoNominal => "learned, positions only, no nominal model",
            ModelKind::LearnedNominalStart => "learned, positions, from the nominal start",
            ModelKind::LearnedPoses => "learned, full poses, no nominal model",
            ModelKind::Hybrid => "hybrid: learned from the calibrated start",
            ModelKind::HybridResidual => "hybrid + kernel-ridge residual",
        }
    }

    /// Whether the model uses the nominal UR10.
    pub fn uses_nominal(self) -> bool {
        !matches!(self, ModelKind::LearnedNoNominal | ModelKind::LearnedPoses)
    }

    /// Whether the model is a calibration of the nominal chain (with or without residual).
    pub fn is_calibration(self) -> bool {
        matches!(
            self,
            ModelKind::NominalFrames
                | ModelKind::Calibration
                | ModelKind::CalibrationGravity
                | ModelKind::CalibrationResidual
        )
    }

    /// Whether the model carries a kernel-ridge residual (an `n × n` fit).
    pub fn has_residual(self) -> bool {
        matches!(
            self,
            ModelKind::CalibrationResidual | ModelKind::HybridResidual
        )
    }
}

fn all_models() -> Vec<ModelKind> {
    ModelKind::ALL.to_vec()
}

/// A campaign of the same robot with the tracker elsewhere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransferSet {
    /// Name in tables (`Series D`).
    pub label: String,
    /// The measurement table, as [`RealArmStudy::data`].
    pub data: String,
    /// Poses used to re-fit the tracker ← base transform, chosen by farthest-point sampling in
    /// `(cos θ, sin θ)` joint space from the first row (the rest are predicted).
    pub poses: usize,
    /// At most this many of the other rows are predicted (every k-th row in file order when
    /// there are more), to bound the run time on large campaigns.
    pub max_predicted: usize,
}

/// The held-out goals of the study, mm (mean position error).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealGoals {
    /// A model learned without any nominal model, from the largest training size.
    pub no_nominal_mm: f64,
    /// The best kinedec model.
    pub best_mm: f64,
    /// A model learned without any nominal model from [`RealGoals::small_samples`] poses.
    pub small_no_nominal_mm: f64,
    /// The training size of [`RealGoals::small_no_nominal_mm`] (one of the curve's sizes).
    pub small_samples: usize,
}

impl RealArmStudy {
    /// Checks sizes, the split and the goals, naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive(&[
            ("test_every", self.test_every),
            ("fourier_order", self.fourier_order),
            ("kernel_selection", self.kernel_selection),
        ])?;
        if self.test_offset >= self.test_every {
            return Err(ConfigError::new(
                "test_offset",
                format!(
                    "{} must be below test_every ({})",
                    self.test_offset, self.test_every
                ),
            ));
        }
        if self.curve.is_empty() || self.curve.windows(2).any(|w| w[0] >= w[1]) {
            return Err(ConfigError::new(
                "curve",
                format!("{:?} must be increasing and not empty", self.curve),
            ));
        }
        if self.curve[0] < 30 {
            return Err(ConfigError::new(
                "curve",
                format!(
                    "{} training poses cannot determine a 6-joint model (at least 30)",
                    self.curve[0]
                ),
            ));
        }
        if !self.curve.contains(&self.goals.small_samples) {
            return Err(ConfigError::new(
                "goals.small_samples",
                format!("{} is not a size of the curve", self.goals.small_samples),
            ));
        }
        if self.models.is_empty() {
            return Err(ConfigError::new("models", "no model to fit"));
        }
        if !(self.rotation_weight.is_finite() && self.rotation_weight > 0.0) {
            return Err(ConfigError::new(
                "rotation_weight",
                format!("{} m/rad must be finite and > 0", self.rotation_weight),
            ));
        }
        if !(self.hybrid_ridge.is_finite() && self.hybrid_ridge >= 0.0) {
            return Err(ConfigError::new(
                "hybrid_ridge",
                format!("{} must be finite and >= 0", self.hybrid_ridge),
            ));
        }
        if let Some(&j) = self.gravity_joints.iter().find(|&&j| j >= 6) {
            return Err(ConfigError::new(
                "gravity_joints",
                format!("joint {j} (from 0) is beyond the UR10's 6"),
            ));
        }
        for (name, v) in [
            ("goals.no_nominal_mm", self.goals.no_nominal_mm),
            ("goals.best_mm", self.goals.best_mm),
            ("goals.small_no_nominal_mm", self.goals.small_no_nominal_mm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::new(
                    name,
                    format!("{v} must be finite and > 0"),
                ));
            }
        }
        for (i, t) in self.transfer.iter().enumerate() {
            if t.poses < 3 || t.max_predicted == 0 {
                return Err(ConfigError::new(
                    format!("transfer[{i}]"),
                    format!(
                        "{} poses cannot fix a rigid transform (at least 3), {} predicted",
                        t.poses, t.max_predicted
                    ),
                ));
            }
        }
        Ok(())
    }
}
