//! `dualrub ism (--case N | --uncertain …) [--samples 21] [--out DIR]`: the
//! interval scanning method (m evenly spaced samples per variable, tensor
//! grid), compared with the surrogate bounds by the error ratio η (Eq. 53).
//!
//! The run is resumable: every finished sample is appended to the
//! checkpoint (default `DIR/ism.checkpoint`) and made durable; killing the
//! run and starting it again with the same arguments continues where it
//! stopped (no sample computed twice, none lost). The checkpoint is kept
//! after a complete run (delete it to start afresh).
//!
//! Writes, all-or-nothing, into DIR:
//! * `ism.json` — `max_eta_percent` (lower/upper bound, r_h and r_l, with the
//!   angle-sample index where each maximum occurs), `max_outside_percent`,
//!   sample counts (computed, resumed), timings, what the bounds and
//!   the envelope are over (`bounds_over`, `envelope_over`: `"stable"` by
//!   default, `"all"` with `--include-unstable`), and the
//!   stability-boundary angle samples left out of η and checked by
//!   containment instead (`stability_boundary`, `uq::ism::BoundaryReport`);
//! * `ism_r_h`, `ism_r_l` (.svg, .png) — ISM sample curves overlaid on the
//!   surrogate bounds (Figs. 11/22; for n > 1 the samples whose every γ is
//!   −1, 0 or 1);
//! * `eta` (.svg, .png) — η of the lower and upper bound against the LP
//!   speed of each angle sample (Fig. 12).

use std::io::Write;
use std::path::PathBuf;

use super::uq::UqArgs;
use crate::error::HostError;
use crate::output::OutputSet;
use crate::uq::ism::{self, IsmSettings};
use crate::uq::run::stage_ism;
use crate::uq::run::{progress_bar, run_surrogate};

/// Arguments of `dualrub ism`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Uncertain parameters and surrogate options.
    #[command(flatten)]
    pub uq: UqArgs,
    /// Samples per variable (tensor grid of samples^n sweeps).
    #[arg(long, default_value_t = ism::DEFAULT_SAMPLES)]
    pub samples: usize,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Checkpoint file (default DIR/ism.checkpoint).
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// Run without a checkpoint (in memory only).
    #[arg(long, conflicts_with = "checkpoint")]
    pub no_checkpoint: bool,
    /// Stop after this many new samples (a staged run; outputs are written
    /// only when the grid is complete).
    #[arg(long, value_name = "N")]
    pub max_new: Option<usize>,
    /// Skip the SVG/PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Take the ISM envelope and the surrogate bounds over every steady
    /// state, stable or unstable (default: both over stable solutions
    /// only, so that eta compares like with like; see README).
    #[arg(long)]
    pub include_unstable: bool,
    /// Adaptive surrogate options (`--tol`, `--budget`, `--no-split`,
    /// `--nodes`, as `uq`'s; default one round).
    #[command(flatten)]
    pub adapt: super::uq::AdaptArgs,
}

