//! Real exponents found directly on the real axis (see the parent
//! module's docs): det T(σ) is real for real σ; the largest real root
//! above a floor is bracketed and solved by the Illinois method
//! ([`dualrub_core::root::illinois`]).

use super::hill::HillOperator;

/// Sample points of the scan above a real root for further sign changes
/// of det T ([`largest_real_root`]).
const SCAN_POINTS: usize = 4;

/// The largest real root of det T(σ) above `floor`: a root in the bracket
/// of [`real_root_in`], then the interval above it sampled at
/// [`SCAN_POINTS`] points for further sign changes (a pair of roots closer
/// than 1/4 of the bracket can be missed).
/// `det0` is det T(0) as (sign, log |det|) ([`HillOperator::det_sign`]).
pub(super) fn largest_real_root(op: &HillOperator, det0: (f64, f64), floor: f64) -> Option<f64> {
    let (mut r, hi) = real_root_in(op, det0, floor)?;
    // det T > 0 at the bracket's top (found so by real_root_in).
    let s_hi = 1.0;
    for _ in 0..8 {
        let mut found = None;
        let n = SCAN_POINTS;
        for j in (0..n).rev() {
            let a = r + (hi - r) * j as f64 / n as f64;
            let a = if j == 0 { r + 1e-6 * (hi - r) } else { a };
            if op.det_sign(a, 1.0)?.0 != s_hi {
                found = Some(a);
                break;
            }
        }
        match found {
            Some(a) => match real_root_between(op, a, hi) {
                Some(x) if x > r => r = x,
                _ => break,
            },
            None => break,
        }
    }
    Some(r)
}

/// A real root in (a, b) where det T changes sign between a and b.
fn real_root_between(op: &HillOperator, a: f64, b: f64) -> Option<f64> {
    let (_, ref_log) = op.det_sign(a, 1.0)?;
    let value = |s: f64| {
        op.det_sign(s, 1.0)
            .map(|(sg, la)| sg * (la - ref_log).clamp(-700.0, 700.0).exp())
    };
    let (fa, fb) = (value(a)?, value(b)?);
    if fa.signum() == fb.signum() {
        return None;
    }
    // Orient so that f(lo) < 0 < f(hi).
    let (lo, hi, flo, fhi) = if fa < 0.0 {
        (a, b, fa, fb)
    } else {
        (b, a, fb, fa)
    };
    illinois(op, value, lo, hi, flo, fhi)
}

fn illinois(
    op: &HillOperator,
    value: impl Fn(f64) -> Option<f64>,
    lo: f64,
    hi: f64,
    flo: f64,
    fhi: f64,
) -> Option<f64> {
    // 1e-8 ω1 (≈ 1e-5 1/s): far below the exponents' accuracy (1e-3 1/s).
    let tol = dualrub_core::root::RootTolerance {
        x: 1e-8 * op.omega1().max(1.0),
        f: 0.0,
        max_evaluations: 100,
    };
    dualrub_core::root::illinois(|x| value(x).ok_or(()), lo, hi, flo, fhi, tol)
        .ok()
        .map(|br| br.best)
}

/// A real root of det T(σ) above `floor` and the bracket's upper end
/// (`det0`: det T(0) as (sign, log |det|)).
fn real_root_in(op: &HillOperator, det0: (f64, f64), floor: f64) -> Option<(f64, f64)> {
    // det T(σ) relative to |det T(0)|: sign · exp(log|det| − ref).
    let (s0, ref_log) = det0;
    let value = |s: f64| {
        op.det_sign(s, 1.0)
            .map(|(sg, la)| sg * (la - ref_log).clamp(-700.0, 700.0).exp())
    };
    let (mut lo, mut hi, mut flo, mut fhi);
    if s0 < 0.0 {
        // Odd count in (0, ∞): find σ_hi with det > 0.
        lo = 0.0;
        flo = -1.0;
        hi = floor.abs().max(1.0);
        fhi = value(hi)?;
        let mut n = 0;
        while fhi < 0.0 {
            lo = hi;
            flo = fhi;
            hi *= 2.0;
            fhi = value(hi)?;
            n += 1;
            if n > 40 {
                return None;
            }
        }
    } else if floor.is_finite() && floor < 0.0 {
        let f = value(floor)?;
        if f >= 0.0 {
            return None;
        }
        lo = floor;
        flo = f;
        hi = 0.0;
        fhi = 1.0;
    } else {
        return None;
    }
    let top = hi;
    Some((illinois(op, value, lo, hi, flo, fhi)?, top))
}
