//! Criterion benchmarks of PSOM evaluation, plus a printed GEMM-rate comparison with faer.
//!
//! Run with `cargo bench -p kinedec-benches --bench psom`. Before the criterion groups, the bench prints the
//! multiply-add rate of [`Psom::eval_batch`] on a 5⁸-node, 12-output map at 1000 points and the
//! rate of faer's own matrix product on the same GEMM shape and on a square product, and the
//! ratio (target ≥ 0.5).

use criterion::{Criterion, criterion_group, criterion_main};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use kinedec_psom::{Axis, BatchWorkspace, Grid, Psom, Workspace};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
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

fn report() {
    let (q, dims, nq) = (5, 8, 1000);
    let psom = big_map(q, dims);
    let pts = points(nq, dims);
    let mut out = vec![0.0; nq * 12];
    let mut ws = BatchWorkspace::new();
    let k = psom.batch_split();
    let a: usize = psom.grid().shape()[..k].iter().product();
    let r = psom.weights().len() / a;
    // faer on the same GEMM shape (R × A times A × 1000) and on a square product, measured
    // interleaved with our evaluation so that both see the same machine load.
    let fa = Mat::<f64>::from_fn(r, a, |i, j| ((i * 7 + j * 3) % 11) as f64 * 0.1);
    let fb = Mat::<f64>::from_fn(a, nq, |i, j| ((i * 5 + j) % 13) as f64 * 0.1);
    let mut fc = Mat::<f64>::zeros(r, nq);
    let sq = 1536;
    let sa = Mat::<f64>::from_fn(sq, sq, |i, j| ((i * 7 + j * 3) % 11) as f64 * 0.1);
    let mut sc = Mat::<f64>::zeros(sq, sq);
    let (mut t, mut t_same, mut t_sq) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for _ in 0..7 {
        t = t.min(best_of(1, || {
            psom.eval_batch_with(&mut ws, &pts, &mut out).expect("eval")
        }));
        t_same = t_same.min(best_of(1, || {
            matmul(
                fc.as_mut(),
                Accum::Replace,
                fa.as_ref(),
                fb.as_ref(),
                1.0,
                Par::rayon(0),
            );
            black_box(&fc);
        }));
        t_sq = t_sq.min(best_of(1, || {
            matmul(
                sc.as_mut(),
                Accum::Replace,
                sa.as_ref(),
                sa.as_ref(),
                1.0,
                Par::rayon(0),
            );
            black_box(&sc);
        }));
    }
    let fma = (psom.weights().len() * nq) as f64;
    let rate = fma / t;
    let same = fma / t_same;
    let square = (sq * sq * sq) as f64 / t_sq;
    let faer_best = same.max(square);
    println!(
        "eval_batch 5^8 x 12 at {nq} points: {:.4} s, {:.2} GFMA/s (split k = {k}: {a} x {r})",
        t,
        rate * 1e-9
    );
    println!(
        "faer matmul: same shape {:.2} GFMA/s, square {sq}^3 {:.2} GFMA/s; ratio eval/faer = {:.2}",
        same * 1e-9,
        square * 1e-9,
        rate / faer_best
    );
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
        println!("  chunk {c}: {:.4} s", t);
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
    // jacobian_batch against eval_batch at the same points, and a split sweep.
    let mut vj = vec![0.0; nq * 12];
    let mut jj = vec![0.0; nq * 12 * dims];
    let mut jws = BatchWorkspace::new();
    let tb = best_of(3, || {
        psom.eval_batch_with(&mut ws, &pts, &mut out).expect("eval")
    });
    let tjb = best_of(3, || {
        psom.jacobian_batch_with(&mut jws, &pts, &mut vj, &mut jj)
            .expect("jac")
    });
    println!(
        "jacobian_batch 5^8 x 12 at {nq} points: {:.1} ms = {:.2}x eval_batch ({:.1} ms), split k = {}",
        tjb * 1e3,
        tjb / tb,
        tb * 1e3,
        psom.jacobian_batch_split()
    );
    for ks in 3..=5 {
        jws.set_split(Some(ks));
        let t = best_of(2, || {
            psom.jacobian_batch_with(&mut jws, &pts, &mut vj, &mut jj)
                .expect("jac")
        });
        println!("  jacobian_batch split k = {ks}: {:.1} ms", t * 1e3);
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
