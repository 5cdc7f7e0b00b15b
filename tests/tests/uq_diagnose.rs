//! Issue 13, diagnostics of the interval UQ's accuracy (all `#[ignore]`d,
//! run by hand with the environment variables their ignore reasons name):
//! the adaptive rounds of chosen cases, η over stable solutions point by
//! point against the ISM, and one verification point in detail. Split
//! from `uq_accuracy.rs` (the accuracy tests themselves).

use dualrub::core::RotorParams;
use dualrub::uq::ism;
use dualrub::uq::{self, IntervalModel, UqResult, UqSettings};

use crate::uq_accuracy::env_cases;

/// Diagnostic: the adaptive rounds of the cases in `UQ_CASES` (default
/// all nine), with the tolerance `UQ_TOL` (default 0.1 %).
#[test]
#[ignore = "diagnostic (nine adaptive UQ runs): UQ_CASES=1,2 cargo test -p dualrub-tests --test suite -- --ignored --nocapture uq_diagnose::adaptive_rounds_report"]
fn adaptive_rounds_report() {
    let cases = env_cases();
    let tol = std::env::var("UQ_TOL").map_or(0.1, |t| t.parse().unwrap());
    for n in cases {
        let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(n).unwrap()).unwrap();
        let s = UqSettings {
            tol: Some(tol),
            ..UqSettings::default()
        };
        let t = std::time::Instant::now();
        let r = uq::run_uq(&space, &s, &|_, _| {}).unwrap();
        eprintln!(
            "case {n}: {:.1} s, {}",
            t.elapsed().as_secs_f64(),
            r.adaptivity.stop_reason
        );
        for rd in &r.adaptivity.rounds {
            eprintln!(
                "  q = {} sweeps {} err {:?}",
                rd.order, rd.sweeps, rd.error_percent
            );
            for e in rd.rotors.iter().flatten() {
                eprintln!(
                    "    {}: eta {:.4} %, amp {:.3} um ({:.4} %)",
                    e.rotor,
                    e.eta_max_percent,
                    e.amplitude_max_m * 1e6,
                    e.amplitude_rel_max_percent
                );
            }
        }
        if let Some(v) = &r.verification {
            for e in &v.rotors {
                eprintln!(
                    "  chosen {}: eta at {:?}; amp_rel at {:?}",
                    e.rotor, e.eta_at, e.amplitude_rel_at
                );
            }
        }
    }
}

/// The diagnostics' UQ run: `uq::run_uq`, then its stop reason and its
/// elements (box and order) printed.
fn run_and_report(n: u32, space: &IntervalModel, s: &UqSettings) -> UqResult {
    let r = uq::run_uq(space, s, &|_, _| {}).unwrap();
    eprintln!("case {n}: {}", r.adaptivity.stop_reason);
    for e in &r.piecewise.elements {
        eprintln!(
            "  element {:?}..{:?} q = {}",
            e.cell.lo, e.cell.hi, e.cell.order
        );
    }
    r
}

