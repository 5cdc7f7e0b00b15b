//! `dualrub sweep` from the command line: outputs and bad input.

use std::path::Path;

mod common;
use common::{bin as dualrub, scratch as tmpdir};

fn files_in(d: &Path) -> Vec<String> {
    match std::fs::read_dir(d) {
        Ok(rd) => rd
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    }
}

#[test]
fn sweep_writes_csv_and_json_with_the_public_columns() {
    let d = tmpdir("ok");
    let out = dualrub()
        .args(["sweep", "--from", "800", "--to", "1000", "--out"])
        .arg(&d)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(d.join("sweep.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("omega1,omega2,r_l,r_h,arc_length,newton_iterations,in_contact"));
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert!(rows.len() > 10);
    let first: f64 = rows[0][0].parse().unwrap();
    let last: f64 = rows[rows.len() - 1][0].parse().unwrap();
    assert_eq!((first, last), (800.0, 1000.0));
    // The first rub band (≈871–909 rad/s) is inside this range.
    assert!(rows.iter().any(|r| r[6] == "true"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(json["complete"], true);
    assert_eq!(json["rub_bands"].as_array().unwrap().len(), 1);
    assert_eq!(json["parameters"]["delta"], 2.8e-4);
    assert!(json["stats"]["elapsed_s"].as_f64().unwrap() > 0.0);
    // Plots: a PNG (signature) and an SVG document, both non-trivial.
    let png = std::fs::read(d.join("sweep.png")).unwrap();
    assert!(png.len() > 10_000 && png.starts_with(b"\x89PNG"));
    let svg = std::fs::read_to_string(d.join("sweep.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("clearance"));
    // No temporary files are left.
    assert!(
        files_in(&d).iter().all(|f| !f.ends_with(".tmp")),
        "{:?}",
        files_in(&d)
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_input_fails_cleanly_without_partial_files() {
    let d = tmpdir("bad");
    let params =
        std::env::temp_dir().join(format!("dualrub-cli-sweep-bad-{}.toml", std::process::id()));
    std::fs::write(&params, "[rotor]\nml = 1.0\n").unwrap();
    let blocker =
        std::env::temp_dir().join(format!("dualrub-cli-sweep-file-{}", std::process::id()));
    std::fs::write(&blocker, "not a directory").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--from".into(), "1000".into(), "--to".into(), "900".into()],
            "--to",
        ),
        (
            vec!["--from".into(), "500".into(), "--to".into(), "500".into()],
            "--to",
        ),
        (vec!["--from".into(), "-5".into()], "--from"),
        (vec!["--to".into(), "-1".into()], "--to"),
        (vec!["--to".into(), "nan".into()], "--to"),
        (
            vec!["--params".into(), "/nonexistent/rotor.toml".into()],
            "/nonexistent/rotor.toml",
        ),
        (
            vec!["--params".into(), params.to_string_lossy().into_owned()],
            "missing",
        ),
    ];
    for (args, needle) in cases {
        let out = dualrub()
            .arg("sweep")
            .args(&args)
            .arg("--out")
            .arg(&d)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(err.contains(needle), "{args:?}: stderr {err}");
        assert!(files_in(&d).is_empty(), "{args:?} left {:?}", files_in(&d));
    }
    // Output directory below a regular file: cannot be created.
    let bad_out = blocker.join("sub");
    let out = dualrub()
        .args(["sweep", "--to", "100", "--out"])
        .arg(&bad_out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains(&*bad_out.to_string_lossy()), "{err}");
    let _ = std::fs::remove_file(&params);
    let _ = std::fs::remove_file(&blocker);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sweep_stability_columns_changes_and_no_stability_flag() {
    let d = tmpdir("stab");
    let out = dualrub()
        .args([
            "sweep",
            "--from",
            "1000",
            "--to",
            "1200",
            "--no-plots",
            "--out",
        ])
        .arg(&d)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(d.join("sweep.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.ends_with(",d_omega_ds,stable,max_exponent"),
        "{header}"
    );
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    // The middle branch (dω1/ds < 0) is unstable, with a positive exponent.
    let middle: Vec<_> = rows
        .iter()
        .filter(|r| r[8].parse::<f64>().unwrap() < -0.01)
        .collect();
    assert!(!middle.is_empty());
    for r in &middle {
        assert_eq!(r[9], "false", "{r:?}");
        assert!(r[10].parse::<f64>().unwrap() > 0.0);
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("sweep.json")).unwrap()).unwrap();
    let ch = json["stability_changes"].as_array().unwrap();
    assert_eq!(ch.len(), 2);
    assert_eq!(ch[0]["kind"], "real");
    let fold = json["folds"][0]["omega1"].as_f64().unwrap();
    assert!((ch[0]["omega1"].as_f64().unwrap() - fold).abs() < 0.01);
    // --no-stability: same columns, empty cells, null changes.
    let out = dualrub()
        .args([
            "sweep",
            "--from",
            "1000",
            "--to",
            "1200",
            "--no-plots",
            "--no-stability",
            "--out",
        ])
        .arg(&d)
        .output()
        .unwrap();
    assert!(out.status.success());
    let csv = std::fs::read_to_string(d.join("sweep.csv")).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .ends_with(",stable,max_exponent"));
    assert!(csv.lines().skip(1).all(|l| l.ends_with(",,")));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("sweep.json")).unwrap()).unwrap();
    assert!(json["stability_changes"].is_null());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn solve_json_reports_stability() {
    // 3000 rad/s: the friction-driven whirl (unstable, complex exponent);
    // 1100 rad/s lower branch: stable.
    for (omega, stable) in [("3000", false), ("1100", true)] {
        let out = dualrub()
            .args(["solve", "--omega", omega, "--json", "--stability"])
            .output()
            .unwrap();
        assert!(out.status.success());
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["stable"], stable, "{v}");
        assert_eq!(v["max_exponent"].as_f64().unwrap() < 0.0, stable);
    }
    // Without --stability the record keeps its documented keys only.
    let out = dualrub()
        .args(["solve", "--omega", "3000", "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v.get("stable").is_none() && v.get("max_exponent").is_none());
}
