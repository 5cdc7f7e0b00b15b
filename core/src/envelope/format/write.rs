//! The writer: [`encoded_len`] and [`encode`] into a caller buffer.

use super::*;
use crate::crc::Crc32;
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
