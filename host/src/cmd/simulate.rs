//! `dualrub simulate --omega <rad/s> [--t-end S] [--transient S] [--json]
//! [--params FILE.toml]`: steady-state amplitudes at one LP speed by time
//! integration of the full 8-DOF equation of motion (see
//! [`crate::simulate`]), as a check of `dualrub solve`.

use std::io::Write;

use serde::{Deserialize, Serialize};

use crate::cmd::{parse_omega, ModelArgs};
use crate::error::HostError;
use crate::simulate::{
    check_step_budget, default_transient, default_window, simulate, SimulateError, SimulateOptions,
    SimulationResult, DEFAULT_ATOL, DEFAULT_RTOL, MAX_HP_PHASES,
};
use dualrub_core::RotorModel;

/// Arguments of `dualrub simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// LP speed omega1 in rad/s, or with a unit (10000rpm, 175Hz); at most
    /// 1e5 rad/s.
    #[arg(long, value_name = "SPEED", allow_negative_numbers = true, value_parser = parse_omega)]
    pub omega: f64,
    /// End of the integration in s (> --transient, ≤ 1e4); default: transient +
    /// max(0.5 s, 50 LP revolutions).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = parse_seconds)]
    pub t_end: Option<f64>,
    /// Transient discarded before the amplitudes are measured, in s (≥ 0);
    /// default: max(1 s, 30 decay times of the slowest mode at this speed).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = parse_seconds)]
    pub transient: Option<f64>,
    /// Relative tolerance of the adaptive step control, in [1e-13, 1e-2].
    #[arg(long, default_value_t = DEFAULT_RTOL, allow_negative_numbers = true)]
    pub rtol: f64,
    /// Absolute tolerance (m, rad, m/s, rad/s), in (0, 1e-3].
    #[arg(long, default_value_t = DEFAULT_ATOL, allow_negative_numbers = true)]
    pub atol: f64,
    /// Number of HP unbalance phases of the phase envelope (1..=64): with
    /// n > 1 the amplitudes are the largest over n integrations with HP
    /// phases spread over the torus (comparable with the harmonic-balance
    /// torus maximum); 1 = the physical response (both phases 0 at t = 0).
    #[arg(long, value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u32).range(1..=MAX_HP_PHASES as i64))]
    pub hp_phases: u32,
    /// The rotor.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object (keys: omega1, omega2, r_l, r_h, t_end,
    /// transient, steps) instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write the time history of the window (first HP phase) to
    /// DIR/timehistory.csv (columns t,x_l,y_l,x_h,y_h), sampled at --fs,
    /// with DIR/orbit.png and DIR/spectrum.png (what `measure` finds).
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// Sample rate of the time history in Hz (with --out or --probe-record).
    #[arg(long, value_name = "HZ", default_value_t = 40_000.0)]
    pub fs: f64,
    /// Also write the first --probe-samples samples of the time history as
    /// a probe record (binary, i16 counts of 2e-8 m; the firmware's input
    /// format, `dualrub_core::measure::record`).
    #[arg(long, value_name = "FILE.bin")]
    pub probe_record: Option<std::path::PathBuf>,
    /// Samples per channel of the probe record.
    #[arg(long, value_name = "N", default_value_t = 1024)]
    pub probe_samples: usize,
}

/// Parses a time \[s\]: a finite number ≥ 0.
pub fn parse_seconds(s: &str) -> Result<f64, String> {
    let t: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a time in seconds, got `{s}`"))?;
    if !(t.is_finite() && t >= 0.0) {
        return Err(format!("time must be finite and >= 0 s, got {t}"));
    }
    Ok(t)
}

/// The JSON record of `dualrub simulate --json`. The field names are a
/// public interface: exactly `omega1, omega2, r_l, r_h, t_end, transient,
/// steps`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateRecord {
    /// LP speed ω1 \[rad/s\].
    pub omega1: f64,
    /// HP speed ω2 = λ ω1 \[rad/s\].
    pub omega2: f64,
    /// LP amplitude r_l \[m\].
    pub r_l: f64,
    /// HP amplitude r_h \[m\].
    pub r_h: f64,
    /// End of the integration \[s\].
    pub t_end: f64,
    /// Transient before the measurement window \[s\].
    pub transient: f64,
    /// Accepted integration steps (all HP phases).
    pub steps: u64,
}

impl From<&SimulationResult> for SimulateRecord {
    fn from(r: &SimulationResult) -> Self {
        SimulateRecord {
            omega1: r.omega1,
            omega2: r.omega2,
            r_l: r.r_l,
            r_h: r.r_h,
            t_end: r.t_end,
            transient: r.transient,
            steps: r.steps,
        }
    }
}

