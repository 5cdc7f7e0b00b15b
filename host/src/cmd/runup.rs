//! `dualrub envelope check env.bin --csv RUN.csv [--out DIR]`: a whole
//! run-up (one row per measured speed) against the envelope file: per-row
//! verdicts of r_h (HP healthy band clipped at δ) and, if present, r_l and
//! the rub indicator; with `--out`, `runup.csv` and `runup.png` (the run-up
//! over the HP bands).

use std::io::Write;

use dualrub_core::envelope::{BandId, Kind, Rotor, SectorParams};

use crate::envelope::EnvelopeSet;
use crate::error::HostError;
use crate::plot::{Color, LinePlot, RefLine, Series};

/// One row of a run-up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunRow {
    /// LP speed \[rad/s\].
    pub omega1: f64,
    /// HP amplitude \[m\].
    pub r_h: f64,
    /// LP amplitude \[m\], if given.
    pub r_l: Option<f64>,
    /// Rub indicator, if given.
    pub rub_indicator: Option<f64>,
}

/// Parses a run-up CSV (header with `omega1`, `r_h`, optional `r_l`,
/// `rub_indicator`; other columns ignored). Errors name line and column.
pub fn parse_runup_csv(text: &str) -> Result<Vec<RunRow>, String> {
    let (names, lines) = crate::input::csv_lines(text)?;
    let header = names.join(",");
    let col = |n: &str| names.iter().position(|c| *c == n);
    let need = |n: &str| {
        col(n).ok_or_else(|| format!("the header `{header}` has no column `{n}` (need omega1,r_h)"))
    };
    let (cw, ch) = (need("omega1")?, need("r_h")?);
    let (cl, ci) = (col("r_l"), col("rub_indicator"));
    let mut rows = Vec::new();
    for (ln, line) in lines {
        let f: Vec<&str> = line.split(',').map(|s| s.trim()).collect();
        let get = |c: usize, name: &str| crate::input::csv_number(&f, c, name, ln);
        rows.push(RunRow {
            omega1: get(cw, "omega1")?,
            r_h: get(ch, "r_h")?,
            r_l: cl.map(|c| get(c, "r_l")).transpose()?,
            rub_indicator: ci.map(|c| get(c, "rub_indicator")).transpose()?,
        });
    }
    if rows.is_empty() {
        return Err("no data rows".into());
    }
    Ok(rows)
}

/// The per-row verdict CSV: `row,omega1,r_h,rub_h,healthy_h,condition_h,
/// r_l,rub_l,healthy_l,condition_l,rub_indicator,spectrum,diagnosis_h,
/// indicator_predicted` (empty fields where a column was not given;
/// `spectrum` against the file's threshold, `diagnosis_h` the combined
/// amplitude + spectrum verdict, `indicator_predicted` the indicator
/// against the file's predicted interval, `none` without a table).
pub fn runup_csv(set: &EnvelopeSet, rows: &[RunRow], delta: f64) -> String {
    let mut s = String::from(
        "row,omega1,r_h,rub_h,healthy_h,condition_h,r_l,rub_l,healthy_l,condition_l,rub_indicator,spectrum,diagnosis_h,indicator_predicted\n",
    );
    for (i, r) in rows.iter().enumerate() {
        let h = set.check_with_clearance(Rotor::Hp, r.omega1, r.r_h, delta);
        let v = |x: &Option<crate::envelope::VerdictRecord>| {
            x.as_ref().map_or("none".to_string(), |v| v.verdict.clone())
        };
        let lp = match r.r_l {
            Some(a) => {
                let l = set.check_with_clearance(Rotor::Lp, r.omega1, a, delta);
                format!("{a:e},{},{},{}", v(&l.rub), v(&l.healthy), l.condition)
            }
            None => ",,,".to_string(),
        };
        let sp = match r.rub_indicator {
            Some(x) => {
                let d = set.with_indicator(h.clone(), x);
                let i = d.indicator.as_ref();
                format!(
                    "{x:e},{},{},{}",
                    i.map_or("none", |i| i.spectrum.as_str()),
                    d.diagnosis.as_deref().unwrap_or("none"),
                    i.and_then(|i| i.predicted.as_ref())
                        .map_or("none", |p| p.verdict.as_str())
                )
            }
            None => ",,,".to_string(),
        };
        s.push_str(&format!(
            "{},{},{:e},{},{},{},{lp},{sp}\n",
            i + 1,
            r.omega1,
            r.r_h,
            v(&h.rub),
            v(&h.healthy),
            h.condition
        ));
    }
    s
}

