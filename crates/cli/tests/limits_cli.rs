//! `--max-memory` and `adapt --outlier-threshold` end to end: requests too large for the memory
//! budget are refused before anything is allocated or moved, and an observation far from the
//! model is skipped and counted instead of being learned.

use crate::common;

use common::{run_bad, run_ok};
use kinedec_dh::presets;
use serde_json::{Value, json};

#[test]
fn learning_beyond_the_memory_budget_is_refused_naming_the_size() {
    let dir = common::paper_arm_workspace();
    let d = dir.path();
    // 100⁴ nodes × 12 × 8 bytes per block: far beyond any machine.
    run_bad(
        &[
            "learn",
            "--preset",
            "paper-arm-8",
            "--nodes",
            "100",
            "--blocks",
            "4,4",
            "--out",
            "big.json",
        ],
        d,
        "more than the memory limit",
    );
    assert!(!d.join("big.json").exists());
    // A small request under a budget that is too tight for it, and the same under a larger one.
    let args = [
        "learn", "--robot", "arm.json", "--nodes", "5", "--out", "m5.json",
    ];
    let mut tight = args.to_vec();
    tight.extend(["--max-memory", "1K"]);
    run_bad(&tight, d, "more than the memory limit of 1024 bytes");
    let mut roomy = args.to_vec();
    roomy.extend(["--max-memory", "1G"]);
    run_ok(&roomy, d);
    // Bad budgets are one line naming the option.
    for bad in ["0", "12X", "1.5G", "99999999999T"] {
        let mut a = args.to_vec();
        a.extend(["--max-memory", bad]);
        run_bad(&a, d, "--max-memory");
    }
}

#[test]
fn a_huge_test_set_is_refused_before_allocating() {
    let dir = common::paper_arm_workspace();
    let d = dir.path();
    run_bad(
        &[
            "eval",
            "--robot",
            "arm.json",
            "--model",
            "m.json",
            "--test",
            "100000000000",
        ],
        d,
        "--test 100000000000",
    );
    run_bad(
        &[
            "adapt",
            "--robot",
            "arm.json",
            "--model",
            "m.json",
            "--samples",
            "100000000000",
            "--out",
            "a.json",
        ],
        d,
        "--samples 100000000000",
    );
}

#[test]
fn adapt_skips_and_counts_an_outlier_beyond_the_threshold() {
    let dir = common::paper_arm_workspace();
    let d = dir.path();
    // Observations of the true arm at 12 joint vectors; row 4 is moved 10 m away.
    let moves: Vec<Vec<f64>> = (0..12)
        .map(|i| {
            (0..5)
                .map(|j| 0.05 * f64::from(i) - 0.02 * f64::from(j))
                .collect()
        })
        .collect();
    let arm = presets::paper_arm(5).unwrap();
    let mut lines = String::new();
    for (i, q) in moves.iter().enumerate() {
        let mut pose = arm.fk(q).unwrap().to_rows();
        if i == 4 {
            pose[0][3] += 10.0;
        }
        lines.push_str(&json!({"move": q, "pose": pose}).to_string());
        lines.push('\n');
    }
    std::fs::write(d.join("obs.jsonl"), lines).unwrap();
    let adapt = |extra: &[&str]| -> Value {
        let mut a = vec![
            "adapt",
            "--observations",
            "obs.jsonl",
            "--model",
            "m.json",
            "--samples",
            "12",
            "--out",
            "a.json",
        ];
        a.extend_from_slice(extra);
        run_ok(&a, d)
    };
    let skipping = adapt(&["--outlier-threshold", "0.5,0.5"]);
    assert_eq!(skipping["skipped"], json!([4]), "{skipping}");
    // The errors are measured on every row, the outlier's included: skipped, it stays 10 m from
    // the (unchanged, exact) model; learned, the model is pulled towards it.
    let max = |v: &Value| v["after"]["position_max_mm"].as_f64().unwrap();
    assert!((max(&skipping) - 10_000.0).abs() < 1e-6, "{skipping}");
    let learning = adapt(&[]);
    assert_eq!(learning["skipped"], json!([]), "{learning}");
    assert!(
        max(&learning) < max(&skipping) - 1.0,
        "learned {} mm, skipped {} mm",
        max(&learning),
        max(&skipping)
    );
    run_bad(
        &[
            "adapt",
            "--observations",
            "obs.jsonl",
            "--model",
            "m.json",
            "--out",
            "a.json",
            "--outlier-threshold",
            "0.5",
        ],
        d,
        "--outlier-threshold",
    );
}

#[test]
fn a_grid_of_one_node_per_joint_is_refused_in_the_users_numbering() {
    let dir = tempfile::tempdir().unwrap();
    run_bad(
        &[
            "learn",
            "--preset",
            "paper-arm-5",
            "--nodes",
            "5,5,1,5,5",
            "--out",
            "x.json",
        ],
        dir.path(),
        "--nodes: joint 3 has 1 node(s)",
    );
    assert!(!dir.path().join("x.json").exists());
}

#[test]
fn a_full_disk_on_stdout_is_one_line_and_status_2_in_every_subcommand() {
    let dir = common::paper_arm_workspace();
    let d = dir.path();
    std::fs::write(d.join("q.json"), "[[0, 0, 0, 0, 0]]").unwrap();
    std::fs::write(
        d.join("t.json"),
        serde_json::to_string(
            &presets::paper_arm(5)
                .unwrap()
                .fk(&[0.1; 5])
                .unwrap()
                .to_rows(),
        )
        .unwrap(),
    )
    .unwrap();
    let runs: [&[&str]; 5] = [
        &["fk", "--robot", "arm.json", "--joints", "q.json"],
        &[
            "learn",
            "--robot",
            "arm.json",
            "--learner",
            "psom-trig",
            "--out",
            "m2.json",
        ],
        &[
            "eval", "--robot", "arm.json", "--model", "m.json", "--test", "10",
        ],
        &[
            "ik", "--robot", "arm.json", "--model", "m.json", "--target", "t.json",
        ],
        &[
            "adapt",
            "--robot",
            "arm.json",
            "--model",
            "m.json",
            "--samples",
            "5",
            "--out",
            "a.json",
        ],
    ];
    for args in runs {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_kinedec"))
            .args(args)
            .current_dir(d)
            .stdout(full)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(
            stderr.contains("No space left on device"),
            "{args:?}: {stderr}"
        );
    }
}
