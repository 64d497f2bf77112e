//! The least squares of the free fit (docs/THEORY.md §12): the composed raw affine product of
//! the blocks against every sample, block-wise alternating least squares (closed form per block)
//! and a joint Levenberg–Marquardt polish, both with the ridge toward the start.
//!
//! Parameters are per block, basis-function-major: `q` numbers per basis function, the 12 raw
//! entries of an affine block ([`kinedec_lie::Vec12`] layout) or, for the last block of a
//! positions-only fit, the 3 coordinates of each reflector's point (`3·R`). The product is
//! linear in any one block's parameters once the others are fixed, so its rows at a sample are
//! `A·v + b` with `v = Σ_a φ_a(θ)·w_a` the block's value: `A` is all either step needs.

use kinedec_lie::{Vec12, compose_raw, raw_affine, raw_rotation};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use crate::refine::sandwich;
use crate::{CoreError, Result};

/// Samples per parallel chunk; fixed (not the thread count) so that the sums, added chunk by
/// chunk in order, are the same bits on any number of threads.
const CHUNK: usize = 128;

/// What the samples measured, in the solver's form.
pub(crate) enum Target {
    /// One raw 12-vector per sample.
    Pose(Vec<Vec12>),
    /// `reflectors` points per sample, sample-major.
    Points {
        reflectors: usize,
        points: Vec<[f64; 3]>,
    },
}

/// The fixed data of a fit: basis rows of every block at every sample, targets and weights.
pub(crate) struct Problem {
    /// Samples.
    pub n: usize,
    /// Basis functions per block.
    pub p: Vec<usize>,
    /// `phi[j][i * p[j] + a]`: basis function `a` of block `j` at sample `i`.
    pub phi: Vec<Vec<f64>>,
    pub target: Target,
    /// Per-sample weights (`1/σ²`, scaled to mean 1).
    pub sw: Vec<f64>,
    /// Metres per radian on rotation entries.
    pub rot_w: f64,
}

/// One sample's product: every block's value, the prediction, and the design of a block.
struct Chain<'a> {
    pb: &'a Problem,
    vals: Vec<[f64; 12]>,
    /// `prefix[j] = N_0 ∘ … ∘ N_{j−1}` over the affine blocks.
    prefix: Vec<Vec12>,
    /// Pose: `suffix[j] = N_{j+1} ∘ … ∘ N_{d−1}`. Points: the points carried back to the
    /// output of block `j` (`3·R` entries).
    suffix: Vec<[f64; 12]>,
    pred: [f64; 12],
}

