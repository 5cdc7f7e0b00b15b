//! Sweep benchmarks (issues: continuation, performance): the full default
//! sweep 0–1500 rad/s of the reference rotor, its second rub band, and the
//! periodic sub-problem of issue 15 (e2 = 0, δ = 2.6e-4 m, 300–1500 rad/s),
//! single thread.
//!
//! Run: `cargo bench -p dualrub-benches --bench sweep`

use criterion::{criterion_group, criterion_main, Criterion};
use dualrub::continuation::{sweep, Silent, SweepSettings};
use dualrub_benches::periodic_model;
use dualrub_core::RotorModel;

fn full_sweep(c: &mut Criterion) {
    let model = RotorModel::reference();
    let settings = SweepSettings::paper();
    let b = sweep(&model, &settings, &mut Silent);
    let n = b.points.len();
    eprintln!(
        "paper sweep: {n} points ({} linear, {} continuation), {} Newton iterations, {} factorisations, {} folds",
        b.stats.linear_points,
        b.stats.continuation_points,
        b.stats.newton_iterations,
        b.stats.factorisations,
        b.folds.len()
    );
    c.bench_function("sweep_paper_0_1500", |bch| {
        bch.iter(|| sweep(&model, &settings, &mut Silent))
    });
    // Time per accepted continuation point: the rub band of the second
    // peak alone (1000–1150 rad/s is nearly all continuation).
    let band = SweepSettings::new(1000.0, 1150.0).expect("valid range");
    let b = sweep(&model, &band, &mut Silent);
    eprintln!(
        "band sweep 1000-1150: {} continuation points, {} linear points",
        b.stats.continuation_points, b.stats.linear_points
    );
    c.bench_function("sweep_band_1000_1150", |bch| {
        bch.iter(|| sweep(&model, &band, &mut Silent))
    });
    // The periodic sub-problem (issue 15's yardstick curve).
    let pm = periodic_model();
    let range = SweepSettings::new(300.0, 1500.0).expect("valid range");
    let b = sweep(&pm, &range, &mut Silent);
    eprintln!(
        "periodic sub-problem 300-1500: {} points ({} continuation), {} factorisations",
        b.points.len(),
        b.stats.continuation_points,
        b.stats.factorisations
    );
    c.bench_function("sweep_periodic_e2_0_300_1500", |bch| {
        bch.iter(|| sweep(&pm, &range, &mut Silent))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(4));
    targets = full_sweep
}
criterion_main!(benches);
