//! The free-observation fit (`kinedec_core::fit_free`, `fit_free_from_data`) with Fourier
//! blocks on simulated rigid arms: random configurations over more than one turn per joint,
//! with and without a nominal start, poses and positions only (one to three reflectors), noise
//! averaging, the up-front refusals and the model file.

use kinedec_core::{
    Blocks, CoreError, Decomposed, FreeFitOptions, FreeObservations, Observed, PositionErrors,
    fit_free, fit_free_from_data, pose_errors, seeded_rng,
};
use kinedec_dh::{DhRobot, presets};
use kinedec_learners::{FourierModel, FourierSpec};
use kinedec_lie::{Se3, Vec12, Vector3};
use rand::{Rng, RngExt};

/// Uniform configurations over `[-span, span]` per joint.
fn configs(n: usize, dof: usize, span: f64, rng: &mut dyn Rng) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| (0..dof).map(|_| rng.random_range(-span..span)).collect())
        .collect()
}

/// Block `j`'s sub-kinematics of a DH arm (base folded into the first block, tool into the last):
/// the joints' link transforms only depend on their own joint.
fn block_function(robot: &DhRobot, blocks: &Blocks, j: usize, theta: &[f64]) -> Vec12 {
    let r = blocks.range(j);
    let mut q = vec![0.0; robot.dof()];
    q[r.clone()].copy_from_slice(theta);
    let f = robot.link_frames(&q).unwrap();
    let first = if j == 0 {
        Se3::identity()
    } else {
        f[r.start].inverse()
    };
    let last = if j + 1 == blocks.len() {
        f[f.len() - 1]
    } else {
        f[r.end]
    };
    (first * last).to_vec12()
}

fn nominal_model(
    robot: &DhRobot,
    blocks: &Blocks,
    ranges: &[(f64, f64)],
) -> Decomposed<FourierModel> {
    FourierSpec::decomposed_from(&[FourierSpec::new(1)], blocks, ranges, |j, t| {
        Ok(block_function(robot, blocks, j, t))
    })
    .unwrap()
}

fn template(blocks: &Blocks, ranges: &[(f64, f64)]) -> Decomposed<FourierModel> {
    FourierSpec::decomposed(&[FourierSpec::new(1)], blocks, ranges).unwrap()
}

fn exact_options() -> FreeFitOptions {
    let mut o = FreeFitOptions::default();
    o.accept_rms = Some(1e-8);
    o.tolerance = 0.0;
    o.sweeps = 400;
    o
}

/// The largest position error of `model` against `robot` on `qs` (metres).
fn max_position_error(model: &Decomposed<FourierModel>, robot: &DhRobot, qs: &[Vec<f64>]) -> f64 {
    qs.iter()
        .map(|q| (model.predict_position(q).unwrap() - robot.fk(q).unwrap().translation()).norm())
        .fold(0.0, f64::max)
}

/// A UR5e-like arm: the UR5's table with a 0.1 m tool along the flange's z axis.
fn ur5() -> DhRobot {
    presets::ur5()
        .with_tool(&Se3::from_translation(Vector3::new(0.0, 0.0, 0.1)))
        .unwrap()
}

#[test]
fn nominal_start_of_a_rigid_ur5_is_exact_and_a_deformed_one_is_recovered() {
    let robot = ur5();
    let blocks = Blocks::from_sizes(&[2, 2, 2]).unwrap();
    let mut rng = seeded_rng(1);
    let ranges = vec![(-7.0, 7.0); 6];
    // The conversion alone reproduces the arm everywhere, far outside one turn.
    let model = nominal_model(&robot, &blocks, &ranges);
    let test = configs(50, 6, 9.0, &mut rng);
    assert!(max_position_error(&model, &robot, &test) < 1e-12);
    // A deformed arm (other link lengths, offsets) from the nominal start, full poses.
    let truth = robot.perturbed(&mut seeded_rng(2), 0.01, 0.01).unwrap();
    let train = configs(300, 6, 7.0, &mut rng);
    let poses: Vec<Se3> = train.iter().map(|q| truth.fk(q).unwrap()).collect();
    let data = FreeObservations::poses(train, poses).unwrap();
    let mut model = nominal_model(&robot, &blocks, &ranges);
    let before = max_position_error(&model, &truth, &test);
    let report = fit_free(&mut model, &data, &exact_options()).unwrap();
    let after = max_position_error(&model, &truth, &test);
    assert!(before > 1e-3, "the deformation moves the arm: {before}");
    assert!(after < 1e-7, "{after} m after {report:?}");
    assert!(
        report.rms_after < 1e-8 && report.rms_before > 1e-4,
        "{report:?}"
    );
    assert_eq!(model.observed(), &Observed::Pose);
}

