//! `kinedec learn --observations` on free observations (any joint configurations, joints over
//! more than a full turn) and `kinedec eval --observations` against measured positions or poses:
//! the plain CSV round trip on simulated arms with seeded measurement noise, the nominal start,
//! calibration and the hybrid, holdout / folds / learning curve, outliers by file line, the
//! ipa UR10 campaign through its mapping, and every refusal as one line with status 2.

use std::f64::consts::PI;
use std::path::Path;

use kinedec_dh::{DhRobot, presets};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::Value;

use crate::common::{run_bad, run_ok, write};

/// Standard deviation of the simulated tracker per axis (m).
const SIGMA: f64 = 1e-4;

/// A standard normal draw (Box–Muller), from the test's seeded stream.
fn gauss(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
}

/// `n` plain CSV rows of `arm` at joints uniform in `±span` (radians), positions only (or with
/// the rotation matrix), each position coordinate with Gaussian noise `SIGMA`.
fn csv(arm: &DhRobot, n: usize, span: f64, poses: bool, seed: u64) -> String {
    csv_held(arm, n, span, poses, seed, None)
}

/// As [`csv`], with joint `held.0` (from 0) always at `held.1`.
fn csv_held(
    arm: &DhRobot,
    n: usize,
    span: f64,
    poses: bool,
    seed: u64,
    held: Option<(usize, f64)>,
) -> String {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let dof = arm.dof();
    let mut head: Vec<String> = (1..=dof).map(|j| format!("q{j}")).collect();
    head.extend(["x", "y", "z"].map(String::from));
    if poses {
        head.extend((1..=3).flat_map(|i| (1..=3).map(move |j| format!("r{i}{j}"))));
    }
    let mut text = head.join(",") + "\n";
    for _ in 0..n {
        let mut q: Vec<f64> = (0..dof).map(|_| rng.random_range(-span..span)).collect();
        if let Some((j, v)) = held {
            q[j] = v;
        }
        let t = arm.fk(&q).unwrap();
        let p = t.translation();
        let mut row: Vec<f64> = q.clone();
        row.extend([0, 1, 2].map(|k| p[k] + SIGMA * gauss(&mut rng)));
        if poses {
            let r = t.rotation();
            row.extend((0..3).flat_map(|i| (0..3).map(move |j| r[(i, j)])));
        }
        let fields: Vec<String> = row.iter().map(|x| format!("{x:?}")).collect();
        text += &(fields.join(",") + "\n");
    }
    text
}

