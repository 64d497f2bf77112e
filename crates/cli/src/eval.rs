//! `kinedec eval`: error statistics of a saved model against a robot's true poses.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use kinedec_core::evaluate_robot;
use kinedec_robot::Robot;
use serde_json::json;

use crate::common::{
    MemoryArgs, check_model_robot, error_against, error_on_observations, load_model,
    load_observations_for_eval, print_json, repeats_json, test_configs,
};
use crate::source::SourceArgs;

/// One-line help of `kinedec eval`.
pub const ABOUT: &str = "Error statistics of a learned model against a robot's true poses";

/// Full help of `kinedec eval`.
pub const LONG_ABOUT: &str = "Draws --test uniformly random joint vectors inside the model's \
ranges (seeded), and compares the model's poses with the robot's true forward kinematics \
(--robot, --preset, --urdf) or, with --driver, with the poses the robot reports after moving \
to each (the movements can be --record-ed and --resume-d), or with --observations FILE with \
every recorded row of the file (no --test set then). \
Prints JSON: the model's sample count, blocks, and the position error (mean, std, 95 % \
quantile, max; mm) and orientation error (degrees).";

/// Examples of `kinedec eval`.
pub const AFTER_HELP: &str = "Example:\n  \
kinedec eval --preset paper-arm-8 --model model.json --test 1000 --seed 1\n  \
kinedec eval --driver \"kinedec-sim-driver --preset ur5\" --model ur5.json --test 200";

/// Arguments of `kinedec eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    #[command(flatten)]
    source: SourceArgs,

    /// The model file written by `kinedec learn` or `kinedec adapt`.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,

    /// Number of test configurations.
    #[arg(long, default_value_t = 1000)]
    test: usize,

    /// Seed of the test set.
    #[arg(long, default_value_t = 1)]
    seed: u64,

    #[command(flatten)]
    memory: MemoryArgs,
}

/// Runs `kinedec eval`.
pub fn run(args: EvalArgs) -> Result<()> {
    args.source.check_files(&[], &[("--model", &args.model)])?;
    let model = load_model(&args.model)?;
    if let Some(path) = &args.source.observations {
        // Recorded observations: the error on every row, no movement made.
        let observations = crate::bag::load_observations(&args.source, path, || {
            load_observations_for_eval(path, &args.memory.budget())
        })?;
        if model.dof() != observations.dof() {
            bail!(
                "the model has {} joints but the observations in {} have {}",
                model.dof(),
                path.display(),
                observations.dof()
            );
        }
        let stats = error_on_observations(&model, &observations)?;
        return print_json(&json!({
            "samples": model.samples(),
            "blocks": model.blocks().sizes(),
            "test": observations.len(),
            "repeats": repeats_json(&observations),
            "error": stats,
        }));
    }
    let mut opened = args.source.open(None, 0)?;
    let stats = match &opened.model {
        Some(robot) => {
            check_model_robot(&model, robot)?;
            let tests = test_configs(&model, args.test, args.seed, &args.memory.budget())?;
            error_against(&model, robot, &tests)?
        }
        None => {
            if model.dof() != opened.live.dof() {
                bail!(
                    "the model has {} joints but the robot {:?} has {}",
                    model.dof(),
                    opened.name,
                    opened.live.dof()
                );
            }
            let tests = test_configs(&model, args.test, args.seed, &args.memory.budget())?;
            let stats = evaluate_robot(&model, &mut opened.live, &tests)?;
            opened.live.finish()?;
            stats
        }
    };
    print_json(&json!({
        "samples": model.samples(),
        "blocks": model.blocks().sizes(),
        "test": args.test,
        "error": stats,
    }))
}
