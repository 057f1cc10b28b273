//! SVG line charts for the main job, drawn by `plotters`' SVG backend: this
//! module only lays out panels, breaks lines at NaN and thins long series.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
pub use plotters::style::RGBColor;

/// Size of the figure and of one panel in SVG user units.
const WIDTH: u32 = 900;
const PANEL_HEIGHT: u32 = 220;
/// Room for the legend right of each chart, and for the axes' labels.
const LEGEND_WIDTH: u32 = 150;
const X_LABEL_AREA: u32 = 40;
const Y_LABEL_AREA: u32 = 65;
const GREY: RGBColor = RGBColor(0x88, 0x88, 0x88);
/// Colour cycle (Tableau 10), one per series in order.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// The `i`-th colour of the palette (it repeats after eight), to pair
/// series such as an estimate and its true value.
///
/// ```
/// assert_eq!(fhgpc_sim::plot::colour(0), fhgpc_sim::plot::colour(8));
/// ```
pub fn colour(i: usize) -> RGBColor {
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
    pub colour: Option<RGBColor>,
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
    pub fn coloured(mut self, colour: RGBColor) -> Self {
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

/// An SVG document of the panels stacked vertically under a title, drawn by
/// `plotters`' SVG backend. An error is one of `plotters`' drawing errors
/// (none is expected when drawing into a `String`).
///
/// ```
/// use fhgpc_sim::plot::{figure, Panel, Series, Stroke};
/// let t = [0.0, 1.0, 2.0, 3.0, 4.0];
/// let y = [0.0, 1.0, f64::NAN, 1.0, 2.0];
/// let mut p = Panel::new("output", "t (s)", "y");
/// p.series.push(Series::new("y", &t, &y, Stroke::Solid));
/// let svg = figure("demo", &[p]).unwrap();
/// assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
/// // The NaN breaks the line in two, each drawn 1 wide in the palette's
/// // first colour (its legend is 2 wide).
/// assert_eq!(svg.matches(r##"stroke="#1F77B4" stroke-width="1""##).count(), 2);
/// ```
pub fn figure(title: &str, panels: &[Panel<'_>]) -> Result<String, String> {
    let height = 40 + PANEL_HEIGHT * panels.len() as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 15))
            .map_err(|e| e.to_string())?;
        for (area, panel) in root
            .split_evenly((panels.len().max(1), 1))
            .iter()
            .zip(panels)
        {
            draw_panel(area, panel).map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;
type DrawError = DrawingAreaErrorKind<std::io::Error>;

fn draw_panel(area: &Area<'_>, panel: &Panel<'_>) -> Result<(), DrawError> {
    let xs = range(panel.series.iter().flat_map(|se| se.x.iter().copied()));
    let ys = range(
        panel
            .series
            .iter()
            .flat_map(|se| se.y.iter().copied())
            .chain(panel.hlines.iter().map(|h| h.0)),
    );
    let (area, legend) = area.split_horizontally(WIDTH - LEGEND_WIDTH);
    let mut chart = ChartBuilder::on(&area);
    chart
        .caption(&panel.title, ("sans-serif", 13))
        .margin_top(4)
        .margin_right(10)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA);
    let (Some((x0, x1)), Some((y0, y1))) = (xs, ys) else {
        let mut chart = chart.build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
        chart.configure_mesh().disable_mesh().draw()?;
        chart.draw_series(std::iter::once(Text::new(
            "no data",
            (0.45, 0.5),
            ("sans-serif", 11).into_font().color(&GREY),
        )))?;
        return Ok(());
    };
    let mut chart = chart.build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .x_labels(6)
        .y_labels(5)
        .x_label_formatter(&|v| format_tick(*v))
        .y_label_formatter(&|v| format_tick(*v))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(0xdd, 0xdd, 0xdd))
        .draw()?;
    let columns = chart.plotting_area().dim_in_pixel().0 as usize;
    let hlines = panel.hlines.iter().map(|(value, label)| {
        let ends = vec![(x0, *value), (x1, *value)];
        (ends, Stroke::Dashed, GREY, label.as_str())
    });
    let series = panel.series.iter().enumerate().map(|(i, se)| {
        let points = decimate(se.x, se.y, x0, x1, columns)
            .into_iter()
            .map(|k| (se.x[k], se.y[k]))
            .collect();
        let colour = se.colour.unwrap_or(colour(i));
        (points, se.stroke, colour, se.label.as_str())
    });
    for (row, (points, stroke, colour, label)) in hlines.chain(series).enumerate() {
        // A NaN breaks the line: one polyline per run of finite points.
        for run in points
            .split(|(x, y)| !(x.is_finite() && y.is_finite()))
            .filter(|run| run.len() > 1)
        {
            chart.draw_series(std::iter::once(line(run.to_vec(), stroke, colour, 1)))?;
        }
        let y = 30 + 14 * row as i32;
        legend.draw(&line(vec![(8, y), (30, y)], stroke, colour, 2))?;
        legend.draw(&Text::new(
            label.to_owned(),
            (34, y - 6),
            ("sans-serif", 11),
        ))?;
    }
    Ok(())
}

/// A line through `points` in a colour, solid or dashed.
fn line<DB: DrawingBackend, C: Clone + 'static>(
    points: Vec<C>,
    stroke: Stroke,
    colour: RGBColor,
    width: u32,
) -> DynElement<'static, DB, C> {
    let style = colour.stroke_width(width);
    match stroke {
        Stroke::Solid => PathElement::new(points, style).into_dyn(),
        Stroke::Dashed => DashedPathElement::new(points, 5, 3, style).into_dyn(),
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
    fn ticks_have_no_float_noise() {
        assert_eq!(format_tick(0.1 + 0.2), "0.3");
        assert_eq!(format_tick(-0.0), "0");
        assert_eq!(format_tick(2000.0), "2000");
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
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [0.0, 1.0, f64::NAN, 1.0, 2.0, f64::NAN];
        let mut p = Panel::new("p", "x", "y");
        p.series.push(Series::new("s", &x, &y, Stroke::Solid));
        let svg = figure("t", &[p, Panel::new("empty", "x", "y")]).unwrap();
        // Two runs either side of the first NaN; nothing after the last.
        let lines = svg.matches(r##"stroke="#1F77B4" stroke-width="1""##);
        assert_eq!(lines.count(), 2);
        assert!(svg.contains("no data"));
    }
}