fn identity() -> Vec12 {
    [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
}

/// `m·x + t` for a raw affine 12-vector and a point.
fn apply(m: &Vec12, x: &[f64]) -> [f64; 3] {
    std::array::from_fn(|i| m[3 * i] * x[0] + m[3 * i + 1] * x[1] + m[3 * i + 2] * x[2] + m[9 + i])
}

impl Problem {
    pub fn d(&self) -> usize {
        self.p.len()
    }

    pub fn reflectors(&self) -> Option<usize> {
        match self.target {
            Target::Pose(_) => None,
            Target::Points { reflectors, .. } => Some(reflectors),
        }
    }

    /// Whether block `j` is the point block of a positions-only fit.
    pub fn is_point_block(&self, j: usize) -> bool {
        self.reflectors().is_some() && j + 1 == self.d()
    }

    /// Parameters per basis function of block `j`.
    pub fn q(&self, j: usize) -> usize {
        match self.reflectors() {
            Some(r) if j + 1 == self.d() => 3 * r,
            _ => 12,
        }
    }

    /// Residual rows per sample.
    pub fn rows(&self) -> usize {
        self.reflectors().map_or(12, |r| 3 * r)
    }

    /// Parameters of block `j`.
    pub fn len(&self, j: usize) -> usize {
        self.p[j] * self.q(j)
    }

    fn row_weight(&self, r: usize) -> f64 {
        match self.target {
            Target::Pose(_) if r < 9 => self.rot_w,
            _ => 1.0,
        }
    }

    fn target_row(&self, i: usize) -> [f64; 12] {
        match &self.target {
            Target::Pose(y) => y[i],
            Target::Points { reflectors, points } => {
                let mut out = [0.0; 12];
                for r in 0..*reflectors {
                    out[3 * r..3 * r + 3].copy_from_slice(&points[i * reflectors + r]);
                }
                out
            }
        }
    }

    /// Block `j`'s value at sample `i`: `Σ_a φ_a·w_a` (`q` entries).
    fn value(&self, w: &[f64], j: usize, i: usize) -> [f64; 12] {
        let (p, q) = (self.p[j], self.q(j));
        let phi = &self.phi[j][i * p..(i + 1) * p];
        let mut v = [0.0; 12];
        for (a, &f) in phi.iter().enumerate() {
            if f == 0.0 {
                continue;
            }
            for (k, vk) in v.iter_mut().enumerate().take(q) {
                *vk += f * w[a * q + k];
            }
        }
        v
    }

    fn chain<'a>(&'a self, w: &[Vec<f64>], i: usize) -> Chain<'a> {
        let d = self.d();
        let vals: Vec<[f64; 12]> = (0..d).map(|j| self.value(&w[j], j, i)).collect();
        let affine = if self.reflectors().is_some() {
            d - 1
        } else {
            d
        };
        let mut prefix = Vec::with_capacity(affine + 1);
        prefix.push(identity());
        for v in &vals[..affine] {
            let last = prefix[prefix.len() - 1];
            prefix.push(compose_raw(&last, v));
        }
        let mut suffix = vec![[0.0; 12]; d];
        let mut pred = [0.0; 12];
        match self.reflectors() {
            None => {
                suffix[d - 1] = identity();
                for j in (0..d - 1).rev() {
                    suffix[j] = compose_raw(&vals[j + 1], &suffix[j + 1]);
                }
                pred = prefix[d];
            }
            Some(r) => {
                // suffix[j]: the points in the output frame of affine block j (j ≤ d − 2),
                // `N_{j+1} ∘ … ∘ N_{d−2}` applied to the point block's points.
                suffix[d - 1] = vals[d - 1];
                for j in (0..d - 1).rev() {
                    if j + 2 == d {
                        suffix[j] = vals[d - 1];
                        continue;
                    }
                    let mut s = [0.0; 12];
                    for k in 0..r {
                        let x = apply(&vals[j + 1], &suffix[j + 1][3 * k..3 * k + 3]);
                        s[3 * k..3 * k + 3].copy_from_slice(&x);
                    }
                    suffix[j] = s;
                }
                let top = prefix[d - 1];
                for k in 0..r {
                    let x = apply(&top, &vals[d - 1][3 * k..3 * k + 3]);
                    pred[3 * k..3 * k + 3].copy_from_slice(&x);
                }
            }
        }
        Chain {
            pb: self,
            vals,
            prefix,
            suffix,
            pred,
        }
    }
}

impl Chain<'_> {
    /// `A` (rows × q) of block `j`: the product's rows are `A·v_j + b`.
    fn design(&self, j: usize) -> [[f64; 12]; 12] {
        let pb = self.pb;
        let p = &self.prefix[j];
        match pb.reflectors() {
            None => sandwich(&raw_affine(p), &raw_affine(&self.suffix[j])).0,
            Some(r) => {
                let mut a = [[0.0; 12]; 12];
                let pr = raw_rotation(p);
                if pb.is_point_block(j) {
                    for k in 0..r {
                        for i in 0..3 {
                            for m in 0..3 {
                                a[3 * k + i][3 * k + m] = pr[(i, m)];
                            }
                        }
                    }
                } else {
                    for k in 0..r {
                        let s = &self.suffix[j][3 * k..3 * k + 3];
                        for i in 0..3 {
                            for m in 0..3 {
                                for (n, &sn) in s.iter().enumerate() {
                                    a[3 * k + i][3 * m + n] = pr[(i, m)] * sn;
                                }
                                a[3 * k + i][9 + m] = pr[(i, m)];
                            }
                        }
                    }
                }
                a
            }
        }
    }
}

