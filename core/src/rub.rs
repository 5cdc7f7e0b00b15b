//! The rub-impact force of the paper, Eq. 1–2, written once: the model's
//! `RotorModel::rub_force` (time integration on the host) and the AFT's
//! `Contact::force` (the harmonic balance) both call [`force`]. It imports
//! only [`crate::scalar`].
//!
//! With r = √(x² + y²) the HP deflection at the rub plane, clearance δ,
//! contact stiffness K_c and friction coefficient μ, the force on the
//! casing side is, for r > δ,
//!
//! ```text
//! F_x = K_c (1 − δ/r) (x − μ y),     F_y = K_c (1 − δ/r) (μ x + y),
//! ```
//!
//! and 0 for r ≤ δ (no contact); the generalised force on the rotor is the
//! negative.
//!
//! # C¹ contact onset
//!
//! Written as F = K_c g (x − μy, μx + y)/r with the penetration g = r − δ,
//! the law has a kink at g = 0: its derivative jumps from 0 to K_c. The
//! discrete AFT samples it at N² grid points, so every grid point that
//! enters contact puts a corner into the harmonic-balance path, and a fold
//! that falls on such a corner has no point where dω1/ds = 0 (#8). The ramp
//! g is therefore blended into 0 over the penetration band |g| < ε/2 with
//! the C¹ quadratic (g + ε/2)²/(2ε), ε = [`ONSET_BAND`] · δ. Outside that
//! band the force is Eq. 1–2 exactly (the same floating-point operations);
//! inside it the force is at most K_c ε/2: 0.014 N for the reference rotor
//! (K_c = 1e8 N/m, δ = 0.28 mm), against contact forces of order
//! K_c · 10 µm = 1 kN. The residual of the harmonic balance is then C¹ in
//! the coefficients, and its path and folds are smooth.

use crate::scalar::Scalar;

/// Width of the C¹ contact-onset band, relative to the clearance δ: the
/// ramp is blended over penetrations |r − δ| < `ONSET_BAND` · δ / 2 (see
/// the module docs). 1e-6 · δ = 0.28 nm for the reference rotor: far below
/// any amplitude the tools report, and far above the corrector's
/// resolution (≈ 1e-13 δ), so folds inside the band can be located.
pub const ONSET_BAND: f64 = 1e-6;

