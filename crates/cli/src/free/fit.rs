//! The free-observation models of `kinedec learn`: a Fourier model fitted jointly from the
//! data alone or from a nominal robot's exact conversion, the parametric calibration of a
//! nominal robot, and the hybrid (the calibrated chain as the start of the Fourier model).

use anyhow::{Result, bail};
use kinedec_calib::{PointCalibOptions, PointCalibration, PointFit, PointObservations};
use kinedec_chain::SerialChain;
use kinedec_core::{
    Blocks, Decomposed, FreeFitOptions, FreeObservations, FreeReport, Observed, fit_free,
    fit_free_from_data, middle, seeded_rng,
};
use kinedec_learners::{AnyModel, FourierJoint, FourierModel, FourierSpec};
use kinedec_lie::{Matrix3, Se3, Vector3};
use serde_json::{Value, json};

use super::data::{FreeData, Measured};
use crate::source::Model;

/// Pose samples are calibrated as three points of the measured frame: its origin and the
/// points this far (m) along its x and y axes, which carry the whole pose.
const FRAME_ARM: f64 = 0.1;

/// A free-observation learner, as `--learner` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FreeLearner {
    /// Fourier blocks fitted jointly (from the nominal robot's conversion when one is given).
    Fourier,
    /// Parametric calibration of the nominal robot (positions or poses).
    Calib,
    /// The calibrated chain as the start of the Fourier model, ridge toward it.
    Hybrid,
}

impl FreeLearner {
    /// `fourier`, `calib`, `hybrid`; `None` for any other name.
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim() {
            "fourier" => Some(FreeLearner::Fourier),
            "calib" => Some(FreeLearner::Calib),
            "hybrid" => Some(FreeLearner::Hybrid),
            _ => None,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            FreeLearner::Fourier => "fourier",
            FreeLearner::Calib => "calib",
            FreeLearner::Hybrid => "hybrid",
        }
    }
}

/// The ridge toward the calibrated start a hybrid fit uses unless `--ridge` says otherwise:
/// the Fourier blocks may depart from the calibration where many samples ask for it, not
/// where a few noisy ones do.
pub const HYBRID_RIDGE: f64 = 1e-4;

/// Everything a free fit needs besides the data.
#[derive(Debug, Clone)]
pub struct FreeRequest {
    /// The learner.
    pub learner: FreeLearner,
    /// Fourier order of revolute joints (prismatic: polynomial degree).
    pub order: usize,
    /// The split (sizes in joint order).
    pub blocks: Blocks,
    /// The core fit's settings (ridge, rotation weight, restarts).
    pub options: FreeFitOptions,
    /// Weight samples by their stated standard deviations.
    pub weighted: bool,
    /// The nominal robot, when one is given.
    pub nominal: Option<Model>,
    /// Seed of the random starts.
    pub seed: u64,
}

/// A fitted free model and what its fit said.
pub struct Fitted {
    /// The model, ready to save.
    pub model: Decomposed<AnyModel>,
    /// How the start was found and what the fit did (JSON).
    pub report: Value,
}

impl FreeRequest {
    /// The per-joint kinds of the Fourier basis: the nominal robot's, else all revolute.
    fn spec(&self) -> FourierSpec {
        let joints = match &self.nominal {
            Some(m) => m
                .rotary()
                .iter()
                .map(|&r| {
                    if r {
                        FourierJoint::Revolute
                    } else {
                        FourierJoint::Prismatic
                    }
                })
                .collect(),
            None => vec![FourierJoint::Revolute],
        };
        FourierSpec::new(self.order)
            .with_degree(self.order)
            .with_joints(joints)
    }

    /// One spec per block (the kinds of that block's joints).
    fn specs(&self) -> Vec<FourierSpec> {
        let all = self.spec();
        if all.joints.len() == 1 {
            return vec![all];
        }
        self.blocks
            .ranges()
            .iter()
            .map(|r| all.clone().with_joints(all.joints[r.clone()].to_vec()))
            .collect()
    }

