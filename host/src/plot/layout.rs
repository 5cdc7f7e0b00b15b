//! Layout of a [`LinePlot`] (at pixel scale 1): the plot area, the legend
//! box and the point labels, placed so that they cover no data.
//!
//! "Data" are the drawn curves (as pixel segments, widened by half the
//! line width), markers (discs), fills (polygons), zoom-box outlines and
//! the labels of reference lines. The legend takes the first corner of the
//! plot area (the plot's preferred one first) whose box hits none of them;
//! when every corner is taken (and [`LinePlot::headroom`] is on), the top
//! of the y range grows by 12 % of its span (at most 8 times) and the
//! corners are tried again. A label tries its own offset, then offsets around the
//! point at growing distance, and takes the first that hits no data, no
//! earlier label and not the legend.

use plotters::prelude::*;

use super::{clip_polyline, clip_segment, plot_error, LegendPosition, LinePlot, Rect, Style};
use super::{HostError, FONT_FAMILY};

/// Legend text size [px].
pub const LEGEND_FONT: i32 = 15;
/// Padding inside the legend box [px].
pub const LEGEND_PAD: i32 = 8;
/// Height of one legend row [px].
pub const LEGEND_ROW: i32 = 22;
/// Width of a legend swatch [px].
pub const LEGEND_SWATCH: i32 = 26;
/// Gap between swatch and text [px].
pub const LEGEND_GAP: i32 = 8;
/// Distance of the legend from the plot-area edges [px].
const LEGEND_INSET: i32 = 10;
/// Label text size [px] (as drawn).
const LABEL_FONT: i32 = 14;
/// Growth of the y range per headroom step (fraction of the span).
const HEADROOM_STEP: f64 = 0.12;
/// Headroom steps tried before giving up on a free corner.
const HEADROOM_STEPS: usize = 8;

/// An axis-aligned pixel rectangle (y down), `x0 ≤ x1`, `y0 ≤ y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PixelBox {
    /// Left.
    pub x0: i32,
    /// Top.
    pub y0: i32,
    /// Right.
    pub x1: i32,
    /// Bottom.
    pub y1: i32,
}

impl PixelBox {
    /// Whether the two boxes share any area.
    pub fn intersects(&self, o: &PixelBox) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    /// Whether `o` lies completely inside this box.
    pub fn contains_box(&self, o: &PixelBox) -> bool {
        o.x0 >= self.x0 && o.x1 <= self.x1 && o.y0 >= self.y0 && o.y1 <= self.y1
    }

    /// The box grown by `d` pixels on every side, as an f64 rectangle.
    fn grown(&self, d: f64) -> Rect {
        (
            (f64::from(self.x0) - d, f64::from(self.x1) + d),
            (f64::from(self.y0) - d, f64::from(self.y1) + d),
        )
    }
}

/// Where a label went: its pixel offset from the point (anchored as in
/// [`super::Annotation::offset`]) and its text box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LabelPlace {
    /// Offset from the point [px].
    pub offset: (i32, i32),
    /// The text box [px].
    pub bbox: PixelBox,
    /// Number of data items the box still covers (0 unless no offset was
    /// free).
    pub hits: usize,
}

/// The geometry of a plot drawn at pixel scale 1 in an area of a given
/// size (pixel coordinates relative to that area).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The ranges drawn (the data ranges plus any legend headroom).
    pub ranges: Rect,
    /// The plot area (inside the axes).
    pub plot_area: PixelBox,
    /// The legend box, if the plot has named series.
    pub legend: Option<PixelBox>,
    /// The corner the legend went to.
    pub legend_corner: Option<LegendPosition>,
    /// Data items the legend box covers (0 unless no corner was free).
    pub legend_hits: usize,
    /// One entry per annotation (`None`: its point is outside the ranges).
    pub labels: Vec<Option<LabelPlace>>,
    /// One entry per horizontal reference line: the x of the label's anchor
    /// on the line and its place (`None`: no label or line not in range).
    pub hline_labels: Vec<Option<(f64, LabelPlace)>>,
}