/// Rub force (F_x, F_y) (Eq. 1–2) at HP deflection (x, y) with contact
/// stiffness `kc`, clearance `delta` and friction `mu`, and its derivative
/// [[∂Fx/∂x, ∂Fx/∂y], [∂Fy/∂x, ∂Fy/∂y]] (row-major); `None` without
/// contact (r ≤ δ − ε/2, see the module docs on the onset band). The
/// derivative costs a few multiplications; callers that only need the
/// force drop it (the optimiser removes it when inlined).
#[inline]
pub fn force<S: Scalar>(kc: S, delta: S, mu: S, x: S, y: S) -> Option<([S; 2], [S; 4])> {
    let r2 = x * x + y * y;
    let h = S::from_f64(0.5 * ONSET_BAND) * delta;
    let lo = delta - h;
    if r2 <= lo * lo {
        return None;
    }
    let hi = delta + h;
    let r = r2.sqrt();
    let u = x - mu * y;
    let v = mu * x + y;
    if r >= hi {
        // Eq. 1–2 as written (bit-identical to the law without the band).
        let s = S::ONE - delta / r;
        let q = delta / (r2 * r);
        return Some((
            [kc * s * u, kc * s * v],
            [
                kc * (s + q * x * u),
                kc * (-mu * s + q * y * u),
                kc * (mu * s + q * x * v),
                kc * (s + q * y * v),
            ],
        ));
    }
    // Onset band: F = K_c P(g) (u, v)/r with P(g) = (g + h)²/(4h), P' =
    // (g + h)/(2h) (P = P' = 0 at g = −h; P = h = g, P' = 1 at g = h).
    let gh = r - lo;
    let four_h = S::from_f64(4.0) * h;
    let p = gh * gh / four_h;
    let dp = (gh + gh) / four_h;
    let (pr, dpr2) = (p / r, dp / r2);
    let pr3 = p / (r2 * r);
    Some((
        [kc * pr * u, kc * pr * v],
        [
            kc * (dpr2 * x * u + pr - pr3 * u * x),
            kc * (dpr2 * y * u - mu * pr - pr3 * u * y),
            kc * (dpr2 * x * v + mu * pr - pr3 * v * x),
            kc * (dpr2 * y * v + pr - pr3 * v * y),
        ],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The derivative against central differences of the force (an
    /// independent route), at points in contact in every quadrant.
    #[test]
    fn jacobian_matches_central_differences() {
        let (kc, delta, mu) = (5e6, 1e-4, 0.2);
        for (x, y) in [
            (3e-4, 1e-4),
            (-2e-4, 1.5e-4),
            (-1e-4, -2.5e-4),
            (2e-4, -0.5e-4),
        ] {
            let (_, d) = force(kc, delta, mu, x, y).unwrap();
            let h = 1e-9;
            let fx = |x: f64, y: f64| force(kc, delta, mu, x, y).unwrap().0;
            let (px, mx) = (fx(x + h, y), fx(x - h, y));
            let (py, my) = (fx(x, y + h), fx(x, y - h));
            let num = [
                (px[0] - mx[0]) / (2.0 * h),
                (py[0] - my[0]) / (2.0 * h),
                (px[1] - mx[1]) / (2.0 * h),
                (py[1] - my[1]) / (2.0 * h),
            ];
            for i in 0..4 {
                // Central differences: O(h²) truncation plus rounding
                // ~1e-16·|F|/h ≈ 1e-6 of K_c; 1e-6 relative to K_c covers both.
                assert!(
                    libm::fabs(num[i] - d[i]) < 1e-6 * kc,
                    "{i}: {} vs {}",
                    num[i],
                    d[i]
                );
            }
        }
    }

    #[test]
    fn no_force_inside_the_clearance() {
        assert!(force(5e6, 1e-4, 0.2, 0.5e-4, -0.5e-4).is_none());
        assert!(force(5e6, 1e-4, 0.2, 0.0, 0.0).is_none());
        // Eq. 1 by hand at (2δ, 0): K_c (1 − 1/2) (2δ, 2μδ).
        let (f, _) = force(5e6, 1e-4, 0.2, 2e-4, 0.0).unwrap();
        assert!(libm::fabs(f[0] - 500.0) < 1e-9 && libm::fabs(f[1] - 100.0) < 1e-9);
    }

    /// The onset band joins 0 and Eq. 1–2 with matching value and slope
    /// (C¹): at r = δ ± ε/2 (1 ∓ 1e-9), the force and the derivative on both
    /// sides agree to the size of that 1e-9 step; and inside the band the
    /// derivative matches central differences.
    #[test]
    fn onset_band_is_c1_and_its_derivative_is_exact() {
        let (kc, delta, mu) = (1e8, 2.8e-4, 0.25);
        let h = 0.5 * ONSET_BAND * delta;
        let dir = (0.6f64, 0.8f64);
        let at = |r: f64| force(kc, delta, mu, r * dir.0, r * dir.1);
        // Upper edge: band formula just below, Eq. 1–2 just above.
        let (below, above) = (
            at((delta + h) * (1.0 - 1e-9)),
            at((delta + h) * (1.0 + 1e-9)),
        );
        let ((fb, db), (fa, da)) = (below.unwrap(), above.unwrap());
        let dr = 2e-9 * (delta + h);
        for i in 0..2 {
            // Values differ by at most K_c·Δr (the slope K_c times the gap
            // Δr = 2e-9 (δ + ε/2) between the two points); slopes by
            // K_c Δr/ε ≈ 2e-3 K_c (the band's curvature).
            assert!((fb[i] - fa[i]).abs() <= kc * dr, "{i}: {} {}", fb[i], fa[i]);
        }
        for i in 0..4 {
            assert!(
                (db[i] - da[i]).abs() < 1e-2 * kc,
                "{i}: {} {}",
                db[i],
                da[i]
            );
        }
        // Lower edge: nothing below, vanishing force and slope just above.
        assert!(at((delta - h) * (1.0 - 1e-9)).is_none());
        let (f, d) = at((delta - h) * (1.0 + 1e-9)).unwrap();
        assert!(f[0].abs() < 1e-6 * kc * h && f[1].abs() < 1e-6 * kc * h);
        for v in d {
            assert!(v.abs() < 1e-2 * kc, "{v}");
        }
        // Inside the band: central differences with a step 1e-3 of the band.
        let (x, y) = (delta * 0.6 + 0.1 * h, delta * 0.8 - 0.05 * h);
        let (_, d) = force(kc, delta, mu, x, y).unwrap();
        let e = 1e-3 * h;
        let fx = |x: f64, y: f64| force(kc, delta, mu, x, y).unwrap().0;
        let (px, mx, py, my) = (fx(x + e, y), fx(x - e, y), fx(x, y + e), fx(x, y - e));
        let num = [
            (px[0] - mx[0]) / (2.0 * e),
            (py[0] - my[0]) / (2.0 * e),
            (px[1] - mx[1]) / (2.0 * e),
            (py[1] - my[1]) / (2.0 * e),
        ];
        for i in 0..4 {
            // The band's force is quadratic in r to rounding: central
            // differences are exact up to rounding ~1e-16 · K_c h / e.
            assert!(
                (num[i] - d[i]).abs() < 1e-6 * kc,
                "{i}: {} vs {}",
                num[i],
                d[i]
            );
        }
    }
}
