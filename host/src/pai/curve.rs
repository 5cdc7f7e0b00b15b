//! A response curve of both rotors: contact segments (path points with
//! r_h > δ, closed by grazing points) and linear segments (on the linear
//! response), ready for [`PaiLayout::sample`](super::PaiLayout::sample).

use std::sync::Arc;

use dualrub_core::envelope::Rotor;
use dualrub_core::{RotorModel, Workspace64};

use super::curve_data::CurveData;
pub use super::curve_data::Segment;
use super::linear::{exit_on_model, exit_on_spline, LinearResponse};
use crate::continuation::Branch;
use crate::error::HostError;

/// A response curve of both rotors, ready for
/// [`PaiLayout::sample`](super::PaiLayout::sample).
#[derive(Debug, Clone)]
pub struct Curve {
    pub(crate) segments: Vec<Segment>,
    pub(crate) linear: Arc<LinearResponse>,
    from: f64,
    to: f64,
}

impl Curve {
    /// The curve of a complete sweep of `model`. The contact segments are
    /// the runs of points with r_h > δ, closed by the grazing points: the
    /// sweep's own at the entry, and at the exit the root of the linear
    /// r_h(ω) = δ between the last contact point and the first free one.
    ///
    /// `shared`: the linear response to use on contact-free segments
    /// (identical for every sample), or `None` for one through this sweep's
    /// own contact-free points (exit grazing points are then solved on the
    /// model).
    pub fn from_branch(
        model: &RotorModel,
        branch: &Branch,
        shared: Option<&Arc<LinearResponse>>,
    ) -> Result<Self, HostError> {
        if !branch.termination.is_success() {
            return Err(HostError::Sweep {
                message: branch.termination.to_string(),
            });
        }
        let pts = &branch.points;
        if pts.len() < 2 {
            return Err(HostError::Pai {
                message: "a response curve needs at least two points".into(),
            });
        }
        let delta = model.params().delta;
        let mut ws: Option<Box<Workspace64>> = None;
        let mut free: Vec<(f64, f64, f64)> = Vec::new();
        let mut segments = Vec::new();
        let from = pts[0].omega1;
        let to = pts[pts.len() - 1].omega1;
        let mut lin_start = Some(from);
        let mut i = 0;
        while i < pts.len() {
            if !pts[i].in_contact {
                free.push((pts[i].omega1, pts[i].r_h, pts[i].r_l));
                i += 1;
                continue;
            }
            let i0 = i;
            while i < pts.len() && pts[i].in_contact {
                i += 1;
            }
            let i1 = i - 1;
            let mut c = Vec::with_capacity(i1 - i0 + 3);
            if i0 > 0 {
                let p = &pts[i0 - 1];
                c.push((p.omega1, p.r_h, p.r_l));
            }
            if let Some(w) = lin_start.take() {
                let end = c
                    .first()
                    .map(|p: &(f64, f64, f64)| p.0)
                    .unwrap_or(pts[i0].omega1);
                if i0 > 0 {
                    segments.push(Segment::Linear {
                        w_a: w.min(end),
                        w_b: end.max(w),
                    });
                }
            }
            // (The continuation may repeat the grazing point as its first
            // point: drop coincident nodes.)
            for p in &pts[i0..=i1] {
                let q = (p.omega1, p.r_h, p.r_l);
                let same = c.last().is_some_and(|l: &(f64, f64, f64)| {
                    (q.0 - l.0).abs() <= 1e-9 * (1.0 + q.0.abs())
                        && (q.1 - l.1).abs() <= 1e-9 * delta
                        && (q.2 - l.2).abs() <= 1e-9 * delta
                });
                if !same {
                    c.push(q);
                }
            }
            if i1 + 1 < pts.len() {
                let (a, b) = (&pts[i1], &pts[i1 + 1]);
                let exit = match shared {
                    Some(lin) => exit_on_spline(lin, delta, a.omega1, b.omega1),
                    None => {
                        let ws = ws.get_or_insert_with(|| Box::new(Workspace64::new()));
                        exit_on_model(model, ws, delta, a.omega1, b.omega1)?
                    }
                };
                match exit {
                    Some(e) => {
                        if shared.is_none() {
                            free.push(e);
                        }
                        c.push(e);
                    }
                    None => c.push((b.omega1, b.r_h, b.r_l)),
                }
                lin_start = c.last().map(|p| p.0);
            }
            segments.push(Segment::Contact { pts: c });
        }
        if let Some(w) = lin_start {
            if w < to || segments.is_empty() {
                segments.push(Segment::Linear { w_a: w, w_b: to });
            }
        }
        let linear = match shared {
            Some(l) => Arc::clone(l),
            None => Arc::new(LinearResponse::from_points(free)?),
        };
        Ok(Curve {
            segments,
            linear,
            from,
            to,
        })
    }

