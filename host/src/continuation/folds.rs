//! Folds of the path: sign changes of dω1/ds between accepted points,
//! found on sample points that separate the contact events of a segment
//! and located by the Illinois root solver on τ_ω.

use dualrub_core::root::{illinois, RootTolerance};

use super::engine::Engine;
use super::{Fold, FoldKind, FoldScan, SweepSettings, AFT_N, NEAR_FOLD, NQ};

/// A path point on a segment: arc distance `s` from the segment start,
/// scaled state `y`, exact unit tangent `t`.
pub(super) struct Sample {
    pub(super) s: f64,
    pub(super) y: Vec<f64>,
    pub(super) t: Vec<f64>,
}

/// Exact tangents at sample points of the segment from `y0` (tangent `t0`,
/// arc length `h`, ending at `y1`, `t1`): the ends, plus — when the segment
/// is near a fold (|dω/ds| < [`NEAR_FOLD`] at an end) — points that
/// separate every contact event. The discrete AFT system is smooth between
/// events (an AFT grid point crossing r = δ), and dω/ds can change sign at
/// an event by a jump, so the segment is split recursively (at the middle
/// of the events predicted from the grid gaps r − δ of the two ends,
/// interpolated linearly) until no interval holds events at more than one
/// place: this finds fold pairs narrower than a step. Each sample point is
/// started between its two bracketing samples, on the factors already
/// held ([`Engine::on_segment_near`]). With [`FoldScan::PathPoints`] the
/// samples are the two ends only.
pub(super) fn segment_samples(
    eng: &mut Engine<'_>,
    (y0, t0): (&[f64], &[f64]),
    (y1, t1): (&[f64], &[f64]),
    h: f64,
    settings: &SweepSettings,
) -> Vec<Sample> {
    let mut out = vec![Sample {
        s: 0.0,
        y: y0.to_vec(),
        t: t0.to_vec(),
    }];
    let end = Sample {
        s: h,
        y: y1.to_vec(),
        t: t1.to_vec(),
    };
    if t0[NQ].abs().min(t1[NQ].abs()) >= NEAR_FOLD || settings.fold_scan == FoldScan::PathPoints {
        out.push(end);
        return out;
    }
    // Depth-first over intervals; `out` stays sorted by s.
    let mut stack = vec![(end, eng.grid_gaps(y1))];
    let mut g_lo = eng.grid_gaps(y0);
    let mut budget = 4 * AFT_N * AFT_N;
    while let Some((hi, g_hi)) = stack.pop() {
        let lo_s = out.last().map_or(0.0, |p| p.s);
        let mut cuts: Vec<f64> = g_lo
            .iter()
            .zip(&g_hi)
            .filter(|(a, b)| (**a > 0.0) != (**b > 0.0))
            .map(|(a, b)| lo_s + (hi.s - lo_s) * a / (a - b))
            .collect();
        cuts.sort_by(f64::total_cmp);
        let spread = cuts.last().map_or(0.0, |l| l - cuts[0]);
        // Distinct event places m: dω/ds can move by at most ~m jumps, so an
        // interval whose ends are farther from zero cannot hide a fold.
        let m = cuts.windows(2).filter(|w| w[1] - w[0] > 1e-9 * h).count() + 1;
        let t_lo = out.last().map_or(t0[NQ], |p| p.t[NQ]);
        let near = t_lo.abs().min(hi.t[NQ].abs()) <= 2.0 * m as f64 * eng.event_jump + 1e-3;
        if !cuts.is_empty() && spread <= 1e-9 * h {
            eng.event_jump = eng.event_jump.max((hi.t[NQ] - t_lo).abs());
        }
        let split = near && budget > 0 && spread > 1e-9 * h && hi.s - lo_s > 1e-9 * h;
        if split {
            let k = cuts.len() / 2;
            let mut m = 0.5 * (cuts[k - 1] + cuts[k]);
            if !(m > lo_s && m < hi.s) {
                m = 0.5 * (lo_s + hi.s);
            }
            budget -= 1;
            // Started between the two bracketing samples (both on the
            // path), on the factors of the last one's exact tangent.
            let f = (m - lo_s) / (hi.s - lo_s);
            let start: Vec<f64> = out[out.len() - 1]
                .y
                .iter()
                .zip(&hi.y)
                .map(|(a, b)| a + f * (b - a))
                .collect();
            if let Some(c) = eng.on_segment_near(y0, t0, m, &start, settings) {
                let g_m = eng.grid_gaps(&c.y);
                stack.push((hi, g_hi));
                stack.push((
                    Sample {
                        s: m,
                        y: c.y,
                        t: c.tangent,
                    },
                    g_m,
                ));
                continue;
            }
        }
        g_lo = g_hi;
        out.push(hi);
    }
    out
}

