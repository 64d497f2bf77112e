//! Calibration: exact recovery of a perturbed rigid arm from noise-free poses, the rank of the
//! identifiable parameters, graceful degradation with noise, the bias left on an arm that is
//! not rigid, the learner seam, and errors.

use kinedec_calib::{CalibError, CalibOptions, CalibSpec, calibrate};
use kinedec_chain::{
    Compliance, Kinematics, NonRigid, NonRigidEffects, ObservationNoise, SerialChain, Simulated,
};
use kinedec_core::{Blocks, LearnOptions, PoseModel, learn};
use kinedec_lie::Se3;
use kinedec_robot::Robot;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

fn configs(chain: &SerialChain, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut r = rng(seed);
    (0..count)
        .map(|_| chain.random_configuration(&mut r).expect("bounded"))
        .collect()
}

/// Largest position (m) and orientation (rad) differences of two models on `qs`.
fn max_errors(a: &impl Kinematics, b: &impl Kinematics, qs: &[Vec<f64>]) -> (f64, f64) {
    qs.iter().fold((0.0f64, 0.0f64), |(p, o), q| {
        let (ta, tb) = (a.fk(q).expect("fk"), b.fk(q).expect("fk"));
        (
            p.max(ta.translation_distance(&tb)),
            o.max(ta.rotation_angle(&tb)),
        )
    })
}

/// The paper's 8-joint arm (nominal) and the real one: DH errors of 3 mm and 0.5°, joint
/// offsets included.
fn paper_arm() -> (SerialChain, SerialChain) {
    let dh = kinedec_dh::presets::paper_arm(8).expect("preset");
    let truth = dh
        .perturbed(&mut rng(11), 0.003, 0.5f64.to_radians())
        .expect("perturbed");
    (
        dh.to_chain().expect("chain"),
        truth.to_chain().expect("chain"),
    )
}

#[test]
fn noise_free_poses_of_a_perturbed_rigid_arm_give_back_its_kinematics() {
    let stanford = kinedec_dh::presets::stanford().to_chain().expect("chain");
    let cases = [
        ("paper arm, DH errors", paper_arm(), 4 * 8 + 6),
        (
            // Origins moved, rotated and axes tilted (2 mm, 0.3°).
            "paper arm, URDF errors",
            (
                paper_arm().0,
                paper_arm()
                    .0
                    .perturbed(&mut rng(5), 0.002, 0.3f64.to_radians())
                    .expect("perturbed"),
            ),
            4 * 8 + 6,
        ),
        (
            "Stanford arm (one prismatic joint)",
            (
                stanford.clone(),
                stanford
                    .perturbed(&mut rng(6), 0.004, 1f64.to_radians())
                    .expect("perturbed"),
            ),
            // 4 per revolute joint, 2 per prismatic joint, 6 for the base (Everett).
            4 * 5 + 2 + 6,
        ),
    ];
    for (name, (nominal, truth), minimal) in cases {
        let train = configs(&nominal, 40, 1);
        let poses: Vec<Se3> = train.iter().map(|q| truth.fk(q).expect("fk")).collect();
        let test = configs(&nominal, 200, 2);
        let (before, _) = max_errors(&nominal, &truth, &test);
        assert!(before > 1e-3, "{name}: the nominal model is {before} m off");
        let c = calibrate(&nominal, &train, &poses, &CalibOptions::default()).expect("calibrates");
        let (p, o) = max_errors(&c.chain, &truth, &test);
        assert!(
            p < 1e-9 && o < 1e-9,
            "{name}: {p} m, {o} rad after {:?}",
            c.report
        );
        assert!(c.report.converged, "{name}: {:?}", c.report);
        assert_eq!(c.report.parameters, 6 * (nominal.dof() + 1));
        assert_eq!(c.report.identifiable, minimal, "{name}: {:?}", c.report);
        assert!(c.report.rms_position < 1e-10, "{name}: {:?}", c.report);
    }
}

/// Mean test position error (m) of a calibration from `count` poses with noise `sigma`
/// (metres; `sigma / 0.1 m` radians of orientation noise).
fn noisy_error(count: usize, sigma: f64, seed: u64) -> f64 {
    let (nominal, truth) = paper_arm();
    let noise = ObservationNoise {
        position_sigma: sigma,
        orientation_sigma: sigma / 0.1,
    };
    let mut sim = Simulated::with_noise(truth.clone(), noise, seed).expect("noise");
    let train = configs(&nominal, count, seed + 100);
    let poses: Vec<Se3> = train
        .iter()
        .map(|q| sim.move_and_observe(q).expect("moves"))
        .collect();
    let c = calibrate(&nominal, &train, &poses, &CalibOptions::default()).expect("calibrates");
    let test = configs(&nominal, 300, 3);
    test.iter()
        .map(|q| {
            c.chain
                .fk(q)
                .expect("fk")
                .translation_distance(&truth.fk(q).expect("fk"))
        })
        .sum::<f64>()
        / test.len() as f64
}

#[test]
fn noise_degrades_the_calibration_gracefully() {
    // 1 mm (and 0.57°) of noise per axis: the calibrated model is within the noise, ten
    // times less noise gives a model about ten times better, and more poses help.
    let coarse = noisy_error(50, 1e-3, 1);
    let fine = noisy_error(50, 1e-4, 1);
    let more = noisy_error(400, 1e-3, 1);
    assert!(coarse < 1e-3, "{coarse} m from 50 poses at 1 mm");
    assert!(
        (fine / coarse - 0.1).abs() < 0.02,
        "{fine} against {coarse}"
    );
    assert!(
        more < 0.5 * coarse,
        "400 poses {more} m, 50 poses {coarse} m"
    );
}

