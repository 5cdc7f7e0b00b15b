//! Acceptance test 2: with no contact (δ = 1 m) the MHBM solution equals the
//! exact linear steady state — static sag K̃⁻¹Q_s plus the ω1-synchronous
//! LP-unbalance response plus the ω2-synchronous HP-unbalance response, each
//! computed here by one complex 8×8 nalgebra solve (common::linear_reference).
//! Also checks the assembled matrices against model.md §1 formulas.

mod common;

use common::*;
use dualrub_core::layout::{cond_index, cos_coef, harmonic_index, sin_coef, Dims, Nh5, NDOF};
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, RotorParams};

const SPEEDS: [f64; 7] = [50.0, 300.0, 700.0, 886.0, 1065.0, 1300.0, 1500.0];

fn no_contact_model() -> RotorModel {
    RotorModel::new(RotorParams {
        delta: 1.0,
        ..RotorParams::REFERENCE
    })
    .expect("valid parameters")
}

/// M, K, C, K_int, G1, G2 and Q_s written out from model.md §1 (Eq. A5–A8,
/// 12/13) and compared with the assembled model.
#[test]
fn model_matrices_match_model_md() {
    let p = RotorParams::REFERENCE;
    let model = RotorModel::new(p).unwrap();
    let lt = p.l2 + p.l3 + p.l4 + p.l5;
    let lh = p.l2 + p.l3 + p.l4;
    let lp = |b1: f64, b3: f64| {
        [
            [b1 + b3, 0.0, 0.0, b3 * lt - b1 * p.l1],
            [0.0, b1 + b3, b1 * p.l1 - b3 * lt, 0.0],
            [
                0.0,
                b1 * p.l1 - b3 * lt,
                b1 * p.l1 * p.l1 + b3 * lt * lt,
                0.0,
            ],
            [
                b3 * lt - b1 * p.l1,
                0.0,
                0.0,
                b1 * p.l1 * p.l1 + b3 * lt * lt,
            ],
        ]
    };
    let hp = |b2: f64| {
        [
            [b2, 0.0, 0.0, -b2 * p.l3],
            [0.0, b2, b2 * p.l3, 0.0],
            [0.0, b2 * p.l3, b2 * p.l3 * p.l3, 0.0],
            [-b2 * p.l3, 0.0, 0.0, b2 * p.l3 * p.l3],
        ]
    };
    let blk = |a: [[f64; 4]; 4], b: [[f64; 4]; 4]| {
        let mut m = [[0.0; 8]; 8];
        for i in 0..4 {
            for j in 0..4 {
                m[i][j] = a[i][j];
                m[4 + i][4 + j] = b[i][j];
            }
        }
        m
    };
    let k = blk(lp(p.k1, p.k3), hp(p.k2));
    let c = blk(lp(p.c1, p.c3), hp(p.c2));
    let v = [1.0, 0.0, 0.0, lh, -1.0, 0.0, 0.0, -p.l4];
    let w = [0.0, 1.0, -lh, 0.0, 0.0, -1.0, p.l4, 0.0];
    let mdiag = [p.ml, p.ml, p.jdl, p.jdl, p.mh, p.mh, p.jdh, p.jdh];
    // Sums of lengths like L2+L3+L4 differ by association order: allow a
    // few ulps of each matrix's scale.
    let close = |name: &str, a: f64, b: f64, scale: f64| {
        assert!((a - b).abs() <= 1e-14 * scale, "{name}: {a} vs {b}");
    };
    let kscale = 1e9;
    for i in 0..NDOF {
        for j in 0..NDOF {
            close("K", model.k[(i, j)], k[i][j], kscale);
            close("C", model.c[(i, j)], c[i][j], 1e4);
            close(
                "K_int",
                model.k_int[(i, j)],
                p.khl * (v[i] * v[j] + w[i] * w[j]),
                kscale,
            );
            close(
                "M",
                model.m[(i, j)],
                if i == j { mdiag[i] } else { 0.0 },
                100.0,
            );
            let g1 = match (i, j) {
                (2, 3) => p.jpl,
                (3, 2) => -p.jpl,
                _ => 0.0,
            };
            let g2 = match (i, j) {
                (6, 7) => p.jph,
                (7, 6) => -p.jph,
                _ => 0.0,
            };
            assert_eq!(model.g1[(i, j)], g1, "G1[{i},{j}]");
            assert_eq!(model.g2[(i, j)], g2, "G2[{i},{j}]");
        }
    }
    let gy = [0.0, -p.ml * p.g, 0.0, 0.0, 0.0, -p.mh * p.g, 0.0, 0.0];
    for d in 0..NDOF {
        assert_eq!(model.gravity[d], gy[d], "Q_s[{d}]");
    }
}

/// max|a − b| / max|b|.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    d / inf_norm(b)
}

