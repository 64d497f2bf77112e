//! `kinedec learn/eval/adapt --driver` through the `kinedec-sim-driver` binary over stdio and
//! TCP, `--record`/`--resume` after a driver dies mid-run, and plan → record →
//! `learn --observations` (JSON lines and CSV).

use crate::common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

use assert_cmd::cargo::cargo_bin_cmd;
use common::{run_bad, run_ok};
use serde_json::Value;

/// The `kinedec-sim-driver` binary of this package, built by cargo with the tests.
fn sim_driver() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_kinedec-sim-driver"))
}

/// The `--driver` command serving `robot_args` over stdio.
fn driver(robot_args: &str) -> String {
    format!("{} {robot_args}", sim_driver().display())
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

/// psom-trig on 2 blocks inside ±1 rad (the ur5 preset's limits are ±2π, wider than the
/// trigonometric basis takes).
const LEARN: &[&str] = &[
    "--learner",
    "psom-trig",
    "--chains",
    "2",
    "--ranges",
    "-1:1,-1:1,-1:1,-1:1,-1:1,-1:1",
];

fn args<'a>(head: &[&'a str], tail: &[&'a str]) -> Vec<&'a str> {
    head.iter().chain(tail).copied().collect()
}

#[test]
fn learning_through_the_driver_over_stdio_gives_the_same_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run_ok(
        &args(&["learn", "--preset", "ur5", "--out", "a.json"], LEARN),
        d,
    );
    let spec = driver("--preset ur5");
    let out = run_ok(
        &args(&["learn", "--driver", &spec, "--out", "b.json"], LEARN),
        d,
    );
    assert_eq!(read(d, "a.json"), read(d, "b.json"));
    // 27 grid nodes per block and a reference movement, minus repeated joint vectors.
    assert_eq!(out["samples"], 53);
    // A URDF robot, in process and served by the driver.
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5e.urdf");
    let chain = ["--base", "base_link", "--tip", "tool0"];
    run_ok(
        &args(
            &args(&["learn", "--urdf", urdf], &chain),
            &args(&["--out", "c.json"], LEARN),
        ),
        d,
    );
    let spec = driver(&format!("--urdf {urdf} --base base_link --tip tool0"));
    run_ok(
        &args(&["learn", "--driver", &spec, "--out", "e.json"], LEARN),
        d,
    );
    assert_eq!(read(d, "c.json"), read(d, "e.json"));
}

#[test]
fn learning_over_tcp_gives_the_same_model_file_and_eval_the_same_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run_ok(
        &args(&["learn", "--preset", "ur5", "--out", "a.json"], LEARN),
        d,
    );
    let mut server = Command::new(sim_driver())
        .args(["--preset", "ur5", "--listen", "127.0.0.1:0"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(server.stderr.take().unwrap());
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    let address = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_owned();
    let learned = std::panic::catch_unwind(|| {
        run_ok(
            &args(&["learn", "--driver", &address, "--out", "b.json"], LEARN),
            d,
        );
        let observed = run_ok(
            &[
                "eval", "--driver", &address, "--model", "b.json", "--test", "40", "--seed", "3",
            ],
            d,
        );
        let simulated = run_ok(
            &[
                "eval", "--preset", "ur5", "--model", "b.json", "--test", "40", "--seed", "3",
            ],
            d,
        );
        (observed, simulated)
    });
    let _ = server.kill();
    let _ = server.wait();
    let (observed, simulated) = learned.unwrap();
    assert_eq!(read(d, "a.json"), read(d, "b.json"));
    // The driver reports the same poses as the true FK, so the statistics are identical.
    assert_eq!(observed, simulated);
    assert!(observed["error"]["position_max_mm"].as_f64().unwrap() < 1e-6);
}

#[cfg(unix)]
#[test]
fn a_run_whose_driver_dies_at_movement_900_resumes_with_the_349_missing_movements() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let learn = [
        "--learner",
        "psom",
        "--nodes",
        "5",
        "--blocks",
        "4,4",
        "--seed",
        "4",
    ];
    run_ok(
        &args(
            &["learn", "--preset", "paper-arm-8", "--out", "whole.json"],
            &learn,
        ),
        d,
    );
    // `sed -u 900q` passes 900 requests on and exits: the driver then sees the end of its
    // input and exits while kinedec waits for the answer to movement 900.
    let dying = format!(
        "sh -c 'sed -u 900q | {} --preset paper-arm-8'",
        sim_driver().display()
    );
    let out = cargo_bin_cmd!("kinedec")
        .args(args(
            &[
                "learn",
                "--driver",
                &dying,
                "--record",
                "rec.jsonl",
                "--move-timeout",
                "20",
                "--out",
                "cut.json",
            ],
            &learn,
        ))
        .current_dir(d)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("movement 900") && stderr.contains("exited"),
        "{stderr}"
    );
    assert!(!d.join("cut.json").exists());
    assert_eq!(read(d, "rec.jsonl").lines().count(), 900);

    let spec = driver("--preset paper-arm-8");
    let out = cargo_bin_cmd!("kinedec")
        .args(args(
            &[
                "learn",
                "--driver",
                &spec,
                "--resume",
                "rec.jsonl",
                "--out",
                "resumed.json",
            ],
            &learn,
        ))
        .current_dir(d)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("900 recorded movements"), "{stderr}");
    assert!(
        stderr.contains("900 movements replayed from the record, 349 made"),
        "{stderr}"
    );
    let result: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["samples"], 1249);
    assert_eq!(read(d, "rec.jsonl").lines().count(), 1249);
    assert_eq!(read(d, "whole.json"), read(d, "resumed.json"));
}

