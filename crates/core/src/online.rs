//! Online learning: Algorithm 3 for `d` blocks (concurrent updates from end-effector poses),
//! with per-block rates and the single-block modes of Appendix B.

use kinedec_lie::Se3;
use kinedec_robot::Robot;
use rand::Rng;

use crate::eval::uniform_configs_within;
use crate::model::PoseModel;
use crate::{CoreError, Decomposed, MemoryBudget, Result};

/// Validated per-block learning rates of Algorithm 3; inactive blocks have rate 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Rates {
    per_block: Vec<f64>,
}

impl Rates {
    /// Rates for `d` blocks.
    ///
    /// - `active`: the blocks to update (0-based; default all). Only these are changed.
    /// - `rates`: one rate per block (length `d`) or one per active block; default `1/d` for
    ///   every active block (the paper's 0.5 and 0.5 for two blocks).
    ///
    /// Each active rate must lie in `(0, 1]` and together they must not overshoot: the sum of
    /// the active rates must be ≤ 1 (with rates summing to 1 the corrections together cancel the
    /// whole error at the sample).
    pub fn new(d: usize, rates: Option<&[f64]>, active: Option<&[usize]>) -> Result<Self> {
        let active: Vec<usize> = match active {
            Some(a) => a.to_vec(),
            None => (0..d).collect(),
        };
        if active.is_empty() {
            return Err(CoreError::InvalidRates(
                "no block selected for updating".into(),
            ));
        }
        for (i, &j) in active.iter().enumerate() {
            if j >= d {
                return Err(CoreError::InvalidRates(format!(
                    "block {} does not exist (the model has {d} blocks, numbered from 1)",
                    j + 1
                )));
            }
            if active[..i].contains(&j) {
                return Err(CoreError::InvalidRates(format!(
                    "block {} selected twice",
                    j + 1
                )));
            }
        }
        let mut per_block = vec![0.0; d];
        match rates {
            None => {
                for &j in &active {
                    per_block[j] = 1.0 / d as f64;
                }
            }
            Some(r) if r.len() == d => {
                for &j in &active {
                    per_block[j] = r[j];
                }
            }
            Some(r) if r.len() == active.len() => {
                for (&j, &v) in active.iter().zip(r) {
                    per_block[j] = v;
                }
            }
            Some(r) => {
                return Err(CoreError::InvalidRates(format!(
                    "{} rates given; expected {d} (one per block) or {} (one per updated block)",
                    r.len(),
                    active.len()
                )));
            }
        }
        for &j in &active {
            let v = per_block[j];
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err(CoreError::InvalidRates(format!(
                    "rate of block {} is {v}; rates must lie in (0, 1]",
                    j + 1
                )));
            }
        }
        let sum: f64 = per_block.iter().sum();
        if sum > 1.0 + 1e-12 {
            return Err(CoreError::InvalidRates(format!(
                "rates {per_block:?} sum to {sum}, more than 1: the corrections would overshoot"
            )));
        }
        Ok(Self { per_block })
    }

    /// The rate of each block (0 for blocks that are not updated).
    pub fn per_block(&self) -> &[f64] {
        &self.per_block
    }
}

/// Options of [`adapt`] / [`adapt_on`].
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct OnlineOptions {
    /// Per-block rates (see [`Rates::new`]); default `1/d`.
    pub rates: Option<Vec<f64>>,
    /// Blocks to update (0-based); default all.
    pub active: Option<Vec<usize>>,
    /// `(metres, radians)`: an observation whose position or orientation differs from the
    /// model's prediction by more than this (or is not finite) is skipped and counted in
    /// [`OnlineReport::skipped`] instead of failing the run. Default: none (such an
    /// observation is an error naming the sample, and the model stays as it was before it).
    pub outlier_threshold: Option<(f64, f64)>,
    /// The memory [`adapt`]'s random joint vectors may take (default: what the machine has
    /// available, [`MemoryBudget::available`]).
    pub memory: MemoryBudget,
}

