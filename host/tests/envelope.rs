//! Envelope round trip host → bytes → core, fidelity of the sweep-based
//! bands, rub-vs-healthy conditions, and the `dualrub envelope` CLI.

use std::sync::OnceLock;

use clap::Parser;
use dualrub::cli::Cli;
use dualrub::envelope::{
    from_sweep, polar_sectors, split_at_level, sweep_curves, CheckReport, EnvelopeSet, SweepCurves,
    SweepEnvelopeOptions,
};
use dualrub::HostError;
use dualrub_core::envelope::{
    check, locate, Band, BandId, Condition, EnvelopeFile, Kind, Precision, Rotor, Verdict,
};
use dualrub_core::RotorModel;

fn curves() -> &'static SweepCurves {
    static C: OnceLock<SweepCurves> = OnceLock::new();
    C.get_or_init(|| sweep_curves(&RotorModel::reference(), 0.0, 1500.0).unwrap())
}

fn set(precision: Precision) -> &'static EnvelopeSet {
    static S64: OnceLock<EnvelopeSet> = OnceLock::new();
    static S32: OnceLock<EnvelopeSet> = OnceLock::new();
    let cell = if precision == Precision::F64 {
        &S64
    } else {
        &S32
    };
    cell.get_or_init(|| {
        // Every solution of the path (these tests check the band's
        // geometry against the whole path, folds and middle branch too).
        let opts = SweepEnvelopeOptions {
            precision,
            include_unstable: true,
            ..SweepEnvelopeOptions::default()
        };
        from_sweep(&RotorModel::reference(), &opts).unwrap()
    })
}

/// xorshift64*.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// 1000 points over the whole plane and 1000 in the hysteresis band.
fn random_points(seed: u64) -> Vec<(f64, f64)> {
    let mut rng = Rng(seed);
    let mut pts = Vec::new();
    for _ in 0..1000 {
        pts.push((rng.range(-50.0, 1600.0), rng.range(0.0, 5e-4)));
    }
    for _ in 0..1000 {
        pts.push((rng.range(1105.0, 1117.0), rng.range(2.4e-4, 3.7e-4)));
    }
    pts
}

type Storage = Band<f64, 16, 8192>;

#[test]
fn round_trip_host_bytes_core_gives_identical_verdicts() {
    for precision in [Precision::F64, Precision::F32] {
        let host = set(precision);
        let bytes = host.to_bytes().unwrap();
        // The host reads back exactly what it wrote.
        assert_eq!(&EnvelopeSet::from_bytes(&bytes).unwrap(), host);
        let file = EnvelopeFile::parse(&bytes).unwrap();
        assert_eq!(file.precision(), precision);
        assert_eq!(file.band_count(), 4);
        let mut compared = 0;
        let mut hysteresis_kinds = std::collections::BTreeSet::new();
        let mut kinds = std::collections::BTreeSet::new();
        for band in &host.bands {
            let mut core: Box<Storage> = Box::new(Band::new(band.id));
            core.load(&file, band.id).unwrap();
            let in_place = file.find(band.id).unwrap();
            let mut f32_storage: Option<Box<Band<f32, 16, 8192>>> = None;
            if precision == Precision::F32 {
                let mut b = Box::new(Band::new(band.id));
                b.load(&file, band.id).unwrap();
                f32_storage = Some(b);
            }
            for (i, &(w, r)) in random_points(0xD0A1 + band.id.rotor as u64)
                .iter()
                .enumerate()
            {
                let host_v = band.check(w, r);
                assert_eq!(core.check(w, r), host_v, "{} at ({w}, {r:e})", band.id);
                assert_eq!(check(&in_place, w, r), host_v, "{} in place", band.id);
                if let Some(b) = &f32_storage {
                    assert_eq!(b.check(w, r), host_v, "{} f32 storage", band.id);
                }
                assert_eq!(locate(&*core, w, r), locate(band, w, r));
                compared += 1;
                kinds.insert(host_v.code());
                if i >= 1000 && band.id == BandId::new(Rotor::Hp, Kind::Rub) {
                    hysteresis_kinds.insert(host_v.code());
                }
            }
        }
        assert_eq!(compared, 8000);
        for k in ["inside", "above", "below", "out_of_range"] {
            assert!(
                kinds.contains(k),
                "{precision:?}: no {k} verdict: {kinds:?}"
            );
        }
        // The hysteresis band is multi-valued: points between its branches.
        for k in ["inside", "above", "below", "between"] {
            assert!(
                hysteresis_kinds.contains(k),
                "{precision:?}: no {k} in the hysteresis band: {hysteresis_kinds:?}"
            );
        }
    }
}

