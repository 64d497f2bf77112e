//! Our numbers beside references (the paper's, an independent implementation's): the
//! references travel in the plan with their experiment, so this module knows no experiment;
//! each comparison sentence is computed from the matched pairs.

use kinedec_core::ErrorStats;
use std::fmt::Write as _;

use super::{Align, Table, mm, opt, significant, times_as_many};
use crate::config::{Arrangement, Method, Reference};
use crate::hypothesis::speedup_ratio;

/// Within this relative difference (in %) a precision counts as agreeing with its reference.
pub const AGREE_PERCENT: f64 = 5.0;

/// A reference "at about n samples" matches our nearest model only within this factor of n.
pub const NEAREST_FACTOR: f64 = 2.0;

/// One of our models, as a reference can match it.
#[derive(Debug, Clone, Copy)]
pub struct Ours<'a> {
    /// Single map or decomposition.
    pub method: Method,
    /// Data arrangement, for the studies that vary it.
    pub arrangement: Option<Arrangement>,
    /// Label, e.g. `3⁸`.
    pub label: &'a str,
    /// Samples.
    pub samples: usize,
    /// Test error.
    pub stats: &'a ErrorStats,
    /// For a single map: the decomposition's interpolated samples at its precision.
    pub nd: Option<f64>,
}

/// Our model that `r` refers to: same method (and arrangement and label when given), and the
/// same samples ±1, or the nearest samples on a log scale (within [`NEAREST_FACTOR`]) when
/// `r.nearest`.
pub fn find<'b, 'a>(r: &Reference, ours: &'b [Ours<'a>]) -> Option<&'b Ours<'a>> {
    let mut candidates = ours.iter().filter(|o| {
        o.method == r.method
            && r.arrangement.is_none_or(|a| o.arrangement == Some(a))
            && r.label.as_deref().is_none_or(|l| l == o.label)
    });
    if r.nearest {
        let d = |o: &Ours<'_>| ((o.samples as f64).ln() - r.samples.ln()).abs();
        candidates
            .min_by(|a, b| d(a).total_cmp(&d(b)))
            .filter(|o| d(o) <= NEAREST_FACTOR.ln())
    } else {
        candidates.find(|o| (o.samples as f64 - r.samples).abs() <= 1.0)
    }
}

/// The sources in order of first appearance.
fn sources(refs: &[Reference]) -> Vec<&str> {
    let mut v: Vec<&str> = Vec::new();
    for r in refs {
        if !v.contains(&r.source.as_str()) {
            v.push(&r.source);
        }
    }
    v
}

