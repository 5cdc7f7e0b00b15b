//! The time integrator against exact solutions: the linear (no-contact)
//! rotor, whose steady state is static sag + one complex 8×8 solve per
//! unbalance frequency; the HBM initial state; speed changes; and the
//! `dualrub simulate` binary (exit codes, JSON keys).

use std::f64::consts::PI;

use dualrub::simulate::{
    default_window, hbm_state, simulate, InitialState, SimulateOptions, Simulator, NSTATE,
};
use dualrub_core::layout::{NDOF, XH, XL, YH, YL};
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, RotorParams, Workspace64};
use nalgebra::SMatrix;
use num_complex::Complex;

mod common;
use common::bin;

type CMat8 = SMatrix<Complex<f64>, 8, 8>;
type CVec8 = SMatrix<Complex<f64>, 8, 1>;

/// The reference rotor with δ = 1 m: never in contact, so linear.
fn linear_model() -> RotorModel {
    let mut p = RotorParams::REFERENCE;
    p.delta = 1.0;
    RotorModel::new(p).unwrap()
}

/// The exact linear steady state: U(t) = U_s + Re(z1 e^{iω1 t}) +
/// Re(z2 e^{i(ω2 t + φ)}), with (K̃ − ω²M + iωC̃) z = f,
/// f1 = lp (1, −i) on (x_l, y_l), f2 = hp (1, −i) on (x_h, y_h)
/// (cos θ = Re e^{iθ}, sin θ = Re(−i e^{iθ})).
struct Exact {
    sag: [f64; NDOF],
    z: [CVec8; 2],
    w: [f64; 2],
    phi: f64,
}

impl Exact {
    fn new(model: &RotorModel, omega1: f64, phi: f64) -> Self {
        let k = model.k_total();
        let sag = k.lu().solve(&model.gravity).unwrap();
        let c = model.c_total(omega1);
        let (lp, hp) = model.unbalance(omega1);
        let w = [omega1, model.lambda() * omega1];
        let mut z = [CVec8::zeros(); 2];
        for (r, (&wr, (amp, [ix, iy]))) in
            w.iter().zip([(lp, [XL, YL]), (hp, [XH, YH])]).enumerate()
        {
            let d = CMat8::from_fn(|i, j| {
                Complex::new(k[(i, j)] - wr * wr * model.m[(i, j)], wr * c[(i, j)])
            });
            let mut f = CVec8::zeros();
            f[ix] = Complex::new(amp, 0.0);
            f[iy] = Complex::new(0.0, -amp);
            z[r] = d.lu().solve(&f).unwrap();
        }
        let mut s = [0.0; NDOF];
        s.copy_from_slice(sag.as_slice());
        Exact { sag: s, z, w, phi }
    }

    /// (U, U̇) at time t.
    fn state(&self, t: f64) -> [f64; NSTATE] {
        let mut y = [0.0; NSTATE];
        let e: [Complex<f64>; 2] = [
            Complex::from_polar(1.0, self.w[0] * t),
            Complex::from_polar(1.0, self.w[1] * t + self.phi),
        ];
        for d in 0..NDOF {
            y[d] = self.sag[d];
            for r in 0..2 {
                let v = self.z[r][d] * e[r];
                y[d] += v.re;
                y[NDOF + d] += (Complex::new(0.0, self.w[r]) * v).re;
            }
        }
        y
    }

