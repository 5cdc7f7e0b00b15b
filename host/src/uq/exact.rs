//! The nominal curve at the solver's accuracy.
//!
//! `PaiLayout::sample` finds ρ at each angle sample on a spline through
//! the sweep's path points (and, where the rotor does not rub, through the
//! linear response's knots). That interpolation is good to ~1e-4 relative
//! (e.g. 8.4e-5 at 770 rad/s in the linear range), the noise level every
//! sample shares. The nominal curve written to `bounds.csv` is compared by
//! users with `dualrub solve`, so it is not interpolated: at every angle
//! sample the intersection of the ray with the response is solved with
//! [`dualrub_core::solve()`] itself (a secant root in ρ of
//! r_ray(ρ) − r_solve(ω_ray(ρ)), started on the spline's ρ, each solve
//! warm-started on the nearest path point of the nominal sweep so that it
//! stays on the same branch inside a hysteresis loop).

use dualrub_core::{solve, Guess, NewtonOptions, Workspace64};
use rayon::prelude::*;

use super::Nominal;
use crate::continuation::BranchPoint;
use crate::error::HostError;

/// Relative residual |r_ray − r_solve| / r at which a ray root is accepted.
pub const EXACT_RTOL: f64 = 1e-9;

/// Secant iterations per angle sample before the best iterate is kept.
const MAX_SECANT: usize = 8;

/// The nominal curve of one rotor by direct solves.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactRho {
    /// ρ at every angle sample.
    pub rho: Vec<f64>,
    /// Largest relative residual |r − r_solve(ω)| / r_solve(ω) at the
    /// solved samples.
    pub residual: f64,
    /// Samples where `solve` has no regular solution at the ray's speed
    /// (a fold tip, where the Jacobian at fixed ω is singular): they keep
    /// the interpolated ρ.
    pub unsolved: usize,
}

/// ρ of the nominal curve of rotor `k` (0 = r_h, 1 = r_l) at every angle
/// sample by direct solves ([`ExactRho`]).
pub fn exact_rho(nom: &Nominal, k: usize) -> Result<ExactRho, HostError> {
    let l = &nom.layouts[k];
    let spline = &nom.rho[k];
    let pts = &nom.branch.points;
    let a = l.a_scale;
    let amp = |p: &BranchPoint| if k == 0 { p.r_h } else { p.r_l };
    let chunk = 256;
    let parts: Vec<Result<ExactRho, HostError>> = (0..l.len())
        .collect::<Vec<_>>()
        .par_chunks(chunk)
        .map(|js| {
            let mut ws = Box::new(Workspace64::new());
            let opts = NewtonOptions::default_for::<f64>();
            let mut out = Vec::with_capacity(js.len());
            let mut worst: f64 = 0.0;
            let mut unsolved = 0;
            for &j in js {
                let rho0 = spline[j];
                let (w0, r0) = l.to_cartesian(j, rho0);
                // The nearest path point (scaled plane) picks the branch.
                let near = pts
                    .iter()
                    .min_by(|p, q| {
                        let d = |b: &BranchPoint| (b.omega1 - w0).hypot(a * (amp(b) - r0));
                        d(p).total_cmp(&d(q))
                    })
                    .ok_or_else(|| HostError::Pai {
                        message: "the nominal sweep has no points".into(),
                    })?;
                let mut f = |rho: f64| -> Option<(f64, f64)> {
                    let (w, r) = l.to_cartesian(j, rho);
                    let guess = if near.in_contact && near.u.len() == ws.condensed().len() {
                        ws.condensed_mut().copy_from_slice(&near.u);
                        Guess::Current
                    } else {
                        Guess::Linear
                    };
                    let s = solve(&nom.model, &mut ws, w, guess, &opts).ok()?;
                    let rs = if k == 0 { s.r_h } else { s.r_l };
                    Some((r - rs, rs))
                };
                let Some((mut f0, mut rs0)) = f(rho0) else {
                    unsolved += 1;
                    out.push(rho0);
                    continue;
                };
                let mut x0 = rho0;
                let mut best = (f0.abs() / rs0.abs().max(f64::MIN_POSITIVE), x0);
                if best.0 > EXACT_RTOL {
                    let mut x1 = rho0 * (1.0 + 1e-6) + 1e-9;
                    let Some((mut f1, mut rs1)) = f(x1) else {
                        worst = worst.max(best.0);
                        out.push(best.1);
                        continue;
                    };
                    for _ in 0..MAX_SECANT {
                        let e1 = f1.abs() / rs1.abs().max(f64::MIN_POSITIVE);
                        if e1 < best.0 {
                            best = (e1, x1);
                        }
                        if e1 <= EXACT_RTOL || f1 == f0 {
                            break;
                        }
                        let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
                        if !x2.is_finite() || x2 <= 0.0 {
                            break;
                        }
                        (x0, f0, rs0) = (x1, f1, rs1);
                        let Some(v) = f(x2) else { break };
                        x1 = x2;
                        (f1, rs1) = v;
                    }
                    let _ = rs0;
                }
                worst = worst.max(best.0);
                out.push(best.1);
            }
            Ok(ExactRho {
                rho: out,
                residual: worst,
                unsolved,
            })
        })
        .collect();
    let mut e = ExactRho {
        rho: Vec::with_capacity(l.len()),
        residual: 0.0,
        unsolved: 0,
    };
    for p in parts {
        let p = p?;
        e.rho.extend(p.rho);
        e.residual = e.residual.max(p.residual);
        e.unsolved += p.unsolved;
    }
    Ok(e)
}

/// The nominal ρ of rotor `k`: solved on the model when available.
pub fn nominal_rho(res: &super::UqResult, k: usize) -> &[f64] {
    let n = &res.nominal;
    if n.rho_solve[k].len() == n.rho[k].len() {
        &n.rho_solve[k]
    } else {
        &n.rho[k]
    }
}
