//! End-to-end tests of `kinedec learn`, `eval`, `ik` and `adapt`: an exact learner gives a
//! zero-error model, IK reaches the target on the true robot, adaptation learns a longer tool;
//! bad input exits with status 2 and exactly one `kinedec: error:` line.

use crate::common;

use common::{run_bad, run_ok, write};

use kinedec_dh::presets;
use kinedec_lie::{Se3, Vector3};
use serde_json::Value;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn learn_eval_ik_adapt_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let arm = presets::paper_arm(5).unwrap();
    write(d, "arm.json", &arm.to_json_string());
    let longer = arm
        .with_tool(&Se3::from_translation(Vector3::new(0.4, 0.0, 0.0)))
        .unwrap();
    write(d, "longer.json", &longer.to_json_string());

    let learned = run_ok(
        &[
            "learn",
            "--robot",
            "arm.json",
            "--learner",
            "psom-trig",
            "--chains",
            "2",
            "--out",
            "m.json",
        ],
        d,
    );
    // 3³ + 3² nodes; the reference movement and block 2's middle node are block 1's middle node.
    assert_eq!(learned["samples"], 27 + 9 - 1);
    assert_eq!(learned["blocks"], serde_json::json!([3, 2]));

    let eval = run_ok(
        &[
            "eval", "--robot", "arm.json", "--model", "m.json", "--test", "200",
        ],
        d,
    );
    assert_eq!(eval["samples"], 35);
    assert_eq!(eval["error"]["count"], 200);
    assert!(f(&eval["error"]["position_max_mm"]) < 1e-6, "{eval}");

    let q = [0.2, -0.3, 0.4, 0.1, -0.5];
    let target = arm.fk(&q).unwrap();
    write(
        d,
        "t.json",
        &serde_json::to_string(&vec![target.to_rows()]).unwrap(),
    );
    let ik = run_ok(
        &[
            "ik", "--model", "m.json", "--target", "t.json", "--robot", "arm.json",
        ],
        d,
    );
    assert_eq!(ik[0]["converged"], true, "{ik}");
    assert!(f(&ik[0]["true_position_error_mm"]) < 1e-3, "{ik}");
    // A single 4×4 pose is accepted too.
    write(
        d,
        "t1.json",
        &serde_json::to_string(&target.to_rows()).unwrap(),
    );
    let ik = run_ok(&["ik", "--model", "m.json", "--target", "t1.json"], d);
    assert_eq!(ik.as_array().unwrap().len(), 1);

    let adapted = run_ok(
        &[
            "adapt",
            "--robot",
            "longer.json",
            "--model",
            "m.json",
            "--samples",
            "600",
            "--only",
            "2",
            "--rates",
            "1",
            "--test",
            "200",
            "--out",
            "a.json",
        ],
        d,
    );
    assert_eq!(adapted["samples"], 600);
    assert_eq!(adapted["total_samples"], 635);
    let before = f(&adapted["before"]["position_mean_mm"]);
    let after = f(&adapted["after"]["position_mean_mm"]);
    assert!((before - 400.0).abs() < 1e-6, "{before}");
    assert!(after < 1.0, "{after}");
    assert_eq!(adapted["curve"].as_array().unwrap().len(), 10);
    let eval = run_ok(
        &[
            "eval",
            "--robot",
            "longer.json",
            "--model",
            "a.json",
            "--test",
            "200",
        ],
        d,
    );
    assert!(f(&eval["error"]["position_mean_mm"]) < 1.0);
    assert_eq!(eval["samples"], 635);
}

