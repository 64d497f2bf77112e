//! Kernel ridge regression as a residual learner: a periodic local function learned to the
//! noise, hyper-parameters chosen from the data, derivatives, save and load, refusals; and the
//! core's `Corrected` composition of a global model and a residual with its exact Jacobian.

use kinedec_core::{
    CoreError, Corrected, Correction, GlobalModel, PoseJacobian, ResidualModel, Result,
    position_residuals,
};
use kinedec_learners::{InputKind, KernelRidgeSpec};
use kinedec_lie::{Se3, Vector3};
use nalgebra::Matrix6xX;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A local bump in two angles that wraps around ±π, plus a linear input.
fn local(x: &[f64]) -> Vec<f64> {
    let bump = (-(2.0 - 2.0 * (x[0] - 3.0).cos()) / 0.3).exp();
    vec![
        1e-3 * bump * x[1].cos(),
        5e-4 * (x[0] + x[1]).sin() + 1e-4 * x[2],
    ]
}

fn samples(count: usize, seed: u64, noise: f64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
    let xs: Vec<Vec<f64>> = (0..count)
        .map(|_| {
            vec![
                r.random_range(-7.0..7.0),
                r.random_range(-7.0..7.0),
                r.random_range(-1.0..1.0),
            ]
        })
        .collect();
    let ys = xs
        .iter()
        .map(|x| {
            local(x)
                .into_iter()
                .map(|v| v + noise * (r.random::<f64>() - 0.5))
                .collect()
        })
        .collect();
    (xs, ys)
}

fn spec() -> KernelRidgeSpec {
    KernelRidgeSpec::new(vec![InputKind::Angle, InputKind::Angle, InputKind::Linear])
}

#[test]
fn a_periodic_local_function_is_learned_over_more_than_two_pi() {
    let (xs, ys) = samples(600, 1, 2e-5);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let model = spec().fit(&xs, &ys, &mut rng).expect("fits");
    let (tx, ty) = samples(200, 3, 0.0);
    let rms = |f: &dyn Fn(&[f64]) -> Vec<f64>| {
        let ss: f64 = tx
            .iter()
            .zip(&ty)
            .map(|(x, y)| {
                f(x).iter()
                    .zip(y)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
            })
            .sum();
        (ss / tx.len() as f64).sqrt()
    };
    let signal = rms(&|_| vec![0.0, 0.0]);
    let error = rms(&|x| model.predict(x).expect("predict"));
    assert!(
        error < 0.1 * signal,
        "held-out RMS {error:e} against a signal of {signal:e}"
    );
    // The selection stayed inside the candidates and says how it went.
    assert!(spec().length_scales.contains(&model.length_scale()));
    assert!(spec().regularisers.contains(&model.regulariser()));
    assert!(model.loo_rms() > 0.0 && model.loo_rms() < signal);
    // Periodic: the same angle one turn on is the same prediction.
    let x = [0.4, -1.2, 0.3];
    let shifted = [
        0.4 + std::f64::consts::TAU,
        -1.2 - 2.0 * std::f64::consts::TAU,
        0.3,
    ];
    let (a, b) = (
        model.predict(&x).expect("a"),
        model.predict(&shifted).expect("b"),
    );
    assert!((a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15);
}

#[test]
fn the_selection_is_seeded_the_jacobian_exact_and_the_model_saved() {
    let (xs, ys) = samples(300, 4, 1e-5);
    let mut small = spec();
    small.selection_samples = 100;
    let fit = |seed| {
        small
            .fit(&xs, &ys, &mut Xoshiro256PlusPlus::seed_from_u64(seed))
            .expect("fits")
    };
    assert_eq!(fit(5), fit(5), "same seed, same model");
    let model = fit(5);
    let x = [2.9, 0.7, -0.4];
    let jac = model.jacobian(&x).expect("jacobian");
    let h = 1e-6;
    for i in 0..3 {
        let (mut p, mut m) = (x, x);
        p[i] += h;
        m[i] -= h;
        let (a, b) = (model.predict(&p).expect("+"), model.predict(&m).expect("-"));
        for o in 0..2 {
            let fd = (a[o] - b[o]) / (2.0 * h);
            assert!(
                (jac[o * 3 + i] - fd).abs() < 1e-9 * (1.0 + fd.abs()),
                "∂{o}/∂{i}: {} against {fd}",
                jac[o * 3 + i]
            );
        }
    }
    let text = serde_json::to_string(&model).expect("save");
    let back: kinedec_learners::KernelRidgeModel = serde_json::from_str(&text).expect("load");
    assert_eq!(back, model);
    // A saved model whose sizes disagree is refused on load.
    let mut value: serde_json::Value = serde_json::from_str(&text).expect("json");
    value["weights"].as_array_mut().expect("array").pop();
    let err = serde_json::from_value::<kinedec_learners::KernelRidgeModel>(value)
        .expect_err("short weights");
    assert!(err.to_string().contains("weights"), "{err}");
}

#[test]
fn bad_data_and_settings_are_errors() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
    let (xs, ys) = samples(20, 7, 0.0);
    let mut nan = xs.clone();
    nan[4][1] = f64::NAN;
    let err = spec().fit(&nan, &ys, &mut rng).expect_err("NaN");
    assert!(err.to_string().contains("input 4"), "{err}");
    let err = spec()
        .fit(&xs[..1], &ys[..1], &mut rng)
        .expect_err("one sample");
    assert!(err.to_string().contains("at least 2"), "{err}");
    assert!(matches!(
        spec().fit(&xs, &ys[..5], &mut rng),
        Err(CoreError::WrongLength {
            got: 5,
            expected: 20,
            ..
        })
    ));
    let mut capped = spec();
    capped.max_samples = 10;
    let err = capped.fit(&xs, &ys, &mut rng).expect_err("too many");
    assert!(err.to_string().contains("max_samples 10"), "{err}");
    let mut bad = spec();
    bad.length_scales = vec![0.5, -1.0];
    assert!(bad.fit(&xs, &ys, &mut rng).is_err());
}

