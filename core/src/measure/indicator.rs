//! The rub indicator's definition, in one place: the energy of the HP
//! combination tones — every harmonic k1 ω1 + k2 ω2 of the set other than
//! (0, 0), (1, 0), (0, 1) — over the energy of the HP fundamentals,
//!
//! ```text
//! I = Σ_comb (a_xh² + b_xh² + a_yh² + b_yh²) / Σ_fund (a_xh² + b_xh² + a_yh² + b_yh²)
//! ```
//!
//! (0 if both sums are 0, +∞ if only the fundamentals' is). [`Measure`]
//! evaluates it on measured coefficients (less the noise energy), the host
//! on the harmonic-balance coefficients of a predicted steady state
//! ([`rub_indicator`]), so that prediction and measurement are the same
//! quantity.
//!
//! [`Measure`]: super::Measure

use crate::layout::Harmonic;

/// (1, 0) or (0, 1): a fundamental.
pub const fn is_fundamental(h: Harmonic) -> bool {
    matches!((h.k1, h.k2), (1, 0) | (0, 1))
}

/// A combination tone: neither the constant term nor a fundamental.
pub const fn is_combination(h: Harmonic) -> bool {
    !(is_fundamental(h) || (h.k1 == 0 && h.k2 == 0))
}

/// `comb / fund` with the conventions of the indicator: 0 if both are 0
/// (or negative), +∞ if only `fund` is.
pub fn ratio(comb: f64, fund: f64) -> f64 {
    if fund > 0.0 {
        comb / fund
    } else if comb > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// The rub indicator of coefficients: `hp(j)` = (a_xh, b_xh, a_yh, b_yh)
/// of harmonic `set[j]` (cosine and sine coefficients of x_h and y_h).
pub fn rub_indicator(set: &[Harmonic], hp: impl Fn(usize) -> [f64; 4]) -> f64 {
    let (mut comb, mut fund) = (0.0, 0.0);
    for (j, h) in set.iter().enumerate() {
        let e = hp(j).iter().map(|v| v * v).sum::<f64>();
        if is_fundamental(*h) {
            fund += e;
        } else if is_combination(*h) {
            comb += e;
        }
    }
    ratio(comb, fund)
}
