//! Floquet multipliers of a periodic harmonic-balance solution: the
//! independent check of Hill's method.
//!
//! For a rational speed ratio λ = p/q (in lowest terms) every harmonic
//! k1 ω1 + k2 ω2 is a multiple of ω1/q, so the steady state is periodic
//! with T = 2π q/ω1 (λ = 6/5: T = 10π/ω1). The 16-state variational
//! equation along the harmonic-balance trajectory,
//!
//! ```text
//! Φ' = A(t) Φ,  A(t) = [[0, I], [−M⁻¹(K̃ + Pᵀ J(t) P), −M⁻¹ C̃]],  Φ(0) = I,
//! ```
//!
//! with J(t) the 2×2 rub-force derivative at (x_h(t), y_h(t)) evaluated
//! pointwise on the trajectory (not through the AFT grid), is integrated
//! over one period by the classical fixed-step RK4. The eigenvalues μ of
//! the monodromy matrix Φ(T) are the Floquet multipliers; a Hill exponent s
//! corresponds to μ = e^{sT}, so Re s = ln|μ| / T.

use dualrub_core::aft::Contact;
use dualrub_core::layout::{cond_index, cos_coef, sin_coef, Dims, Nh5, NDOF, XH, YH};
use dualrub_core::RotorModel;
use nalgebra::SMatrix;
use num_complex::Complex64 as C64;

use crate::simulate::rational_denominator;

type Mat16 = SMatrix<f64, 16, 16>;

/// The Floquet multipliers of one periodic solution.
#[derive(Debug, Clone)]
pub struct Floquet {
    /// Period T [s].
    pub period: f64,
    /// Multipliers μ (16).
    pub multipliers: Vec<C64>,
    /// RK4 steps used.
    pub steps: usize,
}

impl Floquet {
    /// Largest ln|μ| / T [1/s]: the largest real part of the exponents.
    pub fn max_exponent(&self) -> f64 {
        self.multipliers
            .iter()
            .map(|m| m.norm().ln() / self.period)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Period of the steady state for the model's λ (None unless λ = p/q
/// with q ≤ 1000).
pub fn period(model: &RotorModel, omega1: f64) -> Option<f64> {
    let q = rational_denominator(model.lambda());
    let lq = model.lambda() * q as f64;
    if (lq - lq.round()).abs() > 1e-9 * lq || omega1 <= 0.0 {
        return None;
    }
    Some(2.0 * std::f64::consts::PI * q as f64 / omega1)
}

/// Integrates the variational equation over one period with `steps` RK4
/// steps, along the solution with condensed coefficients `u` at `omega1`.
pub fn floquet(model: &RotorModel, omega1: f64, u: &[f64], steps: usize) -> Option<Floquet> {
    floquet_at_phase(model, omega1, u, steps, 0.0)
}

/// [`floquet`] along the orbit τ = (ω1 t, ω2 t + `phase`) of the torus
/// (the HP unbalance phase relative to the LP one).
pub fn floquet_at_phase(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
    steps: usize,
    phase: f64,
) -> Option<Floquet> {
    let t_end = period(model, omega1)?;
    let omega2 = model.lambda() * omega1;
    let contact = Contact::<f64>::from_model(model);
    let minv = model.m.try_inverse()?;
    let mk = minv * model.k_total();
    let mc = minv * model.c_total(omega1);
    let mut base = Mat16::zeros();
    for i in 0..NDOF {
        base[(i, NDOF + i)] = 1.0;
        for j in 0..NDOF {
            base[(NDOF + i, j)] = -mk[(i, j)];
            base[(NDOF + i, NDOF + j)] = -mc[(i, j)];
        }
    }
    let set = <Nh5 as Dims>::SET;
    let xy = |t: f64| {
        let mut x = u[cond_index(0, 0)];
        let mut y = u[cond_index(0, 1)];
        for (j, h) in set.iter().enumerate().skip(1) {
            let th = (h.k1 as f64 * omega1 + h.k2 as f64 * omega2) * t + h.k2 as f64 * phase;
            let (s, c) = th.sin_cos();
            x += u[cond_index(cos_coef(j), 0)] * c + u[cond_index(sin_coef(j), 0)] * s;
            y += u[cond_index(cos_coef(j), 1)] * c + u[cond_index(sin_coef(j), 1)] * s;
        }
        (x, y)
    };
    let inv_mh = minv[(XH, XH)];
    let a_at = |t: f64| {
        let mut a = base;
        let (x, y) = xy(t);
        if let Some((_, d)) = contact.force(x, y) {
            // Generalised force −F on (x_h, y_h): −M⁻¹ J.
            a[(NDOF + XH, XH)] -= d[0] * inv_mh;
            a[(NDOF + XH, YH)] -= d[1] * inv_mh;
            a[(NDOF + YH, XH)] -= d[2] * inv_mh;
            a[(NDOF + YH, YH)] -= d[3] * inv_mh;
        }
        a
    };
    let h = t_end / steps as f64;
    let mut phi = Mat16::identity();
    for n in 0..steps {
        let t = n as f64 * h;
        let a0 = a_at(t);
        let am = a_at(t + 0.5 * h);
        let a1 = a_at(t + h);
        let k1 = a0 * phi;
        let k2 = am * (phi + k1 * (0.5 * h));
        let k3 = am * (phi + k2 * (0.5 * h));
        let k4 = a1 * (phi + k3 * h);
        phi += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    let mu = phi.complex_eigenvalues();
    Some(Floquet {
        period: t_end,
        multipliers: mu.iter().copied().collect(),
        steps,
    })
}
