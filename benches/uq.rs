//! UQ benchmarks (issue 4): the surrogate pipeline end to end (nominal
//! sweep, collocation sweeps in parallel on all cores, PAI, least squares,
//! bounds) for case 2 (n = 1, 10 sweeps; target ≤ 1 s on 2 cores) and
//! case 8 (n = 3, q = 4, 70 sweeps; target ≤ 5 s), plus one UQ sample
//! (sweep + curve + PAI of both rotors) and the bounds of case 8 alone.
//!
//! `nine_cases` is what `dualrub cases` computes (all nine cases with the
//! default verification set, without the plots), one iteration per sample.
//!
//! Run: `cargo bench -p dualrub-benches --bench uq`
//! (only the nine cases: `cargo bench -p dualrub-benches --bench uq -- nine_cases`;
//! one timed pass only, for a loaded machine:
//! `UQ_BENCH_ONCE=1 cargo bench -p dualrub-benches --bench uq -- nine_cases`)
//! The full ISM of case 9 (21³ = 9261 sweeps) is a separate command:
//! `time dualrub ism --case 9 --samples 21 --out out/ism9` (resumable).

use criterion::{criterion_group, criterion_main, Criterion};
use dualrub::core::RotorParams;
use dualrub::uq::{self, IntervalModel, UqSettings};
use std::time::Duration;

fn space(case: u32) -> IntervalModel {
    IntervalModel::new(RotorParams::REFERENCE, uq::case(case).expect("case")).expect("model")
}

fn end_to_end(c: &mut Criterion) {
    if std::env::var_os("UQ_BENCH_ONCE").is_some() {
        // Only the one-pass timing of `nine_cases`.
        return;
    }
    let settings = UqSettings::default();
    eprintln!("cores: {:?}", std::thread::available_parallelism());
    let mut g = c.benchmark_group("uq");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    for case in [2u32, 8] {
        let sp = space(case);
        let r = uq::run_uq(&sp, &settings, &|_, _| {}).expect("uq run");
        eprintln!(
            "case {case}: n = {}, q = {}, {} sweeps; timings {:?}",
            sp.dim(),
            r.order,
            r.points.len(),
            r.timings
        );
        g.bench_function(format!("case{case}_end_to_end"), |b| {
            b.iter(|| uq::run_uq(&sp, &settings, &|_, _| {}).expect("uq run"))
        });
    }
    let sp = space(2);
    let nom = uq::nominal(&sp, &settings).expect("nominal");
    g.bench_function("one_sample_sweep_and_pai", |b| {
        b.iter(|| {
            uq::sample_rho_assessed(&sp, &nom, &settings.sweep, &[0.3], false).expect("sample")
        })
    });
    let r8 = uq::run_uq(&space(8), &settings, &|_, _| {}).expect("uq run");
    g.bench_function("case8_bounds_only", |b| {
        b.iter(|| r8.surrogates[0].bounds())
    });
    g.finish();
}

/// All nine cases as `dualrub cases` runs them (verification included).
fn nine_cases(c: &mut Criterion) {
    let settings = UqSettings::default();
    let mut g = c.benchmark_group("uq");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    let spaces: Vec<IntervalModel> = (1..=9).map(space).collect();
    // One timed pass first (the figure BENCHMARKS.md records on a loaded
    // machine, where criterion's ten passes take too long: set
    // UQ_BENCH_ONCE=1 to stop after it).
    let t = std::time::Instant::now();
    let mut sweeps = 0;
    for (n, sp) in spaces.iter().enumerate() {
        let r = uq::run_uq(sp, &settings, &|_, _| {}).expect("uq run");
        let v = r.verification.as_ref().map_or(0, |v| v.sweeps);
        sweeps += 1 + r.points.len() + v;
        eprintln!(
            "case {}: {} collocation + {v} verification sweeps; timings {:?}",
            n + 1,
            r.points.len(),
            r.timings
        );
    }
    eprintln!(
        "nine cases, one pass: {:.2} s wall, {sweeps} sweeps (nominal, collocation, verification)",
        t.elapsed().as_secs_f64()
    );
    if std::env::var_os("UQ_BENCH_ONCE").is_some() {
        g.finish();
        return;
    }
    g.bench_function("nine_cases", |b| {
        b.iter(|| {
            for sp in &spaces {
                uq::run_uq(sp, &settings, &|_, _| {}).expect("uq run");
            }
        })
    });
    g.finish();
}

criterion_group!(benches, end_to_end, nine_cases);
criterion_main!(benches);
