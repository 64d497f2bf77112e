//! docs/THEORY.md §11, joint refinement under noise: on the paper's 8-DOF arm observed with
//! σ = 1 mm per position coordinate and 0.1° per rotation-vector component, single-joint
//! trigonometric blocks learned with the per-sample prefix and least squares, then refined by
//! alternating least squares over every movement ([`kinedec_core::refine`]), are more precise on
//! the *true* robot than the same blocks without refinement, from the same movements.
//!
//! Measured (seeds 1, 2; 250 random movements per block, 2000 in all; 300 test configurations):
//! block-wise 0.526 / 0.461 mm, refined 0.235 / 0.250 mm: refinement halves the error.
//!
//! With Algorithm 2's fixed prefix instead, averaging 16 observations of the reference movement
//! on SE(3) (`LearnOptions::reference_observations`) lowers 4+4 trigonometric blocks from
//! 0.92 / 1.98 / 1.29 / 3.62 mm to 0.76 / 0.70 / 0.69 / 0.66 mm (seeds 1–4, 1200 movements per
//! block): one noisy reference observation no longer sets the floor.

use kinedec_core::{
    Blocks, Decomposed, LearnOptions, PrefixMode, RefineOptions, evaluate, learn, uniform_configs,
};
use kinedec_dh::{ObservationNoise, SimulatedRobot, presets};
use kinedec_learners::{PsomModel, PsomSamples, PsomSpec};
use kinedec_robot::Robot;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const NOISE: ObservationNoise = ObservationNoise {
    position_sigma: 1e-3,
    orientation_sigma: 0.1 * std::f64::consts::PI / 180.0,
};

/// Mean position error (m) on 300 seeded configurations, and the movements spent.
fn learn_and_score(refine: Option<RefineOptions>, seed: u64) -> (usize, f64) {
    let mut options = LearnOptions::new(Blocks::paper_rule(8, 8).expect("blocks"))
        .prefix_mode(PrefixMode::PerSample);
    if let Some(r) = refine {
        options = options.refine(r);
    }
    let spec = PsomSpec::trigonometric(3).least_squares(PsomSamples::Random(250));
    learn_noisy_and_score(&options, &spec, seed)
}

/// Learns the 8-DOF paper arm under tracker noise ([`NOISE`], stream `seed`) with `options` and
/// one `spec` for every block; the movements made and the mean position error (m) on 300
/// uniform configurations.
fn learn_noisy_and_score(options: &LearnOptions, spec: &PsomSpec, seed: u64) -> (usize, f64) {
    let robot = presets::paper_arm(8).expect("preset");
    let truth = robot.clone();
    let mut sim = SimulatedRobot::with_noise(robot, NOISE, seed).expect("noise");
    let limits = sim.limits();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let model: Decomposed<PsomModel> =
        learn(&mut sim, std::slice::from_ref(spec), options, &mut rng).expect("learn");
    let mut test_rng = Xoshiro256PlusPlus::seed_from_u64(99);
    let configs = uniform_configs(&limits, 300, &mut test_rng).expect("configs");
    let stats = evaluate(&model, |q| Ok(truth.fk(q).expect("finite")), &configs).expect("eval");
    (model.samples(), stats.position_mean)
}

#[test]
fn refinement_beats_block_wise_least_squares_from_the_same_movements() {
    let weight = NOISE.position_sigma / NOISE.orientation_sigma;
    for seed in [1, 2] {
        let (n0, plain) = learn_and_score(None, seed);
        let (n1, refined) = learn_and_score(Some(RefineOptions::new(5, weight)), seed);
        assert_eq!((n0, n1), (2000, 2000), "refinement makes no movement");
        let msg = format!(
            "seed {seed}: block-wise {:.3} mm, refined {:.3} mm",
            plain * 1e3,
            refined * 1e3
        );
        eprintln!("{msg}");
        assert!(refined < 0.7 * plain, "{msg}");
        // Below a third of one observation's mean position error (2√(2/π)·σ = 1.6 mm).
        assert!(refined < 0.3e-3, "{msg}");
    }
}

#[test]
fn refinement_of_a_noise_free_exact_model_stays_exact() {
    let robot = presets::paper_arm(8).expect("preset");
    let truth = robot.clone();
    let mut sim = SimulatedRobot::new(robot);
    let limits = sim.limits();
    let options = LearnOptions::new(Blocks::from_sizes(&[2, 2, 2, 2]).expect("blocks"))
        .refine(RefineOptions::new(2, 1.0));
    let spec = PsomSpec::trigonometric(3);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let model: Decomposed<PsomModel> =
        learn(&mut sim, std::slice::from_ref(&spec), &options, &mut rng).expect("learn");
    let mut test_rng = Xoshiro256PlusPlus::seed_from_u64(4);
    let configs = uniform_configs(&limits, 200, &mut test_rng).expect("configs");
    let stats = evaluate(&model, |q| Ok(truth.fk(q).expect("finite")), &configs).expect("eval");
    assert!(stats.position_max < 1e-9, "{} m", stats.position_max);
}

/// Mean position error (m) of trigonometric 4+4 blocks learned with Algorithm 2's fixed prefix
/// from 1200 random movements per block, the reference movement observed `k` times and
/// averaged on SE(3); and the movements made.
fn fixed_prefix_error(k: usize, seed: u64) -> (usize, f64) {
    let options =
        LearnOptions::new(Blocks::from_sizes(&[4, 4]).expect("blocks")).reference_observations(k);
    let spec = PsomSpec::trigonometric(3).least_squares(PsomSamples::Random(1200));
    learn_noisy_and_score(&options, &spec, seed)
}

#[test]
fn averaging_the_reference_observation_on_se3_lowers_the_fixed_prefix_floor() {
    // One noisy reference observation may happen to be good: compare means over seeds.
    let (mut one, mut sixteen) = (0.0, 0.0);
    for seed in 1..=4 {
        let (n1, e1) = fixed_prefix_error(1, seed);
        let (n16, e16) = fixed_prefix_error(16, seed);
        // 2 × 1200 random movements and one reference movement; 15 more observations of it.
        assert_eq!((n1, n16), (2401, 2416));
        eprintln!(
            "seed {seed}: 1 reference observation {:.3} mm, 16 averaged {:.3} mm",
            e1 * 1e3,
            e16 * 1e3
        );
        one += e1 / 4.0;
        sixteen += e16 / 4.0;
    }
    assert!(
        sixteen < 0.7 * one,
        "mean over seeds: 1 observation {:.3} mm, 16 averaged {:.3} mm",
        one * 1e3,
        sixteen * 1e3
    );
}

#[test]
fn zero_reference_observations_are_refused() {
    let mut sim = SimulatedRobot::new(presets::paper_arm(2).expect("preset"));
    let options =
        LearnOptions::new(Blocks::from_sizes(&[1, 1]).expect("blocks")).reference_observations(0);
    let spec = PsomSpec::trigonometric(3);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let r: kinedec_core::Result<Decomposed<PsomModel>> =
        learn(&mut sim, std::slice::from_ref(&spec), &options, &mut rng);
    assert!(r.is_err());
    assert_eq!(sim.movements(), 0, "refused before moving");
}