#[test]
fn plan_record_and_learn_from_observations_gives_the_same_model() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ranges = "-0.5:0.5,-0.5:0.5,-0.5:0.5,-0.5:0.5,-0.5:0.5";
    let robot = [
        "--preset",
        "paper-arm-5",
        "--ranges",
        ranges,
        "--learner",
        "psom",
        "--nodes",
        "4",
        "--chains",
        "2",
        "--seed",
        "9",
    ];
    // The plan of a robot kinedec does not see, and of the simulated one, are the same.
    let planned = cargo_bin_cmd!("kinedec")
        .args([
            "plan",
            "--dof",
            "5",
            "--ranges",
            ranges,
            "--learner",
            "psom",
            "--nodes",
            "4",
            "--chains",
            "2",
            "--seed",
            "9",
        ])
        .output()
        .unwrap();
    assert!(planned.status.success());
    let plan = String::from_utf8(planned.stdout).unwrap();
    let from_robot = cargo_bin_cmd!("kinedec")
        .args(args(&["plan"], &robot))
        .output()
        .unwrap();
    assert_eq!(plan, String::from_utf8(from_robot.stdout).unwrap());
    let lines: Vec<Value> = plan
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4 * 4 * 4 + 1 + 4 * 4);
    assert!(lines.iter().enumerate().all(|(k, l)| l["id"] == k));

    // Record: learn on the robot with --record; the record's movements are the plan's.
    let learned = run_ok(
        &args(
            &["learn", "--record", "rec.jsonl", "--out", "a.json"],
            &robot,
        ),
        d,
    );
    assert_eq!(learned["samples"], lines.len());
    let record = read(d, "rec.jsonl");
    for (line, planned) in record.lines().zip(&lines) {
        let row: Value = serde_json::from_str(line).unwrap();
        assert_eq!(row["move"], planned["move"]);
    }
    // Learn from the record, its rows reversed, with an extra row: the same model file.
    let mut rows: Vec<&str> = record.lines().collect();
    rows.reverse();
    let extra =
        r#"{"move":[0.5,0.5,0.5,0.5,0.5],"pose":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}"#;
    rows.insert(3, extra);
    std::fs::write(d.join("shuffled.jsonl"), rows.join("\n") + "\n").unwrap();
    let from_file = [
        "--ranges",
        ranges,
        "--learner",
        "psom",
        "--nodes",
        "4",
        "--chains",
        "2",
        "--seed",
        "9",
    ];
    run_ok(
        &args(
            &[
                "learn",
                "--observations",
                "shuffled.jsonl",
                "--dof",
                "5",
                "--out",
                "b.json",
            ],
            &from_file,
        ),
        d,
    );
    assert_eq!(read(d, "a.json"), read(d, "b.json"));

    // CSV with rotation-matrix columns: the same model to 1e-12 (its poses are checked and
    // re-orthonormalised on reading).
    let mut csv = String::from("q1,q2,q3,q4,q5,r11,r12,r13,r21,r22,r23,r31,r32,r33,x,y,z\n");
    for line in record.lines() {
        let row: Value = serde_json::from_str(line).unwrap();
        let q: Vec<String> = row["move"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.to_string())
            .collect();
        let p = &row["pose"];
        let r: Vec<String> = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| p[i][j].to_string())
            .collect();
        let t: Vec<String> = (0..3).map(|i| p[i][3].to_string()).collect();
        csv += &format!("{},{},{}\n", q.join(","), r.join(","), t.join(","));
    }
    std::fs::write(d.join("obs.csv"), csv).unwrap();
    run_ok(
        &args(
            &["learn", "--observations", "obs.csv", "--out", "c.json"],
            &from_file,
        ),
        d,
    );
    let eval = |model: &str| {
        run_ok(
            &[
                "eval",
                "--preset",
                "paper-arm-5",
                "--model",
                model,
                "--test",
                "50",
            ],
            d,
        )
    };
    let (a, c) = (eval("a.json"), eval("c.json"));
    for key in ["position_mean_mm", "orientation_mean_deg"] {
        let (x, y) = (
            a["error"][key].as_f64().unwrap(),
            c["error"][key].as_f64().unwrap(),
        );
        assert!((x - y).abs() < 1e-9, "{key}: {x} vs {y}");
    }

    // Missing movements: the error counts them and lists the first five with their ids.
    let kept: Vec<&str> = record.lines().skip(7).collect();
    std::fs::write(d.join("short.jsonl"), kept.join("\n") + "\n").unwrap();
    run_bad(
        &args(
            &["learn", "--observations", "short.jsonl", "--out", "d.json"],
            &from_file,
        ),
        d,
        "7 of 81 planned movements have no observation in short.jsonl",
    );
    run_bad(
        &args(
            &["learn", "--observations", "short.jsonl", "--out", "d.json"],
            &from_file,
        ),
        d,
        "id 0 [",
    );
    run_bad(
        &args(
            &[
                "learn",
                "--observations",
                "obs.csv",
                "--dof",
                "6",
                "--out",
                "d.json",
            ],
            &from_file,
        ),
        d,
        "--dof 6, but the observations in obs.csv have 5 joints",
    );
}

