//! The spectral side of a verdict: the measured rub indicator
//! ([`crate::measure::Summary::rub_indicator`]) against the interval the
//! model predicts at the measured speed ([`check_indicator`]), and the
//! combined amplitude + spectrum [`Diagnosis`] ([`diagnose`]).
//!
//! ## The predicted interval
//!
//! An envelope file of format version 2 may hold a **rub-indicator table**
//! ([`IndicatorSource`]): M speed cells [ω_j, ω_j+1] (edges strictly
//! increasing) with an interval [I_lo,j, I_hi,j] each, which holds the
//! predicted indicator of every (stable) steady state of the rub model
//! with ω1 in the cell. Outside contact the model's indicator is 0 (a
//! linear rotor has no combination tones), so such cells are [0, 0] (or a
//! small margin). [`check_indicator`] returns a [`Verdict`] whose margins
//! are indicator units (dimensionless), not metres: `Inside` if the
//! measured indicator lies in the interval of a cell containing ω1 (at an
//! edge, of either cell), `Above`/`Below` by the distance to it,
//! `OutOfRange` outside [ω_0, ω_M], `InvalidInput` for non-finite input.
//!
//! ## The diagnosis
//!
//! [`diagnose`] combines the amplitude [`Condition`] with the measured
//! indicator I and the threshold I_thr of a healthy spectrum (white noise
//! and leakage stay below it; the file stores it):
//!
//! | amplitude condition | I ≤ I_thr | I > I_thr |
//! | --- | --- | --- |
//! | `healthy` | `healthy` | **`rub_spectral`** |
//! | `both` | `both` | **`rub_spectral`** |
//! | `rub`, `anomalous`, `out_of_range` | unchanged | unchanged |
//!
//! i.e. the spectrum turns an amplitude that looks healthy into "rub
//! (spectral)": the combination tones show contact before the amplitude
//! leaves the healthy band. It never softens a `rub` or `anomalous`
//! amplitude verdict (a point on the unstable middle branch of a hysteresis
//! loop rubs, and stays `anomalous`). The predicted-interval verdict of
//! [`check_indicator`] is reported beside it: whether the measured
//! spectrum is the one the rub model predicts at this speed.

use super::{Condition, ValueError, Verdict};
use core::fmt;

/// One cell of a rub-indicator table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IndicatorCell {
    /// Lower speed edge \[rad/s\].
    pub omega_lo: f64,
    /// Upper speed edge \[rad/s\].
    pub omega_hi: f64,
    /// Smallest predicted indicator in the cell \[-\].
    pub lo: f64,
    /// Largest predicted indicator in the cell \[-\].
    pub hi: f64,
}

/// A rub-indicator table: a file's (read in place) or the host's.
pub trait IndicatorSource {
    /// Number of cells M (≥ 1).
    fn cell_count(&self) -> usize;
    /// Cell `j` (`None` past the end).
    fn cell(&self, j: usize) -> Option<IndicatorCell>;
}

/// A table in three caller slices: `edges` (M + 1 speeds), `lo`, `hi`
/// (M values each).
#[derive(Clone, Copy, Debug)]
pub struct IndicatorSlices<'a> {
    /// Cell edges ω_0 < … < ω_M \[rad/s\].
    pub edges: &'a [f64],
    /// I_lo,j.
    pub lo: &'a [f64],
    /// I_hi,j.
    pub hi: &'a [f64],
}

impl IndicatorSource for IndicatorSlices<'_> {
    fn cell_count(&self) -> usize {
        self.lo.len()
    }
    fn cell(&self, j: usize) -> Option<IndicatorCell> {
        Some(IndicatorCell {
            omega_lo: *self.edges.get(j)?,
            omega_hi: *self.edges.get(j + 1)?,
            lo: *self.lo.get(j)?,
            hi: *self.hi.get(j)?,
        })
    }
}

/// Most cells in a table.
pub const MAX_CELLS: usize = 4096;

