//! Learning through `kinedec-sim-driver`, over stdio and over TCP, gives bit for bit the model
//! that learning on the same simulated robot in-process gives (noise included: the same
//! seed gives the same observations, and the protocol carries every `f64` exactly).

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use kinedec_core::{Blocks, LearnOptions, learn};
use kinedec_dh::{ObservationNoise, SimulatedRobot, presets};
use kinedec_driver::{DriverOptions, DriverRobot};
use kinedec_learners::{AnyModel, PsomSamples, PsomSpec};
use kinedec_robot::Robot;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

const BIN: &str = env!("CARGO_BIN_EXE_kinedec-sim-driver");
const NOISE: ObservationNoise = ObservationNoise {
    position_sigma: 1e-3,
    orientation_sigma: 2e-3,
};

fn options() -> DriverOptions {
    DriverOptions::default().move_timeout(Duration::from_secs(20))
}

/// The model (as JSON) learned on `robot`: 4+4 blocks, least-squares PSOMs from random
/// samples, so the joint values are arbitrary doubles, not round grid numbers.
fn model_json<R: Robot>(robot: &mut R) -> String {
    let options = LearnOptions::new(Blocks::from_sizes(&[4, 4]).unwrap());
    let spec = PsomSpec::equidistant(3).least_squares(PsomSamples::Random(200));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
    let model = learn(robot, &[spec], &options, &mut rng).unwrap();
    assert_eq!(model.samples(), 401);
    model.map_models(AnyModel::from).unwrap().to_json().unwrap()
}

fn in_process() -> String {
    let arm = presets::by_name("paper-arm-8").unwrap();
    model_json(&mut SimulatedRobot::with_noise(arm, NOISE, 7).unwrap())
}

#[test]
fn learning_over_stdio_is_bit_equal_to_in_process() {
    let command = format!("{BIN} --preset paper-arm-8 --noise 0.001,0.002 --seed 7");
    let mut robot = DriverRobot::spawn(&command, &options()).unwrap();
    assert_eq!(robot.hello().name.as_deref(), Some("paper-arm-8"));
    assert_eq!(robot.dof(), 8);
    let over_stdio = model_json(&mut robot);
    robot.finish().unwrap();
    assert!(over_stdio == in_process(), "stdio model differs");
}

#[test]
fn learning_over_tcp_is_bit_equal_to_in_process() {
    let mut server = Command::new(BIN)
        .args([
            "--preset",
            "paper-arm-8",
            "--noise",
            "0.001,0.002",
            "--seed",
            "7",
        ])
        .args(["--listen", "127.0.0.1:0", "--once"])
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(server.stderr.take().unwrap());
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    let address = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap()
        .to_owned();
    assert!(address.starts_with("tcp://127.0.0.1:"), "{address}");
    let mut robot = DriverRobot::connect(&address, &options()).unwrap();
    let over_tcp = model_json(&mut robot);
    drop(robot);
    let status = server.wait().unwrap();
    assert!(status.success(), "{status}");
    assert!(over_tcp == in_process(), "TCP model differs");
}

#[test]
fn out_of_limit_moves_are_refused_by_the_driver() {
    // The driver's own check (a request sent by a client that does not check limits).
    let mut child = Command::new(BIN)
        .args(["--preset", "paper-arm-5"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().unwrap();
        writeln!(stdin, r#"{{"id":0,"move":[0,0,0,0,0]}}"#).unwrap();
        writeln!(stdin, r#"{{"id":1,"move":[2,0,0,0,0]}}"#).unwrap();
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(lines[0].starts_with(r#"{"kinedec_driver":1,"name":"paper-arm-5","dof":5,"limits":[[-0.7853981633974483,0.7853981633974483]"#), "{}", lines[0]);
    assert!(lines[1].starts_with(r#"{"id":0,"pose":[["#), "{}", lines[1]);
    assert!(
        lines[2].starts_with(r#"{"id":1,"error":"joint 0 = 2 is outside its limits"#),
        "{}",
        lines[2]
    );
}

#[test]
fn a_urdf_arm_over_stdio_is_bit_equal_to_in_process() {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5e.urdf");
    let learn_trig = |robot: &mut dyn Robot| {
        let options =
            LearnOptions::new(Blocks::from_sizes(&[3, 3]).unwrap()).ranges(vec![(-1.0, 1.0); 6]);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let model = learn(robot, &[PsomSpec::trigonometric(3)], &options, &mut rng).unwrap();
        model.map_models(AnyModel::from).unwrap().to_json().unwrap()
    };
    let chain =
        kinedec_chain::SerialChain::from_urdf_file(urdf, Some("base_link"), Some("tool0")).unwrap();
    let expected = learn_trig(&mut kinedec_chain::Simulated::new(chain));
    let mut robot =
        DriverRobot::spawn(&format!("{BIN} --urdf {urdf} --tip tool0"), &options()).unwrap();
    assert_eq!(robot.dof(), 6);
    assert!(learn_trig(&mut robot) == expected, "URDF model differs");
}
