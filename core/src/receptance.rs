//! The linear part at one speed, per harmonic: dynamic stiffness
//! Z_j = K̃ − Ω_j² M + iΩ_j C̃ (paper Eq. B7 in complex form), its
//! receptance at the rub DOFs (x_h, y_h), and the linear forced response.
//! Always `f64`; the residual layers cast what they need.
//!
//! Complex amplitude convention: a DOF `a cos Ωt + b sin Ωt` has complex
//! amplitude `a − i b`, so that `Z (a − i b) = c − i d` is Eq. B7's real
//! block `[[A, B], [−B, A]] [a; b] = [c; d]` with A = K̃ − Ω²M, B = ΩC̃.

use crate::error::Error;
use crate::layout::{
    harmonic_index, lambda_max, Buf, Dims, Zeroed, COND_DOFS, NCOND, NDOF, XH, XL, YH, YL,
};
use crate::model::RotorModel;
use crate::scalar::Cplx;
use core::marker::PhantomData;

type C64 = Cplx<f64>;

/// Linear data of one harmonic at the prepared speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HarmonicLinear {
    /// Frequency Ω_j = k1 ω1 + k2 ω2 [rad/s].
    pub omega: f64,
    /// Condensed dynamic stiffness D_j = R_j⁻¹ at (x_h, y_h) [N/m], where
    /// R_j is the 2 × 2 receptance of the full linear system at those DOFs.
    pub dyn_stiffness: [[C64; NCOND]; NCOND],
    /// Receptance columns T_j = Z_j⁻¹ Pᵀ (8 × 2): response of every DOF to
    /// a unit force on x_h / y_h [m/N].
    pub transfer: [[C64; NCOND]; NDOF],
    /// Linear forced response Z_j⁻¹ F_j of every DOF (gravity for j = 0,
    /// LP unbalance at k = (1,0), HP unbalance at k = (0,1), else 0) \[m\].
    pub forced: [C64; NDOF],
    /// External force F_j (complex amplitude) \[N\].
    pub force: [C64; NDOF],
    /// ∂D_j/∂ω1 (condensed dynamic stiffness derivative) [N s/m].
    pub dyn_stiffness_dw: [[C64; NCOND]; NCOND],
    /// ∂(Z_j⁻¹ F_j)/∂ω1 of every DOF [m s].
    pub forced_dw: [C64; NDOF],
}

impl Zeroed for HarmonicLinear {
    const ZEROED: Self = HarmonicLinear {
        omega: 0.0,
        dyn_stiffness: [[C64::ZEROED; NCOND]; NCOND],
        transfer: [[C64::ZEROED; NCOND]; NDOF],
        forced: [C64::ZEROED; NDOF],
        force: [C64::ZEROED; NDOF],
        dyn_stiffness_dw: [[C64::ZEROED; NCOND]; NCOND],
        forced_dw: [C64::ZEROED; NDOF],
    };
}

/// The linear part at one LP speed for every harmonic of order `D`.
pub struct Receptance<D: Dims> {
    omega1: f64,
    lambda: f64,
    harmonics: D::PerHarmonic<HarmonicLinear>,
    derivatives: bool,
    _d: PhantomData<D>,
}

impl<D: Dims> Default for Receptance<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<D: Dims> Receptance<D> {
    /// Zeroed storage; call [`Receptance::prepare`] before use.
    pub const fn new() -> Self {
        Receptance {
            omega1: 0.0,
            lambda: 0.0,
            harmonics: <D::PerHarmonic<HarmonicLinear> as Buf<HarmonicLinear>>::ZEROED,
            derivatives: false,
            _d: PhantomData,
        }
    }

    /// LP speed ω1 of the last successful `prepare` [rad/s].
    pub fn omega1(&self) -> f64 {
        self.omega1
    }

    /// Speed ratio λ used.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Per-harmonic data (index = position in `D::SET`).
    pub fn harmonics(&self) -> &[HarmonicLinear] {
        self.harmonics.as_ref()
    }

    /// Checks ω1 and λ against the solver's preconditions.
    pub fn check_speed(model: &RotorModel, omega1: f64) -> Result<(), Error> {
        crate::speed::check_omega(omega1)
            .map_err(|e| Error::SpeedOutOfRange { omega1: e.omega1 })?;
        let lambda = model.lambda();
        let max = lambda_max(D::NH);
        if !(lambda > 1.0 && lambda < max) {
            return Err(Error::SpeedRatioOutOfRange { lambda, max });
        }
        Ok(())
    }

