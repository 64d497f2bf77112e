//! R1's section: the real UR10's table, learning curves, transfer and goals, with the
//! paragraph computed from the run.

use std::fmt::Write as _;

use crate::Error;
use crate::config::ExperimentKind;
use crate::plot::{Series, precision_figure};
use crate::real_study::RealArmResult;
use crate::real_study::models::ModelKind;
use crate::results::ResultFile;

use super::{Align, Page, Table, mm};

/// Writes the section.
pub fn section(f: &ResultFile, r: &RealArmResult, page: &mut Page<'_>) -> Result<(), Error> {
    let ExperimentKind::RealArm(s) = &f.experiment.kind else {
        return Ok(());
    };
    let id = f.experiment.id.as_str();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "A real Universal Robots UR10 measured by a laser tracker about 3 m away (`{}`, read as \
         it is through `{}`): {} rows; rows whose 0-based index is {} modulo {} are the test set \
         ({} rows), the other {} the training set, and a learning curve takes the first `n` \
         training rows in file order. Every error is held out, against the tracker's \
         measurement of the probe, positions only except where orientations are stated. \
         Calibration is `kinedec-calib`'s Levenberg–Marquardt over the nominal UR10 DH chain \
         from a closed-form alignment of the tracker frame; the learned models are products of \
         six one-joint Fourier blocks of order {} fitted jointly (`kinedec_core::fit_free`); \
         the residual is kernel ridge regression in `(cos θ, sin θ)` of the joints \
         (`kinedec_learners::KernelRidgeSpec`, hyper-parameters by leave-one-out on at most {} \
         rows).\n",
        s.data,
        s.mapping,
        r.rows,
        s.test_offset,
        s.test_every,
        r.test,
        r.training,
        s.fourier_order,
        s.kernel_selection
    );
    let table = r.table();
    let mut t = Table::new(&[
        ("model", Align::Left),
        ("nominal", Align::Left),
        ("mean (mm)", Align::Right),
        ("95 % (mm)", Align::Right),
        ("max (mm)", Align::Right),
        ("orientation (°)", Align::Right),
        ("fit (s)", Align::Right),
        ("how the fit went", Align::Left),
    ]);
    for row in &table {
        t.row(vec![
            row.model.label().to_owned(),
            if row.nominal { "yes" } else { "no" }.to_owned(),
            format!("{:.3}", row.held_out.mean_mm),
            format!("{:.3}", row.held_out.p95_mm),
            format!("{:.3}", row.held_out.max_mm),
            row.held_out
                .orientation_mean_deg
                .map_or("—".into(), |d| format!("{d:.3}")),
            format!("{:.1}", row.fit_s),
            row.note.clone(),
        ]);
    }
    let largest = table.first().map_or(0, |r| r.samples);
    let _ = writeln!(md, "Held-out errors from {largest} training poses:\n");
    md.push_str(&t.render());
    md.push('\n');

    // The paragraph.
    let best = table
        .iter()
        .min_by(|a, b| a.held_out.mean_mm.total_cmp(&b.held_out.mean_mm));
    let calib = table.iter().find(|r| r.model == ModelKind::Calibration);
    let best_calib = table
        .iter()
        .filter(|r| {
            matches!(
                r.model,
                ModelKind::Calibration | ModelKind::CalibrationGravity
            )
        })
        .min_by(|a, b| a.held_out.mean_mm.total_cmp(&b.held_out.mean_mm));
    let free = table
        .iter()
        .find(|r| r.model == ModelKind::LearnedNoNominal);
    if let (Some(best), Some(calib), Some(bc), Some(free)) = (best, calib, best_calib, free) {
        let _ = write!(
            md,
            "**Result.** From {largest} poses the most accurate model is *{}* at {:.3} mm \
             held-out mean, {:.0} % below the best rigid-chain calibration (*{}*, {:.3} mm). \
             Without any nominal model, the learned product reaches {:.3} mm against \
             calibration's {:.3} mm ({:+.0} %). ",
            best.model.label(),
            best.held_out.mean_mm,
            100.0 * (1.0 - best.held_out.mean_mm / bc.held_out.mean_mm),
            bc.model.label(),
            bc.held_out.mean_mm,
            free.held_out.mean_mm,
            calib.held_out.mean_mm,
            100.0 * (free.held_out.mean_mm / calib.held_out.mean_mm - 1.0)
        );
    }
    // Sample efficiency: the smallest size at which the learned model is within 5 % of
    // calibration at the same size.
    let at = |kind: ModelKind, n: usize| {
        r.models
            .iter()
            .find(|m| m.model == kind && m.samples == n)
            .map(|m| m.held_out.mean_mm)
    };
    let sizes: Vec<usize> = s.curve.clone();
    let catch_up = sizes.iter().find(|&&n| {
        matches!((at(ModelKind::LearnedNoNominal, n), at(ModelKind::Calibration, n)),
            (Some(l), Some(c)) if l <= 1.05 * c)
    });
    match catch_up {
        Some(n) => {
            let _ = write!(
                md,
                "The model-free route is within 5 % of calibration from {n} training poses on; "
            );
        }
        None => {
            let _ = write!(
                md,
                "At no size of the curve is the model-free route within 5 % of calibration; "
            );
        }
    }
    let smallest = sizes[0];
    match (
        at(ModelKind::Calibration, smallest),
        at(ModelKind::LearnedNoNominal, smallest),
    ) {
        (Some(c), Some(l)) => {
            let _ = write!(
                md,
                "at the smallest size ({smallest}) calibration has {c:.3} mm against {l:.3} mm \
                 learned. "
            );
        }
        (Some(c), None) => {
            let _ = write!(
                md,
                "at the smallest size ({smallest}) calibration has {c:.3} mm and the model-free \
                 fit refuses (no start it could trust; listed below the curves). "
            );
        }
        _ => {}
    }
    md.push_str(
        "A global model (calibrated chain or Fourier product) leaves a residual that is local in \
         the joints; the kernel-ridge residual takes part of it up. This split interleaves the test rows in \
         time with the training rows, which favours a local learner: its neighbours were \
         measured minutes apart.\n\n",
    );

    // Goals.
    let mut g = Table::new(&[
        ("goal", Align::Left),
        ("model", Align::Left),
        ("held-out mean (mm)", Align::Right),
        ("goal (mm)", Align::Right),
        ("holds", Align::Left),
    ]);
    for c in &r.goals {
        g.row(vec![
            c.what.clone(),
            c.model.label().to_owned(),
            format!("{:.3}", c.value_mm),
            format!("{:.3}", c.goal_mm),
            if c.holds { "yes" } else { "**no**" }.to_owned(),
        ]);
    }
    md.push_str(&g.render());
    md.push('\n');

    // Learning curves.
    let series: Vec<Series> = ModelKind::ALL
        .iter()
        .filter_map(|&kind| {
            let points: Vec<(f64, f64, f64, f64)> = r
                .models
                .iter()
                .filter(|m| m.model == kind)
                .map(|m| {
                    let v = m.held_out.mean_mm;
                    (m.samples as f64, v, v, v)
                })
                .collect();
            (points.len() > 1).then(|| Series {
                name: kind.label().to_owned(),
                points,
            })
        })
        .collect();
    let file = format!("{id}_learning_curves.svg");
    precision_figure(
        &page.out.join(&file),
        &format!("{id}: the real UR10, held-out mean against training poses"),
        "held-out mean position error (mm)",
        &series,
    )?;
    let _ = writeln!(md, "![learning curves]({file})\n");
    let mut c = Table::new(
        &std::iter::once(("model", Align::Left))
            .chain(sizes.iter().map(|_| ("", Align::Right)))
            .collect::<Vec<_>>(),
    );
    c.row(
        std::iter::once("training poses →".to_owned())
            .chain(sizes.iter().map(|n| n.to_string()))
            .collect(),
    );
    for kind in ModelKind::ALL {
        c.row(
            std::iter::once(kind.label().to_owned())
                .chain(sizes.iter().map(|&n| {
                    at(kind, n).map_or_else(
                        || {
                            if r.refused.iter().any(|x| x.model == kind && x.samples == n) {
                                "refused".into()
                            } else {
                                "—".into()
                            }
                        },
                        mm,
                    )
                }))
                .collect(),
        );
    }
    let _ = writeln!(md, "Held-out mean (mm) against training poses:\n");
    md.push_str(&c.render());
    md.push('\n');
    for x in &r.refused {
        let _ = writeln!(
            md,
            "- *{}* from {} poses refused: {}",
            x.model.label(),
            x.samples,
            x.reason
        );
    }
    if !r.refused.is_empty() {
        md.push('\n');
    }

    // Transfer.
    if !r.transfer.is_empty() {
        let _ = writeln!(
            md,
            "**Transfer.** Other campaigns of the same robot with the tracker elsewhere: only \
             the tracker ← base transform is re-fitted (the rigid alignment of a model's \
             predictions with the new measurements) from poses chosen by farthest-point \
             sampling in `(cos θ, sin θ)` joint space starting at the first row; the models \
             are those of the {largest}-pose table, the errors those of the other rows.\n"
        );
        let mut tt = Table::new(&[
            ("placement", Align::Left),
            ("model", Align::Left),
            ("poses fitted", Align::Right),
            ("rows predicted", Align::Right),
            ("mean (mm)", Align::Right),
            ("95 % (mm)", Align::Right),
            ("max (mm)", Align::Right),
        ]);
        for row in &r.transfer {
            tt.row(vec![
                row.label.clone(),
                row.model.label().to_owned(),
                row.fit_rows.len().to_string(),
                row.predicted.count.to_string(),
                format!("{:.3}", row.predicted.mean_mm),
                format!("{:.3}", row.predicted.p95_mm),
                format!("{:.3}", row.predicted.max_mm),
            ]);
        }
        md.push_str(&tt.render());
        md.push('\n');
        transfer_paragraph(&mut md, r);
    }
    if !s.references.is_empty() {
        let _ = writeln!(
            md,
            "Against independent reference figures on the same split:\n"
        );
        let mut rt = Table::new(&[
            ("model", Align::Left),
            ("training poses", Align::Right),
            ("reference (mm)", Align::Right),
            ("source", Align::Left),
            ("ours (mm)", Align::Right),
        ]);
        for x in &s.references {
            rt.row(vec![
                x.model.label().to_owned(),
                x.samples.to_string(),
                format!("{:.3}", x.mean_mm),
                x.source.clone(),
                at(x.model, x.samples).map_or("—".into(), |v| format!("{v:.3}")),
            ]);
        }
        md.push_str(&rt.render());
        md.push('\n');
    }
    let held = r.goals.iter().filter(|g| g.holds).count();
    page.line(
        id,
        format!(
            "real UR10: best {} at {:.3} mm held-out from {largest} poses; {held} of {} goals hold",
            best.map_or("—", |b| b.model.label()),
            best.map_or(f64::NAN, |b| b.held_out.mean_mm),
            r.goals.len()
        ),
    );
    page.md.push_str(&md);
    Ok(())
}

