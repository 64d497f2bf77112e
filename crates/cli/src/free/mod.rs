//! Learning from free observations on the command line (`kinedec learn --observations FILE`
//! without a plan): any joint configurations with their measured poses or reflector positions,
//! read as a plain CSV or through a column mapping, fitted jointly (docs/THEORY.md §12), and
//! checked on held-out samples, by cross-validation, a learning curve and residual outliers.
//!
//! Which path `learn --observations` takes: the planned one (Algorithms 1 and 2 on a plan's
//! records) when a planned learner (`psom…`, `gmm…`) is named or `--ranges` is given, since a
//! plan is defined by its learner and ranges; the free fit otherwise, with `fourier` unless
//! `--learner calib` or `hybrid` is named.

mod data;
mod fit;
mod validate;

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use kinedec_core::{Blocks, DEFAULT_FREE_RIDGE, FreeFitOptions};
use kinedec_learners::FourierSpec;
use serde_json::json;

pub use data::FreeData;
pub use fit::FreeLearner;
use fit::{FreeRequest, HYBRID_RIDGE};

use crate::common::{check_finite, load_model, print_json, save_model};
use crate::source::Model;

/// Options of a free-observation fit and its validation (`kinedec learn --observations`).
#[derive(Debug, Clone, Args)]
pub struct FreeArgs {
    /// The column mapping of the observations table (JSON: separator, decimal mark, which
    /// columns are the joints, position, rotation and its convention, units, standard
    /// deviations, ignored columns). Default: the plain CSV form (q1..qn, x, y, z [, qw, qx,
    /// qy, qz]; metres, radians).
    #[arg(long, value_name = "FILE")]
    pub mapping: Option<PathBuf>,

    /// Use the measured positions only, even where the table has orientations.
    #[arg(long)]
    pub positions_only: bool,

    /// Free fit: the highest Fourier harmonic of revolute joints (the polynomial degree of
    /// prismatic ones); 1 is exact for a rigid chain. Default 1.
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u16).range(1..=8))]
    pub order: Option<u16>,

    /// Free fit: the ridge toward the start (relative to each block's normal equations).
    /// Default 1e-9 (keeps the directions the data leave free where the start put them),
    /// 1e-4 for the hybrid (keeps it near the calibration where data are few).
    #[arg(long, value_name = "R", value_parser = parse_ridge)]
    pub ridge: Option<f64>,

    /// Free fit on poses: metres per radian on the rotation residuals (sigma_pos /
    /// sigma_rot weighs both by their precision). Default 1.
    #[arg(long, value_name = "M_PER_RAD", value_parser = parse_positive)]
    pub rotation_weight: Option<f64>,

    /// Free fit: weight each sample by its stated position standard deviations (the
    /// table's std_x, std_y, std_z columns or the mapping's "std").
    #[arg(long)]
    pub use_sigmas: bool,

    /// Free fit without a nominal robot: the most seeded random starts tried. Default 8.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=256))]
    pub restarts: Option<u16>,

    /// Free observations: the same joints measured twice may differ by this much (mm; the
    /// orientation by as many degrees) before the rows are refused as conflicting. Default 1.
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub duplicate_tolerance: Option<f64>,

    /// Hold out this fraction of the samples (seeded random) and report the error on them
    /// beside the training error.
    #[arg(long, value_name = "FRACTION", value_parser = parse_fraction)]
    pub holdout: Option<f64>,

    /// K-fold cross-validation: fit K times, each fold held out once; report the mean
    /// training and held-out errors (the saved model is fitted on all training samples).
    #[arg(long, value_name = "K")]
    pub folds: Option<usize>,

    /// Write the learning curve (held-out error against training poses) to this SVG file
    /// and add its points to the JSON; held out: --holdout (default 0.25).
    #[arg(long, value_name = "SVG")]
    pub learning_curve: Option<PathBuf>,

    /// The learning curve's training sizes (default: six, geometric, from twice the fewest the
    /// model can be fitted from to all training samples).
    #[arg(
        long,
        value_name = "N,N,...",
        value_delimiter = ',',
        requires = "learning_curve"
    )]
    pub curve_sizes: Option<Vec<usize>>,
}

