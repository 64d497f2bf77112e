//! The non-rigid study (docs/THEORY.md §8): arms with joint compliance under gravity and
//! coupled joints (`kinedec_chain::NonRigid`), learned by grid learners of several block sizes,
//! and the parametric calibration of `kinedec-calib` as the rival — from random poses, and
//! from exactly the observations each learned model was made from.
//!
//! Every condition — an (arm, variant, noise level) — simulates the arm with manufacturing
//! errors (the same errors for every variant of an arm) and its non-rigid effects behind
//! `kinedec_chain::Simulated`, so the core and the calibration see it only as a `Robot`. The
//! calibration starts from the nominal arm (no errors, no effects), as an engineer's would.
//! Tasks — one calibration sweep and one curve per learned method and condition — run in
//! parallel with seeds from the master seed and their names, so the result file does not
//! depend on the thread count.

use kinedec_calib::{CalibModel, CalibOptions, CalibSpec, calibrate};
use kinedec_chain::{Compliance, JointType, NonRigid, NonRigidEffects, SerialChain, Simulated};
use kinedec_chain::{Kinematics, ObservationNoise};
use kinedec_core::{Blocks, Decomposed, ErrorStats, LearnOptions, PoseModel, PrefixMode, learn};
use kinedec_learners::{AxisKind, PsomSamples, PsomSpec};
use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

use crate::Error;
use crate::arms_study::{joint_axes, load_arm, study_range};
use crate::config::{ArmSource, LearnedMethod, NoiseSpec, NonRigidArm, NonRigidStudy, Variant};
use crate::grid::{Grid, blocks_label};
use crate::progress::Task;
use crate::seeds::{derive_seed, task_rng};
use crate::testset::learning_error;

/// One calibration from random poses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibPoint {
    /// Poses observed (movements).
    pub poses: usize,
    /// Test error of the calibrated arm.
    pub stats: ErrorStats,
    /// Identifiable parameters found (rank).
    pub identifiable: usize,
    /// Parameters of the redundant model.
    pub parameters: usize,
    /// RMS position residual on its own observations, mm.
    pub rms_position_mm: f64,
    /// Whether Levenberg–Marquardt converged.
    pub converged: bool,
}

/// One learned model, and the calibration from the same observations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodPoint {
    /// Nodes per joint.
    pub nodes: usize,
    /// Grid label, e.g. `5⁴+5⁴`.
    pub label: String,
    /// Movements used.
    pub samples: usize,
    /// Test error of the learned model.
    pub stats: ErrorStats,
    /// Test error of the nominal arm calibrated from the same observations (absent above
    /// `max_calibration_poses`).
    pub calibrated: Option<ErrorStats>,
}

/// One learned method's curve in one condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodCurve {
    /// The method as configured.
    pub method: LearnedMethod,
    /// Block sizes.
    pub blocks: Vec<usize>,
    /// Its models, in node order.
    pub points: Vec<MethodPoint>,
    /// The node count whose model would have exceeded the budget, if the curve stopped there.
    pub over_budget: Option<usize>,
}

impl MethodCurve {
    /// `trigonometric grid, 2 blocks (4+4)` or `… single map`, `LS ×4` when least squares.
    pub fn name(&self) -> String {
        let split = match self.blocks.len() {
            1 => "single map".to_owned(),
            d if self.blocks.iter().all(|&b| b == 1) => format!("{d} single-joint blocks"),
            d => format!(
                "{d} blocks ({})",
                self.blocks
                    .iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join("+")
            ),
        };
        let ls = self
            .method
            .least_squares
            .map_or(String::new(), |k| format!(", least squares ×{k}"));
        let prefix = if self.method.per_sample_prefix {
            ", random prefixes"
        } else {
            ""
        };
        format!("{}, {split}{ls}{prefix}", self.method.basis.label())
    }

    /// The first model whose mean position error is at most `target_mm`.
    pub fn first_reaching(&self, target_mm: f64) -> Option<&MethodPoint> {
        self.points
            .iter()
            .find(|p| p.stats.position_mean_mm() <= target_mm)
    }
}

/// One condition: an arm variant at one noise level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    /// What the arm does besides its geometry.
    pub variant: Variant,
    /// Observation noise.
    pub noise: NoiseSpec,
    /// Mean tool displacement of the non-rigid effects over the test set, mm (0 when rigid).
    pub deflection_mean_mm: f64,
    /// Largest tool displacement of the non-rigid effects, mm.
    pub deflection_max_mm: f64,
    /// Error of the nominal arm (what calibration starts from).
    pub nominal: ErrorStats,
    /// Calibrations from random poses, in pose order.
    pub calibration: Vec<CalibPoint>,
    /// The learned methods, in plan order.
    pub methods: Vec<MethodCurve>,
}

