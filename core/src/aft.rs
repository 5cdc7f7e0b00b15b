//! Alternating frequency–time (AFT) evaluation of the rub force on the
//! N × N hyper-time torus (paper Appendix C, Eq. C3–C6).
//!
//! The torus is processed row by row (fixed τ1 = 2π n1/N), so no N² buffer
//! exists: for each row the HP displacement is synthesised from the
//! coefficients (a column pass over k1, then a [`RowTransform`] over k2),
//! the rub force and its 2×2 derivative are evaluated pointwise, and their
//! row spectra are accumulated into
//!
//! * the force coefficients (harmonics of the set), and
//! * the Jacobian kernel D̂_m = N⁻² Σ ∂F/∂U e^{−i m·τ} on the half diamond
//!   |m1| + |m2| ≤ 2 Nh, from which every Jacobian entry follows as
//!   D̂_{k−j} ± D̂_{k+j} — the analytic Jacobian of the *discrete* AFT
//!   residual, at O(N² · Nh) cost instead of O(N² · NX²).
//!
//! Rows with no grid point in contact contribute nothing and are skipped
//! after the synthesis.

use crate::dft::{fill_twiddles, RowTransform};
use crate::layout::{
    cond_index, cos_coef, diamond_get, half_diamond_index, sin_coef, twiddle_index, Buf, Dims,
    Zeroed, CONST_COEF, NCOND,
};
use crate::model::RotorModel;
use crate::scalar::{cadd, cmul, conj, Cplx, Scalar};
use core::marker::PhantomData;

/// Rub contact constants in the AFT scalar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact<S> {
    /// Contact stiffness K_c [N/m].
    pub kc: S,
    /// Clearance δ \[m\].
    pub delta: S,
    /// Friction coefficient μ.
    pub mu: S,
}

impl<S: Scalar> Contact<S> {
    /// From a validated model.
    pub fn from_model(model: &RotorModel) -> Self {
        let p = model.params();
        Contact {
            kc: S::from_f64(p.kc),
            delta: S::from_f64(p.delta),
            mu: S::from_f64(p.mu),
        }
    }

    /// Rub force (F_x, F_y) at deflection (x, y) and, if `jac`, its
    /// derivative [[∂Fx/∂x, ∂Fx/∂y], [∂Fy/∂x, ∂Fy/∂y]]. Zero for r ≤ δ.
    #[inline]
    pub fn force(&self, x: S, y: S) -> Option<([S; 2], [S; 4])> {
        crate::rub::force(self.kc, self.delta, self.mu, x, y)
    }
}

/// AFT state and scratch for harmonic order `D`, grid N × N and row
/// transform `E`. Build with the `const fn` [`Aft::new`], then
/// [`Aft::set_contact`].
pub struct Aft<E: RowTransform<N>, D: Dims, const N: usize> {
    tw: [Cplx<E::Scalar>; N],
    contact: Contact<E::Scalar>,
    rows: [[E::Scalar; N]; 8],
    vx: D::Bins<Cplx<E::Scalar>>,
    vy: D::Bins<Cplx<E::Scalar>>,
    bins: [D::Bins<Cplx<E::Scalar>>; 4],
    force_acc: [D::PerHarmonic<Cplx<E::Scalar>>; NCOND],
    kernel: [D::Diamond<Cplx<E::Scalar>>; 4],
    contact_points: u32,
    _p: PhantomData<(E, D)>,
}

impl<E: RowTransform<N>, D: Dims, const N: usize> Default for Aft<E, D, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<E: RowTransform<N>, D: Dims, const N: usize> Aft<E, D, N> {
    const CHECK: () = {
        assert!(N.is_power_of_two(), "AFT grid N must be a power of two");
        assert!(
            N > 4 * D::NH,
            "AFT grid N must exceed 4 Nh (unaliased 2 Nh kernel)"
        );
        assert!(N <= 4096, "AFT grid N above 4096 is not supported");
    };