fn mm(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// Writes a 4-joint paper arm's train and test tables (positions only, joints over ±4 rad:
/// a span of 8 rad, more than a turn) into `d`.
fn four_joint_tables(d: &Path, poses: bool) -> DhRobot {
    let arm = presets::paper_arm(4).unwrap();
    write(d, "arm.json", &arm.to_json_string());
    write(d, "train.csv", &csv(&arm, 60, 4.0, poses, 1));
    write(d, "test.csv", &csv(&arm, 40, 4.0, poses, 2));
    arm
}

#[test]
fn plain_csv_positions_learn_and_eval_round_trip_without_a_nominal_model() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    four_joint_tables(d, false);
    let learned = run_ok(
        &["learn", "--observations", "train.csv", "--out", "m.json"],
        d,
    );
    // The default model for free observations is stated.
    assert_eq!(learned["model"]["learner"], "fourier", "{learned}");
    assert_eq!(learned["model"]["order"], 1);
    assert_eq!(learned["model"]["blocks"], serde_json::json!([1, 1, 1, 1]));
    assert_eq!(learned["start"]["from"], "data");
    assert_eq!(learned["measured"]["kind"], "positions");
    assert!(
        learned["undetermined"]
            .as_str()
            .unwrap()
            .contains("orientation")
    );
    // The noise is 0.1 mm per axis: a distance of about 0.16 mm; the fit must reach it.
    let train = mm(&learned["training"], "position_mean_mm");
    assert!(train < 0.2, "{learned}");
    let eval = run_ok(
        &["eval", "--observations", "test.csv", "--model", "m.json"],
        d,
    );
    let held = mm(&eval["error"], "position_mean_mm");
    assert!((0.08..0.3).contains(&held), "{eval}");
    // Positions only: never an orientation figure.
    assert!(
        eval["error"].get("orientation_mean_deg").is_none(),
        "{eval}"
    );
    assert_eq!(eval["test"], 40);
    // IK takes position targets for a positions-only model: measured training positions.
    let targets: Vec<Vec<f64>> = std::fs::read_to_string(d.join("train.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .take(3)
        .map(|l| l.split(',').skip(4).map(|x| x.parse().unwrap()).collect())
        .collect();
    write(d, "targets.json", &serde_json::to_string(&targets).unwrap());
    let ik = run_ok(
        &[
            "ik",
            "--model",
            "m.json",
            "--target",
            "targets.json",
            "--robot",
            "arm.json",
            "--starts",
            "32",
        ],
        d,
    );
    for entry in ik.as_array().unwrap() {
        assert!(mm(entry, "model_position_residual_mm") < 0.01, "{entry}");
        // The true arm at the solution: within the model's error of the target.
        assert!(mm(entry, "true_position_error_mm") < 1.0, "{entry}");
        assert!(entry.get("true_orientation_error_deg").is_none(), "{entry}");
    }
}

#[test]
fn poses_from_the_nominal_start_and_holdout_and_folds() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    four_joint_tables(d, true);
    let learned = run_ok(
        &[
            "learn",
            "--observations",
            "train.csv",
            "--robot",
            "arm.json",
            "--holdout",
            "0.25",
            "--folds",
            "3",
            "--out",
            "m.json",
        ],
        d,
    );
    assert_eq!(learned["start"]["from"], "nominal", "{learned}");
    assert_eq!(learned["holdout"]["test"], 15);
    assert_eq!(learned["samples"], 45);
    for part in ["training", "held_out"] {
        let e = mm(&learned[part], "position_mean_mm");
        assert!(e < 0.3, "{part}: {learned}");
        // The orientation is exact in the data: learned to far below a degree.
        assert!(
            mm(&learned[part], "orientation_mean_deg") < 0.05,
            "{learned}"
        );
    }
    let cv = &learned["cross_validation"];
    assert_eq!(cv["folds"].as_array().unwrap().len(), 3);
    assert!(mm(cv, "held_out_position_mean_mm") < 0.3, "{cv}");
    assert!(mm(cv, "held_out_position_mean_mm") >= mm(cv, "training_position_mean_mm") * 0.9);
    let eval = run_ok(
        &["eval", "--observations", "test.csv", "--model", "m.json"],
        d,
    );
    assert!(mm(&eval["error"], "orientation_mean_deg") < 0.05, "{eval}");
}

#[test]
fn learning_curve_json_and_svg_and_outliers_by_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let arm = presets::paper_arm(4).unwrap();
    // Line 11 of the file (the 10th row) moved 5 cm: far beyond 5 × the median residual.
    let text = csv(&arm, 60, 4.0, false, 3);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut f: Vec<f64> = lines[10].split(',').map(|x| x.parse().unwrap()).collect();
    f[4] += 0.05;
    lines[10] = f
        .iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",");
    write(d, "outlier.csv", &(lines.join("\n") + "\n"));
    let learned = run_ok(
        &["learn", "--observations", "outlier.csv", "--out", "o.json"],
        d,
    );
    let rows = learned["outliers"]["rows"].as_array().unwrap();
    let outlier_lines: Vec<i64> = rows.iter().map(|r| r["line"].as_i64().unwrap()).collect();
    // Least squares spreads a 5 cm error over its neighbours (60 rows, 81 identifiable
    // parameters), so a neighbour may cross the threshold too; the bad row is listed and is the
    // worst.
    assert!(outlier_lines.contains(&11), "{learned}");
    let worst = rows
        .iter()
        .max_by(|a, b| mm(a, "position_error_mm").total_cmp(&mm(b, "position_error_mm")))
        .unwrap();
    assert_eq!(worst["line"], 11, "{learned}");
    assert!(mm(worst, "position_error_mm") > 20.0, "{learned}");
    // The learning curve on the clean rows: held out a quarter, fitted on 40 and 45 poses.
    write(d, "train.csv", &text);
    let learned = run_ok(
        &[
            "learn",
            "--observations",
            "train.csv",
            "--learning-curve",
            "curve.svg",
            "--curve-sizes",
            "40,45",
            "--out",
            "m.json",
        ],
        d,
    );
    let curve = learned["learning_curve"]["points"].as_array().unwrap();
    assert_eq!(curve.len(), 2, "{learned}");
    for point in curve {
        assert!(mm(&point["held_out"], "position_mean_mm") < 0.3, "{point}");
    }
    assert_eq!(curve[0]["train"], 40);
    assert_eq!(curve[1]["train"], 45);
    let svg = std::fs::read_to_string(d.join("curve.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("training poses"),
        "{svg}"
    );
}

#[test]
fn calib_and_hybrid_on_the_ur10_from_positions() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let arm = presets::ur10();
    write(d, "train.csv", &csv(&arm, 70, 6.0, false, 5));
    write(d, "test.csv", &csv(&arm, 30, 6.0, false, 6));
    for learner in ["calib", "hybrid"] {
        let out = format!("{learner}.json");
        let learned = run_ok(
            &[
                "learn",
                "--observations",
                "train.csv",
                "--preset",
                "ur10",
                "--learner",
                learner,
                "--out",
                &out,
            ],
            d,
        );
        assert_eq!(learned["model"]["learner"], learner, "{learned}");
        let eval = run_ok(&["eval", "--observations", "test.csv", "--model", &out], d);
        let held = mm(&eval["error"], "position_mean_mm");
        assert!((0.08..0.35).contains(&held), "{learner}: {eval}");
    }
}

