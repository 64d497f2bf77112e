//! End-to-end tests of the `kinedec-experiments` binary on tiny plans: byte-identical results
//! whatever the thread count, report regeneration from the result files, exit statuses.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use kinedec_experiments::config::{Experiment, ExperimentKind, Plan};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kinedec-experiments"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kinedec-exp-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// The quick plan cut down to a few cheap models per experiment.
fn tiny_plan() -> Plan {
    let mut plan = Plan::quick(99).expect("the quick plan is valid");
    for e in &mut plan.experiments {
        shrink(e);
    }
    plan
}

fn shrink(e: &mut Experiment) {
    match &mut e.kind {
        ExperimentKind::GridStudy(s) => {
            s.test_points = 60;
            s.single.retain(|g| g.size() <= 1296);
            s.decomposed.truncate(12);
            if let Some(h) = &mut s.hypothesis {
                h.min_rows = 1;
            }
            s.exact.truncate(1);
            for v in &mut s.variants {
                v.single.retain(|g| g.size() <= 1296);
                v.decomposed.truncate(1);
            }
            if let Some(ls) = &mut s.least_squares {
                ls.per_node = vec![4];
                ls.single.retain(|g| g.size() <= 256);
                ls.decomposed.truncate(1);
            }
        }
        ExperimentKind::Ik(s) => {
            s.robots.truncate(1);
            s.robots[0].models.truncate(1);
            s.targets = 6;
            s.test_points = 40;
            s.starts = 2;
            s.max_iterations = 60;
        }
        ExperimentKind::Online(s) => {
            s.samples = 100;
            s.seeds = 2;
            s.test_points = 40;
            s.only_rates = vec![0.5];
            s.single_rates = vec![0.5, 1.0];
        }
        ExperimentKind::Arms(s) => {
            s.arms.truncate(1);
            s.test_points = 40;
            for b in &mut s.bases {
                b.nodes.truncate(2);
            }
            s.max_samples = 1000;
        }
        ExperimentKind::NonRigid(s) => {
            s.arms.truncate(1);
            s.test_points = 40;
            s.calibration_poses.truncate(2);
            s.methods.truncate(2);
            for m in &mut s.methods {
                m.nodes.truncate(2);
            }
            s.max_samples = 1000;
        }
        ExperimentKind::Gmm(s) => {
            s.test_points = 50;
            s.validation_points = 30;
            s.single_grids.truncate(1);
            s.decomposed_grids.truncate(1);
            s.single_random = vec![128];
            s.decomposed_random = vec![32];
        }
        ExperimentKind::NoiseFloor(s) => {
            s.test_points = 40;
            s.samples = vec![400, 800];
            s.seeds = 1;
            s.levels.truncate(1);
            s.levels[0].methods = vec![2, 3];
            s.goal.samples = 800;
        }
        ExperimentKind::RealArm(s) => {
            use kinedec_experiments::config::ModelKind;
            s.curve = vec![60, 120];
            s.goals.small_samples = 60;
            s.models = vec![ModelKind::NominalFrames, ModelKind::LearnedNominalStart];
            s.curve_residuals = false;
            s.transfer.truncate(1);
            for t in &mut s.transfer {
                t.max_predicted = 40;
            }
        }
    }
}

fn run(plan_file: &Path, out: &Path, jobs: usize) -> Output {
    bin()
        .args(["run", "--plain", "--jobs", &jobs.to_string(), "--plan"])
        .arg(plan_file)
        .arg("--out")
        .arg(out)
        .output()
        .expect("harness runs")
}

fn result_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("out dir")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            (name.ends_with(".json") || name.ends_with(".csv")) && name != "manifest.json"
        })
        .map(|p| {
            let name = p
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("")
                .to_owned();
            (name, std::fs::read(&p).expect("readable"))
        })
        .collect();
    v.sort();
    v
}

