//! Read access to bands and sectors ([`SectorSource`], [`BandSource`]) and
//! the one validation of a sector ([`validate_sector`]), shared by the file
//! parser, the in-memory builder and the writer.

use super::{BandId, SectorParams, ValueError};
use core::f64::consts::{PI, TAU};

/// One angle sample of a sector, as f64.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SamplePoint {
    /// Polar angle α_j \[rad\].
    pub alpha: f64,
    /// Lower radius ρ_lo(α_j) [rad/s, scaled plane].
    pub rho_lo: f64,
    /// Upper radius ρ_hi(α_j) ≥ ρ_lo.
    pub rho_hi: f64,
}

/// Read access to one sector (validated data: see `format` for the rules).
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
