//! Acceptance test 9: the harmonic sets of every supported order Nh = 1..=7
//! (checked against a brute-force enumeration through the public API), and
//! `Workspace<SparseDft<f64>, Order<NH>, N>` solving a contact speed for
//! Nh = 1, 3, 7 (N = 8, 16, 32: powers of two > 4·Nh), with the residual and
//! the Jacobian of each order verified independently.

mod common;

use common::*;
use dualrub_core::dft::SparseDft;
use dualrub_core::layout::{coef_count, harmonic_index, Dims, Nh5, Order};
use dualrub_core::newton::NewtonSystem;
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Workspace};

/// Brute force (model.md §2): k ∈ Z², 0 < |k1|+|k2| ≤ Nh, k1 + λk2 > 0.
fn check_set<D: Dims>(lam: f64) {
    let nh = D::NH as i32;
    let mut count = 0;
    for k1 in -nh..=nh {
        for k2 in -nh..=nh {
            if (k1, k2) == (0, 0) || k1.abs() + k2.abs() > nh {
                continue;
            }
            let positive = k1 as f64 + lam * k2 as f64 > 0.0;
            let present = harmonic_index(D::SET, k1 as i8, k2 as i8).is_some();
            assert_eq!(present, positive, "Nh {nh}, k = ({k1}, {k2})");
            count += positive as usize;
        }
    }
    // Exactly half of the 2Nh(Nh+1) nonzero diamond points are positive.
    assert_eq!(count, (nh * (nh + 1)) as usize);
    assert_eq!(D::SET.len(), count + 1);
    assert_eq!((D::SET[0].k1, D::SET[0].k2), (0, 0), "constant term first");
    assert_eq!(D::NX, 1 + 2 * count);
    assert_eq!(D::NX, coef_count(D::NH));
    assert_eq!(D::NQ, 2 * D::NX);
    assert_eq!(D::NFULL, 8 * D::NX);
}

#[test]
fn harmonic_sets_for_every_order() {
    // The reference λ = 1.2 is inside every order's admissible interval.
    check_set::<Order<1>>(1.2);
    check_set::<Order<2>>(1.2);
    check_set::<Order<3>>(1.2);
    check_set::<Order<4>>(1.2);
    check_set::<Order<5>>(1.2);
    check_set::<Order<6>>(1.2);
    check_set::<Order<7>>(1.2);
    assert_eq!(
        Nh5::NX,
        61,
        "model.md: Nc = 30 harmonics, 488 unknowns for Nh = 5"
    );
    assert_eq!(Nh5::NFULL, 488);
}