    /// Fits the samples `indices` of `data`.
    pub fn fit(&self, data: &FreeData, indices: &[usize]) -> Result<Fitted> {
        let obs = data.observations(indices, self.weighted)?;
        let spans = obs.joint_spans();
        match (self.learner, &self.nominal) {
            (FreeLearner::Fourier, None) => {
                let mut model = FourierSpec::decomposed(&self.specs(), &self.blocks, &spans)?;
                let report = fit_free_from_data(
                    &mut model,
                    &obs,
                    &self.options,
                    &mut seeded_rng(self.seed),
                )?;
                let how = format!(
                    "from the data alone: {} seeded random starts (rigid motions about random \
                     axes), kept start {} whose fit agreed with the next best",
                    report.starts.len(),
                    report.chosen + 1
                );
                finish(model, &report, json!({"from": "data", "how": how}))
            }
            (FreeLearner::Fourier, Some(nominal)) => {
                let mut model =
                    self.convert(&spans, |q| nominal.fk(q).map_err(anyhow::Error::from))?;
                let report = fit_free(&mut model, &obs, &self.options)?;
                let how = format!(
                    "from the exact conversion of the nominal robot `{}` into the blocks' bases \
                     (its base and tool frames then fitted to the data's frames)",
                    nominal.name()
                );
                finish(model, &report, json!({"from": "nominal", "how": how}))
            }
            (FreeLearner::Calib | FreeLearner::Hybrid, None) => bail!(
                "--learner {} calibrates a nominal robot: give it with --robot, --preset or --urdf",
                self.learner.name()
            ),
            (FreeLearner::Calib, Some(nominal)) => {
                let (calib, frame) = calibrate(nominal, data, indices)?;
                let mut model = self.convert(&spans, |q| calibrated_pose(&calib, frame, q))?;
                model.set_observed(calib_observed(&calib, frame))?;
                model.set_samples(indices.len());
                let rms = calib.report.rms_position;
                let report = json!({
                    "start": {"from": "nominal", "how": format!(
                        "calibration of the nominal robot `{}`: Levenberg–Marquardt over a \
                         correction of every joint frame, the tip, the tracker frame and the \
                         probe offsets, from a closed-form alignment", nominal.name())},
                    "calibration": {
                        "parameters": calib.report.parameters,
                        "identifiable": calib.report.identifiable,
                        "iterations": calib.report.iterations,
                        "converged": calib.report.converged,
                        "rms_start_mm": calib.report.rms_start * 1e3,
                        "rms_mm": rms * 1e3,
                    },
                });
                Ok(Fitted {
                    model: model.map_models(AnyModel::from)?,
                    report,
                })
            }
            (FreeLearner::Hybrid, Some(nominal)) => {
                let (calib, frame) = calibrate(nominal, data, indices)?;
                let mut model = self.convert(&spans, |q| calibrated_pose(&calib, frame, q))?;
                let report = fit_free(&mut model, &obs, &self.options)?;
                let how = format!(
                    "from the calibrated nominal robot `{}` (rms {:.3} mm), converted exactly \
                     into the blocks' bases, ridge {} toward it",
                    nominal.name(),
                    calib.report.rms_position * 1e3,
                    self.options.ridge
                );
                finish(model, &report, json!({"from": "calibration", "how": how}))
            }
        }
    }

    /// A Fourier model whose blocks are the exact conversion of `pose` (the whole chain at a
    /// joint vector) split at the reference `θ̃` (the middle of `spans`): `N1(θ_B1) =
    /// K(θ_B1, θ̃_rest)`, `Nj(θ_Bj) = K(θ̃)⁻¹·K(θ̃ with block j at θ_Bj)`, whose product
    /// telescopes to `K`.
    fn convert(
        &self,
        spans: &[(f64, f64)],
        pose: impl Fn(&[f64]) -> Result<Se3>,
    ) -> Result<Decomposed<FourierModel>> {
        let reference = middle(spans);
        let inverse = pose(&reference)?.inverse();
        let ranges = self.blocks.ranges();
        let mut failure = None;
        let model = FourierSpec::decomposed_from(&self.specs(), &self.blocks, spans, |j, theta| {
            let mut q = reference.clone();
            q[ranges[j].clone()].copy_from_slice(theta);
            match pose(&q) {
                Ok(t) if j == 0 => Ok(t.to_vec12()),
                Ok(t) => Ok((inverse * t).to_vec12()),
                Err(e) => {
                    let text = e.to_string();
                    failure = Some(e);
                    Err(kinedec_core::CoreError::InvalidModel(text))
                }
            }
        });
        match (model, failure) {
            (Ok(m), _) => Ok(m),
            (Err(_), Some(e)) => Err(e),
            (Err(e), None) => Err(e.into()),
        }
    }
}

/// The saved model and its report: training errors and how the start was found.
fn finish(model: Decomposed<FourierModel>, r: &FreeReport, start: Value) -> Result<Fitted> {
    let mut start = start;
    start["starts"] = json!(
        r.starts
            .iter()
            .map(|s| json!({
                "rms_before_mm": s.rms_before * 1e3,
                "rms_after_mm": s.rms_after * 1e3,
                "stalled": s.stalled,
            }))
            .collect::<Vec<_>>()
    );
    let mut report = json!({
        "start": start,
        "fit": {
            "samples": r.samples,
            "equations": r.equations,
            "parameters": r.parameters,
            "gauge": r.gauge,
            "identifiable": r.identifiable(),
            "rms_before_mm": r.rms_before * 1e3,
            "rms_after_mm": r.rms_after * 1e3,
        },
    });
    if let Some(what) = r.observed.undetermined() {
        report["undetermined"] = json!(what);
    }
    Ok(Fitted {
        model: model.map_models(AnyModel::from)?,
        report,
    })
}

