//! Residual and Jacobian of the harmonic balance (paper Eq. 20):
//!
//! * [`CondensedSystem`]: the exact condensation onto the rub DOFs
//!   (x_h, y_h), 2·NX unknowns (122 for Nh = 5):
//!   `g_j = D_j (u_j − u_j^lin) + F̂_j(u)` per harmonic, with D_j the
//!   condensed dynamic stiffness (inverse receptance) and u^lin the linear
//!   forced response — the Schur complement of the full system.
//! * [`FullSystem`]: the full 8·NX system `g = H X + F̂(X) − H_e`
//!   (488 unknowns for Nh = 5), kept for verification.
//!
//! Both implement [`NewtonSystem`]; F̂ are the coefficients of the casing
//! force F (the generalised rotor force is −F), so g = 0 is the balance.

use crate::aft::Aft;
use crate::dft::RowTransform;
use crate::layout::{
    cond_index, cos_coef, full_index, sin_coef, Dims, COND_DOFS, CONST_COEF, NCOND, NDOF,
};
use crate::model::{Mat8, RotorModel};
use crate::newton::NewtonSystem;
use crate::receptance::{HarmonicLinear, Receptance};
use crate::scalar::{Cplx, Scalar};

/// Complex amplitude a − i b of a DOF from its (a, b) coefficients.
#[inline]
fn amplitude(a: f64, b: f64) -> Cplx<f64> {
    Cplx::new(a, -b)
}

/// Adds the linear condensed terms D_j (u_j − u_j^lin) to `g`.
fn add_linear_residual<S: Scalar>(harmonics: &[HarmonicLinear], u: &[S], g: &mut [S]) {
    for (j, hl) in harmonics.iter().enumerate() {
        let dk = &hl.dyn_stiffness;
        if j == 0 {
            for c in 0..NCOND {
                let mut acc = 0.0;
                for d in 0..NCOND {
                    let delta = u[cond_index(CONST_COEF, d)].to_f64() - hl.forced[COND_DOFS[d]].re;
                    acc += dk[c][d].re * delta;
                }
                g[cond_index(CONST_COEF, c)] += S::from_f64(acc);
            }
            continue;
        }
        let (ia, ib) = (cos_coef(j), sin_coef(j));
        let mut delta = [Cplx::new(0.0, 0.0); NCOND];
        for d in 0..NCOND {
            let ud = amplitude(u[cond_index(ia, d)].to_f64(), u[cond_index(ib, d)].to_f64());
            delta[d] = ud - hl.forced[COND_DOFS[d]];
        }
        for c in 0..NCOND {
            let p = dk[c][0] * delta[0] + dk[c][1] * delta[1];
            g[cond_index(ia, c)] += S::from_f64(p.re);
            g[cond_index(ib, c)] += S::from_f64(-p.im);
        }
    }
}

/// Writes the linear condensed Jacobian (block diagonal) into `jac` (n = NQ).
fn linear_jacobian<S: Scalar>(harmonics: &[HarmonicLinear], jac: &mut [S], n: usize) {
    for (j, hl) in harmonics.iter().enumerate() {
        let dk = &hl.dyn_stiffness;
        for c in 0..NCOND {
            for d in 0..NCOND {
                let (a, b) = (dk[c][d].re, dk[c][d].im);
                if j == 0 {
                    jac[cond_index(CONST_COEF, c) * n + cond_index(CONST_COEF, d)] = S::from_f64(a);
                    continue;
                }
                let (ra, rb) = (cond_index(cos_coef(j), c), cond_index(sin_coef(j), c));
                let (ca, cb) = (cond_index(cos_coef(j), d), cond_index(sin_coef(j), d));
                jac[ra * n + ca] = S::from_f64(a);
                jac[ra * n + cb] = S::from_f64(b);
                jac[rb * n + ca] = S::from_f64(-b);
                jac[rb * n + cb] = S::from_f64(a);
            }
        }
    }
}

/// The condensed system on (x_h, y_h) at the speed prepared in `rec`.
pub struct CondensedSystem<'a, E: RowTransform<N>, D: Dims, const N: usize> {
    rec: &'a Receptance<D>,
    aft: &'a mut Aft<E, D, N>,
}

impl<'a, E: RowTransform<N>, D: Dims, const N: usize> CondensedSystem<'a, E, D, N> {
    /// Borrows the prepared linear part and the AFT (contact set).
    pub fn new(rec: &'a Receptance<D>, aft: &'a mut Aft<E, D, N>) -> Self {
        CondensedSystem { rec, aft }
    }

    /// Grid points in contact at the last evaluation.
    pub fn contact_points(&self) -> u32 {
        self.aft.contact_points()
    }

