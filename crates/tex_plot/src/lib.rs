//! SVG plots for the sweep, merge and cache reports (issue 13, item 6).
//!
//! * [`LineChart`]: miss rate or bytes per fragment against cache size (a log2 x axis, ticks at
//!   powers of two), fragments per clock against memory latency or bandwidth; one curve per
//!   ways, line size or layout, each in its own colour and named in the legend.
//! * [`panels`]: several charts in one SVG (miss rate beside bytes per fragment).
//! * [`heat_map_svg`]: the rendered image beside its error heat map, with a colour scale.
//!
//! The SVG has to be byte-identical run to run and machine to machine, so that a report can be
//! diffed and a golden file kept. Line charts are drawn with `plotters` built without its `ttf`
//! feature: its text layout then uses a fixed estimate of the glyph widths instead of looking a
//! font up through fontconfig, and its SVG backend writes text as `<text>` elements that the
//! viewer renders with its own sans-serif; every coordinate it writes is an integer pixel. The
//! tick positions and labels are ours (not plotters' own), so their float formatting is fixed.
//!
//! The heat map is written directly, not through plotters: plotters embeds a raster only through
//! its `image` feature, which pulls a second, older `image` crate into the build. The rasters are
//! PNG (the workspace's `image` crate) in base64 data URIs.

use std::fmt::Write as _;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::prelude::*;

mod heat;

pub use heat::{heat_map_svg, HeatMap, HEAT_MAX_SIDE};

/// Width of one chart in pixels (a panel of [`panels`] too).
pub const CHART_WIDTH: u32 = 640;
/// Height of one chart in pixels.
pub const CHART_HEIGHT: u32 = 420;

/// Why a plot could not be drawn. Bad input is refused, never a panic, since the data come from
/// user sweeps (a NaN miss rate from an empty run should say which series and point).
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum PlotError {
    #[error("chart {chart:?} has no series")]
    NoSeries { chart: String },
    #[error("series {series:?} has no points")]
    EmptySeries { series: String },
    #[error("series {series:?} point {index} is not finite: ({x}, {y})")]
    NonFinite { series: String, index: usize, x: f64, y: f64 },
    #[error("series {series:?} point {index} has x = {x}, not positive, on a log2 x axis")]
    NonPositiveLogX { series: String, index: usize, x: f64 },
    #[error("chart {chart:?}: the data span more than an f64 holds")]
    RangeTooWide { chart: String },
    #[error("no charts to lay out")]
    NoCharts,
    #[error("a panel grid needs at least one column")]
    ZeroColumns,
    #[error("heat map size {width}x{height} is empty or too large")]
    BadSize { width: u32, height: u32 },
    #[error("{what} has {got} values, expected {expected} for {width}x{height}")]
    LengthMismatch { what: &'static str, got: usize, expected: usize, width: u32, height: u32 },
    #[error("heat map value {index} is {value}: values must be finite and >= 0")]
    BadValue { index: usize, value: f64 },
    #[error("PNG encoding failed: {0}")]
    Png(String),
    #[error("drawing failed: {0}")]
    Draw(String),
}

/// One curve: a name for the legend and its (x, y) points, in any order (drawn sorted by x).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series { name: name.into(), points }
    }
}

/// A line chart of one or more curves with a legend.
///
/// `log2_x` is for cache sizes (KB): the x axis is logarithmic with ticks at powers of two, since
/// a sweep doubles the size and the curves would otherwise crowd at the left.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log2_x: bool,
    pub series: Vec<Series>,
}

/// Distinct line colours (the Tableau 10 set, readable on white and by most colour-blind
/// readers); past ten curves plotters' 99-colour palette takes over.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn colour(i: usize) -> RGBColor {
    if i < COLOURS.len() {
        COLOURS[i]
    } else {
        let c = Palette99::pick(i - COLOURS.len()).to_rgba();
        RGBColor(c.0, c.1, c.2)
    }
}

/// An axis after validation: its range (in log2 units on a log axis) and ticks with labels.
/// It is its own plotters coordinate so that the ticks are exactly ours (plotters' key-point
/// combinator loses the label formatter for f64).
#[derive(Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    labels: Vec<String>,
}

