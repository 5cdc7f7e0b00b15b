//! The predicted rub-indicator table of an envelope (format v2) from a
//! response path: per speed cell the range of the indicator of the
//! harmonic-balance steady states in it ([`crate::uq::indicator`], the
//! core's definition, so that it is the quantity `measure` finds), widened
//! by a margin; and the table of any per-cell intervals
//! ([`table_of_cells`]), which also turns the UQ run's indicator interval
//! ([`crate::uq::indicator::IndicatorBounds`]) into an envelope table. The
//! cells themselves are [`crate::speed_cells`].

use super::IndicatorTable;
pub use crate::speed_cells::{CellGrid, CellRanges, IndicatorPoint};

/// The envelope table of per-cell intervals `lo`, `hi` between `edges`
/// (one more than cells; a cell with `lo > hi`, i.e. no value, gets
/// [0, 0]); neighbouring cells with equal intervals are merged (e.g. the
/// contact-free stretches, where the indicator is 0).
pub fn table_of_cells(edges: &[f64], lo: &[f64], hi: &[f64], threshold: f64) -> IndicatorTable {
    let n = lo.len().min(hi.len()).min(edges.len().saturating_sub(1));
    let mut t = IndicatorTable {
        threshold,
        edges: edges.first().copied().into_iter().collect(),
        lo: Vec::new(),
        hi: Vec::new(),
    };
    for j in 0..n {
        let (l, h) = if lo[j] <= hi[j] {
            (lo[j], hi[j])
        } else {
            (0.0, 0.0)
        };
        if t.lo.last() == Some(&l) && t.hi.last() == Some(&h) {
            if let Some(e) = t.edges.last_mut() {
                *e = edges[j + 1];
            }
        } else {
            t.lo.push(l);
            t.hi.push(h);
            t.edges.push(edges[j + 1]);
        }
    }
    t
}

/// The table over `from..=to` in cells of `cell` rad/s (the last one
/// shorter) from the path `points` (path order): cell j holds the smallest
/// and the largest indicator of every kept point in it and of both ends of
/// every kept segment that meets it ([`CellRanges::add_path`]), then
/// widened by the relative amplitude margin m:
/// [I_lo·((1 − m)/(1 + m))², I_hi·((1 + m)/(1 − m))²] — the indicator is
/// a ratio of squared amplitudes, each allowed ±m. A cell no kept point or
/// segment meets gets [0, 0]. Neighbouring cells with equal intervals are
/// merged ([`table_of_cells`]).
pub fn indicator_table(
    points: &[IndicatorPoint],
    from: f64,
    to: f64,
    cell: f64,
    margin: f64,
    threshold: f64,
) -> Result<IndicatorTable, String> {
    let grid = CellGrid::new(from, to, cell)?;
    if !(margin.is_finite() && (0.0..1.0).contains(&margin)) {
        return Err(format!("margin {margin} must be in [0, 1)"));
    }
    let mut r = CellRanges::empty(grid.n);
    r.add_path(&grid, points);
    let widen = ((1.0 + margin) / (1.0 - margin)).powi(2);
    let lo: Vec<f64> = r.lo.iter().map(|v| v / widen).collect();
    let hi: Vec<f64> = r.hi.iter().map(|v| v * widen).collect();
    Ok(table_of_cells(&grid.edges(), &lo, &hi, threshold))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_cover_the_path_and_merge() {
        // A path 0..100 rad/s: indicator 0 up to 40, then rising linearly
        // to 1e-3 at 100; an unkept point in the middle does not count.
        let pts: Vec<IndicatorPoint> = (0..=20)
            .map(|k| {
                let w = 5.0 * k as f64;
                let i = if w <= 40.0 {
                    0.0
                } else {
                    1e-3 * (w - 40.0) / 60.0
                };
                (w, i, k != 15)
            })
            .collect();
        let t = indicator_table(&pts, 0.0, 100.0, 10.0, 0.05, 3e-7).unwrap();
        // 0..30 merged into one zero cell (the cell 30..40 touches the
        // segment 40..45 at its edge, so it holds I(45) > 0: conservative),
        // then one cell per 10 rad/s.
        assert_eq!(t.edges[0], 0.0);
        assert_eq!(t.edges[1], 30.0);
        assert_eq!(*t.edges.last().unwrap(), 100.0);
        assert_eq!(t.lo.len(), t.edges.len() - 1);
        assert_eq!((t.lo[0], t.hi[0]), (0.0, 0.0));
        let widen = (1.05f64 / 0.95).powi(2);
        // Every kept path value lies in its cell (the margin aside).
        for &(w, i, kept) in &pts {
            if !kept {
                continue;
            }
            let j = t.edges.partition_point(|&e| e <= w).clamp(1, t.lo.len()) - 1;
            assert!(t.lo[j] <= i && i <= t.hi[j], "{w}: {i} not in cell {j}");
        }
        // The cell 70..80 (unkept point 75 and its two segments dropped)
        // holds the ends of the segments touching its edges: 65..70 and
        // 80..85, so [I(65), I(85)] widened by the margin.
        let j = t.edges.iter().position(|&e| e == 70.0).unwrap();
        assert!((t.hi[j] - 1e-3 * 45.0 / 60.0 * widen).abs() < 1e-15);
        assert!((t.lo[j] - 1e-3 * 25.0 / 60.0 / widen).abs() < 1e-15);
        assert!(indicator_table(&pts, 0.0, 100.0, 0.0, 0.05, 3e-7).is_err());
    }

    /// Equal neighbouring cells merge into one row of the table, exact
    /// values kept, and the table's edges run from the first to the last.
    #[test]
    fn table_of_cells_merges_equal_neighbours() {
        let edges = [0.0, 5.0, 10.0, 15.0, 20.0, 22.0];
        let lo = [0.0, 0.0, 1e-4 / 3.0, 0.0, 0.0];
        let hi = [0.0, 0.0, 0.1 / 7.0, 2e-5, 2e-5];
        let t = table_of_cells(&edges, &lo, &hi, 3e-7);
        assert_eq!(t.edges, vec![0.0, 10.0, 15.0, 22.0]);
        assert_eq!(t.lo, vec![0.0, 1e-4 / 3.0, 0.0]);
        assert_eq!(t.hi, vec![0.0, 0.1 / 7.0, 2e-5]);
        assert_eq!(t.threshold, 3e-7);
    }
}