impl Condition {
    /// The first calibration reaching `target_mm`.
    pub fn calibration_reaching(&self, target_mm: f64) -> Option<&CalibPoint> {
        self.calibration
            .iter()
            .find(|p| p.stats.position_mean_mm() <= target_mm)
    }

    /// Whether the observations are noisy.
    pub fn is_noisy(&self) -> bool {
        self.noise.position_mm > 0.0 || self.noise.orientation_deg > 0.0
    }

    /// `gravity, σ = 1 mm / 0.1°` or `rigid, noise-free`.
    pub fn label(&self) -> String {
        if self.is_noisy() {
            format!(
                "{}, σ = {} mm / {}°",
                self.variant.label(),
                self.noise.position_mm,
                self.noise.orientation_deg
            )
        } else {
            format!("{}, noise-free", self.variant.label())
        }
    }
}

/// One arm's conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NonRigidArmResult {
    /// The arm's name.
    pub name: String,
    /// Its joints.
    pub dof: usize,
    /// Variants × noise levels, in plan order (noise varying fastest).
    pub conditions: Vec<Condition>,
}

/// Results of a non-rigid study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NonRigidResult {
    /// The arms, in plan order.
    pub arms: Vec<NonRigidArmResult>,
}

impl NonRigidResult {
    /// The CSV form: one row per model or calibration.
    pub fn to_csv(&self) -> String {
        let mut out = String::from(
            "arm,variant,noise_mm,noise_deg,method,nodes,samples,mean_mm,q95_mm,max_mm,mean_deg,calibrated_same_observations_mm\n",
        );
        for a in &self.arms {
            for c in &a.conditions {
                let head = format!(
                    "{},{},{},{}",
                    a.name,
                    c.variant.label(),
                    c.noise.position_mm,
                    c.noise.orientation_deg
                );
                for p in &c.calibration {
                    let s = &p.stats;
                    let _ = writeln!(
                        out,
                        "{head},calibration,,{},{},{},{},{},",
                        p.poses,
                        s.position_mean_mm(),
                        s.position_q95_mm(),
                        s.position_max_mm(),
                        s.orientation_mean_deg()
                    );
                }
                for m in &c.methods {
                    for p in &m.points {
                        let s = &p.stats;
                        let _ = writeln!(
                            out,
                            "{head},{},{},{},{},{},{},{},{}",
                            m.name().replace(',', ";"),
                            p.nodes,
                            p.samples,
                            s.position_mean_mm(),
                            s.position_q95_mm(),
                            s.position_max_mm(),
                            s.orientation_mean_deg(),
                            p.calibrated
                                .as_ref()
                                .map_or(String::new(), |c| c.position_mean_mm().to_string())
                        );
                    }
                }
            }
        }
        out
    }
}

/// A robot that remembers every observation it returns (the observations a learner was made
/// from, to calibrate on the same ones).
struct Recording<R> {
    robot: R,
    joints: Vec<Vec<f64>>,
    poses: Vec<Se3>,
}

impl<R: Robot> Robot for Recording<R> {
    fn dof(&self) -> usize {
        self.robot.dof()
    }
    fn limits(&self) -> Vec<(f64, f64)> {
        self.robot.limits()
    }
    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        let t = self.robot.move_and_observe(q)?;
        self.joints.push(q.to_vec());
        self.poses.push(t);
        Ok(t)
    }
    fn movements(&self) -> usize {
        self.robot.movements()
    }
}

/// An arm ready to simulate: nominal chain, the chain with manufacturing errors, the test set.
struct Arm {
    nominal: SerialChain,
    built: SerialChain,
    test: Vec<Vec<f64>>,
}

/// `v` with one entry per joint (a single entry applies to all).
fn per_joint(v: &[f64], n: usize) -> Vec<f64> {
    if v.len() == 1 {
        vec![v[0]; n]
    } else {
        v.to_vec()
    }
}

