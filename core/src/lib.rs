//! # dualrub-core
//!
//! `no_std`, allocation-free multi-dimensional harmonic balance (MHBM) for
//! the 8-DOF rub-impact dual rotor of Fu et al., *Nonlinear responses of a
//! dual-rotor system with rub-impact fault subject to interval uncertain
//! parameters*, MSSP 170 (2022) 108827.
//!
//! ## Layers and the direction of imports
//!
//! Every module imports only from modules in a row above it in this table
//! (lower layer number); there is no import cycle. `lib.rs` only declares
//! the modules and re-exports.
//!
//! | Layer | Modules | Imports from (`crate::…`) |
//! |---|---|---|
//! | 0. Foundations | [`speed`] ([`OMEGA_MAX`], [`check_omega`](speed::check_omega)), [`scalar`] ([`Scalar`](scalar::Scalar), `Zeroed`, complex helpers), [`crc`] (CRC-32), [`root`] (Illinois bracketed root) | nothing |
//! | 1. Errors | [`error`] ([`Error`], [`Field`], [`Requirement`]) | `speed` |
//! | 2. Parameters, rub law | [`params`] ([`RotorParams`], validated field by field), [`rub`] (rub force, Eq. 1–2) | `error`; `scalar` |
//! | 3. Harmonic layout | [`layout`]: the harmonic set \|k1\|+\|k2\| ≤ Nh, k1 + λk2 > 0, fixed at compile time by [`Order<NH>`](layout::Order), and *all* index arithmetic of the coefficient vectors | `scalar` |
//! | 4. Model | [`model`] ([`RotorModel::new`]: M, C, K, K_int, G1, G2, gravity, unbalance as static 8×8 matrices) | `error`, `params`, `layout`, `rub` |
//! | 5. Receptance, AFT, amplitude | [`receptance`] (the linear part per harmonic at one speed), [`dft`] (row transforms: exact f64 sparse DFT or f32 microfft), [`aft`] (rub force and Jacobian kernel on the N × N hyper-time torus), [`amplitude`] (r_l, r_h, Eq. 26), [`lu`] (in-place LU) | layers 0–4 (`aft` → `dft`, `rub`, `model`; `receptance` → `speed`, `model`) |
//! | 6. Newton | [`newton`] on caller storage | `error`, `lu`, `scalar` |
//! | 7. Residual / Jacobian | [`residual`]: the condensed 2·NX system (122 unknowns for Nh = 5) and the full 8·NX system (488) for checks | `aft`, `dft`, `receptance`, `newton`, `model`, `layout` |
//! | 8. Solve | [`solve()`](solve::solve) with a caller-owned [`Workspace`]: the layer a user calls | layers 0–7 |
//! | 8. Envelope | [`envelope`]: on-device rub checks against host-computed bands (`id`, `polar`, `sector`, `band`, `check`, `locate`, `condition`, `clearance`, [`format`](envelope::format)) | `crc`, `scalar` |
//! | 8. Measure | [`measure`]: the device side, from sampled probe signals to orbit maxima, the coefficients of every harmonic of the set and the rub indicator (streaming) | `layout`, `scalar`, `crc` |
//!
//! In short: params → layout → receptance/AFT → residual → Newton → solve,
//! with envelope and measure beside solve. (`newton` is generic over a
//! [`NewtonSystem`](newton::NewtonSystem) and does not import `residual`;
//! `residual` implements that trait, so the arrow runs residual → newton.)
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
