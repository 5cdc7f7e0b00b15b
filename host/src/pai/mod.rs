//! Polar angle interpolation (PAI), paper Eq. 27–31 (docs/model.md §4).
//!
//! A response curve (ω̃_i, r̃_i) of a sweep is multi-valued in ω1 near the
//! folds, and every parameter sample of a UQ study has its own, unevenly
//! spaced speeds. PAI maps the curve to polar coordinates about origins
//! P0 = (ω0, r0),
//!
//! ```text
//! α = atan2(A (r − r0), ω − ω0),   ρ = sqrt((ω − ω0)² + (A (r − r0))²)      (Eq. 28)
//! ```
//!
//! splits it into *parts* (sectors) that are single-valued in α, and samples
//! ρ at angles α(j) that are the same for every parameter sample (Eq. 29).
//! The back-transform is ω = ω0 + ρ cos α, r = r0 + ρ sin α / A (Eq. 31 with
//! the origin shift the paper omits).
//!
//! ## Units
//! ω in rad/s, r in metres, so the amplification `a_scale` is in **rad/s per
//! metre**: [`A_SCALE_PAPER`] = 5·10⁵ rad/s/m is the paper's 500 with r in mm.
//!
//! ## Parts and angle ranges
//! Parts are delimited where the curve crosses r = r0 (one r0 per rotor
//! curve). A crossing has α = 0 seen from an origin on its left and ±π from
//! one on its right, whatever the parameters, so every sample's part starts
//! and ends at the same angles. The first origin must sit at the sweep's
//! start speed and the last at its end speed (the curve's ends then have
//! α = ±π/2 exactly). With the paper's five origins and r0 = δ the parts span
//! π/2, π, π, π, π/2; at the step π/2000 that is 1000 + 2000 + 2000 + 2000 +
//! 1000 = 8000 samples. Each part is sampled half-open, α(j) = α_start +
//! j (α_end − α_start)/N_k for j = 0 … N_k − 1, so a crossing appears once
//! (as the first sample of the next part) and the sweep's very last point
//! (ω = to) is not a sample.
//!
//! ## Interpolation (beyond the paper)
//! The curve is not splined blindly across the whole part:
//! * on **contact segments** (r_h > δ, from the continuation's dense
//!   points) ρ(α) is a not-a-knot cubic spline through the nodes (Eq. 30);
//! * on **linear segments** (no contact) the response is the linear one,
//!   r(ω) single-valued in ω; it is a not-a-knot spline r_lin(ω) through
//!   every contact-free point of the sweep (plus the exact exit grazing
//!   points), and ρ(α) is the intersection of the ray at α with that curve.
//!
//! The response has a slope discontinuity at every grazing point, so
//! segments meet there with C⁰ only (no spline rings across the kink).
//! When the uncertain parameters cannot change the linear response (K_c, δ,
//! μ only), every sample shares one [`LinearResponse`] computed once on a
//! fixed speed grid, which makes those samples identical, to the last bit,
//! wherever they are contact-free.
//!
//! ## Single-valuedness
//! Every part is checked: the polar angle must advance strictly along the
//! path (contact nodes and linear spline knots). A curve that turns back is
//! an error naming the rotor, the sector and the place, never a silent wrong
//! interpolation; so is a sample curve with a different number of crossings
//! or an origin outside its sector.
//!
//! ## The r_l curve
//! r_l never touches the casing; with r0 = δ its crossings lie in the linear
//! bands at other speeds than r_h's (≈ 862, 925, 1003, 1127 rad/s for the
//! reference rotor against r_h's ≈ 869, 912, 1022, 1112), so the paper's
//! origin speeds still lie inside its sectors and its humps (peaks ≈ 1.24 δ
//! and 1.43 δ) and dip (≈ 0.88 δ) stay clear of r0. The default is therefore
//! r0 = δ for both curves ([`PaiSettings::r0_l`] changes it).

pub mod spline;

use std::f64::consts::PI;
use std::sync::Arc;

use dualrub_core::{RotorModel, Workspace64};

use crate::continuation::Branch;
use crate::error::HostError;
use spline::CubicSpline;

/// The paper's amplification, 500 with r in mm: 5·10⁵ rad/s per metre.
pub const A_SCALE_PAPER: f64 = 5.0e5;

