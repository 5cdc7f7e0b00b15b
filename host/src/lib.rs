//! # dualrub (host)
//!
//! Host layer of the rub-impact dual-rotor solver of Fu et al., MSSP 170
//! (2022) 108827.
//!
//! ## Layers
//!
//! * **core** — [`dualrub_core`] (re-exported as [`core`]): `no_std`,
//!   allocation-free multi-dimensional harmonic balance (MHBM): model
//!   assembly, harmonic layout, receptance, AFT rub force, condensed
//!   residual/Jacobian, Newton, `solve` at one speed. It also runs on the
//!   firmware target.
//! * **host** (this crate, `std`) — everything around one solve:
//!   * [`params_file`]: rotor parameter files (the `[rotor]` table of
//!     `host/data/rotor.toml`, embedded as
//!     [`params_file::REFERENCE_TOML`]);
//!   * [`cli`] and [`cmd`]: the `dualrub` command-line tool
//!     (`dualrub solve --omega <rad/s> [--params FILE.toml] [--json]`);
//!   * [`output`]: atomic output files and all-or-nothing output sets;
//!   * [`input`]: input files read with a size cap;
//!   * [`envelope`]: response envelopes for condition monitoring — band
//!     files for the firmware (`dualrub envelope export/check/info`), built
//!     from a sweep ± a margin or from the UQ bounds, and the host's check;
//!   * [`error`]: [`HostError`], with messages naming the offending key,
//!     path or value.
//!
//!   To come on this layer: continuation (speed sweeps, turning points),
//!   PAI (interval) and UQ studies, Campbell diagrams, time simulation —
//!   each as a library module plus a subcommand under [`cmd`].
//!
//! ```
//! let params = dualrub::params_file::parse_params(dualrub::params_file::REFERENCE_TOML)?;
//! assert_eq!(params, dualrub::core::RotorParams::REFERENCE);
//! # Ok::<(), dualrub::HostError>(())
//! ```

pub use dualrub_core as core;

pub mod campbell;
pub mod cli;
pub mod cmd;
pub mod continuation;
pub mod envelope;
pub mod error;
pub mod input;
pub mod measure;
pub mod output;
pub mod pai;
pub mod params_file;
pub mod plot;
pub mod simulate;
pub mod speed;
pub mod stability;
pub mod units;
pub mod uq;

pub use error::HostError;
pub use output::write_atomic;
pub use params_file::{load_params, parse_params};
