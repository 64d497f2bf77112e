//! The core with real learners (PSOM via kinedec-learners) on DH robots: the product-grid
//! identity (docs/THEORY.md §9), the exact trigonometric learner, the paper arm's numbers, composed
//! Jacobian against finite differences, IK on a learned 8-DOF model, and saving/loading.

use crate::core_common;

use core_common::*;
use kinedec_core::{
    Blocks, Decomposed, IkOptions, LearnOptions, Observer, OutputProjection, evaluate,
    evaluate_robot, learn, learn_with, solve_ik, uniform_configs,
};
use kinedec_dh::{DhRobot, JointKind, SimulatedRobot, presets};
use kinedec_learners::{AnyModel, AxisKind, PsomSpec};
use kinedec_robot::{Robot, RobotError};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

fn revolute(robot: &DhRobot) -> Vec<bool> {
    robot
        .joints()
        .iter()
        .map(|j| matches!(j.kind, JointKind::Revolute { .. }))
        .collect()
}

/// Mean position error (mm) of a learned paper-arm model on 1000 seeded test configurations.
fn paper_arm_error_mm(blocks: &[usize], q: usize) -> (f64, usize) {
    let arm = presets::paper_arm(8).unwrap();
    let mut robot = SimulatedRobot::new(arm.clone());
    let options = LearnOptions::new(Blocks::from_sizes(blocks).unwrap());
    let model = learn(
        &mut robot,
        &[PsomSpec::equidistant(q)],
        &options,
        &mut rng(1),
    )
    .unwrap();
    let tests = uniform_configs(&arm.limits(), 1000, &mut rng(2024)).unwrap();
    let stats = evaluate(&model, |q| Ok(arm.fk(q).map_err(RobotError::from)?), &tests).unwrap();
    (stats.position_mean_mm(), model.samples())
}

