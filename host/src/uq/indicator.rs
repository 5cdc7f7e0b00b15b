//! The rub indicator of a harmonic-balance steady state, from its
//! coefficients: the core's definition
//! ([`dualrub_core::measure::indicator`]), so that the predicted indicator
//! (here) and the measured one (`measure` on probe signals, host or
//! firmware) are the same quantity — HP combination-tone energy over HP
//! fundamental energy, with x_h and y_h taken from the condensed vector
//! (the condensed DOFs *are* x_h, y_h).

use dualrub_core::layout::{cond_index, cos_coef, sin_coef, Dims, Nh5};
use dualrub_core::measure::indicator::rub_indicator;

use crate::measure::ProbeCoefficients;

/// The indicator of a steady state given by its condensed coefficients
/// `u` (x_h, y_h in `cond_index` layout, e.g. `BranchPoint::u`); missing
/// entries count as 0.
pub fn of_condensed(u: &[f64]) -> f64 {
    let at = |coef: usize, c: usize| u.get(cond_index(coef, c)).copied().unwrap_or(0.0);
    rub_indicator(<Nh5 as Dims>::SET, |j| {
        if j == 0 {
            [at(0, 0), 0.0, at(0, 1), 0.0]
        } else {
            let (a, b) = (cos_coef(j), sin_coef(j));
            [at(a, 0), at(b, 0), at(a, 1), at(b, 1)]
        }
    })
}

/// The indicator of probe-DOF coefficients (x_h, y_h channels).
pub fn of_probe_coefficients(c: &ProbeCoefficients) -> f64 {
    rub_indicator(<Nh5 as Dims>::SET, |j| {
        if j == 0 {
            [c[2][0], 0.0, c[3][0], 0.0]
        } else {
            let (a, b) = (cos_coef(j), sin_coef(j));
            [c[2][a], c[2][b], c[3][a], c[3][b]]
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two routes (condensed vector, recovered probe DOFs) give the
    /// same number, and a linear (no-contact) response has indicator 0.
    #[test]
    fn condensed_and_recovered_agree() {
        let model = dualrub_core::RotorModel::reference();
        let mut ws = Box::new(dualrub_core::Workspace64::new());
        dualrub_core::solve(
            &model,
            &mut ws,
            1065.0,
            dualrub_core::Guess::Linear,
            &dualrub_core::NewtonOptions::default_for::<f64>(),
        )
        .unwrap();
        let u = ws.condensed().to_vec();
        let c = crate::measure::recover_probe_coefficients(&mut ws);
        let (a, b) = (of_condensed(&u), of_probe_coefficients(&c));
        // Same numbers through two layouts: rounding only.
        assert!((a - b).abs() <= 1e-12 * a, "{a:e} vs {b:e}");
        assert!(a > 1e-4, "rubbing at 1065 rad/s: {a:e}");
        let lin = crate::measure::linear_coefficients(&model, 800.0).unwrap();
        // Only omega1 and omega2 are forced: the other tones are exactly 0.
        assert!(of_probe_coefficients(&lin) <= 1e-20);
    }
}
