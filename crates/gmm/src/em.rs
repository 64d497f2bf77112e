//! The EM kernels: batched log densities (E-step) and weighted moment updates (M-step).
//!
//! Both steps work one component at a time with matrix-level operations on the whole data
//! set (a `n × d` by `d × d` GEMM against the precision factor, a `dᵀ·d` GEMM of the weighted,
//! centred data), run in parallel over components with rayon. Each component's work is
//! sequential and every reduction over samples or components runs in a fixed order, so the
//! results are bit-identical whatever the number of threads.

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

use crate::linalg::{LN_2PI, Samples, precision_cholesky};
use crate::{CovarianceType, Gmm, GmmError};

/// A component whose total responsibility falls below this (in samples) is empty and is
/// re-seeded at the worst-explained sample.
pub(crate) const EMPTY_RESPONSIBILITY: f64 = 1e-6;

/// scikit-learn's guard against division by zero in `N_k`.
const NK_FLOOR: f64 = 10.0 * f64::EPSILON;

/// Rows per task in the per-sample reductions.
const ROW_CHUNK: usize = 512;

/// Relative weights below `exp(−500) ≈ 7e-218` are taken as exactly 0. Each is at most
/// 1e-200 of the largest term of its row, so no sum changes, and libm's slow paths for
/// `|t| > 512` (subnormal or underflowing results) are never taken.
const EXP_CUTOFF: f64 = -500.0;

/// `exp(t)` for `t ≤ 0`, or 0 below [`EXP_CUTOFF`].
#[inline]
pub(crate) fn exp_or_zero(t: f64) -> f64 {
    if t < EXP_CUTOFF { 0.0 } else { exp_moderate(t) }
}

/// `exp(t)` for `t ∈ [−700, 700]` to within 2 ulp, branch-free so that loops over it
/// vectorise. Measured: glibc's scalar `exp` took over half of every EM iteration on the
/// paper benchmark (262 144 calls per E-step); this is several times faster.
///
/// Cody–Waite reduction `t = k ln 2 + r`, `|r| ≤ ln2/2`, then a degree-13 Taylor polynomial
/// (truncation error below 5e-18 relative) and `2ᵏ` assembled from its exponent bits.
#[inline]
pub(crate) fn exp_moderate(t: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // Round-to-nearest by the 1.5·2⁵² trick (exact for |k| < 2⁵¹).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let kf = (t * LOG2E + SHIFT) - SHIFT;
    let r = (t - kf * LN2_HI) - kf * LN2_LO;
    // 1/j! for j = 13 down to 2.
    const C: [f64; 12] = [
        1.0 / 6_227_020_800.0,
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
    ];
    // Plain multiply-add: `mul_add` is a libm call on targets built without FMA.
    let mut p = C[0];
    for &c in &C[1..] {
        p = p * r + c;
    }
    let p = (p * r + 1.0) * r + 1.0;
    let scale = f64::from_bits(((kf as i64 + 1023) as u64) << 52);
    p * scale
}

