//! Time integration of the full 8-DOF equation of motion (`docs/model.md` §1),
//! as an independent check of the harmonic-balance steady states:
//!
//! ```text
//! M Ü + C̃(ω1) U̇ + K̃ U = Q_s + Q_u(t) − F(U),   C̃ = C + ω1 G1 + ω2 G2,  K̃ = K + K_int
//! Q_u = [lp cos φ1, lp sin φ1, 0, 0, hp cos φ2, hp sin φ2, 0, 0],  φ1' = ω1, φ2' = ω2 = λ ω1
//! ```
//!
//! with the rub force F acting on (x_h, y_h) ([`RotorModel::rub_force`]), as
//! the first-order system of 16 states y = (U, U̇) ([`RotorSystem`]).
//!
//! ## Integrator and step control
//!
//! [`dopri`]: the adaptive Dormand–Prince 5(4) pair with a PI step-size
//! controller, implemented here (≈ 430 lines with docs, tested on problems with
//! exact solutions). Why adaptive and explicit:
//!
//! * The highest natural frequency of the reference rotor,
//!   √(max eig M⁻¹K̃), is 3.58·10⁴ rad/s (the HP/LP tilting mode through the
//!   stiff inter-shaft bearing; damped eigenvalue ≈ −3.0·10³ ± 3.56·10⁴ i,
//!   damping ratio 0.084). The rub contact (K_c = 10⁸ N/m on the 25 kg HP
//!   rotor, √(K_c/m_h) = 2·10³ rad/s) adds stiffness only to the HP
//!   translations: with full contact the undamped spectrum goes from
//!   {1.05, 3.32, 7.51, 35.80}·10³ to {1.44, 3.74, 7.51, 35.80}·10³ rad/s —
//!   it does **not** raise the highest frequency. DOPRI5's stability
//!   region reaches |hλ| ≈ 2.6 in the direction of that eigenvalue, so an
//!   explicit step up to ≈ 7.3·10⁻⁵ s is stable (≈ 80 steps per revolution
//!   at 1100 rad/s) — no need for an implicit method.
//! * The contact switches on and off at r_h = δ: the force is continuous
//!   but its derivative jumps. A fixed-step method loses its order at each
//!   crossing; the embedded error estimate of DOPRI5 detects the kink and
//!   shortens the steps around it (a few rejected steps per crossing),
//!   without locating events explicitly. A fixed RK4 step from the highest
//!   frequency (h ≈ 2.8/3.6·10⁴ s, 4 evaluations) would cost about the same
//!   per second simulated but has no error control at the kinks.
//! * Measured at 1100 rad/s (rubbing), 1.5 s simulated: rtol = 10⁻³…10⁻⁵
//!   all give ≈ 2.2·10⁴ steps (h ≈ 6.9·10⁻⁵ s: the stability limit; the PI
//!   controller keeps rejections at ≈ 6 %); rtol = 10⁻⁶ (default) 3.1·10⁴
//!   steps; 10⁻⁸ 8.1·10⁴; 10⁻¹⁰ 2.1·10⁵. r_h differs from the 10⁻¹⁰ result
//!   by 4·10⁻⁶, 3·10⁻⁷, 3·10⁻⁸ (relative) at rtol 10⁻³, 10⁻⁶, 10⁻⁸.
//!
//! The step is capped at `π / (8 max(ω1, ω2))` (≥ 16 steps per forcing
//! period) so that the radial maxima between steps are always resolved.
//!
//! ## Amplitudes
//!
//! After a transient `transient`, r_l = max √(x_l² + y_l²) and r_h =
//! max √(x_h² + y_h²) over the window `[transient, t_end]` (static sag
//! included). Inside each step the deflection is a cubic Hermite
//! interpolant of the end positions and velocities (both are states); where
//! d(r²)/dt changes sign from + to − inside a step, the maximum is located by
//! golden-section search (interpolation error O(h⁴) ≈ 10⁻⁷ relative).
//!
//! ### Torus maximum versus time maximum (phase envelope)
//!
//! The harmonic-balance amplitude is the maximum over the whole torus
//! (τ1, τ2) ∈ [0, 2π)² (Eq. 26). A time history only visits the line
//! τ1 = ω1 t, τ2 = ω2 t + φ (φ = HP unbalance phase). For incommensurate
//! ω1, ω2 that line is dense and a long window approaches the torus
//! maximum. But the reference speed ratio λ = 1.2 = 6/5 is **rational**: the
//! response is periodic with period 5 · 2π/ω1 and the line closes into 5
//! parallel segments 2π/5 apart in τ2 — a longer window adds nothing, and
//! the time maximum can stay up to ≈ 2.5 % below the torus maximum,
//! depending on φ and the speed (measured on HBM solutions: −0.7 % at
//! 600 rad/s, −1.0 % at 1050 rad/s, < 0.1 % at 880 rad/s, for φ = 0).
//! [`SimulateOptions::hp_phases`] = n > 1 runs n integrations with HP
//! unbalance phases φ_j = φ + 2π j/(q n) (λ = p/q in lowest terms, q = 1 if
//! λ is not a ratio of integers ≤ 1000) and reports the largest amplitudes
//! — the maximum over n·q equally spaced lines of the torus; n = 5 brings it
//! within ≈ 0.1 % of the torus maximum (measured on HBM solutions at 600 …
//! 1200 rad/s). The default n = 1 is the physical
//! response of the model as written (both unbalance phases 0 at t = 0).
//!
//! ## Defaults
//!
//! * `transient` = 1 s. The least damped modes decay at ≈ 31–36 s⁻¹ (full
//!   contact / no contact, every speed up to 1500 rad/s), so after 1 s a
//!   modal transient is down by e⁻³¹ ≈ 10⁻¹⁴; near folds of the response
//!   curve the approach is slower; measured, the amplitudes after 1 s and
//!   after 2 s differ by < 10⁻⁵ (relative) at 600 … 1200 rad/s and at
//!   1111 rad/s, 3 rad/s from the folds of the hysteresis band.
//! * window `t_end − transient` = max(0.5 s, 50 LP revolutions)
//!   ([`default_window`]): ≥ 10 common periods (5 LP revolutions each) of
//!   the λ = 6/5 response at any speed, so the time maximum is complete up
//!   to the interpolation error; for an irrational λ the 50 revolutions lay
//!   50 segments of the line across τ2 (typical spacing 2π/50, finer than
//!   the 25 lines of the 5-phase envelope at λ = 6/5).
//! * `rtol` = 10⁻⁶, `atol` = 10⁻¹⁰ (SI units of every state: m, rad, m/s,
//!   rad/s): amplitudes within ≈ 3·10⁻⁷ (relative) of a 10⁻¹⁰ run, at
//!   1.4× the cost of the stability-limited step (see above).
//! * initial state: rest (zero displacement and velocity).