    /// Zeroed state (usable in a `static`). Contact constants are zero, so
    /// the force is zero until [`Aft::set_contact`] is called.
    pub const fn new() -> Self {
        let () = Self::CHECK;
        let zc = <Cplx<E::Scalar> as Zeroed>::ZEROED;
        let zs = <E::Scalar as Zeroed>::ZEROED;
        let bins = <D::Bins<Cplx<E::Scalar>> as Buf<_>>::ZEROED;
        let per = <D::PerHarmonic<Cplx<E::Scalar>> as Buf<_>>::ZEROED;
        let diam = <D::Diamond<Cplx<E::Scalar>> as Buf<_>>::ZEROED;
        Aft {
            tw: [zc; N],
            contact: Contact {
                kc: zs,
                delta: zs,
                mu: zs,
            },
            rows: [[zs; N]; 8],
            vx: <D::Bins<Cplx<E::Scalar>> as Buf<_>>::ZEROED,
            vy: <D::Bins<Cplx<E::Scalar>> as Buf<_>>::ZEROED,
            bins: [
                bins,
                <D::Bins<Cplx<E::Scalar>> as Buf<_>>::ZEROED,
                <D::Bins<Cplx<E::Scalar>> as Buf<_>>::ZEROED,
                <D::Bins<Cplx<E::Scalar>> as Buf<_>>::ZEROED,
            ],
            force_acc: [per, <D::PerHarmonic<Cplx<E::Scalar>> as Buf<_>>::ZEROED],
            kernel: [
                diam,
                <D::Diamond<Cplx<E::Scalar>> as Buf<_>>::ZEROED,
                <D::Diamond<Cplx<E::Scalar>> as Buf<_>>::ZEROED,
                <D::Diamond<Cplx<E::Scalar>> as Buf<_>>::ZEROED,
            ],
            contact_points: 0,
            _p: PhantomData,
        }
    }

    /// Loads the contact constants of `model` and the twiddle table.
    pub fn set_contact(&mut self, model: &RotorModel) {
        self.contact = Contact::from_model(model);
        fill_twiddles(&mut self.tw);
    }

    /// The contact constants in use.
    pub fn contact(&self) -> Contact<E::Scalar> {
        self.contact
    }

    /// The Jacobian kernel D̂_m = N⁻² Σ ∂F/∂U e^{−i m·τ} of the last
    /// evaluation with `jacobian = true`: entry `2c + d` is the table of
    /// ∂F_c/∂u_d (c, d = 0 for x_h, 1 for y_h) on the half diamond of order
    /// 2 Nh (read it with [`diamond_get`]). Used for stability (Hill's method).
    pub fn kernel(&self) -> [&[Cplx<E::Scalar>]; 4] {
        [
            self.kernel[0].as_ref(),
            self.kernel[1].as_ref(),
            self.kernel[2].as_ref(),
            self.kernel[3].as_ref(),
        ]
    }

    /// Grid points in contact at the last evaluation (of N²).
    pub fn contact_points(&self) -> u32 {
        self.contact_points
    }

