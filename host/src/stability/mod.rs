//! Stability of harmonic-balance steady states: Hill's method on the
//! 2-torus ([`hill`]), checked against Floquet multipliers of the monodromy
//! matrix ([`monodromy`]) where the response is periodic (rational λ).
//!
//! # Which exponents, and the selection rule
//!
//! The condensed Hill problem `T(s) x = 0` ([`hill::HillOperator`]) has,
//! for every physical exponent s, the copies s + iΩ_k; truncation to
//! |k1| + |k2| ≤ Nh also makes copies whose eigenvector sits on the
//! outermost harmonics inaccurate. The exponents reported here are chosen
//! by **continuation from the linear eigenvalues**:
//!
//! * Without contact (Ĵ = 0) the exponents are exactly the 16 eigenvalues
//!   of the linear rotor ([`crate::campbell::modes`]) and their copies. For
//!   each conjugate pair s0, s̄0 one copy s0 − iΩ_k is kept: the one nearest
//!   the real axis over the harmonics k of the set (lowest order on ties);
//!   its eigenvector is the mode's rub-DOF shape on harmonic k alone, well
//!   inside the truncation. A complex family that turns real (a fold-type
//!   instability) therefore turns real on this copy.
//! * With contact, each of these 8 families is followed by Newton's method
//!   on `T(s; ε) = D(s) + ε Ĵ` as the contact coupling ε goes from 0 to 1
//!   (a homotopy, [`analyse`]) or, along a sweep, from path point to path
//!   point ([`Tracker`]).
//! * Real exponents are also found directly on the real axis: det T(σ) is
//!   real for real σ and positive as σ → +∞, and det T(0) has the sign of
//!   the harmonic-balance Jacobian's determinant. So det T(0) < 0 means an
//!   odd number of positive real exponents (a saddle, between two folds);
//!   the largest is bracketed and bisected. A sign change of det T between
//!   the families' largest real part and 0 locates a real exponent there.
//!
//! The largest real part over the families and the real roots is
//! [`Stability::max_exponent`]; the point is stable when it is negative.
//!
//! # Which equation: the torus, not one orbit
//!
//! The verdicts use the torus operator of [`hill`] with the solution's own
//! harmonic set: at s = 0 it is the harmonic-balance Jacobian, so a real
//! exponent is zero exactly at the harmonic-balance folds. For rational λ
//! (6/5 on the reference rotor) a rotor with a given HP unbalance phase φ
//! lives on one periodic orbit of the torus, whose exact variational
//! equation also couples the phase-locked aliases; [`orbit`] solves that
//! equation by the same Hill machinery (checked against the monodromy
//! matrix, [`monodromy`]). The torus operator is the φ-average of the orbit
//! operators; the measured gap between its exponent and single orbits'
//! is in the README (Stability).

pub mod changes;
pub mod hill;
mod lu;
pub mod monodromy;
pub mod orbit;
mod path;
mod real_axis;
mod seeded;

pub use path::{assess_path, assess_path_tracked};
use real_axis::largest_real_root;
pub use seeded::{is_stable_from, SeededVerdict};

use dualrub_core::aft::Aft;
use dualrub_core::dft::SparseDft;
use dualrub_core::layout::{Dims, Nh5};
use dualrub_core::layout::{XH, YH};
use dualrub_core::RotorModel;
use num_complex::Complex64 as C64;
use rayon::prelude::*;
use serde::Serialize;

use crate::campbell;
use crate::error::HostError;
use hill::{HillOperator, HILL_HARMONICS, HILL_LEN};

/// The kind of the exponent with the largest real part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ExponentKind {
    /// A real exponent: it crosses zero at a fold (saddle-node).
    Real,
    /// A complex pair: it crosses zero at a secondary Hopf (torus)
    /// bifurcation, e.g. friction-driven whirl.
    Complex,
}

/// Stability of one steady state.
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// `max_exponent < 0`.
    pub stable: bool,
    /// Largest real part of the selected exponents [1/s].
    pub max_exponent: f64,
    /// Kind of that exponent.
    pub kind: ExponentKind,
    /// The selected exponents (one per conjugate pair of families, plus the
    /// real roots found on the real axis) [1/s]; families far below the
    /// largest real part are given on their followed copy.
    pub exponents: Vec<C64>,
}

