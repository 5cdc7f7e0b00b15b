//! Independent references shared by the sweep and measure tests: the exact
//! linear steady state (nalgebra), a brute-force torus maximum and the rub
//! indicator of harmonic-balance coefficients.
#![allow(dead_code)]

use dualrub_core::RotorModel;
use nalgebra::{Complex, SMatrix, SVector};

/// Complex f64.
pub type C = Complex<f64>;

/// Exact linear steady state, independent of the core's receptance code:
/// static sag K̃⁻¹Q_s plus two complex 8×8 solves (model.md "Known facts").
/// Returns (static, LP-synchronous amplitude, HP-synchronous amplitude),
/// complex amplitudes a − ib of every DOF.
pub fn exact_linear(model: &RotorModel, w1: f64) -> ([f64; 8], [C; 8], [C; 8]) {
    let p = model.params();
    let kt = model.k_total();
    let ct = model.c_total(w1);
    let sag = kt.lu().solve(&model.gravity).expect("K̃ regular");
    let solve = |w: f64, f: SVector<C, 8>| {
        let z = SMatrix::<C, 8, 8>::from_fn(|r, c| {
            C::new(kt[(r, c)] - w * w * model.m[(r, c)], w * ct[(r, c)])
        });
        z.lu().solve(&f).expect("Z regular")
    };
    let w2 = p.lam * w1;
    let mut f1 = SVector::<C, 8>::zeros();
    f1[0] = C::new(p.ml * p.e1 * w1 * w1, 0.0);
    f1[1] = C::new(0.0, -p.ml * p.e1 * w1 * w1);
    let mut f2 = SVector::<C, 8>::zeros();
    f2[4] = C::new(p.mh * p.e2 * w2 * w2, 0.0);
    f2[5] = C::new(0.0, -p.mh * p.e2 * w2 * w2);
    let a1 = solve(w1, f1);
    let a2 = solve(w2, f2);
    (
        core::array::from_fn(|i| sag[i]),
        core::array::from_fn(|i| a1[i]),
        core::array::from_fn(|i| a2[i]),
    )
}

/// max over the torus of √(x² + y²) for x = s + Re(A e^{iτ1}) + Re(B e^{iτ2}),
/// by a 600² scan followed by three zoomed 60² scans (each ±2 cells).
pub fn torus_max(s: [f64; 2], a: [C; 2], b: [C; 2]) -> f64 {
    let r = |t1: f64, t2: f64| {
        let e1 = C::new(t1.cos(), t1.sin());
        let e2 = C::new(t2.cos(), t2.sin());
        let x = s[0] + (a[0] * e1).re + (b[0] * e2).re;
        let y = s[1] + (a[1] * e1).re + (b[1] * e2).re;
        (x * x + y * y).sqrt()
    };
    let n = 600;
    let h = 2.0 * std::f64::consts::PI / n as f64;
    let mut best = (0.0, 0.0, -1.0);
    for i in 0..n {
        for j in 0..n {
            let (t1, t2) = (i as f64 * h, j as f64 * h);
            let v = r(t1, t2);
            if v > best.2 {
                best = (t1, t2, v);
            }
        }
    }
    let mut span = 2.0 * h;
    for _ in 0..3 {
        let (c1, c2) = (best.0, best.1);
        for i in 0..=60 {
            for j in 0..=60 {
                let t1 = c1 - span + 2.0 * span * i as f64 / 60.0;
                let t2 = c2 - span + 2.0 * span * j as f64 / 60.0;
                let v = r(t1, t2);
                if v > best.2 {
                    best = (t1, t2, v);
                }
            }
        }
        span /= 15.0;
    }
    best.2
}

/// The reference rotor with `e2`, `delta` replaced (the variants:
/// e2 = 0 with δ = 2.6e-4 "V26" or δ = 2.5e-4 "V25").
pub fn variant(e2: f64, delta: f64) -> RotorModel {
    let mut p = *RotorModel::reference().params();
    p.e2 = e2;
    p.delta = delta;
    RotorModel::new(p).expect("valid variant")
}

/// Torus maximum of r_h of the exact linear steady state at `w1`.
pub fn linear_r_h(model: &RotorModel, w1: f64) -> f64 {
    let (s, a1, a2) = exact_linear(model, w1);
    torus_max([s[4], s[5]], [a1[4], a1[5]], [a2[4], a2[5]])
}

/// Grazing speed in [lo, hi] (r_h,lin − δ changes sign there, asserted) by
/// plain bisection on the exact linear torus maximum, to 1e-9 rad/s.
pub fn grazing_speed(model: &RotorModel, lo: f64, hi: f64) -> f64 {
    let delta = model.params().delta;
    let (mut a, mut b) = (lo, hi);
    let fa = linear_r_h(model, a) - delta;
    let fb = linear_r_h(model, b) - delta;
    assert!(
        fa * fb < 0.0,
        "no grazing speed in [{lo}, {hi}]: {fa:e}, {fb:e}"
    );
    while b - a > 1e-9 {
        let m = 0.5 * (a + b);
        let fm = linear_r_h(model, m) - delta;
        if (fm > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The rub indicator of HB probe coefficients, written here from its
/// definition (energy of the HP combination tones over the HP
/// fundamentals), independent of the core's `measure`.
pub fn hb_rub_indicator(c: &dualrub::measure::ProbeCoefficients) -> f64 {
    use dualrub_core::{Dims, Nh5};
    let (mut fund, mut comb) = (0.0, 0.0);
    for (j, h) in <Nh5 as Dims>::SET.iter().enumerate().skip(1) {
        for ch in 2..4 {
            let e = c[ch][2 * j - 1].powi(2) + c[ch][2 * j].powi(2);
            if matches!((h.k1, h.k2), (1, 0) | (0, 1)) {
                fund += e;
            } else {
                comb += e;
            }
        }
    }
    comb / fund
}