/// Weighted squared residual of every sample and their sum.
pub(crate) fn residuals(pb: &Problem, w: &[Vec<f64>]) -> Vec<f64> {
    (0..pb.n)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|i| {
            let c = pb.chain(w, i);
            let y = pb.target_row(i);
            (0..pb.rows())
                .map(|r| (pb.row_weight(r) * (c.pred[r] - y[r])).powi(2))
                .sum::<f64>()
                * pb.sw[i]
        })
        .collect()
}

/// The cost: weighted squared residuals plus the ridge toward the start.
pub(crate) fn cost(pb: &Problem, w: &[Vec<f64>], w0: &[Vec<f64>], lam: &[f64]) -> f64 {
    let data: f64 = residuals(pb, w).iter().sum();
    data + ridge_cost(w, w0, lam)
}

fn ridge_cost(w: &[Vec<f64>], w0: &[Vec<f64>], lam: &[f64]) -> f64 {
    w.iter()
        .zip(w0)
        .zip(lam)
        .map(|((a, b), l)| l * a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>())
        .sum()
}

/// Sums per-chunk partial results in chunk order (the same bits on any thread count).
fn chunked<T: Send>(n: usize, f: impl Fn(std::ops::Range<usize>) -> T + Sync) -> Vec<T> {
    let starts: Vec<usize> = (0..n).step_by(CHUNK).collect();
    starts
        .into_par_iter()
        .map(|s| f(s..(s + CHUNK).min(n)))
        .collect()
}

/// The normal equations of block `j` with the others fixed: `(H, g)` of
/// `min Σ ‖D(A·v − e)‖²`, `e = y − pred + A·v_current`.
pub(crate) fn block_normal(pb: &Problem, w: &[Vec<f64>], j: usize) -> (DMatrix<f64>, DVector<f64>) {
    let (p, q) = (pb.p[j], pb.q(j));
    let len = p * q;
    let rows = pb.rows();
    let parts = chunked(pb.n, |range| {
        let mut h = vec![0.0; len * len];
        let mut g = vec![0.0; len];
        for i in range {
            let c = pb.chain(w, i);
            let a = c.design(j);
            let v = &c.vals[j];
            let y = pb.target_row(i);
            let mut gm = [[0.0; 12]; 12];
            let mut e = [0.0; 12];
            for (r, row) in a.iter().enumerate().take(rows) {
                let d2 = pb.row_weight(r).powi(2) * pb.sw[i];
                let av: f64 = (0..q).map(|k| row[k] * v[k]).sum();
                let rhs = d2 * (y[r] - c.pred[r] + av);
                for k in 0..q {
                    if row[k] == 0.0 {
                        continue;
                    }
                    e[k] += row[k] * rhs;
                    let ak = d2 * row[k];
                    for kk in 0..q {
                        gm[k][kk] += ak * row[kk];
                    }
                }
            }
            let phi = &pb.phi[j][i * p..(i + 1) * p];
            for (x, &fa) in phi.iter().enumerate() {
                if fa == 0.0 {
                    continue;
                }
                for k in 0..q {
                    g[x * q + k] += fa * e[k];
                }
                for (y2, &fb) in phi.iter().enumerate().skip(x) {
                    let f = fa * fb;
                    if f == 0.0 {
                        continue;
                    }
                    for k in 0..q {
                        let base = (x * q + k) * len + y2 * q;
                        for kk in 0..q {
                            h[base + kk] += f * gm[k][kk];
                        }
                    }
                }
            }
        }
        (h, g)
    });
    let mut h = DMatrix::<f64>::zeros(len, len);
    let mut g = DVector::<f64>::zeros(len);
    for (ph, pg) in parts {
        for r in 0..len {
            for c in 0..len {
                h[(r, c)] += ph[r * len + c];
            }
            g[r] += pg[r];
        }
    }
    // Only basis pairs x ≤ y were summed: mirror the upper block triangle.
    for x in 0..p {
        for y2 in 0..x {
            for k in 0..q {
                for kk in 0..q {
                    h[(x * q + k, y2 * q + kk)] = h[(y2 * q + kk, x * q + k)];
                }
            }
        }
    }
    (h, g)
}

