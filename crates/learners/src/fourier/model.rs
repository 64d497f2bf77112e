//! [`FourierModel`]: a fitted Fourier block, its evaluation, Jacobian, file form and the exact
//! conversion of a known block function into the basis.

use std::cell::RefCell;

use kinedec_core::{CoreError, PoseModel, RawJacobian, Result, check_input};
use kinedec_lie::Vec12;
use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::basis::{FourierAxis, basis_len, tensor};
use crate::LearnerError;
use crate::scratch::with_scratch;

/// Inputs per parallel chunk of a batch prediction (fixed, so results do not depend on the
/// thread count; each input is computed on its own anyway).
const BATCH_CHUNK: usize = 4096;

/// A block's map from its joints to the 12 raw pose entries, linear in its weights:
/// `raw(θ) = Σ_a φ_a(θ)·w_a` over the tensor product of its axes' bases (the last joint
/// varying fastest), one 12-vector `w_a` per basis function.
///
/// The file form is `{"axes": [...], "weights": [...]}`; loading checks the axes and the basis
/// size (at most [`super::MAX_BASIS`] functions, computed before anything is allocated from it)
/// and that there are exactly `12 ×` that many finite weights.
///
/// ```
/// use kinedec_core::PoseModel;
/// use kinedec_learners::{FourierAxis, FourierModel};
/// use kinedec_lie::{Se3, Vector3};
/// // One revolute joint: a rotation about z then a 0.3 m link, converted exactly at order 1.
/// let f = |q: &[f64]| Ok((Se3::from_rotation_z(q[0]) * Se3::from_translation(Vector3::new(0.3, 0.0, 0.0))).to_vec12());
/// let m = FourierModel::from_function(vec![FourierAxis::Periodic { order: 1 }], f)?;
/// let q = [9.0]; // far outside one turn: the basis is periodic
/// let expected = f(&q)?;
/// let got = m.predict_raw(&q)?;
/// assert!(got.iter().zip(&expected).all(|(a, b)| (a - b).abs() < 1e-12));
/// let back: FourierModel = serde_json::from_str(&serde_json::to_string(&m)?)?;
/// assert_eq!(back, m);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FourierRepr")]
pub struct FourierModel {
    axes: Vec<FourierAxis>,
    weights: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FourierRepr {
    axes: Vec<FourierAxis>,
    weights: Vec<f64>,
}

impl TryFrom<FourierRepr> for FourierModel {
    type Error = CoreError;
    fn try_from(r: FourierRepr) -> Result<Self> {
        Self::new(r.axes, r.weights)
    }
}

/// Per-thread evaluation scratch: per-axis values and derivatives, basis rows.
#[derive(Default)]
struct Scratch {
    vals: Vec<f64>,
    dvals: Vec<f64>,
    row: Vec<f64>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

impl FourierModel {
    /// A model from its axes and weights (`12 ×` basis size, basis-function-major, finite).
    pub fn new(axes: Vec<FourierAxis>, weights: Vec<f64>) -> Result<Self> {
        if axes.is_empty() {
            return Err(LearnerError::InvalidSpec(
                "a Fourier block needs at least one joint".into(),
            )
            .into());
        }
        let p = basis_len(&axes)?;
        if weights.len() != 12 * p {
            return Err(LearnerError::BadData(format!(
                "a Fourier block of {p} basis functions has {} weights, expected {}",
                weights.len(),
                12 * p
            ))
            .into());
        }
        if let Some(&bad) = weights.iter().find(|w| !w.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "Fourier weight".into(),
                value: bad,
            });
        }
        Ok(Self { axes, weights })
    }

    /// The block whose every output is the identity pose (weights of the constant only): a
    /// template for a fit that sets all weights.
    pub fn identity(axes: Vec<FourierAxis>) -> Result<Self> {
        let p = basis_len(&axes)?;
        let mut weights = vec![0.0; 12 * p];
        for k in [0, 4, 8] {
            weights[k] = 1.0;
        }
        Self::new(axes, weights)
    }

