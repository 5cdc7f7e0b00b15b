//! The envelope data in plain `Vec`s and the binary file (through the
//! core's [`dualrub_core::envelope::format`]).

use std::path::Path;

use dualrub_core::envelope::{
    self as env, format, BandId, BandSource, EnvelopeFile, Extension, IndicatorSlices,
    IndicatorSource, Kind, Precision, Rotor, SamplePoint, SectorParams, SectorSource, Verdict,
};
use serde::{Deserialize, Serialize};

use crate::error::HostError;
use crate::pai::PolarSector;

/// One sector (polar origin and its samples) in plain arrays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SectorData {
    /// Origin speed ω0 \[rad/s\].
    pub omega0: f64,
    /// Origin amplitude r0 \[m\].
    pub r0: f64,
    /// Amplitude factor A [rad/s per m].
    pub a_scale: f64,
    /// Angle samples α_j \[rad\], strictly increasing.
    pub alpha: Vec<f64>,
    /// Lower radii ρ_lo(α_j) \[rad/s\].
    pub rho_lo: Vec<f64>,
    /// Upper radii ρ_hi(α_j) \[rad/s\].
    pub rho_hi: Vec<f64>,
}

impl SectorData {
    /// The origin.
    pub fn params(&self) -> SectorParams {
        SectorParams {
            omega0: self.omega0,
            r0: self.r0,
            a_scale: self.a_scale,
        }
    }

    fn rounded(&self, p: Precision) -> SectorData {
        let r = |v: &Vec<f64>| v.iter().map(|&x| p.round(x)).collect();
        SectorData {
            omega0: p.round(self.omega0),
            r0: p.round(self.r0),
            a_scale: p.round(self.a_scale),
            alpha: r(&self.alpha),
            rho_lo: r(&self.rho_lo),
            rho_hi: r(&self.rho_hi),
        }
    }
}

impl From<PolarSector> for SectorData {
    fn from(s: PolarSector) -> Self {
        SectorData {
            omega0: s.origin.omega0,
            r0: s.origin.r0,
            a_scale: s.origin.a_scale,
            alpha: s.alpha,
            rho_lo: s.rho_lo,
            rho_hi: s.rho_hi,
        }
    }
}

impl SectorSource for &SectorData {
    fn params(&self) -> SectorParams {
        SectorData::params(self)
    }
    fn len(&self) -> usize {
        self.alpha.len()
    }
    fn sample(&self, j: usize) -> Option<SamplePoint> {
        Some(SamplePoint {
            alpha: *self.alpha.get(j)?,
            rho_lo: *self.rho_lo.get(j)?,
            rho_hi: *self.rho_hi.get(j)?,
        })
    }
}

/// One band (rotor, kind, sectors) in plain arrays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandData {
    /// Rotor and kind.
    #[serde(with = "band_id_serde")]
    pub id: BandId,
    /// The sectors, in order.
    pub sectors: Vec<SectorData>,
}

impl BandSource for BandData {
    type Sector<'s> = &'s SectorData;
    fn id(&self) -> BandId {
        self.id
    }
    fn sector_count(&self) -> usize {
        self.sectors.len()
    }
    fn sector(&self, k: usize) -> Option<&SectorData> {
        self.sectors.get(k)
    }
}

impl BandData {
    /// The host's verdict for (ω1, amplitude): the core's
    /// [`check`](dualrub_core::envelope::check) on this data.
    pub fn check(&self, omega1: f64, amplitude: f64) -> Verdict {
        env::check(self, omega1, amplitude)
    }

    /// Samples of all sectors.
    pub fn sample_count(&self) -> usize {
        self.sectors.iter().map(|s| s.alpha.len()).sum()
    }
}

mod band_id_serde {
    use super::*;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(id: &BandId, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&id.to_string())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<BandId, D::Error> {
        let text = String::deserialize(d)?;
        parse_band_id(&text).ok_or_else(|| serde::de::Error::custom(format!("bad band id {text}")))
    }
}

/// Parses `hp_rub`, `lp_healthy`, … (the `Display` of [`BandId`]).
pub fn parse_band_id(s: &str) -> Option<BandId> {
    let (r, k) = s.split_once('_')?;
    let rotor = Rotor::ALL.into_iter().find(|x| x.name() == r)?;
    let kind = Kind::ALL.into_iter().find(|x| x.name() == k)?;
    Some(BandId { rotor, kind })
}

/// A whole envelope file's contents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvelopeSet {
    /// Value width in the file; the values below are already rounded to it.
    #[serde(with = "precision_serde")]
    pub precision: Precision,
    /// The bands (at most 16, ids unique).
    pub bands: Vec<BandData>,
    /// Guard bands \[m\] (format v2): how much a band was widened beyond
    /// the computed response band (e.g. by a UQ run's verified error),
    /// in band order, only the non-zero ones. Set them with
    /// [`EnvelopeSet::set_guard_band`].
    #[serde(default)]
    pub guard_bands: Vec<GuardBand>,
    /// The predicted rub-indicator table (format v2), if any.
    #[serde(default)]
    pub indicator: Option<IndicatorTable>,
}

