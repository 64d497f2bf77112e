//! R1: a real UR10 measured by a laser tracker (the ipa campaign's Series C, positions only):
//! calibration against learning from free observations, learning curves, a residual learner on
//! top, and the transfer to other tracker placements (Series D and A).
//!
//! The split is by row (0-based index `i % test_every == test_offset` is a test row), the
//! learning curves take the first `n` training rows in file order, and every number is a
//! held-out error against the tracker's measurement. The tracker stands about 3 m from the
//! robot in a frame of its own; every model absorbs that transform (calibration fits it, the
//! learned product's first block carries it).

pub mod models;

use std::path::PathBuf;

use kinedec_calib::rigid_alignment;
use kinedec_chain::SerialChain;
use kinedec_driver::campaign::{Campaign, Mapping, Measurement, ReadOptions};
use kinedec_lie::{Se3, Vector3};
use serde::{Deserialize, Serialize};

use crate::Error;
use crate::arms_study::resolve_urdf;
use crate::config::RealArmStudy;
use crate::progress::Task;
use crate::seeds::task_rng;
use crate::testset::learning_error;
use models::{Fitted, ModelKind, Training};

/// Held-out position errors, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeldOut {
    /// Rows scored.
    pub count: usize,
    /// Mean, mm.
    pub mean_mm: f64,
    /// 95th percentile, mm.
    pub p95_mm: f64,
    /// Maximum, mm.
    pub max_mm: f64,
    /// Mean orientation error, degrees (models that learned orientations).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation_mean_deg: Option<f64>,
}

/// One model at one training size.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelRow {
    /// Which model.
    pub model: ModelKind,
    /// Training rows.
    pub samples: usize,
    /// Whether it uses the nominal UR10.
    pub nominal: bool,
    /// Held-out errors.
    pub held_out: HeldOut,
    /// Wall time of the fit, seconds.
    pub fit_s: f64,
    /// How the fit went.
    pub note: String,
}

/// A learned model that refused to fit (no start found, too few samples): recorded, not
/// averaged in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refusal {
    /// Which model.
    pub model: ModelKind,
    /// Training rows.
    pub samples: usize,
    /// The fit's error, as it stated it.
    pub reason: String,
}

/// One model carried to another tracker placement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransferRow {
    /// The placement's label.
    pub label: String,
    /// Which model.
    pub model: ModelKind,
    /// The rows (0-based) whose poses re-fitted the tracker transform.
    pub fit_rows: Vec<usize>,
    /// Errors on the predicted rows.
    pub predicted: HeldOut,
}

/// A goal and what the run reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalCheck {
    /// What is checked.
    pub what: String,
    /// The model that reached it (the best of the eligible ones).
    pub model: ModelKind,
    /// Its held-out mean, mm.
    pub value_mm: f64,
    /// The goal, mm.
    pub goal_mm: f64,
    /// Whether it holds.
    pub holds: bool,
}

/// Results of the real-arm study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RealArmResult {
    /// Rows of the campaign.
    pub rows: usize,
    /// Training rows of the split.
    pub training: usize,
    /// Test rows.
    pub test: usize,
    /// Every model at every curve size (the table is the largest size).
    pub models: Vec<ModelRow>,
    /// Learned models that refused to fit at a size.
    #[serde(default)]
    pub refused: Vec<Refusal>,
    /// The transfer to other placements.
    pub transfer: Vec<TransferRow>,
    /// The goals.
    pub goals: Vec<GoalCheck>,
}

impl RealArmResult {
    /// The rows of the largest training size.
    pub fn table(&self) -> Vec<&ModelRow> {
        let largest = self.models.iter().map(|r| r.samples).max().unwrap_or(0);
        self.models
            .iter()
            .filter(|r| r.samples == largest)
            .collect()
    }
}

/// The campaign's joints and probe poses, in file order.
fn load(id: &str, data: &str, mapping: &Mapping) -> Result<(Vec<Vec<f64>>, Vec<Se3>), Error> {
    let path: PathBuf = resolve_urdf(data);
    let c = Campaign::load(&path, mapping, ReadOptions::default())
        .map_err(|e| learning_error(id, format!("{}: {e}", path.display())))?;
    let mut joints = Vec::with_capacity(c.rows.len());
    let mut poses = Vec::with_capacity(c.rows.len());
    for row in c.rows {
        let pose = match row.measurement {
            Measurement::Pose(p) => p,
            Measurement::Points(_) => {
                return Err(learning_error(
                    id,
                    format!(
                        "{}: line {} has positions only; the study reads probe poses (it \
                         scores positions, and orientations for the full-pose model)",
                        path.display(),
                        row.line
                    ),
                ));
            }
        };
        joints.push(row.joints);
        poses.push(pose);
    }
    Ok((joints, poses))
}

/// Position (and orientation) errors of `model` against measured poses.
fn score(model: &Fitted, joints: &[Vec<f64>], poses: &[Se3]) -> Result<HeldOut, String> {
    let mut errors = Vec::with_capacity(joints.len());
    let mut angles = Vec::new();
    for (q, t) in joints.iter().zip(poses) {
        errors.push((model.position(q)? - t.translation()).norm() * 1e3);
        if let Some(p) = model.pose(q) {
            angles.push(p?.rotation_angle(t).to_degrees());
        }
    }
    held_out(&errors, &angles)
}

