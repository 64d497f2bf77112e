//! End-to-end tests of `kinedec fk`: outputs parse and equal the library's FK; every kind of
//! bad input exits with status 2 and exactly one `kinedec: error:` line.

use std::path::PathBuf;

use assert_cmd::cargo::cargo_bin_cmd;
use kinedec_dh::{DhRobot, presets};
use kinedec_lie::Se3;

/// A temporary directory holding `robot.json` (the Stanford arm, with a prismatic joint)
/// and `q.json`.
struct Files {
    dir: tempfile::TempDir,
}

impl Files {
    fn new(joints: &str) -> Self {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("robot.json"),
            presets::stanford().to_json_string(),
        )
        .unwrap();
        std::fs::write(dir.path().join("q.json"), joints).unwrap();
        Files { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

/// Parses the command's stdout as a JSON array of 4×4 poses.
fn poses(stdout: &[u8]) -> Vec<Se3> {
    let rows: Vec<[[f64; 4]; 4]> = serde_json::from_slice(stdout).unwrap();
    rows.iter().map(|r| Se3::from_rows(r).unwrap()).collect()
}

const STANFORD_Q: &str =
    "[[0.1, 0.2, 0.5, 0.3, 0.4, 0.5],\n [0, 0, 0.31, 0, 0, 0],\n [-1, 1.2, 1.0, 2, -1.5, 0]]";

fn stanford_qs() -> Vec<Vec<f64>> {
    serde_json::from_str(STANFORD_Q).unwrap()
}

fn assert_matches_library(robot: &DhRobot, qs: &[Vec<f64>], stdout: &[u8]) {
    let got = poses(stdout);
    assert_eq!(got.len(), qs.len());
    for (q, pose) in qs.iter().zip(&got) {
        // Output numbers are shortest round-trip decimals: bit-exact.
        assert_eq!(*pose, robot.fk(q).unwrap());
    }
}

#[test]
fn robot_file_and_joints_file() {
    let f = Files::new(STANFORD_Q);
    let out = cargo_bin_cmd!("kinedec")
        .args(["fk", "--robot"])
        .arg(f.path("robot.json"))
        .arg("--joints")
        .arg(f.path("q.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stderr.is_empty());
    assert_matches_library(&presets::stanford(), &stanford_qs(), &out.stdout);
}

#[test]
fn joints_from_stdin_when_omitted_or_dash() {
    let f = Files::new(STANFORD_Q);
    for extra in [&[][..], &["--joints", "-"][..]] {
        let out = cargo_bin_cmd!("kinedec")
            .args(["fk", "--robot"])
            .arg(f.path("robot.json"))
            .args(extra)
            .write_stdin(STANFORD_Q)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_matches_library(&presets::stanford(), &stanford_qs(), &out.stdout);
    }
}

#[test]
fn presets_empty_input_and_no_limits() {
    let out = cargo_bin_cmd!("kinedec")
        .args(["fk", "--preset", "paper-arm-8"])
        .write_stdin("[[0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.75]]")
        .output()
        .unwrap();
    assert!(out.status.success());
    let arm = presets::paper_arm(8).unwrap();
    assert_matches_library(
        &arm,
        &[vec![0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.75]],
        &out.stdout,
    );

    let out = cargo_bin_cmd!("kinedec")
        .args(["fk", "--preset", "ur5"])
        .write_stdin("[]")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(poses(&out.stdout).is_empty());

    let out = cargo_bin_cmd!("kinedec")
        .args(["fk", "--preset", "paper-arm-2", "--no-limits"])
        .write_stdin("[[3.0, -2.0]]")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_matches_library(
        &presets::paper_arm(2).unwrap(),
        &[vec![3.0, -2.0]],
        &out.stdout,
    );
}

/// Runs `kinedec` with `args` and `stdin`; asserts status 2, empty stdout, and one stderr line
/// starting `kinedec: error: ` and containing `needle`.
fn check_bad(args: &[&str], stdin: &str, needle: &str) {
    let out = cargo_bin_cmd!("kinedec")
        .args(args)
        .write_stdin(stdin)
        .output()
        .unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "args {args:?}: stderr {stderr}");
    assert!(out.stdout.is_empty(), "args {args:?}: stdout not empty");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "args {args:?}: stderr is not one line:\n{stderr}"
    );
    assert!(lines[0].starts_with("kinedec: error: "), "{}", lines[0]);
    assert!(
        lines[0].contains(needle),
        "{:?} does not contain {needle:?}",
        lines[0]
    );
    assert!(!stderr.contains("panicked") && !stderr.contains("backtrace"));
}

#[test]
fn bad_joint_vectors_exit_2_with_one_line_naming_vector_and_joint() {
    let preset = ["fk", "--preset", "paper-arm-3"];
    let cases = [
        (
            "[[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0.1, 1.2]]",
            "<stdin>: joints[3][2] = 1.2 is outside its limits [-0.7853981633974483, 0.7853981633974483]",
        ),
        (
            "[[0, 0, 0], [0, 0]]",
            "joints[1] has 2 entries, the robot `paper-arm-3` has 3 joints",
        ),
        ("[[0, null, 0]]", "joints[0][1] is null"),
        (
            "[[0, \"x\", 0]]",
            "joints[0][1]: expected a number, got a string",
        ),
        ("[0, 0, 0]", "joints[0]: expected a joint vector"),
        ("{\"q\": []}", "expected an array of joint vectors"),
        ("[[0, 0,\n 0]", "<stdin>: invalid JSON at line 2, column 3"),
        ("", "<stdin>: invalid JSON at line 1"),
        ("[[1e999, 0, 0]]", "invalid JSON"),
    ];
    for (stdin, needle) in cases {
        check_bad(&preset, stdin, needle);
    }
}

#[test]
fn bad_files_and_robots_exit_2_with_one_line() {
    let f = Files::new("[[0, 0, 0]]");
    let robot = f.path("robot.json");
    let robot = robot.to_str().unwrap();
    let missing = f.path("missing.json");
    let missing = missing.to_str().unwrap();
    check_bad(&["fk", "--robot", missing], "[]", "cannot read");
    check_bad(
        &["fk", "--robot", robot, "--joints", missing],
        "",
        "cannot read",
    );
    let bad_limits = f.write(
        "limits.json",
        r#"{"convention": "standard", "joints": [{"type": "revolute"}, {"type": "revolute", "limits": [1.0, 0.5]}]}"#,
    );
    check_bad(
        &["fk", "--robot", bad_limits.to_str().unwrap()],
        "[]",
        "limits.json: joints[1].limits: lower 1.0 > upper 0.5",
    );
    let null_a = f.write(
        "null.json",
        r#"{"convention": "standard", "joints": [{"type": "revolute", "a": null}]}"#,
    );
    check_bad(
        &["fk", "--robot", null_a.to_str().unwrap()],
        "[]",
        "null.json: joints[0].a: invalid type: null, expected a finite number",
    );
    let malformed = f.write(
        "malformed.json",
        "{\"convention\": \"standard\",\n\"joints\": [}",
    );
    check_bad(
        &["fk", "--robot", malformed.to_str().unwrap()],
        "[]",
        "malformed.json: invalid JSON at line 2, column 12",
    );
    let unknown = f.write(
        "unknown.json",
        r#"{"convention": "craig", "joints": [{"type": "revolute"}]}"#,
    );
    check_bad(
        &["fk", "--robot", unknown.to_str().unwrap()],
        "[]",
        "convention: unknown variant `craig`",
    );
    check_bad(
        &["fk", "--robot", robot],
        "[[0, 0, 0]]",
        "joints[0] has 3 entries",
    );
    // The Stanford arm's prismatic joint has limits [0.3048, 1.27] m.
    check_bad(
        &["fk", "--robot", robot],
        "[[0, 0, 0.1, 0, 0, 0]]",
        "joints[0][2] = 0.1 is outside",
    );
    // A duplicate key is an error, not "the last one wins".
    let duplicate = f.write(
        "duplicate.json",
        r#"{"convention": "standard", "joints": [{"type": "revolute", "a": 0.1, "a": 0.2}]}"#,
    );
    check_bad(
        &["fk", "--robot", duplicate.to_str().unwrap()],
        "[]",
        "duplicate.json: joints[0]: duplicate field `a`",
    );
    check_bad(&["fk", "--preset", "r2d2"], "[]", "unknown preset `r2d2`");
}

#[test]
fn usage_errors_exit_2_with_one_line() {
    check_bad(&["fk"], "", "--robot");
    check_bad(&["fk", "--bogus"], "", "(see `kinedec fk --help`)");
    check_bad(
        &["fk", "--robot", "a.json", "--preset", "ur5"],
        "",
        "cannot be used with",
    );
    check_bad(&["fly"], "", "unrecognized subcommand");
}

#[test]
fn help_is_helpful() {
    let out = cargo_bin_cmd!("kinedec").arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("fk") && text.contains("end-effector"),
        "{text}"
    );
    let out = cargo_bin_cmd!("kinedec")
        .args(["fk", "--help"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "--robot",
        "--preset",
        "--joints",
        "--no-limits",
        "stdin",
        "status 2",
        "Examples",
    ] {
        assert!(text.contains(needle), "fk --help lacks {needle}:\n{text}");
    }
}

#[test]
fn every_committed_preset_file_gives_the_presets_poses() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../dh/presets");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_str().unwrap().to_owned();
        let robot = presets::by_name(&name).unwrap();
        // The midpoint of the limits and a point near the lower limits.
        let qs: Vec<Vec<f64>> = [0.5, 0.1]
            .iter()
            .map(|&t| {
                robot
                    .limits()
                    .iter()
                    .map(|&(lo, hi)| lo + t * (hi - lo))
                    .collect()
            })
            .collect();
        let out = cargo_bin_cmd!("kinedec")
            .args(["fk", "--robot"])
            .arg(&path)
            .write_stdin(serde_json::to_string(&qs).unwrap())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_matches_library(&robot, &qs, &out.stdout);
        seen += 1;
    }
    assert!(seen >= presets::NAMES.len());
}
