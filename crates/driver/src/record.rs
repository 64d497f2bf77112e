//! Nothing is lost: [`Recorder`] appends every movement and its observation to a file as it
//! arrives; [`read_record`] reads such a file back (tolerating the cut last line a kill
//! leaves); [`Replay`] answers movements from it and moves the real robot only for the rest;
//! [`resume`] puts the three together.
//!
//! A record line is `{"move":[q1,…,qn],"pose":[[…],[…],[…],[0,0,0,1]]}` followed by `\n`,
//! written with one `write` call and flushed. With [`SyncPolicy::EveryLine`] (the default)
//! each line is also `fsync`ed, so it survives a power cut, not just a crash or kill. On the
//! project machine that costs 2.6 ms per movement against 3.4 µs for a flush only and 58 µs
//! for an `fsync` every 100 lines (`cargo run --release -p kinedec-driver --example
//! record_cost`) — nothing beside the seconds a real robot takes to move.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError};
use serde::Deserialize;
use serde_json::Value;

use crate::DriverError;
use crate::observations::{JointIndex, Observation};
use crate::repeats::PoseTolerance;

mod read;

use crate::protocol::{ProtocolError, excerpt, pose_from_value};
pub use read::{CutLine, RecordFile, read_record, read_record_with};

/// When a [`Recorder`] forces its lines to disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum SyncPolicy {
    /// `fsync` after every line (survives a power cut; the default).
    #[default]
    EveryLine,
    /// `fsync` after every `n`-th line (and when the recorder is dropped).
    Every(usize),
    /// Only flush to the operating system (survives a crash or kill of kinedec, not a power
    /// cut).
    Never,
}

/// One record line for movement `q` observed at `pose`, without the newline.
pub fn record_line(q: &[f64], pose: &Se3) -> String {
    serde_json::json!({"move": q, "pose": pose.to_rows()}).to_string()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRecord {
    #[serde(rename = "move")]
    joints: Value,
    pose: Value,
}

/// Parses one record line (also accepted: the same object with an `id` field is not; the
/// format is exactly `{"move":[…],"pose":[…]}`).
pub fn parse_record_line(line: &str) -> Result<Observation, ProtocolError> {
    let value: Value = serde_json::from_str(line).map_err(|e| {
        if e.to_string().contains("number out of range")
            || crate::protocol::has_non_finite_literal(line)
        {
            ProtocolError::NonFiniteNumber {
                line: excerpt(line),
            }
        } else {
            ProtocolError::NotJson {
                line: excerpt(line),
                reason: e.to_string(),
            }
        }
    })?;
    if !value.is_object() {
        return Err(ProtocolError::NotAnObject {
            line: excerpt(line),
        });
    }
    let raw: RawRecord = serde_json::from_str(line).map_err(|e| ProtocolError::Malformed {
        reason: e.to_string(),
        line: excerpt(line),
    })?;
    let joints = raw
        .joints
        .as_array()
        .and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
        .filter(|q| !q.is_empty())
        .ok_or_else(|| ProtocolError::BadField {
            field: "move",
            value: excerpt(&raw.joints.to_string()),
            reason: "must be a non-empty array of numbers",
        })?;
    let pose = pose_from_value(&raw.pose)?;
    Ok(Observation { joints, pose })
}

/// A robot wrapper that appends every movement and its observation to a file as it arrives.
///
/// Only successful observations are written. A write or sync failure fails the movement
/// (an observation that cannot be kept must not be used either).
#[derive(Debug)]
pub struct Recorder<R> {
    inner: R,
    file: File,
    path: PathBuf,
    sync: SyncPolicy,
    unsynced: usize,
    recorded: usize,
}

impl<R: Robot> Recorder<R> {
    /// Records the movements of `inner` to `path`, appending when it exists (creating it
    /// otherwise).
    pub fn append(path: impl AsRef<Path>, inner: R, sync: SyncPolicy) -> Result<Self, DriverError> {
        let path = path.as_ref().to_path_buf();
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|source| DriverError::File {
                path: path.clone(),
                what: "cannot open the record file for appending",
                source,
            })?;
        Ok(Recorder {
            inner,
            file,
            path,
            sync,
            unsynced: 0,
            recorded: 0,
        })
    }

    /// The wrapped robot.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The wrapped robot, mutably.
    pub fn inner_mut(&mut self) -> &mut R {
        &mut self.inner
    }

    /// Lines written by this recorder.
    pub fn recorded(&self) -> usize {
        self.recorded
    }

    /// The record file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Syncs what was written and returns the wrapped robot.
    pub fn into_inner(mut self) -> Result<R, DriverError> {
        self.sync_now()?;
        Ok(self.inner)
    }

    /// Forces the lines written so far to disk (`fsync`); with [`SyncPolicy::Every`] call it
    /// at the end of a run.
    pub fn sync(&mut self) -> Result<(), DriverError> {
        self.sync_now()
    }

    fn sync_now(&mut self) -> Result<(), DriverError> {
        if self.unsynced > 0 {
            self.file.sync_data().map_err(|source| DriverError::File {
                path: self.path.clone(),
                what: "cannot sync the record file",
                source,
            })?;
            self.unsynced = 0;
        }
        Ok(())
    }

    fn write(&mut self, q: &[f64], pose: &Se3) -> Result<(), DriverError> {
        let mut line = record_line(q, pose);
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(|source| DriverError::File {
                path: self.path.clone(),
                what: "cannot append to the record file",
                source,
            })?;
        self.recorded += 1;
        self.unsynced += 1;
        match self.sync {
            SyncPolicy::EveryLine => self.sync_now(),
            SyncPolicy::Every(n) if self.unsynced >= n.max(1) => self.sync_now(),
            _ => Ok(()),
        }
    }
}

