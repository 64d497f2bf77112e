//! The hypothesis check of docs/THEORY.md §7: samples at matched precision, and the ratio
//! `ln ns / ln(nd/2)`.
//!
//! The paper's claim is that a 2-way decomposition reaches the precision of a single learner
//! trained on `ns` samples with about `nd = 2·√ns` samples, i.e. `ln ns / ln(nd/2) ≈ 2`. We test
//! it on our own measured curves: for each single-PSOM grid with precision `p`, the
//! decomposition's precision-vs-samples curve is interpolated in log–log coordinates to find the
//! `nd` at which it reaches `p`.

use serde::{Deserialize, Serialize};

/// One measured point of a precision-vs-samples curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Samples (robot movements) used.
    pub samples: f64,
    /// Precision reached: mean end-effector position error, in mm.
    pub precision_mm: f64,
}

/// The lower envelope of a curve: for each sample count, the best precision reachable with at
/// most that many samples. Sorted by samples; precision strictly decreasing. Points with
/// non-positive or non-finite values are dropped (they have no logarithm).
pub fn lower_envelope(curve: &[CurvePoint]) -> Vec<CurvePoint> {
    let mut pts: Vec<CurvePoint> = curve
        .iter()
        .copied()
        .filter(|p| {
            p.samples.is_finite()
                && p.samples > 0.0
                && p.precision_mm.is_finite()
                && p.precision_mm > 0.0
        })
        .collect();
    pts.sort_by(|a, b| {
        a.samples
            .total_cmp(&b.samples)
            .then(a.precision_mm.total_cmp(&b.precision_mm))
    });
    let mut env: Vec<CurvePoint> = Vec::with_capacity(pts.len());
    for p in pts {
        match env.last() {
            Some(last) if p.precision_mm >= last.precision_mm => {}
            Some(last) if p.samples == last.samples => {}
            _ => env.push(p),
        }
    }
    env
}

/// Where a target precision falls relative to a curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "samples")]
pub enum Matched {
    /// Reached at this (interpolated) number of samples.
    At(f64),
    /// Even the smallest measured point is at least as precise: at most this many samples.
    AtMost(f64),
    /// The curve never gets this precise: more than this many samples would be needed.
    MoreThan(f64),
    /// The curve is empty.
    NoData,
}

/// The number of samples at which `curve` reaches `precision_mm`, by linear interpolation of
/// `ln samples` against `ln precision` between the two enclosing points of its lower envelope.
///
/// ```
/// use kinedec_experiments::hypothesis::{samples_at_precision, CurvePoint, Matched};
/// let curve = [
///     CurvePoint { samples: 10.0, precision_mm: 100.0 },
///     CurvePoint { samples: 1000.0, precision_mm: 1.0 },
/// ];
/// let Matched::At(n) = samples_at_precision(&curve, 10.0) else { panic!() };
/// assert!((n - 100.0).abs() < 1e-9);
/// assert_eq!(samples_at_precision(&curve, 0.5), Matched::MoreThan(1000.0));
/// ```
pub fn samples_at_precision(curve: &[CurvePoint], precision_mm: f64) -> Matched {
    let env = lower_envelope(curve);
    let (Some(first), Some(last)) = (env.first(), env.last()) else {
        return Matched::NoData;
    };
    if !(precision_mm.is_finite() && precision_mm > 0.0) {
        return Matched::NoData;
    }
    if precision_mm >= first.precision_mm {
        return if precision_mm == first.precision_mm {
            Matched::At(first.samples)
        } else {
            Matched::AtMost(first.samples)
        };
    }
    if precision_mm < last.precision_mm {
        return Matched::MoreThan(last.samples);
    }
    let lp = precision_mm.ln();
    for w in env.windows(2) {
        let (a, b) = (w[0], w[1]);
        if precision_mm <= a.precision_mm && precision_mm >= b.precision_mm {
            let (la, lb) = (a.precision_mm.ln(), b.precision_mm.ln());
            let t = (la - lp) / (la - lb);
            let ln_n = a.samples.ln() + t * (b.samples.ln() - a.samples.ln());
            return Matched::At(ln_n.exp());
        }
    }
    // Unreachable for a strictly decreasing envelope; be conservative.
    Matched::MoreThan(last.samples)
}

