//! Issue 13, accuracy of the interval UQ: the nine cases' nominal against
//! `solve` and their verification sets, the surrogate bounds against the
//! interval scanning method (ISM) case by case, and the paper's η for
//! case 2 (the diagnostics of the worst points are in `uq_diagnose.rs`).
//! Split from `uq.rs` (general UQ behaviour and bad input).

use dualrub::core::RotorParams;
use dualrub::pai::{curve_name, CURVES};
use dualrub::uq::ism;
use dualrub::uq::{self, IntervalModel, UqResult, UqSettings};
use dualrub::HostError;

/// The nine cases with the default settings, computed once for the tests
/// that look at all of them.
fn nine_cases() -> &'static [UqResult] {
    static NINE: std::sync::OnceLock<Vec<UqResult>> = std::sync::OnceLock::new();
    // With the root-solved nominal (`--exact-nominal`), which the
    // nominal-vs-solve check is about.
    let settings = UqSettings {
        exact_nominal: true,
        ..UqSettings::default()
    };
    NINE.get_or_init(|| {
        (1..=9)
            .map(|n| {
                let space =
                    IntervalModel::new(RotorParams::REFERENCE, uq::case(n).unwrap()).unwrap();
                uq::run_uq(&space, &settings, &|_, _| {}).unwrap()
            })
            .collect()
    })
}

/// Issue 13: r of `solve` at `omega` on the branch nearest to (omega, r):
/// the solution from the linear guess, and those continued from the three
/// path points of the nominal sweep nearest to (omega, r) in the scaled
/// plane (so that every branch of a hysteresis loop is reachable); the
/// candidate closest to `r`. NaN when none converges.
fn solve_near(
    model: &dualrub::core::RotorModel,
    ws: &mut dualrub::core::Workspace64,
    pts: &[dualrub::continuation::BranchPoint],
    k: usize,
    omega: f64,
    r: f64,
    a_scale: f64,
) -> f64 {
    use dualrub::core::{solve, Guess, NewtonOptions};
    let opts = NewtonOptions::default_for::<f64>();
    let amp = |s: &dualrub::core::Solution| if k == 0 { s.r_h } else { s.r_l };
    let mut best = f64::NAN;
    let mut take = |v: f64| {
        if best.is_nan() || (v - r).abs() < (best - r).abs() {
            best = v;
        }
    };
    if let Ok(s) = solve(model, ws, omega, Guess::Linear, &opts) {
        take(amp(&s));
    }
    let d = |p: &dualrub::continuation::BranchPoint| {
        let pr = if k == 0 { p.r_h } else { p.r_l };
        (p.omega1 - omega).hypot(a_scale * (pr - r))
    };
    let mut near: Vec<&dualrub::continuation::BranchPoint> =
        pts.iter().filter(|p| p.in_contact).collect();
    near.sort_by(|p, q| d(p).total_cmp(&d(q)));
    for p in near.into_iter().take(3) {
        ws.condensed_mut().copy_from_slice(&p.u);
        if let Ok(s) = solve(model, ws, omega, Guess::Current, &opts) {
            take(amp(&s));
        }
    }
    best
}

