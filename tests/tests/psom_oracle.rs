//! Accuracy oracle: single PSOMs of the paper's 8-DOF arm against the numpy reference (docs/THEORY.md §9).
//!
//! 8 identical standard DH segments (α = 90°, a = 0.2 m, d = 0), joints uniform in ±45°; one PSOM
//! of the 12 pose entries on an equidistant grid, 1000 uniform random test configurations.
//! Reference mean position errors (independent numpy implementation): 3⁸ → 48.4 mm,
//! 4⁸ → 5.49 mm, 5⁸ → 0.330 mm; ours must agree within 5 % (our test set is not theirs).

use kinedec_psom::{Axis, Grid, Psom};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::FRAC_PI_4;

fn pose12(robot: &kinedec_dh::DhRobot, q: &[f64]) -> [f64; 12] {
    robot.fk(q).expect("finite joints").to_vec12()
}

/// Mean end-effector position error (mm) of a `q⁸` single PSOM.
fn mean_position_error_mm(q: usize) -> f64 {
    let robot = kinedec_dh::presets::paper_arm(8).expect("preset");
    let grid = Grid::uniform(8, Axis::equidistant(-FRAC_PI_4, FRAC_PI_4, q)).expect("grid");
    let psom = Psom::from_fn(grid, 12, |node, out| {
        out.copy_from_slice(&pose12(&robot, node))
    })
    .expect("map");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let n = 1000;
    let tests: Vec<f64> = (0..n * 8)
        .map(|_| rng.random_range(-FRAC_PI_4..FRAC_PI_4))
        .collect();
    let mut pred = vec![0.0; n * 12];
    psom.eval_batch(&tests, &mut pred).expect("batch eval");
    let total: f64 = tests
        .chunks(8)
        .zip(pred.chunks(12))
        .map(|(q, p)| {
            let t = pose12(&robot, q);
            ((p[9] - t[9]).powi(2) + (p[10] - t[10]).powi(2) + (p[11] - t[11]).powi(2)).sqrt()
        })
        .sum();
    1000.0 * total / n as f64
}

/// Asserts that the `q⁸` map's mean error is within 5 % of the independent `want_mm`.
fn check(q: usize, want_mm: f64) {
    let e = mean_position_error_mm(q);
    eprintln!("single {q}^8 PSOM: mean position error {e:.4} mm (reference {want_mm} mm)");
    let rel = (e - want_mm).abs() / want_mm;
    assert!(
        rel <= 0.05,
        "{q}^8 mean position error {e:.4} mm, reference {want_mm} mm ({:.1} % off)",
        100.0 * rel
    );
}

#[test]
fn single_psom_3_pow_8_matches_the_reference_precision() {
    check(3, 48.4);
}

#[test]
fn single_psom_4_pow_8_matches_the_reference_precision() {
    check(4, 5.49);
}

#[test]
fn single_psom_5_pow_8_matches_the_reference_precision() {
    check(5, 0.330);
}
