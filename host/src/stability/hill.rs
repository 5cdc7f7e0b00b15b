//! Hill's method on the 2-torus for one harmonic-balance solution.
//!
//! The perturbation `v` of a steady state `U*(t)` obeys the linearised
//! 8-DOF equation of motion
//!
//! ```text
//! M v̈ + C̃ v̇ + K̃ v + Pᵀ J(τ1, τ2) P v = 0,     J = ∂F/∂(x_h, y_h) at U*,
//! ```
//!
//! with P the selection of the rub DOFs (x_h, y_h) and τ = (ω1 t, ω2 t).
//! J is quasi-periodic; its Fourier coefficients on the torus,
//! Ĵ_m = N⁻² Σ J e^{−i m·τ} (|m1| + |m2| ≤ 2 Nh), are exactly the AFT
//! Jacobian kernel of the harmonic balance ([`Aft::kernel`]).
//!
//! Ansatz (Floquet–Hill for the torus): `v = e^{st} Σ_k v_k e^{i Ω_k t}`,
//! k over the full diamond |k1| + |k2| ≤ Nh (the harmonic set and its
//! negatives, 61 harmonics for Nh = 5), Ω_k = k1 ω1 + k2 ω2. Per harmonic,
//! `Z(s + iΩ_k) v_k + Pᵀ Σ_j Ĵ_{k−j} P v_j = 0` with
//! `Z(λ) = λ² M + λ C̃ + K̃`. Eliminating the six DOFs without contact
//! (exactly, per harmonic, as the harmonic balance does) leaves the
//! condensed nonlinear eigenproblem on the rub DOFs
//!
//! ```text
//! T(s) x = (D(s) + Ĵ) x = 0,   D(s) = blockdiag_k D_k(s),  D_k(s) = [P Z(s + iΩ_k)⁻¹ Pᵀ]⁻¹,
//! ```
//!
//! 2 · 61 = 122 complex unknowns for Nh = 5 (the full linear Hill matrix
//! would be 16 · 61 = 976). At s = 0, T is the harmonic-balance Jacobian in
//! complex form, so a fold (singular Jacobian) is exactly an exponent
//! s = 0. Each exponent s comes with its copies s + iΩ_k (the same motion
//! written on another harmonic); their real parts agree, and the real part
//! is what stability needs.
//!
//! This module provides T(s), T'(s), a complex LU with log-determinant,
//! and two solvers for the nonlinear eigenproblem: Newton's method
//! ([`HillOperator::refine_newton`], inverse iteration with the update
//! `y = T(s)⁻¹ T'(s) x`, `s ← s − 1/(xᴴ y)`, quadratic convergence; Ruhe,
//! SIAM J. Numer. Anal. 10 (1973)), for far starts, and residual inverse
//! iteration ([`HillOperator::refine`]), one factorisation per solve from
//! a nearby start (the previous path point's exponent).

use dualrub_core::aft::Aft;
use dualrub_core::dft::SparseDft;
use dualrub_core::layout::{diamond_get, Dims, Nh5, XH, YH};
use dualrub_core::model::Mat8;
use dualrub_core::RotorModel;
use nalgebra::SMatrix;
use num_complex::Complex64 as C64;

pub use super::lu::ComplexLu;
use super::lu::{lu8, solve8};

/// Condensed DOFs per harmonic (x_h, y_h).
const NC: usize = 2;
/// Harmonics of the Hill ansatz of order Nh = 5: 1 + 2 · 30.
pub const HILL_HARMONICS: usize = 1 + 2 * <Nh5 as Dims>::NC;
/// Unknowns of the condensed Hill problem of order 5 (122).
pub const HILL_LEN: usize = NC * HILL_HARMONICS;

type CMat2 = SMatrix<C64, 2, 2>;

/// Residual-inverse-iteration steps per factorisation
/// ([`HillOperator::refine`]).
const RII_STEPS: usize = 16;

// The two eigenpair refinements (residual inverse iteration, Newton) on
// the operator, in their own file.
#[path = "hill_refine.rs"]
mod refine;

/// The full-diamond harmonic list (k1, k2), |k1| + |k2| ≤ `nh`: (0, 0)
/// first, then by order, each harmonic with k1 + λ k2 > 0 followed by its
/// negative (for `nh` = 5 the harmonic-balance set in its order).
pub fn hill_harmonics(nh: usize) -> Vec<(i32, i32)> {
    let mut v = vec![(0, 0)];
    let nh = nh as i32;
    for order in 1..=nh {
        for k1 in (-order..=order).rev() {
            let rest = order - k1.abs();
            for k2 in [rest, -rest] {
                if dualrub_core::layout::is_positive(k1, k2) {
                    v.push((k1, k2));
                    v.push((-k1, -k2));
                }
                if rest == 0 {
                    break;
                }
            }
        }
    }
    v
}

