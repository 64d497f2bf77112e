//! Criterion benchmarks of the pose maths: composition, inverse, projections, exp/log,
//! Jacobians and dual quaternions (`cargo bench -p kinedec-benches --bench lie`).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kinedec_lie::{DualQuaternion, Projection, Se3, Vector3, Vector6, so3};

fn bench_lie(c: &mut Criterion) {
    let xi = Vector6::new(0.3, -0.7, 1.1, 0.2, -0.4, 0.9);
    let a = Se3::exp(&xi);
    let b = Se3::exp(&Vector6::new(-1.2, 0.1, 0.4, 1.0, 2.0, -0.5));
    let mut raw = a.to_vec12();
    for (i, v) in raw.iter_mut().enumerate() {
        *v += 1e-3 * (i as f64).sin();
    }
    let w = Vector3::new(0.3, -0.7, 1.1);
    let dq_a = DualQuaternion::from_se3(&a);
    let dq_b = DualQuaternion::from_se3(&b);

    let mut group = c.benchmark_group("lie");
    group.bench_function("compose", |bench| {
        bench.iter(|| black_box(&a) * black_box(&b))
    });
    group.bench_function("inverse", |bench| bench.iter(|| black_box(&a).inverse()));
    group.bench_function("from_vec12_gram_schmidt", |bench| {
        bench.iter(|| Se3::from_vec12(black_box(&raw), Projection::GramSchmidt))
    });
    let raw_m = kinedec_lie::Matrix3::from_row_slice(&raw[..9]);
    group.bench_function("gram_schmidt", |bench| {
        bench.iter(|| kinedec_lie::gram_schmidt(black_box(&raw_m)))
    });
    group.bench_function("from_vec12_polar", |bench| {
        bench.iter(|| Se3::from_vec12(black_box(&raw), Projection::Polar))
    });
    group.bench_function("so3_exp", |bench| bench.iter(|| so3::exp(black_box(&w))));
    group.bench_function("so3_log", |bench| {
        bench.iter(|| so3::log(black_box(a.rotation())))
    });
    group.bench_function("se3_exp", |bench| bench.iter(|| Se3::exp(black_box(&xi))));
    group.bench_function("se3_log", |bench| bench.iter(|| black_box(&a).log()));
    group.bench_function("se3_error_tangent", |bench| {
        bench.iter(|| black_box(&a).error_tangent(black_box(&b)))
    });
    group.bench_function("se3_right_jacobian_inverse", |bench| {
        bench.iter(|| Se3::right_jacobian_inverse(black_box(&xi)))
    });
    group.bench_function("dual_quaternion_compose", |bench| {
        bench.iter(|| black_box(&dq_a) * black_box(&dq_b))
    });
    group.finish();
}

criterion_group!(benches, bench_lie);
criterion_main!(benches);
