//! Helpers shared by the end-to-end tests of the `kinedec` subcommands: run the binary and
//! check either its JSON output or its one-line error.

use std::path::Path;

use assert_cmd::cargo::cargo_bin_cmd;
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
