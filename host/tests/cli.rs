//! Tests of the `dualrub` binary (std::process::Command): exit codes,
//! stdout / stderr contents, and agreement of `--json` with the library.

use std::path::PathBuf;
use std::process::Output;

use dualrub::params_file::REFERENCE_TOML;
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Workspace64};

mod common;
use common::{assert_fails_naming, dualrub, stderr, stdout};

/// Writes a parameter file into the test's scratch directory.
fn param_file(name: &str, text: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// The reference file with the first occurrence of `from` replaced.
fn edited(from: &str, to: &str) -> String {
    assert!(REFERENCE_TOML.contains(from), "{from}");
    REFERENCE_TOML.replacen(from, to, 1)
}

fn solve_with_params(text: &str, name: &str) -> Output {
    let path = param_file(name, text);
    dualrub(&[
        "solve",
        "--omega",
        "1100",
        "--params",
        path.to_str().unwrap(),
    ])
}

#[test]
fn json_matches_the_library_at_1100() {
    let o = dualrub(&["solve", "--omega", "1100", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert_eq!(text.trim().lines().count(), 1, "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let obj = v.as_object().expect("one JSON object");
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "converged",
            "iterations",
            "omega1",
            "omega2",
            "r_h",
            "r_l",
            "residual_norm"
        ]
    );

    let model = RotorModel::reference();
    let mut ws = Box::new(Workspace64::new());
    let opts = NewtonOptions::default_for::<f64>();
    let sol = solve(&model, &mut ws, 1100.0, Guess::Linear, &opts).unwrap();
    assert_eq!(v["omega1"].as_f64(), Some(1100.0));
    assert_eq!(v["omega2"].as_f64(), Some(sol.omega2));
    assert_eq!(v["r_h"].as_f64(), Some(sol.r_h));
    assert_eq!(v["r_l"].as_f64(), Some(sol.r_l));
    assert_eq!(v["converged"].as_bool(), Some(true));
    assert_eq!(
        v["iterations"].as_u64(),
        Some(u64::from(sol.newton.iterations))
    );
    assert_eq!(v["residual_norm"].as_f64(), Some(sol.newton.residual_norm));
    assert!(
        sol.r_h > model.params().delta,
        "rubbing expected at 1100 rad/s"
    );
}

#[test]
fn params_file_of_the_reference_gives_the_same_result() {
    let path = param_file("reference", REFERENCE_TOML);
    let a = dualrub(&["solve", "--omega", "1100", "--json"]);
    let b = dualrub(&[
        "solve",
        "--omega",
        "1100",
        "--json",
        "--params",
        path.to_str().unwrap(),
    ]);
    assert!(b.status.success(), "{}", stderr(&b));
    assert_eq!(stdout(&a), stdout(&b));
}

#[test]
fn text_output_names_every_quantity() {
    let o = dualrub(&["solve", "--omega", "1100"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for key in ["r_l", "r_h", "omega2", "iterations", "residual"] {
        assert!(text.contains(key), "{key}: {text}");
    }
}

#[test]
fn missing_key_is_named() {
    let text: String = REFERENCE_TOML
        .lines()
        .filter(|l| !l.starts_with("Kc"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_fails_naming(&solve_with_params(&text, "missing"), &["`Kc`", "missing"]);
}

#[test]
fn unknown_key_is_named() {
    let text = edited("g   = 9.81", "g   = 9.81\nrho = 7800.0");
    assert_fails_naming(&solve_with_params(&text, "unknown"), &["`rho`", "unknown"]);
}

#[test]
fn wrong_type_is_named() {
    let text = edited("Khl = 5.05e8", "Khl = \"stiff\"");
    assert_fails_naming(&solve_with_params(&text, "type"), &["`Khl`", "number"]);
}

#[test]
fn negative_mass_names_mh() {
    let text = edited("mh  = 25.0", "mh  = -25.0");
    assert_fails_naming(&solve_with_params(&text, "mass"), &["`mh`"]);
}

#[test]
fn syntax_error_names_the_file() {
    let path = param_file("syntax", "[rotor\nml = 1.0\n");
    let o = dualrub(&[
        "solve",
        "--omega",
        "1100",
        "--params",
        path.to_str().unwrap(),
    ]);
    assert_fails_naming(&o, &["TOML", "cli-syntax.toml"]);
}

#[test]
fn unreadable_path_is_named() {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("no-such-dir/rotor.toml");
    let p = path.to_str().unwrap();
    let o = dualrub(&["solve", "--omega", "1100", "--params", p]);
    assert_fails_naming(&o, &[p]);
    // A directory is not a readable file either.
    let dir = env!("CARGO_TARGET_TMPDIR");
    assert_fails_naming(
        &dualrub(&["solve", "--omega", "1100", "--params", dir]),
        &[dir],
    );
}

#[test]
fn bad_omega_is_named() {
    for bad in ["-1", "nan", "NaN", "inf", "1e6", "fast"] {
        let o = dualrub(&["solve", "--omega", bad]);
        assert_fails_naming(&o, &["omega", bad]);
        let o = dualrub(&["solve", "--omega", bad, "--json"]);
        assert_fails_naming(&o, &["omega"]);
        assert!(o.stdout.is_empty());
    }
    assert_fails_naming(&dualrub(&["solve"]), &["--omega"]);
}

#[test]
fn newton_failure_exits_nonzero_with_a_record() {
    let o = dualrub(&[
        "solve",
        "--omega",
        "1100",
        "--json",
        "--max-iterations",
        "1",
    ]);
    assert_fails_naming(&o, &["did not converge"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["converged"].as_bool(), Some(false));
    assert!(v["error"].is_string());
    // Without --json: stderr only.
    let o = dualrub(&["solve", "--omega", "1100", "--max-iterations", "1"]);
    assert_fails_naming(&o, &["did not converge", "1100"]);
    assert!(o.stdout.is_empty());
}

#[test]
fn speed_ratio_outside_the_harmonic_set_names_lam() {
    let text = edited("lam = 1.2", "lam = 2.0");
    assert_fails_naming(&solve_with_params(&text, "lam"), &["`lam`"]);
}
