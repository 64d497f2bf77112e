//! End-to-end tests of `kinedec learn --noise` and `--samples`: least squares from noisy
//! movements beats one movement per node when measured (by `kinedec eval`) against the true
//! robot; noise-free least squares with the exact basis is exact; runs are reproducible; bad
//! values exit with status 2 and one `kinedec: error:` line.

use crate::common;

use common::{run_bad, run_ok};
use std::path::Path;

use serde_json::Value;

fn learn(dir: &Path, extra: &[&str], out: &str) -> Value {
    let mut args = vec![
        "learn",
        "--preset",
        "paper-arm-8",
        "--blocks",
        "4,4",
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    run_ok(&args, dir)
}

fn eval_mm(dir: &Path, model: &str) -> f64 {
    let e = run_ok(
        &[
            "eval",
            "--preset",
            "paper-arm-8",
            "--model",
            model,
            "--test",
            "300",
        ],
        dir,
    );
    e["error"]["position_mean_mm"].as_f64().unwrap()
}

#[test]
fn least_squares_from_noisy_movements_beats_one_per_node() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let noise = ["--noise", "0.001,0.001", "--seed", "3"];
    let mut one = vec!["--learner", "psom", "--nodes", "4"];
    one.extend_from_slice(&noise);
    let a = learn(d, &one, "one.json");
    assert_eq!(a["samples"], 513);
    assert_eq!(a["fit"], "one-per-node");
    assert_eq!(a["noise"]["position_sigma_m"], 0.001);
    let mut ls = one.clone();
    ls.extend_from_slice(&["--samples", "1024"]);
    let b = learn(d, &ls, "ls.json");
    assert_eq!(b["samples"], 2049);
    assert_eq!(b["fit"], "least-squares");
    let (ea, eb) = (eval_mm(d, "one.json"), eval_mm(d, "ls.json"));
    eprintln!("one per node {ea:.3} mm, least squares {eb:.3} mm");
    assert!(eb < 0.9 * ea, "one per node {ea} mm, least squares {eb} mm");
    // Same seed, same bytes.
    learn(d, &ls, "ls2.json");
    assert_eq!(
        std::fs::read(d.join("ls.json")).unwrap(),
        std::fs::read(d.join("ls2.json")).unwrap()
    );
}

#[test]
fn per_sample_prefix_lets_least_squares_average_all_the_noise() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = learn(
        d,
        &[
            "--learner",
            "psom-trig",
            "--noise",
            "0.001,0.001",
            "--samples",
            "1296",
            "--per-sample-prefix",
            "--seed",
            "1",
        ],
        "ps.json",
    );
    assert_eq!(m["samples"], 2592);
    // A single observation is off by 1.6 mm on average; the integration test measures about
    // 0.6 mm for this setup.
    let e = eval_mm(d, "ps.json");
    eprintln!("per-sample prefix, least squares: {e:.3} mm");
    assert!(e < 1.0, "{e} mm");
}

#[test]
fn noise_free_least_squares_with_the_exact_basis_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = learn(
        d,
        &["--learner", "psom-trig", "--samples", "324"],
        "exact.json",
    );
    assert_eq!(m["samples"], 649);
    assert!(m["noise"].is_null());
    // Measured 1.4e-8 mm (the 1e-12 relative ridge and rounding).
    assert!(eval_mm(d, "exact.json") < 1e-6);
}

#[test]
fn bad_noise_and_samples_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = [
        "learn",
        "--preset",
        "paper-arm-8",
        "--blocks",
        "4,4",
        "--out",
        "x.json",
    ];
    let bad = |extra: &[&str], needle: &str| {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        run_bad(&args, d, needle);
    };
    bad(&["--noise", "-0.001,0"], "position sigma (m) = -0.001");
    bad(&["--noise", "0.001,NaN"], "orientation sigma (rad) = NaN");
    bad(&["--noise", "0.001"], "give POS_M,ROT_RAD");
    bad(&["--noise", "a,b"], "invalid value 'a' for '--noise");
    bad(&["--samples", "-3"], "--samples");
    bad(&["--samples", "0"], "not a positive whole number");
    bad(
        &["--nodes", "4", "--samples", "100"],
        "block 1 has 256 nodes",
    );
    bad(&["--learner", "gmm", "--samples", "100"], "--gmm-samples");
    assert!(!d.join("x.json").exists());
}
