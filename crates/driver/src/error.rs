//! [`DriverError`], the one error type of the crate: every variant names the movement, the
//! file line or the value that went wrong.

use std::path::PathBuf;

use kinedec_robot::RobotError;

use crate::protocol::ProtocolError;

/// Joints shown in an error message: `[0.1, -0.2, …]`.
pub(crate) fn show_joints(q: &[f64]) -> String {
    let parts: Vec<String> = q.iter().map(|v| v.to_string()).collect();
    format!("[{}]", parts.join(", "))
}

/// The last lines a driver wrote to stderr, for a message (`; its last stderr lines: …`).
fn show_tail(tail: &[String]) -> String {
    if tail.is_empty() {
        "; it wrote nothing to stderr".into()
    } else {
        format!("; its last stderr lines:\n  {}", tail.join("\n  "))
    }
}

/// Everything that can go wrong talking to a driver, recording, resuming or reading
/// observations.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DriverError {
    /// The driver command cannot be split into words (an unbalanced quote) or is empty.
    #[error("driver command {command:?}: {reason}")]
    BadCommand {
        /// The command as given.
        command: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// The driver process could not be started.
    #[error("cannot start driver {program:?}: {source}")]
    Spawn {
        /// The program.
        program: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The TCP address is malformed or the connection failed.
    #[error("cannot connect to driver at tcp://{address}: {reason}")]
    Connect {
        /// `HOST:PORT`.
        address: String,
        /// What went wrong.
        reason: String,
    },
    /// The hello line was wrong.
    #[error("driver {driver}: bad hello line: {error}")]
    Hello {
        /// The command or address.
        driver: String,
        /// What is wrong with it.
        error: ProtocolError,
    },
    /// The hello line did not come in time.
    #[error("driver {driver}: no hello line within {seconds} s")]
    HelloTimeout {
        /// The command or address.
        driver: String,
        /// The timeout.
        seconds: f64,
    },
    /// The answer to a movement was wrong.
    #[error("movement {movement}: {error}")]
    Answer {
        /// The movement id.
        movement: u64,
        /// What is wrong with the answer.
        error: ProtocolError,
    },
    /// The driver answered a movement with an error.
    #[error("movement {movement} {joints}: the driver reports: {reason}")]
    Refused {
        /// The movement id.
        movement: u64,
        /// The requested joints, formatted.
        joints: String,
        /// The driver's reason.
        reason: String,
    },
    /// A requested joint vector was not sent: wrong length, non-finite or outside the
    /// driver's limits.
    #[error("movement {joints} not sent: {error}")]
    NotSent {
        /// The requested joints, formatted.
        joints: String,
        /// What is wrong with them.
        error: RobotError,
    },
    /// No answer within the per-move timeout.
    #[error(
        "movement {movement}: no answer within {seconds} s (the per-move timeout; raise it with --move-timeout)"
    )]
    Timeout {
        /// The movement id.
        movement: u64,
        /// The timeout.
        seconds: f64,
    },
    /// The driver process ended (or closed its stdout) before answering.
    #[error("{}driver {driver} {status}{}", at_movement(*.movement), show_tail(.stderr_tail))]
    Died {
        /// The movement being waited for (`None`: none, e.g. before the hello line).
        movement: Option<u64>,
        /// The command.
        driver: String,
        /// How it ended, e.g. `exited with exit status: 3`.
        status: String,
        /// The last lines it wrote to stderr.
        stderr_tail: Vec<String>,
    },
    /// The TCP peer closed the connection before answering.
    #[error("{}driver at tcp://{address} closed the connection", at_movement(*.movement))]
    Closed {
        /// The movement being waited for (`None`: none, e.g. before the hello line).
        movement: Option<u64>,
        /// `HOST:PORT`.
        address: String,
    },
    /// Reading from or writing to the driver failed.
    #[error("{}driver {driver}: {what}: {reason}", at_movement(*.movement))]
    Io {
        /// The movement (`None`: none, e.g. before the hello line).
        movement: Option<u64>,
        /// The command or address.
        driver: String,
        /// What was being done.
        what: &'static str,
        /// The reason.
        reason: String,
    },
    /// An earlier fatal error (timeout, death, protocol violation) ended the session; no more
    /// movements are possible.
    #[error("driver {driver}: no more movements after the earlier failure: {first}")]
    Broken {
        /// The command or address.
        driver: String,
        /// The first failure.
        first: String,
    },
    /// A file could not be read, written or synced.
    #[error("{}: {what}: {source}", .path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A line of a recorded-run, observation or plan file is wrong.
    #[error("{}:{line}: {reason}", .path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// The line number, from 1.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A file given as a record (`--resume`) does not start with a record line: it is some
    /// other file (a model, a binary, a table) and was left unchanged.
    #[error(
        "{}:{line}: not a record file ({reason}); the file was left unchanged (a record's lines \
         are {{\"move\":[…],\"pose\":[…]}}; a run killed during its very first movement leaves \
         only a cut first line: delete the file to start afresh)",
        .path.display()
    )]
    NotARecord {
        /// The file.
        path: PathBuf,
        /// The first line that is not a record line, from 1.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// Two lines of a record or observation file hold the same movement (every joint within
    /// [`crate::JOINT_MATCH`]) with measurements farther apart than the tolerance.
    #[error(
        "{}: lines {first} and {second} record the same movement (every joint within 1e-9) but \
         disagree: {reason}",
        .path.display()
    )]
    Disagree {
        /// The file.
        path: PathBuf,
        /// The line of the movement's first row, from 1.
        first: usize,
        /// The line of the row disagreeing with it.
        second: usize,
        /// The distance and the tolerance.
        reason: String,
    },
    /// An observation file holds more rows than the memory budget allows.
    #[error(
        "{}: {rows} {} of observations of {dof} joints need about {needed} bytes ({per_row} per \
         row), more than the memory limit of {limit} bytes (--max-memory); split the file or \
         raise the limit",
        .path.display(),
        if *.up_front { "lines" } else { "rows or more" }
    )]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its line count (`up_front`) or the rows read when the budget ran out.
        rows: u64,
        /// Whether `rows` is the file's line count, counted before reading.
        up_front: bool,
        /// Joints per row.
        dof: usize,
        /// Bytes per row.
        per_row: u64,
        /// Bytes needed.
        needed: u128,
        /// The budget.
        limit: u64,
    },
    /// Movements of a plan have no observation in an observation file.
    #[error("{}", missing_message(.path, *.missing, *.planned, .first))]
    Missing {
        /// The observation file.
        path: PathBuf,
        /// How many planned movements have no observation.
        missing: usize,
        /// How many movements the plan has.
        planned: usize,
        /// The first few missing: `(plan id, joints)`.
        first: Vec<(usize, Vec<f64>)>,
    },
    /// Parameters given to a constructor are inconsistent (e.g. limits of the wrong length).
    #[error("{0}")]
    Invalid(String),
    /// Rows of a measurement table cannot be read (missing, empty or unparseable fields …).
    #[error("{}", rows_message(.path, *.count, .rows))]
    Rows {
        /// The table.
        path: PathBuf,
        /// How many rows are bad.
        count: usize,
        /// The first [`crate::campaign::ROWS_SHOWN`] of them, in file order.
        rows: Vec<crate::campaign::BadRow>,
    },
}