/// The guard band of one band (format v2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GuardBand {
    /// The band.
    #[serde(with = "band_id_serde")]
    pub id: BandId,
    /// Guard band \[m\], > 0.
    pub metres: f64,
}

/// The predicted rub indicator per speed cell (format v2; see
/// [`dualrub_core::envelope::spectrum`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IndicatorTable {
    /// Rub-indicator threshold of a healthy spectrum \[-\] (> 0).
    pub threshold: f64,
    /// Cell edges ω_0 < … < ω_M \[rad/s\].
    pub edges: Vec<f64>,
    /// Smallest predicted indicator per cell.
    pub lo: Vec<f64>,
    /// Largest predicted indicator per cell.
    pub hi: Vec<f64>,
}

impl IndicatorTable {
    /// The table as the core's slices view.
    pub fn slices(&self) -> IndicatorSlices<'_> {
        IndicatorSlices {
            edges: &self.edges,
            lo: &self.lo,
            hi: &self.hi,
        }
    }

    fn rounded(&self, p: Precision) -> IndicatorTable {
        let r = |v: &Vec<f64>| v.iter().map(|&x| p.round(x)).collect();
        IndicatorTable {
            threshold: p.round(self.threshold),
            edges: r(&self.edges),
            lo: r(&self.lo),
            hi: r(&self.hi),
        }
    }
}

impl IndicatorSource for IndicatorTable {
    fn cell_count(&self) -> usize {
        self.lo.len()
    }
    fn cell(&self, j: usize) -> Option<env::IndicatorCell> {
        self.slices().cell(j)
    }
}

mod precision_serde {
    use super::*;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(p: &Precision, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(p.name())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Precision, D::Error> {
        match String::deserialize(d)?.as_str() {
            "f32" => Ok(Precision::F32),
            "f64" => Ok(Precision::F64),
            other => Err(serde::de::Error::custom(format!("bad precision {other}"))),
        }
    }
}

fn format_error(error: env::FormatError) -> HostError {
    HostError::Envelope { path: None, error }
}

impl EnvelopeSet {
    /// Rounds every value to `precision` and validates the set with the
    /// core's rules (by encoding it): the result is exactly what a file
    /// written from it holds.
    pub fn new(precision: Precision, bands: Vec<BandData>) -> Result<Self, HostError> {
        let bands = bands
            .into_iter()
            .map(|b| BandData {
                id: b.id,
                sectors: b.sectors.iter().map(|s| s.rounded(precision)).collect(),
            })
            .collect();
        let set = EnvelopeSet {
            precision,
            bands,
            guard_bands: Vec::new(),
            indicator: None,
        };
        set.to_bytes()?;
        Ok(set)
    }

    /// Sets the guard band of band `id` to `metres` (≥ 0, rounded to the
    /// file precision; 0 removes it). The file becomes format v2. The band
    /// itself is not changed: widen it first, then record by how much.
    pub fn set_guard_band(&mut self, id: BandId, metres: f64) -> Result<(), HostError> {
        if !(metres.is_finite() && metres >= 0.0) {
            return Err(HostError::EnvelopeBuild {
                message: format!("guard band of {id}: {metres} m is not finite and >= 0"),
            });
        }
        let Some(order) = self.bands.iter().position(|b| b.id == id) else {
            return Err(HostError::EnvelopeBuild {
                message: format!("guard band of {id}: no such band"),
            });
        };
        self.guard_bands.retain(|g| g.id != id);
        let metres = self.precision.round(metres);
        if metres > 0.0 {
            let at = self
                .guard_bands
                .iter()
                .position(|g| self.bands.iter().position(|b| b.id == g.id) > Some(order))
                .unwrap_or(self.guard_bands.len());
            self.guard_bands.insert(at, GuardBand { id, metres });
        }
        Ok(())
    }

    /// The guard band of band `id` \[m\] (0 if none).
    pub fn guard_band(&self, id: BandId) -> f64 {
        self.guard_bands
            .iter()
            .find(|g| g.id == id)
            .map_or(0.0, |g| g.metres)
    }

    /// Sets the predicted rub-indicator table (rounded to the file
    /// precision, validated by encoding); the file becomes format v2.
    pub fn set_indicator(&mut self, table: IndicatorTable) -> Result<(), HostError> {
        let old = self.indicator.replace(table.rounded(self.precision));
        if let Err(e) = self.to_bytes() {
            self.indicator = old;
            return Err(e);
        }
        Ok(())
    }

    /// The rub-indicator threshold of a healthy spectrum: the file's (v2),
    /// else [`super::DEFAULT_INDICATOR_THRESHOLD`].
    pub fn indicator_threshold(&self) -> f64 {
        self.indicator
            .as_ref()
            .map(|t| t.threshold)
            .filter(|&t| t > 0.0)
            .unwrap_or(super::DEFAULT_INDICATOR_THRESHOLD)
    }

