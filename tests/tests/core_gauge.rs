//! The gauge freedom and the change of reference (Appendix A, eq. 24; `docs/THEORY.md` §2–§4)
//! on random robots, and one step of Algorithm 3 against its first-order claim:
//!
//! - gauge invariance: `Nj ↦ C_{j−1}⁻¹·Nj·Cj` leaves the composed pose and both Jacobians
//!   unchanged (1e-9), for every projection, also when the sub-models are not rigid (warp);
//! - eq. 24: [`Decomposed::with_reference`] of the exact model learned at `θ̃` gives, block by
//!   block, the exact sub-models for `θ̃′` (1e-9), for both decompositions;
//! - `update_towards` with rates summing to `s` leaves the pose error `(1 − s)·e` to first
//!   order: the remainder is second order (it shrinks ≥ 30× when the perturbation shrinks 10×).

use crate::core_common;

use core_common::*;
use kinedec_core::{
    Blocks, Decomposed, DecomposedParts, DecompositionKind, OutputProjection, PoseModel, Rates,
    RawJacobian, Result, check_input,
};
use kinedec_dh::DhRobot;
use kinedec_lie::{Se3, Vec12, Vector6};
use proptest::prelude::*;

/// Agreement of exact or re-expressed models (entries of pose 12-vectors, metres / unitless).
const EXACT_TOL: f64 = 1e-9;

#[derive(Debug)]
struct Case {
    robot: DhRobot,
    blocks: Blocks,
    reference: Vec<f64>,
    other_reference: Vec<f64>,
    q: Vec<f64>,
}

fn case_strategy() -> impl Strategy<Value = Case> {
    (
        robot_strategy(6),
        prop::collection::vec(prop::bool::ANY, 5),
        prop::collection::vec(0.0..1.0f64, 6),
        prop::collection::vec(0.0..1.0f64, 6),
        prop::collection::vec(0.0..1.0f64, 6),
    )
        .prop_map(|(robot, cuts, r, r2, q)| {
            let n = robot.dof();
            Case {
                blocks: split_from_flags(n, &cuts),
                reference: inside(&robot, &r),
                other_reference: inside(&robot, &r2),
                q: inside(&robot, &q),
                robot,
            }
        })
}

/// The exact model of `kind` at `reference` (sub-models from the link frames), with `warp`.
fn exact_model(
    case: &Case,
    kind: DecompositionKind,
    reference: &[f64],
    warp: f64,
) -> Decomposed<FnModel> {
    let truths = match kind {
        DecompositionKind::Forward => true_forward_blocks(&case.robot, &case.blocks, reference),
        _ => true_alternative_blocks(&case.robot, &case.blocks, reference),
    };
    let models = truths
        .into_iter()
        .zip(case.blocks.sizes())
        .map(|(f, &k)| FnModel { f, k, warp })
        .collect();
    Decomposed::from_parts(DecomposedParts {
        blocks: case.blocks.clone(),
        ranges: case.robot.limits(),
        reference: reference.to_vec(),
        prefix: reference.to_vec(),
        projection: OutputProjection::GramSchmidt,
        decomposition: kind,
        models,
        samples: 0,
    })
    .expect("valid parts")
}

fn kind_strategy() -> impl Strategy<Value = DecompositionKind> {
    prop_oneof![
        Just(DecompositionKind::Forward),
        Just(DecompositionKind::Alternative)
    ]
}

/// A sub-model that predicts `f(q)·offset` plus a raw correction, and learns online by moving
/// the correction: `update` moves the output at `q` by exactly `rate·(target − output)` (what
/// an NLMS step does at its sample).
struct Online {
    f: PoseFn,
    k: usize,
    offset: Se3,
    correction: Vec12,
}

impl Online {
    fn raw(&self, q: &[f64]) -> Vec12 {
        let v = ((self.f)(q) * self.offset).to_vec12();
        std::array::from_fn(|i| v[i] + self.correction[i])
    }
}

impl PoseModel for Online {
    fn dof(&self) -> usize {
        self.k
    }
    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        check_input(q, self.k)?;
        Ok(self.raw(q))
    }
    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        check_input(q, self.k)?;
        let h = 1e-6;
        let mut jacobian = vec![0.0; 12 * self.k];
        for c in 0..self.k {
            let (mut a, mut b) = (q.to_vec(), q.to_vec());
            a[c] += h;
            b[c] -= h;
            let (va, vb) = (self.raw(&a), self.raw(&b));
            for r in 0..12 {
                jacobian[r * self.k + c] = (va[r] - vb[r]) / (2.0 * h);
            }
        }
        RawJacobian::from_row_major(self.raw(q), &jacobian)
    }
    fn update(&mut self, q: &[f64], target: &Vec12, rate: f64) -> Result<()> {
        let out = self.raw(q);
        for i in 0..12 {
            self.correction[i] += rate * (target[i] - out[i]);
        }
        Ok(())
    }
}

