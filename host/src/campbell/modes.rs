//! Damped modes at one speed: eigenvalues of the balanced first-order
//! system, mode shapes from the quadratic pencil, whirl direction.

use dualrub_core::model::Mat8;
use dualrub_core::RotorModel;

use super::{CMat8, CVec8, Mat16, Mode, C64};
use crate::error::HostError;

/// The time scale `w0` [rad/s] that balances the state matrix:
/// `sqrt(max_i K̃_ii / M_ii)`.
fn time_scale(model: &RotorModel) -> f64 {
    let k = model.k_total();
    (0..8)
        .map(|i| k[(i, i)] / model.m[(i, i)])
        .fold(0.0_f64, f64::max)
        .sqrt()
        .max(1.0)
}

/// The first-order state matrix `A(ω1) = [[0, I], [−M⁻¹K̃, −M⁻¹C̃(ω1)]]`
/// (unscaled: its eigenvalues are the `s` of `M Ü + C̃ U̇ + K̃ U = 0`).
pub fn state_matrix(model: &RotorModel, omega1: f64) -> Mat16 {
    scaled_state_matrix(model, omega1, 1.0)
}

/// `A / w0` in the state `[U, U̇ / w0]`: eigenvalues `s / w0`.
fn scaled_state_matrix(model: &RotorModel, omega1: f64, w0: f64) -> Mat16 {
    let k = model.k_total();
    let c = model.c_total(omega1);
    let mut a = Mat16::zeros();
    for i in 0..8 {
        a[(i, 8 + i)] = 1.0;
        let inv_m = 1.0 / model.m[(i, i)];
        for j in 0..8 {
            a[(8 + i, j)] = -inv_m * k[(i, j)] / (w0 * w0);
            a[(8 + i, 8 + j)] = -inv_m * c[(i, j)] / w0;
        }
    }
    a
}

/// The quadratic pencil `Z(s) = s² M + s C̃(ω1) + K̃` (the dynamic stiffness
/// at `s = iω` is `K̃ − ω² M + iω C̃`).
pub fn pencil(model: &RotorModel, omega1: f64, s: C64) -> CMat8 {
    let k = model.k_total();
    let c = model.c_total(omega1);
    let m: &Mat8 = &model.m;
    CMat8::from_fn(|i, j| C64::from(m[(i, j)]) * s * s + C64::from(c[(i, j)]) * s + k[(i, j)])
}

/// The right singular vectors of `z` for its `n` smallest singular values
/// (unit 2-norm, smallest first).
fn null_vectors(z: CMat8, n: usize) -> Vec<CVec8> {
    let svd = z.svd(false, true);
    let v_t = svd.v_t.expect("v_t was requested");
    let mut order: Vec<usize> = (0..8).collect();
    order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
    order
        .iter()
        .take(n)
        .map(|&i| {
            // Row i of Vᴴ is vᴴ.
            let mut u = CVec8::from_fn(|j, _| v_t[(i, j)].conj());
            let norm = u.norm();
            if norm > 0.0 {
                u /= C64::from(norm);
            }
            u
        })
        .collect()
}

/// Splits a two-dimensional null space (a degenerate forward/backward pair,
/// as at ω1 = 0) into its pure-whirl directions: the extreme values of the
/// whirl ratio over span(q), i.e. the generalised eigenvectors of the
/// Hermitian forms `Σ 2 Im(X Ȳ)` and `Σ |X|² + |Y|²` restricted to the span.
/// Returns (forward, backward), or `None` when the span does not move the
/// chosen DOF pairs.
pub(super) fn split_pair(q: &[CVec8], pairs: &[(usize, usize, f64)]) -> Option<(CVec8, CVec8)> {
    use nalgebra::Matrix2;
    // h(u, v) = Σ i (ū_x v_y − ū_y v_x) (so h(u, u) = Σ 2 Im(X Ȳ)), d = Σ ū v.
    let form = |u: &CVec8, v: &CVec8| -> (C64, C64) {
        let (mut h, mut d) = (C64::from(0.0), C64::from(0.0));
        for &(a, b, sign) in pairs {
            let (ux, uy) = (u[a], u[b] * sign);
            let (vx, vy) = (v[a], v[b] * sign);
            h += C64::i() * (ux.conj() * vy - uy.conj() * vx);
            d += ux.conj() * vx + uy.conj() * vy;
        }
        (h, d)
    };
    let mut hm = Matrix2::<C64>::zeros();
    let mut dm = Matrix2::<C64>::zeros();
    for i in 0..2 {
        for j in 0..2 {
            let (h, d) = form(&q[i], &q[j]);
            hm[(i, j)] = h;
            dm[(i, j)] = d;
        }
    }
    let trace = dm[(0, 0)].re + dm[(1, 1)].re;
    if trace.is_nan() || trace <= 1e-12 {
        return None;
    }
    let l = dm.cholesky()?.unpack();
    let l_inv = l.try_inverse()?;
    let c = l_inv * hm * l_inv.adjoint();
    let c = (c + c.adjoint()) * C64::from(0.5);
    let eig = c.symmetric_eigen();
    let (imax, imin) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    let back = l_inv.adjoint() * eig.eigenvectors;
    let vec_of = |k: usize| {
        let mut u = q[0] * back[(0, k)] + q[1] * back[(1, k)];
        let n = u.norm();
        u /= C64::from(n);
        u
    };
    Some((vec_of(imax), vec_of(imin)))
}

