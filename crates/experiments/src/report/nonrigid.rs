//! The non-rigid study's section: the arms' non-rigid effects, samples per target for every
//! learned method and for calibration, calibration on the learned models' own observations,
//! figures, and which method to use for which arm — every verdict computed from the results.

use std::fmt::Write as _;

use super::arms::slug;
use super::{Align, Page, Table, mm};
use crate::Error;
use crate::config::{ExperimentKind, NonRigidStudy};
use crate::nonrigid_study::{
    Condition, MethodCurve, MethodPoint, NonRigidArmResult, NonRigidResult,
};
use crate::plot::{Series, precision_figure};
use crate::results::ResultFile;
use kinedec_core::ErrorStats;

/// One way to model a condition's arm, for the recommendation.
struct Choice {
    name: String,
    /// Samples of the first model at the finest target, if reached.
    reaching: Option<usize>,
    /// Best mean error, mm, and its samples.
    best: (f64, usize),
}

fn choices(c: &Condition, finest: f64) -> Vec<Choice> {
    let mut out = Vec::new();
    if let Some(best) = c
        .calibration
        .iter()
        .min_by(|a, b| a.stats.position_mean.total_cmp(&b.stats.position_mean))
    {
        out.push(Choice {
            name: "calibration".into(),
            reaching: c.calibration_reaching(finest).map(|p| p.poses),
            best: (best.stats.position_mean_mm(), best.poses),
        });
    }
    for m in &c.methods {
        if let Some(best) = m
            .points
            .iter()
            .min_by(|a, b| a.stats.position_mean.total_cmp(&b.stats.position_mean))
        {
            out.push(Choice {
                name: m.name(),
                reaching: m.first_reaching(finest).map(|p| p.samples),
                best: (best.stats.position_mean_mm(), best.samples),
            });
        }
    }
    out
}

/// The cheapest choice reaching `finest`, else the most precise.
fn recommend(c: &Condition, finest: f64) -> Option<Choice> {
    let all = choices(c, finest);
    let cheapest = all
        .iter()
        .enumerate()
        .filter_map(|(i, ch)| ch.reaching.map(|s| (s, i)))
        .min();
    let i = match cheapest {
        Some((_, i)) => i,
        None => {
            all.iter()
                .enumerate()
                .min_by(|a, b| a.1.best.0.total_cmp(&b.1.best.0))?
                .0
        }
    };
    all.into_iter().nth(i)
}

/// `1234 (5⁴+5⁴)` or `— (best 0.31 mm)`.
fn samples_cell(reached: Option<(usize, String)>, best_mm: f64) -> String {
    match reached {
        Some((s, label)) => format!("{s} ({label})"),
        None => format!("— (best {} mm)", mm(best_mm)),
    }
}

fn arms_table(r: &NonRigidResult) -> String {
    let mut t = Table::new(&[
        ("arm", Align::Left),
        ("variant", Align::Left),
        ("tool displacement mean mm", Align::Right),
        ("max mm", Align::Right),
        ("nominal model error mean mm", Align::Right),
    ]);
    for a in &r.arms {
        let mut seen = Vec::new();
        for c in &a.conditions {
            if seen.contains(&c.variant) {
                continue;
            }
            seen.push(c.variant);
            t.row(vec![
                a.name.clone(),
                c.variant.label().to_owned(),
                mm(c.deflection_mean_mm),
                mm(c.deflection_max_mm),
                mm(c.nominal.position_mean_mm()),
            ]);
        }
    }
    t.render()
}

