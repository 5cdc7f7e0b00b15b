//! Files and figures of the UQ and ISM runs: `bounds.csv`, `uq.json`,
//! `ism.json`, and the paper-style plots (Figs. 10–22).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::ism::{EtaReport, IsmResult};
use super::{Bounds, UqResult};
use crate::pai::{curve_name, PaiLayout, CURVES};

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
    /// Origin ordinate r0 \[m\] (of the first origin when the origins lie
    /// at different heights: `r0_origins`).
    pub r0: f64,
    /// Origin ordinate r0 per sector \[m\], in the order of `omega0` (all
    /// equal to `r0` unless the origins lie at different heights). Absent
    /// in runs before 2026-12-18: then every sector has `r0`.
    #[serde(default)]
    pub r0_origins: Vec<f64>,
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
    /// The predicted rub-indicator interval per speed cell over the same
    /// solutions as the bounds (`indicator.csv`, [`super::indicator`]);
    /// `null` when not computed. Absent in older files.
    #[serde(default)]
    pub indicator: Option<super::indicator::IndicatorDoc>,
    /// The adaptive rounds ([`super::adapt::Adaptivity`]): tolerance,
    /// budget, every round's order, sweeps and verified error per rotor in
    /// both metrics, the chosen round, and whether the budget ran out.
    #[serde(skip_deserializing)]
    pub adaptivity: Option<super::adapt::Adaptivity>,
    /// The surrogate's elements (sub-boxes of [−1, 1]^n, each with its own
    /// Chebyshev collocation; one over the whole box unless an adaptive
    /// round split it, [`super::element`]). Absent in older files.
    #[serde(default, skip_deserializing)]
    pub elements: Vec<ElementDoc>,
}

/// One surrogate element in `uq.json` (`elements[]`).
#[derive(Debug, Serialize)]
pub struct ElementDoc {
    /// Lower corner in γ.
    pub gamma_lo: Vec<f64>,
    /// Upper corner in γ.
    pub gamma_hi: Vec<f64>,
    /// Surrogate order q.
    pub order: usize,
    /// Basis terms n̂.
    pub terms: usize,
    /// Collocation samples fitted (those inside the element).
    pub samples: usize,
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
                    r0_origins: l.parts.iter().map(|p| p.r0).collect(),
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
            "surrogate min/max over the box, the nominal curve (interpolated and solved) and the collocation samples"
        } else {
            "surrogate min/max over the box, the nominal curve (interpolated) and the collocation samples"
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
        indicator: res.indicator.as_ref().map(|b| b.doc()),
        adaptivity: Some(res.adaptivity.clone()),
        elements: res
            .piecewise
            .elements
            .iter()
            .map(|e| ElementDoc {
                gamma_lo: e.cell.lo.clone(),
                gamma_hi: e.cell.hi.clone(),
                order: e.cell.order,
                terms: e.surrogates[0].basis().len(),
                samples: e.samples.len(),
            })
            .collect(),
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
    /// Elements (sub-boxes) of the surrogate (1: one round or no split).
    pub surrogate_elements: usize,
    /// The surrogate's tolerance on the verified error [%] (`ism --tol`;
    /// `null`: one round).
    pub surrogate_tol_percent: Option<f64>,
    /// max η (Eq. 53) per rotor and bound.
    pub max_eta_percent: BTreeMap<&'static str, EtaDoc>,
    /// Largest relative amount by which an ISM sample lies outside the
    /// surrogate bounds, per rotor [%].
    pub max_outside_percent: BTreeMap<&'static str, f64>,
    /// What the surrogate bounds are over: `"stable"` (default) or `"all"`
    /// (as `uq.json`'s `bounds_over`).
    pub bounds_over: &'static str,
    /// What the ISM envelope is over (`ism::over_stable`): `"stable"`
    /// (default) or `"all"` (`--include-unstable`).
    pub envelope_over: &'static str,
    /// Per rotor: ISM sample points left out of the envelope as unstable.
    pub excluded_unstable_points: BTreeMap<&'static str, usize>,
    /// Per rotor: angle samples where no ISM sample is stable (no envelope,
    /// no η there).
    pub no_stable_sample_angles: BTreeMap<&'static str, usize>,
    /// ISM samples whose change points could not be placed in a layout
    /// (all their points kept).
    pub unplaced_samples: usize,
    /// Per rotor: the stability-boundary angle samples, left out of
    /// `max_eta_percent` and checked by containment instead
    /// ([`super::ism::BoundaryReport`]).
    pub stability_boundary: BTreeMap<&'static str, super::ism::BoundaryReport>,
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
        surrogate_elements: res.piecewise.elements.len(),
        surrogate_tol_percent: res.adaptivity.tol_percent,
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
        bounds_over: if res.stable.is_some() {
            "stable"
        } else {
            "all"
        },
        envelope_over: if ism.over_stable { "stable" } else { "all" },
        excluded_unstable_points: eta
            .iter()
            .zip(ism.envelope.excluded)
            .map(|(e, n)| (e.rotor, n))
            .collect(),
        no_stable_sample_angles: eta
            .iter()
            .zip(ism.envelope.empty_angles())
            .map(|(e, n)| (e.rotor, n))
            .collect(),
        unplaced_samples: ism.unplaced,
        stability_boundary: eta.iter().map(|e| (e.rotor, e.boundary.clone())).collect(),
    }
}

/// The figures (band, polar, ISM, η plots) and their staging.
#[path = "output_plot.rs"]
mod plot;
pub use plot::*;

/// Reading the documents back: the `&'static str` names of the writer are
/// the known parameter and curve names, so a name read from a file is
/// looked up among them (an unknown one is an error naming it).
#[path = "output_de.rs"]
mod de;
