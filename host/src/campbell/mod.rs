//! Campbell diagram of the linear dual rotor: damped natural frequencies
//! versus LP speed ω1 (HP at ω2 = λ ω1), forward and backward whirl, and the
//! critical speeds where a forward mode meets the LP (ω = ω1) or HP
//! (ω = λ ω1) unbalance excitation line.
//!
//! # Method
//!
//! * **Eigenvalues**: of the first-order system
//!   `A(ω1) = [[0, I], [−M⁻¹K̃, −M⁻¹C̃(ω1)]]` (16×16, `K̃ = K + K_int`,
//!   `C̃ = C + ω1 G1 + λ ω1 G2`), through nalgebra's real Schur form. The
//!   matrix is balanced first by a time scale `w0` (the state
//!   `[U, U̇/w0]`), so that both block rows have comparable norms. Each
//!   complex pair `s = σ ± iω_d` with `ω_d > 0` is one [`Mode`]; real
//!   (overdamped) eigenvalues are not vibration modes and are dropped.
//! * **Mode shape**: the eigenvector of `A` is `[u, s u]` with `u` the null
//!   vector of the quadratic pencil `Z(s) = s² M + s C̃ + K̃` (8×8 complex),
//!   taken as the right singular vector of the smallest singular value.
//! * **Whirl**: the physical motion at a translational DOF pair is
//!   `x = Re(X e^{st})`, `y = Re(Y e^{st})`. Over one period
//!   `⟨x ẏ − y ẋ⟩ ∝ ω_d Im(X Ȳ)`, so the orbit turns counter-clockwise (the
//!   sense of rotation of the unbalance force `(cos ωt, sin ωt)`: forward
//!   whirl) when `Im(X Ȳ) > 0`. The [whirl ratio](Mode::whirl_ratio)
//!   `Σ 2 Im(X Ȳ) / Σ (|X|² + |Y|²)` over both rotors is +1 for a circular
//!   forward orbit and −1 for a circular backward one (the model is
//!   axisymmetric, so every non-degenerate mode is ±1 up to rounding).
//! * **Tracking**: from one speed step to the next, modes are matched within
//!   their whirl class to the linear extrapolation of each track's
//!   eigenvalue (greedy nearest neighbour). At ω1 = 0 every forward mode
//!   coincides with a backward one: the pair is degenerate, its null space
//!   two-dimensional, and [`modes`] splits it into a pure forward and a pure
//!   backward direction; those points are attached to the tracks found at
//!   the first positive speed.
//! * **Critical speeds**: sign changes of `ω_d(ω1) − r ω1` (r = 1 for the
//!   LP-excited, r = λ for the HP-excited line) along every forward track,
//!   refined by the core's Illinois solver ([`dualrub_core::root::illinois`]),
//!   re-solving the eigenproblem at every trial speed and following the mode
//!   nearest to the track's interpolated eigenvalue.
//!
//! ```
//! use dualrub::campbell::{campbell, CampbellOptions};
//! let model = dualrub::core::RotorModel::reference();
//! let diagram = campbell(&model, &CampbellOptions::up_to(1500.0))?;
//! let hp = &diagram.critical_hp[0];
//! let lp = &diagram.critical_lp[0];
//! assert!((hp.omega1 - 886.0).abs() < 2.0 && (lp.omega1 - 1065.0).abs() < 2.0);
//! # Ok::<(), dualrub::HostError>(())
//! ```

mod critical;
mod figure;
mod modes;
mod tracking;

pub use figure::{modes_not_shown, plot, plot_in, PlotUnits, SHOWN_MODES_FACTOR};
pub use modes::{modes, pencil, state_matrix};
pub use tracking::campbell;

use nalgebra::{Complex, SMatrix};
use serde::Serialize;

use crate::error::HostError;

/// Complex double.
pub type C64 = Complex<f64>;
/// The 16×16 first-order state matrix.
pub type Mat16 = SMatrix<f64, 16, 16>;
/// A complex 8×8 matrix (dynamic stiffness, pencil).
pub type CMat8 = SMatrix<C64, 8, 8>;
/// A complex 8-vector (mode shape).
pub type CVec8 = SMatrix<C64, 8, 1>;

/// Whirl direction of a mode relative to the (counter-clockwise) rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Whirl {
    /// The orbit turns with the rotation (whirl ratio > 0).
    Forward,
    /// The orbit turns against the rotation (whirl ratio < 0).
    Backward,
}

impl Whirl {
    /// The class of a whirl ratio (≥ 0 counts as forward).
    pub fn of_ratio(ratio: f64) -> Self {
        if ratio >= 0.0 {
            Whirl::Forward
        } else {
            Whirl::Backward
        }
    }

    /// `"forward"` or `"backward"`.
    pub fn name(self) -> &'static str {
        match self {
            Whirl::Forward => "forward",
            Whirl::Backward => "backward",
        }
    }
}

/// One damped mode at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// The eigenvalue `s = σ + i ω_d` (upper half plane) [rad/s].
    pub eigenvalue: C64,
    /// The mode shape `u` (8 DOFs, unit 2-norm) with `Z(s) u ≈ 0`.
    pub shape: CVec8,
    /// `Σ 2 Im(X Ȳ) / Σ (|X|² + |Y|²)` over the translational DOF pairs of
    /// both rotors: +1 circular forward, −1 circular backward.
    pub whirl_ratio: f64,
    /// The same measure from the tilt pairs `(θy, −θx)` (which pair with
    /// `(x, y)` in the bearing matrices); a consistency check.
    pub tilt_whirl_ratio: f64,
}

