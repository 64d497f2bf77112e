//! Behaviour of a general chain: FK against a direct product of the joints' transforms,
//! periodicity of continuous joints, the analytic Jacobian against finite differences, the
//! batch kernel (bit-identical to single calls, also when split across threads), the
//! deformations, the JSON form and the simulated robot.

use crate::common;

use common::{position_error, repo_root, rotation_error};
use kinedec_chain::{
    ChainError, ChainJoint, JointType, Kinematics, ObservationNoise, SerialChain, Simulated,
    xyz_rpy,
};
use kinedec_lie::{Se3, Vector3, so3};
use kinedec_robot::{Robot, RobotError};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn hostile() -> SerialChain {
    SerialChain::from_urdf_file(
        repo_root().join("crates/chain/tests/data/hostile.urdf"),
        Some("arm_base"),
        Some("tool"),
    )
    .expect("hostile.urdf loads")
}

/// Joint vectors inside the hostile chain's limits (continuous joint in ±4 rad).
fn configurations(chain: &SerialChain, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let joints: Vec<ChainJoint> = chain
        .joints()
        .iter()
        .map(|j| {
            let mut j = j.clone();
            j.limits.get_or_insert((-4.0, 4.0));
            j
        })
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..count)
        .map(|_| kinedec_chain::random_configuration(&joints, &mut rng).expect("bounded"))
        .collect()
}

#[test]
fn fk_equals_the_product_of_origins_and_joint_motions() {
    let chain = hostile();
    for q in configurations(&chain, 50, 1) {
        let mut want = *chain.base();
        for (j, &qi) in chain.joints().iter().zip(&q) {
            want = want * j.origin * j.motion(qi);
        }
        want = want * chain.tip() * chain.tool();
        let got = chain.fk(&q).expect("fk");
        assert!(position_error(&got, &want) < 1e-13 && rotation_error(&got, &want) < 1e-13);
        let frames = chain.joint_frames(&q).expect("frames");
        assert_eq!(frames.len(), chain.dof());
    }
}

#[test]
fn axes_are_normalised_and_a_missing_axis_is_x() {
    let chain = hostile();
    for j in chain.joints() {
        assert!((j.axis.norm() - 1.0).abs() < 1e-15, "{}", j.name);
    }
    let d = &chain.joints()[3];
    assert_eq!((d.name.as_str(), d.axis), ("joint_d", Vector3::x()));
    let e = &chain.joints()[4];
    assert_eq!(e.axis, -Vector3::z());
}

#[test]
fn continuous_joints_wrap_every_two_pi() {
    let chain = hostile();
    let q = configurations(&chain, 1, 2).remove(0);
    let mut turned = q.clone();
    turned[1] += 2.0 * std::f64::consts::TAU;
    let (a, b) = (chain.fk(&q).expect("fk"), chain.fk(&turned).expect("fk"));
    assert!(position_error(&a, &b) < 1e-12 && rotation_error(&a, &b) < 1e-12);
    let wrapped = chain.wrap_continuous(&turned);
    assert!((wrapped[1] - q[1]).abs() < 1e-12 || (wrapped[1] - q[1]).abs() > 6.0);
    assert!(wrapped[1] > -std::f64::consts::PI && wrapped[1] <= std::f64::consts::PI);
    assert_eq!(wrapped[2], turned[2], "a prismatic value is not wrapped");
}

#[test]
fn jacobian_matches_central_differences() {
    // Right perturbation: K(q + h eᵢ) ≈ exp(h Jᵢ) K(q) with J in the world frame.
    for chain in [
        hostile(),
        hostile()
            .with_base(&xyz_rpy([0.3, 0.1, -0.2], [0.2, 0.4, -1.0]))
            .expect("base"),
    ] {
        for q in configurations(&chain, 20, 3) {
            let jac = chain.jacobian(&q).expect("jacobian");
            let body = chain.jacobian_body(&q).expect("body");
            let k = chain.fk(&q).expect("fk");
            let h = 1e-6;
            for i in 0..chain.dof() {
                let (mut plus, mut minus) = (q.clone(), q.clone());
                plus[i] += h;
                minus[i] -= h;
                let (kp, km) = (chain.fk(&plus).expect("fk"), chain.fk(&minus).expect("fk"));
                let v = (kp.translation() - km.translation()) / (2.0 * h);
                let dr = (kp.rotation() - km.rotation()) / (2.0 * h);
                let w = so3::vee(&(dr * k.rotation().transpose()));
                let col = jac.column(i);
                let err_w = (Vector3::new(col[0], col[1], col[2]) - w).amax();
                let err_v = (Vector3::new(col[3], col[4], col[5]) - v).amax();
                assert!(
                    err_w < 1e-7 && err_v < 1e-7,
                    "joint {i}: {err_w:e}, {err_v:e}"
                );
                // The body Jacobian is the world one seen from the end effector.
                let rt = k.rotation().transpose();
                let bw = rt * Vector3::new(col[0], col[1], col[2]);
                assert!(
                    (Vector3::new(body[(0, i)], body[(1, i)], body[(2, i)]) - bw).amax() < 1e-14
                );
            }
        }
    }
}