pub mod dopri;
pub mod record;

use std::f64::consts::PI;

use dualrub_core::layout::{Nh5, NDOF, XH, XL, YH, YL};
use dualrub_core::model::{Mat8, Vec8};
use dualrub_core::{Dims, RotorModel, Workspace64, OMEGA_MAX};

use dopri::{Counters, Dopri5, Step, StepError, System, Tolerances};

/// Number of first-order states: (U, U̇).
pub const NSTATE: usize = 2 * NDOF;

/// A state y = (U, U̇): displacements first (DOF order of `docs/model.md` §1),
/// then velocities.
pub type State = [f64; NSTATE];

/// Default transient \[s\] (see the module docs).
pub const DEFAULT_TRANSIENT: f64 = 1.0;
/// Minimum default measurement window \[s\].
pub const DEFAULT_MIN_WINDOW: f64 = 0.5;
/// LP revolutions in the default measurement window (if longer than
/// [`DEFAULT_MIN_WINDOW`]).
pub const DEFAULT_WINDOW_REVOLUTIONS: f64 = 50.0;
/// Default relative tolerance.
pub const DEFAULT_RTOL: f64 = 1e-6;
/// Default absolute tolerance (SI units of each state).
pub const DEFAULT_ATOL: f64 = 1e-10;
/// Largest accepted `hp_phases`.
pub const MAX_HP_PHASES: u32 = 64;
/// A run has diverged when a rotor's radial displacement exceeds this
/// multiple of the clearance δ (or the state is no longer finite): the
/// steady states of the model stay within a few δ (the rub force grows
/// with K_c (r_h − δ)), so 1000 δ (0.28 m for the reference rotor) is far
/// outside any physical response.
pub const DIVERGENCE_FACTOR: f64 = 1000.0;
/// Decay times of the slowest mode in the default transient
/// ([`default_transient`]): e⁻³⁰ ≈ 10⁻¹³.
pub const TRANSIENT_DECAYS: f64 = 30.0;
/// |h s| of DOPRI5's stability region in the direction of the least
/// damped fast eigenvalue (see the module docs): no accepted step is
/// longer than `STABILITY_LIMIT / |s|_max`.
pub const STABILITY_LIMIT: f64 = 2.6;

