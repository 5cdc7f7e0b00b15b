//! The binary envelope format, version 1: parser (full validation, no
//! copy), read-in-place views, and a writer into a caller buffer.
//!
//! All integers and values are **little-endian**; values are IEEE-754 f32
//! or f64 (one width per file, `W` = 4 or 8 bytes). Offsets in bytes.
//!
//! ```text
//! header (24 bytes)
//!   0  [u8; 4] magic "DREV"
//!   4  u16     version = 1
//!   6  u8      W: value width, 4 (f32) or 8 (f64)
//!   7  u8      B: band count, 1 ..= 16
//!   8  u32     L: file length in bytes, CRC included
//!  12  u32     total sector count (all bands)
//!  16  u32     total sample count (all sectors of all bands)
//!  20  u32     reserved, 0
//! band, B times
//!   0  u8      rotor: 0 = LP (r_l), 1 = HP (r_h)
//!   1  u8      kind: 0 = rub envelope, 1 = healthy (no-rub) reference
//!   2  u16     S: sector count, 1 ..= 64
//!   4  u32     reserved, 0
//!   sector, S times
//!     0  u32     n: sample count, 2 ..= 1 048 576
//!     4  u32     reserved, 0
//!     8  W       ω0 \[rad/s\]
//!    +W  W       r0 \[m\]
//!   +2W  W       A (a_scale) [rad/s per m], > 0
//!   +3W  W × n   α_j \[rad\]: strictly increasing, |α| ≤ 4π, steps < π, span ≤ 2π
//!        W × n   ρ_lo,j \[rad/s\]: ≥ 0
//!        W × n   ρ_hi,j \[rad/s\]: ≥ ρ_lo,j
//! trailer
//!  L−4 u32     CRC-32/ISO-HDLC of bytes 0 .. L−4
//! ```
//!
//! A sector takes 8 + (3 + 3n)·W bytes, a band 8 + Σ sectors; the bands
//! must end exactly at L − 4, (rotor, kind) is unique, all values finite.
//! Validation order: length ≥ 28, magic, version, L vs the slice length
//! (and ≤ 64 MiB), CRC, then header fields and the structure with every
//! value. Any violation is a [`FormatError`]; parsing never panics and never
//! reads outside the slice (every read is a checked `get`).

use super::crc::{crc32, Crc32};
use super::{
    validate_sector, BandId, BandSource, Kind, Precision, Rotor, SamplePoint, SectorParams,
    SectorSource,
};
use core::fmt;

/// The magic bytes.
pub const MAGIC: [u8; 4] = *b"DREV";
/// The format version this parser reads and the writer writes.
pub const VERSION: u16 = 1;
/// File header length.
pub const HEADER_LEN: usize = 24;
/// Band header length.
pub const BAND_HEADER_LEN: usize = 8;
/// Sector header length (before the values).
pub const SECTOR_HEADER_LEN: usize = 8;
/// CRC trailer length.
pub const CRC_LEN: usize = 4;
/// Most bands in a file.
pub const MAX_BANDS: usize = 16;
/// Most sectors in a band.
pub const MAX_SECTORS: usize = 64;
/// Fewest samples in a sector.
pub const MIN_SAMPLES: usize = 2;
/// Most samples in a sector.
pub const MAX_SAMPLES: usize = 1 << 20;
/// Largest file accepted \[bytes\].
pub const MAX_FILE_LEN: usize = 64 << 20;

/// Which count a [`FormatError`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Count {
    /// Bands in the file.
    Bands,
    /// Sectors (of a band, or in all).
    Sectors,
    /// Samples (of a sector, or in all).
    Samples,
}

impl Count {
    const fn name(self) -> &'static str {
        match self {
            Count::Bands => "band",
            Count::Sectors => "sector",
            Count::Samples => "sample",
        }
    }
}

/// Which value of a sector is invalid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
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
        }
    }
}