/// Diagnostic: where the bounds over stable solutions (the CLI default,
/// `--tol 0.1 %`) miss the stable ISM of `UQ_M` samples per variable
/// (default 21) in case `UQ_CASE` (default 2): at the worst angle samples
/// of η, the bounds, the ISM envelope, each element's own min/max, the
/// collocation and ISM samples' ρ and stability there, and the surrogate's
/// value at each ISM sample.
#[test]
#[ignore = "diagnostic: UQ_CASE=2 UQ_M=21 cargo test -p dualrub-tests --test suite -- --ignored --nocapture diagnose_stable_eta"]
fn diagnose_stable_eta_against_ism() {
    let env = |k: &str| std::env::var(k).ok();
    let n: u32 = env("UQ_CASE").map_or(2, |v| v.parse().unwrap());
    let m: usize = env("UQ_M").map_or(21, |v| v.parse().unwrap());
    let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(n).unwrap()).unwrap();
    let s = UqSettings {
        tol: Some(env("UQ_TOL").map_or(0.1, |v| v.parse().unwrap())),
        budget: env("UQ_BUDGET").map(|v| v.parse().unwrap()),
        ..UqSettings::default()
    };
    let r = run_and_report(n, &space, &s);
    if let Some(v) = &r.verification {
        for e in &v.rotors {
            eprintln!(
                "  verified {}: eta {:.4} % at {:?} (rho {:.4}), amp {:.4} % at {:?}",
                e.rotor,
                e.eta_max_percent,
                e.eta_at,
                e.eta_at_rho,
                e.amplitude_rel_max_percent,
                e.amplitude_rel_at
            );
        }
    }
    let ir = crate::ism::plain_ism(&space, &r.nominal, &s.sweep, m);
    let eta = ism::eta_reports(&r, &ir);
    for (k, e) in eta.iter().enumerate() {
        let l = &r.nominal.layouts[k];
        eprintln!(
            "{}; mask {:?}",
            crate::uq_accuracy::eta_line(e),
            r.stable
                .as_ref()
                .map(|m| (m.method, m.constrained[k], m.unstable[k]))
        );
        // The five worst angle samples of each side.
        for (side, v) in [("lower", &e.eta_lo), ("upper", &e.eta_hi)] {
            let mut idx: Vec<usize> = (0..v.len()).filter(|&j| v[j].is_finite()).collect();
            idx.sort_by(|&a, &b| v[b].total_cmp(&v[a]));
            for &j in idx.iter().take(3) {
                let (part, _) = l.angle(j);
                let (w, a) = l.to_cartesian(j, r.nominal.rho[k][j]);
                eprintln!(
                    "  {side} j {j} (sector {part}, nominal at {w:.2} rad/s, r {:.3} um): eta {:.4} %; bounds [{:.6}, {:.6}], ISM [{:.6}, {:.6}], ISM unstable at {} of {}, mask stable {:?}",
                    a * 1e6,
                    v[j],
                    r.bounds[k].rho_lo[j],
                    r.bounds[k].rho_hi[j],
                    ir.envelope.lo[k][j],
                    ir.envelope.hi[k][j],
                    ir.envelope.unstable_at[k][j],
                    ir.envelope.count,
                    r.stable.as_ref().map(|m| m.stable[k][j])
                );
                for (ei, el) in r.piecewise.elements.iter().enumerate() {
                    let (lo, hi) = el.surrogates[k].bounds();
                    eprintln!(
                        "    element {ei}: surrogate min/max [{:.6}, {:.6}]",
                        lo[j], hi[j]
                    );
                }
                for (g, sm) in r.points.iter().zip(&r.samples) {
                    let u = uq::stable::sample_intervals(l, k, sm)
                        .map(|iv| uq::stable::unstable_samples(l, &iv)[j]);
                    eprintln!("    colloc {g:?}: rho {:.6} unstable {u:?}", sm.rho[k][j]);
                }
                for ks in &ir.kept {
                    let sur = r.piecewise.eval(k, &ks.gamma)[j];
                    eprintln!(
                        "    ism {:?}: rho {:.6} unstable {:?} surrogate {:.6} ({:+.4} %)",
                        ks.gamma,
                        ks.rho[k][j],
                        ks.unstable[k].as_ref().map(|u| u[j]),
                        sur,
                        (sur - ks.rho[k][j]) / ks.rho[k][j] * 100.0
                    );
                }
                for locus in uq::stable::fold_tip_loci(l, k, &r.samples) {
                    let g = uq::stable::sample_coordinate(l, j);
                    if locus.first().is_some_and(|p| p.0 <= g)
                        && locus.last().is_some_and(|p| p.0 >= g)
                    {
                        eprintln!("    fold-tip locus over g_j {g:.5}: {locus:?}");
                    }
                }
            }
        }
    }
}

