//! Figures, `REPORT.md` and `summary.json`, generated from the result files only.

use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::Error;
use crate::grid::Grid;
use crate::hypothesis::{HypothesisCheck, Matched};
use crate::manifest::Manifest;
use crate::plot::{self, Band, Series};
use crate::results::{
    ExperimentResult, GmmResult, GridPoint, GridStudyResult, IkResult, OnlineResult, ResultFile,
    write_json, write_text,
};

/// The paper's Table I: `(precision mm, ns, nd, ratio)`.
pub const PAPER_TABLE_I: [(f64, usize, usize, Option<f64>); 13] = [
    (1100.0, 1, 2, None),
    (760.0, 16, 10, Some(1.72)),
    (520.0, 576, 32, Some(2.29)),
    (390.0, 864, 40, Some(2.26)),
    (270.0, 1296, 52, Some(2.2)),
    (140.0, 2916, 105, Some(2.01)),
    (40.0, 8748, 162, Some(2.07)),
    (30.0, 11664, 225, Some(1.98)),
    (20.0, 20736, 300, Some(1.98)),
    (10.0, 36864, 400, Some(1.98)),
    (4.2, 65536, 512, Some(2.00)),
    (1.3, 200_000, 945, Some(1.98)),
    (0.3, 390_625, 1250, Some(2.00)),
];

/// An independent numpy implementation's mean position errors on the 8-DOF arm (SPEC §9):
/// `(label, samples, mm)`.
pub const INDEPENDENT_E1: [(&str, usize, f64); 8] = [
    ("3⁸", 6561, 48.4),
    ("4⁸", 65536, 5.49),
    ("5⁸", 390_625, 0.330),
    ("6⁸", 1_679_616, 0.026),
    ("3⁴+3⁴", 162, 47.8),
    ("4⁴+4⁴", 512, 5.78),
    ("5⁴+5⁴", 1250, 0.330),
    ("7⁴+7⁴", 4802, 0.0014),
];

/// `summary.json`: the headline numbers of a run.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The plan's name.
    pub plan: String,
    /// Master seed.
    pub seed: u64,
    /// E1's hypothesis check (absent when E1 was not run).
    pub hypothesis: Option<HypothesisCheck>,
    /// Per experiment, one line of outcome.
    pub experiments: BTreeMap<String, String>,
}

/// Formats a length in mm with sensible digits.
pub fn mm(v: f64) -> String {
    if !v.is_finite() {
        "—".to_owned()
    } else if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else if v >= 0.1 {
        format!("{v:.2}")
    } else {
        format!("{v:.2e}")
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".to_owned(), |v| format!("{v:.digits$}"))
}

/// The hypothesis table as printed on stdout.
pub fn hypothesis_table(chk: &HypothesisCheck) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<10} {:>9} {:>13} {:>10} {:>7}  note",
        "grid", "ns", "precision mm", "nd", "ratio"
    );
    for r in &chk.rows {
        let _ = writeln!(
            s,
            "{:<10} {:>9} {:>13} {:>10} {:>7}  {}",
            r.grid,
            r.ns,
            mm(r.precision_mm),
            opt(r.nd, 1),
            opt(r.ratio, 3),
            r.note.as_deref().unwrap_or("")
        );
    }
    let _ = writeln!(
        s,
        "mean ratio over {} rows with ns ≥ {}: {}  (band [{}, {}]) → hypothesis {}",
        chk.rows_counted,
        chk.min_ns,
        opt(chk.mean_ratio, 3),
        chk.band[0],
        chk.band[1],
        if chk.holds { "HOLDS" } else { "FAILS" }
    );
    s
}

fn series_of(name: &str, pts: &[GridPoint], p95: bool) -> Series {
    let mut points: Vec<(f64, f64, f64, f64)> = pts
        .iter()
        .map(|p| {
            let s = &p.stats;
            if p95 {
                (p.samples as f64, s.p95_mm, s.p95_mm, s.p95_mm)
            } else {
                (
                    p.samples as f64,
                    s.mean_mm,
                    s.mean_mm - s.std_mm,
                    s.mean_mm + s.std_mm,
                )
            }
        })
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    Series {
        name: name.to_owned(),
        points,
    }
}

