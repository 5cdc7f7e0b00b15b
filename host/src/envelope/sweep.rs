//! Envelopes from a deterministic sweep: the response ± a relative margin
//! (`dualrub envelope export --from-sweep`).

use dualrub_core::envelope::{BandId, Kind, Precision, Rotor};
use dualrub_core::{Field, RotorModel};

use super::{BandData, EnvelopeSet, SectorData, DEFAULT_A_SCALE, NO_RUB_CLEARANCE};
use crate::continuation::{sweep, Silent, SweepSettings};
use crate::error::HostError;

/// Response curves into envelope sectors: [`crate::pai::polar_sectors`]
/// (the PAI's polyline transform; `curves[0]` defines the parts and
/// origins, ρ_lo/ρ_hi are the curves' radial span on each ray) as
/// [`SectorData`].
pub fn polar_sectors(
    curves: &[(&str, &[(f64, f64)])],
    r0: f64,
    a_scale: f64,
    samples: usize,
) -> Result<Vec<SectorData>, HostError> {
    Ok(crate::pai::polar_sectors(curves, r0, a_scale, samples)?
        .into_iter()
        .map(SectorData::from)
        .collect())
}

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