/// The condensed Hill operator T(s) = D(s) + ε Ĵ at one solution.
#[derive(Debug, Clone)]
pub struct HillOperator {
    omega1: f64,
    /// (k1, k2) per Hill harmonic.
    harmonics: Vec<(i32, i32)>,
    /// Ω_k per Hill harmonic [rad/s].
    freqs: Vec<f64>,
    m: Mat8,
    ct: Mat8,
    kt: Mat8,
    /// Harmonics that may carry a seed (the solution's harmonic set).
    central: Vec<bool>,
    /// Ĵ as a dense HILL_LEN² row-major matrix [N/m].
    jhat: Vec<C64>,
    /// Scale of T (K_c, or 1 without contact stiffness) for the LU.
    scale: f64,
}

impl HillOperator {
    /// The operator at LP speed `omega1` from the kernel of an AFT that was
    /// last evaluated with `jacobian = true` at the solution.
    pub fn new<const N: usize>(
        model: &RotorModel,
        omega1: f64,
        aft: &Aft<SparseDft<f64>, Nh5, N>,
    ) -> Self {
        let ker = aft.kernel();
        let p = 2 * <Nh5 as Dims>::NH as i32;
        Self::torus(model, omega1, <Nh5 as Dims>::NH, |m1, m2, e| {
            diamond_get(ker[e], p as usize, m1, m2)
        })
    }

    /// The operator of Hill order `nh` (harmonics |k1| + |k2| ≤ nh of the
    /// perturbation, independent of the solution's order) at the condensed
    /// Nh = 5 solution `u`, with the kernel Ĵ_m, |m1| + |m2| ≤ 2 nh, computed
    /// on a `grid × grid` torus grid.
    pub fn from_solution(
        model: &RotorModel,
        omega1: f64,
        u: &[f64],
        nh: usize,
        grid: usize,
    ) -> Self {
        let kernel = torus_kernel(model, u, 2 * nh as i32, grid);
        let p = 2 * nh as i32;
        let w = (2 * p + 1) as usize;
        Self::torus(model, omega1, nh, |m1, m2, e| {
            kernel[((m1 + p) as usize * w + (m2 + p) as usize) * 4 + e]
        })
    }

    /// The torus operator of Hill order `nh` with kernel Ĵ_{(m1, m2)}
    /// entry `e` from `kernel(m1, m2, e)`.
    fn torus(
        model: &RotorModel,
        omega1: f64,
        nh: usize,
        kernel: impl Fn(i32, i32, usize) -> C64,
    ) -> Self {
        let harmonics = hill_harmonics(nh);
        let lam = model.lambda();
        let freqs = harmonics
            .iter()
            .map(|&(k1, k2)| (k1 as f64 + lam * k2 as f64) * omega1)
            .collect();
        let central = harmonics
            .iter()
            .map(|&(k1, k2)| (k1.abs() + k2.abs()) as usize <= <Nh5 as Dims>::NH)
            .collect();
        let h = harmonics.clone();
        Self::assemble(model, omega1, harmonics, freqs, central, |r, c, e| {
            kernel(h[r].0 - h[c].0, h[r].1 - h[c].1, e)
        })
    }

    /// The operator on the harmonic list `harmonics` (frequencies `freqs`,
    /// seed harmonics `central`), with the coupling of harmonic r to
    /// harmonic c, entry `e` = 2 i + d (∂F_i/∂u_d), from `coupling(r, c, e)`.
    pub(crate) fn assemble(
        model: &RotorModel,
        omega1: f64,
        harmonics: Vec<(i32, i32)>,
        freqs: Vec<f64>,
        central: Vec<bool>,
        coupling: impl Fn(usize, usize, usize) -> C64,
    ) -> Self {
        let n = NC * harmonics.len();
        let mut jhat = vec![C64::new(0.0, 0.0); n * n];
        for r in 0..harmonics.len() {
            for c in 0..harmonics.len() {
                for i in 0..NC {
                    for d in 0..NC {
                        jhat[(NC * r + i) * n + NC * c + d] = coupling(r, c, NC * i + d);
                    }
                }
            }
        }
        HillOperator {
            omega1,
            harmonics,
            freqs,
            central,
            m: model.m,
            ct: model.c_total(omega1),
            kt: model.k_total(),
            jhat,
            scale: model.params().kc.max(1.0),
        }
    }

