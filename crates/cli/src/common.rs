//! Helpers shared by the model subcommands (`learn`, `eval`, `ik`, `adapt`): loading a model
//! and checking it against a robot, seeded test sets, the error against the true robot, and
//! printing the JSON result.

use std::path::Path;

use anyhow::{Context, Result, bail};
use kinedec_core::{Decomposed, ErrorStats, evaluate, seeded_rng, uniform_configs};
use kinedec_dh::DhRobot;
use kinedec_learners::AnyModel;
use kinedec_robot::RobotError;

/// Loads and validates a model file written by `kinedec learn` or `kinedec adapt`.
pub fn load_model(path: &Path) -> Result<Decomposed<AnyModel>> {
    Ok(Decomposed::<AnyModel>::load(path)?)
}

/// Checks that a model and a robot have the same number of joints.
pub fn check_model_robot(model: &Decomposed<AnyModel>, robot: &DhRobot) -> Result<()> {
    if model.dof() != robot.dof() {
        bail!(
            "the model has {} joints but the robot {:?} has {}",
            model.dof(),
            robot.name(),
            robot.dof()
        );
    }
    Ok(())
}

/// `--test COUNT` joint vectors drawn uniformly inside the model's ranges from `seed`.
pub fn test_configs(
    model: &Decomposed<AnyModel>,
    count: usize,
    seed: u64,
) -> Result<Vec<Vec<f64>>> {
    if count == 0 {
        bail!("--test must be at least 1");
    }
    Ok(uniform_configs(
        model.ranges(),
        count,
        &mut seeded_rng(seed),
    )?)
}

/// The error of `model` against the true forward kinematics of `robot` on `tests` (a core
/// result, so that `adapt`'s learning-curve callback can use it too).
pub fn error_against(
    model: &Decomposed<AnyModel>,
    robot: &DhRobot,
    tests: &[Vec<f64>],
) -> kinedec_core::Result<ErrorStats> {
    evaluate(model, |q| Ok(robot.fk(q).map_err(RobotError::from)?), tests)
}

/// Prints a JSON value on stdout (pretty, one trailing newline).
pub fn print_json(v: &serde_json::Value) -> Result<()> {
    use std::io::Write;
    let text = serde_json::to_string_pretty(v).context("cannot serialise the result")?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{text}")
        .and_then(|()| out.flush())
        .context("cannot write to stdout")
}