/// The eigenvalues of the linear (no-contact) system at `omega1`: the
/// slowest decay rate min |Re s| and the largest |s| \[1/s\]; `None` if the
/// eigenproblem fails.
fn spectrum_bounds(model: &RotorModel, omega1: f64) -> Option<(f64, f64)> {
    let modes = crate::campbell::modes(model, omega1).ok()?;
    let slowest = modes
        .iter()
        .map(|m| -m.eigenvalue.re)
        .fold(f64::INFINITY, f64::min);
    let fastest = modes
        .iter()
        .map(|m| m.eigenvalue.norm())
        .fold(0.0, f64::max);
    (slowest.is_finite() && slowest > 0.0 && fastest > 0.0).then_some((slowest, fastest))
}

/// The default transient at LP speed `omega1` \[s\]: [`DEFAULT_TRANSIENT`],
/// or longer where the slowest mode of the linear system decays slowly:
/// max(1 s, [`TRANSIENT_DECAYS`] / min |Re s|). For the reference rotor
/// this is 1 s up to ≈ 16 900 rad/s (measured on the Campbell diagram); at 10⁵ rad/s the slowest (backward)
/// mode decays at 4.39 s⁻¹, so 6.8 s (1 s left r_l 18 % too high there).
pub fn default_transient(model: &RotorModel, omega1: f64) -> f64 {
    match spectrum_bounds(model, omega1) {
        Some((slowest, _)) => DEFAULT_TRANSIENT.max(TRANSIENT_DECAYS / slowest),
        None => DEFAULT_TRANSIENT,
    }
}

/// Checks, before any work, that each stage (transient, window) of `opts`
/// at `omega1` can fit the step budget: no step is longer than the step
/// cap or the stability limit `STABILITY_LIMIT / |s|_max`, so a stage of
/// `d` seconds takes at least `d / h_max` steps.
pub fn check_step_budget(
    model: &RotorModel,
    omega1: f64,
    opts: &SimulateOptions,
) -> Result<(), SimulateError> {
    let Some((_, fastest)) = spectrum_bounds(model, omega1) else {
        return Ok(());
    };
    let h = step_cap(omega1, model.lambda()).min(STABILITY_LIMIT / fastest);
    let t_end = opts.t_end_at(omega1);
    for (name, value, duration) in [
        ("transient", opts.transient, opts.transient),
        ("t_end", t_end, t_end - opts.transient),
    ] {
        let steps = duration / h;
        if steps > opts.max_steps as f64 {
            return Err(SimulateError::StepBudget {
                name,
                value,
                steps,
                budget: opts.max_steps,
                longest: opts.max_steps as f64 * h,
            });
        }
    }
    Ok(())
}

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

/// Options of [`simulate`] and [`simulate_stepped`].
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
    /// The solution grew without bound (see [`DIVERGENCE_FACTOR`]).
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

fn check_speed(omega1: f64) -> Result<(), SimulateError> {
    if omega1.is_finite() && (0.0..=OMEGA_MAX).contains(&omega1) {
        Ok(())
    } else {
        Err(SimulateError::InvalidOption {
            name: "omega1",
            value: omega1,
            requirement: "must be finite and in [0, 1e5] rad/s",
        })
    }
}

/// The first-order system y' = f(t, y) of the rotor at one speed, with the
/// forcing phases φ1 = φ1₀ + ω1 (t − t0), φ2 = φ2₀ + ω2 (t − t0).
#[derive(Debug, Clone)]
pub struct RotorSystem {
    model: RotorModel,
    /// M⁻¹ K̃.
    mk: Mat8,
    /// M⁻¹ C (speed independent part).
    mc: Mat8,
    /// M⁻¹ (ω1 G1 + ω2 G2) / ω1.
    mg: Mat8,
    /// M⁻¹ C̃(ω1).
    mct: Mat8,
    /// M⁻¹ Q_s.
    mq: Vec8,
    /// 1/m of the LP and HP translations.
    inv_ml: f64,
    inv_mh: f64,
    omega1: f64,
    omega2: f64,
    /// Unbalance accelerations lp/m_l, hp/m_h.
    acc_l: f64,
    acc_h: f64,
    t0: f64,
    phi1: f64,
    phi2: f64,
}