fn build_arm(
    id: &str,
    arm: &NonRigidArm,
    study: &NonRigidStudy,
    master: u64,
) -> Result<Arm, Error> {
    let err = |e: &dyn std::fmt::Display| learning_error(id, format!("arm '{}': {e}", arm.name));
    let mut rng = task_rng(master, &format!("{id}/{}/geometry", arm.name), 0);
    let (sl, sa) = (
        study.manufacturing_mm * 1e-3,
        study.manufacturing_deg.to_radians(),
    );
    let (nominal, built) = match &arm.source {
        ArmSource::PaperArm { dof } => {
            let dh = kinedec_dh::presets::paper_arm(*dof).map_err(|e| err(&e))?;
            let real = dh.perturbed(&mut rng, sl, sa).map_err(|e| err(&e))?;
            (
                dh.to_chain().map_err(|e| err(&e))?,
                real.to_chain().map_err(|e| err(&e))?,
            )
        }
        ArmSource::Urdf {
            arm: spec,
            range_deg,
        } => {
            let chain = load_arm(id, spec)?;
            let mut desc = chain.description().clone();
            for j in &mut desc.joints {
                let (lo, hi) = study_range(j.kind, j.limits, range_deg.to_radians(), 1.0 / 3.0);
                if j.kind == JointType::Continuous {
                    j.kind = JointType::Revolute;
                }
                j.limits = Some((lo, hi));
            }
            let nominal = SerialChain::try_from(desc).map_err(|e| err(&e))?;
            let real = nominal.perturbed(&mut rng, sl, sa).map_err(|e| err(&e))?;
            (nominal, real)
        }
    };
    let n = nominal.dof();
    for (field, v) in [("masses_kg", &arm.masses_kg), ("stiffness", &arm.stiffness)] {
        if v.len() != 1 && v.len() != n {
            return Err(err(&format!(
                "{field} has {} entries for {n} joints (give 1 or {n})",
                v.len()
            )));
        }
    }
    let mut trng = task_rng(master, &format!("{id}/{}/test", arm.name), 0);
    let test = (0..study.test_points)
        .map(|_| nominal.random_configuration(&mut trng))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| err(&e))?;
    Ok(Arm {
        nominal,
        built,
        test,
    })
}

/// The simulated truth of one variant.
fn truth(id: &str, spec: &NonRigidArm, arm: &Arm, variant: Variant) -> Result<NonRigid, Error> {
    let n = arm.built.dof();
    let gravity = matches!(variant, Variant::Gravity | Variant::Both).then(|| {
        let k: Vec<Option<f64>> = per_joint(&spec.stiffness, n)
            .into_iter()
            .map(Some)
            .collect();
        Compliance::lumped(&arm.built, &per_joint(&spec.masses_kg, n), &k)
    });
    let couplings = if matches!(variant, Variant::Coupled | Variant::Both) {
        spec.couplings.clone()
    } else {
        Vec::new()
    };
    NonRigid::new(
        arm.built.clone(),
        NonRigidEffects {
            couplings,
            compliance: gravity,
        },
    )
    .map_err(|e| learning_error(id, format!("arm '{}': {e}", spec.name)))
}

fn observation_noise(n: &NoiseSpec) -> ObservationNoise {
    ObservationNoise {
        position_sigma: n.position_mm * 1e-3,
        orientation_sigma: n.orientation_deg.to_radians(),
    }
}

fn stats_of(id: &str, predicted: &[Se3], truth: &[Se3]) -> Result<ErrorStats, Error> {
    ErrorStats::from_poses(predicted, truth).map_err(|e| learning_error(id, e))
}

fn model_stats<M: PoseModel>(
    id: &str,
    model: &Decomposed<M>,
    test: &[Vec<f64>],
    truth: &[Se3],
) -> Result<ErrorStats, Error> {
    let predicted = model
        .predict_batch(test)
        .map_err(|e| learning_error(id, e))?;
    stats_of(id, &predicted, truth)
}

fn chain_poses(id: &str, chain: &impl Kinematics, test: &[Vec<f64>]) -> Result<Vec<Se3>, Error> {
    test.iter()
        .map(|q| chain.fk(q).map_err(|e| learning_error(id, e)))
        .collect()
}

/// What every task of a condition shares.
struct Setting<'a> {
    id: &'a str,
    stream: String,
    nominal: &'a SerialChain,
    truth: &'a NonRigid,
    noise: ObservationNoise,
    test: &'a [Vec<f64>],
    poses: &'a [Se3],
    master: u64,
}

impl Setting<'_> {
    fn robot(&self, stream: &str, index: u64) -> Result<Simulated<NonRigid>, Error> {
        Simulated::with_noise(
            self.truth.clone(),
            self.noise,
            derive_seed(self.master, &format!("{stream}/noise"), index),
        )
        .map_err(|e| learning_error(self.id, e))
    }
}