    /// Evaluates the rub-force coefficients F̂(u) for condensed coefficients
    /// `u` (layout `cond_index`, length NQ) into `f` (same layout). The
    /// generalised force on the rotor is −F. With `jacobian`, also builds
    /// the kernel used by [`Aft::add_jacobian`].
    pub fn evaluate(&mut self, u: &[E::Scalar], f: &mut [E::Scalar], jacobian: bool) {
        let nh = D::NH;
        let p = 2 * nh;
        let zc = Cplx::new(E::Scalar::ZERO, E::Scalar::ZERO);
        for acc in self.force_acc.iter_mut() {
            acc.as_mut().fill(zc);
        }
        if jacobian {
            for k in self.kernel.iter_mut() {
                k.as_mut().fill(zc);
            }
        }
        self.contact_points = 0;
        let contact = self.contact;
        let tw = &self.tw;
        let [rx, ry, rf0, rf1, rd0, rd1, rd2, rd3] = &mut self.rows;
        for n1 in 0..N {
            // Column pass: V_c(m) = Σ over harmonics with |k2| = m of
            // (a − i b) e^{i k1 τ1} (conjugated for k2 < 0); x = Re Σ V(m) e^{i m τ2}.
            let vx = &mut self.vx.as_mut()[..=nh];
            let vy = &mut self.vy.as_mut()[..=nh];
            vx.fill(zc);
            vy.fill(zc);
            vx[0].re = u[cond_index(CONST_COEF, 0)];
            vy[0].re = u[cond_index(CONST_COEF, 1)];
            for (j, h) in D::SET.iter().enumerate().skip(1) {
                let e = conj(tw[twiddle_index(h.k1 as i32, n1, N)]);
                let zx = cmul(
                    Cplx::new(
                        u[cond_index(cos_coef(j), 0)],
                        -u[cond_index(sin_coef(j), 0)],
                    ),
                    e,
                );
                let zy = cmul(
                    Cplx::new(
                        u[cond_index(cos_coef(j), 1)],
                        -u[cond_index(sin_coef(j), 1)],
                    ),
                    e,
                );
                if h.k2 >= 0 {
                    cadd(&mut vx[h.k2 as usize], zx);
                    cadd(&mut vy[h.k2 as usize], zy);
                } else {
                    cadd(&mut vx[(-h.k2) as usize], conj(zx));
                    cadd(&mut vy[(-h.k2) as usize], conj(zy));
                }
            }
            E::inverse_real(tw, vx, rx);
            E::inverse_real(tw, vy, ry);
            // Pointwise force and derivative.
            let mut any = false;
            for n2 in 0..N {
                match contact.force(rx[n2], ry[n2]) {
                    Some((fv, dv)) => {
                        any = true;
                        self.contact_points += 1;
                        rf0[n2] = fv[0];
                        rf1[n2] = fv[1];
                        rd0[n2] = dv[0];
                        rd1[n2] = dv[1];
                        rd2[n2] = dv[2];
                        rd3[n2] = dv[3];
                    }
                    None => {
                        rf0[n2] = E::Scalar::ZERO;
                        rf1[n2] = E::Scalar::ZERO;
                        rd0[n2] = E::Scalar::ZERO;
                        rd1[n2] = E::Scalar::ZERO;
                        rd2[n2] = E::Scalar::ZERO;
                        rd3[n2] = E::Scalar::ZERO;
                    }
                }
            }
            if !any {
                continue;
            }
            // Row spectra of the force, projected on the harmonic set.
            let [b0, b1, b2, b3] = &mut self.bins;
            E::forward_many(tw, [&*rf0, &*rf1], [b0.as_mut(), b1.as_mut()], nh + 1);
            let (bx, by) = (b0.as_ref(), b1.as_ref());
            let [ax, ay] = &mut self.force_acc;
            for (j, h) in D::SET.iter().enumerate() {
                let t = tw[twiddle_index(h.k1 as i32, n1, N)];
                let (sx, sy) = if h.k2 >= 0 {
                    (bx[h.k2 as usize], by[h.k2 as usize])
                } else {
                    (conj(bx[(-h.k2) as usize]), conj(by[(-h.k2) as usize]))
                };
                cadd(&mut ax.as_mut()[j], cmul(t, sx));
                cadd(&mut ay.as_mut()[j], cmul(t, sy));
            }
            if jacobian {
                // Row spectra of the four kernel fields, m2 = 0..=2 Nh.
                E::forward_many(
                    tw,
                    [&*rd0, &*rd1, &*rd2, &*rd3],
                    [b0.as_mut(), b1.as_mut(), b2.as_mut(), b3.as_mut()],
                    p + 1,
                );
                let bs = [b0.as_ref(), b1.as_ref(), b2.as_ref(), b3.as_ref()];
                let [k0, k1, k2, k3] = &mut self.kernel;
                let (k0, k1) = (k0.as_mut(), k1.as_mut());
                let (k2, k3) = (k2.as_mut(), k3.as_mut());
                for m2 in 0..=p {
                    // One row of the half diamond: m1 = lo..=p − m2 is a
                    // contiguous run of the table; the twiddle index of m1 n1
                    // advances by n1 (mod N) per entry.
                    let lo = if m2 == 0 { 0 } else { -((p - m2) as i32) };
                    let cnt = ((p - m2) as i32 - lo + 1) as usize;
                    let start = half_diamond_index(p, lo, m2);
                    let end = start + cnt;
                    let b = [bs[0][m2], bs[1][m2], bs[2][m2], bs[3][m2]];
                    let rows = (&mut k0[start..end], &mut k1[start..end]);
                    let rows = (rows.0, rows.1, &mut k2[start..end], &mut k3[start..end]);
                    let mut ti = twiddle_index(lo, n1, N);
                    for i in 0..cnt {
                        let t = tw[ti];
                        ti = (ti + n1) & (N - 1);
                        cadd(&mut rows.0[i], cmul(t, b[0]));
                        cadd(&mut rows.1[i], cmul(t, b[1]));
                        cadd(&mut rows.2[i], cmul(t, b[2]));
                        cadd(&mut rows.3[i], cmul(t, b[3]));
                    }
                }
            }
        }
        // Normalise: F0 = S0/N², a_j = 2 Re S_j/N², b_j = −2 Im S_j/N².
        let inv = E::Scalar::ONE / E::Scalar::from_f64((N * N) as f64);
        let two = E::Scalar::from_f64(2.0) * inv;
        for c in 0..NCOND {
            let acc = self.force_acc[c].as_ref();
            f[cond_index(CONST_COEF, c)] = acc[0].re * inv;
            for j in 1..acc.len() {
                f[cond_index(cos_coef(j), c)] = acc[j].re * two;
                f[cond_index(sin_coef(j), c)] = -acc[j].im * two;
            }
        }
        if jacobian {
            for k in self.kernel.iter_mut() {
                for v in k.as_mut() {
                    v.re *= inv;
                    v.im *= inv;
                }
            }
        }
    }

