//! Learning curves: mean lines with shaded +- std bands (the paper's Figures 7-8).

use crate::canvas::{self, Area, DrawResult};
use crate::error::VizError;
use crate::palette;
use plotters::prelude::*;
use std::path::Path;

/// One line on a panel: a mean over seeds, optionally with its standard deviation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub label: String,
    /// Abscissae (e.g. environment steps).
    pub x: Vec<f64>,
    /// Mean at each abscissa (same length as `x`).
    pub mean: Vec<f64>,
    /// Standard deviation at each abscissa, drawn as a band `mean +- std`.
    pub std: Option<Vec<f64>>,
    /// An explicit band `(lower, upper)` at each abscissa (e.g. a confidence interval),
    /// drawn instead of the `std` band.
    pub band: Option<(Vec<f64>, Vec<f64>)>,
}

/// One chart of curves.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CurvePanel {
    /// Title above the chart.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Lines, each in its own colour ([`palette::series_color`]).
    pub series: Vec<Series>,
}

/// Pixel size of one panel.
const PANEL_W: u32 = 640;
const PANEL_H: u32 = 460;

/// Trailing moving average: `out[i]` is the mean of `values[i+1-window ..= i]`
/// (fewer at the start), so the output has the input's length. `window` 0 or 1 copies.
/// Non-finite values are skipped in the averages (a window of only those gives NaN).
pub fn smooth(values: &[f64], window: usize) -> Vec<f64> {
    let w = window.max(1);
    (0..values.len())
        .map(|i| {
            let lo = (i + 1).saturating_sub(w);
            let (sum, n) = values[lo..=i]
                .iter()
                .filter(|v| v.is_finite())
                .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
            if n == 0 {
                f64::NAN
            } else {
                sum / n as f64
            }
        })
        .collect()
}

/// Renders `panels` side by side into the PNG `out` (each 640 x 460 pixels): per
/// series a line in a distinct colour, a translucent `mean +- std` band when `std` is
/// given, a legend in the emptiest corner, and axis labels. Non-finite points are
/// skipped.
pub fn plot_curves(panels: &[CurvePanel], out: &Path) -> Result<(), VizError> {
    if panels.is_empty() {
        return Err(VizError::Invalid("no curve panels".into()));
    }
    for p in panels {
        for s in &p.series {
            let std_ok = s.std.as_ref().is_none_or(|v| v.len() == s.x.len());
            let band_ok = s
                .band
                .as_ref()
                .is_none_or(|(l, h)| l.len() == s.x.len() && h.len() == s.x.len());
            if s.mean.len() != s.x.len() || !std_ok || !band_ok {
                return Err(VizError::Invalid(format!(
                    "series {:?} of panel {:?}: x, mean and std lengths differ",
                    s.label, p.title
                )));
            }
        }
    }
    let width = PANEL_W * panels.len() as u32;
    let (buf, ()) = canvas::draw_rgb(width, PANEL_H, &out.display().to_string(), |area| {
        area.fill(&palette::BACKGROUND)?;
        for (a, p) in area.split_evenly((1, panels.len())).iter().zip(panels) {
            draw_panel(a, p)?;
        }
        Ok(())
    })?;
    canvas::save_png(&buf, width, PANEL_H, out)
}

/// Finite `(x, lo, mean, hi)` points of a series.
fn points(s: &Series) -> Vec<(f64, f64, f64, f64)> {
    (0..s.x.len())
        .filter_map(|i| {
            let (x, m) = (s.x[i], s.mean[i]);
            if let Some((lo, hi)) = &s.band {
                let (l, h) = (lo[i], hi[i]);
                let ok = x.is_finite() && m.is_finite() && l.is_finite() && h.is_finite();
                return ok.then_some((x, l.min(m), m, h.max(m)));
            }
            let sd = s.std.as_ref().map_or(0.0, |v| v[i]);
            let sd = if sd.is_finite() { sd.abs() } else { 0.0 };
            (x.is_finite() && m.is_finite()).then_some((x, m - sd, m, m + sd))
        })
        .collect()
}

/// A range over `lo..hi` with 5% padding, widened when degenerate.
fn padded(lo: f64, hi: f64) -> std::ops::Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0..1.0;
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(1.0) {
        let d = 0.5 * lo.abs().max(1.0);
        return lo - d..hi + d;
    }
    lo - 0.05 * span..hi + 0.05 * span
}

fn draw_panel(area: &Area<'_>, panel: &CurvePanel) -> DrawResult<()> {
    let pts: Vec<_> = panel.series.iter().map(points).collect();
    let all = pts.iter().flatten();
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, lo, _, hi) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(lo);
        y1 = y1.max(hi);
    }
    let xr = if x0.is_finite() && x1 > x0 {
        x0..x1
    } else {
        padded(x0, x1)
    };
    let yr = padded(y0, y1);

    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, canvas::text_style(22.0))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(xr.clone(), yr.clone())?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .label_style(canvas::text_style(14.0))
        .axis_desc_style(canvas::text_style(16.0))
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| short_number(*v))
        .y_label_formatter(&|v| short_number(*v))
        .draw()?;

    // Bands under all lines.
    for (i, (s, p)) in panel.series.iter().zip(&pts).enumerate() {
        if (s.std.is_some() || s.band.is_some()) && p.len() >= 2 {
            let band: Vec<(f64, f64)> = p
                .iter()
                .map(|q| (q.0, q.3))
                .chain(p.iter().rev().map(|q| (q.0, q.1)))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                band,
                palette::series_color(i).mix(0.18).filled(),
            )))?;
        }
    }
    let mut any_label = false;
    for (i, (s, p)) in panel.series.iter().zip(&pts).enumerate() {
        let color = palette::series_color(i);
        let line = chart.draw_series(LineSeries::new(
            p.iter().map(|q| (q.0, q.2)),
            color.stroke_width(2),
        ))?;
        if !s.label.is_empty() {
            any_label = true;
            line.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3))
            });
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(emptiest_corner(&pts, &xr, &yr))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(canvas::text_style(14.0))
            .draw()?;
    }
    Ok(())
}

/// The corner of the chart holding the fewest curve points (where the legend hides least).
fn emptiest_corner(
    pts: &[Vec<(f64, f64, f64, f64)>],
    xr: &std::ops::Range<f64>,
    yr: &std::ops::Range<f64>,
) -> SeriesLabelPosition {
    let fx = |x: f64| (x - xr.start) / (xr.end - xr.start);
    let fy = |y: f64| (y - yr.start) / (yr.end - yr.start);
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let mut best = (usize::MAX, SeriesLabelPosition::UpperRight);
    for (pos, right, upper) in corners {
        let count = pts
            .iter()
            .flatten()
            .filter(|q| {
                let x = fx(q.0);
                let inx = if right { x > 0.6 } else { x < 0.4 };
                let iny = [q.1, q.2, q.3]
                    .iter()
                    .any(|&y| if upper { fy(y) > 0.6 } else { fy(y) < 0.4 });
                inx && iny
            })
            .count();
        if count < best.0 {
            best = (count, pos);
        }
    }
    best.1
}

/// Tick label: plain for moderate numbers, `1.5M`, `200k` for large, 3 significant digits.
fn short_number(v: f64) -> String {
    let a = v.abs();
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if a >= 1e6 {
        format!("{}M", trim(format!("{:.2}", v / 1e6)))
    } else if a >= 1e4 {
        format!("{}k", trim(format!("{:.1}", v / 1e3)))
    } else if a >= 100.0 || a == 0.0 {
        format!("{v:.0}")
    } else {
        trim(format!("{v:.3}"))
    }
}
