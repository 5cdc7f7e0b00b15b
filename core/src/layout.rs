//! Harmonic layout: the harmonic set and **every** index computation of the
//! coefficient vectors. No other module computes an offset.
//!
//! * Harmonic set (paper Eq. 17): k = (k1, k2) with |k1| + |k2| ≤ Nh and
//!   k1 + λ k2 > 0, preceded by the constant term k = (0, 0) at index 0.
//!   For Nh = 5 there are `NC = 30` non-constant harmonics, `NX = 61`
//!   coefficients per DOF.
//! * Coefficients of one DOF: index 0 = a0, `cos_coef(j) = 2j − 1` = a_j,
//!   `sin_coef(j) = 2j` = b_j (j = 1..=NC).
//! * Full vector X (8 DOFs, 8·NX = 488 for Nh = 5): `full_index(coef, dof)`.
//! * Condensed vector (x_h, y_h, 2·NX = 122 for Nh = 5): `cond_index(coef, c)`.
//! * Half diamond: harmonics m of the Jacobian kernel ∂Q/∂U up to order 2·Nh,
//!   stored for m2 > 0 or (m2 = 0, m1 ≥ 0); the others are complex conjugates.
//!
//! The set depends on λ only through the sign test; it is the same for every
//! λ in the open interval (1, [`lambda_max`]`(Nh)`), which is a precondition
//! checked by the solver (λ = 1 gives k = (−1, 1) zero frequency; at
//! λ = p/q with p + q ≤ Nh another combination has zero frequency).

pub use crate::scalar::Zeroed;
use crate::scalar::{Cplx, Scalar};

/// Number of DOFs of the model.
pub const NDOF: usize = 8;
/// DOF index of x_l (LP horizontal).
pub const XL: usize = 0;
/// DOF index of y_l (LP vertical).
pub const YL: usize = 1;
/// DOF index of θx_l.
pub const TXL: usize = 2;
/// DOF index of θy_l.
pub const TYL: usize = 3;
/// DOF index of x_h (HP horizontal, carries the rub force).
pub const XH: usize = 4;
/// DOF index of y_h (HP vertical, carries the rub force).
pub const YH: usize = 5;
/// DOF index of θx_h.
pub const TXH: usize = 6;
/// DOF index of θy_h.
pub const TYH: usize = 7;
/// Number of condensed DOFs (x_h, y_h).
pub const NCOND: usize = 2;
/// The DOFs kept by the condensation, in condensed order.
pub const COND_DOFS: [usize; NCOND] = [XH, YH];

/// One harmonic (k1, k2) of the harmonic set: frequency k1 ω1 + k2 ω2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Harmonic {
    /// Multiple of the LP speed ω1.
    pub k1: i8,
    /// Multiple of the HP speed ω2 = λ ω1.
    pub k2: i8,
}

impl Harmonic {
    /// Angular frequency k1 ω1 + k2 λ ω1 [rad/s].
    #[inline]
    pub fn frequency(self, omega1: f64, lambda: f64) -> f64 {
        (self.k1 as f64 + self.k2 as f64 * lambda) * omega1
    }
    /// Order |k1| + |k2|.
    pub const fn order(self) -> usize {
        (self.k1.unsigned_abs() + self.k2.unsigned_abs()) as usize
    }
}

/// Number of non-constant harmonics for order `nh`: nh (nh + 1).
pub const fn harmonic_count(nh: usize) -> usize {
    nh * (nh + 1)
}

/// Coefficients per DOF: 1 + 2 · `harmonic_count(nh)`.
pub const fn coef_count(nh: usize) -> usize {
    1 + 2 * harmonic_count(nh)
}

/// Length of the full coefficient vector X.
pub const fn full_len(nh: usize) -> usize {
    NDOF * coef_count(nh)
}

/// Length of the condensed coefficient vector (x_h, y_h).
pub const fn cond_len(nh: usize) -> usize {
    NCOND * coef_count(nh)
}

