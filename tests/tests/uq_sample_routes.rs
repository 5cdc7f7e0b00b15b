//! Issue 13 (time): the two cheaper routes of a UQ sample agree with the
//! full ones.
//!
//! 1. UQ and ISM samples search folds between the path points only
//!    ([`FoldScan::PathPoints`], `dualrub::uq::uq_sweep_settings`) instead
//!    of separating every contact event of a step near a fold
//!    ([`FoldScan::Events`], the default sweep). The path points are the
//!    same in both (the scan only adds sample points between them), so the
//!    check is on what the scan decides: the folds. At box corners and
//!    interior points of the cases whose folds move most (e1, δ, the
//!    three-variable case 8), both scans must find the same folds, of the
//!    same kind, at the same place.
//! 2. Each segment's Hill verdict starts its families from the nominal's
//!    tracker of the same segment (`stable::unstable_stretches_from`)
//!    instead of the contact homotopy from the linear eigenvalues: at the
//!    same samples the unstable stretches must be those of the homotopy
//!    route, and the seeds must actually have been taken.

use dualrub::continuation::{sweep, FoldScan, Silent};
use dualrub::core::RotorParams;
use dualrub::uq::stable::{unstable_stretches, unstable_stretches_from};
use dualrub::uq::{self, IntervalModel};

/// Folds of one sample under both scans: same count and kinds, same place;
/// and the seeded verdicts equal the homotopy's.
fn same_folds(case: u32, gamma: &[f64]) {
    let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(case).unwrap()).unwrap();
    let model = space.model(gamma).unwrap();
    let coarse = uq::uq_sweep_settings();
    assert_eq!(coarse.fold_scan(), FoldScan::PathPoints);
    let fine = coarse.clone().with_fold_scan(FoldScan::Events);
    let a = sweep(&model, &coarse, &mut Silent);
    let b = sweep(&model, &fine, &mut Silent);
    assert!(a.termination.is_success() && b.termination.is_success());
    // The scan adds no path points: the paths are identical.
    assert_eq!(a.points.len(), b.points.len(), "case {case} {gamma:?}");
    for (p, q) in a.points.iter().zip(&b.points) {
        assert_eq!(
            p.omega1, q.omega1,
            "case {case} {gamma:?}: path point moved"
        );
    }
    let list = |f: &[dualrub::continuation::Fold]| {
        f.iter().map(|f| (f.omega1, f.kind)).collect::<Vec<_>>()
    };
    assert_eq!(
        a.folds.len(),
        b.folds.len(),
        "case {case} {gamma:?}: path-point scan {:?}, event scan {:?}",
        list(&a.folds),
        list(&b.folds)
    );
    for (f, g) in a.folds.iter().zip(&b.folds) {
        assert_eq!(f.kind, g.kind, "case {case} {gamma:?}");
        // Both are root solves of dω1/ds = 0 on the same path
        // (`locate_fold`: |dω1/ds| ≤ 1e-11, or a bracket of 1e-12 in arc
        // length where dω1/ds crosses zero at a contact event), from
        // different brackets. Where the fold is near-degenerate the path
        // runs almost parallel to the r axis and the root is not unique:
        // at case 8's corner [-1, 1, -1] dω1/ds stays within ±3e-11 over an
        // arc of 4.2e-3, and the two scans settle 5.6e-5 rad/s (5e-8
        // relative) apart on it. Since ω1 is stationary there, the
        // fold speed is still well determined: 1e-6 relative is the
        // accuracy the nominal's bounds are held to (issue 13), and
        // 0.7 rad/s is case 8's guard band.
        assert!(
            (f.omega1 - g.omega1).abs() <= 1e-6 * g.omega1,
            "case {case} {gamma:?}: fold at {} (path points) vs {} (events)",
            f.omega1,
            g.omega1
        );
        // The path-point scan's fold is a root to the locator's precision
        // (1e-11; the event scan's own fold at case 8's corner is
        // bracket-limited at 3.2e-11), not a corner.
        assert!(
            f.residual_slope <= 1e-10 && !f.corner,
            "case {case} {gamma:?}: {f:?}"
        );
    }
    // The verdicts: the nominal's segment trackers as the starts, against
    // the contact homotopy at every segment. The stretches are built from
    // the located folds, so equal verdicts give bit-equal stretches.
    let nominal = space.model(&vec![0.0; gamma.len()]).unwrap();
    let nom_branch = sweep(&nominal, &coarse, &mut Silent);
    let (_, seeds) = unstable_stretches_from(&nominal, &nom_branch, None).unwrap();
    let (seeded, record) = unstable_stretches_from(&model, &a, Some(&seeds)).unwrap();
    let homotopy = unstable_stretches(&model, &a).unwrap();
    assert_eq!(seeded, homotopy, "case {case} {gamma:?}");
    assert!(
        !homotopy.is_empty(),
        "case {case} {gamma:?}: no unstable stretch to decide"
    );
    // The three contact verdicts (the first peak, the second peak's
    // branches outside the folds; the middle one is the saddle test) follow
    // the nominal's families: all three at every sample here but case 8's
    // corner [−1, 1, −1], where one start is rejected and the homotopy
    // decides. A test whose seeds were all rejected would compare the
    // homotopy with itself.
    assert!(
        record.seeded() >= 2,
        "case {case} {gamma:?}: {} seeded",
        record.seeded()
    );
}

#[test]
fn case_2_corners_and_centre_have_the_same_folds_and_verdicts_on_both_routes() {
    for g in [-1.0, -0.5, 0.3, 1.0] {
        same_folds(2, &[g]);
    }
}

#[test]
fn case_6_corners_and_centres_have_the_same_folds_and_verdicts_on_both_routes() {
    for g in [-1.0, -0.5, 0.5, 1.0] {
        same_folds(6, &[g]);
    }
}

#[test]
fn case_8_corners_have_the_same_folds_and_verdicts_on_both_routes() {
    for g in [[-1.0, 1.0, -1.0], [1.0, -1.0, 1.0], [1.0, 1.0, 1.0]] {
        same_folds(8, &g);
    }
}
