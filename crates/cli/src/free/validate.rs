//! What a user checks a free model by: held-out error beside training error (`--holdout`,
//! `--folds`), held-out error against the number of training poses (`--learning-curve`, JSON and
//! an SVG figure), and residual outliers listed by file line.

use std::path::Path;

use anyhow::{Context, Result, bail};
use kinedec_core::{Decomposed, PositionErrors, pose_errors, seeded_rng};
use kinedec_learners::AnyModel;
use plotters::prelude::*;
use rand::seq::SliceRandom;
use serde_json::{Value, json};

use super::data::FreeData;
use super::fit::FreeRequest;

/// A residual beyond this many times the median residual is listed as an outlier.
pub const OUTLIER_FACTOR: f64 = 5.0;

/// The samples `0..n` in a seeded random order (the same seed, the same order).
pub fn shuffled(n: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut seeded_rng(seed));
    order
}

/// The error JSON of `model` on the samples `indices` (`error.position_mean_mm` …): position
/// and orientation for pose data and a model that learned its orientation, positions only
/// otherwise. Also returns the per-sample position errors (m).
pub fn errors(
    model: &Decomposed<AnyModel>,
    data: &FreeData,
    indices: &[usize],
) -> Result<(Value, Vec<f64>)> {
    let obs = data.observations(indices, false)?;
    let (positions, each) = PositionErrors::of(model, &obs).with_context(|| data.source.clone())?;
    let with_orientation = !data.positions_only() && model.observed().orientation_determined();
    let value = if with_orientation {
        serde_json::to_value(pose_errors(model, &obs)?)?
    } else {
        serde_json::to_value(positions)?
    };
    Ok((value, each))
}

/// Residuals beyond [`OUTLIER_FACTOR`] × their median, by file line (and one stderr line).
pub fn outliers(data: &FreeData, indices: &[usize], residuals: &[f64]) -> Value {
    let mut sorted = residuals.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    let limit = OUTLIER_FACTOR * median;
    let rows: Vec<Value> = indices
        .iter()
        .zip(residuals)
        .filter(|&(_, &r)| median > 0.0 && r > limit)
        .map(|(&i, &r)| json!({"line": data.lines[i], "position_error_mm": r * 1e3}))
        .collect();
    if !rows.is_empty() {
        let lines: Vec<String> = rows.iter().map(|r| r["line"].to_string()).collect();
        eprintln!(
            "kinedec: {} residual outliers beyond {OUTLIER_FACTOR} × the median {:.3} mm in {}: \
             line{} {}",
            rows.len(),
            median * 1e3,
            data.source,
            if rows.len() == 1 { "" } else { "s" },
            lines.join(", ")
        );
    }
    json!({
        "threshold_mm": limit * 1e3,
        "median_mm": median * 1e3,
        "rows": rows,
    })
}

/// `--holdout FRACTION`: the held-out samples (the first `FRACTION` of the seeded order, at
/// least one) and the training samples (the rest, in file order).
pub fn holdout_split(n: usize, fraction: f64, seed: u64) -> Result<(Vec<usize>, Vec<usize>)> {
    let held = ((n as f64) * fraction).round() as usize;
    if held == 0 || held >= n {
        bail!(
            "--holdout {fraction}: holds out {held} of {n} samples; it must leave at least one \
             to test and one to train"
        );
    }
    let order = shuffled(n, seed);
    let mut test = order[..held].to_vec();
    let mut train = order[held..].to_vec();
    test.sort_unstable();
    train.sort_unstable();
    Ok((train, test))
}

/// `--folds K`: every sample held out once, in `k` folds of the seeded order; per fold the
/// training and held-out errors, and their means.
pub fn cross_validate(
    request: &FreeRequest,
    data: &FreeData,
    k: usize,
    seed: u64,
) -> Result<Value> {
    let n = data.len();
    if k < 2 || k > n {
        bail!("--folds {k}: give 2 to {n} (the number of samples)");
    }
    let order = shuffled(n, seed);
    let mut folds = Vec::with_capacity(k);
    let (mut train_sum, mut test_sum) = (0.0, 0.0);
    for f in 0..k {
        let mut test: Vec<usize> = order.iter().skip(f).step_by(k).copied().collect();
        let mut train: Vec<usize> = order
            .iter()
            .enumerate()
            .filter(|(i, _)| i % k != f)
            .map(|(_, &s)| s)
            .collect();
        test.sort_unstable();
        train.sort_unstable();
        let fitted = request
            .fit(data, &train)
            .with_context(|| format!("--folds {k}: fold {}", f + 1))?;
        let (train_err, _) = errors(&fitted.model, data, &train)?;
        let (test_err, _) = errors(&fitted.model, data, &test)?;
        train_sum += train_err["position_mean_mm"].as_f64().unwrap_or(f64::NAN);
        test_sum += test_err["position_mean_mm"].as_f64().unwrap_or(f64::NAN);
        folds.push(json!({"train": train.len(), "test": test.len(),
                          "training": train_err, "held_out": test_err}));
    }
    Ok(json!({
        "k": k,
        "training_position_mean_mm": train_sum / k as f64,
        "held_out_position_mean_mm": test_sum / k as f64,
        "folds": folds,
    }))
}

