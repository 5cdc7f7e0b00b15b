//! Shared, independent helpers of the verification suite: a reference
//! linear solver (nalgebra, complex 8×8), torus synthesis and brute-force
//! scans written from `model.md` rather than from `core/src`.
#![allow(dead_code)]

use dualrub_core::dft::RowTransform;
use dualrub_core::layout::{
    cond_index, cos_coef, full_index, sin_coef, Dims, Harmonic, Nh5, CONST_COEF, NDOF,
};
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Solution, Workspace, Workspace64};
use nalgebra::{Complex, DMatrix, DVector};

/// Complex f64.
pub type C64 = Complex<f64>;

/// DOF indices of model.md §1 (U = [x_l, y_l, θx_l, θy_l, x_h, y_h, θx_h, θy_h]).
pub const XL: usize = 0;
pub const YL: usize = 1;
pub const XH: usize = 4;
pub const YH: usize = 5;

/// A heap-allocated f64 / Nh = 5 / N = 32 workspace (it is ~150 KB).
pub fn ws64() -> Box<Workspace64> {
    Box::new(Workspace64::new())
}

/// Converged solution at `omega1` from the linear guess (panics on failure:
/// the speeds used by the tests are known to converge).
pub fn solve64(model: &RotorModel, ws: &mut Workspace64, omega1: f64) -> Solution {
    let opts = NewtonOptions::default_for::<f64>();
    solve(model, ws, omega1, Guess::Linear, &opts)
        .unwrap_or_else(|e| panic!("solve at {omega1} rad/s failed: {e}"))
}

/// Frequency k1 ω1 + k2 λ ω1, recomputed here from model.md §2.
pub fn freq(h: Harmonic, omega1: f64, lam: f64) -> f64 {
    (h.k1 as f64 + lam * h.k2 as f64) * omega1
}

// ---------------------------------------------------------------------------
// Exact linear steady state (model.md "Known facts"): static sag + LP-synchronous
// + HP-synchronous response, each from one 8×8 solve with nalgebra.
// ---------------------------------------------------------------------------

/// The linear steady state: U(t) = sag + Re(lp e^{iω1 t}) + Re(hp e^{iω2 t}).
pub struct LinearRef {
    pub sag: [f64; NDOF],
    pub lp: [C64; NDOF],
    pub hp: [C64; NDOF],
}

/// Dynamic stiffness −Ω²M + iΩC̃ + K̃ (complex 8×8, nalgebra).
pub fn dyn_stiffness(model: &RotorModel, omega1: f64, w: f64) -> DMatrix<C64> {
    let kt = model.k_total();
    let ct = model.c_total(omega1);
    DMatrix::from_fn(NDOF, NDOF, |r, c| {
        C64::new(kt[(r, c)] - w * w * model.m[(r, c)], w * ct[(r, c)])
    })
}

pub fn linear_reference(model: &RotorModel, omega1: f64) -> LinearRef {
    let p = *model.params();
    let kt = model.k_total();
    let k = DMatrix::from_fn(NDOF, NDOF, |r, c| kt[(r, c)]);
    // Gravity: −m g on y (model.md §1).
    let mut qs = DVector::<f64>::zeros(NDOF);
    qs[YL] = -p.ml * p.g;
    qs[YH] = -p.mh * p.g;
    let sag = k.lu().solve(&qs).expect("K̃ regular");
    // x: F cos ωt = Re(F e^{iωt}); y: F sin ωt = Re(−iF e^{iωt}).
    let w2 = p.lam * omega1;
    let f_lp = p.ml * p.e1 * omega1 * omega1;
    let f_hp = p.mh * p.e2 * w2 * w2;
    let mut f1 = DVector::from_element(NDOF, C64::new(0.0, 0.0));
    f1[XL] = C64::new(f_lp, 0.0);
    f1[YL] = C64::new(0.0, -f_lp);
    let mut f2 = DVector::from_element(NDOF, C64::new(0.0, 0.0));
    f2[XH] = C64::new(f_hp, 0.0);
    f2[YH] = C64::new(0.0, -f_hp);
    let a1 = dyn_stiffness(model, omega1, omega1)
        .lu()
        .solve(&f1)
        .expect("Z(ω1) regular");
    let a2 = dyn_stiffness(model, omega1, w2)
        .lu()
        .solve(&f2)
        .expect("Z(ω2) regular");
    let mut out = LinearRef {
        sag: [0.0; NDOF],
        lp: [C64::new(0.0, 0.0); NDOF],
        hp: [C64::new(0.0, 0.0); NDOF],
    };
    for d in 0..NDOF {
        out.sag[d] = sag[d];
        out.lp[d] = a1[d];
        out.hp[d] = a2[d];
    }
    out
}