fn calibration_sweep(at: &Setting<'_>, counts: &[usize]) -> Result<Vec<CalibPoint>, Error> {
    let stream = format!("{}/calibration", at.stream);
    let blocks = Blocks::single(at.nominal.dof()).map_err(|e| learning_error(at.id, e))?;
    counts
        .iter()
        .map(|&count| {
            let mut sim = at.robot(&stream, count as u64)?;
            let mut rng = task_rng(at.master, &stream, count as u64);
            let spec = CalibSpec::new(at.nominal.clone(), count);
            let model: Decomposed<CalibModel> = learn(
                &mut sim,
                &[spec],
                &LearnOptions::new(blocks.clone()),
                &mut rng,
            )
            .map_err(|e| learning_error(at.id, format!("calibration: {e}")))?;
            let report = &model.models()[0].report;
            Ok(CalibPoint {
                poses: model.samples(),
                stats: model_stats(at.id, &model, at.test, at.poses)?,
                identifiable: report.identifiable,
                parameters: report.parameters,
                rms_position_mm: report.rms_position * 1e3,
                converged: report.converged,
            })
        })
        .collect()
}

fn method_curve(
    at: &Setting<'_>,
    index: usize,
    method: &LearnedMethod,
    study: &NonRigidStudy,
) -> Result<MethodCurve, Error> {
    let n = at.nominal.dof();
    let blocks =
        Blocks::paper_rule(n, method.blocks.min(n)).map_err(|e| learning_error(at.id, e))?;
    let prismatic: Vec<bool> = at
        .nominal
        .joints()
        .iter()
        .map(|j| j.kind == JointType::Prismatic)
        .collect();
    let stream = format!("{}/method{index}", at.stream);
    let mut curve = MethodCurve {
        method: method.clone(),
        blocks: blocks.sizes().to_vec(),
        points: Vec::new(),
        over_budget: None,
    };
    let factor = method.least_squares.unwrap_or(1);
    for &q in &method.nodes {
        let axes = joint_axes(method.basis, q, &prismatic);
        let mut specs = Vec::new();
        let mut grids = Vec::new();
        let mut size = 0usize;
        for r in blocks.ranges() {
            let (nodes, kinds): (Vec<usize>, Vec<AxisKind>) = axes[r].iter().copied().unzip();
            let nodes_here = nodes.iter().product::<usize>();
            size = size.saturating_add(nodes_here.saturating_mul(factor));
            grids.push(Grid::new(nodes.clone())?);
            let spec = PsomSpec::per_joint(nodes, kinds);
            specs.push(match method.least_squares {
                Some(k) => spec.least_squares(PsomSamples::Random(k * nodes_here)),
                None => spec,
            });
        }
        if size > study.max_samples {
            curve.over_budget = Some(q);
            break;
        }
        let mut robot = Recording {
            robot: at.robot(&stream, q as u64)?,
            joints: Vec::new(),
            poses: Vec::new(),
        };
        let mut rng = task_rng(at.master, &stream, q as u64);
        let mut options = LearnOptions::new(blocks.clone());
        if method.per_sample_prefix {
            options.prefix_mode = PrefixMode::PerSample;
        }
        let model =
            learn(&mut robot, &specs, &options, &mut rng).map_err(|e| learning_error(at.id, e))?;
        let stats = model_stats(at.id, &model, at.test, at.poses)?;
        let calibrated = if robot.joints.len() <= study.max_calibration_poses {
            let c = calibrate(
                at.nominal,
                &robot.joints,
                &robot.poses,
                &CalibOptions::default(),
            )
            .map_err(|e| learning_error(at.id, format!("calibration: {e}")))?;
            Some(stats_of(
                at.id,
                &chain_poses(at.id, &c.chain, at.test)?,
                at.poses,
            )?)
        } else {
            None
        };
        let reached = stats.position_mean_mm() <= study.finest_target_mm();
        curve.points.push(MethodPoint {
            nodes: q,
            label: blocks_label(&grids),
            samples: model.samples(),
            stats,
            calibrated,
        });
        if reached {
            break;
        }
    }
    Ok(curve)
}

/// What one task produced.
enum Outcome {
    Calibration(Vec<CalibPoint>),
    Curve(MethodCurve),
}

/// One task: a condition's calibration sweep (`None`) or one of its method curves.
struct Job {
    arm: usize,
    condition: usize,
    method: Option<usize>,
}

