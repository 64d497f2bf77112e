//! The grid study's section (E1, E2, T1–T4): figures, the hypothesis check, matched samples,
//! the models' tables, least squares, and the comparison with reference numbers.

use std::fmt::Write as _;

use super::references::{self, Ours};
use super::{Align, Page, Table, hypothesis, mm, opt, significant};
use crate::Error;
use crate::config::{ExperimentKind, GridStudy, Method};
use crate::grid::Grid;
use crate::hypothesis::Matched;
use crate::plot::{self, Series};
use crate::results::{GridPoint, GridStudyResult, ResultFile, VariantSeries};

/// Below this mean error (mm) a model is exact to rounding.
const ROUNDING_MM: f64 = 1e-6;

fn series_of(name: &str, pts: &[GridPoint], p95: bool) -> Series {
    let mut points: Vec<(f64, f64, f64, f64)> = pts
        .iter()
        .map(|p| {
            let s = &p.stats;
            if p95 {
                let q = s.position_q95_mm();
                (p.samples as f64, q, q, q)
            } else {
                let (m, sd) = (s.position_mean_mm(), s.position_std_mm());
                (p.samples as f64, m, m - sd, m + sd)
            }
        })
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    Series {
        name: name.to_owned(),
        points,
    }
}

/// The table of a list of models: grid, samples and the error statistics.
pub fn point_table(pts: &[GridPoint]) -> String {
    let mut t = Table::new(&[
        ("grid", Align::Left),
        ("samples", Align::Right),
        ("mean mm", Align::Right),
        ("std mm", Align::Right),
        ("95 % mm", Align::Right),
        ("max mm", Align::Right),
        ("orientation mean °", Align::Right),
    ]);
    for p in pts {
        let s = &p.stats;
        t.row(vec![
            p.label.clone(),
            p.samples.to_string(),
            mm(s.position_mean_mm()),
            mm(s.position_std_mm()),
            mm(s.position_q95_mm()),
            mm(s.position_max_mm()),
            mm(s.orientation_mean_deg()),
        ]);
    }
    t.render()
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

fn best(pts: &[GridPoint]) -> Option<&GridPoint> {
    pts.iter().min_by(|a, b| {
        a.stats
            .position_mean_mm()
            .total_cmp(&b.stats.position_mean_mm())
    })
}

/// The named series of the figures: single map, each split, exact basis, least squares.
fn named_series(study: &GridStudy, r: &GridStudyResult) -> Vec<(String, Vec<GridPoint>)> {
    let single_name = format!("single {}", study.basis.label());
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
            let what = match l.method {
                Method::Single => single_name.clone(),
                Method::Decomposition => format!("{} decomposition", split_name(p)),
            };
            push(format!("{what}, least squares ×{}", l.per_node), p);
        }
    }
    for v in &r.variants {
        for p in &v.points {
            let name = match v.method {
                Method::Single => format!("single {}", v.learner.label()),
                Method::Decomposition => {
                    format!("{} decomposition, {}", split_name(p), v.learner.label())
                }
            };
            push(name, p);
        }
    }
    named
}

/// For one variant series: its mean error over the study's own basis's on the same grids (so
/// at equal samples), as `(label, ratio)` per shared grid.
fn variant_ratios<'a>(r: &'a GridStudyResult, v: &'a VariantSeries) -> Vec<(&'a str, f64)> {
    let own = match v.method {
        Method::Single => &r.single,
        Method::Decomposition => &r.decomposed,
    };
    v.points
        .iter()
        .filter_map(|p| {
            let base = own.iter().find(|b| b.grids == p.grids)?;
            let ratio = p.stats.position_mean / base.stats.position_mean;
            ratio.is_finite().then_some((p.label.as_str(), ratio))
        })
        .collect()
}

