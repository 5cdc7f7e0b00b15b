//! Stability benchmark (issue 12): Hill's method per contact point and the
//! stability post-pass of the default sweep 0–1500 rad/s.
//!
//! Run: `cargo bench -p dualrub-benches --bench stability`
//!
//! Instruction counts (load-independent): with `STABILITY_ONCE=1` the
//! binary runs the default sweep and its stability post-pass once, outside
//! criterion, e.g.
//! `STABILITY_ONCE=1 RAYON_NUM_THREADS=1 valgrind --tool=callgrind --toggle-collect='*stability_pass*' target/release/deps/stability-<hash> --bench`
//! (the post-pass runs on rayon: `--toggle-collect` follows only the
//! calling thread, hence one thread; the count is the same to 1e-5).

use criterion::{criterion_group, criterion_main, Criterion};
use dualrub::continuation::{sweep, Silent, SweepSettings};
use dualrub::stability::changes::locate_changes_from;
use dualrub::stability::{assess_path_tracked, operator_at, Tracker};
use dualrub_core::RotorModel;

fn stability(c: &mut Criterion) {
    let model = RotorModel::reference();
    let settings = SweepSettings::paper();
    if std::env::var_os("STABILITY_ONCE").is_some() {
        let b = sweep(&model, &settings, &mut Silent);
        let st = dualrub::sweep::stability_pass(&model, &b).unwrap();
        eprintln!(
            "default sweep: {} points, {} changes",
            st.points.len(),
            st.changes.len()
        );
        std::process::exit(0);
    }
    let b = sweep(&model, &settings, &mut Silent);
    let contact: Vec<_> = b.points.iter().filter(|p| p.in_contact).collect();
    eprintln!(
        "paper sweep: {} points, {} in contact",
        b.points.len(),
        contact.len()
    );
    // One contact point of the second band (1084.6 rad/s), followed from the
    // previous path point, as along a sweep.
    let i = contact.iter().position(|p| p.omega1 > 1084.0).unwrap();
    let (prev, p) = (contact[i - 1], contact[i]);
    let op_prev = operator_at(&model, prev.omega1, &prev.u).unwrap();
    let base = Tracker::homotopy(&model, &op_prev).unwrap();
    c.bench_function("stability_point_followed", |bch| {
        bch.iter(|| {
            let op = operator_at(&model, p.omega1, &p.u).unwrap();
            let mut t = base.clone();
            assert!(t.follow(&op));
            t.stability(&op)
        })
    });
    c.bench_function("stability_point_homotopy", |bch| {
        bch.iter(|| {
            let op = operator_at(&model, p.omega1, &p.u).unwrap();
            Tracker::homotopy(&model, &op).unwrap().stability(&op)
        })
    });
    c.bench_function("stability_paper_sweep_postpass", |bch| {
        bch.iter(|| {
            let (st, tr) = assess_path_tracked(&model, &b.points).unwrap();
            locate_changes_from(&model, &b.points, &st, &tr).unwrap()
        })
    });
    c.bench_function("paper_sweep_with_stability", |bch| {
        bch.iter(|| {
            let b = sweep(&model, &settings, &mut Silent);
            dualrub::sweep::stability_pass(&model, &b).unwrap()
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(10));
    targets = stability
}
criterion_main!(benches);
