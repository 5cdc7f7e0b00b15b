//! Total-degree Chebyshev surrogate (paper Eq. 38–52) by improved
//! collocation, and its bounds over [−1, 1]^n.
//!
//! * Basis: T_{j1}(γ1)…T_{jn}(γn) with j1 + … + jn ≤ q, n̂ = (n+q)!/(n! q!)
//!   terms (Eq. 43/44). The paper rewrites the span in monomials; the
//!   Chebyshev form is kept here (same span, better conditioned).
//! * Collocation points (Eq. 45–51): 2n̂ points chosen from the tensor grid
//!   of Chebyshev zeros of order m = q + 1. When that grid has fewer than
//!   2n̂ points (always for n = 1, and for n = 2 with q ≤ 4) the order is
//!   raised to the smallest m with m^n ≥ 2n̂, so the fit stays a 2×
//!   overdetermined least-squares problem. The 2n̂ points are drawn without
//!   replacement by a seeded SplitMix64 generator; of [`CANDIDATE_DRAWS`]
//!   draws the one with the smallest condition number of the design matrix
//!   is kept (deterministic for a given seed). When m^n = 2n̂ every node is
//!   used.
//! * Least squares (Eq. 52) by Householder QR of the design matrix Υ
//!   (2n̂ × n̂), never the normal equations; all angle samples share one
//!   factorisation.
//! * Bounds: [`Surrogate::bounds`] — dense scan plus local refinement, see
//!   there.

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::error::HostError;

/// Random draws of collocation subsets compared by condition number.
pub const CANDIDATE_DRAWS: usize = 64;

/// n̂ = (n+q)!/(n! q!).
pub fn n_terms(n: usize, q: usize) -> usize {
    let mut v: u128 = 1;
    for i in 1..=n.min(q) as u128 {
        v = v * ((n.max(q)) as u128 + i) / i;
    }
    v as usize
}

/// Zeros of T_m: cos((2k+1)π/(2m)), k = 0 … m−1 (descending).
pub fn chebyshev_nodes(m: usize) -> Vec<f64> {
    (0..m)
        .map(|k| ((2 * k + 1) as f64 * std::f64::consts::PI / (2 * m) as f64).cos())
        .collect()
}

/// Zeros-and-ends nodes (Chebyshev–Lobatto, the extrema of T_{m−1}):
/// cos(kπ/(m−1)), k = 0 … m−1 (descending, ±1 included; m ≥ 2).
pub fn lobatto_nodes(m: usize) -> Vec<f64> {
    if m < 2 {
        return vec![0.0; m];
    }
    (0..m)
        .map(|k| (k as f64 * std::f64::consts::PI / (m - 1) as f64).cos())
        .collect()
}

/// The node family of the collocation grid (`uq --nodes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Nodes {
    /// Zeros of T_m ([`chebyshev_nodes`], the paper's): the outermost
    /// node is cos(π/(2m)) < 1, so the corners of the box are extrapolated.
    #[default]
    Gauss,
    /// Chebyshev–Lobatto points ([`lobatto_nodes`]): the ends ±1 are
    /// nodes, so the corners are collocation candidates.
    Lobatto,
}

impl Nodes {
    /// The m nodes of this family.
    pub fn nodes(self, m: usize) -> Vec<f64> {
        match self {
            Nodes::Gauss => chebyshev_nodes(m),
            Nodes::Lobatto => lobatto_nodes(m),
        }
    }

    /// Parses `gauss` or `lobatto`.
    pub fn parse(s: &str) -> Result<Self, HostError> {
        match s {
            "gauss" => Ok(Nodes::Gauss),
            "lobatto" => Ok(Nodes::Lobatto),
            other => Err(HostError::InvalidOption {
                option: "--nodes",
                message: format!("expected `gauss` or `lobatto`, got `{other}`"),
            }),
        }
    }
}

/// The total-degree basis.
#[derive(Debug, Clone, PartialEq)]
pub struct Basis {
    n: usize,
    q: usize,
    idx: Vec<Vec<u8>>,
}

