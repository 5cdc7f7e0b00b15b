//! In-place LU factorisation with partial pivoting on a caller-supplied
//! row-major `n × n` slice (no allocation, O(1) stack).

use crate::layout::mat_index;
use crate::scalar::Scalar;

/// The factorisation met a zero (or non-finite) pivot in column `col`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Singular {
    /// Column of the failed pivot.
    pub col: usize,
}

/// Panel width of the blocked factorisation.
const NB: usize = 8;

/// Factorises `a` (row-major, `n × n`) in place as P A = L U; `piv[k]` is the
/// row swapped with row k at step k. `a.len() >= n*n`, `piv.len() >= n`.
///
/// Right-looking blocked LU with partial pivoting: panels of `NB` columns
/// are factorised unblocked, then the trailing matrix gets one rank-NB
/// update per panel, so each trailing row is streamed through L1 once per
/// panel rather than once per column.
pub fn factor<S: Scalar>(a: &mut [S], n: usize, piv: &mut [usize]) -> Result<(), Singular> {
    if a.len() < n * n || piv.len() < n {
        return Err(Singular { col: 0 });
    }
    let a = &mut a[..n * n];
    let mut kb = 0;
    while kb < n {
        let kend = (kb + NB).min(n);
        panel(a, n, piv, kb, kend)?;
        if kend < n {
            u12(a, n, kb, kend);
            trailing(a, n, kb, kend);
        }
        kb = kend;
    }
    Ok(())
}

