//! Files and figures of the UQ and ISM runs: `bounds.csv`, `uq.json`,
//! `ism.json`, and the paper-style plots (Figs. 10–22).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::ism::{EtaReport, IsmResult};
use super::{Bounds, UqResult};
use crate::error::HostError;
use crate::output::OutputSet;
use crate::pai::{curve_name, PaiLayout, CURVES};
use crate::plot::{Color, LegendPosition, LinePlot, RefLine, Series};

/// Amplitudes are plotted in millimetres (the paper's unit).
const MM: f64 = 1e3;

/// Light red of the surrogate band.
const BAND: Color = Color::rgb(240, 130, 130);
/// The ρ-min bound (and the lower envelope): dark blue.
const RHO_MIN: Color = Color::rgb(20, 40, 150);
/// The ρ-max bound (and the upper envelope): red.
const RHO_MAX: Color = Color::rgb(214, 39, 40);

/// The `bounds.csv` text: one row per rotor and angle sample. Columns (a
/// public interface: add, never rename):
/// `rotor,sample,origin,omega0,alpha,rho_lo,rho_hi,omega_lo,r_lo,omega_hi,r_hi,rho_nominal,stable`
/// (origin = sector index; ω in rad/s, r in m, ρ in the scaled polar
/// unit rad/s). `rho_nominal` is the nominal curve solved on the model at
/// every angle sample ([`super::exact`]), not interpolated; the bounds
/// contain it. `stable` is `0` where no response in the box is stable
/// at that angle sample (bounds over stable solutions, [`super::stable`]:
/// the row's bounds are then those over all solutions, and an exported
/// envelope leaves the angle out), `1` elsewhere.
pub fn bounds_csv(res: &UqResult) -> String {
    let mut s = String::from(
        "rotor,sample,origin,omega0,alpha,rho_lo,rho_hi,omega_lo,r_lo,omega_hi,r_hi,rho_nominal,stable\n",
    );
    for (k, rotor) in CURVES.iter().enumerate() {
        let l = &res.nominal.layouts[k];
        let b = &res.bounds[k];
        for j in 0..l.len() {
            let (part, alpha) = l.angle(j);
            let (wl, rl) = l.to_cartesian(j, b.rho_lo[j]);
            let (wh, rh) = l.to_cartesian(j, b.rho_hi[j]);
            s.push_str(&format!(
                "{},{j},{part},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{}\n",
                curve_name(*rotor),
                l.parts[part].omega0,
                alpha,
                b.rho_lo[j],
                b.rho_hi[j],
                wl,
                rl,
                wh,
                rh,
                super::exact::nominal_rho(res, k)[j],
                u8::from(res.stable.as_ref().is_none_or(|m| m.stable[k][j]))
            ));
        }
    }
    s
}

/// A name from a fixed set (a parameter or curve name), `&'static str`:
/// read back by looking it up among the known names (`de::…`). The alias
/// keeps the derived `Deserialize` from borrowing the name from the input.
pub type KnownName = &'static str;
/// One uncertain parameter in the JSON documents.
#[derive(Debug, Serialize, Deserialize)]
pub struct VarDoc {
    /// Parameter name (`[rotor]` key).
    #[serde(deserialize_with = "de::field_name")]
    pub name: KnownName,
    /// Nominal value.
    #[serde(default)]
    pub nominal: f64,
    /// Relative half-width β.
    pub beta: f64,
    /// Lower and upper value.
    #[serde(default)]
    pub interval: [f64; 2],
}

