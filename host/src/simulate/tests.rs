//! Unit tests of the simulation module.

use std::f64::consts::PI;

use dualrub_core::layout::{NDOF, XH, XL, YH, YL};
use dualrub_core::model::Vec8;
use dualrub_core::{RotorModel, RotorParams};

use super::dopri::{Step, System};
use super::peaks::{PeakTracker, ROTORS};
use super::simulator::initial_state;
use super::*;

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
    let wrap = |a: f64, b: f64| ((a - b).rem_euclid(2.0 * PI)).min((b - a).rem_euclid(2.0 * PI));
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
