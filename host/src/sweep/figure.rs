//! The sweep figure: r_h and r_l (in mm) vs ω1 in path order, the
//! clearance line (HP rotor), the folds marked on both rotors, and below
//! the full view one zoom panel per rotor for every hysteresis loop (a
//! loop is only a few rad/s wide: invisible at full scale).
//!
//! Each rotor's curve is built by [`rotor_series`], so a styling of parts
//! of the path (for example unstable parts dashed) has one place to go.

use dualrub_core::RotorModel;

use crate::continuation::{Branch, BranchPoint, FoldKind};
use crate::error::HostError;
use crate::output::OutputSet;
use crate::plot::{Annotation, Color, Figure, LegendPosition, LinePlot, RefLine, Series, ZoomBox};
use crate::stability::Stability;

/// Amplitudes are plotted in millimetres (the paper's unit).
const MM: f64 = 1e3;

/// Colour of the HP rotor's curve.
const HP: Color = Color::rgb(31, 119, 180);
/// Colour of the LP rotor's curve.
const LP: Color = Color::rgb(255, 127, 14);
/// Colour of the fold markers.
const FOLD: Color = Color::rgb(44, 160, 44);
/// Colour of the zoom boxes.
const ZOOM: Color = Color::rgb(90, 90, 90);

/// The two rotors of a sweep figure: the core's rotor identifier.
pub use dualrub_core::envelope::Rotor;

/// What a sweep figure draws of each rotor.
pub trait RotorCurve {
    /// The amplitude of this rotor at a path point \[m\].
    fn amplitude(self, p: &BranchPoint) -> f64;
    /// The amplitude of this rotor at a fold \[m\].
    fn fold_amplitude(self, f: &crate::continuation::Fold) -> f64;
    /// The legend name, `"r_h (HP rotor)"` or `"r_l (LP rotor)"`.
    fn label(self) -> &'static str;
    /// The curve colour.
    fn color(self) -> Color;
}

impl RotorCurve for Rotor {
    fn amplitude(self, p: &BranchPoint) -> f64 {
        match self {
            Rotor::Hp => p.r_h,
            Rotor::Lp => p.r_l,
        }
    }

    fn fold_amplitude(self, f: &crate::continuation::Fold) -> f64 {
        match self {
            Rotor::Hp => f.r_h,
            Rotor::Lp => f.r_l,
        }
    }

    fn label(self) -> &'static str {
        match self {
            Rotor::Hp => "r_h (HP rotor)",
            Rotor::Lp => "r_l (LP rotor)",
        }
    }

    fn color(self) -> Color {
        match self {
            Rotor::Hp => HP,
            Rotor::Lp => LP,
        }
    }
}

/// The curve of one rotor (mm vs rad/s, path order) as plot series; the
/// first carries the legend name. With `stability`, the unstable parts
/// (where it says so) are a second, dashed and lighter series named
/// "r_h unstable" / "r_l unstable".
pub fn rotor_series(branch: &Branch, rotor: Rotor, stability: Option<&[Stability]>) -> Vec<Series> {
    let pts: Vec<(f64, f64)> = branch
        .points
        .iter()
        .map(|p| (p.omega1, rotor.amplitude(p) * MM))
        .collect();
    match stability {
        Some(st) if st.iter().any(|s| !s.stable) => {
            let flags: Vec<bool> = st.iter().map(|s| s.stable).collect();
            let (stable, unstable) = split_by_stability(&pts, &flags);
            let short = match rotor {
                Rotor::Hp => "r_h",
                Rotor::Lp => "r_l",
            };
            vec![
                Series::line(rotor.label(), stable, rotor.color()),
                Series::dashed(
                    &format!("{short} unstable"),
                    unstable,
                    lighter(rotor.color()),
                ),
            ]
        }
        _ => vec![Series::line(rotor.label(), pts, rotor.color())],
    }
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

/// The hysteresis loops of a branch: consecutive folds turning opposite
/// ways, as (lower, upper) LP speed [rad/s] and the indices of the two
/// folds in `branch.folds`.
pub fn hysteresis_loops(branch: &Branch) -> Vec<((f64, f64), (usize, usize))> {
    let f = &branch.folds;
    let mut out = Vec::new();
    let mut i = 0;
    while i + 1 < f.len() {
        if f[i].kind != f[i + 1].kind {
            let (a, b) = (f[i].omega1, f[i + 1].omega1);
            out.push(((a.min(b), a.max(b)), (i, i + 1)));
            i += 2;
        } else {
            i += 1;
        }
    }
    out
}

/// The x window of a loop's zoom: the loop plus 75 % of its width on each
/// side (at least 1 rad/s).
pub fn zoom_window((lo, hi): (f64, f64)) -> (f64, f64) {
    let pad = (0.75 * (hi - lo)).max(1.0);
    (lo - pad, hi + pad)
}

/// The y range (mm) of `rotor` over the path points with ω1 in `window`
/// and the folds there, padded by 8 %.
fn zoom_y(branch: &Branch, rotor: Rotor, (a, b): (f64, f64)) -> (f64, f64) {
    let ys = branch
        .points
        .iter()
        .filter(|p| p.omega1 >= a && p.omega1 <= b)
        .map(|p| rotor.amplitude(p) * MM)
        .chain(
            branch
                .folds
                .iter()
                .filter(|f| f.omega1 >= a && f.omega1 <= b)
                .map(|f| rotor.fold_amplitude(f) * MM),
        );
    let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), y| {
        (l.min(y), h.max(y))
    });
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        return (lo - 1e-3, hi + 1e-3);
    }
    let d = 0.08 * (hi - lo);
    (lo - d, hi + d)
}

