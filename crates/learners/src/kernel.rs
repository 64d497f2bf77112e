//! A local residual learner: kernel ridge regression `R^k → R^m` with a periodic feature map
//! for angular inputs and hyper-parameters chosen by cross-validation.
//!
//! Global models (a calibrated chain, a Fourier basis over the whole joint range) miss what is
//! local: a gear's eccentricity at one angle, a cable's pull in one posture. What they leave
//! behind is a smooth function of the joints with a short correlation length, and a kernel
//! method is the natural learner for it: no basis to choose, as local as the data say.
//!
//! # Model
//!
//! Inputs are mapped to features `φ(x)`: an angular input `θ` to `(cos θ, sin θ)` (so the
//! model is periodic and the joints' range, even beyond 2π, does not matter), a linear one to
//! itself. The kernel is the Gaussian `k(x, x′) = exp(−|φ(x) − φ(x′)|² / (2ℓ²))` and the
//! prediction `f(x) = μ + Σ_i α_i k(x, x_i)` with `α = (K + λI)⁻¹ (Y − μ)` (kernel ridge
//! regression, equal to the posterior mean of a Gaussian process with noise variance `λ`).
//!
//! # Hyper-parameters
//!
//! `ℓ` and `λ` are chosen from the training data: for every candidate `ℓ` the kernel matrix
//! of a selection set is decomposed once (`K = U Λ Uᵀ`), and for every candidate `λ` the
//! leave-one-out residuals follow in closed form, `e_i = (y_i − ŷ_i) / (1 − H_ii)` with the hat
//! matrix `H = U Λ(Λ + λ)⁻¹ Uᵀ`. The pair with the smallest mean squared leave-one-out
//! residual wins. When there are more samples than [`KernelRidgeSpec::selection_samples`], the
//! selection set is a random subset drawn with the caller's seeded RNG. The final model is
//! fitted on all samples by a Cholesky factorisation of `K + λI`.
//!
//! The matrix is `n × n`: [`KernelRidgeSpec::max_samples`] bounds `n` before anything is
//! allocated.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use kinedec_core::{CoreError, ResidualModel, Result};
use rand::Rng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::LearnerError;

/// How one input enters the feature map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputKind {
    /// An angle: features `(cos θ, sin θ)`.
    Angle,
    /// A linear coordinate: the feature is the value itself.
    Linear,
}

/// Kernel ridge regression's settings: the inputs' kinds and the candidate hyper-parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KernelRidgeSpec {
    /// One kind per input.
    pub inputs: Vec<InputKind>,
    /// Candidate length scales `ℓ`, in feature units (for angles, `ℓ = 0.5` is a correlation
    /// over about 30°).
    pub length_scales: Vec<f64>,
    /// Candidate regularisers `λ` (the noise-to-signal variance ratio of the Gaussian-process
    /// reading; the kernel's diagonal is 1).
    pub regularisers: Vec<f64>,
    /// Most samples the hyper-parameter selection decomposes (a seeded random subset beyond).
    pub selection_samples: usize,
    /// Most training samples (the kernel matrix is `n × n`).
    pub max_samples: usize,
}

impl KernelRidgeSpec {
    /// Candidates `ℓ ∈ {0.25, 0.35, 0.5, 0.7, 1, 1.4}`, `λ ∈ {10⁻³, …, 1}` (7 values), at most
    /// 1200 samples for the selection and 12 000 in all.
    pub fn new(inputs: Vec<InputKind>) -> Self {
        KernelRidgeSpec {
            inputs,
            length_scales: vec![0.25, 0.35, 0.5, 0.7, 1.0, 1.4],
            regularisers: vec![1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0],
            selection_samples: 1200,
            max_samples: 12_000,
        }
    }

