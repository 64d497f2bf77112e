//! The control-loop query paths of a composed PSOM model allocate nothing once their scratch has
//! grown: `Decomposed::predict`, `Decomposed::jacobian_with`, and the iterations of `solve_ik`
//! (counted by the test binary's per-thread counting allocator, `alloc_count`). The in-place
//! paths give the bits of the allocating ones.

use crate::alloc_count::allocations_in;
use kinedec_core::{
    Blocks, Decomposed, DecomposedParts, DecompositionKind, IkOptions, JacobianWorkspace,
    LearnerSpec, OutputProjection, PoseModel, seeded_rng, solve_ik,
};
use kinedec_learners::{AnyModel, PsomSpec};
use kinedec_lie::{Se3, Vec12, Vector3};

/// A spatial 2R block: a turn about z, a link, a turn about y, a link.
fn block(q: &[f64]) -> Vec12 {
    (Se3::from_rotation_z(q[0])
        * Se3::from_translation(Vector3::new(0.4, 0.0, 0.1))
        * Se3::from_rotation_y(q[1])
        * Se3::from_translation(Vector3::new(0.3, 0.0, 0.0)))
    .to_vec12()
}

const RANGES: [(f64, f64); 2] = [(-1.0, 1.0), (-0.8, 0.8)];

/// Two 5² PSOM blocks of the 2R block, composed: a 4-joint model.
fn model() -> Decomposed<AnyModel> {
    let spec = PsomSpec::equidistant(5);
    let mut rng = seeded_rng(0);
    let inputs = spec.training_inputs(&RANGES, &mut rng).expect("inputs");
    let targets: Vec<Vec12> = inputs.iter().map(|q| block(q)).collect();
    let psom = spec.fit(&RANGES, &inputs, &targets, &mut rng).expect("fit");
    Decomposed::from_parts(DecomposedParts {
        blocks: Blocks::from_sizes(&[2, 2]).expect("blocks"),
        ranges: [RANGES, RANGES].concat(),
        reference: vec![0.0; 4],
        prefix: vec![0.0; 4],
        projection: OutputProjection::GramSchmidt,
        decomposition: DecompositionKind::Forward,
        models: vec![AnyModel::from(psom.clone()), AnyModel::from(psom)],
        samples: 50,
    })
    .expect("model")
}

#[test]
fn prediction_and_the_jacobian_into_a_workspace_allocate_nothing_and_match() {
    let model = model();
    let qs: Vec<[f64; 4]> = (0..20)
        .map(|i| {
            let t = i as f64 / 20.0;
            [t - 0.5, 0.6 - t, 0.3 * t, -0.7 + t]
        })
        .collect();
    let mut ws = JacobianWorkspace::new();
    let mut out = model.jacobian(&qs[0]).expect("jacobian");
    model
        .jacobian_with(&mut ws, &qs[0], &mut out)
        .expect("grow");
    model.predict(&qs[0]).expect("grow");
    let mut poses = Vec::with_capacity(qs.len());
    let mut jacobians = Vec::with_capacity(qs.len());
    let n = allocations_in(|| {
        for q in &qs {
            poses.push(model.predict(q).expect("predict"));
            model.jacobian_with(&mut ws, q, &mut out).expect("jacobian");
            jacobians.push((out.pose, out.jacobian.clone_owned()));
        }
    });
    // The clones of the 6 × 4 results are the only allocations.
    assert_eq!(n, qs.len(), "{n} allocations for {} queries", qs.len());
    for (i, q) in qs.iter().enumerate() {
        let j = model.jacobian(q).expect("jacobian");
        assert_eq!((j.pose, j.jacobian), jacobians[i]);
        // The pose by the products of 4 × 4 matrices equals the predicted one to rounding.
        assert!(j.pose.translation_distance(&poses[i]) < 1e-14);
        assert!(j.pose.rotation_angle(&poses[i]) < 1e-14);
        // The block's in-place raw Jacobian is the allocating one, entry for entry.
        let m = &model.models()[0];
        let rj = m.jacobian_raw(&q[..2]).expect("raw");
        let (mut value, mut rows) = ([0.0; 12], [0.0; 24]);
        m.jacobian_raw_into(&q[..2], &mut value, &mut rows)
            .expect("raw");
        assert_eq!(value, rj.value);
        for r in 0..12 {
            for c in 0..2 {
                assert_eq!(rows[r * 2 + c], rj.get(r, c));
            }
        }
    }
    // An output with the wrong column count is resized.
    let mut wrong = model.jacobian(&qs[0]).expect("jacobian");
    wrong.jacobian = wrong.jacobian.columns(0, 1).into_owned();
    model
        .jacobian_with(&mut ws, &qs[1], &mut wrong)
        .expect("resized");
    assert_eq!(wrong.jacobian, jacobians[1].1);
}

#[test]
fn ik_iterations_allocate_nothing() {
    let model = model();
    let solution = [0.3, -0.2, 0.5, 0.1];
    let target = model.predict(&solution).expect("pose");
    let mut options = IkOptions::new();
    options.starts = 1;
    options.initial = Some(vec![0.1, 0.1, 0.1, 0.1]);
    let full = solve_ik(&model, &target, &options, &mut seeded_rng(1)).expect("ik");
    assert!(full.converged && full.iterations >= 3, "{full:?}");
    // The same solve stopped after one iteration allocates exactly as much: the allocations
    // are the solve's setup and result, none per iteration.
    let mut one = options.clone();
    one.max_iterations = 1;
    let a_one = allocations_in(|| {
        solve_ik(&model, &target, &one, &mut seeded_rng(1)).expect("ik");
    });
    let a_full = allocations_in(|| {
        solve_ik(&model, &target, &options, &mut seeded_rng(1)).expect("ik");
    });
    assert_eq!(
        a_full, a_one,
        "{} iterations: {a_full} allocations, 1 iteration: {a_one}",
        full.iterations
    );
}
