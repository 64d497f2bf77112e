//! Criterion benchmarks of PSOM evaluation, plus a printed GEMM-rate comparison with faer.
//!
//! Run with `cargo bench -p kinedec-benches --bench psom`. Before the criterion groups, the bench
//! prints, measured interleaved so that all see the same machine load: the multiply-add rate of
//! [`Psom::eval_batch`] on a 5⁸-node, 12-output map at 1000 points; faer's own product on the
//! same GEMM shape as one `Par::rayon` call and split by queries into one sequential product per
//! thread (what `eval_batch` does); the same rates single-threaded from the thread's CPU time
//! (steady under load, Linux only), as fractions of the machine's FMA peak; and
//! `jacobian_batch` against `eval_batch`, by wall time and by single-thread CPU time.

use criterion::{Criterion, criterion_group, criterion_main};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use kinedec_psom::{Axis, BatchWorkspace, Grid, Psom, Workspace};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use std::hint::black_box;
use std::time::Instant;

fn big_map(q: usize, dims: usize) -> Psom {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let grid = Grid::uniform(dims, Axis::equidistant(-0.8, 0.8, q)).expect("valid grid");
    let vals: Vec<f64> = (0..grid.len() * 12)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    Psom::from_values(grid, 12, vals).expect("valid map")
}

fn points(n: usize, dims: usize) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    (0..n * dims).map(|_| rng.random_range(-0.8..0.8)).collect()
}

/// Best wall time of `reps` runs of `f`, seconds.
fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// CPU time of the calling thread, seconds (Linux `schedstat`; `None` elsewhere).
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(s.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// Least thread CPU time of `reps` runs of `f` on the calling thread, seconds.
fn best_cpu(reps: usize, mut f: impl FnMut()) -> Option<f64> {
    f();
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t0 = thread_cpu()?;
        f();
        best = best.min(thread_cpu()? - t0);
    }
    Some(best)
}

/// The machine's f64 multiply-add peak per core, FMA/s, with the clock from `/proc/cpuinfo`
/// and two FMA units per core (Skylake-SP and later Xeons; an assumption, stated when printed).
fn fma_peak_per_core() -> Option<(f64, usize)> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let mhz: f64 = info
        .lines()
        .find(|l| l.starts_with("cpu MHz"))?
        .split(':')
        .nth(1)?
        .trim()
        .parse()
        .ok()?;
    #[cfg(target_arch = "x86_64")]
    let lanes = if std::arch::is_x86_feature_detected!("avx512f") {
        8
    } else if std::arch::is_x86_feature_detected!("fma") {
        4
    } else {
        2
    };
    #[cfg(not(target_arch = "x86_64"))]
    let lanes = 2;
    Some((mhz * 1e6 * lanes as f64 * 2.0, lanes))
}

/// `dst = lhs · rhs` (column-major, `c` columns) with the columns split into one sequential
/// faer product per thread.
fn faer_by_queries(dst: &mut [f64], lhs: MatRef<'_, f64>, rhs: &[f64], c: usize) {
    let (r, a) = (lhs.nrows(), lhs.ncols());
    let per = c.div_ceil(rayon::current_num_threads().max(1));
    dst.par_chunks_mut(r * per)
        .zip(rhs.par_chunks(a * per))
        .for_each(|(dc, bc)| {
            let n = bc.len() / a;
            matmul(
                MatMut::from_column_major_slice_mut(dc, r, n),
                Accum::Replace,
                lhs,
                MatRef::from_column_major_slice(bc, a, n),
                1.0,
                Par::Seq,
            );
        });
}

