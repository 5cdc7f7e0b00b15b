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
//!
//! # One orbit or the whole torus
//!
//! For λ = p/q the torus τ = (τ1, τ2) is foliated by periodic orbits
//! τ = (ω1 t, ω2 t + φ), φ ∈ [0, 2π/q) (shifting t by 2π/ω1 moves φ by
//! 2πp/q), and each orbit is the response of a rotor whose HP unbalance
//! has phase φ. Along one orbit the rub-force derivative J_φ(t) couples
//! harmonics through every torus coefficient of equal frequency (the
//! phase-locked aliases k and k + (−p, q)), so each orbit has its own
//! multipliers and its largest exponent s(φ) depends on φ
//! ([`floquet_at_phase`]); a simulated rotor grows at its own s(φ)
//! ([`dominant_mode`] gives the mode to start it on). Hill's method on
//! that orbit's equation ([`super::orbit`]) reproduces s(φ) to < 0.03 %
//! (`tests/tests/stability.rs`). The torus operator of [`super::hill`]
//! keeps only the alias-free coupling Ĵ_{k − k'}: it is the φ-average of
//! the orbit operators, the linearisation of the (phase-independent)
//! harmonic-balance equations, whose exponent is not that of any single
//! orbit (on the reference rotor it lies inside the family's range
//! [min s(φ), max s(φ)]). [`torus_exponent`] samples the family.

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
    /// Period T \[s\].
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
    let phi = monodromy_matrix(model, omega1, u, steps, phase)?;
    let mu = phi.complex_eigenvalues();
    Some(Floquet {
        period: t_end,
        multipliers: mu.iter().copied().collect(),
        steps,
    })
}

/// The monodromy matrix Φ(T) (16 × 16, states (q, q̇)) of the orbit
/// τ = (ω1 t, ω2 t + `phase`), by `steps` RK4 steps.
pub fn monodromy_matrix(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
    steps: usize,
    phase: f64,
) -> Option<Mat16> {
    let t_end = period(model, omega1)?;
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
    let xy = orbit_position(model, omega1, u, phase);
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
    Some(phi)
}

/// Rub-DOF position (x_h, y_h)(t) [m] of the harmonic-balance solution `u`
/// on the orbit τ = (ω1 t, ω2 t + `phase`).
pub(crate) fn orbit_position<'a>(
    model: &RotorModel,
    omega1: f64,
    u: &'a [f64],
    phase: f64,
) -> impl Fn(f64) -> (f64, f64) + 'a {
    let omega2 = model.lambda() * omega1;
    let set = <Nh5 as Dims>::SET;
    move |t: f64| {
        let mut x = u[cond_index(0, 0)];
        let mut y = u[cond_index(0, 1)];
        for (j, h) in set.iter().enumerate().skip(1) {
            let th = (h.k1 as f64 * omega1 + h.k2 as f64 * omega2) * t + h.k2 as f64 * phase;
            let (s, c) = th.sin_cos();
            x += u[cond_index(cos_coef(j), 0)] * c + u[cond_index(sin_coef(j), 0)] * s;
            y += u[cond_index(cos_coef(j), 1)] * c + u[cond_index(sin_coef(j), 1)] * s;
        }
        (x, y)
    }
}

/// The single-orbit exponents over the orbit family of a resonant torus
/// and their phase average (see the module docs).
#[derive(Debug, Clone)]
pub struct TorusExponent {
    /// Mean of `per_phase` (trapezoidal rule on the periodic φ) [1/s].
    pub mean: f64,
    /// Largest ln|μ|/T of the orbit at each phase φ_j = j (2π/q)/n [1/s].
    pub per_phase: Vec<f64>,
}

impl TorusExponent {
    /// Smallest single-orbit exponent [1/s].
    pub fn min(&self) -> f64 {
        self.per_phase.iter().copied().fold(f64::INFINITY, f64::min)
    }
    /// Largest single-orbit exponent [1/s].
    pub fn max(&self) -> f64 {
        self.per_phase
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// [`TorusExponent`] over `phases` equally spaced orbits of the family
/// (φ over one period 2π/q of the orbit map), `steps` RK4 steps each.
pub fn torus_exponent(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
    steps: usize,
    phases: usize,
) -> Option<TorusExponent> {
    let q = rational_denominator(model.lambda()) as f64;
    let per_phase = (0..phases.max(1))
        .map(|j| {
            let phi = 2.0 * std::f64::consts::PI / q * j as f64 / phases.max(1) as f64;
            floquet_at_phase(model, omega1, u, steps, phi).map(|f| f.max_exponent())
        })
        .collect::<Option<Vec<f64>>>()?;
    let mean = per_phase.iter().sum::<f64>() / per_phase.len() as f64;
    Some(TorusExponent { mean, per_phase })
}

/// The dominant Floquet mode of the orbit at `phase`: (ln|μ|/T, unit
/// initial state (q, q̇) of the mode), by power iteration on Φ(T) (a real
/// dominant multiplier, as on the middle branch); `None` if it does not
/// converge (a complex dominant pair or a near tie).
pub fn dominant_mode(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
    steps: usize,
    phase: f64,
) -> Option<(f64, [f64; 16])> {
    let t_end = period(model, omega1)?;
    let phi = monodromy_matrix(model, omega1, u, steps, phase)?;
    let mut v = nalgebra::SVector::<f64, 16>::from_element(1.0);
    v.normalize_mut();
    for _ in 0..500 {
        let w = phi * v;
        let n = w.norm();
        if !(n > 0.0 && n.is_finite()) {
            return None;
        }
        let next = w / n;
        // Sign of the multiplier: v and Φv parallel or antiparallel.
        let aligned = if next.dot(&v) < 0.0 { -next } else { next };
        let change = (aligned - v).norm();
        v = aligned;
        if change < 1e-12 {
            let mut out = [0.0; 16];
            out.copy_from_slice(v.as_slice());
            return Some((n.ln() / t_end, out));
        }
    }
    None
}
