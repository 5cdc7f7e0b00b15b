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
    fn residual_jacobian(&mut self, x: &[Self::Scalar], g: &mut [Self::Scalar], jac: &mut [Self::Scalar]);
}

/// Newton options. Build with [`NewtonOptions::default_for`] and adjust.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Iteration cap, 1..=1000. Default 50.
    pub max_iterations: u16,
    /// Stop when ‖ΔX‖∞ ≤ `step_tolerance` · max(‖X‖∞, `scale`);
    /// range (0, 1). Default 1e-11 for f64, 2e-5 for f32.
    pub step_tolerance: f64,
    /// Floor of the step test's reference magnitude [m], > 0. Default 1e-6 m.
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
    let (x, g, dx, trial) = (&mut x[..n], &mut buf.g[..n], &mut buf.dx[..n], &mut buf.trial[..n]);
    let (jac, piv) = (&mut buf.jac[..n * n], &mut buf.piv[..n]);
    if !all_finite(x) {
        return Err(Error::NonFinite { iteration: 0 });
    }
    let tol = opts.step_tolerance;
    let mut step_norm = f64::INFINITY;
    let mut res_norm;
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
        // Backtracking: accept the first t = 1, 1/2, ... that does not
        // increase ‖g‖∞; if none does, take the smallest step tried (the
        // rub force is only piecewise smooth, so a strict decrease test can
        // stall near a contact boundary).
        let mut t = Sys::Scalar::ONE;
        let half = Sys::Scalar::from_f64(0.5);
        let mut trial_norm;
        let mut halvings = 0u8;
        loop {
            for ((y, &xi), &d) in trial.iter_mut().zip(x.iter()).zip(dx.iter()) {
                *y = xi + t * d;
            }
            sys.residual(trial, g);
            trial_norm = if all_finite(g) {
                inf_norm(g).to_f64()
            } else {
                f64::INFINITY
            };
            if trial_norm <= res_norm || halvings >= opts.max_halvings {
                break;
            }
            t *= half;
            halvings += 1;
        }
        if !trial_norm.is_finite() {
            return Err(Error::NonFinite { iteration: it });
        }
        x.copy_from_slice(trial);
        step_norm = (t.abs() * inf_norm(dx)).to_f64();
        res_norm = trial_norm;
        let xnorm = inf_norm(x).to_f64().max(opts.scale);
        if step_norm <= tol * xnorm {
            return Ok(NewtonReport {
                iterations: it + 1,
                step_norm,
                residual_norm: res_norm,
            });
        }
        if it + 1 == opts.max_iterations {
            return Err(Error::NoConvergence {
                iterations: opts.max_iterations,
                step_norm,
                residual_norm: res_norm,
            });
        }
    }
    Err(Error::NoConvergence {
        iterations: opts.max_iterations,
        step_norm,
        residual_norm: f64::NAN,
    })
}
