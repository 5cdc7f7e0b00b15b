//! The eigenpair refinements of [`HillOperator`]: residual inverse
//! iteration ([`HillOperator::refine`], the path-following one) and
//! Newton's method on the bordered system ([`HillOperator::refine_newton`],
//! for starts far from the exponent and as its independent check).

use super::*;

/// T factorised at a shift (`t` holds the factors) and, when asked for,
/// the blocks of T' there: what both refinements solve with.
struct Factorised {
    t: Vec<C64>,
    lu: ComplexLu,
    dt: Vec<CMat2>,
}

impl HillOperator {
    /// The shared set-up of [`HillOperator::refine`] and
    /// [`HillOperator::refine_newton`]: the start normalised to a unit
    /// vector (`unit`), T factorised at `s` (`factor_at`), and the test that
    /// an iterate is finite (`finite`).
    fn unit(x0: &[C64]) -> Vec<C64> {
        let mut x = x0.to_vec();
        normalise(&mut x);
        x
    }

    /// T(s) (+ ε Ĵ) factorised, with the blocks of T'(s) if `derivative`.
    fn factor_at(&self, s: C64, eps: f64, derivative: bool) -> Option<Factorised> {
        let (mut t, dt) = self.matrix(s, eps, derivative)?;
        let lu = ComplexLu::factor(&mut t, self.len())?;
        Some(Factorised { t, lu, dt })
    }

    /// Whether the iterate (s, x) is finite.
    fn finite(s: C64, x: &[C64]) -> bool {
        s.re.is_finite()
            && s.im.is_finite()
            && x.iter().all(|z| z.re.is_finite() && z.im.is_finite())
    }

    /// Solves `T(s) x = 0` from (s0, x0) by residual inverse iteration
    /// (Neumaier, SIAM J. Numer. Anal. 22 (1985)): with T(σ) factorised once
    /// at the shift σ = s0, each step takes s_{k+1} by one Newton step on
    /// the scalar equation vᴴ T(s) x_k = 0 (vᴴ = x0ᴴ T(σ)⁻¹; no
    /// factorisation) and x_{k+1} = x_k − T(σ)⁻¹ T(s_{k+1}) x_k, the
    /// residual T(s_{k+1}) x_k to first order in s_{k+1} − s_k (one pass
    /// over the harmonics' 8 × 8 pencils per step). Its first
    /// step is the Newton step of the inverse iteration (`s ← s − 1/(xᴴ
    /// y)`, `y = T(σ)⁻¹ T'(σ) x`); it converges linearly at a rate of the
    /// order of |σ − s*|, so a shift near the exponent (the previous path
    /// point's, or a recentred copy) needs one factorisation where Newton
    /// needs one per step. When the steps stop contracting (by half), T is
    /// factorised again at the current s. The fixed point is an exact
    /// eigenpair, T(s) x = 0, as Newton's. Returns the exponent, the unit
    /// eigenvector and the steps taken, or `None` if |Δs| ≤ `tol` is not
    /// reached within `max_iter` factorisations.
    pub fn refine(
        &self,
        s0: C64,
        x0: &[C64],
        eps: f64,
        tol: f64,
        max_iter: usize,
    ) -> Option<(C64, Vec<C64>, usize)> {
        let mut s = s0;
        let mut x = Self::unit(x0);
        let mut it = 0;
        for _ in 0..max_iter {
            let Factorised { t, lu, .. } = self.factor_at(s, eps, false)?;
            let mut v = x.clone();
            lu.solve_adjoint(&t, &mut v);
            let mut prev = f64::INFINITY;
            for _ in 0..RII_STEPS {
                it += 1;
                // One pass over the harmonics per step: D(s) x and D'(s) x.
                let (dx, ddx) = self.apply_d(s, &x, true)?;
                let jx = self.apply_jhat(&x, eps);
                let mut r: Vec<C64> = dx.iter().zip(&jx).map(|(a, b)| a + b).collect();
                // One scalar Newton step on g(s') = vᴴ T(s') x.
                let g: C64 = v.iter().zip(&r).map(|(a, b)| a.conj() * b).sum();
                let gp: C64 = v.iter().zip(&ddx).map(|(a, b)| a.conj() * b).sum();
                let ds = -g / gp;
                if !(ds.re.is_finite() && ds.im.is_finite()) {
                    return None;
                }
                let sn = s + ds;
                // Residual T(s') x to first order in Δs (exact at the fixed
                // point, where Δs = 0 and T(s) x = 0).
                r.iter_mut().zip(&ddx).for_each(|(a, b)| *a += ds * b);
                lu.solve(&t, &mut r);
                x.iter_mut().zip(&r).for_each(|(a, b)| *a -= b);
                normalise(&mut x);
                let d = (sn - s).norm();
                s = sn;
                if !Self::finite(s, &x) {
                    return None;
                }
                if d <= tol {
                    return Some((s, x, it));
                }
                if d > 0.5 * prev {
                    break;
                }
                prev = d;
            }
        }
        None
    }

    /// Newton's method for `T(s) x = 0` from (s0, x0), one factorisation
    /// per step (the contact homotopy's solver, whose ε steps move the
    /// exponents far from the start; also the independent check of
    /// [`HillOperator::refine`] in the tests). Returns the exponent, the unit
    /// eigenvector and the iterations, or `None` if it does not converge to
    /// |Δs| ≤ `tol` within `max_iter`.
    pub fn refine_newton(
        &self,
        s0: C64,
        x0: &[C64],
        eps: f64,
        tol: f64,
        max_iter: usize,
    ) -> Option<(C64, Vec<C64>, usize)> {
        let n = self.len();
        let mut s = s0;
        let mut x = Self::unit(x0);
        let mut prev = f64::INFINITY;
        for it in 1..=max_iter {
            let Factorised { t, lu, dt } = self.factor_at(s, eps, true)?;
            let mut y = vec![C64::new(0.0, 0.0); n];
            for h in 0..self.harmonics.len() {
                for i in 0..NC {
                    let mut acc = C64::new(0.0, 0.0);
                    for j in 0..NC {
                        acc += dt[h][(i, j)] * x[NC * h + j];
                    }
                    y[NC * h + i] = acc;
                }
            }
            lu.solve(&t, &mut y);
            let xy: C64 = x.iter().zip(&y).map(|(a, b)| a.conj() * b).sum();
            if !(xy.norm() > 0.0 && xy.re.is_finite() && xy.im.is_finite()) {
                return None;
            }
            let ds = -1.0 / xy;
            s += ds;
            x = Self::unit(&y);
            if !Self::finite(s, &x) {
                return None;
            }
            // Converged when the step is within tol, or when the iteration
            // contracts quadratically and the next step (≈ |Δs|²/|Δs_prev|,
            // the a-posteriori Newton estimate) would be: this saves the
            // confirming factorisation.
            let d = ds.norm();
            if d <= tol || (prev.is_finite() && d <= 0.1 * prev && d * d <= tol * prev) {
                return Some((s, x, it));
            }
            prev = d;
        }
        None
    }
}
