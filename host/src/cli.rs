//! The command line: a clap [`Cli`] with one [`Command`] variant per
//! subcommand; each subcommand lives in its own module under [`crate::cmd`].
//!
//! To add a subcommand: create `cmd/<name>.rs` with an `Args` struct
//! (`#[derive(clap::Args)]`, flatten [`ModelArgs`] if it needs a rotor) and a
//! `run(&Args, &mut dyn Write) -> Result<(), HostError>`, then add a variant
//! here and one arm in [`Cli::run`].

use std::io::Write;
use std::path::PathBuf;

use clap::{Parser, Subcommand};
use dualrub_core::{RotorModel, OMEGA_MAX};

use crate::cmd;
use crate::error::HostError;
use crate::params_file;

/// dualrub: steady-state responses of the rub-impact dual rotor
/// (multi-dimensional harmonic balance).
#[derive(Debug, Parser)]
#[command(name = "dualrub", version)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve the steady state at one LP speed, starting from the linear solution.
    Solve(cmd::solve::Args),
    /// Sweep the LP speed by arc-length continuation; write CSV, JSON and plots.
    Sweep(cmd::sweep::Args),
    /// Campbell diagram: damped natural frequencies vs LP speed, forward and
    /// backward whirl, forward-whirl critical speeds (LP- and HP-excited).
    Campbell(cmd::campbell::Args),
    /// Time-integrate the full 8-DOF equation of motion at one LP speed
    /// (adaptive Dormand-Prince 5(4)) and report the steady-state amplitudes.
    Simulate(cmd::simulate::Args),
    /// Response envelopes for condition monitoring: export a band file
    /// (from a deterministic sweep ± a margin, or a UQ case), check a
    /// measured (speed, amplitude) against it, list its contents.
    Envelope(cmd::envelope::Args),
    /// Interval bounds of the response curves (Chebyshev collocation
    /// surrogate with polar angle interpolation) for a case or given
    /// uncertain parameters; bounds.csv, uq.json, plots.
    Uq(cmd::uq::Args),
    /// Interval scanning method (tensor grid of sweeps, resumable) against
    /// the surrogate bounds: the error ratio eta; ism.json, plots.
    Ism(cmd::ism::Args),
    /// All nine cases of the paper: one report page with every case's band.
    Cases(cmd::cases::Args),
    /// Measure a recorded probe signal (x/y of both rotors): orbit maxima,
    /// every harmonic k1 omega1 + k2 omega2 of the set, rub indicator.
    Measure(cmd::measure::Args),
}

impl Cli {
    /// Runs the chosen subcommand, writing its results to `out` (stdout in
    /// the binary). Errors are returned for the caller to print.
    pub fn run(&self, out: &mut dyn Write) -> Result<(), HostError> {
        match &self.command {
            Command::Solve(args) => cmd::solve::run(args, out),
            Command::Sweep(args) => cmd::sweep::run(args, out),
            Command::Campbell(args) => cmd::campbell::run(args, out),
            Command::Simulate(args) => cmd::simulate::run(args, out),
            Command::Envelope(args) => cmd::envelope::run(args, out),
            Command::Uq(args) => cmd::uq::run(args, out),
            Command::Ism(args) => cmd::ism::run(args, out),
            Command::Cases(args) => cmd::cases::run(args, out),
            Command::Measure(args) => cmd::measure::run(args, out),
        }
    }
}

/// Options shared by every subcommand that needs a rotor.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelArgs {
    /// Rotor parameter file: TOML with every parameter in a [rotor] table,
    /// SI units (m, kg, N/m), keys as in host/data/rotor.toml (docs/model.md
    /// explains them); default: the built-in reference rotor.
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<PathBuf>,
}

impl ModelArgs {
    /// The validated model: from `--params`, or the reference rotor.
    pub fn load(&self) -> Result<RotorModel, HostError> {
        match &self.params {
            Some(path) => {
                let model = params_file::load_model(path)?;
                for w in params_file::plausibility_warnings(model.params()) {
                    eprintln!("warning: {}: {w}", path.display());
                }
                Ok(model)
            }
            None => Ok(RotorModel::reference()),
        }
    }
}

