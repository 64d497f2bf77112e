//! The IK study's section (T5): IK through learned models scored on the true robot — success
//! rates, error quantiles and iterations per robot and model, a figure per robot, and verdicts
//! computed from the result file.

use std::fmt::Write as _;

use super::arms::slug;
use super::{Align, Page, Table, mm, significant};
use crate::Error;
use crate::config::{ExperimentKind, IkModel, IkStudy};
use crate::plot::{Series, precision_figure};
use crate::results::{IkPoint, IkResult, IkRobotResult, ResultFile};

/// Share of a model's targets that must be solved for it to count as dependable.
const DEPENDABLE: f64 = 0.99;

/// Below this mean forward error (mm) a model is exact to rounding: its IK-to-model error
/// ratio says nothing.
const ROUNDING_MM: f64 = 1e-6;

/// The method paragraph, from the study's configuration.
fn method(md: &mut String, s: &IkStudy) {
    let robots: Vec<String> = s
        .robots
        .iter()
        .map(|r| {
            let models = r
                .models
                .iter()
                .map(|m| match m {
                    IkModel::Grid { basis, .. } => basis.label().to_owned(),
                    IkModel::Gmm { .. } => "GMM".to_owned(),
                })
                .fold(Vec::<String>::new(), |mut v, l| {
                    if !v.contains(&l) {
                        v.push(l);
                    }
                    v
                });
            format!(
                "{} ({} models: {})",
                r.robot.name(),
                r.models.len(),
                models.join(", ")
            )
        })
        .collect();
    let _ = writeln!(
        md,
        "Robots: {}. Per robot {} targets, the true poses `T = K(θ)` of joint vectors uniform in \
         the central {:.0} % of every joint's range (so reachable). Full-pose \
         Levenberg–Marquardt on the learned model (`solve_ik`: damped, joints kept inside the \
         ranges, {} starts — the first at the middle of the ranges, the others random — {} \
         iterations each, orientation weighted 0.1 m/rad); the solution `θ_ik` is moved on the \
         *true* robot, and the target counts as **solved** when `‖t(K(θ_ik)) − t(T)‖ < {} mm` \
         and the orientation error is below {}°. Each model's own forward error is on {} \
         uniform test configurations. Iterations count Jacobian evaluations over all starts of \
         a target.\n",
        robots.join("; "),
        s.targets,
        s.target_fraction * 100.0,
        s.starts,
        s.max_iterations,
        s.success.position_mm,
        s.success.orientation_deg,
        s.test_points
    );
}

/// A share in percent with sensible digits.
fn percent(part: usize, whole: usize) -> String {
    let p = 100.0 * part as f64 / whole.max(1) as f64;
    if p == 100.0 || p == 0.0 || (10.0..90.0).contains(&p) {
        format!("{p:.0} %")
    } else {
        format!("{p:.1} %")
    }
}

fn solved_share(p: &IkPoint) -> f64 {
    p.successes as f64 / p.targets.max(1) as f64
}