/// The variants' tables and, per series, how its error compares with the study's own basis
/// at equal samples. Returns the verdicts for the summary line.
fn variants_section(md: &mut String, study: &GridStudy, r: &GridStudyResult) -> Vec<String> {
    let _ = writeln!(
        md,
        "### The paper's other grid learners at equal samples\n\nEach model below is learned \
         on the same grid as a {} model above, so from the same movements (give or take a \
         reference movement, where a node lies on the reference only to rounding): C-PSOM \
         puts the nodes on Chebyshev zeros, the local PSOM keeps the equidistant nodes and \
         evaluates each point on a window of the `m` nearest per joint (docs/THEORY.md §5). \
         \"× {}\" is the mean error over the {} model's on the same grid.\n",
        study.basis.label(),
        study.basis.label(),
        study.basis.label()
    );
    let mut verdicts = Vec::new();
    for v in &r.variants {
        let ratios = variant_ratios(r, v);
        let _ = writeln!(md, "#### {}, {}\n", v.learner.label(), v.method);
        let mut t = Table::new(&[
            ("grid", Align::Left),
            ("samples", Align::Right),
            ("mean mm", Align::Right),
            ("95 % mm", Align::Right),
            (&format!("× {}", study.basis.label()), Align::Right),
        ]);
        for p in &v.points {
            let ratio = ratios.iter().find(|(l, _)| *l == p.label).map(|x| x.1);
            t.row(vec![
                p.label.clone(),
                p.samples.to_string(),
                mm(p.stats.position_mean_mm()),
                mm(p.stats.position_q95_mm()),
                ratio.map_or("—".to_owned(), significant),
            ]);
        }
        md.push_str(&t.render());
        if ratios.is_empty() {
            continue;
        }
        let better = ratios.iter().filter(|(_, q)| *q < 1.0).count();
        let mut sorted: Vec<f64> = ratios.iter().map(|x| x.1).collect();
        sorted.sort_by(f64::total_cmp);
        let median = kinedec_core::quantile(&sorted, 0.5);
        let (lo, hi) = (sorted[0], sorted[sorted.len() - 1]);
        let (best_label, best) = ratios
            .iter()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .copied()
            .unwrap_or(("", f64::NAN));
        let verdict = format!(
            "{} {} at equal samples: mean error {}–{} times the {}'s (median {}), lower on \
             {better} of {} grids{}",
            v.learner.label(),
            match v.method {
                Method::Single => "as the single map",
                Method::Decomposition => "in the decompositions",
            },
            significant(lo),
            significant(hi),
            study.basis.label(),
            significant(median),
            ratios.len(),
            if best < 1.0 {
                format!(", most at {best_label} (× {})", significant(best))
            } else {
                String::new()
            }
        );
        let _ = writeln!(md, "\n{}.\n", capital(&verdict));
        verdicts.push(verdict);
    }
    verdicts
}

