//! Forward kinematics of `kinedec-dh` against hand-computed poses, convention equivalence,
//! link frames, the batch API, deformations and the simulated robot.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use kinedec_dh::{Convention, DhError, DhRobot, Joint, ObservationNoise, SimulatedRobot, presets};
use kinedec_lie::{Se3, Vector3};
use kinedec_robot::{Robot, RobotError};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const TOL: f64 = 1e-12;

fn assert_pose_eq(a: &Se3, b: &Se3, tol: f64) {
    let d = (a.to_homogeneous() - b.to_homogeneous()).abs().max();
    assert!(d <= tol, "poses differ by {d:e}:\n{a:?}\n{b:?}");
}

fn trans(x: f64, y: f64, z: f64) -> Se3 {
    Se3::from_translation(Vector3::new(x, y, z))
}

fn robot(convention: Convention, joints: Vec<Joint>, base: Se3, tool: Se3) -> DhRobot {
    DhRobot::new("test", convention, joints, base, tool).unwrap()
}

#[test]
fn planar_2r_arm_matches_the_textbook_formula() {
    let (l1, l2) = (0.7, 0.4);
    let arm = presets::planar(&[l1, l2]).unwrap();
    for (q1, q2) in [(0.0, 0.0), (0.3, -1.1), (FRAC_PI_2, FRAC_PI_2), (-2.5, 3.0)] {
        let pose = arm.fk(&[q1, q2]).unwrap();
        let x = l1 * f64::cos(q1) + l2 * f64::cos(q1 + q2);
        let y = l1 * f64::sin(q1) + l2 * f64::sin(q1 + q2);
        let expected = Se3::from_rotation_z(q1 + q2).compose(&Se3::identity());
        let expected = trans(x, y, 0.0) * expected;
        assert_pose_eq(&pose, &expected, TOL);
    }
}

#[test]
fn prismatic_joint_slides_along_z_with_fixed_theta() {
    // Standard DH: A = Rz(θ)·Tz(q + offset)·Tx(a)·Rx(α).
    let j = Joint::prismatic(0.3, FRAC_PI_2, FRAC_PI_2).with_offset(0.1);
    let r = robot(
        Convention::Standard,
        vec![j],
        Se3::identity(),
        Se3::identity(),
    );
    let pose = r.fk(&[0.5]).unwrap();
    // Rz(90°) maps x to y: a = 0.3 along y, d = 0.6 along z; Rx(90°) after Rz(90°).
    let expected = Se3::from_rotation_z(FRAC_PI_2)
        * trans(0.0, 0.0, 0.6)
        * trans(0.3, 0.0, 0.0)
        * Se3::from_rotation_x(FRAC_PI_2);
    assert_pose_eq(&pose, &expected, TOL);
    assert!((pose.translation() - Vector3::new(0.0, 0.3, 0.6)).norm() < TOL);
    // Modified DH: A = Rx(α)·Tx(a)·Rz(θ)·Tz(q + offset).
    let r = robot(
        Convention::Modified,
        vec![j],
        Se3::identity(),
        Se3::identity(),
    );
    let pose = r.fk(&[0.5]).unwrap();
    let expected = Se3::from_rotation_x(FRAC_PI_2)
        * trans(0.3, 0.0, 0.0)
        * Se3::from_rotation_z(FRAC_PI_2)
        * trans(0.0, 0.0, 0.6);
    assert_pose_eq(&pose, &expected, TOL);
    // Rx(90°) maps z to −y.
    assert!((pose.translation() - Vector3::new(0.3, -0.6, 0.0)).norm() < TOL);
}

