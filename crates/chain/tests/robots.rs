//! The published arms in `robots/` against independent sources of the same numbers: the DH
//! tables (the presets of kinedec-dh, the DH JSON files beside the URDFs) on random
//! configurations, and the manufacturers' zero-pose flange positions.

use crate::common;

use common::{position_error, repo_root, rotation_error};
use kinedec_chain::{ChainError, JointType, SerialChain};
use kinedec_dh::{DhRobot, presets};
use kinedec_lie::{Se3, Vector3};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn load(file: &str, base: Option<&str>, tip: Option<&str>) -> SerialChain {
    SerialChain::from_urdf_file(repo_root().join("robots").join(file), base, tip)
        .unwrap_or_else(|e| panic!("{file}: {e}"))
}

fn dh_json(file: &str) -> DhRobot {
    DhRobot::from_json_file(repo_root().join("robots").join(file))
        .unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// The chain and the DH robot give the same pose (to 1e-9 m and 1e-9 in every rotation
/// entry) on 200 configurations inside the chain's limits (continuous joints in ±2π).
fn check_against_dh(chain: &SerialChain, dh: &DhRobot, base_t_dh: &Se3) {
    assert_eq!(chain.dof(), dh.dof());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(31);
    let bounded = chain
        .joints()
        .iter()
        .map(|j| {
            let mut j = j.clone();
            j.limits = Some(match j.limits {
                Some((lo, hi)) => (lo, hi),
                None => (-std::f64::consts::TAU, std::f64::consts::TAU),
            });
            j
        })
        .collect::<Vec<_>>();
    for _ in 0..200 {
        let q = kinedec_chain::random_configuration(&bounded, &mut rng).expect("bounded");
        let got = chain.fk(&q).expect("chain fk");
        let want = base_t_dh * dh.fk(&q).expect("dh fk");
        let (dp, dr) = (position_error(&got, &want), rotation_error(&got, &want));
        assert!(
            dp < 1e-9 && dr < 1e-9,
            "{} at {q:?}: {dp:e} m, {dr:e}",
            chain.name()
        );
    }
}

fn zero_pose_position(chain: &SerialChain) -> Vector3<f64> {
    *chain.fk(&vec![0.0; chain.dof()]).expect("fk").translation()
}

#[test]
fn panda_urdf_equals_the_modified_dh_preset_and_franka_zero_pose() {
    let chain = load("panda.urdf", Some("panda_link0"), Some("panda_link8"));
    assert_eq!(chain.dof(), 7);
    check_against_dh(&chain, &presets::panda(), &Se3::identity());
    // Franka's zero pose: flange at x = 0.088 m, z = 0.333 + 0.316 + 0.384 − 0.107 m.
    let p = zero_pose_position(&chain);
    assert!((p - Vector3::new(0.088, 0.0, 0.926)).amax() < 1e-12, "{p}");
    // Limits from Franka's datasheet, joint 4 entirely negative.
    assert_eq!(chain.joints()[3].limits, Some((-3.0718, -0.0698)));
}

#[test]
fn panda_default_tip_is_ambiguous_and_the_error_lists_the_leaves() {
    let err = SerialChain::from_urdf_file(repo_root().join("robots/panda.urdf"), None, None)
        .expect_err("three leaves");
    match &err {
        ChainError::SeveralLeaves { base, leaves } => {
            assert_eq!(base, "world");
            assert_eq!(
                leaves,
                "panda_hand_tcp, panda_leftfinger, panda_rightfinger"
            );
        }
        other => panic!("unexpected {other}"),
    }
    // The base link is not the URDF root: world is.
    let from_root = load("panda.urdf", None, Some("panda_hand_tcp"));
    assert_eq!(from_root.description().base_link, "world");
}

#[test]
fn ur5e_urdf_equals_universal_robots_dh_table_and_zero_pose() {
    let dh = dh_json("ur5e.json");
    // base_link_inertia is the DH base frame; base_link is turned by π about z.
    let chain = load("ur5e.urdf", Some("base_link_inertia"), Some("tool0"));
    check_against_dh(&chain, &dh, &Se3::identity());
    let from_base_link = load("ur5e.urdf", Some("base_link"), Some("tool0"));
    check_against_dh(
        &from_base_link,
        &dh,
        &Se3::from_rotation_z(std::f64::consts::PI),
    );
    // UR's zero pose of the UR5e: (a2 + a3, −(d4 + d6), d1 − d5).
    let p = zero_pose_position(&chain);
    assert!(
        (p - Vector3::new(-0.8172, -0.2329, 0.0628)).amax() < 1e-12,
        "{p}"
    );
}

#[test]
fn iiwa14_urdf_equals_its_dh_table_and_stands_1306_mm_tall() {
    let chain = load("iiwa14.urdf", Some("iiwa_link_0"), None);
    assert_eq!(chain.description().tip_link, "iiwa_link_ee");
    check_against_dh(&chain, &dh_json("iiwa14.json"), &Se3::identity());
    // KUKA: 360 + 420 + 400 + 126 mm straight up at the zero pose.
    let p = zero_pose_position(&chain);
    assert!((p - Vector3::new(0.0, 0.0, 1.306)).amax() < 1e-12, "{p}");
    let limits: Vec<f64> = chain.limits().iter().map(|l| l.1.to_degrees()).collect();
    for (got, want) in limits
        .iter()
        .zip([170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0])
    {
        assert!((got - want).abs() < 1e-9);
    }
}

#[test]
fn gen3_urdf_equals_kinovas_dh_table_with_four_continuous_joints() {
    let chain = load("gen3.urdf", None, None);
    let kinds: Vec<JointType> = chain.joints().iter().map(|j| j.kind).collect();
    assert_eq!(
        kinds
            .iter()
            .filter(|&&k| k == JointType::Continuous)
            .count(),
        4
    );
    assert!(chain.joints()[0].limits.is_none() && chain.joints()[1].limits.is_some());
    check_against_dh(&chain, &dh_json("gen3.json"), &Se3::identity());
    // Kinova: 1187.3 mm tall, 24.6 mm off-centre at the zero pose.
    let p = zero_pose_position(&chain);
    assert!(
        (p - Vector3::new(0.0, -0.0246, 1.1873)).amax() < 1e-12,
        "{p}"
    );
}

#[test]
fn stanford_urdf_equals_the_preset_with_its_prismatic_boom() {
    let chain = load("stanford.urdf", Some("base"), Some("flange"));
    assert_eq!(chain.joints()[2].kind, JointType::Prismatic);
    assert_eq!(chain.joints()[2].name, "boom_slide");
    check_against_dh(&chain, &presets::stanford(), &Se3::identity());
}
