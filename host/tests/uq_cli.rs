//! The `dualrub uq`, `ism` and `cases` subcommands through the binary:
//! outputs and their public keys/columns, bad input, and a killed ISM run
//! that resumes from its checkpoint.

use std::process::Stdio;
use std::time::{Duration, Instant};

mod common;
use common::{assert_fails_naming, dualrub, lossy as text, scratch};

#[test]
fn bad_input_fails_cleanly() {
    let d = scratch("bad");
    let out = d.to_str().unwrap();
    assert_fails_naming(
        &dualrub(&["uq", "--uncertain", "e9=10%", "--out", out]),
        &["unknown parameter `e9`"],
    );
    assert_fails_naming(
        &dualrub(&["uq", "--uncertain", "E1=10%", "--out", out]),
        &["did you mean `e1`"],
    );
    assert_fails_naming(
        &dualrub(&["uq", "--uncertain", "e1=0%", "--out", out]),
        &["> 0 %"],
    );
    assert_fails_naming(
        &dualrub(&["uq", "--uncertain", "Kc=100%", "--out", out]),
        &["< 100 %"],
    );
    assert_fails_naming(
        &dualrub(&["uq", "--uncertain", "e1=-5%", "--out", out]),
        &["> 0 %"],
    );
    assert_fails_naming(&dualrub(&["uq", "--case", "10", "--out", out]), &["1 to 9"]);
    assert_fails_naming(&dualrub(&["ism", "--case", "0", "--out", out]), &["1 to 9"]);
    assert_fails_naming(&dualrub(&["uq", "--out", out]), &["--case"]);
    for tol in ["0", "-1%", "abc", "100"] {
        let arg = format!("--tol={tol}");
        assert_fails_naming(
            &dualrub(&["uq", "--case", "2", &arg, "--out", out]),
            &["--tol", tol],
        );
    }
    assert_fails_naming(
        &dualrub(&["uq", "--case", "2", "--uncertain", "e1=1%", "--out", out]),
        &["cannot be used with"],
    );
    assert_fails_naming(
        &dualrub(&["ism", "--case", "2", "--samples", "1", "--out", out]),
        &["--samples"],
    );
    // `ism` takes `uq`'s adaptive options (off by default): checked before
    // any sweep.
    assert_fails_naming(
        &dualrub(&["ism", "--case", "2", "--tol=abc", "--out", out]),
        &["--tol", "abc"],
    );
    assert_fails_naming(
        &dualrub(&["ism", "--case", "2", "--budget", "5", "--out", out]),
        &["--tol"],
    );
    // Origins under which the deterministic curve is not single-valued.
    assert_fails_naming(
        &dualrub(&[
            "uq",
            "--case",
            "2",
            "--origins",
            "0,887,967,1110,1500",
            "--out",
            out,
        ]),
        &["not single-valued", "sector 3"],
    );
    assert!(
        !d.join("uq.json").exists(),
        "a failed run leaves no outputs"
    );
}