/// Every point of the deterministic path (folds and the unstable middle
/// branch included) is inside its band, up to the chord discretisation:
/// where ρ_hi(α) switches from one edge curve to another (a corner of the
/// band's boundary, e.g. where the upper edge's middle branch crosses the
/// response's upper branch in the hysteresis band) and at the sharp fold
/// tips of the path polyline, the chord between two angle samples cuts the
/// corner by up to about one arc step ρ·Δα in the scaled plane (~1 rad/s
/// for ρ ≈ 80 and 256 samples over π). So: each point is inside, or a point
/// within ρ·Δα of it (scaled plane) is; nearly all are inside outright.
#[test]
fn the_deterministic_response_is_inside_its_band_including_the_folds() {
    let c = curves();
    let s = set(Precision::F64);
    let mut total = 0;
    let mut near = 0;
    for (kind, pts) in [(Kind::Rub, &c.rub), (Kind::Healthy, &c.linear)] {
        for rotor in [Rotor::Hp, Rotor::Lp] {
            let band = s.band(BandId::new(rotor, kind)).unwrap();
            for &(w, rl, rh) in pts.iter() {
                let r = if rotor == Rotor::Hp { rh } else { rl };
                total += 1;
                let v = band.check(w, r);
                if v == Verdict::Inside {
                    continue;
                }
                near += 1;
                // The arc step of the sector(s) around the point.
                let step = band
                    .sectors
                    .iter()
                    .map(|sec| {
                        let (_, rho) = sec.params().to_polar(w, r);
                        rho * (sec.alpha[1] - sec.alpha[0])
                    })
                    .fold(f64::INFINITY, f64::min);
                let a = 5e5;
                let ok = (0..32).any(|k| {
                    let phi = k as f64 * std::f64::consts::TAU / 32.0;
                    band.check(w + step * phi.cos(), r + step * phi.sin() / a)
                        .is_inside()
                });
                assert!(ok, "{} at ({w}, {r:e}): {v:?}, step {step}", band.id);
            }
        }
    }
    eprintln!(
        "deterministic path points: {total}, inside {}, within one arc step of the band {near}",
        total - near
    );
    assert!(near * 50 < total, "{near} of {total}");
}

/// Largest relative deviation of the band's edges (vertical cross-section)
/// from r(1 ± m), over the sweep points where the response is single-valued
/// in ω1 (outside the hysteresis band), for an HP rub band with `samples`
/// angle samples per sector; and the speed where it occurs.
fn edge_deviation(samples: usize) -> (f64, f64) {
    let c = curves();
    let m = 0.05;
    let det: Vec<(f64, f64)> = c.rub.iter().map(|p| (p.0, p.2)).collect();
    let lo: Vec<(f64, f64)> = det.iter().map(|&(w, r)| (w, r * (1.0 - m))).collect();
    let hi: Vec<(f64, f64)> = det.iter().map(|&(w, r)| (w, r * (1.0 + m))).collect();
    let sectors = polar_sectors(
        &[("r", &det), ("lo", &lo), ("hi", &hi)],
        2.8e-4,
        5e5,
        samples,
    )
    .unwrap();
    let band = dualrub::envelope::BandData {
        id: BandId::new(Rotor::Hp, Kind::Rub),
        sectors,
    };
    let mut worst = (0.0f64, 0.0);
    for &(w0, r) in &det {
        if (1100.0..1120.0).contains(&w0) {
            continue;
        }
        let top = match band.check(w0, 1e-2) {
            Verdict::Above { margin } => 1e-2 - margin,
            v => panic!("{v:?}"),
        };
        let bottom = match band.check(w0, -1e-2) {
            Verdict::Below { margin } => margin - 1e-2,
            v => panic!("{v:?}"),
        };
        let e = ((top - r * (1.0 + m)).abs() / r).max((bottom - r * (1.0 - m)).abs() / r);
        if e > worst.0 {
            worst = (e, w0);
        }
    }
    worst
}

