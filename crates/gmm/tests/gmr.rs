//! Gaussian mixture regression against closed forms, finite differences and numerical integration.

use approx::assert_abs_diff_eq;
use kinedec_gmm::{CovarianceType, Gmm};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

fn random_spd(d: usize, r: &mut Xoshiro256PlusPlus, scale: f64) -> DMatrix<f64> {
    let a = DMatrix::from_fn(d, d, |_, _| r.random_range(-1.0..1.0));
    (&a * a.transpose() + DMatrix::identity(d, d) * 0.2) * scale
}

fn rows(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows() * m.ncols())
        .map(|e| m[(e / m.ncols(), e % m.ncols())])
        .collect()
}

/// A random mixture with `k` overlapping components in `d` dimensions.
fn random_mixture(d: usize, k: usize, seed: u64) -> Gmm {
    let mut r = rng(seed);
    let w: Vec<f64> = (0..k).map(|_| r.random_range(0.5..1.5)).collect();
    let s: f64 = w.iter().sum();
    let means: Vec<f64> = (0..k * d).map(|_| r.random_range(-1.5..1.5)).collect();
    let covs: Vec<f64> = (0..k)
        .flat_map(|_| rows(&random_spd(d, &mut r, 0.3)))
        .collect();
    Gmm::from_parts(
        CovarianceType::Full,
        d,
        w.iter().map(|v| v / s).collect(),
        means,
        covs,
    )
    .expect("valid mixture")
}

#[test]
fn single_gaussian_gmr_is_the_linear_gaussian_conditional() {
    let mut r = rng(1);
    let d = 5;
    let cov = random_spd(d, &mut r, 1.0);
    let mu = DVector::from_fn(d, |_, _| r.random_range(-1.0..1.0));
    let g = Gmm::from_parts(
        CovarianceType::Full,
        d,
        vec![1.0],
        mu.as_slice().to_vec(),
        rows(&cov),
    )
    .expect("model");
    // Inputs out of order on purpose: x = (z₃, z₀).
    let given = [3usize, 0];
    let out = [1usize, 2, 4];
    let c = g.condition(&given).expect("condition");
    assert_eq!(c.inputs(), &given);
    assert_eq!(c.outputs(), &out);
    let pick =
        |a: &[usize], b: &[usize]| DMatrix::from_fn(a.len(), b.len(), |i, j| cov[(a[i], b[j])]);
    let sxx = pick(&given, &given);
    let syx = pick(&out, &given);
    let syy = pick(&out, &out);
    let a = &syx * sxx.clone().try_inverse().expect("invertible");
    let ccov = &syy - &a * syx.transpose();
    for _ in 0..5 {
        let x = DVector::from_fn(2, |_, _| r.random_range(-2.0..2.0));
        let mux = DVector::from_fn(2, |i, _| mu[given[i]]);
        let muy = DVector::from_fn(3, |i, _| mu[out[i]]);
        let want = &muy + &a * (&x - &mux);
        let (m, cv) = c.predict_with_cov(x.as_slice()).expect("predict");
        for i in 0..3 {
            assert_abs_diff_eq!(m[i], want[i], epsilon = 1e-12);
            for j in 0..3 {
                assert_abs_diff_eq!(cv[i * 3 + j], ccov[(i, j)], epsilon = 1e-12);
            }
        }
        let jac = c.jacobian(x.as_slice()).expect("jacobian");
        for i in 0..3 {
            for j in 0..2 {
                assert_abs_diff_eq!(jac[i * 2 + j], a[(i, j)], epsilon = 1e-12);
            }
        }
        let mix = c.mixture_at(x.as_slice()).expect("mixture");
        assert_eq!(mix.weights, vec![1.0]);
        assert_eq!(mix.means, m);
    }
}

#[test]
fn jacobian_matches_central_differences() {
    let g = random_mixture(5, 4, 2);
    let c = g.condition(&[4, 1]).expect("condition");
    let (dx, dy) = (c.input_dim(), c.output_dim());
    let mut r = rng(3);
    let h = 1e-5;
    for _ in 0..10 {
        let x: Vec<f64> = (0..dx).map(|_| r.random_range(-1.5..1.5)).collect();
        let (m0, jac) = c.predict_with_jacobian(&x).expect("jacobian");
        assert_eq!(m0, c.predict(&x).expect("predict"));
        for j in 0..dx {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[j] += h;
            xm[j] -= h;
            let (p, m) = (c.predict(&xp).expect("p"), c.predict(&xm).expect("m"));
            for i in 0..dy {
                let fd = (p[i] - m[i]) / (2.0 * h);
                assert_abs_diff_eq!(jac[i * dx + j], fd, epsilon = 1e-6 * (1.0 + fd.abs()));
            }
        }
    }
}