    /// Writes the linear solution (no contact) into `u` (length NQ).
    pub fn linear_guess(rec: &Receptance<D>, u: &mut [E::Scalar]) {
        for (j, hl) in rec.harmonics().iter().enumerate() {
            for c in 0..NCOND {
                let z = hl.forced[COND_DOFS[c]];
                if j == 0 {
                    u[cond_index(CONST_COEF, c)] = E::Scalar::from_f64(z.re);
                } else {
                    u[cond_index(cos_coef(j), c)] = E::Scalar::from_f64(z.re);
                    u[cond_index(sin_coef(j), c)] = E::Scalar::from_f64(-z.im);
                }
            }
        }
    }
}

impl<E: RowTransform<N>, D: Dims, const N: usize> CondensedSystem<'_, E, D, N> {
    /// ∂g/∂ω1 at `u` (analytic, from the receptance derivatives):
    /// D_j'(u_j − u_j^lin) − D_j u_j^lin' per harmonic, into `out` (length NQ).
    /// The rub force does not depend on ω1 explicitly.
    pub fn omega_derivative(&self, u: &[E::Scalar], out: &mut [E::Scalar]) {
        for (j, hl) in self.rec.harmonics().iter().enumerate() {
            let mut delta = [Cplx::new(0.0, 0.0); NCOND];
            for d in 0..NCOND {
                let ud = if j == 0 {
                    Cplx::new(u[cond_index(CONST_COEF, d)].to_f64(), 0.0)
                } else {
                    amplitude(
                        u[cond_index(cos_coef(j), d)].to_f64(),
                        u[cond_index(sin_coef(j), d)].to_f64(),
                    )
                };
                delta[d] = ud - hl.forced[COND_DOFS[d]];
            }
            for c in 0..NCOND {
                let mut p = Cplx::new(0.0, 0.0);
                for d in 0..NCOND {
                    p += hl.dyn_stiffness_dw[c][d] * delta[d]
                        - hl.dyn_stiffness[c][d] * hl.forced_dw[COND_DOFS[d]];
                }
                if j == 0 {
                    out[cond_index(CONST_COEF, c)] = E::Scalar::from_f64(p.re);
                } else {
                    out[cond_index(cos_coef(j), c)] = E::Scalar::from_f64(p.re);
                    out[cond_index(sin_coef(j), c)] = E::Scalar::from_f64(-p.im);
                }
            }
        }
    }
}

impl<E: RowTransform<N>, D: Dims, const N: usize> NewtonSystem for CondensedSystem<'_, E, D, N> {
    type Scalar = E::Scalar;
    fn len(&self) -> usize {
        D::NQ
    }
    fn residual(&mut self, u: &[E::Scalar], g: &mut [E::Scalar]) {
        self.aft.evaluate(u, g, false);
        add_linear_residual(self.rec.harmonics(), u, g);
    }
    fn residual_jacobian(&mut self, u: &[E::Scalar], g: &mut [E::Scalar], jac: &mut [E::Scalar]) {
        self.aft.evaluate(u, g, true);
        add_linear_residual(self.rec.harmonics(), u, g);
        let n = D::NQ;
        jac[..n * n].fill(E::Scalar::ZERO);
        linear_jacobian(self.rec.harmonics(), jac, n);
        self.aft.add_jacobian(jac, n, cond_index);
    }
}

/// The full 8·NX system (verification path). Needs two scratch vectors of
/// length NQ for the HP coefficients and their rub-force coefficients.
pub struct FullSystem<'a, E: RowTransform<N>, D: Dims, const N: usize> {
    rec: &'a Receptance<D>,
    aft: &'a mut Aft<E, D, N>,
    kt: Mat8,
    m: Mat8,
    ct: Mat8,
    u: &'a mut [E::Scalar],
    f: &'a mut [E::Scalar],
}

impl<'a, E: RowTransform<N>, D: Dims, const N: usize> FullSystem<'a, E, D, N> {
    /// Builds the full system at the speed prepared in `rec`; `u` and `f`
    /// are scratch of length ≥ NQ (shorter slices make every residual NaN).
    pub fn new(
        model: &RotorModel,
        rec: &'a Receptance<D>,
        aft: &'a mut Aft<E, D, N>,
        u: &'a mut [E::Scalar],
        f: &'a mut [E::Scalar],
    ) -> Self {
        FullSystem {
            rec,
            aft,
            kt: model.k_total(),
            m: model.m,
            ct: model.c_total(rec.omega1()),
            u,
            f,
        }
    }

    fn force(&mut self, x: &[E::Scalar], jacobian: bool) {
        for coef in 0..D::NX {
            for c in 0..NCOND {
                self.u[cond_index(coef, c)] = x[full_index(coef, COND_DOFS[c])];
            }
        }
        self.aft.evaluate(self.u, self.f, jacobian);
    }

