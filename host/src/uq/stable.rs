//! Bounds over stable solutions (issue #12): the surrogate's min/max at an
//! angle sample is taken only over the parameter points γ whose response is
//! stable there.
//!
//! * **Per sample**: the unstable stretches of the sample's path
//!   ([`unstable_stretches`]): Hill exponents at the contact points
//!   (one Hill analysis per segment between the sweep's located folds,
//!   [`unstable_stretches`]; points without contact are linear and damped,
//!   hence stable).
//! * **In the layout**: each change point is given its *path coordinate*
//!   g = k + t in the rotor's layout ([`path_coordinate`]): k the sector
//!   that holds it, t ∈ [0, 1] its fraction of the sector's angle span. The
//!   sectors follow the path and each is single-valued in its angle, so
//!   angle sample j (at g_j = k + i/N_k) is unstable for that sample
//!   exactly when g_j lies inside one of its stretches (g_a, g_b).
//! * **Over the box**: when every collocation sample has the same number of
//!   unstable stretches, the change coordinates g_a(γ), g_b(γ) get their own
//!   Chebyshev surrogate (smooth in γ as the folds move). Angle j is then
//!   stable everywhere in the box (g_j outside [min g_a, max g_b]: the
//!   surrogate's bounds unchanged), unstable everywhere (max g_a < g_j <
//!   min g_b: no stable solution, marked in [`StableMask`]), or in between:
//!   min/max of ρ̃_j(γ) over the γ of a fine tensor grid ([`GRID`]) whose
//!   predicted g_j is stable, kept within the bounds over the whole box
//!   (method `"change-surrogate"`), and widened to its neighbouring angle
//!   samples' (the fold tips between two rays stay inside the chords).
//!   After the verification sweeps the placement itself is verified
//!   ([`placement`]): the change surrogate's error at the verification
//!   samples widens the stable part of the box at every stretch end.
//! * When the count differs between samples (stability topology changes in
//!   the box) or a change point cannot be placed, the rule is the
//!   conservative one (method `"any-sample"`): angle j keeps the full
//!   bounds if any collocation sample is stable there, and has no stable
//!   solution only if none is.

pub mod placement;
mod stretches;

pub use stretches::{unstable_stretches, unstable_stretches_from, SegmentSeeds};

use nalgebra::DMatrix;
use serde::Serialize;

use super::chebyshev::{Basis, Surrogate};
use super::{Bounds, SampleResult};
use crate::pai::PaiLayout;

/// A point of a path: (ω1 [rad/s], r_l \[m\], r_h \[m\]).
pub type PathPoint = (f64, f64, f64);

/// One unstable stretch of a sample's path, from the change where it loses
/// stability to the one where it regains it (located by a root solve); an
/// end of the stretch that is an end of a contact run (stability lost at
/// the first contact point, or never regained before the last) is that
/// path point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stretch {
    /// Where the path loses stability.
    pub from: PathPoint,
    /// Where it regains it.
    pub to: PathPoint,
}

/// Tensor-grid points per variable of the constrained min/max (n = 1, 2,
/// 3, ≥ 4).
pub const GRID: [usize; 4] = [513, 65, 21, 9];

/// Which angle samples have a stable solution somewhere in the box, and how
/// that was decided.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StableMask {
    /// `"change-surrogate"` or `"any-sample"` (module docs), or
    /// `"all-stable"` (no collocation sample has an unstable stretch).
    pub method: &'static str,
    /// Per rotor (r_h then r_l), per angle sample: a stable solution exists
    /// (in `bounds.csv`, column `stable`; not in `uq.json`).
    #[serde(skip)]
    pub stable: [Vec<bool>; 2],
    /// Per rotor: angle samples whose bounds were taken over part of the
    /// box (the constrained min/max).
    pub constrained: [usize; 2],
    /// Per rotor: angle samples without any stable solution.
    pub unstable: [usize; 2],
}