/// Runs `dualrub ism`.
pub fn run(args: &Args, out: &mut dyn Write) -> Result<(), HostError> {
    let (space, mut settings) = args.uq.load()?;
    // The ISM run follows its surrogate run (`ism::over_stable`): both over
    // stable solutions unless --include-unstable.
    settings.include_unstable = args.include_unstable;
    args.adapt.apply(&mut settings)?;
    if !(2..=1001).contains(&args.samples) {
        return Err(HostError::InvalidOption {
            option: "--samples",
            message: format!(
                "samples per variable must be in 2..=1001, got {}",
                args.samples
            ),
        });
    }
    ism::grid_total(args.samples, space.dim())?;
    if args.max_new.is_some() && args.no_checkpoint {
        return Err(HostError::InvalidOption {
            option: "--max-new",
            message: "a staged run keeps its samples only in the checkpoint; with --no-checkpoint \
                      the work would be thrown away"
                .into(),
        });
    }
    let checkpoint = (!args.no_checkpoint).then(|| {
        args.checkpoint
            .clone()
            .unwrap_or_else(|| args.out.join("ism.checkpoint"))
    });
    let mut files = OutputSet::new(&args.out)?;
    files.owns(&["ism.json", "ism_*", "eta.svg", "eta.png"]);
    if let Some(p) = &checkpoint {
        if files.is_output(p) {
            return Err(HostError::InvalidOption {
                option: "--checkpoint",
                message: format!(
                    "`{}` is one of the output files of this run; choose another path",
                    p.display()
                ),
            });
        }
        crate::uq::checkpoint::check_unlocked(p)?;
    }
    let out_existed = args.out.exists();
    let res = run_surrogate(&space, &settings)?;
    let ism_settings = IsmSettings {
        samples: args.samples,
        checkpoint: checkpoint.clone(),
        max_new: args.max_new,
    };
    // Expected duration from the surrogate's collocation sweeps (same
    // sweep, same parallel pool), before the long part starts.
    let total = u32::try_from(space.dim())
        .ok()
        .and_then(|n| args.samples.checked_pow(n));
    if let Some(total) = total {
        let per = res.timings.samples_s / res.points.len().max(1) as f64;
        writeln!(
            out,
            "ism: {total} sweeps ({}^{}); expected about {} (the {} collocation sweeps took {}; less when resuming a checkpoint)",
            args.samples,
            space.dim(),
            crate::units::duration(per * total as f64),
            res.points.len(),
            crate::units::duration(res.timings.samples_s)
        )
        .map_err(HostError::Output)?;
        out.flush().map_err(HostError::Output)?;
    }
    let bar = progress_bar("ISM sweeps");
    let ir = ism::run_ism(
        &space,
        &res.nominal,
        &settings.sweep,
        &ism_settings,
        &|done, total| {
            if let Some(b) = &bar {
                b.set_length(total as u64);
                b.set_position(done as u64);
            }
        },
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let ir = match ir {
        Ok(ir) => ir,
        Err(e) => {
            // A failed run leaves nothing it created without a result: a
            // checkpoint with no record, and the directory made for it.
            if let Some(p) = &checkpoint {
                if crate::uq::checkpoint::holds_no_records(p) {
                    let _ = std::fs::remove_file(p);
                    if !out_existed {
                        let _ = std::fs::remove_dir(&args.out);
                    }
                }
            }
            return Err(e);
        }
    };
    writeln!(
        out,
        "ism: {} samples per variable, {} of {} done ({} computed now, {} resumed) in {:.2} s, over {} solutions",
        ir.samples,
        ir.envelope.count,
        ir.total,
        ir.computed,
        ir.resumed,
        ir.elapsed_s,
        ism::envelope_over(&res.nominal)
    )
    .map_err(HostError::Output)?;
    if !ir.complete {
        writeln!(out, "incomplete (staged run): run again to continue")
            .map_err(HostError::Output)?;
        return Ok(());
    }
    let eta = stage_ism(
        &mut files,
        &res,
        &ir,
        args.uq.case,
        checkpoint.map(|p| p.display().to_string()),
        !args.no_plots,
    )?;
    let written = files.commit()?;
    for e in &eta {
        writeln!(
            out,
            "{}: max eta lower {:.4} % (angle sample {}), upper {:.4} % (angle sample {}); max outside {:.4} %",
            e.rotor, e.lower_max_percent, e.lower_index, e.upper_max_percent, e.upper_index, e.max_outside_percent
        )
        .map_err(HostError::Output)?;
        let b = &e.boundary;
        if b.angles > 0 || b.stable_without_bounds > 0 {
            writeln!(
                out,
                "{}: {} stability-boundary angle samples (some ISM samples stable, others not; at {}) left out of eta: max outside the bounds there {:.4} %, amplitude difference at the same speed {:.3} um ({:.4} %); {} angle samples with a stable ISM sample where the bounds have no stable solution",
                e.rotor,
                b.angles,
                b.omega1_ranges
                    .iter()
                    .map(|w| format!("{:.2}-{:.2} rad/s", w[0], w[1]))
                    .collect::<Vec<_>>()
                    .join(", "),
                b.max_outside_percent,
                b.amplitude_max_m * 1e6,
                b.amplitude_rel_max_percent,
                b.stable_without_bounds
            )
            .map_err(HostError::Output)?;
        }
    }
    for p in &written {
        writeln!(out, "wrote {}", p.display()).map_err(HostError::Output)?;
    }
    Ok(())
}

// Re-exported from `crate::uq::run` for the library callers of the old
// paths (python/src).