/// Step 1: unblocked factorisation of the panel, columns kb..kend, rows kb..n.
fn panel<S: Scalar>(
    a: &mut [S],
    n: usize,
    piv: &mut [usize],
    kb: usize,
    kend: usize,
) -> Result<(), Singular> {
    for k in kb..kend {
        let mut p = k;
        let mut best = a[mat_index(n, k, k)].abs();
        for i in k + 1..n {
            let v = a[mat_index(n, i, k)].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if best == S::ZERO || !best.is_finite() {
            return Err(Singular { col: k });
        }
        piv[k] = p;
        if p != k {
            let (top, bottom) = a.split_at_mut(p * n);
            top[k * n..k * n + n].swap_with_slice(&mut bottom[..n]);
        }
        let inv = S::ONE / a[mat_index(n, k, k)];
        let (top, bottom) = a.split_at_mut((k + 1) * n);
        let prow = &top[k * n + k + 1..k * n + kend];
        for row in bottom.chunks_exact_mut(n) {
            let l = row[k] * inv;
            row[k] = l;
            if l != S::ZERO {
                for (x, &u) in row[k + 1..kend].iter_mut().zip(prow) {
                    *x -= l * u;
                }
            }
        }
    }
    Ok(())
}

/// Step 2: U12 = L11⁻¹ A12 (unit lower, rows kb..kend).
fn u12<S: Scalar>(a: &mut [S], n: usize, kb: usize, kend: usize) {
    for k in kb..kend {
        let (top, bottom) = a.split_at_mut((k + 1) * n);
        let urow = &top[k * n + kend..k * n + n];
        for row in bottom[..(kend - k - 1) * n].chunks_exact_mut(n) {
            let l = row[k];
            if l != S::ZERO {
                for (x, &u) in row[kend..].iter_mut().zip(urow) {
                    *x -= l * u;
                }
            }
        }
    }
}

/// Step 3, A22 −= L21 U12 (rank-NB update): each trailing row is read and
/// written once per panel. Full panels use a fused 8-term kernel applied to
/// two rows at a time, so each U12 element loaded serves both rows (same
/// arithmetic per element as the one-row kernel, so the result is identical).
fn trailing<S: Scalar>(a: &mut [S], n: usize, kb: usize, kend: usize) {
    let (top, bottom) = a.split_at_mut(kend * n);
    let u12 = &top[kb * n..kend * n];
    let len = n - kend;
    if kend - kb != NB {
        for row in bottom.chunks_exact_mut(n) {
            let (left, right) = row.split_at_mut(kend);
            for (k, urow) in (kb..kend).zip(u12.chunks_exact(n)) {
                let l = left[k];
                if l != S::ZERO {
                    for (x, &u) in right.iter_mut().zip(&urow[kend..]) {
                        *x -= l * u;
                    }
                }
            }
        }
        return;
    }
    let u: [&[S]; NB] = core::array::from_fn(|q| &u12[q * n + kend..q * n + kend + len]);
    let coeffs = |row: &[S]| -> Option<[S; NB]> {
        let l: [S; NB] = core::array::from_fn(|q| row[kb + q]);
        // Structurally zero block (sparse Jacobians): nothing to update.
        (!l.iter().all(|&v| v == S::ZERO)).then_some(l)
    };
    let mut pairs = bottom.chunks_exact_mut(2 * n);
    for pair in &mut pairs {
        let (r0, r1) = pair.split_at_mut(n);
        match (coeffs(r0), coeffs(r1)) {
            (Some(l0), Some(l1)) => rank8_two(&l0, &l1, &u, &mut r0[kend..], &mut r1[kend..]),
            (Some(l0), None) => rank8_one(&l0, &u, &mut r0[kend..]),
            (None, Some(l1)) => rank8_one(&l1, &u, &mut r1[kend..]),
            (None, None) => {}
        }
    }
    let rest = pairs.into_remainder();
    if !rest.is_empty() {
        if let Some(l) = coeffs(rest) {
            rank8_one(&l, &u, &mut rest[kend..]);
        }
    }
}

/// `r[j] −= Σ_q l[q] u[q][j]` (one row of the rank-8 update).
#[inline(always)]
fn rank8_one<S: Scalar>(l: &[S; NB], u: &[&[S]; NB], r: &mut [S]) {
    let len = r.len();
    let (u0, u1, u2, u3) = (&u[0][..len], &u[1][..len], &u[2][..len], &u[3][..len]);
    let (u4, u5, u6, u7) = (&u[4][..len], &u[5][..len], &u[6][..len], &u[7][..len]);
    for j in 0..len {
        let s0 = l[0] * u0[j] + l[1] * u1[j] + l[2] * u2[j] + l[3] * u3[j];
        let s1 = l[4] * u4[j] + l[5] * u5[j] + l[6] * u6[j] + l[7] * u7[j];
        r[j] -= s0 + s1;
    }
}

/// [`rank8_one`] on two rows sharing the loads of `u`.
#[inline(always)]
fn rank8_two<S: Scalar>(a: &[S; NB], b: &[S; NB], u: &[&[S]; NB], ra: &mut [S], rb: &mut [S]) {
    let len = ra.len().min(rb.len());
    let (ra, rb) = (&mut ra[..len], &mut rb[..len]);
    let (u0, u1, u2, u3) = (&u[0][..len], &u[1][..len], &u[2][..len], &u[3][..len]);
    let (u4, u5, u6, u7) = (&u[4][..len], &u[5][..len], &u[6][..len], &u[7][..len]);
    for j in 0..len {
        let v = [u0[j], u1[j], u2[j], u3[j], u4[j], u5[j], u6[j], u7[j]];
        let s0 = a[0] * v[0] + a[1] * v[1] + a[2] * v[2] + a[3] * v[3];
        let s1 = a[4] * v[4] + a[5] * v[5] + a[6] * v[6] + a[7] * v[7];
        ra[j] -= s0 + s1;
        let t0 = b[0] * v[0] + b[1] * v[1] + b[2] * v[2] + b[3] * v[3];
        let t1 = b[4] * v[4] + b[5] * v[5] + b[6] * v[6] + b[7] * v[7];
        rb[j] -= t0 + t1;
    }
}

/// Solves A x = b in place (`b` becomes x) with a factorisation from [`factor`].
pub fn solve<S: Scalar>(a: &[S], n: usize, piv: &[usize], b: &mut [S]) {
    for k in 0..n {
        b.swap(k, piv[k]);
    }
    // Forward: L y = P b (unit lower).
    for i in 1..n {
        let row = &a[i * n..i * n + i];
        let mut s = b[i];
        for (l, y) in row.iter().zip(b[..i].iter()) {
            s -= *l * *y;
        }
        b[i] = s;
    }
    // Backward: U x = y.
    for i in (0..n).rev() {
        let row = &a[i * n..(i + 1) * n];
        let mut s = b[i];
        for j in i + 1..n {
            s -= row[j] * b[j];
        }
        b[i] = s / row[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_against_nalgebra() {
        // Reference implementation: nalgebra's LU on a fixed matrix.
        let n = 7;
        let mut a = [0.0f64; 49];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 0.5 } else { 0.0 };
            }
        }
        let b0 = [1.0, -2.0, 3.0, 0.5, 0.0, 4.0, -1.0];
        let na = nalgebra::SMatrix::<f64, 7, 7>::from_row_slice(&a);
        let nb = nalgebra::SVector::<f64, 7>::from_column_slice(&b0);
        let xr = na.lu().solve(&nb).unwrap();
        let mut piv = [0usize; 7];
        let mut b = b0;
        factor(&mut a, n, &mut piv).unwrap();
        solve(&a, n, &piv, &mut b);
        for i in 0..n {
            // Well-conditioned 7x7: agreement to a few ulps of the solution scale.
            assert!((b[i] - xr[i]).abs() < 1e-12 * xr.amax(), "{i}");
        }
    }

    #[test]
    fn blocked_factor_matches_nalgebra_on_130x130() {
        // Reference: nalgebra's LU. Size not a multiple of the panel width.
        const N: usize = 130;
        let mut a = [0.0f64; N * N];
        let mut seed = 12345u64;
        for v in a.iter_mut() {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *v = ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
        }
        let b0: [f64; N] = core::array::from_fn(|i| (i as f64 * 0.37).sin());
        let na = nalgebra::DMatrix::<f64>::from_row_slice(N, N, &a);
        let xr = na
            .lu()
            .solve(&nalgebra::DVector::from_column_slice(&b0))
            .unwrap();
        let mut piv = [0usize; N];
        let mut b = b0;
        factor(&mut a, N, &mut piv).unwrap();
        solve(&a, N, &piv, &mut b);
        for i in 0..N {
            // Random 130x130 (condition ~1e3): 1e-10 of the solution scale.
            assert!(
                (b[i] - xr[i]).abs() < 1e-10 * xr.amax(),
                "{i}: {} vs {}",
                b[i],
                xr[i]
            );
        }
    }

    #[test]
    fn singular_is_reported() {
        let mut a = [1.0f64, 2.0, 2.0, 4.0];
        let mut piv = [0usize; 2];
        assert_eq!(factor(&mut a, 2, &mut piv), Err(Singular { col: 1 }));
        let mut a = [f64::NAN, 0.0, 0.0, 1.0];
        assert!(factor(&mut a, 2, &mut piv).is_err());
    }
}
