//! Ready-made robots: the paper's uniform arms and well-known industrial and research arms
//! with their published DH tables.
//!
//! All real-arm parameters are in metres and radians, as published (sources in each
//! function's documentation); their values were cross-checked against Peter Corke's Robotics
//! Toolbox for Python (see `crates/dh/tests/presets.rs`). The JSON files under
//! `crates/dh/presets/` hold the same robots in the docs/THEORY.md §10 format, and a test keeps them
//! equal to the functions here.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use kinedec_lie::Se3;

use crate::{Convention, DhError, DhRobot, Joint};

const DEG: f64 = PI / 180.0;
const INCH: f64 = 0.0254;

/// The fixed-name presets accepted by [`by_name`], besides `paper-arm-N` and
/// `paper-gmm-arm-N`.
pub const NAMES: &[&str] = &[
    "puma560",
    "puma560-akb",
    "ur5",
    "ur10",
    "stanford",
    "panda",
    "kr5",
    "irb140",
];

/// The most joints [`paper_arm`] and [`paper_gmm_arm`] build (and `by_name` accepts in
/// `paper-arm-N`): far beyond any arm the method is meant for, small enough to allocate.
pub const MAX_UNIFORM_JOINTS: usize = 1000;

fn uniform_arm(name: String, n: usize, a: f64, limit: f64) -> Result<DhRobot, DhError> {
    if n > MAX_UNIFORM_JOINTS {
        // Checked before allocating: `paper-arm-44444488` is an 18-byte name (found by the
        // robot_json fuzz target, fuzz/regressions/robot_json/).
        return Err(DhError::InvalidParameter {
            name: "joints",
            value: n as f64,
            reason: "a paper-arm-N or paper-gmm-arm-N preset has at most 1000 joints",
        });
    }
    let joint = Joint::revolute(a, FRAC_PI_2, 0.0).with_limits(-limit, limit);
    DhRobot::new(
        name,
        Convention::Standard,
        vec![joint; n],
        Se3::identity(),
        Se3::identity(),
    )
}

/// The paper's robot (§V): `n` identical standard-DH segments with `α = 90°`,
/// `a = 200 mm`, `d = 0`, joints limited to `[−45°, 45°]` (arm length `n · 200 mm`).
/// Named `paper-arm-N`. `n = 0` is an error (an empty chain).
///
/// ```
/// let arm = kinedec_dh::presets::paper_arm(8)?;
/// assert_eq!(arm.dof(), 8);
/// // Stretched out, the arm reaches 8 × 0.2 m along x.
/// let pose = arm.fk(&[0.0; 8])?;
/// assert!((pose.translation().x - 1.6).abs() < 1e-12);
/// # Ok::<(), kinedec_dh::DhError>(())
/// ```
pub fn paper_arm(n: usize) -> Result<DhRobot, DhError> {
    uniform_arm(format!("paper-arm-{n}"), n, 0.2, FRAC_PI_4)
}

/// The paper's GMM robot (§V-C): as [`paper_arm`] with `a = 100 mm` and joints in
/// `[−22.5°, 22.5°]`. Named `paper-gmm-arm-N`.
pub fn paper_gmm_arm(n: usize) -> Result<DhRobot, DhError> {
    uniform_arm(format!("paper-gmm-arm-{n}"), n, 0.1, FRAC_PI_4 / 2.0)
}

/// Builds a fixed preset; its parameters are constants checked by the tests.
fn fixed(name: &str, convention: Convention, joints: Vec<Joint>, base: Se3, tool: Se3) -> DhRobot {
    match DhRobot::new(name, convention, joints, base, tool) {
        Ok(robot) => robot,
        Err(e) => unreachable!("preset {name} is invalid: {e}"),
    }
}

/// Revolute joint `(a, α, d)` with limits in degrees.
fn rev(a: f64, alpha: f64, d: f64, lo_deg: f64, hi_deg: f64) -> Joint {
    Joint::revolute(a, alpha, d).with_limits(lo_deg * DEG, hi_deg * DEG)
}