/// Every way an envelope file (or an in-memory band) can be rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
    /// The output buffer of [`encode`] has the wrong size.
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
                    "unsupported format version {found} (this reader: {VERSION})"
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
            FormatError::BufferSize { needed, found } => {
                write!(f, "output buffer has {found} bytes, needs {needed}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for FormatError {}

// ---------------------------------------------------------------------------
// Checked little-endian reads
// ---------------------------------------------------------------------------

fn u8_at(b: &[u8], at: usize) -> Option<u8> {
    b.get(at).copied()
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    let s = b.get(at..at.checked_add(2)?)?;
    Some(u16::from_le_bytes(s.try_into().ok()?))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    let s = b.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(s.try_into().ok()?))
}

#[inline]
fn value_at(b: &[u8], at: usize, width: usize) -> Option<f64> {
    if width == 8 {
        let s = b.get(at..at.checked_add(8)?)?;
        Some(f64::from_le_bytes(s.try_into().ok()?))
    } else {
        let s = b.get(at..at.checked_add(4)?)?;
        Some(f32::from_le_bytes(s.try_into().ok()?) as f64)
    }
}

fn sat32(v: usize) -> u32 {
    if v > u32::MAX as usize {
        u32::MAX
    } else {
        v as u32
    }
}

/// Bytes of a sector with `n` samples and value width `w` (`None` on
/// overflow).
pub fn sector_len(n: usize, width: usize) -> Option<usize> {
    n.checked_add(1)?
        .checked_mul(3)?
        .checked_mul(width)?
        .checked_add(SECTOR_HEADER_LEN)
}

// ---------------------------------------------------------------------------
// Views
// ---------------------------------------------------------------------------

/// A validated envelope file, read in place (zero copy).
#[derive(Clone, Copy, Debug)]
pub struct EnvelopeFile<'a> {
    /// Header and bands (CRC excluded).
    body: &'a [u8],
    width: u8,
    bands: u8,
    sectors: u32,
    samples: u32,
}

/// One band of a validated file, read in place; a [`BandSource`].
#[derive(Clone, Copy, Debug)]
pub struct FileBand<'a> {
    /// From the band header to the end of its last sector.
    data: &'a [u8],
    width: u8,
    id: BandId,
    sectors: u16,
}

/// One sector of a validated file, read in place; a [`SectorSource`].
#[derive(Clone, Copy, Debug)]
pub struct FileSector<'a> {
    params: SectorParams,
    /// The 3n values after the origin.
    values: &'a [u8],
    width: u8,
    n: u32,
}

