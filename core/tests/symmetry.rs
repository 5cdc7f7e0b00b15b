//! Structural check independent of any reference solver: without gravity
//! (g = 0) the rotor, the inter-shaft bearing, the gyroscopic terms, the
//! forward unbalance and the rub force (radial + friction, K_c(1−δ/r)(1+iμ)z
//! in complex form z = x + iy) are all equivariant under a rotation of the
//! (x, y) plane by φ combined with the shift (τ1, τ2) → (τ1+φ, τ2+φ). The
//! AFT grid is mapped to itself by φ = 2π/N, so the discrete MHBM solution
//! inherits z(τ1+φ, τ2+φ) = e^{iφ} z(τ1, τ2): only harmonics with
//! k1 + k2 = 1 survive, each a forward circle (a_y = −b_x, b_y = a_x), and
//! |z| depends on ψ = τ1 − τ2 alone.

mod common;

use common::*;
use dualrub_core::layout::{cos_coef, sin_coef, Dims, Nh5, CONST_COEF};
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, RotorParams};

/// Checks the forward-whirl structure of a (x, y) coefficient pair.
fn check_forward(name: &str, x: &[f64], y: &[f64]) -> f64 {
    let scale = inf_norm(x).max(inf_norm(y));
    let mut worst = (x[CONST_COEF].abs()).max(y[CONST_COEF].abs()) / scale;
    for (j, h) in Nh5::SET.iter().enumerate().skip(1) {
        let (ax, bx, ay, by) = (
            x[cos_coef(j)],
            x[sin_coef(j)],
            y[cos_coef(j)],
            y[sin_coef(j)],
        );
        let e = if h.k1 + h.k2 == 1 {
            (ay + bx).abs().max((by - ax).abs())
        } else {
            ax.abs().max(bx.abs()).max(ay.abs()).max(by.abs())
        };
        worst = worst.max(e / scale);
    }
    // Exact symmetry of the discrete problem: only rounding breaks it
    // (coefficients are O(1e-4) m, errors O(1e-16) relative per operation,
    // amplified by the Newton solve): 1e-12 of the largest coefficient.
    assert!(worst <= 1e-12, "{name}: symmetry broken by {worst:.3e}");
    worst
}

#[test]
fn no_gravity_solution_is_a_forward_whirl() {
    let model = RotorModel::new(RotorParams {
        g: 0.0,
        ..RotorParams::REFERENCE
    })
    .unwrap();
    let delta = model.params().delta;
    let nx = Nh5::NX;
    for omega1 in [880.0, 1100.0] {
        let mut ws = ws64();
        let s = solve(
            &model,
            &mut ws,
            omega1,
            Guess::Linear,
            &NewtonOptions::default_for::<f64>(),
        )
        .unwrap();
        assert!(
            s.contact_points > 0 && s.r_h > delta,
            "ω1 {omega1}: must rub"
        );
        let mut c: Vec<Vec<f64>> = vec![vec![0.0; nx]; 8];
        for (dof, v) in c.iter_mut().enumerate() {
            ws.recover_dof(dof, v);
        }
        let mut worst = 0.0f64;
        // HP and LP translations, and the tilt pairs (θx, θy) of both rotors.
        for (name, a, b) in [
            ("HP", 4, 5),
            ("LP", 0, 1),
            ("LP tilt", 2, 3),
            ("HP tilt", 6, 7),
        ] {
            worst = worst.max(check_forward(name, &c[a], &c[b]));
        }
        // Non-trivial: some non-synchronous harmonic (k ≠ (1,0), (0,1)) is
        // excited by the rub, otherwise this would only test linear algebra.
        let nonsync = Nh5::SET
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, h)| h.k1 + h.k2 == 1 && h.k1 != 0 && h.k2 != 0)
            .map(|(j, _)| c[4][cos_coef(j)].hypot(c[4][sin_coef(j)]))
            .fold(0.0, f64::max);
        assert!(
            nonsync > 1e-3 * inf_norm(&c[4]),
            "ω1 {omega1}: no rub harmonics"
        );
        // |z| depends on ψ = τ1 − τ2 only: the amplitude is the max of a 1-D
        // function, found to ~1e-13 by a 2²⁰-point scan plus zoom.
        let f = |psi: f64| radius(Nh5::SET, &c[4], &c[5], psi, 0.0);
        let m = 1 << 16;
        let (mut best, mut arg) = (0.0, 0.0);
        for i in 0..m {
            let p = 2.0 * std::f64::consts::PI * i as f64 / m as f64;
            let r = f(p);
            if r > best {
                (best, arg) = (r, p);
            }
        }
        let mut w = 4.0 * 2.0 * std::f64::consts::PI / m as f64;
        for _ in 0..12 {
            let c0 = arg;
            for i in 0..=64 {
                let p = c0 - w / 2.0 + w * i as f64 / 64.0;
                let r = f(p);
                if r > best {
                    (best, arg) = (r, p);
                }
            }
            w /= 8.0;
        }
        let (_, ph) = ws.amplitudes(64);
        let rel = (ph.radius - best).abs() / best;
        println!(
            "g = 0, ω1 {omega1}: symmetry error {worst:.1e}, rub harmonic {nonsync:.2e} m, \
             r_h = {:.12e}, 1-D max {best:.12e}, rel {rel:.1e}",
            ph.radius
        );
        // Same bound as the general amplitude test (precision.rs).
        assert!(
            rel <= 1e-6,
            "ω1 {omega1}: r_h {} vs 1-D max {best}: {rel:.3e}",
            ph.radius
        );
    }
}
