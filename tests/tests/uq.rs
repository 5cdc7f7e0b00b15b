//! Interval UQ (Chebyshev collocation surrogate) against the interval
//! scanning method, the paper's qualitative findings, and bad input.

use dualrub::core::{Field, RotorParams};
use dualrub::pai::{curve_name, CURVES};
use dualrub::uq::chebyshev::{collocation_points, Basis, Surrogate};
use dualrub::uq::ism;
use dualrub::uq::{self, IntervalModel, Uncertain, UqResult, UqSettings};
use dualrub::HostError;

use crate::uq_accuracy::one_variable;
use nalgebra::DMatrix;

fn run(vars: Vec<Uncertain>) -> UqResult {
    let space = IntervalModel::new(RotorParams::REFERENCE, vars).unwrap();
    uq::run_uq(&space, &UqSettings::default(), &|_, _| {}).unwrap()
}

fn run_case(n: u32) -> UqResult {
    run(uq::case(n).unwrap())
}

/// The tolerance of the shared case-2 run (order only, used by the
/// qualitative tests below).
const CASE2_TOL: f64 = 0.7;

/// Case 2 with the default settings and `--tol 0.7 %`, computed once for
/// the tests that look at it (the qualitative ones).
fn case2() -> &'static UqResult {
    static C2: std::sync::OnceLock<UqResult> = std::sync::OnceLock::new();
    C2.get_or_init(|| {
        let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(2).unwrap()).unwrap();
        let s = UqSettings {
            tol: Some(CASE2_TOL),
            split: false,
            ..UqSettings::default()
        };
        uq::run_uq(&space, &s, &|_, _| {}).unwrap()
    })
}

/// The tolerance of the order-refinement test: between case 1's first
/// round's verified error (0.544 %, q = 4) and its second's (0.348 %,
/// q = 5), so that one refinement is needed and suffices. (Case 2's η at
/// the knee where contact on the first peak ends stays at 0.385–0.392 %
/// from q = 4 to 11: a kink that a higher order does not resolve, only
/// splitting does.)
const ORDER_TOL: f64 = 0.45;

/// Issue 13, "adaptivity": case 1's first round (q = 4) misses the
/// tolerance, the second (q = 5, the 10 sweeps of q = 4 kept and 12 new
/// ones) meets it, and the run stops there. The verified error is checked
/// by fresh real sweeps at three points in neither the collocation nor the
/// verification set.
#[test]
fn adaptivity_raises_the_order_until_the_tolerance_holds() {
    let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(1).unwrap()).unwrap();
    // Order only (`--no-split`): the refinement this test is about
    // (splitting: `one_variable_cases_against_ism_21_and_the_verification_set`).
    let s = UqSettings {
        tol: Some(ORDER_TOL),
        split: false,
        ..UqSettings::default()
    };
    let r = &uq::run_uq(&space, &s, &|_, _| {}).unwrap();
    let a = &r.adaptivity;
    eprintln!("{a:#?}");
    assert_eq!(a.tol_percent, Some(ORDER_TOL));
    assert!(a.rounds.len() >= 2, "{a:?}");
    let first = a.rounds[0].error_percent.unwrap();
    let last = a.rounds.last().unwrap().error_percent.unwrap();
    assert!(
        first > ORDER_TOL,
        "the first round must need refining: {a:?}"
    );
    assert!(
        last <= ORDER_TOL && a.tolerance_met && !a.budget_exhausted,
        "{a:?}"
    );
    assert_eq!(a.chosen_round, a.rounds.len() - 1);
    assert_eq!((a.rounds[0].order, a.rounds[0].sweeps), (4, 10));
    assert_eq!(r.order, a.final_order);
    assert_eq!(r.order, 4 + a.rounds.len() - 1);
    // Every round keeps the earlier sweeps: the result is fitted to all.
    assert_eq!(r.points.len(), a.rounds.last().unwrap().sweeps);
    assert_eq!(
        r.points.len(),
        a.rounds.iter().map(|x| x.new_sweeps).sum::<usize>()
    );
    assert!(r.points.len() <= a.budget_sweeps);
    // The reported verified error is the verification's.
    let v = r.verification.as_ref().unwrap();
    assert_eq!(uq::adapt::verified_error(v), last);
    // Fresh sweeps: the surrogate's error there, both metrics, both
    // rotors, within twice the tolerance (the verification set is a finite
    // sample of the box, so its maximum estimates the error; 2x bounds how
    // far that estimate may be off at a point it did not see).
    let fresh = vec![vec![-0.9], vec![0.35], vec![0.8]];
    let fs = uq::run_samples_assessed(
        &r.space,
        &r.nominal,
        &UqSettings::default().sweep,
        &fresh,
        &|_| {},
        false,
    )
    .unwrap();
    for k in 0..2 {
        let rhos: Vec<&[f64]> = fs.iter().map(|s| s.rho[k].as_slice()).collect();
        let l = &r.nominal.layouts[k];
        let e = uq::verify::rotor_error(
            k,
            l,
            &r.piecewise.rotor(k),
            &r.bounds[k],
            &fresh,
            &rhos,
            &[],
        );
        eprintln!(
            "fresh {}: eta {:.4} % at {:?}, amplitude {:.4} % at {:?}",
            e.rotor, e.eta_max_percent, e.eta_at, e.amplitude_rel_max_percent, e.amplitude_rel_at
        );
        assert!(
            e.eta_max_percent <= 2.0 * ORDER_TOL && e.amplitude_rel_max_percent <= 2.0 * ORDER_TOL,
            "{e:?}"
        );
    }
}

