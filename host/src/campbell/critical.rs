//! Critical speeds: where a forward mode meets the LP (ω = ω1) or HP
//! (ω = λ ω1) excitation line, refined by the core's Illinois solver.

use dualrub_core::root::{illinois, RootTolerance};
use dualrub_core::RotorModel;

use super::{
    modes, CampbellOptions, CriticalSpeed, Excitation, Mode, Track, TrackPoint, Whirl, C64,
};
use crate::error::HostError;

/// The forward-whirl critical speeds on the LP and HP excitation lines
/// (each ascending): every sign change of `ω_d − r ω1` between two points
/// of a forward track, refined by [`refine`].
pub(super) fn critical_speeds(
    model: &RotorModel,
    tracks: &[Track],
    opts: &CampbellOptions,
) -> Result<(Vec<CriticalSpeed>, Vec<CriticalSpeed>), HostError> {
    let lambda = model.lambda();
    let mut critical_lp = Vec::new();
    let mut critical_hp = Vec::new();
    for track in tracks.iter().filter(|t| t.whirl == Whirl::Forward) {
        for exc in [Excitation::Lp, Excitation::Hp] {
            let r = exc.ratio(lambda);
            let f = |p: &TrackPoint| p.frequency - r * p.omega1;
            for pair in track.points.windows(2) {
                let (fa, fb) = (f(&pair[0]), f(&pair[1]));
                // A root in (a, b]: sign change, or an exact zero at b.
                if fb == 0.0 || (fa != 0.0 && fa.signum() != fb.signum()) {
                    let cs = refine(model, track.id, exc, &pair[0], &pair[1], opts)?;
                    match exc {
                        Excitation::Lp => critical_lp.push(cs),
                        Excitation::Hp => critical_hp.push(cs),
                    }
                }
            }
        }
    }
    critical_lp.sort_by(|a, b| a.omega1.total_cmp(&b.omega1));
    critical_hp.sort_by(|a, b| a.omega1.total_cmp(&b.omega1));
    Ok((critical_lp, critical_hp))
}

/// The forward mode at `omega1` nearest to the eigenvalue `guess`.
fn follow(model: &RotorModel, omega1: f64, guess: C64) -> Result<Mode, HostError> {
    modes(model, omega1)?
        .into_iter()
        .filter(|m| m.whirl() == Whirl::Forward)
        .min_by(|a, b| {
            (a.eigenvalue - guess)
                .norm()
                .total_cmp(&(b.eigenvalue - guess).norm())
        })
        .ok_or_else(|| HostError::Eigen {
            omega1,
            message: "lost the tracked forward mode".into(),
        })
}

/// Refines a root of `ω_d(ω1) − r ω1` on one track between two scan points
/// by the core's Illinois solver ([`dualrub_core::root::illinois`]) to a
/// bracket of `opts.tolerance` ω1; the mode is followed from the
/// eigenvalue interpolated between the scan points.
fn refine(
    model: &RotorModel,
    track: usize,
    exc: Excitation,
    pa: &TrackPoint,
    pb: &TrackPoint,
    opts: &CampbellOptions,
) -> Result<CriticalSpeed, HostError> {
    let lambda = model.lambda();
    let r = exc.ratio(lambda);
    let (a0, b0) = (pa.omega1, pb.omega1);
    let (sa, sb) = (pa.eigenvalue(), pb.eigenvalue());
    let eval = |w: f64| -> Result<(f64, Mode), HostError> {
        let t = (w - a0) / (b0 - a0);
        let guess = sa + (sb - sa) * t;
        let m = follow(model, w, guess)?;
        Ok((m.frequency() - r * w, m))
    };
    // The trial point of smallest |f| so far (the latest on ties, as the
    // solver's `best`), with its mode: the root estimate is this point or
    // an end of the scan interval.
    let mut trial: Option<(f64, f64, Mode)> = None;
    let tol = RootTolerance {
        x: opts.tolerance * b0.abs(),
        f: 0.0,
        max_evaluations: 200,
    };
    let br = illinois::<HostError>(
        |w| {
            let (fw, m) = eval(w)?;
            if trial.as_ref().is_none_or(|t| fw.abs() <= t.1) {
                trial = Some((w, fw.abs(), m));
            }
            Ok(fw)
        },
        a0,
        b0,
        pa.frequency - r * a0,
        pb.frequency - r * b0,
        tol,
    )?;
    let w = br.best;
    let m = match trial {
        Some((tw, _, m)) if tw == w => m,
        _ => eval(w)?.1,
    };
    Ok(CriticalSpeed {
        omega1: w,
        omega2: lambda * w,
        frequency: m.frequency(),
        excitation: exc,
        track,
        damping_ratio: m.damping_ratio(),
        whirl_ratio: m.whirl_ratio,
    })
}