/// Checks a table's values: 1 ..= [`MAX_CELLS`] cells, finite edges
/// strictly increasing, 0 ≤ I_lo ≤ I_hi finite. Returns the index and
/// what is wrong.
pub fn validate_indicator<S: IndicatorSource + ?Sized>(s: &S) -> Result<(), (u32, ValueError)> {
    let m = s.cell_count();
    if m == 0 || m > MAX_CELLS {
        return Err((m as u32, ValueError::Missing));
    }
    for j in 0..m {
        let Some(c) = s.cell(j) else {
            return Err((j as u32, ValueError::Missing));
        };
        if !(c.omega_lo.is_finite() && c.omega_hi.is_finite()) {
            return Err((j as u32, ValueError::CellOmega));
        }
        if c.omega_hi <= c.omega_lo {
            return Err((j as u32, ValueError::CellNotIncreasing));
        }
        if !(c.lo.is_finite() && c.lo >= 0.0) {
            return Err((j as u32, ValueError::IndicatorLo));
        }
        if !(c.hi.is_finite() && c.hi >= c.lo) {
            return Err((j as u32, ValueError::IndicatorHi));
        }
    }
    Ok(())
}

/// The measured `indicator` against the predicted interval at `omega1`
/// (see the [module docs](self); margins in indicator units).
pub fn check_indicator<S: IndicatorSource + ?Sized>(s: &S, omega1: f64, indicator: f64) -> Verdict {
    if !(omega1.is_finite() && indicator.is_finite()) {
        return Verdict::InvalidInput;
    }
    let (mut hit, mut down, mut up) = (false, f64::INFINITY, f64::INFINITY);
    for j in 0..s.cell_count() {
        let Some(c) = s.cell(j) else { break };
        if omega1 < c.omega_lo || omega1 > c.omega_hi {
            continue;
        }
        hit = true;
        if c.lo <= indicator && indicator <= c.hi {
            return Verdict::Inside;
        }
        if indicator > c.hi {
            down = down.min(indicator - c.hi);
        } else {
            up = up.min(c.lo - indicator);
        }
    }
    match (hit, down.is_finite(), up.is_finite()) {
        (false, _, _) => Verdict::OutOfRange,
        (true, true, true) => Verdict::Between {
            above: down,
            below: up,
        },
        (true, true, false) => Verdict::Above { margin: down },
        (true, false, true) => Verdict::Below { margin: up },
        (true, false, false) => Verdict::OutOfRange,
    }
}

/// The combined amplitude + spectrum verdict ([`diagnose`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Diagnosis {
    /// Amplitude in the healthy band only, healthy spectrum.
    Healthy,
    /// Amplitude in both bands (no contact predicted), healthy spectrum.
    Both,
    /// Amplitude in the rub envelope only.
    Rub,
    /// Amplitude in the healthy band (or both), but the spectrum shows
    /// combination tones above the healthy threshold: rub (spectral).
    RubSpectral,
    /// Amplitude outside every band that covers the speed.
    Anomalous,
    /// No band covers the speed.
    OutOfRange,
    /// Non-finite input.
    InvalidInput,
}

impl Diagnosis {
    /// Short machine-readable name: `healthy`, `both`, `rub`,
    /// `rub_spectral`, `anomalous`, `out_of_range`, `invalid_input`.
    pub const fn code(&self) -> &'static str {
        match self {
            Diagnosis::Healthy => "healthy",
            Diagnosis::Both => "both",
            Diagnosis::Rub => "rub",
            Diagnosis::RubSpectral => "rub_spectral",
            Diagnosis::Anomalous => "anomalous",
            Diagnosis::OutOfRange => "out_of_range",
            Diagnosis::InvalidInput => "invalid_input",
        }
    }
}