/// `out[k·n + i] = ln πₖ + ln N(xᵢ; µₖ, Σₖ)` (column-major `n × K`).
pub(crate) fn weighted_log_prob(gmm: &Gmm, s: &Samples, out: &mut [f64]) {
    let (n, d) = (s.n, s.d);
    debug_assert_eq!(out.len(), n * gmm.n_components());
    let x = s.view();
    let half_d_ln2pi = 0.5 * d as f64 * LN_2PI;
    out.par_chunks_mut(n).enumerate().for_each_init(
        || (vec![0.0; n * d], vec![0.0; n]),
        |(scratch, acc), (k, col)| {
            let mean = gmm.mean_unchecked(k);
            let p = gmm.prec_chol_unchecked(k);
            acc.iter_mut().for_each(|a| *a = 0.0);
            match gmm.covariance_type() {
                CovarianceType::Full => {
                    let pm = MatRef::from_column_major_slice(p, d, d);
                    let mut y = MatMut::from_column_major_slice_mut(scratch, n, d);
                    triangular::matmul(
                        y.as_mut(),
                        BlockStructure::Rectangular,
                        Accum::Replace,
                        x,
                        BlockStructure::Rectangular,
                        pm,
                        BlockStructure::TriangularUpper,
                        1.0,
                        Par::Seq,
                    );
                    for j in 0..d {
                        // c_j = (µᵀ P)_j; P is upper triangular.
                        let cj: f64 = (0..=j).map(|a| mean[a] * p[j * d + a]).sum();
                        let yj = &scratch[j * n..(j + 1) * n];
                        for (a, &v) in acc.iter_mut().zip(yj) {
                            let t = v - cj;
                            *a += t * t;
                        }
                    }
                }
                CovarianceType::Diagonal => {
                    for j in 0..d {
                        let (mj, pj) = (mean[j], p[j * d + j]);
                        for (a, &v) in acc.iter_mut().zip(s.col(j)) {
                            let t = (v - mj) * pj;
                            *a += t * t;
                        }
                    }
                }
            }
            let c = gmm.weights()[k].ln() + gmm.log_det_prec_unchecked(k) - half_d_ln2pi;
            for (o, &a) in col.iter_mut().zip(acc.iter()) {
                *o = c - 0.5 * a;
            }
        },
    );
}

/// Rows per cache tile when gathering rows out of a column-major matrix.
const TILE_ROWS: usize = 64;

/// Normalises each row of the column-major `n × K` matrix `wlp` with log-sum-exp: writes the
/// row-major responsibilities into `rm` and returns the per-sample `ln p(xᵢ)`.
///
/// One `exp` per entry. Rows are gathered in tiles of [`TILE_ROWS`] (the columns are `8n`
/// bytes apart, a power of two for the usual `n`, so row-wise reads would thrash the cache).
/// Rows are independent, so the chunking cannot change the result.
fn normalise_rows(wlp: &[f64], n: usize, k: usize, rm: &mut [f64]) -> Vec<f64> {
    let mut lse = vec![0.0; n];
    rm.par_chunks_mut(ROW_CHUNK * k)
        .zip(lse.par_chunks_mut(ROW_CHUNK))
        .enumerate()
        .for_each(|(c, (rows, l))| {
            let start = c * ROW_CHUNK;
            for (t, (tile, lt)) in rows
                .chunks_mut(TILE_ROWS * k)
                .zip(l.chunks_mut(TILE_ROWS))
                .enumerate()
            {
                let i0 = start + t * TILE_ROWS;
                let len = lt.len();
                for comp in 0..k {
                    let col = &wlp[comp * n + i0..comp * n + i0 + len];
                    for (r, &v) in col.iter().enumerate() {
                        tile[r * k + comp] = v;
                    }
                }
                for (row, li) in tile.chunks_exact_mut(k).zip(lt.iter_mut()) {
                    let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    if m == f64::NEG_INFINITY {
                        // Zero density under every component: no information, share equally.
                        row.iter_mut().for_each(|o| *o = 1.0 / k as f64);
                        *li = m;
                        continue;
                    }
                    let mut sum = 0.0;
                    for o in row.iter_mut() {
                        *o = exp_or_zero(*o - m);
                        sum += *o;
                    }
                    let inv = 1.0 / sum;
                    row.iter_mut().for_each(|o| *o *= inv);
                    *li = m + sum.ln();
                }
            }
        });
    lse
}

/// Components per task when transposing responsibilities (8 doubles = one cache line).
const COMP_GROUP: usize = 8;

/// Per-sample log-likelihoods `ln p(xᵢ)`.
pub(crate) fn log_likelihoods(gmm: &Gmm, s: &Samples) -> Vec<f64> {
    let k = gmm.n_components();
    let mut wlp = vec![0.0; s.n * k];
    let mut rm = vec![0.0; s.n * k];
    weighted_log_prob(gmm, s, &mut wlp);
    normalise_rows(&wlp, s.n, k, &mut rm)
}

/// Scratch buffers of the E-step (each `n × K`).
pub(crate) struct EStepBuffers {
    wlp: Vec<f64>,
    rm: Vec<f64>,
    /// The responsibilities, column-major `n × K` (valid after [`e_step`]).
    pub resp: Vec<f64>,
}

