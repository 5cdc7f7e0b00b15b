//! Every integration test file of `dualrub-tests` as one test binary:
//! one compile and link instead of one per file (the cold CI build linked
//! 19 binaries here), and the tests of all files share the test threads
//! instead of running file after file. Each file is a module; run one with
//! `cargo test -p dualrub-tests --test suite <file>::`.
//! `envelope_firmware` stays its own target (CI runs it on its own, with the
//! firmware's output).

// Each file declares `mod common;` as it did as its own crate, so the
// shared helpers are compiled once per file module.
#![allow(clippy::duplicate_mod)]

#[path = "campbell_params.rs"]
mod campbell_params;
#[path = "envelope_clearance.rs"]
mod envelope_clearance;
#[path = "envelope_spectrum.rs"]
mod envelope_spectrum;
#[path = "host_solve.rs"]
mod host_solve;
#[path = "ism.rs"]
mod ism;
#[path = "measure_agreement.rs"]
mod measure_agreement;
#[path = "measure_cli.rs"]
mod measure_cli;
#[path = "pai.rs"]
mod pai;
#[path = "params_file.rs"]
mod params_file;
#[path = "runup_check.rs"]
mod runup_check;
#[path = "simulate_validation.rs"]
mod simulate_validation;
#[path = "solve_fallback.rs"]
mod solve_fallback;
#[path = "stability.rs"]
mod stability;
#[path = "sweep.rs"]
mod sweep;
#[path = "sweep_features.rs"]
mod sweep_features;
#[path = "uq.rs"]
mod uq;
#[path = "uq_accuracy.rs"]
mod uq_accuracy;
#[path = "uq_diagnose.rs"]
mod uq_diagnose;
#[path = "uq_sample_routes.rs"]
mod uq_sample_routes;
#[path = "uq_stability.rs"]
mod uq_stability;
#[path = "uq_topology.rs"]
mod uq_topology;