/// `ln ns / ln(nd / d)` for a `d`-way decomposition (the paper's `d = 2`), when defined
/// (`ns > 1`, `nd > d`).
pub fn speedup_ratio(ns: f64, nd: f64, d: f64) -> Option<f64> {
    (ns > 1.0 && nd > d && ns.is_finite() && nd.is_finite()).then(|| ns.ln() / (nd / d).ln())
}

/// One row of the hypothesis table: a single-learner grid and its matched decomposition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HypothesisRow {
    /// Label of the single learner's grid, e.g. `5⁵·4³`.
    pub grid: String,
    /// Samples of the single learner.
    pub ns: f64,
    /// Its precision (mean position error, mm).
    pub precision_mm: f64,
    /// Interpolated samples of the decomposition at the same precision (`None` when out of
    /// the measured range).
    pub nd: Option<f64>,
    /// `ln ns / ln(nd/2)`, when defined.
    pub ratio: Option<f64>,
    /// Why `nd` or the ratio is missing, if it is.
    pub note: Option<String>,
}

/// The outcome of the hypothesis check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HypothesisCheck {
    /// All rows, in the order of the single learner's grids.
    pub rows: Vec<HypothesisRow>,
    /// Only rows with `ns ≥ min_ns` and a defined ratio count.
    pub min_ns: f64,
    /// Mean ratio over the counted rows.
    pub mean_ratio: Option<f64>,
    /// How many rows were counted.
    pub rows_counted: usize,
    /// The accepted band for the mean ratio.
    pub band: [f64; 2],
    /// Fewest counted rows for the check to be meaningful.
    pub min_rows: usize,
    /// Whether the hypothesis holds.
    pub holds: bool,
}

