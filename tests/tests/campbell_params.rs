//! Campbell diagrams of edited parameter files (params_file → campbell):
//! limiting cases with answers known without the solver.

use dualrub::campbell::{campbell, modes, CampbellOptions, Whirl};
use dualrub::params_file::parse_model;
use dualrub_tests::edited_reference;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn equal_speeds_give_equal_lp_and_hp_critical_speeds() {
    // λ = 1: both unbalances run at ω1, the two excitation lines coincide.
    let model = parse_model(&edited_reference("lam = 1.2", "lam = 1.0")).unwrap();
    let d = campbell(&model, &CampbellOptions::up_to(3500.0)).unwrap();
    assert_eq!(d.critical_lp.len(), 2);
    assert_eq!(d.critical_lp.len(), d.critical_hp.len());
    for (a, b) in d.critical_lp.iter().zip(&d.critical_hp) {
        // Same root of the same function, refined to 1e-10.
        assert!(rel(a.omega1, b.omega1) < 1e-9, "{a:?} vs {b:?}");
        assert_eq!(a.track, b.track);
    }
}

#[test]
fn without_polar_inertia_there_is_no_gyroscopic_split() {
    // Jp → 0 (1e-9 kg m², must stay positive): the frequencies do not depend
    // on speed, forward and backward coincide, and the critical speeds are
    // the rest frequencies f: LP-excited at f, HP-excited at f / λ.
    let text = edited_reference("Jpl = 0.03", "Jpl = 1e-9");
    let text = text.replacen("Jph = 0.02", "Jph = 1e-9", 1);
    let model = parse_model(&text).unwrap();
    let lam = model.lambda();
    let rest: Vec<f64> = modes(&model, 0.0)
        .unwrap()
        .iter()
        .filter(|m| m.whirl() == Whirl::Forward)
        .map(|m| m.frequency())
        .collect();
    assert_eq!(rest.len(), 4);
    let d = campbell(&model, &CampbellOptions::up_to(3500.0)).unwrap();
    for t in &d.tracks {
        let f0 = t.points[0].frequency;
        for p in &t.points {
            // The residual gyroscopic effect is Jp/Jd ~ 2e-8 relative.
            assert!(
                rel(p.frequency, f0) < 1e-6,
                "{}: {} vs {f0}",
                t.label,
                p.frequency
            );
        }
    }
    let lp: Vec<f64> = d.critical_lp.iter().map(|c| c.omega1).collect();
    let hp: Vec<f64> = d.critical_hp.iter().map(|c| c.omega1).collect();
    let want_lp: Vec<f64> = rest.iter().copied().filter(|f| *f <= 3500.0).collect();
    let want_hp: Vec<f64> = rest
        .iter()
        .map(|f| f / lam)
        .filter(|w| *w <= 3500.0)
        .collect();
    assert_eq!(lp.len(), want_lp.len(), "{lp:?} vs {want_lp:?}");
    assert_eq!(hp.len(), want_hp.len(), "{hp:?} vs {want_hp:?}");
    for (g, w) in lp.iter().zip(&want_lp).chain(hp.iter().zip(&want_hp)) {
        assert!(rel(*g, *w) < 1e-6, "{g} vs {w}");
    }
}

#[test]
fn heavy_damping_still_gives_a_diagram() {
    // Bearing damping 100× the reference: some modes may become
    // overdamped (real eigenvalues are dropped); nothing may fail.
    let text = edited_reference("C1  = 1000.0", "C1  = 1e5")
        .replacen("C2  = 1000.0", "C2  = 1e5", 1)
        .replacen("C3  = 1000.0", "C3  = 1e5", 1);
    let model = parse_model(&text).unwrap();
    let d = campbell(&model, &CampbellOptions::up_to(3500.0)).unwrap();
    assert!(!d.tracks.is_empty());
    for c in d.critical_lp.iter().chain(&d.critical_hp) {
        let r = c.excitation.ratio(model.lambda());
        assert!(rel(c.frequency, r * c.omega1) < 1e-8, "{c:?}");
        assert!(c.damping_ratio > 0.0 && c.damping_ratio < 1.0);
    }
    // Zero damping is allowed too: then every eigenvalue is imaginary.
    let text = edited_reference("C1  = 1000.0", "C1  = 0")
        .replacen("C2  = 1000.0", "C2  = 0", 1)
        .replacen("C3  = 1000.0", "C3  = 0", 1);
    let model = parse_model(&text).unwrap();
    for m in modes(&model, 1000.0).unwrap() {
        assert!(m.damping_ratio().abs() < 1e-9, "{m:?}");
    }
    let d = campbell(&model, &CampbellOptions::up_to(3500.0)).unwrap();
    assert_eq!((d.critical_lp.len(), d.critical_hp.len()), (2, 2));
}