/// Writes the comparison tables and sentences for `refs` into `md` (nothing without
/// references); `d` is the number of blocks of the study's decomposition. Returns the
/// sentences on matched samples, for the summary line.
pub fn section(md: &mut String, refs: &[Reference], ours: &[Ours<'_>], d: usize) -> Vec<String> {
    if refs.is_empty() {
        return Vec::new();
    }
    let _ = writeln!(md, "### Against reference numbers\n");
    let matched: Vec<&Reference> = refs
        .iter()
        .filter(|r| r.matched_samples.is_some())
        .collect();
    let mut summary = Vec::new();
    let df = d as f64;
    if !matched.is_empty() {
        let _ = writeln!(
            md,
            "Samples the decomposition needs for a single map's precision: the reference's \
             `ns`, precision and `nd`, and ours for our single map with the same `ns` (the \
             nearest, where the reference gives an approximate `ns`). Ratio: \
             `ln ns / ln(nd/{d})`.\n"
        );
        let mut t = Table::new(&[
            ("source", Align::Left),
            ("ns", Align::Right),
            ("reference mm", Align::Right),
            ("reference nd", Align::Right),
            ("reference ratio", Align::Right),
            ("our model", Align::Left),
            ("our mm: mean ± std (95 %)", Align::Right),
            ("our nd", Align::Right),
            ("our ratio", Align::Right),
        ]);
        for r in &matched {
            let o = find(r, ours);
            let ns_ours = o.map(|o| o.samples as f64);
            t.row(vec![
                r.source.clone(),
                format!("{}{}", if r.nearest { "≈ " } else { "" }, r.samples),
                r.precision_mm.map_or("—".into(), mm),
                opt(r.matched_samples, 0),
                opt(
                    r.matched_samples
                        .and_then(|nd| speedup_ratio(r.samples, nd, df)),
                    2,
                ),
                o.map_or("—".into(), |o| format!("{} ({})", o.label, o.samples)),
                o.map_or("—".into(), |o| {
                    format!(
                        "{} ± {} ({})",
                        mm(o.stats.position_mean_mm()),
                        mm(o.stats.position_std_mm()),
                        mm(o.stats.position_q95_mm())
                    )
                }),
                opt(o.and_then(|o| o.nd), 0),
                opt(
                    o.and_then(|o| o.nd)
                        .zip(ns_ours)
                        .and_then(|(nd, ns)| speedup_ratio(ns, nd, df)),
                    2,
                ),
            ]);
        }
        md.push_str(&t.render());
        for source in sources(refs) {
            let pairs: Vec<(&Reference, &Ours<'_>, f64, f64)> = matched
                .iter()
                .filter(|r| r.source == source)
                .filter_map(|r| {
                    let o = find(r, ours)?;
                    Some((*r, o, o.nd?, r.matched_samples?))
                })
                .collect();
            let rows = matched.iter().filter(|r| r.source == source).count();
            if rows == 0 {
                continue;
            }
            let line = match pairs.as_slice() {
                [] if rows == 1 => format!("against {source}: no matched `nd` of ours"),
                [] => {
                    format!("against {source}: none of its {rows} rows has a matched `nd` of ours")
                }
                [(r, o, ours_nd, theirs)] => format!(
                    "against {source}: at {}{} samples ({}, {} samples) our decomposition \
                     needs {ours_nd:.0} samples, {} the reference's {theirs:.0}",
                    if r.nearest { "about " } else { "" },
                    r.samples,
                    o.label,
                    o.samples,
                    times_as_many(*ours_nd, *theirs)
                ),
                many => {
                    let mut q: Vec<f64> = many.iter().map(|(_, _, a, b)| a / b).collect();
                    q.sort_by(f64::total_cmp);
                    let n = q.len();
                    let median = if n % 2 == 1 {
                        q[n / 2]
                    } else {
                        0.5 * (q[n / 2 - 1] + q[n / 2])
                    };
                    format!(
                        "against {source}: our `nd` is {} times the reference's in the median \
                         over {n} rows (from {} to {})",
                        significant(median),
                        significant(q[0]),
                        significant(q[n - 1])
                    )
                }
            };
            let _ = writeln!(md, "**{}.**\n", capitalise(&line));
            summary.push(line);
        }
    }
    let precise: Vec<&Reference> = refs.iter().filter(|r| r.precision_mm.is_some()).collect();
    let plain: Vec<&&Reference> = precise
        .iter()
        .filter(|r| r.matched_samples.is_none())
        .collect();
    if !plain.is_empty() {
        let mut t = Table::new(&[
            ("source", Align::Left),
            ("model", Align::Left),
            ("samples", Align::Right),
            ("reference mm", Align::Right),
            ("ours mm", Align::Right),
            ("difference", Align::Right),
        ]);
        for r in &plain {
            let o = find(r, ours);
            let label = r.label.clone().unwrap_or_else(|| {
                let arrangement = r
                    .arrangement
                    .map_or(String::new(), |a| format!(", {a} data"));
                format!("{}{arrangement}", r.method)
            });
            t.row(vec![
                r.source.clone(),
                label,
                format!("{}", r.samples),
                r.precision_mm.map_or("—".into(), mm),
                o.map_or("not run".into(), |o| mm(o.stats.position_mean_mm())),
                o.zip(r.precision_mm)
                    .map_or("—".into(), |(o, p)| format!("{:+.1} %", percent(o, p))),
            ]);
        }
        md.push_str(&t.render());
    }
    for source in sources(refs) {
        let diffs: Vec<(String, f64)> = precise
            .iter()
            .filter(|r| r.source == source)
            .filter_map(|r| {
                let o = find(r, ours)?;
                Some((o.label.to_owned(), percent(o, r.precision_mm?)))
            })
            .collect();
        let Some((worst, w)) = diffs
            .iter()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .cloned()
        else {
            continue;
        };
        let agree = diffs
            .iter()
            .filter(|(_, p)| p.abs() <= AGREE_PERCENT)
            .count();
        let _ = writeln!(
            md,
            "**Precision against {source}:** ours is within {AGREE_PERCENT} % of the reference \
             for {agree} of {} models; the largest difference is {w:+.1} % ({worst}).\n",
            diffs.len()
        );
    }
    summary
}

/// Our mean error relative to the reference, in %.
fn percent(o: &Ours<'_>, reference_mm: f64) -> f64 {
    100.0 * (o.stats.position_mean_mm() - reference_mm) / reference_mm
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or(String::new(), |f| {
        f.to_uppercase().collect::<String>() + c.as_str()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(mean_mm: f64) -> ErrorStats {
        ErrorStats::from_errors(&[mean_mm * 1e-3], &[0.0]).expect("one sample")
    }

    /// The paper's "at about 10⁶ samples, 110" against our single map with `nd` samples.
    fn sentence(nd: f64) -> Vec<String> {
        let r = Reference {
            source: "paper".into(),
            method: Method::Single,
            label: None,
            arrangement: None,
            samples: 1e6,
            nearest: true,
            precision_mm: None,
            matched_samples: Some(110.0),
        };
        let s = stats(60.0);
        let ours = [
            Ours {
                method: Method::Single,
                arrangement: None,
                label: "4²·3¹⁰",
                samples: 944_784,
                stats: &s,
                nd: Some(nd),
            },
            Ours {
                method: Method::Single,
                arrangement: None,
                label: "3¹²",
                samples: 531_441,
                stats: &s,
                nd: Some(1.0),
            },
        ];
        let mut md = String::new();
        let lines = section(&mut md, &[r], &ours, 3);
        assert!(md.contains("| paper | ≈ 1000000 |"), "{md}");
        lines
    }

    #[test]
    fn the_verdict_follows_the_measured_samples() {
        let three = sentence(324.0);
        assert_eq!(three.len(), 1);
        assert!(three[0].contains("(4²·3¹⁰, 944784 samples)"), "{three:?}");
        assert!(
            three[0].contains("needs 324 samples, 2.9 times as many as the reference's 110"),
            "{three:?}"
        );
        let same = sentence(115.0);
        assert!(same[0].contains("about as many as (1.05×)"), "{same:?}");
        let fewer = sentence(40.0);
        assert!(fewer[0].contains("0.36 times as many as"), "{fewer:?}");
    }

    #[test]
    fn matching_is_by_method_label_and_samples() {
        let s = stats(5.0);
        let ours = [Ours {
            method: Method::Decomposition,
            arrangement: None,
            label: "4⁴+4⁴",
            samples: 513,
            stats: &s,
            nd: None,
        }];
        let mut r = Reference {
            source: "independent".into(),
            method: Method::Decomposition,
            label: Some("4⁴+4⁴".into()),
            arrangement: None,
            samples: 512.0,
            nearest: false,
            precision_mm: Some(5.78),
            matched_samples: None,
        };
        assert!(find(&r, &ours).is_some(), "one movement more still matches");
        let mut md = String::new();
        section(&mut md, std::slice::from_ref(&r), &ours, 2);
        assert!(
            md.contains(
                "within 5 % of the reference for 0 of 1 models; the largest difference is -13.5 %"
            ),
            "{md}"
        );
        r.samples = 600.0;
        assert!(find(&r, &ours).is_none());
        r.samples = 512.0;
        r.method = Method::Single;
        assert!(find(&r, &ours).is_none());
        r.method = Method::Decomposition;
        r.label = Some("5⁴+5⁴".into());
        assert!(find(&r, &ours).is_none());
    }
}