/// Parses an LP speed ω1 (rad/s, or with a unit: `10000rpm`, `175Hz`, see
/// [`crate::units::parse_speed`]): finite and in `[0, OMEGA_MAX]` rad/s.
/// (clap value parser; the message is shown after clap's
/// "invalid value '…' for '--omega …'").
pub fn parse_omega(s: &str) -> Result<f64, String> {
    let omega = crate::units::speed_arg(s).map_err(|e| format!("omega: {e}"))?;
    if !(omega.is_finite() && (0.0..=OMEGA_MAX).contains(&omega)) {
        return Err(format!(
            "omega must be finite and in [0, {OMEGA_MAX}] rad/s, got {omega}"
        ));
    }
    Ok(omega)
}

/// Test helper: parses `argv` and runs the command into a buffer.
#[cfg(test)]
pub(crate) fn run_cli(argv: &[&str]) -> (Result<(), HostError>, String) {
    let cli = Cli::try_parse_from(argv).expect("valid command line");
    let mut out = Vec::new();
    let r = cli.run(&mut out);
    (r, String::from_utf8(out).expect("UTF-8 output"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn omega_parser() {
        assert_eq!(parse_omega("1100"), Ok(1100.0));
        assert_eq!(parse_omega("0"), Ok(0.0));
        assert_eq!(parse_omega("1e5"), Ok(OMEGA_MAX));
        // Units: 10000 rpm = 10000·2π/60 rad/s, 175 Hz = 175·2π rad/s.
        let rpm = parse_omega("10000rpm").unwrap();
        assert!((rpm - 10000.0 * std::f64::consts::PI / 30.0).abs() < 1e-12);
        let hz = parse_omega("175Hz").unwrap();
        assert!((hz - 350.0 * std::f64::consts::PI).abs() < 1e-12);
        // 1e5 rad/s is the limit in any unit: 1e6 rpm = 104720 rad/s.
        assert!(parse_omega("1e6rpm").unwrap_err().contains("omega"));
        for bad in ["-1", "nan", "NaN", "inf", "1e6", "fast", "", "1100 m/s"] {
            let e = parse_omega(bad).unwrap_err();
            assert!(e.contains("omega"), "{bad}: {e}");
        }
    }

    /// Every (sub)command's long help, with its command path.
    fn all_help(cmd: &mut clap::Command, path: &str, out: &mut Vec<(String, String)>) {
        let path = format!("{path} {}", cmd.get_name());
        out.push((path.clone(), cmd.render_long_help().to_string()));
        for sub in cmd.get_subcommands_mut() {
            all_help(sub, &path, out);
        }
    }

    #[test]
    fn help_texts_are_for_users() {
        let mut helps = Vec::new();
        all_help(&mut Cli::command(), "", &mut helps);
        assert!(helps.len() >= 12, "{}", helps.len());
        for (path, text) in &helps {
            // rustdoc escapes leak into clap's text.
            for esc in ["\\[", "\\]", "\\_", "\\*"] {
                assert!(!text.contains(esc), "{path}: `{esc}` in\n{text}");
            }
            // References to files and notes users do not have.
            let lower = text.to_lowercase();
            for (i, _) in lower.match_indices("model.md") {
                assert!(
                    lower[..i].ends_with("docs/"),
                    "{path}: bare model.md in\n{text}"
                );
            }
            for bad in ["issue ", "shared/reference", "../"] {
                assert!(!lower.contains(bad), "{path}: `{bad}` in\n{text}");
            }
        }
        // Every speed flag says it takes units.
        for (path, text) in &helps {
            for flag in ["--omega <SPEED>", "--from <SPEED>", "--to <SPEED>"] {
                if let Some(i) = text.find(flag) {
                    let after = &text[i..text.len().min(i + 300)];
                    assert!(after.contains("rpm"), "{path} {flag}: {after}");
                }
            }
        }
    }

    #[test]
    fn negative_omega_reaches_the_value_parser() {
        let e = Cli::try_parse_from(["dualrub", "solve", "--omega", "-1"]).unwrap_err();
        assert_eq!(e.kind(), clap::error::ErrorKind::ValueValidation);
        assert!(e.to_string().contains("omega"), "{e}");
    }
}