/// A rotor's layout summary.
#[derive(Debug, Serialize, Deserialize)]
pub struct LayoutDoc {
    /// `r_h` or `r_l`.
    #[serde(deserialize_with = "de::curve")]
    pub rotor: KnownName,
    /// Origin ordinate r0 \[m\].
    pub r0: f64,
    /// Amplification [rad/s per metre].
    pub a_scale: f64,
    /// Origin speeds ω0 [rad/s].
    #[serde(default)]
    pub omega0: Vec<f64>,
    /// Angle samples per sector.
    #[serde(default)]
    pub samples: Vec<usize>,
    /// Largest band width (ρ_hi − ρ_lo)/A per sector \[m\].
    #[serde(default)]
    pub max_width_m: Vec<f64>,
    /// Largest RMS residual of the least-squares fit (ρ units).
    #[serde(default)]
    pub max_fit_rms: f64,
}

/// The `uq.json` document.
#[derive(Debug, Serialize, Deserialize)]
pub struct UqDoc {
    /// Case number, if run by `--case`.
    pub case: Option<u32>,
    /// Uncertain parameters.
    pub uncertain: Vec<VarDoc>,
    /// Number of variables n.
    #[serde(default)]
    pub variables: usize,
    /// Surrogate order q.
    #[serde(default)]
    pub order: usize,
    /// Basis terms n̂.
    #[serde(default)]
    pub terms: usize,
    /// Collocation samples (sweeps).
    #[serde(default)]
    pub sample_count: usize,
    /// Seed of the collocation choice.
    #[serde(default)]
    pub seed: u64,
    /// The collocation points γ.
    #[serde(default)]
    pub collocation_points: Vec<Vec<f64>>,
    /// Per-rotor layouts.
    pub layouts: Vec<LayoutDoc>,
    /// Why the origins differ from the configured ones (empty if not).
    #[serde(default)]
    pub origins_note: String,
    /// Bounds method.
    #[serde(skip_deserializing)]
    pub bounds_method: &'static str,
    /// Timings \[s\].
    #[serde(default)]
    pub timings: super::Timings,
    /// Nominal rotor parameters.
    #[serde(default, deserialize_with = "de::parameter_map")]
    pub parameters: BTreeMap<&'static str, f64>,
    /// What the bounds hold: the surrogate's range widened by the real
    /// responses computed in the box.
    #[serde(skip_deserializing)]
    pub bounds_include: &'static str,
    /// Largest relative residual |r − r_solve(ω)|/r of the nominal curve
    /// in `bounds.csv`, per rotor (`rho_nominal` is root-solved on the
    /// model at every angle sample).
    #[serde(skip_deserializing)]
    pub nominal_solve_residual: Option<BTreeMap<&'static str, f64>>,
    /// Angle samples per rotor where `solve` has no regular solution at
    /// the ray's speed (fold tips; they keep the interpolated ρ).
    #[serde(skip_deserializing)]
    pub nominal_unsolved_samples: Option<BTreeMap<&'static str, usize>>,
    /// The verification set and the verified error (`null` without one).
    #[serde(skip_deserializing)]
    pub verification: Option<super::verify::Verification>,
    /// Guard band per rotor \[m\]: the largest verified amplitude error at
    /// the same speed ([`super::guard_band`]); `null` without verification.
    #[serde(skip_deserializing)]
    pub guard_band_m: Option<BTreeMap<&'static str, f64>>,
    /// Guard band per rotor in the scaled polar unit (rad/s) by which an
    /// exported envelope widens the bands ([`super::guard_band_rho`]);
    /// `null` without verification.
    #[serde(default)]
    pub guard_band_rho: Option<BTreeMap<String, f64>>,
    /// `"stable"` (bounds over stable solutions, the default) or `"all"`
    /// (`--include-unstable`, or stable ones asked for but not available:
    /// see `stability_note`).
    #[serde(default)]
    pub bounds_over: String,
    /// How the stable bounds were taken and how many angle samples they
    /// changed ([`super::stable::StableMask`]); `null` for bounds over all
    /// solutions.
    #[serde(skip_deserializing)]
    pub stability: Option<super::stable::StableMask>,
    /// Empty, or why the bounds are over all solutions although stable
    /// ones were asked for.
    #[serde(default)]
    pub stability_note: String,
}