impl OnlineOptions {
    /// All blocks, rate `1/d` each.
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets the rates.
    pub fn rates(mut self, rates: Vec<f64>) -> Self {
        self.rates = Some(rates);
        self
    }
    /// Updates only the given blocks (0-based).
    pub fn only(mut self, blocks: Vec<usize>) -> Self {
        self.active = Some(blocks);
        self
    }
    /// Skips (and counts) observations farther than `metres` / `radians` from the model's
    /// prediction, or not finite, instead of failing (see [`OnlineOptions::outlier_threshold`]).
    /// Both must be finite and > 0; [`adapt_on`] checks them.
    pub fn with_outlier_threshold(mut self, metres: f64, radians: f64) -> Self {
        self.outlier_threshold = Some((metres, radians));
        self
    }
    /// Sets the memory budget of [`adapt`]'s random joint vectors (e.g. from `--max-memory`).
    pub fn max_memory(mut self, memory: MemoryBudget) -> Self {
        self.memory = memory;
        self
    }
}

/// What [`adapt`] reports to its callback after each sample.
pub struct OnlineStep<'a, M> {
    /// Sample index, from 0.
    pub sample: usize,
    /// Robot movements made by this run so far.
    pub movements: usize,
    /// The joint vector of this sample.
    pub q: &'a [f64],
    /// Position error of the model at this sample *before* the update (metres).
    pub position_error: f64,
    /// Orientation error before the update (radians).
    pub orientation_error: f64,
    /// The model after the update.
    pub model: &'a Decomposed<M>,
}

/// The record of an online run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OnlineReport {
    /// Robot movements made (skipped observations included).
    pub samples: usize,
    /// Per used sample: position error before its update (metres) — the online learning curve.
    pub position_errors: Vec<f64>,
    /// Per used sample: orientation error before its update (radians).
    pub orientation_errors: Vec<f64>,
    /// Indices (from 0) of the samples skipped as outliers ([`OnlineOptions::outlier_threshold`]);
    /// not written when empty, so records of runs without outliers are unchanged.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub skipped: Vec<usize>,
}

/// The block targets of one Algorithm 3 step, checked before any block is changed.
struct StepTargets {
    /// Position (m) and orientation (rad) error of the prediction before the update.
    errors: (f64, f64),
    /// Per block, `(N_<j)⁻¹·T·(N_>j)⁻¹` as a raw 12-vector (all entries finite).
    targets: Vec<kinedec_lie::Vec12>,
}

impl<M: PoseModel> Decomposed<M> {
    /// One step of Algorithm 3 with an observation `observed = K(q)`: computes every block's
    /// target `(N_<j)⁻¹·T·(N_>j)⁻¹` from the current, orthonormalised outputs of the others
    /// *before* any update, then moves each active block towards its target with its rate.
    /// Returns the (position m, orientation rad) error before the update.
    ///
    /// A non-finite observation (or one whose targets overflow) is an error and leaves the
    /// model unchanged: everything is checked before the first block is updated.
    pub fn update_towards(
        &mut self,
        q: &[f64],
        observed: &Se3,
        rates: &Rates,
    ) -> Result<(f64, f64)> {
        let step = self.step_targets(q, observed, rates)?;
        self.apply_step(q, &step, rates)?;
        Ok(step.errors)
    }

    fn step_targets(&self, q: &[f64], observed: &Se3, rates: &Rates) -> Result<StepTargets> {
        let d = self.blocks().len();
        if rates.per_block().len() != d {
            return Err(CoreError::InvalidRates(format!(
                "rates are for {} blocks, the model has {d}",
                rates.per_block().len()
            )));
        }
        check_finite_pose("observed pose", observed)?;
        let poses = self.block_poses(q)?;
        let mut prefix = vec![Se3::identity(); d + 1];
        for j in 0..d {
            prefix[j + 1] = prefix[j] * poses[j];
        }
        let mut suffix = vec![Se3::identity(); d + 1];
        for j in (0..d).rev() {
            suffix[j] = poses[j] * suffix[j + 1];
        }
        let predicted = prefix[d];
        let errors = (
            predicted.translation_distance(observed),
            predicted.rotation_angle(observed),
        );
        let mut targets = Vec::with_capacity(d);
        for j in 0..d {
            let t = prefix[j].inverse() * observed * suffix[j + 1].inverse();
            check_finite_pose("target", &t).map_err(|e| e.in_block(j))?;
            targets.push(t.to_vec12());
        }
        Ok(StepTargets { errors, targets })
    }