/// Issue 13, "accuracy at the solver's level": in all nine cases the
/// nominal curve of `bounds.csv` (rho_nominal, back to (ω, r)) agrees with
/// `dualrub_core::solve` at the same speed to 1e-6 relative (the issue's
/// figure; the PAI interpolation alone was off by up to 8.4e-5), checked
/// at every 5th angle sample and every sample in 700..=800 rad/s (where the
/// interpolation error was largest), and the bounds contain it at every
/// angle sample (exact comparison: they are widened to hold it).
#[test]
#[ignore = "long (nine UQ runs with verification; several minutes on a loaded 2-core machine): cargo test -p dualrub-tests --test suite -- --ignored uq_accuracy::"]
fn nominal_agrees_with_solve_and_lies_inside_the_bounds_in_all_nine_cases() {
    let mut ws = Box::new(dualrub::core::Workspace64::new());
    for (r, n) in nine_cases().iter().zip(1..) {
        let csv = uq::output::bounds_csv(r);
        let mut lines = csv.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
        let (c_rot, c_j, c_lo, c_hi, c_nom) = (
            col("rotor"),
            col("sample"),
            col("rho_lo"),
            col("rho_hi"),
            col("rho_nominal"),
        );
        let mut worst: f64 = 0.0;
        let mut unsolved = 0;
        for line in lines {
            let f: Vec<&str> = line.split(',').collect();
            let k = if f[c_rot] == "r_h" { 0 } else { 1 };
            let j: usize = f[c_j].parse().unwrap();
            let v = |c: usize| f[c].parse::<f64>().unwrap();
            let (lo, hi, nom) = (v(c_lo), v(c_hi), v(c_nom));
            assert!(
                lo <= nom && nom <= hi,
                "case {n} {} sample {j}: nominal {nom} outside [{lo}, {hi}]",
                f[c_rot]
            );
            let l = &r.nominal.layouts[k];
            let (w, a) = l.to_cartesian(j, nom);
            if !j.is_multiple_of(25) && !(700.0..=800.0).contains(&w) {
                continue;
            }
            let s = solve_near(
                &r.nominal.model,
                &mut ws,
                &r.nominal.branch.points,
                k,
                w,
                a,
                l.a_scale,
            );
            if s.is_nan() {
                // No regular solution at this speed: a fold tip (the
                // Jacobian at fixed speed is singular there).
                unsolved += 1;
                continue;
            }
            let rel = (a - s).abs() / s.abs();
            worst = worst.max(rel);
            assert!(
                rel <= 1e-6,
                "case {n} {} sample {j} at {w} rad/s: bounds.csv nominal r = {a:e}, solve {s:e} ({rel:e} relative)",
                f[c_rot]
            );
        }
        eprintln!(
            "case {n}: nominal vs solve worst {worst:.2e} relative; {unsolved} checked samples at fold tips without a regular solution"
        );
        // At most a couple of samples per fold tip (2 folds, 2 rotors).
        assert!(
            unsolved <= 8,
            "case {n}: {unsolved} samples without a solution"
        );
    }
}

/// Issue 13, "verification": the verification set holds the nominal, all
/// 2^n corners and the default number of Halton points; the bounds hold
/// every corner's real response (recomputed here by an independent sweep
/// at each corner); and the verified error of the nine cases, in both
/// metrics and for both rotors, is at most the 0.5 %.
#[test]
#[ignore = "long (nine UQ runs with verification; several minutes on a loaded 2-core machine): cargo test -p dualrub-tests --test suite -- --ignored uq_accuracy::"]
fn verification_set_in_all_nine_cases() {
    for (r, n) in nine_cases().iter().zip(1..) {
        let v = r.verification.as_ref().expect("verification on by default");
        let dim = r.space.dim();
        assert_eq!(v.points.len(), 1 + (1 << dim) + uq::verify::DEFAULT_VERIFY);
        for c in uq::verify::corners(dim) {
            assert!(v.points.contains(&c), "case {n}: corner {c:?} missing");
        }
        if n == 2 {
            // Independent sweeps at the corners: inside the bounds.
            for c in uq::verify::corners(dim) {
                let s = uq::sample_rho_assessed(
                    &r.space,
                    &r.nominal,
                    &UqSettings::default().sweep,
                    &c,
                    false,
                )
                .unwrap();
                for k in 0..2 {
                    for (j, &x) in s.rho[k].iter().enumerate() {
                        assert!(
                            r.bounds[k].rho_lo[j] <= x && x <= r.bounds[k].rho_hi[j],
                            "case 2 corner {c:?} rotor {k} sample {j}"
                        );
                    }
                }
            }
        }
        for e in &v.rotors {
            eprintln!(
                "case {n} {}: verified max eta {:.4} %, amplitude {:.3} um ({:.4} %), outside {:.4} %",
                e.rotor,
                e.eta_max_percent,
                e.amplitude_max_m * 1e6,
                e.amplitude_rel_max_percent,
                e.max_outside_percent
            );
        }
        for e in &v.rotors {
            assert!(
                e.eta_max_percent <= 0.5 && e.amplitude_rel_max_percent <= 0.5,
                "case {n}: {e:?}"
            );
        }
    }
}

