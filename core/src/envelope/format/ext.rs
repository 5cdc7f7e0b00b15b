//! The version-2 extension after the bands: per-band guard bands, the
//! healthy-spectrum threshold and the optional rub-indicator table
//! (layout in the [module docs](super)). Parser ([`parse_ext`]), the
//! read-in-place table ([`FileIndicator`]) and the writer's part
//! ([`Extension`], [`ext_len`]).

use super::*;
use crate::envelope::spectrum::{
    validate_indicator, IndicatorCell, IndicatorSlices, IndicatorSource, MAX_CELLS,
};

/// What a version-2 file adds, for the writer ([`encode_v2`](super::encode_v2)).
#[derive(Clone, Copy, Debug)]
pub struct Extension<'a> {
    /// Guard band of each band \[m\] (file order, one per band; finite, ≥ 0;
    /// 0 = none): how much the band was widened beyond the computed
    /// response band (e.g. by the verified error of a UQ surrogate). The
    /// checks use the stored band as it is; this records its meaning.
    pub guard_bands: &'a [f64],
    /// Indicator threshold I_thr of a healthy spectrum (finite, ≥ 0; 0 =
    /// none stored: the reader's default applies).
    pub threshold: f64,
    /// The rub-indicator table, if any.
    pub indicator: Option<IndicatorSlices<'a>>,
}

/// Where the extension's parts are, after [`parse_ext`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct ExtInfo {
    /// Offset of the guard bands in the body.
    pub at: u32,
    /// Indicator cells (0 = no table).
    pub cells: u32,
}

/// Bytes of the extension for `bands` bands and `cells` cells.
pub(super) fn ext_len(bands: usize, cells: usize, w: usize) -> Option<usize> {
    let values = if cells == 0 {
        0
    } else {
        cells.checked_mul(3)?.checked_add(1)?
    };
    bands
        .checked_add(1)?
        .checked_add(values)?
        .checked_mul(w)?
        .checked_add(8)
}

/// Validates the extension of a version-2 file starting at `at` in `body`
/// (which ends where the CRC starts).
pub(super) fn parse_ext(
    body: &[u8],
    at: usize,
    width: u8,
    bands: usize,
    len: usize,
) -> Result<ExtInfo, FormatError> {
    let w = width as usize;
    let crc_at = body.len();
    let head = at.saturating_add((bands + 1) * w + 8);
    if head > crc_at {
        return Err(FormatError::Truncated {
            needed: sat32(head.saturating_add(CRC_LEN)),
            found: sat32(len),
        });
    }
    for b in 0..bands {
        let g = value_at(body, at + b * w, w).unwrap_or(f64::NAN);
        if !(g.is_finite() && g >= 0.0) {
            return Err(FormatError::BadExtension {
                index: b as u32,
                what: ValueError::GuardBand,
            });
        }
    }
    let thr = value_at(body, at + bands * w, w).unwrap_or(f64::NAN);
    if !(thr.is_finite() && thr >= 0.0) {
        return Err(FormatError::BadExtension {
            index: 0,
            what: ValueError::Threshold,
        });
    }
    let m_at = at + (bands + 1) * w;
    let cells = u32_at(body, m_at).unwrap_or(u32::MAX) as usize;
    if cells > MAX_CELLS {
        return Err(FormatError::BadCount {
            what: Count::Cells,
            found: sat32(cells),
        });
    }
    if u32_at(body, m_at + 4) != Some(0) {
        return Err(FormatError::Reserved {
            offset: (m_at + 4) as u32,
        });
    }
    let end = at.saturating_add(ext_len(bands, cells, w).unwrap_or(usize::MAX));
    if end > crc_at {
        return Err(FormatError::Truncated {
            needed: sat32(end.saturating_add(CRC_LEN)),
            found: sat32(len),
        });
    }
    if end != crc_at {
        return Err(FormatError::LengthMismatch {
            end: end as u32,
            crc_at: crc_at as u32,
        });
    }
    let info = ExtInfo {
        at: at as u32,
        cells: cells as u32,
    };
    if let Some(t) = FileIndicator::at(body, info, width, bands) {
        validate_indicator(&t)
            .map_err(|(index, what)| FormatError::BadExtension { index, what })?;
    }
    Ok(info)
}

/// The rub-indicator table of a version-2 file, read in place; an
/// [`IndicatorSource`].
#[derive(Clone, Copy, Debug)]
pub struct FileIndicator<'a> {
    /// Edges (M + 1), I_lo (M), I_hi (M) values.
    values: &'a [u8],
    width: u8,
    cells: u32,
}

impl<'a> FileIndicator<'a> {
    /// The table of a file whose extension is `info` (`None` without one).
    pub(super) fn at(body: &'a [u8], info: ExtInfo, width: u8, bands: usize) -> Option<Self> {
        if info.cells == 0 {
            return None;
        }
        let w = width as usize;
        let start = info.at as usize + (bands + 1) * w + 8;
        let n = (3 * info.cells as usize + 1) * w;
        Some(FileIndicator {
            values: body.get(start..start.checked_add(n)?)?,
            width,
            cells: info.cells,
        })
    }
}

impl IndicatorSource for FileIndicator<'_> {
    fn cell_count(&self) -> usize {
        self.cells as usize
    }
    fn cell(&self, j: usize) -> Option<IndicatorCell> {
        let m = self.cells as usize;
        if j >= m {
            return None;
        }
        let w = self.width as usize;
        let v = |k: usize| value_at(self.values, k * w, w);
        Some(IndicatorCell {
            omega_lo: v(j)?,
            omega_hi: v(j + 1)?,
            lo: v(m + 1 + j)?,
            hi: v(2 * m + 1 + j)?,
        })
    }
}
