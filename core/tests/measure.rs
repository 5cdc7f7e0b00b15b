//! `measure` on synthetic probe signals with known off-bin tones: every
//! coefficient of the harmonic set, the orbit maximum and its bias bound,
//! the rub indicator, noise, and bad input.

use dualrub_core::layout::{Dims, Harmonic};
use dualrub_core::measure::{window, Config, Measure, MeasureError, CHANNELS};
use dualrub_core::Nh5;
use std::f64::consts::PI;

/// Deterministic xorshift64* generator (uniform in [0, 1)).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

/// A signal: per channel and harmonic (a, b) such that the channel is
/// Σ a cos(ω t) + b sin(ω t) (a0 for the constant term).
struct Signal {
    omega1: f64,
    omega2: f64,
    coef: Vec<[(f64, f64); CHANNELS]>,
}

impl Signal {
    fn value(&self, t: f64) -> [f64; CHANNELS] {
        let mut v = [0.0; CHANNELS];
        for (h, c) in <Nh5 as Dims>::SET.iter().zip(&self.coef) {
            let w = h.k1 as f64 * self.omega1 + h.k2 as f64 * self.omega2;
            let (s, co) = (w * t).sin_cos();
            for ch in 0..CHANNELS {
                v[ch] += c[ch].0 * co + c[ch].1 * s;
            }
        }
        v
    }
    fn frequency(&self, h: Harmonic) -> f64 {
        h.k1 as f64 * self.omega1 + h.k2 as f64 * self.omega2
    }
}

/// Tones on every harmonic: fundamentals ~1e-4 m, combination tones
/// 1e-6..1e-5 m (a factor ≤ 100 below), random phases, a static sag.
fn rub_like(omega1: f64, lambda: f64, rng: &mut Rng, combination: bool) -> Signal {
    let mut coef = Vec::new();
    for h in <Nh5 as Dims>::SET {
        let mut c = [(0.0, 0.0); CHANNELS];
        for (ch, cc) in c.iter_mut().enumerate() {
            let amp = match (h.k1, h.k2) {
                (0, 0) => {
                    *cc = (-2e-5 * (1.0 + ch as f64), 0.0);
                    continue;
                }
                (1, 0) | (0, 1) => 1e-4 * (0.5 + rng.uniform()),
                _ if combination => 1e-6 * (1.0 + 9.0 * rng.uniform()),
                _ => 0.0,
            };
            let ph = 2.0 * PI * rng.uniform();
            *cc = (amp * ph.cos(), amp * ph.sin());
        }
        coef.push(c);
    }
    Signal {
        omega1,
        omega2: lambda * omega1,
        coef,
    }
}

/// The rub indicator of the known amplitudes.
fn known_indicator(sig: &Signal) -> f64 {
    let (mut fund, mut comb) = (0.0, 0.0);
    for (j, h) in <Nh5 as Dims>::SET.iter().enumerate().skip(1) {
        for ch in 2..4 {
            let (a, b) = sig.coef[j][ch];
            if matches!((h.k1, h.k2), (1, 0) | (0, 1)) {
                fund += a * a + b * b;
            } else {
                comb += a * a + b * b;
            }
        }
    }
    comb / fund
}

fn run(sig: &Signal, cfg: Config, noise: f64, rng: &mut Rng) -> Box<Measure<Nh5>> {
    let mut m = Box::new(Measure::<Nh5>::new());
    m.start(cfg).unwrap();
    for n in 0..cfg.len {
        let mut s = sig.value(cfg.t0 + n as f64 / cfg.fs);
        for v in s.iter_mut() {
            *v += noise * rng.normal();
        }
        m.push(s).unwrap();
    }
    m
}

fn cfg(sig: &Signal, fs: f64, len: u32, t0: f64) -> Config {
    Config {
        fs,
        omega1: sig.omega1,
        omega2: sig.omega2,
        len,
        t0,
    }
}