#[test]
fn base_and_tool_pre_and_post_multiply() {
    let base = trans(1.0, 2.0, 3.0) * Se3::from_rotation_z(0.4);
    let tool = trans(0.0, 0.0, 0.1) * Se3::from_rotation_x(-0.3);
    let joints = vec![
        Joint::revolute(0.2, 0.5, 0.1).with_offset(0.2),
        Joint::revolute(-0.1, -1.0, 0.0),
    ];
    let bare = robot(
        Convention::Standard,
        joints.clone(),
        Se3::identity(),
        Se3::identity(),
    );
    let full = robot(Convention::Standard, joints, base, tool);
    let q = [0.3, -0.7];
    assert_pose_eq(
        &full.fk(&q).unwrap(),
        &(base * bare.fk(&q).unwrap() * tool),
        TOL,
    );
}

#[test]
fn one_joint_fk_is_the_spec_formula_in_both_conventions() {
    let (a, alpha, d, offset, q) = (0.3, 0.8, -0.2, 0.25, 1.3);
    let j = Joint::revolute(a, alpha, d).with_offset(offset);
    let theta = q + offset;
    let standard = Se3::from_rotation_z(theta)
        * trans(0.0, 0.0, d)
        * trans(a, 0.0, 0.0)
        * Se3::from_rotation_x(alpha);
    let modified = Se3::from_rotation_x(alpha)
        * trans(a, 0.0, 0.0)
        * Se3::from_rotation_z(theta)
        * trans(0.0, 0.0, d);
    let s = robot(
        Convention::Standard,
        vec![j],
        Se3::identity(),
        Se3::identity(),
    );
    let m = robot(
        Convention::Modified,
        vec![j],
        Se3::identity(),
        Se3::identity(),
    );
    assert_pose_eq(&s.fk(&[q]).unwrap(), &standard, TOL);
    assert_pose_eq(&m.fk(&[q]).unwrap(), &modified, TOL);
}

/// A standard chain `(a_i, α_i, d_i)` is the modified chain `(a_{i−1}, α_{i−1}, d_i)` (with
/// `a_0 = α_0 = 0`) followed by the tool `Tx(a_n)·Rx(α_n)`.
#[test]
fn standard_and_modified_dh_describe_the_same_robot_after_shifting_a_and_alpha() {
    let standard_joints = vec![
        Joint::revolute(0.1, FRAC_PI_2, 0.3).with_offset(0.1),
        Joint::prismatic(0.25, -0.4, 0.2).with_offset(0.05),
        Joint::revolute(-0.15, 1.2, -0.05),
        Joint::revolute(0.0, -FRAC_PI_2, 0.12),
    ];
    let mut modified_joints = standard_joints.clone();
    for i in (0..modified_joints.len()).rev() {
        let (a, alpha) = if i == 0 {
            (0.0, 0.0)
        } else {
            (standard_joints[i - 1].a, standard_joints[i - 1].alpha)
        };
        modified_joints[i].a = a;
        modified_joints[i].alpha = alpha;
    }
    let last = standard_joints[standard_joints.len() - 1];
    let base = trans(0.0, 0.1, 0.5) * Se3::from_rotation_x(0.2);
    let tool = trans(0.02, 0.0, 0.08);
    let s = robot(Convention::Standard, standard_joints, base, tool);
    let m = robot(
        Convention::Modified,
        modified_joints,
        base,
        trans(last.a, 0.0, 0.0) * Se3::from_rotation_x(last.alpha) * tool,
    );
    for q in [
        [0.0, 0.0, 0.0, 0.0],
        [0.4, 0.3, -1.0, 2.0],
        [-2.0, -0.2, 0.7, -0.3],
    ] {
        assert_pose_eq(&s.fk(&q).unwrap(), &m.fk(&q).unwrap(), TOL);
    }
}

