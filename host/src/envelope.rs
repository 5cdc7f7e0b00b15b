//! Host side of the response envelopes: band data in plain `Vec`s, the
//! binary file (written and read through the core's
//! [`dualrub_core::envelope::format`]), the host's check, and builders.
//!
//! * [`SectorData`] / [`BandData`] / [`EnvelopeSet`]: what the UQ/PAI code
//!   hands over — per rotor and kind, per polar origin (ω0, r0) with its
//!   amplitude factor A, the angle grid α_j and the radii ρ_lo(α_j),
//!   ρ_hi(α_j) — as plain arrays. [`EnvelopeSet::new`] rounds the values to
//!   the file precision and validates them with the core's rules, so what
//!   the host checks is exactly what the file holds.
//! * [`EnvelopeSet::to_bytes`] / [`EnvelopeSet::from_bytes`]: the format
//!   (spec in [`dualrub_core::envelope::format`]).
//! * [`EnvelopeSet::check`]: the host's verdicts. It runs the core's
//!   [`check`](dualrub_core::envelope::check) on the host's `Vec` data; the
//!   core on the target runs the same f64 arithmetic on the bytes, so the
//!   verdicts and margins agree bit for bit (tested).
//! * [`polar_sectors`]: a small PAI-style transform of response curves
//!   (deterministic curve and band edges) into sectors — split at the
//!   crossings of r = r0, one origin per part, uniform angle grid, rays
//!   intersected with the polylines; an error names the sector whose curve
//!   is not single-valued in the polar angle.
//! * [`from_sweep`]: the deterministic response (arc-length sweep) ± a
//!   relative margin, for the rub model and for the no-rub (linear) model,
//!   both rotors: an envelope file without the UQ.

use std::path::Path;

use dualrub_core::envelope::{
    self as env, format, BandId, BandSource, Condition, EnvelopeFile, Kind, Precision, Rotor,
    SamplePoint, SectorParams, SectorSource, Verdict,
};
use dualrub_core::{Field, RotorModel};
use serde::{Deserialize, Serialize};

use crate::continuation::{sweep, Silent, SweepSettings};
use crate::error::HostError;

/// The paper's amplitude factor: 500 rad/s per mm = 5e5 rad/s per m.
pub const DEFAULT_A_SCALE: f64 = 5e5;

/// Clearance used for the no-rub (linear) reference model \[m\]: far above
/// any amplitude, so the sweep never leaves the linear march.
pub const NO_RUB_CLEARANCE: f64 = 1.0;

// ---------------------------------------------------------------------------
// Data
// ---------------------------------------------------------------------------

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

    /// [`EnvelopeSet::check`] with the HP healthy band clipped at the
    /// clearance `delta` \[m\] ([`env::clip_healthy`]): an HP amplitude above
    /// δ is never `healthy`. The report's `healthy` is the clipped verdict.
    pub fn check_with_clearance(
        &self,
        rotor: Rotor,
        omega1: f64,
        amplitude: f64,
        delta: f64,
    ) -> CheckReport {
        let mut report = self.check(rotor, omega1, amplitude);
        let band = |kind| self.band(BandId { rotor, kind });
        let rub = band(Kind::Rub).map_or(Verdict::OutOfRange, |b| b.check(omega1, amplitude));
        let healthy = band(Kind::Healthy).map(|b| {
            let v = env::clip_healthy(b.check(omega1, amplitude), rotor, amplitude, delta);
            let loc = (v == Verdict::Inside)
                .then(|| env::locate(b, omega1, amplitude))
                .flatten();
            (v, loc)
        });
        let condition = env::assess(rub, healthy.map_or(Verdict::OutOfRange, |h| h.0));
        report.healthy = healthy.map(|(v, l)| VerdictRecord::new(v, l));
        report.condition = condition.code().to_string();
        report.condition_text = condition.to_string();
        report
    }

    /// The host's check of (ω1, amplitude) against the rub envelope and the
    /// healthy band of `rotor` (a missing band counts as `OutOfRange`),
    /// without the clearance (see [`EnvelopeSet::check_with_clearance`]).
    pub fn check(&self, rotor: Rotor, omega1: f64, amplitude: f64) -> CheckReport {
        let one = |kind| {
            self.band(BandId { rotor, kind }).map(|b| {
                (
                    b.check(omega1, amplitude),
                    env::locate(b, omega1, amplitude),
                )
            })
        };
        let rub = one(Kind::Rub);
        let healthy = one(Kind::Healthy);
        let condition = env::assess(
            rub.map_or(Verdict::OutOfRange, |r| r.0),
            healthy.map_or(Verdict::OutOfRange, |r| r.0),
        );
        CheckReport {
            omega1,
            amplitude,
            rotor: rotor.name().to_string(),
            rub: rub.map(|(v, l)| VerdictRecord::new(v, l)),
            healthy: healthy.map(|(v, l)| VerdictRecord::new(v, l)),
            condition: condition.code().to_string(),
            condition_text: condition.to_string(),
        }
    }
}

