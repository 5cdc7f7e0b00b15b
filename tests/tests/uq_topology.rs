//! Issue 13, topology changes inside the box and containment: wide
//! intervals whose box holds samples that rub at a peak and samples that do
//! not (`e1 ±60 %`, `delta ±20 %`) run, and their bounds are checked
//! against real sweeps not fitted to (ISM-like direct samples) by the
//! exported envelope's own polar check, and for continuity against the
//! samples' own curves; case 8's guard-banded envelope holds its ISM
//! samples; the bounds of all nine cases hold the nominal.

use std::sync::OnceLock;

use dualrub::core::envelope::{check, Rotor, Verdict};
use dualrub::core::RotorParams;
use dualrub::envelope::band_from_uq;
use dualrub::pai::CURVES;
use dualrub::uq::ism::gamma_of;
use dualrub::uq::stable::{intervals, unstable_samples};
use dualrub::uq::{self, IntervalModel, Uncertain, UqResult, UqSettings};

fn run(vars: Vec<Uncertain>, settings: &UqSettings) -> UqResult {
    let space = IntervalModel::new(RotorParams::REFERENCE, vars).unwrap();
    uq::run_uq(&space, settings, &|_, _| {}).unwrap()
}

fn wide(spec: &str) -> UqResult {
    run(
        vec![Uncertain::parse(spec).unwrap()],
        &UqSettings::default(),
    )
}

/// `uq --uncertain e1=40%` (default settings), once.
fn e1_40() -> &'static UqResult {
    static C: OnceLock<UqResult> = OnceLock::new();
    C.get_or_init(|| wide("e1=40%"))
}

/// `uq --uncertain delta=20%` (default settings), once.
fn delta_20() -> &'static UqResult {
    static C: OnceLock<UqResult> = OnceLock::new();
    C.get_or_init(|| wide("delta=20%"))
}

/// Case 8 (default settings), once.
fn case8() -> &'static UqResult {
    static C: OnceLock<UqResult> = OnceLock::new();
    C.get_or_init(|| run(uq::case(8).unwrap(), &UqSettings::default()))
}

/// Real sweeps at `gammas` (with their stability verdicts), each checked at
/// every angle sample where it is stable against the guard-banded rub
/// envelope of its rotor ([`band_from_uq`], the envelope's polar check on
/// the sample's (ω, r)). Returns the number of checked points.
fn contained(res: &UqResult, gammas: &[Vec<f64>]) -> usize {
    let nom = &res.nominal;
    let bands = [
        band_from_uq(res, Rotor::Hp).unwrap(),
        band_from_uq(res, Rotor::Lp).unwrap(),
    ];
    let sweep = &UqSettings::default().sweep;
    let checked = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|sc| {
        let chunks: Vec<&[Vec<f64>]> = gammas.chunks(gammas.len().div_ceil(2).max(1)).collect();
        for chunk in chunks {
            let bands = &bands;
            let checked = &checked;
            sc.spawn(move || {
                for gamma in chunk {
                    let s = uq::sample_rho_assessed(&res.space, nom, sweep, gamma, true)
                        .unwrap_or_else(|e| panic!("sample gamma = {gamma:?}: {e}"));
                    for k in 0..2 {
                        let l = &nom.layouts[k];
                        let iv = intervals(l, k, s.unstable.as_ref().unwrap(), &s.rho[k])
                            .expect("change points placed");
                        let unstable = unstable_samples(l, &iv);
                        let mut n = 0;
                        for j in 0..l.len() {
                            if unstable[j] {
                                continue;
                            }
                            let (w, r) = l.to_cartesian(j, s.rho[k][j]);
                            assert_eq!(
                                check(&bands[k], w, r),
                                Verdict::Inside,
                                "{:?} sample gamma = {gamma:?}, angle sample {j}: ({w}, {r})",
                                CURVES[k]
                            );
                            n += 1;
                        }
                        checked.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
                    }
                }
            });
        }
    });
    checked.into_inner()
}