    fn validate(&self) -> Result<()> {
        let bad = |what: String| Err(LearnerError::InvalidSpec(what).into());
        if self.inputs.is_empty() {
            return bad("kernel ridge: no inputs".into());
        }
        for (name, list) in [
            ("length_scales", &self.length_scales),
            ("regularisers", &self.regularisers),
        ] {
            if list.is_empty() {
                return bad(format!("kernel ridge: no candidate {name}"));
            }
            if let Some(v) = list.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return bad(format!(
                    "kernel ridge: {name} entry {v} must be finite and > 0"
                ));
            }
        }
        if self.selection_samples < 2 {
            return bad(format!(
                "kernel ridge: selection_samples {} (at least 2 for leave-one-out)",
                self.selection_samples
            ));
        }
        Ok(())
    }

    /// Fits the model to `inputs[s] ↦ targets[s]` (module documentation), choosing the
    /// hyper-parameters with `rng`. Errors: no samples, more than `max_samples`, ragged or
    /// non-finite data, a kernel matrix that is not positive definite.
    pub fn fit(
        &self,
        inputs: &[Vec<f64>],
        targets: &[Vec<f64>],
        rng: &mut dyn Rng,
    ) -> Result<KernelRidgeModel> {
        self.validate()?;
        let n = inputs.len();
        if n < 2 {
            return Err(LearnerError::BadData(format!(
                "kernel ridge needs at least 2 samples, got {n}"
            ))
            .into());
        }
        if n > self.max_samples {
            return Err(LearnerError::BadData(format!(
                "kernel ridge: {n} samples exceed max_samples {} (the kernel matrix would take \
                 {} MB)",
                self.max_samples,
                (n as u128 * n as u128 * 8) >> 20
            ))
            .into());
        }
        if targets.len() != n {
            return Err(CoreError::WrongLength {
                what: "kernel ridge targets".into(),
                got: targets.len(),
                expected: n,
            });
        }
        let k = self.inputs.len();
        let m = targets[0].len();
        if m == 0 {
            return Err(LearnerError::BadData("kernel ridge: targets of 0 entries".into()).into());
        }
        for (s, (x, y)) in inputs.iter().zip(targets).enumerate() {
            check_vector(x, k, "input", s)?;
            check_vector(y, m, "target", s)?;
        }
        let features: Vec<f64> = inputs
            .iter()
            .flat_map(|x| features(&self.inputs, x))
            .collect();
        let f = features.len() / n;
        let mean: Vec<f64> = (0..m)
            .map(|j| targets.iter().map(|y| y[j]).sum::<f64>() / n as f64)
            .collect();
        // Selection set.
        let mut order: Vec<usize> = (0..n).collect();
        if n > self.selection_samples {
            order.shuffle(rng);
            order.truncate(self.selection_samples);
            order.sort_unstable();
        }
        let sel_x: Vec<f64> = order
            .iter()
            .flat_map(|&i| features[i * f..(i + 1) * f].iter().copied())
            .collect();
        let sel_y = Mat::<f64>::from_fn(order.len(), m, |i, j| targets[order[i]][j] - mean[j]);
        let (mut best, mut best_cv) =
            ((self.length_scales[0], self.regularisers[0]), f64::INFINITY);
        for &ell in &self.length_scales {
            let gram = gram(&sel_x, f, ell);
            let eig = gram.self_adjoint_eigen(Side::Lower).map_err(|e| {
                LearnerError::BadData(format!("kernel ridge: eigendecomposition failed ({e:?})"))
            })?;
            let u = eig.U();
            let s = eig.S().column_vector();
            let uty = u.transpose() * &sel_y;
            for &lambda in &self.regularisers {
                let shrink: Vec<f64> = (0..s.nrows())
                    .map(|i| s[i].max(0.0) / (s[i].max(0.0) + lambda))
                    .collect();
                let mut scaled = uty.clone();
                for (i, sh) in shrink.iter().enumerate() {
                    for j in 0..m {
                        scaled[(i, j)] *= sh;
                    }
                }
                let fitted = u * &scaled;
                let mut sse = 0.0;
                for i in 0..order.len() {
                    let h: f64 = (0..shrink.len())
                        .map(|a| u[(i, a)] * u[(i, a)] * shrink[a])
                        .sum();
                    let denom = (1.0 - h).max(1e-12);
                    for j in 0..m {
                        let e = (sel_y[(i, j)] - fitted[(i, j)]) / denom;
                        sse += e * e;
                    }
                }
                let cv = sse / order.len() as f64;
                if cv < best_cv {
                    best_cv = cv;
                    best = (ell, lambda);
                }
            }
        }
        if !best_cv.is_finite() {
            return Err(LearnerError::BadData(format!(
                "kernel ridge: the leave-one-out error is not finite ({best_cv})"
            ))
            .into());
        }
        let (ell, lambda) = best;
        let mut full = gram(&features, f, ell);
        for i in 0..n {
            full[(i, i)] += lambda;
        }
        let llt = full.as_ref().llt(Side::Lower).map_err(|e| {
            LearnerError::BadData(format!(
                "kernel ridge: K + λI is not positive definite (λ = {lambda}, {e:?})"
            ))
        })?;
        let mut alpha = Mat::<f64>::from_fn(n, m, |i, j| targets[i][j] - mean[j]);
        llt.solve_in_place(alpha.as_mut());
        let weights: Vec<f64> = (0..n)
            .flat_map(|i| (0..m).map(move |j| (i, j)))
            .map(|(i, j)| alpha[(i, j)])
            .collect();
        if let Some(v) = weights.iter().find(|v| !v.is_finite()) {
            return Err(
                LearnerError::BadData(format!("kernel ridge: a non-finite weight ({v})")).into(),
            );
        }
        Ok(KernelRidgeModel {
            inputs: self.inputs.clone(),
            outputs: m,
            length_scale: ell,
            regulariser: lambda,
            loo_rms: best_cv.sqrt(),
            mean,
            centres: features,
            weights,
        })
    }
}