    /// Unknowns of the condensed problem (2 per harmonic).
    pub fn len(&self) -> usize {
        NC * self.harmonics.len()
    }

    /// `false` (there is always the constant harmonic).
    pub fn is_empty(&self) -> bool {
        self.harmonics.is_empty()
    }

    /// LP speed of the solution [rad/s].
    pub fn omega1(&self) -> f64 {
        self.omega1
    }

    /// (k1, k2) of each Hill harmonic.
    pub fn harmonics(&self) -> &[(i32, i32)] {
        &self.harmonics
    }

    /// Ω_k of each Hill harmonic [rad/s].
    pub fn frequencies(&self) -> &[f64] {
        &self.freqs
    }

    /// Whether harmonic `h` may carry a linear seed (it belongs to the
    /// solution's harmonic set).
    pub fn is_central(&self, h: usize) -> bool {
        self.central[h]
    }

    /// Largest |Ĵ_m| entry [N/m] (0 without contact).
    pub fn kernel_norm(&self) -> f64 {
        self.jhat.iter().fold(0.0, |a, z| a.max(z.norm()))
    }

    /// D_k(s) and, if `derivative`, D_k'(s) for harmonic index `h`:
    /// R = P Z(λ)⁻¹ Pᵀ from two solves with the 8 × 8 pencil
    /// Z(λ) = λ² M + λ C̃ + K̃, λ = s + iΩ_k, and D = R⁻¹.
    fn block(&self, s: C64, h: usize, derivative: bool) -> Option<(CMat2, CMat2)> {
        let lam = s + C64::new(0.0, self.freqs[h]);
        let zero = C64::new(0.0, 0.0);
        let mut z = [[zero; 8]; 8];
        let mut dz = [[zero; 8]; 8];
        for r in 0..8 {
            for c in 0..8 {
                let (m, ct) = (self.m[(r, c)], self.ct[(r, c)]);
                z[r][c] = lam * lam * m + lam * ct + self.kt[(r, c)];
                dz[r][c] = lam * (2.0 * m) + ct;
            }
        }
        let piv = lu8(&mut z)?;
        let mut x = [[zero; 8]; 2];
        x[0][XH] = C64::new(1.0, 0.0);
        x[1][YH] = C64::new(1.0, 0.0);
        for col in x.iter_mut() {
            solve8(&z, &piv, col);
        }
        let r = CMat2::new(x[0][XH], x[1][XH], x[0][YH], x[1][YH]);
        let d = r.try_inverse()?;
        if !derivative {
            return Some((d, CMat2::zeros()));
        }
        // R' = −P Z⁻¹ Z' Z⁻¹ Pᵀ, D' = −D R' D = D (P Y) D, Y = Z⁻¹ Z' X.
        let mut y = [[zero; 8]; 2];
        for (yc, xc) in y.iter_mut().zip(&x) {
            for (r, yr) in yc.iter_mut().enumerate() {
                *yr = (0..8).map(|c| dz[r][c] * xc[c]).sum();
            }
            solve8(&z, &piv, yc);
        }
        let py = CMat2::new(y[0][XH], y[1][XH], y[0][YH], y[1][YH]);
        Some((d, d * py * d))
    }

    /// T(s) = D(s) + ε Ĵ (row-major, scaled by 1/K_c) and the blocks of
    /// T'(s) (also scaled), or `None` if a pencil is singular at s.
    pub fn matrix(&self, s: C64, eps: f64, derivative: bool) -> Option<(Vec<C64>, Vec<CMat2>)> {
        let n = self.len();
        let inv = 1.0 / self.scale;
        let mut t: Vec<C64> = self.jhat.iter().map(|z| z * (eps * inv)).collect();
        let mut dt = Vec::with_capacity(self.harmonics.len());
        for h in 0..self.harmonics.len() {
            let (d, dd) = self.block(s, h, derivative)?;
            for i in 0..NC {
                for j in 0..NC {
                    t[(NC * h + i) * n + NC * h + j] += d[(i, j)] * inv;
                }
            }
            dt.push(dd * C64::new(inv, 0.0));
        }
        Some((t, dt))
    }

