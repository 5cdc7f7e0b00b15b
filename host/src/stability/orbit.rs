//! Hill's method for one periodic orbit of a resonant torus: the exact
//! variational equation that the monodromy matrix ([`super::monodromy`])
//! integrates, solved by the same condensed Hill machinery as the torus
//! problem ([`super::hill`]).
//!
//! For λ = p/q the harmonic (k1, k2) has frequency n ω1/q, n = q k1 + p k2,
//! and the orbit τ = (ω1 t, ω2 t + φ) of the torus is T-periodic,
//! T = 2π q/ω1. Along it the rub-force derivative J_φ(t) is a T-periodic
//! 2 × 2 matrix with Fourier coefficients c_m (frequency m ω1/q). Hill's
//! ansatz for this periodic equation is `v = e^{st} Σ_n v_n e^{i n ω1 t/q}`,
//! |n| ≤ `order`, with coupling c_{n − n'} between harmonics n and n'. In
//! torus terms c_m sums every torus coefficient of that frequency,
//! c_m = Σ_j Ĵ_{m' + j(−p, q)} e^{i (m'_2 + j q) φ} for any m' with
//! q m'_1 + p m'_2 = m (the phase-locked aliases, e.g. (3, −2) and (−3, 3)
//! for λ = 6/5). The torus operator ([`super::hill`]) couples harmonics
//! k, k' by Ĵ_{k − k'} alone: it is the average of the orbit operators
//! over the phase φ (the j ≠ 0 terms average out), which is why its
//! exponent is not that of any single orbit. For λ = 6/5 and Nh = 5 the 61
//! torus harmonics map one-to-one onto n = −30 … 30.

use dualrub_core::aft::Contact;
use dualrub_core::layout::{Dims, Nh5};
use dualrub_core::RotorModel;
use num_complex::Complex64 as C64;

use super::hill::HillOperator;
use super::monodromy::{orbit_position, period};
use super::{Stability, Tracker};
use crate::error::HostError;
use crate::simulate::rational_denominator;

/// The speed ratio as p/q in lowest terms, if the response is periodic.
fn ratio(model: &RotorModel, omega1: f64) -> Option<(i32, i32)> {
    period(model, omega1)?;
    let q = rational_denominator(model.lambda()) as i32;
    let p = (model.lambda() * q as f64).round() as i32;
    Some((p, q))
}

/// Hill operator of the periodic orbit τ = (ω1 t, ω2 t + `phase`) of the
/// harmonic-balance solution `u` (condensed, Nh = 5): harmonics
/// n = −`order` … `order` of ω1/q, the kernel from `samples` points of
/// J_φ(t) over one period. Errors unless λ is rational (p/q, q ≤ 1000) and
/// `samples` > 4 `order`.
pub fn orbit_operator(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
    phase: f64,
    order: usize,
    samples: usize,
) -> Result<HillOperator, HostError> {
    let invalid =
        |option: &'static str, message: String| HostError::InvalidOption { option, message };
    if u.len() != <Nh5 as Dims>::NQ {
        return Err(invalid(
            "u",
            format!("{} coefficients, expected {}", u.len(), <Nh5 as Dims>::NQ),
        ));
    }
    let (p, q) = ratio(model, omega1).ok_or_else(|| {
        invalid(
            "omega1",
            format!(
                "no periodic orbit at omega1 = {omega1} with lambda = {}",
                model.lambda()
            ),
        )
    })?;
    if samples <= 4 * order {
        return Err(invalid(
            "samples",
            format!("{samples} must exceed 4 × order = {}", 4 * order),
        ));
    }
    let t_end = 2.0 * std::f64::consts::PI * q as f64 / omega1;
    let xy = orbit_position(model, omega1, u, phase);
    let contact = Contact::<f64>::from_model(model);
    let mmax = 2 * order as i64;
    let width = (2 * mmax + 1) as usize;
    // c_m, m = −2 order … 2 order, entry e = 2 i + d.
    let mut c = vec![C64::new(0.0, 0.0); width * 4];
    let tw: Vec<C64> = (0..samples)
        .map(|j| C64::from_polar(1.0, -2.0 * std::f64::consts::PI * j as f64 / samples as f64))
        .collect();
    for j in 0..samples {
        let (x, y) = xy(t_end * j as f64 / samples as f64);
        let Some((_, d)) = contact.force(x, y) else {
            continue;
        };
        for m in -mmax..=mmax {
            let z = tw[((m * j as i64).rem_euclid(samples as i64)) as usize];
            let base = (m + mmax) as usize * 4;
            for e in 0..4 {
                c[base + e] += z * d[e];
            }
        }
    }
    let inv = 1.0 / samples as f64;
    c.iter_mut().for_each(|z| *z *= inv);
    // n = 0, 1, −1, 2, −2, …
    let mut harmonics = vec![(0, 0)];
    for n in 1..=order as i32 {
        harmonics.push((n, 0));
        harmonics.push((-n, 0));
    }
    let freqs = harmonics
        .iter()
        .map(|&(n, _)| n as f64 * omega1 / q as f64)
        .collect();
    // Seeds on the solution's own frequencies.
    let top = <Nh5 as Dims>::SET
        .iter()
        .map(|h| (q * h.k1 as i32 + p * h.k2 as i32).abs())
        .max()
        .unwrap_or(0);
    let central = harmonics.iter().map(|&(n, _)| n.abs() <= top).collect();
    let h = harmonics.clone();
    Ok(HillOperator::assemble(
        model,
        omega1,
        harmonics,
        freqs,
        central,
        |r, col, e| c[(h[r].0 as i64 - h[col].0 as i64 + mmax) as usize * 4 + e],
    ))
}

/// Stability of the periodic orbit at `phase` by Hill's method
/// ([`orbit_operator`], contact homotopy from the linear eigenvalues, the
/// selection rule of [`super`]).
pub fn orbit_stability(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
    phase: f64,
    order: usize,
    samples: usize,
) -> Result<Stability, HostError> {
    let op = orbit_operator(model, omega1, u, phase, order, samples)?;
    Ok(Tracker::homotopy(model, &op)?.stability(&op))
}
