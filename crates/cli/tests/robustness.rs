//! The CLI rows of docs/ROBUSTNESS.md that no other test file covers: damaged model, robot,
//! URDF and observation files are one-line errors (status 2) naming the file, and singular or
//! unreachable IK targets give finite answers.

use crate::common;

use common::{paper_arm_workspace as workspace, run_bad, run_ok, write};
use kinedec_dh::presets;
use serde_json::Value;

#[test]
fn damaged_model_files_are_one_line_errors_naming_the_file() {
    let dir = workspace();
    let d = dir.path();
    let good = std::fs::read_to_string(d.join("m.json")).unwrap();
    // Cut in the middle, as a copy that stopped early leaves it.
    write(d, "cut.json", &good[..good.len() / 2]);
    run_bad(
        &["eval", "--robot", "arm.json", "--model", "cut.json"],
        d,
        "cut.json",
    );
    // An empty file.
    write(d, "empty.json", "");
    run_bad(
        &["eval", "--robot", "arm.json", "--model", "empty.json"],
        d,
        "empty.json",
    );
    // Bytes changed in transit: a digit of the weights replaced by a letter.
    let at = good.find("\"weights\"").unwrap();
    let digit = at + good[at..].find(|c: char| c.is_ascii_digit()).unwrap();
    let mut bytes = good.clone().into_bytes();
    bytes[digit] = b'x';
    write(d, "flipped.json", &String::from_utf8(bytes).unwrap());
    run_bad(
        &["eval", "--robot", "arm.json", "--model", "flipped.json"],
        d,
        "flipped.json",
    );
    let mut model: Value = serde_json::from_str(&good).unwrap();
    // NaN as serde_json writes it (`null`).
    model["models"][0]["weights"][0] = Value::Null;
    write(d, "nan.json", &model.to_string());
    run_bad(
        &["eval", "--robot", "arm.json", "--model", "nan.json"],
        d,
        "nan.json",
    );
    // One weight too few.
    let mut short: Value = serde_json::from_str(&good).unwrap();
    short["models"][0]["weights"].as_array_mut().unwrap().pop();
    write(d, "short.json", &short.to_string());
    run_bad(
        &["eval", "--robot", "arm.json", "--model", "short.json"],
        d,
        "short.json",
    );
    // Not a model at all: a robot file given as --model.
    run_bad(
        &["eval", "--robot", "arm.json", "--model", "arm.json"],
        d,
        "arm.json",
    );
    // The good file still works: the errors above are about the files, not the model.
    let out = run_ok(&["eval", "--robot", "arm.json", "--model", "m.json"], d);
    assert!(
        out["error"]["position_mean_mm"]
            .as_f64()
            .unwrap()
            .is_finite()
    );
}

#[test]
fn truncated_robot_and_urdf_files_are_one_line_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let robot = presets::paper_arm(5).unwrap().to_json_string();
    write(d, "cut.json", &robot[..robot.len() / 2]);
    run_bad(
        &["learn", "--robot", "cut.json", "--out", "x.json"],
        d,
        "cut.json",
    );
    let urdf = include_str!("../../../robots/ur5e.urdf");
    write(d, "cut.urdf", &urdf[..urdf.len() / 2]);
    run_bad(
        &["learn", "--urdf", "cut.urdf", "--out", "x.json"],
        d,
        "cut.urdf",
    );
    assert!(!d.join("x.json").exists(), "a failed learn wrote its --out");
}

#[test]
fn bad_observation_files_are_one_line_errors_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let header = "q1,q2,x,y,z,qw,qx,qy,qz\n";
    let row = "0,0,0.9,0,0.1,1,0,0,0\n";
    let learn = [
        "learn",
        "--observations",
        "obs.csv",
        "--ranges=-1:1,-1:1",
        "--nodes",
        "2",
    ];
    for (body, needle) in [
        (
            format!("{header}{row}0.5,NaN,0.1,0.2,0.1,1,0,0,0\n"),
            "obs.csv:3",
        ),
        (
            format!("{header}{row}0.5,0.1,0.1,0.2,0.1,1,0\n"),
            "obs.csv:3",
        ),
        (
            format!("{header}{row}0.5,0.1,0.1,0.2,0.1,2,0,0,0\n"),
            "obs.csv:3",
        ),
        (header.to_owned(), "obs.csv"),
    ] {
        write(d, "obs.csv", &body);
        let mut args = learn.to_vec();
        args.extend(["--out", "x.json"]);
        run_bad(&args, d, needle);
    }
}

#[test]
fn singular_and_unreachable_ik_targets_give_finite_answers() {
    let dir = workspace();
    let d = dir.path();
    // The stretched arm (q = 0: every joint axis meets the x axis, the Jacobian loses rank)
    // and a target 0.2 m beyond its reach along the same line.
    let stretched = "[[1, 0, 0, 1.0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]]";
    let beyond = "[[1, 0, 0, 1.2], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]]";
    write(d, "t.json", &format!("[{stretched}, {beyond}]"));
    let out = run_ok(
        &[
            "ik", "--model", "m.json", "--target", "t.json", "--robot", "arm.json", "--starts", "4",
        ],
        d,
    );
    let answers = out.as_array().unwrap();
    assert_eq!(answers.len(), 2);
    for a in answers {
        for q in a["joints"].as_array().unwrap() {
            let q = q.as_f64().unwrap();
            assert!(q.abs() <= std::f64::consts::FRAC_PI_4 + 1e-12, "{a}");
        }
        assert!(
            a["model_position_residual_mm"]
                .as_f64()
                .unwrap()
                .is_finite(),
            "{a}"
        );
        assert!(
            a["true_position_error_mm"].as_f64().unwrap().is_finite(),
            "{a}"
        );
    }
    // The singular target is reached (the model is exact to 1e-6 mm on this arm).
    assert!(
        answers[0]["true_position_error_mm"].as_f64().unwrap() < 1e-3,
        "{}",
        answers[0]
    );
    // The one beyond reach is not, and says so: 0.2 m short at best.
    assert_eq!(
        answers[1]["converged"],
        Value::Bool(false),
        "{}",
        answers[1]
    );
    let short_mm = answers[1]["model_position_residual_mm"].as_f64().unwrap();
    assert!((199.0..=400.0).contains(&short_mm), "{short_mm} mm");
}
