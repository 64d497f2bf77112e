//! EM behaviour: parameter recovery, monotone lower bound, determinism, restarts, re-seeding.

use approx::assert_abs_diff_eq;
use kinedec_gmm::{CovarianceType, Gmm, GmmParams, InitMethod};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// The bits of a model's weights, means and covariances.
fn bits(g: &Gmm) -> Vec<u64> {
    g.weights()
        .iter()
        .chain(g.means())
        .chain(g.covariances())
        .map(|v| v.to_bits())
        .collect()
}

/// A known 3-component mixture in 2-D with distinct weights and correlated covariances.
fn truth() -> Gmm {
    Gmm::from_parts(
        CovarianceType::Full,
        2,
        vec![0.5, 0.3, 0.2],
        vec![0.0, 0.0, 6.0, 1.0, -2.0, 7.0],
        vec![
            1.0, 0.6, 0.6, 1.0, // component 0
            0.5, -0.2, -0.2, 0.8, // component 1
            2.0, 0.0, 0.0, 0.3, // component 2
        ],
    )
    .expect("valid mixture")
}

/// For each true component, the index of the fitted component with the nearest mean.
fn match_components(fit: &Gmm, truth: &Gmm) -> Vec<usize> {
    let d = truth.dim();
    (0..truth.n_components())
        .map(|t| {
            let mt = truth.mean(t).expect("component");
            (0..fit.n_components())
                .min_by(|&a, &b| {
                    let da: f64 = (0..d)
                        .map(|j| (fit.mean(a).expect("c")[j] - mt[j]).powi(2))
                        .sum();
                    let db: f64 = (0..d)
                        .map(|j| (fit.mean(b).expect("c")[j] - mt[j]).powi(2))
                        .sum();
                    da.total_cmp(&db)
                })
                .expect("components")
        })
        .collect()
}

#[test]
fn recovers_a_known_mixture() {
    let truth = truth();
    let data = truth.sample(6000, &mut rng(1));
    for init in [InitMethod::KMeansPlusPlus, InitMethod::RandomFromData] {
        let (fit, report) = GmmParams::new(3)
            .init(init)
            .n_init(3)
            .tol(1e-8)
            .max_iter(500)
            .fit(&data, 2, &mut rng(2))
            .expect("fit");
        assert!(report.best_restart().converged, "{init:?}: {report:?}");
        let m = match_components(&fit, &truth);
        let mut sorted = m.clone();
        sorted.sort_unstable();
        assert_eq!(
            sorted,
            vec![0, 1, 2],
            "{init:?}: one fitted component per true one"
        );
        for (t, &f) in m.iter().enumerate() {
            // Sampling error with ≥ 1200 samples per component is a few hundredths.
            assert_abs_diff_eq!(fit.weights()[f], truth.weights()[t], epsilon = 0.03);
            for j in 0..2 {
                assert_abs_diff_eq!(
                    fit.mean(f).expect("c")[j],
                    truth.mean(t).expect("c")[j],
                    epsilon = 0.1
                );
            }
            for e in 0..4 {
                assert_abs_diff_eq!(
                    fit.covariance(f).expect("c")[e],
                    truth.covariance(t).expect("c")[e],
                    epsilon = 0.15
                );
            }
        }
        // The fitted model explains the data at least as well as the truth (it is the MLE).
        assert!(fit.score(&data).expect("score") >= truth.score(&data).expect("score") - 1e-9);
    }
}

#[test]
fn lower_bound_never_decreases() {
    let truth = truth();
    let data = truth.sample(2000, &mut rng(3));
    for cov in [CovarianceType::Full, CovarianceType::Diagonal] {
        for seed in 0..3 {
            let (_, report) = GmmParams::new(6)
                .covariance(cov)
                .tol(0.0)
                .max_iter(60)
                .fit(&data, 2, &mut rng(seed))
                .expect("fit");
            let r = report.best_restart();
            assert_eq!(r.reseeded, 0);
            assert_eq!(r.iterations, 60);
            assert_eq!(r.history.len(), 61);
            for w in r.history.windows(2) {
                assert!(
                    w[1] >= w[0] - 1e-10 * w[0].abs(),
                    "{cov:?} seed {seed}: lower bound fell from {} to {}",
                    w[0],
                    w[1]
                );
            }
        }
    }
}