/// The bounds of both rotors are continuous: between neighbouring angle
/// samples (in path order, across the joins of sectors too) that both have
/// a stable solution, each edge of the band (lower and upper amplitude,
/// [`uq::output::envelopes`]) moves in the scaled plane
/// (ω, A·r) by at most three times the largest step of any collocation
/// sample's (or the nominal's) own curve there. The bound is a min/max over
/// the box, and |min f − min g| ≤ sup |f − g|: it cannot step further than
/// the responses it bounds; the factor 3 leaves room for responses between
/// the collocation samples. A horizontal connector where sectors join
/// breaks it. Returns the largest ratio seen.
fn continuous(res: &UqResult, what: &str) -> f64 {
    let nom = &res.nominal;
    let mut worst: f64 = 0.0;
    for k in 0..2 {
        let l = &nom.layouts[k];
        let a = l.a_scale;
        let d = |p: (f64, f64), q: (f64, f64)| (q.0 - p.0).hypot(a * (q.1 - p.1));
        let mut curves = vec![l.curve_points(&nom.rho[k])];
        curves.extend(res.samples.iter().map(|s| l.curve_points(&s.rho[k])));
        // The lower and upper amplitude edges (the plots' envelopes): below
        // r0 the larger polar radius is the lower amplitude.
        let (lo, hi) = uq::output::envelopes(l, &res.bounds[k]);
        let stable = res.stable.as_ref().map(|m| &m.stable[k]);
        // Angle samples whose bounds were taken over the stable part of the
        // box only (inside the bounds over all of it): there the edge
        // follows the locus of the samples' fold tips, which may run along
        // a ray (uq_stability.rs checks those against the fold points).
        let (full_lo, full_hi) = res.surrogates[k].bounds();
        let b = &res.bounds[k];
        let constrained = |j: usize| {
            b.rho_lo[j] > full_lo[j] + 1e-12 * full_lo[j].abs()
                || b.rho_hi[j] < full_hi[j] - 1e-12 * full_hi[j].abs()
        };
        for j in 0..l.len() - 1 {
            if stable.is_some_and(|s| !(s[j] && s[j + 1])) || constrained(j) || constrained(j + 1) {
                continue;
            }
            let own = curves.iter().map(|c| d(c[j], c[j + 1])).fold(0.0, f64::max);
            for (name, b) in [("lower", &lo), ("upper", &hi)] {
                let step = d(b[j], b[j + 1]);
                // 1e-9 rad/s: round-off where every curve is identical.
                assert!(
                    step <= 3.0 * own + 1e-9,
                    "{what}: {:?} {name} bound steps {step:.4} rad/s between angle samples {j} and {} ({:?} -> {:?}), the curves at most {own:.4}",
                    CURVES[k],
                    j + 1,
                    b[j],
                    b[j + 1]
                );
                worst = worst.max(step / own.max(1e-12));
            }
        }
    }
    worst
}

/// The bounds hold the nominal curve at every angle sample where it is
/// stable; returns how many were checked.
fn holds_nominal(res: &UqResult, what: &str) -> usize {
    let nom = &res.nominal;
    let mut checked = 0;
    for k in 0..2 {
        let l = &nom.layouts[k];
        let unstable = nom
            .unstable
            .as_ref()
            .and_then(|st| intervals(l, k, st, &nom.rho[k]))
            .map(|iv| unstable_samples(l, &iv));
        for j in 0..l.len() {
            if unstable.as_ref().is_some_and(|u| u[j]) {
                continue;
            }
            let (lo, hi, v) = (
                res.bounds[k].rho_lo[j],
                res.bounds[k].rho_hi[j],
                nom.rho[k][j],
            );
            assert!(
                lo <= v && v <= hi,
                "{what}: {:?} angle sample {j}: nominal {v} outside [{lo}, {hi}]",
                CURVES[k]
            );
            checked += 1;
        }
    }
    checked
}

/// Four direct sweeps inside the box of a one-variable run (γ = ±0.25,
/// ±0.75, none a collocation point of order 4 or a verification point).
fn direct_4() -> Vec<Vec<f64>> {
    [-0.75, -0.25, 0.25, 0.75]
        .iter()
        .map(|&g| vec![g])
        .collect()
}

fn wide_interval(res: &UqResult, what: &str, continuity: bool) {
    wide_interval_at(res, what, continuity, &direct_4());
}

fn wide_interval_at(res: &UqResult, what: &str, continuity: bool, direct: &[Vec<f64>]) {
    eprintln!("{what}: origins note: {}", res.nominal.origins_note);
    let v = res.verification.as_ref().expect("verified");
    for r in &v.rotors {
        eprintln!(
            "{what}: verified max eta {:.3} %, amplitude error {:.3e} m",
            r.eta_max_percent, r.amplitude_max_m
        );
        assert!(r.eta_max_percent.is_finite() && r.amplitude_max_m.is_finite());
    }
    let n = holds_nominal(res, what);
    assert!(n > 8000, "{n}");
    if continuity {
        let worst = continuous(res, what);
        eprintln!("{what}: largest bound step / curve step {worst:.3}");
    }
    let checked = contained(res, direct);
    assert!(checked > direct.len() * 8000, "{checked}");
}