    /// The format version [`EnvelopeSet::to_bytes`] writes: 2 with guard
    /// bands or an indicator table, else 1 (readable by v1 readers).
    pub fn version(&self) -> u16 {
        if self.guard_bands.is_empty() && self.indicator.is_none() {
            1
        } else {
            2
        }
    }

    /// The file (spec: [`dualrub_core::envelope::format`]), version
    /// [`EnvelopeSet::version`].
    pub fn to_bytes(&self) -> Result<Vec<u8>, HostError> {
        for s in self.bands.iter().flat_map(|b| &b.sectors) {
            if s.rho_lo.len() != s.alpha.len() || s.rho_hi.len() != s.alpha.len() {
                return Err(HostError::EnvelopeBuild {
                    message: format!(
                        "sector at omega0 = {}: alpha, rho_lo, rho_hi have lengths {}, {}, {}",
                        s.omega0,
                        s.alpha.len(),
                        s.rho_lo.len(),
                        s.rho_hi.len()
                    ),
                });
            }
        }
        let too_large = || format_error(env::FormatError::TooLarge { len: u32::MAX });
        if self.version() == 1 {
            let len = format::encoded_len(self.precision, &self.bands).ok_or_else(too_large)?;
            let mut out = vec![0u8; len];
            format::encode(self.precision, &self.bands, &mut out).map_err(format_error)?;
            return Ok(out);
        }
        let guards: Vec<f64> = self.bands.iter().map(|b| self.guard_band(b.id)).collect();
        let ext = Extension {
            guard_bands: &guards,
            threshold: self.indicator.as_ref().map_or(0.0, |t| t.threshold),
            indicator: self.indicator.as_ref().map(|t| t.slices()),
        };
        let len =
            format::encoded_len_v2(self.precision, &self.bands, &ext).ok_or_else(too_large)?;
        let mut out = vec![0u8; len];
        format::encode_v2(self.precision, &self.bands, &ext, &mut out).map_err(format_error)?;
        Ok(out)
    }

    /// Reads a file (validated by the core's parser).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, HostError> {
        let file = EnvelopeFile::parse(bytes).map_err(format_error)?;
        let bands = (0..file.band_count())
            .filter_map(|i| file.band(i))
            .map(|b| BandData {
                id: b.id(),
                sectors: (0..b.sector_count())
                    .filter_map(|k| b.sector(k))
                    .map(|s| {
                        let p = s.params();
                        let q: Vec<SamplePoint> =
                            (0..s.len()).filter_map(|j| s.sample(j)).collect();
                        SectorData {
                            omega0: p.omega0,
                            r0: p.r0,
                            a_scale: p.a_scale,
                            alpha: q.iter().map(|q| q.alpha).collect(),
                            rho_lo: q.iter().map(|q| q.rho_lo).collect(),
                            rho_hi: q.iter().map(|q| q.rho_hi).collect(),
                        }
                    })
                    .collect(),
            })
            .collect();
        let guard_bands = (0..file.band_count())
            .filter_map(|i| {
                let id = file.band(i)?.id();
                let metres = file.guard_band(i);
                (metres > 0.0).then_some(GuardBand { id, metres })
            })
            .collect();
        let indicator = file.indicator().map(|t| {
            let cells: Vec<env::IndicatorCell> =
                (0..t.cell_count()).filter_map(|j| t.cell(j)).collect();
            let mut edges: Vec<f64> = cells.iter().map(|c| c.omega_lo).collect();
            edges.extend(cells.last().map(|c| c.omega_hi));
            IndicatorTable {
                threshold: file.indicator_threshold().unwrap_or(0.0),
                edges,
                lo: cells.iter().map(|c| c.lo).collect(),
                hi: cells.iter().map(|c| c.hi).collect(),
            }
        });
        Ok(EnvelopeSet {
            precision: file.precision(),
            bands,
            guard_bands,
            indicator,
        })
    }

    /// Reads and validates the file at `path`.
    pub fn read(path: &Path) -> Result<Self, HostError> {
        let bytes =
            crate::input::read_capped(path, dualrub_core::envelope::format::MAX_FILE_LEN as u64)?;
        Self::from_bytes(&bytes).map_err(|e| match e {
            HostError::Envelope { error, .. } => HostError::Envelope {
                path: Some(path.to_path_buf()),
                error,
            },
            other => other,
        })
    }

    /// Writes the file atomically; returns its bytes.
    pub fn write(&self, path: &Path) -> Result<Vec<u8>, HostError> {
        let bytes = self.to_bytes()?;
        crate::output::write_atomic(path, &bytes)?;
        Ok(bytes)
    }

    /// The band with this id.
    pub fn band(&self, id: BandId) -> Option<&BandData> {
        self.bands.iter().find(|b| b.id == id)
    }
}
