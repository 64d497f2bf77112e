//! Robots kinedec does not simulate: live drivers, recorded observations and movement plans,
//! each one more implementation of [`kinedec_robot::Robot`].
//!
//! The decomposition core learns from any robot that moves to a joint vector and reports the
//! end-effector pose. This crate connects that seam to the world outside the process:
//!
//! * [`protocol`] pins the driver protocol (newline-delimited JSON, version 1, specified in
//!   `docs/DRIVER.md`) and parses every line strictly: wrong ids, wrong joint counts,
//!   non-finite numbers and poses that are not rigid motions are errors naming the movement.
//! * [`DriverRobot`] talks to a driver process over its stdin/stdout, or to a driver over one
//!   TCP connection, with a per-move timeout, the driver's stderr passed through, and a dying
//!   driver reported with its exit status and last stderr lines.
//! * [`Recorder`], [`read_record`], [`Replay`] and [`resume`] make sure nothing is lost: every
//!   observation is appended to a file as it arrives, and a killed run resumes from the file,
//!   moving the robot only for the movements it lacks.
//! * [`Observations`] and [`ObservationRobot`] learn from recorded files (JSON lines or CSV),
//!   with a whole plan checked up front ([`Observations::check_plan`]).
//! * [`campaign`] reads measurement tables as labs write them (any separator, decimal commas,
//!   mm and degrees, named columns, any rotation convention or positions only) through a
//!   column mapping, and owns the CSV form of observations.
//! * [`PlanRecorder`] lists the movements learning will need, so they can be recorded
//!   elsewhere and learned from later.
//! * [`serve`] is the other side: any `Robot` served over the protocol (the simulated driver
//!   `kinedec-sim-driver` is built on it).
//!
//! The crate knows nothing of learning and nothing of robot models: it depends only on
//! `kinedec-lie` (poses) and `kinedec-robot` (the trait).
//!
//! ```
//! use kinedec_driver::{PlanRecorder, Observations, ObservationRobot};
//! use kinedec_robot::Robot;
//! let csv = "q1,q2,x,y,z,qw,qx,qy,qz\n0.5,0,0.3,0.1,0,1,0,0,0\n";
//! let observations = Observations::parse("arm.csv", csv)?;
//! observations.check_plan(&[vec![0.5, 0.0]])?;
//! let mut robot = ObservationRobot::new(observations, None)?;
//! let pose = robot.move_and_observe(&[0.5, 0.0]).unwrap();
//! assert_eq!(pose.translation().x, 0.3);
//! # Ok::<(), kinedec_driver::DriverError>(())
//! ```
#![deny(missing_docs)]

pub mod campaign;
mod driver;
mod error;
mod lines;
mod observations;
mod plan;
pub mod protocol;
mod record;
mod repeats;
mod serve;

pub use campaign::QUATERNION_TOLERANCE;
pub use driver::{DriverOptions, DriverRobot, Ending, MAX_LINE_BYTES, STDERR_TAIL};
pub use error::DriverError;
pub use observations::{
    LoadOptions, MISSING_SHOWN, Observation, ObservationBudget, ObservationRobot, Observations,
};
pub use plan::{PlanRecorder, parse_plan, plan_lines};
pub use record::{
    CutLine, RecordFile, Recorder, Replay, ResumeReport, SyncPolicy, parse_record_line,
    read_record, read_record_with, record_line, resume, resume_from,
};
pub use repeats::{PoseTolerance, RepeatConflict, find_repeats};
pub use serve::serve;

/// Two joint vectors are the same movement when every joint differs by at most this (radians
/// or metres).
pub const JOINT_MATCH: f64 = 1e-9;
