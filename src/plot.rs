//! PNG line charts (plotters): series vs iteration, and x–y paths with obstacle segments.
//! An x axis whose values are all whole numbers (iterations) gets whole-number ticks.
//! Text needs a TrueType font read from the system (DejaVu or Liberation); without one the
//! charts are not drawn and [`PlotError::NoFont`] says where it was looked for.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::OnceLock;

const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("no TrueType font found (looked for {0})")]
    NoFont(String),
    #[error("plot {path}: {message}")]
    Draw { path: String, message: String },
}

/// A labelled polyline.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// `values[k]` at x = k.
    pub fn vs_iteration(label: impl Into<String>, values: impl IntoIterator<Item = f64>) -> Self {
        Series { label: label.into(), points: values.into_iter().enumerate().map(|(k, v)| (k as f64, v)).collect() }
    }
}

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: &'a [Series],
    /// Thick black segments (walls).
    pub segments: &'a [[(f64, f64); 2]],
    /// Crosses (goals).
    pub markers: &'a [(f64, f64)],
    /// Same scale on both axes (paths).
    pub equal_aspect: bool,
}

fn register_font() -> Result<(), PlotError> {
    static FONT: OnceLock<bool> = OnceLock::new();
    let found = *FONT.get_or_init(|| {
        FONT_PATHS.iter().any(|path| match std::fs::read(path) {
            Ok(bytes) => {
                plotters::style::register_font("sans-serif", FontStyle::Normal, Box::leak(bytes.into_boxed_slice()))
                    .is_ok()
            }
            Err(_) => false,
        })
    });
    if found {
        Ok(())
    } else {
        Err(PlotError::NoFont(FONT_PATHS.join(", ")))
    }
}

fn palette(k: usize) -> RGBColor {
    const COLOURS: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    COLOURS[k % COLOURS.len()]
}

/// Range of the data, padded by 5 %, never empty.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Bold and light tick values over [lo, hi]: multiples of 1, 2 or 5 × 10^k, at most about
/// `count` bold ones; with `whole`, never a step below 1 (light ticks only between whole steps).
fn ticks(lo: f64, hi: f64, count: usize, whole: bool) -> (Vec<f64>, Vec<f64>) {
    let raw = (hi - lo) / count.max(1) as f64;
    if !(raw > 0.0 && raw.is_finite()) {
        return (vec![lo], Vec::new());
    }
    let magnitude = 10f64.powf(raw.log10().floor());
    let mut step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * magnitude).find(|&s| s >= raw).unwrap_or(10.0 * magnitude);
    if whole {
        step = step.max(1.0).round();
    }
    let light_step = match (whole, step) {
        (true, s) if s < 2.0 => s,
        (true, s) if s < 5.0 => 1.0,
        (_, s) => s / 5.0,
    };
    let multiples = |s: f64| {
        let first = (lo / s).ceil() as i64;
        let last = (hi / s).floor() as i64;
        (first..=last).map(move |k| k as f64 * s)
    };
    let bold: Vec<f64> = multiples(step).collect();
    let light = if light_step < step { multiples(light_step).collect() } else { Vec::new() };
    (bold, light)
}

/// A linear f64 axis with the ticks given.
struct TickedAxis {
    linear: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.linear.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.linear.range()
    }
}

/// The x axis: whole-number ticks when every x drawn is a whole number.
fn x_axis(chart: &Chart, x0: f64, x1: f64) -> TickedAxis {
    let whole = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .chain(chart.segments.iter().flatten().map(|p| p.0))
        .chain(chart.markers.iter().map(|p| p.0))
        .all(|x| x.fract() == 0.0);
    let (bold, light) = ticks(x0, x1, 10, whole);
    let linear: RangedCoordf64 = (x0..x1).into();
    let bold = if bold.is_empty() { linear.key_points(10) } else { bold };
    TickedAxis { linear, bold, light }
}

