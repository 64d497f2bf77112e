//! docs/THEORY.md §8, noisy observations: on the paper's 8-DOF arm observed with Gaussian noise (σ = 1 mm
//! per position coordinate, 0.001 rad per rotation-vector component), PSOM decompositions fitted
//! by least squares from more movements than nodes are more precise — measured against the
//! *true* robot on 300 seeded configurations — than the paper's one-sample-per-node
//! interpolation, and the exact trigonometric basis fitted by least squares gets near (with the
//! per-sample prefix, below) the error of a single observation.
//!
//! Measured (this file's seeds 1–3, mean position error):
//! * 4⁴+4⁴, Algorithm 1+2: interpolation 5.54 / 6.05 / 6.26 mm (513 movements; 5.50 mm without
//!   noise: the grid's approximation error dominates 1 mm noise), least squares from 1024
//!   random movements per block 4.53 / 4.58 / 3.87 mm (2049 movements). Least squares wins
//!   mostly as the better L² approximation of FK, plus the averaged noise.
//! * 3⁴+3⁴ trigonometric (exact FK), per-sample prefix: interpolation 1.60 / 1.60 / 1.50 mm
//!   (162), least squares from 16×81 movements per block 0.62 / 0.58 / 0.60 mm, 0.03°. A single
//!   noisy observation is off by 1.60 mm and 0.09° on average (`2√(2/π)·σ`).
//! * With Algorithm 2's fixed prefix the one noisy reference movement `K(ζ̂, µ̃)` enters every
//!   block-2 target, so least squares stays near that floor (1.22 / 2.41 / 1.42 mm with 16×).

use kinedec_core::{
    Blocks, Decomposed, ErrorStats, LearnOptions, PrefixMode, evaluate, learn, uniform_configs,
};
use kinedec_dh::{ObservationNoise, SimulatedRobot, presets};
use kinedec_learners::{PsomModel, PsomSamples, PsomSpec};
use kinedec_robot::Robot;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const NOISE: ObservationNoise = ObservationNoise {
    position_sigma: 1e-3,
    orientation_sigma: 1e-3,
};

/// Mean error of one observation with [`NOISE`]: `E‖x‖ = 2√(2/π)·σ` for a 3-D Gaussian (m, and
/// rad for the rotation vector's angle).
fn single_observation_error(sigma: f64) -> f64 {
    2.0 * (2.0 / std::f64::consts::PI).sqrt() * sigma
}

const SEEDS: [u64; 3] = [1, 2, 3];

/// Learns a 4+4 decomposition of the noisy 8-DOF arm with `spec`; returns (movements, errors
/// on 300 seeded configurations against the true forward kinematics).
fn learn_and_score(spec: &PsomSpec, mode: PrefixMode, seed: u64) -> (usize, ErrorStats) {
    let robot = presets::paper_arm(8).expect("preset");
    let truth = robot.clone();
    let mut sim = SimulatedRobot::with_noise(robot, NOISE, seed).expect("noise");
    let limits = sim.limits();
    let options = LearnOptions::new(Blocks::from_sizes(&[4, 4]).expect("blocks")).prefix_mode(mode);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let model: Decomposed<PsomModel> =
        learn(&mut sim, std::slice::from_ref(spec), &options, &mut rng).expect("learn");
    let mut test_rng = Xoshiro256PlusPlus::seed_from_u64(99);
    let configs = uniform_configs(&limits, 300, &mut test_rng).expect("configs");
    let stats = evaluate(
        &model,
        |q| Ok(truth.fk(q).expect("finite joints")),
        &configs,
    )
    .expect("eval");
    (model.samples(), stats)
}

#[test]
fn least_squares_4x4_decomposition_beats_interpolation_under_noise() {
    let interp = PsomSpec::equidistant(4);
    let ls = PsomSpec::equidistant(4).least_squares(PsomSamples::Random(4 * 256));
    let mut ratios = Vec::new();
    for seed in SEEDS {
        let (ni, ei) = learn_and_score(&interp, PrefixMode::Fixed, seed);
        let (nl, el) = learn_and_score(&ls, PrefixMode::Fixed, seed);
        assert_eq!((ni, nl), (513, 2049));
        eprintln!(
            "seed {seed}: 4⁴+4⁴ interpolation {:.3} mm, least squares {:.3} mm",
            ei.position_mean * 1e3,
            el.position_mean * 1e3
        );
        assert!(el.position_mean < ei.position_mean, "seed {seed}");
        ratios.push(el.position_mean / ei.position_mean);
    }
    // Measured 0.82 / 0.76 / 0.62 (mean 0.73); assert a mean below 0.9.
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    assert!(mean < 0.9, "least squares / interpolation = {ratios:?}");
}

#[test]
fn exact_basis_with_least_squares_gets_below_a_single_observation() {
    let floor_pos = single_observation_error(NOISE.position_sigma); // 1.60 mm
    let floor_rot = single_observation_error(NOISE.orientation_sigma); // 0.0016 rad
    let interp = PsomSpec::trigonometric(3);
    let ls = PsomSpec::trigonometric(3).least_squares(PsomSamples::Random(16 * 81));
    for seed in SEEDS {
        let (_, ei) = learn_and_score(&interp, PrefixMode::PerSample, seed);
        let (nl, el) = learn_and_score(&ls, PrefixMode::PerSample, seed);
        let (_, ef) = learn_and_score(&ls, PrefixMode::Fixed, seed);
        eprintln!(
            "seed {seed}: 3⁴+3⁴ trig interpolation {:.3} mm; least squares {:.3} mm {:.4}° \
             ({nl} movements); fixed prefix {:.3} mm",
            ei.position_mean * 1e3,
            el.position_mean * 1e3,
            el.orientation_mean.to_degrees(),
            ef.position_mean * 1e3
        );
        assert_eq!(nl, 2 * 16 * 81);
        // Measured 0.58–0.62 mm and ~0.0006 rad: assert half the single-observation error.
        assert!(el.position_mean < 0.5 * floor_pos, "seed {seed}: {el:?}");
        assert!(el.orientation_mean < 0.5 * floor_rot, "seed {seed}: {el:?}");
        assert!(el.position_mean < 0.5 * ei.position_mean, "seed {seed}");
        // Fixed prefix: bounded by the one noisy reference movement (measured up to 1.5 floors).
        assert!(ef.position_mean < 2.0 * floor_pos, "seed {seed}: {ef:?}");
    }
}