/// Mean and covariance of `p(y | x)` by brute-force integration of the joint density on a
/// grid, for a 3-D mixture conditioned on dimension 1 (so `y = (z₀, z₂)`).
#[test]
fn conditional_mean_and_covariance_match_numerical_integration() {
    let g = random_mixture(3, 3, 4);
    let c = g.condition(&[1]).expect("condition");
    let (lo, hi, n) = (-6.0, 6.0, 301usize);
    let h = (hi - lo) / (n - 1) as f64;
    for x in [-0.7, 0.0, 0.9] {
        let mut pts = Vec::with_capacity(n * n * 3);
        for a in 0..n {
            for b in 0..n {
                pts.extend_from_slice(&[lo + a as f64 * h, x, lo + b as f64 * h]);
            }
        }
        let dens: Vec<f64> = g
            .score_samples(&pts)
            .expect("score")
            .iter()
            .map(|l| l.exp())
            .collect();
        let mass: f64 = dens.iter().sum();
        let mut mean = [0.0; 2];
        for (p, w) in pts.chunks_exact(3).zip(&dens) {
            mean[0] += w * p[0] / mass;
            mean[1] += w * p[2] / mass;
        }
        let mut cov = [0.0; 4];
        for (p, w) in pts.chunks_exact(3).zip(&dens) {
            let e = [p[0] - mean[0], p[2] - mean[1]];
            for i in 0..2 {
                for j in 0..2 {
                    cov[i * 2 + j] += w * e[i] * e[j] / mass;
                }
            }
        }
        let (m, cv) = c.predict_with_cov(&[x]).expect("predict");
        // The grid rule on smooth, well-contained densities is accurate far below this.
        for i in 0..2 {
            assert_abs_diff_eq!(m[i], mean[i], epsilon = 1e-6);
        }
        for e in 0..4 {
            assert_abs_diff_eq!(cv[e], cov[e], epsilon = 1e-6);
        }
        // The conditional mixture reproduces the same moments.
        let mix = c.mixture_at(&[x]).expect("mixture");
        let s: f64 = mix.weights.iter().sum();
        assert_abs_diff_eq!(s, 1.0, epsilon = 1e-12);
        for i in 0..2 {
            let mi: f64 = mix
                .weights
                .iter()
                .zip(mix.means.chunks_exact(2))
                .map(|(w, mk)| w * mk[i])
                .sum();
            assert_abs_diff_eq!(mi, m[i], epsilon = 1e-12);
        }
    }
}

#[test]
fn batch_prediction_equals_single_predictions_exactly() {
    let g = random_mixture(6, 5, 5);
    let c = g.condition(&[0, 2, 5]).expect("condition");
    let mut r = rng(6);
    let xs: Vec<f64> = (0..3 * 700).map(|_| r.random_range(-2.0..2.0)).collect();
    let batch = c.predict_batch(&xs).expect("batch");
    let single: Vec<f64> = xs
        .chunks_exact(3)
        .flat_map(|x| c.predict(x).expect("single"))
        .collect();
    assert_eq!(batch, single);
    assert!(c.predict_batch(&xs[..5]).is_err());
    assert!(c.predict(&[0.0, 1.0]).is_err());
    assert!(c.predict(&[0.0, f64::NAN, 1.0]).is_err());
}

#[test]
fn far_inputs_give_finite_predictions() {
    let g = random_mixture(3, 4, 7);
    let c = g.condition(&[0]).expect("condition");
    for x in [-1e3, 1e3, 1e6] {
        let (m, cv) = c.predict_with_cov(&[x]).expect("predict");
        let j = c.jacobian(&[x]).expect("jacobian");
        assert!(
            m.iter().chain(&cv).chain(&j).all(|v| v.is_finite()),
            "x = {x}"
        );
    }
}
