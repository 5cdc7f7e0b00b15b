//! A time integration of the rotor that can change speed on the way, and
//! its initial states (rest, static deflection, a given state, an HBM
//! solution).

use std::f64::consts::PI;

use dualrub_core::amplitude::deflection;
use dualrub_core::layout::{Nh5, NDOF};
use dualrub_core::{Dims, RotorModel, Workspace64};

use super::dopri::{Counters, Dopri5, StepError, Tolerances};
use super::options::check_speed;
use super::peaks::{PeakTracker, ROTORS};
use super::{
    Amplitudes, InitialState, RotorSystem, SimulateError, SimulateOptions, State,
    DIVERGENCE_FACTOR, NSTATE,
};

/// A time integration of the rotor that can change speed on the way: the
/// state, the forcing phases and the integrator's step size carry over
/// (a step of the speed, as in a run-up or run-down test).
#[derive(Debug, Clone)]
pub struct Simulator {
    /// Divergence limit of the radial displacements \[m\].
    limit: f64,
    pub(super) sys: RotorSystem,
    pub(super) ig: Dopri5<NSTATE>,
    pub(super) t: f64,
    pub(super) y: State,
}

impl Simulator {
    /// Starts at LP speed `omega1`, t = 0, from `opts.initial`, with HP
    /// phase `hp_phase` and the tolerances of `opts` (the other fields of
    /// `opts` are not used here).
    pub fn new(
        model: &RotorModel,
        omega1: f64,
        hp_phase: f64,
        opts: &SimulateOptions,
    ) -> Result<Self, SimulateError> {
        check_speed(omega1)?;
        opts.validate(omega1)?;
        if !hp_phase.is_finite() {
            return Err(SimulateError::InvalidOption {
                name: "hp_phase",
                value: hp_phase,
                requirement: "must be finite",
            });
        }
        let sys = RotorSystem::new(model, omega1, hp_phase);
        let y = initial_state(model, omega1, hp_phase, &opts.initial)?;
        let tol = Tolerances {
            rtol: opts.rtol,
            atol: opts.atol,
            h_max: step_cap(omega1, model.lambda()),
            h_min: 1e-12,
            max_steps: opts.max_steps,
        };
        Ok(Simulator {
            limit: DIVERGENCE_FACTOR * model.params().delta,
            sys,
            ig: Dopri5::new(tol),
            t: 0.0,
            y,
        })
    }

    /// Changes the LP speed now (phases continuous, see
    /// [`RotorSystem::set_speed_at`]).
    pub fn set_speed(&mut self, omega1: f64) -> Result<(), SimulateError> {
        check_speed(omega1)?;
        self.sys.set_speed_at(self.t, omega1);
        // Same integrator state apart from the cap; f is re-evaluated at
        // the next call (the right-hand side changed).
        self.ig.set_h_max(step_cap(omega1, self.sys.model.lambda()));
        self.ig.invalidate();
        Ok(())
    }

    /// Integrates for `duration` seconds (≥ 0).
    pub fn advance(&mut self, duration: f64) -> Result<(), SimulateError> {
        self.run(duration, None)
    }

    /// Integrates for `duration` seconds and returns the radial maxima over
    /// that window (including its start point).
    pub fn measure(&mut self, duration: f64) -> Result<Amplitudes, SimulateError> {
        let mut peaks = PeakTracker::default();
        for (r, &[ix, iy]) in ROTORS.iter().enumerate() {
            peaks.r2[r] = self.y[ix].powi(2) + self.y[iy].powi(2);
        }
        self.run(duration, Some(&mut peaks))?;
        Ok(peaks.amplitudes())
    }

