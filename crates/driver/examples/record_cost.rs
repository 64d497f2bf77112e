//! Measures what recording costs per movement under each [`SyncPolicy`]:
//! `cargo run --release -p kinedec-driver --example record_cost [DIR]` (default: the system
//! temporary directory; give a directory on the disk the records will live on).

use std::time::Instant;

use kinedec_driver::{Recorder, SyncPolicy};
use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError};

/// A robot that answers instantly, so only the recording is timed.
struct Instant6 {
    movements: usize,
}

impl Robot for Instant6 {
    fn dof(&self) -> usize {
        6
    }
    fn limits(&self) -> Vec<(f64, f64)> {
        vec![(-4.0, 4.0); 6]
    }
    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        self.movements += 1;
        Ok(Se3::from_rotation_z(q[0]) * Se3::from_rotation_x(q[1]))
    }
    fn movements(&self) -> usize {
        self.movements
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    let n = 2000;
    for (label, policy) in [
        ("flush only", SyncPolicy::Never),
        ("fsync every 100 lines", SyncPolicy::Every(100)),
        ("fsync every line", SyncPolicy::EveryLine),
    ] {
        let path = dir.join("kinedec-record-cost.jsonl");
        let _ = std::fs::remove_file(&path);
        let mut recorder = Recorder::append(&path, Instant6 { movements: 0 }, policy)?;
        let start = Instant::now();
        for i in 0..n {
            let x = i as f64 * 1e-3;
            recorder.move_and_observe(&[x, -x, 0.5 * x, 0.1, 0.2, 0.3])?;
        }
        recorder.sync()?;
        let per_line = start.elapsed().as_secs_f64() / n as f64;
        println!("{label:>22}: {:8.1} µs per movement", per_line * 1e6);
        std::fs::remove_file(&path)?;
    }
    Ok(())
}
