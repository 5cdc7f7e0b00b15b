//! ISM with a checkpoint: a staged (interrupted) run resumes with no sample
//! computed twice and none lost, and gives the same envelope as one
//! uninterrupted run. ISM over stable solutions (issue #12): the envelope
//! leaves out the samples' unstable points, checked against the Hill
//! verdict of every path point of each sample's own sweep.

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

/// Distance from `p` to the segment `a`–`b` in (ω1 [rad/s], r / 1e-5 m):
/// 0.01 mm counts as 1 rad/s, which separates the three branches of the
/// hysteresis loop (≈ 0.02 mm apart at one speed).
fn seg_dist(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let s = |q: (f64, f64)| (q.0, q.1 / 1e-5);
    let (p, a, b) = (s(p), s(a), s(b));
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let t =
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy).max(1e-300)).clamp(0.0, 1.0);
    ((p.0 - a.0 - t * dx).powi(2) + (p.1 - a.1 - t * dy).powi(2)).sqrt()
}

/// Case 2 (e1 ± 10 %), ISM at γ = −1, 0, 1, over stable solutions (the
/// default: the surrogate run's bounds over stable solutions) and over all
/// (the nominal not assessed, as `--include-unstable`).
///
/// Independent route: each sample's own sweep, the Hill verdict of every
/// path point in 1090–1140 rad/s (the loops of all three samples, 1099–1129
/// rad/s) (`stability::assess_path`, exponents
/// followed point by point, not the fold-segment rule the ISM uses), and
/// each angle sample's point of the sample's curve assigned to its nearest
/// path segment. A point whose segment has both ends unstable is on the
/// middle branch; one with both ends stable is on a stable branch; one
/// straddling a change (a fold, located between two path points) is left
/// out of the comparison. At every angle sample with no straddling point
/// the stable envelope is exactly the min/max over the stable points (±∞
/// when none), and the envelope over all is the plain min/max over every
/// sample (the behaviour before stability was assessed).
#[test]
fn default_ism_is_over_stable_solutions_and_include_unstable_over_all() {
    use dualrub::continuation::{sweep, Silent};
    let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(2).unwrap()).unwrap();
    let s = UqSettings::default();
    // The nominal as a default surrogate run leaves it (`run_uq_with`
    // assesses its path for bounds over stable solutions; the collocation
    // sweeps are not needed here).
    let mut nom = uq::nominal(&space, &s).unwrap();
    assert!(!ism::over_stable(&nom));
    nom.unstable = Some(dualrub::uq::stable::unstable_stretches(&nom.model, &nom.branch).unwrap());
    let nom = &nom;
    assert!(ism::over_stable(nom));
    let settings = IsmSettings {
        samples: 3,
        ..Default::default()
    };
    let stable = ism::run_ism(&space, nom, &s.sweep, &settings, &|_, _| {}).unwrap();
    assert!(stable.over_stable && stable.complete && stable.kept.len() == 3);
    let mut nom_all = nom.clone();
    nom_all.unstable = None;
    assert!(!ism::over_stable(&nom_all));
    let all = ism::run_ism(&space, &nom_all, &s.sweep, &settings, &|_, _| {}).unwrap();
    assert!(!all.over_stable);
    // The run keys differ (a checkpoint of one does not resume the other).
    assert_ne!(
        ism::run_key(&space, nom, &s.sweep, 3),
        ism::run_key(&space, &nom_all, &s.sweep, 3)
    );
    // Same samples either way.
    for (a, b) in stable.kept.iter().zip(&all.kept) {
        assert_eq!((&a.gamma, &a.rho), (&b.gamma, &b.rho));
    }
    // Per sample and rotor, per angle sample: +1 stable (or outside
    // LOOP ± 3 rad/s, where no sample has a fold), −1 unstable, 0
    // straddling a change.
    const LOOP: (f64, f64) = (1090.0, 1140.0);
    let mut class: Vec<[Vec<i8>; 2]> = Vec::new();
    for ks in &stable.kept {
        let model = space.model(&ks.gamma).unwrap();
        let branch = sweep(&model, &s.sweep, &mut Silent);
        let pts: Vec<_> = branch
            .points
            .iter()
            .filter(|p| p.omega1 > LOOP.0 && p.omega1 < LOOP.1)
            .cloned()
            .collect();
        let hill = dualrub::stability::assess_path(&model, &pts).unwrap();
        assert!(
            hill.iter().any(|h| !h.stable),
            "γ = {:?}: the middle branch is unstable",
            ks.gamma
        );
        class.push([0, 1].map(|k| {
            let r = |p: &dualrub::continuation::BranchPoint| if k == 0 { p.r_h } else { p.r_l };
            nom.layouts[k]
                .curve_points(&ks.rho[k])
                .into_iter()
                .map(|q| {
                    if !(q.0 > LOOP.0 + 3.0 && q.0 < LOOP.1 - 3.0) {
                        return 1;
                    }
                    let i = (0..pts.len() - 1)
                        .min_by(|&a, &b| {
                            let d = |i: usize| {
                                seg_dist(
                                    q,
                                    (pts[i].omega1, r(&pts[i])),
                                    (pts[i + 1].omega1, r(&pts[i + 1])),
                                )
                            };
                            d(a).total_cmp(&d(b))
                        })
                        .unwrap();
                    match (hill[i].stable, hill[i + 1].stable) {
                        (true, true) => 1,
                        (false, false) => -1,
                        _ => 0,
                    }
                })
                .collect()
        }));
    }
    let mut excluded = [0usize; 2];
    let mut compared = 0usize;
    for k in 0..2 {
        let m = nom.layouts[k].len();
        for j in 0..m {
            // Over all: the plain min/max over every sample.
            let (lo, hi) = all
                .kept
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, ks| {
                    (a.0.min(ks.rho[k][j]), a.1.max(ks.rho[k][j]))
                });
            assert_eq!((all.envelope.lo[k][j], all.envelope.hi[k][j]), (lo, hi));
            if class.iter().any(|c| c[k][j] == 0) {
                continue;
            }
            compared += 1;
            let (lo, hi) = stable
                .kept
                .iter()
                .zip(&class)
                .filter(|(_, c)| c[k][j] == 1)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, (ks, _)| {
                    (a.0.min(ks.rho[k][j]), a.1.max(ks.rho[k][j]))
                });
            excluded[k] += class.iter().filter(|c| c[k][j] == -1).count();
            assert_eq!(
                (stable.envelope.lo[k][j], stable.envelope.hi[k][j]),
                (lo, hi),
                "rotor {k} angle sample {j}: the stable envelope is the min/max over the stable points"
            );
        }
        assert!(
            excluded[k] >= 3,
            "rotor {k}: {} middle-branch points left out",
            excluded[k]
        );
    }
    assert!(
        compared > nom.layouts[0].len(),
        "{compared} angle samples compared"
    );
    assert_eq!(all.envelope.excluded, [0, 0]);
    // The library counts at least the points the independent route finds
    // (it also leaves out the straddling ones on the unstable side).
    for k in 0..2 {
        assert!(
            stable.envelope.excluded[k] >= excluded[k],
            "{:?} {excluded:?}",
            stable.envelope.excluded
        );
    }
    // η is over the angles with a stable ISM sample only: against the
    // envelope over all as bounds, NaN exactly at the empty angles and
    // finite maxima elsewhere.
    for k in 0..2 {
        let e = ism::eta(
            "r",
            &all.envelope.bounds(k),
            &stable.envelope.lo[k],
            &stable.envelope.hi[k],
        );
        let empty = stable.envelope.empty_angles()[k];
        assert_eq!(e.eta_lo.iter().filter(|v| v.is_nan()).count(), empty);
        assert!(e.lower_max_percent.is_finite() && e.upper_max_percent.is_finite());
        eprintln!(
            "rotor {k}: {} points excluded, {empty} angles without a stable sample, max eta (all vs stable) {:.3} / {:.3} %",
            stable.envelope.excluded[k], e.lower_max_percent, e.upper_max_percent
        );
    }
}
