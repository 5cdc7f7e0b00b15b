//! The rub indicator of a harmonic-balance steady state, from its
//! coefficients: the core's definition
//! ([`dualrub_core::measure::indicator`]), so that the predicted indicator
//! (here) and the measured one (`measure` on probe signals, host or
//! firmware) are the same quantity — HP combination-tone energy over HP
//! fundamental energy, with x_h and y_h taken from the condensed vector
//! (the condensed DOFs *are* x_h, y_h).
//!
//! ## The predicted interval of a UQ run ([`bounds`])
//!
//! Every real sweep a `uq` run performs carries its indicator path
//! ([`path`]: the indicator at every path point, the located folds
//! inserted, each point kept or not by the sample's unstable stretches).
//! The interval is built from the sweeps the run makes itself in every
//! mode — the nominal and the verification set (all 2^n box corners and
//! the interior Halton points, [`super::verify`]) — so that a run whose
//! collocation sweeps were computed elsewhere ([`super::run_uq_with`], the
//! Dask `uq_with`) gives the same interval as the CLI. Over the same
//! solutions as the amplitude bounds (stable ones by default, all with
//! `--include-unstable`: `bounds_over`), per speed cell of [`CELL`] rad/s:
//!
//! 1. the **sampled hull**: the smallest and largest indicator of every
//!    kept path point in the cell and of both ends of every kept segment
//!    meeting it, over all those sweeps
//!    ([`crate::speed_cells::CellRanges`]);
//! 2. the **verified gap**: the same hull over the nominal and the corners
//!    alone (exact for an indicator monotone in each parameter), against
//!    each interior verification sweep: per cell how far its range lies
//!    outside that hull (indicator units);
//! 3. the **interval**: the sampled hull, widened on each contact run
//!    (maximal run of cells where some sweep rubs) and one cell either side
//!    by the largest verified gap of that run: [max(0, I_lo − G), I_hi + G].
//!
//! No surrogate is fitted to the indicator: the interval rests on the
//! sweeps themselves, and the widening is what the interior sweeps showed
//! the corners' hull misses.

use dualrub_core::layout::{cond_index, cos_coef, sin_coef, Dims, Nh5};
use dualrub_core::measure::indicator::rub_indicator;

use serde::{Deserialize, Serialize};

use super::stable::{PathPoint, Stretch};
use super::{Nominal, SampleResult};
use crate::continuation::Branch;
use crate::measure::ProbeCoefficients;
use crate::speed_cells::{CellGrid, CellRanges, IndicatorPoint};

/// Width of the speed cells of a UQ run's indicator interval \[rad/s\]
/// (as `envelope export --from-sweep`'s table).
pub const CELL: f64 = 5.0;

/// The name of the file a `uq` run writes the interval to.
pub const FILE: &str = "indicator.csv";

/// The indicator of a steady state given by its condensed coefficients
/// `u` (x_h, y_h in `cond_index` layout, e.g. `BranchPoint::u`); missing
/// entries count as 0.
pub fn of_condensed(u: &[f64]) -> f64 {
    let at = |coef: usize, c: usize| u.get(cond_index(coef, c)).copied().unwrap_or(0.0);
    rub_indicator(<Nh5 as Dims>::SET, |j| {
        if j == 0 {
            [at(0, 0), 0.0, at(0, 1), 0.0]
        } else {
            let (a, b) = (cos_coef(j), sin_coef(j));
            [at(a, 0), at(b, 0), at(a, 1), at(b, 1)]
        }
    })
}

/// The indicator of probe-DOF coefficients (x_h, y_h channels).
pub fn of_probe_coefficients(c: &ProbeCoefficients) -> f64 {
    rub_indicator(<Nh5 as Dims>::SET, |j| {
        if j == 0 {
            [c[2][0], 0.0, c[3][0], 0.0]
        } else {
            let (a, b) = (cos_coef(j), sin_coef(j));
            [c[2][a], c[2][b], c[3][a], c[3][b]]
        }
    })
}

