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
//!   refined by the Illinois (regula falsi) method, re-solving the
//!   eigenproblem at every trial speed and following the mode nearest to
//!   the track's interpolated eigenvalue.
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

use dualrub_core::model::Mat8;
use dualrub_core::RotorModel;
use nalgebra::{Complex, SMatrix};
use serde::Serialize;

use crate::error::HostError;
use crate::plot::{Annotation, Color, LinePlot, Series};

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

/// The time scale `w0` [rad/s] that balances the state matrix:
/// `sqrt(max_i K̃_ii / M_ii)`.
fn time_scale(model: &RotorModel) -> f64 {
    let k = model.k_total();
    (0..8)
        .map(|i| k[(i, i)] / model.m[(i, i)])
        .fold(0.0_f64, f64::max)
        .sqrt()
        .max(1.0)
}

/// The first-order state matrix `A(ω1) = [[0, I], [−M⁻¹K̃, −M⁻¹C̃(ω1)]]`
/// (unscaled: its eigenvalues are the `s` of `M Ü + C̃ U̇ + K̃ U = 0`).
pub fn state_matrix(model: &RotorModel, omega1: f64) -> Mat16 {
    scaled_state_matrix(model, omega1, 1.0)
}

/// `A / w0` in the state `[U, U̇ / w0]`: eigenvalues `s / w0`.
fn scaled_state_matrix(model: &RotorModel, omega1: f64, w0: f64) -> Mat16 {
    let k = model.k_total();
    let c = model.c_total(omega1);
    let mut a = Mat16::zeros();
    for i in 0..8 {
        a[(i, 8 + i)] = 1.0;
        let inv_m = 1.0 / model.m[(i, i)];
        for j in 0..8 {
            a[(8 + i, j)] = -inv_m * k[(i, j)] / (w0 * w0);
            a[(8 + i, 8 + j)] = -inv_m * c[(i, j)] / w0;
        }
    }
    a
}

/// The quadratic pencil `Z(s) = s² M + s C̃(ω1) + K̃` (the dynamic stiffness
/// at `s = iω` is `K̃ − ω² M + iω C̃`).
pub fn pencil(model: &RotorModel, omega1: f64, s: C64) -> CMat8 {
    let k = model.k_total();
    let c = model.c_total(omega1);
    let m: &Mat8 = &model.m;
    CMat8::from_fn(|i, j| C64::from(m[(i, j)]) * s * s + C64::from(c[(i, j)]) * s + k[(i, j)])
}

/// The right singular vectors of `z` for its `n` smallest singular values
/// (unit 2-norm, smallest first).
fn null_vectors(z: CMat8, n: usize) -> Vec<CVec8> {
    let svd = z.svd(false, true);
    let v_t = svd.v_t.expect("v_t was requested");
    let mut order: Vec<usize> = (0..8).collect();
    order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
    order
        .iter()
        .take(n)
        .map(|&i| {
            // Row i of Vᴴ is vᴴ.
            let mut u = CVec8::from_fn(|j, _| v_t[(i, j)].conj());
            let norm = u.norm();
            if norm > 0.0 {
                u /= C64::from(norm);
            }
            u
        })
        .collect()
}

