//! Stability changes along a path, located by a root solve.
//!
//! Between two consecutive path points a, b whose verdicts differ, the
//! steady state is re-solved on the path at the fraction θ ∈ [0, 1]: the
//! bordered Newton corrector on `g(u, ω1) = 0` and the hyperplane
//! `(y − y(θ)) · (y_b − y_a) = 0`, y(θ) = (1 − θ) y_a + θ y_b in the scaled
//! variables (u/δ, ω1/ω_a) — regular at folds, where ω1 alone is not a
//! parameter. The function whose zero is the change is found by the
//! project's Illinois solver ([`dualrub_core::root::illinois`]) to a
//! bracket in θ that is within [`OMEGA_TOL`] in ω1:
//!
//! * a real exponent crossing zero (the unstable side's largest exponent is
//!   real and det T(0) changes sign between a and b): det T(0) itself,
//!   since T(0) x = 0 exactly when s = 0 is an exponent (one factorisation
//!   per evaluation);
//! * otherwise (a complex pair): the largest exponent real part σ(θ), with
//!   the Hill exponents followed from a.

use dualrub_core::amplitude::DEFAULT_GRID;
use dualrub_core::layout::{Dims, Nh5};
use dualrub_core::lu;
use dualrub_core::newton::NewtonSystem;
use dualrub_core::root::{illinois, RootTolerance};
use dualrub_core::{RotorModel, Workspace64};
use rayon::prelude::*;

use super::{operator_at, ExponentKind, Stability, StabilityChange, Tracker};
use crate::continuation::BranchPoint;
use crate::error::HostError;

const NQ: usize = <Nh5 as Dims>::NQ;
const NB: usize = NQ + 1;
/// Location tolerance of a stability change in ω1 [rad/s].
pub const OMEGA_TOL: f64 = 1e-6;

/// The bordered corrector between two path points.
struct Segment<'a> {
    model: &'a RotorModel,
    ws: Box<Workspace64>,
    ya: Vec<f64>,
    tau: Vec<f64>,
    delta: f64,
    w_ref: f64,
}

impl<'a> Segment<'a> {
    fn new(model: &'a RotorModel, a: &BranchPoint, b: &BranchPoint) -> Self {
        let delta = model.params().delta;
        let w_ref = a.omega1.max(1.0);
        let scale = |p: &BranchPoint| {
            let mut y: Vec<f64> = p.u.iter().map(|v| v / delta).collect();
            y.push(p.omega1 / w_ref);
            y
        };
        let ya = scale(a);
        let yb = scale(b);
        let tau = yb.iter().zip(&ya).map(|(b, a)| b - a).collect();
        Segment {
            model,
            ws: Box::new(Workspace64::new()),
            ya,
            tau,
            delta,
            w_ref,
        }
    }

    /// The steady state on the path at fraction θ: (u, ω1).
    fn solve(&mut self, theta: f64) -> Option<(Vec<f64>, f64)> {
        let yt: Vec<f64> = self
            .ya
            .iter()
            .zip(&self.tau)
            .map(|(a, t)| a + theta * t)
            .collect();
        let mut y = yt.clone();
        let (mut g, mut gw) = (vec![0.0; NQ], vec![0.0; NQ]);
        let mut jac = vec![0.0; NQ * NQ];
        let mut bm = vec![0.0; NB * NB];
        let mut piv = vec![0usize; NB];
        for _ in 0..30 {
            let u: Vec<f64> = y[..NQ].iter().map(|v| v * self.delta).collect();
            let omega = y[NQ] * self.w_ref;
            self.ws.prepare(self.model, omega).ok()?;
            let mut sys = self.ws.condensed_system();
            sys.residual_jacobian(&u, &mut g, &mut jac);
            sys.omega_derivative(&u, &mut gw);
            for i in 0..NQ {
                for j in 0..NQ {
                    bm[i * NB + j] = jac[i * NQ + j] * self.delta;
                }
                bm[i * NB + NQ] = gw[i] * self.w_ref;
            }
            bm[NQ * NB..].copy_from_slice(&self.tau);
            lu::factor(&mut bm, NB, &mut piv).ok()?;
            let mut rhs: Vec<f64> = g.iter().map(|v| -v).collect();
            rhs.push(
                -self
                    .tau
                    .iter()
                    .zip(y.iter().zip(&yt))
                    .map(|(t, (a, b))| t * (a - b))
                    .sum::<f64>(),
            );
            lu::solve(&bm, NB, &piv, &mut rhs);
            let step = rhs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if !step.is_finite() {
                return None;
            }
            y.iter_mut().zip(&rhs).for_each(|(a, d)| *a += d);
            if step <= 1e-12 * (1.0 + y.iter().fold(0.0f64, |m, v| m.max(v.abs()))) {
                let u = y[..NQ].iter().map(|v| v * self.delta).collect();
                return Some((u, y[NQ] * self.w_ref));
            }
        }
        None
    }

