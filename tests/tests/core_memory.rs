//! Sizes are checked before allocating: absurd learning requests and test sets fail at once
//! with an error naming the size and the limit, without moving the robot or allocating.

use kinedec_core::{
    Blocks, CoreError, LearnOptions, MemoryBudget, learn, seeded_rng, uniform_configs,
    uniform_configs_within,
};
use kinedec_dh::{SimulatedRobot, presets};
use kinedec_learners::{AnySpec, GmmSpec, PsomFit, PsomSamples, PsomSpec};
use kinedec_robot::Robot;

/// The budget of these tests: 1 GiB, whatever the machine has.
fn budget() -> MemoryBudget {
    MemoryBudget::new(1 << 30)
}

/// Learns `spec` on the paper arm of `n` joints split by `blocks`; returns the error and the
/// robot movements made.
fn learn_error(n: usize, blocks: Blocks, spec: AnySpec) -> (CoreError, usize) {
    let mut robot = SimulatedRobot::new(presets::paper_arm(n).unwrap());
    let options = LearnOptions::new(blocks).max_memory(budget());
    let e = learn(&mut robot, &[spec], &options, &mut seeded_rng(1)).unwrap_err();
    (e, robot.movements())
}

#[test]
fn a_psom_of_100_nodes_on_4_plus_4_blocks_is_refused_before_moving() {
    let (e, movements) = learn_error(
        8,
        Blocks::from_sizes(&[4, 4]).unwrap(),
        AnySpec::from(PsomSpec::equidistant(100)),
    );
    let text = e.to_string();
    assert!(matches!(e, CoreError::TooLarge { .. }), "{text}");
    assert!(text.contains("100^4 = 1.0e8 nodes"), "{text}");
    // 2 blocks × 1e8 nodes × (inputs, targets, cache, weights) ≈ 1e11 bytes.
    assert!(
        text.contains("e10 bytes") || text.contains("e11 bytes"),
        "{text}"
    );
    assert!(text.contains("1.1e9 bytes (1.0 GiB)"), "{text}");
    assert_eq!(movements, 0);
}

#[test]
fn a_50_joint_robot_with_the_default_split_is_refused_with_its_size() {
    // The command line's default: two blocks of 25 joints, 5 nodes each → 5^25 ≈ 3e17 nodes.
    let (e, movements) = learn_error(
        50,
        Blocks::paper_rule(50, 2).unwrap(),
        AnySpec::from(PsomSpec::equidistant(5)),
    );
    let text = e.to_string();
    assert!(matches!(e, CoreError::TooLarge { .. }), "{text}");
    assert!(text.contains("5^25 = 3.0e17 nodes"), "{text}");
    assert_eq!(movements, 0);
    // A grid whose node count overflows even 128 bits is named as such.
    let (e, _) = learn_error(
        50,
        Blocks::single(50).unwrap(),
        AnySpec::from(PsomSpec::equidistant(4096)),
    );
    assert!(e.to_string().contains("overflows"), "{e}");
}

#[test]
fn least_squares_normal_equations_and_gmm_data_are_counted() {
    // 20^4 = 160 000 nodes: the normal equations alone are 2e11 bytes.
    let spec = PsomSpec::equidistant(20).with_fit(PsomFit::LeastSquares {
        samples: PsomSamples::Random(200_000),
        ridge: 1e-12,
    });
    let (e, movements) = learn_error(8, Blocks::from_sizes(&[4, 4]).unwrap(), AnySpec::from(spec));
    assert!(e.to_string().contains("e11 bytes"), "{e}");
    assert_eq!(movements, 0);
    let (e, movements) = learn_error(
        8,
        Blocks::from_sizes(&[4, 4]).unwrap(),
        AnySpec::from(GmmSpec::random(20, 100_000_000)),
    );
    assert!(
        e.to_string()
            .contains("GMM of 20 components on 100000000 random samples"),
        "{e}"
    );
    assert_eq!(movements, 0);
}

#[test]
fn a_request_that_fits_learns_as_before() {
    let mut robot = SimulatedRobot::new(presets::paper_arm(4).unwrap());
    let options = LearnOptions::new(Blocks::from_sizes(&[2, 2]).unwrap()).max_memory(budget());
    let model = learn(
        &mut robot,
        &[AnySpec::from(PsomSpec::equidistant(3))],
        &options,
        &mut seeded_rng(1),
    )
    .unwrap();
    assert_eq!(model.models().len(), 2);
    // And a budget too small for 2 × 9 nodes refuses it.
    let tiny =
        LearnOptions::new(Blocks::from_sizes(&[2, 2]).unwrap()).max_memory(MemoryBudget::new(1000));
    let e = learn(
        &mut robot,
        &[AnySpec::from(PsomSpec::equidistant(3))],
        &tiny,
        &mut seeded_rng(1),
    )
    .unwrap_err();
    assert!(e.to_string().contains("memory limit of 1000 bytes"), "{e}");
}

#[test]
fn huge_test_sets_are_refused() {
    let ranges = [(-1.0, 1.0); 8];
    let e = uniform_configs_within(&ranges, 100_000_000_000, &budget(), &mut seeded_rng(3))
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("1.0e11 random joint vectors needs 8.8e12 bytes"),
        "{e}"
    );
    // usize::MAX vectors cannot fit any machine's available memory either.
    assert!(uniform_configs(&ranges, usize::MAX, &mut seeded_rng(3)).is_err());
    assert_eq!(
        uniform_configs_within(&ranges, 10, &budget(), &mut seeded_rng(3))
            .unwrap()
            .len(),
        10
    );
}