#[test]
fn no_contact_mhbm_equals_exact_linear_steady_state() {
    let model = no_contact_model();
    let set = Nh5::SET;
    let nx = Nh5::NX;
    // The three forced harmonics must exist in the set.
    let j_lp = harmonic_index(set, 1, 0).expect("(1,0) in set");
    let j_hp = harmonic_index(set, 0, 1).expect("(0,1) in set");
    let opts = NewtonOptions::default_for::<f64>();
    let mut worst = [0.0f64; 4]; // HP cond, LP/tilts recovered, per-harmonic, amplitude
    for &omega1 in &SPEEDS {
        let lin = linear_reference(&model, omega1);
        let mut ws = ws64();
        // (a) from the linear guess, (b) from zero, (c) from a far guess:
        // (b), (c) make Newton actually solve the condensed system.
        for start in 0..3 {
            match start {
                0 => {
                    solve(&model, &mut ws, omega1, Guess::Linear, &opts).unwrap();
                }
                _ => {
                    ws.prepare(&model, omega1).unwrap();
                    let fill = if start == 1 { 0.0 } else { 1e-3 };
                    for (i, v) in ws.condensed_mut().iter_mut().enumerate() {
                        *v = fill * (1.0 + (i % 7) as f64);
                    }
                    let rep = ws.newton(&opts).unwrap();
                    assert!(rep.iterations >= 1);
                }
            }
            // Condensed HP coefficients (x_h, y_h).
            let (xh, yh) = split_cond(nx, ws.condensed());
            let (rx, ry) = (lin.coefs(set, XH), lin.coefs(set, YH));
            let e_hp = rel_err(&xh, &rx).max(rel_err(&yh, &ry));
            // Exact linear solution vs MHBM: both are ε·cond(Z) accurate;
            // cond(Z) ≲ 1e4 here, so 1e-10 leaves two orders of margin.
            assert!(
                e_hp <= 1e-10,
                "ω1 {omega1} start {start}: HP coefficients rel err {e_hp:.3e}"
            );
            worst[0] = worst[0].max(e_hp);
            // Each forced harmonic relative to its own magnitude (the LP
            // harmonic on the HP rotor is much smaller than the sag at low ω1).
            for (j, z) in [
                (j_lp, (lin.lp[XH], lin.lp[YH])),
                (j_hp, (lin.hp[XH], lin.hp[YH])),
            ] {
                let u = ws.condensed();
                let dx = (u[cond_index(cos_coef(j), 0)] - z.0.re)
                    .hypot(u[cond_index(sin_coef(j), 0)] + z.0.im);
                let dy = (u[cond_index(cos_coef(j), 1)] - z.1.re)
                    .hypot(u[cond_index(sin_coef(j), 1)] + z.1.im);
                let e = dx.max(dy) / z.0.norm().max(z.1.norm());
                // Same ε·cond argument per harmonic.
                assert!(e <= 1e-10, "ω1 {omega1}: harmonic {j} rel err {e:.3e}");
                worst[2] = worst[2].max(e);
            }
            // Recovered coefficients of every DOF (LP translations and tilts too).
            let mut c = vec![0.0; nx];
            for dof in 0..NDOF {
                ws.recover_dof(dof, &mut c);
                let e = rel_err(&c, &lin.coefs(set, dof));
                // Same bound as above.
                assert!(
                    e <= 1e-10,
                    "ω1 {omega1} start {start}: DOF {dof} rel err {e:.3e}"
                );
                worst[1] = worst[1].max(e);
            }
        }
        // Amplitudes vs the max over the torus of the exact linear solution:
        // 1024² brute-force scan, then zoomed brute-force scans around the
        // best point (converges to the maximum to rounding level).
        let (pl, ph) = ws.amplitudes(64);
        for (name, got, dx, dy) in [("r_l", pl, XL, YL), ("r_h", ph, XH, YH)] {
            let (x, y) = (lin.coefs(set, dx), lin.coefs(set, dy));
            let coarse = scan_max(set, &x, &y, 1024);
            let fine = scan_max_zoom(set, &x, &y, 1024);
            let e = (got.radius - fine.0).abs() / fine.0;
            println!(
                "ω1 {omega1:6}: {name} = {:.12e} m, scan+zoom {:.12e}, rel diff {e:.1e} (plain 1024² scan {:.1e} low)",
                got.radius,
                fine.0,
                (fine.0 - coarse.0) / fine.0
            );
            // Both are converged local maxima of the same smooth function
            // (quadratic convergence of the refinement, zoom to 8⁻¹⁴ of a
            // cell): 1e-10 relative covers rounding of the sums.
            assert!(
                e <= 1e-10,
                "ω1 {omega1}: {name} {} vs {}",
                got.radius,
                fine.0
            );
            // The reported peak location must reproduce the reported radius.
            let at = radius(set, &x, &y, got.tau1, got.tau2);
            assert!(
                (at - got.radius).abs() <= 1e-12 * at,
                "{name}: radius at reported τ"
            );
            // Triangle inequality: |sag| + max orbit radii bounds r from above.
            let ub = lin.sag[dx].hypot(lin.sag[dy])
                + lin.lp[dx].norm().hypot(lin.lp[dy].norm())
                + lin.hp[dx].norm().hypot(lin.hp[dy].norm());
            assert!(
                got.radius <= ub * (1.0 + 1e-12),
                "{name} above the triangle bound"
            );
            worst[3] = worst[3].max(e);
        }
    }
    println!(
        "worst: HP coefs {:.2e}, all DOFs {:.2e}, per harmonic {:.2e}, amplitudes {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
}

/// With δ = 1 m no grid point is in contact at any tested speed: the
/// response must stay well inside the clearance (sanity of the premise).
#[test]
fn no_contact_premise_holds() {
    let model = no_contact_model();
    let mut ws = ws64();
    for &omega1 in &SPEEDS {
        let s = solve(
            &model,
            &mut ws,
            omega1,
            Guess::Linear,
            &NewtonOptions::default_for::<f64>(),
        )
        .unwrap();
        assert_eq!(s.contact_points, 0, "ω1 {omega1}");
        // Largest linear response near the criticals is ~1e-3 m ≪ δ = 1 m.
        assert!(s.r_h < 1e-2, "ω1 {omega1}: r_h {}", s.r_h);
    }
}