/// The nominal robot as a serial chain.
fn chain_of(nominal: &Model) -> Result<SerialChain> {
    Ok(match nominal {
        Model::Dh(r) => r.to_chain()?,
        Model::Chain(c) => c.clone(),
    })
}

/// Calibrates the nominal robot on the samples `indices`, from positions (pose samples as
/// three points of their frame); also returns, for pose data, the measured frame in the
/// calibrated tool frame.
fn calibrate(
    nominal: &Model,
    data: &FreeData,
    indices: &[usize],
) -> Result<(PointCalibration, Option<Se3>)> {
    let chain = chain_of(nominal)?;
    let joints: Vec<Vec<f64>> = indices.iter().map(|&i| data.joints[i].clone()).collect();
    let (points, pose): (Vec<Vec<Vector3<f64>>>, bool) = match &data.measured {
        Measured::Points(p) => (indices.iter().map(|&i| p[i].clone()).collect(), false),
        Measured::Poses(p) => (
            indices
                .iter()
                .map(|&i| {
                    let t = p[i];
                    vec![
                        *t.translation(),
                        t.transform_point(&Vector3::new(FRAME_ARM, 0.0, 0.0)),
                        t.transform_point(&Vector3::new(0.0, FRAME_ARM, 0.0)),
                    ]
                })
                .collect(),
            true,
        ),
    };
    let sigmas: Option<Vec<Vec<Vector3<f64>>>> = data
        .position_sigmas
        .as_ref()
        .filter(|_| !pose)
        .map(|s| indices.iter().map(|&i| s[i].clone()).collect());
    let observations = PointObservations {
        joints: &joints,
        points: &points,
        sigmas: sigmas.as_deref(),
    };
    let calib = kinedec_calib::calibrate_points(
        &chain,
        &observations,
        &PointCalibOptions::new(PointFit::Geometry),
    )?;
    let frame = pose.then(|| probe_frame(&calib.probes));
    Ok((calib, frame))
}

/// The frame whose origin is `p[0]`, x axis toward `p[1]` and xy plane through `p[2]`.
fn probe_frame(p: &[[f64; 3]]) -> Se3 {
    let v = |k: usize| Vector3::new(p[k][0], p[k][1], p[k][2]);
    let x = (v(1) - v(0)).normalize();
    let z = x.cross(&(v(2) - v(0))).normalize();
    let y = z.cross(&x);
    let r = Matrix3::from_columns(&[x, y, z]);
    Se3::from_parts(r, v(0)).unwrap_or_else(|_| Se3::identity())
}

/// The calibrated model's pose at `q`: the tool frame in the tracker frame, times the measured
/// frame for pose data, or moved to the first reflector for positions (the gauge every
/// positions-only model keeps: reflector 1 at the last frame's origin, so `ik` on positions
/// solves for it).
fn calibrated_pose(calib: &PointCalibration, frame: Option<Se3>, q: &[f64]) -> Result<Se3> {
    let t = calib.tool_pose(q)?;
    Ok(match frame {
        Some(f) => t * f,
        None => t * Se3::from_translation(Vector3::from(calib.probes[0])),
    })
}

/// What a calibration's model observed: poses, or its reflectors relative to the first.
fn calib_observed(calib: &PointCalibration, frame: Option<Se3>) -> Observed {
    match frame {
        Some(_) => Observed::Pose,
        None => {
            let o = calib.probes[0];
            let points: Vec<[f64; 3]> = calib
                .probes
                .iter()
                .map(|p| [p[0] - o[0], p[1] - o[1], p[2] - o[2]])
                .collect();
            Observed::positions(&points)
        }
    }
}

/// The fewest samples of `data`'s kind a Fourier fit of `request` can be made from (its
/// identifiable parameters over the equations per sample): the learning curve's smallest size.
pub fn minimum_samples(request: &FreeRequest, data: &FreeObservations) -> Result<usize> {
    let spans = data.joint_spans();
    let model = FourierSpec::decomposed(&request.specs(), &request.blocks, &spans)?;
    let (parameters, gauge) = kinedec_core::parameter_count(&model, data).or_else(|e| match e {
        kinedec_core::CoreError::TooFewSamples {
            parameters, gauge, ..
        } => Ok((parameters, gauge)),
        other => Err(other),
    })?;
    let rows = match data.reflectors() {
        None => 12,
        Some(r) => 3 * r,
    };
    Ok((parameters.saturating_sub(gauge)).div_ceil(rows))
}
