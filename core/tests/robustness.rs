//! Acceptance tests 7–8: bad parameters give errors that name the field as
//! written in rotor.toml; Newton from wild initial guesses returns an error
//! or a finite solution that satisfies the residual — never a panic or NaN.

mod common;

use common::*;
use dualrub_core::dft::SparseDft;
use dualrub_core::layout::{Dims, Nh5, Order};
use dualrub_core::newton::NewtonSystem;
use dualrub_core::{
    solve, Error, Guess, NewtonOptions, RotorModel, RotorParams, Workspace, Workspace32,
    Workspace64,
};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

/// `text` contains `word` delimited by non-identifier characters (so that
/// "Khl" does not count as "hl", nor "e12" as "e1").
fn contains_word(text: &str, word: &str) -> bool {
    text.match_indices(word).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + word.len()..].chars().next();
        let ident = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
        !ident(before) && !ident(after)
    })
}

/// Every `[rotor]` key of rotor.toml with its struct field and whether 0 is
/// admissible (damping, friction, eccentricities and gravity may vanish;
/// masses, inertias, lengths, stiffnesses, clearance and λ may not).
macro_rules! for_each_field {
    ($m:ident) => {
        $m!(ml, "ml", false);
        $m!(mh, "mh", false);
        $m!(jdl, "Jdl", false);
        $m!(jdh, "Jdh", false);
        $m!(jpl, "Jpl", false);
        $m!(jph, "Jph", false);
        $m!(l1, "L1", false);
        $m!(l2, "L2", false);
        $m!(l3, "L3", false);
        $m!(l4, "L4", false);
        $m!(l5, "L5", false);
        $m!(k1, "K1", false);
        $m!(k2, "K2", false);
        $m!(k3, "K3", false);
        $m!(khl, "Khl", false);
        $m!(c1, "C1", true);
        $m!(c2, "C2", true);
        $m!(c3, "C3", true);
        $m!(e1, "e1", true);
        $m!(e2, "e2", true);
        $m!(kc, "Kc", false);
        $m!(delta, "delta", false);
        $m!(mu, "mu", true);
        $m!(lam, "lam", false);
        $m!(g, "g", true);
    };
}

