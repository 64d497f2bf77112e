//! Criterion benchmarks of EM on the paper's GMM experiment (4096 × 20, K = 64, full, 100 iterations).

use criterion::{Criterion, criterion_group, criterion_main};
use kinedec_gmm::{CovarianceType, GmmParams};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

#[path = "../gmm/examples/paper_arm_data/mod.rs"]
mod common;

fn paper_em(c: &mut Criterion) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let data = common::random_samples(4096, &mut rng);
    let params = GmmParams::new(64)
        .covariance(CovarianceType::Full)
        .tol(0.0)
        .max_iter(100);
    let init = params
        .initialize(
            &data,
            common::DIM,
            &mut Xoshiro256PlusPlus::seed_from_u64(1),
        )
        .expect("init");
    let mut g = c.benchmark_group("gmm_paper_arm");
    g.sample_size(10);
    g.bench_function("em_100_iter_from_init_4096x20_k64_full", |b| {
        b.iter(|| params.fit_from(&data, &init).expect("fit"))
    });
    g.bench_function("fit_kmeanspp_100_iter_4096x20_k64_full", |b| {
        b.iter(|| {
            params
                .fit(
                    &data,
                    common::DIM,
                    &mut Xoshiro256PlusPlus::seed_from_u64(1),
                )
                .expect("fit")
        })
    });
    g.finish();
    let one_iter = params.clone().max_iter(1);
    let mut g = c.benchmark_group("gmm_paper_arm_parts");
    g.bench_function("em_1_iter_4096x20_k64_full", |b| {
        b.iter(|| one_iter.fit_from(&data, &init).expect("fit"))
    });
    let (gmm, _) = params.fit_from(&data, &init).expect("fit");
    let cond = gmm.condition(&(0..8).collect::<Vec<_>>()).expect("cond");
    let x = [0.1, -0.2, 0.05, 0.3, -0.1, 0.0, 0.2, -0.3];
    g.bench_function("gmr_predict_k64_8_to_12", |b| {
        b.iter(|| cond.predict(std::hint::black_box(&x)).expect("p"))
    });
    g.bench_function("gmr_predict_with_jacobian_k64_8_to_12", |b| {
        b.iter(|| {
            cond.predict_with_jacobian(std::hint::black_box(&x))
                .expect("p")
        })
    });
    g.finish();
}

criterion_group!(benches, paper_em);
criterion_main!(benches);
