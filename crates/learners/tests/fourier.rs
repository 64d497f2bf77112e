//! The Fourier block learner: exact conversion of rigid blocks (revolute, prismatic, held
//! joints) far outside one turn, the exact Jacobian, the learner seam's grid and fit, and the
//! file form's checks.

use kinedec_core::{LearnerSpec, PoseModel, seeded_rng};
use kinedec_learners::{FourierAxis, FourierJoint, FourierModel, FourierSpec, MAX_BASIS};
use kinedec_lie::{Se3, Vec12, Vector3};

/// A rigid two-joint block: `A·Rx(θ)·L·Tz(x)·B` for a revolute joint and a prismatic one.
fn rigid(q: &[f64]) -> Vec12 {
    let a = Se3::from_rotation_y(0.3) * Se3::from_translation(Vector3::new(0.1, -0.2, 0.05));
    let l = Se3::from_translation(Vector3::new(0.4, 0.0, 0.1)) * Se3::from_rotation_z(-0.7);
    let b = Se3::from_rotation_x(1.1) * Se3::from_translation(Vector3::new(0.0, 0.02, 0.3));
    (a * Se3::from_rotation_x(q[0]) * l * Se3::from_translation(Vector3::new(0.0, 0.0, q[1])) * b)
        .to_vec12()
}

fn spec() -> FourierSpec {
    FourierSpec::new(1).with_joints(vec![FourierJoint::Revolute, FourierJoint::Prismatic])
}

fn max_diff(a: &Vec12, b: &Vec12) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_rigid_block_is_converted_exactly_over_any_range() {
    let ranges = [(-7.0, 7.0), (0.1, 0.6)];
    let model = spec().convert(&ranges, |q| Ok(rigid(q))).unwrap();
    assert_eq!(model.basis_len(), 3 * 2);
    for q in [[0.0, 0.1], [9.5, 0.3], [-20.0, 0.6], [3.3, 2.0]] {
        assert!(
            max_diff(&model.predict_raw(&q).unwrap(), &rigid(&q)) < 1e-12,
            "{q:?}"
        );
    }
}

#[test]
fn the_jacobian_is_exact() {
    let axes = vec![
        FourierAxis::Periodic { order: 3 },
        FourierAxis::Polynomial {
            degree: 2,
            lo: -0.5,
            hi: 1.5,
        },
        FourierAxis::Fixed { value: 0.2 },
    ];
    // Any smooth function: the weights of a periodic order-3 / quadratic interpolant of it.
    let f = |q: &[f64]| -> kinedec_core::Result<Vec12> {
        Ok(std::array::from_fn(|k| {
            (q[0] * (k as f64 + 1.0)).sin() + q[1] * q[1] * k as f64 + q[2]
        }))
    };
    let model = FourierModel::from_function(axes, f).unwrap();
    let q = [0.7, 0.3, 0.2];
    let j = model.jacobian_raw(&q).unwrap();
    let h = 1e-6;
    for c in 0..3 {
        let (mut up, mut down) = (q, q);
        up[c] += h;
        down[c] -= h;
        let (a, b) = (
            model.predict_raw(&up).unwrap(),
            model.predict_raw(&down).unwrap(),
        );
        for r in 0..12 {
            let fd = (a[r] - b[r]) / (2.0 * h);
            assert!(
                (j.get(r, c) - fd).abs() < 1e-7,
                "({r}, {c}): {} vs {fd}",
                j.get(r, c)
            );
        }
    }
    // The held joint does not move the output.
    assert!((0..12).all(|r| j.get(r, 2) == 0.0));
    assert_eq!(j.value, model.predict_raw(&q).unwrap());
}

#[test]
fn the_learner_seam_fits_its_grid_exactly_and_batches_agree() {
    let ranges = [(-1.0, 1.0), (0.1, 0.6)];
    let mut rng = seeded_rng(1);
    let s = spec();
    let inputs = s.training_inputs(&ranges, &mut rng).unwrap();
    assert_eq!(inputs.len(), 3 * 2);
    assert!(
        inputs
            .iter()
            .all(|x| x[0] >= -1.0 && x[0] <= 1.0 && x[1] >= 0.1 && x[1] <= 0.6)
    );
    let targets: Vec<Vec12> = inputs.iter().map(|x| rigid(x)).collect();
    let model = s.fit(&ranges, &inputs, &targets, &mut rng).unwrap();
    let qs: Vec<Vec<f64>> = (0..10_000)
        .map(|i| vec![i as f64 * 0.01 - 50.0, 0.1 + (i % 50) as f64 * 0.01])
        .collect();
    let batch = model.predict_raw_batch(&qs).unwrap();
    for (q, b) in qs.iter().zip(&batch) {
        assert!(max_diff(b, &rigid(q)) < 1e-10, "{q:?}");
        assert_eq!(*b, model.predict_raw(q).unwrap());
    }
    assert!(model.linear_basis(&qs[3]).unwrap().unwrap().len() == model.basis_len());
    let mut bad = qs.clone();
    bad[7][0] = f64::NAN;
    assert!(
        model
            .predict_raw_batch(&bad)
            .unwrap_err()
            .to_string()
            .contains("sample 7")
    );
}

#[test]
fn the_file_form_is_checked_before_allocating() {
    let model = spec()
        .convert(&[(-1.0, 1.0), (0.0, 1.0)], |q| Ok(rigid(q)))
        .unwrap();
    let json = serde_json::to_string(&model).unwrap();
    let back: FourierModel = serde_json::from_str(&json).unwrap();
    assert_eq!(back, model);
    // One weight too many, and one too few, for the axes.
    let long = json.replace(",\"weights\":[", ",\"weights\":[0.0,");
    assert!(serde_json::from_str::<FourierModel>(&long).is_err());
    let at = json.find("\"weights\":[").unwrap() + "\"weights\":[".len();
    let comma = at + json[at..].find(',').unwrap();
    let short = format!("{}{}", &json[..at], &json[comma + 1..]);
    assert!(serde_json::from_str::<FourierModel>(&short).is_err());
    // Axes whose tensor basis would be astronomically large are refused from the axes alone.
    let huge = format!(
        "{{\"axes\":[{}],\"weights\":[]}}",
        [r#"{"kind":"periodic","order":32}"#; 8].join(",")
    );
    let e = serde_json::from_str::<FourierModel>(&huge)
        .unwrap_err()
        .to_string();
    assert!(e.contains(&MAX_BASIS.to_string()), "{e}");
    let order = r#"{"axes":[{"kind":"periodic","order":0}],"weights":[]}"#;
    assert!(serde_json::from_str::<FourierModel>(order).is_err());
    let nan = FourierModel::new(vec![FourierAxis::Periodic { order: 1 }], vec![f64::NAN; 36]);
    assert!(nan.is_err());
    let range = FourierAxis::Polynomial {
        degree: 1,
        lo: 1.0,
        hi: 1.0,
    };
    assert!(FourierModel::identity(vec![range]).is_err());
}
