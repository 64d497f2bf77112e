//! The PSOM and GMM adapters on a planar 2R arm given as a plain function (learners see only
//! joint values and pose 12-vectors): fitting, prediction, Jacobians, online updates, serde.

use kinedec_core::{LearnerSpec, PoseModel, seeded_rng};
use kinedec_learners::{AnyModel, AnySpec, GmmComponents, GmmInputs, GmmSpec, PsomSpec};
use kinedec_lie::{Se3, Vec12, Vector3};

/// A planar 2R arm with links 0.5 m and 0.3 m.
fn planar(q: &[f64]) -> Vec12 {
    (Se3::from_rotation_z(q[0])
        * Se3::from_translation(Vector3::new(0.5, 0.0, 0.0))
        * Se3::from_rotation_z(q[1])
        * Se3::from_translation(Vector3::new(0.3, 0.0, 0.0)))
    .to_vec12()
}

const RANGES: [(f64, f64); 2] = [(-1.0, 1.0), (-0.8, 0.8)];

fn fit<S: LearnerSpec>(spec: &S, seed: u64) -> S::Model {
    let mut rng = seeded_rng(seed);
    let inputs = spec.training_inputs(&RANGES, &mut rng).unwrap();
    let targets: Vec<Vec12> = inputs.iter().map(|q| planar(q)).collect();
    spec.fit(&RANGES, &inputs, &targets, &mut rng).unwrap()
}

fn max_diff(a: &Vec12, b: &Vec12) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn check_jacobian(model: &impl PoseModel, q: &[f64], tol: f64) {
    let j = model.jacobian_raw(q).unwrap();
    assert!(max_diff(&j.value, &model.predict_raw(q).unwrap()) < 1e-12);
    for c in 0..q.len() {
        let h = 1e-6;
        let mut a = q.to_vec();
        let mut b = q.to_vec();
        a[c] += h;
        b[c] -= h;
        let (va, vb) = (
            model.predict_raw(&a).unwrap(),
            model.predict_raw(&b).unwrap(),
        );
        for r in 0..12 {
            let fd = (va[r] - vb[r]) / (2.0 * h);
            assert!(
                (j.get(r, c) - fd).abs() < tol,
                "({r},{c}) {} vs {fd}",
                j.get(r, c)
            );
        }
    }
}

#[test]
fn trigonometric_psom_is_exact_and_equidistant_close() {
    let exact = fit(&PsomSpec::trigonometric(3), 0);
    let psom = fit(&PsomSpec::equidistant(5), 0);
    let cheb = fit(&PsomSpec::chebyshev(5), 0);
    for q in [[0.3, -0.2], [-0.9, 0.7], [0.0, 0.0]] {
        assert!(max_diff(&exact.predict_raw(&q).unwrap(), &planar(&q)) < 1e-12);
        assert!(max_diff(&psom.predict_raw(&q).unwrap(), &planar(&q)) < 1e-3);
        assert!(max_diff(&cheb.predict_raw(&q).unwrap(), &planar(&q)) < 1e-3);
        check_jacobian(&psom, &q, 1e-7);
    }
    let qs = vec![vec![0.3, -0.2], vec![-0.9, 0.7]];
    let batch = psom.predict_raw_batch(&qs).unwrap();
    for (q, b) in qs.iter().zip(&batch) {
        assert!(max_diff(&psom.predict_raw(q).unwrap(), b) < 1e-13);
    }
}

#[test]
fn psom_fit_checks_its_data_and_updates_online() {
    let spec = PsomSpec::equidistant(3);
    let mut rng = seeded_rng(0);
    let inputs = spec.training_inputs(&RANGES, &mut rng).unwrap();
    assert_eq!(inputs.len(), 9);
    let targets: Vec<Vec12> = inputs.iter().map(|q| planar(q)).collect();
    assert!(
        spec.fit(&RANGES, &inputs[1..], &targets[1..], &mut rng)
            .is_err()
    );
    let mut moved = inputs.clone();
    moved[4][0] += 0.01;
    let e = spec.fit(&RANGES, &moved, &targets, &mut rng).unwrap_err();
    assert!(e.to_string().contains("not grid node"), "{e}");
    let e = PsomSpec::per_joint(vec![3, 3, 3], vec![kinedec_psom::AxisKind::Equidistant])
        .training_inputs(&RANGES, &mut rng)
        .unwrap_err();
    assert!(
        e.to_string().contains("3 entries for a block of 2 joints"),
        "{e}"
    );
    // Wrong input lengths and NaN are errors, not panics.
    let mut model = spec.fit(&RANGES, &inputs, &targets, &mut rng).unwrap();
    assert!(model.predict_raw(&[0.1]).is_err());
    assert!(model.predict_raw(&[0.1, f64::NAN]).is_err());
    // NLMS with rate 1 reproduces the target at the sample.
    let q = [0.37, -0.41];
    let target = (Se3::from_translation(Vector3::new(0.0, 0.0, 0.1))
        * Se3::try_from_vec12(&planar(&q)).unwrap())
    .to_vec12();
    model.update(&q, &target, 1.0).unwrap();
    assert!(max_diff(&model.predict_raw(&q).unwrap(), &target) < 1e-12);
}

#[test]
fn gmm_regresses_the_pose_with_exact_jacobians() {
    let spec = GmmSpec::random(24, 800);
    let model = fit(&spec, 3);
    let mut worst = 0.0f64;
    for q in [[0.3, -0.2], [-0.5, 0.5], [0.1, 0.0], [0.8, -0.6]] {
        let v = model.predict_raw(&q).unwrap();
        let t = planar(&q);
        worst = worst.max(((v[9] - t[9]).powi(2) + (v[10] - t[10]).powi(2)).sqrt());
        check_jacobian(&model, &q, 1e-5);
    }
    assert!(worst < 0.02, "GMR position error {worst} m");
    // Grid inputs and selection by validation.
    let spec = GmmSpec::random(1, 0)
        .with_components(GmmComponents::Select {
            candidates: vec![2, 8, 16],
            validation_fraction: 0.25,
        })
        .with_inputs(GmmInputs::Grid(vec![9, 9]));
    let mut model = fit(&spec, 4);
    assert!(
        model.gmm().n_components() > 2,
        "{}",
        model.gmm().n_components()
    );
    assert!(
        model
            .update(&[0.0, 0.0], &planar(&[0.0, 0.0]), 0.5)
            .is_err()
    );
}

#[test]
fn any_model_round_trips_through_json_with_its_kind() {
    for spec in [
        AnySpec::from(PsomSpec::equidistant(3)),
        AnySpec::from(GmmSpec::random(4, 200)),
    ] {
        let spec_json = serde_json::to_string(&spec).unwrap();
        assert_eq!(serde_json::from_str::<AnySpec>(&spec_json).unwrap(), spec);
        let model: AnyModel = fit(&spec, 5);
        let json = serde_json::to_string(&model).unwrap();
        assert!(
            json.contains(&format!("\"kind\":\"{}\"", model.kind())),
            "{json:.80}"
        );
        let back: AnyModel = serde_json::from_str(&json).unwrap();
        let q = [0.2, 0.1];
        assert_eq!(
            back.predict_raw(&q).unwrap(),
            model.predict_raw(&q).unwrap()
        );
    }
    assert!(serde_json::from_str::<AnyModel>("{\"kind\":\"svm\"}").is_err());
}
