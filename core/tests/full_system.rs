//! Acceptance test 3: the condensed (122-unknown) solution, expanded to the
//! full X (488 unknowns) with `recover_dof`, satisfies the full harmonic
//! balance residual g = H X + F̂(X) − H_e (model.md Eq. 20), both as
//! evaluated by `FullSystem::residual` and by an independent residual written
//! here from model.md (own H blocks Eq. B7, own forcing, own AFT projection
//! of the rub force Eq. 1/2 on the 32 × 32 torus, Eq. C3–C6).

mod common;

use common::*;
use dualrub_core::layout::{cos_coef, full_index, sin_coef, Dims, Harmonic, Nh5, CONST_COEF, NDOF};
use dualrub_core::newton::NewtonSystem;
use dualrub_core::RotorModel;
use std::f64::consts::PI;

/// The full residual split into its parts, computed independently.
struct Parts {
    hx: Vec<f64>,
    fnl: Vec<f64>,
    he: Vec<f64>,
}

impl Parts {
    fn residual(&self) -> Vec<f64> {
        (0..self.hx.len())
            .map(|i| self.hx[i] + self.fnl[i] - self.he[i])
            .collect()
    }
}

/// Independent full residual of model.md §2 at LP speed `omega1`, AFT grid n.
fn independent_parts(model: &RotorModel, omega1: f64, x: &[f64], n: usize) -> Parts {
    let p = *model.params();
    let set: &[Harmonic] = Nh5::SET;
    let nfull = Nh5::NFULL;
    let kt = model.k_total();
    let ct = model.c_total(omega1);
    let (mut hx, mut fnl, mut he) = (vec![0.0; nfull], vec![0.0; nfull], vec![0.0; nfull]);
    // H X: K̃ a0 for the constant, Λ_k = [[K̃−Ω²M, ΩC̃], [−ΩC̃, K̃−Ω²M]] (Eq. B7,
    // which follows from M Ü + C̃ U̇ + K̃ U with U = a cos Ωt + b sin Ωt).
    for (j, h) in set.iter().enumerate() {
        let w = freq(*h, omega1, p.lam);
        for r in 0..NDOF {
            if j == 0 {
                hx[full_index(CONST_COEF, r)] = (0..NDOF)
                    .map(|d| kt[(r, d)] * x[full_index(CONST_COEF, d)])
                    .sum();
                continue;
            }
            let (ia, ib) = (cos_coef(j), sin_coef(j));
            let (mut ga, mut gb) = (0.0, 0.0);
            for d in 0..NDOF {
                let a = kt[(r, d)] - w * w * model.m[(r, d)];
                let b = w * ct[(r, d)];
                let (xa, xb) = (x[full_index(ia, d)], x[full_index(ib, d)]);
                ga += a * xa + b * xb;
                gb += -b * xa + a * xb;
            }
            hx[full_index(ia, r)] = ga;
            hx[full_index(ib, r)] = gb;
        }
    }
    // H_e: gravity on the constant; unbalance m e ω² (cos, sin) on x, y.
    he[full_index(CONST_COEF, YL)] = -p.ml * p.g;
    he[full_index(CONST_COEF, YH)] = -p.mh * p.g;
    let w2 = p.lam * omega1;
    for (j, h) in set.iter().enumerate().skip(1) {
        match (h.k1, h.k2) {
            (1, 0) => {
                let f = p.ml * p.e1 * omega1 * omega1;
                he[full_index(cos_coef(j), XL)] = f;
                he[full_index(sin_coef(j), YL)] = f;
            }
            (0, 1) => {
                let f = p.mh * p.e2 * w2 * w2;
                he[full_index(cos_coef(j), XH)] = f;
                he[full_index(sin_coef(j), YH)] = f;
            }
            _ => {}
        }
    }
    // F̂: κ/N² Σ F cos θ, κ/N² Σ F sin θ of the casing force
    // F = K_c (1 − δ/r) (x − μy, μx + y) for r > δ (the rotor feels −F).
    let nx = Nh5::NX;
    let xh: Vec<f64> = (0..nx).map(|c| x[full_index(c, XH)]).collect();
    let yh: Vec<f64> = (0..nx).map(|c| x[full_index(c, YH)]).collect();
    let inv = 1.0 / (n * n) as f64;
    for n1 in 0..n {
        for n2 in 0..n {
            let (t1, t2) = (
                2.0 * PI * n1 as f64 / n as f64,
                2.0 * PI * n2 as f64 / n as f64,
            );
            let (ux, uy) = (eval_dof(set, &xh, t1, t2), eval_dof(set, &yh, t1, t2));
            let r = ux.hypot(uy);
            if r <= p.delta {
                continue;
            }
            let s = p.kc * (1.0 - p.delta / r);
            let (fx, fy) = (s * (ux - p.mu * uy), s * (p.mu * ux + uy));
            for (j, h) in set.iter().enumerate() {
                let th = h.k1 as f64 * t1 + h.k2 as f64 * t2;
                if j == 0 {
                    fnl[full_index(CONST_COEF, XH)] += inv * fx;
                    fnl[full_index(CONST_COEF, YH)] += inv * fy;
                } else {
                    let (c, sn) = (th.cos(), th.sin());
                    fnl[full_index(cos_coef(j), XH)] += 2.0 * inv * fx * c;
                    fnl[full_index(sin_coef(j), XH)] += 2.0 * inv * fx * sn;
                    fnl[full_index(cos_coef(j), YH)] += 2.0 * inv * fy * c;
                    fnl[full_index(sin_coef(j), YH)] += 2.0 * inv * fy * sn;
                }
            }
        }
    }
    Parts { hx, fnl, he }
}

