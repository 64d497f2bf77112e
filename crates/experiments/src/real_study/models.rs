//! The models of the real-arm study: how each row of its table is fitted from training rows
//! and how it predicts a reflector position.

use std::time::Instant;

use kinedec_calib::{
    GravityTerm, PointCalibOptions, PointCalibration, PointFit, PointObservations, calibrate_points,
};
use kinedec_chain::SerialChain;
use kinedec_core::{
    Blocks, Corrected, Correction, Decomposed, FreeFitOptions, FreeObservations, GlobalModel,
    fit_free, fit_free_from_data, position_residuals,
};
use kinedec_learners::{FourierModel, FourierSpec, InputKind, KernelRidgeModel, KernelRidgeSpec};
use kinedec_lie::{Se3, Vector3};
use rand::Rng;

pub use crate::config::ModelKind;
use crate::config::RealArmStudy;

/// A fitted model of any row.
pub enum Fitted {
    /// A calibrated chain (any calibration row).
    Calibrated(Box<PointCalibration>),
    /// A learned product of Fourier blocks.
    Learned(Box<Decomposed<FourierModel>>),
    /// A calibration with a residual.
    CalibratedResidual(Box<Corrected<PointCalibration, KernelRidgeModel>>),
    /// A learned product with a residual.
    LearnedResidual(Box<Corrected<Decomposed<FourierModel>, KernelRidgeModel>>),
}

impl Fitted {
    /// The predicted position of the (first) reflector at `q`, tracker frame, metres.
    pub fn position(&self, q: &[f64]) -> Result<Vector3<f64>, String> {
        match self {
            Fitted::Calibrated(c) => c.position(q, 0).map_err(|e| e.to_string()),
            Fitted::Learned(m) => m.predict_position(q).map_err(|e| e.to_string()),
            Fitted::CalibratedResidual(m) => m.position(q).map_err(|e| e.to_string()),
            Fitted::LearnedResidual(m) => m.position(q).map_err(|e| e.to_string()),
        }
    }

    /// The predicted pose at `q` when the model learned orientations.
    pub fn pose(&self, q: &[f64]) -> Option<Result<Se3, String>> {
        match self {
            Fitted::Learned(m) if m.observed().is_pose() => {
                Some(m.predict(q).map_err(|e| e.to_string()))
            }
            _ => None,
        }
    }
}

/// The training rows of one fit.
pub struct Training<'a> {
    /// Joint vectors.
    pub joints: &'a [Vec<f64>],
    /// Measured probe poses (tracker frame).
    pub poses: &'a [Se3],
}

impl Training<'_> {
    fn points(&self) -> Vec<Vec<Vector3<f64>>> {
        self.poses.iter().map(|p| vec![*p.translation()]).collect()
    }
}

/// What a fit took.
pub struct FitOutcome {
    /// The model.
    pub model: Fitted,
    /// Wall time of the fit, seconds (for the report only; never a test criterion).
    pub fit_s: f64,
    /// One line on how the fit went (starts, iterations, hyper-parameters).
    pub note: String,
}

/// The calibrations the rows of one training size share (frames only, and the full one),
/// fitted when a row first needs them.
pub struct Shared<'a> {
    nominal: &'a SerialChain,
    data: &'a Training<'a>,
    frames: std::sync::OnceLock<Result<PointCalibration, String>>,
    calibration: std::sync::OnceLock<Result<PointCalibration, String>>,
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

impl<'a> Shared<'a> {
    /// Nothing fitted yet.
    pub fn new(nominal: &'a SerialChain, data: &'a Training<'a>) -> Self {
        Shared {
            nominal,
            data,
            frames: std::sync::OnceLock::new(),
            calibration: std::sync::OnceLock::new(),
        }
    }

    fn fit(&self, fit: PointFit) -> Result<PointCalibration, String> {
        let points = self.data.points();
        let obs = PointObservations {
            joints: self.data.joints,
            points: &points,
            sigmas: None,
        };
        calibrate_points(self.nominal, &obs, &PointCalibOptions::new(fit)).map_err(err)
    }