    /// max over one common period (5 LP revolutions for λ = 6/5) of the
    /// radius of (x, y) = DOFs (ix, iy), by dense sampling + parabolic
    /// refinement.
    fn radius_max(&self, ix: usize, iy: usize) -> f64 {
        let period = 5.0 * 2.0 * PI / self.w[0];
        let n = 200_000;
        let r = |t: f64| {
            let y = self.state(t);
            (y[ix] * y[ix] + y[iy] * y[iy]).sqrt()
        };
        let (mut best, mut tb) = (0.0, 0.0);
        for i in 0..n {
            let t = period * i as f64 / n as f64;
            let v = r(t);
            if v > best {
                best = v;
                tb = t;
            }
        }
        let h = period / n as f64;
        let (a, b, c) = (r(tb - h), best, r(tb + h));
        let den = a - 2.0 * b + c;
        if den < 0.0 {
            best - (c - a).powi(2) / (8.0 * den)
        } else {
            best
        }
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn linear_rotor_reaches_the_exact_steady_state() {
    let model = linear_model();
    for (omega1, phi) in [(600.0, 0.0), (1000.0, 0.9)] {
        let opts = SimulateOptions {
            rtol: 1e-10,
            atol: 1e-14,
            hp_phase: phi,
            ..SimulateOptions::default()
        };
        let mut sim = Simulator::new(&model, omega1, phi, &opts).unwrap();
        // The slowest mode decays as e^{−35 t}: after 1 s the transient is
        // e^{−35} ≈ 6e-16 of the initial offset, far below the tolerance.
        sim.advance(1.0).unwrap();
        let exact = Exact::new(&model, omega1, phi).state(sim.time());
        let y = sim.state();
        let (du, dv) = (max_abs(&exact[..NDOF]), max_abs(&exact[NDOF..]));
        for i in 0..NSTATE {
            // Global error of rtol = 1e-10 over ~10⁴ steps: 1e-7 of the
            // largest displacement / velocity is a wide bound for it.
            let scale = if i < NDOF { du } else { dv };
            assert!(
                (y[i] - exact[i]).abs() < 1e-7 * scale,
                "omega1 {omega1}, state {i}: {} vs {}",
                y[i],
                exact[i]
            );
        }
    }
}

#[test]
fn linear_amplitudes_equal_the_exact_time_maximum() {
    let model = linear_model();
    for omega1 in [600.0, 1100.0] {
        let exact = Exact::new(&model, omega1, 0.0);
        let r = simulate(&model, omega1, &SimulateOptions::default()).unwrap();
        let (rl, rh) = (exact.radius_max(XL, YL), exact.radius_max(XH, YH));
        // Default tolerances (rtol 1e-6) and Hermite peak interpolation:
        // measured ≤ 1.2e-8 relative; 1e-6 leaves room for other platforms.
        assert!(
            (r.r_l / rl - 1.0).abs() < 1e-6,
            "{omega1}: {} vs {rl}",
            r.r_l
        );
        assert!(
            (r.r_h / rh - 1.0).abs() < 1e-6,
            "{omega1}: {} vs {rh}",
            r.r_h
        );
        eprintln!(
            "omega1 {omega1}: r_l {:.2e}, r_h {:.2e} (relative error)",
            r.r_l / rl - 1.0,
            r.r_h / rh - 1.0
        );
        assert_eq!(r.t_end, 1.0 + default_window(omega1));
        assert_eq!(r.phases.len(), 1);
    }
}

#[test]
fn hbm_initial_state_is_the_linear_steady_state() {
    let model = linear_model();
    let omega1 = 800.0;
    let mut ws = Box::new(Workspace64::new());
    solve(
        &model,
        &mut ws,
        omega1,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
    .unwrap();
    let u = ws.condensed().to_vec();
    let phi = 0.3;
    let exact = Exact::new(&model, omega1, phi);
    let (pu, pv) = hbm_state(&model, omega1, &u, 0.0, phi).unwrap();
    let e0 = exact.state(0.0);
    for d in 0..NDOF {
        // The HBM linear solution is the exact one (same receptance):
        // rounding only.
        assert!((pu[d] - e0[d]).abs() < 1e-12 * max_abs(&e0[..NDOF]), "u{d}");
        assert!(
            (pv[d] - e0[NDOF + d]).abs() < 1e-12 * max_abs(&e0[NDOF..]),
            "v{d}"
        );
    }
    // Started on the steady state there is no transient: the amplitude of
    // a short window already equals the exact time maximum.
    let opts = SimulateOptions {
        initial: InitialState::Hbm(u),
        hp_phase: phi,
        transient: 0.0,
        t_end: Some(5.0 * 2.0 * PI / omega1),
        rtol: 1e-10,
        atol: 1e-14,
        ..SimulateOptions::default()
    };
    let r = simulate(&model, omega1, &opts).unwrap();
    let rh = exact.radius_max(XH, YH);
    assert!((r.r_h / rh - 1.0).abs() < 1e-7, "{} vs {rh}", r.r_h);
}

#[test]
fn a_speed_step_to_the_same_speed_changes_nothing() {
    let model = RotorModel::reference();
    let opts = SimulateOptions::default();
    let mut a = Simulator::new(&model, 1100.0, 0.0, &opts).unwrap();
    let mut b = a.clone();
    a.advance(0.3).unwrap();
    for _ in 0..6 {
        b.advance(0.05).unwrap();
        b.set_speed(1100.0).unwrap();
    }
    assert!((a.time() - b.time()).abs() < 1e-12);
    let (ya, yb) = (a.state(), b.state());
    for i in 0..NSTATE {
        // Same trajectory up to the integration tolerance (the stage cuts
        // change the step sequence).
        let scale = if i < NDOF {
            max_abs(&ya[..NDOF])
        } else {
            max_abs(&ya[NDOF..])
        };
        assert!(
            (ya[i] - yb[i]).abs() < 1e-4 * scale,
            "{i}: {} vs {}",
            ya[i],
            yb[i]
        );
    }
}

#[test]
fn the_binary_reports_json_and_rejects_bad_input() {
    let o = bin()
        .args([
            "simulate",
            "--omega",
            "700",
            "--transient",
            "0.3",
            "--t-end",
            "0.4",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&String> = obj.keys().collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "omega1",
            "omega2",
            "r_h",
            "r_l",
            "steps",
            "t_end",
            "transient"
        ]
    );
    assert_eq!(v["omega1"], 700.0);
    assert_eq!(v["omega2"], 840.0);
    assert_eq!(v["t_end"], 0.4);
    assert_eq!(v["transient"], 0.3);
    assert!(v["steps"].as_u64().unwrap() > 1000);

    for (args, needle) in [
        (&["simulate", "--omega", "-3"][..], "omega"),
        (&["simulate", "--omega", "NaN"], "omega"),
        (
            &[
                "simulate",
                "--omega",
                "600",
                "--t-end",
                "0.5",
                "--transient",
                "0.5",
            ],
            "--t-end",
        ),
        (&["simulate", "--omega", "600", "--t-end", "0.2"], "--t-end"),
        (
            &["simulate", "--omega", "600", "--transient", "-1"],
            "transient",
        ),
        (&["simulate", "--omega", "600", "--atol", "2"], "--atol"),
        (
            &[
                "simulate",
                "--omega",
                "600",
                "--params",
                "/nonexistent/rotor.toml",
            ],
            "nonexistent",
        ),
    ] {
        let o = bin().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(
            o.status.code().is_some() && !err.contains("panicked"),
            "{err}"
        );
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
}