/// The path coordinate g = k + t of the point (ω, r) of a sample's curve in
/// `layout` (module docs), given the sample's radii `rho` at the layout's
/// angle samples: the sector on the point's side of r0 whose angle span
/// holds it and whose sampled curve (chord between the neighbouring angle
/// samples) passes nearest to it, within 5 % of its ρ (chords cut the
/// corner at fold tips); `None` if no sector does.
pub fn path_coordinate(layout: &PaiLayout, rho: &[f64], omega: f64, r: f64) -> Option<f64> {
    change_point(layout, rho, omega, r).map(|c| c.0)
}

/// [`path_coordinate`] with the point's polar radius in its sector:
/// (g, ρ), `None` if no sector holds the point.
pub fn change_point(layout: &PaiLayout, rho: &[f64], omega: f64, r: f64) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64, f64)> = None;
    for (k, p) in layout.parts.iter().enumerate() {
        let level = layout.boundary_at(omega);
        if p.samples < 2 || (r >= level) != p.above && (r - level).abs() > 0.0 {
            continue;
        }
        let (a, rp) = layout.to_polar(k, omega, r);
        let t = (a - p.alpha_start) / (p.alpha_end - p.alpha_start);
        if !(-1e-9..=1.0 + 1e-9).contains(&t) {
            continue;
        }
        let x = t * p.samples as f64;
        let i = (x.floor() as usize).min(p.samples - 2);
        let f = x - i as f64;
        let rc = rho[p.offset + i] * (1.0 - f) + rho[p.offset + i + 1] * f;
        let d = (rc - rp).abs() / rp.abs().max(f64::MIN_POSITIVE);
        if d <= 0.05 && best.is_none_or(|b| d < b.1) {
            best = Some((k as f64 + t.clamp(0.0, 1.0), d, rp));
        }
    }
    best.map(|b| (b.0, b.2))
}

/// g of angle sample j of `layout`.
pub fn sample_coordinate(layout: &PaiLayout, j: usize) -> f64 {
    let (k, _) = layout.angle(j);
    let p = &layout.parts[k];
    k as f64 + (j - p.offset) as f64 / p.samples as f64
}

/// The unstable intervals (g_a, g_b) of a curve with radii `rho` and
/// unstable stretches `stretches` in rotor `k`'s layout, in path order;
/// `None` if a change point cannot be placed.
pub fn intervals(
    layout: &PaiLayout,
    k: usize,
    stretches: &[Stretch],
    rho: &[f64],
) -> Option<Vec<(f64, f64)>> {
    let r_of = |p: &PathPoint| if k == 0 { p.2 } else { p.1 };
    stretches
        .iter()
        .map(|st| {
            let a = path_coordinate(layout, rho, st.from.0, r_of(&st.from))?;
            let b = path_coordinate(layout, rho, st.to.0, r_of(&st.to))?;
            Some((a.min(b), a.max(b)))
        })
        .collect()
}

/// [`intervals`] of a sample; `None` if it was not assessed or a change
/// point cannot be placed.
pub fn sample_intervals(layout: &PaiLayout, k: usize, s: &SampleResult) -> Option<Vec<(f64, f64)>> {
    intervals(layout, k, s.unstable.as_ref()?, &s.rho[k])
}

/// Per angle sample of `layout`: the curve with unstable intervals `iv`
/// ([`intervals`]) is unstable there.
pub fn unstable_samples(layout: &PaiLayout, iv: &[(f64, f64)]) -> Vec<bool> {
    (0..layout.len())
        .map(|j| inside(sample_coordinate(layout, j), iv))
        .collect()
}

