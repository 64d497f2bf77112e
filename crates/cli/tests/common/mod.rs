//! Helpers shared by the end-to-end tests of the `kinedec` subcommands: run the binary and
//! check either its JSON output or its one-line error.

use std::path::{Path, PathBuf};

use assert_cmd::cargo::cargo_bin_cmd;
use kinedec_dh::presets;
use serde_json::Value;

/// Runs `kinedec ARGS` in `dir`, asserts success and returns stdout parsed as JSON.
pub fn run_ok(args: &[&str], dir: &Path) -> Value {
    let out = cargo_bin_cmd!("kinedec")
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Runs `kinedec ARGS` in `dir` and asserts exit status 2, an empty stdout and exactly one
/// `kinedec: error:` line on stderr that contains `needle`.
pub fn run_bad(args: &[&str], dir: &Path, needle: &str) {
    let out = cargo_bin_cmd!("kinedec")
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("kinedec: error:"))
        .collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(errors[0].contains(needle), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty());
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A directory with `arm.json` (the 5-joint paper arm) and `m.json`, a psom-trig model of it.
pub fn paper_arm_workspace() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(
        d,
        "arm.json",
        &presets::paper_arm(5).unwrap().to_json_string(),
    );
    run_ok(
        &[
            "learn",
            "--robot",
            "arm.json",
            "--learner",
            "psom-trig",
            "--out",
            "m.json",
        ],
        d,
    );
    dir
}
