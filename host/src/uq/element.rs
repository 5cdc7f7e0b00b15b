//! Multi-element Chebyshev surrogates: the box [−1, 1]^n split into
//! sub-boxes ("cells"), each with its own total-degree Chebyshev surrogate
//! by collocation on its own nodes (issue 13, "split the box").
//!
//! * A [`Cell`] is a sub-box [lo, hi] ⊂ [−1, 1]^n with an order q. Its
//!   collocation points are those of [`chebyshev::collocation_points_with`]
//!   in the local coordinate ξ = (2γ − lo − hi)/(hi − lo) ∈ [−1, 1]^n,
//!   mapped back to γ.
//! * An [`Element`] is a cell's fitted surrogates (both rotors, in ξ): the
//!   least-squares fit to every collocation sample inside the cell (its own
//!   points and those of the cell it was split from).
//! * [`Piecewise`] evaluates at γ the element whose cell holds γ (the first
//!   one on a shared face); the bounds are the hull of the elements' bounds
//!   ([`merge`]).
//! * Refinement ([`super::adapt`]): the element holding the worst verified
//!   point is split in two along the variable whose surrogate changes most
//!   ([`sensitivity`]: Σ |a_t| j_d², Markov's bound on |∂ρ̃/∂ξ_d| over the
//!   cell) at the angle sample of that error, at the kink of ρ(γ) located
//!   by the samples in the cell ([`kink`]), or at the middle when the
//!   samples show no kink.

use nalgebra::DMatrix;

use super::chebyshev::{self, Basis, Nodes, Surrogate};
use super::stable::StableMask;
use super::verify::RhoAt;
use super::{Bounds, SampleResult};
use crate::error::HostError;

/// Closeness of two coordinates in γ (shared faces, duplicate points).
const EPS: f64 = 1e-9;

/// A sub-box of [−1, 1]^n and its surrogate order.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Cell {
    /// Lower corner γ.
    pub lo: Vec<f64>,
    /// Upper corner γ.
    pub hi: Vec<f64>,
    /// Surrogate order q.
    pub order: usize,
}

impl Cell {
    /// The whole box [−1, 1]^n.
    pub fn whole(n: usize, order: usize) -> Cell {
        Cell {
            lo: vec![-1.0; n],
            hi: vec![1.0; n],
            order,
        }
    }

    /// The local coordinate ξ ∈ [−1, 1]^n of γ (clamped).
    pub fn local(&self, g: &[f64]) -> Vec<f64> {
        g.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(&x, (&a, &b))| ((2.0 * x - a - b) / (b - a)).clamp(-1.0, 1.0))
            .collect()
    }

    /// γ of the local coordinate ξ.
    pub fn global(&self, xi: &[f64]) -> Vec<f64> {
        xi.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(&x, (&a, &b))| 0.5 * (a + b) + 0.5 * (b - a) * x)
            .collect()
    }

    /// γ lies in the (closed) cell.
    pub fn contains(&self, g: &[f64]) -> bool {
        g.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .all(|(&x, (&a, &b))| x >= a - EPS && x <= b + EPS)
    }

    /// How far γ lies outside the cell (0 inside), max over coordinates.
    fn excess(&self, g: &[f64]) -> f64 {
        g.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(&x, (&a, &b))| (a - x).max(x - b).max(0.0))
            .fold(0.0, f64::max)
    }

    /// The collocation points of the cell's order on `nodes`, in γ.
    pub fn collocation(&self, seed: u64, nodes: Nodes) -> Result<Vec<Vec<f64>>, HostError> {
        let b = Basis::new(self.lo.len(), self.order)?;
        Ok(chebyshev::collocation_points_with(&b, seed, nodes)
            .iter()
            .map(|xi| self.global(xi))
            .collect())
    }

    /// The two halves of the cell cut at γ_d = `at`.
    pub fn split(&self, d: usize, at: f64) -> (Cell, Cell) {
        let (mut a, mut b) = (self.clone(), self.clone());
        a.hi[d] = at;
        b.lo[d] = at;
        (a, b)
    }

    /// The cell's centre.
    pub fn centre(&self) -> Vec<f64> {
        self.global(&vec![0.0; self.lo.len()])
    }

    /// The 2^(n−1) corners of the cell's face γ_d = `at`.
    pub fn face_corners(&self, d: usize, at: f64) -> Vec<Vec<f64>> {
        let n = self.lo.len();
        super::verify::corners(n)
            .into_iter()
            .filter(|c| c[d] < 0.0)
            .map(|c| {
                let mut g = self.global(&c);
                g[d] = at;
                g
            })
            .collect()
    }
}

