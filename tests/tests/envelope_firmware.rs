//! Firmware vs host. The firmware (`firmware/`, Cortex-M7 under QEMU)
//! prints its Newton results and one `verdict_<i>` line per envelope probe;
//! this test recomputes every printed value with the host CLI in-process —
//! `dualrub solve --omega 1065 --json` and
//! `dualrub envelope check firmware/data/envelope.bin --omega W --amp R --rotor X --json`
//! — and compares: f64 amplitudes ≤ 1e-9 relative, f32 amplitudes ≤ 1e-3
//! relative (to the host's f64 solve), verdict and condition codes equal,
//! verdict distances ≤ 1e-9 relative (they are computed by the same core
//! code from the same bytes, so in practice they are bit-identical).
//!
//! ```sh
//! bash firmware/ci.sh firmware-out.txt
//! DUALRUB_FIRMWARE_OUT=$PWD/firmware-out.txt \
//!   cargo test -p dualrub-tests --test envelope_firmware -- --ignored --nocapture
//! ```

use std::collections::BTreeMap;
use std::path::PathBuf;

use dualrub::cli::run_argv;
use dualrub::envelope::{CheckReport, EnvelopeSet, VerdictRecord};
use dualrub_core::envelope::{Band, BandId, EnvelopeFile, Kind, Rotor};

fn envelope_path() -> PathBuf {
    std::env::var_os("DUALRUB_FIRMWARE_ENVELOPE")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../firmware/data/envelope.bin")
        })
}

