//! Interval uncertainty quantification of the response curves (paper
//! Sections 5–6, docs/model.md §5–§6).
//!
//! Pipeline ([`run_uq`]):
//! 1. the nominal sweep and its [`Curve`]; one [`PaiLayout`] per rotor
//!    (r_h, r_l) fixes the origins and the angle samples for everyone;
//! 2. collocation points γ^(i) ∈ [−1, 1]^n ([`chebyshev::collocation_points`]);
//! 3. per point (in parallel, rayon): the physical parameters, one
//!    deterministic sweep, its curve, and ρ at every angle sample of both
//!    rotors ([`sample_rho_assessed`]); a failed sweep or PAI is an error carrying
//!    the sample's γ, and the run fails;
//! 4. per angle sample a total-degree Chebyshev surrogate by least squares
//!    ([`chebyshev::Surrogate`]) and its min/max over [−1, 1]^n;
//! 5. the nominal curve at the solver's accuracy ([`exact`]: every angle
//!    sample's ρ root-solved on [`dualrub_core::solve()`], not interpolated);
//! 6. the verification set ([`verify`]: real sweeps at the box corners and
//!    Halton points) and the surrogate's error there;
//! 7. the bounds: the surrogate's min/max over [−1, 1]^n, widened to hold
//!    the nominal and the collocation samples (each where it is stable,
//!    [`stable::widen_by_samples`]), and back to (ω1, r) for the lower and
//!    upper curves;
//! 8. with a tolerance ([`UqSettings::tol`]), steps 2–4 and 6 again while
//!    the verified error exceeds it, within a budget of sweeps
//!    ([`adapt`]): the box split into elements ([`element`], multi-element
//!    Chebyshev) or an element's order raised.
//!
//! [`ism`] is the interval scanning method (tensor grid, envelope, error
//! ratio η), with a resumable checkpoint for large grids.

pub mod adapt;
pub mod chebyshev;
pub mod checkpoint;
pub mod element;
pub mod exact;
pub mod indicator;
pub mod interval;
pub mod ism;
pub mod output;
pub mod run;
pub mod sample;
pub mod stable;
pub mod verify;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use dualrub_core::RotorModel;
use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::continuation::{sweep, Branch, FoldScan, Silent, SweepSettings};
use crate::error::HostError;
use crate::pai::{Curve, LinearResponse, OriginChoice, PaiLayout, PaiSettings};
pub use chebyshev::{Basis, Surrogate};
use dualrub_core::envelope::Rotor;
pub use interval::{case, IntervalModel, Uncertain};
pub use sample::{
    resample, run_samples_assessed, sample_curve, sample_rho_assessed, sample_sweep_assessed,
    SampleResult,
};

/// Default surrogate order q for n variables.
///
/// * n = 1: q = 4 (the paper's): 5 terms, 10 collocation sweeps. Case 2
///   against ISM(21): max η 0.19 % (tests/tests/uq.rs).
/// * n = 2: q = 4: 15 terms, 30 sweeps. e1, e2 ± 5 % against ISM 21×21:
///   max η 0.14 %.
/// * n = 3: q = 4: 35 terms, 70 sweeps, ≈ 3.7 s on two cores (target 5 s).
///   Measured on case 9 against the full 21³ ISM: q = 4 gives max η 0.52 %
///   (r_h) and 1.26 % (r_l, one angle in the fold of the second peak);
///   q = 3 (40 sweeps, ≈ 2.1 s) gives 1.16 % and 1.58 %.
/// * n ≥ 4: q = 3 (the sweep count of q = 4 grows as 2·(n+4)!/(n! 4!)).
pub fn default_order(n: usize) -> usize {
    match n {
        0..=3 => 4,
        _ => 3,
    }
}

