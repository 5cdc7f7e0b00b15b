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

pub mod clearance;
pub mod crc;
pub mod format;

pub use clearance::{assess_with_clearance, clip_healthy};

pub use format::{Count, EnvelopeFile, FileBand, FileSector, FormatError, ValueError};

use core::f64::consts::{PI, TAU};
use core::fmt;

// ---------------------------------------------------------------------------
// Identification
// ---------------------------------------------------------------------------

/// Which rotor's amplitude a band describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Rotor {
    /// LP rotor, amplitude r_l (file code 0).
    Lp,
    /// HP rotor at the rub plane, amplitude r_h (file code 1).
    Hp,
}

impl Rotor {
    /// Both rotors, in file-code order.
    pub const ALL: [Rotor; 2] = [Rotor::Lp, Rotor::Hp];

    /// The code in the file.
    pub const fn code(self) -> u8 {
        match self {
            Rotor::Lp => 0,
            Rotor::Hp => 1,
        }
    }

    /// The rotor of a file code.
    pub const fn from_code(code: u8) -> Option<Rotor> {
        match code {
            0 => Some(Rotor::Lp),
            1 => Some(Rotor::Hp),
            _ => None,
        }
    }

    /// `"lp"` or `"hp"`.
    pub const fn name(self) -> &'static str {
        match self {
            Rotor::Lp => "lp",
            Rotor::Hp => "hp",
        }
    }
}

/// What a band describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// The response band with rub-impact at the model's clearance (file code 0).
    Rub,
    /// The healthy reference: the no-rub (linear) response band (file code 1).
    Healthy,
}

impl Kind {
    /// Both kinds, in file-code order.
    pub const ALL: [Kind; 2] = [Kind::Rub, Kind::Healthy];

    /// The code in the file.
    pub const fn code(self) -> u8 {
        match self {
            Kind::Rub => 0,
            Kind::Healthy => 1,
        }
    }

    /// The kind of a file code.
    pub const fn from_code(code: u8) -> Option<Kind> {
        match code {
            0 => Some(Kind::Rub),
            1 => Some(Kind::Healthy),
            _ => None,
        }
    }

    /// `"rub"` or `"healthy"`.
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Rub => "rub",
            Kind::Healthy => "healthy",
        }
    }
}

/// Identifies a band within a file: rotor and kind (unique per file).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BandId {
    /// Whose amplitude.
    pub rotor: Rotor,
    /// Rub envelope or healthy reference.
    pub kind: Kind,
}

impl BandId {
    /// Shorthand constructor.
    pub const fn new(rotor: Rotor, kind: Kind) -> Self {
        BandId { rotor, kind }
    }
}

impl fmt::Display for BandId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}_{}", self.rotor.name(), self.kind.name())
    }
}

/// Width of the stored values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    /// IEEE-754 binary32, 4 bytes.
    F32,
    /// IEEE-754 binary64, 8 bytes.
    F64,
}

impl Precision {
    /// Bytes per value (the format's value-width byte).
    pub const fn width(self) -> u8 {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }

    /// The precision of a value-width byte.
    pub const fn from_width(width: u8) -> Option<Precision> {
        match width {
            4 => Some(Precision::F32),
            8 => Some(Precision::F64),
            _ => None,
        }
    }

    /// Rounds `v` to this precision (identity for f64).
    pub fn round(self, v: f64) -> f64 {
        match self {
            Precision::F32 => v as f32 as f64,
            Precision::F64 => v,
        }
    }

    /// `"f32"` or `"f64"`.
    pub const fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }
}

// ---------------------------------------------------------------------------
// Sectors, samples, sources
// ---------------------------------------------------------------------------

/// The polar origin of one sector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectorParams {
    /// Origin speed ω0 \[rad/s\].
    pub omega0: f64,
    /// Origin amplitude r0 \[m\].
    pub r0: f64,
    /// Amplitude factor A [rad/s per m] (> 0): y = (r − r0)·A.
    pub a_scale: f64,
}

impl SectorParams {
    /// Polar coordinates (θ ∈ (−π, π], ρ ≥ 0) of the point (ω1, r) around
    /// this origin.
    pub fn to_polar(&self, omega1: f64, amplitude: f64) -> (f64, f64) {
        let x = omega1 - self.omega0;
        let y = (amplitude - self.r0) * self.a_scale;
        (libm::atan2(y, x), libm::hypot(x, y))
    }

