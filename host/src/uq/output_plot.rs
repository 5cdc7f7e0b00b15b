//! The paper-style figures of the UQ and ISM runs (Figs. 10–22): the
//! surrogate band, the polar sectors, ISM samples against the bounds, η
//! against speed, and their staging into an output set.

use crate::error::HostError;
use crate::output::OutputSet;
use crate::pai::{curve_name, PaiLayout, CURVES};
use crate::plot::{Color, LegendPosition, LinePlot, RefLine, Series};
use crate::uq::ism::{EtaReport, IsmResult};
use crate::uq::{Bounds, Polyline, UqResult};

/// Amplitudes are plotted in millimetres (the paper's unit).
const MM: f64 = 1e3;

/// Light red of the surrogate band.
const BAND: Color = Color::rgb(240, 130, 130);
/// The ρ-min bound (and the lower envelope): dark blue.
const RHO_MIN: Color = Color::rgb(20, 40, 150);
/// The ρ-max bound (and the upper envelope): red.
const RHO_MAX: Color = Color::rgb(214, 39, 40);

fn mm(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    pts.iter().map(|p| (p.0, p.1 * MM)).collect()
}

/// The band as filled polygons, one per polar sector: the lower bound
/// (ρ min) forward and the upper bound (ρ max) back, in mm. Between the two
/// radii of one sector the region is star-shaped about the sector's
/// origin, so the polygon is simple and steep flanks fill solidly.
pub fn band_series(l: &PaiLayout, lo: &[(f64, f64)], hi: &[(f64, f64)]) -> Series {
    let mut pts = Vec::with_capacity(2 * lo.len() + l.parts.len());
    for p in &l.parts {
        let r = p.offset..p.offset + p.samples;
        pts.extend(lo[r.clone()].iter().map(|q| (q.0, q.1 * MM)));
        pts.extend(hi[r].iter().rev().map(|q| (q.0, q.1 * MM)));
        pts.push((f64::NAN, f64::NAN));
    }
    Series::fill("surrogate range", pts, BAND)
}

/// The bounds as lower and upper envelopes in the (ω, r) plane: at angle
/// samples below the origin line (sin α < 0) the larger polar radius is
/// the *lower* amplitude, so the two are swapped there and "upper" stays
/// above "lower" in every sector.
pub fn envelopes(l: &PaiLayout, b: &Bounds) -> (Polyline, Polyline) {
    let (lo, hi) = b.cartesian(l);
    lo.into_iter()
        .zip(hi)
        .enumerate()
        .map(|(j, (a, c))| {
            if l.angle(j).1.sin() < 0.0 {
                (c, a)
            } else {
                (a, c)
            }
        })
        .unzip()
}

/// Fig. 13–21 style: red band = surrogate range, blue = deterministic
/// response, clearance line.
pub fn band_plot(res: &UqResult, k: usize, title: &str) -> LinePlot {
    let rotor = CURVES[k];
    let l = &res.nominal.layouts[k];
    let (lo, hi) = res.bounds[k].cartesian(l);
    let mut p = LinePlot::new(
        title,
        "LP speed omega1 [rad/s]",
        &format!("{} [mm]", curve_name(rotor)),
    );
    p.series.push(band_series(l, &lo, &hi));
    let det: Vec<(f64, f64)> = res
        .nominal
        .branch
        .points
        .iter()
        .map(|q| (q.omega1, if k == 0 { q.r_h } else { q.r_l }))
        .collect();
    p.series.push(Series::line(
        "deterministic response",
        mm(&det),
        Color::BLUE,
    ));
    // The rub is on the HP rotor: the clearance belongs on its plot only.
    if rotor == dualrub_core::envelope::Rotor::Hp {
        let delta = res.nominal.model.params().delta;
        p.hlines.push(RefLine::new(
            delta * MM,
            &format!("clearance {:.3} mm", delta * MM),
            Color::GREY,
        ));
    }
    // The verified error in the title (a legend entry would grow the
    // legend box over the data).
    if let Some(v) = &res.verification {
        let e = &v.rotors[k];
        // Short enough to fit the 1000 px width with the longest case
        // description (case 9); the sweep count and the relative error
        // are in uq.json and the text report.
        p.title = format!(
            "{}; verified: eta {:.3} %, |dr| {:.2} um",
            p.title,
            e.eta_max_percent,
            e.amplitude_max_m * 1e6,
        );
    }
    p.legend = LegendPosition::UpperLeft;
    p
}