#[test]
fn paper_arm_from_the_data_alone_positions_only_over_two_turns() {
    let robot = presets::paper_arm(4).unwrap();
    let blocks = Blocks::from_sizes(&[1; 4]).unwrap();
    let mut rng = seeded_rng(3);
    let train = configs(200, 4, 6.5, &mut rng);
    let points: Vec<Vec<Vector3<f64>>> = train
        .iter()
        .map(|q| vec![*robot.fk(q).unwrap().translation()])
        .collect();
    let data = FreeObservations::positions(train, points).unwrap();
    let mut model = template(&blocks, &data.joint_spans());
    let report =
        fit_free_from_data(&mut model, &data, &exact_options(), &mut seeded_rng(4)).unwrap();
    let test = configs(100, 4, 10.0, &mut rng);
    let err = max_position_error(&model, &robot, &test);
    assert!(err < 1e-6, "{err} m; {report:?}");
    // One reflector: the last link's orientation is not learned, and is never reported.
    assert!(!model.observed().orientation_determined());
    let poses: Vec<Se3> = test.iter().map(|q| robot.fk(q).unwrap()).collect();
    let pose_data = FreeObservations::poses(test, poses).unwrap();
    assert!(pose_errors(&model, &pose_data).is_err());
    let (stats, _) = PositionErrors::of(&model, &pose_data).unwrap();
    assert!(stats.max < 1e-6, "{stats:?}");
}

/// Three reflectors on the last link of a 3-joint arm, fitted from the data alone: every
/// reflector's position is predicted, and three of them fix the last link's orientation.
#[test]
fn three_reflectors_are_all_used_and_fix_the_orientation() {
    let robot = presets::paper_arm(3).unwrap();
    let blocks = Blocks::from_sizes(&[1, 1, 1]).unwrap();
    let offsets = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(0.05, 0.0, 0.02),
        Vector3::new(0.0, 0.04, -0.03),
    ];
    let mut rng = seeded_rng(5);
    let observe = |q: &[f64]| -> Vec<Vector3<f64>> {
        let t = robot.fk(q).unwrap();
        offsets.iter().map(|o| t.transform_point(o)).collect()
    };
    let train = configs(150, 3, 7.0, &mut rng);
    let points = train.iter().map(|q| observe(q)).collect();
    let data = FreeObservations::positions(train, points).unwrap();
    let mut model = template(&blocks, &data.joint_spans());
    fit_free_from_data(&mut model, &data, &exact_options(), &mut seeded_rng(6)).unwrap();
    assert!(model.observed().orientation_determined());
    let Observed::Positions { points } = model.observed() else {
        panic!("a positions-only model");
    };
    // The fitted offsets keep the reflectors' distances.
    let d12 = (offsets[1] - offsets[0]).norm();
    assert!((points[1][0] - d12).abs() < 1e-9, "{points:?}");
    for q in configs(40, 3, 12.0, &mut rng) {
        let truth = observe(&q);
        for (p, t) in model.predict_points(&q).unwrap().iter().zip(&truth) {
            assert!((p - t).norm() < 1e-6, "{p} vs {t}");
        }
        // The orientation is the triangle's frame: its rotation relative to the true flange
        // is one constant everywhere.
        let relative = |q: &[f64]| {
            let p = model.predict(q).unwrap();
            robot.fk(q).unwrap().rotation().transpose() * p.rotation()
        };
        let q2 = [q[0] + 2.0, -q[1], 0.5 * q[2]];
        assert!((relative(&q) - relative(&q2)).norm() < 1e-6);
    }
}

/// Averaging: 1 mm position noise on 1500 samples of a 3-joint arm leaves a model far better
/// than one measurement.
#[test]
fn noise_is_averaged_out() {
    let robot = presets::paper_arm(3).unwrap();
    let blocks = Blocks::from_sizes(&[1, 1, 1]).unwrap();
    let mut rng = seeded_rng(7);
    let train = configs(1500, 3, 6.5, &mut rng);
    let noise = |rng: &mut dyn Rng| {
        let g = |rng: &mut dyn Rng| {
            // Sum of 12 uniforms: unit variance, near-Gaussian.
            (0..12).map(|_| rng.random_range(0.0..1.0)).sum::<f64>() - 6.0
        };
        1e-3 * Vector3::new(g(rng), g(rng), g(rng))
    };
    let points = train
        .iter()
        .map(|q| vec![robot.fk(q).unwrap().translation() + noise(&mut rng)])
        .collect();
    let data = FreeObservations::positions(train, points).unwrap();
    let mut model = template(&blocks, &data.joint_spans());
    let report = fit_free_from_data(
        &mut model,
        &data,
        &FreeFitOptions::default(),
        &mut seeded_rng(8),
    )
    .unwrap();
    // The residual is the noise (√3 mm RMS per point) ...
    assert!(
        (report.rms_after - 3f64.sqrt() * 1e-3).abs() < 0.1e-3,
        "{report:?}"
    );
    // ... and the model is within a fraction of it.
    let test = configs(200, 3, 6.5, &mut rng);
    let mean = test
        .iter()
        .map(|q| (model.predict_position(q).unwrap() - robot.fk(q).unwrap().translation()).norm())
        .sum::<f64>()
        / test.len() as f64;
    assert!(mean < 0.25e-3, "{mean} m");
}