/// The cases named by `UQ_CASES` (comma-separated; default all nine), for
/// the long and diagnostic runs below.
pub(crate) fn env_cases() -> Vec<u32> {
    std::env::var("UQ_CASES")
        .unwrap_or_else(|_| "1,2,3,4,5,6,7,8,9".into())
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect()
}

/// The errors of a UQ run `r` against an ISM grid of `m` samples per
/// variable (over all solutions, as `r`'s bounds must then be): η (Eq. 53)
/// and the amplitude error at the same speed of the bounds against the ISM
/// envelope, and the surrogate's own error at every grid sample, both
/// rotors. Returns per rotor (max η of the bounds [%], max relative
/// amplitude error of the bounds [%], pointwise max η [%], pointwise max
/// relative amplitude error [%]).
fn against_ism(r: &UqResult, m: usize) -> [(f64, f64, f64, f64); 2] {
    let (grid, samples) = ism_samples(r, m);
    against_ism_samples(r, m, &grid, &samples)
}

/// The ISM grid of `m` samples per variable and its sweeps (over all
/// solutions), on the layouts of `r`.
fn ism_samples(r: &UqResult, m: usize) -> (Vec<Vec<f64>>, Vec<uq::SampleResult>) {
    let n = r.space.dim();
    let grid: Vec<Vec<f64>> = (0..m.pow(n as u32))
        .map(|i| ism::gamma_of(i, n, m))
        .collect();
    let samples = uq::run_samples_assessed(
        &r.space,
        &r.nominal,
        &UqSettings::default().sweep,
        &grid,
        &|_| {},
        false,
    )
    .unwrap();
    (grid, samples)
}

/// One line of an η report ([`ism::EtaReport`]): its rotor, the largest η
/// of each bound with its angle sample, and the largest amount outside.
pub(crate) fn eta_line(e: &ism::EtaReport) -> String {
    format!(
        "{}: eta lower {:.4} % (j {}), upper {:.4} % (j {}), outside {:.4} %",
        e.rotor,
        e.lower_max_percent,
        e.lower_index,
        e.upper_max_percent,
        e.upper_index,
        e.max_outside_percent
    )
}

