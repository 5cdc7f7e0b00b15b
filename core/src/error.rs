//! Error types of the core: small `Copy` enums, never a panic.

use crate::speed::SpeedOutOfRange;
use core::fmt;

/// A field of [`crate::RotorParams`], named as in the `[rotor]` table of `rotor.toml`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Field {
    Ml,
    Mh,
    Jdl,
    Jdh,
    Jpl,
    Jph,
    L1,
    L2,
    L3,
    L4,
    L5,
    K1,
    K2,
    K3,
    Khl,
    C1,
    C2,
    C3,
    E1,
    E2,
    Kc,
    Delta,
    Mu,
    Lam,
    G,
}

impl Field {
    /// Every field, in `rotor.toml` order.
    pub const ALL: [Field; 25] = [
        Field::Ml,
        Field::Mh,
        Field::Jdl,
        Field::Jdh,
        Field::Jpl,
        Field::Jph,
        Field::L1,
        Field::L2,
        Field::L3,
        Field::L4,
        Field::L5,
        Field::K1,
        Field::K2,
        Field::K3,
        Field::Khl,
        Field::C1,
        Field::C2,
        Field::C3,
        Field::E1,
        Field::E2,
        Field::Kc,
        Field::Delta,
        Field::Mu,
        Field::Lam,
        Field::G,
    ];

    /// The key of this field in the `[rotor]` table (case-sensitive).
    pub const fn name(self) -> &'static str {
        match self {
            Field::Ml => "ml",
            Field::Mh => "mh",
            Field::Jdl => "Jdl",
            Field::Jdh => "Jdh",
            Field::Jpl => "Jpl",
            Field::Jph => "Jph",
            Field::L1 => "L1",
            Field::L2 => "L2",
            Field::L3 => "L3",
            Field::L4 => "L4",
            Field::L5 => "L5",
            Field::K1 => "K1",
            Field::K2 => "K2",
            Field::K3 => "K3",
            Field::Khl => "Khl",
            Field::C1 => "C1",
            Field::C2 => "C2",
            Field::C3 => "C3",
            Field::E1 => "e1",
            Field::E2 => "e2",
            Field::Kc => "Kc",
            Field::Delta => "delta",
            Field::Mu => "mu",
            Field::Lam => "lam",
            Field::G => "g",
        }
    }

    /// Looks a field up by its `[rotor]` key (exact, case-sensitive).
    pub fn from_name(name: &str) -> Option<Field> {
        Field::ALL.iter().copied().find(|f| f.name() == name)
    }
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a parameter value was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Requirement {
    /// Must be finite and > 0.
    Positive,
    /// Must be finite and ≥ 0.
    NonNegative,
    /// Must be finite.
    Finite,
}

impl fmt::Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Requirement::Positive => "must be finite and > 0",
            Requirement::NonNegative => "must be finite and >= 0",
            Requirement::Finite => "must be finite",
        })
    }
}

/// Every failure of the core.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A rotor parameter is non-finite or non-physical.
    InvalidParameter {
        /// Which field.
        field: Field,
        /// The rejected value.
        value: f64,
        /// What it must satisfy.
        requirement: Requirement,
    },
    /// The speed ratio λ is outside the range in which the compile-time
    /// harmonic set (|k1|+|k2| ≤ Nh, k1 + λ k2 > 0) is valid: 1 < λ < `max`.
    SpeedRatioOutOfRange {
        /// The rejected λ.
        lambda: f64,
        /// Exclusive upper bound for this Nh (`f64::INFINITY` if none).
        max: f64,
    },
    /// The LP speed ω1 is non-finite, negative or above [`OMEGA_MAX`](crate::speed::OMEGA_MAX).
    SpeedOutOfRange {
        /// The rejected ω1 [rad/s].
        omega1: f64,
    },
    /// The linear dynamic stiffness of one harmonic is singular (e.g. an
    /// undamped resonance exactly on a harmonic frequency).
    SingularReceptance {
        /// Index of the harmonic in the harmonic set (0 = constant term).
        harmonic: u16,
    },
    /// The Newton Jacobian is singular (zero pivot) at this iteration.
    SingularJacobian {
        /// Newton iteration (0-based).
        iteration: u16,
    },
    /// A residual, Jacobian or update became NaN or infinite.
    NonFinite {
        /// Newton iteration (0-based).
        iteration: u16,
    },
    /// Newton did not meet the tolerance within the iteration cap.
    NoConvergence {
        /// Iterations performed.
        iterations: u16,
        /// Last ‖ΔX‖∞.
        step_norm: f64,
        /// Last ‖g‖∞.
        residual_norm: f64,
    },
    /// A caller-supplied buffer has the wrong length.
    BufferSize {
        /// Needed length.
        expected: u32,
        /// Given length.
        found: u32,
    },
    /// A solver option is outside its documented range.
    InvalidOption {
        /// The option's name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::InvalidParameter {
                field,
                value,
                requirement,
            } => write!(f, "parameter `{field}` = {value}: {requirement}"),
            Error::SpeedRatioOutOfRange { lambda, max } => write!(
                f,
                "parameter `lam` = {lambda}: the harmonic set needs 1 < lam < {max} for this Nh"
            ),
            Error::SpeedOutOfRange { omega1 } => fmt::Display::fmt(&SpeedOutOfRange { omega1 }, f),
            Error::SingularReceptance { harmonic } => write!(
                f,
                "linear dynamic stiffness of harmonic #{harmonic} is singular"
            ),
            Error::SingularJacobian { iteration } => {
                write!(f, "Newton Jacobian is singular at iteration {iteration}")
            }
            Error::NonFinite { iteration } => {
                write!(f, "non-finite value in Newton iteration {iteration}")
            }
            Error::NoConvergence {
                iterations,
                step_norm,
                residual_norm,
            } => write!(
                f,
                "Newton did not converge in {iterations} iterations (|dX|inf = {step_norm:e}, |g|inf = {residual_norm:e})"
            ),
            Error::BufferSize { expected, found } => {
                write!(f, "buffer has length {found}, expected {expected}")
            }
            Error::InvalidOption { name, value } => {
                write!(f, "option `{name}` = {value} is out of range")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Error {}
