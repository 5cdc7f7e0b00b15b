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

use crate::scalar::Scalar;

/// Rub force (F_x, F_y) (Eq. 1–2) at HP deflection (x, y) with contact
/// stiffness `kc`, clearance `delta` and friction `mu`, and its derivative
/// [[∂Fx/∂x, ∂Fx/∂y], [∂Fy/∂x, ∂Fy/∂y]] (row-major); `None` without
/// contact (r² ≤ δ²). The derivative costs a few multiplications; callers
/// that only need the force drop it (the optimiser removes it when inlined).
#[inline]
pub fn force<S: Scalar>(kc: S, delta: S, mu: S, x: S, y: S) -> Option<([S; 2], [S; 4])> {
    let r2 = x * x + y * y;
    if r2 <= delta * delta {
        return None;
    }
    let r = r2.sqrt();
    let s = S::ONE - delta / r;
    let u = x - mu * y;
    let v = mu * x + y;
    let q = delta / (r2 * r);
    Some((
        [kc * s * u, kc * s * v],
        [
            kc * (s + q * x * u),
            kc * (-mu * s + q * y * u),
            kc * (mu * s + q * x * v),
            kc * (s + q * y * v),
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
}