impl Basis {
    /// All multi-indices with |j| ≤ q, graded (degree 0 first).
    pub fn new(n: usize, q: usize) -> Result<Self, HostError> {
        if n == 0 || n > 8 || q > 12 {
            return Err(HostError::InvalidOption {
                option: "--order",
                message: format!(
                    "need 1 <= n <= 8 variables and order q <= 12, got n = {n}, q = {q}"
                ),
            });
        }
        let mut idx = Vec::new();
        for d in 0..=q {
            let mut cur = vec![0u8; n];
            multi(&mut idx, &mut cur, 0, d);
        }
        debug_assert_eq!(idx.len(), n_terms(n, q));
        Ok(Basis { n, q, idx })
    }

    /// Number of variables.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Order q.
    pub fn order(&self) -> usize {
        self.q
    }

    /// Number of terms n̂.
    pub fn len(&self) -> usize {
        self.idx.len()
    }

    /// Never empty (the constant term is always there).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The multi-indices.
    pub fn indices(&self) -> &[Vec<u8>] {
        &self.idx
    }

    /// Basis values at `gamma` into `out` (length n̂).
    pub fn eval(&self, gamma: &[f64], out: &mut [f64]) {
        let mut t = vec![[0.0f64; 13]; self.n];
        for (i, &g) in gamma.iter().enumerate().take(self.n) {
            t[i][0] = 1.0;
            if self.q >= 1 {
                t[i][1] = g;
            }
            for j in 2..=self.q {
                t[i][j] = 2.0 * g * t[i][j - 1] - t[i][j - 2];
            }
        }
        for (o, j) in out.iter_mut().zip(&self.idx) {
            *o = j
                .iter()
                .enumerate()
                .map(|(i, &d)| t[i][d as usize])
                .product();
        }
    }

    /// The design matrix (rows = points).
    pub fn design(&self, points: &[Vec<f64>]) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(points.len(), self.len());
        let mut row = vec![0.0; self.len()];
        for (r, p) in points.iter().enumerate() {
            self.eval(p, &mut row);
            for (c, v) in row.iter().enumerate() {
                m[(r, c)] = *v;
            }
        }
        m
    }
}

fn multi(out: &mut Vec<Vec<u8>>, cur: &mut Vec<u8>, pos: usize, left: usize) {
    if pos + 1 == cur.len() {
        cur[pos] = left as u8;
        out.push(cur.clone());
        return;
    }
    for d in (0..=left).rev() {
        cur[pos] = d as u8;
        multi(out, cur, pos + 1, left - d);
    }
    cur[pos] = 0;
}

/// SplitMix64.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Seeded generator.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }
}

/// The Chebyshev-node order used for `n` variables and order `q`: q + 1,
/// raised until the tensor grid has at least 2n̂ points.
pub fn node_order(n: usize, q: usize) -> usize {
    let need = 2 * n_terms(n, q);
    let mut m = q + 1;
    while m.pow(n as u32) < need {
        m += 1;
    }
    m
}

/// The 2n̂ collocation points (see the module docs), deterministic in `seed`,
/// from the zeros of T_m ([`Nodes::Gauss`]).
pub fn collocation_points(basis: &Basis, seed: u64) -> Vec<Vec<f64>> {
    collocation_points_with(basis, seed, Nodes::Gauss)
}

