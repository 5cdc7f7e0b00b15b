//! The host's solve path against the core's `solve` (same code path, exact
//! equality), and the atomic writer on a JSON record.

use dualrub::params_file::parse_model;
use dualrub::solve::{newton_options, solve_linear, SolveRecord};
use dualrub::write_atomic;
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Workspace64};

#[test]
fn host_solve_equals_core_solve() {
    let model = parse_model(dualrub::params_file::REFERENCE_TOML).unwrap();
    let opts = NewtonOptions::default_for::<f64>();
    assert_eq!(newton_options(50), opts);
    for omega in [600.0, 1100.0, 1300.0] {
        let host = solve_linear(&model, omega, &opts).unwrap();
        let mut ws = Box::new(Workspace64::new());
        let core = solve(
            &RotorModel::reference(),
            &mut ws,
            omega,
            Guess::Linear,
            &opts,
        )
        .unwrap();
        assert_eq!(host, core, "omega = {omega}");
    }
}

#[test]
fn rubbing_at_1100() {
    let model = RotorModel::reference();
    let sol = solve_linear(&model, 1100.0, &NewtonOptions::default_for::<f64>()).unwrap();
    assert!(sol.r_h > model.params().delta);
    assert!(sol.newton.residual_norm.is_finite());
}

#[test]
fn json_record_roundtrips_exactly_through_a_file() {
    let model = RotorModel::reference();
    let sol = solve_linear(&model, 1100.0, &NewtonOptions::default_for::<f64>()).unwrap();
    let record = SolveRecord::converged(&sol);
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("host-solve-record.json");
    write_atomic(&path, serde_json::to_string(&record).unwrap().as_bytes()).unwrap();
    let back: SolveRecord = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(back, record);
    assert_eq!(back.r_h, Some(sol.r_h));
}
