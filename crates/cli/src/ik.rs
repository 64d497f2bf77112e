//! `kinedec ik`: inverse kinematics on a saved model, optionally scored on the true robot.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use kinedec_core::{IkOptions, seeded_rng, solve_ik};
use kinedec_dh::DhRobot;
use kinedec_lie::Se3;
use serde_json::{Value, json};

use crate::common::{check_model_robot, load_model, print_json};
use crate::io;
use crate::source::ModelArgs;

/// One-line help of `kinedec ik`.
pub const ABOUT: &str = "Inverse kinematics on a learned model";

/// Full help of `kinedec ik`.
pub const LONG_ABOUT: &str = "Solves N(θ) = T on the composed model by Levenberg–Marquardt \
within the model's joint ranges, from several seeded starts. --target is a JSON array of \
row-major 4×4 poses (or a single 4×4 pose); for a model learned from positions only, a JSON \
array of [x, y, z] positions (metres, the measuring device's frame; or a single one), solved \
for the position alone. Prints a JSON array with, per target, the joint \
vector, the residual on the model (mm, degrees), the iterations and whether it converged; \
with --robot/--preset/--urdf also the error of the solution on the true robot.";

/// Examples of `kinedec ik`.
pub const AFTER_HELP: &str = "Example:\n  \
kinedec ik --model model.json --target pose.json --preset paper-arm-8";

/// Arguments of `kinedec ik`.
#[derive(Debug, Args)]
pub struct IkArgs {
    /// The model file.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,

    /// Target poses (JSON array of 4×4 row-major matrices, or one matrix).
    #[arg(long, value_name = "FILE")]
    target: PathBuf,

    /// The true robot (--robot FILE, --preset NAME or --urdf FILE), to report the real
    /// error of each solution.
    #[command(flatten)]
    robot: ModelArgs,

    /// Match the position only.
    #[arg(long)]
    position_only: bool,

    /// Weight of the orientation residual (metres per radian).
    #[arg(long, default_value_t = 0.1)]
    orientation_weight: f64,

    /// Number of starts.
    #[arg(long, default_value_t = 8)]
    starts: usize,

    /// Seed of the random starts.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// Reads targets: 4×4 poses, or `[x, y, z]` positions (metres) when `positions` — the
/// form a positions-only model takes.
fn read_targets(path: &Path, positions: bool) -> Result<Vec<Se3>> {
    let (source, text) = io::read_input(Some(path))?;
    let value = io::parse_json(&text, &source)?;
    if positions {
        let points: Vec<[f64; 3]> = match &value {
            Value::Array(v) if v.len() == 3 && v.iter().all(Value::is_number) => {
                vec![serde_json::from_value(value.clone())?]
            }
            _ => serde_json::from_value(value).with_context(|| {
                format!(
                    "{source}: this model was learned from positions only: give position \
                     targets, a JSON array of [x, y, z] (metres)"
                )
            })?,
        };
        return points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                if let Some(x) = p
                    .iter()
                    .find(|x| !x.is_finite() || x.abs() > DhRobot::MAX_MAGNITUDE)
                {
                    bail!("{source}: target {i}: {x:e} m is not a position any robot reaches");
                }
                Ok(Se3::from_translation(kinedec_lie::Vector3::new(
                    p[0], p[1], p[2],
                )))
            })
            .collect();
    }
    let single = matches!(&value, Value::Array(rows)
        if rows.len() == 4 && rows.iter().all(|r| matches!(r, Value::Array(e) if e.iter().all(Value::is_number))));
    let matrices: Vec<[[f64; 4]; 4]> = if single {
        vec![serde_json::from_value(value).with_context(|| format!("{source}: not a 4×4 pose"))?]
    } else {
        serde_json::from_value(value)
            .with_context(|| format!("{source}: expected a JSON array of 4×4 row-major poses"))?
    };
    matrices
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let pose = Se3::from_rows(m).with_context(|| format!("{source}: pose {i}"))?;
            let t = pose.translation();
            if let Some(x) = [t.x, t.y, t.z]
                .into_iter()
                .find(|x| x.abs() > DhRobot::MAX_MAGNITUDE)
            {
                bail!(
                    "{source}: pose {i}: translation {x:e} m is out of any robot's reach (at \
                     most {:e} m)",
                    DhRobot::MAX_MAGNITUDE
                );
            }
            Ok(pose)
        })
        .collect()
}

/// Runs `kinedec ik`.
pub fn run(args: IkArgs) -> Result<()> {
    let model = load_model(&args.model)?;
    // A positions-only model predicts where its reflector is, not how the last link is turned:
    // its targets are positions.
    let positions = !model.observed().orientation_determined();
    let targets = read_targets(&args.target, positions)?;
    let robot = args.robot.load()?;
    if let Some(r) = &robot {
        check_model_robot(&model, r)?;
    }
    if !(args.orientation_weight.is_finite() && args.orientation_weight >= 0.0) {
        bail!("--orientation-weight must be finite and ≥ 0");
    }
    let mut options = IkOptions::new();
    if args.position_only || positions {
        options = options.position_only();
    }
    options.orientation_weight = args.orientation_weight;
    if args.starts == 0 {
        bail!("--starts must be at least 1");
    }
    options.starts = args.starts;
    let mut rng = seeded_rng(args.seed);
    let mut out = Vec::with_capacity(targets.len());
    for (i, target) in targets.iter().enumerate() {
        let sol =
            solve_ik(&model, target, &options, &mut rng).with_context(|| format!("target {i}"))?;
        let mut entry = json!({
            "joints": sol.joints,
            "converged": sol.converged,
            "iterations": sol.iterations,
            "starts": sol.starts,
            "model_position_residual_mm": sol.position_residual * 1e3,
        });
        if !positions {
            entry["model_orientation_residual_deg"] = json!(sol.orientation_residual.to_degrees());
        }
        if let Some(r) = &robot {
            let reached = r.fk(&sol.joints)?;
            entry["true_position_error_mm"] = json!(reached.translation_distance(target) * 1e3);
            if !positions {
                entry["true_orientation_error_deg"] =
                    json!(reached.rotation_angle(target).to_degrees());
            }
        }
        out.push(entry);
    }
    print_json(&Value::Array(out))
}
