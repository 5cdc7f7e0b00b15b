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
//! The PNG is rendered at [`SUPERSAMPLE`] times its size and averaged down,
//! so lines and fills are anti-aliased. The legend and the point labels are
//! placed where they cover no data ([`Layout`]): the legend takes the first
//! free corner (the plot's [`LegendPosition`] first), and when every corner
//! is taken the y range grows at the top until one is free. [`Figure`]
//! stacks a main plot over a grid of panels (zooms of details).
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

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle, RGBColor};

use crate::error::HostError;
use crate::output::write_atomic;

mod figure;
mod layout;
mod render;

use render::{encode_png, render_rgb};

pub use figure::Figure;
pub use layout::{Layout, PixelBox};

/// PNG output is drawn at this many times its size and box-filtered down
/// (anti-aliasing).
pub const SUPERSAMPLE: u32 = 3;

/// DejaVu Sans (Bitstream Vera licence, see `host/assets/DejaVuSans-LICENSE.txt`).
pub static FONT_TTF: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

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
    /// Filled polygons: the points are the vertices, NaN points separate
    /// polygons (e.g. one per band sector).
    Fill,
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

    /// Filled polygons (vertices; NaN separates polygons).
    pub fn fill(name: &str, points: Vec<(f64, f64)>, color: Color) -> Self {
        Series {
            style: Style::Fill,
            size: 0,
            ..Series::line(name, points, color)
        }
    }

    /// The polygons of a [`Style::Fill`] series (NaN-separated runs of
    /// finite vertices, at least three each).
    pub fn polygons(&self) -> Vec<Vec<(f64, f64)>> {
        self.points
            .split(|p| !(p.0.is_finite() && p.1.is_finite()))
            .filter(|r| r.len() >= 3)
            .map(|r| r.to_vec())
            .collect()
    }
}

