//! Least-squares PSOM training ([`PsomFit::LeastSquares`]) on a planar 2R arm given as a plain
//! function: exactness without noise, noise averaging, validation, serde compatibility.

use kinedec_core::{LearnerSpec, PoseModel, seeded_rng};
use kinedec_learners::{AnySpec, PsomFit, PsomSamples, PsomSpec};
use kinedec_lie::{Se3, Vec12, Vector3};
use rand::RngExt;

/// A planar 2R arm with links 0.5 m and 0.3 m.
fn planar(q: &[f64]) -> Vec12 {
    (Se3::from_rotation_z(q[0])
        * Se3::from_translation(Vector3::new(0.5, 0.0, 0.0))
        * Se3::from_rotation_z(q[1])
        * Se3::from_translation(Vector3::new(0.3, 0.0, 0.0)))
    .to_vec12()
}

const RANGES: [(f64, f64); 2] = [(-1.0, 1.0), (-0.8, 0.8)];

/// Fits `spec` on targets with uniform noise of half-width `noise` on every entry; returns
/// the model and the number of training samples.
fn fit_noisy(spec: &PsomSpec, noise: f64, seed: u64) -> (kinedec_learners::PsomModel, usize) {
    let mut rng = seeded_rng(seed);
    let inputs = spec.training_inputs(&RANGES, &mut rng).unwrap();
    let targets: Vec<Vec12> = inputs
        .iter()
        .map(|q| {
            let mut t = planar(q);
            for v in &mut t {
                *v += noise * rng.random_range(-1.0..1.0);
            }
            t
        })
        .collect();
    let model = spec.fit(&RANGES, &inputs, &targets, &mut rng).unwrap();
    (model, inputs.len())
}

/// RMS error of the position entries over a fixed grid of test points.
fn rms_position_error(model: &impl PoseModel) -> f64 {
    let mut sum = 0.0;
    let mut count = 0;
    for i in 0..21 {
        for j in 0..21 {
            let q = [-1.0 + 0.1 * i as f64, -0.8 + 0.08 * j as f64];
            let (got, want) = (model.predict_raw(&q).unwrap(), planar(&q));
            for r in 9..12 {
                sum += (got[r] - want[r]).powi(2);
                count += 1;
            }
        }
    }
    (sum / count as f64).sqrt()
}

#[test]
fn random_samples_fit_the_exact_basis_exactly() {
    let spec = PsomSpec::trigonometric(3).least_squares(PsomSamples::Random(40));
    let (model, n) = fit_noisy(&spec, 0.0, 1);
    assert_eq!(n, 40);
    assert!(rms_position_error(&model) < 1e-9);
    // The inputs are uniform in the ranges and depend on the RNG.
    let mut a = seeded_rng(5);
    let mut b = seeded_rng(6);
    let xa = spec.training_inputs(&RANGES, &mut a).unwrap();
    let xb = spec.training_inputs(&RANGES, &mut b).unwrap();
    assert_ne!(xa, xb);
    for x in xa {
        assert!(x[0] >= -1.0 && x[0] <= 1.0 && x[1] >= -0.8 && x[1] <= 0.8);
    }
}

#[test]
fn least_squares_averages_noise_that_interpolation_keeps() {
    // Uniform noise of half-width 1 cm (σ ≈ 5.8 mm) on every entry; the exact basis (9 nodes)
    // leaves only the noise part of the error, which 16 samples per node should cut about
    // 4-fold against interpolation (measured 4.8 mm vs 1.3 mm RMS; assert ≥ 2.5×).
    let interp = PsomSpec::trigonometric(3);
    let ls = PsomSpec::trigonometric(3).least_squares(PsomSamples::Random(144));
    let (mi, _) = fit_noisy(&interp, 0.01, 2);
    let (ml, _) = fit_noisy(&ls, 0.01, 2);
    let (ei, el) = (rms_position_error(&mi), rms_position_error(&ml));
    assert!(ei > 2.5 * el, "interpolation {ei} vs least squares {el}");
}

#[test]
fn repeats_request_every_node_k_times() {
    let spec = PsomSpec::equidistant(3).least_squares(PsomSamples::Repeats(2));
    let x = spec.training_inputs(&RANGES, &mut seeded_rng(0)).unwrap();
    assert_eq!(x.len(), 18);
    assert_eq!(x[0], x[1]);
    assert_eq!(x[0], vec![-1.0, -0.8]);
    // Noise-free repeats: the same map as interpolation (up to the 1e-12 relative ridge).
    let (m, _) = fit_noisy(&spec, 0.0, 0);
    let (i, _) = fit_noisy(&PsomSpec::equidistant(3), 0.0, 0);
    for (a, b) in m.psom.weights().iter().zip(i.psom.weights()) {
        assert!((a - b).abs() < 1e-10);
    }
}

#[test]
fn too_few_samples_or_a_bad_ridge_are_errors() {
    let spec = PsomSpec::equidistant(4).least_squares(PsomSamples::Random(10));
    let e = spec
        .training_inputs(&RANGES, &mut seeded_rng(0))
        .unwrap_err();
    assert!(e.to_string().contains("10 samples for 16 nodes"), "{e}");
    let bad = PsomSpec::equidistant(2).with_fit(PsomFit::LeastSquares {
        samples: PsomSamples::Random(10),
        ridge: f64::NAN,
    });
    assert!(bad.training_inputs(&RANGES, &mut seeded_rng(0)).is_err());
    // Mismatched data at fit time.
    let ls = PsomSpec::equidistant(2).least_squares(PsomSamples::Random(10));
    let inputs = vec![vec![0.0, 0.0]; 10];
    let targets = vec![planar(&[0.0, 0.0]); 9];
    assert!(
        ls.fit(&RANGES, &inputs, &targets, &mut seeded_rng(0))
            .is_err()
    );
}

#[test]
fn specs_without_a_fit_field_still_read_and_new_ones_round_trip() {
    let old = r#"{"kind":"psom","nodes":[4],"kinds":["equidistant"]}"#;
    let spec: AnySpec = serde_json::from_str(old).unwrap();
    assert_eq!(spec, AnySpec::from(PsomSpec::equidistant(4)));
    assert_eq!(serde_json::to_string(&spec).unwrap(), old);
    let ls: AnySpec = PsomSpec::trigonometric(3)
        .least_squares(PsomSamples::Repeats(3))
        .into();
    let text = serde_json::to_string(&ls).unwrap();
    assert_eq!(serde_json::from_str::<AnySpec>(&text).unwrap(), ls);
    // The ridge may be omitted in hand-written files.
    let hand = r#"{"kind":"psom","nodes":[3],"kinds":["trigonometric"],
                   "fit":{"method":"least_squares","samples":{"random":50}}}"#;
    let spec = serde_json::from_str::<AnySpec>(hand).unwrap();
    let Some(p) = spec.downcast_ref::<PsomSpec>() else {
        panic!("not a PSOM spec")
    };
    assert_eq!(
        p.fit,
        PsomFit::LeastSquares {
            samples: PsomSamples::Random(50),
            ridge: kinedec_learners::DEFAULT_RIDGE
        }
    );
}
