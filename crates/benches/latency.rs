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
//!
//! Also measured: the machine's ceiling for this work ("ceiling: …"), the least any exact
//! evaluation of the two blocks must do — read each of their 2 × 7500 weights (120 KB, more
//! than L1, so from L2) once and multiply-add it with one basis value (`predict`'s first
//! contraction stage) or two (value and derivative: `jacobian`'s), in AVX-512 fused
//! multiply-adds where the CPU has them (pulp's runtime dispatch), nothing else.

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
    let spec = [AnySpec::from(PsomSpec::equidistant(5))];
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

/// Nodes on the slowest axis of a 5⁴ block, and the weights behind each of them (5³ · 12).
const ROWS: usize = 5;
const ROW_LEN: usize = 1500;

/// The ceiling kernel: `out[r·ROW_LEN + e] = Σᵢ bases[r][i] · block[i·ROW_LEN + e]` for each of
/// the two blocks in turn (the first contraction stage of a single-point evaluation, which reads
/// every weight once), register-blocked four vectors wide (then one vector, then single elements), fused
/// multiply-adds.
struct Stream<'a, const R: usize> {
    blocks: [&'a [f64]; 2],
    bases: [[f64; ROWS]; R],
    out: &'a mut [f64],
}

// Index loops over the parallel basis and accumulator arrays read better than zipped iterators.
#[allow(clippy::needless_range_loop)]
impl<const R: usize> pulp::WithSimd for Stream<'_, R> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> f64 {
        let width = 4 * S::F64_LANES;
        let mut check = 0.0;
        for block in self.blocks {
            let mut e = 0;
            while e + width <= ROW_LEN {
                let mut acc = [[simd.splat_f64s(0.0); 4]; R];
                for i in 0..ROWS {
                    let x = S::as_simd_f64s(&block[i * ROW_LEN + e..i * ROW_LEN + e + width]).0;
                    for r in 0..R {
                        let b = simd.splat_f64s(self.bases[r][i]);
                        for u in 0..4 {
                            acc[r][u] = simd.mul_add_f64s(b, x[u], acc[r][u]);
                        }
                    }
                }
                for r in 0..R {
                    let dst = &mut self.out[r * ROW_LEN + e..r * ROW_LEN + e + width];
                    S::as_mut_simd_f64s(dst).0.copy_from_slice(&acc[r]);
                }
                e += width;
            }
            while e + S::F64_LANES <= ROW_LEN {
                let mut acc = [simd.splat_f64s(0.0); R];
                for i in 0..ROWS {
                    let x = S::as_simd_f64s(&block[i * ROW_LEN + e..][..S::F64_LANES]).0[0];
                    for r in 0..R {
                        acc[r] = simd.mul_add_f64s(simd.splat_f64s(self.bases[r][i]), x, acc[r]);
                    }
                }
                for r in 0..R {
                    S::as_mut_simd_f64s(&mut self.out[r * ROW_LEN + e..][..S::F64_LANES]).0[0] =
                        acc[r];
                }
                e += S::F64_LANES;
            }
            for e in e..ROW_LEN {
                for r in 0..R {
                    let mut v = 0.0;
                    for i in 0..ROWS {
                        v = self.bases[r][i].mul_add(block[i * ROW_LEN + e], v);
                    }
                    self.out[r * ROW_LEN + e] = v;
                }
            }
            check += self.out[0] + self.out[R * ROW_LEN - 1];
        }
        check
    }
}

/// The ceiling benches: two separate 60 KB weight blocks, like the model's two PSOMs.
fn ceiling(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    let mut rng = seeded_rng(4);
    let blocks: Vec<Vec<f64>> = (0..2)
        .map(|_| {
            (0..ROWS * ROW_LEN)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect()
        })
        .collect();
    let basis: [f64; ROWS] = std::array::from_fn(|i| 0.1 * (i as f64 + 1.0));
    let mut out = vec![0.0; 2 * ROW_LEN];
    let arch = pulp::Arch::new();
    g.bench_function(
        "ceiling: stream 120 KB with FMA, 1 basis (predict floor)",
        |b| {
            b.iter(|| {
                arch.dispatch(Stream::<1> {
                    blocks: [&blocks[0], &blocks[1]],
                    bases: [black_box(basis)],
                    out: &mut out,
                })
            })
        },
    );
    g.bench_function(
        "ceiling: stream 120 KB with FMA, 2 bases (jacobian floor)",
        |b| {
            b.iter(|| {
                arch.dispatch(Stream::<2> {
                    blocks: [&blocks[0], &blocks[1]],
                    bases: [black_box(basis), black_box(basis)],
                    out: &mut out,
                })
            })
        },
    );
}

fn latency(c: &mut Criterion) {
    let model = paper_model();
    let q = uniform_configs(model.ranges(), 1, &mut seeded_rng(1)).expect("configs")[0].clone();
    let mut g = c.benchmark_group("latency");
    ceiling(&mut g);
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