    /// Adds ∂F̂/∂u (from the last `evaluate(.., true)`) into the row-major
    /// `n × n` matrix `jac`, with `index(coef, c)` mapping a coefficient of
    /// condensed DOF c to its row/column (so the same kernel fills the
    /// condensed and the full Jacobian).
    pub fn add_jacobian(
        &self,
        jac: &mut [E::Scalar],
        n: usize,
        index: impl Fn(usize, usize) -> usize,
    ) {
        if self.contact_points == 0 {
            return;
        }
        let p = 2 * D::NH;
        let half = E::Scalar::from_f64(0.5);
        for (jr, hk) in D::SET.iter().enumerate() {
            for (jc, hj) in D::SET.iter().enumerate() {
                let (dm1, dm2) = (hk.k1 as i32 - hj.k1 as i32, hk.k2 as i32 - hj.k2 as i32);
                let (dp1, dp2) = (hk.k1 as i32 + hj.k1 as i32, hk.k2 as i32 + hj.k2 as i32);
                for c in 0..NCOND {
                    for d in 0..NCOND {
                        let ker = self.kernel[2 * c + d].as_ref();
                        let dm = diamond_get(ker, p, dm1, dm2);
                        let dp = diamond_get(ker, p, dp1, dp2);
                        // 2⟨D cos θk cos θj⟩ etc. (see module docs); the
                        // constant row carries ⟨·⟩, i.e. half of the a-row form.
                        let aa = dm.re + dp.re;
                        let ab = dm.im - dp.im;
                        let ba = -dp.im - dm.im;
                        let bb = dm.re - dp.re;
                        let (ra, rb) = if jr == 0 {
                            (index(CONST_COEF, c), usize::MAX)
                        } else {
                            (index(cos_coef(jr), c), index(sin_coef(jr), c))
                        };
                        let scale = if jr == 0 { half } else { E::Scalar::ONE };
                        if jc == 0 {
                            let ca = index(CONST_COEF, d);
                            // ∂/∂a0: 2⟨D cos θk⟩ = 2 Re D̂_k = aa (dm = dp).
                            jac[ra * n + ca] += scale * aa;
                            if jr != 0 {
                                jac[rb * n + ca] += ba;
                            }
                        } else {
                            let ca = index(cos_coef(jc), d);
                            let cb = index(sin_coef(jc), d);
                            jac[ra * n + ca] += scale * aa;
                            jac[ra * n + cb] += scale * ab;
                            if jr != 0 {
                                jac[rb * n + ca] += ba;
                                jac[rb * n + cb] += bb;
                            }
                        }
                    }
                }
            }
        }
    }
}
