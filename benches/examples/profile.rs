//! A plain driver for instruction-count profiles (callgrind), not a timing:
//!
//! `valgrind --tool=callgrind target/release/examples/profile newton64 [reps]`
//!
//! Modes: `newton64`, `newton32` (one Newton solve at 1100 rad/s from the
//! linear guess, repeated), `sweep` (the default 0–1500 rad/s sweep),
//! `periodic` (the periodic sub-problem: e2 = 0, δ = 2.6e-4, 300–1500 rad/s),
//! `uq` (the sweep of one UQ / ISM sample: the reference rotor with the UQ
//! step cap, `dualrub::uq::uq_sweep_settings`).

use dualrub::continuation::{sweep, Silent, SweepSettings};
use dualrub_benches::periodic_model;
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Workspace32, Workspace64};
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("newton64");
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let model = RotorModel::reference();
    match mode {
        "newton64" => {
            let mut ws = Box::new(Workspace64::new());
            let opts = NewtonOptions::default_for::<f64>();
            for _ in 0..reps {
                let s =
                    solve(&model, &mut ws, black_box(1100.0), Guess::Linear, &opts).expect("solve");
                black_box(s);
            }
            let s = solve(&model, &mut ws, 1100.0, Guess::Linear, &opts).expect("solve");
            eprintln!("iterations {} r_h {:.9e}", s.newton.iterations, s.r_h);
        }
        "newton32" => {
            let mut ws = Box::new(Workspace32::new());
            let opts = NewtonOptions::default_for::<f32>();
            for _ in 0..reps {
                let s =
                    solve(&model, &mut ws, black_box(1100.0), Guess::Linear, &opts).expect("solve");
                black_box(s);
            }
        }
        "sweep" => {
            let settings = SweepSettings::paper();
            for _ in 0..reps {
                let b = sweep(&model, &settings, &mut Silent);
                eprintln!(
                    "{} points, {} factorisations",
                    b.points.len(),
                    b.stats.factorisations
                );
            }
        }
        "periodic" => {
            let m = periodic_model();
            let settings = SweepSettings::new(300.0, 1500.0).expect("range");
            for _ in 0..reps {
                let b = sweep(&m, &settings, &mut Silent);
                eprintln!(
                    "{} points ({} continuation), {} factorisations",
                    b.points.len(),
                    b.stats.continuation_points,
                    b.stats.factorisations
                );
            }
        }
        "uq" => {
            let settings = dualrub::uq::uq_sweep_settings();
            for _ in 0..reps {
                let b = sweep(&model, &settings, &mut Silent);
                eprintln!(
                    "{} points ({} continuation), {} Newton iterations, {} factorisations",
                    b.points.len(),
                    b.stats.continuation_points,
                    b.stats.newton_iterations,
                    b.stats.factorisations
                );
            }
        }
        other => {
            eprintln!("unknown mode {other}");
            std::process::exit(2);
        }
    }
}
