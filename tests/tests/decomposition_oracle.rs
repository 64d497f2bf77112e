//! Accuracy oracle of the decomposition: the `q⁴+q⁴` decomposition of the paper's 8-DOF arm,
//! learned through the core with PSOM blocks, against an independent numpy implementation
//! (docs/THEORY.md §9), on 1000 seeded uniform test configurations.
//!
//! The independent mean position errors are 3⁴+3⁴ 47.8 mm, 4⁴+4⁴ 5.78 mm, 5⁴+5⁴ 0.330 mm and
//! 7⁴+7⁴ 0.0014 mm; ours must agree within 5 % (our test set is not theirs).

use kinedec_core::{Blocks, ErrorStats, LearnOptions, learn};
use kinedec_dh::{SimulatedRobot, presets};
use kinedec_learners::PsomSpec;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Mean position error (mm) of the `q⁴+q⁴` decomposition, and the movements it took.
fn decomposition_error_mm(q: usize) -> (f64, usize) {
    let arm = presets::paper_arm(8).expect("preset");
    let mut robot = SimulatedRobot::new(arm.clone());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let options = LearnOptions::new(Blocks::from_sizes(&[4, 4]).expect("split"));
    let model = learn(&mut robot, &[PsomSpec::equidistant(q)], &options, &mut rng).expect("learns");
    let mut test_rng = Xoshiro256PlusPlus::seed_from_u64(2026);
    let configs = arm
        .random_configurations(1000, &mut test_rng)
        .expect("bounded");
    let truth: Vec<_> = configs.iter().map(|c| arm.fk(c).expect("fk")).collect();
    let predicted = model.predict_batch(&configs).expect("predicts");
    let stats = ErrorStats::from_poses(&predicted, &truth).expect("stats");
    (stats.position_mean_mm(), model.samples())
}

#[test]
fn four_plus_four_decomposition_matches_the_independent_implementation() {
    // (q, independent mean error in mm, movements: 2q⁴ − 1 for odd q, 2q⁴ + 1 for even q)
    for (q, want_mm, want_samples) in [
        (3, 47.8, 161),
        (4, 5.78, 513),
        (5, 0.330, 1249),
        (7, 0.0014, 4801),
    ] {
        let (got, samples) = decomposition_error_mm(q);
        eprintln!("{q}⁴+{q}⁴: {got:.5} mm ({samples} movements)");
        assert_eq!(samples, want_samples, "{q}⁴+{q}⁴ movements");
        let rel = (got - want_mm).abs() / want_mm;
        assert!(
            rel <= 0.05,
            "{q}⁴+{q}⁴: {got:.5} mm, independent implementation {want_mm} mm ({:.1} % off)",
            100.0 * rel
        );
    }
}