/// Size of the half diamond |m1| + |m2| ≤ 2 nh, m2 > 0 or (m2 = 0, m1 ≥ 0).
pub const fn half_diamond_len(nh: usize) -> usize {
    let p = 2 * nh;
    (2 * p * p + 2 * p + 1).div_ceil(2)
}

/// Coefficient index of the constant term a0.
pub const CONST_COEF: usize = 0;

/// Coefficient index of the cosine coefficient a_j of harmonic j ≥ 1.
#[inline]
pub const fn cos_coef(j: usize) -> usize {
    2 * j - 1
}

/// Coefficient index of the sine coefficient b_j of harmonic j ≥ 1.
#[inline]
pub const fn sin_coef(j: usize) -> usize {
    2 * j
}

/// Index in the full vector X of coefficient `coef` of DOF `dof`.
#[inline]
pub const fn full_index(coef: usize, dof: usize) -> usize {
    coef * NDOF + dof
}

/// Index in the condensed vector of coefficient `coef` of condensed DOF `c`
/// (0 = x_h, 1 = y_h).
#[inline]
pub const fn cond_index(coef: usize, c: usize) -> usize {
    coef * NCOND + c
}

/// Row-major index of entry (row, col) of an n × n matrix.
#[inline]
pub const fn mat_index(n: usize, row: usize, col: usize) -> usize {
    row * n + col
}

/// Sign of k1 + λ k2 for every λ in (1, `lambda_max(nh)`), by integer logic.
pub const fn is_positive(k1: i32, k2: i32) -> bool {
    if k2 == 0 {
        return k1 > 0;
    }
    if k1 == 0 || (k1 > 0) == (k2 > 0) {
        return k2 > 0;
    }
    // Opposite signs: |k1| vs λ |k2| with 1 < λ < smallest ratio > 1.
    if k1.abs() <= k2.abs() {
        k2 > 0
    } else {
        k1 > 0
    }
}

/// The exclusive upper bound of λ for which the harmonic set of order `nh`
/// is valid: the smallest ratio p/q > 1 with p + q ≤ nh (∞ if none).
pub const fn lambda_max(nh: usize) -> f64 {
    let mut best = f64::INFINITY;
    let mut q = 1;
    while q <= nh {
        let mut p = q + 1;
        while p + q <= nh {
            let r = p as f64 / q as f64;
            if r < best {
                best = r;
            }
            p += 1;
        }
        q += 1;
    }
    best
}

/// The harmonic set of order `nh`, constant term first, then by order
/// |k1|+|k2| and, within an order, by decreasing k1. `K` must equal
/// `harmonic_count(nh) + 1` (checked at compile time where used in a const).
pub const fn harmonic_set<const K: usize>(nh: usize) -> [Harmonic; K] {
    assert!(K == harmonic_count(nh) + 1, "harmonic set length mismatch");
    assert!(nh <= 7, "Nh above 7 is not supported");
    let mut set = [Harmonic { k1: 0, k2: 0 }; K];
    let mut n = 1;
    let mut s = 1;
    while s <= nh {
        let mut k1 = s as i32;
        while k1 >= -(s as i32) {
            let rest = s as i32 - k1.abs();
            // k2 = +rest and, if rest > 0, k2 = −rest.
            if is_positive(k1, rest) {
                set[n] = Harmonic {
                    k1: k1 as i8,
                    k2: rest as i8,
                };
                n += 1;
            }
            if rest > 0 && is_positive(k1, -rest) {
                set[n] = Harmonic {
                    k1: k1 as i8,
                    k2: -rest as i8,
                };
                n += 1;
            }
            k1 -= 1;
        }
        s += 1;
    }
    assert!(n == K, "harmonic set count mismatch");
    set
}

/// Index in `set` of harmonic (k1, k2), if present.
pub const fn harmonic_index(set: &[Harmonic], k1: i8, k2: i8) -> Option<usize> {
    let mut i = 0;
    while i < set.len() {
        if set[i].k1 == k1 && set[i].k2 == k2 {
            return Some(i);
        }
        i += 1;
    }
    None
}

