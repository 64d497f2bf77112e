//! Bags the ROS 2 Python tooling wrote (`rosbags`, and the `mcap` package for lz4 chunks):
//! `tests/fixtures/`, made by `ros/make_fixtures.py` — a planar two-link arm standing at
//! (0, 0), (0.5, -0.25) and (1.0, 0.75) for 0.7 s each, 25 Hz joint states and tracker, the
//! tracker's noise 0.05 mm and 0.05 mrad.

use std::path::{Path, PathBuf};

use kinedec_bag::{BagError, BagOptions, Measurement, PoseSource, Rejection, read_settled};
use kinedec_lie::{Se3, Vector3};

pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

pub fn names() -> Vec<String> {
    vec!["shoulder".into(), "elbow".into()]
}

const MOVEMENTS: [[f64; 2]; 3] = [[0.0, 0.0], [0.5, -0.25], [1.0, 0.75]];

/// The fixtures' arm (`simbag.planar_fk`).
fn planar_fk(q: [f64; 2]) -> Se3 {
    let (a, b) = (q[0], q[0] + q[1]);
    let t = Vector3::new(
        0.7 * a.cos() + 0.5 * b.cos(),
        0.7 * a.sin() + 0.5 * b.sin(),
        0.1,
    );
    Se3::from_translation(t) * Se3::from_rotation_z(b)
}

/// Samples at the three movements, poses within 5 σ/√n of the arm's.
fn check_poses(path: &Path, options: &BagOptions) -> Vec<Se3> {
    let settled = read_settled(path, options).unwrap();
    assert_eq!(settled.samples.len(), 3, "{:?}", settled.report);
    let mut poses = Vec::new();
    for (s, q) in settled.samples.iter().zip(MOVEMENTS) {
        assert_eq!(s.joints, q.to_vec());
        let Measurement::Pose(p) = s.measurement else {
            panic!("{path:?}: a pose tracker")
        };
        let truth = planar_fk(q);
        // 0.05 mm per coordinate over at least 10 messages: 5 σ of the mean is below 0.08 mm.
        assert!(p.translation_distance(&truth) < 8e-5, "{path:?} {s:?}");
        assert!(p.rotation_angle(&truth) < 8e-5, "{path:?} {s:?}");
        assert!(s.tracker_messages >= 10, "{s:?}");
        poses.push(p);
    }
    poses
}

#[test]
fn every_container_and_byte_order_gives_the_same_samples() {
    let o = BagOptions::new(names());
    check_poses(&fixture("planar-zstd"), &o);
    // The same messages (same seed) big-endian, uncompressed, as a bare file; and lz4 chunks.
    let be = check_poses(&fixture("planar-be.mcap"), &o);
    let lz4 = check_poses(&fixture("planar-lz4.mcap"), &o);
    assert_eq!(be, lz4);
    // A directory without metadata.yaml: its .mcap files.
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        fixture("planar-zstd/planar-zstd.mcap"),
        dir.path().join("a.mcap"),
    )
    .unwrap();
    check_poses(dir.path(), &o);
}

#[test]
fn a_tf_frame_pair_is_the_tracker() {
    let mut o = BagOptions::new(names());
    o.pose = PoseSource::Frames {
        parent: "base".into(),
        child: "tool".into(),
    };
    check_poses(&fixture("planar-tf"), &o);
    o.pose = PoseSource::Frames {
        parent: "base".into(),
        child: "camera".into(),
    };
    let e = read_settled(fixture("planar-tf"), &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no transform names the frame \"camera\""), "{e}");
}

#[test]
fn positions_only_trackers_give_positions() {
    let settled = read_settled(fixture("planar-point"), &BagOptions::new(names())).unwrap();
    assert!(settled.positions_only());
    for (s, q) in settled.samples.iter().zip(MOVEMENTS) {
        let Measurement::Position(p) = s.measurement else {
            panic!("positions only")
        };
        assert!((p - planar_fk(q).translation()).norm() < 8e-5);
    }
}

#[test]
fn clocks_apart_are_an_error_naming_the_gap_until_offset() {
    let mut o = BagOptions::new(names());
    let e = read_settled(fixture("planar-offset"), &o).unwrap_err();
    let BagError::NoOverlap { gap, .. } = e else {
        panic!("{e}")
    };
    // The tracker's clock is 1000 s ahead; the recording lasts 2.7 s.
    assert!((gap - (1000.0 - 2.7)).abs() < 0.1, "{gap}");
    o.clock_offset = -1000.0;
    check_poses(&fixture("planar-offset"), &o);
}

#[test]
fn a_lost_marker_rejects_the_interval() {
    let settled = read_settled(fixture("planar-lost"), &BagOptions::new(names())).unwrap();
    assert_eq!(settled.samples.len(), 2);
    assert_eq!(settled.samples[1].joints, vec![1.0, 0.75]);
    assert!(
        matches!(
            settled.report.rejected.as_slice(),
            [r] if matches!(r.why, Rejection::TrackerLost { longest_gap, .. } if longest_gap > 0.25)
        ),
        "{:?}",
        settled.report.rejected
    );
}

#[test]
fn joints_are_matched_by_name() {
    let zstd = fixture("planar-zstd");
    let mut o = BagOptions::new(vec!["elbow".into(), "shoulder".into()]);
    let settled = read_settled(&zstd, &o).unwrap();
    assert_eq!(settled.samples[1].joints, vec![-0.25, 0.5]);
    o.joint_names = vec!["shoulder".into(), "wrist".into()];
    let e = read_settled(&zstd, &o).unwrap_err().to_string();
    assert!(e.contains("lack the robot's joint(s) [\"wrist\"]"), "{e}");
    assert!(e.contains("\"gripper\""), "{e}");
    o.joint_names = vec!["a".into(), "b".into()];
    let e = read_settled(&zstd, &o).unwrap_err().to_string();
    assert!(
        e.contains("lack the robot's joint(s) [\"a\", \"b\"]"),
        "{e}"
    );
}

#[test]
fn missing_topics_list_what_the_bag_has() {
    let zstd = fixture("planar-zstd");
    let mut o = BagOptions::new(names());
    o.joint_topic = "/arm/joint_states".into();
    let e = read_settled(&zstd, &o).unwrap_err().to_string();
    assert!(e.contains("no joint-state topic /arm/joint_states; the bag has /joint_states (sensor_msgs/msg/JointState, 68 messages), /tracker/pose (geometry_msgs/msg/PoseStamped, 68 messages)"), "{e}");
    o = BagOptions::new(names());
    o.pose = PoseSource::Topic("/vrpn/tool/pose".into());
    let e = read_settled(&zstd, &o).unwrap_err().to_string();
    assert!(
        e.contains("no tracker topic /vrpn/tool/pose; the bag has"),
        "{e}"
    );
    o.pose = PoseSource::Topic("/joint_states".into());
    let e = read_settled(&zstd, &o).unwrap_err().to_string();
    assert!(e.contains("is a sensor_msgs/msg/JointState"), "{e}");
}

#[test]
fn no_settled_interval_says_what_was_rejected() {
    let mut o = BagOptions::new(names());
    o.settle_time = 5.0;
    let e = read_settled(fixture("planar-zstd"), &o)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no settled sample: 3 interval(s) rejected: 3 too short"),
        "{e}"
    );
}