/// Widens `bounds` (both rotors) to hold every one of `samples` (real
/// responses in the box, e.g. the collocation sweeps) at the angle samples
/// where that sample is stable, and the locus of their fold tips between
/// them ([`fold_tip_loci`]). Where the response is not smooth in γ (a
/// peak that starts rubbing inside the box, a fold that appears) the
/// surrogate's min/max can miss the very samples it was fitted to; the
/// nominal alone (widened separately, at its own stable samples) then
/// makes the bound step where the nominal turns unstable. A sample that
/// turns unstable at its fold tip stops counting there; the responses
/// between the samples have their fold tips between the samples' tips, so
/// the bound follows the locus of the tips (linear in the path coordinate
/// between neighbouring samples' located tips) instead of stepping at the
/// angle sample where one sample drops out. A sample without stability
/// verdicts (bounds over all solutions) counts everywhere; one whose change
/// points cannot be placed is left out (its stable part is unknown).
pub fn widen_by_samples(
    bounds: &mut [Bounds; 2],
    layouts: &[PaiLayout; 2],
    samples: &[SampleResult],
) {
    for (k, (b, l)) in bounds.iter_mut().zip(layouts).enumerate() {
        for s in samples {
            let unstable = match &s.unstable {
                None => vec![false; l.len()],
                Some(_) => match sample_intervals(l, k, s) {
                    Some(iv) => unstable_samples(l, &iv),
                    None => continue,
                },
            };
            for (j, (&v, &u)) in s.rho[k].iter().zip(&unstable).enumerate() {
                if !u {
                    b.rho_lo[j] = b.rho_lo[j].min(v);
                    b.rho_hi[j] = b.rho_hi[j].max(v);
                }
            }
        }
        for locus in fold_tip_loci(l, k, samples) {
            for w in locus.windows(2) {
                let ((g0, r0), (g1, r1)) = (w[0], w[1]);
                for j in 0..l.len() {
                    let g = sample_coordinate(l, j);
                    if g < g0 || g > g1 || g1 <= g0 {
                        continue;
                    }
                    let v = r0 + (r1 - r0) * (g - g0) / (g1 - g0);
                    b.rho_lo[j] = b.rho_lo[j].min(v);
                    b.rho_hi[j] = b.rho_hi[j].max(v);
                }
            }
        }
    }
}

/// (sector, regains stability) of a fold tip.
type TipKind = (usize, bool);

/// The loci of the samples' fold tips in rotor `k`'s layout: the located
/// change points (g, ρ) ([`change_point`]) of every sample whose change
/// points are placed, grouped by sector and by kind (where the path loses
/// stability, where it regains it), each group sorted by g. Between two
/// neighbouring tips of a group the responses of the parameters between
/// the two samples have their tips (and are stable up to them); the locus
/// joins the tips by a straight line in (g, ρ).
pub fn fold_tip_loci(
    layout: &PaiLayout,
    k: usize,
    samples: &[SampleResult],
) -> Vec<Vec<(f64, f64)>> {
    let r_of = |p: &PathPoint| if k == 0 { p.2 } else { p.1 };
    // (sector, kind) -> tips.
    let mut groups: Vec<(TipKind, Vec<(f64, f64)>)> = Vec::new();
    for s in samples {
        let Some(st) = s.unstable.as_ref() else {
            continue;
        };
        let rho = &s.rho[k];
        let tips: Option<Vec<(bool, (f64, f64))>> = st
            .iter()
            .flat_map(|x| [(false, x.from), (true, x.to)])
            .map(|(regain, p)| change_point(layout, rho, p.0, r_of(&p)).map(|c| (regain, c)))
            .collect();
        let Some(tips) = tips else { continue };
        for (regain, (g, r)) in tips {
            // Ends of contact runs (not folds) lie at the sector ends.
            let sector = (g.floor() as usize).min(layout.parts.len().saturating_sub(1));
            let key = (sector, regain);
            match groups.iter_mut().find(|(k2, _)| *k2 == key) {
                Some((_, v)) => v.push((g, r)),
                None => groups.push((key, vec![(g, r)])),
            }
        }
    }
    groups
        .into_iter()
        .map(|(_, mut v)| {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v
        })
        .filter(|v| v.len() >= 2)
        .collect()
}

/// A sample's unstable intervals in one layout, if placed.
type Intervals = Option<Vec<(f64, f64)>>;

fn inside(g: f64, iv: &[(f64, f64)]) -> bool {
    iv.iter().any(|&(a, b)| g > a && g < b)
}

