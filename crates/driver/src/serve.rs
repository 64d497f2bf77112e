//! The driver side of the protocol: [`serve`] puts any [`Robot`] behind a reader and a writer
//! (stdin/stdout or a TCP stream), so a driver for a robot with a Rust API is a few lines.

use std::io::{BufRead, Write};

use kinedec_robot::Robot;

use crate::DriverError;
use crate::protocol::{Hello, error_line, parse_request, pose_line};

/// Serves `robot` over the protocol: writes the hello line (with the robot's limits when they
/// are all finite), then answers each request line until `input` ends. A movement the robot
/// refuses is answered with an `error` line; a request that is not a valid request (or skips
/// an id) ends the session with an error. Returns the number of requests answered.
pub fn serve<R: Robot + ?Sized>(
    robot: &mut R,
    name: Option<&str>,
    input: impl BufRead,
    mut output: impl Write,
) -> Result<u64, DriverError> {
    let io = |what: &'static str| {
        move |e: std::io::Error| DriverError::Io {
            movement: None,
            driver: "(serving)".into(),
            what,
            reason: e.to_string(),
        }
    };
    let limits = robot.limits();
    let finite = limits
        .iter()
        .all(|(lo, hi)| lo.is_finite() && hi.is_finite());
    let hello = Hello {
        name: name.map(str::to_owned),
        dof: robot.dof(),
        limits: finite.then_some(limits),
    };
    // One write per line: a line split over two TCP segments waits for a delayed ACK.
    let mut first = hello.to_line();
    first.push('\n');
    output
        .write_all(first.as_bytes())
        .and_then(|()| output.flush())
        .map_err(io("writing the hello line"))?;
    let mut answered = 0u64;
    for line in input.lines() {
        let line = line.map_err(io("reading a request"))?;
        if line.trim().is_empty() {
            continue;
        }
        let request = parse_request(&line, hello.dof).map_err(|error| DriverError::Answer {
            movement: answered,
            error,
        })?;
        if request.id != answered {
            return Err(DriverError::Answer {
                movement: answered,
                error: crate::protocol::ProtocolError::WrongId {
                    got: request.id.to_string(),
                    expected: answered,
                },
            });
        }
        let mut reply = match robot.move_and_observe(&request.joints) {
            Ok(pose) => pose_line(request.id, &pose),
            Err(e) => error_line(request.id, &e.to_string()),
        };
        reply.push('\n');
        output
            .write_all(reply.as_bytes())
            .and_then(|()| output.flush())
            .map_err(io("writing an answer"))?;
        answered += 1;
    }
    Ok(answered)
}
