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
every row of the file (no --test set then): a record file, a plain CSV (q1..qn, x, y, z and \
optionally qw, qx, qy, qz; metres, radians) or any table through --mapping FILE. \
Prints JSON: the model's sample count, blocks, and the position error (mean, std, 95 % \
quantile, max; mm) and orientation error (degrees). Positions-only data or models (learned \
from positions) give position errors only (count, mean, 95 % quantile, max), never an \
orientation figure; rows whose error is beyond 5 × the median are listed by file line \
(\"outliers\").";

/// Examples of `kinedec eval`.
pub const AFTER_HELP: &str = "Example:\n  \
kinedec eval --preset paper-arm-8 --model model.json --test 1000 --seed 1\n  \
kinedec eval --driver \"kinedec-sim-driver --preset ur5\" --model ur5.json --test 200\n  \
kinedec eval --observations test.csv --model m.json\n  \
kinedec eval --observations measurements.csv --mapping ipa-ur10.json --model m.json";

/// Arguments of `kinedec eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    #[command(flatten)]
    source: SourceArgs,

    /// The model file written by `kinedec learn` or `kinedec adapt`.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,

    /// --observations: the column mapping of the table (default: the plain CSV form).
    #[arg(long, value_name = "FILE", requires = "observations")]
    mapping: Option<PathBuf>,

    /// --observations: compare the measured positions only.
    #[arg(long, requires = "observations")]
    positions_only: bool,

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
    args.source.model_beside_observations()?;
    args.source.check_files(&[], &[("--model", &args.model)])?;
    if let Some(path) = &args.source.observations {
        let is_bag = kinedec_bag::is_bag(path);
        let loader_reads_it =
            is_bag || crate::free::is_record_file(path)? || crate::free::table_has_rotation(path)?;
        if !is_bag && (args.mapping.is_some() || args.positions_only || !loader_reads_it) {
            // A table through --mapping, of positions, or positions only asked: the error on
            // every row, outliers by file line.
            return crate::free::eval(
                &args.model,
                path,
                args.mapping.as_deref(),
                args.positions_only,
            );
        }
        // Recorded observations, a plain table of poses or a ROS 2 bag's settled samples: the
        // error on every row within the memory budget, no movement made.
        let model = load_model(&args.model)?;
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
    if args.mapping.is_some() || args.positions_only {
        bail!("--mapping and --positions-only are for --observations FILE");
    }
    let model = load_model(&args.model)?;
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
