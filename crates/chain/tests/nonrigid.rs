//! Arms that are not rigid: gravity deflections against torques computed by hand, rigid
//! limits, the coupling formula, the analytic Jacobian against finite differences, JSON and
//! validation.

use kinedec_chain::{
    ChainError, ChainJoint, Compliance, Coupling, JointType, Kinematics, LinkMass, NonRigid,
    NonRigidEffects, SerialChain, Simulated, xyz_rpy,
};
use kinedec_lie::{Se3, Vector3};
use kinedec_robot::Robot;
use std::f64::consts::FRAC_PI_2;

const G: f64 = 9.81;

/// Two horizontal links along x, joints about y (gravity along −z bends them down):
/// `L1 = 0.6`, `L2 = 0.4`.
fn planar() -> SerialChain {
    let j1 = ChainJoint::new("j1", JointType::Revolute, Se3::identity(), Vector3::y())
        .with_limits(-2.0, 2.0);
    let j2 = ChainJoint::new(
        "j2",
        JointType::Revolute,
        xyz_rpy([0.6, 0.0, 0.0], [0.0; 3]),
        Vector3::y(),
    )
    .with_limits(-2.0, 2.0);
    SerialChain::new("planar", vec![j1, j2], xyz_rpy([0.4, 0.0, 0.0], [0.0; 3])).expect("chain")
}

fn compliant(chain: &SerialChain, masses: &[f64], k: &[Option<f64>]) -> NonRigid {
    let compliance = Compliance::lumped(chain, masses, k);
    NonRigid::new(
        chain.clone(),
        NonRigidEffects {
            couplings: vec![],
            compliance: Some(compliance),
        },
    )
    .expect("valid")
}

#[test]
fn deflection_is_gravity_torque_over_stiffness_computed_by_hand() {
    let (m1, m2, k1, k2) = (3.0, 2.0, 4.0e4, 1.5e4);
    let arm = compliant(&planar(), &[m1, m2], &[Some(k1), Some(k2)]);
    // Lumped centres of mass at the middle of each link.
    assert_eq!(
        arm.effects().compliance.as_ref().map(|c| c.links[1].com),
        Some([0.2, 0.0, 0.0])
    );
    // Stretched out horizontally: τ1 = g (m1 L1/2 + m2 (L1 + L2/2)), τ2 = g m2 L2/2; a
    // positive rotation about y turns x towards −z, so both joints sag by +τ/k.
    let tau1 = G * (m1 * 0.3 + m2 * 0.8);
    let tau2 = G * m2 * 0.2;
    let t = arm.gravity_torques(&[0.0, 0.0]).expect("torques");
    assert!(
        (t[0] - tau1).abs() < 1e-12 && (t[1] - tau2).abs() < 1e-12,
        "{t:?}"
    );
    let qa = arm.actual_joints(&[0.0, 0.0]).expect("actual");
    assert!(
        (qa[0] - tau1 / k1).abs() < 1e-15 && (qa[1] - tau2 / k2).abs() < 1e-15,
        "{qa:?}"
    );
    // The second link hanging straight down (q2 = π/2): no torque on joint 2, and joint 1
    // carries m2 at the elbow's lever L1.
    let t = arm.gravity_torques(&[0.0, FRAC_PI_2]).expect("torques");
    assert!((t[0] - G * (m1 * 0.3 + m2 * 0.6)).abs() < 1e-12, "{t:?}");
    assert!(t[1].abs() < 1e-12, "{t:?}");
    // The tool sags: its pose is the rigid chain's at the deflected angles.
    let rigid = planar();
    let pose = arm.fk(&[0.0, 0.0]).expect("fk");
    let expect = rigid.fk(&[tau1 / k1, tau2 / k2]).expect("fk");
    assert!(pose.translation_distance(&expect) < 1e-15);
    let drop = rigid.fk(&[0.0, 0.0]).expect("fk").translation().z - pose.translation().z;
    let (d1, d2) = (tau1 / k1, tau2 / k2);
    let by_hand = 0.6 * d1.sin() + 0.4 * (d1 + d2).sin();
    assert!((drop - by_hand).abs() < 1e-15, "tool drop {drop} m");
}

