//! Gaussian mixture regression: conditioning a [`Gmm`] on any subset of its dimensions.

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::em::exp_or_zero;
use crate::linalg::{LN_2PI, check_finite, cholesky_lower};
use crate::{Gmm, GmmError};

/// The mixture conditioned on some of its dimensions (the *inputs* `x`), as a regressor for
/// the others (the *outputs* `y`).
///
/// For input `x` the conditional density is the mixture
/// `p(y | x) = Σₖ hₖ(x) N(y; mₖ(x), Cₖ)` with
/// `hₖ(x) ∝ πₖ N(x; µₖ,x, Σₖ,xx)`, `mₖ(x) = µₖ,y + Aₖ (x − µₖ,x)`,
/// `Aₖ = Σₖ,yx Σₖ,xx⁻¹` and `Cₖ = Σₖ,yy − Aₖ Σₖ,xy`. [`Conditional::predict`] is its mean
/// `ŷ(x) = Σₖ hₖ mₖ` (GMR).
///
/// Everything that does not depend on `x` — the factor of every `Σₖ,xx`, `Σₖ,xx⁻¹`, `Aₖ`, `Cₖ`
/// — is computed once by [`Gmm::condition`]; a prediction costs `O(K (dx² + dx·dy))`.
///
/// Input vectors list the values of the conditioning dimensions **in the order they were
/// given** to [`Gmm::condition`]; outputs are the remaining dimensions in increasing index
/// order; Jacobians are `dy × dx` row-major with columns in input order.
///
/// ```
/// use kinedec_gmm::{CovarianceType, Gmm};
/// // One 2-D Gaussian, unit variances, correlation 0.5: E[y | x] = 0.5 x, Var = 0.75.
/// let g = Gmm::from_parts(CovarianceType::Full, 2, vec![1.0], vec![0.0, 0.0], vec![1.0, 0.5, 0.5, 1.0])?;
/// let c = g.condition(&[0])?;
/// assert_eq!(c.outputs(), &[1]);
/// let (m, cov) = c.predict_with_cov(&[2.0])?;
/// assert!((m[0] - 1.0).abs() < 1e-12 && (cov[0] - 0.75).abs() < 1e-12);
/// assert!((c.jacobian(&[2.0])?[0] - 0.5).abs() < 1e-12);
/// # Ok::<(), kinedec_gmm::GmmError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Conditional {
    inputs: Vec<usize>,
    outputs: Vec<usize>,
    k: usize,
    log_weights: Vec<f64>,
    /// `K × dx`.
    mu_x: Vec<f64>,
    /// `K × dy`.
    mu_y: Vec<f64>,
    /// `K` row-major lower-triangular `Lₖ⁻¹` (`Σₖ,xx = Lₖ Lₖᵀ`), `dx × dx` each.
    l_inv: Vec<f64>,
    /// `−½ ln|Σₖ,xx| − ½ dx ln 2π` per component.
    log_norm: Vec<f64>,
    /// `K` row-major `Σₖ,xx⁻¹`, `dx × dx` each.
    prec_x: Vec<f64>,
    /// `K` row-major `Aₖ = Σₖ,yx Σₖ,xx⁻¹`, `dy × dx` each.
    regression: Vec<f64>,
    /// `K` row-major `Cₖ`, `dy × dy` each.
    cond_cov: Vec<f64>,
}

/// The conditional mixture `p(y | x)` at one input: weights `hₖ(x)`, means `mₖ(x)` (`K × dy`
/// row-major) and covariances `Cₖ` (`K` row-major `dy × dy`).
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionalMixture {
    /// `hₖ(x)`, summing to 1.
    pub weights: Vec<f64>,
    /// `mₖ(x)`, `K × dy` row-major.
    pub means: Vec<f64>,
    /// `Cₖ`, `K` row-major `dy × dy` matrices.
    pub covariances: Vec<f64>,
}