    /// The back-transform: (ω1, r) = (ω0 + ρ cos α, r0 + ρ sin α / A).
    pub fn to_plane(&self, alpha: f64, rho: f64) -> (f64, f64) {
        let (s, c) = libm::sincos(alpha);
        (self.omega0 + rho * c, self.r0 + rho * s / self.a_scale)
    }
}

/// One angle sample of a sector, as f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplePoint {
    /// Polar angle α_j \[rad\].
    pub alpha: f64,
    /// Lower radius ρ_lo(α_j) [rad/s, scaled plane].
    pub rho_lo: f64,
    /// Upper radius ρ_hi(α_j) ≥ ρ_lo.
    pub rho_hi: f64,
}

/// Read access to one sector (validated data: see [`format`] for the rules).
pub trait SectorSource {
    /// The origin.
    fn params(&self) -> SectorParams;
    /// Number of angle samples (≥ 2).
    fn len(&self) -> usize;
    /// Sample `j` (`None` if `j ≥ len()`).
    fn sample(&self, j: usize) -> Option<SamplePoint>;
    /// `len() == 0` (never true for validated data).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Read access to one band: its id and its sectors.
pub trait BandSource {
    /// A borrowed sector.
    type Sector<'s>: SectorSource
    where
        Self: 's;
    /// Rotor and kind.
    fn id(&self) -> BandId;
    /// Number of sectors.
    fn sector_count(&self) -> usize;
    /// Sector `k` (`None` if `k ≥ sector_count()`).
    fn sector(&self, k: usize) -> Option<Self::Sector<'_>>;
}

impl<B: BandSource + ?Sized> BandSource for &B {
    type Sector<'s>
        = B::Sector<'s>
    where
        Self: 's;
    fn id(&self) -> BandId {
        (**self).id()
    }
    fn sector_count(&self) -> usize {
        (**self).sector_count()
    }
    fn sector(&self, k: usize) -> Option<Self::Sector<'_>> {
        (**self).sector(k)
    }
}

// ---------------------------------------------------------------------------
// Validation (shared by the parser, the in-memory builder and the writer)
// ---------------------------------------------------------------------------

/// Largest |α| accepted \[rad\] (angles may be unwrapped past ±π).
pub const ALPHA_LIMIT: f64 = 2.0 * TAU;

