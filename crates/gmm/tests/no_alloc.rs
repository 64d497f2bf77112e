//! GMR queries through a caller-owned [`GmrWorkspace`] allocate nothing once the workspace has
//! grown, and give the same bits as the allocating calls. The counting global allocator of this test
//! binary (`alloc_count`) counts the calling thread's allocations only.

use crate::alloc_count::allocations_in;
use kinedec_gmm::{CovarianceType, Gmm, GmrWorkspace};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A mixture of `k` components over 5 dimensions (diagonally dominant covariances).
fn mixture(k: usize) -> Gmm {
    let d = 5;
    let mut r = Xoshiro256PlusPlus::seed_from_u64(7);
    let means: Vec<f64> = (0..k * d).map(|_| r.random_range(-1.0..1.0)).collect();
    let mut covs = Vec::with_capacity(k * d * d);
    for _ in 0..k {
        for a in 0..d {
            for b in 0..d {
                covs.push(if a == b {
                    0.5
                } else {
                    0.05 * ((a + b) % 3) as f64
                });
            }
        }
    }
    Gmm::from_parts(
        CovarianceType::Full,
        d,
        vec![1.0 / k as f64; k],
        means,
        covs,
    )
    .expect("valid mixture")
}

#[test]
fn gmr_queries_through_a_workspace_allocate_nothing_and_match_the_allocating_calls() {
    let cond = mixture(6).condition(&[3, 0]).expect("condition");
    let (dx, dy) = (cond.input_dim(), cond.output_dim());
    let xs: Vec<[f64; 2]> = (0..50)
        .map(|i| [0.04 * i as f64 - 1.0, 0.5 - 0.02 * i as f64])
        .collect();
    let mut ws = GmrWorkspace::new();
    let (mut y, mut mean, mut jac) = (vec![0.0; dy], vec![0.0; dy], vec![0.0; dy * dx]);
    // The first queries grow the workspace.
    cond.predict_into(&mut ws, &xs[0], &mut y).expect("predict");
    cond.predict_with_jacobian_into(&mut ws, &xs[0], &mut mean, &mut jac)
        .expect("jacobian");
    let mut ys = Vec::with_capacity(xs.len() * dy);
    let mut jacs = Vec::with_capacity(xs.len() * dy * dx);
    let n = allocations_in(|| {
        for x in &xs {
            cond.predict_into(&mut ws, x, &mut y).expect("predict");
            ys.extend_from_slice(&y);
            cond.predict_with_jacobian_into(&mut ws, x, &mut mean, &mut jac)
                .expect("jacobian");
            jacs.extend_from_slice(&jac);
        }
    });
    assert_eq!(
        n,
        0,
        "{n} allocations in {} workspace queries",
        2 * xs.len()
    );
    // The allocating calls allocate (so the counter counts) and give the same bits.
    let mut via_vec = Vec::new();
    let n = allocations_in(|| via_vec = cond.predict(&xs[1]).expect("predict"));
    assert!(n >= 1, "the allocating prediction made {n} allocations");
    for (i, x) in xs.iter().enumerate() {
        assert_eq!(cond.predict(x).expect("predict"), ys[i * dy..(i + 1) * dy]);
        let (m, j) = cond.predict_with_jacobian(x).expect("jacobian");
        assert_eq!(m, ys[i * dy..(i + 1) * dy]);
        assert_eq!(j, jacs[i * dy * dx..(i + 1) * dy * dx]);
    }
}

#[test]
fn a_workspace_grown_on_a_small_mixture_serves_a_larger_one_and_wrong_buffers_are_errors() {
    let small = mixture(2).condition(&[1]).expect("condition");
    let large = mixture(9).condition(&[0, 2, 4]).expect("condition");
    let mut ws = GmrWorkspace::new();
    let mut y4 = [0.0; 4];
    small.predict_into(&mut ws, &[0.3], &mut y4).expect("small");
    assert_eq!(small.predict(&[0.3]).expect("small"), y4);
    let mut y2 = [0.0; 2];
    large
        .predict_into(&mut ws, &[0.1, -0.2, 0.4], &mut y2)
        .expect("large");
    assert_eq!(large.predict(&[0.1, -0.2, 0.4]).expect("large"), y2);
    // After the larger mixture the smaller one needs no growth.
    let n = allocations_in(|| small.predict_into(&mut ws, &[0.3], &mut y4).expect("small"));
    assert_eq!(n, 0);
    let e = small
        .predict_into(&mut ws, &[0.3], &mut y2)
        .expect_err("short output");
    assert!(e.to_string().contains("prediction output"), "{e}");
    let e = small
        .predict_into(&mut ws, &[0.3, 0.1], &mut y4)
        .expect_err("long input");
    assert!(e.to_string().contains('x'), "{e}");
}