fn check_vector(v: &[f64], len: usize, what: &str, s: usize) -> Result<()> {
    if v.len() != len {
        return Err(CoreError::WrongLength {
            what: format!("kernel ridge {what} {s}"),
            got: v.len(),
            expected: len,
        });
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(LearnerError::BadData(format!(
            "kernel ridge {what} {s} has a non-finite entry ({x})"
        ))
        .into());
    }
    Ok(())
}

/// The feature vector of `x`.
fn features(kinds: &[InputKind], x: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(2 * kinds.len());
    for (kind, &v) in kinds.iter().zip(x) {
        match kind {
            InputKind::Angle => {
                let (s, c) = v.sin_cos();
                out.push(c);
                out.push(s);
            }
            InputKind::Linear => out.push(v),
        }
    }
    out
}

/// The Gaussian kernel matrix of feature rows `x` (`f` features each).
fn gram(x: &[f64], f: usize, ell: f64) -> Mat<f64> {
    let n = x.len() / f;
    let g = -0.5 / (ell * ell);
    Mat::from_fn(n, n, |i, j| {
        let d: f64 = x[i * f..(i + 1) * f]
            .iter()
            .zip(&x[j * f..(j + 1) * f])
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        (g * d).exp()
    })
}

/// A fitted kernel ridge regression (module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "KernelRidgeRepr", into = "KernelRidgeRepr")]
pub struct KernelRidgeModel {
    inputs: Vec<InputKind>,
    outputs: usize,
    length_scale: f64,
    regulariser: f64,
    loo_rms: f64,
    mean: Vec<f64>,
    /// Feature rows of the training samples.
    centres: Vec<f64>,
    /// `α`, sample-major, `outputs` per sample.
    weights: Vec<f64>,
}

/// The saved form of a [`KernelRidgeModel`], checked on load.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct KernelRidgeRepr {
    inputs: Vec<InputKind>,
    outputs: usize,
    length_scale: f64,
    regulariser: f64,
    loo_rms: f64,
    mean: Vec<f64>,
    centres: Vec<f64>,
    weights: Vec<f64>,
}

impl TryFrom<KernelRidgeRepr> for KernelRidgeModel {
    type Error = LearnerError;
    fn try_from(r: KernelRidgeRepr) -> std::result::Result<Self, LearnerError> {
        let f: usize = r
            .inputs
            .iter()
            .map(|k| if *k == InputKind::Angle { 2 } else { 1 })
            .sum();
        let bad = |what: String| Err(LearnerError::BadData(format!("kernel ridge model: {what}")));
        if f == 0 || r.outputs == 0 {
            return bad(format!(
                "{} inputs and {} outputs",
                r.inputs.len(),
                r.outputs
            ));
        }
        if r.mean.len() != r.outputs {
            return bad(format!("{} means for {} outputs", r.mean.len(), r.outputs));
        }
        if !r.centres.len().is_multiple_of(f) {
            return bad(format!(
                "{} centre entries are not rows of {f} features",
                r.centres.len()
            ));
        }
        let n = r.centres.len() / f;
        if r.weights.len() != n * r.outputs {
            return bad(format!(
                "{} weights for {n} centres of {} outputs",
                r.weights.len(),
                r.outputs
            ));
        }
        if !(r.length_scale.is_finite() && r.length_scale > 0.0) {
            return bad(format!("length scale {}", r.length_scale));
        }
        let all = r.mean.iter().chain(&r.centres).chain(&r.weights);
        if let Some(v) = all.into_iter().find(|v| !v.is_finite()) {
            return bad(format!("a non-finite entry ({v})"));
        }
        Ok(KernelRidgeModel {
            inputs: r.inputs,
            outputs: r.outputs,
            length_scale: r.length_scale,
            regulariser: r.regulariser,
            loo_rms: r.loo_rms,
            mean: r.mean,
            centres: r.centres,
            weights: r.weights,
        })
    }
}

