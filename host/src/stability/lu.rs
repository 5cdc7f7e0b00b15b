//! Dense complex LU factorisations of the Hill problem: the condensed
//! operator T(s) (n × n, row-major, [`ComplexLu`]) and the 8 × 8 pencil of
//! one harmonic ([`lu8`], [`solve8`]).

use num_complex::Complex64 as C64;

/// In-place LU with partial pivoting of an 8 × 8 complex matrix (the
/// pencil of one harmonic); `None` if a pivot is zero or not finite.
pub(crate) fn lu8(a: &mut [[C64; 8]; 8]) -> Option<[usize; 8]> {
    let mut piv = [0usize; 8];
    for k in 0..8 {
        let (mut p, mut best) = (k, a[k][k].norm_sqr());
        for (r, row) in a.iter().enumerate().skip(k + 1) {
            let v = row[k].norm_sqr();
            if v > best {
                best = v;
                p = r;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return None;
        }
        piv[k] = p;
        a.swap(k, p);
        let inv = C64::new(1.0, 0.0) / a[k][k];
        let pivot_row = a[k];
        for row in a.iter_mut().skip(k + 1) {
            let f = row[k] * inv;
            row[k] = f;
            for c in (k + 1)..8 {
                row[c] -= f * pivot_row[c];
            }
        }
    }
    Some(piv)
}

/// Solves A x = b in place with the factors of [`lu8`].
pub(crate) fn solve8(a: &[[C64; 8]; 8], piv: &[usize; 8], b: &mut [C64; 8]) {
    for k in 0..8 {
        b.swap(k, piv[k]);
    }
    for r in 1..8 {
        let mut acc = b[r];
        for c in 0..r {
            acc -= a[r][c] * b[c];
        }
        b[r] = acc;
    }
    for r in (0..8).rev() {
        let mut acc = b[r];
        for c in (r + 1)..8 {
            acc -= a[r][c] * b[c];
        }
        b[r] = acc / a[r][r];
    }
}

/// Dense complex LU with partial pivoting, in place on a row-major matrix.
pub struct ComplexLu {
    n: usize,
    piv: Vec<usize>,
    swaps: usize,
}

impl ComplexLu {
    /// Factors `a` (n × n, row-major) in place; `None` if a pivot is zero
    /// or not finite. The elimination runs on separate real and imaginary
    /// planes (the inner update is then plain f64 arithmetic the compiler
    /// vectorises); the factors are written back to `a`.
    pub fn factor(a: &mut [C64], n: usize) -> Option<Self> {
        let mut re: Vec<f64> = a[..n * n].iter().map(|z| z.re).collect();
        let mut im: Vec<f64> = a[..n * n].iter().map(|z| z.im).collect();
        let mut piv = vec![0; n];
        let mut swaps = 0;
        let (mut kr, mut ki) = (vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            let (mut p, mut best) = (k, 0.0);
            for r in k..n {
                let v = re[r * n + k] * re[r * n + k] + im[r * n + k] * im[r * n + k];
                if v > best {
                    best = v;
                    p = r;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return None;
            }
            piv[k] = p;
            if p != k {
                swaps += 1;
                for c in 0..n {
                    re.swap(k * n + c, p * n + c);
                    im.swap(k * n + c, p * n + c);
                }
            }
            let inv = C64::new(1.0, 0.0) / C64::new(re[k * n + k], im[k * n + k]);
            kr[k + 1..].copy_from_slice(&re[k * n + k + 1..(k + 1) * n]);
            ki[k + 1..].copy_from_slice(&im[k * n + k + 1..(k + 1) * n]);
            let (kr, ki) = (&kr[k + 1..], &ki[k + 1..]);
            for r in (k + 1)..n {
                let f = C64::new(re[r * n + k], im[r * n + k]) * inv;
                re[r * n + k] = f.re;
                im[r * n + k] = f.im;
                if f.re == 0.0 && f.im == 0.0 {
                    continue;
                }
                let rr = &mut re[r * n + k + 1..(r + 1) * n];
                let ri = &mut im[r * n + k + 1..(r + 1) * n];
                for (((xr, xi), &yr), &yi) in rr.iter_mut().zip(ri.iter_mut()).zip(kr).zip(ki) {
                    *xr -= f.re * yr - f.im * yi;
                    *xi -= f.re * yi + f.im * yr;
                }
            }
        }
        for (z, (&r, &i)) in a[..n * n].iter_mut().zip(re.iter().zip(&im)) {
            *z = C64::new(r, i);
        }
        Some(ComplexLu { n, piv, swaps })
    }

    /// Solves A x = b in place given the factors `a`.
    pub fn solve(&self, a: &[C64], b: &mut [C64]) {
        let n = self.n;
        for k in 0..n {
            b.swap(k, self.piv[k]);
        }
        for r in 1..n {
            let mut acc = b[r];
            for c in 0..r {
                acc -= a[r * n + c] * b[c];
            }
            b[r] = acc;
        }
        for r in (0..n).rev() {
            let mut acc = b[r];
            for c in (r + 1)..n {
                acc -= a[r * n + c] * b[c];
            }
            b[r] = acc / a[r * n + r];
        }
    }

    /// Solves Aᴴ x = b in place given the factors `a` of A (A = Pᵀ L U, so
    /// Aᴴ = Uᴴ Lᴴ P: forward with Uᴴ, back with Lᴴ, then the swaps in
    /// reverse order).
    pub fn solve_adjoint(&self, a: &[C64], b: &mut [C64]) {
        let n = self.n;
        for r in 0..n {
            let mut acc = b[r];
            for c in 0..r {
                acc -= a[c * n + r].conj() * b[c];
            }
            b[r] = acc / a[r * n + r].conj();
        }
        for r in (0..n).rev() {
            let mut acc = b[r];
            for c in (r + 1)..n {
                acc -= a[c * n + r].conj() * b[c];
            }
            b[r] = acc;
        }
        for k in (0..n).rev() {
            b.swap(k, self.piv[k]);
        }
    }

    /// (log |det A|, arg det A) from the factors.
    pub fn log_det(&self, a: &[C64]) -> (f64, f64) {
        let n = self.n;
        let mut log_abs = 0.0;
        let mut phase = std::f64::consts::PI * (self.swaps % 2) as f64;
        for k in 0..n {
            let d = a[k * n + k];
            log_abs += d.norm().ln();
            phase += d.arg();
        }
        (log_abs, phase)
    }
}

/// Sign and log |det| of a real n × n matrix (row-major, overwritten) by
/// LU with partial pivoting; `None` if a pivot is zero or not finite.
pub(crate) fn real_det(a: &mut [f64], n: usize) -> Option<(f64, f64)> {
    let mut sign = 1.0;
    let mut log_abs = 0.0;
    let mut pivot_row = vec![0.0; n];
    for k in 0..n {
        let (mut p, mut best) = (k, 0.0);
        for r in k..n {
            let v = a[r * n + k].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return None;
        }
        if p != k {
            sign = -sign;
            for c in k..n {
                a.swap(k * n + c, p * n + c);
            }
        }
        let d = a[k * n + k];
        sign *= d.signum();
        log_abs += d.abs().ln();
        pivot_row[k + 1..].copy_from_slice(&a[k * n + k + 1..(k + 1) * n]);
        let pr = &pivot_row[k + 1..];
        for r in (k + 1)..n {
            let f = a[r * n + k] / d;
            if f == 0.0 {
                continue;
            }
            for (x, &y) in a[r * n + k + 1..(r + 1) * n].iter_mut().zip(pr) {
                *x -= f * y;
            }
        }
    }
    Some((sign, log_abs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pencil_lu_solves_a_known_system() {
        // 8 × 8 complex system with a known solution, diagonal made
        // non-dominant so that pivoting is exercised: exact to rounding.
        let mut a = [[C64::new(0.0, 0.0); 8]; 8];
        for (r, row) in a.iter_mut().enumerate() {
            for (c, z) in row.iter_mut().enumerate() {
                let (fr, fc) = (r as f64, c as f64);
                *z = C64::new((1.3 * fr + 0.7 * fc).sin(), (0.4 * fr * fc).cos() - 0.5);
            }
            row[r] *= 0.01;
        }
        let x_true: [C64; 8] =
            core::array::from_fn(|i| C64::new(i as f64 - 3.5, 1.0 / (i as f64 + 1.0)));
        let mut b = [C64::new(0.0, 0.0); 8];
        for r in 0..8 {
            b[r] = (0..8).map(|c| a[r][c] * x_true[c]).sum();
        }
        let mut f = a;
        let piv = lu8(&mut f).unwrap();
        solve8(&f, &piv, &mut b);
        for i in 0..8 {
            assert!(
                (b[i] - x_true[i]).norm() < 1e-11,
                "{i}: {} vs {}",
                b[i],
                x_true[i]
            );
        }
    }

    #[test]
    fn complex_lu_solves_and_det_matches_product() {
        // 3×3 complex system with a known solution and determinant
        // (det by cofactor expansion): exact to rounding, 1e-12.
        let a0 = [
            C64::new(1.0, 2.0),
            C64::new(0.5, 0.0),
            C64::new(0.0, -1.0),
            C64::new(3.0, 0.0),
            C64::new(1.0, 1.0),
            C64::new(2.0, 0.0),
            C64::new(0.0, 1.0),
            C64::new(-1.0, 0.0),
            C64::new(4.0, -2.0),
        ];
        let x_true = [C64::new(1.0, -1.0), C64::new(2.0, 0.5), C64::new(-0.5, 3.0)];
        let mut b = [C64::new(0.0, 0.0); 3];
        for r in 0..3 {
            for c in 0..3 {
                b[r] += a0[r * 3 + c] * x_true[c];
            }
        }
        let m = |r: usize, c: usize| a0[r * 3 + c];
        let det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
            - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
            + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
        let mut a = a0;
        let lu = ComplexLu::factor(&mut a, 3).unwrap();
        lu.solve(&a, &mut b);
        for i in 0..3 {
            assert!((b[i] - x_true[i]).norm() < 1e-12);
        }
        let (la, ph) = lu.log_det(&a);
        let d = C64::from_polar(la.exp(), ph);
        assert!((d - det).norm() < 1e-12 * det.norm());
        // Adjoint solve against the conjugate transpose applied directly.
        let mut w = [C64::new(0.0, 0.0); 3];
        for r in 0..3 {
            for c in 0..3 {
                w[r] += a0[c * 3 + r].conj() * x_true[c];
            }
        }
        lu.solve_adjoint(&a, &mut w);
        // A real determinant (pivoting needed), against cofactors.
        let r0 = [0.5, 2.0, -1.0, 3.0, 1.0, 2.0, 1.0, -1.0, 4.0];
        let mr = |r: usize, c: usize| r0[r * 3 + c];
        let det_re = mr(0, 0) * (mr(1, 1) * mr(2, 2) - mr(1, 2) * mr(2, 1))
            - mr(0, 1) * (mr(1, 0) * mr(2, 2) - mr(1, 2) * mr(2, 0))
            + mr(0, 2) * (mr(1, 0) * mr(2, 1) - mr(1, 1) * mr(2, 0));
        let mut ar = r0.to_vec();
        let (sg, l) = real_det(&mut ar, 3).unwrap();
        assert!(
            (sg * l.exp() - det_re).abs() < 1e-12 * det_re.abs(),
            "{det_re}"
        );
        for i in 0..3 {
            assert!((w[i] - x_true[i]).norm() < 1e-12, "{i}: {}", w[i]);
        }
    }
}
