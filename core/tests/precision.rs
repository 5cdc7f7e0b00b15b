//! Acceptance tests 4–6: precision of the solution paths.
//!
//! * f32 / microfft path (`Workspace32`) vs the f64 / exact-DFT path;
//! * AFT grid N = 32 → 64 (→ 128) at contact speeds;
//! * amplitude search grid 32 and 64 (with refinement) vs a 1024² brute-force
//!   scan of √(x² + y²) built here from the recovered coefficients.

mod common;

use common::*;
use dualrub_core::dft::{MicroFft, SparseDft};
use dualrub_core::layout::{Dims, Nh5};
use dualrub_core::newton::NewtonSystem;
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Workspace, Workspace32};

#[test]
fn f32_microfft_path_matches_f64_path() {
    let model = RotorModel::reference();
    let delta = model.params().delta;
    let mut contact_speeds = 0;
    for omega1 in [500.0, 1000.0, 1065.0] {
        let mut ws = ws64();
        let s64 = solve64(&model, &mut ws, omega1);
        let mut ws32 = Box::new(Workspace32::new());
        let s32 = solve(
            &model,
            &mut ws32,
            omega1,
            Guess::Linear,
            &NewtonOptions::default_for::<f32>(),
        )
        .unwrap_or_else(|e| panic!("f32 solve at {omega1}: {e}"));
        let d_rh = (s32.r_h - s64.r_h).abs() / s64.r_h;
        let d_rl = (s32.r_l - s64.r_l).abs() / s64.r_l;
        // Same solution in f64 arithmetic: evaluate the f64 condensed residual
        // at the f32 coefficients, relative to ‖g(0)‖ = ‖D u_lin‖ (the linear
        // forcing of the condensed system).
        let u32: Vec<f64> = ws32.condensed().iter().map(|&v| v as f64).collect();
        let n = u32.len();
        let (mut g, mut g0) = (vec![0.0; n], vec![0.0; n]);
        {
            let mut sys = ws.condensed_system();
            sys.residual(&u32, &mut g);
            sys.residual(&vec![0.0; n], &mut g0);
        }
        let res = inf_norm(&g) / inf_norm(&g0);
        println!(
            "ω1 {omega1}: r_h f64 {:.9e}, f32 {:.9e}, rel diff {d_rh:.2e}; r_l rel diff {d_rl:.2e}; \
             contact {}/{}; f64 residual at f32 solution {res:.2e}·‖g(0)‖",
            s64.r_h, s32.r_h, s64.contact_points, s32.contact_points
        );
        // f32 carries ~7 digits; its Newton stops at ‖ΔX‖ ≤ 2e-5‖X‖ and the
        // rub force is evaluated in f32: 1e-3 (the bound) is loose.
        assert!(d_rh <= 1e-3, "ω1 {omega1}: r_h f32 vs f64 {d_rh:.3e}");
        assert!(d_rl <= 1e-3, "ω1 {omega1}: r_l f32 vs f64 {d_rl:.3e}");
        // f32 rounding of coefficients (6e-8) times the condensed stiffness
        // gives ~1e-6 of the forcing; the Newton stop 2e-5 relative bounds it
        // at ~1e-4 (|D| ‖u‖ ≈ ‖g(0)‖ up to the resonance amplification).
        assert!(res <= 1e-3, "ω1 {omega1}: f32 solution residual {res:.3e}");
        if s64.r_h > delta {
            assert!(s32.contact_points > 0);
            contact_speeds += 1;
        }
    }
    // The issue requires one contact speed among the three.
    assert!(contact_speeds >= 1);
}

/// The microfft path at another FFT size (N = 64) against f64 at N = 64.
#[test]
fn f32_microfft_path_matches_f64_path_at_n64() {
    let model = RotorModel::reference();
    let omega1 = 1065.0;
    let mut w32: Box<Workspace<MicroFft, Nh5, 64>> = Box::new(Workspace::new());
    let s32 = solve(
        &model,
        &mut w32,
        omega1,
        Guess::Linear,
        &NewtonOptions::default_for::<f32>(),
    )
    .unwrap();
    let (r64, c64) = r_h_with_grid::<64>(&model, omega1);
    let d = (s32.r_h - r64).abs() / r64;
    println!(
        "ω1 {omega1}, N 64: r_h f32 {:.9e}, f64 {r64:.9e}, rel diff {d:.2e}",
        s32.r_h
    );
    assert!(c64 > 0 && s32.contact_points > 0);
    // Same bound and reasoning as at N = 32.
    assert!(d <= 1e-3, "N 64: f32 vs f64 {d:.3e}");
}