/// Where the response is single-valued in ω1, the band's cross-section is
/// [r(1−m), r(1+m)] up to the chords between angle samples: the deviation
/// falls with the angle step.
#[test]
fn band_edges_follow_the_margin() {
    let (e256, w256) = edge_deviation(256);
    let (e1024, w1024) = edge_deviation(1024);
    let (e4096, w4096) = edge_deviation(4096);
    eprintln!(
        "max relative deviation of the band edges from r(1±m): 256 samples {e256:.2e} \
         (at {w256:.1} rad/s), 1024: {e1024:.2e} (at {w1024:.1}), 4096: {e4096:.2e} (at {w4096:.1})"
    );
    // Quadratic in the angle step on smooth stretches, only linear at the
    // kinks of the path polyline (the grazing points, e.g. 870.95 rad/s).
    assert!(e256 < 1e-2, "{e256}");
    assert!(
        e1024 < e256 / 2.0 && e4096 < e1024 / 2.0,
        "{e256} {e1024} {e4096}"
    );
    assert!(e4096 < 5e-4, "{e4096}");
}

#[test]
fn rub_and_healthy_conditions() {
    let s = set(Precision::F64);
    let c = curves();
    let at = |pts: &[(f64, f64, f64)], w: f64| {
        pts.iter()
            .min_by(|a, b| (a.0 - w).abs().total_cmp(&(b.0 - w).abs()))
            .map(|p| (p.0, p.2))
            .unwrap()
    };
    let cond = |w: f64, r: f64| s.check(Rotor::Hp, w, r).condition;
    // Below contact the rub and linear responses coincide.
    let (w, r) = at(&c.rub, 500.0);
    assert_eq!(cond(w, r), "both");
    // In the second rub band, the rub response is not the linear one.
    let (w, r) = at(&c.rub, 1065.0);
    assert_eq!(cond(w, r), "rub");
    let (w, r) = at(&c.linear, 1065.0);
    assert_eq!(cond(w, r), "healthy");
    let (w, r) = at(&c.rub, 500.0);
    assert_eq!(cond(w, 3.0 * r), "anomalous");
    assert_eq!(cond(1700.0, 1e-4), "out_of_range");
    assert_eq!(cond(f64::NAN, 1e-4), "invalid_input");
    let rep = s.check(Rotor::Hp, 500.0, 3.0 * r);
    let rub = rep.rub.unwrap();
    assert_eq!(rub.verdict, "above");
    assert!(rub.above > 0.0 && rub.below == 0.0);
    assert_eq!(
        dualrub::envelope::parse_condition(&rep.condition),
        Some(Condition::Anomalous)
    );
}

#[test]
fn polar_transform_errors_name_the_problem() {
    // A curve that folds back as seen from its origin.
    let curve = [
        (0.0, 1e-4),
        (10.0, 4e-4),
        (20.0, 4e-4),
        (5.0, 4.5e-4),
        (30.0, 4e-4),
        (40.0, 1e-4),
    ];
    let e = polar_sectors(&[("spiral", &curve)], 2.8e-4, 5e5, 16).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("sector 1") && msg.contains("single-valued"),
        "{msg}"
    );
    // Edges that cross r0 differently from the response.
    let resp = [(0.0, 1e-4), (10.0, 3e-4), (20.0, 1e-4)];
    let low = [(0.0, 1e-4), (10.0, 2e-4), (20.0, 1e-4)];
    let e = polar_sectors(&[("r", &resp), ("low", &low)], 2.8e-4, 5e5, 16).unwrap_err();
    assert!(e.to_string().contains("`low` crosses r0"), "{e}");
    assert!(polar_sectors(&[("r", &resp)], 2.8e-4, 5e5, 3).is_err());
    assert_eq!(split_at_level(&resp, 2.8e-4).len(), 3);
    let opts = SweepEnvelopeOptions {
        margin: 1.5,
        ..SweepEnvelopeOptions::default()
    };
    assert!(matches!(
        from_sweep(&RotorModel::reference(), &opts),
        Err(HostError::InvalidOption { .. })
    ));
}

fn run_cli(argv: &[&str]) -> (Result<(), HostError>, String) {
    let cli = Cli::try_parse_from(argv).unwrap_or_else(|e| panic!("{argv:?}: {e}"));
    let mut out = Vec::new();
    let r = cli.run(&mut out);
    (r, String::from_utf8(out).unwrap())
}

