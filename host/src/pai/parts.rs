//! One rotor's curve split into parts at the crossings of r = r0, and the
//! polar angle on a part's side of r0.

use std::f64::consts::PI;

use dualrub_core::envelope::{Rotor, SectorParams};

use super::curve::{interior, pick, Curve, Segment};
use super::root_in;

/// A piece of a part: a linear ω-range with its end points, or contact
/// nodes (ω, r).
#[derive(Debug, Clone)]
pub(crate) enum Sub {
    Linear { a: (f64, f64), b: (f64, f64) },
    Contact { pts: Vec<(f64, f64)> },
}

impl Sub {
    pub(crate) fn first(&self) -> (f64, f64) {
        match self {
            Sub::Linear { a, .. } => *a,
            Sub::Contact { pts } => pts[0],
        }
    }
    pub(crate) fn last(&self) -> (f64, f64) {
        match self {
            Sub::Linear { b, .. } => *b,
            Sub::Contact { pts } => pts[pts.len() - 1],
        }
    }
}

/// One part (between crossings of r = r0, or a curve end).
#[derive(Debug, Clone)]
pub(crate) struct PartGeom {
    pub(crate) subs: Vec<Sub>,
    /// Above r0 (r ≥ r0 throughout) or below.
    pub(crate) above: bool,
    /// Starts at the curve start (else at a crossing).
    pub(crate) at_start: bool,
    /// Ends at the curve end (else at a crossing).
    pub(crate) at_end: bool,
}

/// The line r = b(ω) that splits a curve into parts: the polyline through
/// the polar origins (ω_k, r0_k) of a layout, constant beyond its first and
/// last point; a single level r0 when every origin has the same ordinate.
/// A crossing on the piece between two origins lies on the straight line
/// through both, so it has one and the same polar angle seen from either
/// origin (the direction of the other one) for every curve crossing there:
/// the sectors of every parameter sample start and end at the same angles,
/// as with a common level.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Boundary {
    pts: Vec<(f64, f64)>,
}

impl Boundary {
    /// The level r = r0.
    pub(crate) fn level(r0: f64) -> Self {
        Boundary {
            pts: vec![(0.0, r0)],
        }
    }

    /// The polyline through `pts` (ω increasing).
    pub(crate) fn through(pts: Vec<(f64, f64)>) -> Self {
        Boundary { pts }
    }

    /// b(ω).
    pub(crate) fn at(&self, w: f64) -> f64 {
        let p = &self.pts;
        let last = p.len() - 1;
        if last == 0 || w <= p[0].0 {
            return p[0].1;
        }
        if w >= p[last].0 {
            return p[last].1;
        }
        let i = p.partition_point(|q| q.0 <= w).clamp(1, last);
        let (a, b) = (p[i - 1], p[i]);
        if a.1 == b.1 {
            return a.1;
        }
        a.1 + (b.1 - a.1) * (w - a.0) / (b.0 - a.0)
    }
}

/// Splits one rotor's curve into parts at the crossings of r = r0.
pub(crate) fn split_parts(curve: &Curve, rotor: Rotor, r0: f64) -> Vec<PartGeom> {
    split_parts_by(curve, rotor, &Boundary::level(r0))
}

