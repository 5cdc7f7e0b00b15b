//! Newton's method (paper Eq. 22/23) on caller-supplied storage, with a
//! backtracking safeguard on ‖g‖∞. Never allocates, never panics.

use crate::error::Error;
use crate::lu;
use crate::scalar::Scalar;

/// A square nonlinear system g(x) = 0 with an analytic Jacobian.
pub trait NewtonSystem {
    /// Scalar of the unknowns.
    type Scalar: Scalar;
    /// Number of unknowns n.
    fn len(&self) -> usize;
    /// `true` when `len() == 0`.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Writes g(x) into `g` (length n).
    fn residual(&mut self, x: &[Self::Scalar], g: &mut [Self::Scalar]);
    /// Writes g(x) and the row-major Jacobian ∂g/∂x (n × n) into `g`, `jac`.
    fn residual_jacobian(
        &mut self,
        x: &[Self::Scalar],
        g: &mut [Self::Scalar],
        jac: &mut [Self::Scalar],
    );
}

/// Newton options. Build with [`NewtonOptions::default_for`] and adjust.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Iteration cap, 1..=1000. Default 50.
    pub max_iterations: u16,
    /// Stop when ‖ΔX‖∞ ≤ `step_tolerance` · max(‖X‖∞, `scale`);
    /// range (0, 1). Default 1e-11 for f64, 2e-5 for f32.
    pub step_tolerance: f64,
    /// Floor of the step test's reference magnitude \[m\], > 0. Default 1e-6 m.
    pub scale: f64,
    /// Maximum step halvings of the backtracking safeguard, 0..=30. Default 12.
    pub max_halvings: u8,
}

impl NewtonOptions {
    /// Defaults for scalar `S`.
    pub fn default_for<S: Scalar>() -> Self {
        let f32_like = S::EPSILON.to_f64() > 1e-10;
        NewtonOptions {
            max_iterations: 50,
            step_tolerance: if f32_like { 2e-5 } else { 1e-11 },
            scale: 1e-6,
            max_halvings: 12,
        }
    }

    /// Checks every option against its documented range.
    pub fn validate(&self) -> Result<(), Error> {
        if self.max_iterations == 0 || self.max_iterations > 1000 {
            return Err(Error::InvalidOption {
                name: "max_iterations",
                value: self.max_iterations as f64,
            });
        }
        if !(self.step_tolerance > 0.0 && self.step_tolerance < 1.0) {
            return Err(Error::InvalidOption {
                name: "step_tolerance",
                value: self.step_tolerance,
            });
        }
        if !(self.scale > 0.0 && self.scale.is_finite()) {
            return Err(Error::InvalidOption {
                name: "scale",
                value: self.scale,
            });
        }
        if self.max_halvings > 30 {
            return Err(Error::InvalidOption {
                name: "max_halvings",
                value: self.max_halvings as f64,
            });
        }
        Ok(())
    }
}

/// Outcome of a converged Newton solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonReport {
    /// Newton iterations (Jacobian factorisations) used.
    pub iterations: u16,
    /// Final ‖ΔX‖∞.
    pub step_norm: f64,
    /// ‖g‖∞ at the returned solution.
    pub residual_norm: f64,
}

/// Caller-supplied storage of a Newton solve of size n.
pub struct NewtonBuffers<'a, S> {
    /// Residual, length n.
    pub g: &'a mut [S],
    /// Step, length n.
    pub dx: &'a mut [S],
    /// Trial point, length n.
    pub trial: &'a mut [S],
    /// Jacobian / LU factors, length n².
    pub jac: &'a mut [S],
    /// Pivots, length n.
    pub piv: &'a mut [usize],
}

fn inf_norm<S: Scalar>(v: &[S]) -> S {
    let mut m = S::ZERO;
    for &x in v {
        let a = x.abs();
        if a > m || !a.is_finite() {
            m = a;
        }
    }
    m
}

