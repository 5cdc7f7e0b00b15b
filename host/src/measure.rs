//! The host side of [`dualrub_core::measure`]: probe-signal CSV files, the
//! core's streaming estimator over a recorded signal, the harmonic-balance
//! coefficients of the probe DOFs (what `measure` should find), and signals
//! synthesised from coefficients.

use std::path::Path;

use dualrub_core::layout::{Dims, Nh5, XH, XL, YH, YL};
use dualrub_core::measure::{Config, Measure, MeasureError, Summary, CHANNELS, CHANNEL_NAMES};
use dualrub_core::{solve, Guess, NewtonOptions, RotorModel, RotorParams, Workspace64};
use serde::{Deserialize, Serialize};

use crate::error::HostError;

/// Coefficients per DOF for Nh = 5 (a0, a1, b1, …).
pub const NX: usize = <Nh5 as Dims>::NX;

/// The probe DOFs in channel order x_l, y_l, x_h, y_h.
pub const PROBE_DOFS: [usize; CHANNELS] = [XL, YL, XH, YH];

/// Harmonic coefficients of the four probe DOFs (per-DOF layout of the
/// core: index 0 = a0, 2j − 1 = a_j, 2j = b_j over `Nh5::SET`).
pub type ProbeCoefficients = [[f64; NX]; CHANNELS];

/// The harmonic-balance steady state at `omega1` (Newton from the linear
/// guess) and its probe-DOF coefficients.
pub fn hb_coefficients(
    model: &RotorModel,
    omega1: f64,
) -> Result<ProbeCoefficients, dualrub_core::Error> {
    let mut ws = Box::new(Workspace64::new());
    solve(
        model,
        &mut ws,
        omega1,
        Guess::Linear,
        &NewtonOptions::default_for::<f64>(),
    )?;
    Ok(recover(&mut ws))
}

/// The probe-DOF coefficients of the current iterate of `ws` (e.g. after a
/// converged `solve`).
pub fn recover_probe_coefficients(ws: &mut Workspace64) -> ProbeCoefficients {
    recover(ws)
}

/// The linear (no-contact) response of `model` at `omega1`: the same rotor
/// with the clearance moved out of reach (δ = 1 m), i.e. a healthy rotor.
pub fn linear_coefficients(
    model: &RotorModel,
    omega1: f64,
) -> Result<ProbeCoefficients, dualrub_core::Error> {
    let params = RotorParams {
        delta: 1.0,
        ..*model.params()
    };
    let free = RotorModel::new(params)?;
    let mut ws = Box::new(Workspace64::new());
    ws.prepare(&free, omega1)?;
    ws.set_linear_guess();
    Ok(recover(&mut ws))
}

/// The probe-DOF coefficients of a harmonic-balance point given by its
/// condensed vector `u` (x_h, y_h in `cond_index` layout, e.g.
/// `BranchPoint::u` of a sweep) at `omega1`.
pub fn coefficients_from_condensed(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
) -> Result<ProbeCoefficients, dualrub_core::Error> {
    let mut ws = Box::new(Workspace64::new());
    ws.prepare(model, omega1)?;
    let dst = ws.condensed_mut();
    let n = dst.len().min(u.len());
    dst[..n].copy_from_slice(&u[..n]);
    Ok(recover(&mut ws))
}

fn recover(ws: &mut Workspace64) -> ProbeCoefficients {
    let mut c = [[0.0; NX]; CHANNELS];
    let [a, b, d, e] = &mut c;
    ws.recover_dofs(PROBE_DOFS, [&mut a[..], &mut b[..], &mut d[..], &mut e[..]]);
    c
}