/// The mean diagonal of block `j`'s normal equations (the scale of its ridge).
pub(crate) fn mean_diagonal(h: &DMatrix<f64>) -> f64 {
    let n = h.nrows().max(1);
    (0..h.nrows()).map(|r| h[(r, r)]).sum::<f64>() / n as f64
}

/// One sweep of alternating least squares: every block re-fitted in closed form in turn.
pub(crate) fn als_sweep(
    pb: &Problem,
    w: &mut [Vec<f64>],
    w0: &[Vec<f64>],
    lam: &[f64],
) -> Result<()> {
    for j in 0..pb.d() {
        let (mut h, mut g) = block_normal(pb, w, j);
        for r in 0..h.nrows() {
            h[(r, r)] += lam[j];
            g[r] += lam[j] * w0[j][r];
        }
        let chol = h.cholesky().ok_or_else(|| {
            CoreError::InvalidModel(format!(
                "block {}: the free fit's normal equations are singular ({} samples for {} \
                 parameters); give more samples or a larger ridge",
                j + 1,
                pb.n,
                pb.len(j)
            ))
        })?;
        let x = chol.solve(&g);
        if let Some(bad) = x.iter().find(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite {
                what: format!("free-fit weight of block {}", j + 1),
                value: *bad,
            });
        }
        w[j].copy_from_slice(x.as_slice());
    }
    Ok(())
}

/// The Gauss–Newton system of all blocks jointly: `(JᵀJ, Jᵀr, Σ r²)`.
fn joint_normal(pb: &Problem, w: &[Vec<f64>]) -> (DMatrix<f64>, DVector<f64>, f64) {
    let d = pb.d();
    let offsets: Vec<usize> = (0..d)
        .scan(0, |acc, j| {
            let o = *acc;
            *acc += pb.len(j);
            Some(o)
        })
        .collect();
    let total: usize = (0..d).map(|j| pb.len(j)).sum();
    let rows = pb.rows();
    let parts = chunked(pb.n, |range| {
        let count = range.len() * rows;
        // Jᵀ of the chunk: one column per residual row.
        let mut jt = DMatrix::<f64>::zeros(total, count);
        let mut res = DVector::<f64>::zeros(count);
        for (s, i) in range.enumerate() {
            let c = pb.chain(w, i);
            let y = pb.target_row(i);
            let sq = pb.sw[i].sqrt();
            for r in 0..rows {
                res[s * rows + r] = sq * pb.row_weight(r) * (c.pred[r] - y[r]);
            }
            for j in 0..d {
                let a = c.design(j);
                let (p, q) = (pb.p[j], pb.q(j));
                let phi = &pb.phi[j][i * p..(i + 1) * p];
                for (r, row) in a.iter().enumerate().take(rows) {
                    let scale = sq * pb.row_weight(r);
                    let mut col = jt.column_mut(s * rows + r);
                    for (x, &f) in phi.iter().enumerate() {
                        if f == 0.0 {
                            continue;
                        }
                        let fs = f * scale;
                        for k in 0..q {
                            col[offsets[j] + x * q + k] = fs * row[k];
                        }
                    }
                }
            }
        }
        let mut h = DMatrix::<f64>::zeros(total, total);
        h.gemm(1.0, &jt, &jt.transpose(), 0.0);
        let g = &jt * &res;
        (h, g, res.norm_squared())
    });
    let mut h = DMatrix::<f64>::zeros(total, total);
    let mut g = DVector::<f64>::zeros(total);
    let mut c = 0.0;
    for (ph, pg, pc) in parts {
        h += ph;
        g += pg;
        c += pc;
    }
    (h, g, c)
}

/// How a Levenberg–Marquardt run ended.
pub(crate) struct LmOutcome {
    pub iterations: usize,
    /// Stopped early because the cost stayed above the stall level.
    pub stalled: bool,
}