#[test]
fn adapting_through_the_driver_and_from_observations() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run_ok(
        &args(&["learn", "--preset", "ur5", "--out", "m.json"], LEARN),
        d,
    );
    // The same robot: adapting changes nothing measurable.
    let spec = driver("--preset ur5");
    let out = run_ok(
        &[
            "adapt",
            "--driver",
            &spec,
            "--model",
            "m.json",
            "--samples",
            "30",
            "--test",
            "20",
            "--record",
            "adapt.jsonl",
            "--out",
            "a.json",
        ],
        d,
    );
    assert_eq!(out["samples"], 30);
    assert!(out["after"]["position_max_mm"].as_f64().unwrap() < 1e-6);
    // Test movements first, then the adaptation samples, all recorded.
    assert_eq!(read(d, "adapt.jsonl").lines().count(), 50);
    // eval on the recorded rows: every one, no movement.
    let out = run_ok(
        &["eval", "--observations", "adapt.jsonl", "--model", "m.json"],
        d,
    );
    assert_eq!(out["test"], 50);
    assert!(out["error"]["position_max_mm"].as_f64().unwrap() < 1e-6);
    let out = run_ok(
        &[
            "adapt",
            "--observations",
            "adapt.jsonl",
            "--model",
            "m.json",
            "--out",
            "b.json",
        ],
        d,
    );
    assert_eq!(out["samples"], 50);
    assert!(out["before"]["position_max_mm"].as_f64().unwrap() < 1e-6);
}

