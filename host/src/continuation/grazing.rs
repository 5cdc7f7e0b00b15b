//! Contact entry and rub-band edges: the grazing speed of the linear
//! response where the march reaches the clearance, grazing points on
//! arc-length segments, and the rub bands of a finished path.

use dualrub_core::root::{illinois, RootTolerance};

use super::engine::{Corrected, Engine};
use super::{fail, BranchPoint, Fold, RubBand, Sweep, SweepSettings, Termination, LINEAR_GRID};

impl Sweep<'_, '_> {
    /// Contact at `omega` (linear r_h = `r_h` ≥ δ): locates the grazing
    /// speed after the last linear point and appends it as a band edge, or
    /// (first point already rubbing) solves there directly. Returns the
    /// start (u, ω1) of the arc-length leg.
    pub(super) fn enter_contact(
        &mut self,
        omega: f64,
        r_h: f64,
    ) -> Result<(Vec<f64>, f64), Termination> {
        let (model, settings) = (self.model, self.settings);
        let delta = self.eng.delta;
        match self.points.last() {
            Some(p) if !p.in_contact => {
                // Grazing speed: root of r_h,lin(ω) − δ (Illinois), keeping
                // the last point strictly inside the clearance; the bracket
                // closes to 1e-13 ω.
                let (p_omega, p_r_h) = (p.omega1, p.r_h);
                let mut best = (p.u.clone(), p.omega1, p.r_l, p.r_h);
                let tol = RootTolerance {
                    x: 1e-13 * omega.max(1.0),
                    f: 1e-15 * delta,
                    max_evaluations: 100,
                };
                let eng = &mut self.eng;
                let root = illinois(
                    |w| {
                        let (u, rl, rh) = eng.linear(w, LINEAR_GRID).map_err(|e| (w, e))?;
                        if rh < delta && w > best.1 {
                            best = (u, w, rl, rh);
                        }
                        Ok(rh - delta)
                    },
                    p_omega,
                    omega,
                    p_r_h - delta,
                    r_h - delta,
                    tol,
                );
                if let Err((w, e)) = root {
                    return Err(fail(w, e));
                }
                let (u, w, rl, rh) = best;
                if w > p_omega {
                    self.arc += (w - p_omega) / settings.omega_scale;
                    let q = BranchPoint {
                        omega1: w,
                        omega2: w * model.lambda(),
                        r_l: rl,
                        r_h: rh,
                        arc_length: self.arc,
                        newton_iterations: 0,
                        in_contact: false,
                        contact_points: 0,
                        d_omega_ds: 1.0,
                        u: u.clone(),
                    };
                    self.push(q);
                    self.stats.linear_points += 1;
                }
                self.edges.push(self.points.len() - 1);
                Ok((u, w))
            }
            _ => {
                // Rubbing at the very first speed: Newton from the linear guess.
                let opts = dualrub_core::NewtonOptions::default_for::<f64>();
                match dualrub_core::solve(
                    model,
                    &mut self.eng.ws,
                    omega,
                    dualrub_core::Guess::Linear,
                    &opts,
                ) {
                    Ok(sol) => {
                        self.eng.prepared = omega;
                        self.stats.newton_iterations += sol.newton.iterations as u64;
                        let p = BranchPoint {
                            omega1: omega,
                            omega2: sol.omega2,
                            r_l: sol.r_l,
                            r_h: sol.r_h,
                            arc_length: self.arc,
                            newton_iterations: sol.newton.iterations as u32,
                            in_contact: sol.r_h > delta,
                            contact_points: sol.contact_points,
                            d_omega_ds: 1.0,
                            u: self.eng.ws.condensed().to_vec(),
                        };
                        let start = (p.u.clone(), omega);
                        self.push(p);
                        Ok(start)
                    }
                    Err(e) => Err(fail(omega, e)),
                }
            }
        }
    }
}

/// Locates the grazing point (r_h = δ) on the segment from `y0` (tangent
/// `t0`) of arc length `h`, where r_h − δ changes sign (`r` = r_h at both
/// ends): Illinois on r_h(s) − δ, bracket to 1e-12. Returns the path point on
/// the out-of-contact side (r_h ≤ δ), which is the exact linear response
/// there (no AFT point in contact).
pub(super) fn locate_edge(
    eng: &mut Engine<'_>,
    y0: &[f64],
    t0: &[f64],
    r: [f64; 2],
    h: f64,
    arc0: f64,
    settings: &SweepSettings,
    grid: usize,
) -> Option<BranchPoint> {
    let delta = eng.delta;
    let mut outside: Option<(f64, f64, Corrected)> = None;
    let tol = RootTolerance {
        x: 1e-12,
        f: 1e-15 * delta,
        max_evaluations: 100,
    };
    let _ = illinois::<()>(
        |s| {
            let c = eng.on_segment(y0, t0, s, settings).ok_or(())?;
            let (u, omega) = eng.unscale(&c.y);
            let (_, rh, _) = eng.amplitudes(&u, omega, grid).map_err(|_| ())?;
            let f = rh - delta;
            if f <= 0.0 && outside.as_ref().is_none_or(|o| f > o.1) {
                outside = Some((s, f, c));
            }
            Ok(f)
        },
        0.0,
        h,
        r[0] - delta,
        r[1] - delta,
        tol,
    );
    let (s, _, c) = outside?;
    eng.point(&c.y, &c.tangent, arc0 + s, c.iterations, grid)
        .ok()
}

/// Rub bands of a path: maximal runs of points with r_h > δ. `edges` are
/// the indices of located grazing points (the point just before/after a run
/// that is one gives the exact entry/exit speed); `folds` inside a band count
/// for its extreme speeds.
pub fn rub_bands(points: &[BranchPoint], edges: &[usize], folds: &[Fold]) -> Vec<RubBand> {
    let mut bands = Vec::new();
    let mut i = 0;
    while i < points.len() {
        if !points[i].in_contact {
            i += 1;
            continue;
        }
        let first = i;
        while i + 1 < points.len() && points[i + 1].in_contact {
            i += 1;
        }
        let run = &points[first..=i];
        let enter = first.checked_sub(1).filter(|k| edges.contains(k));
        let exit = Some(i + 1).filter(|k| edges.contains(k));
        let (a0, a1) = (
            points[enter.unwrap_or(first)].arc_length,
            points[exit.unwrap_or(i)].arc_length,
        );
        let speeds = run
            .iter()
            .map(|p| p.omega1)
            .chain(enter.map(|k| points[k].omega1))
            .chain(exit.map(|k| points[k].omega1))
            .chain(
                folds
                    .iter()
                    .filter(|f| f.arc_length >= a0 && f.arc_length <= a1)
                    .map(|f| f.omega1),
            );
        let (lo, hi) = speeds.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), w| {
            (lo.min(w), hi.max(w))
        });
        bands.push(RubBand {
            omega_enter: points[enter.unwrap_or(first)].omega1,
            omega_exit: points[exit.unwrap_or(i)].omega1,
            omega_min: lo,
            omega_max: hi,
            enter_grazing: enter.is_some(),
            exit_grazing: exit.is_some(),
            r_h_max: run.iter().map(|p| p.r_h).fold(0.0, f64::max),
            first_point: first,
            last_point: i,
        });
        i += 1;
    }
    bands
}