/// Joint Levenberg–Marquardt (Marquardt's diagonal scaling) on all blocks from `w`, with the
/// ridge toward `w0`; stops when a step lowers the cost by less than `tolerance` (relative),
/// after `max_iterations`, or — when `stall` is given as `(after, level)` — when the cost is
/// still above `level` after `after` iterations.
pub(crate) fn levenberg_marquardt(
    pb: &Problem,
    w: &mut [Vec<f64>],
    w0: &[Vec<f64>],
    lam: &[f64],
    max_iterations: usize,
    tolerance: f64,
    stall: Option<(usize, f64)>,
) -> Result<LmOutcome> {
    let d = pb.d();
    let mut mu = 1e-3;
    let mut current = cost(pb, w, w0, lam);
    let mut iterations = 0;
    while iterations < max_iterations {
        if let Some((after, level)) = stall
            && iterations >= after
            && current > level
        {
            return Ok(LmOutcome {
                iterations,
                stalled: true,
            });
        }
        iterations += 1;
        let (mut h, mut g, _) = joint_normal(pb, w);
        let mut o = 0;
        for j in 0..d {
            for k in 0..pb.len(j) {
                h[(o + k, o + k)] += lam[j];
                g[o + k] += lam[j] * (w[j][k] - w0[j][k]);
            }
            o += pb.len(j);
        }
        let diag: Vec<f64> = (0..h.nrows()).map(|r| h[(r, r)].max(1e-300)).collect();
        let mut improved = false;
        for _ in 0..12 {
            let mut a = h.clone();
            for (r, dr) in diag.iter().enumerate() {
                a[(r, r)] += mu * dr;
            }
            let Some(chol) = a.cholesky() else {
                mu *= 10.0;
                continue;
            };
            let step = chol.solve(&(-&g));
            let mut trial: Vec<Vec<f64>> = w.to_vec();
            let mut o = 0;
            for t in trial.iter_mut() {
                for (k, x) in t.iter_mut().enumerate() {
                    *x += step[o + k];
                }
                o += t.len();
            }
            let c = cost(pb, &trial, w0, lam);
            if c.is_finite() && c < current {
                let gain = (current - c) / current.max(f64::MIN_POSITIVE);
                for (dst, src) in w.iter_mut().zip(trial) {
                    *dst = src;
                }
                current = c;
                mu = (mu / 3.0).max(1e-12);
                improved = true;
                if gain < tolerance {
                    return Ok(LmOutcome {
                        iterations,
                        stalled: false,
                    });
                }
                break;
            }
            mu *= 4.0;
        }
        if !improved {
            break;
        }
    }
    Ok(LmOutcome {
        iterations,
        stalled: false,
    })
}

/// Least-squares weights of block `j` reproducing `targets[i]` (`q` entries per sample) at
/// every sample, with a relative ridge: the start of a block from a function of its joints.
pub(crate) fn fit_block(
    pb: &Problem,
    j: usize,
    targets: &[[f64; 12]],
    ridge: f64,
) -> Result<Vec<f64>> {
    let (p, q) = (pb.p[j], pb.q(j));
    let mut h = DMatrix::<f64>::zeros(p, p);
    let mut g = DMatrix::<f64>::zeros(p, q);
    for (i, t) in targets.iter().enumerate() {
        let phi = &pb.phi[j][i * p..(i + 1) * p];
        for a in 0..p {
            for b in 0..p {
                h[(a, b)] += phi[a] * phi[b];
            }
            for k in 0..q {
                g[(a, k)] += phi[a] * t[k];
            }
        }
    }
    let scale = mean_diagonal(&h);
    for a in 0..p {
        h[(a, a)] += ridge * scale + f64::MIN_POSITIVE;
    }
    let chol = h.cholesky().ok_or_else(|| {
        CoreError::InvalidModel(format!("block {}: cannot fit a start in its basis", j + 1))
    })?;
    let x = chol.solve(&g);
    Ok((0..p * q).map(|s| x[(s / q, s % q)]).collect())
}

/// The prediction rows of sample `i` (pose: the raw product; points: the reflectors).
pub(crate) fn prediction(pb: &Problem, w: &[Vec<f64>], i: usize) -> [f64; 12] {
    pb.chain(w, i).pred
}