impl<R: Robot> Robot for Recorder<R> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        self.inner.limits()
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        let pose = self.inner.move_and_observe(q)?;
        self.write(q, &pose).map_err(|e| RobotError::Link {
            message: e.to_string(),
        })?;
        Ok(pose)
    }

    fn movements(&self) -> usize {
        self.inner.movements()
    }
}

/// A robot wrapper that answers movements from recorded observations and moves `inner` only
/// for the others.
///
/// A request is answered by the first recorded observation, in file order, that has not
/// answered an earlier request and whose joints are all within [`crate::JOINT_MATCH`] of the
/// request's; each recorded observation answers at most once, so a run that repeats a
/// movement (and moved the robot each time) is replayed the same way. [`Robot::movements`]
/// counts replayed and real movements alike, so a resumed run reports the sample count of an
/// uninterrupted one; [`Replay::replayed`] and [`Replay::inner`] tell them apart.
#[derive(Debug)]
pub struct Replay<R> {
    recorded: Vec<Observation>,
    index: JointIndex,
    used: Vec<bool>,
    replayed: usize,
    inner: R,
}

impl<R: Robot> Replay<R> {
    /// Replays `recorded` in front of `inner`. Observations whose joint count differs from the
    /// robot's are an error.
    pub fn new(recorded: Vec<Observation>, inner: R) -> Result<Self, DriverError> {
        if let Some((i, o)) = recorded
            .iter()
            .enumerate()
            .find(|(_, o)| o.joints.len() != inner.dof())
        {
            return Err(DriverError::Invalid(format!(
                "recorded observation {} has {} joints, the robot has {}",
                i + 1,
                o.joints.len(),
                inner.dof()
            )));
        }
        let index = JointIndex::new(&recorded);
        Ok(Replay {
            used: vec![false; recorded.len()],
            recorded,
            index,
            replayed: 0,
            inner,
        })
    }

    /// Movements answered from the record so far.
    pub fn replayed(&self) -> usize {
        self.replayed
    }

    /// Recorded observations not used (yet).
    pub fn unused(&self) -> usize {
        self.used.iter().filter(|u| !**u).count()
    }

    /// The wrapped robot.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The wrapped robot, mutably.
    pub fn inner_mut(&mut self) -> &mut R {
        &mut self.inner
    }

    /// Returns the wrapped robot.
    pub fn into_inner(self) -> R {
        self.inner
    }
}