/// Unimation PUMA 560, standard DH, as in Corke's Robotics Toolbox (`Puma560`, after Corke &
/// Armstrong-Hélouvry, "A search for consensus among model parameters reported for the
/// PUMA 560 robot", ICRA 1994), with the 26.45 in shoulder height as `d1`.
pub fn puma560() -> DhRobot {
    fixed(
        "puma560",
        Convention::Standard,
        vec![
            rev(0.0, FRAC_PI_2, 26.45 * INCH, -160.0, 160.0),
            rev(0.4318, 0.0, 0.0, -45.0, 225.0),
            rev(0.0203, -FRAC_PI_2, 0.15005, -225.0, 45.0),
            rev(0.0, FRAC_PI_2, 0.4318, -110.0, 170.0),
            rev(0.0, -FRAC_PI_2, 0.0, -100.0, 100.0),
            rev(0.0, 0.0, 0.0, -266.0, 266.0),
        ],
        Se3::identity(),
        Se3::identity(),
    )
}

/// PUMA 560 in Craig's **modified** DH, with the parameters measured by Armstrong, Khatib &
/// Burdick, "The explicit dynamic model and inertial parameters of the PUMA 560 arm"
/// (ICRA 1986), as in Corke's toolbox (`mdl_puma560akb`). Each joint holds Craig's
/// `a_{i−1}`, `α_{i−1}`.
pub fn puma560_akb() -> DhRobot {
    fixed(
        "puma560-akb",
        Convention::Modified,
        vec![
            rev(0.0, 0.0, 0.0, -160.0, 160.0),
            rev(0.0, -FRAC_PI_2, 0.2435, -45.0, 225.0),
            rev(0.4318, 0.0, -0.0934, -225.0, 45.0),
            rev(-0.0203, FRAC_PI_2, 0.4331, -110.0, 170.0),
            rev(0.0, -FRAC_PI_2, 0.0, -100.0, 100.0),
            rev(0.0, FRAC_PI_2, 0.0, -266.0, 266.0),
        ],
        Se3::identity(),
        Se3::identity(),
    )
}

/// A Universal Robots 6-joint arm in standard DH with joint ranges ±360°.
fn universal_robot(name: &str, a: [f64; 6], d: [f64; 6]) -> DhRobot {
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    fixed(
        name,
        Convention::Standard,
        (0..6)
            .map(|i| rev(a[i], alpha[i], d[i], -360.0, 360.0))
            .collect(),
        Se3::identity(),
        Se3::identity(),
    )
}

/// Universal Robots UR5 (CB3), standard DH from Universal Robots' published table
/// ("DH parameters for calculations of kinematics and dynamics"): `d1 = 89.159 mm`,
/// `a2 = −425 mm`, `a3 = −392.25 mm`, `d4 = 109.15 mm`, `d5 = 94.65 mm`, `d6 = 82.3 mm`.
pub fn ur5() -> DhRobot {
    universal_robot(
        "ur5",
        [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0],
        [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823],
    )
}

/// Universal Robots UR10 (CB3), standard DH from Universal Robots' published table.
pub fn ur10() -> DhRobot {
    universal_robot(
        "ur10",
        [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0],
        [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922],
    )
}

/// The Stanford arm (Scheinman 1969), standard DH with a **prismatic** third joint
/// (`θ3 = −90°`, stroke 12–50 in), as in Corke's Robotics Toolbox for Python (`Stanford`;
/// wrist centre at the flange, `d6 = 0`).
pub fn stanford() -> DhRobot {
    fixed(
        "stanford",
        Convention::Standard,
        vec![
            rev(0.0, -FRAC_PI_2, 0.412, -170.0, 170.0),
            rev(0.0, FRAC_PI_2, 0.154, -170.0, 170.0),
            Joint::prismatic(0.0203, 0.0, -FRAC_PI_2).with_limits(12.0 * INCH, 50.0 * INCH),
            rev(0.0, -FRAC_PI_2, 0.0, -170.0, 170.0),
            rev(0.0, FRAC_PI_2, 0.0, -90.0, 90.0),
            rev(0.0, 0.0, 0.0, -170.0, 170.0),
        ],
        Se3::identity(),
        Se3::identity(),
    )
}

/// Franka Emika Panda, 7 joints, **modified** DH from Franka's published table (joints and
/// flange; the flange's `d = 107 mm` sits on joint 7 as in Corke's toolbox), with Franka's
/// joint limits. No gripper.
pub fn panda() -> DhRobot {
    let j = |a: f64, alpha: f64, d: f64, lo: f64, hi: f64| {
        Joint::revolute(a, alpha, d).with_limits(lo, hi)
    };
    fixed(
        "panda",
        Convention::Modified,
        vec![
            j(0.0, 0.0, 0.333, -2.8973, 2.8973),
            j(0.0, -FRAC_PI_2, 0.0, -1.7628, 1.7628),
            j(0.0, FRAC_PI_2, 0.316, -2.8973, 2.8973),
            j(0.0825, FRAC_PI_2, 0.0, -3.0718, -0.0698),
            j(-0.0825, -FRAC_PI_2, 0.384, -2.8973, 2.8973),
            j(0.0, FRAC_PI_2, 0.0, -0.0175, 3.7525),
            j(0.088, FRAC_PI_2, 0.107, -2.8973, 2.8973),
        ],
        Se3::identity(),
        Se3::identity(),
    )
}

