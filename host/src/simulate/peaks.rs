//! Radial maxima of the rotors over a measurement window, from the
//! accepted integration steps.

use dualrub_core::layout::{NDOF, XH, XL, YH, YL};

use super::dopri::{self, Step};
use super::NSTATE;

/// Radial maxima of the LP and HP rotors over a measurement window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Amplitudes {
    /// max √(x_l² + y_l²) \[m\].
    pub r_l: f64,
    /// max √(x_h² + y_h²) \[m\].
    pub r_h: f64,
}

/// Tracks max r² of both rotors from accepted steps (Hermite interpolation
/// inside a step where d(r²)/dt changes sign from + to −).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PeakTracker {
    pub(super) r2: [f64; 2],
}

pub(super) const ROTORS: [[usize; 2]; 2] = [[XL, YL], [XH, YH]];

impl PeakTracker {
    pub(super) fn observe(&mut self, s: &Step<'_, NSTATE>) {
        let h = s.t1 - s.t0;
        for (r, &[ix, iy]) in ROTORS.iter().enumerate() {
            let (x0, y0, vx0, vy0) = (s.y0[ix], s.y0[iy], s.y0[NDOF + ix], s.y0[NDOF + iy]);
            let (x1, y1, vx1, vy1) = (s.y1[ix], s.y1[iy], s.y1[NDOF + ix], s.y1[NDOF + iy]);
            let mut best = (x0 * x0 + y0 * y0).max(x1 * x1 + y1 * y1);
            let d0 = x0 * vx0 + y0 * vy0;
            let d1 = x1 * vx1 + y1 * vy1;
            if d0 > 0.0 && d1 < 0.0 {
                let r2 = |t: f64| {
                    let x = dopri::hermite(t, h, x0, vx0, x1, vx1);
                    let y = dopri::hermite(t, h, y0, vy0, y1, vy1);
                    x * x + y * y
                };
                best = best.max(dualrub_core::root::golden_max(r2, 0.0, 1.0, 40).f);
            }
            self.r2[r] = self.r2[r].max(best);
        }
    }

    pub(super) fn amplitudes(&self) -> Amplitudes {
        Amplitudes {
            r_l: self.r2[0].sqrt(),
            r_h: self.r2[1].sqrt(),
        }
    }
}