fn all_finite<S: Scalar>(v: &[S]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Solves `sys(x) = 0` from the initial guess in `x` (overwritten with the
/// solution on success; on error `x` holds the last iterate).
///
/// Each iteration factorises the Jacobian once and takes the Newton step
/// Δ = −J⁻¹ g (Eq. 22), damped by Deuflhard's natural monotonicity test: a
/// trial x + tΔ is accepted when its simplified correction Δ̄ = −J⁻¹ g(x + tΔ)
/// (same factors) satisfies ‖Δ̄‖∞ ≤ (1 − t/4) ‖Δ‖∞, else t is halved. The test
/// is affine invariant, so the very different force scales of the harmonics
/// do not matter. After a full step, the simplified corrections are applied
/// as chord steps while they contract by at least 4× (each costs one
/// residual and one back-substitution instead of a factorisation).
/// Convergence (Eq. 23): the last applied step satisfies
/// ‖ΔX‖∞ ≤ `step_tolerance` · max(‖X‖∞, `scale`).
pub fn solve<Sys: NewtonSystem>(
    sys: &mut Sys,
    x: &mut [Sys::Scalar],
    buf: NewtonBuffers<'_, Sys::Scalar>,
    opts: &NewtonOptions,
) -> Result<NewtonReport, Error> {
    opts.validate()?;
    let n = sys.len();
    let check = |len: usize, expected: usize| {
        if len < expected {
            Err(Error::BufferSize {
                expected: expected as u32,
                found: len as u32,
            })
        } else {
            Ok(())
        }
    };
    check(x.len(), n)?;
    check(buf.g.len(), n)?;
    check(buf.dx.len(), n)?;
    check(buf.trial.len(), n)?;
    check(buf.jac.len(), n * n)?;
    check(buf.piv.len(), n)?;
    let (x, g, dx, trial) = (
        &mut x[..n],
        &mut buf.g[..n],
        &mut buf.dx[..n],
        &mut buf.trial[..n],
    );
    let (jac, piv) = (&mut buf.jac[..n * n], &mut buf.piv[..n]);
    if !all_finite(x) {
        return Err(Error::NonFinite { iteration: 0 });
    }
    let tol = opts.step_tolerance;
    let converged =
        |step: f64, x: &[Sys::Scalar]| step <= tol * inf_norm(x).to_f64().max(opts.scale);
    let mut step_norm = f64::INFINITY;
    let mut res_norm = f64::INFINITY;
    let quarter = Sys::Scalar::from_f64(0.25);
    for it in 0..opts.max_iterations {
        sys.residual_jacobian(x, g, jac);
        if !all_finite(g) || !all_finite(jac) {
            return Err(Error::NonFinite { iteration: it });
        }
        res_norm = inf_norm(g).to_f64();
        lu::factor(jac, n, piv).map_err(|_| Error::SingularJacobian { iteration: it })?;
        for (d, r) in dx.iter_mut().zip(g.iter()) {
            *d = -*r;
        }
        lu::solve(jac, n, piv, dx);
        if !all_finite(dx) {
            return Err(Error::NonFinite { iteration: it });
        }
        let dnorm = inf_norm(dx);
        if converged(dnorm.to_f64(), x) {
            for (xi, &d) in x.iter_mut().zip(dx.iter()) {
                *xi += d;
            }
            return finish(sys, x, g, it + 1, dnorm.to_f64());
        }
        // Damped step with the natural monotonicity test; `g` then holds
        // the simplified correction Δ̄ at the accepted trial point.
        let mut t = Sys::Scalar::ONE;
        let mut halvings = 0u8;
        let mut bar_norm;
        loop {
            for ((y, &xi), &d) in trial.iter_mut().zip(x.iter()).zip(dx.iter()) {
                *y = xi + t * d;
            }
            sys.residual(trial, g);
            let ok = all_finite(g);
            if ok {
                for v in g.iter_mut() {
                    *v = -*v;
                }
                lu::solve(jac, n, piv, g);
            }
            bar_norm = if ok && all_finite(g) {
                inf_norm(g)
            } else {
                Sys::Scalar::from_f64(f64::INFINITY)
            };
            if bar_norm <= (Sys::Scalar::ONE - quarter * t) * dnorm || halvings >= opts.max_halvings
            {
                break;
            }
            t *= Sys::Scalar::from_f64(0.5);
            halvings += 1;
        }
        if !bar_norm.is_finite() {
            return Err(Error::NonFinite { iteration: it });
        }
        x.copy_from_slice(trial);
        step_norm = (t * dnorm).to_f64();
        if converged(step_norm, x) {
            return finish(sys, x, dx, it + 1, step_norm);
        }
        if t != Sys::Scalar::ONE {
            continue;
        }
        // Chord steps with the current factors while they contract ≥ 4×.
        let mut prev = dnorm;
        let mut chords = 0;
        while bar_norm <= quarter * prev && chords < 4 {
            for (xi, &d) in x.iter_mut().zip(g.iter()) {
                *xi += d;
            }
            step_norm = bar_norm.to_f64();
            if converged(step_norm, x) {
                return finish(sys, x, dx, it + 1, step_norm);
            }
            prev = bar_norm;
            sys.residual(x, g);
            if !all_finite(g) {
                return Err(Error::NonFinite { iteration: it });
            }
            for v in g.iter_mut() {
                *v = -*v;
            }
            lu::solve(jac, n, piv, g);
            bar_norm = inf_norm(g);
            if !bar_norm.is_finite() {
                return Err(Error::NonFinite { iteration: it });
            }
            chords += 1;
        }
    }
    Err(Error::NoConvergence {
        iterations: opts.max_iterations,
        step_norm,
        residual_norm: res_norm,
    })
}

/// Evaluates ‖g‖∞ at the returned solution and builds the report.
fn finish<Sys: NewtonSystem>(
    sys: &mut Sys,
    x: &[Sys::Scalar],
    g: &mut [Sys::Scalar],
    iterations: u16,
    step_norm: f64,
) -> Result<NewtonReport, Error> {
    sys.residual(x, g);
    if !all_finite(g) || !all_finite(x) {
        return Err(Error::NonFinite {
            iteration: iterations,
        });
    }
    Ok(NewtonReport {
        iterations,
        step_norm,
        residual_norm: inf_norm(g).to_f64(),
    })
}
