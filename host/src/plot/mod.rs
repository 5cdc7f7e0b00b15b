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
use plotters::style::{register_font, FontStyle};

use crate::error::HostError;
use crate::output::write_atomic;

mod figure;
mod layout;
mod render;
mod style;

use render::{encode_png, render_rgb};

pub use figure::Figure;
pub use layout::{Layout, PixelBox};
pub use style::{Annotation, Color, LegendPosition, RefLine, Series, Style, ZoomBox};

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
    /// Caption font size \[px\] (24; smaller for panels).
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
pub(crate) mod tests;
