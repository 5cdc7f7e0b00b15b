//! The UQ pipeline in adaptive rounds (issue 13, "adaptivity").
//!
//! Round 0 is the run of the module docs of [`super`]: collocation sweeps
//! at the order q0 ([`super::default_order`] or `--order`), the fit, the
//! bounds (restricted to stable solutions) and the verification set.
//! When a tolerance is set ([`super::UqSettings::tol`]) and the verified
//! error exceeds it, the next round raises the order to q + 1: the
//! collocation points of the new order are swept (the sweeps of earlier
//! rounds are kept and fitted too, so a round costs only its new points),
//! the surrogate of order q + 1 is fitted to every collocation sample so
//! far, and it is measured on the same verification samples (swept once).
//! Rounds stop when the tolerance holds, or when the next round would
//! exceed the budget of collocation sweeps ([`super::UqSettings::budget`],
//! default [`default_budget`]) or the largest order
//! ([`MAX_ORDER`]); the budget running out is reported, not an error.
//!
//! The verified error of a round is the larger of the two metrics of
//! [`super::verify`] over both rotors: max η (Eq. 53) and the amplitude
//! error at the same speed relative to the local amplitude. The result is
//! the round with the smallest verified error (a higher order is not
//! always better where the response is not smooth in γ, e.g. at a fold).
//!
//! The surrogate is one element over the whole box: the box is not split
//! (multi-element Chebyshev is not implemented); raising the order is the
//! only refinement.

use std::time::Instant;

use serde::Serialize;

use super::chebyshev::{self, Basis};
use super::verify::{self, Verification};
use super::{exact, IntervalModel};
use super::{
    fallback, fit_rotor, nominal, resample, stable, widen_where, Bounds, SampleResult, SweepsFn,
    Timings, UqResult, UqSettings,
};
use crate::error::HostError;
use crate::pai::{curve_name, CURVES};

/// Default tolerance of `uq --tol` [%].
pub const DEFAULT_TOL_PERCENT: f64 = 0.1;

/// The largest surrogate order a round may reach.
pub const MAX_ORDER: usize = 12;

/// The default budget of collocation sweeps over all rounds: four times
/// the first round's (n = 1, q0 = 4: 40, which allows q = 5 and 6; n = 3,
/// q0 = 4: 280, which allows q = 5).
pub fn default_budget(first_round: usize) -> usize {
    4 * first_round
}

/// The verified error of one rotor in one round.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RoundError {
    /// `r_h` or `r_l`.
    pub rotor: &'static str,
    /// max η over the verification set [%].
    pub eta_max_percent: f64,
    /// max amplitude error at the same speed \[m\].
    pub amplitude_max_m: f64,
    /// max amplitude error relative to the local amplitude [%].
    pub amplitude_rel_max_percent: f64,
}

/// One adaptive round.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Round {
    /// Surrogate order q.
    pub order: usize,
    /// Basis terms n̂.
    pub terms: usize,
    /// Collocation sweeps run in this round.
    pub new_sweeps: usize,
    /// Collocation sweeps fitted (all rounds so far).
    pub sweeps: usize,
    /// Verified error per rotor (`null` without a verification set).
    pub rotors: Option<[RoundError; 2]>,
    /// The round's verified error: the largest of both metrics over both
    /// rotors [%] (`null` without a verification set).
    pub error_percent: Option<f64>,
}

/// What the adaptive rounds did (`adaptivity` in `uq.json`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Adaptivity {
    /// The tolerance on the verified error [%]; `null`: one round only.
    pub tol_percent: Option<f64>,
    /// The budget of collocation sweeps over all rounds.
    pub budget_sweeps: usize,
    /// Every round, in order.
    pub rounds: Vec<Round>,
    /// Index into `rounds` of the result (the smallest verified error).
    pub chosen_round: usize,
    /// The order of the result.
    pub final_order: usize,
    /// Surrogate elements (sub-boxes) of the result: always 1 (the box is
    /// not split).
    pub elements: usize,
    /// The verified error of the result is at most `tol_percent`.
    pub tolerance_met: bool,
    /// The tolerance was not met and the next round would have exceeded
    /// the budget of sweeps or the largest order.
    pub budget_exhausted: bool,
    /// Why the rounds stopped, in words.
    pub stop_reason: String,
}

