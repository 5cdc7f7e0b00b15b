//! What a plot is made of: colours, line styles, series, reference
//! lines, annotations, zoom boxes and the legend position.

use plotters::style::RGBColor;

use super::Rect;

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

    pub(super) fn to_plotters(self) -> RGBColor {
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
