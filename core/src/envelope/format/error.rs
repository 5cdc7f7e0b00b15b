//! Why an envelope file (or an in-memory band) is rejected: [`FormatError`]
//! with the count ([`Count`]) or value ([`ValueError`]) it is about.

use super::{MAX_FILE_LEN, VERSION};
use crate::envelope::BandId;
use core::fmt;

/// Which count a [`FormatError`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Count {
    /// Bands in the file.
    Bands,
    /// Sectors (of a band, or in all).
    Sectors,
    /// Samples (of a sector, or in all).
    Samples,
    /// Cells of the rub-indicator table (version 2).
    Cells,
}

impl Count {
    const fn name(self) -> &'static str {
        match self {
            Count::Bands => "band",
            Count::Sectors => "sector",
            Count::Samples => "sample",
            Count::Cells => "indicator cell",
        }
    }
}

/// Which value of a sector is invalid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ValueError {
    /// ω0 not finite.
    Omega0,
    /// r0 not finite.
    R0,
    /// A not finite or ≤ 0.
    AScale,
    /// α not finite or |α| > 4π.
    Alpha,
    /// α not strictly increasing.
    AlphaNotIncreasing,
    /// α step ≥ π.
    AlphaStep,
    /// α span > 2π.
    AlphaSpan,
    /// ρ_lo not finite or < 0.
    RhoLo,
    /// ρ_hi not finite or < ρ_lo.
    RhoHi,
    /// Fewer values than samples (in-memory arrays of unequal length).
    Missing,
    /// A guard band not finite or < 0 (version 2).
    GuardBand,
    /// The indicator threshold not finite or < 0 (version 2).
    Threshold,
    /// An indicator cell edge not finite (version 2).
    CellOmega,
    /// Indicator cell edges not strictly increasing (version 2).
    CellNotIncreasing,
    /// I_lo not finite or < 0 (version 2).
    IndicatorLo,
    /// I_hi not finite or < I_lo (version 2).
    IndicatorHi,
}

impl ValueError {
    const fn text(self) -> &'static str {
        match self {
            ValueError::Omega0 => "omega0 is not finite",
            ValueError::R0 => "r0 is not finite",
            ValueError::AScale => "a_scale is not finite and > 0",
            ValueError::Alpha => "alpha is not finite or |alpha| > 4 pi",
            ValueError::AlphaNotIncreasing => "alpha is not strictly increasing",
            ValueError::AlphaStep => "alpha step is >= pi",
            ValueError::AlphaSpan => "alpha span is > 2 pi",
            ValueError::RhoLo => "rho_lo is not finite and >= 0",
            ValueError::RhoHi => "rho_hi is not finite and >= rho_lo",
            ValueError::Missing => "value arrays of unequal length",
            ValueError::GuardBand => "guard band is not finite and >= 0",
            ValueError::Threshold => "indicator threshold is not finite and >= 0",
            ValueError::CellOmega => "indicator cell edge is not finite",
            ValueError::CellNotIncreasing => "indicator cell edges are not strictly increasing",
            ValueError::IndicatorLo => "indicator_lo is not finite and >= 0",
            ValueError::IndicatorHi => "indicator_hi is not finite and >= indicator_lo",
        }
    }
}

