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
//! Refinement by splitting ([`super::UqSettings::split`], default on):
//! the next round splits the element ([`super::element`]) that holds the
//! worst verified point in two, along the variable its surrogate changes
//! most at that angle sample, at the kink of ρ(γ) the samples show (or the
//! middle), and sweeps both halves' collocation points; both halves'
//! centres and the corners of the cut face join the verification set
//! (the best round so far is measured on it again). When a split would
//! exceed the budget, that element's order is raised instead if that
//! fits. With splitting off, the single element's order is raised, round
//! by round, as before.

use std::time::Instant;

use serde::Serialize;

use super::chebyshev::{self, Basis};
use super::element::{self, Cell, Piecewise};
use super::verify::{self, Verification};
use super::{exact, IntervalModel};
use super::{
    fallback, nominal, resample, stable, widen_where, Bounds, SampleResult, SweepsFn, Timings,
    UqResult, UqSettings,
};
use crate::error::HostError;
use crate::pai::{curve_name, CURVES};

mod refine;

use refine::refine;

/// Default tolerance of `uq --tol` [%].
pub const DEFAULT_TOL_PERCENT: f64 = 0.1;

/// The largest surrogate order a round may reach.
pub const MAX_ORDER: usize = 12;

/// The smallest default budget of collocation sweeps ([`default_budget`]).
/// A one-variable box whose response has a kink in γ (a peak that starts
/// to rub inside the box) needs about five splits next to the kink: case 6
/// (δ ± 10 %) verifies to 0.64 % with 40 sweeps (one split) and to 0.22 %
/// with 110 (five); against the 21-sample ISM its largest error is 0.26 %.
pub const MIN_BUDGET: usize = 120;

/// The default budget of collocation sweeps over all rounds: four times
/// the first round's, at least [`MIN_BUDGET`] (n = 1, q0 = 4: 120, which
/// allows five splits; n = 2: 120; n = 3, q0 = 4: 280, which allows one
/// split).
pub fn default_budget(first_round: usize) -> usize {
    (4 * first_round).max(MIN_BUDGET)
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
    /// Surrogate elements (sub-boxes) of the round.
    pub elements: usize,
    /// What this round refined: `"initial"`, `"order"` (an element's order
    /// raised) or `"split"` (an element split in two).
    pub refinement: String,
    /// Verification points the round was measured on (the set grows with
    /// every split).
    pub verification_points: usize,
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
    /// Surrogate elements (sub-boxes) of the result (1: the box is not
    /// split).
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

/// The state of one round kept for the result.
struct Fitted {
    piecewise: Piecewise,
    cells: Vec<Cell>,
    bounds: [Bounds; 2],
    mask: Option<stable::StableMask>,
    stability_note: String,
    nominal_unstable: [Option<Vec<bool>>; 2],
    verification: Option<Verification>,
}

impl Fitted {
    /// Measures the round's surrogate on the verification samples.
    fn measure(
        &mut self,
        nom: &super::Nominal,
        interior: usize,
        vp: &[Vec<f64>],
        vs: &[SampleResult],
    ) {
        let (r0, r1) = (self.piecewise.rotor(0), self.piecewise.rotor(1));
        self.verification = Some(verify::measure(
            nom,
            &nom.rho,
            &[&r0, &r1],
            &self.bounds,
            interior,
            vp,
            vs,
        ));
    }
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
    let q0 = settings.order.unwrap_or_else(|| super::default_order(n));
    Basis::new(n, q0)?;
    let mut cells = vec![Cell::whole(n, q0)];
    let mut t = Timings {
        nominal_s: t_nom,
        ..Timings::default()
    };
    // The nominal's stability, once.
    let t3 = Instant::now();
    if !settings.include_unstable {
        let (unstable, seeds) = stable::unstable_stretches_from(&nom.model, &nom.branch, None)?;
        nom.unstable = Some(unstable);
        nom.stability_seeds = Some(std::sync::Arc::new(seeds));
    }
    t.bounds_s += t3.elapsed().as_secs_f64();
    let mut points: Vec<Vec<f64>> = Vec::new();
    let mut samples: Vec<SampleResult> = Vec::new();
    let mut vset: Option<(Vec<Vec<f64>>, Vec<SampleResult>)> = None;
    let mut fell_back = false;
    let mut rounds: Vec<Round> = Vec::new();
    let mut best: Option<(usize, f64, Fitted)> = None;
    let mut next = cells[0].collocation(settings.seed, settings.nodes)?;
    let mut extra_verify: Vec<Vec<f64>> = Vec::new();
    let mut kind = "initial";
    let mut budget = usize::MAX;
    let mut stop_reason = String::new();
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
        let piecewise = Piecewise::fit(&cells, &points, &samples)?;
        t.fit_s += t2.elapsed().as_secs_f64();
        // Bounds, over stable solutions unless asked otherwise.
        let t3 = Instant::now();
        let mut fitted = bounds_of(&nom, piecewise, &cells, &points, &samples)?;
        t.bounds_s += t3.elapsed().as_secs_f64();
        // Verification: swept once (and at the new points of every split),
        // measured every round.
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
            if let Some((vp, vs)) = vset.as_mut() {
                if !extra_verify.is_empty() {
                    let es = super::run_samples_assessed(
                        space,
                        &nom,
                        &settings.sweep,
                        &extra_verify,
                        &|_| {},
                        !settings.include_unstable,
                    )?;
                    vp.append(&mut extra_verify);
                    vs.extend(es);
                    // The best round so far, on the grown set.
                    if let Some(b) = best.as_mut() {
                        b.2.measure(&nom, interior, vp, vs);
                        b.1 =
                            b.2.verification
                                .as_ref()
                                .map_or(f64::INFINITY, verified_error);
                    }
                }
                fitted.measure(&nom, interior, vp, vs);
            }
            t.verify_s += t5.elapsed().as_secs_f64();
            if let Some(v) = fitted.verification.as_mut() {
                v.elapsed_s = t.verify_s;
            }
        }
        let err = fitted.verification.as_ref().map(verified_error);
        rounds.push(Round {
            order: cells.iter().map(|c| c.order).max().unwrap_or(q0),
            terms: cells.iter().map(|c| chebyshev::n_terms(n, c.order)).sum(),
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
            elements: cells.len(),
            refinement: kind.to_string(),
            verification_points: fitted.verification.as_ref().map_or(0, |v| v.points.len()),
        });
        let e = err.unwrap_or(f64::INFINITY);
        // Next round? Refined from this round's cells (each round keeps
        // every sweep so far); the result is the best round.
        let step = match (settings.tol, err) {
            (Some(tol), Some(e)) if e > tol => Some(
                refine(settings, &fitted, &points, &samples, vset.as_ref(), budget)
                    .map_err(|why| format!("verified error {e:.4} % > tol {tol} %; {why}")),
            ),
            (Some(tol), Some(e)) => {
                stop_reason = format!("verified error {e:.4} % <= tol {tol} %");
                None
            }
            _ => {
                stop_reason = if settings.verify.is_none() {
                    "one round: no verification set".to_string()
                } else {
                    "one round: no tolerance".to_string()
                };
                None
            }
        };
        if best.as_ref().is_none_or(|b| e < b.1) {
            best = Some((rounds.len() - 1, e, fitted));
        }
        match step {
            None => break,
            Some(Err(why)) => {
                exhausted = true;
                stop_reason = why;
                break;
            }
            Some(Ok(r)) => {
                cells = r.cells;
                next = r.points;
                extra_verify = r.verify;
                kind = r.kind;
            }
        }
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
        piecewise,
        cells,
        mut bounds,
        mut mask,
        stability_note,
        nominal_unstable,
        mut verification,
    } = f;
    let order = piecewise.max_order();
    let surrogates = piecewise.elements[0].surrogates.clone();
    // The stable part of the box at fold tips, verified (stable::placement).
    if let (Some(m), Some(v), Some((vp, vs))) = (mask.as_mut(), verification.as_mut(), &vset) {
        v.stable_placement = stable::placement::verify(
            &mut bounds,
            m,
            &nom.layouts,
            &piecewise,
            &points,
            &samples,
            vp,
            vs,
        );
    }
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
        elements: cells.len(),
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
        piecewise,
        bounds,
        verification,
        stable: mask,
        stability_note,
        indicator,
        adaptivity,
        timings: t,
    })
}