#[test]
fn driver_failures_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run_bad(
        &[
            "learn",
            "--driver",
            "/nonexistent/driver",
            "--out",
            "m.json",
        ],
        d,
        "cannot start driver \"/nonexistent/driver\"",
    );
    run_bad(
        &["learn", "--driver", "tcp://127.0.0.1:1", "--out", "m.json"],
        d,
        "cannot connect to driver at tcp://127.0.0.1:1",
    );
    // A driver that dies: its stderr is passed through, the error is one line.
    let out = cargo_bin_cmd!("kinedec")
        .args([
            "learn",
            "--driver",
            "sh -c 'echo first words >&2; echo last words >&2; exit 3'",
            "--out",
            "m.json",
        ])
        .current_dir(d)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines,
        [
            "first words",
            "last words",
            "kinedec: error: driver sh -c 'echo first words >&2; echo last words >&2; exit 3' \
             exited with exit status: 3 before sending its hello line (its stderr is above)"
        ]
    );
    // A driver that says hello and never answers: the per-move timeout ends the run.
    run_bad(
        &[
            "learn",
            "--driver",
            r#"sh -c 'echo {\"kinedec_driver\":1,\"dof\":1,\"limits\":[[-1,1]]}; exec sleep 30'"#,
            "--move-timeout",
            "0.5",
            "--chains",
            "1",
            "--out",
            "m.json",
        ],
        d,
        "movement 0: no answer within 0.5 s (the per-move timeout; raise it with --move-timeout)",
    );
    run_bad(
        &[
            "learn",
            "--driver",
            "sh -c 'echo not json'",
            "--out",
            "m.json",
        ],
        d,
        "bad hello line: not a protocol line",
    );
    let spec = driver("--preset ur5");
    run_bad(
        &[
            "learn",
            "--driver",
            &spec,
            "--noise",
            "0.001,0.001",
            "--out",
            "m.json",
        ],
        d,
        "--noise is for simulated robots",
    );
    run_bad(
        &[
            "learn", "--driver", &spec, "--preset", "ur5", "--out", "m.json",
        ],
        d,
        "cannot be used with",
    );
    run_ok(
        &args(&["learn", "--preset", "ur5", "--out", "m.json"], LEARN),
        d,
    );
    run_bad(
        &["eval", "--observations", "x.jsonl", "--model", "m.json"],
        d,
        "x.jsonl",
    );
}

/// The independent driver of `examples/drivers/planar_arm.py` (written from docs/DRIVER.md
/// alone, Python standard library only) over stdio: learning through it gives the model of
/// the same arm as a DH file, to rounding, and `eval --driver` agrees.
#[test]
fn the_python_planar_arm_driver_learns_the_same_arm_as_its_dh_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("planar.json"),
        r#"{"name": "planar", "convention": "standard", "joints": [
            {"type": "revolute", "a": 0.4, "limits": [-2.0, 2.0]},
            {"type": "revolute", "a": 0.3, "limits": [-2.5, 2.5]}]}"#,
    )
    .unwrap();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/drivers/planar_arm.py"
    );
    let spec = format!("python3 {script}");
    let learn = ["--learner", "psom-trig", "--chains", "2"];
    let a = run_ok(
        &args(
            &["learn", "--robot", "planar.json", "--out", "dh.json"],
            &learn,
        ),
        d,
    );
    let b = run_ok(
        &args(&["learn", "--driver", &spec, "--out", "py.json"], &learn),
        d,
    );
    assert_eq!(a["samples"], b["samples"]);
    // Each model against the other robot: exact up to rounding (psom-trig, 3 nodes).
    for (source, model) in [
        (["--robot", "planar.json"], "py.json"),
        (["--driver", spec.as_str()], "dh.json"),
    ] {
        let out = run_ok(
            &args(
                &["eval"],
                &args(&source, &["--model", model, "--test", "100"]),
            ),
            d,
        );
        assert!(
            out["error"]["position_max_mm"].as_f64().unwrap() < 1e-9,
            "{model}: {out}"
        );
        assert!(out["error"]["orientation_max_deg"].as_f64().unwrap() < 1e-9);
    }
}