    fn apply_step(&mut self, q: &[f64], step: &StepTargets, rates: &Rates) -> Result<()> {
        let ranges = self.blocks().ranges();
        for (j, ((m, r), t)) in self
            .models_mut()
            .iter_mut()
            .zip(ranges)
            .zip(&step.targets)
            .enumerate()
        {
            let rate = rates.per_block()[j];
            if rate > 0.0 {
                m.update(&q[r], t, rate).map_err(|e| e.in_block(j))?;
            }
        }
        Ok(())
    }
}

/// Every entry of `pose` finite, else [`CoreError::NonFinite`] naming the entry.
fn check_finite_pose(what: &str, pose: &Se3) -> Result<()> {
    for (r, &value) in pose.to_vec12().iter().enumerate() {
        if !value.is_finite() {
            let (name, index) = if r < 9 {
                ("rotation", format!("({}, {})", r / 3, r % 3))
            } else {
                ("translation", format!("{}", r - 9))
            };
            return Err(CoreError::NonFinite {
                what: format!("{what}: {name} entry {index}"),
                value,
            });
        }
    }
    Ok(())
}

/// Validates an outlier threshold of [`OnlineOptions`].
fn check_threshold(threshold: Option<(f64, f64)>) -> Result<()> {
    match threshold {
        Some((m, rad)) if !(m.is_finite() && m > 0.0 && rad.is_finite() && rad > 0.0) => {
            Err(CoreError::InvalidParameter(format!(
                "outlier threshold ({m} m, {rad} rad) must be finite and > 0"
            )))
        }
        _ => Ok(()),
    }
}

