//! Stability of the steady states (Hill's method on the 2-torus) against
//! independent routes: Floquet multipliers of the monodromy matrix, time
//! integration of the nonlinear equation of motion, and the folds located
//! by the continuation.

use std::f64::consts::PI;
use std::sync::OnceLock;

use dualrub::continuation::{sweep, Branch, BranchPoint, Silent, SweepSettings};
use dualrub::simulate::{hbm_state, InitialState, SimulateOptions, Simulator};
use dualrub::stability::changes::locate_changes;
use dualrub::stability::monodromy::dominant_mode;
use dualrub::stability::orbit::orbit_stability;
use dualrub::stability::{analyse, assess_path, monodromy, operator_at, ExponentKind};
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Workspace64};

fn reference_path() -> &'static Branch {
    static B: OnceLock<Branch> = OnceLock::new();
    B.get_or_init(|| {
        let model = RotorModel::reference();
        let s = SweepSettings::new(0.0, 1500.0).unwrap();
        let b = sweep(&model, &s, &mut Silent);
        assert!(b.termination.is_success());
        b
    })
}

/// The path point nearest `omega` with the sign of dω1/ds given.
fn point_near(omega: f64, forward: bool) -> &'static BranchPoint {
    reference_path()
        .points
        .iter()
        .filter(|p| p.in_contact && (p.d_omega_ds > 0.0) == forward)
        .min_by(|a, b| {
            (a.omega1 - omega)
                .abs()
                .total_cmp(&(b.omega1 - omega).abs())
        })
        .unwrap()
}

#[test]
fn reference_path_is_unstable_strictly_between_the_folds_only() {
    let model = RotorModel::reference();
    let b = reference_path();
    assert_eq!(b.folds.len(), 2);
    let (hi, lo) = (b.folds[0].omega1, b.folds[1].omega1);
    let st = assess_path(&model, &b.points).unwrap();
    let fold_arcs = [b.folds[0].arc_length, b.folds[1].arc_length];
    let mut middle = 0;
    for (p, s) in b.points.iter().zip(&st) {
        // A path point that *is* a fold (to the continuation's precision)
        // has an exponent ≈ 0 of either sign: not classified here.
        if b.folds.iter().any(|f| (f.omega1 - p.omega1).abs() < 1e-3) {
            continue;
        }
        let between = p.arc_length > fold_arcs[0] && p.arc_length < fold_arcs[1];
        middle += between as usize;
        assert_eq!(
            s.stable, !between,
            "omega1 = {} (between folds {lo}..{hi}: {between}): max exponent {}",
            p.omega1, s.max_exponent
        );
        if between {
            assert!(p.omega1 > lo && p.omega1 < hi);
            assert_eq!(s.kind, ExponentKind::Real);
        }
    }
    assert!(middle >= 3, "{middle} points on the middle branch");
    // The stability changes: real exponents crossing zero, located by the
    // root solve on the path within 0.01 rad/s of the continuation's folds
    // (both are zeros of det J at s = 0; the residual gap is the fold
    // secant's own tolerance).
    let changes = locate_changes(&model, &b.points, &st).unwrap();
    assert_eq!(changes.len(), 2, "{changes:?}");
    assert!(!changes[0].becomes_stable && changes[1].becomes_stable);
    for (c, f) in changes.iter().zip(&b.folds) {
        assert_eq!(c.kind, ExponentKind::Real);
        assert!(
            (c.omega1 - f.omega1).abs() < 0.01,
            "change at {} vs fold at {}",
            c.omega1,
            f.omega1
        );
        assert!(
            (c.r_h - f.r_h).abs() < 1e-3 * f.r_h,
            "{} vs {}",
            c.r_h,
            f.r_h
        );
    }
}

#[test]
fn one_real_exponent_crosses_zero_at_each_fold() {
    // On both sides of each fold the largest exponent is real, small, and of
    // opposite sign (stable outer branch, unstable middle branch).
    let model = RotorModel::reference();
    // The path points next to each fold along the path (by arc length), so
    // the choice does not depend on the step sizes: fold 0 turns back (the
    // stable upper branch comes before it), fold 1 turns forward (the
    // stable lower branch comes after it).
    let b = reference_path();
    assert_eq!(b.folds.len(), 2);
    let next_to = |k: usize| {
        let s = b.folds[k].arc_length;
        let before = b.points.iter().rev().find(|p| p.arc_length < s).unwrap();
        let after = b.points.iter().find(|p| p.arc_length > s).unwrap();
        (before, after)
    };
    let ((up, mid0), (mid1, low)) = (next_to(0), next_to(1));
    for (outer, inner) in [(up, mid0), (low, mid1)] {
        let a = analyse(&model, outer.omega1, &outer.u).unwrap();
        let b = analyse(&model, inner.omega1, &inner.u).unwrap();
        assert_eq!((a.kind, b.kind), (ExponentKind::Real, ExponentKind::Real));
        assert!(a.max_exponent < 0.0 && b.max_exponent > 0.0, "{a:?} {b:?}");
        // det(D(0) + Ĵ) (the harmonic-balance Jacobian) changes sign across
        // the fold: the number of positive real exponents changes parity,
        // so an odd number (one) of real exponents crossed zero.
        let sign = |p: &BranchPoint| {
            operator_at(&model, p.omega1, &p.u)
                .unwrap()
                .det_sign(0.0, 1.0)
                .unwrap()
                .0
        };
        assert_eq!((sign(outer), sign(inner)), (1.0, -1.0));
    }
}