/// One band's verdict, as in `dualrub envelope check --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerdictRecord {
    /// `inside`, `above`, `below`, `between`, `out_of_range`, `invalid_input`.
    pub verdict: String,
    /// r − nearest admissible amplitude below r \[m\] (0 if none):
    /// [`Verdict::distances`].
    pub above: f64,
    /// Nearest admissible amplitude above r − r \[m\] (0 if none).
    pub below: f64,
    /// The sector whose band contains the point ([`env::locate`]), if any.
    pub sector: Option<usize>,
    /// The point's polar angle in that sector \[rad\].
    pub alpha: Option<f64>,
}

impl VerdictRecord {
    fn new(v: Verdict, loc: Option<env::Location>) -> Self {
        let (above, below) = v.distances();
        VerdictRecord {
            verdict: v.code().to_string(),
            above,
            below,
            sector: loc.map(|l| l.sector),
            alpha: loc.map(|l| l.alpha),
        }
    }
}

/// The result of `dualrub envelope check`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckReport {
    /// LP speed \[rad/s\].
    pub omega1: f64,
    /// Measured amplitude \[m\].
    pub amplitude: f64,
    /// `hp` or `lp`.
    pub rotor: String,
    /// Against the rub envelope (`null` if the file has none for the rotor).
    pub rub: Option<VerdictRecord>,
    /// Against the healthy (no-rub) band (`null` if none).
    pub healthy: Option<VerdictRecord>,
    /// [`Condition::code`]: `healthy`, `rub`, `both`, `anomalous`,
    /// `out_of_range`, `invalid_input`.
    pub condition: String,
    /// The condition in words.
    pub condition_text: String,
}

/// Parses a [`Condition::code`].
pub fn parse_condition(code: &str) -> Option<Condition> {
    [
        Condition::Healthy,
        Condition::Rub,
        Condition::Both,
        Condition::Anomalous,
        Condition::OutOfRange,
        Condition::InvalidInput,
    ]
    .into_iter()
    .find(|c| c.code() == code)
}

// ---------------------------------------------------------------------------
// Curves → polar sectors
// ---------------------------------------------------------------------------

/// A part of a response curve between two crossings of r = r0 (or a curve
/// end), in path order, crossing points included.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// `true` if the part lies above r0.
    pub above: bool,
    /// (ω1, r) points.
    pub points: Vec<(f64, f64)>,
}

/// Splits `curve` (path order) at its crossings of r = r0; each crossing
/// point (linear interpolation) ends one part and starts the next. A point
/// exactly at r0 counts as below.
pub fn split_at_level(curve: &[(f64, f64)], r0: f64) -> Vec<Part> {
    let mut parts: Vec<Part> = Vec::new();
    let Some(&first) = curve.first() else {
        return parts;
    };
    let mut cur = Part {
        above: first.1 > r0,
        points: vec![first],
    };
    for w in curve.windows(2) {
        let (a, b) = (w[0], w[1]);
        let above = b.1 > r0;
        if above != cur.above {
            let t = (r0 - a.1) / (b.1 - a.1);
            let c = (a.0 + t * (b.0 - a.0), r0);
            cur.points.push(c);
            parts.push(std::mem::replace(
                &mut cur,
                Part {
                    above,
                    points: vec![c],
                },
            ));
        }
        cur.points.push(b);
    }
    parts.push(cur);
    parts
}