/// Two points coincide (to 1e-9 in every coordinate).
pub fn same(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < EPS)
}

/// A fitted cell.
#[derive(Debug, Clone)]
pub struct Element {
    /// The sub-box and order.
    pub cell: Cell,
    /// Surrogates r_h then r_l, in the cell's local coordinate ξ.
    pub surrogates: [Surrogate; 2],
    /// Indices of the collocation samples fitted (those in the cell).
    pub samples: Vec<usize>,
}

impl Element {
    /// Fits the cell's surrogates to every one of `samples` (at `points`)
    /// inside it.
    pub fn fit(
        cell: &Cell,
        points: &[Vec<f64>],
        samples: &[SampleResult],
    ) -> Result<Element, HostError> {
        let basis = Basis::new(cell.lo.len(), cell.order)?;
        let idx: Vec<usize> = (0..points.len())
            .filter(|&i| cell.contains(&points[i]))
            .collect();
        let local: Vec<Vec<f64>> = idx.iter().map(|&i| cell.local(&points[i])).collect();
        let fit = |r: usize| {
            let m = samples.first().map_or(0, |s| s.rho[r].len());
            let values = DMatrix::from_fn(idx.len(), m, |i, j| samples[idx[i]].rho[r][j]);
            Surrogate::fit(&basis, &local, &values)
        };
        Ok(Element {
            cell: cell.clone(),
            surrogates: [fit(0)?, fit(1)?],
            samples: idx,
        })
    }

    /// The local coordinates of the fitted samples.
    pub fn local_points(&self, points: &[Vec<f64>]) -> Vec<Vec<f64>> {
        self.samples
            .iter()
            .map(|&i| self.cell.local(&points[i]))
            .collect()
    }
}

/// The surrogate of a split box: one [`Element`] per cell.
#[derive(Debug, Clone)]
pub struct Piecewise {
    /// The elements (their cells tile [−1, 1]^n).
    pub elements: Vec<Element>,
}

impl Piecewise {
    /// Fits every cell.
    pub fn fit(
        cells: &[Cell],
        points: &[Vec<f64>],
        samples: &[SampleResult],
    ) -> Result<Piecewise, HostError> {
        Ok(Piecewise {
            elements: cells
                .iter()
                .map(|c| Element::fit(c, points, samples))
                .collect::<Result<_, _>>()?,
        })
    }

    /// The element holding γ (the first on a shared face; the nearest for
    /// a γ outside the box).
    pub fn index_of(&self, g: &[f64]) -> usize {
        self.elements
            .iter()
            .position(|e| e.cell.contains(g))
            .unwrap_or_else(|| {
                (0..self.elements.len())
                    .min_by(|&a, &b| {
                        self.elements[a]
                            .cell
                            .excess(g)
                            .total_cmp(&self.elements[b].cell.excess(g))
                    })
                    .unwrap_or(0)
            })
    }

    /// ρ̃ of rotor `k` at every angle sample at γ.
    pub fn eval(&self, k: usize, g: &[f64]) -> Vec<f64> {
        let e = &self.elements[self.index_of(g)];
        e.surrogates[k].eval(&e.cell.local(g))
    }

