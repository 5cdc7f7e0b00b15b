//! Drawing a [`LinePlot`] on a plotters area at a pixel scale, and the
//! supersampled bitmap and PNG encoding shared with [`super::Figure`].

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::RGBColor;

use super::{
    clip_polyline, inside, layout, plot_error, register_bundled_font, tick_label, Layout, LinePlot,
    Rect, Style, FONT_FAMILY, SUPERSAMPLE,
};
use crate::error::HostError;

impl LinePlot {
    /// The chart (caption, label areas) on `area` at pixel scale `s`.
    pub(super) fn chart<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
        s: u32,
        ((x0, x1), (y0, y1)): Rect,
    ) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, HostError> {
        let s = s as i32;
        ChartBuilder::on(area)
            .caption(&self.title, (FONT_FAMILY, self.title_size as i32 * s))
            .margin(18 * s)
            .x_label_area_size(50 * s)
            .y_label_area_size(80 * s)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_error)
    }

    /// Draws the plot on `root` (already filled white) at pixel scale `s`
    /// (1 for SVG, [`SUPERSAMPLE`] for PNG) with the layout `lay`
    /// computed at scale 1.
    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: u32,
        lay: &Layout,
    ) -> Result<(), HostError> {
        let rect = lay.ranges;
        let ((x0, x1), (y0, y1)) = rect;
        let si = s as i32;
        let mut chart = self.chart(root, s, rect)?;
        let xfmt = |v: &f64| tick_label(*v, x1 - x0);
        let yfmt = |v: &f64| tick_label(*v, y1 - y0);
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .label_style((FONT_FAMILY, 15 * si))
            .axis_desc_style((FONT_FAMILY, 17 * si))
            .light_line_style(RGBColor(235, 235, 235).stroke_width(s))
            .bold_line_style(RGBColor(205, 205, 205).stroke_width(s))
            .axis_style(BLACK.stroke_width(s))
            .set_all_tick_mark_size(5 * si)
            .draw()
            .map_err(plot_error)?;

        let label_font = (FONT_FAMILY, 14 * si).into_font();
        // Fills first (under everything), then reference lines, then the
        // other series in order.
        for ser in self.series.iter().filter(|x| x.style == Style::Fill) {
            let c = ser.color.to_plotters();
            for poly in ser.polygons() {
                let clipped = layout::clip_polygon(&poly, rect);
                if clipped.len() >= 3 {
                    chart
                        .draw_series(std::iter::once(Polygon::new(clipped, c.filled())))
                        .map_err(plot_error)?;
                }
            }
        }
        for l in &self.hlines {
            if !(l.value.is_finite() && l.value >= y0 && l.value <= y1) {
                continue;
            }
            let c = l.color.to_plotters();
            chart
                .draw_series(DashedLineSeries::new(
                    [(x0, l.value), (x1, l.value)],
                    10 * s,
                    6 * s,
                    c.stroke_width(2 * s),
                ))
                .map_err(plot_error)?;
        }
        for (l, place) in self.hlines.iter().zip(&lay.hline_labels) {
            if let Some((anchor_x, place)) = place {
                let (dx, dy) = place.offset;
                let h = if dx < 0 { HPos::Right } else { HPos::Left };
                let v = if dy > 0 { VPos::Top } else { VPos::Bottom };
                let style = label_font.color(&l.color.to_plotters()).pos(Pos::new(h, v));
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((*anchor_x, l.value))
                            + Text::new(l.label.clone(), (dx * si, dy * si), style),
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
                    10 * s,
                    6 * s,
                    c.stroke_width(2 * s),
                ))
                .map_err(plot_error)?;
            if !l.label.is_empty() {
                let style = label_font.color(&c).pos(Pos::new(HPos::Left, VPos::Top));
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((l.value, y1))
                            + Text::new(l.label.clone(), (5 * si, 5 * si), style),
                    ))
                    .map_err(plot_error)?;
            }
        }
        for z in &self.zoom_boxes {
            let c = z.color.to_plotters();
            let ((a0, a1), (b0, b1)) = z.rect;
            let outline = vec![(a0, b0), (a1, b0), (a1, b1), (a0, b1), (a0, b0)];
            for run in clip_polyline(&outline, rect) {
                chart
                    .draw_series(LineSeries::new(run, c.stroke_width(s)))
                    .map_err(plot_error)?;
            }
            if !z.label.is_empty() && inside((a0, b1), rect) {
                let style = label_font.color(&c).pos(Pos::new(HPos::Left, VPos::Bottom));
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((a0, b1))
                            + Text::new(z.label.clone(), (0, -3 * si), style),
                    ))
                    .map_err(plot_error)?;
            }
        }

        for ser in &self.series {
            let c = ser.color.to_plotters();
            let size = ser.size.max(1) * s;
            let line_style = c.stroke_width(size);
            match ser.style {
                Style::Fill => {}
                Style::Line | Style::Dashed => {
                    for run in clip_polyline(&ser.points, rect) {
                        if ser.style == Style::Dashed {
                            chart.draw_series(DashedLineSeries::new(run, 9 * s, 6 * s, line_style))
                        } else {
                            chart.draw_series(LineSeries::new(run, line_style))
                        }
                        .map_err(plot_error)?;
                    }
                }
                Style::Markers => {
                    chart
                        .draw_series(
                            ser.points
                                .iter()
                                .copied()
                                .filter(|&p| inside(p, rect))
                                .map(|p| Circle::new(p, size, c.filled())),
                        )
                        .map_err(plot_error)?;
                }
            }
        }

        // Annotations and the legend, at the layout's (scale-1) positions.
        for (a, place) in self.annotations.iter().zip(&lay.labels) {
            let Some(place) = place else { continue };
            let (dx, dy) = place.offset;
            let h = if dx < 0 { HPos::Right } else { HPos::Left };
            let v = if dy > 0 { VPos::Top } else { VPos::Bottom };
            let style = label_font.color(&a.color.to_plotters()).pos(Pos::new(h, v));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((a.x, a.y))
                        + Text::new(a.text.clone(), (dx * si, dy * si), style),
                ))
                .map_err(plot_error)?;
        }
        if let Some(lb) = &lay.legend {
            // Scale-1 pixel positions → this area at scale s, relative to
            // the plot area's top-left corner.
            let (px, py) = chart.plotting_area().get_pixel_range();
            let (bx, by) = root.get_base_pixel();
            let (ox, oy) = (px.start - bx, py.start - by);
            let (ux, uy) = (lay.plot_area.x0, lay.plot_area.y0);
            let map = |x: i32, y: i32| (ox + (x - ux) * si, oy + (y - uy) * si);
            let (a, b) = (map(lb.x0, lb.y0), map(lb.x1, lb.y1));
            root.draw(&Rectangle::new([a, b], WHITE.filled()))
                .map_err(plot_error)?;
            root.draw(&Rectangle::new(
                [a, b],
                RGBColor(150, 150, 150).stroke_width(s),
            ))
            .map_err(plot_error)?;
            let font = (FONT_FAMILY, layout::LEGEND_FONT * si).into_font();
            for (i, ser) in self
                .series
                .iter()
                .filter(|x| !x.name.is_empty())
                .enumerate()
            {
                let (ex, ey) = map(
                    lb.x0 + layout::LEGEND_PAD,
                    lb.y0
                        + layout::LEGEND_PAD
                        + i as i32 * layout::LEGEND_ROW
                        + layout::LEGEND_ROW / 2,
                );
                let c = ser.color.to_plotters();
                let w = layout::LEGEND_SWATCH * si;
                let size = ser.size.max(1) * s;
                match ser.style {
                    Style::Line => root.draw(&PathElement::new(
                        vec![(ex, ey), (ex + w, ey)],
                        c.stroke_width(size),
                    )),
                    Style::Dashed => root
                        .draw(&PathElement::new(
                            vec![(ex, ey), (ex + w * 3 / 8, ey)],
                            c.stroke_width(size),
                        ))
                        .and_then(|_| {
                            root.draw(&PathElement::new(
                                vec![(ex + w * 5 / 8, ey), (ex + w, ey)],
                                c.stroke_width(size),
                            ))
                        }),
                    Style::Markers => root.draw(&Circle::new((ex + w / 2, ey), size, c.filled())),
                    Style::Fill => root.draw(&Rectangle::new(
                        [(ex, ey - 6 * si), (ex + w, ey + 6 * si)],
                        c.filled(),
                    )),
                }
                .map_err(plot_error)?;
                root.draw(&Text::new(
                    ser.name.clone(),
                    (ex + w + layout::LEGEND_GAP * si, ey),
                    font.color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .map_err(plot_error)?;
            }
        }
        Ok(())
    }
}

