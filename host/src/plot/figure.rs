//! A figure of several plots: the main plot on top at its own size, and
//! below it a grid of panels (for example zooms of details too small to
//! see at full scale), `columns` per row, each `panel_height` pixels high.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{encode_png, plot_error, register_bundled_font, render_rgb, Layout, LinePlot};
use crate::error::HostError;
use crate::output::write_atomic;

/// A main plot with a grid of panels below it.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The plot on top; its `size` is its part of the figure.
    pub main: LinePlot,
    /// Panels below, row by row (their `size` is ignored).
    pub panels: Vec<LinePlot>,
    /// Panels per row (≥ 1).
    pub columns: usize,
    /// Height of a panel row \[px\].
    pub panel_height: u32,
}

impl Figure {
    /// A figure of `main` alone (panels are added to `panels`).
    pub fn new(main: LinePlot) -> Self {
        Figure {
            main,
            panels: Vec::new(),
            columns: 2,
            panel_height: 460,
        }
    }

    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.columns.max(1))
    }

    fn columns_used(&self) -> usize {
        self.columns.max(1).min(self.panels.len().max(1))
    }

    /// Figure size in pixels.
    pub fn size(&self) -> (u32, u32) {
        let (w, h) = self.main.size;
        (w, h + self.rows() as u32 * self.panel_height)
    }

    /// The areas (top-left corner and size, scale 1) of the main plot and
    /// of every panel.
    pub fn areas(&self) -> Vec<((i32, i32), (u32, u32))> {
        let (w, h) = self.main.size;
        let cols = self.columns_used() as u32;
        let mut v = vec![((0, 0), (w, h))];
        let pw = w / cols;
        for i in 0..self.panels.len() as u32 {
            let (r, c) = (i / cols, i % cols);
            v.push((
                ((c * pw) as i32, (h + r * self.panel_height) as i32),
                (pw, self.panel_height),
            ));
        }
        v
    }

    /// The layout of the main plot and of every panel (scale 1, in each
    /// plot's own area).
    pub fn layouts(&self) -> Result<Vec<Layout>, HostError> {
        let areas = self.areas();
        std::iter::once(&self.main)
            .chain(&self.panels)
            .zip(&areas)
            .map(|(p, (_, size))| p.layout_in(*size))
            .collect()
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        s: u32,
        layouts: &[Layout],
    ) -> Result<(), HostError> {
        root.fill(&WHITE).map_err(plot_error)?;
        let areas = self.areas();
        for ((i, p), lay) in std::iter::once(&self.main)
            .chain(&self.panels)
            .enumerate()
            .zip(layouts)
        {
            let ((x, y), (aw, ah)) = areas[i];
            let area = root
                .clone()
                .shrink((x * s as i32, y * s as i32), (aw * s, ah * s));
            p.draw(&area, s, lay)?;
        }
        Ok(())
    }

    /// The figure as an SVG document.
    pub fn svg_string(&self) -> Result<String, HostError> {
        register_bundled_font()?;
        let layouts = self.layouts()?;
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, self.size()).into_drawing_area();
            self.draw(&root, 1, &layouts)?;
            root.present().map_err(plot_error)?;
        }
        Ok(text)
    }

    /// The figure as a PNG image (8-bit RGB, anti-aliased).
    pub fn png_bytes(&self) -> Result<Vec<u8>, HostError> {
        let layouts = self.layouts()?;
        let size = self.size();
        let rgb = render_rgb(size, |root, s| self.draw(root, s, &layouts))?;
        encode_png(size, &rgb)
    }

    /// Renders to SVG and writes `path` atomically.
    pub fn render_svg(&self, path: &Path) -> Result<(), HostError> {
        write_atomic(path, self.svg_string()?.as_bytes())
    }

    /// Renders to PNG and writes `path` atomically.
    pub fn render_png(&self, path: &Path) -> Result<(), HostError> {
        write_atomic(path, &self.png_bytes()?)
    }
}