/// Splits a two-dimensional null space (a degenerate forward/backward pair,
/// as at ω1 = 0) into its pure-whirl directions: the extreme values of the
/// whirl ratio over span(q), i.e. the generalised eigenvectors of the
/// Hermitian forms `Σ 2 Im(X Ȳ)` and `Σ |X|² + |Y|²` restricted to the span.
/// Returns (forward, backward), or `None` when the span does not move the
/// chosen DOF pairs.
fn split_pair(q: &[CVec8], pairs: &[(usize, usize, f64)]) -> Option<(CVec8, CVec8)> {
    use nalgebra::Matrix2;
    // h(u, v) = Σ i (ū_x v_y − ū_y v_x) (so h(u, u) = Σ 2 Im(X Ȳ)), d = Σ ū v.
    let form = |u: &CVec8, v: &CVec8| -> (C64, C64) {
        let (mut h, mut d) = (C64::from(0.0), C64::from(0.0));
        for &(a, b, sign) in pairs {
            let (ux, uy) = (u[a], u[b] * sign);
            let (vx, vy) = (v[a], v[b] * sign);
            h += C64::i() * (ux.conj() * vy - uy.conj() * vx);
            d += ux.conj() * vx + uy.conj() * vy;
        }
        (h, d)
    };
    let mut hm = Matrix2::<C64>::zeros();
    let mut dm = Matrix2::<C64>::zeros();
    for i in 0..2 {
        for j in 0..2 {
            let (h, d) = form(&q[i], &q[j]);
            hm[(i, j)] = h;
            dm[(i, j)] = d;
        }
    }
    let trace = dm[(0, 0)].re + dm[(1, 1)].re;
    if trace.is_nan() || trace <= 1e-12 {
        return None;
    }
    let l = dm.cholesky()?.unpack();
    let l_inv = l.try_inverse()?;
    let c = l_inv * hm * l_inv.adjoint();
    let c = (c + c.adjoint()) * C64::from(0.5);
    let eig = c.symmetric_eigen();
    let (imax, imin) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    let back = l_inv.adjoint() * eig.eigenvectors;
    let vec_of = |k: usize| {
        let mut u = q[0] * back[(0, k)] + q[1] * back[(1, k)];
        let n = u.norm();
        u /= C64::from(n);
        u
    };
    Some((vec_of(imax), vec_of(imin)))
}