#[test]
fn surrogate_recovers_a_known_polynomial_and_its_exact_extremes() {
    // ρ(γ) = 1 + γ1 γ2 + γ3³ (and a second output 2 − γ1² + 0.5 γ2).
    let f = |g: &[f64]| 1.0 + g[0] * g[1] + g[2].powi(3);
    let h = |g: &[f64]| 2.0 - g[0] * g[0] + 0.5 * g[1];
    for q in [3, 4] {
        let basis = Basis::new(3, q).unwrap();
        let pts = collocation_points(&basis, 1);
        assert_eq!(pts.len(), 2 * basis.len());
        let vals = DMatrix::from_fn(
            pts.len(),
            2,
            |i, j| if j == 0 { f(&pts[i]) } else { h(&pts[i]) },
        );
        let s = Surrogate::fit(&basis, &pts, &vals).unwrap();
        for g in [[0.3, -0.7, 0.9], [-1.0, 1.0, -1.0], [0.0, 0.0, 0.0]] {
            assert!((s.eval_one(0, &g) - f(&g)).abs() < 1e-12);
            assert!((s.eval_one(1, &g) - h(&g)).abs() < 1e-12);
        }
        assert!(s.rms_residual.iter().all(|r| *r < 1e-12));
        let (lo, hi) = s.bounds();
        assert!(
            (lo[0] + 1.0).abs() < 1e-12 && (hi[0] - 3.0).abs() < 1e-12,
            "{lo:?} {hi:?}"
        );
        assert!(
            (lo[1] - 0.5).abs() < 1e-12 && (hi[1] - 2.5).abs() < 1e-12,
            "{lo:?} {hi:?}"
        );
    }
    // An interior extremum, 1-D and 2-D: (γ − 0.3)², (γ1 − 0.2)² + (γ2 + 0.4)².
    let b1 = Basis::new(1, 4).unwrap();
    let p1 = collocation_points(&b1, 0);
    let v1 = DMatrix::from_fn(p1.len(), 1, |i, _| (p1[i][0] - 0.3).powi(2));
    let (lo, hi) = Surrogate::fit(&b1, &p1, &v1).unwrap().bounds();
    assert!(
        lo[0].abs() < 1e-14 && (hi[0] - 1.69).abs() < 1e-12,
        "{lo:?} {hi:?}"
    );
    let b2 = Basis::new(2, 4).unwrap();
    let p2 = collocation_points(&b2, 0);
    let v2 = DMatrix::from_fn(p2.len(), 1, |i, _| {
        (p2[i][0] - 0.2).powi(2) + (p2[i][1] + 0.4).powi(2)
    });
    let (lo, hi) = Surrogate::fit(&b2, &p2, &v2).unwrap().bounds();
    assert!(
        lo[0].abs() < 1e-13 && (hi[0] - (1.44 + 1.96)).abs() < 1e-12,
        "{lo:?} {hi:?}"
    );
}