/// Caller-owned scratch for GMR queries ([`Conditional::predict_into`],
/// [`Conditional::predict_with_jacobian_into`]): the per-component responsibilities,
/// differences and means of one query. It grows to the largest mixture it has served and is
/// then reused, so a query loop allocates nothing; not shared between threads.
///
/// ```
/// use kinedec_gmm::{CovarianceType, Gmm, GmrWorkspace};
/// let g = Gmm::from_parts(CovarianceType::Full, 2, vec![1.0], vec![0.0, 0.0], vec![1.0, 0.5, 0.5, 1.0])?;
/// let c = g.condition(&[0])?;
/// let mut ws = GmrWorkspace::new();
/// let mut y = [0.0];
/// for x in [0.0, 1.0, 2.0] {
///     c.predict_into(&mut ws, &[x], &mut y)?;
///     assert!((y[0] - 0.5 * x).abs() < 1e-12);
/// }
/// # Ok::<(), kinedec_gmm::GmmError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct GmrWorkspace {
    /// Responsibilities `hₖ(x)` (log-probabilities before normalisation).
    h: Vec<f64>,
    /// `K × dx` differences `x − µₖ,x`.
    diff: Vec<f64>,
    /// `K × dy` component means `mₖ(x)`.
    m: Vec<f64>,
    /// `dy` mixture mean.
    mean: Vec<f64>,
    /// `K × dx` gradients `gₖ` of the log-responsibilities (Jacobian only).
    g: Vec<f64>,
    /// `dx` mean gradient `ḡ` (Jacobian only).
    gbar: Vec<f64>,
}

impl GmrWorkspace {
    /// An empty workspace; it grows on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sizes the buffers for `k` components, `dx` inputs and `dy` outputs (growing only) and
    /// zeroes what the evaluation accumulates into.
    fn prepare(&mut self, k: usize, dx: usize, dy: usize) {
        zeroed(&mut self.h, k);
        zeroed(&mut self.diff, k * dx);
        zeroed(&mut self.m, k * dy);
        zeroed(&mut self.mean, dy);
    }
}

/// `v` as `len` zeros (reusing its capacity).
fn zeroed(v: &mut Vec<f64>, len: usize) {
    v.clear();
    v.resize(len, 0.0);
}