/// Settings of a UQ run.
#[derive(Debug, Clone)]
pub struct UqSettings {
    /// Surrogate order q; `None`: [`default_order`].
    pub order: Option<usize>,
    /// Seed of the collocation point choice.
    pub seed: u64,
    /// The polar transform.
    pub pai: PaiSettings,
    /// The deterministic sweep of every sample.
    pub sweep: SweepSettings,
    /// When the configured origins fail for the nominal curve or a sample
    /// (a sector error), rebuild the layouts with [`OriginChoice::Auto`]
    /// and sample again (the sweeps are kept); automatic origins that fail
    /// for a sample are rebuilt from every collocation curve
    /// ([`sample::relayout`]). Default `true`.
    pub origin_fallback: bool,
    /// Interior points of the verification set ([`verify`]; the corners
    /// and the nominal are always in it); `None`: no verification.
    /// Default `Some(`[`verify::DEFAULT_VERIFY`]`)`.
    pub verify: Option<usize>,
    /// Root-solve the nominal on the model at every angle sample
    /// (`--exact-nominal`; off by default: one Newton solve per angle
    /// sample costs far more than the surrogate itself) and widen the
    /// bounds to hold it.
    pub exact_nominal: bool,
    /// Take the bounds over every steady state, stable or not
    /// (`--include-unstable`); default `false`: over stable solutions
    /// only ([`stable`]).
    pub include_unstable: bool,
    /// Tolerance on the verified error [%] (`--tol`): while the verified
    /// error exceeds it, the order is raised round by round ([`adapt`]);
    /// `None` (the library default): one round. The CLI's default is
    /// [`adapt::DEFAULT_TOL_PERCENT`].
    pub tol: Option<f64>,
    /// Budget of collocation sweeps over all adaptive rounds (`--budget`);
    /// `None`: [`adapt::default_budget`] of the first round's.
    pub budget: Option<usize>,
    /// Adaptive rounds split the box into elements ([`element`]) before
    /// raising an order (`--no-split` turns it off: order only). Default
    /// `true`.
    pub split: bool,
    /// The node family of the collocation grids (`--nodes`). Default
    /// [`chebyshev::Nodes::Gauss`].
    pub nodes: chebyshev::Nodes,
}

impl Default for UqSettings {
    fn default() -> Self {
        UqSettings {
            order: None,
            seed: 0,
            pai: PaiSettings::default(),
            sweep: uq_sweep_settings(),
            origin_fallback: true,
            verify: Some(verify::DEFAULT_VERIFY),
            exact_nominal: false,
            include_unstable: false,
            tol: None,
            budget: None,
            split: true,
            nodes: chebyshev::Nodes::default(),
        }
    }
}

/// The sweep settings of UQ samples: the paper's 0–1500 rad/s with the
/// arc-length step capped at 0.05 (default cap 0.3). The response has a
/// knee right after every grazing point; with the default cap the first
/// continuation point after it can be 7 rad/s away, and the spline through
/// the knee then depends on where the nodes fall: ±1 % noise in ρ from
/// sample to sample at the angles in the knee, which no smooth surrogate
/// can follow. With the cap the knee is resolved and ρ(γ) is smooth.
///
/// Folds are searched between the path points ([`FoldScan::PathPoints`]):
/// every sign change of dω1/ds between two accepted points (at most 0.05
/// apart) is located as in the default sweep, but the contact events inside
/// a step are not separated one by one. That halves the sweep's cost
/// (callgrind, `profile uq`: 2.95 G → 1.47 G instructions) and finds the
/// same folds on the reference rotor and at the box corners and interior
/// points checked in `tests/tests/uq_sample_routes.rs`.
pub fn uq_sweep_settings() -> SweepSettings {
    SweepSettings::paper()
        .with_steps(0.05, 1e-6, 0.05)
        .unwrap_or_else(|_| SweepSettings::paper())
        .with_fold_scan(FoldScan::PathPoints)
}