#[test]
fn case_2_surrogate_against_ism_21() {
    let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(2).unwrap()).unwrap();
    // The ISM envelope is over every solution of its sweeps: compared with
    // the surrogate bounds over all solutions (not the default stable ones).
    let s = UqSettings {
        include_unstable: true,
        ..UqSettings::default()
    };
    // No verification set: this is about the surrogate against the ISM.
    let s = UqSettings { verify: None, ..s };
    let r = uq::run_uq(&space, &s, &|_, _| {}).unwrap();
    assert_eq!((r.order, r.points.len()), (4, 10));
    // The ISM of 21 samples over all solutions, swept once for the case-2
    // tests (`one_variable`) on the same layouts (the same nominal).
    let o = one_variable(2);
    assert_eq!(o.grid.len(), 21);
    for k in 0..2 {
        let (a, b) = (&r.nominal.layouts[k], &o.run.nominal.layouts[k]);
        assert!(a.len() == b.len() && a.r0 == b.r0);
        assert!(a
            .parts
            .iter()
            .zip(&b.parts)
            .all(|(p, q)| p.omega0 == q.omega0));
    }
    for (k, rotor) in CURVES.iter().enumerate() {
        let rhos: Vec<Vec<f64>> = o.ism.iter().map(|s| s.rho[k].clone()).collect();
        let (lo, hi) = uq::chebyshev::envelope_of(&rhos);
        let e = ism::eta(curve_name(*rotor), &r.bounds[k], &lo, &hi);
        eprintln!(
            "case 2 {}: max eta lower {:.4} % (sample {}), upper {:.4} % (sample {}), outside {:.4} %",
            e.rotor, e.lower_max_percent, e.lower_index, e.upper_max_percent, e.upper_index, e.max_outside_percent
        );
        assert!(
            e.lower_max_percent <= 0.5 && e.upper_max_percent <= 0.5,
            "{e:?}"
        );
        // Enclosure: every ISM sample curve within the bounds (to the tolerance).
        for (g, s) in o.grid.iter().zip(&o.ism) {
            for j in 0..s.rho[k].len() {
                let (lo, hi, v) = (r.bounds[k].rho_lo[j], r.bounds[k].rho_hi[j], s.rho[k][j]);
                assert!(
                    v >= lo * (1.0 - 0.005) && v <= hi * (1.0 + 0.005),
                    "{} sample {g:?} j {j}",
                    e.rotor,
                );
            }
        }
    }
}

#[test]
#[ignore = "long (441 ISM sweeps); the CI runs the 7 x 7 grid (two_variable_case_against_ism_7_by_7): cargo test -p dualrub-tests --test suite -- --ignored uq::two_variable_case_against_ism_21_by_21"]
fn two_variable_case_against_ism_21_by_21() {
    two_variable_case_against_ism(21);
}

/// [`two_variable_case_against_ism_21_by_21`] on a 7 × 7 grid (49 sweeps
/// instead of 441, for the CI's time budget): the same claim, η ≤ 1 %,
/// against a coarser envelope.
#[test]
fn two_variable_case_against_ism_7_by_7() {
    two_variable_case_against_ism(7);
}

fn two_variable_case_against_ism(m: usize) {
    // e1 ± 5 %, e2 ± 5 % (case 9 without the clearance): m² ISM sweeps.
    let vars = vec![
        Uncertain::parse("e1=5%").unwrap(),
        Uncertain::parse("e2=5%").unwrap(),
    ];
    let space = IntervalModel::new(RotorParams::REFERENCE, vars).unwrap();
    // Over all solutions, as the ISM envelope.
    let s = UqSettings {
        include_unstable: true,
        ..UqSettings::default()
    };
    let r = uq::run_uq(&space, &s, &|_, _| {}).unwrap();
    assert_eq!((r.order, r.points.len()), (4, 30));
    let i = crate::ism::plain_ism(&space, &r.nominal, &s.sweep, m);
    assert_eq!(i.total, m * m);
    for (k, rotor) in CURVES.iter().enumerate() {
        let e = ism::eta(
            curve_name(*rotor),
            &r.bounds[k],
            &i.envelope.lo[k],
            &i.envelope.hi[k],
        );
        eprintln!(
            "e1, e2 ±5 % (ISM {m}x{m}) {}: max eta lower {:.4} % (sample {}), upper {:.4} % (sample {}), outside {:.4} %",
            e.rotor, e.lower_max_percent, e.lower_index, e.upper_max_percent, e.upper_index, e.max_outside_percent
        );
        assert!(
            e.lower_max_percent <= 1.0 && e.upper_max_percent <= 1.0,
            "{e:?}"
        );
    }
}

