//! Acceptance tests: harmonic balance (MHBM, Nh = 5) against time
//! integration of the full 8-DOF equation of motion (`dualrub::simulate`).
//!
//! * Seven speeds on single-valued, stable parts of the response, five of
//!   them rubbing: r_h (and r_l) agree within 1 %.
//! * The hysteresis band (folds at ≈ 1107.7 and 1114.2 rad/s): at
//!   1111 rad/s a run-up from 1090 rad/s lands on the upper HBM branch, a
//!   run-down from 1130 rad/s on the lower one, each within 1 %.
//!
//! Amplitude definitions differ: HBM r is the maximum over the whole torus
//! (τ1, τ2); a time history only visits the line τ2 = λ τ1 + φ, and with the
//! rational λ = 6/5 that line closes after 5 LP revolutions. The time
//! integrations therefore use the phase envelope (`hp_phases = 5`: HP
//! unbalance phases 2πj/25, the max over 25 equally spaced lines of the
//! torus), which brings the time maximum to within ≈ 0.1 % of the torus
//! maximum of the same solution (see the `simulate` module docs). The
//! physical single-phase response is checked separately against the HBM
//! solution evaluated on the same line.

use std::f64::consts::PI;

use dualrub::continuation::{sweep, Branch, Silent, SweepSettings};
use dualrub::simulate::{simulate, simulate_stepped, SimulateOptions, SimulationResult};
use dualrub_core::layout::{cond_index, Nh5};
use dualrub_core::{solve, Dims, Guess, NewtonOptions, RotorModel, Solution, Workspace64};

/// 1 %: the acceptance tolerance, budgeted as
/// * HBM truncation (Nh = 5, 32×32 AFT grid) of the non-smooth contact:
///   time integration lies 0.3 … 0.65 % *above* HBM at every rubbing speed
///   tested (880 … 1100 rad/s). The same offset remains with an irrational
///   λ (no commensurability effect), and shrinks with Nh = 7 at 1080 rad/s
///   (0.05 %), so it is the HBM's error, not the integrator's;
/// * the phase envelope's line spacing: ≤ 0.1 % below the torus maximum;
/// * the integration (rtol 1e-6): ≤ 1e-5 relative (tolerance study in the
///   module docs), transient (1 s vs 2 s: < 1e-5).
///
/// Outside contact the model is linear and the only terms are the last two:
/// measured 0.04 % and 0.1 % at 600 and 1200 rad/s.
const TOL: f64 = 0.01;

