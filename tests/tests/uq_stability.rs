//! UQ bounds over stable solutions (issue #12) and guard-banded envelopes
//! from a UQ run (issue #13), checked against independent routes: the full
//! Hill analysis of every path point, and real sweeps (ISM samples) tested
//! against the exported envelope by the envelope's own polar check.

use dualrub::core::envelope::{check, Rotor, Verdict};
use dualrub::core::RotorParams;
use dualrub::envelope::band_from_uq;
use dualrub::pai::CURVES;
use dualrub::uq::ism::gamma_of;
use dualrub::uq::stable::{intervals, sample_coordinate, unstable_stretches};
use dualrub::uq::{self, IntervalModel, UqResult, UqSettings};

fn run_case(n: u32, include_unstable: bool) -> UqResult {
    let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(n).unwrap()).unwrap();
    let settings = UqSettings {
        include_unstable,
        ..UqSettings::default()
    };
    uq::run_uq(&space, &settings, &|_, _| {}).unwrap()
}

/// Case 2 once (default settings: bounds over stable solutions; also used
/// by the `ism` tests).
pub(crate) fn case2() -> &'static UqResult {
    static C: std::sync::OnceLock<UqResult> = std::sync::OnceLock::new();
    C.get_or_init(|| run_case(2, false))
}

/// The fold-segment verdicts of `unstable_stretches` against the Hill
/// analysis of every path point (`stability::assess_path`, exponents
/// followed point by point): on the nominal UQ sweep, every contact point
/// strictly inside a stretch (between the located folds of the hysteresis
/// loop, 1107.72 and 1114.24 rad/s) is unstable and every other point is
/// stable; and in the layout, exactly the angle samples between the two
/// fold coordinates are unstable.
#[test]
fn fold_segment_verdicts_agree_with_hill_at_every_path_point() {
    let res = case2();
    let nom = &res.nominal;
    let st = unstable_stretches(&nom.model, &nom.branch).unwrap();
    assert_eq!(
        st.len(),
        1,
        "one unstable stretch (the middle branch): {st:?}"
    );
    // The stretch runs between the two folds of the loop.
    let (a, b) = (st[0].from.0.min(st[0].to.0), st[0].from.0.max(st[0].to.0));
    assert!(
        (a - 1107.72).abs() < 0.05 && (b - 1114.24).abs() < 0.05,
        "{st:?}"
    );
    let hill = dualrub::stability::assess_path(&nom.model, &nom.branch.points).unwrap();
    let inside = |p: &dualrub::continuation::BranchPoint| {
        // By arc length between the folds bounding the stretch.
        let f: Vec<f64> = nom
            .branch
            .folds
            .iter()
            .filter(|f| (f.omega1 - a).abs() < 1e-9 || (f.omega1 - b).abs() < 1e-9)
            .map(|f| f.arc_length)
            .collect();
        f.len() == 2 && p.arc_length > f[0].min(f[1]) && p.arc_length < f[0].max(f[1])
    };
    let mut unstable = 0;
    for (p, h) in nom.branch.points.iter().zip(&hill) {
        assert_eq!(
            h.stable,
            !inside(p),
            "omega1 = {} r_h = {} max exponent {}",
            p.omega1,
            p.r_h,
            h.max_exponent
        );
        unstable += usize::from(!h.stable);
    }
    assert!(unstable >= 3, "{unstable} unstable path points");
    // In the r_h layout: the stretch is an interval of path coordinates
    // that holds some angle samples.
    let l = &nom.layouts[0];
    let iv = intervals(l, 0, &st, &nom.rho[0]).expect("both folds placed in a sector");
    let held = (0..l.len())
        .filter(|&j| {
            let g = sample_coordinate(l, j);
            g > iv[0].0 && g < iv[0].1
        })
        .count();
    assert!(held >= 3, "{held} r_h angle samples on the middle branch");
}

