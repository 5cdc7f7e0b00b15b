//! The verified placement of the stable part of the box (issue 13, case 8
//! containment at fold tips).
//!
//! [`super::restrict`] decides from the collocation samples alone which
//! part of the box is stable at each angle sample. Near a fold tip that
//! decision is a prediction, and a γ that is really stable at angle j but
//! predicted unstable there is missing from the bounds (or the angle is
//! marked without a stable solution and left out of exported envelopes);
//! the guard band (the surrogate's verified error in ρ) cannot cover that.
//! Case 8's 7³ ISM showed it: the box corner γ = [−1, 1, −1] regains
//! stability (r_h, ≈ 1102 rad/s) two angle samples before any collocation
//! sample does, and lay in the envelope's gap there (0.22 µm outside).
//!
//! The placement is therefore verified at the verification samples (real
//! sweeps, [`crate::uq::verify`]), per element and rotor:
//! * `"change-surrogate"` elements: each verification sample's own located
//!   change coordinates are compared with the element's change surrogate
//!   there; the largest difference is the element's verified placement
//!   error e (path-coordinate units: sectors). The constrained min/max is
//!   taken again with every predicted stretch shrunk by e at both ends
//!   (`constrain` of the parent module): γ counts as possibly stable at j
//!   unless g̃_a + e < g_j < g̃_b − e. The bounds are widened by the result (never
//!   narrowed), and an angle sample that gains a possibly stable γ gets a
//!   stable solution. A verification sample whose stretches cannot be
//!   compared (another number of stretches, a change point not placed)
//!   leaves the placement unverified there: e = ∞, the bounds over the
//!   whole element at every angle (the conservative rule).
//! * `"any-sample"` elements (the number of stretches differs between
//!   samples; case 8): a stable solution exists where any sample is
//!   stable, and the verification samples are samples of the box too, so
//!   every angle sample where one of them is stable gets a stable solution
//!   (its bounds are already those over the whole element). The box's
//!   extreme fold tips lie at its corners for responses monotone in the
//!   parameters near the tip, and every corner is a verification point.
//!
//! Reported in `uq.json` as `verification.stable_placement` ([`Placement`]).

use super::{constrain, fit_changes, sample_intervals, unstable_samples, StableMask};
use crate::pai::PaiLayout;
use crate::uq::element::Piecewise;
use crate::uq::{Bounds, SampleResult};

pub use crate::uq::verify::Placement;

