//! The published-arms section (T6): per arm a figure of mean error against samples, one table
//! of the samples each curve needs for the target errors, and the verdicts computed from it.

use std::fmt::Write as _;

use super::{Align, Page, Table, mm, significant};
use crate::Error;
use crate::arms_study::curve_name;
use crate::config::{ArmsStudy, ExperimentKind, GridBasis};
use crate::plot::{Series, precision_figure};
use crate::results::{ArmResult, ArmSeries, ArmsResult, ResultFile};

/// A file-name form of an arm's name: `Franka Panda` → `franka-panda`.
pub fn slug(name: &str) -> String {
    let mut s = String::new();
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            s.push(c.to_ascii_lowercase());
        } else if !s.ends_with('-') {
            s.push('-');
        }
    }
    s.trim_matches('-').to_owned()
}

/// `1 mm`, `0.1 mm`.
fn target(t: f64) -> String {
    format!("{t} mm")
}

/// The samples of the first model reaching `t`, or why there is none.
fn cell(s: &ArmSeries, t: f64, budget: usize) -> String {
    match s.first_reaching(t) {
        Some(p) => format!("{} ({})", p.samples, p.label),
        None if s.over_budget.is_some() => format!("not reached within {budget} samples"),
        None => "not reached by the sweep".to_owned(),
    }
}

/// The method, from the study's configuration.
fn method(md: &mut String, s: &ArmsStudy) {
    let blocks: Vec<String> = s
        .blocks
        .iter()
        .map(|&d| match d {
            1 => "the single map".to_owned(),
            d => format!("{d} blocks"),
        })
        .collect();
    let targets: Vec<String> = s.targets_mm.iter().map(|&t| target(t)).collect();
    let _ = writeln!(
        md,
        "Each arm is loaded from its URDF (`kinedec-chain`) and moved only inside the study's \
         ranges: every rotary joint ±{}° about the middle of its limits (about 0 for a \
         continuous joint, clipped to the limits), every prismatic joint the central {:.0} % of \
         its travel. The core sees the arm only as a robot that moves and reports the flange \
         pose. Learned: {}, with blocks of adjacent joints by the paper's recursive rule \
         (`Blocks::paper_rule`: the first block gets ⌈n/d⌉ joints, the rest is split the same \
         way). Each curve raises the nodes per joint until the mean position error on {} \
         uniform random test configurations reaches {} or the next model would need more than \
         {} movements (the size budget, so the single map's 6–7-joint grids stay affordable). \
         The PSOM puts its equidistant nodes on every joint, prismatic ones included; the \
         trigonometric basis puts them on the rotary joints and gives a prismatic joint a linear \
         axis of 2 nodes, on which the kinematics is exactly linear (docs/THEORY.md §8). \
         \"Samples for\" a target is the movement count of the first model of the curve that \
         reaches it.\n",
        s.range_deg,
        s.prismatic_fraction * 100.0,
        blocks.join(", "),
        s.test_points,
        targets.join(" and "),
        s.max_samples
    );
}

/// One figure per arm: mean error against samples, one curve per basis and split.
fn figure(page: &Page<'_>, id: &str, a: &ArmResult) -> Result<String, Error> {
    let file = format!("{id}_{}.svg", slug(&a.name));
    let series: Vec<Series> = a
        .series
        .iter()
        .filter(|s| !s.points.is_empty())
        .map(|s| Series {
            name: format!("{}, {}", s.basis.label(), curve_name(s)),
            points: s
                .points
                .iter()
                .map(|p| {
                    let m = p.stats.position_mean_mm();
                    (p.samples as f64, m, m, m)
                })
                .collect(),
        })
        .collect();
    precision_figure(
        &page.out.join(&file),
        &format!("{id}: {}, mean position error against samples", a.name),
        "mean position error (mm)",
        &series,
    )?;
    Ok(file)
}

/// `12` (one value, or all equal) or `12–40` and the median of a list of ratios.
fn spread(ratios: &mut [f64]) -> (String, Option<String>) {
    ratios.sort_by(f64::total_cmp);
    let n = ratios.len();
    let (lo, hi) = (ratios[0], ratios[n - 1]);
    if significant(lo) == significant(hi) {
        return (significant(lo), None);
    }
    let median = if n % 2 == 1 {
        ratios[n / 2]
    } else {
        0.5 * (ratios[n / 2 - 1] + ratios[n / 2])
    };
    (
        format!("{}–{}", significant(lo), significant(hi)),
        Some(significant(median)),
    )
}

