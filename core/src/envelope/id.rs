//! Band identification: which rotor ([`Rotor`]), what the band describes
//! ([`Kind`]), both together ([`BandId`]), and the stored value width
//! ([`Precision`]).

use core::fmt;

/// Which rotor's amplitude a band describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Rotor {
    /// LP rotor, amplitude r_l (file code 0).
    Lp,
    /// HP rotor at the rub plane, amplitude r_h (file code 1).
    Hp,
}

impl Rotor {
    /// Both rotors, in file-code order.
    pub const ALL: [Rotor; 2] = [Rotor::Lp, Rotor::Hp];

    /// The code in the file.
    pub const fn code(self) -> u8 {
        match self {
            Rotor::Lp => 0,
            Rotor::Hp => 1,
        }
    }

    /// The rotor of a file code.
    pub const fn from_code(code: u8) -> Option<Rotor> {
        match code {
            0 => Some(Rotor::Lp),
            1 => Some(Rotor::Hp),
            _ => None,
        }
    }

    /// `"lp"` or `"hp"`.
    pub const fn name(self) -> &'static str {
        match self {
            Rotor::Lp => "lp",
            Rotor::Hp => "hp",
        }
    }
}

/// What a band describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// The response band with rub-impact at the model's clearance (file code 0).
    Rub,
    /// The healthy reference: the no-rub (linear) response band (file code 1).
    Healthy,
}

impl Kind {
    /// Both kinds, in file-code order.
    pub const ALL: [Kind; 2] = [Kind::Rub, Kind::Healthy];

    /// The code in the file.
    pub const fn code(self) -> u8 {
        match self {
            Kind::Rub => 0,
            Kind::Healthy => 1,
        }
    }

    /// The kind of a file code.
    pub const fn from_code(code: u8) -> Option<Kind> {
        match code {
            0 => Some(Kind::Rub),
            1 => Some(Kind::Healthy),
            _ => None,
        }
    }

    /// `"rub"` or `"healthy"`.
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Rub => "rub",
            Kind::Healthy => "healthy",
        }
    }
}

/// Identifies a band within a file: rotor and kind (unique per file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BandId {
    /// Whose amplitude.
    pub rotor: Rotor,
    /// Rub envelope or healthy reference.
    pub kind: Kind,
}

impl BandId {
    /// Shorthand constructor.
    pub const fn new(rotor: Rotor, kind: Kind) -> Self {
        BandId { rotor, kind }
    }
}

impl fmt::Display for BandId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}_{}", self.rotor.name(), self.kind.name())
    }
}

/// Width of the stored values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    /// IEEE-754 binary32, 4 bytes.
    F32,
    /// IEEE-754 binary64, 8 bytes.
    F64,
}

impl Precision {
    /// Bytes per value (the format's value-width byte).
    pub const fn width(self) -> u8 {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }

    /// The precision of a value-width byte.
    pub const fn from_width(width: u8) -> Option<Precision> {
        match width {
            4 => Some(Precision::F32),
            8 => Some(Precision::F64),
            _ => None,
        }
    }

    /// Rounds `v` to this precision (identity for f64).
    pub fn round(self, v: f64) -> f64 {
        match self {
            Precision::F32 => v as f32 as f64,
            Precision::F64 => v,
        }
    }

    /// `"f32"` or `"f64"`.
    pub const fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}