/// Index in the half diamond of order `p = 2 nh` of (m1, m2), m2 ≥ 0 and
/// (m2 > 0 or m1 ≥ 0), |m1| + m2 ≤ p.
#[inline]
pub const fn half_diamond_index(p: usize, m1: i32, m2: usize) -> usize {
    if m2 == 0 {
        m1 as usize
    } else {
        let offset = (p + 1) + (m2 - 1) * (2 * p + 1) - m2 * (m2 - 1);
        offset + (m1 + (p - m2) as i32) as usize
    }
}

/// Looks harmonic m = (m1, m2), |m1| + |m2| ≤ p, up in a half-diamond table:
/// returns the stored value, conjugated when m lies in the other half.
#[inline]
pub fn diamond_get<S: Scalar>(table: &[Cplx<S>], p: usize, m1: i32, m2: i32) -> Cplx<S> {
    if m2 > 0 || (m2 == 0 && m1 >= 0) {
        table[half_diamond_index(p, m1, m2 as usize)]
    } else {
        let v = table[half_diamond_index(p, -m1, (-m2) as usize)];
        Cplx::new(v.re, -v.im)
    }
}

/// Grid index (k · n) mod N for a power-of-two N (works for negative k).
#[inline]
pub const fn twiddle_index(k: i32, n: usize, grid: usize) -> usize {
    ((k as isize).wrapping_mul(n as isize) as usize) & (grid - 1)
}

/// Fixed-capacity storage used by the workspaces: an array of any length.
pub trait Buf<T>: AsRef<[T]> + AsMut<[T]> {
    /// Storage with every element zero.
    const ZEROED: Self;
}

impl<T: Zeroed, const K: usize> Buf<T> for [T; K] {
    const ZEROED: Self = [T::ZEROED; K];
}

/// Compile-time dimensions of one harmonic order (`Order<NH>` implements it
/// for Nh = 1..=7). Storage types are arrays of the right length so that a
/// workspace has a size fixed at compile time and never allocates.
pub trait Dims: 'static {
    /// Harmonic order Nh.
    const NH: usize;
    /// Non-constant harmonics: Nh (Nh + 1).
    const NC: usize;
    /// Coefficients per DOF: 1 + 2 NC.
    const NX: usize;
    /// Condensed unknowns: 2 NX.
    const NQ: usize;
    /// Full unknowns: 8 NX.
    const NFULL: usize;
    /// Half-diamond length for harmonics up to 2 Nh.
    const ND: usize;
    /// The harmonic set, constant term first (length NC + 1).
    const SET: &'static [Harmonic];
    /// `[S; NQ]`.
    type Vector<S: Zeroed>: Buf<S>;
    /// `[S; NQ · NQ]` (row-major condensed Jacobian).
    type Matrix<S: Zeroed>: Buf<S>;
    /// `[T; NC + 1]`: one entry per harmonic.
    type PerHarmonic<T: Zeroed>: Buf<T>;
    /// `[T; ND]`: one entry per half-diamond harmonic.
    type Diamond<T: Zeroed>: Buf<T>;
    /// `[T; 2 Nh + 1]`: row spectrum bins m2 = 0..=2 Nh.
    type Bins<T: Zeroed>: Buf<T>;
    /// `[T; NX]`: the coefficients of one DOF.
    type Coefs<T: Zeroed>: Buf<T>;
}

/// Marker for harmonic order `NH` (|k1| + |k2| ≤ NH).
#[derive(Clone, Copy, Debug, Default)]
pub struct Order<const NH: usize>;