impl EStepBuffers {
    pub fn new(n: usize, k: usize) -> Self {
        Self {
            wlp: vec![0.0; n * k],
            rm: vec![0.0; n * k],
            resp: vec![0.0; n * k],
        }
    }
}

/// E-step: fills `buf.resp` with the responsibilities (column-major `n × K`) and returns the
/// per-sample log-likelihoods.
pub(crate) fn e_step(gmm: &Gmm, s: &Samples, buf: &mut EStepBuffers) -> Vec<f64> {
    let (n, k) = (s.n, gmm.n_components());
    weighted_log_prob(gmm, s, &mut buf.wlp);
    let lse = normalise_rows(&buf.wlp, n, k, &mut buf.rm);
    let rm = &buf.rm;
    buf.resp
        .par_chunks_mut(COMP_GROUP * n)
        .enumerate()
        .for_each(|(g, cols)| {
            let c0 = g * COMP_GROUP;
            let width = cols.len() / n;
            for (i, row) in rm.chunks_exact(k).enumerate() {
                for (j, &v) in row[c0..c0 + width].iter().enumerate() {
                    cols[j * n + i] = v;
                }
            }
        });
    lse
}

/// Mean of a slice, summed in order.
pub(crate) fn mean_in_order(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Result of the per-component part of the M-step.
struct ComponentMoments {
    nk: f64,
    mean: Vec<f64>,
    /// Row-major `d × d` (empty for an empty component).
    cov: Vec<f64>,
}

/// Everything the M-step needs besides the data and the responsibilities.
pub(crate) struct MStepConfig<'a> {
    pub cov_type: CovarianceType,
    pub reg_covar: f64,
    /// How badly each sample is explained (higher = worse); empty components are re-seeded
    /// at the worst samples.
    pub badness: &'a [f64],
    /// Row-major `d × d` covariance given to a re-seeded component.
    pub reseed_cov: &'a [f64],
}