    /// The nominal model with its frames fitted.
    fn frames(&self) -> Result<&PointCalibration, String> {
        self.frames
            .get_or_init(|| self.fit(PointFit::Frames))
            .as_ref()
            .map_err(Clone::clone)
    }

    /// The full calibration.
    fn calibration(&self) -> Result<&PointCalibration, String> {
        self.calibration
            .get_or_init(|| self.fit(PointFit::Geometry))
            .as_ref()
            .map_err(Clone::clone)
    }
}

/// A product of one Fourier block per joint converted exactly from a calibrated chain with its
/// frames: block 1 carries the tracker transform and the base, block 6 the tip, tool and probe.
fn converted(
    c: &PointCalibration,
    spec: &FourierSpec,
    ranges: &[(f64, f64)],
) -> Result<Decomposed<FourierModel>, String> {
    let chain = &c.chain;
    let n = chain.dof();
    let blocks = Blocks::from_sizes(&vec![1; n]).map_err(err)?;
    let probe = Se3::from_translation(Vector3::from(c.probes[0]));
    FourierSpec::decomposed_from(std::slice::from_ref(spec), &blocks, ranges, |j, x| {
        let joint = &chain.joints()[j];
        let mut t = joint.origin * joint.motion(x[0]);
        if j == 0 {
            t = c.tracker * chain.base() * t;
        }
        if j == n - 1 {
            t = t * chain.tip() * chain.tool() * probe;
        }
        Ok(t.to_vec12())
    })
    .map_err(err)
}

fn residual(
    study: &RealArmStudy,
    global: &impl GlobalModel,
    data: &Training<'_>,
    rng: &mut dyn Rng,
) -> Result<KernelRidgeModel, String> {
    let measured: Vec<Vector3<f64>> = data.poses.iter().map(|p| *p.translation()).collect();
    let targets = position_residuals(global, data.joints, &measured).map_err(err)?;
    let mut spec = KernelRidgeSpec::new(vec![InputKind::Angle; data.joints[0].len()]);
    spec.selection_samples = study.kernel_selection;
    spec.fit(data.joints, &targets, rng).map_err(err)
}

fn kernel_note(k: &KernelRidgeModel) -> String {
    format!(
        "kernel ridge ℓ = {}, λ = {}, leave-one-out RMS {:.3} mm",
        k.length_scale(),
        k.regulariser(),
        k.loo_rms() * 1e3
    )
}

