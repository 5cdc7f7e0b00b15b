//! The binary envelope format, versions 1 and 2: parser (full validation,
//! no copy), read-in-place views, and a writer into a caller buffer.
//!
//! All integers and values are **little-endian**; values are IEEE-754 f32
//! or f64 (one width per file, `W` = 4 or 8 bytes). Offsets in bytes.
//!
//! ```text
//! header (24 bytes)
//!   0  [u8; 4] magic "DREV"
//!   4  u16     version = 1 or 2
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
//! extension (version 2 only), right after the last band
//!   W × B       guard band g_b \[m\] of band b (file order): finite, ≥ 0, 0 = none
//!   W           I_thr: rub-indicator threshold of a healthy spectrum: finite, ≥ 0, 0 = none
//!   u32         M: rub-indicator cells, 0 ..= 4096 (0 = no table; then nothing follows)
//!   u32         reserved, 0
//!   W × (M+1)   cell edges ω_0 < ω_1 < … < ω_M \[rad/s\], finite
//!   W × M       I_lo,j ≥ 0: smallest predicted rub indicator in cell j = [ω_j, ω_j+1]
//!   W × M       I_hi,j ≥ I_lo,j: largest
//! trailer
//!  L−4 u32     CRC-32/ISO-HDLC of bytes 0 .. L−4
//! ```
//!
//! A sector takes 8 + (3 + 3n)·W bytes, a band 8 + Σ sectors; the bands
//! (and in version 2 the extension, `(B + 1 + 3M + [M > 0])·W + 8` bytes)
//! must end exactly at L − 4, (rotor, kind) is unique, all values finite.
//! Validation order: length ≥ 28, magic, version, L vs the slice length
//! (and ≤ 64 MiB), CRC, then header fields and the structure with every
//! value. Any violation is a [`FormatError`]; parsing never panics and never
//! reads outside the slice (every read is a checked `get`).
//!
//! **Version 2** keeps version 1's layout up to the last band and adds the
//! extension: a **guard band** per band (how much the band was widened
//! beyond the computed response band, e.g. by the verified error of a UQ
//! surrogate — information for the reader; the checks use the stored band
//! as it is) and the predicted **rub indicator** per speed cell with the
//! healthy-spectrum threshold ([`crate::envelope::spectrum`]). The parser
//! reads both versions (a version-1 file has no guard bands, threshold or
//! table); [`encode`] writes version 1, [`encode_v2`] version 2.

mod error;
mod ext;
mod read;
mod write;

pub use error::{Count, FormatError, ValueError};
pub use ext::{Extension, FileIndicator};
pub use read::{EnvelopeFile, FileBand, FileSector};
pub use write::{encode, encode_v2, encoded_len, encoded_len_v2};

/// The magic bytes.
pub const MAGIC: [u8; 4] = *b"DREV";
/// The newest format version: the parser reads 1 ..= `VERSION`;
/// [`encode`] writes 1, [`encode_v2`] writes 2.
pub const VERSION: u16 = 2;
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