#[test]
fn bad_input_is_one_line_and_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let arm = presets::paper_arm(5).unwrap();
    write(d, "arm.json", &arm.to_json_string());
    run_ok(
        &[
            "learn", "--robot", "arm.json", "--nodes", "3", "--out", "m.json",
        ],
        d,
    );
    run_bad(
        &[
            "learn",
            "--robot",
            "arm.json",
            "--learner",
            "foo",
            "--out",
            "x.json",
        ],
        d,
        "unknown \"foo\"",
    );
    run_bad(
        &[
            "learn",
            "--robot",
            "arm.json",
            "--reference",
            "0,0,1,0,0",
            "--out",
            "x.json",
        ],
        d,
        "reference: joint 3 = 1 is outside its range",
    );
    run_bad(
        &[
            "learn", "--robot", "arm.json", "--blocks", "3,3", "--out", "x.json",
        ],
        d,
        "cover 6 joints",
    );
    run_bad(
        &[
            "learn", "--robot", "arm.json", "--nodes", "3,3", "--out", "x.json",
        ],
        d,
        "--nodes: 2 entries",
    );
    run_bad(
        &[
            "adapt", "--robot", "arm.json", "--model", "m.json", "--rates", "0.6,0.6", "--out",
            "x.json",
        ],
        d,
        "overshoot",
    );
    run_bad(
        &[
            "adapt", "--robot", "arm.json", "--model", "m.json", "--only", "3", "--out", "x.json",
        ],
        d,
        "block 3 does not exist",
    );
    let model = std::fs::read_to_string(d.join("m.json")).unwrap();
    write(
        d,
        "v9.json",
        &model.replacen("\"version\": 2", "\"version\": 9", 1),
    );
    run_bad(
        &["eval", "--robot", "arm.json", "--model", "v9.json"],
        d,
        "version 9",
    );
    run_bad(
        &["eval", "--robot", "arm.json", "--model", "missing.json"],
        d,
        "missing.json",
    );
    run_bad(
        &["eval", "--preset", "paper-arm-8", "--model", "m.json"],
        d,
        "the model has 5 joints",
    );
    write(d, "t.json", "[[1, 2]]");
    run_bad(
        &["ik", "--model", "m.json", "--target", "t.json"],
        d,
        "t.json",
    );
    run_ok(
        &[
            "learn",
            "--robot",
            "arm.json",
            "--learner",
            "gmm:3",
            "--nodes",
            "2",
            "--out",
            "g.json",
        ],
        d,
    );
    run_bad(
        &[
            "adapt",
            "--robot",
            "arm.json",
            "--model",
            "g.json",
            "--samples",
            "3",
            "--out",
            "x.json",
        ],
        d,
        "does not support online updates",
    );
}

#[test]
fn list_and_enum_options_parse_and_bad_values_name_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let arm = presets::paper_arm(5).unwrap();
    write(d, "arm.json", &arm.to_json_string());
    let learn = |extra: &[&str]| {
        let mut args = vec!["learn", "--robot", "arm.json", "--out", "m.json"];
        args.extend_from_slice(extra);
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let ok = |extra: &[&str]| {
        let args = learn(extra);
        run_ok(&args.iter().map(String::as_str).collect::<Vec<_>>(), d)
    };
    let bad = |extra: &[&str], needle: &str| {
        let args = learn(extra);
        run_bad(
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
            d,
            needle,
        );
    };
    // Lists: one value per joint, negative values, one value for all joints; enums by name.
    let m = ok(&[
        "--learner",
        "psom-trig",
        "--nodes",
        "3,3,3,3,3",
        "--blocks",
        "2,3",
        "--reference",
        "-0.1,0,0.1,0,-0.2",
        "--ranges",
        "-0.7:0.7,-0.7:0.7,-0.5:0.5,-0.7:0.7,-0.7:0.7",
        "--projection",
        "polar",
    ]);
    assert_eq!(m["blocks"], serde_json::json!([2, 3]));
    assert_eq!(m["learner"], "psom-trig");
    assert_eq!(
        m["reference"],
        serde_json::json!([-0.1, 0.0, 0.1, 0.0, -0.2])
    );
    let m = ok(&["--learner", "gmm:4", "--nodes", "2"]);
    assert_eq!(m["learner"], "gmm:4");
    let eval = run_ok(
        &[
            "eval", "--robot", "arm.json", "--model", "m.json", "--test", "50",
        ],
        d,
    );
    assert_eq!(eval["error"]["count"], 50);

    bad(
        &["--projection", "qr"],
        "possible values: gram-schmidt, polar, none",
    );
    bad(&["--learner", "psom:3"], "only gmm takes a component count");
    bad(
        &["--learner", "gmm:0"],
        "the component count \"0\" is not a positive number",
    );
    bad(&["--nodes", "3,x"], "invalid value 'x' for '--nodes");
    bad(&["--blocks", "2,-3"], "--blocks");
    bad(&["--ranges", "-1:1,0.5"], "\"0.5\" is not LO:HI");
    bad(
        &["--ranges", "-1:one"],
        "\"one\" in \"-1:one\" is not a number",
    );
    bad(
        &["--reference", "0,0,zero,0,0"],
        "invalid value 'zero' for '--reference",
    );
    bad(
        &["--gmm-samples", "10"],
        "--gmm-samples is for gmm learners",
    );
    run_bad(
        &[
            "adapt", "--robot", "arm.json", "--model", "m.json", "--rates", "0.5,half", "--out",
            "x.json",
        ],
        d,
        "invalid value 'half' for '--rates",
    );
    run_bad(
        &[
            "adapt", "--robot", "arm.json", "--model", "m.json", "--only", "one", "--out", "x.json",
        ],
        d,
        "invalid value 'one' for '--only",
    );
    assert!(!d.join("x.json").exists());
}
