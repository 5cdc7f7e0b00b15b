//! Benchmarks live in this package's `[[bench]]` targets; this library holds
//! the shared problem definitions.

use dualrub_core::{RotorModel, RotorParams};

/// The periodic sub-problem of issue 15: the reference rotor without HP
/// unbalance (`e2 = 0`, so the response is periodic in ω1) and clearance
/// `delta = 2.6e-4` m, swept over 300–1500 rad/s.
pub fn periodic_model() -> RotorModel {
    let p = RotorParams {
        e2: 0.0,
        delta: 2.6e-4,
        ..RotorParams::REFERENCE
    };
    RotorModel::new(p).expect("valid periodic sub-problem parameters")
}