/// The paper's origin speeds ω0 [rad/s] (all with r0 = δ).
pub const PAPER_ORIGINS: [f64; 5] = [0.0, 887.0, 967.0, 1068.0, 1500.0];

/// The paper's angle step, π/2000 rad.
pub const PAPER_STEP: f64 = PI / 2000.0;

/// Which rotor's amplitude curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Rotor {
    /// The HP rotor, r_h (the rubbing one).
    #[serde(rename = "r_h")]
    Hp,
    /// The LP rotor, r_l.
    #[serde(rename = "r_l")]
    Lp,
}

impl Rotor {
    /// Both rotors, r_h first.
    pub const BOTH: [Rotor; 2] = [Rotor::Hp, Rotor::Lp];

    /// `"r_h"` or `"r_l"`.
    pub fn name(self) -> &'static str {
        match self {
            Rotor::Hp => "r_h",
            Rotor::Lp => "r_l",
        }
    }

    fn index(self) -> usize {
        match self {
            Rotor::Hp => 0,
            Rotor::Lp => 1,
        }
    }
}

/// How the origin speeds ω0 are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum OriginChoice {
    /// The paper's [`PAPER_ORIGINS`] (for both rotors).
    Paper,
    /// From the deterministic curve (beyond the paper): r0, unless set
    /// explicitly, from [`auto_r0`] (halfway between the lowest hump peak
    /// and the highest dip floor, so that samples keep the crossings); the
    /// first and last origins at the sweep's start and end speeds; for every
    /// part between two crossings the speed, scanned over 10–90 % of the gap
    /// between its crossings in 5 % steps, with the largest transversality
    /// margin (the smallest sine of the angle between ray and curve over the
    /// part's nodes) — the origin most robust to the parameter samples.
    Auto,
    /// Explicit speeds [rad/s], increasing, first = sweep start, last =
    /// sweep end (for both rotors).
    Speeds(Vec<f64>),
}

/// Settings of the transform.
#[derive(Debug, Clone, PartialEq)]
pub struct PaiSettings {
    /// Amplification A_scale of the amplitudes [rad/s per metre];
    /// default [`A_SCALE_PAPER`].
    pub a_scale: f64,
    /// Angle step [rad]; default [`PAPER_STEP`]. Each part gets
    /// ⌈span/step⌉ samples.
    pub step: f64,
    /// Origin speeds.
    pub origins: OriginChoice,
    /// r0 of the r_h origins [m]; `None`: the clearance δ.
    pub r0_h: Option<f64>,
    /// r0 of the r_l origins [m]; `None`: the clearance δ.
    pub r0_l: Option<f64>,
}

impl Default for PaiSettings {
    fn default() -> Self {
        PaiSettings {
            a_scale: A_SCALE_PAPER,
            step: PAPER_STEP,
            origins: OriginChoice::Paper,
            r0_h: None,
            r0_l: None,
        }
    }
}