/// The nominal (deterministic) response and the shared PAI layout.
#[derive(Debug, Clone)]
pub struct Nominal {
    /// Nominal model.
    pub model: RotorModel,
    /// Its sweep.
    pub branch: Branch,
    /// Its curve.
    pub curve: Curve,
    /// Layouts, r_h then r_l.
    pub layouts: [PaiLayout; 2],
    /// Nominal ρ at every angle sample by the PAI interpolation (as every
    /// sample's), r_h then r_l.
    pub rho: [Vec<f64>; 2],
    /// Nominal ρ at every angle sample solved on the model
    /// ([`exact::exact_rho`]), r_h then r_l: the `rho_nominal` of
    /// `bounds.csv`. Filled by [`run_uq_with`] (empty before).
    pub rho_solve: [Vec<f64>; 2],
    /// Largest relative residual |r − r_solve(ω)|/r of `rho_solve`, r_h
    /// then r_l.
    pub solve_residual: [f64; 2],
    /// Angle samples where `solve` has no regular solution at the ray's
    /// speed (fold tips): they keep the interpolated ρ, r_h then r_l.
    pub solve_unsolved: [usize; 2],
    /// The linear response shared by every sample, when the uncertain
    /// parameters cannot change it.
    pub shared_linear: Option<Arc<LinearResponse>>,
    /// Empty, or why the configured origins were replaced by automatic ones.
    pub origins_note: String,
    /// The unstable stretches of the nominal path ([`stable`]); `None`
    /// when not assessed.
    pub unstable: Option<Vec<stable::Stretch>>,
    /// The Hill trackers of the nominal path's segments, recorded with
    /// `unstable`: the starts of the samples' verdicts
    /// ([`stable::unstable_stretches_from`]); `None` when not assessed
    /// (the samples' verdicts then come from the contact homotopy alone).
    pub stability_seeds: Option<Arc<stable::SegmentSeeds>>,
}

/// Computes the nominal sweep, curve and layouts.
pub fn nominal(space: &IntervalModel, settings: &UqSettings) -> Result<Nominal, HostError> {
    let model = RotorModel::new(space.nominal).map_err(HostError::InvalidParams)?;
    let branch = sweep(&model, &settings.sweep, &mut Silent);
    if !branch.termination.is_success() {
        return Err(HostError::Sweep {
            message: format!("nominal sweep: {}", branch.termination),
        });
    }
    let shared_linear = if space.linear_invariant() {
        Some(Arc::new(LinearResponse::compute(
            &model,
            &shared_grid(&branch),
        )?))
    } else {
        None
    };
    let curve = Curve::from_branch(&model, &branch, shared_linear.as_ref())?;
    let mut nom = Nominal {
        layouts: layouts(&curve, model.params().delta, &settings.pai).or_else(
            |e| match fallback(settings, &e) {
                Some(p) => layouts(&curve, model.params().delta, &p),
                None => Err(e),
            },
        )?,
        rho: [Vec::new(), Vec::new()],
        rho_solve: [Vec::new(), Vec::new()],
        solve_residual: [0.0; 2],
        solve_unsolved: [0; 2],
        model,
        branch,
        curve,
        shared_linear,
        origins_note: String::new(),
        unstable: None,
        stability_seeds: None,
    };
    nom.rho = [
        nom.layouts[0].sample(&nom.curve)?,
        nom.layouts[1].sample(&nom.curve)?,
    ];
    Ok(nom)
}

/// The layouts of both rotors.
pub fn layouts(curve: &Curve, delta: f64, pai: &PaiSettings) -> Result<[PaiLayout; 2], HostError> {
    Ok([
        PaiLayout::new(curve, Rotor::Hp, delta, pai)?,
        PaiLayout::new(curve, Rotor::Lp, delta, pai)?,
    ])
}

/// The automatic-origin settings to fall back to after `e`, if allowed.
fn fallback(settings: &UqSettings, e: &HostError) -> Option<PaiSettings> {
    let sector_error = |e: &HostError| {
        matches!(
            e,
            HostError::PaiSectors { .. } | HostError::NotSingleValued { .. }
        )
    };
    let inner = match e {
        HostError::UqSample { error, .. } => error.as_ref(),
        other => other,
    };
    (settings.origin_fallback && sector_error(inner)).then(|| PaiSettings {
        origins: OriginChoice::Auto,
        ..settings.pai.clone()
    })
}