/// The indicator path of a sweep (path order): (ω1, indicator, kept) at
/// every path point and at every located fold (inserted by arc length,
/// the indicator interpolated linearly in arc length between the two path
/// points around it). A point strictly inside one of the `unstable`
/// stretches (by arc length; [`super::stable::unstable_stretches`]) is not
/// kept; fold points and stretch ends are (they bound the stable part).
/// Without `unstable` every point is kept.
pub fn path(branch: &Branch, unstable: Option<&[Stretch]>) -> Vec<IndicatorPoint> {
    let pts = &branch.points;
    // (arc length, ω1, indicator)
    let mut all: Vec<(f64, f64, f64)> = pts
        .iter()
        .map(|p| (p.arc_length, p.omega1, of_condensed(&p.u)))
        .collect();
    for f in &branch.folds {
        let i = pts.partition_point(|p| p.arc_length <= f.arc_length);
        if i == 0 || i >= pts.len() {
            continue;
        }
        let (a, b) = (&all[i - 1], &all[i]);
        let t = if b.0 > a.0 {
            (f.arc_length - a.0) / (b.0 - a.0)
        } else {
            0.0
        };
        all.push((f.arc_length, f.omega1, a.2 + t * (b.2 - a.2)));
    }
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    // The arc length of a stretch end: the fold or path point it is (the
    // stretch copies their (ω1, r_l, r_h)); the nearest one otherwise.
    let arc_of = |q: PathPoint| -> f64 {
        let d = |w: f64, rl: f64, rh: f64| {
            (w - q.0).abs() + 5e5 * ((rl - q.1).abs() + (rh - q.2).abs())
        };
        let folds = branch
            .folds
            .iter()
            .map(|f| (d(f.omega1, f.r_l, f.r_h), f.arc_length));
        let points = pts
            .iter()
            .map(|p| (d(p.omega1, p.r_l, p.r_h), p.arc_length));
        folds
            .chain(points)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map_or(f64::NAN, |x| x.1)
    };
    let cuts: Vec<(f64, f64)> = unstable
        .unwrap_or(&[])
        .iter()
        .map(|s| {
            let (a, b) = (arc_of(s.from), arc_of(s.to));
            (a.min(b), a.max(b))
        })
        .collect();
    all.iter()
        .map(|&(s, w, i)| (w, i, !cuts.iter().any(|&(a, b)| s > a && s < b)))
        .collect()
}

/// The predicted rub-indicator interval of a UQ run per speed cell (module
/// docs), the content of `indicator.csv`. Cells with no kept solution hold
/// [0, 0].
#[derive(Debug, Clone, PartialEq)]
pub struct IndicatorBounds {
    /// The speed cells.
    pub grid: CellGrid,
    /// `"stable"` or `"all"`: as the amplitude bounds (`bounds_over`).
    pub over: &'static str,
    /// The interval: smallest predicted indicator per cell \[-\].
    pub lo: Vec<f64>,
    /// Largest predicted indicator per cell \[-\].
    pub hi: Vec<f64>,
    /// The sampled hull before widening (lower side).
    pub sampled_lo: Vec<f64>,
    /// The sampled hull before widening (upper side).
    pub sampled_hi: Vec<f64>,
    /// The nominal sweep's own range (lower side).
    pub nominal_lo: Vec<f64>,
    /// The nominal sweep's own range (upper side).
    pub nominal_hi: Vec<f64>,
    /// The widening G applied per cell (the largest verified gap of its
    /// contact run; 0 elsewhere).
    pub guard: Vec<f64>,
    /// Sweeps in the hull (the nominal + the verification set).
    pub paths: usize,
    /// Of which verification sweeps (corners and interior points).
    pub verification_paths: usize,
}

/// The `indicator` object of `uq.json` (keys: add, never rename).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IndicatorDoc {
    /// The file in the output directory (`indicator.csv`).
    pub file: String,
    /// `"stable"` or `"all"`, as `bounds_over`.
    pub over: String,
    /// Cell width \[rad/s\].
    pub cell_width: f64,
    /// Number of cells (rows of the file).
    pub cells: usize,
    /// Sweeps in the hull (the nominal + the verification set).
    pub paths: usize,
    /// Of which verification sweeps (0: the nominal's range alone, no
    /// widening).
    pub verification_paths: usize,
    /// Largest predicted indicator.
    pub max_hi: f64,
    /// Largest verified gap (the widening G of the widest run) \[-\].
    pub verified_gap_max: f64,
    /// How the interval is built, in words.
    pub rule: String,
}