impl FreeArgs {
    /// The first free-fit option given (for refusing them on the planned path).
    pub fn first_given(&self) -> Option<&'static str> {
        [
            (self.mapping.is_some(), "--mapping"),
            (self.positions_only, "--positions-only"),
            (self.order.is_some(), "--order"),
            (self.ridge.is_some(), "--ridge"),
            (self.rotation_weight.is_some(), "--rotation-weight"),
            (self.use_sigmas, "--use-sigmas"),
            (self.restarts.is_some(), "--restarts"),
            (self.duplicate_tolerance.is_some(), "--duplicate-tolerance"),
            (self.holdout.is_some(), "--holdout"),
            (self.folds.is_some(), "--folds"),
            (self.learning_curve.is_some(), "--learning-curve"),
        ]
        .into_iter()
        .find_map(|(given, name)| given.then_some(name))
    }
}

fn parse_ridge(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(r) if r.is_finite() && (0.0..=1e6).contains(&r) => Ok(r),
        _ => Err(format!(
            "{:?} is not a ridge (a number from 0 to 1e6)",
            text.trim()
        )),
    }
}

fn parse_positive(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(w) if w.is_finite() && w > 0.0 && w <= 1e9 => Ok(w),
        _ => Err(format!(
            "{:?} is not a positive number (> 0 and <= 1e9)",
            text.trim()
        )),
    }
}

fn parse_fraction(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(f) if f > 0.0 && f < 1.0 => Ok(f),
        _ => Err(format!(
            "{:?} is not a fraction between 0 and 1 (exclusive)",
            text.trim()
        )),
    }
}

/// What `learn` passes besides [`FreeArgs`].
pub struct FreeLearn<'a> {
    /// The observations file.
    pub path: &'a std::path::Path,
    /// The learner.
    pub learner: FreeLearner,
    /// `--blocks`.
    pub blocks: Option<&'a [usize]>,
    /// `--chains`.
    pub chains: Option<usize>,
    /// The nominal robot, if given.
    pub nominal: Option<Model>,
    /// `--seed`.
    pub seed: u64,
    /// `--out`.
    pub out: &'a std::path::Path,
}

