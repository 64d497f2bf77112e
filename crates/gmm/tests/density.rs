//! Densities: normalisation in several dimensions, posteriors, sampling, information criteria, serde.

use approx::assert_abs_diff_eq;
use kinedec_gmm::{CovarianceType, Gmm, GmmParams};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// A random SPD matrix with eigenvalues spread over two orders of magnitude.
fn random_spd(d: usize, rng: &mut Xoshiro256PlusPlus) -> DMatrix<f64> {
    let a = DMatrix::from_fn(d, d, |_, _| rng.random_range(-1.0..1.0));
    &a * a.transpose() + DMatrix::identity(d, d) * 0.05
}

/// The closed-form Gaussian log density.
fn gaussian_log_pdf(x: &DVector<f64>, mu: &DVector<f64>, cov: &DMatrix<f64>) -> f64 {
    let d = x.len() as f64;
    let diff = x - mu;
    let inv = cov.clone().try_inverse().expect("invertible");
    let maha = (diff.transpose() * inv * &diff)[(0, 0)];
    -0.5 * (d * (2.0 * std::f64::consts::PI).ln() + cov.determinant().ln() + maha)
}

#[test]
fn single_gaussian_density_matches_closed_form_in_d_1_3_20() {
    let mut r = rng(1);
    for d in [1usize, 3, 20] {
        let cov = random_spd(d, &mut r);
        let mu = DVector::from_fn(d, |_, _| r.random_range(-2.0..2.0));
        let cov_rows: Vec<f64> = (0..d * d).map(|e| cov[(e / d, e % d)]).collect();
        let g = Gmm::from_parts(
            CovarianceType::Full,
            d,
            vec![1.0],
            mu.as_slice().to_vec(),
            cov_rows,
        )
        .expect("model");
        let pts: Vec<f64> = (0..5 * d).map(|_| r.random_range(-3.0..3.0)).collect();
        let got = g.score_samples(&pts).expect("score");
        for (i, p) in pts.chunks_exact(d).enumerate() {
            let want = gaussian_log_pdf(&DVector::from_column_slice(p), &mu, &cov);
            assert_abs_diff_eq!(got[i], want, epsilon = 1e-9 * want.abs().max(1.0));
        }
    }
}

#[test]
fn diagonal_density_matches_closed_form() {
    let g = Gmm::from_parts(
        CovarianceType::Diagonal,
        3,
        vec![1.0],
        vec![1.0, -1.0, 0.5],
        vec![0.5, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.1],
    )
    .expect("model");
    let x: [f64; 3] = [0.3, 0.2, 0.1];
    let var = [0.5, 2.0, 0.1];
    let mu: [f64; 3] = [1.0, -1.0, 0.5];
    let want: f64 = (0..3)
        .map(|j| {
            -0.5 * ((2.0 * std::f64::consts::PI * var[j]).ln() + (x[j] - mu[j]).powi(2) / var[j])
        })
        .sum();
    assert_abs_diff_eq!(
        g.score_samples(&x).expect("score")[0],
        want,
        epsilon = 1e-12
    );
}

#[test]
fn one_dimensional_mixture_integrates_to_one() {
    let g = Gmm::from_parts(
        CovarianceType::Full,
        1,
        vec![0.2, 0.5, 0.3],
        vec![-3.0, 0.0, 4.0],
        vec![0.25, 1.0, 4.0],
    )
    .expect("model");
    // Trapezoid rule over ±20 (the tails beyond are < 1e-12).
    let (lo, hi, n) = (-20.0, 24.0, 200_001usize);
    let h = (hi - lo) / (n - 1) as f64;
    let xs: Vec<f64> = (0..n).map(|i| lo + i as f64 * h).collect();
    let l = g.score_samples(&xs).expect("score");
    let integral: f64 = l
        .iter()
        .enumerate()
        .map(|(i, v)| if i == 0 || i == n - 1 { 0.5 } else { 1.0 } * v.exp())
        .sum::<f64>()
        * h;
    assert_abs_diff_eq!(integral, 1.0, epsilon = 1e-8);
}