impl fmt::Display for Diagnosis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Diagnosis::Healthy => "healthy (healthy band, healthy spectrum)",
            Diagnosis::Both => "inside both bands, healthy spectrum",
            Diagnosis::Rub => {
                "consistent with rub at this clearance (inside the rub envelope only)"
            }
            Diagnosis::RubSpectral => {
                "rub (spectral): amplitude in the healthy band, combination tones above the healthy threshold"
            }
            Diagnosis::Anomalous => "anomalous (outside every envelope)",
            Diagnosis::OutOfRange => "out of range (no band covers this speed)",
            Diagnosis::InvalidInput => "invalid input",
        })
    }
}

/// Combines the amplitude condition with the measured rub `indicator` and
/// the healthy-spectrum `threshold` (table in the [module docs](self)).
pub fn diagnose(condition: Condition, indicator: f64, threshold: f64) -> Diagnosis {
    if !(indicator.is_finite() && threshold.is_finite()) {
        return Diagnosis::InvalidInput;
    }
    let spectral = indicator > threshold;
    match condition {
        Condition::Healthy if spectral => Diagnosis::RubSpectral,
        Condition::Both if spectral => Diagnosis::RubSpectral,
        Condition::Healthy => Diagnosis::Healthy,
        Condition::Both => Diagnosis::Both,
        Condition::Rub => Diagnosis::Rub,
        Condition::Anomalous => Diagnosis::Anomalous,
        Condition::OutOfRange => Diagnosis::OutOfRange,
        Condition::InvalidInput => Diagnosis::InvalidInput,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indicator_cells_and_diagnosis() {
        let t = IndicatorSlices {
            edges: &[800.0, 900.0, 1000.0],
            lo: &[0.0, 1e-3],
            hi: &[0.0, 2e-3],
        };
        assert_eq!(validate_indicator(&t), Ok(()));
        assert_eq!(check_indicator(&t, 850.0, 0.0), Verdict::Inside);
        assert_eq!(
            check_indicator(&t, 850.0, 1e-4),
            Verdict::Above { margin: 1e-4 }
        );
        assert_eq!(check_indicator(&t, 950.0, 1.5e-3), Verdict::Inside);
        assert_eq!(
            check_indicator(&t, 950.0, 5e-4),
            Verdict::Below { margin: 5e-4 }
        );
        // At the shared edge: the union of both cells.
        assert_eq!(check_indicator(&t, 900.0, 1.5e-3), Verdict::Inside);
        assert_eq!(check_indicator(&t, 900.0, 0.0), Verdict::Inside);
        assert!(matches!(
            check_indicator(&t, 900.0, 5e-4),
            Verdict::Between { .. }
        ));
        assert_eq!(check_indicator(&t, 1000.5, 0.0), Verdict::OutOfRange);
        assert_eq!(check_indicator(&t, f64::NAN, 0.0), Verdict::InvalidInput);
        let bad = IndicatorSlices {
            edges: &[800.0, 800.0],
            lo: &[0.0],
            hi: &[0.0],
        };
        assert_eq!(
            validate_indicator(&bad),
            Err((0, ValueError::CellNotIncreasing))
        );
        let bad = IndicatorSlices {
            edges: &[800.0, 900.0],
            lo: &[2.0],
            hi: &[1.0],
        };
        assert_eq!(validate_indicator(&bad), Err((0, ValueError::IndicatorHi)));

        let thr = 3e-7;
        assert_eq!(
            diagnose(Condition::Healthy, 1e-6, thr),
            Diagnosis::RubSpectral
        );
        assert_eq!(diagnose(Condition::Both, 1e-6, thr), Diagnosis::RubSpectral);
        assert_eq!(diagnose(Condition::Healthy, 1e-8, thr), Diagnosis::Healthy);
        assert_eq!(diagnose(Condition::Both, 0.0, thr), Diagnosis::Both);
        assert_eq!(diagnose(Condition::Rub, 0.0, thr), Diagnosis::Rub);
        assert_eq!(
            diagnose(Condition::Anomalous, 1e-2, thr),
            Diagnosis::Anomalous
        );
        assert_eq!(
            diagnose(Condition::Healthy, f64::NAN, thr),
            Diagnosis::InvalidInput
        );
    }
}
