//! The noise floor's headline (docs/THEORY.md §11): the `kinedec learn` argument list that
//! `summary.json` of `cargo xtask reproduce --quick` carries under `noise_floor` reproduces the
//! claimed mean error when run and measured with `kinedec eval`; and `--refine`'s bad values
//! exit with status 2 and one line.

use crate::common;

use common::{run_bad, run_ok};
use kinedec_experiments::config::{Builtin, ExperimentKind, Plan};
use kinedec_experiments::noise_study;

/// `kinedec eval`'s test set differs from the harness's (both uniform, 2000 and 500
/// configurations): the two means of the same model agree to a few per cent; 10 % allowed.
const TOLERANCE: f64 = 0.10;

#[test]
fn the_summary_command_reproduces_the_claimed_error() {
    let plan = Plan::builtin(Builtin::Quick).unwrap();
    let (id, study) = plan
        .experiments
        .iter()
        .find_map(|e| match &e.kind {
            ExperimentKind::NoiseFloor(s) => Some((e.id.clone(), s.clone())),
            _ => None,
        })
        .expect("the quick plan has a noise-floor study");
    // What the report copies into summary.json's noise_floor.
    let claim = noise_study::goal(&id, &study, plan.seed).unwrap();
    let args: Vec<&str> = claim.command.iter().map(String::as_str).collect();
    assert_eq!(&args[..2], ["kinedec", "learn"]);
    for pair in [["--preset", "paper-arm-8"], ["--noise", "0.001,0.0017453"]] {
        assert!(
            args.windows(2).any(|w| w == pair),
            "{args:?} lacks {pair:?}"
        );
    }
    let out = args.iter().position(|&a| a == "--out").expect("--out");
    let model = args[out + 1];

    let dir = tempfile::tempdir().unwrap();
    let learned = run_ok(&args[1..], dir.path());
    assert_eq!(learned["samples"].as_u64(), Some(claim.samples as u64));
    assert!(claim.samples <= 5000);
    let e = run_ok(
        &[
            "eval",
            "--preset",
            "paper-arm-8",
            "--model",
            model,
            "--test",
            "2000",
            "--seed",
            "7",
        ],
        dir.path(),
    );
    let mean = e["error"]["position_mean_mm"].as_f64().unwrap();
    assert!(
        (mean - claim.mean_mm).abs() <= TOLERANCE * claim.mean_mm,
        "eval {mean} mm, claimed {} mm",
        claim.mean_mm
    );
    assert!(mean < 0.2, "the goal: below 0.2 mm, measured {mean} mm");
}

#[test]
fn bad_refine_values_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "learn",
        "--preset",
        "paper-arm-8",
        "--learner",
        "psom-trig",
        "--chains",
        "8",
        "--out",
        "m.json",
    ];
    let bad = |extra: &[&str], needle: &str| {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        run_bad(&args, dir.path(), needle);
    };
    bad(&["--refine", "0"], "not a sweep count");
    bad(&["--refine", "-1"], "not a sweep count");
    bad(&["--refine", "2", "--refine-weight", "0"], "not a weight");
    bad(&["--refine", "2", "--refine-weight", "inf"], "not a weight");
    bad(&["--refine-weight", "0.5"], "--refine");
    bad(
        &["--reference-observations", "0"],
        "not an observation count",
    );
    bad(
        &["--reference-observations", "4", "--per-sample-prefix"],
        "cannot be used with",
    );
    let mut gmm = base.to_vec();
    gmm[4] = "gmm:2";
    gmm.extend_from_slice(&["--gmm-samples", "20", "--refine", "2"]);
    run_bad(&gmm, dir.path(), "--refine is for PSOM learners");
}

#[test]
fn refine_lowers_the_error_from_the_same_movements() {
    let dir = tempfile::tempdir().unwrap();
    let learn = |extra: &[&str], out: &str| {
        let mut args = vec![
            "learn",
            "--preset",
            "paper-arm-8",
            "--learner",
            "psom-trig",
            "--chains",
            "8",
            "--samples",
            "200",
            "--per-sample-prefix",
            "--noise",
            "0.001,0.0017453",
            "--seed",
            "3",
            "--out",
            out,
        ];
        args.extend_from_slice(extra);
        run_ok(&args, dir.path())
    };
    let plain = learn(&[], "plain.json");
    let refined = learn(
        &["--refine", "3", "--refine-weight", "0.573"],
        "refined.json",
    );
    assert_eq!(plain["samples"], refined["samples"]);
    assert_eq!(refined["refine"]["sweeps"].as_u64(), Some(3));
    let mean = |m: &str| {
        run_ok(
            &[
                "eval",
                "--preset",
                "paper-arm-8",
                "--model",
                m,
                "--test",
                "500",
            ],
            dir.path(),
        )["error"]["position_mean_mm"]
            .as_f64()
            .unwrap()
    };
    let (p, r) = (mean("plain.json"), mean("refined.json"));
    // Measured 0.6 mm block-wise against 0.3 mm refined (1600 movements).
    assert!(r < 0.75 * p, "block-wise {p} mm, refined {r} mm");
}