/// Samples of the signal with coefficients `c` at t_n = t0 + n / fs.
pub fn synthesize(
    c: &ProbeCoefficients,
    omega1: f64,
    omega2: f64,
    fs: f64,
    len: usize,
    t0: f64,
) -> Vec<[f64; CHANNELS]> {
    (0..len)
        .map(|n| {
            let t = t0 + n as f64 / fs;
            let mut v = [0.0; CHANNELS];
            for (ch, cc) in c.iter().enumerate() {
                v[ch] = cc[0];
                for (j, h) in <Nh5 as Dims>::SET.iter().enumerate().skip(1) {
                    let w = h.k1 as f64 * omega1 + h.k2 as f64 * omega2;
                    let (s, co) = (w * t).sin_cos();
                    v[ch] += cc[2 * j - 1] * co + cc[2 * j] * s;
                }
            }
            v
        })
        .collect()
}

/// Runs the core's streaming `measure` over `samples` (sample n at
/// t0 + n / fs).
pub fn measure_samples(
    samples: &[[f64; CHANNELS]],
    fs: f64,
    omega1: f64,
    omega2: f64,
    t0: f64,
) -> Result<(Summary, Box<Measure<Nh5>>), MeasureError> {
    let mut m = Box::new(Measure::<Nh5>::new());
    let len = u32::try_from(samples.len()).map_err(|_| MeasureError::InvalidConfig {
        name: "len",
        value: samples.len() as f64,
    })?;
    m.start(Config {
        fs,
        omega1,
        omega2,
        len,
        t0,
    })?;
    for s in samples {
        m.push(*s)?;
    }
    let s = m.finish()?;
    Ok((s, m))
}

/// The measured coefficients (a, b) in the layout of [`ProbeCoefficients`].
pub fn measured_coefficients(m: &Measure<Nh5>) -> ProbeCoefficients {
    let mut c = [[0.0; NX]; CHANNELS];
    for (ch, cc) in c.iter_mut().enumerate() {
        for j in 0..<Nh5 as Dims>::SET.len() {
            let (a, b) = m.coefficients(j, ch).unwrap_or((0.0, 0.0));
            if j == 0 {
                cc[0] = a;
            } else {
                cc[2 * j - 1] = a;
                cc[2 * j] = b;
            }
        }
    }
    c
}

/// One component of `dualrub measure --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Component {
    /// Multiple of ω1.
    pub k1: i8,
    /// Multiple of ω2.
    pub k2: i8,
    /// `x_l`, `y_l`, `x_h` or `y_h`.
    pub dof: String,
    /// Amplitude A \[m\] (for (0, 0): |mean|).
    pub amplitude: f64,
    /// Phase φ \[rad\] of A cos(ω t + φ), t from the signal's time origin.
    pub phase: f64,
}

/// The JSON record of `dualrub measure --json`. Keys: `r_l, r_h,
/// rub_indicator, components` (the interface of the issue) plus `r_bias_l,
/// r_bias_h, samples, fs, omega1, omega2, t0, min_separation_bins,
/// leakage, noise_gain`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasureRecord {
    /// Measured LP orbit maximum \[m\].
    pub r_l: f64,
    /// Measured HP orbit maximum \[m\].
    pub r_h: f64,
    /// HP combination-tone energy / HP fundamental energy \[-\].
    pub rub_indicator: f64,
    /// Every harmonic of the set on every channel.
    pub components: Vec<Component>,
    /// Bound of the sampling under-estimate of r_l \[m\].
    pub r_bias_l: f64,
    /// Bound of the sampling under-estimate of r_h \[m\].
    pub r_bias_h: f64,
    /// Samples per channel.
    pub samples: u32,
    /// Sample rate \[Hz\].
    pub fs: f64,
    /// LP speed \[rad/s\].
    pub omega1: f64,
    /// HP speed \[rad/s\].
    pub omega2: f64,
    /// Time of the first sample \[s\].
    pub t0: f64,
    /// Smallest tone separation \[bins\].
    pub min_separation_bins: f64,
    /// Relative leakage bound at that separation.
    pub leakage: f64,
    /// Coefficient standard deviation per unit white-noise standard deviation.
    pub noise_gain: f64,
}