#[test]
fn same_seed_same_fit_bit_for_bit_on_any_thread_count() {
    let data = truth().sample(1500, &mut rng(4));
    let params = GmmParams::new(8).n_init(2).tol(0.0).max_iter(30);
    let fit_with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| params.fit(&data, 2, &mut rng(5)).expect("fit"))
    };
    let (a, ra) = fit_with(1);
    let (b, rb) = fit_with(2);
    let (c, rc) = fit_with(3);
    assert_eq!(a, b);
    assert_eq!(a, c);
    assert_eq!(ra, rb);
    assert_eq!(ra, rc);
    assert_eq!(bits(&a), bits(&b));
    // A different seed gives a different fit.
    let (other, _) = params.fit(&data, 2, &mut rng(6)).expect("fit");
    assert_ne!(bits(&a), bits(&other));
}

#[test]
fn every_restart_reinitialises_and_the_best_is_kept() {
    let data = truth().sample(1000, &mut rng(7));
    let (gmm, report) = GmmParams::new(5)
        .n_init(4)
        .max_iter(5)
        .fit(&data, 2, &mut rng(8))
        .expect("fit");
    assert_eq!(report.restarts.len(), 4);
    let starts: Vec<f64> = report.restarts.iter().map(|r| r.history[0]).collect();
    for i in 0..starts.len() {
        for j in 0..i {
            assert_ne!(
                starts[i], starts[j],
                "restarts {i} and {j} share an initialisation"
            );
        }
    }
    let best = report.best_restart().lower_bound;
    assert!(report.restarts.iter().all(|r| r.lower_bound <= best));
    assert_abs_diff_eq!(gmm.score(&data).expect("score"), best, epsilon = 1e-12);
}

#[test]
fn warm_start_from_initialize_equals_fit() {
    let data = truth().sample(800, &mut rng(9));
    let params = GmmParams::new(4).tol(0.0).max_iter(10);
    let init = params.initialize(&data, 2, &mut rng(10)).expect("init");
    let (warm, _) = params.fit_from(&data, &init).expect("warm");
    let (cold, _) = params.fit(&data, 2, &mut rng(10)).expect("cold");
    assert_eq!(warm, cold);
}

#[test]
fn empty_components_are_reseeded() {
    // Two distinct points only, three components: k-means++ must duplicate a centre, one
    // cluster comes out empty and is re-seeded.
    let data: Vec<f64> = (0..40)
        .flat_map(|i| if i % 2 == 0 { [0.0, 0.0] } else { [1.0, 1.0] })
        .collect();
    let (gmm, report) = GmmParams::new(3)
        .max_iter(3)
        .fit(&data, 2, &mut rng(11))
        .expect("fit");
    assert!(report.best_restart().reseeded >= 1, "{report:?}");
    assert!(gmm.weights().iter().all(|w| w.is_finite() && *w > 0.0));
    assert!(gmm.score(&data).expect("score").is_finite());
}

#[test]
fn diagonal_fit_keeps_covariances_diagonal() {
    let data = truth().sample(1000, &mut rng(12));
    let (gmm, _) = GmmParams::new(3)
        .covariance(CovarianceType::Diagonal)
        .fit(&data, 2, &mut rng(13))
        .expect("fit");
    for k in 0..3 {
        let c = gmm.covariance(k).expect("c");
        assert_eq!(c[1], 0.0);
        assert_eq!(c[2], 0.0);
        assert!(c[0] > 0.0 && c[3] > 0.0);
    }
    assert_eq!(gmm.n_parameters(), 3 * 2 + 2 + 3 * 2);
}

#[path = "../examples/paper_arm_data/mod.rs"]
mod paper_arm;

