//! The host's verdicts of a measured point against an [`EnvelopeSet`]
//! (`dualrub envelope check`).

use dualrub_core::envelope::spectrum::{check_indicator, diagnose};
use dualrub_core::envelope::{self as env, BandId, Condition, Kind, Rotor, Verdict};
use serde::{Deserialize, Serialize};

use super::EnvelopeSet;

impl EnvelopeSet {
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

    /// Adds the spectral side to a report of the HP rotor (the indicator
    /// is the HP combination-tone energy): the measured rub `indicator`
    /// against the threshold ([`EnvelopeSet::indicator_threshold`]) and the
    /// predicted interval (v2 table, if any), and the combined
    /// [`env::Diagnosis`] ([`diagnose`]).
    pub fn with_indicator(&self, mut report: CheckReport, indicator: f64) -> CheckReport {
        let threshold = self.indicator_threshold();
        let predicted = self.indicator.as_ref().map(|t| {
            let v = check_indicator(t, report.omega1, indicator);
            let (above, below) = v.distances();
            PredictedRecord {
                verdict: v.code().to_string(),
                above,
                below,
            }
        });
        let condition = parse_condition(&report.condition).unwrap_or(Condition::InvalidInput);
        let d = diagnose(condition, indicator, threshold);
        report.indicator = Some(IndicatorReport {
            value: indicator,
            threshold,
            spectrum: if indicator > threshold {
                "rub"
            } else {
                "healthy"
            }
            .to_string(),
            predicted,
        });
        report.diagnosis = Some(d.code().to_string());
        report.diagnosis_text = Some(d.to_string());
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
            indicator: None,
            diagnosis: None,
            diagnosis_text: None,
        }
    }
}

/// The measured rub indicator in `dualrub envelope check --indicator I
/// --json` (key `indicator`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IndicatorReport {
    /// The measured indicator \[-\].
    pub value: f64,
    /// The healthy-spectrum threshold used (the file's, or the default).
    pub threshold: f64,
    /// `rub` (value > threshold) or `healthy`.
    pub spectrum: String,
    /// Against the predicted interval of the file's indicator table
    /// (`null` without one).
    pub predicted: Option<PredictedRecord>,
}

/// The indicator against the predicted interval at the measured speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PredictedRecord {
    /// `inside`, `above`, `below`, `between`, `out_of_range`, `invalid_input`.
    pub verdict: String,
    /// Indicator − the nearest predicted value below it (0 if none) \[-\].
    pub above: f64,
    /// The nearest predicted value above it − indicator (0 if none) \[-\].
    pub below: f64,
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
    /// With `--indicator`: the spectral check (`null` without).
    #[serde(default)]
    pub indicator: Option<IndicatorReport>,
    /// With `--indicator`: [`env::Diagnosis::code`] — the condition, or
    /// `rub_spectral` where the amplitude looks healthy but the spectrum
    /// shows rub (`null` without).
    #[serde(default)]
    pub diagnosis: Option<String>,
    /// The diagnosis in words.
    #[serde(default)]
    pub diagnosis_text: Option<String>,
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
