//! ISM with a checkpoint: a staged (interrupted) run resumes with no sample
//! computed twice and none lost, and gives the same envelope as one
//! uninterrupted run.

use dualrub::core::RotorParams;
use dualrub::uq::ism::{self, IsmSettings};
use dualrub::uq::{self, IntervalModel, UqSettings};
use std::sync::atomic::{AtomicUsize, Ordering};

#[test]
fn resumed_run_equals_a_fresh_one() {
    // Two variables, 3 × 3 grid.
    let vars = vec![
        uq::Uncertain::parse("e1=5%").unwrap(),
        uq::Uncertain::parse("Kc=10%").unwrap(),
    ];
    let space = IntervalModel::new(RotorParams::REFERENCE, vars).unwrap();
    let s = UqSettings::default();
    let nom = uq::nominal(&space, &s).unwrap();
    let path = std::env::temp_dir().join(format!("dualrub-ism-test-{}.ckpt", std::process::id()));
    let _ = std::fs::remove_file(&path);
    let calls = AtomicUsize::new(0);
    let mut total_new = 0;
    let mut last = None;
    for stage in [2usize, 3, 100] {
        let r = ism::run_ism(
            &space,
            &nom,
            &s.sweep,
            &IsmSettings {
                samples: 3,
                checkpoint: Some(path.clone()),
                max_new: Some(stage),
            },
            &|_, _| {
                calls.fetch_add(1, Ordering::Relaxed);
            },
        )
        .unwrap();
        assert_eq!(r.resumed, total_new);
        total_new += r.computed;
        last = Some(r);
    }
    let staged = last.unwrap();
    assert!(staged.complete);
    assert_eq!(total_new, 9, "every sample computed exactly once");
    assert_eq!(staged.resumed + staged.computed, 9);
    let fresh = ism::run_ism(
        &space,
        &nom,
        &s.sweep,
        &IsmSettings {
            samples: 3,
            ..Default::default()
        },
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(
        fresh.envelope, staged.envelope,
        "same envelope, bit for bit"
    );
    assert_eq!(fresh.kept.len(), 9);
    let _ = std::fs::remove_file(&path);
}

#[test]
fn grid_and_eta() {
    assert_eq!(ism::gamma_of(0, 2, 21), vec![-1.0, -1.0]);
    assert_eq!(ism::gamma_of(20, 2, 21), vec![1.0, -1.0]);
    assert_eq!(ism::gamma_of(21 * 10 + 10, 2, 21), vec![0.0, 0.0]);
    let b = uq::Bounds {
        rho_lo: vec![0.99, 2.0],
        rho_hi: vec![1.5, 4.2],
    };
    let e = ism::eta("r_h", &b, &[1.0, 2.0], &[1.5, 4.0]);
    assert!((e.lower_max_percent - 1.0).abs() < 1e-9 && e.lower_index == 0);
    assert!((e.upper_max_percent - 5.0).abs() < 1e-9 && e.upper_index == 1);
    assert_eq!(e.max_outside_percent, 0.0);
    let e = ism::eta("r_h", &b, &[0.9, 2.0], &[1.5, 4.0]);
    assert!((e.max_outside_percent - 10.0).abs() < 1e-9);
}
