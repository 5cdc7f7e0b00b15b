//! The JSON documents of a Campbell diagram ([`crate::campbell`]): what
//! `dualrub campbell --json` prints ([`summary_json`]) and `campbell.json`
//! ([`full_json`]); the key names are a public interface. Also the range
//! check of the diagram's upper LP speed ([`check_to`]).

use dualrub_core::OMEGA_MAX;
use serde_json::{json, Value};

use crate::campbell::{Campbell, CriticalSpeed, Track};
use crate::error::HostError;

/// Checks an upper LP speed: finite and in `(0, OMEGA_MAX]` rad/s.
pub fn check_to(w: f64) -> Result<f64, String> {
    if !(w.is_finite() && w > 0.0 && w <= OMEGA_MAX) {
        return Err(format!(
            "the upper LP speed must be finite and in (0, {OMEGA_MAX}] rad/s, got {w}"
        ));
    }
    Ok(w)
}

fn critical_record(c: &CriticalSpeed, d: &Campbell) -> Value {
    json!({
        "omega1": c.omega1,
        "omega2": c.omega2,
        "frequency": c.frequency,
        "mode": d.tracks[c.track].label,
        "damping_ratio": c.damping_ratio,
        "whirl_ratio": c.whirl_ratio,
    })
}

fn mode_summary(t: &Track) -> Value {
    let first = t.points.first();
    let last = t.points.last();
    let zeta = |p: &crate::campbell::TrackPoint| -p.decay_rate / p.decay_rate.hypot(p.frequency);
    json!({
        "mode": t.label,
        "whirl": t.whirl,
        "omega1_start": first.map(|p| p.omega1),
        "frequency_start": first.map(|p| p.frequency),
        "damping_ratio_start": first.map(zeta),
        "omega1_end": last.map(|p| p.omega1),
        "frequency_end": last.map(|p| p.frequency),
        "damping_ratio_end": last.map(zeta),
    })
}

/// The JSON summary printed by `--json` (see the module documentation).
pub fn summary_json(d: &Campbell) -> Value {
    let speeds = |v: &[CriticalSpeed]| v.iter().map(|c| c.omega1).collect::<Vec<_>>();
    let details = |v: &[CriticalSpeed]| v.iter().map(|c| critical_record(c, d)).collect::<Vec<_>>();
    json!({
        "critical_speeds": {
            "lp_excited": speeds(&d.critical_lp),
            "hp_excited": speeds(&d.critical_hp),
        },
        "lambda": d.lambda,
        "omega_max": d.omega_max,
        "critical_details": {
            "lp_excited": details(&d.critical_lp),
            "hp_excited": details(&d.critical_hp),
        },
        "modes": d.tracks.iter().map(mode_summary).collect::<Vec<_>>(),
    })
}

/// The contents of `campbell.json`: [`summary_json`] plus `tracks` (per
/// track: `id`, `whirl`, `label`, `points` with `omega1`, `frequency`,
/// `decay_rate`, `whirl_ratio`).
pub fn full_json(d: &Campbell) -> Result<Value, HostError> {
    let mut v = summary_json(d);
    v["tracks"] = serde_json::to_value(&d.tracks).map_err(HostError::Json)?;
    Ok(v)
}
