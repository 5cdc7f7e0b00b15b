//! The amplitude (Eq. 26) is the exact torus maximum also when it is
//! degenerate: with `e2 = 0` nothing depends on τ2 (a ridge along τ2), with
//! `e1 = 0` nothing depends on τ1. Reference: a dense 1024² brute-force scan
//! of √(x² + y²) from the recovered coefficients, refined by a 1-D zoomed
//! brute-force scan across the ridge (both written here, not in the core).

mod common;

use common::*;
use dualrub_core::layout::{Dims, Harmonic, Nh5};
use dualrub_core::RotorModel;
use std::f64::consts::PI;

fn variant(e1: f64, e2: f64, delta: f64) -> RotorModel {
    let mut p = *RotorModel::reference().params();
    p.e1 = e1;
    p.e2 = e2;
    p.delta = delta;
    RotorModel::new(p).expect("valid variant")
}

/// 1-D zoomed scan of r along τ1 (`along_t1`) or τ2 through `start`:
/// 33-point windows shrinking 8× per level, 16 levels (8⁻¹⁶ of a cell).
fn zoom_1d(
    set: &[Harmonic],
    x: &[f64],
    y: &[f64],
    start: (f64, f64, f64),
    cell: f64,
    along_t1: bool,
) -> f64 {
    let (mut best, mut t1, mut t2) = start;
    let mut width = 4.0 * cell;
    for _ in 0..16 {
        let (c1, c2) = (t1, t2);
        for k in 0..=32 {
            let d = -0.5 * width + width * k as f64 / 32.0;
            let (a, b) = if along_t1 { (c1 + d, c2) } else { (c1, c2 + d) };
            let r = radius(set, x, y, a, b);
            if r > best {
                (best, t1, t2) = (r, a, b);
            }
        }
        width /= 8.0;
    }
    best
}

/// Checks r_l and r_h of `ws.amplitudes(64)` at each speed against the dense
/// scan + 1-D refinement across the ridge; returns the worst relative gap.
fn check(model: &RotorModel, speeds: &[f64], ridge_along_t2: bool) -> f64 {
    let set = Nh5::SET;
    let nx = Nh5::NX;
    let mut worst = 0.0f64;
    let mut contact = 0;
    for &omega1 in speeds {
        let mut ws = ws64();
        let sol = solve64(model, &mut ws, omega1);
        contact += (sol.contact_points > 0) as usize;
        let mut c = [vec![0.0; nx], vec![0.0; nx], vec![0.0; nx], vec![0.0; nx]];
        for (k, dof) in [XL, YL, XH, YH].into_iter().enumerate() {
            ws.recover_dof(dof, &mut c[k]);
        }
        let (pl, ph) = ws.amplitudes(64);
        for (name, got, x, y) in [("r_l", pl, &c[0], &c[1]), ("r_h", ph, &c[2], &c[3])] {
            // The ridge is real: r does not change along it (rounding only).
            let (a, b) = (radius(set, x, y, 0.3, 0.7), radius(set, x, y, 0.3, 2.9));
            let (a2, b2) = (radius(set, x, y, 0.7, 0.3), radius(set, x, y, 2.9, 0.3));
            let flat = if ridge_along_t2 {
                (a - b).abs() / a
            } else {
                (a2 - b2).abs() / a2
            };
            assert!(flat <= 1e-12, "ω1 {omega1} {name}: no ridge ({flat:.1e})");
            let dense = scan_max(set, x, y, 1024);
            let want = zoom_1d(set, x, y, dense, 2.0 * PI / 1024.0, ridge_along_t2);
            let rel = (got.radius - want).abs() / want;
            println!(
                "ω1 {omega1}: {name} = {:.12e}, dense+1-D {want:.12e} (rel {rel:.1e}), \
                 1024² scan {:.1e} lower",
                got.radius,
                (want - dense.0) / want
            );
            // Both are the maximum to rounding: the core's 1-D Newton is
            // quadratically convergent, the zoom reaches 8⁻¹⁶ of a cell
            // (r'' Δτ² ~ 1e-30); 1e-10 is the bound.
            assert!(rel <= 1e-10, "ω1 {omega1} {name}: rel {rel:.3e}");
            // A genuine value of r at the reported (τ1, τ2).
            let at = radius(set, x, y, got.tau1, got.tau2);
            assert!((at - got.radius).abs() <= 1e-12 * at, "{name}: r at τ");
            worst = worst.max(rel);
        }
    }
    assert!(contact >= 2, "some speeds must rub");
    worst
}

#[test]
fn degenerate_maximum_e2_zero_is_exact() {
    // V26 (e2 = 0, δ = 2.6e-4): no contact, first band, hysteresis region.
    let model = variant(4.0e-5, 0.0, 2.6e-4);
    let w = check(&model, &[600.0, 1034.547, 1066.25, 1080.0, 1300.0], true);
    println!("e2 = 0: worst {w:.2e}");
}

#[test]
fn degenerate_maximum_e1_zero_is_exact() {
    // e1 = 0: only the HP imbalance, ridge along τ1; contact near the HP
    // critical speed (885.8 rad/s) with a smaller clearance.
    let model = variant(0.0, 5.5e-5, 2.0e-4);
    let w = check(&model, &[500.0, 880.0, 886.0, 900.0, 1200.0], false);
    println!("e1 = 0: worst {w:.2e}");
}