/// Fig. 10 style: ρ against α in one sector (solid: the collocation
/// sample curves; dashed: the surrogate bounds).
pub fn polar_plot(res: &UqResult, k: usize, part: usize) -> LinePlot {
    let l = &res.nominal.layouts[k];
    let p = &l.parts[part];
    let range = p.offset..p.offset + p.samples;
    let alpha: Vec<f64> = range.clone().map(|j| l.angle(j).1).collect();
    let mut plot = LinePlot::new(
        &format!(
            "{}: polar sector {part} (origin {:.1} rad/s, r0 = {:.4} mm, A = {:.0e} rad/s/m)",
            curve_name(l.rotor),
            p.omega0,
            l.r0 * MM,
            l.a_scale
        ),
        "polar angle alpha [rad]",
        "polar radius rho [rad/s, scaled]",
    );
    for (i, s) in res.samples.iter().enumerate() {
        let pts: Vec<(f64, f64)> = alpha
            .iter()
            .zip(&s.rho[k][range.clone()])
            .map(|(a, r)| (*a, *r))
            .collect();
        let mut ser = Series::line(if i == 0 { "samples" } else { "" }, pts, Color::palette(0));
        ser.size = 1;
        plot.series.push(ser);
    }
    let b = &res.bounds[k];
    for (name, v, color) in [
        ("bound, rho min", &b.rho_lo, RHO_MIN),
        ("bound, rho max", &b.rho_hi, RHO_MAX),
    ] {
        let pts: Vec<(f64, f64)> = alpha
            .iter()
            .zip(&v[range.clone()])
            .map(|(a, r)| (*a, *r))
            .collect();
        let mut s = Series::dashed(name, pts, color);
        s.size = 3;
        plot.series.push(s);
    }
    plot.legend = LegendPosition::LowerRight;
    plot
}

/// Fig. 11/22 style: ISM sample curves (solid) and surrogate bounds
/// (dashed). Over stable solutions, the parts of the samples left out of
/// the envelope as unstable are drawn thin and grey, and the bounds are not
/// drawn where they have no stable solution.
pub fn ism_plot(res: &UqResult, ism: &IsmResult, k: usize, title: &str) -> LinePlot {
    let l = &res.nominal.layouts[k];
    let mut p = LinePlot::new(
        title,
        "LP speed omega1 [rad/s]",
        &format!("{} [mm]", curve_name(l.rotor)),
    );
    let nan = (f64::NAN, f64::NAN);
    let mut unstable_named = false;
    for (i, s) in ism.kept.iter().enumerate() {
        let pts = mm(&l.curve_points(&s.rho[k]));
        let u = |j: usize| s.unstable[k].as_ref().is_some_and(|u| u[j]);
        let stable: Vec<(f64, f64)> = (0..pts.len())
            .map(|j| if u(j) { nan } else { pts[j] })
            .collect();
        let mut ser = Series::line(
            if i == 0 { "ISM samples" } else { "" },
            stable,
            Color::palette(i % 10),
        );
        ser.size = 1;
        p.series.push(ser);
        if (0..pts.len()).any(u) {
            // With the neighbours of unstable points, so the piece joins
            // the stable ones.
            let part: Vec<(f64, f64)> = (0..pts.len())
                .map(|j| {
                    if u(j) || (j > 0 && u(j - 1)) || u((j + 1).min(pts.len() - 1)) {
                        pts[j]
                    } else {
                        nan
                    }
                })
                .collect();
            let name = if unstable_named {
                ""
            } else {
                "ISM samples, unstable (left out)"
            };
            unstable_named = true;
            let mut ser = Series::line(name, part, Color::rgb(175, 175, 175));
            ser.size = 1;
            p.series.push(ser);
        }
    }
    let (mut lower, mut upper) = envelopes(l, &res.bounds[k]);
    if let Some(m) = &res.stable {
        for (j, st) in m.stable[k].iter().enumerate() {
            if !st {
                lower[j] = nan;
                upper[j] = nan;
            }
        }
    }
    for (name, pts, color) in [
        ("surrogate lower bound", lower, RHO_MIN),
        ("surrogate upper bound", upper, RHO_MAX),
    ] {
        let mut s = Series::dashed(name, mm(&pts), color);
        s.size = 3;
        p.series.push(s);
    }
    if l.rotor == dualrub_core::envelope::Rotor::Hp {
        let delta = res.nominal.model.params().delta;
        p.hlines
            .push(RefLine::new(delta * MM, "clearance", Color::GREY));
    }
    p
}

