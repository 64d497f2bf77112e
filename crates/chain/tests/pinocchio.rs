//! FK of the repository's URDF files and of hostile test URDFs against an independent URDF
//! implementation: poses computed by Pinocchio (`tests/data/pinocchio_fk.py` wrote
//! `tests/data/pinocchio_fk.json`; the test needs no Python).
//!
//! Cases cover vendor frame layouts (Panda, UR5e, iiwa 14, Gen3, Stanford arm), gripper
//! branches, fixed joints inside the chain, continuous joints beyond ±π, prismatic joints,
//! negative, slanted and non-unit axes, rpy origins, a missing axis and origin, a floating
//! joint above the base, and base links that are not the root.

use crate::common;

use common::{position_error, repo_root, rotation_error};
use kinedec_chain::SerialChain;
use kinedec_lie::Se3;
use serde::Deserialize;

#[derive(Deserialize)]
struct Reference {
    generator: String,
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    file: String,
    base: String,
    tip: String,
    joints: Vec<String>,
    samples: Vec<Sample>,
}

#[derive(Deserialize)]
struct Sample {
    q: Vec<f64>,
    pose: [[f64; 4]; 4],
}

fn reference() -> Reference {
    let path = repo_root().join("crates/chain/tests/data/pinocchio_fk.json");
    let text = std::fs::read_to_string(&path).expect("reference file");
    serde_json::from_str(&text).expect("reference JSON")
}

#[test]
fn chain_fk_agrees_with_pinocchio_to_1e_9() {
    let reference = reference();
    assert!(reference.generator.starts_with("pinocchio"));
    assert!(reference.cases.len() >= 14);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for case in &reference.cases {
        let label = format!("{} {} → {}", case.file, case.base, case.tip);
        let chain = SerialChain::from_urdf_file(
            repo_root().join(&case.file),
            Some(&case.base),
            Some(&case.tip),
        )
        .unwrap_or_else(|e| panic!("{label}: {e}"));
        let names: Vec<&str> = chain.joints().iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, case.joints, "{label}: joint order");
        let mut qs = Vec::new();
        let mut expected = Vec::new();
        for s in &case.samples {
            let want = Se3::from_rows(&s.pose).expect("a rigid reference pose");
            let got = chain.fk(&s.q).unwrap_or_else(|e| panic!("{label}: {e}"));
            let (dp, dr) = (position_error(&got, &want), rotation_error(&got, &want));
            assert!(
                dp < 1e-9 && dr < 1e-9,
                "{label} at {:?}: {dp:e} m, {dr:e}",
                s.q
            );
            worst = worst.max(dp);
            checked += 1;
            qs.extend_from_slice(&s.q);
            expected.push(got);
        }
        // The batch kernel gives the same poses bit for bit.
        assert_eq!(
            chain.fk_many(&qs).expect("batch"),
            expected,
            "{label}: batch"
        );
    }
    assert!(checked >= 300, "{checked} poses");
    eprintln!("{checked} poses, worst position difference {worst:e} m");
}
