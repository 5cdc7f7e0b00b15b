//! The writer: [`encoded_len`] and [`encode`] into a caller buffer.

use super::ext::{ext_len, Extension};
use super::*;
use crate::crc::Crc32;
use crate::envelope::spectrum::IndicatorSource;
use crate::envelope::{BandSource, Precision, SectorSource};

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
    /// The version-2 extension (layout in the module docs).
    fn ext(&mut self, p: Precision, e: &Extension<'_>, bands: usize) {
        for b in 0..bands {
            self.value(p, e.guard_bands.get(b).copied().unwrap_or(f64::NAN));
        }
        self.value(p, e.threshold);
        let cells = e.indicator.map_or(0, |t| t.cell_count());
        self.put(&(cells as u32).to_le_bytes());
        self.put(&0u32.to_le_bytes());
        if let Some(t) = e.indicator {
            for v in t.edges.iter().chain(t.lo).chain(t.hi) {
                self.value(p, *v);
            }
        }
    }
}

/// Bytes of the version-2 file holding `bands` and `ext` (`None` on
/// overflow).
pub fn encoded_len_v2<B: BandSource>(
    precision: Precision,
    bands: &[B],
    ext: &Extension<'_>,
) -> Option<usize> {
    let cells = ext.indicator.map_or(0, |t| t.cell_count());
    encoded_len(precision, bands)?.checked_add(ext_len(
        bands.len(),
        cells,
        precision.width() as usize,
    )?)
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
    encode_impl(precision, bands, None, out)
}

/// Writes `bands` and the extension `ext` as a version-2 file into `out`,
/// which must be exactly [`encoded_len_v2`] bytes (`ext.guard_bands` one
/// per band); values are rounded to `precision`, then the file is parsed
/// back (every value validated); returns the length.
pub fn encode_v2<B: BandSource>(
    precision: Precision,
    bands: &[B],
    ext: &Extension<'_>,
    out: &mut [u8],
) -> Result<usize, FormatError> {
    if ext.guard_bands.len() != bands.len() {
        return Err(FormatError::BadExtension {
            index: sat32(ext.guard_bands.len()),
            what: ValueError::Missing,
        });
    }
    if let Some(t) = ext.indicator {
        if t.edges.len() != t.lo.len() + 1 || t.hi.len() != t.lo.len() {
            return Err(FormatError::BadExtension {
                index: sat32(t.lo.len()),
                what: ValueError::Missing,
            });
        }
        if t.lo.is_empty() || t.lo.len() > crate::envelope::spectrum::MAX_CELLS {
            return Err(FormatError::BadCount {
                what: Count::Cells,
                found: sat32(t.lo.len()),
            });
        }
    }
    encode_impl(precision, bands, Some(ext), out)
}

fn encode_impl<B: BandSource>(
    precision: Precision,
    bands: &[B],
    ext: Option<&Extension<'_>>,
    out: &mut [u8],
) -> Result<usize, FormatError> {
    if bands.is_empty() || bands.len() > MAX_BANDS {
        return Err(FormatError::BadCount {
            what: Count::Bands,
            found: sat32(bands.len()),
        });
    }
    let needed = match ext {
        None => encoded_len(precision, bands),
        Some(e) => encoded_len_v2(precision, bands, e),
    }
    .ok_or(FormatError::TooLarge { len: u32::MAX })?;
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
    let version: u16 = if ext.is_some() { 2 } else { 1 };
    o.put(&version.to_le_bytes());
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
    if let Some(e) = ext {
        o.ext(precision, e, bands.len());
    }
    let body_len = o.at;
    let mut crc = Crc32::new();
    crc.update(o.buf.get(..body_len).unwrap_or(&[]));
    o.put(&crc.finish().to_le_bytes());
    EnvelopeFile::parse(o.buf)?;
    Ok(needed)
}
