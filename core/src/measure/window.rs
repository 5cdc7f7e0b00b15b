//! The analysis window of [`super::Measure`]: w_n = sin⁸(π n / N),
//! n = 0..N−1 (a Hann⁴ window, the cosine sum
//! (35 − 56 cos x + 28 cos 2x − 8 cos 3x + cos 4x)/128, x = 2π n/N), and
//! its leakage.
//!
//! Why this window. The tones k1 ω1 + k2 ω2 fall between FFT bins and, for
//! λ = 6/5, are as close as ω1/5 (e.g. (1, 0) at ω1 and (−1, 1) at ω1/5,
//! (0, 1) at 1.2 ω1): the estimate of one tone picks up the window's
//! transform of every other tone at their separation Δ. For sin^{2p} the
//! transform at B = Δ N / (2π fs) bins from its centre is, relative to the
//! centre,
//!
//! ```text
//! |W(B)/W(0)| = |sin(π B)/(π B)| · Π_{j=1..p} j² / |j² − B²|
//!             ≤ (p!)² / (π B Π_{j=1..p} (B² − j²))     (B > p)
//! ```
//!
//! which decays as B^{-(2p+1)} = B⁻⁹ for p = 4 (the discrete window obeys the
//! same bound for B ≪ N: its cosine coefficients annihilate the polynomial
//! part of every shifted Dirichlet kernel up to degree 2p − 1; checked in
//! the tests). At B = 10 the bound is 2.5·10⁻⁷, at 15 it is 5.5·10⁻⁹, at 20
//! it is 3.9·10⁻¹⁰, at 30 it is 9.6·10⁻¹². Flat-top and Blackman–Harris windows
//! have lower first side lobes but decay only as 1/B, so at the separations
//! of a 16 384-sample window (λ = 6/5: ≥ 31 bins for ω1 ≥ 600 rad/s at fs = 10 kHz) they
//! leak far more; scalloping, their other virtue, does not arise here
//! because every tone is evaluated at its exact frequency.
//!
//! The price is noise: the equivalent noise bandwidth is
//! N Σw² / (Σw)² = 2.63 bins (Hann: 1.5), see [`NOISE_BANDWIDTH`], and the
//! main lobe is p + 1 = 5 bins wide on each side.

/// Exponent p of the window sin^{2p}(π n / N).
pub const P: u32 = 4;

/// Mean of the window over a period: mean(sin⁸) = 35/128.
pub const MEAN: f64 = 35.0 / 128.0;

/// Equivalent noise bandwidth N Σ w² / (Σ w)² of the window in the limit of
/// large N: mean(sin¹⁶) / mean(sin⁸)² = (12870/65536) / (35/128)² = 2.63 bins.
pub const NOISE_BANDWIDTH: f64 = (12870.0 / 65536.0) / (MEAN * MEAN);

/// Smallest tone separation (in bins of the window) that
/// [`super::Measure`] accepts: the leakage bound there is 2.5·10⁻⁷.
pub const MIN_SEPARATION_BINS: f64 = 10.0;

/// The window value w_n = sin⁸(π n / N).
#[inline]
pub fn weight(n: u32, len: u32) -> f64 {
    let s = libm::sin(core::f64::consts::PI * n as f64 / len as f64);
    let s2 = s * s;
    let s4 = s2 * s2;
    s4 * s4
}

/// Upper bound of |W(B)/W(0)|, the relative leakage of a tone `bins` bins
/// away (`bins` > p; returns 1 for closer tones: no bound).
pub fn leakage_bound(bins: f64) -> f64 {
    let b = libm::fabs(bins);
    if b.is_nan() || b <= P as f64 + 0.5 {
        return 1.0;
    }
    let mut num = 1.0;
    let mut den = core::f64::consts::PI * b;
    for j in 1..=P {
        let j = j as f64;
        num *= j * j;
        den *= b * b - j * j;
    }
    (num / den).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_bandwidth_matches_the_discrete_window() {
        let n = 16_384u32;
        let (mut s1, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let w = weight(i, n);
            s1 += w;
            s2 += w * w;
        }
        // Discrete means of sin^8 / sin^16 equal the continuous ones exactly
        // for N > 16 (trigonometric sums); rounding only.
        assert!((n as f64 * s2 / (s1 * s1) - NOISE_BANDWIDTH).abs() < 1e-12);
        assert!((s1 / n as f64 - MEAN).abs() < 1e-14);
    }

    #[test]
    fn discrete_transform_obeys_the_bound() {
        // |Σ w_n e^{-2πi B n/N}| / Σ w_n by direct summation, against the bound.
        let n = 4096u32;
        let s0: f64 = (0..n).map(|i| weight(i, n)).sum();
        for &b in &[5.3, 6.5, 8.0, 10.25, 11.7, 15.0, 30.4, 61.9] {
            let (mut re, mut im) = (0.0, 0.0);
            for i in 0..n {
                let th = -2.0 * core::f64::consts::PI * b * i as f64 / n as f64;
                re += weight(i, n) * libm::cos(th);
                im += weight(i, n) * libm::sin(th);
            }
            let w = libm::sqrt(re * re + im * im) / s0;
            // Summation rounding ~ 1e-16 · sqrt(N); the bound itself is exact
            // for the continuous window.
            assert!(w <= leakage_bound(b) * (1.0 + 1e-3) + 1e-14, "B {b}: {w}");
        }
        assert!((leakage_bound(10.0) - 2.524e-7).abs() < 1e-10);
        assert_eq!(leakage_bound(3.0), 1.0);
    }
}