/// Origin speeds for the parts of one curve (the paper's choice): the
/// curve's start speed for the first part, its end speed for the last, the
/// midpoint of the two crossings for the others.
pub fn origin_speeds(parts: &[Part]) -> Vec<f64> {
    let n = parts.len();
    parts
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let start = p.points.first().map_or(0.0, |q| q.0);
            let end = p.points.last().map_or(0.0, |q| q.0);
            if k == 0 {
                start
            } else if k + 1 == n {
                end
            } else {
                0.5 * (start + end)
            }
        })
        .collect()
}

/// A part as a polar polyline around one origin, α strictly increasing.
struct PolarPart {
    alpha: Vec<f64>,
    rho: Vec<f64>,
}

fn polar_part(
    part: &Part,
    p: &SectorParams,
    sector: usize,
    name: &str,
) -> Result<PolarPart, HostError> {
    let mut alpha = Vec::with_capacity(part.points.len());
    let mut rho = Vec::with_capacity(part.points.len());
    let mut at = Vec::with_capacity(part.points.len());
    for &(w, r) in &part.points {
        let x = w - p.omega0;
        let y = (r - p.r0) * p.a_scale;
        // Upper parts in [0, π], lower parts in [−π, 0] (a crossing to the
        // left of the origin is π resp. −π, never the other).
        let a = if part.above {
            y.abs().atan2(x)
        } else {
            (-y.abs()).atan2(x)
        };
        let d = x.hypot(y);
        if d == 0.0 {
            continue; // the origin itself (a part end on r0 at ω0): no ray
        }
        if alpha.last() == Some(&a) && rho.last() == Some(&d) {
            continue; // repeated point
        }
        alpha.push(a);
        rho.push(d);
        at.push(w);
    }
    if alpha.len() < 2 {
        return Err(HostError::EnvelopeBuild {
            message: format!(
                "sector {sector} (origin omega0 = {} rad/s): curve `{name}` has fewer than 2 points",
                p.omega0
            ),
        });
    }
    let increasing = alpha[alpha.len() - 1] > alpha[0];
    if !increasing {
        alpha.reverse();
        rho.reverse();
        at.reverse();
    }
    for j in 1..alpha.len() {
        if alpha[j] <= alpha[j - 1] {
            return Err(HostError::EnvelopeBuild {
                message: format!(
                    "sector {sector} (origin omega0 = {} rad/s, r0 = {:e} m): curve `{name}` is not \
                     single-valued in the polar angle near omega1 = {:.3} rad/s; choose other origins",
                    p.omega0, p.r0, at[j]
                ),
            });
        }
    }
    Ok(PolarPart { alpha, rho })
}

/// ρ of the polyline at angle `a` (within its span): the ray meets the
/// segment between the bracketing vertices.
fn polyline_rho(pp: &PolarPart, a: f64) -> f64 {
    let n = pp.alpha.len();
    let i = match pp.alpha.partition_point(|&x| x <= a) {
        0 => 0,
        i if i >= n => n - 2,
        i => i - 1,
    };
    let (a1, r1, a2, r2) = (pp.alpha[i], pp.rho[i], pp.alpha[i + 1], pp.rho[i + 1]);
    if a <= a1 {
        return r1;
    }
    if a >= a2 {
        return r2;
    }
    let den = r1 * (a - a1).sin() + r2 * (a2 - a).sin();
    if den > 0.0 {
        r1 * r2 * (a2 - a1).sin() / den
    } else {
        0.0
    }
}

