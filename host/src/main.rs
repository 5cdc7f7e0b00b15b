//! The `dualrub` command-line tool (see [`dualrub::cli`]).
//!
//! Exit codes: 0 success, 1 runtime error (bad parameter file, solver
//! failure, I/O, divergence), 2 usage error (clap's, and every bad option
//! value: [`dualrub::HostError::exit_code`]), 141 when stdout is a closed
//! pipe (quietly). `envelope check --fail-on` adds 3 (see the README).

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use dualrub::cli::Cli;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = cli.run(&mut out);
    let flushed = out.flush();
    match result.and(flushed.map_err(dualrub::HostError::Output)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let code = e.exit_code();
            // A reader that stopped reading is not an error to report.
            if code != dualrub::error::EXIT_BROKEN_PIPE {
                // Never panic, even if stderr is closed.
                let _ = writeln!(std::io::stderr(), "dualrub: error: {e}");
            }
            ExitCode::from(code)
        }
    }
}