impl Gmm {
    /// Conditions the mixture on the dimensions `given` (any non-empty proper subset, any
    /// order, no repeats); the other dimensions become the outputs in increasing order.
    ///
    /// Errors: an index out of range or repeated, `given` empty or covering every dimension,
    /// or a marginal covariance that is numerically singular.
    pub fn condition(&self, given: &[usize]) -> Result<Conditional, GmmError> {
        let d = self.dim();
        let bad = |reason| GmmError::InvalidConditioning {
            given: given.to_vec(),
            dim: d,
            reason,
        };
        if given.is_empty() {
            return Err(bad("no conditioning dimensions given"));
        }
        let mut seen = vec![false; d];
        for &g in given {
            if g >= d {
                return Err(bad("index out of range"));
            }
            if seen[g] {
                return Err(bad("repeated index"));
            }
            seen[g] = true;
        }
        let outputs: Vec<usize> = (0..d).filter(|&j| !seen[j]).collect();
        if outputs.is_empty() {
            return Err(bad("every dimension is an input: nothing left to predict"));
        }
        let inputs = given.to_vec();
        let (dx, dy, k) = (inputs.len(), outputs.len(), self.n_components());
        let mut c = Conditional {
            inputs,
            outputs,
            k,
            log_weights: self.weights().iter().map(|w| w.ln()).collect(),
            mu_x: Vec::with_capacity(k * dx),
            mu_y: Vec::with_capacity(k * dy),
            l_inv: Vec::with_capacity(k * dx * dx),
            log_norm: Vec::with_capacity(k),
            prec_x: Vec::with_capacity(k * dx * dx),
            regression: Vec::with_capacity(k * dy * dx),
            cond_cov: Vec::with_capacity(k * dy * dy),
        };
        for comp in 0..k {
            let mean = self.mean_unchecked(comp);
            let cov = &self.covariances()[comp * d * d..(comp + 1) * d * d];
            let at = |a: usize, b: usize| cov[a * d + b];
            c.mu_x.extend(c.inputs.iter().map(|&i| mean[i]));
            c.mu_y.extend(c.outputs.iter().map(|&i| mean[i]));
            let sxx: Vec<f64> = c
                .inputs
                .iter()
                .flat_map(|&a| c.inputs.iter().map(move |&b| at(a, b)))
                .collect();
            let singular = GmmError::SingularCovariance {
                component: comp,
                reg_covar: 0.0,
            };
            let l = cholesky_lower(&sxx, dx).ok_or_else(|| singular.clone())?;
            let l_inv = l
                .solve_lower_triangular(&DMatrix::identity(dx, dx))
                .ok_or_else(|| singular.clone())?;
            let prec = l_inv.transpose() * &l_inv;
            let syx = DMatrix::from_fn(dy, dx, |r, s| at(c.outputs[r], c.inputs[s]));
            let syy = DMatrix::from_fn(dy, dy, |r, s| at(c.outputs[r], c.outputs[s]));
            let a = &syx * &prec;
            let cc = &syy - &a * syx.transpose();
            for r in 0..dx {
                for s in 0..dx {
                    c.l_inv.push(l_inv[(r, s)]);
                    c.prec_x.push(prec[(r, s)]);
                }
            }
            for r in 0..dy {
                for s in 0..dx {
                    c.regression.push(a[(r, s)]);
                }
            }
            for r in 0..dy {
                for s in 0..dy {
                    c.cond_cov.push(0.5 * (cc[(r, s)] + cc[(s, r)]));
                }
            }
            let log_det_l: f64 = (0..dx).map(|i| l[(i, i)].ln()).sum();
            c.log_norm.push(-log_det_l - 0.5 * dx as f64 * LN_2PI);
        }
        Ok(c)
    }
}

impl Conditional {
    /// The conditioning dimensions, in input order.
    pub fn inputs(&self) -> &[usize] {
        &self.inputs
    }
    /// The predicted dimensions, increasing.
    pub fn outputs(&self) -> &[usize] {
        &self.outputs
    }
    /// `dx`.
    pub fn input_dim(&self) -> usize {
        self.inputs.len()
    }
    /// `dy`.
    pub fn output_dim(&self) -> usize {
        self.outputs.len()
    }

    fn check(&self, x: &[f64]) -> Result<(), GmmError> {
        if x.len() != self.input_dim() {
            return Err(GmmError::SizeMismatch {
                what: "conditioning input x",
                got: x.len(),
                expected: self.input_dim(),
            });
        }
        check_finite(x, x.len(), "x")
    }