impl<'a> EnvelopeFile<'a> {
    /// Validates `bytes` completely (see the [module docs](self)).
    pub fn parse(bytes: &'a [u8]) -> Result<Self, FormatError> {
        let len = bytes.len();
        if len > MAX_FILE_LEN {
            return Err(FormatError::TooLarge { len: sat32(len) });
        }
        let min = HEADER_LEN + CRC_LEN;
        if len < min {
            // Even a short input must at least look like ours to be "truncated".
            if len >= 4 && bytes.get(..4) != Some(&MAGIC[..]) {
                return Err(FormatError::BadMagic);
            }
            return Err(FormatError::Truncated {
                needed: min as u32,
                found: len as u32,
            });
        }
        if bytes.get(..4) != Some(&MAGIC[..]) {
            return Err(FormatError::BadMagic);
        }
        let version = u16_at(bytes, 4).unwrap_or(0);
        if version != VERSION {
            return Err(FormatError::UnsupportedVersion { found: version });
        }
        let declared = u32_at(bytes, 8).unwrap_or(0) as usize;
        if declared > MAX_FILE_LEN {
            return Err(FormatError::TooLarge {
                len: sat32(declared),
            });
        }
        if declared > len {
            return Err(FormatError::Truncated {
                needed: sat32(declared),
                found: len as u32,
            });
        }
        if declared < len {
            return Err(FormatError::TrailingBytes {
                declared: declared as u32,
                found: len as u32,
            });
        }
        let crc_at = len - CRC_LEN;
        let body = bytes.get(..crc_at).unwrap_or(&[]);
        let stored = u32_at(bytes, crc_at).unwrap_or(0);
        let computed = crc32(body);
        if stored != computed {
            return Err(FormatError::BadCrc { stored, computed });
        }

        let width = u8_at(body, 6).unwrap_or(0);
        if Precision::from_width(width).is_none() {
            return Err(FormatError::BadValueWidth { found: width });
        }
        let bands = u8_at(body, 7).unwrap_or(0);
        if !(1..=MAX_BANDS).contains(&(bands as usize)) {
            return Err(FormatError::BadCount {
                what: Count::Bands,
                found: bands as u32,
            });
        }
        let sectors_declared = u32_at(body, 12).unwrap_or(0);
        let samples_declared = u32_at(body, 16).unwrap_or(0);
        if u32_at(body, 20) != Some(0) {
            return Err(FormatError::Reserved { offset: 20 });
        }

        let w = width as usize;
        let mut at = HEADER_LEN;
        let mut seen: [Option<BandId>; MAX_BANDS] = [None; MAX_BANDS];
        let mut sector_total: usize = 0;
        let mut sample_total: usize = 0;
        for bi in 0..bands as usize {
            let need = at + BAND_HEADER_LEN;
            if need > crc_at {
                return Err(FormatError::Truncated {
                    needed: sat32(need + CRC_LEN),
                    found: len as u32,
                });
            }
            let rotor_code = u8_at(body, at).unwrap_or(u8::MAX);
            let rotor = Rotor::from_code(rotor_code).ok_or(FormatError::BadTag {
                offset: at as u32,
                found: rotor_code,
            })?;
            let kind_code = u8_at(body, at + 1).unwrap_or(u8::MAX);
            let kind = Kind::from_code(kind_code).ok_or(FormatError::BadTag {
                offset: (at + 1) as u32,
                found: kind_code,
            })?;
            let id = BandId { rotor, kind };
            if seen.iter().flatten().any(|&s| s == id) {
                return Err(FormatError::DuplicateBand { id });
            }
            if let Some(slot) = seen.get_mut(bi) {
                *slot = Some(id);
            }
            let ns = u16_at(body, at + 2).unwrap_or(0) as usize;
            if !(1..=MAX_SECTORS).contains(&ns) {
                return Err(FormatError::BadCount {
                    what: Count::Sectors,
                    found: ns as u32,
                });
            }
            if u32_at(body, at + 4) != Some(0) {
                return Err(FormatError::Reserved {
                    offset: (at + 4) as u32,
                });
            }
            at += BAND_HEADER_LEN;
            for si in 0..ns {
                let need = at + SECTOR_HEADER_LEN;
                if need > crc_at {
                    return Err(FormatError::Truncated {
                        needed: sat32(need + CRC_LEN),
                        found: len as u32,
                    });
                }
                let n = u32_at(body, at).unwrap_or(0) as usize;
                if !(MIN_SAMPLES..=MAX_SAMPLES).contains(&n) {
                    return Err(FormatError::BadCount {
                        what: Count::Samples,
                        found: n as u32,
                    });
                }
                if u32_at(body, at + 4) != Some(0) {
                    return Err(FormatError::Reserved {
                        offset: (at + 4) as u32,
                    });
                }
                // n ≤ 2^20 and w ≤ 8: no overflow; checked anyway.
                let size = sector_len(n, w).unwrap_or(usize::MAX);
                let end = at.saturating_add(size);
                if end > crc_at {
                    return Err(FormatError::Truncated {
                        needed: sat32(end.saturating_add(CRC_LEN)),
                        found: len as u32,
                    });
                }
                let sector = FileSector::at(body.get(at..end).unwrap_or(&[]), width, n).ok_or(
                    FormatError::Truncated {
                        needed: sat32(end + CRC_LEN),
                        found: len as u32,
                    },
                )?;
                validate_sector(&sector).map_err(|(sample, what)| FormatError::BadValue {
                    band: bi as u8,
                    sector: si as u8,
                    sample,
                    what,
                })?;
                sector_total += 1;
                sample_total += n;
                at = end;
            }
        }
        if at != crc_at {
            return Err(FormatError::LengthMismatch {
                end: at as u32,
                crc_at: crc_at as u32,
            });
        }
        if sectors_declared as usize != sector_total {
            return Err(FormatError::TotalMismatch {
                what: Count::Sectors,
                declared: sectors_declared,
                found: sat32(sector_total),
            });
        }
        if samples_declared as usize != sample_total {
            return Err(FormatError::TotalMismatch {
                what: Count::Samples,
                declared: samples_declared,
                found: sat32(sample_total),
            });
        }
        Ok(EnvelopeFile {
            body,
            width,
            bands,
            sectors: sectors_declared,
            samples: samples_declared,
        })
    }

    /// Value precision of the file.
    pub fn precision(&self) -> Precision {
        Precision::from_width(self.width).unwrap_or(Precision::F64)
    }

    /// Number of bands.
    pub fn band_count(&self) -> usize {
        self.bands as usize
    }

    /// Sectors of all bands.
    pub fn sector_total(&self) -> usize {
        self.sectors as usize
    }