/// KUKA KR5 (sixx R650 family), standard DH as in Corke's toolbox (`KR5`), including its
/// 115 mm tool along z as `d6` (negative `d`, `α6 = 180°`).
pub fn kr5() -> DhRobot {
    fixed(
        "kr5",
        Convention::Standard,
        vec![
            rev(0.18, -FRAC_PI_2, 0.4, -155.0, 155.0),
            rev(0.6, 0.0, 0.0, -180.0, 65.0),
            rev(0.12, FRAC_PI_2, 0.0, -15.0, 158.0),
            rev(0.0, -FRAC_PI_2, -0.62, -350.0, 350.0),
            rev(0.0, FRAC_PI_2, 0.0, -130.0, 130.0),
            rev(0.0, PI, -0.115, -350.0, 350.0),
        ],
        Se3::identity(),
        Se3::identity(),
    )
}

/// ABB IRB 140, standard DH as in Corke's toolbox (`IRB140`, values from ARTE).
pub fn irb140() -> DhRobot {
    fixed(
        "irb140",
        Convention::Standard,
        vec![
            rev(0.070, -FRAC_PI_2, 0.352, -180.0, 180.0),
            rev(0.360, 0.0, 0.0, -100.0, 100.0),
            rev(0.0, -FRAC_PI_2, 0.0, -220.0, 60.0),
            rev(0.0, FRAC_PI_2, 0.380, -200.0, 200.0),
            rev(0.0, -FRAC_PI_2, 0.0, -120.0, 120.0),
            rev(0.0, 0.0, 0.065, -400.0, 400.0),
        ],
        Se3::identity(),
        Se3::identity(),
    )
}

/// A planar arm in the x–y plane with revolute joints of the given link lengths and no
/// limits (handy for hand-checkable examples).
pub fn planar(link_lengths: &[f64]) -> Result<DhRobot, DhError> {
    DhRobot::new(
        format!("planar-{}r", link_lengths.len()),
        Convention::Standard,
        link_lengths
            .iter()
            .map(|&a| Joint::revolute(a, 0.0, 0.0))
            .collect(),
        Se3::identity(),
        Se3::identity(),
    )
}

/// A preset by name: one of [`NAMES`], or `paper-arm-N` / `paper-gmm-arm-N` for `N ≥ 1`
/// joints. Case and `_`/`-` are not significant.
///
/// ```
/// let ur5 = kinedec_dh::presets::by_name("UR5")?;
/// assert_eq!(ur5.dof(), 6);
/// assert_eq!(kinedec_dh::presets::by_name("paper_arm_12")?.dof(), 12);
/// assert!(kinedec_dh::presets::by_name("r2d2").is_err());
/// # Ok::<(), kinedec_dh::DhError>(())
/// ```
pub fn by_name(name: &str) -> Result<DhRobot, DhError> {
    let key = name.trim().to_ascii_lowercase().replace('_', "-");
    let unknown = || DhError::UnknownPreset {
        name: name.to_owned(),
        known: format!("paper-arm-N, paper-gmm-arm-N, {}", NAMES.join(", ")),
    };
    let parse_n = |rest: &str| rest.parse::<usize>().ok().filter(|&n| n >= 1);
    if let Some(rest) = key.strip_prefix("paper-gmm-arm-") {
        return parse_n(rest).map_or_else(|| Err(unknown()), paper_gmm_arm);
    }
    if let Some(rest) = key.strip_prefix("paper-arm-") {
        return parse_n(rest).map_or_else(|| Err(unknown()), paper_arm);
    }
    Ok(match key.as_str() {
        "puma560" => puma560(),
        "puma560-akb" => puma560_akb(),
        "ur5" => ur5(),
        "ur10" => ur10(),
        "stanford" => stanford(),
        "panda" => panda(),
        "kr5" => kr5(),
        "irb140" => irb140(),
        _ => return Err(unknown()),
    })
}