#[test]
fn results_are_byte_identical_run_to_run_and_for_one_and_two_threads_and_report_regenerates() {
    let dir = temp_dir("det");
    let plan_file = dir.join("plan.json");
    std::fs::write(
        &plan_file,
        serde_json::to_string_pretty(&tiny_plan()).expect("plan serialises"),
    )
    .expect("plan written");
    let (a, b) = (dir.join("one"), dir.join("two"));
    let ra = run(&plan_file, &a, 1);
    assert!(
        ra.status.code() == Some(0),
        "1 thread: {:?}\n{}",
        ra.status,
        String::from_utf8_lossy(&ra.stderr)
    );
    let rb = run(&plan_file, &b, 2);
    assert_eq!(
        rb.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&rb.stderr)
    );
    // A second run with 2 threads: run to run, the same bytes too.
    let c = dir.join("again");
    let rc = run(&plan_file, &c, 2);
    assert_eq!(
        rc.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&rc.stderr)
    );
    assert_eq!(result_files(&b), result_files(&c), "two runs differ");
    let (fa, fb) = (result_files(&a), result_files(&b));
    let names: Vec<&str> = fa.iter().map(|(n, _)| n.as_str()).collect();
    for want in [
        "E1.json",
        "E1.csv",
        "E3.json",
        "E5.json",
        "T1.json",
        "T3.json",
        "T4.json",
        "T5.json",
        "T5.csv",
        "T6.json",
        "T6.csv",
        "summary.json",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    assert_eq!(fa.len(), fb.len());
    for ((na, ba), (nb, bb)) in fa.iter().zip(&fb) {
        assert_eq!(na, nb);
        assert!(ba == bb, "{na} differs between 1 and 2 threads");
    }
    // stdout carries the hypothesis table.
    let stdout = String::from_utf8_lossy(&ra.stdout);
    assert!(stdout.contains("mean ratio over"), "{stdout}");

    // The report is regenerated from the result files alone.
    let report = std::fs::read_to_string(a.join("REPORT.md")).expect("report");
    for f in [
        "REPORT.md",
        "summary.json",
        "E1_mean.svg",
        "E3_curves.svg",
        "T6_ur5e.svg",
    ] {
        std::fs::remove_file(a.join(f)).expect("generated file exists");
    }
    let rr = bin()
        .args(["report", "--out"])
        .arg(&a)
        .output()
        .expect("report runs");
    assert_eq!(
        rr.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&rr.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(a.join("REPORT.md")).expect("regenerated"),
        report
    );
    for f in ["E1_mean.svg", "E3_curves.svg", "T6_ur5e.svg"] {
        assert!(a.join(f).exists(), "{f} not regenerated");
    }
    // Every file was written atomically: no temporary file is left beside them.
    let leftovers: Vec<String> = std::fs::read_dir(&a)
        .expect("out dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    for section in [
        "Least squares from more movements than nodes",
        "No single map",
        "Exact trigonometric basis",
        "IK median mm",
        "other grid learners at equal samples",
        "samples for 1 mm",
        "(T6_ur5e.svg)",
    ] {
        assert!(report.contains(section), "REPORT.md lacks '{section}'");
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("summary.json")).expect("summary"))
            .expect("summary is JSON");
    let rows = summary["hypothesis"]["rows"].as_array().expect("rows");
    assert!(!rows.is_empty());
    for key in ["ns", "nd", "precision_mm", "ratio"] {
        assert!(rows[0].get(key).is_some(), "row lacks {key}");
    }
    assert!(summary["hypothesis"]["holds"].is_boolean());
    verdict_follows_the_numbers(&a);
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("manifest.json")).expect("manifest"))
            .expect("manifest is JSON");
    assert_eq!(manifest["seed"], 99);
    assert_eq!(manifest["threads"], 1);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A result file with other numbers gives another verdict sentence: the report computes it.
fn verdict_follows_the_numbers(dir: &Path) {
    let sentence = |report: &str| {
        report
            .lines()
            .find(|l| l.starts_with("The mean IK error on the true robot"))
            .map(str::to_owned)
            .expect("the IK section states the ratio")
    };
    let before = sentence(&std::fs::read_to_string(dir.join("REPORT.md")).expect("report"));
    let path = dir.join("T5.json");
    let mut t5: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).expect("T5.json")).expect("JSON");
    let point = &mut t5["result"]["ik"]["robots"][0]["points"][0];
    let model = point["model"]["position_mean_mm"]
        .as_f64()
        .expect("a number");
    point["true_robot"]["position_mean_mm"] = serde_json::json!(3.0 * model);
    std::fs::write(&path, serde_json::to_string_pretty(&t5).expect("JSON")).expect("written");
    let rr = bin()
        .args(["report", "--out"])
        .arg(dir)
        .output()
        .expect("report runs");
    assert_eq!(rr.status.code(), Some(0));
    let after = sentence(&std::fs::read_to_string(dir.join("REPORT.md")).expect("report"));
    assert_ne!(before, after);
    assert!(
        after.contains("3.0–3.0 times") && after.contains("above it"),
        "{after}"
    );
}