    fn run(&mut self, duration: f64, peaks: Option<&mut PeakTracker>) -> Result<(), SimulateError> {
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(SimulateError::InvalidOption {
                name: "duration",
                value: duration,
                requirement: "must be finite and >= 0 s",
            });
        }
        let t_end = self.t + duration;
        let omega1 = self.sys.omega1;
        let limit2 = self.limit * self.limit;
        let grown = |y: &State| {
            ROTORS.iter().any(|&[ix, iy]| {
                let r2 = y[ix] * y[ix] + y[iy] * y[iy];
                r2.is_nan() || r2 > limit2
            })
        };
        let res = match peaks {
            Some(p) => self.ig.integrate_until(
                &self.sys,
                &mut self.t,
                &mut self.y,
                t_end,
                |s| p.observe(s),
                grown,
            ),
            None => {
                self.ig
                    .integrate_until(&self.sys, &mut self.t, &mut self.y, t_end, |_| {}, grown)
            }
        };
        res.map_err(|error| match error {
            StepError::Stopped { t } => {
                let r = |[ix, iy]: [usize; 2]| self.y[ix].hypot(self.y[iy]);
                SimulateError::Diverged {
                    omega1,
                    t,
                    reason: format!(
                        "r_l = {:.3e} m, r_h = {:.3e} m, beyond {DIVERGENCE_FACTOR} × the clearance delta ({:.3e} m)",
                        r(ROTORS[0]),
                        r(ROTORS[1]),
                        self.limit
                    ),
                }
            }
            StepError::NonFinite { t } => SimulateError::Diverged {
                omega1,
                t,
                reason: "the state became non-finite".into(),
            },
            error => SimulateError::Integration { omega1, error },
        })
    }

    /// Current time \[s\] (from the start of the simulation).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Current state (U, U̇).
    pub fn state(&self) -> &State {
        &self.y
    }

    /// Current LP speed \[rad/s\].
    pub fn omega1(&self) -> f64 {
        self.sys.omega1
    }

    /// Forcing phases (φ1, φ2) now \[rad\].
    pub fn phases(&self) -> (f64, f64) {
        self.sys.phases(self.t)
    }

    /// Integrator counters so far.
    pub fn counters(&self) -> Counters {
        self.ig.counters()
    }
}

/// ≥ 16 steps per period of the fastest forcing.
pub(super) fn step_cap(omega1: f64, lambda: f64) -> f64 {
    let w = omega1.max(lambda * omega1);
    if w > 0.0 {
        PI / (8.0 * w)
    } else {
        f64::INFINITY
    }
}

/// The state (U, U̇) of `initial` at t = 0 and phases (0, `hp_phase`).
pub(super) fn initial_state(
    model: &RotorModel,
    omega1: f64,
    hp_phase: f64,
    initial: &InitialState,
) -> Result<State, SimulateError> {
    let mut y = [0.0; NSTATE];
    match initial {
        InitialState::Zero => {}
        InitialState::State(s) => y = *s,
        InitialState::Static => {
            let u = model
                .k_total()
                .lu()
                .solve(&model.gravity)
                .expect("a validated model has a regular stiffness matrix");
            y[..NDOF].copy_from_slice(u.as_slice());
        }
        InitialState::Hbm(cond) => {
            let (u, v) = hbm_state(model, omega1, cond, 0.0, hp_phase)
                .map_err(|error| SimulateError::Hbm { omega1, error })?;
            y[..NDOF].copy_from_slice(&u);
            y[NDOF..].copy_from_slice(&v);
        }
    }
    Ok(y)
}

/// Displacements and velocities of the HBM solution with condensed
/// coefficients `cond` at LP speed `omega1`, on the torus at (τ1, τ2).
///
/// All 8 DOFs are recovered from the condensed (x_h, y_h) coefficients
/// through the receptance (`Workspace::recover_dofs`), then synthesised in
/// (x, y) pairs by the core ([`dualrub_core::amplitude::deflection`]):
/// U = a0 + Σ a_k cos θ_k + b_k sin θ_k, θ_k = k1 τ1 + k2 τ2, and
/// U̇ = ω1 ∂U/∂τ1 + ω2 ∂U/∂τ2.
pub fn hbm_state(
    model: &RotorModel,
    omega1: f64,
    cond: &[f64],
    tau1: f64,
    tau2: f64,
) -> Result<([f64; NDOF], [f64; NDOF]), dualrub_core::Error> {
    const NX: usize = <Nh5 as Dims>::NX;
    let mut ws = Box::new(Workspace64::new());
    ws.prepare(model, omega1)?;
    let dst = ws.condensed_mut();
    let n = dst.len().min(cond.len());
    dst[..n].copy_from_slice(&cond[..n]);
    let mut coefs = [[0.0; NX]; NDOF];
    let dofs: [usize; NDOF] = core::array::from_fn(|d| d);
    ws.recover_dofs(dofs, coefs.each_mut().map(|c| &mut c[..]));
    let omega2 = model.lambda() * omega1;
    let mut u = [0.0; NDOF];
    let mut v = [0.0; NDOF];
    for (pair, c) in coefs.chunks_exact(2).enumerate() {
        let (w, dw) = deflection(<Nh5 as Dims>::SET, &[&c[0][..], &c[1][..]], tau1, tau2);
        for q in 0..2 {
            u[2 * pair + q] = w[q];
            v[2 * pair + q] = omega1 * dw[q][0] + omega2 * dw[q][1];
        }
    }
    Ok((u, v))
}
