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
//! * [`polar_sectors`]: response curves (deterministic curve and band
//!   edges) into sectors, by the PAI's polyline transform
//!   ([`crate::pai::polyline`]).
//! * [`from_sweep`]: the deterministic response (arc-length sweep) ± a
//!   relative margin, for the rub model and for the no-rub (linear) model,
//!   both rotors: an envelope file without the UQ.
//! * [`from_uq_result`], [`from_uq_case`], [`from_uq_dir`]: the rub envelope
//!   from a UQ run's surrogate bounds, and the healthy band of its interval
//!   model.
//!
//! Files: `data` (the arrays, the file), `check` (verdicts), `sweep`
//! (from a sweep), `uq` (from a UQ result), `uq_dir` (from a UQ run's
//! files, read typed).

mod check;
mod data;
pub mod spectrum;
mod sweep;
mod uq;
mod uq_dir;

pub use check::{parse_condition, CheckReport, IndicatorReport, PredictedRecord, VerdictRecord};
pub use data::{parse_band_id, BandData, EnvelopeSet, GuardBand, IndicatorTable, SectorData};
pub use sweep::{
    from_sweep, polar_sectors, stable_runs, sweep_curves, ResponsePoint, SweepCurves,
    SweepEnvelopeOptions,
};
pub use uq::{
    band_from_uq, from_uq_case, from_uq_result, healthy_band_at_levels, healthy_band_for_uq,
    UqEnvelopeOptions,
};
pub use uq_dir::{from_uq_dir, rub_band_from_uq_dir};

pub use crate::pai::polyline::{origin_speeds, split_at_level, Part};

/// Rub-indicator threshold of a healthy spectrum when a file stores none
/// (README, `measure`: white noise and leakage stay below it).
pub const DEFAULT_INDICATOR_THRESHOLD: f64 = 3e-7;

/// The paper's amplitude factor: 500 rad/s per mm = 5e5 rad/s per m.
pub const DEFAULT_A_SCALE: f64 = 5e5;

/// Clearance used for the no-rub (linear) reference model \[m\]: far above
/// any amplitude, so the sweep never leaves the linear march.
pub const NO_RUB_CLEARANCE: f64 = 1.0;
