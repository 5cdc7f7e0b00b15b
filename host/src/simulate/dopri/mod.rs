//! The Dormand–Prince 5(4) embedded Runge–Kutta pair ("DOPRI5") with
//! adaptive step-size control, for a fixed-size state `[f64; N]`.
//!
//! * Coefficients: Dormand & Prince, *J. Comput. Appl. Math.* 6 (1980) 19–26
//!   (the 5th-order solution is propagated — local extrapolation — and the
//!   embedded 4th-order one only estimates the error). The last stage is
//!   evaluated at the new point, so it is reused as the first stage of the
//!   next step (FSAL): 6 right-hand-side evaluations per accepted step.
//! * Error norm: root mean square over the components of
//!   `err_i / (atol + rtol · max(|y_i|, |y_new_i|))`; a step is accepted when
//!   the norm is ≤ 1.
//! * Step control: the PI ("Gustafsson") controller of Hairer's `DOPRI5`
//!   (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4 and the code
//!   `dopri5.f`): `h_new = h · clamp(0.9 · err^−(0.2−0.75β) · err_old^β,
//!   0.2, 10)` with β = 0.04. The integral part keeps the step smooth when the
//!   step is limited by *stability* rather than accuracy (which happens for
//!   stiff but well-separated modes such as the rotor's 3.6·10⁴ rad/s tilting
//!   mode): a plain controller there oscillates with many rejections. After
//!   a rejection the step may not grow on the next step.
//! * Output: a callback after every accepted step receives both end points
//!   (time, state, derivative), enough for cubic Hermite interpolation
//!   inside the step (see [`hermite`]).

/// A first-order system `y' = f(t, y)` of fixed dimension `N`.
pub trait System<const N: usize> {
    /// Writes `f(t, y)` into `dy`.
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]);
}

/// Why an integration stopped early.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The controller asked for a step below `h_min` (the problem is too
    /// stiff for an explicit method, or the tolerances are unreachable).
    #[error("step size {h:e} s fell below the minimum {h_min:e} s at t = {t} s")]
    StepTooSmall {
        /// Time reached \[s\].
        t: f64,
        /// The rejected step \[s\].
        h: f64,
        /// The minimum step \[s\].
        h_min: f64,
    },
    /// The step budget was exhausted.
    #[error("step budget of {max_steps} steps exhausted at t = {t} s")]
    TooManySteps {
        /// Time reached \[s\].
        t: f64,
        /// The budget.
        max_steps: u64,
    },
    /// The caller's stop condition held after an accepted step
    /// ([`Dopri5::integrate_until`]).
    #[error("stopped at t = {t} s")]
    Stopped {
        /// Time of the step end where the condition held \[s\].
        t: f64,
    },
    /// The state or its derivative became NaN or infinite.
    #[error("the state became non-finite at t = {t} s")]
    NonFinite {
        /// Time of the last finite state \[s\].
        t: f64,
    },
}

/// Counters of an integrator (cumulative over all calls of
/// [`Dopri5::integrate`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
}

/// One accepted step, passed to the observer of [`Dopri5::integrate`].
#[derive(Debug, Clone, Copy)]
pub struct Step<'a, const N: usize> {
    /// Start time \[s\].
    pub t0: f64,
    /// State at `t0`.
    pub y0: &'a [f64; N],
    /// Derivative at `t0`.
    pub f0: &'a [f64; N],
    /// End time \[s\].
    pub t1: f64,
    /// State at `t1`.
    pub y1: &'a [f64; N],
    /// Derivative at `t1`.
    pub f1: &'a [f64; N],
}

