//! A driver that misbehaves in each way a real one can (garbage on stdout, a wrong id, NaN, a
//! bad rotation, a hang, a crash) gives an error that names the movement — through the typed
//! API and through the `Robot` trait the core uses.

use std::time::Duration;

use kinedec_driver::protocol::{PoseError, ProtocolError};
use kinedec_driver::{DriverError, DriverOptions, DriverRobot, Ending};
use kinedec_robot::{Robot, RobotError};

fn script(mode: &str, good: usize) -> String {
    format!(
        "sh {}/tests/drivers/faulty.sh {mode} {good}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn options() -> DriverOptions {
    DriverOptions::default()
        .move_timeout(Duration::from_secs(5))
        .exit_grace(Duration::from_secs(1))
        .pass_stderr(false)
}

/// Connects to the faulty driver, makes `good` good movements and returns the error of the
/// next one.
fn fault(mode: &str, good: usize, options: &DriverOptions) -> DriverError {
    let mut robot = DriverRobot::spawn(&script(mode, good), options).unwrap();
    assert_eq!(robot.hello().name.as_deref(), Some("faulty"));
    for _ in 0..good {
        robot.request(&[0.1, 0.2]).unwrap();
    }
    assert_eq!(robot.movements(), good);
    let e = robot.request(&[0.1, 0.2]).unwrap_err();
    // Nothing more can be asked of a broken session (a refusal is not a broken session).
    if !matches!(e, DriverError::Refused { .. }) {
        let again = robot.request(&[0.1, 0.2]).unwrap_err();
        assert!(matches!(again, DriverError::Broken { .. }), "{again:?}");
    }
    assert_eq!(robot.movements(), good);
    e
}

#[test]
fn garbage_on_stdout_is_quoted() {
    let e = fault("garbage", 2, &options());
    assert!(
        matches!(&e, DriverError::Answer { movement: 2, error: ProtocolError::NotJson { line, .. } } if line == "moving to target..."),
        "{e:?}"
    );
    assert!(
        e.to_string().starts_with("movement 2: not a protocol line"),
        "{e}"
    );
}

#[test]
fn a_wrong_id_is_named() {
    let e = fault("wrong-id", 1, &options());
    assert_eq!(e.to_string(), "movement 1: answer has id 2, expected 1");
}

#[test]
fn nan_is_reported_as_non_finite() {
    let e = fault("nan", 0, &options());
    assert!(
        matches!(
            &e,
            DriverError::Answer {
                movement: 0,
                error: ProtocolError::NonFiniteNumber { .. }
            }
        ),
        "{e:?}"
    );
}

#[test]
fn a_bad_rotation_and_a_bad_bottom_row_are_rejected() {
    let e = fault("bad-rotation", 3, &options());
    assert!(
        matches!(&e, DriverError::Answer { movement: 3, error: ProtocolError::Pose(PoseError::NotARotation { deviation, .. }) } if *deviation > 0.1),
        "{e:?}"
    );
    let e = fault("bottom-row", 1, &options());
    assert!(
        matches!(&e, DriverError::Answer { movement: 1, error: ProtocolError::Pose(PoseError::BottomRow { row }) } if *row == [0.0, 0.0, 1.0, 1.0]),
        "{e:?}"
    );
}

#[test]
fn a_refusal_names_the_movement_and_the_session_goes_on() {
    let e = fault("refuse", 1, &options());
    assert_eq!(
        e.to_string(),
        "movement 1 [0.1, 0.2]: the driver reports: no marker visible"
    );
    assert!(matches!(e.into_robot_error(), RobotError::Refused { .. }));
}

#[test]
fn a_hang_ends_with_the_timeout() {
    let opts = options().move_timeout(Duration::from_millis(300));
    let e = fault("sleep", 2, &opts);
    assert!(
        matches!(e, DriverError::Timeout { movement: 2, seconds } if seconds == 0.3),
        "{e:?}"
    );
    assert!(e.to_string().contains("--move-timeout"), "{e}");
}

#[test]
fn a_crash_reports_status_and_last_stderr_lines() {
    let e = fault("exit", 4, &options());
    let DriverError::Died {
        movement,
        status,
        stderr_tail,
        ..
    } = &e
    else {
        panic!("{e:?}")
    };
    assert_eq!(*movement, Some(4));
    assert!(status.contains("exit status: 3"), "{status}");
    assert_eq!(stderr_tail, &["servo 2: overcurrent, shutting down"]);
    let message = e.to_string();
    assert!(message.starts_with("movement 4: driver sh "), "{message}");
    assert!(
        message.ends_with("its last stderr lines:\n  servo 2: overcurrent, shutting down"),
        "{message}"
    );
}

#[test]
fn bad_hellos_are_refused() {
    let e = DriverRobot::spawn(&script("hello-version", 0), &options()).unwrap_err();
    assert!(
        matches!(&e, DriverError::Hello { error: ProtocolError::UnsupportedVersion { version }, .. } if version == "2"),
        "{e:?}"
    );
    let e = DriverRobot::spawn(&script("hello-garbage", 0), &options()).unwrap_err();
    assert!(
        matches!(
            &e,
            DriverError::Hello {
                error: ProtocolError::NotJson { .. },
                ..
            }
        ),
        "{e:?}"
    );
    let e = DriverRobot::spawn(&script("hello-exit", 0), &options()).unwrap_err();
    assert!(
        matches!(&e, DriverError::Died { movement: None, status, stderr_tail, .. }
            if status.contains("exit status: 4") && stderr_tail == &["cannot open /dev/ttyUSB0"]),
        "{e:?}"
    );
    let e = DriverRobot::spawn("no-such-driver-program --x", &options()).unwrap_err();
    assert!(
        matches!(&e, DriverError::Spawn { program, .. } if program == "no-such-driver-program"),
        "{e:?}"
    );
    let e = DriverRobot::connect("sh -c 'unbalanced", &options()).unwrap_err();
    assert!(matches!(e, DriverError::BadCommand { .. }), "{e:?}");
    let e = DriverRobot::connect("tcp://127.0.0.1:1", &options()).unwrap_err();
    assert!(matches!(e, DriverError::Connect { .. }), "{e:?}");
}

#[test]
fn the_robot_trait_checks_limits_before_sending_and_carries_the_message() {
    let mut robot = DriverRobot::spawn(&script("nan", 1), &options()).unwrap();
    assert_eq!(robot.limits(), vec![(-1.0, 1.0); 2]);
    assert!(matches!(
        robot.move_and_observe(&[1.5, 0.0]),
        Err(RobotError::OutOfLimits { joint: 0, .. })
    ));
    let e = robot.request(&[0.5]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "movement [0.5] not sent: joint vector has 1 entries, the robot has 2 joints"
    );
    let pose = robot.move_and_observe(&[0.5, 0.0]).unwrap();
    assert_eq!(pose.translation().x, 0.5);
    let e = robot.move_and_observe(&[0.5, 0.5]).unwrap_err();
    assert!(
        matches!(&e, RobotError::Link { message } if message.starts_with("movement 1: non-finite number")),
        "{e:?}"
    );
    assert_eq!(robot.movements(), 1);
}

#[test]
fn a_crash_is_reported_even_when_a_process_it_started_keeps_its_stdout_open() {
    // The orphan holds the pipe for 30 s; the answer is the exit status, not the 5 s timeout.
    let e = fault("orphan", 1, &options());
    assert!(
        matches!(&e, DriverError::Died { movement: Some(1), status, .. } if status == "exited with exit status: 3"),
        "{e:?}"
    );
    assert!(e.to_string().contains("helper left running"), "{e}");
}

#[test]
fn a_driver_that_stays_after_its_stdin_is_closed_is_killed_and_the_session_stands() {
    let mut robot = DriverRobot::spawn(&script("linger", 3), &options()).unwrap();
    for _ in 0..3 {
        robot.request(&[0.1, 0.2]).unwrap();
    }
    assert_eq!(
        robot.finish().unwrap(),
        Ending::Killed { grace_seconds: 1.0 }
    );
    let robot = DriverRobot::spawn(&script("garbage", 3), &options()).unwrap();
    assert_eq!(robot.finish().unwrap(), Ending::Exited);
}