fn fold_markers(branch: &Branch, rotor: Rotor, name: &str) -> Series {
    let pts = branch
        .folds
        .iter()
        .map(|f| (f.omega1, rotor.fold_amplitude(f) * MM))
        .collect();
    Series::markers(name, pts, FOLD)
}

fn clearance(model: &RotorModel) -> RefLine {
    let delta = model.params().delta;
    RefLine::new(
        delta * MM,
        &format!("clearance δ = {:.3} mm (HP rotor)", delta * MM),
        Color::palette(3),
    )
}

/// The full-range plot of a branch (both rotors, clearance, folds on both
/// curves, a labelled box around every zoomed loop); with `stability`,
/// unstable parts dashed and lighter.
pub fn sweep_plot(
    model: &RotorModel,
    branch: &Branch,
    stability: Option<&[Stability]>,
) -> LinePlot {
    let mut plot = LinePlot::new(
        "Steady-state response (MHBM, arc-length continuation)",
        "LP speed omega1 [rad/s]",
        "amplitude [mm]",
    );
    plot.series
        .extend(rotor_series(branch, Rotor::Hp, stability));
    plot.series
        .extend(rotor_series(branch, Rotor::Lp, stability));
    plot.hlines.push(clearance(model));
    if !branch.folds.is_empty() {
        plot.series.push(fold_markers(branch, Rotor::Hp, "folds"));
        plot.series.push(fold_markers(branch, Rotor::Lp, ""));
    }
    for (i, (span, _)) in hysteresis_loops(branch).into_iter().enumerate() {
        // One box over both rotors' zoom ranges, labelled with both panels.
        let w = zoom_window(span);
        let (h, l) = (zoom_y(branch, Rotor::Hp, w), zoom_y(branch, Rotor::Lp, w));
        plot.zoom_boxes.push(ZoomBox {
            rect: (w, (h.0.min(l.0), h.1.max(l.1))),
            label: format!("{}, {}", panel_label(i, 0), panel_label(i, 1)),
            color: ZOOM,
        });
    }
    plot.legend = LegendPosition::UpperLeft;
    plot
}

/// "A", "B", … for loop `i`, rotor `j` (two panels per loop).
fn panel_label(i: usize, j: usize) -> String {
    let n = 2 * i + j;
    char::from_u32('A' as u32 + (n % 26) as u32)
        .map(String::from)
        .unwrap_or_default()
}

