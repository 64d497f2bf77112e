//! Helpers shared by the integration tests: robots that log or fail, temporary paths.

// Each test binary uses a different part of this module.
#![allow(dead_code)]

use std::path::PathBuf;

use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError};

/// A fresh path in the test's temporary directory (any old file removed).
pub fn temp_path(name: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("kinedec-driver-{name}"));
    let _ = std::fs::remove_file(&path);
    path
}

/// Logs every movement requested of the wrapped robot.
pub struct Log<R> {
    pub inner: R,
    pub moves: Vec<Vec<f64>>,
}

impl<R: Robot> Robot for Log<R> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn limits(&self) -> Vec<(f64, f64)> {
        self.inner.limits()
    }
    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        self.moves.push(q.to_vec());
        self.inner.move_and_observe(q)
    }
    fn movements(&self) -> usize {
        self.inner.movements()
    }
}

/// Fails every movement after the first `budget`: a run killed there.
pub struct KillAfter<R> {
    pub inner: R,
    pub budget: usize,
}

impl<R: Robot> Robot for KillAfter<R> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn limits(&self) -> Vec<(f64, f64)> {
        self.inner.limits()
    }
    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        if self.inner.movements() >= self.budget {
            return Err(RobotError::Refused {
                reason: "killed".into(),
            });
        }
        self.inner.move_and_observe(q)
    }
    fn movements(&self) -> usize {
        self.inner.movements()
    }
}
