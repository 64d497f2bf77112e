//! The GMM study's section (E5): precision against samples for single and decomposed mixtures
//! on grid and random data, and the comparison with reference numbers.

use std::fmt::Write as _;

use super::references::{self, Ours};
use super::{Align, Page, Table, mm};
use crate::Error;
use crate::config::{Arrangement, ExperimentKind, Method};
use crate::plot::{self, Series};
use crate::results::{GmmPoint, GmmResult, ResultFile};

fn of(r: &GmmResult, method: Method, arrangement: Arrangement) -> Vec<&GmmPoint> {
    let mut v: Vec<&GmmPoint> = r
        .points
        .iter()
        .filter(|p| p.method == method && p.arrangement == arrangement)
        .collect();
    v.sort_by_key(|p| p.samples);
    v
}

fn best<'a>(pts: impl Iterator<Item = &'a GmmPoint>) -> Option<&'a GmmPoint> {
    pts.min_by(|a, b| {
        a.stats
            .position_mean_mm()
            .total_cmp(&b.stats.position_mean_mm())
    })
}

/// Writes the section of a GMM study.
pub fn section(f: &ResultFile, r: &GmmResult, page: &mut Page<'_>) -> Result<(), Error> {
    let id = f.experiment.id.as_str();
    let mut series = Vec::new();
    for method in Method::ALL {
        for arrangement in Arrangement::ALL {
            let points: Vec<(f64, f64, f64, f64)> = of(r, method, arrangement)
                .iter()
                .map(|p| {
                    let (m, s) = (p.stats.position_mean_mm(), p.stats.position_std_mm());
                    (p.samples as f64, m, m - s, m + s)
                })
                .collect();
            if !points.is_empty() {
                series.push(Series {
                    name: format!("{method}, {arrangement} data"),
                    points,
                });
            }
        }
    }
    plot::precision_figure(
        &page.out.join(format!("{id}_mean.svg")),
        &format!("{id}: GMM mean position error (bars ± 1 std)"),
        "mean position error (mm)",
        &series,
    )?;
    let md = &mut page.md;
    let _ = writeln!(md, "![{id} mean]({id}_mean.svg)\n");
    if let ExperimentKind::Gmm(s) = &f.experiment.kind {
        let _ = writeln!(
            md,
            "{}; {} test and {} validation configurations; the component count of each block is \
             chosen by validation error among `K ≈ samples / r` for r in {:?}, within {:?}.\n",
            s.robot.label(),
            s.test_points,
            s.validation_points,
            s.samples_per_component,
            s.components
        );
    }
    let mut t = Table::new(&[
        ("method", Align::Left),
        ("data", Align::Left),
        ("model", Align::Left),
        ("samples", Align::Right),
        ("components", Align::Left),
        ("validation mm", Align::Right),
        ("mean mm", Align::Right),
        ("std mm", Align::Right),
        ("95 % mm", Align::Right),
    ]);
    for p in &r.points {
        t.row(vec![
            p.method.to_string(),
            p.arrangement.to_string(),
            p.label.clone(),
            p.samples.to_string(),
            p.components
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join("+"),
            mm(p.validation_mm),
            mm(p.stats.position_mean_mm()),
            mm(p.stats.position_std_mm()),
            mm(p.stats.position_q95_mm()),
        ]);
    }
    md.push_str(&t.render());
    let grid = of(r, Method::Single, Arrangement::Grid);
    if let Some(w) = grid.windows(2).find(|w| {
        w[1].samples > w[0].samples && w[1].stats.position_mean_mm() > w[0].stats.position_mean_mm()
    }) {
        let _ = writeln!(
            md,
            "On grid data the single GMM is not monotone: {} ({} samples) {} mm against {} \
             ({} samples) {} mm. Grids with 2-node joints give EM only two distinct values per \
             such joint.\n",
            w[1].label,
            w[1].samples,
            mm(w[1].stats.position_mean_mm()),
            w[0].label,
            w[0].samples,
            mm(w[0].stats.position_mean_mm())
        );
    }
    let random = of(r, Method::Single, Arrangement::Random);
    if let (Some(g), Some(q)) = (best(grid.into_iter()), best(random.into_iter())) {
        let (eg, eq) = (g.stats.position_mean_mm(), q.stats.position_mean_mm());
        let _ = writeln!(
            md,
            "Best single GMM on random data {} mm ({} samples), on grid data {} mm ({} \
             samples): random data is {} for the single GMM.\n",
            mm(eq),
            q.samples,
            mm(eg),
            g.samples,
            if eq < eg { "better" } else { "not better" }
        );
    }
    let ours: Vec<Ours<'_>> = r
        .points
        .iter()
        .map(|p| Ours {
            method: p.method,
            arrangement: Some(p.arrangement),
            label: &p.label,
            samples: p.samples,
            stats: &p.stats,
            nd: None,
        })
        .collect();
    let d = match &f.experiment.kind {
        ExperimentKind::Gmm(s) => s.blocks.len(),
        _ => 2,
    };
    let mut extra = references::section(md, &f.experiment.references, &ours, d);
    let by = |m: Method| best(r.points.iter().filter(|p| p.method == m));
    if let (Some(s), Some(d)) = (by(Method::Single), by(Method::Decomposition)) {
        let mut line = format!(
            "best single GMM {} mm with {} samples; best decomposition {} mm with {} samples",
            mm(s.stats.position_mean_mm()),
            s.samples,
            mm(d.stats.position_mean_mm()),
            d.samples
        );
        for r in &f.experiment.references {
            if let (Some(o), Some(p)) = (references::find(r, &ours), r.precision_mm) {
                let _ = write!(
                    line,
                    "; {} on {} {} samples {} mm ({} ≈ {} mm)",
                    o.method,
                    o.samples,
                    o.arrangement.map_or("", Arrangement::name),
                    mm(o.stats.position_mean_mm()),
                    r.source,
                    mm(p)
                );
            }
        }
        extra.insert(0, line);
    }
    let _ = writeln!(md, "**Summary:** {}.\n", extra.join("; "));
    page.line(id, extra.join("; "));
    Ok(())
}