/// The zoom panel of loop `i` for one rotor; with `stability`, unstable
/// parts dashed and lighter.
pub fn zoom_panel(
    model: &RotorModel,
    branch: &Branch,
    i: usize,
    rotor: Rotor,
    stability: Option<&[Stability]>,
) -> Option<LinePlot> {
    let loops = hysteresis_loops(branch);
    let &((lo, hi), (fa, fb)) = loops.get(i)?;
    let j = usize::from(rotor == Rotor::Lp);
    let w = zoom_window((lo, hi));
    let mut p = LinePlot::new(
        &format!(
            "{}: {}, hysteresis loop {:.1}–{:.1} rad/s",
            panel_label(i, j),
            match rotor {
                Rotor::Hp => "r_h",
                Rotor::Lp => "r_l",
            },
            lo,
            hi
        ),
        "LP speed omega1 [rad/s]",
        &format!("{} [mm]", if rotor == Rotor::Hp { "r_h" } else { "r_l" }),
    );
    p.title_size = 18;
    p.x_range = Some(w);
    p.y_range = Some(zoom_y(branch, rotor, w));
    p.series.extend(rotor_series(branch, rotor, stability));
    if rotor == Rotor::Hp {
        let mut c = clearance(model);
        c.label = format!("δ = {:.3} mm", model.params().delta * MM);
        p.hlines.push(c);
    }
    p.series.push(fold_markers(branch, rotor, "folds"));
    for k in [fa, fb] {
        let f = &branch.folds[k];
        let mut a = Annotation::new(
            f.omega1,
            rotor.fold_amplitude(f) * MM,
            &format!("{:.2}", f.omega1),
            FOLD,
        );
        // Turning back: the right end of the loop, label to the right.
        a.offset = match f.kind {
            FoldKind::TurnsBack => (8, -6),
            FoldKind::TurnsForward => (-8, 6),
        };
        p.annotations.push(a);
    }
    p.legend = LegendPosition::UpperRight;
    Some(p)
}

/// The figure: the full view on top, the zoom panels (r_h, r_l) of every
/// hysteresis loop below, one loop per row; with `stability`, unstable
/// parts dashed and lighter.
pub fn sweep_figure(
    model: &RotorModel,
    branch: &Branch,
    stability: Option<&[Stability]>,
) -> Figure {
    let mut fig = Figure::new(sweep_plot(model, branch, stability));
    for i in 0..hysteresis_loops(branch).len() {
        for rotor in [Rotor::Hp, Rotor::Lp] {
            fig.panels
                .extend(zoom_panel(model, branch, i, rotor, stability));
        }
    }
    fig.columns = 2;
    fig
}