/// Solve at `omega1` with order D and grid N; verify contact, the residual,
/// and the Jacobian against central differences; return r_h.
fn solve_order<D: Dims, const N: usize>(model: &RotorModel, omega1: f64) -> f64 {
    let delta = model.params().delta;
    let mut ws: Box<Workspace<SparseDft<f64>, D, N>> = Box::new(Workspace::new());
    let s = solve(
        model,
        &mut ws,
        omega1,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
    .unwrap_or_else(|e| panic!("Nh {}, N {N}: {e}", D::NH));
    let u = ws.condensed().to_vec();
    let n = u.len();
    assert_eq!(n, D::NQ);
    assert!(u.iter().all(|v| v.is_finite()));
    let (x, y) = split_cond(D::NX, &u);
    // Contact, counted independently on the AFT grid.
    let contact = contact_count(D::SET, &x, &y, N, delta);
    assert!(
        contact > 0 && s.r_h > delta,
        "Nh {}: no contact at {omega1}",
        D::NH
    );
    assert_eq!(contact as u32, s.contact_points);
    // The amplitude is the max of √(x²+y²) of these coefficients: 512² scan
    // (under-estimates by ≲ 1e-5) + zoom refinement reaches the maximum.
    let z = scan_max_zoom(D::SET, &x, &y, 512);
    assert!(
        (s.r_h - z.0).abs() <= 1e-10 * z.0,
        "Nh {}: r_h {} vs scan {}",
        D::NH,
        s.r_h,
        z.0
    );
    // Residual relative to the linear forcing ‖g(0)‖ (Newton stop 1e-11).
    let (mut g, mut g0) = (vec![0.0; n], vec![0.0; n]);
    let mut jac = vec![0.0; n * n];
    let mut sys = ws.condensed_system();
    sys.residual(&u, &mut g);
    sys.residual(&vec![0.0; n], &mut g0);
    let res = inf_norm(&g) / inf_norm(&g0);
    // The report describes the returned point: its ‖g‖∞ is the residual just
    // evaluated (same function, same input), and its last step passed the
    // documented stop test ‖ΔX‖∞ ≤ 1e-11 · max(‖X‖∞, 1e-6 m).
    assert!(
        (s.newton.residual_norm - inf_norm(&g)).abs() <= 1e-12 * inf_norm(&g0),
        "Nh {}: reported ‖g‖ {} vs {}",
        D::NH,
        s.newton.residual_norm,
        inf_norm(&g)
    );
    assert!(s.newton.step_norm <= 1e-11 * inf_norm(&u).max(1e-6) * (1.0 + 1e-12));
    assert!(res <= 1e-9, "Nh {}: residual {res:.3e}", D::NH);
    // Jacobian vs central differences (see jacobian.rs for the step choice).
    let gap = kink_gap(D::SET, &x, &y, N, delta);
    let h = 1e-9f64.min(gap / 4.0);
    let mut fd_err = f64::NAN;
    if h >= 1e-11 {
        sys.residual_jacobian(&u, &mut g, &mut jac);
        let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
        let mut up = u.clone();
        fd_err = 0.0;
        for c in 0..n {
            up[c] = u[c] + h;
            let a = up[c];
            sys.residual(&up, &mut gp);
            up[c] = u[c] - h;
            let b = up[c];
            sys.residual(&up, &mut gm);
            up[c] = u[c];
            let (mut cmax, mut cerr) = (0.0f64, 0.0f64);
            for i in 0..n {
                cmax = cmax.max(jac[i * n + c].abs());
                cerr = cerr.max(((gp[i] - gm[i]) / (a - b) - jac[i * n + c]).abs());
            }
            fd_err = fd_err.max(cerr / cmax);
        }
        // Same bound and reasoning as jacobian.rs (per-column relative).
        assert!(
            fd_err <= 1e-6,
            "Nh {}: Jacobian FD error {fd_err:.3e}",
            D::NH
        );
    }
    println!(
        "Nh {} (N {N}, {n} unknowns): r_h {:.9e} m, {} iterations, {contact}/{} in contact, \
         residual {res:.1e}·‖g(0)‖, Jacobian FD per-column error {fd_err:.1e}",
        D::NH,
        s.r_h,
        s.newton.iterations,
        N * N
    );
    s.r_h
}

#[test]
fn other_orders_solve_a_contact_speed() {
    let model = RotorModel::reference();
    // 1065 rad/s (LP critical, in contact for every order). At 1100 rad/s
    // Nh = 1 and 2 do not converge from the linear guess — their response
    // folds differently and the linear guess lies outside the basin of the
    // upper branch, which continuation from 1060 does reach (see report).
    let omega1 = 1065.0;
    let r1 = solve_order::<Order<1>, 8>(&model, omega1);
    let r3 = solve_order::<Order<3>, 16>(&model, omega1);
    let r5 = solve_order::<Nh5, 32>(&model, omega1);
    let r7 = solve_order::<Order<7>, 32>(&model, omega1);
    let rel = |a: f64| (a - r5).abs() / r5;
    println!(
        "r_h relative to Nh 5: Nh 1 {:.2e}, Nh 3 {:.2e}, Nh 7 {:.2e}",
        rel(r1),
        rel(r3),
        rel(r7)
    );
    // Same physical branch: the truncation changes the clipped peak by a few
    // per mille (non-smooth force, slow harmonic convergence); Nh = 1 keeps
    // only the two synchronous harmonics and is off by a few per cent.
    // Larger deviations would mean another branch or a wrong order.
    for (nh, r, bound) in [(1, r1, 1e-1), (3, r3, 2e-2), (7, r7, 2e-2)] {
        assert!(rel(r) < bound, "Nh {nh}: r_h {r} vs Nh 5 {r5}");
    }
}