/// The verified error of `v`: the largest of η and the relative amplitude
/// error over both rotors [%].
pub fn verified_error(v: &Verification) -> f64 {
    let (e, a) = v.max_percent();
    e.max(a)
}

fn same(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
}

/// The collocation points of `basis` not already in `have`.
fn new_points(basis: &Basis, seed: u64, have: &[&[Vec<f64>]]) -> Vec<Vec<f64>> {
    chebyshev::collocation_points(basis, seed)
        .into_iter()
        .filter(|p| !have.iter().any(|h| h.iter().any(|o| same(o, p))))
        .collect()
}

/// The state of one round kept for the result.
struct Fitted {
    order: usize,
    surrogates: [super::Surrogate; 2],
    bounds: [Bounds; 2],
    mask: Option<stable::StableMask>,
    stability_note: String,
    nominal_unstable: [Option<Vec<bool>>; 2],
    verification: Option<Verification>,
}

/// Samples `curves` at `pts` on the nominal layouts; on a sector error the
/// layouts fall back to automatic origins once (`fell_back`), and every
/// sample kept so far (`kept`, `vset`) is sampled again on them.
#[allow(clippy::too_many_arguments)]
fn sample_round(
    space: &IntervalModel,
    settings: &UqSettings,
    nom: &mut super::Nominal,
    fell_back: &mut bool,
    pts: &[Vec<f64>],
    curves: Vec<SampleResult>,
    kept: &mut Vec<SampleResult>,
    kept_pts: &[Vec<f64>],
    vset: &mut Option<(Vec<Vec<f64>>, Vec<SampleResult>)>,
) -> Result<Vec<SampleResult>, HostError> {
    match resample(space, nom, pts, curves.clone()) {
        Ok(s) => Ok(s),
        Err(e) => match fallback(settings, &e).filter(|_| !*fell_back) {
            Some(pai) => {
                // The sweeps are kept; only the layouts and ρ change, with
                // origins chosen over every collocation curve so far
                // ([`super::sample::relayout`]).
                let n_kept = kept.len();
                let mut all_pts = kept_pts.to_vec();
                all_pts.extend_from_slice(pts);
                let mut all = std::mem::take(kept);
                all.extend(curves);
                let mut s = super::sample::relayout(space, nom, &pai, &all_pts, all)?;
                nom.origins_note = format!(
                    "the configured origins failed ({e}); automatic origins over every collocation curve used"
                );
                *fell_back = true;
                let fresh = s.split_off(n_kept);
                *kept = s;
                if let Some((vp, vs)) = vset.take() {
                    let vs = resample(space, nom, &vp, vs)?;
                    *vset = Some((vp, vs));
                }
                Ok(fresh)
            }
            None => Err(e),
        },
    }
}