/// The rule of [`bounds`] in words (`uq.json` `indicator.rule`).
pub const RULE: &str = "per 5 rad/s cell: hull of the kept (stable unless --include-unstable) steady states of the nominal and verification sweeps (box corners and interior points), widened on each contact run (and one cell either side) by the largest amount an interior verification sweep lies outside the hull of the nominal and the corners in that run";

/// The predicted interval over the nominal sweep `nom` and the
/// verification samples `verification`, whose first `corners` are the box
/// corners and the rest interior points (module docs); over the kept
/// (stable) solutions when `over_stable`, else over all. `None` when a
/// sample carries no indicator path (e.g. decoded from a checkpoint) or
/// the nominal sweep has no speed range.
pub fn bounds(
    nom: &Nominal,
    verification: &[SampleResult],
    corners: usize,
    over_stable: bool,
) -> Option<IndicatorBounds> {
    let pts = &nom.branch.points;
    let grid = CellGrid::new(pts.first()?.omega1, pts.last()?.omega1, CELL).ok()?;
    if verification.iter().any(|s| s.indicator.is_empty()) {
        return None;
    }
    let corners = corners.min(verification.len());
    let (corner_set, interior) = verification.split_at(corners);
    let ranges = |p: &[IndicatorPoint]| {
        let mut r = CellRanges::empty(grid.n);
        if over_stable {
            r.add_path(&grid, p);
        } else {
            let all: Vec<IndicatorPoint> = p.iter().map(|&(w, i, _)| (w, i, true)).collect();
            r.add_path(&grid, &all);
        }
        r
    };
    let nominal = ranges(&path(
        &nom.branch,
        if over_stable {
            nom.unstable.as_deref()
        } else {
            None
        },
    ));
    // The hull the interior points check: the nominal and the corners.
    let mut col = nominal.clone();
    for s in corner_set {
        col.union(&ranges(&s.indicator));
    }
    let mut hull = col.clone();
    let mut gap = vec![0.0f64; grid.n];
    for s in interior {
        let v = ranges(&s.indicator);
        for j in 0..grid.n {
            if !v.met(j) {
                continue;
            }
            let g = if col.met(j) {
                (v.hi[j] - col.hi[j]).max(col.lo[j] - v.lo[j]).max(0.0)
            } else {
                v.hi[j]
            };
            gap[j] = gap[j].max(g);
        }
        hull.union(&v);
    }
    // Contact runs: cells where some kept solution has an indicator > 0.
    let rubs = |j: usize| hull.met(j) && hull.hi[j] > 0.0;
    let mut guard = vec![0.0f64; grid.n];
    let mut j = 0;
    while j < grid.n {
        if !rubs(j) {
            j += 1;
            continue;
        }
        let j0 = j;
        while j < grid.n && rubs(j) {
            j += 1;
        }
        let g = gap[j0..j].iter().copied().fold(0.0, f64::max);
        for c in guard
            .iter_mut()
            .take((j + 1).min(grid.n))
            .skip(j0.saturating_sub(1))
        {
            *c = c.max(g);
        }
    }
    let fin = |v: f64| if v.is_finite() { v } else { 0.0 };
    let (mut lo, mut hi) = (Vec::with_capacity(grid.n), Vec::with_capacity(grid.n));
    for j in 0..grid.n {
        let (l, h) = if hull.met(j) {
            (hull.lo[j], hull.hi[j])
        } else {
            (0.0, 0.0)
        };
        lo.push((l - guard[j]).max(0.0));
        hi.push(h + guard[j]);
    }
    let pick = |r: &CellRanges, lo: bool| -> Vec<f64> {
        (0..grid.n)
            .map(|j| match (r.met(j), lo) {
                (false, _) => 0.0,
                (true, true) => fin(r.lo[j]),
                (true, false) => fin(r.hi[j]),
            })
            .collect()
    };
    Some(IndicatorBounds {
        grid,
        over: if over_stable { "stable" } else { "all" },
        lo,
        hi,
        sampled_lo: pick(&hull, true),
        sampled_hi: pick(&hull, false),
        nominal_lo: pick(&nominal, true),
        nominal_hi: pick(&nominal, false),
        guard,
        paths: 1 + verification.len(),
        verification_paths: verification.len(),
    })
}

