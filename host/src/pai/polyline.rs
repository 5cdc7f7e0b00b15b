//! PAI for plain polylines: the deterministic response and band edges of
//! an envelope (`dualrub envelope export`) turned into polar sectors.
//!
//! The same transform as the layout's (Eq. 28, through
//! [`parts::polar`](super::parts) on the core's
//! [`SectorParams::to_polar`]), for curves given as polylines: split at the
//! crossings of r = r0 ([`split_at_level`]), one origin per part
//! ([`origin_speeds`]), a uniform angle grid per sector, and each ray
//! intersected with the polyline's chord between the bracketing vertices by
//! the core's [`chord_radius`] (the function the envelope check uses). An
//! error names the sector whose curve is not single-valued in the polar
//! angle.

use dualrub_core::envelope::{chord_radius, SectorParams};

use super::parts::polar;
use crate::error::HostError;

/// One sector built by [`polar_sectors`]: its origin, the angle samples
/// α_j (strictly increasing) and the radii ρ_lo(α_j) ≤ ρ_hi(α_j)
/// [rad/s, scaled plane].
#[derive(Debug, Clone, PartialEq)]
pub struct PolarSector {
    /// The polar origin (ω0, r0, A).
    pub origin: SectorParams,
    /// Angle samples α_j \[rad\].
    pub alpha: Vec<f64>,
    /// Lower radii ρ_lo(α_j).
    pub rho_lo: Vec<f64>,
    /// Upper radii ρ_hi(α_j).
    pub rho_hi: Vec<f64>,
}

/// A part of a response curve between two crossings of r = r0 (or a curve
/// end), in path order, crossing points included.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// `true` if the part lies above r0.
    pub above: bool,
    /// (ω1, r) points.
    pub points: Vec<(f64, f64)>,
}

/// Splits `curve` (path order) at its crossings of r = r0; each crossing
/// point (linear interpolation) ends one part and starts the next. A point
/// exactly at r0 counts as below.
pub fn split_at_level(curve: &[(f64, f64)], r0: f64) -> Vec<Part> {
    let mut parts: Vec<Part> = Vec::new();
    let Some(&first) = curve.first() else {
        return parts;
    };
    let mut cur = Part {
        above: first.1 > r0,
        points: vec![first],
    };
    for w in curve.windows(2) {
        let (a, b) = (w[0], w[1]);
        let above = b.1 > r0;
        if above != cur.above {
            let t = (r0 - a.1) / (b.1 - a.1);
            let c = (a.0 + t * (b.0 - a.0), r0);
            cur.points.push(c);
            parts.push(std::mem::replace(
                &mut cur,
                Part {
                    above,
                    points: vec![c],
                },
            ));
        }
        cur.points.push(b);
    }
    parts.push(cur);
    parts
}

/// Origin speeds for the parts of one curve (the paper's choice): the
/// curve's start speed for the first part, its end speed for the last, the
/// midpoint of the two crossings for the others.
pub fn origin_speeds(parts: &[Part]) -> Vec<f64> {
    let n = parts.len();
    parts
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let start = p.points.first().map_or(0.0, |q| q.0);
            let end = p.points.last().map_or(0.0, |q| q.0);
            if k == 0 {
                start
            } else if k + 1 == n {
                end
            } else {
                0.5 * (start + end)
            }
        })
        .collect()
}

/// A part as a polar polyline around one origin, α strictly increasing.
struct PolarPart {
    alpha: Vec<f64>,
    rho: Vec<f64>,
}

fn polar_part(
    part: &Part,
    p: &SectorParams,
    sector: usize,
    name: &str,
) -> Result<PolarPart, HostError> {
    let mut alpha = Vec::with_capacity(part.points.len());
    let mut rho = Vec::with_capacity(part.points.len());
    let mut at = Vec::with_capacity(part.points.len());
    for &(w, r) in &part.points {
        // Upper parts in [0, π], lower parts in [−π, 0] (a crossing to the
        // left of the origin is π resp. −π, never the other).
        let (a, d) = polar(p, w, r, part.above);
        if d == 0.0 {
            continue; // the origin itself (a part end on r0 at ω0): no ray
        }
        if alpha.last() == Some(&a) && rho.last() == Some(&d) {
            continue; // repeated point
        }
        alpha.push(a);
        rho.push(d);
        at.push(w);
    }
    if alpha.len() < 2 {
        return Err(HostError::EnvelopeBuild {
            message: format!(
                "sector {sector} (origin omega0 = {} rad/s): curve `{name}` has fewer than 2 points",
                p.omega0
            ),
        });
    }
    let increasing = alpha[alpha.len() - 1] > alpha[0];
    if !increasing {
        alpha.reverse();
        rho.reverse();
        at.reverse();
    }
    for j in 1..alpha.len() {
        if alpha[j] <= alpha[j - 1] {
            return Err(HostError::EnvelopeBuild {
                message: format!(
                    "sector {sector} (origin omega0 = {} rad/s, r0 = {:e} m): curve `{name}` is not \
                     single-valued in the polar angle near omega1 = {:.3} rad/s; choose other origins",
                    p.omega0, p.r0, at[j]
                ),
            });
        }
    }
    Ok(PolarPart { alpha, rho })
}