/// Algorithm 3 on `samples` uniformly random joint vectors inside the model's ranges (drawn
/// from `rng`; a count whose joint vectors do not fit in the available memory is refused
/// before drawing, [`OnlineOptions::max_memory`]). See [`adapt_on`].
pub fn adapt<M: PoseModel, R: Robot + ?Sized, F>(
    model: &mut Decomposed<M>,
    robot: &mut R,
    samples: usize,
    options: &OnlineOptions,
    rng: &mut dyn Rng,
    on_step: F,
) -> Result<OnlineReport>
where
    F: FnMut(&OnlineStep<'_, M>) -> Result<()>,
{
    // The same draws as before, but a count that does not fit in memory is refused up front.
    let configs = uniform_configs_within(model.ranges(), samples, &options.memory, rng)?;
    adapt_on(model, robot, &configs, options, on_step)
}

/// Algorithm 3 on the given joint vectors: for each, move the robot, observe `T`, and
/// [`Decomposed::update_towards`]. `on_step` is called after every used sample (use it to
/// evaluate the model every k samples); the model's sample count grows by the movements made.
///
/// Faults mid-stream: a robot error, or an observation that is not finite, is an error naming
/// the sample, and the model is left as it was after the previous sample. With
/// [`OnlineOptions::with_outlier_threshold`] a non-finite observation, or one farther from the
/// model's prediction than the threshold, is instead skipped — the model is not touched, as if
/// the sample had not been in the stream — and its index recorded in [`OnlineReport::skipped`].
pub fn adapt_on<M: PoseModel, R: Robot + ?Sized, F>(
    model: &mut Decomposed<M>,
    robot: &mut R,
    configs: &[Vec<f64>],
    options: &OnlineOptions,
    mut on_step: F,
) -> Result<OnlineReport>
where
    F: FnMut(&OnlineStep<'_, M>) -> Result<()>,
{
    let rates = Rates::new(
        model.blocks().len(),
        options.rates.as_deref(),
        options.active.as_deref(),
    )?;
    if robot.dof() != model.dof() {
        return Err(CoreError::WrongLength {
            what: "robot joints".into(),
            got: robot.dof(),
            expected: model.dof(),
        });
    }
    check_threshold(options.outlier_threshold)?;
    let start = robot.movements();
    let mut report = OnlineReport {
        samples: 0,
        position_errors: Vec::with_capacity(configs.len()),
        orientation_errors: Vec::with_capacity(configs.len()),
        skipped: Vec::new(),
    };
    for (i, q) in configs.iter().enumerate() {
        let t = robot
            .move_and_observe(q)
            .map_err(|e| CoreError::from(e).at_sample(i))?;
        let step = match (model.step_targets(q, &t, &rates), options.outlier_threshold) {
            (Ok(step), Some((m, rad))) if !(step.errors.0 <= m && step.errors.1 <= rad) => {
                report.skipped.push(i);
                continue;
            }
            (Ok(step), _) => step,
            (Err(CoreError::NonFinite { .. }), Some(_)) if !t.is_finite() => {
                report.skipped.push(i);
                continue;
            }
            (Err(CoreError::InBlock { error, .. }), Some(_)) if matches!(&*error, CoreError::NonFinite { what, .. } if what.starts_with("target")) =>
            {
                // A finite observation whose block targets overflow: as far off as can be.
                report.skipped.push(i);
                continue;
            }
            (Err(e), _) => return Err(e.at_sample(i)),
        };
        model
            .apply_step(q, &step, &rates)
            .map_err(|e| e.at_sample(i))?;
        let (pe, oe) = step.errors;
        report.position_errors.push(pe);
        report.orientation_errors.push(oe);
        let movements = robot.movements().saturating_sub(start);
        on_step(&OnlineStep {
            sample: i,
            movements,
            q,
            position_error: pe,
            orientation_error: oe,
            model,
        })?;
    }
    report.samples = robot.movements().saturating_sub(start);
    let total = model.samples() + report.samples;
    model.set_samples(total);
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reports_without_skips_serialise_as_before() {
        let mut r = OnlineReport {
            samples: 1,
            position_errors: vec![0.5],
            orientation_errors: vec![0.25],
            skipped: vec![],
        };
        let before = r#"{"samples":1,"position_errors":[0.5],"orientation_errors":[0.25]}"#;
        assert_eq!(serde_json::to_string(&r).unwrap(), before);
        r.skipped.push(3);
        assert!(
            serde_json::to_string(&r)
                .unwrap()
                .ends_with(r#","skipped":[3]}"#)
        );
    }

    #[test]
    fn rates_are_validated() {
        assert_eq!(Rates::new(2, None, None).unwrap().per_block(), &[0.5, 0.5]);
        assert_eq!(
            Rates::new(2, None, Some(&[1])).unwrap().per_block(),
            &[0.0, 0.5]
        );
        assert_eq!(
            Rates::new(2, Some(&[1.0]), Some(&[1])).unwrap().per_block(),
            &[0.0, 1.0]
        );
        // Inactive blocks' rates are ignored.
        assert_eq!(
            Rates::new(2, Some(&[0.7, 0.9]), Some(&[1]))
                .unwrap()
                .per_block(),
            &[0.0, 0.9]
        );
        let e = Rates::new(2, Some(&[0.6, 0.6]), None).unwrap_err();
        assert!(e.to_string().contains("overshoot"), "{e}");
        assert!(Rates::new(2, Some(&[0.0, 0.5]), None).is_err());
        assert!(Rates::new(2, Some(&[-0.1, 0.5]), None).is_err());
        assert!(Rates::new(2, Some(&[f64::NAN, 0.5]), None).is_err());
        assert!(Rates::new(2, Some(&[0.5, 0.2, 0.1]), None).is_err());
        assert!(Rates::new(2, None, Some(&[2])).is_err());
        assert!(Rates::new(2, None, Some(&[1, 1])).is_err());
        assert!(Rates::new(2, None, Some(&[])).is_err());
    }
}