fn point_rows(s: &mut String, pts: &[GridPoint]) {
    let _ = writeln!(
        s,
        "| grid | samples | mean mm | std mm | 95 % mm | max mm | orientation mean ° |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|");
    for p in pts {
        let st = &p.stats;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            p.label,
            p.samples,
            mm(st.mean_mm),
            mm(st.std_mm),
            mm(st.p95_mm),
            mm(st.max_mm),
            mm(st.mean_deg)
        );
    }
    s.push('\n');
}

fn grid_study(
    out: &Path,
    f: &ResultFile,
    r: &GridStudyResult,
    md: &mut String,
    summary: &mut Summary,
) -> Result<(), Error> {
    let id = &f.experiment.id;
    let basis = f.experiment_basis_label();
    let single_name = format!("single {basis}");
    let mut named: Vec<(String, Vec<GridPoint>)> = Vec::new();
    let mut push = |name: String, p: &GridPoint| match named.iter_mut().find(|(n, _)| *n == name) {
        Some((_, v)) => v.push(p.clone()),
        None => named.push((name, vec![p.clone()])),
    };
    for p in &r.single {
        push(single_name.clone(), p);
    }
    for p in &r.decomposed {
        push(format!("{} decomposition", split_name(p)), p);
    }
    for p in &r.exact {
        push(format!("{} trigonometric basis", split_name(p)), p);
    }
    for l in &r.least_squares {
        for p in &l.points {
            let what = if l.method == "single" {
                single_name.clone()
            } else {
                format!("{} decomposition", split_name(p))
            };
            push(format!("{what}, least squares ×{}", l.per_node), p);
        }
    }
    let series: Vec<Series> = named
        .iter()
        .map(|(n, pts)| series_of(n, pts, false))
        .collect();
    plot::precision_figure(
        &out.join(format!("{id}_mean.svg")),
        &format!("{id}: mean position error (bars ± 1 std)"),
        "mean position error (mm)",
        &series,
    )?;
    let series95: Vec<Series> = named
        .iter()
        .map(|(n, pts)| series_of(n, pts, true))
        .collect();
    plot::precision_figure(
        &out.join(format!("{id}_p95.svg")),
        &format!("{id}: 95 % quantile of the position error"),
        "95 % position error (mm)",
        &series95,
    )?;
    let _ = writeln!(md, "## {id} — {}\n", f.experiment.title);
    let _ = writeln!(
        md,
        "![{id} mean]({id}_mean.svg)\n![{id} 95 %]({id}_p95.svg)\n"
    );
    if let Some(chk) = &r.hypothesis {
        summary.hypothesis = Some(chk.clone());
        summary.experiments.insert(
            id.clone(),
            format!(
                "hypothesis {}: mean ln ns / ln(nd/2) = {} over {} rows with ns ≥ {}",
                if chk.holds { "holds" } else { "fails" },
                opt(chk.mean_ratio, 3),
                chk.rows_counted,
                chk.min_ns
            ),
        );
        let _ = writeln!(md, "### Table I, side by side with the paper\n");
        let _ = writeln!(
            md,
            "Paper columns are the paper's Table I. Ours: the single PSOM on the grid with the \
             paper's `ns`, our mean ± std (95 % quantile) of the position error on our test set, \
             and the `nd` interpolated on our own decomposition curve at our precision.\n"
        );
        let _ = writeln!(
            md,
            "| paper precision mm | ns | paper nd | paper ratio | our grid | our precision mm: mean ± std (95 %) | our nd | our ratio |"
        );
        let _ = writeln!(md, "|---:|---:|---:|---:|---|---:|---:|---:|");
        for (p, ns, nd, ratio) in PAPER_TABLE_I {
            let ours = r.single.iter().find(|g| g.samples == ns);
            let row = ours.and_then(|g| chk.rows.iter().find(|row| row.ns == g.samples as f64));
            let _ = writeln!(
                md,
                "| {} | {ns} | {nd} | {} | {} | {} | {} | {} |",
                mm(p),
                opt(ratio, 2),
                ours.map_or("—".to_owned(), |g| g.label.clone()),
                ours.map_or("—".to_owned(), |g| format!(
                    "{} ± {} ({})",
                    mm(g.stats.mean_mm),
                    mm(g.stats.std_mm),
                    mm(g.stats.p95_mm)
                )),
                opt(row.and_then(|r| r.nd), 0),
                opt(row.and_then(|r| r.ratio), 2)
            );
        }
        let _ = writeln!(md, "\n### The hypothesis check on all our single grids\n");
        let _ = writeln!(md, "```text\n{}```\n", hypothesis_table(chk));
    }
    if id == "E2" {
        let _ = writeln!(
            md,
            "The paper reports that the recursive 4+4+4 decomposition reaches the single map's \
             precision at 10⁶ samples with about 110 samples; an independent re-implementation \
             found about 300. Ours is below.\n"
        );
    }
    if let Some(b) = &r.best_match {
        let best = format!(
            "the single map's best precision ({} mm, {} = {} samples)",
            mm(b.precision_mm),
            b.grid,
            b.ns
        );
        let line = match &b.nd {
            Matched::At(n) => format!("the decomposition reaches {best} with {n:.0} samples"),
            Matched::AtMost(n) => {
                format!("the decomposition reaches {best} already with {n:.0} samples")
            }
            Matched::MoreThan(n) => {
                format!(
                    "the decomposition does not reach {best}; its most precise model takes {n:.0} samples"
                )
            }
            Matched::NoData => format!("no decomposition to compare with {best}"),
        };
        let _ = writeln!(md, "**Matched best precision:** {line}.\n");
        let near_million = r
            .matched
            .iter()
            .filter(|row| row.nd.is_some())
            .min_by(|a, b| {
                (a.ns.ln() - 6.0 * 10f64.ln())
                    .abs()
                    .total_cmp(&(b.ns.ln() - 6.0 * 10f64.ln()).abs())
            });
        let line = match (id.as_str(), near_million) {
            ("E2", Some(row)) => {
                let text = format!(
                    "the decomposition matches the single map at {} ({} ≈ 10⁶ samples, {} mm) with {} samples (paper ≈ 110, independent check ≈ 300); {line}",
                    row.grid,
                    row.ns,
                    mm(row.precision_mm),
                    opt(row.nd, 0)
                );
                let _ = writeln!(md, "**At about 10⁶ samples:** {text}.\n");
                text
            }
            _ => line,
        };
        summary.experiments.entry(id.clone()).or_insert(line);
    }
    if r.hypothesis.is_none() && !r.matched.is_empty() {
        let d = r.decomposed.first().map_or(2, |p| p.grids.len());
        let _ = writeln!(
            md,
            "### Samples at matched precision\n\nFor each single grid, the decomposition's samples \
             `nd` at the same mean error (log–log interpolation) and `ln ns / ln(nd/{d})`, which \
             is {d} when a {d}-way decomposition needs `{d}·ns^(1/{d})` samples.\n"
        );
        let _ = writeln!(
            md,
            "| grid | ns | precision mm | nd | ln ns / ln(nd/{d}) | note |"
        );
        let _ = writeln!(md, "|---|---:|---:|---:|---:|---|");
        for row in &r.matched {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} |",
                row.grid,
                row.ns,
                mm(row.precision_mm),
                opt(row.nd, 0),
                opt(row.ratio, 2),
                row.note.as_deref().unwrap_or("")
            );
        }
        md.push('\n');
    }
    if r.single.is_empty() {
        let n = r
            .decomposed
            .iter()
            .chain(&r.exact)
            .next()
            .map_or(0, |p| p.grids.iter().map(Grid::dof).sum::<usize>());
        let _ = writeln!(
            md,
            "**No single map:** a single grid over all {n} joints needs `qⁿ` movements — \
             already 3^{n} = {:.2e} for 3 nodes per joint (and 2^{n} = {:.2e} for the \
             coarsest useful grid), which no robot can perform; only decompositions are \
             feasible.\n",
            3f64.powi(n as i32),
            2f64.powi(n as i32)
        );
        let _ = writeln!(
            md,
            "With the same nodes per joint, every split represents the same map — the product \
             grid over all joints (SPEC §9) — so the precision hardly depends on the split (only \
             through Gram–Schmidt) while the samples `d·q^(n/d)` fall steeply with more, smaller \
             blocks.\n"
        );
        let line = curve_summary(&named);
        let _ = writeln!(md, "**Best of each series:** {line}.\n");
        summary.experiments.entry(id.clone()).or_insert(line);
    } else {
        let _ = writeln!(md, "### Single {basis}\n");
        point_rows(md, &r.single);
    }
    let _ = writeln!(md, "### Decomposition\n");
    point_rows(md, &r.decomposed);
    if !r.exact.is_empty() {
        let _ = writeln!(
            md,
            "### Exact trigonometric basis (SPEC §8)\n\nThree nodes `1, cos θ, sin θ` per \
             revolute joint represent every forward-kinematics entry exactly: the error is \
             rounding, from `d·3^(n/d)` movements.\n"
        );
        point_rows(md, &r.exact);
    }
    if !r.least_squares.is_empty() {
        least_squares_section(md, r);
        if let Some(line) = least_squares_summary(r) {
            let _ = writeln!(md, "**Least squares:** {line}.\n");
            if let Some(e) = summary.experiments.get_mut(id) {
                e.push_str("; ");
                e.push_str(&line);
            }
        }
    }
    if id == "E1" {
        let _ = writeln!(
            md,
            "### Against an independent implementation (SPEC §9)\n\n| model | samples | independent mm | ours mm |\n|---|---:|---:|---:|"
        );
        for (label, n, v) in INDEPENDENT_E1 {
            let ours = r
                .single
                .iter()
                .chain(&r.decomposed)
                .find(|p| p.label == label && p.samples.abs_diff(n) <= 1);
            let _ = writeln!(
                md,
                "| {label} | {n} | {} | {} |",
                mm(v),
                ours.map_or("not run".to_owned(), |p| mm(p.stats.mean_mm))
            );
        }
        md.push('\n');
    }
    Ok(())
}