fn held_out(errors: &[f64], angles: &[f64]) -> Result<HeldOut, String> {
    if errors.is_empty() {
        return Err("no rows to score".into());
    }
    if let Some(v) = errors.iter().chain(angles).find(|v| !v.is_finite()) {
        return Err(format!("a non-finite error ({v})"));
    }
    let mut sorted = errors.to_vec();
    sorted.sort_by(f64::total_cmp);
    let p95 = kinedec_core::quantile(&sorted, 0.95);
    Ok(HeldOut {
        count: errors.len(),
        mean_mm: errors.iter().sum::<f64>() / errors.len() as f64,
        p95_mm: p95,
        max_mm: sorted[sorted.len() - 1],
        orientation_mean_deg: (!angles.is_empty())
            .then(|| angles.iter().sum::<f64>() / angles.len() as f64),
    })
}

/// `count` rows spread over the joint space: farthest-point sampling in `(cos θ, sin θ)`
/// features, from row 0 (deterministic, no seed).
pub fn spread_rows(joints: &[Vec<f64>], count: usize) -> Vec<usize> {
    let feature = |q: &[f64]| -> Vec<f64> { q.iter().flat_map(|t| [t.cos(), t.sin()]).collect() };
    let f: Vec<Vec<f64>> = joints.iter().map(|q| feature(q)).collect();
    let dist = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
    let mut chosen = vec![0];
    let mut nearest: Vec<f64> = f.iter().map(|x| dist(x, &f[0])).collect();
    while chosen.len() < count.min(joints.len()) {
        let next = (0..f.len())
            .max_by(|&a, &b| nearest[a].total_cmp(&nearest[b]))
            .unwrap_or(0);
        chosen.push(next);
        for (i, x) in f.iter().enumerate() {
            nearest[i] = nearest[i].min(dist(x, &f[next]));
        }
    }
    chosen
}

/// Runs the study.
pub fn run(
    id: &str,
    study: &RealArmStudy,
    seed: u64,
    task_for: impl Fn(u64) -> Task,
) -> Result<RealArmResult, Error> {
    study.validate().map_err(|e| learning_error(id, e))?;
    let mapping_path = resolve_urdf(&study.mapping);
    let mapping = Mapping::load(&mapping_path)
        .map_err(|e| learning_error(id, format!("{}: {e}", mapping_path.display())))?;
    let (joints, poses) = load(id, &study.data, &mapping)?;
    let (mut train_q, mut train_t, mut test_q, mut test_t) = (vec![], vec![], vec![], vec![]);
    for (i, (q, t)) in joints.iter().zip(&poses).enumerate() {
        if i % study.test_every == study.test_offset {
            test_q.push(q.clone());
            test_t.push(*t);
        } else {
            train_q.push(q.clone());
            train_t.push(*t);
        }
    }
    if let Some(&n) = study.curve.iter().find(|&&n| n > train_q.len()) {
        return Err(learning_error(
            id,
            format!("curve size {n} exceeds the {} training rows", train_q.len()),
        ));
    }
    let nominal: SerialChain = kinedec_dh::presets::ur10()
        .to_chain()
        .map_err(|e| learning_error(id, e))?;
    let kinds: Vec<ModelKind> = ModelKind::ALL
        .into_iter()
        .filter(|k| study.models.contains(k))
        .collect();
    let largest = *study.curve.last().unwrap_or(&0);
    let task = task_for((study.curve.len() * kinds.len() + study.transfer.len()) as u64);
    let mut rows = Vec::new();
    let mut refused = Vec::new();
    let mut final_models = Vec::new();
    for (ci, &n) in study.curve.iter().enumerate() {
        let data = Training {
            joints: &train_q[..n],
            poses: &train_t[..n],
        };
        let shared = models::Shared::new(&nominal, &data);
        for (ki, &kind) in kinds.iter().enumerate() {
            task.inc(1, kind.label());
            if kind.has_residual() && n != largest && !study.curve_residuals {
                continue;
            }
            let mut rng = task_rng(seed, &format!("{id}/fit"), (ci * kinds.len() + ki) as u64);
            let outcome = match models::fit(kind, study, &nominal, &shared, &data, &mut rng) {
                Ok(o) => o,
                // A learned model may refuse (no start consistent with the data, too few
                // samples for its parameters); calibration failing is a bug of the study.
                Err(e) if !kind.is_calibration() && n != largest => {
                    task.println(&format!(
                        "{id}: {} from {n} rows refused: {e}",
                        kind.label()
                    ));
                    refused.push(Refusal {
                        model: kind,
                        samples: n,
                        reason: e,
                    });
                    continue;
                }
                Err(e) => {
                    return Err(learning_error(
                        id,
                        format!("{} from {n} rows: {e}", kind.label()),
                    ));
                }
            };
            let held = score(&outcome.model, &test_q, &test_t)
                .map_err(|e| learning_error(id, format!("{}: {e}", kind.label())))?;
            task.println(&format!(
                "{id}: {} from {n} rows: {:.3} mm held-out mean ({:.1} s)",
                kind.label(),
                held.mean_mm,
                outcome.fit_s
            ));
            rows.push(ModelRow {
                model: kind,
                samples: n,
                nominal: kind.uses_nominal(),
                held_out: held,
                fit_s: outcome.fit_s,
                note: outcome.note,
            });
            if n == largest {
                final_models.push((kind, outcome.model));
            }
        }
    }
    let mut transfer = Vec::new();
    for t in &study.transfer {
        task.inc(1, &t.label);
        let (q, p) = load(id, &t.data, &mapping)?;
        let fit_rows = spread_rows(&q, t.poses);
        let rest: Vec<usize> = (0..q.len()).filter(|i| !fit_rows.contains(i)).collect();
        let step = rest.len().div_ceil(t.max_predicted).max(1);
        let predicted: Vec<usize> = rest.into_iter().step_by(step).collect();
        for (kind, model) in &final_models {
            let row = transfer_one(model, &q, &p, &fit_rows, &predicted)
                .map_err(|e| learning_error(id, format!("{}: {}: {e}", t.label, kind.label())))?;
            transfer.push(TransferRow {
                label: t.label.clone(),
                model: *kind,
                fit_rows: fit_rows.clone(),
                predicted: row,
            });
        }
    }
    let _ = task.finish();
    let goals = goal_checks(study, &rows);
    Ok(RealArmResult {
        rows: joints.len(),
        training: train_q.len(),
        test: test_q.len(),
        models: rows,
        refused,
        transfer,
        goals,
    })
}