impl Layout {
    /// The pixel position of a data point.
    pub fn to_pixel(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let ((x0, x1), (y0, y1)) = self.ranges;
        let a = &self.plot_area;
        (
            f64::from(a.x0) + (x - x0) / (x1 - x0) * f64::from(a.x1 - a.x0),
            f64::from(a.y1) - (y - y0) / (y1 - y0) * f64::from(a.y1 - a.y0),
        )
    }
}

/// A pixel segment (from, to) with its half width.
type Segment = ((f64, f64), (f64, f64), f64);

/// What a box must not cover, in pixels.
#[derive(Default)]
struct Obstacles {
    /// Segments with their half width.
    segments: Vec<Segment>,
    /// Discs (centre, radius).
    discs: Vec<((f64, f64), f64)>,
    /// Filled polygons.
    polygons: Vec<Vec<(f64, f64)>>,
    /// Text boxes.
    boxes: Vec<PixelBox>,
}

impl Obstacles {
    /// Number of items `b` covers.
    fn hits(&self, b: &PixelBox) -> usize {
        let seg = self
            .segments
            .iter()
            .filter(|(p, q, w)| clip_segment(*p, *q, b.grown(*w)).is_some())
            .count();
        let disc = self
            .discs
            .iter()
            .filter(|((cx, cy), r)| {
                let dx = (f64::from(b.x0) - cx).max(cx - f64::from(b.x1)).max(0.0);
                let dy = (f64::from(b.y0) - cy).max(cy - f64::from(b.y1)).max(0.0);
                dx.hypot(dy) <= *r
            })
            .count();
        let poly = self
            .polygons
            .iter()
            .filter(|poly| polygon_hits_box(poly, b))
            .count();
        let text = self.boxes.iter().filter(|o| o.intersects(b)).count();
        seg + disc + poly + text
    }
}

/// Whether a polygon and a box share area: an edge crosses the box, or the
/// box lies inside the polygon.
fn polygon_hits_box(poly: &[(f64, f64)], b: &PixelBox) -> bool {
    let r = b.grown(0.0);
    let n = poly.len();
    if (0..n).any(|i| clip_segment(poly[i], poly[(i + 1) % n], r).is_some()) {
        return true;
    }
    let c = (0.5 * f64::from(b.x0 + b.x1), 0.5 * f64::from(b.y0 + b.y1));
    point_in_polygon(c, poly)
}

/// Even-odd rule.
fn point_in_polygon((x, y): (f64, f64), poly: &[(f64, f64)]) -> bool {
    let n = poly.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a.1 > y) != (b.1 > y) && x < a.0 + (y - a.1) / (b.1 - a.1) * (b.0 - a.0) {
            inside = !inside;
        }
    }
    inside
}

/// Clips a polygon to the rectangle (Sutherland–Hodgman; the result may
/// have fewer than three vertices when nothing is visible).
pub fn clip_polygon(poly: &[(f64, f64)], ((x0, x1), (y0, y1)): Rect) -> Vec<(f64, f64)> {
    type Edge = (
        fn((f64, f64), f64) -> bool,
        fn((f64, f64), (f64, f64), f64) -> (f64, f64),
    );
    let at_x =
        |p: (f64, f64), q: (f64, f64), x: f64| (x, p.1 + (q.1 - p.1) * (x - p.0) / (q.0 - p.0));
    let at_y =
        |p: (f64, f64), q: (f64, f64), y: f64| (p.0 + (q.0 - p.0) * (y - p.1) / (q.1 - p.1), y);
    let edges: [(Edge, f64); 4] = [
        ((|p, v| p.0 >= v, at_x), x0),
        ((|p, v| p.0 <= v, at_x), x1),
        ((|p, v| p.1 >= v, at_y), y0),
        ((|p, v| p.1 <= v, at_y), y1),
    ];
    let mut out: Vec<(f64, f64)> = poly.to_vec();
    for ((keep, cut), v) in edges {
        let input = std::mem::take(&mut out);
        let n = input.len();
        for i in 0..n {
            let (p, q) = (input[(i + n - 1) % n], input[i]);
            match (keep(p, v), keep(q, v)) {
                (true, true) => out.push(q),
                (true, false) => out.push(cut(p, q, v)),
                (false, true) => {
                    out.push(cut(p, q, v));
                    out.push(q);
                }
                (false, false) => {}
            }
        }
    }
    out
}