/// A planar 2R arm (links 1 and 0.5 m) as a global model.
struct Planar;

impl GlobalModel for Planar {
    fn dof(&self) -> usize {
        2
    }

    fn pose(&self, q: &[f64]) -> Result<Se3> {
        let x = |l| Se3::from_translation(Vector3::new(l, 0.0, 0.0));
        Ok(Se3::from_rotation_z(q[0]) * x(1.0) * Se3::from_rotation_z(q[1]) * x(0.5))
    }

    fn pose_jacobian(&self, q: &[f64]) -> Result<PoseJacobian> {
        let pose = self.pose(q)?;
        let p = pose.translation();
        let elbow = Vector3::new(q[0].cos(), q[0].sin(), 0.0);
        let mut jac = Matrix6xX::zeros(2);
        for (c, o) in [Vector3::zeros(), elbow].iter().enumerate() {
            let w = Vector3::z();
            jac.fixed_view_mut::<3, 1>(0, c).copy_from(&w);
            jac.fixed_view_mut::<3, 1>(3, c)
                .copy_from(&w.cross(&(p - o)));
        }
        Ok(PoseJacobian {
            pose,
            jacobian: jac,
        })
    }
}

/// A smooth residual of 6 outputs in 2 angles, with its exact Jacobian.
struct Wobble;

impl ResidualModel for Wobble {
    fn inputs(&self) -> usize {
        2
    }
    fn outputs(&self) -> usize {
        6
    }
    fn predict(&self, x: &[f64]) -> Result<Vec<f64>> {
        let (a, b) = (x[0], x[1]);
        Ok(vec![
            0.01 * a.sin(),
            0.02 * b.cos(),
            0.03 * (a + b).sin(),
            1e-3 * a.cos(),
            2e-3 * b.sin(),
            3e-3 * (a - b).cos(),
        ])
    }
    fn jacobian(&self, x: &[f64]) -> Result<Vec<f64>> {
        let (a, b) = (x[0], x[1]);
        Ok(vec![
            0.01 * a.cos(),
            0.0,
            0.0,
            -0.02 * b.sin(),
            0.03 * (a + b).cos(),
            0.03 * (a + b).cos(),
            -1e-3 * a.sin(),
            0.0,
            0.0,
            2e-3 * b.cos(),
            -3e-3 * (a - b).sin(),
            3e-3 * (a - b).sin(),
        ])
    }
}

#[test]
fn a_corrected_model_adds_the_residual_and_differentiates_exactly() {
    let q = [0.7, -0.4];
    let model = Corrected::new(Planar, Wobble, Correction::Pose).expect("composes");
    let pose = model.predict(&q).expect("pose");
    let r = Wobble.predict(&q).expect("r");
    let g = Planar.pose(&q).expect("g");
    let expected_p = g.translation() + Vector3::new(r[3], r[4], r[5]);
    assert!((pose.translation() - expected_p).norm() < 1e-15);
    let jac = model.jacobian(&q).expect("jacobian");
    let h = 1e-6;
    for c in 0..2 {
        let (mut p, mut m) = (q, q);
        p[c] += h;
        m[c] -= h;
        let (a, b) = (model.predict(&p).expect("+"), model.predict(&m).expect("-"));
        let v = (a.translation() - b.translation()) / (2.0 * h);
        // ω from dR·Rᵀ.
        let dr = (a.rotation() - b.rotation()) / (2.0 * h);
        let w = kinedec_lie::so3::vee(&(dr * pose.rotation().transpose()));
        for i in 0..3 {
            assert!((jac.get(i, c) - w[i]).abs() < 1e-8, "ω{i} of joint {c}");
            assert!((jac.get(3 + i, c) - v[i]).abs() < 1e-8, "v{i} of joint {c}");
        }
    }
    // Residual targets of the global model against measured positions are what a position
    // correction is fitted to, and adding them back reproduces the measurements.
    let measured = [expected_p];
    let targets = position_residuals(&Planar, &[q.to_vec()], &measured).expect("targets");
    assert!((targets[0][0] - r[3]).abs() < 1e-15 && (targets[0][2] - r[5]).abs() < 1e-15);
    assert!(Corrected::new(Planar, Wobble, Correction::Position).is_err());
}