/// The pose error after one `update_towards` step at `q` from the exact forward model with
/// every block perturbed rigidly by `exp(eps·ξ_j)`, minus its first-order prediction
/// `(1 − s)·(N(q) − K(q))`; also returns the error before.
fn first_order_remainder(case: &Case, xis: &[Vector6<f64>], eps: f64, rates: &[f64]) -> (f64, f64) {
    let truths = true_forward_blocks(&case.robot, &case.blocks, &case.reference);
    let models = truths
        .into_iter()
        .zip(case.blocks.sizes())
        .zip(xis)
        .map(|((f, &k), xi)| Online {
            f,
            k,
            offset: Se3::exp(&(xi * eps)),
            correction: [0.0; 12],
        })
        .collect();
    let mut model = Decomposed::from_parts(DecomposedParts {
        blocks: case.blocks.clone(),
        ranges: case.robot.limits(),
        reference: case.reference.clone(),
        prefix: case.reference.clone(),
        projection: OutputProjection::GramSchmidt,
        decomposition: DecompositionKind::Forward,
        models,
        samples: 0,
    })
    .expect("valid parts");
    let truth = case.robot.fk(&case.q).expect("inside limits").to_vec12();
    let before = model.predict(&case.q).expect("predict").to_vec12();
    let rates = Rates::new(case.blocks.len(), Some(rates), None).expect("valid rates");
    let s: f64 = rates.per_block().iter().sum();
    let truth_pose = Se3::try_from_vec12(&truth).expect("rigid");
    model
        .update_towards(&case.q, &truth_pose, &rates)
        .expect("update");
    let after = model.predict(&case.q).expect("predict").to_vec12();
    let remainder = (0..12)
        .map(|i| (after[i] - truth[i] - (1.0 - s) * (before[i] - truth[i])).abs())
        .fold(0.0, f64::max);
    (remainder, max_diff(&before, &truth))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn gauge_constants_leave_the_composed_model_unchanged(
        case in case_strategy(),
        kind in kind_strategy(),
        constants in prop::collection::vec(pose_strategy(), 6),
        warp in prop_oneof![Just(0.0), 0.0..0.05f64],
    ) {
        let d = case.blocks.len();
        for projection in [OutputProjection::GramSchmidt, OutputProjection::Polar, OutputProjection::None] {
            let mut model = exact_model(&case, kind, &case.reference, warp);
            model.set_projection(projection);
            let pose = model.predict(&case.q).unwrap().to_vec12();
            let raw = model.jacobian_raw(&case.q).unwrap();
            let geo = model.jacobian(&case.q).unwrap();
            let gauged = model.gauge(&constants[..d - 1]).unwrap();
            prop_assert!(max_diff(&gauged.predict(&case.q).unwrap().to_vec12(), &pose) < EXACT_TOL);
            let graw = gauged.jacobian_raw(&case.q).unwrap();
            prop_assert!(max_diff(&graw.value, &raw.value) < EXACT_TOL);
            for (a, b) in graw.jacobian.iter().zip(&raw.jacobian) {
                prop_assert!((a - b).abs() < 1e-8, "{projection:?} raw Jacobian {a} vs {b}");
            }
            let ggeo = gauged.jacobian(&case.q).unwrap();
            for r in 0..6 {
                for c in 0..case.q.len() {
                    let (a, b) = (ggeo.get(r, c), geo.get(r, c));
                    prop_assert!((a - b).abs() < 1e-8, "{projection:?} J[{r},{c}] {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn with_reference_gives_the_sub_models_of_the_other_reference(
        case in case_strategy(),
        kind in kind_strategy(),
    ) {
        // eq. 24: the model learned at θ̃, re-expressed for θ̃′, is the model learned at θ̃′.
        let moved = exact_model(&case, kind, &case.reference, 0.0)
            .with_reference(&case.other_reference)
            .unwrap();
        let direct = exact_model(&case, kind, &case.other_reference, 0.0);
        prop_assert_eq!(moved.reference(), case.other_reference.as_slice());
        let q = &case.q;
        for (j, (a, b)) in moved
            .block_poses(q)
            .unwrap()
            .iter()
            .zip(direct.block_poses(q).unwrap())
            .enumerate()
        {
            let diff = max_diff(&a.to_vec12(), &b.to_vec12());
            prop_assert!(diff < EXACT_TOL, "{kind:?} block {j}: {diff:e}");
        }
        let truth = case.robot.fk(q).unwrap().to_vec12();
        prop_assert!(max_diff(&moved.predict(q).unwrap().to_vec12(), &truth) < EXACT_TOL);
        // The normalisation that fixes the constants: the blocks Algorithms 1–2 hold at the
        // reference are the identity there.
        let at_ref = moved.block_poses(&case.other_reference).unwrap();
        let d = at_ref.len();
        let normalised = match kind {
            DecompositionKind::Forward => 1..d,
            _ => 0..d - 1,
        };
        for j in normalised {
            let diff = max_diff(&at_ref[j].to_vec12(), &Se3::identity().to_vec12());
            prop_assert!(diff < EXACT_TOL, "{kind:?} block {j} at θ̃′: {diff:e}");
        }
    }

    #[test]
    fn one_update_step_removes_the_error_to_first_order(
        case in case_strategy(),
        xis in prop::collection::vec(prop::array::uniform6(-1.0..1.0f64), 6),
        rate_fractions in prop::collection::vec(0.1..1.0f64, 6),
        total in prop_oneof![Just(1.0), 0.2..1.0f64],
    ) {
        let d = case.blocks.len();
        let xis: Vec<Vector6<f64>> = xis.iter().take(d).map(|x| Vector6::from(*x)).collect();
        let sum: f64 = rate_fractions[..d].iter().sum();
        let rates: Vec<f64> = rate_fractions[..d].iter().map(|f| f / sum * total * (1.0 - 1e-12)).collect();
        let (r1, e1) = first_order_remainder(&case, &xis, 1e-3, &rates);
        let (r2, e2) = first_order_remainder(&case, &xis, 1e-4, &rates);
        // The error itself is first order, the remainder second order.
        prop_assert!(e1 > 5.0 * e2, "errors {e1:e} -> {e2:e}");
        prop_assert!(r1 < 0.1 * e1, "remainder {r1:e} of error {e1:e}");
        prop_assert!(r2 < r1 / 30.0 || r2 < 1e-13, "remainders {r1:e} -> {r2:e}");
    }
}
