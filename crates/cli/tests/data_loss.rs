//! No campaign lost through a wrong path: `--resume` on a file that is not a record leaves it
//! untouched and exits 2; an output naming a file the run reads or records to (however it is
//! spelled: `./`, absolute, a symbolic or hard link) is refused before anything is written.

use crate::common;

use std::path::Path;

use common::{paper_arm_workspace as workspace, run_bad, run_ok};

/// `learn` of the workspace's arm with a small psom-trig grid (35 movements).
fn learn_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["learn", "--robot", "arm.json", "--learner", "psom-trig"];
    a.extend_from_slice(extra);
    a
}

fn bytes(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap()
}

#[test]
fn resuming_from_a_file_that_is_not_a_record_leaves_it_untouched() {
    let dir = workspace();
    let d = dir.path();
    // A model file, a binary file, a record cut in its first line, a sparse gigabyte of zeros.
    std::fs::write(
        d.join("binary"),
        [0x7f, b'E', b'L', b'F', 2, 1, 1, 0, 0xff, 0],
    )
    .unwrap();
    std::fs::write(d.join("cut-first.jsonl"), br#"{"move":[0.1,0.2,0.3"#).unwrap();
    let zeros = std::fs::File::create(d.join("zeros")).unwrap();
    zeros.set_len(1 << 30).unwrap();
    drop(zeros);
    for name in ["m.json", "binary", "cut-first.jsonl"] {
        let before = bytes(d, name);
        run_bad(
            &learn_args(&["--resume", name, "--out", "new.json"]),
            d,
            &format!("{name}:1: not a record file"),
        );
        assert_eq!(bytes(d, name), before, "{name} was changed");
        assert!(!d.join("new.json").exists());
    }
    run_bad(
        &learn_args(&["--resume", "zeros", "--out", "new.json"]),
        d,
        "zeros:1: not a record file (the line is longer than 1048576 bytes (1 MiB",
    );
    assert_eq!(std::fs::metadata(d.join("zeros")).unwrap().len(), 1 << 30);
    // A real record with a cut last line: told, then dropped, and the run completes.
    run_ok(
        &learn_args(&["--record", "rec.jsonl", "--out", "a.json"]),
        d,
    );
    let mut rec = bytes(d, "rec.jsonl");
    let whole = rec.clone();
    rec.extend_from_slice(br#"{"move":[0.1,"#);
    std::fs::write(d.join("rec.jsonl"), &rec).unwrap();
    let out = assert_cmd::cargo::cargo_bin_cmd!("kinedec")
        .args(learn_args(&["--resume", "rec.jsonl", "--out", "b.json"]))
        .current_dir(d)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("35 recorded movements; dropping a cut last line from the file (line 36"),
        "{stderr}"
    );
    assert_eq!(bytes(d, "rec.jsonl"), whole);
    assert_eq!(bytes(d, "a.json"), bytes(d, "b.json"));
}

#[test]
fn an_output_that_is_an_input_or_the_record_is_refused_however_it_is_spelled() {
    let dir = workspace();
    let d = dir.path();
    run_ok(
        &learn_args(&["--record", "rec.jsonl", "--out", "a.json"]),
        d,
    );
    let rec = bytes(d, "rec.jsonl");
    let model = bytes(d, "m.json");
    let absolute = d.join("rec.jsonl").display().to_string();
    std::os::unix::fs::symlink("rec.jsonl", d.join("link.jsonl")).unwrap();
    std::fs::hard_link(d.join("rec.jsonl"), d.join("hard.jsonl")).unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    for (resume, out) in [
        ("rec.jsonl", "rec.jsonl"),
        ("rec.jsonl", "./rec.jsonl"),
        ("rec.jsonl", absolute.as_str()),
        ("rec.jsonl", "sub/../rec.jsonl"),
        ("link.jsonl", "rec.jsonl"),
        ("rec.jsonl", "hard.jsonl"),
    ] {
        run_bad(
            &learn_args(&["--resume", resume, "--out", out]),
            d,
            &format!("--out {out} is the same file as --resume {resume}"),
        );
    }
    // --record onto the output; --observations onto the output; the robot file.
    run_bad(
        &learn_args(&["--record", "r.jsonl", "--out", "./r.jsonl"]),
        d,
        "--out ./r.jsonl is the same file as --record r.jsonl",
    );
    assert!(!d.join("r.jsonl").exists());
    run_bad(
        &[
            "learn",
            "--observations",
            "rec.jsonl",
            "--learner",
            "psom-trig",
            "--ranges",
            "-1:1,-1:1,-1:1,-1:1,-1:1",
            "--out",
            "link.jsonl",
        ],
        d,
        "--out link.jsonl is the same file as --observations rec.jsonl",
    );
    run_bad(
        &learn_args(&["--out", "./arm.json"]),
        d,
        "--out ./arm.json is the same file as --robot arm.json",
    );
    run_bad(
        &["plan", "--robot", "arm.json", "--out", "arm.json"],
        d,
        "--out arm.json is the same file as --robot arm.json",
    );
    // Recording the movements of eval or adapt into the model file.
    run_bad(
        &[
            "eval", "--robot", "arm.json", "--model", "m.json", "--record", "./m.json",
        ],
        d,
        "--record ./m.json is the same file as --model m.json",
    );
    run_bad(
        &[
            "adapt", "--robot", "arm.json", "--model", "m.json", "--record", "m.json", "--out",
            "n.json",
        ],
        d,
        "--record m.json is the same file as --model m.json",
    );
    assert_eq!(bytes(d, "rec.jsonl"), rec);
    assert_eq!(bytes(d, "m.json"), model);
    // --record naming the resumed file is --resume alone: nothing recorded twice.
    run_ok(
        &learn_args(&[
            "--resume",
            "rec.jsonl",
            "--record",
            "./rec.jsonl",
            "--out",
            "c.json",
        ]),
        d,
    );
    assert_eq!(bytes(d, "rec.jsonl"), rec);
    assert_eq!(bytes(d, "a.json"), bytes(d, "c.json"));
}

#[test]
fn a_driver_that_does_not_exit_after_its_stdin_is_closed_loses_nothing() {
    let dir = workspace();
    let d = dir.path();
    // Every movement answered, then the driver stays (5 s of grace, then killed).
    let lingering = format!(
        "sh -c '{} --robot arm.json; exec sleep 30'",
        env!("CARGO_BIN_EXE_kinedec-sim-driver")
    );
    let out = assert_cmd::cargo::cargo_bin_cmd!("kinedec")
        .args([
            "learn",
            "--driver",
            &lingering,
            "--learner",
            "psom-trig",
            "--out",
            "driven.json",
        ])
        .current_dir(d)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("did not exit within 5 s of its stdin being closed and was killed"),
        "{stderr}"
    );
    let result: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["samples"], 35);
    run_ok(&learn_args(&["--out", "sim.json"]), d);
    assert_eq!(bytes(d, "driven.json"), bytes(d, "sim.json"));
}
