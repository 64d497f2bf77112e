//! Helpers shared by the model subcommands (`learn`, `eval`, `ik`, `adapt`): loading and
//! (atomically) saving a model, checking it against a robot, seeded test sets, the error
//! against the true robot, and the JSON result, which must be finite to be printed.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use kinedec_core::{
    Decomposed, ErrorStats, MemoryBudget, evaluate, seeded_rng, uniform_configs_within,
};
use kinedec_driver::{LoadOptions, ObservationBudget, Observations};
use kinedec_learners::AnyModel;
use kinedec_lie::Se3;
use serde_json::{Value, json};

use crate::io::{MAX_MODEL_FILE_BYTES, read_capped};
use crate::source::Model;

/// Loads and validates a model file written by `kinedec learn` or `kinedec adapt`.
pub fn load_model(path: &Path) -> Result<Decomposed<AnyModel>> {
    let text = read_capped(path, MAX_MODEL_FILE_BYTES, "model file", b'{')?;
    Decomposed::<AnyModel>::from_json(&text).map_err(|e| anyhow!("{}: {e}", path.display()))
}

/// Saves a model to `path` atomically ([`kinedec_core::atomic::write_atomic`]): a failed or
/// interrupted save leaves the previous file byte-identical.
pub fn save_model(model: &Decomposed<AnyModel>, path: &Path) -> Result<()> {
    let text = model.to_json()?;
    kinedec_core::atomic::write_atomic(path, text.as_bytes())
        .with_context(|| format!("cannot write the model to {}", path.display()))
}

/// Checks that a model and a robot have the same number of joints.
pub fn check_model_robot(model: &Decomposed<AnyModel>, robot: &Model) -> Result<()> {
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

/// `--max-memory`: the most memory a request may need (PSOM weights, normal equations, sample
/// and test sets), checked before anything is allocated or the robot moves.
#[derive(Debug, Clone, Args)]
pub struct MemoryArgs {
    /// Refuse requests needing more memory than this: bytes, or with a K, M, G or T suffix
    /// (powers of 1024), e.g. 8G. Default: the memory available now.
    #[arg(long, value_name = "BYTES", value_parser = parse_bytes)]
    max_memory: Option<u64>,
}

impl MemoryArgs {
    /// The bytes given by `--max-memory`, if any.
    pub fn bytes(&self) -> Option<u64> {
        self.max_memory
    }

    /// The budget requested (`--max-memory`), or the memory available now.
    pub fn budget(&self) -> MemoryBudget {
        self.max_memory
            .map_or_else(MemoryBudget::available, MemoryBudget::new)
    }
}

/// Parses `--max-memory`: a whole number of bytes with an optional K, M, G or T suffix.
fn parse_bytes(text: &str) -> std::result::Result<u64, String> {
    let t = text.trim();
    let (digits, unit) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&t[..i], c.to_ascii_uppercase()),
        _ => (t, 'B'),
    };
    let shift = match unit {
        'B' => 0,
        'K' => 10,
        'M' => 20,
        'G' => 30,
        'T' => 40,
        _ => return Err(format!("{text:?}: the unit must be K, M, G or T")),
    };
    let n: u64 = digits
        .parse()
        .map_err(|_| format!("{text:?} is not a whole number of bytes (e.g. 8G)"))?;
    if n == 0 {
        return Err("must be at least 1 byte".into());
    }
    n.checked_mul(1u64 << shift)
        .ok_or_else(|| format!("{text:?} is more bytes than this machine can count"))
}

/// `--test COUNT` joint vectors drawn uniformly inside the model's ranges from `seed`, refused
/// before allocating when they would need more than `budget`.
pub fn test_configs(
    model: &Decomposed<AnyModel>,
    count: usize,
    seed: u64,
    budget: &MemoryBudget,
) -> Result<Vec<Vec<f64>>> {
    if count == 0 {
        bail!("--test must be at least 1");
    }
    uniform_configs_within(model.ranges(), count, budget, &mut seeded_rng(seed))
        .map_err(|e| anyhow::anyhow!("--test {count}: {e}"))
}

