//! The learner seam: [`PoseModel`] (a fitted map from joints to a raw pose 12-vector) and
//! [`LearnerSpec`] (the hyper-parameters that are fitted into one).

use kinedec_lie::Vec12;
use nalgebra::{Dyn, OMatrix, U12};
use rand::Rng;

use crate::{CoreError, Result};

/// A 12 × k matrix: the derivative of a raw 12-vector ([`Vec12`] layout, one row per entry)
/// with respect to `k` inputs (one column per input).
pub type Matrix12xX = OMatrix<f64, U12, Dyn>;

/// A raw 12-vector and its derivatives with respect to the `k` inputs of a model.
///
/// ```
/// use kinedec_core::RawJacobian;
/// // Two inputs: ∂v/∂q0 = e0, ∂v/∂q1 = e9 (row-major 12 × 2 buffer).
/// let mut rows = [0.0; 24];
/// rows[0] = 1.0;
/// rows[9 * 2 + 1] = 1.0;
/// let j = RawJacobian::from_row_major([0.0; 12], &rows)?;
/// assert_eq!((j.dof(), j.get(0, 0), j.get(9, 1), j.jacobian[(9, 1)]), (2, 1.0, 1.0, 1.0));
/// assert_eq!(j.column(1)[9], 1.0);
/// # Ok::<(), kinedec_core::CoreError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RawJacobian {
    /// The raw output (rotation row-major, then translation; not projected).
    pub value: Vec12,
    /// `∂value/∂q`, 12 × k: row `r` is entry `r` of the 12-vector, column `c` is input `c`.
    pub jacobian: Matrix12xX,
}

impl RawJacobian {
    /// From a 12 × k **row-major** buffer (entry `(r, c)` at `r * k + c`), the form learners
    /// compute natively; its length must be a multiple of 12.
    pub fn from_row_major(value: Vec12, jacobian: &[f64]) -> Result<Self> {
        if !jacobian.len().is_multiple_of(12) {
            return Err(CoreError::InvalidModel(format!(
                "a 12-row Jacobian buffer has {} entries, not a multiple of 12",
                jacobian.len()
            )));
        }
        Ok(Self {
            value,
            jacobian: Matrix12xX::from_row_slice(jacobian),
        })
    }

    /// Number of inputs `k` (columns).
    pub fn dof(&self) -> usize {
        self.jacobian.ncols()
    }

    /// Entry `(row, col)` (`row` in `0..12`, `col` in `0..k`; panics outside).
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.jacobian[(row, col)]
    }

    /// The column `∂value/∂q_col` as a 12-vector.
    pub fn column(&self, col: usize) -> Vec12 {
        std::array::from_fn(|r| self.jacobian[(r, col)])
    }
}

/// A learned map `R^k → R^12` from the joints of one block to the raw 12 entries of a pose
/// (rotation row-major, then translation, [`kinedec_lie::Vec12`]).
///
/// Implementations know nothing of robots: they are fitted from (input, pose) pairs by a
/// [`LearnerSpec`]. The core projects the raw output onto SE(3) before any product or inverse.
pub trait PoseModel: Send + Sync {
    /// Number of inputs `k`.
    fn dof(&self) -> usize;

    /// The raw 12-vector at `q` (`q.len() == dof()`).
    fn predict_raw(&self, q: &[f64]) -> Result<Vec12>;

    /// The raw 12-vector and its 12 × k Jacobian at `q`.
    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian>;

    /// [`PoseModel::jacobian_raw`] into caller-owned buffers, for query loops that must not
    /// allocate: the raw value into `value` and the 12 × k Jacobian **row-major** into
    /// `jacobian` (length `12·k`, entry `(r, c)` at `r·k + c`, as
    /// [`RawJacobian::from_row_major`] reads it). The default calls
    /// [`PoseModel::jacobian_raw`] and copies; learners that can evaluate in place override it.
    fn jacobian_raw_into(&self, q: &[f64], value: &mut Vec12, jacobian: &mut [f64]) -> Result<()> {
        let rj = self.jacobian_raw(q)?;
        let k = rj.dof();
        if jacobian.len() != 12 * k {
            return Err(CoreError::WrongLength {
                what: "raw Jacobian buffer".into(),
                got: jacobian.len(),
                expected: 12 * k,
            });
        }
        *value = rj.value;
        for (r, row) in jacobian.chunks_exact_mut(k.max(1)).enumerate().take(12) {
            for (c, v) in row.iter_mut().enumerate() {
                *v = rj.jacobian[(r, c)];
            }
        }
        Ok(())
    }

    /// Raw predictions for many inputs; the default loops over [`PoseModel::predict_raw`].
    fn predict_raw_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Vec12>> {
        qs.iter()
            .enumerate()
            .map(|(i, q)| self.predict_raw(q).map_err(|e| e.at_sample(i)))
            .collect()
    }

