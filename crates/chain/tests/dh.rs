//! Every DH robot converts into an equal chain (`DhRobot::to_chain`): the same poses and
//! Jacobians to 1e-12 on random configurations, for the presets and for random DH tables
//! (standard and modified, revolute and prismatic, offsets, limits, base and tool).

use crate::common;

use common::{position_error, rotation_error};
use kinedec_dh::{Convention, DhRobot, Joint, presets};
use kinedec_lie::{Se3, Vector3};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn assert_equal_models(dh: &DhRobot, q: &[f64]) {
    let chain = dh.to_chain().expect("every DH robot converts");
    let (want, got) = (dh.fk(q).expect("dh"), chain.fk(q).expect("chain"));
    let (dp, dr) = (position_error(&got, &want), rotation_error(&got, &want));
    assert!(
        dp < 1e-12 && dr < 1e-12,
        "{}: {dp:e} m, {dr:e} at {q:?}",
        dh.name()
    );
    let dj = (chain.jacobian(q).expect("chain") - dh.jacobian(q).expect("dh")).amax();
    assert!(dj < 1e-12, "{}: Jacobian differs by {dj:e}", dh.name());
}

#[test]
fn every_preset_converts_into_an_equal_chain() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut robots: Vec<DhRobot> = presets::NAMES
        .iter()
        .map(|n| presets::by_name(n).expect("preset"))
        .collect();
    robots.push(presets::paper_arm(8).expect("paper arm"));
    for dh in &robots {
        let chain = dh.to_chain().expect("converts");
        assert_eq!(chain.dof(), dh.dof());
        assert_eq!(chain.limits(), dh.limits());
        for q in dh.random_configurations(50, &mut rng).expect("bounded") {
            assert_equal_models(dh, &q);
        }
    }
}

fn arb_pose() -> impl Strategy<Value = Se3> {
    (
        prop::array::uniform3(-1.0f64..1.0),
        prop::array::uniform3(-3.0f64..3.0),
    )
        .prop_map(|(p, w)| {
            Se3::from_parts_unchecked(kinedec_lie::so3::exp(&Vector3::from(w)), Vector3::from(p))
        })
}

fn arb_joint() -> impl Strategy<Value = Joint> {
    (
        any::<bool>(),
        -0.5f64..0.5,
        -3.2f64..3.2,
        -0.5f64..0.5,
        -1.0f64..1.0,
        -1.0f64..0.0,
    )
        .prop_map(|(revolute, a, alpha, fixed, offset, lo)| {
            let j = if revolute {
                Joint::revolute(a, alpha, fixed)
            } else {
                Joint::prismatic(a, alpha, fixed * 6.0)
            };
            j.with_offset(offset).with_limits(lo, lo + 2.0)
        })
}

fn arb_robot() -> impl Strategy<Value = DhRobot> {
    (
        any::<bool>(),
        prop::collection::vec(arb_joint(), 1..9),
        arb_pose(),
        arb_pose(),
    )
        .prop_map(|(standard, joints, base, tool)| {
            let convention = if standard {
                Convention::Standard
            } else {
                Convention::Modified
            };
            DhRobot::new("random", convention, joints, base, tool).expect("valid")
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6b69_6e65),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_dh_tables_convert_into_equal_chains(robot in arb_robot(), seed in any::<u64>()) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        for q in robot.random_configurations(8, &mut rng).expect("bounded") {
            assert_equal_models(&robot, &q);
        }
        // The batch kernel agrees with the DH batch kernel as well.
        let qs = robot.random_configurations(19, &mut rng).expect("bounded").concat();
        let chain = robot.to_chain().expect("converts");
        for (a, b) in chain.fk_many(&qs).expect("chain").iter().zip(robot.fk_many(&qs).expect("dh")) {
            prop_assert!(position_error(a, &b) < 1e-12 && rotation_error(a, &b) < 1e-12);
        }
    }
}
