//! One module per subcommand of the `dualrub` CLI (parsed by `cli::Cli`),
//! and the pieces they share ([`ModelArgs`], [`parse_omega`]). Each has an `Args` struct (clap derive) and a `run`
//! function that writes its results to a `&mut dyn Write`.
//!
//! Imports run one way: `cli` → `cmd` → the library modules; nothing
//! under `cmd` imports `cli`.

use std::io::Write;

use clap::Subcommand;

use crate::error::HostError;

mod args;
pub(crate) mod campbell;
pub(crate) mod cases;
pub(crate) mod envelope;
pub(crate) mod ism;
pub(crate) mod measure;
pub(crate) mod probe_record;
pub(crate) mod runup;
pub(crate) mod simulate;
pub(crate) mod solve;
pub(crate) mod sweep;
pub(crate) mod uq;
pub(crate) mod waveform_plot;

pub use crate::units::parse_omega;
pub use args::ModelArgs;
#[cfg(test)]
pub(crate) use args::{parse_cli, run_cli};

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve the steady state at one LP speed, starting from the linear solution.
    Solve(solve::Args),
    /// Sweep the LP speed by arc-length continuation; write CSV, JSON and plots.
    Sweep(sweep::Args),
    /// Campbell diagram: damped natural frequencies vs LP speed, forward and
    /// backward whirl, forward-whirl critical speeds (LP- and HP-excited).
    Campbell(campbell::Args),
    /// Time-integrate the full 8-DOF equation of motion at one LP speed
    /// (adaptive Dormand-Prince 5(4)) and report the steady-state amplitudes.
    Simulate(simulate::Args),
    /// Response envelopes for condition monitoring: export a band file
    /// (from a deterministic sweep ± a margin, or a UQ case), check a
    /// measured (speed, amplitude) against it, list its contents.
    Envelope(envelope::Args),
    /// Interval bounds of the response curves (Chebyshev collocation
    /// surrogate with polar angle interpolation) for a case or given
    /// uncertain parameters; bounds.csv, uq.json, plots.
    Uq(uq::Args),
    /// Interval scanning method (tensor grid of sweeps, resumable) against
    /// the surrogate bounds: the error ratio eta; ism.json, plots.
    Ism(ism::Args),
    /// All nine cases of the paper: one report page with every case's band.
    Cases(cases::Args),
    /// Measure a recorded probe signal (x/y of both rotors): orbit maxima,
    /// every harmonic k1 omega1 + k2 omega2 of the set, rub indicator.
    Measure(measure::Args),
}

impl Command {
    /// Runs the chosen subcommand, writing its results to `out` (stdout in
    /// the binary). Errors are returned for the caller to print.
    pub fn run(&self, out: &mut dyn Write) -> Result<(), HostError> {
        match self {
            Command::Solve(args) => solve::run(args, out),
            Command::Sweep(args) => sweep::run(args, out),
            Command::Campbell(args) => campbell::run(args, out),
            Command::Simulate(args) => simulate::run(args, out),
            Command::Envelope(args) => envelope::run(args, out),
            Command::Uq(args) => uq::run(args, out),
            Command::Ism(args) => ism::run(args, out),
            Command::Cases(args) => cases::run(args, out),
            Command::Measure(args) => measure::run(args, out),
        }
    }
}
