//! The CLI chain: `dualrub simulate --out DIR` writes a time history,
//! `dualrub measure --signal DIR/timehistory.csv --json` measures it, and
//! its components agree with `dualrub solve --out DIR`'s coefficients.csv.

/// Runs any `dualrub` command line in-process (the envelope module's
/// `run_argv` parses the whole CLI).
fn cli(argv: &[&str]) -> String {
    let mut out = Vec::new();
    dualrub::cli::run_argv(argv, &mut out).unwrap_or_else(|e| panic!("{argv:?}: {e}"));
    String::from_utf8(out).unwrap()
}

#[test]
fn simulate_measure_and_solve_outputs_agree_at_1065() {
    let dir = std::env::temp_dir().join(format!("dualrub-measure-cli-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    cli(&[
        "dualrub", "simulate", "--omega", "1065", "--out", d, "--json",
    ]);
    cli(&["dualrub", "solve", "--omega", "1065", "--out", d, "--json"]);
    for f in ["orbit.png", "spectrum.png"] {
        // Both commands draw both plots (solve's overwrite simulate's).
        let png = std::fs::read(dir.join(f)).unwrap();
        assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000, "{f}");
    }
    let sig = dir.join("timehistory.csv");
    let text = std::fs::read_to_string(&sig).unwrap();
    assert!(text.starts_with("t,x_l,y_l,x_h,y_h\n"));
    let out = cli(&[
        "dualrub",
        "measure",
        "--signal",
        sig.to_str().unwrap(),
        "--omega1",
        "1065",
        "--json",
    ]);
    let rec: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    // coefficients.csv: k1,k2,dof,cos,sin.
    let csv = std::fs::read_to_string(dir.join("coefficients.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("k1,k2,dof,cos,sin"));
    let rows: Vec<(i64, i64, String, f64, f64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[2].to_string(),
                f[3].parse().unwrap(),
                f[4].parse().unwrap(),
            )
        })
        .collect();
    assert_eq!(rows.len(), 31 * 4);
    for dof in ["x_l", "y_l", "x_h", "y_h"] {
        let mut top = 0.0f64;
        let mut err = 0.0f64;
        for (k1, k2, _, a, b) in rows.iter().filter(|r| r.2 == dof) {
            let c = rec["components"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["k1"] == *k1 && c["k2"] == *k2 && c["dof"] == dof)
                .unwrap();
            let (amp, ph) = (
                c["amplitude"].as_f64().unwrap(),
                c["phase"].as_f64().unwrap(),
            );
            // measure: A cos(ωt + φ) = A cos φ cos ωt − A sin φ sin ωt.
            let (ma, mb) = if (*k1, *k2) == (0, 0) {
                (amp * ph.cos(), 0.0)
            } else {
                (amp * ph.cos(), -amp * ph.sin())
            };
            top = top.max(a.hypot(*b));
            err = err.max((ma - a).hypot(mb - b));
        }
        // ≤ 1 % of the largest coefficient (HB vs simulation, as in
        // measure_agreement.rs).
        assert!(err / top <= 0.01, "{dof}: {:.3e}", err / top);
        eprintln!(
            "{dof}: max coefficient difference {:.2e} of the largest",
            err / top
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