    fn linear(&self, x: &[E::Scalar], g: &mut [E::Scalar]) {
        for (j, hl) in self.rec.harmonics().iter().enumerate() {
            let w = hl.omega;
            for r in 0..NDOF {
                if j == 0 {
                    let mut acc = -hl.force[r].re;
                    for d in 0..NDOF {
                        acc += self.kt[(r, d)] * x[full_index(CONST_COEF, d)].to_f64();
                    }
                    g[full_index(CONST_COEF, r)] = E::Scalar::from_f64(acc);
                    continue;
                }
                let (ia, ib) = (cos_coef(j), sin_coef(j));
                // Eq. B7: [[A, B], [−B, A]] [a; b] = [c; d], c − i d = F.
                let mut ga = -hl.force[r].re;
                let mut gb = hl.force[r].im;
                for d in 0..NDOF {
                    let a = self.kt[(r, d)] - w * w * self.m[(r, d)];
                    let b = w * self.ct[(r, d)];
                    let (xa, xb) = (x[full_index(ia, d)].to_f64(), x[full_index(ib, d)].to_f64());
                    ga += a * xa + b * xb;
                    gb += -b * xa + a * xb;
                }
                g[full_index(ia, r)] = E::Scalar::from_f64(ga);
                g[full_index(ib, r)] = E::Scalar::from_f64(gb);
            }
        }
    }

    fn add_force(&self, g: &mut [E::Scalar]) {
        for coef in 0..D::NX {
            for c in 0..NCOND {
                g[full_index(coef, COND_DOFS[c])] += self.f[cond_index(coef, c)];
            }
        }
    }
}

impl<E: RowTransform<N>, D: Dims, const N: usize> NewtonSystem for FullSystem<'_, E, D, N> {
    type Scalar = E::Scalar;
    fn len(&self) -> usize {
        D::NFULL
    }
    fn residual(&mut self, x: &[E::Scalar], g: &mut [E::Scalar]) {
        if self.u.len() < D::NQ || self.f.len() < D::NQ {
            g.fill(E::Scalar::from_f64(f64::NAN));
            return;
        }
        self.force(x, false);
        self.linear(x, g);
        self.add_force(g);
    }
    fn residual_jacobian(&mut self, x: &[E::Scalar], g: &mut [E::Scalar], jac: &mut [E::Scalar]) {
        if self.u.len() < D::NQ || self.f.len() < D::NQ {
            g.fill(E::Scalar::from_f64(f64::NAN));
            return;
        }
        self.force(x, true);
        self.linear(x, g);
        self.add_force(g);
        let n = D::NFULL;
        jac[..n * n].fill(E::Scalar::ZERO);
        for (j, hl) in self.rec.harmonics().iter().enumerate() {
            let w = hl.omega;
            for r in 0..NDOF {
                for d in 0..NDOF {
                    if j == 0 {
                        jac[full_index(CONST_COEF, r) * n + full_index(CONST_COEF, d)] =
                            E::Scalar::from_f64(self.kt[(r, d)]);
                        continue;
                    }
                    let a = E::Scalar::from_f64(self.kt[(r, d)] - w * w * self.m[(r, d)]);
                    let b = E::Scalar::from_f64(w * self.ct[(r, d)]);
                    let (ra, rb) = (full_index(cos_coef(j), r), full_index(sin_coef(j), r));
                    let (ca, cb) = (full_index(cos_coef(j), d), full_index(sin_coef(j), d));
                    jac[ra * n + ca] = a;
                    jac[ra * n + cb] = b;
                    jac[rb * n + ca] = -b;
                    jac[rb * n + cb] = a;
                }
            }
        }
        self.aft
            .add_jacobian(jac, n, |coef, c| full_index(coef, COND_DOFS[c]));
    }
}

#[cfg(test)]
mod tests {
    use crate::newton::NewtonSystem;
    use crate::{solve, Guess, NewtonOptions, RotorModel, Workspace64};

    extern crate std;
    use std::boxed::Box;
    use std::vec;

    #[test]
    fn omega_derivative_matches_central_differences() {
        let model = RotorModel::reference();
        let mut ws = Box::new(Workspace64::new());
        let opts = NewtonOptions::default_for::<f64>();
        for &w in &[500.0, 1065.0, 1100.0] {
            solve(&model, &mut ws, w, Guess::Linear, &opts).unwrap();
            let u = ws.condensed().to_vec();
            let n = u.len();
            let mut ana = vec![0.0; n];
            ws.condensed_system().omega_derivative(&u, &mut ana);
            let h = 1e-6 * w;
            let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
            ws.prepare(&model, w + h).unwrap();
            ws.condensed_system().residual(&u, &mut gp);
            ws.prepare(&model, w - h).unwrap();
            ws.condensed_system().residual(&u, &mut gm);
            let scale = ana.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let err = (0..n)
                .map(|i| ((gp[i] - gm[i]) / (2.0 * h) - ana[i]).abs())
                .fold(0.0f64, f64::max);
            // Central difference, h = 1e-6 ω: the receptance varies on the damping
            // bandwidth (~10 rad/s), truncation ~ (h/10)² ~ 1e-8, rounding ~ 1e-9 of the
            // scale (g is smooth in ω at fixed u); 1e-6 leaves margin.
            assert!(err <= 1e-6 * scale, "ω = {w}: err {err:e}, scale {scale:e}");
        }
    }
}