impl From<KernelRidgeModel> for KernelRidgeRepr {
    fn from(m: KernelRidgeModel) -> Self {
        KernelRidgeRepr {
            inputs: m.inputs,
            outputs: m.outputs,
            length_scale: m.length_scale,
            regulariser: m.regulariser,
            loo_rms: m.loo_rms,
            mean: m.mean,
            centres: m.centres,
            weights: m.weights,
        }
    }
}

impl KernelRidgeModel {
    /// The chosen length scale `ℓ`.
    pub fn length_scale(&self) -> f64 {
        self.length_scale
    }

    /// The chosen regulariser `λ`.
    pub fn regulariser(&self) -> f64 {
        self.regulariser
    }

    /// Root mean square leave-one-out residual of the chosen pair on the selection set (over
    /// all outputs, per sample).
    pub fn loo_rms(&self) -> f64 {
        self.loo_rms
    }

    /// Training samples (kernel centres).
    pub fn samples(&self) -> usize {
        self.weights.len() / self.outputs
    }

    fn feature_count(&self) -> usize {
        self.centres.len() / self.samples().max(1)
    }

    /// The prediction and, when `jac` is given (`outputs × inputs`, row-major), its Jacobian.
    fn eval(&self, x: &[f64], out: &mut [f64], mut jac: Option<&mut [f64]>) -> Result<()> {
        check_vector(x, self.inputs.len(), "input", 0)?;
        let phi = features(&self.inputs, x);
        let f = phi.len();
        let (k, m) = (self.inputs.len(), self.outputs);
        out.copy_from_slice(&self.mean);
        // ∂φ/∂x per input: angle → (−sin, cos) on its two features.
        let mut dphi = vec![0.0; f];
        let mut owner = vec![0usize; f];
        let mut at = 0;
        for (i, kind) in self.inputs.iter().enumerate() {
            match kind {
                InputKind::Angle => {
                    dphi[at] = -phi[at + 1];
                    dphi[at + 1] = phi[at];
                    owner[at] = i;
                    owner[at + 1] = i;
                    at += 2;
                }
                InputKind::Linear => {
                    dphi[at] = 1.0;
                    owner[at] = i;
                    at += 1;
                }
            }
        }
        if let Some(j) = jac.as_deref_mut() {
            j.fill(0.0);
        }
        let g = -0.5 / (self.length_scale * self.length_scale);
        let mut grad = vec![0.0; k];
        for (c, alpha) in self
            .centres
            .chunks_exact(f)
            .zip(self.weights.chunks_exact(m))
        {
            let d: f64 = phi.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum();
            let kv = (g * d).exp();
            for (o, a) in out.iter_mut().zip(alpha) {
                *o += a * kv;
            }
            if let Some(j) = jac.as_deref_mut() {
                grad.fill(0.0);
                for t in 0..f {
                    grad[owner[t]] += 2.0 * g * (phi[t] - c[t]) * dphi[t] * kv;
                }
                for (o, a) in alpha.iter().enumerate() {
                    for (i, gi) in grad.iter().enumerate() {
                        j[o * k + i] += a * gi;
                    }
                }
            }
        }
        Ok(())
    }
}

impl ResidualModel for KernelRidgeModel {
    fn inputs(&self) -> usize {
        self.inputs.len()
    }

    fn outputs(&self) -> usize {
        self.outputs
    }

    fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.outputs];
        self.eval(x, &mut out, None)?;
        Ok(out)
    }

    fn jacobian(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.outputs];
        let mut jac = vec![0.0; self.outputs * self.inputs.len()];
        self.eval(x, &mut out, Some(&mut jac))?;
        Ok(jac)
    }
}

impl KernelRidgeModel {
    /// Features per centre (2 per angle, 1 per linear input).
    pub fn features(&self) -> usize {
        self.feature_count()
    }
}