/// Text sizes measured on the probe backend.
struct Measured {
    plot_area: PixelBox,
    legend: Option<(i32, i32)>,
    labels: Vec<(i32, i32)>,
    hline_labels: Vec<(i32, i32)>,
    vline_labels: Vec<(i32, i32)>,
    zoom_labels: Vec<(i32, i32)>,
}

fn measure(plot: &LinePlot, size: (u32, u32), ranges: Rect) -> Result<Measured, HostError> {
    let mut probe = String::new();
    let root = SVGBackend::with_string(&mut probe, size).into_drawing_area();
    let chart = plot.chart(&root, 1, ranges)?;
    let (px, py) = chart.plotting_area().get_pixel_range();
    let plot_area = PixelBox {
        x0: px.start,
        y0: py.start,
        x1: px.end,
        y1: py.end,
    };
    let text = |t: &str, pt: i32| -> Result<(i32, i32), HostError> {
        if t.is_empty() {
            return Ok((0, 0));
        }
        let (w, h) = root
            .estimate_text_size(t, &(FONT_FAMILY, pt).into_font().into())
            .map_err(plot_error)?;
        Ok((w as i32, h as i32))
    };
    let names: Vec<&str> = plot
        .series
        .iter()
        .filter(|s| !s.name.is_empty())
        .map(|s| s.name.as_str())
        .collect();
    let legend = if names.is_empty() {
        None
    } else {
        let mut w = 0;
        for n in &names {
            w = w.max(text(n, LEGEND_FONT)?.0);
        }
        Some((
            2 * LEGEND_PAD + LEGEND_SWATCH + LEGEND_GAP + w,
            2 * LEGEND_PAD + names.len() as i32 * LEGEND_ROW,
        ))
    };
    let many = |v: Vec<&str>| -> Result<Vec<(i32, i32)>, HostError> {
        v.into_iter().map(|t| text(t, LABEL_FONT)).collect()
    };
    Ok(Measured {
        plot_area,
        legend,
        labels: many(plot.annotations.iter().map(|a| a.text.as_str()).collect())?,
        hline_labels: many(plot.hlines.iter().map(|a| a.label.as_str()).collect())?,
        vline_labels: many(plot.vlines.iter().map(|a| a.label.as_str()).collect())?,
        zoom_labels: many(plot.zoom_boxes.iter().map(|a| a.label.as_str()).collect())?,
    })
}

/// The text box of a label of size `(w, h)` at pixel offset `(dx, dy)`
/// from `p` (anchored as [`super::Annotation::offset`] describes).
fn label_box(p: (f64, f64), (dx, dy): (i32, i32), (w, h): (i32, i32)) -> PixelBox {
    let (x, y) = (p.0.round() as i32 + dx, p.1.round() as i32 + dy);
    let (x0, y0) = (
        if dx < 0 { x - w } else { x },
        if dy > 0 { y } else { y - h },
    );
    PixelBox {
        x0,
        y0,
        x1: x0 + w,
        y1: y0 + h,
    }
}

