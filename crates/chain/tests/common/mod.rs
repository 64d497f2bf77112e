//! Helpers shared by the chain integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use kinedec_lie::Se3;

/// The repository root (robots/ lives there).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Largest absolute difference between the translations of two poses (metres).
pub fn position_error(a: &Se3, b: &Se3) -> f64 {
    (a.translation() - b.translation()).amax()
}

/// Largest absolute difference between the rotation matrices of two poses.
pub fn rotation_error(a: &Se3, b: &Se3) -> f64 {
    (a.rotation() - b.rotation()).amax()
}
