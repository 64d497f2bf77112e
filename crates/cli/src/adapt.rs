//! `kinedec adapt`: online adaptation of a saved model to a (deformed) robot, Algorithm 3.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use kinedec_core::{ErrorStats, adapt_on, seeded_rng, uniform_configs_within};
use kinedec_driver::{ObservationRobot, Observations};
use kinedec_learners::{AdaptRequest, Spelling};
use kinedec_lie::Se3;
use kinedec_robot::Robot;
use serde_json::json;

use crate::common::{
    MemoryArgs, check_finite, check_model_robot, error_against, load_model, load_observations,
    print_json, save_model, test_configs,
};
use crate::source::SourceArgs;

/// One-line help of `kinedec adapt`.
pub const ABOUT: &str = "Adapt a learned model online to a changed robot (Algorithm 3)";

/// Full help of `kinedec adapt`.
pub const LONG_ABOUT: &str = "Moves the robot to --samples random joint vectors inside the \
model's ranges and, after each observation, updates the blocks towards their targets \
(each block's target is computed from the others before any update). --rates gives one rate \
per block (default 1/d; the paper uses 0.5,0.5; rates must lie in (0, 1] and sum to at most 1). \
--only 2 updates only block 2 (blocks numbered from 1), e.g. to learn a tool. Writes the \
adapted model to --out and prints JSON with the samples used and the error on --test random \
configurations before and after, plus a learning curve.\n\n\
With --driver the --test movements are made first and the errors are measured against the \
poses the robot reported there (the test and adaptation movements can be --record-ed). With \
--observations FILE the model adapts on the file's rows in file order (at most --samples) and \
the errors are measured on every row of the file.";

/// Examples of `kinedec adapt`.
pub const AFTER_HELP: &str = "Example:\n  \
kinedec adapt --robot longer-tool.json --model model.json --samples 500 --only 2 --out adapted.json";

/// Arguments of `kinedec adapt`.
#[derive(Debug, Args)]
pub struct AdaptArgs {
    #[command(flatten)]
    source: SourceArgs,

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

    /// Skip an observation (and count it in the output's `skipped`) when it is not finite or
    /// lies farther than METRES in position or RADIANS in orientation from the model's
    /// prediction; without it such an observation ends the run, the model unchanged.
    #[arg(
        long,
        value_name = "METRES,RADIANS",
        value_delimiter = ',',
        num_args = 1
    )]
    outlier_threshold: Option<Vec<f64>>,

    #[command(flatten)]
    memory: MemoryArgs,
}

