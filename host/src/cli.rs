//! The command line: the clap [`Cli`] (program name, version, one
//! [`Command`] per subcommand) and the dispatch to the subcommand
//! ([`Cli::run`], [`run_argv`]). The subcommands and the options they
//! share live in the crate-private `cmd` modules; `cmd` never imports
//! this module.
//!
//! To add a subcommand: create `cmd/<name>.rs` with an `Args` struct
//! (`#[derive(clap::Args)]`, flatten `cmd::ModelArgs` if it needs a rotor)
//! and a `run(&Args, &mut dyn Write) -> Result<(), HostError>`, then add a
//! variant and one match arm to `cmd::Command`.

use std::io::Write;

use clap::Parser;

pub use crate::cmd::Command;
use crate::error::HostError;

/// dualrub: steady-state responses of the rub-impact dual rotor
/// (multi-dimensional harmonic balance).
#[derive(Debug, Parser)]
#[command(name = "dualrub", version)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

impl Cli {
    /// Runs the chosen subcommand, writing its results to `out` (stdout in
    /// the binary). Errors are returned for the caller to print.
    pub fn run(&self, out: &mut dyn Write) -> Result<(), HostError> {
        self.command.run(out)
    }
}

/// Runs the whole `dualrub` command line on `argv` (program name first)
/// in-process, writing to `out` — what the binary does, for callers without
/// clap (e.g. the firmware comparison in `tests/tests/envelope_firmware.rs`).
/// A command-line error becomes [`HostError::InvalidOption`].
pub fn run_argv(argv: &[&str], out: &mut dyn Write) -> Result<(), HostError> {
    let cli = Cli::try_parse_from(argv).map_err(|e| HostError::InvalidOption {
        option: "command line",
        message: e.to_string(),
    })?;
    cli.run(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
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
