//! Amplitudes (paper Eq. 26): r = max over the torus of √(x² + y²), static
//! sag included, for a quasi-periodic response.
//!
//! The maximum is searched on an M × M grid of (τ1, τ2) — finer than the AFT
//! grid, M = [`DEFAULT_GRID`] = 64 by default — and the best grid point is then
//! refined by Newton's method on r² with analytic derivatives, so the result
//! does not carry the O(h²) under-estimate of a pure grid search (the grid
//! only has to find the right basin; tests compare M = 32 and 64 with a
//! 1024² brute-force scan). A degenerate maximum — a ridge along one torus
//! direction, as with `e2 = 0` or `e1 = 0` — is refined by 1-D Newton across
//! the ridge (tests compare with a dense scan + 1-D refinement, ≤ 1e-10).

use crate::layout::{cos_coef, sin_coef, Harmonic, CONST_COEF};
use crate::scalar::Cplx;
use core::f64::consts::PI;

/// Default amplitude search grid M (per torus direction).
pub const DEFAULT_GRID: usize = 64;

/// Location and value of a radial maximum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// max √(x² + y²) \[m\].
    pub radius: f64,
    /// τ1 at the maximum \[rad\].
    pub tau1: f64,
    /// τ2 at the maximum \[rad\].
    pub tau2: f64,
}

/// The (x, y) coefficient slices of one rotor (per-DOF layout: a0, a1, b1, …).
pub type RotorCoefs<'a> = [&'a [f64]; 2];

/// Deflection (x, y) at (τ1, τ2), with first and second derivatives.
fn eval(
    set: &[Harmonic],
    rc: &RotorCoefs<'_>,
    t1: f64,
    t2: f64,
) -> ([f64; 2], [[f64; 2]; 2], [[f64; 3]; 2]) {
    let mut v = [rc[0][CONST_COEF], rc[1][CONST_COEF]];
    let mut d1 = [[0.0; 2]; 2];
    let mut d2 = [[0.0; 3]; 2];
    for (j, h) in set.iter().enumerate().skip(1) {
        let (k1, k2) = (h.k1 as f64, h.k2 as f64);
        let th = k1 * t1 + k2 * t2;
        let (s, c) = (libm::sin(th), libm::cos(th));
        for q in 0..2 {
            let (a, b) = (rc[q][cos_coef(j)], rc[q][sin_coef(j)]);
            let f = a * c + b * s;
            let fp = -a * s + b * c;
            v[q] += f;
            d1[q][0] += k1 * fp;
            d1[q][1] += k2 * fp;
            d2[q][0] -= k1 * k1 * f;
            d2[q][1] -= k1 * k2 * f;
            d2[q][2] -= k2 * k2 * f;
        }
    }
    (v, d1, d2)
}

/// Deflection (x, y) of one rotor at (τ1, τ2) from its per-DOF
/// coefficients, with the partial derivatives `d[q] = [∂/∂τ1, ∂/∂τ2]` of
/// x (q = 0) and y (q = 1): the synthesis the peak search uses, for callers
/// that need the response or its velocity ω1 ∂/∂τ1 + ω2 ∂/∂τ2 at a point.
pub fn deflection(
    set: &[Harmonic],
    rc: &RotorCoefs<'_>,
    tau1: f64,
    tau2: f64,
) -> ([f64; 2], [[f64; 2]; 2]) {
    let (v, d1, _) = eval(set, rc, tau1, tau2);
    (v, d1)
}

fn radius_at(set: &[Harmonic], rc: &RotorCoefs<'_>, t1: f64, t2: f64) -> f64 {
    let (v, _, _) = eval(set, rc, t1, t2);
    libm::sqrt(v[0] * v[0] + v[1] * v[1])
}

/// Newton refinement of r² from (t1, t2); never returns less than the start.
///
/// Where the Hessian is negative definite this is the 2-D Newton step. Where
/// it is degenerate — a ridge along one torus direction, e.g. `e2 = 0` (no
/// HP forcing: nothing depends on τ2) or `e1 = 0` — the step is the 1-D
/// Newton step along the eigenvector of the most negative curvature, i.e. the
/// maximum is refined along the direction across the ridge.
fn refine(set: &[Harmonic], rc: &RotorCoefs<'_>, start: Peak) -> Peak {
    let mut best = start;
    let (mut t1, mut t2) = (start.tau1, start.tau2);
    for _ in 0..40 {
        let (v, d1, d2) = eval(set, rc, t1, t2);
        // f = x² + y²: gradient and Hessian.
        let g = [
            2.0 * (v[0] * d1[0][0] + v[1] * d1[1][0]),
            2.0 * (v[0] * d1[0][1] + v[1] * d1[1][1]),
        ];
        let h11 =
            2.0 * (d1[0][0] * d1[0][0] + v[0] * d2[0][0] + d1[1][0] * d1[1][0] + v[1] * d2[1][0]);
        let h12 =
            2.0 * (d1[0][0] * d1[0][1] + v[0] * d2[0][1] + d1[1][0] * d1[1][1] + v[1] * d2[1][1]);
        let h22 =
            2.0 * (d1[0][1] * d1[0][1] + v[0] * d2[0][2] + d1[1][1] * d1[1][1] + v[1] * d2[1][2]);
        // Eigenvalues of the symmetric 2 × 2 Hessian, l_min ≤ l_max.
        let half_tr = 0.5 * (h11 + h22);
        let disc = libm::sqrt(0.25 * (h11 - h22) * (h11 - h22) + h12 * h12);
        let (l_min, l_max) = (half_tr - disc, half_tr + disc);
        // Only a concave direction is trusted; otherwise stop here.
        if l_min >= 0.0 || l_min.is_nan() {
            break;
        }
        let (s1, s2) = if l_max < -1e-9 * libm::fabs(l_min) {
            // Concave: the full 2-D Newton step.
            let det = h11 * h22 - h12 * h12;
            (
                -(h22 * g[0] - h12 * g[1]) / det,
                -(-h12 * g[0] + h11 * g[1]) / det,
            )
        } else {
            // Ridge (or saddle): 1-D Newton along the eigenvector of l_min,
            // (h12, l_min − h11) or (l_min − h22, h12), the better scaled one.
            let (a, b) = if libm::fabs(l_min - h11) >= libm::fabs(l_min - h22) {
                (h12, l_min - h11)
            } else {
                (l_min - h22, h12)
            };
            let n = libm::sqrt(a * a + b * b);
            let (e1, e2) = if n > 0.0 { (a / n, b / n) } else { (1.0, 0.0) };
            let step = -(g[0] * e1 + g[1] * e2) / l_min;
            (step * e1, step * e2)
        };
        // Keep the step inside the grid basin (≤ 0.2 rad).
        let len = libm::sqrt(s1 * s1 + s2 * s2);
        if !len.is_finite() {
            break;
        }
        let scale = if len > 0.2 { 0.2 / len } else { 1.0 };
        t1 += s1 * scale;
        t2 += s2 * scale;
        let r = radius_at(set, rc, t1, t2);
        if !r.is_finite() {
            break;
        }
        if r >= best.radius {
            best = Peak {
                radius: r,
                tau1: t1,
                tau2: t2,
            };
        }
        if len < 1e-12 {
            break;
        }
    }
    best
}