fn expect_field_error(p: RotorParams, key: &str, bad: f64) {
    match RotorModel::new(p) {
        Err(e @ Error::InvalidParameter { field, value, .. }) => {
            let text = e.to_string();
            assert!(
                contains_word(&text, key),
                "{key} = {bad}: message {text:?} does not name {key}"
            );
            assert_eq!(field.name(), key, "{key} = {bad}: wrong field {field:?}");
            assert!(
                value == bad || (value.is_nan() && bad.is_nan()),
                "{key}: value {value}"
            );
        }
        other => panic!("{key} = {bad}: expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn the_issue_examples_name_their_field() {
    let r = RotorParams::REFERENCE;
    expect_field_error(RotorParams { mh: -1.0, ..r }, "mh", -1.0);
    expect_field_error(RotorParams { kc: f64::NAN, ..r }, "Kc", f64::NAN);
    expect_field_error(RotorParams { delta: 0.0, ..r }, "delta", 0.0);
    expect_field_error(RotorParams { c1: -1.0, ..r }, "C1", -1.0);
}

#[test]
fn every_field_rejects_nan_inf_negative_and_zero_when_required() {
    let r = RotorParams::REFERENCE;
    macro_rules! check {
        ($f:ident, $key:literal, $zero_ok:expr) => {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, -1e-300] {
                expect_field_error(RotorParams { $f: bad, ..r }, $key, bad);
            }
            let zero = RotorModel::new(RotorParams { $f: 0.0, ..r });
            if $zero_ok {
                assert!(zero.is_ok(), "{} = 0 must be accepted: {:?}", $key, zero);
            } else {
                expect_field_error(RotorParams { $f: 0.0, ..r }, $key, 0.0);
            }
            // A small positive value is physical.
            assert!(
                RotorModel::new(RotorParams {
                    $f: r.$f * 0.5,
                    ..r
                })
                .is_ok(),
                "{}",
                $key
            );
        };
    }
    for_each_field!(check);
}

/// Smallest λ > 1 at which some k with 0 < |k1| + |k2| ≤ nh has zero
/// frequency k1 + λ k2 = 0 (brute force over the diamond).
fn lambda_limit(nh: i32) -> f64 {
    let mut best = f64::INFINITY;
    for k1 in -nh..=nh {
        for k2 in -nh..=nh {
            if k2 != 0 && k1.abs() + k2.abs() <= nh {
                let l = -(k1 as f64) / k2 as f64;
                if l > 1.0 && l < best {
                    best = l;
                }
            }
        }
    }
    best
}

fn prepare_with_lambda<D: Dims, const N: usize>(lam: f64) -> Result<(), Error> {
    let model = RotorModel::new(RotorParams {
        lam,
        ..RotorParams::REFERENCE
    })?;
    let mut ws: Box<Workspace<SparseDft<f64>, D, N>> = Box::new(Workspace::new());
    ws.prepare(&model, 1000.0)
}

#[test]
fn speed_ratio_outside_harmonic_set_range_is_rejected() {
    // Nh = 5: the harmonic set is valid for 1 < λ < 3/2 (k = (−3, 2)).
    let max5 = lambda_limit(5);
    assert_eq!(max5, 1.5);
    for lam in [1.0, 0.5, max5, 1.7, 3.0] {
        let model = RotorModel::new(RotorParams {
            lam,
            ..RotorParams::REFERENCE
        })
        .unwrap();
        let mut ws = ws64();
        let e = solve(
            &model,
            &mut ws,
            1000.0,
            Guess::Linear,
            &NewtonOptions::default_for::<f64>(),
        )
        .expect_err("λ out of range");
        match e {
            Error::SpeedRatioOutOfRange { lambda, max } => {
                assert_eq!(lambda, lam);
                assert_eq!(max, max5);
            }
            other => panic!("λ = {lam}: {other:?}"),
        }
        let text = e.to_string();
        assert!(contains_word(&text, "lam"), "λ = {lam}: {text:?}");
    }
    // Just inside the open interval both ways.
    assert!(prepare_with_lambda::<Nh5, 32>(1.0 + 1e-6).is_ok());
    assert!(prepare_with_lambda::<Nh5, 32>(max5 - 1e-6).is_ok());
    // Nh = 7 is stricter (k = (−4, 3)): λ = 1.4 valid for Nh 5, not for 7.
    let max7 = lambda_limit(7);
    assert!((max7 - 4.0 / 3.0).abs() < 1e-15);
    assert!(prepare_with_lambda::<Nh5, 32>(1.4).is_ok());
    assert!(matches!(
        prepare_with_lambda::<Order<7>, 32>(1.4),
        Err(Error::SpeedRatioOutOfRange { .. })
    ));
    // Nh = 2 has no such λ: any λ > 1 is fine, λ = 1 is not (k = (−1, 1)).
    assert!(lambda_limit(2).is_infinite());
    assert!(prepare_with_lambda::<Order<2>, 16>(7.0).is_ok());
    assert!(prepare_with_lambda::<Order<2>, 16>(1.0).is_err());
}

#[test]
fn bad_speed_is_rejected() {
    let model = RotorModel::reference();
    let mut ws = ws64();
    let opts = NewtonOptions::default_for::<f64>();
    for w in [
        -5.0,
        -1e-12,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        dualrub_core::OMEGA_MAX * 1.01,
    ] {
        let e = solve(&model, &mut ws, w, Guess::Linear, &opts).expect_err("bad ω1");
        assert!(
            matches!(e, Error::SpeedOutOfRange { omega1 } if omega1 == w || (w.is_nan() && omega1.is_nan())),
            "ω1 = {w}: {e:?}"
        );
        assert!(contains_word(&e.to_string(), "omega1"), "{e}");
        // A failed prepare leaves the workspace unusable for Newton, not half-prepared.
        assert!(ws.newton(&opts).is_err());
    }
}

/// ω1 = 0 is admissible: no unbalance, every harmonic is static, and the
/// solution is the gravity sag K̃⁻¹ Q_s (independent nalgebra solve).
#[test]
fn zero_speed_gives_the_static_sag() {
    let model = RotorModel::reference();
    let mut ws = ws64();
    let s = solve(
        &model,
        &mut ws,
        0.0,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
    .unwrap();
    let lin = linear_reference(&model, 0.0);
    let sag = lin.sag[XH].hypot(lin.sag[YH]);
    assert!(sag < model.params().delta);
    // Both are one LU solve of K̃: agreement to rounding.
    assert!((s.r_h - sag).abs() <= 1e-12 * sag, "{} vs {sag}", s.r_h);
}

#[test]
fn bad_newton_options_are_rejected_by_name() {
    let model = RotorModel::reference();
    let mut ws = ws64();
    let base = NewtonOptions::default_for::<f64>();
    let cases: [(NewtonOptions, &str); 8] = [
        (
            NewtonOptions {
                max_iterations: 0,
                ..base
            },
            "max_iterations",
        ),
        (
            NewtonOptions {
                max_iterations: 1001,
                ..base
            },
            "max_iterations",
        ),
        (
            NewtonOptions {
                step_tolerance: 0.0,
                ..base
            },
            "step_tolerance",
        ),
        (
            NewtonOptions {
                step_tolerance: f64::NAN,
                ..base
            },
            "step_tolerance",
        ),
        (
            NewtonOptions {
                step_tolerance: 1.0,
                ..base
            },
            "step_tolerance",
        ),
        (
            NewtonOptions {
                scale: -1.0,
                ..base
            },
            "scale",
        ),
        (
            NewtonOptions {
                scale: f64::INFINITY,
                ..base
            },
            "scale",
        ),
        (
            NewtonOptions {
                max_halvings: 31,
                ..base
            },
            "max_halvings",
        ),
    ];
    for (opts, name) in cases {
        let e = solve(&model, &mut ws, 1100.0, Guess::Linear, &opts).expect_err(name);
        assert!(
            matches!(e, Error::InvalidOption { name: n, .. } if n == name),
            "{name}: {e:?}"
        );
        assert!(contains_word(&e.to_string(), name), "{e}");
    }
}

/// Degenerate amplitude grids (0..=3 are raised to 4) still give a genuine,
/// finite value not above the true maximum (zoomed brute-force scan).
#[test]
fn tiny_amplitude_grids_are_safe() {
    let model = RotorModel::reference();
    let mut ws = ws64();
    solve(
        &model,
        &mut ws,
        1100.0,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
    .unwrap();
    let nx = Nh5::NX;
    let (mut x, mut y) = (vec![0.0; nx], vec![0.0; nx]);
    ws.recover_dof(XH, &mut x);
    ws.recover_dof(YH, &mut y);
    let top = scan_max_zoom(Nh5::SET, &x, &y, 256).0;
    for grid in 0..=4 {
        let (_, ph) = ws.amplitudes(grid);
        assert!(ph.radius.is_finite() && ph.radius > 0.0, "grid {grid}");
        // Never above the maximum (1e-12: rounding of different sums).
        assert!(
            ph.radius <= top * (1.0 + 1e-12),
            "grid {grid}: {} > {top}",
            ph.radius
        );
        let at = radius(Nh5::SET, &x, &y, ph.tau1, ph.tau2);
        assert!(
            (at - ph.radius).abs() <= 1e-12 * at,
            "grid {grid}: not a value of r"
        );
    }
}

#[test]
fn newton_before_prepare_is_an_error() {
    let mut ws = ws64();
    assert!(ws.newton(&NewtonOptions::default_for::<f64>()).is_err());
}

// ---------------------------------------------------------------------------
// Wild initial guesses.
// ---------------------------------------------------------------------------

const SPEEDS: [f64; 5] = [300.0, 880.0, 1065.0, 1100.0, 1300.0];

/// One entry of a wild guess.
fn wild_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => (-1.0f64..1.0, -12i32..3).prop_map(|(m, e)| m * 10f64.powi(e)),
        1 => (-1.0f64..1.0, 20i32..300).prop_map(|(m, e)| m * 10f64.powi(e)),
        1 => (-1.0f64..1.0, 290i32..320).prop_map(|(m, e)| m * 10f64.powi(-e)),
        1 => Just(0.0),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(f64::MAX), Just(-f64::MIN_POSITIVE)],
    ]
}