/// The header of `indicator.csv` (a public interface: add, never rename).
pub const CSV_HEADER: &str = "omega_from,omega_to,indicator_lo,indicator_hi,sampled_lo,sampled_hi,nominal_lo,nominal_hi,guard";

impl IndicatorBounds {
    /// The `indicator.csv` text: one row per cell, speeds in rad/s,
    /// indicators dimensionless, every value in the shortest form that
    /// reads back exactly.
    pub fn csv(&self) -> String {
        let mut s = format!("{CSV_HEADER}\n");
        for j in 0..self.grid.n {
            s.push_str(&format!(
                "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
                self.grid.edge(j),
                self.grid.edge(j + 1),
                self.lo[j],
                self.hi[j],
                self.sampled_lo[j],
                self.sampled_hi[j],
                self.nominal_lo[j],
                self.nominal_hi[j],
                self.guard[j]
            ));
        }
        s
    }

    /// The `uq.json` summary.
    pub fn doc(&self) -> IndicatorDoc {
        IndicatorDoc {
            file: FILE.to_string(),
            over: self.over.to_string(),
            cell_width: self.grid.cell,
            cells: self.grid.n,
            paths: self.paths,
            verification_paths: self.verification_paths,
            max_hi: self.hi.iter().copied().fold(0.0, f64::max),
            verified_gap_max: self.guard.iter().copied().fold(0.0, f64::max),
            rule: RULE.to_string(),
        }
    }

    /// One line for the `uq` report.
    pub fn summary(&self) -> String {
        let d = self.doc();
        format!(
            "rub indicator: predicted interval over {} solutions of {} sweeps ({} verification) in {} cells of {} rad/s ({FILE}): largest {:.3e}, widened by up to {:.3e}",
            self.over, d.paths, d.verification_paths, d.cells, d.cell_width, d.max_hi, d.verified_gap_max
        )
    }
}

/// The cells read from `indicator.csv` ([`read_csv`]): edges, lower and
/// upper indicator per cell.
pub type CsvCells = (Vec<f64>, Vec<f64>, Vec<f64>);

/// One row of `indicator.csv` as the envelope reads it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
struct CsvRow {
    omega_from: f64,
    omega_to: f64,
    indicator_lo: f64,
    indicator_hi: f64,
}

