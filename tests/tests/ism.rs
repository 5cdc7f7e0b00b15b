//! ISM with a checkpoint: a staged (interrupted) run resumes with no sample
//! computed twice and none lost, and gives the same envelope as one
//! uninterrupted run. ISM over stable solutions (issue #12): the envelope
//! leaves out the samples' unstable points, checked against the Hill
//! verdict of every path point of each sample's own sweep.

use dualrub::core::RotorParams;
use dualrub::uq::ism::{self, IsmSettings};
use dualrub::uq::{self, IntervalModel, UqSettings};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The ISM of `m` samples per variable on `nom`'s layouts, without a
/// checkpoint or progress (the plain run several test files compare with).
pub(crate) fn plain_ism(
    space: &IntervalModel,
    nom: &uq::Nominal,
    sweep: &dualrub::continuation::SweepSettings,
    m: usize,
) -> ism::IsmResult {
    let settings = IsmSettings {
        samples: m,
        ..IsmSettings::default()
    };
    ism::run_ism(space, nom, sweep, &settings, &|_, _| {}).unwrap()
}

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
    let fresh = plain_ism(&space, &nom, &s.sweep, 3);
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

/// The loop of the hysteresis (all e1 of case 2: 1099–1129 rad/s) with a
/// margin: no sample has a fold outside it.
const LOOP: (f64, f64) = (1090.0, 1140.0);

/// Per rotor, per angle sample of ISM sample `ks`: +1 stable (or outside
/// [`LOOP`] ± 3 rad/s), −1 unstable, 0 straddling a change, by the Hill
/// verdict of every path point of the sample's own sweep inside [`LOOP`]
/// (`stability::assess_path`, exponents followed point by point, not the
/// fold-segment rule the ISM uses), each angle sample's point of the
/// sample's curve assigned to its nearest path segment: both ends unstable
/// is the middle branch, both stable a stable branch, mixed a change
/// (a fold, between two path points).
fn hill_class(
    space: &IntervalModel,
    nom: &uq::Nominal,
    sweep_settings: &dualrub::continuation::SweepSettings,
    ks: &ism::KeptSample,
) -> [Vec<i8>; 2] {
    use dualrub::continuation::{sweep, Silent};
    let model = space.model(&ks.gamma).unwrap();
    let branch = sweep(&model, sweep_settings, &mut Silent);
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
    [0, 1].map(|k| {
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
    })
}

/// Case 2 (e1 ± 10 %), ISM at γ = −1, 0, 1, over stable solutions (the
/// default: the surrogate run's bounds over stable solutions) and over all
/// (the nominal not assessed, as `--include-unstable`).
///
/// Independent route: each sample's own per-point Hill verdicts
/// ([`hill_class`]); a point straddling a change is left out of the
/// comparison. At every angle sample with no straddling point
/// the stable envelope is exactly the min/max over the stable points (±∞
/// when none), and the envelope over all is the plain min/max over every
/// sample (the behaviour before stability was assessed).
#[test]
fn default_ism_is_over_stable_solutions_and_include_unstable_over_all() {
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
    let class: Vec<[Vec<i8>; 2]> = stable
        .kept
        .iter()
        .map(|ks| hill_class(&space, nom, &s.sweep, ks))
        .collect();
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

/// Case 2 as `dualrub ism --case 2 --samples 7` runs it: the default
/// surrogate run (bounds over stable solutions; shared with the
/// `uq_stability` tests, which use the same settings) and the 7-sample ISM
/// over its nominal, over stable solutions.
struct Case2Ism {
    space: IntervalModel,
    stable: ism::IsmResult,
}

fn case2_ism() -> &'static Case2Ism {
    static C: std::sync::OnceLock<Case2Ism> = std::sync::OnceLock::new();
    C.get_or_init(|| {
        let res = crate::uq_stability::case2();
        let stable = plain_ism(&res.space, &res.nominal, &UqSettings::default().sweep, 7);
        Case2Ism {
            space: res.space.clone(),
            stable,
        }
    })
}

