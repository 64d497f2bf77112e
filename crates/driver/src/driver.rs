//! [`DriverRobot`]: a robot behind a driver process (stdin/stdout) or one TCP connection,
//! speaking the protocol of [`crate::protocol`].
//!
//! A reader thread turns the driver's output into lines sent over a channel, so every wait
//! for an answer has a deadline ([`DriverOptions::move_timeout`]) whatever the transport. For
//! a child process a second thread copies its stderr line by line to our stderr and keeps the
//! last [`STDERR_TAIL`] lines, which are quoted when the driver dies. The first fatal error
//! (timeout, protocol violation, death) ends the session: a late answer could otherwise be
//! taken for the next movement's.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError, check_joints};

use crate::DriverError;
use crate::error::show_joints;
use crate::lines::{CappedLines, LineError};
use crate::protocol::{Answer, Hello, Request, parse_answer, parse_hello};

/// How many of a driver's last stderr lines are kept for the message when it dies.
pub const STDERR_TAIL: usize = 10;

/// Longest line accepted from a driver, bytes (a pose line is about 300).
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Settings of a [`DriverRobot`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DriverOptions {
    /// How long to wait for each answer, and for the hello line (default 60 s).
    pub move_timeout: Duration,
    /// How long a driver may take to exit after its stdin is closed before it is killed
    /// (default 5 s).
    pub exit_grace: Duration,
    /// Copy the driver's stderr to our stderr (default `true`; the last lines are kept either
    /// way).
    pub pass_stderr: bool,
}

impl Default for DriverOptions {
    fn default() -> Self {
        DriverOptions {
            move_timeout: Duration::from_secs(60),
            exit_grace: Duration::from_secs(5),
            pass_stderr: true,
        }
    }
}

impl DriverOptions {
    /// Sets the per-move timeout (`--move-timeout SECONDS`).
    pub fn move_timeout(mut self, timeout: Duration) -> Self {
        self.move_timeout = timeout;
        self
    }
    /// Sets whether the driver's stderr is copied to ours.
    pub fn pass_stderr(mut self, pass: bool) -> Self {
        self.pass_stderr = pass;
        self
    }
    /// Sets the exit grace period.
    pub fn exit_grace(mut self, grace: Duration) -> Self {
        self.exit_grace = grace;
        self
    }
}

/// How a driver session ended ([`DriverRobot::finish`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Ending {
    /// The driver process exited with status 0 after its stdin was closed (or the TCP
    /// connection was shut down).
    Exited,
    /// The driver process did not exit within the grace period after its stdin was closed and
    /// was killed. Every answer had arrived by then, so the session's results stand: this is
    /// for a warning, not an error.
    Killed {
        /// The grace period it was given, seconds.
        grace_seconds: f64,
    },
}

/// How often a wait for a driver's line also checks whether the driver process has exited
/// (a grandchild may keep its stdout open after it died).
const EXIT_POLL: Duration = Duration::from_millis(50);

/// What the reader thread delivers.
enum Event {
    Line(String),
    Eof,
    Failed(String),
}

/// Reads lines (at most [`MAX_LINE_BYTES`] each, [`CappedLines`]) from `source` into the
/// channel until EOF.
fn spawn_reader(source: impl Read + Send + 'static) -> Receiver<Event> {
    let (tx, rx) = channel();
    thread::spawn(move || {
        let mut lines = CappedLines::new(BufReader::new(source));
        loop {
            let event = match lines.next() {
                None => Event::Eof,
                Some(Err(LineError::TooLong { .. })) => {
                    Event::Failed(format!("a line longer than {MAX_LINE_BYTES} bytes"))
                }
                Some(Err(LineError::Io(e))) => Event::Failed(e.to_string()),
                Some(Ok(raw)) => match String::from_utf8(raw.bytes) {
                    Ok(s) => Event::Line(s),
                    Err(e) => Event::Failed(format!(
                        "a line that is not UTF-8: {:?}",
                        crate::protocol::excerpt(&String::from_utf8_lossy(e.as_bytes()))
                    )),
                },
            };
            let stop = !matches!(event, Event::Line(_));
            if tx.send(event).is_err() || stop {
                return;
            }
        }
    });
    rx
}

/// The driver's stderr: forwarded line by line, the last lines kept.
struct StderrTail {
    lines: Arc<Mutex<VecDeque<String>>>,
    done: Arc<Mutex<bool>>,
}

