//! The `dualrub` command-line tool (see [`dualrub::cli`]).
//!
//! Exit codes: 0 success, 1 runtime error (bad parameter file, solver
//! failure, I/O), 2 usage error (reported by clap).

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
            // Never panic, even if stderr is closed.
            let _ = writeln!(std::io::stderr(), "dualrub: error: {e}");
            ExitCode::FAILURE
        }
    }
}