/// Runs `kinedec adapt`.
pub fn run(args: AdaptArgs) -> Result<()> {
    // `--out` may be the `--model` itself (an atomic update in place); nothing else read.
    args.source.check_files(&[("--out", &args.out)], &[])?;
    args.source.check_files(&[], &[("--model", &args.model)])?;
    let mut model = load_model(&args.model)?;
    // The robot, the movements to adapt on, the test set and, without a true model, the
    // observed test poses the errors are measured against.
    args.source.model_beside_observations()?;
    let (mut robot, truth, configs, tests, observed) = match &args.source.observations {
        Some(path) => {
            // Recorded observations: adapt on the rows in file order (at most --samples),
            // errors measured on every row's observed pose.
            // Kept per row besides: the joints and the pose copied below.
            let extra = Observations::bytes_per_row(model.dof());
            let observations = crate::bag::load_observations(&args.source, path, || {
                load_observations(path, &args.memory.budget(), extra)
            })?;
            check_dof(&model, observations.dof(), &path.display().to_string())?;
            let rows: Vec<Vec<f64>> = observations
                .rows()
                .iter()
                .map(|o| o.joints.clone())
                .collect();
            let poses: Vec<Se3> = observations.rows().iter().map(|o| o.pose).collect();
            let configs: Vec<Vec<f64>> = rows.iter().take(args.samples).cloned().collect();
            let robot = Source::Recorded(ObservationRobot::new(observations, None)?);
            (robot, None, configs, rows, poses)
        }
        None => {
            let opened = args.source.open(None, 0)?;
            let mut live = opened.live;
            let budget = args.memory.budget();
            let tests = test_configs(&model, args.test, args.seed.wrapping_add(1), &budget)?;
            let configs = if args.samples == 0 {
                Vec::new()
            } else {
                uniform_configs_within(
                    model.ranges(),
                    args.samples,
                    &budget,
                    &mut seeded_rng(args.seed),
                )
                .map_err(|e| anyhow::anyhow!("--samples {}: {e}", args.samples))?
            };
            let observed = match &opened.model {
                Some(truth) => {
                    check_model_robot(&model, truth)?;
                    Vec::new()
                }
                None => {
                    check_dof(&model, live.dof(), &opened.name)?;
                    // The test poses are observed once, before adapting.
                    tests
                        .iter()
                        .enumerate()
                        .map(|(i, q)| {
                            live.move_and_observe(q)
                                .map_err(|e| anyhow::anyhow!("test movement {i}: {e}"))
                        })
                        .collect::<Result<Vec<Se3>>>()?
                }
            };
            (
                Source::Live(Box::new(live)),
                opened.model,
                configs,
                tests,
                observed,
            )
        }
    };
    let score = |m: &kinedec_core::Decomposed<kinedec_learners::AnyModel>| match &truth {
        Some(robot) => error_against(m, robot, &tests),
        None => ErrorStats::from_poses(&m.predict_batch(&tests)?, &observed),
    };
    let outlier_threshold = match args.outlier_threshold.as_deref() {
        None => None,
        Some(&[metres, radians]) => Some((metres, radians)),
        Some(t) => bail!(
            "--outlier-threshold takes two numbers, METRES,RADIANS (got {})",
            t.len()
        ),
    };
    let mut request = AdaptRequest::default();
    request.samples = args.samples;
    request.rates = args.rates.clone();
    request.only = args.only.clone();
    request.outlier_threshold = outlier_threshold;
    request.seed = args.seed;
    request.max_memory = args.memory.bytes();
    let options = request.validate(model.blocks().len(), Spelling::Cli)?;
    let before = score(&model)?;
    let every = args
        .samples
        .checked_div(args.curve)
        .map_or(usize::MAX, |e| e.max(1));
    let mut curve = Vec::new();
    let report = adapt_on(&mut model, &mut robot, &configs, &options, |step| {
        if (step.sample + 1) % every == 0 {
            let s = score(step.model)?;
            curve
                .push(json!({"samples": step.movements, "position_mean_mm": s.position_mean_mm()}));
        }
        Ok(())
    })?;
    let after = score(&model)?;
    robot.finish()?;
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
        "skipped": report.skipped,
        "out": args.out.display().to_string(),
    });
    // A model that computes non-finite errors must not replace a good file.
    check_finite(&result)?;
    save_model(&model, &args.out)?;
    print_json(&result)
}

/// The robot `adapt` moves: a live one (simulated or a driver) or recorded observations.
enum Source {
    Live(Box<crate::source::Live>),
    Recorded(ObservationRobot),
}

impl Robot for Source {
    fn dof(&self) -> usize {
        match self {
            Source::Live(r) => r.dof(),
            Source::Recorded(r) => r.dof(),
        }
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        match self {
            Source::Live(r) => r.limits(),
            Source::Recorded(r) => r.limits(),
        }
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, kinedec_robot::RobotError> {
        match self {
            Source::Live(r) => r.move_and_observe(q),
            Source::Recorded(r) => r.move_and_observe(q),
        }
    }

    fn movements(&self) -> usize {
        match self {
            Source::Live(r) => r.movements(),
            Source::Recorded(r) => r.movements(),
        }
    }
}

impl Source {
    /// Ends a live session (see [`crate::source::Live::finish`]).
    fn finish(self) -> Result<()> {
        match self {
            Source::Live(r) => r.finish(),
            Source::Recorded(_) => Ok(()),
        }
    }
}

/// Checks that a model and a robot known by `name` have the same number of joints.
fn check_dof(
    model: &kinedec_core::Decomposed<kinedec_learners::AnyModel>,
    dof: usize,
    name: &str,
) -> Result<()> {
    if model.dof() != dof {
        bail!(
            "the model has {} joints but the robot {name:?} has {dof}",
            model.dof()
        );
    }
    Ok(())
}
