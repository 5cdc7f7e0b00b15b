//! Continuation (sweep) acceptance tests: the linear parts equal the exact
//! linear response, the path passes the folds of the hysteresis band, and
//! three distinct converged solutions coexist inside it.

use dualrub::continuation::{sweep, BranchPoint, FoldKind, Silent, SweepSettings};
use dualrub_core::layout::{cond_index, cos_coef, harmonic_index, sin_coef, Nh5};
use dualrub_core::newton::NewtonSystem;
use dualrub_core::{Dims, NewtonOptions, RotorModel, Workspace64};

mod common;
use common::{exact_linear, torus_max};

fn paper_branch() -> dualrub::continuation::Branch {
    let model = RotorModel::reference();
    let b = sweep(&model, &SweepSettings::paper(), &mut Silent);
    assert!(b.termination.is_success(), "{}", b.termination);
    b
}

#[test]
fn linear_parts_equal_the_exact_linear_response() {
    let model = RotorModel::reference();
    let b = paper_branch();
    let linear: Vec<&BranchPoint> = b
        .points
        .iter()
        .filter(|p| !p.in_contact && p.newton_iterations == 0)
        .collect();
    assert!(linear.len() > 50);
    let j1 = harmonic_index(Nh5::SET, 1, 0).unwrap();
    let j2 = harmonic_index(Nh5::SET, 0, 1).unwrap();
    let mut checked = 0;
    for p in linear.iter().step_by(7) {
        let (sag, a1, a2) = exact_linear(&model, p.omega1);
        // HP coefficients of the path point vs the exact solution.
        let scale = p.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (c, dof) in [(0, 4), (1, 5)] {
            let want = [
                (cond_index(0, c), sag[dof]),
                (cond_index(cos_coef(j1), c), a1[dof].re),
                (cond_index(sin_coef(j1), c), -a1[dof].im),
                (cond_index(cos_coef(j2), c), a2[dof].re),
                (cond_index(sin_coef(j2), c), -a2[dof].im),
            ];
            for (i, v) in want {
                // Both are one complex 8×8 solve apart: rounding only,
                // far below the 1e-8 acceptance figure.
                assert!(
                    (p.u[i] - v).abs() <= 1e-10 * scale,
                    "ω {}: coef {i}: {} vs {v}",
                    p.omega1,
                    p.u[i]
                );
            }
        }
        // Amplitudes vs the independent torus maximum (1e-8 relative: the
        // zoomed scan resolves the maximum to ~1e-12; the path amplitude is a
        // refined maximum as well).
        for (r, x, y) in [(p.r_h, 4, 5), (p.r_l, 0, 1)] {
            let want = torus_max([sag[x], sag[y]], [a1[x], a1[y]], [a2[x], a2[y]]);
            assert!(
                (r - want).abs() <= 1e-8 * want,
                "ω {}: r {r} vs {want}",
                p.omega1
            );
        }
        checked += 1;
    }
    assert!(checked >= 8);
}

#[test]
fn sweep_passes_the_folds_of_the_hysteresis_band() {
    let model = RotorModel::reference();
    let b = paper_branch();
    let back = b
        .folds
        .iter()
        .find(|f| f.kind == FoldKind::TurnsBack)
        .expect("a fold turning back");
    let fwd = b
        .folds
        .iter()
        .find(|f| f.kind == FoldKind::TurnsForward)
        .expect("a fold turning forward");
    // The second peak's hysteresis band lies near 1110 rad/s.
    assert!((1090.0..1130.0).contains(&back.omega1) && (1090.0..1130.0).contains(&fwd.omega1));
    assert!(fwd.omega1 < back.omega1);
    // The path really turns back: ω1 decreases somewhere, then increases.
    let dec = b.points.windows(2).any(|w| w[1].omega1 < w[0].omega1);
    assert!(dec, "path never turns back in omega1");
    assert!(b.points.last().unwrap().omega1 >= 1500.0 - 1e-9);

    // Three distinct solutions at one speed inside the band, each converged.
    let w = 0.5 * (back.omega1 + fwd.omega1);
    let mut guesses = Vec::new();
    for seg in b.points.windows(2) {
        let (a, c) = (&seg[0], &seg[1]);
        if (a.omega1 - w) * (c.omega1 - w) <= 0.0 && a.omega1 != c.omega1 {
            let t = (w - a.omega1) / (c.omega1 - a.omega1);
            let u: Vec<f64> = a.u.iter().zip(&c.u).map(|(x, y)| x + t * (y - x)).collect();
            guesses.push(u);
        }
    }
    assert_eq!(
        guesses.len(),
        3,
        "path crosses omega1 = {w} {} times",
        guesses.len()
    );
    let mut ws = Box::new(Workspace64::new());
    let opts = NewtonOptions::default_for::<f64>();
    let mut r_h = Vec::new();
    for u in &guesses {
        ws.prepare(&model, w).unwrap();
        ws.condensed_mut().copy_from_slice(u);
        ws.newton(&opts).expect("converges from the path point");
        let sol = ws.condensed().to_vec();
        let mut g = vec![0.0; sol.len()];
        ws.condensed_system().residual(&sol, &mut g);
        let res = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // Forces are O(1e2..1e4) N; a converged residual is at rounding level.
        assert!(res < 1e-6, "residual {res}");
        r_h.push(ws.amplitudes(64).1.radius);
    }
    r_h.sort_by(f64::total_cmp);
    // Distinct: separated by far more than the solver tolerance.
    assert!(r_h[1] - r_h[0] > 1e-7 && r_h[2] - r_h[1] > 1e-7, "{r_h:?}");
}