/// Fig. 12 style: η of both bounds against the LP speed of each angle
/// sample (the ω of the nominal response there), in sample order, so the
/// curve follows the response through its folds.
pub fn eta_plot(res: &UqResult, eta: &[EtaReport; 2]) -> LinePlot {
    let over = if res.stable.is_some() {
        ", over stable solutions"
    } else {
        ""
    };
    let mut p = LinePlot::new(
        &format!("Error ratio of the surrogate bounds vs ISM (Eq. 53){over}"),
        "LP speed omega1 of the angle sample (nominal response) [rad/s]",
        "eta [%]",
    );
    for (i, e) in eta.iter().enumerate() {
        let l = &res.nominal.layouts[i];
        let omega: Vec<f64> = l
            .curve_points(&res.nominal.rho[i])
            .into_iter()
            .map(|q| q.0)
            .collect();
        for (j, (name, v)) in [("lower bound", &e.eta_lo), ("upper bound", &e.eta_hi)]
            .into_iter()
            .enumerate()
        {
            let pts: Vec<(f64, f64)> = omega.iter().zip(v).map(|(x, y)| (*x, *y)).collect();
            let mut s = Series::line(
                &format!("{} {name}", e.rotor),
                pts,
                Color::palette(2 * i + j),
            );
            s.size = 1;
            p.series.push(s);
        }
        // Stability-boundary angles (no η there, `ism::BoundaryReport`).
        let marks: Vec<(f64, f64)> = omega
            .iter()
            .zip(&e.on_boundary)
            .filter(|(_, b)| **b)
            .map(|(x, _)| (*x, 0.0))
            .collect();
        if !marks.is_empty() {
            let mut s = Series::markers(
                &format!(
                    "{}: {} stability-boundary angles (no eta)",
                    e.rotor,
                    marks.len()
                ),
                marks,
                [Color::rgb(110, 110, 110), Color::rgb(0, 0, 0)][i],
            );
            s.size = 4;
            p.series.push(s);
        }
    }
    p.legend = LegendPosition::UpperLeft;
    p
}

/// Stages `NAME.svg` and `NAME.png`.
pub fn stage_plot(files: &mut OutputSet, name: &str, plot: &LinePlot) -> Result<(), HostError> {
    files.stage(&format!("{name}.svg"), plot.svg_string()?.as_bytes())?;
    files.stage(&format!("{name}.png"), &plot.png_bytes()?)?;
    Ok(())
}

/// Stages the UQ figures: `uq_r_h`, `uq_r_l` (band plots) and
/// `uq_polar_r_h_<sector>` for every sector above r0 (Fig. 10).
pub fn stage_uq_plots(
    files: &mut OutputSet,
    res: &UqResult,
    title: &str,
) -> Result<Vec<String>, HostError> {
    let mut names = Vec::new();
    for (k, rotor) in CURVES.iter().enumerate() {
        let name = format!("uq_{}", curve_name(*rotor));
        stage_plot(
            files,
            &name,
            &band_plot(res, k, &format!("{title}: {}", curve_name(*rotor))),
        )?;
        names.push(name);
    }
    let l = &res.nominal.layouts[0];
    for (i, p) in l.parts.iter().enumerate() {
        if p.above {
            let name = format!("uq_polar_r_h_{i}");
            stage_plot(files, &name, &polar_plot(res, 0, i))?;
            names.push(name);
        }
    }
    Ok(names)
}