/// M-step: new weights, means and (regularised) covariances from responsibilities
/// (column-major `n × K`). Returns the model and how many components were re-seeded.
pub(crate) fn m_step(
    s: &Samples,
    resp: &[f64],
    k: usize,
    cfg: &MStepConfig<'_>,
) -> Result<(Gmm, usize), GmmError> {
    let (n, d) = (s.n, s.d);
    let mut moments: Vec<ComponentMoments> = resp
        .par_chunks(n)
        .map_init(
            || vec![0.0; n * d],
            |scratch, r| {
                let nk_raw: f64 = r.iter().sum();
                if nk_raw.partial_cmp(&EMPTY_RESPONSIBILITY) != Some(std::cmp::Ordering::Greater) {
                    return ComponentMoments {
                        nk: nk_raw,
                        mean: Vec::new(),
                        cov: Vec::new(),
                    };
                }
                let nk = nk_raw + NK_FLOOR;
                let mut mean = vec![0.0; d];
                matmul(
                    MatMut::from_column_major_slice_mut(&mut mean, d, 1),
                    Accum::Replace,
                    s.view().transpose(),
                    MatRef::from_column_major_slice(r, n, 1),
                    1.0 / nk,
                    Par::Seq,
                );
                let mut cov = vec![0.0; d * d];
                match cfg.cov_type {
                    CovarianceType::Full => {
                        let sq: Vec<f64> = r.iter().map(|v| v.sqrt()).collect();
                        for j in 0..d {
                            let dst = &mut scratch[j * n..(j + 1) * n];
                            for ((o, &xv), &w) in dst.iter_mut().zip(s.col(j)).zip(&sq) {
                                *o = w * (xv - mean[j]);
                            }
                        }
                        let dm = MatRef::from_column_major_slice(scratch, n, d);
                        // Only the lower triangle of the symmetric DᵀD is computed.
                        let mut sm = faer::Mat::<f64>::zeros(d, d);
                        triangular::matmul(
                            sm.as_mut(),
                            BlockStructure::TriangularLower,
                            Accum::Replace,
                            dm.transpose(),
                            BlockStructure::Rectangular,
                            dm,
                            BlockStructure::Rectangular,
                            1.0 / nk,
                            Par::Seq,
                        );
                        for a in 0..d {
                            for b in 0..=a {
                                cov[a * d + b] = sm[(a, b)];
                                cov[b * d + a] = sm[(a, b)];
                            }
                            cov[a * d + a] += cfg.reg_covar;
                        }
                    }
                    CovarianceType::Diagonal => {
                        for j in 0..d {
                            let v: f64 = s
                                .col(j)
                                .iter()
                                .zip(r)
                                .map(|(&xv, &rv)| {
                                    let t = xv - mean[j];
                                    rv * t * t
                                })
                                .sum::<f64>()
                                / nk;
                            cov[j * d + j] = v + cfg.reg_covar;
                        }
                    }
                }
                ComponentMoments { nk, mean, cov }
            },
        )
        .collect();

    // Re-seed empty components, in component order, at the worst-explained samples.
    let empty: Vec<usize> = (0..k).filter(|&c| moments[c].cov.is_empty()).collect();
    if !empty.is_empty() {
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| {
            cfg.badness[b]
                .partial_cmp(&cfg.badness[a])
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.cmp(&b))
        });
        for (slot, &c) in empty.iter().enumerate() {
            let i = order[slot % n];
            let mut mean = vec![0.0; d];
            s.row_into(i, &mut mean);
            moments[c] = ComponentMoments {
                nk: 1.0,
                mean,
                cov: cfg.reseed_cov.to_vec(),
            };
        }
    }

    let total: f64 = moments.iter().map(|m| m.nk).sum();
    let weights: Vec<f64> = moments.iter().map(|m| m.nk / total).collect();
    let mut means = Vec::with_capacity(k * d);
    let mut covs = Vec::with_capacity(k * d * d);
    for m in &moments {
        means.extend_from_slice(&m.mean);
        covs.extend_from_slice(&m.cov);
    }
    let precs: Vec<Option<(Vec<f64>, f64)>> = covs
        .par_chunks(d * d)
        .map(|c| precision_cholesky(c, d))
        .collect();
    let mut prec_chol = Vec::with_capacity(k * d * d);
    let mut log_det_prec = Vec::with_capacity(k);
    for (c, p) in precs.into_iter().enumerate() {
        match p {
            Some((p, l)) => {
                prec_chol.extend_from_slice(&p);
                log_det_prec.push(l);
            }
            None => {
                return Err(GmmError::SingularCovariance {
                    component: c,
                    reg_covar: cfg.reg_covar,
                });
            }
        }
    }
    Ok((
        Gmm::from_raw(
            cfg.cov_type,
            d,
            weights,
            means,
            covs,
            prec_chol,
            log_det_prec,
        ),
        empty.len(),
    ))
}

/// The sample covariance of the data (row-major `d × d`, divided by `n`).
pub(crate) fn data_covariance(s: &Samples) -> Vec<f64> {
    let (n, d) = (s.n, s.d);
    let mut centred = vec![0.0; n * d];
    for j in 0..d {
        let m = mean_in_order(s.col(j));
        for (o, &v) in centred[j * n..(j + 1) * n].iter_mut().zip(s.col(j)) {
            *o = v - m;
        }
    }
    let cm = MatRef::from_column_major_slice(&centred, n, d);
    let mut out = faer::Mat::<f64>::zeros(d, d);
    matmul(
        out.as_mut(),
        Accum::Replace,
        cm.transpose(),
        cm,
        1.0 / n as f64,
        Par::Seq,
    );
    let mut cov = vec![0.0; d * d];
    for a in 0..d {
        for b in 0..d {
            cov[a * d + b] = 0.5 * (out[(a, b)] + out[(b, a)]);
        }
    }
    cov
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_matches_std_to_two_ulp() {
        let mut worst = 0.0f64;
        for i in 0..=2_000_000 {
            let t = -600.0 + 1200.0 * i as f64 / 2_000_000.0;
            let (got, want) = (exp_moderate(t), t.exp());
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(worst < 4.5e-16, "worst relative error {worst:e}");
        assert_eq!(exp_moderate(0.0), 1.0);
        assert_eq!(exp_or_zero(-501.0), 0.0);
    }
}
