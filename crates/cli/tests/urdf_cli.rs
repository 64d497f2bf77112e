//! `--urdf FILE [--base LINK] [--tip LINK]` on the command line: `fk` equals the chain's FK,
//! `kinedec chain` prints the extracted chain, a model learned from a URDF evaluates against
//! it, and every kind of bad file exits 2 with one line naming the joint or link.

use crate::common;

use assert_cmd::cargo::cargo_bin_cmd;
use common::{run_bad, run_ok};
use kinedec_chain::SerialChain;
use serde_json::Value;

const UR5E: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5e.urdf");
const PANDA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/panda.urdf");

/// A valid two-joint arm with a branch (`finger`); the error tests break one thing each.
const GOOD: &str = r#"<robot name="arm">
  <link name="base"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="tool0"/>
  <link name="finger"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/> <child link="upper"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/> <child link="fore"/>
    <origin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="fore"/> <child link="tool0"/>
    <origin xyz="0.3 0 0"/>
  </joint>
  <joint name="grip" type="prismatic">
    <parent link="upper"/> <child link="finger"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/>
  </joint>
</robot>"#;

#[test]
fn fk_on_a_urdf_equals_the_chain_fk() {
    let chain = SerialChain::from_urdf_file(PANDA, None, Some("panda_hand_tcp")).unwrap();
    let limits = chain.limits();
    // Joint vectors spread over the limits, deterministically.
    let qs: Vec<Vec<f64>> = (0..5)
        .map(|k| {
            limits
                .iter()
                .enumerate()
                .map(|(j, &(lo, hi))| lo + (hi - lo) * (((k * 7 + j * 3) % 11) as f64 / 10.0))
                .collect()
        })
        .collect();
    let input = serde_json::to_string(&qs).unwrap();
    let out = cargo_bin_cmd!("kinedec")
        .args(["fk", "--urdf", PANDA, "--tip", "panda_hand_tcp"])
        .write_stdin(input)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let poses: Vec<[[f64; 4]; 4]> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(poses.len(), qs.len());
    for (q, printed) in qs.iter().zip(&poses) {
        let expected = chain.fk(q).unwrap().to_rows();
        for (r, e) in printed.iter().zip(&expected) {
            for (x, y) in r.iter().zip(e) {
                assert!((x - y).abs() < 1e-12, "{q:?}: {x} vs {y}");
            }
        }
    }
    // A base link that is not the root, the tip named: the pose of tool0 in base's frame.
    let out = cargo_bin_cmd!("kinedec")
        .args([
            "fk",
            "--urdf",
            UR5E,
            "--base",
            "base_link",
            "--tip",
            "tool0",
        ])
        .write_stdin("[[0, 0, 0, 0, 0, 0]]")
        .output()
        .unwrap();
    assert!(out.status.success());
    let poses: Vec<[[f64; 4]; 4]> = serde_json::from_slice(&out.stdout).unwrap();
    let ur5e = SerialChain::from_urdf_file(UR5E, Some("base_link"), Some("tool0")).unwrap();
    let expected = ur5e.fk(&[0.0; 6]).unwrap().to_rows();
    for (r, e) in poses[0].iter().zip(&expected) {
        for (x, y) in r.iter().zip(e) {
            assert!((x - y).abs() < 1e-12);
        }
    }
    // Bad input: one line, status 2.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("q.json"), "[[0, 0, 0]]").unwrap();
    run_bad(
        &["fk", "--urdf", UR5E, "--tip", "tool0", "--joints", "q.json"],
        dir.path(),
        "joints[0] has 3 entries",
    );
    run_bad(
        &[
            "fk", "--urdf", UR5E, "--preset", "ur5", "--joints", "q.json",
        ],
        dir.path(),
        "cannot be used with",
    );
    run_bad(
        &[
            "fk", "--preset", "ur5", "--tip", "tool0", "--joints", "q.json",
        ],
        dir.path(),
        "--urdf",
    );
}