fn report() {
    let (q, dims, nq) = (5, 8, 1000);
    let psom = big_map(q, dims);
    let pts = points(nq, dims);
    let mut out = vec![0.0; nq * 12];
    let mut ws = BatchWorkspace::new();
    let mut ws1 = BatchWorkspace::new();
    ws1.set_threads(1);
    let k = psom.batch_split();
    let a: usize = psom.grid().shape()[..k].iter().product();
    let r = psom.weights().len() / a;
    // faer on the same GEMM shape (R × A times A × 1000), measured interleaved with our
    // evaluation so that all see the same machine load.
    let fa = Mat::<f64>::from_fn(r, a, |i, j| ((i * 7 + j * 3) % 11) as f64 * 0.1);
    let fb: Vec<f64> = (0..a * nq).map(|i| (i % 13) as f64 * 0.1).collect();
    let fb_mat = MatRef::from_column_major_slice(&fb, a, nq);
    let mut fc = vec![0.0; r * nq];
    let (mut t, mut t_one, mut t_groups) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for _ in 0..7 {
        t = t.min(best_of(1, || {
            psom.eval_batch_with(&mut ws, &pts, &mut out).expect("eval")
        }));
        t_one = t_one.min(best_of(1, || {
            matmul(
                MatMut::from_column_major_slice_mut(&mut fc, r, nq),
                Accum::Replace,
                fa.as_ref(),
                fb_mat,
                1.0,
                Par::rayon(0),
            );
            black_box(&fc);
        }));
        t_groups = t_groups.min(best_of(1, || {
            faer_by_queries(&mut fc, fa.as_ref(), &fb, nq);
            black_box(&fc);
        }));
    }
    let fma = (psom.weights().len() * nq) as f64;
    let g = |secs: f64| fma / secs * 1e-9;
    let threads = rayon::current_num_threads();
    let peak = fma_peak_per_core();
    let of_peak = |gfma: f64, cores: usize| match peak {
        Some((p, _)) => format!(
            " = {:.0} % of peak",
            100.0 * gfma * 1e9 / (p * cores as f64)
        ),
        None => String::new(),
    };
    let backend = BatchWorkspace::backend();
    println!(
        "eval_batch ({backend}) 5^8 x 12 at {nq} points, {threads} threads: {t:.4} s, {:.2} GFMA/s{} (split k = {k}: GEMM {r} x {a} x {nq})",
        g(t),
        of_peak(g(t), threads)
    );
    println!(
        "faer same shape: one Par::rayon product {:.2} GFMA/s, one sequential product per thread {:.2} GFMA/s; eval_batch / best = {:.2}",
        g(t_one),
        g(t_groups),
        t_one.min(t_groups) / t
    );
    // Single-threaded, from the thread's CPU time: the kernel's rate, steady under load.
    let cpu_eval = best_cpu(3, || {
        psom.eval_batch_with(&mut ws1, &pts, &mut out)
            .expect("eval")
    });
    let cpu_faer = best_cpu(3, || {
        matmul(
            MatMut::from_column_major_slice_mut(&mut fc, r, nq),
            Accum::Replace,
            fa.as_ref(),
            fb_mat,
            1.0,
            Par::Seq,
        );
        black_box(&fc);
    });
    // (OpenBLAS threads itself: the calling thread's CPU time would miss its workers.)
    let cpu_eval = cpu_eval.filter(|_| backend == "faer");
    if let (Some(ce), Some(cf), Some((p, lanes))) = (cpu_eval, cpu_faer, peak) {
        println!(
            "single thread (CPU time): eval_batch {:.2} GFMA/s{}, faer Par::Seq {:.2} GFMA/s{} (peak {:.1} GFMA/s per core: {lanes} f64 lanes x 2 FMA units, assumed, x clock)",
            g(ce),
            of_peak(g(ce), 1),
            g(cf),
            of_peak(g(cf), 1),
            p * 1e-9
        );
    }
    for kk in 4..=6 {
        ws.set_split(Some(kk));
        let t = best_of(3, || {
            psom.eval_batch_with(&mut ws, &pts, &mut out).expect("eval")
        });
        println!("  split k = {kk}: {:.4} s", t);
    }
    ws.set_split(None);
    for c in [128, 512, 1000] {
        ws.set_chunk(Some(c));
        let t = best_of(3, || {
            psom.eval_batch_with(&mut ws, &pts, &mut out).expect("eval")
        });
        println!("  rounds of at most {c}: {:.4} s", t);
    }
    ws.set_chunk(None);
    let mut sws = Workspace::new();
    let (mut v, mut j, mut h) = (
        vec![0.0; 12],
        vec![0.0; 12 * dims],
        vec![0.0; 12 * dims * dims],
    );
    let s = &pts[..dims];
    let te = best_of(10, || psom.eval_with(&mut sws, s, &mut v).expect("eval"));
    let tj = best_of(10, || {
        psom.jacobian_with(&mut sws, s, &mut v, &mut j)
            .expect("jac")
    });
    let th = best_of(10, || {
        psom.hessian_with(&mut sws, s, &mut v, &mut j, &mut h)
            .expect("hess")
    });
    // jacobian_batch against eval_batch at the same points (interleaved), and a split sweep.
    let mut vj = vec![0.0; nq * 12];
    let mut jj = vec![0.0; nq * 12 * dims];
    let mut jws = BatchWorkspace::new();
    let (mut tb, mut tjb) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        tb = tb.min(best_of(1, || {
            psom.eval_batch_with(&mut ws, &pts, &mut out).expect("eval")
        }));
        tjb = tjb.min(best_of(1, || {
            psom.jacobian_batch_with(&mut jws, &pts, &mut vj, &mut jj)
                .expect("jac")
        }));
    }
    println!(
        "jacobian_batch 5^8 x 12 at {nq} points: {:.1} ms = {:.2}x eval_batch ({:.1} ms), split k = {}",
        tjb * 1e3,
        tjb / tb,
        tb * 1e3,
        psom.jacobian_batch_split()
    );
    let mut jws1 = BatchWorkspace::new();
    jws1.set_threads(1);
    let cpu_jac = best_cpu(2, || {
        psom.jacobian_batch_with(&mut jws1, &pts, &mut vj, &mut jj)
            .expect("jac")
    });
    if let (Some(cj), Some(ce)) = (cpu_jac, cpu_eval) {
        println!(
            "  single thread (CPU time): jacobian_batch {:.1} ms = {:.2}x eval_batch ({:.1} ms)",
            cj * 1e3,
            cj / ce,
            ce * 1e3
        );
    }
    for ks in 3..=5 {
        jws.set_split(Some(ks));
        let t = best_of(2, || {
            psom.jacobian_batch_with(&mut jws, &pts, &mut vj, &mut jj)
                .expect("jac")
        });
        jws1.set_split(Some(ks));
        let cpu = best_cpu(1, || {
            psom.jacobian_batch_with(&mut jws1, &pts, &mut vj, &mut jj)
                .expect("jac")
        })
        .filter(|_| backend == "faer")
        .map_or(String::new(), |c| {
            format!(", single thread CPU {:.1} ms", c * 1e3)
        });
        println!("  jacobian_batch split k = {ks}: {:.1} ms{cpu}", t * 1e3);
    }
    println!(
        "single point 5^8 x 12: eval {:.2} ms, jacobian {:.2} ms ({:.2}x), hessian {:.2} ms ({:.2}x)",
        te * 1e3,
        tj * 1e3,
        tj / te,
        th * 1e3,
        th / te
    );
}