/// Stages `sweep.svg` and `sweep.png`; with `stability`, unstable parts
/// dashed and lighter.
pub fn stage_plots(
    files: &mut OutputSet,
    model: &RotorModel,
    branch: &Branch,
    stability: Option<&[Stability]>,
) -> Result<(), HostError> {
    let fig = sweep_figure(model, branch, stability);
    files.stage("sweep.svg", fig.svg_string()?.as_bytes())?;
    files.stage("sweep.png", &fig.png_bytes()?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuation::{sweep, Silent, SweepSettings};

    fn reference() -> (RotorModel, Branch) {
        let model = RotorModel::reference();
        let settings = SweepSettings::new(0.0, 1500.0).unwrap();
        let b = sweep(&model, &settings, &mut Silent);
        assert!(b.termination.is_success());
        (model, b)
    }

    /// Local maxima of ω1 along the path (turning back), found from the
    /// path points alone, not from `branch.folds`.
    fn turning_points(b: &Branch) -> Vec<f64> {
        b.points
            .windows(3)
            .filter(|w| w[1].omega1 > w[0].omega1 && w[1].omega1 >= w[2].omega1)
            .map(|w| w[1].omega1)
            .collect()
    }

    #[test]
    fn one_zoom_panel_per_rotor_and_hysteresis_loop() {
        let (model, b) = reference();
        let loops = hysteresis_loops(&b);
        // Independent count: every loop has one turn back in path order.
        assert_eq!(loops.len(), turning_points(&b).len());
        assert_eq!(loops.len(), 1, "the reference rotor's second peak");
        let ((lo, hi), _) = loops[0];
        // The published run: 1107.716 .. 1114.238 rad/s (README).
        assert!((lo - 1107.716).abs() < 0.01 && (hi - 1114.238).abs() < 0.01);
        let fig = sweep_figure(&model, &b, None);
        assert_eq!(fig.panels.len(), 2 * loops.len());
        for (panel, rotor) in fig.panels.iter().zip([Rotor::Hp, Rotor::Lp]) {
            let (x0, x1) = panel.x_range.unwrap();
            let (y0, y1) = panel.y_range.unwrap();
            // The loop fills the panel: 6.5 rad/s of a ≤ 20 rad/s window.
            assert!(x0 < lo && hi < x1 && x1 - x0 < 20.0, "{x0} {x1}");
            for f in &b.folds {
                let y = rotor.fold_amplitude(f) * MM;
                assert!(y > y0 && y < y1, "{y} in {y0}..{y1}");
            }
            // The rub is on the HP rotor: no clearance line on r_l.
            assert_eq!(panel.hlines.len(), usize::from(rotor == Rotor::Hp));
            // Fold labels placed off the curve and inside the panel.
            let lay = panel.layout_in((500, 460)).unwrap();
            assert_eq!(lay.labels.len(), 2);
            for l in lay.labels.iter().flatten() {
                assert_eq!(l.hits, 0, "{l:?}");
            }
            assert_eq!(lay.legend_hits, 0);
        }
        // Fold markers on both rotors in the full view.
        let main = &fig.main;
        let markers: Vec<&(f64, f64)> = main
            .series
            .iter()
            .filter(|s| s.style == crate::plot::Style::Markers)
            .flat_map(|s| &s.points)
            .collect();
        for f in &b.folds {
            for y in [f.r_h * MM, f.r_l * MM] {
                assert!(markers.iter().any(|p| p.0 == f.omega1 && p.1 == y));
            }
        }
        assert_eq!(main.zoom_boxes.len(), loops.len());
    }

    #[test]
    fn sweep_figure_legends_and_labels_cover_no_data() {
        let (model, b) = reference();
        let fig = sweep_figure(&model, &b, None);
        let layouts = fig.layouts().unwrap();
        let plots: Vec<&LinePlot> = std::iter::once(&fig.main).chain(&fig.panels).collect();
        for ((p, lay), (_, size)) in plots.iter().zip(&layouts).zip(fig.areas()) {
            // Render each plot alone at its figure size, without legend and
            // labels, on the same ranges: nothing under the legend box.
            let mut q = (*p).clone();
            for s in &mut q.series {
                s.name.clear();
            }
            q.annotations.clear();
            q.size = size;
            q.x_range = Some(lay.ranges.0);
            q.y_range = Some(lay.ranges.1);
            let png = q.png_bytes().unwrap();
            let legend = lay.legend.unwrap();
            assert_eq!(
                crate::plot::tests::ink_in_box(&png, &legend, 2),
                0,
                "{}",
                p.title
            );
            for l in lay.labels.iter().flatten() {
                assert_eq!(
                    crate::plot::tests::ink_in_box(&png, &l.bbox, 1),
                    0,
                    "{}",
                    p.title
                );
            }
        }
    }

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

    #[test]
    fn unstable_parts_are_dashed_in_the_full_view_and_every_zoom_panel() {
        // Verdicts from the path itself (independent of Hill's method): the
        // points strictly between the two folds by arc length are marked
        // unstable, as the stability analysis finds for the reference rotor.
        let (model, b) = reference();
        assert_eq!(b.folds.len(), 2);
        let (s0, s1) = (b.folds[0].arc_length, b.folds[1].arc_length);
        let st: Vec<Stability> = b
            .points
            .iter()
            .map(|p| {
                let stable = !(p.arc_length > s0 && p.arc_length < s1);
                Stability {
                    stable,
                    max_exponent: if stable { -1.0 } else { 1.0 },
                    kind: crate::stability::ExponentKind::Real,
                    exponents: Vec::new(),
                }
            })
            .collect();
        let unstable_pts = st.iter().filter(|s| !s.stable).count();
        assert!(unstable_pts >= 3);
        let fig = sweep_figure(&model, &b, Some(&st));
        assert_eq!(fig.panels.len(), 2);
        for (plot, names) in std::iter::once((&fig.main, &["r_h unstable", "r_l unstable"][..]))
            .chain([
                (&fig.panels[0], &["r_h unstable"][..]),
                (&fig.panels[1], &["r_l unstable"][..]),
            ])
        {
            for name in names {
                let s = plot
                    .series
                    .iter()
                    .find(|s| s.name == *name)
                    .unwrap_or_else(|| panic!("no series {name}"));
                assert_eq!(s.style, crate::plot::Style::Dashed, "{name}");
                // Every unstable point lies on the dashed series (its
                // segments on both sides are drawn dashed).
                let finite = s.points.iter().filter(|q| q.0.is_finite()).count();
                assert!(finite > unstable_pts, "{name}: {finite} points");
            }
        }
        // Without verdicts (or all stable) there is no unstable series.
        let plain = sweep_figure(&model, &b, None);
        assert!(plain
            .main
            .series
            .iter()
            .all(|s| !s.name.contains("unstable")));
    }
}