    /// Core evaluation into `ws`; `x` already checked. With `all_means = false` the component
    /// means `mₖ` of components whose weight underflowed to exactly 0 (relative weight below
    /// `e⁻⁵⁰⁰`) are left at 0: they contribute nothing to any sum.
    fn eval(&self, ws: &mut GmrWorkspace, x: &[f64], all_means: bool) {
        let (dx, dy, k) = (self.input_dim(), self.output_dim(), self.k);
        ws.prepare(k, dx, dy);
        // Slices, not the vectors: the loops below then index plain memory of known length.
        let (logp, diff, m, mean) = (
            &mut ws.h[..],
            &mut ws.diff[..],
            &mut ws.m[..],
            &mut ws.mean[..],
        );
        for c in 0..k {
            let dc = &mut diff[c * dx..(c + 1) * dx];
            for ((o, &xv), &mu) in dc.iter_mut().zip(x).zip(&self.mu_x[c * dx..(c + 1) * dx]) {
                *o = xv - mu;
            }
            let li = &self.l_inv[c * dx * dx..(c + 1) * dx * dx];
            let mut maha = 0.0;
            for a in 0..dx {
                let v: f64 = (0..=a).map(|b| li[a * dx + b] * dc[b]).sum();
                maha += v * v;
            }
            logp[c] = self.log_weights[c] + self.log_norm[c] - 0.5 * maha;
        }
        let max = logp.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // From here on `logp` holds the responsibilities.
        let h = logp;
        if max == f64::NEG_INFINITY {
            // Astronomically far from every component: no preference.
            h.fill(1.0 / k as f64);
        } else {
            h.iter_mut().for_each(|l| *l = exp_or_zero(*l - max));
        }
        let s: f64 = h.iter().sum();
        h.iter_mut().for_each(|v| *v /= s);
        for c in 0..k {
            if !all_means && h[c] == 0.0 {
                continue;
            }
            let a = &self.regression[c * dy * dx..(c + 1) * dy * dx];
            let dc = &diff[c * dx..(c + 1) * dx];
            for r in 0..dy {
                let v = self.mu_y[c * dy + r]
                    + a[r * dx..(r + 1) * dx]
                        .iter()
                        .zip(dc)
                        .map(|(p, q)| p * q)
                        .sum::<f64>();
                m[c * dy + r] = v;
                mean[r] += h[c] * v;
            }
        }
    }

    fn check_out(what: &'static str, out: &[f64], expected: usize) -> Result<(), GmmError> {
        if out.len() != expected {
            return Err(GmmError::SizeMismatch {
                what,
                got: out.len(),
                expected,
            });
        }
        Ok(())
    }

    /// The GMR prediction `ŷ(x)` (length `dy`).
    pub fn predict(&self, x: &[f64]) -> Result<Vec<f64>, GmmError> {
        let mut out = vec![0.0; self.output_dim()];
        self.predict_into(&mut GmrWorkspace::new(), x, &mut out)?;
        Ok(out)
    }

    /// [`Conditional::predict`] into `out` (length `dy`) with scratch from `ws`: once `ws` has
    /// grown, nothing is allocated. The same bits as [`Conditional::predict`].
    pub fn predict_into(
        &self,
        ws: &mut GmrWorkspace,
        x: &[f64],
        out: &mut [f64],
    ) -> Result<(), GmmError> {
        self.check(x)?;
        Self::check_out("prediction output", out, self.output_dim())?;
        self.eval(ws, x, false);
        out.copy_from_slice(&ws.mean);
        Ok(())
    }

    /// Predictions for many inputs (`n × dx` row-major in, `n × dy` row-major out), in
    /// parallel; results do not depend on the number of threads.
    pub fn predict_batch(&self, xs: &[f64]) -> Result<Vec<f64>, GmmError> {
        let (dx, dy) = (self.input_dim(), self.output_dim());
        if !xs.len().is_multiple_of(dx) {
            return Err(GmmError::RaggedData {
                len: xs.len(),
                dim: dx,
            });
        }
        check_finite(xs, dx, "x")?;
        let mut out = vec![0.0; xs.len() / dx * dy];
        out.par_chunks_mut(dy).zip(xs.par_chunks(dx)).for_each_init(
            GmrWorkspace::new,
            |ws, (o, x)| {
                self.eval(ws, x, false);
                o.copy_from_slice(&ws.mean);
            },
        );
        Ok(out)
    }

    /// The mean and covariance (row-major `dy × dy`) of the conditional mixture:
    /// `Cov = Σₖ hₖ (Cₖ + (mₖ − ŷ)(mₖ − ŷ)ᵀ)`.
    pub fn predict_with_cov(&self, x: &[f64]) -> Result<(Vec<f64>, Vec<f64>), GmmError> {
        self.check(x)?;
        let dy = self.output_dim();
        let mut e = GmrWorkspace::new();
        self.eval(&mut e, x, false);
        let mut cov = vec![0.0; dy * dy];
        for c in 0..self.k {
            let h = e.h[c];
            if h == 0.0 {
                continue;
            }
            let cc = &self.cond_cov[c * dy * dy..(c + 1) * dy * dy];
            let mc = &e.m[c * dy..(c + 1) * dy];
            for r in 0..dy {
                let dr = mc[r] - e.mean[r];
                for s in 0..dy {
                    cov[r * dy + s] += h * (cc[r * dy + s] + dr * (mc[s] - e.mean[s]));
                }
            }
        }
        Ok((e.mean, cov))
    }