#[test]
fn off_bin_tones_within_1e_6_relative_without_noise() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    // λ = 6/5 (closest tones ω1/5 apart) and an irrational λ; speeds inside
    // both rub bands and below; t0 ≠ 0 so that phases refer to t = 0.
    for &(omega1, lambda, fs, len) in &[
        (1065.0, 1.2, 10_000.0, 16_384u32),
        (890.3, 1.2, 10_000.0, 16_384),
        (600.0, 1.2, 8_000.0, 16_384),
        (1100.0, 1.2 + 0.01 * 2f64.sqrt(), 12_500.0, 20_000),
    ] {
        let sig = rub_like(omega1, lambda, &mut rng, true);
        let c = cfg(&sig, fs, len, 0.4137);
        let m = run(&sig, c, 0.0, &mut rng);
        let s = m.finish().unwrap();
        // Tones fall between bins: (k·ω) N/(2π fs) is not an integer.
        let bin = sig.frequency(Harmonic { k1: 1, k2: 0 }) * len as f64 / (2.0 * PI * fs);
        assert!((bin - bin.round()).abs() > 0.05, "{bin}");
        let mut worst = 0.0f64;
        for (j, h) in <Nh5 as Dims>::SET.iter().enumerate() {
            for ch in 0..CHANNELS {
                let (a, b) = sig.coef[j][ch];
                let (ma, mb) = m.coefficients(j, ch).unwrap();
                let amp = a.hypot(b);
                let err = (ma - a).hypot(mb - b) / amp;
                worst = worst.max(err);
                // Leakage of ≤ 1.1e-3 m of other tones at ≥ 20 bins plus
                // rounding: far below 1e-6 of the smallest tone (1e-6 m).
                assert!(
                    err < 1e-6,
                    "w {omega1} k ({},{}) ch {ch}: {err:e}",
                    h.k1,
                    h.k2
                );
                if j > 0 {
                    let (ma, mp) = m.amplitude_phase(j, ch).unwrap();
                    let phase = (-b).atan2(a);
                    assert!((ma - amp).abs() < 1e-6 * amp);
                    let dp = (mp - phase + PI).rem_euclid(2.0 * PI) - PI;
                    assert!(dp.abs() < 2e-6, "{dp}");
                }
            }
        }
        // The rub indicator from the known amplitudes.
        assert!((s.rub_indicator / known_indicator(&sig) - 1.0).abs() < 2e-6);
        assert!(s.min_separation_bins >= window::MIN_SEPARATION_BINS);
        println!(
            "omega1 {omega1} lambda {lambda:.5}: worst rel error {worst:.2e}, min separation {:.1} bins, leakage bound {:.1e}, indicator {:.3e}",
            s.min_separation_bins, s.leakage, s.rub_indicator
        );
    }
}

#[test]
fn healthy_signal_has_a_vanishing_indicator() {
    let mut rng = Rng(7);
    let sig = rub_like(1065.0, 1.2, &mut rng, false);
    let m = run(&sig, cfg(&sig, 10_000.0, 16_384, 0.0), 0.0, &mut rng);
    let s = m.finish().unwrap();
    // Only leakage of the fundamentals (bound 1e-13 at 55 bins), squared.
    assert!(s.rub_indicator < 1e-20, "{:e}", s.rub_indicator);
}