    /// Samples of all sectors of all bands.
    pub fn sample_total(&self) -> usize {
        self.samples as usize
    }

    /// Band `i` (file order).
    pub fn band(&self, i: usize) -> Option<FileBand<'a>> {
        let w = self.width as usize;
        let mut at = HEADER_LEN;
        for bi in 0..self.bands as usize {
            let rotor = Rotor::from_code(u8_at(self.body, at)?)?;
            let kind = Kind::from_code(u8_at(self.body, at + 1)?)?;
            let ns = u16_at(self.body, at + 2)?;
            let mut end = at + BAND_HEADER_LEN;
            for _ in 0..ns {
                let n = u32_at(self.body, end)? as usize;
                end = end.checked_add(sector_len(n, w)?)?;
            }
            if bi == i {
                return Some(FileBand {
                    data: self.body.get(at..end)?,
                    width: self.width,
                    id: BandId { rotor, kind },
                    sectors: ns,
                });
            }
            at = end;
        }
        None
    }

    /// The band with this id.
    pub fn find(&self, id: BandId) -> Option<FileBand<'a>> {
        (0..self.band_count())
            .filter_map(|i| self.band(i))
            .find(|b| b.id == id)
    }

    /// The ids of all bands, in file order (unused slots `None`).
    pub fn ids(&self) -> [Option<BandId>; MAX_BANDS] {
        let mut out = [None; MAX_BANDS];
        for (i, slot) in out.iter_mut().enumerate().take(self.band_count()) {
            *slot = self.band(i).map(|b| b.id);
        }
        out
    }
}

impl<'a> FileBand<'a> {
    /// Samples of all sectors of this band.
    pub fn sample_total(&self) -> usize {
        (0..self.sector_count())
            .filter_map(|k| self.sector(k))
            .map(|s| s.len())
            .sum()
    }

    /// Value precision.
    pub fn precision(&self) -> Precision {
        Precision::from_width(self.width).unwrap_or(Precision::F64)
    }
}

impl<'a> FileSector<'a> {
    /// The sector whose bytes (header included) are `b`.
    fn at(b: &'a [u8], width: u8, n: usize) -> Option<Self> {
        let w = width as usize;
        let params = SectorParams {
            omega0: value_at(b, SECTOR_HEADER_LEN, w)?,
            r0: value_at(b, SECTOR_HEADER_LEN + w, w)?,
            a_scale: value_at(b, SECTOR_HEADER_LEN + 2 * w, w)?,
        };
        let start = SECTOR_HEADER_LEN + 3 * w;
        let values = b.get(start..start.checked_add(n.checked_mul(3 * w)?)?)?;
        Some(FileSector {
            params,
            values,
            width,
            n: n as u32,
        })
    }
}

impl SectorSource for FileSector<'_> {
    fn params(&self) -> SectorParams {
        self.params
    }
    fn len(&self) -> usize {
        self.n as usize
    }
    #[inline]
    fn sample(&self, j: usize) -> Option<SamplePoint> {
        let n = self.n as usize;
        if j >= n {
            return None;
        }
        let w = self.width as usize;
        Some(SamplePoint {
            alpha: value_at(self.values, j * w, w)?,
            rho_lo: value_at(self.values, (n + j) * w, w)?,
            rho_hi: value_at(self.values, (2 * n + j) * w, w)?,
        })
    }
}

impl<'a> BandSource for FileBand<'a> {
    type Sector<'s>
        = FileSector<'a>
    where
        Self: 's;
    fn id(&self) -> BandId {
        self.id
    }
    fn sector_count(&self) -> usize {
        self.sectors as usize
    }
    fn sector(&self, k: usize) -> Option<FileSector<'a>> {
        if k >= self.sectors as usize {
            return None;
        }
        let w = self.width as usize;
        let mut at = BAND_HEADER_LEN;
        for _ in 0..k {
            let n = u32_at(self.data, at)? as usize;
            at = at.checked_add(sector_len(n, w)?)?;
        }
        let n = u32_at(self.data, at)? as usize;
        let end = at.checked_add(sector_len(n, w)?)?;
        FileSector::at(self.data.get(at..end)?, self.width, n)
    }
}

// ---------------------------------------------------------------------------
// Writer
// ---------------------------------------------------------------------------

