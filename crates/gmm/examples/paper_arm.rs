//! The paper's GMM experiment arm: GMR position accuracy (EM timing against scikit-learn is
//! `examples/em_bench.rs` with `examples/sklearn_compare.py`).
//!
//! `cargo run --release -p kinedec-gmm --example paper_arm -- gmr K1 K2 ...` fits on 4096
//! random samples and reports the GMR position error on 1000 random test configurations for
//! each `K`; `... -- grid` compares grid-arranged with random training data.

use std::time::Instant;

use kinedec_gmm::{CovarianceType, GmmParams};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

#[path = "paper_arm_data/mod.rs"]
mod common;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("gmr") => gmr(&args[1..]),
        Some("grid") => grid_vs_random(),
        _ => {
            eprintln!("usage: paper_arm grid | paper_arm gmr K...");
            std::process::exit(2);
        }
    }
}

/// Grid-arranged training data (4 nodes on joints 1–4, 2 nodes on joints 5–8, endpoints
/// included: 4⁴·2⁴ = 4096 samples) against 4096 random samples, same K.
fn grid_vs_random() -> Result<(), Box<dyn std::error::Error>> {
    let d = common::DIM;
    let lim = common::JOINT_LIMIT;
    let nodes = |q: usize, i: usize| -lim + 2.0 * lim * i as f64 / (q - 1) as f64;
    let mut grid = Vec::with_capacity(4096 * d);
    for idx in 0..4096usize {
        let mut rest = idx;
        let q: Vec<f64> = (0..8)
            .map(|j| {
                let m = if j < 4 { 4 } else { 2 };
                let i = rest % m;
                rest /= m;
                nodes(m, i)
            })
            .collect();
        grid.extend_from_slice(&q);
        grid.extend_from_slice(&common::fk12(&q));
    }
    let random = common::random_samples(4096, &mut Xoshiro256PlusPlus::seed_from_u64(2024));
    let test = common::random_samples(1000, &mut Xoshiro256PlusPlus::seed_from_u64(99));
    for k in [16usize, 64] {
        for (name, train) in [("grid 4^4*2^4", &grid), ("random", &random)] {
            let (gmm, _) = GmmParams::new(k).max_iter(300).tol(1e-4).fit(
                train,
                d,
                &mut Xoshiro256PlusPlus::seed_from_u64(1),
            )?;
            let (m, s, q) = common::position_errors(&gmm, &test);
            println!(
                "K={k:3} {name:>13}: mean {:.2} mm, std {:.2} mm, q95 {:.2} mm",
                m * 1e3,
                s * 1e3,
                q * 1e3
            );
        }
    }
    Ok(())
}

fn gmr(ks: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let d = common::DIM;
    let train = common::random_samples(4096, &mut Xoshiro256PlusPlus::seed_from_u64(2024));
    let test = common::random_samples(1000, &mut Xoshiro256PlusPlus::seed_from_u64(99));
    for k in ks {
        let k: usize = k.parse()?;
        let t = Instant::now();
        let (gmm, rep) = GmmParams::new(k)
            .covariance(CovarianceType::Full)
            .max_iter(300)
            .tol(1e-4)
            .fit(&train, d, &mut Xoshiro256PlusPlus::seed_from_u64(1))?;
        let secs = t.elapsed().as_secs_f64();
        let (m, s, q) = common::position_errors(&gmm, &test);
        let r = rep.best_restart();
        println!(
            "K={k:4}: mean {:.2} mm, std {:.2} mm, q95 {:.2} mm | {} iterations, converged {}, train mean log-lik {:.3}, {secs:.2} s",
            m * 1e3,
            s * 1e3,
            q * 1e3,
            r.iterations,
            r.converged,
            r.lower_bound
        );
    }
    Ok(())
}