    /// The flat checkpoint encoding of the curve ([`CurveData::to_flat`]
    /// of [`Curve::to_data`]): speeds, segments and, unless `shared`, the
    /// linear response knots. [`Curve::decode`] inverts it exactly.
    pub fn encode(&self, shared: bool) -> Vec<f64> {
        self.to_data(shared).to_flat()
    }

    /// Inverse of [`Curve::encode`]; `shared` must be the shared linear
    /// response when the curve was encoded with `shared = true`.
    pub fn decode(v: &[f64], shared: Option<&Arc<LinearResponse>>) -> Result<Self, HostError> {
        Self::from_data(CurveData::from_flat(v)?, shared)
    }

    /// The typed (serde) form of the curve; the linear response's knots are
    /// left out (`linear: None`) when `shared`.
    pub fn to_data(&self, shared: bool) -> CurveData {
        CurveData {
            from: self.from,
            to: self.to,
            segments: self.segments.clone(),
            linear: (!shared).then(|| self.linear.points()),
        }
    }

    /// The curve of its typed form; `shared` is the linear response to use
    /// when `data.linear` is `None`.
    pub fn from_data(
        data: CurveData,
        shared: Option<&Arc<LinearResponse>>,
    ) -> Result<Self, HostError> {
        let linear = match data.linear {
            Some(pts) => Arc::new(LinearResponse::from_points(pts)?),
            None => Arc::clone(shared.ok_or_else(|| HostError::Pai {
                message:
                    "the curve was stored without its linear response, and none is shared".into(),
            })?),
        };
        Ok(Curve {
            segments: data.segments,
            linear,
            from: data.from,
            to: data.to,
        })
    }

    /// The ω-ranges (min, max) of the contact segments, grazing point to
    /// grazing point: the rub bands of this curve [rad/s].
    pub fn contact_ranges(&self) -> Vec<(f64, f64)> {
        self.segments
            .iter()
            .filter_map(|s| match s {
                Segment::Contact { pts } => Some(
                    pts.iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                            (a.min(p.0), b.max(p.0))
                        }),
                ),
                Segment::Linear { .. } => None,
            })
            .collect()
    }

    /// Start and end speed [rad/s].
    pub fn range(&self) -> (f64, f64) {
        (self.from, self.to)
    }

    /// The curve's points in path order for `rotor` (contact nodes and the
    /// linear segments' knots), for plots and tests.
    pub fn polyline(&self, rotor: Rotor) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        for seg in &self.segments {
            match seg {
                Segment::Linear { w_a, w_b } => {
                    out.push((*w_a, self.linear.eval(rotor, *w_a)));
                    for &w in self.linear.knots() {
                        if interior(w, *w_a, *w_b) {
                            out.push((w, self.linear.eval(rotor, w)));
                        }
                    }
                    out.push((*w_b, self.linear.eval(rotor, *w_b)));
                }
                Segment::Contact { pts } => {
                    out.extend(pts.iter().map(|p| (p.0, pick(rotor, p))));
                }
            }
        }
        out
    }
}

/// A linear-response knot strictly inside (a, b), not within 1e-7 rad/s
/// (relative) of either end: a knot (almost) on a segment end would only
/// add a round-off-sized step there.
pub(crate) fn interior(w: f64, a: f64, b: f64) -> bool {
    let tol = 1e-7 * (1.0 + w.abs());
    w > a + tol && w < b - tol
}

pub(crate) fn pick(rotor: Rotor, p: &(f64, f64, f64)) -> f64 {
    match rotor {
        Rotor::Hp => p.1,
        Rotor::Lp => p.2,
    }
}