#[test]
fn condensed_solution_satisfies_full_residual() {
    let model = RotorModel::reference();
    let nq = Nh5::NQ;
    for omega1 in [880.0, 1065.0, 1100.0] {
        let mut ws = ws64();
        let sol = solve64(&model, &mut ws, omega1);
        assert!(
            sol.contact_points > 0,
            "ω1 {omega1} must be a contact speed"
        );
        let x = full_x(&mut ws);
        let mut g = vec![0.0; Nh5::NFULL];
        {
            let (mut us, mut fs) = (vec![0.0; nq], vec![0.0; nq]);
            let mut sys = ws.full_system(&model, &mut us, &mut fs);
            sys.residual(&x, &mut g);
        }
        let parts = independent_parts(&model, omega1, &x, 32);
        let g_ind = parts.residual();
        let (he, hx, fnl) = (
            inf_norm(&parts.he),
            inf_norm(&parts.hx),
            inf_norm(&parts.fnl),
        );
        let (r_core, r_ind) = (inf_norm(&g), inf_norm(&g_ind));
        println!(
            "ω1 {omega1}: ‖H_e‖ {he:.3e} N, ‖HX‖ {hx:.3e} N, ‖F̂‖ {fnl:.3e} N; \
             ‖g_core‖ {r_core:.2e} N = {:.2e}·‖H_e‖ = {:.2e}·‖HX‖; ‖g_indep‖ {r_ind:.2e} N = {:.2e}·‖H_e‖",
            r_core / he,
            r_core / hx,
            r_ind / he
        );
        // Scale: ‖H_e‖∞, the external force (gravity + unbalance); ‖HX‖∞ and
        // ‖F̂‖∞ are of the same order since they balance it. What limits g is
        // rounding of the rows of HX, sums of terms up to Σ|H||X| ~ 6e8 N/m ·
        // 3e-4 m ~ 2e5 N, i.e. ~1e-11 N ~ 1e-14‖H_e‖, plus the Newton stop
        // ‖ΔX‖ ≤ 1e-11‖X‖ (g ≲ ‖J‖·1e-11‖X‖ ~ 2e-6 N ~ 1e-9‖H_e‖ at worst,
        // quadratic convergence makes it far smaller): 1e-9 is the bound.
        assert!(
            r_core <= 1e-9 * he,
            "ω1 {omega1}: core full residual {:.3e}·‖H_e‖",
            r_core / he
        );
        assert!(
            r_ind <= 1e-9 * he,
            "ω1 {omega1}: independent full residual {:.3e}·‖H_e‖",
            r_ind / he
        );
        // The rub force must matter at these speeds (else the test is linear only).
        assert!(fnl > 1e-3 * he, "ω1 {omega1}: rub force negligible");
    }
}

