//! The IK study's section (T5): IK solutions on learned models scored on the true robot,
//! beside the models' own forward error.

use std::fmt::Write as _;

use super::{Align, Page, Table, mm, significant};
use crate::config::ExperimentKind;
use crate::results::{IkResult, ResultFile};

/// Writes the section of an IK study.
pub fn section(f: &ResultFile, r: &IkResult, page: &mut Page<'_>) {
    let id = f.experiment.id.as_str();
    let md = &mut page.md;
    if let ExperimentKind::Ik(s) = &f.experiment.kind {
        let _ = writeln!(
            md,
            "{}. {} targets: true poses `T = K(θ)` of configurations uniform in the central {:.0} % \
             of every joint's range (so reachable); full-pose Levenberg–Marquardt on the learned \
             model (`solve_ik`, {} starts, {} iterations each, orientation weighted 0.1 m/rad); \
             the solution `θ_ik` is scored on the *true* robot, `‖K(θ_ik) − T‖`. The model's \
             own forward error is on {} uniform test configurations.\n",
            s.robot.label(),
            s.targets,
            s.target_fraction * 100.0,
            s.starts,
            s.max_iterations,
            s.test_points
        );
    }
    let mut t = Table::new(&[
        ("model", Align::Left),
        ("samples", Align::Right),
        ("model mean mm", Align::Right),
        ("model 95 % mm", Align::Right),
        ("IK mean mm", Align::Right),
        ("IK 95 % mm", Align::Right),
        ("IK max mm", Align::Right),
        ("IK mean °", Align::Right),
        ("IK 95 % °", Align::Right),
        ("IK max °", Align::Right),
        ("IK / model mean", Align::Right),
        ("converged on the model", Align::Right),
    ]);
    for p in &r.points {
        let (m, k) = (&p.model, &p.true_robot);
        t.row(vec![
            p.label.clone(),
            p.samples.to_string(),
            mm(m.position_mean_mm()),
            mm(m.position_q95_mm()),
            mm(k.position_mean_mm()),
            mm(k.position_q95_mm()),
            mm(k.position_max_mm()),
            mm(k.orientation_mean_deg()),
            mm(k.orientation_q95_deg()),
            mm(k.orientation_max_deg()),
            significant(k.position_mean / m.position_mean),
            format!("{}/{}", p.converged, p.targets),
        ]);
    }
    md.push_str(&t.render());
    let ratios: Vec<f64> = r
        .points
        .iter()
        .map(|p| p.true_robot.position_mean / p.model.position_mean)
        .filter(|q| q.is_finite())
        .collect();
    if !ratios.is_empty() {
        let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(
            md,
            "The mean IK error on the true robot is {}–{} times the model's mean forward error \
             ({}).\n",
            significant(lo),
            significant(hi),
            if hi <= 1.0 {
                "never above it"
            } else {
                "above it for some model"
            }
        );
    }
    let line = r
        .points
        .iter()
        .map(|p| {
            format!(
                "{} IK error on the true robot {} mm / {}° mean (model {} mm)",
                p.label,
                mm(p.true_robot.position_mean_mm()),
                mm(p.true_robot.orientation_mean_deg()),
                mm(p.model.position_mean_mm())
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let _ = writeln!(md, "**Summary:** {line}.\n");
    page.line(id, line);
}
