//! The floating-point scalar of the harmonic-balance layers.
//!
//! Model assembly and the per-speed linear part are always computed in `f64`;
//! the AFT, the residual/Jacobian and Newton are generic over [`Scalar`] so
//! that the host runs in `f64` and firmware may run in `f32` (the microfft path).

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// Types with a compile-time all-zero value (so that workspaces can be
/// built by a `const fn` and placed in a `static` / `.bss`).
pub trait Zeroed: Copy + 'static {
    /// The zero value.
    const ZEROED: Self;
}

impl Zeroed for f64 {
    const ZEROED: Self = 0.0;
}
impl Zeroed for f32 {
    const ZEROED: Self = 0.0;
}
impl Zeroed for usize {
    const ZEROED: Self = 0;
}
impl<S: Zeroed> Zeroed for Cplx<S> {
    const ZEROED: Self = Cplx {
        re: S::ZEROED,
        im: S::ZEROED,
    };
}

/// A real floating-point type usable by the AFT, residual and Newton layers.
pub trait Scalar:
    Copy
    + Debug
    + PartialOrd
    + Default
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Zeroed
{
    /// Additive identity.
    const ZERO: Self;
    /// Multiplicative identity.
    const ONE: Self;
    /// Machine epsilon.
    const EPSILON: Self;
    /// Conversion from `f64` (rounding for `f32`).
    fn from_f64(v: f64) -> Self;
    /// Conversion to `f64` (exact).
    fn to_f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `true` unless NaN or infinite.
    fn is_finite(self) -> bool;
    /// Larger of two values (NaN-propagating is not required).
    #[inline]
    fn max(self, o: Self) -> Self {
        if o > self {
            o
        } else {
            self
        }
    }
}

impl Scalar for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const EPSILON: Self = f64::EPSILON;
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline]
    fn abs(self) -> Self {
        libm::fabs(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

impl Scalar for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const EPSILON: Self = f32::EPSILON;
    #[inline]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline]
    fn sqrt(self) -> Self {
        libm::sqrtf(self)
    }
    #[inline]
    fn abs(self) -> Self {
        libm::fabsf(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

/// A complex number over [`Scalar`] (re-export of `num_complex::Complex`).
pub type Cplx<S> = num_complex::Complex<S>;

/// `a * b` for complex numbers over any [`Scalar`].
#[inline]
pub fn cmul<S: Scalar>(a: Cplx<S>, b: Cplx<S>) -> Cplx<S> {
    Cplx::new(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re)
}

/// Complex conjugate.
#[inline]
pub fn conj<S: Scalar>(a: Cplx<S>) -> Cplx<S> {
    Cplx::new(a.re, -a.im)
}

/// `acc += v` for complex numbers over any [`Scalar`].
#[inline]
pub fn cadd<S: Scalar>(acc: &mut Cplx<S>, v: Cplx<S>) {
    acc.re += v.re;
    acc.im += v.im;
}