/// `Σ 2 Im(a b̄) / Σ (|a|² + |b|²)` over the given DOF pairs (0 when the
/// pairs do not move).
pub(super) fn whirl_measure(u: &CVec8, pairs: &[(usize, usize, f64)]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for &(a, b, sign) in pairs {
        let (x, y) = (u[a], u[b] * sign);
        num += 2.0 * (x * y.conj()).im;
        den += x.norm_sqr() + y.norm_sqr();
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// Relative distance below which two eigenvalues form a degenerate
/// forward/backward pair (exactly degenerate at ω1 = 0; at ω1 = 1 rad/s the
/// reference rotor's pairs are already 2.5e-5 apart).
const DEGENERATE: f64 = 1e-6;

/// Translational pairs (x, y) of the LP and HP rotors.
pub(super) const TRANSLATION_PAIRS: [(usize, usize, f64); 2] = [(0, 1, 1.0), (4, 5, 1.0)];
/// Tilt pairs (θy, −θx) of the LP and HP rotors.
pub(super) const TILT_PAIRS: [(usize, usize, f64); 2] = [(3, 2, -1.0), (7, 6, -1.0)];

/// The damped modes at LP speed `omega1` (rad/s), sorted by frequency:
/// one per complex-conjugate eigenvalue pair of [`state_matrix`].
///
/// A degenerate pair (equal eigenvalues, as every forward/backward pair at
/// ω1 = 0) has a two-dimensional null space; it is split into its pure
/// forward and pure backward directions (the extremes of the whirl ratio
/// over the null space), one per eigenvalue.
///
/// Errors: a non-finite speed, or an eigenproblem that yields non-finite
/// values.
pub fn modes(model: &RotorModel, omega1: f64) -> Result<Vec<Mode>, HostError> {
    if !omega1.is_finite() {
        return Err(HostError::InvalidOption {
            option: "omega1",
            message: format!("must be finite, got {omega1}"),
        });
    }
    let w0 = time_scale(model);
    let eig = scaled_state_matrix(model, omega1, w0).complex_eigenvalues();
    let mut eigs: Vec<C64> = Vec::with_capacity(8);
    for mu in eig.iter() {
        let s = mu * w0;
        if !(s.re.is_finite() && s.im.is_finite()) {
            return Err(HostError::Eigen {
                omega1,
                message: format!("non-finite eigenvalue {s}"),
            });
        }
        // Upper half plane only; real (overdamped) eigenvalues are dropped.
        // Rounding can split a double real eigenvalue (a forward/backward
        // pair at rest) into ±i·sqrt(eps)|s| ≈ 1.5e-8 |s|: below 1e-7 |s|
        // an eigenvalue counts as real.
        if s.im > 1e-7 * s.norm() {
            eigs.push(s);
        }
    }
    eigs.sort_by(|a, b| a.im.total_cmp(&b.im).then(a.re.total_cmp(&b.re)));
    let make = |s: C64, shape: CVec8| Mode {
        eigenvalue: s,
        shape,
        whirl_ratio: whirl_measure(&shape, &TRANSLATION_PAIRS),
        tilt_whirl_ratio: whirl_measure(&shape, &TILT_PAIRS),
    };
    let mut out = Vec::with_capacity(eigs.len());
    let mut i = 0;
    while i < eigs.len() {
        let s = eigs[i];
        let pair = i + 1 < eigs.len()
            && (eigs[i + 1] - s).norm() <= DEGENERATE * s.norm()
            && (i + 2 >= eigs.len() || (eigs[i + 2] - s).norm() > DEGENERATE * s.norm());
        if pair {
            let s2 = eigs[i + 1];
            let q = null_vectors(pencil(model, omega1, (s + s2) * 0.5), 2);
            let split = split_pair(&q, &TRANSLATION_PAIRS).or_else(|| split_pair(&q, &TILT_PAIRS));
            if let Some((fwd, bwd)) = split {
                // Give each eigenvalue the direction it fits best.
                let res = |s: C64, u: &CVec8| (pencil(model, omega1, s) * u).norm();
                let (a, b) = if res(s, &fwd) + res(s2, &bwd) <= res(s, &bwd) + res(s2, &fwd) {
                    (fwd, bwd)
                } else {
                    (bwd, fwd)
                };
                out.push(make(s, a));
                out.push(make(s2, b));
                i += 2;
                continue;
            }
        }
        let u = null_vectors(pencil(model, omega1, s), 1)[0];
        out.push(make(s, u));
        i += 1;
    }
    out.sort_by(|a, b| a.frequency().total_cmp(&b.frequency()));
    Ok(out)
}