impl Mode {
    /// Damped natural frequency ω_d = Im s [rad/s].
    pub fn frequency(&self) -> f64 {
        self.eigenvalue.im
    }

    /// Damping ratio ζ = −Re s / |s|.
    pub fn damping_ratio(&self) -> f64 {
        -self.eigenvalue.re / self.eigenvalue.norm()
    }

    /// Forward or backward (from [`Mode::whirl_ratio`]).
    pub fn whirl(&self) -> Whirl {
        Whirl::of_ratio(self.whirl_ratio)
    }
}

/// Which unbalance excites a critical speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Excitation {
    /// LP unbalance, ω = ω1.
    Lp,
    /// HP unbalance, ω = ω2 = λ ω1.
    Hp,
}

impl Excitation {
    /// The excitation frequency per unit ω1: 1 (LP) or λ (HP).
    pub fn ratio(self, lambda: f64) -> f64 {
        match self {
            Excitation::Lp => 1.0,
            Excitation::Hp => lambda,
        }
    }
}

/// Options of [`campbell`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CampbellOptions {
    /// Upper end of the ω1 range [rad/s] (the range starts at 0).
    pub omega_max: f64,
    /// Number of speed steps of the scan (≥ 20); critical speeds are
    /// refined to `tolerance` regardless, the step only has to resolve the
    /// tracks.
    pub steps: usize,
    /// Relative tolerance of the critical speeds.
    pub tolerance: f64,
}

impl CampbellOptions {
    /// Defaults for the range `[0, omega_max]`: a step of about 2.5 rad/s
    /// (at least 200, at most 20000 steps), tolerance 1e-10.
    pub fn up_to(omega_max: f64) -> Self {
        let steps = if omega_max.is_finite() {
            ((omega_max / 2.5).ceil() as usize).clamp(200, 20_000)
        } else {
            200
        };
        CampbellOptions {
            omega_max,
            steps,
            tolerance: 1e-10,
        }
    }

    /// Checks the options (a finite positive range, ≥ 20 steps, a tolerance
    /// in (0, 1e-3]).
    pub fn validate(&self) -> Result<(), HostError> {
        if !(self.omega_max.is_finite() && self.omega_max > 0.0) {
            return Err(HostError::InvalidOption {
                option: "--to",
                message: format!(
                    "the upper LP speed must be finite and > 0 rad/s, got {}",
                    self.omega_max
                ),
            });
        }
        if !(20..=1_000_000).contains(&self.steps) {
            return Err(HostError::InvalidOption {
                option: "steps",
                message: format!("must be in 20..=1000000, got {}", self.steps),
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance <= 1e-3) {
            return Err(HostError::InvalidOption {
                option: "tolerance",
                message: format!("must be in (0, 1e-3], got {}", self.tolerance),
            });
        }
        Ok(())
    }
}

/// One point of a mode track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackPoint {
    /// LP speed [rad/s].
    pub omega1: f64,
    /// Damped natural frequency [rad/s].
    pub frequency: f64,
    /// Real part of the eigenvalue [1/s] (negative: decaying).
    pub decay_rate: f64,
    /// Whirl ratio (+1 forward, −1 backward; see [`Mode::whirl_ratio`]).
    pub whirl_ratio: f64,
}

impl TrackPoint {
    fn eigenvalue(&self) -> C64 {
        C64::new(self.decay_rate, self.frequency)
    }
}

/// One mode followed over the speed range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Track {
    /// Track number (forward tracks first, each class in ascending order of
    /// frequency at the first positive speed).
    pub id: usize,
    /// Whirl class (from the first positive speed on).
    pub whirl: Whirl,
    /// `F1, F2, …` (forward) or `B1, B2, …` (backward), numbered within
    /// the class in the order of [`Track::id`].
    pub label: String,
    /// The points, in ascending ω1.
    pub points: Vec<TrackPoint>,
}

/// A critical speed: a forward mode meets an excitation line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CriticalSpeed {
    /// LP speed ω1 [rad/s].
    pub omega1: f64,
    /// HP speed λ ω1 [rad/s].
    pub omega2: f64,
    /// The mode's damped natural frequency there (= r ω1) [rad/s].
    pub frequency: f64,
    /// The exciting unbalance.
    pub excitation: Excitation,
    /// The [`Track::id`] of the mode.
    pub track: usize,
    /// The mode's damping ratio there.
    pub damping_ratio: f64,
    /// The mode's whirl ratio there.
    pub whirl_ratio: f64,
}

/// The Campbell diagram over `[0, omega_max]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Campbell {
    /// Speed ratio λ = ω2/ω1.
    pub lambda: f64,
    /// Upper end of the ω1 range [rad/s].
    pub omega_max: f64,
    /// Every mode track.
    pub tracks: Vec<Track>,
    /// Forward-whirl critical speeds on ω = ω1, ascending.
    pub critical_lp: Vec<CriticalSpeed>,
    /// Forward-whirl critical speeds on ω = λ ω1, ascending.
    pub critical_hp: Vec<CriticalSpeed>,
}

#[cfg(test)]
mod tests;