fn obstacles(plot: &LinePlot, lay: &Layout, m: &Measured) -> Obstacles {
    let mut o = Obstacles::default();
    let rect = lay.ranges;
    let ((x0, x1), (y0, y1)) = rect;
    for s in &plot.series {
        match s.style {
            Style::Line | Style::Dashed => {
                let w = 0.5 * f64::from(s.size.max(1)) + 1.0;
                for run in clip_polyline(&s.points, rect) {
                    let px: Vec<(f64, f64)> = run.iter().map(|&p| lay.to_pixel(p)).collect();
                    if px.len() == 1 {
                        o.discs.push((px[0], w));
                    }
                    for pair in px.windows(2) {
                        o.segments.push((pair[0], pair[1], w));
                    }
                }
            }
            Style::Markers => {
                for &p in &s.points {
                    if super::inside(p, rect) {
                        o.discs.push((lay.to_pixel(p), f64::from(s.size) + 1.0));
                    }
                }
            }
            Style::Fill => {
                for poly in s.polygons() {
                    let c = clip_polygon(&poly, rect);
                    if c.len() >= 3 {
                        o.polygons
                            .push(c.into_iter().map(|p| lay.to_pixel(p)).collect());
                    }
                }
            }
        }
    }
    // Reference lines themselves (labels of horizontal ones are placed
    // later, around the legend).
    for l in &plot.hlines {
        if l.value >= y0 && l.value <= y1 {
            o.segments.push((
                lay.to_pixel((x0, l.value)),
                lay.to_pixel((x1, l.value)),
                2.0,
            ));
        }
    }
    for l in &plot.vlines {
        if l.value >= x0 && l.value <= x1 {
            o.segments.push((
                lay.to_pixel((l.value, y0)),
                lay.to_pixel((l.value, y1)),
                2.0,
            ));
        }
    }
    for (l, &sz) in plot.vlines.iter().zip(&m.vline_labels) {
        if sz.0 > 0 && l.value >= x0 && l.value <= x1 {
            o.boxes
                .push(label_box(lay.to_pixel((l.value, y1)), (5, 5), sz));
        }
    }
    for (z, &sz) in plot.zoom_boxes.iter().zip(&m.zoom_labels) {
        let ((a0, a1), (b0, b1)) = z.rect;
        let outline = [(a0, b0), (a1, b0), (a1, b1), (a0, b1), (a0, b0)];
        for run in clip_polyline(&outline, rect) {
            for pair in run.windows(2) {
                o.segments
                    .push((lay.to_pixel(pair[0]), lay.to_pixel(pair[1]), 1.5));
            }
        }
        if sz.0 > 0 {
            o.boxes.push(label_box(lay.to_pixel((a0, b1)), (0, -3), sz));
        }
    }
    o
}

/// Candidate label offsets around a point, nearest first, after `own`.
fn label_offsets(own: (i32, i32)) -> Vec<(i32, i32)> {
    let mut v = vec![own];
    for r in [1, 2, 3, 5, 8] {
        for (sx, sy) in [(1, -1), (-1, -1), (1, 1), (-1, 1)] {
            v.push((sx * (5 + 3 * r), sy * (3 + 5 * (r - 1))));
        }
    }
    v
}

