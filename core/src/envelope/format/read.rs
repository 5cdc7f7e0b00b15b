//! The parser ([`EnvelopeFile::parse`], full validation, no copy) and the
//! read-in-place views of a file, its bands and sectors.

use super::ext::{parse_ext, ExtInfo, FileIndicator};
use super::*;
use crate::crc::crc32;
use crate::envelope::{
    validate_sector, BandId, BandSource, Kind, Precision, Rotor, SamplePoint, SectorParams,
    SectorSource,
};

/// A validated envelope file, read in place (zero copy).
#[derive(Clone, Copy, Debug)]
pub struct EnvelopeFile<'a> {
    /// Header and bands (CRC excluded).
    body: &'a [u8],
    version: u16,
    /// The version-2 extension (`None` in version 1).
    ext: Option<ExtInfo>,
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
    /// Validates `bytes` completely (see the [module docs](super)).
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
        if !(1..=VERSION).contains(&version) {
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
        let ext = if version >= 2 {
            Some(parse_ext(body, at, width, bands as usize, len)?)
        } else {
            None
        };
        if ext.is_none() && at != crc_at {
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
            version,
            ext,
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

    /// The file's format version (1 or 2).
    pub fn version(&self) -> u16 {
        self.version
    }

    /// Guard band of band `i` \[m\] (0 in version 1 and past the end).
    pub fn guard_band(&self, i: usize) -> f64 {
        let (Some(e), true) = (self.ext, i < self.band_count()) else {
            return 0.0;
        };
        let w = self.width as usize;
        value_at(self.body, e.at as usize + i * w, w).unwrap_or(0.0)
    }

    /// The stored rub-indicator threshold of a healthy spectrum (`None` in
    /// version 1 or when 0 = none is stored).
    pub fn indicator_threshold(&self) -> Option<f64> {
        let e = self.ext?;
        let w = self.width as usize;
        let t = value_at(self.body, e.at as usize + self.band_count() * w, w)?;
        (t > 0.0).then_some(t)
    }

    /// The rub-indicator table (`None` in version 1 or without one).
    pub fn indicator(&self) -> Option<FileIndicator<'a>> {
        FileIndicator::at(self.body, self.ext?, self.width, self.band_count())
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
