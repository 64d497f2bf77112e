//! docs/THEORY.md §8: with the trigonometric basis, 3 nodes per revolute joint represent FK exactly.

use kinedec_psom::{Axis, Grid, Psom};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::FRAC_PI_4;

#[test]
fn trigonometric_3_pow_n_psom_is_exact_for_revolute_fk() {
    for n in [4, 8] {
        let robot = kinedec_dh::presets::paper_arm(n).expect("preset");
        let fk = |q: &[f64]| robot.fk(q).expect("finite").to_vec12();
        let grid = Grid::uniform(n, Axis::trigonometric(-FRAC_PI_4, FRAC_PI_4, 3)).expect("grid");
        let psom = Psom::from_fn(grid, 12, |s, o| o.copy_from_slice(&fk(s))).expect("map");
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let pts: Vec<f64> = (0..200 * n).map(|_| rng.random_range(-1.2..1.2)).collect();
        let mut pred = vec![0.0; 200 * 12];
        psom.eval_batch(&pts, &mut pred).expect("eval");
        let worst = pts
            .chunks(n)
            .zip(pred.chunks(12))
            .flat_map(|(q, p)| {
                let t = fk(q);
                (0..12).map(move |k| (p[k] - t[k]).abs())
            })
            .fold(0.0, f64::max);
        // Exact to rounding even outside the grid range (±1.2 rad vs ±π/4).
        assert!(worst < 1e-11, "{n} joints: worst entry error {worst:e}");
    }
}
