//! Orbit and spectrum plots of `dualrub simulate --out` (from the time
//! history and its `measure`) and `dualrub solve --out` (from the harmonic
//! balance coefficients).

use dualrub_core::layout::{Dims, Nh5};

use crate::measure::ProbeCoefficients;
use crate::plot::{Color, LinePlot, Series};

/// Orbits (x, y in mm) of both rotors from samples `[x_l, y_l, x_h, y_h]`,
/// with the clearance circle δ around the origin.
pub fn orbit_plot(title: &str, x: &[[f64; 4]], delta: f64) -> LinePlot {
    let mut p = LinePlot::new(title, "x [mm]", "y [mm]");
    let lp = x.iter().map(|s| (s[0] * 1e3, s[1] * 1e3)).collect();
    let hp = x.iter().map(|s| (s[2] * 1e3, s[3] * 1e3)).collect();
    p.series
        .push(Series::line("LP rotor (x_l, y_l)", lp, Color::palette(1)));
    p.series
        .push(Series::line("HP rotor (x_h, y_h)", hp, Color::palette(0)));
    let circle = (0..=360)
        .map(|i| {
            let a = (i as f64).to_radians();
            (delta * 1e3 * a.cos(), delta * 1e3 * a.sin())
        })
        .collect();
    p.series
        .push(Series::dashed("clearance delta", circle, Color::palette(3)));
    p.size = (800, 800);
    p
}

/// Samples of the orbit of coefficients `c` over `periods` LP revolutions
/// (τ1 = ω1 t, τ2 = λ ω1 t), 200 points per revolution.
pub fn orbit_samples(c: &ProbeCoefficients, lambda: f64, periods: usize) -> Vec<[f64; 4]> {
    let n = 200 * periods;
    (0..=n)
        .map(|k| {
            let t1 = 2.0 * std::f64::consts::PI * k as f64 / 200.0;
            let mut v = [0.0; 4];
            for (ch, cc) in c.iter().enumerate() {
                v[ch] = cc[0];
                for (j, h) in <Nh5 as Dims>::SET.iter().enumerate().skip(1) {
                    let th = (h.k1 as f64 + h.k2 as f64 * lambda) * t1;
                    v[ch] += cc[2 * j - 1] * th.cos() + cc[2 * j] * th.sin();
                }
            }
            v
        })
        .collect()
}

/// Line spectrum of the HP probes: log10 of the amplitude \[m\] of every
/// harmonic k1 ω1 + k2 ω2 of the set (x_h and y_h), vs its frequency in
/// multiples of ω1. Tones below 1e-12 m are left out.
pub fn spectrum_plot(title: &str, c: &ProbeCoefficients, lambda: f64) -> LinePlot {
    let mut p = LinePlot::new(title, "frequency / omega1", "log10 amplitude [m]");
    for (k, (ch, name)) in [(2usize, "x_h"), (3, "y_h")].into_iter().enumerate() {
        let mut pts = Vec::new();
        for (j, h) in <Nh5 as Dims>::SET.iter().enumerate().skip(1) {
            let a = c[ch][2 * j - 1].hypot(c[ch][2 * j]);
            if a > 1e-12 {
                pts.push((h.k1 as f64 + h.k2 as f64 * lambda, a.log10()));
            }
        }
        p.series.push(Series::markers(name, pts, Color::palette(k)));
    }
    p
}