/// The cells of an `indicator.csv` text (columns by header name:
/// `omega_from, omega_to, indicator_lo, indicator_hi`; the cells must be
/// contiguous): the n + 1 edges, then per cell the lower and the upper
/// indicator. The envelope makes its table of them
/// ([`crate::envelope::spectrum::table_of_cells`]).
pub fn read_csv(text: &str) -> Result<CsvCells, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let (mut edges, mut lo, mut hi) = (Vec::new(), Vec::new(), Vec::new());
    for (i, row) in reader.deserialize::<CsvRow>().enumerate() {
        let line = i + 2;
        let r = row.map_err(|e| format!("{FILE} line {line}: {e}"))?;
        match edges.last() {
            None => edges.push(r.omega_from),
            Some(&e) if e == r.omega_from => {}
            Some(&e) => {
                return Err(format!(
                    "{FILE} line {line}: omega_from = {} does not continue the previous cell (omega_to = {e})",
                    r.omega_from
                ))
            }
        }
        edges.push(r.omega_to);
        lo.push(r.indicator_lo);
        hi.push(r.indicator_hi);
    }
    if lo.is_empty() {
        return Err(format!("{FILE} has no cells"));
    }
    Ok((edges, lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two routes (condensed vector, recovered probe DOFs) give the
    /// same number, and a linear (no-contact) response has indicator 0.
    #[test]
    fn condensed_and_recovered_agree() {
        let model = dualrub_core::RotorModel::reference();
        let mut ws = Box::new(dualrub_core::Workspace64::new());
        dualrub_core::solve(
            &model,
            &mut ws,
            1065.0,
            dualrub_core::Guess::Linear,
            &dualrub_core::NewtonOptions::default_for::<f64>(),
        )
        .unwrap();
        let u = ws.condensed().to_vec();
        let c = crate::measure::recover_probe_coefficients(&mut ws);
        let (a, b) = (of_condensed(&u), of_probe_coefficients(&c));
        // Same numbers through two layouts: rounding only.
        assert!((a - b).abs() <= 1e-12 * a, "{a:e} vs {b:e}");
        assert!(a > 1e-4, "rubbing at 1065 rad/s: {a:e}");
        let lin = crate::measure::linear_coefficients(&model, 800.0).unwrap();
        // Only omega1 and omega2 are forced: the other tones are exactly 0.
        assert!(of_probe_coefficients(&lin) <= 1e-20);
    }

    /// The indicator path of the reference rotor's sweep across the
    /// hysteresis loop (1050–1150 rad/s): the folds are inserted at their
    /// located speeds, and a point is kept exactly when the Hill analysis
    /// of that point (`stability::assess_path`, an independent route: one
    /// Hill solve per point, not per fold segment) finds it stable.
    #[test]
    fn path_keeps_the_stable_points_and_inserts_the_folds() {
        use crate::continuation::{sweep, Silent, SweepSettings};
        let model = dualrub_core::RotorModel::reference();
        let settings = SweepSettings::new(1050.0, 1150.0)
            .unwrap()
            .with_steps(0.05, 1e-6, 0.05)
            .unwrap();
        let branch = sweep(&model, &settings, &mut Silent);
        assert!(branch.termination.is_success());
        assert_eq!(branch.folds.len(), 2, "the loop's two folds");
        let st = super::super::stable::unstable_stretches(&model, &branch).unwrap();
        let p = path(&branch, Some(&st));
        assert_eq!(p.len(), branch.points.len() + 2);
        for f in &branch.folds {
            assert!(
                p.iter().any(|q| q.0 == f.omega1 && q.2),
                "fold at {}",
                f.omega1
            );
        }
        let hill = crate::stability::assess_path(&model, &branch.points).unwrap();
        let kept: Vec<bool> = p
            .iter()
            .filter(|q| !branch.folds.iter().any(|f| f.omega1 == q.0))
            .map(|q| q.2)
            .collect();
        let mut unstable = 0;
        for (k, (h, q)) in hill.iter().zip(&kept).enumerate() {
            assert_eq!(
                h.stable, *q,
                "point {k} at {} rad/s",
                branch.points[k].omega1
            );
            unstable += usize::from(!q);
        }
        assert!(unstable > 10, "{unstable} unstable points");
        // Without stretches every point is kept; the values are the
        // single definition's.
        let all = path(&branch, None);
        assert!(all.iter().all(|q| q.2));
        let q = &branch.points[7];
        assert!(p
            .iter()
            .any(|x| x.0 == q.omega1 && x.1 == of_condensed(&q.u)));
    }

    /// `indicator.csv` reads back into the run's cells (exact values); gaps
    /// between cells and empty files are errors naming the line.
    #[test]
    fn csv_reads_back_the_table() {
        let grid = CellGrid::new(0.0, 22.0, 5.0).unwrap();
        let v = |x: [f64; 5]| x.to_vec();
        let b = IndicatorBounds {
            grid,
            over: "stable",
            lo: v([0.0, 0.0, 1e-4 / 3.0, 0.0, 0.0]),
            hi: v([0.0, 0.0, 0.1 / 7.0, 2e-5, 2e-5]),
            sampled_lo: v([0.0; 5]),
            sampled_hi: v([0.0; 5]),
            nominal_lo: v([0.0; 5]),
            nominal_hi: v([0.0; 5]),
            guard: v([0.0; 5]),
            paths: 3,
            verification_paths: 1,
        };
        let (edges, lo, hi) = read_csv(&b.csv()).unwrap();
        assert_eq!(edges, b.grid.edges());
        assert_eq!((lo, hi), (b.lo.clone(), b.hi.clone()));
        let text = format!("{CSV_HEADER}\n0,5,0,0,0,0,0,0,0\n6,10,0,0,0,0,0,0,0\n");
        assert!(read_csv(&text).unwrap_err().contains("line 3"));
        assert!(read_csv(&format!("{CSV_HEADER}\n"))
            .unwrap_err()
            .contains("no cells"));
        assert_eq!(b.doc().cells, 5);
    }
}
