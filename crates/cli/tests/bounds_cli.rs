//! Memory and time bounded everywhere, messages naming the real cause: a driver's hello
//! announcing 10⁹ joints, `/dev/zero` or a sparse gigabyte as a URDF, a model, a record or
//! observations, observations beyond `--max-memory`, the same movement twice with poses a
//! metre apart, a CSV without its header and a timeout beyond the cap are each one line with
//! status 2, before anything large is allocated.

use crate::common;

use std::path::Path;

use common::{run_bad, run_ok, write};

/// Movements of the 5-joint paper arm inside ±0.5 rad, psom with 3 nodes on 2 blocks (the
/// same options learn from a robot and from its recorded observations).
const LEARN: &[&str] = &[
    "--ranges",
    "-0.5:0.5,-0.5:0.5,-0.5:0.5,-0.5:0.5,-0.5:0.5",
    "--learner",
    "psom",
    "--nodes",
    "3",
];

fn args<'a>(head: &[&'a str]) -> Vec<&'a str> {
    head.iter().chain(LEARN).copied().collect()
}

fn sparse(dir: &Path, name: &str, len: u64) {
    std::fs::File::create(dir.join(name))
        .unwrap()
        .set_len(len)
        .unwrap();
}

#[test]
fn a_hello_announcing_a_billion_joints_is_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    for dof in ["1000000000", "18446744073709551615"] {
        let hello = format!("sh -c 'echo \"{{\\\"kinedec_driver\\\": 1, \\\"dof\\\": {dof}}}\"'");
        run_bad(
            &args(&["learn", "--driver", &hello, "--out", "m.json"]),
            dir.path(),
            "must be an integer from 1 to 1000",
        );
    }
}

#[test]
fn devices_and_sparse_giants_are_refused_at_once_stating_the_cap() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sparse(d, "big.urdf", 1 << 30);
    sparse(d, "big.json", 2 << 30);
    run_bad(
        &["fk", "--urdf", "/dev/zero"],
        d,
        "/dev/zero: not a URDF file (it starts with byte 0x00, expected '<')",
    );
    run_bad(
        &["fk", "--urdf", "big.urdf"],
        d,
        "big.urdf: 1073741824 bytes, more than a URDF file may have (16777216 bytes, 16 MiB)",
    );
    run_bad(
        &["fk", "--robot", "big.json"],
        d,
        "big.json: 2147483648 bytes, more than a robot file may have (16777216 bytes, 16 MiB)",
    );
    run_bad(
        &["eval", "--preset", "paper-arm-5", "--model", "/dev/zero"],
        d,
        "/dev/zero: not a model file (it starts with byte 0x00, expected '{')",
    );
    run_bad(
        &["eval", "--preset", "paper-arm-5", "--model", "big.json"],
        d,
        "big.json: 2147483648 bytes, more than a model file may have (1073741824 bytes, 1024 MiB)",
    );
    // Observations: the line cap, before any row is kept.
    run_bad(
        &args(&["learn", "--observations", "big.urdf", "--out", "m.json"]),
        d,
        "big.urdf:1: the line is longer than 1048576 bytes (1 MiB",
    );
    run_bad(
        &[
            "learn",
            "--observations",
            "/dev/zero",
            "--ranges",
            "-1:1",
            "--out",
            "m.json",
        ],
        d,
        "/dev/zero:1: the line is longer than 1048576 bytes",
    );
}

#[test]
fn observations_beyond_the_memory_limit_are_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut csv = String::from("q1,q2,q3,q4,q5,x,y,z,qw,qx,qy,qz\n");
    for i in 0..2000 {
        csv += &format!("{},0,0,0,0,{i},0,0,1,0,0,0\n", i as f64 * 1e-4);
    }
    write(d, "many.csv", &csv);
    run_bad(
        &args(&[
            "learn",
            "--observations",
            "many.csv",
            "--max-memory",
            "64K",
            "--out",
            "m.json",
        ]),
        d,
        "many.csv: 2001 lines of observations of 5 joints need about",
    );
    run_ok(
        &args(&["learn", "--preset", "paper-arm-5", "--out", "a.json"]),
        d,
    );
    run_bad(
        &[
            "eval",
            "--observations",
            "many.csv",
            "--model",
            "a.json",
            "--max-memory",
            "64K",
        ],
        d,
        "many.csv: 2001 lines of observations of 5 joints need about",
    );
}

#[test]
fn the_same_movement_twice_with_poses_a_metre_apart_is_an_error_naming_both_lines() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run_ok(
        &args(&[
            "learn",
            "--preset",
            "paper-arm-5",
            "--record",
            "rec.jsonl",
            "--out",
            "a.json",
        ]),
        d,
    );
    let rec = std::fs::read_to_string(d.join("rec.jsonl")).unwrap();
    let first = rec.lines().next().unwrap();
    let n = rec.lines().count();
    // The first movement again: once as recorded, once with its x moved by 1 m.
    let value: serde_json::Value = serde_json::from_str(first).unwrap();
    let mut moved = value.clone();
    let x = moved["pose"][0][3].as_f64().unwrap();
    moved["pose"][0][3] = serde_json::json!(x + 1.0);
    write(d, "same.jsonl", &format!("{rec}{first}\n"));
    write(d, "moved.jsonl", &format!("{rec}{moved}\n"));
    let result = run_ok(
        &args(&["learn", "--observations", "same.jsonl", "--out", "b.json"]),
        d,
    );
    assert_eq!(
        result["repeats"],
        serde_json::json!({"movements": 1, "rows": 2, "merged": "averaged"})
    );
    assert_eq!(
        std::fs::read(d.join("a.json")).unwrap(),
        std::fs::read(d.join("b.json")).unwrap()
    );
    let conflict = format!(
        "moved.jsonl: lines 1 and {} record the same movement (every joint within 1e-9) but \
         disagree: positions 1000.000 mm apart (the tolerance is 1.000 mm)",
        n + 1
    );
    run_bad(
        &args(&["learn", "--observations", "moved.jsonl", "--out", "c.json"]),
        d,
        &conflict,
    );
    // The same in a record being resumed: refused, the record unchanged.
    let before = std::fs::read(d.join("moved.jsonl")).unwrap();
    run_bad(
        &args(&[
            "learn",
            "--preset",
            "paper-arm-5",
            "--resume",
            "moved.jsonl",
            "--out",
            "c.json",
        ]),
        d,
        &conflict,
    );
    assert_eq!(std::fs::read(d.join("moved.jsonl")).unwrap(), before);
    assert!(!d.join("c.json").exists());
}

#[test]
fn messages_name_the_real_cause() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(
        d,
        "headless.csv",
        "-1.0,-1.0,0,0,0,1,0,0,0\n0.5,0.5,0,0,0,1,0,0,0\n",
    );
    run_bad(
        &[
            "learn",
            "--observations",
            "headless.csv",
            "--ranges",
            "-1:1,-1:1",
            "--out",
            "m.json",
        ],
        d,
        "headless.csv:1: the header row is missing: the first row holds numbers (-1.0, …)",
    );
    run_bad(
        &args(&[
            "learn",
            "--preset",
            "paper-arm-5",
            "--move-timeout",
            "1e12",
            "--out",
            "m.json",
        ]),
        d,
        "\"1e12\" s is longer than the longest timeout, 1e9 s (about 32 years)",
    );
}
