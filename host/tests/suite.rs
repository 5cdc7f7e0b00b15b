//! Every integration test file of `dualrub` as one test binary: one
//! compile and link instead of one per file, and the tests of all files
//! share the test threads instead of running file after file. Each file is
//! a module; run one with `cargo test -p dualrub --test suite <file>::`.

// Each file declares `mod common;` as it did as its own crate, so the
// shared helpers are compiled once per file module.
#![allow(clippy::duplicate_mod)]

#[path = "campbell.rs"]
mod campbell;
#[path = "campbell_cli.rs"]
mod campbell_cli;
#[path = "cli.rs"]
mod cli;
#[path = "cli_sweep.rs"]
mod cli_sweep;
#[path = "cli_units.rs"]
mod cli_units;
#[path = "envelope.rs"]
mod envelope;
#[path = "reliability.rs"]
mod reliability;
#[path = "simulate.rs"]
mod simulate;
#[path = "uq_cli.rs"]
mod uq_cli;
#[path = "uq_plots.rs"]
mod uq_plots;