impl RotorSystem {
    /// The system at LP speed `omega1` with phases (φ1, φ2) = (0, `hp_phase`)
    /// at t = 0. (The mass matrix is inverted once; it is diagonal and
    /// positive for every validated model.)
    pub fn new(model: &RotorModel, omega1: f64, hp_phase: f64) -> Self {
        let minv = model
            .m
            .try_inverse()
            .expect("a validated model has a positive diagonal mass matrix");
        let lam = model.lambda();
        let mut s = RotorSystem {
            model: model.clone(),
            mk: minv * model.k_total(),
            mc: minv * model.c,
            mg: minv * (model.g1 + model.g2 * lam),
            mct: Mat8::zeros(),
            mq: minv * model.gravity,
            inv_ml: minv[(XL, XL)],
            inv_mh: minv[(XH, XH)],
            omega1: 0.0,
            omega2: 0.0,
            acc_l: 0.0,
            acc_h: 0.0,
            t0: 0.0,
            phi1: 0.0,
            phi2: hp_phase,
        };
        s.set_speed_at(0.0, omega1);
        s
    }

    /// Changes the speed at time `t`, keeping the forcing phases continuous
    /// (so φ2 − λ φ1 is unchanged: the HP/LP phase relation of a fixed speed
    /// ratio).
    pub fn set_speed_at(&mut self, t: f64, omega1: f64) {
        let (p1, p2) = self.phases(t);
        self.phi1 = p1.rem_euclid(2.0 * PI);
        self.phi2 = p2.rem_euclid(2.0 * PI);
        self.t0 = t;
        self.omega1 = omega1;
        self.omega2 = self.model.lambda() * omega1;
        self.mct = self.mc + self.mg * omega1;
        let (lp, hp) = self.model.unbalance(omega1);
        self.acc_l = lp * self.inv_ml;
        self.acc_h = hp * self.inv_mh;
    }

    /// Forcing phases (φ1, φ2) at time `t` \[rad\].
    pub fn phases(&self, t: f64) -> (f64, f64) {
        let dt = t - self.t0;
        (self.phi1 + self.omega1 * dt, self.phi2 + self.omega2 * dt)
    }

    /// LP speed ω1 \[rad/s\].
    pub fn omega1(&self) -> f64 {
        self.omega1
    }

    /// HP speed ω2 \[rad/s\].
    pub fn omega2(&self) -> f64 {
        self.omega2
    }

    /// The model.
    pub fn model(&self) -> &RotorModel {
        &self.model
    }
}

impl System<NSTATE> for RotorSystem {
    #[inline]
    fn rhs(&self, t: f64, y: &State, dy: &mut State) {
        let u = Vec8::from_column_slice(&y[..NDOF]);
        let v = Vec8::from_column_slice(&y[NDOF..]);
        let mut a = self.mq - self.mk * u - self.mct * v;
        let (p1, p2) = self.phases(t);
        let (s1, c1) = p1.sin_cos();
        let (s2, c2) = p2.sin_cos();
        a[XL] += self.acc_l * c1;
        a[YL] += self.acc_l * s1;
        a[XH] += self.acc_h * c2;
        a[YH] += self.acc_h * s2;
        let (fx, fy) = self.model.rub_force(y[XH], y[YH]);
        a[XH] -= fx * self.inv_mh;
        a[YH] -= fy * self.inv_mh;
        dy[..NDOF].copy_from_slice(&y[NDOF..]);
        dy[NDOF..].copy_from_slice(a.as_slice());
    }
}

/// Radial maxima of the LP and HP rotors over a measurement window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Amplitudes {
    /// max √(x_l² + y_l²) \[m\].
    pub r_l: f64,
    /// max √(x_h² + y_h²) \[m\].
    pub r_h: f64,
}

/// Tracks max r² of both rotors from accepted steps (Hermite interpolation
/// inside a step where d(r²)/dt changes sign from + to −).
#[derive(Debug, Clone, Copy, Default)]
struct PeakTracker {
    r2: [f64; 2],
}

const ROTORS: [[usize; 2]; 2] = [[XL, YL], [XH, YH]];

