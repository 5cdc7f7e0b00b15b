//! # dualrub (host)
//!
//! Host layer on top of [`dualrub_core`]: parameter files and the `dualrub`
//! command-line tool.

pub use dualrub_core as core;