/// Restricts `bounds` (the surrogates' min/max over the box, both rotors)
/// to stable solutions (module docs) and returns the mask; `Ok(None)` when
/// no collocation sample has an unstable stretch (nothing to restrict) and
/// `Err(reason)` when some sample was not assessed.
pub fn restrict(
    basis: &Basis,
    points: &[Vec<f64>],
    samples: &[SampleResult],
    layouts: &[PaiLayout; 2],
    surrogates: &[Surrogate; 2],
    bounds: &mut [Bounds; 2],
) -> Result<Option<StableMask>, String> {
    if samples.iter().any(|s| s.unstable.is_none()) {
        return Err("a collocation sample has no stability verdicts".into());
    }
    if samples
        .iter()
        .all(|s| s.unstable.as_ref().is_some_and(|u| u.is_empty()))
    {
        return Ok(None);
    }
    let intervals: [Vec<Intervals>; 2] = [0, 1].map(|k| {
        samples
            .iter()
            .map(|s| sample_intervals(&layouts[k], k, s))
            .collect()
    });
    let placed = intervals.iter().flatten().all(|v| v.is_some());
    let count = |k: usize| intervals[k][0].as_ref().map_or(0, |v| v.len());
    let same = placed
        && (0..2).all(|k| {
            intervals[k]
                .iter()
                .all(|v| v.as_ref().is_some_and(|v| v.len() == count(k)))
        });
    let mut mask = StableMask {
        method: if same {
            "change-surrogate"
        } else {
            "any-sample"
        },
        stable: [Vec::new(), Vec::new()],
        constrained: [0; 2],
        unstable: [0; 2],
    };
    for k in 0..2 {
        let l = &layouts[k];
        let m = l.len();
        let g: Vec<f64> = (0..m).map(|j| sample_coordinate(l, j)).collect();
        if !same {
            // Conservative: a stable solution exists where any sample is
            // stable (an unplaced sample counts as stable everywhere).
            let st: Vec<bool> = (0..m)
                .map(|j| {
                    intervals[k]
                        .iter()
                        .any(|v| v.as_ref().is_none_or(|iv| !inside(g[j], iv)))
                })
                .collect();
            mask.unstable[k] = st.iter().filter(|s| !**s).count();
            mask.stable[k] = st;
            continue;
        }
        let nc = count(k);
        if nc == 0 {
            mask.stable[k] = vec![true; m];
            continue;
        }
        let changes = fit_changes(basis, points, &intervals[k], nc)?;
        let (st, constrained) = constrain(l, &surrogates[k], &changes, nc, 0.0, &mut bounds[k]);
        mask.constrained[k] = constrained;
        mask.unstable[k] = st.iter().filter(|s| !**s).count();
        mask.stable[k] = st;
    }
    Ok(Some(mask))
}

/// The Chebyshev surrogate of the change coordinates (g_a, g_b per
/// stretch, `nc` stretches) of samples at `points` with placed intervals
/// `iv` (one rotor).
pub(crate) fn fit_changes(
    basis: &Basis,
    points: &[Vec<f64>],
    iv: &[Intervals],
    nc: usize,
) -> Result<Surrogate, String> {
    let vals = DMatrix::from_fn(iv.len(), 2 * nc, |i, c| {
        let v = iv[i].as_ref().map_or(
            f64::NAN,
            |v| {
                if c % 2 == 0 {
                    v[c / 2].0
                } else {
                    v[c / 2].1
                }
            },
        );
        v
    });
    if vals.iter().any(|v| !v.is_finite()) {
        return Err("a change point is not placed".into());
    }
    Surrogate::fit(basis, points, &vals).map_err(|e| e.to_string())
}

