//! The sweep figure: r_h and r_l (in mm) vs ω1 in path order, the clearance
//! line, folds marked and labelled.

use dualrub_core::RotorModel;

use crate::continuation::Branch;
use crate::error::HostError;
use crate::output::OutputSet;
use crate::plot::{Annotation, Color, LinePlot, RefLine, Series};
use crate::stability::Stability;

/// Amplitudes are plotted in millimetres (the paper's unit).
const MM: f64 = 1e3;

/// The sweep plot of a branch.
pub fn sweep_plot(model: &RotorModel, branch: &Branch) -> LinePlot {
    sweep_plot_with_stability(model, branch, None)
}

/// A polyline (NaN points break it).
type Curve = Vec<(f64, f64)>;

/// Splits a path curve at the stability verdicts: (stable part, unstable
/// part), each with NaN breaks; a segment is unstable when either end is,
/// so both parts meet at the boundary points.
fn split_by_stability(pts: &[(f64, f64)], stable: &[bool]) -> (Curve, Curve) {
    let nan = (f64::NAN, f64::NAN);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for i in 1..pts.len().min(stable.len()) {
        let seg_stable = stable[i - 1] && stable[i];
        let dst = if seg_stable { &mut a } else { &mut b };
        if dst.last() != Some(&pts[i - 1]) {
            if !dst.is_empty() {
                dst.push(nan);
            }
            dst.push(pts[i - 1]);
        }
        dst.push(pts[i]);
    }
    (a, b)
}

/// A lighter shade of `c` (half way to white), for unstable parts.
fn lighter(c: Color) -> Color {
    let l = |v: u8| ((v as u16 + 255) / 2) as u8;
    Color {
        r: l(c.r),
        g: l(c.g),
        b: l(c.b),
    }
}

/// The sweep plot with unstable parts (where `stability` says so) drawn
/// dashed and lighter, with their own legend entries.
pub fn sweep_plot_with_stability(
    model: &RotorModel,
    branch: &Branch,
    stability: Option<&[Stability]>,
) -> LinePlot {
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
    match stability {
        Some(st) if st.iter().any(|s| !s.stable) => {
            let flags: Vec<bool> = st.iter().map(|s| s.stable).collect();
            for (name, pts, c) in [
                ("r_h (HP rotor)", rh, Color::palette(0)),
                ("r_l (LP rotor)", rl, Color::palette(1)),
            ] {
                let (stable, unstable) = split_by_stability(&pts, &flags);
                plot.series.push(Series::line(name, stable, c));
                let label = format!("{} unstable", &name[..3]);
                plot.series
                    .push(Series::dashed(&label, unstable, lighter(c)));
            }
        }
        _ => {
            plot.series
                .push(Series::line("r_h (HP rotor)", rh, Color::palette(0)));
            plot.series
                .push(Series::line("r_l (LP rotor)", rl, Color::palette(1)));
        }
    }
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
    stage_plots_with_stability(files, model, branch, None)
}

/// [`stage_plots`] with unstable parts dashed and lighter.
pub fn stage_plots_with_stability(
    files: &mut OutputSet,
    model: &RotorModel,
    branch: &Branch,
    stability: Option<&[Stability]>,
) -> Result<(), HostError> {
    let plot = sweep_plot_with_stability(model, branch, stability);
    files.stage("sweep.svg", plot.svg_string()?.as_bytes())?;
    files.stage("sweep.png", &plot.png_bytes()?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unstable_parts_split_at_the_verdicts_and_meet_at_boundaries() {
        let pts: Vec<(f64, f64)> = (0..6).map(|i| (i as f64, 10.0 * i as f64)).collect();
        let flags = [true, true, false, false, true, true];
        let (s, u) = split_by_stability(&pts, &flags);
        // Stable: 0-1 and the break, then 4-5; unstable: 1..4 (the
        // segments touching an unstable point).
        assert_eq!(s.len(), 5);
        assert!(s[2].0.is_nan());
        assert_eq!((s[1], s[3]), (pts[1], pts[4]));
        assert_eq!(u, pts[1..=4].to_vec());
        assert_eq!(
            lighter(Color {
                r: 0,
                g: 255,
                b: 100
            })
            .g,
            255
        );
    }
}
