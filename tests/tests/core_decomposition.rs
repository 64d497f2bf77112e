//! Decomposition identities with exact sub-models on random robots (docs/THEORY.md §2, §9): the learned
//! targets equal the true sub-chains computed from link frames, `N1·…·Nd = K` to 1e-9, for
//! both decompositions and the per-sample-prefix variant; the composed Jacobian against finite
//! differences; the core only ever moves the robot within limits and observes the end effector.

use crate::core_common;

use core_common::*;
use kinedec_core::{
    Blocks, CoreError, Decomposed, DecomposedParts, DecompositionKind, LearnOptions,
    OutputProjection, PrefixMode, learn,
};
use kinedec_dh::{DhRobot, SimulatedRobot, presets};
use kinedec_robot::Robot;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

#[derive(Debug)]
struct Case {
    robot: DhRobot,
    blocks: Blocks,
    reference: Vec<f64>,
    prefix: Vec<f64>,
}

fn case_strategy() -> impl Strategy<Value = Case> {
    (
        robot_strategy(7),
        prop::collection::vec(prop::bool::ANY, 6),
        prop::collection::vec(0.0..1.0f64, 7),
        prop::collection::vec(0.0..1.0f64, 7),
    )
        .prop_map(|(robot, cuts, r, p)| {
            let n = robot.dof();
            Case {
                blocks: split_from_flags(n, &cuts),
                reference: inside(&robot, &r),
                prefix: inside(&robot, &p),
                robot,
            }
        })
}