/// The library options of `args` (validated, with CLI flag names in the
/// error messages) for `model`: without `--transient`, the transient is
/// [`default_transient`] at `--omega`; the step budget is checked.
pub fn options_for(args: &Args, model: &RotorModel) -> Result<SimulateOptions, HostError> {
    let transient = args
        .transient
        .unwrap_or_else(|| default_transient(model, args.omega));
    let opts = options_with(args, transient)?;
    check_step_budget(model, args.omega, &opts).map_err(cli_error)?;
    Ok(opts)
}

/// A library error with the CLI's flag names (option errors are usage
/// errors).
fn cli_error(e: SimulateError) -> HostError {
    match e {
        SimulateError::InvalidOption {
            name,
            value,
            requirement,
        } => HostError::InvalidOption {
            option: flag(name),
            message: format!("{value}: {requirement}"),
        },
        SimulateError::StepBudget {
            name,
            value,
            steps,
            budget,
            longest,
        } => HostError::InvalidOption {
            option: flag(name),
            message: format!(
                "{value} s needs at least {steps:.3e} integration steps at this speed, more than \
                 the budget of {budget} per stage: at most about {longest:.0} s"
            ),
        },
        other => HostError::Simulate(other.to_string()),
    }
}

fn options_with(args: &Args, transient: f64) -> Result<SimulateOptions, HostError> {
    let opts = SimulateOptions {
        t_end: args.t_end,
        transient,
        rtol: args.rtol,
        atol: args.atol,
        hp_phases: args.hp_phases,
        ..SimulateOptions::default()
    };
    opts.validate(args.omega).map_err(cli_error)?;
    Ok(opts)
}

