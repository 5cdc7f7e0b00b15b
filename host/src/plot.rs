//! Simple x–y line plots (plotters) written as SVG or PNG, for any
//! subcommand: response sweeps, Campbell diagrams, time histories.
//!
//! Text is drawn with the bundled DejaVu Sans font (`host/assets/`, Bitstream
//! Vera licence) through plotters' `ab_glyph` feature, so rendering never
//! touches system fonts (no font-kit / fontconfig). The SVG output refers to
//! the `sans-serif` family for its `<text>` elements; the PNG output has the
//! glyphs rasterised.
//!
//! Both outputs are rendered completely in memory ([`LinePlot::svg_string`],
//! [`LinePlot::png_bytes`]) and then written with [`write_atomic`], so a
//! failed render never leaves a partial file.
//!
//! ```no_run
//! use dualrub::plot::{Color, LinePlot, RefLine, Series};
//! let mut p = LinePlot::new("HP response", "omega1 [rad/s]", "r_h [mm]");
//! p.series.push(Series::line("r_h", vec![(800.0, 0.1), (900.0, 0.28), (1000.0, 0.2)], Color::palette(0)));
//! p.series.push(Series::markers("fold", vec![(900.0, 0.28)], Color::RED));
//! p.hlines.push(RefLine::new(0.28, "clearance", Color::GREY));
//! p.render_svg("sweep.svg".as_ref())?;
//! p.render_png("sweep.png".as_ref())?;
//! # Ok::<(), dualrub::HostError>(())
//! ```

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, Color as _, FontStyle, RGBColor};

use crate::error::HostError;
use crate::output::write_atomic;

/// DejaVu Sans (Bitstream Vera licence, see `host/assets/DejaVuSans-LICENSE.txt`).
pub static FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The font family every text element of a [`LinePlot`] uses.
pub const FONT_FAMILY: &str = "sans-serif";

/// Registers [`FONT_TTF`] as [`FONT_FAMILY`] with plotters (once per
/// process; later calls return the first result).
pub fn register_bundled_font() -> Result<(), HostError> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        register_font(FONT_FAMILY, FontStyle::Normal, FONT_TTF)
            .map_err(|_| "the bundled font is not a valid TrueType font".to_string())
    })
    .clone()
    .map_err(HostError::Plot)
}

/// An axis range (lower, upper).
pub type Range = (f64, f64);
/// The plot rectangle (x range, y range).
pub type Rect = (Range, Range);

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Color {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
}

impl Color {
    /// Black.
    pub const BLACK: Color = Color::rgb(0, 0, 0);
    /// Mid grey.
    pub const GREY: Color = Color::rgb(110, 110, 110);
    /// Red (palette colour 3).
    pub const RED: Color = Color::rgb(214, 39, 40);
    /// Blue (palette colour 0).
    pub const BLUE: Color = Color::rgb(31, 119, 180);

    /// A colour from its components.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Color { r, g, b }
    }

    /// Colour `i` of a ten-colour qualitative palette (cyclic): blue, orange,
    /// green, red, purple, brown, pink, grey, olive, cyan.
    pub fn palette(i: usize) -> Self {
        const P: [Color; 10] = [
            Color::rgb(31, 119, 180),
            Color::rgb(255, 127, 14),
            Color::rgb(44, 160, 44),
            Color::rgb(214, 39, 40),
            Color::rgb(148, 103, 189),
            Color::rgb(140, 86, 75),
            Color::rgb(227, 119, 194),
            Color::rgb(127, 127, 127),
            Color::rgb(188, 189, 34),
            Color::rgb(23, 190, 207),
        ];
        P[i % P.len()]
    }

    fn to_plotters(self) -> RGBColor {
        RGBColor(self.r, self.g, self.b)
    }
}

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Style {
    /// A solid polyline through the points.
    Line,
    /// A dashed polyline through the points.
    Dashed,
    /// A filled circle at every point, not joined.
    Markers,
}