/// The fixed speed grid of a shared linear response: the nominal sweep's
/// contact-free speeds, plus 1 rad/s steps across each rub band ± 15 rad/s
/// (samples with a larger clearance are contact-free there).
pub fn shared_grid(branch: &Branch) -> Vec<f64> {
    let mut w: Vec<f64> = branch
        .points
        .iter()
        .filter(|p| !p.in_contact)
        .map(|p| p.omega1)
        .collect();
    let (from, to) = (
        branch.points[0].omega1,
        branch.points[branch.points.len() - 1].omega1,
    );
    for b in &branch.rub_bands {
        let (a, e) = ((b.omega_min - 15.0).max(from), (b.omega_max + 15.0).min(to));
        let mut x = a.ceil();
        while x <= e {
            w.push(x);
            x += 1.0;
        }
    }
    w.sort_by(f64::total_cmp);
    w.dedup_by(|b, a| (*b - *a).abs() < 0.25);
    w
}

/// Points (ω1, r) in order.
pub type Polyline = Vec<(f64, f64)>;

/// Lower and upper bound curves of one rotor.
#[derive(Debug, Clone)]
pub struct Bounds {
    /// ρ lower bound per angle sample.
    pub rho_lo: Vec<f64>,
    /// ρ upper bound per angle sample.
    pub rho_hi: Vec<f64>,
}

impl Bounds {
    /// (ω, r) of the lower and upper bound at every sample.
    pub fn cartesian(&self, layout: &PaiLayout) -> (Polyline, Polyline) {
        (
            layout.curve_points(&self.rho_lo),
            layout.curve_points(&self.rho_hi),
        )
    }
}