impl<R: Robot> Robot for Replay<R> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        self.inner.limits()
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        let hit = self
            .index
            .matches(&self.recorded, q)
            .into_iter()
            .find(|&i| !self.used[i]);
        if let Some(i) = hit {
            kinedec_robot::check_joints(q, &self.inner.limits())?;
            self.used[i] = true;
            self.replayed += 1;
            return Ok(self.recorded[i].pose);
        }
        self.inner.move_and_observe(q)
    }

    fn movements(&self) -> usize {
        self.replayed + self.inner.movements()
    }
}

/// What [`resume`] found in the record file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResumeReport {
    /// Observations read from the file.
    pub recorded: usize,
    /// The cut last line that was dropped from the file, if any.
    pub cut: Option<CutLine>,
    /// Movements recorded more than once (their repeats agreeing), as groups of observation
    /// indices.
    pub repeats: Vec<Vec<usize>>,
}

/// Resumes a recorded run: reads `path` (see [`read_record`]; a file that is not a record is
/// refused unchanged), drops a cut last line from the file, and returns `robot` wrapped so that
/// recorded movements are replayed and new ones are made by `robot` and appended to `path`.
pub fn resume<R: Robot>(
    path: impl AsRef<Path>,
    robot: R,
    sync: SyncPolicy,
) -> Result<(Replay<Recorder<R>>, ResumeReport), DriverError> {
    let path = path.as_ref();
    let record = read_record_with(path, &PoseTolerance::DEFAULT)?;
    resume_from(path, record, robot, sync)
}

/// [`resume`] from a record already read with [`read_record`] (so that a caller can tell the
/// user about a cut last line before it is dropped from the file).
pub fn resume_from<R: Robot>(
    path: impl AsRef<Path>,
    record: RecordFile,
    robot: R,
    sync: SyncPolicy,
) -> Result<(Replay<Recorder<R>>, ResumeReport), DriverError> {
    let path = path.as_ref();
    if record.cut.is_some() || needs_newline(path, record.good_bytes)? {
        repair(path, record.good_bytes, record.cut.is_some())?;
    }
    let report = ResumeReport {
        recorded: record.observations.len(),
        cut: record.cut,
        repeats: record.repeats,
    };
    let recorder = Recorder::append(path, robot, sync)?;
    Ok((Replay::new(record.observations, recorder)?, report))
}

/// Whether the last good line lacks its newline (a run stopped between the line and `\n` is
/// impossible with one write, but a file edited by hand may end so).
fn needs_newline(path: &Path, good_bytes: u64) -> Result<bool, DriverError> {
    if good_bytes == 0 {
        return Ok(false);
    }
    let mut f = match File::open(path) {
        Ok(f) => f,
        Err(_) => return Ok(false),
    };
    let mut last = [0u8; 1];
    f.seek(SeekFrom::Start(good_bytes - 1))
        .and_then(|_| f.read_exact(&mut last))
        .map_err(|source| DriverError::File {
            path: path.to_path_buf(),
            what: "cannot read the record file",
            source,
        })?;
    Ok(last[0] != b'\n')
}

/// Truncates the file to `good_bytes` (dropping a cut line) and ends it with a newline.
fn repair(path: &Path, good_bytes: u64, cut: bool) -> Result<(), DriverError> {
    let err = |source| DriverError::File {
        path: path.to_path_buf(),
        what: "cannot repair the end of the record file",
        source,
    };
    let mut f = OpenOptions::new().write(true).open(path).map_err(err)?;
    if cut {
        f.set_len(good_bytes).map_err(err)?;
    }
    if needs_newline(path, good_bytes)? {
        f.seek(SeekFrom::End(0)).map_err(err)?;
        f.write_all(b"\n").map_err(err)?;
    }
    f.sync_all().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64) -> Se3 {
        Se3::from_translation(kinedec_lie::Vector3::new(x, 0.1, -0.2))
    }

    #[test]
    fn record_lines_read_back_bit_for_bit() {
        let q = vec![0.1, -1.0 / 3.0];
        let p = Se3::from_rotation_z(0.7) * pose(1.0 / 7.0);
        let back = parse_record_line(&record_line(&q, &p)).unwrap();
        assert_eq!(back.joints, q);
        assert_eq!(back.pose, p);
    }
}
