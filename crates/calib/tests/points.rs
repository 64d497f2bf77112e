//! Calibration from reflector positions: a tracker metres away and turned, the probe offset
//! unknown, one or three reflectors, a gravity-compliance term, weights, and refusals.

use kinedec_calib::{
    CalibError, GravityTerm, PointCalibOptions, PointFit, PointObservations, calibrate_points,
    rigid_alignment,
};
use kinedec_chain::{Compliance, Kinematics, NonRigid, NonRigidEffects, SerialChain, xyz_rpy};
use kinedec_lie::{Se3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

fn ur10() -> SerialChain {
    kinedec_dh::presets::ur10().to_chain().expect("chain")
}

/// Random configurations over ±π on every joint (the UR10's limits are wider still).
fn configs(count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut r = rng(seed);
    (0..count)
        .map(|_| (0..6).map(|_| r.random_range(-3.1..3.1)).collect())
        .collect()
}

/// A tracker 3 m away, turned by about 100° about a tilted axis.
fn tracker() -> Se3 {
    xyz_rpy([0.4, -3.1, 0.2], [0.3, -0.2, 1.8])
}

/// Reflector positions `tracker · truth(q) · p` of `arm` at `qs`.
fn measure(
    arm: &impl Kinematics,
    qs: &[Vec<f64>],
    probes: &[Vector3<f64>],
) -> Vec<Vec<Vector3<f64>>> {
    qs.iter()
        .map(|q| {
            let t = tracker() * arm.fk(q).expect("fk");
            probes.iter().map(|p| t.transform_point(p)).collect()
        })
        .collect()
}

fn worst_error(
    c: &kinedec_calib::PointCalibration,
    arm: &impl Kinematics,
    qs: &[Vec<f64>],
    probes: &[Vector3<f64>],
) -> f64 {
    let truth = measure(arm, qs, probes);
    qs.iter()
        .zip(&truth)
        .flat_map(|(q, ys)| {
            ys.iter()
                .enumerate()
                .map(move |(k, y)| (c.position(q, k).expect("position") - y).norm())
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_frames_of_a_nominal_arm_are_found_from_a_far_turned_tracker() {
    let arm = ur10();
    let probe = [Vector3::new(0.01, -0.02, 0.11)];
    let qs = configs(40, 1);
    let points = measure(&arm, &qs, &probe);
    let data = PointObservations {
        joints: &qs,
        points: &points,
        sigmas: None,
    };
    let c = calibrate_points(&arm, &data, &PointCalibOptions::new(PointFit::Frames))
        .expect("calibrates");
    assert!(
        c.report.rms_start < 1e-9,
        "closed-form start: {:e} m",
        c.report.rms_start
    );
    assert!((Vector3::from(c.probes[0]) - probe[0]).norm() < 1e-9);
    assert!(c.tracker.translation_distance(&tracker()) < 1e-9);
    assert!(c.tracker.rotation_angle(&tracker()) < 1e-9);
    assert!(
        !c.report.orientation_identified,
        "one reflector leaves the tip rotation free"
    );
    assert_eq!(c.report.parameters, 9);
}

#[test]
fn geometry_errors_are_identified_from_positions_of_one_or_three_reflectors() {
    let nominal = ur10();
    let truth = nominal
        .perturbed(&mut rng(7), 0.002, 0.3f64.to_radians())
        .expect("perturbed");
    let held_out = configs(50, 3);
    for probes in [
        vec![Vector3::new(0.0, 0.0, 0.1)],
        vec![
            Vector3::new(0.05, 0.0, 0.1),
            Vector3::new(-0.03, 0.04, 0.08),
            Vector3::new(0.0, -0.05, 0.12),
        ],
    ] {
        let qs = configs(120, 2);
        let points = measure(&truth, &qs, &probes);
        let data = PointObservations {
            joints: &qs,
            points: &points,
            sigmas: None,
        };
        let frames = calibrate_points(&nominal, &data, &PointCalibOptions::new(PointFit::Frames))
            .expect("frames");
        let c = calibrate_points(&nominal, &data, &PointCalibOptions::new(PointFit::Geometry))
            .expect("geometry");
        let before = worst_error(&frames, &truth, &held_out, &probes);
        let after = worst_error(&c, &truth, &held_out, &probes);
        assert!(before > 1e-3, "the errors are visible: {before:e} m");
        assert!(
            after < 1e-8,
            "{} reflectors: {after:e} m left",
            probes.len()
        );
        assert_eq!(c.report.orientation_identified, probes.len() == 3);
    }
}

#[test]
fn a_gravity_term_takes_up_the_joint_deflections_a_rigid_chain_cannot() {
    let nominal = ur10();
    let masses = GravityTerm::UR10_MASSES;
    let stiffness = [None, Some(2.0e4), Some(1.0e4), Some(3.0e3), None, None];
    let arm = NonRigid::new(
        nominal.clone(),
        NonRigidEffects {
            couplings: vec![],
            compliance: Some(Compliance::lumped(&nominal, &masses, &stiffness)),
        },
    )
    .expect("arm");
    let probe = [Vector3::new(0.0, 0.0, 0.1)];
    let qs = configs(150, 4);
    let points = measure(&arm, &qs, &probe);
    let data = PointObservations {
        joints: &qs,
        points: &points,
        sigmas: None,
    };
    let held_out = configs(50, 5);
    let rigid = calibrate_points(&nominal, &data, &PointCalibOptions::new(PointFit::Geometry))
        .expect("rigid");
    let mut options = PointCalibOptions::new(PointFit::Geometry);
    options.gravity = Some(GravityTerm {
        joints: vec![1, 2, 3],
        masses: masses.to_vec(),
    });
    let c = calibrate_points(&nominal, &data, &options).expect("with gravity");
    let (bias, exact) = (
        worst_error(&rigid, &arm, &held_out, &probe),
        worst_error(&c, &arm, &held_out, &probe),
    );
    assert!(bias > 1e-4, "a rigid chain keeps a bias: {bias:e} m");
    assert!(exact < 1e-8, "the gravity term removes it: {exact:e} m");
    let fitted = c.gravity.as_ref().expect("term").compliance().to_vec();
    for (c, k) in fitted.iter().zip([2.0e4, 1.0e4, 3.0e3]) {
        assert!((c * k - 1.0).abs() < 1e-6, "compliance {c:e} against 1/{k}");
    }
}

#[test]
fn standard_deviations_weight_the_samples() {
    // Half the samples carry 5 mm of error in x and say so; weighted, they barely count.
    let nominal = ur10();
    let probe = [Vector3::new(0.0, 0.0, 0.1)];
    let qs = configs(80, 6);
    let mut points = measure(&nominal, &qs, &probe);
    let mut sigmas = vec![vec![Vector3::new(1e-5, 1e-5, 1e-5)]; qs.len()];
    for s in (0..qs.len()).step_by(2) {
        points[s][0].x += 0.005;
        sigmas[s][0].x = 1.0;
    }
    let fit = |sigmas| {
        let data = PointObservations {
            joints: &qs,
            points: &points,
            sigmas,
        };
        let c = calibrate_points(&nominal, &data, &PointCalibOptions::new(PointFit::Frames))
            .expect("calibrates");
        worst_error(&c, &nominal, &qs[1..2], &probe)
    };
    let (plain, weighted) = (fit(None), fit(Some(&sigmas[..])));
    assert!(plain > 1e-3, "unweighted, the bad half pulls: {plain:e} m");
    assert!(weighted < 1e-4, "weighted: {weighted:e} m");
}

#[test]
fn bad_data_and_degenerate_alignments_are_errors() {
    let nominal = ur10();
    let qs = configs(10, 8);
    let points = measure(&nominal, &qs, &[Vector3::zeros()]);
    let options = PointCalibOptions::new(PointFit::Frames);
    let run = |joints: &[Vec<f64>], points: &[Vec<Vector3<f64>>], sigmas| {
        calibrate_points(
            &nominal,
            &PointObservations {
                joints,
                points,
                sigmas,
            },
            &options,
        )
    };
    assert!(matches!(
        run(&[], &[], None),
        Err(CalibError::NoObservations)
    ));
    assert!(matches!(
        run(&qs, &points[..9], None),
        Err(CalibError::WrongLength {
            got: 9,
            expected: 10,
            ..
        })
    ));
    let mut nan = points.clone();
    nan[3][0].y = f64::NAN;
    let err = run(&qs, &nan, None).expect_err("NaN");
    assert!(err.to_string().contains("observation 3"), "{err}");
    let zero = vec![vec![Vector3::zeros()]; qs.len()];
    assert!(matches!(
        run(&qs, &points, Some(&zero)),
        Err(CalibError::InvalidOption { name: "sigmas", .. })
    ));
    let mut bad = options.clone();
    bad.gravity = Some(GravityTerm {
        joints: vec![6],
        masses: vec![1.0; 6],
    });
    let err = calibrate_points(
        &nominal,
        &PointObservations {
            joints: &qs,
            points: &points,
            sigmas: None,
        },
        &bad,
    )
    .expect_err("joint 6");
    assert!(matches!(err, CalibError::BadGravityTerm(_)), "{err}");
    let line: Vec<Vector3<f64>> = (0..5)
        .map(|i| Vector3::new(f64::from(i), 0.0, 0.0))
        .collect();
    assert!(matches!(
        rigid_alignment(&line, &line),
        Err(CalibError::Degenerate(_))
    ));
}

#[test]
fn a_position_calibration_is_a_pose_model_with_the_derivative_of_its_reflector() {
    use kinedec_core::PoseModel;
    let nominal = ur10();
    let masses = GravityTerm::UR10_MASSES;
    let stiffness = [None, Some(2.0e4), Some(1.0e4), Some(3.0e3), None, None];
    let arm = NonRigid::new(
        nominal.clone(),
        NonRigidEffects {
            couplings: vec![],
            compliance: Some(Compliance::lumped(&nominal, &masses, &stiffness)),
        },
    )
    .expect("arm");
    let probe = [Vector3::new(0.02, 0.0, 0.1)];
    let qs = configs(60, 9);
    let points = measure(&arm, &qs, &probe);
    let mut options = PointCalibOptions::new(PointFit::Geometry);
    options.gravity = Some(GravityTerm {
        joints: vec![1, 2],
        masses: masses.to_vec(),
    });
    let data = PointObservations {
        joints: &qs,
        points: &points,
        sigmas: None,
    };
    let c = calibrate_points(&nominal, &data, &options).expect("calibrates");
    let q = [0.3, -1.1, 0.8, -0.4, 1.2, 0.5];
    let raw = c.predict_raw(&q).expect("raw");
    let p = c.position(&q, 0).expect("position");
    assert!((Vector3::new(raw[9], raw[10], raw[11]) - p).norm() < 1e-12);
    let jac = c.jacobian_raw(&q).expect("jacobian");
    let h = 1e-6;
    for col in 0..6 {
        let (mut plus, mut minus) = (q, q);
        plus[col] += h;
        minus[col] -= h;
        let (a, b) = (
            c.predict_raw(&plus).expect("+"),
            c.predict_raw(&minus).expect("-"),
        );
        for r in 0..12 {
            let fd = (a[r] - b[r]) / (2.0 * h);
            assert!(
                (jac.get(r, col) - fd).abs() < 1e-7,
                "entry ({r}, {col}): {} against {fd}",
                jac.get(r, col)
            );
        }
    }
}