/// Largest band width (ρ_hi − ρ_lo)/A [m] over the angle samples of a part.
fn width(r: &UqResult, rotor: usize, part: usize) -> f64 {
    let l = &r.nominal.layouts[rotor];
    let p = &l.parts[part];
    (p.offset..p.offset + p.samples)
        .map(|j| (r.bounds[rotor].rho_hi[j] - r.bounds[rotor].rho_lo[j]) / l.a_scale)
        .fold(0.0, f64::max)
}

#[test]
fn imbalance_cases_widen_their_own_peak() {
    // Parts: 0 start, 1 first peak, 2 between, 3 second peak, 4 end.
    // e2 (HP): mainly the first peak (the shared adaptive run over all
    // solutions, `one_variable`).
    let c1 = &one_variable(1).run;
    let c2 = case2(); // e1 (LP): mainly the second peak
    for k in 0..2 {
        let (a1, b1) = (width(c1, k, 1), width(c1, k, 3));
        let (a2, b2) = (width(c2, k, 1), width(c2, k, 3));
        eprintln!("rotor {k}: case 1 peaks {a1:.3e} {b1:.3e} m; case 2 peaks {a2:.3e} {b2:.3e} m");
        assert!(a1 > 1.5 * b1, "case 1 widens mainly the first peak");
        assert!(b2 > 3.0 * a2, "case 2 widens mainly the second peak");
    }
}

#[test]
fn contact_parameters_change_nothing_outside_the_rub_bands() {
    for n in [5, 6, 7] {
        // Over stable solutions (the default). The check classifies an
        // angle sample by the speeds of its two bound points; near a fold
        // the stable bounds can come from the edge of the box alone
        // (γ beyond the outermost collocation point), whose rub band
        // reaches further: the union below holds the box corners' too.
        let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(n).unwrap()).unwrap();
        let settings = UqSettings::default();
        let r = uq::run_uq(&space, &settings, &|_, _| {}).unwrap();
        eprintln!("case {n}: origins note: {:?}", r.nominal.origins_note);
        let corners: Vec<uq::SampleResult> = [-1.0, 1.0]
            .iter()
            .map(|&g| {
                uq::sample_sweep_assessed(&space, &r.nominal, &settings.sweep, &[g], false).unwrap()
            })
            .collect();
        // Union of every collocation sample's and corner's rub bands.
        let bands = ism::merge_bands(
            r.samples
                .iter()
                .chain(&corners)
                .flat_map(|s| s.rub_bands.iter().copied())
                .collect(),
        );
        let inside = |w: f64| bands.iter().any(|b| w >= b.0 - 1e-6 && w <= b.1 + 1e-6);
        let mut checked = 0;
        for k in 0..2 {
            let l = &r.nominal.layouts[k];
            let (lo, hi) = r.bounds[k].cartesian(l);
            for j in 0..l.len() {
                if inside(lo[j].0) || inside(hi[j].0) {
                    continue;
                }
                let (a, b) = (r.bounds[k].rho_lo[j], r.bounds[k].rho_hi[j]);
                assert!(
                    (b - a) <= 1e-9 * b.abs(),
                    "case {n} rotor {k} sample {j}: {a} {b}"
                );
                checked += 1;
            }
        }
        eprintln!("case {n}: {checked} angle samples outside the rub bands {bands:?}");
        assert!(checked > 8000, "{checked}");
        // Inside the rub bands they do change something.
        assert!(width(&r, 0, 3) > 1e-7);
    }
}