/// One data series. Non-finite points are skipped; for lines they break the
/// polyline (a gap), so failed solves can be marked with NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; an empty name gives no legend entry.
    pub name: String,
    /// The (x, y) data, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Line, dashed line or markers.
    pub style: Style,
    /// Colour.
    pub color: Color,
    /// Line width or marker radius in pixels.
    pub size: u32,
}

impl Series {
    /// A solid line (width 2).
    pub fn line(name: &str, points: Vec<(f64, f64)>, color: Color) -> Self {
        Series {
            name: name.into(),
            points,
            style: Style::Line,
            color,
            size: 2,
        }
    }

    /// A dashed line (width 2).
    pub fn dashed(name: &str, points: Vec<(f64, f64)>, color: Color) -> Self {
        Series {
            style: Style::Dashed,
            ..Series::line(name, points, color)
        }
    }

    /// Filled circular markers (radius 5).
    pub fn markers(name: &str, points: Vec<(f64, f64)>, color: Color) -> Self {
        Series {
            style: Style::Markers,
            size: 5,
            ..Series::line(name, points, color)
        }
    }
}

/// A horizontal (y = value) or vertical (x = value) reference line across
/// the whole plot, dashed, with its label written at the line's end.
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    /// The y (horizontal line) or x (vertical line) value.
    pub value: f64,
    /// Label (may be empty).
    pub label: String,
    /// Colour.
    pub color: Color,
}

impl RefLine {
    /// A reference line at `value`.
    pub fn new(value: f64, label: &str, color: Color) -> Self {
        RefLine {
            value,
            label: label.into(),
            color,
        }
    }
}

/// A text label next to a data point.
#[derive(Debug, Clone, PartialEq)]
pub struct Annotation {
    /// x of the point.
    pub x: f64,
    /// y of the point.
    pub y: f64,
    /// The text.
    pub text: String,
    /// Colour of the text.
    pub color: Color,
    /// Pixel offset of the text from the point (y down). The text starts
    /// at the offset when `dx ≥ 0` and ends there when `dx < 0`; it sits
    /// above the offset when `dy ≤ 0` and hangs below it when `dy > 0`.
    pub offset: (i32, i32),
}

impl Annotation {
    /// A label written above-right of the point (offset (7, −5)).
    pub fn new(x: f64, y: f64, text: &str, color: Color) -> Self {
        Annotation {
            x,
            y,
            text: text.into(),
            color,
            offset: (7, -5),
        }
    }
}

/// Where the legend box goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LegendPosition {
    /// Top left inside the plot area.
    #[default]
    UpperLeft,
    /// Top right inside the plot area.
    UpperRight,
    /// Bottom left inside the plot area.
    LowerLeft,
    /// Bottom right inside the plot area.
    LowerRight,
}

/// A 2-D line plot: series, reference lines, annotations, linear axes.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Caption above the plot.
    pub title: String,
    /// x-axis description.
    pub x_label: String,
    /// y-axis description.
    pub y_label: String,
    /// Data series, drawn in order (later on top).
    pub series: Vec<Series>,
    /// Horizontal reference lines (e.g. the clearance).
    pub hlines: Vec<RefLine>,
    /// Vertical reference lines (e.g. critical speeds).
    pub vlines: Vec<RefLine>,
    /// Text labels at data points.
    pub annotations: Vec<Annotation>,
    /// x range; `None`: the data range (series, vlines) with 2 % padding.
    pub x_range: Option<(f64, f64)>,
    /// y range; `None`: the data range (series, hlines) with 5 % padding.
    pub y_range: Option<(f64, f64)>,
    /// Image size in pixels (width, height); also the SVG's size.
    pub size: (u32, u32),
    /// Legend placement.
    pub legend: LegendPosition,
}

