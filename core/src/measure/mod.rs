//! # From probe signals to amplitudes and a rub spectrum
//!
//! A monitoring device samples the x/y proximity probes of both rotors
//! (x_l, y_l, x_h, y_h) at a rate fs and knows the shaft speeds ω1, ω2 from
//! the keyphasors. [`Measure`] turns one window of N such samples into
//!
//! * the **measured orbit amplitude** of each rotor, r = max_n √(x_n² + y_n²)
//!   over the window (static sag included) — the measured counterpart of the
//!   torus maximum of Eq. 26;
//! * the **cosine/sine coefficients** (a, b) of every harmonic k1 ω1 + k2 ω2
//!   of the harmonic set of `D` (the same set as the harmonic balance,
//!   constant term included), per channel, by exact-frequency evaluation
//!   with the window of [`window`]: a − i b = 2 Σ w_n s_n e^{−iω t_n} / Σ w_n
//!   (a0 = Σ w_n s_n / Σ w_n), t_n = t0 + n / fs;
//! * the **rub indicator** ([`Summary::rub_indicator`]): the energy of the
//!   HP combination tones — every harmonic other than (0, 0), (1, 0),
//!   (0, 1) — relative to the HP fundamentals,
//!   I = Σ_comb (A_xh² + A_yh²) / Σ_fund (A_xh² + A_yh²), each sum less the
//!   energy that white noise of the measured residual variance puts into
//!   its tones (2 g² (σ_xh² + σ_yh²) per tone, g = [`Summary::noise_gain`]).
//!   A linear (healthy) rotor responds only at ω1 and ω2, so I ≈ 0 (leakage
//!   and the scatter of the noise); rub puts energy into the combination
//!   tones.
//!
//! It is **streaming**: [`Measure::push`] takes one sample of the four
//! channels, so RAM does not grow with the window (the state is the
//! accumulators, 4 · (NC + 1) complex numbers: 1 984 B for Nh = 5). No
//! allocation, no panic, no `unsafe`; errors are [`MeasureError`].
//!
//! ## Accuracy
//!
//! * **Tones.** Without noise the error of each coefficient is the leakage
//!   of the other tones, at most [`Summary::leakage`] (= the window bound of
//!   [`window::leakage_bound`] at the smallest separation, counting negative
//!   frequencies and aliases mod fs) times the sum of the other amplitudes.
//!   [`Measure::start`] refuses windows in which two tones are closer than
//!   [`window::MIN_SEPARATION_BINS`] bins (Δ N / (2π fs); for λ = 6/5 the
//!   closest tones are ω1/5 apart). With white noise of standard deviation
//!   σ each of a, b has standard deviation σ · [`Summary::noise_gain`]
//!   (= σ √(2 Σw²) / Σw ≈ σ √(2 · 2.63 / N)).
//! * **Orbit maximum.** The sampled maximum never exceeds the window's true
//!   maximum, and falls short of it by at most
//!   [`Summary::r_bias`] = max|z''| / (8 fs²) with the bound
//!   |z''| ≤ Σ_k ω_k² (A_x,k + A_y,k) from the measured tones (z = x + i y;
//!   at the maximum r' = 0 and r'' ≥ −|z''|, the nearest sample is ≤ 1/(2fs)
//!   away). For a rational λ = p/q the time history visits only q lines of
//!   the torus: the window maximum can stay below the torus maximum of
//!   Eq. 26 (see `dualrub::simulate`, "phase envelope").

pub mod indicator;
pub mod record;
pub mod window;

use core::f64::consts::PI;
use core::fmt;

use crate::layout::{lambda_max, Buf, Dims, Harmonic};
use crate::scalar::Cplx;

/// Number of probe channels: x_l, y_l, x_h, y_h.
pub const CHANNELS: usize = 4;
/// Channel names, in sample order.
pub const CHANNEL_NAMES: [&str; CHANNELS] = ["x_l", "y_l", "x_h", "y_h"];
/// Smallest window length \[samples\].
pub const MIN_LEN: u32 = 64;