#[test]
fn batches_are_bit_identical_to_single_calls_on_any_split() {
    let chain = hostile();
    // 5003 configurations: above the parallel threshold, and not a multiple of the lanes.
    let qs: Vec<f64> = configurations(&chain, 5003, 4).concat();
    let poses = chain.fk_many(&qs).expect("batch");
    for (q, pose) in qs.chunks(chain.dof()).zip(&poses) {
        assert_eq!(*pose, chain.fk(q).expect("fk"));
    }
    let mut short = vec![Se3::identity(); 3];
    assert_eq!(
        chain.fk_batch(&qs[..10], &mut short),
        Err(ChainError::BatchShape {
            len: 10,
            dof: 5,
            configs: 3
        })
    );
    let mut bad = qs[..10].to_vec();
    bad[7] = f64::NAN;
    assert!(matches!(
        chain.fk_many(&bad),
        Err(ChainError::NonFiniteJoint { joint: 2, .. })
    ));
    assert!(matches!(
        chain.fk(&[0.0; 4]),
        Err(ChainError::WrongJointCount {
            got: 4,
            expected: 5
        })
    ));
}

#[test]
fn deformations_have_the_meaning_of_the_kinematics_trait() {
    let chain = hostile();
    let p = xyz_rpy([0.1, -0.2, 0.05], [0.3, -0.1, 0.7]);
    let tool = chain.with_tool(&p).expect("tool");
    let base = chain.with_base(&p).expect("base");
    let delta = [0.1, -0.2, 0.03, 0.0, 0.5];
    let offsets = chain.with_encoder_offsets(&delta).expect("offsets");
    let longer = Kinematics::with_tool_extension(&chain, 0.4).expect("longer");
    let mut shift = None;
    for q in configurations(&chain, 20, 5) {
        let k = chain.fk(&q).expect("fk");
        let check = |a: &Se3, b: &Se3| {
            assert!(position_error(a, b) < 1e-12 && rotation_error(a, b) < 1e-12);
        };
        check(&tool.fk(&q).expect("fk"), &(k * p));
        check(&base.fk(&q).expect("fk"), &(p * k));
        let moved: Vec<f64> = q.iter().zip(&delta).map(|(a, b)| a + b).collect();
        check(&offsets.fk(&q).expect("fk"), &chain.fk(&moved).expect("fk"));
        // A longer last link is a constant K·P with |P| = 0.4 m and no rotation.
        let rel = k.inverse() * longer.fk(&q).expect("fk");
        assert!((rel.translation().norm() - 0.4).abs() < 1e-12);
        assert!((rel.rotation() - nalgebra::Matrix3::identity()).amax() < 1e-12);
        let s = *rel.translation();
        assert!(
            (s - *shift.get_or_insert(s)).amax() < 1e-12,
            "P is constant"
        );
    }
    assert_eq!(
        offsets.limits(),
        chain.limits(),
        "limits bound the commanded value"
    );
    assert!(chain.with_encoder_offsets(&[0.1]).is_err());
    assert!(chain.with_tool_extension(f64::NAN).is_err());
    // No segment to lengthen when the tip sits on the last joint.
    let flush = SerialChain::new(
        "flush",
        vec![ChainJoint::new(
            "j",
            JointType::Revolute,
            Se3::identity(),
            Vector3::z(),
        )],
        Se3::from_rotation_x(0.3),
    )
    .expect("valid");
    assert!(matches!(
        flush.with_tool_extension(0.1),
        Err(ChainError::InvalidParameter {
            name: "extra_len",
            ..
        })
    ));
}

#[test]
fn perturbation_is_seeded_small_and_zero_at_zero_sigma() {
    let chain = hostile();
    let mut r1 = Xoshiro256PlusPlus::seed_from_u64(8);
    let mut r2 = Xoshiro256PlusPlus::seed_from_u64(8);
    let a = chain.perturbed(&mut r1, 1e-3, 1e-3).expect("perturbed");
    assert_eq!(a, chain.perturbed(&mut r2, 1e-3, 1e-3).expect("perturbed"));
    assert_ne!(a, chain);
    for j in a.joints() {
        assert!((j.axis.norm() - 1.0).abs() < 1e-15);
    }
    let q = configurations(&chain, 1, 6).remove(0);
    let err = position_error(&a.fk(&q).expect("fk"), &chain.fk(&q).expect("fk"));
    assert!(err > 1e-5 && err < 0.05, "error {err}");
    assert_eq!(chain.perturbed(&mut r1, 0.0, 0.0).expect("zero"), chain);
    assert!(chain.perturbed(&mut r1, -1.0, 0.0).is_err());
    assert!(chain.perturbed(&mut r1, 0.0, f64::INFINITY).is_err());
}