#[test]
fn link_frames_run_from_base_to_end_effector() {
    let base = trans(0.5, 0.0, 0.2);
    let tool = trans(0.0, 0.0, 0.3);
    for convention in [Convention::Standard, Convention::Modified] {
        let r = robot(
            convention,
            vec![
                Joint::revolute(0.2, 0.3, 0.1),
                Joint::prismatic(0.1, -0.5, 0.4),
                Joint::revolute(0.3, 1.0, 0.0),
            ],
            base,
            tool,
        );
        let q = [0.4, 0.2, -0.6];
        let frames = r.link_frames(&q).unwrap();
        assert_eq!(frames.len(), r.dof() + 2);
        assert_pose_eq(&frames[0], &base, 0.0);
        assert_pose_eq(frames.last().unwrap(), &r.fk(&q).unwrap(), TOL);
        assert_pose_eq(&(frames[r.dof()] * tool), &r.fk(&q).unwrap(), TOL);
        // Each frame is the FK of the prefix chain.
        for k in 1..=r.dof() {
            let prefix = DhRobot::new(
                "prefix",
                convention,
                r.joints()[..k].to_vec(),
                base,
                Se3::identity(),
            )
            .unwrap();
            assert_pose_eq(&frames[k], &prefix.fk(&q[..k]).unwrap(), TOL);
        }
    }
}

#[test]
fn batch_equals_single_in_serial_and_parallel_sizes() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for robot in [
        presets::paper_arm(8).unwrap(),
        presets::stanford(),
        presets::panda(),
    ] {
        for count in [1, 7, 5000] {
            let qs = robot.random_configurations(count, &mut rng).unwrap();
            let flat = qs.concat();
            let poses = robot.fk_many(&flat).unwrap();
            assert_eq!(poses.len(), count);
            for (q, pose) in qs.iter().zip(&poses) {
                assert_eq!(*pose, robot.fk(q).unwrap(), "batch and single differ");
            }
        }
    }
}

#[test]
fn bad_joint_vectors_are_errors_not_panics() {
    let arm = presets::paper_arm(3).unwrap();
    assert_eq!(
        arm.fk(&[0.0, 0.0]),
        Err(DhError::WrongJointCount {
            got: 2,
            expected: 3
        })
    );
    assert!(matches!(
        arm.fk(&[0.0, f64::NAN, 0.0]),
        Err(DhError::NonFiniteJoint { joint: 1, .. })
    ));
    assert!(arm.jacobian(&[0.0; 4]).is_err());
    assert!(arm.link_frames(&[f64::INFINITY, 0.0, 0.0]).is_err());
    let mut out = vec![Se3::identity(); 2];
    assert!(matches!(
        arm.fk_batch(&[0.0; 5], &mut out),
        Err(DhError::BatchShape {
            len: 5,
            dof: 3,
            configs: 2
        })
    ));
    assert!(matches!(
        arm.fk_batch(&[0.0, 0.0, 0.0, 0.0, f64::NAN, 0.0], &mut out),
        Err(DhError::NonFiniteJoint { joint: 1, .. })
    ));
    assert!(arm.fk_many(&[0.0; 4]).is_err());
    // Outside the limits FK still answers (limits bind commands, not kinematics).
    assert!(arm.fk(&[3.0, 0.0, 0.0]).is_ok());
}

#[test]
fn invalid_robots_are_rejected_naming_the_field() {
    let e = DhRobot::new(
        "x",
        Convention::Standard,
        vec![],
        Se3::identity(),
        Se3::identity(),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("joints:"), "{e}");
    let e = DhRobot::new(
        "x",
        Convention::Standard,
        vec![
            Joint::revolute(0.1, 0.0, 0.0),
            Joint::revolute(f64::NAN, 0.0, 0.0),
        ],
        Se3::identity(),
        Se3::identity(),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("joints[1].a:"), "{e}");
    let e = DhRobot::new(
        "x",
        Convention::Standard,
        vec![Joint::revolute(0.1, 0.0, 0.0).with_limits(1.0, 0.5)],
        Se3::identity(),
        Se3::identity(),
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "joints[0].limits: lower 1.0 > upper 0.5");
}

