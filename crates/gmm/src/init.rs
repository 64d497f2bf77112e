//! Initialisation of EM: k-means++ seeding with Lloyd refinement, or random samples as centres.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatRef, Par};
use rand::{Rng, RngExt};

use crate::InitMethod;
use crate::linalg::Samples;

/// At most this many Lloyd iterations refine the k-means++ centres.
pub(crate) const LLOYD_MAX_ITER: usize = 20;

/// Hard initial responsibilities (column-major `n × K`, one-hot rows) and each sample's
/// squared distance to its centre (the "badness" used to re-seed empty clusters).
pub(crate) fn initial_responsibilities(
    s: &Samples,
    k: usize,
    method: InitMethod,
    rng: &mut (impl Rng + ?Sized),
) -> (Vec<f64>, Vec<f64>) {
    let (n, d) = (s.n, s.d);
    let mut centres = match method {
        InitMethod::KMeansPlusPlus => kmeans_plus_plus(s, k, rng),
        InitMethod::RandomFromData => {
            // Partial Fisher–Yates: k distinct samples.
            let mut idx: Vec<usize> = (0..n).collect();
            let mut centres = vec![0.0; k * d];
            for c in 0..k {
                let j = rng.random_range(c..n);
                idx.swap(c, j);
                s.row_into(idx[c], &mut centres[c * d..(c + 1) * d]);
            }
            centres
        }
    };
    let mut labels = vec![usize::MAX; n];
    let mut dist = vec![0.0; n];
    let lloyd = match method {
        InitMethod::KMeansPlusPlus => LLOYD_MAX_ITER,
        InitMethod::RandomFromData => 0,
    };
    let sq_norms: Vec<f64> = (0..n)
        .map(|i| (0..d).map(|j| s.x[j * n + i] * s.x[j * n + i]).sum())
        .collect();
    let mut it = 0;
    loop {
        let changed = assign(s, &centres, k, &sq_norms, &mut labels, &mut dist);
        if !changed || it >= lloyd {
            break;
        }
        it += 1;
        // Update: centre = mean of its members (an empty cluster keeps its centre).
        let mut sums = vec![0.0; k * d];
        let mut counts = vec![0usize; k];
        for (i, &l) in labels.iter().enumerate() {
            counts[l] += 1;
            for j in 0..d {
                sums[l * d + j] += s.x[j * n + i];
            }
        }
        for c in 0..k {
            if counts[c] > 0 {
                for j in 0..d {
                    centres[c * d + j] = sums[c * d + j] / counts[c] as f64;
                }
            }
        }
    }
    let mut resp = vec![0.0; n * k];
    for (i, &l) in labels.iter().enumerate() {
        resp[l * n + i] = 1.0;
    }
    (resp, dist)
}

/// k-means++ seeding (Arthur & Vassilvitskii): the first centre uniformly, each next one with
/// probability proportional to the squared distance to the nearest centre so far.
fn kmeans_plus_plus(s: &Samples, k: usize, rng: &mut (impl Rng + ?Sized)) -> Vec<f64> {
    let (n, d) = (s.n, s.d);
    let mut centres = vec![0.0; k * d];
    let first = rng.random_range(0..n);
    s.row_into(first, &mut centres[..d]);
    let mut d2 = vec![f64::INFINITY; n];
    for c in 1..k {
        let prev = &centres[(c - 1) * d..c * d];
        for (i, di) in d2.iter_mut().enumerate() {
            let e: f64 = (0..d)
                .map(|j| {
                    let t = s.x[j * n + i] - prev[j];
                    t * t
                })
                .sum();
            *di = di.min(e);
        }
        let total: f64 = d2.iter().sum();
        let pick = if total > 0.0 && total.is_finite() {
            let u = rng.random::<f64>() * total;
            let mut acc = 0.0;
            let mut pick = None;
            for (i, &v) in d2.iter().enumerate() {
                acc += v;
                if acc > u && v > 0.0 {
                    pick = Some(i);
                    break;
                }
            }
            // Rounding can leave `u` beyond the last partial sum: take the last candidate.
            pick.or_else(|| d2.iter().rposition(|&v| v > 0.0))
                .unwrap_or(0)
        } else {
            rng.random_range(0..n)
        };
        s.row_into(pick, &mut centres[c * d..(c + 1) * d]);
    }
    centres
}

/// Assigns every sample to its nearest centre (ties to the lower index); returns whether any
/// label changed and writes squared distances.
fn assign(
    s: &Samples,
    centres: &[f64],
    k: usize,
    sq_norms: &[f64],
    labels: &mut [usize],
    dist: &mut [f64],
) -> bool {
    let (n, d) = (s.n, s.d);
    // cross = X · Cᵀ (n × K); centres are row-major k × d, i.e. Cᵀ column-major d × k.
    let ct = MatRef::from_column_major_slice(centres, d, k);
    let mut cross = faer::Mat::<f64>::zeros(n, k);
    matmul(cross.as_mut(), Accum::Replace, s.view(), ct, 1.0, Par::Seq);
    let c_norms: Vec<f64> = centres
        .chunks_exact(d)
        .map(|c| c.iter().map(|v| v * v).sum())
        .collect();
    let mut changed = false;
    for i in 0..n {
        let mut best = (f64::INFINITY, 0);
        for (c, &cn) in c_norms.iter().enumerate() {
            let v = cn - 2.0 * cross[(i, c)];
            if v < best.0 {
                best = (v, c);
            }
        }
        if labels[i] != best.1 {
            labels[i] = best.1;
            changed = true;
        }
        dist[i] = (best.0 + sq_norms[i]).max(0.0);
    }
    changed
}