/// The constrained min/max of rotor surrogate `sur` (layout `l`) over the
/// stable part of the box predicted by the change surrogate `changes`
/// (`nc` stretches), into `b` (which holds the bounds over the whole box):
/// a γ counts as stable at angle sample j unless its predicted interval,
/// shrunk by `margin` (path-coordinate units) at both ends, holds g_j
/// (margin 0: the prediction itself; a verified placement error:
/// [`placement`]). Returns the per-angle stable flags and the number of
/// angle samples whose bounds were constrained (module docs).
pub(crate) fn constrain(
    l: &PaiLayout,
    sur: &Surrogate,
    changes: &Surrogate,
    nc: usize,
    margin: f64,
    b: &mut Bounds,
) -> (Vec<bool>, usize) {
    let m = l.len();
    let g: Vec<f64> = (0..m).map(|j| sample_coordinate(l, j)).collect();
    let shrink = |a: f64, z: f64| (a + margin, z - margin);
    let (clo, chi) = changes.bounds();
    // Per angle: 0 = stable for every γ, 1 = for none, 2 = partly.
    let class: Vec<u8> = g
        .iter()
        .map(|&gj| {
            let mut c = 0u8;
            for s in 0..nc {
                let (a_lo, b_hi) = shrink(clo[2 * s], chi[2 * s + 1]);
                let (a_hi, b_lo) = shrink(chi[2 * s], clo[2 * s + 1]);
                if gj > a_hi && gj < b_lo {
                    return 1;
                }
                if gj > a_lo && gj < b_hi {
                    c = 2;
                }
            }
            c
        })
        .collect();
    let partial: Vec<usize> = (0..m).filter(|&j| class[j] == 2).collect();
    let full: Vec<(f64, f64)> = (0..m).map(|j| (b.rho_lo[j], b.rho_hi[j])).collect();
    let mut cons: Vec<Option<(f64, f64)>> = vec![None; m];
    let mut st: Vec<bool> = class.iter().map(|&c| c != 1).collect();
    let mut constrained = 0;
    if partial.is_empty() {
        return (st, constrained);
    }
    let n = sur.basis().dim();
    let q = GRID[(n.max(1) - 1).min(3)];
    let total = q.pow(n as u32);
    let grid: Vec<Vec<f64>> = (0..total)
        .map(|mut idx| {
            (0..n)
                .map(|_| {
                    let v = -1.0 + 2.0 * (idx % q) as f64 / (q - 1) as f64;
                    idx /= q;
                    v
                })
                .collect()
        })
        .collect();
    let ivs: Vec<Vec<(f64, f64)>> = grid
        .iter()
        .map(|p| {
            let c = changes.eval(p);
            (0..nc).map(|s| shrink(c[2 * s], c[2 * s + 1])).collect()
        })
        .collect();
    // ρ̃ at every grid point for a block of angle samples at a time: one
    // matrix product (design × coefficient columns).
    let design = sur.basis().design(&grid);
    for block in partial.chunks(128) {
        let cols = DMatrix::from_fn(sur.coef.nrows(), block.len(), |t, c| {
            sur.coef[(t, block[c])]
        });
        let vals = &design * &cols;
        for (c, &j) in block.iter().enumerate() {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for (p, iv) in ivs.iter().enumerate() {
                if !inside(g[j], iv) {
                    let v = vals[(p, c)];
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
            if lo <= hi {
                // A part of the box: within the bounds over all of it.
                let (flo, fhi) = full[j];
                cons[j] = Some((lo.max(flo), hi.min(fhi).max(lo.max(flo))));
            } else {
                st[j] = false;
            }
        }
    }
    // The envelope joins neighbouring angle samples by chords, and the
    // stable part of the box changes between them: where the samples' fold
    // tips lie along a ray (case 2, r_h sector 3) the stable bound drops
    // from one angle sample to the next, and the chord would cut off the
    // fold tips in between. Each constrained sample therefore also holds
    // its neighbours' stable bounds (in the same sector), within its own
    // bounds over the whole box.
    for &j in &partial {
        let Some((mut lo, mut hi)) = cons[j] else {
            continue;
        };
        let part = l.angle(j).0;
        for i in [j.wrapping_sub(1), j + 1] {
            if i >= m || l.angle(i).0 != part {
                continue;
            }
            let v = match cons[i] {
                Some(c) => Some(c),
                None if class[i] == 0 => Some(full[i]),
                None => None,
            };
            if let Some((a, z)) = v {
                lo = lo.min(a).max(full[j].0);
                hi = hi.max(z).min(full[j].1);
            }
        }
        b.rho_lo[j] = lo;
        b.rho_hi[j] = hi;
        constrained += 1;
    }
    (st, constrained)
}
