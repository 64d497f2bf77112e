//! Replays the inputs the `robot_json` fuzz target once failed on (`fuzz/regressions/`), so
//! `cargo test` keeps them fixed without cargo-fuzz: each gives a robot or an error, never a
//! panic or an allocation beyond memory.

use std::path::PathBuf;

use kinedec_chain::SerialChain;
use kinedec_dh::{DhError, DhRobot, presets};

/// The files of `fuzz/regressions/<target>/`, sorted.
fn regressions(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect()
}

/// What the fuzz target does with one input, minus its assertions on loaded robots.
fn replay(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(robot) = DhRobot::from_json_str(text) {
        let _ = robot.fk(&vec![0.0; robot.dof()]);
        DhRobot::from_json_str(&robot.to_json_string()).unwrap();
    }
    if let Ok(chain) = SerialChain::from_json_str(text) {
        SerialChain::from_json_str(&chain.to_json_string()).unwrap();
    }
    if text.len() <= 64 {
        let _ = presets::by_name(text);
    }
}

#[test]
fn every_kept_robot_json_input_loads_or_fails_cleanly() {
    let files = regressions("robot_json");
    assert!(!files.is_empty(), "fuzz/regressions/robot_json/ is empty");
    for (path, data) in &files {
        eprintln!("{}", path.display());
        replay(data);
    }
}

#[test]
fn an_absurd_paper_arm_joint_count_is_refused_before_allocating() {
    for name in [
        "paper-arm-44444488",
        "paper-gmm-arm-18446744073709551615",
        "paper-arm-1001",
    ] {
        match presets::by_name(name) {
            Err(DhError::InvalidParameter {
                name: "joints",
                value,
                ..
            }) => {
                assert!(
                    value > presets::MAX_UNIFORM_JOINTS as f64,
                    "{name}: {value}"
                );
            }
            other => panic!("{name}: expected a joint-count error, got {other:?}"),
        }
    }
    assert_eq!(
        presets::by_name("paper-arm-1000").unwrap().dof(),
        presets::MAX_UNIFORM_JOINTS
    );
}