impl LinearRef {
    /// Per-DOF coefficient vector (a0, a1, b1, …) in the layout of `set`:
    /// Re(X e^{iθ}) = Re X cos θ − Im X sin θ, so a = Re X, b = −Im X.
    pub fn coefs(&self, set: &[Harmonic], dof: usize) -> Vec<f64> {
        let mut v = vec![0.0; 1 + 2 * (set.len() - 1)];
        v[CONST_COEF] = self.sag[dof];
        for (j, h) in set.iter().enumerate().skip(1) {
            let z = match (h.k1, h.k2) {
                (1, 0) => self.lp[dof],
                (0, 1) => self.hp[dof],
                _ => continue,
            };
            v[cos_coef(j)] = z.re;
            v[sin_coef(j)] = -z.im;
        }
        v
    }
}

// ---------------------------------------------------------------------------
// Torus synthesis and brute-force amplitude scans (model.md Eq. 17 / 26).
// ---------------------------------------------------------------------------

/// Value of one DOF at (τ1, τ2) from its per-DOF coefficients (direct sum).
pub fn eval_dof(set: &[Harmonic], c: &[f64], t1: f64, t2: f64) -> f64 {
    let mut v = c[CONST_COEF];
    for (j, h) in set.iter().enumerate().skip(1) {
        let th = h.k1 as f64 * t1 + h.k2 as f64 * t2;
        v += c[cos_coef(j)] * th.cos() + c[sin_coef(j)] * th.sin();
    }
    v
}

/// √(x² + y²) at (τ1, τ2).
pub fn radius(set: &[Harmonic], x: &[f64], y: &[f64], t1: f64, t2: f64) -> f64 {
    eval_dof(set, x, t1, t2).hypot(eval_dof(set, y, t1, t2))
}

/// Brute-force maximum of √(x²+y²) over an m × m grid of [0, 2π)² shifted
/// by (o1, o2) and scaled by `width/2π` — the plain scan when o = 0,
/// width = 2π. Separable evaluation: per τ1 row, collapse the harmonics onto
/// complex k2-spectra, then sum over the precomputed e^{i k2 τ2} table.
pub fn scan_max_window(
    set: &[Harmonic],
    x: &[f64],
    y: &[f64],
    m: usize,
    o1: f64,
    o2: f64,
    width: f64,
) -> (f64, f64, f64) {
    let kmax = set
        .iter()
        .map(|h| h.k2.unsigned_abs() as usize)
        .max()
        .unwrap_or(0);
    let step = width / m as f64;
    // e^{i k2 τ2} for every grid τ2 and k2 = 0..=kmax.
    let mut tab = vec![C64::new(0.0, 0.0); m * (kmax + 1)];
    for n2 in 0..m {
        let t2 = o2 + step * n2 as f64;
        for k in 0..=kmax {
            tab[n2 * (kmax + 1) + k] = C64::from_polar(1.0, k as f64 * t2);
        }
    }
    let mut best = (-1.0, 0.0, 0.0);
    let mut vx = vec![C64::new(0.0, 0.0); kmax + 1];
    let mut vy = vec![C64::new(0.0, 0.0); kmax + 1];
    for n1 in 0..m {
        let t1 = o1 + step * n1 as f64;
        vx.iter_mut().for_each(|v| *v = C64::new(0.0, 0.0));
        vy.iter_mut().for_each(|v| *v = C64::new(0.0, 0.0));
        vx[0] = C64::new(x[CONST_COEF], 0.0);
        vy[0] = C64::new(y[CONST_COEF], 0.0);
        for (j, h) in set.iter().enumerate().skip(1) {
            // a cos θ + b sin θ = Re((a − i b) e^{iθ}), θ = k1τ1 + k2τ2.
            let e = C64::from_polar(1.0, h.k1 as f64 * t1);
            let zx = C64::new(x[cos_coef(j)], -x[sin_coef(j)]) * e;
            let zy = C64::new(y[cos_coef(j)], -y[sin_coef(j)]) * e;
            if h.k2 >= 0 {
                vx[h.k2 as usize] += zx;
                vy[h.k2 as usize] += zy;
            } else {
                vx[(-h.k2) as usize] += zx.conj();
                vy[(-h.k2) as usize] += zy.conj();
            }
        }
        for n2 in 0..m {
            let row = &tab[n2 * (kmax + 1)..(n2 + 1) * (kmax + 1)];
            let (mut xs, mut ys) = (0.0, 0.0);
            for k in 0..=kmax {
                xs += (vx[k] * row[k]).re;
                ys += (vy[k] * row[k]).re;
            }
            let r = xs.hypot(ys);
            if r > best.0 {
                best = (r, t1, o2 + step * n2 as f64);
            }
        }
    }
    best
}