/// Checks one sector: origin finite, A > 0 finite, ≥ 2 samples, α finite,
/// |α| ≤ [`ALPHA_LIMIT`], strictly increasing with steps < π and a span
/// α_{n−1} − α_0 ≤ 2π, 0 ≤ ρ_lo ≤ ρ_hi, all finite. Returns the offending
/// sample index with the reason.
pub fn validate_sector<S: SectorSource + ?Sized>(s: &S) -> Result<(), (u32, ValueError)> {
    let p = s.params();
    if !p.omega0.is_finite() {
        return Err((0, ValueError::Omega0));
    }
    if !p.r0.is_finite() {
        return Err((0, ValueError::R0));
    }
    if !(p.a_scale.is_finite() && p.a_scale > 0.0) {
        return Err((0, ValueError::AScale));
    }
    let n = s.len();
    let mut first = 0.0;
    let mut prev = 0.0;
    for j in 0..n {
        let idx = j as u32;
        let Some(q) = s.sample(j) else {
            return Err((idx, ValueError::Missing));
        };
        if !(q.alpha.is_finite() && libm::fabs(q.alpha) <= ALPHA_LIMIT) {
            return Err((idx, ValueError::Alpha));
        }
        if j == 0 {
            first = q.alpha;
        } else {
            // `!(a > b)` rejects NaN too (already excluded above).
            if q.alpha <= prev {
                return Err((idx, ValueError::AlphaNotIncreasing));
            }
            if q.alpha - prev >= PI {
                return Err((idx, ValueError::AlphaStep));
            }
            if q.alpha - first > TAU {
                return Err((idx, ValueError::AlphaSpan));
            }
        }
        prev = q.alpha;
        if !(q.rho_lo.is_finite() && q.rho_lo >= 0.0) {
            return Err((idx, ValueError::RhoLo));
        }
        if !(q.rho_hi.is_finite() && q.rho_hi >= q.rho_lo) {
            return Err((idx, ValueError::RhoHi));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Fixed-capacity storage
// ---------------------------------------------------------------------------

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// Element type of [`Band`] storage: `f32` or `f64`.
pub trait Sample: Copy + PartialOrd + sealed::Sealed {
    /// Its [`Precision`].
    const PRECISION: Precision;
    /// Zero.
    const ZERO: Self;
    /// Widens to f64 (exact).
    fn to_f64(self) -> f64;
    /// Narrows from f64 (rounds to nearest for f32).
    fn from_f64(v: f64) -> Self;
}

impl Sample for f32 {
    const PRECISION: Precision = Precision::F32;
    const ZERO: Self = 0.0;
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

impl Sample for f64 {
    const PRECISION: Precision = Precision::F64;
    const ZERO: Self = 0.0;
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
}

#[derive(Clone, Copy, Debug)]
struct Slot {
    params: SectorParams,
    start: usize,
    len: usize,
}

/// An unused slot: all zero, so that `Band::new(BandId { rotor: Lp, kind:
/// Rub })` (codes 0, 0) is all-zero bytes and a static or a `ptr::write` of
/// it compiles to `.bss` / a memset.
const EMPTY_SLOT: Slot = Slot {
    params: SectorParams {
        omega0: 0.0,
        r0: 0.0,
        a_scale: 0.0,
    },
    start: 0,
    len: 0,
};

/// One band in fixed-capacity storage: at most `S` sectors and `N` angle
/// samples in all (pooled: sectors may differ in length), values stored as
/// `T` (`f32` or `f64`). Size ≈ 32·S + 3·N·`size_of::<T>()` bytes; `new` is a
/// `const fn`, so a `static` goes to `.bss`.
///
/// Fill it from a file with [`Band::load`] / [`Band::load_bytes`] or in
/// memory with [`Band::push_sector`]; query it with [`check`] / [`locate`]
/// (or the methods of the same names).
#[derive(Clone, Debug)]
pub struct Band<T: Sample, const S: usize, const N: usize> {
    id: BandId,
    sectors: [Slot; S],
    sector_count: usize,
    alpha: [T; N],
    lo: [T; N],
    hi: [T; N],
    sample_count: usize,
}

impl<T: Sample, const S: usize, const N: usize> Band<T, S, N> {
    /// Sector capacity.
    pub const SECTOR_CAPACITY: usize = S;
    /// Sample capacity (all sectors together).
    pub const SAMPLE_CAPACITY: usize = N;

    /// An empty band (no sectors: every check is `OutOfRange`).
    pub const fn new(id: BandId) -> Self {
        Band {
            id,
            sectors: [EMPTY_SLOT; S],
            sector_count: 0,
            alpha: [T::ZERO; N],
            lo: [T::ZERO; N],
            hi: [T::ZERO; N],
            sample_count: 0,
        }
    }

    /// Removes all sectors and sets the id.
    pub fn clear(&mut self, id: BandId) {
        self.id = id;
        self.sector_count = 0;
        self.sample_count = 0;
    }

    /// Number of samples in use (all sectors).
    pub fn sample_count(&self) -> usize {
        self.sample_count
    }

    /// Appends a sector from f64 arrays (rounded to `T`), validated like a
    /// file's sector ([`validate_sector`]; `band` = 0 in the error). On
    /// error the band is unchanged.
    pub fn push_sector(
        &mut self,
        params: SectorParams,
        alpha: &[f64],
        rho_lo: &[f64],
        rho_hi: &[f64],
    ) -> Result<(), FormatError> {
        let n = alpha.len();
        let sector = self.sector_count;
        if rho_lo.len() != n || rho_hi.len() != n {
            return Err(FormatError::BadValue {
                band: 0,
                sector: sector as u8,
                sample: n.min(rho_lo.len()).min(rho_hi.len()) as u32,
                what: ValueError::Missing,
            });
        }
        if !(format::MIN_SAMPLES..=format::MAX_SAMPLES).contains(&n) {
            return Err(FormatError::BadCount {
                what: Count::Samples,
                found: n as u32,
            });
        }
        self.push_with(params, n, |j| {
            Some(SamplePoint {
                alpha: *alpha.get(j)?,
                rho_lo: *rho_lo.get(j)?,
                rho_hi: *rho_hi.get(j)?,
            })
        })
    }

    /// Appends a sector of `n` samples produced by `sample(j)` (rounded to
    /// `T`, then validated). On error the band is unchanged.
    fn push_with(
        &mut self,
        params: SectorParams,
        n: usize,
        sample: impl Fn(usize) -> Option<SamplePoint>,
    ) -> Result<(), FormatError> {
        let sector = self.sector_count;
        if sector >= S {
            return Err(FormatError::Capacity {
                what: Count::Sectors,
                needed: (sector + 1) as u32,
                capacity: S as u32,
            });
        }
        let start = self.sample_count;
        let end = match start.checked_add(n) {
            Some(e) if e <= N => e,
            _ => {
                return Err(FormatError::Capacity {
                    what: Count::Samples,
                    needed: start.saturating_add(n).min(u32::MAX as usize) as u32,
                    capacity: N as u32,
                })
            }
        };
        let round = |v: f64| T::from_f64(v).to_f64();
        let params = SectorParams {
            omega0: round(params.omega0),
            r0: round(params.r0),
            a_scale: round(params.a_scale),
        };
        // Copy (rounded), then validate what is stored.
        for j in 0..n {
            let Some(q) = sample(j) else {
                return Err(FormatError::BadValue {
                    band: 0,
                    sector: sector as u8,
                    sample: j as u32,
                    what: ValueError::Missing,
                });
            };
            let i = start + j;
            if let (Some(a), Some(l), Some(h)) = (
                self.alpha.get_mut(i),
                self.lo.get_mut(i),
                self.hi.get_mut(i),
            ) {
                *a = T::from_f64(q.alpha);
                *l = T::from_f64(q.rho_lo);
                *h = T::from_f64(q.rho_hi);
            }
        }
        let view = BandSector {
            params,
            alpha: self.alpha.get(start..end).unwrap_or(&[]),
            lo: self.lo.get(start..end).unwrap_or(&[]),
            hi: self.hi.get(start..end).unwrap_or(&[]),
        };
        validate_sector(&view).map_err(|(sample, what)| FormatError::BadValue {
            band: 0,
            sector: sector as u8,
            sample,
            what,
        })?;
        if let Some(slot) = self.sectors.get_mut(sector) {
            *slot = Slot {
                params,
                start,
                len: n,
            };
        }
        self.sector_count = sector + 1;
        self.sample_count = end;
        Ok(())
    }

    /// Replaces the contents with band `id` of a validated file. Needs
    /// `T` at least as wide as the file's values (an f64 file does not go
    /// into f32 storage: [`FormatError::PrecisionLoss`]) and enough
    /// capacity ([`FormatError::Capacity`]); on error the band is empty.
    pub fn load(&mut self, file: &EnvelopeFile<'_>, id: BandId) -> Result<(), FormatError> {
        self.clear(id);
        if T::PRECISION == Precision::F32 && file.precision() == Precision::F64 {
            return Err(FormatError::PrecisionLoss);
        }
        let band = file.find(id).ok_or(FormatError::NoSuchBand { id })?;
        let sectors = band.sector_count();
        if sectors > S {
            return Err(FormatError::Capacity {
                what: Count::Sectors,
                needed: sectors as u32,
                capacity: S as u32,
            });
        }
        let samples = band.sample_total();
        if samples > N {
            return Err(FormatError::Capacity {
                what: Count::Samples,
                needed: samples as u32,
                capacity: N as u32,
            });
        }
        for k in 0..sectors {
            let Some(s) = band.sector(k) else {
                self.clear(id);
                return Err(FormatError::Truncated {
                    needed: 0,
                    found: 0,
                });
            };
            if let Err(e) = self.push_with(s.params(), s.len(), |j| s.sample(j)) {
                self.clear(id);
                return Err(e);
            }
        }
        Ok(())
    }

    /// [`EnvelopeFile::parse`] then [`Band::load`].
    pub fn load_bytes(&mut self, bytes: &[u8], id: BandId) -> Result<(), FormatError> {
        self.clear(id);
        let file = EnvelopeFile::parse(bytes)?;
        self.load(&file, id)
    }

    /// [`check`] on this band.
    pub fn check(&self, omega1: f64, amplitude: f64) -> Verdict {
        check(self, omega1, amplitude)
    }

    /// [`locate`] on this band.
    pub fn locate(&self, omega1: f64, amplitude: f64) -> Option<Location> {
        locate(self, omega1, amplitude)
    }
}

/// A sector of a [`Band`].
#[derive(Clone, Copy, Debug)]
pub struct BandSector<'a, T: Sample> {
    params: SectorParams,
    alpha: &'a [T],
    lo: &'a [T],
    hi: &'a [T],
}

impl<T: Sample> SectorSource for BandSector<'_, T> {
    fn params(&self) -> SectorParams {
        self.params
    }
    fn len(&self) -> usize {
        self.alpha.len()
    }
    #[inline]
    fn sample(&self, j: usize) -> Option<SamplePoint> {
        Some(SamplePoint {
            alpha: self.alpha.get(j)?.to_f64(),
            rho_lo: self.lo.get(j)?.to_f64(),
            rho_hi: self.hi.get(j)?.to_f64(),
        })
    }
}

impl<T: Sample, const S: usize, const N: usize> BandSource for Band<T, S, N> {
    type Sector<'s>
        = BandSector<'s, T>
    where
        Self: 's;
    fn id(&self) -> BandId {
        self.id
    }
    fn sector_count(&self) -> usize {
        self.sector_count
    }
    fn sector(&self, k: usize) -> Option<BandSector<'_, T>> {
        if k >= self.sector_count {
            return None;
        }
        let slot = self.sectors.get(k)?;
        let range = slot.start..slot.start.checked_add(slot.len)?;
        Some(BandSector {
            params: slot.params,
            alpha: self.alpha.get(range.clone())?,
            lo: self.lo.get(range.clone())?,
            hi: self.hi.get(range)?,
        })
    }
}

// ---------------------------------------------------------------------------
// The check
// ---------------------------------------------------------------------------

/// Where a measured amplitude lies relative to a band at the measured speed
/// (see the [module docs](self) for the geometry). Margins are metres of
/// amplitude, > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    /// Inside the band.
    Inside,
    /// Above every amplitude the band admits at this speed, by `margin` \[m\].
    Above {
        /// r − (highest admissible amplitude) \[m\].
        margin: f64,
    },
    /// Below every amplitude the band admits at this speed, by `margin` \[m\].
    Below {
        /// (lowest admissible amplitude) − r \[m\].
        margin: f64,
    },
    /// Between two branches of a multi-valued band (a gap in the admissible
    /// amplitudes at this speed).
    Between {
        /// r − (nearest admissible amplitude below r) \[m\].
        above: f64,
        /// (nearest admissible amplitude above r) − r \[m\].
        below: f64,
    },
    /// The band admits no amplitude at this speed.
    OutOfRange,
    /// ω1 or the amplitude is NaN or infinite.
    InvalidInput,
}