#[test]
fn cli_export_info_check() {
    let dir = std::env::temp_dir().join(format!("dualrub-env-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("env.bin");
    let p = path.to_str().unwrap();
    let (r, out) = run_cli(&[
        "dualrub",
        "envelope",
        "export",
        "--from-sweep",
        "--include-unstable",
        "--margin",
        "5%",
        "--samples",
        "64",
        "--precision",
        "f32",
        "-o",
        p,
    ]);
    r.unwrap();
    assert!(
        out.contains("f32, 4 bands, 20 sectors, 1280 samples"),
        "{out}"
    );
    let bytes = std::fs::read(&path).unwrap();
    let file = EnvelopeFile::parse(&bytes).unwrap();
    assert_eq!(file.precision(), Precision::F32);

    let (r, out) = run_cli(&["dualrub", "envelope", "info", p]);
    r.unwrap();
    assert!(out.contains("band hp_rub: 5 sectors, 320 samples"), "{out}");
    let (r, out) = run_cli(&["dualrub", "envelope", "info", p, "--json"]);
    r.unwrap();
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["bands"].as_array().unwrap().len(), 4);

    let (r, out) = run_cli(&[
        "dualrub", "envelope", "check", p, "--omega", "500", "--amp", "1e-3", "--json",
    ]);
    r.unwrap();
    let rep: CheckReport = serde_json::from_str(out.trim()).unwrap();
    let set = EnvelopeSet::read(&path).unwrap();
    assert_eq!(rep, set.check(Rotor::Hp, 500.0, 1e-3));
    assert_eq!(rep.rub.as_ref().unwrap().verdict, "above");
    assert_eq!(rep.condition, "anomalous");
    let (r, out) = run_cli(&[
        "dualrub", "envelope", "check", p, "--omega", "500", "--amp", "2e-5", "--rotor", "lp",
    ]);
    r.unwrap();
    assert!(
        out.contains("rotor lp") && out.contains("condition:"),
        "{out}"
    );

    // A damaged file is rejected with its path and the reason.
    let mut bad = bytes.clone();
    bad[100] ^= 1;
    let bad_path = dir.join("bad.bin");
    std::fs::write(&bad_path, &bad).unwrap();
    let (r, _) = run_cli(&[
        "dualrub",
        "envelope",
        "check",
        bad_path.to_str().unwrap(),
        "--omega",
        "500",
        "--amp",
        "1e-4",
    ]);
    let msg = r.unwrap_err().to_string();
    assert!(msg.contains("bad.bin") && msg.contains("CRC"), "{msg}");
    let (r, _) = run_cli(&["dualrub", "envelope", "info", "/nonexistent/env.bin"]);
    assert!(matches!(r, Err(HostError::Read { .. })));

    // --case N: the UQ envelope (case 2: e1 ± 10 %).
    let uq_path = dir.join("case2.bin");
    let (r, out) = run_cli(&[
        "dualrub",
        "envelope",
        "export",
        "--case",
        "2",
        "--rotor",
        "hp",
        "--samples",
        "64",
        "-o",
        uq_path.to_str().unwrap(),
    ]);
    r.unwrap();
    assert!(out.contains("2 bands"), "{out}");
    let uq = EnvelopeSet::read(&uq_path).unwrap();
    assert_eq!(uq.bands.len(), 2);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn cli_rejects_bad_arguments() {
    for argv in [
        &["dualrub", "envelope", "export", "-o", "x.bin"][..],
        &[
            "dualrub",
            "envelope",
            "export",
            "--from-sweep",
            "--case",
            "2",
            "-o",
            "x",
        ],
        &["dualrub", "envelope", "export", "--case", "10", "-o", "x"],
        &["dualrub", "envelope", "export", "--case", "0", "-o", "x"],
        &[
            "dualrub",
            "envelope",
            "export",
            "--from-sweep",
            "--margin",
            "0%",
            "-o",
            "x",
        ],
        &[
            "dualrub",
            "envelope",
            "export",
            "--from-sweep",
            "--margin",
            "150%",
            "-o",
            "x",
        ],
        &[
            "dualrub",
            "envelope",
            "export",
            "--from-sweep",
            "--margin",
            "lots",
            "-o",
            "x",
        ],
        &[
            "dualrub",
            "envelope",
            "export",
            "--from-sweep",
            "--samples",
            "2",
            "-o",
            "x",
        ],
        &[
            "dualrub", "envelope", "check", "f", "--omega", "nan", "--amp", "1",
        ],
        &[
            "dualrub", "envelope", "check", "f", "--omega", "1", "--amp", "inf",
        ],
        &["dualrub", "envelope", "check", "f", "--omega", "1"],
    ] {
        assert!(Cli::try_parse_from(argv).is_err(), "{argv:?}");
    }
    assert_eq!(dualrub::units::parse_fraction("5%"), Ok(0.05));
    assert_eq!(dualrub::units::parse_fraction("0.1"), Ok(0.1));
}

/// The UQ envelope (case 2, e1 ± 10 %): the rub band holds the surrogate
/// bounds on the PAI grid (8000 samples per rotor), the nominal response is
/// inside it, and host → bytes → core gives identical verdicts.
#[test]
fn uq_case_envelope_round_trip_and_nominal_inside() {
    use dualrub::envelope::{from_uq_case, UqEnvelopeOptions};
    let opts = UqEnvelopeOptions {
        precision: Precision::F64,
        rotors: vec![Rotor::Hp, Rotor::Lp],
        samples: 128,
    };
    let host = from_uq_case(&RotorModel::reference(), 2, &opts).unwrap();
    let rub = host.band(BandId::new(Rotor::Hp, Kind::Rub)).unwrap();
    // The five PAI parts; the one holding the hysteresis loop is split
    // where no response in the box is stable (the middle branch, issue #12:
    // bounds over stable solutions).
    assert_eq!(rub.sectors.len(), 6);
    assert!(rub.sample_count() > 7000, "{}", rub.sample_count());
    let bytes = host.to_bytes().unwrap();
    let file = EnvelopeFile::parse(&bytes).unwrap();
    for band in &host.bands {
        let mut core: Box<Storage> = Box::new(Band::new(band.id));
        core.load(&file, band.id).unwrap();
        for &(w, r) in &random_points(77) {
            assert_eq!(
                core.check(w, r),
                band.check(w, r),
                "{} ({w}, {r:e})",
                band.id
            );
        }
    }
    // The nominal rub response lies in the rub envelope (up to the arc step
    // at fold tips and corners).
    let c = curves();
    let mut outside = 0;
    for &(w, rl, rh) in &c.rub {
        for (rotor, r) in [(Rotor::Hp, rh), (Rotor::Lp, rl)] {
            if !host
                .band(BandId::new(rotor, Kind::Rub))
                .unwrap()
                .check(w, r)
                .is_inside()
            {
                outside += 1;
            }
        }
    }
    assert!(
        outside * 50 < 2 * c.rub.len(),
        "{outside} of {}",
        2 * c.rub.len()
    );
    // The same from the files of a `dualrub uq --case 2` run (--from-uq).
    let from_dir = dualrub::envelope::from_uq_dir(case2_uq_dir(), &opts).unwrap();
    // Guard bands and the indicator table too (both from the same run's
    // numbers, written exactly).
    assert_eq!(host.guard_bands, from_dir.guard_bands);
    assert_eq!(host.indicator, from_dir.indicator);
    let mut differ = 0;
    for (a, b) in host.bands.iter().zip(&from_dir.bands) {
        assert_eq!(a.id, b.id);
        for &(w, r) in &random_points(78) {
            let (va, vb) = (a.check(w, r), b.check(w, r));
            let (a1, a2) = va.distances();
            let (b1, b2) = vb.distances();
            if va.code() != vb.code() || (a1 - b1).abs() > 1e-15 || (a2 - b2).abs() > 1e-15 {
                differ += 1;
            }
        }
    }
    // The angles in bounds.csv are the layout's to the last bit or two, and
    // the closing ray is extrapolated one uniform step past the last sample
    // instead of the layout's α_end: margins agree to ~1e-19 m, verdicts
    // (all but possibly a point on an edge) are the same.
    assert!(differ <= 2, "{differ}");
    eprintln!(
        "UQ case 2 envelope: {} bytes; nominal path points outside the rub band: {outside} of {}",
        bytes.len(),
        2 * c.rub.len()
    );
}

/// r_h of a polyline (ω, r_l, r_h) at speed `w`: linear interpolation on
/// every segment that spans `w` (all branches there).
fn r_h_at(run: &[(f64, f64, f64)], w: f64) -> Vec<f64> {
    run.windows(2)
        .filter(|s| (s[0].0 - w) * (s[1].0 - w) <= 0.0 && s[0].0 != s[1].0)
        .map(|s| {
            let t = (w - s[0].0) / (s[1].0 - s[0].0);
            s[0].2 + t * (s[1].2 - s[0].2)
        })
        .collect()
}

/// Stability-aware envelopes (issue #12): by default the rub envelope
/// from a sweep covers the stable solutions only, so a point on the
/// unstable middle branch of the hysteresis loop (1111 rad/s, r_h halfway
/// between the stable upper and lower branches, both taken from the sweep
/// here) is `anomalous`, not `rub`; with `include_unstable` it is inside the
/// rub envelope again. Points on the stable branches keep their verdicts.
#[test]
fn stable_envelope_excludes_the_unstable_middle_branch() {
    use dualrub::continuation::{sweep, Silent, SweepSettings};
    let model = RotorModel::reference();
    let delta = model.params().delta;
    let branch = sweep(
        &model,
        &SweepSettings::new(0.0, 1500.0).unwrap(),
        &mut Silent,
    );
    let runs = dualrub::envelope::stable_runs(&model, &branch).unwrap();
    // Two stable stretches, split at the two folds of the loop (located
    // within the hysteresis band 1100..1120 rad/s).
    assert_eq!(runs.len(), 2, "{}", runs.len());
    let (end0, start1) = (runs[0][runs[0].len() - 1].0, runs[1][0].0);
    assert!(
        (1100.0..1120.0).contains(&end0) && (1100.0..1120.0).contains(&start1) && start1 < end0,
        "{end0} {start1}"
    );
    let w = 1111.0;
    let stable: Vec<f64> = runs.iter().flat_map(|r| r_h_at(r, w)).collect();
    assert_eq!(stable.len(), 2, "stable branches at {w}: {stable:?}");
    let (upper, lower) = (stable[0].max(stable[1]), stable[0].min(stable[1]));
    let all: Vec<(f64, f64, f64)> = branch
        .points
        .iter()
        .map(|p| (p.omega1, p.r_l, p.r_h))
        .collect();
    let every = r_h_at(&all, w);
    assert_eq!(every.len(), 3, "branches at {w}: {every:?}");
    let middle = every
        .iter()
        .copied()
        .find(|r| *r > lower * 1.001 && *r < upper * 0.999)
        .unwrap();
    let halfway = 0.5 * (upper + lower);
    let default = from_sweep(&model, &SweepEnvelopeOptions::default()).unwrap();
    let all_opts = SweepEnvelopeOptions {
        include_unstable: true,
        ..SweepEnvelopeOptions::default()
    };
    let with_unstable = from_sweep(&model, &all_opts).unwrap();
    let cond = |s: &EnvelopeSet, r: f64| s.check_with_clearance(Rotor::Hp, w, r, delta).condition;
    eprintln!(
        "at {w} rad/s: upper {upper:e}, middle {middle:e}, lower {lower:e}, halfway {halfway:e} m"
    );
    assert_eq!(cond(&default, halfway), "anomalous");
    assert_eq!(cond(&default, middle), "anomalous");
    assert_eq!(cond(&with_unstable, middle), "rub");
    for r in [upper, lower] {
        assert_eq!(cond(&default, r), "rub", "{r:e}");
        assert_eq!(cond(&with_unstable, r), "rub", "{r:e}");
    }
    // Every stable path point (both rotors) has the same condition with and
    // without the unstable solutions in the band.
    let st = dualrub::stability::assess_path(&model, &branch.points).unwrap();
    let mut compared = 0;
    for (p, s) in branch.points.iter().zip(&st) {
        if !s.stable {
            continue;
        }
        for (rotor, r) in [(Rotor::Hp, p.r_h), (Rotor::Lp, p.r_l)] {
            let a = default.check_with_clearance(rotor, p.omega1, r, delta);
            let b = with_unstable.check_with_clearance(rotor, p.omega1, r, delta);
            assert_eq!(a.condition, b.condition, "{rotor:?} at {} rad/s", p.omega1);
            compared += 1;
        }
    }
    assert!(compared > 100, "{compared}");
}

/// `dualrub uq --case 2 --no-plots` once for the tests of this binary: its
/// output directory.
fn case2_uq_dir() -> &'static std::path::Path {
    static D: OnceLock<std::path::PathBuf> = OnceLock::new();
    D.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("dualrub-env-uq-{}", std::process::id()));
        let (r, _) = run_cli(&[
            "dualrub",
            "uq",
            "--case",
            "2",
            // One round, as the library default the tests compare with.
            "--budget",
            "0",
            "--no-plots",
            "--out",
            dir.to_str().unwrap(),
        ]);
        r.unwrap();
        dir
    })
}

