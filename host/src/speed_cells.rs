//! Speed cells of a path's rub indicator: a uniform grid of LP-speed cells
//! ([`CellGrid`]) and per cell the range of the indicator met by a path's
//! steady states ([`CellRanges`]). The envelope's predicted indicator table
//! ([`crate::envelope::spectrum`]) and the UQ run's indicator interval
//! ([`crate::uq::indicator`]) are both built on these cells; the table
//! itself is the envelope's.

/// One steady state of a path: (ω1 \[rad/s\], rub indicator \[-\], kept).
/// `kept` = it counts (e.g. stable); a segment between two kept points
/// counts in every cell it crosses.
pub type IndicatorPoint = (f64, f64, bool);

/// A uniform grid of speed cells over `from..=to`, `cell` rad/s wide (the
/// last one shorter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellGrid {
    /// First edge \[rad/s\].
    pub from: f64,
    /// Last edge \[rad/s\].
    pub to: f64,
    /// Cell width \[rad/s\].
    pub cell: f64,
    /// Number of cells.
    pub n: usize,
}

impl CellGrid {
    /// The grid, checked: a non-empty finite range, a width > 0, at most
    /// [`dualrub_core::envelope::spectrum::MAX_CELLS`] cells.
    pub fn new(from: f64, to: f64, cell: f64) -> Result<CellGrid, String> {
        if !(from.is_finite() && to.is_finite() && to > from) {
            return Err(format!("speed range {from}..{to} is empty"));
        }
        if !(cell.is_finite() && cell > 0.0) {
            return Err(format!("cell width {cell} must be > 0"));
        }
        let n = ((to - from) / cell).ceil().max(1.0) as usize;
        if n > dualrub_core::envelope::spectrum::MAX_CELLS {
            return Err(format!(
                "{n} cells of {cell} rad/s over {from}..{to}: at most {}",
                dualrub_core::envelope::spectrum::MAX_CELLS
            ));
        }
        Ok(CellGrid { from, to, cell, n })
    }

    /// Edge `j` (0 ..= n).
    pub fn edge(&self, j: usize) -> f64 {
        if j >= self.n {
            self.to
        } else {
            self.from + j as f64 * self.cell
        }
    }

    /// All n + 1 edges.
    pub fn edges(&self) -> Vec<f64> {
        (0..=self.n).map(|j| self.edge(j)).collect()
    }
}

/// Per cell the smallest and the largest value met (`+∞`/`−∞` where none).
#[derive(Debug, Clone, PartialEq)]
pub struct CellRanges {
    /// Smallest value per cell.
    pub lo: Vec<f64>,
    /// Largest value per cell.
    pub hi: Vec<f64>,
}

impl CellRanges {
    /// No value in any of `n` cells.
    pub fn empty(n: usize) -> CellRanges {
        CellRanges {
            lo: vec![f64::INFINITY; n],
            hi: vec![f64::NEG_INFINITY; n],
        }
    }

    /// Whether cell `j` holds a value.
    pub fn met(&self, j: usize) -> bool {
        self.lo[j] <= self.hi[j]
    }

    /// The union with `other` (same grid), cell by cell.
    pub fn union(&mut self, other: &CellRanges) {
        for j in 0..self.lo.len() {
            self.lo[j] = self.lo[j].min(other.lo[j]);
            self.hi[j] = self.hi[j].max(other.hi[j]);
        }
    }

    /// Adds the path `points` (path order): cell j takes every kept point
    /// in it and both ends of every kept segment (two consecutive kept
    /// points) that meets it, edges included, so a cell between two path
    /// points is covered conservatively.
    pub fn add_path(&mut self, grid: &CellGrid, points: &[IndicatorPoint]) {
        let mut take = |w0: f64, w1: f64, vals: &[f64]| {
            // Cells j with edge(j) <= w1 and w0 <= edge(j + 1).
            let guess = |w: f64| ((w - grid.from) / grid.cell).floor().max(0.0) as usize;
            let a = guess(w0).saturating_sub(1);
            let b = (guess(w1) + 1).min(grid.n.saturating_sub(1));
            for j in a..=b {
                if j < grid.n && w1 >= grid.edge(j) && w0 <= grid.edge(j + 1) {
                    for &v in vals {
                        self.lo[j] = self.lo[j].min(v);
                        self.hi[j] = self.hi[j].max(v);
                    }
                }
            }
        };
        for &(w, i, kept) in points {
            if kept {
                take(w, w, &[i]);
            }
        }
        for s in points.windows(2) {
            let ((w0, i0, k0), (w1, i1, k1)) = (s[0], s[1]);
            if k0 && k1 {
                take(w0.min(w1), w0.max(w1), &[i0, i1]);
            }
        }
    }
}