/// One measurement window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Sample rate \[Hz\] (finite, > 0).
    pub fs: f64,
    /// LP speed ω1 \[rad/s\] (finite, > 0).
    pub omega1: f64,
    /// HP speed ω2 \[rad/s\]: 1 < ω2/ω1 < `lambda_max(Nh)`.
    pub omega2: f64,
    /// Window length N \[samples\] (≥ [`MIN_LEN`]).
    pub len: u32,
    /// Time of the first sample \[s\] (finite): phases refer to t = 0.
    pub t0: f64,
}

/// Why a window cannot be measured.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum MeasureError {
    /// A [`Config`] field is out of range.
    InvalidConfig {
        /// Field name (`fs`, `omega1`, `omega2`, `len`, `t0`).
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// ω2/ω1 is outside (1, λ_max(Nh)), where the harmonic set is valid.
    SpeedRatio {
        /// ω2/ω1.
        lambda: f64,
        /// λ_max(Nh).
        max: f64,
    },
    /// The highest harmonic is at or above the Nyquist frequency.
    AboveNyquist {
        /// Highest harmonic \[rad/s\].
        omega: f64,
        /// π fs \[rad/s\].
        nyquist: f64,
    },
    /// Two tones (or a tone and an image) are closer than the window resolves.
    TonesTooClose {
        /// Smallest separation \[bins\].
        bins: f64,
        /// Required separation \[bins\].
        min: f64,
    },
    /// [`Measure::push`] before [`Measure::start`].
    NotStarted,
    /// More samples than `len`.
    WindowFull {
        /// The window length.
        len: u32,
    },
    /// A sample is NaN or infinite.
    NonFiniteSample {
        /// Sample index in the window.
        index: u32,
        /// Channel (0 = x_l, 1 = y_l, 2 = x_h, 3 = y_h).
        channel: u8,
    },
    /// [`Measure::finish`] before `len` samples.
    Incomplete {
        /// Window length.
        expected: u32,
        /// Samples pushed.
        found: u32,
    },
}

impl fmt::Display for MeasureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            MeasureError::InvalidConfig { name, value } => {
                write!(f, "measure `{name}` = {value} is out of range")
            }
            MeasureError::SpeedRatio { lambda, max } => write!(
                f,
                "speed ratio omega2/omega1 = {lambda}: the harmonic set needs 1 < omega2/omega1 < {max}"
            ),
            MeasureError::AboveNyquist { omega, nyquist } => write!(
                f,
                "highest harmonic {omega} rad/s is not below the Nyquist frequency pi*fs = {nyquist} rad/s"
            ),
            MeasureError::TonesTooClose { bins, min } => write!(
                f,
                "closest tones are {bins} bins apart (< {min}): the window is too short for this fs and speed"
            ),
            MeasureError::NotStarted => f.write_str("measure window not started"),
            MeasureError::WindowFull { len } => {
                write!(f, "measure window already holds its {len} samples")
            }
            MeasureError::NonFiniteSample { index, channel } => write!(
                f,
                "sample {index} of channel {} is not finite",
                CHANNEL_NAMES[channel as usize % CHANNELS]
            ),
            MeasureError::Incomplete { expected, found } => {
                write!(f, "measure window has {found} of {expected} samples")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for MeasureError {}

/// The scalar results of one window ([`Measure::finish`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// Measured LP orbit maximum max √(x_l² + y_l²) \[m\].
    pub r_l: f64,
    /// Measured HP orbit maximum max √(x_h² + y_h²) \[m\].
    pub r_h: f64,
    /// Upper bound of the under-estimate of `[r_l, r_h]` by sampling \[m\].
    pub r_bias: [f64; 2],
    /// The rub indicator \[-\]: HP combination-tone energy over HP
    /// fundamental energy, each less its expected noise energy (from
    /// `noise_sigma`), so that white noise does not bias it; it can be
    /// slightly negative on a healthy rotor with noise (0 if both energies
    /// are zero, +∞ if only the fundamentals are).
    pub rub_indicator: f64,
    /// The same ratio without the noise correction \[-\].
    pub rub_indicator_raw: f64,
    /// Standard deviation of what is not in the harmonic set, per channel
    /// \[m\]: √(windowed mean square − power of the tones) (white noise and
    /// harmonics outside the set).
    pub noise_sigma: [f64; CHANNELS],
    /// Samples in the window.
    pub samples: u32,
    /// Smallest separation of two tones or images \[bins\].
    pub min_separation_bins: f64,
    /// Relative leakage bound at that separation.
    pub leakage: f64,
    /// Standard deviation of a coefficient a or b per unit standard
    /// deviation of white noise on the channel: √(2 Σw²) / Σw.
    pub noise_gain: f64,
}

