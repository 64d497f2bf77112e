//! `PlanRecorder` lists exactly the movements a real learning run makes, in the same order,
//! for the learners and learning variants whose movements do not depend on the poses seen.

use crate::common;

use common::Log;
use kinedec_core::{Blocks, DecompositionKind, LearnOptions, LearnerSpec, PrefixMode, learn};
use kinedec_dh::{SimulatedRobot, presets};
use kinedec_driver::PlanRecorder;
use kinedec_learners::{GmmSpec, PsomSamples, PsomSpec};
use kinedec_lie::{Se3, Vector3};
use kinedec_robot::Robot;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The movements a real run on a simulated noisy arm makes, and the plans from two
/// placeholder poses.
fn compare<S: LearnerSpec>(specs: &[S], options: &LearnOptions, seed: u64) -> usize {
    let arm = presets::paper_arm(6).unwrap();
    let noise = kinedec_dh::ObservationNoise {
        position_sigma: 1e-3,
        orientation_sigma: 1e-3,
    };
    let mut real = Log {
        inner: SimulatedRobot::with_noise(arm.clone(), noise, 5).unwrap(),
        moves: Vec::new(),
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    learn(&mut real, specs, options, &mut rng).unwrap();
    let placeholders = [
        Se3::identity(),
        Se3::from_rotation_x(0.4) * Se3::from_translation(Vector3::new(0.3, -0.2, 1.0)),
    ];
    for placeholder in placeholders {
        let mut plan = PlanRecorder::new(arm.limits())
            .unwrap()
            .with_placeholder(placeholder);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        learn(&mut plan, specs, options, &mut rng).unwrap();
        assert_eq!(plan.plan(), &real.moves[..], "plan and real run differ");
        assert_eq!(plan.movements(), real.movements());
    }
    real.moves.len()
}

#[test]
fn psom_plans_equal_the_real_runs() {
    let blocks = Blocks::from_sizes(&[3, 3]).unwrap();
    let n = compare(
        &[PsomSpec::equidistant(4)],
        &LearnOptions::new(blocks.clone()),
        1,
    );
    assert_eq!(
        n,
        2 * 64 + 1,
        "4 nodes per joint, plus block 2's reference movement"
    );
    compare(
        &[PsomSpec::chebyshev(3).least_squares(PsomSamples::Random(60))],
        &LearnOptions::new(Blocks::from_sizes(&[2, 2, 2]).unwrap()),
        2,
    );
    compare(
        &[PsomSpec::equidistant(3)],
        &LearnOptions::new(blocks.clone()).prefix_mode(PrefixMode::PerSample),
        3,
    );
    compare(
        &[PsomSpec::trigonometric(3)],
        &LearnOptions::new(blocks).decomposition(DecompositionKind::Alternative),
        4,
    );
}

#[test]
fn gmm_plans_on_random_inputs_equal_the_real_runs() {
    let blocks = Blocks::from_sizes(&[3, 3]).unwrap();
    compare(&[GmmSpec::random(4, 80)], &LearnOptions::new(blocks), 9);
}