impl MeasureRecord {
    /// The record of a finished window.
    pub fn new(s: &Summary, m: &Measure<Nh5>) -> Self {
        let cfg = *m.config();
        let mut components = Vec::new();
        for (j, h) in m.harmonics().iter().enumerate() {
            for (ch, name) in CHANNEL_NAMES.iter().enumerate() {
                let (amplitude, phase) = if j == 0 {
                    let a = m.coefficients(0, ch).map_or(0.0, |c| c.0);
                    (a.abs(), if a < 0.0 { std::f64::consts::PI } else { 0.0 })
                } else {
                    m.amplitude_phase(j, ch).unwrap_or((0.0, 0.0))
                };
                components.push(Component {
                    k1: h.k1,
                    k2: h.k2,
                    dof: name.to_string(),
                    amplitude,
                    phase,
                });
            }
        }
        MeasureRecord {
            r_l: s.r_l,
            r_h: s.r_h,
            rub_indicator: s.rub_indicator,
            components,
            r_bias_l: s.r_bias[0],
            r_bias_h: s.r_bias[1],
            samples: s.samples,
            fs: cfg.fs,
            omega1: cfg.omega1,
            omega2: cfg.omega2,
            t0: cfg.t0,
            min_separation_bins: s.min_separation_bins,
            leakage: s.leakage,
            noise_gain: s.noise_gain,
        }
    }
}

/// A probe signal read from CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalFile {
    /// The `t` column \[s\], if present.
    pub t: Option<Vec<f64>>,
    /// Samples `[x_l, y_l, x_h, y_h]` \[m\].
    pub x: Vec<[f64; CHANNELS]>,
}

/// Parses a probe-signal CSV: a header naming the columns — `x_l, y_l,
/// x_h, y_h` and optionally `t` (any order; other columns are ignored) —
/// then one row per sample. Errors name the line and column.
pub fn parse_signal_csv(text: &str) -> Result<SignalFile, String> {
    let (names, lines) = crate::input::csv_lines(text)?;
    let header = names.join(",");
    let col = |n: &str| names.iter().position(|c| *c == n);
    let mut idx = [0usize; CHANNELS];
    for (i, name) in CHANNEL_NAMES.iter().enumerate() {
        idx[i] = col(name).ok_or_else(|| {
            format!("the header `{header}` has no column `{name}` (need x_l,y_l,x_h,y_h and optionally t)")
        })?;
    }
    let tcol = col("t");
    let mut t = tcol.map(|_| Vec::new());
    let mut x = Vec::new();
    for (ln, line) in lines {
        let fields: Vec<&str> = line.split(',').map(|s| s.trim()).collect();
        let get = |c: usize, name: &str| crate::input::csv_number(&fields, c, name, ln);
        let mut row = [0.0; CHANNELS];
        for (i, name) in CHANNEL_NAMES.iter().enumerate() {
            row[i] = get(idx[i], name)?;
        }
        if let (Some(c), Some(tv)) = (tcol, t.as_mut()) {
            tv.push(get(c, "t")?);
        }
        x.push(row);
    }
    Ok(SignalFile { t, x })
}