/// `envelope export --from-uq` of [`case2_uq_dir`] (both rotors): the file
/// and what it holds.
fn case2_export() -> &'static (std::path::PathBuf, EnvelopeSet) {
    static E: OnceLock<(std::path::PathBuf, EnvelopeSet)> = OnceLock::new();
    E.get_or_init(|| {
        let dir = case2_uq_dir();
        let path = dir.join("env-from-uq.bin");
        let (r, out) = run_cli(&[
            "dualrub",
            "envelope",
            "export",
            "--from-uq",
            dir.to_str().unwrap(),
            "--samples",
            "64",
            "-o",
            path.to_str().unwrap(),
        ]);
        r.unwrap();
        assert!(out.contains("4 bands"), "{out}");
        let set = EnvelopeSet::read(&path).unwrap();
        (path, set)
    })
}

fn uq_json() -> serde_json::Value {
    let text = std::fs::read_to_string(case2_uq_dir().join("uq.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Issue #13: `envelope info` of an export `--from-uq` shows each rub
/// band's guard band: the verified one of the UQ run, `guard_band_rho` / A
/// of uq.json (by which the sectors were widened), at least the verified
/// amplitude error `guard_band_m`; the healthy bands have none.
#[test]
fn uq_export_shows_the_verified_guard_band() {
    let (path, set) = case2_export();
    assert_eq!(set.version(), 2);
    let doc = uq_json();
    let info: serde_json::Value = serde_json::from_str(
        &run_cli(&[
            "dualrub",
            "envelope",
            "info",
            path.to_str().unwrap(),
            "--json",
        ])
        .1,
    )
    .unwrap();
    let text = run_cli(&["dualrub", "envelope", "info", path.to_str().unwrap()]).1;
    for (curve, rotor) in [("r_h", "hp"), ("r_l", "lp")] {
        let rho = doc["guard_band_rho"][curve].as_f64().unwrap();
        let amp = doc["guard_band_m"][curve].as_f64().unwrap();
        let a = doc["layouts"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["rotor"] == curve)
            .unwrap()["a_scale"]
            .as_f64()
            .unwrap();
        let band = |id: &str| {
            info["bands"]
                .as_array()
                .unwrap()
                .iter()
                .find(|b| b["id"] == id)
                .unwrap_or_else(|| panic!("no band {id}"))["guard_band"]
                .as_f64()
                .unwrap()
        };
        let g = band(&format!("{rotor}_rub"));
        // The same division of the same two f64 (file precision f64).
        assert_eq!(g, rho / a, "{curve}");
        assert!(
            g > 0.0 && g >= amp,
            "{curve}: {g:e} vs amplitude error {amp:e}"
        );
        assert_eq!(band(&format!("{rotor}_healthy")), 0.0);
        assert!(
            text.contains(&format!("band {rotor}_rub: "))
                && text.contains(&format!("guard band {g:.4e} m")),
            "{text}"
        );
        eprintln!("{curve}: guard band {g:e} m (guard_band_rho {rho:e} rad/s, A {a:e}; amplitude error {amp:e} m)");
    }
    // The indicator table is the run's: uq.json describes it.
    let ind = &doc["indicator"];
    assert_eq!(ind["file"], "indicator.csv");
    assert_eq!(ind["over"], doc["bounds_over"]);
    assert_eq!(
        info["indicator"]["max_hi"].as_f64().unwrap(),
        ind["max_hi"].as_f64().unwrap()
    );
}

/// The contact runs of an indicator table: maximal runs of cells with a
/// predicted indicator above the threshold, (ω_from, ω_to).
fn contact_runs(t: &dualrub::envelope::IndicatorTable) -> Vec<(f64, f64)> {
    let mut runs: Vec<(f64, f64)> = Vec::new();
    let mut open = false;
    for j in 0..t.lo.len() {
        if t.hi[j] > t.threshold {
            if open {
                runs.last_mut().unwrap().1 = t.edges[j + 1];
            } else {
                runs.push((t.edges[j], t.edges[j + 1]));
            }
            open = true;
        } else {
            open = false;
        }
    }
    runs
}

/// Issue #14: the predicted rub-indicator interval exported from the UQ
/// run (`indicator.csv`, `--from-uq`) holds the indicator of independent
/// steady states: direct harmonic-balance solves (`dualrub_core::solve`,
/// marched in speed, not the continuation the UQ samples use) at parameter
/// points inside the box that are neither collocation nor verification
/// points, at speeds across both rub bands (the hysteresis loop's three-
/// solution window 1095–1130 rad/s left out: which branch a direct solve
/// lands on there is not controlled). Checked with the core's own
/// `check_indicator`, the firmware's check.
#[test]
fn uq_indicator_interval_holds_direct_steady_states() {
    use dualrub_core::envelope::spectrum::check_indicator;
    let (_, set) = case2_export();
    let t = set
        .indicator
        .as_ref()
        .expect("indicator table from the UQ run");
    let doc = uq_json();
    let runs = contact_runs(t);
    assert_eq!(runs.len(), 2, "two rub bands: {runs:?}");
    let nodes: Vec<f64> = doc["collocation_points"]
        .as_array()
        .unwrap()
        .iter()
        .chain(doc["verification"]["points"].as_array().unwrap())
        .map(|g| g[0].as_f64().unwrap())
        .collect();
    let space = dualrub::uq::IntervalModel::new(
        dualrub_core::RotorParams::REFERENCE,
        dualrub::uq::case(2).unwrap(),
    )
    .unwrap();
    let opts = dualrub_core::NewtonOptions::default_for::<f64>();
    let mut checked = [0usize; 2];
    for gamma in [0.37, -0.61, 0.83] {
        assert!(
            nodes.iter().all(|g| (g - gamma).abs() > 0.02),
            "{gamma} is a node: {nodes:?}"
        );
        let model = space.model(&[gamma]).unwrap();
        let mut ws = Box::new(dualrub_core::Workspace64::new());
        for (b, &(a, e)) in runs.iter().enumerate() {
            let mut guess = dualrub_core::Guess::Linear;
            for k in 0..=12 {
                let w = a + 10.0 + (e - a - 20.0) * k as f64 / 12.0;
                if (1095.0..=1130.0).contains(&w) {
                    guess = dualrub_core::Guess::Linear;
                    continue;
                }
                dualrub_core::solve(&model, &mut ws, w, guess, &opts)
                    .unwrap_or_else(|e| panic!("gamma {gamma}, {w} rad/s: {e:?}"));
                guess = dualrub_core::Guess::Current;
                let i = dualrub::uq::indicator::of_condensed(ws.condensed());
                let v = check_indicator(t, w, i);
                assert!(
                    v.is_inside(),
                    "gamma {gamma}, {w:.2} rad/s: indicator {i:e} {v:?}"
                );
                if i > t.threshold {
                    checked[b] += 1;
                }
            }
        }
    }
    // Most of the speeds rub (the band edges of the box differ from those
    // of these points by a few rad/s at most).
    assert!(checked.iter().all(|&c| c >= 20), "{checked:?}");
}

/// Issue #14 with the UQ export: an HP amplitude inside the healthy band
/// at a speed where the run predicts rub for part of the box, with an
/// indicator inside the predicted interval and above the healthy
/// threshold, is `rub_spectral`; the same amplitude with a healthy
/// spectrum stays healthy.
#[test]
fn uq_export_gives_rub_spectral_inside_the_healthy_band() {
    use dualrub_core::envelope::spectrum::check_indicator;
    let (_, set) = case2_export();
    let t = set.indicator.as_ref().unwrap();
    let delta = RotorModel::reference().params().delta;
    let mut found = 0;
    for j in 0..t.lo.len() {
        if t.hi[j] <= 10.0 * t.threshold {
            continue;
        }
        let w = 0.5 * (t.edges[j] + t.edges[j + 1]);
        // An amplitude in the (clipped) healthy band at w, if any.
        let Some(r) = (0..200)
            .map(|k| delta * (0.5 + 0.5 * k as f64 / 200.0))
            .find(|&r| {
                let c = set.check_with_clearance(Rotor::Hp, w, r, delta).condition;
                c == "healthy" || c == "both"
            })
        else {
            continue;
        };
        let i = 0.5 * (t.lo[j].max(t.threshold) + t.hi[j]);
        assert!(check_indicator(t, w, i).is_inside());
        let rep = set.with_indicator(set.check_with_clearance(Rotor::Hp, w, r, delta), i);
        assert_eq!(
            rep.diagnosis.as_deref(),
            Some("rub_spectral"),
            "{w} {r:e} {i:e}"
        );
        assert_eq!(
            rep.indicator
                .as_ref()
                .unwrap()
                .predicted
                .as_ref()
                .unwrap()
                .verdict,
            "inside"
        );
        let calm = set.with_indicator(set.check_with_clearance(Rotor::Hp, w, r, delta), 0.0);
        assert_ne!(calm.diagnosis.as_deref(), Some("rub_spectral"));
        found += 1;
    }
    assert!(
        found >= 1,
        "no speed with a healthy amplitude and a predicted rub spectrum"
    );
    eprintln!("{found} cells with a healthy HP amplitude and a predicted rub spectrum");
}
