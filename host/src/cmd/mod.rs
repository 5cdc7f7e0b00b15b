//! One module per subcommand of the `dualrub` CLI (see [`crate::cli`]).
//! Each has an `Args` struct (clap derive) and a `run` function that writes
//! its results to a `&mut dyn Write`.

pub mod campbell;
pub mod cases;
pub mod envelope;
pub mod ism;
pub mod measure;
pub mod runup;
pub mod simulate;
pub mod solve;
pub mod sweep;
pub mod sweep_plot;
pub mod uq;
pub mod waveform_plot;
