//! # Response envelopes: on-device rub checks against host-computed bands
//!
//! A condition-monitoring device measures the LP speed ω1 and a whirl
//! amplitude (r_h of the HP rotor at the rub plane, or r_l of the LP rotor)
//! and asks: *is this amplitude what the model predicts at this speed?* The
//! host (`dualrub envelope export`) computes the answer's reference — an
//! interval **response band** of one rotor, e.g. the range of the response
//! under interval-uncertain parameters (UQ), or the deterministic response ±
//! a margin — and stores it in a small binary file ([`format`]). This module
//! holds one band in caller-provided, fixed-capacity storage ([`Band`]) and
//! answers the question with [`check`] → [`Verdict`]. No allocation, no
//! panics, no `unsafe`.
//!
//! ## The polar (PAI) form of a band
//!
//! Near the rub bands the response is multi-valued in ω1 (the hysteresis band
//! between the folds, ~1108–1114 rad/s for the reference rotor), so a band
//! cannot be stored as r_lo(ω1) ≤ r ≤ r_hi(ω1). The polar angle
//! interpolation (PAI) of the paper stores it in polar coordinates around a
//! few **origins** (ω0, r0) in the plane (x, y) = (ω1 − ω0, (r − r0)·A),
//! where the amplitude factor A (`a_scale`, rad/s per metre; 5e5 in SI for the
//! paper's "500 per mm") makes both axes comparable:
//!
//! ```text
//! ω1 = ω0 + ρ cos α,     r = r0 + ρ sin α / A
//! ```
//!
//! One origin and its samples form a **sector**: strictly increasing angle
//! samples α_0 < … < α_{n−1} and, at each, the lower and upper radius
//! ρ_lo(α_j) ≤ ρ_hi(α_j) of the band (rad/s, i.e. in the scaled plane). Each
//! part of the response curve that is single-valued in the polar angle gets
//! its own sector (the PAI splits the curve where it crosses r = r0), so the
//! part's band *is* single-valued in α even where it folds over in ω1.
//! A [`Band`] is a list of sectors; a [`BandId`] says which rotor
//! ([`Rotor`]) and what it describes ([`Kind`]: the rub envelope, or the
//! **healthy** no-rub reference — the linear response band).
//!
//! ## Which points are in a band
//!
//! Between two angle samples the band edges are the **straight chords**
//! between the back-transformed samples (what a plot of the samples draws;
//! with the PAI's dense angle grids the chord differs from any smooth
//! interpolant by far less than the band width). So sector k, samples j and
//! j+1, cover the quadrilateral
//!
//! ```text
//! Q_kj = ( P(α_j, ρ_lo,j), P(α_j+1, ρ_lo,j+1), P(α_j+1, ρ_hi,j+1), P(α_j, ρ_hi,j) ),
//! ```
//!
//! bounded by the two rays and the two chords, and **the band is the union
//! of all Q_kj of all sectors** (closed). Mapping a measured point (ω1, r) to
//! a sector: in sector k it has the polar coordinates
//! θ = atan2((r − r0)·A, ω1 − ω0) (taken ± 2π if needed to fall into the
//! sector's angular span [α_0, α_{n−1}]) and ρ = √(x² + y²); it belongs to
//! that sector's band iff θ lies in the span, α_j ≤ θ ≤ α_j+1, and
//! ρ_lo(θ) ≤ ρ ≤ ρ_hi(θ) with ρ_lo(θ), ρ_hi(θ) where the ray at θ meets the
//! two chords. [`locate`] returns that sector, j, θ and the radii. A point
//! may lie in the span of several sectors (their wedges overlap far from the
//! curve) — it is in the band if it is in the band of *any* of them.
//!
//! ## The check and what the margin means
//!
//! [`check`] intersects the vertical line at the measured ω1 with the band:
//! the result is the set of amplitudes the band admits at that speed, a
//! union of intervals (one interval where the response is single-valued,
//! several across the hysteresis band). Then
//!
//! * [`Verdict::Inside`] — r is in one of them;
//! * [`Verdict::Above`] `{ margin }` — r is above all of them, by `margin`
//!   **metres of amplitude** (r − the highest admissible amplitude);
//! * [`Verdict::Below`] `{ margin }` — below all of them, by `margin` metres;
//! * [`Verdict::Between`] — in a gap between two branches (only where the
//!   band is multi-valued), with the distances to both;
//! * [`Verdict::OutOfRange`] — the band admits nothing at this ω1 (outside
//!   its speed range);
//! * [`Verdict::InvalidInput`] — ω1 or r is NaN or infinite.
//!
//! The margin is measured **vertically, at the measured speed**, not along
//! the polar ray: the speed of a running machine is known precisely (a
//! tachometer), the amplitude is the quantity being judged, and a vertical
//! distance is a plain amplitude in metres. A radial distance in the polar
//! plane mixes speed and amplitude with the arbitrary weight A; near α ≈ 0
//! or π (the flanks where the curve crosses r0) it is almost purely a speed
//! difference, and dividing it by A would give a meaningless "amplitude".
//!
//! ## Healthy vs rub
//!
//! [`assess`] combines the verdicts of the rub envelope and the healthy band
//! of the same rotor into a [`Condition`]: inside only the rub envelope is
//! "consistent with rub at this clearance" ([`Condition::Rub`]), outside both
//! is [`Condition::Anomalous`]. Outside the rub bands the two coincide (no
//! contact, the response is the linear one), which gives [`Condition::Both`].
//! The healthy band comes from no-rub responses that ignore the clearance;
//! [`assess_with_clearance`] clips it at δ for the HP rotor, so an HP
//! amplitude above δ is never [`Condition::Healthy`] ([`clearance`]).
//!
//! ## Storage and sources
//!
//! [`check`] and [`locate`] work on any [`BandSource`]: a [`Band`] (samples
//! copied into fixed-capacity arrays of f32 or f64, e.g. in a static), a
//! [`FileBand`] (read in place from a validated file — e.g. `include_bytes!`
//! in flash, no RAM at all), or the host's own band type. The arithmetic is
//! always f64 and identical for all sources, so the same values give the
//! same verdict, bit for bit, on the host and on the target.
//!
//! ```
//! use dualrub_core::envelope::{check, Band, BandId, Kind, Rotor, SectorParams, Verdict};
//! // One sector: origin (1000 rad/s, 1e-4 m), A = 5e5; a half ring 20..30 rad/s
//! // in the scaled plane, i.e. amplitudes 1e-4 + (40..60) µm straight above ω0.
//! let mut band: Band<f64, 1, 16> = Band::new(BandId { rotor: Rotor::Hp, kind: Kind::Rub });
//! let alpha = [0.0, 0.5, 1.0, 1.5707963267948966, 2.0, 2.5, 3.141592653589793];
//! let p = SectorParams { omega0: 1000.0, r0: 1e-4, a_scale: 5e5 };
//! band.push_sector(p, &alpha, &[20.0; 7], &[30.0; 7]).unwrap();
//! assert_eq!(check(&band, 1000.0, 1.5e-4), Verdict::Inside);
//! let Verdict::Above { margin } = check(&band, 1000.0, 1.7e-4) else { panic!() };
//! assert!((margin - 1e-5).abs() < 1e-9); // 10 µm above the band's top at 1000 rad/s
//! assert_eq!(check(&band, 1100.0, 1.5e-4), Verdict::OutOfRange);
//! ```

mod band;
mod check;
pub mod clearance;
mod condition;
pub use crate::crc;
pub mod format;
mod id;
mod locate;
mod polar;
mod sector;
pub mod spectrum;

pub use band::{Band, BandSector, Sample};
pub use check::{check, omega_range, Verdict};
pub use clearance::{assess_with_clearance, clip_healthy};
pub use condition::{assess, Condition};
pub use format::{
    Count, EnvelopeFile, Extension, FileBand, FileIndicator, FileSector, FormatError, ValueError,
};
pub use id::{BandId, Kind, Precision, Rotor};
pub use locate::{locate, Location};
pub use polar::{chord_radius, polyline_radius, SectorParams};
pub use sector::{validate_sector, BandSource, SamplePoint, SectorSource, ALPHA_LIMIT};
pub use spectrum::{
    check_indicator, diagnose, Diagnosis, IndicatorCell, IndicatorSlices, IndicatorSource,
};
