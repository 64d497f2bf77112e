//! `kinedec observations`: the ipa UR10 table through its example mapping into JSON lines that
//! `--observations` reads as the same poses, positions-only tables to plain CSV, bad rows by
//! line or skipped on request, and outputs that are refused (the input, a wrong extension).

use std::path::{Path, PathBuf};

use kinedec_driver::Observations;
use kinedec_driver::campaign::{Campaign, Mapping, Measurement, ReadOptions};

use crate::common::{run_bad, run_ok, write};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

#[test]
fn the_ipa_table_becomes_record_lines_and_plain_csv_in_si_units() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let table = repo("data/ipa-robot-accuracy/Series_D/measurements_iso_cubes.csv");
    let mapping = repo("examples/campaigns/ipa-ur10.json");
    let (table, mapping) = (table.to_str().unwrap(), mapping.to_str().unwrap());
    let out = run_ok(
        &[
            "observations",
            table,
            "--mapping",
            mapping,
            "--out",
            "d.jsonl",
        ],
        d,
    );
    assert_eq!(out["rows"], 632);
    assert_eq!(out["skipped_rows"], 0);
    assert_eq!(out["dof"], 6);
    assert_eq!(out["positions_only"], false);
    assert_eq!(out["read"]["separator"], ";");
    assert_eq!(out["read"]["decimal"], ",");
    assert_eq!(out["read"]["units"]["position"], "mm");
    assert_eq!(out["read"]["rotation"]["axes"], "XYZ");
    assert_eq!(out["read"]["rotation"]["frame"], "intrinsic");
    assert_eq!(out["standard_deviations"], true);
    assert_eq!(out["standard_deviations_written"], false);
    // The record lines hold exactly what the reader read.
    let read = Campaign::load(
        table,
        &Mapping::load(mapping).unwrap(),
        ReadOptions::default(),
    )
    .unwrap();
    let jsonl = Observations::load(d.join("d.jsonl")).unwrap();
    assert_eq!(jsonl.len(), 632);
    for (o, r) in jsonl.rows().iter().zip(&read.rows) {
        let Measurement::Pose(p) = &r.measurement else {
            panic!()
        };
        assert_eq!((&o.joints, &o.pose), (&r.joints, p));
    }
    // Plain CSV: the same rows (the rotation through a quaternion, within 1e-15), with the
    // standard deviations, and read by `Observations` too.
    let out = run_ok(
        &[
            "observations",
            table,
            "--mapping",
            mapping,
            "--out",
            "d.csv",
        ],
        d,
    );
    assert_eq!(out["standard_deviations_written"], true);
    let csv = Campaign::load(d.join("d.csv"), &Mapping::plain(), ReadOptions::default()).unwrap();
    for (c, r) in csv.rows.iter().zip(&read.rows) {
        let (Measurement::Pose(a), Measurement::Pose(b)) = (&c.measurement, &r.measurement) else {
            panic!()
        };
        assert_eq!((&c.joints, a.translation()), (&r.joints, b.translation()));
        assert!(a.rotation_angle(b) < 1e-15);
        assert_eq!(
            c.sigmas.as_ref().unwrap().position,
            r.sigmas.as_ref().unwrap().position
        );
    }
    assert_eq!(Observations::load(d.join("d.csv")).unwrap().len(), 632);
}

#[test]
fn positions_only_bad_rows_and_refused_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(
        d,
        "lab.csv",
        "t;a;b;px;py;pz\nx;10;0;1000;0;0\nx;;0;1;2;3\nx;20;0;5;6;oops\nx;30;1;2000;0;0\n",
    );
    write(
        d,
        "lab.json",
        r#"{"joints":["a","b"],"position":["px","py","pz"],"rotation":{"kind":"none"},
            "units":{"joints":"deg","position":"mm"},"ignore":["t"]}"#,
    );
    let args = [
        "observations",
        "lab.csv",
        "--mapping",
        "lab.json",
        "--out",
        "p.csv",
    ];
    run_bad(&args, d, "2 rows of lab.csv cannot be read");
    run_bad(
        &args,
        d,
        "lab.csv:3: column a is empty; lab.csv:4: column pz = \"oops\" is not a number",
    );
    assert!(!d.join("p.csv").exists());
    let mut skipping = args.to_vec();
    skipping.push("--skip-invalid-rows");
    let out = run_ok(&skipping, d);
    assert_eq!(out["rows"], 2);
    assert_eq!(out["positions_only"], true);
    assert_eq!(out["skipped"][0]["line"], 3);
    assert_eq!(out["skipped"][1]["line"], 4);
    let text = std::fs::read_to_string(d.join("p.csv")).unwrap();
    let r = std::f64::consts::PI / 180.0;
    assert_eq!(
        text,
        format!(
            "q1,q2,x,y,z\n{},0,1,0,0\n{},{},2,0,0\n",
            10.0 * r,
            30.0 * r,
            r
        )
    );
    // Positions have no record-line form; the input is never overwritten.
    skipping[5] = "p.jsonl";
    run_bad(
        &skipping,
        d,
        "positions only, and record lines carry poses: write --out FILE.csv",
    );
    skipping[5] = "lab.csv";
    run_bad(&skipping, d, "--out lab.csv is the table being read");
    skipping[5] = "./lab.json";
    run_bad(&skipping, d, "the file name must end in .jsonl");
    run_bad(
        &[
            "observations",
            "p.csv",
            "--mapping",
            "missing.json",
            "--out",
            "q.csv",
        ],
        d,
        "missing.json: cannot open the mapping",
    );
    write(
        d,
        "typo.json",
        r#"{"joints":["a"],"positon":["x","y","z"]}"#,
    );
    run_bad(
        &[
            "observations",
            "p.csv",
            "--mapping",
            "typo.json",
            "--out",
            "q.csv",
        ],
        d,
        "unknown field `positon`",
    );
}
