//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong reading a bag; each variant names the file, topic or joint at
/// fault and carries the offending values.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BagError {
    /// A file or directory could not be read.
    #[error("{}: {what}: {error}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The path is not a bag: neither an `.mcap` file nor a rosbag2 directory.
    #[error("{}: {reason}", path.display())]
    NotABag {
        /// The path given.
        path: PathBuf,
        /// Why not.
        reason: String,
    },
    /// The MCAP container is broken (truncated, a corrupted chunk, a bad record).
    #[error("{}: not a readable MCAP file: {error}", path.display())]
    Mcap {
        /// The file.
        path: PathBuf,
        /// The container error.
        error: mcap::McapError,
    },
    /// A message could not be decoded.
    #[error("{}: message {index} on {topic} (log time {log_time_ns} ns): {reason}", path.display())]
    Message {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The message's index on its topic, from 0.
        index: u64,
        /// Its log time, nanoseconds.
        log_time_ns: u64,
        /// What was wrong.
        reason: String,
    },
    /// A topic or frame the options ask for is not in the bag, or is of a type kinedec does not
    /// read; `topics` lists what the bag has.
    #[error("{}: {reason}; the bag has {topics}", path.display())]
    Topic {
        /// The bag.
        path: PathBuf,
        /// What is missing or wrong.
        reason: String,
        /// The bag's topics and their types, `topic (type), …`.
        topics: String,
    },
    /// The robot's joints are not all in the joint states.
    #[error("{}: the joint states on {topic} lack the robot's joint(s) {missing:?} (they name {present:?})", path.display())]
    MissingJoints {
        /// The bag.
        path: PathBuf,
        /// The joint-state topic.
        topic: String,
        /// The robot's joints not found.
        missing: Vec<String>,
        /// The names the messages carry.
        present: Vec<String>,
    },
    /// The tracker's and the joints' stamps do not overlap in time.
    #[error(
        "{}: the tracker's stamps ({tracker_start:.3} s to {tracker_end:.3} s, after --clock-offset {offset} s) and the joints' ({joints_start:.3} s to {joints_end:.3} s) do not overlap: a gap of {gap:.3} s; give the clock offset that aligns them", path.display()
    )]
    NoOverlap {
        /// The bag.
        path: PathBuf,
        /// First tracker stamp, seconds, offset applied.
        tracker_start: f64,
        /// Last tracker stamp.
        tracker_end: f64,
        /// First joint stamp.
        joints_start: f64,
        /// Last joint stamp.
        joints_end: f64,
        /// The clock offset applied.
        offset: f64,
        /// The time between the end of one and the start of the other, seconds.
        gap: f64,
    },
    /// No settled interval gave a sample; the report says what was rejected and why.
    #[error("{}: no settled sample: {report}", path.display())]
    NoSamples {
        /// The bag.
        path: PathBuf,
        /// The rejections, as one line.
        report: String,
    },
    /// An option is out of range.
    #[error("{0}")]
    Invalid(String),
    /// The MCAP writer failed.
    #[error("{}: cannot write the MCAP file: {error}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The container error.
        error: mcap::McapError,
    },
}
