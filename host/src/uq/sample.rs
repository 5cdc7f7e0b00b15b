//! One parameter sample of the interval model: its sweep, its curve and its
//! ρ at every angle sample of the nominal PAI layouts (the unit of work of
//! collocation, verification and ISM), and the parallel runners over many.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::{stable, IntervalModel, Nominal};
use crate::continuation::{sweep, Silent, SweepSettings};
use crate::error::HostError;
use crate::pai::{auto_layout_over, Curve, PaiSettings};
use dualrub_core::envelope::Rotor;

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
    pub indicator: Vec<crate::speed_cells::IndicatorPoint>,
}

/// The wrapping of a sample's failure: the error with the sample's γ and
/// parameter values ([`HostError::UqSample`]).
fn wrap<'a>(space: &'a IntervalModel, gamma: &'a [f64]) -> impl Fn(HostError) -> HostError + 'a {
    move |e| HostError::UqSample {
        gamma: gamma.to_vec(),
        params: space.describe_at(gamma),
        error: Box::new(e),
    }
}

/// One sample at `gamma`: model, sweep, curve, ρ for both rotors, and the
/// unstable stretches of its path ([`stable::unstable_stretches`]) when the
/// caller sets `stability` (bounds over stable solutions need them; ISM
/// over all solutions does not, and skips the Hill verdicts). Any failure
/// is wrapped with the sample's γ and parameter values.
pub fn sample_rho_assessed(
    space: &IntervalModel,
    nom: &Nominal,
    sweep_settings: &SweepSettings,
    gamma: &[f64],
    stability: bool,
) -> Result<SampleResult, HostError> {
    let s = sample_sweep_assessed(space, nom, sweep_settings, gamma, stability)?;
    finish(space, nom, gamma, s)
}

/// The finished sample of a swept one `s` (its curve, unstable stretches
/// and indicator kept): ρ at every angle sample of `nom`'s layouts
/// ([`sample_curve`]), a failure wrapped with the sample's γ.
fn finish(
    space: &IntervalModel,
    nom: &Nominal,
    gamma: &[f64],
    s: SampleResult,
) -> Result<SampleResult, HostError> {
    let (unstable, indicator) = (s.unstable, s.indicator);
    sample_curve(nom, s.curve, s.rub_bands)
        .map(|r| SampleResult {
            unstable,
            indicator,
            ..r
        })
        .map_err(wrap(space, gamma))
}

/// The sample's sweep and curve only (ρ left empty), with the unstable
/// stretches of its path ([`stable::unstable_stretches`], carried by
/// [`super::ism::encode`]) when the caller sets `stability`, as in
/// [`sample_rho_assessed`].
pub fn sample_sweep_assessed(
    space: &IntervalModel,
    nom: &Nominal,
    sweep_settings: &SweepSettings,
    gamma: &[f64],
    stability: bool,
) -> Result<SampleResult, HostError> {
    let wrap = wrap(space, gamma);
    let model = space.model(gamma).map_err(&wrap)?;
    let branch = sweep(&model, sweep_settings, &mut Silent);
    if !branch.termination.is_success() {
        return Err(wrap(HostError::Sweep {
            message: branch.termination.to_string(),
        }));
    }
    let curve = Curve::from_branch(&model, &branch, nom.shared_linear.as_ref()).map_err(&wrap)?;
    let unstable = if stability {
        let seeds = nom.stability_seeds.as_deref();
        Some(
            stable::unstable_stretches_from(&model, &branch, seeds)
                .map_err(&wrap)?
                .0,
        )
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

/// Runs [`sample_rho_assessed`] in parallel (with the unstable stretches
/// when the caller sets `stability`); `progress(done)` is called after
/// each. The first failure in sample order is returned.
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
        .map(|(s, g)| finish(space, nom, g, s))
        .collect()
}

/// Lays the nominal out again with the automatic origins `pai` and samples
/// every kept curve with the new layouts (the sweeps are kept; only the
/// layouts, the nominal's ρ and the samples' ρ change). The origins come
/// from the union of the nominal and every sample curve
/// ([`auto_layout_over`]): a topology change inside the box (crossings of
/// r0 that move, appear or vanish between samples) is then seen by the
/// choice of r0 and of the origins, which keep the largest margin to every
/// curve's humps and dips (so that the verification corners, outside the
/// collocation points, fit as well).
pub fn relayout(
    space: &IntervalModel,
    nom: &mut Nominal,
    pai: &PaiSettings,
    points: &[Vec<f64>],
    samples: Vec<SampleResult>,
) -> Result<Vec<SampleResult>, HostError> {
    let delta = nom.model.params().delta;
    let curves: Vec<&Curve> = std::iter::once(&nom.curve)
        .chain(samples.iter().map(|s| &s.curve))
        .collect();
    let [h, l] = [Rotor::Hp, Rotor::Lp].map(|r| auto_layout_over(&curves, r, delta, pai));
    nom.layouts = match (h, l) {
        (Ok(h), Ok(l)) => [h, l],
        // No layout fits every curve: the nominal's own automatic one, so
        // that the failure names the sample that does not fit it.
        _ => super::layouts(&nom.curve, delta, pai)?,
    };
    nom.rho = [
        nom.layouts[0].sample(&nom.curve)?,
        nom.layouts[1].sample(&nom.curve)?,
    ];
    resample(space, nom, points, samples)
}
