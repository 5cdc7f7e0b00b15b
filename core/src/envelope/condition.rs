//! Healthy vs rub: the [`Condition`] of a measured point from the verdicts
//! of the rub envelope and the healthy band ([`assess`]).

use super::Verdict;
use core::fmt;

/// What a measured point says about the machine, from the rub envelope and
/// the healthy (no-rub) band of the same rotor ([`assess`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Condition {
    /// Inside the healthy band only: no-rub behaviour.
    Healthy,
    /// Inside the rub envelope only: consistent with rub at this clearance.
    Rub,
    /// Inside both (they coincide where no contact is predicted).
    Both,
    /// Outside every envelope that covers this speed.
    Anomalous,
    /// Neither band covers this speed.
    OutOfRange,
    /// Non-finite input.
    InvalidInput,
}

impl Condition {
    /// Short machine-readable name: `healthy`, `rub`, `both`, `anomalous`,
    /// `out_of_range`, `invalid_input`.
    pub const fn code(&self) -> &'static str {
        match self {
            Condition::Healthy => "healthy",
            Condition::Rub => "rub",
            Condition::Both => "both",
            Condition::Anomalous => "anomalous",
            Condition::OutOfRange => "out_of_range",
            Condition::InvalidInput => "invalid_input",
        }
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Condition::Healthy => "healthy (inside the no-rub band only)",
            Condition::Rub => {
                "consistent with rub at this clearance (inside the rub envelope only)"
            }
            Condition::Both => "inside both the rub envelope and the no-rub band",
            Condition::Anomalous => "anomalous (outside every envelope)",
            Condition::OutOfRange => "out of range (no band covers this speed)",
            Condition::InvalidInput => "invalid input",
        })
    }
}

/// Combines the verdicts of the rub envelope and the healthy band.
pub fn assess(rub: Verdict, healthy: Verdict) -> Condition {
    use Verdict as V;
    match (rub, healthy) {
        (V::InvalidInput, _) | (_, V::InvalidInput) => Condition::InvalidInput,
        (V::Inside, V::Inside) => Condition::Both,
        (V::Inside, _) => Condition::Rub,
        (_, V::Inside) => Condition::Healthy,
        (V::OutOfRange, V::OutOfRange) => Condition::OutOfRange,
        _ => Condition::Anomalous,
    }
}