/// [`against_ism`] on ISM sweeps already computed. With `UQ_WHERE` set, it
/// also prints where the bounds' amplitude error is largest, with the bound
/// and ISM-envelope points around it.
fn against_ism_samples(
    r: &UqResult,
    m: usize,
    grid: &[Vec<f64>],
    samples: &[uq::SampleResult],
) -> [(f64, f64, f64, f64); 2] {
    let n = r.space.dim();
    [0, 1].map(|k| {
        let l = &r.nominal.layouts[k];
        let rhos: Vec<Vec<f64>> = samples.iter().map(|s| s.rho[k].clone()).collect();
        let (lo, hi) = uq::chebyshev::envelope_of(&rhos);
        let e = ism::eta(curve_name(CURVES[k]), &r.bounds[k], &lo, &hi);
        let amp = |b: &[f64], i: &[f64]| {
            uq::verify::amplitude_errors(l, b, i)
                .into_iter()
                .flatten()
                .map(|(d, a)| d / a * 100.0)
                .fold(0.0, f64::max)
        };
        let amp_b = amp(&r.bounds[k].rho_lo, &lo).max(amp(&r.bounds[k].rho_hi, &hi));
        if std::env::var("UQ_WHERE").is_ok() {
            for (name, b, i) in [("lo", &r.bounds[k].rho_lo, &lo), ("hi", &r.bounds[k].rho_hi, &hi)] {
                let a = uq::verify::amplitude_errors(l, b, i);
                let (j, x) = a.iter().enumerate().filter_map(|(j, x)| x.map(|x| (j, x))).max_by(|p, q| (p.1.0 / p.1.1).total_cmp(&(q.1.0 / q.1.1))).unwrap();
                eprintln!("   {name}: max amplitude error {:.4} % at j {j}", x.0 / x.1 * 100.0);
                for jj in j.saturating_sub(6)..(j + 7).min(l.len()) {
                    let (ws, rs) = l.to_cartesian(jj, b[jj]);
                    let (wi, ri) = l.to_cartesian(jj, i[jj]);
                    eprintln!("     {jj}: bound ({ws:.4}, {:.4} um)  ism ({wi:.4}, {:.4} um)  rho {:.5} {:.5}", rs * 1e6, ri * 1e6, b[jj], i[jj]);
                }
            }
        }
        let refs: Vec<&[f64]> = rhos.iter().map(|v| v.as_slice()).collect();
        let pe = uq::verify::rotor_error(
            k,
            l,
            &r.piecewise.rotor(k),
            &r.bounds[k],
            grid,
            &refs,
            &[],
        );
        eprintln!(
            "  {} vs ISM {m}^{n}: bounds eta lower {:.4} % (j {}), upper {:.4} % (j {}), amplitude {:.4} %; pointwise eta {:.4} % at {:?}, amplitude {:.3} um ({:.4} %) at {:?}",
            e.rotor,
            e.lower_max_percent,
            e.lower_index,
            e.upper_max_percent,
            e.upper_index,
            amp_b,
            pe.eta_max_percent,
            pe.eta_at,
            pe.amplitude_max_m * 1e6,
            pe.amplitude_rel_max_percent,
            pe.amplitude_rel_at
        );
        (
            e.lower_max_percent.max(e.upper_max_percent),
            amp_b,
            pe.eta_max_percent,
            pe.amplitude_rel_max_percent,
        )
    })
}