    /// Computes every harmonic's linear data at LP speed `omega1`, including
    /// the speed derivatives (`dyn_stiffness_dw`, `forced_dw`).
    pub fn prepare(&mut self, model: &RotorModel, omega1: f64) -> Result<(), Error> {
        self.prepare_with(model, omega1, true)
    }

    /// `true` when the last `prepare` computed the speed derivatives.
    pub fn has_derivatives(&self) -> bool {
        self.derivatives
    }

    /// As [`Receptance::prepare`]; with `derivatives = false` the speed
    /// derivatives are skipped (about half the cost) and set to NaN, so a
    /// caller that needs them and forgot cannot get silently wrong numbers.
    pub fn prepare_with(
        &mut self,
        model: &RotorModel,
        omega1: f64,
        derivatives: bool,
    ) -> Result<(), Error> {
        self.derivatives = false;
        Self::check_speed(model, omega1)?;
        let lambda = model.lambda();
        let kt = model.k_total();
        let ct = model.c_total(omega1);
        let (lp, hp) = model.unbalance(omega1);
        let j_lp = harmonic_index(D::SET, 1, 0);
        let j_hp = harmonic_index(D::SET, 0, 1);
        for (j, (h, out)) in D::SET
            .iter()
            .zip(self.harmonics.as_mut().iter_mut())
            .enumerate()
        {
            let mut force = [C64::new(0.0, 0.0); NDOF];
            if j == 0 {
                for (d, f) in force.iter_mut().enumerate() {
                    *f = C64::new(model.gravity[d], 0.0);
                }
            }
            // x: F cos Ωt -> F;  y: F sin Ωt -> −iF.
            if Some(j) == j_lp {
                force[XL] = C64::new(lp, 0.0);
                force[YL] = C64::new(0.0, -lp);
            }
            if Some(j) == j_hp {
                force[XH] = C64::new(hp, 0.0);
                force[YH] = C64::new(0.0, -hp);
            }
            let harmonic = HarmonicInput {
                k1: h.k1 as f64,
                k2: h.k2 as f64,
                omega1,
                lambda,
                constant: j == 0,
                derivatives,
            };
            harmonic_linear(model, &kt, &ct, &harmonic, &force, out)
                .map_err(|()| Error::SingularReceptance { harmonic: j as u16 })?;
        }
        self.omega1 = omega1;
        self.lambda = lambda;
        self.derivatives = derivatives;
        Ok(())
    }
}

/// One harmonic's frequency data.
struct HarmonicInput {
    k1: f64,
    k2: f64,
    omega1: f64,
    lambda: f64,
    constant: bool,
    derivatives: bool,
}

/// 8 × 8 complex matrix, row-major arrays (small stack footprint).
type CMat8 = [[C64; NDOF]; NDOF];