/// ρ of the polyline at angle `a` (within its span): the ray meets the
/// chord between the bracketing vertices ([`chord_radius`]).
fn polyline_rho(pp: &PolarPart, a: f64) -> f64 {
    let n = pp.alpha.len();
    let i = match pp.alpha.partition_point(|&x| x <= a) {
        0 => 0,
        i if i >= n => n - 2,
        i => i - 1,
    };
    chord_radius(pp.alpha[i], pp.rho[i], pp.alpha[i + 1], pp.rho[i + 1], a)
}

/// A small PAI: turns response curves into sectors. `curves[0]` defines the
/// parts (split at r = r0) and the origins ([`origin_speeds`]); every curve
/// must have the same sequence of parts (above/below r0). In sector k the
/// angle grid is `samples` uniform angles over the intersection of the
/// curves' spans, and ρ_lo, ρ_hi are the smallest and largest radius at
/// which the curves' parts meet each ray — so a band given by its edge
/// curves (plus the deterministic curve) becomes the region between them.
pub fn polar_sectors(
    curves: &[(&str, &[(f64, f64)])],
    r0: f64,
    a_scale: f64,
    samples: usize,
) -> Result<Vec<PolarSector>, HostError> {
    let build = |message: String| HostError::EnvelopeBuild { message };
    if samples < 4 {
        return Err(build(format!(
            "need at least 4 samples per sector, got {samples}"
        )));
    }
    if !(a_scale.is_finite() && a_scale > 0.0 && r0.is_finite()) {
        return Err(build(format!(
            "a_scale must be finite and > 0 and r0 finite (got {a_scale}, {r0})"
        )));
    }
    let Some(&(_, det)) = curves.first() else {
        return Err(build("no curves".into()));
    };
    let det_parts = split_at_level(det, r0);
    let origins = origin_speeds(&det_parts);
    let mut all_parts = Vec::new();
    for &(name, c) in curves {
        let parts = split_at_level(c, r0);
        let pattern = |ps: &[Part]| ps.iter().map(|p| p.above).collect::<Vec<_>>();
        if pattern(&parts) != pattern(&det_parts) {
            return Err(build(format!(
                "curve `{name}` crosses r0 = {r0:e} m {} times, the reference curve {} times \
                 (or in another order): the band edges must cross r0 like the response",
                parts.len().saturating_sub(1),
                det_parts.len().saturating_sub(1)
            )));
        }
        all_parts.push((name, parts));
    }
    let mut sectors = Vec::with_capacity(origins.len());
    for (k, &omega0) in origins.iter().enumerate() {
        let p = SectorParams {
            omega0,
            r0,
            a_scale,
        };
        let polar = all_parts
            .iter()
            .map(|(name, parts)| polar_part(&parts[k], &p, k, name))
            .collect::<Result<Vec<_>, _>>()?;
        let a0 = polar
            .iter()
            .map(|q| q.alpha[0])
            .fold(f64::NEG_INFINITY, f64::max);
        let a1 = polar
            .iter()
            .map(|q| q.alpha[q.alpha.len() - 1])
            .fold(f64::INFINITY, f64::min);
        if a1 <= a0 {
            return Err(build(format!(
                "sector {k} (origin omega0 = {omega0} rad/s): the curves' angular spans do not overlap"
            )));
        }
        let mut alpha = Vec::with_capacity(samples);
        let mut rho_lo = Vec::with_capacity(samples);
        let mut rho_hi = Vec::with_capacity(samples);
        for j in 0..samples {
            let a = if j + 1 == samples {
                a1
            } else {
                a0 + (a1 - a0) * j as f64 / (samples - 1) as f64
            };
            let (lo, hi) = polar
                .iter()
                .map(|q| polyline_rho(q, a))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r), hi.max(r))
                });
            alpha.push(a);
            rho_lo.push(lo);
            rho_hi.push(hi);
        }
        sectors.push(PolarSector {
            origin: p,
            alpha,
            rho_lo,
            rho_hi,
        });
    }
    Ok(sectors)
}