/// Largest exponent real part of single periodic orbits of the torus,
/// τ = (ω1 t, ω2 t + φ), over the distinct HP phases φ ∈ [0, 2π/5).
fn monodromy_range(model: &RotorModel, omega1: f64, u: &[f64]) -> (f64, f64) {
    // 20000 RK4 steps per period: 80000 changes the exponent by < 1e-3 1/s.
    let t = monodromy::torus_exponent(model, omega1, u, 20000, 8).unwrap();
    (t.min(), t.max())
}

#[test]
fn hill_exponents_against_monodromy_floquet_multipliers() {
    let model = RotorModel::reference();
    let mut cases: Vec<(String, f64, Vec<f64>)> = vec![
        ("first band", point_near(886.0, true)),
        ("second band", point_near(1085.0, true)),
        ("upper branch near fold", point_near(1113.6, true)),
        ("middle branch", point_near(1111.0, false)),
        ("lower branch near fold", point_near(1108.3, true)),
    ]
    .into_iter()
    .map(|(n, p)| (n.to_string(), p.omega1, p.u.clone()))
    .collect();
    let mut ws = Box::new(Workspace64::new());
    let sol = solve(
        &model,
        &mut ws,
        2700.0,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
    .unwrap();
    assert!(sol.r_h > model.params().delta);
    cases.push(("2700 rad/s".into(), 2700.0, ws.condensed().to_vec()));
    for (name, omega1, u) in &cases {
        let hill = analyse(&model, *omega1, u).unwrap();
        let te = monodromy::torus_exponent(&model, *omega1, u, 20000, 8).unwrap();
        let (lo, hi) = (te.min(), te.max());
        // λ = 6/5: the Nh = 5 torus solution is a family of periodic
        // orbits (phase φ); the exact variational equation along one orbit
        // feels the phase-locked harmonics k + t(6, −5) that the torus
        // ansatz does not, so single-orbit exponents spread with φ. The
        // torus exponent must lie in that spread, widened by 1 % (or
        // 1e-3 ω1 near zero), and the verdicts must agree.
        let tol = (0.01 * hill.max_exponent.abs()).max(1e-3 * omega1);
        println!(
            "{name}: omega1 = {omega1:.3}, Hill {:.3} ({:?}), monodromy {lo:.3} .. {hi:.3}, phase mean {:.3}",
            hill.max_exponent, hill.kind, te.mean
        );
        assert!(
            hill.max_exponent >= lo - tol && hill.max_exponent <= hi + tol,
            "{name}: Hill {} outside [{lo}, {hi}] ± {tol}",
            hill.max_exponent
        );
        if lo > 0.0 || hi < 0.0 {
            assert_eq!(hill.stable, hi < 0.0, "{name}");
        }
    }
}

/// The six path points of the Must-show: both stable branches (first and
/// second band), the middle branch, next to each fold, and one point above
/// 2600 rad/s.
fn must_show_points(model: &RotorModel) -> Vec<(String, f64, Vec<f64>)> {
    let mut cases: Vec<(String, f64, Vec<f64>)> = vec![
        ("first band", point_near(886.0, true)),
        ("second band", point_near(1085.0, true)),
        ("upper branch near fold", point_near(1113.6, true)),
        ("middle branch", point_near(1111.0, false)),
        ("lower branch near fold", point_near(1108.3, true)),
    ]
    .into_iter()
    .map(|(n, p)| (n.to_string(), p.omega1, p.u.clone()))
    .collect();
    let mut ws = Box::new(Workspace64::new());
    let sol = solve(
        model,
        &mut ws,
        2700.0,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
    .unwrap();
    assert!(sol.r_h > model.params().delta);
    cases.push(("2700 rad/s".into(), 2700.0, ws.condensed().to_vec()));
    cases
}

#[test]
fn hill_on_one_orbit_against_its_monodromy_floquet_multipliers() {
    // Must-show: Hill exponents against the Floquet multipliers μ of the
    // monodromy matrix, largest real part within 1 %. Both sides solve the
    // same equation: the 16-state variational equation along the periodic
    // orbit τ = (ω1 t, ω2 t + φ) of the harmonic-balance solution (λ = 6/5,
    // T = 10π/ω1). Hill: the condensed Hill problem with the orbit's own
    // Fourier coefficients of J_φ(t) (harmonics n ω1/5, |n| ≤ 45, kernel
    // from 8192 samples per period), Newton from the linear eigenvalues and
    // the selection rule of the torus problem. Monodromy: RK4 over one
    // period (20000 steps; 80000 change ln|μ|/T by < 1e-3 1/s), J evaluated
    // pointwise on the trajectory, Re s = ln|μ_max| / T. Two orbits each:
    // φ = 0 (the rotor `simulate` integrates) and φ = π/10.
    let model = RotorModel::reference();
    for (name, omega1, u) in &must_show_points(&model) {
        for phase in [0.0, PI / 10.0] {
            let hill = orbit_stability(&model, *omega1, u, phase, 45, 8192).unwrap();
            let mono = monodromy::floquet_at_phase(&model, *omega1, u, 20000, phase)
                .unwrap()
                .max_exponent();
            // The criterion: 1 % of the monodromy exponent; near
            // zero an absolute floor, here 1e-5 ω1 (≈ 0.01 1/s, 100× below
            // the 1e-3 ω1, 10× the RK4 accuracy). None of these
            // points is near zero (|Re s| ≥ 2.7 1/s); measured gaps ≤ 0.06 %.
            let tol = (0.01 * mono.abs()).max(1e-5 * omega1);
            println!(
                "{name}: omega1 = {omega1:.3}, phi = {phase:.4}: Hill {:.4} ({:?}), monodromy {mono:.4}, gap {:.3} %",
                hill.max_exponent,
                hill.kind,
                100.0 * (hill.max_exponent - mono).abs() / mono.abs()
            );
            assert!(
                (hill.max_exponent - mono).abs() <= tol,
                "{name}, phi = {phase}: Hill {} vs monodromy {mono} (tol {tol})",
                hill.max_exponent
            );
            assert_eq!(hill.stable, mono < 0.0, "{name}, phi = {phase}");
        }
    }
}

/// Distance between two simulations of the full nonlinear EOM, one from the
/// harmonic-balance state and one from it plus `d0` on x_h, strobed every
/// period T = 10π/ω1: (times, distances).
fn perturbation_history(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
    d0: f64,
    periods: usize,
) -> Vec<(f64, f64)> {
    let (x, v) = hbm_state(model, omega1, u, 0.0, 0.0).unwrap();
    let mut y0 = [0.0; 16];
    y0[..8].copy_from_slice(&x);
    y0[8..].copy_from_slice(&v);
    let mut y1 = y0;
    y1[4] += d0;
    let opts = |y: [f64; 16]| SimulateOptions {
        rtol: 1e-11,
        atol: 1e-16,
        initial: InitialState::State(y),
        max_steps: 50_000_000,
        ..SimulateOptions::default()
    };
    let mut a = Simulator::new(model, omega1, 0.0, &opts(y0)).unwrap();
    let mut b = Simulator::new(model, omega1, 0.0, &opts(y1)).unwrap();
    let period = 10.0 * PI / omega1;
    let mut out = Vec::new();
    for n in 1..=periods {
        a.advance(period).unwrap();
        b.advance(period).unwrap();
        let d = (0..8)
            .map(|i| (a.state()[i] - b.state()[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        out.push((n as f64 * period, d));
    }
    out
}

#[test]
fn time_integration_departs_on_the_middle_branch() {
    let model = RotorModel::reference();
    let p = point_near(1111.0, false);
    let hill = analyse(&model, p.omega1, &p.u).unwrap();
    assert!(!hill.stable);
    let d0 = 1e-9;
    let h = perturbation_history(&model, p.omega1, &p.u, d0, 8);
    // Rate over periods 3..8: the stable components (Re s ≤ −8 1/s) have
    // decayed by ≥ e^{-0.7}, d ≪ δ (linear), and the unperturbed run has
    // not yet left the unstable orbit (it does after ≈ 0.3 s: the
    // harmonic-balance state is not an exact orbit).
    let (t1, d1) = h[2];
    let (t2, d2) = h[7];
    assert!(
        d2 < 1e-3 * model.params().delta,
        "left the linear regime: {d2}"
    );
    assert!(d2 > 5.0 * d0, "no departure: {h:?}");
    let rate = (d2 / d1).ln() / (t2 - t1);
    let (lo, hi) = monodromy_range(&model, p.omega1, &p.u);
    println!(
        "omega1 = {}: growth rate {rate:.3} 1/s, Hill exponent {:.3} 1/s (ratio {:.3}), single-orbit monodromy {lo:.3} .. {hi:.3}",
        p.omega1,
        hill.max_exponent,
        rate / hill.max_exponent
    );
    // The simulated orbit (φ = 0) grows at a single-orbit rate: within 20 %
    // of the monodromy spread over the orbit family.
    assert!(
        rate >= 0.8 * lo && rate <= 1.2 * hi,
        "rate {rate} vs monodromy {lo} .. {hi}"
    );
}

#[test]
fn time_integration_perturbation_decays_on_stable_branches() {
    let model = RotorModel::reference();
    for p in [point_near(1113.6, true), point_near(1085.0, true)] {
        let hill = analyse(&model, p.omega1, &p.u).unwrap();
        assert!(hill.stable);
        let h = perturbation_history(&model, p.omega1, &p.u, 1e-9, 16);
        let (t2, d2) = h[15];
        // The perturbation must shrink; at the predicted rate it would be
        // d0 e^{s t}; allow the slowest decay of the spread seen above (×3).
        println!(
            "omega1 = {}: d(t = {t2:.3}) = {d2:.3e}, predicted {:.3e}",
            p.omega1,
            1e-9 * (hill.max_exponent * t2).exp()
        );
        assert!(d2 < 0.5e-9, "omega1 = {}: {d2}", p.omega1);
    }
}

#[test]
fn high_speed_flags_agree_with_time_integration() {
    // sweep 1500–3400: the flags at five path points between 2600 and
    // 3100 rad/s against the nonlinear EOM started on the harmonic-balance
    // state with a 1e-8 m perturbation: an unstable point departs (the
    // perturbation grows ≥ 100× within 30 periods), a stable one settles
    // (it shrinks ≥ 2×).
    let model = RotorModel::reference();
    let s = SweepSettings::new(1500.0, 3400.0).unwrap();
    let b = sweep(&model, &s, &mut Silent);
    assert!(b.termination.is_success());
    let st = assess_path(&model, &b.points).unwrap();
    let mut checked = 0;
    for target in [2650.0, 2800.0, 2900.0, 2990.0, 3110.0] {
        let (i, p) = b
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.in_contact)
            .min_by(|a, b| {
                (a.1.omega1 - target)
                    .abs()
                    .total_cmp(&(b.1.omega1 - target).abs())
            })
            .unwrap();
        assert!((2600.0..=3100.0).contains(&p.omega1) || (p.omega1 - target).abs() < 20.0);
        let d0 = 1e-8;
        let h = perturbation_history(&model, p.omega1, &p.u, d0, 30);
        let growth = h.last().unwrap().1 / d0;
        println!(
            "omega1 = {:.2}: stable {} (max exponent {:.3} 1/s), perturbation ×{growth:.3e} after {:.3} s",
            p.omega1,
            st[i].stable,
            st[i].max_exponent,
            h.last().unwrap().0
        );
        if st[i].stable {
            assert!(
                growth < 0.5,
                "omega1 = {}: stable but grew ×{growth}",
                p.omega1
            );
        } else {
            assert!(
                growth > 100.0,
                "omega1 = {}: unstable but ×{growth}",
                p.omega1
            );
            // Initial growth rate (Must-show: within 20 % of the predicted
            // exponent); the average over the 30 periods includes the
            // projection of d0 on the growing mode (a constant factor).
            let rate = growth.ln() / h.last().unwrap().0;
            println!(
                "  growth rate {rate:.3} 1/s vs Hill {:.3} 1/s",
                st[i].max_exponent
            );
            assert!(
                (rate - st[i].max_exponent).abs() <= 0.2 * st[i].max_exponent,
                "omega1 = {}: rate {rate} vs {}",
                p.omega1,
                st[i].max_exponent
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 5);
}

/// Periods of the growth-rate fit: short, because the harmonic-balance
/// state is not an exact orbit (truncation) and the unperturbed run drifts
/// off it (at φ = 0 the rate per period rises from 13.2 to 14.5 1/s over
/// periods 1 … 7).
const PERIODS: usize = 4;

/// Growth of a perturbation along the dominant Floquet mode of the orbit
/// with HP phase `phase`, in the nonlinear EOM (that rotor's unbalance
/// phase): (measured rate over the first [`PERIODS`] periods, the orbit's
/// exponent).
fn eigen_start_growth(model: &RotorModel, p: &BranchPoint, phase: f64) -> (f64, f64) {
    // 5000 RK4 steps per period: the exponent agrees with 20000 to 1e-3 1/s.
    let (s_phi, mode) = dominant_mode(model, p.omega1, &p.u, 5000, phase).unwrap();
    let (x, v) = hbm_state(model, p.omega1, &p.u, 0.0, phase).unwrap();
    let mut y0 = [0.0; 16];
    y0[..8].copy_from_slice(&x);
    y0[8..].copy_from_slice(&v);
    let d0 = 1e-9;
    let scale = mode[..8].iter().map(|m| m * m).sum::<f64>().sqrt();
    let mut y1 = y0;
    for (y, m) in y1.iter_mut().zip(&mode) {
        *y += d0 * m / scale;
    }
    let opts = |y: [f64; 16]| SimulateOptions {
        rtol: 1e-11,
        atol: 1e-16,
        initial: InitialState::State(y),
        max_steps: 50_000_000,
        ..SimulateOptions::default()
    };
    let mut a = Simulator::new(model, p.omega1, phase, &opts(y0)).unwrap();
    let mut b = Simulator::new(model, p.omega1, phase, &opts(y1)).unwrap();
    let period = 10.0 * PI / p.omega1;
    let mut d = Vec::new();
    for _ in 0..PERIODS {
        a.advance(period).unwrap();
        b.advance(period).unwrap();
        d.push(
            (0..8)
                .map(|i| (a.state()[i] - b.state()[i]).powi(2))
                .sum::<f64>()
                .sqrt(),
        );
    }
    assert!(
        d[PERIODS - 1] < 1e-3 * model.params().delta,
        "left the linear regime: {d:?}"
    );
    (
        (d[PERIODS - 1] / d0).ln() / (PERIODS as f64 * period),
        s_phi,
    )
}

#[test]
fn middle_branch_growth_rate_against_hill_exponent() {
    // Why the growth rate of one simulation is not Hill's exponent, and
    // what is. λ = 6/5: the torus is a family of periodic orbits, one per
    // HP unbalance phase φ, and a simulated rotor lives on one of them; a
    // perturbation grows at that orbit's Floquet exponent s(φ) (on the
    // middle branch 8.5 … 13.0 1/s over φ, 13.0 at φ = 0). Hill's ansatz on
    // the torus (|k1| + |k2| ≤ 5) has no two harmonics of equal frequency
    // (k and k + (6, −5) are 11 apart), so it cannot tell the orbits apart:
    // its exponent is the torus value, which corresponds to the mean of
    // s(φ) over the family. Two corrections to the old measurement (one run
    // at φ = 0 from a perturbation on x_h alone, 14.4 1/s): start on the
    // dominant Floquet mode (from the monodromy matrix), so no decaying
    // component (Re s ≥ −8 1/s, not negligible against +13 1/s over a few
    // periods) biases the fit, and average the measured rates over the
    // orbit family (4 phases; the trapezoidal mean of s(φ) with 4 phases
    // differs from 16 by 0.3 %).
    let model = RotorModel::reference();
    let p = point_near(1111.0, false);
    let hill = analyse(&model, p.omega1, &p.u).unwrap();
    assert!(!hill.stable && hill.kind == ExponentKind::Real);
    let n = 4;
    let mut rates = Vec::new();
    for j in 0..n {
        let phase = 2.0 * PI / 5.0 * j as f64 / n as f64;
        let (rate, s_phi) = eigen_start_growth(&model, p, phase);
        println!("phi = {phase:.4}: growth rate {rate:.3} 1/s, orbit exponent {s_phi:.3} 1/s");
        // Each rotor grows at about its own orbit's exponent (measured
        // 13.35 vs 13.00 1/s at φ = 0, 10.48 vs 9.06 1/s at φ = π/10: the
        // harmonic-balance state is not an exact orbit, so the unperturbed
        // run drifts off it; see PERIODS). Not asserted per phase: the
        // Must-show is the comparison with Hill's exponent below.
        rates.push(rate);
    }
    let mean = rates.iter().sum::<f64>() / n as f64;
    println!(
        "omega1 = {}: mean growth rate {mean:.3} 1/s, Hill {:.3} 1/s (ratio {:.3})",
        p.omega1,
        hill.max_exponent,
        mean / hill.max_exponent
    );
    // Must-show: within 20 % of the predicted exponent.
    assert!(
        (mean - hill.max_exponent).abs() <= 0.2 * hill.max_exponent,
        "mean rate {mean} vs Hill {}",
        hill.max_exponent
    );
}