    /// Rotor `k`'s surrogate as a [`RhoAt`].
    pub fn rotor(&self, k: usize) -> RotorPiecewise<'_> {
        RotorPiecewise { pw: self, k }
    }

    /// The largest order over the elements.
    pub fn max_order(&self) -> usize {
        self.elements
            .iter()
            .map(|e| e.cell.order)
            .max()
            .unwrap_or(0)
    }
}

/// One rotor of a [`Piecewise`] surrogate.
#[derive(Debug, Clone, Copy)]
pub struct RotorPiecewise<'a> {
    pw: &'a Piecewise,
    k: usize,
}

impl RhoAt for RotorPiecewise<'_> {
    fn rho_at(&self, gamma: &[f64]) -> Vec<f64> {
        self.pw.eval(self.k, gamma)
    }
}

/// Per variable d, Σ_t |a_t| j_d(t)² over the terms of output `j` of
/// `sur`: Markov's bound on max |∂ρ̃_j/∂ξ_d| over the cell (|T_m'| ≤ m²).
pub fn sensitivity(sur: &Surrogate, j: usize) -> Vec<f64> {
    let basis = sur.basis();
    let mut s = vec![0.0; basis.dim()];
    for (t, mi) in basis.indices().iter().enumerate() {
        let a = sur.coef[(t, j)].abs();
        for (d, &deg) in mi.iter().enumerate() {
            s[d] += a * (deg as f64).powi(2);
        }
    }
    s
}

/// Where to cut `cell` along variable `d` (in γ): at the kink of the
/// values `vals` at the points `pts` (in γ, inside the cell) located by
/// least squares — the fit by a quadratic in ξ with a cubic term in ξ_d,
/// plus b·|ξ_d − s|, over s ∈ [−0.8, 0.8] in steps of 0.05 — when the
/// kink term lowers the residual to at most a fifth of the smooth fit's
/// alone; else the middle.
pub fn kink(cell: &Cell, d: usize, pts: &[Vec<f64>], vals: &[f64]) -> f64 {
    let n = cell.lo.len();
    let mid = 0.5 * (cell.lo[d] + cell.hi[d]);
    let cols = 2 + 2 * n;
    if pts.len() < cols + 3 {
        return mid;
    }
    let xi: Vec<Vec<f64>> = pts.iter().map(|g| cell.local(g)).collect();
    let residual = |s: Option<f64>| -> f64 {
        let c = cols + usize::from(s.is_some());
        let a = DMatrix::from_fn(xi.len(), c, |i, col| match col {
            0 => 1.0,
            c if c <= n => xi[i][c - 1],
            c if c <= 2 * n => xi[i][c - 1 - n].powi(2),
            c if c == 2 * n + 1 => xi[i][d].powi(3),
            _ => (xi[i][d] - s.unwrap_or(0.0)).abs(),
        });
        let y = nalgebra::DVector::from_column_slice(vals);
        match a.clone().svd(true, true).solve(&y, 1e-12) {
            Ok(x) => (&a * x - y).norm(),
            Err(_) => f64::INFINITY,
        }
    };
    let base = residual(None);
    let (mut best, mut best_s) = (f64::INFINITY, 0.0);
    for i in 0..=32 {
        let s = -0.8 + 0.05 * i as f64;
        let r = residual(Some(s));
        if r < best {
            (best, best_s) = (r, s);
        }
    }
    if best <= 0.2 * base {
        cell.global(&{
            let mut x = vec![0.0; n];
            x[d] = best_s;
            x
        })[d]
    } else {
        mid
    }
}