/// `uq --uncertain e1=40%`: the box holds samples whose two rub bands
/// merge (the dip between the peaks rubs: two crossings of r = δ where the
/// nominal has four), so the configured origins fail and the layout is
/// chosen over every collocation curve; it runs, its verified error is
/// reported, and its bounds hold the nominal and four direct sweeps and
/// are continuous.
#[test]
fn e1_40_percent_gives_continuous_bounds_that_hold_direct_sweeps() {
    wide_interval(e1_40(), "e1 40 %", true);
}

/// `uq --uncertain e1=60%`, the interval: the box holds samples
/// whose dip floor reaches 0.264 mm (e1 × 1.6) and samples whose second
/// peak stays at 0.198 mm (e1 × 0.4), so no common level r0 has four
/// crossings; origins at different heights give every sample the same
/// five sectors (as for e1 from 0.4 to 1.0 above), but no single origin
/// sees the second hump single-valued for all of them: the samples above
/// e1 × 1.3 have a shallow unstable middle branch (scaled slope ≈ 0.5)
/// that turns back from any origin below ≈ 0.19 mm at 1040 rad/s, while
/// the hump of e1 × 0.4 lies below 0.198 mm (scanned: no origin in
/// 960–1085 rad/s × 0.10–0.20 mm works for e1 × {0.4, …, 1.6}). One
/// element over the whole box therefore cannot hold it; split at γ = 0
/// (box splitting, issue 13's multi-element Chebyshev) the lower half
/// needs origins at different heights (shown above) and the upper half has
/// a common level (dip floors ≤ 0.264 mm, second peaks ≥ 0.327 mm, first
/// peaks ≥ 0.298 mm). Does not hold with one element: run with
/// `--ignored`.
#[test]
#[ignore]
fn e1_60_percent_gives_continuous_bounds_that_hold_direct_sweeps() {
    wide_interval(&wide("e1=60%"), "e1 60 %", true);
}

/// `uq --uncertain delta=20%`: part of the box does not rub at the first
/// peak; it runs (origins over every collocation curve), its verified
/// error is reported, and its bounds hold the nominal and four direct
/// sweeps.
#[test]
fn delta_20_percent_runs_and_its_bounds_hold_direct_sweeps() {
    wide_interval(delta_20(), "delta 20 %", false);
}

/// `uq --uncertain delta=20%`, continuity. The surrogate of order 4 misses
/// the samples where a peak starts to rub inside the box (verified η
/// 12 %); the bounds are widened by the collocation samples where each is
/// stable, and between the samples' fold tips by the locus of the tips
/// (`stable::fold_tip_loci`): without the locus the upper bound stepped
/// 0.87 rad/s between neighbouring angle samples where one sample turns
/// unstable (1101.6 rad/s, 0.334 mm) while the curves step at most 0.16.
#[test]
fn delta_20_percent_gives_continuous_bounds() {
    let worst = continuous(delta_20(), "delta 20 %");
    eprintln!("delta 20 %: largest bound step / curve step {worst:.3}");
}

/// Case 8 (e2, C3, K_c ± 10 %), a cheap part of the 7³ claim: the box
/// corner γ = [−1, 1, −1] (e2 −10 %, C3 +10 %, K_c −10 %; an ISM and a
/// verification sample) and every 29th sample of the 7³ ISM grid (12 real
/// sweeps spread over the box) lie inside the guard-banded envelope at
/// every stable angle sample. At the corner's last stable angle samples
/// before its fold tip (r_h, ≈ 1102 rad/s) the change surrogate predicted
/// it unstable, so its ρ̃ was left out of the constrained min/max and it
/// lay 0.22 µm outside ("between"); the verified placement error
/// (`stable::placement`, reported as `verification.stable_placement`)
/// now lets it count there.
#[test]
fn case_8_ism_subset_lies_inside_the_guard_banded_envelope() {
    let res = case8();
    let mut g = vec![vec![-1.0, 1.0, -1.0]];
    g.extend((0..343).step_by(29).map(|i| gamma_of(i, 3, 7)));
    assert_eq!(g.len(), 13);
    let checked = contained(res, &g);
    assert!(checked > 13 * 8000, "{checked}");
    continuous(res, "case 8");
    let p = res
        .verification
        .as_ref()
        .and_then(|v| v.stable_placement.as_ref())
        .expect("case 8 places its stable part by the change surrogate");
    eprintln!("case 8: stable placement {p:?}");
    // Every element's stable part is placed (by the change surrogate, or
    // by the conservative rule, which the verification samples join) and
    // checked against the verification sweeps. With the event fold scan
    // one collocation sample had two unstable stretches and the element
    // took the conservative rule; with the path-point scan of UQ samples
    // (`uq_sample_routes`) every sample has one, and the change surrogate's
    // verified placement error is what lets the corner count at its last
    // stable angle samples.
    assert_eq!(
        p.any_sample_elements + p.change_surrogate_elements,
        res.piecewise.elements.len(),
        "{p:?}"
    );
    assert_eq!(p.unverified, 0, "{p:?}");
    assert!(p.gained_stable[0] > 0, "{p:?}");
}

