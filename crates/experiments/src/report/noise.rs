//! The noise-floor study's section: error against movements under tracker noise per method and
//! noise level (figures, a table with the fitted exponent of `error ∝ movements^b`), the
//! headline run with its command line, and `summary.json`'s `noise_floor`, all computed from
//! the result file.

use std::fmt::Write as _;

use serde::Serialize;

use super::{Align, Page, Table, mm};
use crate::Error;
use crate::config::{ExperimentKind, NoiseFloorStudy, NoiseLearner};
use crate::noise_study::{NoiseFloorResult, loglog_slope};
use crate::plot::{Series, precision_figure};
use crate::results::ResultFile;

/// `summary.json`'s `noise_floor`: the headline run and the command that reproduces it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseFloorSummary {
    /// Position noise per axis, metres.
    pub sigma_m: f64,
    /// Orientation noise per rotation-vector component, radians.
    pub sigma_rad: f64,
    /// Mean position error on the true robot, mm.
    pub mean_mm: f64,
    /// Robot movements.
    pub samples: usize,
    /// The `kinedec learn` argument list.
    pub command: Vec<String>,
}

/// Exponents within this distance of −½ count as "falling like `σ/√n`".
const SQRT_BAND: f64 = 0.1;

/// Mean over repetitions of (movements, mean error mm), min and max, per budget, for one
/// level and method; sorted by budget.
fn curve(r: &NoiseFloorResult, level: usize, method: usize) -> Vec<(f64, f64, f64, f64)> {
    let mut budgets: Vec<usize> = r
        .points
        .iter()
        .filter(|p| p.level == level && p.method == method)
        .map(|p| p.budget)
        .collect();
    budgets.sort_unstable();
    budgets.dedup();
    budgets
        .into_iter()
        .map(|b| {
            let pts: Vec<_> = r
                .points
                .iter()
                .filter(|p| p.level == level && p.method == method && p.budget == b)
                .collect();
            let n = pts.len() as f64;
            let x = pts.iter().map(|p| p.samples as f64).sum::<f64>() / n;
            let ys: Vec<f64> = pts.iter().map(|p| p.stats.position_mean_mm()).collect();
            let y = ys.iter().sum::<f64>() / n;
            let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (x, y, lo, hi)
        })
        .collect()
}

fn exponent(c: &[(f64, f64, f64, f64)]) -> Option<f64> {
    loglog_slope(&c.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>())
}

fn level_label(s: &NoiseFloorStudy, l: usize) -> String {
    let n = &s.levels[l].noise;
    format!("σ = {} mm, {}°", n.position_mm, n.orientation_deg)
}

/// The level whose noise is the headline run's (to 0.1 %), else the first.
fn goal_level(s: &NoiseFloorStudy) -> usize {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-3 * b.abs();
    s.levels
        .iter()
        .position(|l| {
            close(l.noise.position_mm * 1e-3, s.goal.sigma_m)
                && close(l.noise.orientation_deg.to_radians(), s.goal.sigma_rad)
        })
        .unwrap_or(0)
}

fn method_text(md: &mut String, s: &NoiseFloorStudy) {
    let methods: Vec<String> = s
        .methods
        .iter()
        .map(|m| {
            let learner = match &m.learner {
                NoiseLearner::Grid { basis, nodes } => {
                    format!(
                        "{} with {nodes} nodes per joint, least squares",
                        basis.label()
                    )
                }
                NoiseLearner::Gmm { components, .. } => format!("GMM, {components} components"),
            };
            format!(
                "**{}** ({learner}; blocks {:?}; {} prefix{})",
                m.label,
                m.blocks,
                if m.per_sample_prefix {
                    "per-sample"
                } else {
                    "fixed"
                },
                m.refine
                    .map(|k| format!("; joint refinement, {k} sweeps"))
                    .unwrap_or_default()
            ) + &m
                .reference_observations
                .map(|k| format!(" with {k} reference observations averaged on SE(3)"))
                .unwrap_or_default()
        })
        .collect();
    let _ = writeln!(
        md,
        "Robot: {}. Every observation carries Gaussian noise (σ per position axis and per \
         rotation-vector component, the levels below); each block's movements are uniformly \
         random in its joints and the block is fitted by least squares; models are scored on \
         {} uniform configurations of the noise-free robot, {} seeded repetition(s) per point. \
         Movement budgets {:?} are shared equally by the blocks. Joint refinement re-fits every \
         block from every movement by alternating weighted least squares on the product \
         (rotation residuals weighted by `σ_pos/σ_rot`, docs/THEORY.md §11). Methods: {}.\n",
        s.robot.label(),
        s.test_points,
        s.seeds,
        s.samples,
        methods.join("; ")
    );
}