/// One figure per robot: the median IK position error on the true robot against samples, with
/// a bar up to the 99 % quantile, one curve per learner and method.
fn figure(page: &Page<'_>, id: &str, r: &IkRobotResult) -> Result<String, Error> {
    let file = format!("{id}_{}.svg", slug(&r.name));
    let mut series: Vec<Series> = Vec::new();
    for p in &r.points {
        let name = format!("{}, {}", p.learner, p.method);
        let point = (
            p.samples as f64,
            p.position_mm.q50,
            p.position_mm.q50,
            p.position_mm.q99,
        );
        match series.iter_mut().find(|s| s.name == name) {
            Some(s) => s.points.push(point),
            None => series.push(Series {
                name,
                points: vec![point],
            }),
        }
    }
    for s in &mut series {
        s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    precision_figure(
        &page.out.join(&file),
        &format!("{id}: IK on {}, error on the true robot", r.name),
        "IK position error on the true robot (mm), median and 99 %",
        &series,
    )?;
    Ok(file)
}

fn table(r: &IkRobotResult) -> String {
    let mut t = Table::new(&[
        ("model", Align::Left),
        ("samples", Align::Right),
        ("model mean mm", Align::Right),
        ("solved", Align::Right),
        ("IK median mm", Align::Right),
        ("IK 90 % mm", Align::Right),
        ("IK 99 % mm", Align::Right),
        ("IK max mm", Align::Right),
        ("IK median °", Align::Right),
        ("IK 99 % °", Align::Right),
        ("iterations mean / max", Align::Right),
        ("starts mean", Align::Right),
        ("converged on the model", Align::Right),
    ]);
    for p in &r.points {
        let (q, o) = (&p.position_mm, &p.orientation_deg);
        t.row(vec![
            p.label.clone(),
            p.samples.to_string(),
            mm(p.model.position_mean_mm()),
            format!("{} ({})", p.successes, percent(p.successes, p.targets)),
            mm(q.q50),
            mm(q.q90),
            mm(q.q99),
            mm(q.max),
            mm(o.q50),
            mm(o.q99),
            format!("{:.1} / {:.0}", p.iterations.mean, p.iterations.max),
            format!("{:.2}", p.starts.mean),
            format!("{}/{}", p.converged, p.targets),
        ]);
    }
    t.render()
}

/// The verdict sentences of one robot, computed from its points.
fn robot_verdicts(r: &IkRobotResult) -> Vec<String> {
    let mut v = Vec::new();
    let best = r.points.iter().max_by(|a, b| {
        solved_share(a)
            .total_cmp(&solved_share(b))
            .then(b.samples.cmp(&a.samples))
    });
    if let Some(b) = best {
        v.push(format!(
            "on {} the most targets are solved through {}: {} of {} ({}) from {} samples",
            r.name,
            b.label,
            b.successes,
            b.targets,
            percent(b.successes, b.targets),
            b.samples
        ));
    }
    // Per learner and method (in the order the study lists them): the cheapest dependable model.
    let mut families: Vec<(String, Option<&IkPoint>)> = Vec::new();
    for p in &r.points {
        let name = format!("{} {}", p.learner, p.method);
        let ok = (solved_share(p) >= DEPENDABLE).then_some(p);
        match families.iter_mut().find(|(n, _)| *n == name) {
            Some((_, best)) => {
                if ok.is_some_and(|p| best.is_none_or(|b| p.samples < b.samples)) {
                    *best = ok;
                }
            }
            None => families.push((name, ok)),
        }
    }
    let reached: Vec<String> = families
        .iter()
        .filter_map(|(_, b)| b.map(|b| format!("{} ({} samples)", b.label, b.samples)))
        .collect();
    let missed: Vec<&str> = families
        .iter()
        .filter(|(_, b)| b.is_none())
        .map(|(n, _)| n.as_str())
        .collect();
    v.push(match (reached.is_empty(), missed.is_empty()) {
        (true, _) => format!("no model solves {:.0} % of the targets", DEPENDABLE * 100.0),
        (false, true) => format!(
            "at least {:.0} % solved, from the fewest samples per learner: {}",
            DEPENDABLE * 100.0,
            reached.join(", ")
        ),
        (false, false) => format!(
            "at least {:.0} % solved, from the fewest samples per learner: {}; by no {} model",
            DEPENDABLE * 100.0,
            reached.join(", "),
            missed.join(" or ")
        ),
    });
    let none: Vec<&str> = r
        .points
        .iter()
        .filter(|p| p.successes == 0)
        .map(|p| p.label.as_str())
        .collect();
    if !none.is_empty() {
        v.push(format!(
            "{} solve{} no target: {} model error is above the bound",
            none.join(", "),
            if none.len() == 1 { "s" } else { "" },
            if none.len() == 1 { "its" } else { "their" }
        ));
    }
    v
}

/// Whether the solver, not the model, is what fails: per model, the share of targets whose
/// solve met its tolerance on the model.
fn solver_verdict(r: &IkResult) -> String {
    let all: Vec<&IkPoint> = r.robots.iter().flat_map(|rb| &rb.points).collect();
    let weak: Vec<String> = all
        .iter()
        .filter(|p| (p.converged as f64) < DEPENDABLE * p.targets as f64)
        .map(|p| format!("{} ({})", p.label, percent(p.converged, p.targets)))
        .collect();
    let (c, n) = all
        .iter()
        .fold((0, 0), |(c, n), p| (c + p.converged, n + p.targets));
    if weak.is_empty() {
        format!(
            "The solver met its tolerance on the model for {c} of {n} solves (at least {:.0} % \
             for every model), so a target missed on the true robot is missed through the \
             model's forward error, not the solver",
            DEPENDABLE * 100.0
        )
    } else {
        format!(
            "The solver met its tolerance on the model for {c} of {n} solves; below {:.0} % for \
             {} — there the learned map has no exact preimage of the target inside the ranges \
             or the solver stalled, and the true-robot error shows which it cost",
            DEPENDABLE * 100.0,
            weak.join(", ")
        )
    }
}

/// Writes the section of an IK study.
pub fn section(f: &ResultFile, r: &IkResult, page: &mut Page<'_>) -> Result<(), Error> {
    let id = f.experiment.id.as_str();
    if let ExperimentKind::Ik(s) = &f.experiment.kind {
        method(&mut page.md, s);
    }
    let mut summary = Vec::new();
    for rb in &r.robots {
        let file = figure(page, id, rb)?;
        let _ = writeln!(page.md, "### {}\n", rb.name);
        page.md.push_str(&table(rb));
        let _ = writeln!(
            page.md,
            "\n![{id}: IK on {}, error on the true robot]({file})\n",
            rb.name
        );
        let v = robot_verdicts(rb);
        let _ = writeln!(page.md, "{}.\n", capitalised(&v.join("; ")));
        summary.push(format!("{}; {}", v[0], v[1]));
    }
    let ratios: Vec<f64> = r
        .robots
        .iter()
        .flat_map(|rb| &rb.points)
        .filter(|p| p.model.position_mean_mm() >= ROUNDING_MM)
        .map(|p| p.true_robot.position_mean / p.model.position_mean)
        .filter(|q| q.is_finite())
        .collect();
    if !ratios.is_empty() {
        let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(
            page.md,
            "The mean IK error on the true robot is {}–{} times the model's mean forward error \
             ({}; models exact to rounding, below {ROUNDING_MM:.0e} mm, left out).\n",
            significant(lo),
            significant(hi),
            if hi <= 1.0 {
                "never above it"
            } else {
                "above it for some model"
            }
        );
    }
    let _ = writeln!(page.md, "{}.\n", solver_verdict(r));
    let line = summary.join("; ");
    let _ = writeln!(page.md, "**Summary:** {}.\n", capitalised(&line));
    page.line(id, line);
    Ok(())
}

/// `s` with its first letter in upper case.
fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or_else(String::new, |f| f.to_uppercase().chain(c).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Method;
    use crate::results::Quantiles;
    use kinedec_core::ErrorStats;

    fn point(label: &str, samples: usize, successes: usize, converged: usize) -> IkPoint {
        let stats = ErrorStats::from_errors(&[1e-3], &[1e-3]).expect("stats");
        let q = Quantiles::of(&[1.0]);
        IkPoint {
            label: label.into(),
            learner: "PSOM".into(),
            method: Method::Decomposition,
            samples,
            model: stats,
            true_robot: stats,
            position_mm: q,
            orientation_deg: q,
            iterations: q,
            starts: q,
            model_residual_mean_mm: 0.0,
            converged,
            successes,
            targets: 100,
        }
    }

    #[test]
    fn verdicts_follow_the_success_counts() {
        let r = IkRobotResult {
            name: "arm".into(),
            dof: 4,
            points: vec![
                point("a", 500, 0, 100),
                point("b", 2000, 100, 100),
                point("c", 1000, 99, 100),
            ],
        };
        let v = robot_verdicts(&r);
        assert!(
            v[0].contains("through b: 100 of 100 (100 %) from 2000"),
            "{v:?}"
        );
        assert!(v[1].ends_with("per learner: c (1000 samples)"), "{v:?}");
        assert!(v[2].starts_with("a solves no target"), "{v:?}");
        let mut mixed = r.clone();
        mixed.points[0].learner = "GMM".into();
        let v = robot_verdicts(&mixed);
        assert!(
            v[1].ends_with("c (1000 samples); by no GMM decomposition model"),
            "{v:?}"
        );
        let mut worse = r.clone();
        worse.points[1].successes = 50;
        worse.points[2].successes = 98;
        let v = robot_verdicts(&worse);
        assert!(v[1].contains("no model solves 99 %"), "{v:?}");
        let all = IkResult { robots: vec![r] };
        assert!(solver_verdict(&all).contains("not the solver"));
        let mut stalls = all.clone();
        stalls.robots[0].points[0].converged = 90;
        assert!(solver_verdict(&stalls).contains("below 99 % for a (90.0 %)"));
    }
}
