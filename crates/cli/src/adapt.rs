//! `kinedec adapt`: online adaptation of a saved model to a (deformed) robot, Algorithm 3.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use kinedec_core::{OnlineOptions, adapt, seeded_rng};
use kinedec_dh::SimulatedRobot;
use serde_json::json;

use crate::common::{
    check_finite, check_model_robot, error_against, load_model, print_json, save_model,
    test_configs,
};
use crate::io::RobotArgs;

/// One-line help of `kinedec adapt`.
pub const ABOUT: &str = "Adapt a learned model online to a changed robot (Algorithm 3)";

/// Full help of `kinedec adapt`.
pub const LONG_ABOUT: &str = "Moves the robot to --samples random joint vectors inside the \
model's ranges and, after each observation, updates the blocks towards their targets \
(each block's target is computed from the others before any update). --rates gives one rate \
per block (default 1/d; the paper uses 0.5,0.5; rates must lie in (0, 1] and sum to at most 1). \
--only 2 updates only block 2 (blocks numbered from 1), e.g. to learn a tool. Writes the \
adapted model to --out and prints JSON with the samples used and the error on --test random \
configurations before and after, plus a learning curve.";

/// Examples of `kinedec adapt`.
pub const AFTER_HELP: &str = "Example:\n  \
kinedec adapt --robot longer-tool.json --model model.json --samples 500 --only 2 --out adapted.json";

/// Arguments of `kinedec adapt`.
#[derive(Debug, Args)]
pub struct AdaptArgs {
    #[command(flatten)]
    robot: RobotArgs,

    /// The model to adapt (PSOM sub-models).
    #[arg(long, value_name = "FILE")]
    model: PathBuf,

    /// Number of online samples (robot movements).
    #[arg(long, default_value_t = 500)]
    samples: usize,

    /// Rates, one per block (or one per updated block with --only).
    #[arg(long, value_name = "R1,R2,...", value_delimiter = ',')]
    rates: Option<Vec<f64>>,

    /// Update only these blocks (numbered from 1), e.g. 2.
    #[arg(long, value_name = "J[,J...]", value_delimiter = ',')]
    only: Option<Vec<usize>>,

    /// Test configurations for the before/after error.
    #[arg(long, default_value_t = 1000)]
    test: usize,

    /// Points on the learning curve (evaluations on the test set during adaptation).
    #[arg(long, default_value_t = 10)]
    curve: usize,

    /// Seed of the online samples (the test set uses seed + 1).
    #[arg(long, default_value_t = 0)]
    seed: u64,

    /// Where to write the adapted model.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

/// Runs `kinedec adapt`.
pub fn run(args: AdaptArgs) -> Result<()> {
    let robot = args.robot.load()?;
    let mut model = load_model(&args.model)?;
    check_model_robot(&model, &robot)?;
    let tests = test_configs(&model, args.test, args.seed.wrapping_add(1))?;
    let mut options = OnlineOptions::new();
    if let Some(r) = args.rates {
        options = options.rates(r);
    }
    if let Some(blocks) = &args.only {
        let d = model.blocks().len();
        if let Some(b) = blocks
            .iter()
            .enumerate()
            .find_map(|(k, b)| blocks[..k].contains(b).then_some(b))
        {
            bail!("--only: block {b} is given twice");
        }
        let zero_based = blocks
            .iter()
            .map(|&b| {
                if b == 0 || b > d {
                    bail!("--only: block {b} does not exist (blocks are numbered 1 to {d})");
                }
                Ok(b - 1)
            })
            .collect::<Result<Vec<_>>>()?;
        options = options.only(zero_based);
    }
    let before = error_against(&model, &robot, &tests)?;
    let every = args
        .samples
        .checked_div(args.curve)
        .map_or(usize::MAX, |e| e.max(1));
    let mut curve = Vec::new();
    let mut sim = SimulatedRobot::new(robot.clone());
    let report = adapt(
        &mut model,
        &mut sim,
        args.samples,
        &options,
        &mut seeded_rng(args.seed),
        |step| {
            if (step.sample + 1) % every == 0 {
                let s = error_against(step.model, &robot, &tests)?;
                curve.push(
                    json!({"samples": step.movements, "position_mean_mm": s.position_mean_mm()}),
                );
            }
            Ok(())
        },
    )?;
    let after = error_against(&model, &robot, &tests)?;
    let result = json!({
        "samples": report.samples,
        "total_samples": model.samples(),
        "rates": kinedec_core::Rates::new(
            model.blocks().len(),
            options.rates.as_deref(),
            options.active.as_deref(),
        )?
        .per_block(),
        "before": before,
        "after": after,
        "curve": curve,
        "out": args.out.display().to_string(),
    });
    // A model that computes non-finite errors must not replace a good file.
    check_finite(&result)?;
    save_model(&model, &args.out)?;
    print_json(&result)
}