/// Issue 13, "all nine cases: verified max error <= 0.5 % in both metrics,
/// for both rotors, against an ISM of 21 samples per variable for n <= 2
/// and 7^3 for n = 3, plus the verification set". Adaptive runs (tol
/// 0.1 %, default budget) over all solutions, as the ISM envelope. The
/// figures are recorded in BENCHMARKS.md ("Interval UQ").
#[test]
#[ignore = "long (nine adaptive UQ runs and 833 ISM sweeps; tens of minutes on a loaded 2-core machine): UQ_CASES=1,2 cargo test -p dualrub-tests --test suite -- --ignored --nocapture uq_accuracy::nine_cases_against_ism"]
fn nine_cases_against_ism_and_the_verification_set() {
    let cases = env_cases();
    let mut failed = Vec::new();
    for n in cases {
        let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(n).unwrap()).unwrap();
        // Variants for the measurements of BENCHMARKS.md: UQ_SPLIT=0
        // (order only), UQ_NODES=lobatto, UQ_BUDGET=N, UQ_ORDER=q.
        let env = |k: &str| std::env::var(k).ok();
        // UQ_R0H / UQ_R0L = level of the polar origins [m] (UQ_ORIGINS=auto
        // for automatic speeds at that level).
        let mut pai = UqSettings::default().pai;
        pai.r0_h = env("UQ_R0H").map(|v| v.parse().unwrap());
        pai.r0_l = env("UQ_R0L").map(|v| v.parse().unwrap());
        if env("UQ_ORIGINS").is_some_and(|v| v == "auto") {
            pai.origins = dualrub::pai::OriginChoice::Auto;
        }
        let s = UqSettings {
            pai,
            include_unstable: true,
            tol: Some(0.1),
            split: env("UQ_SPLIT").is_none_or(|v| v != "0"),
            nodes: env("UQ_NODES").map_or(Default::default(), |v| {
                uq::chebyshev::Nodes::parse(&v).unwrap()
            }),
            budget: env("UQ_BUDGET").map(|v| v.parse().unwrap()),
            order: env("UQ_ORDER").map(|v| v.parse().unwrap()),
            ..UqSettings::default()
        };
        let t = std::time::Instant::now();
        let r = uq::run_uq(&space, &s, &|_, _| {}).unwrap();
        let a = &r.adaptivity;
        eprintln!(
            "case {n}: q = {} ({} sweeps), {:.1} s; {}",
            r.order,
            r.points.len(),
            t.elapsed().as_secs_f64(),
            a.stop_reason
        );
        for rd in &a.rounds {
            eprintln!(
                "  round: {} q = {} elements {} sweeps {} verification points {} err {:?}",
                rd.refinement,
                rd.order,
                rd.elements,
                rd.sweeps,
                rd.verification_points,
                rd.error_percent
            );
        }
        for e in &r.piecewise.elements {
            eprintln!(
                "  element {:?}..{:?} q = {} ({} samples)",
                e.cell.lo,
                e.cell.hi,
                e.cell.order,
                e.samples.len()
            );
        }
        let v = r.verification.as_ref().unwrap();
        for e in &v.rotors {
            eprintln!(
                "  {} verification set: eta {:.4} % at {:?}, amplitude {:.3} um ({:.4} %) at {:?}",
                e.rotor,
                e.eta_max_percent,
                e.eta_at,
                e.amplitude_max_m * 1e6,
                e.amplitude_rel_max_percent,
                e.amplitude_rel_at
            );
        }
        let m = if space.dim() <= 2 { 21 } else { 7 };
        let ism = against_ism(&r, m);
        for k in 0..2 {
            let (be, ba, pe, pa) = ism[k];
            let ve = &v.rotors[k];
            let worst = be
                .max(ba)
                .max(pe)
                .max(pa)
                .max(ve.eta_max_percent)
                .max(ve.amplitude_rel_max_percent);
            if worst > 0.5 {
                failed.push(format!("case {n} {}: {worst:.4} %", ve.rotor));
            }
            if n == 2 && be > 0.11 {
                failed.push(format!(
                    "case 2 {}: bounds eta {be:.4} % > 0.11 %",
                    ve.rotor
                ));
            }
        }
    }
    // The figure: 0.5 % in both metrics (0.11 % for case 2's η).
    assert!(failed.is_empty(), "{failed:#?}");
}

/// A one-variable case with the default adaptive settings (`--tol 0.1 %`,
/// the default budget, splitting on) over all solutions (as the ISM
/// envelope), and the ISM of 21 samples on its layouts by independent
/// sweeps: computed once per case for every test that looks at it.
pub(crate) struct OneVariable {
    pub(crate) run: UqResult,
    pub(crate) grid: Vec<Vec<f64>>,
    pub(crate) ism: Vec<uq::SampleResult>,
    /// Case 2 only: the ISM sweeps with their stability verdicts (for the
    /// ISM over stable solutions, [`case2_stable`]); empty otherwise.
    ism_assessed: Vec<uq::SampleResult>,
}

/// Case 2's collocation sweeps with their stability verdicts, by γ: the
/// adaptive runs over all solutions ([`one_variable`]) and over stable
/// ones ([`case2_stable`]) refine alike (the verified error is the
/// surrogate's pointwise error, whatever the bounds are over), so the
/// second sweeps none of these again.
static CASE2_SWEEPS: std::sync::Mutex<Vec<(Vec<f64>, uq::SampleResult)>> =
    std::sync::Mutex::new(Vec::new());

