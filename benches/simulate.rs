//! Time-integration benchmark (issue: simulate): the cost of one
//! steady-state amplitude by time integration at 1100 rad/s (rubbing) with
//! the default transient and window (1 s + 0.5 s, DOPRI5 rtol 1e-6), to set
//! beside the HBM Newton solve at the same speed (`core_newton`); plus the
//! 5-phase envelope used for HBM comparisons and one right-hand-side
//! evaluation.
//!
//! Run: `cargo bench -p dualrub-benches --bench simulate`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use dualrub::simulate::dopri::System;
use dualrub::simulate::{simulate, RotorSystem, SimulateOptions, NSTATE};
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Workspace64};

const OMEGA: f64 = 1100.0;

fn time_integration(c: &mut Criterion) {
    let model = RotorModel::reference();
    let opts = SimulateOptions::default();
    let r = simulate(&model, OMEGA, &opts).expect("simulate");
    let mut ws = Box::new(Workspace64::new());
    let sol = solve(
        &model,
        &mut ws,
        OMEGA,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )
    .expect("solve");
    eprintln!(
        "simulate at {OMEGA} rad/s, t_end {} s (transient {} s): {} steps accepted, {} rejected, \
         {} evaluations; r_h = {:.6e} m (HBM {:.6e} m)",
        r.t_end, r.transient, r.steps, r.rejected, r.evaluations, r.r_h, sol.r_h
    );
    c.bench_function("simulate_default_1100", |b| {
        b.iter(|| simulate(&model, black_box(OMEGA), &opts).expect("simulate"))
    });
    let env = SimulateOptions {
        hp_phases: 5,
        ..SimulateOptions::default()
    };
    let r = simulate(&model, OMEGA, &env).expect("simulate");
    eprintln!(
        "simulate at {OMEGA} rad/s, 5-phase envelope: {} steps accepted, r_h = {:.6e} m",
        r.steps, r.r_h
    );
    c.bench_function("simulate_envelope5_1100", |b| {
        b.iter(|| simulate(&model, black_box(OMEGA), &env).expect("simulate"))
    });
    let sys = RotorSystem::new(&model, OMEGA, 0.0);
    let mut y = [0.0; NSTATE];
    y[4] = 3.0e-4; // in contact
    y[5] = -1.0e-4;
    let mut dy = [0.0; NSTATE];
    c.bench_function("rotor_rhs_in_contact", |b| {
        b.iter(|| {
            sys.rhs(black_box(0.01), black_box(&y), &mut dy);
            dy[12]
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(4));
    targets = time_integration
}
criterion_main!(benches);