fn samples_table(r: &NonRigidResult, s: &NonRigidStudy) -> String {
    let mut cols: Vec<(String, Align)> = vec![
        ("arm".into(), Align::Left),
        ("condition".into(), Align::Left),
        ("method".into(), Align::Left),
    ];
    for t in &s.targets_mm {
        cols.push((format!("samples for {t} mm"), Align::Right));
    }
    cols.push(("best mean mm (samples)".into(), Align::Right));
    let heads: Vec<(&str, Align)> = cols.iter().map(|(h, a)| (h.as_str(), *a)).collect();
    let mut t = Table::new(&heads);
    for a in &r.arms {
        for c in &a.conditions {
            let cal_best = c
                .calibration
                .iter()
                .min_by(|x, y| x.stats.position_mean.total_cmp(&y.stats.position_mean));
            if let Some(best) = cal_best {
                let mut row = vec![
                    a.name.clone(),
                    c.label(),
                    "calibration, random poses".into(),
                ];
                for &target in &s.targets_mm {
                    row.push(samples_cell(
                        c.calibration_reaching(target)
                            .map(|p| (p.poses, "random poses".to_owned())),
                        best.stats.position_mean_mm(),
                    ));
                }
                row.push(format!(
                    "{} ({})",
                    mm(best.stats.position_mean_mm()),
                    best.poses
                ));
                t.row(row);
            }
            for m in &c.methods {
                let Some(best) = m
                    .points
                    .iter()
                    .min_by(|x, y| x.stats.position_mean.total_cmp(&y.stats.position_mean))
                else {
                    continue;
                };
                let mut row = vec![a.name.clone(), c.label(), m.name()];
                for &target in &s.targets_mm {
                    row.push(samples_cell(
                        m.first_reaching(target)
                            .map(|p| (p.samples, p.label.clone())),
                        best.stats.position_mean_mm(),
                    ));
                }
                row.push(format!(
                    "{} ({})",
                    mm(best.stats.position_mean_mm()),
                    best.samples
                ));
                t.row(row);
            }
        }
    }
    t.render()
}

fn same_observations_table(r: &NonRigidResult) -> (String, usize, usize) {
    let mut t = Table::new(&[
        ("arm", Align::Left),
        ("condition", Align::Left),
        ("learned model", Align::Left),
        ("samples", Align::Right),
        ("learned mean mm", Align::Right),
        ("calibrated mean mm", Align::Right),
    ]);
    let (mut learned_better, mut total) = (0, 0);
    for a in &r.arms {
        for c in &a.conditions {
            // Every method's last model with a calibration counts; the table shows the most
            // precise learned one of the condition.
            let mut best: Option<(&MethodCurve, &MethodPoint, &ErrorStats)> = None;
            for m in &c.methods {
                let Some((p, cal)) = m
                    .points
                    .iter()
                    .rev()
                    .find_map(|p| p.calibrated.as_ref().map(|cal| (p, cal)))
                else {
                    continue;
                };
                total += 1;
                if p.stats.position_mean < cal.position_mean {
                    learned_better += 1;
                }
                if best.is_none_or(|(_, b, _)| p.stats.position_mean < b.stats.position_mean) {
                    best = Some((m, p, cal));
                }
            }
            if let Some((m, p, cal)) = best {
                t.row(vec![
                    a.name.clone(),
                    c.label(),
                    format!("{} {}", m.name(), p.label),
                    p.samples.to_string(),
                    mm(p.stats.position_mean_mm()),
                    mm(cal.position_mean_mm()),
                ]);
            }
        }
    }
    (t.render(), learned_better, total)
}

fn figure(
    page: &Page<'_>,
    id: &str,
    a: &NonRigidArmResult,
    c: &Condition,
) -> Result<String, Error> {
    let file = format!("{id}_{}_{}.svg", slug(&a.name), slug(c.variant.label()));
    let mut series = vec![Series {
        name: "calibration (random poses)".into(),
        points: c
            .calibration
            .iter()
            .map(|p| {
                let v = p.stats.position_mean_mm();
                (p.poses as f64, v, v, v)
            })
            .collect(),
    }];
    for m in &c.methods {
        series.push(Series {
            name: m.name(),
            points: m
                .points
                .iter()
                .map(|p| {
                    let v = p.stats.position_mean_mm();
                    (p.samples as f64, v, v, v)
                })
                .collect(),
        });
    }
    precision_figure(
        &page.out.join(&file),
        &format!("{id}: {}, {}", a.name, c.label()),
        "mean position error (mm)",
        &series,
    )?;
    Ok(file)
}

/// What the calibration curve of a condition says: its error at the most poses and whether it
/// stopped improving.
fn floor(c: &Condition) -> Option<(f64, usize, bool)> {
    let n = c.calibration.len();
    let last = c.calibration.last()?;
    // Averaging noise alone would scale the error by √(n_prev / n_last); a calibration that
    // improves by less than half of that sits on a floor. The comparison is with the last
    // count of at most a quarter of the poses (each count is an independent run, so two
    // neighbouring counts differ by chance as much as by the law), else the previous one.
    let stalled = n >= 2 && {
        let prev = c.calibration[..n - 1]
            .iter()
            .rev()
            .find(|p| 4 * p.poses <= last.poses)
            .unwrap_or(&c.calibration[n - 2]);
        let noise_law = (prev.poses as f64 / last.poses as f64).sqrt();
        last.stats.position_mean > 0.5 * (1.0 + noise_law) * prev.stats.position_mean
    };
    Some((last.stats.position_mean_mm(), last.poses, stalled))
}