/// Every way an envelope file (or an in-memory band) can be rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum FormatError {
    /// The input ends before the structure does.
    Truncated {
        /// Bytes needed.
        needed: u32,
        /// Bytes present.
        found: u32,
    },
    /// The input (or its declared length) exceeds [`MAX_FILE_LEN`].
    TooLarge {
        /// The length \[bytes\] (saturated at `u32::MAX`).
        len: u32,
    },
    /// Not an envelope file.
    BadMagic,
    /// A version this parser does not read.
    UnsupportedVersion {
        /// The file's version.
        found: u16,
    },
    /// The slice is longer than the declared length.
    TrailingBytes {
        /// Declared length.
        declared: u32,
        /// Slice length.
        found: u32,
    },
    /// CRC mismatch.
    BadCrc {
        /// CRC stored in the file.
        stored: u32,
        /// CRC of the contents.
        computed: u32,
    },
    /// Value width other than 4 or 8.
    BadValueWidth {
        /// The width byte.
        found: u8,
    },
    /// A count outside its range (bands 1..=16, sectors 1..=64, samples
    /// 2..=2^20).
    BadCount {
        /// Which count.
        what: Count,
        /// The value.
        found: u32,
    },
    /// A header total differs from the sum over the structure.
    TotalMismatch {
        /// Which total.
        what: Count,
        /// In the header.
        declared: u32,
        /// Counted.
        found: u32,
    },
    /// A reserved field is not zero.
    Reserved {
        /// Its offset.
        offset: u32,
    },
    /// A rotor or kind code that does not exist.
    BadTag {
        /// Its offset.
        offset: u32,
        /// The byte.
        found: u8,
    },
    /// Two bands with the same rotor and kind.
    DuplicateBand {
        /// The repeated id.
        id: BandId,
    },
    /// An invalid value.
    BadValue {
        /// Band index (0 for an in-memory band).
        band: u8,
        /// Sector index in the band.
        sector: u8,
        /// Sample index in the sector (0 for ω0, r0, A).
        sample: u32,
        /// What is wrong.
        what: ValueError,
    },
    /// The bands end before the CRC.
    LengthMismatch {
        /// Where the bands end.
        end: u32,
        /// Where the CRC starts.
        crc_at: u32,
    },
    /// No band with this id in the file.
    NoSuchBand {
        /// The id asked for.
        id: BandId,
    },
    /// The storage is too small.
    Capacity {
        /// Sectors or samples.
        what: Count,
        /// Needed.
        needed: u32,
        /// Available.
        capacity: u32,
    },
    /// An f64 file cannot be loaded into f32 storage (verdicts would differ
    /// from the host's).
    PrecisionLoss,
    /// An invalid value of the version-2 extension.
    BadExtension {
        /// Band index (guard bands) or cell index (indicator table).
        index: u32,
        /// What is wrong.
        what: ValueError,
    },
    /// The output buffer of `encode` has the wrong size.
    BufferSize {
        /// Needed \[bytes\].
        needed: u32,
        /// Given.
        found: u32,
    },
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FormatError::Truncated { needed, found } => {
                write!(f, "truncated: needs {needed} bytes, has {found}")
            }
            FormatError::TooLarge { len } => {
                write!(f, "too large: {len} bytes (limit {MAX_FILE_LEN})")
            }
            FormatError::BadMagic => f.write_str("not an envelope file (bad magic)"),
            FormatError::UnsupportedVersion { found } => {
                write!(
                    f,
                    "unsupported format version {found} (this reader: 1 ..= {VERSION})"
                )
            }
            FormatError::TrailingBytes { declared, found } => {
                write!(f, "{found} bytes, but the header declares {declared}")
            }
            FormatError::BadCrc { stored, computed } => write!(
                f,
                "CRC mismatch: stored {stored:#010x}, computed {computed:#010x}"
            ),
            FormatError::BadValueWidth { found } => {
                write!(f, "value width {found} (must be 4 or 8)")
            }
            FormatError::BadCount { what, found } => write!(f, "bad {} count {found}", what.name()),
            FormatError::TotalMismatch {
                what,
                declared,
                found,
            } => write!(
                f,
                "header declares {declared} {}s in all, the file has {found}",
                what.name()
            ),
            FormatError::Reserved { offset } => {
                write!(f, "reserved field at offset {offset} is not zero")
            }
            FormatError::BadTag { offset, found } => {
                write!(f, "unknown rotor/kind code {found} at offset {offset}")
            }
            FormatError::DuplicateBand { id } => write!(f, "band {id} appears twice"),
            FormatError::BadValue {
                band,
                sector,
                sample,
                what,
            } => write!(
                f,
                "band {band}, sector {sector}, sample {sample}: {}",
                what.text()
            ),
            FormatError::LengthMismatch { end, crc_at } => {
                write!(f, "bands end at {end}, but the CRC is at {crc_at}")
            }
            FormatError::NoSuchBand { id } => write!(f, "no band {id} in the file"),
            FormatError::Capacity {
                what,
                needed,
                capacity,
            } => write!(
                f,
                "storage too small: {needed} {}s needed, capacity {capacity}",
                what.name()
            ),
            FormatError::PrecisionLoss => {
                f.write_str("an f64 envelope cannot be loaded into f32 storage")
            }
            FormatError::BadExtension { index, what } => {
                write!(f, "extension entry {index}: {}", what.text())
            }
            FormatError::BufferSize { needed, found } => {
                write!(f, "output buffer has {found} bytes, needs {needed}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for FormatError {}