/// The case-2 sweeps at `points` (those not in [`CASE2_SWEEPS`] swept,
/// assessed, and added), without their stability verdicts unless
/// `stability` (a run over all solutions gets what an unassessed sweep
/// gives).
fn case2_sweeps(
    space: &IntervalModel,
    nom: &uq::Nominal,
    points: &[Vec<f64>],
    stability: bool,
) -> Result<Vec<uq::SampleResult>, HostError> {
    let mut cache = CASE2_SWEEPS.lock().unwrap();
    let missing: Vec<Vec<f64>> = points
        .iter()
        .filter(|p| !cache.iter().any(|(g, _)| g == *p))
        .cloned()
        .collect();
    let fresh = uq::run_samples_assessed(
        space,
        nom,
        &UqSettings::default().sweep,
        &missing,
        &|_| {},
        true,
    )?;
    cache.extend(missing.into_iter().zip(fresh));
    Ok(points
        .iter()
        .map(|p| {
            let s = cache.iter().find(|(g, _)| g == p).unwrap().1.clone();
            if stability {
                s
            } else {
                uq::SampleResult {
                    unstable: None,
                    indicator: Vec::new(),
                    ..s
                }
            }
        })
        .collect())
}

pub(crate) fn one_variable(n: u32) -> &'static OneVariable {
    static RUNS: [std::sync::OnceLock<OneVariable>; 7] = [const { std::sync::OnceLock::new() }; 7];
    RUNS[(n - 1) as usize].get_or_init(|| {
        let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(n).unwrap()).unwrap();
        assert_eq!(space.dim(), 1, "case {n}");
        let s = UqSettings {
            include_unstable: true,
            tol: Some(uq::adapt::DEFAULT_TOL_PERCENT),
            ..UqSettings::default()
        };
        if n != 2 {
            let run = uq::run_uq(&space, &s, &|_, _| {}).unwrap();
            let (grid, ism) = ism_samples(&run, 21);
            return OneVariable {
                run,
                grid,
                ism,
                ism_assessed: Vec::new(),
            };
        }
        let run = uq::run_uq_with(&space, &s, &|nom, pts| {
            case2_sweeps(&space, nom, pts, false)
        })
        .unwrap();
        // The 21 ISM sweeps, assessed once: without their verdicts for the
        // ISM over all solutions, with them for the one over stable ones.
        let grid: Vec<Vec<f64>> = (0..21).map(|i| ism::gamma_of(i, 1, 21)).collect();
        let ism_assessed = uq::run_samples_assessed(
            &space,
            &run.nominal,
            &UqSettings::default().sweep,
            &grid,
            &|_| {},
            true,
        )
        .unwrap();
        let ism = ism_assessed
            .iter()
            .map(|s| uq::SampleResult {
                unstable: None,
                indicator: Vec::new(),
                ..s.clone()
            })
            .collect();
        OneVariable {
            run,
            grid,
            ism,
            ism_assessed,
        }
    })
}

/// Case 2 as `dualrub uq --case 2` runs it (the default `--tol 0.1 %` and
/// budget, bounds over stable solutions), and the ISM of 21 samples over
/// stable solutions as `dualrub ism --case 2 --samples 21 --tol 0.1`
/// builds it: each ISM sweep (shared with [`one_variable`]) left out of the
/// envelope at the angle samples where it is unstable (its unstable
/// stretches placed in the layout, [`uq::stable::intervals`]; a sample
/// whose change points cannot be placed counts everywhere, as the ISM's
/// rule).
struct Case2Stable {
    run: UqResult,
    ism: ism::IsmResult,
}

