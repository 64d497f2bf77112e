//! The model file: every learner kind (PSOM, trigonometric PSOM, GMM, gauged) round-trips
//! exactly; a weight edited by hand is reported naming its block; newer versions, unknown
//! fields and missing checksums are refused; version 1 files (no checksums) still load.

use kinedec_core::{Blocks, Decomposed, LearnOptions, MODEL_VERSION, learn, seeded_rng};
use kinedec_dh::{SimulatedRobot, presets};
use kinedec_learners::{AnyModel, AnySpec, GmmSpec, PsomSpec};

fn learned(spec: AnySpec) -> Decomposed<AnyModel> {
    let mut robot = SimulatedRobot::new(presets::paper_arm(4).unwrap());
    let options = LearnOptions::new(Blocks::from_sizes(&[2, 2]).unwrap());
    learn(&mut robot, &[spec], &options, &mut seeded_rng(3)).unwrap()
}

fn all_kinds() -> Vec<(&'static str, Decomposed<AnyModel>)> {
    let psom = learned(AnySpec::from(PsomSpec::equidistant(3)));
    let gauged = psom
        .clone()
        .with_reference(&[0.1, -0.2, 0.3, 0.0])
        .unwrap()
        .map_models(AnyModel::from)
        .unwrap();
    vec![
        ("psom", psom),
        ("trig", learned(AnySpec::from(PsomSpec::trigonometric(3)))),
        ("gmm", learned(AnySpec::from(GmmSpec::random(3, 150)))),
        ("gauged", gauged),
    ]
}

#[test]
fn every_learner_kind_round_trips_exactly() {
    let q = [0.3, -0.4, 0.5, -0.6];
    for (kind, model) in all_kinds() {
        let json = model.to_json().unwrap();
        assert!(json.contains("\"checksums\""), "{kind}");
        assert!(
            json.contains(&format!("\"version\": {MODEL_VERSION}")),
            "{kind}"
        );
        let back =
            Decomposed::<AnyModel>::from_json(&json).unwrap_or_else(|e| panic!("{kind}: {e}"));
        assert_eq!(back.to_json().unwrap(), json, "{kind}");
        let (a, b) = (model.predict(&q).unwrap(), back.predict(&q).unwrap());
        assert_eq!(a.to_vec12(), b.to_vec12(), "{kind}");
    }
}

/// `json` with the first digit 1–8 after the last occurrence of `key` incremented.
fn tamper_after_last(json: &str, key: &str) -> String {
    let start = json.rfind(key).unwrap();
    let at = start
        + json[start..]
            .find(|c: char| ('1'..='8').contains(&c))
            .unwrap();
    let digit = json.as_bytes()[at] + 1;
    format!("{}{}{}", &json[..at], digit as char, &json[at + 1..])
}

#[test]
fn an_edited_weight_is_reported_naming_its_block() {
    for (kind, model) in all_kinds() {
        let json = model.to_json().unwrap();
        let key = if kind == "gmm" {
            "\"means\""
        } else {
            "\"weights\""
        };
        let edited = tamper_after_last(&json, key);
        assert_ne!(edited, json);
        let e = Decomposed::<AnyModel>::from_json(&edited)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("invalid model: block 2: its weights hash to fnv1a64:"),
            "{kind}: {e}"
        );
        assert!(
            e.contains("edited by hand or damaged in transit"),
            "{kind}: {e}"
        );
    }
}

/// `json` without its `checksums` entry.
fn without_checksums(json: &str) -> String {
    let start = json.find("  \"checksums\": [").unwrap();
    let end = start + json[start..].find("],\n").unwrap() + 3;
    format!("{}{}", &json[..start], &json[end..])
}

#[test]
fn versions_unknown_fields_and_missing_checksums() {
    let model = learned(AnySpec::from(PsomSpec::equidistant(3)));
    let json = model.to_json().unwrap();
    let version = format!("\"version\": {MODEL_VERSION}");
    // A newer version is refused for its version, even with fields this build does not know.
    let newer = json.replacen(&version, "\"version\": 3", 1).replacen(
        '{',
        "{\n  \"provenance\": \"future\",",
        1,
    );
    let e = Decomposed::<AnyModel>::from_json(&newer)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "invalid model: written by a newer kinedec: format version 3, this build reads ≤ 2"
    );
    // Unknown top-level fields are refused.
    let unknown = json.replacen('{', "{\n  \"colour\": \"red\",", 1);
    let e = Decomposed::<AnyModel>::from_json(&unknown)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `colour`"), "{e}");
    assert!(!e.contains("invalid model: invalid model"), "{e}");
    // A version 2 file without checksums was damaged; a version 1 file has none and loads.
    let bare = without_checksums(&json);
    let e = Decomposed::<AnyModel>::from_json(&bare)
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs a checksum per block"), "{e}");
    let old = bare.replacen(&version, "\"version\": 1", 1);
    let loaded = Decomposed::<AnyModel>::from_json(&old).unwrap();
    assert_eq!(
        loaded.to_json().unwrap(),
        json,
        "a version 1 file is saved as version 2"
    );
    // Wrong number of checksums.
    let one = json.replacen("\"fnv1a64:", "\"x\",\n    \"fnv1a64:", 1);
    let e = Decomposed::<AnyModel>::from_json(&one)
        .unwrap_err()
        .to_string();
    assert!(e.contains("3 checksums for 2 sub-models"), "{e}");
}