/// A small PAI: turns response curves into sectors. `curves[0]` defines the
/// parts (split at r = r0) and the origins ([`origin_speeds`]); every curve
/// must have the same sequence of parts (above/below r0). In sector k the
/// angle grid is `samples` uniform angles over the intersection of the
/// curves' spans, and ρ_lo, ρ_hi are the smallest and largest radius at
/// which the curves' parts meet each ray — so a band given by its edge
/// curves (plus the deterministic curve) becomes the region between them.
pub fn polar_sectors(
    curves: &[(&str, &[(f64, f64)])],
    r0: f64,
    a_scale: f64,
    samples: usize,
) -> Result<Vec<SectorData>, HostError> {
    let build = |message: String| HostError::EnvelopeBuild { message };
    if samples < 4 {
        return Err(build(format!(
            "need at least 4 samples per sector, got {samples}"
        )));
    }
    if !(a_scale.is_finite() && a_scale > 0.0 && r0.is_finite()) {
        return Err(build(format!(
            "a_scale must be finite and > 0 and r0 finite (got {a_scale}, {r0})"
        )));
    }
    let Some(&(_, det)) = curves.first() else {
        return Err(build("no curves".into()));
    };
    let det_parts = split_at_level(det, r0);
    let origins = origin_speeds(&det_parts);
    let mut all_parts = Vec::new();
    for &(name, c) in curves {
        let parts = split_at_level(c, r0);
        let pattern = |ps: &[Part]| ps.iter().map(|p| p.above).collect::<Vec<_>>();
        if pattern(&parts) != pattern(&det_parts) {
            return Err(build(format!(
                "curve `{name}` crosses r0 = {r0:e} m {} times, the reference curve {} times \
                 (or in another order): the band edges must cross r0 like the response",
                parts.len().saturating_sub(1),
                det_parts.len().saturating_sub(1)
            )));
        }
        all_parts.push((name, parts));
    }
    let mut sectors = Vec::with_capacity(origins.len());
    for (k, &omega0) in origins.iter().enumerate() {
        let p = SectorParams {
            omega0,
            r0,
            a_scale,
        };
        let polar = all_parts
            .iter()
            .map(|(name, parts)| polar_part(&parts[k], &p, k, name))
            .collect::<Result<Vec<_>, _>>()?;
        let a0 = polar
            .iter()
            .map(|q| q.alpha[0])
            .fold(f64::NEG_INFINITY, f64::max);
        let a1 = polar
            .iter()
            .map(|q| q.alpha[q.alpha.len() - 1])
            .fold(f64::INFINITY, f64::min);
        if a1 <= a0 {
            return Err(build(format!(
                "sector {k} (origin omega0 = {omega0} rad/s): the curves' angular spans do not overlap"
            )));
        }
        let mut alpha = Vec::with_capacity(samples);
        let mut rho_lo = Vec::with_capacity(samples);
        let mut rho_hi = Vec::with_capacity(samples);
        for j in 0..samples {
            let a = if j + 1 == samples {
                a1
            } else {
                a0 + (a1 - a0) * j as f64 / (samples - 1) as f64
            };
            let (lo, hi) = polar
                .iter()
                .map(|q| polyline_rho(q, a))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                    (lo.min(r), hi.max(r))
                });
            alpha.push(a);
            rho_lo.push(lo);
            rho_hi.push(hi);
        }
        sectors.push(SectorData {
            omega0,
            r0,
            a_scale,
            alpha,
            rho_lo,
            rho_hi,
        });
    }
    Ok(sectors)
}

// ---------------------------------------------------------------------------
// From a deterministic sweep
// ---------------------------------------------------------------------------

/// Options of [`from_sweep`].
#[derive(Debug, Clone, PartialEq)]
pub struct SweepEnvelopeOptions {
    /// Relative half-width m of the band: r·(1 − m) .. r·(1 + m); 0 < m < 1.
    pub margin: f64,
    /// Angle samples per sector (≥ 4).
    pub samples: usize,
    /// Amplitude factor A [rad/s per m].
    pub a_scale: f64,
    /// File precision.
    pub precision: Precision,
    /// Rotors to include (bands: rub and healthy for each).
    pub rotors: Vec<Rotor>,
    /// Sweep start speed \[rad/s\].
    pub from: f64,
    /// Sweep end speed \[rad/s\].
    pub to: f64,
}

impl Default for SweepEnvelopeOptions {
    fn default() -> Self {
        SweepEnvelopeOptions {
            margin: 0.05,
            samples: 256,
            a_scale: DEFAULT_A_SCALE,
            precision: Precision::F64,
            rotors: vec![Rotor::Hp, Rotor::Lp],
            from: 0.0,
            to: 1500.0,
        }
    }
}

/// One point of a deterministic response path: (ω1 \[rad/s\], r_l \[m\], r_h \[m\]).
pub type ResponsePoint = (f64, f64, f64);

/// The deterministic response paths of [`sweep_curves`].
#[derive(Debug, Clone, PartialEq)]
pub struct SweepCurves {
    /// The rub model's path (continuation, folds included), in path order.
    pub rub: Vec<ResponsePoint>,
    /// The no-rub (linear) model's path.
    pub linear: Vec<ResponsePoint>,
}

