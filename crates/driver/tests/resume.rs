//! Nothing is lost: a run killed at movement 900 of a 4+4 decomposition of the paper's 8-joint
//! arm with 5-node PSOMs and resumed from its record file makes only the missing movements,
//! writes the same record file byte for byte and learns the same model as an uninterrupted
//! run.

use crate::common;

use common::{KillAfter, temp_path};
use kinedec_core::{Blocks, LearnOptions, learn};
use kinedec_dh::{SimulatedRobot, presets};
use kinedec_driver::{Recorder, SyncPolicy, read_record, resume};
use kinedec_learners::{AnyModel, PsomSpec};
use kinedec_robot::Robot;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn robot() -> SimulatedRobot {
    SimulatedRobot::new(presets::paper_arm(8).unwrap())
}

fn model_json<R: Robot>(robot: &mut R) -> Result<(String, usize), kinedec_core::CoreError> {
    let options = LearnOptions::new(Blocks::from_sizes(&[4, 4])?);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let model = learn(robot, &[PsomSpec::equidistant(5)], &options, &mut rng)?;
    let samples = model.samples();
    Ok((model.map_models(AnyModel::from)?.to_json()?, samples))
}

#[test]
fn a_killed_run_resumes_with_only_the_missing_movements() {
    // Uninterrupted, recorded.
    let whole = temp_path("whole.jsonl");
    let mut recorder = Recorder::append(&whole, robot(), SyncPolicy::Never).unwrap();
    let (expected, samples) = model_json(&mut recorder).unwrap();
    assert_eq!(
        samples,
        5usize.pow(4) * 2 - 1,
        "the shared centre node is observed once"
    );
    assert_eq!(recorder.recorded(), samples);

    // Killed at movement 900, with the last line cut in the middle of its write.
    let path = temp_path("killed.jsonl");
    let killed = KillAfter {
        inner: robot(),
        budget: 900,
    };
    let mut recorder = Recorder::append(&path, killed, SyncPolicy::EveryLine).unwrap();
    let e = model_json(&mut recorder).unwrap_err();
    assert!(e.to_string().contains("killed"), "{e}");
    assert_eq!(recorder.recorded(), 900);
    drop(recorder);
    let mut file = std::fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .unwrap();
    std::io::Write::write_all(&mut file, br#"{"move":[0.1,0.2,0.3"#).unwrap();
    drop(file);
    assert!(read_record(&path).unwrap().cut.is_some());

    // Resumed.
    let (mut resumed, report) = resume(&path, robot(), SyncPolicy::EveryLine).unwrap();
    assert_eq!(report.recorded, 900);
    let cut = report.cut.unwrap();
    assert_eq!((cut.line, cut.bytes), (901, 20));
    let (model, resumed_samples) = model_json(&mut resumed).unwrap();
    assert_eq!(resumed.replayed(), 900);
    assert_eq!(resumed.inner().inner().movements(), samples - 900);
    assert_eq!(resumed_samples, samples);
    assert_eq!(model, expected, "the resumed run learns the same model");
    let a = std::fs::read(&whole).unwrap();
    let b = std::fs::read(&path).unwrap();
    assert!(
        a == b,
        "the resumed record file equals the uninterrupted one"
    );

    // Resuming a complete run moves nothing.
    let (mut again, report) = resume(&path, robot(), SyncPolicy::EveryLine).unwrap();
    assert_eq!((report.recorded, report.cut), (samples, None));
    let (model, _) = model_json(&mut again).unwrap();
    assert_eq!(again.inner().inner().movements(), 0);
    assert_eq!(model, expected);
    assert_eq!(std::fs::read(&path).unwrap(), a);
}

#[test]
fn a_resumed_movement_must_be_inside_the_robot_limits() {
    // A record from another robot's ranges cannot smuggle an out-of-limit movement in.
    let path = temp_path("limits.jsonl");
    let mut recorder = Recorder::append(&path, robot(), SyncPolicy::Never).unwrap();
    let q = vec![0.1; 8];
    recorder.move_and_observe(&q).unwrap();
    drop(recorder);
    let (mut replay, _) = resume(&path, robot(), SyncPolicy::Never).unwrap();
    assert!(replay.move_and_observe(&q).is_ok());
    assert!(replay.move_and_observe(&[2.0; 8]).is_err());
    assert_eq!((replay.replayed(), replay.movements()), (1, 1));
}