/// The run-up over the HP rub envelope and healthy band (sector edges as
/// drawn by the PAI back-transform), with δ.
pub fn runup_plot(set: &EnvelopeSet, rows: &[RunRow], delta: f64) -> LinePlot {
    let mut plot = LinePlot::new("run-up over the HP envelope", "omega1 [rad/s]", "r_h [mm]");
    for (k, (kind, name)) in [
        (Kind::Rub, "rub envelope"),
        (Kind::Healthy, "healthy band (clipped at δ)"),
    ]
    .into_iter()
    .enumerate()
    {
        let Some(b) = set.band(BandId::new(Rotor::Hp, kind)) else {
            continue;
        };
        for (si, s) in b.sectors.iter().enumerate() {
            let p = SectorParams {
                omega0: s.omega0,
                r0: s.r0,
                a_scale: s.a_scale,
            };
            for rho in [&s.rho_lo, &s.rho_hi] {
                let pts = s
                    .alpha
                    .iter()
                    .zip(rho.iter())
                    .map(|(&a, &r)| {
                        let (w, amp) = p.to_plane(a, r);
                        // As in the verdicts: an HP amplitude above δ is
                        // never healthy.
                        let amp = if kind == Kind::Healthy {
                            amp.min(delta)
                        } else {
                            amp
                        };
                        (w, amp * 1e3)
                    })
                    .collect();
                let label = if si == 0 && std::ptr::eq(rho, &s.rho_lo) {
                    name
                } else {
                    ""
                };
                plot.series.push(if kind == Kind::Rub {
                    Series::line(label, pts, Color::palette(k))
                } else {
                    Series::dashed(label, pts, Color::palette(k))
                });
            }
        }
    }
    let pts = rows.iter().map(|r| (r.omega1, r.r_h * 1e3)).collect();
    let mut run = Series::markers("run-up r_h", pts, Color::palette(2));
    run.size = 3;
    plot.series.push(run);
    plot.hlines.push(RefLine::new(
        delta * 1e3,
        &format!("clearance δ = {:.3} mm", delta * 1e3),
        Color::palette(3),
    ));
    plot
}

/// Runs the run-up check of the `--csv` file `csv` against `set`; with
/// `out_dir` (`--out`), writes `runup.csv` and `runup.png` there.
pub fn run(
    csv: Option<&std::path::Path>,
    out_dir: Option<&std::path::Path>,
    set: &EnvelopeSet,
    delta: f64,
    out: &mut dyn Write,
) -> Result<(), HostError> {
    let Some(path) = csv else {
        return Err(HostError::InvalidOption {
            option: "--omega",
            message: "give --omega and --amp, or --csv RUN.csv".into(),
        });
    };
    let text = std::fs::read_to_string(path).map_err(|error| HostError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let rows = parse_runup_csv(&text).map_err(|message| HostError::InvalidOption {
        option: "--csv",
        message: format!("`{}`: {message}", path.display()),
    })?;
    let csv = runup_csv(set, &rows, delta);
    match out_dir {
        Some(dir) => {
            let mut files = crate::output::OutputSet::new(dir)?;
            files.stage("runup.csv", csv.as_bytes())?;
            crate::plot::register_bundled_font()?;
            files.stage("runup.png", &runup_plot(set, &rows, delta).png_bytes()?)?;
            files.commit()?;
            writeln!(
                out,
                "run-up: {} rows checked; wrote {}/runup.csv and runup.png",
                rows.len(),
                dir.display()
            )
            .map_err(HostError::Output)
        }
        None => out.write_all(csv.as_bytes()).map_err(HostError::Output),
    }
}