/// [`collocation_points`] on the tensor grid of the node family `family`.
pub fn collocation_points_with(basis: &Basis, seed: u64, family: Nodes) -> Vec<Vec<f64>> {
    let (n, q) = (basis.dim(), basis.order());
    let m = node_order(n, q);
    let nodes = family.nodes(m);
    let total = m.pow(n as u32);
    let need = 2 * basis.len();
    let point = |mut k: usize| -> Vec<f64> {
        let mut p = vec![0.0; n];
        for v in p.iter_mut() {
            *v = nodes[k % m];
            k /= m;
        }
        p
    };
    if total == need {
        return (0..total).map(point).collect();
    }
    let mut rng = SplitMix64::new(seed);
    let mut best: Option<(f64, Vec<usize>)> = None;
    let mut perm: Vec<usize> = (0..total).collect();
    for _ in 0..CANDIDATE_DRAWS {
        // Partial Fisher–Yates: the first `need` entries.
        for i in 0..need {
            let j = i + rng.below(total - i);
            perm.swap(i, j);
        }
        let mut pick = perm[..need].to_vec();
        pick.sort_unstable();
        let pts: Vec<Vec<f64>> = pick.iter().map(|&k| point(k)).collect();
        let sv = basis.design(&pts).singular_values();
        let (mx, mn) = sv
            .iter()
            .fold((0.0f64, f64::INFINITY), |(a, b), &s| (a.max(s), b.min(s)));
        let cond = if mn > 0.0 { mx / mn } else { f64::INFINITY };
        if best.as_ref().is_none_or(|b| cond < b.0) {
            best = Some((cond, pick));
        }
    }
    let pick = best.map(|b| b.1).unwrap_or_default();
    pick.into_iter().map(point).collect()
}

/// A fitted surrogate: coefficients (n̂ × M) for M outputs (angle samples).
#[derive(Debug, Clone)]
pub struct Surrogate {
    basis: Basis,
    /// Coefficient matrix, one column per output.
    pub coef: DMatrix<f64>,
    /// Root-mean-square residual of the fit per output.
    pub rms_residual: Vec<f64>,
}

impl Surrogate {
    /// Least-squares fit of `values` (N points × M outputs) at `points` by
    /// Householder QR of the design matrix.
    pub fn fit(
        basis: &Basis,
        points: &[Vec<f64>],
        values: &DMatrix<f64>,
    ) -> Result<Self, HostError> {
        let y = basis.design(points);
        let (nr, nc) = y.shape();
        if nr < nc || values.nrows() != nr {
            return Err(HostError::InvalidOption {
                option: "collocation",
                message: format!(
                    "{nr} points for {nc} coefficients (values have {} rows)",
                    values.nrows()
                ),
            });
        }
        let qr = y.clone().qr();
        let r = qr.r();
        let q = qr.q();
        let qtb = q.transpose() * values;
        let coef = r
            .solve_upper_triangular(&qtb)
            .ok_or_else(|| HostError::InvalidOption {
                option: "collocation",
                message: "the collocation design matrix is rank deficient".into(),
            })?;
        let resid = &y * &coef - values;
        let rms_residual = resid
            .column_iter()
            .map(|c| (c.norm_squared() / nr as f64).sqrt())
            .collect();
        Ok(Surrogate {
            basis: basis.clone(),
            coef,
            rms_residual,
        })
    }

    /// The basis.
    pub fn basis(&self) -> &Basis {
        &self.basis
    }

    /// Number of outputs M.
    pub fn outputs(&self) -> usize {
        self.coef.ncols()
    }

    /// All outputs at `gamma`.
    pub fn eval(&self, gamma: &[f64]) -> Vec<f64> {
        let mut row = vec![0.0; self.basis.len()];
        self.basis.eval(gamma, &mut row);
        (0..self.outputs())
            .map(|j| {
                row.iter()
                    .zip(self.coef.column(j).iter())
                    .map(|(a, b)| a * b)
                    .sum()
            })
            .collect()
    }

    /// Output `j` at `gamma`.
    pub fn eval_one(&self, j: usize, gamma: &[f64]) -> f64 {
        let mut row = vec![0.0; self.basis.len()];
        self.basis.eval(gamma, &mut row);
        row.iter()
            .zip(self.coef.column(j).iter())
            .map(|(a, b)| a * b)
            .sum()
    }