impl PeakTracker {
    fn observe(&mut self, s: &Step<'_, NSTATE>) {
        let h = s.t1 - s.t0;
        for (r, &[ix, iy]) in ROTORS.iter().enumerate() {
            let (x0, y0, vx0, vy0) = (s.y0[ix], s.y0[iy], s.y0[NDOF + ix], s.y0[NDOF + iy]);
            let (x1, y1, vx1, vy1) = (s.y1[ix], s.y1[iy], s.y1[NDOF + ix], s.y1[NDOF + iy]);
            let mut best = (x0 * x0 + y0 * y0).max(x1 * x1 + y1 * y1);
            let d0 = x0 * vx0 + y0 * vy0;
            let d1 = x1 * vx1 + y1 * vy1;
            if d0 > 0.0 && d1 < 0.0 {
                let r2 = |t: f64| {
                    let x = dopri::hermite(t, h, x0, vx0, x1, vx1);
                    let y = dopri::hermite(t, h, y0, vy0, y1, vy1);
                    x * x + y * y
                };
                best = best.max(golden_max(r2));
            }
            self.r2[r] = self.r2[r].max(best);
        }
    }

    fn amplitudes(&self) -> Amplitudes {
        Amplitudes {
            r_l: self.r2[0].sqrt(),
            r_h: self.r2[1].sqrt(),
        }
    }
}

/// Maximum of a unimodal function on [0, 1] by golden-section search
/// (40 iterations: bracket 0.618⁴⁰ ≈ 4·10⁻⁹).
fn golden_max(f: impl Fn(f64) -> f64) -> f64 {
    const G: f64 = 0.618_033_988_749_894_8;
    let (mut a, mut b) = (0.0, 1.0);
    let mut c = b - G * (b - a);
    let mut d = a + G * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..40 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - G * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + G * (b - a);
            fd = f(d);
        }
    }
    fc.max(fd)
}

/// A time integration of the rotor that can change speed on the way: the
/// state, the forcing phases and the integrator's step size carry over
/// (a step of the speed, as in a run-up or run-down test).
#[derive(Debug, Clone)]
pub struct Simulator {
    /// Divergence limit of the radial displacements \[m\].
    limit: f64,
    sys: RotorSystem,
    ig: Dopri5<NSTATE>,
    t: f64,
    y: State,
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
fn step_cap(omega1: f64, lambda: f64) -> f64 {
    let w = omega1.max(lambda * omega1);
    if w > 0.0 {
        PI / (8.0 * w)
    } else {
        f64::INFINITY
    }
}

/// The state (U, U̇) of `initial` at t = 0 and phases (0, `hp_phase`).
fn initial_state(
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
/// through the receptance (`Workspace::recover_dofs`), then
/// U = a0 + Σ a_k cos θ_k + b_k sin θ_k, θ_k = k1 τ1 + k2 τ2, and
/// U̇ = Σ (k·ω)(−a_k sin θ_k + b_k cos θ_k).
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
    let lam = model.lambda();
    let mut u = [0.0; NDOF];
    let mut v = [0.0; NDOF];
    for (d, c) in coefs.iter().enumerate() {
        u[d] = c[0];
        for (j, h) in <Nh5 as Dims>::SET.iter().enumerate().skip(1) {
            let th = h.k1 as f64 * tau1 + h.k2 as f64 * tau2;
            let (s, co) = th.sin_cos();
            let (a, b) = (c[2 * j - 1], c[2 * j]);
            u[d] += a * co + b * s;
            v[d] += h.frequency(omega1, lam) * (b * co - a * s);
        }
    }
    Ok((u, v))
}

/// The HP phase offsets of the phase envelope: φ + 2π j/(q n), j < n.
pub fn envelope_phases(lambda: f64, hp_phase: f64, n: u32) -> Vec<f64> {
    let q = rational_denominator(lambda) as f64;
    (0..n)
        .map(|j| hp_phase + 2.0 * PI * j as f64 / (q * n as f64))
        .collect()
}

/// The smallest q ≤ 1000 with λ q an integer to 10⁻⁹ (relative), else 1.
pub fn rational_denominator(lambda: f64) -> u32 {
    (1..=1000u32)
        .find(|&q| {
            let x = lambda * q as f64;
            (x - x.round()).abs() <= 1e-9 * x.abs().max(1.0)
        })
        .unwrap_or(1)
}

/// The amplitudes of one integration of the phase envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseRun {
    /// HP unbalance phase φ \[rad\].
    pub hp_phase: f64,
    /// LP amplitude over the window \[m\].
    pub r_l: f64,
    /// HP amplitude over the window \[m\].
    pub r_h: f64,
}