/// r_h with AFT grid N at `omega1`.
fn r_h_with_grid<const N: usize>(model: &RotorModel, omega1: f64) -> (f64, u32) {
    let mut ws: Box<Workspace<SparseDft<f64>, Nh5, N>> = Box::new(Workspace::new());
    let s = solve(
        model,
        &mut ws,
        omega1,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
    .unwrap_or_else(|e| panic!("N = {N}, ω1 {omega1}: {e}"));
    (s.r_h, s.contact_points)
}

#[test]
fn doubling_aft_grid_changes_r_h_little() {
    let model = RotorModel::reference();
    for omega1 in [1065.0, 1100.0] {
        let (r32, c32) = r_h_with_grid::<32>(&model, omega1);
        let (r64, c64) = r_h_with_grid::<64>(&model, omega1);
        let (r128, c128) = r_h_with_grid::<128>(&model, omega1);
        let d = (r64 - r32).abs() / r64;
        let d2 = (r128 - r64).abs() / r128;
        println!(
            "ω1 {omega1}: r_h N=32 {r32:.9e} ({c32}/1024 in contact), N=64 {r64:.9e} ({c64}/4096), \
             N=128 {r128:.9e} ({c128}/16384): |Δ| 32→64 = {d:.2e}, 64→128 = {d2:.2e}"
        );
        assert!(c32 > 0 && c64 > 0, "ω1 {omega1} must be in contact");
        // Acceptance bound of the issue: N = 32 resolves the contact arc.
        assert!(d < 1e-3, "ω1 {omega1}: N 32→64 changes r_h by {d:.3e}");
        assert!(d2 < 1e-3, "ω1 {omega1}: N 64→128 changes r_h by {d2:.3e}");
    }
}

#[test]
fn amplitude_grid_matches_fine_brute_force_scan() {
    let model = RotorModel::reference();
    let set = Nh5::SET;
    let nx = Nh5::NX;
    let mut worst = 0.0f64;
    let mut worst_zoom = 0.0f64;
    for omega1 in [500.0, 880.0, 1065.0, 1100.0] {
        let mut ws = ws64();
        solve64(&model, &mut ws, omega1);
        let mut c = [vec![0.0; nx], vec![0.0; nx], vec![0.0; nx], vec![0.0; nx]];
        for (k, dof) in [XL, YL, XH, YH].into_iter().enumerate() {
            ws.recover_dof(dof, &mut c[k]);
        }
        let refs = [
            ("r_l", scan_max(set, &c[0], &c[1], 1024), &c[0], &c[1]),
            ("r_h", scan_max(set, &c[2], &c[3], 1024), &c[2], &c[3]),
        ];
        // The 1024² scan refined by zoomed brute-force scans (8⁻¹⁴ of a cell).
        let zoom = [
            scan_max_zoom(set, &c[0], &c[1], 1024),
            scan_max_zoom(set, &c[2], &c[3], 1024),
        ];
        for grid in [32usize, 64] {
            let (pl, ph) = ws.amplitudes(grid);
            for (((name, fine, x, y), got), z) in refs.iter().zip([pl, ph]).zip(zoom) {
                let plain = scan_max(set, x, y, grid); // unrefined grid scan
                let rel = (got.radius - fine.0).abs() / fine.0;
                worst = worst.max(rel);
                println!(
                    "ω1 {omega1}, grid {grid}: {name} = {:.12e}, 1024² scan {:.12e} (rel {rel:.1e}), \
                     plain {grid}² scan {:.1e} lower",
                    got.radius,
                    fine.0,
                    (got.radius - plain.0) / got.radius
                );
                // Agreement with the fine scan (issue bound); the 1024² scan
                // itself under-estimates by ≲ (Δτ)²·|r''|/8r ~ 1e-6.
                assert!(rel <= 1e-6, "ω1 {omega1} grid {grid}: {name} rel {rel:.3e}");
                // Refinement is never worse than the fine scan nor than its own
                // grid scan (1e-13: rounding of two different summations).
                assert!(
                    got.radius >= fine.0 * (1.0 - 1e-13),
                    "{name}: below the 1024² scan"
                );
                assert!(
                    got.radius >= plain.0 * (1.0 - 1e-13),
                    "{name}: below its grid scan"
                );
                // Both converge to the same maximum: the refinement is
                // quadratically convergent, the zoom reaches 8⁻¹⁴ of a cell;
                // 1e-10 covers rounding of the different summations.
                let rz = (got.radius - z.0).abs() / z.0;
                worst_zoom = worst_zoom.max(rz);
                assert!(
                    rz <= 1e-10,
                    "ω1 {omega1} grid {grid}: {name} vs zoomed scan {rz:.3e}"
                );
                // …and it is a genuine value of r at the reported (τ1, τ2).
                let at = radius(set, x, y, got.tau1, got.tau2);
                assert!(
                    (at - got.radius).abs() <= 1e-12 * at,
                    "{name}: r at reported τ"
                );
            }
        }
    }
    println!("worst amplitude vs 1024² scan: {worst:.2e}, vs zoomed scan: {worst_zoom:.2e}");
}
