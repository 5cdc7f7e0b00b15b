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
//! golden-section search ([`dualrub_core::root::golden_max`], 40 iterations:
//! bracket 0.618⁴¹ h ≈ 3·10⁻⁹ h; interpolation error O(h⁴) ≈ 10⁻⁷ relative).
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
mod options;
mod peaks;
pub mod record;
mod simulator;
mod system;

use std::f64::consts::PI;

use dualrub_core::layout::NDOF;
use dualrub_core::RotorModel;

pub use options::{default_window, InitialState, SimulateError, SimulateOptions};
pub use peaks::Amplitudes;
pub use simulator::{hbm_state, Simulator};
pub use system::RotorSystem;

use options::check_speed;
use simulator::step_cap;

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
mod tests;
