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

use anyhow::{Context, Result, bail};
use clap::Args;
use kinedec_core::{Blocks, DEFAULT_FREE_RIDGE, FreeFitOptions};
use kinedec_learners::{FourierSpec, LearnRequest};
use serde_json::json;

pub use data::{FreeData, is_record_file, table_has_rotation};
pub use fit::FreeLearner;
use fit::{FreeRequest, HYBRID_RIDGE};

use crate::common::{check_finite, load_model, print_json, save_model};
use crate::source::Model;

/// Options of a free-observation fit and its validation (`kinedec learn --observations`).
#[derive(Debug, Clone, Args)]
#[group(skip)]
pub struct FreeArgs {
    /// The column mapping of the observations table (JSON: separator, decimal mark, which
    /// columns are the joints, position, rotation and its convention, units, standard
    /// deviations, ignored columns). Default: the plain CSV form (q1..qn, x, y, z [, qw, qx,
    /// qy, qz]; metres, radians).
    #[arg(long, value_name = "FILE")]
    pub mapping: Option<PathBuf>,

    /// Use the measured positions only, even where the table has orientations.
    #[arg(long, group = "learning")]
    pub positions_only: bool,

    /// Free fit: the highest Fourier harmonic of revolute joints (the polynomial degree of
    /// prismatic ones); 1 is exact for a rigid chain. Default 1.
    #[arg(long, group = "learning", value_name = "K", value_parser = clap::value_parser!(u16).range(1..=8))]
    pub order: Option<u16>,

    /// Free fit: the ridge toward the start (relative to each block's normal equations).
    /// Default 1e-9 (keeps the directions the data leave free where the start put them),
    /// 1e-4 for the hybrid (keeps it near the calibration where data are few).
    #[arg(long, group = "learning", value_name = "R", value_parser = parse_ridge)]
    pub ridge: Option<f64>,

    /// Free fit on poses: metres per radian on the rotation residuals (sigma_pos /
    /// sigma_rot weighs both by their precision). Default 1.
    #[arg(long, group = "learning", value_name = "M_PER_RAD", value_parser = parse_positive)]
    pub rotation_weight: Option<f64>,

    /// Free fit: weight each sample by its stated position standard deviations (the
    /// table's std_x, std_y, std_z columns or the mapping's "std").
    #[arg(long, group = "learning")]
    pub use_sigmas: bool,

    /// Free fit without a nominal robot: the most seeded random starts tried. Default 8.
    #[arg(long, group = "learning", value_name = "N", value_parser = clap::value_parser!(u16).range(1..=256))]
    pub restarts: Option<u16>,

    /// Free observations: the same joints measured twice may differ by this much (mm; the
    /// orientation by as many degrees) before the rows are refused as conflicting. Default 1.
    #[arg(long, group = "learning", value_name = "MM", value_parser = parse_positive)]
    pub duplicate_tolerance: Option<f64>,

    /// Hold out this fraction of the samples (seeded random) and report the error on them
    /// beside the training error.
    #[arg(long, group = "learning", value_name = "FRACTION", value_parser = parse_fraction)]
    pub holdout: Option<f64>,

    /// K-fold cross-validation: fit K times, each fold held out once; report the mean
    /// training and held-out errors (the saved model is fitted on all training samples).
    #[arg(long, group = "learning", value_name = "K")]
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
        requires = "learning_curve",
        group = "learning"
    )]
    pub curve_sizes: Option<Vec<usize>>,
}

impl FreeArgs {
    /// The first input or output option of a free fit given (for refusing them on the planned
    /// path; the fit's own options are request fields, refused by the request).
    pub fn first_given(&self) -> Option<&'static str> {
        [
            (self.mapping.is_some(), "--mapping"),
            (self.learning_curve.is_some(), "--learning-curve"),
        ]
        .into_iter()
        .find_map(|(given, name)| given.then_some(name))
    }
}

/// The highest `--order` of a free fit.
const MAX_FREE_ORDER: usize = 8;

/// The most `--restarts` of a free fit.
const MAX_RESTARTS: usize = 256;

/// A parser of a number option.
type Parser = fn(&str) -> Result<f64, String>;