impl Verdict {
    /// Short machine-readable name: `inside`, `above`, `below`, `between`,
    /// `out_of_range`, `invalid_input`.
    pub const fn code(&self) -> &'static str {
        match self {
            Verdict::Inside => "inside",
            Verdict::Above { .. } => "above",
            Verdict::Below { .. } => "below",
            Verdict::Between { .. } => "between",
            Verdict::OutOfRange => "out_of_range",
            Verdict::InvalidInput => "invalid_input",
        }
    }

    /// The signed margin \[m\]: + for `Above`, − for `Below`, 0 otherwise
    /// (`Between`: the smaller distance, signed towards it).
    pub fn signed_margin(&self) -> f64 {
        match *self {
            Verdict::Above { margin } => margin,
            Verdict::Below { margin } => -margin,
            Verdict::Between { above, below } => {
                if above <= below {
                    above
                } else {
                    -below
                }
            }
            _ => 0.0,
        }
    }

    /// The two distances of any verdict, (`above`, `below`) \[m\]: how far r is
    /// above the nearest admissible amplitude below it, and below the
    /// nearest admissible amplitude above it; 0 where there is none
    /// (`Above { margin }` → (margin, 0), `Below { margin }` → (0, margin),
    /// `Between { above, below }` → (above, below), others → (0, 0)). The
    /// firmware prints these, so they are what the host compares.
    pub fn distances(&self) -> (f64, f64) {
        match *self {
            Verdict::Above { margin } => (margin, 0.0),
            Verdict::Below { margin } => (0.0, margin),
            Verdict::Between { above, below } => (above, below),
            _ => (0.0, 0.0),
        }
    }

    /// `true` for [`Verdict::Inside`].
    pub const fn is_inside(&self) -> bool {
        matches!(self, Verdict::Inside)
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Verdict::Inside => f.write_str("inside"),
            Verdict::Above { margin } => write!(f, "above by {margin:e} m"),
            Verdict::Below { margin } => write!(f, "below by {margin:e} m"),
            Verdict::Between { above, below } => write!(
                f,
                "between branches ({above:e} m above one, {below:e} m below the next)"
            ),
            Verdict::OutOfRange => f.write_str("out of range"),
            Verdict::InvalidInput => f.write_str("invalid input"),
        }
    }
}