impl LinePlot {
    /// An empty 1000×700 plot.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        LinePlot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            hlines: Vec::new(),
            vlines: Vec::new(),
            annotations: Vec::new(),
            x_range: None,
            y_range: None,
            size: (1000, 700),
            legend: LegendPosition::default(),
        }
    }

    /// The axis ranges actually used.
    pub fn ranges(&self) -> Result<Rect, HostError> {
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .chain(self.vlines.iter().map(|l| l.value));
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .chain(self.hlines.iter().map(|l| l.value));
        let x = match self.x_range {
            Some(r) => r,
            None => auto_range(xs, 0.02),
        };
        let y = match self.y_range {
            Some(r) => r,
            None => auto_range(ys, 0.05),
        };
        for (axis, (lo, hi)) in [("x", x), ("y", y)] {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(HostError::Plot(format!(
                    "invalid {axis} range [{lo}, {hi}] (must be finite with lower < upper)"
                )));
            }
        }
        Ok((x, y))
    }

    /// The plot as an SVG document.
    pub fn svg_string(&self) -> Result<String, HostError> {
        register_bundled_font()?;
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, self.size).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(plot_error)?;
        }
        Ok(text)
    }

    /// The plot as a PNG image (8-bit RGB).
    pub fn png_bytes(&self) -> Result<Vec<u8>, HostError> {
        register_bundled_font()?;
        let (w, h) = self.size;
        if w == 0 || h == 0 || w > 20_000 || h > 20_000 {
            return Err(HostError::Plot(format!(
                "invalid image size {w}×{h} (1..=20000 pixels per side)"
            )));
        }
        let mut rgb = vec![255u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, self.size).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(plot_error)?;
        }
        let mut png_data = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut png_data, w, h);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc
                .write_header()
                .map_err(|e| HostError::Plot(format!("PNG encoding: {e}")))?;
            writer
                .write_image_data(&rgb)
                .map_err(|e| HostError::Plot(format!("PNG encoding: {e}")))?;
            writer
                .finish()
                .map_err(|e| HostError::Plot(format!("PNG encoding: {e}")))?;
        }
        Ok(png_data)
    }

    /// Renders to SVG and writes `path` atomically.
    pub fn render_svg(&self, path: &Path) -> Result<(), HostError> {
        let text = self.svg_string()?;
        write_atomic(path, text.as_bytes())
    }

    /// Renders to PNG and writes `path` atomically.
    pub fn render_png(&self, path: &Path) -> Result<(), HostError> {
        let bytes = self.png_bytes()?;
        write_atomic(path, &bytes)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), HostError> {
        let ((x0, x1), (y0, y1)) = self.ranges()?;
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT_FAMILY, 24))
            .margin(18)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_error)?;
        let xfmt = |v: &f64| tick_label(*v, x1 - x0);
        let yfmt = |v: &f64| tick_label(*v, y1 - y0);
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .label_style((FONT_FAMILY, 15))
            .axis_desc_style((FONT_FAMILY, 17))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(205, 205, 205))
            .draw()
            .map_err(plot_error)?;

        let rect = ((x0, x1), (y0, y1));
        let label_font = (FONT_FAMILY, 14).into_font();
        for l in &self.hlines {
            if !(l.value.is_finite() && l.value >= y0 && l.value <= y1) {
                continue;
            }
            let c = l.color.to_plotters();
            chart
                .draw_series(DashedLineSeries::new(
                    [(x0, l.value), (x1, l.value)],
                    10,
                    6,
                    c.stroke_width(2),
                ))
                .map_err(plot_error)?;
            if !l.label.is_empty() {
                let style = label_font
                    .color(&c)
                    .pos(Pos::new(HPos::Right, VPos::Bottom));
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((x1, l.value))
                            + Text::new(l.label.clone(), (-6, -4), style),
                    ))
                    .map_err(plot_error)?;
            }
        }
        for l in &self.vlines {
            if !(l.value.is_finite() && l.value >= x0 && l.value <= x1) {
                continue;
            }
            let c = l.color.to_plotters();
            chart
                .draw_series(DashedLineSeries::new(
                    [(l.value, y0), (l.value, y1)],
                    10,
                    6,
                    c.stroke_width(2),
                ))
                .map_err(plot_error)?;
            if !l.label.is_empty() {
                let style = label_font.color(&c).pos(Pos::new(HPos::Left, VPos::Top));
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((l.value, y1)) + Text::new(l.label.clone(), (5, 5), style),
                    ))
                    .map_err(plot_error)?;
            }
        }

        let mut any_legend = false;
        for s in &self.series {
            let c = s.color.to_plotters();
            let size = s.size.max(1);
            let line_style = c.stroke_width(size);
            let anno = match s.style {
                Style::Line | Style::Dashed => {
                    // The legend entry goes with the last run (or an empty
                    // one when nothing is visible).
                    let mut runs = clip_polyline(&s.points, rect);
                    let last = runs.pop().unwrap_or_default();
                    let dashed = s.style == Style::Dashed;
                    for run in runs {
                        if dashed {
                            chart.draw_series(DashedLineSeries::new(run, 9, 6, line_style))
                        } else {
                            chart.draw_series(LineSeries::new(run, line_style))
                        }
                        .map_err(plot_error)?;
                    }
                    if dashed {
                        chart.draw_series(DashedLineSeries::new(last, 9, 6, line_style))
                    } else {
                        chart.draw_series(LineSeries::new(last, line_style))
                    }
                    .map_err(plot_error)?
                }
                Style::Markers => chart
                    .draw_series(
                        s.points
                            .iter()
                            .copied()
                            .filter(|&p| inside(p, rect))
                            .map(|p| Circle::new(p, size, c.filled())),
                    )
                    .map_err(plot_error)?,
            };
            if !s.name.is_empty() {
                any_legend = true;
                let anno = anno.label(s.name.clone());
                match s.style {
                    Style::Line => anno.legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(size))
                    }),
                    Style::Dashed => anno.legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (9, 0)], c.stroke_width(size))
                            + PathElement::new(vec![(15, 0), (24, 0)], c.stroke_width(size))
                    }),
                    Style::Markers => {
                        anno.legend(move |(x, y)| Circle::new((x + 12, y), size, c.filled()))
                    }
                };
            }
        }

        for a in &self.annotations {
            if !inside((a.x, a.y), rect) {
                continue;
            }
            let (dx, dy) = a.offset;
            let h = if dx < 0 { HPos::Right } else { HPos::Left };
            let v = if dy > 0 { VPos::Top } else { VPos::Bottom };
            let style = label_font.color(&a.color.to_plotters()).pos(Pos::new(h, v));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((a.x, a.y)) + Text::new(a.text.clone(), (dx, dy), style),
                ))
                .map_err(plot_error)?;
        }

        if any_legend {
            let pos = match self.legend {
                LegendPosition::UpperLeft => SeriesLabelPosition::UpperLeft,
                LegendPosition::UpperRight => SeriesLabelPosition::UpperRight,
                LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
                LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
            };
            chart
                .configure_series_labels()
                .position(pos)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(150, 150, 150))
                .label_font((FONT_FAMILY, 15))
                .draw()
                .map_err(plot_error)?;
        }
        Ok(())
    }
}