/// The best learned model of a condition: (mean mm, samples, method).
fn best_learned(c: &Condition) -> Option<(f64, usize, String)> {
    c.methods
        .iter()
        .flat_map(|m| m.points.iter().map(move |p| (p, m)))
        .min_by(|x, y| x.0.stats.position_mean.total_cmp(&y.0.stats.position_mean))
        .map(|(p, m)| {
            (
                p.stats.position_mean_mm(),
                p.samples,
                format!("{} {}", m.name(), p.label),
            )
        })
}

/// Writes the section of a non-rigid study.
pub fn section(f: &ResultFile, r: &NonRigidResult, page: &mut Page<'_>) -> Result<(), Error> {
    let id = f.experiment.id.as_str();
    let ExperimentKind::NonRigid(s) = &f.experiment.kind else {
        return Err(Error::BadResult {
            id: id.to_owned(),
            reason: "a non-rigid result under another study's configuration".to_owned(),
        });
    };
    let finest = s.finest_target_mm();
    let md = &mut page.md;
    let _ = writeln!(
        md,
        "Each arm is built with manufacturing errors (σ = {} mm on lengths, {}° on angles and \
         joint offsets) and simulated rigid, with joint compliance under gravity (lumped link \
         masses at the middle of each link, each joint deflected by its gravity torque over \
         its stiffness) and/or with coupled joints (`kinedec_chain::NonRigid`). The learned \
         methods sweep their node counts until {} mm or {} samples; parametric calibration \
         (`kinedec-calib`: Levenberg–Marquardt over every joint origin and the tip of the \
         *nominal* arm, unidentifiable directions removed by a truncated SVD) runs from {} \
         random poses, and again from exactly the observations of each learned model with at \
         most {} movements. {} test configurations per arm, noise-free truth.\n",
        s.manufacturing_mm,
        s.manufacturing_deg,
        finest,
        s.max_samples,
        s.calibration_poses
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        s.max_calibration_poses,
        s.test_points
    );
    md.push_str(&arms_table(r));
    md.push('\n');
    md.push_str(&samples_table(r, s));
    md.push('\n');
    let (table, learned_better, total) = same_observations_table(r);
    if total > 0 {
        let _ = writeln!(
            md,
            "On the same observations: each learned method's last model with at most {} \
             movements is calibrated from exactly its observations; per condition, the most \
             precise such learned model:\n",
            s.max_calibration_poses
        );
        md.push_str(&table);
        let _ = writeln!(
            md,
            "\nThe learned model beats the calibration of its own observations in \
             {learned_better} of {total} cases.\n"
        );
    }
    for a in &r.arms {
        for c in &a.conditions {
            if c.is_noisy() {
                continue;
            }
            let file = figure(page, id, a, c)?;
            let _ = writeln!(page.md, "![{}, {}]({file})\n", a.name, c.label());
        }
    }
    // Verdicts, per arm.
    let mut summary = Vec::new();
    let md = &mut page.md;
    for a in &r.arms {
        for c in &a.conditions {
            let Some((floor_mm, poses, stalled)) = floor(c) else {
                continue;
            };
            let learned = best_learned(c);
            let cal_fin = c.calibration_reaching(finest);
            let mut line = format!("**{}, {}**: calibration ", a.name, c.label());
            match cal_fin {
                Some(p) => {
                    let _ = write!(line, "reaches {finest} mm from {} poses", p.poses);
                }
                None => {
                    let _ = write!(
                        line,
                        "{} at {} mm from {poses} poses",
                        if stalled {
                            "stalls"
                        } else {
                            "is still improving"
                        },
                        mm(floor_mm)
                    );
                }
            }
            if let Some((l_mm, l_s, l_name)) = &learned {
                let _ = write!(
                    line,
                    "; the best learned model ({l_name}) reaches {} mm with {l_s} samples, {} \
                     the calibration's best",
                    mm(*l_mm),
                    if *l_mm
                        < floor_mm
                            .min(cal_fin.map_or(f64::INFINITY, |p| p.stats.position_mean_mm()))
                    {
                        "below"
                    } else {
                        "not below"
                    }
                );
            }
            line.push('.');
            let _ = writeln!(md, "{line}\n");
            if !c.variant.is_rigid() && !c.is_noisy() {
                summary.push(format!(
                    "{} {}: calibration floor {} mm, best learned {} mm",
                    a.name,
                    c.variant.label(),
                    mm(floor_mm),
                    learned.as_ref().map_or("—".to_owned(), |l| mm(l.0))
                ));
            }
        }
    }
    // Which method for which arm.
    let _ = writeln!(
        md,
        "### Which method for which arm\n\nThe cheapest method that reached {finest} mm in each \
         condition (the most precise one where none did):\n"
    );
    let mut t = Table::new(&[
        ("arm", Align::Left),
        ("condition", Align::Left),
        ("use", Align::Left),
        ("samples", Align::Right),
        ("mean mm", Align::Right),
    ]);
    let (mut calibrate_when, mut learn_when) = (Vec::new(), Vec::new());
    for a in &r.arms {
        for c in &a.conditions {
            let Some(ch) = recommend(c, finest) else {
                continue;
            };
            let (samples, err) = match ch.reaching {
                Some(s) => (s.to_string(), format!("≤ {finest}")),
                None => (ch.best.1.to_string(), mm(ch.best.0)),
            };
            let where_ = format!("{} ({})", a.name, c.label());
            if ch.name == "calibration" {
                calibrate_when.push(where_);
            } else {
                learn_when.push(where_);
            }
            t.row(vec![a.name.clone(), c.label(), ch.name, samples, err]);
        }
    }
    md.push_str(&t.render());
    let list = |v: &[String]| {
        if v.is_empty() {
            "in none of the conditions".to_owned()
        } else {
            format!("for {}", v.join("; "))
        }
    };
    // What the conditions show, counted.
    let noise_free: Vec<&Condition> = r
        .arms
        .iter()
        .flat_map(|a| a.conditions.iter())
        .filter(|c| !c.is_noisy())
        .collect();
    let rigid: Vec<&&Condition> = noise_free.iter().filter(|c| c.variant.is_rigid()).collect();
    let bent: Vec<&&Condition> = noise_free
        .iter()
        .filter(|c| !c.variant.is_rigid())
        .collect();
    let rigid_reached = rigid
        .iter()
        .filter(|c| c.calibration_reaching(finest).is_some())
        .count();
    let stuck = bent
        .iter()
        .filter(|c| floor(c).is_some_and(|(f, _, stalled)| stalled && f > finest))
        .count();
    let beaten = bent
        .iter()
        .filter(|c| match (floor(c), best_learned(c)) {
            (Some((f, _, _)), Some((l, _, _))) => l < f,
            _ => false,
        })
        .count();
    let _ = writeln!(
        md,
        "\nCalibrate {}. Learn {}. Noise-free, calibration reached {finest} mm on {rigid_reached} \
         of {} rigid arm(s); on the arms that are not rigid it stalled above {finest} mm in \
         {stuck} of {} condition(s), and a learned model went below the calibration's floor in \
         {beaten} of them.\n",
        list(&calibrate_when),
        list(&learn_when),
        rigid.len(),
        bent.len()
    );
    // How much of the effect calibration leaves: its floor over the mean tool displacement.
    let shares: Vec<f64> = bent
        .iter()
        .filter_map(|c| floor(c).map(|(f, _, _)| f / c.deflection_mean_mm))
        .filter(|r| r.is_finite())
        .collect();
    if !shares.is_empty() {
        let lo = shares.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = shares.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(
            md,
            "As a rule of thumb from these arms: calibration stopped at {:.0}–{:.0} % of the mean \
             tool displacement of the non-rigid effects, so on an arm whose gravity sag or \
             coupling moves the tool by `d`, expect calibration to leave an error of that share \
             of `d`, and learn when that is more than the task allows.\n",
            100.0 * lo,
            100.0 * hi
        );
    }
    page.line(id, summary.join("; "));
    Ok(())
}