/// Draws with `draw(area, SUPERSAMPLE)` on a white bitmap of
/// `SUPERSAMPLE × size` and averages it down to `size` (8-bit RGB).
pub(crate) fn render_rgb(
    size: (u32, u32),
    draw: impl Fn(&DrawingArea<BitMapBackend, Shift>, u32) -> Result<(), HostError>,
) -> Result<Vec<u8>, HostError> {
    register_bundled_font()?;
    let (w, h) = size;
    if w == 0 || h == 0 || w > 20_000 || h > 20_000 {
        return Err(HostError::Plot(format!(
            "invalid image size {w}×{h} (1..=20000 pixels per side)"
        )));
    }
    let k = SUPERSAMPLE as usize;
    let (bw, bh) = (w as usize * k, h as usize * k);
    let mut big = vec![255u8; bw * bh * 3];
    {
        let root = BitMapBackend::with_buffer(&mut big, (bw as u32, bh as u32)).into_drawing_area();
        draw(&root, SUPERSAMPLE)?;
        root.present().map_err(plot_error)?;
    }
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    for y in 0..h as usize {
        for x in 0..w as usize {
            let mut acc = [0u32; 3];
            for yy in 0..k {
                let row = (y * k + yy) * bw;
                for xx in 0..k {
                    let i = 3 * (row + x * k + xx);
                    for c in 0..3 {
                        acc[c] += u32::from(big[i + c]);
                    }
                }
            }
            let n = (k * k) as u32;
            let o = 3 * (y * w as usize + x);
            for c in 0..3 {
                rgb[o + c] = ((acc[c] + n / 2) / n) as u8;
            }
        }
    }
    Ok(rgb)
}

/// PNG encoding of an 8-bit RGB buffer.
pub(crate) fn encode_png((w, h): (u32, u32), rgb: &[u8]) -> Result<Vec<u8>, HostError> {
    let mut png_data = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_data, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc
            .write_header()
            .map_err(|e| HostError::Plot(format!("PNG encoding: {e}")))?;
        writer
            .write_image_data(rgb)
            .map_err(|e| HostError::Plot(format!("PNG encoding: {e}")))?;
        writer
            .finish()
            .map_err(|e| HostError::Plot(format!("PNG encoding: {e}")))?;
    }
    Ok(png_data)
}
