//! Criterion benchmarks of forward kinematics: single calls and the batch API on the paper's
//! 8-DOF arm and on a modified-DH arm (`cargo bench -p kinedec-benches --bench fk`).
//!
//! Batch FK runs on the instruction set `kinedec_chain::batch::SimdPath::selected` picks (the
//! best the CPU has); the batch benchmarks are named after it, so forced runs
//! (`KINEDEC_FK_SIMD=baseline|avx2|avx512`) keep separate results. One thread:
//! `RAYON_NUM_THREADS=1`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kinedec_chain::batch::SimdPath;
use kinedec_dh::{DhRobot, presets};
use kinedec_lie::Se3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn configurations(robot: &DhRobot, count: usize) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    robot
        .random_configurations(count, &mut rng)
        .unwrap_or_else(|e| panic!("bench robot has limits: {e}"))
        .concat()
}

fn bench_fk(c: &mut Criterion) {
    let arm = presets::paper_arm(8).unwrap_or_else(|e| panic!("{e}"));
    let panda = presets::panda();

    let mut group = c.benchmark_group("fk_single");
    let q = configurations(&arm, 1);
    group.throughput(Throughput::Elements(1));
    group.bench_function("paper_arm_8", |b| b.iter(|| arm.fk(black_box(&q))));
    group.finish();

    let count = 100_000;
    let mut group = c.benchmark_group("fk_batch");
    group.throughput(Throughput::Elements(count as u64));
    for (label, robot) in [("paper_arm_8", &arm), ("panda_modified", &panda)] {
        let qs = configurations(robot, count);
        let mut out = vec![Se3::identity(); count];
        let path = SimdPath::selected().name();
        group.bench_function(format!("{label}/100k/{path}"), |b| {
            b.iter(|| robot.fk_batch(black_box(&qs), &mut out))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_fk);
criterion_main!(benches);