/// Largest band width per sector of rotor `k` \[m\].
pub fn sector_widths(l: &PaiLayout, b: &Bounds) -> Vec<f64> {
    l.parts
        .iter()
        .map(|p| {
            (p.offset..p.offset + p.samples)
                .map(|j| (b.rho_hi[j] - b.rho_lo[j]) / l.a_scale)
                .fold(0.0, f64::max)
        })
        .collect()
}

/// Builds the `uq.json` document.
pub fn uq_doc(res: &UqResult, case: Option<u32>, seed: u64) -> UqDoc {
    let sp = &res.space;
    let n = &res.nominal;
    let exact = n.rho_solve[0].len() == n.rho[0].len() && !n.rho[0].is_empty();
    UqDoc {
        case,
        uncertain: sp
            .vars
            .iter()
            .map(|u| {
                let c = sp.nominal.get(u.field);
                VarDoc {
                    name: u.field.name(),
                    nominal: c,
                    beta: u.beta,
                    interval: [c * (1.0 - u.beta), c * (1.0 + u.beta)],
                }
            })
            .collect(),
        variables: sp.dim(),
        order: res.order,
        terms: res.surrogates[0].basis().len(),
        sample_count: res.points.len(),
        seed,
        collocation_points: res.points.clone(),
        layouts: (0..2)
            .map(|k| {
                let l = &res.nominal.layouts[k];
                LayoutDoc {
                    rotor: curve_name(l.rotor),
                    r0: l.r0,
                    a_scale: l.a_scale,
                    omega0: l.parts.iter().map(|p| p.omega0).collect(),
                    samples: l.parts.iter().map(|p| p.samples).collect(),
                    max_width_m: sector_widths(l, &res.bounds[k]),
                    max_fit_rms: res.surrogates[k]
                        .rms_residual
                        .iter()
                        .copied()
                        .fold(0.0, f64::max),
                }
            })
            .collect(),
        origins_note: res.nominal.origins_note.clone(),
        bounds_method:
            "dense Chebyshev-Lobatto scan + cyclic coordinate refinement (exact 1-D minimisation)",
        timings: res.timings.clone(),
        parameters: crate::params_file::parameter_map(&res.nominal.model),
        bounds_include: if exact {
            "surrogate min/max over the box and the nominal curve (interpolated and solved)"
        } else {
            "surrogate min/max over the box and the nominal curve (interpolated)"
        },
        // `null` unless the nominal was root-solved (`--exact-nominal`).
        nominal_solve_residual: exact.then(|| {
            (0..2)
                .map(|k| {
                    (
                        crate::pai::curve_name(crate::pai::CURVES[k]),
                        res.nominal.solve_residual[k],
                    )
                })
                .collect()
        }),
        nominal_unsolved_samples: exact.then(|| {
            (0..2)
                .map(|k| {
                    (
                        crate::pai::curve_name(crate::pai::CURVES[k]),
                        res.nominal.solve_unsolved[k],
                    )
                })
                .collect()
        }),
        verification: res.verification.clone(),
        guard_band_m: super::guard_band(res).map(|g| {
            (0..2)
                .map(|k| (crate::pai::curve_name(crate::pai::CURVES[k]), g[k]))
                .collect()
        }),
        guard_band_rho: super::guard_band_rho(res).map(|g| {
            (0..2)
                .map(|k| {
                    (
                        crate::pai::curve_name(crate::pai::CURVES[k]).to_string(),
                        g[k],
                    )
                })
                .collect()
        }),
        bounds_over: if res.stable.is_some() {
            "stable"
        } else {
            "all"
        }
        .to_string(),
        stability: res.stable.clone(),
        stability_note: res.stability_note.clone(),
    }
}

/// η summary of one rotor in `ism.json`.
#[derive(Debug, Serialize)]
pub struct EtaDoc {
    /// max η of the lower bound [%].
    pub lower: f64,
    /// Angle-sample index of it.
    pub lower_index: usize,
    /// max η of the upper bound [%].
    pub upper: f64,
    /// Angle-sample index of it.
    pub upper_index: usize,
}