/// Writes the section of a grid study.
pub fn section(f: &ResultFile, r: &GridStudyResult, page: &mut Page<'_>) -> Result<(), Error> {
    let ExperimentKind::GridStudy(study) = &f.experiment.kind else {
        return Err(Error::BadResult {
            id: f.experiment.id.clone(),
            reason: format!(
                "a grid-study result under a {} configuration",
                f.experiment.kind.name()
            ),
        });
    };
    let id = f.experiment.id.as_str();
    let named = named_series(study, r);
    for (suffix, what, p95) in [
        ("mean", "mean position error (bars ± 1 std)", false),
        ("p95", "95 % quantile of the position error", true),
    ] {
        let series: Vec<Series> = named.iter().map(|(n, p)| series_of(n, p, p95)).collect();
        let axis = if p95 {
            "95 % position error (mm)"
        } else {
            "mean position error (mm)"
        };
        plot::precision_figure(
            &page.out.join(format!("{id}_{suffix}.svg")),
            &format!("{id}: {what}"),
            axis,
            &series,
        )?;
    }
    let md = &mut page.md;
    let _ = writeln!(
        md,
        "![{id} mean]({id}_mean.svg)\n![{id} 95 %]({id}_p95.svg)\n"
    );
    let _ = writeln!(
        md,
        "{}; {} basis; {} uniform test configurations{}.\n",
        capital(&study.robot.label()),
        study.basis.label(),
        study.test_points,
        study.noise.map_or(String::new(), |n| format!(
            "; training observations with Gaussian noise σ = {} mm per axis and {}°",
            n.position_mm, n.orientation_deg
        ))
    );
    let mut line = None;
    if let Some(chk) = &r.hypothesis {
        page.summary.hypothesis = Some(chk.clone());
        line = Some(hypothesis::summary_line(
            chk,
            r.decomposed.first().map_or(2, |p| p.grids.len()),
        ));
        let _ = writeln!(md, "### The hypothesis check on all our single grids\n");
        let _ = writeln!(md, "```text\n{}```\n", hypothesis::hypothesis_table(chk));
        if let Some(s) = hypothesis::below_threshold(&r.single, chk.min_ns) {
            let _ = writeln!(md, "{s}\n");
        }
    }
    if let Some(b) = &r.best_match {
        let best = format!(
            "the single map's best precision ({} mm, {} = {} samples)",
            mm(b.precision_mm),
            b.grid,
            b.ns
        );
        let text = match &b.nd {
            Matched::At(n) => format!("the decomposition reaches {best} with {n:.0} samples"),
            Matched::AtMost(n) => {
                format!("the decomposition reaches {best} already with {n:.0} samples")
            }
            Matched::MoreThan(n) => format!(
                "the decomposition does not reach {best}; its most precise model takes {n:.0} samples"
            ),
            Matched::NoData => format!("no decomposition to compare with {best}"),
        };
        let _ = writeln!(md, "**Matched best precision:** {text}.\n");
        line.get_or_insert(text);
    }
    let d = r.decomposed.first().map_or(2, |p| p.grids.len());
    if r.hypothesis.is_none() && !r.matched.is_empty() {
        let _ = writeln!(
            md,
            "### Samples at matched precision\n\nFor each single grid, the decomposition's samples \
             `nd` at the same mean error (log–log interpolation) and `ln ns / ln(nd/{d})`, which \
             is {d} when a {d}-way decomposition needs `{d}·ns^(1/{d})` samples.\n"
        );
        let mut t = Table::new(&[
            ("grid", Align::Left),
            ("ns", Align::Right),
            ("precision mm", Align::Right),
            ("nd", Align::Right),
            (&format!("ln ns / ln(nd/{d})"), Align::Right),
            ("note", Align::Left),
        ]);
        for row in &r.matched {
            t.row(vec![
                row.grid.clone(),
                row.ns.to_string(),
                mm(row.precision_mm),
                opt(row.nd, 0),
                opt(row.ratio, 2),
                row.note.clone().unwrap_or_default(),
            ]);
        }
        md.push_str(&t.render());
        if let Some(s) = ratio_sentence(r, d) {
            let _ = writeln!(md, "{s}\n");
        }
    }
    if r.single.is_empty() {
        let n = study.robot.dof();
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
            "With the same nodes per joint every split represents the same map — the product \
             grid over all joints (docs/THEORY.md §9) — and the splits differ only through \
             Gram–Schmidt, while the samples `d·q^(n/d)` fall with more, smaller blocks.\n"
        );
        for s in split_sentences(&r.decomposed) {
            let _ = writeln!(md, "{s}\n");
        }
        let best_of = curve_summary(&named);
        let _ = writeln!(md, "**Best of each series:** {best_of}.\n");
        line.get_or_insert(best_of);
    } else {
        let _ = writeln!(md, "### Single {}\n", study.basis.label());
        md.push_str(&point_table(&r.single));
    }
    let _ = writeln!(md, "### Decomposition\n");
    md.push_str(&point_table(&r.decomposed));
    if !r.exact.is_empty() {
        let _ = writeln!(
            md,
            "### Exact trigonometric basis (docs/THEORY.md §8)\n\nThree nodes `1, cos θ, sin θ` \
             per revolute joint represent every forward-kinematics entry exactly, from \
             `d·3^(n/d)` movements.\n"
        );
        md.push_str(&point_table(&r.exact));
        if let Some(worst) = r.exact.iter().max_by(|a, b| {
            a.stats
                .position_mean_mm()
                .total_cmp(&b.stats.position_mean_mm())
        }) {
            let e = worst.stats.position_mean_mm();
            let _ = writeln!(
                md,
                "The largest mean error of these models is {} mm ({}): {}.\n",
                mm(e),
                worst.label,
                if e < ROUNDING_MM {
                    format!("rounding level (below {ROUNDING_MM:.0e} mm)")
                } else {
                    format!("above rounding level ({ROUNDING_MM:.0e} mm)")
                }
            );
        }
    }
    let mut extra = Vec::new();
    if !r.least_squares.is_empty() {
        least_squares_section(md, r);
        if let Some(s) = least_squares_summary(r) {
            let _ = writeln!(md, "**Least squares:** {s}.\n");
            extra.push(s);
        }
        if let (Some(n), Some(b)) = (
            study.noise,
            r.least_squares
                .iter()
                .filter(|l| l.method == Method::Decomposition)
                .flat_map(|l| &l.points)
                .chain(&r.decomposed)
                .min_by(|a, b| {
                    a.stats
                        .position_mean_mm()
                        .total_cmp(&b.stats.position_mean_mm())
                }),
        ) {
            let e = b.stats.position_mean_mm();
            let _ = writeln!(
                md,
                "The most precise noisy decomposition ({}, {} mm) is {} times the position \
                 noise σ = {} mm.\n",
                b.label,
                mm(e),
                significant(e / n.position_mm),
                n.position_mm
            );
        }
    }
    if !r.variants.is_empty() {
        extra.extend(variants_section(md, study, r));
    }
    let ours: Vec<Ours<'_>> = r
        .single
        .iter()
        .map(|p| (Method::Single, p))
        .chain(r.decomposed.iter().map(|p| (Method::Decomposition, p)))
        .map(|(method, p)| Ours {
            method,
            arrangement: None,
            label: &p.label,
            samples: p.samples,
            stats: &p.stats,
            nd: (method == Method::Single)
                .then(|| {
                    r.matched
                        .iter()
                        .find(|row| row.grid == p.label && row.ns == p.samples as f64)
                        .and_then(|row| row.nd)
                })
                .flatten(),
        })
        .collect();
    extra.extend(references::section(md, &f.experiment.references, &ours, d));
    let mut line = line.unwrap_or_else(|| "no models".to_owned());
    for e in extra {
        line.push_str("; ");
        line.push_str(&e);
    }
    page.line(id, line);
    Ok(())
}