/// Running result of one check.
struct Acc {
    r: f64,
    inside: bool,
    hit: bool,
    /// Smallest r − b over admissible intervals [a, b] with b < r.
    down: f64,
    /// Smallest a − r over admissible intervals with a > r.
    up: f64,
}

impl Acc {
    #[inline]
    fn add(&mut self, a: f64, b: f64) {
        self.hit = true;
        if a <= self.r && self.r <= b {
            self.inside = true;
        } else if b < self.r {
            let d = self.r - b;
            if d < self.down {
                self.down = d;
            }
        } else {
            let d = a - self.r;
            if d < self.up {
                self.up = d;
            }
        }
    }

    fn verdict(&self) -> Verdict {
        if self.inside {
            Verdict::Inside
        } else if !self.hit {
            Verdict::OutOfRange
        } else {
            match (self.down.is_finite(), self.up.is_finite()) {
                (true, true) => Verdict::Between {
                    above: self.down,
                    below: self.up,
                },
                (true, false) => Verdict::Above { margin: self.down },
                (false, true) => Verdict::Below { margin: self.up },
                // An interval was hit, so one side is finite.
                (false, false) => Verdict::OutOfRange,
            }
        }
    }
}

/// Cartesian vertices (scaled plane, relative to the origin) of one sample:
/// (x_lo, y_lo, x_hi, y_hi).
#[derive(Clone, Copy)]
struct Verts {
    xl: f64,
    yl: f64,
    xh: f64,
    yh: f64,
}