/// The deterministic response paths of `model` over `from..=to`: the rub
/// model's, and the no-rub (linear) model's — the same rotor with the
/// clearance [`NO_RUB_CLEARANCE`], so the sweep never leaves the linear
/// march.
pub fn sweep_curves(model: &RotorModel, from: f64, to: f64) -> Result<SweepCurves, HostError> {
    let settings = SweepSettings::new(from, to).map_err(|e| HostError::InvalidOption {
        option: "--from/--to",
        message: e.to_string(),
    })?;
    let mut params = *model.params();
    *params.get_mut(Field::Delta) = NO_RUB_CLEARANCE;
    let linear = RotorModel::new(params).map_err(HostError::InvalidParams)?;
    let run = |m: &RotorModel| -> Result<Vec<ResponsePoint>, HostError> {
        let branch = sweep(m, &settings, &mut Silent);
        if !branch.termination.is_success() {
            return Err(HostError::Sweep {
                message: branch.termination.to_string(),
            });
        }
        Ok(branch
            .points
            .iter()
            .map(|p| (p.omega1, p.r_l, p.r_h))
            .collect())
    };
    Ok(SweepCurves {
        rub: run(model)?,
        linear: run(&linear)?,
    })
}

/// Bands from the deterministic response ± a relative margin (no UQ): for
/// each rotor a rub envelope (the rub model's response) and a healthy band
/// (the linear response), r0 = the model's clearance δ, origins from the
/// crossings of r = δ ([`polar_sectors`]).
pub fn from_sweep(
    model: &RotorModel,
    opts: &SweepEnvelopeOptions,
) -> Result<EnvelopeSet, HostError> {
    if !(opts.margin > 0.0 && opts.margin < 1.0) {
        return Err(HostError::InvalidOption {
            option: "--margin",
            message: format!("must be in (0, 100%), got {}", opts.margin),
        });
    }
    let SweepCurves { rub, linear } = sweep_curves(model, opts.from, opts.to)?;
    let delta = model.params().delta;
    let mut bands = Vec::new();
    for &rotor in &opts.rotors {
        for (kind, pts) in [(Kind::Rub, &rub), (Kind::Healthy, &linear)] {
            let det: Vec<(f64, f64)> = pts
                .iter()
                .map(|&(w, rl, rh)| (w, if rotor == Rotor::Hp { rh } else { rl }))
                .collect();
            let lo: Vec<(f64, f64)> = det
                .iter()
                .map(|&(w, r)| (w, r * (1.0 - opts.margin)))
                .collect();
            let hi: Vec<(f64, f64)> = det
                .iter()
                .map(|&(w, r)| (w, r * (1.0 + opts.margin)))
                .collect();
            let sectors = polar_sectors(
                &[("response", &det), ("lower edge", &lo), ("upper edge", &hi)],
                delta,
                opts.a_scale,
                opts.samples,
            )
            .map_err(|e| HostError::EnvelopeBuild {
                message: format!("band {}: {e}", BandId { rotor, kind }),
            })?;
            bands.push(BandData {
                id: BandId { rotor, kind },
                sectors,
            });
        }
    }
    EnvelopeSet::new(opts.precision, bands)
}

// ---------------------------------------------------------------------------
// From a UQ run (PAI + Chebyshev surrogate, docs/model.md §4–5)
// ---------------------------------------------------------------------------

/// One PAI sector from its angle samples (uniform, in path order, α_end
/// not included) and bounds: reversed if α decreases, and closed at α_end
/// by linear extrapolation of the last two samples (clamped to
/// 0 ≤ ρ_lo ≤ ρ_hi), so that neighbouring sectors meet on r = r0 without
/// the one-step gap the PAI's sampling leaves.
fn pai_sector(
    omega0: f64,
    r0: f64,
    a_scale: f64,
    mut alpha: Vec<f64>,
    mut rho_lo: Vec<f64>,
    mut rho_hi: Vec<f64>,
    alpha_end: f64,
) -> SectorData {
    let extend = |v: &mut Vec<f64>| {
        let e = match v.as_slice() {
            [.., a, b] => 2.0 * b - a,
            [b] => *b,
            [] => 0.0,
        };
        v.push(e);
    };
    if alpha.last() != Some(&alpha_end) {
        alpha.push(alpha_end);
        extend(&mut rho_lo);
        extend(&mut rho_hi);
        let n = rho_lo.len() - 1;
        rho_lo[n] = rho_lo[n].max(0.0);
        rho_hi[n] = rho_hi[n].max(rho_lo[n]);
    }
    if alpha.len() >= 2 && alpha[alpha.len() - 1] < alpha[0] {
        alpha.reverse();
        rho_lo.reverse();
        rho_hi.reverse();
    }
    SectorData {
        omega0,
        r0,
        a_scale,
        alpha,
        rho_lo,
        rho_hi,
    }
}

