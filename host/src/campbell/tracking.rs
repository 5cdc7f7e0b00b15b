//! Mode tracking over the speed grid: modes matched step to step within
//! their whirl class, the degenerate pairs at ω1 = 0 attached to the
//! tracks, and the critical speeds on the tracks.

use dualrub_core::RotorModel;

use super::critical::critical_speeds;
use super::{modes, Campbell, CampbellOptions, Mode, Track, TrackPoint, Whirl, C64};
use crate::error::HostError;

/// Internal track under construction.
struct Building {
    whirl: Whirl,
    points: Vec<TrackPoint>,
    /// Index (into the speed grid) of the last point.
    last: usize,
}

impl Building {
    /// Linear extrapolation of the eigenvalue to the next speed.
    fn predict(&self) -> C64 {
        let n = self.points.len();
        let a = self.points[n - 1].eigenvalue();
        if n >= 2 {
            a * 2.0 - self.points[n - 2].eigenvalue()
        } else {
            a
        }
    }
}

fn point(omega1: f64, m: &Mode) -> TrackPoint {
    TrackPoint {
        omega1,
        frequency: m.frequency(),
        decay_rate: m.eigenvalue.re,
        whirl_ratio: m.whirl_ratio,
    }
}

/// Greedy one-to-one matching of `preds` to `cands` by distance (each pair
/// used once, closest first). Returns `match[i] = Some(j)`.
pub(super) fn greedy_match(preds: &[C64], cands: &[C64]) -> Vec<Option<usize>> {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(preds.len() * cands.len());
    for (i, p) in preds.iter().enumerate() {
        for (j, c) in cands.iter().enumerate() {
            pairs.push(((p - c).norm(), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![None; preds.len()];
    let mut used = vec![false; cands.len()];
    for (_, i, j) in pairs {
        if out[i].is_none() && !used[j] {
            out[i] = Some(j);
            used[j] = true;
        }
    }
    out
}

/// Computes the Campbell diagram and the forward-whirl critical speeds of
/// `model` for ω1 in `[0, opts.omega_max]`.
pub fn campbell(model: &RotorModel, opts: &CampbellOptions) -> Result<Campbell, HostError> {
    opts.validate()?;
    let lambda = model.lambda();
    let n = opts.steps;
    let grid: Vec<f64> = (0..=n)
        .map(|k| opts.omega_max * k as f64 / n as f64)
        .collect();
    let all: Vec<Vec<Mode>> = grid
        .iter()
        .map(|&w| modes(model, w))
        .collect::<Result<_, _>>()?;

    // Tracks from the first positive speed on, within whirl classes.
    let mut building: Vec<Building> = Vec::new();
    for (k, ms) in all.iter().enumerate().skip(1) {
        let w = grid[k];
        for class in [Whirl::Forward, Whirl::Backward] {
            let cand: Vec<&Mode> = ms.iter().filter(|m| m.whirl() == class).collect();
            let active: Vec<usize> = (0..building.len())
                .filter(|&t| building[t].whirl == class && building[t].last + 1 == k)
                .collect();
            let preds: Vec<C64> = active.iter().map(|&t| building[t].predict()).collect();
            let eigs: Vec<C64> = cand.iter().map(|m| m.eigenvalue).collect();
            let matched = greedy_match(&preds, &eigs);
            let mut used = vec![false; cand.len()];
            for (ai, mj) in matched.iter().enumerate() {
                if let Some(j) = *mj {
                    let b = &mut building[active[ai]];
                    b.points.push(point(w, cand[j]));
                    b.last = k;
                    used[j] = true;
                }
            }
            for (j, m) in cand.iter().enumerate() {
                if !used[j] {
                    building.push(Building {
                        whirl: class,
                        points: vec![point(w, m)],
                        last: k,
                    });
                }
            }
        }
    }
    // Order: forward first, then by frequency at the track's start.
    building.sort_by(|a, b| {
        (a.whirl != Whirl::Forward)
            .cmp(&(b.whirl != Whirl::Forward))
            .then(a.points[0].omega1.total_cmp(&b.points[0].omega1))
            .then(a.points[0].frequency.total_cmp(&b.points[0].frequency))
    });
    // ω1 = 0: attach the degenerate pairs to the tracks starting at grid[1],
    // within whirl classes when the classes' sizes agree (they do when the
    // pairs were split), else by eigenvalue alone.
    let starters: Vec<usize> = (0..building.len())
        .filter(|&t| building[t].points[0].omega1 == grid[1])
        .collect();
    let back_predict = |t: usize| {
        let p = &building[t].points;
        if p.len() >= 2 {
            p[0].eigenvalue() * 2.0 - p[1].eigenvalue()
        } else {
            p[0].eigenvalue()
        }
    };
    let count = |class: Whirl| {
        (
            starters
                .iter()
                .filter(|&&t| building[t].whirl == class)
                .count(),
            all[0].iter().filter(|m| m.whirl() == class).count(),
        )
    };
    let by_class = [Whirl::Forward, Whirl::Backward].iter().all(|&c| {
        let (a, b) = count(c);
        a == b
    });
    let groups: Vec<Option<Whirl>> = if by_class {
        vec![Some(Whirl::Forward), Some(Whirl::Backward)]
    } else {
        vec![None]
    };
    let mut attach: Vec<(usize, TrackPoint)> = Vec::new();
    for class in groups {
        let ts: Vec<usize> = starters
            .iter()
            .copied()
            .filter(|&t| class.is_none_or(|c| building[t].whirl == c))
            .collect();
        let ms: Vec<&Mode> = all[0]
            .iter()
            .filter(|m| class.is_none_or(|c| m.whirl() == c))
            .collect();
        let preds: Vec<C64> = ts.iter().map(|&t| back_predict(t)).collect();
        let eigs0: Vec<C64> = ms.iter().map(|m| m.eigenvalue).collect();
        for (ti, mj) in greedy_match(&preds, &eigs0).iter().enumerate() {
            if let Some(j) = *mj {
                attach.push((ts[ti], point(grid[0], ms[j])));
            }
        }
    }
    for (t, p) in attach {
        building[t].points.insert(0, p);
    }
    let mut rank = [0usize; 2];
    let tracks: Vec<Track> = building
        .into_iter()
        .enumerate()
        .map(|(id, b)| {
            let (i, letter) = match b.whirl {
                Whirl::Forward => (0, 'F'),
                Whirl::Backward => (1, 'B'),
            };
            rank[i] += 1;
            Track {
                id,
                whirl: b.whirl,
                label: format!("{letter}{}", rank[i]),
                points: b.points,
            }
        })
        .collect();

    let (critical_lp, critical_hp) = critical_speeds(model, &tracks, opts)?;
    Ok(Campbell {
        lambda,
        omega_max: opts.omega_max,
        tracks,
        critical_lp,
        critical_hp,
    })
}