/// Below this, a sine or cosine of a stored angle is taken as exactly 0:
/// the stored ±π/2 and ±π are the doubles nearest to them, whose cosine
/// (sine) is ~6e-17 (1.2e-16), not 0. Snapping makes a band edge on the ray
/// α = ±π/2 exactly vertical at ω0 (e.g. a band that starts at 0 rad/s
/// answers at 0 rad/s) and one on α = 0, ±π exactly on r = r0; the vertex
/// moves by < 1e-15·ρ.
const SNAP: f64 = 1e-15;

#[inline]
fn sincos_snapped(alpha: f64) -> (f64, f64) {
    let (mut s, mut c) = libm::sincos(alpha);
    if libm::fabs(s) < SNAP {
        s = 0.0;
    }
    if libm::fabs(c) < SNAP {
        c = 0.0;
    }
    (s, c)
}

#[inline]
fn verts(q: &SamplePoint) -> Verts {
    let (s, c) = sincos_snapped(q.alpha);
    Verts {
        xl: q.rho_lo * c,
        yl: q.rho_lo * s,
        xh: q.rho_hi * c,
        yh: q.rho_hi * s,
    }
}

/// Intersects the vertical line x = `x` with the quadrilateral between
/// samples with vertices `v0`, `v1` and feeds the amplitude interval to
/// `acc`. The quadrilateral is convex (two of its sides lie on rays from the
/// origin less than π apart, and each of the other two vertices lies on the
/// inner side of the opposite ray's line), so the line meets it in one
/// closed interval: from the lowest to the highest point where it meets an
/// edge (edges counted closed; a vertical edge on the line contributes both
/// ends).
#[inline]
fn quad(v0: &Verts, v1: &Verts, x: f64, p: &SectorParams, acc: &mut Acc) {
    let pts = [
        (v0.xl, v0.yl),
        (v1.xl, v1.yl),
        (v1.xh, v1.yh),
        (v0.xh, v0.yh),
    ];
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut take = |y: f64| {
        if y < lo {
            lo = y;
        }
        if y > hi {
            hi = y;
        }
    };
    for e in 0..4 {
        let (xa, ya) = pts[e];
        let (xb, yb) = pts[(e + 1) & 3];
        if xa == xb {
            if xa == x {
                take(ya);
                take(yb);
            }
        } else if (xa <= x && x <= xb) || (xb <= x && x <= xa) {
            take(ya + (x - xa) * (yb - ya) / (xb - xa));
        }
    }
    if lo <= hi {
        acc.add(p.r0 + lo / p.a_scale, p.r0 + hi / p.a_scale);
    }
}

