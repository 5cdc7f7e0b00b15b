//! # dualrub (host)
//!
//! Host layer of the rub-impact dual-rotor solver of Fu et al., MSSP 170
//! (2022) 108827: everything around one harmonic-balance solve.
//!
//! ## Layers
//!
//! Each layer imports only from the layers above it in this list (never
//! from one below), and there is no import cycle:
//!
//! 1. **core** — [`dualrub_core`] (re-exported as [`core`]): `no_std`,
//!    allocation-free multi-dimensional harmonic balance (MHBM): params →
//!    layout → receptance/AFT → residual → Newton → `solve` at one speed,
//!    the firmware's envelope check and the probe measurement. It also
//!    runs on the Cortex-M7 firmware.
//! 2. **foundation** — [`error`] ([`HostError`], messages naming the key,
//!    path or value), [`input`] (files read with a size cap),
//!    [`params_file`] (rotor parameter files, [`params_file::REFERENCE_TOML`]),
//!    [`units`] (rad/s, rpm, Hz; µm), [`speed`] (the LP speed-range
//!    check; [`speed_cells`], speed cells of the rub indicator), [`output`] (atomic files and
//!    all-or-nothing output sets) and the [`plot`] toolkit (SVG/PNG line
//!    plots).
//! 3. **numerics** — [`continuation`] (speed sweeps: linear march,
//!    grazing, arc-length, folds), [`stability`] (Hill's method, located
//!    stability changes), [`campbell`] (damped natural frequencies,
//!    critical speeds), [`simulate`] (time integration), [`measure`]
//!    (recorded probe signals), [`solve`] (one steady state and its JSON
//!    record).
//! 4. **PAI** — [`pai`]: polar angle interpolation of response curves
//!    (Eq. 27–31).
//! 5. **UQ** — [`uq`]: interval bounds by a Chebyshev collocation
//!    surrogate, and the interval scanning method.
//! 6. **envelope** — [`envelope`]: band files for condition monitoring,
//!    from a sweep ± a margin or from the UQ bounds.
//! 7. **results** — [`sweep`] (a sweep's stability, `sweep.csv`,
//!    `sweep.json` and figure) and [`campbell_doc`] (the Campbell JSON).
//! 8. **command line** — the crate-private `cmd` modules (one per
//!    subcommand), dispatched by [`cli`]; `src/main.rs` is the `dualrub`
//!    binary (`dualrub solve --omega <rad/s> [--params FILE.toml] [--json]`).
//!
//! ```
//! let params = dualrub::params_file::parse_params(dualrub::params_file::REFERENCE_TOML)?;
//! assert_eq!(params, dualrub::core::RotorParams::REFERENCE);
//! # Ok::<(), dualrub::HostError>(())
//! ```

pub use dualrub_core as core;

pub mod campbell;
pub mod campbell_doc;
pub mod cli;
pub(crate) mod cmd;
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
pub mod solve;
pub mod speed;
pub mod speed_cells;
pub mod stability;
pub mod sweep;
pub mod units;
pub mod uq;

/// The `dualrub uq`/`ism` argument structs the Python package builds
/// (`python/src`), so that it parses case, `--uncertain` and order
/// exactly as the CLI does; the orchestration itself is in [`uq::run`].
#[doc(hidden)]
pub mod uq_cli {
    pub use crate::cmd::uq::UqArgs;
    pub use crate::cmd::ModelArgs;
}

pub use error::HostError;
pub use output::write_atomic;
pub use params_file::{load_params, parse_params};