#[test]
fn infinite_stiffness_and_no_effects_are_the_rigid_chain() {
    let chain = kinedec_dh::presets::paper_arm(6)
        .expect("preset")
        .to_chain()
        .expect("chain");
    let q = [0.3, -0.2, 0.5, 0.1, -0.6, 0.4];
    let expect = chain.fk(&q).expect("fk");
    for k in [None, Some(f64::INFINITY)] {
        let arm = compliant(&chain, &[2.0; 6], &[k; 6]);
        assert_eq!(arm.actual_joints(&q).expect("actual"), q.to_vec());
        assert_eq!(arm.fk(&q).expect("fk"), expect);
    }
    let bare = NonRigid::new(chain.clone(), NonRigidEffects::default()).expect("valid");
    assert_eq!(bare.fk_unchecked(&q), expect);
    // Massless links deflect nothing whatever the stiffness.
    let massless = compliant(&chain, &[0.0; 6], &[Some(1.0); 6]);
    assert_eq!(massless.fk(&q).expect("fk"), expect);
}

#[test]
fn a_coupled_joint_moves_by_its_ratio_of_the_driver() {
    let chain = kinedec_dh::presets::paper_arm(4)
        .expect("preset")
        .to_chain()
        .expect("chain");
    let effects = NonRigidEffects {
        couplings: vec![
            Coupling {
                joint: 3,
                driver: 2,
                ratio: 0.05,
            },
            Coupling {
                joint: 1,
                driver: 2,
                ratio: -0.1,
            },
        ],
        compliance: None,
    };
    let arm = NonRigid::new(chain.clone(), effects).expect("valid");
    let q = [0.1, 0.2, 0.4, -0.3];
    let qa = arm.actual_joints(&q).expect("actual");
    let expect = [0.1, 0.2 - 0.1 * 0.4, 0.4, -0.3 + 0.05 * 0.4];
    for (a, e) in qa.iter().zip(expect) {
        assert!((a - e).abs() < 1e-15, "{qa:?}");
    }
    assert!(
        arm.fk(&q)
            .expect("fk")
            .translation_distance(&chain.fk(&expect).expect("fk"))
            < 1e-15
    );
    // Not a product of one-joint transforms: moving joint 3 alone moves the tool unlike the
    // rigid chain.
    let moved = arm.fk(&[0.0, 0.0, 0.4, 0.0]).expect("fk");
    let rigid = chain.fk(&[0.0, 0.0, 0.4, 0.0]).expect("fk");
    assert!(moved.translation_distance(&rigid) > 1e-3);
}

/// Central differences of the end-effector pose, as geometric Jacobian columns `[ω; v]`.
fn numeric_jacobian(arm: &NonRigid, q: &[f64]) -> Vec<[f64; 6]> {
    let h = 1e-6;
    (0..q.len())
        .map(|i| {
            let mut qp = q.to_vec();
            let mut qm = q.to_vec();
            qp[i] += h;
            qm[i] -= h;
            let (tp, tm) = (arm.fk(&qp).expect("fk"), arm.fk(&qm).expect("fk"));
            let dr = (tp.rotation() - tm.rotation()) / (2.0 * h);
            let w = dr * arm.fk(q).expect("fk").rotation().transpose();
            let v = (tp.translation() - tm.translation()) / (2.0 * h);
            [w[(2, 1)], w[(0, 2)], w[(1, 0)], v.x, v.y, v.z]
        })
        .collect()
}

#[test]
fn the_analytic_jacobian_matches_finite_differences() {
    let cases = [
        kinedec_dh::presets::paper_arm(6)
            .expect("preset")
            .to_chain()
            .expect("chain"),
        // With a prismatic joint (the Stanford arm's third).
        kinedec_dh::presets::stanford().to_chain().expect("chain"),
    ];
    for chain in cases {
        let n = chain.dof();
        let masses: Vec<f64> = (0..n).map(|i| 4.0 - 0.4 * i as f64).collect();
        let stiffness: Vec<Option<f64>> = (0..n).map(|i| Some(300.0 + 100.0 * i as f64)).collect();
        let mut compliance = Compliance::lumped(&chain, &masses, &stiffness);
        compliance.gravity = [1.0, -2.0, -9.0];
        compliance.links[n - 1].com = [0.05, -0.03, 0.1];
        let arm = NonRigid::new(
            chain,
            NonRigidEffects {
                couplings: vec![Coupling {
                    joint: n - 1,
                    driver: n - 2,
                    ratio: 0.2,
                }],
                compliance: Some(compliance),
            },
        )
        .expect("valid");
        let q: Vec<f64> = (0..n)
            .map(|i| 0.3 * ((i as f64) * 1.7).sin() + 0.1)
            .collect();
        let j = arm.jacobian(&q).expect("jacobian");
        for (c, col) in numeric_jacobian(&arm, &q).iter().enumerate() {
            for r in 0..6 {
                assert!(
                    (j[(r, c)] - col[r]).abs() < 1e-7,
                    "{}: J[{r},{c}] = {} against {}",
                    arm.name(),
                    j[(r, c)],
                    col[r]
                );
            }
        }
    }
}

