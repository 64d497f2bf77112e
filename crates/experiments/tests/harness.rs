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
    let mut plan = Plan::quick(99);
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
            if let Some(ls) = &mut s.least_squares {
                ls.per_node = vec![4];
                ls.single.retain(|g| g.size() <= 256);
                ls.decomposed.truncate(1);
            }
        }
        ExperimentKind::Ik(s) => {
            s.decomposed.truncate(1);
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
        ExperimentKind::Gmm(s) => {
            s.test_points = 50;
            s.validation_points = 30;
            s.single_grids.truncate(1);
            s.decomposed_grids.truncate(1);
            s.single_random = vec![128];
            s.decomposed_random = vec![32];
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
fn results_are_byte_identical_for_one_and_two_threads_and_report_regenerates() {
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
    for f in ["REPORT.md", "summary.json", "E1_mean.svg", "E3_curves.svg"] {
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
    assert!(a.join("E1_mean.svg").exists() && a.join("E3_curves.svg").exists());
    for section in [
        "Least squares from more movements than nodes",
        "No single map",
        "Exact trigonometric basis",
        "IK mean mm",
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
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("manifest.json")).expect("manifest"))
            .expect("manifest is JSON");
    assert_eq!(manifest["seed"], 99);
    assert_eq!(manifest["threads"], 1);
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
