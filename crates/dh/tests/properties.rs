//! Property tests of `kinedec-dh` over random robots: JSON round trips are exact, every
//! standard chain equals its shifted modified-DH counterpart, batches equal single calls, and
//! link frames end at the end effector.

use kinedec_dh::{Convention, DhRobot, Joint};
use kinedec_lie::{Se3, Vector3};
use proptest::prelude::*;

fn joint() -> impl Strategy<Value = Joint> {
    (
        any::<bool>(),
        -1.0..1.0f64,
        -3.2..3.2f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
        prop::option::of((-3.0..0.0f64, 0.0..3.0f64)),
    )
        .prop_map(|(revolute, a, alpha, fixed, offset, limits)| {
            let j = if revolute {
                Joint::revolute(a, alpha, fixed)
            } else {
                Joint::prismatic(a, alpha, 3.0 * fixed)
            }
            .with_offset(offset);
            match limits {
                Some((lo, hi)) => j.with_limits(lo, hi),
                None => j,
            }
        })
}

fn pose() -> impl Strategy<Value = Se3> {
    (
        prop::array::uniform3(-2.0..2.0f64),
        prop::array::uniform3(-3.2..3.2f64),
    )
        .prop_map(|(t, r)| {
            Se3::from_translation(Vector3::from(t))
                * Se3::from_rotation_z(r[0])
                * Se3::from_rotation_x(r[1])
                * Se3::from_rotation_z(r[2])
        })
}

fn robot(convention: Option<Convention>) -> impl Strategy<Value = DhRobot> {
    (
        any::<bool>(),
        prop::collection::vec(joint(), 1..10),
        pose(),
        pose(),
    )
        .prop_map(move |(modified, joints, base, tool)| {
            let c = convention.unwrap_or(if modified {
                Convention::Modified
            } else {
                Convention::Standard
            });
            DhRobot::new("random robot \"quoted\"", c, joints, base, tool).unwrap()
        })
}

fn max_diff(a: &Se3, b: &Se3) -> f64 {
    (a.to_homogeneous() - b.to_homogeneous()).abs().max()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn json_round_trip_is_exact(r in robot(None)) {
        let back = DhRobot::from_json_str(&r.to_json_string()).unwrap();
        prop_assert_eq!(back, r);
    }

    #[test]
    fn standard_chain_equals_shifted_modified_chain(
        r in robot(Some(Convention::Standard)),
        seed in prop::collection::vec(-3.0..3.0f64, 10),
    ) {
        let joints = r.joints();
        let shifted: Vec<Joint> = (0..joints.len())
            .map(|i| {
                let mut j = joints[i];
                (j.a, j.alpha) = if i == 0 { (0.0, 0.0) } else { (joints[i - 1].a, joints[i - 1].alpha) };
                j
            })
            .collect();
        let last = joints[joints.len() - 1];
        let tool = Se3::from_translation(Vector3::new(last.a, 0.0, 0.0))
            * Se3::from_rotation_x(last.alpha)
            * r.tool();
        let m = DhRobot::new("m", Convention::Modified, shifted, *r.base(), tool).unwrap();
        let q = &seed[..r.dof()];
        let d = max_diff(&r.fk(q).unwrap(), &m.fk(q).unwrap());
        prop_assert!(d < 1e-12, "differ by {d:e}");
    }

    #[test]
    fn batch_equals_single_and_frames_end_at_fk(
        r in robot(None),
        seed in prop::collection::vec(-3.0..3.0f64, 10 * 21),
    ) {
        let dof = r.dof();
        // 21 configurations: two full 8-lane blocks and a remainder of 5.
        let qs: Vec<f64> = seed[..21 * dof].to_vec();
        let poses = r.fk_many(&qs).unwrap();
        for (q, pose) in qs.chunks(dof).zip(&poses) {
            prop_assert_eq!(*pose, r.fk(q).unwrap());
            let frames = r.link_frames(q).unwrap();
            prop_assert_eq!(frames.len(), dof + 2);
            prop_assert!(max_diff(frames.last().unwrap(), pose) < 1e-12);
        }
    }
}
