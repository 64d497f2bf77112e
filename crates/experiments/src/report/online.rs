//! The online study's section (E3, E4): learning curves, the table at chosen checkpoints, and
//! the paper's claims with the numbers behind each verdict.

use std::fmt::Write as _;

use super::{Align, Page, Table, mm};
use crate::Error;
use crate::config::ExperimentKind;
use crate::plot::{self, Band};
use crate::results::{OnlineResult, ResultFile};

/// Checkpoints shown in the table (those the run has), besides the last one.
const SHOWN: [usize; 6] = [0, 100, 250, 500, 1000, 1500];

fn rates(r: &[f64]) -> String {
    r.iter().map(f64::to_string).collect::<Vec<_>>().join("/")
}

fn lists(r: &[f64]) -> String {
    r.iter().map(f64::to_string).collect::<Vec<_>>().join(", ")
}

/// Writes the section of an online study.
pub fn section(f: &ResultFile, r: &OnlineResult, page: &mut Page<'_>) -> Result<(), Error> {
    let id = f.experiment.id.as_str();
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
        &page.out.join(format!("{id}_curves.svg")),
        &format!("{id}: online adaptation (mean ± std over runs)"),
        &bands,
    )?;
    let md = &mut page.md;
    let _ = writeln!(md, "![{id} learning curves]({id}_curves.svg)\n");
    if let ExperimentKind::Online(s) = &f.experiment.kind {
        let _ = writeln!(
            md,
            "{}, then {}: {} online samples per run, {} runs, test error on {} configurations \
             every {} samples. Rates: all blocks {}; one block only, best of {}; single map \
             (NLMS), best of {}.\n",
            s.robot.label(),
            s.deformation.label(),
            s.samples,
            s.seeds,
            s.test_points,
            s.eval_every,
            rates(&s.rates),
            lists(&s.only_rates),
            lists(&s.single_rates)
        );
    }
    let _ = writeln!(
        md,
        "Offline models of the intact robot, on the intact robot: single {} {} samples, {} mm; \
         decomposition {} {} samples, {} mm.\n",
        r.intact_single.label,
        r.intact_single.samples,
        mm(r.intact_single.stats.position_mean_mm()),
        r.intact_decomposed.label,
        r.intact_decomposed.samples,
        mm(r.intact_decomposed.stats.position_mean_mm())
    );
    let mut picks: Vec<usize> = SHOWN
        .iter()
        .filter_map(|n| r.checkpoints.iter().position(|c| c == n))
        .collect();
    if let Some(last) = r.checkpoints.len().checked_sub(1)
        && !picks.contains(&last)
    {
        picks.push(last);
    }
    let heads: Vec<String> = picks
        .iter()
        .map(|&i| format!("{} samples", r.checkpoints[i]))
        .collect();
    let mut cols: Vec<(&str, Align)> = vec![
        ("method", Align::Left),
        ("rates", Align::Left),
        ("chosen", Align::Left),
    ];
    cols.extend(heads.iter().map(|h| (h.as_str(), Align::Right)));
    let mut t = Table::new(&cols);
    for c in &r.curves {
        let mut row = vec![
            c.method.to_string(),
            rates(&c.rates),
            if c.chosen { "yes" } else { "" }.to_owned(),
        ];
        for &i in &picks {
            let at = |v: &[f64]| v.get(i).copied().unwrap_or(f64::NAN);
            row.push(format!("{} ± {}", mm(at(&c.mean_mm)), mm(at(&c.std_mm))));
        }
        t.row(row);
    }
    md.push_str(&t.render());
    let _ = writeln!(md, "### The paper's claims\n");
    let word = |holds: bool| if holds { "holds" } else { "does not hold" };
    for c in &r.claims {
        let _ = writeln!(md, "- **{}** — {}: {}", word(c.holds), c.claim, c.evidence);
    }
    md.push('\n');
    let held = r.claims.iter().filter(|c| c.holds).count();
    let verdicts: Vec<String> = r
        .claims
        .iter()
        .map(|c| format!("{} — {}", c.claim, word(c.holds)))
        .collect();
    page.line(
        id,
        format!(
            "{held} of {} of the paper's claims hold: {}",
            r.claims.len(),
            verdicts.join("; ")
        ),
    );
    Ok(())
}