/// The rub envelope of one rotor from a UQ result: one sector per PAI part
/// (origin ω0, r0 and A of the layout), the part's angle samples with the
/// surrogate bounds ρ_lo, ρ_hi. The PAI samples a part at
/// α_start + i·(α_end − α_start)/N, i < N, so α_end (where the part meets
/// the next one on r = r0, or the curve's end) is not a sample; the sector
/// is closed there by linear extrapolation (`pai_sector`).
pub fn band_from_uq(res: &crate::uq::UqResult, rotor: Rotor) -> Result<BandData, HostError> {
    let k = match rotor {
        Rotor::Hp => 0,
        Rotor::Lp => 1,
    };
    let layout = &res.nominal.layouts[k];
    let bounds = &res.bounds[k];
    let mut sectors = Vec::with_capacity(layout.parts.len());
    for (pi, part) in layout.parts.iter().enumerate() {
        let range = part.offset..part.offset + part.samples;
        let (Some(lo), Some(hi)) = (bounds.rho_lo.get(range.clone()), bounds.rho_hi.get(range))
        else {
            return Err(HostError::EnvelopeBuild {
                message: format!(
                    "UQ bounds of {} part {pi}: fewer samples than the layout",
                    rotor.name()
                ),
            });
        };
        let n = part.samples;
        let step = (part.alpha_end - part.alpha_start) / n as f64;
        let alpha: Vec<f64> = (0..n).map(|i| part.alpha_start + i as f64 * step).collect();
        sectors.push(pai_sector(
            part.omega0,
            layout.r0,
            layout.a_scale,
            alpha,
            lo.to_vec(),
            hi.to_vec(),
            part.alpha_end,
        ));
    }
    Ok(BandData {
        id: BandId::new(rotor, Kind::Rub),
        sectors,
    })
}