/// The full UQ pipeline in adaptive rounds (module docs); `sweeps` as in
/// [`super::run_uq_with`].
pub fn run(
    space: &IntervalModel,
    settings: &UqSettings,
    sweeps: &SweepsFn<'_>,
) -> Result<UqResult, HostError> {
    let t0 = Instant::now();
    let mut nom = nominal(space, settings)?;
    let t_nom = t0.elapsed().as_secs_f64();
    let n = space.dim();
    let mut q = settings.order.unwrap_or_else(|| super::default_order(n));
    let mut basis = Basis::new(n, q)?;
    let mut t = Timings {
        nominal_s: t_nom,
        ..Timings::default()
    };
    // The nominal's stability, once.
    let t3 = Instant::now();
    if !settings.include_unstable {
        nom.unstable = Some(stable::unstable_stretches(&nom.model, &nom.branch)?);
    }
    t.bounds_s += t3.elapsed().as_secs_f64();
    let mut points: Vec<Vec<f64>> = Vec::new();
    let mut samples: Vec<SampleResult> = Vec::new();
    let mut vset: Option<(Vec<Vec<f64>>, Vec<SampleResult>)> = None;
    let mut fell_back = false;
    let mut rounds: Vec<Round> = Vec::new();
    let mut best: Option<(usize, f64, Fitted)> = None;
    let mut next = chebyshev::collocation_points(&basis, settings.seed);
    let mut budget = usize::MAX;
    let stop_reason;
    let mut exhausted = false;
    loop {
        // Sweeps of the new collocation points.
        let t1 = Instant::now();
        let curves = sweeps(&nom, &next)?;
        if curves.len() != next.len() {
            return Err(HostError::Pai {
                message: format!(
                    "{} collocation sweeps returned for {} points",
                    curves.len(),
                    next.len()
                ),
            });
        }
        let before = nom.origins_note.clone();
        let fresh = sample_round(
            space,
            settings,
            &mut nom,
            &mut fell_back,
            &next,
            curves,
            &mut samples,
            &points,
            &mut vset,
        )?;
        if nom.origins_note != before {
            // The layouts changed: earlier rounds' bounds are void.
            best = None;
        }
        let new_sweeps = next.len();
        points.append(&mut next);
        samples.extend(fresh);
        if rounds.is_empty() {
            budget = settings
                .budget
                .unwrap_or_else(|| default_budget(points.len()));
        }
        t.samples_s += t1.elapsed().as_secs_f64();
        // Fit.
        let t2 = Instant::now();
        let [s0, s1] = [0, 1].map(|r| fit_rotor(&basis, &points, &samples, r));
        let surrogates = [s0?, s1?];
        t.fit_s += t2.elapsed().as_secs_f64();
        // Bounds, over stable solutions unless asked otherwise.
        let t3 = Instant::now();
        let mut fitted = bounds_of(&nom, &basis, &points, &samples, surrogates)?;
        fitted.order = q;
        t.bounds_s += t3.elapsed().as_secs_f64();
        // Verification: swept once, measured every round.
        let t5 = Instant::now();
        if let Some(interior) = settings.verify {
            if vset.is_none() {
                let vp = verify::verification_points(n, interior, &points);
                let vs = super::run_samples_assessed(
                    space,
                    &nom,
                    &settings.sweep,
                    &vp,
                    &|_| {},
                    !settings.include_unstable,
                )?;
                vset = Some((vp, vs));
            }
            if let Some((vp, vs)) = &vset {
                let mut v = verify::measure(
                    &nom,
                    &nom.rho,
                    &fitted.surrogates,
                    &fitted.bounds,
                    interior,
                    vp,
                    vs,
                );
                t.verify_s += t5.elapsed().as_secs_f64();
                v.elapsed_s = t.verify_s;
                fitted.verification = Some(v);
            }
        }
        let err = fitted.verification.as_ref().map(verified_error);
        rounds.push(Round {
            order: q,
            terms: basis.len(),
            new_sweeps,
            sweeps: points.len(),
            rotors: fitted.verification.as_ref().map(|v| {
                [0, 1].map(|k| RoundError {
                    rotor: curve_name(CURVES[k]),
                    eta_max_percent: v.rotors[k].eta_max_percent,
                    amplitude_max_m: v.rotors[k].amplitude_max_m,
                    amplitude_rel_max_percent: v.rotors[k].amplitude_rel_max_percent,
                })
            }),
            error_percent: err,
        });
        let e = err.unwrap_or(f64::INFINITY);
        if best.as_ref().is_none_or(|b| e < b.1) {
            best = Some((rounds.len() - 1, e, fitted));
        }
        // Next round?
        let (Some(tol), Some(e)) = (settings.tol, err) else {
            stop_reason = if settings.verify.is_none() {
                "one round: no verification set".to_string()
            } else {
                "one round: no tolerance".to_string()
            };
            break;
        };
        if e <= tol {
            stop_reason = format!("verified error {e:.4} % <= tol {tol} %");
            break;
        }
        if q + 1 > MAX_ORDER {
            exhausted = true;
            stop_reason = format!("verified error {e:.4} % > tol {tol} % at the largest order {q}");
            break;
        }
        let nb = Basis::new(n, q + 1)?;
        let have: Vec<&[Vec<f64>]> = match &vset {
            Some((vp, _)) => vec![&points, vp],
            None => vec![&points],
        };
        let np = new_points(&nb, settings.seed, &have);
        if points.len() + np.len() > budget {
            exhausted = true;
            stop_reason = format!(
                "verified error {e:.4} % > tol {tol} %; order {} would need {} more sweeps ({} in all, budget {budget})",
                q + 1,
                np.len(),
                points.len() + np.len()
            );
            break;
        }
        q += 1;
        basis = nb;
        next = np;
    }
    let Some((chosen, best_err, f)) = best else {
        return Err(HostError::Pai {
            message: "no adaptive round completed".into(),
        });
    };
    // The result's sample set: the chosen round's collocation points.
    let used: usize = rounds[..=chosen].iter().map(|r| r.new_sweeps).sum();
    points.truncate(used);
    samples.truncate(used);
    let t4 = Instant::now();
    if settings.exact_nominal {
        let (e0, e1) = (exact::exact_rho(&nom, 0)?, exact::exact_rho(&nom, 1)?);
        nom.solve_residual = [e0.residual, e1.residual];
        nom.solve_unsolved = [e0.unsolved, e1.unsolved];
        nom.rho_solve = [e0.rho, e1.rho];
    }
    t.nominal_solve_s = t4.elapsed().as_secs_f64();
    let Fitted {
        order,
        surrogates,
        mut bounds,
        mask,
        stability_note,
        nominal_unstable,
        verification,
    } = f;
    widen_where(&mut bounds, &nom.rho, &nominal_unstable);
    stable::widen_by_samples(&mut bounds, &nom.layouts, &samples);
    if settings.exact_nominal {
        widen_where(&mut bounds, &nom.rho_solve, &nominal_unstable);
    }
    let met = settings.tol.is_some_and(|tol| best_err <= tol);
    let adaptivity = Adaptivity {
        tol_percent: settings.tol,
        budget_sweeps: budget,
        chosen_round: chosen,
        final_order: order,
        elements: 1,
        tolerance_met: met,
        budget_exhausted: exhausted && !met,
        stop_reason,
        rounds,
    };
    // The predicted rub-indicator interval over the same solutions, from
    // the nominal and the verification sweeps (corners first).
    let no_samples = Vec::new();
    let vsamples = vset.as_ref().map_or(&no_samples, |(_, vs)| vs);
    let indicator = super::indicator::bounds(&nom, vsamples, 1 << n, mask.is_some());
    drop(vset);
    t.total_s = t0.elapsed().as_secs_f64();
    Ok(UqResult {
        space: space.clone(),
        nominal: nom,
        order,
        points,
        samples,
        surrogates,
        bounds,
        verification,
        stable: mask,
        stability_note,
        indicator,
        adaptivity,
        timings: t,
    })
}