#[test]
fn noise_stays_within_the_stated_bound() {
    let mut rng = Rng(0xDEAD_BEEF);
    let sig = rub_like(1065.0, 1.2, &mut rng, true);
    let sigma = 1e-6; // 1 % of the fundamentals
    let c = cfg(&sig, 10_000.0, 16_384, 0.25);
    let m = run(&sig, c, sigma, &mut rng);
    let s = m.finish().unwrap();
    // Predicted standard deviation of each of a, b (white noise).
    let sd = sigma * s.noise_gain;
    assert!((s.noise_gain / (2.0 * window::NOISE_BANDWIDTH / 16_384.0).sqrt() - 1.0).abs() < 1e-3);
    let (mut sum2, mut count) = (0.0, 0usize);
    for j in 1..<Nh5 as Dims>::SET.len() {
        for ch in 0..CHANNELS {
            let (a, b) = sig.coef[j][ch];
            let (ma, mb) = m.coefficients(j, ch).unwrap();
            // Stated bound: 5 standard deviations per coefficient (248
            // coefficients: P(any beyond) ≈ 1.4e-4; fixed seed).
            assert!((ma - a).abs() < 5.0 * sd && (mb - b).abs() < 5.0 * sd);
            sum2 += (ma - a).powi(2) + (mb - b).powi(2);
            count += 2;
        }
    }
    // The empirical spread matches the predicted one (248 samples: ±4.5 %
    // standard error; 3 of them allowed).
    let ratio = (sum2 / count as f64).sqrt() / sd;
    assert!((0.85..1.15).contains(&ratio), "{ratio}");
    // The residual variance estimates σ (16 384 samples: ±0.6 % standard
    // error), and the noise-corrected indicator is nearer the truth.
    for ch in 0..CHANNELS {
        assert!(
            (s.noise_sigma[ch] / sigma - 1.0).abs() < 0.03,
            "{:?}",
            s.noise_sigma
        );
    }
    let truth = known_indicator(&sig);
    assert!(
        (s.rub_indicator - truth).abs() < (s.rub_indicator_raw - truth).abs(),
        "corrected {:e}, raw {:e}, truth {truth:e}",
        s.rub_indicator,
        s.rub_indicator_raw
    );
    println!("noise sigma {sigma:e}: predicted sd {sd:.3e}, measured/predicted {ratio:.3}");
}

/// The window's true orbit maxima of the continuous signal: 64 sub-steps per
/// sample interval, then golden-section refinement around the best.
fn true_maxima(sig: &Signal, c: &Config) -> [f64; 2] {
    let r2 = |t: f64, r: usize| {
        let v = sig.value(t);
        v[2 * r].powi(2) + v[2 * r + 1].powi(2)
    };
    let mut out = [0.0; 2];
    let h = 1.0 / c.fs;
    for (r, o) in out.iter_mut().enumerate() {
        let (mut best, mut tb) = (0.0, c.t0);
        for n in 0..(c.len - 1) * 64 + 1 {
            let t = c.t0 + n as f64 * h / 64.0;
            let v = r2(t, r);
            if v > best {
                best = v;
                tb = t;
            }
        }
        let (mut a, mut b) = ((tb - h / 64.0).max(c.t0), tb + h / 64.0);
        let end = c.t0 + (c.len - 1) as f64 * h;
        b = b.min(end);
        for _ in 0..80 {
            let m1 = a + (b - a) * 0.382;
            let m2 = a + (b - a) * 0.618;
            if r2(m1, r) > r2(m2, r) {
                b = m2;
            } else {
                a = m1;
            }
        }
        *o = best.max(r2(0.5 * (a + b), r)).sqrt();
    }
    out
}

#[test]
fn orbit_maximum_within_its_stated_bias() {
    let mut rng = Rng(42);
    for &(omega1, fs) in &[(1065.0, 2_500.0), (900.0, 4_000.0), (1100.0, 20_000.0)] {
        let sig = rub_like(omega1, 1.2, &mut rng, true);
        let c = cfg(&sig, fs, 8_192, 0.1);
        let m = run(&sig, c, 0.0, &mut rng);
        let s = m.finish().unwrap();
        let truth = true_maxima(&sig, &c);
        for (r, (&meas, &t)) in [s.r_l, s.r_h].iter().zip(&truth).enumerate() {
            let short = t - meas;
            // Never above the truth (1e-18 m: rounding of r²), never short
            // by more than the stated bias bound.
            assert!(short >= -1e-18, "rotor {r}: {meas} > {t}");
            assert!(
                short <= s.r_bias[r],
                "rotor {r}: short {short:e} > bias {:e}",
                s.r_bias[r]
            );
            println!(
                "omega1 {omega1} fs {fs}: rotor {r} r = {meas:.6e}, true {t:.6e}, short {short:.2e}, stated bias {:.2e}",
                s.r_bias[r]
            );
        }
    }
}

