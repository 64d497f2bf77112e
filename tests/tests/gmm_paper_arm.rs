//! GMM/GMR on the paper's GMM-experiment arm (`kinedec_dh::presets::paper_gmm_arm(8)`).

use kinedec_gmm::{CovarianceType, GmmParams, SelectionCriterion, select_components};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

#[path = "../../crates/gmm/examples/paper_arm_data/mod.rs"]
mod bench_arm;

#[test]
fn the_gmm_benchmark_arm_matches_kinedec_dh() {
    let arm = kinedec_dh::presets::paper_gmm_arm(8).expect("preset");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    for _ in 0..50 {
        let q: Vec<f64> = (0..8)
            .map(|_| rng.random_range(-bench_arm::JOINT_LIMIT..=bench_arm::JOINT_LIMIT))
            .collect();
        let want = arm.fk(&q).expect("fk").to_vec12();
        let got = bench_arm::fk12(&q);
        for i in 0..12 {
            assert!(
                (got[i] - want[i]).abs() < 1e-12,
                "entry {i}: {} vs {}",
                got[i],
                want[i]
            );
        }
    }
}

/// `n` random samples (8 joints uniform in the limits, then the 12 pose entries).
fn samples(n: usize, seed: u64) -> Vec<f64> {
    let arm = kinedec_dh::presets::paper_gmm_arm(8).expect("preset");
    let lim = 22.5f64.to_radians();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n * 20);
    for _ in 0..n {
        let q: Vec<f64> = (0..8).map(|_| rng.random_range(-lim..=lim)).collect();
        let pose = arm.fk(&q).expect("fk").to_vec12();
        out.extend_from_slice(&q);
        out.extend(pose.iter().copied());
    }
    out
}

/// Mean end-effector position error (metres) of GMR from the joints.
fn mean_position_error(gmm: &kinedec_gmm::Gmm, test: &[f64]) -> f64 {
    let c = gmm
        .condition(&(0..8).collect::<Vec<_>>())
        .expect("condition");
    let xs: Vec<f64> = test
        .chunks_exact(20)
        .flat_map(|r| r[..8].to_vec())
        .collect();
    let pred = c.predict_batch(&xs).expect("predict");
    let n = test.len() / 20;
    test.chunks_exact(20)
        .zip(pred.chunks_exact(12))
        .map(|(r, p)| {
            (0..3)
                .map(|i| (r[17 + i] - p[9 + i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum::<f64>()
        / n as f64
}

#[test]
fn gmr_learns_the_paper_arm_forward_kinematics() {
    // Sized for the test profile: 1500 random samples, 24 components, 40 iterations. The
    // full-size figure (4096 samples, K = 64: ≈ 10 mm) is in docs/BENCHMARKS.md.
    let train = samples(1500, 1);
    let test = samples(300, 2);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let (gmm, report) = GmmParams::new(24)
        .covariance(CovarianceType::Full)
        .max_iter(40)
        .fit(&train, 20, &mut rng)
        .expect("fit");
    let err = mean_position_error(&gmm, &test);
    // The arm reaches ~0.8 m; predicting the mean pose gives ~100 mm error.
    let (single, _) = GmmParams::new(1).fit(&train, 20, &mut rng).expect("fit");
    let err1 = mean_position_error(&single, &test);
    eprintln!(
        "paper arm GMR: K = 24 {:.2} mm, K = 1 {:.2} mm",
        err * 1e3,
        err1 * 1e3
    );
    assert!(err < 0.030, "24-component GMR error {:.1} mm", err * 1e3);
    assert!(
        err < 0.5 * err1,
        "K = 24: {:.1} mm, K = 1: {:.1} mm",
        err * 1e3,
        err1 * 1e3
    );
    assert!(report.best_restart().lower_bound.is_finite());
}

#[test]
fn validation_picks_more_components_for_more_data() {
    let val = samples(400, 5);
    let criterion = SelectionCriterion::ValidationRegression {
        inputs: (0..8).collect(),
    };
    let params = GmmParams::new(1).max_iter(30);
    let pick = |n: usize| {
        let train = samples(n, 6);
        select_components(
            &params,
            &train,
            Some(&val),
            20,
            &[2, 8, 32],
            &criterion,
            &mut Xoshiro256PlusPlus::seed_from_u64(7),
        )
        .expect("selection")
    };
    let small = pick(150);
    let large = pick(1500);
    eprintln!("selection: {:?} / {:?}", small.scores, large.scores);
    assert!(
        small.n_components < large.n_components,
        "150 samples chose {}, 1500 chose {} ({:?} / {:?})",
        small.n_components,
        large.n_components,
        small.scores,
        large.scores
    );
}