fn benches(c: &mut Criterion) {
    report();
    let psom = big_map(5, 8);
    let pts = points(1000, 8);
    let mut out = vec![0.0; 1000 * 12];
    let mut ws = BatchWorkspace::new();
    let mut g = c.benchmark_group("psom_5^8x12");
    g.sample_size(10);
    g.bench_function("eval_batch_1000", |b| {
        b.iter(|| psom.eval_batch_with(&mut ws, &pts, &mut out).expect("eval"))
    });
    let mut jws = BatchWorkspace::new();
    let mut vj = vec![0.0; 1000 * 12];
    let mut jj = vec![0.0; 1000 * 96];
    g.bench_function("jacobian_batch_1000", |b| {
        b.iter(|| {
            psom.jacobian_batch_with(&mut jws, &pts, &mut vj, &mut jj)
                .expect("jac")
        })
    });
    let mut sws = Workspace::new();
    let mut v = vec![0.0; 12];
    let mut j = vec![0.0; 96];
    g.bench_function("eval_single", |b| {
        b.iter(|| psom.eval_with(&mut sws, &pts[..8], &mut v).expect("eval"))
    });
    g.bench_function("jacobian_single", |b| {
        b.iter(|| {
            psom.jacobian_with(&mut sws, &pts[..8], &mut v, &mut j)
                .expect("jac")
        })
    });
    g.finish();
    let small = big_map(4, 4);
    let mut g = c.benchmark_group("psom_4^4x12");
    g.bench_function("eval_single", |b| {
        b.iter(|| small.eval_with(&mut sws, &pts[..4], &mut v).expect("eval"))
    });
    g.bench_function("jacobian_single", |b| {
        b.iter(|| {
            small
                .jacobian_with(&mut sws, &pts[..4], &mut v, &mut j[..48])
                .expect("jac")
        })
    });
    g.finish();
}

criterion_group!(psom, benches);
criterion_main!(psom);