impl PaiSettings {
    fn validate(&self) -> Result<(), HostError> {
        let bad =
            |option: &'static str, message: String| HostError::InvalidOption { option, message };
        if !(self.a_scale.is_finite() && self.a_scale > 0.0) {
            return Err(bad(
                "A_scale",
                format!("must be > 0 rad/s per metre, got {}", self.a_scale),
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0 && self.step <= PI / 4.0) {
            return Err(bad(
                "angle step",
                format!("must be in (0, pi/4] rad, got {}", self.step),
            ));
        }
        for r0 in [self.r0_h, self.r0_l].into_iter().flatten() {
            if !(r0.is_finite() && r0 > 0.0) {
                return Err(bad("r0", format!("must be > 0 m, got {r0}")));
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// The linear (contact-free) response
// ---------------------------------------------------------------------------

/// The linear response r_lin(ω) of both rotors: not-a-knot splines in ω
/// through contact-free solutions.
#[derive(Debug, Clone)]
pub struct LinearResponse {
    /// r_h spline, then r_l spline.
    splines: [CubicSpline; 2],
}

impl LinearResponse {
    /// From contact-free points `(ω, r_h, r_l)` (any order; duplicates in ω
    /// are dropped).
    pub fn from_points(mut pts: Vec<(f64, f64, f64)>) -> Result<Self, HostError> {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts.dedup_by(|b, a| (b.0 - a.0).abs() <= 1e-12 * (1.0 + a.0.abs()));
        let w: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let h: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let l: Vec<f64> = pts.iter().map(|p| p.2).collect();
        let mk = |y: Vec<f64>| {
            CubicSpline::new(w.clone(), y).map_err(|e| HostError::Pai {
                message: format!("linear response: {e}"),
            })
        };
        Ok(LinearResponse {
            splines: [mk(h)?, mk(l)?],
        })
    }

    /// Evaluates the exact linear response of `model` at every speed of
    /// `omegas` (the grid shared by samples whose uncertain parameters leave
    /// the linear system unchanged). The clearance is lifted to 1 m for
    /// this (the linear solution's r_l recovery would otherwise include the
    /// rub force of the linear iterate wherever its r_h exceeds δ).
    pub fn compute(model: &RotorModel, omegas: &[f64]) -> Result<Self, HostError> {
        let mut free = *model.params();
        free.delta = 1.0;
        let model = &RotorModel::new(free).map_err(HostError::InvalidParams)?;
        let mut ws = Box::new(Workspace64::new());
        let mut pts = Vec::with_capacity(omegas.len());
        for &w in omegas {
            let (rh, rl) = linear_point(model, &mut ws, w)?;
            pts.push((w, rh, rl));
        }
        Self::from_points(pts)
    }

    /// r_lin(ω) of one rotor.
    pub fn eval(&self, rotor: Rotor, omega: f64) -> f64 {
        self.splines[rotor.index()].eval(omega)
    }

    /// The spline knots (speeds) [rad/s].
    pub fn knots(&self) -> &[f64] {
        self.splines[0].knots()
    }
}

/// The linear solution's amplitudes (r_h, r_l) at `omega`.
fn linear_point(
    model: &RotorModel,
    ws: &mut Workspace64,
    omega: f64,
) -> Result<(f64, f64), HostError> {
    ws.prepare_with(model, omega, false)
        .map_err(|error| HostError::Solve {
            omega1: omega,
            error,
        })?;
    ws.set_linear_guess();
    let (pl, ph) = ws.amplitudes(dualrub_core::amplitude::DEFAULT_GRID);
    Ok((ph.radius, pl.radius))
}

/// Illinois (modified regula falsi) root of `f` on `[a, b]` given
/// `fa = f(a)`, `fb = f(b)` of opposite signs (or zero). Returns the root:
/// [`dualrub_core::root::illinois`] with an infallible `f`.
fn illinois(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64, tol: f64) -> f64 {
    let tol = dualrub_core::root::RootTolerance {
        x: tol,
        f: 0.0,
        max_evaluations: 100,
    };
    match dualrub_core::root::illinois(
        |x| Ok::<f64, std::convert::Infallible>(f(x)),
        a,
        b,
        fa,
        fb,
        tol,
    ) {
        Ok(br) => br.best,
        Err(never) => match never {},
    }
}

// ---------------------------------------------------------------------------
// Curves: linear and contact segments
// ---------------------------------------------------------------------------

#[derive(Debug, Clone)]
enum Segment {
    /// On the linear response between these speeds (ω_a ≤ ω_b).
    Linear { w_a: f64, w_b: f64 },
    /// Path points in contact, with the grazing points at both ends:
    /// (ω, r_h, r_l).
    Contact { pts: Vec<(f64, f64, f64)> },
}

/// A response curve of both rotors, ready for [`PaiLayout::sample`].
#[derive(Debug, Clone)]
pub struct Curve {
    segments: Vec<Segment>,
    linear: Arc<LinearResponse>,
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

    /// A flat encoding of the curve (for checkpoints): speeds, segments and,
    /// unless `shared`, the linear response knots. [`Curve::decode`] inverts
    /// it exactly.
    pub fn encode(&self, shared: bool) -> Vec<f64> {
        let mut v = vec![self.from, self.to, self.segments.len() as f64];
        for seg in &self.segments {
            match seg {
                Segment::Linear { w_a, w_b } => v.extend([0.0, *w_a, *w_b]),
                Segment::Contact { pts } => {
                    v.extend([1.0, pts.len() as f64]);
                    for p in pts {
                        v.extend([p.0, p.1, p.2]);
                    }
                }
            }
        }
        if shared {
            v.push(-1.0);
        } else {
            let w = self.linear.knots();
            let h = self.linear.splines[0].values();
            let l = self.linear.splines[1].values();
            v.push(w.len() as f64);
            for i in 0..w.len() {
                v.extend([w[i], h[i], l[i]]);
            }
        }
        v
    }

    /// Inverse of [`Curve::encode`]; `shared` must be the shared linear
    /// response when the curve was encoded with `shared = true`.
    pub fn decode(v: &[f64], shared: Option<&Arc<LinearResponse>>) -> Result<Self, HostError> {
        let bad = || HostError::Pai {
            message: "malformed curve encoding".into(),
        };
        let mut it = v.iter().copied();
        let mut next = || it.next().ok_or_else(bad);
        let from = next()?;
        let to = next()?;
        let ns = next()? as usize;
        let mut segments = Vec::with_capacity(ns);
        for _ in 0..ns {
            if next()? == 0.0 {
                let (w_a, w_b) = (next()?, next()?);
                segments.push(Segment::Linear { w_a, w_b });
            } else {
                let np = next()? as usize;
                let mut pts = Vec::with_capacity(np);
                for _ in 0..np {
                    pts.push((next()?, next()?, next()?));
                }
                segments.push(Segment::Contact { pts });
            }
        }
        let nl = next()?;
        let linear = if nl < 0.0 {
            Arc::clone(shared.ok_or_else(bad)?)
        } else {
            let mut pts = Vec::with_capacity(nl as usize);
            for _ in 0..nl as usize {
                pts.push((next()?, next()?, next()?));
            }
            Arc::new(LinearResponse::from_points(pts)?)
        };
        Ok(Curve {
            segments,
            linear,
            from,
            to,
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
fn interior(w: f64, a: f64, b: f64) -> bool {
    let tol = 1e-7 * (1.0 + w.abs());
    w > a + tol && w < b - tol
}

fn pick(rotor: Rotor, p: &(f64, f64, f64)) -> f64 {
    match rotor {
        Rotor::Hp => p.1,
        Rotor::Lp => p.2,
    }
}

/// Exit grazing point on the model: root of r_h,lin(ω) − δ between the
/// speeds of the last contact point and the first free one.
fn exit_on_model(
    model: &RotorModel,
    ws: &mut Workspace64,
    delta: f64,
    wa: f64,
    wb: f64,
) -> Result<Option<(f64, f64, f64)>, HostError> {
    let (lo, hi) = (wa.min(wb), wa.max(wb));
    if hi - lo <= 1e-12 * hi.max(1.0) {
        return Ok(None);
    }
    let (h_lo, _) = linear_point(model, ws, lo)?;
    let (h_hi, _) = linear_point(model, ws, hi)?;
    let (f_lo, f_hi) = (h_lo - delta, h_hi - delta);
    if f_lo * f_hi > 0.0 {
        return Ok(None);
    }
    let mut err = None;
    let w = illinois(
        |w| match linear_point(model, ws, w) {
            Ok((h, _)) => h - delta,
            Err(e) => {
                err.get_or_insert(e);
                0.0
            }
        },
        lo,
        hi,
        f_lo,
        f_hi,
        1e-10 * hi,
    );
    if let Some(e) = err {
        return Err(e);
    }
    let (h, l) = linear_point(model, ws, w)?;
    Ok(Some((w, h, l)))
}

/// Exit grazing point on a shared linear response.
fn exit_on_spline(lin: &LinearResponse, delta: f64, wa: f64, wb: f64) -> Option<(f64, f64, f64)> {
    let (lo, hi) = (wa.min(wb), wa.max(wb));
    let f = |w: f64| lin.eval(Rotor::Hp, w) - delta;
    let (f_lo, f_hi) = (f(lo), f(hi));
    if hi - lo <= 1e-12 * hi.max(1.0) || f_lo * f_hi > 0.0 {
        return None;
    }
    let w = illinois(f, lo, hi, f_lo, f_hi, 1e-12 * hi);
    Some((w, lin.eval(Rotor::Hp, w), lin.eval(Rotor::Lp, w)))
}

// ---------------------------------------------------------------------------
// Parts of one rotor's curve
// ---------------------------------------------------------------------------

/// A piece of a part: a linear ω-range with its end points, or contact
/// nodes (ω, r).
#[derive(Debug, Clone)]
enum Sub {
    Linear { a: (f64, f64), b: (f64, f64) },
    Contact { pts: Vec<(f64, f64)> },
}

impl Sub {
    fn first(&self) -> (f64, f64) {
        match self {
            Sub::Linear { a, .. } => *a,
            Sub::Contact { pts } => pts[0],
        }
    }
    fn last(&self) -> (f64, f64) {
        match self {
            Sub::Linear { b, .. } => *b,
            Sub::Contact { pts } => pts[pts.len() - 1],
        }
    }
}

/// One part (between crossings of r = r0, or a curve end).
#[derive(Debug, Clone)]
struct PartGeom {
    subs: Vec<Sub>,
    /// Above r0 (r ≥ r0 throughout) or below.
    above: bool,
    /// Starts at the curve start (else at a crossing).
    at_start: bool,
    /// Ends at the curve end (else at a crossing).
    at_end: bool,
}

/// Splits one rotor's curve into parts at the crossings of r = r0.
fn split_parts(curve: &Curve, rotor: Rotor, r0: f64) -> Vec<PartGeom> {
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
    let above = |r: f64| r > r0;
    let first = elems[0].first();
    let mut parts = Vec::new();
    let mut cur = PartGeom {
        subs: Vec::new(),
        above: above(first.1),
        at_start: true,
        at_end: false,
    };
    let mut side = above(first.1);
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
                    if above(q.1) != side {
                        // Crossing between p and q on the spline.
                        let f = |w: f64| lin.eval(rotor, w) - r0;
                        let (fp, fq) = (p.1 - r0, q.1 - r0);
                        let wc = illinois(f, p.0, q.0, fp, fq, 1e-12 * q.0.abs().max(1.0));
                        let c = (wc, r0);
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
                    if above(q.1) != side {
                        // A node within 1e-7 r0 of r0 (a grazing point) is
                        // the crossing itself.
                        let near = |r: f64| (r - r0).abs() <= 1e-7 * r0;
                        let f = if near(p.1) {
                            0.0
                        } else if near(q.1) {
                            1.0
                        } else {
                            (r0 - p.1) / (q.1 - p.1)
                        };
                        let c = (p.0 + f * (q.0 - p.0), r0);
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

/// Polar angle on the side of r0 where the part lies (a point on r = r0
/// gets 0 to the right of the origin and ±π to its left).
fn sided_angle(dw: f64, dr_scaled: f64, above: bool) -> f64 {
    let dy = if above {
        dr_scaled.max(0.0)
    } else {
        dr_scaled.min(-0.0)
    };
    let dy = if dy == 0.0 {
        if above {
            0.0
        } else {
            -0.0
        }
    } else {
        dy
    };
    dy.atan2(dw)
}

// ---------------------------------------------------------------------------
// The layout: origins and shared angle samples
// ---------------------------------------------------------------------------

/// One part of a [`PaiLayout`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PartLayout {
    /// Origin speed ω0 [rad/s].
    pub omega0: f64,
    /// First angle α_start [rad].
    pub alpha_start: f64,
    /// Angle α_end [rad] (not itself a sample).
    pub alpha_end: f64,
    /// Number of angle samples N_k.
    pub samples: usize,
    /// Index of the part's first sample in the concatenated sample vector.
    pub offset: usize,
    /// The part lies above r0.
    pub above: bool,
}

/// The polar origins and angle samples of one rotor's curve, fixed by the
/// deterministic curve and shared by every parameter sample.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PaiLayout {
    /// Which curve.
    pub rotor: Rotor,
    /// Amplification [rad/s per metre].
    pub a_scale: f64,
    /// Origin ordinate r0 [m] (all origins of this curve).
    pub r0: f64,
    /// The parts, in path order.
    pub parts: Vec<PartLayout>,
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

    /// The layout with explicit origin speeds (not checked against the
    /// curve's single-valuedness: [`PaiLayout::sample`] does that).
    pub fn with_origins(
        curve: &Curve,
        rotor: Rotor,
        r0: f64,
        origins: &[f64],
        settings: &PaiSettings,
    ) -> Result<Self, HostError> {
        settings.validate()?;
        let sectors = |message: String| HostError::PaiSectors {
            rotor: rotor.name(),
            message,
        };
        if origins.len() < 2
            || origins.windows(2).any(|w| w[1] <= w[0])
            || origins.iter().any(|w| !w.is_finite())
        {
            return Err(sectors(format!(
                "origin speeds must be at least two finite, increasing values, got {origins:?}"
            )));
        }
        let (from, to) = curve.range();
        let tol = 1e-9 * to.abs().max(1.0);
        if (origins[0] - from).abs() > tol || (origins[origins.len() - 1] - to).abs() > tol {
            return Err(sectors(format!(
                "the first origin must be at the sweep start ({from} rad/s) and the last at its end ({to} rad/s), got {origins:?}"
            )));
        }
        let parts = split_parts(curve, rotor, r0);
        if parts.len() != origins.len() {
            return Err(sectors(format!(
                "the curve crosses r0 = {r0:e} m {} times ({} parts) but {} origins were given (one per part){}",
                parts.len() - 1,
                parts.len(),
                origins.len(),
                crossing_list(&parts)
            )));
        }
        let mut out = Vec::with_capacity(parts.len());
        let mut offset = 0;
        for (k, (p, &w0)) in parts.iter().zip(origins).enumerate() {
            let end_angle = |pt: (f64, f64), crossing: bool| {
                if crossing {
                    if pt.0 > w0 {
                        0.0
                    } else if p.above {
                        PI
                    } else {
                        -PI
                    }
                } else {
                    sided_angle(pt.0 - w0, settings.a_scale * (pt.1 - r0), p.above)
                }
            };
            let first = p.subs.first().map(Sub::first);
            let last = p.subs.last().map(Sub::last);
            let (Some(first), Some(last)) = (first, last) else {
                return Err(sectors(format!("sector {k} is empty")));
            };
            let a_s = end_angle(first, !p.at_start);
            let a_e = end_angle(last, !p.at_end);
            let span = (a_e - a_s).abs();
            if span.is_nan() || span <= 1e-9 {
                return Err(sectors(format!(
                    "sector {k} (origin omega0 = {w0} rad/s) spans no angle: place the origin between the sector's ends ({:.3} and {:.3} rad/s)",
                    first.0, last.0
                )));
            }
            let n = ((span / settings.step) - 1e-9).ceil().max(1.0) as usize;
            out.push(PartLayout {
                omega0: w0,
                alpha_start: a_s,
                alpha_end: a_e,
                samples: n,
                offset,
                above: p.above,
            });
            offset += n;
        }
        Ok(PaiLayout {
            rotor,
            a_scale: settings.a_scale,
            r0,
            parts: out,
        })
    }

    /// Total number of angle samples.
    pub fn len(&self) -> usize {
        self.parts.last().map(|p| p.offset + p.samples).unwrap_or(0)
    }

    /// `true` when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// (part index, α) of sample `j`.
    pub fn angle(&self, j: usize) -> (usize, f64) {
        let k = self
            .parts
            .partition_point(|p| p.offset + p.samples <= j)
            .min(self.parts.len() - 1);
        let p = &self.parts[k];
        let i = (j - p.offset) as f64;
        (
            k,
            p.alpha_start + i * (p.alpha_end - p.alpha_start) / p.samples as f64,
        )
    }

    /// Every sample's (part, α).
    pub fn angles(&self) -> Vec<(usize, f64)> {
        (0..self.len()).map(|j| self.angle(j)).collect()
    }

    /// Back-transform (Eq. 31 with the origin shift): (ω, r) of radius `rho`
    /// at sample `j`.
    pub fn to_cartesian(&self, j: usize, rho: f64) -> (f64, f64) {
        let (k, a) = self.angle(j);
        let p = &self.parts[k];
        (
            p.omega0 + rho * a.cos(),
            self.r0 + rho * a.sin() / self.a_scale,
        )
    }

    /// Forward transform of a point (ω, r) seen from part `k`'s origin:
    /// (α, ρ) (Eq. 28; four-quadrant angle on the part's side of r0).
    pub fn to_polar(&self, k: usize, omega: f64, r: f64) -> (f64, f64) {
        let p = &self.parts[k];
        let (dw, dr) = (omega - p.omega0, self.a_scale * (r - self.r0));
        (sided_angle(dw, dr, p.above), dw.hypot(dr))
    }

    /// The polar radii ρ(α(j)) of `curve` at every angle sample.
    ///
    /// Errors: a different number of crossings of r0 than the layout, a
    /// sector on the other side of r0, a sector whose angle does not advance
    /// strictly along the path (not single-valued), or one that does not
    /// reach its end angles.
    pub fn sample(&self, curve: &Curve) -> Result<Vec<f64>, HostError> {
        let mut out = vec![0.0; self.len()];
        self.sample_into(curve, &mut out)?;
        Ok(out)
    }

    /// [`PaiLayout::sample`] into a buffer of length [`PaiLayout::len`].
    pub fn sample_into(&self, curve: &Curve, out: &mut [f64]) -> Result<(), HostError> {
        let rotor = self.rotor;
        let sectors = |message: String| HostError::PaiSectors {
            rotor: rotor.name(),
            message,
        };
        let parts = split_parts(curve, rotor, self.r0);
        if parts.len() != self.parts.len() {
            return Err(sectors(format!(
                "the curve crosses r0 = {:e} m {} times ({} sectors), the origins expect {} crossings ({} sectors){}",
                self.r0,
                parts.len() - 1,
                parts.len(),
                self.parts.len() - 1,
                self.parts.len(),
                crossing_list(&parts)
            )));
        }
        for (k, (geom, lay)) in parts.iter().zip(&self.parts).enumerate() {
            if geom.above != lay.above {
                return Err(sectors(format!(
                    "sector {k} (origin omega0 = {} rad/s) lies {} r0 = {:e} m, the deterministic one {}",
                    lay.omega0,
                    if geom.above { "above" } else { "below" },
                    self.r0,
                    if lay.above { "above" } else { "below" }
                )));
            }
            self.sample_part(
                k,
                geom,
                curve,
                &mut out[lay.offset..lay.offset + lay.samples],
            )?;
        }
        Ok(())
    }

    fn sample_part(
        &self,
        k: usize,
        geom: &PartGeom,
        curve: &Curve,
        out: &mut [f64],
    ) -> Result<(), HostError> {
        let lay = &self.parts[k];
        let (w0, r0, a) = (lay.omega0, self.r0, self.a_scale);
        let (a_s, a_e) = (lay.alpha_start, lay.alpha_end);
        let above = lay.above;
        let t_of = |w: f64, r: f64| (sided_angle(w - w0, a * (r - r0), above) - a_s) / (a_e - a_s);
        let rho_of = |w: f64, r: f64| (w - w0).hypot(a * (r - r0));
        let turn_back = |w: f64, r: f64| HostError::NotSingleValued {
            rotor: self.rotor.name(),
            sector: k,
            omega0: w0,
            r0,
            omega1: w,
            r,
        };
        let lin = &curve.linear;
        // Per sub: node t's (strictly increasing), and what evaluates it.
        enum Eval {
            Spline(CubicSpline),
            Linear(Vec<(f64, f64)>), // (ω, t) knots incl. ends
        }
        let mut subs: Vec<(f64, f64, Eval)> = Vec::with_capacity(geom.subs.len());
        let mut prev_t = f64::NEG_INFINITY;
        let mut first = true;
        for s in &geom.subs {
            match s {
                Sub::Contact { pts } => {
                    let mut ts = Vec::with_capacity(pts.len());
                    let mut rs = Vec::with_capacity(pts.len());
                    for (i, &(w, r)) in pts.iter().enumerate() {
                        let t = t_of(w, r);
                        if i == 0 && !first && (t - prev_t).abs() <= 1e-12 {
                            // shared end point with the previous sub
                        } else if t.is_nan() || t <= prev_t {
                            return Err(turn_back(w, r));
                        }
                        prev_t = t;
                        ts.push(t);
                        rs.push(rho_of(w, r));
                    }
                    let t0 = ts[0];
                    let t1 = ts[ts.len() - 1];
                    let sp = CubicSpline::new(ts, rs).map_err(|_| turn_back(pts[0].0, pts[0].1))?;
                    subs.push((t0, t1, Eval::Spline(sp)));
                }
                Sub::Linear { a: pa, b: pb } => {
                    let mut knots = vec![(pa.0, t_of(pa.0, pa.1))];
                    for &w in lin.knots() {
                        if interior(w, pa.0, pb.0) {
                            knots.push((w, t_of(w, lin.eval(self.rotor, w))));
                        }
                    }
                    knots.push((pb.0, t_of(pb.0, pb.1)));
                    for (i, &(w, t)) in knots.iter().enumerate() {
                        if i == 0 && (first || (t - prev_t).abs() <= 1e-12) {
                            // part start or shared end point
                        } else if t.is_nan() || t <= prev_t {
                            return Err(turn_back(w, lin.eval(self.rotor, w)));
                        }
                        prev_t = t;
                    }
                    subs.push((knots[0].1, knots[knots.len() - 1].1, Eval::Linear(knots)));
                }
            }
            first = false;
        }
        let (t_first, t_last) = match (subs.first(), subs.last()) {
            (Some(f), Some(l)) => (f.0, l.1),
            _ => return Err(turn_back(w0, r0)),
        };
        if t_first.abs() > 1e-9 || (t_last - 1.0).abs() > 1e-9 {
            let (w, r) = if t_first.abs() > 1e-9 {
                geom.subs[0].first()
            } else {
                geom.subs[geom.subs.len() - 1].last()
            };
            return Err(HostError::PaiSectors {
                rotor: self.rotor.name(),
                message: format!(
                    "sector {k} (origin omega0 = {w0} rad/s, r0 = {r0:e} m) does not span its angles [{a_s:.4}, {a_e:.4}] rad: it ends at omega1 = {w:.3} rad/s, r = {r:e} m (is the origin between the sector's ends?)"
                ),
            });
        }
        let n = out.len();
        let mut s = 0;
        for (j, o) in out.iter_mut().enumerate() {
            let t = j as f64 / n as f64;
            while s + 1 < subs.len() && t > subs[s].1 {
                s += 1;
            }
            *o = match &subs[s].2 {
                Eval::Spline(sp) => sp.eval(t),
                Eval::Linear(knots) => {
                    let i = knots
                        .partition_point(|kn| kn.1 <= t)
                        .clamp(1, knots.len() - 1)
                        - 1;
                    let (p, q) = (knots[i], knots[i + 1]);
                    let g = |w: f64| t_of(w, lin.eval(self.rotor, w)) - t;
                    let w = illinois(g, p.0, q.0, p.1 - t, q.1 - t, 1e-13 * q.0.abs().max(1.0));
                    rho_of(w, lin.eval(self.rotor, w))
                }
            };
        }
        Ok(())
    }

    /// The Cartesian curve of radii `rho` (one per sample).
    pub fn curve_points(&self, rho: &[f64]) -> Vec<(f64, f64)> {
        rho.iter()
            .enumerate()
            .map(|(j, &p)| self.to_cartesian(j, p))
            .collect()
    }
}

fn crossing_list(parts: &[PartGeom]) -> String {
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
        let (ap, aq) = (
            sided_angle(p.0 - w0, a * (p.1 - r0), above),
            sided_angle(q.0 - w0, a * (q.1 - r0), above),
        );
        let (rp, rq) = (
            (p.0 - w0).hypot(a * (p.1 - r0)),
            (q.0 - w0).hypot(a * (q.1 - r0)),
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

fn auto_layout(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sided_angles() {
        assert_eq!(sided_angle(-1.0, 0.0, true), PI);
        assert_eq!(sided_angle(-1.0, 0.0, false), -PI);
        assert_eq!(sided_angle(1.0, 0.0, false), 0.0);
        assert_eq!(sided_angle(0.0, -2.0, false), -PI / 2.0);
        // Round-off on the wrong side is clamped onto r0.
        assert_eq!(sided_angle(-1.0, 1e-18, false), -PI);
    }

    #[test]
    fn illinois_finds_roots() {
        let r = illinois(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0, 1e-14);
        assert!((r - 2f64.sqrt()).abs() < 1e-12);
    }
}