    /// The **exact conversion** of a known block function `f: θ_B ↦ raw 12-vector` into the
    /// basis: `f` is sampled on the tensor grid of `2·order + 1` equispaced angles over a full
    /// turn per periodic axis, `degree + 1` Chebyshev points per polynomial axis (the held value
    /// for a fixed axis), and the weights interpolate it. A trigonometric polynomial of at most
    /// that order (and a polynomial of at most that degree) is reproduced exactly, everywhere:
    /// the sub-kinematics of a rigid chain's block at order 1 and degree 1.
    pub fn from_function(
        axes: Vec<FourierAxis>,
        mut f: impl FnMut(&[f64]) -> Result<Vec12>,
    ) -> Result<Self> {
        let p = basis_len(&axes)?;
        let nodes: Vec<Vec<f64>> = axes.iter().map(interpolation_nodes).collect();
        let model = Self::identity(axes)?;
        let k = model.axes.len();
        let mut inputs = Vec::with_capacity(p);
        let mut idx = vec![0usize; k];
        for _ in 0..p {
            inputs.push((0..k).map(|j| nodes[j][idx[j]]).collect::<Vec<f64>>());
            for j in (0..k).rev() {
                idx[j] += 1;
                if idx[j] < nodes[j].len() {
                    break;
                }
                idx[j] = 0;
            }
        }
        let targets: Vec<Vec12> = inputs
            .iter()
            .enumerate()
            .map(|(i, x)| f(x).map_err(|e| e.at_sample(i)))
            .collect::<Result<_>>()?;
        model.refit(&inputs, &targets, 0.0)
    }

    /// The same basis with weights fitted to `targets[i]` at `inputs[i]` by least squares, with
    /// a relative ridge (times the mean diagonal of the normal equations).
    pub fn refit(&self, inputs: &[Vec<f64>], targets: &[Vec12], ridge: f64) -> Result<Self> {
        if inputs.len() != targets.len() {
            return Err(LearnerError::BadData(format!(
                "Fourier fit: {} inputs but {} targets",
                inputs.len(),
                targets.len()
            ))
            .into());
        }
        let p = self.basis_len();
        if inputs.len() < p {
            return Err(LearnerError::BadData(format!(
                "Fourier fit: {} samples for {p} basis functions; give at least {p}",
                inputs.len()
            ))
            .into());
        }
        let mut h = DMatrix::<f64>::zeros(p, p);
        let mut g = DMatrix::<f64>::zeros(p, 12);
        let mut row = vec![0.0; p];
        for (i, (x, t)) in inputs.iter().zip(targets).enumerate() {
            self.basis_into(x, &mut row).map_err(|e| e.at_sample(i))?;
            for a in 0..p {
                if row[a] == 0.0 {
                    continue;
                }
                for b in 0..p {
                    h[(a, b)] += row[a] * row[b];
                }
                for (k, &tk) in t.iter().enumerate() {
                    g[(a, k)] += row[a] * tk;
                }
            }
        }
        let mean = (0..p).map(|a| h[(a, a)]).sum::<f64>() / p as f64;
        for a in 0..p {
            h[(a, a)] += ridge * mean;
        }
        let x = h.lu().solve(&g).ok_or_else(|| {
            LearnerError::BadData(
                "Fourier fit: the samples do not determine the weights (singular normal equations)"
                    .into(),
            )
        })?;
        let weights = (0..12 * p).map(|s| x[(s / 12, s % 12)]).collect();
        Self::new(self.axes.clone(), weights)
    }

    /// The axes, one per joint of the block.
    pub fn axes(&self) -> &[FourierAxis] {
        &self.axes
    }

    /// The weights, 12 per basis function.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Basis functions (the tensor product of the axes' sizes).
    pub fn basis_len(&self) -> usize {
        self.weights.len() / 12
    }

    /// The basis row at `q` into `row` (length [`FourierModel::basis_len`]).
    fn basis_into(&self, q: &[f64], row: &mut [f64]) -> Result<()> {
        check_input(q, self.axes.len())?;
        with_scratch(&SCRATCH, |s| {
            self.axis_values(s, q, None);
            let vals = split(&self.axes, &s.vals);
            tensor(&self.axes, &vals, row);
        });
        Ok(())
    }

    /// Per-axis values (and derivatives) at `q` into the scratch, concatenated.
    fn axis_values(&self, s: &mut Scratch, q: &[f64], with_derivatives: Option<()>) {
        let total: usize = self.axes.iter().map(FourierAxis::len).sum();
        s.vals.resize(total, 0.0);
        s.dvals.resize(total, 0.0);
        let mut o = 0;
        for (a, &x) in self.axes.iter().zip(q) {
            let m = a.len();
            let dv = with_derivatives.map(|_| &mut s.dvals[o..o + m]);
            a.eval(x, &mut s.vals[o..o + m], dv);
            o += m;
        }
    }

    /// `Σ_a row[a]·w_a`.
    #[inline]
    fn combine(&self, row: &[f64]) -> Vec12 {
        let mut out = [0.0; 12];
        for (r, w) in row.iter().zip(self.weights.chunks_exact(12)) {
            for k in 0..12 {
                out[k] += r * w[k];
            }
        }
        out
    }

