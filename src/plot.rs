//! PNG line charts (plotters): series vs iteration, x–y paths with obstacle segments, and 3D
//! paths. Every legend lies in a strip below its plot, never over the data, and names every
//! series drawn or counts those it does not name.
//! An x axis whose values are all whole numbers (iterations) gets whole-number ticks.
//! Text needs a TrueType font read from the system (DejaVu or Liberation); without one the
//! charts are not drawn and [`PlotError::NoFont`] says where it was looked for.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::ranged3d::ProjectionMatrixBuilder;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle};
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

/// An RGB colour.
pub type Colour = (u8, u8, u8);

/// A labelled polyline. An empty label leaves the series out of the legend's names: it is drawn
/// thin and grey, and the legend counts it ("+ 7 others …", [`Chart::others`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Its colour; `None`: the next of the palette (named series) or grey (unnamed ones).
    pub colour: Option<Colour>,
}

impl Series {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series { label: label.into(), points, colour: None }
    }

    /// `values[k]` at x = k.
    pub fn vs_iteration(label: impl Into<String>, values: impl IntoIterator<Item = f64>) -> Self {
        Series::new(label, values.into_iter().enumerate().map(|(k, v)| (k as f64, v)).collect())
    }

    pub fn coloured(self, colour: Colour) -> Self {
        Series { colour: Some(colour), ..self }
    }
}

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: &'a [Series],
    /// Thick black segments (walls), named in the legend by `segments_label` when it is not empty.
    pub segments: &'a [[(f64, f64); 2]],
    pub segments_label: &'a str,
    /// Crosses (goals, starts), named in the legend by `markers_label` when it is not empty.
    pub markers: &'a [(f64, f64)],
    pub markers_label: &'a str,
    /// What the unnamed series share, after the legend's count: "+ 7 others" then this
    /// ("peak below 1").
    pub others: &'a str,
    /// Same scale on both axes (paths).
    pub equal_aspect: bool,
    /// The y axis reaches 0 (weights, gains: their ratios read off the page).
    pub include_zero: bool,
    /// The y values are negated (an image's v, drawn down the page): the ticks show them as given.
    pub y_negated: bool,
    /// A dot in its colour at the end of each named series (paths: where each run stopped, even
    /// under another path).
    pub mark_ends: bool,
}

impl<'a> Chart<'a> {
    /// A chart of `series` alone: no segments, no markers, free aspect.
    /// Every point the chart draws: its series, its segments' ends and its markers.
    fn all_points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(self.segments.iter().flatten().copied())
            .chain(self.markers.iter().copied())
    }

    pub fn new(title: &'a str, x_label: &'a str, y_label: &'a str, series: &'a [Series]) -> Self {
        Chart {
            title,
            x_label,
            y_label,
            series,
            segments: &[],
            segments_label: "",
            markers: &[],
            markers_label: "",
            others: "",
            equal_aspect: false,
            include_zero: false,
            y_negated: false,
            mark_ends: false,
        }
    }
}

/// A path in 3D, `(x, y, z)` in the chart's axes, y up the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Series3 {
    pub label: String,
    pub points: Vec<(f64, f64, f64)>,
    pub colour: Option<Colour>,
}

/// A 3D view of paths (orthographic, equal scale on the three axes), seen from the viewpoint
/// among a few oblique ones that sets the paths farthest apart.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart3<'a> {
    pub title: &'a str,
    /// The axes' names with their unit ("x (m)").
    pub axis_labels: [&'a str; 3],
    pub series: &'a [Series3],
    pub markers: &'a [(f64, f64, f64)],
    pub markers_label: &'a str,
    /// A dot in its colour at the end of each path.
    pub mark_ends: bool,
}

/// One entry of a legend: a line (a series, a wall) or a cross (a marker).
#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    pub label: String,
    pub colour: Colour,
    pub kind: LegendKind,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendKind {
    Line,
    Wall,
    Cross,
    Dot,
}

const GREY: Colour = (175, 175, 175);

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

fn palette(k: usize) -> Colour {
    const COLOURS: [Colour; 9] = [
        (31, 119, 180),
        (214, 39, 40),
        (44, 160, 44),
        (255, 127, 14),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (23, 190, 207),
        (188, 189, 34),
    ];
    COLOURS[k % COLOURS.len()]
}

fn rgb((r, g, b): Colour) -> RGBColor {
    RGBColor(r, g, b)
}