fn rows_message(path: &std::path::Path, count: usize, rows: &[crate::campaign::BadRow]) -> String {
    let shown: Vec<String> = rows
        .iter()
        .map(|r| format!("{}:{}: {}", path.display(), r.line, r.reason))
        .collect();
    let more = if count > rows.len() { "; …" } else { "" };
    match (count, shown.as_slice()) {
        (1, [one]) => one.clone(),
        _ => format!(
            "{count} rows of {} cannot be read (skip them explicitly to go on without them): {}{more}",
            path.display(),
            shown.join("; ")
        ),
    }
}

fn at_movement(m: Option<u64>) -> String {
    match m {
        Some(m) => format!("movement {m}: "),
        None => String::new(),
    }
}

fn missing_message(
    path: &std::path::Path,
    missing: usize,
    planned: usize,
    first: &[(usize, Vec<f64>)],
) -> String {
    let shown: Vec<String> = first
        .iter()
        .map(|(id, q)| format!("id {id} {}", show_joints(q)))
        .collect();
    let more = if missing > first.len() { ", …" } else { "" };
    format!(
        "{missing} of {planned} planned movements have no observation in {} (a row matches when every joint is within 1e-9): {}{more}",
        path.display(),
        shown.join(", ")
    )
}

impl DriverError {
    /// This error as a [`RobotError`] for the [`kinedec_robot::Robot`] trait: a driver's own
    /// refusal becomes [`RobotError::Refused`], everything else [`RobotError::Link`].
    pub fn into_robot_error(self) -> RobotError {
        match self {
            DriverError::Refused { .. } => RobotError::Refused {
                reason: self.to_string(),
            },
            DriverError::NotSent { error, .. } => error,
            other => RobotError::Link {
                message: other.to_string(),
            },
        }
    }
}