fn plot_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> HostError {
    HostError::Plot(e.to_string())
}

/// The finite range of `values`, padded by `pad` of its width on both ends;
/// a single value v gives v ± max(|v| 0.1, 1); no values give [0, 1].
fn auto_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * hi.abs().max(lo.abs()) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - d, hi + d);
    }
    let d = pad * (hi - lo);
    (lo - d, hi + d)
}

/// A tick label for value `v` on an axis spanning `range`: as many decimals
/// as ticks about `range / 10` apart need; scientific notation when the
/// range is below 1e-2 or at least 1e6.
pub fn tick_label(v: f64, range: f64) -> String {
    let step = range.abs() / 10.0;
    if !(v.is_finite() && step > 0.0 && step.is_finite()) {
        return format!("{v}");
    }
    if v.abs() < 1e-6 * step {
        return "0".into();
    }
    let range = range.abs();
    if !(1e-2..1e6).contains(&range) {
        let digits = ((v.abs() / step).log10().ceil().max(0.0) as usize).min(8);
        return format!("{v:.digits$e}");
    }
    let decimals = (-(step.log10().floor())).clamp(0.0, 10.0) as usize;
    format!("{v:.decimals$}")
}

fn inside(p: (f64, f64), ((x0, x1), (y0, y1)): Rect) -> bool {
    p.0.is_finite() && p.1.is_finite() && p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1
}