    /// Sign of det T(σ) for real σ (det is real there: the operator is real
    /// in the cos/sin basis), and log |det|. `None` if singular.
    ///
    /// Computed in that real basis: with the unitary Q that maps each pair
    /// of harmonics (k, −k) to its cos/sin pair (x_k = (c + i s)/√2,
    /// x_{−k} = (c − i s)/√2), Qᴴ T(σ) Q is real and has the determinant of
    /// T(σ), so one real LU (a quarter of the complex one's work) gives
    /// it. A harmonic list without that pairing falls back to the complex
    /// LU.
    pub fn det_sign(&self, sigma: f64, eps: f64) -> Option<(f64, f64)> {
        let (mut t, _) = self.matrix(C64::new(sigma, 0.0), eps, false)?;
        let n = self.len();
        match self.real_form(&t) {
            Some(mut r) => super::lu::real_det(&mut r, n),
            None => {
                let lu = ComplexLu::factor(&mut t, n)?;
                let (log_abs, phase) = lu.log_det(&t);
                Some((phase.cos().signum(), log_abs))
            }
        }
    }

    /// Qᴴ t Q (see [`HillOperator::det_sign`]), real part, or `None` if the
    /// harmonics are not (0, 0) followed by adjacent pairs (k, −k).
    fn real_form(&self, t: &[C64]) -> Option<Vec<f64>> {
        let hs = &self.harmonics;
        if hs.first() != Some(&(0, 0)) || hs.len() % 2 != 1 {
            return None;
        }
        if (1..hs.len())
            .step_by(2)
            .any(|h| hs[h + 1] != (-hs[h].0, -hs[h].1))
        {
            return None;
        }
        let n = self.len();
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let i = C64::new(0.0, 1.0);
        // Index of the partner row/column of a pair's first index (the
        // constant harmonic's rows are their own).
        let first = |idx: usize| {
            let h = idx / NC;
            h > 0 && h % 2 == 1
        };
        // W = t Q (columns).
        let mut w = t.to_vec();
        for r in 0..n {
            let row = &mut w[r * n..(r + 1) * n];
            for a in (NC..n).filter(|&a| first(a)) {
                let b = a + NC;
                let (ta, tb) = (row[a], row[b]);
                row[a] = (ta + tb) * q;
                row[b] = i * (ta - tb) * q;
            }
        }
        // R = Qᴴ W (rows), real part.
        let mut out: Vec<f64> = w.iter().map(|z| z.re).collect();
        for a in (NC..n).filter(|&a| first(a)) {
            let b = a + NC;
            for c in 0..n {
                let (wa, wb) = (w[a * n + c], w[b * n + c]);
                out[a * n + c] = ((wa + wb) * q).re;
                out[b * n + c] = (-i * (wa - wb) * q).re;
            }
        }
        Some(out)
    }

    /// D(s) x and, if `derivative`, D'(s) x (both scaled by 1/K_c, as
    /// [`HillOperator::matrix`]), harmonic by harmonic; `None` if a pencil
    /// is singular at s.
    fn apply_d(&self, s: C64, x: &[C64], derivative: bool) -> Option<(Vec<C64>, Vec<C64>)> {
        let n = self.len();
        let inv = 1.0 / self.scale;
        let zero = C64::new(0.0, 0.0);
        let (mut dx, mut ddx) = (vec![zero; n], vec![zero; if derivative { n } else { 0 }]);
        for h in 0..self.harmonics.len() {
            let (d, dd) = self.block(s, h, derivative)?;
            for i in 0..NC {
                let mut a = zero;
                let mut b = zero;
                for j in 0..NC {
                    a += d[(i, j)] * x[NC * h + j];
                    if derivative {
                        b += dd[(i, j)] * x[NC * h + j];
                    }
                }
                dx[NC * h + i] = a * inv;
                if derivative {
                    ddx[NC * h + i] = b * inv;
                }
            }
        }
        Some((dx, ddx))
    }

    /// ε Ĵ x (scaled by 1/K_c, as [`HillOperator::matrix`]).
    fn apply_jhat(&self, x: &[C64], eps: f64) -> Vec<C64> {
        let n = self.len();
        let f = eps / self.scale;
        (0..n)
            .map(|r| {
                let row = &self.jhat[r * n..(r + 1) * n];
                row.iter().zip(x).map(|(a, b)| a * b).sum::<C64>() * f
            })
            .collect()
    }

    /// Index of harmonic (k1, k2) in the Hill list.
    pub fn index_of(&self, k1: i32, k2: i32) -> Option<usize> {
        self.harmonics.iter().position(|&h| h == (k1, k2))
    }

