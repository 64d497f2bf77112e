//! The paper's GMM-experiment robot (§V-C), written out here so the gmm crate needs no robot
//! crate: 8 identical standard DH segments, α = 90°, a = 0.1 m, d = 0, joints in ±22.5°.
#![allow(dead_code)]

use rand::{Rng, RngExt};

/// Joints of the arm.
pub const N_JOINTS: usize = 8;
/// Dimension of one sample: 8 joints + 12 pose entries.
pub const DIM: usize = N_JOINTS + 12;
/// Joint range half-width, radians (22.5°).
pub const JOINT_LIMIT: f64 = std::f64::consts::PI / 8.0;
/// Link length, metres.
pub const LINK_A: f64 = 0.1;

/// The 12 pose entries (rotation row-major, then translation) of the arm at `q`:
/// the product of `Rz(θᵢ) Tx(a) Rx(90°)`.
pub fn fk12(q: &[f64]) -> [f64; 12] {
    // Running 3×4 transform, row-major rotation r and translation t.
    let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut t = [0.0; 3];
    for &th in q {
        let (s, c) = th.sin_cos();
        // A = [[c, 0, s, a c], [s, 0, -c, a s], [0, 1, 0, 0]] for α = 90°.
        let a = [[c, 0.0, s], [s, 0.0, -c], [0.0, 1.0, 0.0]];
        let at = [LINK_A * c, LINK_A * s, 0.0];
        let mut nr = [[0.0; 3]; 3];
        let mut nt = t;
        for i in 0..3 {
            for j in 0..3 {
                nr[i][j] = (0..3).map(|k| r[i][k] * a[k][j]).sum();
            }
            nt[i] += (0..3).map(|k| r[i][k] * at[k]).sum::<f64>();
        }
        r = nr;
        t = nt;
    }
    let mut out = [0.0; 12];
    for i in 0..3 {
        for j in 0..3 {
            out[3 * i + j] = r[i][j];
        }
        out[9 + i] = t[i];
    }
    out
}

/// `n` uniformly random samples `(q, pose12)`, `n × 20` row-major.
pub fn random_samples(n: usize, rng: &mut impl Rng) -> Vec<f64> {
    let mut out = Vec::with_capacity(n * DIM);
    for _ in 0..n {
        let q: Vec<f64> = (0..N_JOINTS)
            .map(|_| rng.random_range(-JOINT_LIMIT..=JOINT_LIMIT))
            .collect();
        out.extend_from_slice(&q);
        out.extend_from_slice(&fk12(&q));
    }
    out
}

/// Mean, std and 95 % quantile of the end-effector position error (metres) of GMR with the
/// joints as inputs, on `test` samples.
pub fn position_errors(gmm: &kinedec_gmm::Gmm, test: &[f64]) -> (f64, f64, f64) {
    let inputs: Vec<usize> = (0..N_JOINTS).collect();
    let c = gmm.condition(&inputs).expect("conditioning on the joints");
    let xs: Vec<f64> = test
        .chunks_exact(DIM)
        .flat_map(|r| r[..N_JOINTS].to_vec())
        .collect();
    let pred = c.predict_batch(&xs).expect("finite test inputs");
    let mut errs: Vec<f64> = test
        .chunks_exact(DIM)
        .zip(pred.chunks_exact(12))
        .map(|(r, p)| {
            (0..3)
                .map(|i| (r[N_JOINTS + 9 + i] - p[9 + i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let n = errs.len() as f64;
    let mean = errs.iter().sum::<f64>() / n;
    let std = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    errs.sort_by(f64::total_cmp);
    let q95 = errs[((0.95 * n).ceil() as usize)
        .saturating_sub(1)
        .min(errs.len() - 1)];
    (mean, std, q95)
}