/// Timings of a UQ run \[s\].
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Timings {
    /// Nominal sweep, curve and layouts.
    pub nominal_s: f64,
    /// All sample sweeps + PAI (wall time).
    pub samples_s: f64,
    /// Least squares.
    pub fit_s: f64,
    /// Bounds (scan + refinement).
    pub bounds_s: f64,
    /// The nominal curve by direct solves ([`exact`]).
    pub nominal_solve_s: f64,
    /// The verification set ([`verify`]), sweeps and comparison.
    pub verify_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// The result of [`run_uq`].
#[derive(Debug, Clone)]
pub struct UqResult {
    /// The interval model.
    pub space: IntervalModel,
    /// Nominal response and layouts.
    pub nominal: Nominal,
    /// The basis order q (the largest over the elements, `piecewise`).
    pub order: usize,
    /// The collocation points γ.
    pub points: Vec<Vec<f64>>,
    /// Per collocation point: ρ for both rotors.
    pub samples: Vec<SampleResult>,
    /// Surrogates, r_h then r_l, of the first element (in its local
    /// coordinate; the whole box when it is not split: see `piecewise`).
    pub surrogates: [Surrogate; 2],
    /// Every element of the (possibly split) box and its surrogates
    /// ([`element::Piecewise`]; one element over [−1, 1]^n unless an
    /// adaptive round split it).
    pub piecewise: element::Piecewise,
    /// Bounds, r_h then r_l: the surrogate's, widened to hold the nominal
    /// and the collocation samples.
    pub bounds: [Bounds; 2],
    /// The verification set and the surrogate's error on it (`None` when
    /// [`UqSettings::verify`] is `None`).
    pub verification: Option<verify::Verification>,
    /// Which angle samples have a stable solution in the box (bounds over
    /// stable solutions, [`stable::restrict`]); `None` when the bounds are
    /// over all solutions (see `stability_note`).
    pub stable: Option<stable::StableMask>,
    /// Empty, or why the bounds are over all solutions although stable
    /// ones were asked for (or that no sample has an unstable stretch).
    pub stability_note: String,
    /// The predicted rub-indicator interval over the same solutions
    /// ([`indicator::bounds`]); `None` when a sample has no indicator path.
    pub indicator: Option<indicator::IndicatorBounds>,
    /// The adaptive rounds and their verified errors ([`adapt`]).
    pub adaptivity: adapt::Adaptivity,
    /// Timings.
    pub timings: Timings,
}

/// The full UQ pipeline (module docs). `progress(done, total)` reports
/// finished samples.
pub fn run_uq(
    space: &IntervalModel,
    settings: &UqSettings,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<UqResult, HostError> {
    run_uq_with(space, settings, &|nom, points| {
        let total = points.len();
        let done = AtomicUsize::new(0);
        points
            .par_iter()
            .map(|g| {
                let r = sample_sweep_assessed(
                    space,
                    nom,
                    &settings.sweep,
                    g,
                    !settings.include_unstable,
                );
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                r
            })
            .collect()
    })
}

/// Who computes the collocation sweeps of [`run_uq_with`]: given the nominal
/// response and the collocation points, one [`sample_sweep_assessed`] result per
/// point, in order.
pub type SweepsFn<'a> = dyn Fn(&Nominal, &[Vec<f64>]) -> Result<Vec<SampleResult>, HostError> + 'a;

/// [`run_uq`] with the collocation sweeps left to `sweeps(nominal, points)`,
/// which must return, in the order of `points`, what [`sample_sweep_assessed`]
/// returns for each (e.g. computed on other machines and decoded with
/// [`ism::decode_sample`]). Everything else (nominal, origin fallback, fit,
/// bounds) is as in [`run_uq`], so equal sweeps give equal bounds.
pub fn run_uq_with(
    space: &IntervalModel,
    settings: &UqSettings,
    sweeps: &SweepsFn<'_>,
) -> Result<UqResult, HostError> {
    adapt::run(space, settings, sweeps)
}

/// Widens `bounds` (both rotors) to hold the radii `rho` of a real
/// response in the box.
pub fn widen(bounds: &mut [Bounds; 2], rho: &[Vec<f64>; 2]) {
    for (b, r) in bounds.iter_mut().zip(rho) {
        for (j, &v) in r.iter().enumerate() {
            b.rho_lo[j] = b.rho_lo[j].min(v);
            b.rho_hi[j] = b.rho_hi[j].max(v);
        }
    }
}

/// [`widen`], skipping the angle samples marked in `skip` (where the
/// curve is unstable, for bounds over stable solutions).
pub fn widen_where(bounds: &mut [Bounds; 2], rho: &[Vec<f64>; 2], skip: &[Option<Vec<bool>>; 2]) {
    for ((b, r), s) in bounds.iter_mut().zip(rho).zip(skip) {
        for (j, &v) in r.iter().enumerate() {
            if s.as_ref().is_some_and(|s| s[j]) {
                continue;
            }
            b.rho_lo[j] = b.rho_lo[j].min(v);
            b.rho_hi[j] = b.rho_hi[j].max(v);
        }
    }
}

/// The guard band of each rotor's bounds \[m\], r_h then r_l: the largest
/// verified amplitude error at the same speed ([`verify::RotorError`]), by
/// which an envelope built from the bounds is widened so that the
/// surrogate's own error cannot produce a false alarm. `None` without a
/// verification.
pub fn guard_band(res: &UqResult) -> Option<[f64; 2]> {
    res.verification
        .as_ref()
        .map(|v| [v.rotors[0].amplitude_max_m, v.rotors[1].amplitude_max_m])
}

/// The guard band of each rotor's bounds in the scaled polar unit
/// (rad/s), r_h then r_l: the larger of the verified radial error at the
/// same angle ([`verify::RotorError::rho_abs_max`]) and the verified
/// amplitude error ([`guard_band`]) times the layout's A. An envelope
/// widened by it on every ray holds every verification sample (the bounds
/// hold the surrogate's values in the box). `None` without a verification.
pub fn guard_band_rho(res: &UqResult) -> Option<[f64; 2]> {
    let v = res.verification.as_ref()?;
    Some([0, 1].map(|k| {
        v.rotors[k]
            .rho_abs_max
            .max(v.rotors[k].amplitude_max_m * res.nominal.layouts[k].a_scale)
    }))
}

/// Least-squares surrogate of rotor `r` (0 = r_h, 1 = r_l) over the samples.
pub fn fit_rotor(
    basis: &Basis,
    points: &[Vec<f64>],
    samples: &[SampleResult],
    r: usize,
) -> Result<Surrogate, HostError> {
    let m = samples.first().map(|s| s.rho[r].len()).unwrap_or(0);
    let values = DMatrix::from_fn(samples.len(), m, |i, j| samples[i].rho[r][j]);
    Surrogate::fit(basis, points, &values)
}
