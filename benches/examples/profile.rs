//! A plain driver for instruction-count profiles (callgrind), not a timing:
//!
//! `valgrind --tool=callgrind target/release/examples/profile newton64 [reps]`
//!
//! Modes: `newton64`, `newton32` (one Newton solve at 1100 rad/s from the
//! linear guess, repeated), `sweep` (the default 0–1500 rad/s sweep),
//! `periodic` (the periodic sub-problem: e2 = 0, δ = 2.6e-4, 300–1500 rad/s),
//! `uq` (the sweep of one UQ / ISM sample: the reference rotor with the UQ
//! step cap, `dualrub::uq::uq_sweep_settings`), `sample` (one assessed UQ
//! sample sweep, `dualrub::uq::sample_sweep_assessed`: the sweep, its curve
//! and the Hill verdicts of its unstable stretches, as `dualrub cases`
//! repeats it; arguments `sample REPS CASE γ…`, default case 2 at γ = 0.3;
//! profile it alone with `RAYON_NUM_THREADS=1 valgrind --tool=callgrind
//! --toggle-collect='dualrub::uq::sample::sample_sweep_assessed*'`).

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
        "sample" => {
            let case: u32 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2);
            let vars = dualrub::uq::case(case).expect("case");
            let n = vars.len();
            let mut gamma: Vec<f64> = args[4.min(args.len())..]
                .iter()
                .map(|s| s.parse().expect("gamma"))
                .collect();
            gamma.resize(n, 0.3);
            let space = dualrub::uq::IntervalModel::new(*model.params(), vars).expect("space");
            let settings = dualrub::uq::UqSettings::default();
            let mut nom = dualrub::uq::nominal(&space, &settings).expect("nominal");
            // The nominal's segment trackers, as `uq` records them
            // (`PROFILE_NO_SEEDS` set: every verdict by the homotopy).
            if std::env::var_os("PROFILE_NO_SEEDS").is_none() {
                let (st, seeds) =
                    dualrub::uq::stable::unstable_stretches_from(&nom.model, &nom.branch, None)
                        .expect("nominal stability");
                nom.unstable = Some(st);
                nom.stability_seeds = Some(std::sync::Arc::new(seeds));
            }
            for _ in 0..reps {
                let s = dualrub::uq::sample_sweep_assessed(
                    &space,
                    &nom,
                    &settings.sweep,
                    black_box(&gamma),
                    true,
                )
                .expect("sample");
                let st = s.unstable.as_deref().unwrap_or(&[]);
                eprintln!(
                    "case {case} gamma {gamma:?}: {} curve bands, {} unstable stretches {:?}",
                    s.rub_bands.len(),
                    st.len(),
                    st.iter().map(|x| (x.from.0, x.to.0)).collect::<Vec<_>>()
                );
            }
        }
        other => {
            eprintln!("unknown mode {other}");
            std::process::exit(2);
        }
    }
}
