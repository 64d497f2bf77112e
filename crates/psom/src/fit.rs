//! Least-squares fitting of the node weights from scattered samples (docs/THEORY.md §8: noisy
//! observations, more samples than nodes): [`Psom::fit_least_squares`].
//!
//! The map is linear in its weights, `w(s) = Σₐ Hₐ(s)·wₐ`, so with `n` samples `(sᵢ, xᵢ)` the
//! weights minimising `Σᵢ ‖w(sᵢ) − xᵢ‖² + λ‖W‖²` solve the normal equations
//! `(HᵀH + λI)·W = HᵀX`, where row `i` of the design matrix `H` is the basis row `H(sᵢ)`
//! ([`Grid::basis_row`]). All outputs share `H`, so one factorisation serves all of them.
//!
//! **Why Cholesky of the normal equations, not QR.** `HᵀH` is only `N × N` (`N` nodes) however
//! many samples there are, and it is accumulated chunk by chunk with faer GEMMs, so memory is
//! `N²` rather than the `n·N` a QR of `H` needs (`n` is typically 4–16 × `N`). Squaring the
//! condition number is the usual objection; here it is mild — the rows are bounded cardinal
//! basis values, so with samples spread over the grid `κ(H)` stays moderate — and one step of
//! iterative refinement on the *semi-normal* equations
//! (`δ = (HᵀH + λI)⁻¹·(Hᵀ(X − HW) − λW)`, the residual formed from `H` itself) removes most of
//! the rounding the squaring adds (the tests recover functions in the span to 1e-9 from
//! scattered samples). [`FitSummary::condition_estimate`] reports the
//! conditioning so a caller can see when to add a ridge or samples.
//!
//! The ridge is **relative**: `λ = ridge · mean(diag(HᵀH))`, so the same value means the same
//! thing for any sample count (the diagonal grows like `n`).

use faer::linalg::matmul::matmul;
use faer::linalg::solvers::Solve;
use faer::{Accum, Mat, MatRef, Par, Side};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::grid::{check_finite, check_len};
use crate::{Grid, Psom, PsomError};

/// Largest grid (node count) [`Psom::fit_least_squares`] accepts: the dense normal matrix is
/// `N² · 8` bytes (800 MB at this limit) and its factorisation `N³/3` flops.
pub const MAX_LEAST_SQUARES_NODES: usize = 10_000;

/// Options of [`Psom::fit_least_squares`].
///
/// ```
/// use kinedec_psom::LeastSquaresOptions;
/// let o = LeastSquaresOptions::with_ridge(1e-9);
/// assert!(o.refine);
/// assert!(!LeastSquaresOptions::default().with_refine(false).refine);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct LeastSquaresOptions {
    /// Relative ridge (Tikhonov) `≥ 0`: `λ = ridge · mean(diag(HᵀH))` is added to the diagonal.
    /// `0` (the default) is plain least squares and needs at least as many samples as nodes;
    /// a small value such as `1e-9` guards against samples that miss part of the grid.
    pub ridge: f64,
    /// One step of iterative refinement on the semi-normal equations (default `true`; costs one
    /// more pass over the samples, no new factorisation).
    pub refine: bool,
}

impl Default for LeastSquaresOptions {
    fn default() -> Self {
        Self {
            ridge: 0.0,
            refine: true,
        }
    }
}

impl LeastSquaresOptions {
    /// Plain least squares with relative ridge `ridge` (refinement on).
    pub fn with_ridge(ridge: f64) -> Self {
        Self {
            ridge,
            ..Self::default()
        }
    }

    /// The same options with iterative refinement on or off.
    pub fn with_refine(mut self, refine: bool) -> Self {
        self.refine = refine;
        self
    }
}