/// The bounds of every element ([`element_bounds`]), merged
/// ([`element::merge`]).
fn bounds_of(
    nom: &super::Nominal,
    piecewise: Piecewise,
    cells: &[Cell],
    points: &[Vec<f64>],
    samples: &[SampleResult],
) -> Result<Fitted, HostError> {
    let mut parts = Vec::new();
    let mut notes = Vec::new();
    let mut nominal_unstable: [Option<Vec<bool>>; 2] = [None, None];
    for el in &piecewise.elements {
        let local = el.local_points(points);
        let own: Vec<SampleResult>;
        let subset: &[SampleResult] = if el.samples.len() == samples.len() {
            samples
        } else {
            own = el.samples.iter().map(|&i| samples[i].clone()).collect();
            &own
        };
        let holds_nominal = el.cell.contains(&vec![0.0; el.cell.lo.len()]);
        let (b, m, note, nu) = element_bounds(nom, &el.surrogates, &local, subset, holds_nominal)?;
        if !note.is_empty() {
            notes.push(note);
        }
        if nu.iter().any(|u| u.is_some()) {
            nominal_unstable = nu;
        }
        parts.push((b, m));
    }
    let any_note = !notes.is_empty();
    let (bounds, mask) = element::merge(parts);
    Ok(Fitted {
        piecewise,
        cells: cells.to_vec(),
        bounds,
        mask: if any_note { None } else { mask },
        stability_note: notes.first().cloned().unwrap_or_default(),
        nominal_unstable,
        verification: None,
    })
}

/// One element's bounds and stability mask, with the stability note and
/// the nominal's unstable angle samples.
type ElementBounds = (
    [Bounds; 2],
    Option<stable::StableMask>,
    String,
    [Option<Vec<bool>>; 2],
);

/// The bounds of one element's surrogates (in its local coordinates, with
/// its samples at `points`), restricted to stable solutions when the
/// nominal was assessed (`nom.unstable` set); `holds_nominal`: the
/// nominal (γ = 0) is in the element, so where it is stable a stable
/// solution exists there.
fn element_bounds(
    nom: &super::Nominal,
    surrogates: &[super::Surrogate; 2],
    points: &[Vec<f64>],
    samples: &[SampleResult],
    holds_nominal: bool,
) -> Result<ElementBounds, HostError> {
    let basis = surrogates[0].basis();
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
            surrogates,
            &mut bounds,
        ) {
            Ok(Some(mut m)) => {
                // The nominal is in the element: where it is stable, a
                // stable solution exists.
                for k in 0..2 {
                    if let Some(u) = nominal_unstable[k].as_ref().filter(|_| holds_nominal) {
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
    Ok((bounds, mask, stability_note, nominal_unstable))
}
