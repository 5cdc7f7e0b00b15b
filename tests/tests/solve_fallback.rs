//! `solve` converges from its default (linear) guess at every speed where a
//! branch exists (issue 8): 200 speeds across the rub bands of the reference
//! rotor, V25 and V26 all converge, and each solution is one of the swept
//! branch's solutions at that speed (path points bracketing the speed,
//! polished by Newton at the speed) to 1e-10. Prints which route was taken
//! and which branch was returned inside the hysteresis bands.

mod common;

use common::variant;
use dualrub::continuation::{sweep, Branch, Silent, SweepSettings};
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Route, Workspace64};

fn rel_u(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// The branch's solutions at `w`: every path segment crossing `w`, its
/// linearly interpolated coefficients polished by Newton at `w`.
/// Returns (r_h, r_l, u) per crossing, sorted by r_h.
fn branch_at(model: &RotorModel, b: &Branch, w: f64) -> Vec<(f64, f64, Vec<f64>)> {
    let opts = NewtonOptions::default_for::<f64>();
    let mut ws = Box::new(Workspace64::new());
    let mut out: Vec<(f64, f64, Vec<f64>)> = Vec::new();
    for seg in b.points.windows(2) {
        let (p, q) = (&seg[0], &seg[1]);
        if (p.omega1 - w) * (q.omega1 - w) > 0.0 || p.omega1 == q.omega1 {
            continue;
        }
        let t = (w - p.omega1) / (q.omega1 - p.omega1);
        ws.prepare(model, w).unwrap();
        for (v, (x, y)) in ws.condensed_mut().iter_mut().zip(p.u.iter().zip(&q.u)) {
            *v = x + t * (y - x);
        }
        if ws.newton(&opts).is_err() {
            continue;
        }
        let (pl, ph) = ws.amplitudes(64);
        let u = ws.condensed().to_vec();
        if !out.iter().any(|o| rel_u(&o.2, &u) < 1e-8) {
            out.push((ph.radius, pl.radius, u));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Solves at `n` speeds spread over the rub bands of the sweep; returns
/// (continuation routes, returns on the lowest / other branch where
/// several coexist).
fn check(model: &RotorModel, from: f64, n: usize, extra: &[f64]) -> (usize, usize, usize) {
    let s = SweepSettings::new(from, 1500.0).unwrap();
    let b = sweep(model, &s, &mut Silent);
    assert!(b.termination.is_success());
    let total: f64 = b.rub_bands.iter().map(|r| r.omega_max - r.omega_min).sum();
    let mut speeds: Vec<f64> = extra.to_vec();
    for band in &b.rub_bands {
        let k = ((band.omega_max - band.omega_min) / total * n as f64).round() as usize;
        for i in 0..k {
            // Irrational offsets, so no speed sits on a path point.
            let x = (i as f64 + 0.5 + 0.1 * (i as f64 * 0.618_034).fract()) / k as f64;
            speeds.push(band.omega_min + x * (band.omega_max - band.omega_min));
        }
    }
    let opts = NewtonOptions::default_for::<f64>();
    let mut ws = Box::new(Workspace64::new());
    let (mut cont, mut lowest, mut other) = (0, 0, 0);
    for &w in &speeds {
        let sol = solve(model, &mut ws, w, Guess::Linear, &opts)
            .unwrap_or_else(|e| panic!("solve at {w} rad/s: {e}"));
        let u = ws.condensed().to_vec();
        let branch = branch_at(model, &b, w);
        assert!(
            !branch.is_empty(),
            "{w}: the path does not cross this speed"
        );
        let hit = branch.iter().position(|(rh, rl, bu)| {
            // The bound: both are Newton solutions converged to a
            // step of 1e-11 relative, so they agree to ~1e-12.
            (sol.r_h - rh).abs() <= 1e-10 * rh
                && (sol.r_l - rl).abs() <= 1e-10 * rl
                && rel_u(&u, bu) <= 1e-10
        });
        let Some(k) = hit else {
            panic!(
                "{w} rad/s: solve r_h {} (route {:?}) is none of the branch's {:?}",
                sol.r_h,
                sol.route,
                branch.iter().map(|b| b.0).collect::<Vec<_>>()
            );
        };
        if let Route::Continuation { .. } = sol.route {
            cont += 1;
        }
        if branch.len() > 1 {
            if k == 0 {
                lowest += 1;
            } else {
                other += 1;
                println!("{w}: branch {k} of {} ({:?})", branch.len(), sol.route);
            }
        }
    }
    println!("{} speeds", speeds.len());
    (cont, lowest, other)
}

#[test]
fn solve_converges_on_the_swept_branch_at_200_speeds() {
    let reference = RotorModel::reference();
    let r = check(&reference, 0.0, 80, &[]);
    println!(
        "reference: {} continuation routes; multi-valued: {} lowest, {} other",
        r.0, r.1, r.2
    );
    // The failing speed (V26) first.
    let v26 = variant(0.0, 2.6e-4);
    let a = check(&v26, 300.0, 59, &[1100.47224435]);
    println!(
        "V26: {} continuation routes; multi-valued: {} lowest, {} other",
        a.0, a.1, a.2
    );
    let v25 = variant(0.0, 2.5e-4);
    let c = check(&v25, 300.0, 60, &[]);
    println!(
        "V25: {} continuation routes; multi-valued: {} lowest, {} other",
        c.0, c.1, c.2
    );
    // The fallback was exercised.
    assert!(r.0 + a.0 + c.0 > 0);
}

#[test]
fn the_fallback_works_on_the_firmware_path_f32() {
    // The firmware's configuration (f32, microfft, Workspace32) at speeds
    // where plain Newton from the linear guess fails: the core's fallback
    // reaches the same solution as the f64 path (1e-4 relative: f32
    // tolerances, 2e-5 step test).
    use dualrub_core::Workspace32;
    for (model, w) in [
        (RotorModel::reference(), 1106.0),
        (variant(0.0, 2.6e-4), 1100.47224435),
    ] {
        let mut w64 = Box::new(Workspace64::new());
        let a = solve(
            &model,
            &mut w64,
            w,
            Guess::Linear,
            &NewtonOptions::default_for::<f64>(),
        )
        .unwrap();
        let mut w32 = Box::new(Workspace32::new());
        let b = solve(
            &model,
            &mut w32,
            w,
            Guess::Linear,
            &NewtonOptions::default_for::<f32>(),
        )
        .unwrap();
        assert!(
            matches!(a.route, Route::Continuation { .. }),
            "{:?}",
            a.route
        );
        println!("{w}: f64 {:?}, f32 {:?}", a.route, b.route);
        assert!(
            (a.r_h - b.r_h).abs() <= 1e-4 * a.r_h,
            "{} vs {}",
            a.r_h,
            b.r_h
        );
        assert!((a.r_l - b.r_l).abs() <= 1e-4 * a.r_l);
    }
}