/// One followed family: exponent and condensed Hill eigenvector.
#[derive(Debug, Clone)]
struct Family {
    s: C64,
    x: Vec<C64>,
    /// Its centred copy at the last verdict ([`Tracker::stability`]).
    centre: Option<Centre>,
}

/// The centred copy of a family at one point: the shift (j1, j2) of
/// [`HillOperator::recentre`] and the truncation gap s_c − (s + iΩ_j)
/// between the converged centred exponent and the shifted followed one.
#[derive(Debug, Clone, Copy)]
struct Centre {
    shift: (i32, i32),
    gap: C64,
}

/// The families followed along a path (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct Tracker {
    families: Vec<Family>,
    /// Real parts of linear modes that do not move the rub DOFs (the contact
    /// cannot change them).
    fixed: Vec<f64>,
}

/// Newton tolerance on the exponent, relative to ω1.
const NEWTON_TOL: f64 = 1e-9;
/// Newton iteration cap per step.
const NEWTON_MAX: usize = 20;
/// Families whose linear real part is below this multiple of the least
/// damped one's (the reference rotor: −475 … −3020 1/s against −35 1/s)
/// are not followed; they enter the verdict with their linear value.
const DAMPED_CUTOFF: f64 = 5.0;
/// Families whose followed real part is below the largest one by more
/// than this fraction of it (plus 1e-3 ω1) are not re-centred
/// ([`Tracker::stability`]).
const CENTRE_MARGIN: f64 = 0.5;
/// Smallest homotopy step in ε before giving up.
const MIN_EPS_STEP: f64 = 1.0 / 1024.0;

/// AFT grid of the stability kernel (the Jacobian kernel Ĵ_m on a
/// `STABILITY_GRID`² torus grid; see the module docs for why it is finer
/// than the solver's 32).
pub const STABILITY_GRID: usize = 128;

/// The Hill operator at the condensed solution `u` (length NQ) with the
/// rub-force Jacobian kernel on an `N × N` AFT grid.
pub fn operator_on_grid<const N: usize>(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
) -> Result<HillOperator, HostError> {
    let n = <Nh5 as Dims>::NQ;
    if u.len() != n {
        return Err(HostError::InvalidOption {
            option: "u",
            message: format!("condensed solution has {} entries, expected {n}", u.len()),
        });
    }
    if !(omega1.is_finite() && omega1 >= 0.0) {
        return Err(HostError::InvalidOption {
            option: "omega1",
            message: format!("must be finite and non-negative, got {omega1}"),
        });
    }
    let mut aft = Box::new(Aft::<SparseDft<f64>, Nh5, N>::new());
    aft.set_contact(model);
    let mut f = vec![0.0; n];
    aft.evaluate(u, &mut f, true);
    Ok(HillOperator::new(model, omega1, &aft))
}

/// [`operator_on_grid`] with [`STABILITY_GRID`].
pub fn operator_at(model: &RotorModel, omega1: f64, u: &[f64]) -> Result<HillOperator, HostError> {
    operator_on_grid::<STABILITY_GRID>(model, omega1, u)
}

/// Newton from a family's last value. A real exponent stays real under
/// Newton (T(s̄) is T(s) conjugated and permuted), so where two real
/// exponents merge into a complex pair the iteration is restarted off the
/// real axis.
///
/// `newton` selects Newton's method ([`HillOperator::refine_newton`]: the
/// contact homotopy, whose ε steps move the exponents far, and Newton
/// follows them there as the published verdicts were computed) or residual
/// inverse iteration ([`HillOperator::refine`]: from a nearby start, the
/// previous path point's exponent, one factorisation instead of one per
/// step).
fn refine(
    op: &HillOperator,
    fam: &Family,
    eps: f64,
    tol: f64,
    newton: bool,
) -> Option<(C64, Vec<C64>, usize)> {
    let solve = |s: C64| {
        if newton {
            op.refine_newton(s, &fam.x, eps, tol, NEWTON_MAX)
        } else {
            op.refine(s, &fam.x, eps, tol, NEWTON_MAX)
        }
    };
    let first = solve(fam.s);
    let out = if first.is_some() || fam.s.im.abs() > 1e-6 * op.omega1().max(1.0) {
        first
    } else {
        let kick = C64::new(0.0, (0.1 * fam.s.norm()).max(1.0));
        solve(fam.s + kick)
    }?;
    Some(out)
}