#[test]
fn posteriors_sum_to_one_and_labels_follow_clusters() {
    let g = Gmm::from_parts(
        CovarianceType::Full,
        2,
        vec![0.5, 0.5],
        vec![-5.0, 0.0, 5.0, 0.0],
        vec![1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0],
    )
    .expect("model");
    let pts = [-5.0, 0.1, 4.8, -0.3, 0.0, 0.0];
    let p = g.predict_proba(&pts).expect("proba");
    for row in p.chunks_exact(2) {
        assert_abs_diff_eq!(row[0] + row[1], 1.0, epsilon = 1e-12);
    }
    assert_abs_diff_eq!(p[4], 0.5, epsilon = 1e-12);
    assert_eq!(g.predict(&pts[..4]).expect("labels"), vec![0, 1]);
    // Far from everything the posterior stays finite (log-sum-exp, no 0/0).
    let far = g.predict_proba(&[1e4, 1e4]).expect("proba");
    assert!(far.iter().all(|v| v.is_finite()));
    assert_abs_diff_eq!(far[0] + far[1], 1.0, epsilon = 1e-12);
}

#[test]
fn samples_have_the_model_moments() {
    let mut r = rng(2);
    let cov = random_spd(3, &mut r);
    let cov_rows: Vec<f64> = (0..9).map(|e| cov[(e / 3, e % 3)]).collect();
    let g = Gmm::from_parts(
        CovarianceType::Full,
        3,
        vec![1.0],
        vec![1.0, 2.0, 3.0],
        cov_rows.clone(),
    )
    .expect("model");
    let n = 40_000;
    let s = g.sample(n, &mut r);
    let mean: Vec<f64> = (0..3)
        .map(|j| s.chunks_exact(3).map(|row| row[j]).sum::<f64>() / n as f64)
        .collect();
    for (j, m) in mean.iter().enumerate() {
        assert_abs_diff_eq!(
            *m,
            [1.0, 2.0, 3.0][j],
            epsilon = 0.05 * cov[(j, j)].sqrt().max(1.0)
        );
    }
    for a in 0..3 {
        for b in 0..3 {
            let c = s
                .chunks_exact(3)
                .map(|row| (row[a] - mean[a]) * (row[b] - mean[b]))
                .sum::<f64>()
                / n as f64;
            assert_abs_diff_eq!(
                c,
                cov_rows[a * 3 + b],
                epsilon = 0.05 * (cov[(a, a)] * cov[(b, b)]).sqrt()
            );
        }
    }
}

#[test]
fn bic_and_aic_follow_their_definitions() {
    let mut r = rng(3);
    let truth = Gmm::from_parts(
        CovarianceType::Full,
        1,
        vec![0.5, 0.5],
        vec![-4.0, 4.0],
        vec![1.0, 1.0],
    )
    .expect("model");
    let data = truth.sample(500, &mut r);
    let (g, _) = GmmParams::new(2).fit(&data, 1, &mut r).expect("fit");
    let ll: f64 = g.score_samples(&data).expect("score").iter().sum();
    let p = g.n_parameters() as f64;
    assert_eq!(g.n_parameters(), 2 + 1 + 2);
    assert_abs_diff_eq!(
        g.bic(&data).expect("bic"),
        -2.0 * ll + p * 500f64.ln(),
        epsilon = 1e-9
    );
    assert_abs_diff_eq!(
        g.aic(&data).expect("aic"),
        -2.0 * ll + 2.0 * p,
        epsilon = 1e-9
    );
    let (g1, _) = GmmParams::new(1).fit(&data, 1, &mut r).expect("fit");
    assert!(g.bic(&data).expect("bic") < g1.bic(&data).expect("bic"));
}

#[test]
fn json_round_trip_is_exact_and_validated() {
    let mut r = rng(4);
    let data: Vec<f64> = (0..600).map(|_| r.random_range(-1.0..1.0)).collect();
    let (g, _) = GmmParams::new(4).fit(&data, 3, &mut r).expect("fit");
    let back = Gmm::from_json(&g.to_json().expect("json")).expect("load");
    assert_eq!(back, g);
    assert_eq!(
        back.score_samples(&data).expect("s"),
        g.score_samples(&data).expect("s")
    );
    // Tampering is caught.
    let one = Gmm::from_parts(CovarianceType::Full, 1, vec![1.0], vec![0.0], vec![1.0]).expect("m");
    let good = one.to_json().expect("json");
    for (from, to) in [
        ("[[[1.0]]]", "[[[-1.0]]]"),
        ("\"weights\":[1.0]", "\"weights\":[0.7]"),
        ("\"dim\":1", "\"dim\":2"),
        ("kinedec-gmm", "other"),
    ] {
        assert!(good.contains(from), "{good}");
        let bad = good.replace(from, to);
        assert!(Gmm::from_json(&bad).is_err(), "accepted {bad}");
    }
    assert!(Gmm::from_json("{").is_err());
}