/// Issue 13, "case 8: every 7³ ISM sample curve lies inside the
/// guard-banded envelope (polar test on every angle sample)". 343 real
/// sweeps with their Hill verdicts, every box corner among them; 5.4
/// million (ω, r) points checked. In CI since the samples' cheaper routes
/// (`uq_sample_routes`): ≈ 125 s wall on 2 cores (BENCHMARKS.md "Case 8
/// containment").
#[test]
fn case_8_full_ism_7_lies_inside_the_guard_banded_envelope() {
    let res = case8();
    let g: Vec<Vec<f64>> = (0..343).map(|i| gamma_of(i, 3, 7)).collect();
    let checked = contained(res, &g);
    eprintln!("case 8, 7³ ISM: {checked} points checked, all inside");
    assert!(checked > 343 * 8000, "{checked}");
}

/// Issue 13, "the bounds contain the nominal in all nine cases": order 2,
/// without verification (the containment does not depend on either).
#[test]
fn bounds_hold_the_nominal_in_all_nine_cases() {
    let settings = UqSettings {
        order: Some(2),
        verify: None,
        ..UqSettings::default()
    };
    for n in 1..=9 {
        let res = run(uq::case(n).unwrap(), &settings);
        let c = holds_nominal(&res, &format!("case {n}"));
        assert!(c > 8000, "case {n}: {c}");
    }
}

/// `uq` over e1 from 0.4 to 1.0 times its nominal (nominal 0.7 × e1,
/// β = 3/7): the box holds samples that do not rub at the second peak
/// (0.198 mm at e1 × 0.4, against δ = 0.28 mm) and samples whose dip
/// floor (0.209 mm at e1 × 1.0) lies above that peak, so no level r0 is
/// crossed four times by all of them, and one sector holding both humps
/// is not single-valued: the layout needs polar origins at different
/// heights (`pai::auto_layout_over`, sectors delimited by the polyline
/// through the origins). It runs, its verified error is reported, its
/// bounds hold the nominal and four direct sweeps and are continuous.
#[test]
fn e1_from_0_4_to_1_0_needs_origins_at_different_heights() {
    let res = e1_low();
    for l in &res.nominal.layouts {
        eprintln!("e1 0.4..1.0: {:?} parts {:?}", l.rotor, l.parts);
    }
    let l = &res.nominal.layouts[0];
    let heights: Vec<f64> = l.parts.iter().map(|p| p.r0).collect();
    assert!(!l.is_level(), "{heights:?}");
    assert_eq!(l.parts.len(), 5, "four crossings: both humps have sectors");
    // Every direct sample lies on the angle samples' rays, where two cells
    // of the envelope share an edge: before the core's `check` took each
    // edge from its smaller-x end, γ = 0.25 fell into a 2.7e-20 m gap
    // there (r_l, angle sample 4103).
    wide_interval(res, "e1 0.4..1.0", true);
}

/// The run of [`e1_from_0_4_to_1_0_needs_origins_at_different_heights`],
/// once.
fn e1_low() -> &'static UqResult {
    static C: OnceLock<UqResult> = OnceLock::new();
    C.get_or_init(|| {
        let nominal = RotorParams {
            e1: 0.7 * RotorParams::REFERENCE.e1,
            ..RotorParams::REFERENCE
        };
        let var = Uncertain {
            beta: 3.0 / 7.0,
            ..Uncertain::parse("e1=10%").unwrap()
        };
        let space = IntervalModel::new(nominal, vec![var]).unwrap();
        uq::run_uq(&space, &UqSettings::default(), &|_, _| {}).unwrap()
    })
}

