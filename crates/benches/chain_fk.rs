//! Criterion benchmarks of general-chain FK (`cargo bench -p kinedec-benches --bench
//! chain_fk`): batch FK of 100 000 configurations of the 7-joint Panda and iiwa 14 URDF
//! chains (and, for comparison in the same run, the DH kernel on the Panda's DH table),
//! single FK calls and the geometric Jacobian. Both run on the one step kernel
//! (`kinedec_chain::batch`); the batch benchmarks are named after the instruction set it
//! picks (`KINEDEC_FK_SIMD=baseline|avx2|avx512` forces one).

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kinedec_chain::SerialChain;
use kinedec_chain::batch::SimdPath;
use kinedec_dh::presets;
use kinedec_lie::Se3;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn robot(file: &str, base: &str, tip: &str) -> SerialChain {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(file);
    SerialChain::from_urdf_file(path, Some(base), Some(tip)).unwrap_or_else(|e| panic!("{e}"))
}

fn configurations(chain: &SerialChain, count: usize) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    (0..count)
        .flat_map(|_| {
            chain
                .random_configuration(&mut rng)
                .unwrap_or_else(|e| panic!("bench chain has limits: {e}"))
        })
        .collect()
}

fn bench_chain(c: &mut Criterion) {
    let panda = robot("panda.urdf", "panda_link0", "panda_link8");
    let iiwa = robot("iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee");
    let panda_dh = presets::panda();

    let count = 100_000;
    let path = SimdPath::selected().name();
    let mut group = c.benchmark_group("chain_fk_batch");
    group.throughput(Throughput::Elements(count as u64));
    for (label, chain) in [("panda_urdf_7dof", &panda), ("iiwa14_urdf_7dof", &iiwa)] {
        let qs = configurations(chain, count);
        let mut out = vec![Se3::identity(); count];
        group.bench_function(format!("{label}/100k/{path}"), |b| {
            b.iter(|| chain.fk_batch(black_box(&qs), &mut out))
        });
    }
    let qs = configurations(&panda, count);
    let mut out = vec![Se3::identity(); count];
    group.bench_function(format!("panda_dh_kernel_7dof/100k/{path}"), |b| {
        b.iter(|| panda_dh.fk_batch(black_box(&qs), &mut out))
    });
    group.finish();

    let mut group = c.benchmark_group("chain_single");
    let q = configurations(&panda, 1);
    group.throughput(Throughput::Elements(1));
    group.bench_function("panda_urdf_fk", |b| b.iter(|| panda.fk(black_box(&q))));
    group.bench_function("panda_urdf_jacobian", |b| {
        b.iter(|| panda.jacobian(black_box(&q)))
    });
    group.finish();
}

criterion_group!(benches, bench_chain);
criterion_main!(benches);
