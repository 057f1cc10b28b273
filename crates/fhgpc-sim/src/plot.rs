//! Hand-written SVG line charts for the main job (no plotting crate).

use std::fmt::Write;

/// Plot area of one panel in SVG user units.
const WIDTH: f64 = 900.0;
const PANEL_HEIGHT: f64 = 220.0;
const MARGIN_LEFT: f64 = 70.0;
const MARGIN_RIGHT: f64 = 170.0;
const MARGIN_TOP: f64 = 30.0;
const MARGIN_BOTTOM: f64 = 45.0;
/// Colour cycle (Tableau 10), one per series in order.
const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

/// The `i`-th colour of the palette (it repeats after eight), to pair
/// series such as an estimate and its true value.
///
/// ```
/// assert_eq!(fhgpc_sim::plot::colour(0), fhgpc_sim::plot::colour(8));
/// ```
pub fn colour(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

/// How a series is drawn.
///
/// ```
/// assert_ne!(fhgpc_sim::plot::Stroke::Solid, fhgpc_sim::plot::Stroke::Dashed);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stroke {
    /// A solid line.
    Solid,
    /// A dashed line (set points, true values, bounds).
    Dashed,
}

/// One line: `(x[i], y[i])`, broken where either is NaN.
///
/// ```
/// use fhgpc_sim::plot::{Series, Stroke};
/// let s = Series::new("y", &[0.0, 1.0], &[0.0, 2.0], Stroke::Solid);
/// assert_eq!(s.label, "y");
/// ```
#[derive(Clone, Debug)]
pub struct Series<'a> {
    /// Legend text.
    pub label: String,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates (same length as `x`).
    pub y: &'a [f64],
    /// Line style.
    pub stroke: Stroke,
    /// Colour (`None`: the next of the palette).
    pub colour: Option<&'static str>,
}

impl<'a> Series<'a> {
    /// A series in the palette's next colour.
    pub fn new(label: &str, x: &'a [f64], y: &'a [f64], stroke: Stroke) -> Self {
        Self {
            label: label.to_owned(),
            x,
            y,
            stroke,
            colour: None,
        }
    }

    /// The same series in a given colour.
    pub fn coloured(mut self, colour: &'static str) -> Self {
        self.colour = Some(colour);
        self
    }
}

/// One chart of a figure, with its own axes.
///
/// ```
/// use fhgpc_sim::plot::{Panel, Series, Stroke};
/// let x = [0.0, 1.0, 2.0];
/// let mut p = Panel::new("output", "t (s)", "y");
/// p.series.push(Series::new("y", &x, &x, Stroke::Solid));
/// p.hlines.push((1.5, "limit".into()));
/// assert_eq!(p.series.len(), 1);
/// ```
#[derive(Clone, Debug)]
pub struct Panel<'a> {
    /// Title above the chart.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series<'a>>,
    /// Horizontal reference lines (value, legend text), drawn dashed grey.
    pub hlines: Vec<(f64, String)>,
}

impl<'a> Panel<'a> {
    /// An empty panel.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_owned(),
            x_label: x_label.to_owned(),
            y_label: y_label.to_owned(),
            series: Vec::new(),
            hlines: Vec::new(),
        }
    }
}

/// `[lo, hi]` over the finite values, widened when degenerate.
fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    Some((lo - pad, hi + pad))
}

/// About five round tick values over `[lo, hi]` (steps 1, 2, 5 × 10ⁿ).
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Indices to draw of a long series: per column of the plot the first,
/// lowest, highest and last point, in order, so spikes survive.
fn decimate(x: &[f64], y: &[f64], x0: f64, x1: f64, columns: usize) -> Vec<usize> {
    let n = x.len().min(y.len());
    if n <= 4 * columns {
        return (0..n).collect();
    }
    let mut keep = Vec::with_capacity(4 * columns + 2);
    let column = |i: usize| (((x[i] - x0) / (x1 - x0)) * columns as f64) as i64;
    let mut start = 0;
    while start < n {
        let c = column(start);
        let mut end = start + 1;
        while end < n && column(end) == c {
            end += 1;
        }
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let mut picks = [start, lo, hi, end - 1];
        picks.sort_unstable();
        for p in picks {
            if keep.last() != Some(&p) {
                keep.push(p);
            }
        }
        start = end;
    }
    keep
}

/// An SVG document of the panels stacked vertically under a title.
///
/// ```
/// use fhgpc_sim::plot::{figure, Panel, Series, Stroke};
/// let t = [0.0, 1.0, 2.0];
/// let y = [0.0, f64::NAN, 1.0];
/// let mut p = Panel::new("output", "t (s)", "y");
/// p.series.push(Series::new("y", &t, &y, Stroke::Solid));
/// let svg = figure("demo", &[p]);
/// assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
/// assert_eq!(svg.matches("<path").count(), 1);
/// ```
pub fn figure(title: &str, panels: &[Panel<'_>]) -> String {
    let height = 40.0 + PANEL_HEIGHT * panels.len() as f64;
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" viewBox="0 0 {WIDTH} {height}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" font-size="15" text-anchor="middle">{}</text>"#,
        WIDTH / 2.0,
        escape(title)
    );
    for (i, panel) in panels.iter().enumerate() {
        draw_panel(&mut s, panel, 40.0 + PANEL_HEIGHT * i as f64);
    }
    s.push_str("</svg>\n");
    s
}

