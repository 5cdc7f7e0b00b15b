//! The sweep figure: r_h and r_l (in mm) vs ω1 in path order, the clearance
//! line, folds marked and labelled.

use dualrub_core::RotorModel;

use crate::continuation::Branch;
use crate::error::HostError;
use crate::output::OutputSet;
use crate::plot::{Annotation, Color, LinePlot, RefLine, Series};

/// Amplitudes are plotted in millimetres (the paper's unit).
const MM: f64 = 1e3;

/// The sweep plot of a branch.
pub fn sweep_plot(model: &RotorModel, branch: &Branch) -> LinePlot {
    let mut plot = LinePlot::new(
        "Steady-state response (MHBM, arc-length continuation)",
        "LP speed omega1 [rad/s]",
        "amplitude [mm]",
    );
    let rh: Vec<(f64, f64)> = branch
        .points
        .iter()
        .map(|p| (p.omega1, p.r_h * MM))
        .collect();
    let rl: Vec<(f64, f64)> = branch
        .points
        .iter()
        .map(|p| (p.omega1, p.r_l * MM))
        .collect();
    plot.series
        .push(Series::line("r_h (HP rotor)", rh, Color::palette(0)));
    plot.series
        .push(Series::line("r_l (LP rotor)", rl, Color::palette(1)));
    let delta = model.params().delta;
    plot.hlines.push(RefLine::new(
        delta * MM,
        &format!("clearance {:.3} mm", delta * MM),
        Color::palette(3),
    ));
    if !branch.folds.is_empty() {
        let pts: Vec<(f64, f64)> = branch
            .folds
            .iter()
            .map(|f| (f.omega1, f.r_h * MM))
            .collect();
        plot.series
            .push(Series::markers("folds", pts, Color::palette(2)));
        for (i, f) in branch.folds.iter().enumerate() {
            let mut a = Annotation::new(
                f.omega1,
                f.r_h * MM,
                &format!("{:.1}", f.omega1),
                Color::palette(2),
            );
            // Alternate label sides so neighbouring folds stay readable.
            if i % 2 == 1 {
                a.offset = (-9, -6);
            }
            plot.annotations.push(a);
        }
    }
    plot
}

/// Stages `sweep.svg` and `sweep.png`.
pub fn stage_plots(
    files: &mut OutputSet,
    model: &RotorModel,
    branch: &Branch,
) -> Result<(), HostError> {
    let plot = sweep_plot(model, branch);
    files.stage("sweep.svg", plot.svg_string()?.as_bytes())?;
    files.stage("sweep.png", &plot.png_bytes()?)?;
    Ok(())
}
