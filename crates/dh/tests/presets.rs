//! Our FK of preset and synthetic robots against reference poses computed independently with
//! Peter Corke's Robotics Toolbox for Python (roboticstoolbox-python 1.5.0, `fkine`), run once
//! by hand; the numbers are pasted here so the tests need no Python.

use kinedec_dh::{Convention, DhRobot, Joint, presets};
use kinedec_lie::{Se3, Vector3};

/// The top three rows of a reference pose.
type Rows = [[f64; 4]; 3];

fn check(robot: &DhRobot, q: &[f64], expected: &Rows) {
    let pose = robot.fk(q).unwrap().to_rows();
    for (i, row) in expected.iter().enumerate() {
        for (j, &e) in row.iter().enumerate() {
            assert!(
                (pose[i][j] - e).abs() < 1e-12,
                "{}: entry ({i},{j}) = {} vs reference {e}",
                robot.name(),
                pose[i][j]
            );
        }
    }
    assert_eq!(pose[3], [0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn puma560_standard_dh_matches_the_robotics_toolbox() {
    // rtb.models.DH.Puma560().fkine(q)
    check(
        &presets::puma560(),
        &[0.1, -0.4, 0.7, 1.1, -0.6, 0.3],
        &[
            [
                0.16469740045483375,
                -0.98510306403311,
                -0.04946432569032634,
                0.30303554351333295,
            ],
            [
                0.857466026922118,
                0.11821283127371382,
                0.5007771352574419,
                -0.1203984169173418,
            ],
            [
                -0.48746977235293054,
                -0.12489067120818519,
                0.8641617564364621,
                0.9221925159907867,
            ],
        ],
    );
}

#[test]
fn puma560_akb_modified_dh_matches_the_robotics_toolbox() {
    // DHRobot of RevoluteMDH links with the AKB parameters.
    check(
        &presets::puma560_akb(),
        &[0.1, -0.4, 0.7, 1.1, -0.6, 0.3],
        &[
            [
                0.1646974004548338,
                -0.98510306403311,
                0.04946432569032635,
                0.48879616803205184,
            ],
            [
                0.857466026922118,
                0.11821283127371379,
                -0.5007771352574419,
                0.19989684308802905,
            ],
            [
                0.48746977235293054,
                0.12489067120818523,
                0.8641617564364621,
                0.5879061338444005,
            ],
        ],
    );
}

#[test]
fn stanford_arm_with_prismatic_joint_matches_the_robotics_toolbox() {
    // rtb.models.DH.Stanford().fkine(q)
    check(
        &presets::stanford(),
        &[0.3, -0.5, 0.6, 0.8, -0.7, 1.2],
        &[
            [
                0.4636536517540495,
                -0.165656580155622,
                -0.870392548604524,
                -0.3143186781389963,
            ],
            [
                0.6411700180442317,
                0.7407243293581093,
                0.20057037632247426,
                0.04272052804787067,
            ],
            [
                0.6114951342212743,
                -0.6510647935099265,
                0.4496535727374825,
                0.9385495371342236,
            ],
        ],
    );
}

#[test]
fn panda_modified_dh_matches_the_robotics_toolbox() {
    // rtb.models.DH.Panda() with its gripper tool removed.
    check(
        &presets::panda(),
        &[0.2, -0.3, 0.4, -1.5, 0.5, 1.8, -0.6],
        &[
            [
                0.24087516813801832,
                0.9471296122273423,
                0.211954360692498,
                0.3248849922168334,
            ],
            [
                0.7363542148438053,
                -0.3206054098289485,
                0.5958142675953433,
                0.3321342422620802,
            ],
            [
                0.6322670509019465,
                0.01255662496438641,
                -0.7746487639654885,
                0.8282391468256356,
            ],
        ],
    );
}

#[test]
fn ur5_kr5_irb140_match_the_robotics_toolbox() {
    // UR5 with Universal Robots' d1 = 0.089159 (rtb's model has 0.089459).
    check(
        &presets::ur5(),
        &[0.5, -1.2, 1.0, -0.4, 0.9, -2.0],
        &[
            [
                -0.7942207803303043,
                0.5446695820455236,
                -0.2693480990946051,
                -0.48925860844564045,
            ],
            [
                -0.062433681269551525,
                -0.5140811305346334,
                -0.8554663211789026,
                -0.44995375866276255,
            ],
            [
                -0.6044132589004437,
                -0.6626127357835705,
                0.4422996437289516,
                0.5214869012681256,
            ],
        ],
    );
    check(
        &presets::kr5(),
        &[0.2, -0.3, 0.4, -1.5, 0.5, 1.8],
        &[
            [
                0.8909931773608412,
                0.40044791476337754,
                -0.21394537961380558,
                0.7699418178660746,
            ],
            [
                0.4538359024045389,
                -0.772256183833998,
                0.4445822311100706,
                0.21218931049922152,
            ],
            [
                0.012811384979404204,
                -0.49321582911724665,
                -0.869812631733465,
                -0.15159892112254003,
            ],
        ],
    );
    check(
        &presets::irb140(),
        &[0.2, -0.3, 0.4, -1.5, 0.5, 1.8],
        &[
            [
                0.9973910863842914,
                -0.06810623147209918,
                -0.02392826855065136,
                0.36693444378064904,
            ],
            [
                -0.07104146124674485,
                -0.8672368114551272,
                -0.49280160677606516,
                0.04266447219857781,
            ],
            [
                0.012811384979404164,
                0.49321582911724665,
                -0.869812631733465,
                0.023747870529757256,
            ],
        ],
    );
}

#[test]
fn paper_arm_8_matches_the_robotics_toolbox() {
    check(
        &presets::paper_arm(8).unwrap(),
        &[0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.75],
        &[
            [
                0.8836026537137677,
                0.3446263327063062,
                -0.3169842916540026,
                1.4916692756939833,
            ],
            [
                -0.15532322845474603,
                0.8543714093944976,
                0.4959074404681329,
                -0.05354549553663937,
            ],
            [
                0.4417250785866501,
                -0.38895010684490416,
                0.8084533192046129,
                -0.047848757264034536,
            ],
        ],
    );
}

/// `SE3(0.1, -0.2, 0.3) * SE3.Rx(0.4) * SE3.Rz(-0.3)` and `SE3(0, 0.05, 0.12) * SE3.Ry(0.7)`.
fn synthetic_base_tool() -> (Se3, Se3) {
    let base = Se3::from_translation(Vector3::new(0.1, -0.2, 0.3))
        * Se3::from_rotation_x(0.4)
        * Se3::from_rotation_z(-0.3);
    let (s, c) = 0.7f64.sin_cos();
    let tool = Se3::from_parts(
        kinedec_lie::Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        Vector3::new(0.0, 0.05, 0.12),
    )
    .unwrap();
    (base, tool)
}

#[test]
fn synthetic_modified_dh_with_prismatic_offsets_base_tool_matches_the_robotics_toolbox() {
    let (base, tool) = synthetic_base_tool();
    let robot = DhRobot::new(
        "synthetic-mdh",
        Convention::Modified,
        vec![
            Joint::revolute(0.1, 0.3, 0.05).with_offset(0.2),
            Joint::prismatic(-0.2, -1.1, 0.4).with_offset(0.1),
            Joint::revolute(0.3, 2.0, -0.07).with_offset(-0.5),
        ],
        base,
        tool,
    )
    .unwrap();
    check(
        &robot,
        &[0.6, 0.25, -0.9],
        &[
            [
                -0.12830363633004707,
                0.6926228178027846,
                0.7097970196918397,
                0.1402511489802522,
            ],
            [
                0.5573700296654207,
                0.6423453264812174,
                -0.5260524038330271,
                -0.01835162264981008,
            ],
            [
                -0.8202906966041095,
                0.32812514961012806,
                -0.46846244167283674,
                0.6119045897138532,
            ],
        ],
    );
}

#[test]
fn synthetic_standard_dh_with_prismatic_offsets_base_tool_matches_the_robotics_toolbox() {
    let (base, tool) = synthetic_base_tool();
    let robot = DhRobot::new(
        "synthetic-dh",
        Convention::Standard,
        vec![
            Joint::prismatic(0.15, 0.7, -0.3).with_offset(0.05),
            Joint::revolute(-0.25, -1.3, 0.11).with_offset(0.4),
            Joint::revolute(0.05, 3.0, -0.2).with_offset(-1.0),
            Joint::prismatic(0.0, 0.2, 1.1).with_offset(-0.02),
        ],
        base,
        tool,
    )
    .unwrap();
    check(
        &robot,
        &[0.3, -0.8, 1.4, 0.12],
        &[
            [
                0.43738044842437507,
                -0.8668599481483643,
                -0.23927426445881672,
                -0.20740183949746122,
            ],
            [
                -0.7590265900351105,
                -0.21316988675720533,
                -0.6151725245811883,
                -0.3500623540282418,
            ],
            [
                0.48226235490214764,
                0.45067996369500984,
                -0.7512060911415054,
                0.42574050689210075,
            ],
        ],
    );
}