/// Re-fits the tracker transform from the `fit` rows (the rigid alignment of the model's
/// predictions with the new measurements) and scores the `predicted` rows.
fn transfer_one(
    model: &Fitted,
    joints: &[Vec<f64>],
    poses: &[Se3],
    fit: &[usize],
    predicted: &[usize],
) -> Result<HeldOut, String> {
    let ours: Vec<Vector3<f64>> = fit
        .iter()
        .map(|&i| model.position(&joints[i]))
        .collect::<Result<_, _>>()?;
    let theirs: Vec<Vector3<f64>> = fit.iter().map(|&i| *poses[i].translation()).collect();
    let a = rigid_alignment(&ours, &theirs).map_err(|e| e.to_string())?;
    let errors = predicted
        .iter()
        .map(|&i| {
            Ok(
                (a.transform_point(&model.position(&joints[i])?) - poses[i].translation()).norm()
                    * 1e3,
            )
        })
        .collect::<Result<Vec<f64>, String>>()?;
    held_out(&errors, &[])
}

/// The study's goals against the run.
fn goal_checks(study: &RealArmStudy, rows: &[ModelRow]) -> Vec<GoalCheck> {
    let largest = rows.iter().map(|r| r.samples).max().unwrap_or(0);
    let best = |filter: &dyn Fn(&ModelRow) -> bool| {
        rows.iter()
            .filter(|r| filter(r))
            .min_by(|a, b| a.held_out.mean_mm.total_cmp(&b.held_out.mean_mm))
    };
    let mut out = Vec::new();
    let mut push = |what: String, row: Option<&ModelRow>, goal: f64| {
        if let Some(r) = row {
            out.push(GoalCheck {
                what,
                model: r.model,
                value_mm: r.held_out.mean_mm,
                goal_mm: goal,
                holds: r.held_out.mean_mm <= goal,
            });
        }
    };
    push(
        format!("learned without a nominal model from {largest} poses"),
        best(&|r| !r.nominal && r.samples == largest),
        study.goals.no_nominal_mm,
    );
    push(
        format!("the best kinedec model from {largest} poses"),
        best(&|r| r.samples == largest),
        study.goals.best_mm,
    );
    push(
        format!(
            "learned without a nominal model from {} poses",
            study.goals.small_samples
        ),
        best(&|r| !r.nominal && r.samples == study.goals.small_samples),
        study.goals.small_no_nominal_mm,
    );
    out
}

impl RealArmResult {
    /// The CSV form: one line per model and training size, then one per transfer row.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::from(
            "set,model,samples,nominal,count,mean_mm,p95_mm,max_mm,orientation_mean_deg,fit_s\n",
        );
        for r in &self.models {
            let _ = writeln!(
                out,
                "test,{:?},{},{},{},{},{},{},{},{}",
                r.model,
                r.samples,
                r.nominal,
                r.held_out.count,
                r.held_out.mean_mm,
                r.held_out.p95_mm,
                r.held_out.max_mm,
                r.held_out
                    .orientation_mean_deg
                    .map_or(String::new(), |d| d.to_string()),
                r.fit_s
            );
        }
        for t in &self.transfer {
            let _ = writeln!(
                out,
                "{},{:?},{},,{},{},{},{},,",
                t.label.replace(',', " "),
                t.model,
                t.fit_rows.len(),
                t.predicted.count,
                t.predicted.mean_mm,
                t.predicted.p95_mm,
                t.predicted.max_mm
            );
        }
        out
    }
}