fn flag(name: &'static str) -> &'static str {
    match name {
        "t_end" => "--t-end",
        "transient" => "--transient",
        "rtol" => "--rtol",
        "atol" => "--atol",
        "hp_phases" => "--hp-phases",
        other => other,
    }
}

/// Runs `dualrub simulate`.
pub fn run(args: &Args, out: &mut dyn Write) -> Result<(), HostError> {
    let model = args.model.load()?;
    let opts = options_for(args, &model)?;
    let res =
        simulate(&model, args.omega, &opts).map_err(|e| HostError::Simulate(e.to_string()))?;
    if !(res.r_l.is_finite() && res.r_h.is_finite()) {
        // Never print inf/NaN as a result (the divergence check should
        // have stopped the run before).
        return Err(HostError::Simulate(
            SimulateError::Diverged {
                omega1: res.omega1,
                t: res.t_end,
                reason: "the amplitudes are not finite".into(),
            }
            .to_string(),
        ));
    }
    if args.out.is_some() || args.probe_record.is_some() {
        let one = SimulateOptions {
            hp_phases: 1,
            ..opts.clone()
        };
        let rec = crate::simulate::record::record(&model, args.omega, &one, args.fs).map_err(
            |e| match e {
                SimulateError::InvalidOption {
                    name: "fs",
                    value,
                    requirement,
                } => HostError::InvalidOption {
                    option: "--fs",
                    message: format!("{value}: {requirement}"),
                },
                other => HostError::Simulate(other.to_string()),
            },
        )?;
        if let Some(path) = &args.probe_record {
            let bytes = crate::measure::probe_record_bytes(
                &rec.t,
                &rec.x,
                rec.fs,
                rec.omega1,
                rec.omega2,
                args.probe_samples,
                crate::measure::RECORD_SCALE,
            )
            .map_err(|message| HostError::InvalidOption {
                option: "--probe-samples",
                message,
            })?;
            crate::output::write_atomic(path, &bytes)?;
        }
        if let Some(dir) = &args.out {
            use super::waveform_plot::{orbit_plot, spectrum_plot};
            let mut set = crate::output::OutputSet::new(dir)?;
            set.stage(
                "timehistory.csv",
                crate::measure::signal_csv(&rec.t, &rec.x).as_bytes(),
            )?;
            // The spectrum is what `measure` finds in the time history.
            let (_, m) =
                crate::measure::measure_samples(&rec.x, rec.fs, rec.omega1, rec.omega2, rec.t[0])
                    .map_err(|e| HostError::InvalidOption {
                    option: "--t-end",
                    message: format!("the spectrum plot needs `measure` on the window: {e}"),
                })?;
            let c = crate::measure::measured_coefficients(&m);
            let delta = model.params().delta;
            let title = format!("simulated orbits at omega1 = {} rad/s", rec.omega1);
            set.stage("orbit.png", &orbit_plot(&title, &rec.x, delta).png_bytes()?)?;
            let title = format!("measured HP spectrum at omega1 = {} rad/s", rec.omega1);
            set.stage(
                "spectrum.png",
                &spectrum_plot(&title, &c, model.lambda()).png_bytes()?,
            )?;
            set.commit()?;
        }
    }
    if args.json {
        let text = serde_json::to_string(&SimulateRecord::from(&res)).map_err(HostError::Json)?;
        writeln!(out, "{text}").map_err(HostError::Output)?;
    } else {
        write_text(model.params().delta, &opts, &res, out).map_err(HostError::Output)?;
    }
    Ok(())
}

/// The human-readable report.
fn write_text(
    delta: f64,
    opts: &SimulateOptions,
    r: &SimulationResult,
    out: &mut dyn Write,
) -> std::io::Result<()> {
    let state = if r.r_h > delta {
        "rubbing"
    } else {
        "no contact"
    };
    writeln!(
        out,
        "time integration at omega1 = {} rad/s (omega2 = {} rad/s), DOPRI5 rtol {:e} atol {:e}",
        r.omega1, r.omega2, opts.rtol, opts.atol
    )?;
    writeln!(
        out,
        "  window     = [{}, {}] s (transient {} s; default window {} s)",
        r.transient,
        r.t_end,
        r.transient,
        default_window(r.omega1)
    )?;
    if r.phases.len() > 1 {
        writeln!(
            out,
            "  envelope   = max over {} HP unbalance phases",
            r.phases.len()
        )?;
    }
    let um = crate::units::micrometres;
    writeln!(out, "  r_l        = {:.6e} m = {}", r.r_l, um(r.r_l))?;
    writeln!(
        out,
        "  r_h        = {:.6e} m = {}   (clearance delta = {delta:e} m = {}: {state})",
        r.r_h,
        um(r.r_h),
        um(delta)
    )?;
    writeln!(
        out,
        "  steps      = {} accepted, {} rejected, {} evaluations",
        r.steps, r.rejected, r.evaluations
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmd::{parse_cli, run_cli};

    #[test]
    fn json_has_exactly_the_documented_keys() {
        let (r, out) = run_cli(&[
            "dualrub",
            "simulate",
            "--omega",
            "600",
            "--transient",
            "0.2",
            "--t-end",
            "0.3",
            "--json",
        ]);
        r.unwrap();
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        keys.sort_unstable();
        assert_eq!(
            keys,
            [
                "omega1",
                "omega2",
                "r_h",
                "r_l",
                "steps",
                "t_end",
                "transient"
            ]
        );
        let rec: SimulateRecord = serde_json::from_str(&out).unwrap();
        assert_eq!((rec.omega1, rec.t_end, rec.transient), (600.0, 0.3, 0.2));
        assert!(rec.steps > 0 && rec.r_h > 0.0 && rec.r_l > 0.0);
    }

    #[test]
    fn text_report() {
        let (r, out) = run_cli(&[
            "dualrub",
            "simulate",
            "--omega",
            "1100",
            "--transient",
            "0.1",
            "--t-end",
            "0.15",
        ]);
        r.unwrap();
        for key in ["r_l", "r_h", "steps", "window", "omega2"] {
            assert!(out.contains(key), "{key}: {out}");
        }
    }

    #[test]
    fn t_end_not_after_transient_is_rejected() {
        for (te, tr) in [("1", "1"), ("0.5", "1"), ("0", "0")] {
            let (r, out) = run_cli(&[
                "dualrub",
                "simulate",
                "--omega",
                "600",
                "--t-end",
                te,
                "--transient",
                tr,
            ]);
            let e = r.unwrap_err();
            assert!(e.to_string().contains("--t-end"), "{e}");
            assert!(out.is_empty());
        }
    }

    #[test]
    fn bad_values_are_usage_errors() {
        for argv in [
            &["dualrub", "simulate", "--omega", "-5"][..],
            &["dualrub", "simulate", "--omega", "nan"],
            &["dualrub", "simulate", "--omega", "600", "--t-end", "-1"],
            &[
                "dualrub",
                "simulate",
                "--omega",
                "600",
                "--transient",
                "inf",
            ],
            &["dualrub", "simulate", "--omega", "600", "--hp-phases", "0"],
            &["dualrub", "simulate"],
        ] {
            assert!(parse_cli(argv).is_err(), "{argv:?}");
        }
        let (r, _) = run_cli(&["dualrub", "simulate", "--omega", "600", "--rtol", "0"]);
        assert!(r.unwrap_err().to_string().contains("--rtol"));
    }
}
