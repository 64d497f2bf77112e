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
    /// `prefix[j] = N_0 ∘ … ∘ N_{j−1}` over the affine blocks.
    prefix: Vec<Vec12>,
    /// Pose: `suffix[j] = N_{j+1} ∘ … ∘ N_{d−1}`. Points: the points carried back to the
    /// output of block `j` (`3·R` entries).
    suffix: Vec<[f64; 12]>,
    pred: [f64; 12],
}

pub(crate) fn identity() -> Vec12 {
    [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
}

/// `m·x + t` for a raw affine 12-vector and a point.
pub(crate) fn apply(m: &Vec12, x: &[f64]) -> [f64; 3] {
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

    pub(crate) fn row_weight(&self, r: usize) -> f64 {
        match self.target {
            Target::Pose(_) if r < 9 => self.rot_w,
            _ => 1.0,
        }
    }

    pub(crate) fn target_row(&self, i: usize) -> [f64; 12] {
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
    pub(crate) fn value(&self, w: &[f64], j: usize, i: usize) -> [f64; 12] {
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
            prefix,
            suffix,
            pred,
        }
    }
}

impl Chain<'_> {
    /// `A` (rows × q) of block `j`: the product's rows are `A·v_j + b`.
    fn design(&self, j: usize) -> [[f64; 12]; 12] {
        design(self.pb, &self.prefix[j], &self.suffix[j], j)
    }
}

/// `A` (rows × q) of block `j` from the product `prefix` of the blocks before it and what
/// follows it (`suffix`: pose, the product of the later blocks; points, the points in block
/// `j`'s output frame): the product's rows are `A·v_j + b`, `b` the prefix's translation.
pub(crate) fn design(
    pb: &Problem,
    prefix: &Vec12,
    suffix: &[f64; 12],
    j: usize,
) -> [[f64; 12]; 12] {
    match pb.reflectors() {
        None => sandwich(&raw_affine(prefix), &raw_affine(suffix)).0,
        Some(r) => {
            let mut a = [[0.0; 12]; 12];
            let pr = raw_rotation(prefix);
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
                    let s = &suffix[3 * k..3 * k + 3];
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

/// Weighted squared residual of every sample and their sum.
pub(crate) fn residuals(pb: &Problem, w: &[Vec<f64>]) -> Vec<f64> {
    (0..pb.n)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|i| {
            let pred = prediction(pb, w, i);
            let y = pb.target_row(i);
            (0..pb.rows())
                .map(|r| (pb.row_weight(r) * (pred[r] - y[r])).powi(2))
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
pub(crate) fn chunked<T: Send>(n: usize, f: impl Fn(std::ops::Range<usize>) -> T + Sync) -> Vec<T> {
    let starts: Vec<usize> = (0..n).step_by(CHUNK).collect();
    starts
        .into_par_iter()
        .map(|s| f(s..(s + CHUNK).min(n)))
        .collect()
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

/// Joint Levenberg–Marquardt (Marquardt's diagonal scaling) on all blocks from `w`, with the
/// ridge toward `w0`; stops when a step lowers the cost by less than `tolerance` (relative),
/// when no damping gives a lower cost, or after `max_iterations`. Returns the iterations made.
pub(crate) fn levenberg_marquardt(
    pb: &Problem,
    w: &mut [Vec<f64>],
    w0: &[Vec<f64>],
    lam: &[f64],
    max_iterations: usize,
    tolerance: f64,
) -> Result<usize> {
    let d = pb.d();
    let mut mu = 1e-3;
    let mut current = cost(pb, w, w0, lam);
    let mut iterations = 0;
    while iterations < max_iterations {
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
                    return Ok(iterations);
                }
                break;
            }
            mu *= 4.0;
        }
        if !improved {
            break;
        }
    }
    Ok(iterations)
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
    let scale = (0..p).map(|a| h[(a, a)]).sum::<f64>() / p.max(1) as f64;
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
    let d = pb.d();
    let affine = if pb.reflectors().is_some() { d - 1 } else { d };
    let mut acc = identity();
    for (j, wj) in w.iter().enumerate().take(affine) {
        acc = compose_raw(&acc, &pb.value(wj, j, i));
    }
    match pb.reflectors() {
        None => acc,
        Some(r) => {
            let c = pb.value(&w[d - 1], d - 1, i);
            let mut pred = [0.0; 12];
            for k in 0..r {
                pred[3 * k..3 * k + 3].copy_from_slice(&apply(&acc, &c[3 * k..3 * k + 3]));
            }
            pred
        }
    }
}