#[test]
fn batches_json_and_simulation_agree_with_single_poses() {
    let chain = kinedec_dh::presets::paper_arm(3)
        .expect("preset")
        .to_chain()
        .expect("chain");
    let mut compliance =
        Compliance::lumped(&chain, &[1.0, 2.0, 0.5], &[Some(500.0), None, Some(80.0)]);
    compliance.links[2] = LinkMass {
        mass: 0.7,
        com: [0.1, 0.0, 0.02],
    };
    let arm = NonRigid::new(
        chain,
        NonRigidEffects {
            couplings: vec![Coupling {
                joint: 0,
                driver: 1,
                ratio: 0.01,
            }],
            compliance: Some(compliance),
        },
    )
    .expect("valid");
    let text = serde_json::to_string(&arm).expect("json");
    let back: NonRigid = serde_json::from_str(&text).expect("read back");
    assert_eq!(back, arm);
    let qs = [0.1, 0.2, -0.3, -0.5, 0.4, 0.7];
    let mut out = [Se3::identity(); 2];
    arm.fk_batch(&qs, &mut out).expect("batch");
    assert_eq!(out[1], arm.fk(&qs[3..]).expect("fk"));
    let mut sim = Simulated::new(arm.clone());
    assert_eq!(sim.move_and_observe(&qs[..3]).expect("moves"), out[0]);
    assert_eq!(sim.movements(), 1);
}

#[test]
fn invalid_effects_are_errors_naming_the_field() {
    let chain = planar();
    let check = |effects: NonRigidEffects, field: &str| match NonRigid::new(chain.clone(), effects)
    {
        Err(ChainError::InvalidChain { field: f, .. }) => assert_eq!(f, field),
        other => panic!("{field}: {other:?}"),
    };
    let coupling = |joint, driver, ratio| NonRigidEffects {
        couplings: vec![Coupling {
            joint,
            driver,
            ratio,
        }],
        compliance: None,
    };
    check(coupling(1, 1, 0.1), "couplings[0].driver");
    check(coupling(0, 2, 0.1), "couplings[0].driver");
    check(coupling(2, 0, 0.1), "couplings[0].joint");
    check(coupling(1, 0, f64::NAN), "couplings[0].ratio");
    let comp = |masses: &[f64], k: &[Option<f64>]| NonRigidEffects {
        couplings: vec![],
        compliance: Some(Compliance::lumped(&chain, masses, k)),
    };
    check(
        comp(&[1.0, -1.0], &[None, None]),
        "compliance.links[1].mass",
    );
    check(comp(&[1.0], &[None, None]), "compliance.links[1].mass");
    check(comp(&[1.0, 1.0], &[None]), "compliance.stiffness");
    check(
        comp(&[1.0, 1.0], &[Some(0.0), None]),
        "compliance.stiffness[0]",
    );
    check(
        comp(&[1.0, 1.0], &[None, Some(f64::NAN)]),
        "compliance.stiffness[1]",
    );
    let arm = NonRigid::new(chain.clone(), NonRigidEffects::default()).expect("valid");
    assert!(matches!(
        arm.fk(&[0.0]),
        Err(ChainError::WrongJointCount {
            got: 1,
            expected: 2
        })
    ));
    assert!(matches!(
        arm.actual_joints(&[0.0, f64::NAN]),
        Err(ChainError::NonFiniteJoint { joint: 1, .. })
    ));
}