/// Bytes of the file holding `bands` (`None` on overflow). The precision
/// does not change the structure, only the width.
pub fn encoded_len<B: BandSource>(precision: Precision, bands: &[B]) -> Option<usize> {
    let w = precision.width() as usize;
    let mut len = HEADER_LEN + CRC_LEN;
    for b in bands {
        len = len.checked_add(BAND_HEADER_LEN)?;
        for k in 0..b.sector_count() {
            let s = b.sector(k)?;
            len = len.checked_add(sector_len(s.len(), w)?)?;
        }
    }
    Some(len)
}

struct Out<'o> {
    buf: &'o mut [u8],
    at: usize,
}

impl Out<'_> {
    fn put(&mut self, bytes: &[u8]) {
        let end = self.at + bytes.len();
        if let Some(dst) = self.buf.get_mut(self.at..end) {
            dst.copy_from_slice(bytes);
        }
        self.at = end;
    }
    fn value(&mut self, precision: Precision, v: f64) {
        match precision {
            Precision::F32 => self.put(&(v as f32).to_le_bytes()),
            Precision::F64 => self.put(&v.to_le_bytes()),
        }
    }
}

/// Writes `bands` as a version-1 file into `out`, which must be exactly
/// [`encoded_len`] bytes; values are rounded to `precision`. The result is
/// then parsed back ([`EnvelopeFile::parse`]), so whatever `encode` accepts
/// a reader accepts too; returns the length.
pub fn encode<B: BandSource>(
    precision: Precision,
    bands: &[B],
    out: &mut [u8],
) -> Result<usize, FormatError> {
    if bands.is_empty() || bands.len() > MAX_BANDS {
        return Err(FormatError::BadCount {
            what: Count::Bands,
            found: sat32(bands.len()),
        });
    }
    let needed = encoded_len(precision, bands).ok_or(FormatError::TooLarge { len: u32::MAX })?;
    if needed > MAX_FILE_LEN {
        return Err(FormatError::TooLarge { len: sat32(needed) });
    }
    if out.len() != needed {
        return Err(FormatError::BufferSize {
            needed: sat32(needed),
            found: sat32(out.len()),
        });
    }
    let mut sectors = 0usize;
    let mut samples = 0usize;
    for b in bands {
        let ns = b.sector_count();
        if !(1..=MAX_SECTORS).contains(&ns) {
            return Err(FormatError::BadCount {
                what: Count::Sectors,
                found: sat32(ns),
            });
        }
        sectors += ns;
        for k in 0..ns {
            let n = b.sector(k).map(|s| s.len()).unwrap_or(0);
            if !(MIN_SAMPLES..=MAX_SAMPLES).contains(&n) {
                return Err(FormatError::BadCount {
                    what: Count::Samples,
                    found: sat32(n),
                });
            }
            samples += n;
        }
    }
    let mut o = Out { buf: out, at: 0 };
    o.put(&MAGIC);
    o.put(&VERSION.to_le_bytes());
    o.put(&[precision.width(), bands.len() as u8]);
    o.put(&(needed as u32).to_le_bytes());
    o.put(&(sectors as u32).to_le_bytes());
    o.put(&(samples as u32).to_le_bytes());
    o.put(&0u32.to_le_bytes());
    for b in bands {
        let id = b.id();
        o.put(&[id.rotor.code(), id.kind.code()]);
        o.put(&(b.sector_count() as u16).to_le_bytes());
        o.put(&0u32.to_le_bytes());
        for k in 0..b.sector_count() {
            let Some(s) = b.sector(k) else { continue };
            let n = s.len();
            let p = s.params();
            o.put(&(n as u32).to_le_bytes());
            o.put(&0u32.to_le_bytes());
            o.value(precision, p.omega0);
            o.value(precision, p.r0);
            o.value(precision, p.a_scale);
            for j in 0..n {
                o.value(precision, s.sample(j).map_or(f64::NAN, |q| q.alpha));
            }
            for j in 0..n {
                o.value(precision, s.sample(j).map_or(f64::NAN, |q| q.rho_lo));
            }
            for j in 0..n {
                o.value(precision, s.sample(j).map_or(f64::NAN, |q| q.rho_hi));
            }
        }
    }
    let body_len = o.at;
    let mut crc = Crc32::new();
    crc.update(o.buf.get(..body_len).unwrap_or(&[]));
    o.put(&crc.finish().to_le_bytes());
    EnvelopeFile::parse(o.buf)?;
    Ok(needed)
}
