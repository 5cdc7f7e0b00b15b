//! Row transforms of the AFT: the 1-D DFTs along τ2 of one row of the
//! hyper-time torus. Two paths with one interface ([`RowTransform`]):
//!
//! * [`SparseDft`]: direct DFT of only the needed bins with a precomputed
//!   twiddle table — exact to rounding, any [`Scalar`] (the `f64` host path);
//! * [`MicroFft`]: `f32` radix-2 FFTs from the `microfft` crate (the firmware
//!   path), N = 8..=256.
//!
//! Both are zero-sized; the twiddle table e^{−2πi j/N} is owned by the AFT.

use crate::layout::twiddle_index;
use crate::scalar::{Cplx, Scalar};

/// The 1-D transforms used along each row of the N × N torus.
pub trait RowTransform<const N: usize>: 'static {
    /// The scalar of the samples.
    type Scalar: Scalar;
    /// `out[m] = Σ_n row[n] e^{−2πi m n/N}` for m = 0..out.len() (≤ N/2);
    /// `tw` is the table e^{−2πi j/N}.
    fn forward(
        tw: &[Cplx<Self::Scalar>; N],
        row: &[Self::Scalar; N],
        out: &mut [Cplx<Self::Scalar>],
    );
    /// `row[n] = Re Σ_m v[m] e^{+2πi m n/N}` for m = 0..v.len() (≤ N/2).
    fn inverse_real(
        tw: &[Cplx<Self::Scalar>; N],
        v: &[Cplx<Self::Scalar>],
        row: &mut [Self::Scalar; N],
    );
    /// [`RowTransform::forward`] of `K` rows into the first `bins` entries
    /// of each output (an implementation may share twiddle loads).
    fn forward_many<const K: usize>(
        tw: &[Cplx<Self::Scalar>; N],
        rows: [&[Self::Scalar; N]; K],
        out: [&mut [Cplx<Self::Scalar>]; K],
        bins: usize,
    ) {
        for (r, o) in rows.into_iter().zip(out) {
            Self::forward(tw, r, &mut o[..bins]);
        }
    }
}

/// Fills `t` with e^{−2πi j/N}, computed in f64 and rounded to `S`.
pub fn fill_twiddles<S: Scalar, const N: usize>(t: &mut [Cplx<S>; N]) {
    for (j, tj) in t.iter_mut().enumerate() {
        let a = -2.0 * core::f64::consts::PI * j as f64 / N as f64;
        *tj = Cplx::new(S::from_f64(libm::cos(a)), S::from_f64(libm::sin(a)));
    }
}

/// Direct DFT of the needed bins with precomputed twiddles (any scalar).
#[derive(Clone, Copy, Debug, Default)]
pub struct SparseDft<S: Scalar>(core::marker::PhantomData<S>);

impl<S: Scalar, const N: usize> RowTransform<N> for SparseDft<S> {
    type Scalar = S;
    fn forward(tw: &[Cplx<S>; N], row: &[S; N], out: &mut [Cplx<S>]) {
        for (m, o) in out.iter_mut().enumerate() {
            let mut re = S::ZERO;
            let mut im = S::ZERO;
            for (n, &v) in row.iter().enumerate() {
                let t = tw[twiddle_index(m as i32, n, N)];
                re += v * t.re;
                im += v * t.im;
            }
            *o = Cplx::new(re, im);
        }
    }
    fn forward_many<const K: usize>(
        tw: &[Cplx<S>; N],
        rows: [&[S; N]; K],
        out: [&mut [Cplx<S>]; K],
        bins: usize,
    ) {
        for m in 0..bins {
            let mut re = [S::ZERO; K];
            let mut im = [S::ZERO; K];
            let mut idx = 0usize;
            for n in 0..N {
                let t = tw[idx];
                idx = (idx + m) & (N - 1);
                for q in 0..K {
                    let v = rows[q][n];
                    re[q] += v * t.re;
                    im[q] += v * t.im;
                }
            }
            for q in 0..K {
                out[q][m] = Cplx::new(re[q], im[q]);
            }
        }
    }
    fn inverse_real(tw: &[Cplx<S>; N], v: &[Cplx<S>], row: &mut [S; N]) {
        for (n, r) in row.iter_mut().enumerate() {
            let mut acc = S::ZERO;
            for (m, c) in v.iter().enumerate() {
                let t = tw[twiddle_index(m as i32, n, N)];
                // Re(c e^{+iθ}) with t = e^{−iθ}.
                acc += c.re * t.re + c.im * t.im;
            }
            *r = acc;
        }
    }
}