/// Splits one rotor's curve into parts at the crossings of r = b(ω)
/// ([`Boundary`]).
pub(crate) fn split_parts_by(curve: &Curve, rotor: Rotor, bd: &Boundary) -> Vec<PartGeom> {
    let lin = &curve.linear;
    // Probe sequence: the path as a list of elements with explicit end points.
    let mut elems: Vec<Sub> = Vec::new();
    let n = curve.segments.len();
    for (k, seg) in curve.segments.iter().enumerate() {
        match seg {
            Segment::Linear { w_a, w_b } => {
                // End values from the neighbouring contact nodes (exact), else the spline.
                let va = match k.checked_sub(1).map(|j| &curve.segments[j]) {
                    Some(Segment::Contact { pts }) => pick(rotor, &pts[pts.len() - 1]),
                    _ => lin.eval(rotor, *w_a),
                };
                let vb = match curve.segments.get(k + 1) {
                    Some(Segment::Contact { pts }) if k + 1 < n => pick(rotor, &pts[0]),
                    _ => lin.eval(rotor, *w_b),
                };
                elems.push(Sub::Linear {
                    a: (*w_a, va),
                    b: (*w_b, vb),
                });
            }
            Segment::Contact { pts } => elems.push(Sub::Contact {
                pts: pts.iter().map(|p| (p.0, pick(rotor, p))).collect(),
            }),
        }
    }
    let above = |p: (f64, f64)| p.1 > bd.at(p.0);
    let first = elems[0].first();
    let mut parts = Vec::new();
    let mut cur = PartGeom {
        subs: Vec::new(),
        above: above(first),
        at_start: true,
        at_end: false,
    };
    let mut side = above(first);
    for e in elems {
        match e {
            Sub::Linear { a, b } => {
                // Probe points: a, interior knots, b.
                let mut probes = vec![a];
                for &w in lin.knots() {
                    if interior(w, a.0, b.0) {
                        probes.push((w, lin.eval(rotor, w)));
                    }
                }
                probes.push(b);
                let mut start = a;
                for win in probes.windows(2) {
                    let (p, q) = (win[0], win[1]);
                    if above(q) != side {
                        // Crossing between p and q on the spline.
                        let f = |w: f64| lin.eval(rotor, w) - bd.at(w);
                        let (fp, fq) = (p.1 - bd.at(p.0), q.1 - bd.at(q.0));
                        let wc = root_in(f, p.0, q.0, fp, fq, 1e-12 * q.0.abs().max(1.0));
                        let c = (wc, bd.at(wc));
                        if c.0 > start.0 {
                            cur.subs.push(Sub::Linear { a: start, b: c });
                        } else {
                            close_at(&mut cur, c);
                        }
                        finish_part(&mut parts, &mut cur, c, &mut side);
                        start = c;
                    }
                }
                if b.0 > start.0 {
                    cur.subs.push(Sub::Linear { a: start, b });
                }
            }
            Sub::Contact { pts } => {
                let mut acc = vec![pts[0]];
                for win in pts.windows(2) {
                    let (p, q) = (win[0], win[1]);
                    if above(q) != side {
                        // A node within 1e-7 r0 of r0 (a grazing point) is
                        // the crossing itself.
                        let near = |(w, r): (f64, f64)| (r - bd.at(w)).abs() <= 1e-7 * bd.at(w);
                        let (dp, dq) = (p.1 - bd.at(p.0), q.1 - bd.at(q.0));
                        let f = if near(p) {
                            0.0
                        } else if near(q) {
                            1.0
                        } else {
                            dp / (dp - dq)
                        };
                        let wc = p.0 + f * (q.0 - p.0);
                        let c = (wc, bd.at(wc));
                        if f <= 1e-12 {
                            acc.pop();
                        }
                        acc.push(c);
                        if acc.len() >= 2 {
                            cur.subs.push(Sub::Contact {
                                pts: std::mem::take(&mut acc),
                            });
                        } else {
                            close_at(&mut cur, c);
                        }
                        finish_part(&mut parts, &mut cur, c, &mut side);
                        acc = vec![c];
                        if f < 1.0 - 1e-12 {
                            acc.push(q);
                        }
                    } else {
                        acc.push(q);
                    }
                }
                if acc.len() >= 2 {
                    cur.subs.push(Sub::Contact { pts: acc });
                }
            }
        }
    }
    cur.at_end = true;
    parts.push(cur);
    parts
}

/// Makes the part's last piece end exactly at the crossing `c` (a crossing
/// at the very first node of the next segment).
fn close_at(cur: &mut PartGeom, c: (f64, f64)) {
    match cur.subs.last_mut() {
        Some(Sub::Linear { b, .. }) => *b = c,
        Some(Sub::Contact { pts }) => {
            if let Some(l) = pts.last_mut() {
                *l = c;
            }
        }
        None => {}
    }
}