/// A rectangle of the data plane marked on the plot (thin solid outline,
/// label above its top-left corner): the region a zoom panel shows.
#[derive(Debug, Clone, PartialEq)]
pub struct ZoomBox {
    /// The marked region (x range, y range).
    pub rect: Rect,
    /// Label (e.g. "A").
    pub label: String,
    /// Colour of the outline and label.
    pub color: Color,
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
    /// Text labels at data points (each moved off the curves if its own
    /// offset would cover one, see [`Layout`]).
    pub annotations: Vec<Annotation>,
    /// Regions marked as shown enlarged elsewhere.
    pub zoom_boxes: Vec<ZoomBox>,
    /// x range; `None`: the data range (series, vlines) with 2 % padding.
    pub x_range: Option<(f64, f64)>,
    /// y range; `None`: the data range (series, hlines) with 5 % padding.
    pub y_range: Option<(f64, f64)>,
    /// Image size in pixels (width, height); also the SVG's size.
    pub size: (u32, u32),
    /// Preferred legend corner (another corner is used when this one
    /// would cover data).
    pub legend: LegendPosition,
    /// Caption font size [px] (24; smaller for panels).
    pub title_size: u32,
    /// Whether the top of the y range may grow to free a legend corner
    /// (default true; also for a given `y_range`).
    pub headroom: bool,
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
            zoom_boxes: Vec::new(),
            x_range: None,
            y_range: None,
            size: (1000, 700),
            legend: LegendPosition::default(),
            title_size: 24,
            headroom: true,
        }
    }

    /// The axis ranges from the data (before any headroom for the
    /// legend; [`Layout::ranges`] has the ranges drawn).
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

    /// Where the plot area, the legend and the labels go when the plot is
    /// drawn in an area of `size` pixels (see [`Layout`]).
    pub fn layout_in(&self, size: (u32, u32)) -> Result<Layout, HostError> {
        register_bundled_font()?;
        layout::compute(self, size)
    }

    /// [`LinePlot::layout_in`] at the plot's own size.
    pub fn layout(&self) -> Result<Layout, HostError> {
        self.layout_in(self.size)
    }

    /// The plot as an SVG document.
    pub fn svg_string(&self) -> Result<String, HostError> {
        let lay = self.layout()?;
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, self.size).into_drawing_area();
            root.fill(&WHITE).map_err(plot_error)?;
            self.draw(&root, 1, &lay)?;
            root.present().map_err(plot_error)?;
        }
        Ok(text)
    }

    /// The plot as a PNG image (8-bit RGB, anti-aliased).
    pub fn png_bytes(&self) -> Result<Vec<u8>, HostError> {
        let lay = self.layout()?;
        let rgb = render_rgb(self.size, |root, s| self.draw(root, s, &lay))?;
        encode_png(self.size, &rgb)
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
pub(crate) mod tests {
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

    /// Pixels in `b` (shrunk by `inset`) that are neither white nor a light
    /// neutral grey (the grid): curve, marker, fill or text ink.
    pub(crate) fn ink_in_box(png_data: &[u8], b: &PixelBox, inset: i32) -> usize {
        let (w, h, rgb) = decode(png_data);
        let mut n = 0;
        for y in (b.y0 + inset).max(0)..(b.y1 - inset).min(h as i32) {
            for x in (b.x0 + inset).max(0)..(b.x1 - inset).min(w as i32) {
                let i = 3 * (y as usize * w as usize + x as usize);
                let (r, g, bl) = (rgb[i], rgb[i + 1], rgb[i + 2]);
                let grey = r.abs_diff(g) <= 2 && g.abs_diff(bl) <= 2 && r >= 195;
                if !grey {
                    n += 1;
                }
            }
        }
        n
    }

    /// The plot drawn without its legend and labels, on the ranges of
    /// `lay`: what the legend and labels would cover.
    fn data_only(p: &LinePlot, lay: &Layout) -> Vec<u8> {
        let mut q = p.clone();
        for s in &mut q.series {
            s.name.clear();
        }
        q.annotations.clear();
        // Reference-line labels are placed around the legend; without one
        // they would take its place.
        for l in &mut q.hlines {
            l.label.clear();
        }
        q.x_range = Some(lay.ranges.0);
        q.y_range = Some(lay.ranges.1);
        assert_eq!(q.layout().unwrap().plot_area, lay.plot_area);
        q.png_bytes().unwrap()
    }

    /// Asserts, on rendered pixels, that the legend and labels of `p`
    /// cover no data.
    pub(crate) fn assert_legend_clear(p: &LinePlot) {
        let lay = p.layout().unwrap();
        let bare = data_only(p, &lay);
        if let Some(legend) = lay.legend {
            assert_eq!(ink_in_box(&bare, &legend, 2), 0, "{}: {legend:?}", p.title);
        }
        for place in lay.labels.iter().flatten() {
            assert_eq!(
                ink_in_box(&bare, &place.bbox, 1),
                0,
                "{}: {place:?}",
                p.title
            );
        }
    }

    #[test]
    fn legend_and_labels_cover_no_data() {
        let p = sample();
        let lay = p.layout().unwrap();
        let legend = lay.legend.expect("named series give a legend");
        assert!(lay.plot_area.contains_box(&legend));
        let bare = data_only(&p, &lay);
        // Independent of the layout's geometry: the rendered data under
        // the legend box and under every label box is blank (2 px inset
        // for anti-aliased neighbours).
        assert_eq!(ink_in_box(&bare, &legend, 2), 0, "{legend:?}");
        for place in lay.labels.iter().flatten() {
            assert_eq!(ink_in_box(&bare, &place.bbox, 1), 0, "{place:?}");
        }
        // The legend itself is drawn where the layout says.
        let full = p.png_bytes().unwrap();
        assert!(ink_in_box(&full, &legend, 2) > 200);
    }

    #[test]
    fn legend_moves_and_makes_room_when_corners_are_taken() {
        // Horizontal lines every 0.5 from 0 to 11: every corner of the
        // data range is covered, so the range must grow at the top until
        // an upper corner is free.
        let mut p = LinePlot::new("crowded", "x", "y");
        let mut hatch = Vec::new();
        for k in 0..=22 {
            hatch.extend([
                (0.0, 0.5 * k as f64),
                (100.0, 0.5 * k as f64),
                (f64::NAN, 0.0),
            ]);
        }
        p.series
            .push(Series::line("hatch", hatch, Color::palette(4)));
        let xs: Vec<f64> = (0..=100).map(|i| i as f64).collect();
        p.series.push(Series::line(
            "top",
            xs.iter().map(|&x| (x, 10.0 + 0.01 * x)).collect(),
            Color::palette(0),
        ));
        p.series.push(Series::line(
            "bottom",
            xs.iter().map(|&x| (x, 0.01 * x)).collect(),
            Color::palette(1),
        ));
        p.series.push(Series::line(
            "middle",
            xs.iter().map(|&x| (x, 5.0)).collect(),
            Color::palette(2),
        ));
        let lay = p.layout().unwrap();
        assert_eq!(lay.legend_hits, 0);
        assert!(
            lay.ranges.1 .1 > p.ranges().unwrap().1 .1,
            "{:?}",
            lay.ranges
        );
        let legend = lay.legend.unwrap();
        assert_eq!(ink_in_box(&data_only(&p, &lay), &legend, 2), 0);
        // Without headroom the range stays: the least-covered corner is
        // used and the count of what it covers is reported.
        p.y_range = Some((0.0, 11.0));
        p.headroom = false;
        let fixed = p.layout().unwrap();
        assert_eq!(fixed.ranges.1, (0.0, 11.0));
        assert!(fixed.legend_hits > 0);
        assert!(matches!(
            lay.legend_corner,
            Some(LegendPosition::UpperLeft | LegendPosition::UpperRight)
        ));
    }

    #[test]
    fn png_lines_are_anti_aliased() {
        // One black diagonal: a supersampled line has intermediate greys
        // along its edges, an aliased one only black and white.
        let mut p = LinePlot::new("", "", "");
        p.series.push(Series::line(
            "",
            vec![(0.0, 0.0), (1.0, 0.37)],
            Color::BLACK,
        ));
        p.x_range = Some((0.0, 1.0));
        p.y_range = Some((0.0, 1.0));
        let lay = p.layout().unwrap();
        let (w, _, rgb) = decode(&p.png_bytes().unwrap());
        let a = lay.plot_area;
        let mut levels = std::collections::BTreeSet::new();
        for y in a.y0 + 5..a.y1 - 5 {
            for x in a.x0 + 5..a.x1 - 5 {
                let i = 3 * (y as usize * w as usize + x as usize);
                if rgb[i] < 150 {
                    levels.insert(rgb[i]);
                }
            }
        }
        assert!(levels.len() >= 8, "{levels:?}");
    }

    #[test]
    fn fills_are_polygons_clipped_to_the_plot() {
        let mut p = LinePlot::new("", "", "");
        // A steep band (a flank): one polygon, drawn solid.
        p.series.push(Series::fill(
            "band",
            vec![
                (0.4, 0.0),
                (0.45, 1.0),
                (0.55, 1.0),
                (0.5, 0.0),
                (f64::NAN, 0.0),
            ],
            Color::RED,
        ));
        p.x_range = Some((0.0, 1.0));
        p.y_range = Some((0.0, 0.5));
        assert_eq!(p.series[0].polygons().len(), 1);
        let lay = p.layout().unwrap();
        // The centre of the flank at y = 0.25 (edges at x = 0.4125 and
        // 0.5125) is solid red.
        let (px, py) = lay.to_pixel((0.4625, 0.25));
        let (w, _, rgb) = decode(&p.png_bytes().unwrap());
        let i = 3 * (py as usize * w as usize + px as usize);
        assert_eq!(&rgb[i..i + 3], &[214, 39, 40]);
        // Sutherland–Hodgman: a square half outside keeps the inside half.
        let c = layout::clip_polygon(
            &[(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5)],
            ((0.0, 1.0), (0.0, 1.0)),
        );
        let area: f64 = (0..c.len())
            .map(|i| {
                let (a, b) = (c[i], c[(i + 1) % c.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<f64>()
            / 2.0;
        assert!((area.abs() - 0.25).abs() < 1e-12, "{c:?}");
    }

    #[test]
    fn figure_stacks_panels() {
        let mut f = Figure::new(sample());
        f.panels.push(sample());
        f.panels.push(sample());
        f.panels.push(sample());
        assert_eq!(f.size(), (1000, 700 + 2 * 460));
        let areas = f.areas();
        assert_eq!(areas.len(), 4);
        assert_eq!(areas[3], ((0, 700 + 460), (500, 460)));
        let (w, h, _) = decode(&f.png_bytes().unwrap());
        assert_eq!((w, h), f.size());
        assert!(
            f.svg_string()
                .unwrap()
                .matches("Sweep: HP amplitude")
                .count()
                == 4
        );
    }
}