/// The hull of the elements' bounds and stability masks: at each angle
/// sample the hull over the elements with a stable solution there (over
/// every element where none has one, which is then marked unstable).
/// Returns `None` for the mask when an element has none.
pub fn merge(parts: Vec<([Bounds; 2], Option<StableMask>)>) -> ([Bounds; 2], Option<StableMask>) {
    let all_masked = parts.iter().all(|p| p.1.is_some());
    let mut it = parts.into_iter();
    let Some((first_b, first_m)) = it.next() else {
        let empty = || Bounds {
            rho_lo: Vec::new(),
            rho_hi: Vec::new(),
        };
        return ([empty(), empty()], None);
    };
    let rest: Vec<([Bounds; 2], Option<StableMask>)> = it.collect();
    if rest.is_empty() {
        return (first_b, first_m);
    }
    let mut all = vec![(first_b, first_m)];
    all.extend(rest);
    let method = if !all_masked {
        None
    } else if all
        .iter()
        .any(|p| p.1.as_ref().is_some_and(|m| m.method == "any-sample"))
    {
        Some("any-sample")
    } else if all
        .iter()
        .any(|p| p.1.as_ref().is_some_and(|m| m.method == "change-surrogate"))
    {
        Some("change-surrogate")
    } else {
        Some("all-stable")
    };
    let mut out: [Bounds; 2] = [0, 1].map(|k| Bounds {
        rho_lo: vec![f64::INFINITY; all[0].0[k].rho_lo.len()],
        rho_hi: vec![f64::NEG_INFINITY; all[0].0[k].rho_lo.len()],
    });
    let mut stable: [Vec<bool>; 2] = [0, 1].map(|k| vec![false; out[k].rho_lo.len()]);
    for k in 0..2 {
        for j in 0..out[k].rho_lo.len() {
            let st = |p: &([Bounds; 2], Option<StableMask>)| {
                !all_masked || p.1.as_ref().is_none_or(|m| m.stable[k][j])
            };
            let any = all.iter().any(st);
            for p in all.iter().filter(|p| !any || st(p)) {
                out[k].rho_lo[j] = out[k].rho_lo[j].min(p.0[k].rho_lo[j]);
                out[k].rho_hi[j] = out[k].rho_hi[j].max(p.0[k].rho_hi[j]);
            }
            stable[k][j] = any;
        }
    }
    let mask = method.map(|method| StableMask {
        method,
        constrained: [0, 1].map(|k| {
            all.iter()
                .map(|p| p.1.as_ref().map_or(0, |m| m.constrained[k]))
                .sum()
        }),
        unstable: [0, 1].map(|k| stable[k].iter().filter(|s| !**s).count()),
        stable,
    });
    (out, mask)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_map_split_and_hold_their_points() {
        let c = Cell::whole(2, 4);
        let (a, b) = c.split(1, 0.25);
        assert_eq!((a.hi[1], b.lo[1]), (0.25, 0.25));
        let g = vec![0.5, 0.6];
        assert!(!a.contains(&g) && b.contains(&g));
        let xi = b.local(&g);
        assert!(same(&b.global(&xi), &g), "{xi:?}");
        // ξ of the cut face is −1 in b, +1 in a.
        assert!((b.local(&[0.0, 0.25])[1] + 1.0).abs() < 1e-15);
        assert!((a.local(&[0.0, 0.25])[1] - 1.0).abs() < 1e-15);
        let f = b.face_corners(1, 0.25);
        assert_eq!(f, vec![vec![-1.0, 0.25], vec![1.0, 0.25]]);
        for p in b.collocation(0, Nodes::Gauss).unwrap() {
            assert!(b.contains(&p) && !a.contains(&p), "{p:?}");
        }
    }

    /// A kink |γ − 0.3| plus a smooth part: located to the scan step; a
    /// smooth function: the middle.
    #[test]
    fn kink_is_located_by_the_samples() {
        let c = Cell::whole(1, 4);
        let pts: Vec<Vec<f64>> = (0..21).map(|i| vec![-1.0 + 0.1 * i as f64]).collect();
        let v: Vec<f64> = pts
            .iter()
            .map(|g| 1.0 + 0.2 * g[0] + (g[0] - 0.3).abs())
            .collect();
        assert!((kink(&c, 0, &pts, &v) - 0.3).abs() < 0.026);
        let s: Vec<f64> = pts.iter().map(|g| (0.7 * g[0]).exp()).collect();
        assert_eq!(kink(&c, 0, &pts, &s), 0.0);
    }
}