#[test]
fn a_users_plan_file_runs_and_is_checked_by_the_same_loader() {
    // A user's own study: one small grid study on a 4 DOF arm, written by hand.
    let text = r#"{
  "name": "mine",
  "seed": 5,
  "experiments": [
    {
      "id": "U1",
      "title": "my 4 DOF arm, 2+2",
      "kind": {
        "grid_study": {
          "robot": { "paper_arm": { "dof": 4 } },
          "basis": "equidistant",
          "test_points": 50,
          "single": ["3^4", "4^4"],
          "decomposed": [["3^2", "3^2"], ["4^2", "4^2"], ["5^2", "5^2"]],
          "hypothesis": null
        }
      }
    }
  ]
}"#;
    let dir = temp_dir("user");
    let plan_file = dir.join("my_plan.json");
    std::fs::write(&plan_file, text).expect("written");
    let plan = Plan::load(&plan_file).expect("the loader accepts it");
    assert_eq!((plan.name.as_str(), plan.seed), ("mine", 5));
    let checked = bin()
        .args(["plan", "--plan"])
        .arg(&plan_file)
        .output()
        .expect("runs");
    assert_eq!(checked.status.code(), Some(0));
    let printed: Plan = serde_json::from_slice(&checked.stdout).expect("a plan");
    assert_eq!(printed, plan);
    let out = run(&plan_file, &dir.join("out"), 1);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = std::fs::read_to_string(dir.join("out").join("REPORT.md")).expect("report");
    assert!(report.contains("## U1 — my 4 DOF arm, 2+2"), "{report}");
    assert!(report.contains("ln ns / ln(nd/2)"), "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_plan_file_gives_one_line_with_the_file_and_the_field() {
    let dir = temp_dir("badfield");
    let mut plan = tiny_plan().only(&["E3".into()]).expect("E3 exists");
    if let ExperimentKind::Online(s) = &mut plan.experiments[0].kind {
        s.rates = vec![0.5];
    }
    let plan_file = dir.join("plan.json");
    std::fs::write(&plan_file, serde_json::to_string(&plan).expect("json")).expect("written");
    for text in [
        serde_json::to_string(&plan).expect("json"),
        serde_json::to_string(&plan)
            .expect("json")
            .replace("\"rates\":[0.5]", "\"rates\":[0.5,\"fast\"]"),
    ] {
        std::fs::write(&plan_file, text).expect("written");
        let out = run(&plan_file, &dir.join("out"), 1);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{err}");
        assert!(
            lines[0].contains("plan.json: experiments[0].kind.online.rates"),
            "{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_hypothesis_exits_with_status_one() {
    // Only single grids below 1000 samples: no row counts, so the check cannot hold.
    let mut plan = tiny_plan().only(&["E1".into()]).expect("E1 exists");
    if let ExperimentKind::GridStudy(s) = &mut plan.experiments[0].kind {
        s.single.retain(|g| g.size() < 1000);
    }
    let dir = temp_dir("fail");
    let plan_file = dir.join("plan.json");
    std::fs::write(&plan_file, serde_json::to_string(&plan).expect("json")).expect("written");
    let out = run(&plan_file, &dir.join("out"), 1);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAILS"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_exits_with_status_two_and_one_line() {
    let out = bin()
        .args(["run", "--only", "E9", "--out"])
        .arg(temp_dir("bad"))
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown experiment 'E9'"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let dir = temp_dir("badplan");
    let plan_file = dir.join("plan.json");
    std::fs::write(&plan_file, "{\"name\": 3}").expect("written");
    let out = bin()
        .args(["run", "--plan"])
        .arg(&plan_file)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("plan.json"));
    let _ = std::fs::remove_dir_all(&dir);
}
