//! Criterion benches of the free-observation fit with Fourier blocks on a UR10 (6 blocks of one
//! joint, order 1): batch prediction of 10⁶ configurations, and the fit from the data alone of
//! 2080 positions-only samples (the size of the real UR10 campaign's training split), simulated
//! here with 0.3 mm noise so the bench needs no data file.
//!
//! Run with `cargo bench -p kinedec-benches --bench free`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kinedec_core::{Blocks, FreeFitOptions, FreeObservations, fit_free_from_data, seeded_rng};
use kinedec_dh::presets;
use kinedec_learners::FourierSpec;
use kinedec_lie::Vector3;
use rand::RngExt;

fn bench(c: &mut Criterion) {
    let arm = presets::ur10();
    let mut rng = seeded_rng(1);
    let spans = [3.1, 3.1, 3.1, 6.5, 3.1, 6.5];
    let random = |rng: &mut kinedec_core::ProjectRng| -> Vec<f64> {
        spans.iter().map(|&s| rng.random_range(-s..s)).collect()
    };
    let noise = |rng: &mut kinedec_core::ProjectRng| {
        // Sum of 12 uniforms: near-Gaussian, unit variance.
        let mut g = || (0..12).map(|_| rng.random_range(0.0..1.0)).sum::<f64>() - 6.0;
        3e-4 * Vector3::new(g(), g(), g())
    };
    let joints: Vec<Vec<f64>> = (0..2080).map(|_| random(&mut rng)).collect();
    let points = joints
        .iter()
        .map(|q| vec![arm.fk(q).expect("fk").translation() + noise(&mut rng)])
        .collect();
    let data = FreeObservations::positions(joints, points).expect("data");
    let blocks = Blocks::from_sizes(&[1; 6]).expect("blocks");
    let template = FourierSpec::decomposed(&[FourierSpec::new(1)], &blocks, &data.joint_spans())
        .expect("template");
    let mut group = c.benchmark_group("free");
    group.sample_size(10);
    group.bench_function("fit_free_from_data ur10 2080 positions", |b| {
        b.iter(|| {
            let mut model = template.clone();
            fit_free_from_data(
                &mut model,
                black_box(&data),
                &FreeFitOptions::default(),
                &mut seeded_rng(2),
            )
            .expect("fit")
        })
    });
    let mut model = template.clone();
    fit_free_from_data(
        &mut model,
        &data,
        &FreeFitOptions::default(),
        &mut seeded_rng(2),
    )
    .expect("fit");
    let qs: Vec<Vec<f64>> = (0..1_000_000).map(|_| random(&mut rng)).collect();
    group.bench_function("predict_positions_batch 10^6 (6 Fourier blocks)", |b| {
        b.iter(|| {
            model
                .predict_positions_batch(black_box(&qs))
                .expect("predict")
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