/// A wild guess: a global pattern plus per-entry values.
fn wild_guess() -> impl Strategy<Value = Vec<f64>> {
    let n = Nh5::NQ;
    prop_oneof![
        // Every entry drawn independently from the wild mix.
        prop::collection::vec(wild_value(), n),
        // One uniform scale 10^e, e in [−15, 15], random signs: finite but
        // far from the solution (tests damping and overflow handling).
        (prop::collection::vec(-1.0f64..1.0, n), -15i32..15)
            .prop_map(|(v, e)| v.into_iter().map(|x| x * 10f64.powi(e)).collect()),
        // Sensible magnitudes with a single poisoned entry.
        (prop::collection::vec(-3e-4f64..3e-4, n), 0..n, wild_value()).prop_map(|(mut v, i, w)| {
            v[i] = w;
            v
        }),
    ]
}

/// Condensed residual ‖g(u)‖∞ relative to ‖g(0)‖∞ (the linear forcing).
fn relative_residual(ws: &mut Workspace64, u: &[f64]) -> f64 {
    let n = u.len();
    let (mut g, mut g0) = (vec![0.0; n], vec![0.0; n]);
    let mut sys = ws.condensed_system();
    sys.residual(u, &mut g);
    sys.residual(&vec![0.0; n], &mut g0);
    inf_norm(&g) / inf_norm(&g0)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        // Failing seeds are kept in core/tests/proptest-regressions/ (committed).
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "tests/proptest-regressions/robustness.txt",
        ))),
        ..ProptestConfig::default()
    })]

    #[test]
    fn newton_from_wild_guess_f64(speed in 0usize..SPEEDS.len(), guess in wild_guess()) {
        let model = RotorModel::reference();
        let omega1 = SPEEDS[speed];
        let opts = NewtonOptions::default_for::<f64>();
        let mut ws = ws64();
        ws.prepare(&model, omega1).unwrap();
        ws.condensed_mut().copy_from_slice(&guess);
        match ws.newton(&opts) {
            Ok(rep) => {
                let u = ws.condensed().to_vec();
                prop_assert!(u.iter().all(|v| v.is_finite()), "Ok with non-finite coefficients");
                prop_assert!(rep.residual_norm.is_finite() && rep.step_norm.is_finite());
                // Converged (‖ΔX‖ ≤ 1e-11‖X‖): the residual is ~‖J‖·1e-11‖X‖,
                // ≲ 1e-9 of the forcing; 1e-8 allows for resonance amplification.
                let res = relative_residual(&mut ws, &u);
                prop_assert!(res <= 1e-8, "Ok but ‖g‖/‖g(0)‖ = {res:.3e}");
                let (pl, ph) = ws.amplitudes(32);
                prop_assert!(pl.radius.is_finite() && ph.radius.is_finite());
            }
            Err(e) => {
                // Any error is acceptable; its message must render.
                prop_assert!(!e.to_string().is_empty());
            }
        }
        // The workspace is not poisoned: a fresh linear-guess solve works and
        // gives the same amplitude as a brand-new workspace (bit-identical
        // arithmetic on identical inputs; 1e-12 for safety).
        let s = solve(&model, &mut ws, omega1, Guess::Linear, &opts).unwrap();
        let mut fresh = ws64();
        let t = solve(&model, &mut fresh, omega1, Guess::Linear, &opts).unwrap();
        prop_assert!((s.r_h - t.r_h).abs() <= 1e-12 * t.r_h);
    }

    #[test]
    fn newton_from_wild_guess_f32(speed in 0usize..SPEEDS.len(), guess in wild_guess()) {
        let model = RotorModel::reference();
        let omega1 = SPEEDS[speed];
        let opts = NewtonOptions::default_for::<f32>();
        let mut ws = Box::new(Workspace32::new());
        ws.prepare(&model, omega1).unwrap();
        for (d, &v) in ws.condensed_mut().iter_mut().zip(&guess) {
            *d = v as f32; // huge values overflow to ±inf, tiny ones flush
        }
        if let Ok(rep) = ws.newton(&opts) {
            let u: Vec<f64> = ws.condensed().iter().map(|&v| v as f64).collect();
            prop_assert!(u.iter().all(|v| v.is_finite()), "Ok with non-finite coefficients");
            prop_assert!(rep.residual_norm.is_finite());
            // Judge the f32 solution with the f64 residual: f32 rounding of
            // the coefficients and the 2e-5 step stop give ≲ 1e-4 (see
            // precision.rs); 1e-3 is the bound.
            let mut w64 = ws64();
            w64.prepare(&model, omega1).unwrap();
            let res = relative_residual(&mut w64, &u);
            prop_assert!(res <= 1e-3, "Ok but f64 ‖g‖/‖g(0)‖ = {res:.3e}");
        }
    }
}