    /// Minimum and maximum of every output over [−1, 1]^n.
    ///
    /// Method: (1) a dense scan of a tensor grid of Chebyshev–Lobatto points
    /// cos(kπ/(g−1)) (corners and faces included; g = 129 for n = 1, 33 for
    /// n = 2, 13 for n = 3, fewer beyond) evaluated for all outputs at once
    /// as one matrix product; (2) from the best grid point, cyclic
    /// coordinate refinement: along each coordinate the surrogate is a
    /// univariate Chebyshev series of degree ≤ q, minimised over [−1, 1] by
    /// a 65-point scan, both end points and Newton steps on its derivative,
    /// until no coordinate improves. The extremes found are attained by the
    /// surrogate (never an overestimate); for n = 1 the method is exact to
    /// round-off (the scan spacing is far finer than the distance between
    /// extrema of a degree-q polynomial for q ≤ 12).
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.basis.dim();
        let g: usize = match n {
            1 => 129,
            2 => 33,
            3 => 13,
            4 => 7,
            _ => 5,
        };
        let lob: Vec<f64> = (0..g)
            .map(|k| (k as f64 * std::f64::consts::PI / (g - 1) as f64).cos())
            .collect();
        let total = g.pow(n as u32);
        let grid: Vec<Vec<f64>> = (0..total)
            .map(|mut k| {
                let mut p = vec![0.0; n];
                for v in p.iter_mut() {
                    *v = lob[k % g];
                    k /= g;
                }
                p
            })
            .collect();
        let b = self.basis.design(&grid);
        let outs = self.outputs();
        let chunk = 512;
        let results: Vec<(f64, f64)> = (0..outs.div_ceil(chunk))
            .into_par_iter()
            .flat_map_iter(|c| {
                let j0 = c * chunk;
                let j1 = (j0 + chunk).min(outs);
                let cols = self.coef.columns(j0, j1 - j0);
                let vals = &b * cols;
                (0..(j1 - j0))
                    .map(|jj| {
                        let col = vals.column(jj);
                        let (mut imin, mut imax) = (0, 0);
                        for (i, &v) in col.iter().enumerate() {
                            if v < col[imin] {
                                imin = i;
                            }
                            if v > col[imax] {
                                imax = i;
                            }
                        }
                        let j = j0 + jj;
                        let lo = self.refine(j, &grid[imin], 1.0).min(col[imin]);
                        let hi = -self.refine(j, &grid[imax], -1.0).min(-col[imax]);
                        (lo, hi)
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        results.into_iter().unzip()
    }

    /// Coordinate refinement of `sign · p_j` (minimisation) from `start`;
    /// returns the minimum found of `sign · p_j`.
    fn refine(&self, j: usize, start: &[f64], sign: f64) -> f64 {
        let n = self.basis.dim();
        let q = self.basis.order();
        let coef = self.coef.column(j);
        let idx = self.basis.indices();
        let mut x = start.to_vec();
        let tvals = |g: f64| {
            let mut t = [0.0f64; 13];
            t[0] = 1.0;
            if q >= 1 {
                t[1] = g;
            }
            for d in 2..=q {
                t[d] = 2.0 * g * t[d - 1] - t[d - 2];
            }
            t
        };
        let mut best = f64::INFINITY;
        for _sweep in 0..30 {
            let before = best;
            for i in 0..n {
                // Univariate Chebyshev coefficients along coordinate i.
                let tv: Vec<[f64; 13]> = x.iter().map(|&g| tvals(g)).collect();
                let mut a = [0.0f64; 13];
                for (k, mi) in idx.iter().enumerate() {
                    let mut w = sign * coef[k];
                    for (l, &d) in mi.iter().enumerate() {
                        if l != i {
                            w *= tv[l][d as usize];
                        }
                    }
                    a[mi[i] as usize] += w;
                }
                let (xi, v) = min_cheb_1d(&a[..=q]);
                if v < best {
                    best = v;
                    x[i] = xi;
                }
            }
            if best.is_nan() || best >= before - 1e-15 * best.abs().max(1e-300) {
                break;
            }
        }
        best
    }
}

/// Value of a Chebyshev series Σ a_d T_d(x) and its first two derivatives.
fn cheb_eval(a: &[f64], x: f64) -> (f64, f64, f64) {
    // T_d, T_d', T_d'' by recurrence.
    let (mut t0, mut t1) = (1.0, x);
    let (mut d0, mut d1) = (0.0, 1.0);
    let (mut s0, mut s1) = (0.0, 0.0);
    let mut v = a[0];
    let mut dv = 0.0;
    let mut ddv = 0.0;
    if a.len() > 1 {
        v += a[1] * x;
        dv += a[1];
    }
    for &ad in a.iter().skip(2) {
        let t2 = 2.0 * x * t1 - t0;
        let d2 = 2.0 * t1 + 2.0 * x * d1 - d0;
        let s2 = 4.0 * d1 + 2.0 * x * s1 - s0;
        v += ad * t2;
        dv += ad * d2;
        ddv += ad * s2;
        (t0, t1, d0, d1, s0, s1) = (t1, t2, d1, d2, s1, s2);
    }
    (v, dv, ddv)
}

/// Minimum of Σ a_d T_d over [−1, 1]: (argmin, min).
fn min_cheb_1d(a: &[f64]) -> (f64, f64) {
    const K: usize = 65;
    let mut best = (-1.0, cheb_eval(a, -1.0).0);
    let mut cells = Vec::new();
    for k in 0..K {
        let x = -1.0 + 2.0 * k as f64 / (K - 1) as f64;
        let v = cheb_eval(a, x).0;
        if v < best.1 {
            best = (x, v);
        }
        cells.push((x, v));
    }
    // Newton on p' from the best scan point (and its neighbours' cells).
    let mut x = best.0;
    for _ in 0..40 {
        let (_, d, dd) = cheb_eval(a, x);
        if dd <= 0.0 || !d.is_finite() {
            break;
        }
        let nx = (x - d / dd).clamp(-1.0, 1.0);
        if (nx - x).abs() < 1e-15 {
            x = nx;
            break;
        }
        x = nx;
    }
    let v = cheb_eval(a, x).0;
    if v < best.1 && (x - best.0).abs() <= 2.0 / (K - 1) as f64 {
        best = (x, v);
    }
    best
}

/// Evaluates many outputs' minima and maxima in parallel over `points`:
/// the envelope of the given samples (used by ISM).
pub fn envelope_of(samples: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let m = samples.first().map(|s| s.len()).unwrap_or(0);
    let mut lo = vec![f64::INFINITY; m];
    let mut hi = vec![f64::NEG_INFINITY; m];
    for s in samples {
        for j in 0..m {
            lo[j] = lo[j].min(s[j]);
            hi[j] = hi[j].max(s[j]);
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn term_counts() {
        assert_eq!(n_terms(1, 4), 5);
        assert_eq!(n_terms(2, 4), 15);
        assert_eq!(n_terms(3, 4), 35);
        assert_eq!(n_terms(3, 3), 20);
        for (n, q) in [(1, 4), (2, 3), (3, 4), (4, 2)] {
            assert_eq!(Basis::new(n, q).unwrap().len(), n_terms(n, q));
        }
        assert_eq!(node_order(1, 4), 10);
        assert_eq!(node_order(2, 4), 6);
        assert_eq!(node_order(3, 4), 5);
        assert_eq!(node_order(3, 3), 4);
    }

    #[test]
    fn collocation_is_deterministic_and_distinct() {
        let b = Basis::new(3, 4).unwrap();
        let p1 = collocation_points(&b, 7);
        let p2 = collocation_points(&b, 7);
        assert_eq!(p1, p2);
        assert_eq!(p1.len(), 70);
        for i in 0..p1.len() {
            for j in 0..i {
                assert_ne!(p1[i], p1[j]);
            }
        }
        assert_ne!(collocation_points(&b, 8), p1);
        assert_eq!(collocation_points(&Basis::new(1, 4).unwrap(), 0).len(), 10);
    }

    #[test]
    fn one_d_minimum() {
        // (x − 0.3)² − 1 = x² − 0.6x − 0.91 = 0.5 T2 + 0.5 − 0.6 T1 − 0.91.
        let (x, v) = min_cheb_1d(&[-0.41, -0.6, 0.5]);
        assert!(
            (x - 0.3).abs() < 1e-12 && (v + 1.0).abs() < 1e-14,
            "{x} {v}"
        );
        // Monotone: minimum at an end.
        let (x, v) = min_cheb_1d(&[0.0, 2.0]);
        assert_eq!((x, v), (-1.0, -2.0));
    }
}
