//! Online learning: Algorithm 3 for `d` blocks (concurrent updates from end-effector poses),
//! with per-block rates and the single-block modes of Appendix B.

use kinedec_lie::Se3;
use kinedec_robot::Robot;
use rand::Rng;

use crate::learn::uniform_in;
use crate::model::PoseModel;
use crate::{CoreError, Decomposed, Result};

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
                    "block {j} does not exist (the model has {d} blocks, numbered from 0)"
                )));
            }
            if active[..i].contains(&j) {
                return Err(CoreError::InvalidRates(format!("block {j} selected twice")));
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
                    "rate of block {j} is {v}; rates must lie in (0, 1]"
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
    /// Robot movements made.
    pub samples: usize,
    /// Per sample: position error before its update (metres) — the online learning curve.
    pub position_errors: Vec<f64>,
    /// Per sample: orientation error before its update (radians).
    pub orientation_errors: Vec<f64>,
}

impl<M: PoseModel> Decomposed<M> {
    /// One step of Algorithm 3 with an observation `observed = K(q)`: computes every block's
    /// target `(N_<j)⁻¹·T·(N_>j)⁻¹` from the current, orthonormalised outputs of the others
    /// *before* any update, then moves each active block towards its target with its rate.
    /// Returns the (position m, orientation rad) error before the update.
    pub fn update_towards(
        &mut self,
        q: &[f64],
        observed: &Se3,
        rates: &Rates,
    ) -> Result<(f64, f64)> {
        let d = self.blocks().len();
        if rates.per_block().len() != d {
            return Err(CoreError::InvalidRates(format!(
                "rates are for {} blocks, the model has {d}",
                rates.per_block().len()
            )));
        }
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
        let targets: Vec<Se3> = (0..d)
            .map(|j| prefix[j].inverse() * observed * suffix[j + 1].inverse())
            .collect();
        let ranges = self.blocks().ranges();
        for (j, ((m, r), t)) in self
            .models_mut()
            .iter_mut()
            .zip(ranges)
            .zip(&targets)
            .enumerate()
        {
            let rate = rates.per_block()[j];
            if rate > 0.0 {
                m.update(&q[r], &t.to_vec12(), rate)
                    .map_err(|e| e.in_block(j))?;
            }
        }
        Ok(errors)
    }
}

/// Algorithm 3 on `samples` uniformly random joint vectors inside the model's ranges (drawn
/// from `rng`). See [`adapt_on`].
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
    let configs: Vec<Vec<f64>> = (0..samples)
        .map(|_| uniform_in(model.ranges(), rng))
        .collect();
    adapt_on(model, robot, &configs, options, on_step)
}

/// Algorithm 3 on the given joint vectors: for each, move the robot, observe `T`, and
/// [`Decomposed::update_towards`]. `on_step` is called after every sample (use it to evaluate
/// the model every k samples); the model's sample count grows by the movements made.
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
    let start = robot.movements();
    let mut report = OnlineReport {
        samples: 0,
        position_errors: Vec::with_capacity(configs.len()),
        orientation_errors: Vec::with_capacity(configs.len()),
    };
    for (i, q) in configs.iter().enumerate() {
        let t = robot
            .move_and_observe(q)
            .map_err(|e| CoreError::from(e).at_sample(i))?;
        let (pe, oe) = model
            .update_towards(q, &t, &rates)
            .map_err(|e| e.at_sample(i))?;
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
