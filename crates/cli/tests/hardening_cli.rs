//! Faults a hostile or unlucky user meets: a save that fails or is killed mid-write leaves the
//! old model byte-identical; a closed stdout ends every subcommand quietly; a result that
//! overflowed is an error, never a `null` with status 0; and smaller inconsistencies (`--starts
//! 0`, `--only 2,2`, a failing `learn` that printed a progress line first).

use crate::common;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

use common::{paper_arm_workspace as workspace, run_bad, run_ok, write};
use kinedec_dh::presets;

const KINEDEC: &str = env!("CARGO_BIN_EXE_kinedec");

/// Runs `kinedec ARGS` in `dir` through `sh` with a file-size limit of `blocks` (512 or 1024
/// bytes each, depending on the shell); with `ignore_signal`, SIGXFSZ is ignored so that the
/// oversized write fails with an error instead of killing the process.
fn with_file_size_limit(dir: &Path, blocks: u32, ignore_signal: bool, args: &[&str]) -> Output {
    let trap = if ignore_signal { "trap '' XFSZ; " } else { "" };
    Command::new("sh")
        .arg("-c")
        .arg(format!("{trap}ulimit -f {blocks} && exec \"$0\" \"$@\""))
        .arg(KINEDEC)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Names of the files in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn a_failed_save_leaves_the_old_model_byte_identical() {
    let dir = workspace();
    let d = dir.path();
    let old = std::fs::read(d.join("m.json")).unwrap();
    assert!(old.len() > 4096, "the model must exceed the limit below");
    let files = listing(d);
    // learn --out over an existing model, and adapt --out onto its own --model.
    let learn = [
        "learn",
        "--robot",
        "arm.json",
        "--learner",
        "psom",
        "--nodes",
        "4",
        "--out",
        "m.json",
    ];
    let adapt = [
        "adapt",
        "--robot",
        "arm.json",
        "--model",
        "m.json",
        "--samples",
        "20",
        "--test",
        "20",
        "--out",
        "m.json",
    ];
    for args in [&learn[..], &adapt[..]] {
        // The write fails (EFBIG) and is reported: one line, status 2, no temporary file.
        let out = with_file_size_limit(d, 2, true, args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.starts_with("kinedec: error: cannot write the model to m.json: "),
            "{stderr}"
        );
        assert!(out.stdout.is_empty());
        assert_eq!(std::fs::read(d.join("m.json")).unwrap(), old, "{args:?}");
        assert_eq!(listing(d), files, "{args:?}");
        // The process is killed mid-write (SIGXFSZ): the old model is still intact.
        let out = with_file_size_limit(d, 2, false, args);
        assert!(!out.status.success(), "{args:?}");
        assert!(out.stdout.is_empty());
        assert_eq!(std::fs::read(d.join("m.json")).unwrap(), old, "{args:?}");
        // What a killed write can leave behind is its temporary file, never a damaged model.
        for name in listing(d).iter().filter(|n| !files.contains(n)) {
            assert!(
                name.starts_with(".m.json.") && name.ends_with(".tmp"),
                "{name}"
            );
            std::fs::remove_file(d.join(name)).unwrap();
        }
    }
    // Without the limit the same commands replace the model.
    run_ok(&learn, d);
    assert_ne!(std::fs::read(d.join("m.json")).unwrap(), old);
    // --out into a directory that does not exist, or onto a directory: the error names it.
    run_bad(
        &["learn", "--robot", "arm.json", "--out", "missing/m.json"],
        d,
        "cannot write the model to missing/m.json",
    );
    std::fs::create_dir_all(d.join("dir/inside")).unwrap();
    run_bad(
        &["learn", "--robot", "arm.json", "--out", "dir"],
        d,
        "cannot write the model to dir",
    );
}

/// Runs `kinedec ARGS` in `dir` with its stdout closed before it writes anything: the input
/// named `-`/`/dev/stdin` is fed only after the read end of stdout is gone.
fn with_closed_stdout(dir: &Path, args: &[&str], stdin: &[u8]) -> Output {
    let mut child = Command::new(KINEDEC)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut input = child.stdin.take().unwrap();
    input.write_all(stdin).unwrap();
    drop(input);
    child.wait_with_output().unwrap()
}

#[test]
fn a_closed_stdout_ends_every_subcommand_quietly() {
    let dir = workspace();
    let d = dir.path();
    let arm = std::fs::read(d.join("arm.json")).unwrap();
    let model = std::fs::read(d.join("m.json")).unwrap();
    let pose = presets::paper_arm(5)
        .unwrap()
        .fk(&[0.1, 0.2, -0.3, 0.4, 0.0])
        .unwrap();
    let target = serde_json::to_vec(&vec![pose.to_rows()]).unwrap();
    let cases: [(&[&str], &[u8]); 5] = [
        (&["fk", "--robot", "arm.json"], b"[[0, 0, 0, 0, 0]]"),
        (
            &[
                "learn",
                "--robot",
                "/dev/stdin",
                "--learner",
                "psom-trig",
                "--out",
                "l.json",
            ],
            &arm,
        ),
        (
            &["eval", "--robot", "arm.json", "--model", "/dev/stdin"],
            &model,
        ),
        (
            &[
                "ik",
                "--model",
                "m.json",
                "--target",
                "/dev/stdin",
                "--robot",
                "arm.json",
            ],
            &target,
        ),
        (
            &[
                "adapt",
                "--robot",
                "arm.json",
                "--model",
                "/dev/stdin",
                "--samples",
                "10",
                "--test",
                "10",
                "--out",
                "a.json",
            ],
            &model,
        ),
    ];
    for (args, stdin) in cases {
        let out = with_closed_stdout(d, args, stdin);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
    // The work was done: learn and adapt saved their models before printing.
    assert!(d.join("l.json").exists() && d.join("a.json").exists());
}

#[test]
fn overflowing_results_are_errors_naming_what_overflowed() {
    let dir = workspace();
    let d = dir.path();
    // A robot too large to compute with is refused on load, naming the field.
    let text = std::fs::read_to_string(d.join("arm.json"))
        .unwrap()
        .replacen("\"a\": 0.2", "\"a\": 1e200", 1);
    write(d, "huge.json", &text);
    for args in [
        &["fk", "--robot", "huge.json"][..],
        &["eval", "--robot", "huge.json", "--model", "m.json"][..],
    ] {
        run_bad(args, d, "huge.json: joints[0].a: 1e200 is too large");
    }
    // FK of joint values that overflow (prismatic joints, no limits): the vector is named.
    write(
        d,
        "slides.json",
        r#"{"convention": "standard", "joints": [{"type": "prismatic"}, {"type": "prismatic"}]}"#,
    );
    let out = Command::new(KINEDEC)
        .args(["fk", "--robot", "slides.json", "--no-limits"])
        .current_dir(d)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .and_then(|mut c| {
            c.stdin
                .take()
                .unwrap()
                .write_all(b"[[1, 2], [1e308, 1e308]]")?;
            c.wait_with_output()
        })
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with("kinedec: error: joints[1]: the pose is not finite"),
        "{stderr}"
    );
    // A model whose weights overflow the error statistics: an error, not `null` and status 0.
    let mut model: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("m.json")).unwrap()).unwrap();
    let weights = model["models"][0]["weights"].as_array_mut().unwrap();
    for w in weights.iter_mut() {
        *w = serde_json::json!(1e300);
    }
    // Edited weights no longer match their checksum; as a version 1 file (no checksums) it loads.
    model.as_object_mut().unwrap().remove("checksums");
    model["version"] = serde_json::json!(1);
    write(d, "heavy.json", &model.to_string());
    run_bad(
        &["eval", "--robot", "arm.json", "--model", "heavy.json"],
        d,
        "the result error.position_max_mm is not a finite number",
    );
    // A target beyond any robot's reach is refused with its translation.
    write(
        d,
        "far.json",
        "[[[1, 0, 0, 1e308], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]]",
    );
    run_bad(
        &["ik", "--model", "m.json", "--target", "far.json"],
        d,
        "far.json: pose 0: translation 1e308 m is out of any robot's reach",
    );
}