/// Reads and parses a probe-signal CSV file.
pub fn read_signal(path: &Path) -> Result<SignalFile, HostError> {
    let text = std::fs::read_to_string(path).map_err(|error| HostError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    parse_signal_csv(&text).map_err(|message| HostError::InvalidOption {
        option: "--signal",
        message: format!("`{}`: {message}", path.display()),
    })
}

/// Metres per count of the probe records the host writes (±655 µm range).
pub const RECORD_SCALE: f64 = 2e-8;

/// A probe record (`dualrub_core::measure::record`) of the first `n`
/// samples, quantised to i16 counts of `scale` metres.
pub fn probe_record_bytes(
    t: &[f64],
    x: &[[f64; CHANNELS]],
    fs: f64,
    omega1: f64,
    omega2: f64,
    n: usize,
    scale: f64,
) -> Result<Vec<u8>, String> {
    use dualrub_core::measure::record::{record_len, write_record};
    if n > x.len() || n > t.len() {
        return Err(format!(
            "only {} samples in the window, {n} requested",
            x.len()
        ));
    }
    let mut counts = Vec::with_capacity(n);
    for (k, v) in x[..n].iter().enumerate() {
        let mut c = [0i16; CHANNELS];
        for ch in 0..CHANNELS {
            let q = (v[ch] / scale).round();
            if q.is_nan() || q.abs() > i16::MAX as f64 {
                return Err(format!(
                    "sample {k} of {} = {:e} m exceeds the record range ±{:e} m",
                    CHANNEL_NAMES[ch],
                    v[ch],
                    scale * i16::MAX as f64
                ));
            }
            c[ch] = q as i16;
        }
        counts.push(c);
    }
    let cfg = Config {
        fs,
        omega1,
        omega2,
        len: u32::try_from(n).map_err(|_| "too many samples".to_string())?,
        t0: t[0],
    };
    let mut out = vec![0u8; record_len(n)];
    write_record(&cfg, scale, &counts, &mut out).map_err(|e| e.to_string())?;
    Ok(out)
}

/// One harmonic-balance steady state at a given speed on one branch of the
/// response ([`solutions_at`]).
#[derive(Debug, Clone)]
pub struct BranchSolution {
    /// The converged solution (amplitudes, Newton report).
    pub solution: dualrub_core::Solution,
    /// Its probe-DOF coefficients.
    pub coefficients: ProbeCoefficients,
    /// Condensed coefficients (x_h, y_h) \[m\].
    pub u: Vec<f64>,
    /// Hill stability ([`crate::stability::analyse`]).
    pub stable: bool,
    /// Largest real part of the Hill exponents \[1/s\].
    pub max_exponent: f64,
}

/// Every steady state of `model` at `omega1` on the arc-length path of a
/// sweep over `from..=to` (the stable and the unstable branches of a
/// hysteresis loop alike), sorted by r_h: each crossing of ω1 = `omega1`
/// by a path segment is interpolated linearly in the condensed
/// coefficients and refined by Newton at exactly `omega1` (no linear
/// guess, no fallback: it stays on its branch); solutions closer than
/// 1e-9 relative in r_h are one.
pub fn solutions_at(
    model: &RotorModel,
    omega1: f64,
    from: f64,
    to: f64,
) -> Result<Vec<BranchSolution>, HostError> {
    use crate::continuation::{sweep, Silent, SweepSettings};
    let settings = SweepSettings::new(from, to).map_err(|e| HostError::InvalidOption {
        option: "--omega",
        message: e.to_string(),
    })?;
    let branch = sweep(model, &settings, &mut Silent);
    if !branch.termination.is_success() {
        return Err(HostError::Sweep {
            message: branch.termination.to_string(),
        });
    }
    let mut out: Vec<BranchSolution> = Vec::new();
    let mut ws = Box::new(Workspace64::new());
    for seg in branch.points.windows(2) {
        let (a, b) = (&seg[0], &seg[1]);
        if (a.omega1 - omega1) * (b.omega1 - omega1) > 0.0 || a.omega1 == b.omega1 {
            continue;
        }
        let t = (omega1 - a.omega1) / (b.omega1 - a.omega1);
        ws.prepare(model, omega1).map_err(map_solve(omega1))?;
        for (d, (x, y)) in ws.condensed_mut().iter_mut().zip(a.u.iter().zip(&b.u)) {
            *d = x + t * (y - x);
        }
        let sol = solve(
            model,
            &mut ws,
            omega1,
            Guess::Current,
            &NewtonOptions::default_for::<f64>(),
        )
        .map_err(map_solve(omega1))?;
        if out
            .iter()
            .any(|s| (s.solution.r_h - sol.r_h).abs() <= 1e-9 * sol.r_h)
        {
            continue;
        }
        let u = ws.condensed().to_vec();
        let st = crate::stability::analyse(model, omega1, &u)?;
        out.push(BranchSolution {
            solution: sol,
            coefficients: recover(&mut ws),
            u,
            stable: st.stable,
            max_exponent: st.max_exponent,
        });
    }
    out.sort_by(|x, y| x.solution.r_h.total_cmp(&y.solution.r_h));
    Ok(out)
}

fn map_solve(omega1: f64) -> impl Fn(dualrub_core::Error) -> HostError {
    move |error| HostError::Solve { omega1, error }
}

/// A probe record of the harmonic-balance steady state with coefficients
/// `c`: the signal synthesised from the coefficients ([`synthesize`],
/// t_n = `t0` + n / `fs`), quantised to i16 counts of `scale` metres like
/// [`probe_record_bytes`]. This is how a record on an unstable branch is
/// made: a time integration cannot stay there.
#[allow(clippy::too_many_arguments)]
pub fn synthesized_record_bytes(
    c: &ProbeCoefficients,
    omega1: f64,
    omega2: f64,
    fs: f64,
    n: usize,
    t0: f64,
    scale: f64,
) -> Result<Vec<u8>, String> {
    let x = synthesize(c, omega1, omega2, fs, n, t0);
    let t: Vec<f64> = (0..n).map(|k| t0 + k as f64 / fs).collect();
    probe_record_bytes(&t, &x, fs, omega1, omega2, n, scale)
}

/// The `t,x_l,y_l,x_h,y_h` CSV text of samples.
pub fn signal_csv(t: &[f64], x: &[[f64; CHANNELS]]) -> String {
    let mut s = String::with_capacity(x.len() * 96);
    s.push_str("t,x_l,y_l,x_h,y_h\n");
    for (tn, v) in t.iter().zip(x) {
        s.push_str(&format!(
            "{tn:.17e},{:.17e},{:.17e},{:.17e},{:.17e}\n",
            v[0], v[1], v[2], v[3]
        ));
    }
    s
}

/// The `k1,k2,dof,cos,sin` CSV text of coefficients (one row per harmonic
/// and probe DOF; for (0, 0) `cos` is the constant term and `sin` is 0).
pub fn coefficients_csv(c: &ProbeCoefficients) -> String {
    let mut s = String::from("k1,k2,dof,cos,sin\n");
    for (j, h) in <Nh5 as Dims>::SET.iter().enumerate() {
        for (ch, name) in CHANNEL_NAMES.iter().enumerate() {
            let (a, b) = if j == 0 {
                (c[ch][0], 0.0)
            } else {
                (c[ch][2 * j - 1], c[ch][2 * j])
            };
            s.push_str(&format!("{},{},{name},{a:.17e},{b:.17e}\n", h.k1, h.k2));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_and_errors() {
        let t = [0.0, 1e-4];
        let x = [[1e-4, -2e-5, 3.5e-5, 4e-6], [0.5, 0.25, -0.125, 1.0]];
        let f = parse_signal_csv(&signal_csv(&t, &x)).unwrap();
        assert_eq!(f.t.as_deref(), Some(&t[..]));
        assert_eq!(f.x, x);
        let f = parse_signal_csv("y_h,x_h,y_l,x_l\n4,3,2,1\n").unwrap();
        assert_eq!((f.t, f.x), (None, vec![[1.0, 2.0, 3.0, 4.0]]));
        let e = parse_signal_csv("x_l,y_l,x_h\n1,2,3\n").unwrap_err();
        assert!(e.contains("`y_h`"), "{e}");
        let e = parse_signal_csv("x_l,y_l,x_h,y_h\n1,2,3,abc\n").unwrap_err();
        assert!(e.contains("line 2") && e.contains("y_h"), "{e}");
        let e = parse_signal_csv("x_l,y_l,x_h,y_h\n1,2,3,NaN\n").unwrap_err();
        assert!(e.contains("not finite"), "{e}");
        assert!(parse_signal_csv("").is_err());
    }
}
