//! `dualrub campbell` through the binary: JSON keys and values, the table,
//! output files, and clean failures on bad input (no partial files).

use std::path::PathBuf;

use dualrub::campbell::{campbell, CampbellOptions};
use dualrub::params_file::REFERENCE_TOML;
use dualrub_core::RotorModel;

mod common;
use common::{assert_fails_naming, dualrub, entries, scratch, stderr, stdout};

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

#[test]
fn json_has_the_public_keys_and_the_library_values() {
    let o = dualrub(&["campbell", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert_eq!(text.trim().lines().count(), 1, "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cs = v["critical_speeds"]
        .as_object()
        .expect("critical_speeds object");
    let mut keys: Vec<&str> = cs.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["hp_excited", "lp_excited"]);
    let lp = floats(&cs["lp_excited"]);
    let hp = floats(&cs["hp_excited"]);
    // The binary runs the library with the default options: exact equality
    // (JSON floats round-trip).
    let d = campbell(&RotorModel::reference(), &CampbellOptions::up_to(3500.0)).unwrap();
    let want_lp: Vec<f64> = d.critical_lp.iter().map(|c| c.omega1).collect();
    let want_hp: Vec<f64> = d.critical_hp.iter().map(|c| c.omega1).collect();
    assert_eq!(lp, want_lp);
    assert_eq!(hp, want_hp);
    assert_eq!(lp.len(), 2);
    assert_eq!(hp.len(), 2);
    // 0.03 %: the four-to-five figures quoted in host/data/rotor.toml.
    for (g, w) in hp.iter().chain(&lp).zip([885.8, 2787.0, 1065.2, 3349.0]) {
        assert!((g - w).abs() < 3e-4 * w, "{g} vs {w}");
    }
    assert_eq!(v["lambda"], 1.2);
    assert_eq!(v["omega_max"], 3500.0);
    let details = v["critical_details"]["hp_excited"].as_array().unwrap();
    assert_eq!(details[0]["mode"], "F1");
    assert_eq!(details[1]["mode"], "F2");
    assert_eq!(v["modes"].as_array().unwrap().len(), 8);
}

#[test]
fn to_limits_the_range() {
    let o = dualrub(&["campbell", "--to", "1000", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(floats(&v["critical_speeds"]["lp_excited"]).is_empty());
    let hp = floats(&v["critical_speeds"]["hp_excited"]);
    assert_eq!(hp.len(), 1);
    assert!((hp[0] - 885.8).abs() < 0.3, "{hp:?}");
}

#[test]
fn table_lists_the_critical_speeds_and_modes() {
    let o = dualrub(&["campbell"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = stdout(&o);
    for needle in [
        "critical speeds",
        "885.79",
        "1065.22",
        "2786.55",
        "3348.74",
        "HP unbalance",
        "LP unbalance",
        "F1",
        "B4",
        "forward",
        "backward",
    ] {
        assert!(t.contains(needle), "{needle}: {t}");
    }
    assert!(!t.trim_start().starts_with('{'), "{t}");
}

#[test]
fn out_dir_gets_json_svg_and_png() {
    let dir = scratch("out").join("nested");
    let o = dualrub(&[
        "campbell",
        "--to",
        "2000",
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        entries(&dir),
        ["campbell.json", "campbell.png", "campbell.svg"]
    );
    let png = std::fs::read(dir.join("campbell.png")).unwrap();
    assert!(png.len() > 10_000, "{}", png.len());
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(dir.join("campbell.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("Campbell diagram") && svg.contains("forward whirl"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("campbell.json")).unwrap()).unwrap();
    let stdout_json: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(json["critical_speeds"], stdout_json["critical_speeds"]);
    let tracks = json["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 8);
    assert!(tracks[0]["points"].as_array().unwrap().len() > 100);
    std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
}

#[test]
fn bad_to_values_fail_cleanly() {
    for bad in ["0", "-5", "nan", "inf", "-inf", "fast", "", "1e6"] {
        let o = dualrub(&["campbell", "--to", bad]);
        assert_fails_naming(&o, &["--to", "upper LP speed"]);
        assert!(stdout(&o).is_empty(), "{bad}");
    }
}

#[test]
fn bad_params_fail_cleanly_without_files() {
    let dir = scratch("badparams");
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("campbell-cli-bad.toml");
    std::fs::write(
        &path,
        REFERENCE_TOML.replacen("mh  = 25.0", "mh  = -25.0", 1),
    )
    .unwrap();
    let o = dualrub(&[
        "campbell",
        "--params",
        path.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_fails_naming(&o, &["`mh`", "campbell-cli-bad.toml"]);
    assert!(!dir.exists(), "output directory created on failure");
    let o = dualrub(&["campbell", "--params", "/nonexistent/rotor.toml"]);
    assert_fails_naming(&o, &["/nonexistent/rotor.toml"]);
}

#[test]
fn unwritable_out_dir_fails_cleanly() {
    // A directory below a regular file cannot be created (works as root too).
    let file = scratch("plainfile");
    std::fs::write(&file, b"not a directory").unwrap();
    let dir = file.join("out");
    let o = dualrub(&["campbell", "--out", dir.to_str().unwrap()]);
    assert_fails_naming(&o, &["cannot write", dir.to_str().unwrap()]);
    assert!(stdout(&o).is_empty());
    assert_eq!(std::fs::read(&file).unwrap(), b"not a directory");
    std::fs::remove_file(&file).unwrap();
}

#[test]
fn failure_leaves_existing_outputs_alone() {
    let dir = scratch("keep");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("campbell.png"), b"old").unwrap();
    let o = dualrub(&[
        "campbell",
        "--params",
        "/nonexistent/rotor.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert_eq!(entries(&dir), ["campbell.png"]);
    assert_eq!(std::fs::read(dir.join("campbell.png")).unwrap(), b"old");
    std::fs::remove_dir_all(&dir).unwrap();
}
