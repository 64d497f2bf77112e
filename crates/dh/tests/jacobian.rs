//! The analytic geometric and body Jacobians of `kinedec-dh` against central finite
//! differences of FK, over random robots (standard and modified DH, revolute and prismatic
//! joints, offsets, base and tool).

use kinedec_dh::{Convention, DhRobot, Joint, presets};
use kinedec_lie::{Se3, Vector3};
use nalgebra::Matrix3;
use proptest::prelude::*;

/// `vee` of the skew part of `m`.
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// Column `i` of the geometric Jacobian `[ω; v]` by central differences of FK.
fn numeric_column(robot: &DhRobot, q: &[f64], i: usize, h: f64) -> (Vector3<f64>, Vector3<f64>) {
    let mut qp = q.to_vec();
    let mut qm = q.to_vec();
    qp[i] += h;
    qm[i] -= h;
    let tp = robot.fk(&qp).unwrap();
    let tm = robot.fk(&qm).unwrap();
    let t = robot.fk(q).unwrap();
    let dr = (tp.rotation() - tm.rotation()) / (2.0 * h);
    let w = vee(&(dr * t.rotation().transpose()));
    let v = (tp.translation() - tm.translation()) / (2.0 * h);
    (w, v)
}

fn check_jacobian(robot: &DhRobot, q: &[f64]) -> Result<(), TestCaseError> {
    let jac = robot.jacobian(q).unwrap();
    let body = robot.jacobian_body(q).unwrap();
    let rt = robot.fk(q).unwrap().rotation().transpose();
    prop_assert_eq!(jac.ncols(), robot.dof());
    for i in 0..robot.dof() {
        let (w, v) = numeric_column(robot, q, i, 1e-6);
        let jw = jac.fixed_view::<3, 1>(0, i).into_owned();
        let jv = jac.fixed_view::<3, 1>(3, i).into_owned();
        // Central differences with h = 1e-6 on O(1) quantities: error ~1e-9.
        prop_assert!((jw - w).norm() < 1e-7, "ω column {i}: {jw:?} vs {w:?}");
        prop_assert!((jv - v).norm() < 1e-7, "v column {i}: {jv:?} vs {v:?}");
        let bw = body.fixed_view::<3, 1>(0, i).into_owned();
        let bv = body.fixed_view::<3, 1>(3, i).into_owned();
        prop_assert!((bw - rt * w).norm() < 1e-7);
        prop_assert!((bv - rt * v).norm() < 1e-7);
    }
    Ok(())
}

fn joint_strategy() -> impl Strategy<Value = Joint> {
    (
        any::<bool>(),
        -0.5..0.5f64,
        -3.2..3.2f64,
        -0.5..0.5f64,
        -1.0..1.0f64,
    )
        .prop_map(|(revolute, a, alpha, fixed, offset)| {
            if revolute {
                Joint::revolute(a, alpha, fixed).with_offset(offset)
            } else {
                Joint::prismatic(a, alpha, 3.0 * fixed).with_offset(0.3 * offset)
            }
        })
}

fn pose_strategy() -> impl Strategy<Value = Se3> {
    (
        prop::array::uniform3(-1.0..1.0f64),
        prop::array::uniform3(-3.2..3.2f64),
    )
        .prop_map(|(t, r)| {
            Se3::from_translation(Vector3::from(t))
                * Se3::from_rotation_z(r[0])
                * Se3::from_rotation_x(r[1])
                * Se3::from_rotation_z(r[2])
        })
}

fn robot_and_q() -> impl Strategy<Value = (DhRobot, Vec<f64>)> {
    (
        any::<bool>(),
        prop::collection::vec(joint_strategy(), 1..8),
        pose_strategy(),
        pose_strategy(),
    )
        .prop_flat_map(|(modified, joints, base, tool)| {
            let n = joints.len();
            let convention = if modified {
                Convention::Modified
            } else {
                Convention::Standard
            };
            let robot = DhRobot::new("random", convention, joints, base, tool).unwrap();
            (Just(robot), prop::collection::vec(-2.0..2.0f64, n))
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn jacobian_matches_central_differences((robot, q) in robot_and_q()) {
        check_jacobian(&robot, &q)?;
    }
}

#[test]
fn jacobian_of_presets_matches_central_differences() {
    for robot in [
        presets::puma560(),
        presets::stanford(),
        presets::panda(),
        presets::ur5(),
    ] {
        let q: Vec<f64> = (0..robot.dof()).map(|i| 0.3 + 0.1 * i as f64).collect();
        check_jacobian(&robot, &q).unwrap();
    }
}

#[test]
fn planar_jacobian_is_the_textbook_one() {
    let arm = presets::planar(&[1.0, 0.5]).unwrap();
    let (q1, q2) = (0.4, -0.9);
    let j = arm.jacobian(&[q1, q2]).unwrap();
    let (s1, c1) = q1.sin_cos();
    let (s12, c12) = (q1 + q2).sin_cos();
    // Rows [ωx ωy ωz vx vy vz].
    let expected = [
        [0.0, 0.0],
        [0.0, 0.0],
        [1.0, 1.0],
        [-s1 - 0.5 * s12, -0.5 * s12],
        [c1 + 0.5 * c12, 0.5 * c12],
        [0.0, 0.0],
    ];
    for (r, row) in expected.iter().enumerate() {
        for (c, &e) in row.iter().enumerate() {
            assert!(
                (j[(r, c)] - e).abs() < 1e-12,
                "J[{r},{c}] = {} vs {e}",
                j[(r, c)]
            );
        }
    }
}

/// The body Jacobian is the right-perturbation Jacobian of kinedec-lie's tangent order `[ω; v]`:
/// `K(q + h·e_i) ≈ K(q) · exp(h · J_b e_i)` with an error of order `h²`.
#[test]
fn body_jacobian_agrees_with_the_lie_exponential() {
    for robot in [presets::panda(), presets::stanford(), presets::kr5()] {
        let q: Vec<f64> = robot
            .limits()
            .iter()
            .map(|&(lo, hi)| 0.4 * lo + 0.6 * hi)
            .collect();
        let body = robot.jacobian_body(&q).unwrap();
        let k = robot.fk(&q).unwrap();
        let h = 1e-5;
        for i in 0..robot.dof() {
            let mut qh = q.clone();
            qh[i] += h;
            let xi = body.column(i).into_owned() * h;
            let predicted = k * Se3::exp(&nalgebra::Vector6::from_column_slice(xi.as_slice()));
            let actual = robot.fk(&qh).unwrap();
            let err = (predicted.to_homogeneous() - actual.to_homogeneous())
                .abs()
                .max();
            assert!(err < 1e-8, "{} joint {i}: error {err:e}", robot.name());
        }
    }
}
