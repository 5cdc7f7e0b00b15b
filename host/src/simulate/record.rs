//! Uniformly sampled time histories of a simulation (what x/y proximity
//! probes at sample rate fs would record): `t, x_l, y_l, x_h, y_h`.
//!
//! The integrator's steps are adaptive; inside each accepted step the
//! displacements are the cubic Hermite interpolant of the end positions and
//! velocities (both are states), so a sample between steps carries an
//! interpolation error O(h⁴): with the default tolerances (h ≤ 7·10⁻⁵ s at
//! 1100 rad/s) ≈ (hω)⁴/384 relative for a tone at ω, 10⁻⁷ for the
//! fundamentals and 10⁻⁴ for the highest harmonic of Nh = 5 (6 ω1).

use dualrub_core::layout::{XH, XL, YH, YL};
use dualrub_core::RotorModel;

use super::{dopri, SimulateError, SimulateOptions, Simulator, NSTATE};

/// The probe DOFs, in column order x_l, y_l, x_h, y_h.
pub const PROBE_DOFS: [usize; 4] = [XL, YL, XH, YH];

/// A sampled time history.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Sample rate \[Hz\].
    pub fs: f64,
    /// LP speed ω1 \[rad/s\].
    pub omega1: f64,
    /// HP speed ω2 \[rad/s\].
    pub omega2: f64,
    /// Sample times \[s\] (from the start of the integration):
    /// t_n = transient + n / fs.
    pub t: Vec<f64>,
    /// Samples `[x_l, y_l, x_h, y_h]` \[m\].
    pub x: Vec<[f64; 4]>,
}

/// Integrates at `omega1` from `opts.initial` with HP phase `opts.hp_phase`
/// (one phase: the physical response), discards `opts.transient` and
/// samples `[transient, t_end]` at `fs` (t_n = transient + n/fs ≤ t_end).
pub fn record(
    model: &RotorModel,
    omega1: f64,
    opts: &SimulateOptions,
    fs: f64,
) -> Result<Recording, SimulateError> {
    if !(fs.is_finite() && fs > 0.0 && fs <= 1e7) {
        return Err(SimulateError::InvalidOption {
            name: "fs",
            value: fs,
            requirement: "must be finite and in (0, 1e7] Hz",
        });
    }
    let mut sim = Simulator::new(model, omega1, opts.hp_phase, opts)?;
    sim.advance(opts.transient)?;
    let t_start = sim.t;
    let t_end = opts.t_end_at(omega1);
    let count = ((t_end - t_start) * fs).floor() as usize + 1;
    if count > 50_000_000 {
        return Err(SimulateError::InvalidOption {
            name: "fs",
            value: fs,
            requirement: "gives more than 5e7 samples over the window",
        });
    }
    let mut rec = Recording {
        fs,
        omega1,
        omega2: model.lambda() * omega1,
        t: Vec::with_capacity(count),
        x: Vec::with_capacity(count),
    };
    let sample = |y: &[f64; NSTATE]| PROBE_DOFS.map(|d| y[d]);
    rec.t.push(t_start);
    rec.x.push(sample(&sim.y));
    let mut next = 1usize;
    // `simulate` ran (and checked divergence) before a record is taken.
    let Simulator { sys, ig, t, y, .. } = &mut sim;
    ig.integrate(sys, t, y, t_end, |s| {
        let h = s.t1 - s.t0;
        while next < count {
            let tn = t_start + next as f64 / fs;
            if tn > s.t1 {
                break;
            }
            let u = tn - s.t0;
            let v = PROBE_DOFS.map(|d| {
                let nd = dualrub_core::layout::NDOF;
                dopri::hermite(u / h, h, s.y0[d], s.y0[nd + d], s.y1[d], s.y1[nd + d])
            });
            rec.t.push(tn);
            rec.x.push(v);
            next += 1;
        }
    })
    .map_err(|error| SimulateError::Integration { omega1, error })?;
    Ok(rec)
}