#[test]
fn chain_prints_the_extracted_chain() {
    let dir = tempfile::tempdir().unwrap();
    let chain = run_ok(
        &[
            "chain",
            "--urdf",
            UR5E,
            "--base",
            "base_link",
            "--tip",
            "tool0",
        ],
        dir.path(),
    );
    let joints = chain["joints"].as_array().unwrap();
    let names: Vec<&str> = joints.iter().map(|j| j["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    assert!(joints.iter().all(|j| j["type"] == "revolute"));
    // The same chain the library extracts, field for field.
    let lib = SerialChain::from_urdf_file(UR5E, Some("base_link"), Some("tool0")).unwrap();
    let expected: Value = serde_json::from_str(&lib.to_json_string()).unwrap();
    assert_eq!(chain, expected);
    // The branch off the chain is not part of it.
    std::fs::write(dir.path().join("arm.urdf"), GOOD).unwrap();
    let chain = run_ok(
        &["chain", "--urdf", "arm.urdf", "--tip", "tool0"],
        dir.path(),
    );
    let joints = chain["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 2);
    assert_eq!(joints[1]["limits"], serde_json::json!([-2.0, 2.0]));
}

#[test]
fn a_model_learned_from_a_urdf_evaluates_against_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let chain = ["--urdf", UR5E, "--base", "base_link", "--tip", "tool0"];
    let ranges = "-1:1,-1:1,-1:1,-1:1,-1:1,-1:1";
    let mut learn = vec!["learn"];
    learn.extend(chain);
    learn.extend([
        "--learner",
        "psom-trig",
        "--chains",
        "3",
        "--ranges",
        ranges,
        "--out",
        "m.json",
    ]);
    let learned = run_ok(&learn, d);
    assert!(learned["samples"].as_u64().unwrap() < 40);
    let mut eval = vec!["eval"];
    eval.extend(chain);
    eval.extend(["--model", "m.json", "--test", "200"]);
    let stats = run_ok(&eval, d);
    // psom-trig with 3 nodes is exact on revolute joints: the error is rounding.
    assert!(stats["error"]["position_max_mm"].as_f64().unwrap() < 1e-6);
    assert!(stats["error"]["orientation_max_deg"].as_f64().unwrap() < 1e-6);
    // IK on the model, checked on the true URDF robot: a pose the robot reaches is solved.
    let q = [0.1, 0.2, 0.3, 0.1, 0.2, 0.3];
    let ur5e = SerialChain::from_urdf_file(UR5E, Some("base_link"), Some("tool0")).unwrap();
    let target = ur5e.fk(&q).unwrap().to_rows();
    std::fs::write(d.join("t.json"), serde_json::to_string(&target).unwrap()).unwrap();
    let mut ik = vec!["ik"];
    ik.extend(chain);
    ik.extend(["--model", "m.json", "--target", "t.json"]);
    let solved = run_ok(&ik, d);
    assert_eq!(solved[0]["converged"], true);
    assert!(solved[0]["true_position_error_mm"].as_f64().unwrap() < 1e-3);
}

#[test]
fn every_kind_of_bad_urdf_exits_2_with_one_line_naming_the_joint_or_link() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: &[(&str, &str, &str)] = &[
        ("<child link=\"fore\"/>", "<child link=\"fore\">", "line"),
        (
            "<child link=\"fore\"/>",
            "<child link=\"forearm\"/>",
            "forearm",
        ),
        ("<child link=\"finger\"/>", "<child link=\"fore\"/>", "fore"),
        ("<link name=\"finger\"/>", "<link name=\"upper\"/>", "upper"),
        (
            "type=\"revolute\">\n    <parent link=\"upper\"/>",
            "type=\"hinge\">\n    <parent link=\"upper\"/>",
            "elbow",
        ),
        (
            "type=\"revolute\">\n    <parent link=\"upper\"/>",
            "type=\"floating\">\n    <parent link=\"upper\"/>",
            "elbow",
        ),
        (
            "<limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"1\"/>",
            "<limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"1\"/><mimic joint=\"shoulder\"/>",
            "elbow",
        ),
        (
            "<limit lower=\"-2\" upper=\"2\" effort=\"1\" velocity=\"1\"/>",
            "",
            "elbow",
        ),
        ("xyz=\"0.4 0 0\"", "xyz=\"0.4 0 zero\"", "elbow"),
        (
            "<origin xyz=\"0.4 0 0\" rpy=\"1.5707963267948966 0 0\"/>\n    <axis xyz=\"0 0 1\"/>",
            "<origin xyz=\"0.4 0 0\" rpy=\"1.5707963267948966 0 0\"/>\n    <axis xyz=\"0 0 0\"/>",
            "elbow",
        ),
    ];
    for (from, to, needle) in cases {
        assert!(GOOD.contains(from), "{from}");
        std::fs::write(d.join("bad.urdf"), GOOD.replacen(from, to, 1)).unwrap();
        for sub in ["fk", "chain"] {
            let mut args = vec![
                sub, "--urdf", "bad.urdf", "--base", "base", "--tip", "tool0",
            ];
            if sub == "fk" {
                args.extend(["--joints", "bad.urdf"]);
            }
            run_bad(&args, d, needle);
        }
    }
    // A tip that is not below the base, and an unknown link.
    std::fs::write(d.join("arm.urdf"), GOOD).unwrap();
    run_bad(
        &[
            "chain", "--urdf", "arm.urdf", "--base", "fore", "--tip", "finger",
        ],
        d,
        "finger",
    );
    run_bad(
        &["chain", "--urdf", "arm.urdf", "--tip", "gripper"],
        d,
        "gripper",
    );
    // Several leaves below the root: the error lists them.
    run_bad(&["chain", "--urdf", "arm.urdf"], d, "tool0");
    run_bad(&["chain", "--urdf", "missing.urdf"], d, "missing.urdf");
}

/// `kinedec fk --urdf` against an independent URDF implementation: the poses Pinocchio
/// computed for the chain crate's cross-check (`crates/chain/tests/data/pinocchio_fk.json`:
/// the published arms, gripper branches, fixed joints inside the chain, continuous and
/// prismatic joints, slanted and negative axes, rpy origins, base links that are not the
/// root), to 1e-9 m and 1e-9 in every rotation entry.
#[test]
fn fk_urdf_agrees_with_pinocchio_to_1e_9() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let text = std::fs::read_to_string(format!("{root}/crates/chain/tests/data/pinocchio_fk.json"))
        .unwrap();
    let reference: Value = serde_json::from_str(&text).unwrap();
    let cases = reference["cases"].as_array().unwrap();
    assert!(cases.len() >= 14);
    let mut worst: f64 = 0.0;
    for case in cases {
        let file = format!("{root}/{}", case["file"].as_str().unwrap());
        let (base, tip) = (
            case["base"].as_str().unwrap(),
            case["tip"].as_str().unwrap(),
        );
        let samples = case["samples"].as_array().unwrap();
        let qs: Vec<&Value> = samples.iter().map(|s| &s["q"]).collect();
        let out = cargo_bin_cmd!("kinedec")
            .args([
                "fk",
                "--urdf",
                &file,
                "--base",
                base,
                "--tip",
                tip,
                "--no-limits",
            ])
            .write_stdin(serde_json::to_string(&qs).unwrap())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{file} {base}->{tip}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let poses: Vec<[[f64; 4]; 4]> = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(poses.len(), samples.len());
        for (pose, sample) in poses.iter().zip(samples) {
            let expected: [[f64; 4]; 4] = serde_json::from_value(sample["pose"].clone()).unwrap();
            for (r, e) in pose.iter().zip(&expected) {
                for (x, y) in r.iter().zip(e) {
                    worst = worst.max((x - y).abs());
                }
            }
        }
    }
    assert!(worst < 1e-9, "largest entry difference {worst:e}");
}