/// Checks the free-fit fields of `request` as the command line's parsers do, so a replayed
/// request file is held to the same bounds as the options.
fn check_request(request: &LearnRequest) -> Result<()> {
    let show = |v: f64| v.to_string();
    if let Some(k) = request.order
        && !(1..=MAX_FREE_ORDER).contains(&k)
    {
        bail!("--order {k}: give 1 to {MAX_FREE_ORDER}");
    }
    if let Some(n) = request.restarts
        && !(1..=MAX_RESTARTS).contains(&n)
    {
        bail!("--restarts {n}: give 1 to {MAX_RESTARTS}");
    }
    let checks: [(&str, Option<f64>, Parser); 4] = [
        ("--ridge", request.ridge, parse_ridge),
        ("--rotation-weight", request.rotation_weight, parse_positive),
        (
            "--duplicate-tolerance",
            request.duplicate_tolerance,
            parse_positive,
        ),
        ("--holdout", request.holdout, parse_fraction),
    ];
    for (option, value, parse) in checks {
        if let Some(v) = value {
            parse(&show(v)).map_err(|e| anyhow::anyhow!("{option}: {e}"))?;
        }
    }
    Ok(())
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

/// What `learn` passes besides [`FreeArgs`] and the request.
pub struct FreeLearn<'a> {
    /// The observations file.
    pub path: &'a std::path::Path,
    /// The nominal robot, if given.
    pub nominal: Option<Model>,
    /// `--out`.
    pub out: &'a std::path::Path,
    /// Where the request is written beside `--out`.
    pub request_out: &'a std::path::Path,
}

/// Runs `kinedec learn` on free observations: `request` names the learner (`fourier`,
/// `hybrid` or `calib`, registered names) and the fit's options.
pub fn learn(args: &FreeArgs, request: &LearnRequest, run: FreeLearn<'_>) -> Result<()> {
    let Some(learner) = FreeLearner::parse(&request.learner)
        .filter(|l| kinedec_learners::by_name(l.name()).is_some())
    else {
        bail!(
            "--learner {} does not fit free observations: use fourier, hybrid or calib (or give \
             the plan's --ranges to learn from its records)",
            request.learner
        );
    };
    check_request(request)?;
    let data = FreeData::read(run.path, args.mapping.as_deref(), request.positions_only)?;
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
    let tolerance = request.duplicate_tolerance.unwrap_or(1.0);
    data.check_duplicates(tolerance * 1e-3, tolerance.to_radians())?;
    // One block per joint: the smallest blocks, so the fewest weights per sample (what a
    // rigid chain needs at order 1, and what calibration's model is converted into).
    let blocks = match (learner, request.blocks.as_deref(), request.chains) {
        (_, None, None) => Blocks::from_sizes(&vec![1; n])?,
        (FreeLearner::Calib, _, _) => bail!(
            "--learner calib calibrates the whole chain; --blocks and --chains are for fourier \
             and hybrid"
        ),
        (_, b, c) => Blocks::requested(b, c, n)?,
    };
    let mut options = FreeFitOptions::default();
    options.ridge = request.ridge.unwrap_or(match learner {
        FreeLearner::Hybrid => HYBRID_RIDGE,
        _ => DEFAULT_FREE_RIDGE,
    });
    if let Some(w) = request.rotation_weight {
        options.rotation_weight = w;
    }
    if let Some(r) = request.restarts {
        options.starts = r;
    }
    let order = request.order.unwrap_or(1);
    let seed = request.seed;
    let fit_request = FreeRequest {
        learner,
        order,
        blocks: blocks.clone(),
        options,
        weighted: request.use_sigmas,
        nominal: run.nominal,
        seed,
    };
    let all: Vec<usize> = (0..data.len()).collect();
    let holdout = match (request.holdout, &args.learning_curve) {
        (Some(f), _) => Some(f),
        (None, Some(_)) => Some(0.25),
        (None, None) => None,
    };
    let (train, test) = match holdout {
        Some(f) => {
            let (train, test) = validate::holdout_split(data.len(), f, seed)?;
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
    let fitted = fit_request.fit(&data, &train)?;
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
            "learner": learner.name(),
            "basis": "fourier",
            "order": order,
            "blocks": blocks.sizes(),
            "ridge": fit_request.options.ridge,
            "rotation_weight_m_per_rad": fit_request.options.rotation_weight,
            "weighted_by_sigmas": request.use_sigmas,
        },
        "held_joints": held.iter().map(|j| j + 1).collect::<Vec<_>>(),
        "training": training,
        "outliers": outliers,
        "out": run.out.display().to_string(),
        "request": run.request_out.display().to_string(),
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
        result["holdout"] = json!({"fraction": holdout, "test": test.len(), "seed": seed});
    }
    if let Some(k) = request.folds {
        result["cross_validation"] = validate::cross_validate(&fit_request, &data, k, seed)?;
    }
    if let (Some(svg), Some(test)) = (&args.learning_curve, &test) {
        let obs = data.observations(&train, false)?;
        let min = fit::minimum_samples(&fit_request, &obs)?;
        let sizes = validate::curve_sizes(request.curve_sizes.as_deref(), min, train.len())?;
        result["learning_curve"] =
            validate::learning_curve(&fit_request, &data, &train, test, &sizes, seed, svg)?;
    }
    check_finite(&result)?;
    save_model(&fitted.model, run.out)?;
    kinedec_core::atomic::write_atomic(run.request_out, request.to_json()?.as_bytes())
        .with_context(|| format!("cannot write the request to {}", run.request_out.display()))?;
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