    /// Online learning: moves the output at `q` towards `target` with step `rate ∈ (0, 1]`
    /// (`rate = 1` should reproduce `target` at `q`). Offline-only learners keep the default,
    /// which returns [`CoreError::UpdateUnsupported`].
    fn update(&mut self, q: &[f64], target: &Vec12, rate: f64) -> Result<()> {
        let _ = (q, target, rate);
        Err(CoreError::UpdateUnsupported)
    }

    /// For models linear in their weights, `raw(q) = Σ_a φ_a(q)·w_a` with one 12-vector `w_a`
    /// per basis function: the basis row `φ(q)`. `None` (the default) for other models; joint
    /// refinement ([`crate::refine`]) needs it.
    fn linear_basis(&self, q: &[f64]) -> Result<Option<Vec<f64>>> {
        let _ = q;
        Ok(None)
    }

    /// Replaces the weights of a linear model: basis-function-major, `12` entries per basis
    /// function of [`PoseModel::linear_basis`]. The default refuses
    /// ([`CoreError::InvalidModel`]).
    fn set_linear_weights(&mut self, weights: Vec<f64>) -> Result<()> {
        let _ = weights;
        Err(CoreError::InvalidModel(
            "this model is not linear in its weights".into(),
        ))
    }
}

/// What a learner will ask for and hold while learning one block ([`LearnerSpec::training_size`]),
/// computed without allocating, with saturating arithmetic (`u128::MAX`: too many to count).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrainingSize {
    /// What the learner builds, for messages ("PSOM of 100^4 nodes", "GMM of 20 components").
    pub what: String,
    /// Training inputs the learner will return from [`LearnerSpec::training_inputs`].
    pub samples: u128,
    /// Bytes the fit and the fitted model hold besides the inputs and targets themselves
    /// (weights, normal equations, data matrices, responsibilities, ...).
    pub learner_bytes: u128,
}

/// Hyper-parameters of a learner: what is fitted into a [`PoseModel`] (linfa style).
///
/// The learner decides where the robot must go ([`LearnerSpec::training_inputs`]: grid nodes
/// for a PSOM, any set for a GMM); the core moves the robot there, turns the end-effector
/// observations into targets for the block, and calls [`LearnerSpec::fit`]. The learner sees
/// joint values of its own block and target poses, never the robot.
pub trait LearnerSpec: Send + Sync {
    /// The fitted model.
    type Model: PoseModel;

    /// The inputs (each of length `ranges.len()`, inside `ranges`) the learner wants samples at.
    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>>;

    /// How many inputs this learner will ask for on `ranges` and how many bytes its fit needs,
    /// without allocating them. The core checks the total against its [`crate::MemoryBudget`]
    /// before calling [`LearnerSpec::training_inputs`] or [`LearnerSpec::fit`], so an absurd
    /// request fails at once with its size instead of aborting on allocation. The default,
    /// `Ok(None)`, means "unknown" and skips the check.
    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>> {
        let _ = ranges;
        Ok(None)
    }

    /// Fits a model from `targets[i]` observed at `inputs[i]` (the inputs returned by
    /// [`LearnerSpec::training_inputs`] for the same `ranges`).
    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        rng: &mut dyn Rng,
    ) -> Result<Self::Model>;
}

impl<M: PoseModel + ?Sized> PoseModel for Box<M> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        (**self).predict_raw(q)
    }
    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        (**self).jacobian_raw(q)
    }
    fn jacobian_raw_into(&self, q: &[f64], value: &mut Vec12, jacobian: &mut [f64]) -> Result<()> {
        (**self).jacobian_raw_into(q, value, jacobian)
    }
    fn predict_raw_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Vec12>> {
        (**self).predict_raw_batch(qs)
    }
    fn update(&mut self, q: &[f64], target: &Vec12, rate: f64) -> Result<()> {
        (**self).update(q, target, rate)
    }
    fn linear_basis(&self, q: &[f64]) -> Result<Option<Vec<f64>>> {
        (**self).linear_basis(q)
    }
    fn set_linear_weights(&mut self, weights: Vec<f64>) -> Result<()> {
        (**self).set_linear_weights(weights)
    }
}

/// Checks that `q` has `expected` finite entries; a helper for [`PoseModel`] implementors.
pub fn check_input(q: &[f64], expected: usize) -> Result<()> {
    if q.len() != expected {
        return Err(CoreError::WrongLength {
            what: "model input".into(),
            got: q.len(),
            expected,
        });
    }
    for (i, &v) in q.iter().enumerate() {
        if !v.is_finite() {
            return Err(CoreError::NonFinite {
                what: format!("model input {i}"),
                value: v,
            });
        }
    }
    Ok(())
}