/// Whole numbers without decimals, others with at most 3 decimals.
fn tick_label(v: &f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        let text = format!("{v:.3}");
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Draws `chart` as a PNG at `path` (900 × 600, or 700 × 700 for equal aspect).
pub fn line_chart(path: &Path, chart: &Chart) -> Result<(), PlotError> {
    register_font()?;
    let shown = path.display().to_string();
    let fail = |e: &dyn std::fmt::Display| PlotError::Draw { path: shown.clone(), message: e.to_string() };
    let size = if chart.equal_aspect { (700, 700) } else { (900, 600) };
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    draw(&root, chart).map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}

/// Draws `charts` one above the other in one PNG at `path` (900 wide, 400 high each): for
/// quantities whose units differ, each on its own axis.
pub fn stacked_charts(path: &Path, charts: &[Chart]) -> Result<(), PlotError> {
    register_font()?;
    let shown = path.display().to_string();
    let fail = |e: &dyn std::fmt::Display| PlotError::Draw { path: shown.clone(), message: e.to_string() };
    let root = BitMapBackend::new(path, (900, 400 * charts.len().max(1) as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    for (area, chart) in root.split_evenly((charts.len().max(1), 1)).iter().zip(charts) {
        draw(area, chart).map_err(|e| fail(&e))?;
    }
    root.present().map_err(|e| fail(&e))
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, plotters::coord::Shift>, chart: &Chart) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| e.to_string();
    let all = || {
        chart
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(chart.segments.iter().flatten().copied())
            .chain(chart.markers.iter().copied())
    };
    let (mut x0, mut x1) = range(all().map(|p| p.0));
    let (mut y0, mut y1) = range(all().map(|p| p.1));
    if chart.equal_aspect {
        let half = (x1 - x0).max(y1 - y0) / 2.0;
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        (x0, x1, y0, y1) = (cx - half, cx + half, cy - half, cy + half);
    }
    let mut ctx = ChartBuilder::on(root)
        .caption(chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x_axis(chart, x0, x1), y0..y1)
        .map_err(|e| fail(&e))?;
    ctx.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .x_label_formatter(&tick_label)
        .y_label_formatter(&tick_label)
        .draw()
        .map_err(|e| fail(&e))?;
    for segment in chart.segments {
        ctx.draw_series(LineSeries::new(segment.iter().copied(), BLACK.stroke_width(4))).map_err(|e| fail(&e))?;
    }
    for (k, series) in chart.series.iter().enumerate() {
        let colour = palette(k);
        // Segment by segment: a thick polyline is outlined with mitred joins, and where a series
        // zig-zags from one iteration to the next (Fig. 7's oscillating weights) each acute join
        // draws a spike far past its points, even past the frame.
        let drawn = ctx
            .draw_series(series.points.windows(2).map(|pair| PathElement::new(pair.to_vec(), colour.stroke_width(2))))
            .map_err(|e| fail(&e))?;
        if !series.label.is_empty() {
            drawn
                .label(series.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        }
    }
    ctx.draw_series(chart.markers.iter().map(|&p| Cross::new(p, 8, BLACK.stroke_width(2)))).map_err(|e| fail(&e))?;
    if chart.series.iter().any(|s| !s.label.is_empty()) {
        ctx.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| fail(&e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_ticks_for_iterations() {
        let (bold, light) = ticks(-0.6, 12.6, 10, true);
        assert_eq!(bold, (0..=6).map(|k| f64::from(2 * k)).collect::<Vec<_>>());
        assert_eq!(light, (0..=12).map(f64::from).collect::<Vec<_>>());
        let (bold, light) = ticks(-0.2, 4.2, 10, true);
        assert_eq!(bold, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        assert!(light.is_empty());
        let (bold, _) = ticks(-20.0, 420.0, 10, true);
        assert_eq!(bold.first(), Some(&0.0));
        assert!(bold.windows(2).all(|w| w[1] - w[0] == 50.0));
        let (bold, _) = ticks(0.0, 1.0, 10, false);
        assert_eq!(bold.len(), 11);
        assert_eq!(tick_label(&50.0), "50");
        assert_eq!(tick_label(&0.25), "0.25");
    }
}
