//! The automatic choice of r0 and of the origin speeds
//! ([`OriginChoice::Auto`]).

use dualrub_core::envelope::{Rotor, SectorParams};

use super::curve::{interior, Curve};
use super::layout::PaiLayout;
use super::parts::{polar, split_parts, PartGeom, Sub};
use super::{OriginChoice, PaiSettings, PAPER_ORIGINS};
use crate::error::HostError;

/// The automatic r0 of a curve: starting from `r0`, the level halfway
/// between the lowest hump peak and the highest dip floor of the parts
/// between crossings (iterated while the part structure is unchanged): the
/// level with the largest margin, so that parameter samples keep the same
/// crossings.
pub fn auto_r0(curve: &Curve, rotor: Rotor, mut r0: f64) -> f64 {
    for _ in 0..4 {
        let parts = split_parts(curve, rotor, r0);
        let mut peak_min = f64::INFINITY;
        let mut floor_max = f64::NEG_INFINITY;
        for p in &parts {
            if p.at_start || p.at_end {
                continue;
            }
            let rs = part_values(curve, rotor, p);
            if p.above {
                peak_min = peak_min.min(rs.iter().copied().fold(f64::NEG_INFINITY, f64::max));
            } else {
                floor_max = floor_max.max(rs.iter().copied().fold(f64::INFINITY, f64::min));
            }
        }
        if !(peak_min.is_finite() && floor_max.is_finite() && peak_min > floor_max) {
            return r0;
        }
        let next = 0.5 * (peak_min + floor_max);
        let same = split_parts(curve, rotor, next).len() == parts.len();
        if !same || (next - r0).abs() <= 1e-6 * r0 {
            return if same { next } else { r0 };
        }
        r0 = next;
    }
    r0
}

/// (ω, r) of a part's contact nodes and linear knots (with the ends).
fn part_nodes(curve: &Curve, rotor: Rotor, p: &PartGeom) -> Vec<(f64, f64)> {
    let mut v = Vec::new();
    for s in &p.subs {
        match s {
            Sub::Contact { pts } => v.extend(pts.iter().copied()),
            Sub::Linear { a, b } => {
                v.push(*a);
                for &w in curve.linear.knots() {
                    if interior(w, a.0, b.0) {
                        v.push((w, curve.linear.eval(rotor, w)));
                    }
                }
                v.push(*b);
            }
        }
    }
    v
}

fn part_values(curve: &Curve, rotor: Rotor, p: &PartGeom) -> Vec<f64> {
    part_nodes(curve, rotor, p)
        .into_iter()
        .map(|q| q.1)
        .collect()
}

/// Transversality margin of a part seen from (ω0, r0): the smallest
/// ρ̄ Δα / |ΔP| over consecutive nodes (the sine of the angle between ray
/// and curve; ≤ 0 where the angle turns back).
fn margin(nodes: &[(f64, f64)], w0: f64, r0: f64, a: f64, above: bool, decreasing: bool) -> f64 {
    let mut m = f64::INFINITY;
    for w in nodes.windows(2) {
        let (p, q) = (w[0], w[1]);
        let origin = SectorParams {
            omega0: w0,
            r0,
            a_scale: a,
        };
        let ((ap, rp), (aq, rq)) = (
            polar(&origin, p.0, p.1, above),
            polar(&origin, q.0, q.1, above),
        );
        let d = (q.0 - p.0).hypot(a * (q.1 - p.1));
        if d <= 0.0 {
            continue;
        }
        let da = if decreasing { ap - aq } else { aq - ap };
        m = m.min(0.5 * (rp + rq) * da / d);
    }
    m
}

pub(crate) fn auto_layout(
    curve: &Curve,
    rotor: Rotor,
    r0: f64,
    settings: &PaiSettings,
) -> Result<PaiLayout, HostError> {
    let (from, to) = curve.range();
    let explicit = match rotor {
        Rotor::Hp => settings.r0_h,
        Rotor::Lp => settings.r0_l,
    };
    let r0 = match explicit {
        Some(v) => v,
        None => auto_r0(curve, rotor, r0),
    };
    let parts = split_parts(curve, rotor, r0);
    let mut origins = vec![from];
    for p in parts.iter().skip(1).take(parts.len().saturating_sub(2)) {
        let (a, b) = (p.subs[0].first().0, p.subs[p.subs.len() - 1].last().0);
        let nodes = part_nodes(curve, rotor, p);
        // Humps are traversed clockwise (α from π to 0), dips anticlockwise.
        let decreasing = p.above;
        let mut best = (f64::NEG_INFINITY, 0.5 * (a + b));
        for k in 2..=18 {
            let w0 = a + (b - a) * k as f64 / 20.0;
            let m = margin(&nodes, w0, r0, settings.a_scale, p.above, decreasing);
            if m > best.0 {
                best = (m, w0);
            }
        }
        origins.push(best.1);
    }
    if parts.len() > 1 {
        origins.push(to);
    }
    let l = PaiLayout::with_origins(curve, rotor, r0, &origins, settings)?;
    l.sample(curve)?;
    Ok(l)
}

impl PaiLayout {
    /// The layout for `rotor` from the deterministic `curve`: origins from
    /// `settings.origins` (paper, auto or explicit), r0 = δ unless set.
    pub fn new(
        curve: &Curve,
        rotor: Rotor,
        delta: f64,
        settings: &PaiSettings,
    ) -> Result<Self, HostError> {
        settings.validate()?;
        let r0 = match rotor {
            Rotor::Hp => settings.r0_h,
            Rotor::Lp => settings.r0_l,
        }
        .unwrap_or(delta);
        let origins = match &settings.origins {
            OriginChoice::Paper => PAPER_ORIGINS.to_vec(),
            OriginChoice::Speeds(v) => v.clone(),
            OriginChoice::Auto => return auto_layout(curve, rotor, r0, settings),
        };
        let layout = Self::with_origins(curve, rotor, r0, &origins, settings)?;
        // The deterministic curve itself must be single-valued.
        layout.sample(curve)?;
        Ok(layout)
    }
}