/// The streaming estimator for harmonic order `D` (e.g. [`crate::Nh5`]).
/// Build it with [`Measure::new`] (a `const fn`: it can live in a
/// `static`), then [`start`](Measure::start), [`push`](Measure::push) N
/// samples, [`finish`](Measure::finish), and read
/// [`coefficients`](Measure::coefficients).
pub struct Measure<D: Dims> {
    cfg: Config,
    started: bool,
    n: u32,
    wsum: f64,
    w2sum: f64,
    r2max: [f64; 2],
    power: [f64; CHANNELS],
    min_sep: f64,
    acc: [D::PerHarmonic<Cplx<f64>>; CHANNELS],
}

impl<D: Dims> Default for Measure<D> {
    fn default() -> Self {
        Self::new()
    }
}

/// Distance of angular frequency `w` from 0 modulo 2π fs (aliases).
fn alias_distance(w: f64, two_pi_fs: f64) -> f64 {
    let r = w - two_pi_fs * libm::round(w / two_pi_fs);
    libm::fabs(r)
}

impl<D: Dims> Measure<D> {
    /// An idle estimator (all storage zero).
    pub const fn new() -> Self {
        Measure {
            cfg: Config {
                fs: 0.0,
                omega1: 0.0,
                omega2: 0.0,
                len: 0,
                t0: 0.0,
            },
            started: false,
            n: 0,
            wsum: 0.0,
            w2sum: 0.0,
            r2max: [0.0; 2],
            power: [0.0; CHANNELS],
            min_sep: 0.0,
            acc: [<D::PerHarmonic<Cplx<f64>> as Buf<Cplx<f64>>>::ZEROED; CHANNELS],
        }
    }