/// Locates the fold between the samples `a` and `b` of the segment from
/// `y0` (tangent `t0`), where τ_ω changes sign: Illinois on τ_ω(s) of the
/// path point at y0 + s t0 (corrected ⟂ t0), to |τ_ω| ≤ 1e-11 or a bracket
/// of 1e-12 (a corner, see [`Fold::corner`]). Never drops a fold: if a
/// corrector fails, the best point so far is reported.
pub(super) fn locate_fold(
    eng: &mut Engine<'_>,
    (y0, t0): (&[f64], &[f64]),
    a: &Sample,
    b: &Sample,
    arc0: f64,
    settings: &SweepSettings,
    grid: usize,
) -> Option<Fold> {
    let kind = if a.t[NQ] > 0.0 {
        FoldKind::TurnsBack
    } else {
        FoldKind::TurnsForward
    };
    // Best point so far (smallest |τ_ω|): (s, y, tangent).
    let mut best: (f64, Vec<f64>, Vec<f64>) = if a.t[NQ].abs() <= b.t[NQ].abs() {
        (a.s, a.y.clone(), a.t.clone())
    } else {
        (b.s, b.y.clone(), b.t.clone())
    };
    let tol = RootTolerance {
        x: 1e-12,
        f: 1e-11,
        max_evaluations: 200,
    };
    let root = illinois(
        |s| {
            let c = eng.on_segment(y0, t0, s, settings).ok_or(())?;
            let f = c.tangent[NQ];
            if f.abs() < best.2[NQ].abs() {
                best = (s, c.y, c.tangent);
            }
            Ok(f)
        },
        a.s,
        b.s,
        a.t[NQ],
        b.t[NQ],
        tol,
    );
    let (slope_before, slope_after, width, at) = match root {
        Ok(br) => {
            let (fa, fb) = if br.a <= br.b {
                (br.fa, br.fb)
            } else {
                (br.fb, br.fa)
            };
            // The fold is the end of the final bracket with the smaller
            // |τ_ω| (τ_ω need not be monotone: |τ_ω| may be smaller away
            // from a corner).
            let at = if br.fa.abs() <= br.fb.abs() {
                br.a
            } else {
                br.b
            };
            (fa, fb, (br.b - br.a).abs(), Some(at))
        }
        Err(()) => (a.t[NQ], b.t[NQ], (b.s - a.s).abs(), None),
    };
    let (mut s, mut y, mut t) = best;
    if let Some(at) = at {
        if at != s {
            if let Some(c) = eng.on_segment(y0, t0, at, settings) {
                (s, y, t) = (at, c.y, c.tangent);
            }
        }
    }
    let slope = t[NQ].abs();
    let p = eng.point(&y, &t, arc0 + s, 0, grid).ok()?;
    Some(Fold {
        omega1: p.omega1,
        r_l: p.r_l,
        r_h: p.r_h,
        arc_length: arc0 + s,
        kind,
        residual_slope: slope,
        corner: slope > 1e-8 && width <= 10.0 * tol.x,
        slope_before,
        slope_after,
    })
}