/// In-place LU with partial pivoting of an 8 × 8 complex matrix.
fn clu(a: &mut CMat8, piv: &mut [usize; NDOF]) -> Result<(), ()> {
    for k in 0..NDOF {
        let mut p = k;
        let mut best = a[k][k].norm_sqr();
        for (i, row) in a.iter().enumerate().skip(k + 1) {
            let v = row[k].norm_sqr();
            if v > best {
                best = v;
                p = i;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return Err(());
        }
        piv[k] = p;
        a.swap(k, p);
        let inv = C64::new(1.0, 0.0) / a[k][k];
        let pivot_row = a[k];
        for row in a.iter_mut().skip(k + 1) {
            let l = row[k] * inv;
            row[k] = l;
            for c in k + 1..NDOF {
                row[c] -= l * pivot_row[c];
            }
        }
    }
    Ok(())
}

/// Solves with the factors of [`clu`] for `K` right-hand sides in place.
fn csolve<const K: usize>(a: &CMat8, piv: &[usize; NDOF], b: &mut [[C64; K]; NDOF]) {
    for k in 0..NDOF {
        b.swap(k, piv[k]);
    }
    for i in 1..NDOF {
        for j in 0..i {
            let l = a[i][j];
            for r in 0..K {
                let v = b[j][r];
                b[i][r] -= l * v;
            }
        }
    }
    for i in (0..NDOF).rev() {
        for j in i + 1..NDOF {
            let u = a[i][j];
            for r in 0..K {
                let v = b[j][r];
                b[i][r] -= u * v;
            }
        }
        let inv = C64::new(1.0, 0.0) / a[i][i];
        for r in 0..K {
            b[i][r] *= inv;
        }
    }
}

fn finite(v: &C64) -> bool {
    v.re.is_finite() && v.im.is_finite()
}

/// The linear data of one harmonic (kept out of line: its temporaries must
/// not stack up with the caller's frame on the firmware target).
#[inline(never)]
fn harmonic_linear(
    model: &RotorModel,
    kt: &crate::model::Mat8,
    ct: &crate::model::Mat8,
    h: &HarmonicInput,
    force: &[C64; NDOF],
    out: &mut HarmonicLinear,
) -> Result<(), ()> {
    let w = (h.k1 + h.k2 * h.lambda) * h.omega1;
    let mut z: CMat8 = [[C64::new(0.0, 0.0); NDOF]; NDOF];
    for r in 0..NDOF {
        for c in 0..NDOF {
            z[r][c] = C64::new(kt[(r, c)] - w * w * model.m[(r, c)], w * ct[(r, c)]);
        }
    }
    let mut piv = [0usize; NDOF];
    clu(&mut z, &mut piv)?;
    // Columns: unit force on x_h, unit force on y_h, external force.
    let mut sol = [[C64::new(0.0, 0.0); 3]; NDOF];
    sol[XH][0] = C64::new(1.0, 0.0);
    sol[YH][1] = C64::new(1.0, 0.0);
    for d in 0..NDOF {
        sol[d][2] = force[d];
    }
    csolve(&z, &piv, &mut sol);
    if !sol.iter().flatten().all(finite) {
        return Err(());
    }
    out.omega = w;
    out.force = *force;
    for d in 0..NDOF {
        out.transfer[d] = [sol[d][0], sol[d][1]];
        out.forced[d] = sol[d][2];
    }
    let r = [out.transfer[COND_DOFS[0]], out.transfer[COND_DOFS[1]]];
    out.dyn_stiffness = inverse2(r).ok_or(())?;
    if !h.derivatives {
        let nan = C64::new(f64::NAN, f64::NAN);
        out.dyn_stiffness_dw = [[nan; NCOND]; NCOND];
        out.forced_dw = [nan; NDOF];
        return Ok(());
    }
    // Speed derivatives: Z' = −2ΩΩ'M + iΩ'C̃ + iΩC̃', Ω' = k1 + λk2,
    // C̃' = G1 + λG2, F' = 2F/ω1 for the unbalances (∝ ω1²), 0 for gravity.
    // R' = −P Z⁻¹ Z' T, D' = −D R' D, (Z⁻¹F)' = Z⁻¹ (F' − Z' Z⁻¹ F).
    let wp = h.k1 + h.k2 * h.lambda;
    let mut rhs = [[C64::new(0.0, 0.0); 3]; NDOF];
    for r in 0..NDOF {
        for c in 0..NDOF {
            let dc = model.g1[(r, c)] + h.lambda * model.g2[(r, c)];
            let zp = C64::new(-2.0 * w * wp * model.m[(r, c)], wp * ct[(r, c)] + w * dc);
            for q in 0..3 {
                rhs[r][q] += zp * sol[c][q];
            }
        }
        let fp = if h.constant || h.omega1 == 0.0 {
            C64::new(0.0, 0.0)
        } else {
            force[r] * (2.0 / h.omega1)
        };
        rhs[r][2] = fp - rhs[r][2];
    }
    csolve(&z, &piv, &mut rhs);
    let mut rp = [[C64::new(0.0, 0.0); NCOND]; NCOND];
    for a in 0..NCOND {
        for b in 0..NCOND {
            rp[a][b] = -rhs[COND_DOFS[a]][b];
        }
    }
    let dk = out.dyn_stiffness;
    for a in 0..NCOND {
        for b in 0..NCOND {
            let mut acc = C64::new(0.0, 0.0);
            for p in 0..NCOND {
                for q in 0..NCOND {
                    acc -= dk[a][p] * rp[p][q] * dk[q][b];
                }
            }
            out.dyn_stiffness_dw[a][b] = acc;
        }
    }
    for d in 0..NDOF {
        out.forced_dw[d] = rhs[d][2];
    }
    if !out
        .forced_dw
        .iter()
        .chain(out.dyn_stiffness_dw.iter().flatten())
        .all(finite)
    {
        return Err(());
    }
    Ok(())
}

/// Inverse of a 2 × 2 complex matrix; `None` if singular or non-finite.
fn inverse2(r: [[C64; 2]; 2]) -> Option<[[C64; 2]; 2]> {
    let det = r[0][0] * r[1][1] - r[0][1] * r[1][0];
    if det.norm_sqr() == 0.0 || !det.re.is_finite() || !det.im.is_finite() {
        return None;
    }
    let inv = C64::new(1.0, 0.0) / det;
    Some([
        [r[1][1] * inv, -r[0][1] * inv],
        [-r[1][0] * inv, r[0][0] * inv],
    ])
}
