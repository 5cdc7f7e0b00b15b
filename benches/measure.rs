//! `measure` benchmark (issue: probe signals): the core's streaming
//! estimator over one window of 16 384 samples × 4 probe channels at
//! 1065 rad/s (λ = 1.2, Nh = 5: 31 tones per channel), the window length
//! the CLI requires at least. Reported per window and, by
//! `throughput`, per sample; the firmware runs the same code.
//!
//! Run: `cargo bench -p dualrub-benches --bench measure`

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dualrub_core::measure::{Config, Measure, CHANNELS};
use dualrub_core::Nh5;

const OMEGA1: f64 = 1065.0;
const LAMBDA: f64 = 1.2;
const FS: f64 = 20_000.0;
const LEN: usize = 16_384;

/// A healthy-looking two-tone orbit with a small combination tone, so
/// every accumulator sees non-zero data.
fn signal() -> Vec<[f64; CHANNELS]> {
    let w2 = LAMBDA * OMEGA1;
    let wc = 2.0 * w2 - OMEGA1;
    (0..LEN)
        .map(|n| {
            let t = n as f64 / FS;
            let (a, b, c) = (OMEGA1 * t, w2 * t, wc * t);
            [
                1.0e-4 * a.cos() + 2.0e-5 * b.cos(),
                1.0e-4 * a.sin() + 2.0e-5 * b.sin(),
                3.0e-5 * a.cos() + 2.5e-4 * b.cos() + 1.0e-6 * (c + 0.3 * PI).cos(),
                3.0e-5 * a.sin() + 2.5e-4 * b.sin() + 1.0e-6 * (c + 0.3 * PI).sin(),
            ]
        })
        .collect()
}

fn window(m: &mut Measure<Nh5>, x: &[[f64; CHANNELS]]) -> f64 {
    m.start(Config {
        fs: FS,
        omega1: OMEGA1,
        omega2: LAMBDA * OMEGA1,
        len: x.len() as u32,
        t0: 0.0,
    })
    .expect("start");
    for s in x {
        m.push(*s).expect("push");
    }
    m.finish().expect("finish").rub_indicator
}

fn measure_window(c: &mut Criterion) {
    let x = signal();
    let mut m = Box::new(Measure::<Nh5>::new());
    eprintln!(
        "measure: {} samples x {CHANNELS} channels, {} tones; estimator state {} B; rub indicator {:.3e}",
        LEN,
        m.harmonics().len(),
        std::mem::size_of::<Measure<Nh5>>(),
        window(&mut m, &x)
    );
    let mut g = c.benchmark_group("measure");
    g.throughput(Throughput::Elements(LEN as u64));
    g.bench_function("window_16384_nh5_1065", |b| {
        b.iter(|| window(&mut m, black_box(&x)))
    });
    g.finish();
}

criterion_group!(benches, measure_window);
criterion_main!(benches);
