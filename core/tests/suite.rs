//! Every integration test file of `dualrub-core` as one test binary: one
//! compile and link instead of one per file, and the tests of all files
//! share the test threads instead of running file after file. Each file is
//! a module; run one with `cargo test -p dualrub-core --test suite <file>::`.
//! `fuzz_envelope` stays its own target (CI runs its ignored cases on their own).

// Each file declares `mod common;` as it did as its own crate, so the
// shared helpers are compiled once per file module.
#![allow(clippy::duplicate_mod)]

#[path = "amplitude_ridge.rs"]
mod amplitude_ridge;
#[path = "envelope.rs"]
mod envelope;
#[path = "envelope_v2.rs"]
mod envelope_v2;
#[path = "full_system.rs"]
mod full_system;
#[path = "jacobian.rs"]
mod jacobian;
#[path = "linear.rs"]
mod linear;
#[path = "measure.rs"]
mod measure;
#[path = "orders.rs"]
mod orders;
#[path = "precision.rs"]
mod precision;
#[path = "robustness.rs"]
mod robustness;
#[path = "symmetry.rs"]
mod symmetry;