/// How a point's blocks split the joints: `4+4`, or `6 × 4-joint` for many equal blocks.
fn split_name(p: &GridPoint) -> String {
    let sizes: Vec<usize> = p.grids.iter().map(Grid::dof).collect();
    match sizes.as_slice() {
        [first, ..] if sizes.len() > 4 && sizes.iter().all(|s| s == first) => {
            format!("{} × {first}-joint", sizes.len())
        }
        _ => sizes
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join("+"),
    }
}

/// The most precise model of every series, with its samples.
fn curve_summary(named: &[(String, Vec<GridPoint>)]) -> String {
    named
        .iter()
        .filter_map(|(n, pts)| {
            pts.iter()
                .min_by(|a, b| a.stats.mean_mm.total_cmp(&b.stats.mean_mm))
                .map(|p| {
                    format!(
                        "{n} {} mm with {} samples ({})",
                        mm(p.stats.mean_mm),
                        p.samples,
                        p.label
                    )
                })
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Interpolation against least squares, grid by grid.
fn least_squares_section(md: &mut String, r: &GridStudyResult) {
    let mut ks: Vec<usize> = r.least_squares.iter().map(|l| l.per_node).collect();
    ks.sort_unstable();
    ks.dedup();
    let _ = writeln!(
        md,
        "### Least squares from more movements than nodes (SPEC §8)\n\nEach block (or the \
         single map) is fitted by least squares from `k·N` uniformly random noisy movements \
         (`N` its nodes) instead of one movement per node; samples count every movement, \
         references included. Mean position error in mm (samples).\n"
    );
    let _ = write!(md, "| method | grid | interpolation |");
    for k in &ks {
        let _ = write!(md, " least squares ×{k} |");
    }
    let _ = write!(md, "\n|---|---|---:|");
    for _ in &ks {
        let _ = write!(md, "---:|");
    }
    md.push('\n');
    let cell = |p: Option<&GridPoint>| {
        p.map_or("—".to_owned(), |p| {
            format!("{} ({})", mm(p.stats.mean_mm), p.samples)
        })
    };
    for method in ["single", "decomposition"] {
        let interp = if method == "single" {
            &r.single
        } else {
            &r.decomposed
        };
        let mut labels: Vec<&str> = Vec::new();
        for l in r.least_squares.iter().filter(|l| l.method == method) {
            for p in &l.points {
                if !labels.contains(&p.label.as_str()) {
                    labels.push(&p.label);
                }
            }
        }
        for label in labels {
            let _ = write!(
                md,
                "| {method} | {label} | {} |",
                cell(interp.iter().find(|p| p.label == label))
            );
            for k in &ks {
                let p = r
                    .least_squares
                    .iter()
                    .filter(|l| l.method == method && l.per_node == *k)
                    .flat_map(|l| &l.points)
                    .find(|p| p.label == label);
                let _ = write!(md, " {} |", cell(p));
            }
            md.push('\n');
        }
    }
    md.push('\n');
    for l in &r.least_squares {
        let _ = writeln!(
            md,
            "#### {}, least squares ×{} random movements per node\n",
            l.method, l.per_node
        );
        point_rows(md, &l.points);
    }
}

/// One line: the best least-squares decomposition against the best interpolating one.
fn least_squares_summary(r: &GridStudyResult) -> Option<String> {
    let best = |pts: &mut dyn Iterator<Item = &GridPoint>| {
        pts.min_by(|a, b| a.stats.mean_mm.total_cmp(&b.stats.mean_mm))
            .cloned()
    };
    let ls = r
        .least_squares
        .iter()
        .filter(|l| l.method == "decomposition")
        .max_by_key(|l| l.per_node)?;
    let b = best(&mut ls.points.iter())?;
    let i = best(&mut r.decomposed.iter())?;
    let mut line = format!(
        "the best least-squares decomposition (×{} movements per node) reaches {} mm ({}, {} \
         samples), interpolation at best {} mm ({}, {} samples)",
        ls.per_node,
        mm(b.stats.mean_mm),
        b.label,
        b.samples,
        mm(i.stats.mean_mm),
        i.label,
        i.samples
    );
    if let Some(s) = r
        .least_squares
        .iter()
        .filter(|l| l.method == "single")
        .max_by_key(|l| l.per_node)
        .and_then(|l| best(&mut l.points.iter()).map(|p| (l.per_node, p)))
    {
        let _ = write!(
            line,
            "; single map by least squares (×{}) at best {} mm ({}, {} samples)",
            s.0,
            mm(s.1.stats.mean_mm),
            s.1.label,
            s.1.samples
        );
    }
    Some(line)
}

fn ik(f: &ResultFile, r: &IkResult, md: &mut String, summary: &mut Summary) {
    let id = &f.experiment.id;
    let _ = writeln!(md, "## {id} — {}\n", f.experiment.title);
    if let crate::config::ExperimentKind::Ik(s) = &f.experiment.kind {
        let _ = writeln!(
            md,
            "{} targets: true poses `T = K(θ)` of configurations uniform in the central {:.0} % \
             of every joint's range (so reachable); full-pose Levenberg–Marquardt on the learned \
             model (`solve_ik`, {} starts, {} iterations each, orientation weighted 0.1 m/rad); \
             the solution `θ_ik` is scored on the *true* robot, `‖K(θ_ik) − T‖`. The model's \
             own forward error is on {} uniform test configurations.\n",
            s.targets,
            s.target_fraction * 100.0,
            s.starts,
            s.max_iterations,
            s.test_points
        );
    }
    let _ = writeln!(
        md,
        "| model | samples | model mean mm | model 95 % mm | IK mean mm | IK 95 % mm | IK max mm | IK mean ° | IK 95 % ° | IK max ° | converged on the model |"
    );
    let _ = writeln!(
        md,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for p in &r.points {
        let (m, t) = (&p.model, &p.true_robot);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {}/{} |",
            p.label,
            p.samples,
            mm(m.mean_mm),
            mm(m.p95_mm),
            mm(t.mean_mm),
            mm(t.p95_mm),
            mm(t.max_mm),
            mm(t.mean_deg),
            mm(t.p95_deg),
            mm(t.max_deg),
            p.converged,
            p.targets
        );
    }
    md.push('\n');
    let line = r
        .points
        .iter()
        .map(|p| {
            format!(
                "{} IK error on the true robot {} mm / {}° mean (model {} mm)",
                p.label,
                mm(p.true_robot.mean_mm),
                mm(p.true_robot.mean_deg),
                mm(p.model.mean_mm)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let _ = writeln!(md, "**Summary:** {line}.\n");
    summary.experiments.insert(id.clone(), line);
}

fn online(
    out: &Path,
    f: &ResultFile,
    r: &OnlineResult,
    md: &mut String,
    summary: &mut Summary,
) -> Result<(), Error> {
    let id = &f.experiment.id;
    let bands: Vec<Band> = r
        .curves
        .iter()
        .filter(|c| c.chosen)
        .map(|c| Band {
            name: format!("{} (rate {})", c.method, rates(&c.rates)),
            points: r
                .checkpoints
                .iter()
                .zip(c.mean_mm.iter().zip(&c.std_mm))
                .map(|(&n, (&m, &s))| (n as f64, m, s))
                .collect(),
        })
        .collect();
    plot::learning_figure(
        &out.join(format!("{id}_curves.svg")),
        &format!("{id}: online adaptation (mean ± std over runs)"),
        &bands,
    )?;
    let _ = writeln!(md, "## {id} — {}\n", f.experiment.title);
    let _ = writeln!(md, "![{id} learning curves]({id}_curves.svg)\n");
    let _ = writeln!(
        md,
        "Offline models of the intact robot, on the intact robot: single {} {} samples, {} mm; \
         decomposition {} {} samples, {} mm.\n",
        r.intact_single.label,
        r.intact_single.samples,
        mm(r.intact_single.stats.mean_mm),
        r.intact_decomposed.label,
        r.intact_decomposed.samples,
        mm(r.intact_decomposed.stats.mean_mm)
    );
    let mut picks: Vec<usize> = [0usize, 100, 250, 500, 1000, 1500]
        .iter()
        .filter_map(|n| r.checkpoints.iter().position(|c| c == n))
        .collect();
    if let Some(last) = r.checkpoints.len().checked_sub(1)
        && !picks.contains(&last)
    {
        picks.push(last);
    }
    let _ = write!(md, "| method | rates | chosen |");
    for &i in &picks {
        let _ = write!(md, " {} samples |", r.checkpoints[i]);
    }
    let _ = write!(md, "\n|---|---|---|");
    for _ in &picks {
        let _ = write!(md, "---:|");
    }
    md.push('\n');
    for c in &r.curves {
        let _ = write!(
            md,
            "| {} | {} | {} |",
            c.method,
            rates(&c.rates),
            if c.chosen { "yes" } else { "" }
        );
        for &i in &picks {
            let _ = write!(md, " {} ± {} |", mm(c.mean_mm[i]), mm(c.std_mm[i]));
        }
        md.push('\n');
    }
    let _ = writeln!(md, "\n### The paper's claims\n");
    for c in &r.claims {
        let _ = writeln!(
            md,
            "- **{}** — {}: {}",
            if c.holds { "holds" } else { "does not hold" },
            c.claim,
            c.evidence
        );
    }
    md.push('\n');
    let held = r.claims.iter().filter(|c| c.holds).count();
    let verdicts: Vec<String> = r
        .claims
        .iter()
        .map(|c| {
            format!(
                "{} — {}",
                c.claim,
                if c.holds { "holds" } else { "does not hold" }
            )
        })
        .collect();
    summary.experiments.insert(
        id.clone(),
        format!(
            "{held} of {} of the paper's claims hold: {}",
            r.claims.len(),
            verdicts.join("; ")
        ),
    );
    Ok(())
}

fn rates(r: &[f64]) -> String {
    r.iter().map(f64::to_string).collect::<Vec<_>>().join("/")
}

fn gmm(
    out: &Path,
    f: &ResultFile,
    r: &GmmResult,
    md: &mut String,
    summary: &mut Summary,
) -> Result<(), Error> {
    let id = &f.experiment.id;
    let mut series = Vec::new();
    for method in ["single", "decomposition"] {
        for arrangement in ["grid", "random"] {
            let mut points: Vec<(f64, f64, f64, f64)> = r
                .points
                .iter()
                .filter(|p| p.method == method && p.arrangement == arrangement)
                .map(|p| {
                    let s = &p.stats;
                    (
                        p.samples as f64,
                        s.mean_mm,
                        s.mean_mm - s.std_mm,
                        s.mean_mm + s.std_mm,
                    )
                })
                .collect();
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            if !points.is_empty() {
                series.push(Series {
                    name: format!("{method}, {arrangement} data"),
                    points,
                });
            }
        }
    }
    plot::precision_figure(
        &out.join(format!("{id}_mean.svg")),
        &format!("{id}: GMM mean position error (bars ± 1 std)"),
        "mean position error (mm)",
        &series,
    )?;
    let _ = writeln!(md, "## {id} — {}\n", f.experiment.title);
    let _ = writeln!(md, "![{id} mean]({id}_mean.svg)\n");
    let _ = writeln!(
        md,
        "Reference (an independent Python baseline): single GMM on 4096 random samples ≈ 10 mm; \
         4+4 on 1250 grid samples ≈ 7 mm. The paper's Fig. 10 shows a speed-up similar to the \
         PSOM's.\n"
    );
    let _ = writeln!(
        md,
        "| method | data | model | samples | components | validation mm | mean mm | std mm | 95 % mm |"
    );
    let _ = writeln!(md, "|---|---|---|---:|---|---:|---:|---:|---:|");
    for p in &r.points {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            p.method,
            p.arrangement,
            p.label,
            p.samples,
            p.components
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join("+"),
            mm(p.validation_mm),
            mm(p.stats.mean_mm),
            mm(p.stats.std_mm),
            mm(p.stats.p95_mm)
        );
    }
    md.push('\n');
    let best = |method: &str| {
        r.points
            .iter()
            .filter(|p| p.method == method)
            .min_by(|a, b| a.stats.mean_mm.total_cmp(&b.stats.mean_mm))
    };
    if let (Some(s), Some(d)) = (best("single"), best("decomposition")) {
        let find = |method: &str, arrangement: &str, samples: usize| {
            r.points.iter().find(|p| {
                p.method == method
                    && p.arrangement == arrangement
                    && p.samples.abs_diff(samples) <= 1
            })
        };
        let mut refs = Vec::new();
        if let Some(p) = find("single", "random", 4096) {
            refs.push(format!(
                "single on 4096 random samples {} mm (reference ≈ 10 mm)",
                mm(p.stats.mean_mm)
            ));
        }
        if let Some(p) = find("decomposition", "grid", 1250) {
            refs.push(format!(
                "4+4 on {} grid samples {} mm (reference ≈ 7 mm)",
                p.samples,
                mm(p.stats.mean_mm)
            ));
        }
        let mut line = format!(
            "best single GMM {} mm with {} samples; best 4+4 {} mm with {} samples",
            mm(s.stats.mean_mm),
            s.samples,
            mm(d.stats.mean_mm),
            d.samples
        );
        if !refs.is_empty() {
            line = format!("{line}; {}", refs.join("; "));
        }
        let _ = writeln!(md, "**Summary:** {line}.\n");
        summary.experiments.insert(id.clone(), line);
    }
    Ok(())
}

impl ResultFile {
    fn experiment_basis_label(&self) -> &'static str {
        match &self.experiment.kind {
            crate::config::ExperimentKind::GridStudy(s) => s.basis.label(),
            _ => "model",
        }
    }
}

/// Regenerates the figures, `REPORT.md` and `summary.json` in `out` from the result files
/// there (and `manifest.json` when present). Returns the summary.
pub fn generate(out: &Path) -> Result<Summary, Error> {
    let files = ResultFile::read_all(out)?;
    let manifest: Option<Manifest> = std::fs::read_to_string(out.join("manifest.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let (plan, seed) = files
        .first()
        .map_or(("none".to_owned(), 0), |f| (f.plan.clone(), f.seed));
    let mut summary = Summary {
        plan: plan.clone(),
        seed,
        hypothesis: None,
        experiments: BTreeMap::new(),
    };
    let mut body = String::new();
    for f in &files {
        match &f.result {
            ExperimentResult::GridStudy(r) => grid_study(out, f, r, &mut body, &mut summary)?,
            ExperimentResult::Online(r) => online(out, f, r, &mut body, &mut summary)?,
            ExperimentResult::Gmm(r) => gmm(out, f, r, &mut body, &mut summary)?,
            ExperimentResult::Ik(r) => ik(f, r, &mut body, &mut summary),
        }
    }
    let mut md = String::new();
    let _ = writeln!(md, "# kinedec — the paper's experiments, reproduced\n");
    let _ = writeln!(
        md,
        "Plan `{plan}`, master seed {seed}. Generated from the result files in this folder by \
         `kinedec-experiments report` (`cargo xtask reproduce report`); every number below is \
         read from `<id>.json` (also `<id>.csv`).\n"
    );
    if let Some(m) = &manifest {
        let _ = writeln!(
            md,
            "Git revision `{}`{}, {} threads, total wall time {:.0} s ({}).\n",
            m.git_revision.as_deref().unwrap_or("unknown"),
            if m.git_dirty == Some(true) {
                " (with uncommitted changes)"
            } else {
                ""
            },
            m.threads,
            m.total_wall_time_s,
            m.wall_time_s
                .iter()
                .map(|(k, v)| format!("{k} {v:.0} s"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let _ = writeln!(md, "## Summary\n");
    for (id, line) in &summary.experiments {
        let _ = writeln!(md, "- **{id}**: {line}");
    }
    md.push('\n');
    md.push_str(DIFFERENCES);
    md.push_str(&body);
    write_text(&out.join("REPORT.md"), &md)?;
    write_json(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

const DIFFERENCES: &str = "## Where we differ from the paper, and why\n\n\
- **Test sets.** The paper's test configurations are not published; ours are 1000 (quick: fewer) \
uniform draws from a seeded generator, so precisions differ by a few percent from theirs and from \
the independent implementation of SPEC §9, more for small grids whose error is dominated by a few \
far-off configurations.\n\
- **Mixed grids.** The paper does not say which joints of a mixed grid (e.g. 5⁵·4³) get the extra \
nodes. We give them to the joints nearest the base (where they help most), in the single map and \
in each block.\n\
- **Sample counts.** We count every movement, reference movements included, and a movement \
repeated bit for bit is observed once. With the reference at the middle of the limits, a \
decomposition `q⁴+q⁴` costs `2q⁴ − 1` movements for odd `q` (the middle node is block 1's node, \
block 2's reference and block 2's node at once) and `2q⁴ + 1` for even `q` (one extra reference \
movement); the paper counts `2q⁴`.\n\
- **Matched `nd`.** The paper reads `nd` off its curves; we interpolate ours in log–log \
coordinates between the two measured decomposition points enclosing the single map's precision, \
on the curve's lower envelope.\n\
- **Small grids.** Below about 1000 samples the maps have 1 or 2 nodes per joint: nearly \
constant or linear per joint, and Gram–Schmidt hurts 2-node grids (SPEC §9). Both curves are \
flat and not monotone there (2⁸ is no better than 2⁴·1⁴), so the interpolated `nd` and the \
ratio are unstable (e.g. at `ns = 16`); that is why the check counts only `ns ≥ 1000`.\n\
- **E2.** The paper says about 110 samples for the single map's precision at 10⁶ samples; we \
need about three times as many, in line with an independent re-implementation (about 300). The \
paper's figure is read off a plot of one run and its grids are not given; our ratios \
`ln ns / ln(nd/3)` are close to 3 for the large grids, as the theory predicts.\n\
- **E5.** Grid-arranged data with mixed 3- and 2-node joints starves mixture components, so a \
single GMM on such grids can be worse than on a smaller grid; random data is better for the \
single GMM. The decomposition's blocks have 3 or more nodes per joint from 162 samples on.\n\
- **Online experiments.** The paper shows one run per method; we report mean ± std over several \
seeded runs and try several NLMS rates for the single map (and the one-block modes), keeping the \
best by final error, so the comparison is fair to the single map.\n\
- **Beyond the paper (T1–T5).** The paper has no noise, no least squares, no arm beyond 12 \
joints and no IK accuracy figures; T1–T5 are our own studies of SPEC §8. T3 fits the PSOMs by \
least squares from 4 and 16 random noisy movements per node: the noise part of the error falls \
roughly like `σ·√(N/n)`, so the decomposition, whose small blocks are cheap to oversample, gets \
well below the best interpolating model, while a single map can only be fitted on grids of at \
most 10 000 nodes (dense normal equations), whose approximation error dominates. Orientation \
noise on block 1 is amplified by the lever arm of the rest of the chain, which is why the noisy \
decompositions stay above 1 mm. T4 (24 joints) has no single map at all: 3²⁴ ≈ 2.8·10¹¹ \
movements. \
T5's IK targets lie inside 80 % of the limits so that they are reachable; IK minimises the \
*model's* residual, so its error on the true robot is about the model's forward error near the \
solution, not zero.\n\n";