#[test]
fn uq_writes_bounds_json_and_plots() {
    let d = scratch("uq");
    // `--budget 0`: one round (q = 4, 10 sweeps); its verified error
    // (0.87 %) exceeds the default --tol 0.1 %, so the budget runs out,
    // which is reported, and the run succeeds.
    let o = dualrub(&[
        "uq",
        "--case",
        "2",
        "--budget",
        "0",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("budget exhausted"),
        "{}",
        text(&o.stdout)
    );
    let csv = std::fs::read_to_string(d.join("bounds.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "rotor,sample,origin,omega0,alpha,rho_lo,rho_hi,omega_lo,r_lo,omega_hi,r_hi,rho_nominal,stable"
    );
    // `stable` (bounds over stable solutions): 1, or 0 on the middle
    // branch of the hysteresis loop, where no response in the box is stable.
    let stable: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap())
        .collect();
    assert!(stable.iter().all(|v| *v == "0" || *v == "1"));
    assert!(stable.contains(&"0") && stable.contains(&"1"));
    assert_eq!(csv.lines().filter(|l| l.starts_with("r_h,")).count(), 8000);
    assert_eq!(csv.lines().filter(|l| l.starts_with("r_l,")).count(), 8000);
    for l in lines.take(50) {
        let f: Vec<f64> = l.split(',').skip(3).map(|x| x.parse().unwrap()).collect();
        assert!(f[2] <= f[3] + 1e-12, "rho_lo <= rho_hi: {l}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("uq.json")).unwrap()).unwrap();
    assert_eq!(j["case"], 2);
    assert_eq!(j["sample_count"], 10);
    assert_eq!(j["order"], 4);
    assert_eq!(j["bounds_over"], "stable");
    let a = &j["adaptivity"];
    assert_eq!(a["tol_percent"], 0.1);
    assert_eq!(a["budget_sweeps"], 0);
    assert_eq!(a["budget_exhausted"], true);
    assert_eq!(a["tolerance_met"], false);
    assert_eq!(a["final_order"], 4);
    assert_eq!(a["elements"], 1);
    assert_eq!(a["rounds"].as_array().unwrap().len(), 1);
    let r0 = &a["rounds"][0];
    assert_eq!(
        (r0["order"].as_u64(), r0["sweeps"].as_u64()),
        (Some(4), Some(10))
    );
    // The round's error is the largest of both metrics of the verification.
    let v = &j["verification"]["rotors"];
    let worst = (0..2)
        .flat_map(|k| {
            [
                v[k]["eta_max_percent"].as_f64().unwrap(),
                v[k]["amplitude_rel_max_percent"].as_f64().unwrap(),
            ]
        })
        .fold(0.0, f64::max);
    assert_eq!(r0["error_percent"].as_f64(), Some(worst));
    assert!(worst > 0.1, "{worst}");
    // Where η peaks: its ρ, and the amplitude error there (at most the
    // largest one).
    for k in 0..2 {
        assert!(v[k]["eta_at_rho"].as_f64().unwrap() > 0.0);
        if let Some(a) = v[k]["eta_at_amplitude_rel_percent"].as_f64() {
            assert!(a <= v[k]["amplitude_rel_max_percent"].as_f64().unwrap());
        }
    }
    for k in 0..2 {
        for key in [
            "eta_max_percent",
            "amplitude_max_m",
            "amplitude_rel_max_percent",
        ] {
            assert_eq!(r0["rotors"][k][key], v[k][key], "{key}");
        }
    }
    assert_eq!(j["uncertain"][0]["name"], "e1");
    assert!(j["timings"]["total_s"].as_f64().unwrap() > 0.0);
    assert_eq!(
        j["layouts"][0]["omega0"],
        serde_json::json!([0.0, 887.0, 967.0, 1068.0, 1500.0])
    );
    for f in [
        "uq_r_h.png",
        "uq_r_l.svg",
        "uq_polar_r_h_1.png",
        "uq_polar_r_h_3.svg",
    ] {
        assert!(d.join(f).metadata().unwrap().len() > 1000, "{f}");
    }
}

/// `dualrub ism --case CASE --samples 7 --out OUT EXTRA…`: the arguments
/// of every ISM run of [`ism_reports_eta_and_resumes_after_a_kill`] (7
/// samples: small for CI).
fn ism_args<'a>(case: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["ism", "--case", case, "--samples", "7", "--out", out];
    a.extend_from_slice(extra);
    a
}

/// How long the killed run may take to append its first sample before the
/// test gives up: far above the few seconds it takes on a quiet machine
/// (the surrogate run and one sweep), so that only a hang fails it.
const FIRST_RECORD_TIMEOUT: Duration = Duration::from_secs(900);

#[test]
fn ism_reports_eta_and_resumes_after_a_kill() {
    // Case 2 on a 7-sample grid, over stable solutions (the default).
    let d = scratch("ism");
    let out = d.to_str().unwrap();
    // A staged first run: 3 samples, then stop.
    let o = dualrub(&ism_args("2", out, &["--max-new", "3", "--no-plots"]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("3 of 7 done (3 computed now, 0 resumed)"),
        "{}",
        text(&o.stdout)
    );
    assert!(!d.join("ism.json").exists());
    // A run killed while it computes: once its first sample is durable in
    // the checkpoint (the file grew past the staged run's 3 records), not
    // after a fixed time, so that a loaded machine cannot make the kill
    // come before any progress.
    let mut child = common::bin()
        .args(ism_args("2", out, &["--no-plots"]))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let ckpt = d.join("ism.checkpoint");
    let size0 = ckpt.metadata().unwrap().len();
    let t = Instant::now();
    loop {
        // Exit status first, then the file: a run that ended by itself
        // has appended everything it will before this looks at the file.
        let exited = child.try_wait().unwrap();
        if ckpt.metadata().map(|m| m.len()).unwrap_or(0) > size0 {
            break;
        }
        if let Some(status) = exited {
            panic!("the run to be killed ended by itself ({status}) before appending a sample");
        }
        assert!(
            t.elapsed() < FIRST_RECORD_TIMEOUT,
            "the run appended no sample in {FIRST_RECORD_TIMEOUT:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    // The rerun completes the grid; every sample exactly once.
    let o = dualrub(&ism_args("2", out, &[]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    let re = |key: &str| -> usize {
        let i = s.find(key).unwrap_or_else(|| panic!("{key} in {s}"));
        s[..i]
            .split(|c: char| !c.is_ascii_digit())
            .rfind(|x| !x.is_empty())
            .unwrap()
            .parse()
            .unwrap()
    };
    let (now, resumed) = (re(" computed now"), re(" resumed)"));
    assert!(s.contains("7 of 7 done"), "{s}");
    assert!(s.contains("over stable solutions"), "{s}");
    assert_eq!(now + resumed, 7, "{s}");
    assert!(
        resumed >= 4,
        "the killed run's finished samples were kept: {s}"
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("ism.json")).unwrap()).unwrap();
    for rotor in ["r_h", "r_l"] {
        let e = &j["max_eta_percent"][rotor];
        for k in ["lower", "upper"] {
            let v = e[k].as_f64().unwrap();
            assert!((0.0..=0.5).contains(&v), "{rotor} {k}: {v}");
            assert!(e[format!("{k}_index")].as_u64().unwrap() < 8000);
        }
    }
    assert_eq!(j["total_samples"], 7);
    assert_eq!(j["complete"], true);
    assert_eq!(j["bounds_over"], "stable");
    assert_eq!(j["envelope_over"], "stable");
    // The stability-boundary angle samples (in the hysteresis loops),
    // left out of η, are reported with their containment check (the same
    // 0.5 % as η: the surrogate's accuracy target).
    for rotor in ["r_h", "r_l"] {
        let b = &j["stability_boundary"][rotor];
        assert!(b["angles"].as_u64().unwrap() > 0, "{rotor}: {b}");
        for w in b["omega1_ranges"].as_array().unwrap() {
            let (w0, w1) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
            assert!(w0 > 1090.0 && w1 < 1140.0, "{rotor}: {b}");
        }
        assert!(
            b["max_outside_percent"].as_f64().unwrap() <= 0.5,
            "{rotor}: {b}"
        );
        for key in [
            "angle_ranges",
            "amplitude_max_m",
            "amplitude_rel_max_percent",
            "pointwise_eta_max_percent",
            "stable_without_bounds",
        ] {
            assert!(!b[key].is_null(), "{rotor}: {key}");
        }
    }
    for f in ["ism_r_h.png", "ism_r_l.png", "eta.png", "eta.svg"] {
        assert!(d.join(f).exists(), "{f}");
    }
    // A third run resumes everything and computes nothing.
    let o = dualrub(&ism_args("2", out, &["--no-plots"]));
    assert!(
        text(&o.stdout).contains("(0 computed now, 7 resumed)"),
        "{}",
        text(&o.stdout)
    );
    // Another case with the same checkpoint is refused.
    let o = dualrub(&ism_args("1", out, &["--no-plots"]));
    assert_fails_naming(&o, &["another run"]);
}