/// The colour of each series: its own, else the next of the palette if it is named, else grey.
fn colours<'s>(series: impl Iterator<Item = (&'s str, Option<Colour>)>) -> Vec<Colour> {
    let mut next = 0;
    series
        .map(|(label, colour)| match colour {
            Some(c) => c,
            None if label.is_empty() => GREY,
            None => {
                next += 1;
                palette(next - 1)
            }
        })
        .collect()
}

fn chart_colours(chart: &Chart) -> Vec<Colour> {
    colours(chart.series.iter().map(|s| (s.label.as_str(), s.colour)))
}

/// The legend of `chart`: every named series, then one entry counting the unnamed ones, then the
/// walls and the markers when they are named.
pub fn legend(chart: &Chart) -> Vec<LegendEntry> {
    let mut entries: Vec<LegendEntry> = chart
        .series
        .iter()
        .zip(chart_colours(chart))
        .filter(|(s, _)| !s.label.is_empty())
        .map(|(s, colour)| LegendEntry { label: s.label.clone(), colour, kind: LegendKind::Line })
        .collect();
    let unnamed = chart.series.iter().filter(|s| s.label.is_empty()).count();
    if unnamed > 0 {
        let word = if unnamed == 1 { "other" } else { "others" };
        let label = if chart.others.is_empty() {
            format!("+ {unnamed} {word}")
        } else {
            format!("+ {unnamed} {word} {}", chart.others)
        };
        entries.push(LegendEntry { label, colour: GREY, kind: LegendKind::Line });
    }
    if !chart.segments.is_empty() && !chart.segments_label.is_empty() {
        entries.push(LegendEntry { label: chart.segments_label.into(), colour: (0, 0, 0), kind: LegendKind::Wall });
    }
    if !chart.markers.is_empty() && !chart.markers_label.is_empty() {
        entries.push(LegendEntry { label: chart.markers_label.into(), colour: (0, 0, 0), kind: LegendKind::Cross });
    }
    if chart.mark_ends {
        entries.push(LegendEntry {
            label: "end (in the path's colour)".into(),
            colour: (0, 0, 0),
            kind: LegendKind::Dot,
        });
    }
    entries
}

const LEGEND_FONT: f64 = 15.0;
const LEGEND_ROW: u32 = 22;
const SWATCH: i32 = 26;
/// Left edge of the plot area inside a chart (margin + y label area), where the legend starts.
const PLOT_LEFT: i32 = 72;

fn text_width(text: &str) -> i32 {
    let font = FontDesc::new(FontFamily::SansSerif, LEGEND_FONT, FontStyle::Normal);
    font.box_size(text).map_or(9 * text.chars().count() as i32, |(w, _)| w as i32)
}

/// The entries of each line of a legend `width` pixels wide, in order: as many as fit.
fn legend_rows(entries: &[LegendEntry], width: i32) -> Vec<Vec<usize>> {
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut used = 0;
    for (k, entry) in entries.iter().enumerate() {
        let w = SWATCH + 6 + text_width(&entry.label) + 22;
        match rows.last_mut() {
            Some(row) if used + w <= width => row.push(k),
            _ => {
                rows.push(vec![k]);
                used = 0;
            }
        }
        used += w;
    }
    rows
}

/// The height of the legend strip under a chart `width` pixels wide (0 without entries).
fn legend_height(entries: &[LegendEntry], width: u32) -> u32 {
    match legend_rows(entries, width as i32 - PLOT_LEFT - 12).len() {
        0 => 0,
        rows => rows as u32 * LEGEND_ROW + 8,
    }
}