    /// The copy of (s, x) whose eigenvector is centred: with the weighted
    /// mean harmonic c of x, the copy s + iΩ_j, x'_k = x_{k+j}, j = round(c).
    /// Returns `None` when x is already centred (j = 0).
    pub fn recentre(&self, s: C64, x: &[C64]) -> Option<(C64, Vec<C64>)> {
        let (j1, j2) = self.centre_of(x);
        if (j1, j2) == (0, 0) {
            return None;
        }
        let j = self.index_of(j1, j2)?;
        let mut y = vec![C64::new(0.0, 0.0); x.len()];
        for (h, &(k1, k2)) in self.harmonics.iter().enumerate() {
            if let Some(src) = self.index_of(k1 + j1, k2 + j2) {
                y[NC * h] = x[NC * src];
                y[NC * h + 1] = x[NC * src + 1];
            }
        }
        Some((s + C64::new(0.0, self.freqs[j]), y))
    }

    /// The harmonic (j1, j2) nearest the weighted mean harmonic of `x`
    /// (the shift of [`HillOperator::recentre`]).
    pub fn centre_of(&self, x: &[C64]) -> (i32, i32) {
        let w = self.harmonic_weights(x);
        let (mut c1, mut c2) = (0.0, 0.0);
        for (h, &(k1, k2)) in self.harmonics.iter().enumerate() {
            c1 += w[h] * k1 as f64;
            c2 += w[h] * k2 as f64;
        }
        (c1.round() as i32, c2.round() as i32)
    }

    /// Weight of each Hill harmonic in `x` (sums to 1).
    pub fn harmonic_weights(&self, x: &[C64]) -> Vec<f64> {
        let total: f64 = x.iter().map(|z| z.norm_sqr()).sum();
        (0..self.harmonics.len())
            .map(|h| (x[NC * h].norm_sqr() + x[NC * h + 1].norm_sqr()) / total)
            .collect()
    }
}

/// Ĵ_m = G⁻² Σ J(τ) e^{−i m·τ} for |m1|, |m2| ≤ p (dense (2p+1)² × 4,
/// entry `2c + d` = ∂F_c/∂u_d) of the rub-force derivative along the
/// Nh = 5 solution `u` on a `grid × grid` torus grid (separable DFT).
fn torus_kernel(model: &RotorModel, u: &[f64], p: i32, grid: usize) -> Vec<C64> {
    use dualrub_core::aft::Contact;
    use dualrub_core::layout::{cond_index, cos_coef, sin_coef};
    let contact = Contact::<f64>::from_model(model);
    let w = (2 * p + 1) as usize;
    let mut out = vec![C64::new(0.0, 0.0); w * w * 4];
    let tw: Vec<C64> = (0..grid)
        .map(|n| C64::from_polar(1.0, -2.0 * std::f64::consts::PI * n as f64 / grid as f64))
        .collect();
    let e = |k: i32, n: usize| tw[((k as i64 * n as i64).rem_euclid(grid as i64)) as usize];
    let set = <Nh5 as Dims>::SET;
    let mut row = vec![C64::new(0.0, 0.0); w * 4];
    for n1 in 0..grid {
        row.iter_mut().for_each(|z| *z = C64::new(0.0, 0.0));
        let mut any = false;
        for n2 in 0..grid {
            let (mut x, mut y) = (u[cond_index(0, 0)], u[cond_index(0, 1)]);
            for (j, h) in set.iter().enumerate().skip(1) {
                // e^{−iθ}: cos θ = re, sin θ = −im.
                let z = e(h.k1 as i32, n1) * e(h.k2 as i32, n2);
                x += u[cond_index(cos_coef(j), 0)] * z.re - u[cond_index(sin_coef(j), 0)] * z.im;
                y += u[cond_index(cos_coef(j), 1)] * z.re - u[cond_index(sin_coef(j), 1)] * z.im;
            }
            if let Some((_, d)) = contact.force(x, y) {
                any = true;
                for m2 in -p..=p {
                    let z = e(m2, n2);
                    let base = (m2 + p) as usize * 4;
                    for k in 0..4 {
                        row[base + k] += z * d[k];
                    }
                }
            }
        }
        if !any {
            continue;
        }
        for m1 in -p..=p {
            let z = e(m1, n1);
            for m2 in -p..=p {
                if (m1.abs() + m2.abs()) > p {
                    continue;
                }
                let dst = ((m1 + p) as usize * w + (m2 + p) as usize) * 4;
                let src = (m2 + p) as usize * 4;
                for k in 0..4 {
                    out[dst + k] += z * row[src + k];
                }
            }
        }
    }
    let inv = 1.0 / (grid * grid) as f64;
    out.iter_mut().for_each(|z| *z *= inv);
    out
}

