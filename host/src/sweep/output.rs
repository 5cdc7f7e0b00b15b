//! The files of a sweep: `sweep.csv` (one row per path point) and
//! `sweep.json` (the [`Summary`]), staged with the figure into one
//! all-or-nothing [`OutputSet`].

use serde::Serialize;

use dualrub_core::RotorModel;

use super::PathStability;
use crate::continuation::{Branch, BranchPoint, Fold, RubBand, SweepSettings, SweepStats};
use crate::error::HostError;
use crate::output::OutputSet;
use crate::params_file::parameter_map;
use crate::stability::{Stability, StabilityChange};

/// The `sweep.csv` text of a branch: header row, then the points in path
/// order, columns
/// `omega1,omega2,r_l,r_h,arc_length,newton_iterations,in_contact,contact_points,d_omega_ds,stable,max_exponent`;
/// `stable` (true/false) and `max_exponent` (1/s) are empty cells without
/// a stability analysis (`stability: None`). The column names are a
/// public interface (add, never rename).
pub fn csv(points: &[BranchPoint], stability: Option<&[Stability]>) -> String {
    let mut s = String::from(
        "omega1,omega2,r_l,r_h,arc_length,newton_iterations,in_contact,contact_points,d_omega_ds,stable,max_exponent\n",
    );
    for (i, p) in points.iter().enumerate() {
        s.push_str(&format!(
            "{:e},{:e},{:e},{:e},{:e},{},{},{},{:e}",
            p.omega1,
            p.omega2,
            p.r_l,
            p.r_h,
            p.arc_length,
            p.newton_iterations,
            p.in_contact,
            p.contact_points,
            p.d_omega_ds
        ));
        match stability.and_then(|st| st.get(i)) {
            Some(st) => s.push_str(&format!(",{},{:e}\n", st.stable, st.max_exponent)),
            None => s.push_str(",,\n"),
        }
    }
    s
}

/// The `sweep.json` document.
#[derive(Debug, Serialize)]
pub struct Summary<'a> {
    /// Why the sweep stopped ("end speed reached" on success).
    pub termination: String,
    /// `true` when the end speed was reached.
    pub complete: bool,
    /// Number of path points.
    pub points: usize,
    /// Folds in path order.
    pub folds: &'a [Fold],
    /// Rub bands in path order.
    pub rub_bands: &'a [RubBand],
    /// Counters and wall time.
    pub stats: &'a SweepStats,
    /// Sweep range [rad/s].
    pub from: f64,
    /// Sweep range [rad/s].
    pub to: f64,
    /// Rotor parameters used, keyed as in the `[rotor]` table.
    pub parameters: std::collections::BTreeMap<&'static str, f64>,
    /// Harmonic order and AFT grid.
    pub harmonics: usize,
    /// AFT grid N (N × N torus).
    pub aft_grid: usize,
    /// Stability changes along the path, located by a root solve (`null`
    /// with `--no-stability`).
    pub stability_changes: Option<&'a [StabilityChange]>,
}

/// Stages `sweep.csv`, `sweep.json` and (with `plots`) `sweep.svg`,
/// `sweep.png` into `files`; `stability` fills the stability columns, the
/// `stability_changes` and the dashed unstable parts of the plots.
pub fn write_outputs(
    files: &mut OutputSet,
    model: &RotorModel,
    settings: &SweepSettings,
    branch: &Branch,
    plots: bool,
    stability: Option<&PathStability>,
) -> Result<(), HostError> {
    let per_point = stability.map(|s| &s.points[..]);
    files.stage("sweep.csv", csv(&branch.points, per_point).as_bytes())?;
    let doc = summary(model, settings, branch, stability);
    let json = serde_json::to_string_pretty(&doc).map_err(HostError::Json)?;
    files.stage("sweep.json", json.as_bytes())?;
    if plots {
        super::figure::stage_plots(files, model, branch, per_point)?;
    }
    Ok(())
}

/// The `sweep.json` document of a branch; `stability_changes` from
/// `stability` (`null` without).
pub fn summary<'a>(
    model: &RotorModel,
    settings: &SweepSettings,
    branch: &'a Branch,
    stability: Option<&'a PathStability>,
) -> Summary<'a> {
    Summary {
        termination: branch.termination.to_string(),
        complete: branch.termination.is_success(),
        points: branch.points.len(),
        folds: &branch.folds,
        rub_bands: &branch.rub_bands,
        stats: &branch.stats,
        from: settings.from(),
        to: settings.to(),
        parameters: parameter_map(model),
        harmonics: 5,
        aft_grid: 32,
        stability_changes: stability.map(|s| &s.changes[..]),
    }
}