fn hbm(model: &RotorModel, omega1: f64) -> (Solution, Vec<f64>) {
    let mut ws = Box::new(Workspace64::new());
    let sol = solve(
        model,
        &mut ws,
        omega1,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
    .unwrap();
    (sol, ws.condensed().to_vec())
}

/// max over the torus line τ1 = s, τ2 = λ s + φ (s over 5 LP revolutions)
/// of √(x_h² + y_h²), from the condensed HBM coefficients, by dense
/// sampling (2·10⁴ points per revolution: relative sampling error ~1e-7).
fn hbm_line_max(u: &[f64], lambda: f64, phi: f64) -> f64 {
    let set = <Nh5 as Dims>::SET;
    let n = 100_000;
    let mut best = 0.0f64;
    for i in 0..n {
        let t1 = 10.0 * PI * i as f64 / n as f64;
        let t2 = lambda * t1 + phi;
        let (mut x, mut y) = (u[cond_index(0, 0)], u[cond_index(0, 1)]);
        for (j, h) in set.iter().enumerate().skip(1) {
            let (s, c) = (h.k1 as f64 * t1 + h.k2 as f64 * t2).sin_cos();
            x += u[cond_index(2 * j - 1, 0)] * c + u[cond_index(2 * j, 0)] * s;
            y += u[cond_index(2 * j - 1, 1)] * c + u[cond_index(2 * j, 1)] * s;
        }
        best = best.max(x * x + y * y);
    }
    best.sqrt()
}

/// Number of times the response path crosses the speed ω (solutions
/// coexisting at ω). Path points can sit exactly on round speeds (the linear
/// march), so the count is taken 10⁻⁶ rad/s above ω.
fn crossings(branch: &Branch, omega: f64) -> usize {
    let omega = omega + 1e-6;
    branch
        .points
        .windows(2)
        .filter(|p| (p[0].omega1 - omega) * (p[1].omega1 - omega) < 0.0)
        .count()
}

/// r_h of the path segments with dω1/ds > 0 (both ends) that bracket ω,
/// interpolated linearly in ω1.
fn forward_branch_values(branch: &Branch, omega: f64) -> Vec<f64> {
    branch
        .points
        .windows(2)
        .filter(|p| {
            p[0].d_omega_ds > 0.0
                && p[1].d_omega_ds > 0.0
                && p[0].omega1 != p[1].omega1
                && (p[0].omega1 - omega) * (p[1].omega1 - omega) <= 0.0
        })
        .map(|p| {
            let s = (omega - p[0].omega1) / (p[1].omega1 - p[0].omega1);
            p[0].r_h + s * (p[1].r_h - p[0].r_h)
        })
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    a / b - 1.0
}

fn envelope() -> SimulateOptions {
    SimulateOptions {
        hp_phases: 5,
        ..SimulateOptions::default()
    }
}

#[test]
fn hbm_and_time_integration_agree_at_seven_speeds() {
    let model = RotorModel::reference();
    let delta = model.params().delta;
    let branch = sweep(&model, &SweepSettings::paper(), &mut Silent);
    assert!(branch.termination.is_success());
    let speeds = [600.0, 880.0, 900.0, 1050.0, 1080.0, 1100.0, 1200.0];
    let mut rubbing = 0;
    for omega1 in speeds {
        // Single-valued there (the only fold pair is 1107.7 … 1114.2 rad/s):
        // the path crosses ω1 once, so the HBM solution from the linear
        // guess is that branch's, and the run from rest must reach it if it
        // is stable.
        assert_eq!(crossings(&branch, omega1), 1, "omega1 = {omega1}");
        let (sol, u) = hbm(&model, omega1);
        if sol.r_h > delta {
            rubbing += 1;
        }
        let ti = simulate(&model, omega1, &envelope()).unwrap();
        eprintln!(
            "omega1 {omega1:6}: HBM r_h {:.6e} TI {:.6e} ({:+.3} %), r_l {:.6e} TI {:.6e} ({:+.3} %), {} steps, contact {}",
            sol.r_h,
            ti.r_h,
            100.0 * rel(ti.r_h, sol.r_h),
            sol.r_l,
            ti.r_l,
            100.0 * rel(ti.r_l, sol.r_l),
            ti.steps,
            sol.r_h > delta
        );
        assert!(
            rel(ti.r_h, sol.r_h).abs() < TOL,
            "omega1 = {omega1}: HBM r_h {} vs TI {}",
            sol.r_h,
            ti.r_h
        );
        assert!(
            rel(ti.r_l, sol.r_l).abs() < TOL,
            "omega1 = {omega1}: HBM r_l {} vs TI {}",
            sol.r_l,
            ti.r_l
        );
        // The physical response (HP phase 0, the first of the envelope)
        // against the HBM solution on the same torus line. Linear speeds:
        // the same solution, so only integration and sampling errors
        // (measured ≤ 1e-7; bound 1e-5). Rubbing: the HBM truncation error
        // above (≤ 1 %).
        let line = hbm_line_max(&u, model.lambda(), 0.0);
        let phys = ti.phases[0];
        assert_eq!(phys.hp_phase, 0.0);
        let tol = if sol.r_h > delta { TOL } else { 1e-5 };
        assert!(
            rel(phys.r_h, line).abs() < tol,
            "omega1 = {omega1}: HBM line max {line} vs TI phase 0 {}",
            phys.r_h
        );
    }
    assert!(rubbing >= 5, "{rubbing} rubbing speeds");
}

/// The run-up / run-down schedule to `to`: speeds from `from` in steps of
/// 1 rad/s (the last step shorter if needed).
fn schedule(from: f64, to: f64) -> Vec<f64> {
    let n = (to - from).abs().ceil() as usize;
    let step = (to - from) / n as f64;
    (0..=n).map(|i| from + i as f64 * step).collect()
}

#[test]
fn hysteresis_run_up_and_run_down_land_on_the_two_stable_branches() {
    let model = RotorModel::reference();
    let branch = sweep(&model, &SweepSettings::paper(), &mut Silent);
    let w = 1111.0;
    // Between the folds: three coexisting solutions, of which the outer two
    // (upper, lower) are on path segments running forward in ω1.
    let fold_speeds: Vec<f64> = branch.folds.iter().map(|f| f.omega1).collect();
    assert!(
        fold_speeds.iter().any(|&f| f > w) && fold_speeds.iter().any(|&f| f < w),
        "{fold_speeds:?}"
    );
    assert_eq!(crossings(&branch, w), 3);
    let values = forward_branch_values(&branch, w);
    assert_eq!(values.len(), 2, "{values:?}");
    let upper = values.iter().cloned().fold(f64::MIN, f64::max);
    let lower = values.iter().cloned().fold(f64::MAX, f64::min);
    // The branches are 15 % apart: a 1 % tolerance cannot confuse them.
    assert!(upper / lower > 1.1, "{upper} vs {lower}");

    // Run-up: settle at 1090 rad/s (single-valued, on the upper branch's
    // continuation), then +1 rad/s every 0.1 s (≥ 3 decay times of the
    // slowest mode, 1/31 s) to 1111 rad/s, then transient + window there.
    // Run-down likewise from 1130 rad/s (beyond the upper fold, where only
    // the lower branch exists).
    let opts = envelope();
    let dwell = 0.1;
    let up = simulate_stepped(&model, &schedule(1090.0, w), dwell, &opts).unwrap();
    let down = simulate_stepped(&model, &schedule(1130.0, w), dwell, &opts).unwrap();
    let report = |name: &str, r: &SimulationResult, hbm: f64| {
        eprintln!(
            "{name}: TI r_h {:.6e}, HBM {:.6e} ({:+.3} %), {} steps",
            r.r_h,
            hbm,
            100.0 * rel(r.r_h, hbm),
            r.steps
        );
    };
    report("run-up to 1111", &up, upper);
    report("run-down to 1111", &down, lower);
    assert_eq!((up.omega1, down.omega1), (w, w));
    // 1 %: the budget of TOL (HBM truncation ≤ 0.65 % in contact, phase
    // envelope ≤ 0.1 %, integration ≤ 1e-5); measured +0.14 % and +0.02 %.
    assert!(
        rel(up.r_h, upper).abs() < TOL,
        "run-up r_h {} vs upper HBM branch {upper} (lower {lower})",
        up.r_h
    );
    assert!(
        rel(down.r_h, lower).abs() < TOL,
        "run-down r_h {} vs lower HBM branch {lower} (upper {upper})",
        down.r_h
    );
    // Started from rest at 1111 rad/s the rotor also settles on the lower
    // branch: it is the run-up that selects the upper one.
    let rest = simulate(&model, w, &opts).unwrap();
    report("from rest at 1111", &rest, lower);
    assert!(rel(rest.r_h, lower).abs() < TOL);
}