/// (ω, r_h) of the nominal's middle (unstable) branch at `omega`: the
/// r_h of the path segment between the two folds that spans `omega`.
fn middle_branch(res: &UqResult, omega: f64) -> f64 {
    let b = &res.nominal.branch;
    let folds: Vec<f64> = b
        .folds
        .iter()
        .filter(|f| f.omega1 > 1100.0 && f.omega1 < 1120.0)
        .map(|f| f.arc_length)
        .collect();
    assert_eq!(folds.len(), 2, "the loop's two folds");
    let (s0, s1) = (folds[0].min(folds[1]), folds[0].max(folds[1]));
    let mid: Vec<_> = b
        .points
        .iter()
        .filter(|p| p.arc_length > s0 && p.arc_length < s1)
        .collect();
    for w in mid.windows(2) {
        let (p, q) = (w[0], w[1]);
        if (p.omega1 - omega) * (q.omega1 - omega) <= 0.0 && p.omega1 != q.omega1 {
            return p.r_h + (q.r_h - p.r_h) * (omega - p.omega1) / (q.omega1 - p.omega1);
        }
    }
    panic!("no middle-branch segment spans {omega} rad/s");
}

/// Issue 12, "uq bounds and exported envelopes over stable solutions": the
/// case-2 rub envelope (exported from the default run) does not admit the
/// nominal's unstable middle branch at 1111 rad/s, while it admits both
/// stable branches there; the run with `include_unstable` (all solutions)
/// admits the middle branch. `uq.json` says which.
#[test]
fn stable_bounds_leave_out_the_middle_branch() {
    let res = case2();
    let m = res.stable.as_ref().expect("bounds over stable solutions");
    assert_eq!(m.method, "change-surrogate", "{m:?}");
    assert!(m.unstable[0] > 0 && m.constrained[0] > 0, "{m:?}");
    let doc = uq::output::uq_doc(res, Some(2), 0);
    assert_eq!(doc.bounds_over, "stable");
    let w = 1111.0;
    let r_mid = middle_branch(res, w);
    let band = band_from_uq(res, Rotor::Hp).unwrap();
    assert!(
        check(&band, w, r_mid) != Verdict::Inside,
        "middle branch r_h = {r_mid} at {w} rad/s admitted by the stable envelope"
    );
    // Both stable branches at 1111 rad/s (the nominal's path points on
    // either side of the loop, interpolated at w) are admitted.
    let pts = &res.nominal.branch.points;
    let mut admitted = 0;
    let mut branches = 0;
    for q in pts.windows(2) {
        let (p, s) = (&q[0], &q[1]);
        if (p.omega1 - w) * (s.omega1 - w) <= 0.0 && p.omega1 != s.omega1 {
            let r = p.r_h + (s.r_h - p.r_h) * (w - p.omega1) / (s.omega1 - p.omega1);
            if (r - r_mid).abs() > 1e-9 * r_mid {
                branches += 1;
                admitted += usize::from(check(&band, w, r) == Verdict::Inside);
            }
        }
    }
    assert_eq!((branches, admitted), (2, 2));
    let all = run_case(2, true);
    assert!(all.stable.is_none());
    assert_eq!(uq::output::uq_doc(&all, Some(2), 0).bounds_over, "all");
    let band_all = band_from_uq(&all, Rotor::Hp).unwrap();
    assert_eq!(check(&band_all, w, r_mid), Verdict::Inside);
}

