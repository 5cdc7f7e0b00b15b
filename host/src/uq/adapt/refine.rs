//! The refinement of the next adaptive round (module docs of
//! [`super`]): split the element holding the worst verified point along
//! the variable its surrogate changes most, at the kink of ρ(γ) the
//! samples show, or raise its order; within the budget of sweeps.

use super::super::element::{self, Cell};
use super::super::verify::{self, Verification};
use super::super::{SampleResult, UqSettings};
use super::{Fitted, MAX_ORDER};
use crate::error::HostError;

/// The points of `cells` (their collocation points) not already in `have`
/// nor duplicated among themselves.
fn new_points(
    cells: &[&Cell],
    settings: &UqSettings,
    have: &[&[Vec<f64>]],
) -> Result<Vec<Vec<f64>>, HostError> {
    let mut out: Vec<Vec<f64>> = Vec::new();
    for c in cells {
        for p in c.collocation(settings.seed, settings.nodes)? {
            let known = have.iter().any(|h| h.iter().any(|o| element::same(o, &p)))
                || out.iter().any(|o| element::same(o, &p));
            if !known {
                out.push(p);
            }
        }
    }
    Ok(out)
}

/// The refinement of the next round (module docs): the cells after it,
/// the new collocation points, the new verification points, and its name;
/// `Err(reason)` when nothing fits the budget.
pub(super) struct Refinement {
    pub(super) cells: Vec<Cell>,
    pub(super) points: Vec<Vec<f64>>,
    pub(super) verify: Vec<Vec<f64>>,
    pub(super) kind: &'static str,
}

/// The worst verified point: (rotor, γ, angle sample).
fn worst(v: &Verification) -> Option<(usize, Vec<f64>, usize)> {
    let mut best: Option<(f64, usize, &verify::At)> = None;
    for (k, r) in v.rotors.iter().enumerate() {
        for (e, at) in [
            (r.eta_max_percent, &r.eta_at),
            (r.amplitude_rel_max_percent, &r.amplitude_rel_at),
        ] {
            if let Some(at) = at {
                if best.as_ref().is_none_or(|b| e > b.0) {
                    best = Some((e, k, at));
                }
            }
        }
    }
    best.map(|(_, k, at)| (k, at.gamma.clone(), at.sample))
}

/// Chooses the next round's refinement (module docs).
#[allow(clippy::too_many_arguments)]
pub(super) fn refine(
    settings: &UqSettings,
    f: &Fitted,
    points: &[Vec<f64>],
    samples: &[SampleResult],
    vset: Option<&(Vec<Vec<f64>>, Vec<SampleResult>)>,
    budget: usize,
) -> Result<Refinement, String> {
    let cells = &f.cells;
    let vp: &[Vec<f64>] = vset.map_or(&[], |v| &v.0);
    let (k, g, j) = f
        .verification
        .as_ref()
        .and_then(worst)
        .ok_or_else(|| "no verified error to refine".to_string())?;
    let e = f.piecewise.index_of(&g);
    let cell = &cells[e];
    let have: [&[Vec<f64>]; 2] = [points, vp];
    let mut why = Vec::new();
    if settings.split {
        let sens = element::sensitivity(&f.piecewise.elements[e].surrogates[k], j);
        let d = (0..sens.len())
            .max_by(|&a, &b| sens[a].total_cmp(&sens[b]))
            .unwrap_or(0);
        // The kink of ρ_j(γ) located by every real sample in the cell.
        let mut pts = Vec::new();
        let mut vals = Vec::new();
        for (p, s) in points.iter().zip(samples) {
            if cell.contains(p) {
                pts.push(p.clone());
                vals.push(s.rho[k][j]);
            }
        }
        if let Some((vpts, vs)) = vset {
            for (p, s) in vpts.iter().zip(vs) {
                if cell.contains(p) {
                    pts.push(p.clone());
                    vals.push(s.rho[k][j]);
                }
            }
        }
        let at = element::kink(cell, d, &pts, &vals);
        let (a, b) = cell.split(d, at);
        let np = new_points(&[&a, &b], settings, &have).map_err(|e| e.to_string())?;
        if points.len() + np.len() <= budget {
            let mut extra: Vec<Vec<f64>> = Vec::new();
            for p in [a.centre(), b.centre()]
                .into_iter()
                .chain(cell.face_corners(d, at))
            {
                let known = points
                    .iter()
                    .chain(vp)
                    .chain(&np)
                    .chain(&extra)
                    .any(|o| element::same(o, &p))
                    || p.iter().all(|x| x.abs() < 1e-12);
                if !known {
                    extra.push(p);
                }
            }
            let mut next = cells.clone();
            next[e] = a;
            next.insert(e + 1, b);
            return Ok(Refinement {
                cells: next,
                points: np,
                verify: extra,
                kind: "split",
            });
        }
        why.push(format!(
            "a split of element {e} at gamma_{d} = {at:.4} would need {} more sweeps ({} in all, budget {budget})",
            np.len(),
            points.len() + np.len()
        ));
    }
    if cell.order + 1 > MAX_ORDER {
        why.push(format!(
            "element {e} is at the largest order {}",
            cell.order
        ));
        return Err(why.join("; "));
    }
    let mut up = cell.clone();
    up.order += 1;
    let np = new_points(&[&up], settings, &have).map_err(|e| e.to_string())?;
    if points.len() + np.len() > budget {
        why.push(format!(
            "order {} would need {} more sweeps ({} in all, budget {budget})",
            up.order,
            np.len(),
            points.len() + np.len()
        ));
        return Err(why.join("; "));
    }
    let mut next = cells.clone();
    next[e] = up;
    Ok(Refinement {
        cells: next,
        points: np,
        verify: Vec::new(),
        kind: "order",
    })
}
