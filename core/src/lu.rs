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

/// Factorises `a` (row-major, `n × n`) in place as P A = L U; `piv[k]` is the
/// row swapped with row k at step k. `a.len() >= n*n`, `piv.len() >= n`.
pub fn factor<S: Scalar>(a: &mut [S], n: usize, piv: &mut [usize]) -> Result<(), Singular> {
    if a.len() < n * n || piv.len() < n {
        return Err(Singular { col: 0 });
    }
    for k in 0..n {
        // Pivot search in column k.
        let mut p = k;
        let mut best = a[mat_index(n, k, k)].abs();
        for i in k + 1..n {
            let v = a[mat_index(n, i, k)].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > S::ZERO) || !best.is_finite() {
            return Err(Singular { col: k });
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(mat_index(n, k, j), mat_index(n, p, j));
            }
        }
        let inv = S::ONE / a[mat_index(n, k, k)];
        let (top, bottom) = a.split_at_mut((k + 1) * n);
        let pivot_row = &top[k * n + k + 1..k * n + n];
        for row in bottom.chunks_exact_mut(n) {
            let l = row[k] * inv;
            row[k] = l;
            if l != S::ZERO {
                for (x, &u) in row[k + 1..].iter_mut().zip(pivot_row) {
                    *x -= l * u;
                }
            }
        }
    }
    Ok(())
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
    fn singular_is_reported() {
        let mut a = [1.0f64, 2.0, 2.0, 4.0];
        let mut piv = [0usize; 2];
        assert_eq!(factor(&mut a, 2, &mut piv), Err(Singular { col: 1 }));
        let mut a = [f64::NAN, 0.0, 0.0, 1.0];
        assert!(factor(&mut a, 2, &mut piv).is_err());
    }
}