/// Issue 13, "guard-banded envelopes": every one of the 21 ISM samples of
/// case 2 (real sweeps at γ = −1 + 2k/20, not fitted to), at every angle
/// sample where it is stable, lies inside the exported rub envelope of its
/// rotor (the envelope's polar check on the sample's (ω, r)); the guard
/// band it is widened by is the verified error (positive).
#[test]
fn case_2_ism_samples_lie_inside_the_guard_banded_envelope() {
    let res = case2();
    let g = uq::guard_band_rho(res).expect("verified run");
    let space = &res.space;
    let nom = &res.nominal;
    for k in 0..2 {
        assert!(g[k] > 0.0, "{g:?}");
    }
    let bands = [
        band_from_uq(res, Rotor::Hp).unwrap(),
        band_from_uq(res, Rotor::Lp).unwrap(),
    ];
    let m = 21;
    let mut checked = 0;
    // The 21 sweeps in parallel (the library's runner): run one after the
    // other they were this binary's longest test, alone at the end of CI's
    // test run.
    let gammas: Vec<Vec<f64>> = (0..m).map(|i| gamma_of(i, 1, m)).collect();
    let samples = uq::run_samples_assessed(
        space,
        nom,
        &UqSettings::default().sweep,
        &gammas,
        &|_| {},
        true,
    )
    .unwrap();
    for (gamma, s) in gammas.iter().zip(&samples) {
        for k in 0..2 {
            let l = &nom.layouts[k];
            let iv = intervals(l, k, s.unstable.as_ref().unwrap(), &s.rho[k]).unwrap();
            let unstable = uq::stable::unstable_samples(l, &iv);
            for j in 0..l.len() {
                if unstable[j] {
                    continue;
                }
                let (w, r) = l.to_cartesian(j, s.rho[k][j]);
                let v = check(&bands[k], w, r);
                assert_eq!(
                    v,
                    Verdict::Inside,
                    "{:?} sample gamma = {gamma:?}, angle sample {j}: ({w}, {r})",
                    CURVES[k]
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "{checked}");
}

/// Issue 13, the steep drops of the stable-only ρ max in polar sector 3 of
/// r_h (case 2, at α ≈ 0.15 and ≈ 0.4 rad): they are the fold tips, not an
/// artefact of the stable-part restriction. Every collocation sample's two
/// folds (the ends of its unstable stretch, root-solved on its own path,
/// independent of the surrogates) are limits of stable solutions, so the
/// guard-banded envelope over stable solutions holds them; and the upper
/// folds of the box lie within 0.03 rad of one ray of that sector (the
/// locus of the fold tips runs almost radially, so the bound follows it as
/// a near-vertical step in ρ(α)).
#[test]
fn stable_bounds_follow_the_fold_tips_of_the_samples() {
    let res = case2();
    let nom = &res.nominal;
    let bands = [
        band_from_uq(res, Rotor::Hp).unwrap(),
        band_from_uq(res, Rotor::Lp).unwrap(),
    ];
    let l = &nom.layouts[0];
    let mut upper = Vec::new();
    let mut checked = 0;
    for s in &res.samples {
        let st = s.unstable.as_ref().unwrap();
        assert_eq!(st.len(), 1, "{st:?}");
        for (i, p) in [st[0].from, st[0].to].into_iter().enumerate() {
            for (k, r) in [(0, p.2), (1, p.1)] {
                assert_eq!(
                    check(&bands[k], p.0, r),
                    Verdict::Inside,
                    "{:?} fold at ({}, {r})",
                    CURVES[k],
                    p.0
                );
                checked += 1;
            }
            if i == 0 {
                upper.push(l.to_polar(3, p.0, p.2));
            }
        }
    }
    assert_eq!(checked, 4 * res.samples.len());
    let (a_min, a_max) = upper
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |m, u| {
            (m.0.min(u.0), m.1.max(u.0))
        });
    let (r_min, r_max) = upper
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |m, u| {
            (m.0.min(u.1), m.1.max(u.1))
        });
    eprintln!("upper folds: alpha {a_min:.4}..{a_max:.4} rad, rho {r_min:.2}..{r_max:.2}");
    // Measured: α 0.382..0.399 rad over ρ 35.5..65.7 rad/s. 0.03 rad
    // (19 angle samples) leaves room for a different sample set; the
    // samples' ρ span (> 20 rad/s) is what makes the step steep.
    assert!(a_max - a_min < 0.03 && r_max - r_min > 20.0);
}