/// The ω-interval between the last turn back and the turn forward after it
/// (the hysteresis band) of a polyline in path order.
fn hysteresis(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    let mut back = None;
    let mut fwd = None;
    for i in 1..pts.len().saturating_sub(1) {
        let (a, b, c) = (pts[i - 1].0, pts[i].0, pts[i + 1].0);
        if b > a && b >= c {
            back = Some(b);
            fwd = None;
        } else if b < a && b <= c && back.is_some() && fwd.is_none() {
            fwd = Some(b);
        }
    }
    Some((fwd?, back?))
}

#[test]
fn speed_ratio_uncertainty_widens_the_hysteresis_band() {
    let r = run_case(4);
    let l = &r.nominal.layouts[0];
    let p = &l.parts[3];
    let part = |pts: &[(f64, f64)]| pts[p.offset..p.offset + p.samples].to_vec();
    let nominal = hysteresis(&part(&l.curve_points(&r.nominal.rho[0]))).unwrap();
    // Union of the samples' hysteresis bands.
    let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &r.samples {
        if let Some(h) = hysteresis(&part(&l.curve_points(&s.rho[0]))) {
            a = a.min(h.0);
            b = b.max(h.1);
        }
    }
    let c2 = case2();
    let (mut a2, mut b2) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &c2.samples {
        if let Some(h) = hysteresis(&part(&l.curve_points(&s.rho[0]))) {
            a2 = a2.min(h.0);
            b2 = b2.max(h.1);
        }
    }
    eprintln!("hysteresis: nominal {nominal:?}; case 4 samples {a:.2} .. {b:.2}; case 2 samples {a2:.2} .. {b2:.2} rad/s");
    // Measured: 6.53 -> 7.39 rad/s (+13 %); λ mostly moves the first peak in
    // this calibrated model (see the report), but the fold region widens.
    assert!(a < nominal.0 && b > nominal.1, "{a} {b} {nominal:?}");
    assert!(b - a > 1.1 * (nominal.1 - nominal.0), "{a} {b} {nominal:?}");
}

#[test]
fn bad_input_is_reported_clearly() {
    for (spec, needle) in [
        ("e7=10%", "unknown parameter `e7`"),
        ("e1=0%", "> 0 %"),
        ("e1=100%", "< 100 %"),
        ("e1=-10%", "> 0 %"),
    ] {
        let e = Uncertain::parse(spec).unwrap_err().to_string();
        assert!(e.contains(needle), "{spec}: {e}");
    }
    for n in [0, 10] {
        let e = uq::case(n).unwrap_err().to_string();
        assert!(e.contains("1 to 9"), "{e}");
    }
    // A failed deterministic solve of one sample: the run fails with its γ.
    let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(2).unwrap()).unwrap();
    let s = UqSettings::default();
    let nom = uq::nominal(&space, &s).unwrap();
    let capped = s.sweep.clone().with_max_points(10).unwrap();
    let e = uq::run_samples_assessed(
        &space,
        &nom,
        &capped,
        &[vec![0.5], vec![-0.25]],
        &|_| {},
        false,
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, HostError::UqSample { ref gamma, .. } if gamma == &vec![0.5]),
        "{msg}"
    );
    assert!(
        msg.contains("gamma = [0.500000]") && msg.contains("e1 = 4.2"),
        "{msg}"
    );
}

#[test]
fn a_sample_curve_that_cannot_be_made_single_valued_fails_the_run() {
    // e1 ± 60 %: no origin sees the second hump single-valued both for
    // e1 × 0.4 and for the shallow unstable branch of e1 × 1.6, even with
    // automatic origins at different heights (tests/tests/uq_topology.rs).
    let space = IntervalModel::new(
        RotorParams::REFERENCE,
        vec![Uncertain::new(Field::E1, 0.6).unwrap()],
    )
    .unwrap();
    let e = uq::run_uq(&space, &UqSettings::default(), &|_, _| {}).unwrap_err();
    let msg = e.to_string();
    eprintln!("{msg}");
    assert!(matches!(e, HostError::UqSample { .. }), "{msg}");
    assert!(msg.contains("gamma = [") && msg.contains("sector"), "{msg}");
}