/// Computes the layout of `plot` in an area of `size` pixels.
pub(super) fn compute(plot: &LinePlot, size: (u32, u32)) -> Result<Layout, HostError> {
    let mut ranges = plot.ranges()?;
    let m = measure(plot, size, ranges)?;
    let a = m.plot_area;
    let mut corners = vec![plot.legend];
    for c in [
        LegendPosition::UpperRight,
        LegendPosition::UpperLeft,
        LegendPosition::LowerRight,
        LegendPosition::LowerLeft,
    ] {
        if !corners.contains(&c) {
            corners.push(c);
        }
    }
    let corner_box = |c: LegendPosition, (w, h): (i32, i32)| {
        let x0 = match c {
            LegendPosition::UpperLeft | LegendPosition::LowerLeft => a.x0 + LEGEND_INSET,
            _ => a.x1 - LEGEND_INSET - w,
        };
        let y0 = match c {
            LegendPosition::UpperLeft | LegendPosition::UpperRight => a.y0 + LEGEND_INSET,
            _ => a.y1 - LEGEND_INSET - h,
        };
        PixelBox {
            x0,
            y0,
            x1: x0 + w,
            y1: y0 + h,
        }
    };
    let mut lay = Layout {
        ranges,
        plot_area: a,
        legend: None,
        legend_corner: None,
        legend_hits: 0,
        labels: Vec::new(),
        hline_labels: Vec::new(),
    };
    let mut obs = obstacles(plot, &lay, &m);
    if let Some(size) = m.legend {
        let mut step = 0;
        loop {
            let best = corners
                .iter()
                .map(|&c| (obs.hits(&corner_box(c, size)), c))
                .enumerate()
                .min_by_key(|&(i, (hits, _))| (hits, i))
                .map(|(_, hc)| hc);
            let (hits, corner) = best.unwrap_or((0, plot.legend));
            if hits == 0 || !plot.headroom || step == HEADROOM_STEPS {
                lay.legend = Some(corner_box(corner, size));
                lay.legend_corner = Some(corner);
                lay.legend_hits = hits;
                break;
            }
            step += 1;
            let ((x0, x1), (y0, y1)) = ranges;
            ranges = ((x0, x1), (y0, y1 + HEADROOM_STEP * (y1 - y0)));
            lay.ranges = ranges;
            obs = obstacles(plot, &lay, &m);
        }
    }
    if let Some(b) = lay.legend {
        obs.boxes.push(b);
    }
    // Reference-line labels: at the right end above the line if free, else
    // below it, at the left end, or further along the line.
    let ((x0, x1), (y0, y1)) = lay.ranges;
    for (l, &sz) in plot.hlines.iter().zip(&m.hline_labels) {
        if sz.0 == 0 || !(l.value >= y0 && l.value <= y1) {
            lay.hline_labels.push(None);
            continue;
        }
        let mut best: Option<(f64, LabelPlace)> = None;
        let along = [0.75, 0.5, 0.25].map(|f| x0 + f * (x1 - x0));
        let cands = [(x1, (-6, -4)), (x1, (-6, 4)), (x0, (6, -4)), (x0, (6, 4))]
            .into_iter()
            .chain(along.into_iter().flat_map(|x| [(x, (0, -4)), (x, (0, 4))]));
        for (x, off) in cands {
            let bbox = label_box(lay.to_pixel((x, l.value)), off, sz);
            let mut hits = obs.hits(&bbox);
            if !a.contains_box(&bbox) {
                hits += 1000;
            }
            if best.is_none_or(|b| hits < b.1.hits) {
                best = Some((
                    x,
                    LabelPlace {
                        offset: off,
                        bbox,
                        hits,
                    },
                ));
            }
            if hits == 0 {
                break;
            }
        }
        if let Some(b) = best {
            obs.boxes.push(b.1.bbox);
        }
        lay.hline_labels.push(best);
    }
    for (ann, &sz) in plot.annotations.iter().zip(&m.labels) {
        if !super::inside((ann.x, ann.y), lay.ranges) {
            lay.labels.push(None);
            continue;
        }
        let p = lay.to_pixel((ann.x, ann.y));
        let mut best: Option<LabelPlace> = None;
        for off in label_offsets(ann.offset) {
            let bbox = label_box(p, off, sz);
            let mut hits = obs.hits(&bbox);
            if !a.contains_box(&bbox) {
                hits += 1000;
            }
            if best.is_none_or(|b| hits < b.hits) {
                best = Some(LabelPlace {
                    offset: off,
                    bbox,
                    hits,
                });
            }
            if hits == 0 {
                break;
            }
        }
        if let Some(b) = best {
            obs.boxes.push(b.bbox);
        }
        lay.labels.push(best);
    }
    Ok(lay)
}