/// The result of [`simulate`] / [`simulate_stepped`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// (Final) LP speed ω1 \[rad/s\].
    pub omega1: f64,
    /// HP speed ω2 = λ ω1 \[rad/s\].
    pub omega2: f64,
    /// LP amplitude: the largest over the HP phases \[m\].
    pub r_l: f64,
    /// HP amplitude: the largest over the HP phases \[m\].
    pub r_h: f64,
    /// End of the measurement window, from the start of the final speed \[s\].
    pub t_end: f64,
    /// Transient before the window, at the final speed \[s\].
    pub transient: f64,
    /// Accepted steps, all stages and phases.
    pub steps: u64,
    /// Rejected steps, all stages and phases.
    pub rejected: u64,
    /// Right-hand-side evaluations, all stages and phases.
    pub evaluations: u64,
    /// The amplitudes of each HP phase (one entry unless `hp_phases` > 1).
    pub phases: Vec<PhaseRun>,
    /// The state at the end of the first phase's integration.
    pub final_state: State,
}

/// Steady-state amplitudes at one LP speed by time integration: from
/// `opts.initial` at t = 0, integrate to `transient`, then measure the
/// radial maxima over `[transient, t_end]` (for each HP phase of the
/// envelope).
pub fn simulate(
    model: &RotorModel,
    omega1: f64,
    opts: &SimulateOptions,
) -> Result<SimulationResult, SimulateError> {
    simulate_stepped(model, &[omega1], 0.0, opts)
}

