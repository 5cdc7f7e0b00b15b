//! The one LP-speed range check of the host modules: a speed is valid when
//! it is finite and in `[0, OMEGA_MAX]` rad/s (the range the core's
//! receptance accepts, checked by the core's
//! [`dualrub_core::speed::check_omega`]). Each caller wraps [`in_range`] into its own error
//! type and uses [`REQUIREMENT`] as the message, so the range is written
//! once.

use dualrub_core::OMEGA_MAX;

/// The requirement in words, for error messages.
pub const REQUIREMENT: &str = "must be finite and in [0, 1e5] rad/s";

// REQUIREMENT spells OMEGA_MAX out: keep the two together.
const _: () = assert!(OMEGA_MAX == 1e5, "update speed::REQUIREMENT");

/// `true` when `omega` [rad/s] is a valid LP speed: finite and in
/// `[0, OMEGA_MAX]`.
pub fn in_range(omega: f64) -> bool {
    dualrub_core::speed::check_omega(omega).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_ends_are_valid_and_everything_else_is_not() {
        for w in [0.0, 1.0, OMEGA_MAX] {
            assert!(in_range(w), "{w}");
        }
        for w in [
            -1e-300,
            OMEGA_MAX * (1.0 + f64::EPSILON),
            f64::NAN,
            f64::INFINITY,
        ] {
            assert!(!in_range(w), "{w}");
        }
    }
}
