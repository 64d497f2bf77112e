//! Criterion bench group `latency`: one query on one thread, what a control loop pays, on the
//! model `kinedec learn` builds by default for the paper's 8-DOF arm (4 + 4 joints, one 5⁴ PSOM
//! per block, Gram–Schmidt, learned from exact observations) and on a GMM's regression.
//!
//! Run with `cargo bench -p kinedec-benches --bench latency`. Measured: `predict` (the composed
//! pose), `jacobian` (the pose and its 6 × 8 geometric Jacobian, eq. 12; also `jacobian_with`,
//! the allocation-free form into a caller-owned workspace), full-pose IK from a
//! start a few degrees away from a known solution (one start, per target; the solved share and
//! the mean iteration count are printed first), and one GMR query 8 → 12 on a K = 64 mixture
//! through the caller-owned workspace (the allocation-free path; `kinedec-gmm`'s tests count its
//! allocations). Targets: `predict` ≤ 1 µs, `jacobian` ≤ 3 µs, IK ≤ 100 µs per target.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use kinedec_core::{
    Blocks, Decomposed, IkOptions, JacobianWorkspace, LearnOptions, learn, seeded_rng, solve_ik,
    uniform_configs,
};
use kinedec_dh::{SimulatedRobot, presets};
use kinedec_gmm::{CovarianceType, GmmParams, GmrWorkspace};
use kinedec_learners::{AnyModel, AnySpec, PsomSpec};
use kinedec_lie::Se3;
use rand::RngExt;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

#[path = "../gmm/examples/paper_arm_data/mod.rs"]
mod gmm_arm;

/// How far (each joint, uniformly) the IK start lies from the known solution: 3°.
const START_OFFSET: f64 = 3.0 * std::f64::consts::PI / 180.0;

/// The default `kinedec learn` model of the paper's 8-DOF arm: blocks 4 + 4, 5 equidistant
/// nodes per joint, learned from exact observations.
fn paper_model() -> Decomposed<AnyModel> {
    let arm = presets::paper_arm(8).expect("preset");
    let options = LearnOptions::new(Blocks::from_sizes(&[4, 4]).expect("blocks"));
    let spec = [AnySpec::Psom(PsomSpec::equidistant(5))];
    let mut robot = SimulatedRobot::new(arm);
    learn(&mut robot, &spec, &options, &mut seeded_rng(0)).expect("learn")
}

/// IK cases: a target the model reaches exactly (its pose at a known solution) and a start
/// every joint of which is up to [`START_OFFSET`] away from that solution, inside the ranges.
fn ik_cases(model: &Decomposed<AnyModel>, count: usize) -> Vec<(Se3, Vec<f64>)> {
    let ranges = model.ranges().to_vec();
    // Solutions away from the limits, so that the offset start stays inside the ranges.
    let inner: Vec<(f64, f64)> = ranges
        .iter()
        .map(|&(lo, hi)| (lo + START_OFFSET, hi - START_OFFSET))
        .collect();
    let mut rng = seeded_rng(2);
    uniform_configs(&inner, count, &mut rng)
        .expect("configs")
        .into_iter()
        .map(|q| {
            let target = model.predict(&q).expect("pose");
            let start: Vec<f64> = q
                .iter()
                .map(|v| v + rng.random_range(-START_OFFSET..=START_OFFSET))
                .collect();
            (target, start)
        })
        .collect()
}

fn ik_options(start: &[f64]) -> IkOptions {
    let mut o = IkOptions::new();
    o.starts = 1;
    o.initial = Some(start.to_vec());
    o
}

fn latency(c: &mut Criterion) {
    let model = paper_model();
    let q = uniform_configs(model.ranges(), 1, &mut seeded_rng(1)).expect("configs")[0].clone();
    let mut g = c.benchmark_group("latency");
    g.bench_function("predict 4+4 5^4 (8 DOF)", |b| {
        b.iter(|| model.predict(black_box(&q)).expect("predict"))
    });
    g.bench_function("jacobian 6x8 4+4 5^4 (8 DOF)", |b| {
        b.iter(|| model.jacobian(black_box(&q)).expect("jacobian"))
    });
    let mut ws = JacobianWorkspace::new();
    let mut out = model.jacobian(&q).expect("jacobian");
    g.bench_function("jacobian_with 6x8 4+4 5^4 (8 DOF, workspace)", |b| {
        b.iter(|| {
            model
                .jacobian_with(&mut ws, black_box(&q), &mut out)
                .expect("jacobian");
            out.jacobian[(0, 0)]
        })
    });

    let cases = ik_cases(&model, 100);
    let (mut solved, mut iterations) = (0, 0);
    for (target, start) in &cases {
        let s = solve_ik(&model, target, &ik_options(start), &mut seeded_rng(3)).expect("ik");
        solved += usize::from(s.converged);
        iterations += s.iterations;
    }
    println!(
        "latency: IK from a start ±{:.0}° away: {solved} of {} targets solved ({:.1} %), {:.2} iterations per target",
        START_OFFSET.to_degrees(),
        cases.len(),
        100.0 * solved as f64 / cases.len() as f64,
        iterations as f64 / cases.len() as f64
    );
    let mut i = 0;
    g.bench_function("ik full pose, nearby start (per target)", |b| {
        b.iter(|| {
            i = (i + 1) % cases.len();
            let (target, start) = &cases[i];
            solve_ik(&model, target, &ik_options(start), &mut seeded_rng(3)).expect("ik")
        })
    });

    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let data = gmm_arm::random_samples(4096, &mut rng);
    let params = GmmParams::new(64)
        .covariance(CovarianceType::Full)
        .max_iter(20);
    let (gmm, _) = params
        .fit(
            &data,
            gmm_arm::DIM,
            &mut Xoshiro256PlusPlus::seed_from_u64(1),
        )
        .expect("fit");
    let cond = gmm
        .condition(&(0..8).collect::<Vec<_>>())
        .expect("condition");
    let x = [0.1, -0.2, 0.05, 0.3, -0.1, 0.0, 0.2, -0.3];
    let mut ws = GmrWorkspace::new();
    let mut y = [0.0; 12];
    g.bench_function("gmr predict k64 8 to 12 (workspace)", |b| {
        b.iter(|| {
            cond.predict_into(&mut ws, black_box(&x), &mut y)
                .expect("gmr");
            y[0]
        })
    });
    g.finish();
}

criterion_group!(benches, latency);
criterion_main!(benches);