    /// The raw output at a checked `q`, with scratch `s`.
    fn eval_with(&self, s: &mut Scratch, q: &[f64]) -> Vec12 {
        if let [axis] = self.axes.as_slice() {
            // One joint: the basis row is the axis's values themselves.
            let m = axis.len();
            s.vals.resize(m, 0.0);
            axis.eval(q[0], &mut s.vals, None);
            return self.combine(&s.vals);
        }
        self.axis_values(s, q, None);
        s.row.resize(self.basis_len(), 0.0);
        let vals = split(&self.axes, &s.vals);
        tensor(&self.axes, &vals, &mut s.row);
        let row = std::mem::take(&mut s.row);
        let out = self.combine(&row);
        s.row = row;
        out
    }
}

/// The interpolation nodes of one axis (see [`FourierModel::from_function`]).
pub(crate) fn interpolation_nodes(a: &FourierAxis) -> Vec<f64> {
    match *a {
        FourierAxis::Periodic { order } => {
            let n = 2 * order + 1;
            (0..n)
                .map(|k| std::f64::consts::TAU * k as f64 / n as f64)
                .collect()
        }
        FourierAxis::Polynomial { degree, lo, hi } => {
            let n = degree + 1;
            (0..n)
                .map(|k| {
                    let c = (std::f64::consts::PI * (k as f64 + 0.5) / n as f64).cos();
                    0.5 * (lo + hi) + 0.5 * (hi - lo) * c
                })
                .collect()
        }
        FourierAxis::Fixed { value } => vec![value],
    }
}

/// The concatenated per-axis values split into one slice per axis.
fn split<'a>(axes: &[FourierAxis], vals: &'a [f64]) -> Vec<&'a [f64]> {
    let mut out = Vec::with_capacity(axes.len());
    let mut o = 0;
    for a in axes {
        out.push(&vals[o..o + a.len()]);
        o += a.len();
    }
    out
}

impl PoseModel for FourierModel {
    fn dof(&self) -> usize {
        self.axes.len()
    }

    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        check_input(q, self.axes.len())?;
        Ok(with_scratch(&SCRATCH, |s| self.eval_with(s, q)))
    }

    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        let mut value = [0.0; 12];
        let mut jac = vec![0.0; 12 * self.dof()];
        self.jacobian_raw_into(q, &mut value, &mut jac)?;
        RawJacobian::from_row_major(value, &jac)
    }

    /// Exact: the derivative of each axis's basis, in the tensor product with the others'
    /// values. Allocation-free once this thread's scratch has grown.
    fn jacobian_raw_into(&self, q: &[f64], value: &mut Vec12, jacobian: &mut [f64]) -> Result<()> {
        let k = self.axes.len();
        check_input(q, k)?;
        if jacobian.len() != 12 * k {
            return Err(CoreError::WrongLength {
                what: "raw Jacobian buffer".into(),
                got: jacobian.len(),
                expected: 12 * k,
            });
        }
        with_scratch(&SCRATCH, |s| {
            self.axis_values(s, q, Some(()));
            let p = self.basis_len();
            s.row.resize(p, 0.0);
            let mut row = std::mem::take(&mut s.row);
            let vals = split(&self.axes, &s.vals);
            tensor(&self.axes, &vals, &mut row);
            *value = self.combine(&row);
            for c in 0..k {
                let mut with_d = vals.clone();
                let o: usize = self.axes[..c].iter().map(FourierAxis::len).sum();
                with_d[c] = &s.dvals[o..o + self.axes[c].len()];
                tensor(&self.axes, &with_d, &mut row);
                let col = self.combine(&row);
                for (r, v) in col.iter().enumerate() {
                    jacobian[r * k + c] = *v;
                }
            }
            s.row = row;
        });
        Ok(())
    }

    /// In parallel over fixed chunks of inputs, each with its thread's scratch.
    fn predict_raw_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Vec12>> {
        let k = self.axes.len();
        qs.par_chunks(BATCH_CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                with_scratch(&SCRATCH, |s| {
                    chunk
                        .iter()
                        .enumerate()
                        .map(|(i, q)| {
                            check_input(q, k).map_err(|e| e.at_sample(c * BATCH_CHUNK + i))?;
                            Ok(self.eval_with(s, q))
                        })
                        .collect::<Result<Vec<_>>>()
                })
            })
            .collect::<Result<Vec<_>>>()
            .map(|parts| parts.into_iter().flatten().collect())
    }

    fn linear_basis(&self, q: &[f64]) -> Result<Option<Vec<f64>>> {
        let mut row = vec![0.0; self.basis_len()];
        self.basis_into(q, &mut row)?;
        Ok(Some(row))
    }

    fn set_linear_weights(&mut self, weights: Vec<f64>) -> Result<()> {
        let checked = Self::new(self.axes.clone(), weights)?;
        self.weights = checked.weights;
        Ok(())
    }
}
