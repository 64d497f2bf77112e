//! The hypothesis check in words and tables: the text table printed on stdout, the summary
//! line, and what the small grids below the check's threshold did.

use std::fmt::Write as _;

use super::{mm, opt};
use crate::hypothesis::HypothesisCheck;
use crate::results::GridPoint;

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
        verdict(chk).to_uppercase()
    );
    s
}

/// `holds` or `fails`.
pub fn verdict(chk: &HypothesisCheck) -> &'static str {
    if chk.holds { "holds" } else { "fails" }
}

/// The one-line outcome for the summary, for a `d`-way decomposition.
pub fn summary_line(chk: &HypothesisCheck, d: usize) -> String {
    format!(
        "hypothesis {}: mean ln ns / ln(nd/{d}) = {} over {} rows with ns ≥ {}",
        verdict(chk),
        opt(chk.mean_ratio, 3),
        chk.rows_counted,
        chk.min_ns
    )
}

/// Whether the single maps below the check's threshold got more precise with more samples:
/// the first pair where more samples gave a larger error, or that none did.
pub fn below_threshold(single: &[GridPoint], min_ns: f64) -> Option<String> {
    let mut small: Vec<&GridPoint> = single
        .iter()
        .filter(|p| (p.samples as f64) < min_ns)
        .collect();
    if small.len() < 2 {
        return None;
    }
    small.sort_by_key(|p| p.samples);
    let worse = small.windows(2).find(|w| {
        w[1].stats.position_mean_mm() >= w[0].stats.position_mean_mm()
            && w[1].samples > w[0].samples
    });
    Some(match worse {
        Some(w) => format!(
            "Below ns = {min_ns} our single-map curve is not monotone: {} ({} samples) has {} mm \
             against {} mm for {} ({} samples), so a matched `nd` there is unstable.",
            w[1].label,
            w[1].samples,
            mm(w[1].stats.position_mean_mm()),
            mm(w[0].stats.position_mean_mm()),
            w[0].label,
            w[0].samples
        ),
        None => format!(
            "Below ns = {min_ns} our {} single maps get more precise with every step in samples \
             (from {} mm to {} mm).",
            small.len(),
            mm(small[0].stats.position_mean_mm()),
            mm(small[small.len() - 1].stats.position_mean_mm())
        ),
    })
}