#[test]
fn paper_arms_have_the_papers_geometry() {
    for n in [1, 5, 8, 12] {
        let arm = presets::paper_arm(n).unwrap();
        assert_eq!(arm.dof(), n);
        assert_eq!(arm.limits(), vec![(-FRAC_PI_4, FRAC_PI_4); n]);
        for j in arm.joints() {
            assert_eq!((j.a, j.alpha, j.offset), (0.2, FRAC_PI_2, 0.0));
        }
        let reach = arm.fk(&vec![0.0; n]).unwrap().translation().norm();
        assert!((reach - 0.2 * n as f64).abs() < TOL);
        let gmm = presets::paper_gmm_arm(n).unwrap();
        assert_eq!(gmm.limits(), vec![(-PI / 8.0, PI / 8.0); n]);
        assert!((gmm.joints()[0].a - 0.1).abs() < TOL);
    }
    assert!(presets::paper_arm(0).is_err());
    assert_eq!(
        presets::by_name("paper-arm-5").unwrap(),
        presets::paper_arm(5).unwrap()
    );
    for name in presets::NAMES {
        assert_eq!(presets::by_name(name).unwrap().name(), *name);
    }
    assert!(matches!(
        presets::by_name("paper-arm-0"),
        Err(DhError::UnknownPreset { .. })
    ));
}

#[test]
fn tool_extension_is_k_times_p() {
    for robot in [presets::paper_arm(5).unwrap(), presets::panda()] {
        let longer = robot.with_tool_extension(0.4).unwrap();
        let p = robot.tool().inverse() * trans(0.4, 0.0, 0.0) * robot.tool();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        for q in robot.random_configurations(5, &mut rng).unwrap() {
            let expected = robot.fk(&q).unwrap() * p;
            assert_pose_eq(&longer.fk(&q).unwrap(), &expected, TOL);
        }
    }
    let arm = presets::paper_arm(5).unwrap();
    assert!((arm.with_tool_extension(0.4).unwrap().joints()[4].a - 0.6).abs() < TOL);
}

#[test]
fn encoder_offsets_shift_the_commanded_value() {
    let arm = presets::paper_arm(5).unwrap();
    let delta = 10f64.to_radians();
    let shifted = arm.with_uniform_encoder_offset(delta).unwrap();
    let q = [0.1, -0.2, 0.3, 0.0, 0.5];
    let q_plus: Vec<f64> = q.iter().map(|v| v + delta).collect();
    assert_pose_eq(&shifted.fk(&q).unwrap(), &arm.fk(&q_plus).unwrap(), TOL);
    assert_eq!(shifted.limits(), arm.limits());
    assert!(arm.with_encoder_offsets(&[0.1, 0.2]).is_err());
}

#[test]
fn base_and_tool_deformations_pre_and_post_multiply() {
    let robot = presets::ur5();
    let p = trans(0.1, -0.3, 0.05) * Se3::from_rotation_z(0.7);
    let q = [0.3, -1.0, 0.8, 0.2, -0.4, 1.0];
    let k = robot.fk(&q).unwrap();
    assert_pose_eq(&robot.with_base(&p).unwrap().fk(&q).unwrap(), &(p * k), TOL);
    assert_pose_eq(&robot.with_tool(&p).unwrap().fk(&q).unwrap(), &(k * p), TOL);
}

#[test]
fn perturbed_robots_are_seeded_and_scaled() {
    let arm = presets::paper_arm(8).unwrap();
    let mut r1 = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut r2 = Xoshiro256PlusPlus::seed_from_u64(5);
    let a = arm.perturbed(&mut r1, 1e-3, 1e-3).unwrap();
    let b = arm.perturbed(&mut r2, 1e-3, 1e-3).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, arm);
    let q = [0.2; 8];
    let err = a.fk(&q).unwrap().translation_distance(&arm.fk(&q).unwrap());
    assert!(err > 1e-5 && err < 0.05, "error {err}");
    let zero = arm.perturbed(&mut r1, 0.0, 0.0).unwrap();
    assert_eq!(zero, arm);
    assert!(arm.perturbed(&mut r1, -1.0, 0.0).is_err());
    assert!(arm.perturbed(&mut r1, 0.0, f64::NAN).is_err());
}