#[test]
fn smaller_inconsistencies_are_errors_in_the_users_terms() {
    let dir = workspace();
    let d = dir.path();
    let pose = presets::paper_arm(5).unwrap().fk(&[0.0; 5]).unwrap();
    write(
        d,
        "t.json",
        &serde_json::to_string(&vec![pose.to_rows()]).unwrap(),
    );
    run_bad(
        &[
            "ik", "--model", "m.json", "--target", "t.json", "--starts", "0",
        ],
        d,
        "--starts must be at least 1",
    );
    run_bad(
        &[
            "adapt", "--robot", "arm.json", "--model", "m.json", "--only", "2,2", "--out", "x.json",
        ],
        d,
        "--only: block 2 is given twice",
    );
    run_bad(
        &[
            "learn", "--robot", "arm.json", "--noise", "-1e300,0", "--out", "x.json",
        ],
        d,
        // Not 300 digits.
        "--noise: position sigma (m) = -1e300 must be finite and >= 0",
    );
    // Values no robot could mean are refused by the option that carries them, in one line
    // (clap's "For more information" tail is not repeated after our pointer to the help).
    for (extra, needle) in [
        (
            ["--noise", "0,1e300"],
            "orientation sigma (rad) = 1e300 is larger than π rad",
        ),
        (
            ["--noise", "1e10,0"],
            "position sigma (m) = 1e10 is larger than 1e9 m",
        ),
        (
            ["--reference", "1e300,0,0,0,0"],
            "invalid value '1e300' for '--reference <Q1,Q2,...>': 1e300 is not a joint value \
             (finite, within ±1e9 rad or m) (see `kinedec learn --help`)",
        ),
        (
            ["--ranges", "0:1e300"],
            "\"0:1e300\": 1e300 is not a joint value",
        ),
    ] {
        let mut args = vec!["learn", "--robot", "arm.json", "--out", "x.json"];
        args.extend_from_slice(&extra);
        run_bad(&args, d, needle);
    }
    // A failing learn prints exactly one line on stderr (no progress line before it) when
    // stderr is not a terminal.
    let out = Command::new(KINEDEC)
        .args(["learn", "--robot", "arm.json", "--reference", "0,0,1,0,0"])
        .args(["--out", "x.json"])
        .current_dir(d)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(!d.join("x.json").exists());
}
