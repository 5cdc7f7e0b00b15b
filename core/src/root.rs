//! The 1-D searches of the project, each written once.
//!
//! * [`illinois`]: the one bracketed root solver — regula falsi with the
//!   Illinois modification (superlinear on smooth functions), safeguarded by
//!   bisection so the bracket at least halves every three evaluations even
//!   where the function is only piecewise smooth or jumps (a grid point of
//!   the AFT entering contact). The function may fail, and its error is
//!   passed through.
//! * [`golden_max`]: the one golden-section search for the maximum of a
//!   unimodal function on an interval.
//!
//! Never allocates, never panics.

/// Stopping rule of [`illinois`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootTolerance {
    /// Stop when the bracket is at most this wide (in x), ≥ 0.
    pub x: f64,
    /// Stop when |f(x)| ≤ this, ≥ 0.
    pub f: f64,
    /// Cap on function evaluations.
    pub max_evaluations: u16,
}

/// A bracket [a, b] with f(a), f(b) of opposite signs (or one zero), and
/// the evaluated point of smallest |f|.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bracket {
    /// One end.
    pub a: f64,
    /// f(a).
    pub fa: f64,
    /// The other end.
    pub b: f64,
    /// f(b).
    pub fb: f64,
    /// The point of smallest |f| seen (an end of the bracket or the last
    /// evaluation).
    pub best: f64,
    /// f(best).
    pub f_best: f64,
    /// Function evaluations used.
    pub evaluations: u16,
}

/// Root of `f` on the bracket [a, b] given fa = f(a), fb = f(b) of opposite
/// signs (or zero). Returns the final bracket; its `best` is the root
/// estimate. Where fa and fb have the same sign, returns the bracket
/// unchanged (`evaluations == 0`); the caller decides.
pub fn illinois<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    tol: RootTolerance,
) -> Result<Bracket, E> {
    let pick = |x: f64, fx: f64, y: f64, fy: f64| {
        if libm::fabs(fx) <= libm::fabs(fy) {
            (x, fx)
        } else {
            (y, fy)
        }
    };
    let (best, f_best) = pick(a, fa, b, fb);
    let mut br = Bracket {
        a,
        fa,
        b,
        fb,
        best,
        f_best,
        evaluations: 0,
    };
    if fa == 0.0 || fb == 0.0 || (fa > 0.0) == (fb > 0.0) || !(fa.is_finite() && fb.is_finite()) {
        return Ok(br);
    }
    // Illinois weights: the end that stays is halved in the secant formula.
    let (mut wa, mut wb) = (fa, fb);
    let mut side = 0i8;
    let mut width = libm::fabs(b - a);
    let mut since_halved = 0u8;
    while br.evaluations < tol.max_evaluations {
        if libm::fabs(br.b - br.a) <= tol.x || libm::fabs(br.f_best) <= tol.f {
            break;
        }
        let mut c = (br.a * wb - br.b * wa) / (wb - wa);
        let (lo, hi) = if br.a < br.b {
            (br.a, br.b)
        } else {
            (br.b, br.a)
        };
        if since_halved >= 3 || !(c > lo && c < hi) {
            c = 0.5 * (br.a + br.b);
        }
        let fc = f(c)?;
        br.evaluations += 1;
        if libm::fabs(fc) <= libm::fabs(br.f_best) || !br.f_best.is_finite() {
            br.best = c;
            br.f_best = fc;
        }
        if fc == 0.0 {
            br.a = c;
            br.b = c;
            br.fa = fc;
            br.fb = fc;
            break;
        }
        if !fc.is_finite() {
            break;
        }
        if (fc > 0.0) == (br.fb > 0.0) {
            br.b = c;
            br.fb = fc;
            wb = fc;
            if side == -1 {
                wa *= 0.5;
            }
            side = -1;
        } else {
            br.a = c;
            br.fa = fc;
            wa = fc;
            if side == 1 {
                wb *= 0.5;
            }
            side = 1;
        }
        let w = libm::fabs(br.b - br.a);
        if w <= 0.5 * width {
            width = w;
            since_halved = 0;
        } else {
            since_halved += 1;
        }
    }
    Ok(br)
}

/// 1/φ = (√5 − 1)/2, the golden-section ratio.
pub const INV_PHI: f64 = 0.618_033_988_749_894_8;

/// The located maximum of [`golden_max`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extremum {
    /// The evaluated point of largest f.
    pub x: f64,
    /// f(x).
    pub f: f64,
    /// Function evaluations used (`iterations + 2`).
    pub evaluations: u16,
}