/// Runs `kinedec learn` on free observations.
pub fn learn(args: &FreeArgs, run: FreeLearn<'_>) -> Result<()> {
    let data = FreeData::read(run.path, args.mapping.as_deref(), args.positions_only)?;
    let n = data.dof();
    if let Some(m) = &run.nominal
        && m.dof() != n
    {
        bail!(
            "the nominal robot `{}` has {} joints but the observations in {} have {n}",
            m.name(),
            m.dof(),
            data.source
        );
    }
    let tolerance = args.duplicate_tolerance.unwrap_or(1.0);
    data.check_duplicates(tolerance * 1e-3, tolerance.to_radians())?;
    // One block per joint: the smallest blocks, so the fewest weights per sample (what a
    // rigid chain needs at order 1, and what calibration's model is converted into).
    let blocks = match (run.learner, run.blocks, run.chains) {
        (_, None, None) => Blocks::from_sizes(&vec![1; n])?,
        (FreeLearner::Calib, _, _) => bail!(
            "--learner calib calibrates the whole chain; --blocks and --chains are for fourier \
             and hybrid"
        ),
        (_, b, c) => Blocks::requested(b, c, n)?,
    };
    let mut options = FreeFitOptions::default();
    options.ridge = args.ridge.unwrap_or(match run.learner {
        FreeLearner::Hybrid => HYBRID_RIDGE,
        _ => DEFAULT_FREE_RIDGE,
    });
    if let Some(w) = args.rotation_weight {
        options.rotation_weight = w;
    }
    if let Some(r) = args.restarts {
        options.starts = usize::from(r);
    }
    let order = usize::from(args.order.unwrap_or(1));
    let request = FreeRequest {
        learner: run.learner,
        order,
        blocks: blocks.clone(),
        options,
        weighted: args.use_sigmas,
        nominal: run.nominal,
        seed: run.seed,
    };
    let all: Vec<usize> = (0..data.len()).collect();
    let holdout = match (args.holdout, &args.learning_curve) {
        (Some(f), _) => Some(f),
        (None, Some(_)) => Some(0.25),
        (None, None) => None,
    };
    let (train, test) = match holdout {
        Some(f) => {
            let (train, test) = validate::holdout_split(data.len(), f, run.seed)?;
            (train, Some(test))
        }
        None => (all.clone(), None),
    };
    let held = FourierSpec::held_joints(&data.observations(&train, false)?.joint_spans());
    if !held.is_empty() {
        let names: Vec<String> = held.iter().map(|j| format!("q{}", j + 1)).collect();
        eprintln!(
            "kinedec: {} never move{} in {}: held constant (the model cannot tell what moving \
             {} does)",
            names.join(", "),
            if held.len() == 1 { "s" } else { "" },
            data.source,
            if held.len() == 1 { "it" } else { "them" }
        );
    }
    let fitted = request.fit(&data, &train)?;
    let (training, residuals) = validate::errors(&fitted.model, &data, &train)?;
    let outliers = validate::outliers(&data, &train, &residuals);
    let mut result = json!({
        "samples": train.len(),
        "observations": data.source,
        "measured": if data.positions_only() {
            json!({"kind": "positions", "reflectors": data.reflectors()})
        } else {
            json!({"kind": "poses"})
        },
        "model": {
            "learner": run.learner.name(),
            "basis": "fourier",
            "order": order,
            "blocks": blocks.sizes(),
            "ridge": request.options.ridge,
            "rotation_weight_m_per_rad": request.options.rotation_weight,
            "weighted_by_sigmas": args.use_sigmas,
        },
        "held_joints": held.iter().map(|j| j + 1).collect::<Vec<_>>(),
        "training": training,
        "outliers": outliers,
        "out": run.out.display().to_string(),
    });
    if let Some(obj) = fitted.report.as_object() {
        for (k, v) in obj {
            result[k] = v.clone();
        }
    }
    if let Some(f) = &data.format {
        result["format"] = f.clone();
    }
    if let Some(test) = &test {
        let (held_out, _) = validate::errors(&fitted.model, &data, test)?;
        result["held_out"] = held_out;
        result["holdout"] = json!({"fraction": holdout, "test": test.len(), "seed": run.seed});
    }
    if let Some(k) = args.folds {
        result["cross_validation"] = validate::cross_validate(&request, &data, k, run.seed)?;
    }
    if let (Some(svg), Some(test)) = (&args.learning_curve, &test) {
        let obs = data.observations(&train, false)?;
        let min = fit::minimum_samples(&request, &obs)?;
        let sizes = validate::curve_sizes(args.curve_sizes.as_deref(), min, train.len())?;
        result["learning_curve"] =
            validate::learning_curve(&request, &data, &train, test, &sizes, run.seed, svg)?;
    }
    check_finite(&result)?;
    save_model(&fitted.model, run.out)?;
    print_json(&result)
}

/// Runs `kinedec eval --observations` on free observations: the errors of `model` against
/// every measured row (position only for positions-only data or models).
pub fn eval(
    model_path: &std::path::Path,
    path: &std::path::Path,
    mapping: Option<&std::path::Path>,
    positions_only: bool,
) -> Result<()> {
    let model = load_model(model_path)?;
    let data = FreeData::read(path, mapping, positions_only)?;
    if model.dof() != data.dof() {
        bail!(
            "the model has {} joints but the observations in {} have {}",
            model.dof(),
            data.source,
            data.dof()
        );
    }
    let all: Vec<usize> = (0..data.len()).collect();
    let (error, residuals) = validate::errors(&model, &data, &all)?;
    let outliers = validate::outliers(&data, &all, &residuals);
    print_json(&json!({
        "samples": model.samples(),
        "blocks": model.blocks().sizes(),
        "test": data.len(),
        "error": error,
        "outliers": outliers,
    }))
}