macro_rules! impl_order {
    ($($nh:literal),*) => {$(
        impl Dims for Order<$nh> {
            const NH: usize = $nh;
            const NC: usize = harmonic_count($nh);
            const NX: usize = coef_count($nh);
            const NQ: usize = cond_len($nh);
            const NFULL: usize = full_len($nh);
            const ND: usize = half_diamond_len($nh);
            const SET: &'static [Harmonic] =
                &harmonic_set::<{ harmonic_count($nh) + 1 }>($nh);
            type Vector<S: Zeroed> = [S; cond_len($nh)];
            type Matrix<S: Zeroed> = [S; cond_len($nh) * cond_len($nh)];
            type PerHarmonic<T: Zeroed> = [T; harmonic_count($nh) + 1];
            type Diamond<T: Zeroed> = [T; half_diamond_len($nh)];
            type Bins<T: Zeroed> = [T; 2 * $nh + 1];
            type Coefs<T: Zeroed> = [T; coef_count($nh)];
        }
    )*};
}

impl_order!(1, 2, 3, 4, 5, 6, 7);

/// The default harmonic order of the paper: Nh = 5.
pub type Nh5 = Order<5>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_for_nh5() {
        assert_eq!(Nh5::NC, 30);
        assert_eq!(Nh5::NX, 61);
        assert_eq!(Nh5::NQ, 122);
        assert_eq!(Nh5::NFULL, 488);
        assert_eq!(Nh5::ND, 111);
        assert_eq!(Nh5::SET.len(), 31);
    }

    fn check_set<D: Dims>(lambda: f64) {
        // Brute force: every (k1,k2) with |k1|+|k2| <= nh and k1 + lam k2 > 0.
        let nh = D::NH as i32;
        let mut count = 0;
        for k1 in -nh..=nh {
            for k2 in -nh..=nh {
                if k1.abs() + k2.abs() > nh || (k1 == 0 && k2 == 0) {
                    continue;
                }
                let f = k1 as f64 + lambda * k2 as f64;
                assert!(f.abs() > 1e-9, "zero frequency at lambda {lambda}");
                let present = harmonic_index(D::SET, k1 as i8, k2 as i8).is_some();
                assert_eq!(present, f > 0.0, "k = ({k1},{k2}), lambda {lambda}");
                count += present as usize;
            }
        }
        assert_eq!(count, D::NC);
        assert_eq!(D::SET[0], Harmonic { k1: 0, k2: 0 });
    }

    #[test]
    fn set_matches_brute_force_over_admissible_lambda() {
        // Sample the open interval (1, lambda_max) for every order.
        fn sweep<D: Dims>() {
            let hi = lambda_max(D::NH).min(3.0);
            for i in 1..50 {
                check_set::<D>(1.0 + (hi - 1.0) * i as f64 / 50.0);
            }
        }
        sweep::<Order<1>>();
        sweep::<Order<2>>();
        sweep::<Order<3>>();
        sweep::<Order<4>>();
        sweep::<Order<5>>();
        sweep::<Order<6>>();
        sweep::<Order<7>>();
    }

    #[test]
    fn lambda_max_values() {
        assert_eq!(lambda_max(5), 1.5);
        assert_eq!(lambda_max(7), 4.0 / 3.0);
        assert_eq!(lambda_max(3), 2.0);
        assert!(lambda_max(2).is_infinite());
    }

    #[test]
    fn half_diamond_index_is_a_bijection() {
        let p = 10usize;
        let mut seen = [false; 111];
        for m2 in 0..=p as i32 {
            for m1 in -(p as i32)..=p as i32 {
                if m1.abs() + m2 > p as i32 || (m2 == 0 && m1 < 0) {
                    continue;
                }
                let i = half_diamond_index(p, m1, m2 as usize);
                assert!(!seen[i]);
                seen[i] = true;
            }
        }
        assert!(seen.iter().all(|&s| s));
    }

    #[test]
    fn twiddle_index_negative() {
        assert_eq!(twiddle_index(-3, 5, 32), (32 * 2 - 15) % 32);
        assert_eq!(twiddle_index(3, 11, 32), 33 % 32);
    }
}