    /// The harmonic set (constant term first), the order of
    /// [`Measure::coefficients`].
    pub fn harmonics(&self) -> &'static [Harmonic] {
        D::SET
    }

    /// Angular frequency of harmonic `h` at the configured speeds \[rad/s\].
    pub fn frequency(&self, h: Harmonic) -> f64 {
        h.k1 as f64 * self.cfg.omega1 + h.k2 as f64 * self.cfg.omega2
    }

    /// The configuration of the current window.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// Validates `cfg` and starts a new window (discarding any previous one).
    pub fn start(&mut self, cfg: Config) -> Result<(), MeasureError> {
        self.started = false;
        let bad = |name, value| Err(MeasureError::InvalidConfig { name, value });
        if !(cfg.fs.is_finite() && cfg.fs > 0.0) {
            return bad("fs", cfg.fs);
        }
        if !(cfg.omega1.is_finite() && cfg.omega1 > 0.0) {
            return bad("omega1", cfg.omega1);
        }
        if !cfg.omega2.is_finite() {
            return bad("omega2", cfg.omega2);
        }
        if cfg.len < MIN_LEN {
            return bad("len", cfg.len as f64);
        }
        if !cfg.t0.is_finite() {
            return bad("t0", cfg.t0);
        }
        let lambda = cfg.omega2 / cfg.omega1;
        let max = lambda_max(D::NH);
        if !(lambda > 1.0 && lambda < max) {
            return Err(MeasureError::SpeedRatio { lambda, max });
        }
        self.cfg = cfg;
        let two_pi_fs = 2.0 * PI * cfg.fs;
        let mut top = 0.0f64;
        let mut sep = f64::INFINITY;
        for (k, hk) in D::SET.iter().enumerate() {
            let wk = self.frequency(*hk);
            top = top.max(wk);
            for (j, hj) in D::SET.iter().enumerate() {
                let wj = self.frequency(*hj);
                if j != k {
                    sep = sep.min(alias_distance(wk - wj, two_pi_fs));
                }
                if j != 0 || k != 0 {
                    sep = sep.min(alias_distance(wk + wj, two_pi_fs));
                }
            }
        }
        if top >= PI * cfg.fs {
            return Err(MeasureError::AboveNyquist {
                omega: top,
                nyquist: PI * cfg.fs,
            });
        }
        let bins = sep * cfg.len as f64 / two_pi_fs;
        if bins.is_nan() || bins < window::MIN_SEPARATION_BINS {
            return Err(MeasureError::TonesTooClose {
                bins,
                min: window::MIN_SEPARATION_BINS,
            });
        }
        self.min_sep = bins;
        self.n = 0;
        self.wsum = 0.0;
        self.w2sum = 0.0;
        self.r2max = [0.0; 2];
        self.power = [0.0; CHANNELS];
        for ch in self.acc.iter_mut() {
            for c in ch.as_mut() {
                *c = Cplx::new(0.0, 0.0);
            }
        }
        self.started = true;
        Ok(())
    }

    /// Adds sample n of the window: `s = [x_l, y_l, x_h, y_h]` \[m\].
    pub fn push(&mut self, s: [f64; CHANNELS]) -> Result<(), MeasureError> {
        if !self.started {
            return Err(MeasureError::NotStarted);
        }
        if self.n >= self.cfg.len {
            return Err(MeasureError::WindowFull { len: self.cfg.len });
        }
        if let Some(c) = s.iter().position(|v| !v.is_finite()) {
            return Err(MeasureError::NonFiniteSample {
                index: self.n,
                channel: c as u8,
            });
        }
        for (r, pair) in [[0usize, 1], [2, 3]].iter().enumerate() {
            let r2 = s[pair[0]] * s[pair[0]] + s[pair[1]] * s[pair[1]];
            if r2 > self.r2max[r] {
                self.r2max[r] = r2;
            }
        }
        let w = window::weight(self.n, self.cfg.len);
        self.wsum += w;
        self.w2sum += w * w;
        let t = self.cfg.t0 + self.n as f64 / self.cfg.fs;
        // e^{-i k ω t} for k = 0..=7 of both speeds (Nh ≤ 7).
        let (s1, c1) = libm::sincos(self.cfg.omega1 * t);
        let (s2, c2) = libm::sincos(self.cfg.omega2 * t);
        let mut p1 = [Cplx::new(1.0, 0.0); 8];
        let mut p2 = [Cplx::new(1.0, 0.0); 8];
        for k in 1..=D::NH.min(7) {
            p1[k] = p1[k - 1] * Cplx::new(c1, -s1);
            p2[k] = p2[k - 1] * Cplx::new(c2, -s2);
        }
        let pow = |p: &[Cplx<f64>; 8], k: i8| {
            let v = p[k.unsigned_abs() as usize & 7];
            if k < 0 {
                v.conj()
            } else {
                v
            }
        };
        let ws = [w * s[0], w * s[1], w * s[2], w * s[3]];
        for ch in 0..CHANNELS {
            self.power[ch] += ws[ch] * s[ch];
        }
        for (j, h) in D::SET.iter().enumerate() {
            let e = pow(&p1, h.k1) * pow(&p2, h.k2);
            for (ch, acc) in self.acc.iter_mut().enumerate() {
                if let Some(a) = acc.as_mut().get_mut(j) {
                    *a += e * ws[ch];
                }
            }
        }
        self.n += 1;
        Ok(())
    }

    /// Samples pushed so far.
    pub fn samples(&self) -> u32 {
        self.n
    }

    /// Cosine and sine coefficient (a, b) of harmonic `j` (index in
    /// [`Measure::harmonics`]) on channel `ch`: the channel contains
    /// a cos(ω t) + b sin(ω t) (for j = 0: a = the mean, b = 0). `None` if
    /// `j` or `ch` is out of range or the window is empty.
    pub fn coefficients(&self, j: usize, ch: usize) -> Option<(f64, f64)> {
        let c = *self.acc.get(ch)?.as_ref().get(j)?;
        if self.wsum.is_nan() || self.wsum <= 0.0 {
            return None;
        }
        if j == 0 {
            Some((c.re / self.wsum, 0.0))
        } else {
            Some((2.0 * c.re / self.wsum, -2.0 * c.im / self.wsum))
        }
    }

    /// Amplitude A ≥ 0 and phase φ \[rad\] of harmonic `j` on channel `ch`:
    /// the channel contains A cos(ω t + φ) (φ = atan2(−b, a)).
    pub fn amplitude_phase(&self, j: usize, ch: usize) -> Option<(f64, f64)> {
        let (a, b) = self.coefficients(j, ch)?;
        Some((libm::hypot(a, b), libm::atan2(-b, a)))
    }

    /// The scalar results; the window must be complete.
    pub fn finish(&self) -> Result<Summary, MeasureError> {
        if !self.started {
            return Err(MeasureError::NotStarted);
        }
        if self.n != self.cfg.len {
            return Err(MeasureError::Incomplete {
                expected: self.cfg.len,
                found: self.n,
            });
        }
        let mut fund = 0.0;
        let mut comb = 0.0;
        let mut n_comb = 0u32;
        let mut curv = [0.0f64; 2];
        // Windowed mean square minus the tones' power: the noise variance.
        let mut resid = [0.0f64; CHANNELS];
        for ch in 0..CHANNELS {
            resid[ch] = self.power[ch] / self.wsum;
        }
        for (j, h) in D::SET.iter().enumerate() {
            let w = self.frequency(*h);
            let is_fund = indicator::is_fundamental(*h);
            if j > 0 && !is_fund {
                n_comb += 1;
            }
            for ch in 0..CHANNELS {
                let (a, b) = self.coefficients(j, ch).unwrap_or((0.0, 0.0));
                let amp2 = a * a + b * b;
                resid[ch] -= if j == 0 { amp2 } else { 0.5 * amp2 };
                curv[ch / 2] += w * w * libm::sqrt(amp2);
                if ch >= 2 && j > 0 {
                    if is_fund {
                        fund += amp2;
                    } else {
                        comb += amp2;
                    }
                }
            }
        }
        let noise_gain = libm::sqrt(2.0 * self.w2sum) / self.wsum;
        let mut noise_sigma = [0.0f64; CHANNELS];
        for ch in 0..CHANNELS {
            noise_sigma[ch] = libm::sqrt(resid[ch].max(0.0));
        }
        // Expected noise energy a² + b² of one tone on both HP channels.
        let per_tone = 2.0
            * noise_gain
            * noise_gain
            * (noise_sigma[2] * noise_sigma[2] + noise_sigma[3] * noise_sigma[3]);
        let ratio = indicator::ratio;
        let rub_indicator_raw = ratio(comb, fund);
        let rub_indicator = ratio(comb - n_comb as f64 * per_tone, fund - 2.0 * per_tone);
        let fs2 = self.cfg.fs * self.cfg.fs;
        Ok(Summary {
            r_l: libm::sqrt(self.r2max[0]),
            r_h: libm::sqrt(self.r2max[1]),
            r_bias: [curv[0] / (8.0 * fs2), curv[1] / (8.0 * fs2)],
            rub_indicator,
            rub_indicator_raw,
            noise_sigma,
            samples: self.n,
            min_separation_bins: self.min_sep,
            leakage: window::leakage_bound(self.min_sep),
            noise_gain,
        })
    }
}
