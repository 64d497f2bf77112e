//! The paper's appendices with exact (trigonometric-basis) learners, so the claims are sharp:
//! Appendix A (references related by a constant, eq. 24; Algorithm 3 converges to *some* valid
//! pair) and Appendix B (a tool `K·P` is learnable by N2 alone, not by N1 alone; a moved base
//! `P·K` by N1 alone).

use kinedec_core::{
    Blocks, Decomposed, LearnOptions, OnlineOptions, adapt, evaluate, learn, uniform_configs,
};
use kinedec_dh::{DhRobot, SimulatedRobot, presets};
use kinedec_learners::{PsomModel, PsomSpec};
use kinedec_lie::{Se3, Vector3};
use kinedec_robot::RobotError;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// The exact 3 + 2 model of the paper's 5-DOF arm with reference `reference`.
fn exact_model(arm: &DhRobot, reference: Vec<f64>) -> Decomposed<PsomModel> {
    let mut robot = SimulatedRobot::new(arm.clone());
    let options = LearnOptions::new(Blocks::paper_rule(5, 2).unwrap()).reference(reference);
    learn(
        &mut robot,
        &[PsomSpec::trigonometric(3)],
        &options,
        &mut rng(0),
    )
    .unwrap()
}

fn mean_error_mm(model: &Decomposed<PsomModel>, truth: &DhRobot) -> f64 {
    let tests = uniform_configs(&truth.limits(), 300, &mut rng(99)).unwrap();
    evaluate(
        model,
        |q| Ok(truth.fk(q).map_err(RobotError::from)?),
        &tests,
    )
    .unwrap()
    .position_mean_mm()
}

/// `Kµ(µ)`: the chain of the last joints alone (tool included), from link frames.
fn k_mu(arm: &DhRobot, q: &[f64], k: usize) -> Se3 {
    let frames = arm.link_frames(q).unwrap();
    frames[k].inverse() * frames[frames.len() - 1]
}