#[test]
fn ipa_ur10_campaign_through_its_mapping() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let source = root.join("data/ipa-robot-accuracy/Series_C/measurements_random_poses.csv");
    let mapping = root.join("examples/campaigns/ipa-ur10.json");
    let text = std::fs::read_to_string(&source).unwrap();
    // A quick subset: the header and the first 240 rows; rows whose index is 3 mod 4 are
    // the test set (the split of the study).
    let lines: Vec<&str> = text.lines().collect();
    let (mut train, mut test) = (vec![lines[0]], vec![lines[0]]);
    for (k, l) in lines[1..241].iter().enumerate() {
        let part = if k % 4 == 3 { &mut test } else { &mut train };
        part.push(l);
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "train.csv", &(train.join("\n") + "\n"));
    write(d, "test.csv", &(test.join("\n") + "\n"));
    let m = mapping.to_str().unwrap();
    let learned = run_ok(
        &[
            "learn",
            "--observations",
            "train.csv",
            "--mapping",
            m,
            "--positions-only",
            "--preset",
            "ur10",
            "--out",
            "m.json",
        ],
        d,
    );
    let eval = run_ok(
        &[
            "eval",
            "--observations",
            "test.csv",
            "--mapping",
            m,
            "--positions-only",
            "--model",
            "m.json",
        ],
        d,
    );
    let held = mm(&eval["error"], "position_mean_mm");
    assert!((0.3..0.9).contains(&held), "{learned} {eval}");
}

#[test]
fn refusals_name_the_numbers_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let arm = presets::paper_arm(4).unwrap();
    // Too few samples: 5 positions for 4 blocks of 3 basis functions.
    write(d, "few.csv", &csv(&arm, 5, 4.0, false, 7));
    run_bad(
        &["learn", "--observations", "few.csv", "--out", "m.json"],
        d,
        "5 samples",
    );
    // The same joints, positions 10 mm apart.
    let text = csv(&arm, 30, 4.0, false, 8);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut f: Vec<f64> = lines[1].split(',').map(|x| x.parse().unwrap()).collect();
    f[4] += 0.01;
    lines.push(
        f.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(","),
    );
    write(d, "dup.csv", &(lines.join("\n") + "\n"));
    run_bad(
        &["learn", "--observations", "dup.csv", "--out", "m.json"],
        d,
        "lines 2 and 32 have the same joints",
    );
    // Calibration needs a nominal robot.
    write(d, "ok.csv", &csv(&arm, 30, 4.0, false, 9));
    run_bad(
        &[
            "learn",
            "--observations",
            "ok.csv",
            "--learner",
            "calib",
            "--out",
            "m.json",
        ],
        d,
        "give it with --robot, --preset or --urdf",
    );
    // Free options on the planned path.
    run_bad(
        &[
            "learn",
            "--preset",
            "paper-arm-4",
            "--holdout",
            "0.2",
            "--out",
            "m.json",
        ],
        d,
        "--holdout is for free observations",
    );
    run_bad(
        &[
            "learn",
            "--observations",
            "ok.csv",
            "--holdout",
            "1.5",
            "--out",
            "m.json",
        ],
        d,
        "not a fraction",
    );
    // A joint that never moves is held constant and reported.
    let still = csv_held(&arm, 40, 4.0, false, 10, Some((3, 0.5)));
    write(d, "still.csv", &still);
    let out = assert_cmd::cargo::cargo_bin_cmd!("kinedec")
        .args(["learn", "--observations", "still.csv", "--out", "s.json"])
        .current_dir(d)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["held_joints"], serde_json::json!([4]), "{v}");
        assert!(stderr.contains("q4 never moves"), "{stderr}");
    } else {
        panic!("a held joint must not fail the fit: {stderr}");
    }
}

#[test]
fn a_free_fit_saves_its_request_and_the_request_replays_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    four_joint_tables(d, false);
    let first = run_ok(
        &[
            "learn",
            "--observations",
            "train.csv",
            "--holdout",
            "0.25",
            "--ridge",
            "1e-8",
            "--seed",
            "3",
            "--out",
            "m.json",
        ],
        d,
    );
    assert_eq!(first["request"], "m.request.json", "{first}");
    let request: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("m.request.json")).unwrap()).unwrap();
    // The default learner of free observations is written out, with the fit's options.
    assert_eq!(request["learner"], "fourier", "{request}");
    assert_eq!(request["holdout"], 0.25);
    assert_eq!(request["ridge"], 1e-8);
    assert_eq!(request["seed"], 3);
    let again = run_ok(
        &[
            "learn",
            "--observations",
            "train.csv",
            "--request",
            "m.request.json",
            "--out",
            "again.json",
        ],
        d,
    );
    assert_eq!(again["held_out"], first["held_out"]);
    assert_eq!(
        std::fs::read(d.join("again.json")).unwrap(),
        std::fs::read(d.join("m.json")).unwrap()
    );
    // A replayed request is held to the options' bounds.
    write(
        d,
        "bad.request.json",
        r#"{"learner": "fourier", "holdout": 1.5}"#,
    );
    run_bad(
        &[
            "learn",
            "--observations",
            "train.csv",
            "--request",
            "bad.request.json",
            "--out",
            "wrong.json",
        ],
        d,
        "not a fraction",
    );
}