/// Cubic Hermite interpolation of one component at `s ∈ [0, 1]` of a step of
/// length `h` from values `(y0, y1)` and derivatives `(f0, f1)` (error
/// O(h⁴) for a smooth solution).
#[inline]
pub fn hermite(s: f64, h: f64, y0: f64, f0: f64, y1: f64, f1: f64) -> f64 {
    let s2 = s * s;
    let s3 = s2 * s;
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    h00 * y0 + h10 * h * f0 + h01 * y1 + h11 * h * f1
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order weights minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Controller constants (Hairer's `dopri5.f` defaults).
const SAFETY: f64 = 0.9;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;

/// Tolerances and limits of [`Dopri5`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (> 0).
    pub rtol: f64,
    /// Absolute tolerance, in the units of every state component (> 0).
    pub atol: f64,
    /// Largest step \[s\] (> 0; `f64::INFINITY` for none).
    pub h_max: f64,
    /// Smallest step \[s\] before [`StepError::StepTooSmall`] (≥ 0).
    pub h_min: f64,
    /// Accepted-step budget per [`Dopri5::integrate`] call.
    pub max_steps: u64,
}

impl Default for Tolerances {
    /// `rtol = 1e-8`, `atol = 1e-12`, no step cap, `h_min = 1e-14`,
    /// 10⁸ steps.
    fn default() -> Self {
        Tolerances {
            rtol: 1e-8,
            atol: 1e-12,
            h_max: f64::INFINITY,
            h_min: 1e-14,
            max_steps: 100_000_000,
        }
    }
}

/// Adaptive DOPRI5 integrator state: the tolerances, the step size carried
/// from one call to the next, the FSAL derivative, the PI-controller memory
/// and the counters.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    tol: Tolerances,
    /// Proposed next step (0 = choose one at the next call).
    h: f64,
    /// Error norm of the last accepted step (PI memory).
    err_old: f64,
    /// f(t, y) at the current point, valid when `fsal_valid`.
    f: [f64; N],
    fsal_t: f64,
    fsal_y: [f64; N],
    fsal_valid: bool,
    counters: Counters,
}

impl<const N: usize> Dopri5<N> {
    /// A new integrator (the tolerances are not validated here; callers
    /// check them).
    pub fn new(tol: Tolerances) -> Self {
        Dopri5 {
            tol,
            h: 0.0,
            err_old: 1e-4,
            f: [0.0; N],
            fsal_t: f64::NAN,
            fsal_y: [0.0; N],
            fsal_valid: false,
            counters: Counters::default(),
        }
    }

    /// The tolerances.
    pub fn tolerances(&self) -> &Tolerances {
        &self.tol
    }

    /// Cumulative counters.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// The step the controller proposes next \[s\] (0 before the first step).
    pub fn proposed_step(&self) -> f64 {
        self.h
    }

    /// Changes the step cap (e.g. for a new forcing frequency).
    pub fn set_h_max(&mut self, h_max: f64) {
        self.tol.h_max = h_max;
    }

    /// Forgets the FSAL derivative (call after the right-hand side changes,
    /// e.g. a new speed: the next call re-evaluates f at its start). The
    /// step size is kept.
    pub fn invalidate(&mut self) {
        self.fsal_valid = false;
    }