    /// r_h of (u, ω1).
    fn r_h(&mut self, u: &[f64], omega: f64) -> Option<f64> {
        self.ws.prepare(self.model, omega).ok()?;
        self.ws.condensed_mut().copy_from_slice(u);
        Some(self.ws.amplitudes(DEFAULT_GRID).1.radius)
    }
}

/// det T(0) on the path at θ, relative to `reference` (log |det| of the
/// bracket's start): sign · exp(log|det| − reference), and the state.
fn det_at_zero(
    model: &RotorModel,
    seg: &mut Segment,
    theta: f64,
    reference: f64,
) -> Result<(f64, Vec<f64>, f64), HostError> {
    let (u, omega) = seg.solve(theta).ok_or_else(|| HostError::Eigen {
        omega1: f64::NAN,
        message: format!("path corrector failed at theta = {theta}"),
    })?;
    let (sign, log_abs) = det_zero(model, omega, &u)?;
    Ok((
        sign * (log_abs - reference).clamp(-700.0, 700.0).exp(),
        u,
        omega,
    ))
}

/// (sign, log |det|) of T(0) at (u, ω1).
fn det_zero(model: &RotorModel, omega: f64, u: &[f64]) -> Result<(f64, f64), HostError> {
    operator_at(model, omega, u)?
        .det_sign(0.0, 1.0)
        .ok_or_else(|| HostError::Eigen {
            omega1: omega,
            message: "singular Hill operator at s = 0".into(),
        })
}

/// σ(θ) with the families followed from `base`.
fn sigma(
    model: &RotorModel,
    seg: &mut Segment,
    base: &Tracker,
    theta: f64,
) -> Result<(f64, ExponentKind, Vec<f64>, f64), HostError> {
    let (u, omega) = seg.solve(theta).ok_or_else(|| HostError::Eigen {
        omega1: f64::NAN,
        message: format!("path corrector failed at theta = {theta}"),
    })?;
    let op = operator_at(model, omega, &u)?;
    let mut t = base.clone();
    if !t.follow(&op) {
        t = Tracker::homotopy(model, &op)?;
    }
    let st = t.stability(&op);
    Ok((st.max_exponent, st.kind, u, omega))
}

/// Every stability change of the path `points` with verdicts `stab`
/// (from [`super::assess_path`]), located by a root solve.
pub fn locate_changes(
    model: &RotorModel,
    points: &[BranchPoint],
    stab: &[Stability],
) -> Result<Vec<StabilityChange>, HostError> {
    locate_changes_from(model, points, stab, &[])
}

/// [`locate_changes`] continuing from the families `trackers[i]` followed
/// at point i (from [`super::assess_path_tracked`]; missing entries are
/// re-seeded by the contact homotopy).
pub fn locate_changes_from(
    model: &RotorModel,
    points: &[BranchPoint],
    stab: &[Stability],
    trackers: &[Option<Tracker>],
) -> Result<Vec<StabilityChange>, HostError> {
    // The changes are independent root solves: located in parallel
    // (rayon), reported in path order.
    let found: Vec<Result<StabilityChange, HostError>> = (1..points.len().min(stab.len()))
        .filter(|&i| stab[i - 1].stable != stab[i].stable)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|i| locate_one(model, points, stab, trackers, i))
        .collect();
    found.into_iter().collect()
}

