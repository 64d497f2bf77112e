//! Plan, record, learn: the movements a plan lists, observed elsewhere and written to a file
//! in any order with extra rows, learn the same model as learning on the robot directly — bit
//! for bit from the record format, to rounding from CSV with quaternions. Also: a recorder
//! that cannot write fails the movement, and a TCP driver that hangs up is reported.

use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::time::Duration;

use kinedec_core::{Blocks, LearnOptions, learn};
use kinedec_dh::{SimulatedRobot, presets};
use kinedec_driver::{
    DriverError, DriverOptions, DriverRobot, ObservationRobot, Observations, PlanRecorder,
    Recorder, SyncPolicy, record_line,
};
use kinedec_learners::{AnyModel, PsomSpec};
use kinedec_robot::{Robot, RobotError};
use nalgebra::UnitQuaternion;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_xoshiro::Xoshiro256PlusPlus;

fn options() -> LearnOptions {
    LearnOptions::new(Blocks::from_sizes(&[3, 3]).unwrap())
}

fn learned<R: Robot>(robot: &mut R) -> kinedec_core::Decomposed<AnyModel> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    learn(robot, &[PsomSpec::equidistant(4)], &options(), &mut rng)
        .unwrap()
        .map_models(AnyModel::from)
        .unwrap()
}

#[test]
fn plan_record_learn_gives_the_direct_model() {
    let arm = presets::paper_arm(6).unwrap();
    let direct = learned(&mut SimulatedRobot::new(arm.clone()));

    let mut planner = PlanRecorder::new(arm.limits()).unwrap();
    learned(&mut planner);
    let plan = planner.into_plan();
    assert_eq!(plan.len(), direct.samples());

    // Observed elsewhere: shuffled, with extra rows, as JSON lines and as CSV.
    let mut sim = SimulatedRobot::new(arm.clone());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut rows: Vec<Vec<f64>> = plan.clone();
    rows.extend((0..20).map(|_| arm.random_configuration(&mut rng).unwrap()));
    rows.shuffle(&mut rng);
    let (mut jsonl, mut csv) = (
        String::new(),
        String::from("q1,q2,q3,q4,q5,q6,x,y,z,qw,qx,qy,qz\n"),
    );
    for q in &rows {
        let pose = sim.move_and_observe(q).unwrap();
        jsonl += &record_line(q, &pose);
        jsonl.push('\n');
        let r = UnitQuaternion::from_matrix(pose.rotation());
        let t = pose.translation();
        let qs: Vec<String> = q.iter().map(f64::to_string).collect();
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{}",
            qs.join(","),
            t.x,
            t.y,
            t.z,
            r.w,
            r.i,
            r.j,
            r.k
        )
        .unwrap();
    }

    let from_jsonl = Observations::parse("obs.jsonl", &jsonl).unwrap();
    from_jsonl.check_plan(&plan).unwrap();
    assert_eq!(from_jsonl.extra(&plan).len(), 20);
    let mut robot = ObservationRobot::new(from_jsonl, Some(arm.limits())).unwrap();
    let model = learned(&mut robot);
    assert_eq!(robot.unused().len(), 20);
    assert_eq!(model.to_json().unwrap(), direct.to_json().unwrap());

    let from_csv = Observations::parse("obs.csv", &csv).unwrap();
    from_csv.check_plan(&plan).unwrap();
    let model = learned(&mut ObservationRobot::new(from_csv, Some(arm.limits())).unwrap());
    for _ in 0..100 {
        let q = arm.random_configuration(&mut rng).unwrap();
        let (a, b) = (model.predict(&q).unwrap(), direct.predict(&q).unwrap());
        assert!(a.translation_distance(&b) < 1e-12 && a.rotation_angle(&b) < 1e-12);
    }

    // A plan the file does not cover is refused up front, listing the first missing.
    let mut longer = plan.clone();
    longer.push(vec![0.1; 6]);
    let e = Observations::parse("obs.csv", &csv)
        .unwrap()
        .check_plan(&longer)
        .unwrap_err();
    assert!(
        matches!(&e, DriverError::Missing { missing: 1, first, .. } if first[0].0 == plan.len()),
        "{e:?}"
    );
}

#[test]
fn a_recorder_that_cannot_write_fails_the_movement() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    let robot = SimulatedRobot::new(presets::paper_arm(2).unwrap());
    let mut recorder = Recorder::append("/dev/full", robot, SyncPolicy::Never).unwrap();
    let e = recorder.move_and_observe(&[0.1, 0.2]).unwrap_err();
    assert!(
        matches!(&e, RobotError::Link { message } if message.starts_with("/dev/full: cannot append to the record file")),
        "{e:?}"
    );
    assert_eq!(recorder.recorded(), 0);
}

#[test]
fn a_tcp_driver_that_hangs_up_is_reported() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    let server = std::thread::spawn(move || {
        let (stream, _) = listener.accept().unwrap();
        let mut writer = stream.try_clone().unwrap();
        writer
            .write_all(b"{\"kinedec_driver\":1,\"dof\":1}\n")
            .unwrap();
        let mut line = String::new();
        BufReader::new(stream).read_line(&mut line).unwrap();
        line
    });
    let options = DriverOptions::default().move_timeout(Duration::from_secs(10));
    let mut robot = DriverRobot::connect(&format!("tcp://{address}"), &options).unwrap();
    assert_eq!(robot.limits(), vec![(f64::NEG_INFINITY, f64::INFINITY)]);
    let e = robot.request(&[0.25]).unwrap_err();
    assert_eq!(server.join().unwrap(), "{\"id\":0,\"move\":[0.25]}\n");
    assert!(
        matches!(
            &e,
            DriverError::Closed {
                movement: Some(0),
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        format!("movement 0: driver at tcp://{address} closed the connection")
    );
}