/// The verdict sentences, one per basis and target: how many arms each split reaches the
/// target on, and how many times fewer samples than the single map each decomposition needs.
pub fn verdicts(r: &ArmsResult, s: &ArmsStudy) -> Vec<String> {
    let arms = r.arms.len();
    let mut out = Vec::new();
    let mut bases: Vec<GridBasis> = Vec::new();
    for a in &r.arms {
        for c in &a.series {
            if !bases.contains(&c.basis) {
                bases.push(c.basis);
            }
        }
    }
    for basis in bases {
        for &t in &s.targets_mm {
            let mut parts = Vec::new();
            for &d in &s.blocks {
                let curves: Vec<(&ArmSeries, Option<&ArmSeries>)> = r
                    .arms
                    .iter()
                    .filter_map(|a| {
                        let find = |n: usize| {
                            a.series
                                .iter()
                                .find(|c| c.basis == basis && c.blocks.len() == n)
                        };
                        find(d).map(|c| (c, find(1)))
                    })
                    .collect();
                let reached = curves
                    .iter()
                    .filter(|(c, _)| c.first_reaching(t).is_some())
                    .count();
                let name = if d == 1 {
                    "the single map".to_owned()
                } else {
                    format!("{d} blocks")
                };
                let mut part = format!("by {name} on {reached} of {arms} arms");
                if d > 1 {
                    let mut ratios: Vec<f64> = curves
                        .iter()
                        .filter_map(|(c, single)| {
                            let nd = c.first_reaching(t)?.samples as f64;
                            let ns = (*single)?.first_reaching(t)?.samples as f64;
                            Some(ns / nd)
                        })
                        .collect();
                    let only_decomposed = curves
                        .iter()
                        .filter(|(c, single)| {
                            c.first_reaching(t).is_some()
                                && single.is_some_and(|sg| sg.first_reaching(t).is_none())
                        })
                        .count();
                    let mut notes = Vec::new();
                    if !ratios.is_empty() {
                        let n = ratios.len();
                        let (range, median) = spread(&mut ratios);
                        notes.push(format!(
                            "{range} times fewer samples than the single map{} on the {} where \
                             both reach it",
                            median.map_or(String::new(), |m| format!(" (median {m})")),
                            if n == 1 {
                                "one arm".to_owned()
                            } else {
                                format!("{n} arms")
                            }
                        ));
                    }
                    if only_decomposed > 0 {
                        notes.push(format!(
                            "on {only_decomposed} of them the single map does not reach it \
                             within {} samples",
                            s.max_samples
                        ));
                    }
                    if !notes.is_empty() {
                        let _ = write!(part, " ({})", notes.join("; "));
                    }
                }
                parts.push(part);
            }
            let last = parts.pop().unwrap_or_default();
            let joined = if parts.is_empty() {
                last
            } else {
                format!("{} and {last}", parts.join(", "))
            };
            out.push(format!(
                "With the {}, {} is reached {joined}",
                basis.label(),
                target(t)
            ));
        }
    }
    out
}

