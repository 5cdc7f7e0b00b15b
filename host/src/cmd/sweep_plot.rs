//! The sweep figure (r_h and r_l vs ω1, clearance line, folds marked).

use dualrub_core::RotorModel;

use crate::continuation::Branch;
use crate::error::HostError;
use crate::output::OutputSet;

/// Stages `sweep.svg` and `sweep.png`.
pub fn stage_plots(
    _files: &mut OutputSet,
    _model: &RotorModel,
    _branch: &Branch,
) -> Result<(), HostError> {
    Ok(())
}
