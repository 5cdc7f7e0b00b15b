//! The LP speed range of the core: [`OMEGA_MAX`] and the one range check,
//! [`check_omega`], used by every layer that takes a speed (receptance,
//! solve) and by the host. The lowest layer: it imports nothing from the
//! crate, so that the error module can name the bound in its messages.

use core::fmt;

/// Highest LP speed accepted by the solver [rad/s].
pub const OMEGA_MAX: f64 = 1.0e5;

/// An LP speed outside `[0, OMEGA_MAX]` or not finite (from
/// [`check_omega`]; the core reports it as `Error::SpeedOutOfRange` with the
/// same message).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedOutOfRange {
    /// The rejected ω1 [rad/s].
    pub omega1: f64,
}

impl fmt::Display for SpeedOutOfRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "LP speed omega1 = {} rad/s is out of range [0, {}]",
            self.omega1, OMEGA_MAX
        )
    }
}

#[cfg(feature = "std")]
impl std::error::Error for SpeedOutOfRange {}

/// Checks an LP speed ω1 [rad/s]: finite and in `[0, OMEGA_MAX]`. Returns
/// the speed unchanged, or the rejected value.
#[inline]
pub fn check_omega(omega1: f64) -> Result<f64, SpeedOutOfRange> {
    if omega1.is_finite() && (0.0..=OMEGA_MAX).contains(&omega1) {
        Ok(omega1)
    } else {
        Err(SpeedOutOfRange { omega1 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_ends_are_accepted_and_outside_rejected() {
        assert_eq!(check_omega(0.0), Ok(0.0));
        assert_eq!(check_omega(OMEGA_MAX), Ok(OMEGA_MAX));
        for w in [-1e-300, OMEGA_MAX * (1.0 + f64::EPSILON), f64::INFINITY] {
            assert_eq!(check_omega(w), Err(SpeedOutOfRange { omega1: w }));
        }
        assert!(check_omega(f64::NAN).is_err());
    }
}