fn scan_sector<S: SectorSource>(s: &S, omega1: f64, acc: &mut Acc) {
    let p = s.params();
    let x = omega1 - p.omega0;
    let ax = libm::fabs(x);
    let n = s.len();
    let Some(mut a) = s.sample(0) else { return };
    let mut va: Option<Verts> = None;
    for j in 1..n {
        let Some(b) = s.sample(j) else { return };
        // The quad lies in the disc of radius max ρ_hi of its two samples
        // (computed vertices never leave it: |ρ·cos| ≤ ρ in IEEE rounding):
        // skip it without trigonometry when the line misses that disc.
        let reach = if a.rho_hi > b.rho_hi {
            a.rho_hi
        } else {
            b.rho_hi
        };
        if ax <= reach {
            let v0 = match va {
                Some(v) => v,
                None => verts(&a),
            };
            let v1 = verts(&b);
            quad(&v0, &v1, x, &p, acc);
            if acc.inside {
                return;
            }
            va = Some(v1);
        } else {
            va = None;
        }
        a = b;
    }
}

/// The verdict for a measured amplitude `amplitude` \[m\] at LP speed
/// `omega1` \[rad/s\] (see the [module docs](self): vertical cross-section of
/// the band at `omega1`, margins in metres of amplitude). Cost: one pass
/// over the samples, trigonometry only for quadrilaterals within reach of
/// the speed; no allocation, constant stack.
pub fn check<B: BandSource + ?Sized>(band: &B, omega1: f64, amplitude: f64) -> Verdict {
    if !(omega1.is_finite() && amplitude.is_finite()) {
        return Verdict::InvalidInput;
    }
    let mut acc = Acc {
        r: amplitude,
        inside: false,
        hit: false,
        down: f64::INFINITY,
        up: f64::INFINITY,
    };
    for k in 0..band.sector_count() {
        if let Some(s) = band.sector(k) {
            scan_sector(&s, omega1, &mut acc);
            if acc.inside {
                break;
            }
        }
    }
    acc.verdict()
}

/// Where a point lies in a sector's band (from [`locate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    /// Sector index.
    pub sector: usize,
    /// j with α_j ≤ θ ≤ α_{j+1}.
    pub sample: usize,
    /// The point's polar angle θ in this sector \[rad\] (unwrapped into the
    /// sector's span).
    pub alpha: f64,
    /// The point's polar radius ρ \[rad/s\].
    pub rho: f64,
    /// ρ_lo(θ): where the ray at θ meets the lower chord.
    pub rho_lo: f64,
    /// ρ_hi(θ): where the ray at θ meets the upper chord.
    pub rho_hi: f64,
}

/// Radius at which the ray at `theta` (α1 ≤ θ ≤ α2, α2 − α1 < π) meets the
/// chord from (α1, ρ1) to (α2, ρ2) in the scaled polar plane: the band
/// between samples as [`check`] and [`locate`] see it. Outside [α1, α2] the
/// nearer end's radius; 0 if the chord does not meet the ray. The host
/// builds its envelope sectors with this same function.
pub fn chord_radius(a1: f64, r1: f64, a2: f64, r2: f64, theta: f64) -> f64 {
    if theta <= a1 {
        return r1;
    }
    if theta >= a2 {
        return r2;
    }
    let den = r1 * libm::sin(theta - a1) + r2 * libm::sin(a2 - theta);
    if den > 0.0 {
        r1 * r2 * libm::sin(a2 - a1) / den
    } else {
        0.0
    }
}

