//! `dualrub sweep [--from 0] [--to 1500] [--out DIR] [--params FILE]`:
//! the steady-state response curve over the LP speed by continuation.
//!
//! Writes, all-or-nothing, into DIR (default `out`; a sweep that does not
//! reach its end speed writes nothing and leaves DIR unchanged):
//! * `sweep.csv` — one row per path point, in path order, columns
//!   `omega1,omega2,r_l,r_h,arc_length,newton_iterations,in_contact,contact_points,d_omega_ds,stable,max_exponent`
//!   ([`crate::sweep::csv`]);
//! * `sweep.json` — folds (with `corner`, `slope_before`, `slope_after`),
//!   rub bands (edges are located grazing speeds: `enter_grazing`,
//!   `exit_grazing`), counts, timings, termination, the parameters and
//!   settings used;
//! * `sweep.svg`, `sweep.png` — r_h and r_l vs ω1, clearance line, folds.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;

use dualrub_core::RotorModel;

use crate::cmd::ModelArgs;
use crate::continuation::{sweep, Branch, BranchPoint, Observer, SweepSettings};
use crate::error::HostError;
use crate::output::OutputSet;
use crate::sweep::{stability_pass, write_outputs};

/// Arguments of `dualrub sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Start LP speed in rad/s, or with a unit (600rpm, 10Hz); 0 ≤ from < to.
    #[arg(long, value_name = "SPEED", default_value_t = 0.0, allow_negative_numbers = true,
          value_parser = crate::units::speed_arg)]
    pub from: f64,
    /// End LP speed in rad/s, or with a unit (14000rpm, 230Hz); at most 1e5 rad/s.
    #[arg(long, value_name = "SPEED", default_value_t = 1500.0, allow_negative_numbers = true,
          value_parser = crate::units::speed_arg)]
    pub to: f64,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// The rotor.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Skip the SVG/PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Skip the stability analysis (Hill's method): the CSV columns
    /// `stable`, `max_exponent` stay empty and `stability_changes` is null.
    #[arg(long)]
    pub no_stability: bool,
}

/// Progress on stderr, only when stderr is a terminal.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Observer for Progress {
    fn on_point(&mut self, p: &BranchPoint, s: &SweepSettings) {
        if let Some(bar) = &self.bar {
            let frac = ((p.omega1 - s.from()) / (s.to() - s.from())).clamp(0.0, 1.0);
            bar.set_position((frac * 1000.0) as u64);
            bar.set_message(format!(
                "omega1 = {:.1} rad/s, r_h = {:.3e} m",
                p.omega1, p.r_h
            ));
        }
    }
}

/// Runs the sweep and writes the outputs.
pub fn run(args: &Args, out: &mut dyn Write) -> Result<(), HostError> {
    let invalid = |e: crate::continuation::SettingError| HostError::InvalidOption {
        option: if e.name == "from" { "--from" } else { "--to" },
        message: e.to_string(),
    };
    let settings = SweepSettings::new(args.from, args.to).map_err(invalid)?;
    let model = args.model.load()?;
    let mut files = OutputSet::new(&args.out)?;
    files.owns(&["sweep.csv", "sweep.json", "sweep.svg", "sweep.png"]);
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(1000);
        if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:40} ETA {eta} {msg}") {
            b.set_style(style);
        }
        b
    });
    let mut progress = Progress { bar };
    let branch = sweep(&model, &settings, &mut progress);
    if let Some(b) = &progress.bar {
        b.finish_and_clear();
    }
    if !branch.termination.is_success() {
        // An incomplete sweep never replaces a complete set: nothing is
        // written (the staging directory is removed with `files`).
        writeln!(out, "{}", report(&model, &branch)).map_err(HostError::Output)?;
        return Err(HostError::Sweep {
            message: format!(
                "{}; nothing written, `{}` is unchanged",
                branch.termination,
                args.out.display()
            ),
        });
    }
    let stability = if args.no_stability {
        None
    } else {
        Some(stability_pass(&model, &branch)?)
    };
    write_outputs(
        &mut files,
        &model,
        &settings,
        &branch,
        !args.no_plots,
        stability.as_ref(),
    )?;
    let written = files.commit()?;
    writeln!(out, "{}", report(&model, &branch)).map_err(HostError::Output)?;
    if let Some(stability) = &stability {
        for c in &stability.changes {
            writeln!(
                out,
                "stability change ({:?}): omega1 = {:.3} rad/s, r_h = {:.4e} m, {}",
                c.kind,
                c.omega1,
                c.r_h,
                if c.becomes_stable {
                    "becomes stable"
                } else {
                    "loses stability"
                }
            )
            .map_err(HostError::Output)?;
        }
    }
    for p in &written {
        writeln!(out, "wrote {}", p.display()).map_err(HostError::Output)?;
    }
    Ok(())
}

/// A short human-readable summary.
pub fn report(model: &RotorModel, b: &Branch) -> String {
    let mut s = format!(
        "sweep: {} ({} points: {} linear, {} continuation; {} Newton iterations, {} factorisations; {:.3} s)\n",
        b.termination,
        b.points.len(),
        b.stats.linear_points,
        b.stats.continuation_points,
        b.stats.newton_iterations,
        b.stats.factorisations,
        b.stats.elapsed_s
    );
    s.push_str(&format!(
        "clearance delta = {:.4e} m = {}\n",
        model.params().delta,
        crate::units::micrometres(model.params().delta)
    ));
    for band in &b.rub_bands {
        s.push_str(&format!(
            "rub band: omega1 {:.2} .. {:.2} rad/s (enter {:.2}, exit {:.2}), max r_h = {:.4e} m = {}\n",
            band.omega_min, band.omega_max, band.omega_enter, band.omega_exit, band.r_h_max,
            crate::units::micrometres(band.r_h_max)
        ));
    }
    for f in &b.folds {
        s.push_str(&format!(
            "fold ({:?}): omega1 = {:.3} rad/s, r_h = {:.4e} m = {}, r_l = {:.4e} m = {}{}\n",
            f.kind,
            f.omega1,
            f.r_h,
            crate::units::micrometres(f.r_h),
            f.r_l,
            crate::units::micrometres(f.r_l),
            if f.corner { " (corner)" } else { "" }
        ));
    }
    s.trim_end().to_string()
}