/// Verifies the placement at the verification samples `vsamples` (at
/// `vpoints`) and widens `bounds` and `mask` by it (module docs); the
/// elements of `piecewise` were fitted to `samples` at `points`. `None`
/// when no element places the stable part by the change surrogate.
#[allow(clippy::too_many_arguments)]
pub fn verify(
    bounds: &mut [Bounds; 2],
    mask: &mut StableMask,
    layouts: &[PaiLayout; 2],
    piecewise: &Piecewise,
    points: &[Vec<f64>],
    samples: &[SampleResult],
    vpoints: &[Vec<f64>],
    vsamples: &[SampleResult],
) -> Option<Placement> {
    let mut out = Placement {
        error: [Some(0.0); 2],
        error_angle_samples: [Some(0.0); 2],
        at: [None, None],
        compared: 0,
        unverified: 0,
        change_surrogate_elements: 0,
        any_sample_elements: 0,
        widened: [0; 2],
        gained_stable: [0; 2],
    };
    let mut used = false;
    let mut best = [0.0f64; 2];
    // Angle samples that gained a stable solution here: their bounds are
    // this step's alone.
    let mut fresh: [Vec<bool>; 2] = [0, 1].map(|k| vec![false; layouts[k].len()]);
    for el in &piecewise.elements {
        let local = el.local_points(points);
        let subset: Vec<&SampleResult> = el.samples.iter().map(|&i| &samples[i]).collect();
        if subset.iter().any(|s| s.unstable.is_none()) {
            continue;
        }
        let iv: [Vec<_>; 2] = [0, 1].map(|k| {
            subset
                .iter()
                .map(|s| sample_intervals(&layouts[k], k, s))
                .collect::<Vec<_>>()
        });
        // The change surrogate is used only where every sample's changes
        // are placed and equal in number, per rotor, in both (restrict).
        let count = |k: usize| iv[k].first().and_then(|v| v.as_ref()).map(|v| v.len());
        let same = (0..2).all(|k| {
            count(k).is_some_and(|c| {
                iv[k]
                    .iter()
                    .all(|v| v.as_ref().is_some_and(|v| v.len() == c))
            })
        });
        // The element's verification samples.
        let vin: Vec<usize> = (0..vpoints.len())
            .filter(|&i| el.cell.contains(&vpoints[i]) && vsamples[i].unstable.is_some())
            .collect();
        if !same {
            // "any-sample": a stable solution exists where any sample is
            // stable; the verification samples are samples of the box too.
            out.any_sample_elements += 1;
            used = true;
            for k in 0..2 {
                let l = &layouts[k];
                for &i in &vin {
                    // Unplaced: stable everywhere (as in restrict).
                    let un = sample_intervals(l, k, &vsamples[i])
                        .map(|iv| unstable_samples(l, &iv))
                        .unwrap_or_else(|| vec![false; l.len()]);
                    for (j, &u) in un.iter().enumerate() {
                        if !u && !mask.stable[k][j] {
                            mask.stable[k][j] = true;
                            out.gained_stable[k] += 1;
                        }
                    }
                }
            }
            continue;
        }
        out.change_surrogate_elements += 1;
        let basis = el.surrogates[0].basis();
        for k in 0..2 {
            let nc = count(k).unwrap_or(0);
            if nc == 0 {
                continue;
            }
            let Ok(changes) = fit_changes(basis, &local, &iv[k], nc) else {
                continue;
            };
            used = true;
            let l = &layouts[k];
            let mut e: f64 = 0.0;
            let mut e_samples: f64 = 0.0;
            for &i in &vin {
                let real = sample_intervals(l, k, &vsamples[i]).filter(|v| v.len() == nc);
                let Some(real) = real else {
                    e = f64::INFINITY;
                    out.unverified += 1;
                    continue;
                };
                out.compared += 1;
                let pred = changes.eval(&el.cell.local(&vpoints[i]));
                for (s, &(a, b)) in real.iter().enumerate() {
                    for (p, r) in [(pred[2 * s], a), (pred[2 * s + 1], b)] {
                        let d = (p - r).abs();
                        let part = (r.floor() as usize).min(l.parts.len() - 1);
                        let ds = d * l.parts[part].samples as f64;
                        e = e.max(d);
                        if d > best[k] {
                            best[k] = d;
                            out.at[k] = Some(vpoints[i].clone());
                        }
                        e_samples = e_samples.max(ds);
                    }
                }
            }
            if vin.is_empty() {
                // Nothing to verify this element by: unverified.
                e = f64::INFINITY;
            }
            if e.is_finite() {
                out.error[k] = out.error[k].map(|x| x.max(e));
                out.error_angle_samples[k] = out.error_angle_samples[k].map(|x| x.max(e_samples));
            } else {
                out.error[k] = None;
                out.error_angle_samples[k] = None;
            }
            if e == 0.0 {
                continue;
            }
            // The constrained min/max with the stretches shrunk by e.
            let (lo, hi) = el.surrogates[k].bounds();
            let mut b = Bounds {
                rho_lo: lo,
                rho_hi: hi,
            };
            let (st, _) = constrain(l, &el.surrogates[k], &changes, nc, e, &mut b);
            let fb = &mut bounds[k];
            for j in 0..l.len() {
                if !st[j] {
                    continue;
                }
                let (lo0, hi0) = (fb.rho_lo[j], fb.rho_hi[j]);
                if !mask.stable[k][j] {
                    mask.stable[k][j] = true;
                    fresh[k][j] = true;
                    fb.rho_lo[j] = b.rho_lo[j];
                    fb.rho_hi[j] = b.rho_hi[j];
                    out.gained_stable[k] += 1;
                    continue;
                }
                fb.rho_lo[j] = lo0.min(b.rho_lo[j]);
                fb.rho_hi[j] = hi0.max(b.rho_hi[j]);
                if (fb.rho_lo[j], fb.rho_hi[j]) != (lo0, hi0) && !fresh[k][j] {
                    out.widened[k] += 1;
                }
            }
        }
    }
    for k in 0..2 {
        mask.unstable[k] = mask.stable[k].iter().filter(|s| !**s).count();
    }
    if out.change_surrogate_elements == 0 {
        out.error = [None, None];
        out.error_angle_samples = [None, None];
    }
    used.then_some(out)
}
