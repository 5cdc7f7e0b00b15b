//! Band identification: which rotor ([`Rotor`]), what the band describes
//! ([`Kind`]), both together ([`BandId`]), and the stored value width
//! ([`Precision`]).

use core::fmt;

/// Which rotor's amplitude a band describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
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

    /// Parses `hp_rub`, `lp_healthy`, … (the [`Display`](fmt::Display) form,
    /// `<rotor>_<kind>` with the names of [`Rotor::name`] and [`Kind::name`]).
    pub fn from_name(name: &str) -> Option<BandId> {
        let (r, k) = name.split_once('_')?;
        let rotor = Rotor::ALL.into_iter().find(|x| x.name() == r)?;
        let kind = Kind::ALL.into_iter().find(|x| x.name() == k)?;
        Some(BandId { rotor, kind })
    }
}

/// With the `serde` feature a [`BandId`] is the string of its `Display`
/// (`"hp_rub"`), as in the host's JSON documents.
#[cfg(feature = "serde")]
impl serde::Serialize for BandId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for BandId {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Name;
        impl serde::de::Visitor<'_> for Name {
            type Value = BandId;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a band id such as \"hp_rub\" or \"lp_healthy\"")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<BandId, E> {
                BandId::from_name(v)
                    .ok_or_else(|| E::invalid_value(serde::de::Unexpected::Str(v), &self))
            }
        }
        d.deserialize_str(Name)
    }
}

impl fmt::Display for BandId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}_{}", self.rotor.name(), self.kind.name())
    }
}

/// Width of the stored values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_id_names_round_trip() {
        for rotor in Rotor::ALL {
            for kind in Kind::ALL {
                let id = BandId::new(rotor, kind);
                let mut buf = [0u8; 16];
                let mut w = Buf(&mut buf, 0);
                fmt::write(&mut w, format_args!("{id}")).unwrap();
                let n = w.1;
                let text = core::str::from_utf8(&buf[..n]).unwrap();
                assert_eq!(BandId::from_name(text), Some(id), "{text}");
            }
        }
        for bad in ["", "hp", "hp_", "_rub", "HP_rub", "hp_rub_", "mp_rub"] {
            assert_eq!(BandId::from_name(bad), None, "{bad}");
        }
    }

    struct Buf<'a>(&'a mut [u8], usize);
    impl fmt::Write for Buf<'_> {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            let end = self.1 + s.len();
            self.0
                .get_mut(self.1..end)
                .ok_or(fmt::Error)?
                .copy_from_slice(s.as_bytes());
            self.1 = end;
            Ok(())
        }
    }
}