impl Axis {
    fn label_of(&self, v: f64) -> String {
        // Labels are looked up, not formatted from the tick value plotters hands back, so they
        // are exactly the strings computed with the ticks.
        self.ticks.iter().position(|t| *t == v).map(|i| self.labels[i].clone()).unwrap_or_default()
    }
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        // The range is never empty (see linear_axis and log2_axis); the same rounding as
        // plotters' own f64 axis.
        let t = (v - self.lo) / (self.hi - self.lo);
        let len = f64::from(limit.1 - limit.0);
        if len >= 0.0 {
            limit.0 + (len * t + 1e-3).floor() as i32
        } else {
            limit.0 + (len * t - 1e-3).ceil() as i32
        }
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// A chart whose data passed validation, ready to draw.
struct Prepared<'a> {
    chart: &'a LineChart,
    /// Per series, its points sorted by x, x in log2 units on a log axis.
    curves: Vec<Vec<(f64, f64)>>,
    x: Axis,
    y: Axis,
}

fn prepare(chart: &LineChart) -> Result<Prepared<'_>, PlotError> {
    if chart.series.is_empty() {
        return Err(PlotError::NoSeries { chart: chart.title.clone() });
    }
    let mut curves = Vec::with_capacity(chart.series.len());
    for s in &chart.series {
        if s.points.is_empty() {
            return Err(PlotError::EmptySeries { series: s.name.clone() });
        }
        let mut pts = Vec::with_capacity(s.points.len());
        for (index, &(x, y)) in s.points.iter().enumerate() {
            if !x.is_finite() || !y.is_finite() {
                return Err(PlotError::NonFinite { series: s.name.clone(), index, x, y });
            }
            if chart.log2_x && x <= 0.0 {
                return Err(PlotError::NonPositiveLogX { series: s.name.clone(), index, x });
            }
            pts.push((if chart.log2_x { x.log2() } else { x }, y));
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        curves.push(pts);
    }
    let all = || curves.iter().flatten();
    let (xmin, xmax) = min_max(all().map(|p| p.0));
    let (ymin, ymax) = min_max(all().map(|p| p.1));
    if !(xmax - xmin).is_finite() || !(ymax - ymin).is_finite() {
        return Err(PlotError::RangeTooWide { chart: chart.title.clone() });
    }
    let x = if chart.log2_x { log2_axis(xmin, xmax) } else { linear_axis(xmin, xmax, false) };
    let y = linear_axis(ymin, ymax, true);
    Ok(Prepared { chart, curves, x, y })
}

fn min_max(it: impl Iterator<Item = f64>) -> (f64, f64) {
    it.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

/// A log2 axis over whole powers of two; at most about ten labelled ticks (every k-th power).
fn log2_axis(lo: f64, hi: f64) -> Axis {
    let mut e0 = lo.floor();
    let mut e1 = hi.ceil();
    if e1 <= e0 {
        e0 -= 1.0;
        e1 += 1.0;
    }
    let (e0, e1) = (e0 as i32, e1 as i32);
    let every = ((e1 - e0) as usize).div_ceil(10).max(1);
    let mut ticks = Vec::new();
    let mut labels = Vec::new();
    for (k, e) in (e0..=e1).enumerate() {
        if k % every == 0 {
            ticks.push(f64::from(e));
            labels.push(power_of_two_label(e));
        }
    }
    Axis { lo: f64::from(e0), hi: f64::from(e1), ticks, labels }
}

fn power_of_two_label(e: i32) -> String {
    if (0..=40).contains(&e) {
        format!("{}", 1u64 << e)
    } else if (-10..0).contains(&e) {
        // Powers of two down to 2^-10 print exactly in decimal.
        format!("{}", 2f64.powi(e))
    } else {
        format!("2^{e}")
    }
}

/// A linear axis with "nice" ticks (1, 2 or 5 times a power of ten), the range widened to whole
/// ticks; `zero_floor` starts it at 0 when every value is >= 0 (rates and counts read better so).
fn linear_axis(lo: f64, hi: f64, zero_floor: bool) -> Axis {
    let mut lo = lo;
    let mut hi = hi;
    if zero_floor && lo >= 0.0 {
        lo = 0.0;
    }
    if hi <= lo {
        // One value: widen around it (from 0 upwards when it is 0 on a zero-floored axis).
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.5 };
        if !(zero_floor && lo == 0.0) {
            lo -= pad;
        }
        hi += pad;
    }
    let raw = (hi - lo) / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let mult = if norm <= 1.0 {
        1.0
    } else if norm <= 2.0 {
        2.0
    } else if norm <= 5.0 {
        5.0
    } else {
        10.0
    };
    let step = mult * mag;
    let k0 = (lo / step).floor();
    let k1 = (hi / step).ceil();
    let decimals = (-(step.log10().floor())).max(0.0) as usize;
    let mut ticks = Vec::new();
    let mut labels = Vec::new();
    // About eight ticks; the count is bounded even where k0 + 1 == k0 in f64.
    let n = ((k1 - k0) as usize).min(64);
    for i in 0..=n {
        let v = (k0 + i as f64) * step;
        ticks.push(v);
        let shown = if v.abs() < step * 1e-9 { 0.0 } else { v };
        labels.push(format!("{shown:.decimals$}"));
    }
    Axis { lo: k0 * step, hi: k1 * step, ticks, labels }
}

