//! The example driver of `docs/DRIVER.md` is the file `examples/drivers/planar_arm.py`
//! verbatim, and learning through it works over stdio and TCP alike: the exact trigonometric
//! PSOM (3 nodes per joint, 1+1 blocks) reproduces its kinematics to rounding, and both
//! transports give the same model bit for bit. The documented CSV example row reads back as
//! the documented pose.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use kinedec_core::{Blocks, LearnOptions, learn};
use kinedec_driver::{DriverOptions, DriverRobot, Observations};
use kinedec_learners::{AnyModel, PsomSpec};
use kinedec_robot::Robot;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn script() -> String {
    format!("{ROOT}/examples/drivers/planar_arm.py")
}

fn doc() -> String {
    std::fs::read_to_string(format!("{ROOT}/docs/DRIVER.md")).unwrap()
}

/// The text between the line after `begin` and the line `end` in `doc`.
fn block<'a>(doc: &'a str, begin: &str, end: &str) -> &'a str {
    let start = doc.find(begin).unwrap();
    let start = start + doc[start..].find('\n').unwrap() + 1;
    let stop = start + doc[start..].find(end).unwrap();
    &doc[start..stop]
}

#[test]
fn the_documented_driver_is_the_example_file() {
    let doc = doc();
    let fenced = block(
        &doc,
        "<!-- planar_arm.py: begin",
        "<!-- planar_arm.py: end -->",
    );
    let code = fenced
        .strip_prefix("```python\n")
        .and_then(|c| c.strip_suffix("```\n"))
        .unwrap();
    assert_eq!(code, std::fs::read_to_string(script()).unwrap());
}

#[test]
fn the_documented_csv_row_is_the_documented_pose() {
    let doc = doc();
    let csv = block(&doc, "```csv", "```").replace("  ", "");
    let obs = Observations::parse("DRIVER.md", &csv).unwrap();
    let mut robot = DriverRobot::spawn(&format!("python3 {}", script()), &options()).unwrap();
    let pose = robot.request(&obs.rows()[0].joints).unwrap();
    assert!((pose.rotation() - obs.rows()[0].pose.rotation()).norm() < 1e-15);
    assert_eq!(pose.translation(), obs.rows()[0].pose.translation());
}

fn options() -> DriverOptions {
    DriverOptions::default().move_timeout(Duration::from_secs(20))
}

/// Learns the planar arm exactly and checks it against its closed form.
fn learn_planar<R: Robot>(robot: &mut R) -> String {
    assert_eq!(robot.dof(), 2);
    assert_eq!(robot.limits(), vec![(-2.0, 2.0), (-2.5, 2.5)]);
    let options = LearnOptions::new(Blocks::from_sizes(&[1, 1]).unwrap());
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let model = learn(robot, &[PsomSpec::trigonometric(3)], &options, &mut rng).unwrap();
    assert_eq!(model.samples(), 5, "3 + 3 nodes, the centre shared");
    for _ in 0..50 {
        let q = [rng.random_range(-2.0..2.0), rng.random_range(-2.5..2.5)];
        let p = model.predict(&q).unwrap();
        let (x, y) = (
            0.4 * q[0].cos() + 0.3 * (q[0] + q[1]).cos(),
            0.4 * q[0].sin() + 0.3 * (q[0] + q[1]).sin(),
        );
        let t = p.translation();
        assert!((t.x - x).abs() < 1e-12 && (t.y - y).abs() < 1e-12 && t.z.abs() < 1e-12);
        assert!((p.rotation()[(1, 0)] - (q[0] + q[1]).sin()).abs() < 1e-12);
    }
    model.map_models(AnyModel::from).unwrap().to_json().unwrap()
}

#[test]
fn learning_through_the_example_driver_works_over_stdio_and_tcp() {
    let mut robot = DriverRobot::spawn(&format!("python3 {}", script()), &options()).unwrap();
    assert_eq!(robot.hello().name.as_deref(), Some("planar-arm"));
    let over_stdio = learn_planar(&mut robot);
    robot.finish().unwrap();

    let mut server = Command::new("python3")
        .args([&script(), "--listen", "127.0.0.1:0"])
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(server.stderr.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap()
        .to_owned();
    let mut robot = DriverRobot::connect(&address, &options()).unwrap();
    let over_tcp = learn_planar(&mut robot);
    drop(robot);
    assert!(server.wait().unwrap().success());
    assert_eq!(over_tcp, over_stdio);
}
