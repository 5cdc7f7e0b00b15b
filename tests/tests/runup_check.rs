//! `dualrub envelope check env.bin --csv RUN.csv [--out DIR]`: a run-up
//! taken from the harmonic-balance sweep (every path point from 600 to
//! 1200 rad/s, with the rub indicator of its HB coefficients) against the
//! firmware's envelope file: per-row verdicts, no r_h > δ row healthy, rows
//! in contact spectrally "rub", the others spectrally "healthy".

use std::path::PathBuf;

use dualrub::continuation::{sweep, Silent, SweepSettings};
use dualrub::measure::coefficients_from_condensed;
use dualrub_core::RotorModel;

mod common;
use common::hb_rub_indicator as hb_indicator;

#[test]
fn runup_csv_gives_per_row_verdicts_and_a_plot() {
    let model = RotorModel::reference();
    let delta = model.params().delta;
    let branch = sweep(&model, &SweepSettings::paper(), &mut Silent);
    let mut csv = String::from("omega1,r_h,r_l,rub_indicator\n");
    let mut rows = Vec::new();
    for p in branch
        .points
        .iter()
        .filter(|p| (600.0..=1200.0).contains(&p.omega1))
    {
        let c = coefficients_from_condensed(&model, p.omega1, &p.u).unwrap();
        let ind = hb_indicator(&c);
        csv.push_str(&format!("{},{:e},{:e},{:e}\n", p.omega1, p.r_h, p.r_l, ind));
        // Rub is flagged spectrally from 1 % penetration on (README,
        // `measure`: the indicator vanishes at grazing).
        let detectable = p.in_contact && p.r_h >= 1.01 * delta;
        rows.push((p.r_h, ind, p.in_contact, detectable));
    }
    let dir = std::env::temp_dir().join(format!("dualrub-runup-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = dir.join("run.csv");
    std::fs::write(&run, &csv).unwrap();
    let env = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../firmware/data/envelope.bin");
    let out_dir = dir.join("out");
    let argv = [
        "dualrub",
        "envelope",
        "check",
        env.to_str().unwrap(),
        "--csv",
        run.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ];
    let mut out = Vec::new();
    dualrub::cli::run_argv(&argv, &mut out).unwrap();
    let text = std::fs::read_to_string(out_dir.join("runup.csv")).unwrap();
    let png = std::fs::read(out_dir.join("runup.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let body: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(body.len(), rows.len());
    let (mut rub_rows, mut clipped) = (0, 0);
    for (f, &(r_h, ind, contact, detectable)) in body.iter().zip(&rows) {
        let cond = f[col("condition_h")];
        if r_h > delta {
            assert!(cond != "healthy" && cond != "both", "{f:?}");
            clipped += 1;
        }
        // Spectral verdict: threshold 3e-7 (noise-free HB indicators: the
        // smallest from 1 % penetration on is 7.3e-7, see
        // measure_agreement.rs); between grazing and 1 % either verdict.
        if detectable || !contact {
            assert_eq!(
                f[col("spectrum")],
                if contact { "rub" } else { "healthy" },
                "{f:?} {ind:e}"
            );
        }
        if cond == "rub" {
            rub_rows += 1;
        }
    }
    eprintln!(
        "{} rows, {clipped} above delta, {rub_rows} with condition rub; {}",
        rows.len(),
        String::from_utf8(out).unwrap().trim()
    );
    assert!(clipped > 10 && rub_rows > 10);
    // Without --out: the same CSV on stdout. A bad column is an error
    // naming it.
    let mut out = Vec::new();
    dualrub::cli::run_argv(&argv[..6], &mut out).unwrap();
    assert_eq!(String::from_utf8(out).unwrap(), text);
    std::fs::write(&run, "omega1,amp\n1,2\n").unwrap();
    let e = dualrub::cli::run_argv(&argv[..6], &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains("`r_h`"), "{e}");
    // The plot for the README.
    if let Some(keep) = std::env::var_os("DUALRUB_RUNUP_PNG") {
        std::fs::copy(out_dir.join("runup.png"), keep).unwrap();
    }
    std::fs::remove_dir_all(&dir).ok();
}
