//! `--observations BAG`: ROS 2 bags (the fixtures of crates/bag/tests/fixtures, written by
//! rosbags) through the command line — a model of the fixtures' planar arm evaluated on the
//! bag's settled samples, and bad bags, each one line and exit status 2.

use crate::common;

use std::path::{Path, PathBuf};

use common::{run_bad, run_ok, write};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../bag/tests/fixtures")
        .join(name)
}

/// The fixtures' arm (`simbag.planar_fk`) as a DH robot: two revolute joints about z, links
/// of 0.7 m and 0.5 m, the tool 0.1 m above the plane.
const PLANAR: &str = r#"{"name":"planar","convention":"standard","joints":[
 {"type":"revolute","a":0.7,"alpha":0.0,"d":0.0,"offset":0.0,"limits":[-2.0,2.0]},
 {"type":"revolute","a":0.5,"alpha":0.0,"d":0.0,"offset":0.0,"limits":[-2.0,2.0]}],
 "base":[[1,0,0,0],[0,1,0,0],[0,0,1,0.1],[0,0,0,1]]}"#;

const NAMES: &[&str] = &["--joint-names", "shoulder,elbow"];

#[test]
fn a_bags_samples_are_observations_of_the_arm() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "planar.json", PLANAR);
    run_ok(
        &[
            "learn",
            "--robot",
            "planar.json",
            "--learner",
            "psom-trig",
            "--out",
            "m.json",
        ],
        d,
    );
    for bag in ["planar-zstd", "planar-be.mcap", "planar-lz4.mcap"] {
        let bag = fixture(bag);
        let mut args = vec![
            "eval",
            "--model",
            "m.json",
            "--observations",
            bag.to_str().unwrap(),
        ];
        args.extend(NAMES);
        let out = run_ok(&args, d);
        assert_eq!(out["test"], 3, "{out}");
        // psom-trig is exact on the arm: what is left is the tracker's 0.05 mm noise, averaged.
        let mean = out["error"]["position_mean_mm"].as_f64().unwrap();
        assert!(mean < 0.08, "{out}");
    }
}

#[test]
fn bad_bags_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "planar.json", PLANAR);
    run_ok(
        &[
            "learn",
            "--robot",
            "planar.json",
            "--learner",
            "psom-trig",
            "--out",
            "m.json",
        ],
        d,
    );
    let full = std::fs::read(fixture("planar-be.mcap")).unwrap();
    std::fs::write(d.join("truncated.mcap"), &full[..full.len() / 2]).unwrap();
    let lz4 = std::fs::read(fixture("planar-lz4.mcap")).unwrap();
    let mut corrupted = lz4.clone();
    for b in &mut corrupted[lz4.len() / 3..lz4.len() / 3 + 32] {
        *b ^= 0x5a;
    }
    std::fs::write(d.join("corrupted.mcap"), &corrupted).unwrap();
    let (zstd, offset, point) = (
        fixture("planar-zstd"),
        fixture("planar-offset"),
        fixture("planar-point"),
    );
    let zstd = zstd.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--observations", "truncated.mcap"],
            "truncated.mcap: not a readable MCAP file",
        ),
        (vec!["--observations", "corrupted.mcap"], "corrupted.mcap: "),
        (
            vec!["--observations", zstd, "--pose-topic", "/vrpn/tool/pose"],
            "no tracker topic /vrpn/tool/pose; the bag has /joint_states",
        ),
        (
            vec!["--observations", zstd, "--joint-names", "shoulder,wrist"],
            "lack the robot's joint(s) [\"wrist\"]",
        ),
        (
            vec!["--observations", zstd, "--settle-time", "5"],
            "no settled sample: 3 interval(s) rejected: 3 too short",
        ),
        (
            vec!["--observations", offset.to_str().unwrap()],
            "do not overlap: a gap of 997.",
        ),
        (
            vec!["--observations", point.to_str().unwrap()],
            "gives positions only",
        ),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["eval", "--model", "m.json"];
        args.extend(&extra);
        if !extra.contains(&"--joint-names") {
            args.extend(NAMES);
        }
        run_bad(&args, d, needle);
    }
    // A robot without joint names beside a bag.
    run_bad(
        &[
            "eval",
            "--model",
            "m.json",
            "--observations",
            zstd,
            "--robot",
            "planar.json",
        ],
        d,
        "has no joint names to match a bag's joint states: give --joint-names",
    );
}

#[test]
fn observations_extracts_a_bags_samples() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let zstd = fixture("planar-zstd");
    let mut args = vec!["observations", zstd.to_str().unwrap(), "--out", "s.jsonl"];
    args.extend(NAMES);
    let out = run_ok(&args, d);
    assert_eq!(out["samples"], 3, "{out}");
    assert_eq!(out["rejected"]["too_short"], 0, "{out}");
    // The record lines read back as observations: the movements, in time order.
    let text = std::fs::read_to_string(d.join("s.jsonl")).unwrap();
    let o = kinedec_driver::Observations::parse("s.jsonl", &text).unwrap();
    let joints: Vec<&[f64]> = o.rows().iter().map(|r| r.joints.as_slice()).collect();
    assert_eq!(joints, [&[0.0, 0.0][..], &[0.5, -0.25], &[1.0, 0.75]]);
    // Positions only: the plain CSV form, x, y, z; record lines refused.
    let point = fixture("planar-point");
    let mut args = vec!["observations", point.to_str().unwrap(), "--out", "p.csv"];
    args.extend(NAMES);
    let out = run_ok(&args, d);
    assert_eq!(out["positions_only"], true, "{out}");
    let csv = std::fs::read_to_string(d.join("p.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("q1,q2,x,y,z"), "{csv}");
    assert_eq!(csv.lines().count(), 4);
    let mut args = vec!["observations", point.to_str().unwrap(), "--out", "p.jsonl"];
    args.extend(NAMES);
    run_bad(&args, d, "positions only, and record lines carry poses");
}
