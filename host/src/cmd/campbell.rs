//! `dualrub campbell [--to <rad/s>] [--json] [--out DIR] [--params FILE.toml]`:
//! the Campbell diagram (damped natural frequencies vs LP speed, forward and
//! backward whirl) and the forward-whirl critical speeds (see
//! [`crate::campbell`]).
//!
//! * stdout: a table, or with `--json` one JSON object whose key
//!   `critical_speeds` holds `{"lp_excited": [ω1, …], "hp_excited": [ω1, …]}`
//!   (ascending LP speeds in rad/s; a public interface), beside `lambda`,
//!   `omega_max`, `critical_details` (per critical speed: `omega1`,
//!   `omega2`, `frequency`, `mode`, `damping_ratio`, `whirl_ratio`) and
//!   `modes` (per track: `mode`, `whirl`, frequency and damping ratio at
//!   ω1 = 0 and at `--to`).
//! * `--out DIR` (created if needed): `campbell.json` (the same object plus
//!   every track point), `campbell.svg`, `campbell.png`. All three are
//!   rendered before anything is written and appear together or not at all.

use std::io::Write;
use std::path::PathBuf;

use dualrub_core::RotorModel;

use crate::campbell::{campbell, plot_in, Campbell, CampbellOptions, CriticalSpeed, PlotUnits};
use crate::campbell_doc::{check_to, full_json, summary_json};
use crate::cmd::ModelArgs;
use crate::error::HostError;
use crate::output::OutputSet;

/// Arguments of `dualrub campbell`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Upper LP speed of the diagram in rad/s, or with a unit (33000rpm,
    /// 550Hz); the range starts at 0 and ends at most at 1e5 rad/s.
    #[arg(long, value_name = "SPEED", default_value_t = 3500.0,
          allow_hyphen_values = true, value_parser = parse_to)]
    pub to: f64,
    /// The rotor.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write campbell.json, campbell.svg and campbell.png into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Axis units of the plot: rad/s, or rpm (speed) and Hz (frequency).
    #[arg(long, value_enum, default_value_t = PlotUnits::RadPerS)]
    pub plot_units: PlotUnits,
}

/// Parses `--to`: a finite LP speed in `(0, OMEGA_MAX]` rad/s (units as
/// in [`crate::units::parse_speed`]).
pub fn parse_to(s: &str) -> Result<f64, String> {
    let w = crate::units::speed_arg(s).map_err(|e| format!("the upper LP speed: {e}"))?;
    check_to(w)
}

/// Runs `dualrub campbell`.
pub fn run(args: &Args, out: &mut dyn Write) -> Result<(), HostError> {
    // Re-check (the library API can be called without clap).
    check_to(args.to).map_err(|message| HostError::InvalidOption {
        option: "--to",
        message,
    })?;
    let model = args.model.load()?;
    // Fail on an unusable output directory before the work.
    let files = args.out.as_deref().map(OutputSet::new).transpose()?;
    let diagram = campbell(&model, &CampbellOptions::up_to(args.to))?;

    if let Some(mut files) = files {
        let text = serde_json::to_string(&full_json(&diagram)?).map_err(HostError::Json)?;
        let figure = plot_in(&diagram, args.plot_units);
        let svg = figure.svg_string()?;
        let png = figure.png_bytes()?;
        files.stage("campbell.json", format!("{text}\n").as_bytes())?;
        files.stage("campbell.svg", svg.as_bytes())?;
        files.stage("campbell.png", &png)?;
        files.commit()?;
    }

    if args.json {
        let text = serde_json::to_string(&summary_json(&diagram)).map_err(HostError::Json)?;
        writeln!(out, "{text}").map_err(HostError::Output)?;
    } else {
        write_table(&model, &diagram, args.out.as_ref(), out).map_err(HostError::Output)?;
    }
    Ok(())
}

/// The human-readable report.
fn write_table(
    model: &RotorModel,
    d: &Campbell,
    dir: Option<&PathBuf>,
    out: &mut dyn Write,
) -> std::io::Result<()> {
    let lam = model.lambda();
    writeln!(
        out,
        "Campbell diagram: omega1 = 0 .. {} rad/s, omega2 = {lam} omega1",
        d.omega_max
    )?;
    writeln!(out)?;
    writeln!(out, "forward-whirl critical speeds:")?;
    writeln!(
        out,
        "  {:<27} {:>14} {:>14} {:>17} {:>5} {:>9}",
        "excitation", "omega1 [rad/s]", "omega2 [rad/s]", "frequency [rad/s]", "mode", "damping"
    )?;
    let mut all: Vec<&CriticalSpeed> = d.critical_lp.iter().chain(&d.critical_hp).collect();
    all.sort_by(|a, b| a.omega1.total_cmp(&b.omega1));
    if all.is_empty() {
        writeln!(out, "  (none up to {} rad/s)", d.omega_max)?;
    }
    for c in all {
        let exc = match c.excitation {
            crate::campbell::Excitation::Lp => "LP unbalance (w = w1)".to_string(),
            crate::campbell::Excitation::Hp => format!("HP unbalance (w = {lam} w1)"),
        };
        writeln!(
            out,
            "  {:<27} {:>14.3} {:>14.3} {:>17.3} {:>5} {:>8.2}%",
            exc,
            c.omega1,
            c.omega2,
            c.frequency,
            d.tracks[c.track].label,
            100.0 * c.damping_ratio
        )?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "modes (damped natural frequency [rad/s] at omega1 = 0 and {}):",
        d.omega_max
    )?;
    for t in &d.tracks {
        if let (Some(a), Some(b)) = (t.points.first(), t.points.last()) {
            writeln!(
                out,
                "  {:<4} {:<9} {:>12.3} -> {:>12.3}",
                t.label,
                t.whirl.name(),
                a.frequency,
                b.frequency
            )?;
        }
    }
    if let Some(dir) = dir {
        writeln!(out)?;
        writeln!(
            out,
            "wrote campbell.json, campbell.svg, campbell.png in {}",
            dir.display()
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmd::parse_cli;
    use dualrub_core::OMEGA_MAX;

    #[test]
    fn to_parser() {
        assert_eq!(parse_to("3500"), Ok(3500.0));
        assert_eq!(parse_to(" 1e5 "), Ok(OMEGA_MAX));
        for bad in ["0", "-1", "nan", "inf", "1e6", "x", ""] {
            let e = parse_to(bad).unwrap_err();
            assert!(e.contains("upper LP speed"), "{bad}: {e}");
        }
    }

    #[test]
    fn defaults() {
        let command = parse_cli(&["dualrub", "campbell"]).unwrap();
        let crate::cmd::Command::Campbell(a) = command else {
            panic!("not campbell")
        };
        assert_eq!(a.to, 3500.0);
        assert!(!a.json && a.out.is_none() && a.model.params.is_none());
    }

    #[test]
    fn library_call_with_a_bad_range_is_an_error() {
        let args = Args {
            to: f64::NAN,
            model: ModelArgs { params: None },
            json: true,
            out: None,
            plot_units: PlotUnits::RadPerS,
        };
        let mut out = Vec::new();
        let e = run(&args, &mut out).unwrap_err();
        assert!(e.to_string().contains("--to"), "{e}");
        assert!(out.is_empty());
    }
}