/// `FullSystem::residual` equals the independent residual at arbitrary
/// (non-solution) contact states, so the check above tests the same g.
#[test]
fn full_residual_matches_independent_formula_off_solution() {
    let model = RotorModel::reference();
    let nq = Nh5::NQ;
    for omega1 in [880.0, 1100.0] {
        let mut ws = ws64();
        solve64(&model, &mut ws, omega1);
        let x0 = full_x(&mut ws);
        // Deterministic, non-symmetric perturbation of every unknown (2 %).
        let s = inf_norm(&x0);
        let x: Vec<f64> = x0
            .iter()
            .enumerate()
            .map(|(i, v)| v * 1.03 + 0.02 * s * ((i as f64 * 0.7368).sin()))
            .collect();
        let mut g = vec![0.0; Nh5::NFULL];
        {
            let (mut us, mut fs) = (vec![0.0; nq], vec![0.0; nq]);
            let mut sys = ws.full_system(&model, &mut us, &mut fs);
            sys.residual(&x, &mut g);
        }
        let parts = independent_parts(&model, omega1, &x, 32);
        let gi = parts.residual();
        let diff = g
            .iter()
            .zip(&gi)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let scale = inf_norm(&parts.hx).max(inf_norm(&parts.fnl));
        println!(
            "ω1 {omega1}: off-solution ‖g_core − g_indep‖ = {:.2e}·max(‖HX‖, ‖F̂‖); ‖g‖ = {:.2e}",
            diff / scale,
            inf_norm(&gi)
        );
        // Same sums in a different order (FFT-like row DFT vs direct trig):
        // rounding ~1e-15 of the summed magnitudes; 1e-12 leaves margin.
        assert!(diff <= 1e-12 * scale, "ω1 {omega1}: {:.3e}", diff / scale);
        // Not a solution: the comparison is not of two zeros.
        assert!(inf_norm(&gi) > 1e-3 * scale);
    }
}

/// Newton on the full 488-unknown system (its own Jacobian, no
/// condensation), started from the exact linear solution of model.md,
/// converges to the condensed solution expanded with `recover_dof`.
#[test]
fn full_newton_converges_to_the_condensed_solution() {
    use dualrub_core::newton::{self, NewtonBuffers};
    let model = RotorModel::reference();
    let (nq, nf) = (Nh5::NQ, Nh5::NFULL);
    for omega1 in [1065.0, 1100.0] {
        let mut ws = ws64();
        solve64(&model, &mut ws, omega1);
        let x_cond = full_x(&mut ws);
        // Exact linear steady state (independent nalgebra solve) as the guess.
        let lin = linear_reference(&model, omega1);
        let mut x = vec![0.0; nf];
        for dof in 0..NDOF {
            for (coef, v) in lin.coefs(Nh5::SET, dof).into_iter().enumerate() {
                x[full_index(coef, dof)] = v;
            }
        }
        let (mut g, mut dx, mut trial) = (vec![0.0; nf], vec![0.0; nf], vec![0.0; nf]);
        let mut jac = vec![0.0; nf * nf];
        let mut piv = vec![0usize; nf];
        let (mut us, mut fs) = (vec![0.0; nq], vec![0.0; nq]);
        let rep = {
            let mut sys = ws.full_system(&model, &mut us, &mut fs);
            let buf = NewtonBuffers {
                g: &mut g,
                dx: &mut dx,
                trial: &mut trial,
                jac: &mut jac,
                piv: &mut piv,
            };
            newton::solve(
                &mut sys,
                &mut x,
                buf,
                &dualrub_core::NewtonOptions::default_for::<f64>(),
            )
            .unwrap_or_else(|e| panic!("full Newton at {omega1}: {e}"))
        };
        // Compare per DOF, relative to that DOF's largest coefficient (tilts
        // are in rad, translations in m).
        let mut worst = 0.0f64;
        for dof in 0..NDOF {
            let (mut d, mut s) = (0.0f64, 0.0f64);
            for coef in 0..Nh5::NX {
                let i = full_index(coef, dof);
                d = d.max((x[i] - x_cond[i]).abs());
                s = s.max(x_cond[i].abs());
            }
            worst = worst.max(d / s);
        }
        println!(
            "ω1 {omega1}: full Newton {} iterations, ‖g‖ {:.1e} N; max per-DOF rel diff to condensed {worst:.2e}",
            rep.iterations, rep.residual_norm
        );
        // Both converge to ‖ΔX‖ ≤ 1e-11‖X‖ on the same root (the condensation
        // is exact): the difference is set by the two stopping tests.
        assert!(worst <= 1e-9, "ω1 {omega1}: full vs condensed {worst:.3e}");
    }
}