/// The error of `model` against the true forward kinematics of `robot` on `tests` (a core
/// result, so that `adapt`'s learning-curve callback can use it too).
pub fn error_against(
    model: &Decomposed<AnyModel>,
    robot: &Model,
    tests: &[Vec<f64>],
) -> kinedec_core::Result<ErrorStats> {
    evaluate(model, |q| Ok(robot.fk(q)?), tests)
}

/// The path of the first `null` in a result (`error.position_mean_mm`, `[0].joints[2]`).
/// Results have no optional fields, so a `null` is a number that was not finite: serde_json
/// writes NaN and infinity as `null`.
fn first_null(v: &Value, path: &str) -> Option<String> {
    match v {
        Value::Null => Some(path.to_owned()),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_null(x, &format!("{path}[{i}]"))),
        Value::Object(fields) => fields.iter().find_map(|(k, x)| {
            let sub = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            first_null(x, &sub)
        }),
        _ => None,
    }
}

/// Errors when a result holds a non-finite number, naming where: an overflow is bad input
/// (a robot, model or target too large to compute with), not a result.
pub fn check_finite(v: &Value) -> Result<()> {
    match first_null(v, "") {
        Some(path) => bail!(
            "the result {path} is not a finite number (it overflowed: the robot, model or \
             target holds values too large to compute with)"
        ),
        None => Ok(()),
    }
}

/// Prints a finite JSON result on stdout (pretty, one trailing newline); see
/// [`check_finite`]. A closed stdout surfaces as a broken-pipe error, which
/// [`crate::io::finish`] ends quietly.
pub fn print_json(v: &Value) -> Result<()> {
    use std::io::Write;
    check_finite(v)?;
    let text = serde_json::to_string_pretty(v).context("cannot serialise the result")?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{text}")
        .and_then(|()| out.flush())
        .context("cannot write to stdout")
}

/// Rows `eval --observations` predicts at a time: the error statistics need two numbers per
/// row, the predictions only a chunk's worth.
const EVAL_CHUNK: usize = 4096;

/// Bytes per row `eval --observations` keeps besides the observations: the position and
/// orientation errors and their sorted copies.
const EVAL_BYTES_PER_ROW: u64 = 32;

/// Loads `--observations FILE` as a stream within `budget` (the file's lines counted first, a
/// file too large refused before its rows are kept), `extra_bytes_per_row` being what the
/// command keeps per row besides.
pub fn load_observations(
    path: &Path,
    budget: &MemoryBudget,
    extra_bytes_per_row: u64,
) -> Result<Observations> {
    let options = LoadOptions {
        budget: Some(ObservationBudget {
            max_bytes: budget.bytes(),
            extra_bytes_per_row,
        }),
        ..LoadOptions::default()
    };
    Ok(Observations::load_with(path, &options)?)
}

/// The `repeats` entry of a result: how many movements the observation file held more than
/// once and in how many rows (each such movement's rows agreed and were averaged into one).
pub fn repeats_json(observations: &Observations) -> Value {
    let rows: usize = observations.repeats().iter().map(Vec::len).sum();
    json!({
        "movements": observations.repeats().len(),
        "rows": rows,
        "merged": "averaged",
    })
}

/// The error of `model` on every observation, predicted [`EVAL_CHUNK`] rows at a time so that
/// memory grows by [`EVAL_BYTES_PER_ROW`] per row, not by the predictions of all rows.
pub fn error_on_observations(
    model: &Decomposed<AnyModel>,
    observations: &Observations,
) -> Result<ErrorStats> {
    let n = observations.len();
    let (mut position, mut orientation) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for chunk in observations.rows().chunks(EVAL_CHUNK) {
        let qs: Vec<Vec<f64>> = chunk.iter().map(|o| o.joints.clone()).collect();
        let predicted: Vec<Se3> = model.predict_batch(&qs)?;
        for (p, o) in predicted.iter().zip(chunk) {
            position.push(p.translation_distance(&o.pose));
            orientation.push(p.rotation_angle(&o.pose));
        }
    }
    Ok(ErrorStats::from_errors(&position, &orientation)?)
}

/// [`load_observations`] for `eval`: what [`error_on_observations`] keeps per row.
pub fn load_observations_for_eval(path: &Path, budget: &MemoryBudget) -> Result<Observations> {
    load_observations(path, budget, EVAL_BYTES_PER_ROW)
}