/// Clips the segment p→q to the rectangle (Liang–Barsky); `None` when it
/// lies outside.
fn clip_segment(
    p: (f64, f64),
    q: (f64, f64),
    ((x0, x1), (y0, y1)): Rect,
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (pk, qk) in [
        (-dx, p.0 - x0),
        (dx, x1 - p.0),
        (-dy, p.1 - y0),
        (dy, y1 - p.1),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let t = qk / pk;
            if pk < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            p
        } else if t == 1.0 {
            q
        } else {
            (p.0 + t * dx, p.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Splits a polyline into the runs visible inside the rectangle
/// (non-finite points break the line).
pub fn clip_polyline(points: &[(f64, f64)], rect: Rect) -> Vec<Vec<(f64, f64)>> {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let flush = |cur: &mut Vec<(f64, f64)>, runs: &mut Vec<Vec<(f64, f64)>>| {
        if !cur.is_empty() {
            runs.push(std::mem::take(cur));
        }
    };
    if points.len() == 1 && inside(points[0], rect) {
        return vec![points.to_vec()];
    }
    for w in points.windows(2) {
        let (p, q) = (w[0], w[1]);
        if !(finite(&p) && finite(&q)) {
            flush(&mut cur, &mut runs);
            continue;
        }
        match clip_segment(p, q, rect) {
            None => flush(&mut cur, &mut runs),
            Some((a, b)) => {
                if a != p || cur.is_empty() {
                    flush(&mut cur, &mut runs);
                    cur.push(a);
                }
                cur.push(b);
                if b != q {
                    flush(&mut cur, &mut runs);
                }
            }
        }
    }
    flush(&mut cur, &mut runs);
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(png_data: &[u8]) -> (u32, u32, Vec<u8>) {
        let dec = png::Decoder::new(std::io::Cursor::new(png_data));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    /// Non-white pixels in rows y0..y1.
    fn ink(rgb: &[u8], w: u32, y0: u32, y1: u32) -> usize {
        let row = 3 * w as usize;
        rgb[y0 as usize * row..y1 as usize * row]
            .chunks(3)
            .filter(|p| p != &[255, 255, 255])
            .count()
    }

    fn sample() -> LinePlot {
        let mut p = LinePlot::new("Sweep: HP amplitude", "ω₁ [rad/s]", "r [m]");
        let rh: Vec<(f64, f64)> = (0..=200)
            .map(|i| {
                let w = 700.0 + 3.0 * i as f64;
                (w, 3e-4 / (1.0 + ((w - 1000.0) / 60.0).powi(2)) + 2e-5)
            })
            .collect();
        p.series.push(Series::line("r_h", rh, Color::palette(0)));
        p.series.push(Series::dashed(
            "r_l",
            vec![
                (700.0, 1e-5),
                (1000.0, 1.5e-4),
                (f64::NAN, 0.0),
                (1300.0, 2e-5),
            ],
            Color::palette(1),
        ));
        p.series
            .push(Series::markers("folds", vec![(990.0, 2.9e-4)], Color::RED));
        p.hlines
            .push(RefLine::new(2.8e-4, "clearance δ", Color::GREY));
        p.vlines.push(RefLine::new(885.8, "886", Color::palette(2)));
        p.annotations
            .push(Annotation::new(990.0, 2.9e-4, "fold", Color::RED));
        p.legend = LegendPosition::UpperRight;
        p
    }

    #[test]
    fn png_has_the_size_and_readable_text() {
        let p = sample();
        let (w, h, rgb) = decode(&p.png_bytes().unwrap());
        assert_eq!((w, h), (1000, 700));
        // The caption band (top 45 px) holds only the title text: glyphs
        // must have been rasterised from the bundled font.
        let with_title = ink(&rgb, w, 0, 45);
        let mut q = p.clone();
        q.title.clear();
        let (_, _, rgb2) = decode(&q.png_bytes().unwrap());
        let without = ink(&rgb2, w, 0, 45);
        assert!(with_title > 500 + without, "{with_title} vs {without}");
        if std::env::var_os("DUALRUB_PLOT_DEMO").is_some() {
            p.render_png(Path::new("/tmp/dualrub-plot-demo.png"))
                .unwrap();
            p.render_svg(Path::new("/tmp/dualrub-plot-demo.svg"))
                .unwrap();
        }
    }

    #[test]
    fn svg_has_the_text_elements() {
        let svg = sample().svg_string().unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        for t in [
            "Sweep: HP amplitude",
            "ω₁ [rad/s]",
            "clearance δ",
            "r_h",
            "folds",
        ] {
            assert!(svg.contains(t), "{t}");
        }
        assert!(svg.contains("<text") && svg.contains("sans-serif"));
    }

    #[test]
    fn files_are_written_atomically_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("dualrub-plot-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let p = sample();
        p.render_svg(&dir.join("a.svg")).unwrap();
        p.render_png(&dir.join("a.png")).unwrap();
        assert!(std::fs::metadata(dir.join("a.svg")).unwrap().len() > 1000);
        assert!(std::fs::metadata(dir.join("a.png")).unwrap().len() > 1000);
        // An invalid plot fails before writing.
        let mut bad = p.clone();
        bad.x_range = Some((1.0, 1.0));
        assert!(matches!(
            bad.render_png(&dir.join("b.png")),
            Err(HostError::Plot(_))
        ));
        assert!(bad.render_svg(&dir.join("b.svg")).is_err());
        bad.x_range = None;
        bad.size = (0, 10);
        assert!(bad.png_bytes().is_err());
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["a.png", "a.svg"]);
        assert!(p.render_png(&dir.join("missing").join("c.png")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn empty_plot_renders() {
        let p = LinePlot::new("", "", "");
        assert_eq!(p.ranges().unwrap(), ((0.0, 1.0), (0.0, 1.0)));
        assert!(p.png_bytes().is_ok() && p.svg_string().is_ok());
    }

    #[test]
    fn ranges() {
        assert_eq!(auto_range([1.0, 3.0].into_iter(), 0.5), (0.0, 4.0));
        assert_eq!(auto_range([f64::NAN, 2.0].into_iter(), 0.1), (1.8, 2.2));
        assert_eq!(auto_range([0.0].into_iter(), 0.1), (-1.0, 1.0));
        assert_eq!(auto_range(std::iter::empty(), 0.1), (0.0, 1.0));
    }

    #[test]
    fn clipping() {
        let r = ((0.0, 10.0), (0.0, 10.0));
        // Leaves and re-enters: two runs with the crossing points.
        let runs = clip_polyline(&[(1.0, 1.0), (1.0, 20.0), (5.0, 20.0), (5.0, 5.0)], r);
        assert_eq!(
            runs,
            vec![vec![(1.0, 1.0), (1.0, 10.0)], vec![(5.0, 10.0), (5.0, 5.0)]]
        );
        // A segment crossing the whole rectangle.
        let runs = clip_polyline(&[(-5.0, 5.0), (15.0, 5.0)], r);
        assert_eq!(runs, vec![vec![(0.0, 5.0), (10.0, 5.0)]]);
        // NaN breaks a line; outside segments vanish.
        let runs = clip_polyline(
            &[
                (1.0, 1.0),
                (2.0, 2.0),
                (f64::NAN, 0.0),
                (3.0, 3.0),
                (4.0, 4.0),
            ],
            r,
        );
        assert_eq!(runs.len(), 2);
        assert!(clip_polyline(&[(20.0, 20.0), (30.0, 20.0)], r).is_empty());
        assert_eq!(clip_polyline(&[(2.0, 2.0)], r), vec![vec![(2.0, 2.0)]]);
    }

    #[test]
    fn tick_labels() {
        assert_eq!(tick_label(1500.0, 3500.0), "1500");
        assert_eq!(tick_label(0.5, 3.0), "0.5");
        assert_eq!(tick_label(0.25, 0.9), "0.25");
        assert_eq!(tick_label(2.5e-4, 3e-4), "2.5e-4");
        assert_eq!(tick_label(1e-20, 3e-4), "0");
        assert_eq!(tick_label(2e6, 5e6), "2.0e6");
    }
}