/// Maximum of `f` on [a, b] by golden-section search: two interior points
/// at a + (1 − 1/φ)(b − a) and a + (b − a)/φ, then `iterations` steps,
/// each keeping the sub-bracket around the larger value and evaluating
/// once. After n iterations the bracket is (b − a)/φⁿ⁺¹ wide (n = 40:
/// 4.3·10⁻⁹ (b − a)). For a unimodal `f` the result is within that bracket
/// of the maximiser; otherwise it is a local maximum of the evaluated
/// points. Returns the better of the two final interior points; `f`
/// should be finite (a NaN compares as not larger).
pub fn golden_max(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, iterations: u16) -> Extremum {
    const G: f64 = INV_PHI;
    let (mut a, mut b) = (a, b);
    let mut c = b - G * (b - a);
    let mut d = a + G * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..iterations {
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
    let (x, fx) = if fc > fd || fd.is_nan() {
        (c, fc)
    } else {
        (d, fd)
    };
    Extremum {
        x,
        f: fx,
        evaluations: iterations.saturating_add(2),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: RootTolerance = RootTolerance {
        x: 1e-15,
        f: 0.0,
        max_evaluations: 200,
    };

    #[test]
    fn smooth_root_superlinear() {
        let r = illinois(|x| Ok::<_, ()>(x * x - 2.0), 0.0, 2.0, -2.0, 2.0, TOL).unwrap();
        assert!((r.best - 2f64.sqrt()).abs() <= 4e-16, "{r:?}");
        // Superlinear: far fewer than the ~50 evaluations of bisection.
        assert!(r.evaluations <= 15, "{r:?}");
    }

    #[test]
    fn jump_is_bracketed_to_the_tolerance() {
        // A sign change by a jump at 0.3: the bracket closes on it.
        let f = |x: f64| Ok::<_, ()>(if x < 0.3 { -1e-3 } else { 2e-4 + x });
        let r = illinois(f, 0.0, 1.0, -1e-3, 1.0002, TOL).unwrap();
        assert!(
            (r.a - 0.3).abs() <= 1e-15 && (r.b - 0.3).abs() <= 1e-15,
            "{r:?}"
        );
        assert!(r.fa * r.fb < 0.0);
        // Bisection safeguard: the bracket halves at least every fourth
        // evaluation, so ~4 log2(1/1e-15) ≈ 200 at most.
        assert!(r.evaluations <= 200, "{r:?}");
    }

    #[test]
    fn errors_pass_through_and_no_bracket_is_reported() {
        let e = illinois(|_| Err::<f64, _>("boom"), 0.0, 1.0, -1.0, 1.0, TOL);
        assert_eq!(e, Err("boom"));
        let r = illinois(|_| Ok::<_, ()>(1.0), 0.0, 1.0, 1.0, 2.0, TOL).unwrap();
        assert_eq!(r.evaluations, 0);
    }

    #[test]
    fn golden_section_finds_analytic_maxima() {
        // Each maximiser is found to the final bracket or to where f is flat
        // to rounding, |x − x*| ≲ √(2 ε |f| / |f''|), whichever is wider; the
        // value to rounding (the error is second order in x − x*).
        // 3 − (x − 0.3)² on [0, 1]: maximum 3 at 0.3; bracket 1/φ⁴¹ ≈ 2.7e-9,
        // flat to rounding within √(3 ε) ≈ 2.6e-8.
        let m = golden_max(|x| 3.0 - (x - 0.3) * (x - 0.3), 0.0, 1.0, 40);
        assert!((m.x - 0.3).abs() <= 3e-8, "{m:?}");
        assert!((m.f - 3.0).abs() <= 4.5e-16, "{m:?}");
        assert_eq!(m.evaluations, 42);
        // sin(7x): maximum 1 at π/14 (the only one in [0, 1]); flat within
        // √(2 ε / 49) ≈ 3e-9, bracket 2.7e-9.
        let m = golden_max(|x| libm::sin(7.0 * x), 0.0, 1.0, 40);
        assert!((m.x - core::f64::consts::PI / 14.0).abs() <= 6e-9, "{m:?}");
        assert!((m.f - 1.0).abs() <= 2.3e-16, "{m:?}");
        // A general interval: x e^(−x/2) on [0.5, 9], maximum 2/e at 2
        // (f'' = −1/(2e)); bracket 8.5/φ⁶¹ ≈ 1.5e-12, flat within
        // √(8 ε) ≈ 4.2e-8.
        let m = golden_max(|x| x * libm::exp(-0.5 * x), 0.5, 9.0, 60);
        assert!((m.x - 2.0).abs() <= 1e-7, "{m:?}");
        assert!(
            (m.f - 2.0 / core::f64::consts::E).abs() <= 2.0 * f64::EPSILON,
            "{m:?}"
        );
    }

    #[test]
    fn golden_section_of_a_monotone_function_goes_to_the_end() {
        // Increasing on [−1, 2]: the maximum is at the end b = 2, approached
        // to the bracket width 3/φ³¹ ≈ 1.0e-6 after 30 iterations.
        let m = golden_max(|x| x, -1.0, 2.0, 30);
        assert!(m.x < 2.0 && 2.0 - m.x <= 1.0e-6, "{m:?}");
        // Decreasing: to the start.
        let m = golden_max(|x| -x, -1.0, 2.0, 30);
        assert!(m.x > -1.0 && m.x + 1.0 <= 1.0e-6, "{m:?}");
    }
}