fn cli(argv: &[&str]) -> String {
    let mut out = Vec::new();
    run_argv(argv, &mut out).unwrap_or_else(|e| panic!("{argv:?}: {e}"));
    String::from_utf8(out).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// The committed envelope fits the firmware's storage (`Band<f32, 8, 512>`
/// per band, the four bands the firmware loads) and is what the host reads.
#[test]
fn firmware_envelope_fits_the_firmware_storage() {
    let bytes = std::fs::read(envelope_path()).unwrap();
    let file = EnvelopeFile::parse(&bytes).unwrap();
    for rotor in [Rotor::Hp, Rotor::Lp] {
        for kind in [Kind::Rub, Kind::Healthy] {
            let id = BandId::new(rotor, kind);
            let mut b: Box<Band<f32, 8, 512>> = Box::new(Band::new(id));
            b.load(&file, id).unwrap_or_else(|e| panic!("{id}: {e}"));
        }
    }
    let set = EnvelopeSet::from_bytes(&bytes).unwrap();
    assert_eq!(set.bands.len(), 4);
}

/// The rub-indicator threshold of the README and the firmware.
const MEASURE_THRESHOLD: f64 = 3e-7;

/// The host's `measure` of the committed probe record `name`
/// (`healthy_800` → `firmware/data/probe-800.bin`).
fn host_measure(name: &str) -> dualrub_core::measure::Summary {
    let speed = name.rsplit('_').next().unwrap();
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../firmware/data/probe-{speed}.bin"));
    let bytes = std::fs::read(path).unwrap();
    let rec = dualrub_core::measure::record::ProbeRecord::parse(&bytes).unwrap();
    let mut m = Box::new(dualrub_core::measure::Measure::<dualrub_core::Nh5>::new());
    dualrub_core::measure::record::measure_record(&mut m, &rec).unwrap()
}

/// The committed record on the unstable middle branch (1111 rad/s,
/// synthesised from the harmonic-balance coefficients): `measure` recovers
/// the coefficients of the middle-branch steady state (an independent
/// route: the harmonic balance solved here again, from the sweep path),
/// its r_h lies strictly between the two stable branches, the spectrum
/// says rub, and the host's verdict against the committed (stability-aware)
/// envelope is `anomalous`, not `rub` (issue #12).
#[test]
fn unstable_branch_record_is_anomalous_not_rub() {
    let model = dualrub_core::RotorModel::reference();
    let delta = model.params().delta;
    let all = dualrub::measure::solutions_at(&model, 1111.0, 0.0, 1500.0).unwrap();
    assert_eq!(all.len(), 3, "steady states at 1111 rad/s");
    let (lower, middle, upper) = (&all[0], &all[1], &all[2]);
    assert!(lower.stable && upper.stable && !middle.stable);
    let rec_bytes = std::fs::read(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../firmware/data/probe-1111.bin"),
    )
    .unwrap();
    let rec = dualrub_core::measure::record::ProbeRecord::parse(&rec_bytes).unwrap();
    assert_eq!(rec.config.omega1, 1111.0);
    let mut m = Box::new(dualrub_core::measure::Measure::<dualrub_core::Nh5>::new());
    let s = dualrub_core::measure::record::measure_record(&mut m, &rec).unwrap();
    let got = dualrub::measure::measured_coefficients(&m);
    // Quantisation to counts of `scale` adds white-ish noise of
    // scale/sqrt(12) per sample: each coefficient is off by about
    // noise_gain * scale/sqrt(12) (~4e-10 m); leakage of the window at
    // >= 10 bins is <= 2.5e-7 of the largest amplitude (~1e-10 m). Both
    // far below 5e-9 m.
    let fund = middle.coefficients[2][1].hypot(middle.coefficients[2][2]);
    let mut worst: f64 = 0.0;
    for ch in 0..4 {
        for k in 0..dualrub::measure::NX {
            worst = worst.max((got[ch][k] - middle.coefficients[ch][k]).abs());
        }
    }
    assert!(
        worst < 5e-9,
        "coefficient error {worst:e} m (fundamental {fund:e} m)"
    );
    // Window maximum on the torus lines the signal visits (lambda = 6/5):
    // never above the harmonic-balance torus maximum (+ half a count of
    // quantisation), and well above the stable lower branch.
    assert!(s.r_h <= middle.solution.r_h + rec.scale, "{:e}", s.r_h);
    assert!(
        s.r_h > lower.solution.r_h && s.r_h < upper.solution.r_h,
        "measured r_h {:e} not between {:e} and {:e}",
        s.r_h,
        lower.solution.r_h,
        upper.solution.r_h
    );
    assert!(
        s.rub_indicator > 2.0 * MEASURE_THRESHOLD,
        "{:e}",
        s.rub_indicator
    );
    let set = EnvelopeSet::read(&envelope_path()).unwrap();
    let rep = set.check_with_clearance(Rotor::Hp, 1111.0, s.r_h, delta);
    assert_eq!(rep.condition, "anomalous", "{rep:?}");
    assert_ne!(rep.rub.as_ref().unwrap().verdict, "inside");
    eprintln!(
        "unstable_1111: measured r_h {:e} (HB middle {:e}, lower {:e}, upper {:e}), coefficient error {worst:e} m, indicator {:e}, condition {}",
        s.r_h, middle.solution.r_h, lower.solution.r_h, upper.solution.r_h, s.rub_indicator, rep.condition
    );
}

/// The committed probe records: the healthy one is below the threshold,
/// the rubbing ones (one per rub band) above it, by the documented margins.
#[test]
fn probe_records_give_the_expected_spectral_verdicts() {
    let h = host_measure("healthy_800");
    assert!(
        h.rub_indicator < 0.5 * MEASURE_THRESHOLD,
        "{:e}",
        h.rub_indicator
    );
    assert!(h.r_h < dualrub_core::RotorParams::REFERENCE.delta);
    for name in ["rub_885", "rub_1065"] {
        let s = host_measure(name);
        assert!(
            s.rub_indicator > 2.0 * MEASURE_THRESHOLD,
            "{name}: {:e}",
            s.rub_indicator
        );
        assert!(s.r_h > dualrub_core::RotorParams::REFERENCE.delta, "{name}");
        eprintln!("{name}: r_h {:e}, indicator {:e}", s.r_h, s.rub_indicator);
    }
    eprintln!(
        "healthy_800: r_h {:e}, indicator {:e}",
        h.r_h, h.rub_indicator
    );
}

#[test]
#[ignore = "needs the firmware's output: DUALRUB_FIRMWARE_OUT=firmware-out.txt (see .ci/run)"]
fn firmware_output_matches_host() {
    let path = std::env::var_os("DUALRUB_FIRMWARE_OUT")
        .expect("set DUALRUB_FIRMWARE_OUT to the saved firmware output");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut kv: BTreeMap<&str, &str> = BTreeMap::new();
    let mut verdicts = Vec::new();
    let mut measures = Vec::new();
    for line in text.lines() {
        let Some((key, rest)) = line.split_once(' ') else {
            continue;
        };
        if key.starts_with("measure_") && rest.starts_with("record=") {
            measures.push((key, rest));
        } else if key.starts_with("verdict_") {
            verdicts.push((key, rest));
        } else {
            kv.insert(key, rest.trim());
        }
    }
    assert_eq!(kv.get("status"), Some(&"ok"), "firmware status");
    let num = |k: &str| -> f64 {
        kv.get(k)
            .unwrap_or_else(|| panic!("no `{k}` line"))
            .parse()
            .unwrap()
    };

    // Newton solves vs `dualrub solve --omega 1065 --json`.
    let omega = num("omega1");
    let solve: serde_json::Value = serde_json::from_str(
        cli(&["dualrub", "solve", "--omega", &omega.to_string(), "--json"]).trim(),
    )
    .unwrap();
    let host = |k: &str| solve[k].as_f64().unwrap();
    let mut rows = Vec::new();
    for (fw, hk, tol) in [
        ("r_h_f64", "r_h", 1e-9),
        ("r_l_f64", "r_l", 1e-9),
        ("r_h_f32", "r_h", 1e-3),
        ("r_l_f32", "r_l", 1e-3),
    ] {
        let e = rel(num(fw), host(hk));
        rows.push(format!(
            "{fw}: firmware {:e}, host {:e}, rel {e:.2e} (tol {tol:e})",
            num(fw),
            host(hk)
        ));
        assert!(e <= tol, "{fw}: {} vs host {}: {e:e}", num(fw), host(hk));
    }

    // The f32 path (microfft AFT) on the host gives the firmware's f32
    // values too (same code, IEEE arithmetic on both).
    let mut ws = Box::new(dualrub_core::Workspace32::new());
    let s32 = dualrub_core::solve(
        &dualrub_core::RotorModel::reference(),
        &mut ws,
        omega,
        dualrub_core::Guess::Linear,
        &dualrub_core::NewtonOptions::default_for::<f32>(),
    )
    .unwrap();
    for (fw, hv) in [("r_h_f32", s32.r_h), ("r_l_f32", s32.r_l)] {
        let e = rel(num(fw), hv);
        rows.push(format!(
            "{fw}: firmware {:e}, host f32 solve {hv:e}, rel {e:.2e} (tol 1e-9)",
            num(fw)
        ));
        assert!(e <= 1e-9, "{fw}: {} vs host f32 {hv}", num(fw));
    }

    // `measure` on the stored probe records vs the host's core on the same
    // files (f64: ≤ 1e-9 relative; the indicator of the healthy record is
    // a noise-level number, compared to 1e-9 of the fundamentals' scale).
    assert_eq!(measures.len(), 4, "measure lines");
    for (key, rest) in &measures {
        let f: BTreeMap<&str, &str> = rest
            .split_whitespace()
            .filter_map(|t| t.split_once('='))
            .collect();
        let getf = |k: &str| -> f64 { f[k].parse().unwrap() };
        let host = host_measure(f["record"]);
        for (k, hv, floor) in [
            ("r_l", host.r_l, 0.0),
            ("r_h", host.r_h, 0.0),
            ("indicator", host.rub_indicator, 1e-9),
            ("indicator_raw", host.rub_indicator_raw, 1e-9),
        ] {
            let fv = getf(k);
            let e = (fv - hv).abs() / (fv.abs().max(hv.abs()) + floor);
            assert!(e <= 1e-9, "{key} {k}: firmware {fv:e}, host {hv:e}");
            rows.push(format!(
                "{key} {k}: firmware {fv:e}, host {hv:e}, rel {e:.1e}"
            ));
        }
        let spectrum = if host.rub_indicator > MEASURE_THRESHOLD {
            "rub"
        } else {
            "healthy"
        };
        assert_eq!(f["spectrum"], spectrum, "{key}");
    }
    assert!(num("stack_measure") <= 4096.0, "measure stack");

    // Envelope verdicts vs `dualrub envelope check … --json`.
    assert!(verdicts.len() >= 8, "only {} verdict lines", verdicts.len());
    let env = envelope_path();
    let env = env.to_str().unwrap();
    let mut kinds = std::collections::BTreeSet::new();
    let mut unstable_seen = false;
    let mut spectral = 0;
    for (key, rest) in &verdicts {
        let f: BTreeMap<&str, &str> = rest
            .split_whitespace()
            .filter_map(|t| t.split_once('='))
            .collect();
        let get = |k: &str| *f.get(k).unwrap_or_else(|| panic!("{key}: no {k}"));
        let getf = |k: &str| -> f64 { get(k).parse().unwrap() };
        let mut argv = vec![
            "dualrub",
            "envelope",
            "check",
            env,
            "--omega",
            get("omega"),
            "--amp",
            get("amp"),
            "--rotor",
            get("rotor"),
            "--json",
        ];
        // Measured records carry the rub indicator: the spectral side
        // (format v2 table, diagnosis) is compared too.
        // `--indicator=V`: a negative value in exponent form (a healthy
        // record's noise-corrected indicator) is not taken for a flag.
        let ind = f.get("indicator").map(|i| format!("--indicator={i}"));
        if let Some(i) = &ind {
            argv.push(i);
        }
        let out = cli(&argv);
        let rep: CheckReport = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(rep.omega1, getf("omega"));
        assert_eq!(rep.amplitude, getf("amp"));
        let cmp = |name: &str, host: &Option<VerdictRecord>| {
            let h = host
                .as_ref()
                .unwrap_or_else(|| panic!("{key}: host has no {name} band"));
            assert_eq!(get(name), h.verdict, "{key} {name}: firmware vs host");
            for (side, hv) in [("above", h.above), ("below", h.below)] {
                let fv = getf(&format!("{name}_{side}"));
                let e = rel(fv, hv);
                assert!(
                    e <= 1e-9,
                    "{key} {name}_{side}: firmware {fv:e}, host {hv:e}"
                );
            }
        };
        cmp("rub", &rep.rub);
        cmp("healthy", &rep.healthy);
        assert_eq!(get("condition"), rep.condition, "{key} condition");
        if f.contains_key("indicator") {
            let i = rep.indicator.as_ref().expect("host indicator report");
            let p = i.predicted.as_ref().expect("host predicted interval");
            assert_eq!(get("spectrum"), p.verdict, "{key} spectrum");
            for (side, hv) in [("above", p.above), ("below", p.below)] {
                let fv = getf(&format!("spectrum_{side}"));
                assert!(
                    rel(fv, hv) <= 1e-9,
                    "{key} spectrum_{side}: {fv:e} vs {hv:e}"
                );
            }
            assert_eq!(Some(get("diagnosis")), rep.diagnosis.as_deref(), "{key}");
            spectral += 1;
        }
        // The measured record on the unstable middle branch (issue #12):
        // anomalous on the device, as on the host.
        if f.get("source") == Some(&"unstable_1111") {
            assert_eq!(get("condition"), "anomalous", "{key}");
            assert_eq!(get("diagnosis"), "anomalous", "{key}");
            unstable_seen = true;
        }
        kinds.insert(rep.rub.as_ref().unwrap().verdict.clone());
        rows.push(format!(
            "{key}: {} omega {} amp {}: rub {} healthy {} -> {} (equal)",
            get("rotor"),
            get("omega"),
            get("amp"),
            get("rub"),
            get("healthy"),
            get("condition")
        ));
    }
    assert!(
        unstable_seen,
        "no verdict line for the unstable_1111 record"
    );
    assert_eq!(spectral, 4, "verdict lines with the spectral check");
    for k in ["inside", "above", "below", "between", "out_of_range"] {
        assert!(
            kinds.contains(k),
            "no firmware probe gives `{k}`: {kinds:?}"
        );
    }
    for r in rows {
        eprintln!("{r}");
    }
}
