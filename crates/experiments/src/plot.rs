//! SVG figures with plotters: log–log precision against samples, and online learning curves.
//!
//! Each figure is rendered into a string and written with [`write_text`] (atomically), so an
//! interrupted run never leaves half an SVG.

use plotters::prelude::*;
use std::path::Path;

use crate::Error;
use crate::results::write_text;

/// One series of a precision-vs-samples figure: `(samples, value, bar low, bar high)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Points, sorted by samples.
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// One band of a learning-curve figure: `(samples, mean, std)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Legend entry.
    pub name: String,
    /// Points, sorted by samples.
    pub points: Vec<(f64, f64, f64)>,
}

const COLORS: [RGBColor; 8] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x17, 0xbe, 0xcf),
];

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot {
        path: path.to_owned(),
        reason: e.to_string(),
    }
}

/// A tick label: plain numbers from 0.001 to 99 999, powers of ten otherwise.
fn tick(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".to_owned()
    } else if (1e-3..1e5).contains(&a) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        let e = a.log10().round() as i32;
        if (a - 10f64.powi(e)).abs() <= 1e-9 * a {
            format!("1e{e}")
        } else {
            format!("{v:.1e}")
        }
    }
}

/// Decade bounds `[10^⌊log lo⌋, 10^⌈log hi⌉]` around the positive finite values.
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (1.0, 10.0);
    }
    let lo = 10f64.powf(lo.log10().floor());
    let hi = 10f64.powf(hi.log10().ceil());
    if hi <= lo { (lo, lo * 10.0) } else { (lo, hi) }
}

/// Log–log figure of `y` against samples with vertical error bars.
pub fn precision_figure(
    path: &Path,
    title: &str,
    y_desc: &str,
    series: &[Series],
) -> Result<(), Error> {
    let (x0, x1) = log_range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = log_range(
        series
            .iter()
            .flat_map(|s| s.points.iter().flat_map(|p| [p.1, p.2, p.3])),
    );
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, (900, 620)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("samples (robot movements)")
        .y_desc(y_desc)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    for (i, s) in series.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p.1 > 0.0 && p.0 > 0.0)
            .map(|p| (p.0, p.1))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label(s.name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(|e| plot_err(path, e))?;
        chart
            .draw_series(s.points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(
                |&(x, y, lo, hi)| {
                    let lo = if lo > 0.0 { lo.min(y) } else { y0 };
                    ErrorBar::new_vertical(x, lo, y, hi.max(y), color.stroke_width(1), 6)
                },
            ))
            .map_err(|e| plot_err(path, e))?;
    }
    chart
        .configure_series_labels()
        .position(legend_corner(series, (x0, x1), (y0, y1)))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    drop(chart);
    drop(root);
    write_text(path, &svg)
}

/// The corner of a log–log figure that hides the fewest points under the legend (upper right
/// on ties): the legend takes about the outer 45 % of the width and 35 % of the height.
fn legend_corner(series: &[Series], x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    let frac = |v: f64, (lo, hi): (f64, f64)| (v.ln() - lo.ln()) / (hi.ln() - lo.ln());
    let pts: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .map(|p| (frac(p.0, x), frac(p.1, y)))
        .collect();
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let hidden = |right: bool, upper: bool| {
        pts.iter()
            .filter(|(px, py)| {
                (if right { *px > 0.55 } else { *px < 0.45 })
                    && (if upper { *py > 0.65 } else { *py < 0.35 })
            })
            .count()
    };
    let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
    for (pos, right, upper) in corners {
        let n = hidden(right, upper);
        if n < best.1 {
            best = (pos, n);
        }
    }
    best.0
}

/// Learning curves (log y) with ± std bands.
pub fn learning_figure(path: &Path, title: &str, bands: &[Band]) -> Result<(), Error> {
    let x1 = bands
        .iter()
        .flat_map(|b| b.points.iter().map(|p| p.0))
        .fold(1.0, f64::max);
    let (y0, y1) = log_range(
        bands
            .iter()
            .flat_map(|b| b.points.iter().flat_map(|p| [p.1, p.1 + p.2])),
    );
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, (900, 620)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x1, (y0..y1).log_scale())
        .map_err(|e| plot_err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("online samples")
        .y_desc("mean position error (mm)")
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    for (i, b) in bands.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let upper: Vec<(f64, f64)> = b
            .points
            .iter()
            .map(|p| (p.0, (p.1 + p.2).max(y0)))
            .collect();
        let lower: Vec<(f64, f64)> = b
            .points
            .iter()
            .rev()
            .map(|p| (p.0, (p.1 - p.2).max(p.1 * 0.05).max(y0)))
            .collect();
        let polygon: Vec<(f64, f64)> = upper.into_iter().chain(lower).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                polygon,
                color.mix(0.18).filled(),
            )))
            .map_err(|e| plot_err(path, e))?;
        chart
            .draw_series(LineSeries::new(
                b.points.iter().map(|p| (p.0, p.1.max(y0))),
                color.stroke_width(2),
            ))
            .map_err(|e| plot_err(path, e))?
            .label(b.name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    drop(chart);
    drop(root);
    write_text(path, &svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels() {
        assert_eq!(tick(1000.0), "1000");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(1e6), "1e6");
        assert_eq!(tick(1e-4), "1e-4");
        assert_eq!(tick(0.0), "0");
    }

    #[test]
    fn figures_are_svg_with_text() {
        let dir = std::env::temp_dir().join(format!("kinedec-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let p = dir.join("p.svg");
        precision_figure(
            &p,
            "test",
            "mean position error (mm)",
            &[Series {
                name: "single".into(),
                points: vec![(16.0, 700.0, 500.0, 900.0), (65536.0, 5.5, 2.0, 9.0)],
            }],
        )
        .expect("draws");
        let svg = std::fs::read_to_string(&p).expect("written");
        assert!(svg.starts_with("<svg") && svg.contains("<text") && svg.contains("single"));
        let l = dir.join("l.svg");
        learning_figure(
            &l,
            "curves",
            &[Band {
                name: "N2 only".into(),
                points: vec![(0.0, 400.0, 0.0), (50.0, 100.0, 20.0), (100.0, 10.0, 5.0)],
            }],
        )
        .expect("draws");
        let svg = std::fs::read_to_string(&l).expect("written");
        assert!(svg.contains("N2 only") && svg.contains("<polygon"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
