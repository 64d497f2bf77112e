//! Criterion benches of the composed model on the paper's 8-DOF arm (5⁴ + 5⁴ PSOM): learning,
//! prediction, batch prediction, the Jacobian of eq. 12, and IK.
//!
//! Run with `cargo bench -p kinedec-benches --bench decomposition`. All benchmarks live in
//! `kinedec-benches`, a package with no tests, so `cargo test` never builds criterion; this one
//! also needs a learner (`kinedec-learners`) and a robot model (`kinedec-dh`), which
//! `kinedec-core` may not depend on, not even for development.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kinedec_core::{
    Blocks, IkOptions, LearnOptions, OutputProjection, learn, seeded_rng, solve_ik, uniform_configs,
};
use kinedec_dh::{SimulatedRobot, presets};
use kinedec_learners::PsomSpec;

fn bench(c: &mut Criterion) {
    let arm = presets::paper_arm(8).expect("preset");
    let options = LearnOptions::new(Blocks::from_sizes(&[4, 4]).expect("blocks"));
    let spec = [PsomSpec::equidistant(5)];
    c.bench_function("learn 5^4+5^4 (8 DOF)", |b| {
        b.iter(|| {
            let mut robot = SimulatedRobot::new(arm.clone());
            learn(&mut robot, &spec, &options, &mut seeded_rng(0)).expect("learn")
        })
    });
    let mut robot = SimulatedRobot::new(arm.clone());
    let mut model = learn(&mut robot, &spec, &options, &mut seeded_rng(0)).expect("learn");
    let qs = uniform_configs(&arm.limits(), 1000, &mut seeded_rng(1)).expect("configs");
    let q = qs[0].clone();
    c.bench_function("predict (gram-schmidt)", |b| {
        b.iter(|| model.predict(black_box(&q)).expect("predict"))
    });
    c.bench_function("predict_batch 1000", |b| {
        b.iter(|| model.predict_batch(black_box(&qs)).expect("predict"))
    });
    c.bench_function("jacobian 6x8", |b| {
        b.iter(|| model.jacobian(black_box(&q)).expect("jacobian"))
    });
    let targets: Vec<_> = uniform_configs(&arm.limits(), 20, &mut seeded_rng(2))
        .expect("configs")
        .iter()
        .map(|q| {
            arm.fk(&[
                q[0] * 0.8,
                q[1] * 0.8,
                q[2] * 0.8,
                q[3] * 0.8,
                q[4] * 0.8,
                q[5] * 0.8,
                q[6] * 0.8,
                q[7] * 0.8,
            ])
            .expect("fk")
        })
        .collect();
    let ik = IkOptions::new();
    let mut i = 0;
    c.bench_function("ik full pose (per target)", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            solve_ik(&model, &targets[i], &ik, &mut seeded_rng(i as u64)).expect("ik")
        })
    });
    model.set_projection(OutputProjection::None);
    c.bench_function("predict (no projection)", |b| {
        b.iter(|| model.predict_raw(black_box(&q)).expect("predict"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