fn max_pose_diff(a: &Se3, b: &Se3) -> f64 {
    a.to_vec12()
        .iter()
        .zip(b.to_vec12())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn two_references_give_sub_models_related_by_the_constant_of_eq_24() {
    let arm = presets::paper_arm(5).unwrap();
    let r = vec![0.0; 5];
    let r2 = vec![0.1, -0.3, 0.2, 0.5, -0.4];
    let a = exact_model(&arm, r.clone());
    let b = exact_model(&arm, r2.clone());
    // eq. 24: K1(ζ; µ̃) = K1(ζ; µ̃′)·C, with C = Kµ(µ̃′)⁻¹·Kµ(µ̃).
    let c = k_mu(&arm, &r2, 3).inverse() * k_mu(&arm, &r, 3);
    for q in uniform_configs(&arm.limits(), 20, &mut rng(1)).unwrap() {
        let pa = a.block_poses(&q).unwrap();
        let pb = b.block_poses(&q).unwrap();
        assert!(max_pose_diff(&pa[0], &(pb[0] * c)) < 1e-9);
        assert!(max_pose_diff(&pa[1], &(c.inverse() * pb[1])) < 1e-9);
        assert!(max_pose_diff(&a.predict(&q).unwrap(), &b.predict(&q).unwrap()) < 1e-9);
    }
    // The library's change of reference (Decomposed::with_reference) gives b's sub-models from
    // a alone, without a robot movement.
    let moved = a.clone().with_reference(&r2).unwrap();
    for q in uniform_configs(&arm.limits(), 20, &mut rng(2)).unwrap() {
        let pm = moved.block_poses(&q).unwrap();
        let pb = b.block_poses(&q).unwrap();
        for j in 0..2 {
            assert!(max_pose_diff(&pm[j], &pb[j]) < 1e-9, "block {j}");
        }
    }
}

#[test]
fn algorithm_3_from_perturbed_models_converges_to_a_valid_pair() {
    let arm = presets::paper_arm(5).unwrap();
    let exact = exact_model(&arm, vec![0.0; 5]);
    let mut model = exact.clone();
    let mut r = rng(5);
    for m in model.models_mut() {
        let w: Vec<f64> = m
            .psom
            .weights()
            .iter()
            .map(|v| v + r.random_range(-0.03..0.03))
            .collect();
        m.psom.set_weights(w).unwrap();
    }
    let before = mean_error_mm(&model, &arm);
    let mut robot = SimulatedRobot::new(arm.clone());
    let report = adapt(
        &mut model,
        &mut robot,
        10000,
        &OnlineOptions::new().rates(vec![0.5, 0.5]),
        &mut rng(6),
        |_| Ok(()),
    )
    .unwrap();
    assert_eq!(report.samples, 10000);
    let after = mean_error_mm(&model, &arm);
    eprintln!("Algorithm 3: {before:.3} mm -> {after:.5} mm");
    assert!(after < before / 100.0, "{before} -> {after}");
    // N1 = K1·C⁻¹ for one constant C: K1(ζ)⁻¹·N1(ζ) is the same for every ζ, and then
    // N2 = C·K2.
    let mut consts = Vec::new();
    for q in uniform_configs(&arm.limits(), 20, &mut rng(7)).unwrap() {
        let learned = model.block_poses(&q).unwrap();
        let truth = exact.block_poses(&q).unwrap();
        let c_inv = truth[0].inverse() * learned[0];
        let c2 = learned[1] * truth[1].inverse();
        assert!(max_pose_diff(&(c_inv * c2), &Se3::identity()) < 1e-3);
        consts.push(c_inv);
    }
    let spread = consts
        .iter()
        .map(|c| max_pose_diff(c, &consts[0]))
        .fold(0.0, f64::max);
    eprintln!("spread of K1⁻¹·N1 over ζ: {spread:e}");
    assert!(spread < 1e-3, "{spread}");
}

/// Online adaptation of the exact intact-robot model to `deformed`, updating `only` blocks.
fn adapt_error_mm(arm: &DhRobot, deformed: &DhRobot, only: Option<Vec<usize>>, n: usize) -> f64 {
    let mut model = exact_model(arm, vec![0.0; 5]);
    let mut robot = SimulatedRobot::new(deformed.clone());
    // A single updated block may take the whole correction (rate 1); both share it.
    let options = match only {
        Some(o) => OnlineOptions::new().only(o).rates(vec![1.0]),
        None => OnlineOptions::new(),
    };
    adapt(
        &mut model,
        &mut robot,
        n,
        &options,
        &mut rng(11),
        |_| Ok(()),
    )
    .unwrap();
    mean_error_mm(&model, deformed)
}

#[test]
fn a_tool_is_learned_by_n2_alone_and_a_moved_base_by_n1_alone() {
    let arm = presets::paper_arm(5).unwrap();
    let tool = arm.with_tool_extension(0.4).unwrap();
    let p = Se3::from_rotation_z(0.3) * Se3::from_translation(Vector3::new(0.1, -0.2, 0.05));
    let base = arm.with_base(&p).unwrap();
    let start_tool = mean_error_mm(&exact_model(&arm, vec![0.0; 5]), &tool);
    let n2_tool = adapt_error_mm(&arm, &tool, Some(vec![1]), 6000);
    let n1_tool = adapt_error_mm(&arm, &tool, Some(vec![0]), 6000);
    let both_tool = adapt_error_mm(&arm, &tool, None, 6000);
    let n1_base = adapt_error_mm(&arm, &base, Some(vec![0]), 6000);
    let n2_base = adapt_error_mm(&arm, &base, Some(vec![1]), 6000);
    eprintln!(
        "tool: start {start_tool:.2} mm, N2 only {n2_tool:.2e}, N1 only {n1_tool:.2}, both {both_tool:.3}; \
         base: N1 only {n1_base:.2e}, N2 only {n2_base:.2}"
    );
    assert!(n2_tool < 0.05, "N2 alone learns the tool: {n2_tool} mm");
    assert!(n1_tool > 10.0, "N1 alone cannot: {n1_tool} mm");
    assert!(n1_base < 0.05, "N1 alone learns the base: {n1_base} mm");
    assert!(n2_base > 10.0, "N2 alone cannot: {n2_base} mm");
}

#[test]
fn algorithm_3_with_three_blocks_and_default_rates_converges() {
    let arm = presets::paper_arm(6).unwrap();
    let mut sim = SimulatedRobot::new(arm.clone());
    let options = LearnOptions::new(Blocks::paper_rule(6, 3).unwrap());
    let mut model = learn(
        &mut sim,
        &[PsomSpec::trigonometric(3)],
        &options,
        &mut rng(0),
    )
    .unwrap();
    let mut r = rng(8);
    for m in model.models_mut() {
        let w: Vec<f64> = m
            .psom
            .weights()
            .iter()
            .map(|v| v + r.random_range(-0.03..0.03))
            .collect();
        m.psom.set_weights(w).unwrap();
    }
    let tests = uniform_configs(&arm.limits(), 300, &mut rng(9)).unwrap();
    let error = |m: &Decomposed<PsomModel>| {
        evaluate(m, |q| Ok(arm.fk(q).map_err(RobotError::from)?), &tests)
            .unwrap()
            .position_mean_mm()
    };
    let before = error(&model);
    let mut curve = Vec::new();
    let mut robot = SimulatedRobot::new(arm.clone());
    adapt(
        &mut model,
        &mut robot,
        6000,
        &OnlineOptions::new(),
        &mut rng(10),
        |step| {
            if (step.sample + 1) % 2000 == 0 {
                curve.push(error(step.model));
            }
            Ok(())
        },
    )
    .unwrap();
    eprintln!("3 blocks, rates 1/3: {before:.3} mm -> {curve:?}");
    assert_eq!(curve.len(), 3);
    assert!(curve.windows(2).all(|w| w[1] < w[0]), "{curve:?}");
    assert!(curve[2] < before / 30.0, "{before} -> {curve:?}");
}
