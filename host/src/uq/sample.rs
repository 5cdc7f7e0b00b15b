//! One parameter sample of the interval model: its sweep, its curve and its
//! ρ at every angle sample of the nominal PAI layouts (the unit of work of
//! collocation, verification and ISM), and the parallel runners over many.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::{stable, IntervalModel, Nominal};
use crate::continuation::{sweep, Silent, SweepSettings};
use crate::error::HostError;
use crate::pai::Curve;

/// One parameter sample's result.
#[derive(Debug, Clone)]
pub struct SampleResult {
    /// ρ at every angle sample, r_h then r_l.
    pub rho: [Vec<f64>; 2],
    /// The sample's rub bands (ω_min, ω_max) [rad/s], grazing point to
    /// grazing point.
    pub rub_bands: Vec<(f64, f64)>,
    /// The sample's curve.
    pub curve: Curve,
    /// The unstable stretches of the sample's path ([`stable`]); `None`
    /// when not assessed.
    pub unstable: Option<Vec<stable::Stretch>>,
    /// The rub indicator along the sample's path ([`super::indicator::path`],
    /// kept by `unstable`); empty when not computed (e.g. decoded).
    pub indicator: Vec<crate::envelope::spectrum::IndicatorPoint>,
}

/// One sample at `gamma`: model, sweep, curve, ρ for both rotors. Any
/// failure is wrapped with the sample's γ and parameter values.
pub fn sample_rho(
    space: &IntervalModel,
    nom: &Nominal,
    sweep_settings: &SweepSettings,
    gamma: &[f64],
) -> Result<SampleResult, HostError> {
    sample_rho_assessed(space, nom, sweep_settings, gamma, false)
}

/// [`sample_rho`], with the unstable stretches when `stability` is set.
pub fn sample_rho_assessed(
    space: &IntervalModel,
    nom: &Nominal,
    sweep_settings: &SweepSettings,
    gamma: &[f64],
    stability: bool,
) -> Result<SampleResult, HostError> {
    let s = sample_sweep_assessed(space, nom, sweep_settings, gamma, stability)?;
    let (unstable, indicator) = (s.unstable, s.indicator);
    sample_curve(nom, s.curve, s.rub_bands)
        .map(|r| SampleResult {
            unstable,
            indicator,
            ..r
        })
        .map_err(|e| HostError::UqSample {
            gamma: gamma.to_vec(),
            params: space.describe_at(gamma),
            error: Box::new(e),
        })
}

/// The sample's sweep and curve only (ρ left empty), with the unstable
/// stretches of its path ([`stable::unstable_stretches`], carried by
/// [`super::ism::encode`]) for bounds over stable solutions.
pub fn sample_sweep(
    space: &IntervalModel,
    nom: &Nominal,
    sweep_settings: &SweepSettings,
    gamma: &[f64],
) -> Result<SampleResult, HostError> {
    sample_sweep_assessed(space, nom, sweep_settings, gamma, true)
}

/// [`sample_sweep`], with the unstable stretches of the path
/// ([`stable::unstable_stretches`]) when `stability` is set.
pub fn sample_sweep_assessed(
    space: &IntervalModel,
    nom: &Nominal,
    sweep_settings: &SweepSettings,
    gamma: &[f64],
    stability: bool,
) -> Result<SampleResult, HostError> {
    let wrap = |e: HostError| HostError::UqSample {
        gamma: gamma.to_vec(),
        params: space.describe_at(gamma),
        error: Box::new(e),
    };
    let model = space.model(gamma).map_err(wrap)?;
    let branch = sweep(&model, sweep_settings, &mut Silent);
    if !branch.termination.is_success() {
        return Err(wrap(HostError::Sweep {
            message: branch.termination.to_string(),
        }));
    }
    let curve = Curve::from_branch(&model, &branch, nom.shared_linear.as_ref()).map_err(wrap)?;
    let unstable = if stability {
        Some(stable::unstable_stretches(&model, &branch).map_err(wrap)?)
    } else {
        None
    };
    let indicator = super::indicator::path(&branch, unstable.as_deref());
    Ok(SampleResult {
        rho: [Vec::new(), Vec::new()],
        rub_bands: curve.contact_ranges(),
        curve,
        unstable,
        indicator,
    })
}

/// ρ of a sample's curve at every angle sample.
pub fn sample_curve(
    nom: &Nominal,
    curve: Curve,
    rub_bands: Vec<(f64, f64)>,
) -> Result<SampleResult, HostError> {
    let rh = nom.layouts[0].sample(&curve)?;
    let rl = nom.layouts[1].sample(&curve)?;
    Ok(SampleResult {
        rho: [rh, rl],
        rub_bands,
        curve,
        unstable: None,
        indicator: Vec::new(),
    })
}

/// Runs samples in parallel; `progress(done)` is called after each. The
/// first failure in sample order is returned.
pub fn run_samples(
    space: &IntervalModel,
    nom: &Nominal,
    sweep_settings: &SweepSettings,
    points: &[Vec<f64>],
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<SampleResult>, HostError> {
    run_samples_assessed(space, nom, sweep_settings, points, progress, false)
}

/// [`run_samples`], with the unstable stretches when `stability` is set.
pub fn run_samples_assessed(
    space: &IntervalModel,
    nom: &Nominal,
    sweep_settings: &SweepSettings,
    points: &[Vec<f64>],
    progress: &(dyn Fn(usize) + Sync),
    stability: bool,
) -> Result<Vec<SampleResult>, HostError> {
    let done = AtomicUsize::new(0);
    let results: Vec<Result<SampleResult, HostError>> = points
        .par_iter()
        .map(|g| {
            let r = sample_rho_assessed(space, nom, sweep_settings, g, stability);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            r
        })
        .collect();
    results.into_iter().collect()
}

/// Samples every kept curve again with `nom`'s layouts (after a change of
/// origins); failures carry the sample's γ.
pub fn resample(
    space: &IntervalModel,
    nom: &Nominal,
    points: &[Vec<f64>],
    samples: Vec<SampleResult>,
) -> Result<Vec<SampleResult>, HostError> {
    samples
        .into_par_iter()
        .zip(points.par_iter())
        .map(|(s, g)| {
            let (unstable, indicator) = (s.unstable, s.indicator);
            sample_curve(nom, s.curve, s.rub_bands)
                .map(|r| SampleResult {
                    unstable,
                    indicator,
                    ..r
                })
                .map_err(|e| HostError::UqSample {
                    gamma: g.clone(),
                    params: space.describe_at(g),
                    error: Box::new(e),
                })
        })
        .collect()
}
