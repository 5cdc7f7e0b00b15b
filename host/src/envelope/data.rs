//! The envelope data in plain `Vec`s and the binary file (through the
//! core's [`dualrub_core::envelope::format`]).

use std::path::Path;

use dualrub_core::envelope::{
    self as env, format, BandId, BandSource, EnvelopeFile, Kind, Precision, Rotor, SamplePoint,
    SectorParams, SectorSource, Verdict,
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
        let set = EnvelopeSet { precision, bands };
        set.to_bytes()?;
        Ok(set)
    }

    /// The version-1 file (spec: [`dualrub_core::envelope::format`]).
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
        let len = format::encoded_len(self.precision, &self.bands)
            .ok_or_else(|| format_error(env::FormatError::TooLarge { len: u32::MAX }))?;
        let mut out = vec![0u8; len];
        format::encode(self.precision, &self.bands, &mut out).map_err(format_error)?;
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
        Ok(EnvelopeSet {
            precision: file.precision(),
            bands,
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