/// Fits `kind` on `data` (the nominal calibrations in `shared`), with `rng` for the learned
/// models' starts and the residual's selection.
pub fn fit(
    kind: ModelKind,
    study: &RealArmStudy,
    nominal: &SerialChain,
    shared: &Shared<'_>,
    data: &Training<'_>,
    rng: &mut dyn Rng,
) -> Result<FitOutcome, String> {
    let t0 = Instant::now();
    let spec = FourierSpec::new(study.fourier_order);
    let n = data.joints[0].len();
    let blocks = Blocks::from_sizes(&vec![1; n]).map_err(err)?;
    let positions =
        || FreeObservations::positions(data.joints.to_vec(), data.points()).map_err(err);
    let free_options = FreeFitOptions::default();
    let learned_note = |r: &kinedec_core::FreeReport| {
        format!(
            "{} start(s), start {} chosen, training RMS {:.3} mm",
            r.starts.len(),
            r.chosen + 1,
            r.rms_after * 1e3
        )
    };
    let (model, note) = match kind {
        ModelKind::NominalFrames => {
            let c = shared.frames()?;
            (
                Fitted::Calibrated(Box::new(c.clone())),
                format!("{} iterations", c.report.iterations),
            )
        }
        ModelKind::Calibration => {
            let c = shared.calibration()?;
            (
                Fitted::Calibrated(Box::new(c.clone())),
                format!(
                    "{} iterations, {} of {} parameters identifiable",
                    c.report.iterations, c.report.identifiable, c.report.parameters
                ),
            )
        }
        ModelKind::CalibrationGravity => {
            let points = data.points();
            let obs = PointObservations {
                joints: data.joints,
                points: &points,
                sigmas: None,
            };
            let mut options = PointCalibOptions::new(PointFit::Geometry);
            options.gravity = Some(GravityTerm {
                joints: study.gravity_joints.clone(),
                masses: GravityTerm::UR10_MASSES.to_vec(),
            });
            let c = calibrate_points(nominal, &obs, &options).map_err(err)?;
            let compliance = c
                .gravity
                .as_ref()
                .map(|g| {
                    g.compliance()
                        .iter()
                        .map(|c| format!("{:.2e}", c))
                        .collect::<Vec<_>>()
                        .join(", ")
                })
                .unwrap_or_default();
            (
                Fitted::Calibrated(Box::new(c)),
                format!("compliances {compliance} rad/(N·m)"),
            )
        }
        ModelKind::CalibrationResidual => {
            let c = shared.calibration()?;
            let k = residual(study, c, data, rng)?;
            let note = kernel_note(&k);
            let m = Corrected::new(c.clone(), k, Correction::Position).map_err(err)?;
            (Fitted::CalibratedResidual(Box::new(m)), note)
        }
        ModelKind::LearnedNoNominal => {
            let obs = positions()?;
            let mut m =
                FourierSpec::decomposed(&[spec], &blocks, &obs.joint_spans()).map_err(err)?;
            let r = fit_free_from_data(&mut m, &obs, &free_options, rng).map_err(err)?;
            (Fitted::Learned(Box::new(m)), learned_note(&r))
        }
        ModelKind::LearnedNominalStart => {
            let obs = positions()?;
            let mut m = converted(shared.frames()?, &spec, &obs.joint_spans())?;
            let r = fit_free(&mut m, &obs, &free_options).map_err(err)?;
            (Fitted::Learned(Box::new(m)), learned_note(&r))
        }
        ModelKind::LearnedPoses => {
            let obs =
                FreeObservations::poses(data.joints.to_vec(), data.poses.to_vec()).map_err(err)?;
            let mut options = free_options;
            options.rotation_weight = study.rotation_weight;
            let mut m =
                FourierSpec::decomposed(&[spec], &blocks, &obs.joint_spans()).map_err(err)?;
            let r = fit_free_from_data(&mut m, &obs, &options, rng).map_err(err)?;
            (Fitted::Learned(Box::new(m)), learned_note(&r))
        }
        ModelKind::Hybrid | ModelKind::HybridResidual => {
            let obs = positions()?;
            let mut m = converted(shared.calibration()?, &spec, &obs.joint_spans())?;
            let mut options = free_options;
            options.ridge = study.hybrid_ridge;
            let r = fit_free(&mut m, &obs, &options).map_err(err)?;
            let note = learned_note(&r);
            if kind == ModelKind::Hybrid {
                (Fitted::Learned(Box::new(m)), note)
            } else {
                check_reflector_at_origin(&m, &data.joints[0])?;
                let k = residual(study, &m, data, rng)?;
                let note = format!("{note}; {}", kernel_note(&k));
                let c = Corrected::new(m, k, Correction::Position).map_err(err)?;
                (Fitted::LearnedResidual(Box::new(c)), note)
            }
        }
    };
    Ok(FitOutcome {
        model,
        fit_s: t0.elapsed().as_secs_f64(),
        note,
    })
}

/// The residual of a learned model is taken on its pose's origin: that must be the reflector.
fn check_reflector_at_origin(m: &Decomposed<FourierModel>, q: &[f64]) -> Result<(), String> {
    let a = m.predict_position(q).map_err(err)?;
    let b = *GlobalModel::pose(m, q).map_err(err)?.translation();
    if (a - b).norm() > 1e-9 {
        return Err(format!(
            "the learned model's reflector is {:.3} mm off its pose origin: a residual on the \
             origin would not correct the reflector",
            (a - b).norm() * 1e3
        ));
    }
    Ok(())
}