/// Diagnostic: the surrogate of the default adaptive run of case `UQ_CASE`
/// (over all solutions, as `nine_cases_against_ism_and_the_verification_set`)
/// against a real sweep at `UQ_GAMMA` (comma-separated), rotor `UQ_ROTOR`,
/// at the angle samples `UQ_J` ± 12: ρ, ρ̃, η, the point (ω, r) of both
/// curves and the amplitude error at the same speed.
#[test]
#[ignore = "diagnostic: UQ_CASE=6 UQ_GAMMA=-0.9 UQ_ROTOR=0 UQ_J=7000 cargo test -p dualrub-tests --test suite -- --ignored --nocapture diagnose_point"]
fn diagnose_point() {
    let env = |k: &str| std::env::var(k).ok();
    let n: u32 = env("UQ_CASE").map_or(6, |v| v.parse().unwrap());
    let g: Vec<f64> = env("UQ_GAMMA")
        .unwrap_or_else(|| "-0.9".into())
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let k: usize = env("UQ_ROTOR").map_or(0, |v| v.parse().unwrap());
    let jc: Option<usize> = env("UQ_J").map(|v| v.parse().unwrap());
    let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(n).unwrap()).unwrap();
    let s = UqSettings {
        include_unstable: true,
        tol: Some(0.1),
        budget: env("UQ_BUDGET").map(|v| v.parse().unwrap()),
        ..UqSettings::default()
    };
    let r = run_and_report(n, &space, &s);
    let smp = uq::sample_rho_assessed(&space, &r.nominal, &s.sweep, &g, false).unwrap();
    let l = &r.nominal.layouts[k];
    let rs = r.piecewise.eval(k, &g);
    let amps = uq::verify::amplitude_errors(l, &rs, &smp.rho[k]);
    eprintln!("element {} at {g:?}", r.piecewise.index_of(&g));
    let arg = |v: Vec<f64>| {
        (0..v.len())
            .max_by(|&a, &b| v[a].total_cmp(&v[b]))
            .unwrap_or(0)
    };
    let j_eta = arg((0..l.len())
        .map(|j| ((rs[j] - smp.rho[k][j]) / smp.rho[k][j]).abs())
        .collect());
    let j_amp = arg(amps.iter().map(|a| a.map_or(0.0, |(d, a)| d / a)).collect());
    eprintln!("max eta at j {j_eta}, max amplitude error at j {j_amp}");
    let centres: Vec<usize> = jc.map_or(vec![j_eta, j_amp], |j| vec![j]);
    for &jc in &centres {
        eprintln!("around j {jc}:");
        for j in jc.saturating_sub(12)..(jc + 13).min(l.len()) {
            let (w, a) = l.to_cartesian(j, smp.rho[k][j]);
            let (ws, as_) = l.to_cartesian(j, rs[j]);
            eprintln!(
            "  j {j} sector {}: rho {:.5} sur {:.5} ({:+.4} %); sample ({w:.3}, {:.4} um), surrogate ({ws:.3}, {:.4} um); amplitude error {:?}",
            l.angle(j).0,
            smp.rho[k][j],
            rs[j],
            (rs[j] - smp.rho[k][j]) / smp.rho[k][j] * 100.0,
            a * 1e6,
            as_ * 1e6,
            amps[j].map(|(d, a)| format!("{:.3} um ({:.3} %)", d * 1e6, d / a * 100.0))
        );
        }
    }
    // ρ_j at the centre angles: the collocation samples.
    for (p, sm) in r.points.iter().zip(&r.samples) {
        let v: Vec<String> = centres
            .iter()
            .map(|&j| format!("{:.5}", sm.rho[k][j]))
            .collect();
        eprintln!("  colloc {p:?}: rho_j {v:?}");
    }
}

/// Diagnostic (issue 13, the n = 3 cases): ρ_j of real sweeps along the
/// three lines through the box corner `UQ_CORNER` (default case 9's
/// [−1, −1, 1], where its η is largest), one variable moving at a time
/// over 11 points, at the angle samples `UQ_JS` of rotor `UQ_ROTOR`, with
/// each sweep's first rub band: a kink of ρ_j(γ) where contact starts
/// shows as a jump of the slope between neighbouring points.
#[test]
#[ignore = "diagnostic: UQ_CASE=9 UQ_CORNER=-1,-1,1 UQ_ROTOR=0 UQ_JS=1165,2589 cargo test -p dualrub-tests --test suite -- --ignored --nocapture uq_diagnose::slice"]
fn slice_through_a_corner() {
    let env = |k: &str| std::env::var(k).ok();
    let list = |v: String| -> Vec<f64> { v.split(',').map(|x| x.parse().unwrap()).collect() };
    let n: u32 = env("UQ_CASE").map_or(9, |v| v.parse().unwrap());
    let corner = env("UQ_CORNER").map_or(vec![-1.0, -1.0, 1.0], list);
    let k: usize = env("UQ_ROTOR").map_or(0, |v| v.parse().unwrap());
    let js: Vec<usize> = env("UQ_JS")
        .map_or(vec![1165.0, 2589.0], list)
        .into_iter()
        .map(|j| j as usize)
        .collect();
    let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(n).unwrap()).unwrap();
    let s = UqSettings {
        include_unstable: true,
        budget: Some(0),
        ..UqSettings::default()
    };
    let r = uq::run_uq(&space, &s, &|_, _| {}).unwrap();
    for d in 0..corner.len() {
        eprintln!("variable {d} moving from the corner {corner:?}:");
        let pts: Vec<Vec<f64>> = (0..=10)
            .map(|i| {
                let mut g = corner.clone();
                g[d] = -1.0 + 0.2 * i as f64;
                g
            })
            .collect();
        let smp =
            uq::run_samples_assessed(&r.space, &r.nominal, &s.sweep, &pts, &|_| {}, false).unwrap();
        for (g, sm) in pts.iter().zip(&smp) {
            let rho: Vec<String> = js.iter().map(|&j| format!("{:.4}", sm.rho[k][j])).collect();
            let band = sm
                .rub_bands
                .first()
                .map(|b| format!("{:.2}..{:.2}", b.0, b.1));
            eprintln!(
                "  gamma_{d} = {:+.1}: rho_j {rho:?}; surrogate {:?}; {} rub bands, first {band:?}",
                g[d],
                js.iter()
                    .map(|&j| format!("{:.4}", r.piecewise.eval(k, g)[j]))
                    .collect::<Vec<_>>(),
                sm.rub_bands.len()
            );
        }
    }
}