/// Runs the study: every condition's tasks in parallel; the result lists arms, conditions and
/// methods in plan order.
pub fn run(
    id: &str,
    study: &NonRigidStudy,
    master: u64,
    task_for: impl FnOnce(u64) -> Task,
) -> Result<NonRigidResult, Error> {
    let arms: Vec<Arm> = study
        .arms
        .iter()
        .map(|a| build_arm(id, a, study, master))
        .collect::<Result<_, _>>()?;
    // Per arm and condition: the truth, its test poses, and the result skeleton.
    let mut truths = Vec::new();
    let mut results = Vec::new();
    for (spec, arm) in study.arms.iter().zip(&arms) {
        let rigid = chain_poses(id, &arm.built, &arm.test)?;
        let nominal = chain_poses(id, &arm.nominal, &arm.test)?;
        let mut conditions = Vec::new();
        let mut here = Vec::new();
        for &variant in &spec.variants {
            let t = truth(id, spec, arm, variant)?;
            let poses = chain_poses(id, &t, &arm.test)?;
            let shifts = stats_of(id, &poses, &rigid)?;
            let nominal_stats = stats_of(id, &nominal, &poses)?;
            for noise in &study.noise {
                conditions.push(Condition {
                    variant,
                    noise: *noise,
                    deflection_mean_mm: shifts.position_mean_mm(),
                    deflection_max_mm: shifts.position_max_mm(),
                    nominal: nominal_stats,
                    calibration: Vec::new(),
                    methods: Vec::new(),
                });
                here.push((t.clone(), poses.clone(), *noise));
            }
        }
        truths.push(here);
        results.push(NonRigidArmResult {
            name: spec.name.clone(),
            dof: arm.nominal.dof(),
            conditions,
        });
    }
    let mut jobs = Vec::new();
    for (a, here) in truths.iter().enumerate() {
        for c in 0..here.len() {
            jobs.push(Job {
                arm: a,
                condition: c,
                method: None,
            });
            for m in 0..study.methods.len() {
                jobs.push(Job {
                    arm: a,
                    condition: c,
                    method: Some(m),
                });
            }
        }
    }
    let task = task_for(jobs.len() as u64);
    let done: Vec<(usize, Outcome)> = jobs
        .par_iter()
        .enumerate()
        .with_max_len(1)
        .map(|(i, job)| {
            let (t, poses, noise) = &truths[job.arm][job.condition];
            let cond = &results[job.arm].conditions[job.condition];
            let name = &study.arms[job.arm].name;
            let at = Setting {
                id,
                stream: format!("{id}/{name}/{}/{}", cond.variant.label(), job.condition),
                nominal: &arms[job.arm].nominal,
                truth: t,
                noise: observation_noise(noise),
                test: &arms[job.arm].test,
                poses,
                master,
            };
            let out = match job.method {
                None => {
                    let pts = calibration_sweep(&at, &study.calibration_poses)?;
                    let last = pts.last().map_or(f64::NAN, |p| p.stats.position_mean_mm());
                    task.inc(
                        1,
                        &format!(
                            "{name}, {}: calibration {} mm",
                            cond.label(),
                            crate::report::mm(last)
                        ),
                    );
                    Outcome::Calibration(pts)
                }
                Some(m) => {
                    let c = method_curve(&at, m, &study.methods[m], study)?;
                    let last = c.points.last();
                    task.inc(
                        1,
                        &format!(
                            "{name}, {}: {} {} samples {} mm",
                            cond.label(),
                            c.name(),
                            last.map_or(0, |p| p.samples),
                            crate::report::mm(
                                last.map_or(f64::NAN, |p| p.stats.position_mean_mm())
                            )
                        ),
                    );
                    Outcome::Curve(c)
                }
            };
            Ok((i, out))
        })
        .collect::<Result<_, Error>>()?;
    for (i, out) in done {
        let job = &jobs[i];
        let cond = &mut results[job.arm].conditions[job.condition];
        match out {
            Outcome::Calibration(pts) => cond.calibration = pts,
            Outcome::Curve(curve) => cond.methods.push(curve),
        }
    }
    task.finish();
    Ok(NonRigidResult { arms: results })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{GridBasis, NonRigidArm};
    use crate::progress::ProgressMode;

    fn study() -> NonRigidStudy {
        NonRigidStudy {
            arms: vec![NonRigidArm {
                name: "paper arm 4".into(),
                source: ArmSource::PaperArm { dof: 4 },
                masses_kg: vec![2.0],
                stiffness: vec![5000.0],
                couplings: vec![kinedec_chain::Coupling {
                    joint: 3,
                    driver: 2,
                    ratio: 0.02,
                }],
                variants: vec![Variant::Rigid, Variant::Gravity],
            }],
            manufacturing_mm: 2.0,
            manufacturing_deg: 0.3,
            noise: vec![NoiseSpec {
                position_mm: 0.0,
                orientation_deg: 0.0,
            }],
            test_points: 100,
            methods: vec![
                LearnedMethod {
                    basis: GridBasis::Trigonometric,
                    blocks: 4,
                    nodes: vec![3, 5],
                    least_squares: None,
                    per_sample_prefix: false,
                },
                LearnedMethod {
                    basis: GridBasis::Trigonometric,
                    blocks: 1,
                    nodes: vec![3, 5, 7],
                    least_squares: None,
                    per_sample_prefix: false,
                },
            ],
            calibration_poses: vec![20, 80],
            max_calibration_poses: 1000,
            targets_mm: vec![1.0, 1e-6],
            max_samples: 3000,
        }
    }

    fn run_quietly(s: &NonRigidStudy, seed: u64) -> NonRigidResult {
        s.validate().expect("valid study");
        run("X1", s, seed, |t| Task::new(ProgressMode::Silent, "X1", t)).expect("runs")
    }

    #[test]
    fn calibration_is_exact_on_the_rigid_arm_and_stalls_on_the_compliant_one() {
        let s = study();
        let r = run_quietly(&s, 3);
        let [rigid, gravity] = &r.arms[0].conditions[..] else {
            panic!("two conditions");
        };
        assert_eq!(rigid.deflection_max_mm, 0.0);
        // Gravity deflects the tool by millimetres.
        assert!(
            gravity.deflection_mean_mm > 0.5 && gravity.deflection_max_mm < 20.0,
            "{} {}",
            gravity.deflection_mean_mm,
            gravity.deflection_max_mm
        );
        // Rigid: calibration from 20 poses recovers the geometry to rounding; so does the
        // exact basis of single-joint blocks, and calibration on its 13 observations.
        assert!(rigid.calibration[0].stats.position_mean_mm() < 1e-6);
        assert_eq!(rigid.calibration[0].identifiable, 4 * 4 + 6);
        let blocks = &rigid.methods[0];
        assert_eq!(blocks.blocks, vec![1, 1, 1, 1]);
        assert_eq!(blocks.points.len(), 1, "3 nodes are exact");
        let p = &blocks.points[0];
        assert_eq!(p.samples, 9);
        assert!(p.stats.position_mean_mm() < 1e-6);
        assert!(
            p.calibrated
                .as_ref()
                .is_some_and(|c| c.position_mean_mm() < 1e-6)
        );
        // Compliant: calibration keeps a bias that four times the poses do not remove, and the
        // single map goes below it.
        let (c20, c80) = (&gravity.calibration[0].stats, &gravity.calibration[1].stats);
        assert!(c80.position_mean_mm() > 0.01, "{}", c80.position_mean_mm());
        assert!(c80.position_mean > 0.7 * c20.position_mean);
        let single = &gravity.methods[1];
        let best = single.points.last().expect("points");
        assert!(best.stats.position_mean < 0.5 * c80.position_mean);
        // The 7⁴ single map is within the budget of 3000, so the curve ran its sweep.
        assert_eq!(single.points.len(), 3);
        assert_eq!(single.over_budget, None);
        // The same seed gives the same result.
        assert_eq!(run_quietly(&s, 3), r);
    }

    #[test]
    fn the_budget_ends_a_curve_and_bad_masses_name_the_arm() {
        let mut s = study();
        s.max_samples = 200;
        s.arms[0].variants = vec![Variant::Coupled];
        s.calibration_poses = vec![10];
        let r = run_quietly(&s, 1);
        let single = &r.arms[0].conditions[0].methods[1];
        // 3⁴ = 81 fits, 5⁴ = 625 does not.
        assert_eq!(single.points.len(), 1);
        assert_eq!(single.over_budget, Some(5));
        s.arms[0].masses_kg = vec![1.0, 2.0];
        let err = run("X1", &s, 1, |t| Task::new(ProgressMode::Silent, "X1", t))
            .expect_err("two masses for four joints");
        assert!(
            err.to_string()
                .contains("arm 'paper arm 4': masses_kg has 2 entries for 4 joints"),
            "{err}"
        );
    }
}
