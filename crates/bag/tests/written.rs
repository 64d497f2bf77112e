//! Bags written with `McapRecorder`: a motion profile of dwells and moves read back.

use kinedec_bag::{BagOptions, McapRecorder, Measurement, Rejection, read_settled};
use kinedec_lie::{Se3, Vector3};

fn names() -> Vec<String> {
    vec!["a".into(), "b".into()]
}

/// 100 Hz for `seconds` from `t0`, the joints at `q(t)`, the tracker at `pose(t)`.
fn segment(
    bag: &mut McapRecorder,
    t0: f64,
    seconds: f64,
    q: impl Fn(f64) -> [f64; 2],
    pose: impl Fn(f64) -> Se3,
) -> f64 {
    let n = (seconds * 100.0).round() as u64;
    for k in 0..n {
        let t = t0 + k as f64 * 0.01;
        bag.write((t * 1e9).round() as u64, &q(t), &pose(t))
            .unwrap();
    }
    t0 + n as f64 * 0.01
}

#[test]
fn dwells_become_samples_and_the_rest_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("profile.mcap");
    let mut bag = McapRecorder::create(&path, names(), "/tracker", "world").unwrap();
    let still = Se3::from_translation(Vector3::new(0.4, 0.0, 0.1));
    // 1 s at rest, a 1 s move, 1 s at rest, 0.3 s stop, 1 s dwell with a wobbling tracker.
    let mut t = segment(&mut bag, 10.0, 1.0, |_| [0.0, 0.0], |_| still);
    let t1 = t;
    t = segment(&mut bag, t, 1.0, |s| [s - t1, 0.0], |_| still);
    let moved = Se3::from_translation(Vector3::new(0.5, 0.0, 0.1));
    t = segment(&mut bag, t, 1.0, |_| [1.0, 0.0], |_| moved);
    t = segment(&mut bag, t, 0.3, |_| [1.0, 0.5], |_| moved);
    let wobble =
        move |s: f64| Se3::from_translation(Vector3::new(0.6 + 0.01 * (40.0 * s).sin(), 0.0, 0.1));
    segment(&mut bag, t, 1.0, |_| [1.0, -0.5], wobble);
    bag.finish().unwrap();
    let settled = read_settled(&path, &BagOptions::new(names())).unwrap();
    assert_eq!(settled.samples.len(), 2, "{:?}", settled.report);
    assert_eq!(settled.samples[0].joints, vec![0.0, 0.0]);
    assert_eq!(settled.samples[1].joints, vec![1.0, 0.0]);
    let Measurement::Pose(p) = &settled.samples[1].measurement else {
        panic!("a pose tracker")
    };
    assert!((p.translation() - moved.translation()).norm() < 1e-12);
    let why: Vec<&Rejection> = settled.report.rejected.iter().map(|r| &r.why).collect();
    assert!(
        matches!(
            why.as_slice(),
            [Rejection::TooShort { .. }, Rejection::NotSteady { .. }]
        ),
        "{why:?}"
    );
    assert_eq!(settled.report.tracker, "/tracker");
}
