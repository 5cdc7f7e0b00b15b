//! Tests of the integrator on problems with exact solutions.

use super::*;

struct Decay(f64);
impl System<1> for Decay {
    fn rhs(&self, _t: f64, y: &[f64; 1], dy: &mut [f64; 1]) {
        dy[0] = self.0 * y[0];
    }
}

/// y'' + 2ζω y' + ω² y = cos(Ω t), as a 2-state system.
struct Forced {
    w: f64,
    z: f64,
    big_w: f64,
}
impl System<2> for Forced {
    fn rhs(&self, t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = y[1];
        dy[1] = (self.big_w * t).cos() - 2.0 * self.z * self.w * y[1] - self.w * self.w * y[0];
    }
}

#[test]
fn exponential_decay_to_tolerance() {
    for rtol in [1e-6, 1e-9, 1e-12] {
        let tol = Tolerances {
            rtol,
            atol: rtol * 1e-3,
            ..Tolerances::default()
        };
        let mut ig = Dopri5::new(tol);
        let (mut t, mut y) = (0.0, [1.0]);
        ig.integrate(&Decay(-1.0), &mut t, &mut y, 5.0, |_| {})
            .unwrap();
        assert_eq!(t, 5.0);
        let exact = (-5.0f64).exp();
        // Global error of an error-per-step controller: a small multiple
        // of the tolerance (10× allows for accumulation over the steps).
        let rel = (y[0] - exact).abs() / exact;
        assert!(rel < 10.0 * rtol, "rtol {rtol}: rel error {rel:e}");
    }
}

#[test]
fn fifth_order_with_fixed_steps() {
    // With error control disabled (huge tolerances, h_max fixed), the
    // global error of the propagated 5th-order solution falls as h⁵.
    let errs: Vec<f64> = [0.1, 0.05, 0.025]
        .iter()
        .map(|&h| {
            let tol = Tolerances {
                rtol: 1e3,
                atol: 1e3,
                h_max: h,
                ..Tolerances::default()
            };
            let mut ig = Dopri5::new(tol);
            let (mut t, mut y) = (0.0, [1.0]);
            ig.integrate(&Decay(-2.0), &mut t, &mut y, 2.0, |_| {})
                .unwrap();
            (y[0] - (-4.0f64).exp()).abs()
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (order - 5.0).abs() < 0.3,
            "observed order {order}: {errs:?}"
        );
    }
}

#[test]
fn forced_oscillator_steady_state() {
    let s = Forced {
        w: 10.0,
        z: 0.05,
        big_w: 7.0,
    };
    let tol = Tolerances {
        rtol: 1e-10,
        atol: 1e-13,
        ..Tolerances::default()
    };
    let mut ig = Dopri5::new(tol);
    let (mut t, mut y) = (0.0, [0.0, 0.0]);
    let t_end = 40.0; // transient decays as exp(−0.5 t): e^−20
    ig.integrate(&s, &mut t, &mut y, t_end, |_| {}).unwrap();
    // Exact steady state: Re(X e^{iΩt}), X = 1 / (ω² − Ω² + 2iζωΩ).
    let (re, im) = (s.w * s.w - s.big_w * s.big_w, 2.0 * s.z * s.w * s.big_w);
    let d = re * re + im * im;
    let (xr, xi) = (re / d, -im / d);
    let wt = s.big_w * t_end;
    let x = xr * wt.cos() - xi * wt.sin();
    let v = -s.big_w * (xr * wt.sin() + xi * wt.cos());
    let amp = d.sqrt().recip();
    assert!((y[0] - x).abs() < 1e-7 * amp, "{} vs {x}", y[0]);
    assert!((y[1] - v).abs() < 1e-7 * amp * s.big_w, "{} vs {v}", y[1]);
    let c = ig.counters();
    assert!(c.accepted > 100 && c.evaluations >= 6 * c.accepted);
}