impl StderrTail {
    fn spawn(source: impl Read + Send + 'static, pass: bool) -> Self {
        let lines = Arc::new(Mutex::new(VecDeque::new()));
        let done = Arc::new(Mutex::new(false));
        let (l, d) = (lines.clone(), done.clone());
        thread::spawn(move || {
            let reader = BufReader::new(source);
            for line in reader.split(b'\n') {
                let Ok(bytes) = line else { break };
                let text = String::from_utf8_lossy(&bytes)
                    .trim_end_matches('\r')
                    .to_owned();
                if pass {
                    let mut err = std::io::stderr().lock();
                    // A closed stderr must not stop the draining (the driver would block).
                    let _ = writeln!(err, "{text}");
                }
                if let Ok(mut tail) = l.lock() {
                    if tail.len() == STDERR_TAIL {
                        tail.pop_front();
                    }
                    tail.push_back(text);
                }
            }
            if let Ok(mut done) = d.lock() {
                *done = true;
            }
        });
        StderrTail { lines, done }
    }

    /// The kept lines, after waiting up to `wait` for the stream to end (so the last words of
    /// a dying driver are in).
    fn tail(&self, wait: Duration) -> Vec<String> {
        let start = Instant::now();
        while start.elapsed() < wait && !self.done.lock().map(|d| *d).unwrap_or(true) {
            thread::sleep(Duration::from_millis(10));
        }
        self.lines
            .lock()
            .map(|t| t.iter().cloned().collect())
            .unwrap_or_default()
    }
}

enum Link {
    Process {
        child: Child,
        stdin: Option<ChildStdin>,
        stderr: StderrTail,
    },
    Tcp {
        stream: TcpStream,
        address: String,
    },
}

/// A robot moved and observed by a driver: a child process or a TCP peer that speaks the
/// kinedec driver protocol (`docs/DRIVER.md`).
///
/// Movements are numbered 0, 1, 2, … in the order requested; [`Robot::movements`] counts the
/// answered ones. Requests are checked against the limits of the hello line (if it had any)
/// before they are sent. Dropping the robot closes the connection (EOF on the driver's
/// stdin) and, for a process, waits up to [`DriverOptions::exit_grace`] for it to exit
/// before killing it; [`DriverRobot::finish`] does the same and reports how it ended.
pub struct DriverRobot {
    link: Link,
    lines: Receiver<Event>,
    driver: String,
    hello: Hello,
    limits: Vec<(f64, f64)>,
    options: DriverOptions,
    next_id: u64,
    movements: usize,
    broken: Option<String>,
}

impl std::fmt::Debug for DriverRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DriverRobot")
            .field("driver", &self.driver)
            .field("hello", &self.hello)
            .field("next_id", &self.next_id)
            .finish_non_exhaustive()
    }
}

impl DriverRobot {
    /// Connects to the driver named by `spec`: `tcp://HOST:PORT` for a TCP peer, anything
    /// else a command line split like a POSIX shell would (quotes, backslashes; no
    /// variables, globs or pipes) and run without a shell.
    pub fn connect(spec: &str, options: &DriverOptions) -> Result<Self, DriverError> {
        match spec.strip_prefix("tcp://") {
            Some(address) => Self::tcp(address, options),
            None => Self::spawn(spec, options),
        }
    }