/// What a least-squares fit did, returned by [`Psom::fit_least_squares`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitSummary {
    /// Number of samples `n`.
    pub samples: usize,
    /// Number of nodes `N` (unknowns per output).
    pub nodes: usize,
    /// Root mean square of the residuals `w(sᵢ) − xᵢ` over all samples and outputs.
    pub rms_residual: f64,
    /// Largest absolute residual.
    pub max_residual: f64,
    /// The absolute ridge `λ` that was added to the diagonal.
    pub ridge_absolute: f64,
    /// `mean(diag(HᵀH))`, the scale the relative ridge multiplies.
    pub diagonal_scale: f64,
    /// `(max Lᵢᵢ / min Lᵢᵢ)²` of the Cholesky factor `L` of `HᵀH + λI`: a cheap *lower bound*
    /// on its condition number (`κ(H)` is about its square root). Above ~1e12, add samples
    /// where the grid is poorly covered or a ridge.
    pub condition_estimate: f64,
}

/// Sample rows per chunk of the design matrix: about 8 MB of basis rows, at least 64.
fn chunk_rows(nodes: usize) -> usize {
    ((1usize << 20) / nodes.max(1)).clamp(64, 4096)
}

/// Calls `f(ht, first)` for consecutive chunks of samples, `ht` being the `N × c` transpose of
/// the design-matrix chunk (column `i` = basis row of sample `first + i`).
fn for_each_chunk(grid: &Grid, inputs: &[f64], mut f: impl FnMut(MatRef<'_, f64>, usize)) {
    let dims = grid.dims();
    let nodes = grid.len();
    let n = inputs.len() / dims;
    let c = chunk_rows(nodes).min(n.max(1));
    let qmax = grid.shape().into_iter().max().unwrap_or(1);
    let mut buf = vec![0.0; c * nodes];
    let mut first = 0;
    while first < n {
        let rows = c.min(n - first);
        let pts = &inputs[first * dims..(first + rows) * dims];
        buf[..rows * nodes]
            .par_chunks_mut(nodes)
            .zip(pts.par_chunks(dims))
            .with_min_len(16)
            .for_each_init(
                || vec![0.0; qmax],
                |l, (row, p)| grid.basis_row_unchecked(p, row, l),
            );
        let ht = MatRef::from_column_major_slice(&buf[..rows * nodes], nodes, rows);
        f(ht, first);
        first += rows;
    }
}

/// Residuals `X − H·W` of one chunk (`c × m`), written into `res`.
fn chunk_residual(
    ht: MatRef<'_, f64>,
    targets: &[f64],
    first: usize,
    outputs: usize,
    w: &Mat<f64>,
    res: &mut Mat<f64>,
    par: Par,
) {
    let rows = ht.ncols();
    let y = MatRef::from_row_major_slice(
        &targets[first * outputs..(first + rows) * outputs],
        rows,
        outputs,
    );
    res.resize_with(rows, outputs, |_, _| 0.0);
    res.as_mut().copy_from(y);
    matmul(
        res.as_mut(),
        Accum::Add,
        ht.transpose(),
        w.as_ref(),
        -1.0,
        par,
    );
}

impl Psom {
    /// Fit the weights of a map on `grid` to scattered samples by (ridge-regularised) least
    /// squares: `inputs` is `n × dims` row-major, `targets` is `n × outputs` row-major. With
    /// exactly one sample per node (in any order) and no ridge this is interpolation, i.e.
    /// [`Psom::from_values`]; with more samples the fit averages noise out (the error of the
    /// fitted map falls roughly like `σ·√(N/n)`). See the module notes on the method (Cholesky of
    /// the normal equations with one refinement step; the ridge is relative to the diagonal).
    ///
    /// Errors: `outputs == 0`; lengths that do not match; non-finite values; a bad ridge;
    /// `n < N` without a ridge ([`PsomError::Underdetermined`]); more than
    /// [`MAX_LEAST_SQUARES_NODES`] nodes; singular normal equations ([`PsomError::SingularFit`]:
    /// the samples leave some node undetermined).
    ///
    /// ```
    /// use kinedec_psom::{Axis, Grid, LeastSquaresOptions, Psom};
    /// let grid = Grid::new(vec![Axis::equidistant(-1.0, 1.0, 3); 2])?;
    /// let f = |s: &[f64]| 1.0 + s[0] * s[1] - 0.5 * s[1] * s[1]; // degree 2 per axis: in the span
    /// let inputs: Vec<f64> = (0..40).flat_map(|i| {
    ///     let t = i as f64 * 0.37;
    ///     [t.sin(), (1.3 * t).cos()]
    /// }).collect();
    /// let targets: Vec<f64> = inputs.chunks(2).map(f).collect();
    /// let (psom, fit) = Psom::fit_least_squares(
    ///     grid, 1, &inputs, &targets, &LeastSquaresOptions::default())?;
    /// assert_eq!((fit.samples, fit.nodes), (40, 9));
    /// assert!(fit.rms_residual < 1e-12);
    /// let mut out = [0.0];
    /// psom.eval(&[0.2, -0.9], &mut out)?;
    /// assert!((out[0] - f(&[0.2, -0.9])).abs() < 1e-12);
    /// # Ok::<(), kinedec_psom::PsomError>(())
    /// ```
    pub fn fit_least_squares(
        grid: Grid,
        outputs: usize,
        inputs: &[f64],
        targets: &[f64],
        options: &LeastSquaresOptions,
    ) -> Result<(Psom, FitSummary), PsomError> {
        if outputs == 0 {
            return Err(PsomError::ZeroOutputs);
        }
        let dims = grid.dims();
        if !inputs.len().is_multiple_of(dims) {
            return Err(PsomError::LengthMismatch {
                what: "inputs (must be a multiple of dims)",
                expected: (inputs.len() / dims + 1) * dims,
                got: inputs.len(),
            });
        }
        let n = inputs.len() / dims;
        let expected = n.checked_mul(outputs).ok_or(PsomError::GridTooLarge {
            what: "target count",
        })?;
        check_len("targets", targets, expected)?;
        check_finite("inputs", inputs)?;
        check_finite("targets", targets)?;
        let ridge = options.ridge;
        if !(ridge.is_finite() && ridge >= 0.0) {
            return Err(PsomError::BadRidge { ridge });
        }
        let nodes = grid.len();
        if nodes > MAX_LEAST_SQUARES_NODES {
            return Err(PsomError::LeastSquaresTooLarge {
                nodes,
                max: MAX_LEAST_SQUARES_NODES,
            });
        }
        if n == 0 || (n < nodes && ridge == 0.0) {
            return Err(PsomError::Underdetermined { samples: n, nodes });
        }
        let par = Par::rayon(0);
        // Normal equations, accumulated chunk by chunk.
        let mut g = Mat::<f64>::zeros(nodes, nodes);
        let mut b = Mat::<f64>::zeros(nodes, outputs);
        for_each_chunk(&grid, inputs, |ht, first| {
            let rows = ht.ncols();
            let y = MatRef::from_row_major_slice(
                &targets[first * outputs..(first + rows) * outputs],
                rows,
                outputs,
            );
            matmul(g.as_mut(), Accum::Add, ht, ht.transpose(), 1.0, par);
            matmul(b.as_mut(), Accum::Add, ht, y, 1.0, par);
        });
        let diagonal_scale = (0..nodes).map(|i| g[(i, i)]).sum::<f64>() / nodes as f64;
        let lambda = ridge * diagonal_scale;
        for i in 0..nodes {
            g[(i, i)] += lambda;
        }
        let llt = g.as_ref().llt(Side::Lower).map_err(|e| {
            let pivot = match e {
                faer::linalg::solvers::LltError::NonPositivePivot { index } => index,
            };
            PsomError::SingularFit {
                samples: n,
                nodes,
                ridge,
                pivot,
            }
        })?;
        drop(g);
        let mut w = b;
        llt.solve_in_place(w.as_mut());
        let mut res = Mat::<f64>::zeros(0, outputs);
        if options.refine {
            // δ = (HᵀH + λI)⁻¹ (Hᵀ(X − HW) − λW)
            let mut corr = Mat::<f64>::zeros(nodes, outputs);
            for_each_chunk(&grid, inputs, |ht, first| {
                chunk_residual(ht, targets, first, outputs, &w, &mut res, par);
                matmul(corr.as_mut(), Accum::Add, ht, res.as_ref(), 1.0, par);
            });
            if lambda > 0.0 {
                corr -= &w * faer::Scale(lambda);
            }
            llt.solve_in_place(corr.as_mut());
            w += &corr;
        }
        let (mut sum_sq, mut max_abs) = (0.0f64, 0.0f64);
        for_each_chunk(&grid, inputs, |ht, first| {
            chunk_residual(ht, targets, first, outputs, &w, &mut res, par);
            for j in 0..outputs {
                for i in 0..res.nrows() {
                    let r = res[(i, j)];
                    sum_sq += r * r;
                    max_abs = max_abs.max(r.abs());
                }
            }
        });
        let l = llt.L();
        let (mut dmin, mut dmax) = (f64::INFINITY, 0.0f64);
        for i in 0..nodes {
            let d = l[(i, i)].abs();
            dmin = dmin.min(d);
            dmax = dmax.max(d);
        }
        let mut weights = vec![0.0; nodes * outputs];
        for (a, row) in weights.chunks_exact_mut(outputs).enumerate() {
            for (o, v) in row.iter_mut().enumerate() {
                *v = w[(a, o)];
            }
        }
        let psom = Psom::from_values(grid, outputs, weights)?;
        Ok((
            psom,
            FitSummary {
                samples: n,
                nodes,
                rms_residual: (sum_sq / expected as f64).sqrt(),
                max_residual: max_abs,
                ridge_absolute: lambda,
                diagonal_scale,
                condition_estimate: (dmax / dmin).powi(2),
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Axis;
    use rand::{RngExt, SeedableRng};
    use rand_distr::{Distribution, Normal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn uniform(grid: &Grid, n: usize, rng: &mut Xoshiro256PlusPlus) -> Vec<f64> {
        (0..n)
            .flat_map(|_| {
                grid.axes()
                    .iter()
                    .map(|a| rng.random_range(a.lo..a.hi))
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// A polynomial of degree 3 in each of 3 variables, 2 outputs: in the span of 4 nodes/axis.
    fn poly(s: &[f64], out: &mut [f64]) {
        let (x, y, z) = (s[0], s[1], s[2]);
        out[0] = 0.3 + x * x * x * y - 2.0 * y * y * z * z * z + x * y * z;
        out[1] = (x - 0.2) * (y + 0.4) * (z - 0.1) * x * y * z - z * z;
    }

    #[test]
    fn recovers_a_function_in_the_span_from_scattered_samples() {
        let grid = Grid::new(vec![
            Axis::equidistant(-1.0, 1.0, 4),
            Axis::chebyshev(0.0, 2.0, 4),
            Axis::equidistant(-0.5, 1.5, 4),
        ])
        .unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let inputs = uniform(&grid, 300, &mut rng);
        let mut targets = vec![0.0; 600];
        for (p, t) in inputs.chunks(3).zip(targets.chunks_mut(2)) {
            poly(p, t);
        }
        let (psom, fit) =
            Psom::fit_least_squares(grid.clone(), 2, &inputs, &targets, &Default::default())
                .unwrap();
        assert!(fit.rms_residual < 1e-12, "{fit:?}");
        assert!(fit.condition_estimate.is_finite() && fit.condition_estimate >= 1.0);
        let exact = Psom::from_fn(grid.clone(), 2, poly).unwrap();
        let worst = psom
            .weights()
            .iter()
            .zip(exact.weights())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "weights differ by {worst}");
        for p in uniform(&grid, 50, &mut rng).chunks(3) {
            let (mut got, mut want) = ([0.0; 2], [0.0; 2]);
            psom.eval(p, &mut got).unwrap();
            poly(p, &mut want);
            assert!((got[0] - want[0]).abs() < 1e-9 && (got[1] - want[1]).abs() < 1e-9);
        }
    }

    #[test]
    fn trigonometric_basis_is_recovered_too() {
        let grid = Grid::uniform(2, Axis::trigonometric(-0.8, 0.8, 3)).unwrap();
        let f = |s: &[f64]| s[0].cos() * s[1].sin() + 0.5 * (s[0] - s[1]).cos();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let inputs = uniform(&grid, 40, &mut rng);
        let targets: Vec<f64> = inputs.chunks(2).map(f).collect();
        let (psom, _) =
            Psom::fit_least_squares(grid, 1, &inputs, &targets, &Default::default()).unwrap();
        let mut out = [0.0];
        psom.eval(&[0.3, -0.6], &mut out).unwrap();
        assert!((out[0] - f(&[0.3, -0.6])).abs() < 1e-10);
    }

    #[test]
    fn samples_on_the_nodes_equal_interpolation() {
        let grid = Grid::new(vec![
            Axis::equidistant(-1.0, 1.0, 3),
            Axis::equidistant(0.0, 1.0, 5),
        ])
        .unwrap();
        let f = |s: &[f64], o: &mut [f64]| {
            o[0] = (3.0 * s[0]).sin() + s[1].exp();
            o[1] = 1.0 / (1.0 + s[0] * s[0] + s[1]);
        };
        let exact = Psom::from_fn(grid.clone(), 2, f).unwrap();
        // Nodes in reverse order: the fit must not depend on the sample order.
        let mut inputs = Vec::new();
        let mut targets = Vec::new();
        for i in (0..grid.len()).rev() {
            let node = grid.node(i).unwrap();
            let mut t = [0.0; 2];
            f(&node, &mut t);
            inputs.extend_from_slice(&node);
            targets.extend_from_slice(&t);
        }
        let (psom, fit) =
            Psom::fit_least_squares(grid, 2, &inputs, &targets, &Default::default()).unwrap();
        assert!(fit.rms_residual < 1e-14 && (fit.condition_estimate - 1.0).abs() < 1e-12);
        for (a, b) in psom.weights().iter().zip(exact.weights()) {
            assert!((a - b).abs() < 1e-14);
        }
    }

    /// RMS model error (against the noise-free truth, over uniform test points) of a fit from
    /// `k` noisy samples per node on average.
    fn noisy_fit_error(k: usize, sigma: f64, seed: u64) -> f64 {
        let grid = Grid::uniform(2, Axis::equidistant(-1.0, 1.0, 5)).unwrap();
        let m = 12;
        // 12 outputs, each a polynomial of degree ≤ 4 per axis (in the span).
        let truth = |s: &[f64], o: &mut [f64]| {
            for (c, v) in o.iter_mut().enumerate() {
                let c = c as f64;
                *v = (0.1 * c - 0.5) * s[0].powi(4) + s[0] * s[1] * (c * 0.3).sin() - s[1].powi(3)
                    + c;
            }
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let noise = Normal::new(0.0, sigma).unwrap();
        let n = k * grid.len();
        let inputs = uniform(&grid, n, &mut rng);
        let mut targets = vec![0.0; n * m];
        for (p, t) in inputs.chunks(2).zip(targets.chunks_mut(m)) {
            truth(p, t);
            for v in t.iter_mut() {
                *v += noise.sample(&mut rng);
            }
        }
        let (psom, _) =
            Psom::fit_least_squares(grid.clone(), m, &inputs, &targets, &Default::default())
                .unwrap();
        let test = uniform(&grid, 2000, &mut rng);
        let mut got = vec![0.0; 2000 * m];
        psom.eval_batch(&test, &mut got).unwrap();
        let mut sum = 0.0;
        let mut want = vec![0.0; m];
        for (p, g) in test.chunks(2).zip(got.chunks(m)) {
            truth(p, &mut want);
            sum += g
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>();
        }
        (sum / (2000 * m) as f64).sqrt()
    }

    #[test]
    fn noise_averages_out_like_sigma_over_sqrt_k() {
        // Theory: E‖error‖² at a uniform point ≈ σ²·tr((HᵀH)⁻¹·E[hhᵀ]) ≈ σ²·N/n = σ²/k for large
        // k; random designs inflate it at small k (measured on this 5×5 grid, mean of 3 seeds:
        // 1.73·σ/√k at k = 4, 1.06 at k = 16, 1.02 at k = 64). Tolerances: within
        // [0.85, 1.3]·σ/√k for k = 16 and 64, below 2.2·σ/√k at k = 4, and quadrupling k from
        // 16 to 64 halves the error (ratio in [1.7, 2.4]).
        let sigma = 0.01;
        let mean = |k| {
            (0..3)
                .map(|s| noisy_fit_error(k, sigma, 100 + s))
                .sum::<f64>()
                / 3.0
        };
        let (e4, e16, e64) = (mean(4), mean(16), mean(64));
        assert!(e4 < 2.2 * sigma / 2.0, "k = 4: error {e4}");
        for (k, e) in [(16.0f64, e16), (64.0, e64)] {
            let rel = e / (sigma / k.sqrt());
            assert!(
                (0.85..1.3).contains(&rel),
                "k = {k}: error {e} = {rel}·σ/√k"
            );
        }
        let ratio = e16 / e64;
        assert!((1.7..2.4).contains(&ratio), "e16/e64 = {ratio}");
    }

    #[test]
    fn rejects_bad_problems() {
        let grid = Grid::uniform(2, Axis::equidistant(0.0, 1.0, 3)).unwrap();
        let pts = vec![0.5; 8 * 2];
        let t = vec![1.0; 8];
        let o = LeastSquaresOptions::default();
        let e = Psom::fit_least_squares(grid.clone(), 1, &pts, &t, &o).unwrap_err();
        assert!(
            matches!(
                e,
                PsomError::Underdetermined {
                    samples: 8,
                    nodes: 9
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("8 samples for 9 nodes"));
        // Enough samples but all at one point: singular.
        let pts = vec![0.5; 20 * 2];
        let t = vec![1.0; 20];
        let e = Psom::fit_least_squares(grid.clone(), 1, &pts, &t, &o).unwrap_err();
        assert!(matches!(e, PsomError::SingularFit { .. }), "{e}");
        // ... which a ridge makes solvable (the minimum-norm-like solution fits the data).
        let (_, fit) = Psom::fit_least_squares(
            grid.clone(),
            1,
            &pts,
            &t,
            &LeastSquaresOptions::with_ridge(1e-9),
        )
        .unwrap();
        assert!(fit.rms_residual < 1e-6 && fit.ridge_absolute > 0.0);
        let bad = LeastSquaresOptions::with_ridge(-1.0);
        assert!(matches!(
            Psom::fit_least_squares(grid.clone(), 1, &pts, &t, &bad),
            Err(PsomError::BadRidge { .. })
        ));
        let mut nan = pts.clone();
        nan[3] = f64::NAN;
        assert!(matches!(
            Psom::fit_least_squares(grid.clone(), 1, &nan, &t, &o),
            Err(PsomError::NonFinite {
                what: "inputs",
                index: 3,
                ..
            })
        ));
        assert!(matches!(
            Psom::fit_least_squares(grid.clone(), 1, &pts[1..], &t, &o),
            Err(PsomError::LengthMismatch { .. })
        ));
        assert!(matches!(
            Psom::fit_least_squares(grid.clone(), 1, &pts, &t[1..], &o),
            Err(PsomError::LengthMismatch {
                what: "targets",
                ..
            })
        ));
        let big = Grid::uniform(2, Axis::equidistant(0.0, 1.0, 101)).unwrap();
        let e = Psom::fit_least_squares(big, 1, &pts, &t, &o).unwrap_err();
        assert!(
            matches!(e, PsomError::LeastSquaresTooLarge { nodes: 10201, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("MAX_LEAST_SQUARES_NODES"));
    }
}