/// `Σ 2 Im(a b̄) / Σ (|a|² + |b|²)` over the given DOF pairs (0 when the
/// pairs do not move).
fn whirl_measure(u: &CVec8, pairs: &[(usize, usize, f64)]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for &(a, b, sign) in pairs {
        let (x, y) = (u[a], u[b] * sign);
        num += 2.0 * (x * y.conj()).im;
        den += x.norm_sqr() + y.norm_sqr();
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// Relative distance below which two eigenvalues form a degenerate
/// forward/backward pair (exactly degenerate at ω1 = 0; at ω1 = 1 rad/s the
/// reference rotor's pairs are already 2.5e-5 apart).
const DEGENERATE: f64 = 1e-6;

/// Translational pairs (x, y) of the LP and HP rotors.
const TRANSLATION_PAIRS: [(usize, usize, f64); 2] = [(0, 1, 1.0), (4, 5, 1.0)];
/// Tilt pairs (θy, −θx) of the LP and HP rotors.
const TILT_PAIRS: [(usize, usize, f64); 2] = [(3, 2, -1.0), (7, 6, -1.0)];

/// The damped modes at LP speed `omega1` (rad/s), sorted by frequency:
/// one per complex-conjugate eigenvalue pair of [`state_matrix`].
///
/// A degenerate pair (equal eigenvalues, as every forward/backward pair at
/// ω1 = 0) has a two-dimensional null space; it is split into its pure
/// forward and pure backward directions (the extremes of the whirl ratio
/// over the null space), one per eigenvalue.
///
/// Errors: a non-finite speed, or an eigenproblem that yields non-finite
/// values.
pub fn modes(model: &RotorModel, omega1: f64) -> Result<Vec<Mode>, HostError> {
    if !omega1.is_finite() {
        return Err(HostError::InvalidOption {
            option: "omega1",
            message: format!("must be finite, got {omega1}"),
        });
    }
    let w0 = time_scale(model);
    let eig = scaled_state_matrix(model, omega1, w0).complex_eigenvalues();
    let mut eigs: Vec<C64> = Vec::with_capacity(8);
    for mu in eig.iter() {
        let s = mu * w0;
        if !(s.re.is_finite() && s.im.is_finite()) {
            return Err(HostError::Eigen {
                omega1,
                message: format!("non-finite eigenvalue {s}"),
            });
        }
        // Upper half plane only; real (overdamped) eigenvalues are dropped.
        // Rounding can split a double real eigenvalue (a forward/backward
        // pair at rest) into ±i·sqrt(eps)|s| ≈ 1.5e-8 |s|: below 1e-7 |s|
        // an eigenvalue counts as real.
        if s.im > 1e-7 * s.norm() {
            eigs.push(s);
        }
    }
    eigs.sort_by(|a, b| a.im.total_cmp(&b.im).then(a.re.total_cmp(&b.re)));
    let make = |s: C64, shape: CVec8| Mode {
        eigenvalue: s,
        shape,
        whirl_ratio: whirl_measure(&shape, &TRANSLATION_PAIRS),
        tilt_whirl_ratio: whirl_measure(&shape, &TILT_PAIRS),
    };
    let mut out = Vec::with_capacity(eigs.len());
    let mut i = 0;
    while i < eigs.len() {
        let s = eigs[i];
        let pair = i + 1 < eigs.len()
            && (eigs[i + 1] - s).norm() <= DEGENERATE * s.norm()
            && (i + 2 >= eigs.len() || (eigs[i + 2] - s).norm() > DEGENERATE * s.norm());
        if pair {
            let s2 = eigs[i + 1];
            let q = null_vectors(pencil(model, omega1, (s + s2) * 0.5), 2);
            let split = split_pair(&q, &TRANSLATION_PAIRS).or_else(|| split_pair(&q, &TILT_PAIRS));
            if let Some((fwd, bwd)) = split {
                // Give each eigenvalue the direction it fits best.
                let res = |s: C64, u: &CVec8| (pencil(model, omega1, s) * u).norm();
                let (a, b) = if res(s, &fwd) + res(s2, &bwd) <= res(s, &bwd) + res(s2, &fwd) {
                    (fwd, bwd)
                } else {
                    (bwd, fwd)
                };
                out.push(make(s, a));
                out.push(make(s2, b));
                i += 2;
                continue;
            }
        }
        let u = null_vectors(pencil(model, omega1, s), 1)[0];
        out.push(make(s, u));
        i += 1;
    }
    out.sort_by(|a, b| a.frequency().total_cmp(&b.frequency()));
    Ok(out)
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

/// Internal track under construction.
struct Building {
    whirl: Whirl,
    points: Vec<TrackPoint>,
    /// Index (into the speed grid) of the last point.
    last: usize,
}

impl Building {
    /// Linear extrapolation of the eigenvalue to the next speed.
    fn predict(&self) -> C64 {
        let n = self.points.len();
        let a = self.points[n - 1].eigenvalue();
        if n >= 2 {
            a * 2.0 - self.points[n - 2].eigenvalue()
        } else {
            a
        }
    }
}

fn point(omega1: f64, m: &Mode) -> TrackPoint {
    TrackPoint {
        omega1,
        frequency: m.frequency(),
        decay_rate: m.eigenvalue.re,
        whirl_ratio: m.whirl_ratio,
    }
}

/// Greedy one-to-one matching of `preds` to `cands` by distance (each pair
/// used once, closest first). Returns `match[i] = Some(j)`.
fn greedy_match(preds: &[C64], cands: &[C64]) -> Vec<Option<usize>> {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(preds.len() * cands.len());
    for (i, p) in preds.iter().enumerate() {
        for (j, c) in cands.iter().enumerate() {
            pairs.push(((p - c).norm(), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![None; preds.len()];
    let mut used = vec![false; cands.len()];
    for (_, i, j) in pairs {
        if out[i].is_none() && !used[j] {
            out[i] = Some(j);
            used[j] = true;
        }
    }
    out
}

/// Computes the Campbell diagram and the forward-whirl critical speeds of
/// `model` for ω1 in `[0, opts.omega_max]`.
pub fn campbell(model: &RotorModel, opts: &CampbellOptions) -> Result<Campbell, HostError> {
    opts.validate()?;
    let lambda = model.lambda();
    let n = opts.steps;
    let grid: Vec<f64> = (0..=n)
        .map(|k| opts.omega_max * k as f64 / n as f64)
        .collect();
    let all: Vec<Vec<Mode>> = grid
        .iter()
        .map(|&w| modes(model, w))
        .collect::<Result<_, _>>()?;

    // Tracks from the first positive speed on, within whirl classes.
    let mut building: Vec<Building> = Vec::new();
    for (k, ms) in all.iter().enumerate().skip(1) {
        let w = grid[k];
        for class in [Whirl::Forward, Whirl::Backward] {
            let cand: Vec<&Mode> = ms.iter().filter(|m| m.whirl() == class).collect();
            let active: Vec<usize> = (0..building.len())
                .filter(|&t| building[t].whirl == class && building[t].last + 1 == k)
                .collect();
            let preds: Vec<C64> = active.iter().map(|&t| building[t].predict()).collect();
            let eigs: Vec<C64> = cand.iter().map(|m| m.eigenvalue).collect();
            let matched = greedy_match(&preds, &eigs);
            let mut used = vec![false; cand.len()];
            for (ai, mj) in matched.iter().enumerate() {
                if let Some(j) = *mj {
                    let b = &mut building[active[ai]];
                    b.points.push(point(w, cand[j]));
                    b.last = k;
                    used[j] = true;
                }
            }
            for (j, m) in cand.iter().enumerate() {
                if !used[j] {
                    building.push(Building {
                        whirl: class,
                        points: vec![point(w, m)],
                        last: k,
                    });
                }
            }
        }
    }
    // Order: forward first, then by frequency at the track's start.
    building.sort_by(|a, b| {
        (a.whirl != Whirl::Forward)
            .cmp(&(b.whirl != Whirl::Forward))
            .then(a.points[0].omega1.total_cmp(&b.points[0].omega1))
            .then(a.points[0].frequency.total_cmp(&b.points[0].frequency))
    });
    // ω1 = 0: attach the degenerate pairs to the tracks starting at grid[1],
    // within whirl classes when the classes' sizes agree (they do when the
    // pairs were split), else by eigenvalue alone.
    let starters: Vec<usize> = (0..building.len())
        .filter(|&t| building[t].points[0].omega1 == grid[1])
        .collect();
    let back_predict = |t: usize| {
        let p = &building[t].points;
        if p.len() >= 2 {
            p[0].eigenvalue() * 2.0 - p[1].eigenvalue()
        } else {
            p[0].eigenvalue()
        }
    };
    let count = |class: Whirl| {
        (
            starters
                .iter()
                .filter(|&&t| building[t].whirl == class)
                .count(),
            all[0].iter().filter(|m| m.whirl() == class).count(),
        )
    };
    let by_class = [Whirl::Forward, Whirl::Backward].iter().all(|&c| {
        let (a, b) = count(c);
        a == b
    });
    let groups: Vec<Option<Whirl>> = if by_class {
        vec![Some(Whirl::Forward), Some(Whirl::Backward)]
    } else {
        vec![None]
    };
    let mut attach: Vec<(usize, TrackPoint)> = Vec::new();
    for class in groups {
        let ts: Vec<usize> = starters
            .iter()
            .copied()
            .filter(|&t| class.is_none_or(|c| building[t].whirl == c))
            .collect();
        let ms: Vec<&Mode> = all[0]
            .iter()
            .filter(|m| class.is_none_or(|c| m.whirl() == c))
            .collect();
        let preds: Vec<C64> = ts.iter().map(|&t| back_predict(t)).collect();
        let eigs0: Vec<C64> = ms.iter().map(|m| m.eigenvalue).collect();
        for (ti, mj) in greedy_match(&preds, &eigs0).iter().enumerate() {
            if let Some(j) = *mj {
                attach.push((ts[ti], point(grid[0], ms[j])));
            }
        }
    }
    for (t, p) in attach {
        building[t].points.insert(0, p);
    }
    let mut rank = [0usize; 2];
    let tracks: Vec<Track> = building
        .into_iter()
        .enumerate()
        .map(|(id, b)| {
            let (i, letter) = match b.whirl {
                Whirl::Forward => (0, 'F'),
                Whirl::Backward => (1, 'B'),
            };
            rank[i] += 1;
            Track {
                id,
                whirl: b.whirl,
                label: format!("{letter}{}", rank[i]),
                points: b.points,
            }
        })
        .collect();

    let mut critical_lp = Vec::new();
    let mut critical_hp = Vec::new();
    for track in tracks.iter().filter(|t| t.whirl == Whirl::Forward) {
        for exc in [Excitation::Lp, Excitation::Hp] {
            let r = exc.ratio(lambda);
            let f = |p: &TrackPoint| p.frequency - r * p.omega1;
            for pair in track.points.windows(2) {
                let (fa, fb) = (f(&pair[0]), f(&pair[1]));
                // A root in (a, b]: sign change, or an exact zero at b.
                if fb == 0.0 || (fa != 0.0 && fa.signum() != fb.signum()) {
                    let cs = refine(model, track.id, exc, &pair[0], &pair[1], opts)?;
                    match exc {
                        Excitation::Lp => critical_lp.push(cs),
                        Excitation::Hp => critical_hp.push(cs),
                    }
                }
            }
        }
    }
    critical_lp.sort_by(|a, b| a.omega1.total_cmp(&b.omega1));
    critical_hp.sort_by(|a, b| a.omega1.total_cmp(&b.omega1));
    Ok(Campbell {
        lambda,
        omega_max: opts.omega_max,
        tracks,
        critical_lp,
        critical_hp,
    })
}

/// The forward mode at `omega1` nearest to the eigenvalue `guess`.
fn follow(model: &RotorModel, omega1: f64, guess: C64) -> Result<Mode, HostError> {
    modes(model, omega1)?
        .into_iter()
        .filter(|m| m.whirl() == Whirl::Forward)
        .min_by(|a, b| {
            (a.eigenvalue - guess)
                .norm()
                .total_cmp(&(b.eigenvalue - guess).norm())
        })
        .ok_or_else(|| HostError::Eigen {
            omega1,
            message: "lost the tracked forward mode".into(),
        })
}

/// Refines a root of `ω_d(ω1) − r ω1` on one track between two scan points
/// (Illinois method).
fn refine(
    model: &RotorModel,
    track: usize,
    exc: Excitation,
    pa: &TrackPoint,
    pb: &TrackPoint,
    opts: &CampbellOptions,
) -> Result<CriticalSpeed, HostError> {
    let lambda = model.lambda();
    let r = exc.ratio(lambda);
    let (a0, b0) = (pa.omega1, pb.omega1);
    let (sa, sb) = (pa.eigenvalue(), pb.eigenvalue());
    let eval = |w: f64| -> Result<(f64, Mode), HostError> {
        let t = (w - a0) / (b0 - a0);
        let guess = sa + (sb - sa) * t;
        let m = follow(model, w, guess)?;
        Ok((m.frequency() - r * w, m))
    };
    let (mut a, mut b) = (a0, b0);
    let (mut fa, mut fb) = (pa.frequency - r * a, pb.frequency - r * b);
    let (w, m) = if fb == 0.0 {
        (b, follow(model, b, sb)?)
    } else {
        let mut side = 0i8;
        let mut last = None;
        for _ in 0..200 {
            let mut w = (a * fb - b * fa) / (fb - fa);
            if !(w > a && w < b) {
                w = 0.5 * (a + b);
            }
            let (fw, m) = eval(w)?;
            last = Some((w, m));
            if fw == 0.0 {
                break;
            }
            if fw.signum() == fb.signum() {
                b = w;
                fb = fw;
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                a = w;
                fa = fw;
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
            if b - a <= opts.tolerance * b.abs() {
                break;
            }
        }
        last.expect("at least one iteration")
    };
    Ok(CriticalSpeed {
        omega1: w,
        omega2: lambda * w,
        frequency: m.frequency(),
        excitation: exc,
        track,
        damping_ratio: m.damping_ratio(),
        whirl_ratio: m.whirl_ratio,
    })
}

/// Axis units of the Campbell plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, clap::ValueEnum)]
pub enum PlotUnits {
    /// Speed and frequency in rad/s.
    #[default]
    #[value(name = "rad/s")]
    RadPerS,
    /// Speed in rpm, frequency in Hz.
    #[value(name = "rpm-hz")]
    RpmHz,
}

impl PlotUnits {
    /// (speed divisor, frequency divisor, speed unit, frequency unit).
    fn scale(self) -> (f64, f64, &'static str, &'static str) {
        match self {
            PlotUnits::RadPerS => (1.0, 1.0, "rad/s", "rad/s"),
            PlotUnits::RpmHz => (
                crate::units::RAD_PER_S_PER_RPM,
                crate::units::RAD_PER_S_PER_HZ,
                "rpm",
                "Hz",
            ),
        }
    }
}

/// Modes shown are those whose frequency stays below this multiple of
/// the highest excitation frequency λ ω1,max (harmonics up to 4 can
/// matter with rub); the others are named in the title.
pub const SHOWN_MODES_FACTOR: f64 = 4.0;

/// The tracks [`plot`] leaves out (frequency above
/// [`SHOWN_MODES_FACTOR`] λ ω1,max somewhere), by label.
pub fn modes_not_shown(diagram: &Campbell) -> Vec<&str> {
    let limit = SHOWN_MODES_FACTOR * diagram.lambda.max(1.0) * diagram.omega_max;
    diagram
        .tracks
        .iter()
        .filter(|t| t.points.iter().any(|p| p.frequency > limit))
        .map(|t| t.label.as_str())
        .collect()
}

/// The Campbell plot in rad/s (see [`plot_in`]).
pub fn plot(diagram: &Campbell) -> LinePlot {
    plot_in(diagram, PlotUnits::RadPerS)
}

/// The Campbell plot: forward tracks solid blue, backward tracks dashed
/// orange, the excitation lines ω = ω1 (black) and ω = λω1 (grey, dashed),
/// critical speeds as green (LP-excited) and red (HP-excited) markers with
/// their ω1. The frequency axis reaches 5 % above the highest frequency of
/// every mode shown (at least 1.15 λ ω1,max); modes above
/// [`SHOWN_MODES_FACTOR`] λ ω1,max are listed in the title instead.
pub fn plot_in(diagram: &Campbell, units: PlotUnits) -> LinePlot {
    let lam = diagram.lambda;
    let wmax = diagram.omega_max;
    let (sx, sy, ux, uy) = units.scale();
    let hidden = modes_not_shown(diagram);
    let mut title = format!("Campbell diagram (ω₂ = {lam} ω₁)");
    if !hidden.is_empty() {
        let fmin = diagram
            .tracks
            .iter()
            .filter(|t| hidden.contains(&t.label.as_str()))
            .flat_map(|t| t.points.iter().map(|p| p.frequency))
            .fold(f64::INFINITY, f64::min);
        title.push_str(&format!(
            "; not shown: {} (above {:.3e} {uy})",
            hidden.join(", "),
            fmin / sy
        ));
    }
    let mut p = LinePlot::new(
        &title,
        &format!("LP speed ω₁ [{ux}]"),
        &format!("damped natural frequency [{uy}]"),
    );
    let top = diagram
        .tracks
        .iter()
        .filter(|t| !hidden.contains(&t.label.as_str()))
        .flat_map(|t| t.points.iter().map(|q| q.frequency))
        .fold(1.15 * lam.max(1.0) * wmax, |m, f| m.max(1.05 * f));
    p.x_range = Some((0.0, wmax / sx));
    p.y_range = Some((0.0, top / sy));
    if !hidden.is_empty() {
        p.title_size = 20;
    }
    let forward = Color::rgb(31, 119, 180);
    let backward = Color::rgb(255, 127, 14);
    let mut named = [false, false];
    for t in diagram
        .tracks
        .iter()
        .filter(|t| !hidden.contains(&t.label.as_str()))
    {
        let pts: Vec<(f64, f64)> = t
            .points
            .iter()
            .map(|q| (q.omega1 / sx, q.frequency / sy))
            .collect();
        let (i, name, series) = match t.whirl {
            Whirl::Forward => (0, "forward whirl", Series::line("", pts, forward)),
            Whirl::Backward => (1, "backward whirl", Series::dashed("", pts, backward)),
        };
        let mut series = series;
        if !named[i] {
            series.name = name.into();
            named[i] = true;
        }
        p.series.push(series);
    }
    p.series.push(Series::line(
        "ω = ω₁ (LP unbalance)",
        vec![(0.0, 0.0), (wmax / sx, wmax / sy)],
        Color::BLACK,
    ));
    p.series.push(Series::dashed(
        &format!("ω = {lam} ω₁ (HP unbalance)"),
        vec![(0.0, 0.0), (wmax / sx, lam * wmax / sy)],
        Color::rgb(100, 100, 100),
    ));
    for (list, name, color) in [
        (
            &diagram.critical_lp,
            "critical, LP-excited",
            Color::rgb(44, 160, 44),
        ),
        (
            &diagram.critical_hp,
            "critical, HP-excited",
            Color::rgb(214, 39, 40),
        ),
    ] {
        let pts: Vec<(f64, f64)> = list
            .iter()
            .map(|c| (c.omega1 / sx, c.frequency / sy))
            .collect();
        if !pts.is_empty() {
            p.series.push(Series::markers(name, pts, color));
        }
        for c in list {
            // HP-excited: above-left (above the HP line); LP-excited:
            // below-right (below the LP line); moved by the layout if that
            // covers a curve.
            let mut a = Annotation::new(
                c.omega1 / sx,
                c.frequency / sy,
                &format!("{:.0}", c.omega1 / sx),
                color,
            );
            a.offset = if c.excitation == Excitation::Lp {
                (9, 7)
            } else {
                (-9, -7)
            };
            p.annotations.push(a);
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vec_with(pairs: &[(usize, C64)]) -> CVec8 {
        let mut u = CVec8::zeros();
        for &(i, v) in pairs {
            u[i] = v;
        }
        u
    }

    #[test]
    fn whirl_measure_of_circles() {
        let i = C64::i();
        let one = C64::from(1.0);
        // x = cos, y = sin: counter-clockwise, forward.
        let f = vec_with(&[(0, one), (1, -i)]);
        assert!((whirl_measure(&f, &TRANSLATION_PAIRS) - 1.0).abs() < 1e-15);
        let b = vec_with(&[(4, one), (5, i)]);
        assert!((whirl_measure(&b, &TRANSLATION_PAIRS) + 1.0).abs() < 1e-15);
        // Planar motion: no whirl.
        let p = vec_with(&[(0, one), (1, one)]);
        assert_eq!(whirl_measure(&p, &TRANSLATION_PAIRS), 0.0);
        assert_eq!(whirl_measure(&CVec8::zeros(), &TRANSLATION_PAIRS), 0.0);
        // Tilts: (θy, −θx) = (1, −i) ⇔ θx = i.
        let t = vec_with(&[(3, one), (2, i)]);
        assert!((whirl_measure(&t, &TILT_PAIRS) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn split_pair_finds_the_circular_directions() {
        let i = C64::i();
        let one = C64::from(1.0);
        // Two planar (x and y) motions span forward and backward circles.
        let q = [vec_with(&[(0, one)]), vec_with(&[(1, one)])];
        let (f, b) = split_pair(&q, &TRANSLATION_PAIRS).unwrap();
        assert!((whirl_measure(&f, &TRANSLATION_PAIRS) - 1.0).abs() < 1e-12);
        assert!((whirl_measure(&b, &TRANSLATION_PAIRS) + 1.0).abs() < 1e-12);
        assert!(((f[1] / f[0]) + i).norm() < 1e-12, "{f:?}");
        assert!((f.norm() - 1.0).abs() < 1e-12 && (b.norm() - 1.0).abs() < 1e-12);
        // No translation in the span: no split on the translations.
        let q = [vec_with(&[(2, one)]), vec_with(&[(3, one)])];
        assert!(split_pair(&q, &TRANSLATION_PAIRS).is_none());
        assert!(split_pair(&q, &TILT_PAIRS).is_some());
    }

    #[test]
    fn greedy_matching_is_one_to_one() {
        let c = |re: f64| C64::new(re, 0.0);
        let m = greedy_match(&[c(0.0), c(1.0), c(5.0)], &[c(1.1), c(0.2)]);
        assert_eq!(m, vec![Some(1), Some(0), None]);
        assert!(greedy_match(&[], &[c(1.0)]).is_empty());
    }

    #[test]
    fn options() {
        let o = CampbellOptions::up_to(3500.0);
        assert_eq!(o.steps, 1400);
        o.validate().unwrap();
        assert_eq!(CampbellOptions::up_to(10.0).steps, 200);
        assert!(CampbellOptions::up_to(-1.0).validate().is_err());
        let mut o = CampbellOptions::up_to(100.0);
        o.tolerance = 0.0;
        assert!(o.validate().is_err());
    }

    #[test]
    fn plot_has_the_expected_layers() {
        let d = campbell(&RotorModel::reference(), &CampbellOptions::up_to(1500.0)).unwrap();
        let p = plot(&d);
        let names: Vec<&str> = p
            .series
            .iter()
            .map(|s| s.name.as_str())
            .filter(|n| !n.is_empty())
            .collect();
        assert_eq!(names.len(), 6, "{names:?}");
        assert_eq!(p.annotations.len(), 2);
        assert_eq!(p.x_range, Some((0.0, 1500.0)));
    }

    #[test]
    fn plot_shows_every_mode_below_the_limit_and_names_the_rest() {
        let model = RotorModel::reference();
        let d = campbell(&model, &CampbellOptions::up_to(3500.0)).unwrap();
        let p = plot(&d);
        let (_, (_, top)) = p.ranges().unwrap();
        let limit = SHOWN_MODES_FACTOR * d.lambda * d.omega_max;
        let hidden = modes_not_shown(&d);
        for t in &d.tracks {
            let fmax = t.points.iter().map(|q| q.frequency).fold(0.0, f64::max);
            if fmax <= limit {
                // Drawn whole: the axis reaches above its highest point.
                assert!(fmax < top, "{} at {fmax} above {top}", t.label);
                assert!(!hidden.contains(&t.label.as_str()));
            } else {
                assert!(hidden.contains(&t.label.as_str()));
                assert!(p.title.contains(&t.label), "{}", p.title);
            }
        }
        // The reference rotor: F3/B3 (≈ 6400–8800 rad/s) shown, F4/B4
        // (≈ 3.5e4 rad/s) named.
        assert!(top > 8814.0 && top < 1e4, "{top}");
        assert!(hidden.contains(&"F4") && hidden.contains(&"B4"));
        // The rpm/Hz axes are the same figure rescaled.
        let q = plot_in(&d, PlotUnits::RpmHz);
        let (qx, qy) = q.ranges().unwrap();
        assert!((qx.1 - 3500.0 * 30.0 / std::f64::consts::PI).abs() < 1e-9);
        assert!((qy.1 - top / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
        assert!(q.x_label.contains("rpm") && q.y_label.contains("Hz"));
        let lay = p.layout().unwrap();
        assert_eq!(lay.legend_hits, 0);
        crate::plot::tests::assert_legend_clear(&p);
        crate::plot::tests::assert_legend_clear(&q);
    }
}
