//! `kinedec eval`: error statistics of a saved model against a robot's true poses.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde_json::json;

use crate::common::{check_model_robot, error_against, load_model, print_json, test_configs};
use crate::io::RobotArgs;

/// One-line help of `kinedec eval`.
pub const ABOUT: &str = "Error statistics of a learned model against a robot's true poses";

/// Full help of `kinedec eval`.
pub const LONG_ABOUT: &str = "Draws --test uniformly random joint vectors inside the model's \
ranges (seeded), and compares the model's poses with the robot's true forward kinematics. \
Prints JSON: the model's sample count, blocks, and the position error (mean, std, 95 % \
quantile, max; mm) and orientation error (degrees).";

/// Examples of `kinedec eval`.
pub const AFTER_HELP: &str = "Example:\n  \
kinedec eval --preset paper-arm-8 --model model.json --test 1000 --seed 1";

/// Arguments of `kinedec eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    #[command(flatten)]
    robot: RobotArgs,

    /// The model file written by `kinedec learn` or `kinedec adapt`.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,

    /// Number of test configurations.
    #[arg(long, default_value_t = 1000)]
    test: usize,

    /// Seed of the test set.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Runs `kinedec eval`.
pub fn run(args: EvalArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let model = load_model(&args.model)?;
    check_model_robot(&model, &robot)?;
    let tests = test_configs(&model, args.test, args.seed)?;
    let stats = error_against(&model, &robot, &tests)?;
    print_json(&json!({
        "samples": model.samples(),
        "blocks": model.blocks().sizes(),
        "test": args.test,
        "error": stats,
    }))
}