/// Radial maxima of `R` rotors from their coefficients: an `grid × grid`
/// scan (grid ≥ 4; smaller values are raised to 4) followed, if `refine_peak`,
/// by local Newton refinement.
pub fn radial_peaks<const R: usize>(
    set: &[Harmonic],
    rotors: &[RotorCoefs<'_>; R],
    grid: usize,
    refine_peak: bool,
) -> [Peak; R] {
    let m = grid.max(4);
    let nh = set
        .iter()
        .map(|h| h.k2.unsigned_abs() as usize)
        .max()
        .unwrap_or(0);
    let mut best = [Peak {
        radius: -1.0,
        tau1: 0.0,
        tau2: 0.0,
    }; R];
    let step = 2.0 * PI / m as f64;
    let rot = Cplx::new(libm::cos(step), libm::sin(step));
    // Row spectra V(k2), k2 = 0..=7 (Nh ≤ 7, zero-padded), per rotor and
    // DOF, as separate real/imaginary arrays so the point loop unrolls.
    let mut vre = [[[0.0f64; 8]; 2]; R];
    let mut vim = [[[0.0f64; 8]; 2]; R];
    let mut best_r2 = [-1.0f64; R];
    for n1 in 0..m {
        let t1 = step * n1 as f64;
        // e^{i k1 τ1} for k1 = −7..=7 from one sin/cos and powers.
        let e1 = Cplx::new(libm::cos(t1), libm::sin(t1));
        let mut pw1 = [Cplx::new(1.0, 0.0); 15];
        for k in 1..=7 {
            pw1[7 + k] = pw1[6 + k] * e1;
            pw1[7 - k] = pw1[7 + k].conj();
        }
        for (r, rc) in rotors.iter().enumerate() {
            for q in 0..2 {
                let mut v = [Cplx::new(0.0, 0.0); 8];
                v[0].re = rc[q][CONST_COEF];
                for (j, h) in set.iter().enumerate().skip(1) {
                    let e = pw1[(7 + h.k1 as i32) as usize];
                    let z = Cplx::new(rc[q][cos_coef(j)], -rc[q][sin_coef(j)]) * e;
                    if h.k2 >= 0 {
                        v[h.k2 as usize] += z;
                    } else {
                        v[(-h.k2) as usize] += z.conj();
                    }
                }
                for k in 0..8 {
                    vre[r][q][k] = v[k].re;
                    vim[r][q][k] = v[k].im;
                }
            }
        }
        // Walk τ2 with a rotation recurrence (drift ~ M ε, negligible).
        let mut w = Cplx::new(1.0, 0.0);
        for n2 in 0..m {
            let mut pre = [0.0f64; 8];
            let mut pim = [0.0f64; 8];
            pre[0] = 1.0;
            for k in 1..8 {
                if k > nh {
                    break;
                }
                pre[k] = pre[k - 1] * w.re - pim[k - 1] * w.im;
                pim[k] = pre[k - 1] * w.im + pim[k - 1] * w.re;
            }
            for r in 0..R {
                let mut xy = [0.0f64; 2];
                for q in 0..2 {
                    let (a, b) = (&vre[r][q], &vim[r][q]);
                    let mut s = 0.0;
                    for k in 0..8 {
                        s += a[k] * pre[k] - b[k] * pim[k];
                    }
                    xy[q] = s;
                }
                let r2 = xy[0] * xy[0] + xy[1] * xy[1];
                if r2 > best_r2[r] {
                    best_r2[r] = r2;
                    best[r].tau1 = t1;
                    best[r].tau2 = step * n2 as f64;
                }
            }
            w *= rot;
        }
    }
    for r in 0..R {
        best[r].radius = libm::sqrt(best_r2[r].max(0.0));
    }
    if refine_peak {
        for r in 0..R {
            best[r] = refine(set, &rotors[r], best[r]);
        }
    }
    best
}
