//! The EM kernels: batched log densities (E-step) and weighted moment updates (M-step).
//!
//! Both steps work one component at a time with matrix-level operations on the whole data
//! set (a `n × d` by `d × d` GEMM against the precision factor, a `dᵀ·d` GEMM of the weighted,
//! centred data), run in parallel over components with rayon. Each component's work is
//! sequential and every reduction over samples or components runs in a fixed order, so the
//! results are bit-identical whatever the number of threads.

use faer::linalg::matmul::matmul;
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
                    matmul(y.as_mut(), Accum::Replace, x, pm, 1.0, Par::Seq);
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

/// Per-sample log-sum-exp over the components of a column-major `n × K` matrix.
pub(crate) fn log_sum_exp_rows(wlp: &[f64], n: usize, k: usize) -> Vec<f64> {
    let mut lse = vec![0.0; n];
    lse.par_chunks_mut(ROW_CHUNK)
        .enumerate()
        .for_each(|(c, out)| {
            let start = c * ROW_CHUNK;
            let len = out.len();
            let mut max = vec![f64::NEG_INFINITY; len];
            for comp in 0..k {
                let col = &wlp[comp * n + start..comp * n + start + len];
                for (m, &v) in max.iter_mut().zip(col) {
                    *m = m.max(v);
                }
            }
            out.iter_mut().for_each(|o| *o = 0.0);
            for comp in 0..k {
                let col = &wlp[comp * n + start..comp * n + start + len];
                for ((o, &m), &v) in out.iter_mut().zip(&max).zip(col) {
                    *o += (v - m).exp();
                }
            }
            for (o, &m) in out.iter_mut().zip(&max) {
                *o = if m == f64::NEG_INFINITY {
                    m
                } else {
                    m + o.ln()
                };
            }
        });
    lse
}

/// E-step: turns `buf` (any content, length `n·K`) into the responsibilities (column-major
/// `n × K`) and returns the per-sample log-likelihoods.
pub(crate) fn e_step(gmm: &Gmm, s: &Samples, buf: &mut [f64]) -> Vec<f64> {
    let n = s.n;
    weighted_log_prob(gmm, s, buf);
    let lse = log_sum_exp_rows(buf, n, gmm.n_components());
    buf.par_chunks_mut(n).for_each(|col| {
        for (r, &l) in col.iter_mut().zip(&lse) {
            *r = (*r - l).exp();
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
                let mean: Vec<f64> = (0..d)
                    .map(|j| {
                        s.col(j)
                            .iter()
                            .zip(r)
                            .map(|(&xv, &rv)| xv * rv)
                            .sum::<f64>()
                            / nk
                    })
                    .collect();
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
                        let mut sm = faer::Mat::<f64>::zeros(d, d);
                        matmul(
                            sm.as_mut(),
                            Accum::Replace,
                            dm.transpose(),
                            dm,
                            1.0 / nk,
                            Par::Seq,
                        );
                        for a in 0..d {
                            for b in 0..d {
                                cov[a * d + b] = 0.5 * (sm[(a, b)] + sm[(b, a)]);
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