#[test]
fn paper_arm_errors_agree_with_the_independent_implementation() {
    // docs/THEORY.md §9 (numpy, 1000 random test configurations): 4⁴+4⁴ → 5.78 mm, 5⁴+5⁴ → 0.330 mm,
    // single 4⁸ → 5.49 mm.
    for (blocks, q, expected, samples) in [
        (&[4usize, 4][..], 4, 5.78, 2 * 256 + 1),
        (&[4, 4][..], 5, 0.330, 2 * 625 - 1),
        (&[8][..], 4, 5.49, 65536),
    ] {
        let (err, used) = paper_arm_error_mm(blocks, q);
        eprintln!("{blocks:?} q={q}: {err:.4} mm from {used} samples");
        assert!(
            (err / expected - 1.0).abs() < 0.10,
            "{blocks:?} with {q} nodes: {err} mm, expected {expected} mm ± 10 %"
        );
        assert_eq!(used, samples, "{blocks:?} q={q}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, failure_persistence: None, ..ProptestConfig::default() })]

    /// Without Gram–Schmidt the composed PSOM equals the single PSOM on the product grid.
    #[test]
    fn product_grid_identity(
        robot in robot_strategy(5),
        cuts in prop::collection::vec(prop::bool::ANY, 4),
        nodes in prop::collection::vec(1usize..=3, 5),
        kind in prop::sample::select(vec![AxisKind::Equidistant, AxisKind::Chebyshev]),
        r in prop::collection::vec(0.0..1.0f64, 5),
        seed in 0u64..100,
    ) {
        let n = robot.dof();
        let blocks = split_from_flags(n, &cuts);
        let nodes = &nodes[..n];
        let specs: Vec<PsomSpec> = blocks
            .ranges()
            .into_iter()
            .map(|rg| PsomSpec::per_joint(nodes[rg].to_vec(), vec![kind]))
            .collect();
        let reference = inside(&robot, &r);
        let options = LearnOptions::new(blocks.clone())
            .reference(reference.clone())
            .projection(OutputProjection::None);
        let mut sim = SimulatedRobot::new(robot.clone());
        let composed = learn(&mut sim, &specs, &options, &mut rng(seed)).unwrap();
        let single_options = LearnOptions::new(Blocks::single(n).unwrap())
            .reference(reference)
            .projection(OutputProjection::None);
        let single_spec = PsomSpec::per_joint(nodes.to_vec(), vec![kind]);
        let single = learn(&mut sim, &[single_spec], &single_options, &mut rng(seed)).unwrap();
        let product: usize = nodes.iter().product();
        prop_assert!(single.samples() == product);
        let sum: usize = blocks.ranges().into_iter().map(|rg| nodes[rg].iter().product::<usize>()).sum();
        prop_assert!(composed.samples() < sum + blocks.len());
        for q in uniform_configs(&robot.limits(), 10, &mut rng(seed + 1)).unwrap() {
            let a = composed.predict_raw(&q).unwrap();
            let b = single.predict_raw(&q).unwrap();
            let scale = 1.0 + b.iter().map(|v| v.abs()).fold(0.0, f64::max);
            prop_assert!(max_diff(&a, &b) < 1e-9 * scale, "{}", max_diff(&a, &b));
        }
    }

    /// The exact trigonometric learner (3 nodes per revolute, 2 per prismatic joint) makes the
    /// composition exact for any robot, split and reference, with Gram–Schmidt on.
    #[test]
    fn trigonometric_learner_is_exact(
        robot in robot_strategy(6),
        cuts in prop::collection::vec(prop::bool::ANY, 5),
        r in prop::collection::vec(0.0..1.0f64, 6),
        p in prop::collection::vec(0.0..1.0f64, 6),
    ) {
        // The trigonometric axis needs a range shorter than 2π; the strategy's limits are.
        let blocks = split_from_flags(robot.dof(), &cuts);
        let rev = revolute(&robot);
        let specs: Vec<PsomSpec> =
            blocks.ranges().into_iter().map(|rg| PsomSpec::exact(&rev[rg])).collect();
        let options = LearnOptions::new(blocks.clone())
            .reference(inside(&robot, &r))
            .prefix(inside(&robot, &p));
        let mut sim = SimulatedRobot::new(robot.clone());
        let model = learn(&mut sim, &specs, &options, &mut rng(3)).unwrap();
        for q in uniform_configs(&robot.limits(), 10, &mut rng(4)).unwrap() {
            let truth = robot.fk(&q).unwrap();
            let got = model.predict(&q).unwrap();
            prop_assert!(max_diff(&got.to_vec12(), &truth.to_vec12()) < 1e-9);
        }
    }
}

#[test]
fn exact_learner_needs_162_samples_for_the_paper_arm() {
    let arm = presets::paper_arm(8).unwrap();
    let mut robot = SimulatedRobot::new(arm.clone());
    let options = LearnOptions::new(Blocks::paper_rule(8, 2).unwrap());
    let model = learn(
        &mut robot,
        &[PsomSpec::trigonometric(3)],
        &options,
        &mut rng(0),
    )
    .unwrap();
    // 2·3⁴ = 162 nodes; the reference movement is block 1's middle node, and block 2's middle
    // node is that same configuration: 161 movements.
    assert_eq!(model.samples(), 161);
    let tests = uniform_configs(&arm.limits(), 200, &mut rng(5)).unwrap();
    let stats = evaluate(&model, |q| Ok(arm.fk(q).map_err(RobotError::from)?), &tests).unwrap();
    assert!(stats.position_max < 1e-12, "{stats:?}");
}

#[test]
fn composed_psom_jacobian_matches_finite_differences() {
    let arm = presets::paper_arm(8).unwrap();
    let mut robot = SimulatedRobot::new(arm.clone());
    let options = LearnOptions::new(Blocks::from_sizes(&[3, 5]).unwrap());
    // Coarse grids: block outputs are far from rotations, so the projection derivative matters.
    let model = learn(
        &mut robot,
        &[PsomSpec::equidistant(2)],
        &options,
        &mut rng(0),
    )
    .unwrap();
    for q in uniform_configs(&arm.limits(), 5, &mut rng(9)).unwrap() {
        let j = model.jacobian_raw(&q).unwrap();
        for c in 0..8 {
            let h = 1e-6;
            let mut a = q.clone();
            let mut b = q.clone();
            a[c] += h;
            b[c] -= h;
            let (va, vb) = (
                model.predict_raw(&a).unwrap(),
                model.predict_raw(&b).unwrap(),
            );
            for r in 0..12 {
                let fd = (va[r] - vb[r]) / (2.0 * h);
                assert!(
                    (j.get(r, c) - fd).abs() < 1e-6,
                    "({r},{c}): {} vs {fd}",
                    j.get(r, c)
                );
            }
        }
    }
}

#[test]
fn ik_on_a_learned_8_dof_model_reaches_targets_within_the_model_error() {
    let arm = presets::paper_arm(8).unwrap();
    let mut robot = SimulatedRobot::new(arm.clone());
    let options = LearnOptions::new(Blocks::from_sizes(&[4, 4]).unwrap());
    let model = learn(
        &mut robot,
        &[PsomSpec::equidistant(5)],
        &options,
        &mut rng(1),
    )
    .unwrap();
    let tests = uniform_configs(&arm.limits(), 300, &mut rng(77)).unwrap();
    let stats = evaluate(&model, |q| Ok(arm.fk(q).map_err(RobotError::from)?), &tests).unwrap();
    let mut worst_true = 0.0f64;
    // Targets well inside the workspace (joints within 80 % of their limits): near the limits
    // the model's own solution may lie just outside them.
    let inner: Vec<(f64, f64)> = arm
        .limits()
        .iter()
        .map(|&(a, b)| (0.8 * a, 0.8 * b))
        .collect();
    for (i, q) in uniform_configs(&inner, 10, &mut rng(42))
        .unwrap()
        .iter()
        .enumerate()
    {
        let target = arm.fk(q).unwrap();
        let sol = solve_ik(&model, &target, &IkOptions::new(), &mut rng(i as u64)).unwrap();
        assert!(sol.converged, "target {i}: {sol:?}");
        assert!(sol.position_residual < 1e-6);
        for (v, (lo, hi)) in sol.joints.iter().zip(arm.limits()) {
            assert!(*v >= lo && *v <= hi);
        }
        let reached = arm.fk(&sol.joints).unwrap();
        worst_true = worst_true.max(reached.translation_distance(&target));
    }
    eprintln!(
        "IK true position error max {:.3} mm (model error mean {:.3} mm, max {:.3} mm)",
        worst_true * 1e3,
        stats.position_mean_mm(),
        stats.position_max_mm()
    );
    assert!(
        worst_true < 3.0 * stats.position_max.max(1e-4),
        "{worst_true}"
    );
}

#[test]
fn ik_position_only_and_unreachable_targets() {
    let arm = presets::paper_arm(5).unwrap();
    let mut robot = SimulatedRobot::new(arm.clone());
    let options = LearnOptions::new(Blocks::paper_rule(5, 2).unwrap());
    let model = learn(
        &mut robot,
        &[PsomSpec::trigonometric(3)],
        &options,
        &mut rng(1),
    )
    .unwrap();
    let q = [0.3, -0.2, 0.5, 0.1, -0.6];
    let target = arm.fk(&q).unwrap();
    let sol = solve_ik(
        &model,
        &target,
        &IkOptions::new().position_only(),
        &mut rng(2),
    )
    .unwrap();
    assert!(sol.converged && sol.position_residual < 1e-7, "{sol:?}");
    // Far outside the workspace: no convergence, but a best effort inside the limits.
    let far = kinedec_lie::Se3::from_translation(kinedec_lie::Vector3::new(5.0, 0.0, 0.0));
    let mut o = IkOptions::new().position_only();
    o.starts = 2;
    let sol = solve_ik(&model, &far, &o, &mut rng(3)).unwrap();
    assert!(!sol.converged);
    assert_eq!(sol.starts, 2);
    assert!(sol.position_residual > 3.0);
}

#[test]
fn models_save_and_load_as_one_validated_file() {
    let arm = presets::paper_arm(5).unwrap();
    let mut robot = SimulatedRobot::new(arm.clone());
    let options = LearnOptions::new(Blocks::paper_rule(5, 2).unwrap());
    let model = learn(&mut robot, &[PsomSpec::chebyshev(3)], &options, &mut rng(1)).unwrap();
    let any: Decomposed<AnyModel> = model.map_models(AnyModel::from).unwrap();
    let json = any.to_json().unwrap();
    let back = Decomposed::<AnyModel>::from_json(&json).unwrap();
    let q = [0.1, 0.2, 0.3, 0.4, 0.5];
    assert_eq!(back.predict(&q).unwrap(), any.predict(&q).unwrap());
    // Batch prediction (block-wise GEMM) agrees with one-by-one prediction.
    let qs = uniform_configs(&arm.limits(), 50, &mut rng(8)).unwrap();
    for (q, p) in qs.iter().zip(back.predict_batch(&qs).unwrap()) {
        let one = back.predict(q).unwrap();
        assert!(max_diff(&one.to_vec12(), &p.to_vec12()) < 1e-12);
    }
    assert_eq!(back.samples(), robot.movements());
    assert!(json.contains("\"format\": \"kinedec-decomposed\""));
    assert_eq!(json.matches("\"kind\": \"psom\"").count(), 2);
    // Tampered files are rejected with a reason.
    for (from, to, why) in [
        ("\"version\": 2", "\"version\": 9", "format version 9"),
        (
            "\"blocks\": [\n    3,\n    2\n  ]",
            "\"blocks\": [3, 3]",
            "cover 6 joints",
        ),
    ] {
        assert!(json.contains(from), "{from}");
        let bad = json.replacen(from, to, 1);
        let e = Decomposed::<AnyModel>::from_json(&bad).unwrap_err();
        assert!(e.to_string().contains(why), "{e}");
    }
}

#[test]
fn evaluation_against_the_robot_and_a_shared_observer() {
    let arm = presets::paper_arm(5).unwrap();
    let mut robot = SimulatedRobot::new(arm.clone());
    let blocks = Blocks::paper_rule(5, 2).unwrap();
    let spec = [PsomSpec::equidistant(3)];
    // Two runs through one observer: the second (same grid, same reference) moves nothing.
    let (first, second) = {
        let mut obs = Observer::new(&mut robot);
        let a = learn_with(
            &mut obs,
            &spec,
            &LearnOptions::new(blocks.clone()),
            &mut rng(0),
        );
        let b = learn_with(
            &mut obs,
            &spec,
            &LearnOptions::new(blocks.clone()),
            &mut rng(0),
        );
        (a.unwrap(), b.unwrap())
    };
    assert_eq!(first.samples(), 27 + 9 - 1);
    assert_eq!(second.samples(), first.samples());
    assert_eq!(robot.movements(), first.samples());
    let tests = uniform_configs(&arm.limits(), 100, &mut rng(3)).unwrap();
    let by_robot = evaluate_robot(&first, &mut robot, &tests).unwrap();
    let by_fn = evaluate(&first, |q| Ok(arm.fk(q).map_err(RobotError::from)?), &tests).unwrap();
    assert_eq!(by_robot, by_fn);
    assert_eq!(robot.movements(), first.samples() + 100);
    assert_eq!(by_fn.count, 100);
    assert!((by_fn.position_mean_mm() - by_fn.position_mean * 1e3).abs() < 1e-12);
    assert!(by_fn.position_q95_mm() <= by_fn.position_max_mm());
}