#[test]
fn json_round_trip_is_exact_and_validated() {
    let chain = hostile();
    let text = chain.to_json_string();
    let back = SerialChain::from_json_str(&text).expect("round trip");
    assert_eq!(back, chain);
    assert!(text.contains("\"type\": \"continuous\""));
    let mut desc = chain.description().clone();
    desc.joints[2].axis = Vector3::zeros();
    let err = SerialChain::try_from(desc).expect_err("zero axis");
    assert!(
        err.to_string()
            .starts_with("joints[2].axis: joint `joint_c`"),
        "{err}"
    );
    let mut desc = chain.description().clone();
    desc.joints[1].limits = Some((-1.0, 1.0));
    assert!(
        SerialChain::try_from(desc).is_err(),
        "a continuous joint has no limits"
    );
    let mut desc = chain.description().clone();
    desc.joints[0].limits = Some((1.0, -1.0));
    assert!(matches!(
        SerialChain::try_from(desc),
        Err(ChainError::InvalidLimits { .. })
    ));
    assert!(matches!(
        SerialChain::from_json_str("{"),
        Err(ChainError::Json { line: 1, .. })
    ));
}

#[test]
fn simulated_chain_enforces_limits_counts_movements_and_adds_seeded_noise() {
    let chain = hostile();
    let mut sim = Simulated::new(chain.clone());
    assert_eq!(sim.dof(), 5);
    let q = configurations(&chain, 1, 7).remove(0);
    assert_eq!(sim.move_and_observe(&q), Ok(chain.fk(&q).expect("fk")));
    let mut beyond = q.clone();
    beyond[2] = 0.5; // the prismatic joint's stroke is [0, 0.4]
    assert_eq!(
        sim.move_and_observe(&beyond),
        Err(RobotError::OutOfLimits {
            joint: 2,
            value: 0.5,
            min: 0.0,
            max: 0.4
        })
    );
    let mut far = q.clone();
    far[1] = 100.0; // the continuous joint accepts any angle
    assert!(sim.move_and_observe(&far).is_ok());
    assert!(sim.move_and_observe(&q[..3]).is_err());
    assert_eq!(sim.movements(), 2);
    assert!(matches!(
        sim.random_configuration(&mut Xoshiro256PlusPlus::seed_from_u64(1)),
        Err(ChainError::Unbounded { joint: 1, .. })
    ));

    let noise = ObservationNoise {
        position_sigma: 0.002,
        orientation_sigma: 0.01,
    };
    let mut a = Simulated::with_noise(chain.clone(), noise, 42).expect("noise");
    let mut b = Simulated::with_noise(chain.clone(), noise, 42).expect("noise");
    let truth = chain.fk(&q).expect("fk");
    let (n, mut sum_p2) = (2000, 0.0);
    for _ in 0..n {
        let obs = a.move_and_observe(&q).expect("inside");
        assert_eq!(Ok(obs), b.move_and_observe(&q));
        sum_p2 += obs.translation_distance(&truth).powi(2);
    }
    // E‖δp‖² = 3σ²: 2000 draws give the rms to ±2 % (1σ).
    let rms = (sum_p2 / (3.0 * n as f64)).sqrt();
    assert!((rms / 0.002 - 1.0).abs() < 0.06, "rms {rms}");
    let bad = ObservationNoise {
        position_sigma: f64::NAN,
        orientation_sigma: 0.0,
    };
    assert!(Simulated::with_noise(chain, bad, 1).is_err());
}

#[test]
fn nearly_parallel_axes_keep_full_accuracy() {
    // Axes 1e-9 rad apart: their common normal is kilometres away, so the kernel must not
    // use the DH form for that step. Also exactly parallel, antiparallel and intersecting.
    for tilt in [
        1e-9,
        1e-7,
        0.0,
        std::f64::consts::PI,
        std::f64::consts::FRAC_PI_2,
    ] {
        let joints = vec![
            ChainJoint::new("j1", JointType::Revolute, Se3::identity(), Vector3::z()),
            ChainJoint::new(
                "j2",
                JointType::Prismatic,
                xyz_rpy([0.3, 0.2, 0.1], [tilt, 0.0, 0.4]),
                Vector3::z(),
            ),
            ChainJoint::new(
                "j3",
                JointType::Revolute,
                xyz_rpy([0.0, 0.5, 0.0], [0.0, -tilt, 0.0]),
                Vector3::z(),
            ),
        ];
        let chain = SerialChain::new("parallel", joints, xyz_rpy([0.1, 0.0, 0.2], [0.0; 3]))
            .expect("valid");
        for q in [[0.3, 0.1, -0.7], [-2.0, 0.5, 1.0]] {
            let mut want = Se3::identity();
            for (j, &qi) in chain.joints().iter().zip(&q) {
                want = want * j.origin * j.motion(qi);
            }
            want = want * chain.tip();
            let got = chain.fk(&q).expect("fk");
            let (dp, dr) = (position_error(&got, &want), rotation_error(&got, &want));
            assert!(dp < 1e-14 && dr < 1e-14, "tilt {tilt}: {dp:e} m, {dr:e}");
            assert_eq!(chain.fk_many(&q).expect("batch")[0], got);
        }
    }
}