/// Plain m × m brute-force scan of [0, 2π)².
pub fn scan_max(set: &[Harmonic], x: &[f64], y: &[f64], m: usize) -> (f64, f64, f64) {
    scan_max_window(set, x, y, m, 0.0, 0.0, 2.0 * std::f64::consts::PI)
}

/// Brute-force scan followed by repeated zoomed brute-force scans (33 × 33,
/// window shrinking 8× per level) around the best point: converges to the
/// local maximum of the global scan's basin to rounding level.
pub fn scan_max_zoom(set: &[Harmonic], x: &[f64], y: &[f64], m: usize) -> (f64, f64, f64) {
    let mut best = scan_max(set, x, y, m);
    let mut width = 4.0 * 2.0 * std::f64::consts::PI / m as f64;
    for _ in 0..14 {
        let cand = scan_max_window(
            set,
            x,
            y,
            33,
            best.1 - width / 2.0,
            best.2 - width / 2.0,
            width,
        );
        if cand.0 > best.0 {
            best = cand;
        }
        width /= 8.0;
    }
    best
}

// ---------------------------------------------------------------------------
// Coefficient vectors and the AFT grid.
// ---------------------------------------------------------------------------

/// Split a condensed vector (cond_index layout) into per-DOF (x_h, y_h).
pub fn split_cond<S: Copy + Into<f64>>(nx: usize, u: &[S]) -> (Vec<f64>, Vec<f64>) {
    let x = (0..nx).map(|c| u[cond_index(c, 0)].into()).collect();
    let y = (0..nx).map(|c| u[cond_index(c, 1)].into()).collect();
    (x, y)
}

/// The full 8·NX vector X (full_index layout) recovered from the workspace.
pub fn full_x<E: RowTransform<N>, D: Dims, const N: usize>(
    ws: &mut Workspace<E, D, N>,
) -> Vec<f64> {
    let mut x = vec![0.0; D::NFULL];
    let mut c = vec![0.0; D::NX];
    for dof in 0..NDOF {
        ws.recover_dof(dof, &mut c);
        for coef in 0..D::NX {
            x[full_index(coef, dof)] = c[coef];
        }
    }
    x
}

/// min over the N × N AFT grid of |r − δ| for HP coefficients (x, y): a
/// central difference of step h on one coefficient moves every grid point's r
/// by at most h, so if this exceeds h no grid point crosses the kink.
pub fn kink_gap(set: &[Harmonic], x: &[f64], y: &[f64], n: usize, delta: f64) -> f64 {
    let mut gap = f64::INFINITY;
    let two_pi = 2.0 * std::f64::consts::PI;
    for n1 in 0..n {
        for n2 in 0..n {
            let (t1, t2) = (two_pi * n1 as f64 / n as f64, two_pi * n2 as f64 / n as f64);
            gap = gap.min((radius(set, x, y, t1, t2) - delta).abs());
        }
    }
    gap
}

/// Number of AFT grid points with r > δ.
pub fn contact_count(set: &[Harmonic], x: &[f64], y: &[f64], n: usize, delta: f64) -> usize {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut k = 0;
    for n1 in 0..n {
        for n2 in 0..n {
            let (t1, t2) = (two_pi * n1 as f64 / n as f64, two_pi * n2 as f64 / n as f64);
            k += (radius(set, x, y, t1, t2) > delta) as usize;
        }
    }
    k
}

/// ∞-norm.
pub fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The Nh = 5 harmonic set.
pub fn set5() -> &'static [Harmonic] {
    Nh5::SET
}