/// The training sizes of a learning curve: `sizes` when given (each within `min..=train`),
/// else about six sizes spaced geometrically from `2·min` (at the bare minimum the fit is
/// barely determined and its starts rarely agree) to `train`.
pub fn curve_sizes(sizes: Option<&[usize]>, min: usize, train: usize) -> Result<Vec<usize>> {
    if let Some(s) = sizes {
        if let Some(&bad) = s.iter().find(|&&m| m < min || m > train) {
            bail!(
                "--curve-sizes: {bad} training poses; give {min} (the fewest the model can be \
                 fitted from) to {train} (the training samples)"
            );
        }
        return Ok(s.to_vec());
    }
    if min > train {
        bail!(
            "--learning-curve: the {train} training samples are fewer than the {min} the model \
             needs"
        );
    }
    let first = (2 * min).min(train);
    let ratio = (train as f64 / first as f64).max(1.0);
    let mut out: Vec<usize> = (0..6)
        .map(|i| (first as f64 * ratio.powf(i as f64 / 5.0)).round() as usize)
        .collect();
    out.dedup();
    Ok(out)
}

/// The learning curve: for each size `m`, the model fitted on the first `m` training samples
/// of the seeded order, its training and held-out position errors; the figure is written to
/// `svg` (atomically).
pub fn learning_curve(
    request: &FreeRequest,
    data: &FreeData,
    train: &[usize],
    test: &[usize],
    sizes: &[usize],
    seed: u64,
    svg: &Path,
) -> Result<Value> {
    let order: Vec<usize> = shuffled(train.len(), seed ^ 0x5eed)
        .into_iter()
        .map(|i| train[i])
        .collect();
    let mut points = Vec::with_capacity(sizes.len());
    let mut rows = Vec::with_capacity(sizes.len());
    for &m in sizes {
        let mut subset = order[..m].to_vec();
        subset.sort_unstable();
        let fitted = request
            .fit(data, &subset)
            .with_context(|| format!("--learning-curve: {m} training poses"))?;
        let (tr, _) = errors(&fitted.model, data, &subset)?;
        let (te, _) = errors(&fitted.model, data, test)?;
        let held = te["position_mean_mm"].as_f64().unwrap_or(f64::NAN);
        points.push((
            m as f64,
            held,
            tr["position_mean_mm"].as_f64().unwrap_or(f64::NAN),
        ));
        rows.push(json!({"train": m, "training": tr, "held_out": te}));
    }
    plot(&points, request.learner.name(), svg)?;
    Ok(json!({"svg": svg.display().to_string(), "test": test.len(), "points": rows}))
}

/// Writes the learning curve as SVG: held-out and training mean position error (mm) against
/// training poses, both axes logarithmic.
fn plot(points: &[(f64, f64, f64)], learner: &str, path: &Path) -> Result<()> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 420)).into_drawing_area();
        let e = |e: &dyn std::fmt::Display| anyhow::anyhow!("cannot draw the learning curve: {e}");
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let xs = points.iter().map(|p| p.0);
        let ys = points.iter().flat_map(|p| [p.1, p.2]);
        let (x0, x1) = xs.fold((f64::INFINITY, 0f64), |(a, b), x| (a.min(x), b.max(x)));
        let (y0, y1) = ys.fold((f64::INFINITY, 0f64), |(a, b), y| (a.min(y), b.max(y)));
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("Learning curve ({learner})"), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(
                (x0 * 0.9..x1 * 1.1).log_scale(),
                (y0 * 0.8..y1 * 1.25).log_scale(),
            )
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("training poses")
            .y_desc("mean position error (mm)")
            .draw()
            .map_err(|x| e(&x))?;
        for (idx, (name, color)) in [("held out", BLUE), ("training", RED)]
            .into_iter()
            .enumerate()
        {
            let series: Vec<(f64, f64)> = points
                .iter()
                .map(|p| (p.0, if idx == 0 { p.1 } else { p.2 }))
                .collect();
            chart
                .draw_series(LineSeries::new(series.clone(), color.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
            chart
                .draw_series(
                    series
                        .into_iter()
                        .map(|p| Circle::new(p, 3, color.filled())),
                )
                .map_err(|x| e(&x))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    kinedec_core::atomic::write_atomic(path, svg.as_bytes())
        .with_context(|| format!("cannot write the learning curve to {}", path.display()))
}