/// `f32` row transforms through `microfft` (real FFT forward, complex FFT of
/// the conjugate spectrum for the inverse). N = 8, 16, 32, 64, 128 or 256
/// (another N is a compile error).
#[derive(Clone, Copy, Debug, Default)]
pub struct MicroFft;

macro_rules! dispatch_fft {
    ($n:expr, $buf:expr, $($size:literal => $func:path),*) => {
        match $n {
            $($size => {
                if let Ok(a) = <&mut [_; $size]>::try_from(&mut $buf[..]) {
                    let _ = $func(a);
                }
            })*
            _ => {}
        }
    };
}

impl<const N: usize> RowTransform<N> for MicroFft {
    type Scalar = f32;
    fn forward(_tw: &[Cplx<f32>; N], row: &[f32; N], out: &mut [Cplx<f32>]) {
        const {
            assert!(
                N.is_power_of_two() && N >= 8 && N <= 256,
                "microfft path supports N = 8..=256"
            )
        };
        let mut buf = *row;
        dispatch_fft!(N, buf,
            8 => microfft::real::rfft_8, 16 => microfft::real::rfft_16,
            32 => microfft::real::rfft_32, 64 => microfft::real::rfft_64,
            128 => microfft::real::rfft_128, 256 => microfft::real::rfft_256);
        // rfft_N leaves its N/2 complex bins in place of the input, with the
        // Nyquist bin packed into the imaginary part of bin 0.
        for (m, o) in out.iter_mut().enumerate() {
            *o = if m == 0 {
                Cplx::new(buf[0], 0.0)
            } else if 2 * m + 1 < N {
                Cplx::new(buf[2 * m], buf[2 * m + 1])
            } else {
                Cplx::new(0.0, 0.0)
            };
        }
    }
    fn inverse_real(_tw: &[Cplx<f32>; N], v: &[Cplx<f32>], row: &mut [f32; N]) {
        // Σ_m conj(v_m) e^{−2πi m n/N} = conj(Σ v_m e^{+2πi m n/N}): same real part.
        let mut cbuf = [Cplx::new(0.0f32, 0.0); N];
        for (c, x) in cbuf.iter_mut().zip(v.iter()) {
            *c = Cplx::new(x.re, -x.im);
        }
        dispatch_fft!(N, cbuf,
            8 => microfft::complex::cfft_8, 16 => microfft::complex::cfft_16,
            32 => microfft::complex::cfft_32, 64 => microfft::complex::cfft_64,
            128 => microfft::complex::cfft_128, 256 => microfft::complex::cfft_256);
        for (r, c) in row.iter_mut().zip(cbuf.iter()) {
            *r = c.re;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn microfft_matches_sparse_dft() {
        // Reference: the direct DFT in f64 on the same f32 row.
        const N: usize = 32;
        let mut tw64 = [Cplx::new(0.0f64, 0.0); N];
        fill_twiddles(&mut tw64);
        let mut tw32 = [Cplx::new(0.0f32, 0.0); N];
        fill_twiddles(&mut tw32);
        let mut row = [0.0f32; N];
        for (n, r) in row.iter_mut().enumerate() {
            *r = libm::sinf(0.7 * n as f32) + 0.3 * libm::cosf(2.1 * n as f32) + 0.1;
        }
        let row64 = row.map(|v| v as f64);
        let mut a = [Cplx::new(0.0f32, 0.0); 11];
        let mut b = [Cplx::new(0.0f64, 0.0); 11];
        <MicroFft as RowTransform<N>>::forward(&tw32, &row, &mut a);
        <SparseDft<f64> as RowTransform<N>>::forward(&tw64, &row64, &mut b);
        for m in 0..11 {
            // f32 FFT of O(1) data of length 32: error ~ 1e-6 absolute.
            assert!((a[m].re as f64 - b[m].re).abs() < 1e-5, "{m}");
            assert!((a[m].im as f64 - b[m].im).abs() < 1e-5, "{m}");
        }
        let mut r1 = [0.0f32; N];
        let mut r2 = [0.0f64; N];
        <MicroFft as RowTransform<N>>::inverse_real(&tw32, &a[..6], &mut r1);
        <SparseDft<f64> as RowTransform<N>>::inverse_real(&tw64, &b[..6], &mut r2);
        for n in 0..N {
            assert!((r1[n] as f64 - r2[n]).abs() < 1e-4, "{n}");
        }
    }
}