    /// Starts the driver process `command` (split like a shell would) and reads its hello.
    pub fn spawn(command: &str, options: &DriverOptions) -> Result<Self, DriverError> {
        let words = shlex::split(command).ok_or_else(|| DriverError::BadCommand {
            command: command.to_owned(),
            reason: "unbalanced quote or trailing backslash",
        })?;
        let Some((program, args)) = words.split_first() else {
            return Err(DriverError::BadCommand {
                command: command.to_owned(),
                reason: "empty command",
            });
        };
        let mut child = Command::new(program)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| DriverError::Spawn {
                program: program.clone(),
                source,
            })?;
        let (Some(stdin), Some(stdout), Some(stderr)) =
            (child.stdin.take(), child.stdout.take(), child.stderr.take())
        else {
            let _ = child.kill();
            return Err(DriverError::Invalid("driver pipes were not created".into()));
        };
        let lines = spawn_reader(stdout);
        let stderr = StderrTail::spawn(stderr, options.pass_stderr);
        let link = Link::Process {
            child,
            stdin: Some(stdin),
            stderr,
        };
        Self::start(link, lines, command.to_owned(), options)
    }

    /// Connects to a driver listening at `address` (`HOST:PORT`) and reads its hello.
    pub fn tcp(address: &str, options: &DriverOptions) -> Result<Self, DriverError> {
        let fail = |reason: String| DriverError::Connect {
            address: address.to_owned(),
            reason,
        };
        let addrs: Vec<_> = address
            .to_socket_addrs()
            .map_err(|e| fail(format!("{e} (expected tcp://HOST:PORT)")))?
            .collect();
        let mut last = String::from("the name resolves to no address");
        let mut stream = None;
        for a in addrs {
            match TcpStream::connect_timeout(&a, options.move_timeout) {
                Ok(s) => {
                    stream = Some(s);
                    break;
                }
                Err(e) => last = e.to_string(),
            }
        }
        let stream = stream.ok_or_else(|| fail(last))?;
        let _ = stream.set_nodelay(true);
        let reader = stream
            .try_clone()
            .map_err(|e| fail(format!("cannot share the socket: {e}")))?;
        let lines = spawn_reader(reader);
        let link = Link::Tcp {
            stream,
            address: address.to_owned(),
        };
        Self::start(link, lines, format!("tcp://{address}"), options)
    }

    fn start(
        link: Link,
        lines: Receiver<Event>,
        driver: String,
        options: &DriverOptions,
    ) -> Result<Self, DriverError> {
        let mut robot = DriverRobot {
            link,
            lines,
            driver,
            hello: Hello {
                name: None,
                dof: 0,
                limits: None,
            },
            limits: Vec::new(),
            options: options.clone(),
            next_id: 0,
            movements: 0,
            broken: None,
        };
        let line = match robot.next_line(options.move_timeout) {
            Ok(Event::Line(line)) => line,
            Ok(Event::Eof) | Err(RecvTimeoutError::Disconnected) => return Err(robot.ended(None)),
            Ok(Event::Failed(reason)) => {
                return Err(DriverError::Io {
                    movement: None,
                    driver: robot.driver.clone(),
                    what: "reading the hello line",
                    reason,
                });
            }
            Err(_) => {
                return Err(DriverError::HelloTimeout {
                    driver: robot.driver.clone(),
                    seconds: options.move_timeout.as_secs_f64(),
                });
            }
        };
        robot.hello = parse_hello(&line).map_err(|error| DriverError::Hello {
            driver: robot.driver.clone(),
            error,
        })?;
        robot.limits = robot
            .hello
            .limits
            .clone()
            .unwrap_or_else(|| vec![(f64::NEG_INFINITY, f64::INFINITY); robot.hello.dof]);
        Ok(robot)
    }

    /// The driver's hello: name, joint count, limits.
    pub fn hello(&self) -> &Hello {
        &self.hello
    }

    /// The command or `tcp://` address, for messages.
    pub fn driver(&self) -> &str {
        &self.driver
    }

    /// The driver's next line within `timeout`. For a process, its exit is watched too: a
    /// driver that died while a process it started keeps its stdout open ends the wait with
    /// [`Event::Eof`] (reported with its exit status by [`Self::ended`]), not a timeout.
    fn next_line(&mut self, timeout: Duration) -> Result<Event, RecvTimeoutError> {
        let Link::Process { child, .. } = &mut self.link else {
            return self.lines.recv_timeout(timeout);
        };
        let start = Instant::now();
        loop {
            let left = timeout.saturating_sub(start.elapsed());
            match self.lines.recv_timeout(left.min(EXIT_POLL)) {
                Err(RecvTimeoutError::Timeout) if !left.is_zero() => {
                    if let Ok(Some(_)) = child.try_wait() {
                        // Whatever it wrote before dying is in the pipe already.
                        return match self.lines.recv_timeout(EXIT_POLL) {
                            Err(RecvTimeoutError::Timeout) => Ok(Event::Eof),
                            other => other,
                        };
                    }
                }
                other => return other,
            }
        }
    }

    /// The error for a driver whose output ended while waiting for `movement`.
    fn ended(&mut self, movement: Option<u64>) -> DriverError {
        let grace = self.options.exit_grace.min(Duration::from_secs(2));
        let stage = if movement.is_none() {
            " before sending its hello line"
        } else {
            ""
        };
        match &mut self.link {
            Link::Process { child, stderr, .. } => {
                let start = Instant::now();
                let status = loop {
                    match child.try_wait() {
                        Ok(Some(status)) => break format!("exited with {status}{stage}"),
                        Ok(None) if start.elapsed() < grace => {
                            thread::sleep(Duration::from_millis(10))
                        }
                        Ok(None) => {
                            break format!("closed its stdout{stage} (it is still running)");
                        }
                        Err(e) => break format!("ended (its status is unknown: {e})"),
                    }
                };
                DriverError::Died {
                    movement,
                    driver: self.driver.clone(),
                    status,
                    stderr_tail: stderr.tail(Duration::from_secs(1)),
                }
            }
            Link::Tcp { address, .. } => DriverError::Closed {
                movement,
                address: address.clone(),
            },
        }
    }

    /// Moves the robot to `q` and returns the observed pose: the typed form of
    /// [`Robot::move_and_observe`]. A `q` of the wrong length, non-finite or outside the
    /// hello's limits is not sent ([`DriverError::NotSent`]).
    pub fn request(&mut self, q: &[f64]) -> Result<Se3, DriverError> {
        check_joints(q, &self.limits).map_err(|error| DriverError::NotSent {
            joints: show_joints(q),
            error,
        })?;
        if let Some(first) = &self.broken {
            return Err(DriverError::Broken {
                driver: self.driver.clone(),
                first: first.clone(),
            });
        }
        let result = self.exchange(q);
        match &result {
            Ok(_) => self.movements += 1,
            // A refusal is the driver's answer to this movement; the session goes on.
            Err(DriverError::Refused { .. }) => {}
            Err(e) => self.broken = Some(e.to_string()),
        }
        result
    }

    fn exchange(&mut self, q: &[f64]) -> Result<Se3, DriverError> {
        let id = self.next_id;
        self.next_id += 1;
        let mut line = Request {
            id,
            joints: q.to_vec(),
        }
        .to_line();
        line.push('\n');
        let written = match &mut self.link {
            Link::Process { stdin, .. } => match stdin {
                Some(s) => s.write_all(line.as_bytes()).and_then(|()| s.flush()),
                None => Err(std::io::ErrorKind::BrokenPipe.into()),
            },
            Link::Tcp { stream, .. } => stream.write_all(line.as_bytes()),
        };
        if let Err(e) = written {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                return Err(self.ended(Some(id)));
            }
            return Err(DriverError::Io {
                movement: Some(id),
                driver: self.driver.clone(),
                what: "sending the request",
                reason: e.to_string(),
            });
        }
        let answer = match self.next_line(self.options.move_timeout) {
            Ok(Event::Line(line)) => line,
            Ok(Event::Eof) | Err(RecvTimeoutError::Disconnected) => {
                return Err(self.ended(Some(id)));
            }
            Ok(Event::Failed(reason)) => {
                return Err(DriverError::Io {
                    movement: Some(id),
                    driver: self.driver.clone(),
                    what: "reading the answer",
                    reason,
                });
            }
            Err(RecvTimeoutError::Timeout) => {
                return Err(DriverError::Timeout {
                    movement: id,
                    seconds: self.options.move_timeout.as_secs_f64(),
                });
            }
        };
        match parse_answer(&answer, id) {
            Ok(Answer::Pose(pose)) => Ok(pose),
            Ok(Answer::Error(reason)) => Err(DriverError::Refused {
                movement: id,
                joints: show_joints(q),
                reason,
            }),
            Err(error) => Err(DriverError::Answer {
                movement: id,
                error,
            }),
        }
    }

    /// Closes the connection (EOF on the driver's stdin) and, for a process, waits up to the
    /// exit grace period for it to exit. A non-zero exit is an error; a driver still running
    /// after the grace period is killed and reported as [`Ending::Killed`] (its answers all
    /// came, so what was learned from them stands).
    pub fn finish(mut self) -> Result<Ending, DriverError> {
        self.close()
    }

    fn close(&mut self) -> Result<Ending, DriverError> {
        match &mut self.link {
            Link::Process {
                child,
                stdin,
                stderr,
            } => {
                drop(stdin.take());
                let start = Instant::now();
                loop {
                    match child.try_wait() {
                        Ok(Some(status)) if status.success() => return Ok(Ending::Exited),
                        Ok(Some(status)) => {
                            return Err(DriverError::Died {
                                movement: None,
                                driver: self.driver.clone(),
                                status: format!("exited with {status} after its stdin was closed"),
                                stderr_tail: stderr.tail(Duration::from_secs(1)),
                            });
                        }
                        Ok(None) if start.elapsed() < self.options.exit_grace => {
                            thread::sleep(Duration::from_millis(10))
                        }
                        Ok(None) => {
                            let _ = child.kill();
                            let _ = child.wait();
                            return Ok(Ending::Killed {
                                grace_seconds: self.options.exit_grace.as_secs_f64(),
                            });
                        }
                        Err(e) => {
                            let _ = child.kill();
                            let _ = child.wait();
                            return Err(DriverError::Died {
                                movement: None,
                                driver: self.driver.clone(),
                                status: format!(
                                    "ended after its stdin was closed (its status is unknown: {e})"
                                ),
                                stderr_tail: stderr.tail(Duration::from_millis(100)),
                            });
                        }
                    }
                }
            }
            Link::Tcp { stream, .. } => {
                let _ = stream.shutdown(std::net::Shutdown::Both);
                Ok(Ending::Exited)
            }
        }
    }
}

impl Drop for DriverRobot {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

impl Robot for DriverRobot {
    fn dof(&self) -> usize {
        self.hello.dof
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        self.limits.clone()
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        self.request(q).map_err(DriverError::into_robot_error)
    }

    fn movements(&self) -> usize {
        self.movements
    }
}