fn case2_stable() -> &'static Case2Stable {
    static C: std::sync::OnceLock<Case2Stable> = std::sync::OnceLock::new();
    C.get_or_init(|| {
        let o = one_variable(2);
        let space = o.run.space.clone();
        let s = UqSettings {
            tol: Some(uq::adapt::DEFAULT_TOL_PERCENT),
            ..UqSettings::default()
        };
        let run =
            uq::run_uq_with(&space, &s, &|nom, pts| case2_sweeps(&space, nom, pts, true)).unwrap();
        let l = &run.nominal.layouts;
        let mut envelope = ism::Envelope::new(l[0].len(), l[1].len());
        let mut kept = Vec::new();
        let mut unplaced = 0;
        for (g, smp) in o.grid.iter().zip(&o.ism_assessed) {
            let st = smp.unstable.as_ref().unwrap();
            let mask: [Option<Vec<bool>>; 2] = [0, 1].map(|k| {
                if st.is_empty() {
                    return None;
                }
                let m = uq::stable::intervals(&l[k], k, st, &smp.rho[k])
                    .map(|iv| uq::stable::unstable_samples(&l[k], &iv));
                unplaced += usize::from(m.is_none());
                m
            });
            envelope.add_stable(&smp.rho, &mask);
            kept.push(ism::KeptSample {
                gamma: g.clone(),
                rho: smp.rho.clone(),
                unstable: mask,
            });
        }
        let ism = ism::IsmResult {
            samples: 21,
            total: 21,
            envelope,
            computed: 21,
            resumed: 0,
            complete: true,
            kept,
            rub_bands: Vec::new(),
            over_stable: true,
            unplaced,
            elapsed_s: 0.0,
        };
        Case2Stable { run, ism }
    })
}

/// The one-variable cases the CI checks against the ISM of 21 samples:
/// all seven. Case 6 (δ ± 10 %) holds since the default budget allows five
/// splits (`uq::adapt::MIN_BUDGET`) and the amplitude error at the same
/// speed compares a turning point with a turning point (`uq::verify`); the
/// n = 3 cases 8 and 9 against 7³ do not hold; all nine are in the ignored
/// `nine_cases_against_ism_and_the_verification_set` (figures in
/// BENCHMARKS.md "Interval UQ" and "UQ sample routes").
const CI_CASES: [u32; 7] = [1, 2, 3, 4, 5, 6, 7];

/// Issue 13, "all nine cases: verified max error ≤ 0.5 % in both metrics,
/// for both rotors, against an ISM of 21 samples, plus the verification
/// set", for [`CI_CASES`]: η (Eq. 53) and the amplitude error at the same
/// speed of the bounds against the ISM envelope, the surrogate's own error
/// at every ISM sample and at every verification sample. And the
/// multi-element mechanism on these runs: the elements tile the box, each
/// is fitted to at least twice its terms, and the piecewise surrogate
/// equals each element's own at that element's points.
#[test]
fn one_variable_cases_against_ism_21_and_the_verification_set() {
    let mut split = 0;
    for n in CI_CASES {
        let o = one_variable(n);
        let r = &o.run;
        let a = &r.adaptivity;
        eprintln!("case {n}: {} element(s), {}", a.elements, a.stop_reason);
        // Elements: they tile [−1, 1] (sorted, adjacent, no gap).
        let els = &r.piecewise.elements;
        assert_eq!(els.len(), a.elements);
        assert_eq!(els[0].cell.lo, vec![-1.0]);
        assert_eq!(els[els.len() - 1].cell.hi, vec![1.0]);
        for w in els.windows(2) {
            assert_eq!(w[0].cell.hi, w[1].cell.lo, "case {n}");
        }
        for (ei, e) in els.iter().enumerate() {
            assert!(
                e.samples.len() >= 2 * e.surrogates[0].basis().len(),
                "case {n}: {e:?}"
            );
            for &i in &e.samples {
                let g = &r.points[i];
                if r.piecewise.index_of(g) == ei {
                    let own = e.surrogates[0].eval(&e.cell.local(g));
                    assert_eq!(r.piecewise.eval(0, g), own);
                }
            }
        }
        split += usize::from(els.len() > 1);
        let v = r.verification.as_ref().unwrap();
        let ism = against_ism_samples(r, 21, &o.grid, &o.ism);
        for k in 0..2 {
            let (be, ba, pe, pa) = ism[k];
            let e = &v.rotors[k];
            eprintln!(
                "case {n} {}: verification eta {:.4} % amplitude {:.4} %",
                e.rotor, e.eta_max_percent, e.amplitude_rel_max_percent
            );
            // The 0.5 %, both metrics, both rotors.
            for x in [
                be,
                ba,
                pe,
                pa,
                e.eta_max_percent,
                e.amplitude_rel_max_percent,
            ] {
                assert!(
                    x <= 0.5,
                    "case {n} rotor {k}: {x} % ({be} {ba} {pe} {pa} {e:?})"
                );
            }
        }
    }
    // The default refinement splits the box (both runs miss 0.1 % at
    // first).
    assert!(split > 0, "no run was split");
}