#[test]
fn simulated_robot_enforces_limits_and_counts_movements() {
    let mut sim = SimulatedRobot::new(presets::paper_arm(3).unwrap());
    assert_eq!(sim.dof(), 3);
    let q = [0.1, -0.7, 0.78];
    assert_eq!(
        sim.move_and_observe(&q).unwrap(),
        sim.robot().fk(&q).unwrap()
    );
    assert_eq!(
        sim.move_and_observe(&[0.0, 0.8, 0.0]),
        Err(RobotError::OutOfLimits {
            joint: 1,
            value: 0.8,
            min: -FRAC_PI_4,
            max: FRAC_PI_4
        })
    );
    assert!(sim.move_and_observe(&[0.0, 0.0]).is_err());
    assert!(sim.move_and_observe(&[0.0, f64::NAN, 0.0]).is_err());
    assert_eq!(sim.movements(), 1);
}

#[test]
fn observation_noise_has_the_requested_size_and_is_reproducible() {
    let arm = presets::paper_arm(5).unwrap();
    let noise = ObservationNoise {
        position_sigma: 0.002,
        orientation_sigma: 0.01,
    };
    let mut a = SimulatedRobot::with_noise(arm.clone(), noise, 42).unwrap();
    let mut b = SimulatedRobot::with_noise(arm.clone(), noise, 42).unwrap();
    let q = [0.1, 0.2, 0.3, -0.1, 0.0];
    let truth = arm.fk(&q).unwrap();
    let n = 4000;
    let (mut sum_p2, mut sum_r2) = (0.0, 0.0);
    for _ in 0..n {
        let obs = a.move_and_observe(&q).unwrap();
        assert_eq!(obs, b.move_and_observe(&q).unwrap());
        let r = obs.rotation();
        assert!((r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-12);
        sum_p2 += obs.translation_distance(&truth).powi(2);
        sum_r2 += obs.rotation_angle(&truth).powi(2);
    }
    // E‖δp‖² = 3σ², E‖δω‖² = 3σ²; 4000 draws give ±3 % (1σ ≈ 1.3 %).
    let rms_p = (sum_p2 / (3.0 * n as f64)).sqrt();
    let rms_r = (sum_r2 / (3.0 * n as f64)).sqrt();
    assert!((rms_p / 0.002 - 1.0).abs() < 0.04, "position rms {rms_p}");
    assert!((rms_r / 0.01 - 1.0).abs() < 0.04, "orientation rms {rms_r}");
    assert!(
        SimulatedRobot::with_noise(
            arm,
            ObservationNoise {
                position_sigma: -1.0,
                orientation_sigma: 0.0
            },
            1
        )
        .is_err()
    );
}

#[test]
fn random_configurations_are_uniform_inside_the_limits_and_seeded() {
    let robot = presets::panda();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let qs = robot.random_configurations(2000, &mut rng).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    assert_eq!(robot.random_configuration(&mut rng).unwrap(), qs[0]);
    for (j, &(lo, hi)) in robot.limits().iter().enumerate() {
        let values: Vec<f64> = qs.iter().map(|q| q[j]).collect();
        assert!(values.iter().all(|&v| v >= lo && v <= hi));
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        // Uniform mean ± 4 standard errors.
        let se = (hi - lo) / (12f64.sqrt() * (values.len() as f64).sqrt());
        assert!(
            (mean - (lo + hi) / 2.0).abs() < 4.0 * se,
            "joint {j} mean {mean}"
        );
    }
    let unbounded = presets::planar(&[1.0]).unwrap();
    assert_eq!(
        unbounded.random_configuration(&mut rng),
        Err(DhError::Unbounded { joint: 0 })
    );
}