/// The stored per-iteration mean log-likelihoods of the EM kernels before they were tiled
/// (`tests/data/em_reference_history.json`, written by `examples/em_bench.rs` at the commit it
/// names): 2003 paper-arm samples (20-D; not a whole number of tiles or blocks), K = 24,
/// 40 iterations from the k-means++ start of seed 1.
#[test]
fn history_matches_the_untiled_kernels_within_1e_9() {
    let reference: serde_json::Value =
        serde_json::from_str(include_str!("data/em_reference_history.json")).expect("json");
    let n = reference["n"].as_u64().expect("n") as usize;
    let k = reference["k"].as_u64().expect("k") as usize;
    let iters = reference["iterations"].as_u64().expect("iterations") as usize;
    let data =
        paper_arm::random_samples(n, &mut rng(reference["data_seed"].as_u64().expect("seed")));
    for (cov, key) in [
        (CovarianceType::Full, "full"),
        (CovarianceType::Diagonal, "diagonal"),
    ] {
        let params = GmmParams::new(k)
            .covariance(cov)
            .reg_covar(reference["reg_covar"].as_f64().expect("reg"))
            .tol(0.0)
            .max_iter(iters);
        let seed = reference["init_seed"].as_u64().expect("seed");
        let init = params
            .initialize(&data, paper_arm::DIM, &mut rng(seed))
            .expect("init");
        let (_, report) = params.fit_from(&data, &init).expect("fit");
        let want: Vec<f64> = reference[key]
            .as_array()
            .expect("history")
            .iter()
            .map(|v| v.as_f64().expect("number"))
            .collect();
        assert_eq!(report.history.len(), want.len(), "{key}");
        for (i, (got, want)) in report.history.iter().zip(&want).enumerate() {
            let rel = ((got - want) / want).abs();
            assert!(
                rel <= 1e-9,
                "{key} iteration {i}: {got} against {want} (relative {rel:e})"
            );
        }
    }
}

#[test]
fn paper_arm_fit_is_bit_identical_on_any_thread_count() {
    let data = paper_arm::random_samples(2003, &mut rng(14));
    let params = GmmParams::new(24).tol(0.0).max_iter(4);
    let fit_with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| {
                params
                    .fit(&data, paper_arm::DIM, &mut rng(15))
                    .expect("fit")
            })
    };
    let (a, ra) = fit_with(1);
    for threads in [2, 3] {
        let (b, rb) = fit_with(threads);
        assert_eq!(ra, rb, "{threads} threads");
        assert_eq!(bits(&a), bits(&b), "{threads} threads");
    }
}

/// One M-step against the weighted moments written out directly, in an odd dimension (padded
/// kernel rows) with a sample count that leaves partial blocks and tiles.
#[test]
fn one_m_step_equals_the_weighted_moments() {
    let (n, d, k, reg) = (301, 5, 4, 1e-6);
    let truth = truth();
    // 5-D data: the 2-D mixture's samples and three functions of them.
    let data: Vec<f64> = truth
        .sample(n, &mut rng(16))
        .chunks_exact(2)
        .flat_map(|p| [p[0], p[1], p[0] * p[1], p[0].sin(), 0.3 * p[1] - p[0]])
        .collect();
    for cov in [CovarianceType::Full, CovarianceType::Diagonal] {
        let params = GmmParams::new(k)
            .covariance(cov)
            .reg_covar(reg)
            .tol(0.0)
            .max_iter(1);
        let init = params.initialize(&data, d, &mut rng(17)).expect("init");
        let (next, report) = params.fit_from(&data, &init).expect("fit");
        assert_eq!(report.reseeded, 0);
        let resp = init.predict_proba(&data).expect("resp");
        let nk: Vec<f64> = (0..k)
            .map(|c| (0..n).map(|i| resp[i * k + c]).sum::<f64>() + 10.0 * f64::EPSILON)
            .collect();
        let total: f64 = nk.iter().sum();
        for c in 0..k {
            assert_abs_diff_eq!(next.weights()[c], nk[c] / total, epsilon = 1e-13);
            let mean: Vec<f64> = (0..d)
                .map(|a| {
                    (0..n)
                        .map(|i| resp[i * k + c] * data[i * d + a])
                        .sum::<f64>()
                        / nk[c]
                })
                .collect();
            let got_mean = next.mean(c).expect("mean");
            for a in 0..d {
                assert_abs_diff_eq!(got_mean[a], mean[a], epsilon = 1e-12);
            }
            let got_cov = next.covariance(c).expect("cov");
            for a in 0..d {
                for b in 0..d {
                    let want = if cov == CovarianceType::Diagonal && a != b {
                        0.0
                    } else {
                        (0..n)
                            .map(|i| {
                                resp[i * k + c]
                                    * (data[i * d + a] - mean[a])
                                    * (data[i * d + b] - mean[b])
                            })
                            .sum::<f64>()
                            / nk[c]
                            + if a == b { reg } else { 0.0 }
                    };
                    assert_abs_diff_eq!(got_cov[a * d + b], want, epsilon = 1e-11);
                }
            }
        }
    }
}