/// The `ism.json` document.
#[derive(Debug, Serialize)]
pub struct IsmDoc {
    /// Case number, if run by `--case`.
    pub case: Option<u32>,
    /// Uncertain parameters.
    pub uncertain: Vec<VarDoc>,
    /// Samples per variable m.
    pub samples_per_variable: usize,
    /// Grid size m^n.
    pub total_samples: usize,
    /// Samples computed by this run.
    pub computed: usize,
    /// Samples read back from the checkpoint.
    pub resumed: usize,
    /// Every sample done.
    pub complete: bool,
    /// Checkpoint file, if any.
    pub checkpoint: Option<String>,
    /// ISM wall time of this run \[s\].
    pub ism_elapsed_s: f64,
    /// Surrogate order q and collocation samples used for comparison.
    pub surrogate_order: usize,
    /// Collocation samples of the surrogate.
    pub surrogate_samples: usize,
    /// Surrogate run time \[s\].
    pub surrogate_elapsed_s: f64,
    /// max η (Eq. 53) per rotor and bound.
    pub max_eta_percent: BTreeMap<&'static str, EtaDoc>,
    /// Largest relative amount by which an ISM sample lies outside the
    /// surrogate bounds, per rotor [%].
    pub max_outside_percent: BTreeMap<&'static str, f64>,
}

/// Builds `ism.json`.
pub fn ism_doc(
    res: &UqResult,
    ism: &IsmResult,
    eta: &[EtaReport; 2],
    case: Option<u32>,
    checkpoint: Option<String>,
) -> IsmDoc {
    let u = uq_doc(res, case, 0);
    IsmDoc {
        case,
        uncertain: u.uncertain,
        samples_per_variable: ism.samples,
        total_samples: ism.total,
        computed: ism.computed,
        resumed: ism.resumed,
        complete: ism.complete,
        checkpoint,
        ism_elapsed_s: ism.elapsed_s,
        surrogate_order: res.order,
        surrogate_samples: res.points.len(),
        surrogate_elapsed_s: res.timings.total_s,
        max_eta_percent: eta
            .iter()
            .map(|e| {
                (
                    e.rotor,
                    EtaDoc {
                        lower: e.lower_max_percent,
                        lower_index: e.lower_index,
                        upper: e.upper_max_percent,
                        upper_index: e.upper_index,
                    },
                )
            })
            .collect(),
        max_outside_percent: eta
            .iter()
            .map(|e| (e.rotor, e.max_outside_percent))
            .collect(),
    }
}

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
pub fn envelopes(l: &PaiLayout, b: &Bounds) -> (super::Polyline, super::Polyline) {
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

/// Fig. 11/22 style: ISM sample curves (solid) and surrogate bounds (dashed).
pub fn ism_plot(res: &UqResult, ism: &IsmResult, k: usize, title: &str) -> LinePlot {
    let l = &res.nominal.layouts[k];
    let mut p = LinePlot::new(
        title,
        "LP speed omega1 [rad/s]",
        &format!("{} [mm]", curve_name(l.rotor)),
    );
    for (i, s) in ism.kept.iter().enumerate() {
        let mut ser = Series::line(
            if i == 0 { "ISM samples" } else { "" },
            mm(&l.curve_points(&s.rho[k])),
            Color::palette(i % 10),
        );
        ser.size = 1;
        p.series.push(ser);
    }
    let (lower, upper) = envelopes(l, &res.bounds[k]);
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
    let mut p = LinePlot::new(
        "Error ratio of the surrogate bounds vs ISM (Eq. 53)",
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

/// Reading the documents back: the `&'static str` names of the writer are
/// the known parameter and curve names, so a name read from a file is
/// looked up among them (an unknown one is an error naming it).
#[path = "output_de.rs"]
mod de;