fn draw_panel(s: &mut String, panel: &Panel<'_>, top: f64) {
    let (left, right) = (MARGIN_LEFT, WIDTH - MARGIN_RIGHT);
    let (y_top, y_bottom) = (top + MARGIN_TOP, top + PANEL_HEIGHT - MARGIN_BOTTOM);
    let xs = range(panel.series.iter().flat_map(|se| se.x.iter().copied()));
    let ys = range(
        panel
            .series
            .iter()
            .flat_map(|se| se.y.iter().copied())
            .chain(panel.hlines.iter().map(|h| h.0)),
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" font-size="13" text-anchor="middle">{}</text>"#,
        (left + right) / 2.0,
        top + 18.0,
        escape(&panel.title)
    );
    let _ = writeln!(
        s,
        r##"<rect x="{left}" y="{y_top}" width="{}" height="{}" fill="none" stroke="#444"/>"##,
        right - left,
        y_bottom - y_top
    );
    let (Some((x0, x1)), Some((y0, y1))) = (xs, ys) else {
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle" fill="grey">no data</text>"#,
            (left + right) / 2.0,
            (y_top + y_bottom) / 2.0
        );
        return;
    };
    let px = |x: f64| left + (x - x0) / (x1 - x0) * (right - left);
    let py = |y: f64| y_bottom - (y - y0) / (y1 - y0) * (y_bottom - y_top);
    for t in ticks(x0, x1) {
        let _ = writeln!(
            s,
            r##"<line x1="{0:.1}" y1="{y_top}" x2="{0:.1}" y2="{y_bottom}" stroke="#ddd"/><text x="{0:.1}" y="{1}" text-anchor="middle">{2}</text>"##,
            px(t),
            y_bottom + 14.0,
            t
        );
    }
    for t in ticks(y0, y1) {
        let _ = writeln!(
            s,
            r##"<line x1="{left}" y1="{0:.1}" x2="{right}" y2="{0:.1}" stroke="#ddd"/><text x="{1}" y="{2:.1}" text-anchor="end">{3}</text>"##,
            py(t),
            left - 4.0,
            py(t) + 4.0,
            format_tick(t)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
        (left + right) / 2.0,
        y_bottom + 32.0,
        escape(&panel.x_label)
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate({},{}) rotate(-90)" text-anchor="middle">{}</text>"#,
        left - 50.0,
        (y_top + y_bottom) / 2.0,
        escape(&panel.y_label)
    );
    let mut legend_y = y_top + 10.0;
    let mut legend = |s: &mut String, label: &str, colour: &str, dash: &str| {
        let _ = writeln!(
            s,
            r#"<line x1="{0}" y1="{1:.1}" x2="{2}" y2="{1:.1}" stroke="{colour}" stroke-width="2"{dash}/><text x="{3}" y="{4:.1}">{5}</text>"#,
            right + 8.0,
            legend_y,
            right + 30.0,
            right + 34.0,
            legend_y + 4.0,
            escape(label)
        );
        legend_y += 14.0;
    };
    for (value, label) in &panel.hlines {
        let _ = writeln!(
            s,
            r##"<line x1="{left}" y1="{0:.2}" x2="{right}" y2="{0:.2}" stroke="#888" stroke-dasharray="6 4"/>"##,
            py(*value)
        );
        legend(s, label, "#888", r#" stroke-dasharray="6 4""#);
    }
    for (i, se) in panel.series.iter().enumerate() {
        let colour = se.colour.unwrap_or(colour(i));
        let dash = match se.stroke {
            Stroke::Solid => "",
            Stroke::Dashed => r#" stroke-dasharray="5 3""#,
        };
        let mut d = String::new();
        let mut pen_down = false;
        for k in decimate(se.x, se.y, x0, x1, (right - left) as usize) {
            let (x, y) = (se.x[k], se.y[k]);
            if !(x.is_finite() && y.is_finite()) {
                pen_down = false;
                continue;
            }
            let _ = write!(
                d,
                "{}{:.1},{:.2}",
                if pen_down { " L" } else { " M" },
                px(x),
                py(y)
            );
            pen_down = true;
        }
        if !d.is_empty() {
            let _ = writeln!(
                s,
                r#"<path d="{}" fill="none" stroke="{colour}" stroke-width="1.2"{dash}/>"#,
                d.trim_start()
            );
        }
        legend(s, &se.label, colour, dash);
    }
}

/// Tick text without float noise (`0.30000000000000004` → `0.3`).
fn format_tick(t: f64) -> String {
    let s = format!("{t:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let t = ticks(0.0, 8000.0);
        assert_eq!(t, [0.0, 2000.0, 4000.0, 6000.0, 8000.0]);
        let t = ticks(-0.13, 0.13);
        assert!(t.iter().all(|v| (-0.13..=0.13).contains(v)) && t.len() >= 3);
        assert_eq!(format_tick(0.1 + 0.2), "0.3");
    }

    /// Decimation keeps the extremes of every column, so a one-sample spike
    /// is still drawn.
    #[test]
    fn decimation_keeps_spikes() {
        let x: Vec<f64> = (0..20_000).map(f64::from).collect();
        let mut y = vec![0.0; 20_000];
        y[12_345] = 5.0;
        let keep = decimate(&x, &y, 0.0, 19_999.0, 500);
        assert!(keep.len() <= 4 * 500 + 4);
        assert!(keep.contains(&12_345));
        assert!(keep.windows(2).all(|w| w[0] < w[1]));
        assert_eq!((keep[0], *keep.last().unwrap()), (0, 19_999));
    }

    #[test]
    fn nan_breaks_the_line_and_empty_panels_say_so() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [0.0, 1.0, f64::NAN, 1.0];
        let mut p = Panel::new("p", "x", "y");
        p.series.push(Series::new("s", &x, &y, Stroke::Solid));
        let svg = figure("t", &[p, Panel::new("empty", "x", "y")]);
        assert_eq!(svg.matches(" M").count() + svg.matches("d=\"M").count(), 2);
        assert!(svg.contains("no data"));
    }
}
