//! UQ orchestration shared by the `uq`, `ism` and `cases` commands: the
//! surrogate run with a progress bar, the text report, and the staging of
//! the output files. The command modules only parse and call these.

use std::io::IsTerminal;

use super::ism::{self, IsmResult};
use super::{interval, output, IntervalModel, UqResult, UqSettings};
use crate::error::HostError;
use crate::output::OutputSet;

/// A progress bar on stderr when it is a terminal.
pub fn progress_bar(what: &str) -> Option<indicatif::ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(1);
        if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
            "{what} {{bar:40}} {{pos}}/{{len}} {{elapsed}} elapsed, ETA {{eta}}"
        )) {
            b.set_style(style);
        }
        b
    })
}

/// Runs the surrogate with a progress bar.
pub fn run_surrogate(space: &IntervalModel, settings: &UqSettings) -> Result<UqResult, HostError> {
    let bar = progress_bar("collocation sweeps");
    let res = super::run_uq(space, settings, &|done, total| {
        if let Some(b) = &bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
        }
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    res
}

/// A short text summary of a UQ result.
pub fn report(res: &UqResult) -> String {
    let mut s = format!(
        "uq: {} (n = {}, q = {}, {} collocation sweeps; {:.2} s: nominal {:.2} s, samples {:.2} s, fit {:.3} s, bounds {:.3} s)\n",
        interval::describe(&res.space.vars),
        res.space.dim(),
        res.order,
        res.points.len(),
        res.timings.total_s,
        res.timings.nominal_s,
        res.timings.samples_s,
        res.timings.fit_s,
        res.timings.bounds_s
    );
    for k in 0..2 {
        let l = &res.nominal.layouts[k];
        let w = output::sector_widths(l, &res.bounds[k]);
        s.push_str(&format!(
            "{}: r0 = {:.4e} m, origins {:?} rad/s, max band width per sector [um]: {}\n",
            crate::pai::curve_name(l.rotor),
            l.r0,
            l.parts
                .iter()
                .map(|p| (p.omega0 * 10.0).round() / 10.0)
                .collect::<Vec<_>>(),
            w.iter()
                .map(|v| format!("{:.2}", v * 1e6))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    if let Some(v) = &res.verification {
        for e in &v.rotors {
            s.push_str(&format!(
                "{}: verified on {} real sweeps ({} corners, {} interior, the nominal): max eta {:.4} % (at rho = {:.3} rad/s, where the amplitude error is {}), max amplitude error {:.3} um ({:.4} % of the local amplitude), max outside the surrogate bounds {:.4} %\n",
                e.rotor,
                v.points.len(),
                1usize << res.space.dim(),
                v.interior,
                e.eta_max_percent,
                e.eta_at_rho,
                e.eta_at_amplitude_rel_percent
                    .map_or("not defined (no point at that speed)".to_string(), |a| format!("{a:.4} %")),
                e.amplitude_max_m * 1e6,
                e.amplitude_rel_max_percent,
                e.max_outside_percent
            ));
        }
    }
    let a = &res.adaptivity;
    if a.tol_percent.is_some() {
        s.push_str(&format!(
            "adaptivity: {} round(s), orders {:?}, result q = {} ({} collocation sweeps); {}{}\n",
            a.rounds.len(),
            a.rounds.iter().map(|r| r.order).collect::<Vec<_>>(),
            a.final_order,
            res.points.len(),
            a.stop_reason,
            if a.budget_exhausted {
                " (budget exhausted: tolerance not met)"
            } else {
                ""
            }
        ));
    }
    match &res.stable {
        Some(m) => s.push_str(&format!(
            "bounds over stable solutions ({}): r_h {} angle samples restricted, {} without a stable solution; r_l {}, {}\n",
            m.method, m.constrained[0], m.unstable[0], m.constrained[1], m.unstable[1]
        )),
        None => s.push_str(&format!(
            "bounds over all solutions{}\n",
            if res.stability_note.is_empty() {
                String::new()
            } else {
                format!(" ({})", res.stability_note)
            }
        )),
    }
    if let Some(t) = &res.indicator {
        s.push_str(&format!("{}\n", t.summary()));
    }
    if !res.nominal.origins_note.is_empty() {
        s.push_str(&format!("note: {}\n", res.nominal.origins_note));
    }
    s.trim_end().to_string()
}

/// The names a `uq` output set owns (replaced as a whole by the next run).
pub const UQ_FILES: &[&str] = &["bounds.csv", "uq.json", "indicator.csv", "uq_*"];

/// The plot title of a run: the case and its variables.
fn title(res: &UqResult, case: Option<u32>) -> String {
    match case {
        Some(n) => format!("Case {n} ({})", interval::describe(&res.space.vars)),
        None => interval::describe(&res.space.vars),
    }
}

/// Stages `bounds.csv`, `uq.json`, `indicator.csv` (when the run has the
/// indicator interval) and the plots.
pub fn stage_uq(
    files: &mut OutputSet,
    res: &UqResult,
    case: Option<u32>,
    seed: u64,
    plots: bool,
) -> Result<Vec<String>, HostError> {
    files.stage("bounds.csv", output::bounds_csv(res).as_bytes())?;
    if let Some(t) = &res.indicator {
        files.stage(super::indicator::FILE, t.csv().as_bytes())?;
    }
    let doc = output::uq_doc(res, case, seed);
    files.stage(
        "uq.json",
        serde_json::to_string_pretty(&doc)
            .map_err(HostError::Json)?
            .as_bytes(),
    )?;
    if plots {
        return output::stage_uq_plots(files, res, &title(res, case));
    }
    Ok(Vec::new())
}

/// Stages `ism.json` and (with `plots`) the ISM and η plots of a complete
/// ISM run `ir` against the surrogate `res`; returns the η reports.
pub fn stage_ism(
    files: &mut OutputSet,
    res: &UqResult,
    ir: &IsmResult,
    case: Option<u32>,
    checkpoint: Option<String>,
    plots: bool,
) -> Result<[ism::EtaReport; 2], HostError> {
    let eta = eta_reports(res, ir);
    let doc = output::ism_doc(res, ir, &eta, case, checkpoint);
    files.stage(
        "ism.json",
        serde_json::to_string_pretty(&doc)
            .map_err(HostError::Json)?
            .as_bytes(),
    )?;
    if plots {
        let title = title(res, case);
        for k in 0..2 {
            let name = format!("ism_{}", crate::pai::curve_name(crate::pai::CURVES[k]));
            output::stage_plot(
                files,
                &name,
                &output::ism_plot(
                    res,
                    ir,
                    k,
                    &format!(
                        "{title}: ISM samples and surrogate bounds, over {} solutions",
                        if ir.over_stable { "stable" } else { "all" }
                    ),
                ),
            )?;
        }
        output::stage_plot(files, "eta", &output::eta_plot(res, &eta))?;
    }
    Ok(eta)
}

/// η (Eq. 53) of the surrogate bounds of `res` against the ISM envelope of
/// `ir`, r_h then r_l ([`ism::eta_reports`]: stability-boundary angles left
/// out and checked by containment).
pub fn eta_reports(res: &UqResult, ir: &IsmResult) -> [ism::EtaReport; 2] {
    ism::eta_reports(res, ir)
}
