//! The Campbell plot: tracks, excitation lines and critical speeds.

use super::{Campbell, Excitation, Whirl};
use crate::plot::{Annotation, Color, LinePlot, Series};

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
