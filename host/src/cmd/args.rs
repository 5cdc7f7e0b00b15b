//! Pieces shared by the subcommands: the rotor options ([`ModelArgs`])
//! and, for unit tests, a parser and a runner of a whole command line.

use dualrub_core::RotorModel;

use crate::error::HostError;
use crate::params_file;
use crate::units::parse_finite;

/// Options shared by every subcommand that needs a rotor.
// The field docs are clap help text (plain `[rotor]`), not rustdoc links.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Debug, Clone, clap::Args)]
pub struct ModelArgs {
    /// Rotor parameter file: TOML with every parameter in a [rotor] table,
    /// SI units (m, kg, N/m), keys as in host/data/rotor.toml (docs/model.md
    /// explains them); default: the built-in reference rotor.
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<std::path::PathBuf>,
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

/// Test helper: the subcommand of a whole command line `argv` (program
/// name first), parsed as the binary does.
#[cfg(test)]
pub(crate) fn parse_cli(argv: &[&str]) -> Result<super::Command, clap::Error> {
    use clap::Parser;
    #[derive(Parser)]
    #[command(name = "dualrub")]
    struct TestCli {
        #[command(subcommand)]
        command: super::Command,
    }
    TestCli::try_parse_from(argv).map(|c| c.command)
}

/// Test helper: parses `argv` and runs the command into a buffer.
#[cfg(test)]
pub(crate) fn run_cli(argv: &[&str]) -> (Result<(), HostError>, String) {
    let command = parse_cli(argv).expect("valid command line");
    let mut out = Vec::new();
    let r = command.run(&mut out);
    (r, String::from_utf8(out).expect("UTF-8 output"))
}

/// A finite value > 0 (clap value parser of `envelope` and
/// `envelope probe-record` options).
pub(super) fn parse_positive(s: &str) -> Result<f64, String> {
    let v = parse_finite(s)?;
    if v <= 0.0 {
        return Err(format!("must be > 0, got `{s}`"));
    }
    Ok(v)
}