/// A stepped speed schedule: start at `speeds[0]` from `opts.initial` and
/// settle for `opts.transient`; then step through the further speeds
/// (state, phases and step size carried over), integrating `dwell` seconds
/// at each intermediate one; at the last speed integrate `opts.transient`
/// and measure over the window `t_end − transient`. With one speed this is
/// [`simulate`].
pub fn simulate_stepped(
    model: &RotorModel,
    speeds: &[f64],
    dwell: f64,
    opts: &SimulateOptions,
) -> Result<SimulationResult, SimulateError> {
    let Some(&last) = speeds.last() else {
        return Err(SimulateError::InvalidOption {
            name: "speeds",
            value: 0.0,
            requirement: "the speed schedule must not be empty",
        });
    };
    for &w in speeds {
        check_speed(w)?;
    }
    if !(dwell.is_finite() && dwell >= 0.0) {
        return Err(SimulateError::InvalidOption {
            name: "dwell",
            value: dwell,
            requirement: "must be finite and >= 0 s",
        });
    }
    opts.validate(last)?;
    check_step_budget(model, last, opts)?;
    let t_end = opts.t_end_at(last);
    let mut result = SimulationResult {
        omega1: last,
        omega2: model.lambda() * last,
        r_l: 0.0,
        r_h: 0.0,
        t_end,
        transient: opts.transient,
        steps: 0,
        rejected: 0,
        evaluations: 0,
        phases: Vec::new(),
        final_state: [0.0; NSTATE],
    };
    for (i, phase) in envelope_phases(model.lambda(), opts.hp_phase, opts.hp_phases)
        .into_iter()
        .enumerate()
    {
        let mut sim = Simulator::new(model, speeds[0], phase, opts)?;
        if speeds.len() > 1 {
            sim.advance(opts.transient)?;
            for (k, &w) in speeds.iter().enumerate().skip(1) {
                sim.set_speed(w)?;
                if k + 1 < speeds.len() {
                    sim.advance(dwell)?;
                }
            }
        }
        sim.advance(opts.transient)?;
        let amp = sim.measure(t_end - opts.transient)?;
        let c = sim.counters();
        result.steps += c.accepted;
        result.rejected += c.rejected;
        result.evaluations += c.evaluations;
        result.r_l = result.r_l.max(amp.r_l);
        result.r_h = result.r_h.max(amp.r_h);
        result.phases.push(PhaseRun {
            hp_phase: phase,
            r_l: amp.r_l,
            r_h: amp.r_h,
        });
        if i == 0 {
            result.final_state = *sim.state();
        }
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dualrub_core::RotorParams;

    #[test]
    fn golden_section_finds_the_maximum() {
        let m = golden_max(|s| 3.0 - (s - 0.3).powi(2));
        assert!((m - 3.0).abs() < 1e-15);
        let m = golden_max(|s| (7.0 * s).sin());
        assert!((m - 1.0).abs() < 1e-15);
    }

    #[test]
    fn peak_tracker_resolves_maxima_inside_steps() {
        // Circle of radius 1 about (a, 0): r² = 1 + a² + 2a cos t, maximum
        // (1 + a)² at t = 0 — inside the step [−0.2, 0.15] only.
        let a = 0.5;
        let state = |t: f64| {
            let mut y = [0.0; NSTATE];
            for &[ix, iy] in &ROTORS {
                y[ix] = a + t.cos();
                y[iy] = t.sin();
                y[NDOF + ix] = -t.sin();
                y[NDOF + iy] = t.cos();
            }
            y
        };
        let (t0, t1) = (-0.2, 0.15);
        let (y0, y1) = (state(t0), state(t1));
        let z = [0.0; NSTATE];
        let mut p = PeakTracker::default();
        p.observe(&Step {
            t0,
            y0: &y0,
            f0: &z,
            t1,
            y1: &y1,
            f1: &z,
        });
        let amp = p.amplitudes();
        // Hermite error on a step of 0.35 rad: ≈ h⁴/384 ≈ 4e-5.
        assert!((amp.r_l - 1.5).abs() < 5e-5, "{}", amp.r_l);
        assert_eq!(amp.r_l, amp.r_h);
        let end_points = (y0[XL].powi(2) + y0[YL].powi(2)).sqrt();
        assert!(amp.r_l > end_points + 1e-3);
    }

    #[test]
    fn rational_speed_ratios() {
        assert_eq!(rational_denominator(1.2), 5);
        assert_eq!(rational_denominator(1.5), 2);
        assert_eq!(rational_denominator(2.0), 1);
        assert_eq!(rational_denominator(1.25), 4);
        assert_eq!(rational_denominator(std::f64::consts::SQRT_2), 1);
        let ph = envelope_phases(1.2, 0.1, 5);
        assert_eq!(ph.len(), 5);
        assert_eq!(ph[0], 0.1);
        for w in ph.windows(2) {
            assert!((w[1] - w[0] - 2.0 * PI / 25.0).abs() < 1e-15);
        }
    }

    #[test]
    fn options_are_validated() {
        let ok = SimulateOptions::default();
        ok.validate(1100.0).unwrap();
        let cases: Vec<(SimulateOptions, &str)> = vec![
            (
                SimulateOptions {
                    t_end: Some(1.0),
                    ..ok.clone()
                },
                "t_end",
            ),
            (
                SimulateOptions {
                    t_end: Some(f64::NAN),
                    ..ok.clone()
                },
                "t_end",
            ),
            (
                SimulateOptions {
                    transient: -1.0,
                    ..ok.clone()
                },
                "transient",
            ),
            (
                SimulateOptions {
                    rtol: 0.0,
                    ..ok.clone()
                },
                "rtol",
            ),
            (
                SimulateOptions {
                    atol: f64::INFINITY,
                    ..ok.clone()
                },
                "atol",
            ),
            (
                SimulateOptions {
                    hp_phases: 0,
                    ..ok.clone()
                },
                "hp_phases",
            ),
            (
                SimulateOptions {
                    hp_phase: f64::NAN,
                    ..ok.clone()
                },
                "hp_phase",
            ),
            (
                SimulateOptions {
                    initial: InitialState::Hbm(vec![0.0; 3]),
                    ..ok.clone()
                },
                "initial HBM vector length",
            ),
        ];
        for (o, name) in cases {
            match o.validate(1100.0) {
                Err(SimulateError::InvalidOption { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        let model = RotorModel::reference();
        for w in [-1.0, f64::NAN, 2e5] {
            assert!(matches!(
                simulate(&model, w, &ok),
                Err(SimulateError::InvalidOption { name: "omega1", .. })
            ));
        }
        assert!(simulate_stepped(&model, &[], 0.1, &ok).is_err());
        assert!(simulate_stepped(&model, &[100.0, 200.0], -0.1, &ok).is_err());
    }

    #[test]
    fn default_window_covers_fifty_revolutions() {
        assert_eq!(default_window(0.0), 0.5);
        assert_eq!(default_window(1100.0), 0.5);
        assert!((default_window(100.0) - 100.0 * PI / 100.0).abs() < 1e-12);
        let o = SimulateOptions::default();
        assert_eq!(o.t_end_at(1100.0), 1.5);
    }

    #[test]
    fn right_hand_side_terms() {
        let model = RotorModel::reference();
        let p = *model.params();
        // At rest at ω1 = 0: only gravity.
        let sys = RotorSystem::new(&model, 0.0, 0.0);
        let y = [0.0; NSTATE];
        let mut dy = [0.0; NSTATE];
        sys.rhs(0.3, &y, &mut dy);
        for (i, &d) in dy.iter().enumerate() {
            let expect = match i {
                i if i == NDOF + YL || i == NDOF + YH => -p.g,
                _ => 0.0,
            };
            assert!((d - expect).abs() < 1e-12, "{i}: {d}");
        }
        // Unbalance at t = 0 with phases (0, φ) and a rub force at x_h > δ.
        let w = 1000.0;
        let phi = 0.7;
        let sys = RotorSystem::new(&model, w, phi);
        let mut y = [0.0; NSTATE];
        y[XH] = 2.0 * p.delta;
        sys.rhs(0.0, &y, &mut dy);
        let (lp, hp) = model.unbalance(w);
        let kt = model.k_total();
        let ax_l = (lp - kt[(XL, XH)] * y[XH]) / p.ml;
        assert!((dy[NDOF + XL] - ax_l).abs() < 1e-9 * ax_l.abs());
        let (fx, fy) = model.rub_force(y[XH], 0.0);
        assert!(fx > 0.0 && fy > 0.0);
        let ax_h = (hp * phi.cos() - kt[(XH, XH)] * y[XH] - fx) / p.mh;
        let ay_h = (hp * phi.sin() - p.mh * p.g - fy) / p.mh;
        assert!((dy[NDOF + XH] - ax_h).abs() < 1e-9 * ax_h.abs());
        assert!((dy[NDOF + YH] - ay_h).abs() < 1e-9 * ay_h.abs());
    }

    #[test]
    fn speed_changes_keep_phases_continuous() {
        let model = RotorModel::reference();
        let mut sys = RotorSystem::new(&model, 900.0, 0.4);
        let t = 0.123;
        let before = sys.phases(t);
        sys.set_speed_at(t, 950.0);
        let after = sys.phases(t);
        let wrap =
            |a: f64, b: f64| ((a - b).rem_euclid(2.0 * PI)).min((b - a).rem_euclid(2.0 * PI));
        assert!(wrap(before.0, after.0) < 1e-10 && wrap(before.1, after.1) < 1e-10);
        // φ2 − λ φ1 is conserved modulo 2π and 2πλ (the forcing relation).
        let later = sys.phases(t + 0.01);
        assert!((later.0 - after.0 - 9.5).abs() < 1e-10);
        assert!((later.1 - after.1 - 1.2 * 9.5).abs() < 1e-10);
    }

    #[test]
    fn static_initial_state_is_an_equilibrium_at_zero_speed() {
        let mut p = RotorParams::REFERENCE;
        p.delta = 1.0;
        let model = RotorModel::new(p).unwrap();
        let opts = SimulateOptions {
            initial: InitialState::Static,
            t_end: Some(0.2),
            transient: 0.1,
            ..SimulateOptions::default()
        };
        let r = simulate(&model, 0.0, &opts).unwrap();
        let y0 = initial_state(&model, 0.0, 0.0, &InitialState::Static).unwrap();
        let sag = (y0[XH].powi(2) + y0[YH].powi(2)).sqrt();
        assert!((r.r_h - sag).abs() < 1e-9 * sag, "{} vs {sag}", r.r_h);
        // K̃ U = Q_s.
        let u = Vec8::from_column_slice(&y0[..NDOF]);
        let res = model.k_total() * u - model.gravity;
        assert!(res.amax() < 1e-9 * model.gravity.amax());
        // Only tolerance-level drift (atol = 1e-10 per step, 1e-14 m per
        // step in displacement for the 3.6e4 rad/s mode): positions to 1e-8
        // of the largest static deflection, velocities to 1e-8 m/s.
        let umax = y0[..NDOF].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, (a, b)) in r.final_state.iter().zip(&y0).enumerate() {
            let tol = if i < NDOF { 1e-8 * umax } else { 1e-8 };
            assert!((a - b).abs() < tol, "{i}: {a} vs {b}");
        }
    }
}