/// The surrogates' bounds, restricted to stable solutions when the nominal
/// was assessed (`nom.unstable` set).
fn bounds_of(
    nom: &super::Nominal,
    basis: &Basis,
    points: &[Vec<f64>],
    samples: &[SampleResult],
    surrogates: [super::Surrogate; 2],
) -> Result<Fitted, HostError> {
    let mut bounds = [0, 1].map(|r| {
        let (lo, hi) = surrogates[r].bounds();
        Bounds {
            rho_lo: lo,
            rho_hi: hi,
        }
    });
    let mut mask = None;
    let mut stability_note = String::new();
    let mut nominal_unstable: [Option<Vec<bool>>; 2] = [None, None];
    if let Some(st) = &nom.unstable {
        for k in 0..2 {
            let l = &nom.layouts[k];
            nominal_unstable[k] =
                stable::intervals(l, k, st, &nom.rho[k]).map(|iv| stable::unstable_samples(l, &iv));
        }
        match stable::restrict(
            basis,
            points,
            samples,
            &nom.layouts,
            &surrogates,
            &mut bounds,
        ) {
            Ok(Some(mut m)) => {
                // The nominal is in the box: where it is stable, a stable
                // solution exists.
                for k in 0..2 {
                    if let Some(u) = &nominal_unstable[k] {
                        for (s, &un) in m.stable[k].iter_mut().zip(u) {
                            *s |= !un;
                        }
                    }
                    m.unstable[k] = m.stable[k].iter().filter(|s| !**s).count();
                }
                mask = Some(m);
            }
            Ok(None) => {
                // Every collocation sample is stable everywhere.
                mask = Some(stable::StableMask {
                    method: "all-stable",
                    stable: [0, 1].map(|k| vec![true; nom.layouts[k].len()]),
                    constrained: [0; 2],
                    unstable: [0; 2],
                });
            }
            Err(why) => {
                stability_note = format!("bounds over all solutions: {why}");
            }
        }
    }
    Ok(Fitted {
        order: basis.order(),
        surrogates,
        bounds,
        mask,
        stability_note,
        nominal_unstable,
        verification: None,
    })
}