    /// The exact Jacobian `∂ŷ/∂x` (`dy × dx` row-major), responsibility terms included:
    /// `Σₖ hₖ (Aₖ + (mₖ − ŷ)(gₖ − ḡ)ᵀ)` with `gₖ = −Σₖ,xx⁻¹ (x − µₖ,x)`, `ḡ = Σₖ hₖ gₖ`.
    pub fn jacobian(&self, x: &[f64]) -> Result<Vec<f64>, GmmError> {
        Ok(self.predict_with_jacobian(x)?.1)
    }

    /// Prediction and Jacobian together (what a Jacobian IK step needs), sharing the work.
    pub fn predict_with_jacobian(&self, x: &[f64]) -> Result<(Vec<f64>, Vec<f64>), GmmError> {
        let (dx, dy) = (self.input_dim(), self.output_dim());
        let (mut mean, mut jac) = (vec![0.0; dy], vec![0.0; dy * dx]);
        self.predict_with_jacobian_into(&mut GmrWorkspace::new(), x, &mut mean, &mut jac)?;
        Ok((mean, jac))
    }

    /// [`Conditional::predict_with_jacobian`] into `mean` (length `dy`) and `jac` (`dy × dx`
    /// row-major) with scratch from `ws`: once `ws` has grown, nothing is allocated. The same
    /// bits as [`Conditional::predict_with_jacobian`].
    pub fn predict_with_jacobian_into(
        &self,
        ws: &mut GmrWorkspace,
        x: &[f64],
        mean: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), GmmError> {
        self.check(x)?;
        let (dx, dy, k) = (self.input_dim(), self.output_dim(), self.k);
        Self::check_out("prediction output", mean, dy)?;
        Self::check_out("Jacobian output", jac, dy * dx)?;
        self.eval(ws, x, false);
        let e = &mut *ws;
        zeroed(&mut e.g, k * dx);
        zeroed(&mut e.gbar, dx);
        for c in 0..k {
            if e.h[c] == 0.0 {
                continue;
            }
            let p = &self.prec_x[c * dx * dx..(c + 1) * dx * dx];
            let dc = &e.diff[c * dx..(c + 1) * dx];
            for a in 0..dx {
                let v = -p[a * dx..(a + 1) * dx]
                    .iter()
                    .zip(dc)
                    .map(|(p, q)| p * q)
                    .sum::<f64>();
                e.g[c * dx + a] = v;
                e.gbar[a] += e.h[c] * v;
            }
        }
        jac.fill(0.0);
        for c in 0..k {
            let h = e.h[c];
            if h == 0.0 {
                continue;
            }
            let a = &self.regression[c * dy * dx..(c + 1) * dy * dx];
            for r in 0..dy {
                let dm = e.m[c * dy + r] - e.mean[r];
                for s in 0..dx {
                    jac[r * dx + s] += h * (a[r * dx + s] + dm * (e.g[c * dx + s] - e.gbar[s]));
                }
            }
        }
        mean.copy_from_slice(&e.mean);
        Ok(())
    }

    /// The conditional mixture at `x`.
    pub fn mixture_at(&self, x: &[f64]) -> Result<ConditionalMixture, GmmError> {
        self.check(x)?;
        let mut e = GmrWorkspace::new();
        self.eval(&mut e, x, true);
        Ok(ConditionalMixture {
            weights: e.h,
            means: e.m,
            covariances: self.cond_cov.clone(),
        })
    }
}
