//! `manifest.json`: what produced a run — git revision, seeds, crate versions, time, threads.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// Provenance of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// `git rev-parse HEAD` of the working tree, when available.
    pub git_revision: Option<String>,
    /// Whether the working tree had uncommitted changes (`git status --porcelain`).
    pub git_dirty: Option<bool>,
    /// The plan's name.
    pub plan: String,
    /// The master seed.
    pub seed: u64,
    /// Experiments run, in order.
    pub experiments: Vec<String>,
    /// Wall time per experiment, seconds.
    pub wall_time_s: BTreeMap<String, f64>,
    /// Total wall time, seconds.
    pub total_wall_time_s: f64,
    /// Rayon worker threads.
    pub threads: usize,
    /// Versions of the kinedec crates that produced the numbers.
    pub crate_versions: BTreeMap<String, String>,
    /// `rustc --version` of the compiler used to build the harness, when available.
    pub rustc: Option<String>,
    /// Start time, seconds since the Unix epoch.
    pub started_unix_s: u64,
}

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .current_dir(dir)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

/// The git revision of the repository containing `dir` and whether the tree is dirty.
pub fn git_state(dir: &Path) -> (Option<String>, Option<bool>) {
    let rev = git(dir, &["rev-parse", "HEAD"]).filter(|s| !s.is_empty());
    let dirty = rev
        .as_ref()
        .and_then(|_| git(dir, &["status", "--porcelain", "--untracked-files=no"]))
        .map(|s| !s.is_empty());
    (rev, dirty)
}

/// Versions of the kinedec crates linked into the harness (all share the workspace version).
pub fn crate_versions() -> BTreeMap<String, String> {
    let v = env!("CARGO_PKG_VERSION").to_owned();
    [
        "kinedec-lie",
        "kinedec-robot",
        "kinedec-chain",
        "kinedec-dh",
        "kinedec-psom",
        "kinedec-gmm",
        "kinedec-core",
        "kinedec-learners",
        "kinedec-experiments",
    ]
    .iter()
    .map(|c| ((*c).to_owned(), v.clone()))
    .collect()
}

/// `rustc --version`, when a rustc is on the path.
pub fn rustc_version() -> Option<String> {
    let out = Command::new("rustc").arg("--version").output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}