/// Runs the check: `singles` are `(grid label, ns, precision)`; `decomposed` the curve of the
/// `d`-way decomposition.
pub fn check(
    singles: &[(String, f64, f64)],
    decomposed: &[CurvePoint],
    d: f64,
    min_ns: f64,
    band: [f64; 2],
    min_rows: usize,
) -> HypothesisCheck {
    let rows: Vec<HypothesisRow> = singles
        .iter()
        .map(|(grid, ns, p)| {
            let (nd, note) = match samples_at_precision(decomposed, *p) {
                Matched::At(n) => (Some(n), None),
                Matched::AtMost(n) => (
                    None,
                    Some(format!(
                        "decomposition is this precise already with {n} samples"
                    )),
                ),
                Matched::MoreThan(n) => (
                    None,
                    Some(format!(
                        "decomposition never this precise (its most precise model: {n} samples)"
                    )),
                ),
                Matched::NoData => (None, Some("no decomposition data".to_owned())),
            };
            let ratio = nd.and_then(|nd| speedup_ratio(*ns, nd, d));
            let note = note.or_else(|| {
                ratio
                    .is_none()
                    .then(|| "ratio undefined (ns ≤ 1 or nd ≤ d)".to_owned())
            });
            HypothesisRow {
                grid: grid.clone(),
                ns: *ns,
                precision_mm: *p,
                nd,
                ratio,
                note,
            }
        })
        .collect();
    let counted: Vec<f64> = rows
        .iter()
        .filter(|r| r.ns >= min_ns)
        .filter_map(|r| r.ratio)
        .collect();
    let mean_ratio =
        (!counted.is_empty()).then(|| counted.iter().sum::<f64>() / counted.len() as f64);
    let holds =
        counted.len() >= min_rows && mean_ratio.is_some_and(|m| m >= band[0] && m <= band[1]);
    HypothesisCheck {
        rows,
        min_ns,
        mean_ratio,
        rows_counted: counted.len(),
        band,
        min_rows,
        holds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn pt(samples: f64, precision_mm: f64) -> CurvePoint {
        CurvePoint {
            samples,
            precision_mm,
        }
    }

    /// A decomposition with p(nd) = C·(nd/2)^-a and a single learner with p(ns) = C·ns^-(a/2):
    /// the ratio is exactly 2 everywhere.
    #[test]
    fn exact_square_root_law_gives_ratio_two() {
        let (c, a) = (2000.0_f64, 1.7_f64);
        let decomposed: Vec<CurvePoint> = [4.0, 10.0, 32.0, 100.0, 300.0, 1250.0, 5000.0]
            .iter()
            .map(|&nd: &f64| pt(nd, c * (nd / 2.0).powf(-a)))
            .collect();
        let singles: Vec<(String, f64, f64)> = [16.0, 1296.0, 65536.0, 390625.0]
            .iter()
            .map(|&ns: &f64| (format!("{ns}"), ns, c * ns.powf(-a / 2.0)))
            .collect();
        let chk = check(&singles, &decomposed, 2.0, 1000.0, [1.8, 2.2], 2);
        for r in &chk.rows {
            let nd = r.nd.expect("in range");
            assert_relative_eq!(nd, 2.0 * r.ns.sqrt(), max_relative = 1e-9);
            assert_relative_eq!(r.ratio.expect("defined"), 2.0, max_relative = 1e-9);
        }
        assert_eq!(chk.rows_counted, 3);
        assert_relative_eq!(chk.mean_ratio.expect("rows"), 2.0, max_relative = 1e-9);
        assert!(chk.holds);
    }

    #[test]
    fn a_linear_law_fails_the_check() {
        // nd = ns: no speed-up at all, ratio ln ns / ln(ns/2) ≈ 1.07 for large ns.
        let decomposed: Vec<CurvePoint> = [10.0, 100.0, 1e4, 1e6]
            .iter()
            .map(|&n| pt(n, 1000.0 / n))
            .collect();
        let singles = vec![("a".to_owned(), 1e3, 1.0), ("b".to_owned(), 1e5, 0.01)];
        let chk = check(&singles, &decomposed, 2.0, 1000.0, [1.8, 2.2], 1);
        assert_eq!(chk.rows_counted, 2);
        assert!(chk.mean_ratio.expect("rows") < 1.2);
        assert!(!chk.holds);
    }

    #[test]
    fn out_of_range_precisions_are_reported_not_extrapolated() {
        let curve = [pt(10.0, 100.0), pt(100.0, 10.0), pt(1000.0, 1.0)];
        assert_eq!(samples_at_precision(&curve, 500.0), Matched::AtMost(10.0));
        assert_eq!(samples_at_precision(&curve, 0.1), Matched::MoreThan(1000.0));
        assert_eq!(samples_at_precision(&curve, 100.0), Matched::At(10.0));
        assert_eq!(samples_at_precision(&[], 1.0), Matched::NoData);
        assert_eq!(samples_at_precision(&curve, f64::NAN), Matched::NoData);
        let singles = vec![
            ("coarse".to_owned(), 2000.0, 500.0),
            ("fine".to_owned(), 1e6, 0.1),
        ];
        let chk = check(&singles, &curve, 2.0, 1000.0, [1.8, 2.2], 1);
        assert!(chk.rows.iter().all(|r| r.nd.is_none() && r.note.is_some()));
        assert_eq!(chk.rows_counted, 0);
        assert_eq!(chk.mean_ratio, None);
        assert!(!chk.holds, "no counted rows must not pass");
    }

    #[test]
    fn interpolated_samples_are_monotone_in_precision() {
        // A non-monotone measured curve (a mixed grid that is worse than a smaller one).
        let curve = [
            pt(2.0, 1100.0),
            pt(32.0, 500.0),
            pt(40.0, 600.0),
            pt(162.0, 45.0),
            pt(512.0, 5.0),
            pt(1250.0, 0.3),
        ];
        let env = lower_envelope(&curve);
        assert!(
            env.windows(2)
                .all(|w| w[0].samples < w[1].samples && w[0].precision_mm > w[1].precision_mm)
        );
        assert_eq!(env.len(), 5, "the dominated point (40, 600) is dropped");
        let mut last = 0.0;
        for i in 0..200 {
            let p = 1000.0 * (0.3_f64 / 1000.0).powf(f64::from(i) / 199.0);
            let Matched::At(n) = samples_at_precision(&curve, p) else {
                panic!("{p} is inside the curve's range");
            };
            assert!(
                n >= last,
                "samples decrease from {last} to {n} at precision {p}"
            );
            last = n;
        }
        // Interpolation reproduces the measured points.
        for q in &env {
            let Matched::At(n) = samples_at_precision(&curve, q.precision_mm) else {
                panic!()
            };
            assert_relative_eq!(n, q.samples, max_relative = 1e-12);
        }
    }

    #[test]
    fn ratio_is_undefined_at_the_edges() {
        assert_eq!(speedup_ratio(1.0, 10.0, 2.0), None);
        assert_eq!(speedup_ratio(100.0, 2.0, 2.0), None);
        assert_relative_eq!(
            speedup_ratio(65536.0, 512.0, 2.0).expect("defined"),
            2.0,
            max_relative = 1e-12
        );
    }
}