/// Writes the section and fills `noise_floor` in the summary.
pub fn section(f: &ResultFile, r: &NoiseFloorResult, page: &mut Page<'_>) -> Result<(), Error> {
    let ExperimentKind::NoiseFloor(s) = &f.experiment.kind else {
        return Ok(());
    };
    let id = f.experiment.id.as_str();
    let mut md = String::new();
    method_text(&mut md, s);
    let gl = goal_level(s);

    // Figure 1: every method at the headline level.
    let series: Vec<Series> = s.levels[gl]
        .methods
        .iter()
        .map(|&m| Series {
            name: s.methods[m].label.clone(),
            points: curve(r, gl, m),
        })
        .collect();
    let file1 = format!("{id}_methods.svg");
    precision_figure(
        &page.out.join(&file1),
        &format!("{id}: methods at {}", level_label(s, gl)),
        "mean position error on the true robot (mm)",
        &series,
    )?;
    // Figure 2: the headline method at every level that ran it.
    let gm = s.goal.method;
    let series: Vec<Series> = (0..s.levels.len())
        .filter(|&l| s.levels[l].methods.contains(&gm))
        .map(|l| Series {
            name: level_label(s, l),
            points: curve(r, l, gm),
        })
        .collect();
    let file2 = format!("{id}_levels.svg");
    precision_figure(
        &page.out.join(&file2),
        &format!("{id}: {} at every noise level", s.methods[gm].label),
        "mean position error on the true robot (mm)",
        &series,
    )?;
    let _ = writeln!(md, "![{id} methods]({file1})\n\n![{id} levels]({file2})\n");

    // The table: per level and method, the error at each budget and the fitted exponent.
    let mut budgets = s.samples.clone();
    budgets.sort_unstable();
    let mut cols: Vec<(String, Align)> = vec![
        ("noise".into(), Align::Left),
        ("method".into(), Align::Left),
    ];
    cols.extend(
        budgets
            .iter()
            .map(|b| (format!("{b} mov. (mm)"), Align::Right)),
    );
    cols.push(("exponent b".into(), Align::Right));
    let col_refs: Vec<(&str, Align)> = cols.iter().map(|(c, a)| (c.as_str(), *a)).collect();
    let mut table = Table::new(&col_refs);
    let mut sqrt_like = Vec::new();
    for (l, level) in s.levels.iter().enumerate() {
        for &m in &level.methods {
            let c = curve(r, l, m);
            let b = exponent(&c);
            let mut row = vec![level_label(s, l), s.methods[m].label.clone()];
            row.extend(c.iter().map(|p| mm(p.1)));
            row.push(b.map_or("—".into(), |b| format!("{b:.2}")));
            table.row(row);
            if m == gm {
                sqrt_like.push((l, b));
            }
        }
    }
    let _ = writeln!(
        md,
        "Mean position error (mean over repetitions) and the exponent `b` of a least-squares \
         fit `error ∝ movements^b` over the budgets (`b = −0.5`: the error falls like \
         `σ/√movements`).\n\n{}",
        table.render()
    );

    // Verdicts.
    let g = &r.goal;
    let met = g.mean_mm < g.target_mm;
    let _ = writeln!(
        md,
        "**Headline.** With σ = {} mm per axis and {:.3}°, {} reaches a mean position error of \
         **{} mm** (orientation {:.4}°) on the true robot from {} movements: {} the {} mm goal. \
         It is reproduced by\n\n```\n{}\n```\n\nand `kinedec eval --preset {} --model \
         noise-floor.json`.\n",
        g.sigma_m * 1e3,
        g.sigma_rad.to_degrees(),
        s.methods[gm].label,
        mm(g.mean_mm),
        g.orientation_mean_deg,
        g.samples,
        if met { "below" } else { "above" },
        g.target_mm,
        g.command.join(" "),
        g.command
            .iter()
            .position(|a| a == "--preset")
            .and_then(|i| g.command.get(i + 1))
            .map_or("…", String::as_str)
    );
    let fitted: Vec<String> = sqrt_like
        .iter()
        .map(|(l, b)| {
            format!(
                "{}: {}",
                level_label(s, *l),
                b.map_or("—".into(), |b| format!("{b:.2}"))
            )
        })
        .collect();
    let exps: Vec<f64> = sqrt_like.iter().filter_map(|(_, b)| *b).collect();
    let within = exps
        .iter()
        .filter(|b| (**b + 0.5).abs() <= SQRT_BAND)
        .count();
    let mean_b = exps.iter().sum::<f64>() / exps.len().max(1) as f64;
    let _ = writeln!(
        md,
        "**Scaling.** The fitted exponents of {} are {}: mean {mean_b:.2} over {} levels, \
         within ±{SQRT_BAND} of −0.5 at {within} of them — {}.\n",
        s.methods[gm].label,
        fitted.join(", "),
        exps.len(),
        if (mean_b + 0.5).abs() <= SQRT_BAND {
            "the error falls like `σ/√movements`"
        } else {
            "the error does not fall like `σ/√movements`"
        }
    );
    // Against σ_pos at a fixed σ_rot (the headline method, largest budget): proportional to σ?
    let mut rots: Vec<f64> = s.levels.iter().map(|l| l.noise.orientation_deg).collect();
    rots.sort_by(f64::total_cmp);
    rots.dedup();
    let in_sigma: Vec<String> = rots
        .iter()
        .filter_map(|&rot| {
            let pts: Vec<(f64, f64)> = (0..s.levels.len())
                .filter(|&l| {
                    s.levels[l].noise.orientation_deg == rot && s.levels[l].methods.contains(&gm)
                })
                .filter_map(|l| {
                    curve(r, l, gm)
                        .last()
                        .map(|p| (s.levels[l].noise.position_mm, p.1))
                })
                .collect();
            let b = loglog_slope(&pts)?;
            Some(format!("{b:.2} at {rot}° ({} levels)", pts.len()))
        })
        .collect();
    if !in_sigma.is_empty() {
        let _ = writeln!(
            md,
            "Against the position noise at a fixed orientation noise (largest budget), the \
             error of {} grows with exponent {} (1: in proportion to σ).\n",
            s.methods[gm].label,
            in_sigma.join(", ")
        );
    }
    // Per method at the headline level, the largest budget: who wins and by how much.
    let largest = budgets.last().copied().unwrap_or(0);
    let mut at_largest: Vec<(usize, f64)> = s.levels[gl]
        .methods
        .iter()
        .filter_map(|&m| {
            curve(r, gl, m)
                .last()
                .filter(|_| largest > 0)
                .map(|p| (m, p.1))
        })
        .collect();
    at_largest.sort_by(|a, b| a.1.total_cmp(&b.1));
    if let (Some(best), Some(worst)) = (at_largest.first(), at_largest.last()) {
        let _ = writeln!(
            md,
            "**Methods.** At {} and {largest} movements the most precise method is {} ({} mm), \
             the least precise {} ({} mm, {:.1} times the error).{}\n",
            level_label(s, gl),
            s.methods[best.0].label,
            mm(best.1),
            s.methods[worst.0].label,
            mm(worst.1),
            worst.1 / best.1,
            gmm_verdict(s, r, gl)
        );
    }
    page.md.push_str(&md);
    page.line(
        id,
        format!(
            "{} mm from {} movements at σ = {} mm, {:.3}° ({} the {} mm goal); exponent {}",
            mm(g.mean_mm),
            g.samples,
            g.sigma_m * 1e3,
            g.sigma_rad.to_degrees(),
            if met { "below" } else { "above" },
            g.target_mm,
            sqrt_like
                .iter()
                .find(|(l, _)| *l == gl)
                .and_then(|(_, b)| *b)
                .map_or("—".into(), |b| format!("{b:.2}"))
        ),
    );
    page.summary.noise_floor = Some(NoiseFloorSummary {
        sigma_m: g.sigma_m,
        sigma_rad: g.sigma_rad,
        mean_mm: g.mean_mm,
        samples: g.samples,
        command: g.command.clone(),
    });
    Ok(())
}

/// A sentence on the GMM methods at level `l`: their exponent (a floor when near 0).
fn gmm_verdict(s: &NoiseFloorStudy, r: &NoiseFloorResult, l: usize) -> String {
    s.levels[l]
        .methods
        .iter()
        .filter(|&&m| matches!(s.methods[m].learner, NoiseLearner::Gmm { .. }))
        .filter_map(|&m| {
            let c = curve(r, l, m);
            let b = exponent(&c)?;
            let last = c.last()?;
            Some(format!(
                " {} ends at {} mm with exponent {b:.2}: {}.",
                s.methods[m].label,
                mm(last.1),
                if b > -0.25 {
                    "its error is set by the mixture's approximation, not by the noise"
                } else {
                    "its error still falls with movements"
                }
            ))
        })
        .collect()
}