/// The first sector (in order) whose band contains the point, with the
/// sample interval, the point's polar coordinates there and the band's
/// radii on its ray; `None` if no sector's band contains it. This is the
/// sector-and-angle view of [`check`]'s `Inside` (the two agree except for
/// rounding on the band's edges). Cost: O(sectors · log samples).
pub fn locate<B: BandSource + ?Sized>(band: &B, omega1: f64, amplitude: f64) -> Option<Location> {
    if !(omega1.is_finite() && amplitude.is_finite()) {
        return None;
    }
    for k in 0..band.sector_count() {
        let Some(s) = band.sector(k) else { continue };
        let n = s.len();
        let (Some(first), Some(last)) = (s.sample(0), s.sample(n.wrapping_sub(1))) else {
            continue;
        };
        let p = s.params();
        let (mut theta, rho) = p.to_polar(omega1, amplitude);
        if theta < first.alpha {
            theta += TAU;
        } else if theta > last.alpha {
            theta -= TAU;
        }
        if !(first.alpha <= theta && theta <= last.alpha) {
            continue;
        }
        // Largest j < n−1 with α_j ≤ θ.
        let (mut lo, mut hi) = (0usize, n - 1);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            match s.sample(mid) {
                Some(q) if q.alpha <= theta => lo = mid,
                Some(_) => hi = mid,
                None => break,
            }
        }
        let (Some(a), Some(b)) = (s.sample(lo), s.sample(lo + 1)) else {
            continue;
        };
        let rho_lo = chord_radius(a.alpha, a.rho_lo, b.alpha, b.rho_lo, theta);
        let rho_hi = chord_radius(a.alpha, a.rho_hi, b.alpha, b.rho_hi, theta);
        if rho_lo <= rho && rho <= rho_hi {
            return Some(Location {
                sector: k,
                sample: lo,
                alpha: theta,
                rho,
                rho_lo,
                rho_hi,
            });
        }
    }
    None
}

/// Smallest and largest ω1 \[rad/s\] of any band vertex: the speed range in
/// which [`check`] can answer other than `OutOfRange` (`None` for an empty
/// band).
pub fn omega_range<B: BandSource + ?Sized>(band: &B) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for k in 0..band.sector_count() {
        let Some(s) = band.sector(k) else { continue };
        let p = s.params();
        for j in 0..s.len() {
            let Some(q) = s.sample(j) else { break };
            let v = verts(&q);
            for x in [v.xl, v.xh] {
                let w = p.omega0 + x;
                if w < lo {
                    lo = w;
                }
                if w > hi {
                    hi = w;
                }
            }
        }
    }
    (lo <= hi).then_some((lo, hi))
}

// ---------------------------------------------------------------------------
// Healthy vs rub
// ---------------------------------------------------------------------------

/// What a measured point says about the machine, from the rub envelope and
/// the healthy (no-rub) band of the same rotor ([`assess`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Condition {
    /// Inside the healthy band only: no-rub behaviour.
    Healthy,
    /// Inside the rub envelope only: consistent with rub at this clearance.
    Rub,
    /// Inside both (they coincide where no contact is predicted).
    Both,
    /// Outside every envelope that covers this speed.
    Anomalous,
    /// Neither band covers this speed.
    OutOfRange,
    /// Non-finite input.
    InvalidInput,
}

impl Condition {
    /// Short machine-readable name: `healthy`, `rub`, `both`, `anomalous`,
    /// `out_of_range`, `invalid_input`.
    pub const fn code(&self) -> &'static str {
        match self {
            Condition::Healthy => "healthy",
            Condition::Rub => "rub",
            Condition::Both => "both",
            Condition::Anomalous => "anomalous",
            Condition::OutOfRange => "out_of_range",
            Condition::InvalidInput => "invalid_input",
        }
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Condition::Healthy => "healthy (inside the no-rub band only)",
            Condition::Rub => {
                "consistent with rub at this clearance (inside the rub envelope only)"
            }
            Condition::Both => "inside both the rub envelope and the no-rub band",
            Condition::Anomalous => "anomalous (outside every envelope)",
            Condition::OutOfRange => "out of range (no band covers this speed)",
            Condition::InvalidInput => "invalid input",
        })
    }
}

/// Combines the verdicts of the rub envelope and the healthy band.
pub fn assess(rub: Verdict, healthy: Verdict) -> Condition {
    use Verdict as V;
    match (rub, healthy) {
        (V::InvalidInput, _) | (_, V::InvalidInput) => Condition::InvalidInput,
        (V::Inside, V::Inside) => Condition::Both,
        (V::Inside, _) => Condition::Rub,
        (_, V::Inside) => Condition::Healthy,
        (V::OutOfRange, V::OutOfRange) => Condition::OutOfRange,
        _ => Condition::Anomalous,
    }
}
