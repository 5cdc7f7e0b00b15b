//! A speed sweep as the `dualrub sweep` command and the Python package
//! deliver it: the branch from [`crate::continuation::sweep`], its
//! stability ([`stability_pass`], Hill's method), and its output files
//! ([`write_outputs`]: `sweep.csv`, `sweep.json`, `sweep.svg`,
//! `sweep.png`, see [`output`] and [`figure`]).
//!
//! ```no_run
//! use dualrub::continuation::{sweep, Silent, SweepSettings};
//! let model = dualrub::core::RotorModel::reference();
//! let settings = SweepSettings::new(0.0, 1500.0).unwrap();
//! let branch = sweep(&model, &settings, &mut Silent);
//! let stability = dualrub::sweep::stability_pass(&model, &branch)?;
//! let mut files = dualrub::output::OutputSet::new("out".as_ref())?;
//! dualrub::sweep::write_outputs(&mut files, &model, &settings, &branch, true, Some(&stability))?;
//! files.commit()?;
//! # Ok::<(), dualrub::HostError>(())
//! ```

use dualrub_core::RotorModel;

use crate::continuation::Branch;
use crate::error::HostError;
use crate::stability::changes::locate_changes_from;
use crate::stability::{assess_path_tracked, Stability, StabilityChange};

pub mod figure;
pub mod output;

pub use output::{csv, summary, write_outputs, Summary};

/// The stability along a branch: one verdict per path point and the
/// changes between them.
#[derive(Debug, Clone)]
pub struct PathStability {
    /// The stability of every path point, in path order.
    pub points: Vec<Stability>,
    /// The stability changes along the path, each located by a root solve.
    pub changes: Vec<StabilityChange>,
}

/// The stability of every path point (Hill's method) and the stability
/// changes along the path, each located by a root solve.
pub fn stability_pass(model: &RotorModel, branch: &Branch) -> Result<PathStability, HostError> {
    let (points, trackers) = assess_path_tracked(model, &branch.points)?;
    let changes = locate_changes_from(model, &branch.points, &points, &trackers)?;
    Ok(PathStability { points, changes })
}