#[test]
fn an_arm_that_is_not_rigid_keeps_a_bias_no_geometry_removes() {
    let (nominal, truth) = paper_arm();
    let compliance = Compliance::lumped(&truth, &[2.0; 8], &[Some(2.0e4); 8]);
    let arm = NonRigid::new(
        truth,
        NonRigidEffects {
            couplings: vec![],
            compliance: Some(compliance),
        },
    )
    .expect("valid");
    let fit = |count: usize| {
        let train = configs(&nominal, count, 4);
        let poses: Vec<Se3> = train.iter().map(|q| arm.fk(q).expect("fk")).collect();
        calibrate(&nominal, &train, &poses, &CalibOptions::default()).expect("calibrates")
    };
    let (few, many) = (fit(60), fit(600));
    // Noise-free poses, yet the residual stays far above rounding, and ten times the poses
    // do not remove it: a bias floor.
    assert!(few.report.rms_position > 1e-5, "{:?}", few.report);
    assert!(
        many.report.rms_position > 0.5 * few.report.rms_position,
        "{:?} against {:?}",
        many.report,
        few.report
    );
}

#[test]
fn calibration_is_a_learner_behind_the_core_seam() {
    let (nominal, truth) = paper_arm();
    let mut robot = Simulated::new(truth.clone());
    let spec = CalibSpec::new(nominal.clone(), 30);
    let model = learn(
        &mut robot,
        std::slice::from_ref(&spec),
        &LearnOptions::new(Blocks::single(8).expect("blocks")),
        &mut rng(9),
    )
    .expect("learns");
    assert_eq!(model.samples(), 30);
    for q in configs(&nominal, 50, 8) {
        let d = model.predict(&q).expect("predicts");
        let t = truth.fk(&q).expect("fk");
        assert!(d.translation_distance(&t) < 1e-9 && d.rotation_angle(&t) < 1e-9);
    }
    // The raw Jacobian is the derivative of the raw prediction.
    let m = &model.models()[0];
    let q = [0.1, -0.2, 0.3, 0.05, -0.4, 0.2, 0.0, 0.3];
    let j = m.jacobian_raw(&q).expect("jacobian");
    for c in 0..8 {
        let (mut qp, mut qm) = (q, q);
        qp[c] += 1e-6;
        qm[c] -= 1e-6;
        let (vp, vm) = (
            m.predict_raw(&qp).expect("p"),
            m.predict_raw(&qm).expect("p"),
        );
        for r in 0..12 {
            let fd = (vp[r] - vm[r]) / 2e-6;
            assert!(
                (j.get(r, c) - fd).abs() < 1e-7,
                "[{r},{c}] {} {fd}",
                j.get(r, c)
            );
        }
    }
    // The fitted model and its spec are JSON data: read back, they predict the same.
    let text = serde_json::to_string(m).expect("json");
    let back: kinedec_calib::CalibModel = serde_json::from_str(&text).expect("read back");
    assert_eq!(
        back.predict_raw(&q).expect("p"),
        m.predict_raw(&q).expect("p")
    );
    let spec_text = serde_json::to_string(&spec).expect("json");
    assert_eq!(
        serde_json::from_str::<CalibSpec>(&spec_text).expect("spec"),
        spec
    );
    // A block of fewer joints is refused, naming both sizes.
    let err = learn(
        &mut Simulated::new(truth),
        &[spec],
        &LearnOptions::new(Blocks::from_sizes(&[4, 4]).expect("blocks")),
        &mut rng(9),
    )
    .expect_err("two blocks");
    let msg = err.to_string();
    assert!(
        msg.contains("whole chain of 8 joints, not a block of 4"),
        "{msg}"
    );
}

#[test]
fn bad_observations_and_options_are_errors() {
    let (nominal, _) = paper_arm();
    let q = vec![vec![0.0; 8]];
    let t = vec![Se3::identity()];
    let o = CalibOptions::default();
    assert_eq!(
        calibrate(&nominal, &[], &[], &o),
        Err(CalibError::NoObservations)
    );
    assert!(matches!(
        calibrate(&nominal, &q, &[], &o),
        Err(CalibError::WrongLength {
            got: 0,
            expected: 1,
            ..
        })
    ));
    assert!(matches!(
        calibrate(&nominal, &[vec![0.0; 7]], &t, &o),
        Err(CalibError::WrongLength {
            got: 7,
            expected: 8,
            ..
        })
    ));
    let mut nan = q.clone();
    nan[0][3] = f64::NAN;
    let err = calibrate(&nominal, &nan, &t, &o).expect_err("NaN joint");
    assert!(
        err.to_string().contains("joint 4 of observation 0"),
        "{err}"
    );
    let bad = Se3::from_parts_unchecked(
        *Se3::identity().rotation(),
        [f64::INFINITY, 0.0, 0.0].into(),
    );
    assert!(matches!(
        calibrate(&nominal, &q, &[bad], &o),
        Err(CalibError::NonFinite { .. })
    ));
    for (field, opts) in [
        (
            "orientation_weight",
            CalibOptions {
                orientation_weight: 0.0,
                ..o
            },
        ),
        (
            "rank_tolerance",
            CalibOptions {
                rank_tolerance: 1.5,
                ..o
            },
        ),
        (
            "step_tolerance",
            CalibOptions {
                step_tolerance: f64::NAN,
                ..o
            },
        ),
        (
            "max_iterations",
            CalibOptions {
                max_iterations: 0,
                ..o
            },
        ),
    ] {
        match calibrate(&nominal, &q, &t, &opts) {
            Err(CalibError::InvalidOption { name, .. }) => assert_eq!(name, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}
