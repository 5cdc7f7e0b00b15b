//! A band in fixed-capacity storage ([`Band`]), filled from a file or in
//! memory, and its sectors ([`BandSector`]).

use super::format::{self, Count, EnvelopeFile, FormatError, ValueError};
use super::{
    check, locate, validate_sector, BandId, BandSource, Location, Precision, SamplePoint,
    SectorParams, SectorSource, Verdict,
};
use crate::scalar::Scalar;
use heapless::Vec;

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// Element type of [`Band`] storage: `f32` or `f64`. This is the core's one
/// float trait, [`Scalar`] (zero, the exact widening `to_f64`, the rounding
/// `from_f64`), restricted to the two widths of the envelope format (sealed)
/// and tagged with the matching file [`Precision`].
pub trait Sample: Scalar + sealed::Sealed {
    /// Its [`Precision`].
    const PRECISION: Precision;
}

impl Sample for f32 {
    const PRECISION: Precision = Precision::F32;
}

impl Sample for f64 {
    const PRECISION: Precision = Precision::F64;
}

#[derive(Clone, Copy, Debug)]
struct Slot {
    params: SectorParams,
    start: usize,
    len: usize,
}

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
    sectors: Vec<Slot, S>,
    /// (α_j, ρ_lo,j, ρ_hi,j) of all sectors, sector after sector.
    samples: Vec<[T; 3], N>,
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
            sectors: Vec::new(),
            samples: Vec::new(),
        }
    }

    /// Removes all sectors and sets the id.
    pub fn clear(&mut self, id: BandId) {
        self.id = id;
        self.sectors.clear();
        self.samples.clear();
    }

    /// Number of samples in use (all sectors).
    pub fn sample_count(&self) -> usize {
        self.samples.len()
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
        let sector = self.sectors.len();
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
        let sector = self.sectors.len();
        if self.sectors.is_full() {
            return Err(FormatError::Capacity {
                what: Count::Sectors,
                needed: (sector + 1) as u32,
                capacity: S as u32,
            });
        }
        let start = self.samples.len();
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
        // Copy (rounded), then validate what is stored; on error drop it.
        for j in 0..n {
            let Some(q) = sample(j) else {
                self.samples.truncate(start);
                return Err(FormatError::BadValue {
                    band: 0,
                    sector: sector as u8,
                    sample: j as u32,
                    what: ValueError::Missing,
                });
            };
            // Capacity for `end` was checked above, so this cannot fail.
            let _ = self.samples.push([
                T::from_f64(q.alpha),
                T::from_f64(q.rho_lo),
                T::from_f64(q.rho_hi),
            ]);
        }
        let view = BandSector {
            params,
            samples: self.samples.get(start..end).unwrap_or(&[]),
        };
        let checked = validate_sector(&view).map_err(|(sample, what)| FormatError::BadValue {
            band: 0,
            sector: sector as u8,
            sample,
            what,
        });
        let pushed = checked.and_then(|()| {
            self.sectors
                .push(Slot {
                    params,
                    start,
                    len: n,
                })
                .map_err(|_| FormatError::Capacity {
                    what: Count::Sectors,
                    needed: (sector + 1) as u32,
                    capacity: S as u32,
                })
        });
        if pushed.is_err() {
            self.samples.truncate(start);
        }
        pushed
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
    samples: &'a [[T; 3]],
}

impl<T: Sample> SectorSource for BandSector<'_, T> {
    fn params(&self) -> SectorParams {
        self.params
    }
    fn len(&self) -> usize {
        self.samples.len()
    }
    #[inline]
    fn sample(&self, j: usize) -> Option<SamplePoint> {
        let [alpha, lo, hi] = *self.samples.get(j)?;
        Some(SamplePoint {
            alpha: alpha.to_f64(),
            rho_lo: lo.to_f64(),
            rho_hi: hi.to_f64(),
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
        self.sectors.len()
    }
    fn sector(&self, k: usize) -> Option<BandSector<'_, T>> {
        let slot = self.sectors.get(k)?;
        let range = slot.start..slot.start.checked_add(slot.len)?;
        Some(BandSector {
            params: slot.params,
            samples: self.samples.get(range)?,
        })
    }
}