    fn error_norm(&self, y: &[f64; N], y_new: &[f64; N], err: &[f64; N]) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let sc = self.tol.atol + self.tol.rtol * y[i].abs().max(y_new[i].abs());
            let e = err[i] / sc;
            sum += e * e;
        }
        (sum / N as f64).sqrt()
    }

    /// Hairer's starting-step heuristic (`hinit` of `dopri5.f`).
    fn initial_step<S: System<N>>(&mut self, sys: &S, t: f64, y: &[f64; N], span: f64) -> f64 {
        let (atol, rtol) = (self.tol.atol, self.tol.rtol);
        let mut dnf = 0.0;
        let mut dny = 0.0;
        for i in 0..N {
            let sk = atol + rtol * y[i].abs();
            dnf += (self.f[i] / sk).powi(2);
            dny += (y[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * (dny / dnf).sqrt()
        };
        h = h.min(self.tol.h_max).min(span);
        let mut y1 = [0.0; N];
        for i in 0..N {
            y1[i] = y[i] + h * self.f[i];
        }
        let mut f1 = [0.0; N];
        sys.rhs(t + h, &y1, &mut f1);
        self.counters.evaluations += 1;
        let mut der2 = 0.0;
        for i in 0..N {
            let sk = atol + rtol * y[i].abs();
            der2 += ((f1[i] - self.f[i]) / sk).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        (100.0 * h).min(h1).min(self.tol.h_max).min(span)
    }

    /// Integrates from `(t, y)` to exactly `t_end` (≥ t), updating `t` and
    /// `y` in place, calling `observe` after every accepted step.
    ///
    /// The step size and the PI memory carry over between calls, so a long
    /// integration may be split into stages (e.g. transient and measurement
    /// window) at no cost; call [`Dopri5::invalidate`] between calls if the
    /// system changed.
    pub fn integrate<S, F>(
        &mut self,
        sys: &S,
        t: &mut f64,
        y: &mut [f64; N],
        t_end: f64,
        observe: F,
    ) -> Result<(), StepError>
    where
        S: System<N>,
        F: FnMut(&Step<'_, N>),
    {
        self.integrate_until(sys, t, y, t_end, observe, |_| false)
    }

    /// [`Dopri5::integrate`] that stops with [`StepError::Stopped`] after
    /// the first accepted step whose end state satisfies `stop` (`t`, `y`
    /// are then that step's end).
    pub fn integrate_until<S, F, G>(
        &mut self,
        sys: &S,
        t: &mut f64,
        y: &mut [f64; N],
        t_end: f64,
        mut observe: F,
        mut stop: G,
    ) -> Result<(), StepError>
    where
        S: System<N>,
        F: FnMut(&Step<'_, N>),
        G: FnMut(&[f64; N]) -> bool,
    {
        if t_end <= *t {
            return Ok(());
        }
        if !(self.fsal_valid && self.fsal_t == *t && self.fsal_y == *y) {
            sys.rhs(*t, y, &mut self.f);
            self.counters.evaluations += 1;
        }
        if !finite(y) || !finite(&self.f) {
            return Err(StepError::NonFinite { t: *t });
        }
        if self.h <= 0.0 {
            self.h = self.initial_step(sys, *t, y, t_end - *t);
        }
        let mut k2 = [0.0; N];
        let mut k3 = [0.0; N];
        let mut k4 = [0.0; N];
        let mut k5 = [0.0; N];
        let mut k6 = [0.0; N];
        let mut k7 = [0.0; N];
        let mut ys = [0.0; N];
        let mut y_new = [0.0; N];
        let mut err = [0.0; N];
        let mut steps = 0u64;
        let mut last_rejected = false;
        loop {
            let remaining = t_end - *t;
            // Land exactly on t_end; avoid a sliver step just before it.
            let mut h = self.h.min(self.tol.h_max);
            let last = h >= remaining * (1.0 - 1e-12) || h * 1.01 >= remaining;
            if last {
                h = remaining;
            }
            if h < self.tol.h_min && !last {
                return Err(StepError::StepTooSmall {
                    t: *t,
                    h,
                    h_min: self.tol.h_min,
                });
            }
            if steps >= self.tol.max_steps {
                return Err(StepError::TooManySteps {
                    t: *t,
                    max_steps: self.tol.max_steps,
                });
            }
            let k1 = &self.f;
            for i in 0..N {
                ys[i] = y[i] + h * A21 * k1[i];
            }
            sys.rhs(*t + C2 * h, &ys, &mut k2);
            for i in 0..N {
                ys[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            sys.rhs(*t + C3 * h, &ys, &mut k3);
            for i in 0..N {
                ys[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            sys.rhs(*t + C4 * h, &ys, &mut k4);
            for i in 0..N {
                ys[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            sys.rhs(*t + C5 * h, &ys, &mut k5);
            for i in 0..N {
                ys[i] = y[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            let t_new = if last { t_end } else { *t + h };
            sys.rhs(t_new, &ys, &mut k6);
            for i in 0..N {
                y_new[i] = y[i]
                    + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
            }
            sys.rhs(t_new, &y_new, &mut k7);
            self.counters.evaluations += 6;
            for i in 0..N {
                err[i] = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            }
            let e = self.error_norm(y, &y_new, &err);
            if !e.is_finite() {
                // Overflow in a trial stage: treat as a hard rejection.
                self.counters.rejected += 1;
                last_rejected = true;
                self.h = h * FAC_MIN;
                if self.h < self.tol.h_min {
                    return Err(StepError::NonFinite { t: *t });
                }
                continue;
            }
            let fac11 = e.powf(EXPO1);
            if e <= 1.0 {
                // Accept.
                let fac =
                    (fac11 / self.err_old.powf(BETA) / SAFETY).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                let mut h_new = h / fac;
                if last_rejected {
                    h_new = h_new.min(h);
                }
                self.err_old = e.max(1e-4);
                let t0 = *t;
                observe(&Step {
                    t0,
                    y0: y,
                    f0: &self.f,
                    t1: t_new,
                    y1: &y_new,
                    f1: &k7,
                });
                *t = t_new;
                *y = y_new;
                self.f = k7;
                self.counters.accepted += 1;
                steps += 1;
                last_rejected = false;
                // Keep the proposal of a normal step even when the last step
                // was shortened to land on t_end.
                if !last || h_new < self.h {
                    self.h = h_new;
                }
                if stop(y) {
                    self.fsal_valid = false;
                    return Err(StepError::Stopped { t: *t });
                }
                if last {
                    self.fsal_t = *t;
                    self.fsal_y = *y;
                    self.fsal_valid = true;
                    return Ok(());
                }
            } else {
                self.counters.rejected += 1;
                last_rejected = true;
                self.h = h / (fac11 / SAFETY).min(1.0 / FAC_MIN);
            }
        }
    }
}

fn finite<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests;
