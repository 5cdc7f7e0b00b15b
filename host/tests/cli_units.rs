//! Units and unit-mistake warnings through the binary: speeds in rpm/Hz,
//! amplitudes in µm in text output, plausibility warnings on stderr,
//! "did you mean" for parameter-file typos.

use std::path::PathBuf;
use std::process::Output;

use dualrub::params_file::REFERENCE_TOML;

mod common;
use common::{dualrub, text};

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", text(&o.stderr));
    serde_json::from_str(&text(&o.stdout)).unwrap()
}

fn param_file(name: &str, from: &str, to: &str) -> PathBuf {
    assert!(REFERENCE_TOML.contains(from));
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("units-{name}.toml"));
    std::fs::write(&path, REFERENCE_TOML.replacen(from, to, 1)).unwrap();
    path
}

#[test]
fn rpm_and_hz_are_the_same_speed_as_rad_per_s() {
    // 10000 rpm = 10000·2π/60 rad/s; 175 Hz = 175·2π rad/s (independent
    // conversions here; the binary's printed omega1 must round-trip).
    for (arg, rad_s) in [
        ("10000rpm", 10000.0 * std::f64::consts::PI / 30.0),
        ("175Hz", 175.0 * 2.0 * std::f64::consts::PI),
    ] {
        let a = json(&dualrub(&["solve", "--omega", arg, "--json"]));
        let b = json(&dualrub(&[
            "solve",
            "--omega",
            &format!("{rad_s}"),
            "--json",
        ]));
        let w = a["omega1"].as_f64().unwrap();
        assert!((w - rad_s).abs() <= 1e-12 * rad_s, "{arg}: {w}");
        // Same speed to the last bit → the same solve.
        assert_eq!(a["r_h"], b["r_h"], "{arg}");
    }
}

#[test]
fn text_output_gives_micrometres() {
    let j = json(&dualrub(&["solve", "--omega", "1100", "--json"]));
    let o = dualrub(&["solve", "--omega", "1100"]);
    assert!(o.status.success());
    let out = text(&o.stdout);
    for key in ["r_h", "r_l"] {
        let um = j[key].as_f64().unwrap() * 1e6;
        let want = format!("{um:.2} µm");
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with(key))
            .unwrap();
        assert!(line.contains(&want), "{key}: want {want} in {line}");
    }
    assert!(out.contains("280.00 µm"), "clearance in µm: {out}");
}

#[test]
fn implausible_bare_speed_warns_on_stderr() {
    let o = dualrub(&[
        "solve",
        "--omega",
        "10000",
        "--json",
        "--max-iterations",
        "3",
    ]);
    let err = text(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("10000rpm"),
        "stderr: {err}"
    );
    // Written with a unit: no warning.
    let o = dualrub(&[
        "solve",
        "--omega",
        "10000rad/s",
        "--json",
        "--max-iterations",
        "3",
    ]);
    assert!(!text(&o.stderr).contains("warning"), "{}", text(&o.stderr));
    let o = dualrub(&["solve", "--omega", "1100", "--json"]);
    assert!(text(&o.stderr).is_empty(), "{}", text(&o.stderr));
}

#[test]
fn clearance_in_mm_warns_but_runs() {
    let p = param_file("delta-mm", "delta = 2.8e-4", "delta = 0.28");
    let o = dualrub(&["solve", "--omega", "1100", "--params", p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("`delta` = 0.28 m") && err.contains("2.8e-4"),
        "stderr: {err}"
    );
    // No contact with a 28 cm clearance.
    assert!(text(&o.stdout).contains("no contact"));
}

#[test]
fn typo_in_a_key_gets_a_did_you_mean() {
    let p = param_file("typo", "delta = 2.8e-4", "detla = 2.8e-4");
    let o = dualrub(&["solve", "--omega", "1100", "--params", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("unknown key `detla`") && err.contains("did you mean `delta`?"),
        "{err}"
    );
}

#[test]
fn uncertain_name_typo_gets_a_did_you_mean() {
    let o = dualrub(&["uq", "--uncertain", "dleta=5%", "--out", "/nonexistent/x"]);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(err.contains("did you mean `delta`?"), "{err}");
}

#[test]
fn ism_prints_the_expected_duration_first() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("units-ism");
    let _ = std::fs::remove_dir_all(&dir);
    let o = dualrub(&[
        "ism",
        "--case",
        "2",
        "--samples",
        "2",
        "--no-checkpoint",
        "--no-plots",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    let first = out.lines().next().unwrap();
    assert!(
        first.starts_with("ism: 2 sweeps (2^1); expected about ") && first.contains(" s"),
        "{out}"
    );
    assert!(out.lines().nth(1).unwrap().contains("2 of 2 done"), "{out}");
}

#[test]
fn campbell_plot_in_rpm_and_hz() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("units-campbell");
    let _ = std::fs::remove_dir_all(&dir);
    let o = dualrub(&[
        "campbell",
        "--to",
        "14000rpm",
        "--plot-units",
        "rpm-hz",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // 14000 rpm = 1466.08 rad/s is the diagram's end.
    assert!(
        text(&o.stdout).contains("omega1 = 0 .. 1466.07"),
        "{}",
        text(&o.stdout)
    );
    let svg = std::fs::read_to_string(dir.join("campbell.svg")).unwrap();
    assert!(svg.contains("[rpm]") && svg.contains("[Hz]"));
    assert!(dir.join("campbell.png").exists());
}