fn normalise(x: &mut [C64]) {
    let n = x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    if n > 0.0 {
        x.iter_mut().for_each(|z| *z /= n);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The real-basis determinant of [`HillOperator::det_sign`] against the
    /// complex LU of the same T(σ), on the reference rotor's operator with
    /// a synthetic contact kernel Ĵ_m (conjugate-symmetric, Ĵ_{−m} =
    /// conj Ĵ_m, as the kernel of a real force): sign equal, log |det| to
    /// rounding (1e-9 relative: 122 pivots).
    #[test]
    fn real_basis_determinant_equals_the_complex_one() {
        let model = RotorModel::reference();
        let kc = model.params().kc;
        let kernel = |m1: i32, m2: i32, e: usize| {
            let ph = 0.7 * m1 as f64 - 0.3 * m2 as f64 + e as f64;
            let mag = kc * 0.4 / (1.0 + (m1.abs() + m2.abs()) as f64);
            let z = C64::from_polar(mag, ph);
            // Symmetric in (m, −m) up to conjugation.
            if (m1, m2) == (0, 0) {
                C64::new(mag * (1.0 + e as f64), 0.0)
            } else if (m1, m2) > (0, 0) {
                z
            } else {
                C64::from_polar(
                    kc * 0.4 / (1.0 + (m1.abs() + m2.abs()) as f64),
                    0.7 * (-m1) as f64 - 0.3 * (-m2) as f64 + e as f64,
                )
                .conj()
            }
        };
        let op = HillOperator::torus(&model, 1100.0, <Nh5 as Dims>::NH, kernel);
        let mut signs = Vec::new();
        for sigma in [-40.0, -5.0, 0.0, 3.0, 60.0] {
            let (sg, la) = op.det_sign(sigma, 1.0).unwrap();
            let (mut t, _) = op.matrix(C64::new(sigma, 0.0), 1.0, false).unwrap();
            let lu = ComplexLu::factor(&mut t, op.len()).unwrap();
            let (lc, ph) = lu.log_det(&t);
            assert_eq!(sg, ph.cos().signum(), "sigma {sigma}");
            assert!(ph.sin().abs() < 1e-6, "det T(σ) real: phase {ph}");
            assert!((la - lc).abs() <= 1e-9 * lc.abs(), "{la} vs {lc}");
            signs.push(sg);
        }
        eprintln!("signs {signs:?}");
    }

    /// Residual inverse iteration ([`HillOperator::refine`]) against
    /// Newton's method ([`HillOperator::refine_newton`]) from the same
    /// starts at a contact point (2700 rad/s, in contact): the same
    /// exponents (|Δs| ≤ 10 tol, both converge to tol) with fewer
    /// factorisations.
    #[test]
    fn residual_inverse_iteration_matches_newton() {
        use dualrub_core::{solve, Guess, NewtonOptions, Workspace64};
        let model = RotorModel::reference();
        let mut ws = Box::new(Workspace64::new());
        let omega1 = 2700.0;
        solve(
            &model,
            &mut ws,
            omega1,
            Guess::Linear,
            &NewtonOptions::default_for::<f64>(),
        )
        .unwrap();
        let op = super::super::operator_at(&model, omega1, ws.condensed()).unwrap();
        assert!(op.kernel_norm() > 0.0, "in contact");
        let t = super::super::Tracker::homotopy(&model, &op).unwrap();
        let tol = 1e-9 * omega1;
        let mut compared = 0;
        for (s0, x0) in t.starts() {
            // Start off the converged pair, as a neighbouring path point.
            let start = s0 + C64::new(0.5, 0.3);
            let a = op.refine(start, &x0, 1.0, tol, 20);
            let b = op.refine_newton(start, &x0, 1.0, tol, 20);
            let (ok_a, ok_b) = (a.is_some(), b.is_some());
            let (Some(a), Some(b)) = (a, b) else {
                panic!("start {start}: RII converged {ok_a}, Newton converged {ok_b}");
            };
            assert!((a.0 - b.0).norm() <= 10.0 * tol, "{} vs {}", a.0, b.0);
            eprintln!(
                "RII {} in {} steps, Newton {} in {} steps",
                a.0, a.2, b.0, b.2
            );
            compared += 1;
        }
        assert!(compared >= 2, "{compared} families");
    }
}