fn finish_part(parts: &mut Vec<PartGeom>, cur: &mut PartGeom, _c: (f64, f64), side: &mut bool) {
    *side = !*side;
    let next = PartGeom {
        subs: Vec::new(),
        above: *side,
        at_start: false,
        at_end: false,
    };
    parts.push(std::mem::replace(cur, next));
}

/// Polar coordinates (α, ρ) of the point (ω, r) around `origin`, with the
/// angle on the side of r0 where the part lies: the core's transform
/// ([`SectorParams::to_polar`], Eq. 28), with a point on r = r0 (or on the
/// wrong side by round-off) put onto r0: α = 0 to the right of the origin and
/// ±π (+ above, − below) to its left.
pub(crate) fn polar(origin: &SectorParams, omega: f64, r: f64, above: bool) -> (f64, f64) {
    let (theta, rho) = origin.to_polar(omega, r);
    let y = (r - origin.r0) * origin.a_scale;
    if (above && y > 0.0) || (!above && y < 0.0) {
        return (theta, rho);
    }
    clamped(omega - origin.omega0, above, rho)
}

/// Polar coordinates of (ω, r) around `origin` for a part on the `above`
/// side of a sloped [`Boundary`] (origins at different heights): the angle
/// on the branch continuous across the part's side, (−π/2, 3π/2] above and
/// [−3π/2, π/2) below (a crossing on the boundary piece to the left lies
/// near ±π, and may lie beyond it). A point at the origin's own ordinate
/// takes the angle of [`polar`].
pub(crate) fn polar_sloped(origin: &SectorParams, omega: f64, r: f64, above: bool) -> (f64, f64) {
    let (theta, rho) = origin.to_polar(omega, r);
    let y = (r - origin.r0) * origin.a_scale;
    if y == 0.0 {
        return clamped(omega - origin.omega0, above, rho);
    }
    let alpha = if above && theta < -PI / 2.0 {
        theta + 2.0 * PI
    } else if !above && theta > PI / 2.0 {
        theta - 2.0 * PI
    } else {
        theta
    };
    (alpha, rho)
}

fn clamped(dw: f64, above: bool, rho: f64) -> (f64, f64) {
    let alpha = if dw.is_nan() {
        f64::NAN
    } else if dw < 0.0 {
        if above {
            PI
        } else {
            -PI
        }
    } else if above {
        0.0
    } else {
        -0.0
    };
    (alpha, rho)
}

pub(crate) fn crossing_list(parts: &[PartGeom]) -> String {
    let w: Vec<String> = parts
        .iter()
        .skip(1)
        .filter_map(|p| p.subs.first().map(|s| format!("{:.2}", s.first().0)))
        .collect();
    if w.is_empty() {
        String::new()
    } else {
        format!(" (crossings at omega1 = {} rad/s)", w.join(", "))
    }
}

/// The crossing speeds of `curve` with r = r0 for `rotor`, in path order.
pub fn crossings(curve: &Curve, rotor: Rotor, r0: f64) -> Vec<f64> {
    split_parts(curve, rotor, r0)
        .iter()
        .skip(1)
        .filter_map(|p| p.subs.first().map(|s| s.first().0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The side rule on the unit origin (ω0 = 0, r0 = 0, A = 1).
    fn sided_angle(dw: f64, dr: f64, above: bool) -> f64 {
        let unit = SectorParams {
            omega0: 0.0,
            r0: 0.0,
            a_scale: 1.0,
        };
        polar(&unit, dw, dr, above).0
    }

    #[test]
    fn sided_angles() {
        assert_eq!(sided_angle(-1.0, 0.0, true), PI);
        assert_eq!(sided_angle(-1.0, 0.0, false), -PI);
        assert_eq!(sided_angle(1.0, 0.0, false), 0.0);
        assert_eq!(sided_angle(0.0, -2.0, false), -PI / 2.0);
        // Round-off on the wrong side is clamped onto r0.
        assert_eq!(sided_angle(-1.0, 1e-18, false), -PI);
    }
}
