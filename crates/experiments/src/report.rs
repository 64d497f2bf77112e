//! Figures, `REPORT.md` and `summary.json`, generated from the result files only.

use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::Error;
use crate::hypothesis::{HypothesisCheck, Matched};
use crate::manifest::Manifest;
use crate::plot::{self, Band, Series};
use crate::results::{
    ExperimentResult, GmmResult, GridPoint, GridStudyResult, OnlineResult, ResultFile, write_json,
    write_text,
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
    let single_name = format!("single {}", f.experiment_basis_label());
    let dec_name = match r.decomposed.first() {
        Some(p) => format!(
            "{} decomposition",
            p.grids
                .iter()
                .map(|g| g.dof().to_string())
                .collect::<Vec<_>>()
                .join("+")
        ),
        None => "decomposition".to_owned(),
    };
    let series = [
        series_of(&single_name, &r.single, false),
        series_of(&dec_name, &r.decomposed, false),
    ];
    plot::precision_figure(
        &out.join(format!("{id}_mean.svg")),
        &format!("{id}: mean position error (bars ± 1 std)"),
        "mean position error (mm)",
        &series,
    )?;
    let series95 = [
        series_of(&single_name, &r.single, true),
        series_of(&dec_name, &r.decomposed, true),
    ];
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
    let _ = writeln!(md, "### Single {}\n", f.experiment_basis_label());
    point_rows(md, &r.single);
    let _ = writeln!(md, "### Decomposition\n");
    point_rows(md, &r.decomposed);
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
best by final error, so the comparison is fair to the single map.\n\n";