/// `envelope export --from-uq DIR` of a run whose origins lie at different
/// heights ([`e1_low`]): the rub band rebuilt from the run's files
/// (`uq.json` with its per-sector `r0_origins`, `bounds.csv`) equals the
/// one built from the run in memory ([`band_from_uq`]). Checked at every
/// angle sample of the nominal and of each collocation sample (points on
/// and near the band edges) and on a grid over the band, by the envelope's
/// own check: the same verdict, margins within 1e-15 m (the files hold the
/// numbers to the last bit). With one `r0` per rotor the sectors of the
/// lower origins were placed at the first origin's height. The whole
/// export needs a healthy band too, and the linear responses of this box
/// (e1 × 0.4 … 1.0) cross no single level alike: both routes fail with the
/// same error, which names the level and the curve.
#[test]
fn envelope_from_the_run_directory_equals_the_in_memory_one_for_origins_at_different_heights() {
    use dualrub::core::envelope::Precision;
    use dualrub::envelope::{from_uq_dir, from_uq_result, rub_band_from_uq_dir, UqEnvelopeOptions};
    let res = e1_low();
    assert!(!res.nominal.layouts[0].is_level());
    let dir = std::env::temp_dir().join(format!("dualrub-topo-uqdir-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let doc = uq::output::uq_doc(res, None, 0);
    std::fs::write(dir.join("uq.json"), serde_json::to_string(&doc).unwrap()).unwrap();
    std::fs::write(dir.join("bounds.csv"), uq::output::bounds_csv(res)).unwrap();
    if let Some(t) = &res.indicator {
        std::fs::write(dir.join(uq::indicator::FILE), t.csv()).unwrap();
    }
    let opts = UqEnvelopeOptions {
        precision: Precision::F64,
        rotors: vec![Rotor::Hp, Rotor::Lp],
        samples: 64,
    };
    let whole = (from_uq_result(res, &opts), from_uq_dir(&dir, &opts));
    let files: Vec<_> = [Rotor::Hp, Rotor::Lp]
        .into_iter()
        .map(|r| rub_band_from_uq_dir(&dir, r))
        .collect();
    std::fs::remove_dir_all(&dir).ok();
    match whole {
        (Ok(_), Ok(_)) => {}
        (Err(a), Err(b)) => {
            let (a, b) = (a.to_string(), b.to_string());
            assert!(a.contains("crosses r0"), "{a}");
            assert!(b.ends_with(&a) || b.contains(&a), "{b} / {a}");
        }
        (a, b) => panic!("the routes disagree: {:?} / {:?}", a.err(), b.err()),
    }
    let (mut compared, mut differ) = (0usize, Vec::new());
    for (k, rotor) in [Rotor::Hp, Rotor::Lp].into_iter().enumerate() {
        let a = band_from_uq(res, rotor).unwrap();
        let b = files[k].as_ref().unwrap();
        let l = &res.nominal.layouts[k];
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for rho in std::iter::once(&res.nominal.rho[k]).chain(res.samples.iter().map(|s| &s.rho[k]))
        {
            pts.extend((0..l.len()).map(|j| l.to_cartesian(j, rho[j])));
        }
        let (w_lo, w_hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.0), b.max(p.0))
            });
        let r_hi = pts.iter().map(|p| p.1).fold(0.0, f64::max);
        for i in 0..=60 {
            for m in 0..=40 {
                let w = w_lo + (w_hi - w_lo) * i as f64 / 60.0;
                pts.push((w, 1.2 * r_hi * m as f64 / 40.0));
            }
        }
        for (w, r) in pts {
            let (va, vb) = (a.check(w, r), b.check(w, r));
            let ((a1, a2), (b1, b2)) = (va.distances(), vb.distances());
            compared += 1;
            if va.code() != vb.code() || (a1 - b1).abs() > 1e-15 || (a2 - b2).abs() > 1e-15 {
                differ.push((rotor, w, r, va, vb));
            }
        }
    }
    assert!(compared > 10_000, "{compared}");
    // A point exactly on an edge may go either way by round-off.
    assert!(
        differ.len() <= 2,
        "{} differ, e.g. {:?}",
        differ.len(),
        &differ[..differ.len().min(3)]
    );
}