/// Draws the legend in the strip `area`, below the plot it belongs to: never over the data.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[LegendEntry],
) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| e.to_string();
    let (width, _) = area.dim_in_pixel();
    for (r, row) in legend_rows(entries, width as i32 - PLOT_LEFT - 12).iter().enumerate() {
        let y = 4 + r as i32 * LEGEND_ROW as i32 + LEGEND_ROW as i32 / 2;
        let mut x = PLOT_LEFT;
        for &k in row {
            let entry = &entries[k];
            let colour = rgb(entry.colour);
            match entry.kind {
                LegendKind::Line => {
                    let width = if entry.colour == GREY { 1 } else { 2 };
                    area.draw(&PathElement::new(vec![(x, y), (x + SWATCH, y)], colour.stroke_width(width)))
                }
                LegendKind::Wall => area.draw(&PathElement::new(vec![(x, y), (x + SWATCH, y)], colour.stroke_width(4))),
                LegendKind::Cross => area.draw(&Cross::new((x + SWATCH / 2, y), 6, colour.stroke_width(2))),
                LegendKind::Dot => area.draw(&Circle::new((x + SWATCH / 2, y), 5, colour.filled())),
            }
            .map_err(|e| fail(&e))?;
            let style =
                TextStyle::from(("sans-serif", LEGEND_FONT).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
            area.draw(&Text::new(entry.label.clone(), (x + SWATCH + 6, y), style)).map_err(|e| fail(&e))?;
            x += SWATCH + 6 + text_width(&entry.label) + 22;
        }
    }
    Ok(())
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

/// Pixels of a chart outside its plot area: margins, y labels (across); margins, caption and x
/// labels (up).
const PLOT_SPARE: (u32, u32) = (2 * 12 + PLOT_LEFT as u32 - 12, 2 * 12 + 32 + 40);

/// The canvas of an equal-aspect chart, 700 wide: as high as its data's proportions ask, within
/// 320 and 900 pixels.
fn path_canvas(chart: &Chart) -> (u32, u32) {
    const WIDTH: u32 = 700;
    let all = || chart.all_points();
    let (x0, x1) = range(all().map(|p| p.0));
    let (y0, y1) = range(all().map(|p| p.1));
    let plot_width = f64::from(WIDTH - PLOT_SPARE.0);
    let height = (plot_width * (y1 - y0) / (x1 - x0)) as u32 + PLOT_SPARE.1;
    (WIDTH, height.clamp(320, 900))
}

fn draw_error(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> PlotError + '_ {
    move |e| PlotError::Draw { path: path.display().to_string(), message: e.to_string() }
}

/// Draws `chart` as a PNG at `path` (900 × 600, or 700 × 700 for equal aspect, and its legend
/// below).
pub fn line_chart(path: &Path, chart: &Chart) -> Result<(), PlotError> {
    register_font()?;
    let fail = draw_error(path);
    let (width, height) = if chart.equal_aspect { path_canvas(chart) } else { (900, 600) };
    let entries = legend(chart);
    let root = BitMapBackend::new(path, (width, height + legend_height(&entries, width))).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    draw(&root, chart).map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}

/// Draws `charts` one above the other in one PNG at `path` (900 wide, 400 high each with its
/// legend below): for quantities whose units differ, each on its own axis.
pub fn stacked_charts(path: &Path, charts: &[Chart]) -> Result<(), PlotError> {
    register_font()?;
    let fail = draw_error(path);
    const WIDTH: u32 = 900;
    let heights: Vec<u32> = charts.iter().map(|c| 400 + legend_height(&legend(c), WIDTH)).collect();
    let root = BitMapBackend::new(path, (WIDTH, heights.iter().sum::<u32>().max(1))).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut rest = root.clone();
    for (chart, &height) in charts.iter().zip(&heights) {
        let (area, below) = rest.split_vertically(height);
        draw(&area, chart).map_err(|e| fail(&e))?;
        rest = below;
    }
    root.present().map_err(|e| fail(&e))
}

/// Draws `chart` (equal aspect) and `view` side by side in one PNG at `path`, 1500 × 750, with
/// `chart`'s legend below both: the same paths seen two ways.
pub fn chart_and_view(path: &Path, chart: &Chart, view: &Chart3) -> Result<(), PlotError> {
    register_font()?;
    let fail = draw_error(path);
    const SIDE: u32 = 750;
    let entries = legend(chart);
    let legend_h = legend_height(&entries, 2 * SIDE);
    let root = BitMapBackend::new(path, (2 * SIDE, SIDE + legend_h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let (panels, below) = root.split_vertically(SIDE);
    let (left, right) = panels.split_horizontally(SIDE);
    draw_plot(&left, chart).map_err(|e| fail(&e))?;
    draw_view(&right, view).map_err(|e| fail(&e))?;
    draw_legend(&below, &entries).map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}

/// The plot in `root` with its legend in a strip below it.
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, plotters::coord::Shift>, chart: &Chart) -> Result<(), String> {
    let entries = legend(chart);
    let (width, height) = root.dim_in_pixel();
    let legend_h = legend_height(&entries, width).min(height / 2);
    let (plot, below) = root.split_vertically(height - legend_h);
    draw_plot(&plot, chart)?;
    draw_legend(&below, &entries)
}

fn draw_plot<DB: DrawingBackend>(root: &DrawingArea<DB, plotters::coord::Shift>, chart: &Chart) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| e.to_string();
    let all = || chart.all_points();
    let (mut x0, mut x1) = range(all().map(|p| p.0));
    let zero = chart.include_zero.then_some(0.0);
    let (mut y0, mut y1) = range(all().map(|p| p.1).chain(zero));
    if chart.equal_aspect {
        // One metre (or pixel) is as long across as up the page: the ranges widened to the plot
        // area's own proportions.
        let (width, height) = root.dim_in_pixel();
        let (w, h) = (
            f64::from(width.saturating_sub(PLOT_SPARE.0).max(1)),
            f64::from(height.saturating_sub(PLOT_SPARE.1).max(1)),
        );
        let scale = ((x1 - x0) / w).max((y1 - y0) / h);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        (x0, x1, y0, y1) = (cx - scale * w / 2.0, cx + scale * w / 2.0, cy - scale * h / 2.0, cy + scale * h / 2.0);
    }
    let mut ctx = ChartBuilder::on(root)
        .caption(chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(PLOT_LEFT - 12)
        .build_cartesian_2d(x_axis(chart, x0, x1), y0..y1)
        .map_err(|e| fail(&e))?;
    ctx.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .x_label_formatter(&tick_label)
        .y_label_formatter(&|v: &f64| tick_label(&if chart.y_negated { -v } else { *v }))
        .draw()
        .map_err(|e| fail(&e))?;
    for segment in chart.segments {
        ctx.draw_series(LineSeries::new(segment.iter().copied(), BLACK.stroke_width(4))).map_err(|e| fail(&e))?;
    }
    // The unnamed series first and thin: the named ones, drawn over them, stay visible.
    let colours = chart_colours(chart);
    let order = chart
        .series
        .iter()
        .zip(&colours)
        .filter(|(s, _)| s.label.is_empty())
        .chain(chart.series.iter().zip(&colours).filter(|(s, _)| !s.label.is_empty()));
    for (series, &colour) in order {
        let style = rgb(colour).stroke_width(if series.label.is_empty() { 1 } else { 2 });
        // Segment by segment: a thick polyline is outlined with mitred joins, and where a series
        // zig-zags from one iteration to the next (Fig. 7's oscillating weights) each acute join
        // draws a spike far past its points, even past the frame.
        ctx.draw_series(series.points.windows(2).map(|pair| PathElement::new(pair.to_vec(), style)))
            .map_err(|e| fail(&e))?;
    }
    if chart.mark_ends {
        let ends = chart.series.iter().zip(&colours).filter(|(s, _)| !s.label.is_empty());
        ctx.draw_series(ends.filter_map(|(s, &c)| s.points.last().map(|&p| Circle::new(p, 5, rgb(c).filled()))))
            .map_err(|e| fail(&e))?;
    }
    ctx.draw_series(chart.markers.iter().map(|&p| Cross::new(p, 8, BLACK.stroke_width(2)))).map_err(|e| fail(&e))?;
    Ok(())
}

/// Cube `[lo, lo + side]³` around every point of `view`, padded by 5 %.
fn view_cube(view: &Chart3) -> [(f64, f64); 3] {
    let all = || view.series.iter().flat_map(|s| s.points.iter().copied()).chain(view.markers.iter().copied());
    let axes = [range(all().map(|p| p.0)), range(all().map(|p| p.1)), range(all().map(|p| p.2))];
    let side = axes.iter().map(|(lo, hi)| hi - lo).fold(0.0, f64::max);
    axes.map(|(lo, hi)| ((lo + hi - side) / 2.0, (lo + hi + side) / 2.0))
}

/// The (yaw, pitch) among oblique viewpoints (pitch 0.2 to 0.65 rad, yaw every 15°) at which
/// the two closest paths are farthest apart on the page: their mean distance at the same fraction
/// of their length (a single path: the view that spreads it most).
fn best_view(view: &Chart3, cube: &[(f64, f64); 3]) -> (f64, f64) {
    const SAMPLES: usize = 40;
    let unit = |p: &(f64, f64, f64)| {
        let [x, y, z] = [(p.0, 0), (p.1, 1), (p.2, 2)].map(|(v, k)| 1000.0 * (v - cube[k].0) / (cube[k].1 - cube[k].0));
        (x, y, z)
    };
    let sampled: Vec<Vec<(f64, f64, f64)>> = view
        .series
        .iter()
        .filter(|s| !s.points.is_empty())
        .map(|s| (0..SAMPLES).map(|k| unit(&s.points[k * (s.points.len() - 1) / (SAMPLES - 1)])).collect())
        .collect();
    let score = |yaw: f64, pitch: f64| {
        let mut builder = ProjectionMatrixBuilder::new();
        builder.yaw = yaw;
        builder.pitch = pitch;
        let m = builder.into_matrix();
        if sampled.len() < 2 {
            // One path: the view that spreads it most (the area of its box on the page).
            let page: Vec<(i32, i32)> = sampled.iter().flatten().map(|&p| m * p).collect();
            let span = |f: fn(&(i32, i32)) -> i32| {
                let values = page.iter().map(f);
                f64::from(values.clone().max().unwrap_or(0) - values.min().unwrap_or(0))
            };
            return span(|p| p.0) * span(|p| p.1);
        }
        let mut closest = f64::INFINITY;
        for (i, a) in sampled.iter().enumerate() {
            for b in &sampled[i + 1..] {
                let mean = a
                    .iter()
                    .zip(b)
                    .map(|(&p, &q)| {
                        let ((px, py), (qx, qy)) = (m * p, m * q);
                        f64::from(px - qx).hypot(f64::from(py - qy))
                    })
                    .sum::<f64>()
                    / SAMPLES as f64;
                closest = closest.min(mean);
            }
        }
        closest
    };
    let mut best = (0.5, 0.35, f64::NEG_INFINITY);
    for k in 0..24 {
        for pitch in [0.2, 0.35, 0.5, 0.65] {
            let yaw = f64::from(k) * std::f64::consts::PI / 12.0;
            let s = score(yaw, pitch);
            if s > best.2 {
                best = (yaw, pitch, s);
            }
        }
    }
    (best.0, best.1)
}

fn draw_view<DB: DrawingBackend>(root: &DrawingArea<DB, plotters::coord::Shift>, view: &Chart3) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| e.to_string();
    let cube = view_cube(view);
    let (yaw, pitch) = best_view(view, &cube);
    let [(x0, x1), (y0, y1), (z0, z1)] = cube;
    let mut ctx = ChartBuilder::on(root)
        .caption(view.title, ("sans-serif", 22))
        .margin(20)
        .build_cartesian_3d(x0..x1, y0..y1, z0..z1)
        .map_err(|e| fail(&e))?;
    ctx.with_projection(|mut pb| {
        pb.yaw = yaw;
        pb.pitch = pitch;
        pb.scale = 0.85;
        pb.into_matrix()
    });
    // Two axes meet at each bottom corner: their end ticks are left unlabelled, not overprinted.
    let inner = |lo: f64, hi: f64| {
        move |v: &f64| {
            if (v - lo).min(hi - v) < 0.1 * (hi - lo) {
                String::new()
            } else {
                tick_label(v)
            }
        }
    };
    let (x_ticks, z_ticks) = (inner(x0, x1), inner(z0, z1));
    ctx.configure_axes()
        .x_formatter(&x_ticks)
        .y_formatter(&tick_label)
        .z_formatter(&z_ticks)
        .x_labels(5)
        .y_labels(5)
        .z_labels(5)
        .max_light_lines(1)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| fail(&e))?;
    // The axes named by a compass in the panel's top-left corner, clear of the data: from one
    // point, each axis's direction on the page (its length foreshortened as the axis is), its
    // name at the tip. The tick labels lie on edges plotters picks for the viewpoint; the
    // compass tells which edge is which axis.
    let centre = ((x0 + x1) / 2.0, (y0 + y1) / 2.0, (z0 + z1) / 2.0);
    let step = 0.2 * (x1 - x0);
    let tips = [
        (centre.0 + step, centre.1, centre.2),
        (centre.0, centre.1 + step, centre.2),
        (centre.0, centre.1, centre.2 + step),
    ];
    let coord = ctx.as_coord_spec();
    let from = coord.translate(&centre);
    let directions = tips.map(|tip| {
        let to = coord.translate(&tip);
        (f64::from(to.0 - from.0), f64::from(to.1 - from.1))
    });
    let longest = directions.iter().map(|d| d.0.hypot(d.1)).fold(1.0, f64::max);
    let origin = (100, 110);
    root.draw(&Circle::new(origin, 3, BLACK.filled())).map_err(|e| fail(&e))?;
    for (name, (dx, dy)) in view.axis_labels.iter().zip(directions) {
        let scale = 55.0 / longest;
        let tip = (origin.0 + (dx * scale) as i32, origin.1 + (dy * scale) as i32);
        root.draw(&PathElement::new(vec![origin, tip], BLACK.stroke_width(2))).map_err(|e| fail(&e))?;
        let length = dx.hypot(dy).max(1e-9);
        let at = (tip.0 + (22.0 * dx / length) as i32, tip.1 + (12.0 * dy / length) as i32);
        let style = TextStyle::from(("sans-serif", 16).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
        root.draw(&Text::new(name.to_string(), at, style)).map_err(|e| fail(&e))?;
    }
    let colours = colours(view.series.iter().map(|s| (s.label.as_str(), s.colour)));
    for (series, &colour) in view.series.iter().zip(&colours) {
        let style = rgb(colour).stroke_width(2);
        ctx.draw_series(series.points.windows(2).map(|pair| PathElement::new(pair.to_vec(), style)))
            .map_err(|e| fail(&e))?;
    }
    if view.mark_ends {
        let ends = view.series.iter().zip(&colours);
        ctx.draw_series(ends.filter_map(|(s, &c)| s.points.last().map(|&p| Circle::new(p, 5, rgb(c).filled()))))
            .map_err(|e| fail(&e))?;
    }
    ctx.draw_series(view.markers.iter().map(|&p| Cross::new(p, 8, BLACK.stroke_width(2)))).map_err(|e| fail(&e))?;
    Ok(())
}

/// A PNG drawn by `draw` into a temporary file, renamed over `path`: a reader never meets half
/// a figure; the drawing's error as the plot's.
pub fn whole_png(path: &Path, draw: impl FnOnce(&Path) -> Result<(), PlotError>) -> Result<(), PlotError> {
    let mut failure = None;
    crate::record::write_whole_with(path, |temporary| {
        draw(temporary).map_err(|e| {
            let message = e.to_string();
            failure = Some(e);
            message
        })
    })
    .map_err(|e| failure.unwrap_or(PlotError::Draw { path: path.display().to_string(), message: e.to_string() }))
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

    #[test]
    fn legend_names_or_counts_every_series() {
        let series: Vec<Series> = (0..8)
            .map(|k| Series::vs_iteration(if k < 3 { format!("s{k}") } else { String::new() }, [0.0, k as f64]))
            .collect();
        let walls = [[(0.0, 0.0), (1.0, 0.0)]];
        let chart = Chart {
            segments: &walls,
            segments_label: "walls",
            markers: &[(1.0, 1.0)],
            markers_label: "goal",
            others: "peaking below 1",
            ..Chart::new("t", "x", "y", &series)
        };
        let entries = legend(&chart);
        let labels: Vec<&str> = entries.iter().map(|e| e.label.as_str()).collect();
        assert_eq!(labels, ["s0", "s1", "s2", "+ 5 others peaking below 1", "walls", "goal"]);
        // The named series have colours of their own; the counted ones share the grey.
        let named: Vec<Colour> = entries[..3].iter().map(|e| e.colour).collect();
        assert!(named.iter().all(|&c| c != GREY) && named[0] != named[1] && named[1] != named[2]);
        assert_eq!(entries[3].colour, GREY);
        assert_eq!(chart_colours(&chart)[3..], [GREY; 5]);
        // One unnamed series, no text: "+ 1 other".
        let one = [Series::vs_iteration("a", [0.0]), Series::vs_iteration("", [1.0])];
        assert_eq!(legend(&Chart::new("t", "x", "y", &one))[1].label, "+ 1 other");
    }

    #[test]
    fn legend_wraps_below_the_plot() {
        // With the font measured, or without one at 9 px a character: the same rows here.
        let _ = register_font();
        let series: Vec<Series> =
            (0..6).map(|k| Series::vs_iteration(format!("a rather long series name {k}"), [0.0, 1.0])).collect();
        let entries = legend(&Chart::new("t", "x", "y", &series));
        let rows = legend_rows(&entries, 900 - PLOT_LEFT - 12);
        assert!(rows.len() >= 2, "{rows:?}");
        assert_eq!(rows.concat(), (0..6).collect::<Vec<_>>());
        assert_eq!(legend_height(&entries, 900), rows.len() as u32 * LEGEND_ROW + 8);
        assert_eq!(legend_height(&[], 900), 0);
    }
}