/// Writes the section of a published-arms study.
pub fn section(f: &ResultFile, r: &ArmsResult, page: &mut Page<'_>) -> Result<(), Error> {
    let id = f.experiment.id.as_str();
    let ExperimentKind::Arms(s) = &f.experiment.kind else {
        return Err(Error::BadResult {
            id: id.to_owned(),
            reason: "an arms result under another study's configuration".to_owned(),
        });
    };
    method(&mut page.md, s);
    let mut arms = Table::new(&[
        ("arm", Align::Left),
        ("URDF", Align::Left),
        ("joints", Align::Right),
        ("prismatic", Align::Right),
        ("continuous", Align::Right),
    ]);
    for a in &r.arms {
        let count = |k: &str| a.joints.iter().filter(|j| j.kind == k).count();
        arms.row(vec![
            a.name.clone(),
            format!("`{}`", a.urdf),
            a.joints.len().to_string(),
            count("prismatic").to_string(),
            count("continuous").to_string(),
        ]);
    }
    page.md.push_str(&arms.render());
    let mut columns: Vec<(String, Align)> = vec![
        ("arm".into(), Align::Left),
        ("basis".into(), Align::Left),
        ("model".into(), Align::Left),
    ];
    for &t in &s.targets_mm {
        columns.push((format!("samples for {}", target(t)), Align::Right));
    }
    columns.push(("last model".into(), Align::Left));
    columns.push(("its samples".into(), Align::Right));
    columns.push(("its mean mm".into(), Align::Right));
    let refs: Vec<(&str, Align)> = columns.iter().map(|(c, a)| (c.as_str(), *a)).collect();
    let mut t = Table::new(&refs);
    let mut figures = Vec::new();
    for a in &r.arms {
        for c in &a.series {
            let mut row = vec![a.name.clone(), c.basis.label().to_owned(), curve_name(c)];
            for &tg in &s.targets_mm {
                row.push(cell(c, tg, s.max_samples));
            }
            match c.points.last() {
                Some(p) => {
                    row.push(p.label.clone());
                    row.push(p.samples.to_string());
                    row.push(mm(p.stats.position_mean_mm()));
                }
                None => row.extend(["—".to_owned(), "—".to_owned(), "—".to_owned()]),
            }
            t.row(row);
        }
        figures.push((a.name.clone(), figure(page, id, a)?));
    }
    page.md.push_str(&t.render());
    for (name, file) in &figures {
        let _ = writeln!(
            page.md,
            "![{id}: {name}, mean position error against samples]({file})\n"
        );
    }
    let v = verdicts(r, s);
    let _ = writeln!(page.md, "**What it shows.** {}.\n", v.join(". "));
    page.line(id, v.join(". "));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slugs_are_file_names() {
        assert_eq!(slug("Franka Panda"), "franka-panda");
        assert_eq!(slug("KUKA LBR iiwa 14 (R820)"), "kuka-lbr-iiwa-14-r820");
        assert_eq!(slug("UR5e"), "ur5e");
    }

    #[test]
    fn spreads_give_range_and_median() {
        assert_eq!(spread(&mut [4.0]), ("4.0".to_owned(), None));
        assert_eq!(spread(&mut [63.0, 63.01]), ("63".to_owned(), None));
        assert_eq!(
            spread(&mut [30.0, 2.0, 5.0]),
            ("2.0–30".to_owned(), Some("5.0".to_owned()))
        );
    }

    fn point(samples: usize, mean_mm: f64) -> crate::results::ArmPoint {
        let e = mean_mm * 1e-3;
        crate::results::ArmPoint {
            nodes: 0,
            label: format!("{samples}"),
            samples,
            stats: kinedec_core::ErrorStats::from_errors(&[e, e], &[0.0, 0.0]).expect("stats"),
        }
    }

    fn curve(blocks: Vec<usize>, points: Vec<(usize, f64)>, over: bool) -> ArmSeries {
        ArmSeries {
            basis: GridBasis::Equidistant,
            blocks,
            points: points.into_iter().map(|(n, m)| point(n, m)).collect(),
            over_budget: over.then_some(9),
        }
    }

    #[test]
    fn verdicts_follow_the_measured_samples() {
        let arm = |name: &str, single: ArmSeries, split: ArmSeries| ArmResult {
            name: name.into(),
            urdf: "x.urdf".into(),
            joints: Vec::new(),
            series: vec![single, split],
        };
        let mut study: ArmsStudy = match crate::config::Plan::quick(1)
            .expect("quick plan")
            .experiments
            .into_iter()
            .find_map(|e| match e.kind {
                ExperimentKind::Arms(s) => Some(s),
                _ => None,
            }) {
            Some(s) => s,
            None => panic!("the quick plan has an arms study"),
        };
        study.blocks = vec![1, 2];
        study.targets_mm = vec![1.0];
        // Arm A: single 1000 samples, 2 blocks 100 → 10×; arm B: single 4000, blocks 100 → 40×.
        let r = ArmsResult {
            arms: vec![
                arm(
                    "A",
                    curve(vec![6], vec![(100, 9.0), (1000, 0.5)], false),
                    curve(vec![3, 3], vec![(20, 5.0), (100, 0.9)], false),
                ),
                arm(
                    "B",
                    curve(vec![6], vec![(4000, 0.2)], false),
                    curve(vec![3, 3], vec![(100, 0.3)], false),
                ),
            ],
        };
        let v = verdicts(&r, &study);
        assert_eq!(v.len(), 1, "{v:?}");
        assert!(v[0].starts_with("With the PSOM, 1 mm is reached by the single map on 2 of 2"));
        assert!(
            v[0].contains(
                "10–40 times fewer samples than the single map (median 25) on the 2 arms"
            ),
            "{}",
            v[0]
        );
        // The single map of arm B stops at the budget without reaching 1 mm.
        let mut r = r;
        r.arms[1].series[0] = curve(vec![6], vec![(4000, 2.0)], true);
        let v = verdicts(&r, &study);
        assert!(v[0].contains("the single map on 1 of 2"), "{}", v[0]);
        assert!(v[0].contains("10 times fewer samples than the single map on the one arm"));
        assert!(
            v[0].contains(&format!(
                "on 1 of them the single map does not reach it within {} samples",
                study.max_samples
            )),
            "{}",
            v[0]
        );
        let row = cell(&r.arms[1].series[0], 1.0, 20000);
        assert_eq!(row, "not reached within 20000 samples");
    }
}