/// Envelopes from the output directory of any `dualrub uq` run:
/// `DIR/bounds.csv` (columns `rotor, origin, alpha, rho_lo, rho_hi`, per
/// angle sample) and `DIR/uq.json` (per rotor `r0`, `a_scale`, `omega0` of
/// the layouts; the nominal `parameters` and the `uncertain` list). The rub
/// envelope per rotor is the surrogate bounds (sectors closed at α_end, one
/// uniform step past the last sample: `pai_sector`); the healthy band is
/// rebuilt from the interval model as for `--case` ([`healthy_band_for_uq`]).
pub fn from_uq_dir(dir: &Path, opts: &UqEnvelopeOptions) -> Result<EnvelopeSet, HostError> {
    let read = |name: &str| {
        let path = dir.join(name);
        crate::input::read_text_capped(&path, crate::input::UQ_TEXT_MAX_BYTES)
    };
    let bad = |message: String| HostError::EnvelopeBuild {
        message: format!("UQ run in `{}`: {message}", dir.display()),
    };
    let doc: serde_json::Value =
        serde_json::from_str(&read("uq.json")?).map_err(|e| bad(format!("uq.json: {e}")))?;
    let csv = read("bounds.csv")?;
    let mut lines = csv.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| bad("bounds.csv is empty".into()))?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| bad(format!("bounds.csv has no `{name}` column")))
    };
    let (c_rotor, c_origin, c_alpha, c_lo, c_hi) = (
        col("rotor")?,
        col("origin")?,
        col("alpha")?,
        col("rho_lo")?,
        col("rho_hi")?,
    );
    // The angle samples of each rotor are numbered 0, 1, 2, … in file
    // order: a gap is a missing row.
    let c_sample = header.iter().position(|h| *h == "sample");
    let mut next_sample: std::collections::BTreeMap<String, usize> = Default::default();
    // (rotor name, origin) -> (α, ρ_lo, ρ_hi) in file order.
    let mut rows: std::collections::BTreeMap<(String, usize), Vec<[f64; 3]>> = Default::default();
    for (ln, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |c: usize| -> Result<f64, HostError> {
            f.get(c)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| bad(format!("bounds.csv line {}: bad number", ln + 2)))
        };
        let rotor = f.get(c_rotor).copied().unwrap_or_default().to_string();
        if let Some(c) = c_sample {
            let want = next_sample.entry(rotor.clone()).or_insert(0);
            let got = num(c)?;
            if got != *want as f64 {
                return Err(bad(format!(
                    "bounds.csv line {}: {rotor} sample {got}, expected {want} (a row is missing or out of order)",
                    ln + 2
                )));
            }
            *want += 1;
        }
        let origin = num(c_origin)? as usize;
        rows.entry((rotor, origin))
            .or_default()
            .push([num(c_alpha)?, num(c_lo)?, num(c_hi)?]);
    }
    // The interval model, for the healthy band.
    let mut params = dualrub_core::RotorParams::REFERENCE;
    if let Some(map) = doc["parameters"].as_object() {
        for (k, v) in map {
            let field =
                Field::from_name(k).ok_or_else(|| bad(format!("unknown parameter `{k}`")))?;
            *params.get_mut(field) = v
                .as_f64()
                .ok_or_else(|| bad(format!("parameter `{k}` is not a number")))?;
        }
    }
    let vars = doc["uncertain"]
        .as_array()
        .ok_or_else(|| bad("uq.json has no `uncertain` list".into()))?
        .iter()
        .map(|u| {
            let name = u["name"].as_str().unwrap_or_default();
            let field = Field::from_name(name)
                .ok_or_else(|| bad(format!("unknown uncertain parameter `{name}`")))?;
            let beta = u["beta"]
                .as_f64()
                .ok_or_else(|| bad(format!("`{name}`: no beta")))?;
            crate::uq::Uncertain::new(field, beta)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let space = crate::uq::IntervalModel::new(params, vars)?;
    let layouts = doc["layouts"]
        .as_array()
        .ok_or_else(|| bad("uq.json has no `layouts`".into()))?;
    let mut bands = Vec::new();
    for &rotor in &opts.rotors {
        let name = if rotor == Rotor::Hp { "r_h" } else { "r_l" };
        let layout = layouts
            .iter()
            .find(|l| l["rotor"] == name)
            .ok_or_else(|| bad(format!("uq.json has no layout for {name}")))?;
        let r0 = layout["r0"]
            .as_f64()
            .ok_or_else(|| bad(format!("{name}: no r0")))?;
        let a_scale = layout["a_scale"]
            .as_f64()
            .ok_or_else(|| bad(format!("{name}: no a_scale")))?;
        let omega0: Vec<f64> = layout["omega0"]
            .as_array()
            .map(|v| v.iter().filter_map(|x| x.as_f64()).collect())
            .unwrap_or_default();
        let mut sectors = Vec::new();
        for (k, &w0) in omega0.iter().enumerate() {
            let part = rows
                .get(&(name.to_string(), k))
                .ok_or_else(|| bad(format!("bounds.csv has no samples of {name} sector {k}")))?;
            let alpha: Vec<f64> = part.iter().map(|r| r[0]).collect();
            let end = match alpha.as_slice() {
                [.., a, b] => 2.0 * b - a,
                _ => return Err(bad(format!("{name} sector {k}: fewer than 2 samples"))),
            };
            sectors.push(pai_sector(
                w0,
                r0,
                a_scale,
                alpha,
                part.iter().map(|r| r[1]).collect(),
                part.iter().map(|r| r[2]).collect(),
                end,
            ));
        }
        bands.push(BandData {
            id: BandId::new(rotor, Kind::Rub),
            sectors,
        });
        bands.push(healthy_band_for_uq(
            &space,
            rotor,
            r0,
            a_scale,
            opts.samples,
        )?);
    }
    EnvelopeSet::new(opts.precision, bands)
}

/// The healthy (no-rub) band for a UQ case: the linear responses (clearance
/// [`NO_RUB_CLEARANCE`]) of the nominal parameters and of every vertex of
/// the interval box (2^n + 1 sweeps), merged ray by ray ([`polar_sectors`]:
/// the band is their radial span, as the PAI's bounds are of the samples).
/// Exact for responses monotone in each parameter over the interval (the
/// eccentricities, damping), an inner approximation otherwise.
pub fn healthy_band_for_uq(
    space: &crate::uq::IntervalModel,
    rotor: Rotor,
    r0: f64,
    a_scale: f64,
    samples: usize,
) -> Result<BandData, HostError> {
    let n = space.dim();
    let mut gammas = vec![vec![0.0; n]];
    for mask in 0..(1usize << n) {
        gammas.push(
            (0..n)
                .map(|i| if mask >> i & 1 == 1 { 1.0 } else { -1.0 })
                .collect(),
        );
    }
    let settings = SweepSettings::paper();
    let mut curves = Vec::with_capacity(gammas.len());
    for g in &gammas {
        let mut p = space.params(g);
        *p.get_mut(Field::Delta) = NO_RUB_CLEARANCE;
        let m = RotorModel::new(p).map_err(HostError::InvalidParams)?;
        let branch = sweep(&m, &settings, &mut Silent);
        if !branch.termination.is_success() {
            return Err(HostError::Sweep {
                message: format!(
                    "no-rub sweep at gamma = [{}]: {}",
                    g.iter()
                        .map(|x| format!("{x:.6}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    branch.termination
                ),
            });
        }
        curves.push(
            branch
                .points
                .iter()
                .map(|q| (q.omega1, if rotor == Rotor::Hp { q.r_h } else { q.r_l }))
                .collect::<Vec<_>>(),
        );
    }
    let names: Vec<String> = gammas
        .iter()
        .map(|g| format!("linear at gamma = {g:?}"))
        .collect();
    let list: Vec<(&str, &[(f64, f64)])> = names
        .iter()
        .zip(&curves)
        .map(|(n, c)| (n.as_str(), c.as_slice()))
        .collect();
    Ok(BandData {
        id: BandId::new(rotor, Kind::Healthy),
        sectors: polar_sectors(&list, r0, a_scale, samples)?,
    })
}

/// Options of [`from_uq_case`] and [`from_uq_dir`].
#[derive(Debug, Clone, PartialEq)]
pub struct UqEnvelopeOptions {
    /// File precision.
    pub precision: Precision,
    /// Rotors to include.
    pub rotors: Vec<Rotor>,
    /// Angle samples per sector of the healthy band (the rub envelope keeps
    /// the PAI's grid).
    pub samples: usize,
}

/// Envelopes of the paper's UQ case `case` (1..=9) for `model`: per rotor
/// the rub envelope from the surrogate bounds ([`band_from_uq`], default
/// [`crate::uq::UqSettings`]) and the healthy band ([`healthy_band_for_uq`]).
pub fn from_uq_case(
    model: &RotorModel,
    case: u32,
    opts: &UqEnvelopeOptions,
) -> Result<EnvelopeSet, HostError> {
    let space = crate::uq::IntervalModel::new(*model.params(), crate::uq::case(case)?)?;
    let res = crate::uq::run_uq(&space, &crate::uq::UqSettings::default(), &|_, _| {})?;
    from_uq_result(&res, opts)
}

/// Envelopes of a finished UQ run: per rotor the rub envelope from its
/// surrogate bounds ([`band_from_uq`]) and the healthy band
/// ([`healthy_band_for_uq`]) of its interval model (what [`from_uq_case`]
/// does after running the case).
pub fn from_uq_result(
    res: &crate::uq::UqResult,
    opts: &UqEnvelopeOptions,
) -> Result<EnvelopeSet, HostError> {
    let space = &res.space;
    let model = &res.nominal.model;
    let mut bands = Vec::new();
    for &rotor in &opts.rotors {
        let rub = band_from_uq(res, rotor)?;
        let (r0, a) = rub
            .sectors
            .first()
            .map_or((model.params().delta, DEFAULT_A_SCALE), |s| {
                (s.r0, s.a_scale)
            });
        bands.push(rub);
        bands.push(healthy_band_for_uq(space, rotor, r0, a, opts.samples)?);
    }
    EnvelopeSet::new(opts.precision, bands)
}
