//! # dualrub-core
//!
//! `no_std`, allocation-free multi-dimensional harmonic balance (MHBM) for
//! the 8-DOF rub-impact dual rotor of Fu et al., *Nonlinear responses of a
//! dual-rotor system with rub-impact fault subject to interval uncertain
//! parameters*, MSSP 170 (2022) 108827.
//!
//! ## Layers (bottom to top)
//!
//! 1. **Model assembly** — [`params`] ([`RotorParams`], validated field by
//!    field) and [`model`] ([`RotorModel::new`]: M, C, K, K_int, G1, G2,
//!    gravity, unbalance as static 8×8 matrices).
//! 2. **Harmonic layout** — [`layout`]: the harmonic set |k1|+|k2| ≤ Nh,
//!    k1 + λk2 > 0, fixed at compile time by [`Order<NH>`](layout::Order), and
//!    *all* index arithmetic of the coefficient vectors.
//! 3. **Receptance** — [`receptance`]: the linear part per harmonic at one
//!    speed (dynamic stiffness, receptance at the rub DOFs, forced response).
//! 4. **AFT** — [`dft`] (row transforms: exact f64 sparse DFT, or f32
//!    microfft) and [`aft`] (rub force and its Jacobian kernel on the N × N
//!    hyper-time torus, streamed row by row).
//! 5. **Residual / Jacobian** — [`residual`]: the condensed 2·NX system
//!    (122 unknowns for Nh = 5) and the full 8·NX system (488) for checks.
//! 6. **Newton** — [`newton`] on caller storage with an in-place [`lu`].
//! 7. **Solve** — [`solve()`](solve::solve) with a caller-owned
//!    [`Workspace`]: this is the layer a user calls. [`amplitude`] gives
//!    r_l, r_h (Eq. 26).
//! 8. **Measure** — [`measure`]: the device side, from sampled probe signals
//!    to orbit maxima, the coefficients of every harmonic of the set and the
//!    rub indicator (streaming, one sample at a time).
//!
//! ```
//! use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, Workspace64};
//! let model = RotorModel::reference();
//! let mut ws = Workspace64::new();
//! let opts = NewtonOptions::default_for::<f64>();
//! let sol = solve(&model, &mut ws, 1100.0, Guess::Linear, &opts).unwrap();
//! assert!(sol.r_h > model.params().delta); // rubbing at 1100 rad/s
//! ```
//!
//! Nothing here allocates or panics on bad input: fallible operations
//! return [`Error`], a small `Copy` enum. The `std` feature only adds
//! `std::error::Error` for host use.

#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod aft;
pub mod amplitude;
pub mod crc;
pub mod dft;
pub mod envelope;
pub mod error;
pub mod layout;
pub mod lu;
pub mod measure;
pub mod model;
pub mod newton;
pub mod params;
pub mod receptance;
pub mod residual;
pub mod root;
pub mod rub;
pub mod scalar;
pub mod solve;
pub mod speed;

pub use error::{Error, Field, Requirement};
pub use layout::{Dims, Nh5, Order};
pub use model::RotorModel;
pub use newton::{NewtonOptions, NewtonReport};
pub use params::RotorParams;
pub use solve::{solve, Guess, Route, Solution, Workspace, Workspace32, Workspace64};
pub use speed::OMEGA_MAX;