/// Selection rule for the reported value: the copy of a family whose
/// eigenvector is centred on the harmonic set (most accurate under
/// truncation); the followed copy if it already is, or if the centred one
/// does not converge. Returns the exponent and the centred copy's gap.
///
/// The centred copy starts from the followed copy shifted by iΩ_j
/// ([`HillOperator::recentre`]). Where the family had a centred copy with
/// the same shift at the previous path point, the start is also moved by
/// that point's truncation gap and solved by residual inverse iteration
/// (one factorisation from a start this near); its eigenvector must keep
/// [`CENTRE_OVERLAP`] with the start's, else (and at the first point)
/// Newton's method from the shifted copy, as the published verdicts were
/// computed.
fn centred(op: &HillOperator, fam: &Family) -> (C64, Option<Centre>) {
    let tol = NEWTON_TOL * op.omega1().max(1.0);
    let shift = op.centre_of(&fam.x);
    let Some((s0, x0)) = op.recentre(fam.s, &fam.x) else {
        return (fam.s, None);
    };
    let keep = |s: C64| (s, Some(Centre { shift, gap: s - s0 }));
    if let Some(c) = fam.centre.filter(|c| c.shift == shift) {
        if let Some((s, x, _)) = op.refine(s0 + c.gap, &x0, 1.0, tol, NEWTON_MAX) {
            if overlap(&x, &x0) >= CENTRE_OVERLAP {
                return keep(s);
            }
        }
    }
    match op.refine_newton(s0, &x0, 1.0, tol, NEWTON_MAX) {
        Some((s, _, _)) => keep(s),
        None => (fam.s, None),
    }
}

/// Least |x0ᴴ x| / (|x0| |x|) between the shifted start and the centred
/// eigenvector found by residual inverse iteration ([`centred`]).
const CENTRE_OVERLAP: f64 = 0.8;

/// |aᴴ b| / (|a| |b|).
fn overlap(a: &[C64], b: &[C64]) -> f64 {
    let ab: C64 = a.iter().zip(b).map(|(p, q)| p.conj() * q).sum();
    let na: f64 = a.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let nb: f64 = b.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    ab.norm() / (na * nb)
}

/// The linear families at `omega1` (no contact), as homotopy seeds.
fn seeds(model: &RotorModel, op: &HillOperator) -> Result<Tracker, HostError> {
    let omega1 = op.omega1();
    let modes = campbell::modes(model, omega1)?;
    let mut t = Tracker::default();
    let least = modes
        .iter()
        .map(|m| m.eigenvalue.re)
        .fold(f64::NEG_INFINITY, f64::max);
    for m in modes {
        let s0 = m.eigenvalue;
        if s0.re < DAMPED_CUTOFF * least.min(-1.0) {
            // Far from the boundary: not followed, kept at its linear value.
            t.fixed.push(s0.re);
            continue;
        }
        let rub = [m.shape[XH], m.shape[YH]];
        let weight = (rub[0].norm_sqr() + rub[1].norm_sqr()).sqrt();
        if weight < 1e-9 * m.shape.norm() {
            t.fixed.push(s0.re);
            continue;
        }
        // Copy nearest the real axis (lowest |k1|+|k2| on ties).
        let (h, _) = op
            .frequencies()
            .iter()
            .enumerate()
            .filter(|(h, _)| op.is_central(*h))
            .map(|(h, &w)| {
                let (k1, k2) = op.harmonics()[h];
                (h, ((s0.im - w).abs(), k1.abs() + k2.abs()))
            })
            .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0).then(a.1 .1.cmp(&b.1 .1)))
            .expect("non-empty harmonic list");
        let s = s0 - C64::new(0.0, op.frequencies()[h]);
        let mut x = vec![C64::new(0.0, 0.0); op.len()];
        x[2 * h] = rub[0];
        x[2 * h + 1] = rub[1];
        t.families.push(Family { s, x, centre: None });
    }
    Ok(t)
}

