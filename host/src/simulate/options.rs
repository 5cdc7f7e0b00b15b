//! Options of a simulation, their validation, and its errors.

use std::f64::consts::PI;

use dualrub_core::layout::Nh5;
use dualrub_core::Dims;

use super::dopri::StepError;
use super::{
    State, DEFAULT_ATOL, DEFAULT_MIN_WINDOW, DEFAULT_RTOL, DEFAULT_TRANSIENT,
    DEFAULT_WINDOW_REVOLUTIONS, MAX_HP_PHASES,
};

/// The default measurement window at LP speed `omega1` \[s\]:
/// max(0.5 s, 50 · 2π/ω1).
pub fn default_window(omega1: f64) -> f64 {
    if omega1 > 0.0 {
        DEFAULT_MIN_WINDOW.max(DEFAULT_WINDOW_REVOLUTIONS * 2.0 * PI / omega1)
    } else {
        DEFAULT_MIN_WINDOW
    }
}

/// Where the integration starts.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum InitialState {
    /// At rest: U = 0, U̇ = 0 (gravity and unbalance switched on at t = 0).
    #[default]
    Zero,
    /// The static deflection U = K̃⁻¹ Q_s, at rest.
    Static,
    /// A given state (U, U̇).
    State(State),
    /// The harmonic-balance solution at the (first) speed, from its
    /// condensed coefficient vector (x_h, y_h in the core's `cond_index`
    /// layout, length `NQ` = 122 for Nh = 5; e.g. `BranchPoint::u` of a sweep
    /// or `Workspace::condensed` after a solve): all 8 DOFs are recovered
    /// through the receptance and evaluated, with velocities, on the
    /// torus at (τ1, τ2) = (0, φ).
    Hbm(Vec<f64>),
}

/// Options of `simulate` and `simulate_stepped`.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateOptions {
    /// End of the integration \[s\], measured from the start of the final
    /// speed; `None`: `transient` + [`default_window`]`(ω1)`. Must exceed
    /// `transient`.
    pub t_end: Option<f64>,
    /// Transient discarded before the amplitudes are measured \[s\] (≥ 0).
    pub transient: f64,
    /// Relative tolerance of the step control, in [1e-13, 1e-2].
    pub rtol: f64,
    /// Absolute tolerance (m, rad, m/s, rad/s), in (0, 1e-3].
    pub atol: f64,
    /// Initial state.
    pub initial: InitialState,
    /// HP unbalance phase φ \[rad\]: the HP force is hp (cos(ω2 t + φ),
    /// sin(ω2 t + φ)). Finite.
    pub hp_phase: f64,
    /// Number of HP phases of the phase envelope (1..=64; see the module
    /// docs). 1 = the single physical response.
    pub hp_phases: u32,
    /// Accepted-step budget of each integration stage (≥ 1).
    pub max_steps: u64,
}

impl Default for SimulateOptions {
    fn default() -> Self {
        SimulateOptions {
            t_end: None,
            transient: DEFAULT_TRANSIENT,
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
            initial: InitialState::Zero,
            hp_phase: 0.0,
            hp_phases: 1,
            max_steps: 50_000_000,
        }
    }
}

impl SimulateOptions {
    /// The end time that applies at LP speed `omega1` \[s\].
    pub fn t_end_at(&self, omega1: f64) -> f64 {
        self.t_end
            .unwrap_or(self.transient + default_window(omega1))
    }

    /// Checks every option against its documented range (`omega1` is the
    /// final speed, for the default end time).
    pub fn validate(&self, omega1: f64) -> Result<(), SimulateError> {
        let bad = |name, value, requirement| {
            Err(SimulateError::InvalidOption {
                name,
                value,
                requirement,
            })
        };
        if !(self.transient.is_finite() && self.transient >= 0.0) {
            return bad("transient", self.transient, "must be finite and >= 0 s");
        }
        if let Some(t_end) = self.t_end {
            if !t_end.is_finite() {
                return bad("t_end", t_end, "must be finite");
            }
            if t_end <= self.transient {
                return bad(
                    "t_end",
                    t_end,
                    "must be greater than the transient (the measurement window is t_end - transient)",
                );
            }
        }
        let t_end = self.t_end_at(omega1);
        if t_end > 1e4 {
            return bad("t_end", t_end, "must be at most 1e4 s");
        }
        if !(self.rtol.is_finite() && (1e-13..=1e-2).contains(&self.rtol)) {
            return bad("rtol", self.rtol, "must be in [1e-13, 1e-2]");
        }
        if !(self.atol.is_finite() && self.atol > 0.0 && self.atol <= 1e-3) {
            return bad("atol", self.atol, "must be in (0, 1e-3]");
        }
        if !self.hp_phase.is_finite() {
            return bad("hp_phase", self.hp_phase, "must be finite");
        }
        if !(1..=MAX_HP_PHASES).contains(&self.hp_phases) {
            return bad("hp_phases", self.hp_phases as f64, "must be in 1..=64");
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0, "must be at least 1");
        }
        if let InitialState::State(s) = &self.initial {
            if let Some(v) = s.iter().find(|v| !v.is_finite()) {
                return bad("initial state", *v, "must be finite");
            }
        }
        if let InitialState::Hbm(u) = &self.initial {
            if u.len() != <Nh5 as Dims>::NQ {
                return bad(
                    "initial HBM vector length",
                    u.len() as f64,
                    "must be NQ = 122 (condensed x_h, y_h coefficients, Nh = 5)",
                );
            }
            if let Some(v) = u.iter().find(|v| !v.is_finite()) {
                return bad("initial HBM vector", *v, "must be finite");
            }
        }
        Ok(())
    }
}

/// Failures of a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulateError {
    /// An option or speed outside its documented range.
    #[error("simulate option `{name}` = {value}: {requirement}")]
    InvalidOption {
        /// The option's name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The integrator stopped.
    #[error("time integration at omega1 = {omega1} rad/s failed: {error}")]
    Integration {
        /// LP speed of the failing stage \[rad/s\].
        omega1: f64,
        /// The integrator's error.
        error: StepError,
    },
    /// A stage cannot fit the step budget (checked before any work).
    #[error("simulate option `{name}` = {value} s needs at least {steps:.3e} steps in one stage, more than the budget of {budget} (at most about {longest:.0} s per stage at this speed)")]
    StepBudget {
        /// The option (`t_end` or `transient`).
        name: &'static str,
        /// Its value \[s\].
        value: f64,
        /// Lower bound of the steps the stage needs.
        steps: f64,
        /// The budget per stage.
        budget: u64,
        /// The longest stage that can fit \[s\].
        longest: f64,
    },
    /// The solution grew without bound (see `DIVERGENCE_FACTOR`).
    #[error("the time integration diverged at t = {t} s (omega1 = {omega1} rad/s): {reason}")]
    Diverged {
        /// LP speed \[rad/s\].
        omega1: f64,
        /// Time of detection \[s\].
        t: f64,
        /// What grew.
        reason: String,
    },
    /// The HBM initial state could not be evaluated (the core rejected the
    /// speed or the model).
    #[error("HBM initial state at omega1 = {omega1} rad/s: {error}")]
    Hbm {
        /// LP speed \[rad/s\].
        omega1: f64,
        /// The core's error.
        error: dualrub_core::Error,
    },
}

pub(crate) fn check_speed(omega1: f64) -> Result<(), SimulateError> {
    if crate::speed::in_range(omega1) {
        Ok(())
    } else {
        Err(SimulateError::InvalidOption {
            name: "omega1",
            value: omega1,
            requirement: crate::speed::REQUIREMENT,
        })
    }
}