/// Issue 12: the default (stable) ISM's η is as meaningful as the ISM over
/// all solutions: ≤ 0.5 % for both rotors and bounds (the issue-13
/// accuracy target; over all solutions case 2 gives 0.14 % / 0.09 % r_h
/// and 0.19 % / 0.09 % r_l at 21 samples), with the stability-boundary
/// angle samples (some ISM samples stable there, others not) left out and
/// checked by containment instead.
///
/// Independent routes: (1) the envelope over all solutions, the plain
/// min/max over every sample (what `--include-unstable` gives, asserted by
/// `default_ism_is_over_stable_solutions_and_include_unstable_over_all`):
/// at every angle sample that keeps its η the stable envelope is that
/// envelope exactly (every sample is stable there), so no stability effect
/// hides in η; (2) the end samples' (e1 ± 10 %) own per-point Hill verdicts
/// ([`hill_class`]): wherever a point is clearly on a stable or the
/// unstable branch, the ISM's mask for it agrees, so the boundary angles
/// (where the masks of the samples differ) are where their verdicts do.
#[test]
fn stable_ism_eta_leaves_out_only_the_stability_boundary() {
    let c = case2_ism();
    let (res, stable) = (crate::uq_stability::case2(), &c.stable);
    assert!(stable.over_stable && res.stable.is_some());
    let eta = ism::eta_reports(res, stable);
    let n = stable.kept.len();
    assert_eq!(n, 7);
    for (k, e) in eta.iter().enumerate() {
        eprintln!(
            "{}: eta {:.4} / {:.4} %, outside {:.4} %; boundary {:?}",
            e.rotor, e.lower_max_percent, e.upper_max_percent, e.max_outside_percent, e.boundary
        );
        // The issue-13 accuracy target (0.5 %), as the ISM over all solutions.
        assert!(
            e.lower_max_percent <= 0.5 && e.upper_max_percent <= 0.5,
            "{}: {:.4} / {:.4} %",
            e.rotor,
            e.lower_max_percent,
            e.upper_max_percent
        );
        let b = &e.boundary;
        assert!(
            b.angles > 0,
            "{}: the loop's fold tips lie in the box",
            e.rotor
        );
        // The boundary angles, by the masks of the samples themselves.
        let mut boundary = 0;
        for j in 0..e.on_boundary.len() {
            let u = stable
                .kept
                .iter()
                .filter(|s| s.unstable[k].as_ref().is_some_and(|u| u[j]))
                .count();
            assert_eq!(u, stable.envelope.unstable_at[k][j] as usize);
            assert_eq!(e.on_boundary[j], u > 0 && u < n, "rotor {k} angle {j}");
            boundary += usize::from(e.on_boundary[j]);
            // (1) against the envelope over all solutions.
            let (lo, hi) = stable
                .kept
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, s| {
                    (a.0.min(s.rho[k][j]), a.1.max(s.rho[k][j]))
                });
            let same = stable.envelope.lo[k][j] == lo && stable.envelope.hi[k][j] == hi;
            if u == 0 {
                assert!(same, "rotor {k} angle {j}: every sample stable");
                assert!(e.eta_lo[j].is_finite() && e.eta_hi[j].is_finite());
            } else {
                assert!(e.eta_lo[j].is_nan() && e.eta_hi[j].is_nan());
            }
        }
        assert_eq!(boundary, b.angles);
        assert_eq!(
            b.angle_ranges
                .iter()
                .map(|r| r[1] - r[0] + 1)
                .sum::<usize>(),
            b.angles
        );
        // Where: the hysteresis loops of the box (folds 1099–1129 rad/s).
        for w in &b.omega1_ranges {
            assert!(w[0] > LOOP.0 && w[1] < LOOP.1, "{w:?}");
        }
        // What is checked there instead: containment within the
        // surrogate's accuracy target (0.5 %, as η: the response
        // surrogate's own error, 0.19 % r_l at the second peak's fold).
        assert!(b.max_outside_percent <= 0.5, "{b:?}");
        // The amplitude difference at the same speed stays a few tenths
        // of a percent where the pointwise ratio reaches 85 %: it shrinks
        // with the sample spacing (measured 1.50 % at 7 and 0.66 % at 21
        // samples, r_l), so 2 % at 7 samples.
        assert!(b.amplitude_rel_max_percent <= 2.0, "{b:?}");
        // A stable ISM sample where the bounds claim no stable solution
        // (a miss of their stable mask) is counted, by the samples' masks.
        let mask = &res.stable.as_ref().unwrap().stable[k];
        let misses = (0..mask.len())
            .filter(|&j| !mask[j] && (stable.envelope.unstable_at[k][j] as usize) < n)
            .count();
        assert_eq!(b.stable_without_bounds, misses);
    }
    // (2) The ISM's per-sample masks against the end samples' own Hill
    // verdicts, where these are clear.
    let mut checked = 0;
    for ks in stable.kept.iter().filter(|s| s.gamma[0].abs() == 1.0) {
        let class = hill_class(&c.space, &res.nominal, &UqSettings::default().sweep, ks);
        for k in 0..2 {
            for (j, &cl) in class[k].iter().enumerate() {
                let u = ks.unstable[k].as_ref().is_some_and(|u| u[j]);
                if cl != 0 {
                    assert_eq!(u, cl < 0, "γ = {:?} rotor {k} angle {j}", ks.gamma);
                    checked += usize::from(cl < 0);
                }
            }
        }
    }
    assert!(checked > 50, "{checked} unstable points checked");
}