fn capital(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or(String::new(), |f| {
        f.to_uppercase().collect::<String>() + c.as_str()
    })
}

/// The mean `ln ns / ln(nd/d)` over the larger half of the single grids with a ratio, against
/// the `d` a `d`-way decomposition predicts.
fn ratio_sentence(r: &GridStudyResult, d: usize) -> Option<String> {
    let mut rows: Vec<(f64, f64)> = r
        .matched
        .iter()
        .filter_map(|row| Some((row.ns, row.ratio?)))
        .collect();
    if rows.is_empty() {
        return None;
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    let large = &rows[rows.len() / 2..];
    let mean = large.iter().map(|r| r.1).sum::<f64>() / large.len() as f64;
    let rel = (mean - d as f64).abs() / d as f64;
    let over = match large.len() {
        1 => format!("For the largest single grid (ns = {})", large[0].0),
        n => format!("Over the {n} largest single grids (ns ≥ {})", large[0].0),
    };
    Some(format!(
        "{over} the mean ratio is {mean:.2}, {} of the {d} that `nd = {d}·ns^(1/{d})` predicts.",
        if rel <= 0.1 {
            format!("within {:.0} %", (100.0 * rel).ceil())
        } else {
            format!("{:.0} % away", 100.0 * rel)
        }
    ))
}

/// For every node count per joint shared by several splits: the spread of precision and
/// samples across the splits.
fn split_sentences(pts: &[GridPoint]) -> Vec<String> {
    let uniform_q = |p: &GridPoint| {
        let q = p.grids.first()?.nodes().first().copied()?;
        p.grids
            .iter()
            .all(|g| g.nodes().iter().all(|&n| n == q))
            .then_some(q)
    };
    let mut qs: Vec<usize> = pts.iter().filter_map(uniform_q).collect();
    qs.sort_unstable();
    qs.dedup();
    qs.into_iter()
        .filter_map(|q| {
            let same: Vec<&GridPoint> = pts.iter().filter(|p| uniform_q(p) == Some(q)).collect();
            if same.len() < 2 {
                return None;
            }
            let errs: Vec<f64> = same.iter().map(|p| p.stats.position_mean_mm()).collect();
            let lo = errs.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = errs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let most = same.iter().max_by_key(|p| p.samples)?;
            let fewest = same.iter().min_by_key(|p| p.samples)?;
            Some(format!(
                "With {q} nodes per joint the mean error ranges over {}–{} mm across {} splits \
                 (a factor {}), while the samples fall from {} ({}) to {} ({}).",
                mm(lo),
                mm(hi),
                same.len(),
                significant(hi / lo),
                most.samples,
                split_name(most),
                fewest.samples,
                split_name(fewest)
            ))
        })
        .collect()
}

/// The most precise model of every series, with its samples.
fn curve_summary(named: &[(String, Vec<GridPoint>)]) -> String {
    named
        .iter()
        .filter_map(|(n, pts)| {
            best(pts).map(|p| {
                format!(
                    "{n} {} mm with {} samples ({})",
                    mm(p.stats.position_mean_mm()),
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
        "### Least squares from more movements than nodes (docs/THEORY.md §8)\n\nEach block (or \
         the single map) is fitted by least squares from `k·N` uniformly random movements (`N` \
         its nodes) instead of one movement per node; samples count every movement, references \
         included. Mean position error in mm (samples).\n"
    );
    let heads: Vec<String> = ks.iter().map(|k| format!("least squares ×{k}")).collect();
    let mut cols: Vec<(&str, Align)> = vec![
        ("method", Align::Left),
        ("grid", Align::Left),
        ("interpolation", Align::Right),
    ];
    cols.extend(heads.iter().map(|h| (h.as_str(), Align::Right)));
    let mut t = Table::new(&cols);
    let cell = |p: Option<&GridPoint>| {
        p.map_or("—".to_owned(), |p| {
            format!("{} ({})", mm(p.stats.position_mean_mm()), p.samples)
        })
    };
    for method in Method::ALL {
        let interp = match method {
            Method::Single => &r.single,
            Method::Decomposition => &r.decomposed,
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
            let mut row = vec![
                method.to_string(),
                label.to_owned(),
                cell(interp.iter().find(|p| p.label == label)),
            ];
            for k in &ks {
                row.push(cell(
                    r.least_squares
                        .iter()
                        .filter(|l| l.method == method && l.per_node == *k)
                        .flat_map(|l| &l.points)
                        .find(|p| p.label == label),
                ));
            }
            t.row(row);
        }
    }
    md.push_str(&t.render());
    for l in &r.least_squares {
        let _ = writeln!(
            md,
            "#### {}, least squares ×{} random movements per node\n",
            l.method, l.per_node
        );
        md.push_str(&point_table(&l.points));
    }
}

/// One line: the best least-squares decomposition against the best interpolating one.
fn least_squares_summary(r: &GridStudyResult) -> Option<String> {
    let ls = r
        .least_squares
        .iter()
        .filter(|l| l.method == Method::Decomposition)
        .max_by_key(|l| l.per_node)?;
    let b = best(&ls.points)?;
    let i = best(&r.decomposed)?;
    let (eb, ei) = (b.stats.position_mean_mm(), i.stats.position_mean_mm());
    let mut line = format!(
        "the best least-squares decomposition (×{} movements per node) reaches {} mm ({}, {} \
         samples), {} times the best interpolating one, {} mm ({}, {} samples)",
        ls.per_node,
        mm(eb),
        b.label,
        b.samples,
        significant(eb / ei),
        mm(ei),
        i.label,
        i.samples
    );
    if let Some((k, s)) = r
        .least_squares
        .iter()
        .filter(|l| l.method == Method::Single)
        .max_by_key(|l| l.per_node)
        .and_then(|l| best(&l.points).map(|p| (l.per_node, p)))
    {
        let _ = write!(
            line,
            "; single map by least squares (×{k}) at best {} mm ({}, {} samples)",
            mm(s.stats.position_mean_mm()),
            s.label,
            s.samples
        );
    }
    Some(line)
}