/// Learns with exact sub-models and checks `N1·…·Nd = K` at random configurations.
fn check_exact(case: &Case, kind: DecompositionKind, mode: PrefixMode, seed: u64) {
    let d = case.blocks.len();
    let truths = match kind {
        DecompositionKind::Forward => {
            true_forward_blocks(&case.robot, &case.blocks, &case.reference)
        }
        _ => true_alternative_blocks(&case.robot, &case.blocks, &case.reference),
    };
    let order: Vec<usize> = match kind {
        DecompositionKind::Forward => (0..d).collect(),
        _ => (0..d).rev().collect(),
    };
    let spec = ExactSpec::new(truths, &case.blocks, order);
    let log = spec.log.clone();
    let mut robot = StrictRobot::new(SimulatedRobot::new(case.robot.clone()));
    let options = LearnOptions::new(case.blocks.clone())
        .reference(case.reference.clone())
        .prefix(case.prefix.clone())
        .decomposition(kind)
        .prefix_mode(mode);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let model = learn(&mut robot, &[spec], &options, &mut rng)
        .unwrap_or_else(|e| panic!("learning failed: {e}"));
    // Every movement inside the limits; samples = real movements.
    assert_eq!(robot.refused, 0);
    assert_eq!(model.samples(), robot.movements());
    let expected = match mode {
        PrefixMode::Fixed => 6 * d + (d - 1),
        _ => 6 * d,
    };
    assert_eq!(
        model.samples(),
        expected,
        "blocks {:?}",
        case.blocks.sizes()
    );
    // The learners got only block inputs and rigid target poses.
    let log = log.lock().unwrap();
    assert_eq!(log.calls.len(), d);
    for &(count, len, worst, ortho) in &log.calls {
        assert_eq!(count, 6);
        assert!(len >= 1);
        assert!(worst <= 1e-9);
        assert_eq!(ortho, 0.0);
    }
    // The composition reproduces the robot everywhere.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0xabc);
    for _ in 0..20 {
        let q = case.robot.random_configuration(&mut rng).unwrap();
        let truth = case.robot.fk(&q).unwrap();
        let got = model.predict(&q).unwrap();
        let diff = max_diff(&got.to_vec12(), &truth.to_vec12());
        assert!(
            diff < 1e-9,
            "{kind:?} {mode:?} blocks {:?}: {diff:e}",
            case.blocks.sizes()
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn forward_decomposition_is_exact(case in case_strategy(), seed in 0u64..1000) {
        check_exact(&case, DecompositionKind::Forward, PrefixMode::Fixed, seed);
    }

    #[test]
    fn alternative_decomposition_is_exact(case in case_strategy(), seed in 0u64..1000) {
        check_exact(&case, DecompositionKind::Alternative, PrefixMode::Fixed, seed);
    }

    #[test]
    fn per_sample_prefix_variant_is_exact(case in case_strategy(), seed in 0u64..1000) {
        check_exact(&case, DecompositionKind::Forward, PrefixMode::PerSample, seed);
        check_exact(&case, DecompositionKind::Alternative, PrefixMode::PerSample, seed);
    }

    #[test]
    fn composed_jacobian_matches_finite_differences(
        case in case_strategy(),
        fractions in prop::collection::vec(0.0..1.0f64, 7),
        // Exact sub-models (warp 0, checked against the robot's Jacobian below) half the time.
        warp in prop_oneof![Just(0.0), 0.0..0.05f64],
    ) {
        let truths = true_forward_blocks(&case.robot, &case.blocks, &case.reference);
        let models: Vec<FnModel> = truths
            .into_iter()
            .zip(case.blocks.sizes())
            .map(|(f, &k)| FnModel { f, k, warp })
            .collect();
        let mut model = Decomposed::from_parts(DecomposedParts {
            blocks: case.blocks.clone(),
            ranges: case.robot.limits(),
            reference: case.reference.clone(),
            prefix: case.prefix.clone(),
            projection: OutputProjection::GramSchmidt,
            decomposition: DecompositionKind::Forward,
            models,
            samples: 0,
        })
        .unwrap();
        let q = inside(&case.robot, &fractions);
        let n = q.len();
        for projection in [OutputProjection::GramSchmidt, OutputProjection::Polar, OutputProjection::None] {
            model.set_projection(projection);
            let raw = model.jacobian_raw(&q).unwrap();
            let geo = model.jacobian(&q).unwrap();
            let h = 1e-5;
            for c in 0..n {
                let mut a = q.clone();
                let mut b = q.clone();
                a[c] += h;
                b[c] -= h;
                let va = model.predict_raw(&a).unwrap();
                let vb = model.predict_raw(&b).unwrap();
                for r in 0..12 {
                    let fd = (va[r] - vb[r]) / (2.0 * h);
                    prop_assert!((raw.get(r, c) - fd).abs() < 1e-5,
                        "{projection:?} d{r}/dq{c}: {} vs {fd}", raw.get(r, c));
                }
            }
            if projection != OutputProjection::None {
                // Geometric Jacobian: compare with the true robot's at zero warp is not
                // possible (warped), so check its definition: ṫ rows equal the raw translation
                // rows and Ṙ = [ω]× R.
                let rot = geo.pose.rotation();
                for c in 0..n {
                    let col = raw.column(c);
                    for i in 0..3 {
                        prop_assert!((geo.get(3 + i, c) - col[9 + i]).abs() < 1e-12);
                    }
                    let w = nalgebra::Vector3::new(geo.get(0, c), geo.get(1, c), geo.get(2, c));
                    let rdot = w.cross_matrix() * rot;
                    for r in 0..3 {
                        for k in 0..3 {
                            prop_assert!((rdot[(r, k)] - col[3 * r + k]).abs() < 1e-6);
                        }
                    }
                }
            }
        }
        // With exact sub-models (no warp) the geometric Jacobian is the robot's.
        if warp == 0.0 {
            model.set_projection(OutputProjection::GramSchmidt);
            let geo = model.jacobian(&q).unwrap();
            let truth = case.robot.jacobian(&q).unwrap();
            for r in 0..6 {
                for c in 0..n {
                    prop_assert!((geo.get(r, c) - truth[(r, c)]).abs() < 1e-6);
                }
            }
        }
    }
}

#[test]
fn exact_sub_models_reproduce_the_geometric_jacobian_of_the_paper_arm() {
    let arm = presets::paper_arm(8).unwrap();
    let blocks = Blocks::from_sizes(&[4, 4]).unwrap();
    let reference = vec![0.0; 8];
    let truths = true_forward_blocks(&arm, &blocks, &reference);
    let model = Decomposed::from_parts(DecomposedParts {
        blocks: blocks.clone(),
        ranges: arm.limits(),
        reference: reference.clone(),
        prefix: reference,
        projection: OutputProjection::GramSchmidt,
        decomposition: DecompositionKind::Forward,
        models: truths
            .into_iter()
            .map(|f| FnModel { f, k: 4, warp: 0.0 })
            .collect(),
        samples: 0,
    })
    .unwrap();
    let q = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, -0.7, 0.05];
    let geo = model.jacobian(&q).unwrap();
    let truth = arm.jacobian(&q).unwrap();
    for r in 0..6 {
        for c in 0..8 {
            assert!((geo.get(r, c) - truth[(r, c)]).abs() < 1e-7, "({r},{c})");
        }
    }
}

#[test]
fn references_default_to_the_middle_and_are_validated() {
    let arm = presets::paper_arm(5).unwrap();
    let blocks = Blocks::paper_rule(5, 2).unwrap();
    let truths = true_forward_blocks(&arm, &blocks, &[0.0; 5]);
    let spec = ExactSpec::new(truths, &blocks, vec![0, 1]);
    let mut robot = SimulatedRobot::new(arm.clone());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let model = learn(
        &mut robot,
        &[spec],
        &LearnOptions::new(blocks.clone()),
        &mut rng,
    )
    .unwrap();
    assert_eq!(model.reference(), &[0.0; 5]);
    assert_eq!(model.prefix(), &[0.0; 5]);
    assert_eq!(model.blocks().sizes(), &[3, 2]);

    // A reference outside the limits is an error naming the joint; nothing moves.
    let spec = ExactSpec::new(
        true_forward_blocks(&arm, &blocks, &[0.0; 5]),
        &blocks,
        vec![0, 1],
    );
    let mut robot = SimulatedRobot::new(arm.clone());
    let bad = LearnOptions::new(blocks.clone()).reference(vec![0.0, 0.0, 1.0, 0.0, 0.0]);
    let e = learn(&mut robot, &[spec], &bad, &mut rng).unwrap_err();
    assert!(
        e.to_string()
            .contains("reference: joint 3 = 1 is outside its range"),
        "{e}"
    );
    assert_eq!(robot.movements(), 0);

    // Wrong split, wrong number of specs.
    let spec = ExactSpec::new(vec![], &blocks, vec![]);
    let e = learn(
        &mut robot,
        &[spec],
        &LearnOptions::new(Blocks::from_sizes(&[4, 4]).unwrap()),
        &mut rng,
    )
    .unwrap_err();
    assert!(matches!(e, CoreError::InvalidBlocks(_)), "{e}");
}

#[test]
fn unbounded_joints_need_explicit_ranges() {
    let arm = presets::paper_arm(3).unwrap();
    let mut joints = arm.joints().to_vec();
    joints[1].limits = None;
    let robot = DhRobot::new("open", arm.convention(), joints, *arm.base(), *arm.tool()).unwrap();
    let blocks = Blocks::from_sizes(&[2, 1]).unwrap();
    let spec = ExactSpec::new(
        true_forward_blocks(&robot, &blocks, &[0.0; 3]),
        &blocks,
        vec![0, 1],
    );
    let mut sim = SimulatedRobot::new(robot.clone());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let e = learn(
        &mut sim,
        &[spec],
        &LearnOptions::new(blocks.clone()),
        &mut rng,
    )
    .unwrap_err();
    assert!(e.to_string().contains("joint 2"), "{e}");
    assert!(e.to_string().contains("explicit"), "{e}");
    // With explicit ranges it learns.
    let spec = ExactSpec::new(
        true_forward_blocks(&robot, &blocks, &[0.0; 3]),
        &blocks,
        vec![0, 1],
    );
    let options = LearnOptions::new(blocks).ranges(vec![(-0.5, 0.5); 3]);
    let model = learn(&mut sim, &[spec], &options, &mut rng).unwrap();
    assert_eq!(model.ranges(), &[(-0.5, 0.5); 3]);
}