/// Which model carries best to each placement, against the placed nominal model, and what the
/// residual adds there.
fn transfer_paragraph(md: &mut String, r: &RealArmResult) {
    let mut labels: Vec<&str> = r.transfer.iter().map(|t| t.label.as_str()).collect();
    labels.dedup();
    for label in labels {
        let rows: Vec<_> = r.transfer.iter().filter(|t| t.label == label).collect();
        let find = |kind: ModelKind| {
            rows.iter()
                .find(|t| t.model == kind)
                .map(|t| t.predicted.mean_mm)
        };
        let Some(best) = rows
            .iter()
            .min_by(|a, b| a.predicted.mean_mm.total_cmp(&b.predicted.mean_mm))
        else {
            continue;
        };
        let _ = write!(
            md,
            "On {label} the best carried model is *{}* at {:.3} mm",
            best.model.label(),
            best.predicted.mean_mm
        );
        if let Some(nominal) = find(ModelKind::NominalFrames) {
            let _ = write!(
                md,
                " (the nominal model placed by the same rule: {nominal:.3} mm)"
            );
        }
        if let (Some(free), Some(calib)) = (
            find(ModelKind::LearnedNoNominal),
            find(ModelKind::Calibration),
        ) {
            let _ = write!(
                md,
                "; the model learned without a nominal has {free:.3} mm against calibration's \
                 {calib:.3} mm"
            );
        }
        for (with, without) in [
            (ModelKind::CalibrationResidual, ModelKind::Calibration),
            (ModelKind::HybridResidual, ModelKind::Hybrid),
        ] {
            if let (Some(a), Some(b)) = (find(with), find(without)) {
                let _ = write!(
                    md,
                    "; *{}* changes the mean by {:+.3} mm",
                    with.label(),
                    a - b
                );
            }
        }
        md.push_str(".\n\n");
    }
    md.push_str(
        "A residual fitted on Series C corrects only near Series C's configurations (its kernel \
         decays over its length scale in joint space), so it changes little where another \
         campaign's poses lie elsewhere; a learned product whose blocks are free affine maps \
         fits Series C's configurations and need not extrapolate to other regions as a rigid \
         chain does.\n\n",
    );
}