#[test]
fn refusals_name_the_numbers() {
    let robot = presets::paper_arm(3).unwrap();
    let blocks = Blocks::from_sizes(&[1, 1, 1]).unwrap();
    let mut rng = seeded_rng(9);
    let obs = |qs: Vec<Vec<f64>>| {
        let points = qs
            .iter()
            .map(|q| vec![*robot.fk(q).unwrap().translation()])
            .collect();
        FreeObservations::positions(qs, points).unwrap()
    };
    // 3 blocks of 36 weights, the last as 9 point coordinates: 81 weights, 24 of gauge, 57 to
    // determine from 3 equations per sample.
    let few = obs(configs(18, 3, 3.0, &mut rng));
    let mut model = template(&blocks, &few.joint_spans());
    let e = fit_free(&mut model, &few, &FreeFitOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            CoreError::TooFewSamples {
                samples: 18,
                equations: 54,
                parameters: 81,
                gauge: 24,
                identifiable: 57,
                needed: 19
            }
        ),
        "{e}"
    );
    // Joint 2 never moves: a periodic basis in it is refused, a held one accepted.
    let mut qs = configs(200, 3, 3.0, &mut rng);
    qs.iter_mut().for_each(|q| q[1] = 0.25);
    let still = obs(qs);
    let spans = still.joint_spans();
    let mut moving = template(&blocks, &[spans[0], (0.0, 1.0), spans[2]]);
    let e = fit_free(&mut moving, &still, &FreeFitOptions::default()).unwrap_err();
    assert!(
        matches!(e, CoreError::StaticJoint { joint: 1, value } if value == 0.25),
        "{e}"
    );
    assert!(e.to_string().contains("joint 2 never moves"), "{e}");
    assert_eq!(FourierSpec::held_joints(&spans), vec![1]);
    let mut held = template(&blocks, &spans);
    fit_free_from_data(&mut held, &still, &exact_options(), &mut seeded_rng(10)).unwrap();
    // Non-finite inputs are refused where the data are built.
    let bad =
        FreeObservations::positions(vec![vec![0.0, f64::NAN, 0.0]], vec![vec![Vector3::zeros()]]);
    assert!(matches!(bad, Err(CoreError::NonFinite { .. })));
    let bad = FreeObservations::positions(
        vec![vec![0.0; 3]],
        vec![vec![Vector3::new(f64::INFINITY, 0.0, 0.0)]],
    );
    assert!(matches!(bad, Err(CoreError::NonFinite { .. })));
    assert!(still.clone().with_sigmas(vec![0.0; 200]).is_err());
    assert!(model.predict_position(&[0.0, f64::NAN, 0.0]).is_err());
}

#[test]
fn the_model_file_keeps_what_was_observed_and_the_same_seed_gives_the_same_bytes() {
    let robot = presets::paper_arm(3).unwrap();
    let blocks = Blocks::from_sizes(&[1, 1, 1]).unwrap();
    let mut rng = seeded_rng(11);
    let train = configs(120, 3, 6.5, &mut rng);
    let points: Vec<Vec<Vector3<f64>>> = train
        .iter()
        .map(|q| vec![*robot.fk(q).unwrap().translation()])
        .collect();
    let data = FreeObservations::positions(train, points).unwrap();
    let fit = |seed| {
        let mut m = template(&blocks, &data.joint_spans());
        fit_free_from_data(&mut m, &data, &exact_options(), &mut seeded_rng(seed)).unwrap();
        m
    };
    let model = fit(12);
    let json = model.to_json().unwrap();
    assert_eq!(json, fit(12).to_json().unwrap());
    assert!(json.contains("\"observed\""), "{json}");
    let back = Decomposed::<FourierModel>::from_json(&json).unwrap();
    assert_eq!(back.observed(), model.observed());
    let q = [1.0, -8.0, 3.0];
    assert_eq!(
        back.predict_position(&q).unwrap(),
        model.predict_position(&q).unwrap()
    );
    // A pose model's file has no `observed` field: older files read as pose models.
    let pose = nominal_model(&robot, &blocks, &data.joint_spans());
    let json = pose.to_json().unwrap();
    assert!(!json.contains("observed"));
    assert_eq!(
        Decomposed::<FourierModel>::from_json(&json)
            .unwrap()
            .observed(),
        &Observed::Pose
    );
}