/// One family through the contact homotopy ε = 0 → 1 on `op` (full
/// coupling in one step where the contact is light; halved on failure).
fn homotopy_family(op: &HillOperator, fam: &mut Family, tol: f64) -> Result<(), HostError> {
    let (mut eps, mut step) = (0.0f64, 1.0f64);
    while eps < 1.0 {
        let next = (eps + step).min(1.0);
        match refine(op, fam, next, tol, true) {
            Some((s, x, _)) if (s - fam.s).norm() <= STEP_WINDOW * op.omega1().max(1.0) => {
                fam.s = s;
                fam.x = x;
                eps = next;
                step = (step * 1.5).min(1.0);
            }
            _ => {
                step *= 0.5;
                if step < MIN_EPS_STEP {
                    return Err(HostError::Eigen {
                        omega1: op.omega1(),
                        message: format!(
                            "Hill exponent lost in the contact homotopy at eps = {eps}"
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

impl Tracker {
    /// Seeds at the linear eigenvalues and follows them through the contact
    /// homotopy ε = 0 → 1 on `op`.
    pub fn homotopy(model: &RotorModel, op: &HillOperator) -> Result<Self, HostError> {
        let mut t = seeds(model, op)?;
        let tol = NEWTON_TOL * op.omega1().max(1.0);
        if op.kernel_norm() == 0.0 {
            return Ok(t);
        }
        // The families are independent: followed in parallel (rayon), the
        // first failure in family order reported.
        let done: Vec<Result<(), HostError>> = t
            .families
            .par_iter_mut()
            .map(|fam| homotopy_family(op, fam, tol))
            .collect();
        done.into_iter().collect::<Result<(), HostError>>()?;
        Ok(t)
    }

    /// The followed families' exponents and eigenvectors (starts for
    /// [`HillOperator::refine`] in the tests).
    #[cfg(test)]
    pub(crate) fn starts(&self) -> Vec<(C64, Vec<C64>)> {
        self.families.iter().map(|f| (f.s, f.x.clone())).collect()
    }

    /// Follows the families to the operator `op` (a nearby path point);
    /// `false` if one fails to converge or two merge (then re-seed with
    /// [`Tracker::homotopy`]).
    pub fn follow(&mut self, op: &HillOperator) -> bool {
        self.follow_by(op, false)
    }

    /// [`Tracker::follow`] by residual inverse iteration (`newton` false:
    /// from a nearby path point) or Newton's method (`true`: from the
    /// same segment of another rotor, [`is_stable_from`]).
    fn follow_by(&mut self, op: &HillOperator, newton: bool) -> bool {
        let tol = NEWTON_TOL * op.omega1().max(1.0);
        // Independent per family: in parallel (rayon; the result does not
        // depend on the thread count).
        let next: Vec<_> = self
            .families
            .par_iter()
            .map(|fam| refine(op, fam, 1.0, tol, newton))
            .collect();
        for (fam, r) in self.families.iter_mut().zip(next) {
            match r {
                Some((s, x, _)) => {
                    fam.s = s;
                    fam.x = x;
                }
                None => return false,
            }
        }
        // Two complex families on one exponent (or on conjugates) means one
        // was lost. Real ones may coincide (handled on the real axis).
        let w = op.omega1().max(1.0);
        for i in 0..self.families.len() {
            for j in (i + 1)..self.families.len() {
                let (a, b) = (self.families[i].s, self.families[j].s);
                let real = a.im.abs() <= 1e-6 * w && b.im.abs() <= 1e-6 * w;
                if !real && ((a - b).norm() <= 1e-6 * w || (a - b.conj()).norm() <= 1e-6 * w) {
                    return false;
                }
            }
        }
        true
    }

    /// The stability verdict at `op` from the followed families and the
    /// real-axis roots.
    ///
    /// Remembers each family's centred copy, as the start at the next
    /// path point.
    pub fn stability(&mut self, op: &HillOperator) -> Stability {
        let w = op.omega1().max(1.0);
        // The centred copy (one Newton solve each) only for the families
        // that can carry the largest real part: the copies' real parts
        // differ by truncation effects far below CENTRE_MARGIN; the others
        // keep their followed value.
        let top = self
            .families
            .iter()
            .map(|f| f.s.re)
            .fold(f64::NEG_INFINITY, f64::max);
        let margin = CENTRE_MARGIN * top.abs() + 1e-3 * w;
        // The centred copies (independent per family) and det T(0) (the
        // start of the real-axis search) in parallel.
        let contact = op.kernel_norm() > 0.0;
        let (copies, det0): (Vec<(C64, Option<Centre>)>, _) = rayon::join(
            || {
                self.families
                    .par_iter()
                    .map(|f| {
                        if f.s.re >= top - margin {
                            centred(op, f)
                        } else {
                            (f.s, None)
                        }
                    })
                    .collect()
            },
            || if contact { op.det_sign(0.0, 1.0) } else { None },
        );
        let mut exponents = Vec::with_capacity(copies.len() + 1);
        for (f, (e, c)) in self.families.iter_mut().zip(copies) {
            exponents.push(e);
            f.centre = c;
        }
        let mut best = f64::NEG_INFINITY;
        let mut kind = ExponentKind::Complex;
        for (f, e) in self.families.iter().zip(&exponents) {
            if e.re > best {
                best = e.re;
                kind = if f.s.im.abs() <= 1e-6 * w {
                    ExponentKind::Real
                } else {
                    ExponentKind::Complex
                };
            }
        }
        for &r in &self.fixed {
            if r > best {
                best = r;
                kind = ExponentKind::Complex;
            }
        }
        if let Some(det0) = det0 {
            if let Some(r) = largest_real_root(op, det0, best) {
                exponents.push(C64::new(r, 0.0));
                if r >= best {
                    best = r;
                    kind = ExponentKind::Real;
                }
            }
        }
        Stability {
            stable: best < 0.0,
            max_exponent: best,
            kind,
            exponents,
        }
    }
}

/// Stability of the steady state with condensed coefficients `u` at LP
/// speed `omega1` (contact homotopy from the linear eigenvalues).
pub fn analyse(model: &RotorModel, omega1: f64, u: &[f64]) -> Result<Stability, HostError> {
    let op = operator_at(model, omega1, u)?;
    Ok(Tracker::homotopy(model, &op)?.stability(&op))
}

/// The stability verdict alone (`analyse(model, omega1, u)?.stable`) at
/// less cost where the point is a saddle: det T(0) < 0 means an odd number
/// of positive real exponents (module docs), so the point is unstable
/// whatever the families do, and the contact homotopy (most of
/// [`analyse`]'s cost) is skipped; otherwise the full analysis decides.
/// Used for the one-verdict-per-segment assessment of UQ samples
/// ([`crate::uq::stable::unstable_stretches`]), whose middle branches
/// between two folds are such saddles.
pub fn is_stable(model: &RotorModel, omega1: f64, u: &[f64]) -> Result<bool, HostError> {
    let op = operator_at(model, omega1, u)?;
    if op.kernel_norm() > 0.0 && op.det_sign(0.0, 1.0).is_some_and(|(sign, _)| sign < 0.0) {
        return Ok(false);
    }
    Ok(Tracker::homotopy(model, &op)?.stability(&op).stable)
}

/// Largest move of a family in one homotopy step, and of a seeded family
/// ([`is_stable_from`]), relative to ω1.
pub(crate) const STEP_WINDOW: f64 = 0.05;

/// Number of unknowns of the condensed Hill problem and harmonics used.
pub const HILL_SIZE: (usize, usize) = (HILL_LEN, HILL_HARMONICS);

/// Stability of a point without contact: the linear rotor's largest
/// eigenvalue real part (damped by construction for positive damping).
pub fn linear_stability(model: &RotorModel, omega1: f64) -> Result<Stability, HostError> {
    let modes = campbell::modes(model, omega1)?;
    let exponents: Vec<C64> = modes.iter().map(|m| m.eigenvalue).collect();
    let best = exponents
        .iter()
        .map(|s| s.re)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok(Stability {
        stable: best < 0.0,
        max_exponent: best,
        kind: ExponentKind::Complex,
        exponents,
    })
}

/// A change of stability along the path.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityChange {
    /// LP speed [rad/s].
    pub omega1: f64,
    /// HP amplitude \[m\] (interpolated between the bracketing path points
    /// at the located crossing).
    pub r_h: f64,
    /// Kind of the exponent that crosses zero.
    pub kind: ExponentKind,
    /// `true` when the path becomes stable there, `false` when it loses
    /// stability.
    pub becomes_stable: bool,
    /// Index of the path point before the change.
    pub after_point: usize,
}