/// Issue 13, "case 2: η ≤ 0.11 % (the paper's figure)": the adaptive run
/// (default `--tol 0.1 %` and budget: the box is split until the
/// tolerance holds or the budget of 120 sweeps runs out)
/// over all solutions, against the ISM of 21 samples (over all solutions,
/// computed by independent sweeps, shared with
/// `one_variable_cases_against_ism_21_and_the_verification_set`): η (Eq. 53) of both bounds of both rotors at most 0.11 %, and
/// in both metrics, at every ISM sample and every verification sample, the
/// issue's 0.5 %.
#[test]
fn case_2_adaptive_bounds_meet_the_papers_eta_against_ism_21() {
    let o = one_variable(2);
    let r = &o.run;
    eprintln!("case 2: q = {}, {}", r.order, r.adaptivity.stop_reason);
    assert!(r.adaptivity.rounds.len() > 1, "{:?}", r.adaptivity);
    let v = r.verification.as_ref().unwrap();
    for (k, (be, ba, pe, pa)) in against_ism_samples(r, 21, &o.grid, &o.ism)
        .into_iter()
        .enumerate()
    {
        // The paper's η for case 2 (Section 6): 0.11 %.
        assert!(be <= 0.11, "rotor {k}: bounds eta {be} %");
        // The 0.5 % in both metrics: the bounds' amplitude error,
        // and the surrogate's pointwise error at the ISM samples and at the
        // verification samples.
        let e = &v.rotors[k];
        for x in [ba, pe, pa, e.eta_max_percent, e.amplitude_rel_max_percent] {
            assert!(x <= 0.5, "rotor {k}: {x} % ({be} {ba} {pe} {pa} {e:?})");
        }
    }
}

/// Issue 13, "case 2: η ≤ 0.11 % (the paper's figure)", over stable
/// solutions (the default of `uq` and `ism`): the default adaptive run
/// against the ISM of 21 samples over stable solutions ([`case2_stable`]),
/// with the stability-boundary angles (some ISM samples stable, others
/// not) left out of η as `ism` does ([`ism::eta_reports`]). Its sweeps
/// are those of the run over all solutions (shared): this test adds the
/// verification sweeps of the stable run and the Hill verdicts.
#[test]
fn case_2_stable_bounds_meet_the_papers_eta_against_the_stable_ism_21() {
    let c = case2_stable();
    let (r, all) = (&c.run, &one_variable(2).run);
    // The same refinement as over all solutions (the verified error does
    // not depend on what the bounds are over): same collocation points.
    assert_eq!(r.points, all.points);
    assert!(r.stable.is_some(), "{}", r.stability_note);
    assert!(r.adaptivity.rounds.len() > 1, "{:?}", r.adaptivity);
    for e in ism::eta_reports(r, &c.ism) {
        eprintln!(
            "case 2 over stable solutions {}; boundary angles {}, their containment {:.4} %",
            eta_line(&e),
            e.boundary.angles,
            e.boundary.max_outside_percent
        );
        // The paper's η for case 2 (Section 6): 0.11 %.
        assert!(
            e.lower_max_percent <= 0.11 && e.upper_max_percent <= 0.11,
            "{}: {:.4} / {:.4} %",
            e.rotor,
            e.lower_max_percent,
            e.upper_max_percent
        );
        // Containment, at every angle with a stable ISM sample (boundary
        // angles included): within the 0.5 %.
        assert!(e.max_outside_percent <= 0.5, "{e:?}");
    }
}