#[test]
fn bad_input_is_an_error_never_a_panic() {
    let good = Config {
        fs: 10_000.0,
        omega1: 1000.0,
        omega2: 1200.0,
        len: 16_384,
        t0: 0.0,
    };
    let mut m = Box::new(Measure::<Nh5>::new());
    assert_eq!(m.push([0.0; 4]), Err(MeasureError::NotStarted));
    assert_eq!(m.finish(), Err(MeasureError::NotStarted));
    for (c, name) in [
        (Config { fs: 0.0, ..good }, "fs"),
        (
            Config {
                fs: f64::NAN,
                ..good
            },
            "fs",
        ),
        (
            Config {
                omega1: -1.0,
                ..good
            },
            "omega1",
        ),
        (
            Config {
                omega2: f64::INFINITY,
                ..good
            },
            "omega2",
        ),
        (Config { len: 10, ..good }, "len"),
        (
            Config {
                t0: f64::NAN,
                ..good
            },
            "t0",
        ),
    ] {
        match m.start(c) {
            Err(MeasureError::InvalidConfig { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    assert!(matches!(
        m.start(Config {
            omega2: 1000.0,
            ..good
        }),
        Err(MeasureError::SpeedRatio { .. })
    ));
    assert!(matches!(
        m.start(Config {
            omega2: 1600.0,
            ..good
        }),
        Err(MeasureError::SpeedRatio { .. })
    ));
    // 6 ω1 = 6000 rad/s above π · 1 kHz.
    assert!(matches!(
        m.start(Config { fs: 1000.0, ..good }),
        Err(MeasureError::AboveNyquist { .. })
    ));
    // 256 samples at 10 kHz: ω1/5 = 200 rad/s is 0.8 bins.
    match m.start(Config { len: 256, ..good }) {
        Err(MeasureError::TonesTooClose { bins, .. }) => assert!((bins - 0.815).abs() < 1e-3),
        other => panic!("{other:?}"),
    }
    m.start(Config {
        len: 64,
        fs: 1e5,
        ..good
    })
    .ok();
    let c = Config {
        len: 2048,
        fs: 2000.0,
        omega1: 1000.0,
        omega2: 1200.0,
        t0: 0.0,
    };
    m.start(c).unwrap();
    assert_eq!(
        m.push([0.0, f64::NAN, 0.0, 0.0]),
        Err(MeasureError::NonFiniteSample {
            index: 0,
            channel: 1
        })
    );
    for _ in 0..100 {
        m.push([1e-4; 4]).unwrap();
    }
    assert_eq!(
        m.finish(),
        Err(MeasureError::Incomplete {
            expected: 2048,
            found: 100
        })
    );
    for _ in 100..2048 {
        m.push([1e-4; 4]).unwrap();
    }
    assert_eq!(
        m.push([0.0; 4]),
        Err(MeasureError::WindowFull { len: 2048 })
    );
    let s = m.finish().unwrap();
    // A constant signal: mean exact; every tone only its leakage.
    assert!((m.coefficients(0, 3).unwrap().0 - 1e-4).abs() < 1e-18);
    for j in 1..31 {
        let (a, _) = m.amplitude_phase(j, 3).unwrap();
        assert!(a <= 2.0 * s.leakage * 1e-4 + 1e-19, "{j}: {a:e}");
    }
    assert!(m.coefficients(31, 0).is_none() && m.coefficients(0, 4).is_none());
    assert!(MeasureError::InvalidConfig {
        name: "fs",
        value: 0.0
    }
    .to_string()
    .contains("`fs` = 0"));
}