/// The stability change between path points `i − 1` and `i` (whose
/// verdicts differ), located by a root solve.
fn locate_one(
    model: &RotorModel,
    points: &[BranchPoint],
    stab: &[Stability],
    trackers: &[Option<Tracker>],
    i: usize,
) -> Result<StabilityChange, HostError> {
    let (a, b) = (&points[i - 1], &points[i]);
    let mut seg = Segment::new(model, a, b);
    // σ(θ) on the path; every evaluation kept to report the root's
    // state. The core's Illinois solver stops on the bracket width in
    // θ: |dω1/dθ| ≤ ω_ref |τ| (the path is close to its chord τ in the
    // scaled variables), so a θ-width of OMEGA_TOL / (ω_ref |τ|) is
    // within OMEGA_TOL in ω1.
    let chord = seg.tau.iter().map(|t| t * t).sum::<f64>().sqrt();
    let tol = RootTolerance {
        x: OMEGA_TOL / (seg.w_ref * chord).max(f64::MIN_POSITIVE),
        f: 0.0,
        max_evaluations: 60,
    };
    // A real exponent crossing zero is a zero of det T(0) (T(0) is the
    // harmonic-balance Jacobian with the stability kernel): where the
    // unstable side's largest exponent is real and det T(0) changes sign
    // between a and b, the change is the root of det T(0) on the path
    // (one factorisation per evaluation instead of a full verdict).
    let unstable_kind = if stab[i].stable {
        stab[i - 1].kind
    } else {
        stab[i].kind
    };
    if unstable_kind == ExponentKind::Real {
        let (sa, la) = det_zero(model, a.omega1, &a.u)?;
        let (sb, lb) = det_zero(model, b.omega1, &b.u)?;
        if sa != sb {
            let mut seen: Vec<(f64, Vec<f64>, f64)> = Vec::new();
            let fb = sb * (lb - la).clamp(-700.0, 700.0).exp();
            let br = illinois(
                |t| {
                    let (f, u, w) = det_at_zero(model, &mut seg, t, la)?;
                    seen.push((t, u, w));
                    Ok::<f64, HostError>(f)
                },
                0.0,
                1.0,
                sa,
                fb,
                tol,
            )?;
            let (u, w) = match seen.into_iter().find(|e| e.0 == br.best) {
                Some((_, u, w)) => (u, w),
                None if br.best == 0.0 => (a.u.clone(), a.omega1),
                None => (b.u.clone(), b.omega1),
            };
            let r_h = seg.r_h(&u, w).unwrap_or(f64::NAN);
            return Ok(StabilityChange {
                omega1: w,
                r_h,
                kind: ExponentKind::Real,
                becomes_stable: stab[i].stable,
                after_point: i - 1,
            });
        }
    }
    // Families at a (if a has no contact, its linear modes seed them).
    let base = match trackers.get(i - 1) {
        Some(Some(t)) => t.clone(),
        _ => {
            let op = operator_at(model, a.omega1, &a.u)?;
            Tracker::homotopy(model, &op)?
        }
    };
    let mut seen: Vec<(f64, ExponentKind, Vec<f64>, f64)> = Vec::new();
    let br = illinois(
        |t| {
            let (f, k, u, w) = sigma(model, &mut seg, &base, t)?;
            seen.push((t, k, u, w));
            Ok::<f64, HostError>(f)
        },
        0.0,
        1.0,
        stab[i - 1].max_exponent,
        stab[i].max_exponent,
        tol,
    )?;
    let (kind, u, w) = match seen.into_iter().find(|e| e.0 == br.best) {
        Some((_, k, u, w)) => (k, u, w),
        None if br.best == 0.0 => (stab[i - 1].kind, a.u.clone(), a.omega1),
        None => (stab[i].kind, b.u.clone(), b.omega1),
    };
    let r_h = seg.r_h(&u, w).unwrap_or(f64::NAN);
    Ok(StabilityChange {
        omega1: w,
        r_h,
        kind,
        becomes_stable: stab[i].stable,
        after_point: i - 1,
    })
}