fn draw_err(e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw(e.to_string())
}

fn draw_chart(area: &DrawingArea<SVGBackend<'_>, Shift>, p: &Prepared) -> Result<(), PlotError> {
    let y_label_width = p.y.labels.iter().map(|l| l.len()).max().unwrap_or(1) as u32;
    let mut ch = ChartBuilder::on(area)
        .caption(&p.chart.title, ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(30 + 8 * y_label_width)
        .build_cartesian_2d(p.x.clone(), p.y.clone())
        .map_err(draw_err)?;
    let fx = |v: &f64| p.x.label_of(*v);
    let fy = |v: &f64| p.y.label_of(*v);
    ch.configure_mesh()
        .x_desc(p.chart.x_label.as_str())
        .y_desc(p.chart.y_label.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .bold_line_style(BLACK.mix(0.12))
        .axis_desc_style(("sans-serif", 15))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(draw_err)?;
    for (i, (s, pts)) in p.chart.series.iter().zip(&p.curves).enumerate() {
        let c = colour(i);
        ch.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(draw_err)?
            .label(s.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        ch.draw_series(pts.iter().map(|&pt| Circle::new(pt, 3, c.filled()))).map_err(draw_err)?;
    }
    ch.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

impl LineChart {
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        LineChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log2_x: false,
            series: Vec::new(),
        }
    }

    /// The chart alone, [`CHART_WIDTH`] by [`CHART_HEIGHT`].
    pub fn to_svg(&self) -> Result<String, PlotError> {
        panels(std::slice::from_ref(self), 1)
    }
}

/// Several charts in one SVG, in a grid `columns` wide (`charts.len()` for side by side, 1 for
/// stacked), each [`CHART_WIDTH`] by [`CHART_HEIGHT`]. All charts are validated before any is
/// drawn, so an error names the bad series whichever panel it is in.
pub fn panels(charts: &[LineChart], columns: usize) -> Result<String, PlotError> {
    if charts.is_empty() {
        return Err(PlotError::NoCharts);
    }
    if columns == 0 {
        return Err(PlotError::ZeroColumns);
    }
    let prepared = charts.iter().map(prepare).collect::<Result<Vec<_>, _>>()?;
    let cols = columns.min(charts.len());
    let rows = charts.len().div_ceil(cols);
    let size = (CHART_WIDTH * cols as u32, CHART_HEIGHT * rows as u32);
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let areas = root.split_evenly((rows, cols));
        for (area, p) in areas.iter().zip(&prepared) {
            draw_chart(area, p)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(out)
}

/// Escapes text for an SVG attribute or element.
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// A number for a label: at most four significant digits, no trailing zeros, the same string on
/// every machine (Rust's float formatting is exact, not the C library's).
pub(crate) fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.3e}");
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    let mut s = String::new();
    let _ = write!(s, "{v:.decimals$}");
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        s = t.to_string();
    }
    s
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Checks the SVG is well nested: every opened tag closed in order, one root `<svg>`.
    pub(crate) fn assert_balanced(svg: &str) {
        assert!(svg.starts_with("<svg"), "starts with {:?}", &svg[..20.min(svg.len())]);
        let mut stack: Vec<String> = Vec::new();
        let mut rest = svg;
        let mut roots = 0;
        while let Some(i) = rest.find('<') {
            let after = &rest[i + 1..];
            let j = after.find('>').expect("unterminated tag");
            let tag = &after[..j];
            assert!(!tag.contains('<'), "'<' inside tag {tag:?}");
            if let Some(name) = tag.strip_prefix('/') {
                let open = stack.pop().expect("close without open");
                assert_eq!(open, name.trim());
            } else if !tag.starts_with('?') && !tag.starts_with('!') {
                let name = tag.split(|c: char| c.is_whitespace() || c == '/').next().unwrap().to_string();
                if stack.is_empty() {
                    roots += 1;
                }
                if !tag.ends_with('/') {
                    stack.push(name);
                }
            }
            rest = &after[j + 1..];
        }
        assert!(stack.is_empty(), "unclosed {stack:?}");
        assert_eq!(roots, 1);
        assert!(rest.trim().is_empty());
    }

    fn sweep() -> LineChart {
        let sizes = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0];
        LineChart {
            title: "Miss rate against cache size".into(),
            x_label: "cache size (KB)".into(),
            y_label: "miss rate".into(),
            log2_x: true,
            series: [1u32, 2, 4]
                .iter()
                .map(|&w| {
                    Series::new(
                        format!("{w} ways"),
                        sizes.iter().map(|&s| (s, 0.4 / (s * f64::from(w)).sqrt())).collect(),
                    )
                })
                .collect(),
        }
    }

    #[test]
    fn chart_is_deterministic_and_well_formed() {
        let c = sweep();
        let a = c.to_svg().unwrap();
        let b = c.clone().to_svg().unwrap();
        assert_eq!(a, b);
        assert_balanced(&a);
        assert!(a.contains("Miss rate against cache size"));
        assert!(a.contains("cache size (KB)"));
        assert!(a.contains("miss rate"));
        for s in &c.series {
            assert!(a.contains(&format!(">\n{}\n</text>", s.name)), "legend {}", s.name);
        }
        // Ticks at powers of two.
        for t in ["1", "2", "4", "8", "16", "32", "64"] {
            assert!(a.contains(&format!(">\n{t}\n</text>")), "tick {t}");
        }
        // Three distinct curve colours.
        for c in &COLOURS[..3] {
            let rgb = format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
            assert!(a.contains(&rgb), "colour {rgb}");
        }
        assert!(!a.contains("NaN") && !a.contains("inf"));
    }

    #[test]
    fn linear_chart_and_unsorted_points() {
        let c = LineChart {
            title: "Fragments per clock against memory latency".into(),
            x_label: "latency (clocks)".into(),
            y_label: "fragments per clock".into(),
            log2_x: false,
            series: vec![
                Series::new("AoS", vec![(200.0, 0.3), (50.0, 0.9), (100.0, 0.6)]),
                Series::new("tiled", vec![(50.0, 0.95), (100.0, 0.8), (200.0, 0.5)]),
            ],
        };
        let svg = c.to_svg().unwrap();
        assert_balanced(&svg);
        for t in ["0.0", "0.2", "1.0", "50", "200"] {
            assert!(svg.contains(&format!(">\n{t}\n</text>")), "tick {t} in {svg}");
        }
    }

    #[test]
    fn panels_side_by_side_and_stacked() {
        let a = sweep();
        let mut b = sweep();
        b.title = "Bytes per fragment against cache size".into();
        b.y_label = "bytes per fragment".into();
        let side = panels(&[a.clone(), b.clone()], 2).unwrap();
        assert_balanced(&side);
        assert!(side.starts_with(&format!("<svg width=\"{}\" height=\"{}\"", 2 * CHART_WIDTH, CHART_HEIGHT)));
        assert!(side.contains("Miss rate") && side.contains("Bytes per fragment"));
        let stacked = panels(&[a.clone(), b], 1).unwrap();
        assert!(stacked.starts_with(&format!("<svg width=\"{}\" height=\"{}\"", CHART_WIDTH, 2 * CHART_HEIGHT)));
        assert_eq!(panels(&[], 1), Err(PlotError::NoCharts));
        assert_eq!(panels(&[a], 0), Err(PlotError::ZeroColumns));
    }

    #[test]
    fn text_is_escaped() {
        let mut c = sweep();
        c.title = "a <b> & \"c\"".into();
        c.series[0].name = "x<y".into();
        let svg = c.to_svg().unwrap();
        assert_balanced(&svg);
        assert!(svg.contains("a &lt;b&gt; &amp; &quot;c&quot;"));
        assert!(svg.contains("x&lt;y"));
    }

    #[test]
    fn single_point_and_constant_data() {
        for log2_x in [false, true] {
            let c = LineChart {
                log2_x,
                series: vec![Series::new("one", vec![(8.0, 0.0)])],
                ..LineChart::new("t", "x", "y")
            };
            assert_balanced(&c.to_svg().unwrap());
        }
        let c = LineChart {
            series: vec![Series::new("neg", vec![(-3.0, -2.0), (-1.0, -2.0)])],
            ..LineChart::new("t", "x", "y")
        };
        assert_balanced(&c.to_svg().unwrap());
        let c = LineChart {
            log2_x: true,
            series: vec![Series::new("wide", vec![(1.0 / 64.0, 1.0), (1e12, 2.0)])],
            ..LineChart::new("t", "x", "y")
        };
        let svg = c.to_svg().unwrap();
        assert_balanced(&svg);
        assert!(svg.contains("2^40") || svg.contains("0.015625"));
    }

    #[test]
    fn bad_input_is_refused() {
        let base = sweep();
        let mut c = base.clone();
        c.series.clear();
        assert!(matches!(c.to_svg(), Err(PlotError::NoSeries { .. })));
        let mut c = base.clone();
        c.series[1].points.clear();
        assert_eq!(c.to_svg(), Err(PlotError::EmptySeries { series: "2 ways".into() }));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut c = base.clone();
            c.series[2].points[3].1 = bad;
            let e = c.to_svg().unwrap_err();
            assert!(matches!(e, PlotError::NonFinite { index: 3, .. }), "{e}");
            assert!(e.to_string().contains("4 ways"));
            let mut c = base.clone();
            c.series[0].points[0].0 = bad;
            assert!(matches!(c.to_svg(), Err(PlotError::NonFinite { index: 0, .. })));
        }
        for x in [0.0, -4.0] {
            let mut c = base.clone();
            c.series[0].points[2].0 = x;
            assert!(matches!(c.to_svg(), Err(PlotError::NonPositiveLogX { index: 2, .. })));
            c.log2_x = false;
            assert!(c.to_svg().is_ok());
        }
        let mut c = base.clone();
        c.log2_x = false;
        c.series[0].points[0].1 = -1e308;
        c.series[0].points[1].1 = 1e308;
        assert!(matches!(c.to_svg(), Err(PlotError::RangeTooWide { .. })));
        // A bad chart among good ones fails the whole figure.
        let mut bad = base.clone();
        bad.series[0].points[0].1 = f64::NAN;
        assert!(panels(&[base, bad], 2).is_err());
    }

    #[test]
    fn numbers_format_fixed() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(12.5), "12.5");
        assert_eq!(fmt_num(0.123456), "0.1235");
        assert_eq!(fmt_num(255.0), "255");
        assert_eq!(fmt_num(1234.5678), "1235");
        assert_eq!(fmt_num(2.5e7), "2.500e7");
        assert_eq!(power_of_two_label(10), "1024");
        assert_eq!(power_of_two_label(-2), "0.25");
        assert_eq!(power_of_two_label(50), "2^50");
    }
}