#[test]
fn stages_split_anywhere_give_the_same_answer() {
    let s = Forced {
        w: 10.0,
        z: 0.05,
        big_w: 7.0,
    };
    let tol = Tolerances {
        rtol: 1e-11,
        atol: 1e-14,
        ..Tolerances::default()
    };
    let run = |cuts: &[f64]| {
        let mut ig = Dopri5::new(tol);
        let (mut t, mut y) = (0.0, [0.0, 1.0]);
        for &c in cuts {
            ig.integrate(&s, &mut t, &mut y, c, |_| {}).unwrap();
        }
        y
    };
    let a = run(&[3.0]);
    let b = run(&[0.3, 1.7, 1.7, 2.999_999, 3.0]);
    assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-8);
}

#[test]
fn observer_sees_contiguous_steps() {
    let mut ig = Dopri5::new(Tolerances::default());
    let (mut t, mut y) = (0.0, [1.0]);
    let mut last = 0.0;
    let mut n = 0;
    ig.integrate(&Decay(-3.0), &mut t, &mut y, 1.0, |s| {
        assert_eq!(s.t0, last);
        assert!(s.t1 > s.t0);
        assert!((s.f0[0] + 3.0 * s.y0[0]).abs() < 1e-15);
        assert!((s.f1[0] + 3.0 * s.y1[0]).abs() < 1e-15);
        last = s.t1;
        n += 1;
    })
    .unwrap();
    assert_eq!(last, 1.0);
    assert_eq!(n as u64, ig.counters().accepted);
}

#[test]
fn stiff_decay_is_stable_at_the_stability_limit() {
    // λ = −1e4: the step settles at the stability boundary (|hλ| ≈ 3.3)
    // instead of blowing up; the PI controller keeps rejections rare.
    let mut ig = Dopri5::new(Tolerances {
        rtol: 1e-3,
        atol: 1e-6,
        ..Tolerances::default()
    });
    let (mut t, mut y) = (0.0, [1.0]);
    ig.integrate(&Decay(-1e4), &mut t, &mut y, 1.0, |_| {})
        .unwrap();
    assert!(y[0].abs() < 1e-6);
    let c = ig.counters();
    assert!(c.accepted < 10_000, "{c:?}");
    assert!(c.rejected * 5 < c.accepted, "{c:?}");
}

#[test]
fn errors_are_reported() {
    let mut ig = Dopri5::new(Tolerances {
        max_steps: 10,
        h_max: 1e-3,
        ..Tolerances::default()
    });
    let (mut t, mut y) = (0.0, [1.0]);
    let e = ig
        .integrate(&Decay(-1.0), &mut t, &mut y, 1.0, |_| {})
        .unwrap_err();
    assert!(
        matches!(e, StepError::TooManySteps { max_steps: 10, .. }),
        "{e}"
    );
    // Finite-time blow-up of y' = y²: the step collapses.
    struct Blow;
    impl System<1> for Blow {
        fn rhs(&self, _t: f64, y: &[f64; 1], dy: &mut [f64; 1]) {
            dy[0] = y[0] * y[0];
        }
    }
    let mut ig = Dopri5::new(Tolerances {
        h_min: 1e-12,
        ..Tolerances::default()
    });
    let (mut t, mut y) = (0.0, [1.0]);
    let e = ig
        .integrate(&Blow, &mut t, &mut y, 2.0, |_| {})
        .unwrap_err();
    assert!(
        matches!(
            e,
            StepError::StepTooSmall { .. } | StepError::NonFinite { .. }
        ),
        "{e}"
    );
    // The exact solution 1/(1 − t) blows up at t = 1.
    assert!(t < 1.01 && y[0] > 1e6, "{e} t = {t} y = {y:?}");
}

#[test]
fn hermite_is_exact_for_cubics() {
    let p = |x: f64| 2.0 * x * x * x - x * x + 3.0 * x - 1.0;
    let dp = |x: f64| 6.0 * x * x - 2.0 * x + 3.0;
    let (a, h) = (0.7, 0.3);
    for s in [0.0, 0.25, 0.5, 0.9, 1.0] {
        let v = hermite(s, h, p(a), dp(a), p(a + h), dp(a + h));
        assert!((v - p(a + s * h)).abs() < 1e-14);
    }
}
