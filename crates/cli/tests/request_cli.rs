//! One learning request: `kinedec learn` writes the request beside the model
//! (`m.json` → `m.request.json`) and `--request FILE` replays it to the same bytes; the
//! learners of the registry are chosen by name, local PSOM and calibration included.

use crate::common::{run_bad, run_ok};

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

fn read(dir: &std::path::Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

#[test]
fn a_saved_request_replays_to_the_same_model_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let learned = run_ok(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--learner",
            "psom",
            "--nodes",
            "3",
            "--blocks",
            "2,2",
            "--samples",
            "20",
            "--refine",
            "2",
            "--noise",
            "0.001,0.001",
            "--seed",
            "5",
            "--out",
            "m.json",
        ],
        d,
    );
    assert_eq!(learned["request"], "m.request.json");
    let request: serde_json::Value = serde_json::from_str(&read(d, "m.request.json")).unwrap();
    assert_eq!(request["learner"], "psom");
    assert_eq!(request["blocks"], serde_json::json!([2, 2]));
    assert_eq!(request["noise"], serde_json::json!([0.001, 0.001]));
    assert_eq!(request["seed"], 5);
    let replayed = run_ok(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--request",
            "m.request.json",
            "--out",
            "again.json",
        ],
        d,
    );
    assert_eq!(replayed["samples"], learned["samples"]);
    assert_eq!(read(d, "again.json"), read(d, "m.json"));
    assert_eq!(read(d, "again.request.json"), read(d, "m.request.json"));
    // A request and learning options together are refused; so is a field the request type
    // does not have.
    run_bad(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--request",
            "m.request.json",
            "--nodes",
            "5",
            "--out",
            "x.json",
        ],
        d,
        "cannot be used with",
    );
    std::fs::write(d.join("bad.json"), r#"{"learner": "psom", "nodez": 3}"#).unwrap();
    run_bad(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--request",
            "bad.json",
            "--out",
            "x.json",
        ],
        d,
        "unknown field `nodez`",
    );
}

#[test]
fn local_psom_is_chosen_saved_and_evaluated_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run_ok(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--learner",
            "local-psom",
            "--nodes",
            "6",
            "--window",
            "4",
            "--blocks",
            "2,2",
            "--out",
            "local.json",
        ],
        d,
    );
    let model = read(d, "local.json");
    assert!(model.contains(r#""kind": "local-psom""#), "{model:.300}");
    assert!(model.contains(r#""window": 4"#));
    let eval = run_ok(
        &[
            "eval",
            "--preset",
            "paper-arm-4",
            "--model",
            "local.json",
            "--test",
            "200",
        ],
        d,
    );
    // 6 nodes per joint over the paper arm's ranges, cubic pieces: sub-millimetre.
    assert!(f(&eval["error"]["position_mean_mm"]) < 1.0, "{eval}");
    run_bad(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--learner",
            "psom",
            "--window",
            "4",
            "--out",
            "x.json",
        ],
        d,
        "--window means nothing to psom; it is for local-psom",
    );
}

#[test]
fn calibration_is_chosen_by_name_and_recovers_the_nominal_robot() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let learned = run_ok(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--learner",
            "calib",
            "--samples",
            "40",
            "--out",
            "calib.json",
        ],
        d,
    );
    assert_eq!(learned["blocks"], serde_json::json!([4]));
    let model = read(d, "calib.json");
    assert!(model.contains(r#""kind": "calib""#), "{model:.300}");
    let eval = run_ok(
        &[
            "eval",
            "--preset",
            "paper-arm-4",
            "--model",
            "calib.json",
            "--test",
            "200",
        ],
        d,
    );
    // The simulated arm is its nominal chain: calibration finds it to rounding.
    assert!(f(&eval["error"]["position_max_mm"]) < 1e-6, "{eval}");
    run_bad(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--learner",
            "calib",
            "--chains",
            "2",
            "--out",
            "x.json",
        ],
        d,
        "calib learns the whole chain as one block",
    );
    run_bad(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--learner",
            "calib",
            "--nodes",
            "3",
            "--out",
            "x.json",
        ],
        d,
        "--nodes means nothing to calib",
    );
}
